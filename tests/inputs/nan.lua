-- expect: nan.lua:4: term 'testterm': 'mu_t' = nan is not a finite number
local lcem = require "lcem"

local t = lcem.term("testterm", { mu_t = 0/0 })
