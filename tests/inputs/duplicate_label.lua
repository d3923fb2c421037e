-- expect: duplicate_label.lua:4: lcem.scene: terms[1] and terms[2] are both labelled 'testterm'
local lcem = require "lcem"
local a, b = lcem.term("testterm", {}), lcem.term("testterm", { mu_t = 2 })
local scene = lcem.scene { cells = {4, 2}, terms = { a, b } }
