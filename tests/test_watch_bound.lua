-- The watches' bound (src/run/watch_bound.c): a curvature watch skips the
-- steps on which it can prove, from how far the vertices moved, that no
-- spring crossed. The promise is that a run is bitwise the one that
-- compares at every step (s.watch_bound = false): the same hash, steps,
-- stop, switches, force evaluations and the watch's calls and crossings.
-- (A skipped comparison still makes the next step's forces where the
-- comparison's pass would have, so that what a callback, a sync or a
-- switch of path then takes is the same.) Each case runs twins, with the bound and without, through
-- the same segments, and compares them; the hostile cases are callbacks
-- that change what the bound assumed (positions, the angle, the pole,
-- the bound itself) while it holds.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"

local function stats_of(s)
  local out = {}
  for _, c in ipairs(s:stats().callbacks) do
    if c.type == "watch" then out[#out + 1] = c end
  end
  return out
end

-- a rule of the paper's kind, with its own threshold and record of switches
local function rule(thr, soft)
  local log = {}
  return log, function(s)
    return s:watch { threshold = thr, fn = function(sh, ids, dirs)
      for i = 1, #ids do
        sh.K[ids[i]] = dirs[i] < 0 and (soft or 0.3) or 1.0
        log[#log + 1] = sh.steps * 100000 + ids[i] * (dirs[i] < 0 and -1 or 1)
      end
    end }
  end
end

local function logsum(log)
  local h = 0
  for i = 1, #log do h = (h * 31 + log[i]) % 2147483647 end
  return #log .. ":" .. h
end

-- Runs make(s) on two shells from build(), with and without the bound,
-- through segments of steps; returns whether they agree, a description,
-- and the bound's stats (skipped, compared of its first watch).
local function twins(build, make, segs, toggles)
  local res = {}
  for k, on in ipairs { true, false } do
    local s = build()
    s.watch_bound = on
    local logs = make(s)
    local r = { fe = 0, out = {} }
    for _, n in ipairs(segs) do
      local fe0 = s.force_evals
      local why = s:run { max_steps = n, steady = false }
      r.fe = r.fe + (s.force_evals - fe0)
      r.out[#r.out + 1] = tostring(why) .. "/" .. s:hash() .. "/" .. s.steps
    end
    for i, log in ipairs(logs or {}) do
      r.out[#r.out + 1] = "w" .. i .. "=" .. (type(log[1]) == "string" and table.concat(log, ",") or logsum(log))
    end
    r.skipped, r.compared = 0, 0
    for i, w in ipairs(stats_of(s)) do
      r.out[#r.out + 1] = ("c%d=%d/%d"):format(i, w.calls, w.crossings)
      r.skipped, r.compared = r.skipped + w.skipped, r.compared + w.compared
    end
    r.key = table.concat(r.out, " ")
    res[k] = r
  end
  local a, b = res[1], res[2]
  local dfe = b.fe - a.fe
  local ok = a.key == b.key and dfe == 0 and (toggles or b.skipped == 0)
  return ok, ("%s | %s | force_evals %d/%d, skipped %d"):format(a.key, ok and "same" or b.key, a.fe, b.fe,
    a.skipped or 0), a.skipped or 0, a.compared or 0
end

-- 1. From the paper's prepared state, models 1-3 at pressures around their
-- transitions: the realistic case. The shape moves fast after the
-- pressure step, and the bound begins to skip once it slows (model 1 at
-- p = 0.05: from about t = 200 after it); model 3 chatters and skips
-- little.
local prepared = shell.paper.prepare { dt = 1e-2 }
local total_skipped, total_steps = 0, 0
for _, m in ipairs { "model1", "model2", "model3" } do
  for _, p in ipairs { 0.02, 0.05, 0.08 } do
    local ok, desc, skipped = twins(function()
      local s = prepared:clone()
      s.pressure = p
      return s
    end, function(s) shell.models[m]():install(s) end, { 14000, 1, 14000 })
    if m ~= "model3" then total_skipped, total_steps = total_skipped + skipped, total_steps + 28001 end
    T.ok(ok, ("%s p=%g from the prepared state: bitwise the run that compares every step (%s)"):format(m, p, desc))
  end
end
T.ok(total_skipped > total_steps / 5,
  ("the bound skips steps in models 1 and 2 (%d of %d)"):format(total_skipped, total_steps))

-- the state at which the bound holds for long: model 1 near its rest
local relaxed = prepared:clone()
relaxed.pressure = 0.05
shell.models.model1():install(relaxed)
relaxed:run { max_steps = 40000, steady = false }
relaxed = relaxed:clone() -- (without the rule)

-- 2. Small globes over the settings the bound must respect: integrators
-- (the grid's rows and the AoS path), both angles, both poles, fix_drift,
-- threads, thresholds below zero, at zero, far above, and near the
-- curvature itself.
local ints = { "exp", "verlet", "euler", "gjf", "rk4" }
local n = 0
for ii, int in ipairs(ints) do
  for _, ang in ipairs { "exact", "chord" } do
    for _, pole in ipairs { "circle", "ring" } do
      for _, thr in ipairs { -1, 0, 0.12, 0.2, 1e300 } do
        n = n + 1
        local fd, threads = n % 3 == 0, n % 4 == 0 and T.threads { 1, 2 }[2] or 1
        local ok, desc = twins(function()
          local s = shell.globe { ntheta = 8 + ii, nphi = 10 + 2 * (n % 3), dt = 1e-2, threads = threads }
          s.integrator, s.angle, s.pole, s.fix_drift, s.pressure = int, ang, pole, fd, 0.15
          return s
        end, function(s)
          local log, add = rule(thr)
          add(s)
          return { log }
        end, { 700, 300 })
        T.ok(ok, ("%s %s %s fix_drift=%s threads=%d threshold=%g: bitwise (%s)"):format(int, ang, pole, tostring(fd),
          threads, thr, desc))
      end
    end
  end
end

-- 3. Callbacks that change, while the bound holds, what it was proved for.
local function from_relaxed()
  local s = relaxed:clone()
  s.pressure = 0.05
  return s
end
local hostile = {
  { "a hook nudging one vertex by 1e-9 every 50 steps", function(s)
    s:on("after_step", function(sh) local x = sh.x[7]; sh.x[7] = { x[1] + 1e-9, x[2], x[3] } end, { every = 50 })
  end },
  { "a hook moving one vertex by 2 every 400 steps", function(s)
    s:on("after_step", function(sh) local x = sh.x[100]; sh.x[100] = { x[1], x[2] + 2, x[3] } end, { every = 400 })
  end },
  { "a hook switching the angle every 300 steps", function(s)
    s:on("after_step", function(sh) sh.angle = sh.angle == "exact" and "chord" or "exact" end, { every = 300 })
  end },
  { "a hook switching the pole's turn every 250 steps", function(s)
    s:on("after_step", function(sh) sh.pole = sh.pole == "circle" and "ring" or "circle" end, { every = 250 })
  end },
  { "a hook switching the bound itself every 70 steps", function(s)
    s:on("after_step", function(sh) sh.watch_bound = not sh.watch_bound end, { every = 70 })
  end },
  { "a hook writing v, K and l0", function(s)
    s:on("after_step", function(sh)
      local v = sh.v[50]; sh.v[50] = { v[1] * 0.5, v[2], v[3] + 1e-3 }
      sh.K[30] = sh.K[30] * 1.01
      sh.l0[31] = sh.l0[31] * 1.0001
    end, { every = 90 })
  end },
  { "a hook reading the positions at every step (the state synced each time)", function(s)
    s:on("after_step", function(sh) local _ = sh.x[3][1] + sh:area() end)
  end },
  { "the ring pole's turn (its curvature is made on s->x, then the steps on the rows)", function(s)
    s.pole = "ring"
  end },
  { "a hook reading the curvature every 40 steps (the values read compared too)", function(s)
    local seen = {}
    s:on("after_step", function(sh)
      local c = sh.curvature
      for i = 1, #c, 29 do seen[#seen + 1] = ("%a"):format(c[i]) end
    end, { every = 40 })
    return { seen }
  end },
  { "a hook raising the pressure, reading the curvature, and setting it back (the curvature's cache outlives it)",
    function(s)
      s:on("after_step", function(sh)
        local p = sh.pressure
        sh.pressure = p * 1.01
        local _ = sh.curvature[5]
        sh.pressure = p
      end, { every = 3 })
    end },
  { "a hook switching fix_drift around a curvature read", function(s)
    s:on("after_step", function(sh)
      sh.fix_drift = true
      local _ = sh.curvature[9]
      sh.fix_drift = false
    end, { every = 10 })
  end },
  { "a watch whose function moves the vertices of the springs it is given", function(s)
    s:watch { threshold = 0.045, initial = false, fn = function(sh, ids)
      for i = 1, #ids do
        local v = sh.a[ids[i]]
        local x = sh.x[v]
        sh.x[v] = { x[1] * (1 + 1e-4), x[2], x[3] }
      end
    end }
  end },
  { "two curvature watches and a length watch", function(s)
    local n = 0
    s:watch { threshold = 0.04, fn = function(sh, ids) n = n + #ids end, initial = false }
    s:watch { threshold = 0.06, fn = function(sh, ids) n = n - #ids end, initial = false }
    s:watch { quantity = "length", threshold = 5, fn = function() end }
  end },
  { "a watch looking every 7 steps", function(s)
    s:watch { threshold = 0.045, every = 7, initial = false, fn = function() end }
  end },
  { "a watch at the current curvature of a spring", function(s)
    s:watch { threshold = s.curvature[200], initial = false, fn = function() end }
  end },
  { "a vertex thrown to 1e150 at step 600 (the run diverges)", function(s)
    s:on("after_step", function(sh) if sh.steps % 1000 == 600 then sh.x[5] = { 1e150, 0, 0 } end end)
  end },
}
for _, h in ipairs(hostile) do
  local ok, desc, skipped = twins(from_relaxed, function(s)
    shell.models.model1():install(s)
    return h[2](s)
  end, { 1500, 1, 999 }, h[1]:find("bound itself") ~= nil)
  T.ok(ok and (skipped > 0 or h[1]:find("diverges")), h[1] .. ": bitwise the run that compares every step, steps skipped (" .. desc .. ")")
end

-- 4. The symmetric path compares at every step (a bound on the wedge
-- saved 1-6%, docs/numerics.md); the network's bound must leave a run
-- that switches between the paths mid-run as it was: the forces the one
-- path hands the other are the ones a comparison would have made.
for _, c in ipairs {
  { "from the relaxed state", function() local s = relaxed:clone(); s.symmetry = "axial"; s.pressure = 0.05; return s end,
    { 3000, 1, 2000 }, true },
  { "switched to the network and back mid-run", function()
    local s = relaxed:clone(); s.symmetry = "axial"; s.pressure = 0.05
    s:on("after_step", function(sh) sh.symmetry = sh.symmetry == "axial" and "none" or "axial" end, { every = 600 })
    return s
  end, { 3000, 1, 2000 } },
  { "on the network, switched to the wedge and back mid-run", function()
    local s = relaxed:clone(); s.pressure = 0.05
    s:on("after_step", function(sh) sh.symmetry = sh.symmetry == "axial" and "none" or "axial" end, { every = 700 })
    return s
  end, { 3000, 1, 2000 } },
} do
  for _, m in ipairs { "model1", "model3" } do
    local ok, desc, skipped = twins(c[2], function(s) shell.models[m]():install(s) end, c[3])
    local want = c[4] and skipped == 0 or (not c[4] and (skipped > 0 or m == "model3"))
    T.ok(ok and want, ("the symmetric path, %s, %s: %s, the same bits (%s)"):format(c[1], m,
      c[4] and "no step skipped" or "the network's steps skipped", desc))
  end
end

-- 5. The count: every step after the first look is compared or skipped.
do
  local s = from_relaxed()
  shell.models.model1():install(s)
  s:run { max_steps = 4000, steady = false }
  local w = stats_of(s)[1]
  T.ok(w.compared + w.skipped == 4001 and w.skipped > 0,
    ("compared + skipped = the first look and every step (%d + %d)"):format(w.compared, w.skipped))
end

-- 6. The environment's default and the field's checks.
do
  local s = shell.globe {}
  T.ok(s.watch_bound == true, "the bound is on by default")
  T.ok(not pcall(function() s.watch_bound = 1 end), "watch_bound refuses a number")
  local c = s:clone()
  s.watch_bound = false
  T.ok(s:clone().watch_bound == false and c.watch_bound == true, "a clone keeps the setting")
end

T.done()
