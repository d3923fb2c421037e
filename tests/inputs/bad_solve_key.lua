-- expect: bad_solve_key.lua:4: scene:solve: unknown key 'gtoll' (= 1e-09)
local lcem = require "lcem"
local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}) } }
scene:solve { backend = "testdescent", gtoll = 1e-9 }
