-- expect: geo_bad_key.lua:5: geo.arc: unknown key 'lenght' (= 0.004)
local lcem = require "lcem"
local geo = require "lcem.geometry"

local b = geo.arc { lenght = 4e-3, angle = 1, bulge = "up" }
