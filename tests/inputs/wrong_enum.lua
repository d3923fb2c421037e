-- expect: wrong_enum.lua:4: term 'testterm': 'mode' = 'nematc' is not one of 'isotropic', 'nematic'
local lcem = require "lcem"

local t = lcem.term("testterm", { mode = "nematc" })
