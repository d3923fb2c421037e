--[[
tests/scenarios/continuation_buckled.lua - pseudo-arclength continuation of
the compressed clamped sheet's straight state in the compression locates
its branch points where the Hessian's eigenvalues cross zero.

    lcem run tests/scenarios/continuation_buckled.lua [--set csv=branch.csv]

The sheet of scripts/study/buckled_sheet.lua (10 x 10 mesh).  Its straight
state stays flat for every compression (the out-of-plane gradient
vanishes there by symmetry), so the branch from compression 0.02 to 0.045
is the straight one, and its branch points are the discrete model's
buckling loads: the compressions where the smallest and the second
eigenvalue of the constrained Hessian change sign (docs/landscape.md
tabulates them).

The reference, independent of the continuation: at fixed compressions the
straight state by the newton backend from the flat map (escape off), its
eigenvalues by scene:stability, and the secant method on lam_j(c) until
the compression changes by less than 1e-9.  Asserted: status "end", two
located branch points and no fold, each within 1 % of the reference (the
measured difference is printed; it is far smaller), the index 0, 1, 2 on
the three stretches of the branch and lam_min's sign with it, the flat
shape (mean_z = 0) and a rising energy along the branch, the CSV with
every point, the same branch to the last bit on 2 assembly threads, and a
branch cut short by max_points that stops with status "max-points" and
still writes its points.

Branch switching (switch_branches = true, in the same run): two branches
leave each branch point, one per side of its null vector.  Those off the
first are the buckled minima, up and down: index 0 and lam_min > 0 on
every point after the branch point, mean_z of opposite signs and the same
energy to 1e-9 (mirror images), the compression rising from the branch
point, and at their last point the same state as the newton backend from
the bump at that compression (energy to 1e-9) with an energy below the
straight state's there.  The bifurcation diagram is written (a PNG file),
and the branches' CSV is reproducible: the run on 2 assembly threads
writes the same bytes.

Then the buckled branch from the up minimum at 0.035 downwards with the
default step control (scale = |to - from|, where the parameter outweighs
the buckling amplitude in the arclength): one fold (the pitchfork's turn)
within 1 % of the first buckling load, no branch point, index 0
throughout, from up (mean_z > 0) to down (mean_z < 0), status
"turned-back".  Without the angle control on the state part of the
tangents a step passes the narrow turn and lands on the straight branch
(docs/landscape.md).
]]

local lcem = require "lcem"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local sheet = dofile(here .. "/../../scripts/study/buckled_sheet.lua")

local P = lcem.parameters {
  csv = { default = "continuation_buckled.csv", doc = "the branch's CSV file" },
}

local function fail(fmt, ...) error(("continuation_buckled: " .. fmt):format(...), 0) end

local c0, c1 = 0.02, 0.045
local function set(scene, c) scene:set_boundary(sheet.boundary(c)) end

local function branch(threads, extra)
  local scene <close> = sheet.scene { compression = c0, cells = 10, threads = threads }
  scene:set_configuration(sheet.flat(c0))
  local o = { parameter = "compression", set = set, from = c0, to = c1, step = 0.05, gtol = 1e-9 }
  for k, v in pairs(extra or {}) do o[k] = v end
  return scene:continuation(o)
end

-- the reference: lam_j (1-based) of the straight state at compression c
local ref_scene <close> = sheet.scene { compression = c0, cells = 10 }
local function lam(c, j)
  set(ref_scene, c)
  ref_scene:set_configuration(sheet.flat(c))
  local r = ref_scene:solve { backend = "newton", gtol = 1e-10, escape = false, second_order = "off", progress = false }
  if r.status ~= "converged-gradient" then fail("newton at compression %g: %s", c, r.status) end
  return ref_scene:stability { k = j }.eigenvalues[j]
end
local function crossing(j, a, b)
  local fa, fb = lam(a, j), lam(b, j)
  if not (fa > 0 and fb < 0) then fail("lam_%d does not change sign in [%g, %g]: %g, %g", j, a, b, fa, fb) end
  for _ = 1, 30 do
    local c = b - fb * (b - a) / (fb - fa)
    if math.abs(c - b) < 1e-9 then return c end
    a, fa, b, fb = b, fb, c, lam(c, j)
  end
  fail("the secant for lam_%d did not converge", j)
end
local ref = { crossing(1, 0.025, 0.03), crossing(2, 0.038, 0.043) }

local png = P.csv:gsub("%.csv$", "") .. ".png"
local r = branch(1, { csv = P.csv, switch_branches = true, png = png, diagram = "mean_z" })
print(("continuation: %d points, status %s, %d corrector iterations, %d evaluations, %.2f s")
  :format(#r, r.status, r.newton_iterations, r.evaluations, r.wall_time))
for k, q in ipairs(r) do
  print(("%2d %-12s c = %.9f  s = %.4f  E = %.10e J  index %d  lam_min %.4e N/m^3  mean_z %.1e m")
    :format(k, q.kind, q.parameter, q.s, q.energy.total, q.index, q.lam_min, q.mean_z))
end
if r.status ~= "end" then fail("status %s, expected end", r.status) end
if #r.folds ~= 0 then fail("%d folds on the branches", #r.folds) end
if #r.branch_points ~= 2 then fail("%d branch points, expected 2", #r.branch_points) end
if r.branches[1].status ~= "end" then fail("the first branch: status %s", r.branches[1].status) end
local first = {}
for _, q in ipairs(r) do
  if q.branch == 1 then first[#first + 1] = q end
end
if #first ~= r.branches[1].points then fail("branch 1: %d points, branches[1].points = %d", #first, r.branches[1].points) end
for j = 1, 2 do
  local got, want = r.branch_points[j], ref[j]
  print(("branch point %d: continuation %.9f, eigenvalue crossing %.9f, relative difference %.2e")
    :format(j, got, want, math.abs(got - want) / want))
  if not (math.abs(got - want) <= 0.01 * want) then
    fail("branch point %d at compression %.9f, the eigenvalue crossing at %.9f (more than 1 %% apart)", j, got, want)
  end
end

-- along the branch: the index by stretch, lam_min's sign, flat, energy rising
local last = -math.huge
for k, q in ipairs(first) do
  if q.kind == "regular" or q.kind == "start" then
    local want = q.parameter < r.branch_points[1] and 0 or q.parameter < r.branch_points[2] and 1 or 2
    if q.index ~= want then fail("point %d at c = %.6f: index %d, expected %d", k, q.parameter, q.index, want) end
    if (want == 0) ~= (q.lam_min > 0) then fail("point %d: lam_min %.4e with index %d", k, q.lam_min, q.index) end
  end
  if math.abs(q.mean_z) > 1e-12 then fail("point %d: mean_z = %.3e m, not flat", k, q.mean_z) end
  if not (q.energy.total > last) then fail("point %d: the energy does not rise with the compression", k) end
  if q.energy.gnorm > 1e-9 then fail("point %d: gnorm %.3e above gtol", k, q.energy.gnorm) end
  last = q.energy.total
end

-- the CSV: a header and every point, the branch points marked
local function csv_rows(path)
  local fh = io.open(path, "r")
  if not fh then fail("'%s' was not written", path) end
  local rows, header = {}, fh:read("l")
  for line in fh:lines() do rows[#rows + 1] = line end
  fh:close()
  return header, rows
end
local header, rows = csv_rows(P.csv)
if not header:find("^k,kind,compression,s,dcompression_ds,energy_total,energy_membrane,energy_bending,") then
  fail("CSV header '%s'", header)
end
if #rows ~= #r then fail("the CSV has %d rows, the branches %d points", #rows, #r) end
if not header:find(",branch$") then fail("CSV header '%s' does not end with the branch column", header) end
local marked = 0
for k, line in ipairs(rows) do
  marked = marked + (line:find(",branch%-point,") and 1 or 0)
  if not line:find("," .. r[k].branch .. "$") then fail("CSV row %d '%s': not on branch %d", k, line, r[k].branch) end
end
if marked ~= 2 then fail("the CSV marks %d branch points", marked) end

-- the switched branches off the first branch point: the buckled minima, up and down
if #r.branches ~= 5 then fail("%d branches, expected 5 (two off each branch point)", #r.branches) end
local buckled = {}
for b = 2, 3 do
  local br = r.branches[b]
  if br.parent ~= 1 or br.from_parameter ~= r.branch_points[1] or br.status ~= "end" then
    fail("branch %d: parent %s, from %s, status %s; expected 1, %.9f, end", b, tostring(br.parent),
      tostring(br.from_parameter), br.status, r.branch_points[1])
  end
  local pts = {}
  for _, q in ipairs(r) do
    if q.branch == b then pts[#pts + 1] = q end
  end
  if #pts < 3 or #pts ~= br.points then fail("branch %d: %d points", b, #pts) end
  for k = 2, #pts do
    local q = pts[k]
    if q.index ~= 0 or not (q.lam_min > 0) or not (q.parameter > pts[k - 1].parameter) then
      fail("branch %d point %d at c = %.6f: index %d, lam_min %.4e: not a buckled minimum rising in c", b, k,
        q.parameter, q.index, q.lam_min)
    end
    if q.energy.gnorm > 1e-9 then fail("branch %d point %d: gnorm %.3e above gtol", b, k, q.energy.gnorm) end
  end
  buckled[b - 1] = pts
end
local up, down = buckled[1], buckled[2]
if #up ~= #down then fail("the two buckled branches have %d and %d points", #up, #down) end
if up[#up].mean_z < 0 then up, down = down, up end
for k = 2, #up do
  local a, b = up[k], down[k]
  if not (a.mean_z > 1e-3 * sheet.l and b.mean_z < -1e-3 * sheet.l) or
     math.abs(a.energy.total - b.energy.total) > 1e-9 * a.energy.total or a.parameter ~= b.parameter then
    fail("buckled point %d: mean_z %.3e / %.3e m, E %.12e / %.12e J, c %.12g / %.12g: not mirror images", k,
      a.mean_z, b.mean_z, a.energy.total, b.energy.total, a.parameter, b.parameter)
  end
end
do -- the last buckled point is the newton backend's minimum from the bump at its compression
  local q = up[#up]
  local sc <close> = sheet.scene { compression = q.parameter, cells = 10 }
  sc:set_configuration(sheet.bump(q.parameter))
  local s = sc:solve { backend = "newton", gtol = 1e-10, progress = false }
  local straight = (function()
    set(ref_scene, q.parameter)
    ref_scene:set_configuration(sheet.flat(q.parameter))
    return ref_scene:solve { backend = "newton", gtol = 1e-10, escape = false, second_order = "off",
                             progress = false }.energy.total
  end)()
  print(("buckled branch at c = %.6f: E = %.12e J, newton from the bump %.12e J, straight %.12e J")
    :format(q.parameter, q.energy.total, s.energy.total, straight))
  if s.status ~= "converged-gradient" or math.abs(s.energy.total - q.energy.total) > 1e-9 * q.energy.total then
    fail("the buckled branch's last point (E = %.12e J) is not newton's minimum (%s, E = %.12e J)", q.energy.total,
      s.status, s.energy.total)
  end
  if not (q.energy.total < straight) then fail("the buckled state is not below the straight one") end
end
local fh = io.open(png, "rb")
local sig = fh and fh:read(8)
if fh then fh:close() end
if sig ~= "\137PNG\r\n\26\n" then fail("the diagram '%s' is not a PNG file", png) end

-- 2 threads: the same branches, the same CSV bytes (the diagram is reproducible)
local csv2 = P.csv:gsub("%.csv$", "") .. "_2threads.csv"
local r2 = branch(2, { csv = csv2, switch_branches = true })
if #r2 ~= #r then fail("2 threads: %d points, 1 thread: %d", #r2, #r) end
for k = 1, #r do
  if r2[k].parameter ~= r[k].parameter or r2[k].energy.total ~= r[k].energy.total then
    fail("2 threads: point %d at c = %.17g, E = %.17g J; 1 thread: %.17g, %.17g J", k, r2[k].parameter,
      r2[k].energy.total, r[k].parameter, r[k].energy.total)
  end
end
local function bytes(path)
  local f = io.open(path, "rb")
  if not f then fail("'%s' was not written", path) end
  local t = f:read("a")
  f:close()
  return t
end
if bytes(csv2) ~= bytes(P.csv) then fail("the CSV on 2 threads differs from the one on 1 thread") end

-- cut short: a status, and the points found so far in the CSV
local short_csv = P.csv:gsub("%.csv$", "") .. "_short.csv"
local r3 = branch(1, { max_points = 3, csv = short_csv })
if r3.status ~= "max-points" or #r3 ~= 3 then fail("max_points = 3: status %s, %d points", r3.status, #r3) end
local _, short = csv_rows(short_csv)
if #short ~= 3 then fail("max_points = 3: the CSV has %d rows", #short) end
-- the buckled branch, downwards in the compression from the up minimum: it
-- turns at the pitchfork (a fold in the compression at the first buckling
-- load) and comes back as its mirror image, the down minimum.  The
-- default scale and step control: the parameter outweighs the buckling
-- amplitude in the arclength, and the angle control must keep the steps
-- on the narrow turn.
do
  local scene <close> = sheet.scene { compression = 0.035, cells = 10 }
  scene:set_configuration(sheet.bump(0.035))
  local s = scene:solve { backend = "newton", gtol = 1e-10, progress = false }
  if s.status ~= "converged-gradient" then fail("newton from the bump at 0.035: %s", s.status) end
  local rf = scene:continuation { parameter = "compression", set = set, from = 0.035, to = c0, gtol = 1e-9 }
  print(("buckled branch: %d points, status %s, folds at %s"):format(#rf, rf.status,
    table.concat(rf.folds, ", ")))
  if rf.status ~= "turned-back" then fail("buckled branch: status %s, expected turned-back", rf.status) end
  if #rf.folds ~= 1 or #rf.branch_points ~= 0 then
    fail("buckled branch: %d folds and %d branch points, expected one fold", #rf.folds, #rf.branch_points)
  end
  print(("fold: continuation %.9f, eigenvalue crossing %.9f, relative difference %.2e")
    :format(rf.folds[1], ref[1], math.abs(rf.folds[1] - ref[1]) / ref[1]))
  if not (math.abs(rf.folds[1] - ref[1]) <= 0.01 * ref[1]) then
    fail("the buckled branch turns at %.9f, the first buckling load is %.9f", rf.folds[1], ref[1])
  end
  if not (rf[1].mean_z > 1e-3 * sheet.l and rf[#rf].mean_z < -1e-3 * sheet.l) then
    fail("buckled branch: mean_z %.3e m at the start, %.3e m at the end: not up to down", rf[1].mean_z,
      rf[#rf].mean_z)
  end
  for k, q in ipairs(rf) do
    if q.kind ~= "fold" and (q.index ~= 0 or not (q.lam_min > 0)) then
      fail("buckled branch: point %d at c = %.6f has index %d, lam_min %.4e: not a minimum", k, q.parameter, q.index,
        q.lam_min)
    end
  end
end
print("continuation_buckled: ok")
