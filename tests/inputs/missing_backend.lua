-- expect: missing_backend.lua:5: scene:solve: no backend 'testdecsent'
-- expect: did you mean 'testdescent'?
local lcem = require "lcem"
local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}) } }
scene:solve { backend = "testdecsent" }
