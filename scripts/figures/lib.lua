-- Shared by the figure scripts (scripts/figures/*.lua): paths, the prepared
-- state at p0 = 0.1 (saved once per time step and loaded by every run that
-- starts from it), the rules of models 1-3, parallel runs of point.lua.
-- Loaded with dofile (it is not a module of the library).
local shell = require "activeshell"
local util = require "activeshell.util"
local L = {}

L.root = ((arg and arg[0] or ""):match("^(.-)scripts/figures/[^/]*$")) or "./"
if L.root == "" then L.root = "./" end
L.dir = L.root .. "scripts/figures/"
L.out = os.getenv("FIGURES_OUT") or (L.root .. "figures")
L.work = os.getenv("FIGURES_WORK") or (L.root .. "build/figures")
L.program = ACTIVESHELL_PROGRAM or "activeshell"

L.mkdir = util.mkdir_p
L.exists = util.exists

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
-- The paper's preparation (ground state at p0 for t = 0..t_on) is computed
-- once per time step and kept as a checkpoint (shell.paper.prepare with
-- prep=FILE: the file carries its recipe, so a state of another dt, p0 or
-- integrator is refused); every run that starts from it loads it.
function L.state_path(dt, integrator)
  return ("%s/state_p0.1_dt%g%s.ckpt"):format(L.work, dt, integrator and integrator ~= "exp" and "_" .. integrator or "")
end

function L.load_state(path, dt, o)
  o = o or {}
  return shell.paper.prepare { dt = dt, p0 = o.p0 or 0.1, t_on = o.t_on or 500, integrator = o.integrator or "exp",
    prep = path }
end

-- Prepares (once) the swollen state at p0 = 0.1 for each dt, in parallel
-- worker processes; returns the paths.
function L.prepare_all(dts, integrator)
  L.mkdir(L.work)
  local cmds, paths = {}, {}
  for i, dt in ipairs(dts) do
    paths[i] = L.state_path(dt, integrator)
    if not L.exists(paths[i]) then
      cmds[#cmds + 1] = ("%s > %s 2>&1 &"):format(util.command { L.program, "-q", L.dir .. "prepare.lua",
        "dt=" .. util.full(dt), "integrator=" .. (integrator or "exp"), "out=" .. paths[i] }, util.quote(paths[i] .. ".log"))
    end
  end
  if #cmds > 0 then os.execute("( " .. table.concat(cmds, " ") .. " wait )") end
  for i, path in ipairs(paths) do
    if not L.exists(path) then
      local f = io.open(path .. ".log")
      error("preparing the state at dt=" .. dts[i] .. " failed: " .. (f and f:read("a") or ""), 0)
    end
  end
  return paths
end

function L.prepared(dt, integrator)
  return L.prepare_all({ dt }, integrator)[1]
end

-- ---- parallel runs of point.lua ----

-- Workers run a private copy of the program (L.work/bin/activeshell, with
-- lua/ linked beside it), so that a rebuild of ./activeshell during a long
-- `make figures` does not break the runs.
function L.freeze_program()
  local h = io.popen("cd " .. util.quote(L.root) .. " && pwd")
  local root = h:read("l")
  h:close()
  local bin = L.work .. "/bin"
  L.mkdir(bin)
  local prog = bin .. "/activeshell"
  local ok = os.execute(("cp %s %s && mv -f %s %s && ln -sfn %s %s"):format(util.quote(L.program),
    util.quote(prog .. ".tmp"), util.quote(prog .. ".tmp"), util.quote(prog), util.quote(root .. "/lua"), util.quote(bin .. "/lua")))
  if not ok then error("cannot copy the program to " .. prog, 0) end
  L.program = prog
  return prog
end

L.workers = tonumber(os.getenv("FIGURES_WORKERS") or "") or nil
L.memo = {}   -- key -> row, every run of this process
L.runs = {}   -- every row, in order (the asymmetry report reads them)
L.cpu = 0     -- summed wall time of the runs (CPU seconds used)

local OUTPUT_ARGS = { final = true, series = true, frames = true, every = true, frame_every = true }

local fmtval = util.full

-- The key of a run: its arguments (outputs aside, the state file by its dt).
function L.key(args)
  local keys = {}
  for k in pairs(args) do
    if not OUTPUT_ARGS[k] and k ~= "state" and k ~= "model" and k ~= "angle" and k ~= "dt" and k ~= "p" then
      keys[#keys + 1] = k
    end
  end
  table.sort(keys)
  local parts = { args.model, args.angle or "exact", "dt" .. fmtval(args.dt), "p" .. fmtval(args.p) }
  for _, k in ipairs(keys) do parts[#parts + 1] = k .. fmtval(args[k]) end
  if args.series then parts[#parts + 1] = "series" end
  if args.frames then parts[#parts + 1] = "frames" end
  return (table.concat(parts, "_"):gsub("[^%w%._%-+]", "-"))
end

-- L.run(list of argument tables) -> rows (result lines of point.lua), in
-- order; runs not done before (in this process or, with L.resume, in
-- L.work/runs) run in parallel on all cores. row.final is the prefix of
-- the run's spectra and shape files.
local function run_now(list)
  L.mkdir(L.work .. "/runs")
  local rows, todo = {}, {}
  for i, args in ipairs(list) do
    args.state = args.state or L.prepared(args.dt, args.integrator)
    args.angle = args.angle or "exact"
    local key = L.key(args)
    args.final = args.final or (L.work .. "/runs/" .. key)
    local row = L.memo[key]
    if not row and L.resume then
      local f = io.open(L.work .. "/runs/" .. key .. ".row")
      if f then
        row = shell.sweep.parse_result(f:read("l"))
        f:close()
      end
    end
    if row then rows[i] = row else todo[#todo + 1] = i end
    list[i].key = key
  end
  -- the same run asked twice is run once; the longest (smallest dt) first
  local dups
  do
    local seen, uniq, dup = {}, {}, {}
    for _, i in ipairs(todo) do
      local k = list[i].key
      if seen[k] then dup[#dup + 1] = { i, seen[k] } else seen[k] = i; uniq[#uniq + 1] = i end
    end
    table.sort(uniq, function(x, y)
      if list[x].dt ~= list[y].dt then return list[x].dt < list[y].dt end
      return x < y
    end)
    todo, dups = uniq, dup
  end
  if #todo > 0 then
    local points = {}
    for j, i in ipairs(todo) do
      local pt = {}
      for k, v in pairs(list[i]) do if k ~= "key" then pt[k] = v end end
      points[j] = pt
    end
    local got = shell.sweep.run { script = L.dir .. "point.lua", points = points, workers = L.workers,
      program = L.program, allow_failures = true }
    for j, i in ipairs(todo) do
      local r = got[j]
      if not r or r.status == "missing" or r.status == "diverged" then
        error(("run failed: %s"):format(shell.sweep.jobs { script = L.dir .. "point.lua", points = { points[j] } }[1]), 0)
      end
      L.cpu = L.cpu + (tonumber(r.wall_s) or 0)
      local f = io.open(L.work .. "/runs/" .. list[i].key .. ".row", "w")
      if f then
        f:write(util.result_line(r, { order = {}, format = fmtval }), "\n")
        f:close()
      end
      rows[i] = r
      L.runs[#L.runs + 1] = r
    end
  end
  for _, d in ipairs(dups) do rows[d[1]] = rows[d[2]] end
  for i, r in ipairs(rows) do
    r.final, r.key = list[i].final, list[i].key
    r.series, r.frames = list[i].series, list[i].frames
    L.memo[list[i].key] = r
    for k, v in pairs(list[i]) do if r[k] == nil and not OUTPUT_ARGS[k] then r[k] = v end end
  end
  return rows
end

-- L.run inside L.batch hands its runs to the batch instead (see below).
local batch_cos = setmetatable({}, { __mode = "k" })
function L.run(list)
  local co = coroutine.running()
  if co and batch_cos[co] then return coroutine.yield(list) end
  return run_now(list)
end

-- L.batch(fns) -> results: runs the functions (bisections, follows, ...)
-- in lockstep as coroutines; the runs each asks for at one step are run
-- together in one parallel batch, so that independent searches share the
-- cores.
function L.batch(fns)
  local cos, results, reqs = {}, {}, {}
  local function step(i, ...)
    local ok, v = coroutine.resume(cos[i], ...)
    if not ok then error(v, 0) end
    if coroutine.status(cos[i]) == "dead" then results[i], reqs[i] = v, nil else reqs[i] = v end
  end
  for i, fn in ipairs(fns) do
    cos[i] = coroutine.create(fn)
    batch_cos[cos[i]] = true
  end
  for i = 1, #cos do step(i) end
  while next(reqs) do
    local all, owner = {}, {}
    for i = 1, #cos do
      if reqs[i] then for _, a in ipairs(reqs[i]) do all[#all + 1] = a; owner[#owner + 1] = i end end
    end
    local rows = run_now(all)
    local per = {}
    for j, r in ipairs(rows) do
      local i = owner[j]
      per[i] = per[i] or {}
      per[i][#per[i] + 1] = r
    end
    for i = 1, #cos do
      if reqs[i] then
        reqs[i] = nil
        step(i, per[i] or {})
      end
    end
  end
  return results
end

-- Steady states of one model at the pressures ps (extra: more arguments).
function L.steady(model, dt, ps, angle, extra)
  local list = {}
  for i, p in ipairs(ps) do
    local a = { model = model, dt = dt, p = p, angle = angle or "exact" }
    for k, v in pairs(extra or {}) do a[k] = v end
    list[i] = a
  end
  return L.run(list)
end

-- An evaluation function for activeshell.bisect.
function L.evaluator(model, dt, angle, extra)
  return function(ps)
    local rows = L.steady(model, dt, ps, angle, extra)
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
