-- scripts/bench/paper_run.lua - one benchmark run in its own process, driven
-- by scripts/bench/paper.lua: build one paper case on one mesh, minimise it
-- with one backend from the paper's initial guess (the two arcs blended in
-- X1), write the history CSV, and write a summary (key = value lines) that
-- ends with the peak resident memory of this process (VmHWM of
-- /proc/self/status, read after the solve).  A process per run is what makes
-- the peak memory belong to one backend on one mesh: VmHWM never decreases, so
-- read in one long-lived process it would only report the largest run so far.
--
--   build/core/lcem run scripts/bench/paper_run.lua --set case=unconstrained_down_up \
--       --set cells=50x20 --set backend=lbfgs --set history=h.csv --set summary=s.txt
local lcem = require "lcem"
local paper = require "lcem.paper"

local S = lcem.parameters {
  case = { default = "unconstrained_down_up",
           choices = { "frozen_up_up", "frozen_down_up", "unconstrained_down_up" },
           doc = "paper case: director model and edge bending" },
  cells = { default = "50x20", doc = "mesh cells nx x ny" },
  backend = { default = "newton", doc = "minimisation backend" },
  reference = { default = "nematic", choices = { "isotropic", "nematic" }, doc = "reference state of W2D" },
  gtol = { default = 1e-9, min = 0, doc = "stopping rule: relative gradient norm" },
  max_time = { default = 60.0, min = 0, doc = "wall-time limit of the solve (s, 0 = none)" },
  threads = { default = 0, min = 0, max = 64, doc = "assembly threads (0 = all cores)" },
  history = { default = "out/bench/run.csv", doc = "history CSV of the solve" },
  summary = { default = "out/bench/run.txt", doc = "summary file (key = value lines)" },
}

local model, case = S.case:match("^(%a+)_(.*)$")
local P = {
  model = model, cells = S.cells, quadrature = 4, prescribed = "positioned", top_bottom = "free",
  reference = S.reference, pressure = 0.0, pressure_mode = "dead", smoothing = 1e-8, ell = paper.ell,
  threads = S.threads,
}
local scene = paper.build(case, P)
local info = scene:info()
local r = scene:solve { backend = S.backend, gtol = S.gtol, max_time = S.max_time, history = S.history,
                        name = "relaxed", progress = false }

local hwm
do
  local f = assert(io.open("/proc/self/status"))
  for line in f:lines() do
    local kb = line:match("^VmHWM:%s*(%d+)%s*kB")
    if kb then hwm = tonumber(kb) end
  end
  f:close()
end
assert(hwm, "paper_run: no VmHWM line in /proc/self/status")

local tmp = S.summary .. ".tmp"
local f = assert(io.open(tmp, "w"))
local function kv(k, v) f:write(k, " = ", tostring(v), "\n") end
kv("status", r.status)
kv("iterations", r.iterations)
kv("evaluations", r.evaluations)
kv("hessians", r.hessians)
kv("wall_time", ("%.17g"):format(r.wall_time))
kv("energy", ("%.17g"):format(r.energy.total))
kv("membrane", ("%.17g"):format(r.energy.terms.membrane))
kv("laplacian", ("%.17g"):format(r.energy.terms.laplacian))
kv("gnorm", ("%.17g"):format(r.gnorm))
kv("dofs", info.dofs)
kv("free", info.free)
kv("vmhwm_kb", hwm)
f:close()
assert(os.rename(tmp, S.summary))
scene:close()
