-- expect: out_of_range.lua:4: term 'testterm': 'p' = 2 is out of range [-1, 1]
local lcem = require "lcem"

local t = lcem.term("testterm", { p = 2 })
