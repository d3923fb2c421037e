-- expect: bad_backend_option.lua:5: backend 'testdescent' options: unknown key 'step' (= 1)
-- expect: did you mean 'step0'?
local lcem = require "lcem"
local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}) } }
scene:solve { backend = "testdescent", options = { step = 1 } }
