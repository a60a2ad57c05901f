-- stop.stationary and the model scripts' window=: a chattering run (model
-- 3 at low pressure, whose polar springs switch at chi_c for ever) stopped
-- once the means of A and D/2R stay put, with what it reports, its bad
-- options, and its continuation from a checkpoint, bitwise.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local dir = T.tmpdir()

-- the paper's preparation once, at dt = 1e-2 (the runs below load it)
local prep = dir .. "/prep.ckpt"
local function args(list)
  local all = { "dt=0.01", "prep=" .. prep }
  for _, v in ipairs(list) do all[#all + 1] = v end
  return shell.paper.args({}, all)
end
local function run(model, list, setup)
  local a = args(list)
  local _, f = shell.paper.run(model, shell.models[model] { chi_c = a.chi_c }, a, setup)
  return f
end

-- model 3 at p = 0.05 never reaches an absorbing state: it runs to tmax
-- without window= (the paper's criterion), and stops well before with it
local long = run("model3", { "p=0.05" })
local still = run("model3", { "p=0.05", "window=50" })
T.ok(long.status == "tmax" and long.t > 4999, ("without window=, model 3 at p=0.05 runs to tmax (got %s at t=%g)"):format(long.status, long.t))
T.ok(still.status == "stationary" and still.t < 1200,
  ("with window=50 it stops as stationary before t = 1200 (got %s at t=%.17g)"):format(still.status, still.t))
-- its window means are the state the long run ends in (the shape is at
-- rest while springs flicker): A and D/2R to 1e-4
T.near(still.A / long.A, 1, 1e-4, "the stationary A is the long run's end")
T.near(still.AR / long.AR, 1, 1e-4, "the stationary D/2R is the long run's end")
T.ok(still.chatter > 0 and still.osc_A >= 0 and still.osc_A < 1e-3 and still.osc_AR >= 0 and still.A_last and still.AR_last,
  ("it reports its switching rate and its spread (chatter=%s osc_A=%s osc_AR=%s)"):format(still.chatter, still.osc_A, still.osc_AR))
T.ok(long.chatter == nil and long.A_last == nil, "a run without window= has no such fields")

-- an absorbing state ends steady as before, with the same bits: the
-- criterion only reads the shape
local m1 = run("model1", { "p=0.05" })
local m1w = run("model1", { "p=0.05", "window=20" })
T.ok(m1w.status == "steady" and m1w.hash == m1.hash and m1w.t == m1.t,
  ("model 1 with window=20 ends steady, the same hash (%s, %s)"):format(m1w.hash, m1.hash))

-- continued from a checkpoint at any time (a window's middle, its edge, a
-- sample's time, just before the stop) it stops at the same step, bitwise
local ck = dir .. "/run.ckpt"
for _, split in ipairs { "520", "777.7", "800", "850.005", "949.99" } do -- (520: inside the first window, of 51 samples)
  os.remove(ck)
  run("model3", { "p=0.05", "window=50", "tmax=" .. split, "checkpoint=" .. ck })
  local a = shell.paper.args({}, { "resume=" .. ck, "window=50" })
  local _, f = shell.paper.run("model3", shell.models.model3 { chi_c = a.chi_c }, a)
  T.ok(f.status == "stationary" and f.hash == still.hash and f.t == still.t and f.A == still.A and f.chatter == still.chatter,
    ("split at t=%s and resumed, it stops as the whole run (t=%.17g %s, want t=%.17g %s)"):format(split, f.t, f.hash, still.t, still.hash))
end
-- a file of a run that ended stationary is that end (not a run on to the
-- next window): the same fields again
os.remove(ck)
run("model3", { "p=0.05", "window=50", "checkpoint=" .. ck })
local a = shell.paper.args({}, { "resume=" .. ck, "window=50", "tmax=6000" })
local _, again = shell.paper.run("model3", shell.models.model3 { chi_c = a.chi_c }, a)
T.ok(again.status == "stationary" and again.t == still.t and again.hash == still.hash and again.A == still.A,
  ("resumed from a stationary end, the same end (t=%.17g %s)"):format(again.t, again.hash))
-- window= is the run's: another one on resume= is refused
T.raises(function()
  local b = shell.paper.args({}, { "resume=" .. ck })
  shell.paper.run("model3", shell.models.model3 { chi_c = b.chi_c }, b)
end, "the run it holds has window=50, not 0", "resume= with another window is refused")

-- a protocol's later change of p holds the stop: no window begun before it counts
local t_step
local held = run("model3", { "p=0.05", "window=50" }, function(s, r)
  t_step = r.t_on + 1000
  shell.protocol.step(t_step, 0.02):install(s)
end)
T.ok(held.status == "stationary" and held.t >= t_step + 150 and held.p_end == 0.02,
  ("a step of p at t=%g holds the stop until three windows after it (stopped at t=%.17g, p_end=%g)"):format(t_step, held.t, held.p_end))

-- a staircase's level that becomes stationary ends there, as a steady one
-- does, its row the window's means; split in its second level and resumed,
-- the same levels and bits
local function stairs_run(list)
  local a = shell.paper.args({}, list)
  local st = shell.protocol.staircase { from = 0.02, to = 0.06, step = 0.02 }
  local _, f = shell.paper.run("model3", shell.models.model3 { chi_c = a.chi_c }, a, function(sh) st:install(sh) end)
  return f, st:levels()
end
local f3, rows3 = stairs_run { "dt=0.01", "prep=" .. prep, "window=50" }
local all_still = #rows3 == 3
for _, r in ipairs(rows3) do all_still = all_still and r.status == "stationary" end
T.ok(all_still and f3.status == "stationary" and f3.t < 2500,
  ("a model 3 staircase with window=50: every level ends stationary (%d levels, the run %s at t=%.17g)"):format(#rows3, f3.status, f3.t))
T.ok(rows3[3] and rows3[3].A == f3.A and rows3[3].AR == f3.AR and rows3[3].A ~= f3.A_last,
  "its last level's row is the result line's window means, not the flickering state's")
local ck_stairs = dir .. "/stairs.ckpt" -- (ck holds the stationary end the damaged files below are made from)
stairs_run { "dt=0.01", "prep=" .. prep, "window=50", "tmax=1500", "checkpoint=" .. ck_stairs }
local f4, rows4 = stairs_run { "resume=" .. ck_stairs, "window=50" }
local same_rows = #rows4 == #rows3
for i = 1, #rows3 do same_rows = same_rows and rows4[i] and rows4[i].hash == rows3[i].hash and rows4[i].A == rows3[i].A end
T.ok(f4.hash == f3.hash and f4.t == f3.t and same_rows,
  ("split in its second level and resumed: the same levels and hash (%s, want %s)"):format(f4.hash, f3.hash))

-- the library's criterion in a script of one's own
local s = shell.paper.prepare { dt = 1e-2, prep = prep }
s.pressure = 0.05
local rule = shell.models.model3 {}
rule:install(s)
local st = shell.stop.stationary { window = 50 }
st:install(s)
local r, info = s:run { tmax = 5000, steady = true }
T.ok(r == "stopped" and info.stopped_by == "stationary" and st.result and st.result.A == still.A and s.t == still.t,
  ("stop.stationary stops s:run as paper.run's window= does (%s by %s at t=%.17g)"):format(r, tostring(info.stopped_by), s.t))
-- its state through a checkpoint, with the rule's
local sv = dir .. "/own.ckpt"
shell.checkpoint.save(s, sv, { rule, st })
local st2 = shell.stop.stationary { window = 50 }
local s2 = shell.checkpoint.load(sv, { shell.models.model3 {}, st2 })
T.ok(st2.result and st2.result.A == st.result.A and s2.t == s.t, "its windows and result come back from a checkpoint")
s2 = nil
st:remove()
T.ok(#s:stats().callbacks == 1, ("remove takes its hook off (the rule's watch is left: %d)"):format(#s:stats().callbacks))

-- bad options and states, each a usage error naming the problem
T.raises(function() shell.stop.stationary { windw = 5 } end, "unknown option 'windw' (did you mean 'window'?", "a misspelt option")
T.raises(function() shell.stop.stationary { window = 0 } end, "window must be a positive finite number", "window = 0")
T.raises(function() shell.stop.stationary { window = -1 } end, "window must be a positive finite number", "a negative window")
T.raises(function() shell.stop.stationary { wtol = 0 / 0 } end, "wtol must be a positive finite number", "a NaN wtol")
T.raises(function() shell.stop.stationary { name = "" } end, "name must be a non-empty string", "an empty name")
T.raises(function() shell.stop.stationary { switches = 3 } end, "switches must be a function", "switches not a function")
T.raises(function() shell.stop.stationary(5) end, "its options must be a table", "options not a table")
local o = shell.stop.stationary {}
T.raises(function() o.install(s) end, "call it with a colon", "install without the colon")
T.raises(function() o:install(s, 0 / 0) end, "t0 must be a finite number", "a NaN origin")
T.raises(function() o:after(5) end, "install it on a shell first", "after before install")
T.raises(function() o:restore { w = { sumA = "x" } } end, "its windows' sumA must be a finite number", "a state with a string in it")
local good = shell.stop.stationary {}
good:install(s)
local w = good:state().w
w.means = { { 1, 2 }, { 1, 2 }, { 1, 2 }, { 1, 2 } }
T.raises(function() good:restore { w = w } end, "hold 4 windows (at most 3)", "a state of four windows")
w.means = { { 1, "2" } }
T.raises(function() good:restore { w = w } end, "means[1][2] must be a finite number", "a window mean that is not a number")
T.raises(function() shell.stop.stationary { window = 0.1 }:install(s) end, "window=0.1 is shorter than 50 steps of this shell (dt=0.01)",
  "a window shorter than 50 steps (it would close at every step)")
T.raises(function() shell.paper.check(args { "window=0.4" }) end, "window=0.4 is shorter than 50 steps (dt=0.01)",
  "window= shorter than 50 steps is refused before the run")
T.raises(function() shell.paper.check(args { "window=1e-310" }) end, "window must be a positive finite number", "a denormal window")
for _, bad in ipairs { "window=-1", "wtol=0", "wtol=-1" } do
  T.raises(function() shell.paper.check(args { bad }) end, bad:match("^(%a+)") .. " must be", ("paper.check refuses %s"):format(bad))
end

-- a state whose numbers cannot be a run's is refused, each in its own
-- words: a NaN mean compared false with every other and read as agreeing
-- (the run stopped as stationary at the next window, mid-transient)
local function damaged(change)
  local o2 = shell.stop.stationary { window = 50 }
  o2:install(s)
  local t = o2:state()
  t.w.means = { { 1, 2 }, { 1, 2 } }
  change(t)
  return function() o2:restore(t) end
end
for _, c in ipairs {
  { function(t) t.w.sumA = 0 / 0 end, "its windows' sumA must be a finite number", "a NaN sum" },
  { function(t) t.w.means[1][1] = 0 / 0 end, "means[1][1] must be a finite number", "a NaN window mean" },
  { function(t) t.w.means[2][2] = math.huge end, "means[2][2] must be a finite number", "an infinite window mean" },
  { function(t) t.w.n = -5 end, "its windows' n is -5", "a negative count of samples" },
  { function(t) t.w.n = 2.5 end, "its windows' n must be an integer", "a fractional count of samples" },
  { function(t) t.w.t0 = 1e300 end, "its window begins at t=1.0000000000000001e+300, after the shell's", "a window begun after the shell's time" },
  { function(t) t.w.after = 0 / 0 end, "its windows' after is NaN", "a NaN hold" },
  { function(t) t.w.after = math.huge end, "its windows' after is +inf", "a hold for ever" },
  { function(t) t.w.loA = 0 / 0 end, "its windows' loA is NaN", "a NaN extreme" },
  { function(t) t.window = 20 end, "its windows are 20 time units long, not window=50", "another window's state" },
  { function(t) t.result = { A = "x" } end, "its result's A must be a finite number", "a result of a string" },
  { function(t) t.result = {} end, "its result's A must be a finite number (got nothing)", "an empty result" },
  { function(t) t.result = { A = 1, AR = 1, f_lat = 1, f_long = 1, chatter = 0 / 0, osc_A = 0, osc_AR = 0 } end,
    "its result's chatter must be a finite number", "a NaN in the result" },
} do
  T.raises(damaged(c[1]), c[2], "restore refuses " .. c[3])
end
T.raises(function() local o2 = shell.stop.stationary {}; o2:install(s); o2:after(math.huge) end, "t must be a time below +inf",
  ":after(+inf) (the stop held for ever, silently)")
T.ok(pcall(damaged(function(t) t.window = nil end)), "a state saved before its window was kept (this morning's) is taken")

-- the same through resume=: a damaged file is refused in one line naming
-- it, before the run; a file of a run before window= existed goes on with
-- fresh windows from its time
local C = shell.checkpoint
local function forge(from, to, change)
  local fs, extra = C.load_file(from)
  local data = C.decode(extra)
  change(data.objects)
  fs:save(to, C.encode(data))
end
local function resume(path)
  local b = shell.paper.args({}, { "resume=" .. path, "window=50" })
  local _, f = shell.paper.run("model3", shell.models.model3 { chi_c = b.chi_c }, b)
  return f
end
local mid, bad = dir .. "/mid.ckpt", dir .. "/bad.ckpt"
run("model3", { "p=0.05", "window=50", "tmax=800", "checkpoint=" .. mid })
forge(mid, bad, function(o) o.stationary.w.means = { { 0 / 0, 0 / 0 }, { 0 / 0, 0 / 0 } } end)
T.raises(function() resume(bad) end, "resume=" .. bad .. ": the state of its stationary stop: stationary:restore: its windows' means[1][1] must be a finite number",
  "resume= of a file whose window means are NaN is refused (it stopped as stationary at t=850, mid-run)")
forge(mid, bad, function(o) o.stationary = "x" end)
T.raises(function() resume(bad) end, "its state must be a table", "resume= of a file whose stationary state is a string is refused (it was ignored)")
forge(ck, bad, function(o) o.stationary.result = nil end)
T.raises(function() resume(bad) end, "its run ended stationary, but the file holds no result of its stationary stop",
  "resume= of a stationary end without its result is refused (it reported the state's own A as the window mean)")
forge(ck, bad, function(o) o.stationary.result.A = "x" end)
T.raises(function() resume(bad) end, "its result's A must be a finite number", "resume= of a stationary end whose A is a string is refused (A=x was printed)")
forge(mid, bad, function(o) o.paper.args.window, o.paper.args.wtol, o.stationary = nil, nil, nil end)
-- a state saved by this morning's code (no need=, no window): its first
-- window closes by time, as it did then, and the resume is bitwise
run("model3", { "p=0.05", "window=50", "tmax=520", "checkpoint=" .. mid })
forge(mid, bad, function(o) o.stationary.w.need, o.stationary.window = nil, nil end)
local early = resume(bad)
T.ok(early.status == "stationary" and early.hash == still.hash and early.t == still.t,
  ("a state without need= (saved in its first window) resumed stops as the whole run (t=%.17g %s)"):format(early.t, early.hash))
run("model3", { "p=0.05", "window=50", "tmax=800", "checkpoint=" .. mid })
forge(mid, bad, function(o) o.paper.args.window, o.paper.args.wtol, o.stationary = nil, nil, nil end)
local old = resume(bad)
T.ok(old.status == "stationary" and old.hash == still.hash and old.t == still.t,
  ("a file from before window= resumed with window=50 stops as the whole run (t=%.17g %s)"):format(old.t, old.hash))

-- a window is 50 samples, one a mark, whatever the step: at dt = 0.03 (no
-- divisor of the period 1) a window timed from its first sample's time
-- closed a sample late whenever that step overshot its mark more than the
-- last did, or t's rounding drifted past 1e-9 (9 of 31 windows were 51
-- time units long, and the stop came at another window)
do
  local s3 = shell.paper.prepare { dt = 0.03, prep = dir .. "/prep3.ckpt" }
  s3.pressure = 0.05
  shell.models.model3 {}:install(s3)
  local st3 = shell.stop.stationary { window = 50, wtol = 1e-300 } -- (never agrees: every window closes)
  st3:install(s3)
  local t_start, closes, last_w = s3.t, {}, st3:state().w
  s3:on("after_step", function(sh)
    local now = st3:state().w
    if now ~= last_w then closes[#closes + 1], last_w = sh.t, now end
  end)
  s3:run { tmax = 2100, steady = false }
  local worst, prev = 0, t_start
  for _, t in ipairs(closes) do worst, prev = math.max(worst, math.abs(t - prev - 50)), t end
  T.ok(#closes == 31 and worst < 0.03 + 1e-6,
    ("at dt=0.03 each window closes 50 time units after the last, to a step (%d windows, worst %.3g off)"):format(#closes, worst))
end

-- s.t moved back between runs: the windows start again from there, none
-- mixing samples from before and after (they were kept, and the samples
-- stopped until t passed the old next mark). The rewound shell's windows
-- are those of a clone of it given a fresh criterion at the same time.
do
  local g = shell.globe { ntheta = 6, nphi = 8, dt = 1e-2 }
  g.pressure = 0.05
  local sg = shell.stop.stationary { window = 1, wtol = 1e-300 } -- (never agrees: every window closes)
  sg:install(g, 0)
  g:run { tmax = 1.5, steady = false }
  local before = sg:state().w
  T.ok(#before.means == 1 and before.n > 20, ("before the rewind: a window closed, the next half full (%d, %d samples)"):format(#before.means, before.n))
  local c = g:clone()
  g.t, c.t = 0, 0
  local sc = shell.stop.stationary { window = 1, wtol = 1e-300 }
  sc:install(c, 0)
  g:run { tmax = 0.3, steady = false }
  local w = sg:state().w
  T.ok(#w.means == 0 and w.t0 <= 0.3 and w.n >= 14 and w.n <= 16,
    ("rewound to t=0 and run to 0.3: one window begun after the rewind, its samples all since (t0=%.3g, %d windows, %d samples)"):format(w.t0, #w.means, w.n))
  g:run { tmax = 2.2, steady = false }
  c:run { tmax = 2.2, steady = false }
  local a, b = sg:state().w, sc:state().w
  local same = #a.means == 2 and #b.means == 2 and a.n == b.n and a.sumA == b.sumA
  for k = 1, math.min(#a.means, #b.means) do same = same and a.means[k][1] == b.means[k][1] and a.means[k][2] == b.means[k][2] end
  T.ok(same, ("run on to 2.2: the windows of a clone given a fresh criterion at the rewind, bit for bit (%d and %d windows, %d and %d samples)"):format(
    #a.means, #b.means, a.n, b.n))
end

s = nil; collectgarbage()
-- an adaptive run landed on tmax at a window's edge: its last step, past
-- tmax, began a window there (its first sample at the step's end), and the
-- file holds that state; resume= restores it (it was refused as another
-- run's: the window begins after the shell's t), to its end and on to a
-- later tmax as the run never stopped (found by tests/fuzz_resume.lua)
do
  local ck = dir .. "/landed.ckpt"
  local base = { "dt=0.01", "integrator=dopri5", "p=0.07", "t_on=500", "window=50", "band=0.001", "fix_drift=true",
    "locate=true", "checkpoint=" .. ck }
  local function go(more)
    local list = {}
    for _, v in ipairs(base) do list[#list + 1] = v end
    for _, v in ipairs(more) do list[#list + 1] = v end
    local a = shell.paper.args({ band = { 0.0, "hysteresis half-width" } }, list)
    local ok, s, f = pcall(shell.paper.run, "model3", shell.models.model3 { chi_c = a.chi_c, band = a.band }, a)
    return ok and f or { status = "error: " .. tostring(type(s) == "table" and s.message or s) }
  end
  local first = go { "tmax=600" }
  local again = go { "tmax=600", "resume=" .. ck }
  T.ok(first.t == 600 and again.status == first.status and again.hash == first.hash and again.t == first.t,
    ("a landing at a window's edge resumed to its tmax: its end (%s t=%s %s, want t=%s %s)"):format(again.status,
      tostring(again.t), tostring(again.hash), tostring(first.t), tostring(first.hash)))
  local later = go { "tmax=650", "resume=" .. ck }
  os.remove(ck)
  local whole = go { "tmax=650" }
  T.ok(later.hash == whole.hash and later.steps == whole.steps,
    ("and on to tmax=650: the whole run's step and hash (%s %s, want %s %s)"):format(tostring(later.steps),
      tostring(later.hash), tostring(whole.steps), tostring(whole.hash)))
  for _, f in ipairs { ck, ck .. ".lock" } do os.remove(f) end
end
T.done()
