-- A table constructor spanning lines reports the line of the call (Lua
-- keeps no line per table field).
-- expect: unknown_key_multiline.lua:6: term 'testterm': unknown key 'mu_tt' (= 7.9)
local lcem = require "lcem"

local t = lcem.term("testterm", {
  p = 0.5,
  mu_tt = 7.9,
})
