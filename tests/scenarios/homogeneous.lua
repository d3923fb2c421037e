--[[
tests/scenarios/homogeneous.lua - assembled membrane energies of homogeneous
deformations against the closed forms (25) and (26), re-derived here.

    lcem run tests/scenarios/homogeneous.lua

For x = F X (F a constant 2x2 map of the plane, optionally followed by a
rotation in space) the box-spline quasi-interpolant is exact, Cbar = F^T F
at every quadrature point, and the assembled energy of each membrane term
must be W2D(Cbar) x l1 l2 to 1e-12 relative.  The scene has no prescribed
edges, so nothing moves the control points off the map.

The closed forms are evaluated from the paper's formulas, not from the
plugins' algebra:
  frozen (26):        k [tr C + 1/det C - alpha |C n0|^2 / (n0.C n0) - beta n0.C n0]
  unconstrained (25): k [lam1^2/a + lam2^2 + 1/(lam1 lam2)^2
                         - beta sum_a lam_a^2 (E_a.n0)^2]
                      from the principal stretches and axes of C
with k = mu_t a^(1/3)/2, alpha = 1 - 1/a; the nematic reference is
W(g0 C g0) - W(g0 g0) with g0 = a^(-1/6) (I + (a^(1/2) - 1) n0 n0^T).
The unconstrained term runs with smoothing = 0 (the exact lambda_max).

Then the table "Closed-form values" of docs/energies.md (printed by
test_kernels --table) is read and every row is compared with the closed
forms here at the doc's printed precision, including its (24) markers.
]]

local lcem = require "lcem"

local mu_t, a, beta = 7.937, 2.0, 0.05
local l1, l2 = 10e-3, 4e-3
local k = mu_t * a ^ (1 / 3) / 2
local alpha = 1 - 1 / a

-- ---- 2x2 symmetric tensors as {c11, c22, c12} --------------------------------

local function cauchy_green(F) -- F = {{F11, F12}, {F21, F22}} (x_i = F_ij X_j)
  local c11 = F[1][1] ^ 2 + F[2][1] ^ 2
  local c22 = F[1][2] ^ 2 + F[2][2] ^ 2
  local c12 = F[1][1] * F[1][2] + F[2][1] * F[2][2]
  return { c11, c22, c12 }
end

local function apply(C, v) -- C v
  return { C[1] * v[1] + C[3] * v[2], C[3] * v[1] + C[2] * v[2] }
end

local function dot(u, v) return u[1] * v[1] + u[2] * v[2] end

-- eigenvalues mu1 >= mu2 and unit eigenvectors of C (Jacobi rotation)
local function eigen(C)
  local c11, c22, c12 = C[1], C[2], C[3]
  if c12 == 0 then
    if c11 >= c22 then return c11, c22, { 1, 0 }, { 0, 1 } end
    return c22, c11, { 0, 1 }, { 1, 0 }
  end
  local th = 0.5 * math.atan(2 * c12, c11 - c22) -- angle of the larger axis
  local e1, e2 = { math.cos(th), math.sin(th) }, { -math.sin(th), math.cos(th) }
  local m1, m2 = dot(e1, apply(C, e1)), dot(e2, apply(C, e2))
  if m1 >= m2 then return m1, m2, e1, e2 end
  return m2, m1, e2, e1
end

local function det(C) return C[1] * C[2] - C[3] ^ 2 end

local function W_frozen(C, n0) -- (26)
  local Cn = apply(C, n0)
  local nCn = dot(n0, Cn)
  return k * (C[1] + C[2] + 1 / det(C) - alpha * dot(Cn, Cn) / nCn - beta * nCn)
end

local function W_unconstrained(C, n0) -- (25)
  local m1, m2, e1, e2 = eigen(C) -- lam1^2, lam2^2
  return k * (m1 / a + m2 + 1 / (m1 * m2) - beta * (m1 * dot(e1, n0) ^ 2 + m2 * dot(e2, n0) ^ 2))
end

-- (24) lam1 >= lam2 >= 1/(lam1 lam2), i.e. lam1 lam2^2 >= 1, at the tensor W sees
local function holds24(C)
  local m1, m2 = eigen(C)
  return math.sqrt(m1) * m2 >= 1 - 1e-10
end

-- g0 C g0 with g0 = a^(-1/6) (I + (sqrt(a) - 1) n0 n0^T)
local function g0_of(n0)
  local s, d = a ^ (-1 / 6), math.sqrt(a) - 1
  return { s * (1 + d * n0[1] ^ 2), s * (1 + d * n0[2] ^ 2), s * d * n0[1] * n0[2] }
end

local function sandwich(g, C) -- g C g for symmetric g, C
  local function mat(S) return { { S[1], S[3] }, { S[3], S[2] } } end
  local G, M = mat(g), mat(C)
  local function mul(A, B)
    local R = { { 0, 0 }, { 0, 0 } }
    for i = 1, 2 do for j = 1, 2 do for l = 1, 2 do R[i][j] = R[i][j] + A[i][l] * B[l][j] end end end
    return R
  end
  local R = mul(mul(G, M), G)
  return { R[1][1], R[2][2], 0.5 * (R[1][2] + R[2][1]) }
end

local function closed_form(model, reference, C, n0)
  local W = model == "frozen" and W_frozen or W_unconstrained
  if reference == "isotropic" then return W(C, n0), holds24(C) end
  local g = g0_of(n0)
  local Cp, I = sandwich(g, C), sandwich(g, { 1, 1, 0 })
  return W(Cp, n0) - W(I, n0), holds24(Cp)
end

-- ---- the deformations ----------------------------------------------------------

local r = 1 / 1.2
local cases = {
  { name = "identity", F = { { 1, 0 }, { 0, 1 } } },
  { name = "uniaxial 1.2 along X2", F = { { 1, 0 }, { 0, 1.2 } } },
  { name = "uniaxial 1.2 along X1", F = { { 1.2, 0 }, { 0, 1 } } },
  { name = "simple shear 0.3 (x1 = X1 + 0.3 X2)", F = { { 1, 0.3 }, { 0, 1 } } },
  { name = "isochoric biaxial diag(1.2, 1/1.2)", F = { { 1.2, 0 }, { 0, r } } },
  { name = "isochoric biaxial diag(1/1.2, 1.2)", F = { { r, 0 }, { 0, 1.2 } } },
}

-- a rigid rotation of space applied after F (frame indifference)
local function rotation(ax, ay, az)
  local cx, sx, cy, sy, cz, sz = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay), math.cos(az), math.sin(az)
  return {
    { cy * cz, sx * sy * cz - cx * sz, cx * sy * cz + sx * sz },
    { cy * sz, sx * sy * sz + cx * cz, cx * sy * sz - sx * cz },
    { -sy, sx * cy, cx * cy },
  }
end
local Q = rotation(0.3, -0.7, 1.1)

local directors = {
  { name = "n0 = (0, 1)", v = { 0, 1 } },
  { name = "n0 = (cos 30, sin 30)", v = { math.cos(math.rad(30)), math.sin(math.rad(30)) } },
}
local variants = {
  { model = "frozen", reference = "isotropic" },
  { model = "frozen", reference = "nematic" },
  { model = "unconstrained", reference = "isotropic" },
  { model = "unconstrained", reference = "nematic" },
}

local area = l1 * l2
local worst, failures, checked = 0, {}, 0
local function check_energy(what, got, want)
  local rel = math.abs(got - want) / math.abs(want)
  if want == 0 then rel = math.abs(got) / (k * area) end -- relative to the energy scale
  worst = math.max(worst, rel)
  checked = checked + 1
  if not (rel <= 1e-12) then
    failures[#failures + 1] = ("%s: assembled %.17g J, closed form %.17g J, rel. error %.3e")
      :format(what, got, want, rel)
  end
end

print("| director | deformation | term | reference | W2D (J/m^2) | assembled / area (J/m^2) | rel. error |")
print("|---|---|---|---|---:|---:|---:|")
for _, dir in ipairs(directors) do
  local terms = {}
  for _, v in ipairs(variants) do
    terms[#terms + 1] = lcem.term(v.model, {
      mu_t = mu_t, a = a, beta = beta, n0 = dir.v, reference = v.reference,
      smoothing = v.model == "unconstrained" and 0 or nil,
    }, v.model .. "_" .. v.reference)
  end
  local scene <close> = lcem.scene { size = { l1, l2 }, cells = { 8, 4 }, quadrature = 4, threads = 2, terms = terms }
  for _, c in ipairs(cases) do
    for rotated = 0, 1 do
      local F = c.F
      scene:set_configuration(function(X1, X2)
        local x, y = F[1][1] * X1 + F[1][2] * X2, F[2][1] * X1 + F[2][2] * X2
        if rotated == 0 then return x, y, 0 end
        return Q[1][1] * x + Q[1][2] * y, Q[2][1] * x + Q[2][2] * y, Q[3][1] * x + Q[3][2] * y
      end)
      local res = scene:evaluate()
      assert(res.admissible, c.name .. ": inadmissible")
      local C = cauchy_green(F)
      for _, v in ipairs(variants) do
        local label = v.model .. "_" .. v.reference
        local W = closed_form(v.model, v.reference, C, dir.v)
        local got = res.terms[label]
        check_energy(("%s, %s%s, %s"):format(dir.name, c.name, rotated == 1 and " (rotated)" or "", label),
          got, W * area)
        if rotated == 0 then
          local rel = W == 0 and math.abs(got) / (k * area) or math.abs(got - W * area) / math.abs(W * area)
          print(("| %s | %s | %s | %s | %.12f | %.12f | %.1e |")
            :format(dir.name, c.name, v.model, v.reference, W, got / area, rel))
        end
      end
    end
  end
end
print(("homogeneous: %d energies, worst relative error %.3e"):format(checked, worst))
if #failures > 0 then error("homogeneous: " .. #failures .. " energies off:\n  " .. table.concat(failures, "\n  ")) end

-- ---- cross-check the table of docs/energies.md ---------------------------------

local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local docpath = here .. "/../../docs/energies.md"
local f = io.open(docpath, "r")
if not f then error("homogeneous: cannot open " .. docpath .. " to cross-check its closed-form table") end
local doc = f:read("a")
f:close()

-- the table lists n0 = (0, 1) and the schema defaults; confirm that
assert(doc:find("mu_t = 7.937 N/m, a = 2, beta = 0.05, n0 = (0, 1)", 1, true),
  "docs/energies.md: the closed-form table no longer states the parameters this check assumes")
local columns = {
  { "frozen", "isotropic" }, { "frozen", "nematic" }, { "unconstrained", "isotropic" }, { "unconstrained", "nematic" },
}
local rows, bad = 0, {}
for line in doc:gmatch("[^\n]+") do
  local name, c11, c22, c12, rest = line:match("^| ([^|]-) | %(([%d.]+), ([%d.]+), ([%d.]+)%) |(.*)$")
  if name then
    local vals = {}
    for cell in rest:gmatch("([^|]+)|") do vals[#vals + 1] = cell:match("^%s*(.-)%s*$") end
    if #vals ~= 4 then error("docs/energies.md: row '" .. name .. "' has " .. #vals .. " values, expected 4") end
    -- find the deformation by its printed C (6 decimals)
    local Cdoc = { tonumber(c11), tonumber(c22), tonumber(c12) }
    local match
    for _, c in ipairs(cases) do
      local C = cauchy_green(c.F)
      if math.abs(C[1] - Cdoc[1]) < 1e-6 and math.abs(C[2] - Cdoc[2]) < 1e-6 and math.abs(C[3] - Cdoc[3]) < 1e-6 then
        match = C
      end
    end
    if not match then error("docs/energies.md: row '" .. name .. "' has a C that none of this check's deformations gives") end
    rows = rows + 1
    for j, col in ipairs(columns) do
      local num, star = vals[j]:match("^([%-%d.]+)(%*?)$")
      if not num then error(("docs/energies.md: row '%s', column %d: cannot read '%s'"):format(name, j, vals[j])) end
      local W, ok24 = closed_form(col[1], col[2], match, { 0, 1 })
      -- printed with 6 decimals; the doc's unconstrained column used smoothing
      -- 1e-8, which changes W by at most k alpha 1e-8 = 2.5e-8
      local tol = 5e-7 + (col[1] == "unconstrained" and k * alpha * 1e-8 or 0) + 1e-12
      if math.abs(tonumber(num) - W) > tol then
        bad[#bad + 1] = ("%s, %s %s: doc %s, closed form %.6f"):format(name, col[1], col[2], num, W)
      end
      if (star == "*") ~= (not ok24) then
        bad[#bad + 1] = ("%s, %s %s: doc marks (24) %s, closed form says it %s")
          :format(name, col[1], col[2], star == "*" and "failing" or "holding", ok24 and "holds" or "fails")
      end
    end
  end
end
if rows < 5 then error("docs/energies.md: found " .. rows .. " rows of the closed-form table, expected at least 5") end
if #bad > 0 then error("homogeneous: docs/energies.md disagrees:\n  " .. table.concat(bad, "\n  ")) end
print(("homogeneous: docs/energies.md closed-form table, %d rows x 4 columns, agrees to its printed digits"):format(rows))
