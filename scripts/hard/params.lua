--[[
scripts/hard/params.lua - extreme but legal parameters of the membrane
terms: a = 1.0001 (nearly isotropic, alpha = 1e-4), a = 10 (beta < 1/a
required: beta = 0.05), beta = 0, beta = 0.5 (with a = 1.5: 1/a = 0.667).
The plugins refuse beta >= 1/a (W2D unbounded below), so beta = 0.5 needs
a < 2.

Down-Up, frozen (26) and unconstrained (25) models, nematic reference,
positioned edges, free top/bottom, 20 x 8 cells, from the paper's initial
guess.  Expected (measured): every backend converges (gtol 1e-8) to newton's
energy within 1e-8 relative in all 8 cases, except ipopt on unconstrained
a = 2, beta = 0, which converges to another, lower local minimum (7.98e-8 J
against 8.19e-8 J; (25) is non-convex and beta = 0 removes the term that
favours n0).

    build/core/lcem run scripts/hard/params.lua [--set cells=40x16]
]]

local lcem = require "lcem"
local geo = require "lcem.geometry"
local paper = require "lcem.paper"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local hard = dofile(here .. "/hard.lua")

local A = lcem.parameters {
  cells = { default = "20x8", doc = "mesh cells" },
  max_iter = { default = 20000, min = 0, doc = "iteration limit of the explicit backends (fire, dynrelax)" },
  max_time = { default = 60.0, min = 0, doc = "safety time limit per backend (s)" },
}
local l1, l2 = paper.l1, paper.l2

local function build(model, a, beta)
  return function()
    local boundary = {
      left = geo.arc { length = l2, angle = paper.angle, bulge = "down" },
      right = geo.arc { length = l2, angle = paper.angle, bulge = "up" },
    }
    local scene = lcem.scene {
      size = { l1, l2 }, cells = A.cells, threads = 1,
      terms = {
        lcem.term(model, { mu_t = paper.mu_t, a = a, beta = beta, n0 = { 0, 1 }, reference = "nematic" }, "membrane"),
        lcem.term("laplacian", { mu_t = paper.mu_t, ell = paper.ell }, "laplacian"),
      },
      boundary = boundary,
    }
    local left, right = boundary.left.curve, boundary.right.curve
    scene:set_configuration(function(X1, X2)
      local xi = X1 / l1
      local _, yl, zl = left(X2, 0, X2)
      local _, yr, zr = right(X2, l1, X2)
      return X1, (1 - xi) * yl + xi * yr, (1 - xi) * zl + xi * zr
    end)
    return scene
  end
end

local limits = { fire = { max_iter = A.max_iter }, dynrelax = { max_iter = A.max_iter } }
for _, model in ipairs { "frozen", "unconstrained" } do
  for _, c in ipairs {
    { a = 1.0001, beta = 0.05 }, { a = 10, beta = 0.05 }, { a = 2, beta = 0, rtol = { unconstrained = 1e-6 } }, { a = 1.5, beta = 0.5 },
  } do
    local case = ("params-%s/a=%g,beta=%g"):format(model, c.a, c.beta)
    local R = hard.sweep { case = case, build = build(model, c.a, c.beta),
      solve = { gtol = 1e-8, max_time = A.max_time }, limits = limits }
    -- unconstrained, beta = 0: the relaxed energy's tension field is
    -- degenerate, the valley nearly flat: newton meets gtol = 1e-8 at
    -- 7.7e-7 above the energy that the five others agree on to 1e-13
    hard.expect(R, { ref = "newton", rtol = c.rtol and c.rtol[model] or 1e-8, distinct = c.distinct and c.distinct[model] })
  end
end
