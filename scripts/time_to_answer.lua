-- Time to an answer: a model's whole steady-state curve against pressure,
-- then every discontinuity located to `tol` by bisection, on all cores, with
-- the prepared p0 = 0.1 state computed once and loaded by every point.
-- With symmetry=axial (the default) every run after the preparation steps
-- one meridian and the poles; then the end states at both ends of each
-- located bracket are run again and their linear stability taken in the
-- whole network (s.symmetry = "none", s:stability{}: every azimuthal
-- mode), and each of the paper's brackets (figures/critical_pressures.csv)
-- is checked to hold a located transition.
--   activeshell scripts/time_to_answer.lua model=model1 p_lo=0.05 p_hi=0.09 step=0.001
--   activeshell scripts/time_to_answer.lua model=model3 p_lo=0.02 p_hi=0.4 step=0.01 symmetry=none
local shell = require "activeshell"
local bisect = require "activeshell.bisect"
local a = shell.args {
  model = { "model1", "model1, model2 or model3", choices = { "model1", "model2", "model3" } },
  p_lo = { 0.05, "lowest pressure of the curve" }, p_hi = { 0.09, "highest pressure" },
  step = { 0.001, "pressure step of the curve" },
  dt = { 1e-2, "time step" }, integrator = { "exp", "integrator", choices = shell.paper.integrators },
  tol = { 1e-5, "width of the final bracket of each transition" },
  min_jump = { 0.05, "smallest jump between neighbouring points that counts as a transition (|ln A ratio| or |dAR|, |df|)" },
  workers = { 0, "worker processes (0: all cores)" },
  out = { "", "CSV of the curve" },
  angle = { "exact", "turn angle in the curvature: exact (the paper's equation) or chord", choices = { "exact", "chord" } },
  symmetry = { "axial", "axial: the runs step one meridian and the poles; none: the whole network",
    choices = { "none", "axial" } },
  stability = { true, "check the stability of the end states at each bracket's ends in the whole network" },
  together = { true, "bisect every bracket at once (one sweep per round for all of them); false: one after another" },
}
local function fail(msg) error({ message = msg, usage = true }, 0) end
if not a.model:match("^model[123]$") then fail("model must be model1, model2 or model3") end
if not (a.p_lo < a.p_hi and a.step > 0 and a.tol > 0) then fail("need p_lo < p_hi, step > 0, tol > 0") end
-- the points' dt, as each point (figures/point.lua) checks it, before the curve
shell.paper.check { dt = a.dt, tmax = 20000, integrator = a.integrator, angle = a.angle }
-- out= before the curve's minutes, not after them
if a.out ~= "" then shell.util.check_output(a.out, "out=") end
-- every point runs the figures' point script: the paper's protocol, with
-- reversible rules that chatter at chi_c stopped once A and D/2R are
-- stationary (window means), instead of running to tmax
local here = (arg[0]:match("^(.*/)") or "./")
local script = here .. "figures/point.lua"
local tmp <close> = shell.util.temp_dir() -- removed at the end, or on an error
local dir = tmp.path
local args = { model = a.model, dt = a.dt, integrator = a.integrator, state = dir .. "/prep.ckpt", tmax = 20000,
  angle = a.angle, symmetry = a.symmetry }
local workers = a.workers > 0 and a.workers or nil

local t0 = shell.now()
local rows = shell.sweep.run { script = script, args = args, grid = { p = shell.sweep.range(a.p_lo, a.p_hi, a.step) },
  workers = workers, shared_file = args.state }
local t_curve = shell.now() - t0
if a.out ~= "" then shell.sweep.write_csv(a.out, rows) end
local brackets = bisect.jumps(rows, { min = a.min_jump })
table.sort(brackets, function(x, y) return x.lo < y.lo end)
local eval = bisect.sweep_eval { script = script, args = args, workers = workers }
-- a steep but smooth stretch of the curve also shows as a large step
-- between neighbours; the bisection tells them apart (the jump does not
-- shrink with the bracket at a discontinuity)
local function locate(b, ev) return bisect.locate { eval = ev, lo = b.lo, hi = b.hi, rlo = b.rlo, rhi = b.rhi, tol = a.tol } end
-- together: each bracket's bisection is a coroutine whose eval yields the
-- points it needs; every round, the points of all of them go to the
-- workers in one sweep (a round waits for its slowest run once, not once
-- per bracket). The points and results are those of one after another.
local function locate_all()
  local cos, out, want = {}, {}, {}
  local function step(i, v)
    local ok, r = coroutine.resume(cos[i], v)
    if not ok then error(r, 0) end
    if coroutine.status(cos[i]) == "dead" then out[i] = r else want[i] = r end
  end
  for i, b in ipairs(brackets) do
    cos[i] = coroutine.create(function() return locate(b, coroutine.yield) end)
    step(i)
  end
  while next(want) do
    local ps, owner, idx = {}, {}, {}
    for i in pairs(want) do idx[#idx + 1] = i end
    table.sort(idx)
    for _, i in ipairs(idx) do for _, p in ipairs(want[i]) do ps[#ps + 1], owner[#ps + 1] = p, i end end
    local rows_of, got = {}, eval(ps)
    for k, r in ipairs(got) do
      local i = owner[k]
      rows_of[i] = rows_of[i] or {}
      rows_of[i][#rows_of[i] + 1] = r
    end
    want = {}
    for _, i in ipairs(idx) do step(i, rows_of[i]) end
  end
  return out
end
local located = {}
if a.together then located = locate_all() else for i, b in ipairs(brackets) do located[i] = locate(b, eval) end end
local found, smooth = {}, 0
for _, r in ipairs(located) do
  if r.discontinuous then
    found[#found + 1] = r
    print(("%s transition %d: %s; A %.6g -> %.6g, D/2R %.4g -> %.4g, f_lat %.3g -> %.3g, f_long %.3g -> %.3g (%d runs)")
      :format(a.model, #found, bisect.format(r), r.below.A, r.above.A, r.below.AR, r.above.AR, r.below.f_lat,
        r.above.f_lat, r.below.f_long, r.above.f_long, r.evals))
  else
    smooth = smooth + 1
    print(("%s: steep but continuous near p = %.5f (no jump left at width %.1g)"):format(a.model, r.p_c, r.width))
  end
end

-- the two end states of every bracket, run again on the same path, their
-- spectra taken in the whole network; criterion: stable if max_rate < 0
-- (the largest growth rate but the 6 rigid modes, the K pattern frozen)
local t_stab0, unstable = shell.now(), 0
if a.stability and #found > 0 then
  local sargs = { stability = true }
  for k, v in pairs(args) do sargs[k] = v end
  local ps = {}
  for _, r in ipairs(found) do ps[#ps + 1] = r.lo; ps[#ps + 1] = r.hi end
  local srows = bisect.sweep_eval { script = script, args = sargs, workers = workers } (ps)
  for i, r in ipairs(found) do
    for j, side in ipairs { "lo", "hi" } do
      local row = srows[2 * i - 2 + j]
      local stable = type(row.max_rate) == "number" and row.max_rate < 0
      if not stable then unstable = unstable + 1 end
      print(("%s transition %d, end state at %s = %.7f (%s; A %.6g): max_rate=%.6g mode=%s marginal=%s (%s path, %s rigid): %s")
        :format(a.model, i, side, row.p, tostring(row.status), row.A or 0 / 0, row.max_rate or 0 / 0, tostring(row.mode),
          tostring(row.marginal), tostring(row.stab_method), tostring(row.rigid), stable and "stable" or "NOT stable"))
    end
  end
end
local t_stab = shell.now() - t_stab0

-- the paper's brackets: each must hold one located transition (its
-- bracket inside paper_lo .. paper_hi, of width <= tol)
local missed, npaper = 0, 0
local csv = here .. "../figures/critical_pressures.csv"
local ok, tab = pcall(shell.plot.read_csv, csv)
if ok then
  local c, seen = tab.columns, {}
  for i = 1, tab.n do
    local name = c.transition[i]
    if c.model[i] == a.model and c.angle[i] == a.angle and type(c.paper_lo[i]) == "number" and not seen[name] then
      seen[name], npaper = true, npaper + 1
      local plo, phi, hit = c.paper_lo[i], c.paper_hi[i], nil
      for _, r in ipairs(found) do if r.lo >= plo and r.hi <= phi and r.width <= a.tol then hit = r end end
      if not hit then missed = missed + 1 end
      print(("%s %s: paper's bracket [%g, %g]: %s"):format(a.model, name, plo, phi,
        hit and ("located in [%.7f, %.7f], inside"):format(hit.lo, hit.hi) or "NO located transition inside"))
    end
  end
else
  print("paper's brackets not checked: " .. tostring(tab))
end
tmp:remove()
local total = shell.now() - t0
print(("time to answer: %s, dt=%g, %s, %s angle, symmetry=%s: curve of %d points in %.1f s, %d transitions located to %g (%d steep stretches ruled out), "
  .. "brackets bisected %s, %d of %d paper brackets hit, stability of %d end states in %.1f s (%d not stable), %.1f s in all")
  :format(a.model, a.dt, a.integrator, a.angle, a.symmetry, #rows, t_curve, #found, a.tol, smooth,
    a.together and "together" or "one after another", npaper - missed, npaper,
    a.stability and 2 * #found or 0, t_stab, unstable, total))
