--[[
scripts/study/paper_map_lib.lua - the machinery of scripts/study/paper_map.lua
(the paper's cases mapped, docs/landscape.md; issue 19 point 3), shared with
its test tests/scenarios/paper_map.lua:

    local map = dofile("scripts/study/paper_map_lib.lua")
    local Q = map.reading(P, "top_bottom=straight,reference=isotropic", "frozen")
    local set = map.explore(case, Q, { out = "out/map/x", solutions = 4 })
    local br = map.continue(case, Q, set)          -- the arc opening angle 0 -> 80 deg
    local run = map.backend(case, Q, set, "lbfgs", { max_iter = 3000 })
    local run = map.procedure(case, Q, set, "follower", { pressure = 100, max_iter = 3000 })

States are compared by their sampled positions at the mesh nodes:

    dist(x, y) = sqrt( mean_nodes |x - y|^2 ) / sqrt(l1 l2),

the RMS distance between the two limit surfaces over the sheet (uniform
node weights: the trapezoidal rule up to the edge nodes' weights) divided by
the square root of its area: the same scale as scene:explore's deflation
distance, and mesh-independent as h -> 0.  An end point is the equilibrium
k of the set when it is converged and dist <= map.match_distance (1e-4:
an RMS 0.6 um on a 10 mm x 4 mm sheet; a run converged to gtol 1e-8 is
within round-off of 1e-7 of its equilibrium, and the study prints the
smallest distance between two equilibria of a set, which must lie above
it for the identification to mean anything).
]]

local paper = require "lcem.paper"

local M = {}

M.match_distance = 1e-4
M.area = paper.l1 * paper.l2

-- the flat sheet's membrane energy W2D(I) A with the isotropic reference
-- (the frozen and unconstrained energies at C = I; docs/paper.md's baseline)
local k_iso = paper.mu_t * paper.a ^ (1 / 3) / 2
M.flat_isotropic = k_iso * (3 - (1 - 1 / paper.a) - paper.beta) * paper.l1 * paper.l2

local function caller_at(level)
  local info = debug.getinfo(level + 1, "Sl")
  return info and (info.short_src .. ":" .. (info.currentline or 0)) or "?"
end

-- P (paper.declare's parameters) with one reading's overrides and the model:
-- "default" or a ','-separated list of key=value of paper.declare's keys.
-- An unknown key or a malformed item is an error at the caller's file:line
-- naming it; the values are checked by paper.build.
function M.reading(P, text, model)
  local Q = setmetatable({ figures = false, model = model or P.model }, { __index = P })
  if type(text) ~= "string" then
    error(("%s: paper_map: a reading is a string of key=value items, got %s"):format(caller_at(2), type(text)), 0)
  end
  if text == "default" then return Q end
  for kv in text:gmatch("[^,]+") do
    local k, v = kv:match("^%s*([%w_]+)=(.-)%s*$")
    if not k or v == "" then
      error(("%s: paper_map: reading item '%s' (of '%s') is not key=value"):format(caller_at(2), kv, text), 0)
    end
    if P[k] == nil or k == "model" then
      error(("%s: paper_map: reading key '%s' (of '%s') is not a parameter of lcem.paper (the model is given "
        .. "separately)"):format(caller_at(2), k, text), 0)
    end
    Q[k] = tonumber(v) or v
  end
  return Q
end

-- a short name of a reading
function M.describe(Q)
  return ("%s reference, top/bottom %s, %s edges"):format(Q.reference, Q.top_bottom, Q.prescribed)
end

-- the columns x, y, z (and the named extra ones) of a grid CSV of scene:write / explore's output
function M.read_grid(path, extra)
  local f = assert(io.open(path), "paper_map: cannot read " .. path)
  local idx, cols, want = {}, {}, { "X1", "X2", "x", "y", "z" }
  for _, e in ipairs(extra or {}) do want[#want + 1] = e end
  local i = 0
  for name in f:read("l"):gmatch("[^,]+") do
    i = i + 1
    name = name:gsub("%[[^%]]*%]$", "")
    for _, w in ipairs(want) do if name == w then idx[i] = w; cols[w] = {} end end
  end
  for _, w in ipairs(want) do if not cols[w] then error(("paper_map: %s has no column %s"):format(path, w), 0) end end
  for line in f:lines() do
    local j = 0
    for v in line:gmatch("[^,]+") do
      j = j + 1
      if idx[j] then local c = cols[idx[j]]; c[#c + 1] = tonumber(v) end
    end
  end
  f:close()
  return cols
end

-- the scene's current positions at the mesh nodes, as read_grid's columns
function M.positions(scene)
  local s = scene:sample { fields = { "x" } }
  local c = { x = {}, y = {}, z = {} }
  for i, p in ipairs(s.x) do c.x[i], c.y[i], c.z[i] = p[1], p[2], p[3] end
  return c
end

-- dist of two grids; `stride` > 1: b is the grid refined stride times (its
-- nodes (stride i, stride j) are a's (i, j)); nu_a the points per row of a
function M.distance(a, b, stride, nu_a)
  stride = stride or 1
  local n, s = #a.x, 0
  local nu_b = stride > 1 and (nu_a - 1) * stride + 1 or nil
  if stride == 1 and #b.x ~= n then error(("paper_map: grids of %d and %d points"):format(n, #b.x), 0) end
  for i = 1, n do
    local j = i
    if stride > 1 then
      local r, c = (i - 1) // nu_a, (i - 1) % nu_a
      j = r * stride * nu_b + c * stride + 1
    end
    s = s + (a.x[i] - b.x[j]) ^ 2 + (a.y[i] - b.y[j]) ^ 2 + (a.z[i] - b.z[j]) ^ 2
  end
  return math.sqrt(s / n) / math.sqrt(M.area)
end

-- The equilibria scene:explore finds from the blended-arc start (the newton
-- backend's end point first, then deflated Newton from the start and from the
-- equilibria perturbed along their two lowest modes), each with its grid.
function M.explore(case, Q, o)
  local scene <close> = paper.build(case, Q)
  local set = scene:explore { max_solutions = o.solutions or 4, gtol = Q.gtol, eigenvalues = 4, modes = 2,
                              max_distance = 0.5, backend = "newton", output = o.out }
  for _, q in ipairs(set) do
    q.grid = M.read_grid(q.csv, o.director and { "membrane.director_angle" } or nil)
    q.by = "explore"
  end
  set.nu = scene:sample { fields = { "x" } }.nu
  return set
end

-- the smallest distance between two members of a set (math.huge for one)
function M.separation(set)
  local m = math.huge
  for i = 1, #set do
    for j = i + 1, #set do m = math.min(m, M.distance(set[i].grid, set[j].grid)) end
  end
  return m
end

-- The nearest member of the set to a grid: k, distance
function M.nearest(set, grid)
  local best, bd = nil, math.huge
  for k, q in ipairs(set) do
    local d = M.distance(q.grid, grid)
    if d < bd then best, bd = k, d end
  end
  return best, bd
end

-- An end point in the scene: which equilibrium it is (or, converged and
-- matching none, a new one appended to the set).  Returns the run's row.
local function identify(scene, set, r, by, gtol)
  local grid = M.positions(scene)
  local k, d = M.nearest(set, grid)
  -- an equilibrium by the stopping rule itself: a saddle the backend stopped
  -- at ("saddle": its escape found no decrease) is one too, a max-time end
  -- point with gnorm above gtol is not
  local row = { status = r.status, iterations = r.iterations, time = r.wall_time, gnorm = r.gnorm,
                energy = r.energy, nearest = k, distance = d, converged = r.gnorm <= gtol }
  local st = scene:stability { k = 4 }
  row.index, row.lam_min = st.negative, st.eigenvalues[1]
  if row.converged and d <= M.match_distance then
    row.equilibrium = k
  elseif row.converged then
    set[#set + 1] = { energy = r.energy, index = st.negative, lam_min = st.eigenvalues[1], grid = grid, by = by,
                      mean_z = nil, new = true }
    row.equilibrium, row.new = #set, true
  end
  return row
end

-- a backend from the blended-arc start, at most o.max_iter iterations (an
-- iteration limit, not a wall time, so that the answer does not depend on
-- the machine's load)
function M.backend(case, Q, set, backend, o)
  local scene <close> = paper.build(case, Q)
  local r = scene:solve { backend = backend, gtol = Q.gtol, progress = false, max_iter = o.max_iter }
  return identify(scene, set, r, backend, Q.gtol)
end

-- The paper's procedure (4.2): dynamic relaxation with a transient pressure
-- (follower or dead) as stage 1, then without it from stage 1's end.
function M.procedure(case, Q, set, mode, o)
  local R = setmetatable({ pressure = o.pressure, pressure_mode = mode }, { __index = Q })
  local scene <close> = paper.build(case, R)
  local r1 = scene:solve { backend = "dynrelax", gtol = math.max(Q.gtol, 1e-6), progress = false,
                           max_iter = o.max_iter, name = "imperfection" }
  scene:enable_term("pressure", false)
  local r = scene:solve { backend = "dynrelax", gtol = Q.gtol, progress = false, max_iter = o.max_iter,
                          name = "relaxed" }
  local row = identify(scene, set, r, "paper (" .. mode .. ")", Q.gtol)
  row.stage1 = r1.status
  row.iterations = r1.iterations + r.iterations
  row.time = r1.wall_time + r.wall_time
  return row
end

-- The branch in the arcs' opening angle (degrees) from `from` to 80 deg,
-- from the equilibrium at `from` the newton backend reaches from the flat
-- sheet (with the edges at `from`).  The continuation's parameter runs to 80 + `beyond` with the
-- angle held at 80 past 80: the branch steps past `to` (it stops at the
-- first point beyond it), and there the state no longer moves, so its last
-- point is the equilibrium at exactly 80 deg (converged to gtol), which is
-- identified with the set by its energy (1e-8 relative) and index (the
-- continuation restores the scene's configuration, so the state itself is
-- not at hand).
function M.continue(case, Q, set, o)
  o = o or {}
  local from, top = o.from or 0.0, math.deg(paper.angle)
  local scene <close> = paper.build(case, Q)
  local function set_angle(sc, a) sc:set_boundary(paper.boundary(case, Q, math.rad(math.min(a, top)))) end
  set_angle(scene, from)
  scene:set_configuration(nil)
  scene:solve { backend = "newton", gtol = Q.gtol, progress = false }
  local br = scene:continuation { parameter = "angle", from = from, to = top + (o.beyond or 1.0), step = o.step or 0.02,
    max_step = o.max_step or 0.05, min_step = 1e-4, max_points = 200, scale = top, gtol = Q.gtol, eigenvalues = 2,
    set = set_angle, csv = o.csv }
  local last = br[#br]
  br.last = last
  br.from = from
  if br.status == "end" then
    for k, q in ipairs(set) do
      if not br.reaches and q.index == last.index
        and math.abs(q.energy.total - last.energy.total) <= 1e-8 * math.abs(q.energy.total) then br.reaches = k end
    end
  end
  return br
end

-- the fraction of the sheet where the director lies within 30 degrees of X1,
-- and the share of those points in the middle third of X1 (nil if none)
function M.director_rotation(grid)
  local ang = grid["membrane.director_angle"]
  if not ang then return nil end
  local m, mid = 0, 0
  for i, v in ipairs(ang) do
    if v < math.rad(30) or v > math.rad(150) then
      m = m + 1
      if grid.X1[i] >= paper.l1 / 3 and grid.X1[i] <= 2 * paper.l1 / 3 then mid = mid + 1 end
    end
  end
  return m / #ang, m > 0 and mid / m or nil
end

return M
