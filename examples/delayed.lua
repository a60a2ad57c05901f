-- Delayed activation: a spring softens only after its curvature has stayed
-- below chi_c for a time tau (a slow chemical signal); crossing back above
-- cancels the pending switch. The watch reports crossings; a periodic hook
-- switches the springs whose delay has run out.
--   activeshell examples/delayed.lua p=0.06 tau=5
local shell = require "activeshell"
local a = shell.paper.args {
  tau = { 5.0, "time a spring must stay below chi_c before it softens" },
  K_low = { 0.05, "spring constant of a softened spring" },
}

if a.K_low < 0 then shell.util.usage(("K_low must be >= 0 (got %g)"):format(a.K_low)) end
if a.tau < 0 then shell.util.usage(("tau must be >= 0 (got %g)"):format(a.tau)) end

local rule = { switches = 0 }
function rule.install(self, s)
  local below_since = {} -- spring id -> time it went below chi_c
  self.below_since = below_since
  s:watch { threshold = a.chi_c, name = "curvature", fn = function(sh, ids, dirs)
    for i = 1, #ids do below_since[ids[i]] = dirs[i] < 0 and sh.t or nil end
  end }
  s:on("after_step", function(sh)
    local K = sh.K
    for id, t0 in pairs(below_since) do
      if sh.t - t0 >= a.tau then K[id] = a.K_low; below_since[id] = nil; self.switches = self.switches + 1 end
    end
  end, { period = 0.05, t0 = shell.paper.first_mark(s, 0.05), name = "delay" }) -- (the marks k 0.05: a resumed run's too)
end
-- what a checkpoint keeps of the rule (checkpoint= and resume=): the
-- pending switches and the count
function rule.state(self)
  local pending = {}
  for id, t0 in pairs(self.below_since) do pending[#pending + 1] = { id, t0 } end
  table.sort(pending, function(x, y) return x[1] < y[1] end)
  return { switches = self.switches, pending = pending }
end
function rule.restore(self, t)
  for _, e in ipairs(t.pending) do self.below_since[e[1]] = e[2] end
  self.switches = t.switches
end
shell.paper.run("delayed", rule, a)
