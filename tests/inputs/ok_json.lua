-- Not a bad input: a run that succeeds and writes its JSON summary.
-- args: --set n=2 --json ok_json.out.json --quiet
-- exit: 0
-- json: "status": "ok"
-- json: "parameters": {
-- json: "n": 2
-- json: "backend": "testdescent"
-- json: "status": "converged-gradient"
-- json: "testterm":
local lcem = require "lcem"
local geo = require "lcem.geometry"
local P = lcem.parameters { n = { default = 1, doc = "stages", min = 1, max = 5 } }
local scene = lcem.scene {
  size = {10e-3, 4e-3}, cells = {4, 2},
  terms = { lcem.term("testterm", { mu_t = 1.5 }) },
  boundary = { left = geo.fixed { kind = "clamped" }, right = geo.fixed {} },
}
for k = 1, P.n do
  local r = scene:solve { backend = "testdescent", gtol = 1e-6, name = "stage " .. k, max_iter = 1000 }
  assert(r.status == "converged-gradient", r.status .. ": " .. r.message)
end
