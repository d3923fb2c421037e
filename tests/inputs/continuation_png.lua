-- expect: continuation_png.lua:6: scene:continuation: png = 'branch.png' needs csv
local lcem = require "lcem"
local geo = require "lcem.geometry"
local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}, "membrane") },
  boundary = { left = geo.fixed { kind = "clamped" } } }
scene:continuation { parameter = "membrane.mu_t", from = 1, to = 2, png = "branch.png" }
