-- expect: unknown_edge.lua:4: lcem.scene: boundary: unknown key 'lft'
local lcem = require "lcem"

local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}) }, boundary = { lft = "free" } }
