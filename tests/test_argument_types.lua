-- Every function a script can reach, given an argument of a wrong type at
-- each position: the outcome is success, a usage error (the library's
-- error object, usage = true, exit 2, one line at this file's line), or a
-- documented runtime error (a closed shell, a file that is not there) --
-- never Lua's own "bad argument #1 to 'fraction' (string expected, got no
-- value)" (a traceback, exit 1) or an "attempt to index a number value"
-- from inside the library. The functions are found by walking the shell's
-- metatable, the views', the core module, the library's modules and the
-- program's replacements of Lua's own (load, coroutine.resume, os.execute,
-- ...), so a new one is walked without being named here; a C function
-- walked needs a valid call below (ARGS), or the walk fails naming it.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local core = require "activeshell.core"
local util = shell.util

local dir = T.tmpdir()
local function file(name) return dir .. "/" .. name end
local tmp_base = (os.getenv("TMPDIR") or "/tmp"):gsub("/+$", "")

local function small() return shell.globe { ntheta = 5, nphi = 6 } end
local other = small()        -- a view of another shell: a userdata of another kind
-- a name no call can make: below a plain file (ENOTDIR), so nothing is
-- written or run there
local plain = file("plain")
util.write_file(plain, "")
local X = plain .. "/x"
local closed
do local c <close> = small(); closed = c end -- a shell its scope closed
local NONE = {}              -- the argument left out
local WRONG = { { "none", NONE }, { "nil", nil }, { "42", 42 }, { "1.5", 1.5 }, { "a string", X },
  { "true", true }, { "{}", {} }, { "a function", function() end }, { "a view", other.K },
  { "a file", io.stdout }, { "a closed shell", closed }, { "a coroutine", coroutine.create(function() end) } }

-- what a call did: "ok", "usage", "state" (a documented runtime error), or
-- "bad" and the message
local STATE = { "shell has been freed", "view of a freed shell", "during a step", "cannot open ", "cannot create folder",
  "No such file" }
local library_walk = false -- the library's functions and its objects' methods are walked
local function verdict(ok, e, unplaced)
  if ok then return "ok" end
  local m = tostring(type(e) == "table" and e.message or e)
  if m:find("\n") then return "bad", "two lines: " .. m end
  if m:find("bad argument", 1, true) or m:find("attempt to", 1, true) then
    return "bad", m
  end
  -- a wrong value taken for text: a table, function, coroutine or file
  -- quoted by its address ("cannot write table: 0x55d0 'out.csv'")
  for _, kind in ipairs { "table: 0x", "function: 0x", "thread: 0x", "userdata: 0x", "file (0x" } do
    if m:find(kind, 1, true) then return "bad", "a wrong value quoted as text: " .. m end
  end
  -- a wrong argument's refusal passed on as another kind of error (exit 1)
  if m:find("argument #%d+ %(") and not (type(e) == "table" and e.usage) then return "bad", "not a usage error: " .. m end
  if util.is_error(e) and e.usage == true and e.exit == 2 then
    -- at the script's line (the library's util.usage, a bad combination
    -- of arguments, has none, by its contract), never at the library's
    local placed = m:find("^test_argument_types%.lua:%d+: ") or m:find("^tests/test_argument_types%.lua:%d+: ")
    if not placed and not (unplaced and not m:find("^[^ ]*%.lua:%d+: ")) then return "bad", "not at the script's line: " .. m end
    return "usage", m
  end
  -- an input's or output's failure (exit 1): the library's error, or the core's
  if (util.is_error(e) or type(e) == "table") and not e.usage and e.exit == 1 then return "state", m end
  -- a closed shell given to the library is the script's mistake, refused
  -- at its line (util.check's "shell"), not the core's "shell has been
  -- freed" at the library's line
  if library_walk and m:find("shell has been freed", 1, true) then return "bad", "a closed shell not refused as one: " .. m end
  for _, p in ipairs(STATE) do if m:find(p, 1, true) then return "state", m end end
  return "bad", m
end

-- what an accepted call may leave: a temporary file or folder, a hook
-- observer, the interrupt flag
local function tidy(...)
  for i = 1, select("#", ...) do
    local v = select(i, ...)
    -- (an owner object, {path = name}: core.temp_file's and temp_dir's
    -- with a table for the owner's metatable)
    if type(v) == "table" and type(rawget(v, "path")) == "string" then v = rawget(v, "path") end
    local name = type(v) == "string" and v:sub(1, #tmp_base + 1) == tmp_base .. "/" and v:sub(#tmp_base + 2)
    -- core.temp_dir's, core.temp_file's, os.tmpname's (a name under
    -- TMPDIR and nothing else: the scratch folder is there too)
    if name and (name:find("^activeshell[.-][%w_.-]*$") or name:find("^lua_%w+$")) then core.remove_tree(v) end
  end
  core.on_run(nil)
  core.after_run(nil) -- (stop.lua's, set again by nothing here: its warnings are not this test's)
  core.interrupt(false)
end

local quiet = io.output()
local lib_usage_unplaced = false -- the library's walk: util.usage's unplaced errors are its contract
local real_print = print
local function call(fn, args, n)
  io.output(file("stdout.txt"))
  print = function() end -- (s:show prints its picture's name)
  local r = table.pack(pcall(fn, table.unpack(args, 1, n)))
  print = real_print
  io.output(quiet)
  if r[1] then tidy(table.unpack(r, 2, r.n)) else tidy(); T.drop_kept(r[2]) end
  return verdict(r[1], r[2], lib_usage_unplaced)
end

-- walks f: its valid arguments (a list, or a function of a fresh shell
-- returning one, the shell first for a method), each position from `from`
-- (1) up to one past them (or npos) given each wrong value in turn, the
-- others valid; returns the first bad outcome and the counts
local function walk(name, f, valid, npos, from)
  local bad, counts = nil, { ok = 0, usage = 0, state = 0, bad = 0 }
  local function fresh() return type(valid) == "function" and valid(small()) or { table.unpack(valid) } end
  local len = #fresh()
  for pos = from or 1, npos or len + 1 do
    for _, w in ipairs(WRONG) do
      local args, n = fresh(), math.max(len, pos)
      if w[2] == NONE then n = pos - 1 else args[pos] = w[2] end
      if w[2] ~= NONE or pos > len then
        local how, why = call(f, args, n)
        counts[how] = counts[how] + 1
        if how == "bad" and not bad then bad = ("%s: argument %d = %s: %s"):format(name, pos, w[1], why) end
      end
    end
  end
  return bad, counts
end

local function report(what, bads, total, counts)
  for _, b in ipairs(bads) do print("#   " .. util.printable(b)) end
  T.ok(#bads == 0, ("%s: %d functions, each argument given %d wrong types: %d ok, %d usage errors, %d state errors, %d bad")
    :format(what, total, #WRONG, counts.ok, counts.usage, counts.state, counts.bad))
end

-- ---- the C functions: valid calls to walk from ----
local ckpt = file("c.ckpt")
small():save(ckpt)
local lua_file = file("chunk.lua")
util.write_file(lua_file, "return 1\n")
local function field(s) local f = {} for i = 1, s.nv do f[i] = { 0, 0, 1 } end return f end
local METHOD_ARGS = {
  time_reached = function(s) return { s, 0, 0 } end,
  fraction = function(s) return { s, "long" } end,
  spectrum = function(s) return { s, "long", 1 } end,
  step = function(s) return { s, 1 } end,
  run = function(s) return { s, { max_steps = 1, steady = false } } end,
  on = function(s) return { s, "after_step", function() end, { every = 1 } } end,
  watch = function(s) return { s, { threshold = 0, fn = function() end } } end,
  remove = function(s) return { s, s:on("after_step", function() end) } end,
  position = function(s) return { s, 1 } end,
  nudge = function(s) return { s, field(s), 0 } end,
  numerics = function(s) return { s, { rtol = 1e-6 } } end,
  relax = function(s) return { s, { max_iter = 1 } } end,
  stability = function(s) return { s, { method = "full" } } end,
  export = function(s) return { s, file("e.csv") } end,
  write_vtk = function(s) return { s, file("w.vtp"), { faces = false } } end,
  set_budget = function(s) return { s, 1000 } end,
  save = function(s) return { s, file("s.ckpt"), "extra" } end,
  snapshot = function(s) return { s, file("snap.ckpt") } end,
  show = function(s) return { s, file("show.png") } end,
  plot = function(s) return { s, file("plot.png") } end,
}
local CORE_ARGS = {
  file_id = { file("x") }, find_program = { "sh" }, fnv1a = { "abc", 1 }, fsync = { ckpt },
  globe = { { ntheta = 5, nphi = 6 } }, interrupt = { false }, is_closed_shell = { 1 }, isatty = { 2 }, kill = { 1 << 30, "0" },
  kinds = { ckpt, ckpt }, link_refused = { ckpt }, load = { ckpt }, lock = { file("l.tmp") }, max_threads = {}, mkdir = { file("m/n") },
  nearest = { "ab", { "abc" } }, now = {}, on_run = { function() end }, after_run = { function() end }, remove_tree = { file("rt") },
  replace = { file("r.txt"), "text", false }, stale_temp_dirs = {}, temp_dir = {}, temp_dir_keep = { file("k") },
  temp_file = { ".x" }, temp_file_forget = { file("tf") }, write_pvd = { file("p.pvd"), {} },
}

local bads, total, counts = {}, 0, { ok = 0, usage = 0, state = 0, bad = 0 }
local function add(name, f, valid, npos, from)
  total = total + 1
  local bad, c = walk(name, f, valid, npos, from)
  for k, v in pairs(c) do counts[k] = counts[k] + v end
  if bad then bads[#bads + 1] = bad end
end
local function sorted(t)
  local ks = {}
  for k, v in pairs(t) do if type(v) == "function" then ks[#ks + 1] = k end end
  table.sort(ks)
  return ks
end

-- the shell's methods: each argument after the shell, and the shell
-- itself (a wrong object, a closed shell)
local mt = debug.getmetatable(small())
local unlisted = {}
for _, k in ipairs(sorted(mt.methods)) do
  local f = mt.methods[k]
  local valid = METHOD_ARGS[k]
  local info = debug.getinfo(f, "Su")
  if not valid and ((info.what == "C" and info.nparams == 0) or (info.what == "Lua" and info.nparams == 1 and not info.isvararg)) then
    valid = function(s) return { s } end -- a method of its shell alone (a C one that takes more is listed above)
  end
  if not valid then unlisted[#unlisted + 1] = k else add("s:" .. k, f, valid) end
end
T.ok(#unlisted == 0, "every method has a valid call to walk from: " .. table.concat(unlisted, ", "))
-- the shell's metamethods, getters and setters, given a wrong shell
for _, group in ipairs { { "", mt }, { "get.", mt.get }, { "set.", mt.set } } do
  for _, k in ipairs(sorted(group[2])) do
    if k ~= "__gc" then add("shell " .. group[1] .. k, group[2][k], { small(), "dt", 1 }) end
  end
end
-- a view's metamethods: a wrong view, index and value
local vmt = debug.getmetatable(other.K)
for _, k in ipairs(sorted(vmt)) do add("view " .. k, vmt[k], function(s) return { s.K, 1, 1 } end) end
-- the core module's functions, and the module table's own C ones
local missing = {}
for _, k in ipairs(sorted(core)) do
  if CORE_ARGS[k] then add("core." .. k, core[k], CORE_ARGS[k]) else missing[#missing + 1] = k end
end
T.ok(#missing == 0, "every core function has a valid call to walk from: " .. table.concat(missing, ", "))
for _, k in ipairs(sorted(shell)) do
  if debug.getinfo(shell[k], "S").what == "C" and CORE_ARGS[k] then add("shell." .. k, shell[k], CORE_ARGS[k]) end
end
-- the program's own versions of Lua's functions
local lock_mt = debug.getmetatable(core.lock(file("lk.tmp")))
local function stats(s) return select(2, s:run { max_steps = 1, steady = false }) end
local APP = {
  { "load", load, { "return 1", "=chunk", "t", {} } },
  { "loadfile", loadfile, { lua_file, "t", {} } },
  { "dofile", dofile, { lua_file } },
  { "require's Lua searcher", package.searchers[2], { "no_such_module_here" } },
  { "coroutine.resume", coroutine.resume, function() return { coroutine.create(function() end) } end },
  { "coroutine.wrap", coroutine.wrap, { function() end } },
  { "os.execute", os.execute, { "true" } },
  { "os.tmpname", os.tmpname, {} },
  { "the REPL's completion", ACTIVESHELL_COMPLETE, { "s:" } },
  { "a run's statistics' __tostring", debug.getmetatable(stats(small())).__tostring, function(s) return { stats(s) } end },
  { "lock:release", lock_mt.__index.release, function() return { core.lock(file("l1.tmp")) } end },
  { "lock:truncate", lock_mt.__index.truncate, function() return { core.lock(file("l2.tmp")), 0 } end },
  { "lock:remove", lock_mt.__index.remove, function() return { core.lock(file("l3.tmp")), file("l3.tmp") } end },
}
for _, a in ipairs(APP) do
  T.ok(type(a[2]) == "function", a[1] .. " is there")
  if a[2] then add(a[1], a[2], a[3]) end
end
report("the C functions", bads, total, counts)
T.ok(total > 100 and counts.usage > 1000, ("the walk reached them (%d functions, %d usage errors)"):format(total, counts.usage))

-- ---- the library's public functions (Lua): each of their first 3
-- arguments given each wrong type, the others left out; and each one that
-- takes two or more, at each argument with the others valid ----
bads, total, counts = {}, 0, { ok = 0, usage = 0, state = 0, bad = 0 }
lib_usage_unplaced = true
library_walk = true
local fr = shell.plot.capture(small())
local rows = { { p = 1, A = 1, AR = 1 }, { p = 2, A = 2, AR = 1 } }
local saved = file("lib.ckpt")
shell.checkpoint.save(small(), saved, {})
local LIB_ARGS = {
  ["protocol.fn"] = { function() return 0 end, {} },
  ["protocol.drive"] = function(s) return { s, shell.protocol.staircase { ps = { 0.1 } } } end,
  ["protocol.undrive"] = function(s) return { s, {} } end,
  ["protocol.restore"] = function(s) return { s, {} } end,
  ["protocol.run"] = function(s) return { s, { tmax = s.t + 2 * s.dt } } end,
  ["protocol.running"] = function(s) return { s } end,
  ["protocol.steady_due"] = function(s) return { s } end,
  ["protocol.describe"] = function(s) return { s } end,
  ["protocol.states"] = function(s) return { s } end,
  ["protocol.outputs"] = function(s) return { s } end,
  ["protocol.resumed"] = function(s) return { s, 0 } end,
  ["protocol.step"] = { 0, 1 },
  ["protocol.table"] = { { { 0, 1 } }, {} },
  ["stop.area_outside"] = { 0, 100, 1 },
  ["stop.when"] = { function() end, 1, "n" },
  ["output.csv"] = { file("o.csv"), { { "t", "time" } }, {} },
  ["output.record"] = function(s) return { s, file("r.csv"), 1 } end,
  ["output.unlike_record"] = { "text", { bytes = 0, fnv = "0" } },
  ["output.write_rows"] = { file("w.csv"), rows, { "p", "A" } },
  ["output.state_fields"] = function(s) return { s, { status = "steady" } } end,
  ["output.result"] = function(s) return { s, { status = "steady" } } end,
  ["paper.add_stability"] = function(s) return { s, {} } end,
  ["paper.args"] = { {}, {} },
  ["paper.first_mark"] = function(s) return { s, 1, 0 } end,
  ["checkpoint.every"] = function(s) return { s, 10, file("e.ckpt"), {} } end,
  ["checkpoint.load"] = { saved, {}, {} },
  ["checkpoint.save"] = function(s) return { s, file("cs.ckpt"), {} } end,
  ["checkpoint.save_file"] = function(s) return { s, file("sf.ckpt"), "x" } end,
  ["checkpoint.unsaveable"] = { {}, "x" },
  ["util.check_input"] = { lua_file, "input" },
  ["util.check_output"] = { file("out.txt"), "output" },
  ["util.check_path"] = { file("p"), "what" },
  ["util.hold"] = { file("h.txt"), "what" },
  ["util.kinds"] = { lua_file, lua_file },
  ["util.nearest"] = { "ab", { "abc" } },
  ["util.open"] = { file("u.txt"), {} },
  ["util.options"] = { "f", {}, { a = "number?" } },
  ["util.read_file"] = { lua_file, "x" },
  ["util.result_line"] = { { a = 1 }, {} },
  ["util.strict_options"] = { "f", {}, { a = "number?" } },
  ["util.write_file"] = { file("wf.txt"), "text", {} },
  ["sweep.range"] = { 0, 1, 0.5 },
  ["sweep.columns"] = { rows, { { p = 1 }, { p = 2 } } },
  ["sweep.write_csv"] = { file("sw.csv"), rows, { "p", "A" } },
  ["sweep.write_jobs"] = { { script = "x.lua", points = { { p = 1 } } }, file("jobs.txt") },
  ["vtk.series"] = function(s) return { s, file("vt/x"), 1, {} } end,
  ["progress.auto"] = function(s) return { s, 1, 1e-3 } end,
  ["progress.install"] = function(s) return { s, { force = true, stream = io.open(file("pr.txt"), "w") } } end,
  ["plot.bounds"] = { { fr }, {} },
  ["plot.capture"] = function(s) return { s, {} } end,
  ["plot.figure"] = { file("fig.png"), "plot x", {} },
  ["plot.frame_writer"] = function(s) return { file("fw.txt"), s } end,
  ["plot.movie"] = { { fr }, file("mv"), {} },
  ["plot.plot_method"] = function(s)
    return { s, { data = { columns = { t = { 1, 2 }, A = { 1, 2 } } }, y = "A", out = file("pm.png") } } end,
  ["plot.series"] = { { data = { columns = { t = { 1, 2 }, A = { 1, 2 } } }, y = "A", out = file("ps.png") } },
  ["plot.record_frames"] = function(s) return { s, file("rf.txt"), 1 } end,
  ["plot.recorder"] = function(s) return { s, {} } end,
  ["plot.shape"] = { fr, file("sh.png"), {} },
  ["plot.snapshot"] = function(s) return { s, file("sn.png"), {} } end,
  ["plot.topology_of"] = { 5, 6 },
  ["plot.wire"] = { fr, file("w.dat"), {} },
  ["plot.write_csv"] = { file("pc.csv"), { t = { 1, 2 } }, { "t" } },
  ["bisect.distance"] = { { A = 1 }, { A = 2 }, { "A" } },
  ["bisect.jumps"] = { rows, {} },
}
-- taking two or more, but walked only with the others left out (below):
-- they raise, or pass on what they are given, by design; or they run a
-- whole model (paper.run, whose options test_arguments.lua sets wrong)
local NOT_WALKED = { ["util.check"] = true, ["util.colon"] = true, ["util.error"] = true, ["util.usage"] = true,
  ["util.misuse"] = true, ["util.passed_on"] = true, ["util.tidy"] = true, ["paper.run"] = true }
local MODULES = { "args", "protocol", "stop", "models", "output", "paper", "checkpoint", "util", "sweep", "vtk", "help",
  "progress", "plot", "bisect" }
-- util.error, util.usage and util.misuse raise by design
local SKIP = { ["util.error"] = true, ["util.usage"] = true, ["util.misuse"] = true, ["util.interrupted"] = true }
for _, mn in ipairs(MODULES) do
  local m = shell[mn]
  if type(m) == "function" then add(mn, m, {}, 3)
  else
    for _, k in ipairs(sorted(m)) do
      if not SKIP[mn .. "." .. k] then add(mn .. "." .. k, m[k], {}, 3) end
    end
  end
end
report("the library's functions, their first 3 arguments alone", bads, total, counts)
bads, total, counts = {}, 0, { ok = 0, usage = 0, state = 0, bad = 0 }
local unwalked, invalid = {}, {}
for _, mn in ipairs(MODULES) do
  local m = shell[mn]
  for _, k in ipairs(type(m) == "table" and sorted(m) or {}) do
    local name, info = mn .. "." .. k, debug.getinfo(m[k], "u")
    local valid = LIB_ARGS[name]
    if valid then
      local args = type(valid) == "function" and valid(small()) or valid
      local how, why = call(m[k], args, #args)
      if how ~= "ok" then invalid[#invalid + 1] = name .. ": " .. tostring(why) end
      add(name, m[k], valid)
    elseif (info.nparams >= 2 or info.isvararg) and not NOT_WALKED[name] and debug.getinfo(m[k], "S").what == "Lua" then
      unwalked[#unwalked + 1] = name
    end
  end
end
for _, b in ipairs(invalid) do print("#   " .. util.printable(b)) end
T.ok(#invalid == 0, "each valid call to walk from runs")
T.ok(#unwalked == 0, "every library function of two or more arguments has a valid call to walk from: " .. table.concat(unwalked, ", "))
report("the library's functions, each argument with the others valid", bads, total, counts)
T.ok(total >= 50, ("the library's functions walked with valid calls (%d)"):format(total))
-- the file's role in a message (util.hold's what): a string, or nil for "output"
do
  local held = util.hold(file("held.txt"))
  local ok, e = pcall(util.hold, file("held.txt"))
  T.ok(not ok and tostring(e):find("cannot write output '", 1, true) ~= nil,
    "util.hold without what names the file an output: " .. tostring(e))
  held:close()
  ok, e = pcall(util.hold, file("held.txt"), {})
  T.ok(not ok and e.usage and tostring(e):find("util.hold: what must be a string naming the file (got table)", 1, true) ~= nil,
    "util.hold with a table for what: " .. tostring(e))
end
lib_usage_unplaced = false

-- ---- the methods of the objects the library returns (recorders, writers,
-- series, progress lines, rules, protocols, stops, handles): each of their
-- first 2 arguments after the object, a fresh object each call (the object
-- itself wrong: test_arguments.lua's colon checks) ----
bads, total, counts = {}, 0, { ok = 0, usage = 0, state = 0, bad = 0 }
local made = 0
local function name(stem) made = made + 1; return file(stem .. made) end
local OBJECTS = {
  csv = function() return shell.output.csv(name("o") .. ".csv", { { "t", "time" } }) end,
  record = function(g) return shell.output.record(g, name("r") .. ".csv") end,
  frame_writer = function(g) return shell.plot.frame_writer(name("fw"), g) end,
  record_frames = function(g) return shell.plot.record_frames(g, name("rf"), 1) end,
  recorder = function(g) return shell.plot.recorder(g) end,
  series = function(g) return shell.vtk.series(g, name("vc") .. "/x", 1) end,
  progress = function(g) return shell.progress.install(g, { force = true, stream = io.open(name("pr"), "w") }) end,
  rule = function() return shell.models.model1() end,
  protocol = function() return shell.protocol.constant(0.1) end,
  staircase = function() return shell.protocol.staircase { ps = { 0.1, 0.2 }, hold = 1 } end,
  stop = function() return shell.stop.when(function() end) end,
  handle = function(g) return select(2, shell.checkpoint.every(g, 10, name("ev") .. ".ckpt")) end,
}
for _, kind in ipairs(sorted(OBJECTS)) do
  local proto = OBJECTS[kind](small())
  local methods = {}
  for k, v in pairs(proto) do if type(v) == "function" then methods[k] = v end end
  local mt = getmetatable(proto)
  if type(mt) == "table" and type(mt.__index) == "table" then
    for k, v in pairs(mt.__index) do if type(v) == "function" then methods[k] = methods[k] or v end end
  end
  for _, m in ipairs(sorted(methods)) do
    add(kind .. ":" .. m, function(obj, ...) return obj[m](obj, ...) end,
      function(g) return { OBJECTS[kind](g) } end, 3, 2)
  end
end
report("the methods of the library's objects", bads, total, counts)
library_walk = false
T.ok(total >= 30, ("the objects' methods are found (%d)"):format(total))

-- ---- the message: one line, the script's line, the function, the argument ----
local s = small()
local ok, e = pcall(function() return s:fraction() end)
T.ok(not ok and util.is_error(e) and e.usage and e.exit == 2, "s:fraction() is a usage error (exit status 2)")
T.ok(tostring(e):find("^[^\n]*test_argument_types%.lua:%d+: fraction: argument #1 %(the spring kind%) must be a string %(got no value%)$") ~= nil,
  "it names the line, the function, the argument and what it got: " .. tostring(e))
ok, e = pcall(function() return s:position("x") end)
T.ok(tostring(e):find("position: argument #1 (the vertex) must be an integer (got string \"", 1, true) ~= nil,
  "s:position('x'): " .. tostring(e))
ok, e = pcall(function() return s:run(42) end)
T.ok(tostring(e):find("run: argument #1 (the options) must be a table (got number 42)", 1, true) ~= nil, "s:run(42): " .. tostring(e))
ok, e = pcall(function() return s:on("after_step", function() end, 7) end)
T.ok(tostring(e):find("on: argument #3 (the trigger) must be a table (got number 7)", 1, true) ~= nil,
  "arguments are counted as the script wrote them: " .. tostring(e))
ok, e = pcall(function() return debug.getmetatable(s.K).__len(s) end)
T.ok(tostring(e):find("must be an activeshell.view (got activeshell.shell)", 1, true) ~= nil,
  "a userdata of another kind is named by its kind: " .. tostring(e))
-- in a callback: the usage error reaches the top as one, as a wrong value's does
local g = small()
g:on("after_step", function() g:fraction() end)
ok, e = pcall(g.run, g, { max_steps = 2, steady = false })
T.ok(not ok and util.is_error(e) and e.usage and e.exit == 2 and tostring(e):find("argument #1 (the spring kind)", 1, true) ~= nil,
  "a wrong type inside a hook stops the run with the usage error: " .. tostring(e))
-- a closed shell given to the library: a usage error at this line naming
-- it (it was "models.lua:85: shell has been freed", a traceback, exit 1);
-- its text is "shell (closed)" (tostring raised)
ok, e = pcall(function() return shell.models.model1():install(closed) end)
T.ok(not ok and util.is_error(e) and e.usage and e.exit == 2 and tostring(e):find(
  "^[^\n]*test_argument_types%.lua:%d+: rule:install: the shell must be an open shell %(got a closed shell%)$") ~= nil,
  "rule:install(a closed shell): " .. tostring(e))
T.ok(tostring(closed) == "shell (closed)" and util.printable(closed) == "shell (closed)",
  "a closed shell's text: " .. tostring(closed))

os.execute("rm -rf -- " .. util.quote(dir))
os.exit(T.failed == 0 and 0 or 1)
