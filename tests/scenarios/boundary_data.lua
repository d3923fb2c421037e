-- tests/scenarios/boundary_data.lua - the paper's Up-Up and Down-Up boundary
-- data, every reading of the open boundary choices: build the scene, set the
-- initial guess (the arcs blended in X1), evaluate without minimising, and
-- check that the guess satisfies the constraints exactly and the energies
-- are finite.  Then a continuation: the arcs applied in 4 increments of the
-- opening angle with scene:set_boundary, each stage from the previous one.
local lcem = require "lcem"
local geo = require "lcem.geometry"
local paper = require "lcem.paper"

local P = paper.declare("down_up")
-- the constraint rows are what this checks: strong also where paper.lua
-- would impose four prescribed edges weakly
P.cells, P.figures, P.impose = "20x8", false, "strong"
local l2_cell = paper.l2 / 8
for _, case in ipairs { "up_up", "down_up" } do
  for _, prescribed in ipairs { "positioned", "clamped" } do
    for _, top_bottom in ipairs { "free", "straight" } do
      P.prescribed, P.top_bottom = prescribed, top_bottom
      local scene = paper.build(case, P)
      local e = scene:evaluate()
      local info = scene:info()
      print(("%-8s %-10s top/bottom %-8s: %d constraints, %d free, |Ax - b| = %.1e m, corner mismatch %.1e m, membrane %.6e J, laplacian %.6e J")
        :format(case, prescribed, top_bottom, info.constraints, info.free, info.constraint_residual,
                info.corner_mismatch, e.terms.membrane, e.terms.laplacian))
      assert(info.constraint_residual <= 1e-15, "initial guess violates the constraints")
      assert(e.admissible and e.total == e.total and e.total < math.huge, "initial energy not finite")
      assert(info.constraints > 0 and info.free > 0)
      assert(info.corner_mismatch < 0.25 * l2_cell, "corners disagree by more than a quarter cell")
      scene:close()
    end
  end
end

-- where an arc meets a straight edge the two fits over-determine the
-- corner control points; the dropped disagreement must vanish under
-- refinement (measured order ~3, docs/boundary.md)
for _, prescribed in ipairs { "positioned", "clamped" } do
  local mm = {}
  for k, cells in ipairs { "20x8", "40x16" } do
    P.cells, P.prescribed, P.top_bottom = cells, prescribed, "straight"
    local scene = paper.build("down_up", P)
    mm[k] = scene:info().corner_mismatch
    scene:close()
  end
  print(("%s arcs with straight top/bottom: corner mismatch %.2e m (20x8), %.2e m (40x16), order %.2f")
    :format(prescribed, mm[1], mm[2], math.log(mm[1] / mm[2], 2)))
  assert(mm[2] < mm[1] / 2.8, "corner mismatch does not converge at order > 1.5")
end

-- continuation: 4 increments of the opening angle, newton at each stage
local l1, l2 = paper.l1, paper.l2
local scene = lcem.scene {
  size = { l1, l2 }, cells = { 20, 8 },
  terms = { lcem.term("frozen", { reference = "nematic" }, "membrane"), lcem.term("laplacian", {}) },
  boundary = { left = geo.fixed {}, right = geo.fixed {} },
}
local N = 4
for k = 1, N do
  local angle = math.rad(80) * k / N
  scene:set_boundary {
    left = geo.arc { length = l2, angle = angle, bulge = "down" },
    right = geo.arc { length = l2, angle = angle, bulge = "up" },
  }
  local r = scene:solve { backend = "newton", gtol = 1e-9, name = ("increment %d/%d"):format(k, N) }
  local info = scene:info()
  print(("increment %d/%d (angle %.1f deg): %s after %d iterations, membrane %.6e J, laplacian %.6e J, |Ax - b| = %.1e")
    :format(k, N, math.deg(angle), r.status, r.iterations, r.energy.terms.membrane, r.energy.terms.laplacian,
            info.constraint_residual))
  assert(r.status == "converged-gradient", r.status .. ": " .. r.message)
  assert(info.constraint_residual <= 1e-15)
end
