-- The Lua API: construction, views, hooks and triggers, watches, protocols,
-- stop criteria, stats, and bad arguments to every public function.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"

local s = shell.globe {}
T.ok(s.nv == 394 and s.ns == 812 and s.ntri == 1512 and s.nquad == 364 and s.npolar == 56, "globe counts")
T.near(s:area(), 1008, 0.5, "ground area 1008")
T.ok(#s.K == 812 and #s.x == 394, "views have lengths")
local n = 0
for i, k in ipairs(s.K) do n = n + k end
T.ok(n == 812, "ipairs over the K view")
T.ok(s.kind[1] == "lat" and s.kind[393] == "long", "spring kinds")
T.ok(s.circle[393] == 1 and s.index[393] == 1 and s.a[393] == s.south, "longitudinal labels from the south pole")
T.ok(s.K[813] == nil, "reading past the end gives nil")
T.raises(function() s.K[813] = 1 end, "out of range", "writing past the end is an error")
T.raises(function() s.K[1] = -1 end, ">= 0", "negative K refused")
T.raises(function() s.K[1] = 0 / 0 end, "finite", "NaN K refused")
T.raises(function() s.kind[1] = "lat" end, "read-only", "read-only view")
-- s.theta0: each spring's polar angle on the rest sphere (0 south, pi
-- north), on globes of odd and even ntheta: a ring's the angle of its
-- vertices in the ground state, a meridian's spring midway between its
-- ends'; the equator's springs pi/2 to the bit; mirror springs summing to
-- pi; the same numbers after the shape has moved, read-only
for _, g in ipairs { { 15, 28 }, { 16, 28 }, { 3, 4 }, { 4, 6 } } do
  local sh = shell.globe { ntheta = g[1], nphi = g[2], dt = 1e-2 }
  local th, X, R = sh.theta0, sh.x, sh.R
  local function polar(v) return math.acos(math.max(-1, math.min(1, -X[v][3] / R))) end
  local worst, equator, before, mirror = 0, 0, {}, {}
  for i = 1, sh.ns do
    local want = (polar(sh.a[i]) + polar(sh.b[i])) / 2
    worst = math.max(worst, math.abs(th[i] - want))
    if th[i] == math.pi / 2 then equator = equator + 1 end
    before[i] = th[i]
    local key = sh.kind[i] .. ":" .. ("%.9f"):format(math.min(th[i], math.pi - th[i]))
    mirror[key] = (mirror[key] or 0) + (th[i] < math.pi / 2 and 1 or th[i] > math.pi / 2 and -1 or 0)
  end
  local unpaired = 0
  for _, d in pairs(mirror) do if d ~= 0 then unpaired = unpaired + 1 end end
  sh.pressure = 0.1
  sh:run { tmax = 5, steady = false }
  local same = #th == sh.ns
  for i = 1, sh.ns do same = same and th[i] == before[i] end
  T.ok(worst < 1e-12 and equator == g[2] and unpaired == 0 and same,
    ("s.theta0 on %d x %d: the rest sphere's polar angles (off by %.1e), %d springs at pi/2 (want %d), mirrors paired (%d not), fixed after a run"):format(
      g[1], g[2], worst, equator, g[2], unpaired))
  T.raises(function() sh.theta0[1] = 0 end, "theta0 is read-only", ("s.theta0 is read-only (%d x %d)"):format(g[1], g[2]))
end
T.raises(function() s.K.x = 1 end, "integer", "non-integer index")
s.K[5] = 0.5
T.ok(s.K[5] == 0.5 and s:fraction("lat") == 1 / 392, "write K; excited fraction")
s:reset_K()
T.ok(s:fraction("lat") == 0, "reset_K")
local x, y, z = s:position(s.north)
T.ok(z == 9 and s.x[s.north][3] == 9, "north pole position")
T.ok(s.angle == "exact" and s.exact_angle == true, "the exact turn angle is the default")
T.near(s.curvature[393], (2 * math.pi / 30) / (2 * 9 * math.sin(math.pi / 30)), 1e-12,
  "ground curvature of a great circle, exact angle: theta / l")
s.angle = "chord"
T.ok(s.angle == "chord" and s.exact_angle == false, "angle = \"chord\" (exact_angle false)")
T.near(s.curvature[393], 1 / 9, 1e-12, "ground curvature of a great circle with the chord is 1/R")
T.raises(function() s.angle = "acos" end, 'angle must be "exact" or "chord"', "unknown angle name")
T.ok(shell.globe { angle = "chord" }.angle == "chord", "globe{angle=} sets it")
s.exact_angle = true

-- bad arguments name the problem
T.raises(function() shell.globe { nphi = 27 } end, "nphi", "odd nphi")
T.raises(function() shell.globe { nphi = 2 } end, "nphi", "tiny nphi")
T.raises(function() shell.globe { ntheta = 2 } end, "ntheta", "ntheta < 3")
T.raises(function() shell.globe { nphi = 27 } end, "nphi must be even and between 4 and 4000 (got 27)",
  "an odd nphi is written as given (it said 27.0)")
T.raises(function() shell.globe { ntheta = 1.5 } end, "integers", "fractional ntheta")
T.raises(function() shell.globe { R = -1 } end, "R must be", "negative R")
T.raises(function() shell.globe { R = 0 / 0 } end, "R must be", "NaN R")
T.raises(function() shell.globe { dt = 0 } end, "dt must be", "zero dt")
T.raises(function() shell.globe { dt = -1e-3 } end, "dt must be", "negative dt")
T.raises(function() shell.globe { bogus = 1 } end, "unknown option 'bogus'", "unknown option")
T.raises(function() shell.globe { integrator = "leapfrog" } end, "unknown integrator", "unknown integrator")
T.raises(function() shell.globe { R = "big" } end, "number expected", "wrong type")
T.raises(function() shell.globe { dt = "1e-3" } end, "bad field 'dt' (number expected, got string)",
  "a string that reads as a number is refused (it was taken)")
-- a string option of the wrong type names the option (the API fuzzer's
-- finding: luaL_checkstring on the field's stack slot said "bad argument #-2 to 'on'")
do
  local f = function() end
  for _, c in ipairs {
    {function() shell.globe { integrator = {} } end, "bad field 'integrator' (string expected, got table)", "globe's integrator"},
    {function() s:on("after_step", f, { name = {} }) end, "bad field 'name' (string expected, got table)", "a hook's name"},
    {function() s:on("after_step", f, { needs = 3 }) end, "bad field 'needs' (table expected, got number)", "a hook's needs"},
    {function() s:on("after_step", f, { needs = { "curvature", {} } }) end, "bad field 'needs' (string expected, got table)", "an entry of needs"},
    {function() s:watch { threshold = 1, fn = f, name = true } end, "bad field 'name' (string expected, got boolean)", "a watch's name"},
    {function() s:watch { threshold = 1, fn = f, quantity = {} } end, "bad field 'quantity' (string expected, got table)", "a watch's quantity"},
  } do T.raises(c[1], c[2], c[3] .. " of the wrong type names the option, not a stack slot") end
  T.ok(#s:stats().callbacks == 0, "nothing was added by the refused calls")
end
T.raises(function() s.dt = 0 end, "dt must be", "s.dt = 0")
T.raises(function() s.pressure = "high" end, "number", "s.pressure = string")
T.raises(function() s.pressure = 1 / 0 end, "finite", "s.pressure = inf")
T.raises(function() s.colour = 1 end, "no writable field", "unknown field")
T.raises(function() s:step(-1) end, "step count", "negative step count")
T.raises(function() s:step("x") end, "step: argument #1 (the step count) must be an integer (got string \"x\")", "step with a string")
T.raises(function() s:run() end, "run: argument #1 (the options) must be a table (got no value)", "run without options")
T.raises(function() s:run { steady = false } end, "no stop criterion", "run with no stop")
T.raises(function() s:run { tmax = 1, bogus = 2 } end, "unknown option", "run with unknown option")
-- a slip names the option meant, as the Lua library's util.strict_options does
T.raises(function() s:run { tmx = 1 } end, "run: unknown option 'tmx' (did you mean 'tmax'? it takes tmax, steady,",
  "run: a slip names the option meant")
do -- through pcall (C functions between): still the line of the script that called
  local line = debug.getinfo(1, "l").currentline + 1
  local ok, e = pcall(s.run, s, { tmx = 1 })
  local _, ok2, e2 = pcall(pcall, s.run, s, { tmx = 1 })
  local at = function(err, l) return tostring(err):find(("test_api.lua:%d: run: unknown option 'tmx'"):format(l), 1, true) end
  T.ok(not ok and not ok2 and at(e, line) and at(e2, line + 1),
    "run: a slip through pcall(s.run, s, t), and pcall(pcall, ...), names the script's line (" .. tostring(e) .. ")")
end
T.raises(function() shell.globe { Ntheta = 5 } end, "unknown option 'Ntheta' (did you mean 'ntheta'?", "globe: case")
T.raises(function() s:watch { quant = "curvature", threshold = 1, fn = function() end } end,
  "watch: unknown option 'quant' (did you mean 'quantity'?", "watch: a start")
T.raises(function() s:run { zz = 1 } end, "run: unknown option 'zz' (it takes tmax", "run: no name near")
-- the whole key: one with a NUL is not the option it starts with (strcmp
-- stopped at the NUL, and {["tmax\0x"] = 1} ran to the default tmax)
T.raises(function() s:run { ["tmax\0x"] = 1, steady = false } end, "run: unknown option 'tmax\\000x' (did you mean 'tmax'?",
  "run: a key with a NUL is refused, seen whole")
T.raises(function() shell.globe { ["ntheta\0"] = 5 } end, "globe: unknown option 'ntheta\\000'", "globe: the same")
T.raises(function() s:run { ["tm\nax"] = 1 } end, "run: unknown option 'tm\\nax'", "a line break in a key: one line")
-- a key that is no name: a usage error too (it exited 1 with a traceback)
do
  local ok, e = pcall(s.run, s, { tmax = 1, [1] = 2 })
  T.ok(not ok and shell.util.is_error(e) and e.usage and e.exit == 2
    and tostring(e):find("run: an option's key must be a name (got number 1; it takes tmax,", 1, true) ~= nil,
    "run: a key that is no name is a usage error: " .. tostring(e))
  ok, e = pcall(shell.globe, { [true] = 1 })
  T.ok(not ok and shell.util.is_error(e) and e.exit == 2
    and tostring(e):find("globe: an option's key must be a name (got boolean true;", 1, true) ~= nil,
    "globe: the same: " .. tostring(e))
end
-- a huge key is answered at once (no edit distance of 10 MB)
do
  local t0, big = os.clock(), ("x"):rep(1 << 23)
  local ok1 = pcall(s.run, s, { [big] = 1 })
  local ok2 = pcall(shell.models.model1, { [big] = 1 })
  T.ok(not ok1 and not ok2 and os.clock() - t0 < 5, ("an 8 MB key is refused in %.2f s"):format(os.clock() - t0))
end
T.raises(function() s:run { tmax = 1, vtol = -1 } end, "vtol", "negative vtol")
T.raises(function() s:on("sometime", function() end) end, "on: unknown point 'sometime' (it takes before_force, after_step)", "unknown hook point")
T.raises(function() s:on("after_step", 42) end, "on: argument #2 (the hook) must be a function (got number 42)", "non-function callback")
T.raises(function() s:on("after_step", function() end, { every = 0 }) end, "positive integer", "every = 0")
T.raises(function() s:on("after_step", function() end, { period = -1 }) end, "period", "negative period")
T.raises(function() s:on("after_step", function() end, { when = 3 }) end, "'when' must be a function", "non-function predicate")
T.raises(function() s:watch { threshold = 0.1 } end, "fn must be a function", "watch without fn")
T.raises(function() s:watch { fn = print } end, "threshold is required", "watch without threshold")
T.raises(function() s:watch { fn = print, threshold = 0.1, quantity = "colour" } end, "unknown quantity", "watch of an unknown quantity")
T.raises(function() s:remove(9999) end, "no hook", "remove an unknown id")
T.raises(function() s:spectrum("diagonal") end, "spectrum: unknown spring kind 'diagonal'", "spectrum kind")
T.raises(function() s:spectrum("long", 99) end, "must be in", "spectrum meridian out of range")
T.raises(function() s:fraction() end, "fraction: argument #1 (the spring kind) must be a string (got no value)", "fraction without kind")
T.raises(function() s:position(0) end, "out of range", "position out of range")
T.raises(function() shell.protocol.step("soon", 0.1) end, "finite number", "protocol with a string time")
T.raises(function() shell.protocol.ramp { t0 = 1, t1 = 0, p0 = 0, p1 = 1 } end, "t1 must be after t0", "backwards ramp")
T.raises(function() shell.models.model3 { K_low = -1 } end, "models.model3: K_low must be >= 0 (got -1)", "negative K in a rule, named as given (it said below)")
T.raises(function() shell.models.model3 { K_high = -5 } end, "models.model3: K_high must be >= 0 (got -5)", "negative K_high, named as given (it said above)")
T.raises(function() shell.models.threshold { below = -1 } end, "below must be >= 0", "negative below in threshold")
T.raises(function() shell.models.model1 { chi_c = 0 / 0 } end, "chi_c", "NaN chi_c")
T.raises(function() shell.args({ p = { 0.1, "" } }, { "p=abc" }) end, "a number is expected", "args: bad number")
T.raises(function() shell.args({ p = { 0.1, "" } }, { "p=nan" }) end, "a number is expected", "args: NaN")
T.raises(function() shell.args({ p = { 0.1, "" } }, { "p=1e999" }) end, "finite", "args: infinite")
T.raises(function() shell.args({ p = { 0.1, "" } }, { "q=1" }) end, "unknown argument 'q'", "args: unknown key")
T.raises(function() shell.args({ n = { 3, "" } }, { "n=2.5" }) end, "integer", "args: integer expected")
T.raises(function() shell.args({ p = { 0.1, "" } }, { "p" }) end, "key=value", "args: not key=value")
T.raises(function() shell.args({ v = { true, "" } }, { "v=maybe" }) end, "true or false", "args: boolean")
local a = shell.args({ p = { 0.1, "" }, n = { 3, "" }, out = { "", "" }, v = { false, "" } }, { "p=0.25", "n=7", "out=x.csv", "v=true" })
T.ok(a.p == 0.25 and a.n == 7 and math.type(a.n) == "integer" and a.out == "x.csv" and a.v == true, "args parse")

-- hooks, triggers and stats
local g = shell.globe { dt = 1e-2 }
g.pressure = 0.1
local calls, at_t, pred = 0, nil, 0
g:on("after_step", function() calls = calls + 1 end, { every = 10, name = "ten" })
g:on("after_step", function(sh) at_t = sh.t end, { at = 0.5 })
g:on("after_step", function() pred = pred + 1 end, { when = function(sh) return sh.steps % 7 == 0 end })
g:on("after_step", function() end, { any = { { every = 2 }, { every = 3 } }, name = "any" })
local r, st = g:run { tmax = 1, steady = false }
T.ok(r == "tmax" and st.steps == 100, "run to tmax")
T.ok(calls == 10, "every = 10 over 100 steps: 10 calls")
T.near(at_t, 0.5, 1e-9, "at = 0.5 fires at t = 0.5")
T.ok(pred == 14, "predicate trigger (steps divisible by 7): 14 calls")
local stats = g:stats()
local byname = {}
for _, c in ipairs(stats.callbacks) do byname[c.name] = c end
T.ok(byname.ten.calls == 10 and byname.any.calls == 67, "stats count calls (any{every 2, every 3} = 67)")
T.ok(stats.force_evals == 100, "stats count force evaluations")

-- triggers keep their state across runs: `at` fires once ever, a period
-- goes on where it was
local once, rows = 0, 0
local g3 = shell.globe { dt = 1e-2 }
g3:on("after_step", function() once = once + 1 end, { at = 0.5 })
g3:on("after_step", function() rows = rows + 1 end, { period = 0.25 })
g3:run { tmax = 1, steady = false }
g3:run { tmax = 2, steady = false }
T.ok(once == 1, "an `at` trigger fires once over two runs")
T.ok(rows == 9, ("a period of 0.25 over t = 0..2 in two runs fires 9 times, t = 0 (first step) to 2 (got %d)"):format(rows))
-- ... unless s.t is set back: then they start again from the new time,
-- as if installed then (a period stayed silent until t passed its old
-- mark, and an `at` that had fired never fired again)
local seen = {}
g3:on("after_step", function(sh) seen[#seen + 1] = ("%.2f"):format(sh.t) end, { period = 0.5, t0 = 0 })
g3:run { tmax = 3, steady = false }
seen, once, rows = {}, 0, 0
g3.t = 0.3
g3:run { tmax = 1.2, steady = false }
T.ok(table.concat(seen, " ") == "0.31 0.50 1.00", ("a period of 0.5 after s.t = 0.3 fires at the first step and on its marks (got %s)"):format(table.concat(seen, " ")))
T.ok(once == 1 and rows == 4, ("... an `at` of 0.5 fires again, a period of 0.25 at the first step and on its marks to 1 (%d, %d)"):format(once, rows))
g3.t = 5
seen = {}
g3:run { tmax = 6, steady = false }
T.ok(table.concat(seen, " ") == "5.01 5.50 6.00", ("set forward, it fires at the first step and on its marks, as before (got %s)"):format(table.concat(seen, " ")))

-- s:stop_at(t, name) from a callback ends the run where tmax would: after
-- the last step's hooks, before the next step's (none runs twice in the
-- next run); math.huge cancels it; outside a run it is refused
do
  local g4 = shell.globe { ntheta = 5, nphi = 8, dt = 1e-2 }
  local before = {}
  g4:on("before_force", function(sh) before[#before + 1] = sh.steps end)
  g4:on("after_step", function(sh) sh:stop_at(0.5, "mine") end, { at = 0.2 })
  local why, info = g4:run { tmax = 2, steady = false }
  T.ok(why == "stopped" and info.stopped_by == "mine" and math.abs(g4.t - 0.5) < 1e-9 and #before == 50,
    ("stop_at(0.5) ends the run at t = 0.5, stopped by its name, before the next step's hooks (%s by %s at %g, %d calls)"):format(
      why, tostring(info.stopped_by), g4.t, #before))
  g4:run { tmax = 1, steady = false }
  T.ok(#before == 100 and before[51] == 50 and before[50] == 49, "... and the next run's first hook sees the next step, once")
  g4:on("after_step", function(sh) sh:stop_at(1.3) sh:stop_at(math.huge) end, { at = 1.2 })
  why = g4:run { tmax = 1.5, steady = false }
  T.ok(why == "tmax" and math.abs(g4.t - 1.5) < 1e-9, "stop_at(math.huge) cancels the end set before it")
  T.raises(function() g4:stop_at(3) end, "stop_at: no run in progress", "stop_at outside a run is refused")
end
-- ... and an adaptive run lands on it as on that tmax (dense output), the
-- step it landed by kept for the next run: bitwise the run to tmax = t,
-- and the two go on alike (it ended at the step's end past t, 0.5 -> 1.11)
for _, integ in ipairs { "bs32", "dopri5" } do
  local a = shell.globe { ntheta = 5, nphi = 8, dt = 1e-2, integrator = integ }
  local b = shell.globe { ntheta = 5, nphi = 8, dt = 1e-2, integrator = integ }
  a:on("after_step", function(sh) sh:stop_at(0.5, "mine") end, { at = 0 })
  local why = a:run { tmax = 2, steady = false }
  b:run { tmax = 0.5, steady = false }
  T.ok(why == "stopped" and a.t == 0.5 and a:hash() == b:hash() and a.landing_step_end == b.landing_step_end,
    ("%s: stop_at(0.5) lands on 0.5 as tmax = 0.5 does (t = %.17g, landing %s, %s)"):format(integ, a.t,
      tostring(a.landing_step_end), tostring(b.landing_step_end)))
  a:run { tmax = 1, steady = false }
  b:run { tmax = 1, steady = false }
  T.ok(a.t == b.t and a:hash() == b:hash(), integ .. ": ... and the next run goes on as tmax's does")
  -- a time the step had passed when it was asked: the run ends at that
  -- step's end, no landing back into it
  local c = shell.globe { ntheta = 5, nphi = 8, dt = 1e-2, integrator = integ }
  c:on("after_step", function(sh) sh:stop_at(0.5) end, { at = 1.11 })
  why = c:run { tmax = 3, steady = false }
  T.ok(why == "stopped" and c.t > 1.1 and c.landing_step_end == nil,
    ("%s: stop_at(0.5) asked at t = 1.11 ends there (t = %.17g)"):format(integ, c.t))
end

-- a stop hook and the reason reported
local h = shell.globe { dt = 1e-2 }
h.pressure = 0.1
shell.stop.when(function(sh) return sh:area() > 1500 end, 10):install(h)
r = h:run { tmax = 100 }
T.ok(r == "stopped" and h:area() > 1500 and h.t < 100, "stop.when stops the run")

-- an error in a callback stops at a step boundary, the state stays valid
local e = shell.globe { dt = 1e-2 }
e.pressure = 0.1
e:on("after_step", function(sh) if sh.steps == 50 then error("boom") end end, { name = "bomb" })
local okrun, msg = pcall(e.run, e, { tmax = 10 })
T.ok(not okrun and msg:find("boom", 1, true) and msg:find("bomb", 1, true) and msg:find("test_api.lua", 1, true),
  "callback error names the callback, file and line")
T.ok(msg:find("traceback", 1, true) ~= nil, "callback error carries a traceback")
T.ok(e.steps == 50 and e:area() > 1008, "state valid after a callback error")
local t_before = e.t
r = e:run { tmax = e.t + 1, steady = false }
T.ok(r == "tmax" and math.abs(e.t - (t_before + 1)) < 1e-9, "the shell runs again after a callback error")

-- watches: the batch of crossings, initial report
local w = shell.globe { dt = 1e-2 }
local first, later = 0, 0
w:watch { threshold = 0.15, fn = function(sh, ids, dirs, initial)
  if initial then first = #ids else later = later + #ids end
end }
w.pressure = 0.1
w:run { tmax = 20, steady = false }
T.ok(first == 812 and later > 0, "watch reports all springs first, then crossings")

-- protocols
local q = shell.globe { dt = 1e-2 }
shell.protocol.ramp { t0 = 0, t1 = 1, p0 = 0, p1 = 0.2 }:install(q)
q:run { tmax = 0.5, steady = false }
T.near(q.pressure, 0.1, 0.003, "ramp halfway")
q:run { tmax = 2, steady = false }
T.near(q.pressure, 0.2, 1e-12, "ramp end")
local q2 = shell.globe { dt = 1e-2 }
shell.protocol.table({ { 0, 0.1 }, { 1, 0.3 }, { 2, 0.3 } }):install(q2)
q2:run { tmax = 1.5, steady = false }
T.near(q2.pressure, 0.3, 1e-12, "table protocol")
local q3 = shell.globe { dt = 1e-2 }
shell.protocol.step(0.2, 0.07):install(q3)
q3:run { tmax = 0.1, steady = false }
local before = q3.pressure
q3:run { tmax = 0.3, steady = false }
T.ok(before == 0 and q3.pressure == 0.07, "step protocol")
local q4 = shell.globe { dt = 1e-2 }
shell.protocol.fn(function(sh) return 100 / sh:volume() end, { every = 5 }):install(q4)
q4:run { tmax = 0.2, steady = false }
T.ok(q4.pressure > 0 and q4.pressure < 0.04, "pressure as a function of the volume")

-- clone is independent
local c = q4:clone()
c:step(10)
T.ok(c.steps == q4.steps + 10, "clone steps independently")
T.ok(tostring(s):find("394 vertices", 1, true) ~= nil, "tostring")

-- instruction budget per callback
local b = shell.globe { dt = 1e-2 }
b:set_budget(10000)
b:on("after_step", function() while true do end end)
T.raises(function() b:run { tmax = 1 } end, "instruction budget", "runaway callback stopped by the budget")

-- every method, called on something that is not a shell, raises an error
-- naming the problem instead of crashing
local names = {}
for name in pairs(shell.methods) do names[#names + 1] = name end
table.sort(names)
local all_refused = true
for _, name in ipairs(names) do
  for _, bad in ipairs { 42, "shell", {}, false } do
    local okcall, err = pcall(shell.methods[name], bad)
    if okcall or (type(err) ~= "string" and not shell.util.is_error(err)) then all_refused = false; print("#   " .. name .. " accepted " .. tostring(bad)) end
  end
end
T.ok(all_refused and #names > 20, ("all %d methods refuse a non-shell self"):format(#names))
-- and every method with a shell but garbage arguments either works or raises (no crash)
local g2 = shell.globe { dt = 1e-2 }
for _, name in ipairs(names) do
  -- (not the ones that write files: their bad paths are tested where they live)
  if name ~= "run" and name ~= "step" and not name:find("save") and not name:find("write")
    and not name:find("snapshot") and not name:find("plot") and name ~= "show" and name ~= "export" then
    for _, bad in ipairs { -1, 1e300, 0 / 0, "x", {}, print } do pcall(shell.methods[name], g2, bad, bad) end
  end
end
g2.pressure = 0.1
local A0 = g2:area()
local rg = g2:run { duration = 1, steady = false }
T.ok(rg == "tmax" and g2:area() > A0 and g2:area() < 2 * A0, "garbage arguments to every method leave the shell usable (it still swells)")

-- threads (OpenMP): refused when out of range; where the build has them,
-- the same bits as the serial run
local gt = shell.globe { dt = 1e-2 }
T.ok(gt.threads == 1, "one thread by default")
T.raises(function() gt.threads = 0 end, "threads must be 1", "0 threads refused")
T.raises(function() gt.threads = 1.5 end, "whole number", "fractional threads refused")
T.raises(function() gt.threads = "two" end, "whole number", "threads must be a number")
T.raises(function() shell.globe { threads = -1 } end, "threads must be 1", "globe{threads=-1} refused")
local procs = require("activeshell.core").max_threads()
if procs == 0 then
  T.raises(function() gt.threads = 2 end, "no OpenMP", "a build without OpenMP refuses 2 threads")
else
  local function steps(threads)
    local x = shell.globe { ntheta = 31, nphi = 56, dt = 1e-2, threads = threads }
    x.pressure = 0.1
    for _ = 1, 30 do x:step(); local _ = x.curvature[1] end
    return x:hash(), x.threads
  end
  local h1, t1 = steps(1)
  local h2, t2 = steps(2)
  T.ok(t1 == 1 and t2 == 2 and h1 == h2, ("2 threads end on the serial run's bits (%s, %s)"):format(h1, h2))
end
-- field writes: errors name the script's file and line; read-only is said
do
  local sh = shell.globe { ntheta = 4, nphi = 6 }
  local ok, err = pcall(function() sh.presure = 1 end)
  T.ok(not ok and tostring(err):find("test_api.lua:%d+: shell has no writable field 'presure'"), "a misspelt field names file:line: " .. tostring(err))
  ok, err = pcall(function() sh.nv = 5 end)
  T.ok(not ok and tostring(err):find("read%-only") and tostring(err):find("test_api.lua:%d+:"), "a read-only field says so: " .. tostring(err))
  ok, err = pcall(function() sh.dt = "x" end)
  T.ok(not ok and tostring(err):find("test_api.lua:%d+: dt must be a number"), "a bad value names file:line")
  T.ok(sh.nv == 20 and sh.K ~= nil and sh.area ~= nil and sh[1] == nil, "properties, views, methods; a key that is no name reads nil")
  -- a name that is none of them is a slip, refused at its line (it read nil:
  -- print(s.presure) printed nil, s:aera() was "attempt to call a nil value")
  ok, err = pcall(function() return sh.presure end)
  T.ok(not ok and tostring(type(err) == "table" and err.message or err):find("test_api.lua:%d+: shell has no field or method 'presure' %(did you mean 'pressure'%?%)"),
    "reading a misspelled field names the one meant: " .. tostring(type(err) == "table" and err.message or err))
  ok, err = pcall(function() return sh:aera() end)
  T.ok(not ok and tostring(type(err) == "table" and err.message or err):find("shell has no field or method 'aera'", 1, true), "calling a method that does not exist names it")
end
T.done()
