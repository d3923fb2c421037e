-- A typo in a term's key must fail with the script line and the key.
-- expect: unknown_key.lua:6: term 'testterm': unknown key 'mu_tt' (= 7.9)
-- expect: did you mean 'mu_t'?
local lcem = require "lcem"

local t = lcem.term("testterm", { mu_tt = 7.9 })
