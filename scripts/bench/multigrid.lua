--[[
scripts/bench/multigrid.lua - speed against error of the backends with and
without the multigrid preconditioner on the paper's unconstrained Down-Up case
(nematic reference, positioned edges, top/bottom free, quadrature 4, from the
two arcs blended in X1: share/lcem/paper.lua's defaults).  Issue 21, points 5
and 6.  Measures, asserts nothing; prints Markdown (docs/multigrid.md is made
of its output by tools/make_docs_multigrid.sh).

    build/core/lcem run scripts/bench/multigrid.lua --quiet \
      [--set cells=100x40,200x80] [--set runs=plbfgs,plbfgs:precond=mg,newtonkrylov] \
      [--set title=...]

`runs`: comma-separated backend[:key=value:key=value...] (backend options;
the keys `levels` and `coarse_gtol` are scene:solve's own instead: levels = N
> 1 is a nested start, the same backend on cells / 2^(N-1) ... cells / 2 to
coarse_gtol first, each prolonged exactly to the next, the second-order check
being the final level's only).
Per mesh, first a gradient probe: `lbfgs` stopped after `probe_evals`
evaluations (no second-order check); its t_g, the time of one energy +
gradient evaluation, is printed above the table.  Every t_g here is a
solve's own evaluation clock: scene:solve's timing.gradient_time /
timing.gradients, the wall time spent inside the gradient evaluations alone
(not the backend's vector work, not the set-up or the check after the run);
the CPU time of one gradient likewise (timing.gradient_cpu).  A run's
gradient equivalents divide by the t_g of that run itself (its final level's
gradients: measured in the same minutes as the run, which on a shared
machine matters more than anything else; the last column but one of the
time table shows it).  Then every run to `gtol`; from its
history CSV the wall time and the evaluations at which its relative energy
error |E - E_ref| / |E_ref| first fell below 1e-3, 1e-6 and 1e-9, where E_ref is
the lowest final energy of the mesh's runs that converged.  The history's
times are shifted by timing.history_start, the time from the call's start to
the final level's clock start: the problem's set-up (its Hessian pattern)
and, with levels > 1, the coarse levels and the transfers, which therefore
count ("evaluations to 1e-6" are the final level's; the coarse ones are
given apart).  "Gradient
equivalents" = time to 1e-6 / t_g: the machine-independent cost (issue 21's
target: <= 80 at 400x160).  "CPU gradient equivalents": the whole run's CPU
time (os.clock: all threads of the process, coarse levels included) / the
run's CPU time per gradient, which other processes on a loaded machine inflate far less than
wall times (they take turns on the cores, not CPU time).  The solve's time includes every set-up (the
factorisation, the multigrid hierarchy); it does not include building the
scene.  Under each table, where each run's time went (scene:solve's
timing, the final level's whole run to gtol): the host services timed
around their calls, the backend's own work (the rest of its run: line
search logic, vector operations, its own factorisations) and the reviews
after it (the second-order check).  Peak memory: the process's VmHWM after the mesh's runs (one process
for all runs given: the largest of them, plus the scene).  The load average
(/proc/loadavg) before and after each mesh is printed: the machine may be
shared, and only times measured within minutes of each other compare.
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local runs = require "lcem.runs"

local A = lcem.parameters {
  cells = { default = "100x40,200x80", doc = "comma-separated meshes nx x ny" },
  runs = { default = "plbfgs,plbfgs:precond=mg,newtonkrylov,newton,petsc",
           doc = "comma-separated backend[:key=value...] runs" },
  gtol = { default = 1e-9, min = 0, doc = "stopping rule of every run (relative gradient norm)" },
  max_time = { default = 300.0, min = 0, doc = "wall-time limit per run (s)" },
  probe_evals = { default = 20, min = 2, max = 1000, doc = "evaluations of the gradient probe" },
  threads = { default = 0, min = 0, max = 64, doc = "assembly threads (0 = all cores)" },
  title = { default = "", doc = "heading of the tables ('' = none)" },
  points = { default = "", doc = "file that collects (run, unknowns, time and gradient equivalents to 1e-6) "
                                 .. "across invocations: appended to, and the growth table is fitted over all "
                                 .. "its points ('' = this invocation's only)" },
  fit_only = { default = false, doc = "only print the growth table of `points` (no runs)" },
}

local ERRS = { 1e-3, 1e-6, 1e-9 }

local function fail(fmt, ...) error(("multigrid bench: " .. fmt):format(...), 0) end

local split = runs.split

local function params(cells)
  return { model = "unconstrained", cells = cells, quadrature = 4, prescribed = "positioned", top_bottom = "free",
           reference = "nematic", pressure = 0, pressure_mode = "dead", smoothing = 1e-8, ell = paper.ell,
           threads = A.threads }
end

local function first_field(path, pattern)
  local fh = io.open(path, "r")
  if not fh then return nil end
  local v
  for line in fh:lines() do
    v = v or line:match(pattern)
  end
  fh:close()
  return v
end

local function loadavg() return first_field("/proc/loadavg", "^(%S+)") or "n/a" end
local function vmhwm_mb()
  local kb = first_field("/proc/self/status", "^VmHWM:%s*(%d+)")
  return kb and tonumber(kb) / 1024 or nil
end

-- {t = wall_s, n = evaluations, e = energy_J} of every history row, t
-- shifted by t_off (s: the coarse levels before the history's level)
local function history(path, t_off)
  local fh = io.open(path, "r")
  if not fh then fail("history '%s' was not written", path) end
  fh:read("l")
  local rows = {}
  for line in fh:lines() do
    local f = split(line, ",")
    rows[#rows + 1] = { n = tonumber(f[3]), t = tonumber(f[4]) + t_off, e = tonumber(f[5]) }
  end
  fh:close()
  return rows
end

-- scene:solve's own keys in a run spec (the rest are the backend's)
local SOLVE_KEYS = { levels = true, coarse_gtol = true }

local function solve(cells, backend, opts, hist, extra)
  local scene = paper.build("down_up", params(cells))
  local info = scene:info()
  local c0 = os.clock()
  local o = { backend = backend, options = {}, gtol = A.gtol, max_time = A.max_time, history = hist,
              name = "bench", progress = false }
  for k, v in pairs(opts) do
    if SOLVE_KEYS[k] then o[k] = v else o.options[k] = v end
  end
  for k, v in pairs(extra or {}) do o[k] = v end
  local r = scene:solve(o)
  r.cpu = os.clock() - c0
  scene:close()
  return r, info
end

local function out(fmt, ...) print(fmt:format(...)) end

-- the first row whose relative error is <= err: time, evaluations
local function reach(rows, eref, err)
  for _, row in ipairs(rows) do
    if row.e and math.abs(row.e - eref) / math.abs(eref) <= err then return row.t, row.n end
  end
end

local base = os.tmpname()
local summary = {} -- per run label: list of {n, t6, g6}


-- where the final level's time went (scene:solve's timing), one row
local function breakdown(x, tg)
  local r, t = x.r, x.r.timing
  local fine = #r.levels > 1 and r.levels[#r.levels].wall_time or r.wall_time
  local own = fine - t.gradient_time - t.energy_time - t.hessian_time - t.hess_apply_time - t.precond_setup_time
      - t.precond_apply_time - t.review_time
  local function ns(n, s) return ("%d / %.2f"):format(n, s) end
  out("| `%s` | %.2f | %s | %s | %s | %s | %s | %s | %s | %.2f | %.2f | %.1f | %s |", x.label, fine,
      #r.levels > 1 and ("%.2f (%d coarse evaluations)"):format(t.history_start, r.total_evaluations - r.evaluations)
          or ("%.2f"):format(t.history_start),
      ns(t.gradients, t.gradient_time), ns(t.energies, t.energy_time), ns(t.hessians, t.hessian_time),
      ns(t.hess_applies, t.hess_apply_time), ns(t.precond_setups, t.precond_setup_time),
      ns(t.precond_applies, t.precond_apply_time), own, t.review_time,
      t.gradients > 0 and 1e3 * t.gradient_time / t.gradients or 0,
      t.precond_applies > 0 and ("%.2f"):format(t.precond_apply_time / t.precond_applies / tg) or "–")
end

local function mesh(cells)
  local la0 = loadavg()
  -- the probe's point is no minimum: no second-order check after it
  local probe = solve(cells, "lbfgs", {}, nil, { gtol = 1e-300, max_evals = A.probe_evals, second_order = "off" })
  local pt = probe.timing
  if pt.gradients < 1 then fail("the gradient probe on %s made no gradient evaluation", cells) end
  local tg = pt.gradient_time / pt.gradients
  local cg1 = pt.gradient_cpu / pt.gradients
  local res, free = {}, nil
  for i, spec in ipairs(split(A.runs, ",")) do
    local backend, opts = runs.parse(spec)
    local hist = ("%s_%d.csv"):format(base, i)
    local ok, r, info = pcall(solve, cells, backend, opts, hist)
    if ok then
      free = info.free
      res[#res + 1] = { label = spec, r = r, rows = history(hist, r.timing.history_start) }
    else
      res[#res + 1] = { label = spec, failed = tostring(r) }
    end
    os.remove(hist)
  end
  local eref
  for _, x in ipairs(res) do
    if x.r and x.r.status:match("^converged") and (not eref or x.r.energy.total < eref) then eref = x.r.energy.total end
  end
  local mem = vmhwm_mb()
  out("**%s cells**, %s free unknowns; one gradient t_g = %.1f ms wall, %.1f ms CPU (the lbfgs probe's evaluation "
      .. "clock: %d gradients in %.3f s of its %.3f s run); reference "
      .. "energy E_ref = %s; load average %s before, %s after; process peak memory %s.",
      cells, tostring(free or "?"), 1e3 * tg, 1e3 * cg1, pt.gradients, pt.gradient_time, probe.wall_time,
      eref and ("%.12e J"):format(eref) or "none (no run converged)", la0, loadavg(),
      mem and ("%.0f MB"):format(mem) or "n/a")
  out("")
  out("| run | status | iterations | evaluations | Hessians (all levels) | CG iterations | final energy (J) | rel. error | "
      .. "time to 1e-3 (s) | time to 1e-6 (s) | evaluations to 1e-6 | gradient equivalents to 1e-6 | "
      .. "time to 1e-9 (s) | wall (s) | CPU (s) | CPU gradient equivalents |")
  out("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
  local best, cbest
  for _, x in ipairs(res) do
    if x.failed then
      out("| `%s` | error: %s | | | | | | | | | | | | | | |", x.label, (x.failed:gsub("|", "/")))
    else
      local r, t, n = x.r, {}, {}
      for k, e in ipairs(ERRS) do
        if eref then t[k], n[k] = reach(x.rows, eref, e) end
      end
      local function ts(k) return t[k] and ("%.2f"):format(t[k]) or "–" end
      -- the run's own gradient clock (the final level's), the probe's if it made none
      local rt = r.timing
      local tgr = rt.gradients > 0 and rt.gradient_time / rt.gradients or tg
      local cgr = rt.gradients > 0 and rt.gradient_cpu / rt.gradients or cg1
      local nev = #r.levels > 1 and ("%d (+%d coarse)"):format(r.evaluations, r.total_evaluations - r.evaluations)
          or tostring(r.evaluations)
      local cg = r.message:match("(%d+) CG iterations") or r.message:match("(%d+) KSP iterations")
      out("| `%s` | %s | %d | %s | %d | %s | %.9e | %s | %s | %s | %s | %s | %s | %.2f | %.2f | %.0f |", x.label, r.status,
          r.iterations, nev, r.total_hessians, cg or "–", r.energy.total,
          eref and ("%.1e"):format(math.abs(r.energy.total - eref) / math.abs(eref)) or "–", ts(1), ts(2),
          n[2] and tostring(n[2]) or "–", t[2] and ("%.0f"):format(t[2] / tgr) or "–", ts(3), r.wall_time, r.cpu,
          r.cpu / cgr)
      summary[x.label] = summary[x.label] or {}
      if t[2] then table.insert(summary[x.label], { n = free, t = t[2], g = t[2] / tgr }) end
      if t[2] and (not best or t[2] < best.t) then best = { label = x.label, t = t[2], g = t[2] / tgr } end
      if not cbest or r.cpu / cgr < cbest.g then cbest = { label = x.label, g = r.cpu / cgr } end
    end
  end
  out("")
  if best then
    out("Fastest to 1e-6 on %s: `%s`, %.2f s wall, %.0f gradient equivalents; fewest CPU gradient equivalents "
        .. "for the whole run: `%s`, %.0f.", cells, best.label, best.t, best.g, cbest.label, cbest.g)
    out("")
  end
  out("Where the time of each run to gtol went on %s (s; the final level's run, \"count / s\" per host service):",
      cells)
  out("")
  out("| run | final level (s) | before it (s) | gradients | energies only | Hessian assemblies | "
      .. "Hessian products | multigrid set-ups | multigrid cycles | backend's own (s) | after the run (s) | "
      .. "one gradient in this run (ms) | one cycle (gradients) |")
  out("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
  for _, x in ipairs(res) do
    if x.r then breakdown(x, tg) end
  end
  out("")
end

local order = {} -- run labels in order of first appearance
for _, spec in ipairs(split(A.runs, ",")) do order[#order + 1] = spec end
if not A.fit_only then
  if A.title ~= "" then
    out("### %s", A.title)
    out("")
  end
  out("Runs to gtol = %g (relative gradient norm) or %g s; threads = %d (0 = all cores).", A.gtol, A.max_time,
      A.threads)
  out("")
  for _, cells in ipairs(split(A.cells, ",")) do mesh(cells) end
end
os.remove(base)

-- the points of earlier invocations, then this one's
if A.points ~= "" then
  local fh = io.open(A.points, "r")
  local old = {}
  if fh then
    for line in fh:lines() do
      local label, n, t, g = line:match("^(%S+) (%S+) (%S+) (%S+)$")
      if not label then fail("points file '%s': bad line '%s'", A.points, line) end
      old[label] = old[label] or {}
      table.insert(old[label], { n = tonumber(n), t = tonumber(t), g = tonumber(g) })
    end
    fh:close()
  end
  local wh = io.open(A.points, "a")
  if not wh then fail("cannot append to points file '%s'", A.points) end
  for _, spec in ipairs(order) do
    for _, p in ipairs(summary[spec] or {}) do wh:write(("%s %d %.17g %.17g\n"):format(spec, p.n, p.t, p.g)) end
  end
  wh:close()
  for label, pts in pairs(old) do
    local seen = false
    for _, spec in ipairs(order) do seen = seen or spec == label end
    if not seen then order[#order + 1] = label end
    summary[label] = summary[label] or {}
    for _, p in ipairs(pts) do table.insert(summary[label], 1, p) end
  end
end

-- growth with the unknowns: least-squares slope of log(time to 1e-6) and of
-- log(gradient equivalents x unknowns) against log(unknowns)
local function slope(pts, f)
  local n, sx, sy, sxx, sxy = #pts, 0, 0, 0, 0
  for _, p in ipairs(pts) do
    local x, y = math.log(p.n), math.log(f(p))
    sx, sy, sxx, sxy = sx + x, sy + y, sxx + x * x, sxy + x * y
  end
  return (n * sxy - sx * sy) / (n * sxx - sx * sx)
end
local rows = {}
table.sort(order, function(a, b) return #(summary[a] or {}) > #(summary[b] or {}) or (#(summary[a] or {}) == #(summary[b] or {}) and a < b) end)
for _, spec in ipairs(order) do
  local pts = summary[spec]
  if pts and #pts >= 2 then
    rows[#rows + 1] = ("| `%s` | %d | %.2f | %.2f |"):format(spec, #pts, slope(pts, function(p) return p.t end),
                                                          slope(pts, function(p) return p.g * p.n end))
  end
end
if #rows > 0 and (A.fit_only or A.points == "") then
  out("Growth of the cost to 1e-6 with the free unknowns N (least-squares exponent over the meshes above that "
      .. "reached it; two meshes give a slope, not a fit):")
  out("")
  out("| run | meshes | exponent of the time | exponent of gradient equivalents x N |")
  out("|---|---|---|---|")
  for _, l in ipairs(rows) do out("%s", l) end
  out("")
end
