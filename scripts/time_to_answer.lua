-- Time to an answer: a model's whole steady-state curve against pressure,
-- then every discontinuity located to `tol` by bisection, on all cores, with
-- the prepared p0 = 0.1 state computed once and loaded by every point.
--   activeshell scripts/time_to_answer.lua model=model1 p_lo=0.05 p_hi=0.09 step=0.001
--   activeshell scripts/time_to_answer.lua model=model3 p_lo=0.02 p_hi=0.4 step=0.01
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
}
local function fail(msg) error({ message = msg, usage = true }, 0) end
if not a.model:match("^model[123]$") then fail("model must be model1, model2 or model3") end
if not (a.p_lo < a.p_hi and a.step > 0 and a.tol > 0) then fail("need p_lo < p_hi, step > 0, tol > 0") end
-- every point runs the figures' point script: the paper's protocol, with
-- reversible rules that chatter at chi_c stopped once A and D/2R are
-- stationary (window means), instead of running to tmax
local here = (arg[0]:match("^(.*/)") or "./")
local script = here .. "figures/point.lua"
local dir = os.tmpname() .. ".d"
os.execute("mkdir -p " .. dir)
local args = { model = a.model, dt = a.dt, integrator = a.integrator, state = dir .. "/prep.ckpt", tmax = 20000,
  angle = a.angle }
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
local found, smooth = {}, 0
for _, b in ipairs(brackets) do
  local r = bisect.locate { eval = eval, lo = b.lo, hi = b.hi, rlo = b.rlo, rhi = b.rhi, tol = a.tol }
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
os.execute("rm -rf " .. dir)
local total = shell.now() - t0
print(("time to answer: %s, dt=%g, %s, %s angle: curve of %d points in %.1f s, %d transitions located to %g (%d steep stretches ruled out), %.1f s in all")
  :format(a.model, a.dt, a.integrator, a.angle, #rows, t_curve, #found, a.tol, smooth, total))
