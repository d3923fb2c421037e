-- expect: continuation_max_angle.lua:6: scene:continuation: 'max_angle' = 0 is out of range
local lcem = require "lcem"
local geo = require "lcem.geometry"
local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}, "membrane") },
  boundary = { left = geo.fixed { kind = "clamped" } } }
scene:continuation { parameter = "membrane.mu_t", from = 1, to = 2, max_angle = 0, switch_branches = true }
