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
     each run's end point identified with an equilibrium of (1) by its
     energy (relative difference below 1e-6) and its index (scene:stability,
     4 eigenvalues), or else counted as "other" (converged to a point that
     is not in the set) or "not converged"; with the median wall time and
     the mean evaluations per run.

    build/core/lcem run scripts/study/basins.lua [--set cells=50x20 --set starts=6]

Prints markdown (tables only).  Timings are of this machine at the time of
the run (shared, 2 cores); they decide nothing.
]]

local lcem = require "lcem"
local paper = require "lcem.paper"

local P = paper.declare("down_up", {
  readings = { default = "default;reference=isotropic",
               doc = "the readings, ';'-separated, each a ','-separated list of key=value of paper.declare" },
  backends = { default = "newton,lbfgs,ipopt,fire", doc = "the backends compared (comma-separated)" },
  starts = { default = 6, min = 1, max = 100, doc = "perturbed starts per backend and reading" },
  size = { default = 1e-2, min = 0, max = 1, doc = "scene:perturb's size (scene:explore's distance)" },
  solutions = { default = 6, min = 1, max = 64, doc = "scene:explore's max_solutions" },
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
  local set
  do
    local scene <close> = paper.build("down_up", Q)
    set = scene:explore { max_solutions = P.solutions, gtol = Q.gtol, eigenvalues = 4, modes = 2,
                          max_distance = 0.5, backend = "newton" }
  end
  print(("scene:explore: %d equilibria, %d runs, %d Newton iterations.\n"):format(#set, #set.runs,
    set.newton_iterations))
  print("| equilibrium | found by | energy (J) | membrane (J) | " .. Q.regulariser .. " (J) | index | lam_min (N/m^3) | mean z (m) |")
  print("|---:|---|---:|---:|---:|---:|---:|---:|")
  for k, q in ipairs(set) do
    print(("| %d | %s (%s) | %.10e | %.10e | %.10e | %d%s | %.4e | %.4e |"):format(k, q.found_by, q.origin,
      q.energy.total, q.energy.terms.membrane, q.energy.terms[Q.regulariser], q.index, q.index_at_least and "+" or "",
      q.lam_min, q.mean_z))
  end
  local heads = {}
  for k = 1, #set do heads[#heads + 1] = ("eq. %d"):format(k) end
  print(("\nFrom the blended-arc start perturbed by scene:perturb{ seed = 1 .. %d, size = %g }:\n"):format(P.starts,
    P.size))
  print("| backend | runs | " .. table.concat(heads, " | ") .. " | other | not converged | median time (s) | mean evaluations |")
  print("|---|---:|" .. ("---:|"):rep(#set) .. "---:|---:|---:|---:|")
  local others = {}
  for _, backend in ipairs(split(P.backends, ",")) do
    local count, other, failed, times, evals = {}, 0, 0, {}, 0
    for k = 1, #set do count[k] = 0 end
    for seed = 1, P.starts do
      local scene <close> = paper.build("down_up", Q)
      scene:perturb { seed = seed, size = P.size }
      local r = scene:solve { backend = backend, gtol = Q.gtol, progress = false, max_iter = 20000 }
      times[#times + 1] = r.wall_time
      evals = evals + (r.total_evaluations or r.evaluations)
      if r.status ~= "converged-gradient" and r.status ~= "converged" then
        failed = failed + 1
      else
        local idx, hit = index_of(scene), nil
        for k, q in ipairs(set) do
          if not hit and math.abs(r.energy.total - q.energy.total) <= 1e-6 * math.abs(q.energy.total) and idx == q.index then
            hit = k
          end
        end
        if hit then
          count[hit] = count[hit] + 1
        else
          other = other + 1
          others[#others + 1] = ("%s seed %d: E = %.10e J, index %d, %s"):format(backend, seed, r.energy.total, idx,
            r.status)
        end
      end
    end
    local cells = {}
    for k = 1, #set do cells[k] = ("%.2f"):format(count[k] / P.starts) end
    print(("| %s | %d | %s | %.2f | %.2f | %.3g | %.0f |"):format(backend, P.starts, table.concat(cells, " | "),
      other / P.starts, failed / P.starts, median(times), evals / P.starts))
  end
  if #others > 0 then
    print("\nEnd points not in the set:\n")
    for _, o in ipairs(others) do print("- " .. o) end
  end
  print()
end
