-- expect: stability_k.lua:4: scene:stability: 'k' = 0 is out of range [1, 20] (how many of the smallest eigenvalues)
local lcem = require "lcem"
local scene = lcem.scene { cells = {4, 2}, terms = { lcem.term("testterm", {}) } }
scene:stability { k = 0 }
