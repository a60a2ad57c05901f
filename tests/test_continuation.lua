-- Bitwise continuation from any step (issue 12, class 5): for every
-- integrator, with a rule installed, a run saved at a random step (not a
-- multiple of the steady-state check interval) and continued from the
-- file ends at the same step with the same hash as the run that never
-- stopped. A small network keeps it fast; the code paths are the same.
local T = dofile("tests/tap.lua")
local shell = require "activeshell"
local ckpt = shell.checkpoint
local dir = T.tmpdir()
local function prepared(integ)
  local s = shell.globe { ntheta = 8, nphi = 12, dt = 2e-2, integrator = integ }
  s.pressure = 0.1
  s:run { tmax = 20, steady = false }
  s.pressure = 0.05
  return s
end
math.randomseed(7)
for _, integ in ipairs { "exp", "verlet", "euler", "gjf", "rk4", "bs32", "dopri5" } do
  local base = prepared(integ)
  local p = dir .. "/base.ckpt"
  base:save(p)
  local function fresh() local s = shell.load(p); return s end
  local run = { tmax = 3000, steady = true, vtol = 1e-5, settle = 1 }
  local a = fresh(); local rule = shell.models.model1 { chi_c = 0.1 }; rule:install(a)
  local ra, sa = a:run(run)
  T.ok(ra == "steady" and a:stats().switches > 0, integ .. ": the uninterrupted run switches springs and ends steady")
  for k = 1, 3 do
    local cut = math.random(1, sa.steps - 1)
    local b = fresh(); local rb = shell.models.model1 { chi_c = 0.1 }; rb:install(b)
    b:run { tmax = 3000, max_steps = cut, steady = true, vtol = 1e-5, settle = 1 }
    ckpt.save(b, dir .. "/c.ckpt", { rb })
    local c = ckpt.load(dir .. "/c.ckpt", { shell.models.model1 { chi_c = 0.1 } })
    local rc = c:run(run)
    T.ok(rc == ra and c.steps == a.steps and c:hash() == a:hash(), ("%s: continued from step %d ends at step %d (%d), %s"):format(integ, b.steps, c.steps, a.steps, rc))
  end
end
-- With located switches (locate=true), a step cut at a crossing leaves
-- its rest as the next step: a checkpoint right after such a cut holds it
-- (format 5), so the continued run stays on the dt grid
for _, integ in ipairs { "exp", "verlet", "rk4" } do
  local base = shell.globe { dt = 0.01, integrator = integ }
  base.pressure = 0.1
  base:run { tmax = 500, steady = false }
  base.pressure = 0.05
  local run = { tmax = 520, steady = false }
  local function fresh()
    local s = base:clone()
    s:numerics { locate = true }
    return s
  end
  local a = fresh(); shell.models.model1 {}:install(a); a:run(run)
  local b = fresh(); local rb = shell.models.model1 {}; rb:install(b)
  local saved_t
  b:on("after_step", function(sh)
    local off = math.abs(sh.t / sh.dt - math.floor(sh.t / sh.dt + 0.5)) > 1e-6
    if off and not saved_t then ckpt.save(sh, dir .. "/cut.ckpt", { rb }); saved_t = sh.t end
  end)
  b:run(run)
  local c = saved_t and ckpt.load(dir .. "/cut.ckpt", { shell.models.model1 {} })
  if c then c:numerics { locate = true }; c:run(run) end
  T.ok(c and c.steps == a.steps and c.force_evals == a.force_evals and c:hash() == a:hash(),
    ("%s, locate=true: saved right after a cut step (t=%s), continued to the same step, force count and hash"):format(
      integ, tostring(saved_t)))
end
-- On the symmetric path the wedge keeps the force the watch's curvature
-- pass made for the next step; a loaded shell takes it back from the file
-- (exactly the expansion the sync wrote), so the continued run makes no
-- force evaluation more
for _, integ in ipairs { "exp", "euler", "verlet", "rk4" } do
  local base = shell.globe { dt = 0.01, integrator = integ, symmetry = "axial" }
  base.pressure = 0.1
  base:run { tmax = 500, steady = false }
  base.pressure = 0.05
  local run = { tmax = 520, steady = false }
  local a = base:clone(); shell.models.model1 {}:install(a); a:run(run)
  local b = base:clone(); local rb = shell.models.model1 {}; rb:install(b)
  b:run { tmax = 520, max_steps = 777, steady = false }
  ckpt.save(b, dir .. "/axial.ckpt", { rb })
  local c = ckpt.load(dir .. "/axial.ckpt", { shell.models.model1 {} })
  c:run(run)
  T.ok(c.symmetry == "axial" and c.steps == a.steps and c.force_evals == a.force_evals and c:hash() == a:hash(),
    ("%s, symmetry=axial: continued from step %d to the same step, hash and force count (%d, %d)"):format(
      integ, b.steps, c.force_evals, a.force_evals))
  -- the loaded state's forces for a reader (the result line's F_net) are
  -- the wedge's, as the shell that saved it read them, not the network's,
  -- which round otherwise (rk4, whose wedge force is not kept at a step's
  -- end: a resume= of a finished run reported another F_net; found by
  -- tests/fuzz_resume.lua); a run after the read, the same steps and count
  ckpt.save(a, dir .. "/axial_end.ckpt", { shell.models.model1 {} })
  local d = ckpt.load(dir .. "/axial_end.ckpt", { shell.models.model1 {} })
  local fa, fd = a:net_force(), d:net_force()
  local same_f = true
  for i = 1, a.nv do for k = 1, 3 do same_f = same_f and a.force[i][k] == d.force[i][k] end end
  a:run { tmax = 530, steady = false }; d:run { tmax = 530, steady = false }
  T.ok(fa == fd and same_f and d.force_evals == a.force_evals and d:hash() == a:hash(),
    ("%s, symmetry=axial: a loaded end state's net force and forces are the run's (%.17g, %.17g), and it runs on alike"):format(
      integ, fd, fa))
end
-- A loaded symmetric state asked s:is_steady{} before its run (paper.run's
-- resume= of a file saved on a steady check step) packs the wedge there;
-- its first step takes the file's force as a step's own packing does (it
-- evaluated it again: one force evaluation more; found by
-- tests/fuzz_resume.lua, a SIGKILL and a resume= from a periodic save)
for _, integ in ipairs { "exp", "euler", "verlet", "gjf" } do
  local a = shell.globe { dt = 0.01, integrator = integ, symmetry = "axial" }
  a.pressure = 0.1
  a:run { tmax = 50, steady = false }
  shell.models.model1 {}:install(a)
  a.pressure = 0.065
  a:run { tmax = 60, steady = false }
  ckpt.save(a, dir .. "/axial_steady.ckpt", { shell.models.model1 {} })
  local c = ckpt.load(dir .. "/axial_steady.ckpt", { shell.models.model1 {} })
  c:is_steady {}
  a:run { tmax = 70, steady = false }
  c:run { tmax = 70, steady = false }
  T.ok(c.steps == a.steps and c.force_evals == a.force_evals and c:hash() == a:hash(),
    ("%s, symmetry=axial: loaded, asked is_steady, then run: the uninterrupted force count and hash (%d, %d)"):format(
      integ, c.force_evals, a.force_evals))
end
-- Hooks of every trigger kind installed by an object (a protocol and a
-- user's hooks, each changing the pressure), saved by a hook at 4 steps
-- (one on an at= time exactly), loaded with checkpoint.load and the object
-- installed again: the same hash as the run never stopped (before format
-- 6 the at= hooks fired again on the load, the period counted from it)
do
  local base = prepared("exp")
  local function bump(f) return function(sh) sh.pressure = sh.pressure * f end end
  local hooks = { install = function(_, s)
    shell.protocol.constant(0.06):install(s)
    s:on("before_force", bump(1.01), { at = s.t + 3, name = "at" })
    s:on("after_step", bump(1.003), { any = { { at = s.t + 3.5 }, { at = s.t + 4.5 } }, name = "any_at" })
    s:on("before_force", bump(1.004), { all = { { every = 10 }, { at = s.t + 4.1234 } }, name = "all_at" })
    s:on("before_force", bump(1 + 1e-5), { after = s.t + 5, name = "after" })
    s:on("after_step", bump(1 - 1e-5), { before = s.t + 2, name = "before" })
    s:on("before_force", bump(1 + 1e-4), { period = 0.73, name = "period" })
    s:on("after_step", bump(1 - 2e-4), { every = 53, phase = 5, name = "every" })
  end }
  local p = dir .. "/hooks_base.ckpt"
  base:save(p)
  local a = shell.load(p); hooks:install(a)
  a:run { tmax = base.t + 8, steady = false }
  for _, cut in ipairs { 1, 150, 300, 451 } do -- (step 150: t = t0 + 3, the at= time)
    local b = shell.load(p); hooks:install(b)
    b:on("after_step", function(sh) if sh.steps - base.steps == cut then ckpt.save(sh, dir .. "/hooks.ckpt", {}) end end,
      { name = "save" })
    b:run { tmax = base.t + 8, steady = false }
    local c = ckpt.load(dir .. "/hooks.ckpt", { hooks })
    c:run { tmax = base.t + 8, steady = false }
    T.ok(c.steps == a.steps and c:hash() == a:hash() and c.pressure == a.pressure,
      ("hooks of every trigger kind: saved at step %d after the start, continued to the same hash (p %.17g, %.17g)"):format(
        cut, c.pressure, a.pressure))
  end
end
-- The run from the file p with the object first installed, to t = stop
-- (a), and the same run split at t = cut, saved and continued through
-- checkpoint.load with the object again installed (c)
local function split_at(p, first, again, cut, stop)
  local a = shell.load(p); first:install(a)
  a:run { tmax = stop, steady = false }
  local b = shell.load(p); first:install(b)
  b:run { tmax = cut, steady = false }
  ckpt.save(b, dir .. "/split.ckpt", {})
  local c = ckpt.load(dir .. "/split.ckpt", { again })
  c:run { tmax = stop, steady = false }
  return a, c
end
local function same_run(a, c) return c.steps == a.steps and c:hash() == a:hash() and c.pressure == a.pressure end
-- Two unnamed period hooks of one period, each with its own t0 and
-- function, installed again through checkpoint.load's object in the other
-- order (their s:on calls on other lines: paired by their functions'
-- lines, the origin's code): each keeps its own marks (they swapped them)
do
  local base = prepared("exp")
  local p = dir .. "/twins_base.ckpt"
  base:save(p)
  local t0 = base.t
  local function twins(reversed)
    return { install = function(_, s)
      local function up(sh) sh.pressure = sh.pressure * (1 + 1e-3) end
      local function down(sh) sh.pressure = sh.pressure * (1 - 2e-3) end
      if reversed then
        s:on("after_step", down, { period = 0.5, t0 = t0 + 0.3 })
        s:on("after_step", up, { period = 0.5, t0 = t0 + 0.1 })
      else
        s:on("after_step", up, { period = 0.5, t0 = t0 + 0.1 })
        s:on("after_step", down, { period = 0.5, t0 = t0 + 0.3 })
      end
    end }
  end
  local a, c = split_at(p, twins(false), twins(true), t0 + 2.05, t0 + 6)
  T.ok(same_run(a, c), ("two period hooks of one period installed again in the other order: each its own marks (p %.17g, %.17g)"):format(
    c.pressure, a.pressure))
end
-- Closures of one line (one origin), period hooks of one period, each
-- with its own t0 and its own factor (an upvalue), installed again in
-- every order of the three, at both points, bare and inside any= (with an
-- at= that never comes): each keeps its own t0 and marks. They paired by
-- order, and an order other than the first swapped their marks (the same
-- pressure at the end, another hash).
do
  local base = prepared("exp")
  local p = dir .. "/loop_base.ckpt"
  base:save(p)
  local t0 = base.t
  local orders = { { 1, 2, 3 }, { 1, 3, 2 }, { 2, 1, 3 }, { 2, 3, 1 }, { 3, 1, 2 }, { 3, 2, 1 } }
  for _, point in ipairs { "after_step", "before_force" } do
    for _, nested in ipairs { false, true } do
      local function loop(order)
        return { install = function(_, s)
          for _, k in ipairs(order) do
            local trig = { period = 0.5, t0 = t0 + 0.1 * k }
            if nested then trig = { any = { trig, { at = 1e9 } } } end
            s:on(point, function(sh) sh.pressure = sh.pressure * (1 + k * 1e-3) end, trig)
          end
        end }
      end
      for i, order in ipairs(orders) do
        local a, c = split_at(p, loop(orders[1]), loop(order), t0 + 2.05, t0 + 6)
        T.ok(same_run(a, c), ("%s period hooks of one line%s installed again in the order %s: each its own marks (hash %s, %s)"):format(
          point, nested and " (inside any)" or "", table.concat(order, ""), c:hash(), a:hash()))
      end
    end
  end
end
-- Closures of one line with the same trigger (every=10), told apart by
-- their own values alone (a name and a time, upvalues), each removing
-- itself at its own time: split after one and after two removed
-- themselves, installed again in every order of the three (a loop over
-- pairs): the removed ones stay removed, the live ones run on. They paired
-- by order, and another order removed the wrong closures again.
do
  local base = prepared("exp")
  local p = dir .. "/alike_base.ckpt"
  base:save(p)
  local t0 = base.t
  local until_t = { a = 1.1, b = 2.3, c = 3.7 }
  local orders = { "abc", "acb", "bac", "bca", "cab", "cba" }
  local function alike(order)
    return { install = function(_, s)
      local due = {} -- the live closures' factors, applied by name (their order would round otherwise)
      for name in order:gmatch(".") do
        local stop, factor, id = t0 + until_t[name], 1 + name:byte() * 1e-6
        id = s:on("after_step", function(sh)
          due[name] = factor
          if sh.t > stop then sh:remove(id) end
        end, { every = 10 })
      end
      s:on("after_step", function(sh)
        for _, name in ipairs { "a", "b", "c" } do sh.pressure = sh.pressure * (due[name] or 1) end
        due = {}
      end, { every = 10, name = "apply" })
    end }
  end
  for _, cut in ipairs { 2, 3 } do
    for _, order in ipairs(orders) do
      local a, c = split_at(p, alike("abc"), alike(order), t0 + cut, t0 + 6)
      T.ok(same_run(a, c), ("closures of one line told by their values, split after %d removed themselves, installed again as %s: the uninterrupted hash (%s, %s)"):format(
        cut - 1, order, c:hash(), a:hash()))
    end
  end
end
-- A hook another shell's callback removes leaves a removed hook in its
-- shell's file: while its shell is not running (the other shell's run
-- between this one's), and while it runs the outer run (its own hook runs
-- the other shell). A load that installs it again removes it again (it
-- left none: the pulse, never fired in the run, fired after the load)
do
  local base = prepared("exp")
  local p = dir .. "/two_base.ckpt"
  base:save(p)
  local t0 = base.t
  local function pulse(s)
    return s:on("before_force", function(sh) sh.pressure = sh.pressure * 1.05 end, { at = t0 + 4, name = "pulse" })
  end
  local function other_removes(s, id) -- a small shell whose one-shot takes s's hook off
    local o = shell.globe { ntheta = 4, nphi = 4, dt = 0.02 }
    o:on("after_step", function() s:remove(id) end, { at = 0.04, name = "taker" })
    return o
  end
  -- not running: the other shell runs between this one's runs (at t0 + 1)
  local taken = { install = function(_, s)
    local id = pulse(s)
    s:run { tmax = t0 + 1, steady = false }
    other_removes(s, id):run { max_steps = 5, steady = false }
  end }
  local a, c = split_at(p, taken, { install = function(_, s) pulse(s) end }, t0 + 2, t0 + 6)
  T.ok(c:pending_hooks() == nil and same_run(a, c),
    ("a hook another shell's callback removed (its shell not running): removed again on the load (p %.17g, %.17g)"):format(
      c.pressure, a.pressure))
  -- running: its own one-shot at t0 + 1 runs the other shell
  local outer = { install = function(_, s)
    local id = pulse(s)
    s:on("after_step", function() other_removes(s, id):run { max_steps = 5, steady = false } end,
      { at = t0 + 1, name = "outer" })
  end }
  a, c = split_at(p, outer, outer, t0 + 2, t0 + 6)
  T.ok(same_run(a, c), ("a hook another shell's callback removed in the outer run: removed again on the load (p %.17g, %.17g)"):format(
    c.pressure, a.pressure))
end
os.execute("rm -rf '" .. dir .. "'")
T.done()
