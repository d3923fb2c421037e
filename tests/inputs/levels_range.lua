-- expect: levels_range.lua:3: lcem.scene: 'levels' = 9 is out of range [1, 8]
local lcem = require "lcem"
local scene = lcem.scene { cells = "512x256", levels = 9, terms = { lcem.term("testterm", {}) } }
