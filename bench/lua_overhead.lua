-- What Lua costs over the core, side by side in one process:
--  1. model 1 at p = 0.05 through its Lua rule against the same dynamics
--     with the rule replaced by a no-op watch (same C threshold detection,
--     the same number of steps), with the watches' bound as runs have it
--     and without it: the no-op's shell keeps its shape, so the bound skips
--     more of its comparisons, which is not Lua's cost;
--  2. an empty Lua callback on every step, per call.
local shell = require "activeshell"
local a = shell.args { dt = { 1e-2, "time step" }, tmax = { 1500.0, "time limit" }, steps = { 200000, "steps for the callback cost" } }

local prep = shell.paper.prepare { dt = a.dt, p0 = 0.1, t_on = 500 }
-- the rule run stops at its steady state; the no-op run makes exactly as
-- many steps, so both do the same work in C
local function run(rule, nsteps, bound)
  local s = prep:clone()
  s.pressure = 0.05
  s.watch_bound = bound ~= false
  rule:install(s)
  local t0 = shell.now()
  local reason = nsteps and s:run { max_steps = nsteps, steady = false } or s:run { tmax = a.tmax, steady = true }
  local wall = shell.now() - t0
  local lua_s = 0
  for _, c in ipairs(s:stats().callbacks) do lua_s = lua_s + c.seconds end
  return wall, lua_s, s, reason
end
local noop = { install = function(_, s) s:watch { threshold = 0.05, fn = function() end, name = "noop" } end }
-- alternate to spread the machine's noise over both
local w_rule, w_noop, w_rule_off, w_noop_off, lua_share = 0, 0, 0, 0, 0
local s_rule, reason
for _ = 1, 2 do
  local w, l, s, r = run(shell.models.model1 {})
  w_rule, lua_share, s_rule, reason = w_rule + w, l, s, r
  local n = s.steps - prep.steps
  w_noop = w_noop + run(noop, n)
  w_rule_off = w_rule_off + run(shell.models.model1 {}, n, false)
  w_noop_off = w_noop_off + run(noop, n, false)
end
print(("model 1, p=0.05, dt=%g: Lua rule %.3f s, no-op rule %.3f s, ratio %.3f (watches' bound off: %.3f s, %.3f s, ratio %.3f); time inside the Lua rule %.4f s (%.2f%% of the run), %s at t=%.1f, AR=%.3f")
  :format(a.dt, w_rule / 2, w_noop / 2, w_rule / w_noop, w_rule_off / 2, w_noop_off / 2, w_rule_off / w_noop_off,
    lua_share, 100 * lua_share / (w_rule / 2), reason, s_rule.t, s_rule:aspect()))

-- ten empty callbacks, so that their cost stands out of the machine's noise
local NHOOKS = 10
local function steps_with(hook)
  local s = prep:clone()
  if hook then for _ = 1, NHOOKS do s:on("after_step", function() end, { name = "empty" }) end end
  local t0 = shell.now()
  s:step(a.steps)
  return shell.now() - t0
end
local best_plain, best_hook = math.huge, math.huge
for _ = 1, 3 do
  best_plain = math.min(best_plain, steps_with(false))
  best_hook = math.min(best_hook, steps_with(true))
end
print(("empty after_step callback: %.3f us per call (%d steps: %.3f s without, %.3f s with %d empty callbacks)")
  :format((best_hook - best_plain) / (a.steps * NHOOKS) * 1e6, a.steps, best_plain, best_hook, NHOOKS))
