-- expect: slope_positioned.lua:4: boundary 'top': 'slope' is given for a positioned edge
local lcem = require "lcem"

local scene = lcem.scene {
  cells = {4, 2},
  terms = { lcem.term("testterm", {}) },
  boundary = { top = { kind = "positioned", curve = function(s, X1, X2) return X1, X2, 0 end,
                       slope = function() return 0, -1, 0 end } },
}
