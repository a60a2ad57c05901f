-- The grid-resident state under hostile use (src/core/resident.c): during
-- a run the paper's passive steps keep x and v in the grid's rows, and
-- s.x, s.v are brought up to date before every callback. Whatever a
-- callback reads or changes must give the bits, the step count and the
-- force count of the AoS path. The oracles here need no switch: the same
-- change made between runs (a run ends synced, and the next packs the
-- rows again), or the same run without the callback.
-- tests/test_resident.c compares with the AoS path itself (s->res_off).
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"

local function globe(o)
  local d = { dt = 1e-2 }
  for k, v in pairs(o or {}) do d[k] = v end
  local s = shell.globe(d)
  s.pressure = 0.1
  return s
end
-- the paper's kind of rule: K switches where the curvature crosses
local function active(s)
  return s:watch { threshold = 0.11, fn = function(sh, ids, dirs)
    for i = 1, #ids do sh.K[ids[i]] = dirs[i] > 0 and 0.3 or 1.0 end
  end }
end
local function same(a, b) return a:hash() == b:hash() and a.steps == b.steps and a.force_evals == b.force_evals end
local function show(a, b)
  return ("%s/%s, steps %d/%d, force evaluations %d/%d"):format(a:hash(), b:hash(), a.steps, b.steps, a.force_evals,
    b.force_evals)
end

-- 1. A hook that computes the curvature (needs={"curvature"}, or the view)
-- and then reads the forces: on the AoS path the curvature's pass makes
-- the forces too, and the next step takes them, so reading them costs no
-- pass. On the rows those forces stayed in the rows, and every read cost
-- one more evaluation (266 for 200 steps instead of 200). The oracle: the
-- same reads between runs of 3 steps (a run starts with the rows dropped).
for _, how in ipairs { "needs", "view" } do
  for _, threads in ipairs(T.threads { 1, 2 }) do
    local a, b = globe { threads = threads }, globe { threads = threads }
    local fa, fb = 0, 0
    local function read(sh)
      local r = how == "view" and sh.curvature[5] or 0
      return r + sh.force[3][1] + sh:net_force()
    end
    a:on("after_step", function(sh) fa = fa + read(sh) end,
      { every = 3, needs = how == "needs" and { "curvature" } or nil })
    a:step(201)
    for _ = 1, 67 do
      b:step(3)
      if how == "needs" then local _ = b.curvature[1] end
      fb = fb + read(b)
    end
    T.ok(same(a, b) and fa == fb, ("%d thread(s), curvature by %s then the forces, from a hook: the bits and force count of the reads between runs (%s)"):format(
      threads, how, show(a, b)))
  end
end

-- A hook whose s:step, s:run and s:relax are refused leaves the run as if
-- it had not been there.
do
  local a, b = globe(), globe()
  active(a); active(b)
  local refused = 0
  a:on("before_force", function(sh)
    for _, f in ipairs { function() sh:step() end, function() sh:run { max_steps = 1 } end, function() sh:relax {} end } do
      local ok, err = pcall(f)
      if not ok and tostring(err):find("shell is running", 1, true) then refused = refused + 1 end
    end
  end, { every = 10 })
  a:step(100)
  b:step(100)
  T.ok(refused == 30 and same(a, b), ("re-entry from a hook is refused (%d of 30) and the run goes on bitwise (%s)"):format(refused, show(a, b)))
end

-- 2. Every way a callback changes the run, made from a hook at steps 40,
-- 41 and 77 (before_force or after_step, passive or active), against the
-- same change made between runs at those steps. fix_drift was the
-- break: the watch's forces, made on the rows without the drift removed,
-- were handed to s->f and then, after the setter had dropped s->f, handed
-- again at the next sync, so the next (AoS) step used forces with the
-- drift in; and fix_drift set and unset in one call stepped with the
-- rows' forces where the AoS path evaluates them again.
local tmp = T.tmpdir()
local writers = {
  x = function(sh) local p = sh.x[20]; sh.x[20] = { p[1] * 1.001, p[2], p[3] } end,
  v = function(sh) local p = sh.v[21]; sh.v[21] = { p[1] + 1e-3, p[2], p[3] } end,
  v_same = function(sh) local p = sh.v[21]; sh.v[21] = { p[1], p[2], p[3] } end,
  pole_x = function(sh) local p = sh.x[sh.north]; sh.x[sh.north] = { p[1], p[2], p[3] * 1.001 } end,
  K = function(sh) sh.K[30] = sh.K[30] == 1 and 0.5 or 1 end,
  l0 = function(sh) sh.l0[31] = sh.l0[31] * 1.001 end,
  K0 = function(sh) sh.K0[32] = 0.9 end,
  reset_K = function(sh) sh:reset_K() end,
  pressure = function(sh) sh.pressure = sh.pressure + 1e-4 end,
  dt = function(sh) sh.dt = sh.dt == 1e-2 and 0.9e-2 or 1e-2 end,
  zeta = function(sh) sh.zeta = sh.zeta + 0.01 end,
  m = function(sh) sh.m = sh.m * 1.01 end,
  t = function(sh) sh.t = sh.t + 0.5 end,
  verlet = function(sh) sh.integrator = sh.integrator == "exp" and "verlet" or "exp" end,
  rk4 = function(sh) sh.integrator = sh.integrator == "exp" and "rk4" or "exp" end,
  euler = function(sh) sh.integrator = sh.integrator == "exp" and "euler" or "exp" end,
  gjf = function(sh) sh.integrator = sh.integrator == "exp" and "gjf" or "exp" end,
  dopri5 = function(sh) sh.integrator = sh.integrator == "exp" and "dopri5" or "exp" end,
  bs32 = function(sh) sh.integrator = sh.integrator == "exp" and "bs32" or "exp" end,
  threads = #T.threads { 2 } > 0 and function(sh) sh.threads = sh.threads == 1 and 2 or 1 end or nil,
  fix_drift = function(sh) sh.fix_drift = not sh.fix_drift end,
  fix_drift_on_off = function(sh) sh.fix_drift = true; sh.fix_drift = false end,
  fix_drift_on_read_off = function(sh) sh.fix_drift = true; local _ = sh.force[1][1]; sh.fix_drift = false end,
  angle = function(sh) sh.angle = sh.angle == "exact" and "chord" or "exact" end,
  pole = function(sh) sh.pole = sh.pole == "circle" and "ring" or "circle" end,
  symmetry = function(sh) sh.symmetry = sh.symmetry == "none" and "axial" or "none" end,
  mark_velocity_full = function(sh) sh:mark_velocity_full() end,
  locate = function(sh) sh:numerics { locate = not sh:numerics().locate } end,
  nudge = function(sh)
    local d = {}
    for i = 1, sh.nv do d[i] = { 0, 0, i % 3 == 0 and 1e-4 or 0 } end
    sh:nudge(d, 1)
  end,
  read_all = function(sh)
    local _ = sh.x[1][1] + sh.v[2][2] + sh.force[3][3] + sh.curvature[4] + sh.length[5] + sh.strain[6] +
      sh.tension[7] + sh:area() + sh:volume() + sh:shape_speed() + sh:stable_dt() + sh:net_force()
    sh:observe(); sh:hash(); sh:stats()
    local _ = sh:kinetic_energy() + sh:spring_energy() + sh:max_force() + sh:asymmetry() + sh:aspect()
    sh:spectrum("long"); sh:fractions()
  end,
  stability = function(sh) pcall(function() sh:stability {} end) end,
  clone_and_step = function(sh) local c = sh:clone(); c:step(3) end,
  save = function(sh) sh:save(tmp .. "/w.ckpt") end,
  export = function(sh) sh:export(tmp .. "/w.npz") end,
  vtk = function(sh) sh:write_vtk(tmp .. "/w") end,
}
local names = {}
for k in pairs(writers) do names[#names + 1] = k end
table.sort(names)
local at = { 40, 41, 77 }
for _, wn in ipairs(names) do
  for _, point in ipairs { "before_force", "after_step" } do
    for _, act in ipairs { false, true } do
      local a, b = globe(), globe()
      if act then active(a); active(b) end
      local hits = {}
      for _, k in ipairs(at) do hits[k] = true end
      a:on(point, function(sh) if hits[sh.steps] then writers[wn](sh) end end)
      a:run { max_steps = 120, steady = false }
      local prev = 0
      for _, k in ipairs(at) do
        b:run { max_steps = k - prev, steady = false }
        writers[wn](b)
        prev = k
      end
      b:run { max_steps = 120 - prev, steady = false }
      T.ok(same(a, b), ("%s from a %s hook, %s: bitwise the change between runs (%s)"):format(wn, point,
        act and "active" or "passive", show(a, b)))
    end
  end
end
-- 3. A checkpoint saved from a hook (before_force or after_step, passive
-- or active, 1 or 2 threads, at steps 1, 37 and 64), loaded and run on:
-- bitwise the uninterrupted run, with its force count (the forces cached
-- in the checkpoint are the rows', handed to s->f at the hook's sync).
for _, point in ipairs { "before_force", "after_step" } do
  for _, act in ipairs { false, true } do
    for _, threads in ipairs(T.threads { 1, 2 }) do
      for _, k in ipairs { 1, 37, 64 } do
        local a = globe { threads = threads }
        if act then active(a) end
        local path = tmp .. "/mid.ckpt"
        a:on(point, function(sh) if sh.steps == k then sh:save(path) end end)
        a:run { max_steps = 150, steady = false }
        local b = shell.load(path)
        if act then active(b) end
        b:run { max_steps = 150 - b.steps, steady = false }
        T.ok(same(a, b), ("a checkpoint saved from a %s hook at step %d (%s, %d thread(s)), loaded and run on: the uninterrupted run (%s)"):format(
          point, k, act and "active" or "passive", threads, show(a, b)))
      end
    end
  end
end

-- 4. Tiny and odd shapes, on more threads than rings: the same bits as on
-- 1 thread (s.threads promises that), active, with a hook writing v.
for _, shape in ipairs { { 3, 4 }, { 3, 6 }, { 4, 4 }, { 5, 8 }, { 3, 40 }, { 40, 4 } } do
  local function scene(threads)
    local s = globe { ntheta = shape[1], nphi = shape[2], threads = threads }
    active(s)
    s:on("after_step", function(sh) local p = sh.v[1]; sh.v[1] = { p[1], p[2] + 1e-4, p[3] } end, { every = 13 })
    s:run { max_steps = 150, steady = false }
    return s
  end
  local one = scene(1)
  for _, threads in ipairs(T.threads { 2, 3, 4 }) do
    local s = scene(threads)
    T.ok(same(one, s), ("%dx%d globe (%d rings) on %d threads: bitwise 1 thread (%s)"):format(shape[1], shape[2],
      shape[1] - 1, threads, show(one, s)))
  end
end

-- 5. A run stopped at step 33 (a hook returning true, a `when=` trigger's
-- hook, shell.interrupt from a hook, an error in a hook), then resumed
-- with that callback removed: bitwise the run never stopped.
for _, how in ipairs { "stop", "when", "interrupt", "error" } do
  for _, point in ipairs { "before_force", "after_step" } do
    for _, act in ipairs { false, true } do
      local a, b = globe(), globe()
      if act then active(a); active(b) end
      local id
      if how == "when" then
        id = a:on(point, function() return true end, { when = function(sh) return sh.steps == 33 end })
      else
        id = a:on(point, function(sh)
          if sh.steps ~= 33 then return end
          if how == "stop" then return true elseif how == "interrupt" then shell.interrupt(true) else error("boom") end
        end)
      end
      local ok = pcall(function() return a:run { max_steps = 100, steady = false } end)
      local k = a.steps
      a:remove(id)
      shell.interrupt(false)
      a:run { max_steps = 100 - k, steady = false }
      b:run { max_steps = 100, steady = false }
      T.ok(ok == (how ~= "error") and k >= 33 and k <= 34 and same(a, b),
        ("stopped by %s in a %s hook (%s) at step %d, resumed: the run never stopped (%s)"):format(how, point,
          act and "active" or "passive", k, show(a, b)))
    end
  end
end

-- 6. A real SIGINT during a grid-resident run (sent from a hook at step
-- 50 through io.popen, which leaves the program's handler in place), in
-- a program of its own (it then exits 130): the run stops at the next
-- step boundary with the state up to date, a checkpoint saved then holds
-- it, and both, run on, are the run never interrupted.
do
  local script = tmp .. "/sigint.lua"
  local f = assert(io.open(script, "w"))
  f:write([==[
local shell = require "activeshell"
local function globe() local s = shell.globe { dt = 1e-2 }; s.pressure = 0.1; return s end
local function active(s)
  return s:watch { threshold = 0.11, fn = function(sh, ids, dirs)
    for i = 1, #ids do sh.K[ids[i]] = dirs[i] > 0 and 0.3 or 1.0 end
  end }
end
local function same(a, b) return a:hash() == b:hash() and a.steps == b.steps and a.force_evals == b.force_evals end
local a, b = globe(), globe()
active(a); active(b)
local id = a:on("after_step", function(sh)
  if sh.steps == 50 then local p = io.popen("kill -INT $PPID"); p:close() end
end)
local r = a:run { max_steps = 200, steady = false }
local path = arg[1]
a:save(path)
shell.interrupt(false)
a:remove(id)
local c = shell.load(path)
active(c)
local at, held = a.steps, c:hash() == a:hash()
a:run { max_steps = 200 - a.steps, steady = false }
c:run { max_steps = 200 - c.steps, steady = false }
b:run { max_steps = 200, steady = false }
print(r, at, held, same(a, b), same(c, b), a:hash(), b:hash(), c:hash())
]==])
  f:close()
  local prog = ACTIVESHELL_PROGRAM or "./activeshell"
  local p = io.popen(("'%s' '%s' '%s' 2>&1"):format(prog, script, tmp .. "/sigint.ckpt"))
  local out = p:read("a")
  local _, _, code = p:close()
  T.ok(out:find("^interrupted\t50\ttrue\ttrue\ttrue\t") ~= nil and code == 130,
    ("SIGINT at step 50: stopped there, the checkpoint holds the state; run on, it and the shell are the run never interrupted; exit %s (%s)"):format(
      tostring(code), (out:gsub("\n", " "))))
end

-- A hook that only reads the curvature leaves the run's bits alone: the
-- curvature's pass makes the forces the next step takes, and they are the
-- plain pass's to the bit (forces.c). Before, they rounded differently
-- (K e^3 (d / L) against K e^3 / L d) and such a run drifted from the run
-- without the hook in the last bits. Passive and active, 1 and 2 threads,
-- by needs and by the view.
for _, act in ipairs { false, true } do
  for _, how in ipairs { "needs", "view" } do
    for _, threads in ipairs(T.threads { 1, 2 }) do
      local a, b = globe { threads = threads }, globe { threads = threads }
      if act then active(a); active(b) end
      a:on("after_step", function(sh) if how == "view" then local _ = sh.curvature[7] end end,
        { every = 2, needs = how == "needs" and { "curvature" } or nil })
      a:step(300)
      b:step(300)
      T.ok(a:hash() == b:hash() and a.steps == b.steps,
        ("%s, %d thread(s), a hook reading the curvature by %s: the bits of the run without it (%s)"):format(
          act and "active" or "passive", threads, how, show(a, b)))
    end
  end
end

T.done()
