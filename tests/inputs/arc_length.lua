-- An arc whose length differs from the edge's: the error points at the arc.
-- expect: arc_length.lua:10: boundary 'left': arc length 0.0041 differs from the left edge's length 0.004
local lcem = require "lcem"
local geo = require "lcem.geometry"

local scene = lcem.scene {
  size = {10e-3, 4e-3}, cells = {4, 2},
  terms = { lcem.term("testterm", {}) },
  boundary = {
    left = geo.arc { length = 4.1e-3, angle = math.rad(80), bulge = "down" },
  },
}
