-- scripts/bench/paper.lua - speed against error on the paper's cases (issues 8, 9).
--
--   build/core/lcem run scripts/bench/paper.lua [--set resolutions=25x10,50x20] [--set backends=newton,lbfgs]
--
-- For each case (frozen Up-Up, frozen Down-Up, unconstrained Down-Up; edges
-- positioned, top/bottom free, reference state a parameter) and each mesh:
--
-- 1. a reference: `newton` to a relative gradient norm of `ref_gtol` (1e-11)
--    on the same mesh;
-- 2. every backend of `backends` from the same initial guess (the two arcs
--    blended in X1), with a wall-time limit `max_time` per run, writing its
--    history CSV.  Along the history the relative error |E(t) - E_ref| / |E_ref|
--    of the total energy gives the wall time and the evaluations needed to
--    reach 1e-3 and 1e-6.
--
-- Every solve runs in a child process (scripts/bench/paper_run.lua), one after
-- the other, so that the peak memory (VmHWM) belongs to one run and no run
-- inherits another's heap.  Times are the solve's own clock (the history's
-- wall_s column): process start-up and scene construction are not in them.
-- The runs of one case and mesh follow each other within minutes, so their
-- ratios are measured under the same machine load.
--
-- The reference energies on the meshes of `resolutions` and `disc_resolutions`
-- give the discretisation error: the observed order from three consecutive
-- meshes (each h half the previous) and a Richardson-extrapolated value.
--
-- Outputs in `out` (default out/bench): runs.csv, disc.csv, growth.csv,
-- err_<case>_<cells>_<backend>.dat (wall_s evaluations rel_error),
-- disc_<case>.dat, growth_<case>_<backend>.dat, and tables.md, the tables of
-- docs/benchmarks.md (tools/make_docs_benchmarks.sh adds the machine and the
-- plots).
local lcem = require "lcem"
local paper = require "lcem.paper"

local S = lcem.parameters {
  cases = { default = "frozen_up_up,frozen_down_up,unconstrained_down_up",
            doc = "comma-separated paper cases (model_case)" },
  backends = { default = "dynrelax,fire,lbfgs,ipopt,newton", doc = "comma-separated backends" },
  resolutions = { default = "25x10,50x20,100x40",
                  doc = "meshes of the backend runs, coarse to fine (the paper's 400x160 only on request: slow)" },
  disc_resolutions = { default = "", doc = "further meshes for the discretisation table only (reference solve only)" },
  reference = { default = "nematic", choices = { "isotropic", "nematic" }, doc = "reference state of W2D" },
  gtol = { default = 1e-9, min = 0, doc = "stopping rule of the backend runs (relative gradient norm)" },
  max_time = { default = 60.0, min = 0, doc = "wall-time limit of each backend run (s)" },
  ref_gtol = { default = 1e-11, min = 0, doc = "stopping rule of the newton reference" },
  ref_max_time = { default = 1800.0, min = 0, doc = "wall-time limit of each reference solve (s)" },
  threads = { default = 0, min = 0, max = 64, doc = "assembly threads (0 = all cores)" },
  lcem = { default = "build/core/lcem", doc = "the lcem executable that runs the child processes" },
  out = { default = "out/bench", doc = "output directory" },
}

local function list(s)
  local t = {}
  for x in s:gmatch("[^,%s]+") do t[#t + 1] = x end
  return t
end
local cases, backends, resolutions = list(S.cases), list(S.backends), list(S.resolutions)
assert(#cases > 0 and #backends > 0 and #resolutions > 0, "bench: empty case, backend or resolution list")
local known = { frozen_up_up = "frozen Up-Up", frozen_down_up = "frozen Down-Up",
                unconstrained_down_up = "unconstrained Down-Up" }
for _, c in ipairs(cases) do
  if not known[c] then error(("bench: unknown case '%s' (frozen_up_up, frozen_down_up, unconstrained_down_up)"):format(c)) end
end
local function nx_of(cells)
  local nx, ny = cells:match("^(%d+)x(%d+)$")
  if not nx then error(("bench: mesh '%s' is not NXxNY"):format(cells)) end
  return tonumber(nx), tonumber(ny)
end
-- every mesh with a reference, sorted coarse to fine
local meshes, seen = {}, {}
for _, m in ipairs(resolutions) do if not seen[m] then seen[m] = true; meshes[#meshes + 1] = m end end
for _, m in ipairs(list(S.disc_resolutions)) do if not seen[m] then seen[m] = true; meshes[#meshes + 1] = m end end
table.sort(meshes, function(a, b) return nx_of(a) < nx_of(b) end)
local TOLS = { 1e-3, 1e-6 }

os.execute(("mkdir -p '%s'"):format(S.out))
do -- the parameters of this run, for tools/make_docs_benchmarks.sh
  local keys = {}
  for k in pairs(S) do keys[#keys + 1] = k end
  table.sort(keys)
  local f = assert(io.open(S.out .. "/settings.txt", "w"))
  for _, k in ipairs(keys) do f:write(k, " = ", tostring(S[k]), "\n") end
  f:close()
end
local function shq(s) return "'" .. tostring(s):gsub("'", "'\\''") .. "'" end

-- one child process; returns the summary table
local function child(case, cells, backend, gtol, max_time, tag)
  local hist, summ = ("%s/%s.csv"):format(S.out, tag), ("%s/%s.txt"):format(S.out, tag)
  os.remove(summ)
  local cmd = table.concat({
    shq(S.lcem), "run", "scripts/bench/paper_run.lua", "--quiet",
    "--set", shq("case=" .. case), "--set", shq("cells=" .. cells), "--set", shq("backend=" .. backend),
    "--set", shq("reference=" .. S.reference), "--set", ("gtol=%.17g"):format(gtol),
    "--set", ("max_time=%.17g"):format(max_time), "--set", ("threads=%d"):format(S.threads),
    "--set", shq("history=" .. hist), "--set", shq("summary=" .. summ),
  }, " ")
  local ok, how, code = os.execute(cmd)
  local f = io.open(summ)
  if not f then
    error(("bench: child run failed (%s %s): %s"):format(tostring(how), tostring(code), cmd))
  end
  local r = { history = hist }
  for line in f:lines() do
    local k, v = line:match("^(%S+) = (.*)$")
    if k then r[k] = tonumber(v) or v end
  end
  f:close()
  if not ok then io.stderr:write(("bench: warning: child exited %s %s: %s\n"):format(how, code, cmd)) end
  return r
end

-- history CSV -> rows { wall, evals, energy }
local function history(file)
  local f = assert(io.open(file), "bench: no history " .. file)
  local header = f:read("l")
  local col = {}
  local i = 0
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

local function converged(status) return status:match("^converged") ~= nil end

-- ---- references --------------------------------------------------------------
local ref = {} -- ref[case][cells] = summary
for _, case in ipairs(cases) do
  ref[case] = {}
  for _, cells in ipairs(meshes) do
    local r = child(case, cells, "newton", S.ref_gtol, S.ref_max_time, ("ref_%s_%s"):format(case, cells))
    ref[case][cells] = r
    io.stderr:write(("bench: reference %s %s: %s, %d iterations, %.2f s, E = %.15e J, gnorm %.2e\n")
      :format(case, cells, r.status, r.iterations, r.wall_time, r.energy, r.gnorm))
  end
end

-- ---- backend runs ------------------------------------------------------------
local runs = {}
local runs_csv = assert(io.open(S.out .. "/runs.csv", "w"))
runs_csv:write("case,cells,backend,free,status,iterations,evaluations,wall_s,final_rel_error,",
               "t_1e-3_s,evals_1e-3,t_1e-6_s,evals_1e-6,vmhwm_kb\n")
for _, case in ipairs(cases) do
  for _, cells in ipairs(resolutions) do
    local Eref = ref[case][cells].energy
    for _, backend in ipairs(backends) do
      local tag = ("run_%s_%s_%s"):format(case, cells, backend)
      local r = child(case, cells, backend, S.gtol, S.max_time, tag)
      local rows = history(r.history)
      local dat = assert(io.open(("%s/err_%s_%s_%s.dat"):format(S.out, case, cells, backend), "w"))
      dat:write("# wall_s evaluations rel_error (error 0 written as 1e-17)\n")
      r.reach = {}
      for _, row in ipairs(rows) do
        local e = math.abs(row.energy - Eref) / math.abs(Eref)
        dat:write(("%.6e %d %.6e\n"):format(row.wall, row.evals, math.max(e, 1e-17)))
        for k, tol in ipairs(TOLS) do
          if not r.reach[k] and e <= tol then r.reach[k] = { t = row.wall, evals = row.evals } end
        end
        r.final_err = e
      end
      dat:close()
      r.case, r.cells, r.backend = case, cells, backend
      runs[#runs + 1] = r
      local function f(k, key) return r.reach[k] and ("%.6g"):format(r.reach[k][key]) or "" end
      runs_csv:write(("%s,%s,%s,%d,%s,%d,%d,%.6g,%.6e,%s,%s,%s,%s,%d\n"):format(case, cells, backend, r.free,
        r.status, r.iterations, r.evaluations, r.wall_time, r.final_err, f(1, "t"), f(1, "evals"), f(2, "t"),
        f(2, "evals"), r.vmhwm_kb))
      runs_csv:flush()
      io.stderr:write(("bench: %s %s %-8s %-22s %6d it %7.2f s  rel err %.2e  t(1e-6) %s s  %d kB\n"):format(
        case, cells, backend, r.status, r.iterations, r.wall_time, r.final_err,
        r.reach[2] and ("%.3g"):format(r.reach[2].t) or "-", r.vmhwm_kb))
    end
  end
end
runs_csv:close()

local function find(case, cells, backend)
  for _, r in ipairs(runs) do
    if r.case == case and r.cells == cells and r.backend == backend then return r end
  end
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
local growth = {}
local gcsv = assert(io.open(S.out .. "/growth.csv", "w"))
gcsv:write("case,backend,points,exp_time_1e-6,exp_evals_1e-6,exp_vmhwm\n")
for _, case in ipairs(cases) do
  growth[case] = {}
  for _, backend in ipairs(backends) do
    local n, t, ev, mn, mm = {}, {}, {}, {}, {}
    local dat = assert(io.open(("%s/growth_%s_%s.dat"):format(S.out, case, backend), "w"))
    dat:write("# free_unknowns t_1e-6_s evals_1e-6 vmhwm_kb (runs that reached 1e-6)\n")
    for _, cells in ipairs(resolutions) do
      local r = find(case, cells, backend)
      mn[#mn + 1], mm[#mm + 1] = r.free, r.vmhwm_kb
      if r.reach[2] and r.reach[2].t > 0 then
        n[#n + 1], t[#t + 1], ev[#ev + 1] = r.free, r.reach[2].t, r.reach[2].evals
        dat:write(("%d %.6e %d %d\n"):format(r.free, r.reach[2].t, r.reach[2].evals, r.vmhwm_kb))
      end
    end
    dat:close()
    local g = { points = #n, time = fit(n, t), evals = fit(n, ev), mem = fit(mn, mm), all = #n == #resolutions }
    growth[case][backend] = g
    local function s(x) return x and ("%.3f"):format(x) or "" end
    gcsv:write(("%s,%s,%d,%s,%s,%s\n"):format(case, backend, g.points, s(g.time), s(g.evals), s(g.mem)))
  end
end
gcsv:close()

-- ---- discretisation ------------------------------------------------------------
-- orders from consecutive triples on meshes that halve h; Richardson from the finest triple
local disc = {}
local dcsv = assert(io.open(S.out .. "/disc.csv", "w"))
dcsv:write("case,cells,h_mm,reference_status,membrane_J,laplacian_J,total_J\n")
local QUANT = { "membrane", "laplacian", "energy" }
for _, case in ipairs(cases) do
  local d = { rows = {}, order = {}, rich = {}, est = {} }
  for _, cells in ipairs(meshes) do
    local r = ref[case][cells]
    local row = { cells = cells, h = paper.l1 / nx_of(cells), r = r }
    d.rows[#d.rows + 1] = row
    dcsv:write(("%s,%s,%.6g,%s,%.15e,%.15e,%.15e\n"):format(case, cells, row.h * 1e3, r.status, r.membrane,
      r.laplacian, r.energy))
  end
  local n = #d.rows
  for i = 3, n do
    local a, b, c = d.rows[i - 2], d.rows[i - 1], d.rows[i]
    c.prev = b
    if math.abs(a.h / b.h - 2) < 1e-9 and math.abs(b.h / c.h - 2) < 1e-9 then
      c.order = {}
      for _, q in ipairs(QUANT) do
        local d1, d2 = a.r[q] - b.r[q], b.r[q] - c.r[q]
        c.order[q] = (d1 ~= 0 and d2 ~= 0 and d1 / d2 > 0) and math.log(d1 / d2, 2) or nil
      end
      d.last = c
    end
  end
  if d.last then
    local c, b = d.last, d.last.prev
    for _, q in ipairs(QUANT) do
      local p = c.order[q]
      if p then
        d.rich[q] = c.r[q] + (c.r[q] - b.r[q]) / (2 ^ p - 1)
        d.est[q] = math.abs(d.rich[q] - c.r[q])
      end
    end
    local dat = assert(io.open(("%s/disc_%s.dat"):format(S.out, case), "w"))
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

-- ---- tables.md -----------------------------------------------------------------
local L = {}
local function out(fmt, ...) L[#L + 1] = select("#", ...) > 0 and fmt:format(...) or fmt end
local function e6(x) return ("%.6f"):format(x * 1e6) end
local function tcell(r, k)
  if not r.reach[k] then return ("not reached (%.1e)"):format(r.final_err) end
  return ("%.3g"):format(r.reach[k].t)
end

out("## Setup of this run")
out("")
out("Cases: %s; edges positioned, top/bottom free, `%s` reference, quadrature degree 4. Meshes of the backend runs: %s; backends: %s. Each backend run: gradient rule gtol = %g, wall-time limit %g s. Reference on each mesh: `newton` to gtol = %g (limit %g s). Threads: %s. Each solve runs in its own `lcem run` child process (`scripts/bench/paper_run.lua`); peak memory is that process's VmHWM after the solve (whole process: Lua, mesh, scene, backend). Times are the solve's own clock (history column `wall_s`), without process start-up and scene construction.",
  table.concat((function() local t = {} for i, c in ipairs(cases) do t[i] = known[c] end return t end)(), ", "),
  S.reference, table.concat(resolutions, ", "), table.concat(backends, ", "), S.gtol, S.max_time, S.ref_gtol,
  S.ref_max_time, S.threads == 0 and "all cores (threads = 0)" or tostring(S.threads))
out("")
out("## References")
out("")
out("| case | mesh | free unknowns | status | iterations | wall s | energy (1e-6 N m) | gnorm | peak memory MB |")
out("|---|---|---|---|---|---|---|---|---|")
for _, case in ipairs(cases) do
  for _, cells in ipairs(meshes) do
    local r = ref[case][cells]
    out("| %s | %s | %d | %s | %d | %.3g | %s | %.2e | %.1f |", known[case], cells, r.free, r.status, r.iterations,
      r.wall_time, e6(r.energy), r.gnorm, r.vmhwm_kb / 1024)
  end
end
local badref = {}
for _, case in ipairs(cases) do
  for _, cells in ipairs(meshes) do
    if not converged(ref[case][cells].status) then badref[#badref + 1] = known[case] .. " " .. cells end
  end
end
if #badref > 0 then
  out("")
  out("**Reference not converged** (its errors below are relative to an unconverged energy): %s.", table.concat(badref, ", "))
end

for k, tol in ipairs(TOLS) do
  out("")
  out("## Wall time (s) to relative energy error %g", tol)
  out("")
  out("Ratio = time / time of the fastest backend on the same case and mesh (same run). \"not reached\" gives the final relative error in brackets.")
  out("")
  local hdr, sep = { "case", "mesh" }, { "---", "---" }
  for _, b in ipairs(backends) do hdr[#hdr + 1] = b; sep[#sep + 1] = "---" end
  out("| %s |", table.concat(hdr, " | "))
  out("|%s|", table.concat(sep, "|"))
  for _, case in ipairs(cases) do
    for _, cells in ipairs(resolutions) do
      local best
      for _, b in ipairs(backends) do
        local r = find(case, cells, b)
        if r.reach[k] and (not best or r.reach[k].t < best) then best = r.reach[k].t end
      end
      local row = { known[case], cells }
      for _, b in ipairs(backends) do
        local r = find(case, cells, b)
        if r.reach[k] then
          row[#row + 1] = ("%s (x%.3g)"):format(tcell(r, k), best > 0 and r.reach[k].t / best or 1)
        else
          row[#row + 1] = tcell(r, k)
        end
      end
      out("| %s |", table.concat(row, " | "))
    end
  end
end

out("")
out("## Evaluations to relative error 1e-6, and the end of each run")
out("")
out("| case | mesh | backend | free unknowns | evaluations to 1e-6 | status | iterations | evaluations | wall s | final rel. error | peak memory MB |")
out("|---|---|---|---|---|---|---|---|---|---|---|")
for _, case in ipairs(cases) do
  for _, cells in ipairs(resolutions) do
    for _, b in ipairs(backends) do
      local r = find(case, cells, b)
      out("| %s | %s | %s | %d | %s | %s | %d | %d | %.3g | %.2e | %.1f |", known[case], cells, b, r.free,
        r.reach[2] and tostring(r.reach[2].evals) or "-", r.status, r.iterations, r.evaluations, r.wall_time,
        r.final_err, r.vmhwm_kb / 1024)
    end
  end
end

out("")
out("## Growth with the number of unknowns")
out("")
out("Exponent p of a log-log least-squares fit y ~ n^p over the meshes (n = free unknowns): wall time and evaluations to relative error 1e-6 (only runs that reached it; `points` says how many), and peak memory (all runs; it includes the process's fixed size, so its exponent understates the solver's own growth).")
out("")
out("| case | backend | points | time exponent | evaluations exponent | memory exponent |")
out("|---|---|---|---|---|---|")
for _, case in ipairs(cases) do
  for _, b in ipairs(backends) do
    local g = growth[case][b]
    local function s(x) return x and ("%.2f"):format(x) or "-" end
    out("| %s | %s | %d of %d | %s | %s | %s |", known[case], b, g.points, #resolutions, s(g.time), s(g.evals), s(g.mem))
  end
end

out("")
out("## Discretisation error")
out("")
out("Energies of the converged references (1e-6 N m), h = l1 / nx. Observed order p = log2((E_2h - E_h) / (E_h - E_h/2)) from three consecutive meshes; Richardson value E_h + (E_h - E_2h) / (2^p - 1) from the finest triple, with its estimated error |E_rich - E_h| of the finest mesh. The paper's values (figs. 10, 13) are for its own reading of the model (see docs/paper.md), not necessarily this `%s` reference.", S.reference)
for _, case in ipairs(cases) do
  local d = disc[case]
  out("")
  out("### %s", known[case])
  out("")
  out("| mesh | h mm | membrane | Laplacian | total | order membrane | order Laplacian | order total |")
  out("|---|---|---|---|---|---|---|---|")
  for _, row in ipairs(d.rows) do
    local function o(q) return row.order and row.order[q] and ("%.2f"):format(row.order[q]) or "-" end
    out("| %s | %.4g | %s | %s | %s | %s | %s | %s |", row.cells, row.h * 1e3, e6(row.r.membrane), e6(row.r.laplacian),
      e6(row.r.energy), o("membrane"), o("laplacian"), o("energy"))
  end
  if d.last then
    local function rv(q) return d.rich[q] and ("%s ± %.2g"):format(e6(d.rich[q]), d.est[q] * 1e6) or "no monotone convergence" end
    out("| Richardson | 0 | %s | %s | %s | | | |", rv("membrane"), rv("laplacian"), rv("energy"))
  else
    out("")
    out("Fewer than three meshes halving h: no order and no extrapolation for this case.")
  end
  local rep = paper.reported[case]
  if rep then out("| paper | 0.025 | %.2f | %.2f | %.2f | | | |", rep.membrane, rep.laplacian, rep.membrane + rep.laplacian) end
end

local tf = S.out .. "/tables.md"
local f = assert(io.open(tf .. ".tmp", "w"))
f:write(table.concat(L, "\n"), "\n")
f:close()
assert(os.rename(tf .. ".tmp", tf))
io.stderr:write("bench: wrote " .. tf .. "\n")
