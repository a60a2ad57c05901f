-- What the watches' bound saves (src/run/watch_bound.c): the active part
-- of a bundled run (from the paper's prepared state, the rule switched on,
-- to the absorbing state or tmax), with the bound and without
-- (s.watch_bound = false), alternately in one process, best of reps (CPU
-- time). Both must end in the same state (the same hash).
--   activeshell bench/watch_bound.lua [dt=0.01] [reps=3]
local shell = require "activeshell"
local a = shell.args {
  dt = { 0.01, "time step" },
  reps = { 3, "timings per setting (best kept)" },
  tmax = { 2000, "time limit of a run (model 3 chatters until it)" },
}

local prepared = shell.paper.prepare { dt = a.dt }
local function case(model, p, sym)
  local best, hash, steps, skipped = {}, {}, 0, 0
  for _ = 1, a.reps do
    for _, on in ipairs { true, false } do
      local s = prepared:clone()
      s.watch_bound = on
      s.pressure = p
      if sym then s.symmetry = "axial" end
      shell.models[model]():install(s)
      local c0 = os.clock()
      local r = s:run { tmax = a.tmax }
      local sec = os.clock() - c0
      best[on] = math.min(best[on] or math.huge, sec)
      hash[on] = s:hash() .. "/" .. tostring(r)
      steps = s.steps - prepared.steps
      if on then skipped = s:stats().callbacks[1].skipped end
    end
  end
  local same = hash[true] == hash[false]
  print(("%-8s%s %5.3g %9d %7.1f%% %9.3f %9.3f %7.2fx %9.3f %9.3f  %s"):format(model, sym and "*" or " ", p, steps, 100 * skipped / steps,
    best[false], best[true], best[false] / best[true], best[false] / steps * 1e6, best[true] / steps * 1e6,
    same and "same" or ("DIFFER " .. hash[true] .. " " .. hash[false])))
end

print(("dt = %g, best of %d alternations, CPU seconds of the active part; the network, then the symmetric path"):format(a.dt, a.reps))
print(("%-9s %5s %9s %8s %9s %9s %8s %9s %9s  %s"):format("model", "p", "steps", "skipped", "off s", "on s", "ratio",
  "off us", "on us", "state"))
case("model1", 0.05)
case("model1", 0.02)
case("model2", 0.05)
case("model3", 0.05)
-- (*: the symmetric path)
case("model1", 0.05, true)
case("model2", 0.05, true)
case("model3", 0.05, true)
