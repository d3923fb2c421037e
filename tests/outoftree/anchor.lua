-- tests/outoftree/anchor.lua - uses the out-of-tree "anchor" term by name
-- and checks that its energy is the one lcem reports: k z^2 A for a sheet
-- lifted to height z.
local lcem = require "lcem"
local k, z, l1, l2 = 250.0, 1e-3, 2e-3, 1e-3
local scene = lcem.scene {
  size = { l1, l2 }, cells = { 8, 4 },
  terms = { lcem.term("anchor", { k = k }) },
}
scene:set_configuration(function(X1, X2) return X1, X2, z end)
local e = scene:evaluate()
local exact = k * z * z * l1 * l2
print(("anchor energy %.17g J, exact %.17g J"):format(e.terms.anchor, exact))
assert(math.abs(e.terms.anchor - exact) <= 1e-12 * exact, "anchor energy differs from k z^2 A")
assert(math.abs(e.total - exact) <= 1e-12 * exact, "total energy differs")
