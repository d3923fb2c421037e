-- expect: boundary_curve_type.lua:5: boundary 'left': 'curve' must be a function(s, X1, X2) returning x, y, z, got 3
-- expect: boundary_curve_type.lua:8: boundary 'right': required key 'kind' is missing ("positioned" or "clamped")
local lcem = require "lcem"
local ok, msg = pcall(function()
  lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}) }, boundary = { left = { kind = "positioned", curve = 3 } } }
end)
io.stderr:write(msg, "\n")
lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}) }, boundary = { right = { curve = print } } }
