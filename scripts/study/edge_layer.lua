--[[
scripts/study/edge_layer.lua - what the default reading converges to (issue
20, point 4): the paper's Down-Up case with the top and bottom edges free and
the arcs positioned, solved on meshes halving h, with the layers of the
second-derivative term's energy density measured across the free edges and
across the prescribed arcs.

    build/core/lcem run scripts/study/edge_layer.lua                 (solve + report)
    ... --set record=out/edgelayer/a.lua --set runs=laplacian:strong  (solve only)
    ... --set report=out/edgelayer/a.lua,out/edgelayer/b.lua          (report only)

A run is regulariser:impose -- laplacian (the paper's (21)) or bending (the
Koiter-type term of docs/bending.md in its place), the arcs imposed as
constraint rows (strong, the default) or as a penalty (weak).  Per run and
mesh: the newton equilibrium's energies and time (one assembly thread); the
term's energy within strips of width `strip` along the arcs and along the
free edges (outside the arcs' strips) and in the rest; and the profiles of
its energy density across the free edges (mean over the middle half of
X1, both edges) and across each arc (mean over the middle half of X2),
sampled at steps of h/8 across the edge (share/lcem/edgelayer.lua).  Each profile's layer width is measured twice:
by the fit w = c0 + c1 d + A exp(-d/width) over d <= `fit_depth`, and by the
distance d90 within which 90 % of the density's departure from its
interior trend lies.  For each strong run with a weak run of the same term,
the excess density (strong minus weak, same mesh) across each arc and its
mean distance from the arc.  How each width scales with h is the slope of
log(width) against log(h) over the meshes: about 1 for a layer set by the
mesh, about 0 for one of fixed width.

The report prints the markdown block of docs/discretisation.md (tables and
the lines that read them, every number computed here) and writes the plot
data to `out` (a file per profile, and meshes_<run>.txt: the meshes of each run) (tools/make_docs_edgelayer.sh draws them with
share/lcem/plots/edgelayer_profiles.gp).
]]

local lcem = require "lcem"
local paper = require "lcem.paper"
local layer = require "lcem.edgelayer"
local runlist = require "lcem.runs"

local S = lcem.parameters {
  cells = { default = "25x10,50x20,100x40,200x80", doc = "meshes, comma-separated, h halving" },
  runs = { default = "laplacian:strong,laplacian:weak,bending:strong,bending:weak",
           doc = "regulariser:impose pairs, comma-separated" },
  case = { default = "down_up", choices = { "down_up", "up_up" }, doc = "the paper's case" },
  model = { default = "unconstrained", choices = { "frozen", "unconstrained" }, doc = "director model" },
  backend = { default = "newton", doc = "minimisation backend" },
  method = { default = "", doc = "newton's globalisation (its option `method`: line-search or trust-region; '' = "
                             .. "the backend's default)" },
  nested = { default = false, doc = "solve each mesh coarse-to-fine from the first mesh of `cells` (levels = its "
                                    .. "place in the list), so that every mesh follows the coarsest mesh's equilibrium" },
  gtol = { default = 1e-9, min = 0, doc = "stopping rule of every solve" },
  max_time = { default = 1800.0, min = 0, doc = "wall-time limit per solve (s)" },
  threads = { default = 1, min = 0, max = 64, doc = "assembly threads per solve" },
  strip = { default = 0.5e-3, min = 0, doc = "width of the strips of the energy budget (m)" },
  depth = { default = 1e-3, min = 0, doc = "depth of the profiles from the edge (m)" },
  fit_depth = { default = 0.5e-3, min = 0, doc = "the profiles are fitted over d <= fit_depth (m)" },
  record = { default = "", doc = "solve only: write the measurements to this file (a Lua table)" },
  report = { default = "", doc = "report only: the record files to read, comma-separated" },
  out = { default = "out/edgelayer", doc = "directory of the plot data" },
}

local function list(s) return runlist.split(s, ",") end
local l1, l2 = paper.l1, paper.l2
local function e6(x) return x * 1e6 end

-- ---- solving and measuring ---------------------------------------------------

local function measure(run, cells, place)
  local reg, impose = run:match("^(%w+):(%w+)$")
  if not reg then error(("edge_layer: run '%s' is not regulariser:impose"):format(run)) end
  local P = {
    model = S.model, cells = cells, quadrature = 4, prescribed = "positioned", top_bottom = "free",
    impose = impose, reference = "nematic", pressure = 0.0, smoothing = 1e-8, ell = paper.ell,
    regulariser = reg, thickness = paper.t, threads = S.threads,
  }
  local scene = paper.build(S.case, P)
  -- a non-convex energy: a direct solve on each mesh may reach another
  -- equilibrium than its neighbours (seen with `bending`: 50x20 from the
  -- blended arcs and from 25x10 end 1.2e-9 J apart), and a layer measured
  -- across meshes must compare one equilibrium; `nested` starts each mesh
  -- from the refined solutions of the coarser ones
  local levels = S.nested and place or 1
  local r = scene:solve { backend = S.backend, gtol = S.gtol, max_time = S.max_time, progress = false,
                          levels = levels, options = S.method ~= "" and { method = S.method } or nil }
  local so = r.second_order or {}
  local field = reg .. ".energy_density"
  local h = l1 / tonumber(cells:match("^(%d+)x"))
  local s = S.strip
  -- fine across the edges (h/8: a layer as thin as the mesh is resolved), h/2 along them
  local across, along = h / 8, h / 2
  local arcs = layer.integral(scene, field, { 0, s, 0, l2 }, { across, along })
    + layer.integral(scene, field, { l1 - s, l1, 0, l2 }, { across, along })
  local free = layer.integral(scene, field, { s, l1 - s, 0, s }, { along, across })
    + layer.integral(scene, field, { s, l1 - s, l2 - s, l2 }, { along, across })
  local rec = {
    run = run, reg = reg, impose = impose, cells = cells, h = h,
    status = r.status, iterations = r.iterations, wall = r.wall_time, gnorm = r.gnorm,
    levels = levels, total_iterations = r.total_iterations or r.iterations,
    lambda_min = so.lambda_min, index = so.index, minimum = so.minimum,
    membrane = r.energy.terms.membrane, term = r.energy.terms[reg], arcs = arcs, free = free, profiles = {},
  }
  local mid1, mid2 = { l1 / 4, 3 * l1 / 4 }, { l2 / 4, 3 * l2 / 4 }
  local opts = { depth = S.depth, step = across }
  local bottom = layer.profile(scene, field, "bottom", mid1, opts)
  local top = layer.profile(scene, field, "top", mid1, opts)
  for k = 1, #bottom.w do bottom.w[k] = 0.5 * (bottom.w[k] + top.w[k]) end
  rec.profiles.free = bottom
  rec.profiles.left = layer.profile(scene, field, "left", mid2, opts)
  rec.profiles.right = layer.profile(scene, field, "right", mid2, opts)
  scene:close()
  return rec
end

-- a Lua literal of plain data (numbers to 17 digits)
local function serialise(v, out)
  if type(v) == "table" then
    out[#out + 1] = "{"
    if #v > 0 then
      for _, x in ipairs(v) do serialise(x, out); out[#out + 1] = "," end
    else
      local keys = {}
      for k in pairs(v) do keys[#keys + 1] = k end
      table.sort(keys)
      for _, k in ipairs(keys) do
        out[#out + 1] = ("[%q]="):format(k)
        serialise(v[k], out)
        out[#out + 1] = ","
      end
    end
    out[#out + 1] = "}"
  elseif type(v) == "number" then
    out[#out + 1] = ("%.17g"):format(v)
  else
    out[#out + 1] = ("%q"):format(v)
  end
end

local function solve_all()
  local recs = {}
  for _, run in ipairs(list(S.runs)) do
    for place, cells in ipairs(list(S.cells)) do
      local rec = measure(run, cells, place)
      recs[#recs + 1] = rec
      io.stderr:write(("edge_layer: %s %s: %s in %.1f s\n"):format(run, cells, rec.status, rec.wall))
    end
  end
  return recs
end

-- ---- the report ------------------------------------------------------------------

-- slope of log(y) against log(h): how y scales with h
local function slope(hs, ys)
  local n, sx, sy, sxx, sxy = 0, 0, 0, 0, 0
  for k = 1, #hs do
    if ys[k] > 0 then
      local x, y = math.log(hs[k]), math.log(ys[k])
      n, sx, sy, sxx, sxy = n + 1, sx + x, sy + y, sxx + x * x, sxy + x * y
    end
  end
  if n < 2 then return nil end
  return (n * sxy - sx * sy) / (n * sxx - sx * sx), n
end

local function scaling_words(p, n, none)
  if not p then return none or "(too few meshes)" end
  local from = n == 2 and " (a slope between two meshes, not a fit)" or ""
  if p > 0.7 then return ("width ~ h^%.2f: a layer set by the mesh%s"):format(p, from) end
  if p < 0.3 then return ("width ~ h^%.2f: a layer of fixed width%s"):format(p, from) end
  return ("width ~ h^%.2f: neither fixed nor set by the mesh%s"):format(p, from)
end

local EDGES = { { "free", "free edges" }, { "left", "left arc" }, { "right", "right arc" } }

local function by_run(recs)
  local runs, order = {}, {}
  for _, r in ipairs(recs) do
    if not runs[r.run] then runs[r.run], order[#order + 1] = {}, r.run end
    table.insert(runs[r.run], r)
  end
  for _, list_ in pairs(runs) do table.sort(list_, function(a, b) return a.h > b.h end) end
  return runs, order
end

local function write_profile(path, rec, p, excess)
  local f = assert(io.open(path, "w"))
  f:write(("# %s %s h = %g mm: d (mm), d/h, density (J/m^2)%s\n"):format(rec.run, rec.cells, rec.h * 1e3,
    excess and ", excess over the weak run (J/m^2)" or ""))
  for k = 1, #p.d do
    f:write(("%.6g %.6g %.9g"):format(p.d[k] * 1e3, p.d[k] / rec.h, p.w[k]))
    if excess then f:write((" %.9g"):format(excess[k])) end
    f:write("\n")
  end
  f:close()
end

-- "changes by a, b, c ... at each halving of h, successive ratios ..." of one
-- quantity's differences between consecutive converged meshes
local function changes(what, diffs)
  local d, ratios = {}, {}
  for i, x in ipairs(diffs) do d[i] = ("%+.2g"):format(e6(x)) end
  for k = 2, #diffs do ratios[#ratios + 1] = ("%.2f"):format(diffs[k] / diffs[k - 1]) end
  return ("%s changes by %s (1e-6 N m) at each halving of h%s"):format(what, table.concat(d, ", "),
    #ratios > 0 and (", successive ratios %s (1/2 for order 1, 1/16 for order 4; a ratio >= 1 does not converge)")
      :format(table.concat(ratios, ", ")) or "")
end

local function energy_table(runs, order)
  print("| run | mesh | h mm | status | lambda_min (N/m^3) | index | levels | newton iterations (all levels) | time (s) "
        .. "| membrane | term | total | term's change from the coarser mesh |")
  print("|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
  local verdict = {}
  for _, run in ipairs(order) do
    local prev, dterm, dtotal = nil, {}, {}
    for _, r in ipairs(runs[run]) do
      -- changes between converged solves only
      local conv = r.status:match("^converged")
      local change = (prev and conv) and ("%+.6f"):format(e6(r.term - prev.term)) or "-"
      if prev and conv then
        dterm[#dterm + 1] = r.term - prev.term
        dtotal[#dtotal + 1] = (r.membrane + r.term) - (prev.membrane + prev.term)
      end
      -- records of older runs carry no second-order check or levels
      local lam = r.lambda_min and ("%.4g"):format(r.lambda_min) or "-"
      local iters = r.levels and r.levels > 1 and ("%d (%d)"):format(r.iterations, r.total_iterations)
                    or tostring(r.iterations)
      print(("| %s | %s | %.4g | %s | %s | %s | %s | %s | %.1f | %.6f | %.6f | %.6f | %s |"):format(run, r.cells,
        r.h * 1e3, r.status, lam, r.index and tostring(r.index) or "-", tostring(r.levels or 1), iters, r.wall,
        e6(r.membrane), e6(r.term), e6(r.membrane + r.term), change))
      if conv then prev = r end
    end
    verdict[#verdict + 1] = ("- %s: %s; %s"):format(run, changes("the term's energy", dterm),
                                                      changes("the total", dtotal))
    -- a total still falling by a steady ratio near 1 has not converged: say
    -- so here, where it is printed (issue 20 point 4)
    local n = #dtotal
    if n >= 2 and dtotal[n] / dtotal[n - 1] > 0.5 then
      verdict[#verdict + 1] = ("  - **%s: the total energy is not mesh-converged** on these meshes (its last "
        .. "ratio %.2f is above 1/2, the ratio of order 1)"):format(run, dtotal[n] / dtotal[n - 1])
    end
  end
  print("\nEnergies in 1e-6 N m; \"term\" is the run's second-derivative term (`laplacian` or `bending`).\n")
  for _, v in ipairs(verdict) do print(v) end
end

local function budget_table(runs, order)
  print("| run | mesh | term in the arcs' strips | in the free edges' strips | the rest |")
  print("|---|---|---:|---:|---:|")
  for _, run in ipairs(order) do
    for _, r in ipairs(runs[run]) do
      print(("| %s | %s | %.6f | %.6f | %.6f |"):format(run, r.cells, e6(r.arcs), e6(r.free), e6(r.term - r.arcs - r.free)))
    end
  end
  print("")
  for _, run in ipairs(order) do
    local L = runs[run]
    if #L >= 2 then
      local a, b = L[1], L[#L]
      local d = b.term - a.term
      print(("- %s, %s to %s: of the term's change %+.4f (1e-6 N m), the arcs' strips carry %.0f %%, the free edges' %.0f %%, the rest %.0f %%.")
        :format(run, a.cells, b.cells, e6(d), 100 * (b.arcs - a.arcs) / d, 100 * (b.free - a.free) / d,
                100 * ((b.term - b.arcs - b.free) - (a.term - a.arcs - a.free)) / d))
    end
  end
end

local function width_table(runs, order)
  print(("| run | edge | mesh | density at the edge (J/m^2) | fitted width (mm) | width / h | A (J/m^2) | d90 (mm) | d90 / h |"))
  print("|---|---|---|---:|---:|---:|---:|---:|---:|")
  local lines = {}
  for _, run in ipairs(order) do
    for _, e in ipairs(EDGES) do
      local hs, ws, ds, w0 = {}, {}, {}, {}
      for _, r in ipairs(runs[run]) do
        local p = r.profiles[e[1]]
        w0[#w0 + 1] = p.w[1]
        local f = layer.fit(p.d, p.w, S.fit_depth)
        local d90 = layer.fraction_width(p.d, p.w, S.fit_depth, 0.9)
        hs[#hs + 1], ds[#ds + 1] = r.h, d90
        ws[#ws + 1] = f.found and f.width or -1 -- slope() skips it
        print(("| %s | %s | %s | %.3g | %s | %s | %s | %.4g | %.3g |"):format(run, e[2], r.cells, p.w[1],
          f.found and ("%.4g"):format(f.width * 1e3) or "none", f.found and ("%.3g"):format(f.width / r.h) or "-",
          f.found and ("%.3g"):format(f.A) or "-", d90 * 1e3, d90 / r.h))
      end
      local p0 = slope(hs, w0)
      local pw, nw = slope(hs, ws)
      local pd, nd = slope(hs, ds)
      lines[#lines + 1] = ("- %s, %s: exponential fit, %s; d90, %s; the density at the edge ~ h^%s."):format(run, e[2],
        scaling_words(pw, nw, "no layer found on two meshes or more"), scaling_words(pd, nd),
        p0 and ("%.2f"):format(p0) or "?")
    end
  end
  print("")
  for _, l in ipairs(lines) do print(l) end
end

-- strong minus weak of the same term on the same mesh, across each arc
local function excess_table(runs, order)
  local any = false
  for _, run in ipairs(order) do
    local reg, impose = run:match("^(%w+):(%w+)$")
    local weak = runs[reg .. ":weak"]
    if impose == "strong" and weak then
      if not any then
        print("| run | arc | mesh | excess energy per arc (1e-6 N m) | mean distance of the excess from the arc (mm) | / h |")
        print("|---|---|---|---:|---:|---:|")
        any = true
      end
      for _, side in ipairs { "left", "right" } do
        local hs, ms, es = {}, {}, {}
        for _, r in ipairs(runs[run]) do
          for _, w in ipairs(weak) do
            if w.cells == r.cells then
              local p, q = r.profiles[side], w.profiles[side]
              local ex, m0, m1 = {}, 0, 0
              for k = 1, #p.d do
                ex[k] = p.w[k] - q.w[k]
                local wt = (k == 1 or k == #p.d) and 0.5 or 1
                m0, m1 = m0 + wt * ex[k], m1 + wt * p.d[k] * math.abs(ex[k])
              end
              local dd = p.d[2] - p.d[1]
              local mean = m1 / (math.abs(m0) > 0 and math.abs(m0) or 1)
              -- the mean profile over the middle half of the arc, times the arc's length
              local energy = m0 * dd * l2
              hs[#hs + 1], ms[#ms + 1], es[#es + 1] = r.h, mean, energy
              print(("| %s | %s | %s | %.6f | %.4g | %.3g |"):format(run, side, r.cells, e6(energy), mean * 1e3, mean / r.h))
              write_profile(("%s/excess_%s_%s_%s.dat"):format(S.out, run:gsub(":", "-"), side, r.cells), r, p, ex)
            end
          end
        end
        local pe = slope(hs, es)
        local pm, nm = slope(hs, ms)
        print(("\n- %s, %s arc: mean distance %s; the excess energy ~ h^%s.\n"):format(run, side,
          scaling_words(pm, nm), pe and ("%.2f"):format(pe) or "?"))
      end
    end
  end
end

-- the largest difference of the profiles of two meshes at the coarser one's
-- distances, relative to the coarser profile's largest value
local function profile_change(coarse, fine)
  local peak, diff, k = 0, 0, 1
  for i = 1, #coarse.d do
    while k < #fine.d and fine.d[k] < coarse.d[i] - 1e-12 do k = k + 1 end
    if math.abs(fine.d[k] - coarse.d[i]) <= 1e-12 then
      diff = math.max(diff, math.abs(fine.w[k] - coarse.w[i]))
    end
    peak = math.max(peak, math.abs(coarse.w[i]))
  end
  return peak > 0 and diff / peak or 0
end

-- per run, from its two finest meshes: how much the profiles across each edge
-- and the term's energy still change; then what that says (thresholds stated)
local SETTLED = 0.1
local function conclusion(runs, order)
  local facts = {}
  for _, run in ipairs(order) do
    local L = runs[run]
    if #L >= 2 then
      local c, f = L[#L - 1], L[#L]
      local t = { cells = c.cells .. " to " .. f.cells, energy = math.abs(f.term - c.term) / math.abs(f.term) }
      for _, e in ipairs(EDGES) do t[e[1]] = profile_change(c.profiles[e[1]], f.profiles[e[1]]) end
      t.arcs = math.max(t.left, t.right)
      facts[run] = t
      print(("- %s, %s: the profile across the free edges changes by %.1f %% of its peak, across the arcs by %.1f %% "
        .. "(left) and %.1f %% (right); the term's energy by %.2g %%.")
        :format(run, t.cells, 100 * t.free, 100 * t.left, 100 * t.right, 100 * t.energy))
    end
  end
  print(("\nA profile counts as settled here when it changes by less than %.0f %% of its peak at the last halving."):format(100 * SETTLED))
  for _, reg in ipairs { "laplacian", "bending" } do
    local st, wk = facts[reg .. ":strong"], facts[reg .. ":weak"]
    if st then
      local where = {}
      if st.free >= SETTLED then where[#where + 1] = "the free edges" end
      if st.arcs >= SETTLED then where[#where + 1] = "the arcs" end
      local line = ("- **%s, strong rows:** "):format(reg)
      if #where == 0 then
        line = line .. "the profiles across both kinds of edge have settled"
      else
        line = line .. "the profiles have not settled across " .. table.concat(where, " and ")
          .. (st.free < SETTLED and " (across the free edges they have)" or "")
      end
      if wk then
        line = line .. ("; with the weak penalty %s, and the energy changes by %.2g %% against %.2g %% with the rows.")
          :format((wk.free < SETTLED and wk.arcs < SETTLED) and "every profile has settled"
                  or "some profiles have not settled either", 100 * wk.energy, 100 * st.energy)
      else
        line = line .. "."
      end
      print(line)
    end
  end
  -- the question of issue 20, point 4, answered from the laplacian runs
  local st, wk = facts["laplacian:strong"], facts["laplacian:weak"]
  if st and wk then
    print("")
    if st.free < SETTLED and st.arcs >= SETTLED and wk.free < SETTLED and wk.arcs < SETTLED and wk.energy < st.energy / 4 then
      print("**Conclusion.** The layer that keeps the default reading's Laplacian energy from settling is at the "
        .. "positioned arcs, where the strong rows impose more than the arcs' position, not at the free edges: across "
        .. "the free edges the profile settles with the rows as without them, and with the weak penalty in their place "
        .. "every profile settles and the energy with them. It is an error of the discrete boundary condition, not a "
        .. "continuum problem without a smooth minimiser at the free edges.")
    else
      print("**Conclusion.** These measurements do not single out the arcs' rows as the layer that keeps the energy "
        .. "from settling (see the facts above).")
    end
  end
  -- and checked with a real bending energy in place of the regulariser
  local bst, bwk = facts["bending:strong"], facts["bending:weak"]
  if bst and bwk then
    print("")
    if bst.free < SETTLED and bwk.free < SETTLED and bwk.arcs < SETTLED then
      print(("With `bending` in place of the Laplacian the edges behave alike: across the free edges the term's "
        .. "profile settles with the rows (%.1f %% of its peak at the last halving) and with the penalty (%.1f %%), across "
        .. "the arcs with the penalty only (%.1f %% against %.1f %% with the rows): a real bending energy leaves no "
        .. "mesh-set layer at the free edges either. A total energy that the lines under the energy table call not "
        .. "mesh-converged is not, whatever the edges do."):format(100 * bst.free, 100 * bwk.free, 100 * bwk.arcs,
        100 * bst.arcs))
    else
      print("With `bending` in place of the Laplacian the profiles do not follow the same pattern (see the facts above).")
    end
  end
end

local function report(recs)
  lcem.mkdir(S.out)
  -- every solve in the energy table; only those that converged are measured
  local all, order = by_run(recs)
  local ok, stopped = {}, {}
  for _, r in ipairs(recs) do
    if r.status:match("^converged") then ok[#ok + 1] = r else stopped[#stopped + 1] = r end
  end
  local runs = by_run(ok)
  for _, run in ipairs(order) do runs[run] = runs[run] or {} end
  for _, run in ipairs(order) do
    local names = {}
    for _, r in ipairs(runs[run]) do names[#names + 1] = r.cells end
    local f = assert(io.open(("%s/meshes_%s.txt"):format(S.out, run:gsub(":", "-")), "w"))
    f:write(table.concat(names, " "), "\n")
    f:close()
    for _, r in ipairs(runs[run]) do
      for _, e in ipairs(EDGES) do
        write_profile(("%s/profile_%s_%s_%s.dat"):format(S.out, run:gsub(":", "-"), e[1], r.cells), r, r.profiles[e[1]])
      end
    end
  end
  print("### Energies\n")
  energy_table(all, order)
  for _, r in ipairs(stopped) do
    print(("- %s on %s stopped without converging (%s after %.0f s): it is left out of everything below.")
      :format(r.run, r.cells, r.status, r.wall))
  end
  print(("\n### Where the energy changes: strips of %.3g mm along the arcs and the free edges\n"):format(S.strip * 1e3))
  budget_table(runs, order)
  print(("\n### Layer widths across each edge (profiles fitted over d <= %.3g mm)\n"):format(S.fit_depth * 1e3))
  width_table(runs, order)
  print("\n### The strong rows' excess over the weak penalty, across the arcs\n")
  excess_table(runs, order)
  print("\n### What settles\n")
  conclusion(runs, order)
  local total = 0
  for _, r in ipairs(recs) do total = total + r.wall end
  print(("\n(solves: %.0f s in all, one assembly thread each)"):format(total))
end

-- ---- main ------------------------------------------------------------------------

if S.report ~= "" then
  local recs = {}
  for _, path in ipairs(list(S.report)) do
    local chunk = assert(loadfile(path, "t", {}))
    for _, r in ipairs(chunk()) do recs[#recs + 1] = r end
  end
  report(recs)
else
  local recs = solve_all()
  if S.record ~= "" then
    local out = { "return " }
    serialise(recs, out)
    local tmp = S.record .. ".tmp"
    local f = assert(io.open(tmp, "w"))
    f:write(table.concat(out), "\n")
    f:close()
    assert(os.rename(tmp, S.record))
  else
    report(recs)
  end
end
