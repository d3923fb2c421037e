--[[
share/lcem/geometry.lua - boundary-curve helpers for lcem scenarios.

    local geo = require "lcem.geometry"
    boundary = {
      left  = geo.arc { length = 4e-3, angle = math.rad(80), bulge = "down" },
      right = geo.arc { length = 4e-3, angle = math.rad(80), bulge = "up", kind = "clamped" },
      bottom = geo.line { from = {0, 0, 0}, to = {10e-3, 0, 0} },
      top = geo.fixed { kind = "positioned" },
    }

Each helper returns a boundary descriptor for lcem.scene:
  { kind = "positioned" | "clamped", curve = function(s, X1, X2) return x, y, z end,
    length = edge length the curve is parametrised for (arc, line), name = "arc" | ...,
    where = "file:line" of the helper call (for error messages) }
s is the reference arc length along the edge (X2 on the left/right edges, X1 on
the bottom/top edges).  lcem.scene checks `length` against the edge's reference
length (relative 1e-12).  Clamped edges get the reference slope (the unit
inward direction across the edge).  Lengths in m, angles in rad.
]]

local M = {}

M.free = "free"

-- "file:line" of the code that called the helper (level 2 from the helper).
local function where()
  local info = debug.getinfo(3, "Sl")
  if not info then return "?" end
  return info.short_src .. ":" .. (info.currentline or 0)
end

local function describe(v)
  if type(v) == "string" then return "'" .. v .. "'" end
  if type(v) == "number" or type(v) == "boolean" or v == nil then return tostring(v) end
  return "a " .. type(v)
end

-- Strict argument table: only `keys`; raises at the helper's caller.
local function check(helper, t, keys)
  if t == nil then t = {} end
  if type(t) ~= "table" then
    error(("geo.%s: expects a table { ... }, got %s"):format(helper, describe(t)), 3)
  end
  for k, v in pairs(t) do
    if type(k) ~= "string" or not keys[k] then
      local known = {}
      for name in pairs(keys) do known[#known + 1] = name end
      table.sort(known)
      error(("geo.%s: unknown key %s (= %s); known keys: %s")
        :format(helper, type(k) == "string" and "'" .. k .. "'" or describe(k), describe(v),
                table.concat(known, ", ")), 3)
    end
  end
  return t
end

local function number_arg(helper, t, key, lo, hi, lo_open, hi_open)
  local v = t[key]
  if type(v) ~= "number" then
    error(("geo.%s: '%s' must be a number, got %s"):format(helper, key, describe(v)), 3)
  end
  if v ~= v or v == math.huge or v == -math.huge then
    error(("geo.%s: '%s' = %s is not a finite number"):format(helper, key, tostring(v)), 3)
  end
  if (lo_open and not (v > lo)) or (not lo_open and not (v >= lo))
     or (hi_open and not (v < hi)) or (not hi_open and not (v <= hi)) then
    error(("geo.%s: '%s' = %.17g is out of range %s%.17g, %.17g%s")
      :format(helper, key, v, lo_open and "(" or "[", lo, hi, hi_open and ")" or "]"), 3)
  end
  return v
end

local function kind_arg(helper, t)
  local k = t.kind
  if k == nil then return "positioned" end
  if k ~= "positioned" and k ~= "clamped" then
    error(("geo.%s: 'kind' = %s is not one of 'positioned', 'clamped'"):format(helper, describe(k)), 3)
  end
  return k
end

local function vec3_arg(helper, t, key)
  local v = t[key]
  if type(v) ~= "table" or #v ~= 3 then
    error(("geo.%s: '%s' must be a point {x, y, z} (m), got %s"):format(helper, key, describe(v)), 3)
  end
  for i = 1, 3 do
    local c = v[i]
    if type(c) ~= "number" or c ~= c or c == math.huge or c == -math.huge then
      error(("geo.%s: '%s'[%d] must be a finite number, got %s"):format(helper, key, i, describe(c)), 3)
    end
  end
  for k in pairs(v) do
    if math.type(k) ~= "integer" or k < 1 or k > 3 then
      error(("geo.%s: '%s' must be a point {x, y, z} with exactly three entries"):format(helper, key), 3)
    end
  end
  return { v[1], v[2], v[3] }
end

--- A circular arc for the left or right edge (x = X1 fixed): the arc lies in
--- the plane x = X1, centred at X2 = length/2, radius R = length/angle; the
--- point at arc length s is at angle phi = (s - length/2)/R with
---   y = length/2 + R sin(phi),  z = +-R (cos(phi) - cos(angle/2))   (+ for "up"),
--- so both end points stay at z = 0 (they move inward along y).
--- angle = 0 is the straight reference edge.
function M.arc(t)
  local at = where()
  t = check("arc", t, { length = true, angle = true, bulge = true, kind = true })
  local length = number_arg("arc", t, "length", 0, math.huge, true, true)
  local angle = number_arg("arc", t, "angle", 0, 2 * math.pi, false, true)
  if t.bulge ~= "up" and t.bulge ~= "down" then
    error(("geo.arc: 'bulge' = %s is not one of 'up', 'down'"):format(describe(t.bulge)), 2)
  end
  local kind = kind_arg("arc", t)
  local sign = t.bulge == "up" and 1 or -1
  local half = 0.5 * length
  local curve
  if angle == 0 then
    curve = function(s, X1, X2)
      if X2 ~= s then
        error(("geo.arc (given at %s) is for the left and right edges (s runs with X2)"):format(at), 0)
      end
      return X1, s, 0.0
    end
  else
    local R = length / angle
    local a2 = 0.5 * angle
    curve = function(s, X1, X2)
      if X2 ~= s then
        error(("geo.arc (given at %s) is for the left and right edges (s runs with X2)"):format(at), 0)
      end
      local phi = (s - half) / R
      -- cos(phi) - cos(a2) as a product: the difference cancels for small
      -- angles (R large, z ~ angle), and a continuation in the angle from 0
      -- differentiates z there
      local dc = 2 * math.sin(0.5 * (a2 + phi)) * math.sin(0.5 * (a2 - phi))
      return X1, half + R * math.sin(phi), sign * R * dc
    end
  end
  return { kind = kind, curve = curve, length = length, name = "arc", where = at }
end

--- A straight edge from `from` to `to` (points in m), parametrised by arc
--- length: x(s) = from + s (to - from)/|to - from|.  |to - from| must equal
--- the edge's reference length (checked by lcem.scene).
function M.line(t)
  local at = where()
  t = check("line", t, { from = true, to = true, kind = true })
  local a, b = vec3_arg("line", t, "from"), vec3_arg("line", t, "to")
  local kind = kind_arg("line", t)
  local d = { b[1] - a[1], b[2] - a[2], b[3] - a[3] }
  local len = math.sqrt(d[1] * d[1] + d[2] * d[2] + d[3] * d[3])
  if not (len > 0) then
    error("geo.line: 'from' and 'to' are the same point; an edge needs a length", 2)
  end
  local curve = function(s)
    local u = s / len
    return a[1] + u * d[1], a[2] + u * d[2], a[3] + u * d[3]
  end
  return { kind = kind, curve = curve, length = len, name = "line", where = at }
end

--- The reference edge itself: x = (X1, X2, 0).
function M.fixed(t)
  local at = where()
  t = check("fixed", t, { kind = true })
  local kind = kind_arg("fixed", t)
  local curve = function(_, X1, X2) return X1, X2, 0.0 end
  return { kind = kind, curve = curve, name = "fixed", where = at }
end

return M
