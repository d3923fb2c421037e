-- expect: boundary 'bottom' (positioned, given at callback_arity.lua:5): curve returned 2 values at s =
-- expect: expected 3 numbers (x, y, z)
local lcem = require "lcem"

local scene = lcem.scene {
  cells = {4, 2},
  terms = { lcem.term("testterm", {}) },
  boundary = { bottom = { kind = "positioned", curve = function(s, X1, X2) return X1, X2 end } },
}
