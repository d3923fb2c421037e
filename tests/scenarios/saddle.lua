--[[
tests/scenarios/saddle.lua - the second-order check and the saddle escape
on real scenes (core/solve/secondorder.c, escape.c):

  1. a constructed saddle: a strip compressed between two held edges and
     started exactly flat (nothing pushes it out of plane, so every backend
     converges to the flat compressed state, an Euler-buckling saddle).
     With escape = false every backend must report "saddle" -- never a
     converged status -- with a negative lambda_min below -tolerance, by
     shift-invert and by LOBPCG (same lambda_min to 1e-6), and the mode file
     (VTU and CSV) must be written;
  2. with the escape (the default) newton, newtonkrylov and plbfgs end at a certified
     minimum below the saddle's energy, after at least one escape;
  3. the escape is deterministic: the same run at 1 and 2 assembly threads
     gives the same bits (energy, iterations, escape records, history rows
     without the wall-time column);
  4. the flat-start +1 defect (a free sheet with a radial director, pinned,
     exactly flat: a saddle) ends at a minimum for every backend, and
     newton's trust-region method reaches the line search's minimum in at
     most 30 iterations (measured 14, the line search 73);
  5. the same defect with gauge = "none" for the gradient backends: the six
     rigid-body motions are deflated, not reported as zero or negative
     eigenvalues; with the default mean gauge (pins held where the sheet is
     during the solve) there is nothing to deflate, the check certifies the
     same minimum and the escape keeps the gauge (same energy);
  6. a term without a Hessian: the check falls back to LOBPCG on gradient
     differences and says so, and still finds the strip's saddle.

    build/core/lcem run tests/scenarios/saddle.lua
]]

local lcem = require "lcem"
local geo = require "lcem.geometry"
local paper = require "lcem.paper"

local function fail(fmt, ...) error(("saddle: " .. fmt):format(...), 0) end

local BACKENDS = { "newton", "newtonkrylov", "plbfgs", "ipopt", "lbfgs", "fire", "dynrelax", "petsc" }
local function try_solve(scene, t)
  local ok, r = pcall(scene.solve, scene, t)
  if ok then return r end
  if tostring(r):find("no backend '" .. t.backend .. "'", 1, true) then return nil end
  error(r, 0)
end

local function converged(r) return r.status:match("^converged") ~= nil end

-- 1. the strip: 4 mm x 1 mm, left edge held, right edge pushed in by 2 %
local function strip(threads, membrane)
  local l1, l2 = 4e-3, 1e-3
  return lcem.scene {
    size = { l1, l2 }, cells = "16x4", threads = threads or 1,
    terms = {
      membrane or lcem.term("frozen", { mu_t = paper.mu_t, a = paper.a, beta = paper.beta, n0 = { 0, 1 },
        reference = "nematic" }, "membrane"),
      lcem.term("laplacian", { mu_t = paper.mu_t, ell = paper.ell }, "laplacian"),
    },
    boundary = { left = geo.fixed {}, right = geo.line { from = { 0.98 * l1, 0, 0 }, to = { 0.98 * l1, l2, 0 } } },
  }
end

local saddle_energy
local tmp = os.tmpname()
for _, b in ipairs(BACKENDS) do
  local s = strip()
  local r = try_solve(s, { backend = b, gtol = 1e-8, escape = false, max_iter = 200000, progress = false,
    mode = b == "newton" and tmp .. ".vtu" or nil })
  if r then
    local so = r.second_order
    print(("1. %-8s %-18s E = %.12e J  lambda_min = %.4e N/m^3 (tol %.2e, index %s, %s)"):format(b, r.status,
      r.energy.total, so.lambda_min or 0, so.tolerance or 0, tostring(so.index), so.method))
    if r.status ~= "saddle" then fail("strip/%s: status %s at the flat compressed state, expected saddle (%s)", b, r.status, r.message) end
    if not (so.checked and so.certain and so.index >= 1 and so.lambda_min < -so.tolerance) then
      fail("strip/%s: the check did not prove the saddle (lambda_min %s, index %s)", b, tostring(so.lambda_min), tostring(so.index))
    end
    if #r.escapes ~= 0 then fail("strip/%s: escaped although escape = false", b) end
    saddle_energy = saddle_energy or r.energy.total
    if math.abs(r.energy.total - saddle_energy) > 1e-8 * math.abs(saddle_energy) then
      fail("strip/%s: saddle energy %.15e J, newton's %.15e J", b, r.energy.total, saddle_energy)
    end
    if b == "newton" then
      local si = so.lambda_min
      local s2 = strip()
      local r2 = s2:solve { backend = b, gtol = 1e-8, escape = false, second_order = "lobpcg", progress = false,
        mode = tmp .. ".csv" }
      local lo = r2.second_order
      if r2.status ~= "saddle" or not lo.method:match("^LOBPCG") then fail("strip/lobpcg: %s by %s", r2.status, lo.method) end
      if math.abs(lo.lambda_min - si) > 1e-6 * math.abs(si) then
        fail("strip: lambda_min %.10e by LOBPCG, %.10e by shift-invert", lo.lambda_min, si)
      end
      for _, f in ipairs { tmp .. ".vtu", tmp .. ".csv" } do
        local fh = io.open(f, "r")
        if not fh then fail("strip: the mode file %s was not written", f) end
        local text = fh:read("a")
        fh:close()
        os.remove(f)
        if not text:find("saddle_mode", 1, true) then fail("strip: %s has no saddle_mode field", f) end
      end
      s2:close()
    end
  end
  s:close()
end
os.remove(tmp)

-- 2. and 3. the escape, and its bits at 1 and 2 threads
local function history_rows(path)
  local rows = {}
  for line in io.lines(path) do rows[#rows + 1] = line:gsub("^([^,]*,[^,]*,[^,]*,)[^,]*,", "%1") end
  return rows
end
for _, b in ipairs { "newton", "newtonkrylov", "plbfgs" } do
  local res, hist = {}, {}
  for _, threads in ipairs { 1, 2 } do
    local s = strip(threads)
    local path = os.tmpname()
    local r = s:solve { backend = b, gtol = 1e-8, progress = false, history = path, name = "strip" }
    hist[threads] = history_rows(path)
    os.remove(path)
    s:close()
    res[threads] = r
    print(("2. %-8s threads %d %-18s E = %.12e J  %d escapes, lambda_min %.4e, %d iterations"):format(b, threads,
      r.status, r.energy.total, #r.escapes, r.second_order.lambda_min, r.iterations))
    if not (converged(r) and r.second_order.minimum) then fail("strip/%s: ended %s, not at a certified minimum", b, r.status) end
    if #r.escapes < 1 then fail("strip/%s: no escape from the flat saddle", b) end
    if not (r.energy.total < saddle_energy) then fail("strip/%s: %.15e J not below the saddle's %.15e J", b, r.energy.total, saddle_energy) end
  end
  local a, c = res[1], res[2]
  if ("%a"):format(a.energy.total) ~= ("%a"):format(c.energy.total) or a.iterations ~= c.iterations or
      a.evaluations ~= c.evaluations or #a.escapes ~= #c.escapes then
    fail("strip/%s: 1 and 2 threads differ: %a vs %a J, %d vs %d iterations", b, a.energy.total, c.energy.total,
      a.iterations, c.iterations)
  end
  for k, e in ipairs(a.escapes) do
    local f = c.escapes[k]
    for _, key in ipairs { "iteration", "lambda", "sign", "step", "energy_after", "evaluations" } do
      if e[key] ~= f[key] then fail("strip/%s: escape %d: %s %s vs %s at 1 and 2 threads", b, k, key, tostring(e[key]), tostring(f[key])) end
    end
  end
  if #hist[1] ~= #hist[2] then fail("strip/%s: history %d vs %d rows", b, #hist[1], #hist[2]) end
  local events = 0
  for k = 1, #hist[1] do
    if hist[1][k] ~= hist[2][k] then fail("strip/%s: history row %d differs:\n  %s\n  %s", b, k, hist[1][k], hist[2][k]) end
    if hist[1][k]:match(",escape$") then events = events + 1 end
  end
  if events ~= #a.escapes then fail("strip/%s: %d escape rows in the history, %d escapes", b, events, #a.escapes) end
end

-- 4. and 5. the flat-start +1 defect
local function defect(pin, gauge)
  local L, cells = 4e-3, 8
  local c = L / 2 + L / cells / 4
  local function radial(X1, X2)
    local d1, d2 = X1 - c, X2 - c
    local r = math.sqrt(d1 * d1 + d2 * d2)
    return d1 / r, d2 / r
  end
  return lcem.scene {
    size = { L, L }, cells = { cells, cells }, threads = 1, pin = pin, gauge = gauge,
    terms = {
      lcem.term("frozen", { mu_t = paper.mu_t, a = paper.a, beta = paper.beta, n0 = radial, reference = "isotropic" }, "membrane"),
      lcem.term("laplacian", { mu_t = paper.mu_t, ell = paper.ell }, "laplacian"),
    },
  }
end
for _, b in ipairs(BACKENDS) do
  local s = defect(true)
  local r = try_solve(s, { backend = b, gtol = 1e-8, max_iter = 200000, progress = false })
  if r then
    print(("4. %-8s %-18s E = %.12e J  lambda_min = %.4e, %d escapes"):format(b, r.status, r.energy.total,
      r.second_order.lambda_min or 0, #r.escapes))
    if not (converged(r) and r.second_order.minimum) then
      fail("defect/%s: ended %s (%s), not at a certified minimum", b, r.status, r.message)
    end
  end
  s:close()
end
-- 4b. newton's trust-region method on the same flat start: it follows the
-- negative curvature and reaches the line search's minimum (same energy) in
-- far fewer iterations (measured: 14 against 73, escape included)
do
  local e, it = {}, {}
  for _, m in ipairs { "line-search", "trust-region" } do
    local s = defect(true)
    local r = s:solve { backend = "newton", options = { method = m }, gtol = 1e-8, progress = false }
    s:close()
    print(("4b. newton %-12s %-18s E = %.12e J  lambda_min = %.4e, %d iterations, %d escapes"):format(m, r.status,
      r.energy.total, r.second_order.lambda_min or 0, r.iterations, #r.escapes))
    if not (converged(r) and r.second_order.minimum) then
      fail("defect/newton %s: ended %s (%s), not at a certified minimum", m, r.status, r.message)
    end
    e[m], it[m] = r.energy.total, r.iterations
  end
  if math.abs(e["trust-region"] - e["line-search"]) > 1e-9 * math.abs(e["line-search"]) then
    fail("defect/newton: trust-region minimum %.15e J, line search's %.15e J", e["trust-region"], e["line-search"])
  end
  if it["trust-region"] > 30 then
    fail("defect/newton: trust-region took %d iterations from the flat start (measured 14; line search %d)",
      it["trust-region"], it["line-search"])
  end
end
for _, b in ipairs { "lbfgs", "fire" } do
  local energy = {}
  for _, gauge in ipairs { "none", "mean" } do
    local s = defect(false, gauge)
    local r = try_solve(s, { backend = b, gtol = 1e-8, max_iter = 200000, progress = false })
    if r then
      local so = r.second_order
      print(("5. %-8s gauge %-4s %-18s E = %.12e J  lambda_min = %.4e, deflated %s, %d escapes"):format(b, gauge,
        r.status, r.energy.total, so.lambda_min or 0, tostring(so.deflated), #r.escapes))
      -- free rigid motions are deflated; the mean gauge's held pins leave none
      if so.deflated ~= (gauge == "none") then
        fail("free defect/%s, gauge %s: deflated = %s", b, gauge, tostring(so.deflated))
      end
      if not (converged(r) and so.minimum and so.lambda_min > so.tolerance) then
        fail("free defect/%s, gauge %s: ended %s, lambda_min %s: not a certified minimum", b, gauge, r.status,
          tostring(so.lambda_min))
      end
      energy[gauge] = r.energy.total
    end
    s:close()
  end
  if energy.none and energy.mean and math.abs(energy.mean - energy.none) > 1e-7 * math.abs(energy.none) then
    fail("free defect/%s: the mean gauge's minimum %.12e J differs from gauge none's %.12e J", b, energy.mean, energy.none)
  end
end

-- 6. no Hessian: the test plugin 'testnohess' (tests/inputs/plugins), if on the path
local ok, term = pcall(lcem.term, "testnohess", { mu_t = paper.mu_t }, "membrane")
if ok then
  local s = strip(1, term)
  local r = s:solve { backend = "lbfgs", gtol = 1e-8, escape = false, progress = false }
  local so = r.second_order
  print(("6. lbfgs    %-18s lambda_min = %.4e (%s; %s)"):format(r.status, so.lambda_min or 0, so.method, so.note))
  if not so.method:find("gradient differences", 1, true) then fail("no Hessian: the method is '%s'", so.method) end
  if r.status ~= "saddle" then fail("no Hessian: status %s, expected saddle", r.status) end
  s:close()
else
  print("6. skipped: the test plugin testnohess is not on the plugin path")
end
print("saddle: ok")
