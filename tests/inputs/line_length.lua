-- expect: line_length.lua:9: boundary 'bottom': arc length 0.005 differs from the bottom edge's length 0.01
local lcem = require "lcem"
local geo = require "lcem.geometry"

local scene = lcem.scene {
  size = {10e-3, 4e-3}, cells = {4, 2},
  terms = { lcem.term("testterm", {}) },
  boundary = {
    bottom = geo.line { from = {0, 0, 0}, to = {3e-3, 4e-3, 0} },
  },
}
