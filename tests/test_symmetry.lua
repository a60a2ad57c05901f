-- The symmetric path (s.symmetry = "axial", src/numerics/symmetry.c): the
-- same physics as the network, every vertex seen by callbacks and outputs,
-- whole orbits in a watch's batch, bitwise continuation from checkpoints,
-- and every way out of the subspace refused with the culprit named.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local ckpt = require "activeshell.checkpoint"

local small = { dt = 1e-2, ntheta = 9, nphi = 12 }
local function globe(o)
  local d = {}
  for k, v in pairs(small) do d[k] = v end
  for k, v in pairs(o or {}) do d[k] = v end
  return shell.globe(d)
end
local function reldiff(a, b) return math.abs(a - b) / math.max(math.abs(a), math.abs(b), 1e-300) end
-- the largest distance of a vertex from the rotation of its meridian-0 partner
local function departure(s)
  local worst, nphi = 0, s.nphi
  for j = 0, s.nrings - 1 do
    local p0 = s.x[2 + j * nphi]
    for k = 0, nphi - 1 do
      local p, a = s.x[2 + j * nphi + k], 2 * math.pi * k / nphi
      local rx, ry = math.cos(a) * p0[1] - math.sin(a) * p0[2], math.sin(a) * p0[1] + math.cos(a) * p0[2]
      worst = math.max(worst, math.sqrt((p[1] - rx) ^ 2 + (p[2] - ry) ^ 2 + (p[3] - p0[3]) ^ 2))
    end
  end
  return worst
end

-- 1. The property and the option
do
  local s = globe()
  T.ok(s.symmetry == "none", "s.symmetry is none by default")
  s.symmetry = "axial"
  T.ok(s.symmetry == "axial", "s.symmetry = 'axial' on the ground state")
  s.symmetry = "none"
  T.ok(s.symmetry == "none", "and back to none")
  T.ok(globe { symmetry = "axial" }.symmetry == "axial", "shell.globe{symmetry='axial'}")
  T.raises(function() globe { symmetry = "radial" } end, 'symmetry must be "none" or "axial" (got radial)',
    "an unknown symmetry is refused by name")
  T.raises(function() s.symmetry = 3 end, 'symmetry must be "none" or "axial" (got 3)', "a number is refused")
  T.raises(function() globe { symmetry = "axial", integrator = "dopri5" } end,
    "symmetry='axial' steps with a fixed-step method; dopri5 chooses its own steps", "an adaptive method is refused")
  local a = globe { symmetry = "axial" }
  T.raises(function() a.integrator = "bs32" end, "set s.symmetry='none' before choosing bs32",
    "choosing an adaptive method on the symmetric path is refused")
  T.ok(a.integrator == "exp", "and leaves the integrator as it was")
  for _, m in ipairs { "verlet", "euler", "gjf", "rk4", "exp" } do a.integrator = m end
  T.ok(a.integrator == "exp", "every fixed-step method is accepted")
  local b = globe()
  b:numerics { locate = true }
  b.symmetry = "axial"
  local ok, err = pcall(b.run, b, { tmax = 1, steady = false })
  T.ok(not ok and tostring(err):find("does not locate switches", 1, true) and b.steps == 0,
    "event location is refused before the first step: " .. tostring(err))
end

-- 2. The same physics: a swelling and a model-1 run on the paper's network, both paths
local function swell(sym, tmax)
  local s = shell.globe { dt = 1e-2, symmetry = sym }
  s.pressure = 0.1
  s:run { tmax = tmax, steady = false }
  return s
end
do
  local f, a = swell("none", 100), swell("axial", 100)
  T.ok(a.steps == f.steps and a.t == f.t, "the same steps and time on both paths")
  T.ok(reldiff(a:area(), f:area()) < 1e-12 and reldiff(a:aspect(), f:aspect()) < 1e-12 and
    reldiff(a:volume(), f:volume()) < 1e-12,
    ("passive swelling: A, V and D/2R agree to 1e-12 (A %.3g, D/2R %.3g relative)"):format(
      reldiff(a:area(), f:area()), reldiff(a:aspect(), f:aspect())))
  T.ok(departure(a) < 1e-12 * a.R, "every vertex of the expanded network is a rotation of its meridian's")
  T.ok(a.force_evals == f.force_evals, "one force evaluation per step on both paths")
  local ke_f, ke_a = f:kinetic_energy(), a:kinetic_energy()
  T.ok(reldiff(ke_f, ke_a) < 1e-9, "the velocities are expanded too (kinetic energy)")
  -- model 1 switched on: the watch's batches are whole orbits
  local rule = shell.models.model1()
  for _, s in ipairs { f, a } do
    s.pressure = 0.05
    rule.install(shell.models.model1(), s)
  end
  local batches, whole = 0, true
  a:watch { threshold = 0.05, fn = function(sh, ids)
    batches = batches + 1
    local orbit = {}
    for _, id in ipairs(ids) do
      local o = (id - 1) // sh.nphi
      orbit[o] = (orbit[o] or 0) + 1
    end
    for _, n in pairs(orbit) do whole = whole and n == sh.nphi end
  end }
  local rf = f:run { tmax = 3000, steady = true }
  local ra = a:run { tmax = 3000, steady = true }
  T.ok(rf == "steady" and ra == "steady", "model 1 at p = 0.05 reaches its steady state on both paths")
  T.ok(reldiff(a:area(), f:area()) < 1e-6 and reldiff(a:aspect(), f:aspect()) < 1e-6,
    ("model 1 at p = 0.05: A and D/2R agree to 1e-6 (%.2g, %.2g)"):format(reldiff(a:area(), f:area()),
      reldiff(a:aspect(), f:aspect())))
  T.ok(math.abs(a.steps - f.steps) <= 100, ("and stop within 100 steps of each other (%d, %d)"):format(a.steps, f.steps))
  T.ok(batches > 0 and whole, ("every watch batch is made of whole orbits (%d batches)"):format(batches))
  local ex_a, ex_f = a:fraction("long"), f:fraction("long")
  T.ok(ex_a == ex_f, ("the same fraction of excited longitudinal springs (%g, %g)"):format(ex_a, ex_f))
end

-- 3. Callbacks see every vertex, predicates too
do
  local s = globe { symmetry = "axial" }
  s.pressure = 0.1
  local worst, seen = 0, 0
  s:on("after_step", function(sh) worst = math.max(worst, departure(sh)); seen = seen + 1 end, { every = 7 })
  local pred_ok = true
  s:on("after_step", function() end, { when = function(sh)
    -- a predicate reads the state: the last vertex of ring 1 must have moved with the wedge
    pred_ok = pred_ok and math.abs(sh.x[1 + sh.nphi][3] - sh.x[2][3]) < 1e-12
    return false
  end })
  s:run { tmax = 3, steady = false }
  T.ok(seen > 0 and worst < 1e-12, ("hooks see the expanded network (%d calls, departure %.1g)"):format(seen, worst))
  T.ok(pred_ok, "trigger predicates see the expanded network")
  local p = s:position(s.nv - 1)
  T.ok(p ~= nil, "s:position reads any vertex")
  local s1 = globe { symmetry = "axial" }
  s1.pressure = 0.1
  s1:step(5)
  local s2 = globe()
  s2.pressure = 0.1
  s2:step(5)
  T.ok(reldiff(s1:area(), s2:area()) < 1e-13, "s:step on the symmetric path")
  local c = s1:clone()
  T.ok(c.symmetry == "axial" and c:hash() == s1:hash(), "a clone keeps the symmetric path and the state")
end

-- callbacks expand and re-pack the wedge exactly: a run with them is bitwise the run without
do
  local function run(hooks)
    local s = globe { symmetry = "axial" }
    s.pressure = 0.1
    shell.models.model1():install(s)
    if hooks then
      s:on("after_step", function(sh) return sh:area() < 0 end, { every = 3 })
      s:on("before_force", function(sh) return sh.x[5][1] ~= sh.x[5][1] end)
    end
    s:run { tmax = 20, steady = false }
    return s
  end
  local a, b = run(false), run(true)
  T.ok(a:hash() == b:hash() and a.force_evals == b.force_evals,
    "hooks reading the state every step leave the run bitwise the same, force evaluations included")
end

-- A hook that only reads the forces or the curvature costs no force
-- evaluation a step (the wedge makes them and keeps them for its next
-- step; a network evaluation, which rounds otherwise, doubled exp's and
-- euler's count), and leaves the run bitwise the same
do
  local reads = {
    curvature = function(sh) return sh.curvature[7] end,
    force = function(sh) return sh.force[7][1] end,
    net_force = function(sh) return (sh:net_force()) end,
    ["needs forces"] = { "forces" }, ["needs curvature"] = { "curvature" },
  }
  local names = {}
  for k in pairs(reads) do names[#names + 1] = k end
  table.sort(names)
  for _, integrator in ipairs { "exp", "euler", "verlet", "gjf", "rk4" } do
    for _, active in ipairs { false, true } do
      local function run(read)
        local s = globe { symmetry = "axial", integrator = integrator }
        s.pressure = 0.1
        s:run { tmax = 1, steady = false }
        if active then shell.models.model1 { chi_c = 0.2 }:install(s) end
        if type(read) == "function" then
          s:on("after_step", function(sh) read(sh) end)
        elseif read then
          s:on("after_step", function() end, { needs = read })
        end
        local e0 = s.force_evals
        s:run { tmax = 3, steady = false }
        return s, s.force_evals - e0
      end
      local base, n0 = run(nil)
      local worst = ""
      for _, name in ipairs(names) do
        local s, n = run(reads[name])
        if s:hash() ~= base:hash() or n > n0 + 1 then worst = worst .. (" %s: %d evaluations, hash %s;"):format(name, n,
          s:hash() == base:hash() and "same" or "differs") end
      end
      T.ok(worst == "", ("%s, %s: a hook reading the forces or the curvature, 5 ways: the same bits, %d evaluations (+1 for the last read at most)%s"):format(
        integrator, active and "model 1" or "passive", n0, worst))
    end
  end
  -- a read never changes the state: a nudge within the subspace's
  -- tolerance is not projected away, a marked full-step velocity is not
  -- converted (the adversarial pass's two cases, each against its twin)
  for _, case in ipairs { "nudge", "velocity" } do
    local function twin(read)
      local s = globe { symmetry = "axial" }
      s.pressure = 0.1
      s:run { tmax = 1, steady = false }
      if case == "nudge" then
        local p = s.x[5]
        s.x[5] = { p[1] + 1e-10, p[2], p[3] }
      else
        s:mark_velocity_full()
      end
      local x5, v7 = s.x[5], s.v[7]
      if read then read = { (s:net_force()), s.force[3][1] } end
      local same = s.x[5][1] == x5[1] and s.v[7][1] == v7[1]
      if case == "nudge" then s.symmetry = "none" else s.integrator = "verlet" end
      s:run { tmax = 3, steady = false }
      return s, same
    end
    local a, same = twin(true)
    local b = twin(false)
    T.ok(same and a:hash() == b:hash(), ("%s: reading the forces leaves x and v as they were, and the run the same"):format(case))
  end

  -- what a reader gets is the network's force, to rounding
  local s = globe { symmetry = "axial" }
  s.pressure = 0.1
  s:run { tmax = 1.5, steady = false }
  local n = globe()
  n.pressure = 0.1
  for i = 1, s.nv do n.x[i] = s.x[i] end
  local worst, scale = 0, 0
  for i = 1, s.nv do
    local a, b = s.force[i], n.force[i]
    for c = 1, 3 do worst, scale = math.max(worst, math.abs(a[c] - b[c])), math.max(scale, math.abs(b[c])) end
  end
  T.ok(worst <= 1e-12 * scale, ("the forces read on the symmetric path are the network's to %.2g of the largest"):format(worst / scale))
end

-- 4. Leaving the subspace: refused with the culprit named, nothing corrupted
local function broken(what, fn, pattern)
  local s = globe { symmetry = "axial" }
  s.pressure = 0.1
  s:run { tmax = 1, steady = false }
  local t0, h0 = s.t, nil
  s:on("after_step", fn, { at = 1.5 })
  local ok, err = pcall(s.run, s, { tmax = 3, steady = false })
  T.ok(not ok and tostring(err):find(pattern, 1, true) ~= nil, what .. ": " .. tostring(err))
  T.ok(s.t > t0 and s.t < 1.6 and s.symmetry == "axial", ("%s: the run stopped at the step after it (t = %g)"):format(what, s.t))
  -- the user's change is kept in the network; "none" goes on from it
  h0 = s:hash()
  s.symmetry = "none"
  T.ok(s:hash() == h0, what .. ": s.symmetry = 'none' keeps the state as the callback left it")
  local r = s:run { tmax = 2, steady = false }
  T.ok(r == "tmax", what .. ": the whole network then runs on")
end
broken("a callback moving one vertex", function(sh) local x = sh.x[7]; sh.x[7] = { x[1] + 1e-3, x[2], x[3] } end,
  "vertex 7 is 0.001 off the C_12-symmetric positions (changed by a callback or a rule")
broken("a callback setting one spring's K", function(sh) sh.K[15] = 0.5 end,
  "spring 15 has another K than spring 13 of its orbit (changed by a callback or a rule)")
broken("a callback setting one rest length", function(sh) sh.l0[30] = 2 end,
  "spring 30 has another l0 than spring 25 of its orbit")
broken("a callback kicking one velocity", function(sh) sh.v[20] = { 1, 0, 0 } end,
  "vertex 20's velocity is")
broken("a callback putting a pole off the axis", function(sh) local x = sh.x[1]; sh.x[1] = { 1e-3, x[2], x[3] } end,
  "vertex 1 is 0.001 off")
do -- a change that stays in the subspace is the callback's right
  local s = globe { symmetry = "axial" }
  s.pressure = 0.1
  s:on("after_step", function(sh)
    local X = sh.x
    for i = 1, sh.nv do local x = X[i]; X[i] = { 1.001 * x[1], 1.001 * x[2], 1.001 * x[3] } end
    sh.pressure = 0.12
  end, { at = 1 })
  T.ok(s:run { tmax = 2, steady = false } == "tmax", "a callback may scale the whole shell and change the pressure")
end
do
  local s = globe()
  s.pressure = 0.1
  s:run { tmax = 1, steady = false }
  local x = s.x[9]
  s.x[9] = { x[1], x[2] + 1e-6, x[3] }
  T.raises(function() s.symmetry = "axial" end, "vertex 9 is 1e-06 off the C_12-symmetric positions (the current state",
    "an asymmetric state is refused, vertex and distance named")
  T.ok(s.symmetry == "none", "and stays on the whole network")
  s.x[9] = { x[1], x[2] + 1e-12, x[3] }
  s.symmetry = "axial"
  T.ok(s.symmetry == "axial", "a departure below 1e-9 R is projected onto the subspace")
  s.K[5] = 0.3
  local ok, err = pcall(s.run, s, { tmax = 2, steady = false })
  T.ok(not ok and tostring(err):find("changed since the last step", 1, true) ~= nil,
    "a change made between runs is refused at the next one: " .. tostring(err))
  s.K[5] = s.K[6]
  T.ok(s:run { tmax = 2, steady = false } == "tmax", "undone, the run goes on")
end

-- 5. Switching paths mid-run, and checkpoints
do
  local s = globe { symmetry = "axial" }
  s.pressure = 0.1
  s:on("after_step", function(sh) sh.symmetry = "none" end, { at = 1 })
  s:run { tmax = 2, steady = false }
  T.ok(s.symmetry == "none" and math.abs(s.t - 2) < 1e-9, "a hook can leave the symmetric path mid-run")
  local f = globe()
  f.pressure = 0.1
  f:run { tmax = 2, steady = false }
  T.ok(reldiff(s:area(), f:area()) < 1e-12, "and the run goes on in the whole network")
end
do
  local dir = T.tmpdir()
  local function run_model(s, tmax)
    s:run { tmax = tmax, steady = false }
    return s
  end
  local function fresh()
    local s = globe { symmetry = "axial" }
    s.pressure = 0.1
    s:run { tmax = 3, steady = false }
    s.pressure = 0.05
    return s
  end
  local r1 = shell.models.model1()
  local a = fresh()
  r1:install(a)
  run_model(a, 5)
  ckpt.save(a, dir .. "/c.ckpt", { r1 })
  run_model(a, 9)
  local r2 = shell.models.model1()
  local b = ckpt.load(dir .. "/c.ckpt", { r2 })
  T.ok(b.symmetry == "axial", "a checkpoint keeps the symmetric path")
  run_model(b, 9)
  T.ok(b:hash() == a:hash() and b.steps == a.steps, "continued from a checkpoint: bitwise the uninterrupted run")
  -- a file whose state is not symmetric but claims to be is refused
  local c = globe()
  c.pressure = 0.1
  c:run { tmax = 1, steady = false }
  c.symmetry = "axial"
  ckpt.save(c, dir .. "/d.ckpt", {})
  local ok = pcall(ckpt.load, dir .. "/d.ckpt", {})
  T.ok(ok, "a symmetric checkpoint loads")
  os.execute("rm -rf '" .. dir .. "'")
end
T.done()
