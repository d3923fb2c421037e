-- scripts/study/corners.lua - convergence of the energy with all four edges
-- prescribed (issue 20, point 1): the paper's arcs on the left and right,
-- straight top and bottom edges between their end points, frozen director,
-- nematic reference; Up-Up and Down-Up, positioned and clamped arcs, the
-- edges imposed as constraint rows (strong) and as a penalty (weak).
--
--   build/core/lcem run scripts/study/corners.lua [--set resolutions=25x10,50x20,100x40,200x80]
--
-- The default backend is plbfgs: at 100 x 40 newton took 3 to 10 times as
-- long (weak Up-Up: 41-49 s against 5-17 s), and on the Down-Up sheet newton
-- reaches a saddle of the frozen model (|g| ~ 1e-6 at 50 x 20), whose
-- unstable mode its PSD-projected model steps along only as fast as the
-- gradient grows there: it crawls out for the whole time limit (max-time),
-- while plbfgs's line search follows the mode down to the minimum that
-- both backends find on 25 x 10.
--
-- Prints markdown (tables and the lines that say what they show) for
-- tools/make_docs_discretisation.sh; every number is computed here.
local lcem = require "lcem"
local paper = require "lcem.paper"

local S = lcem.parameters {
  resolutions = { default = "25x10,50x20,100x40,200x80", doc = "comma-separated meshes, each twice the previous" },
  backend = { default = "plbfgs", doc = "minimisation backend" },
  gtol = { default = 1e-10, min = 0, doc = "stopping rule of every solve" },
  max_time = { default = 1200.0, min = 0, doc = "wall-time limit per solve (s; a Down-Up solve at 200x80 takes ~350 s with two at once on a loaded 2-core machine)" },
  cases = { default = "up_up,down_up", doc = "paper cases" },
  prescribed = { default = "positioned,clamped", doc = "readings of the arcs" },
  impose = { default = "strong,weak", doc = "impositions to compare" },
  header = { default = true, doc = "print the line that explains the tables (false: only the tables)" },
}

local function list(s)
  local t = {}
  for w in s:gmatch("[^,]+") do t[#t + 1] = w end
  return t
end
local meshes, cases, readings, imposes = list(S.resolutions), list(S.cases), list(S.prescribed), list(S.impose)

local function solve(case, cells, prescribed, impose)
  local P = {
    model = "frozen", cells = cells, quadrature = 4, prescribed = prescribed, top_bottom = "straight",
    impose = impose, reference = "nematic", pressure = 0.0, pressure_mode = "dead", pressure_stage = "first",
    smoothing = 1e-8, ell = paper.ell, threads = 0, backend = S.backend, gtol = S.gtol, max_iter = 0,
    max_time = S.max_time, levels = 1, coarse_gtol = 0.0, out = "out", figures = false,
  }
  local scene = paper.build(case, P)
  local r = scene:solve { backend = S.backend, gtol = S.gtol, max_time = S.max_time, progress = false }
  local e = r.energy.terms
  return {
    total = e.membrane + e.laplacian, membrane = e.membrane, laplacian = e.laplacian, status = r.status,
    time = r.wall_time, mismatch = scene:info().corner_mismatch, penalty = r.energy.penalty or 0,
  }
end

-- observed order from three successive values, and the Richardson limit of
-- the last two with that order
local function richardson(a, b, c)
  local d1, d2 = a - b, b - c
  if d1 == 0 or d2 == 0 or d1 / d2 <= 0 then return nil, nil end
  local p = math.log(d1 / d2) / math.log(2)
  return p, c - d2 / (2 ^ p - 1)
end

local function e6(x) return ("%.6f"):format(x * 1e6) end
local names = { up_up = "Up-Up", down_up = "Down-Up" }

if S.header then print("Backend `" .. S.backend .. "`, gtol " .. S.gtol .. "; energies in 1e-6 J (= 1e-6 N·m); order p from three "
  .. "successive meshes, p = log2((E(h) − E(h/2)) / (E(h/2) − E(h/4))), limit E∞ = E(h/4) − (E(h/2) − E(h/4)) / (2^p − 1); "
  .. "'dev.' is E − E∞ relative to E∞, E∞ the limit of the finest three meshes whose two differences have one sign "
  .. "(the line under each table names them); 'change' is E − E(2h) relative to E.")
print("") end
for _, case in ipairs(cases) do
  for _, pr in ipairs(readings) do
    local R = {}
    for _, im in ipairs(imposes) do
      R[im] = {}
      for k, cells in ipairs(meshes) do R[im][k] = solve(case, cells, pr, im) end
    end
    print(("**%s, %s arcs, straight top and bottom edges** (frozen director, nematic reference)"):format(names[case], pr))
    print("")
    local head, sep = "| cells |", "|---|"
    for _, im in ipairs(imposes) do
      head = head .. (" %s: total | membrane | Laplacian | status | p | change | dev. |"):format(im)
      sep = sep .. "---:|---:|---:|---|---:|---:|---:|"
    end
    print(head)
    print(sep)
    -- the limit of the finest triple whose differences have one sign
    local lim, limk, limp = {}, {}, {}
    for _, im in ipairs(imposes) do
      for k = #meshes, 3, -1 do
        local p, l = richardson(R[im][k - 2].total, R[im][k - 1].total, R[im][k].total)
        if l then
          lim[im], limk[im], limp[im] = l, k, p
          break
        end
      end
    end
    for k, cells in ipairs(meshes) do
      local row = "| " .. cells .. " |"
      for _, im in ipairs(imposes) do
        local x = R[im][k]
        local p = k >= 3 and richardson(R[im][k - 2].total, R[im][k - 1].total, x.total) or nil
        local dev = lim[im] and ("%.2e"):format((x.total - lim[im]) / lim[im]) or "–"
        local change = k >= 2 and ("%.2e"):format((x.total - R[im][k - 1].total) / x.total) or "–"
        row = row .. (" %s | %s | %s | %s | %s | %s | %s |"):format(e6(x.total), e6(x.membrane), e6(x.laplacian),
          x.status, p and ("%.2f"):format(p) or "–", change, dev)
      end
      print(row)
    end
    local lims = {}
    for _, im in ipairs(imposes) do
      local x = R[im][#meshes]
      local from = lim[im] and (" (order %.2f, from %s, %s, %s)"):format(limp[im], meshes[limk[im] - 2],
        meshes[limk[im] - 1], meshes[limk[im]]) or ""
      local target = ""
      if lim[im] then
        local d = math.abs(x.total - lim[im]) / lim[im]
        target = (", %s %.1e of E∞: the target (order ≥ 3, within 1e-3) %s"):format(meshes[#meshes], d,
          (limp[im] >= 3 and d <= 1e-3) and "is met" or "is NOT met")
      end
      lims[#lims + 1] = ("%s: E∞ = %s%s%s; corner mismatch of the fit %.1e m, penalty %.2e J, %.1f s at %s"):format(im,
        lim[im] and e6(lim[im]) or "–", from, target, x.mismatch, x.penalty, x.time, meshes[#meshes])
    end
    print("")
    print(table.concat(lims, "; ") .. ".")
    print("")
  end
end
