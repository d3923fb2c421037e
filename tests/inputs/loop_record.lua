-- The run record of a scene on an unstructured mesh names the mesh's own
-- boundaries and what each prescribes (not the rectangle's four edges).
-- args: --json loop_record.out.json --quiet
-- expect: loop_record.lua:17: the record is written
-- json: "outer": "positioned (loop_record.lua:11)"
-- json: "inner": "free"
-- json: "source": "lcem's annulus generator
-- exit: 1

local lcem = require "lcem"
local s = lcem.scene {
  mesh = { annulus = { r1 = 0.5e-3, r2 = 1e-3, h = 0.4e-3 } },
  terms = { lcem.term("frozen", { mu_t = 1, a = 2, beta = 0, n0 = { 1, 0 } }, "membrane") },
  boundary = { outer = { kind = "positioned", curve = function(X1, X2) return X1, X2, 0 end } },
}
assert(s:info().constraints > 0)
error("the record is written")
