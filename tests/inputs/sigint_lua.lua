-- SIGINT while the script itself runs (no solve): stops at the next Lua
-- instruction, the JSON summary says "interrupted", exit code 130.
-- sigint: 1
-- args: --json sigint_lua.out.json --quiet
-- exit: 130
-- expect: lcem: sigint_lua.lua:11: interrupted by SIGINT
-- json: "status": "interrupted"
local lcem = require "lcem"
local n = 0
while true do
  n = n + 1
end
