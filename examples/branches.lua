-- Both branches of a discontinuous transition: with the rule on, the
-- pressure goes up from lo to hi in steps of dp and back down, each level
-- held until the shell is steady there (quasi-static: protocol.staircase
-- under paper.run, so checkpoint=, resume=, series= and the result line
-- work). Model 2 jumps from the prolate branch to the inflated spheroid
-- between p = 0.07 and 0.0725 on the way up, and stays inflated all the
-- way down (hysteresis).
-- usage: activeshell examples/branches.lua [model=model2 lo=0.06 hi=0.08 dp=0.0025 dt=1e-2 out=FILE.csv plot=FILE.png]
-- output (1 s): one line per level, up then down, e.g.
--   branch=up p=0.07 status=steady t=... A=6203.59 AR=1.27483 f_lat=0 f_long=...
--   branch=up p=0.0725 status=steady t=... A=33619.7 AR=0.89451 ...
--   branch=down p=0.07 status=steady t=... A=34044.1 AR=0.906834 ...
-- then the result line of the last level.
local shell = require "activeshell"
local a = shell.paper.args {
  model = { "model2", "the rule: model1, model2 or model3 (shell.models)" },
  lo = { 0.06, "lowest pressure" }, hi = { 0.08, "highest pressure" }, dp = { 0.0025, "pressure step" },
  dt = { 1e-2, "time step" }, tmax = { 1e6, "time limit of the whole staircase" },
  hold = { 3000.0, "longest time at each pressure (a level not steady by then says tmax)" },
  out = { "", "CSV of the levels' settled states, one row per level: branch, p, status, t, A, AR, V, f_lat, f_long, ..." },
  series = { "", "CSV of the time series (paper.run's out=: t, p, A, V, AR, ...)" },
  plot = { "", "PNG of A (left) and D/2R (right) against p, one curve per branch (needs out=)" },
}
local rule = ({ model1 = true, model2 = true, model3 = true })[a.model] and shell.models[a.model] { chi_c = a.chi_c }
if not rule then shell.util.usage(("model must be model1, model2 or model3 (got %s)"):format(a.model)) end
if not (a.dp > 0 and a.lo < a.hi) then shell.util.usage(("need dp > 0 and lo < hi (got dp=%g lo=%g hi=%g)"):format(a.dp, a.lo, a.hi)) end
if a.plot ~= "" and a.out == "" then shell.util.usage("plot= draws from out=, which is not given") end
if (shell.util.args_given[a] or {}).p then shell.util.usage("p= is the staircase's: give lo=, hi= and dp=") end

local levels, series = a.out, a.series
a.out, a.p = series, a.lo -- paper.run's out= is the time series; the result line's p is the first level's
local stairs = shell.protocol.staircase { from = a.lo, to = a.hi, step = a.dp, back = true, hold = a.hold,
  levels = levels ~= "" and levels or nil,
  on_level = function(r)
    print(("branch=%s p=%g status=%s t=%g A=%g AR=%g f_lat=%g f_long=%g"):format(r.branch, r.p, r.status, r.t, r.A,
      r.AR, r.f_lat, r.f_long))
  end }
shell.paper.run(a.model, rule, a, function(s) stairs:install(s) end)
if a.plot ~= "" then
  -- (a colour per quantity, a dash per branch: A and D/2R up solid, down dashed)
  shell.plot.series { csv = levels, x = "p", y = "A", y2 = "AR", by = "branch", by_style = "dash", with = "linespoints", out = a.plot,
    title = a.model .. ": steady states, pressure up then down" }
end
