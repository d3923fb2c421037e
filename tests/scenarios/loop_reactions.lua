--[[
tests/scenarios/loop_reactions.lua - the reactions of an unstructured
mesh's prescribed boundaries, one entry per boundary under the name of
lcem.scene's boundary table (scene:reactions, the solve result's
reactions), imposed strongly (the rows' multipliers: the gradient at the
constrained coordinates) and weakly (the penalty's force).

    build/core/lcem run tests/scenarios/loop_reactions.lua --set out=DIR

 1. An annulus (frozen membrane + Laplacian, no load) with both circles
    stretched by s = 1.3 (above the natural stretches 1.26 along the
    director and 0.89 across it: in tension, no buckling) and the inner
    circle moved by d = (50, 25) um: the hole pulls the sheet along d, the
    outer circle holds it back.  The reactions must be exactly { outer,
    inner } (the old report summed both into one entry "left"), the inner
    of magnitude above 1e-3 mu_t |d| and along d (cosine above 0.95: the
    director makes the sheet anisotropic), the outer against it (cosine
    below -0.99), and outer + inner = 0 (an isolated sheet in
    equilibrium: the energy is invariant under translations, so the
    constrained coordinates' gradient sums to minus the free ones', which
    the solve drives to gtol) within 1e-6 of |inner|.  A uniform stretch
    of both circles would not do: each closed boundary's force is then 0
    by symmetry, whichever boundary it is attributed to.
 2. The regular lattice of the rectangle (lcem.msh.lattice, physical curves
    left/right/bottom/top) with left and right positioned at the stretch
    x1 = 1.5 X1 along the director (above its natural 1.26: in tension)
    and top/bottom free, against the structured scene of the
    same cells: on that mesh both are one discrete problem (the same box
    spline, Gauss points and, imposed weakly, penalty stiffness:
    tests/scenarios/loop_paper.lua), so each edge's reaction is the
    structured scene's (the membrane's traction integrated over the edge)
    to 1e-8 of its size, left and right present and top and bottom absent,
    imposed strongly and weakly.
 3. A mesh scene reports at most 16 prescribed boundaries apart
    (LCEM_NREACTION): a 17th (a square with 16 holes, every loop
    positioned) is refused with the boundary's name and the limit, not
    summed into another's reaction.
]]

local lcem = require "lcem"
local msh = require "lcem.msh"

local P = lcem.parameters { out = { default = ".", doc = "directory for the mesh file" } }

local failures = 0
local function check(ok, fmt, ...)
  if not ok then
    failures = failures + 1
    io.stderr:write(("loop_reactions: FAIL: " .. fmt .. "\n"):format(...))
  end
end

local mu_t, a = 1e5 / 3, 2
local function terms()
  return { lcem.term("frozen", { mu_t = mu_t, a = a, beta = 0, n0 = { 1, 0 } }, "membrane"),
           lcem.term("laplacian", { mu_t = mu_t, ell = 0.1e-3 }, "laplacian") }
end
local function keys(t)
  local k = {}
  for name in pairs(t) do k[#k + 1] = name end
  table.sort(k)
  return table.concat(k, ",")
end
local function norm(v) return math.sqrt(v[1] ^ 2 + v[2] ^ 2 + v[3] ^ 2) end
local function dot(u, v) return u[1] * v[1] + u[2] * v[2] + u[3] * v[3] end

-- 1. the annulus with its hole moved
local d, sa = { 0.05e-3, 0.025e-3, 0 }, 1.3
for _, impose in ipairs { "strong", "weak" } do
  local sc <close> = lcem.scene { mesh = { annulus = { r1 = 0.5e-3, r2 = 1e-3, h = 0.2e-3 } }, terms = terms(),
    threads = 2, impose = impose,
    boundary = { outer = { kind = "positioned", curve = function(X1, X2) return sa * X1, sa * X2, 0 end },
                 inner = { kind = "positioned", curve = function(X1, X2) return sa * X1 + d[1], sa * X2 + d[2], 0 end } } }
  sc:set_configuration(function(X1, X2) return sa * X1, sa * X2, 0 end)
  local r = sc:solve { backend = "newton", gtol = 1e-12, progress = false }
  check(r.status:find("^converged") ~= nil, "annulus, %s: %s (%s)", impose, r.status, r.message)
  for what, R in pairs { result = r.reactions, ["scene:reactions"] = sc:reactions() } do
    check(keys(R) == "inner,outer", "annulus, %s, %s: reactions of %s, not inner and outer", impose, what, keys(R))
    if R.inner and R.outer then
      local o, i = R.outer, R.inner
      local sum = { o[1] + i[1], o[2] + i[2], o[3] + i[3] }
      local ci, co = dot(i, d) / (norm(i) * norm(d)), dot(o, i) / (norm(o) * norm(i))
      print(("annulus, %s, %s: outer (%.6e, %.6e, %.1e) N, inner (%.6e, %.6e, %.1e) N, |sum| / |inner| = %.1e, "
        .. "cos(inner, d) = %.4f, cos(outer, inner) = %.4f"):format(impose, what, o[1], o[2], o[3], i[1], i[2], i[3],
        norm(sum) / norm(i), ci, co))
      check(norm(i) > 1e-3 * mu_t * d[1], "annulus, %s: the inner boundary's force %.3e N is no force", impose, norm(i))
      check(ci > 0.95 and co < -0.99, "annulus, %s: inner not along d (cos %.4f) or outer not against it (cos %.4f)",
        impose, ci, co)
      check(norm(sum) < 1e-6 * norm(i), "annulus, %s: outer + inner = %.3e N, not 0 (|inner| %.3e N)", impose,
        norm(sum), norm(i))
    end
  end
end

-- 2. the rectangle: the Loop regular lattice against the structured scene
local l1, l2, nx, ny, s = 4e-3, 2e-3, 8, 4, 1.5
local file = ("%s/loop_reactions_%dx%d.msh"):format(P.out, nx, ny)
msh.write(file, msh.lattice { size = { l1, l2 }, cells = { nx, ny } })
for _, impose in ipairs { "strong", "weak" } do
  local st <close> = lcem.scene { size = { l1, l2 }, cells = { nx, ny }, terms = terms(), threads = 2, impose = impose,
    boundary = { left = { kind = "positioned", curve = function(_, X1, X2) return s * X1, X2, 0 end },
                 right = { kind = "positioned", curve = function(_, X1, X2) return s * X1, X2, 0 end } } }
  local lp <close> = lcem.scene { mesh = file, terms = terms(), threads = 2, impose = impose,
    boundary = { left = { kind = "positioned", curve = function(X1, X2) return s * X1, X2, 0 end },
                 right = { kind = "positioned", curve = function(X1, X2) return s * X1, X2, 0 end } } }
  local function run(sc)
    sc:set_configuration(function(X1, X2) return s * X1, X2, 0 end)
    local r = sc:solve { backend = "newton", gtol = 1e-12, progress = false }
    check(r.status:find("^converged") ~= nil, "rectangle, %s: %s (%s)", impose, r.status, r.message)
    return r.reactions
  end
  local RS, RL = run(st), run(lp)
  check(keys(RL) == "left,right" and keys(RS) == "left,right", "rectangle, %s: reactions of %s (Loop), %s (structured)",
    impose, keys(RL), keys(RS))
  for _, e in ipairs { "left", "right" } do
    if RS[e] and RL[e] then
      local dv = { RL[e][1] - RS[e][1], RL[e][2] - RS[e][2], RL[e][3] - RS[e][3] }
      print(("rectangle, %s, %s: Loop (%.9e, %.3e, %.1e) N, structured (%.9e, %.3e, %.1e) N, relative difference %.1e")
        :format(impose, e, RL[e][1], RL[e][2], RL[e][3], RS[e][1], RS[e][2], RS[e][3], norm(dv) / norm(RS[e])))
      check(norm(RS[e]) > 0 and norm(dv) < 1e-8 * norm(RS[e]), "rectangle, %s, %s: Loop reaction off the structured "
        .. "one by %.3e N (|R| = %.3e N)", impose, e, norm(dv), norm(RS[e]))
    end
  end
  if RL.left then check(RL.left[1] < 0 and RL.right[1] > 0, "rectangle, %s: the edges do not pull the sheet apart", impose) end
end

-- 3. the limit of prescribed boundaries
do
  local holes, bnd = {}, { outer = { kind = "positioned", curve = function(X1, X2) return X1, X2, 0 end } }
  for i = 0, 3 do
    for j = 0, 3 do
      local x, y = 1e-3 + 2e-3 * i, 1e-3 + 2e-3 * j
      holes[#holes + 1] = { { x - 0.3e-3, y - 0.3e-3 }, { x + 0.3e-3, y - 0.3e-3 }, { x, y + 0.3e-3 } }
      bnd["hole" .. #holes] = bnd.outer
    end
  end
  local ok, msg = pcall(function()
    return lcem.scene { terms = terms(), boundary = bnd,
      mesh = { polygon = { outer = { { 0, 0 }, { 8e-3, 0 }, { 8e-3, 8e-3 }, { 0, 8e-3 } }, holes = holes, h = 0.5e-3 } } }
  end)
  print(("17 prescribed boundaries: %s"):format(ok and "accepted" or msg))
  check(not ok and msg:find("at most 16 boundaries", 1, true) ~= nil and msg:find("loop_reactions.lua", 1, true) ~= nil,
    "17 prescribed boundaries: %s", ok and "accepted" or msg)
end

if failures > 0 then error(("loop_reactions: %d check(s) failed"):format(failures)) end
print("loop_reactions: all checks passed")
