-- FIRE 2.0 against damped dynamics for the passive p0 = 0.1 steady state:
-- force evaluations and the area each reaches, side by side, to the same
-- residual. FIRE stops when the largest vertex force is below ftol; damped
-- dynamics when the largest speed is below ftol / zeta, which at rest under
-- friction zeta is the same force (the final largest force is printed).
local shell = require "activeshell"
local FTOL = 1e-6
local function damped(dt)
  local s = shell.globe { dt = dt }
  s.pressure = 0.1
  local t0 = shell.now()
  local r = s:run { tmax = 1e5, steady = true, vtol = FTOL / s.zeta }
  return s.force_evals, s:area(), shell.now() - t0, r, s:max_force()
end
-- FIRE's time step starts at the shell's dt (and grows to 10 dt)
local fire_evals, fire_A
for _, dt in ipairs { 1e-3, 1e-2 } do
  local f = shell.globe { dt = dt }
  f.pressure = 0.1
  local t0 = shell.now()
  local reason = f:relax { ftol = FTOL }
  fire_evals, fire_A = f.force_evals, f:area()
  print(("FIRE 2.0 (ftol %g, dt %g): %d force evaluations, A = %.4f, largest force %.2g, %.3f s (%s)"):format(FTOL, dt,
    fire_evals, fire_A, f:max_force(), shell.now() - t0, reason))
end
print("ratios below: against FIRE from dt = 1e-2; the paper prepares this state with 500,000 steps (t = 500 at dt = 1e-3)")
for _, dt in ipairs { 1e-3, 1e-2, 0.1, 0.15 } do
  local n, A, secs, r, fmax = damped(dt)
  print(("damped dynamics, exp, dt = %g (vtol %.3g): %d force evaluations (%.1fx FIRE's), A = %.4f (%.1e from FIRE), largest force %.2g, %.3f s (%s)")
    :format(dt, FTOL / 6, n, n / fire_evals, A, math.abs(A - fire_A) / fire_A, fmax, secs, r))
end
print(("stable dt of the swollen state (linear estimate from the stiffest spring): %.3g"):format((function()
  local s = shell.globe { dt = 1e-2 }
  s.pressure = 0.1
  s:relax { ftol = FTOL }
  return s:stable_dt()
end)()))
