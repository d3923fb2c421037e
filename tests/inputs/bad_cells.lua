-- expect: bad_cells.lua:4: lcem.scene: 'cells' = '400by160' is not of the form "NXxNY"
local lcem = require "lcem"

local scene = lcem.scene { cells = "400by160", terms = { lcem.term("testterm", {}) } }
