--[[
tests/scenarios/backends_agree.lua - every backend that is built solves the
same small Down-Up problem (the paper's saddle at 20 x 8 cells, by default
twice: frozen director with the nematic reference, and the paper's own
unconstrained director with the isotropic reference) from the same start,
converges by the shared rule and lands on the same final energy to 1e-8
relative.

The problem is non-convex, so a common start far from the minimum could
send two methods to two different minima; it does: from the paper's initial
guess (the arcs blended in X1), the unconstrained/isotropic case ends at
4.63905e-4 J with newton, 4.63743e-4 J with ipopt and 4.637424e-4 J with the
other three (20 x 8).  The start is therefore a small,
deterministic perturbation of a minimiser: stage 1 minimises with a dead
pressure load (imperfection_pressure, along +X3) with Newton (or the first
backend built), stage 2 removes the load and each backend relaxes from that
point, which lies in the basin of the unloaded minimiser.  Stage 1 is rerun
for each backend on a fresh scene, so every backend starts from the same
configuration (to the last bits where stage 1 is bit-reproducible, and to
stage 1's gtol in any case).

Also checked for every backend: status converged-gradient, finite energies,
for ipopt its final constraint violation |Ax - b|_inf <= 1e-12 m,
the history CSV (columns, finite energies, terms adding up to the total, last
row = the returned energy).  Iterations, evaluations and time are printed.

    build/core/lcem run tests/scenarios/backends_agree.lua [--set cells=40x16]
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local bc = dofile(here .. "/backends_check.lua")

local A = lcem.parameters {
  cells = { default = "20x8", doc = "mesh cells" },
  cases = { default = "frozen:nematic,unconstrained:isotropic",
            doc = "comma-separated model:reference pairs (models frozen|unconstrained, references nematic|isotropic)" },
  imperfection_pressure = { default = 20.0, doc = "dead pressure (Pa) of the perturbing stage 1" },
  gtol = { default = 1e-9, min = 0, doc = "stopping rule of every backend (stage 2)" },
  rtol = { default = 1e-8, min = 0, doc = "required relative agreement of the final energies" },
  max_time = { default = 600.0, min = 0, doc = "time limit per backend solve (s; a debug sanitizer build is 10-30x slower than the release build)" },
}

local labels = { "membrane", "laplacian", "pressure" }
local base = os.tmpname()

-- stage 1 with the first of these that is built
local perturbers = { "newton", "ipopt", "lbfgs", "fire", "dynrelax" }

local function perturbed_scene(P)
  local scene = paper.build("down_up", P)
  for _, b in ipairs(perturbers) do
    local r = bc.try_solve(scene, { backend = b, gtol = 1e-10, max_time = A.max_time, name = "perturb", progress = false })
    if r then
      bc.check_result(r, b .. " (stage 1)", 1e-10)
      scene:enable_term("pressure", false)
      return scene, b, r
    end
  end
  bc.fail("none of %s is built", table.concat(perturbers, ", "))
end

local function run_case(model, reference)
  local P = {
    model = model, cells = A.cells, quadrature = 4, prescribed = "positioned", top_bottom = "free",
    reference = reference, pressure = A.imperfection_pressure, pressure_mode = "dead",
    smoothing = 1e-8, ell = paper.ell, threads = 0,
  }
  print(("backends_agree: Down-Up, %s model, %s reference, %s cells; start = stage 1 with a dead pressure of %g Pa")
    :format(model, reference, A.cells, A.imperfection_pressure))
  local results, order, missing = {}, {}, {}
  local t_case = os.clock()
  for _, b in ipairs(bc.ALL) do
    local scene, by = perturbed_scene(P)
    local start = scene:evaluate()
    local hist = ("%s_%s.csv"):format(base, b)
    local r = bc.try_solve(scene, {
      backend = b, gtol = A.gtol, max_time = A.max_time, history = hist, name = "relax", progress = false,
    })
    if r == nil then
      missing[#missing + 1] = b
    else
      local what = ("%s (%s, %s)"):format(b, model, reference)
      bc.check_result(r, what, A.gtol)
      if b == "ipopt" then bc.check_ipopt(r, what) end
      local rows = bc.check_history(hist, what, labels, r)
      os.remove(hist)
      results[b] = r
      order[#order + 1] = b
      print(bc.row(b, r, rows) .. ("  (start %.6e J after stage 1 by %s)"):format(start.total, by))
    end
    scene:close()
  end
  if #order < 2 then bc.fail("only %d backend(s) built (%s); nothing to compare", #order, table.concat(order, ", ")) end
  for _, b in ipairs({ "fire", "dynrelax" }) do
    if not results[b] then bc.fail("the '%s' backend has no external dependency and must be built", b) end
  end
  local worst = bc.check_agree(results, order, A.rtol)
  print(("backends_agree: %s/%s: %d backends (%s) agree to %.1e relative (tolerance %.0e)%s; %.1f s CPU")
    :format(model, reference, #order, table.concat(order, ", "), worst, A.rtol,
            #missing > 0 and ("; not built: " .. table.concat(missing, ", ")) or "", os.clock() - t_case))
end

local ncase = 0
for pair in A.cases:gmatch("[^,]+") do
  local model, reference = pair:match("^%s*(%a+):(%a+)%s*$")
  if not (model == "frozen" or model == "unconstrained") or not (reference == "nematic" or reference == "isotropic") then
    bc.fail("cases: '%s' is not model:reference with model frozen|unconstrained and reference nematic|isotropic", pair)
  end
  run_case(model, reference)
  ncase = ncase + 1
end
os.remove(base)
if ncase == 0 then bc.fail("cases = '%s' names no case", A.cases) end
