-- mu_t must be > 0 (MIN_OPEN): 0 is refused.
-- expect: open_range.lua:5: term 'testterm': 'mu_t' = 0 is out of range (0, inf]
local lcem = require "lcem"

local t = lcem.term("testterm", { mu_t = 0 })
