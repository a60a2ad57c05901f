-- FIRE 2.0 against damped dynamics for the passive p0 = 0.1 steady state:
-- force evaluations and the area each reaches, side by side.
local shell = require "activeshell"
local function damped(dt)
  local s = shell.globe { dt = dt }
  s.pressure = 0.1
  local t0 = shell.now()
  local r = s:run { tmax = 1e5, steady = true, vtol = 1e-6 }
  return s.force_evals, s:area(), shell.now() - t0, r
end
-- FIRE's time step starts at the shell's dt (and grows to 10 dt)
local fire_evals, fire_A
for _, dt in ipairs { 1e-3, 1e-2 } do
  local f = shell.globe { dt = dt }
  f.pressure = 0.1
  local t0 = shell.now()
  local reason = f:relax { ftol = 1e-6 }
  fire_evals, fire_A = f.force_evals, f:area()
  print(("FIRE 2.0 (ftol 1e-6, dt %g): %d force evaluations, A = %.4f, %.3f s (%s)"):format(dt, fire_evals, fire_A,
    shell.now() - t0, reason))
end
print("ratios below: against FIRE from dt = 1e-2")
for _, dt in ipairs { 1e-3, 1e-2, 0.1 } do
  local n, A, secs, r = damped(dt)
  print(("damped dynamics, exp, dt = %g (vtol 1e-6): %d force evaluations (%.1fx FIRE's), A = %.4f (%.1e from FIRE), %.3f s (%s)")
    :format(dt, n, n / fire_evals, A, math.abs(A - fire_A) / fire_A, secs, r))
end
