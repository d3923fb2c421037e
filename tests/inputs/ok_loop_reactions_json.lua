-- Not a bad input: the run record's reactions of an unstructured mesh, one
-- per prescribed boundary under its name (not the rectangle's edges, not one
-- sum): an annulus with both circles positioned.
-- args: --json ok_loop_reactions_json.out.json --quiet
-- exit: 0
-- json: "outer": [
-- json: "inner": [
local lcem = require "lcem"
local function stretch(X1, X2) return 1.3 * X1, 1.3 * X2, 0 end
local scene = lcem.scene {
  mesh = { annulus = { r1 = 0.5e-3, r2 = 1e-3, h = 0.4e-3 } },
  terms = { lcem.term("frozen", { mu_t = 1, a = 2, beta = 0, n0 = { 1, 0 } }, "membrane") },
  boundary = { outer = { kind = "positioned", curve = stretch }, inner = { kind = "positioned", curve = stretch } },
}
scene:set_configuration(stretch)
local r = scene:solve { backend = "newton", gtol = 1e-10, progress = false }
assert(r.status == "converged-gradient", r.status .. ": " .. r.message)
assert(r.reactions.outer and r.reactions.inner and not r.reactions.left, "reactions by boundary name")
