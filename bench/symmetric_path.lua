-- The symmetric path's cost per step against the whole network's, side by
-- side in one process (issue 17: at least 8x at the paper's size). Each
-- case runs the same steps on both paths, alternately, best of 5 (CPU
-- time), from the same prepared state:
--   passive  p = 0.1, no rule
--   model 1  p = 0.05 from the paper's prepared state, rule on (curvature
--            and the watch every step), over its first switches
--   model 3  p = 0.05, the chattering regime: a switch batch most steps
--   activeshell bench/symmetric_path.lua [steps=20000]
local shell = require "activeshell"
local a = shell.args { steps = { 20000, "steps per timing" }, reps = { 5, "timings per path (best kept)" } }

local prepared = shell.paper.prepare { dt = 1e-2 }
local function case(name, p, rule)
  local best = {}
  for rep = 1, a.reps do
    for _, sym in ipairs { "none", "axial" } do
      local s = prepared:clone()
      s.symmetry = sym
      s.pressure = p
      if rule then shell.models[rule]():install(s) end
      local c0 = os.clock()
      s:run { max_steps = a.steps, steady = false }
      local us = (os.clock() - c0) / a.steps * 1e6
      best[sym] = math.min(best[sym] or math.huge, us)
    end
  end
  print(("%-28s %9.3f %9.3f %8.1fx"):format(name, best.none, best.axial, best.none / best.axial))
end
print(("%d steps per timing, best of %d, CPU us per step"):format(a.steps, a.reps))
print(("%-28s %9s %9s %9s"):format("case", "network", "axial", "ratio"))
case("passive p = 0.1", 0.1, nil)
case("model 1 p = 0.05 (rule on)", 0.05, "model1")
case("model 3 p = 0.05 (chatter)", 0.05, "model3")
