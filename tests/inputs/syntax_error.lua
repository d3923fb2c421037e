-- expect: syntax_error.lua:6:
-- expect: expected
local lcem = require "lcem"

local t = lcem.term("testterm", { mu_t = 1
local x = 2
