-- Both branches of a discontinuous transition: with the rule on, the
-- pressure goes up from lo to hi in steps of dp and back down, and at each
-- step the shell runs to its steady state (quasi-static). Model 2 jumps
-- from the prolate branch to the inflated spheroid between p = 0.07 and
-- 0.0725 on the way up, and stays inflated all the way down (hysteresis).
-- usage: activeshell examples/branches.lua [model=model2 lo=0.06 hi=0.08 dp=0.0025 dt=1e-2 out=FILE.csv plot=FILE.png]
-- output (1 s): one line per step, up then down, e.g.
--   branch=up p=0.07 status=steady t=... A=6203.59 AR=1.27483 f_lat=0 f_long=...
--   branch=up p=0.0725 status=steady t=... A=33619.7 AR=0.89451 ...
--   branch=down p=0.07 status=steady t=... A=34044.1 AR=0.906834 ...
local shell = require "activeshell"
local a = shell.args {
  model = { "model2", "the rule: model1, model2 or model3 (shell.models)" }, chi_c = { 0.05, "critical curvature" },
  lo = { 0.06, "lowest pressure" }, hi = { 0.08, "highest pressure" }, dp = { 0.0025, "pressure step" },
  dt = { 1e-2, "time step" }, hold = { 3000.0, "longest time at each pressure (a step not steady by then says tmax)" },
  out = { "", "CSV of the steady states: branch, p, status, t, A, AR, V, f_lat, f_long" },
  plot = { "", "PNG of A (left) and D/2R (right) against p, one curve per branch (needs out=)" },
}
local rule = ({ model1 = true, model2 = true, model3 = true })[a.model] and shell.models[a.model] { chi_c = a.chi_c }
if not rule then shell.util.usage(("model must be model1, model2 or model3 (got %s)"):format(a.model)) end
if not (a.dp > 0 and a.lo < a.hi) then shell.util.usage(("need dp > 0 and lo < hi (got dp=%g lo=%g hi=%g)"):format(a.dp, a.lo, a.hi)) end
if a.plot ~= "" and a.out == "" then shell.util.usage("plot= draws from out=, which is not given") end

local s = shell.paper.prepare { dt = a.dt } -- the ground state swollen at p0 = 0.1 until t_on = 500
rule:install(s)
local ps = shell.sweep.range(a.lo, a.hi, a.dp)
local rows = {}
for i = 1, 2 * #ps - 1 do
  local up = i <= #ps
  s.pressure = ps[up and i or 2 * #ps - i]
  local status = s:run { duration = a.hold } -- to the steady state, at most hold
  local o = s:observe()
  rows[i] = { branch = up and "up" or "down", p = s.pressure, status = status, t = s.t, A = o.A, AR = o.AR, V = o.V,
    f_lat = o.f_lat, f_long = o.f_long }
  print(("branch=%s p=%g status=%s t=%g A=%g AR=%g f_lat=%g f_long=%g"):format(rows[i].branch, s.pressure, status,
    s.t, o.A, o.AR, o.f_lat, o.f_long))
end
if a.out ~= "" then
  shell.output.write_rows(a.out, rows, { { "branch", "up or down" }, { "p", "pressure" }, { "status", "how the step ended" },
    { "t", "time" }, { "A", "area" }, { "AR", "D/2R" }, { "V", "volume" }, { "f_lat", "excited latitudinal" },
    { "f_long", "excited longitudinal" } })
end
if a.plot ~= "" then
  -- (a colour per quantity, a dash per branch: A and D/2R up solid, down dashed)
  shell.plot.series { csv = a.out, x = "p", y = "A", y2 = "AR", by = "branch", by_style = "dash", with = "linespoints", out = a.plot,
    title = a.model .. ": steady states, pressure up then down" }
end
