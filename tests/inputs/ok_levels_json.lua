-- Not a bad input: coarse-to-fine continuation recorded in the JSON summary.
-- args: --json ok_levels_json.out.json --quiet
-- exit: 0
-- json: "levels": [
-- json: "total_iterations":
-- json: "status": "converged-gradient"
local lcem = require "lcem"
local geo = require "lcem.geometry"
local scene = lcem.scene {
  size = {10e-3, 4e-3}, cells = {8, 4}, levels = 3,
  terms = { lcem.term("testterm", { mu_t = 1.5 }) },
  boundary = { left = geo.fixed { kind = "clamped" }, right = geo.fixed {} },
}
local r = scene:solve { backend = "testdescent", gtol = 1e-6, max_iter = 1000 }
assert(r.status == "converged-gradient", r.status .. ": " .. r.message)
assert(#r.levels == 3 and r.levels[1].cells[1] == 2 and r.levels[1].cells[2] == 1, "levels")
