--[[
tests/scenarios/loop_bc.lua - prescribed boundaries of a scene on an
unstructured mesh (lcem.scene{mesh = ..., boundary = { name = B }}, Loop
elements, docs/loop.md "Prescribed boundaries").

    lcem run tests/scenarios/loop_bc.lua --set out=DIR

1. A uniformly stretched disc.  The disc (R = 1 mm, lcem's generator) has
   its edge "outer" positioned on x = s X (s = 1.3) and the frozen model
   (26) with a Laplacian term; the solve starts from a wavy, lifted
   configuration.  The uniform stretch x = s X is the exact minimiser: it
   satisfies the boundary condition, its Laplacian vanishes, and its
   stress k [(2 - alpha) s^2 ... ] is uniform, so it is in equilibrium, and
   in tension (dW/ds > 0), so flat is stable.  Asserted: the membrane
   energy equals W(s^2 I) A with A the discrete reference area, read as the
   energy of the same scene at s = 1 divided by W(I) (so the ratio is
   exact: W(s^2 I) / W(I) = 1.15410...), to 1e-9, and every vertex within
   1e-9 m of s X.  The same with the edge clamped at s = 1 (the default
   slope, the reference's: the answer is x = X), and after
   scene:set_boundary moves the edge to s = 1.2.  A wrong tie or a wrong fit
   of the edge leaves the edge off s X by the fit's error (order h^4 of the
   curve's curvature: 1e-7 m here for a circle of the same radius) and the
   energy off by that relative amount, far above 1e-9.
   Imposed weakly (impose = "weak", the penalty of bc/weakbc.h, every
   control point free): with the Laplacian term alone s X (Loop
   reproduces it) zeroes both the term and the penalty, so it is the
   minimiser: every vertex within 1e-12 m of s X (measured below 1e-16),
   after set_boundary too, and clamped at s = 1.  With the membrane in
   tension a penalty is not exact (the traction moves the trace by about
   f / mu): max |x - s X| must be below 1e-5 m at h = 0.2 mm and fall at
   order 1.5 or more from h = 0.2 to 0.1 mm (measured 4.6e-6 m and
   9.1e-7 m, order 2.3).  With free edges only, impose = "weak" has
   nothing to impose: the mean gauge's sheet, penalty 0.
   With levels = 3 (the disc refined twice) and a saddle-shaped positioned
   edge, the coarse-to-fine solve reaches the direct solve's energy on the
   finest mesh to 1e-10, and every coarse level's energy is within 1e-4 of
   it: each level carries the boundary.
2. The generators' names (annulus "outer"/"inner", polygon "outer",
   "hole1", "hole2") and a gmsh file's physical curves by name and by tag.
3. Bad input, each an error naming this file and line and the value: a
   boundary the mesh does not have (the message lists those it has), a
   physical surface, an interior physical curve, a prescription that
   returns a non-finite value, the same boundary twice (by name and tag;
   through two groups sharing a curve), a rectangle's 'length', pins with a
   prescribed boundary.
]]

local lcem = require "lcem"
local msh = require "lcem.msh"

local P = lcem.parameters {
  out = { default = ".", doc = "directory for the mesh files this test writes" },
}

local function fail(fmt, ...) error("loop_bc: " .. fmt:format(...), 2) end

local mu_t, a, R = 7.937, 2.0, 1e-3
local k = mu_t * a ^ (1 / 3) / 2
-- (26) with beta = 0 at C = s^2 I: tr C = 2 s^2, det C = s^4, |Cn|^2 / n.Cn = s^2
local function W(s) return k * ((2 - (1 - 1 / a)) * s * s + s ^ -4) end

local function terms()
  return { lcem.term("frozen", { mu_t = mu_t, a = a, beta = 0, n0 = { 1, 0 } }, "membrane"),
           lcem.term("laplacian", { mu_t = mu_t, ell = 0.1e-3 }, "laplacian") }
end
local function stretch(s) return function(X1, X2) return s * X1, s * X2, 0 end end

local function disc(s)
  return lcem.scene { mesh = { disc = { radius = R, h = 0.2e-3 } }, threads = 2, terms = terms(),
    boundary = { outer = { kind = "positioned", curve = stretch(s) } } }
end

-- 1. the stretched disc
local area = disc(1):evaluate().terms.membrane / W(1)
if not (area > 0.9 * math.pi * R * R and area < math.pi * R * R) then
  fail("reference area %.6e m^2 is not that of the disc's limit domain (a little below pi R^2 = %.6e)", area,
    math.pi * R * R)
end
local function check_stretched(sc, s, what, A)
  A = A or area
  sc:set_configuration(function(X1, X2)
    return X1 + 2e-5 * math.sin(3e3 * X2), X2 + 1e-5 * math.cos(2e3 * X1), 5e-5 * math.cos(1.5e3 * X1)
  end)
  local r = sc:solve { backend = "newton", gtol = 1e-12, progress = false }
  if r.status ~= "converged-gradient" then fail("%s: %s (%s)", what, r.status, r.message) end
  local e = sc:evaluate()
  local rel = e.terms.membrane / (W(s) * A) - 1
  local smp = sc:sample { fields = { "x" } }
  local dev = 0
  for i, X in ipairs(smp.X) do
    local x = smp.x[i]
    dev = math.max(dev, math.abs(x[1] - s * X[1]), math.abs(x[2] - s * X[2]), math.abs(x[3]))
  end
  print(("%s: s = %.2f, membrane %.12e J vs W(s^2 I) A = %.12e J (rel. %.1e), laplacian %.1e J, max |x - s X| = %.1e m")
    :format(what, s, e.terms.membrane, W(s) * A, rel, e.terms.laplacian, dev))
  if not (math.abs(rel) < 1e-9) then fail("%s: membrane energy off W(s^2 I) A by %.3e (relative)", what, rel) end
  if not (dev < 1e-9) then fail("%s: a vertex is %.3e m off the stretched disc", what, dev) end
end
do
  local sc <close> = disc(1.3)
  check_stretched(sc, 1.3, "positioned")
  sc:set_boundary { outer = { kind = "positioned", curve = stretch(1.2) } }
  check_stretched(sc, 1.2, "set_boundary")
  sc:set_boundary { outer = "free" }
  local info = sc:info()
  if info.free ~= 3 * info.control_points - 6 then
    fail("set_boundary{outer = \"free\"}: %d free of %d control points (expected all but the 6 pinned by the gauge)",
      info.free, info.control_points)
  end
end
do -- clamped with the default slope (the reference's: dx/dnu = nu), so the exact answer is x = X
  local sc <close> = lcem.scene { mesh = { disc = { radius = R, h = 0.2e-3 } }, threads = 2, terms = terms(),
    boundary = { outer = { kind = "clamped", curve = stretch(1) } } }
  check_stretched(sc, 1, "clamped")
end

-- 1b. imposed weakly (the penalty of bc/weakbc.h)
local function wavy(X1, X2)
  return X1 + 2e-5 * math.sin(3e3 * X2), X2 + 1e-5 * math.cos(2e3 * X1), 5e-5 * math.cos(1.5e3 * X1)
end
local function weak_disc(kind, s, h, membrane)
  local t = membrane and terms() or { terms()[2] }
  return lcem.scene { mesh = { disc = { radius = R, h = h or 0.2e-3 } }, threads = 2, terms = t, impose = "weak",
    boundary = { outer = { kind = kind, curve = stretch(s) } } }
end
local function weak_solve(sc, s, what)
  sc:set_configuration(wavy)
  local r = sc:solve { backend = "newton", gtol = 1e-12, progress = false }
  if not r.status:find("^converged") then fail("%s: %s (%s)", what, r.status, r.message) end
  local e, smp, dev = sc:evaluate(), sc:sample { fields = { "x" } }, 0
  for i, X in ipairs(smp.X) do
    local x = smp.x[i]
    dev = math.max(dev, math.abs(x[1] - s * X[1]), math.abs(x[2] - s * X[2]), math.abs(x[3]))
  end
  local info = sc:info()
  print(("%s: s = %.2f, laplacian %.1e J, penalty %.1e J, max |x - s X| = %.2e m, %d free coordinates of %d control points")
    :format(what, s, e.terms.laplacian, e.penalty, dev, info.free, info.control_points))
  if info.free ~= 3 * info.control_points then fail("%s: a penalty fixes no control point (%d free)", what, info.free) end
  return dev, e
end
do
  local sc <close> = weak_disc("positioned", 1.3)
  for _, st in ipairs { 1.3, 1.2 } do
    if st ~= 1.3 then sc:set_boundary { outer = { kind = "positioned", curve = stretch(st) } } end
    local dev, e = weak_solve(sc, st, st == 1.3 and "weak, positioned" or "weak, set_boundary")
    if not (dev < 1e-12 and e.penalty < 1e-25) then fail("weak at s = %.2f: %.3e m off s X", st, dev) end
  end
  local cl <close> = weak_disc("clamped", 1)
  local dev = weak_solve(cl, 1, "weak, clamped")
  if not (dev < 1e-12) then fail("weak, clamped: %.3e m off X", dev) end
  -- with the membrane in tension the penalty is consistent to an order, not exact
  local d1 = weak_solve(weak_disc("positioned", 1.3, 0.2e-3, true), 1.3, "weak with the membrane, h = 0.2 mm")
  local d2 = weak_solve(weak_disc("positioned", 1.3, 0.1e-3, true), 1.3, "weak with the membrane, h = 0.1 mm")
  print(("weak with the membrane: order of max |x - s X| %.2f"):format(math.log(d1 / d2, 2)))
  if not (d1 < 1e-5 and d1 / d2 > 2 ^ 1.5) then
    fail("weak with the membrane: max |x - s X| = %.3e m (h = 0.2 mm), %.3e m (h = 0.1 mm): not order 1.5", d1, d2)
  end
end
-- free edges only: impose = "weak" has nothing to impose (the mean gauge's free sheet, no penalty)
do
  local sc <close> = lcem.scene { mesh = { disc = { radius = R, h = 0.3e-3 } }, terms = terms(), impose = "weak" }
  local info, e = sc:info(), sc:evaluate()
  if info.free ~= 3 * info.control_points - 6 or e.penalty ~= 0 then
    fail("weak, free edges only: %d free of %d control points, penalty %g J", info.free, info.control_points, e.penalty)
  end
end

-- 1c. coarse-to-fine levels with the boundary: every level fits the same curve on its own edges
do
  local saddle = function(X1, X2) return 1.1 * X1, 1.1 * X2, 0.1 * (X1 * X1 - X2 * X2) / R end
  local function solve(levels)
    local sc <close> = lcem.scene { mesh = { disc = { radius = R, h = 0.4e-3 } }, levels = 3, threads = 2,
      terms = terms(), boundary = { outer = { kind = "positioned", curve = saddle } } }
    local r = sc:solve { backend = "newton", gtol = 1e-11, levels = levels, progress = false }
    if r.status ~= "converged-gradient" then fail("levels = %d, saddle boundary: %s (%s)", levels, r.status, r.message) end
    return r
  end
  local direct, cf = solve(1), solve(3)
  local rel = math.abs(cf.energy.total / direct.energy.total - 1)
  print(("levels = 3, saddle boundary: %.15e J against the direct solve's %.15e J (relative %.1e), %d levels")
    :format(cf.energy.total, direct.energy.total, rel, #cf.levels))
  if not (rel < 1e-10 and #cf.levels == 3) then
    fail("levels = 3 with a positioned boundary: %.15e J, direct %.15e J, %d levels", cf.energy.total,
      direct.energy.total, #cf.levels)
  end
  -- a coarse level without the boundary would end far from the fine energy (measured: 3e-5 and 1.2e-5 off)
  for k, lv in ipairs(cf.levels) do
    if not (math.abs(lv.energy / cf.energy.total - 1) < 1e-4) then
      fail("level %d (%d triangles) ends at %.9e J, the fine level at %.9e J: its boundary is not the fine one's", k,
        lv.elements, lv.energy, cf.energy.total)
    end
  end
end

-- 2. names: the generators' loops, a gmsh file's physical curves by name and tag
do
  local function annulus(st)
    return lcem.scene { mesh = { annulus = { r1 = 0.5e-3, r2 = 1e-3, h = 0.2e-3 } }, terms = terms(), threads = 2,
      boundary = { outer = { kind = "positioned", curve = stretch(st) }, inner = { kind = "positioned", curve = stretch(st) } } }
  end
  local ann <close> = annulus(1.1)
  check_stretched(ann, 1.1, "annulus, outer and inner", annulus(1):evaluate().terms.membrane / W(1))
  local pol <close> = lcem.scene {
    mesh = { polygon = { outer = { { 0, 0 }, { 4e-3, 0 }, { 4e-3, 2e-3 }, { 0, 2e-3 } },
                         holes = { { { 0.5e-3, 0.5e-3 }, { 1.2e-3, 0.5e-3 }, { 1.2e-3, 1.5e-3 } },
                                   { { 2.5e-3, 0.6e-3 }, { 3.5e-3, 0.6e-3 }, { 3e-3, 1.4e-3 } } }, h = 0.25e-3 } },
    terms = terms(), boundary = { hole1 = { kind = "positioned", curve = stretch(1) }, hole2 = "free" } }
  local ok, msg = pcall(function() pol:set_boundary { hole3 = "free" } end)
  if ok or not msg:find("hole1, hole2") and not msg:find("hole2, hole1") then
    fail("polygon: hole3 is not refused with the names: %s", tostring(msg))
  end
end
local m = msh.lattice { size = { 2e-3, 1e-3 }, cells = { 8, 4 }, flips = 4, jitter = 0.1 }
-- an interior physical curve "mid" (the line X1 = 1 mm) and a group "edges" sharing the left curve
m.curves[#m.curves + 1] = { tag = 6, phys = { 6 }, edges = {} }
for j = 0, 3 do table.insert(m.curves[#m.curves].edges, { m.id(4, j), m.id(4, j + 1) }) end
m.groups[#m.groups + 1] = { dim = 1, tag = 6, name = "mid" }
table.insert(m.curves[1].phys, 7)
m.groups[#m.groups + 1] = { dim = 1, tag = 7, name = "edges" }
local file = P.out .. "/loop_bc_rect.msh"
msh.write(file, m)
do
  local sc <close> = lcem.scene { mesh = file, terms = terms(),
    boundary = { left = { kind = "positioned", curve = stretch(1) }, [2] = { kind = "clamped", curve = stretch(1) } } }
  local info = sc:info()
  if not (info.free < 3 * info.control_points - 6) then fail("gmsh: the boundaries fixed nothing") end
end

-- 3. bad input
local function expect_error(fn, pattern, what)
  local ok, msg = pcall(fn)
  if ok then fail("%s: no error", what) end
  msg = tostring(msg)
  if not msg:find("loop_bc.lua:%d+:") then fail("%s: message without file:line: %s", what, msg) end
  if not msg:find(pattern) then fail("%s: message %q lacks %q", what, msg, pattern) end
  print(("%s: %s"):format(what, msg))
end
local pos = { kind = "positioned", curve = stretch(1) }
local function rect(b, extra)
  local t = { mesh = file, terms = terms(), boundary = b }
  for key, v in pairs(extra or {}) do t[key] = v end
  return function() return lcem.scene(t) end
end
expect_error(rect { middle = pos }, "has no boundary 'middle'; it has: left %(physical curve 1%), right", "unknown name")
expect_error(rect { [9] = pos }, "has no boundary 9;", "unknown tag")
expect_error(rect { sheet = pos }, "'sheet' is a physical surface %(tag 5%), not a boundary curve", "surface group")
expect_error(rect { mid = pos }, "physical curve 'mid' %(tag 6%) has no edge on the boundary", "interior curve")
expect_error(rect { left = { kind = "positioned", curve = function(X1, X2) return X1, X2, 0 / 0 end } },
  "curve returned nan as value 3 at X = ", "non-finite curve")
expect_error(rect { right = { kind = "clamped", curve = stretch(1), slope = function() return 1, math.huge, 0 end } },
  "slope returned inf as value 2", "non-finite slope")
expect_error(rect { left = pos, [1] = pos }, "boundary 'left' is given twice %(by its name and by its tag 1%)",
  "name and tag")
expect_error(rect { left = pos, edges = pos }, "prescribed twice: its curve 1 is part of boundary", "shared curve")
expect_error(rect { left = { kind = "positioned", curve = stretch(1), length = 1e-3 } }, "'length' is the arc length",
  "length")
expect_error(rect({ left = pos }, { gauge = "pins" }), "pins .* with a prescribed boundary", "pins")
expect_error(function() return lcem.scene { mesh = { disc = { radius = R, h = 0.3e-3 } }, terms = terms(),
  boundary = { left = pos } } end, "no boundary 'left'; it has: outer", "rectangle edge on a disc")
do
  local sc <close> = lcem.scene { mesh = file, terms = terms(), boundary = { left = pos } }
  expect_error(function() sc:set_boundary { edges = pos } end, "prescribed twice: its curve 1", "set_boundary twice")
  sc:set_boundary { right = pos } -- the failed call left the scene as it was
  sc:evaluate()
end
print("loop_bc: all checks passed")
