--[[
scripts/study/landscape.lua - the measurements of docs/landscape.md
(tools/make_docs_landscape.sh writes the page around this script's output):
the compressed clamped sheet of scripts/study/buckled_sheet.lua,

  1. the straight state's two smallest eigenvalues against the compression
     (Newton from the flat compressed map stays flat; scene:stability there),
  2. scene:explore at one compression for the deflation powers 2 and 1 and
     the start strategies: the given start only (modes = 0), with the
     perturbed equilibria (modes = 2, the default) and with the mirrored
     start (mirror = true, modes = 0): every equilibrium and every run,
  3. the same strategies across the index-1 window of the straight state,
  4. the straight branch by scene:continuation in the compression, with its
     located branch points and the branches switched to there (and the
     bifurcation diagram with --set figure=<png>),
  5. the buckled branch downwards from the up minimum with the default step
     control, without its angle control, and with scale = 1.

    build/core/lcem run scripts/study/landscape.lua [--set compression=0.035]

Prints markdown (tables only; the prose is the generator's).  The tests
tests/scenarios/explore_buckled.lua and continuation_buckled.lua assert
what sections 2 and 4 show.
]]

local lcem = require "lcem"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local sheet = dofile(here .. "/buckled_sheet.lua")

local P = lcem.parameters {
  compression = { default = 0.035, min = 0.0, max = 0.1, doc = "the compression of section 2" },
  scan = { default = "0.01,0.02,0.025,0.028,0.0285,0.03,0.035,0.04,0.0405,0.041,0.045,0.05",
           doc = "the compressions of section 1 (comma-separated)" },
  window = { default = "0.03,0.0325,0.035,0.0375,0.04", doc = "the compressions of section 3 (comma-separated)" },
  cells = { default = 10, min = 2, max = 64, doc = "cells per side" },
  branch = { default = "0.02,0.045", doc = "section 4: the compressions the branch runs between (from,to)" },
  figure = { default = "", doc = "section 4: the bifurcation diagram's PNG (none if empty; its CSV next to it)" },
}

local function numbers(text)
  local t = {}
  for v in text:gmatch("[^,]+") do
    local x = tonumber(v)
    if not x then error(("landscape: '%s' in a list of compressions is not a number"):format(v), 0) end
    t[#t + 1] = x
  end
  return t
end

local common = { max_solutions = 4, gtol = 1e-9, eigenvalues = 4, max_distance = 0.1 }
local strategies = {
  { name = "start only", keys = { modes = 0 } },
  { name = "perturbed equilibria", keys = { modes = 2 } },
  { name = "mirrored start", keys = { modes = 0, mirror = true } },
}

local function explore(scene, c, power, keys)
  local o = { starts = { sheet.bump(c) }, deflation = { power = power } }
  for k, v in pairs(common) do o[k] = v end
  for k, v in pairs(keys) do o[k] = v end
  return scene:explore(o)
end

-- "up", "down" or "straight" by the index and the shape measure
local function kind(q)
  if q.index > 0 then return math.abs(q.mean_z) <= 1e-9 * sheet.l and "straight" or ("index-%d"):format(q.index) end
  return q.mean_z > 0 and "up" or "down"
end

-- 1. the straight state
print("### The straight state\n")
print("| compression | lam_1 (N/m^3) | lam_2 (N/m^3) | index | energy (J) | Newton iterations |")
print("|---:|---:|---:|---:|---:|---:|")
for _, c in ipairs(numbers(P.scan)) do
  local scene <close> = sheet.scene { compression = c, cells = P.cells }
  local r = scene:explore { starts = { sheet.flat(c) }, max_solutions = 1, gtol = 1e-10, modes = 0, eigenvalues = 4 }
  if #r ~= 1 or math.abs(r[1].mean_z) > 1e-9 * sheet.l then error(("landscape: no straight state at compression %g"):format(c), 0) end
  -- its spectrum beyond lam_min: the scene at it (Newton from the flat map again, undeflated)
  scene:set_configuration(sheet.flat(c))
  local s = scene:solve { backend = "newton", gtol = 1e-10, escape = false, second_order = "off", progress = false }
  if math.abs(s.energy.total - r[1].energy.total) > 1e-9 * r[1].energy.total then
    error(("landscape: newton from the flat map at %g: %.12e J, explore: %.12e J"):format(c, s.energy.total,
      r[1].energy.total), 0)
  end
  local st = scene:stability { k = 2 }
  print(("| %.4f | %.4e | %.4e | %d | %.6e | %d |"):format(c, st.eigenvalues[1], st.eigenvalues[2], st.negative,
    r[1].energy.total, r.newton_iterations))
end

-- 2. one compression, every equilibrium and run
local c0 = P.compression
print(("\n### scene:explore at compression %.4f\n"):format(c0))
for _, power in ipairs { 2, 1 } do
  for _, st in ipairs(strategies) do
    local scene <close> = sheet.scene { compression = c0, cells = P.cells }
    local r = explore(scene, c0, power, st.keys)
    print(("**p = %d, %s**: %d equilibria, %d runs, %d Newton iterations.\n"):format(power, st.name, #r, #r.runs,
      r.newton_iterations))
    print("| k | state | origin | deflated | energy (J) | membrane (J) | bending (J) | lam_min (N/m^3) | index | mean z (m) |")
    print("|---:|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for k, q in ipairs(r) do
      local origin = q.origin == "mode" and ("equilibrium %d %s mode %d"):format(q.from, q.sign > 0 and "+" or "-",
        q.mode) or q.origin
      print(("| %d | %s | %s | %d | %.10e | %.10e | %.10e | %.4e | %d | %.4e |"):format(k, kind(q), origin, q.deflated,
        q.energy.total, q.energy.terms.membrane, q.energy.terms.bending, q.lam_min, q.index, q.mean_z))
    end
    local stops, order = {}, {}
    for _, u in ipairs(r.runs) do
      if not stops[u.stop] then order[#order + 1] = u.stop end
      stops[u.stop] = (stops[u.stop] or 0) + 1
    end
    local parts = {}
    for _, k in ipairs(order) do parts[#parts + 1] = ("%d %s"):format(stops[k], k) end
    print(("\nRuns: %s.\n"):format(table.concat(parts, ", ")))
  end
end

-- 3. across the window
print("### Across the index-1 window\n")
print("| compression | p | strategy | found | runs | Newton iterations |")
print("|---:|---:|---|---|---:|---:|")
for _, c in ipairs(numbers(P.window)) do
  for _, power in ipairs { 2, 1 } do
    for _, st in ipairs(strategies) do
      local scene <close> = sheet.scene { compression = c, cells = P.cells }
      local r = explore(scene, c, power, st.keys)
      local names = {}
      for _, q in ipairs(r) do names[#names + 1] = kind(q) end
      print(("| %.4f | %d | %s | %d: %s | %d | %d |"):format(c, power, st.name, #r, table.concat(names, ", "), #r.runs,
        r.newton_iterations))
    end
  end
end

-- 4. the straight branch by pseudo-arclength continuation in the compression,
-- and the branches switched to at its branch points
print("\n### The straight branch by scene:continuation\n")
do
  local a, b = numbers(P.branch)[1], numbers(P.branch)[2]
  local scene <close> = sheet.scene { compression = a, cells = P.cells }
  scene:set_configuration(sheet.flat(a))
  local csv = P.figure ~= "" and (P.figure:gsub("%.png$", "") .. ".csv") or nil
  local r = scene:continuation { parameter = "compression", from = a, to = b, step = 0.05, gtol = 1e-9,
    set = function(sc, c) sc:set_boundary(sheet.boundary(c)) end, switch_branches = true,
    csv = csv, png = csv and P.figure or nil, diagram = "mean_z" }
  print(("From compression %.4f to %.4f with switch_branches = true: %d branches, %d points, %d corrector "
    .. "iterations, %d gradient evaluations.  The first branch:\n")
    :format(a, b, #r.branches, #r, r.newton_iterations, r.evaluations))
  print("| k | kind | compression | s | energy (J) | index | lam_min (N/m^3) | corrector iterations |")
  print("|---:|---|---:|---:|---:|---:|---:|---:|")
  for k, q in ipairs(r) do
    if q.branch == 1 then
      print(("| %d | %s | %.9f | %.4f | %.10e | %d | %.4e | %d |"):format(k, q.kind, q.parameter, q.s,
        q.energy.total, q.index, q.lam_min, q.corrector_iterations))
    end
  end
  print("\nEvery branch (the switched ones start at a copy of their branch point; `index` over the points after it):\n")
  print("| branch | from | side | status | points | compression last | energy last (J) | index | mean_z last (m) |")
  print("|---:|---|---:|---|---:|---:|---:|---|---:|")
  for bi, br in ipairs(r.branches) do
    local last, idx = nil, {}
    for k, q in ipairs(r) do
      if q.branch == bi then
        if k > 1 and not (q.kind == "start" and bi > 1) then idx[q.index] = true end
        last = q
      end
    end
    local il = {}
    for i in pairs(idx) do il[#il + 1] = i end
    table.sort(il)
    for i, v in ipairs(il) do il[i] = tostring(v) end
    local from = br.parent and ("branch %d at %.9f"):format(br.parent, br.from_parameter) or "the start"
    print(("| %d | %s | %s | %s | %d | %.9f | %.10e | %s | %.4e |"):format(bi, from, br.sign and (br.sign > 0 and "+" or "-") or "",
      br.status, br.points, last.parameter, last.energy.total, table.concat(il, ", "), last.mean_z))
  end
end

-- 5. the buckled branch downwards from the up minimum, with and without the angle control and with two scales
print("\n### The buckled branch by scene:continuation\n")
do
  local c = P.compression
  print("| scale | step | max_angle | points | status | folds at | branch points at | mean_z first (m) | mean_z last (m) | corrector iterations |")
  print("|---:|---:|---:|---:|---|---|---|---:|---:|---:|")
  for _, t in ipairs {
    { scale = 0, step = 0.02, max_step = 0.1, max_angle = 0.1, max_correction = 0.1 },
    { scale = 0, step = 0.02, max_step = 0.1, max_angle = math.pi, max_correction = 1e300 },
    { scale = 1, step = 5e-4, max_step = 2e-3, max_angle = 0.1, max_correction = 0.1 },
  } do
    local scene <close> = sheet.scene { compression = c, cells = P.cells }
    scene:set_configuration(sheet.bump(c))
    scene:solve { backend = "newton", gtol = 1e-10, progress = false }
    local r = scene:continuation { parameter = "compression", from = c, to = numbers(P.branch)[1], gtol = 1e-9,
      scale = t.scale, step = t.step, max_step = t.max_step, min_step = 1e-8, max_angle = t.max_angle,
      max_correction = t.max_correction, set = function(sc, v) sc:set_boundary(sheet.boundary(v)) end }
    local function list(v)
      local f = {}
      for _, x in ipairs(v) do f[#f + 1] = ("%.9f"):format(x) end
      return #f > 0 and table.concat(f, ", ") or "-"
    end
    print(("| %s | %g | %s | %d | %s | %s | %s | %.4e | %.4e | %d |"):format(t.scale == 0 and "\\|to - from\\|" or t.scale,
      t.step, t.max_angle == math.pi and "pi (none)" or ("%g"):format(t.max_angle), #r, r.status, list(r.folds),
      list(r.branch_points), r[1].mean_z, r[#r].mean_z, r.newton_iterations))
  end
end
