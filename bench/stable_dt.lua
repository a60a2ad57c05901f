-- The largest stable step of each one-evaluation method on the passive
-- p0 = 0.1 state, by bisection, beside the linear prediction s:stable_dt()
-- (from the stiffest spring, for small zeta dt). A step is stable when
-- 3000 steps from the state end with every speed below 1 (the state is at
-- rest: an unstable step grows without bound, or diverges).
local shell = require "activeshell"
local prep = shell.paper.prepare { dt = 1e-2 }
local pred = prep:stable_dt()
for _, m in ipairs { "exp", "verlet", "gjf", "euler" } do
  local function stable(dt)
    local s = prep:clone()
    s.integrator, s.dt = m, dt
    local ok, st = pcall(s.run, s, { tmax = s.t + 3000 * dt, steady = false })
    return ok and st ~= "diverged" and s:max_speed() < 1
  end
  local lo, hi = 0.05, 0.4
  for _ = 1, 30 do
    local mid = 0.5 * (lo + hi)
    if stable(mid) then lo = mid else hi = mid end
  end
  print(("%-7s largest stable dt %.4f; s:stable_dt() %.4f is %.0f%% above it"):format(m, lo, pred, 100 * (pred / lo - 1)))
end
