--[[
share/lcem/msh.lua - planar triangle meshes built in Lua, written as gmsh
MSH 4.1 ASCII files with physical groups, so that a script can give
lcem.scene{ mesh = file } a mesh of its own (tests, studies) without gmsh.

    local msh = require "lcem.msh"
    local m = msh.lattice { size = { l1, l2 }, cells = { nx, ny }, flips = 8, jitter = 0.1 }
    msh.write("rect.msh", m)
    lcem.scene { mesh = "rect.msh", boundary = { left = ..., right = ... }, ... }

msh.lattice: the rectangle [0, l1] x [0, l2] as the three-direction lattice
of the structured mesh (every cell split along its (1, 1) diagonal), with
physical curves "left" (tag 1), "right" (2), "bottom" (3), "top" (4) and the
physical surface "sheet" (5).  flips = k flips the diagonal of every cell
(i, j) with i % k == k // 2 and j % (3k/4) == k // 2 away from the boundary
(two vertices of valence 5 and two of valence 7 each: extraordinary
vertices, none on the boundary); jitter = f moves the vertices at least two
cells from the boundary by up to f cells (a deterministic pattern), which
keeps the outline and the boundary's regular ghost layer.

msh.write(path, m): m = { vertices = {{x, y}, ...}, triangles = {{a, b, c}, ...}
(1-based, counter-clockwise), curves = {{tag = t, phys = {p, ...}, edges =
{{a, b}, ...}}, ...}, groups = {{dim = d, tag = p, name = "..."}, ...},
surface_phys = {p, ...} }.
]]

local M = {}

local function where()
  local info = debug.getinfo(3, "Sl")
  return info and ("%s:%d"):format(info.short_src, info.currentline) or "?"
end

local function count(t) return t and #t or 0 end

function M.write(path, m)
  if type(path) ~= "string" then error(("lcem.msh.write (%s): path must be a string"):format(where()), 2) end
  local f, msg = io.open(path, "w")
  if not f then error(("lcem.msh.write (%s): cannot write %s: %s"):format(where(), path, msg), 2) end
  local groups, curves, sphys = m.groups or {}, m.curves or {}, m.surface_phys or {}
  f:write("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n", #groups, "\n")
  for _, g in ipairs(groups) do f:write(("%d %d \"%s\"\n"):format(g.dim, g.tag, g.name)) end
  f:write("$EndPhysicalNames\n$Entities\n0 ", #curves, " 1 0\n")
  for _, c in ipairs(curves) do
    f:write(("%d 0 0 0 1 1 0 %d%s 0\n"):format(c.tag, count(c.phys), count(c.phys) > 0 and " " .. table.concat(c.phys, " ") or ""))
  end
  f:write(("1 0 0 0 1 1 0 %d%s 0\n"):format(#sphys, #sphys > 0 and " " .. table.concat(sphys, " ") or ""))
  local nv = #m.vertices
  f:write("$EndEntities\n$Nodes\n1 ", nv, " 1 ", nv, "\n2 1 0 ", nv, "\n")
  for i = 1, nv do f:write(i, "\n") end
  for _, v in ipairs(m.vertices) do f:write(("%.17g %.17g 0\n"):format(v[1], v[2])) end
  local nel = #m.triangles
  for _, c in ipairs(curves) do nel = nel + #c.edges end
  f:write("$EndNodes\n$Elements\n", #curves + 1, " ", nel, " 1 ", nel, "\n")
  local t = 0
  for _, c in ipairs(curves) do
    f:write(("1 %d 1 %d\n"):format(c.tag, #c.edges))
    for _, e in ipairs(c.edges) do
      t = t + 1
      f:write(("%d %d %d\n"):format(t, e[1], e[2]))
    end
  end
  f:write(("2 1 2 %d\n"):format(#m.triangles))
  for _, tr in ipairs(m.triangles) do
    t = t + 1
    f:write(("%d %d %d %d\n"):format(t, tr[1], tr[2], tr[3]))
  end
  f:write("$EndElements\n")
  f:close()
end

function M.lattice(t)
  local at = where()
  local l1, l2 = t.size and t.size[1], t.size and t.size[2]
  local nx, ny = t.cells and t.cells[1], t.cells and t.cells[2]
  if not (type(l1) == "number" and l1 > 0 and type(l2) == "number" and l2 > 0) then
    error(("lcem.msh.lattice (%s): size must be {l1, l2} > 0"):format(at), 2)
  end
  if not (math.type(nx) == "integer" and nx >= 2 and math.type(ny) == "integer" and ny >= 2) then
    error(("lcem.msh.lattice (%s): cells must be integers {nx, ny} >= 2"):format(at), 2)
  end
  local k, jit = t.flips, t.jitter or 0
  if k ~= nil and not (math.type(k) == "integer" and k >= 4) then
    error(("lcem.msh.lattice (%s): flips must be an integer >= 4"):format(at), 2)
  end
  local verts, tris = {}, {}
  local function id(i, j) return j * (nx + 1) + i + 1 end
  for j = 0, ny do
    for i = 0, nx do
      local x, y = i * l1 / nx, j * l2 / ny
      if i >= 2 and i <= nx - 2 and j >= 2 and j <= ny - 2 then
        x = x + jit * l1 / nx * math.sin(12.9898 * i + 78.233 * j)
        y = y + jit * l2 / ny * math.sin(39.3468 * i + 11.135 * j)
      end
      verts[#verts + 1] = { x, y }
    end
  end
  local kj = k and math.max(3, (3 * k) // 4)
  for j = 0, ny - 1 do
    for i = 0, nx - 1 do
      local a, b, c, d = id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)
      if k and i >= 1 and i <= nx - 2 and j >= 1 and j <= ny - 2 and i % k == k // 2 and j % kj == kj // 2 then
        tris[#tris + 1] = { a, b, d }
        tris[#tris + 1] = { b, c, d }
      else
        tris[#tris + 1] = { a, b, c }
        tris[#tris + 1] = { a, c, d }
      end
    end
  end
  local L, R, B, T = {}, {}, {}, {}
  for j = 0, ny - 1 do
    L[#L + 1] = { id(0, j + 1), id(0, j) }
    R[#R + 1] = { id(nx, j), id(nx, j + 1) }
  end
  for i = 0, nx - 1 do
    B[#B + 1] = { id(i, 0), id(i + 1, 0) }
    T[#T + 1] = { id(i + 1, ny), id(i, ny) }
  end
  return {
    vertices = verts, triangles = tris,
    curves = { { tag = 1, phys = { 1 }, edges = L }, { tag = 2, phys = { 2 }, edges = R },
               { tag = 3, phys = { 3 }, edges = B }, { tag = 4, phys = { 4 }, edges = T } },
    groups = { { dim = 1, tag = 1, name = "left" }, { dim = 1, tag = 2, name = "right" },
               { dim = 1, tag = 3, name = "bottom" }, { dim = 1, tag = 4, name = "top" },
               { dim = 2, tag = 5, name = "sheet" } },
    surface_phys = { 5 },
    id = id,
  }
end

return M
