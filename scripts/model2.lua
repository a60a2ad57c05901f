-- Model 2 of the paper: springs with chi < chi_c soften to K = 0.05, and recover K = 1 above.
-- usage: activeshell scripts/model2.lua p=0.05 dt=1e-3 out=model2.csv
local shell = require "activeshell"
local a = shell.paper.args {
  band = { 0.0, "optional hysteresis half-width in curvature (0: the paper's sharp switch)" },
}
shell.paper.run("model2", shell.models.model2 { chi_c = a.chi_c, band = a.band }, a)
