-- Shared by the figure scripts (scripts/figures/*.lua): paths, the prepared
-- state at p0 = 0.1 (saved once per time step and loaded by every run that
-- starts from it), the rules of models 1-3, parallel runs of point.lua.
-- Loaded with dofile (it is not a module of the library).
local shell = require "activeshell"
local L = {}

L.root = ((arg and arg[0] or ""):match("^(.-)scripts/figures/[^/]*$")) or "./"
if L.root == "" then L.root = "./" end
L.dir = L.root .. "scripts/figures/"
L.out = os.getenv("FIGURES_OUT") or (L.root .. "figures")
L.work = os.getenv("FIGURES_WORK") or (L.root .. "build/figures")
L.program = ACTIVESHELL_PROGRAM or "activeshell"

function L.mkdir(d) os.execute(("mkdir -p %q"):format(d)) end

function L.exists(path)
  local f = io.open(path)
  if f then f:close() end
  return f ~= nil
end

-- Rules of the paper (paper's values; chi_c from the arguments).
function L.rule(model, a)
  local chi_c = a and a.chi_c or 0.05
  if model == "model1" then return shell.models.model1 { chi_c = chi_c } end
  if model == "model2" then return shell.models.model2 { chi_c = chi_c } end
  if model == "model3" then return shell.models.model3 { chi_c = chi_c } end
  if model == "passive" then return shell.models.none() end
  error("unknown model " .. tostring(model), 0)
end

-- ---- the prepared state ----
-- A checkpoint (s:save / shell.load) when the build has them, else a text
-- file with every number printed exactly (%.17g).
function L.save_state(s, path)
  if s.save then
    s:save(path)
    return
  end
  local f = assert(io.open(path .. ".tmp", "w"))
  f:write(("activeshell-state %d %d %.17g %.17g %.17g %d\n"):format(s.nv, s.ns, s.t, s.pressure, s.dt, s.steps))
  local X, V, K = s.x, s.v, s.K
  for i = 1, s.nv do
    local x, v = X[i], V[i]
    f:write(("%.17g %.17g %.17g %.17g %.17g %.17g\n"):format(x[1], x[2], x[3], v[1], v[2], v[3]))
  end
  for i = 1, s.ns do f:write(("%.17g\n"):format(K[i])) end
  f:close()
  assert(os.rename(path .. ".tmp", path))
end

function L.load_state(path, dt)
  local f = assert(io.open(path, "rb"))
  local head = f:read(17) or ""
  f:close()
  local s
  if head:match("^activeshell%-state") then
    f = assert(io.open(path))
    local nv, ns, t, p, sdt = f:read("l"):match("^activeshell%-state (%d+) (%d+) (%S+) (%S+) (%S+)")
    s = shell.globe { dt = tonumber(sdt) }
    assert(tonumber(nv) == s.nv and tonumber(ns) == s.ns, "state file of another network")
    for i = 1, s.nv do
      local v = {}
      for w in f:read("l"):gmatch("%S+") do v[#v + 1] = tonumber(w) end
      s.x[i] = { v[1], v[2], v[3] }
      s.v[i] = { v[4], v[5], v[6] }
    end
    for i = 1, s.ns do s.K[i] = tonumber(f:read("l")) end
    f:close()
    s.t, s.pressure = tonumber(t), tonumber(p)
  else
    s = shell.load(path)
  end
  if dt and math.abs(s.dt - dt) > 1e-15 * dt then
    error(("state %s was prepared with dt=%g, not %g"):format(path, s.dt, dt), 0)
  end
  return s
end

function L.state_path(dt)
  return ("%s/state_p0.1_dt%g.%s"):format(L.work, dt, shell.load and "ckpt" or "state")
end

-- Prepares (once) the swollen state at p0 = 0.1 for dt: runs
-- prepare.lua in a worker process unless the file exists.
function L.prepared(dt, force)
  local path = L.state_path(dt)
  if force or not L.exists(path) then
    L.mkdir(L.work)
    local cmd = ("%q -q %q dt=%.17g out=%q"):format(L.program, L.dir .. "prepare.lua", dt, path)
    local h = io.popen(cmd)
    local out = h:read("a")
    h:close()
    local r = shell.sweep.parse_result(out:match("(result [^\n]*)"))
    if not r or not L.exists(path) then error("preparing the state at dt=" .. dt .. " failed:\n" .. out, 0) end
    L.prep_info = L.prep_info or {}
    L.prep_info[dt] = r
  end
  return path
end

-- ---- parallel runs of point.lua ----

L.workers = tonumber(os.getenv("FIGURES_WORKERS") or "") or nil
L.cpu = 0 -- summed wall time of all runs (CPU seconds used)
L.runs = {} -- every row, for the asymmetry report

-- L.points(common_args, list of per-point args) -> rows (point.lua result
-- lines), in order, run on all cores.
function L.points(args, points)
  local rows = shell.sweep.run { script = L.dir .. "point.lua", args = args, points = points, workers = L.workers,
    program = L.program }
  for i, r in ipairs(rows) do
    if r.status == "missing" or r.status == nil then
      error(("run failed: %s"):format(shell.sweep.jobs { script = L.dir .. "point.lua", args = args,
        points = { points[i] } }[1]), 0)
    end
    L.cpu = L.cpu + (tonumber(r.wall_s) or 0)
    L.runs[#L.runs + 1] = r
  end
  return rows
end

-- Common arguments of a model at a time step (the prepared state included).
function L.args(model, dt, angle, extra)
  local a = { model = model, dt = dt, state = L.prepared(dt), angle = angle or "exact" }
  for k, v in pairs(extra or {}) do a[k] = v end
  return a
end

-- An evaluation function for activeshell.bisect: steady states at a list of
-- pressures.
function L.evaluator(model, dt, angle, extra)
  local args = L.args(model, dt, angle, extra)
  return function(ps)
    local pts = {}
    for i, p in ipairs(ps) do pts[i] = { p = p } end
    local rows = L.points(args, pts)
    for i, r in ipairs(rows) do r.p = ps[i] end
    return rows
  end
end

-- ---- small helpers ----

function L.fmt(v, f)
  if type(v) ~= "number" then return tostring(v) end
  return (f or "%.6g"):format(v)
end

-- Writes rows (tables) as CSV with the given columns.
function L.write_rows(path, rows, columns)
  shell.sweep.write_csv(path, rows, columns)
end

function L.log(...)
  io.stderr:write(table.concat({ ... }, " "), "\n")
  io.stderr:flush()
end

-- Reads a spectrum file written by point.lua (final=PREFIX): columns i,
-- chi_long, K_long, chi_lat, K_lat.
function L.read_spec(prefix)
  return shell.plot.read_csv(prefix .. ".spec.csv")
end

return L
