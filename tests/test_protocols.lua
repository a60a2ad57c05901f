-- A pressure protocol that still changes p later holds the steady stop of
-- paper.run off until its last change: a steady state before a step is not
-- the run's (a run of model 2 stepped up at 700 and back down at 1200 was
-- "steady" at t = 1018 with p still up, and its result line said p = 0.05).
-- And a stopped run says which callback stopped it.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local P = shell.protocol

local function args(extra)
  local a = shell.paper.args({}, {})
  a.ntheta, a.nphi, a.dt, a.t_on, a.tmax, a.p = 5, 6, 0.01, 1.0, 400.0, 0.05
  for k, v in pairs(extra or {}) do a[k] = v end
  return a
end
local quiet = io.output()
local function run(setup, extra)
  io.output(T.tmpdir() .. "/stdout.txt")
  local s, f = shell.paper.run("m", shell.models.model2(), args(extra), setup)
  io.output(quiet)
  return s, f
end

-- without a protocol the small shell is steady well before t = 150
local s0, f0 = run(nil)
T.ok(f0.status == "steady" and f0.t < 150, ("the small shell alone is steady at t = %g"):format(f0.t))

-- steps up at 150 and down at 250: the run sees both, then settles
local s1, f1 = run(function(s)
  P.step(150, 0.08):install(s)
  P.step(250, 0.06):install(s)
end)
T.ok(f1.status == "steady" and f1.t > 250 and s1.pressure == 0.06,
  ("two steps: steady after the last (t = %g, p = %g)"):format(f1.t, s1.pressure))

-- a ramp's end and a table's last point hold it the same way
local _, f2 = run(function(s) P.ramp { t0 = 100, t1 = 200, p0 = 0.05, p1 = 0.07 }:install(s) end)
T.ok(f2.status == "steady" and f2.t > 200, ("a ramp: steady after its end (t = %g)"):format(f2.t))
local _, f3 = run(function(s) P.table({ { 100, 0.05 }, { 220, 0.06 } }):install(s) end)
T.ok(f3.status == "steady" and f3.t > 220, ("a table: steady after its last point (t = %g)"):format(f3.t))

-- a step after tmax: the run goes to tmax (status tmax), not to a steady
-- state the step would have ended
local _, f4 = run(function(s) P.step(1000, 0.08):install(s) end)
T.ok(f4.status == "tmax" and f4.t > 399.99, ("a step after tmax: the run ends at tmax (%s at t = %g)"):format(f4.status, f4.t))

-- the run in two parts is the run in one: the same steps and bits as a
-- run with the steady stop left off until the step
local s5, f5 = run(function(s) P.step(150, 0.08):install(s) end, { tmax = 300.0, vtol = 1e-300 })
local a6 = args()
local s6 = shell.paper.prepare { dt = a6.dt, p0 = a6.p0, t_on = a6.t_on, ntheta = 5, nphi = 6 }
s6.pressure, s6.angle = a6.p, a6.angle
shell.models.model2():install(s6)
P.step(150, 0.08):install(s6)
s6:run { tmax = 300.0, steady = false }
T.ok(s5:hash() == s6:hash() and f5.steps == s6.steps, ("split at the step: bitwise the run in one (%s, %d steps)"):format(
  f5.hash, f5.steps))

-- which stop criterion stopped a run: the stats and the result line say it
local sa = shell.globe { ntheta = 5, nphi = 6, dt = 0.01 }
sa.pressure = 0.1
shell.stop.area_outside(0, 1e9):install(sa)
shell.stop.when(function(sh) return sh.t > 2 end, 10, "late"):install(sa)
local why, stats = sa:run { tmax = 100 }
T.ok(why == "stopped" and stats.stopped_by == "late", ("the stats name the stop criterion: %s"):format(
  tostring(stats.stopped_by)))
local sb = shell.globe { ntheta = 5, nphi = 6, dt = 0.01 }
sb.pressure = 0.1
shell.stop.area_outside(0, 1):install(sb)
why, stats = sb:run { tmax = 100 }
T.ok(why == "stopped" and stats.stopped_by == "area_outside", "area_outside names itself")
sb:watch { threshold = 1, fn = function() return true end, name = "w" }
why, stats = shell.globe { ntheta = 5, nphi = 6 }:run { tmax = 1 }
T.ok(why == "tmax" and stats.stopped_by == nil, "a run not stopped by a callback has no stopped_by")
local sw = shell.globe { ntheta = 5, nphi = 6, dt = 0.01 }
sw:watch { threshold = 1e9, fn = function() return true end, name = "all below" }
why, stats = sw:run { tmax = 1 }
T.ok(why == "stopped" and stats.stopped_by == "all below", "a watch that stops the run is named")
local _, f7 = run(function(s) shell.stop.when(function(sh) return sh.t > 10 end, 10, "enough"):install(s) end)
T.ok(f7.status == "stopped" and f7.stopped_by == "enough", ("the result line says stopped_by=%s"):format(
  tostring(f7.stopped_by)))

-- stop.when(s, ...) and area_outside(s, ...) install at once; a criterion
-- made without a shell and never installed (it did nothing, and the run
-- went to tmax unsaid) is said once, in one line, when a run ends
do
  local sd = shell.globe { ntheta = 5, nphi = 6, dt = 0.01 }
  local crit = shell.stop.when(sd, function(sh) return sh.t > 1 end, 10, "direct")
  local why1, st1 = sd:run { tmax = 100, steady = false }
  local sc = shell.globe { ntheta = 5, nphi = 6, dt = 0.01 }
  sc.pressure = 0.1
  local c2 = shell.stop.area_outside(sc, 0, 1)
  local why2, st2 = sc:run { tmax = 100 }
  T.ok(why1 == "stopped" and st1.stopped_by == "direct" and sd.t < 1.2 and crit.shell == sd and crit.id
    and why2 == "stopped" and st2.stopped_by == "area_outside" and c2.shell == sc,
    ("stop.when(s, pred, every, name) and area_outside(s, lo, hi) install on s at once (%s by %s at t=%g; %s by %s)"):format(
      why1, tostring(st1.stopped_by), sd.t, why2, tostring(st2.stopped_by)))
  T.raises(function() shell.stop.when(sd, 42) end, "stop.when: a function is required",
    "stop.when(s, x): x must be a function, said in one line")
end
do
  local script = T.tmpdir() .. "/unused.lua"
  local f = assert(io.open(script, "w"))
  f:write([[
local s = shell.globe { ntheta = 5, nphi = 6, dt = 0.01 }
shell.stop.when(function(sh) return sh.t > 0.5 end, 10, "late")
local kept = shell.stop.area_outside(0, 1)
local removed = shell.stop.when(function() return true end)
removed:remove()
local used = shell.stop.when(function() return false end, 10, "used")
used:install(s)
collectgarbage(); collectgarbage()
io.stdout:write(s:run { tmax = 1, steady = false }, "\n"); io.stdout:flush()
io.stderr:write("-- second run\n")
io.stdout:write(s:run { tmax = 2, steady = false }, "\n")
]])
  f:close()
  local h = io.popen("./activeshell " .. script .. " 2>&1")
  local out = h:read("a")
  local ok = h:close()
  local lines = {}
  for l in out:gmatch("[^\n]+") do lines[#lines + 1] = l end
  local warn1 = "activeshell: warning: " .. script .. ":2: the stop criterion 'late' made here is installed on no shell, "
    .. "so it took no part in this run (tmax at t=1): install it before the run (crit:install(s)), or make it with shell.stop.when(s, pred, ...)"
  T.ok(ok and #lines == 5 and lines[1] == warn1
    and lines[2]:find("^activeshell: warning: " .. script:gsub("%p", "%%%0") .. ":3: the stop criterion 'area_outside' made here") ~= nil
    and lines[3] == "tmax" and lines[4] == "-- second run" and lines[5] == "tmax",
    "a stop criterion made and never installed is said once, in one line, at the next run's end (a dropped one too; "
      .. "not one removed or installed): " .. out)
end

-- a staircase: two points at one time are a jump (times had to increase,
-- so a step needed a short ramp)
local st = shell.globe { ntheta = 5, nphi = 6, dt = 0.05 }
P.table({ { 1, 0.01 }, { 1, 0.03 }, { 2, 0.03 }, { 2, 0.02 } }):install(st)
local seen = {}
for _, t in ipairs { 0.5, 1.5, 2.5 } do
  st:run { tmax = t, steady = false }
  seen[#seen + 1] = st.pressure
end
T.ok(seen[1] == 0.01 and seen[2] == 0.03 and seen[3] == 0.02,
  ("protocol.table: a staircase of jumps (%g, %g, %g)"):format(seen[1], seen[2], seen[3]))
T.raises(function() P.table { { 2, 0.1 }, { 1, 0.2 } } end, "protocol.table: times must not decrease", "decreasing times refused")

-- s:time_reached: the core's rule for a time reached (a sum of steps
-- lands a rounding early), which the Lua side's marks use
local tr = shell.globe { ntheta = 5, nphi = 6, dt = 0.1 }
tr:step(10)
T.ok(tr.t ~= 1.0 and tr:time_reached(1.0) and not tr:time_reached(1.05) and not tr:time_reached(1.0, 0.5)
  and tr:time_reached(0.5, 0.5), ("s:time_reached: t = %.17g reaches 1, not 1.05; now = 0.5 reaches 0.5 only"):format(tr.t))

-- last_event: the latest change of the protocols still installed
local s = shell.globe { ntheta = 5, nphi = 6 }
T.ok(P.last_event(s) == nil, "no protocol: no event")
local a, b = P.step(3, 0.1), P.ramp { t0 = 1, t1 = 7, p0 = 0, p1 = 1 }
a:install(s); b:install(s)
P.fn(function() return 0.1 end):install(s)
T.ok(P.last_event(s) == 7, "a step and a ramp: the ramp's end")
b:remove()
T.ok(P.last_event(s) == 3, "the ramp removed: the step's time")
-- one protocol on two shells (or twice on one) counts on each; a hook
-- taken off by s:remove(id) counts no more
local s2 = shell.globe { ntheta = 5, nphi = 6 }
a:install(s2)
T.ok(P.last_event(s) == 3 and P.last_event(s2) == 3, ("a step installed on two shells counts on both (%s, %s)"):format(
  tostring(P.last_event(s)), tostring(P.last_event(s2))))
local c = P.step(9, 0.2)
local id9 = c:install(s)
T.ok(P.last_event(s) == 9, "a later step: its time")
s:remove(id9)
T.ok(P.last_event(s) == 3, ("its hook removed by s:remove(id): no longer counted (%s)"):format(tostring(P.last_event(s))))
a:remove()
T.ok(P.last_event(s2) == nil and P.last_event(s) == 3, "a:remove() takes it off the shell it was last installed on only")

-- a protocol installed by a callback during the run holds the steady stop too
local s8, f8 = run(function(s)
  s:on("before_force", function(sh) P.step(150, 0.08):install(sh) end, { at = 2, name = "later" })
end)
T.ok(f8.status == "steady" and f8.t > 150 and s8.pressure == 0.08,
  ("a step installed during the run: steady after it (t = %g, p = %g)"):format(f8.t, s8.pressure))

-- a stopper's name with a space, "=" or a line break, or empty: one word of
-- the result line (it was refused after the whole run, exit 2)
for _, name in ipairs { "my stop", "a=b", "x\ny", "", "50%" } do
  local ok, s9, f9 = pcall(run, function(s)
    shell.stop.when(function(sh) return sh.t > 10 end, 10, name):install(s)
  end)
  local line = ok and shell.util.result_line(f9)
  local r = line and shell.sweep.parse_result(line)
  T.ok(ok and r and r.status == "stopped" and r.stopped_by == f9.stopped_by and not line:find("\n"),
    ("stopped_by '%s': one word of one line (%s)"):format(shell.util.printable(name), ok and tostring(r and r.stopped_by) or tostring(s9)))
end

-- a step reached before a checkpoint fired there: installed again on the
-- loaded shell it does not fire again (two steps installed latest first
-- put the earlier one's pressure back, 0.06 over 0.07); one reached only
-- at the start of the step after the file fires, as in the run
do
  local function steps(sh)
    P.step(0.1, 0.07):install(sh); P.step(0.05, 0.06):install(sh); P.step(0.185, 0.08):install(sh)
    P.step(0.21, 0.09):install(sh); P.step(0.02, 0.05):install(sh)
  end
  local whole = shell.globe { ntheta = 5, nphi = 6, dt = 0.01 }
  whole.pressure = 0.1
  steps(whole)
  whole:run { tmax = 0.19, steady = false }
  local path = T.tmpdir() .. "/steps.ckpt"
  shell.checkpoint.save(whole, path)
  whole:run { max_steps = 1, steady = false }
  local p_mid = whole.pressure
  local b = shell.checkpoint.load(path)
  steps(b)
  b:run { max_steps = 1, steady = false }
  T.ok(b.pressure == p_mid and p_mid == 0.08 and b:hash() == whole:hash(),
    ("steps before a checkpoint do not fire again on its load, one just after does (p = %g, %g)"):format(b.pressure, p_mid))
  b = shell.checkpoint.load(path)
  steps(b)
  whole:run { tmax = 0.5, steady = false }
  b:run { tmax = 0.5, steady = false }
  T.ok(b:hash() == whole:hash() and b.pressure == 0.09, ("and the runs go on bitwise (p = %g)"):format(b.pressure))
  local c = shell.checkpoint.load(path)
  c:run { max_steps = 1, steady = false }
  P.step(0.05, 0.3):install(c)
  c:run { max_steps = 1, steady = false }
  T.ok(c.pressure == 0.3, "a step installed after the loaded shell has stepped fires as on any shell")
end
-- a file before format 6 holds no hook states: checkpoint.load then
-- calls protocol.resumed (s:pending_hooks() is nil), and a step reached
-- before the file is not fired on its load; a format-7 file that had no
-- hooks says 0, and a step new to the loaded shell fires at the next step
-- (the file is that shell's own, made here: its dts, hooks and landing
-- byte cut out, version 5, its checksum made again)
do
  local function fnv(s)
    local h = 0xcbf29ce484222325
    for i = 1, #s do h = (h ~ s:byte(i)) * 0x100000001b3 end
    return h
  end
  local s = shell.globe { ntheta = 5, nphi = 6, dt = 0.01 }
  s.pressure = 0.1
  s:run { tmax = 0.19, steady = false }
  local path = T.tmpdir() .. "/v5.ckpt"
  s:save(path)
  local f = assert(io.open(path, "rb")); local d = f:read("a"); f:close()
  local n = #d -- (no watches, no hooks, no landing, no extra: u32 0, the 16 bytes of dts, u32 0, u8 0, u64 0)
  local body = d:sub(33, n - 8 - 1 - 4 - 16) .. d:sub(n - 7)
  f = assert(io.open(path, "wb"))
  f:write(d:sub(1, 8) .. string.pack("<I4I4I8I8", 5, 32, #body, fnv(body)) .. body)
  f:close()
  local b = shell.checkpoint.load(path)
  local waiting = b:pending_hooks()
  P.step(0.1, 0.07):install(b)
  b:run { max_steps = 1, steady = false }
  T.ok(waiting == nil and b.t > 0.19 and b.pressure == 0.1,
    ("a version-5 file: no hook states, a step reached before it not fired (protocol.resumed; p = %g)"):format(b.pressure))
  s:save(path)
  local c = shell.checkpoint.load(path)
  waiting = c:pending_hooks()
  P.step(0.1, 0.07):install(c)
  c:run { max_steps = 1, steady = false }
  T.ok(waiting == 0 and c.pressure == 0.07, ("a file of this format with no hooks: a new step fires (p = %g)"):format(c.pressure))
end
T.raises(function() P.resumed(nil, 1) end, "protocol.resumed: the shell must be a shell", "resumed checks its shell")

T.raises(function() P.last_event(42) end, "protocol.last_event: the shell must be a shell", "last_event checks its shell")

-- s:is_steady: the run's own test between runs. A run that ended steady
-- is steady by it; one step after a pressure change it is not; a settle
-- longer than the time since the last switch says no
do
  local s = shell.paper.prepare { dt = 0.01, p0 = 0.1, t_on = 1, ntheta = 5, nphi = 6 }
  shell.models.model2():install(s)
  s.pressure = 0.05
  local why = s:run { tmax = 400, vtol = 1e-6, settle = 5 }
  T.ok(why == "steady" and s:is_steady { vtol = 1e-6, settle = 5 } and not s:is_steady { vtol = 1e-6, settle = s.t + 1 },
    ("s:is_steady after a steady stop (t = %g): true; with settle past the last switch: false"):format(s.t))
  s.pressure = 0.08
  s:step(1)
  T.ok(not s:is_steady { vtol = 1e-6, settle = 5 }, "s:is_steady one step after a pressure step: false")
  T.raises(function() s:is_steady { vtl = 1 } end, "unknown option 'vtl'", "s:is_steady refuses an unknown option")
  T.raises(function() s:is_steady { settle = -1 } end, "settle must be finite and >= 0", "s:is_steady refuses settle < 0")
end
T.done()
