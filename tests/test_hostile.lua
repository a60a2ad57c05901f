-- Hostile scripts (issue 12, classes 1 and 2): callbacks that change the
-- run while it runs, ids and indices at the edges of the integers, and
-- numbers that would mean "always", "never" or "forever". Every case must
-- end in a defined result or one clear error, never a crash or a hang;
-- tests/sanitize.sh runs this file under ASan/UBSan too.
local T = dofile("tests/tap.lua")
local shell = require "activeshell"

local function small() -- a small network: fast, the same code paths
  return shell.globe { ntheta = 6, nphi = 8, dt = 1e-2 }
end

-- 1. removal during a pass is deferred and never skips the next callback
for _, point in ipairs { "before_force", "after_step" } do
  local s = small()
  local calls = { a = 0, b = 0, c = 0 }
  local ida
  ida = s:on(point, function(sh) calls.a = calls.a + 1; sh:remove(ida) end, { name = "a" })
  s:on(point, function() calls.b = calls.b + 1 end, { name = "b" })
  s:step(3)
  T.ok(calls.a == 1 and calls.b == 3, point .. ": a hook removing itself runs once and the next hook every step")
  local idc
  s:on(point, function(sh) if idc then sh:remove(idc); idc = nil end end)
  idc = s:on(point, function() calls.c = calls.c + 1 end)
  s:step(2)
  T.ok(calls.c == 0, point .. ": a hook removed by an earlier one in the same pass does not run after its removal")
end

do -- a watch removing itself and another watch, from its function
  local s = small()
  local n1, n2, id1, id2 = 0, 0
  id1 = s:watch { threshold = 0.2, fn = function(sh) n1 = n1 + 1; sh:remove(id1); sh:remove(id2) end }
  id2 = s:watch { threshold = 0.2, fn = function() n2 = n2 + 1 end }
  s:step(2)
  T.ok(n1 == 1 and n2 == 0 and #s:stats().callbacks == 0, "a watch removing itself and the next watch: both gone, nothing runs twice")
end

do -- removal from a trigger's `when` (also inside all = {...})
  local s = small()
  local fired, id = 0
  id = s:on("after_step", function() fired = fired + 1 end,
    { all = { { when = function(sh) sh:remove(id); return true end } } })
  local after = 0
  s:on("after_step", function() after = after + 1 end)
  s:step(3)
  T.ok(fired == 0 and after == 3, "a hook removed by its own trigger (inside all={}) does not run; the next one does")
  local wid
  wid = s:watch { threshold = 0.2, fn = function() end, every = 1 }
  s:remove(wid)
  T.raises(function() s:remove(wid) end, "no hook or watch with id", "removing twice is refused")
end

-- 2. ids: stale, aliased, not integers
do
  local s = small()
  local id = s:on("after_step", function() end)
  T.raises(function() s:remove(id + 2 ^ 32) end, "no hook or watch", "an aliased id (id + 2^32) is refused")
  T.raises(function() s:remove(id + (1 << 32)) end, "no hook or watch", "an aliased integer id is refused")
  T.raises(function() s:remove(1.5) end, "integer", "a fractional id is refused")
  T.raises(function() s:remove(0 / 0) end, "integer", "a NaN id is refused")
  s:remove(id)
  local id2 = s:on("after_step", function() end)
  T.ok(id2 ~= id, "ids are never reused")
  T.raises(function() s:remove(id) end, "no hook or watch", "a stale id is refused")
end

-- 3. re-entrant calls from a callback
do
  local s = small()
  local errs = {}
  for _, name in ipairs { "step", "run", "relax" } do
    local ok, err = pcall(function()
      s:on("after_step", function(sh)
        if name == "step" then sh:step(1)
        elseif name == "run" then sh:run { tmax = 1 }
        else sh:relax {} end
      end, { name = "reenter_" .. name })
      s:step(1)
    end)
    errs[name] = not ok and tostring(err):find("shell is running", 1, true)
    for _, c in ipairs(s:stats().callbacks) do s:remove(c.id) end
  end
  T.ok(errs.step and errs.run and errs.relax, "s:step, s:run, s:relax from a callback: 'shell is running'")
  local clone_hash, save_ok, added = nil, false, 0
  local dir = T.tmpdir()
  s:on("after_step", function(sh)
    if not clone_hash then
      local c = sh:clone()
      clone_hash = c:hash() == sh:hash()
      sh:save(dir .. "/inside.ckpt")
      save_ok = true
      sh:on("after_step", function() added = added + 1 end)
    end
  end)
  s:step(3)
  T.ok(clone_hash and save_ok, "s:clone and s:save from a callback: the state at that step boundary")
  T.ok(added == 2, "a hook added from a callback first runs in the next pass (" .. added .. " of 2)")
  local l = shell.load(dir .. "/inside.ckpt")
  T.ok(l.steps == s.steps - 2, "the checkpoint saved inside the callback holds that step")
  os.execute("rm -rf '" .. dir .. "'")
end

-- 4. a callback that closes its own shell
do
  local s = small()
  s:on("after_step", function(sh) local y <close> = sh end)
  local ok, err = pcall(s.step, s, 5)
  T.ok(not ok and tostring(err):find("closed by a callback", 1, true), "a callback closing its shell ends the run with an error")
  T.raises(function() s:area() end, "freed", "the closed shell is refused afterwards, not used")
  local s2 = small()
  local gc = getmetatable(s2).__gc
  if gc then
    s2:on("after_step", function(sh) gc(sh) end)
    ok = pcall(s2.step, s2, 2)
    T.ok(not ok, "a callback calling __gc on its shell: an error, no crash")
  else
    T.ok(true, "__gc is not reachable from a script")
  end
end

-- 5. trigger tables: self-containing, too deep, too long, non-finite numbers
do
  local s = small()
  local f = function() end
  local t = {}
  t.all = { t }
  T.raises(function() s:on("after_step", f, t) end, "nested deeper", "a trigger table containing itself is refused")
  local deep = { every = 1 }
  for _ = 1, 40 do deep = { any = { deep } } end
  T.raises(function() s:on("after_step", f, deep) end, "nested deeper", "a trigger nested 40 deep is refused")
  local long = {}
  for i = 1, 1000 do long[i] = { every = 1 } end
  T.raises(function() s:on("after_step", f, { all = long }) end, "at most", "a trigger list of 1000 tables is refused")
  -- a list whose __len answers any integer: refused, naming the length it gave
  for _, n in ipairs { math.mininteger, -1, 17, 1 << 40, math.maxinteger } do
    local odd = setmetatable({}, { __len = function() return n end })
    T.raises(function() s:on("after_step", f, { any = odd }) end, ("(got a length of %d)"):format(n),
      ("a trigger list whose __len is %d is refused naming it"):format(n))
  end
  T.raises(function() s.threads = 1 << 40 end, "(got 1099511627776)", "threads = 2^40 is refused naming it (it said 0)")
  for _, field in ipairs { "every", "at", "period", "t0", "after", "before", "phase" } do
    for _, v in ipairs { 0 / 0, math.huge, -math.huge } do
      local trig = { [field] = v }
      if field == "t0" then trig.period = 1 end
      if field == "phase" then trig.every = 2 end
      local ok, err = pcall(s.on, s, "after_step", f, trig)
      T.ok(not ok and tostring(err):find(field, 1, true), ("trigger %s = %s is refused, naming the field"):format(field, v))
    end
  end
  T.ok(#s:stats().callbacks == 0, "refused triggers leave nothing installed")
end

-- 6. indices at the edges of the integers
do
  local s = small()
  local K1 = s.K[1]
  T.raises(function() s.K[2 ^ 32 + 1] = 0.5 end, "out of range", "s.K[2^32 + 1] = v is refused (no aliasing to K[1])")
  T.raises(function() s.K[(1 << 32) + 1] = 0.5 end, "out of range", "an integer index 2^32 + 1 is refused")
  T.ok(s.K[1] == K1, "K[1] is untouched")
  T.ok(s.K[2 ^ 32 + 1] == nil and s.x[(1 << 33) + 1] == nil and s.K[math.mininteger] == nil,
    "reads beyond the range are nil, whatever their size")
  T.raises(function() s.K[0] = 1 end, "out of range", "index 0 is refused")
  T.raises(function() s:run { max_steps = 1e300 } end, "max_steps", "max_steps = 1e300 is refused")
  T.raises(function() s:run { tmax = 1, check_every = 2 ^ 40 } end, "check_every", "check_every = 2^40 is refused")
end

-- 7. steps that cannot advance time, and tolerances below the arithmetic
do
  local s = small()
  T.raises(function() s.dt = 1e-320 end, "dt must be", "a denormal dt is refused")
  s.t = 1e300
  T.raises(function() s:step(1) end, "cannot advance t", "t + dt == t is refused before the first step")
  s.t = 0
  T.raises(function() s:numerics { event_tol = 1e-320 } end, "event_tol", "a denormal event_tol is refused")
  local m = shell.globe { dt = 1e-2 }
  m.pressure = 0.1
  m:numerics { locate = true, event_tol = 1e-300 }
  m:watch { threshold = 0.1, fn = function(sh, ids) for i = 1, #ids do sh.K[ids[i]] = 0.5 end end }
  local r = m:run { duration = 1, steady = false }
  T.ok(r == "tmax", "located switches with event_tol = 1e-300 finish (bisection stops at the arithmetic's resolution)")
end

-- 8. a budget that pcall cannot swallow
do
  local s = small()
  s:set_budget(10000)
  s:on("after_step", function() while true do pcall(function() while true do end end) end end)
  local ok, err = pcall(s.step, s, 1)
  T.ok(not ok and tostring(err):find("budget", 1, true), "an instruction budget is not swallowed by pcall in the callback")
end
-- the budget's hook is the callback's only (the API fuzzer's finding): a
-- callback's s:set_budget(0) left it armed, and the script then died at an
-- instruction outside any callback, past its own pcall; an inner shell's
-- callback, run from an outer one's, cleared the outer one's budget, which
-- then ran on unbounded
do
  local s = small()
  s:set_budget(1000)
  s:on("after_step", function(sh) sh:set_budget(0) end)
  local ok1 = pcall(s.step, s, 1)
  local ok2, sum = pcall(function() local x = 0 for i = 1, 10000 do x = x + i end return x end)
  T.ok(ok1 and ok2 and sum == 50005000, "a callback that sets its shell's budget to 0: no budget left armed outside it")
  local a, b = small(), small()
  a:set_budget(5000)
  b:set_budget(100000)
  b:on("after_step", function() end)
  local n = 0
  a:on("after_step", function() b:step(1); for _ = 1, 1e7 do n = n + 1 end end)
  local ok, err = pcall(a.step, a, 1)
  T.ok(not ok and tostring(err):find("budget", 1, true) and n < 1e6,
    "an outer callback's budget still holds after it ran another shell's callbacks (" .. n .. " of 10^7 iterations)")
  -- an interrupted inner run cleared every hook, the outer budget's too
  -- (the API fuzzer's finding, left by its pass)
  local core = require "activeshell.core"
  local c, d = small(), small()
  d:set_budget(5000)
  c:on("after_step", function() end)
  n = 0
  d:on("after_step", function()
    core.interrupt(true); local r = c:step(1); core.interrupt(false)
    T.ok(r == "interrupted", "the inner run was interrupted (" .. tostring(r) .. ")")
    for _ = 1, 1e7 do n = n + 1 end
  end, {name = "after_interrupt"})
  ok, err = pcall(d.step, d, 1)
  T.ok(not ok and tostring(err):find("budget", 1, true) and n < 1e6,
    "an outer callback's budget still holds after an interrupted inner run (" .. n .. " of 10^7 iterations)")
end

-- 9. a nudge whose finite field times a finite amplitude overflows: refused
-- before any position is written (it put infinities into x, and exports
-- and VTK files wrote them)
do
  local s = small()
  local h, f = s:hash(), {}
  for i = 1, s.nv do f[i] = { i == s.nv and 1e308 or 0, 0, 0 } end
  local ok, err = pcall(s.nudge, s, f, 1e308)
  T.ok(not ok and tostring(err):find("non-finite position", 1, true) and s:hash() == h,
    "a nudge to an infinite position is refused, the shell unchanged: " .. tostring(err))
end

-- 10. a step cut at a located switch leaves its rest; an adaptive method
-- then shrinks s.dt below it, and the file saved then was refused by the
-- loader (its rest beyond its dt): a rest means nothing once steps adapt
do
  local s = shell.globe { dt = 0.2 }
  s.pressure = 0.1
  s:run { tmax = 20, steady = false }
  s.pressure = 0.09
  shell.models.model1 {}:install(s)
  s:numerics { locate = true, hmax = 1e-3 }
  local cut = false
  for _ = 1, 2000 do
    s:run { tmax = s.t + 0.2, steady = false, max_steps = 1 }
    local k = s.t / 0.2
    if math.abs(k - math.floor(k + 0.5)) > 1e-6 then cut = true break end
  end
  s.integrator = "dopri5"
  s:run { tmax = s.t + 1e-3, steady = false, max_steps = 1 }
  local path = os.tmpname()
  s:save(path)
  local ok, err = pcall(shell.load, path)
  os.remove(path)
  T.ok(cut and ok, "a state saved after a cut step and an adaptive step loads back (" .. tostring(err) .. ")")
end

-- 11. a period whose count of marks overflows a double (t = 1e10 at a
-- period of 1e-300), or whose next mark's product does (t0 = -1.7e308, a
-- period of 1e308): the next mark was +inf, and the run stopped with
-- "its trigger was changed after it was taken". Marks denser than t's
-- doubles fire at every step, a mark beyond every double never; also
-- inside all = {...}, for a watch, and saved and loaded between.
do
  local s = small()
  local n = { dense = 0, nested = 0, far = 0, watch = 0 }
  s:on("after_step", function() n.dense = n.dense + 1 end, { period = 1e-300 })
  s:on("after_step", function() n.nested = n.nested + 1 end, { all = { { period = 1e-307 }, { after = 0 } } })
  s:on("after_step", function() n.far = n.far + 1 end, { period = 1e308, t0 = -1.7e308 })
  s:watch { threshold = 0.1, fn = function() n.watch = n.watch + 1 end, period = 1e-300 }
  local ok, err = pcall(s.step, s, 2)
  s.t = 1e10
  if ok then ok, err = pcall(s.step, s, 3) end
  T.ok(ok and n.dense == 5 and n.nested == 5, ("a period of 1e-300 (also 1e-307 inside all) at t = 1e10 fires every step (%d, %d; %s)"):format(n.dense, n.nested, tostring(err)))
  T.ok(ok and n.far == 1, ("a period of 1e308 from t0 = -1.7e308: its first mark once, then none (%d)"):format(n.far))
  T.ok(ok and n.watch == 1, "a watch of period 1e-300 at t = 1e10 goes on (" .. tostring(err) .. ")")
  local path = os.tmpname()
  local saved = pcall(s.save, s, path)
  local l = saved and shell.load(path)
  os.remove(path)
  T.ok(saved and l and math.abs(l.t - s.t) == 0, "the shell saved after those marks loads back")
end

T.done()
