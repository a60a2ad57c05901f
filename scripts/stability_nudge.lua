-- Nudges the end state, not the transient: the paper's protocol is run to
-- its end state, the spectrum of that state (K frozen) is computed, then
-- every coordinate is moved by a random amount up to `amp` and the run goes
-- on with the rule still active. If the asymmetry dies out, the end state
-- is stable also against switching; a state whose frozen-K spectrum is
-- stable but that ends asymmetric lost its symmetry through switches.
-- usage: activeshell scripts/stability_nudge.lua model=model2 p=0.07 [amp=1e-4] [dt=0.01] [t_more=1000]
local shell = require "activeshell"
local a = shell.args {
  model = { "model2", "model1, model2 or model3" },
  p = { 0.07, "pressure after activation" },
  amp = { 1e-4, "largest nudge of a coordinate" },
  dt = { 1e-2, "time step" },
  t_more = { 1000.0, "time run after the nudge" },
}
local rule_of = { model1 = shell.models.model1, model2 = shell.models.model2, model3 = shell.models.model3 }
if not rule_of[a.model] then error({ message = "model must be model1, model2 or model3", usage = true }, 0) end
local o = {}
for k, v in pairs(shell.paper.arg_spec) do o[k] = v[1] end
o.p, o.dt = a.p, a.dt
local s = shell.paper.run(a.model, rule_of[a.model] {}, o)
local r = s:stability { vector = false }
local seed = 2024
for i = 1, s.nv do
  local x = s.x[i]
  for c = 1, 3 do
    seed = (seed * 1103515245 + 12345) % 2147483648
    x[c] = x[c] + a.amp * (2 * seed / 2147483648 - 1)
  end
  s.x[i] = x
end
local asym0 = s:asymmetry()
local K0 = {}
for i = 1, s.ns do K0[i] = s.K[i] end
s:run { tmax = s.t + a.t_more, steady = false }
local changed = 0
for i = 1, s.ns do if s.K[i] ~= K0[i] then changed = changed + 1 end end
print(("nudge %s p=%g: frozen-K max_rate=%.4g (m=%d), marginal=%d; asymmetry %.3g after the nudge, %.3g after %g more " ..
  "time units; %d springs with another K"):format(a.model, a.p, r.max_rate, r.mode, #r.marginal, asym0, s:asymmetry(),
  a.t_more, changed))
