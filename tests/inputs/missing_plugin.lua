-- expect: missing_plugin.lua:4: no energy term 'frozn' (searched:
-- expect: known:
local lcem = require "lcem"
local t = lcem.term("frozn", { mu_t = 1 })
