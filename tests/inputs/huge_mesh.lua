-- A mesh far beyond what lcem supports is refused before anything is allocated.
-- expect: huge_mesh.lua:5: lcem.scene: mesh cells 100000 x 100000
-- expect: more than the 4000000 lcem supports
local lcem = require "lcem"
local s = lcem.scene { size = {1e-3, 1e-3}, cells = "100000x100000", terms = { lcem.term("testterm", {}) } }
