--[[
scripts/study/basins.lua - the backends' basins on one of the paper's cases
(issue 19, point 4; docs/landscape.md, written by tools/make_docs_landscape.sh
around this script's output).

For each reading (a comma-separated list of paper.declare's choices, e.g.
"reference=isotropic"; "default" for the defaults), on the Down-Up scene of
share/lcem/paper.lua:

  1. the equilibria scene:explore finds from the blended-arc start (the
     newton backend's end point first, then deflated Newton from the start
     and from the equilibria perturbed along their two lowest modes),
  2. for each backend, `starts` runs from the blended-arc start perturbed by
     scene:perturb{ seed = k, size = size } (k = 1 .. starts: reproducible),
     each converged run's end point (gnorm <= gtol) identified with an
     equilibrium of (1) by its energy (relative difference below 1e-6), its
     index (scene:stability, 4 eigenvalues) and its state (the distance of
     scripts/study/paper_map_lib.lua to the equilibrium's, at most
     map.match_distance), or else added to the set as a new equilibrium
     (found by that run); with the median wall time and the mean
     evaluations per run.

    build/core/lcem run scripts/study/basins.lua [--set cells=50x20 --set starts=6]

Prints markdown (tables only).  Timings are of this machine at the time of
the run (shared, 2 cores); they decide nothing.
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local map = dofile(here .. "/paper_map_lib.lua")

local P = paper.declare("down_up", {
  readings = { default = "default;reference=isotropic",
               doc = "the readings, ';'-separated, each a ','-separated list of key=value of paper.declare" },
  backends = { default = "newton,lbfgs,ipopt,fire", doc = "the backends compared (comma-separated)" },
  starts = { default = 6, min = 1, max = 100, doc = "perturbed starts per backend and reading" },
  size = { default = 1e-2, min = 0, max = 1, doc = "scene:perturb's size (scene:explore's distance)" },
  solutions = { default = 6, min = 1, max = 64, doc = "scene:explore's max_solutions" },
  work = { default = "out/basins", doc = "directory of the equilibria's VTU and CSV files (their states are compared)" },
})

local function split(text, sep)
  local t = {}
  for v in text:gmatch("[^" .. sep .. "]+") do t[#t + 1] = v end
  return t
end

-- P with one reading's overrides (numbers converted; paper.declare's choices are checked by build)
local function reading(text)
  local Q = setmetatable({}, { __index = P })
  Q.figures = false
  if text == "default" then return Q end
  for _, kv in ipairs(split(text, ",")) do
    local k, v = kv:match("^([%w_]+)=(.+)$")
    if not k or P[k] == nil then error(("basins: reading item '%s' is not key=value of a paper parameter"):format(kv), 0) end
    Q[k] = tonumber(v) or v
  end
  return Q
end

local function index_of(scene)
  local st = scene:stability { k = 4 }
  return st.negative
end

local function median(v)
  local s = {}
  for i, x in ipairs(v) do s[i] = x end
  table.sort(s)
  local n = #s
  return n % 2 == 1 and s[(n + 1) // 2] or 0.5 * (s[n // 2] + s[n // 2 + 1])
end

for _, text in ipairs(split(P.readings, ";")) do
  local Q = reading(text)
  local desc = ("%s director, %s reference, top/bottom %s, %s cells"):format(Q.model, Q.reference, Q.top_bottom,
    Q.cells)
  print(("### Down-Up, %s\n"):format(desc))
  local dir = ("%s/%s"):format(P.work, (text:gsub("[^%w]+", "_")))
  lcem.mkdir(dir)
  local set = map.explore("down_up", Q, { out = dir, solutions = P.solutions })
  local nexp = #set
  print(("scene:explore: %d equilibria, %d runs, %d Newton iterations; the smallest state distance between two of "
    .. "them %s.\n"):format(#set, #set.runs, set.newton_iterations,
    #set > 1 and ("%.2e"):format(map.separation(set)) or "- (one equilibrium)"))
  -- every run first (a converged end point that is none of the set joins it),
  -- then the table over the final set
  local results = {}
  for _, backend in ipairs(split(P.backends, ",")) do
    local res = { backend = backend, hits = {}, failed = 0, times = {}, evals = 0 }
    results[#results + 1] = res
    for seed = 1, P.starts do
      local scene <close> = paper.build("down_up", Q)
      scene:perturb { seed = seed, size = P.size }
      local r = scene:solve { backend = backend, gtol = Q.gtol, progress = false, max_iter = 20000 }
      res.times[#res.times + 1] = r.wall_time
      res.evals = res.evals + (r.total_evaluations or r.evaluations)
      if r.gnorm > Q.gtol then
        res.failed = res.failed + 1
      else
        -- the same equilibrium: the same energy (1e-6 relative), the same
        -- index and the state within map.match_distance; otherwise a new one
        local grid, idx, hit = map.positions(scene), index_of(scene), nil
        for k, q in ipairs(set) do
          if not hit and math.abs(r.energy.total - q.energy.total) <= 1e-6 * math.abs(q.energy.total) and idx == q.index
            and map.distance(q.grid, grid) <= map.match_distance then
            hit = k
          end
        end
        if not hit then
          local st = scene:stability { k = 4 }
          set[#set + 1] = { energy = r.energy, index = idx, lam_min = st.eigenvalues[1], grid = grid,
                            by = ("%s seed %d"):format(backend, seed), mean_z = nil }
          hit = #set
        end
        res.hits[#res.hits + 1] = hit
      end
    end
  end
  print("| equilibrium | found by | energy (J) | membrane (J) | " .. Q.regulariser .. " (J) | index | lam_min (N/m^3) | mean z (m) |")
  print("|---:|---|---:|---:|---:|---:|---:|---:|")
  for k, q in ipairs(set) do
    print(("| %d | %s | %.10e | %.10e | %.10e | %d%s | %.4e | %s |"):format(k,
      k <= nexp and ("%s (%s)"):format(q.found_by, q.origin) or ("new: " .. q.by), q.energy.total,
      q.energy.terms.membrane, q.energy.terms[Q.regulariser], q.index, q.index_at_least and "+" or "", q.lam_min,
      q.mean_z and ("%.4e"):format(q.mean_z) or "-"))
  end
  local heads = {}
  for k = 1, #set do heads[#heads + 1] = ("eq. %d"):format(k) end
  print(("\nFrom the blended-arc start perturbed by scene:perturb{ seed = 1 .. %d, size = %g }:\n"):format(P.starts,
    P.size))
  print("| backend | runs | " .. table.concat(heads, " | ") .. " | not converged | median time (s) | mean evaluations |")
  print("|---|---:|" .. ("---:|"):rep(#set) .. "---:|---:|---:|")
  for _, res in ipairs(results) do
    local count = {}
    for k = 1, #set do count[k] = 0 end
    for _, h in ipairs(res.hits) do count[h] = count[h] + 1 end
    local cells = {}
    for k = 1, #set do cells[k] = ("%.2f"):format(count[k] / P.starts) end
    print(("| %s | %d | %s | %.2f | %.3g | %.0f |"):format(res.backend, P.starts, table.concat(cells, " | "),
      res.failed / P.starts, median(res.times), res.evals / P.starts))
  end
  print()
end
