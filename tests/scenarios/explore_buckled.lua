--[[
tests/scenarios/explore_buckled.lua - deflation finds the three equilibria
of a compressed sheet: buckled up, buckled down, and the straight saddle,
for the deflation powers 2 and 1.

    lcem run tests/scenarios/explore_buckled.lua [--set compression=0.035]

The sheet of scripts/study/buckled_sheet.lua: a square l x l of the frozen
membrane with bending (laplacian), every edge clamped on the square
compressed along X1, x = ((1 - compression) X1, X2, 0) along each edge.

Why compression = 0.035: the straight (flat) equilibrium's two smallest
eigenvalues on this 10 x 10 mesh, by scene:stability at the flat state
(with the clamped slopes (1 - c) e1 on left and right, consistent with the
compressed bottom and top at the corners, it is the affine map itself)
(N/m^3):

    c        0.025    0.028    0.0285   0.030    0.035    0.040    0.041
    lam_1    3.16e4   9.97e3   6.31e3  -4.75e3  -4.26e4  -8.23e4  -9.05e4
    lam_2    3.16e5   2.63e5   2.55e5   2.28e5   1.37e5   4.36e4   2.45e4

so the straight state has index 1 for c from about 0.0294 to 0.0423
(docs/landscape.md has the table).  0.035 lies inside, with |lam_1|
and lam_2 both far from zero: the two buckled minima exist (lam_1 < 0),
and the second mode, whose crossing would add an asymmetric pair of
equilibria, is still stable.

scene:explore starts from ONE configuration (a small upward bump), runs
Newton, then deflated Newton from the same start, then deflated Newton
from every equilibrium found perturbed along +- its two lowest eigenvectors
(modes = 2); it must return the three, and nothing else within
max_solutions = 4 (the last run must fail).  Plain deflated Newton from the
one start need not suffice: from a start outside a minimum found first the
deflation pushes the iterate away from it, outwards, to infinity (before
the corners' slopes were made consistent it missed one at p = 2 here);
from the straight saddle perturbed along its unstable mode it falls to a
minimum.  max_distance = 0.1: the three lie within a deflation
distance of about 0.01 of each other, so a run 0.1 away from its start has left
them (the default, 1, only costs iterations).

Checked for p = 2 and p = 1: up/down symmetry (energy per term to 1e-9,
the mean out-of-plane displacement opposite), the index and the sign of
lam_min, the saddle's mean_z = 0 and its energy above the minima, the
same three for both powers (energies to 1e-9); modes = 0 with mirror =
true (the start's mirror image as the second start) finds them too; the
"newton" backend from a bump ends in one of them with the same energy (an
independent solver), and with backend = "newton" its end point comes
first.  Each equilibrium's VTU file is written and read back, and a scene
assembled on 2 threads finds the same equilibria, for both powers, to the
last bit.
]]

local lcem = require "lcem"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local sheet = dofile(here .. "/../../scripts/study/buckled_sheet.lua")

local P = lcem.parameters {
  compression = { default = 0.035, min = 0.0, max = 0.1, doc = "the right edge moves in by this x l" },
  shift = { default = 1, min = 1e-6, max = 1e6, doc = "the deflation shift" },
  output = { default = "explore_buckled_out", doc = "the directory for the VTU files (created)" },
}

local l = sheet.l
local eps = P.compression

local function fail(fmt, ...) error(("explore_buckled: " .. fmt):format(...), 0) end
local function close(a, b, tol, what)
  if not (math.abs(a - b) <= tol * math.max(math.abs(a), math.abs(b))) then
    fail("%s: %.17g vs %.17g (relative tol %g)", what, a, b, tol)
  end
end

local function make_scene(threads) return sheet.scene { compression = eps, cells = 10, threads = threads } end
local scene <close> = make_scene(1)

-- one start: uniformly compressed, with a small upward bump
local bump = sheet.bump(eps)

local dir = P.output -- created by scene:explore

local function explore(sc, power, extra)
  local opts = {
    starts = { bump }, max_solutions = 4, deflation = { power = power, shift = P.shift },
    gtol = 1e-10, eigenvalues = 4, max_distance = 0.1, -- gtol 1e-10: the energy per term to 1e-9

  }
  for k, v in pairs(extra or {}) do opts[k] = v end
  return sc:explore(opts)
end

local function report(res, what)
  print(("%s, compression = %.5f: %d equilibria, %d runs, %d Newton iterations, %.2f s")
    :format(what, eps, #res, #res.runs, res.newton_iterations, res.wall_time))
  print("| k | found by | origin | deflated | energy (J) | membrane (J) | bending (J) | lam_min (N/m^3) | index | mean z (m) |")
  print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
  for k, q in ipairs(res) do
    local origin = q.origin == "mode" and ("%d %+d x mode %d"):format(q.from, q.sign, q.mode) or q.origin
    print(("| %d | %s | %s | %d | %.12e | %.12e | %.12e | %.6e | %d | %.6e |"):format(k, q.found_by, origin,
      q.deflated, q.energy.total, q.energy.terms.membrane, q.energy.terms.bending, q.lam_min, q.index, q.mean_z))
  end
  for i, u in ipairs(res.runs) do
    local origin = u.origin == "mode" and ("equilibrium %d %+d x mode %d"):format(u.from, u.sign, u.mode)
      or ("%s %d"):format(u.origin, u.start)
    print(("run %d: %s, %d deflated, %s after %d iterations (gnorm %.3e)")
      :format(i, origin, u.deflated, u.stop, u.iterations, u.gnorm))
  end
end

-- the three, sorted into up, down, saddle by the shape measure and the index
local function three(res, what)
  if #res ~= 3 then fail("%s: %d equilibria found, expected 3 (up, down, straight)", what, #res) end
  local last = res.runs[#res.runs]
  if last.stop == "converged" then fail("%s: the last run converged: a 4th equilibrium was not ruled out", what) end
  local up, down, saddle
  for _, q in ipairs(res) do
    if not q.stability_ok then fail("%s: an eigenpair did not converge", what) end
    if q.energy.gnorm > 1e-9 then fail("%s: gnorm %.3e above gtol", what, q.energy.gnorm) end
    if q.index == 0 then
      if q.mean_z > 0 then up = q else down = q end
    else
      saddle = q
    end
  end
  if not (up and down and saddle) then fail("%s: expected one up minimum, one down minimum and one saddle", what) end
  -- minima: index 0, lam_min > 0; mirror images of each other
  for _, q in ipairs({ up, down }) do
    if not (q.lam_min > 0) then fail("%s: a minimum has lam_min = %.6e", what, q.lam_min) end
  end
  close(up.energy.total, down.energy.total, 1e-9, what .. ": up/down total energy")
  close(up.energy.terms.membrane, down.energy.terms.membrane, 1e-9, what .. ": up/down membrane energy")
  close(up.energy.terms.bending, down.energy.terms.bending, 1e-9, what .. ": up/down bending energy")
  close(up.mean_z, -down.mean_z, 1e-6, what .. ": up/down mean z")
  if not (up.mean_z > 1e-3 * l) then fail("%s: the up state's mean z %.4e m is not buckled", what, up.mean_z) end
  -- the straight state: a saddle of index 1, flat, above the minima
  if saddle.index ~= 1 or saddle.index_at_least then
    fail("%s: the straight state has index %d, expected 1", what, saddle.index)
  end
  if not (saddle.lam_min < 0) then fail("%s: the saddle has lam_min = %.6e", what, saddle.lam_min) end
  if math.abs(saddle.mean_z) > 1e-9 * l then fail("%s: the saddle's mean z = %.3e m is not 0", what, saddle.mean_z) end
  if not (saddle.energy.total > up.energy.total * (1 + 1e-6)) then
    fail("%s: the saddle's energy %.12e J is not above the minima's %.12e J", what, saddle.energy.total,
      up.energy.total)
  end
  return { up = up, down = down, saddle = saddle }
end

local function same_three(a, b, what)
  for _, k in ipairs { "up", "down", "saddle" } do
    close(a[k].energy.total, b[k].energy.total, 1e-9, what .. ": " .. k .. " energy")
    close(a[k].lam_min, b[k].lam_min, 1e-6, what .. ": " .. k .. " lam_min")
  end
end

scene:set_configuration(bump)
local before = scene:evaluate().total
local found = {}
for _, power in ipairs { 2, 1 } do
  local res = explore(scene, power, power == 2 and { output = dir } or nil)
  report(res, ("p = %d"):format(power))
  found[power] = { res = res, three = three(res, ("p = %d"):format(power)) }
end
if scene:evaluate().total ~= before then fail("scene:explore changed the scene's configuration") end
same_three(found[2].three, found[1].three, "p = 1 vs p = 2")

-- the mirror image of the start instead of the perturbed equilibria
do
  local res = explore(scene, 2, { modes = 0, mirror = true })
  report(res, "modes = 0, mirror = true")
  same_three(found[2].three, three(res, "mirror"), "mirror vs modes")
  local mirrored = 0
  for _, u in ipairs(res.runs) do mirrored = mirrored + (u.origin == "mirror" and 1 or 0) end
  if mirrored < 1 then fail("mirror: no run from the mirrored start") end
end

-- an independent solver from the same start ends in one of them
scene:set_configuration(bump)
local r = scene:solve { backend = "newton", gtol = 1e-10, progress = false }
if r.status ~= "converged-gradient" and r.status ~= "saddle" then fail("newton from the bump: %s", r.status) end
local t = found[2].three
local nearest = math.min(math.abs(r.energy.total - t.up.energy.total), math.abs(r.energy.total - t.saddle.energy.total))
if not (nearest <= 1e-9 * r.energy.total) then
  fail("the newton backend's end point %.12e J is none of the explored equilibria", r.energy.total)
end

-- with a backend: its end point from the start comes first
local res2 = explore(scene, 2, { max_solutions = 3, backend = "newton" })
if #res2 ~= 3 then fail("with the newton backend: %d equilibria, expected 3", #res2) end
if res2[1].found_by ~= "backend" then fail("with the newton backend: the first equilibrium is %s", res2[1].found_by) end
close(res2[1].energy.total, r.energy.total, 1e-9, "explore's backend end point vs the newton backend")
local seen = { [0] = 0, [1] = 0 }
for _, q in ipairs(res2) do seen[q.index] = (seen[q.index] or 0) + 1 end
if seen[0] ~= 2 or seen[1] ~= 1 then fail("with the newton backend: not two minima and one saddle") end

-- two assembly threads: the same equilibria to the last bit, both powers
do
  local scene2 <close> = make_scene(2)
  for _, power in ipairs { 2, 1 } do
    local res, res3 = found[power].res, explore(scene2, power)
    if #res3 ~= #res or #res3.runs ~= #res.runs then
      fail("p = %d, 2 threads: %d equilibria in %d runs, 1 thread: %d in %d", power, #res3, #res3.runs, #res,
        #res.runs)
    end
    for k = 1, #res do
      if res3[k].energy.total ~= res[k].energy.total or res3[k].lam_min ~= res[k].lam_min then
        fail("p = %d, 2 threads: equilibrium %d has energy %.17g J, lam_min %.17g; 1 thread: %.17g J, %.17g", power,
          k, res3[k].energy.total, res3[k].lam_min, res[k].energy.total, res[k].lam_min)
      end
    end
    for i = 1, #res.runs do
      if res3.runs[i].iterations ~= res.runs[i].iterations or res3.runs[i].gnorm ~= res.runs[i].gnorm then
        fail("p = %d, 2 threads: run %d differs", power, i)
      end
    end
  end
end

-- the VTU files
for k, q in ipairs(found[2].res) do
  local fh = io.open(q.vtu, "r")
  if not fh then fail("equilibrium %d: '%s' was not written", k, q.vtu) end
  local text = fh:read("a")
  fh:close()
  if not text:find("<VTKFile", 1, true) then fail("'%s' is not a VTU file", q.vtu) end
end
-- scene:perturb: the same seed gives the same start (on 1 and 2 threads), another seed another
-- one; newton from the straight saddle perturbed ends in one of the two buckled minima
do
  local s1 <close> = make_scene(1)
  local s2 <close> = make_scene(2)
  local function perturbed(sc, seed)
    sc:set_configuration(sheet.flat(eps))
    sc:perturb { seed = seed, size = 1e-3 }
    return sc:evaluate().total
  end
  local flat = (function()
    s1:set_configuration(sheet.flat(eps))
    return s1:evaluate().total
  end)()
  local e1, e1b, e1t2, e2 = perturbed(s1, 1), perturbed(s1, 1), perturbed(s2, 1), perturbed(s1, 2)
  if e1 ~= e1b or e1 ~= e1t2 then fail("perturb seed 1: energies %.17g, %.17g, %.17g (2 threads) J", e1, e1b, e1t2) end
  if e1 == e2 or e1 == flat then fail("perturb: seeds 1 and 2 give %.17g and %.17g J (flat %.17g J)", e1, e2, flat) end
  local minima = {}
  for _, q in ipairs(found[2].res) do
    if q.index == 0 then minima[#minima + 1] = q end
  end
  for seed = 1, 3 do
    perturbed(s1, seed)
    local r = s1:solve { backend = "newton", gtol = 1e-9, progress = false }
    local hit = false
    for _, q in ipairs(minima) do
      hit = hit or math.abs(r.energy.total - q.energy.total) <= 1e-9 * q.energy.total
    end
    print(("perturb seed %d: newton ends at E = %.12e J (%s)"):format(seed, r.energy.total, r.status))
    if r.status ~= "converged-gradient" or not hit then
      fail("perturb seed %d: newton from the perturbed saddle ends %s at %.12e J, not a buckled minimum", seed,
        r.status, r.energy.total)
    end
  end
end
print("explore_buckled: ok")
