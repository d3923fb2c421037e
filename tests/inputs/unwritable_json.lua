-- args: --json /nonexistent-lcem-dir/out.json
-- expect: cannot write JSON summary '/nonexistent-lcem-dir/out.json'
local lcem = require "lcem"
local x = 1
