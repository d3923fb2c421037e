--[[
tests/scenarios/loop_paper.lua - the paper's Up-Up case (frozen model,
left and right edges positioned on the arcs of share/lcem/paper.lua, top
and bottom free) on an unstructured mesh of the rectangle against the
structured box-spline scene of paper.lua at the same h.

    lcem run tests/scenarios/loop_paper.lua --set out=DIR [--set study=true]

The unstructured mesh (lcem.msh.lattice, written as a gmsh file with the
physical curves left/right/bottom/top) is the structured mesh's
three-direction lattice with the diagonals of a sparse set of interior
cells flipped (each flip makes two vertices of valence 5 and two of
valence 7) and the interior vertices moved by up to 0.1 h; the "regular"
rows keep the lattice as it is (where Loop's basis is the box spline, so
only the boundary constraints differ).  Both solve by Newton from the
paper's initial guess (the arcs blended linearly in X1) to gtol 1e-8.

Test (20 x 8 cells, h = 0.5 mm): for each term, |E_loop - E_struct| at
20 x 8 must be below 5 times the structured discretisation error there,
measured as |E_struct(20 x 8) - E_struct(40 x 16)|.  Measured ratios are
about 0.8 (membrane) and 3.7 (Laplacian) for the perturbed mesh (the
study's table); boundary constraints that hold the slope at the corners
(loop_bc.h's rule for irregular boundary vertices, before the lattice
corner rule) gave about 20 and 30, so 5 separates a correct corner
treatment from that one.  The study prints the table of docs/loop.md.
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local geo = require "lcem.geometry"
local msh = require "lcem.msh"

local P = lcem.parameters {
  out = { default = ".", doc = "directory for the mesh files" },
  study = { default = false, doc = "print the table of docs/loop.md (20x8 to 80x32) instead of the test" },
}

local function fail(fmt, ...) error("loop_paper: " .. fmt:format(...), 2) end

local PP = { model = "frozen", quadrature = 4, threads = 2, prescribed = "positioned", top_bottom = "free", pressure = 0,
             reference = "nematic", ell = paper.ell, impose = "auto", regulariser = "laplacian" }

local function solve(s, what)
  local t0 = os.clock()
  local r = s:solve { backend = "newton", gtol = 1e-8, progress = false }
  if r.status ~= "converged-gradient" then fail("%s: %s (%s)", what, r.status, r.message) end
  local e = s:evaluate()
  return { membrane = e.terms.membrane, laplacian = e.terms.laplacian, iterations = r.iterations,
           cpu = os.clock() - t0, info = s:info() }
end

local function structured(nx, ny)
  PP.cells = ("%dx%d"):format(nx, ny)
  local s <close> = paper.build("up_up", PP)
  return solve(s, "structured " .. PP.cells)
end

-- the arcs of paper.lua as maps of the reference point (s = X2 on left/right)
local function arc_map(arc) return function(X1, X2) return arc.curve(X2, X1, X2) end end

local function unstructured(nx, ny, perturbed)
  local m = msh.lattice { size = { paper.l1, paper.l2 }, cells = { nx, ny }, flips = perturbed and 8 or nil,
                          jitter = perturbed and 0.1 or 0 }
  local file = ("%s/loop_paper_%dx%d%s.msh"):format(P.out, nx, ny, perturbed and "_perturbed" or "")
  msh.write(file, m)
  local left = geo.arc { length = paper.l2, angle = paper.angle, bulge = "up" }
  local right = geo.arc { length = paper.l2, angle = paper.angle, bulge = "up" }
  local s <close> = lcem.scene { mesh = file, threads = 2, terms = {
      lcem.term("frozen", { mu_t = paper.mu_t, a = paper.a, beta = paper.beta, n0 = { 0, 1 }, reference = "nematic" },
                "membrane"),
      lcem.term("laplacian", { mu_t = paper.mu_t, ell = paper.ell }, "laplacian") },
    boundary = { left = { kind = "positioned", curve = arc_map(left) },
                 right = { kind = "positioned", curve = arc_map(right) } } }
  s:set_configuration(function(X1, X2) -- paper.lua's initial guess
    local xi = X1 / paper.l1
    local _, yl, zl = left.curve(X2, 0, X2)
    local _, yr, zr = right.curve(X2, paper.l1, X2)
    return X1, (1 - xi) * yl + xi * yr, (1 - xi) * zl + xi * zr
  end)
  local r = solve(s, ("unstructured %dx%d"):format(nx, ny))
  return r
end

local function e6(x) return x * 1e6 end

if P.study then
  print("Up-Up, frozen model (26), nematic reference, positioned arcs left/right, top/bottom free; Newton to gtol 1e-8. "
    .. "Energies in 1e-6 J. 'struct. error' is |E(h) - E(h/2)| of the structured scene; 'ratio' is "
    .. "|E_loop - E_struct| / struct. error.\n")
  print("| cells | h (mm) | mesh | membrane | laplacian | membrane: loop - struct | ratio | laplacian: loop - struct | ratio | Newton its | cpu (s) |")
  print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
  local sizes = { { 20, 8 }, { 40, 16 }, { 80, 32 } }
  local S = {}
  for i, n in ipairs(sizes) do S[i] = structured(n[1], n[2]) end
  for i, n in ipairs(sizes) do
    local err = S[i + 1] and { membrane = math.abs(S[i].membrane - S[i + 1].membrane),
                               laplacian = math.abs(S[i].laplacian - S[i + 1].laplacian) }
    local h = paper.l1 / n[1] * 1e3
    print(("| %dx%d | %.3f | structured | %.4f | %.4f | | | | | %d | %.1f |"):format(n[1], n[2], h, e6(S[i].membrane),
      e6(S[i].laplacian), S[i].iterations, S[i].cpu))
    for _, pert in ipairs { false, true } do
      local L = unstructured(n[1], n[2], pert)
      local dm, dl = L.membrane - S[i].membrane, L.laplacian - S[i].laplacian
      print(("| %dx%d | %.3f | %s | %.4f | %.4f | %+.4f | %s | %+.4f | %s | %d | %.1f |"):format(n[1], n[2], h,
        pert and "Loop, perturbed" or "Loop, regular", e6(L.membrane), e6(L.laplacian), e6(dm),
        err and ("%.2f"):format(math.abs(dm) / err.membrane) or "-", e6(dl),
        err and ("%.2f"):format(math.abs(dl) / err.laplacian) or "-", L.iterations, L.cpu))
    end
  end
  return
end

local S1, S2 = structured(20, 8), structured(40, 16)
local L = unstructured(20, 8, true)
for _, term in ipairs { "membrane", "laplacian" } do
  local err, d = math.abs(S1[term] - S2[term]), math.abs(L[term] - S1[term])
  print(("%s: structured %.6e J (20x8), %.6e J (40x16); unstructured %.6e J (20x8): |difference| / structured error = %.2f")
    :format(term, S1[term], S2[term], L[term], d / err))
  if not (d < 5 * err) then fail("%s: |E_loop - E_struct| = %.3e J exceeds 5 x the structured error %.3e J", term, d, err) end
end
