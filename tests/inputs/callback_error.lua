-- A runtime error inside a boundary curve, called from C under lua_pcall.
-- expect: callback_error.lua:7: lcem.scene:
-- expect: boundary 'left' (positioned, given at callback_error.lua:10): curve failed at s =
-- expect: callback_error.lua:11: attempt to perform arithmetic on a nil value
local lcem = require "lcem"

local scene = lcem.scene {
  size = {10e-3, 4e-3}, cells = {4, 2},
  terms = { lcem.term("testterm", {}) },
  boundary = { left = { kind = "positioned", where = "callback_error.lua:10",
    curve = function(s, X1, X2) return X1 + nil, s, 0 end } },
}
