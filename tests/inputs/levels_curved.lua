-- expect: levels_curved.lua:7: scene:solve: levels > 1 needs a flat reference; this scene's was set by scene:set_reference
local lcem = require "lcem"
local geo = require "lcem.geometry"
local scene = lcem.scene { cells = "8x4", levels = 2, terms = { lcem.term("testterm", {}) },
  boundary = { left = geo.fixed { kind = "clamped" } } }
scene:set_reference(function(X1, X2) return X1, X2, 0.1 * X1 * X1 end)
scene:solve { backend = "testdescent" }
