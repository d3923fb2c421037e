-- args: --set angle=200
-- expect: set_range.lua:4: --set angle=200: 200 is above the maximum 180
local lcem = require "lcem"
local P = lcem.parameters {
  angle = { default = 80.0, doc = "opening angle (degrees)", min = 0, max = 180 },
}
