-- Prepares the paper's swollen state (ground state at p0 = 0.1 for t =
-- 0..t_on) and saves it, so that every run of the figures starts from it.
-- usage: activeshell scripts/figures/prepare.lua dt=1e-3 out=state.ckpt
local shell = require "activeshell"
local a = shell.args {
  dt = { 1e-2, "time step" }, out = { "state.ckpt", "file for the prepared state" },
  p0 = { 0.1, "preparation pressure" }, t_on = { 500.0, "preparation time" },
  integrator = { "exp", "integrator" },
}
local wall0 = shell.now and shell.now() or os.clock()
os.remove(a.out)
local s = shell.paper.prepare { dt = a.dt, p0 = a.p0, t_on = a.t_on, integrator = a.integrator, prep = a.out }
local o = s:observe()
-- the library's result fields (as the model scripts print them), and the
-- preparation's own
local fields = shell.output.state_fields(s, { status = "prepared", model = "passive", p = a.p0, dt = a.dt,
  wall_s = (shell.now and shell.now() or os.clock()) - wall0 })
fields.vmax, fields.D, fields.R_eq = o.vmax, o.D, o.R_eq
shell.output.result(fields)
