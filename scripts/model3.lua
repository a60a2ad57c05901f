-- Model 3 of the paper: springs soften to K = 0.2 below chi_c and stiffen to K = 5 above.
-- usage: activeshell scripts/model3.lua p=0.05 dt=1e-3 out=model3.csv
local shell = require "activeshell"
local a = shell.paper.args {
  band = { 0.0, "optional hysteresis half-width in curvature (0: the paper's sharp switch)" },
}
shell.paper.run("model3", shell.models.model3 { chi_c = a.chi_c, band = a.band }, a)
