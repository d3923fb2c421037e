-- Contradictory constraints: the left arc ends at (0, 0.1585 mm, 0) but the
-- bottom edge is held on the reference line through (0, 0, 0).
-- expect: corner_contradiction.lua:7: lcem.scene
-- expect: contradictory constraints: the left edge ends at
-- expect: apart at their shared corner
local lcem, geo = require "lcem", require "lcem.geometry"
local scene = lcem.scene {
  size = {10e-3, 4e-3}, cells = {8, 4}, terms = { lcem.term("frozen", {}) },
  boundary = { left = geo.arc { length = 4e-3, angle = math.rad(80), bulge = "up" },
               bottom = geo.fixed {} },
}
