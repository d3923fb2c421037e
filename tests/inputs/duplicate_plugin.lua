-- expect: duplicate_plugin.lua:5: energy term 'dup' is declared by two files of the same directory:
-- expect: lcem_energy_dupa.so and
-- expect: lcem_energy_dupb.so
local lcem = require "lcem"
local t = lcem.term("dup", {})
