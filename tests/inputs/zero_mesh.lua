-- A mesh with no cells is refused with the offending value.
-- expect: zero_mesh.lua:4: lcem.scene: 'cells' = 0x4: each count must be in [1, 100000]
local lcem = require "lcem"
local s = lcem.scene { size = {1e-3, 1e-3}, cells = "0x4", terms = { lcem.term("testterm", {}) } }
