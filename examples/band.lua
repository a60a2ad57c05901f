-- Stiffening in a band of latitudes: a spring within half_width degrees of
-- the equator stiffens (K -> K_high) when its curvature drops below chi_c;
-- the rest of the shell stays passive. The stiff equatorial meridian
-- segments hold the waist, and the shell ends oblate (D/2R < 1) where
-- model 1's softening makes it prolate. picture= draws the end state.
-- usage: activeshell examples/band.lua p=0.05 [K_high=5 half_width=30 picture=band.png]
-- activeshell examples/band.lua p=0.05 dt=1e-2 prints (0.3 s):
--   result status=steady model=band p=0.05 dt=0.01 t=969 ... A=2711.13 AR=0.903515 f_lat=0 f_long=0.2 ...
local shell = require "activeshell"
local a = shell.paper.args {
  K_high = { 5.0, "spring constant of a stiffened spring" },
  half_width = { 30.0, "half width of the band, in degrees of latitude" },
  picture = { "", "PNG of the end state, the stiffened springs coloured" },
}
if a.K_high < 0 then shell.util.usage(("K_high must be >= 0 (got %g)"):format(a.K_high)) end
if not (a.half_width > 0) then shell.util.usage(("half_width must be > 0 (got %g)"):format(a.half_width)) end

local rule = { switches = 0 }
function rule.install(self, s)
  local K, theta0 = s.K, s.theta0 -- theta0: a spring's polar angle on the rest sphere, 0 south, pi north
  local w = math.rad(a.half_width)
  s:watch { threshold = a.chi_c, name = "band", fn = function(sh, ids, dirs)
    for i = 1, #ids do
      local id = ids[i]
      if dirs[i] < 0 and math.abs(theta0[id] - math.pi / 2) < w and K[id] ~= a.K_high then
        K[id] = a.K_high; self.switches = self.switches + 1
      end
    end
  end }
end
function rule.state(self) return { switches = self.switches } end -- (K itself is in a checkpoint)
function rule.restore(self, t) self.switches = t.switches end

local s = shell.paper.run("band", rule, a)
if a.picture ~= "" then s:snapshot(a.picture, { title = ("stiffened band, |latitude| < %g deg, p = %g"):format(a.half_width, a.p) }) end
