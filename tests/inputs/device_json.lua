-- args: --json /dev/null
-- expect: cannot write JSON summary '/dev/null': it is a character device; lcem writes only regular files
local lcem = require "lcem"
local x = 1
