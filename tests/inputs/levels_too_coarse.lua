-- expect: levels_too_coarse.lua:4: lcem.scene: levels = 3 makes the coarsest mesh 4x2 / 4, fewer than 1 cell; cells = 4x2
local lcem = require "lcem"
-- the scene option is checked when the scene is made
local scene = lcem.scene { cells = {4, 2}, levels = 3, terms = { lcem.term("testterm", {}) } }
