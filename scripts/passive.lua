-- The passive shell: ground state swollen at pressure p to its steady state
-- (the paper's preparation, Figure S3). usage: activeshell scripts/passive.lua p=0.1
local shell = require "activeshell"
local a = shell.args {
  p = { 0.1, "pressure" }, dt = { 1e-3, "time step" }, tmax = { 2000.0, "time limit" },
  out = { "", "CSV time series" }, every = { 0.5, "CSV sampling period" },
  vtol = { 1e-6, "steady state: shape speed (largest vertex speed, rigid motion removed) below this" },
  integrator = { "exp", "exp (paper), verlet, euler, gjf, rk4, bs32, dopri5", choices = shell.paper.integrators },
  stability = { false, "linear stability of the end state: max_rate=, mode=, marginal= on the result line" },
}
shell.paper.check { dt = a.dt, tmax = a.tmax, every = a.every, vtol = a.vtol, p = a.p, t_on = 0 } -- no switch
local rec = a.out ~= "" and shell.output.csv(a.out, shell.output.series_columns) or nil
local wall0 = shell.now()
local s = shell.globe { dt = a.dt, integrator = a.integrator }
s.pressure = a.p
if rec then
  rec:row(s:observe())
  s:on("after_step", function(sh) rec:row(sh:observe()) end, { period = a.every, name = "csv" })
end
local reason, st = s:run { tmax = a.tmax, steady = true, vtol = a.vtol }
if rec then rec:close() end
-- the library's result fields, as the model scripts print them
local fields = shell.output.state_fields(s, { stats = st, model = "passive", p = a.p, dt = a.dt, wall_s = shell.now() - wall0 })
if a.stability and reason ~= "diverged" then shell.paper.add_stability(s, fields) end
shell.output.result(fields)
if reason == "diverged" then io.stderr:write("activeshell: ", st.message, "\n"); os.exit(1) end
