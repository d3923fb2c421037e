--[[
scripts/hard/boundary_motion.lua - a large boundary motion applied in one
step versus in 10 continuation steps (scene:set_boundary, docs/boundary.md).

The sheet starts flat with its left and right edges held in place (frozen
director (26), nematic reference, 20 x 8 cells, free top/bottom); the edges
are then moved to the Down-Up arcs of `angle` (default the paper's 80 deg):
  motion-1-step     set_boundary to the final arcs, one solve
  motion-10-steps   10 increments of the opening angle, one solve each,
                    each from the previous result (counts and times summed)
set_boundary moves only the constrained control points; the free ones stay
where the previous stage left them, so a large step distorts the first row
of elements next to each edge.

Expected (measured, 20 x 8, 80 deg): every backend converges on both paths,
to the energy of newton's 10-step path (rtol 1e-8): the same minimiser
whichever path.  The one-step motion is the cheaper one for every backend
(newton 10 against 43 iterations, the explicit ones ~900 against ~9000
steps): the distorted edge rows do not invert, and continuation only pays
where a large step would.

    build/core/lcem run scripts/hard/boundary_motion.lua [--set angle=120]
]]

local lcem = require "lcem"
local geo = require "lcem.geometry"
local paper = require "lcem.paper"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local hard = dofile(here .. "/hard.lua")

local A = lcem.parameters {
  cells = { default = "20x8", doc = "mesh cells" },
  angle = { default = 80.0, min = 0, max = 180, doc = "final opening angle of the arcs (deg)" },
  max_iter = { default = 20000, min = 0, doc = "iteration limit of the explicit backends per solve (fire, dynrelax)" },
  max_time = { default = 60.0, min = 0, doc = "safety time limit per solve (s)" },
}
local l1, l2 = paper.l1, paper.l2

local function build()
  return lcem.scene {
    size = { l1, l2 }, cells = A.cells, threads = 1,
    terms = {
      lcem.term("frozen", { mu_t = paper.mu_t, a = paper.a, beta = paper.beta, n0 = { 0, 1 }, reference = "nematic" }, "membrane"),
      lcem.term("laplacian", { mu_t = paper.mu_t, ell = paper.ell }, "laplacian"),
    },
    boundary = { left = geo.fixed {}, right = geo.fixed {} },
  }
end

local function arcs(angle)
  return {
    left = geo.arc { length = l2, angle = angle, bulge = "down" },
    right = geo.arc { length = l2, angle = angle, bulge = "up" },
  }
end

local function path(steps)
  return function(scene, t)
    local out = {}
    for k = 1, steps do
      scene:set_boundary(arcs(math.rad(A.angle) * k / steps))
      local s = {}
      for key, v in pairs(t) do s[key] = v end
      s.name = ("%s %d/%d"):format(t.name, k, steps)
      local r = hard.try_solve(scene, s)
      if not r then error("no backend '" .. t.backend .. "'", 0) end
      hard.sane(t.name, t.backend, r)
      out[#out + 1] = r
      if not hard.converged(r) then break end
    end
    return hard.combine(out)
  end
end

local limits = { fire = { max_iter = A.max_iter }, dynrelax = { max_iter = A.max_iter } }
local R10 = hard.sweep { case = "motion-10-steps", build = build, run = path(10),
  solve = { gtol = 1e-8, max_time = A.max_time }, limits = limits }
local ref = hard.expect(R10, { ref = "newton", rtol = 1e-8 })
local R1 = hard.sweep { case = "motion-1-step", build = build, run = path(1),
  solve = { gtol = 1e-8, max_time = A.max_time }, limits = limits }
hard.expect(R1, { ref_energy = ref, rtol = 1e-8 })
