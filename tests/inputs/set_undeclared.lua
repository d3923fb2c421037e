-- A --set for a scenario that declares no parameters is an error, not ignored.
-- args: --set cells=10x4
-- expect: --set cells=10x4: the scenario declares no parameters
local lcem = require "lcem"
local x = 1
