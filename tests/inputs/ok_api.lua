-- Not a bad input: the scene API end to end (each call's result checked).
-- args: --quiet
-- exit: 0
local lcem = require "lcem"
local geo = require "lcem.geometry"
assert(lcem.version:match("^%d+%.%d+%.%d+$"))

local t = lcem.term("testterm", { mu_t = 2, n0 = function(X1, X2) return 1, 1 end }, "membrane")
assert(tostring(t):find("lcem.term 'testterm' %(label 'membrane'"))
local scene <close> = lcem.scene {
  size = {10e-3, 4e-3}, cells = "8x4", quadrature = 4, threads = 2, stress_scale = 1,
  terms = { t, lcem.term("testterm", { mu_t = 1, p = 0.5 }, "other") },
  boundary = { left = geo.fixed { kind = "clamped" }, right = geo.line { from = {10e-3, 0, 0}, to = {10e-3, 4e-3, 0} },
               bottom = "free" },
}
assert(tostring(scene):find("8x4 cells, 2 terms %(membrane, other%)"), tostring(scene))
local info = scene:info()
assert(info.cells[1] == 8 and info.cells[2] == 4 and info.elements == 64 and info.nodes == 45)
assert(info.dofs == 3 * info.control_points and info.terms[2] == "other")

-- the flat reference: tr C = 2, so membrane = 0 and other = -p * |A| (n0 = (0, 1), C = I)
local e = scene:evaluate()
assert(math.abs(e.terms.membrane) < 1e-15, e.terms.membrane)
assert(math.abs(e.terms.other + 0.5 * 10e-3 * 4e-3) < 1e-15, e.terms.other)
assert(math.abs(e.total - (e.terms.membrane + e.terms.other)) < 1e-18 and e.admissible)

-- a uniform stretch by 1.1 in X1 (then the constraints put the edges back)
scene:set_configuration(function(X1, X2) return 1.1 * X1, X2, 0 end)
scene:apply_constraints()
local e2 = scene:evaluate()
assert(e2.terms.membrane > 0, e2.terms.membrane)

-- new parameters for a stage, a disabled term
scene:set_term("other", { p = 0 })   -- mu_t = 1 is kept from the term's values
assert(math.abs(scene:evaluate().terms.other - e2.terms.membrane / 2) < 1e-12 * e2.terms.membrane)
scene:set_configuration(nil)
assert(math.abs(scene:evaluate().terms.other) < 1e-15)
scene:enable_term(2, false)
assert(scene:evaluate().terms.other == 0)
scene:enable_term("other", true)

-- a short solve and its result table
local r = scene:solve { backend = "testdescent", options = { step0 = 0.5 }, gtol = 1e-4, max_iter = 3,
                        name = "short", progress = false }
assert(r.status == "max-iterations" or r.status == "converged-gradient", r.status)
assert(r.stage == "short" and r.backend == "testdescent" and r.iterations <= 3 and r.evaluations >= 1)
assert(type(r.energy.total) == "number" and type(r.energy.terms.membrane) == "number" and r.wall_time >= 0)

-- errors raised by methods carry this file's line
local ok, msg = pcall(scene.set_term, scene, "nope", {})
assert(not ok and msg:find("no term labelled 'nope'; the scene has: membrane, other"), msg)
ok, msg = pcall(scene.enable_term, scene, 1, 1)
assert(not ok and msg:find("expects true or false, got 1"), msg)

-- a new stage's boundary (continuation): the clamped left edge becomes an arc
local before = scene:evaluate().total
scene:set_boundary { left = geo.arc { length = 4e-3, angle = math.rad(40), bulge = "up", kind = "clamped" } }
local after = scene:evaluate().total
assert(after ~= before, "the new arc changed nothing")
ok, msg = pcall(scene.set_boundary, scene, { left = geo.arc { length = 5e-3, angle = 1, bulge = "up" } })
assert(not ok and msg:find("ok_api.lua:%d+: boundary 'left': arc length 0.005 differs"), msg)
ok, msg = pcall(scene.set_boundary, scene, { lft = "free" })
assert(not ok and msg:find("unknown key 'lft'"), msg)

scene:close()
assert(tostring(scene) == "lcem.scene (closed)")
ok, msg = pcall(scene.evaluate, scene)
assert(not ok and msg:find("the scene is closed"), msg)
