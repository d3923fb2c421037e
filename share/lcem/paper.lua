--[[
share/lcem/paper.lua - the paper's two scenarios (section 4), Up-Up and
Down-Up, with every open choice of docs/model.md as a documented parameter.

    local paper = require "lcem.paper"
    paper.run("down_up")      -- from scripts/down_up.lua

The sheet: 10 mm x 4 mm, t = 0.1 mm, n0 = (0, 1); a = 2, beta = 0.05,
mu t = 7.937 N/m, ell = sqrt(c/mu) = 0.2806 mm.  The left (X1 = 0) and right
(X1 = l1) edges are circular arcs of length l2 and opening angle 80 degrees;
Up-Up bends both up, Down-Up the left one down.

Stages: if `pressure` is not 0, stage 1 ("imperfection") minimises with the
pressure load on, then stage 2 ("relaxed") with it removed, starting from
stage 1's result -- the paper's transient imperfection (4.2).  Otherwise one
stage from the initial guess, which blends the two prescribed arcs linearly
in X1 (it satisfies the boundary conditions exactly once they are imposed).

Outputs go to <out>/<case>_<model>.* : the history CSV of every stage, the
JSON summary if `lcem run --json` asks for it, and (if the writers are
available) VTU files and the PNG figures.  A run stopped by SIGINT, SIGTERM
or SIGHUP still writes the VTU files of its best point (figures = true).
]]

local lcem = require "lcem"
local geo = require "lcem.geometry"

local M = {}

-- the paper's data (4.1)
M.l1, M.l2 = 10e-3, 4e-3
M.mu_t, M.a, M.beta, M.ell, M.t = 7.937, 2.0, 0.05, 0.2806e-3, 0.1e-3
M.angle = math.rad(80)
-- the paper's reported energies (1e-6 N m), fig. 10 and fig. 13
M.reported = {
  frozen_up_up = { membrane = 1.01, laplacian = 3.50 },
  frozen_down_up = { membrane = 9.41, laplacian = 4.59 },
  unconstrained_down_up = { membrane = 4.30, laplacian = 4.76 },
}

-- The main job's solver defaults.  The backend (with its options) should be
-- the fastest one that ends converged, certified a minimum by the
-- second-order check, on the same minimum as the others on the main job
-- itself (unconstrained Down-Up at 400x160, this gtol): scripts/bench/main_job.lua
-- measures that and tools/make_docs_main_job.sh writes docs/main_job.md, which
-- tests/docs/main_job.sh then holds this default to.  The page's verdict is
-- newton (9 iterations; plbfgs comes within 1e-6 sooner but needs about 200
-- iterations to meet this gtol); its wall times come from a shared machine
-- and the page gives the load beside them.
M.defaults = { backend = "newton", backend_options = "", gtol = 1e-8, model = "unconstrained", cells = "400x160",
               reference = "nematic" }

-- "key=value,key=value" -> { key = value } for scene:solve's `options`
-- (numbers and true/false converted; the backend's schema checks the rest)
function M.options(s)
  local t = {}
  for item in s:gmatch("[^,%s]+") do
    local k, v = item:match("^([%w_]+)=(.+)$")
    if not k then error(("lcem.paper: backend option '%s' is not key=value"):format(item), 2) end
    if v == "true" or v == "false" then t[k] = v == "true" else t[k] = tonumber(v) or v end
  end
  return t
end

-- The parameters of a case (lcem.parameters: --set overrides them); `extra`
-- adds a caller's own declarations (a script declares all in one call).
function M.declare(case, extra)
  local spec = {
    model = { default = M.defaults.model, choices = { "frozen", "unconstrained", "relaxed" },
              doc = "director model: frozen (26), unconstrained (25), or relaxed: (22) minimised exactly over "
                    .. "the transverse shear a3 (the unconstrained director free to tilt out of the plane)" },
    cells = { default = M.defaults.cells, doc = "mesh cells nx x ny (paper: 400x160, h = 0.025 mm)" },
    quadrature = { default = 4, min = 1, max = 10, doc = "triangle quadrature exactness degree" },
    prescribed = { default = "positioned", choices = { "positioned", "clamped" },
                   doc = "left/right edges: surface through the arc, or also the slope across it" },
    top_bottom = { default = "free", choices = { "free", "straight" },
                   doc = "top/bottom edges: free, or held straight between the arcs' end points" },
    impose = { default = "auto", choices = { "auto", "strong", "weak" },
               doc = "prescribed edges as constraint rows (strong) or as a penalty on trace and slope (weak: "
                     .. "keeps the order where edges meet, docs/discretisation.md); auto: weak with four prescribed "
                     .. "edges (top_bottom = straight, where it is measured to restore the order), else strong" },
    reference = { default = M.defaults.reference, choices = { "isotropic", "nematic" },
                  doc = "reference state of W2D (docs/model.md): nematic (flat sheet stress-free up to beta; the default: "
                        .. "the isotropic reading, as written in 2.2.1, prestresses the flat sheet and reports "
                        .. "energies two orders above the paper's; docs/paper.md compares both), or isotropic" },
    pressure = { default = 0.0, doc = "imperfection pressure (Pa) of stage 1; 0 = no imperfection stage" },
    pressure_mode = { default = "dead", choices = { "follower", "dead" },
                      doc = "imperfection load: normal (follower) or along +X3 (dead)" },
    pressure_stage = { default = "first", choices = { "first", "all" },
                       doc = "the pressure acts in the first stage only (then removed: the paper's imperfection), "
                             .. "or in every stage (a loaded equilibrium)" },
    smoothing = { default = 1e-8, min = 0, max = 1e-2, doc = "unconstrained, relaxed: smoothing of lambda_max at C = I" },
    ell = { default = M.ell, min = 0, doc = "nematic penetration depth sqrt(c/mu) (m)" },
    regulariser = { default = "laplacian", choices = { "laplacian", "secondgrad", "bending" },
                    doc = "the second-derivative term, labelled by its name: laplacian (the paper's (21), "
                          .. "mu_t ell^2 |Delta x|^2), secondgrad (the full mu_t ell^2 |grad grad x|^2 of (19)) or "
                          .. "bending (Koiter-type, (mu_t t^2/12)[|b|^2 + (tr b)^2] with t = thickness, nu = 1/2; "
                          .. "docs/bending.md)" },
    thickness = { default = M.t, min = 0, doc = "sheet thickness of the bending regulariser (m)" },
    backend = { default = M.defaults.backend,
                doc = "minimisation backend (lcem plugins; docs/backends.md; M.defaults says why this default)" },
    backend_options = { default = M.defaults.backend_options,
                        doc = "the backend's options, comma-separated key=value (docs/backends.md), e.g. precond=mg" },
    gtol = { default = M.defaults.gtol, min = 0, doc = "stopping rule: relative gradient norm (docs/backends.md)" },
    max_iter = { default = 0, min = 0, doc = "iteration limit per stage (0 = none)" },
    max_time = { default = 0.0, min = 0, doc = "wall-time limit per stage (s, 0 = none)" },
    levels = { default = 1, min = 1, max = 8, doc = "coarse-to-fine continuation levels (1 = none)" },
    coarse_gtol = { default = 0.0, min = 0, doc = "with levels > 1: gtol of the coarse levels (0 = the stage's gtol)" },
    out = { default = "out", doc = "output directory" },
    threads = { default = 0, min = 0, max = 64, doc = "assembly threads (0 = all cores)" },
    figures = { default = true, doc = "write VTU/CSV outputs and the PNG figures (gnuplot)" },
  }
  for k, v in pairs(extra or {}) do
    if spec[k] then error(("lcem.paper: parameter '%s' is declared by the case already"):format(k), 2) end
    spec[k] = v
  end
  return lcem.parameters(spec)
end

-- The edges' conditions of a case at the arcs' opening angle (rad; M.angle
-- is the paper's): the left (X1 = 0) and right (X1 = l1) arcs of length l2,
-- and with top_bottom = straight the lines between their end points, at
-- X2 = l2/2 -+ R sin(angle/2), z = 0 (R = l2/angle; at angle 0 the arcs are
-- straight and the lines the reference edges).  A continuation in the angle
-- gives the scene these through scene:set_boundary; a negative angle is the
-- arcs mirrored (bulges swapped), so that the boundary is smooth in the angle
-- through 0, where the continuation's central difference in it looks.
function M.boundary(case, P, angle)
  angle = angle or M.angle
  local flip = { up = angle < 0 and "down" or "up", down = angle < 0 and "up" or "down" }
  angle = math.abs(angle)
  local function arc(bulge)
    return geo.arc { length = M.l2, angle = angle, bulge = flip[bulge], kind = P.prescribed }
  end
  local half = angle > 0 and (M.l2 / angle) * math.sin(angle / 2) or M.l2 / 2
  local y0, y1 = M.l2 / 2 - half, M.l2 / 2 + half
  local b = { left = arc(case == "up_up" and "up" or "down"), right = arc("up") }
  if P.top_bottom == "straight" then
    b.bottom = geo.line { from = { 0, y0, 0 }, to = { M.l1, y0, 0 } }
    b.top = geo.line { from = { 0, y1, 0 }, to = { M.l1, y1, 0 } }
  end
  return b
end

-- How the prescribed edges are imposed: P.impose, or for "auto" (and a
-- caller's table without it) the weak penalty where all four edges are
-- prescribed -- there the constraint rows cost the order of the basis and
-- the penalty restores it (docs/discretisation.md, "Four prescribed edges")
-- -- and the rows elsewhere, where the penalty was not measured to help.
function M.impose(P)
  if P.impose == nil or P.impose == "auto" then return P.top_bottom == "straight" and "weak" or "strong" end
  return P.impose
end

function M.build(case, P)
  local model = P.model
  local membrane = lcem.term(model, {
    mu_t = M.mu_t, a = M.a, beta = M.beta, n0 = { 0, 1 }, reference = P.reference,
    smoothing = (model == "unconstrained" or model == "relaxed") and P.smoothing or nil,
  }, "membrane")
  local reg = P.regulariser or "laplacian"
  local regulariser = reg == "bending" and lcem.term("bending", { mu_t = M.mu_t, t = P.thickness or M.t, nu = 0.5 }, reg)
    or lcem.term(reg, { mu_t = M.mu_t, ell = P.ell }, reg)
  local terms = { membrane, regulariser }
  if P.pressure ~= 0 then
    terms[#terms + 1] = lcem.term("pressure", { p = P.pressure, mode = P.pressure_mode }, "pressure")
  end
  local boundary = M.boundary(case, P)
  local scene = lcem.scene {
    size = { M.l1, M.l2 }, cells = P.cells, quadrature = P.quadrature, threads = P.threads,
    impose = M.impose(P), terms = terms, boundary = boundary,
  }
  -- initial guess: the two arcs blended linearly in X1
  local left, right = boundary.left.curve, boundary.right.curve
  scene:set_configuration(function(X1, X2)
    local xi = X1 / M.l1
    local _, yl, zl = left(X2, 0, X2)
    local _, yr, zr = right(X2, M.l1, X2)
    return X1, (1 - xi) * yl + xi * yr, (1 - xi) * zl + xi * zr
  end)
  return scene
end

local function e6(x) return x * 1e6 end

-- VTU files for ParaView and the paper's figures (8-15) as PNG
function M.outputs(scene, case, P, tag, stages)
  local fig = require "lcem.figures"
  local title = ("%s, %s director, %s reference, %s cells"):format(
    case == "up_up" and "Up-Up" or "Down-Up", P.model, P.reference, P.cells)
  scene:write { vtu = tag .. ".vtu", net = tag .. "_net.vtu", csv = tag .. "_points.csv", sub = 2 }
  -- one ParaView file for both: the final surface and its control net as two
  -- parts of one time step (not two time steps of one series)
  scene:write_pvd { file = tag .. ".pvd", datasets = { tag .. ".vtu", tag .. "_net.vtu" }, times = { 0, 0 },
                    parts = { 0, 1 } }
  local csv = tag .. "_points.csv"
  fig.shape { csv = csv, png = tag .. "_shape.png", title = "deformed shape (fig. 8): " .. title }
  fig.isolines { csv = csv, png = tag .. "_isolines.png", title = "out-of-plane displacement (figs. 9, 12): " .. title }
  local reg = P.regulariser or "laplacian"
  fig.history { csv = stages, png = tag .. "_history.png", terms = { "membrane", reg },
                title = "energy history (figs. 10, 13): " .. title }
  fig.density { csv = csv, field = "energy_density.membrane", png = tag .. "_membrane_density.png",
                title = "membrane energy density (figs. 11, 14): " .. title }
  fig.density { csv = csv, field = "energy_density." .. reg, png = tag .. "_" .. reg .. "_density.png",
                title = reg .. " energy density (figs. 11, 14): " .. title }
  if P.model == "unconstrained" or P.model == "relaxed" then
    fig.director { csv = csv, field = "membrane.director_ref", png = tag .. "_director.png",
                   title = "director (fig. 15): " .. title }
  end
  if P.model == "relaxed" then
    fig.density { csv = csv, field = "membrane.director_tilt", unit = "rad", png = tag .. "_tilt.png",
                  title = "director tilt out of the sheet (transverse shear of (22)): " .. title }
  end
end

function M.run(case)
  local P = M.declare(case)
  lcem.mkdir(P.out)
  local scene = M.build(case, P)
  local tag = ("%s/%s_%s%s"):format(P.out, case, P.model, P.regulariser == "laplacian" and "" or "_" .. P.regulariser)
  local info = scene:info()
  print(("lcem: %s, %s model, %s reference, %s edges, top/bottom %s, imposed %s; mesh %s cells, %d control points, "
    .. "%d unknowns, %d free"):format(case, P.model, P.reference, P.prescribed, P.top_bottom, M.impose(P), P.cells,
    info.control_points, info.dofs, info.free))
  print(("lcem: backend %s%s, gtol %g")
    :format(P.backend, P.backend_options ~= "" and " " .. P.backend_options:gsub(",", " ") or "", P.gtol))
  local stages = {}
  local function solve(name, gtol)
    stages[#stages + 1] = tag .. "_" .. name .. ".csv"
    local r = scene:solve {
      backend = P.backend, options = M.options(P.backend_options), gtol = gtol, max_iter = P.max_iter, max_time = P.max_time, levels = P.levels,
      coarse_gtol = P.coarse_gtol > 0 and P.coarse_gtol or nil, history = tag .. "_" .. name .. ".csv", name = name,
    }
    print(("lcem: stage %-12s %-24s %5d iterations %7.1f s  membrane %.6f  %s %.6f  (1e-6 N m)  gnorm %.2e")
      :format(name, r.status, r.iterations, r.wall_time, e6(r.energy.terms.membrane), P.regulariser,
              e6(r.energy.terms[P.regulariser]), r.gnorm))
    return r
  end
  local result
  local ok, err = pcall(function()
    if P.pressure ~= 0 then
      solve("imperfection", math.max(P.gtol, 1e-6))
      if P.pressure_stage == "first" then scene:enable_term("pressure", false) end
    end
    result = solve("relaxed", P.gtol)
  end)
  if not ok then
    -- stopped by a signal (SIGINT, SIGTERM, SIGHUP): the scene holds the best
    -- point so far and its history is on disk; write its VTU files too
    if lcem.interrupted() and P.figures then
      scene:write { vtu = tag .. ".vtu", net = tag .. "_net.vtu" }
      io.stderr:write(("lcem: %s: the best point so far is in %s.vtu\n"):format(lcem.interrupted(), tag))
    end
    error(err, 0)
  end
  -- A result that does not converge says so (issue 20, point 4): with the arcs
  -- positioned by constraint rows the Laplacian energy keeps moving as h
  -- halves, measured by scripts/study/edge_layer.lua and written up in
  -- docs/discretisation.md, "What the default reading converges to".
  if M.impose(P) == "strong" and P.prescribed == "positioned" and P.top_bottom == "free" and P.regulariser == "laplacian" then
    print("lcem: note: this laplacian energy is NOT mesh-converged: the strong rows of the positioned arcs leave a layer "
      .. "there whose width scales with h, so it keeps changing as h halves (docs/discretisation.md, \"What the "
      .. "default reading converges to\"); --set impose=weak replaces the rows by a penalty and converges")
  end
  -- Which equilibrium this is: the solve's own second-order check at the
  -- final point (a factorisation certifies it; computed once, not again
  -- here).  Only where that check did not run or did not settle does the
  -- scenario ask scene:stability, and it says so.
  local so = result.second_order
  local eig, verdict
  if so and so.checked and so.certain then
    eig = so.eigenvalues
    verdict = so.minimum and "a strict local minimum" or ("NOT a minimum: a saddle of index %d"):format(so.index)
    verdict = verdict .. " (" .. so.method .. ")"
  elseif scene.stability then
    local ok, st = pcall(scene.stability, scene, { k = 4 })
    if ok then
      eig = st.eigenvalues
      verdict = (st.positive_definite and "a strict local minimum" or "NOT a minimum (saddle or degenerate)")
        .. " (scene:stability; the solve's check " .. (so and so.checked and "did not converge" or "did not run") .. ")"
    else
      print("lcem: stability analysis unavailable: " .. tostring(st))
    end
  end
  if eig then
    local t = {}
    for i, v in ipairs(eig) do t[i] = ("%.4e"):format(v) end
    print(("lcem: smallest eigenvalues of the constrained Hessian (N/m^3): %s -> %s"):format(table.concat(t, ", "), verdict))
  end
  local ref = M.reported[P.model .. "_" .. case]
  if ref and P.regulariser == "laplacian" then
    -- why ours differ, in one line (docs/paper.md has the study)
    print(("lcem: paper reports membrane %.2f, laplacian %.2f (1e-6 N m); it leaves the reference state and the edge "
           .. "conditions open and no reading of them reproduces these numbers (docs/paper.md compares them all)")
      :format(ref.membrane, ref.laplacian))
  end
  if P.figures then M.outputs(scene, case, P, tag, stages) end
  -- A stage that did not reach a certified equilibrium is not the main job's
  -- answer: its files are written (they show the point reached, and the JSON
  -- says the stage's status), but the run fails so that no caller takes them
  -- for a result.
  if not tostring(result.status):match("^converged") then
    error(("%s: stage 'relaxed' ended %s (%s); the files in %s show the point it reached, not an equilibrium")
      :format(case, result.status, tostring(result.message), P.out), 0)
  end
  return scene, result, P
end

return M
