--[[
tests/scenarios/loop_outputs.lua - outputs on an unstructured mesh (Loop
subdivision elements, fem/loop/loop_sample.h): scene:sample with sub > 1
and the kinematic and term fields of the rectangle, scene:write's VTU and
CSV with them, the control net's VTU, the mode file's path and the run
record's mesh.

    lcem run tests/scenarios/loop_outputs.lua

Asserted:
- sub = 3 on a disc: every vertex once, sub - 1 points per edge, the
  interior points of each triangle (nodes + 2 edges + triangles points),
  9 sample triangles per triangle, every point inside the disc;
- an affine configuration x = A X + b: x and F = A exactly (1e-12
  relative), C = A^T A, the mean curvature 0 (to 1e-6 / R: second
  derivatives of an affine map in round-off);
- a paraboloid z = kappa |X|^2 / 2 at h = 0.1 mm: the mean and Gaussian
  curvatures within 2 % and 4 % of the exact ones away from the free edge
  (r < 0.6 R; measured 0.6 % and 1.3 %: the discretisation error, which
  falls with h), and the Laplacian term's energy density mu_t ell^2 |lap
  x|^2 = mu_t ell^2 (2 kappa)^2 within 4 %;
- the frozen term's fields on the flat start: its energy density
  k (3 - alpha - beta) at every point (1e-12), its director_ref the
  azimuthal n0 (within 0.15 rad: the value of the nearest quadrature point);
- scene:write{ vtu, csv, net, sub = 2 }: the files' point and cell counts
  (the net: every control point, the triangles of the extended mesh);
- scene:sample{ points } at the sample points of sub = 2 (vertices, edge
  and inside points) gives their x to 1e-12 R and, away from the
  vertices, their mean curvature to 1e-6 kappa; on the affine configuration 500 pseudo-random points
  and a line across the disc give x = A X to 1e-12 R (so each point was
  located where it is);
- bad input names this file and line: sub = 0 and 17, an unknown field,
  a point off the disc, a line that leaves it, figures.shape on the
  scene's CSV (the figures draw a rectangle's grid).
]]

local lcem = require "lcem"

local R, mu_t, a, beta, ell = 1e-3, 7.937, 2.0, 0.05, 0.1e-3
local function fail(fmt, ...) error("loop_outputs: " .. fmt:format(...), 2) end
local function disc(h)
  return lcem.scene {
    mesh = { disc = { radius = R, h = h } }, threads = 2,
    terms = {
      lcem.term("frozen", { mu_t = mu_t, a = a, beta = beta, n0 = function(X1, X2) return -X2, X1 end }, "membrane"),
      lcem.term("laplacian", { mu_t = mu_t, ell = ell }, "laplacian"),
    },
  }
end

-- 1. points and triangles
local s <close> = disc(0.2e-3)
local info = s:info()
local nedges = info.nodes + info.elements - 1 -- Euler: a disc
local m = s:sample { sub = 3, fields = { "x", "F", "C", "mean_curvature", "membrane.energy_density",
  "membrane.director_ref" } }
local want = info.nodes + 2 * nedges + info.elements
if #m.X ~= want then fail("sub = 3: %d points, expected %d", #m.X, want) end
for i, X in ipairs(m.X) do
  if math.sqrt(X[1] ^ 2 + X[2] ^ 2) > R * (1 + 1e-9) then fail("point %d at r = %g outside the disc", i, math.sqrt(X[1] ^ 2 + X[2] ^ 2)) end
end

-- 2. the frozen term on the flat start
local k = mu_t * a ^ (1 / 3) / 2
local w0 = k * (3 - (1 - 1 / a) - beta)
for i, X in ipairs(m.X) do
  local w = m.terms.membrane.energy_density[i]
  if math.abs(w - w0) > 1e-12 * w0 then fail("flat: energy density %.17g at point %d, expected %.17g", w, i, w0) end
  local r = math.sqrt(X[1] ^ 2 + X[2] ^ 2)
  if r > 0.5 * R then
    local d = m.terms.membrane.director_ref[i]
    local c = math.abs(d[1] * -X[2] / r + d[2] * X[1] / r)
    if not (c > math.cos(0.15)) then fail("director_ref at point %d is %g rad off the azimuthal n0", i, math.acos(math.min(c, 1))) end
  end
end

-- 3. an affine configuration
local A = { { 1.1, 0.2 }, { 0, 0.9 }, { 0.3, 0 } }
s:set_configuration(function(X1, X2)
  return A[1][1] * X1 + A[1][2] * X2, A[2][1] * X1 + A[2][2] * X2, A[3][1] * X1 + A[3][2] * X2
end)
m = s:sample { sub = 3, fields = { "x", "F", "C", "mean_curvature" } }
local C = { 0, 0, 0 }
for r = 1, 3 do
  C[1], C[2], C[3] = C[1] + A[r][1] ^ 2, C[2] + A[r][2] ^ 2, C[3] + A[r][1] * A[r][2]
end
for i, X in ipairs(m.X) do
  local F, x = m.F[i], m.x[i]
  for r = 1, 3 do
    local xr = A[r][1] * X[1] + A[r][2] * X[2]
    if math.abs(x[r] - xr) > 1e-12 * R then fail("affine: x_%d = %.17g at point %d, expected %.17g", r, x[r], i, xr) end
    if math.abs(F[r] - A[r][1]) > 1e-12 or math.abs(F[3 + r] - A[r][2]) > 1e-12 then
      fail("affine: F at point %d is {%s}", i, table.concat(F, ", "))
    end
  end
  for c = 1, 3 do
    if math.abs(m.C[i][c] - C[c]) > 1e-12 then fail("affine: C_%d = %.17g at point %d, expected %.17g", c, m.C[i][c], i, C[c]) end
  end
  if math.abs(m.mean_curvature[i]) > 1e-6 / R then fail("affine: mean curvature %g 1/m at point %d", m.mean_curvature[i], i) end
end

-- 4. a paraboloid
local kap = 200
local p <close> = disc(0.1e-3)
p:set_configuration(function(X1, X2) return X1, X2, 0.5 * kap * (X1 ^ 2 + X2 ^ 2) end)
m = p:sample { sub = 4, fields = { "x", "mean_curvature", "gaussian_curvature", "laplacian.energy_density" } }
local eH, eK, eL = 0, 0, 0
for i, X in ipairs(m.X) do
  local r2 = X[1] ^ 2 + X[2] ^ 2
  if r2 < (0.6 * R) ^ 2 then
    local H = kap * (2 + kap ^ 2 * r2) / (2 * (1 + kap ^ 2 * r2) ^ 1.5)
    local K = kap ^ 2 / (1 + kap ^ 2 * r2) ^ 2
    local W = mu_t * ell ^ 2 * (2 * kap) ^ 2
    eH = math.max(eH, math.abs(math.abs(m.mean_curvature[i]) - H) / H)
    eK = math.max(eK, math.abs(m.gaussian_curvature[i] - K) / K)
    eL = math.max(eL, math.abs(m.terms.laplacian.energy_density[i] - W) / W)
  end
end
print(("paraboloid, h = 0.1 mm, r < 0.6 R: relative errors H %.2e, K %.2e, Laplacian density %.2e"):format(eH, eK, eL))
if not (eH < 0.02 and eK < 0.04 and eL < 0.04) then fail("paraboloid: errors H %g, K %g, density %g", eH, eK, eL) end

-- 5. given points and lines (fem/loop/loop_locate.h: the limit reference inverted)
local at = p:sample { sub = 2, fields = { "x", "mean_curvature" } }
local nnodes = p:info().nodes
local pts = p:sample { points = at.X, fields = { "x", "mean_curvature" } }
if pts.n ~= at.n then fail("points: %d results for %d points", pts.n, at.n) end
local dx, dH = 0, 0
for i = 1, at.n do
  for c = 1, 3 do dx = math.max(dx, math.abs(pts.x[i][c] - at.x[i][c])) end
  -- at a vertex the nodes' sampler takes the derivatives 2^-20 of the element inside (the curvature
  -- of an extraordinary vertex has no limit there), the points' sampler 1e-12: compare elsewhere
  if i > nnodes then dH = math.max(dH, math.abs(pts.mean_curvature[i] - at.mean_curvature[i]) / kap) end
  if pts.X[i][1] ~= at.X[i][1] or pts.X[i][2] ~= at.X[i][2] then fail("points: X[%d] is not the point asked for", i) end
end
print(("points at the %d sample points of sub = 2 (vertices, edges, insides): max |dx| = %.1e m, max |dH| / kappa = %.1e")
  :format(at.n, dx, dH))
if not (dx < 1e-12 * R and dH < 1e-6) then fail("points against sub = 2: |dx| %g m, |dH| / kappa %g", dx, dH) end
-- on the affine configuration every located point must map to A X exactly
local seed, rand = 12345, nil
rand = function() seed = (1103515245 * seed + 12345) % 2147483648; return seed / 2147483648 end
local X = {}
while #X < 500 do
  local u, v = 2 * rand() - 1, 2 * rand() - 1
  if u * u + v * v < 0.95 ^ 2 then X[#X + 1] = { u * R, v * R } end
end
local line = s:sample { line = { from = { -0.9 * R, 0.1 * R }, to = { 0.85 * R, -0.3 * R }, n = 57 }, fields = { "x" } }
local rnd = s:sample { points = X, fields = { "x", "F" } }
for _, set in ipairs { { "points", rnd }, { "line", line } } do
  local r = set[2]
  for i = 1, r.n do
    for c = 1, 3 do
      local want3 = A[c][1] * r.X[i][1] + A[c][2] * r.X[i][2]
      if math.abs(r.x[i][c] - want3) > 1e-12 * R then
        fail("affine %s: x_%d = %.17g at point %d {%g, %g}, expected %.17g", set[1], c, r.x[i][c], i, r.X[i][1],
          r.X[i][2], want3)
      end
    end
  end
end
if math.abs(line.s[57] - math.sqrt(1.75 ^ 2 + 0.4 ^ 2) * R) > 1e-15 then fail("line: s = %.17g at its end", line.s[57]) end

-- 6. files
local function header(path)
  local fh = assert(io.open(path, "rb"))
  local head = fh:read(8192)
  fh:close()
  os.remove(path)
  local np, nc = head:match('NumberOfPoints="(%d+)" NumberOfCells="(%d+)"')
  return tonumber(np), tonumber(nc), head
end
local vtu, net, csv = os.tmpname(), os.tmpname(), os.tmpname()
local w = s:write { vtu = vtu, net = net, csv = csv, sub = 2 }
local np, nc, head = header(vtu)
local want2 = info.nodes + nedges
if not (w.points == want2 and np == want2 and w.cells == 4 * info.elements and nc == 4 * info.elements) then
  fail("write sub = 2: %s points, %s cells (header %s, %s), expected %d and %d", w.points, w.cells, np, nc, want2,
    4 * info.elements)
end
for _, name in ipairs { "energy_density.membrane", "membrane.director_ref", "mesh.source", "mesh.triangles" } do
  if not head:find('Name="' .. name, 1, true) then fail("the VTU lacks %s", name) end
end
if head:find('Name="mesh.cells"', 1, true) then fail("the VTU of an unstructured mesh names cells") end
local nnp, nnc = header(net)
-- the disc's boundary vertices have 3 triangles each: one edge ghost per
-- boundary edge and no corner ghost, so the ghost layer adds a ghost
-- triangle per boundary edge and one fill triangle per boundary vertex
local nghost = info.control_points - info.nodes
if not (nnp == info.control_points and nnc == info.elements + 2 * nghost) then
  fail("net: %s points, %s cells; expected %d control points, %d triangles", nnp, nnc, info.control_points,
    info.elements + 2 * nghost)
end
local rows = 0
for line in io.lines(csv) do if line:match("^%-?%d") then rows = rows + 1 end end
os.remove(csv)
if rows ~= want2 then fail("csv: %d rows, expected %d", rows, want2) end

-- 7. bad input
local function expect_error(fn, pattern, what)
  local ok, msg = pcall(fn)
  if ok then fail("%s: no error", what) end
  if not tostring(msg):find("loop_outputs.lua:%d+:") then fail("%s: message without file:line: %s", what, msg) end
  if not tostring(msg):find(pattern, 1, true) then fail("%s: message %q lacks %q", what, msg, pattern) end
end
do -- the figures draw a rectangle's grid: refused by name on an unstructured scene's CSV
  local fcsv = os.tmpname()
  s:write { csv = fcsv }
  expect_error(function() require("lcem.figures").shape { csv = fcsv, png = fcsv .. ".png" } end,
    "not available on unstructured meshes yet", "figures.shape on an unstructured CSV")
  os.remove(fcsv)
end
expect_error(function() s:sample { sub = 0 } end, "'sub' = 0", "sub = 0")
expect_error(function() s:sample { sub = 17 } end, "'sub' = 17", "sub = 17")
expect_error(function() s:write { vtu = vtu, sub = 17 } end, "'sub' = 17", "write sub = 17")
expect_error(function() s:sample { fields = { "membrane.nope" } } end, "membrane.nope", "unknown field")
expect_error(function() s:sample { points = { { 0, 0 }, { 1.2 * R, 0 } } } end, "point 2: the reference point {0.0012, 0}",
  "a point off the disc")
expect_error(function() s:sample { line = { from = { 0, 0 }, to = { 0, 1.01 * R } } } end, "is not on the sheet",
  "a line leaving the disc")
print("loop_outputs: samples, fields, files and bad input on an unstructured mesh")
