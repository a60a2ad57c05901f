-- The symmetric path under hostile use (issue 17, item 4): network-size
-- edges, every option and fixed-step method against the whole network,
-- callbacks that switch paths, close the shell or change the state the
-- wedge caches (quantities, forces), divergence, and edited checkpoints.
-- Each case compares the axial path with the whole network where both
-- can run, so a test fails when the two paths disagree.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"

local function globe(o)
  local d = { dt = 1e-2, ntheta = 9, nphi = 12 }
  for k, v in pairs(o or {}) do d[k] = v end
  return shell.globe(d)
end
local function reldiff(a, b) return math.abs(a - b) / math.max(math.abs(a), math.abs(b), 1e-300) end
-- the same scene on both paths: fn(s) prepares and runs it, returns anything
local function both(o, fn)
  local r = {}
  for _, sym in ipairs { "none", "axial" } do
    local oo = { symmetry = sym }
    for k, v in pairs(o) do oo[k] = v end
    local s = globe(oo)
    s.pressure = 0.1
    r[sym] = { s = s, out = fn(s) }
  end
  return r.none.s, r.axial.s, r.none.out, r.axial.out
end

-- 1. Network sizes and options: the wedge agrees with the network
local function agree(name, o, setup, tmax)
  local f, a = both(o, function(s)
    if setup then setup(s) end
    return s:run { tmax = tmax or 5, steady = false }
  end)
  local wc = 0
  local cf, ca = f.curvature, a.curvature
  for i = 1, f.ns do wc = math.max(wc, reldiff(cf[i], ca[i])) end
  T.ok(f.steps == a.steps and reldiff(f:area(), a:area()) < 1e-12 and reldiff(f:volume(), a:volume()) < 1e-12 and
    wc < 1e-10 and reldiff(f:kinetic_energy(), a:kinetic_energy()) < 1e-9,
    ("%s: A, V, every spring's curvature and the kinetic energy agree (A %.1g, curvature %.1g)"):format(
      name, reldiff(f:area(), a:area()), wc))
end
agree("the smallest globe (nphi = 4, ntheta = 3)", { nphi = 4, ntheta = 3 })
agree("nphi = 4, ntheta = 9", { nphi = 4, ntheta = 9 })
agree("a wide globe (nphi = 400, ntheta = 5)", { nphi = 400, ntheta = 5 }, nil, 1)
agree("fix_drift", {}, function(s) s.fix_drift = true end)
agree("pole = ring", {}, function(s) s.pole = "ring" end)
agree("angle = chord", { angle = "chord" })
if #T.threads { 2 } > 0 then agree("threads = 2", { threads = 2 }) end
agree("zeta = 0", { zeta = 0 })
for _, m in ipairs { "exp", "verlet", "euler", "gjf", "rk4" } do agree("integrator " .. m, { integrator = m }) end

-- 2. A quantity cached on the wedge is stale once the state changes
-- outside a step. Scaled tenfold between runs, every spring's length is
-- above twice the old longest: a new watch with initial=true must report
-- every spring above. Before the fix the wedge gave the lengths cached at
-- the last step of the previous run, every spring below.
do
  local f, a, nf, na = both({}, function(s)
    local id = s:watch { quantity = "length", threshold = 1e9, fn = function() end }
    s:run { tmax = 1, steady = false }
    s:remove(id)
    local longest = 0
    for i = 1, s.ns do longest = math.max(longest, s.length[i]) end
    local X = s.x
    for i = 1, s.nv do local x = X[i]; X[i] = { 10 * x[1], 10 * x[2], 10 * x[3] } end
    local below, n = 0, 0
    s:watch { quantity = "length", threshold = 2 * longest, initial = true, fn = function(_, ids, dirs, initial)
      if initial then
        n = #ids
        for i = 1, #ids do if dirs[i] < 0 then below = below + 1 end end
      end
    end }
    s:run { max_steps = 1, steady = false }
    return { n = n, below = below }
  end)
  T.ok(nf.n == f.ns and nf.below == 0, "the network: a scaled shell's springs are all above the threshold")
  T.ok(na.n == a.ns and na.below == 0,
    ("the wedge: a watch added after the shell was scaled between runs sees the new lengths (%d of %d below)"):format(
      na.below, na.n))
end
-- the same inside one pass: watch 1 scales the shell, watch 2 reads after it
do
  local f, a, cf, ca = both({}, function(s)
    s:run { tmax = 1, steady = false }
    local longest = 0
    for i = 1, s.ns do longest = math.max(longest, s.length[i]) end
    local calls = {}
    s:watch { quantity = "length", threshold = 0, fn = function(sh)
      local X = sh.x
      for i = 1, sh.nv do local x = X[i]; X[i] = { 10 * x[1], 10 * x[2], 10 * x[3] } end
    end }
    s:watch { quantity = "strain", threshold = 1, fn = function(sh, ids, dirs)
      local below = 0
      for i = 1, #ids do if dirs[i] < 0 then below = below + 1 end end
      calls[#calls + 1] = below
    end }
    s:run { max_steps = 2, steady = false }
    return calls
  end)
  T.ok(#cf == 1 and cf[1] == 0, "the network: the second watch sees the first one's scaling in the same pass")
  T.ok(#ca == 1 and ca[1] == 0,
    ("the wedge: so does it, in one call (calls %d, first with %s springs below)"):format(#ca, tostring(ca[1])))
end

-- 3. fix_drift switched by a callback: the force the wedge keeps between
-- steps (verlet, gjf) was made under the other setting. K stiffer near
-- the south pole gives a net axial force, so fix_drift changes it.
for _, m in ipairs { "verlet", "gjf", "exp", "rk4" } do
  local f, a = both({ integrator = m }, function(s)
    s:run { tmax = 1, steady = false }
    for i = 1, s.ns do if s.kind[i] == "long" and s.index[i] < 3 then s.K[i] = 3 end end
    s:on("after_step", function(sh) sh.fix_drift = not sh.fix_drift end)
    s:run { tmax = 3, steady = false }
  end)
  local df, da = f:drift(), a:drift()
  T.ok(reldiff(df, da) < 1e-9 and reldiff(f:area(), a:area()) < 1e-12,
    ("%s, fix_drift toggled every step: the drift agrees with the network's (%.10g, %.10g)"):format(m, df, da))
end

-- 4. Switching paths from every kind of callback
do
  local function flip(sh) sh.symmetry = sh.symmetry == "axial" and "none" or "axial" end
  local f = globe(); f.pressure = 0.1; f:run { tmax = 2, steady = false }
  local s = globe { symmetry = "axial" }; s.pressure = 0.1
  s:on("before_force", flip)
  T.ok(s:run { tmax = 2, steady = false } == "tmax" and reldiff(s:area(), f:area()) < 1e-12,
    "a before_force hook switching the path every step: the network's result")
  s = globe { symmetry = "axial" }; s.pressure = 0.1
  s:on("after_step", function() end, { when = function(sh) flip(sh); return sh.steps % 3 == 0 end })
  for i, q in ipairs { "length", "strain", "tension" } do
    s:watch { quantity = q, threshold = 0.05 * i, fn = function(sh) flip(sh); sh:clone():step(1) end }
  end
  T.ok(s:run { tmax = 2, steady = false } == "tmax" and reldiff(s:area(), f:area()) < 1e-12,
    "switching from a trigger predicate and from watches mid-pass, cloning and stepping the clone: the network's result")
  s = globe { symmetry = "axial" }; s.pressure = 0.1
  local ids = {}
  for i = 1, 4 do
    ids[i] = s:watch { threshold = 0, fn = function(sh)
      for j = 1, 4 do pcall(sh.remove, sh, ids[j]) end
      flip(sh)
    end }
  end
  T.ok(s:run { tmax = 1, steady = false } == "tmax" and #s:stats().callbacks == 0,
    "watches removing every watch mid-pass and switching the path")
end

-- 5. Closing the shell from a callback on the symmetric path
for _, how in ipairs { "hook", "watch", "predicate" } do
  local s = globe { symmetry = "axial" }; s.pressure = 0.1
  local function close(sh) local y <close> = sh end
  if how == "hook" then s:on("after_step", close, { at = 0.5 })
  elseif how == "watch" then s:watch { threshold = 0, fn = close }
  else s:on("after_step", function() end, { when = function(sh) close(sh); return true end }) end
  T.raises(function() s:run { tmax = 1, steady = false } end, "the shell was closed by a callback during the run",
    "a " .. how .. " closing its axial shell ends the run with an error")
end

-- 6. Outputs from callbacks on the wedge, and the outputs agree
do
  local dir = T.tmpdir()
  local s = globe { symmetry = "axial" }; s.pressure = 0.1
  local bad = {}
  s:on("after_step", function(sh)
    local c = sh:clone()
    if c.symmetry ~= "axial" or c:hash() ~= sh:hash() then bad[#bad + 1] = "clone" end
    sh:save(dir .. "/cb.ckpt")
    sh:write_vtk(dir .. "/cb")
    sh:export(dir .. "/cb.npz")
    local l = shell.load(dir .. "/cb.ckpt")
    if l:hash() ~= sh:hash() or l.symmetry ~= "axial" then bad[#bad + 1] = "load" end
  end, { every = 25 })
  s:watch { threshold = 0.08, fn = function(sh) sh:stability {} end }
  T.ok(s:run { tmax = 1, steady = false } == "tmax" and #bad == 0,
    "clone, save, load, write_vtk, export and stability from callbacks: " .. (#bad == 0 and "all agree" or table.concat(bad, ",")))
  os.execute("rm -rf '" .. dir .. "'")
end

-- 7. Divergence on the wedge: the network's message and status
for _, m in ipairs { "exp", "euler", "rk4" } do
  local f, a, rf, ra = both({ integrator = m, dt = 5 }, function(s)
    s.pressure = 1e3
    local r, st = s:run { tmax = 1e4, steady = false }
    return { r = r, msg = st and st.message }
  end)
  T.ok(ra.r == "diverged" and ra.msg == rf.msg and a.steps == f.steps,
    ("%s with dt = 5: diverged at the network's step with its message (%s)"):format(m, tostring(ra.msg)))
end

-- 8. Checkpoints edited to claim the symmetry (the payload's checksum redone)
do
  local dir = T.tmpdir()
  local function fnv(d) -- the header's version, size and length (format 9 on), then the payload
    local h = -3750763034362895579 -- 0xcbf29ce484222325
    for i = 9, 24 do h = (h ~ d:byte(i)) * 0x100000001b3 end
    for i = 33, #d do h = (h ~ d:byte(i)) * 0x100000001b3 end
    return h
  end
  -- the symmetry is the i32 at byte 96 (after the header and 64 bytes of globe and dynamics)
  local function claim(from, to, sym)
    local fh = assert(io.open(from, "rb")); local d = fh:read("a"); fh:close()
    d = d:sub(1, 96) .. string.pack("<i4", sym) .. d:sub(101)
    d = d:sub(1, 24) .. string.pack("<i8", fnv(d)) .. d:sub(33)
    fh = assert(io.open(to, "wb")); fh:write(d); fh:close()
  end
  local s = globe(); s.pressure = 0.1; s:run { tmax = 1, steady = false }
  s:save(dir .. "/sym.ckpt")
  claim(dir .. "/sym.ckpt", dir .. "/e.ckpt", 1)
  local ok, b = pcall(shell.load, dir .. "/e.ckpt")
  T.ok(ok and b.symmetry == "axial" and b:hash() == s:hash(), "a symmetric state edited to claim axial loads as axial")
  T.raises(function() claim(dir .. "/sym.ckpt", dir .. "/e.ckpt", 7); shell.load(dir .. "/e.ckpt") end,
    "malformed data (symmetry)", "an unknown symmetry in a file is refused")
  local x = s.x[9]
  s.x[9] = { x[1], x[2] + 1e-4, x[3] }
  s:save(dir .. "/asym.ckpt")
  T.raises(function() claim(dir .. "/asym.ckpt", dir .. "/e.ckpt", 1); shell.load(dir .. "/e.ckpt") end,
    "vertex 9 is 0.0001 off the C_12-symmetric positions", "an asymmetric state claiming axial is refused by vertex")
  os.execute("rm -rf '" .. dir .. "'")
end

-- 9. Event location switched on during a run: as_run refuses it before the
-- first step, but a callback could turn the symmetric path on, or locate
-- on, mid-run, and the wedge then stepped over the switches silently.
do
  local s = globe(); s.pressure = 0.1
  s:numerics { locate = true }
  s:on("after_step", function(sh) sh.symmetry = "axial" end, { at = 0.5 })
  local ok, err = pcall(s.run, s, { tmax = 1, steady = false })
  T.ok(not ok and tostring(err):find("does not locate switches", 1, true) and s.t < 0.52,
    "a callback switching to axial with locate=true stops the run at the next step: " .. tostring(err))
  s.symmetry = "none"
  T.ok(s:run { tmax = 1, steady = false } == "tmax", "and s.symmetry = 'none' goes on locating")
  local a = globe { symmetry = "axial" }; a.pressure = 0.1
  a:on("after_step", function(sh) sh:numerics { locate = true } end, { at = 0.5 })
  ok, err = pcall(a.run, a, { tmax = 1, steady = false })
  T.ok(not ok and tostring(err):find("does not locate switches", 1, true) and a.t < 0.52,
    "a callback asking for locate=true on the axial path stops the run too: " .. tostring(err))
  T.raises(function() a:step(1) end, "does not locate switches", "and s:step refuses it as well")
end

-- 10. A hook that only reads must not move the steady stop. The steady
-- test took the wedge's speed, or the network's (rounded otherwise) once a
-- hook had expanded the wedge; with vtol one ulp either side of the speed
-- at a step, the run with a no-op hook stopped a step apart.
do
  local dir = T.tmpdir()
  local s = globe { symmetry = "axial" }; s.pressure = 0.1
  s:run { tmax = 50, steady = false }
  s:save(dir .. "/s.ckpt")
  local differ, tried = {}, 0
  for N = 40, 60, 2 do
    local r = shell.load(dir .. "/s.ckpt"); r:run { max_steps = N, steady = false }
    local speed = r:shape_speed()
    for _, k in ipairs { -1, 1 } do
      local steps = {}
      for _, hook in ipairs { false, true } do
        local c = shell.load(dir .. "/s.ckpt")
        if hook then c:on("after_step", function() end) end
        c:run { tmax = 1e4, steady = true, vtol = speed * (1 + k * 2 ^ -52), settle = 0, check_every = 1 }
        steps[hook] = c.steps
      end
      tried = tried + 1
      if steps[false] ~= steps[true] then differ[#differ + 1] = ("%d/%d"):format(steps[false], steps[true]) end
    end
  end
  T.ok(#differ == 0, ("a no-op after_step hook stops the steady run at the same step (%d of %d differ: %s)"):format(
    #differ, tried, table.concat(differ, " ")))
  os.execute("rm -rf '" .. dir .. "'")
end

-- 11. verlet and gjf keep the force of a step's end for the next step. On
-- the wedge it was kept in the wedge only: a run continued from a
-- checkpoint (which holds the network's forces when they are current)
-- evaluated once more than the run that never stopped, and a hook reading
-- s.force paid a whole-network evaluation the network path never pays.
for _, m in ipairs { "verlet", "gjf", "exp" } do
  local dir = T.tmpdir()
  local s = globe { symmetry = "axial", integrator = m }; s.pressure = 0.1
  s:run { tmax = 1, steady = false }
  s:save(dir .. "/a.ckpt")
  s:on("after_step", function(sh) sh:save(dir .. "/b.ckpt") end, { at = 1.5 })
  s:run { tmax = 2, steady = false }
  local l = shell.load(dir .. "/a.ckpt"); l:run { tmax = 2, steady = false }
  local c = shell.load(dir .. "/b.ckpt"); c:run { tmax = 2, steady = false }
  T.ok(l:hash() == s:hash() and c:hash() == s:hash() and l.force_evals == s.force_evals and
    c.force_evals == s.force_evals,
    ("%s: continued from a checkpoint saved between runs or by a hook: bitwise, force evaluations included (%d, %d, %d)"):format(
      m, s.force_evals, l.force_evals, c.force_evals))
  local r = globe { symmetry = "axial", integrator = m }; r.pressure = 0.1
  local h = globe { symmetry = "axial", integrator = m }; h.pressure = 0.1
  local sum = 0
  h:on("after_step", function(sh) local f = sh.force[3]; sum = sum + f[3] end)
  r:run { tmax = 1, steady = false }; h:run { tmax = 1, steady = false }
  -- (exp evaluates at the start of a step: a read before it costs the
  -- network's evaluation on this path, so only the state is compared)
  T.ok(h:hash() == r:hash() and (m == "exp" or h.force_evals == r.force_evals),
    ("%s: a hook reading s.force every step: bitwise the run without it%s (%d, %d)"):format(
      m, m == "exp" and "" or ", force evaluations included", r.force_evals, h.force_evals))
  os.execute("rm -rf '" .. dir .. "'")
end

-- the kept force is the network's only while it is the state's: a pressure
-- changed between runs, and a watch's callback reading s.force before the
-- first step, must see (and the step use) the new pressure's force
for _, m in ipairs { "verlet", "gjf" } do
  local f, a, ff, fa = both({ integrator = m }, function(s)
    s:run { tmax = 1, steady = false }
    s.pressure = 0.3
    local seen
    s:watch { threshold = 0, fn = function(sh) seen = sh.force[3][3] end }
    s:run { tmax = 1.5, steady = false }
    return seen
  end)
  T.ok(reldiff(ff, fa) < 1e-9 and reldiff(f:area(), a:area()) < 1e-12,
    ("%s, pressure changed between runs: the watch reads the new force (%.10g, %.10g) and the run agrees"):format(m, ff, fa))
end

-- 12. Found open by the first adversarial pass, outside the symmetric path's
-- files, and fixed there (`where` says what was wrong)
local function probe(name, good, where)
  T.ok(good, name .. (good and "" or " (" .. where .. ")"))
end
do
  local dir = T.tmpdir()
  -- a callback moving one vertex: the run is refused and the shell stays
  -- "axial" off the subspace; s:save then writes a file no load accepts
  local s = globe { symmetry = "axial" }; s.pressure = 0.1
  s:on("after_step", function(sh) local x = sh.x[9]; sh.x[9] = { x[1], x[2] + 1e-4, x[3] } end, { at = 0.5 })
  pcall(s.run, s, { tmax = 1, steady = false })
  s:save(dir .. "/off.ckpt")
  probe("a shell refused off the subspace saves a checkpoint that loads", (pcall(shell.load, dir .. "/off.ckpt")),
    "src/io/checkpoint.c as_save_mem writes s->symmetry for a state off the subspace; the load then refuses it")
  probe("and clones", (pcall(s.clone, s)), "src/lua/lua_shell.c l_clone: as_set_symmetry refuses the source's state")
  -- divergence by velocities below the runaway length in every coordinate
  local d = globe { symmetry = "axial", integrator = "verlet", dt = 5 }; d.pressure = 1e3
  local _, st = d:run { tmax = 1e4, steady = false }
  local msg = st and st.message or ""
  probe("a divergence names a vertex of the network", not msg:find("near vertex 0:", 1, true),
    "src/numerics/integrators.c as_check_state: no coordinate over runaway_length leaves div_vertex -1 (" .. msg .. ")")
  -- s:mark_velocity_full() (s:relax ends with it) is lost by clones and checkpoints, on both paths
  local v = globe { symmetry = "axial" }; v.pressure = 0.1
  v:run { tmax = 1, steady = false }
  v:mark_velocity_full()
  local c = v:clone()
  v:save(dir .. "/vf.ckpt")
  local l = shell.load(dir .. "/vf.ckpt")
  v:run { tmax = 2, steady = false }; c:run { tmax = 2, steady = false }; l:run { tmax = 2, steady = false }
  probe("a clone after mark_velocity_full runs on bitwise", c:hash() == v:hash(),
    "src/core/network.c as_clone does not copy v_full")
  probe("a checkpoint after mark_velocity_full continues bitwise", l:hash() == v:hash(),
    "src/io/checkpoint.c stores no v_full")
  os.execute("rm -rf '" .. dir .. "'")
end

T.done()
