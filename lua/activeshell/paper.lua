-- The paper's protocol: the network is swollen at p0 = 0.1 from its ground
-- state for t = 0..t_on (500), then at t_on the rule is switched on and the
-- pressure stepped to p; the run goes on to the absorbing steady state.
local output = require "activeshell.output"
local progress = require "activeshell.progress"
local P = {}

-- Standard arguments of the bundled model scripts.
P.arg_spec = {
  p = { 0.05, "pressure after activation" },
  dt = { 1e-3, "time step" },
  tmax = { 5000.0, "time limit (the run stops earlier at the steady state)" },
  out = { "", "CSV file for the time series (t, p, A, V, AR, f_lat, f_long, asym)" },
  every = { 0.5, "CSV sampling period (time units)" },
  p0 = { 0.1, "preparation pressure" },
  t_on = { 500.0, "time at which the rule and the pressure step are switched on" },
  chi_c = { 0.05, "critical curvature" },
  vtol = { 1e-6, "steady state: largest vertex speed below this" },
  settle = { 5.0, "steady state: no spring switched for this long" },
  integrator = { "exp", "exp (paper), verlet, euler, gjf, rk4, bs32, dopri5" },
  prep = { "", "file caching the prepared state: computed once, then loaded" },
  angle = { "exact", "turn angle in the curvature: exact (the paper's equation) or chord (sqrt(2(1 - cos)))" },
  exact_angle = { "", "alias of angle: true is angle=exact, false angle=chord" },
  fix_drift = { false, "remove the mean force each step (a momentum-free shell; not the paper's dynamics)" },
  locate = { false, "locate each spring switch inside its step (event location) instead of at step ends" },
  checkpoint = { "", "file for the run's state (with the rule's): saved when the run stops, also on a signal" },
  checkpoint_every = { 0, "with checkpoint=: also save every this many steps (0: only at the end)" },
  stability = { false, "linear stability of the end state (K frozen): max_rate=, mode=, marginal= on the result line" },
}

-- Prepares the swollen state: ground state, pressure p0, run to t_on. With
-- o.prep a file name, the state is computed once, saved there, and loaded
-- by every later run that asks for the same preparation (a sweep's points).
function P.prepare(o)
  local core = require "activeshell.core"
  local p0, t_on = o.p0 or 0.1, o.t_on or 500
  local recipe = ("prepared dt=%.12g p0=%.12g t_on=%.12g integrator=%s"):format(o.dt, p0, t_on, o.integrator or "exp")
  local cache = o.prep and o.prep ~= "" and o.prep or nil
  if cache then
    local f = io.open(cache, "rb")
    if f then
      f:close()
      local s, extra = core.load(cache)
      if extra ~= recipe then
        error({ message = ("prep=%s holds another preparation (%s), not %s"):format(cache, extra, recipe), usage = true }, 0)
      end
      return s, "tmax", { steps = 0, loaded = true }
    end
  end
  local s = core.globe { dt = o.dt, integrator = o.integrator }
  s.pressure = p0
  local reason, st = s:run { tmax = t_on, steady = false }
  if cache and reason == "tmax" then s:save(cache, recipe) end
  return s, reason, st
end

function P.check(a)
  local function bad(msg) error({ message = msg, usage = true }, 0) end
  local ea = a.exact_angle or ""
  if ea == "true" or ea == "1" or ea == "yes" then a.angle = "exact"
  elseif ea == "false" or ea == "0" or ea == "no" then a.angle = "chord"
  elseif ea ~= "" then bad(("argument exact_angle=%s: true or false is expected"):format(ea)) end
  if a.angle ~= nil and a.angle ~= "exact" and a.angle ~= "chord" then bad(("argument angle=%s: exact or chord is expected"):format(a.angle)) end
  if not (a.dt > 0) then bad(("dt must be > 0 (got %g)"):format(a.dt)) end
  if not (a.tmax > 0) then bad(("tmax must be > 0 (got %g)"):format(a.tmax)) end
  if not (a.every > 0) then bad(("every must be > 0 (got %g)"):format(a.every)) end
  if not (a.vtol > 0) then bad(("vtol must be > 0 (got %g)"):format(a.vtol)) end
  if a.p < 0 then bad(("p must be >= 0 (got %g)"):format(a.p)) end
end

-- Runs one model end to end and prints the result line. `rule` is a rule
-- object (activeshell.models: anything with :install(s)); `setup(s)`, if
-- given, runs after the rule is installed (protocols, extra hooks). Returns
-- the shell and the result fields.
function P.run(name, rule, a, setup)
  P.check(a)
  local wall0 = require("activeshell.core").now()
  local rec -- opened before the long run, so an unwritable path fails first
  if a.out ~= "" then rec = output.csv(a.out, output.series_columns) end
  local s, reason, st = P.prepare(a)
  local verbose = (ACTIVESHELL_VERBOSITY or 1) >= 2
  if verbose then
    io.stderr:write(("prepared: t=%g A=%.6g D/2R=%.6g max speed %.2g (%s)\n"):format(s.t, s:area(), s:aspect(),
      s:max_speed(), st.loaded and "loaded from " .. a.prep or reason))
  end
  if reason == "tmax" then -- prepared: switch the rule on, step the pressure
    s.pressure = a.p
    s.angle = a.angle
    s.fix_drift = a.fix_drift
    if a.locate then s:numerics { locate = true } end
    rule:install(s)
    if setup then setup(s) end
    if rec then
      rec:row(s:observe())
      s:on("after_step", function(sh) rec:row(sh:observe()) end, { period = a.every, name = "csv" })
    end
    local ckpt = require "activeshell.checkpoint"
    if a.checkpoint ~= "" then
      if a.checkpoint_every < 0 then error({ message = "checkpoint_every must be >= 0", usage = true }, 0) end
      if a.checkpoint_every > 0 then ckpt.every(s, a.checkpoint_every, a.checkpoint, { rule })
      else ckpt.save(s, a.checkpoint, { rule }) end -- an unwritable path fails now
    end
    local bar <close> = progress.install(s, { tmax = a.tmax })
    reason, st = s:run { tmax = a.tmax, steady = true, vtol = a.vtol, settle = a.settle }
    -- the state where the run stopped (steady, tmax, or a signal): it can be
    -- continued with shell.checkpoint.load(path, {rule})
    if a.checkpoint ~= "" and reason ~= "diverged" then ckpt.save(s, a.checkpoint, { rule }) end
  end
  if rec then rec:row(s:observe()); rec:close() end
  local o = s:observe()
  local force_evals = s.force_evals -- before net_force, which may evaluate the forces
  local F_net = reason ~= "diverged" and s:net_force() or 0 / 0
  local fields = {
    status = reason, model = name, p = a.p, dt = a.dt, t = s.t, steps = s.steps,
    wall_s = require("activeshell.core").now() - wall0, A = o.A, AR = o.AR, f_lat = o.f_lat, f_long = o.f_long,
    asym = o.asym, V = o.V, integrator = s.integrator, force_evals = force_evals, hash = s:hash(),
    angle = s.angle, drift = o.drift, F_net = F_net,
  }
  if verbose then
    for _, c in ipairs(s:stats().callbacks) do
      io.stderr:write(("callback %-14s %-12s %8d calls %9.4f s%s\n"):format(c.name, c.type, c.calls, c.seconds,
        c.crossings and (" %d crossings"):format(c.crossings) or ""))
    end
  end
  if a.stability and reason ~= "diverged" then P.add_stability(s, fields) end
  output.result(fields)
  if reason == "diverged" then
    io.stderr:write("activeshell: ", st.message or "diverged", "\n")
    os.exit(1)
  end
  return s, fields
end

-- The end state's spectrum (s:stability, the K pattern frozen) on the
-- result line: the largest growth rate but the rigid modes, its azimuthal
-- number and the springs within tolerance of a threshold.
function P.add_stability(s, fields)
  local r = s:stability { vector = false }
  fields.max_rate, fields.mode, fields.marginal = r.max_rate, r.mode, #r.marginal
  return r
end

return P
