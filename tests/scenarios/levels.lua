--[[
tests/scenarios/levels.lua - coarse-to-fine continuation (scene:solve{levels = N}).

A small Down-Up (frozen director, nematic reference, 32 x 16 cells) solved
from the paper's initial guess with Newton at levels = 1 and levels = 3
(8x4 -> 16x8 -> 32x16) to gtol 1e-10: the final energies agree to 1e-9
relative, the finest level needs no more Newton iterations than a solve
without continuation, and the result lists the three levels with their
cells, statuses and energies (the coarse levels' energies are those of
their own meshes: finite and different).  The same with the fire backend on
16 x 8 cells (levels 1 and 3: 4x2 -> 8x4 -> 16x8) to gtol 1e-8, with a
looser energy check (1e-7; a gradient method's iteration count is set by
the conditioning of the finest mesh, so none is asserted).  plbfgs with the
multigrid preconditioner (unconstrained model, levels 1 and 3, coarse_gtol
1e-3, as scripts/bench/multigrid.lua runs it): the same energy to 1e-10,
and its timing table consistent with its counts (one cycle per iteration,
the services' times within the final level's wall time).  Also: the
scene's `levels` default, levels = 1 giving one level, and a scene changed
by set_term / enable_term / set_boundary is continued with its current
data (same energy as without continuation), and coarse_gtol: each level
records its gtol (coarse_gtol on the coarse levels, default gtol), a looser
coarse_gtol takes fewer coarse iterations and ends on the same minimum.

    build/core/lcem run tests/scenarios/levels.lua
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local geo = require "lcem.geometry"

local function fail(fmt, ...) error(("levels: " .. fmt):format(...), 2) end

local function params(cells)
  return { model = "frozen", cells = cells, quadrature = 4, prescribed = "positioned", top_bottom = "free",
           reference = "nematic", pressure = 0, pressure_mode = "dead", smoothing = 1e-8, ell = paper.ell,
           threads = 1 }
end

local function check_levels(r, want, what)
  if #r.levels ~= #want then fail("%s: %d levels in the result, expected %d", what, #r.levels, #want) end
  for k, c in ipairs(want) do
    local l = r.levels[k]
    local got = l.cells[1] .. "x" .. l.cells[2]
    if got ~= c then fail("%s: level %d has cells %s, expected %s", what, k, got, c) end
    if l.status ~= "converged-gradient" then fail("%s: level %d (%s) ended %s", what, k, c, l.status) end
    if not (l.energy == l.energy and math.abs(l.energy) < math.huge) then fail("%s: level %d energy %s", what, k, l.energy) end
  end
  local last = r.levels[#r.levels]
  if last.iterations ~= r.iterations then fail("%s: final level %d iterations, result %d", what, last.iterations, r.iterations) end
  if last.energy ~= r.energy.total then fail("%s: final level energy %.17g, result %.17g", what, last.energy, r.energy.total) end
  local sum = 0
  for _, l in ipairs(r.levels) do sum = sum + l.iterations end
  if sum ~= r.total_iterations then fail("%s: total_iterations %d, levels add up to %d", what, r.total_iterations, sum) end
end

local function run(backend, cells, levels, gtol)
  local scene <close> = paper.build("down_up", params(cells))
  local r = scene:solve { backend = backend, gtol = gtol, levels = levels, progress = false, max_time = 300,
                          name = ("%s levels=%d"):format(backend, levels) }
  if r.status ~= "converged-gradient" then fail("%s levels=%d: %s (%s)", backend, levels, r.status, r.message) end
  print(("levels: %-6s %s levels=%d: E = %.15e J, final level %4d iterations, total %4d")
    :format(backend, cells, levels, r.energy.total, r.iterations, r.total_iterations))
  return r
end

local function rel(a, b) return math.abs(a - b) / math.abs(b) end

-- Newton: same minimum, the finest level no harder than without continuation
local n1 = run("newton", "32x16", 1, 1e-10)
local n3 = run("newton", "32x16", 3, 1e-10)
check_levels(n1, { "32x16" }, "newton levels=1")
check_levels(n3, { "8x4", "16x8", "32x16" }, "newton levels=3")
if rel(n3.energy.total, n1.energy.total) > 1e-9 then
  fail("newton: levels=3 energy %.15e vs %.15e (rel. %.1e > 1e-9)", n3.energy.total, n1.energy.total,
       rel(n3.energy.total, n1.energy.total))
end
if n3.iterations > n1.iterations then
  fail("newton: the finest level took %d iterations after continuation, %d without", n3.iterations, n1.iterations)
end
if n3.levels[1].energy == n3.levels[3].energy then fail("newton: the coarse level's energy equals the fine one's") end
for k, l in ipairs(n3.levels) do
  if l.gtol ~= 1e-10 then fail("newton levels=3: level %d gtol %g, expected gtol 1e-10 (coarse_gtol's default)", k, l.gtol) end
end

-- coarse_gtol: the coarse levels stop earlier, the final level at gtol, the same minimum
do
  local scene <close> = paper.build("down_up", params("32x16"))
  local r = scene:solve { backend = "newton", gtol = 1e-10, coarse_gtol = 1e-4, levels = 3, progress = false,
                          max_time = 300, name = "newton coarse_gtol" }
  if r.status ~= "converged-gradient" then fail("coarse_gtol: %s (%s)", r.status, r.message) end
  check_levels(r, { "8x4", "16x8", "32x16" }, "newton coarse_gtol = 1e-4")
  local want = { 1e-4, 1e-4, 1e-10 }
  for k, l in ipairs(r.levels) do
    if l.gtol ~= want[k] then fail("coarse_gtol: level %d gtol %g, expected %g", k, l.gtol, want[k]) end
  end
  local coarse, coarse_full = 0, 0
  for k = 1, 2 do coarse, coarse_full = coarse + r.levels[k].iterations, coarse_full + n3.levels[k].iterations end
  if coarse >= coarse_full then
    fail("coarse_gtol = 1e-4: the coarse levels took %d iterations, %d at gtol 1e-10", coarse, coarse_full)
  end
  if rel(r.energy.total, n1.energy.total) > 1e-9 then
    fail("coarse_gtol: energy %.15e vs %.15e (rel. %.1e > 1e-9)", r.energy.total, n1.energy.total,
         rel(r.energy.total, n1.energy.total))
  end
  print(("levels: newton 32x16 levels=3 coarse_gtol=1e-4: E = %.15e J, coarse levels %d iterations (%d at gtol)")
    :format(r.energy.total, coarse, coarse_full))
end

-- a gradient backend
local f1 = run("fire", "16x8", 1, 1e-8)
local f3 = run("fire", "16x8", 3, 1e-8)
check_levels(f3, { "4x2", "8x4", "16x8" }, "fire levels=3")
if rel(f3.energy.total, f1.energy.total) > 1e-7 then
  fail("fire: levels=3 energy %.15e vs %.15e (rel. %.1e > 1e-7)", f3.energy.total, f1.energy.total,
       rel(f3.energy.total, f1.energy.total))
end

-- the nested start of the multigrid bench (scripts/bench/multigrid.lua): plbfgs
-- with the multigrid preconditioner on the unconstrained model, levels = 3 with
-- a loose coarse_gtol, ends on the plain run's minimum; and the result's
-- timing says where the final level's time went, consistently with its counts
do
  local function mg_run(levels)
    local P = params("32x16")
    P.model = "unconstrained"
    local scene <close> = paper.build("down_up", P)
    local r = scene:solve { backend = "plbfgs", options = { precond = "mg" }, gtol = 1e-10, levels = levels,
                            coarse_gtol = 1e-3, progress = false, max_time = 300 }
    if r.status ~= "converged-gradient" then fail("plbfgs mg levels=%d: %s (%s)", levels, r.status, r.message) end
    local t = r.timing
    local fine = r.levels[#r.levels].wall_time
    local services = t.gradient_time + t.energy_time + t.hessian_time + t.hess_apply_time + t.precond_setup_time
        + t.precond_apply_time + t.review_time
    if not (t.gradients >= r.iterations and t.gradient_time > 0 and services <= fine) then
      fail("plbfgs mg levels=%d: timing %d gradients in %.3g s, services %.3g s of the final level's %.3g s, "
           .. "%d iterations", levels, t.gradients, t.gradient_time, services, fine, r.iterations)
    end
    -- one cycle per iteration (P^-1 g), one set-up at least; no assembly outside the multigrid's
    if t.precond_applies < r.iterations or t.precond_setups < 1 or t.hessians ~= 0 then
      fail("plbfgs mg levels=%d: %d cycles, %d set-ups, %d Hessians for %d iterations", levels, t.precond_applies,
           t.precond_setups, t.hessians, r.iterations)
    end
    if not r.second_order.checked then fail("plbfgs mg levels=%d: the final level was not checked", levels) end
    print(("levels: plbfgs mg 32x16 levels=%d: E = %.15e J, final level %d evaluations (total %d), %d gradients in "
           .. "%.3f s, review %.3f s"):format(levels, r.energy.total, r.evaluations, r.total_evaluations, t.gradients,
                                             t.gradient_time, t.review_time))
    return r
  end
  local m1, m3 = mg_run(1), mg_run(3)
  check_levels(m3, { "8x4", "16x8", "32x16" }, "plbfgs mg levels=3")
  if rel(m3.energy.total, m1.energy.total) > 1e-10 then
    fail("plbfgs mg: levels=3 energy %.15e vs %.15e (rel. %.1e > 1e-10)", m3.energy.total, m1.energy.total,
         rel(m3.energy.total, m1.energy.total))
  end
end

-- the scene's default, and a scene changed after creation: every level sees
-- the current parameters, enabled flags and edge curves
local function changed_scene(cells, levels)
  local P = params(cells)
  P.pressure = 20
  local scene = paper.build("down_up", P)
  if levels then
    -- rebuild with the scene option: same terms and edges, levels as the default
    scene:close()
    local membrane = lcem.term("frozen", { mu_t = paper.mu_t, a = paper.a, beta = paper.beta, n0 = { 0, 1 },
                                           reference = "nematic" }, "membrane")
    local lap = lcem.term("laplacian", { mu_t = paper.mu_t, ell = paper.ell }, "laplacian")
    local pr = lcem.term("pressure", { p = 20, mode = "dead" }, "pressure")
    scene = lcem.scene { size = { paper.l1, paper.l2 }, cells = cells, threads = 1, levels = levels,
                         terms = { membrane, lap, pr },
                         boundary = { left = geo.arc { length = paper.l2, angle = paper.angle, bulge = "down" },
                                      right = geo.arc { length = paper.l2, angle = paper.angle, bulge = "up" } } }
  end
  scene:set_term("laplacian", { ell = 1.5 * paper.ell })
  scene:enable_term("pressure", false)
  scene:set_boundary { right = geo.arc { length = paper.l2, angle = 0.5 * paper.angle, bulge = "up" } }
  return scene
end
local s1 <close> = changed_scene("16x8", nil)
local r1 = s1:solve { backend = "newton", gtol = 1e-10, progress = false }
local s8 <close> = changed_scene("8x4", nil)
local r8 = s8:solve { backend = "newton", gtol = 1e-10, progress = false }
local s3 <close> = changed_scene("16x8", 2)
local r3 = s3:solve { backend = "newton", gtol = 1e-10, progress = false } -- levels = 2 from the scene
check_levels(r3, { "8x4", "16x8" }, "changed scene")
if rel(r3.energy.total, r1.energy.total) > 1e-9 then
  fail("changed scene: levels=2 energy %.15e vs %.15e (rel. %.1e)", r3.energy.total, r1.energy.total,
       rel(r3.energy.total, r1.energy.total))
end
-- the coarse level is the changed problem on 8x4 (stale parameters, flags or
-- curves would give another energy there)
if rel(r3.levels[1].energy, r8.energy.total) > 1e-9 then
  fail("changed scene: level 8x4 energy %.15e, a direct 8x4 solve %.15e", r3.levels[1].energy, r8.energy.total)
end
if r3.energy.terms.pressure ~= 0 then fail("changed scene: the disabled pressure has energy %g", r3.energy.terms.pressure) end
local r3b = s3:solve { backend = "newton", gtol = 1e-10, progress = false, levels = 1 }
check_levels(r3b, { "16x8" }, "levels = 1 overrides the scene's")
print(("levels: changed scene %.15e J (levels 2) vs %.15e J (levels 1): rel. %.1e")
  :format(r3.energy.total, r1.energy.total, rel(r3.energy.total, r1.energy.total)))

-- max_time is the budget of all levels: a spent budget skips the levels left and reports max-time, with the refined point as the result
do
  local scene <close> = paper.build("down_up", params("16x8"))
  local r = scene:solve { backend = "newton", gtol = 1e-10, levels = 3, max_time = 1e-9, progress = false }
  if r.status ~= "max-time" then fail("max_time = 1e-9: status %s, expected max-time", r.status) end
  -- (spent already when the coarsest level is ready to start)
  if r.levels[1].status ~= "skipped" or r.levels[2].status ~= "skipped" or r.levels[3].status ~= "skipped" then
    fail("max_time = 1e-9: level statuses %s, %s, %s", r.levels[1].status, r.levels[2].status, r.levels[3].status)
  end
  if not (r.energy.total == r.energy.total) then fail("max_time = 1e-9: energy %s", r.energy.total) end
end
print("levels: ok")
