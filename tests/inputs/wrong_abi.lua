-- expect: wrong_abi.lua:4: plugin
-- expect: lcem_energy_wrongabi.so: energy ABI 2, this lcem speaks 1
local lcem = require "lcem"
local t = lcem.term("wrongabi", {})
