--[[
scripts/study/paper_map.lua - the paper's cases mapped (issue 19 point 3;
docs/landscape.md, section "The paper's cases mapped", written by
tools/make_docs_paper_map.sh around this script's output).

For one case (Up-Up or Down-Up), every reading (';'-separated, each
"default" or ','-separated key=value of lcem.paper's parameters) and both
director models, on the mesh `cells`:

  a. the equilibria scene:explore finds from the blended-arc start, with
     their energies per term, index and lambda_min (and a shape picture of
     each for the readings of `pictures`);
  b. the branch in the arcs' opening angle from `from` to 80 deg by
     scene:continuation (folds, branch points, which equilibrium of (a) it
     reaches at 80 deg);
  c. which equilibrium each backend reaches from the blended-arc start and
     which one the paper's procedure reaches (dynrelax with the transient
     pressure, follower and dead, then without it), identified by the state
     distance of paper_map_lib.lua; a converged end point that is none of
     them joins the set as a new equilibrium;
  d. whether any equilibrium has the paper's energies or its qualitative
     features: a verdict line per criterion, computed from the numbers;
  e. first of all, the default reading's equilibria on `cells` and on
     `fine` (the relative change per term), which sets the decimals shown.

    build/core/lcem run scripts/study/paper_map.lua --set case=down_up [--set cells=24x10]

Prints markdown (tables only; the prose is the generator's).  Timings are
of this machine at the time (shared); they decide nothing.
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local map = dofile(here .. "/paper_map_lib.lua")

local P = paper.declare("down_up", {
  case = { default = "down_up", choices = { "up_up", "down_up" }, doc = "the paper's case" },
  readings = { default = "default;top_bottom=straight;reference=isotropic;reference=isotropic,top_bottom=straight;"
                 .. "prescribed=clamped,top_bottom=straight",
               doc = "the readings, ';'-separated, each 'default' or a ','-separated list of key=value of lcem.paper" },
  models = { default = "frozen,unconstrained", doc = "the director models (comma-separated)" },
  pictures = { default = "default;prescribed=clamped,top_bottom=straight",
               doc = "the readings whose equilibria get a shape PNG each (';'-separated, as in readings)" },
  img = { default = "docs/img", doc = "directory of the PNGs (and the name the page links them by: img/...)" },
  work = { default = "out/paper_map", doc = "directory of the equilibria's VTU and CSV files" },
  fine = { default = "48x20", doc = "the finer mesh of the mesh check (e); empty: none" },
  solutions = { default = 4, min = 1, max = 64, doc = "scene:explore's max_solutions" },
  backends = { default = "newton,lbfgs,ipopt,dynrelax", doc = "the backends of (c), comma-separated" },
  iterations = { default = "newton=1000,ipopt=1000,lbfgs=3000,dynrelax=3000",
                 doc = "the iteration limit of each backend's run (dynrelax: of each stage of the procedure too)" },
  imperfection = { default = 100.0, doc = "the paper's procedure: the transient pressure (Pa)" },
  from = { default = 0.0, min = 0, max = 79, doc = "(b): the angle the branch starts at (deg)" },
})

local function split(text, sep)
  local t = {}
  for v in text:gmatch("[^" .. sep .. "]+") do t[#t + 1] = v end
  return t
end

-- the iteration limits by backend ("name=n,...")
local limits = {}
for _, kv in ipairs(split(P.iterations, ",")) do
  local b, n = kv:match("^([%w_]+)=(%d+)$")
  if not b then error(("paper_map: iterations item '%s' is not backend=count"):format(kv), 0) end
  limits[b] = tonumber(n)
end
local function limit(b)
  if not limits[b] then error(("paper_map: no iteration limit for backend '%s' in iterations = '%s'"):format(b,
    P.iterations), 0) end
  return limits[b]
end

local case = P.case
local case_name = case == "up_up" and "Up-Up" or "Down-Up"
local models = split(P.models, ",")
local function e6(x) return x * 1e6 end
local function rel_membrane(Q, m) return Q.reference == "isotropic" and m - map.flat_isotropic or m end
local function tag_of(text) return (text:gsub("[^%w]+", "_")) end
local function not_converged_laplacian(Q) return paper.impose(Q) == "strong" and Q.top_bottom == "free" end
lcem.mkdir(P.work)
lcem.mkdir(P.img)

local function explore(Q, rtag, cells)
  local R = setmetatable({ cells = cells or Q.cells }, { __index = Q })
  local dir = ("%s/%s_%s_%s_%s"):format(P.work, case, Q.model, rtag, R.cells)
  lcem.mkdir(dir)
  return map.explore(case, R, { out = dir, solutions = P.solutions, director = Q.model ~= "frozen" })
end

-- ---- e. the mesh check (first: it sets the decimals) -------------------------------
local decimals = 4
if P.fine ~= "" then
  local nx = tonumber(P.cells:match("^(%d+)x")) or 0
  local fx = tonumber(P.fine:match("^(%d+)x")) or 0
  local stride = nx > 0 and fx // nx or 0
  if stride < 2 or stride * nx ~= fx then
    error(("paper_map: fine = '%s' must refine cells = '%s' by an integer factor >= 2"):format(P.fine, P.cells), 0)
  end
  print(("### Mesh check: the default reading on %s and %s cells\n"):format(P.cells, P.fine))
  print("| model | k | index | membrane (1e-6 J) | membrane, " .. P.fine .. " | relative change | laplacian (1e-6 J) | laplacian, "
    .. P.fine .. " | relative change | state distance |")
  print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
  local worst_m, worst_l = 0, 0
  for _, model in ipairs(models) do
    local Q = map.reading(P, "default", model)
    local coarse, fine = explore(Q, "default"), explore(Q, "default", P.fine)
    for k, q in ipairs(coarse) do
      -- its counterpart on the fine mesh: the nearest state at the coarse nodes
      local best, bd = nil, math.huge
      for j, f in ipairs(fine) do
        local d = map.distance(q.grid, f.grid, stride, coarse.nu)
        if d < bd then best, bd = j, d end
      end
      local f = fine[best]
      local dm = math.abs(f.energy.terms.membrane - q.energy.terms.membrane) / math.abs(f.energy.terms.membrane)
      local dl = math.abs(f.energy.terms.laplacian - q.energy.terms.laplacian) / math.abs(f.energy.terms.laplacian)
      worst_m = math.max(worst_m, math.abs(e6(f.energy.terms.membrane - q.energy.terms.membrane)))
      worst_l = math.max(worst_l, dl)
      print(("| %s | %d | %d / %d | %.6f | %.6f | %.2e | %.6f | %.6f | %.2e | %.2e |"):format(model, k, q.index, f.index,
        e6(q.energy.terms.membrane), e6(f.energy.terms.membrane), dm, e6(q.energy.terms.laplacian),
        e6(f.energy.terms.laplacian), dl, bd))
    end
    print(("| %s | | %d equilibria on %s, %d on %s | | | | | | | |"):format(model, #coarse, P.cells, #fine, P.fine))
  end
  -- the decimals of the membrane energies (1e-6 J) that did not move between the meshes
  decimals = math.max(1, math.min(4, math.floor(-math.log(math.max(worst_m, 1e-12), 10))))
  print(("\nThe largest change of a membrane energy between the meshes is %.2e x 1e-6 J: the tables below show %d "
    .. "decimals (1e-6 J).  The largest relative change of a laplacian energy is %.2e: those of top/bottom free "
    .. "(the arcs as constraint rows) are not mesh-converged (docs/paper.md) and are marked *nc*.\n")
    :format(worst_m, decimals, worst_l))
end
local fmt = "%." .. decimals .. "f"
local function E(x) return fmt:format(e6(x)) end

-- ---- a-c per reading ----------------------------------------------------------------
local pictures = {}
for _, t in ipairs(split(P.pictures, ";")) do pictures[t] = true end
local all = {} -- every equilibrium of every reading, for (d)
local fig = require "lcem.figures"

local function cell(row)
  if row.equilibrium then
    return ("%s%d%s"):format(row.new and "new " or "", row.equilibrium,
      row.status ~= "converged-gradient" and (" (" .. row.status .. ")") or "")
  end
  return ("%s: nearest %d at %.1e"):format(row.status, row.nearest, row.distance)
end

for _, text in ipairs(split(P.readings, ";")) do
  local rtag = tag_of(text)
  local Q0 = map.reading(P, text, models[1])
  print(("### %s, %s (%s)\n"):format(case_name, map.describe(Q0), text))
  local rows, runs, branches = {}, {}, {}
  for _, model in ipairs(models) do
    local Q = map.reading(P, text, model)
    local t0 = os.time()
    local set = explore(Q, rtag)
    local nexp = #set
    local br = map.continue(case, Q, set, { from = P.from, csv = ("%s/%s_%s_%s_branch.csv"):format(P.work, case, model, rtag) })
    local r = {}
    for _, b in ipairs(split(P.backends, ",")) do r[b] = map.backend(case, Q, set, b, { max_iter = limit(b) }) end
    for _, mode in ipairs { "follower", "dead" } do
      r["paper " .. mode] = map.procedure(case, Q, set, mode, { max_iter = limit("dynrelax"), pressure = P.imperfection })
    end
    runs[model] = r
    branches[model] = br
    for k, q in ipairs(set) do
      q.model, q.reading, q.Q, q.k, q.explored = model, text, Q, k, k <= nexp
      rows[#rows + 1] = q
      all[#all + 1] = q
      if pictures[text] and q.csv then
        q.png = ("%s/map_%s_%s_%s_%d.png"):format(P.img, case, model, rtag, k)
        fig.shape { csv = q.csv, png = q.png, size = { 480, 300 },
                    title = ("%s, %s, %s: equilibrium %d (index %d)"):format(case_name, model, text, k, q.index) }
      end
    end
    -- over the final set: the new equilibria of (c) included
    set.sep, set.time = map.separation(set), os.time() - t0
    runs[model].set = set
  end
  print(("| model | k | found by | membrane (1e-6 J) | laplacian (1e-6 J) | total (1e-6 J) | index | lambda_min (N/m^3) "
    .. "| mean z (mm) |"))
  print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
  for _, q in ipairs(rows) do
    local nc = not_converged_laplacian(q.Q) and " *nc*" or ""
    print(("| %s | %d | %s | %s | %s%s | %s | %d%s | %.4e | %s |"):format(q.model, q.k,
      q.explored and (q.found_by .. " (" .. q.origin .. ")") or q.by, E(q.energy.terms.membrane),
      E(q.energy.terms.laplacian), nc, E(q.energy.total), q.index, q.index_at_least and "+" or "", q.lam_min,
      q.mean_z and ("%.4f"):format(q.mean_z * 1e3) or "-"))
  end
  print("\n| model | branch from (deg) | status | points | folds (deg) | branch points (deg) | at 80 deg: index, total (1e-6 J) | reaches | smallest state distance between two equilibria | wall time (s) |")
  print("|---|---:|---|---:|---|---|---|---|---:|---:|")
  for _, model in ipairs(models) do
    local br, set = branches[model], runs[model].set
    local function list(v)
      local f = {}
      for _, x in ipairs(v) do f[#f + 1] = ("%.3f"):format(x) end
      return #f > 0 and table.concat(f, ", ") or "-"
    end
    local last = br[#br]
    local at80 = br.status == "end" and ("%d, %s"):format(last.index, E(last.energy.total))
      or (last and ("stopped at %.2f deg"):format(last.parameter) or "-")
    print(("| %s | %.1f | %s | %d | %s | %s | %s | %s | %s | %d |"):format(model, br.from, br.status, #br, list(br.folds),
      list(br.branch_points), at80, br.reaches and ("equilibrium %d"):format(br.reaches) or "none of them",
      set.sep < math.huge and ("%.2e"):format(set.sep) or "-", set.time))
  end
  local names = split(P.backends, ",")
  names[#names + 1], names[#names + 2] = "paper follower", "paper dead"
  print("\n| model | " .. table.concat(names, " | ") .. " |")
  print("|---|" .. ("---|"):rep(#names))
  for _, model in ipairs(models) do
    local c = {}
    for i, b in ipairs(names) do c[i] = cell(runs[model][b]) end
    print(("| %s | %s |"):format(model, table.concat(c, " | ")))
  end
  local pics = {}
  for _, q in ipairs(rows) do
    if q.png then pics[#pics + 1] = ("![%s %s equilibrium %d](%s)"):format(q.model, text, q.k, q.png:gsub("^.*/img/", "img/")) end
  end
  if #pics > 0 then print("\n" .. table.concat(pics, "\n")) end
  print()
end

-- ---- d. the paper's numbers and features, checked on every equilibrium --------------
print(("### %s: the paper's numbers and features against every equilibrium above\n"):format(case_name))
local tol = 0.10
local function dev(q, ref)
  local m = rel_membrane(q.Q, q.energy.terms.membrane)
  return math.max(math.abs(e6(m) - ref.membrane) / ref.membrane, math.abs(e6(q.energy.terms.laplacian) - ref.laplacian)
    / ref.laplacian)
end
for _, model in ipairs(models) do
  local ref = paper.reported[model .. "_" .. case]
  if ref then
    local best, bd = nil, math.huge
    for _, q in ipairs(all) do
      if q.model == model then
        local d = dev(q, ref)
        if d < bd then best, bd = q, d end
      end
    end
    if best then
      print(("- %s %s, paper %.2f / %.2f (membrane / laplacian, 1e-6 N m): the closest equilibrium is %s, k = %d "
        .. "(index %d): %s / %s (membrane relative to the flat sheet), largest relative deviation %.2f: **%s** "
        .. "(criterion: both within %d %%)."):format(case_name, model, ref.membrane, ref.laplacian, best.reading,
        best.k, best.index, E(rel_membrane(best.Q, best.energy.terms.membrane)), E(best.energy.terms.laplacian), bd,
        bd <= tol and "matches" or "no equilibrium matches", math.floor(tol * 100 + 0.5)))
    end
  end
end
if case == "down_up" then
  -- the director turned to X1 in the midsection (unconstrained equilibria)
  local best, bf, bmid = nil, -1, nil
  for _, q in ipairs(all) do
    if q.model == "unconstrained" and q.grid["membrane.director_angle"] then
      local f, mid = map.director_rotation(q.grid)
      if f > bf then best, bf, bmid = q, f, mid end
    end
  end
  if best then
    print(("- The director turned to X1 (within 30 degrees) in a midsection: the largest such fraction of the sheet "
      .. "among the unconstrained equilibria is %.1f %% (%s, k = %d, index %d), %s: **%s** (criterion: at least 10 %% "
      .. "of the sheet, at least half of it in the middle third of X1; the diamond shape itself is not tested: see "
      .. "the pictures)."):format(100 * bf, best.reading, best.k, best.index,
      bmid and ("%.0f %% of it in the middle third of X1"):format(100 * bmid) or "no such region",
      (bf >= 0.10 and bmid >= 0.5) and "holds" or "no equilibrium shows it"))
  end
  -- the frozen / unconstrained membrane ratio, per reading, over every pair of minima
  local closest, cr, cq = nil, nil, nil
  for _, f in ipairs(all) do
    for _, u in ipairs(all) do
      if f.model == "frozen" and u.model == "unconstrained" and f.reading == u.reading then
        local rf, ru = rel_membrane(f.Q, f.energy.terms.membrane), rel_membrane(u.Q, u.energy.terms.membrane)
        local ratio = ru ~= 0 and rf / ru or math.huge
        if not cr or math.abs(ratio - 2.2) < math.abs(cr - 2.2) then closest, cr, cq = f, ratio, u end
      end
    end
  end
  if closest then
    print(("- Frozen / unconstrained membrane energy (relative to the flat sheet) about 2.2: the closest ratio of "
      .. "any pair of equilibria of one reading is %.3f (%s, frozen k = %d: %s, unconstrained k = %d: %s): **%s** "
      .. "(criterion: within 10 %% of 2.2, both energies positive)."):format(cr, closest.reading, closest.k,
      E(rel_membrane(closest.Q, closest.energy.terms.membrane)), cq.k, E(rel_membrane(cq.Q, cq.energy.terms.membrane)),
      (math.abs(cr - 2.2) <= 0.22 and rel_membrane(cq.Q, cq.energy.terms.membrane) > 0) and "holds"
        or "no pair shows it"))
  end
end
print()
