-- The block spectrum against the full matrix on the paper's network
-- (394 vertices, 1182 x 1182), side by side in one process: the largest
-- distance between matched eigenvalues of J (relative to the largest), the largest rates of both paths,
-- and the ratio of their times. usage:
--   activeshell scripts/stability_check.lua [p=0.1] [model=passive|model1|model2|model3] [dt=0.01]
local shell = require "activeshell"
local a = shell.args {
  p = { 0.1, "pressure" },
  model = { "passive", "passive (relaxed by FIRE) or model1, model2, model3 (the paper's protocol)" },
  dt = { 1e-2, "time step of the model run" },
}
local s
if a.model == "passive" then
  s = shell.globe {}
  s.pressure = a.p
  if not (a.p >= 0) then error({ message = ("p must be >= 0 (got %g)"):format(a.p), usage = true }, 0) end
  -- the spectrum of a state that is not at rest is not its stability
  local reason, st = s:relax { ftol = 1e-10, max_iter = 1000000 }
  if reason ~= "steady" then
    error({ message = ("the passive shell at p=%g did not relax (%s after %d steps, largest force %.3g): no state "
      .. "at rest to look at"):format(a.p, reason, st.steps, st.fmax or 0 / 0) }, 0)
  end
else
  local rule = shell.models[a.model]
  if not rule or a.model == "threshold" or a.model == "none" then
    error({ message = "model must be passive, model1, model2 or model3 (got " .. a.model .. ")", usage = true }, 0)
  end
  local o = {}
  for k, v in pairs(shell.paper.arg_spec) do o[k] = v[1] end
  o.p, o.dt = a.p, a.dt
  s = shell.paper.run(a.model, rule {}, o)
end
local t0 = shell.now()
local b = s:stability { method = "block" }
local tb = shell.now() - t0
t0 = shell.now()
local f = s:stability { method = "full" }
local tf = shell.now() - t0
-- match each eigenvalue of J of the block path to the nearest unused one of
-- the full path (on lambda: where m s^2 + zeta s = lambda has two roots of
-- equal real part, either is "the larger")
local used, worst, big = {}, 0, 1
for _, y in ipairs(f.rates) do big = math.max(big, math.sqrt(y.lambda_re ^ 2 + y.lambda_im ^ 2)) end
for _, x in ipairs(b.rates) do
  local best, bd = nil, math.huge
  for j, y in ipairs(f.rates) do
    if not used[j] then
      local d = math.sqrt((x.lambda_re - y.lambda_re) ^ 2 + (x.lambda_im - y.lambda_im) ^ 2)
      if d < bd then best, bd = j, d end
    end
  end
  used[best] = true
  worst = math.max(worst, bd / big)
end
print(("%s p=%g: %d rates; block max_rate=%.10g (m=%d), full max_rate=%.10g (m=%d); largest eigenvalue distance %.2e of max|lambda|; " ..
  "rigid %d/%d; block %.3f s, full %.3f s, ratio %.0f"):format(a.model, a.p, #b.rates, b.max_rate, b.mode, f.max_rate,
  f.mode, worst, b.rigid, f.rigid, tb, tf, tf / tb))
