-- Acceptance of the symmetric path (issue 17, item 4): every model at three
-- pressures (both sides of its transitions; model 3 also where its rule
-- chatters) by the paper's protocol (scripts/figures/point.lua: dt = 1e-2,
-- steady state, or window means for a chattering run) on the whole network
-- (symmetry=none) and on the wedge (symmetry=axial), from one prepared state.
-- Prints A and D/2R of both, their relative differences, a verdict per row,
-- the steps and the per-step CPU-time ratio; then the per-step ratio of a
-- batches of a watch on both paths, and the per-step ratio of a plain
-- active and passive step (no hooks) at the paper's size, both shells
-- stepped alternately in this process.
--   activeshell scripts/symmetry_check.lua            (12 pressures, a few minutes)
--   activeshell scripts/symmetry_check.lua quick=true (one pressure per model)
-- Exits 1 if a row fails its criterion.
local shell = require "activeshell"
local a = shell.args {
  quick = { false, "one pressure per model instead of three" },
  dt = { 1e-2, "time step" },
  tmax = { 20000.0, "time limit of a run (as scripts/time_to_answer.lua)" },
  rtol = { 1e-6, "criterion: largest relative difference of A and of D/2R" },
  bench_steps = { 4000, "steps per round of the active-step timing (0: skip it)" },
  rounds = { 9, "alternating rounds of the active-step timing (the best of each side counts)" },
}
local function fail(msg) error({ message = msg, usage = true }, 0) end
if not (a.dt > 0 and a.tmax > 0 and a.rtol > 0) then fail("dt, tmax and rtol must be > 0") end
if a.bench_steps < 0 or a.rounds < 1 then fail("need bench_steps >= 0 and rounds >= 1") end

-- pressures clearly inside each regime (figures/critical_pressures.csv):
-- model 1 p_c 0.06534, a second jump at 0.07786; model 2 p_c 0.07070;
-- model 3 0.0891, p_c1 0.1046, p_c2 0.1785, p_c3 0.3396 (chatters below p_c1)
local cases = {
  { "model1", { 0.05, 0.072, 0.085 }, 0.05 },
  { "model2", { 0.06, 0.075, 0.09 }, 0.075 },
  { "model3", { 0.05, 0.14, 0.36 }, 0.05 },
  { "passive", { 0.05, 0.15, 0.2 }, 0.05 },
}
local here = arg[0]:match("^(.*/)") or "./"
local tmp <close> = shell.util.temp_dir() -- removed at the end, or on an error
local dir = tmp.path
local state = dir .. "/prep.ckpt"
local points = {}
for _, c in ipairs(cases) do
  for _, p in ipairs(a.quick and { c[3] } or c[2]) do
    -- one run after another (one worker); the order alternates between rows
    local first = #points % 4 == 0 and "none" or "axial"
    points[#points + 1] = { model = c[1], p = p, symmetry = first }
    points[#points + 1] = { model = c[1], p = p, symmetry = first == "none" and "axial" or "none" }
  end
end
local rows = shell.sweep.run { script = here .. "figures/point.lua", points = points, workers = 1,
  args = { dt = a.dt, tmax = a.tmax, state = state }, shared_file = state }

local function rel(x, y) return math.abs(x - y) / math.abs(y) end
print(("criterion: |A_axial - A_none| / A_none <= %g and the same for D/2R (agree), else DIFFER"):format(a.rtol))
print("cpu: os.clock() around each run's s:run only (each run its own process, one after another)")
print(("%-7s %6s %-10s %-10s %12s %12s %9s %9s %9s %9s %8s %8s %7s  %s"):format("model", "p", "status", "status_ax",
  "A_none", "A_axial", "dA/A", "D/2R_none", "D/2R_ax", "dAR/AR", "steps", "steps_ax", "cpu/st", "verdict"))
local bad = 0
for i = 1, #rows, 2 do
  local r = { [rows[i].symmetry] = rows[i], [rows[i + 1].symmetry] = rows[i + 1] }
  local n, x = r.none, r.axial
  if not (n and x and n.A and x.A) then
    bad = bad + 1
    print(("%-7s %6g  no result (%s, %s)  DIFFER"):format(rows[i].model, rows[i].p, tostring(rows[i].status),
      tostring(rows[i + 1].status)))
  else
    local dA, dR = rel(x.A_full, n.A_full), rel(x.AR_full, n.AR_full)
    local ok = dA <= a.rtol and dR <= a.rtol and n.status == x.status
    if not ok then bad = bad + 1 end
    print(("%-7s %6g %-10s %-10s %12.8g %12.8g %9.2e %9.7g %9.7g %9.2e %8d %8d %7.2f  %s"):format(n.model, n.p,
      n.status, x.status, n.A_full, x.A_full, dA, n.AR_full, x.AR_full, dR, n.steps, x.steps,
      (n.cpu_s / n.steps) / (x.cpu_s / x.steps), ok and "agree" or "DIFFER"))
  end
end
print(("%d of %d rows agree"):format(#rows // 2 - bad, #rows // 2))

-- watches by orbit: model 1 and model 3 (chattering) at p = 0.05 from the
-- prepared state for 1000 time units, with a second watch at chi_c
-- counting its batches on each path; a batch of whole orbits has every
-- spring of each orbit it names (orbits are runs of nphi spring ids)
for _, model in ipairs { "model1", "model3" } do
  local line = {}
  for _, sym in ipairs { "none", "axial" } do
    local s = shell.load(state)
    if sym == "axial" then s.symmetry = "axial" end
    s.pressure = 0.05
    shell.models[model] {}:install(s)
    local calls, total, whole, nphi = 0, 0, 0, s.nphi
    s:watch { quantity = "curvature", threshold = 0.05, fn = function(_, ids)
      local orb, ok = {}, true
      for _, id in ipairs(ids) do orb[(id - 1) // nphi] = (orb[(id - 1) // nphi] or 0) + 1 end
      for _, n in pairs(orb) do ok = ok and n == nphi end
      calls, total, whole = calls + 1, total + #ids, whole + (ok and 1 or 0)
    end }
    s:run { tmax = s.t + 1000, steady = true }
    line[#line + 1] = ("%s %d batches of %d crossings, %d of whole orbits"):format(sym, calls, total, whole)
  end
  print(("watch batches (%s, p = 0.05, a watch at chi_c): %s"):format(model, table.concat(line, "; ")))
end

-- a plain step at the paper's size, the network and its symmetric clone
-- stepped in turn in this process: active (model 1's rule watching the
-- curvature every step, at its steady state at p = 0.05, so nothing
-- switches) and passive (no rule, the prepared state at p = 0.05)
if a.bench_steps > 0 then
  local function pair(active)
    local net = shell.load(state)
    net.pressure = 0.05
    local wedge = net:clone()
    wedge.symmetry = "axial"
    if active then
      for _, s in ipairs { net, wedge } do
        shell.models.model1 {}:install(s)
        s:run { tmax = a.tmax, steady = true }
      end
    end
    return net, wedge
  end
  for _, active in ipairs { true, false } do
    local net, wedge = pair(active)
    local best = { math.huge, math.huge }
    for _ = 1, a.rounds do
      for k, s in ipairs { net, wedge } do
        local c0 = os.clock()
        s:step(a.bench_steps)
        best[k] = math.min(best[k], (os.clock() - c0) / a.bench_steps)
      end
    end
    print(("%s step (%d vertices, p = 0.05, %d alternating rounds of %d steps, best of each): network %.3g us, " ..
      "wedge %.3g us per step: ratio %.1f (A then differs by %.1e relative)"):format(
      active and "active (model 1 at its steady state)" or "passive", net.nv, a.rounds, a.bench_steps,
      best[1] * 1e6, best[2] * 1e6, best[1] / best[2], rel(wedge:area(), net:area())))
  end
end
tmp:remove()
if bad > 0 then os.exit(1) end
