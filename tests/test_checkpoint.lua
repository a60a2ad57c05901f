-- Checkpoints from Lua: a model-1 run continued from a checkpoint is bitwise
-- the uninterrupted run (s:save / shell.load, and the checkpoint module with
-- rule state, pressure protocols and checkpoint.every inside one run), and
-- bad files and bad arguments give clear errors.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local checkpoint = shell.checkpoint

local dir = os.tmpname()
os.remove(dir)
local path = dir .. ".ckpt"

-- Positions, velocities, K, time, step, pressure, all in exact hex floats.
local function state_hash(s)
  local parts = {}
  local x, v, K = s.x, s.v, s.K
  for i = 1, s.nv do
    local p, q = x[i], v[i]
    parts[#parts + 1] = ("%a %a %a %a %a %a"):format(p[1], p[2], p[3], q[1], q[2], q[3])
  end
  for i = 1, s.ns do parts[#parts + 1] = ("%a"):format(K[i]) end
  parts[#parts + 1] = ("%a %d %a %a %d"):format(s.t, s.steps, s.pressure, s.last_switch, s.force_evals)
  return table.concat(parts, "\n")
end

local function read(p)
  local f = assert(io.open(p, "rb"))
  local d = f:read("a")
  f:close()
  return d
end

local function write(p, d)
  local f = assert(io.open(p, "wb"))
  f:write(d)
  f:close()
end

-- the swollen start, quickly: dt = 1e-2, 300 steps at p = 0.1
local prepared = shell.globe { dt = 1e-2 }
prepared.pressure = 0.1
prepared:step(300)

-- model 1's threshold: the median curvature of a passive run in the middle
-- of the stretches continued below, so that springs do cross it there
-- (and the median strain for a watch that counts crossings)
local function median(view)
  local c = {}
  for i, v in ipairs(view) do c[i] = v end
  table.sort(c)
  return c[#c // 2]
end
local CHI, STRAIN
do
  local dry = prepared:clone()
  dry:step(225)
  CHI, STRAIN = median(dry.curvature), median(dry.strain)
end
local function counter(s, box)
  s:watch { quantity = "strain", threshold = STRAIN, name = "count", fn = function(_, ids) box.n = box.n + #ids end }
end

-- 1. s:save / shell.load: N steps, save, M steps; against N, save, load in
-- a fresh shell, re-install the rule, M steps.
do
  local N, M = 150, 150
  local a = prepared:clone()
  local r1, c1 = shell.models.model1 { chi_c = CHI }, { n = 0 }
  r1:install(a)
  counter(a, c1)
  a:step(N)
  a:save(path, "extra\0bytes")
  local sw, n1 = r1.switches, c1.n
  a:step(M)
  T.ok(r1.switches > sw, ("model 1 switches springs after the checkpoint (%d more)"):format(r1.switches - sw))
  local b, extra = shell.load(path)
  T.ok(extra == "extra\0bytes", "shell.load gives back the extra string")
  T.ok(b.steps == 300 + N and b.dt == 1e-2 and b.pressure == 0.1, "step, dt and pressure come back")
  local r2, c2 = shell.models.model1 { chi_c = CHI }, { n = 0 }
  r2:install(b)
  counter(b, c2)
  b:step(M)
  T.ok(state_hash(a) == state_hash(b), "N + M steps are bitwise N steps, save, load, re-install, M steps")
  T.ok(c2.n == c1.n - n1 and c2.n > 0, ("a re-installed watch reports the same crossings (%d, %d)"):format(c2.n, c1.n - n1))
  T.ok(b:restore_watches() == 0, "watch states were applied at the first step")
  local names = {}
  for _, c in ipairs(b:stats().callbacks) do names[#names + 1] = c.name end
  T.ok(table.concat(names, ",") == "model1,count", "only the two watches remain: " .. table.concat(names, ","))
end

-- 2. One uninterrupted run with a rule, two pressure protocols (an `at`
-- step before the checkpoint, a piecewise-linear table across it) and
-- checkpoint.every; against loading its last checkpoint and going on.
local function objects()
  return {
    shell.models.model1 { chi_c = CHI },
    shell.protocol.step(3.5, 0.11), -- fired before the checkpoint; not again on load (the file's hook states)
    shell.protocol.table { { 3.0, 0.1 }, { 5.0, 0.08 }, { 6.0, 0.12 } },
  }
end
do
  local a = prepared:clone()
  local objs = objects()
  for _, o in ipairs(objs) do o:install(a) end
  checkpoint.every(a, 100, path, objs)
  a:run { max_steps = 295, steady = false } -- steps 300 .. 595, saved at 400 and 500
  local b = checkpoint.load(path, objects())
  T.ok(b.steps == 500, "the last checkpoint is at step 500 (got " .. b.steps .. ")")
  local objs2 = objects()
  b = checkpoint.load(path, objs2)
  objs2[1].excited_at_load = objs2[1].switches
  checkpoint.every(b, 100, path .. "2", objs2)
  T.ok(read(path .. "2") == read(path), "load, then checkpoint.every saves the very same file")
  os.remove(path .. "2")
  T.raises(function() checkpoint.load(path, { shell.models.model1 { chi_c = 0.2 } }) end,
    "differs from the saved one", "checkpoint.load with another rule fails")
  -- watches = false: the states wait for a watch installed after the load
  -- (a model script's setup), then s:restore_watches()
  local c = checkpoint.load(path, objects(), { watches = false })
  local extra = c:watch { threshold = 0.2, fn = function() end }
  local n, why = c:restore_watches()
  T.ok(n == nil and tostring(why):find("1 watch saved but 2 installed", 1, true),
    "load with watches = false: the states checked at s:restore_watches, not at the load (" .. tostring(why) .. ")")
  c:remove(extra)
  T.raises(function() checkpoint.load(path, objects(), { watch = false }) end, "watch", "checkpoint.load: an unknown option refused")
  b:run { max_steps = 95, steady = false }
  T.ok(b.steps == a.steps and b.t == a.t, "continued to the same step and time")
  T.ok(state_hash(a) == state_hash(b), "one run of 295 steps is bitwise its checkpoint at 200 plus 95 steps")
  T.ok(objs2[1].switches == objs[1].switches and objs[1].switches > 0,
    ("rule state comes back: switch count %d"):format(objs[1].switches))
  T.ok(objs2[1].switches > objs2[1].excited_at_load, "the rule switched springs after the load")
  T.ok(checkpoint.encode(objs2[1]:state()) == checkpoint.encode(objs[1]:state()), "the rule's memory is the same")
  -- the protocol set the pressure before the last step, at t - dt
  T.ok(math.abs(b.pressure - (0.08 + (b.t - b.dt - 5) * 0.04)) < 1e-12, "the table protocol goes on from the restored time")
end

-- 3. another rule after the load: it starts afresh (no error), and
-- s:restore_watches() says why the saved states do not apply
do
  local b = shell.load(path)
  shell.models.model1 { chi_c = 0.2 }:install(b)
  local n, msg = b:restore_watches()
  T.ok(n == nil and msg:find("differs from the saved one", 1, true), "other rule: not restored: " .. tostring(msg))
  local ok = pcall(b.step, b, 2)
  T.ok(ok, "a loaded shell runs with another rule")
end

-- 4. bad files and bad arguments
local good = read(path)
T.raises(function() shell.load(dir .. "/none.ckpt") end, "cannot open", "missing file")
write(path, good:sub(1, #good // 2))
T.raises(function() shell.load(path) end, "truncated", "truncated file")
local mid = #good // 2
write(path, good:sub(1, mid - 1) .. string.char((good:byte(mid) + 1) % 256) .. good:sub(mid + 1))
T.raises(function() shell.load(path) end, "checksum mismatch", "corrupted byte")
local next_version = good:byte(9) + 1 -- (the file's own, one past: this build's is the newest it reads)
write(path, good:sub(1, 8) .. string.char(next_version) .. "\0\0\0" .. good:sub(13))
T.raises(function() shell.load(path) end, "version " .. next_version .. " is not supported", "other format version")
write(path, "return 1\n")
T.raises(function() shell.load(path) end, "not an activeshell checkpoint", "a script is not a checkpoint")
T.raises(function() shell.load() end, "string expected", "load without a path")
T.raises(function() prepared:run() end, "run: argument #1 (the options) must be a table", "s:run still names its own bad argument")
T.raises(function() prepared:save(path, {}) end, "string expected", "extra must be a string")
T.raises(function() prepared:save(dir .. "/no/dir/c.ckpt") end, "cannot write", "unwritable path")
T.raises(function() checkpoint.save(prepared, path, { { state = function() return { f = print } end } }) end,
  "cannot save state.objects.1.f, a function", "object state with a function")
T.raises(function() checkpoint.every(prepared, 0, path) end, "positive integer", "checkpoint.every n = 0")
T.raises(function() checkpoint.every(prepared, 10, dir .. "/no/dir/c.ckpt") end, "cannot write",
  "checkpoint.every: unwritable path fails at once")
-- checkpoint.every holds PATH.lock while its saves go on (util.hold)
do
  local p2 = dir .. "-every.ckpt"
  local other = shell.globe { dt = 1e-2 }
  local _, handle = checkpoint.every(prepared, 1000, p2)
  T.raises(function() checkpoint.every(other, 1000, p2) end, "another writer is writing it",
    "checkpoint.every: a second every on the same file is refused")
  local f = io.popen(("%s -e 'shell.checkpoint.every(shell.globe{}, 10, %q)' 2>&1; echo rc=$?"):format(ACTIVESHELL_PROGRAM or "./activeshell", p2))
  local out = f:read("a"); f:close()
  T.ok(out:find("another writer is writing it", 1, true) and out:find("rc=1", 1, true),
    "checkpoint.every in another program on the same file is refused: " .. out:gsub("\n", " "))
  handle:remove()
  local ok2, h2 = pcall(checkpoint.every, other, 1000, p2)
  T.ok(ok2, "after handle:remove() the file can be given to another every: " .. tostring(ok2 or h2))
  if ok2 then select(2, checkpoint.every(other, 1000, p2 .. "x")):remove() end
  -- the hook removed by s:remove(id): the lock goes with the collected
  -- hook, and the handle's remove afterwards is harmless
  local third = shell.globe { dt = 1e-2 }
  local id3, h3 = checkpoint.every(third, 1000, p2 .. "y")
  third:remove(id3)
  collectgarbage(); collectgarbage()
  local ok3 = pcall(checkpoint.every, shell.globe { dt = 1e-2 }, 1000, p2 .. "y")
  local ok4, e4 = pcall(h3.remove, h3)
  T.ok(ok3 and ok4, ("s:remove(id) of an every's hook frees its file once collected; handle:remove() then is harmless (%s, %s)"):format(
    tostring(ok3), tostring(ok4 or e4)))
  collectgarbage()
  os.remove(p2); os.remove(p2 .. "x"); os.remove(p2 .. "y")
end
prepared:save(path)
T.raises(function() checkpoint.load(path, objects()) end, "holds no state for object 1",
  "a plain checkpoint has no rule state")
prepared:save(path, "not from the module")
T.raises(function() checkpoint.load(path) end, "not written by checkpoint.save", "foreign extra data")
T.raises(function() checkpoint.decode(checkpoint.encode { 1, 2, 3 }:sub(1, -3)) end, "malformed state data",
  "truncated state data")
T.raises(function() local t = {}; t.t = t; checkpoint.encode(t) end, "contains itself", "a cycle")
-- every truncation of a state: one message of the module, never
-- string.unpack's "data string too short" with this library's line
do
  local enc = checkpoint.encode { version = 1, objects = { { switches = 3, on = { 1, 2 }, off = { 7 } }, "s" } }
  local clean = 0
  for n = #"ASLUA1\n" + 1, #enc - 1 do
    local ok, e = pcall(checkpoint.decode, enc:sub(1, n))
    local msg = tostring(type(e) == "table" and e.message or e)
    if not ok and msg:find("^checkpoint: malformed state data") and not msg:find("%.lua:%d") then clean = clean + 1 end
  end
  T.ok(clean == #enc - 1 - #"ASLUA1\n", ("every cut state is one clean message (%d of %d)"):format(clean,
    #enc - 1 - #"ASLUA1\n"))
end
-- a forged rule state in a file: refused naming the file, the rule's
-- memory untouched (ids beyond the network and a negative count loaded)
for _, forged in ipairs {
  { { switches = 2, on = { math.maxinteger }, off = {} }, "spring ids must be integers in 1..812" },
  { { switches = 2, on = { 0 }, off = {} }, "spring ids must be integers in 1..812" },
  { { switches = -5, on = {}, off = {} }, "switches must be >= 0" },
  { "not a table", "not a saved rule state" },
} do
  prepared:save(path, checkpoint.encode { version = 1, objects = { forged[1] } })
  local rule = shell.models.model1 { chi_c = CHI }
  local ok, e = pcall(checkpoint.load, path, { rule })
  local msg = tostring(type(e) == "table" and e.message or e)
  T.ok(not ok and msg:find("checkpoint.load: '" .. path .. "': the state of object 1: rule:restore: " .. forged[2], 1, true),
    "a forged rule state is refused naming the file: " .. msg)
end
prepared:save(path, checkpoint.encode { version = 1, objects = {} }:sub(1, -2))
T.raises(function() checkpoint.load(path) end, "checkpoint.load: '" .. path .. "': malformed state data",
  "a cut state in a file is refused naming the file")

-- 5. the state encoding is exact
local v = { 0.1, -0.0, 1 / 3, math.maxinteger, math.mininteger, "a\0b", true, false, { x = { y = 2.5e-300 } },
  [1.5] = "float key", [true] = 1 }
local w = checkpoint.decode(checkpoint.encode(v))
local same = true
for i = 1, 5 do same = same and math.type(w[i]) == math.type(v[i]) and ("%a"):format(w[i]) == ("%a"):format(v[i]) end
T.ok(same and w[6] == "a\0b" and w[7] == true and w[8] == false and w[9].x.y == 2.5e-300 and w[1.5] == "float key"
  and w[true] == 1, "state encoding round trip, bit for bit")

os.remove(path)
-- A valid file (its checksum made again) with a number no run can make:
-- refused by the loader, never run (a step count near 2^63 overflowed at
-- the next step; an infinite trigger time loaded and poisoned every later
-- save)
do
  local s = shell.globe { ntheta = 4, nphi = 4, dt = 0.02 }
  s.pressure = 0.1
  s:watch { threshold = 0.2, quantity = "length", name = "w", period = 0.5, fn = function() end }
  s:run { max_steps = 100, steady = false }
  local file = os.tmpname()
  s:save(file)
  local f = io.open(file, "rb")
  local B = f:read("a")
  f:close()
  local function fnv(x) -- the header's version, size and length (format 9 on), then the payload
    local h = -3750763034362895579
    for k = 9, 24 do h = (h ~ x:byte(k)) * 0x100000001b3 end
    for k = 33, #x do h = (h ~ x:byte(k)) * 0x100000001b3 end
    return h
  end
  local function put(x, off, fmt, v) local b = string.pack(fmt, v) return x:sub(1, off) .. b .. x:sub(off + #b + 1) end
  local dt_at = B:find(string.pack("<ddd", 1, 6, 0.02), 1, true) + 15 -- 0-based offset of dt
  local step_at = dt_at + 60
  assert(string.unpack("<i8", B, step_at + 1) == 100, "the step count's place")
  local period_at = B:find(string.pack("<d", 0.5), step_at, true) -- the trigger's period; t0 is just before it
  local cases = {
    { "step = 2^63 - 1", put(B, step_at, "<i8", math.maxinteger), "time, step or pressure)" },
    { "step = 2^62 + 1", put(B, step_at, "<i8", (1 << 62) + 1), "time, step or pressure)" },
    { "dt denormal", put(B, dt_at, "<d", 1e-320), "dynamics)" },
    { "a trigger's t0 = inf", put(B, period_at - 9, "<d", math.huge), "trigger time (t0 finite" },
    { "a trigger's t0 = -inf", put(B, period_at - 9, "<d", -math.huge), "trigger time (t0 finite" },
  }
  for _, c in ipairs(cases) do
    local D = c[2]:sub(1, 24) .. string.pack("<i8", fnv(c[2])) .. c[2]:sub(33)
    local g = io.open(file, "wb")
    g:write(D)
    g:close()
    T.raises(function() shell.load(file) end, "malformed data (" .. c[3], "a checkpoint with " .. c[1] .. " is refused")
  end
  local g = io.open(file, "wb")
  g:write(B:sub(1, 24) .. string.pack("<i8", fnv(B)) .. B:sub(33))
  g:close()
  T.ok(shell.load(file).steps == 100, "the same file, its checksum made the same way, loads")
  os.remove(file)
end

-- a big state saves in time: no string is made per value for the message
-- it might need (a table of 2e6 numbers took 20 s a save), and the bytes
-- are the same
do
  local big = {}
  for i = 1, 1000 do big[i] = i + 0.5 end
  big.sub = { x = 1, y = "y", [true] = false }
  local calls, real = 0, tostring
  _G.tostring = function(...) calls = calls + 1; return real(...) end
  local ok, enc = pcall(checkpoint.encode, big)
  _G.tostring = real
  T.ok(ok and calls == 0, ("encode makes no path string per value (%d made)"):format(calls))
  local back = checkpoint.decode(enc)
  T.ok(back[1000] == 1000.5 and back.sub.y == "y" and back.sub[true] == false and checkpoint.encode(back) == enc,
    "and decodes to the same state")
  local _, e = pcall(checkpoint.encode, { a = { b = { 1, print } } })
  T.ok(tostring(e):find("cannot save state.a.b.2, a function", 1, true), "a message still names the value: " .. tostring(e))
end

-- checkpoint.unsaveable: why a value cannot be saved, found before a save
-- (paper.run's run table), at the depth it will have in the file
do
  local u = checkpoint.unsaveable
  T.ok(u({ 1, "x", { a = true } }, "v") == nil, "unsaveable: a plain table can be saved")
  T.ok((u({ f = print }, "run") or ""):find("cannot save run.f, a function", 1, true), "unsaveable names a function")
  local deep = {}; local x = deep; for _ = 1, 61 do x.n = {}; x = x.n end
  T.ok(u(deep, "d", 0) == nil and u(deep, "d", 3) ~= nil, "unsaveable counts the depth from the file's top")
  local outer = {}; local inner = { outer }
  T.ok((u(inner, "run.i", 0, { [outer] = true }) or ""):find("run.i.1 contains itself", 1, true),
    "unsaveable: a table holding one it will sit in is a cycle")
  local agree = true
  for _, extra in ipairs { 0, 1, 2, 3 } do -- deep's depth 61 + extra in { v = deep } (limit 64)
    local d = deep; for _ = 1, extra do d = { d } end
    agree = agree and pcall(checkpoint.encode, { v = d }) == (u(d, "v", 1) == nil)
  end
  T.ok(agree, "unsaveable agrees with encode at the same depth, each side of the limit")
end

-- Closures of one line carry their own values in their origin (a loop's
-- twins); a hook's latest life is still by its place: a callback that
-- installs two such closures each step (each with the step's number) and
-- removes them the next leaves the last pair's removed states, not one
-- pair a step
do
  local s = shell.globe { ntheta = 4, nphi = 6, dt = 0.02 }
  local ids = {}
  s:on("after_step", function(sh)
    for _, id in ipairs(ids) do sh:remove(id) end
    ids = {}
    local n = sh.steps
    for k = 1, 2 do ids[k] = sh:on("after_step", function() return n + k end) end
  end, { name = "churn" })
  s:run { max_steps = 100, steady = false }
  s:save(path .. ".churn")
  local c = shell.load(path .. ".churn")
  os.remove(path .. ".churn")
  local pending = c:pending_hooks()
  T.ok(pending and pending <= 5, ("closures of one line installed and removed each step: their removed states by place, the latest life (%s waiting, at most churn, the last pair and its removed one)"):format(tostring(pending)))
end

-- A second signal's stop (src/app/signals.c raises {message =
-- "interrupted!"} from a hook, also as a C function returns) passes through
-- the library's pcalls as it is: a save's made it "file:line: interrupted!",
-- taken for the save's failure (a periodic save in a run: stopped_by=
-- checkpoint, found by the signal stress). Raised here by a return hook at
-- each inner call, as the signal's hook does.
do
  local INT, stopped_at = T.INTERRUPT, T.stopped_at
  local function upvalue(f, name)
    for i = 1, 200 do
      local n, v = debug.getupvalue(f, i)
      if n == name then return v end
      if not n then return nil end
    end
  end
  local s = shell.globe { ntheta = 4, nphi = 6 }
  local file = path .. ".int"
  s:save(file)
  local c_save, core_load = upvalue(checkpoint.save_file, "c_save"), require("activeshell.core").load
  local cases = {
    { "s:save", c_save, function() s:save(file) end },
    { "checkpoint.save", c_save, function() checkpoint.save(s, file, {}) end },
    { "shell.load", core_load, function() shell.load(file) end },
    { "checkpoint.load", core_load, function() checkpoint.load(file, {}) end },
    { "checkpoint.decode", string.unpack, function() checkpoint.decode(checkpoint.encode { a = 1 }) end },
    { "checkpoint.unsaveable", upvalue(checkpoint.unsaveable, "encode"), function() checkpoint.unsaveable({ 1 }, "v") end },
  }
  for _, c in ipairs(cases) do
    local passed, err = stopped_at(c[2], c[3])
    T.ok(c[2] and passed, ("a second signal's stop in %s passes on as it is (got %s)"):format(c[1], tostring(type(err) == "table" and err.message or err)))
  end
  -- an object's restore stopped by it
  checkpoint.save(s, file, { { state = function() return 1 end, restore = function() end } })
  local ok, err = pcall(checkpoint.load, file, { { install = function() end, restore = function() error(INT, 0) end } })
  T.ok(not ok and err == INT, ("a second signal's stop in an object's restore passes on as it is (got %s)"):format(tostring(type(err) == "table" and err.message or err)))
  os.remove(file)
  -- and in paper.run's own reads of a resume='s file (what out= held at
  -- the save: the stop was swallowed there and the run went on)
  local ck, csv = path .. ".run", path .. ".csv"
  local function args(more)
    local list = { "p=0.05", "dt=0.01", "checkpoint=" .. ck, "out=" .. csv }
    for _, m in ipairs(more) do list[#list + 1] = m end
    return shell.paper.args({}, list)
  end
  local a1 = args { "tmax=502" }
  shell.paper.run("model1", shell.models.model1 { chi_c = a1.chi_c }, a1)
  local a2 = args { "tmax=504", "resume=" .. ck }
  local passed, got = stopped_at(core_load, function() shell.paper.run("model1", shell.models.model1 { chi_c = a2.chi_c }, a2) end)
  T.ok(passed, ("a second signal's stop in paper.run's read of resume='s file passes on as it is (got %s)"):format(
    tostring(type(got) == "table" and got.message or got)))
  collectgarbage()
  for _, f in ipairs { ck, ck .. ".lock", csv, csv .. ".tmp" } do os.remove(f) end
end

-- An adaptive run (bs32, dopri5) stopped at tmax lands there by its last
-- step's dense output and keeps that step's end (format 10): a clone of
-- the landed shell keeps it too, so the clone extended is the original
-- extended, bit for bit (the clone went on from the landed state itself)
for _, method in ipairs { "bs32", "dopri5" } do
  local function landed(tmax)
    local s = shell.globe { ntheta = 6, nphi = 8, dt = 1e-2, integrator = method }
    s.pressure = 0.05
    s:run { tmax = tmax }
    return s
  end
  local whole, b = landed(2), landed(1)
  local c, evals = b:clone(), b.force_evals
  c:run { tmax = 2 }
  b:run { tmax = 2 }
  T.ok(b.t == 2 and state_hash(b) == state_hash(whole), method .. ": a run to 1 extended to 2 is the run to 2 bit for bit")
  -- (a clone counts its own force evaluations: the same as the original's since)
  T.ok(c.t == 2 and c:hash() == whole:hash() and c.steps == whole.steps and c.force_evals == whole.force_evals - evals,
    ("%s: a clone of the shell landed at 1, extended to 2, is the run to 2 bit for bit (%s, %s; %d, %d steps; %d, %d evaluations)"):format(
      method, c:hash(), whole:hash(), c.steps, whole.steps, c.force_evals, whole.force_evals - evals))
end

-- An adaptive run that landed on tmax, saved, loaded and run to that same
-- tmax takes no step and keeps the landed state (it went back to its last
-- step's end, past tmax, and stopped there: found by tests/fuzz_resume.lua,
-- a resume= of a finished run); run on to a later tmax after that, it is
-- the run that never stopped, as in one process.
for _, m in ipairs { "bs32", "dopri5" } do
  local s = shell.globe { dt = 1e-2, integrator = m }
  s.pressure = 0.1
  s:run { tmax = 3, steady = false }
  local landed = state_hash(s)
  s:save(path)
  local s2 = shell.load(path)
  -- the landed step's end (the next run goes on from it), kept by the file;
  -- a period's first mark counted from there (its callbacks fired there)
  local e1, e2 = s.landing_step_end, s2.landing_step_end
  local mark = shell.paper.first_mark(s2, 0.01)
  T.ok(e1 and e1 > 3 and e2 == e1 and s2:time_reached(mark - 0.01, e2) and not s2:time_reached(mark, e2),
    ("%s: landing_step_end %s (loaded %s) after tmax=3, first_mark from it %s"):format(m, tostring(e1), tostring(e2), tostring(mark)))
  -- a period below the resolution of t there, or marks past the doubles:
  -- refused in one line (the loop of 1e-300 at t > 3 never ended)
  T.raises(function() shell.paper.first_mark(s2, 1e-300) end, "first_mark: no mark of period 1e-300",
    m .. ": first_mark of a period below t's resolution is refused, not a hang")
  T.raises(function() shell.paper.first_mark(s2, 0.1, -1e308) end, "first_mark: no mark of period 0.1 from origin -1e+308",
    m .. ": ... and one whose mark is not a finite number (was inf)")
  local reason = s2:run { tmax = 3, steady = false }
  T.ok(reason == "tmax" and state_hash(s2) == landed,
    ("%s: a loaded landing run to its own tmax keeps the landed state (%s, t=%.17g)"):format(m, reason, s2.t))
  s:run { tmax = 5, steady = false }
  s2:run { tmax = 5, steady = false }
  T.ok(state_hash(s2) == state_hash(s), ("%s: and run on to a later tmax, the run that never stopped (steps %d, %d)"):format(
    m, s2.steps, s.steps))
  os.remove(path)
end
do
  local s = shell.globe { dt = 1e-2 }
  s:run { tmax = 0.5, steady = false }
  T.ok(s.landing_step_end == nil, "a fixed-step run keeps no landing: landing_step_end is nil")
end

T.done()
