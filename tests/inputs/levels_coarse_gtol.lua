-- expect: levels_coarse_gtol.lua:7: scene:solve: 'coarse_gtol' = 0 is out of range (0, inf]
local lcem = require "lcem"
local geo = require "lcem.geometry"
local scene = lcem.scene { cells = "32x16", terms = { lcem.term("testterm", {}) },
  boundary = { left = geo.fixed { kind = "clamped" } } }
-- the coarse levels' stopping rule must be a positive relative gradient norm
scene:solve { backend = "testdescent", levels = 2, coarse_gtol = 0 }
