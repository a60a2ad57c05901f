-- Model 1 of the paper: springs with chi < chi_c soften to K = 0.05, irreversibly.
-- usage: activeshell scripts/model1.lua p=0.05 dt=1e-3 out=model1.csv
local shell = require "activeshell"
local a = shell.paper.args()
shell.paper.run("model1", shell.models.model1 { chi_c = a.chi_c }, a)
