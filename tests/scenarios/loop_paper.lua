--[[
tests/scenarios/loop_paper.lua - the paper's Up-Up case (frozen model,
left and right edges positioned on the arcs of share/lcem/paper.lua, top
and bottom free) on an unstructured mesh of the rectangle against the
structured box-spline scene of paper.lua at the same h, both imposing the
arcs weakly (impose = "weak": the penalty of core/bc/weakbc.h on the
trace) and, for the study's table, both strongly (constraint rows).

    lcem run tests/scenarios/loop_paper.lua --set out=DIR [--set study=true]

The unstructured mesh (lcem.msh.lattice, written as a gmsh file with the
physical curves left/right/bottom/top) is the structured mesh's
three-direction lattice with the diagonals of a sparse set of interior
cells flipped (each flip makes two vertices of valence 5 and two of
valence 7) and the interior vertices moved by up to 0.1 h; the "regular"
rows keep the lattice as it is (where Loop's basis is the box spline).
All solve by Newton from the paper's initial guess (the arcs blended
linearly in X1) to gtol 1e-8.

Why weak against weak.  The strong rows impose more than the arcs: on an
edge of n cells the positioned unknowns (the edge line's values and the
ghost+partner sums) have 2n + 5 traces spanning a space of dimension
2n + 3, plus ghost/edge oscillations the trace hardly sees; the fits
leave those at a guess (the structured fit's, core/bc/edgefit.c; the
Loop fit's Tikhonov prior, core/fem/loop/loop_bc.c), a different one in
each discretisation, so the two strong solutions differ near the arcs
by more than the discretisation error, even on the regular lattice.  The
penalty fixes only the trace and leaves the rest to the energy, the same
on both (on the regular lattice the same basis, the same Gauss points and
the same stiffness: the same discrete problem).

Test (20 x 8 cells, h = 0.5 mm), both imposed weakly:
 - each term's |E_loop - E_struct| on the perturbed mesh below F times
   the structured weak discretisation error |E_struct(20 x 8) -
   E_struct(40 x 16)|, F = 3.  Measured: ratios 0.12 (membrane) and 0.56
   (Laplacian).  The structured weak readings converge fast (the change
   from 40 x 16 to 80 x 32 is a fraction of that from 20 x 8 to 40 x 16:
   the study's table), so that difference is the error at 20 x 8, and 3
   leaves the perturbed mesh's own error (vertices of valence 5 and 7
   inside) room to grow five-fold while a discrepancy of a few structured
   errors fails;
 - on the regular lattice the two are one discrete problem: each term
   within 1e-6 (relative) of the structured one (measured 3e-10 and 4e-9,
   the solver's tolerance);
 - the bound must catch what it is for: the strong pair (Loop against
   structured, both with rows, perturbed mesh) at 20 x 8 must exceed it
   in both terms (measured: 26 and 43 times the weak structured error).
The bound holds at 20 x 8 only: from 40 x 16 on, the perturbed meshes add
a Laplacian energy of their own that grows as h falls, imposed weakly or
strongly alike (the study's table: the perturbed rows move away from the
regular ones, whose weak energies are the structured ones); their flips
keep a fixed density of extraordinary vertices and their jitter is a new
mesh-scale pattern at each h, so they are not refinements of one
another (measured apart: the Laplacian energy of the interpolated
initial guess on the jittered lattice stays about 0.2 % above the
regular one's at 20 x 8, 40 x 16 and 80 x 32).  The study prints the table
of docs/loop.md (20 x 8 to 80 x 32, weak and strong).
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local geo = require "lcem.geometry"
local msh = require "lcem.msh"

local P = lcem.parameters {
  out = { default = ".", doc = "directory for the mesh files" },
  study = { default = false, doc = "print the table of docs/loop.md (20x8 to 80x32, weak and strong) instead of the test" },
}

local F = 3 -- the test's bound, in structured weak discretisation errors (header)

local function fail(fmt, ...) error("loop_paper: " .. fmt:format(...), 2) end

local PP = { model = "frozen", quadrature = 4, threads = 2, prescribed = "positioned", top_bottom = "free", pressure = 0,
             reference = "nematic", ell = paper.ell, regulariser = "laplacian" }

local function solve(s, what)
  local t0 = os.clock()
  local r = s:solve { backend = "newton", gtol = 1e-8, progress = false }
  if r.status ~= "converged-gradient" then fail("%s: %s (%s)", what, r.status, r.message) end
  local e = s:evaluate()
  return { membrane = e.terms.membrane, laplacian = e.terms.laplacian, iterations = r.iterations,
           cpu = os.clock() - t0, info = s:info() }
end

local function structured(nx, ny, impose)
  PP.cells, PP.impose = ("%dx%d"):format(nx, ny), impose
  local s <close> = paper.build("up_up", PP)
  return solve(s, ("structured %s, %s"):format(PP.cells, impose))
end

-- the arcs of paper.lua as maps of the reference point (s = X2 on left/right)
local function arc_map(arc) return function(X1, X2) return arc.curve(X2, X1, X2) end end

local function unstructured(nx, ny, perturbed, impose)
  local m = msh.lattice { size = { paper.l1, paper.l2 }, cells = { nx, ny }, flips = perturbed and 8 or nil,
                          jitter = perturbed and 0.1 or 0 }
  local file = ("%s/loop_paper_%dx%d%s.msh"):format(P.out, nx, ny, perturbed and "_perturbed" or "")
  msh.write(file, m)
  local left = geo.arc { length = paper.l2, angle = paper.angle, bulge = "up" }
  local right = geo.arc { length = paper.l2, angle = paper.angle, bulge = "up" }
  local s <close> = lcem.scene { mesh = file, threads = 2, impose = impose, terms = {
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
  return solve(s, ("unstructured %dx%d%s, %s"):format(nx, ny, perturbed and " perturbed" or "", impose))
end

local function e6(x) return x * 1e6 end
local terms = { "membrane", "laplacian" }

if P.study then
  print("Up-Up, frozen model (26), nematic reference, positioned arcs left/right, top/bottom free; Newton to gtol 1e-8. "
    .. "Energies in 1e-6 J. 'impose': weak (the penalty on the trace, core/bc/weakbc.h) or strong (constraint rows). "
    .. "'ratio' is |E_loop - E_struct| / |E_struct(h) - E_struct(h/2)|, the structured scene's discretisation error "
    .. "with the same imposition.\n")
  print("| cells | h (mm) | impose | mesh | membrane | laplacian | membrane: loop - struct | ratio | laplacian: loop - struct | ratio | Newton its | cpu (s) |")
  print("|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
  local sizes = { { 20, 8 }, { 40, 16 }, { 80, 32 } }
  local ratio = {}
  for _, impose in ipairs { "weak", "strong" } do
    local S = {}
    for i, n in ipairs(sizes) do S[i] = structured(n[1], n[2], impose) end
    for i, n in ipairs(sizes) do
      local err = S[i + 1] and { membrane = math.abs(S[i].membrane - S[i + 1].membrane),
                                 laplacian = math.abs(S[i].laplacian - S[i + 1].laplacian) }
      local h = paper.l1 / n[1] * 1e3
      print(("| %dx%d | %.3f | %s | structured | %.4f | %.4f | | | | | %d | %.1f |"):format(n[1], n[2], h, impose,
        e6(S[i].membrane), e6(S[i].laplacian), S[i].iterations, S[i].cpu))
      for _, pert in ipairs { false, true } do
        local L = unstructured(n[1], n[2], pert, impose)
        local dm, dl = L.membrane - S[i].membrane, L.laplacian - S[i].laplacian
        print(("| %dx%d | %.3f | %s | %s | %.4f | %.4f | %+.4f | %s | %+.4f | %s | %d | %.1f |"):format(n[1], n[2], h,
          impose, pert and "Loop, perturbed" or "Loop, regular", e6(L.membrane), e6(L.laplacian), e6(dm),
          err and ("%.2f"):format(math.abs(dm) / err.membrane) or "-", e6(dl),
          err and ("%.2f"):format(math.abs(dl) / err.laplacian) or "-", L.iterations, L.cpu))
        if err and pert then
          ratio[impose] = ratio[impose] or {}
          ratio[impose][i] = { math.abs(dm) / err.membrane, math.abs(dl) / err.laplacian }
        end
      end
    end
  end
  local w, st = ratio.weak, ratio.strong
  print(("\nOn the perturbed mesh the ratios are, at 20 x 8, %.2f (membrane) and %.2f (Laplacian) imposed weakly, "
    .. "%.2f and %.2f imposed strongly (the test allows %g imposed weakly); at 40 x 16, %.2f and %.2f weakly, "
    .. "%.2f and %.2f strongly."):format(w[1][1], w[1][2], st[1][1], st[1][2], F, w[2][1], w[2][2], st[2][1], st[2][2]))
  return
end

local Sw1, Sw2 = structured(20, 8, "weak"), structured(40, 16, "weak")
local Lw, Lr = unstructured(20, 8, true, "weak"), unstructured(20, 8, false, "weak")
local Ss, Ls = structured(20, 8, "strong"), unstructured(20, 8, true, "strong")
for _, term in ipairs(terms) do
  local err = math.abs(Sw1[term] - Sw2[term])
  local d, dr, ds = math.abs(Lw[term] - Sw1[term]), math.abs(Lr[term] - Sw1[term]), math.abs(Ls[term] - Ss[term])
  print(("%s: structured weak %.6e J (20x8), %.6e J (40x16); Loop weak 20x8: perturbed %.6e J (ratio %.2f), "
    .. "regular %.6e J (relative %.1e); strong pair ratio %.2f"):format(term, Sw1[term], Sw2[term], Lw[term], d / err,
    Lr[term], dr / math.abs(Sw1[term]), ds / err))
  if not (d < F * err) then
    fail("%s: |E_loop - E_struct| = %.3e J (weak, perturbed) exceeds %g x the structured error %.3e J", term, d, F, err)
  end
  if not (dr < 1e-6 * math.abs(Sw1[term])) then
    fail("%s: the regular lattice's weak Loop energy %.9e J is not the structured one %.9e J", term, Lr[term], Sw1[term])
  end
  if not (ds > F * err) then
    fail("%s: the strong pair differs by %.3e J, within the bound %.3e J: the bound would not catch it", term, ds,
      F * err)
  end
end
