-- Work-precision of every integrator on model 1 at p = 0.05, the paper's
-- protocol: the ground state swollen at p0 = 0.1 until t_on = 500, then the
-- rule and the pressure step, on to the steady state (vtol 1e-6, settle 5).
-- Each point is one run at one dt (fixed-step methods, with and without
-- located switches; exp also with its velocity at t_on marked as the
-- full-step one, see as_mark_velocity_full) or one tolerance (adaptive,
-- rtol; atol = rtol / 1000).
-- Switches are located to 1e-8 in time (where located). Errors against a
-- dopri5 run at rtol 1e-11 with switches located to 1e-10:
--   transient  largest relative error of A(t) at t_on + 0.96, 1.92, ..., 400
--   steady A, steady D/2R  relative error of the values at the steady stop,
--              against the reference's steady state relaxed by FIRE (so the
--              stop criterion's own error is part of what a user sees)
-- Writes figures/numerics/work_precision.{csv,png,svg} (error against CPU
-- seconds) and error_vs_dt.{png,svg} (transient error against dt with the
-- fitted order; against rtol for the adaptive pairs).
-- usage: activeshell scripts/chart_work_precision.lua [quick=true]
local shell = require "activeshell"
local core = require "activeshell.core"
local here = arg and arg[0] and arg[0]:match("^(.*)/") or "scripts"
local L = dofile(here .. "/chart_lib.lua")
local a = shell.args {
  quick = { false, "fewer points (a smoke test of the script)" },
  out = { L.dir, "output folder" },
}

local P0, T_ON, P, TMAX = 0.1, 500.0, 0.05, 5000.0
-- sample times after t_on: multiples of 0.32, so on the grid of every dt
local SAMPLES = { 0.96, 1.92, 4.8, 9.92, 20.16, 49.92, 99.84, 200, 400 }
local FIXED = { "exp", "verlet", "euler", "gjf", "rk4" }
local ADAPTIVE = { "bs32", "dopri5" }
local DTS = a.quick and { 0.04, 0.01 } or { 0.16, 0.08, 0.04, 0.02, 0.01, 0.005, 0.0025 }
local RTOLS = a.quick and { 1e-4, 1e-6 } or { 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9 }
local PAPER_DT = 1e-3 -- the paper's choice, run with exp only

-- One run of the protocol. h: dt, or rtol for an adaptive method.
local EVENT_TOL = 1e-8 -- below the default 1e-6, so that it does not floor the errors shown

local function case(method, h, locate, event_tol, mark)
  local adaptive = method == "bs32" or method == "dopri5"
  local s = core.globe { dt = adaptive and 1e-2 or h, integrator = method }
  if adaptive then s.rtol, s.atol = h, h * 1e-3 end
  local c0 = os.clock()
  -- fixed steps: stop half a step early, so that the run ends on the grid
  -- point and not one step past it (t accumulates rounding)
  local function to(T) return s:run { tmax = adaptive and T or T - 0.5 * h, steady = false } end
  s.pressure = P0
  local r = to(T_ON)
  s.pressure = P
  s:numerics { locate = locate, event_tol = event_tol or EVENT_TOL }
  if mark then s:mark_velocity_full() end -- at rest at t_on: v is v(t)
  shell.models.model1 {}:install(s)
  local A = {}
  for i, dt in ipairs(SAMPLES) do
    if r ~= "diverged" then r = to(T_ON + dt) end
    A[i] = r ~= "diverged" and s:area() or 0 / 0
  end
  if r ~= "diverged" then r = s:run { tmax = TMAX, steady = true, vtol = 1e-6, settle = 5 } end
  return {
    s = s, status = r, cpu = os.clock() - c0, evals = s.force_evals, steps = s.steps, A = A,
    steady_A = s:area(), steady_AR = s:aspect(), t_steady = s.t, events = s:numerics().events,
  }
end

local wall0 = os.time()
L.mkdir(a.out)
io.stderr:write("reference: dopri5 rtol 1e-11 ...\n")
local ref = case("dopri5", 1e-11, true, 1e-10)
assert(ref.status == "steady", "the reference run did not reach the steady state")
local refK = {}
for i = 1, ref.s.ns do refK[i] = ref.s.K[i] end
ref.s:relax { ftol = 1e-10, max_iter = 1e6 }
local refA, refAR = ref.s:area(), ref.s:aspect()

local rows = {}
local function add(method, h, locate, r, mark)
  local err = 0
  for i, A in ipairs(r.A) do err = math.max(err, math.abs(A - ref.A[i]) / ref.A[i]) end
  local kdiff = 0
  for i = 1, r.s.ns do kdiff = kdiff + (r.s.K[i] ~= refK[i] and 1 or 0) end
  local ok = r.status == "steady"
  rows[#rows + 1] = {
    method = method, locate = locate and 1 or 0, mark = mark and 1 or 0, dt = (method == "bs32" or method == "dopri5") and "" or h,
    rtol = (method == "bs32" or method == "dopri5") and h or "", status = r.status, cpu_s = r.cpu,
    force_evals = r.evals, steps = r.steps, events = r.events, t_steady = r.t_steady,
    err_transient = ok and err or "", steady_A = r.steady_A, err_steady_A = ok and math.abs(r.steady_A - refA) / refA or "",
    steady_AR = r.steady_AR, err_steady_AR = ok and math.abs(r.steady_AR - refAR) / refAR or "",
    k_diff = ok and kdiff or "",
  }
  io.stderr:write(("%-7s %-8g %s %-8s cpu %6.2fs  transient %.2e  steady A %.2e  D/2R %.2e  (%d springs differ)\n"):format(
    method, h, (locate and "located" or "       ") .. (mark and "+mark" or "     "), r.status, r.cpu, ok and err or 0 / 0,
    ok and rows[#rows].err_steady_A or 0 / 0, ok and rows[#rows].err_steady_AR or 0 / 0, kdiff))
end

for _, m in ipairs(FIXED) do
  for _, dt in ipairs(DTS) do
    -- rk4 reaches the reference's accuracy before the finest dt, at 4 times the cost
    if m ~= "rk4" or dt >= 0.005 then
      for _, loc in ipairs { false, true } do add(m, dt, loc, case(m, dt, loc)) end
    end
  end
  -- exp with the jump at t_on taken as such (see as_mark_velocity_full)
  if m == "exp" then
    for _, dt in ipairs(DTS) do add(m, dt, true, case(m, dt, true, nil, true), true) end
  end
end
if not a.quick then
  for _, loc in ipairs { false, true } do add("exp", PAPER_DT, loc, case("exp", PAPER_DT, loc)) end
  add("exp", PAPER_DT, true, case("exp", PAPER_DT, true, nil, true), true)
end
for _, m in ipairs(ADAPTIVE) do
  for _, tol in ipairs(RTOLS) do add(m, tol, true, case(m, tol, true)) end
end

local cols = { "method", "locate", "mark", "dt", "rtol", "status", "cpu_s", "force_evals", "steps", "events", "t_steady",
  "err_transient", "steady_A", "err_steady_A", "steady_AR", "err_steady_AR", "k_diff" }
L.csv(a.out .. "/work_precision.csv", cols, rows)

-- series: one per method (and location for the fixed-step ones)
local series = {}
local order = {}
for _, r in ipairs(rows) do
  local key = r.method .. (r.locate == 1 and (r.dt ~= "" and "_loc" or "") or "") .. (r.mark == 1 and "_mark" or "")
  if not series[key] then
    series[key] = { method = r.method, located = r.locate == 1 and r.dt ~= "", adaptive = r.dt == "",
      marked = r.mark == 1, rows = {} }
    order[#order + 1] = key
  end
  if r.status == "steady" then table.insert(series[key].rows, r) end
end

local function label(sr)
  if sr.adaptive then return sr.method .. " (rtol)" end
  return sr.method .. (sr.located and " + located switches" or "") .. (sr.marked and " + v(t_{on}) marked full" or "")
end

local FLOOR = 1e-9 -- errors below this are the reference's and the event tolerance's
local blocks, wp, ed = {}, {}, {}
local fits = {}
for _, key in ipairs(order) do
  local sr = series[key]
  local b = {}
  for _, r in ipairs(sr.rows) do
    b[#b + 1] = { r.cpu_s, r.err_transient, r.err_steady_A, r.err_steady_AR, r.dt ~= "" and r.dt or r.rtol }
  end
  table.sort(b, function(x, y) return x[5] > y[5] end)
  blocks[#blocks + 1] = L.block(key, b)
  local style = ("lc rgb '%s' dt %d pt %d lw %d"):format(L.colors[sr.method], sr.located and 1 or (sr.adaptive and 1 or 2),
    sr.adaptive and 9 or (sr.marked and 5 or (sr.located and 7 or 6)), sr.marked and 2 or 1)
  for panel = 1, 3 do
    wp[panel] = wp[panel] or {}
    table.insert(wp[panel], ("$%s using 1:%d with linespoints %s title '%s'"):format(key, panel + 1, style, label(sr)))
  end
  -- fitted order on the three finest dt (or tolerances) whose error is
  -- above the reference's floor
  local xs, ys = {}, {}
  for i = #b, 1, -1 do
    if #xs < 3 and b[i][2] > FLOOR then table.insert(xs, 1, b[i][5]); table.insert(ys, 1, b[i][2]) end
  end
  local p = L.slope(xs, ys)
  fits[key] = p
  local panel = sr.adaptive and 2 or 1
  ed[panel] = ed[panel] or {}
  table.insert(ed[panel], ("$%s using 5:2 with linespoints %s title '%s: slope %s'"):format(key, style, label(sr),
    p and ("%.2f"):format(p) or "?"))
end

local wp_body = {
  "set multiplot layout 1,3 title 'Model 1 at p = 0.05 (swollen at p0 = 0.1 to t = 500): error against CPU time'",
  "set logscale xy", "set format y '10^{%L}'", "set grid", "set key font ',8'",
  "set xlabel 'CPU seconds (whole protocol)'", "set yrange [1e-11:1e-2]",
}
local titles = { "transient: max rel. error of A(t), t_{on}+0.96 .. t_{on}+400",
  "steady A (stop at vtol 1e-6), rel. error", "steady D/2R (stop at vtol 1e-6), rel. error" }
for panel = 1, 3 do
  -- the legend goes where the steady panel leaves room
  wp_body[#wp_body + 1] = ("%sset title \"%s\"\nset ylabel 'relative error'\nplot %s"):format(
    panel == 2 and "set key top right\n" or "unset key\n", titles[panel], table.concat(wp[panel], ", \\\n  "))
end
L.gnuplot(a.out .. "/work_precision", blocks, table.concat(wp_body, "\n"), { 1800, 650 })

local ed_body = {
  "set multiplot layout 1,2 title 'Model 1 at p = 0.05: transient error of A(t) (slopes fitted on the three finest points above 1e-9)'",
  "set logscale xy", "set format y '10^{%L}'", "set format x '10^{%L}'", "set grid", "set key bottom right font ',8'",
  "set ylabel 'relative error'", "set yrange [1e-11:1e-2]",
  "set title 'fixed-step methods'\nset xlabel 'dt'\nplot " .. table.concat(ed[1], ", \\\n  "),
  "set title 'adaptive pairs'\nset xlabel 'rtol (atol = rtol/1000)'\nplot " .. table.concat(ed[2], ", \\\n  "),
}
L.gnuplot(a.out .. "/error_vs_dt", blocks, table.concat(ed_body, "\n"), { 1400, 600 })

io.stderr:write(("chart_work_precision: %d runs, %.0f s wall, %.0f s CPU; fitted orders:"):format(#rows + 1,
  os.time() - wall0, os.clock()))
for _, key in ipairs(order) do io.stderr:write((" %s %.2f"):format(key, fits[key] or 0 / 0)) end
io.stderr:write("\n")
