--[[
tests/scenarios/loop_cone.lua - a disc with a radial director (a +1 defect)
on an unstructured mesh (lcem.scene{mesh = ...}, Loop subdivision
elements) forms a cone whose semi-angle is that of the frozen model.

    lcem run tests/scenarios/loop_cone.lua [--set study=true]

The frozen director energy (26) with beta = 0 is minimised at
lambda_par^2 = c^(2/3), lambda_perp^2 = c^(-1/3) along and across n0, with
c = 1 / (1/a - beta): d/dp and d/dq of k [(1/a - beta) p + q + 1/(p q)]
vanish at p^2 q = c, p q^2 = 1.  A radial n0 stretches radii by lambda_par
and circles by lambda_perp, which a cone of semi-angle phi does without
strain when sin phi = lambda_perp / lambda_par = sqrt(1/a - beta).

The disc (R = 2 mm, lcem's generator) starts from a small Gaussian bump
and is solved by Newton with the default second-order check, which must
certify a minimum.  The semi-angle is measured from the solved limit
surface at the physical vertices: the least-squares line of the height
|z - z_tip| against the distance rho from the tip's axis, over the
vertices with 0.3 R <= r <= 0.7 R (away from the tip, whose Laplacian
energy rounds it, and from the free edge), phi = atan(1 / slope).  It must
be within 1 degree of asin(lambda_perp / lambda_par) for ell = 0.1 mm and
0.05 mm at h = 0.15 mm.  docs/loop.md ("A cone from a +1 defect") records
the measurement against h and ell (--set study=true prints it): the
angle changes by less than 0.2 degree from h = 0.25 mm to 0.1 mm, and its
difference from the ideal cone is set by ell.

Also asserted: bad mesh values are errors naming this file and line,
given points on the annulus' flat start sample x = X and one in its hole
is refused as not on the sheet, and what the Loop scene does not have yet
refuses by name.
]]

local lcem = require "lcem"

local P = lcem.parameters {
  study = { default = false, doc = "print the angle against h and ell (docs/loop.md) instead of the test" },
}

local R, mu_t, a, beta = 2e-3, 7.937, 2.0, 0.0
local phi0 = math.deg(math.asin(math.sqrt(1 / a - beta)))
local function fail(fmt, ...) error("loop_cone: " .. fmt:format(...), 2) end

-- no guard at the defect X = 0: no quadrature point is there, and create()
-- sees the field at a quadrature point
local function radial(X1, X2) return X1, X2 end

local function disc(h, ell)
  return lcem.scene {
    mesh = { disc = { radius = R, h = h } }, threads = 2,
    terms = {
      lcem.term("frozen", { mu_t = mu_t, a = a, beta = beta, n0 = radial }, "membrane"),
      lcem.term("laplacian", { mu_t = mu_t, ell = ell }, "laplacian"),
    },
  }
end

-- The semi-angle (degrees) of the solved surface: the fit described above.
local function semi_angle(s)
  local smp = s:sample { fields = { "x" } }
  local tip, best = nil, math.huge
  for i, X in ipairs(smp.X) do
    local d = math.sqrt(X[1] ^ 2 + X[2] ^ 2)
    if d < best then best, tip = d, i end
  end
  local xa = smp.x[tip]
  local n, sx, sy, sxx, sxy = 0, 0, 0, 0, 0
  for i, X in ipairs(smp.X) do
    local r = math.sqrt(X[1] ^ 2 + X[2] ^ 2) / R
    if r >= 0.3 and r <= 0.7 then
      local x = smp.x[i]
      local rho, dz = math.sqrt((x[1] - xa[1]) ^ 2 + (x[2] - xa[2]) ^ 2), math.abs(x[3] - xa[3])
      n, sx, sy, sxx, sxy = n + 1, sx + rho, sy + dz, sxx + rho * rho, sxy + rho * dz
    end
  end
  local slope = (n * sxy - sx * sy) / (n * sxx - sx * sx)
  return math.deg(math.atan(1 / slope)), n
end

local function cone(h, ell)
  local s <close> = disc(h, ell)
  s:set_configuration(function(X1, X2) return X1, X2, 0.3 * R * math.exp(-4 * (X1 ^ 2 + X2 ^ 2) / R ^ 2) end)
  local r = s:solve { backend = "newton", gtol = 1e-8, progress = false }
  if r.status ~= "converged-gradient" then fail("h = %g, ell = %g: %s (%s)", h, ell, r.status, r.message) end
  local so = r.second_order
  if not (so.checked and so.minimum and so.certified) then
    fail("h = %g, ell = %g: the second-order check did not certify a minimum (lambda_min %s)", h, ell, so.lambda_min)
  end
  local phi, n = semi_angle(s)
  return phi, n, s:info(), r
end

if P.study then
  print(("Disc of radius R = %g mm (lcem's generator), a = %g, beta = %g, mu_t = %g N/m; Newton to gtol 1e-8; fit over 0.3 R <= r <= 0.7 R.\n")
    :format(R * 1e3, a, beta, mu_t))
  print("| h (mm) | triangles | control points | ell (mm) | fitted vertices | phi (deg) | phi - asin(lambda_perp / lambda_par) (deg) | Newton iterations | lambda_min (N/m^3) |")
  print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
  for _, ell in ipairs { 0.1e-3, 0.05e-3 } do
    for _, h in ipairs { 0.25e-3, 0.15e-3, 0.1e-3 } do
      local phi, n, info, r = cone(h, ell)
      print(("| %.2f | %d | %d | %.2f | %d | %.3f | %+.3f | %d | %.3e |"):format(h * 1e3, info.elements,
        info.control_points, ell * 1e3, n, phi, phi - phi0, r.iterations, r.second_order.lambda_min))
    end
  end
  print(("\nExpected: asin(sqrt(1/a - beta)) = %.3f deg (a = %g, beta = %g)."):format(phi0, a, beta))
  return
end

-- 1. the cone
for _, ell in ipairs { 0.1e-3, 0.05e-3 } do
  local phi, n = cone(0.15e-3, ell)
  print(("ell = %.2f mm, h = 0.15 mm: phi = %.3f deg from %d vertices, asin(lambda_perp / lambda_par) = %.3f deg")
    :format(ell * 1e3, phi, n, phi0))
  if not (math.abs(phi - phi0) < 1.0) then fail("ell = %g: phi = %.3f deg, expected %.3f within 1 deg", ell, phi, phi0) end
end

-- 2. bad mesh values: errors at this file and line, naming the value
local function expect_error(fn, pattern, what)
  local ok, msg = pcall(fn)
  if ok then fail("%s: no error", what) end
  if not tostring(msg):find("loop_cone.lua:%d+:") then fail("%s: message without file:line: %s", what, msg) end
  if not tostring(msg):find(pattern) then fail("%s: message %q lacks %q", what, msg, pattern) end
end
local terms = { lcem.term("laplacian", { ell = 0.1e-3 }) }
expect_error(function() return lcem.scene { mesh = { disc = { radius = -1, h = 0.1e-3 } }, terms = terms } end,
  "radius", "negative radius")
expect_error(function() return lcem.scene { mesh = { disc = { radius = 1e-3 } }, terms = terms } end, "'h'", "no h")
expect_error(function() return lcem.scene { mesh = { square = { h = 1 } }, terms = terms } end, "unknown generator",
  "unknown generator")
expect_error(function() return lcem.scene { mesh = "no/such/file.msh", terms = terms } end, "no/such/file.msh",
  "missing file")
expect_error(function() return lcem.scene { mesh = { polygon = { outer = { { 0, 0 }, { 1e-3, 0 } }, h = 1e-4 } },
  terms = terms } end, "polygon.outer has 2 points", "two-point polygon")
expect_error(function() return lcem.scene { mesh = { disc = { radius = 1e-3, h = 1e-4 } }, cells = { 4, 4 },
  terms = terms } end, "'cells' is of the rectangle", "cells with a mesh")

-- 3. what a Loop scene does not have yet refuses by name
local s <close> = lcem.scene { mesh = { annulus = { r1 = 0.5e-3, r2 = 1e-3, h = 0.2e-3 } }, terms = terms }
local info = s:info()
if not (info.elements > 0 and info.nodes > 0 and info.control_points > info.nodes) then
  fail("info: %d elements, %d nodes, %d control points", info.elements, info.nodes, info.control_points)
end
local nd = s:sample { fields = { "x", "displacement" } }
if #nd.X ~= info.nodes then fail("sample: %d points for %d vertices", #nd.X, info.nodes) end
-- the limit points of the boundary vertices lie on the limit curve, within
-- about (h/2)^2 / r1 = 0.02 mm of the circles through the vertices
for i, X in ipairs(nd.X) do
  local r = math.sqrt(X[1] ^ 2 + X[2] ^ 2)
  if r < 0.5e-3 - 2e-5 or r > 1e-3 + 2e-5 then fail("sample: vertex %d at r = %g outside the annulus", i, r) end
  if nd.displacement[i][1] ~= 0 or nd.displacement[i][3] ~= 0 then fail("sample: the flat start is displaced") end
end
local function refused(fn, feature)
  local ok, msg = pcall(fn)
  if ok or not tostring(msg):find("not available on an unstructured mesh yet", 1, true) then
    fail("%s: expected a refusal, got %s", feature, ok and "success" or msg)
  end
end
-- the VTU of the limit surface: the vertices and the triangles
local vtu = os.tmpname()
local w = s:write { vtu = vtu }
local fh = assert(io.open(vtu, "rb"))
local head = fh:read(4096)
fh:close()
os.remove(vtu)
local np, nc = head:match('NumberOfPoints="(%d+)" NumberOfCells="(%d+)"')
if not (w.points == info.nodes and w.cells == info.elements and tonumber(np) == info.nodes and tonumber(nc) == info.elements) then
  fail("write: %s points, %s cells (header %s, %s) for %d vertices, %d triangles", w.points, w.cells, np, nc, info.nodes,
    info.elements)
end
-- the gauges: the mean gauge and pins hold 6 coordinates (3-2-1), none holds nothing
for gauge, m in pairs { mean = 6, pins = 6, none = 0 } do
  local g <close> = lcem.scene { mesh = { disc = { radius = 1e-3, h = 0.3e-3 } }, gauge = gauge, terms = terms }
  local gi = g:info()
  if gi.constraints ~= m or gi.free ~= gi.dofs - m then
    fail("gauge = %s: %d constraints, %d free of %d", gauge, gi.constraints, gi.free, gi.dofs)
  end
end
-- given points on the annulus (its flat start: x = X), and one in the hole
local at = s:sample { points = { { 0.7e-3, 0 }, { 0, -0.9e-3 }, { -0.6e-3, 0.3e-3 } }, fields = { "x" } }
for i, X in ipairs(at.X) do
  if math.abs(at.x[i][1] - X[1]) > 1e-15 or math.abs(at.x[i][2] - X[2]) > 1e-15 or at.x[i][3] ~= 0 then
    fail("sample at points: x = {%s} at {%g, %g} on the flat start", table.concat(at.x[i], ", "), X[1], X[2])
  end
end
local okh, msgh = pcall(function() s:sample { points = { { 0.2e-3, 0 } } } end)
if okh or not tostring(msgh):find("is not on the sheet", 1, true) or not tostring(msgh):find("loop_cone.lua:%d+:") then
  fail("a point in the annulus' hole: %s", okh and "no error" or msgh)
end
refused(function() s:set_reference(function(X1, X2) return X1, X2, 0 end) end, "set_reference")
print("loop_cone: the cone's semi-angle within 1 deg; bad meshes and unavailable features refused")
