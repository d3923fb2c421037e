-- expect: solve_no_backend.lua:5: scene:solve: required key 'backend' is missing
-- expect: `lcem plugins` lists them
local lcem = require "lcem"
local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}) } }
scene:solve { gtol = 1e-9 }
