-- The numerics from Lua: adaptive integrators with s.rtol / s.atol,
-- s:numerics{...}, event location, s:relax (FIRE), switch counting and
-- chattering, and bad arguments.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local core = require "activeshell.core"

-- the list of methods
local names = {}
for _, m in ipairs(core.integrators) do names[m.name] = m end
T.ok(names.exp.order == 2 and names.rk4.order == 4 and names.euler.order == 1 and not names.gjf.adaptive,
  "core.integrators lists the fixed-step methods with their orders")
T.ok(names.dopri5.adaptive and names.dopri5.order == 5 and names.bs32.adaptive and names.bs32.order == 3,
  "and the adaptive pairs")

-- tolerances as properties
local s = shell.globe { dt = 1e-2, integrator = "dopri5" }
T.ok(s.integrator == "dopri5" and s.rtol == 1e-6 and s.atol == 1e-9, "dopri5 with the default tolerances")
s.rtol = 1e-8
s.atol = 1e-10
T.ok(s.rtol == 1e-8 and s.atol == 1e-10 and s:numerics().rtol == 1e-8, "s.rtol, s.atol set and read back")
T.ok(s:area() > 0 and s.nv == 394, "the shell's own fields still answer")
T.raises(function() s.rtol = -1 end, "rtol must be", "negative rtol refused")
T.raises(function() s.atol = "x" end, "atol must be a number", "non-numeric atol refused")
T.raises(function() s.bogus = 1 end, "no writable field 'bogus'", "other unknown fields still refused")

-- an adaptive run lands on tmax and reports its steps
s.pressure = 0.1
local r, st = s:run { tmax = 50, steady = false }
local n = s:numerics()
T.ok(r == "tmax" and s.t == 50, ("dopri5 run ends on tmax exactly (t = %.17g)"):format(s.t))
T.ok(n.accepted == st.steps and st.force_evals <= 6 * (n.accepted + n.rejected) + 1,
  ("%d accepted, %d rejected steps, %d force evaluations (FSAL: 6 per step)"):format(n.accepted, n.rejected,
    st.force_evals))
T.ok(s.dt > 1e-2, ("the step grew to %.3g and is kept in s.dt"):format(s.dt))

-- bs32 against dopri5 on the same swelling
local b = shell.globe { dt = 1e-2, integrator = "bs32" }
b.rtol, b.atol = 1e-8, 1e-10
b.pressure = 0.1
b:run { tmax = 50, steady = false }
T.near(b:area(), s:area(), 1e-4 * s:area(), ("bs32 and dopri5 agree on the area at t=50 (%.6f, %.6f)"):format(b:area(), s:area()))

-- s:numerics{...}
local q = shell.globe {}
local set = q:numerics { locate = true, event_tol = 1e-7, samples = 6, chatter_dt = 0.5, hmax = 0.3 }
T.ok(set.locate and set.event_tol == 1e-7 and set.samples == 6 and set.chatter_dt == 0.5 and set.hmax == 0.3,
  "numerics{} sets and returns the settings")
T.ok(set.accepted == 0 and set.events == 0 and set.switches == 0, "and counters")
T.raises(function() q:numerics { samples = 0 } end, "samples", "samples = 0 refused")
T.raises(function() q:numerics { samples = 2.5 } end, "samples", "fractional samples refused")
T.raises(function() q:numerics { event_tol = 0 } end, "event_tol", "event_tol = 0 refused")
T.raises(function() q:numerics { locate = 1 } end, "boolean", "locate must be a boolean")
T.raises(function() q:numerics { bogus = 1 } end, "unknown option 'bogus'", "unknown numerics option")
T.ok(q:switch_counts() and #q:switch_counts() == q.ns, "switch counts per spring once the numerics exist")
T.ok(shell.globe {}:switch_counts() == nil, "none on a shell that never asked")

-- model 1 with located switches: the switching happens inside steps
local m = shell.globe { dt = 1e-2 }
m.pressure = 0.1
m:run { tmax = 100, steady = false }
m.pressure = 0.05
m:numerics { locate = true }
local rule = shell.models.model1 {}
rule:install(m)
m:run { tmax = 130 - 0.005, steady = false }
local mn = m:numerics()
T.ok(mn.events > 0 and mn.locate_evals > 0 and rule.switches > 0,
  ("model 1: %d switches, %d crossings located inside steps (%d force evaluations for it)"):format(rule.switches,
    mn.events, mn.locate_evals))
T.near(m.t, 130, 1e-6, "the cut steps keep the time grid of dt")

-- FIRE
local f = shell.globe { dt = 1e-2 }
f.pressure = 0.1
local reason, fs = f:relax { ftol = 1e-6 }
T.ok(reason == "steady" and fs.fmax < 1e-6 and fs.force_evals < 1000,
  ("relax: |F|max %.2g after %d iterations, %d force evaluations"):format(fs.fmax, fs.steps, fs.force_evals))
T.near(f:area(), 3942.834, 0.01, ("relax: the p0 = 0.1 steady area (%.4f)"):format(f:area()))
T.ok(f:max_speed() == 0 and f.t == 0, "relax leaves the shell at rest, t unchanged")
-- FIRE's base step is dt, capped at the stability limit of the state it
-- starts from: after an adaptive run dt is that method's last step (0.49
-- after chart_work_precision's dopri5 reference, against a limit of 0.19),
-- and FIRE diverged to A = inf. From the p = 0.1 state swollen to 0.12
-- (a stable dt of 0.21) with dt set past the limit (0.5 and up diverged):
for _, dt in ipairs { 0.5, 2, 50 } do
  local b = shell.globe { dt = 1e-2 }
  b.pressure = 0.1
  b:relax { ftol = 1e-8 }
  b.pressure = 0.12
  local limit = b:stable_dt()
  b.dt = dt
  local rb, bs = b:relax { ftol = 1e-8 }
  T.ok(rb == "steady" and math.abs(b:area() - 4323.5485) < 1e-3,
    ("relax with dt = %g (past the stable %.3g): %s, A = %.10g after %d iterations"):format(dt, limit, rb, b:area(),
      bs.steps))
end
local g = shell.globe {}
g.pressure = 0.1
reason, fs = g:relax { ftol = 1e-12, max_iter = 5 }
T.ok(reason == "steps" and fs.steps == 5, "relax stops at max_iter")
T.raises(function() f:relax { ftol = 0 } end, "ftol", "relax: ftol = 0 refused")
T.raises(function() f:relax { max_iter = 0.5 } end, "max_iter", "relax: fractional max_iter refused")
T.raises(function() f:relax { tol = 1 } end, "unknown option 'tol'", "relax: unknown option")

-- chattering: model 3 at p = 0.2 flips springs back and forth in its
-- transient; a hysteresis band removes it
local function model3(band)
  local c = shell.globe { dt = 1e-2, integrator = "dopri5" }
  c.pressure = 0.1
  c:relax { ftol = 1e-8 }
  c:numerics { chatter_dt = 1 }
  c.pressure = 0.2
  shell.models.model3 { band = band }:install(c)
  c:run { duration = 30, steady = false }
  return c
end
local c0, c1 = model3(nil), model3(0.002)
local ch = c0:chatter()
T.ok(#ch > 0 and c0:numerics().chattering == #ch and ch[1].fast > 0 and ch[1].switches > ch[1].fast,
  ("model 3: %d springs switched again within 1 time unit (spring %d: %d switches)"):format(#ch,
    ch[1] and ch[1].spring or 0, ch[1] and ch[1].switches or 0))
T.ok(#c1:chatter() == 0 and c1:numerics().switches > 0,
  ("with a hysteresis band of 0.002: %d switches, none chattering"):format(c1:numerics().switches))

-- the paper's scheme for a mass other than 1: m dv/dt = -zeta v + F decays
-- at zeta / m, so one step is v e^{-zeta dt/m} + e^{-zeta dt/2m} dt F/m
-- (it once decayed at zeta for any m: 0.15 off rk4 by t = 2 at m = 2)
for _, m in ipairs { 2, 0.5 } do
  local function swell(integrator)
    local g = shell.globe { m = m, dt = 1e-3, integrator = integrator }
    g.pressure = 0.1
    g:mark_velocity_full()
    return g
  end
  local one = shell.globe { m = m, dt = 0.01 }
  one.pressure = 0.1
  for v = 1, one.nv do
    local x = one.x[v]
    one.x[v] = { 1.2 * x[1], 1.1 * x[2], x[3] }
    one.v[v] = { 0.01 * v % 0.07, -0.02, 0.03 }
  end
  local x0, v0, f0 = {}, {}, {}
  for v = 1, one.nv do x0[v], v0[v], f0[v] = one.x[v], one.v[v], one.force[v] end
  one:step()
  local e1, e2, worst = math.exp(-6 * 0.01 / m), math.exp(-3 * 0.01 / m) * 0.01 / m, 0
  for v = 1, one.nv do
    for c = 1, 3 do
      local vn = v0[v][c] * e1 + e2 * f0[v][c]
      worst = math.max(worst, math.abs(one.v[v][c] - vn), math.abs(one.x[v][c] - (x0[v][c] + 0.01 * vn)))
    end
  end
  T.ok(worst < 1e-13, ("exp, m = %g: one step is the scheme with the rate zeta/m (%.2g off)"):format(m, worst))
  local ref, e = swell("rk4"), swell("exp")
  ref:run { tmax = 2, steady = false }
  e:run { tmax = 2, steady = false }
  local d = 0
  for v = 1, e.nv do
    for c = 1, 3 do d = math.max(d, math.abs(e.x[v][c] - ref.x[v][c])) end
  end
  T.ok(d < 1e-5, ("exp, m = %g: the swelling to t = 2 at dt = 1e-3 follows rk4's (%.2g off)"):format(m, d))
end

-- A hook that switches an adaptive run (bs32, dopri5) to a fixed-step
-- method: the fixed steps are the dt asked for (at creation or by s.dt =,
-- also during the adaptive run), not the adaptive method's last step,
-- which was kept in s.dt (0.07 here: the last step passed tmax by up to
-- it); a dt set after the switch is kept; a checkpoint of the adaptive run
-- keeps the asked dt (format 7), so its continuation switches the same
do
  local function run(method, o)
    o = o or {}
    local s = o.shell or shell.globe { ntheta = 8, nphi = 12, dt = 0.01, integrator = method }
    if not o.shell then s.pressure = 0.1 end
    local seen = {}
    s:on("before_force", function(sh)
      if o.set_during and sh.t >= 2 and not seen.during then seen.during = true; sh.dt = o.set_during end
      if sh.t >= 5 and sh.integrator == method then
        seen.adapted = sh.dt
        sh.integrator = o.to or "exp"
        seen.after = sh.dt
        if o.set_after then sh.dt = o.set_after end
      end
    end, { name = "switch" })
    if o.cut then
      s:run { tmax = 20.003, max_steps = o.cut, steady = false }
      return s, seen
    end
    s:run { tmax = 20.003, steady = false }
    return s, seen
  end
  for _, method in ipairs { "bs32", "dopri5" } do
    local s, seen = run(method)
    T.ok(seen.adapted ~= 0.01 and seen.after == 0.01 and s.dt == 0.01 and s.t >= 20.003 and s.t < 20.003 + 0.01,
      ("%s then exp: the fixed steps are the dt asked for (%g, not the adaptive %g), the run ends within one of tmax (t = %.17g)"):format(
        method, seen.after, seen.adapted, s.t))
    local _, seen2 = run(method, { set_during = 0.02 })
    T.ok(seen2.after == 0.02, ("%s: a dt set during the adaptive run is the one asked for (%g)"):format(method, seen2.after))
    local s3, seen3 = run(method, { set_after = 0.005 })
    T.ok(seen3.after == 0.01 and s3.dt == 0.005, ("%s: a dt set after the switch is kept (%g)"):format(method, s3.dt))
    local _, seen4 = run(method, { to = method == "bs32" and "dopri5" or "bs32" })
    T.ok(seen4.after == seen4.adapted, ("%s to the other adaptive method: its step goes on (%g)"):format(method, seen4.after))
    -- continued from a checkpoint of the adaptive part (a step cut by
    -- max_steps, on the method's own grid)
    local b = run(method, { cut = 40 })
    local path = os.tmpname()
    b:save(path)
    local c = run(method, { shell = shell.load(path) })
    os.remove(path)
    T.ok(c.dt == 0.01 and c.steps == s.steps and c:hash() == s:hash(),
      ("%s: continued from a checkpoint before the switch, the same dt, steps and hash (%g, %d, %d)"):format(method, c.dt,
        c.steps, s.steps))
  end
  local f = shell.globe { ntheta = 8, nphi = 12, dt = 0.01, integrator = "exp" }
  f.dt = 0.02
  f.integrator = "verlet"
  T.ok(f.dt == 0.02, "fixed to fixed: dt untouched")
end

T.done()
