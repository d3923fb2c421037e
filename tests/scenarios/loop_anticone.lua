--[[
tests/scenarios/loop_anticone.lua - a disc with an azimuthal director (a +1
defect of the other kind) on an unstructured mesh forms an anticone
(e-cone) whose excess angle is that of the frozen model.

    lcem run tests/scenarios/loop_anticone.lua [--set study=true]

The frozen director energy (26) with beta = 0 is stress-free at the
stretches lambda_par = c^(1/3) along n0 and lambda_perp = c^(-1/6) across
it, c = 1 / (1/a - beta) (tests/scenarios/loop_cone.lua).  An azimuthal n0
= (-X2, X1) / |X| stretches the circles |X| = r by lambda_par and the radii
by lambda_perp: the metric of a cone whose circles are longer than 2 pi
times their distance from the tip, by the excess angle
2 pi (lambda_par / lambda_perp - 1).  No flat or axisymmetric surface has
that metric, so the disc buckles out of plane (several lobes): the solve
starts from a small random perturbation of the flat disc (scene:perturb),
and the second-order check reports lambda_min and the index.

The measurement uses the metric only, which every isometric embedding
shares: from scene:sample{ sub = 4, fields = { "C" } } the stretches of
the circles lambda_t = |F t| and of the radii lambda_r = |F r^| (t, r^ the
azimuthal and radial unit vectors) averaged over 40 rings of equal width,
the deformed length of the circle L(r) = 2 pi r <lambda_t>(r) and the
deformed radial distance from the tip D(r) = int_0^r <lambda_r>.  Two
readings:
  - L / D - 2 pi at r = R / 2 (the excess angle of the cone through the tip
    and that circle; <lambda_t> of the ring just inside it);
  - the least-squares slope of L against D over 0.3 R <= r <= 0.7 R, minus
    2 pi: the excess angle of the cone that the metric away from the tip
    and the free edge describes.  The Laplacian term keeps a core around
    the tip, of a size that grows with ell, nearly isotropic (its
    stretches about 1.15 in both directions), which adds to D(r) at every
    r; the slope does not see that offset.
The test asserts the slope's excess within 0.1 rad of
2 pi (lambda_par / lambda_perp - 1) at ell = 0.05 mm, h = 0.25 mm: the
study (docs/loop.md, "An anticone from an azimuthal director") measures
+0.017 rad there and +0.014 rad at h = 0.15 mm (where Newton stopped at
its 1000 iterations short of gtol, at an index-0 point), against -0.30 rad
at ell = 0.1 mm; 0.1 rad is six times the measured difference and would
fail for a metric whose lambda_par / lambda_perp is off by 1.2 %.
]]

local lcem = require "lcem"

local P = lcem.parameters {
  study = { default = false, doc = "print the excess angle against h and ell (docs/loop.md) instead of the test" },
}

local R, mu_t, a, beta = 2e-3, 7.937, 2.0, 0.0
local c = 1 / (1 / a - beta)
local lpar, lperp = c ^ (1 / 3), c ^ (-1 / 6)
local excess0 = 2 * math.pi * (lpar / lperp - 1)
local function fail(fmt, ...) error("loop_anticone: " .. fmt:format(...), 2) end

local function disc(h, ell)
  return lcem.scene {
    mesh = { disc = { radius = R, h = h } }, threads = 2,
    terms = {
      lcem.term("frozen", { mu_t = mu_t, a = a, beta = beta, n0 = function(X1, X2) return -X2, X1 end }, "membrane"),
      lcem.term("laplacian", { mu_t = mu_t, ell = ell }, "laplacian"),
    },
  }
end

-- The two readings of the excess angle (rad) and the ring means at R / 2.
local function excess(s)
  local m = s:sample { sub = 4, fields = { "C" } }
  local nb = 40
  local st, sr, n = {}, {}, {}
  for b = 1, nb do st[b], sr[b], n[b] = 0, 0, 0 end
  for i, X in ipairs(m.X) do
    local r = math.sqrt(X[1] ^ 2 + X[2] ^ 2)
    local b = math.min(math.floor(r / R * nb) + 1, nb)
    if r > 0 then
      local C, tx, ty = m.C[i], -X[2] / r, X[1] / r
      st[b] = st[b] + math.sqrt(C[1] * tx * tx + C[2] * ty * ty + 2 * C[3] * tx * ty)
      sr[b] = sr[b] + math.sqrt(C[1] * ty * ty + C[2] * tx * tx - 2 * C[3] * tx * ty)
      n[b] = n[b] + 1
    end
  end
  local D, half, k, sx, sy, sxx, sxy, lt_half, lr_half = 0, nil, 0, 0, 0, 0, 0, nil, nil
  for b = 1, nb do
    if n[b] == 0 then fail("ring %d has no sample point", b) end
    local lt, lr, rm = st[b] / n[b], sr[b] / n[b], (b - 0.5) / nb * R
    local Dm = D + 0.5 * lr * R / nb
    D = D + lr * R / nb
    local L = 2 * math.pi * rm * lt
    -- the circle r = R / 2 with the ring just inside it: D is then exact to that circle
    if b == nb / 2 then half, lt_half, lr_half = 2 * math.pi * (R / 2) * lt / D - 2 * math.pi, lt, lr end
    if rm >= 0.3 * R and rm <= 0.7 * R then
      k, sx, sy, sxx, sxy = k + 1, sx + Dm, sy + L, sxx + Dm * Dm, sxy + Dm * L
    end
  end
  local slope = (k * sxy - sx * sy) / (k * sxx - sx * sx)
  return slope - 2 * math.pi, half, lt_half, lr_half
end

local function anticone(h, ell)
  local s <close> = disc(h, ell)
  s:perturb { seed = 1, size = 1e-3 }
  local r = s:solve { backend = "newton", gtol = 1e-8, max_iter = 1000, progress = false }
  local fit, half, lt, lr = excess(s)
  local smp = s:sample { fields = { "x" } }
  local zmin, zmax = math.huge, -math.huge
  for _, x in ipairs(smp.x) do zmin, zmax = math.min(zmin, x[3]), math.max(zmax, x[3]) end
  return { fit = fit, half = half, lt = lt, lr = lr, r = r, info = s:info(), dz = zmax - zmin }
end

if P.study then
  print(("Disc of radius R = %g mm (lcem's generator), a = %g, beta = %g, mu_t = %g N/m, azimuthal n0; from a random perturbation of size 1e-3 (scene:perturb, seed 1), Newton to gtol 1e-8 (at most 1000 iterations); metric from 40 rings of scene:sample{ sub = 4 }.\n")
    :format(R * 1e3, a, beta, mu_t))
  print("| h (mm) | triangles | ell (mm) | <lambda_t>, <lambda_r> at R/2 | L/D - 2 pi at R/2 (rad) | slope of L against D - 2 pi, 0.3 R to 0.7 R (rad) | its difference from 2 pi (lambda_par/lambda_perp - 1) (rad) | out-of-plane range (mm) | status | Newton iterations | lambda_min (N/m^3) | index |")
  print("|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|")
  for _, ell in ipairs { 0.1e-3, 0.05e-3 } do
    for _, h in ipairs { 0.25e-3, 0.15e-3 } do
      local m = anticone(h, ell)
      local so = m.r.second_order
      print(("| %.2f | %d | %.2f | %.4f, %.4f | %.3f | %.3f | %+.3f | %.3f | %s | %d | %.3e | %s |"):format(h * 1e3,
        m.info.elements, ell * 1e3, m.lt, m.lr, m.half, m.fit, m.fit - excess0, m.dz * 1e3, m.r.status,
        m.r.iterations, so.lambda_min or 0 / 0, so.index or "-"))
    end
  end
  print(("\nExpected: lambda_par = %.4f, lambda_perp = %.4f, 2 pi (lambda_par / lambda_perp - 1) = %.4f rad (%.1f deg).")
    :format(lpar, lperp, excess0, math.deg(excess0)))
  return
end

local m = anticone(0.25e-3, 0.05e-3)
local so = m.r.second_order
print(("ell = 0.05 mm, h = 0.25 mm: excess angle %.4f rad (slope over 0.3 R .. 0.7 R), %.4f rad (L/D at R/2), expected %.4f; %s after %d iterations, lambda_min %.3e N/m^3, index %s, out of plane over %.3f mm")
  :format(m.fit, m.half, excess0, m.r.status, m.r.iterations, so.lambda_min, so.index, m.dz * 1e3))
if m.r.status ~= "converged-gradient" then fail("the solve ended %s (%s)", m.r.status, m.r.message) end
if not (so.checked and so.index == 0) then fail("not a minimum: index %s, lambda_min %s", so.index, so.lambda_min) end
if not (m.dz > 0.5 * R) then fail("the disc did not buckle out of plane: z range %.3g mm", m.dz * 1e3) end
if not (math.abs(m.fit - excess0) < 0.1) then fail("excess angle %.4f rad, expected %.4f within 0.1", m.fit, excess0) end
print("loop_anticone: the anticone's excess angle within 0.1 rad")
