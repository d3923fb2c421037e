-- A FIELD2 parameter given as a function that returns the zero vector.
-- expect: field_error.lua:7: lcem.scene: term 'testterm' (field_error.lua:5):
-- expect: field 'n0' (given at field_error.lua:5) returned the zero vector
local lcem = require "lcem"
local t = lcem.term("testterm", { n0 = function(X1, X2) return 0, 0 end })

local scene = lcem.scene { cells = {4, 2}, terms = { t } }
