-- Model 1 with a pressure ramp instead of a step: at t_on the rule is
-- switched on and the pressure goes linearly from p0 to p over ramp_time.
--   activeshell examples/ramp.lua p=0.06 ramp_time=200
local shell = require "activeshell"
local a = shell.paper.args {
  ramp_time = { 200.0, "duration of the ramp from p0 to p" },
}
if not (a.ramp_time > 0) then
  error({ message = ("ramp_time must be > 0 (got %g)"):format(a.ramp_time), usage = true }, 0)
end
shell.paper.run("ramp", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  if not run.resumed then s.pressure = a.p0 end -- the ramp starts where the preparation ended
  shell.protocol.ramp { t0 = run.t_on, t1 = run.t_on + a.ramp_time, p0 = a.p0, p1 = a.p, every = 10 }:install(s)
end)
