-- A hysteresis band: a spring softens (K -> K_low) when its curvature falls
-- below chi_lo and recovers K = 1 only when it rises above chi_hi > chi_lo.
-- Two threshold watches, one per edge of the band; decisions stay in Lua.
--   activeshell examples/hysteresis.lua p=0.06 chi_lo=0.048 chi_hi=0.052
local shell = require "activeshell"
local a = shell.paper.args {
  chi_lo = { 0.048, "soften below this curvature" },
  chi_hi = { 0.052, "recover above this curvature" },
  K_low = { 0.05, "spring constant of a softened spring" },
}

if a.K_low < 0 then shell.util.usage(("K_low must be >= 0 (got %g)"):format(a.K_low)) end
if not (a.chi_lo < a.chi_hi) then shell.util.usage(("chi_lo must be below chi_hi (got %g, %g)"):format(a.chi_lo, a.chi_hi)) end

local rule = { switches = 0 }
function rule.install(self, s)
  local K, K0 = s.K, s.K0
  s:watch { threshold = a.chi_lo, name = "soften", fn = function(_, ids, dirs)
    for i = 1, #ids do
      if dirs[i] < 0 and K[ids[i]] ~= a.K_low then K[ids[i]] = a.K_low; self.switches = self.switches + 1 end
    end
  end }
  s:watch { threshold = a.chi_hi, name = "recover", initial = false, fn = function(_, ids, dirs)
    for i = 1, #ids do
      if dirs[i] > 0 and K[ids[i]] ~= K0[ids[i]] then K[ids[i]] = K0[ids[i]]; self.switches = self.switches + 1 end
    end
  end }
end
shell.paper.run("hysteresis", rule, a)
