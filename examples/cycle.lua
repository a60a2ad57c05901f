-- A pressure cycle (model 2, which is reversible): after the switch at
-- t_on the shell settles at p for `hold`, then the pressure rises linearly
-- to p_top over T and falls back to p over T. Plot A against p from out=
-- (plot=FILE.png does): the loop shows how far the shape lags the
-- pressure at this rate (a longer T closes it where the states are
-- unique). A runaway stops the run early.
local shell = require "activeshell"
local a = shell.paper.args {
  p_top = { 0.072, "pressure at the top of the cycle" },
  hold = { 800.0, "time at p before the cycle" },
  T = { 600.0, "duration of each leg of the cycle (up, then down)" },
  A_max = { 20000.0, "stop the run when the area exceeds this (a runaway)" },
  plot = { "", "PNG of A against p, drawn from out= after the run" },
}
if a.T <= 0 then shell.util.usage(("T must be > 0 (got %g)"):format(a.T)) end
if a.hold < 0 then shell.util.usage(("hold must be >= 0 (got %g)"):format(a.hold)) end
if a.plot ~= "" and a.out == "" then shell.util.usage("plot= draws from out=, which is not given") end

shell.paper.run("cycle", shell.models.model2 { chi_c = a.chi_c }, a, function(s, run)
  local t0 = run.t_on + a.hold
  shell.protocol.table({ { t0, a.p }, { t0 + a.T, a.p_top }, { t0 + 2 * a.T, a.p } }, { every = 10 }):install(s)
  shell.stop.when(function(sh) return sh:area() > a.A_max end, 100, "runaway"):install(s)
end)
if a.plot ~= "" then
  shell.plot.series { csv = a.out, x = "p", y = { "A" }, out = a.plot, title = "model 2, a pressure cycle" }
end
