--[[
tests/scenarios/paper_map.lua - the machinery of scripts/study/paper_map.lua
(scripts/study/paper_map_lib.lua; docs/landscape.md, "The paper's cases
mapped") on the coarsest mesh, one reading: Down-Up, default reading,
frozen director, 12 x 5 cells.

Asserts:
  - every equilibrium scene:explore reports has gnorm <= gtol, an index that
    agrees with the sign of its lambda_min, and a grid CSV whose state is at
    distance 0 from itself and above the match distance from the others;
  - the newton backend from the blended-arc start is identified with the
    set's first equilibrium (explore's own newton end point): converged,
    the same index by scene:stability, state distance <= match_distance;
  - the continuation in the opening angle ends (status end) beyond 80 deg
    with the angle held there, its last two points the same equilibrium, and
    that equilibrium is one of explore's to 1e-8 relative energy with the
    same index;
  - paper.boundary: at the paper's angle the arcs of paper.build, at -angle
    the mirror image, at 0 the straight edges;
  - map.distance between a grid and its refinement (stride 2) on the common
    nodes;
  - bad readings (unknown key, the model as a key, an item without '=')
    are errors naming this file:line and the value.
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local map = dofile(here .. "/../../scripts/study/paper_map_lib.lua")

local P = paper.declare("down_up", {
  work = { default = "out/test_paper_map", doc = "directory of the equilibria's files" },
})
local function check(cond, fmt, ...)
  if not cond then error(("paper_map test: " .. fmt):format(...), 0) end
end

-- bad input first (cheap): each names this file's line and the value
local function refuses(text, want)
  local line = debug.getinfo(1, "l").currentline + 1
  local ok, msg = pcall(function() local Q = map.reading(P, text, "frozen"); return Q end) -- no tail call: it would hide this line
  check(not ok, "reading '%s' was accepted", text)
  check(msg:find("paper_map.lua:" .. line, 1, true), "reading '%s': no file:line %d in: %s", text, line, msg)
  check(msg:find(want, 1, true), "reading '%s': '%s' not in: %s", text, want, msg)
end
refuses("nokey=1", "'nokey'")
refuses("top_bottom=straight,model=frozen", "'model'")
refuses("reference", "'reference'")

-- paper.boundary against the arcs of paper.build
local Q = map.reading(P, "default", "frozen")
Q.cells, Q.gtol = "12x5", 1e-8
do
  local b80, bm, b0 = paper.boundary("down_up", Q), paper.boundary("down_up", Q, -paper.angle), paper.boundary("down_up", Q, 0)
  for _, s in ipairs { 0, 1e-3, paper.l2 / 2, paper.l2 } do
    local _, y, z = b80.left.curve(s, 0, s)
    local _, ym, zm = bm.left.curve(s, 0, s)
    local _, y0, z0 = b0.right.curve(s, paper.l1, s)
    check(math.abs(y - ym) <= 1e-15 and math.abs(z + zm) <= 1e-15, "boundary(-angle) at s = %g: y %g/%g z %g/%g", s, y,
      ym, z, zm)
    check(y0 == s and z0 == 0, "boundary(0) at s = %g: y = %g, z = %g", s, y0, z0)
    check(s == 0 or s == paper.l2 or z < 0, "Down-Up's left arc bulges down: z(%g) = %g", s, z)
  end
end

-- the arcs at a tiny angle: z against its small-angle limit
-- sign * angle / (2 l2) * (s (l2 - s)), which the difference
-- cos(phi) - cos(angle/2) lost to cancellation (off by 1e-8 m at 1e-9 rad)
do
  for _, ang in ipairs { 1e-9, 1e-6 } do
    local b = paper.boundary("down_up", Q, ang)
    for _, s in ipairs { 1e-4, paper.l2 / 3, paper.l2 / 2 } do
      local _, _, z = b.right.curve(s, paper.l1, s)
      local want = ang / (2 * paper.l2) * s * (paper.l2 - s)
      check(math.abs(z - want) <= 1e-6 * want, "arc at angle %g at s = %g: z = %.17g, small-angle limit %.17g", ang, s,
        z, want)
    end
  end
end

-- map.distance on a grid and its refinement by 2 (3 x 2 points against 5 x 3)
do
  local a, b = { x = {}, y = {}, z = {} }, { x = {}, y = {}, z = {} }
  for j = 0, 2 do for i = 0, 4 do
    local n = #b.x + 1
    b.x[n], b.y[n], b.z[n] = i, j, i * j
  end end
  for j = 0, 1 do for i = 0, 2 do
    local n = #a.x + 1
    a.x[n], a.y[n], a.z[n] = 2 * i, 2 * j, 4 * i * j + (n == 6 and 1 or 0)
  end end
  local d = map.distance(a, b, 2, 3)
  check(math.abs(d - math.sqrt(1 / 6) / math.sqrt(map.area)) <= 1e-12 * d, "distance on the common nodes: %.17g", d)
end

lcem.mkdir(P.work)
local set = map.explore("down_up", Q, { out = P.work, solutions = 4 })
check(#set >= 1, "explore found no equilibrium")
for k, q in ipairs(set) do
  check(q.energy.gnorm <= Q.gtol, "equilibrium %d: gnorm %.3e > gtol", k, q.energy.gnorm)
  check((q.index == 0) == (q.lam_min > 0), "equilibrium %d: index %d with lambda_min %.4e", k, q.index, q.lam_min)
  check(map.distance(q.grid, q.grid) == 0, "equilibrium %d: distance to itself", k)
  for j = k + 1, #set do
    local d = map.distance(q.grid, set[j].grid)
    check(d > map.match_distance, "equilibria %d and %d at distance %.3e <= the match distance", k, j, d)
  end
end
check(set[1].found_by == "backend", "the first equilibrium is found by %s, not the newton backend", set[1].found_by)

local row = map.backend("down_up", Q, set, "newton", { max_iter = 1000 })
check(row.converged and row.gnorm <= Q.gtol, "newton from the blended-arc start: %s, gnorm %.3e", row.status, row.gnorm)
check(row.equilibrium == 1 and not row.new, "newton's end point is %s (nearest %d at %.3e), not equilibrium 1",
  tostring(row.equilibrium), row.nearest, row.distance)
check(row.distance <= map.match_distance and row.index == set[1].index,
  "newton's end point: distance %.3e, index %d against %d", row.distance, row.index, set[1].index)
check(math.abs(row.energy.total - set[1].energy.total) <= 1e-9 * math.abs(set[1].energy.total),
  "newton's end point: energy %.12e against %.12e J", row.energy.total, set[1].energy.total)

local br = map.continue("down_up", Q, set, { from = 0.5 })
check(br.status == "end", "continuation: status %s at %.3f deg", br.status, br[#br].parameter)
local last, prev = br[#br], br[#br - 1]
check(last.parameter >= 80 and last.energy.gnorm <= Q.gtol, "continuation's last point at %.4f deg, gnorm %.3e",
  last.parameter, last.energy.gnorm)
if prev.parameter >= 80 then
  check(math.abs(prev.energy.total - last.energy.total) <= 1e-10 * math.abs(last.energy.total),
    "beyond 80 deg the state moved: %.12e, %.12e J", prev.energy.total, last.energy.total)
end
check(br.reaches, "the branch's end at 80 deg (index %d, %.12e J) is none of explore's %d equilibria", last.index,
  last.energy.total, #set)
local q = set[br.reaches]
check(q.index == last.index and math.abs(q.energy.total - last.energy.total) <= 1e-8 * math.abs(q.energy.total),
  "the branch's end against equilibrium %d: index %d/%d, %.12e/%.12e J", br.reaches, last.index, q.index,
  last.energy.total, q.energy.total)
print(("paper_map test: %d equilibria, newton -> 1 at %.2e, branch %d points -> equilibrium %d"):format(#set,
  row.distance, #br, br.reaches))
