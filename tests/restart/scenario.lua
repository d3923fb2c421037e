-- tests/restart/scenario.lua - a Down-Up stage slow enough to interrupt
-- (dynrelax at 40x16), for the checkpoint/restart test (run.sh).
local paper = require "lcem.paper"
local P = paper.declare("down_up")
P.model, P.reference, P.figures = "frozen", "nematic", false
local scene = paper.build("down_up", P)
local r = scene:solve { backend = P.backend, gtol = P.gtol, name = "relax", progress = false }
print(("restart-test: %s after %d iterations, energy %.17g J"):format(r.status, r.iterations, r.energy.total))
assert(r.status == "converged-gradient", r.status)
