--[[
tests/scenarios/loop_paper.lua - the paper's Up-Up case (frozen model,
left and right edges positioned on the arcs of share/lcem/paper.lua, top
and bottom free) on unstructured meshes of the rectangle against the
structured box-spline scene of paper.lua at the same h, both imposing the
arcs weakly (impose = "weak": the penalty of core/bc/weakbc.h on the
trace) and, for the study's table, both strongly (constraint rows).

    lcem run tests/scenarios/loop_paper.lua --set out=DIR [--set study=true]

The unstructured meshes (lcem.msh.lattice, written as gmsh files with the
physical curves left/right/bottom/top), all solved directly on the finest
net (solve{ levels = 1 }) by Newton from the paper's initial guess (the
arcs blended linearly in X1) to gtol 1e-8:
 - "regular": the structured mesh's three-direction lattice (where Loop's
   basis is the box spline);
 - "refined family": ONE perturbed coarse mesh of 10 x 4 cells (flips = 4:
   the diagonals of cells (2, 1) and (6, 1) flipped, four vertices of
   valence 5 and four of valence 7; jitter = 0.1: the vertices of row 2
   moved by up to 0.1 coarse cell) refined exactly by the scene's levels
   (lcem.scene{ levels = L }: 20 x 8 at L = 2, 40 x 16 at 3, 80 x 32 at 4).
   Refinement keeps the eight extraordinary vertices and turns the jitter
   into a smooth reparametrisation of the reference: the reference of a
   Loop scene is the limit surface of its net, and the limit map X(xi) of
   one refined net is the same at every level, so its derivatives stay
   O(1) as h falls.  This is how subdivision shells are refined in
   convergence studies (Cirak, Ortiz & Schroeder 2000);
 - "independent jitter" (the contrast, not a refinement family): a
   lattice made at each h with flips = 8 and jitter = 0.1 h.  Its jitter
   is a new pattern at the scale h, so the reference map's second
   derivatives are O(jitter / h^2) at every h and do not shrink, and its
   flips keep a fixed density of extraordinary vertices; the discrete
   space's second derivatives with respect to X then carry an error that
   does not vanish, and the weak Laplacian energy GROWS as h falls (the
   study's table; imposed strongly, its excess over the regular
   lattice's grows alike).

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

Test, at 40 x 16 cells (h = 0.25 mm, the finest within the suite's
budget: 80 x 32 is solved only structured, for the error estimate),
imposed weakly:
 - the bound: each term's |E_loop - E_struct| on the refined family below
   F times the structured weak discretisation error at 40 x 16, estimated
   by |E_struct(40 x 16) - E_struct(80 x 32)|, F = 3.  The structured weak
   readings converge at order about 2 (Laplacian) and 3 (membrane) (the
   study's table), so that difference is the error at 40 x 16 to within
   a factor of about 4/3; both discretisations converge to the same
   continuum energy, so their difference is at most the sum of their
   errors, and F = 3 leaves the Loop family's own error (extraordinary
   vertices, a curved reference map) room to be twice the structured one
   while a discrepancy of a few structured errors fails.  Measured:
   ratios 0.22 (membrane) and 0.041 (Laplacian);
 - the order: |E_loop - E_struct| on the refined family falls from
   20 x 8 to 40 x 16 at an order above 1 (the difference of two O(h^2)
   discretisations; a difference that does not vanish has order <= 0).
   Measured: 2.39 (membrane) and 2.37 (Laplacian);
 - on the regular lattice the two are one discrete problem: each term
   within 1e-6 (relative) of the structured one (measured 7e-14 and
   5e-14);
 - the criteria must catch what they are for: the independent-jitter
   family at 40 x 16 must exceed the bound and fall at an order <= 1
   (measured: ratios 19.8 and 19.9, orders -4.3 and -3.3: it grows), and
   the strong pair (refined family against structured, both with rows)
   must exceed the bound in both terms (measured: 117 and 99 times the
   weak structured error).
The study prints the table of docs/loop.md (20 x 8 to 80 x 32, weak and
strong, the three meshes) and the orders of the differences.
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local geo = require "lcem.geometry"
local msh = require "lcem.msh"

local P = lcem.parameters {
  out = { default = ".", doc = "directory for the mesh files" },
  study = { default = false, doc = "print the table of docs/loop.md (20x8 to 80x32, weak and strong) instead of the test" },
}

local F = 3      -- the test's bound, in structured weak discretisation errors (header)
local ORDER = 1  -- the least order of |E_loop - E_struct| from 20 x 8 to 40 x 16 (header)
local COARSE = { 10, 4 } -- the refinement family's coarse mesh

local function fail(fmt, ...) error("loop_paper: " .. fmt:format(...), 2) end

local PP = { model = "frozen", quadrature = 4, threads = 2, prescribed = "positioned", top_bottom = "free", pressure = 0,
             reference = "nematic", ell = paper.ell, regulariser = "laplacian" }

local function solve(s, what)
  local t0 = os.clock()
  local r = s:solve { backend = "newton", gtol = 1e-8, progress = false, levels = 1 }
  if r.status ~= "converged-gradient" then fail("%s: %s (%s)", what, r.status, r.message) end
  local e = s:evaluate()
  return { membrane = e.terms.membrane, laplacian = e.terms.laplacian, iterations = r.iterations,
           cpu = os.clock() - t0 }
end

local function structured(nx, ny, impose)
  PP.cells, PP.impose = ("%dx%d"):format(nx, ny), impose
  local s <close> = paper.build("up_up", PP)
  return solve(s, ("structured %s, %s"):format(PP.cells, impose))
end

-- the arcs of paper.lua as maps of the reference point (s = X2 on left/right)
local function arc_map(arc) return function(X1, X2) return arc.curve(X2, X1, X2) end end

-- the Loop meshes of the rectangle at nx x ny cells: "regular" (the lattice), "refined" (the
-- perturbed COARSE mesh refined exactly by the scene's levels to nx x ny) and "independent"
-- (a lattice perturbed at nx x ny itself, a new mesh at each h)
local MESH = {
  regular = { name = "Loop, regular" },
  refined = { name = "Loop, refined family", flips = 4, jitter = 0.1 },
  independent = { name = "Loop, independent jitter", flips = 8, jitter = 0.1 },
}

local function mesh_file(nx, ny, kind)
  local k = MESH[kind]
  local cx, cy, levels = nx, ny, 1
  if kind == "refined" then
    cx, cy = COARSE[1], COARSE[2]
    while cx < nx do cx, cy, levels = cx * 2, cy * 2, levels + 1 end
    if cx ~= nx or cy ~= ny then fail("%dx%d is not %dx%d refined", nx, ny, COARSE[1], COARSE[2]) end
    cx, cy = COARSE[1], COARSE[2]
  end
  local m = msh.lattice { size = { paper.l1, paper.l2 }, cells = { cx, cy }, flips = k.flips, jitter = k.jitter or 0 }
  local file = ("%s/loop_paper_%dx%d_%s.msh"):format(P.out, cx, cy, kind)
  msh.write(file, m)
  return file, levels
end

local function unstructured(nx, ny, kind, impose)
  local file, levels = mesh_file(nx, ny, kind)
  local left = geo.arc { length = paper.l2, angle = paper.angle, bulge = "up" }
  local right = geo.arc { length = paper.l2, angle = paper.angle, bulge = "up" }
  local s <close> = lcem.scene { mesh = file, levels = levels, threads = 2, impose = impose, terms = {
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
  return solve(s, ("%s %dx%d, %s"):format(MESH[kind].name, nx, ny, impose))
end

local function e6(x) return x * 1e6 end
local terms = { "membrane", "laplacian" }
local function order(d1, d2) return math.log(d1 / d2, 2) end

if P.study then
  print("Up-Up, frozen model (26), nematic reference, positioned arcs left/right, top/bottom free; Newton to gtol 1e-8. "
    .. "Energies in 1e-6 J. 'impose': weak (the penalty on the trace, core/bc/weakbc.h) or strong (constraint rows). "
    .. "'ratio' is |E_loop - E_struct| / |E_struct(h) - E_struct(h/2)|, the structured scene's discretisation error "
    .. "with the same imposition. 'Loop, refined family': ONE perturbed " .. ("%dx%d"):format(COARSE[1], COARSE[2])
    .. " mesh refined exactly to the row's cells; 'Loop, independent jitter': a perturbed lattice made at the row's "
    .. "cells.\n")
  print("| cells | h (mm) | impose | mesh | membrane | laplacian | membrane: loop - struct | ratio | laplacian: loop - struct | ratio | Newton its | cpu (s) |")
  print("|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
  local sizes = { { 20, 8 }, { 40, 16 }, { 80, 32 } }
  local D = {}
  for _, impose in ipairs { "weak", "strong" } do
    local S = {}
    D[impose] = { refined = {}, independent = {} }
    for i, n in ipairs(sizes) do S[i] = structured(n[1], n[2], impose) end
    for i, n in ipairs(sizes) do
      local err = S[i + 1] and { membrane = math.abs(S[i].membrane - S[i + 1].membrane),
                                 laplacian = math.abs(S[i].laplacian - S[i + 1].laplacian) }
      local h = paper.l1 / n[1] * 1e3
      print(("| %dx%d | %.3f | %s | structured | %.6f | %.6f | | | | | %d | %.1f |"):format(n[1], n[2], h, impose,
        e6(S[i].membrane), e6(S[i].laplacian), S[i].iterations, S[i].cpu))
      for _, kind in ipairs { "regular", "refined", "independent" } do
        local L = unstructured(n[1], n[2], kind, impose)
        local dm, dl = L.membrane - S[i].membrane, L.laplacian - S[i].laplacian
        print(("| %dx%d | %.3f | %s | %s | %.6f | %.6f | %+.2e | %s | %+.2e | %s | %d | %.1f |"):format(n[1], n[2], h,
          impose, MESH[kind].name, e6(L.membrane), e6(L.laplacian), e6(dm),
          err and ("%.2f"):format(math.abs(dm) / err.membrane) or "-", e6(dl),
          err and ("%.2f"):format(math.abs(dl) / err.laplacian) or "-", L.iterations, L.cpu))
        if D[impose][kind] then D[impose][kind][i] = { math.abs(dm), math.abs(dl) } end
      end
    end
  end
  for _, impose in ipairs { "weak", "strong" } do
    for _, kind in ipairs { "refined", "independent" } do
      local d = D[impose][kind]
      print(("\n%s, imposed %s: the order of |E_loop - E_struct| is %.2f and %.2f (membrane), %.2f and %.2f "
        .. "(Laplacian) from 20 x 8 to 40 x 16 and from 40 x 16 to 80 x 32."):format(MESH[kind].name, impose,
        order(d[1][1], d[2][1]), order(d[2][1], d[3][1]), order(d[1][2], d[2][2]), order(d[2][2], d[3][2])))
    end
  end
  return
end

-- the test at 40 x 16 (header)
local Sw = { structured(20, 8, "weak"), structured(40, 16, "weak"), structured(80, 32, "weak") }
local Rw = { unstructured(20, 8, "refined", "weak"), unstructured(40, 16, "refined", "weak") }
local Iw = { unstructured(20, 8, "independent", "weak"), unstructured(40, 16, "independent", "weak") }
local Lr = unstructured(40, 16, "regular", "weak")
local Ss, Rs = structured(40, 16, "strong"), unstructured(40, 16, "refined", "strong")
for _, term in ipairs(terms) do
  local err = math.abs(Sw[2][term] - Sw[3][term]) -- the structured weak error at 40 x 16
  local d1, d2 = math.abs(Rw[1][term] - Sw[1][term]), math.abs(Rw[2][term] - Sw[2][term])
  local i1, i2 = math.abs(Iw[1][term] - Sw[1][term]), math.abs(Iw[2][term] - Sw[2][term])
  local dr, ds = math.abs(Lr[term] - Sw[2][term]), math.abs(Rs[term] - Ss[term])
  print(("%s: structured weak %.6e J (40x16), error %.3e J (against 80x32); refined family %.6e J (ratio %.3f, "
    .. "order %.2f from 20x8); independent jitter %.6e J (ratio %.2f, order %.2f); regular %.6e J (relative %.1e); "
    .. "strong pair ratio %.2f"):format(term, Sw[2][term], err, Rw[2][term], d2 / err, order(d1, d2), Iw[2][term],
    i2 / err, order(i1, i2), Lr[term], dr / math.abs(Sw[2][term]), ds / err))
  if not (d2 < F * err) then
    fail("%s: |E_loop - E_struct| = %.3e J (weak, refined family, 40x16) exceeds %g x the structured error %.3e J",
      term, d2, F, err)
  end
  if not (order(d1, d2) > ORDER) then
    fail("%s: |E_loop - E_struct| (weak, refined family) %.3e J at 20x8, %.3e J at 40x16: order %.2f, not > %g", term,
      d1, d2, order(d1, d2), ORDER)
  end
  if not (dr < 1e-6 * math.abs(Sw[2][term])) then
    fail("%s: the regular lattice's weak Loop energy %.9e J is not the structured one %.9e J", term, Lr[term], Sw[2][term])
  end
  -- the criterion must reject what it is meant to catch
  if not (i2 > F * err and order(i1, i2) <= ORDER) then
    fail("%s: the independent-jitter family differs by %.3e J at 40x16 (bound %.3e J), order %.2f from 20x8: the "
      .. "criteria would not catch it", term, i2, F * err, order(i1, i2))
  end
  if not (ds > F * err) then
    fail("%s: the strong pair differs by %.3e J, within the bound %.3e J: the bound would not catch it", term, ds,
      F * err)
  end
end
