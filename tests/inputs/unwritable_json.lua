-- args: --json /dev/null/out.json
-- expect: cannot write JSON summary: '/dev/null' exists and is a character device, not a directory
local lcem = require "lcem"
local x = 1
