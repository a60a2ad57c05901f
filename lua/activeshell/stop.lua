-- Stopping criteria besides the core's steady state and time limit: each
-- installs an after_step hook that returns true to stop the run (the run's
-- reason is then "stopped").
local util = require "activeshell.util"
local S = {}

-- stop when pred(s) is true (Lua's truth: any value but nil and false,
-- 0 included), checked every `every` steps (default 100). `name` (default
-- "stop") is the hook's, which a run's stats give as stopped_by (and
-- paper.run's result line) when it stops the run.
function S.when(pred, every, name)
  if type(pred) ~= "function" then util.misuse("stop.when: a function is required") end
  util.check("stop.when", "every", every, "count?")
  util.check("stop.when", "name", name, "string?")
  return {
    install = function(self, s)
      util.colon("stop:install", self)
      util.check("stop:install", "the shell", s, "shell")
      self.id = s:on("after_step", function(sh) return pred(sh) and true or false end,
        { every = every or 100, name = name or "stop" })
      self.shell = s
      return self.id
    end,
    remove = function(self) -- takes the hook off the shell it was installed on
      util.colon("stop:remove", self)
      if self.id and self.shell then self.shell:remove(self.id) end
      self.id, self.shell = nil, nil
    end,
  }
end

-- stop when the area leaves [lo, hi].
function S.area_outside(lo, hi, every)
  util.check("stop.area_outside", "lo", lo, "number"); util.check("stop.area_outside", "hi", hi, "number")
  -- lo above hi leaves no area inside: the run would stop at its first check
  if not (lo <= hi) then util.misuse("stop.area_outside: lo must be <= hi (got lo=%g, hi=%g): no area lies between them", lo, hi) end
  return S.when(function(s) local A = s:area(); return A < lo or A > hi end, every, "area_outside")
end

return S
