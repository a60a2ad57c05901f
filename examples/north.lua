-- Model 1's rule in the northern hemisphere only: springs there soften when
-- their curvature drops below chi_c. The shape is north-south asymmetric,
-- so the paper's pressure forces have a net part and the finished shell
-- drifts at constant speed; the steady state is judged on the shape.
-- usage: activeshell examples/north.lua p=0.05 [fix_drift=true]
local shell = require "activeshell"
local a = shell.paper.args()

local rule = {}
function rule.install(self, s)
  local K, theta0 = s.K, s.theta0 -- theta0: a spring's polar angle on the rest sphere, 0 south, pi north
  s:watch { threshold = a.chi_c, name = "north", fn = function(sh, ids, dirs)
    for i = 1, #ids do -- the springs that crossed this step
      local id = ids[i]
      if dirs[i] < 0 and theta0[id] > math.pi / 2 then K[id] = 0.05 end -- north of the equator
    end
  end }
end

shell.paper.run("north", rule, a)
