-- scripts/bench/paper.lua - speed against error on the paper's cases (issues 8, 9).
--
--   build/core/lcem run scripts/bench/paper.lua [--set sections=A,B,C] [--set resolutions=25x10,50x20] ...
--
-- Sections (each skippable with `sections`):
--
-- A. Paper resolution (`paper_cells`, 400x160) on one case (`paper_case`,
--    unconstrained Down-Up): a reference, then every run of `paper_backends`
--    (default newton, plbfgs, newton@3, plbfgs@3), and the peak memory of every
--    backend of `memory_backends` (a backend not run in A gets a run capped at
--    `memory_max_time` s).
-- B. Every backend of `backends` on every case of `cases` and mesh of
--    `resolutions`: time and evaluations to relative error 1e-3 and 1e-6, ratios
--    to the fastest on the same case and mesh, and the growth exponents with the
--    number of unknowns (over the meshes of B, plus A where it ran the same
--    backend on the same case).
-- C. Discretisation: the references on `disc_resolutions` for every case of
--    `cases`: membrane and Laplacian energies, observed orders from consecutive
--    triples of meshes halving h, a Richardson-extrapolated value with its
--    estimated error, and the paper's values.
--
-- A run is named `backend` or `backend@N`: N coarse-to-fine levels
-- (scene:solve's `levels`).  The history of a levels run covers the final
-- level only; its times are shifted by the coarse levels' total wall time (the
-- result's `levels` list; 0 if the result has none).  Any installed backend
-- name is accepted; a run whose child process fails (e.g. a backend that is not
-- built) is reported as `error` and the bench goes on.
--
-- References: `ref_backend`@`ref_levels` on the same mesh, to a relative
-- gradient norm ref_gtol * max(nx / 100, 1)^ref_gtol_power: the gradient's rounding
-- floor grows like h^-4 on this fourth-order problem, so a fixed tolerance would
-- be below it on the fine meshes.  A reference that stops at that floor (status
-- converged-rounding: the host measured the floor) is converged to rounding and used.
--
-- The error of a run at time t is |E(t) - E_ref| / |E_ref| (total energy, same
-- mesh), read off the history CSV.  Every solve runs in a child process
-- (scripts/bench/paper_run.lua), one after the other, so that the peak memory
-- (VmHWM) belongs to one run; times are the solve's own clock.  The runs of one
-- case and mesh follow each other, so their ratios are measured under the same
-- machine load.
--
-- Outputs in `out` (default out/bench): settings.txt, refs.csv, runs.csv,
-- disc.csv, growth.csv, err_<section>_<case>_<cells>_<tag>.dat (wall_s
-- evaluations rel_error; section M: the memory runs), disc_<case>.dat, growth_<case>_<tag>.dat, plots.txt (one gnuplot
-- call a line: script, variables, PNG name) and report.md, the body of
-- docs/benchmarks.md (tools/make_docs_benchmarks.sh adds the machine, the
-- assembly throughput and the plots).
local lcem = require "lcem"
local paper = require "lcem.paper"

local S = lcem.parameters {
  sections = { default = "A,B,C", doc = "sections to run: A paper resolution, B backends x meshes, C discretisation" },
  cases = { default = "frozen_up_up,frozen_down_up,unconstrained_down_up",
            doc = "comma-separated paper cases (model_case) of sections B and C" },
  backends = { default = "dynrelax,fire,lbfgs,ipopt,newton,plbfgs,petsc",
               doc = "section B: comma-separated runs, backend or backend@levels" },
  resolutions = { default = "50x20,100x40,200x80", doc = "section B: meshes, coarse to fine" },
  gtol = { default = 1e-9, min = 0, doc = "stopping rule of the backend runs (relative gradient norm)" },
  max_time = { default = 45.0, min = 0, doc = "section B: wall-time limit of each backend run (s)" },
  coarse_gtol = { default = 1e-6, min = 0,
                  doc = "gtol of the coarse levels of a backend@N run and of a levels reference (0 = its own gtol)" },
  paper_case = { default = "unconstrained_down_up", doc = "section A: the case" },
  paper_cells = { default = "400x160", doc = "section A: the mesh" },
  paper_backends = { default = "newton,plbfgs,newton@3,plbfgs@3",
                     doc = "section A: comma-separated runs, backend or backend@levels" },
  paper_max_time = { default = 300.0, min = 0, doc = "section A: wall-time limit of each run (s)" },
  memory_backends = { default = "dynrelax,fire,lbfgs,ipopt,newton,plbfgs,petsc",
                      doc = "section A: backends whose peak memory is reported (a run of paper_backends is reused)" },
  memory_max_time = { default = 60.0, min = 0, doc = "section A: wall-time cap of a memory-only run (s)" },
  disc_resolutions = { default = "100x40,200x80,400x160,800x320",
                       doc = "section C: meshes of the discretisation table (h halving)" },
  reference = { default = "nematic", choices = { "isotropic", "nematic" }, doc = "reference state of W2D" },
  ref_backend = { default = "newton", doc = "backend of the reference solves" },
  ref_levels = { default = 1, min = 1, max = 16, doc = "coarse-to-fine levels of the reference solves" },
  ref_override = { default = "800x320=plbfgs@1",
                   doc = "per-mesh reference backends, comma-separated cells=backend@levels (newton's factorisation at 800x320 costs ~1.4 Tflop per iteration)" },
  ref_gtol = { default = 1e-10, min = 0, doc = "reference stopping rule on a 100-cell-wide mesh" },
  ref_gtol_power = { default = 4.0, min = 0, doc = "reference gtol scales as max(nx / 100, 1)^power (0 = fixed)" },
  ref_max_time = { default = 3600.0, min = 0, doc = "wall-time limit of each reference solve (s)" },
  threads = { default = 0, min = 0, max = 64, doc = "assembly threads (0 = all cores)" },
  lcem = { default = "build/core/lcem", doc = "the lcem executable that runs the child processes" },
  out = { default = "out/bench", doc = "output directory" },
}

-- ---- parameters --------------------------------------------------------------
local function list(s)
  local t = {}
  for x in s:gmatch("[^,%s]+") do t[#t + 1] = x end
  return t
end
local function nx_of(cells)
  local nx, ny = cells:match("^(%d+)x(%d+)$")
  if not nx then error(("bench: mesh '%s' is not NXxNY"):format(cells)) end
  return tonumber(nx), tonumber(ny)
end
local known = { frozen_up_up = "frozen Up-Up", frozen_down_up = "frozen Down-Up",
                unconstrained_down_up = "unconstrained Down-Up" }
local function check_case(c)
  if not known[c] then error(("bench: unknown case '%s' (frozen_up_up, frozen_down_up, unconstrained_down_up)"):format(c)) end
  return c
end
-- a run spec: "backend" or "backend@levels"; tag is its file-name form
local function spec(s)
  local b, l = s:match("^([%w_%-]+)@(%d+)$")
  if not b then b, l = s:match("^([%w_%-]+)$"), "1" end
  if not b or tonumber(l) < 1 then error(("bench: run '%s' is not backend or backend@levels"):format(s)) end
  l = tonumber(l)
  return { name = l > 1 and ("%s@%d"):format(b, l) or b, backend = b, levels = l,
           tag = l > 1 and ("%s-L%d"):format(b, l) or b }
end
local function specs(s)
  local t = {}
  for i, x in ipairs(list(s)) do t[i] = spec(x) end
  return t
end
local function sorted_meshes(ms)
  local t, seen = {}, {}
  for _, m in ipairs(ms) do nx_of(m); if not seen[m] then seen[m] = true; t[#t + 1] = m end end
  table.sort(t, function(a, b) return nx_of(a) < nx_of(b) end)
  return t
end

local sec = {}
for _, x in ipairs(list(S.sections)) do
  if x ~= "A" and x ~= "B" and x ~= "C" then error(("bench: unknown section '%s' (A, B, C)"):format(x)) end
  sec[x] = true
end
local cases = list(S.cases)
for _, c in ipairs(cases) do check_case(c) end
local runs_B, res_B = specs(S.backends), sorted_meshes(list(S.resolutions))
local runs_A, mem_A = specs(S.paper_backends), specs(S.memory_backends)
local disc_meshes = sorted_meshes(list(S.disc_resolutions))
local pcase, pcells = check_case(S.paper_case), S.paper_cells
nx_of(pcells)
local REF = spec(S.ref_backend .. "@" .. S.ref_levels)
local REF_AT = {}
for _, item in ipairs(list(S.ref_override)) do
  local cells, sp = item:match("^([%dx]+)=(.+)$")
  if not cells then error(("bench: ref_override entry '%s' is not cells=backend@levels"):format(item)) end
  nx_of(cells)
  REF_AT[cells] = spec(sp)
end
local function ref_spec(cells) return REF_AT[cells] or REF end
local TOLS = { 1e-3, 1e-6 }

lcem.mkdir(S.out)
do -- the parameters of this run, for tools/make_docs_benchmarks.sh
  local keys = {}
  for k in pairs(S) do keys[#keys + 1] = k end
  table.sort(keys)
  local f = lcem.output(S.out .. "/settings.txt")
  for _, k in ipairs(keys) do f:write(k, " = ", tostring(S[k]), "\n") end
  f:close()
end
local function log(fmt, ...) io.stderr:write("bench: ", fmt:format(...), "\n") end

-- ---- one solve in a child process ---------------------------------------------
-- returns the summary table; a failed child gives { status = "error", message = ... }
local function child(case, cells, sp, gtol, max_time, tag)
  local hist, summ, errf = ("%s/%s.csv"):format(S.out, tag), ("%s/%s.txt"):format(S.out, tag),
                           ("%s/%s.err"):format(S.out, tag)
  os.remove(summ)
  -- an argument vector, no shell (lcem.spawn): no value is ever interpreted
  local argv = {
    S.lcem, "run", "scripts/bench/paper_run.lua", "--quiet",
    "--set", "case=" .. case, "--set", "cells=" .. cells, "--set", "backend=" .. sp.backend,
    "--set", ("levels=%d"):format(sp.levels), "--set", ("coarse_gtol=%.17g"):format(S.coarse_gtol),
    "--set", "reference=" .. S.reference, "--set", ("gtol=%.17g"):format(gtol),
    "--set", ("max_time=%.17g"):format(max_time), "--set", ("threads=%d"):format(S.threads),
    "--set", "history=" .. hist, "--set", "summary=" .. summ,
  }
  local cmd = table.concat(argv, " ")
  local run, why = lcem.spawn { argv = argv, stderr = errf }
  if not run then error("bench: " .. why, 0) end
  local ok, how, code = run.ok, run.signal and "signal" or "exit", run.code or run.signal
  local f = io.open(summ)
  if not f then
    -- the child's error: its first "lcem: " line, without the script location
    local msg = ""
    local ef = io.open(errf)
    if ef then
      for line in ef:lines() do
        if msg == "" and line:match("^lcem: ") then msg = line end
      end
      ef:close()
    end
    msg = msg:gsub("^lcem: ", ""):gsub("^[^%s:]+:%d+: ", ""):gsub(" %(searched:[^)]*%)", ""):gsub("|", "/")
    if msg == "" then msg = ("exit %s %s, see %s"):format(tostring(how), tostring(code), errf) end
    log("run failed: %s: %s", cmd, msg)
    return { status = "error", message = msg, iterations = 0, evaluations = 0, wall_time = 0, gnorm = 0 / 0,
             free = 0, vmhwm_kb = 0, levels_offset = 0, levels_coarse = "", failed = true }
  end
  local r = { history = hist }
  for line in f:lines() do
    local k, v = line:match("^(%S+) = (.*)$")
    if k then r[k] = tonumber(v) or v end
  end
  f:close()
  r.message, r.levels_coarse = tostring(r.message or ""), tostring(r.levels_coarse or "")
  r.levels_offset = tonumber(r.levels_offset) or 0
  if not ok then log("warning: child exited %s %s: %s", how, code, cmd) end
  return r
end

-- history CSV -> rows { wall, evals, energy }
local function history(file)
  local f = assert(io.open(file), "bench: no history " .. file)
  local header = f:read("l") or ""
  local col, i = {}, 0
  for name in header:gmatch("[^,]+") do i = i + 1; col[name] = i end
  assert(col.wall_s and col.energy_J and col.evaluations, "bench: unexpected history header in " .. file)
  local rows = {}
  for line in f:lines() do
    if #line > 0 then
      local v, j = {}, 0
      for x in line:gmatch("[^,]+") do j = j + 1; v[j] = x end
      rows[#rows + 1] = { wall = tonumber(v[col.wall_s]), evals = tonumber(v[col.evaluations]),
                          energy = tonumber(v[col.energy_J]) }
    end
  end
  f:close()
  return rows
end

local function usable(r) return r.status:match("^converged") ~= nil end
local function status_of(r) return r.status end

-- ---- references (memoised: a mesh's reference serves every section) ----------
local refs, ref_order = {}, {}
local function ref_gtol(cells) return S.ref_gtol * math.max(nx_of(cells) / 100, 1) ^ S.ref_gtol_power end
local function reference(case, cells)
  local key = case .. " " .. cells
  if refs[key] then return refs[key] end
  local g = ref_gtol(cells)
  local r = child(case, cells, ref_spec(cells), g, S.ref_max_time, ("ref_%s_%s"):format(case, cells))
  if r.failed then error(("bench: reference %s %s failed: %s"):format(case, cells, r.message)) end
  r.case, r.cells, r.gtol = case, cells, g
  refs[key] = r
  ref_order[#ref_order + 1] = r
  log("reference %s %s (%s): %s, %d iterations, %.2f s, E = %.15e J, gnorm %.2e (gtol %.2e)", case, cells, ref_spec(cells).name,
      r.status, r.iterations, r.wall_time, r.energy, r.gnorm, g)
  if not usable(r) then log("warning: reference %s %s is not converged (%s)", case, cells, r.message) end
  return r
end

-- ---- backend runs ---------------------------------------------------------------
local runs = {}
local runs_csv = lcem.output(S.out .. "/runs.csv", { live = true }) -- watched while the benchmark runs
runs_csv:write("section,case,cells,run,backend,levels,free,status,iterations,evaluations,wall_s,levels_offset_s,",
               "final_rel_error,t_1e-3_s,evals_1e-3,t_1e-6_s,evals_1e-6,vmhwm_kb\n")
local function run(section, case, cells, sp, max_time)
  local Eref = reference(case, cells).energy
  local tag = ("%s_%s_%s"):format(case, cells, sp.tag)
  local r = child(case, cells, sp, S.gtol, max_time, (section == "M" and "mem_" or "run_") .. tag)
  r.section, r.case, r.cells, r.spec, r.reach = section, case, cells, sp, {}
  runs[#runs + 1] = r
  if r.failed then
    r.final_err = 0 / 0
  else
    local rows = history(r.history)
    -- a levels run: history times start at the final level; a history that
    -- already spans the whole solve (its end beyond the solve's wall time
    -- less the offset) is not shifted
    local off = r.levels_offset
    if off > 0 and #rows > 0 and rows[#rows].wall + off > r.wall_time * 1.02 + 0.5 then off = 0 end
    r.offset = off
    local dat = lcem.output(("%s/err_%s_%s.dat"):format(S.out, section, tag))
    dat:write(("# %s: wall_s (incl. %.3f s of coarse levels) evaluations rel_error (error 0 written as 1e-17)\n")
      :format(sp.name, off))
    for _, row in ipairs(rows) do
      local e = math.abs(row.energy - Eref) / math.abs(Eref)
      local t = row.wall + off
      dat:write(("%.6e %d %.6e\n"):format(t, row.evals, math.max(e, 1e-17)))
      for k, tol in ipairs(TOLS) do
        if not r.reach[k] and e <= tol then r.reach[k] = { t = t, evals = row.evals } end
      end
      r.final_err = e
    end
    dat:close()
    r.final_err = r.final_err or 0 / 0
  end
  local function f(k, key) return r.reach[k] and ("%.6g"):format(r.reach[k][key]) or "" end
  runs_csv:write(("%s,%s,%s,%s,%s,%d,%d,%s,%d,%d,%.6g,%.6g,%.6e,%s,%s,%s,%s,%d\n"):format(section, case, cells,
    sp.name, sp.backend, sp.levels, r.free, r.status, r.iterations, r.evaluations, r.wall_time, r.offset or 0,
    r.final_err, f(1, "t"), f(1, "evals"), f(2, "t"), f(2, "evals"), r.vmhwm_kb))
  runs_csv:flush()
  log("%s %s %s %-10s %-22s %6d it %7.2f s  rel err %.2e  t(1e-6) %s s  %d kB", section, case, cells, sp.name,
      r.status, r.iterations, r.wall_time, r.failed and -1 or r.final_err, r.reach[2] and ("%.3g"):format(r.reach[2].t) or "-", r.vmhwm_kb)
  return r
end
local function find(section, case, cells, name)
  for _, r in ipairs(runs) do
    if r.section == section and r.case == case and r.cells == cells and r.spec.name == name then return r end
  end
end

-- section A
local mem = {}
if sec.A then
  reference(pcase, pcells)
  for _, sp in ipairs(runs_A) do run("A", pcase, pcells, sp, S.paper_max_time) end
  for _, sp in ipairs(mem_A) do
    local r = find("A", pcase, pcells, sp.name)
    mem[#mem + 1] = r and { r = r, from = "section A run" }
      or { r = run("M", pcase, pcells, sp, S.memory_max_time), from = ("run capped at %g s"):format(S.memory_max_time) }
  end
end
-- section B
if sec.B then
  for _, case in ipairs(cases) do
    for _, cells in ipairs(res_B) do
      for _, sp in ipairs(runs_B) do run("B", case, cells, sp, S.max_time) end
    end
  end
end
-- section C
if sec.C then
  for _, case in ipairs(cases) do
    for _, cells in ipairs(disc_meshes) do reference(case, cells) end
  end
end
runs_csv:close()

do
  local f = lcem.output(S.out .. "/refs.csv")
  f:write("case,cells,run,gtol,status,usable,iterations,wall_s,levels_offset_s,energy_J,membrane_J,laplacian_J,gnorm,free,vmhwm_kb\n")
  for _, r in ipairs(ref_order) do
    f:write(("%s,%s,%s,%.3e,%s,%s,%d,%.6g,%.6g,%.15e,%.15e,%.15e,%.3e,%d,%d\n"):format(r.case, r.cells, ref_spec(r.cells).name, r.gtol,
      r.status, tostring(usable(r)), r.iterations, r.wall_time, r.levels_offset, r.energy, r.membrane, r.laplacian,
      r.gnorm, r.free, r.vmhwm_kb))
  end
  f:close()
end

-- ---- growth exponents (log-log least squares) -----------------------------------
local function fit(xs, ys)
  local n = #xs
  if n < 2 then return nil end
  local sx, sy, sxx, sxy = 0, 0, 0, 0
  for i = 1, n do
    local x, y = math.log(xs[i]), math.log(ys[i])
    sx, sy, sxx, sxy = sx + x, sy + y, sxx + x * x, sxy + x * y
  end
  local d = n * sxx - sx * sx
  if d <= 0 then return nil end
  return (n * sxy - sx * sy) / d
end
-- the runs of one case and spec in sections B and A, coarse to fine
local function series(case, name)
  local t = {}
  for _, r in ipairs(runs) do
    if (r.section == "A" or r.section == "B") and r.case == case and r.spec.name == name and not r.failed
       and not (r.section == "A" and find("B", case, r.cells, name)) then
      t[#t + 1] = r
    end
  end
  table.sort(t, function(a, b) return a.free < b.free end)
  return t
end
-- A run stopped by its wall-time cap before reaching error TOLS[k] on a mesh
-- finer than the finest that reached it still measures something: its time to
-- the error exceeds its wall time T, so the slope of time against unknowns
-- from the coarse point (n_c, t_c) to it is p > log(T / t_c) / log(n_f / n_c).
-- Only a max-time stop counts: a run that stalled or failed would not reach
-- the error at any cost.  Returns { p, cells } or nil.
local function slope_bound(s, k)
  local c
  for _, r in ipairs(s) do if r.reach[k] and r.reach[k].t > 0 then c = r end end
  if not c then return nil end
  for _, r in ipairs(s) do
    if r.free > c.free and not r.reach[k] and r.status == "max-time" and r.wall_time > c.reach[k].t then
      return { p = math.log(r.wall_time / c.reach[k].t) / math.log(r.free / c.free), cells = r.cells }
    end
  end
end
local growth, growth_specs = {}, {}
do -- every spec that ran on a case in B or A, B's first (the same colours in every panel)
  local seen = {}
  local order = {}
  for _, r in ipairs(runs) do if r.section == "B" then order[#order + 1] = r end end
  for _, r in ipairs(runs) do if r.section == "A" then order[#order + 1] = r end end
  for _, r in ipairs(order) do
    local k = r.case .. " " .. r.spec.name
    if not seen[k] then
      seen[k] = true
      growth_specs[r.case] = growth_specs[r.case] or {}
      table.insert(growth_specs[r.case], r.spec)
    end
  end
end
local gcsv = lcem.output(S.out .. "/growth.csv")
gcsv:write("case,run,meshes,points_1e-3,points_1e-6,exp_time_1e-3,exp_time_1e-6,exp_evals_1e-6,exp_vmhwm,",
           "bound_time_1e-3,bound_time_1e-6\n")
if sec.B then for _, case in ipairs(cases) do growth[case] = {} end end
if sec.A then growth[pcase] = growth[pcase] or {} end
for case, g in pairs(growth) do
  for _, sp in ipairs(growth_specs[case] or {}) do
    local s = series(case, sp.name)
    local n3, t3, n6, t6, e6, mn, mm = {}, {}, {}, {}, {}, {}, {}
    local dat = lcem.output(("%s/growth_%s_%s.dat"):format(S.out, case, sp.tag))
    dat:write("# free_unknowns t_1e-6_s evals_1e-6 vmhwm_kb (runs that reached 1e-6)\n")
    for _, r in ipairs(s) do
      mn[#mn + 1], mm[#mm + 1] = r.free, r.vmhwm_kb
      if r.reach[1] and r.reach[1].t > 0 then n3[#n3 + 1], t3[#t3 + 1] = r.free, r.reach[1].t end
      if r.reach[2] and r.reach[2].t > 0 then
        n6[#n6 + 1], t6[#t6 + 1], e6[#e6 + 1] = r.free, r.reach[2].t, r.reach[2].evals
        dat:write(("%d %.6e %d %d\n"):format(r.free, r.reach[2].t, r.reach[2].evals, r.vmhwm_kb))
      end
    end
    dat:close()
    local meshes = {}
    for i, r in ipairs(s) do meshes[i] = r.cells end
    local x = { meshes = table.concat(meshes, ", "), n = #s, p3 = #n3, p6 = #n6, time3 = fit(n3, t3),
                time6 = fit(n6, t6), evals = fit(n6, e6), mem = fit(mn, mm), plotted = #n6 > 0,
                bound3 = slope_bound(s, 1), bound6 = slope_bound(s, 2) }
    g[sp.name] = x
    local function f(v) return v and ("%.3f"):format(v) or "" end
    local function b(v) return v and ("%.3f %s"):format(v.p, v.cells) or "" end
    gcsv:write(("%s,%s,%s,%d,%d,%s,%s,%s,%s,%s,%s\n"):format(case, sp.name, x.meshes:gsub(", ", " "), x.p3, x.p6,
      f(x.time3), f(x.time6), f(x.evals), f(x.mem), b(x.bound3), b(x.bound6)))
  end
end
gcsv:close()

-- ---- discretisation ------------------------------------------------------------
-- orders from consecutive triples on meshes that halve h; Richardson from each triple
local QUANT = { "membrane", "laplacian", "energy" }
local disc = {}
if sec.C then
  local dcsv = lcem.output(S.out .. "/disc.csv")
  dcsv:write("case,cells,h_mm,reference_status,membrane_J,laplacian_J,total_J\n")
  for _, case in ipairs(cases) do
    local d = { rows = {}, rich = {}, est = {} }
    for _, cells in ipairs(disc_meshes) do
      local r = refs[case .. " " .. cells]
      local row = { cells = cells, h = paper.l1 / nx_of(cells), r = r }
      d.rows[#d.rows + 1] = row
      dcsv:write(("%s,%s,%.6g,%s,%.15e,%.15e,%.15e\n"):format(case, cells, row.h * 1e3, r.status, r.membrane,
        r.laplacian, r.energy))
    end
    for i = 3, #d.rows do
      local a, b, c = d.rows[i - 2], d.rows[i - 1], d.rows[i]
      if math.abs(a.h / b.h - 2) < 1e-9 and math.abs(b.h / c.h - 2) < 1e-9 then
        c.order, c.rich = {}, {}
        for _, q in ipairs(QUANT) do
          local d1, d2 = a.r[q] - b.r[q], b.r[q] - c.r[q]
          local p = (d1 ~= 0 and d2 ~= 0 and d1 / d2 > 0) and math.log(d1 / d2, 2) or nil
          c.order[q] = p
          c.rich[q] = p and p > 0 and c.r[q] + (c.r[q] - b.r[q]) / (2 ^ p - 1) or nil
        end
        d.last = c
      end
    end
    if d.last then
      for _, q in ipairs(QUANT) do
        local R = d.last.rich[q]
        if R then
          d.rich[q], d.est[q] = R, math.abs(R - d.last.r[q])
        end
      end
      local dat = lcem.output(("%s/disc_%s.dat"):format(S.out, case))
      dat:write("# h_mm |E_h - E_rich| / |E_rich| for membrane laplacian total (Richardson from the finest triple)\n")
      for _, row in ipairs(d.rows) do
        local function e(q) return d.rich[q] and math.max(math.abs(row.r[q] - d.rich[q]) / math.abs(d.rich[q]), 1e-17) or 0 / 0 end
        dat:write(("%.6g %.6e %.6e %.6e\n"):format(row.h * 1e3, e("membrane"), e("laplacian"), e("energy")))
      end
      dat:close()
    end
    disc[case] = d
  end
  dcsv:close()
end

-- ---- report.md and plots.txt ----------------------------------------------------
local L, P = {}, {}
local function out(fmt, ...) L[#L + 1] = select("#", ...) > 0 and fmt:format(...) or fmt end
local function plot(gp, vars, png, alt)
  P[#P + 1] = ("%s\t%s\t%s"):format(gp, vars, png)
  out("")
  out("![%s](img/%s)", alt, png)
end
local function e6(x) return ("%.6f"):format(x * 1e6) end
local function g3(x) return ("%.3g"):format(x) end
local function mb(r) return r.failed and "-" or ("%.1f"):format(r.vmhwm_kb / 1024) end
local function ferr(r) return r.failed and "-" or ("%.2e"):format(r.final_err) end
local function free(r) return r.failed and "-" or tostring(r.free) end
local function st(r) return r.failed and ("error: " .. r.message) or status_of(r) end
local function tcell(r, k)
  if r.failed then return "error" end
  if not r.reach[k] then return ("not reached (%.1e)"):format(r.final_err) end
  return g3(r.reach[k].t)
end
local function row(t) out("| %s |", table.concat(t, " | ")) end
local function header(t)
  row(t)
  local s = {}
  for i = 1, #t do s[i] = "---" end
  out("|%s|", table.concat(s, "|"))
end
local function fastest(rs, k)
  local best
  for _, r in ipairs(rs) do
    if r.reach[k] and (not best or r.reach[k].t < best) then best = r.reach[k].t end
  end
  return best
end
local function ratio_cell(r, k, best)
  if r.reach[k] then return ("%s (x%.3g)"):format(tcell(r, k), best > 0 and r.reach[k].t / best or 1) end
  return tcell(r, k)
end
local function names(sps)
  local t = {}
  for i, sp in ipairs(sps) do t[i] = sp.name end
  return table.concat(t, ", ")
end
-- an error-against-time plot of the runs rs (one case and mesh) that have a history
local function error_time_plot(section, case, cells, rs, png)
  local tags, nm = {}, {}
  for _, r in ipairs(rs) do
    if not r.failed then tags[#tags + 1], nm[#nm + 1] = r.spec.tag, r.spec.name end
  end
  if #tags == 0 then return end
  plot("bench_error_time", ("section='%s'; case='%s'; cells='%s'; tags='%s'; names='%s'; title='%s, %s cells: relative energy error against wall time'")
    :format(section, case, cells, table.concat(tags, " "), table.concat(nm, " "), known[case], cells), png,
    ("%s, %s"):format(known[case], cells))
end
local function levels_note(rs)
  local any = false
  for _, r in ipairs(rs) do
    if r.spec.levels > 1 then
      if not any then
        out("")
        out("Coarse levels of the continuation runs (their time is added to the run's times above):")
        out("")
        any = true
      end
      out("- %s: %s", r.spec.name, r.failed and "error" or (#r.levels_coarse > 0 and
        ("%s; %s"):format(r.levels_coarse, (r.offset or 0) > 0 and ("%.3g s in all"):format(r.offset)
          or ("%.3g s in all, not added: the history spans the whole solve"):format(r.levels_offset))
        or "the result reports no levels (offset 0)"))
    end
  end
end

out("## Setup of this run")
out("")
out("Sections run: %s. Edges positioned, top/bottom free, `%s` reference, quadrature degree 4; every run starts from the two arcs blended in X1. Backend runs stop at a relative gradient norm gtol = %g or their wall-time limit. References: `%s` on the same mesh (other backends where the references table says so) to gtol = %g x max(nx/100, 1)^%g (the gradient's rounding floor grows like h^-4), limit %g s; a reference that stalls at the rounding floor is converged to rounding and used. Threads: %s. Each solve runs in its own `lcem run` child process (`scripts/bench/paper_run.lua`); peak memory is that process's VmHWM after the solve (whole process: Lua, mesh, scene, backend). Times are the solve's own clock (history column `wall_s`) without process start-up and scene construction; a run `backend@N` is a coarse-to-fine continuation over N levels, its coarse levels stopped at gtol = %s, and its times include them. Evaluations count the final level only.",
  S.sections, S.reference, S.gtol, REF.name, S.ref_gtol, S.ref_gtol_power, S.ref_max_time,
  S.threads == 0 and "all cores (threads = 0)" or tostring(S.threads),
  S.coarse_gtol > 0 and ("%g"):format(S.coarse_gtol) or "the run's own")

out("")
out("## References")
out("")
header { "case", "mesh", "free unknowns", "backend", "gtol", "status", "iterations", "wall s", "energy (1e-6 N m)", "gnorm", "peak memory MB" }
for _, r in ipairs(ref_order) do
  row { known[r.case], r.cells, tostring(r.free), ref_spec(r.cells).name, ("%.1e"):format(r.gtol), status_of(r), tostring(r.iterations),
        g3(r.wall_time), e6(r.energy), ("%.2e"):format(r.gnorm), mb(r) }
end
do
  local bad = {}
  for _, r in ipairs(ref_order) do if not usable(r) then bad[#bad + 1] = known[r.case] .. " " .. r.cells end end
  if #bad > 0 then
    out("")
    out("**Reference not converged** (errors against it are relative to an unconverged energy): %s.", table.concat(bad, ", "))
  end
end

if sec.A then
  local rs = {}
  for _, sp in ipairs(runs_A) do rs[#rs + 1] = find("A", pcase, pcells, sp.name) end
  out("")
  out("## A. Paper resolution: %s, %s cells", known[pcase], pcells)
  out("")
  out("Each run to gtol = %g or %g s; time and evaluations to the relative energy error 1e-3 and 1e-6 against the reference above. Ratio = time / time of the fastest run to the same error (same bench run).", S.gtol, S.paper_max_time)
  out("")
  local b3, b6 = fastest(rs, 1), fastest(rs, 2)
  header { "run", "free unknowns", "time to 1e-3 s", "time to 1e-6 s", "evaluations to 1e-6", "status", "iterations", "wall s", "final rel. error", "peak memory MB" }
  for _, r in ipairs(rs) do
    row { r.spec.name, free(r), ratio_cell(r, 1, b3 or 0), ratio_cell(r, 2, b6 or 0),
          r.reach[2] and tostring(r.reach[2].evals) or "-", st(r), tostring(r.iterations), g3(r.wall_time), ferr(r), mb(r) }
  end
  out("")
  if b6 then
    local who
    for _, r in ipairs(rs) do if r.reach[2] and r.reach[2].t == b6 then who = r.spec.name end end
    out("Fastest to 1e-6: `%s`, %.3g s (issue 8's target: 60 s or less on this 2-core machine: %s).", who, b6,
        b6 <= 60 and "met" or "**not met**")
  else
    out("No run reached 1e-6 (issue 8's target of 60 s: **not met**).")
  end
  levels_note(rs)
  error_time_plot("A", pcase, pcells, rs, "bench_A_error_time.png")

  out("")
  out("### Peak memory at %s", pcells)
  out("")
  out("VmHWM of the child process. A backend not among the runs above gets a run of its own capped at %g s; its peak is that of the capped run (the buffers and factors a backend allocates are in place after its first iterations, but a longer run may grow further).", S.memory_max_time)
  out("")
  header { "backend", "measured on", "status", "wall s", "final rel. error", "peak memory MB" }
  for _, m in ipairs(mem) do
    local r = m.r
    row { r.spec.name, m.from, st(r), g3(r.wall_time), ferr(r), mb(r) }
  end
end

if sec.B then
  out("")
  out("## B. Every backend on every case: meshes %s", table.concat(res_B, ", "))
  out("")
  out("Runs: %s; each to gtol = %g or %g s.", names(runs_B), S.gtol, S.max_time)
  for k, tol in ipairs(TOLS) do
    out("")
    out("### Wall time (s) to relative energy error %g", tol)
    out("")
    out("Ratio = time / time of the fastest run on the same case and mesh (same bench run). \"not reached\" gives the final relative error in brackets.")
    out("")
    local hdr = { "case", "mesh" }
    for _, sp in ipairs(runs_B) do hdr[#hdr + 1] = sp.name end
    header(hdr)
    for _, case in ipairs(cases) do
      for _, cells in ipairs(res_B) do
        local rs = {}
        for i, sp in ipairs(runs_B) do rs[i] = find("B", case, cells, sp.name) end
        local best = fastest(rs, k) or 0
        local t = { known[case], cells }
        for _, r in ipairs(rs) do t[#t + 1] = ratio_cell(r, k, best) end
        row(t)
      end
    end
  end
  out("")
  out("### Evaluations to relative error 1e-6, and the end of each run")
  out("")
  header { "case", "mesh", "run", "free unknowns", "evaluations to 1e-6", "status", "iterations", "evaluations", "wall s", "final rel. error", "peak memory MB" }
  for _, case in ipairs(cases) do
    for _, cells in ipairs(res_B) do
      for _, sp in ipairs(runs_B) do
        local r = find("B", case, cells, sp.name)
        row { known[case], cells, sp.name, free(r), r.reach[2] and tostring(r.reach[2].evals) or "-", st(r),
              tostring(r.iterations), tostring(r.evaluations), g3(r.wall_time), ferr(r), mb(r) }
      end
    end
  end
  levels_note((function()
    local t = {}
    for _, r in ipairs(runs) do if r.section == "B" then t[#t + 1] = r end end
    return t
  end)())
  out("")
  out("### Error against wall time on %s", res_B[#res_B])
  out("")
  out("Dashed lines: 1e-3 and 1e-6; an error of exactly 0 is drawn at 1e-17. The data of every mesh are in `%s/err_B_<case>_<mesh>_<run>.dat`.", S.out)
  for _, case in ipairs(cases) do
    local rs = {}
    for i, sp in ipairs(runs_B) do rs[i] = find("B", case, res_B[#res_B], sp.name) end
    error_time_plot("B", case, res_B[#res_B], rs, ("bench_B_error_time_%s.png"):format(case))
  end
end

if sec.A or sec.B then
  out("")
  out("## Growth with the number of unknowns")
  out("")
  out("Exponent p of a log-log least-squares fit y ~ n^p (n = free unknowns) over the meshes each run was measured on (section B, plus section A's mesh for its case): wall time to the relative error 1e-3 and 1e-6 and evaluations to 1e-6 (only the runs that reached it; `points` says how many), and peak memory (every run; it includes the process's fixed size, so its exponent understates the backend's own growth). An exponent from two points is a slope, not a fit. \"> p to M (capped)\": the run on the finer mesh M hit its wall-time cap T before the error, so its time to the error exceeds T and the slope from the finest mesh that reached it, log(T / t) / log(n_M / n), is a measured lower bound on the exponent there (shown where no fit exists or where it is steeper than the fit).")
  out("")
  header { "case", "run", "meshes", "points 1e-3 / 1e-6", "time exponent 1e-3", "time exponent 1e-6", "evaluations exponent 1e-6", "memory exponent" }
  local gcases = {}
  for _, c in ipairs(cases) do if growth[c] and c ~= pcase then gcases[#gcases + 1] = c end end
  if growth[pcase] then gcases[#gcases + 1] = pcase end
  local plotted = {}
  for _, case in ipairs(gcases) do
    local tags, nm = {}, {}
    for _, sp in ipairs(growth_specs[case] or {}) do
      local g = growth[case][sp.name]
      local function s(x) return x and ("%.2f"):format(x) or "-" end
      -- a fit, a bound from a capped finer run, or both
      local function tb(x, bd)
        if not bd or (x and bd.p <= x) then return s(x) end
        local b = ("> %.2f to %s (capped)"):format(bd.p, bd.cells)
        return x and ("%s; %s"):format(s(x), b) or b
      end
      row { known[case], sp.name, g.n > 0 and g.meshes or "- (no run completed)", ("%d / %d of %d"):format(g.p3, g.p6, g.n), tb(g.time3, g.bound3), tb(g.time6, g.bound6), s(g.evals), s(g.mem) }
      if g.plotted then tags[#tags + 1], nm[#nm + 1] = sp.tag, sp.name end
    end
    if #tags > 0 then plotted[#plotted + 1] = { case = case, tags = tags, names = nm } end
  end
  if #plotted > 0 then
    local v = { ("n=%d"):format(#plotted) }
    for i, p in ipairs(plotted) do
      v[#v + 1] = ("case%d='%s'; tags%d='%s'; names%d='%s'"):format(i, p.case, i, table.concat(p.tags, " "), i,
        table.concat(p.names, " "))
    end
    plot("bench_time_unknowns", table.concat(v, "; "), "bench_time_unknowns.png", "time to 1e-6 against unknowns")
  end
end

if sec.C then
  out("")
  out("## C. Discretisation error")
  out("")
  out("Energies of the references (1e-6 N m), h = l1 / nx. Observed order p = log2((E_2h - E_h) / (E_h - E_h/2)) from each three consecutive meshes; Richardson value E_h + (E_h - E_2h) / (2^p - 1) from the finest triple, with its estimated error |E_rich - E_h| of the finest mesh; the Richardson value of each triple is in the last column. The paper's values (figs. 10, 13, at h = 0.025 mm) are for its own reading of the model (see docs/paper.md), not necessarily this `%s` reference.", S.reference)
  -- issue 20, point 4: a result that does not converge says so where it is printed
  out("")
  out("**The Laplacian energies below are not mesh-converged.** In this reading (positioned arcs imposed as "
    .. "constraint rows, top and bottom free) the rows leave a layer at the arcs whose width scales with h, so the "
    .. "Laplacian energy keeps falling as h halves and its Richardson value is not a limit; docs/discretisation.md, "
    .. "\"What the default reading converges to\", measures the layer and shows the energy settling with the arcs "
    .. "imposed weakly.")
  local cs = {}
  for _, case in ipairs(cases) do
    local d = disc[case]
    out("")
    out("### %s", known[case])
    out("")
    header { "mesh", "h mm", "membrane", "Laplacian", "total", "order membrane", "order Laplacian", "order total", "Richardson total (this triple)" }
    for _, rw in ipairs(d.rows) do
      local function o(q) return rw.order and rw.order[q] and ("%.2f"):format(rw.order[q]) or "-" end
      row { rw.cells, ("%.4g"):format(rw.h * 1e3), e6(rw.r.membrane), e6(rw.r.laplacian), e6(rw.r.energy), o("membrane"),
            o("laplacian"), o("energy"), rw.rich and rw.rich.energy and e6(rw.rich.energy) or "-" }
    end
    if d.last then
      local function rv(q) return d.rich[q] and ("%s ± %.2g"):format(e6(d.rich[q]), d.est[q] * 1e6) or "no monotone convergence" end
      row { "Richardson", "0", rv("membrane"), rv("laplacian"), rv("energy"), "", "", "", "" }
      cs[#cs + 1] = case
    end
    local rep = paper.reported[case]
    if rep then
      row { "paper", "0.025", ("%.2f"):format(rep.membrane), ("%.2f"):format(rep.laplacian),
            ("%.2f"):format(rep.membrane + rep.laplacian), "", "", "", "" }
    end
    if not d.last then
      out("")
      out("Fewer than three meshes halving h: no order and no extrapolation for this case.")
    end
  end
  if #cs > 0 then
    out("")
    out("Relative distance of each mesh's energies from the Richardson value:")
    plot("bench_error_h", ("cases='%s'"):format(table.concat(cs, " ")), "bench_error_h.png", "discretisation error against h")
  end
end

local function write(name, lines)
  local file = S.out .. "/" .. name
  local f = lcem.output(file)
  f:write(table.concat(lines, "\n"), #lines > 0 and "\n" or "")
  f:close()
end
write("report.md", L)
write("plots.txt", P)
log("wrote %s/report.md and %s/plots.txt", S.out, S.out)
