--[[
share/lcem/figures.lua - PNG figures of lcem results with gnuplot (the paper's
figures 8-15).

    local fig = require "lcem.figures"
    scene:write { csv = "out/du.csv", vtu = "out/du.vtu" }
    fig.shape    { csv = "out/du.csv", png = "out/du_shape.png", title = "Down-Up" }     -- fig. 8
    fig.isolines { csv = "out/du.csv", png = "out/du_z.png" }                           -- figs. 9, 12
    fig.history  { csv = "out/du_history.csv", png = "out/du_history.png",
                   terms = { "unconstrained", "laplacian" } }                           -- figs. 10, 13
    fig.density  { csv = "out/du.csv", field = "energy_density.unconstrained",
                   png = "out/du_membrane.png" }                                        -- figs. 11, 14
    fig.director { csv = "out/du.csv", field = "unconstrained.director_ref",
                   png = "out/du_director.png", every = 8 }                             -- fig. 15
    fig.branch   { csv = "out/branch.csv", png = "out/branch.png", y = "energy" }      -- bifurcation diagram

Inputs: the grid CSV written by scene:write{csv = ...} (X1,X2,x,y,z,<fields>, each
with its unit in brackets in the header, e.g. z[m]; columns are named without it; a
blank line after each lattice row; see docs/outputs.md), or for `history` the
CSV written by scene:solve{history = ...} (stage,iteration,evaluations,wall_s,
energy_J,<label>_J...,gnorm,step_m), or for `branch` the CSV written by
scene:continuation{csv = ...} (k,kind,<parameter>,...,index,...,branch).  Lengths are plotted in mm, energies in
1e-6 N m, densities in the field's own units.

Each function checks every key of its table (unknown keys, wrong types and
out-of-range values are errors at the caller's file:line), writes a gnuplot
script (the template share/lcem/plots/<name>.gp after a generated preamble of
variables), runs gnuplot on it (terminal pngcairo if this gnuplot has it, else
png), checks gnuplot's exit status and that the PNG exists and is not empty,
and returns the PNG's path.  gnuplot runs through lcem.spawn (no shell;
the script goes to its standard input, so no script file is left anywhere)
and writes the PNG to lcem.output's temporary next to it, which is renamed
when complete: a failed or killed run leaves no partial picture.  The
gnuplot program is $LCEM_GNUPLOT if set, else `gnuplot` on the PATH.
Missing output directories are created.

Common keys: csv (input, required), png (output, required), title (string),
size = {width, height} (pixels).
]]

local lcem = require "lcem"

local M = {}

-- ---- where things are ---------------------------------------------------------

local function module_dir()
  local path = package.searchpath("lcem.figures", package.path)
  if not path then
    local src = debug.getinfo(1, "S").source
    if src:sub(1, 1) == "@" then path = src:sub(2) end
  end
  if not path then return "." end
  return path:match("^(.*)/[^/]*$") or "."
end

local PLOTS = module_dir() .. "/plots"

-- ---- errors --------------------------------------------------------------------

-- "file:line" of the script line that called a figures function (level 3
-- from here: 1 = caller(), 2 = the figures function, 3 = the script).
local function caller()
  local info = debug.getinfo(3, "Sl")
  if not info then return "?" end
  return info.short_src .. ":" .. (info.currentline or 0)
end

local function describe(v)
  if type(v) == "string" then return "'" .. v .. "'" end
  if type(v) == "number" or type(v) == "boolean" or v == nil then return tostring(v) end
  return "a " .. type(v)
end

local function fail(at, fname, fmt, ...)
  error(("%s: figures.%s: " .. fmt):format(at, fname, ...), 0)
end

-- Strict argument table.  schema[key] = { kind, required = bool, min, max }
-- with kind one of "string", "number", "integer", "boolean", "size",
-- "angles", "strings", "range".
local function check_args(at, fname, t, schema)
  if type(t) ~= "table" then
    fail(at, fname, "expects a table { csv = ..., png = ..., ... }, got %s", describe(t))
  end
  local known = {}
  for k in pairs(schema) do known[#known + 1] = k end
  table.sort(known)
  for k, v in pairs(t) do
    if type(k) ~= "string" or not schema[k] then
      fail(at, fname, "unknown key %s (= %s); known keys: %s",
           type(k) == "string" and "'" .. k .. "'" or describe(k), describe(v), table.concat(known, ", "))
    end
  end
  for _, k in ipairs(known) do
    local s, v = schema[k], t[k]
    if v == nil then
      if s.required then fail(at, fname, "'%s' is missing", k) end
    elseif s[1] == "string" then
      if type(v) ~= "string" then fail(at, fname, "'%s' must be a string, got %s", k, describe(v)) end
      if v == "" and s.nonempty then fail(at, fname, "'%s' is empty", k) end
      if s.path and v:find("[\n\r%z]") then fail(at, fname, "'%s' = %s contains a newline or NUL", k, describe(v)) end
    elseif s[1] == "boolean" then
      if type(v) ~= "boolean" then fail(at, fname, "'%s' must be true or false, got %s", k, describe(v)) end
    elseif s[1] == "number" or s[1] == "integer" then
      if type(v) ~= "number" then fail(at, fname, "'%s' must be a number, got %s", k, describe(v)) end
      if s[1] == "integer" and math.type(v) ~= "integer" and v ~= math.floor(v) then
        fail(at, fname, "'%s' must be an integer, got %s", k, describe(v))
      end
      if v ~= v or v == math.huge or v == -math.huge then
        fail(at, fname, "'%s' = %s is not a finite number", k, tostring(v))
      end
      if (s.min and v < s.min) or (s.max and v > s.max) then
        fail(at, fname, "'%s' = %s is out of range [%s, %s]", k, tostring(v), tostring(s.min or "-inf"),
             tostring(s.max or "inf"))
      end
    elseif s[1] == "size" or s[1] == "angles" or s[1] == "range" then
      local what = ({ size = "{width, height} in pixels", angles = "{rot_x, rot_z} in degrees",
                      range = "{min, max}" })[s[1]]
      if type(v) ~= "table" or #v ~= 2 or type(v[1]) ~= "number" or type(v[2]) ~= "number" then
        fail(at, fname, "'%s' must be %s, got %s", k, what, describe(v))
      end
      for kk in pairs(v) do
        if kk ~= 1 and kk ~= 2 then fail(at, fname, "'%s' must be %s with exactly two entries", k, what) end
      end
      for i = 1, 2 do
        local c = v[i]
        if c ~= c or c == math.huge or c == -math.huge then
          fail(at, fname, "'%s'[%d] = %s is not a finite number", k, i, tostring(c))
        end
      end
      if s[1] == "size" and (v[1] < 100 or v[2] < 100 or v[1] > 10000 or v[2] > 10000
                             or v[1] ~= math.floor(v[1]) or v[2] ~= math.floor(v[2])) then
        fail(at, fname, "'%s' = {%s, %s}: width and height must be integers in [100, 10000]", k,
             tostring(v[1]), tostring(v[2]))
      end
      if s[1] == "angles" and (v[1] < 0 or v[1] > 180 or v[2] < 0 or v[2] > 360) then
        fail(at, fname, "'%s' = {%s, %s}: rot_x must be in [0, 180] and rot_z in [0, 360]", k,
             tostring(v[1]), tostring(v[2]))
      end
      if s[1] == "range" and not (v[1] < v[2]) then
        fail(at, fname, "'%s' = {%s, %s}: min must be < max", k, tostring(v[1]), tostring(v[2]))
      end
    elseif s[1] == "strings" then
      if type(v) ~= "table" or #v < 1 then
        fail(at, fname, "'%s' must be a non-empty list of strings, got %s", k, describe(v))
      end
      for kk, c in pairs(v) do
        if math.type(kk) ~= "integer" or kk < 1 or kk > #v then
          fail(at, fname, "'%s' must be a list { \"a\", \"b\", ... }; it has the key %s", k, describe(kk))
        end
        if type(c) ~= "string" or c == "" then
          fail(at, fname, "'%s'[%d] must be a non-empty string, got %s", k, kk, describe(c))
        end
      end
    end
  end
  return t
end

-- ---- reading the CSV files -----------------------------------------------------

-- The comma-separated fields of line (the first `max` of them if given).
local function split(line, max)
  local out, pos, n = {}, 1, 0
  max = max or math.huge
  while n < max do
    local c = line:find(",", pos, true)
    n = n + 1
    if not c then
      out[n] = line:sub(pos)
      return out
    end
    out[n] = line:sub(pos, c - 1)
    pos = c + 1
  end
  return out
end

-- io.open's message without the leading "<path>: ".
local function reason(msg, path)
  msg = tostring(msg)
  if msg:sub(1, #path + 2) == path .. ": " then return msg:sub(#path + 3) end
  return msg
end

local function is_finite(v) return v ~= nil and v == v and v ~= math.huge and v ~= -math.huge end

-- Scan a grid CSV of scene:write: the header, the grid size (nu points per
-- row, nv rows), the lattice spacing, and min/max of the finite values of
-- the columns in `want` (names).
local function scan_grid(at, fname, path, want)
  local f, msg = io.open(path, "r")
  if not f then fail(at, fname, "cannot read CSV '%s': %s", path, reason(msg, path)) end
  local header = f:read("l")
  -- the columns by field name: a header entry is the name and its unit in
  -- brackets ("z[m]", "energy_density.membrane[J/m^2]"; none if dimensionless)
  local names, col = {}, {}
  for i, n in ipairs(header and split(header) or {}) do
    names[i] = n:gsub("%[[^%]]*%]$", "")
    col[names[i]] = i
  end
  if table.concat(names, ",", 1, math.min(#names, 5)) ~= "X1,X2,x,y,z" then
    f:close()
    fail(at, fname, "'%s' is not a grid CSV written by scene:write{csv = ...} (its header must start with "
         .. "X1[m],X2[m],x[m],y[m],z[m])", path)
  end
  local idx, maxcol = {}, 2
  for _, n in ipairs(want) do
    if not col[n] then
      f:close()
      if col[n .. "_1"] then
        fail(at, fname, "'%s' in '%s' is a vector field; give one component (%s_1, %s_2, ...)", n, path, n, n)
      end
      local list = table.concat(names, ", ", 6)
      fail(at, fname, "'%s' has no column '%s'; its columns after X1,X2,x,y,z: %s", path, n,
           list ~= "" and list or "none")
    end
    idx[#idx + 1] = col[n]
    if col[n] > maxcol then maxcol = col[n] end
  end
  local lo, hi = {}, {}
  local nu, nv, inrow, rows = nil, 0, 0, 0
  local X1a, X1b, X2a, X2b
  for line in f:lines() do
    if line == "" then
      if inrow > 0 then
        if nu == nil then nu = inrow end
        if inrow ~= nu then
          f:close()
          fail(at, fname, "'%s' is not a grid: lattice row %d has %d points, the first has %d", path, nv + 1, inrow, nu)
        end
        nv = nv + 1
        inrow = 0
      end
    else
      rows = rows + 1
      inrow = inrow + 1
      local v = split(line, maxcol)
      if #v < maxcol then
        f:close()
        fail(at, fname, "'%s' line %d has %d columns, the header %d", path, rows + nv + 1, #v, #names)
      end
      if rows == 1 then X1a, X2a = tonumber(v[1]), tonumber(v[2]) end
      if rows == 2 then X1b = tonumber(v[1]) end
      if nu and inrow == 1 and nv == 1 then X2b = tonumber(v[2]) end
      for k, c in ipairs(idx) do
        local x = tonumber(v[c])
        if is_finite(x) then
          if lo[k] == nil or x < lo[k] then lo[k] = x end
          if hi[k] == nil or x > hi[k] then hi[k] = x end
        end
      end
    end
  end
  f:close()
  if inrow > 0 then fail(at, fname, "'%s' does not end with a blank line after its last lattice row", path) end
  if nu and nv == 1 then
    fail(at, fname, "'%s' is one row of %d points, the CSV of a scene on an unstructured mesh: the figures draw a "
         .. "rectangle's lattice grid and are not available on unstructured meshes yet (scene:write's VTU is)", path, nu)
  end
  if not nu or nu < 2 or nv < 2 then
    fail(at, fname, "'%s' is not a grid of at least 2 x 2 points (found %s x %d)", path, tostring(nu), nv)
  end
  local g = { nu = nu, nv = nv, col = col, names = names, min = {}, max = {},
              h1 = (X1b or 0) - (X1a or 0), h2 = (X2b or 0) - (X2a or 0) }
  for k, n in ipairs(want) do g.min[n], g.max[n] = lo[k], hi[k] end
  return g
end

-- ---- running gnuplot -------------------------------------------------------------

local function gp_string(s) return "'" .. tostring(s):gsub("[\n\r]", " "):gsub("'", "''") .. "'" end
local function gp_number(x) return ("%.17g"):format(x) end

local function gnuplot_program() return os.getenv("LCEM_GNUPLOT") or "gnuplot" end

local terminal_cache = {}

local function not_found(at, fname, prog)
  if prog == "gnuplot" then fail(at, fname, "gnuplot not found: apt-get install gnuplot-nox") end
  fail(at, fname, "gnuplot not found (LCEM_GNUPLOT = '%s'): apt-get install gnuplot-nox", prog)
end

-- gnuplot is run by lcem.spawn: an argument vector, no shell, the script on
-- its standard input (no script file anywhere), its messages captured.
local function terminal(at, fname)
  local prog = gnuplot_program()
  if terminal_cache[prog] then return terminal_cache[prog] end
  local r = lcem.spawn { argv = { prog, "-e", "set terminal pngcairo" }, stdout = true, stderr = true }
  if not r then not_found(at, fname, prog) end
  terminal_cache[prog] = r.ok and "pngcairo" or "png"
  return terminal_cache[prog]
end

local function read_all(path)
  local f = io.open(path, "rb")
  if not f then return nil end
  local s = f:read("a")
  f:close()
  return s
end

local function file_size(path)
  local f = io.open(path, "rb")
  if not f then return nil end
  local n = f:seek("end")
  f:close()
  return n
end

-- Run template `name` with the preamble lines; output to png, atomically:
-- gnuplot writes lcem.output's temporary next to the PNG, which appears
-- complete or not at all (the output rules of docs/outputs.md).
local function run(at, fname, name, png, size, preamble)
  local term = terminal(at, fname)
  local template_path = PLOTS .. "/" .. name .. ".gp"
  local template = read_all(template_path)
  if not template then fail(at, fname, "plot template '%s' not found", template_path) end
  local ok, out = pcall(lcem.output, png, "PNG figure")
  if not ok then fail(at, fname, "%s", tostring(out):gsub("^[^:]*:%d+: ", "")) end
  local tmp_png = out:temporary()
  local lines = {
    "# generated by lcem.figures." .. fname .. " from " .. template_path,
    term == "pngcairo" and ("set terminal pngcairo size %d,%d enhanced font ',11'"):format(size[1], size[2])
      or ("set terminal png size %d,%d enhanced"):format(size[1], size[2]),
    "set output " .. gp_string(tmp_png),
    "set datafile separator comma",
  }
  for _, l in ipairs(preamble) do lines[#lines + 1] = l end
  lines[#lines + 1] = "# ---- template " .. name .. ".gp ----"
  lines[#lines + 1] = template
  lines[#lines + 1] = "set output"
  local r, why = lcem.spawn { argv = { gnuplot_program() }, input = table.concat(lines, "\n") .. "\n",
                              stdout = true, stderr = true }
  if not r then
    out:abort()
    not_found(at, fname, gnuplot_program())
  end
  local errtext = ((r.stderr or "") .. (r.stdout or "")):gsub("%s+$", "")
  if not r.ok then
    out:abort()
    fail(at, fname, "gnuplot failed (%s) making '%s' with %s%s",
         r.code and ("exit " .. r.code) or tostring(r.signal), png, template_path,
         errtext ~= "" and (":\n" .. errtext) or "")
  end
  local n = file_size(tmp_png)
  if not n or n == 0 then
    out:abort()
    fail(at, fname, "gnuplot made no picture for '%s'%s", png, errtext ~= "" and (":\n" .. errtext) or "")
  end
  local cok, cmsg = pcall(out.close, out)
  if not cok then fail(at, fname, "cannot write PNG '%s': %s", png, tostring(cmsg)) end
  return png
end

-- ---- shared bits -------------------------------------------------------------------

local COMMON = {
  csv = { "string", required = true, nonempty = true, path = true },
  png = { "string", required = true, nonempty = true, path = true },
  title = { "string" },
  size = { "size" },
}

local function schema(extra)
  local s = {}
  for k, v in pairs(COMMON) do s[k] = v end
  for k, v in pairs(extra) do s[k] = v end
  return s
end

-- Largest stride d <= want dividing both n1 and n2 (so that a subsampled
-- grid keeps its last row and column); else `want`.
local function stride(n1, n2, want)
  if want <= 1 then return 1 end
  for d = want, 2, -1 do
    if n1 % d == 0 and n2 % d == 0 then return d end
  end
  return want
end

local function symmetric(lo, hi)
  local m = math.max(math.abs(lo or 0), math.abs(hi or 0))
  if m == 0 then m = 1 end
  return -m, m
end

-- A round step (1, 2 or 5 times a power of ten) near x > 0.
local function nice_step(x)
  if not (x > 0) then return 1 end
  local p = 10 ^ math.floor(math.log(x, 10))
  local m = x / p
  return (m < 1.5 and 1 or m < 3.5 and 2 or m < 7.5 and 5 or 10) * p
end

local function title_lines(t) return { "title_text = " .. gp_string(t or "") } end

-- ---- fig. 8: the deformed shape ------------------------------------------------------

--- figures.shape{ csv, png, title, size = {1100, 650}, view = {60, 30} (rot_x, rot_z in degrees),
---                every = auto (grid stride; about 200 quads along X1) }
--- A 3-D view of the deformed surface (x, y, z in mm, to scale), coloured by z.
function M.shape(t)
  local at = caller()
  t = check_args(at, "shape", t, schema { view = { "angles" }, every = { "integer", min = 1, max = 10000 } })
  local g = scan_grid(at, "shape", t.csv, { "x", "y", "z" })
  local ev = t.every or stride(g.nu - 1, g.nv - 1, math.max(1, (g.nu - 1) // 200))
  local zlo, zhi = symmetric(g.min.z and g.min.z * 1e3, g.max.z and g.max.z * 1e3)
  local view = t.view or { 60, 30 }
  local pre = title_lines(t.title)
  pre[#pre + 1] = "datafile = " .. gp_string(t.csv)
  pre[#pre + 1] = ("cx = %d; cy = %d; cz = %d"):format(g.col.x, g.col.y, g.col.z)
  pre[#pre + 1] = ("ev = %d"):format(ev)
  pre[#pre + 1] = ("zlo = %s; zhi = %s"):format(gp_number(zlo), gp_number(zhi))
  local zspan = ((g.max.z or 0) - (g.min.z or 0)) * 1e3
  pre[#pre + 1] = ("zstep = %s"):format(gp_number(nice_step(zspan > 0 and zspan / 2 or 1)))
  pre[#pre + 1] = ("rot_x = %s; rot_z = %s"):format(gp_number(view[1]), gp_number(view[2]))
  return run(at, "shape", "shape", t.png, t.size or { 1100, 650 }, pre)
end

-- ---- figs. 9, 12: isolines of the out-of-plane displacement --------------------------

--- figures.isolines{ csv, png, title, size = {1100, 560}, field = "z", levels = 15,
---                   background = true (colour map under the lines),
---                   every = auto (grid stride; at most about 400 points along X1) }
--- Contours of a scalar column (default z, the out-of-plane displacement, in mm;
--- other fields in their own units) over the reference rectangle (X1, X2 in mm):
--- `levels` equally spaced contour lines strictly inside the data range; for z and
--- displacement_3 the range is symmetric about 0 and the zero line is always drawn
--- (an even `levels` gets one more line).
function M.isolines(t)
  local at = caller()
  t = check_args(at, "isolines", t, schema {
    field = { "string", nonempty = true }, levels = { "integer", min = 1, max = 200 }, background = { "boolean" },
    every = { "integer", min = 1, max = 10000 } })
  local field = t.field or "z"
  local g = scan_grid(at, "isolines", t.csv, { field })
  local lengthy = field == "z" or field:match("^displacement_%d$") or field == "x" or field == "y"
  local scale = lengthy and 1e3 or 1
  local lo, hi = g.min[field], g.max[field]
  if lo == nil then fail(at, "isolines", "column '%s' of '%s' has no finite value", field, t.csv) end
  lo, hi = lo * scale, hi * scale
  local signed = field == "z" or field == "displacement_3"
  if signed then lo, hi = symmetric(lo, hi) end
  if hi <= lo then hi = lo + 1 end
  local n = t.levels or 15
  if signed and n % 2 == 0 then n = n + 1 end
  local step = (hi - lo) / (n + 1)
  local pre = title_lines(t.title)
  pre[#pre + 1] = "datafile = " .. gp_string(t.csv)
  pre[#pre + 1] = ("cX1 = %d; cX2 = %d; cf = %d; fscale = %s"):format(g.col.X1, g.col.X2, g.col[field], gp_number(scale))
  pre[#pre + 1] = ("ev = %d"):format(t.every or stride(g.nu - 1, g.nv - 1, math.ceil((g.nu - 1) / 400)))
  pre[#pre + 1] = ("flo = %s; fhi = %s; fstep = %s"):format(gp_number(lo), gp_number(hi), gp_number(step))
  pre[#pre + 1] = "field_label = " .. gp_string(lengthy and (field .. " (mm)") or field)
  pre[#pre + 1] = ("background = %d"):format(t.background == false and 0 or 1)
  pre[#pre + 1] = ("diverging = %d"):format(signed and 1 or 0)
  return run(at, "isolines", "isolines", t.png, t.size or { 1100, 560 }, pre)
end

-- ---- figs. 10, 13: energy histories ----------------------------------------------------

--- figures.history{ csv = "h.csv" | { "stage1.csv", "stage2.csv", ... }, png, title, size = {1000, 600},
---                  terms = { labels } (default: every term column), total = false (also the total
---                  energy), log = false (log y) }
--- Energy of each term (the <label>_J columns) in 1e-6 N m against the iteration,
--- counted on across stages and files (each stage's start is marked).
function M.history(t)
  local at = caller()
  local sch = schema { terms = { "strings" }, total = { "boolean" }, log = { "boolean" } }
  local files
  if type(t) == "table" and type(t.csv) == "table" then
    sch.csv = { "strings", required = true }
    files = t.csv
  end
  t = check_args(at, "history", t, sch)
  files = files or { t.csv }
  local names, col, labels
  local series, titles = {}, {}
  -- the plotted data: a temporary next to the PNG (never in /tmp), removed
  -- after gnuplot has read it (a killed run's is cleared by the next one)
  local dok, out = pcall(lcem.output, t.png .. ".data", "plot data")
  if not dok then fail(at, "history", "%s", tostring(out):gsub("^[^:]*:%d+: ", "")) end
  local function bail(fmt, ...)
    out:abort()
    fail(at, "history", fmt, ...)
  end
  local offset, last_iter, rows = 0, nil, 0
  local stage_x, stage_name = {}, {}
  local positive = true
  for fi, path in ipairs(files) do
    local f, msg = io.open(path, "r")
    if not f then bail("cannot read CSV '%s': %s", path, reason(msg, path)) end
    local header = f:read("l")
    local hn = header and split(header) or {}
    if hn[1] ~= "stage" or hn[2] ~= "iteration" or hn[5] ~= "energy_J" then
      f:close()
      bail("'%s' is not a history CSV of scene:solve{history = ...} (header: stage,iteration,"
           .. "evaluations,wall_s,energy_J,<label>_J...,gnorm,step_m)", path)
    end
    if fi == 1 then
      names, col, labels = hn, {}, {}
      for i, n in ipairs(names) do
        col[n] = i
        local l = n:match("^(.+)_J$")
        if l and i > 5 then labels[#labels + 1] = l end
      end
      if t.total then
        series[#series + 1] = col.energy_J
        titles[#titles + 1] = "total"
      end
      for _, l in ipairs(t.terms or labels) do
        if not col[l .. "_J"] then
          f:close()
          bail("'%s' has no energy column for the term '%s'; its terms: %s", path, l,
               #labels > 0 and table.concat(labels, ", ") or "none")
        end
        series[#series + 1] = col[l .. "_J"]
        titles[#titles + 1] = l
      end
      if #series == 0 then
        f:close()
        bail("nothing to plot: '%s' has no term columns and total = false", path)
      end
    elseif header ~= table.concat(names, ",") then
      f:close()
      bail("'%s' has other columns than '%s' (%s)", path, files[1], header)
    end
    -- x = iteration counted on across stages and files
    local stage, line_no = nil, 1
    for line in f:lines() do
      line_no = line_no + 1
      if line ~= "" then
        local v = split(line)
        if #v ~= #names then
          f:close()
          bail("'%s' line %d has %d columns, the header %d", path, line_no, #v, #names)
        end
        local it = tonumber(v[2]) or 0
        if v[1] ~= stage then
          if last_iter then offset = offset + last_iter end
          stage = v[1]
          stage_x[#stage_x + 1] = offset + it
          stage_name[#stage_name + 1] = stage
        end
        last_iter = it
        local row = { gp_number(offset + it) }
        for _, c in ipairs(series) do
          local e = tonumber(v[c])
          if is_finite(e) then
            row[#row + 1] = gp_number(e * 1e6)
            if e <= 0 then positive = false end
          else
            row[#row + 1] = "NaN"
          end
        end
        out:write(table.concat(row, ","), "\n")
        rows = rows + 1
      end
    end
    f:close()
  end
  local data = out:temporary()
  if rows == 0 then bail("'%s' has no rows", table.concat(files, "', '")) end
  if t.log and not positive then bail("log = true, but some plotted energies are <= 0") end
  local pre = title_lines(t.title)
  pre[#pre + 1] = "datafile = " .. gp_string(data)
  pre[#pre + 1] = ("nseries = %d"):format(#series)
  pre[#pre + 1] = ("array series_title[%d]"):format(#series)
  for i, s in ipairs(titles) do pre[#pre + 1] = ("series_title[%d] = %s"):format(i, gp_string(s)) end
  pre[#pre + 1] = ("nstages = %d"):format(#stage_x)
  pre[#pre + 1] = ("array stage_x[%d]; array stage_name[%d]"):format(#stage_x, #stage_x)
  for i = 1, #stage_x do
    pre[#pre + 1] = ("stage_x[%d] = %s; stage_name[%d] = %s"):format(i, gp_number(stage_x[i]), i,
                                                                   gp_string(stage_name[i]))
  end
  pre[#pre + 1] = ("logy = %d"):format(t.log and 1 or 0)
  local ok, res = pcall(run, at, "history", "history", t.png, t.size or { 1000, 600 }, pre)
  out:abort()
  if not ok then error(res, 0) end
  return res
end

-- ---- figs. 11, 14: energy-density maps ----------------------------------------------------

--- figures.density{ csv, png, title, size = {1100, 560}, field = "energy_density.<label>" (required),
---                  unit = "J/m^2" for energy densities, else "", range = {min, max} (colour range),
---                  log = false (log colour scale),
---                  every = auto (grid stride; at most about 400 points along X1) }
--- A map of a scalar field over the reference rectangle (X1, X2 in mm).
function M.density(t)
  local at = caller()
  t = check_args(at, "density", t, schema {
    field = { "string", required = true, nonempty = true }, unit = { "string" }, range = { "range" },
    log = { "boolean" }, every = { "integer", min = 1, max = 10000 } })
  local g = scan_grid(at, "density", t.csv, { t.field })
  local lo, hi = g.min[t.field], g.max[t.field]
  if lo == nil then fail(at, "density", "column '%s' of '%s' has no finite value", t.field, t.csv) end
  if t.range then lo, hi = t.range[1], t.range[2] end
  if t.log then
    if not (lo > 0) then
      fail(at, "density", "log = true, but '%s' has values <= 0 (min %s); give range = {min, max} with min > 0",
           t.field, tostring(lo))
    end
  end
  if hi <= lo then hi = lo + math.max(math.abs(lo) * 1e-6, 1e-300) end
  local unit = t.unit
  if unit == nil then unit = t.field:match("^energy_density%.") and "J/m^2" or "" end
  local pre = title_lines(t.title)
  pre[#pre + 1] = "datafile = " .. gp_string(t.csv)
  pre[#pre + 1] = ("cX1 = %d; cX2 = %d; cf = %d"):format(g.col.X1, g.col.X2, g.col[t.field])
  pre[#pre + 1] = ("ev = %d"):format(t.every or stride(g.nu - 1, g.nv - 1, math.ceil((g.nu - 1) / 400)))
  pre[#pre + 1] = ("flo = %s; fhi = %s"):format(gp_number(lo), gp_number(hi))
  pre[#pre + 1] = "field_label = " .. gp_string(unit ~= "" and (t.field .. " (" .. unit .. ")") or t.field)
  pre[#pre + 1] = ("logc = %d"):format(t.log and 1 or 0)
  return run(at, "density", "density", t.png, t.size or { 1100, 560 }, pre)
end

-- ---- fig. 15: the director field ------------------------------------------------------------

--- figures.director{ csv, png, title, size = {1100, 560}, field = "<label>.director_ref" (required),
---                   every = auto (every N-th lattice point in both directions; about 40 along X1) }
--- The in-plane director as headless segments over the reference rectangle (X1, X2 in mm),
--- coloured by its angle from X1 (0 = along X1, 90 degrees = along X2).
function M.director(t)
  local at = caller()
  t = check_args(at, "director", t, schema {
    field = { "string", required = true, nonempty = true }, every = { "integer", min = 1, max = 10000 } })
  local c1, c2 = t.field .. "_1", t.field .. "_2"
  local g = scan_grid(at, "director", t.csv, { "X1", "X2" })
  if not g.col[c1] or not g.col[c2] then
    local vec = {}
    for _, n in ipairs(g.names) do
      local b = n:match("^(.+)_2$")
      if b and g.col[b .. "_1"] then vec[#vec + 1] = b end
    end
    fail(at, "director", "'%s' has no vector field '%s' (columns %s, %s); its vector fields: %s", t.csv, t.field, c1, c2,
         #vec > 0 and table.concat(vec, ", ") or "none")
  end
  local ev = t.every or math.max(1, (g.nu - 1) // 40)
  local h = math.min(math.abs(g.h1), math.abs(g.h2) > 0 and math.abs(g.h2) or math.abs(g.h1))
  local len = 0.8 * ev * h * 1e3 -- mm
  local pre = title_lines(t.title)
  pre[#pre + 1] = "datafile = " .. gp_string(t.csv)
  pre[#pre + 1] = ("cX1 = %d; cX2 = %d; cd1 = %d; cd2 = %d"):format(g.col.X1, g.col.X2, g.col[c1], g.col[c2])
  pre[#pre + 1] = ("ev = %d; seg = %s"):format(ev, gp_number(len))
  pre[#pre + 1] = "field_label = " .. gp_string(t.field)
  return run(at, "director", "director", t.png, t.size or { 1100, 560 }, pre)
end

-- ---- bifurcation diagrams ------------------------------------------------------------------

local BRANCH_Y = {
  energy = { col = "energy_total", factor = 1e6, label = "energy (10^{-6} J)" },
  mean_z = { col = "mean_z", factor = 1e3, label = "mean out-of-plane displacement (mm)" },
  norm = { col = "norm", factor = 1e3, label = "RMS displacement (mm)" },
}

--- figures.branch{ csv, png, title, size = {1000, 620}, y = "energy" | "mean_z" | "norm" }
--- The branches of scene:continuation's CSV against its parameter: stable stretches (index 0)
--- solid, unstable ones dashed, one colour per branch, folds and branch points marked.
--- A segment between two points is stable when the points that bound it are minima; a
--- located fold or branch point (its index is ambiguous: an eigenvalue is zero there) takes
--- the stability of the segment's other end.
function M.branch(t)
  local at = caller()
  t = check_args(at, "branch", t, schema { y = { "string" } })
  local yk = t.y or "energy"
  local ys = BRANCH_Y[yk]
  if not ys then fail(at, "branch", "'y' = %s must be \"energy\", \"mean_z\" or \"norm\"", describe(t.y)) end
  local f, msg = io.open(t.csv, "r")
  if not f then fail(at, "branch", "cannot read CSV '%s': %s", t.csv, reason(msg, t.csv)) end
  local header = f:read("l")
  local names = header and split(header) or {}
  local col = {}
  for i, n in ipairs(names) do col[n] = i end
  if names[1] ~= "k" or names[2] ~= "kind" or not col.index or not col[ys.col] then
    f:close()
    fail(at, "branch", "'%s' is not a branch CSV of scene:continuation{csv = ...} (header k,kind,<parameter>,...)",
         t.csv)
  end
  local pts, line_no = {}, 1
  for line in f:lines() do
    line_no = line_no + 1
    local v = split(line)
    if #v ~= #names then
      f:close()
      fail(at, "branch", "'%s' line %d has %d columns, the header %d", t.csv, line_no, #v, #names)
    end
    pts[#pts + 1] = { x = tonumber(v[3]), y = tonumber(v[col[ys.col]]), index = tonumber(v[col.index]),
                      kind = v[2], branch = col.branch and tonumber(v[col.branch]) or 1 }
  end
  f:close()
  if #pts == 0 then fail(at, "branch", "'%s' has no points", t.csv) end
  local dok, out = pcall(lcem.output, t.png .. ".data", "plot data")
  if not dok then fail(at, "branch", "%s", tostring(out):gsub("^[^:]*:%d+: ", "")) end
  local function row(p) return ("%s,%s,%d\n"):format(gp_number(p.x), gp_number(p.y * ys.factor), p.branch) end
  local located = { fold = true, ["branch-point"] = true }
  -- three data sets (gnuplot's index 0, 1, 2): stable segments, unstable ones, the located points
  local sets = { {}, {}, {} }
  for i = 2, #pts do
    local a, b = pts[i - 1], pts[i]
    if a.branch == b.branch and b.kind ~= "start" then
      -- a switched branch starts at a copy of its branch point
      local ia = (located[a.kind] or (a.kind == "start" and a.branch > 1)) and b.index or a.index
      local ib = located[b.kind] and a.index or b.index
      local s = sets[(ia == 0 and ib == 0) and 1 or 2]
      s[#s + 1] = row(a) .. row(b)
    end
  end
  for _, p in ipairs(pts) do
    if located[p.kind] then sets[3][#sets[3] + 1] = row(p) end
  end
  for i, s in ipairs(sets) do
    if #s == 0 then s[1] = "NaN,NaN,1\n" end -- an empty set would end gnuplot's index
    out:write(table.concat(s, i < 3 and "\n" or ""), "\n\n")
  end
  local data = out:temporary()
  local pre = title_lines(t.title)
  pre[#pre + 1] = "datafile = " .. gp_string(data)
  pre[#pre + 1] = "xlabel_text = " .. gp_string(names[3])
  pre[#pre + 1] = "ylabel_text = " .. gp_string(ys.label)
  local ok, res = pcall(run, at, "branch", "branch", t.png, t.size or { 1000, 620 }, pre)
  out:abort()
  if not ok then error(res, 0) end
  return res
end

return M
