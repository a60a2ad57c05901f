-- Every public function of the Lua library, called with arguments of the
-- wrong type, and every option it reads given a wrong value: each refusal
-- is the library's usage error (one line, exit status 2, positioned at the
-- calling script's line), never an internal Lua error from inside the
-- library (such as "plot.lua:170: attempt to index a number value").
-- The functions are found by walking the modules, so a new one is tested
-- without being named here.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local util = shell.util

local dir = T.tmpdir()

-- A refusal is good when it is the library's error in one line, or a core
-- function's own one-line error at the caller's line (never at a line of
-- the library's files).
local function verdict(ok, e)
  if ok then return "accepted" end
  if util.is_error(e) then
    local m = tostring(e)
    if m:find("\n") then return "bad", "two lines: " .. m end
    return "refused", m
  end
  local m = tostring(e)
  if type(e) == "string" and not m:find("\n") and not m:find("activeshell/", 1, true) then return "refused", m end
  return "bad", m:gsub("\n.*", "")
end

-- ---- 1. wrong types, argument by argument ----
local MODULES = { "args", "protocol", "stop", "models", "output", "paper", "checkpoint", "util", "sweep", "vtk",
  "progress", "plot", "bisect" }
-- util.error, util.usage and util.misuse raise by design; util.interrupted takes none
local SKIP = { ["util.error"] = true, ["util.usage"] = true, ["util.misuse"] = true, ["util.interrupted"] = true }
-- the string is a name in the scratch folder: a function that takes it
-- as a file writes nothing where the test runs
local X = dir .. "/x"
local function listing() local p = io.popen("ls -A"); local l = p:read("a"); p:close(); return l end
local before = listing()
local WRONG = { 42, X, {}, true, function() end, -1, 0 / 0, math.huge, { {} }, { 1, 2, 3 }, { a = 1 }, { "a", 1 } }
local funcs = {}
for _, mn in ipairs(MODULES) do
  local m = shell[mn]
  if type(m) == "function" then funcs[#funcs + 1] = { mn, m } else
    for k, f in pairs(m) do if type(f) == "function" then funcs[#funcs + 1] = { mn .. "." .. k, f } end end
  end
end
table.sort(funcs, function(a, b) return a[1] < b[1] end)
T.ok(#funcs > 60, ("the library's public functions are found (%d)"):format(#funcs))

local quiet = io.output()
-- fn's verdict, called with a scratch stdout (output.result and the util
-- functions may print)
local function try(fn)
  io.output(dir .. "/stdout.txt")
  local ok, e = pcall(fn)
  io.output(quiet)
  T.drop_kept(e)
  return verdict(ok, e)
end
for _, nf in ipairs(funcs) do
  local name, f = nf[1], nf[2]
  if not SKIP[name] then
    local bad, refused = nil, 0
    for n = 1, 3 do
      for _, v in ipairs(WRONG) do
        local args = { n = n }
        args[n] = v
        local how, why = try(function() return f(table.unpack(args, 1, n)) end)
        if how == "refused" then refused = refused + 1 end
        if how == "bad" and not bad then bad = ("argument %d = %s: %s"):format(n, util.describe(v), why) end
      end
    end
    if bad then print("#   " .. bad) end
    T.ok(not bad, ("%s: wrong arguments are refused in one line (%d refusals)"):format(name, refused))
  end
end

-- ---- 2. options: a valid call, then each option it reads set wrong ----
local s = shell.globe { ntheta = 5, nphi = 6 }
local fr = shell.plot.capture(s)
local rows = { { p = 1, A = 1, AR = 1 }, { p = 2, A = 2, AR = 1 } }
local function eval(ps)
  local r = {}
  for i, p in ipairs(ps) do r[i] = { p = p, A = p < 0.5 and 1 or 2 } end
  return r
end
local function file(name) return dir .. "/" .. name end
local BASE = {
  { "bisect.jumps", shell.bisect.jumps, function(o) return rows, o end },
  { "bisect.locate", shell.bisect.locate, function(o)
    o.eval = o.eval or eval; o.lo = o.lo or 0; o.hi = o.hi or 1; o.tol = o.tol or 0.3; return o end },
  { "bisect.sweep_eval", shell.bisect.sweep_eval, function(o) o.script = o.script or "x.lua"; return o end },
  { "output.csv", shell.output.csv, function(o) return file("o.csv"), { { "t", "time" } }, o end },
  { "util.open", util.open, function(o) return file("f.txt"), o end },
  { "output.state_fields", shell.output.state_fields, function(o) o.status = o.status or "steady"; return s, o end },
  { "util.result_line", util.result_line, function(o) return { a = 1 }, o end },
  { "models.threshold", shell.models.threshold, function(o) return o end },
  { "models.model1", shell.models.model1, function(o) return o end },
  { "models.model2", shell.models.model2, function(o) return o end },
  { "models.model3", shell.models.model3, function(o) return o end },
  { "paper.prepare", shell.paper.prepare, function(o) o.dt = o.dt or 0.01; o.t_on = o.t_on or 0.05; return o end },
  { "paper.run", shell.paper.run, function(o)
    local a = shell.paper.args({}, {})
    a.tmax, a.t_on, a.dt, a.ntheta, a.nphi = 0.1, 0.05, 0.01, 5, 6 -- a small network: a wrong tmax may run long
    for k, v in pairs(o) do a[k] = v end
    return "m", shell.models.model1(), a end },
  { "plot.figure", shell.plot.figure, function(o) return file("fig.png"), "plot x", o end },
  { "plot.shape", shell.plot.shape, function(o) return fr, file("shape.png"), o end },
  { "plot.wire", shell.plot.wire, function(o) return fr, file("w.dat"), o end },
  { "plot.bounds", shell.plot.bounds, function(o) return { fr }, o end },
  { "plot.movie", shell.plot.movie, function(o) return { fr }, file("mv"), o end },
  { "plot.recorder", shell.plot.recorder, function(o) return s, o end },
  { "plot.series", shell.plot.series, function(o)
    o.data = o.data or { columns = { t = { 1, 2 }, A = { 1, 2 } } }; o.out = o.out or file("ser.png"); return o end },
  { "progress.install", shell.progress.install, function(o) return s, o end },
  { "protocol.ramp", shell.protocol.ramp, function(o)
    o.t0 = o.t0 or 0; o.t1 = o.t1 or 1; o.p0 = o.p0 or 0; o.p1 = o.p1 or 1; return o end },
  { "protocol.table", shell.protocol.table, function(o) return { { 0, 1 } }, o end },
  { "protocol.fn", shell.protocol.fn, function(o) return function() return 0 end, o end },
  { "sweep.jobs", shell.sweep.jobs, function(o)
    o.script = o.script or "x.lua"; if not o.grid then o.points = o.points or { { p = 1 } } end; return o end },
  { "sweep.merge", shell.sweep.merge, function(o)
    o.script = o.script or "x.lua"; o.dir = o.dir or file("sw")
    if not o.grid then o.points = o.points or { { p = 1 } } end; return o end },
  { "vtk.series", shell.vtk.series, function(o) return s, file("vt/x"), 1, o end },
}
-- the option names a function reads (o.NAME, opts.NAME, a.NAME in its source)
local function option_names(f)
  local info = debug.getinfo(f, "S")
  local names, seen = {}, {}
  local n = 0
  for line in io.lines(info.source:sub(2)) do
    n = n + 1
    if n >= info.linedefined and n <= info.lastlinedefined then
      for _, pat in ipairs { "%f[%w_]o%.([%a_][%w_]*)", "%f[%w_]opts%.([%a_][%w_]*)" } do
        for k in line:gmatch(pat) do if not seen[k] then seen[k] = true; names[#names + 1] = k end end
      end
    end
  end
  return names
end
for _, b in ipairs(BASE) do
  local name, f, make = b[1], b[2], b[3]
  local names = option_names(f)
  if name == "paper.run" then
    names = {}
    for k in pairs(shell.paper.arg_spec) do names[#names + 1] = k end
    table.sort(names)
  elseif name == "plot.bounds" or name == "plot.shape" or name == "plot.wire" or name == "plot.movie" then
    for k in pairs(shell.plot.wire_options) do names[#names + 1] = k end
    table.sort(names)
  elseif name == "paper.prepare" then
    names = {}
    for k in pairs(shell.paper.prepare_options) do names[#names + 1] = k end
    table.sort(names)
  elseif name:find("^models%.") then
    names = ({ ["models.threshold"] = { "chi_c", "below", "above", "band", "quantity", "name", "reversible" },
      ["models.model1"] = { "chi_c", "K_low" }, ["models.model2"] = { "chi_c", "K_low", "band" },
      ["models.model3"] = { "chi_c", "K_low", "K_high", "band" } })[name]
  end
  local base, base_err = try(function() return f(make({})) end)
  if base ~= "accepted" then print("#   " .. tostring(base_err)) end
  T.ok(base == "accepted", ("%s: the valid call runs"):format(name))
  local bad, refused = nil, 0
  for _, k in ipairs(names) do
    for _, v in ipairs(WRONG) do
      local how, why = try(function() return f(make({ [k] = v })) end)
      if how == "refused" then refused = refused + 1 end
      if how == "bad" and not bad then bad = ("%s = %s: %s"):format(k, util.describe(v), why) end
      -- an option the function reads is one it knows
      if how == "refused" and why:find("unknown option", 1, true) and not bad then
        bad = ("%s = %s: %s"):format(k, util.describe(v), why)
      end
    end
  end
  if bad then print("#   " .. bad) end
  T.ok(not bad and refused > 0, ("%s: %d options set wrong are refused in one line (%d refusals)"):format(name,
    #names, refused))
  -- an option it does not know is refused, not left to its default: a
  -- made-up name, each name it reads with a letter more (a slip: named in
  -- "did you mean"), and a positional entry. paper.run's table is a
  -- script's arguments, which carry the script's own names too.
  if name ~= "paper.run" then
    local typos = { { "zzz_made_up", "unknown option 'zzz_made_up' (it takes " } }
    for _, k in ipairs(names) do
      if #k >= 3 then typos[#typos + 1] = { k .. "x", ("unknown option '%sx' (did you mean '%s'?"):format(k, k) } end
    end
    local wrong = nil
    for _, ty in ipairs(typos) do
      local how, why = try(function() return f(make({ [ty[1]] = 1 })) end)
      if not (how == "refused" and why:find(name .. ": " .. ty[2], 1, true)) and not wrong then
        wrong = ("%s: %s %s"):format(ty[1], how, tostring(why))
      end
    end
    local how, why = try(function() return f(make({ [1] = "x" })) end)
    if not (how == "refused" and why:find(name .. ": an option's key must be a name", 1, true)) and not wrong then
      wrong = ("[1]: %s %s"):format(how, tostring(why))
    end
    if wrong then print("#   " .. wrong) end
    T.ok(not wrong, ("%s: %d unknown options are refused, naming the one meant"):format(name, #typos + 1))
  end
end

-- ---- 3. the message: what, where, and the exit status ----
local ok, e = pcall(shell.plot.shape, s, 42)
T.ok(not ok and util.is_error(e) and e.usage and e.exit == 2, "a wrong argument is a usage error (exit status 2)")
T.ok(tostring(e):find("^[^\n]*test_arguments%.lua:%d+: plot%.shape: out must be a non%-empty string %(got number 42%)$") ~= nil,
  "the message names the script's line, the function, the argument and what it got: " .. tostring(e))
ok, e = pcall(shell.sweep.run, { script = "x.lua", points = { 7 } })
T.ok(not ok and tostring(e):find("sweep.run: point 1 must be a table (got number 7)", 1, true) ~= nil,
  "sweep.run names the bad point: " .. tostring(e))
ok, e = pcall(shell.paper.run, "m", shell.models.model1(), { dt = "small" })
T.ok(not ok and tostring(e):find("argument dt: a number is expected (got string \"small\")", 1, true) ~= nil,
  "paper.run names a standard argument of the wrong type: " .. tostring(e))

-- a frames file cut short or changed by hand: one line naming the frame
local w = shell.plot.frame_writer(file("fr.txt"), s)
w:add(fr); w:add(fr); w:close()
local text = T.read(file("fr.txt"))
local cuts = 0
for _, cut in ipairs { #text - 1, #text - #fr.st - 2, math.floor(#text * 0.6), #text // 2 + 7 } do
  util.write_file(file("cut.txt"), text:sub(1, cut))
  local rok, re = pcall(shell.plot.read_frames, file("cut.txt"))
  if rok or (util.is_error(re) and not tostring(re):find("\n")) then cuts = cuts + 1 end
end
T.ok(cuts == 4, "a frames file cut anywhere reads as fewer frames or is refused in one line")
util.write_file(file("nan.txt"), (text:gsub("\n(%-?[%d.e+-]+) ", "\nabc ", 1)))
local rok, re = pcall(shell.plot.read_frames, file("nan.txt"))
T.ok(not rok and tostring(re):find("frame 1 has a position that is not a number", 1, true) ~= nil,
  "a frames file with a position that is not a number: " .. tostring(re))

-- bisect.locate at a tolerance below the doubles' spacing stops (it looped for ever)
local r = shell.bisect.locate { eval = eval, lo = 0, hi = 1, tol = 1e-300 }
T.ok(r.precision and r.width > 0 and r.lo < 0.5 and r.hi >= 0.5 and r.rounds < 200,
  ("bisect.locate with tol = 1e-300 stops where no double lies inside (%d rounds, width %g)"):format(r.rounds, r.width))
T.ok(shell.bisect.format(r):find("no double lies inside", 1, true) ~= nil, "and says so in its line")

-- ---- 4. what an adversarial pass found beyond the sweeps above ----
-- each must be refused in one line (the library's error or the core's)
local precious = file("precious.csv")
util.write_file(precious, "precious data\n")
local nul = precious .. "\0.txt"
local huge = math.maxinteger
local found = {
  { "vtk.write_pvd with a NUL in the name", function() shell.vtk.write_pvd(nul, {}) end },
  { "vtk.write_pvd with a NUL in an entry's file", function() shell.vtk.write_pvd(file("p.pvd"), { { t = 0, file = "a\0b" } }) end },
  { "vtk.write_pvd whose entries' __len is -5", function()
    shell.vtk.write_pvd(file("p.pvd"), setmetatable({}, { __len = function() return -5 end })) end },
  { "s:write_vtk with a NUL in the name", function() s:write_vtk(nul) end },
  { "s:write_vtk with a NUL in the faces' name", function() s:write_vtk(file("w.vtp"), { faces = nul }) end },
  { "s:export with a NUL in the name", function() s:export(nul) end },
  { "s:save with a NUL in the name", function() s:save(nul) end },
  { "shell.load with a NUL in the name", function() shell.load(nul) end },
  { "vtk.series with a NUL in the prefix", function() shell.vtk.series(s, precious .. "\0", 1, { faces = false }) end },
  { "plot.series whose style would run a command", function()
    shell.plot.series { data = { columns = { t = { 1, 2 }, A = { 1, 4 } } }, y = "A", out = file("s.png"),
      with = 'lines; system "touch ' .. file("PWNED") .. '"; #' } end },
  { "a result line with a line break in a value", function() util.result_line { model = "m\nresult A=999" } end },
  { "a result line with a space in a value", function() util.result_line { model = "m x" } end },
  { "a result line with a key that is no word", function() util.result_line { [true] = 1 } end },
  { "a result line whose format returns two words", function() util.result_line({ a = 1 }, { format = function() return "1 c=3" end }) end },
  { "a CSV column name with a line break", function() shell.output.csv(file("c.csv"), { { "t\nA", "time" } }) end },
  { "a CSV column name with a comma", function() shell.output.csv(file("c.csv"), { { "x,y", "both" } }) end },
  { "a CSV column meaning with a line break", function() shell.output.csv(file("c.csv"), { { "t", "ti\nme" } }) end },
  { "a rule installed on a number", function() shell.models.model1():install(42) end },
  { "a protocol installed on a string", function() shell.protocol.constant(1):install("hello") end },
  { "a stop installed on nothing", function() shell.stop.when(function() end):install() end },
  { "a frame writer given a number", function() shell.plot.frame_writer(file("f.txt"), s):add(42) end },
  { "a VTK series written from a number", function() shell.vtk.series(s, file("vs/x"), 1):write(42) end },
  { "s.fractions called on a number", function() s.fractions(42) end },
  { "s.observe called on a number", function() s.observe(42) end },
  { "s:show with a number for its path", function() s:show(42) end },
  { "a progress line updated from a number", function() shell.progress.install(s, { force = true }):update(42) end },
  { "a progress line on a stream that is a number", function() shell.progress.install(s, { stream = 42 }) end },
  { "a progress line of width 'x'", function() shell.progress.install(s, { width = "x" }) end },
  { "stop.when every 'x'", function() shell.stop.when(function() end, "x") end },
  { "vtk.series with a trigger the core refuses", function() shell.vtk.series(s, file("vt/x"), { every = "x" }) end },
  { "a rule of an unknown quantity", function() shell.models.threshold { quantity = "bogus" } end },
  { "a rule with a negative band", function() shell.models.model2 { band = -1 } end },
  { "protocol.fn needing something unknown", function() shell.protocol.fn(function() return 0 end, { needs = { "bogus" } }) end },
  { "args choices that are a number", function() shell.args({ p = { 0.1, "x", choices = 5 } }, { "p=1" }) end },
  { "args with a parameter named by a number", function() shell.args({ p = { 0.1, "x" }, [1] = { 2, "x" } }, { "p=1" }) end },
  { "bisect.format with unsettled a number", function() shell.bisect.format { lo = 0, hi = 1, width = 1, jump = 0, unsettled = 5 } end },
  { "bisect.locate with 2^63-1 points a round", function() shell.bisect.locate { eval = eval, lo = 0, hi = 1, per_round = huge } end },
  { "bisect.locate with 10^9 points a round", function() shell.bisect.locate { eval = eval, lo = 0, hi = 1, per_round = 1000000000 } end },
  { "sweep per_run with two formats", function() shell.sweep.jobs { script = "x.lua", points = { { p = 1 } }, per_run = "%d_%d.csv" } end },
  { "sweep per_run with none", function() shell.sweep.jobs { script = "x.lua", points = { { p = 1 }, { p = 2 } }, per_run = "same.csv" } end },
  { "a sweep point keyed by true", function() shell.sweep.jobs { script = "x.lua", points = { { [true] = 1 } } } end },
  { "a sweep point keyed by a number", function() shell.sweep.jobs { script = "x.lua", points = { { p = 1, [2] = 3 } } } end },
  { "checkpoint objects keyed by tables", function() shell.checkpoint.save(s, file("c.ckpt"), { [{}] = {}, [{}] = {} }) end },
  { "checkpoint.every beyond 2^62 steps", function() shell.checkpoint.every(s, huge, file("e.ckpt")) end },
  { "protocol.ramp every beyond 2^62", function() shell.protocol.ramp { t0 = 0, t1 = 1, p0 = 0, p1 = 1, every = huge } end },
  { "output.record every denormal period", function() shell.output.record(s, file("r.csv"), 5e-324) end },
  { "plot.recorder with a denormal period", function() shell.plot.recorder(s, { period = 5e-324 }) end },
  { "vtk.series with a denormal period", function() shell.vtk.series(s, file("vd/x"), 5e-324) end },
  { "a frame whose topology names no vertex", function()
    shell.plot.shape({ t = 0, p = 0, A = 0, AR = 0, x = { 0, 0, 0 }, st = "0", topo = { nv = 1, ns = 1, a = {}, b = {} } }, file("f.png")) end },
  { "a frame whose vertex count overflows", function()
    local f2 = {}
    for k, v in pairs(fr) do f2[k] = v end
    f2.topo = setmetatable({ nv = (1 << 62) + 1 }, { __index = fr.topo })
    shell.plot.shape(f2, file("f.png")) end },
  { "a frame with a spring's vertex out of range", function()
    local topo = {}
    for k, v in pairs(fr.topo) do topo[k] = v end
    topo.a = { table.unpack(fr.topo.a) }
    topo.a[3] = fr.topo.nv + 5
    local f2 = {}
    for k, v in pairs(fr) do f2[k] = v end
    f2.topo = topo
    shell.plot.shape(f2, file("f.png")) end },
}
for _, c in ipairs(found) do
  local ok, e = pcall(c[2])
  T.drop_kept(e)
  local how, why = verdict(ok, e)
  if how ~= "refused" then print("#   " .. tostring(why or "accepted")) end
  T.ok(how == "refused", c[1] .. ": refused in one line" .. (how == "refused" and (": " .. tostring(e):gsub("^.-: ", "", 1)) or ""))
end
-- the usual slip, obj.method(...) for obj:method(...), on every object
-- the library returns: refused in one line naming the method
do
  local g = shell.globe { ntheta = 5, nphi = 6 }
  local objects = {
    rec = shell.output.csv(file("o1.csv"), { { "t", "time" } }),
    record = shell.output.record(g, file("o2.csv")),
    frames = shell.plot.frame_writer(file("fw.txt"), g),
    record_frames = shell.plot.record_frames(g, file("rf.txt"), 1),
    recorder = shell.plot.recorder(g),
    series = shell.vtk.series(g, file("vc/x"), 1),
    progress = shell.progress.install(g, { force = true, stream = io.open(file("pr.txt"), "w") }),
    rule = shell.models.model1(), protocol = shell.protocol.constant(0.1), stop = shell.stop.when(function() end),
    handle = select(2, shell.checkpoint.every(g, 10, file("ev.ckpt"))),
  }
  local names = {}
  for k in pairs(objects) do names[#names + 1] = k end
  table.sort(names)
  for _, k in ipairs(names) do
    local obj, bad, n = objects[k], nil, 0
    for m, fn in pairs(obj) do
      if type(fn) == "function" and m ~= "update" or (m == "update" and k == "progress") then
        n = n + 1
        for _, wrong in ipairs { 42, g } do
          local how, why = try(function() return fn(wrong) end)
          if how ~= "refused" and not bad then bad = ("%s.%s(%s): %s"):format(k, m, util.describe(wrong), tostring(why or how)) end
        end
      end
    end
    if bad then print("#   " .. bad) end
    T.ok(not bad and n > 0, ("%s: its %d methods called without their object are refused in one line"):format(k, n))
  end
  for _, k in ipairs { "rec", "frames" } do objects[k]:abort() end
end
T.ok(T.read(precious) == "precious data\n" and T.read(file("PWNED")) == nil,
  "no file named before a NUL was touched, and no command ran")
-- protocol.table reads its points once: a __len that says more holds nothing the hook walks
do
  local pts = setmetatable({ { 0, 0.1 } }, { __len = function() return 10 end })
  local g = shell.globe { ntheta = 5, nphi = 6 }
  shell.protocol.table(pts):install(g)
  local ok, e = pcall(g.run, g, { max_steps = 3, steady = false })
  T.ok(ok and g.pressure == 0.1, "protocol.table with a lying __len runs on its copy: " .. tostring(e))
end

-- ---- the shell's own fields, views, globe{} and run{}: every wrong value ----
-- is a usage error too (one line, exit 2, at the script's line). They were
-- plain errors, a traceback and exit 1, beside the usage errors of the same
-- calls: s:run{vtol=0} exit 2 but s:run{settle=-1} exit 1, globe{dt=0} 2
-- but globe{R=0} 1, s.presure read 2 but written 1.
do
  local g = shell.globe { ntheta = 5, nphi = 6 }
  local mt = debug.getmetatable(g)
  local function usage(fn) -- true when fn raises a usage error of one line at this file's line
    local ok, e = pcall(fn)
    if ok then return false, "accepted" end
    local m = tostring(e)
    return util.is_error(e) and e.usage == true and e.exit == 2 and not m:find("\n")
      and m:find("^tests/test_arguments%.lua:%d+: ") ~= nil, m
  end
  local function each(what, cases) -- cases: {label, fn}; one ok for the lot
    local bad
    for _, c in ipairs(cases) do
      local good, m = usage(c[2])
      if not good and not bad then bad = c[1] .. ": " .. util.printable(m) end
    end
    if bad then print("#   " .. bad) end
    T.ok(not bad, ("%s: %d wrong values, each a usage error in one line"):format(what, #cases))
  end
  local WRONG = { 0 / 0, math.huge, -math.huge, -1, 0, 1.5, 2 ^ 63, "x", {}, true, print }
  -- every writable field, found in the metatable's setters: each value it
  -- refuses (a value it takes, -1 for t, is set back)
  local fields, cases = {}, {}
  for k in pairs(mt.set) do fields[#fields + 1] = k end
  table.sort(fields)
  for _, k in ipairs(fields) do
    local refused = 0
    for _, v in ipairs(WRONG) do
      local before = g[k]
      if pcall(function() g[k] = v end) then g[k] = before
      else
        refused = refused + 1
        cases[#cases + 1] = { ("s.%s = %s"):format(k, util.describe(v)), function() g[k] = v end }
      end
    end
    T.ok(refused >= 3, ("s.%s refuses %d of the wrong values"):format(k, refused))
  end
  T.ok(#fields >= 14, ("the writable fields are found (%d)"):format(#fields))
  each("the writable fields", cases)
  -- the read-only fields and names that are none
  cases = {}
  for k, v in pairs(mt.get) do
    if not mt.set[k] then cases[#cases + 1] = { "s." .. k .. " = 1", function() g[k] = 1 end } end
  end
  cases[#cases + 1] = { "s.presure = 1", function() g.presure = 1 end }
  cases[#cases + 1] = { "s[1] = 1", function() g[1] = 1 end }
  each("read-only and unknown fields written", cases)
  -- every view (the getters that are view numbers): indices out of range or
  -- not integers, read and written; the writable ones given wrong values
  cases = {}
  local views = 0
  for k, f in pairs(mt.get) do
    if math.type(f) == "integer" then
      views = views + 1
      local w = g[k]
      for _, i in ipairs { 0, -1, #w + 1, (1 << 32) + 1, math.mininteger, 1.5, "x", 0 / 0 } do
        cases[#cases + 1] = { ("%s[%s] = 1"):format(k, util.describe(i)), function() w[i] = 1 end }
        if math.type(i) ~= "integer" then
          cases[#cases + 1] = { ("%s[%s] read"):format(k, util.describe(i)), function() return w[i] end }
        end
      end
      for _, v in ipairs { 0 / 0, -1, math.huge, "x", {}, { 0, 0, 1 / 0 }, { 0, "a", 0 }, print } do
        cases[#cases + 1] = { ("%s[1] = %s"):format(k, util.describe(v)), function() w[1] = v end }
      end
    end
  end
  T.ok(views >= 15, ("the views are found (%d)"):format(views))
  each("views", cases)
  -- globe{}: each option at its edges
  cases = {}
  local GLOBE = { R = { 0, -1, 1e31, 1e-31, 0 / 0, math.huge }, ntheta = { 2, 2001, 4.5, 1e12, 0 / 0, math.mininteger },
    nphi = { 3, 2, 4002, 1e12, 0 / 0 }, dt = { 0, -1, 1e-320, 0 / 0 }, zeta = { -1, math.huge, 0 / 0 }, m = { 0, -1 },
    integrator = { "x", 1 }, threads = { 0, 257, 1.5, "x" }, angle = { "x", 1 }, symmetry = { "x", 1 },
    fix_drift = { 1, "x" } }
  for k, vs in pairs(GLOBE) do
    for _, v in ipairs(vs) do
      cases[#cases + 1] = { ("globe{%s = %s}"):format(k, util.describe(v)), function() shell.globe { [k] = v } end }
    end
  end
  cases[#cases + 1] = { "globe{ntheta = 2000, nphi = 4000}", function() shell.globe { ntheta = 2000, nphi = 4000 } end }
  each("globe{}", cases)
  -- run{} and step()
  cases = {}
  local RUN = { tmax = { 0 / 0 }, duration = { -1, math.huge, 0 / 0 }, max_steps = { -1, 1.5, 2 ^ 63, 0 / 0 },
    settle = { -1, 0 / 0, math.huge }, check_every = { 0, 1.5, 2 ^ 40 }, vtol = { 0, -1, 0 / 0 } }
  for k, vs in pairs(RUN) do
    for _, v in ipairs(vs) do
      cases[#cases + 1] = { ("run{%s = %s}"):format(k, util.describe(v)), function() g:run { tmax = 1, [k] = v } end }
    end
  end
  cases[#cases + 1] = { "run{steady = false}", function() g:run { steady = false } end }
  cases[#cases + 1] = { "step(-1)", function() g:step(-1) end }
  each("run{} and step()", cases)
  -- the other methods' arguments: numerics, relax, stability, nudge,
  -- write_vtk, write_pvd, spectrum, remove, set_budget and a hook's needs
  -- (plain errors, a traceback and exit 1, before)
  cases = {}
  local NUMERICS = { samples = { 0, 1.5, 1001, 0 / 0 }, locate = { 1, "x" } }
  for k, vs in pairs(NUMERICS) do
    for _, v in ipairs(vs) do
      cases[#cases + 1] = { ("numerics{%s = %s}"):format(k, util.describe(v)), function() g:numerics { [k] = v } end }
    end
  end
  local RELAX = { ftol = { 0, -1, 0 / 0, math.huge }, max_iter = { 0, 1.5, 1e16, 0 / 0 } }
  for k, vs in pairs(RELAX) do
    for _, v in ipairs(vs) do
      cases[#cases + 1] = { ("relax{%s = %s}"):format(k, util.describe(v)), function() g:relax { [k] = v } end }
    end
  end
  cases[#cases + 1] = { "stability{method = 'x'}", function() g:stability { method = "x" } end }
  cases[#cases + 1] = { "stability{vector = 1}", function() g:stability { vector = 1 } end }
  local field, short = {}, { { 0, 0, 0 } }
  for i = 1, g.nv do field[i] = { 0, 0, 1 } end
  local holed, big = {}, {}
  for i = 1, g.nv do big[i] = { 0, 0, 2 } end
  for i = 1, g.nv do holed[i] = i == 2 and { 0, 0 / 0, 0 } or { 0, 0, 1 } end
  for _, c in ipairs { { "nudge(short field)", short, 1 }, { "nudge(amplitude nan)", field, 0 / 0 },
    { "nudge(amplitude inf)", field, math.huge }, { "nudge(a NaN vertex)", holed, 1 },
    { "nudge(overflowing amplitude)", big, 1.7e308 } } do
    cases[#cases + 1] = { c[1], function() g:nudge(c[2], c[3]) end }
  end
  local out = dir .. "/vtk_args.vtp"
  for _, c in ipairs { { "write_vtk{format = 'x'}", { format = "x" } }, { "write_vtk{faces = 1}", { faces = 1 } },
    { "write_vtk{['a b'] = field}", { ["a b"] = field } }, { "write_vtk{m = short}", { m = short } },
    { "write_vtk{m = holed}", { m = holed } }, { "write_vtk{[1] = field}", { field } },
    { "write_vtk{faces = itself}", { faces = out } } } do
    cases[#cases + 1] = { c[1], function() g:write_vtk(out, c[2]) end }
  end
  for _, c in ipairs { { "write_pvd{1}", { 1 } }, { "write_pvd{{t = 'x'}}", { { t = "x", file = "a" } } },
    { "write_pvd{{t = inf}}", { { t = math.huge, file = "a" } } }, { "write_pvd{{file = 1}}", { { t = 0, file = 1 } } },
    { "write_pvd{{part = -1}}", { { t = 0, file = "a", part = -1 } } } } do
    cases[#cases + 1] = { c[1], function() shell.vtk.write_pvd(dir .. "/args.pvd", c[2]) end }
  end
  for _, at in ipairs { 0, g.nphi + 1 } do
    cases[#cases + 1] = { ("spectrum('long', %d)"):format(at), function() g:spectrum("long", at) end }
  end
  for _, id in ipairs { 99, 1.5, "x" } do
    cases[#cases + 1] = { ("remove(%s)"):format(util.describe(id)), function() g:remove(id) end }
  end
  for _, n in ipairs { -1, 2 ^ 31, 1.5, "x" } do
    cases[#cases + 1] = { ("set_budget(%s)"):format(util.describe(n)), function() g:set_budget(n) end }
  end
  cases[#cases + 1] = { "on{needs = {'x'}}", function() g:on("after_step", function() end, { needs = { "x" } }) end }
  each("the methods' arguments", cases)
  T.ok(g.steps == 0 and not util.exists(out) and not util.exists(dir .. "/args.pvd"),
    "none of them stepped the shell or wrote a file")
end

-- ---- every file name a script gives: a string, not empty, without a NUL ----
-- A usage error in one line at the script's line, nothing written. The C
-- methods' (export, write_vtk, write_pvd) printed a traceback after their
-- line, exit 1 (s:write_vtk("") found by fuzz-sweep seed 312); a number was
-- made a string (s:save(42) wrote a file named 42); the library's own had
-- no script line ("save: a file name is required"), and plot's took ""
-- (a picture named .png).
do
  local g = shell.globe { ntheta = 5, nphi = 6 }
  local frame = shell.plot.capture(g)
  local NONE = {}
  local BAD = { "", 42, {}, true, "a\0b", NONE }
  local function usage(fn, v)
    local ok, e
    if v == NONE then ok, e = pcall(fn) else ok, e = pcall(fn, v) end
    if ok then return false, "accepted" end
    local m = tostring(type(e) == "table" and e.message or e)
    return util.is_error(e) and e.usage == true and e.exit == 2 and not m:find("\n")
      and m:find("^tests/test_arguments%.lua:%d+: ") ~= nil, m
  end
  local f = dir .. "/named"
  local calls = {
    { "s:save", function(...) g:save(...) end },
    { "shell.load", function(...) shell.load(...) end },
    { "s:export", function(...) g:export(...) end },
    { "s:write_vtk", function(...) g:write_vtk(...) end },
    { "s:write_vtk{faces=}", function(v) g:write_vtk(f .. ".vtp", { faces = v }) end, { "", "a\0b", 42, {} } },
    { "vtk.write_pvd", function(...) shell.vtk.write_pvd(..., {}) end },
    { "vtk.write_pvd's entry", function(v) shell.vtk.write_pvd(f .. ".pvd", { { t = 0, file = v } }) end, { "", "a\0b", 42, {}, true } },
    { "vtk.series", function(...) shell.vtk.series(g, ...) end },
    { "checkpoint.save", function(...) shell.checkpoint.save(g, ...) end },
    { "checkpoint.load", function(...) shell.checkpoint.load(...) end },
    { "checkpoint.every", function(...) shell.checkpoint.every(g, 5, ...) end },
    { "output.record", function(...) shell.output.record(g, ..., 1) end },
    { "output.csv", function(...) shell.output.csv(..., shell.output.series_columns) end },
    { "s:snapshot", function(...) g:snapshot(...) end },
    { "plot.figure", function(...) shell.plot.figure(..., "plot x") end },
    { "plot.shape", function(...) shell.plot.shape(frame, ...) end },
    { "plot.movie", function(...) shell.plot.movie({ frame }, ...) end },
    { "plot.movie{out=}", function(v) shell.plot.movie({ frame }, f .. "_movie", { out = v }) end, { "", 42, {}, true } },
    { "plot.series{out=}", function(v) shell.plot.series { data = { columns = { t = { 0, 1 }, A = { 1, 2 } } }, out = v } end, { "", 42, {}, true } },
    { "plot.series{csv=}", function(v) shell.plot.series { csv = v } end, { "", 42, {}, true } },
    { "plot.read_csv", function(...) shell.plot.read_csv(...) end },
    { "plot.read_frames", function(...) shell.plot.read_frames(...) end },
    { "plot.record_frames", function(...) shell.plot.record_frames(g, ..., 1) end },
  }
  local bad, n = {}, 0
  for _, c in ipairs(calls) do
    for _, v in ipairs(c[3] or BAD) do
      n = n + 1
      local good, m = usage(c[2], v)
      if not good then bad[#bad + 1] = ("%s(%s): %s"):format(c[1], v == NONE and "" or util.describe(v), util.printable(m)) end
    end
  end
  for _, b in ipairs(bad) do print("#   " .. b) end
  T.ok(#bad == 0, ("file names: %d wrong ones to %d calls, each a usage error in one line at the script's line (%d not)"):format(n,
    #calls, #bad))
  collectgarbage()
  local p = io.popen("ls -A " .. util.quote(dir)); local left = p:read("a"); p:close()
  T.ok(not left:find("named") and not left:find("^%.") and not left:find("\n%.") and g.steps == 0,
    "none of them wrote a file: " .. left:gsub("\n", " "))
end

T.ok(listing() == before, "nothing was written in the folder the test runs in")
os.execute("rm -rf -- " .. util.quote(dir))
os.exit(T.failed == 0 and 0 or 1)
