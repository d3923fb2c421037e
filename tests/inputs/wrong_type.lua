-- expect: wrong_type.lua:4: term 'testterm': 'mu_t' must be a number (N/m), got 'stiff'
local lcem = require "lcem"

local t = lcem.term("testterm", { mu_t = "stiff" })
