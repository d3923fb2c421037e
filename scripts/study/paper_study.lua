-- scripts/study/paper_study.lua - the interpretation study of the paper's
-- section 4 (issue 7): every reading of the open choices of docs/model.md, both
-- director models, Up-Up and Down-Up, at several resolutions, beside the
-- paper's six numbers; the stability of every final state; the paper's
-- qualitative claims checked on our results; the figures; Down-Up with the
-- exact relaxation (22) (`relaxed`) against (25) (`unconstrained`).
--
--   build/core/lcem run scripts/study/paper_study.lua [--set resolutions=50x20,100x40]
--
-- It writes docs/paper.md (atomically) and docs/img/paper_*.png.  Nothing in
-- docs/paper.md is typed by hand: every number comes from this run.
local lcem = require "lcem"
local paper = require "lcem.paper"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local map = dofile(here .. "/paper_map_lib.lua")

local S = lcem.parameters {
  resolutions = { default = "24x10,48x20", doc = "comma-separated mesh sizes, coarse to fine" },
  backend = { default = "newton", doc = "backend for the table" },
  pressure = { default = 100.0, doc = "imperfection pressure (Pa, dead load) of the 'pressure' reading" },
  gtol = { default = 1e-9, min = 0, doc = "stopping rule of every solve" },
  max_time = { default = 300.0, min = 0, doc = "wall-time limit per stage (s)" },
  figures_cells = { default = "", doc = "mesh of the figures (default: the finest resolution)" },
  docs = { default = "docs", doc = "output directory of paper.md and img/" },
  dynrelax_cells = { default = "40x16", doc = "mesh of the dynamic-relaxation comparison" },
  dynrelax_time = { default = 240.0, min = 0, doc = "wall-time limit of each dynrelax stage (s)" },
}

local resolutions = {}
for r in S.resolutions:gmatch("[^,]+") do resolutions[#resolutions + 1] = r end
assert(#resolutions >= 1, "no resolution given")
local finest = resolutions[#resolutions]
lcem.mkdir(S.docs .. "/img")
lcem.mkdir("out/study")

local l1, l2 = paper.l1, paper.l2
local k = paper.mu_t * paper.a ^ (1 / 3) / 2
local alpha = 1 - 1 / paper.a
local flat_iso = k * (3 - alpha - paper.beta) * l1 * l2 -- W2D(I) A, isotropic reference
local R = l2 / paper.angle
local cylinder_lap = paper.mu_t * paper.ell ^ 2 * l1 * l2 / R ^ 2

local function params(case, model, cells, reading)
  return {
    model = model, cells = cells, quadrature = 4, prescribed = reading.prescribed,
    top_bottom = reading.top_bottom, reference = reading.reference,
    pressure = reading.pressure and S.pressure or 0.0, pressure_mode = "dead",
    smoothing = 1e-8, ell = paper.ell, threads = 0, backend = S.backend, gtol = S.gtol,
    max_iter = 0, max_time = S.max_time, out = "out/study", figures = false,
  }
end

local function e6(x) return x * 1e6 end

-- one scenario: stage "imperfection" (if any), stage "relaxed"; returns a row
local function run(case, model, cells, reading, backend)
  local P = params(case, model, cells, reading)
  P.backend = backend or P.backend
  local scene = paper.build(case, P)
  local tag = ("out/study/%s_%s_%s_%s_%s_%s_%s_%s"):format(case, model, cells, reading.prescribed,
    reading.top_bottom, reading.reference, reading.pressure and "p" or "nop", P.backend)
  local t0 = os.clock()
  local stages, r = {}, nil
  if P.pressure ~= 0 then
    stages[#stages + 1] = tag .. "_imperfection.csv"
    scene:solve { backend = P.backend, gtol = math.max(P.gtol, 1e-6), max_time = P.max_time,
                  history = stages[#stages], name = "imperfection", progress = false }
    scene:enable_term("pressure", false)
  end
  stages[#stages + 1] = tag .. "_relaxed.csv"
  r = scene:solve { backend = P.backend, gtol = P.gtol, max_time = P.max_time, history = stages[#stages],
                    name = "relaxed", progress = false }
  local row = {
    case = case, model = model, cells = cells, reading = reading, backend = P.backend,
    status = r.status, iterations = r.iterations, time = r.wall_time,
    membrane = r.energy.terms.membrane, laplacian = r.energy.terms.laplacian, gnorm = r.gnorm,
    base = reading.reference == "isotropic" and flat_iso or 0.0,
  }
  row.membrane_rel = row.membrane - row.base
  if scene.stability then
    local ok, st = pcall(scene.stability, scene, { k = 4 })
    if ok then row.lam = st.eigenvalues[1]; row.definite = st.positive_definite end
  end
  row.scene, row.P, row.tag, row.stages = scene, P, tag, stages
  return row
end

local readings = {}
for _, prescribed in ipairs { "positioned", "clamped" } do
  for _, top_bottom in ipairs { "free", "straight" } do
    for _, reference in ipairs { "isotropic", "nematic" } do
      for _, pressure in ipairs { false, true } do
        readings[#readings + 1] = { prescribed = prescribed, top_bottom = top_bottom, reference = reference,
                                    pressure = pressure }
      end
    end
  end
end
local cases = {
  { "up_up", "frozen" }, { "down_up", "frozen" }, { "up_up", "unconstrained" }, { "down_up", "unconstrained" },
}

local lines = {}
local function out(fmt, ...) lines[#lines + 1] = select("#", ...) > 0 and fmt:format(...) or fmt end

-- ---- the table ---------------------------------------------------------------
local results = {}
for _, cells in ipairs(resolutions) do
  for _, reading in ipairs(readings) do
    for _, c in ipairs(cases) do
      local row = run(c[1], c[2], cells, reading)
      row.scene:close()
      row.scene = nil
      results[#results + 1] = row
      io.stderr:write(("study: %s %s %s %s/%s/%s/%s: %s, membrane %.4f (rel %.4f), laplacian %.4f (1e-6 N m)\n")
        :format(cells, c[1], c[2], reading.prescribed, reading.top_bottom, reading.reference,
                reading.pressure and "p" or "-", row.status, e6(row.membrane), e6(row.membrane_rel),
                e6(row.laplacian)))
    end
  end
end

-- which reading comes closest to the paper's six numbers (finest mesh)
local function key(r) return ("%s/%s/%s/%s"):format(r.prescribed, r.top_bottom, r.reference, r.pressure and "p" or "-") end
local score, best = {}, nil
for _, row in ipairs(results) do
  local ref = paper.reported[row.model .. "_" .. row.case]
  if ref and row.cells == finest then
    for _, base in ipairs { "absolute", "relative" } do
      local m = base == "absolute" and row.membrane or row.membrane_rel
      local kk = key(row.reading) .. "|" .. base
      local s = score[kk] or { sum = 0, n = 0, reading = row.reading, base = base }
      s.sum = s.sum + math.abs(e6(m) - ref.membrane) / ref.membrane + math.abs(e6(row.laplacian) - ref.laplacian) / ref.laplacian
      s.n = s.n + 1
      score[kk] = s
    end
  end
end
-- in key order: ties (absolute = relative in the nematic reference) resolve the same on every run
local score_keys = {}
for kk in pairs(score) do score_keys[#score_keys + 1] = kk end
table.sort(score_keys)
for _, kk in ipairs(score_keys) do
  local s = score[kk]
  if not best or s.sum < best.sum then best = s end
end

out("# The paper's computations: interpretation study")
out("")
out("Regenerate with `bash tools/make_docs_paper.sh` (runs the main job into `out/` and `build/core/lcem run scripts/study/paper_study.lua --set resolutions=%s`). Every number below is produced by that run; nothing is typed by hand.", S.resolutions)
out("")
out("Model and data as in [model.md](model.md): sheet %g mm x %g mm, mu t = %g N/m, a = %g, beta = %g, ell = %g mm; edges X1 = 0 and X1 = l1 prescribed as circular arcs of length l2 and opening angle 80 degrees (R = %.4f mm). Backend `%s`, stopping rule: relative gradient norm <= %g (see `docs/backends.md`), at most %g s per stage. Energies in 1e-6 N m.",
  l1 * 1e3, l2 * 1e3, paper.mu_t, paper.a, paper.beta, paper.ell * 1e3, R * 1e3, S.backend, S.gtol, S.max_time)
out("")
out("## The open choices")
out("")
out("- *edges*: the prescribed arcs `positioned` (the surface passes through them) or `clamped` (also the slope across them);")
out("- *top/bottom*: the edges X2 = 0, l2 `free` or held `straight` between the arcs' end points;")
out("- *reference*: `isotropic` (W2D at Fbar itself, as written in 2.2.1; the flat sheet then has W2D(I) A = %.4f x 1e-6 N m) or `nematic` (W2D(Fbar g0) - W2D(g0), stress-free flat sheet up to the beta term);", e6(flat_iso))
out("- *imperfection*: none, or a dead pressure of %g Pa along +X3 during a first stage, removed for the second;", S.pressure)
out("- *energy baseline*: the membrane energy reported absolute, or relative to the flat sheet (`rel` = absolute - W2D(I) A for the isotropic reference; the same for nematic).")
out("")
out("The paper's numbers (figs. 10, 13): frozen Up-Up %.2f / %.2f, frozen Down-Up %.2f / %.2f, unconstrained Down-Up %.2f / %.2f (membrane / Laplacian).",
  paper.reported.frozen_up_up.membrane, paper.reported.frozen_up_up.laplacian,
  paper.reported.frozen_down_up.membrane, paper.reported.frozen_down_up.laplacian,
  paper.reported.unconstrained_down_up.membrane, paper.reported.unconstrained_down_up.laplacian)
out("")
for _, cells in ipairs(resolutions) do
  out("## Results on %s cells", cells)
  out("")
  out("| edges | top/bottom | reference | imperfection | case | model | membrane | membrane rel | Laplacian | status | iterations | lambda_min |")
  out("|---|---|---|---|---|---|---|---|---|---|---|---|")
  for _, row in ipairs(results) do
    if row.cells == cells then
      local r = row.reading
      out("| %s | %s | %s | %s | %s | %s | %.4f | %.4f | %.4f | %s | %d | %s |", r.prescribed, r.top_bottom, r.reference,
        r.pressure and ("%g Pa"):format(S.pressure) or "none", row.case, row.model, e6(row.membrane), e6(row.membrane_rel),
        e6(row.laplacian), row.status, row.iterations, row.lam and ("%.3e"):format(row.lam) or "n/a")
    end
  end
  out("")
  -- issue 20, point 4: a result that does not converge says so where it is printed
  out("The Laplacian energies of the rows with top/bottom `free` (the arcs imposed as constraint rows; `positioned` "
    .. "is the default reading) are **not mesh-converged**: the rows leave a layer at the arcs whose width scales "
    .. "with h, and the energy keeps falling as h halves (docs/discretisation.md, \"What the default reading "
    .. "converges to\"; measured there for `positioned`, the `clamped` rows were not measured). The rows with "
    .. "top/bottom `straight` impose all four edges weakly (`paper.lua`'s `impose = auto`; docs/discretisation.md, "
    .. "\"Four prescribed edges\").")
  out("")
end

out("## Which reading comes closest")
out("")
if best then
  out("Measured by the sum of relative deviations from the paper's six numbers on the finest mesh (%s), the closest reading is **edges %s, top/bottom %s, reference %s, imperfection %s, membrane energy %s**, with a mean relative deviation of %.2f per number.",
    finest, best.reading.prescribed, best.reading.top_bottom, best.reading.reference,
    best.reading.pressure and "on" or "none", best.base, best.sum / (2 * best.n))
  if best.sum / (2 * best.n) > 0.25 then
    out("")
    out("**No reading matches the paper**: even the closest is off by more than 25 % per number on average. Our minimisers sit far below the paper's Laplacian energies; see the facts below.")
  end
end
out("")
out("## Facts to account for")
out("")
out("- The exact cylinder of radius R is admissible in Up-Up under every reading and costs 0 membrane energy (relative to the flat sheet) plus cbar t A / R^2 = %.4f x 1e-6 N m of Laplacian energy, less than the paper's Up-Up total %.2f. Our Up-Up minima are lower still: the Laplacian term |Delta x|^2 vanishes for harmonic maps, so a sheet that follows the arcs only near the prescribed edges and is nearly flat in between (x,11 = -x,22 near the edges) is cheaper than the cylinder. The regulariser of (21) does not penalise such saddles; the full second gradient |grad grad x|^2 of (19) would.", e6(cylinder_lap), paper.reported.frozen_up_up.membrane + paper.reported.frozen_up_up.laplacian)
out("- With the isotropic reference the flat sheet is prestressed (hard spot 5): W2D(I) A = %.4f x 1e-6 N m, two orders above the reported values, and the membrane energy of our minima sits far below it (column `membrane rel` is negative): the true minimisers relax the prestress by in-plane deformation.", e6(flat_iso))

-- ---- qualitative claims ---------------------------------------------------------
-- the named columns of the scene's sampled points (one value per point, in order)
local function sample_columns(row, names)
  local csv = row.tag .. "_points.csv"
  row.scene:write { csv = csv, sub = 1 }
  return map.read_grid(csv, names)
end

local function director_fraction(row)
  -- fraction of the sheet where the director lies within 30 degrees of X1
  local ang = sample_columns(row, { "membrane.director_angle" })["membrane.director_angle"]
  local m = 0
  for _, v in ipairs(ang) do if v < math.rad(30) or v > math.rad(150) then m = m + 1 end end
  return #ang > 0 and m / #ang or 0
end

out("")
out("## The paper's qualitative claims, checked")
out("")
local default = { prescribed = "positioned", top_bottom = "free", reference = "nematic", pressure = false }
if best then default = best.reading end
local fr = run("down_up", "frozen", finest, default)
local un = run("down_up", "unconstrained", finest, default)
local uu = run("up_up", "unconstrained", finest, default)
local ratio = fr.membrane_rel / un.membrane_rel
out("Reading: edges %s, top/bottom %s, reference %s, imperfection %s; %s cells.", default.prescribed, default.top_bottom,
  default.reference, default.pressure and "on" or "none", finest)
out("")
out("1. *In Down-Up the unconstrained membrane energy is well below the frozen one* (paper: factor 2.2). Ours: frozen %.4f, unconstrained %.4f (relative to the flat sheet, 1e-6 N m): %s.",
  e6(fr.membrane_rel), e6(un.membrane_rel),
  (un.membrane_rel < fr.membrane_rel) and ("holds, lower by %.4f"):format(e6(fr.membrane_rel - un.membrane_rel)) or "does not hold")
local fd, fu = director_fraction(un), director_fraction(uu)
out("2. *The director turns from (0,1) to (1,0) in a diamond-shaped midsection in Down-Up.* Fraction of the sheet where the director is within 30 degrees of X1: %.1f %% in Down-Up (see the director figure below).", 100 * fd)
out("3. *In Up-Up it does not turn.* The same fraction in Up-Up: %.1f %%; %s.", 100 * fu,
  fu < 0.05 and "holds" or "does not hold on our minimiser")
out("")
out("## Figures (%s cells, the reading above)", finest)
out("")
local tag = S.docs .. "/img/paper_down_up_unconstrained"
paper.outputs(un.scene, "down_up", un.P, tag, un.stages)
local tagu = S.docs .. "/img/paper_up_up_unconstrained"
paper.outputs(uu.scene, "up_up", uu.P, tagu, uu.stages)
local tagf = S.docs .. "/img/paper_down_up_frozen"
paper.outputs(fr.scene, "down_up", fr.P, tagf, fr.stages)
local rx = run("down_up", "relaxed", finest, default)
local tagr = S.docs .. "/img/paper_down_up_relaxed"
paper.outputs(rx.scene, "down_up", rx.P, tagr, rx.stages)
for _, t in ipairs { { tag, "unconstrained Down-Up" }, { tagf, "frozen Down-Up" }, { tagu, "unconstrained Up-Up" },
                     { tagr, "relaxed Down-Up" } } do
  out("### %s", t[2])
  out("")
  for _, f in ipairs { "shape", "isolines", "history", "membrane_density", "laplacian_density", "director", "tilt" } do
    local png = t[1] .. "_" .. f .. ".png"
    local fh = io.open(png)
    if fh then
      fh:close()
      out("![%s %s](%s)", t[2], f, png:gsub("^" .. S.docs .. "/", ""))
    end
  end
  out("")
end
fr.scene:close(); un.scene:close(); uu.scene:close(); rx.scene:close()

-- ---- the exact relaxation (22) against (25), Down-Up ------------------------------
-- every reading and resolution of the tables above, from the same start as the
-- unconstrained rows there
local function tilt_stats(row)
  local c = sample_columns(row, { "membrane.branch", "membrane.director_tilt" })
  local n, tilted, normal, tmax = #c["membrane.branch"], 0, 0, 0
  for i, b in ipairs(c["membrane.branch"]) do
    if b == 1 then tilted = tilted + 1 elseif b == 2 then normal = normal + 1 end
    tmax = math.max(tmax, c["membrane.director_tilt"][i])
  end
  return n > 0 and tilted / n or 0, n > 0 and normal / n or 0, tmax
end

local unconstrained_rows = {}
for _, row in ipairs(results) do
  if row.case == "down_up" and row.model == "unconstrained" then
    unconstrained_rows[row.cells .. "|" .. key(row.reading)] = row
  end
end
local cmp, nlower, nequal, nhigher = {}, 0, 0, 0
for _, cells in ipairs(resolutions) do
  for _, reading in ipairs(readings) do
    local r = run("down_up", "relaxed", cells, reading)
    r.tilted, r.normal, r.tilt_max = tilt_stats(r)
    r.scene:close()
    r.scene = nil
    r.u = assert(unconstrained_rows[cells .. "|" .. key(reading)])
    r.gain = (r.u.membrane + r.u.laplacian) - (r.membrane + r.laplacian)
    local scale = 1e-6 * math.abs(r.u.membrane_rel + r.u.laplacian) + 1e-15
    if r.gain > scale then nlower = nlower + 1 elseif r.gain < -scale then nhigher = nhigher + 1 else nequal = nequal + 1 end
    cmp[#cmp + 1] = r
    io.stderr:write(("study: %s down_up relaxed %s: %s, membrane rel %.4f, laplacian %.4f, lower by %.4f (1e-6 N m), tilted %.3f\n")
      :format(cells, key(reading), r.status, e6(r.membrane_rel), e6(r.laplacian), e6(r.gain), r.tilted))
  end
end
out("## Down-Up with the exact relaxation (22): `relaxed` against `unconstrained`")
out("")
local flat_relaxed = k * (1 + 2 / math.sqrt(paper.a) - paper.beta) * l1 * l2 -- relaxed W2D(I) A, isotropic
local function f4(x) x = e6(x); return ("%.4f"):format(math.abs(x) < 5e-5 and 0 or x) end -- no "-0.0000"
out("The term `relaxed` (docs/energies.md) evaluates (22) for the unconstrained director exactly: the transverse shear a3 is minimised at every point, so the director may tilt out of the sheet, and W2D <= (25) everywhere, with equality where the larger in-plane stretch exceeds sqrt(a) times the normal one (the `planar` branch). Every reading and mesh of the tables above, Down-Up, the same start and backend as the unconstrained rows there. Membrane energies are absolute here: the flat sheet of the isotropic reference costs %.4f with `unconstrained` but %.4f with `relaxed` (the director tilts there), so the two have no common baseline; in the nematic reference both flat sheets cost 0. *Lower by* is the unconstrained total (membrane + Laplacian) minus the relaxed one; *tilted* and *normal* are the fractions of the sampled points in those branches, *max tilt* the largest angle of the director out of the sheet.",
  e6(flat_iso), e6(flat_relaxed))
out("")
out("| cells | edges | top/bottom | reference | imperfection | membrane, unconstrained | membrane, relaxed | Laplacian, unconstrained | Laplacian, relaxed | lower by | tilted | normal | max tilt (deg) | status | iterations | lambda_min |")
out("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for _, r in ipairs(cmp) do
  local g = r.reading
  out("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %.3f | %.3f | %.1f | %s | %d | %s |", r.cells, g.prescribed,
    g.top_bottom, g.reference, g.pressure and ("%g Pa"):format(S.pressure) or "none", f4(r.u.membrane), f4(r.membrane),
    f4(r.u.laplacian), f4(r.laplacian), f4(r.gain), r.tilted, r.normal, math.deg(r.tilt_max), r.status, r.iterations,
    r.lam and ("%.3e"):format(r.lam) or "n/a")
end
out("")
out("Of these %d equilibria, %d are lower with `relaxed`, %d equal to 1e-6 relative (see their tilted fractions), and %d higher (`relaxed` reached another equilibrium from the same start).",
  #cmp, nlower, nequal, nhigher)
out("")

-- ---- dynamic relaxation the paper's way versus the other backends --------------
out("## Which equilibrium each backend reaches")
out("")
out("From the same start (the arcs blended in X1) on %s cells, reading as above but with the transient pressure (%g Pa, dead) of the paper's procedure: the paper's dynamic relaxation against the other backends. lambda_min is the smallest eigenvalue of the constrained Hessian at the final state (lumped-mass metric, see `core/solve/stability.h`): positive = a strict local minimum, negative = a saddle.", S.dynrelax_cells, S.pressure)
out("")
out("| case | model | backend | status | iterations | wall s | membrane rel | Laplacian | lambda_min |")
out("|---|---|---|---|---|---|---|---|---|")
local rd = { prescribed = default.prescribed, top_bottom = default.top_bottom, reference = default.reference, pressure = true }
for _, c in ipairs { { "down_up", "frozen" }, { "down_up", "unconstrained" } } do
  for _, b in ipairs { "dynrelax", "newton", "lbfgs" } do
    local saved = S.max_time
    if b == "dynrelax" then S.max_time = S.dynrelax_time end
    local ok, row = pcall(run, c[1], c[2], S.dynrelax_cells, rd, b)
    S.max_time = saved
    if ok then
      out("| %s | %s | %s | %s | %d | %.1f | %.4f | %.4f | %s |", c[1], c[2], b, row.status, row.iterations, row.time,
        e6(row.membrane_rel), e6(row.laplacian), row.lam and ("%.3e"):format(row.lam) or "n/a")
      row.scene:close()
    else
      out("| %s | %s | %s | error: %s | | | | | |", c[1], c[2], b, tostring(row):gsub("|", "/"))
    end
  end
end
out("")

-- ---- write atomically ------------------------------------------------------------
local path = S.docs .. "/paper.md"
local f = lcem.output(path)
f:write(table.concat(lines, "\n"), "\n")
f:close()
print("study: wrote " .. path)
