-- Pressure feedback from the enclosed volume: an osmotic (ideal-gas) lumen
-- holding a fixed amount of solute, p = p * V_on / V, where V_on is the
-- volume when the rule is switched on. Swelling lowers the pressure, which
-- limits the runaway of model 1.
--   activeshell examples/osmotic.lua p=0.09
local shell = require "activeshell"
local a = shell.paper.args()
shell.paper.run("osmotic", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  run.nRT = run.nRT or a.p * s:volume() -- p V stays constant (kept by a checkpoint for resume=)
  local nRT = run.nRT
  shell.protocol.fn(function(sh) return nRT / sh:volume() end, { every = 10 }):install(s)
end)
