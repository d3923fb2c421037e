--[[
tests/scenarios/relaxed.lua - the `relaxed` membrane term (22) on a small
Down-Up against `unconstrained` (25), from the same start.

For each case (24 x 10 cells, positioned arcs, no imperfection): the paper's
initial guess, solved with Newton to gtol 1e-9 once with `unconstrained`
and once with `relaxed`.  Checked: both converge by the gradient rule, and
the relaxed equilibrium's total energy is not above the unconstrained one
(W_relaxed <= W_unconstrained pointwise, so this fails only if Newton lands
in a worse basin, which would be worth knowing).  The cases:
  - isotropic reference, free top/bottom: the flat start C = I is in the
    tilted branch; most of the sheet stretches out of it (planar), the rest
    keeps a tilted director; asserted: strictly lower, a part (>= 5 %) of
    the sheet tilted;
  - nematic reference, free top/bottom: the flat sheet is exactly at the
    onset of the tilt (lam1 = sqrt(a) lam3); printed: the energies and the
    tilted fraction, asserted: not higher (the equilibrium found is planar
    everywhere, the same as the unconstrained one);
  - nematic reference, top/bottom held straight (the compressed Down-Up):
    asserted: strictly lower, most (>= 50 %) of the sheet tilted.
The `branch` field of every sampled point is read from the scene's CSV.

    build/core/lcem run tests/scenarios/relaxed.lua
]]

local lcem = require "lcem"
local paper = require "lcem.paper"

local function fail(fmt, ...) error(("relaxed: " .. fmt):format(...), 2) end

local out = os.tmpname()

local function params(model, reference, top_bottom)
  return { model = model, cells = "24x10", quadrature = 4, prescribed = "positioned", top_bottom = top_bottom,
           reference = reference, pressure = 0, pressure_mode = "dead", smoothing = 1e-8, ell = paper.ell,
           threads = 2 }
end

-- fraction of the sampled points in each branch of the relaxed term
local function branch_fractions(scene)
  scene:write { csv = out, sub = 1 }
  local f = assert(io.open(out))
  local ib, i = nil, 0
  for name in f:read("l"):gmatch("[^,]+") do
    i = i + 1
    if name == "membrane.branch" then ib = i end
  end
  if not ib then fail("the CSV has no column membrane.branch") end
  local n, count = 0, { [0] = 0, [1] = 0, [2] = 0 }
  for line in f:lines() do
    local j = 0
    for x in line:gmatch("[^,]+") do
      j = j + 1
      if j == ib then
        local b = math.tointeger(tonumber(x))
        if count[b] == nil then fail("branch value %s", x) end
        count[b], n = count[b] + 1, n + 1
      end
    end
  end
  f:close()
  if n == 0 then fail("no sampled points") end
  return { planar = count[0] / n, tilted = count[1] / n, normal = count[2] / n }
end

local function solve(model, reference, top_bottom)
  local scene = paper.build("down_up", params(model, reference, top_bottom))
  local r = scene:solve { backend = "newton", gtol = 1e-9, max_time = 300, progress = false, name = model }
  if r.status ~= "converged-gradient" then
    fail("%s, %s reference, top/bottom %s: newton ended %s (%s)", model, reference, top_bottom, r.status, r.message)
  end
  return scene, r
end

local cases = {
  { reference = "isotropic", top_bottom = "free", strict = true, min_tilted = 0.05 },
  { reference = "nematic", top_bottom = "free", strict = false, min_tilted = 0 },
  { reference = "nematic", top_bottom = "straight", strict = true, min_tilted = 0.5 },
}
for _, c in ipairs(cases) do
  local su, ru = solve("unconstrained", c.reference, c.top_bottom)
  su:close()
  local sr, rr = solve("relaxed", c.reference, c.top_bottom)
  local fr = branch_fractions(sr)
  sr:close()
  local eu, er = ru.energy.total, rr.energy.total
  print(("relaxed: %-9s top/bottom %-8s unconstrained %.9e J (%3d it), relaxed %.9e J (%3d it), "
         .. "lower by %.3e J; branches planar %.3f tilted %.3f normal %.3f")
    :format(c.reference, c.top_bottom, eu, ru.iterations, er, rr.iterations, eu - er, fr.planar, fr.tilted, fr.normal))
  -- equal energies (all planar) may differ by the round-off of the sums
  local slack = 1e-12 * math.abs(eu)
  if not (er <= eu + slack) then
    fail("%s/%s: relaxed energy %.15e J above the unconstrained %.15e J", c.reference, c.top_bottom, er, eu)
  end
  if c.strict and not (eu - er > 1e-6 * math.abs(eu)) then
    fail("%s/%s: relaxed energy %.15e J not below the unconstrained %.15e J", c.reference, c.top_bottom, er, eu)
  end
  if fr.tilted < c.min_tilted then
    fail("%s/%s: tilted fraction %.3f < %.3f", c.reference, c.top_bottom, fr.tilted, c.min_tilted)
  end
end
os.remove(out)
print("relaxed: ok")
