-- expect: zero_director.lua:4: term 'testterm': 'n0' = {0, 0} is the zero vector
local lcem = require "lcem"

local t = lcem.term("testterm", { n0 = {0, 0} })
