-- SIGINT during a solve: the backend stops cleanly at its next report, the
-- stage is recorded as "interrupted" in the JSON summary, exit code 130.
-- sigint: 1.5
-- args: --json sigint_solve.out.json --quiet
-- exit: 130
-- expect: interrupted by SIGINT during 'long'
-- json: "status": "interrupted"
-- json: "stage": "long"
local lcem = require "lcem"
local geo = require "lcem.geometry"
local scene = lcem.scene {
  size = {10e-3, 4e-3}, cells = {60, 24},
  terms = { lcem.term("testterm", { mu_t = 1, p = 0.4 }) },
  boundary = {
    left = geo.arc { length = 4e-3, angle = math.rad(80), bulge = "down" },
    right = geo.arc { length = 4e-3, angle = math.rad(80), bulge = "up" },
  },
}
scene:solve { backend = "testdescent", gtol = 1e-300, name = "long", max_time = 100 }
