-- expect: callback_type.lua:5: lcem.scene:
-- expect: boundary 'right' (positioned, given at callback_type.lua:5): curve returned 'x' as value 2 at s =
local lcem = require "lcem"

local scene = lcem.scene {
  cells = {4, 2},
  terms = { lcem.term("testterm", {}) },
  boundary = { right = { kind = "positioned", curve = function(s, X1, X2) return X1, "x", 0 end } },
}
