-- expect: levels_divisible.lua:7: scene:solve: levels = 3 needs cells divisible by 4; cells = 30x10
local lcem = require "lcem"
local geo = require "lcem.geometry"
local scene = lcem.scene { cells = "30x10", terms = { lcem.term("testterm", {}) },
  boundary = { left = geo.fixed { kind = "clamped" } } }
-- a solve that asks for more levels than the mesh halves into
scene:solve { backend = "testdescent", levels = 3 }
