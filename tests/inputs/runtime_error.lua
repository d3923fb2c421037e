-- expect: runtime_error.lua:4: attempt to perform arithmetic on a nil value
local lcem = require "lcem"

local x = 1 + nil
