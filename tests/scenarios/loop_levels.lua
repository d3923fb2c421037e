--[[
tests/scenarios/loop_levels.lua - coarse-to-fine levels on an unstructured
mesh: lcem.scene{mesh = ..., levels = L} solves on the given mesh refined
L - 1 times by exact Loop refinement; a solve with levels = k starts on the
mesh refined L - k times and prolongs each level's solution exactly (the
next level's start has the same limit surface, tests/unit/test_loop_levels.c)
into the next one.

    lcem run tests/scenarios/loop_levels.lua

Asserted: the cone of tests/scenarios/loop_cone.lua on a small disc
(R = 1 mm, h = 0.4 mm, refined twice) solved by Newton with levels = 3
reaches the energy of the direct solve on the finest mesh (levels = 1) from
the same start to 1e-10 relative (both to gtol 1e-10, where the energies
agree to far better than that), with the level table naming each level's
triangles; the radial director X / |X| is given without a guard at X = 0
(create() sees it at a quadrature point); bad levels are errors at this
file and line.
]]

local lcem = require "lcem"

local R, mu_t, a = 1e-3, 7.937, 2.0
local function fail(fmt, ...) error("loop_levels: " .. fmt:format(...), 2) end

local function disc(levels)
  return lcem.scene {
    mesh = { disc = { radius = R, h = 0.4e-3 } }, levels = levels, threads = 2,
    terms = {
      lcem.term("frozen", { mu_t = mu_t, a = a, beta = 0, n0 = function(X1, X2) return X1, X2 end }, "membrane"),
      lcem.term("laplacian", { mu_t = mu_t, ell = 0.1e-3 }, "laplacian"),
    },
  }
end
local function bump(X1, X2) return X1, X2, 0.3 * R * math.exp(-4 * (X1 ^ 2 + X2 ^ 2) / R ^ 2) end

local function solve(levels)
  local s <close> = disc(3)
  s:set_configuration(bump)
  local r = s:solve { backend = "newton", gtol = 1e-10, levels = levels, progress = false }
  if r.status ~= "converged-gradient" then fail("levels = %d: %s (%s)", levels, r.status, r.message) end
  if not (r.second_order.checked and r.second_order.minimum) then fail("levels = %d: not a minimum", levels) end
  return r, s:info()
end

local direct, info = solve(1)
local cf = solve(3)
local rel = math.abs(cf.energy.total - direct.energy.total) / math.abs(direct.energy.total)
print(("direct: %.15e J (%d iterations); levels = 3: %.15e J (final level %d iterations); relative difference %.1e")
  :format(direct.energy.total, direct.iterations, cf.energy.total, cf.iterations, rel))
if not (rel < 1e-10) then fail("levels = 3 reaches %.15e J, the direct solve %.15e J", cf.energy.total, direct.energy.total) end
if #cf.levels ~= 3 then fail("%d levels reported", #cf.levels) end
local tri = info.elements / 16
for k, lv in ipairs(cf.levels) do
  local want = tri * 4 ^ (k - 1)
  if lv.elements ~= want then fail("level %d: %s triangles, expected %d", k, lv.elements, want) end
  print(("level %d: %d triangles, %s, %d iterations"):format(k, lv.elements, lv.status, lv.iterations))
end

-- bad levels: errors at this file and line
local function expect_error(fn, pattern, what)
  local ok, msg = pcall(fn)
  if ok then fail("%s: no error", what) end
  if not tostring(msg):find("loop_levels.lua:%d+:") then fail("%s: message without file:line: %s", what, msg) end
  if not tostring(msg):find(pattern, 1, true) then fail("%s: message %q lacks %q", what, msg, pattern) end
end
expect_error(function()
  local s <close> = disc(2)
  s:solve { backend = "newton", levels = 3, progress = false }
end, "levels = 3 on an unstructured mesh needs the given mesh refined 2 times", "more levels than refinements")
expect_error(function() return disc(0) end, "'levels' = 0", "levels = 0")
expect_error(function() return disc(9) end, "'levels' = 9", "levels = 9")
print("loop_levels: levels = 3 reaches the direct solve's energy; bad levels refused")
