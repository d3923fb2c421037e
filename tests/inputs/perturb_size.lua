-- expect: perturb_size.lua:6: scene:perturb: 'size' = 0 is out of range
local lcem = require "lcem"
local geo = require "lcem.geometry"
local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}, "membrane") },
  boundary = { left = geo.fixed { kind = "clamped" } } }
scene:perturb { seed = 1, size = 0 }
