--[[
scripts/study/bending_study.lua - the paper's Up-Up case (frozen director,
nematic reference, positioned arcs, top/bottom free: the default reading)
with each second-derivative term: laplacian (the paper's (21)), secondgrad
(the full |grad grad x|^2 of (19)) and bending (Koiter-type, t = 0.1 mm);
prints the markdown tables of docs/bending.md (tools/make_docs_bending.sh).

    lcem run scripts/study/bending_study.lua [--set cells=25x10,50x20,100x40]

Per term and mesh: the newton equilibrium's energies, their observed order
and Richardson value (from the three finest meshes), the shape (height of
the centre, the Gaussian curvature on the centre line relative to the arcs'
1/R^2), and what happens at the free edges X2 = 0, l2: the share of the
term's energy within a strip of width `strip` along them (a layer whose
width scales with h shows as a share that changes as h halves while the
strip stays fixed; the same share along the prescribed arcs X1 = 0, l1
for comparison), and the term's density at (l1/2, 0) against the
centre's.
]]

local lcem = require "lcem"
local paper = require "lcem.paper"

local S = lcem.parameters {
  cells = { default = "25x10,50x20,100x40", doc = "meshes, comma-separated, h halving" },
  terms = { default = "laplacian,secondgrad,bending", doc = "regularisers to compare" },
  backend = { default = "newton", doc = "minimisation backend" },
  gtol = { default = 1e-9, min = 0, doc = "stopping rule" },
  max_time = { default = 900.0, min = 0, doc = "time limit per solve (s)" },
  strip = { default = 0.2e-3, min = 0, doc = "width of the strips along the free edges (m)" },
}

local function list(s)
  local t = {}
  for v in s:gmatch("[^,]+") do t[#t + 1] = v end
  return t
end
local meshes, regs = list(S.cells), list(S.terms)
local l1, l2 = paper.l1, paper.l2
local R = l2 / paper.angle
local function e6(x) return x * 1e6 end

-- The energy of term reg within the two strips of width S.strip along the
-- free edges (X2 = 0, l2) or the arcs (X1 = 0, l1): the trapezoid rule on a
-- grid of sample points finer than every mesh of the study.
local function strip_share(scene, reg, which)
  local along, across = which == "free" and l1 or l2, S.strip
  local na, nb, pts = 81, 41, {}
  for side = 0, 1 do
    for a = 0, na - 1 do
      for b = 0, nb - 1 do
        local u, v = along * a / (na - 1), across * b / (nb - 1)
        if side == 1 then v = (which == "free" and l2 or l1) - v end
        pts[#pts + 1] = which == "free" and { u, v } or { v, u }
      end
    end
  end
  local w = scene:sample { points = pts, fields = { reg .. ".energy_density" } }.terms[reg].energy_density
  local sum, k = 0, 0
  for _ = 0, 1 do
    for a = 0, na - 1 do
      for b = 0, nb - 1 do
        k = k + 1
        sum = sum + ((a == 0 or a == na - 1) and 0.5 or 1) * ((b == 0 or b == nb - 1) and 0.5 or 1) * w[k]
      end
    end
  end
  return sum * (along / (na - 1)) * (across / (nb - 1))
end

local function solve(reg, cells)
  local P = {
    model = "frozen", cells = cells, quadrature = 4, prescribed = "positioned", top_bottom = "free",
    reference = "nematic", pressure = 0.0, smoothing = 1e-8, ell = paper.ell, regulariser = reg,
    thickness = paper.t, threads = 0,
  }
  local scene = paper.build("up_up", P)
  local r = scene:solve { backend = S.backend, gtol = S.gtol, max_time = S.max_time, progress = false }
  local nx = tonumber(cells:match("^(%d+)x"))
  local row = { cells = cells, h = l1 / nx, status = r.status, gnorm = r.gnorm, it = r.iterations,
                membrane = r.energy.terms.membrane, reg = r.energy.terms[reg], total = r.energy.total }
  -- the term's energy within strips of width S.strip along the free edges
  -- (X2 = 0, l2) and along the prescribed arcs (X1 = 0, l1), as fractions
  -- of the term's energy; and its density at the middle of a free edge
  -- against the centre's
  row.strip = strip_share(scene, reg, "free") / row.reg
  row.strip_arcs = strip_share(scene, reg, "arcs") / row.reg
  local ln = scene:sample { points = { { l1 / 2, 0 }, { l1 / 2, l2 / 2 } }, fields = { reg .. ".energy_density" } }
  row.w0, row.wc = ln.terms[reg].energy_density[1], ln.terms[reg].energy_density[2]
  -- the shape on the centre line X2 = l2/2
  local cl = scene:sample { line = { from = { 0, l2 / 2 }, to = { l1, l2 / 2 }, n = 101 },
                            fields = { "x", "gaussian_curvature" } }
  local kmin, kmax = math.huge, -math.huge
  for i = 11, 91 do -- away from the prescribed arcs
    kmin = math.min(kmin, cl.gaussian_curvature[i] * R * R)
    kmax = math.max(kmax, cl.gaussian_curvature[i] * R * R)
  end
  row.zc, row.kmin, row.kmax = cl.x[51][3], kmin, kmax
  scene:close()
  return row
end

local function order_rich(a, b, c)
  local d1, d2 = b - a, c - b
  if d1 == 0 or d2 == 0 or d1 / d2 <= 1 then return nil, nil end
  local p = math.log(d1 / d2, 2)
  return p, c + d2 / (2 ^ p - 1)
end

local t0 = os.time()
for _, reg in ipairs(regs) do
  print(("### %s\n"):format(reg))
  print("| mesh | h mm | status | membrane | " .. reg .. " | total | centre z (mm) | K R^2 on the centre line | "
        .. "density at (l1/2, 0) / at (l1/2, l2/2) | share of the term's energy within " .. S.strip * 1e3
        .. " mm of the free edges | of the arcs |")
  print("|---|---|---|---:|---:|---:|---:|---|---:|---:|---:|")
  local rows = {}
  for _, c in ipairs(meshes) do
    local row = solve(reg, c)
    rows[#rows + 1] = row
    print(("| %s | %.4g | %s (gnorm %.0e) | %.6f | %.6f | %.6f | %.4f | %.3f .. %.3f | %.3g | %.4f | %.4f |")
      :format(row.cells, row.h * 1e3, row.status, row.gnorm, e6(row.membrane), e6(row.reg), e6(row.total),
              row.zc * 1e3, row.kmin, row.kmax, row.w0 / row.wc, row.strip, row.strip_arcs))
  end
  if #rows >= 3 then
    local a, b, c = rows[#rows - 2], rows[#rows - 1], rows[#rows]
    local out = {}
    for _, k in ipairs { "membrane", "reg", "total" } do
      local p, rich = order_rich(a[k], b[k], c[k])
      out[#out + 1] = p and ("%s: order %.2f, Richardson %.6f (± %.2g)"):format(k == "reg" and reg or k, p, e6(rich),
        math.abs(e6(rich - c[k]))) or ("%s: DOES NOT CONVERGE monotonically on these meshes (differences %.3g, %.3g)")
        :format(k == "reg" and reg or k, e6(b[k] - a[k]), e6(c[k] - b[k]))
    end
    print("\nEnergies in 1e-6 N m. From the three finest meshes: " .. table.concat(out, "; ") .. ".")
  end
  -- issue 20, point 4: a result that does not converge says so where it is printed
  if reg == "laplacian" then
    print("This is the default reading, whose Laplacian energy is **not mesh-converged**: the constraint rows of the "
      .. "positioned arcs leave a layer there whose width scales with h, so the energy keeps falling as h halves and "
      .. "the Richardson value above is not its limit (docs/discretisation.md, \"What the default reading converges "
      .. "to\").")
  end
  if #rows >= 2 then
    local f, sh = {}, {}
    for i = 2, #rows do
      f[#f + 1] = ("%.3g"):format((rows[i].w0 / rows[i].wc) / (rows[i - 1].w0 / rows[i - 1].wc))
      sh[#sh + 1] = ("%+.1f %%"):format(100 * (rows[i].strip / rows[i - 1].strip - 1))
    end
    print(("At each halving of h the density ratio at the free edge changes by the factor %s, and the share of "
      .. "the free-edge strips by %s."):format(table.concat(f, ", "), table.concat(sh, ", ")))
  end
  print("")
end
print(("(the study took %d s wall time)"):format(os.time() - t0))
