-- Work-precision of every integrator on two scenes of the paper's protocol
-- (the ground state swollen at p0 = 0.1 until t_on = 500, then the rule and
-- the pressure step, on to the steady state: vtol 1e-6, settle 5):
--   model1  model 1 at p = 0.05 (irreversible softening to K = 0.05)
--   model3  model 3 at p = 0.2 (reversible: K = 0.2 below chi_c, K = 5
--           above; the stiff springs set the stability limit of large dt)
-- Each point is one run at one dt (fixed-step methods, with and without
-- located switches; exp also with its velocity at t_on marked as the
-- full-step one, see as_mark_velocity_full) or one tolerance (adaptive,
-- rtol; atol = rtol / 1000), for each scene. The paper's dt (1e-3; for
-- model 3 also the 1e-4 the paper says it used) is run with exp only.
-- Switches are located to 1e-8 in time (where located). Errors against a
-- dopri5 run of the same scene at rtol 1e-11 with switches located to 1e-10:
--   transient  largest relative error of A(t) at the scene's sample times
--              (model 1: t_on + 0.96, 1.92, ..., 400; model 3: also at
--              t_on + 3.2, near the bottom of its initial dip of A, and only
--              to t_on + 200, as it is at rest to 1e-6 by t_on + 220); a run
--              stops at its steady state, so sample times after its stop
--              are left out
--   steady A, steady D/2R  relative error of the values at the steady stop,
--              against the reference's steady state relaxed by FIRE (so the
--              stop criterion's own error is part of what a user sees)
-- A run that diverges, or does not reach the steady state by t = 5000
-- (status tmax), has no errors in the CSV and no point in the charts; the
-- charts list such runs in their panels. Fitted orders use the three finest
-- points with errors between 1e-9 and 1e-2 (above 1e-2 the run follows
-- another switching sequence in time; "?" where there are fewer).
-- CSV columns: those of the model-1-only chart (method .. k_diff), then
-- scene, p, switches (the rule's switch count) and t_err (the sample time,
-- after t_on, of the largest transient error).
-- Writes figures/numerics/work_precision.{csv,png,svg} (error against CPU
-- seconds, one row of panels per scene) and error_vs_dt.{png,svg}
-- (transient error against dt with the fitted order; against rtol for the
-- adaptive pairs; one row per scene).
-- usage: activeshell scripts/chart_work_precision.lua [quick=true] [scenes=model3] [replot=true]
local shell = require "activeshell"
local core = require "activeshell.core"
local here = arg and arg[0] and arg[0]:match("^(.*)/") or "scripts"
local L = dofile(here .. "/chart_lib.lua")
local a = shell.args {
  quick = { false, "fewer points (a smoke test of the script)" },
  out = { L.dir, "output folder" },
  scenes = { "model1,model3", "scenes to run (comma separated); the others' rows are kept from the CSV" },
  replot = { false, "only redraw the charts from the CSV of an earlier run" },
}
local function fail(msg) error({ message = msg, usage = true }, 0) end

local P0, T_ON, TMAX = 0.1, 500.0, 5000.0
-- sample times after t_on: multiples of 0.32, so on the grid of every dt
local SCENES = {
  { name = "model1", title = "Model 1, p = 0.05", p = 0.05, rule = function() return shell.models.model1 {} end,
    samples = { 0.96, 1.92, 4.8, 9.92, 20.16, 49.92, 99.84, 200, 400 }, paper_dts = { 1e-3 } },
  { name = "model3", title = "Model 3, p = 0.2", p = 0.2, rule = function() return shell.models.model3 {} end,
    samples = { 0.96, 1.92, 3.2, 4.8, 9.92, 20.16, 49.92, 99.84, 200 }, paper_dts = { 1e-3, 1e-4 } },
}
local BY_NAME = {}
for _, sc in ipairs(SCENES) do BY_NAME[sc.name] = sc end
local FIXED = { "exp", "verlet", "euler", "gjf", "rk4" }
local ADAPTIVE = { "bs32", "dopri5" }
local DTS = a.quick and { 0.08, 0.04 } or { 0.16, 0.08, 0.04, 0.02, 0.01, 0.005, 0.0025 }
local RTOLS = a.quick and { 1e-4, 1e-6 } or { 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9 }
local function is_adaptive(method) return method == "bs32" or method == "dopri5" end

-- One run of the protocol. h: dt, or rtol for an adaptive method.
local EVENT_TOL = 1e-8 -- below the default 1e-6, so that it does not floor the errors shown

local STEADY = { vtol = 1e-6, settle = 5 }
local function case(scene, method, h, locate, event_tol, mark, ref)
  local adaptive = is_adaptive(method)
  local s = core.globe { dt = adaptive and 1e-2 or h, integrator = method }
  if adaptive then s.rtol, s.atol = h, h * 1e-3 end
  local c0 = os.clock()
  -- fixed steps: stop half a step early, so that the run ends on the grid
  -- point and not one step past it (t accumulates rounding)
  local function to(T, steady)
    return s:run { tmax = adaptive and T or T - 0.5 * h, steady = steady, vtol = STEADY.vtol, settle = STEADY.settle }
  end
  s.pressure = P0
  local r = to(T_ON, false)
  s.pressure = scene.p
  s:numerics { locate = locate, event_tol = event_tol or EVENT_TOL }
  if mark then s:mark_velocity_full() end -- at rest at t_on: v is v(t)
  local rule = scene.rule()
  rule:install(s)
  -- the samples: a run may stop at the steady state between two of them
  -- (the criterion reads the state only, so the stop is where one
  -- uninterrupted run stops); its time series ends there, and the later
  -- sample times are left out. The reference samples every time.
  local A = {}
  for i, dt in ipairs(scene.samples) do
    if r == "tmax" then r = to(T_ON + dt, not ref) end
    A[i] = r == "tmax" and s:area() or nil
  end
  if r == "tmax" then r = s:run { tmax = TMAX, steady = true, vtol = STEADY.vtol, settle = STEADY.settle } end
  return {
    s = s, status = r, cpu = os.clock() - c0, evals = s.force_evals, steps = s.steps, A = A,
    steady_A = s:area(), steady_AR = s:aspect(), t_steady = s.t, events = s:numerics().events,
    switches = rule.switches,
  }
end

local cols = { "method", "locate", "mark", "dt", "rtol", "status", "cpu_s", "force_evals", "steps", "events", "t_steady",
  "err_transient", "steady_A", "err_steady_A", "steady_AR", "err_steady_AR", "k_diff", "scene", "p", "switches", "t_err" }
local csv_path = a.out .. "/work_precision.csv"
local wall0 = os.time()
L.mkdir(a.out)

local run = {}
for name in a.scenes:gmatch("[^,%s]+") do
  if not BY_NAME[name] then fail(("scenes: no scene %s (model1, model3)"):format(name)) end
  run[name] = true
end
if a.replot then run = {} end

-- rows of an earlier run: all of them to replot, those of the scenes not
-- run now otherwise (a CSV from before the scene column is model 1's)
local rows = {}
local old = L.read_rows(csv_path)
if not old and a.replot then fail("replot: no " .. csv_path) end
for _, r in ipairs(old or {}) do
  if r.scene == nil then r.scene, r.p = "model1", 0.05 end
  if not run[r.scene] and BY_NAME[r.scene] then rows[#rows + 1] = r end
end

local nruns = 0
for _, scene in ipairs(SCENES) do
  if run[scene.name] then
    io.stderr:write(("%s: reference, dopri5 rtol 1e-11 ...\n"):format(scene.name))
    local ref = case(scene, "dopri5", 1e-11, true, 1e-10, false, true)
    nruns = nruns + 1
    -- a reversible rule whose springs chatter at chi_c has no absorbing
    -- state; the chart's errors would then have nothing to stand on
    assert(ref.status == "steady", ("%s: the reference run did not reach the steady state (status %s at t = %g, %d switches)")
      :format(scene.name, ref.status, ref.t_steady, ref.switches))
    io.stderr:write(("%s: reference steady at t = %.2f, A = %.10g, D/2R = %.10g, %d switches, cpu %.2fs\n"):format(
      scene.name, ref.t_steady, ref.steady_A, ref.steady_AR, ref.switches, ref.cpu))
    local refK = {}
    for i = 1, ref.s.ns do refK[i] = ref.s.K[i] end
    ref.s:relax { ftol = 1e-10, max_iter = 1e6 }
    local refA, refAR = ref.s:area(), ref.s:aspect()

    local function add(method, h, locate, r, mark)
      nruns = nruns + 1
      local err, t_err = 0, nil
      for i = 1, #scene.samples do
        local e = r.A[i] and math.abs(r.A[i] - ref.A[i]) / ref.A[i]
        if e and e >= err then err, t_err = e, scene.samples[i] end
      end
      local kdiff = 0
      for i = 1, r.s.ns do kdiff = kdiff + (r.s.K[i] ~= refK[i] and 1 or 0) end
      local ok = r.status == "steady"
      local adaptive = is_adaptive(method)
      local finite = r.status ~= "diverged"
      rows[#rows + 1] = {
        scene = scene.name, p = scene.p,
        method = method, locate = locate and 1 or 0, mark = mark and 1 or 0, dt = adaptive and "" or h,
        rtol = adaptive and h or "", status = r.status, cpu_s = r.cpu,
        force_evals = r.evals, steps = r.steps, events = r.events, t_steady = r.t_steady,
        err_transient = ok and err or "", steady_A = finite and r.steady_A or "",
        err_steady_A = ok and math.abs(r.steady_A - refA) / refA or "",
        steady_AR = finite and r.steady_AR or "", err_steady_AR = ok and math.abs(r.steady_AR - refAR) / refAR or "",
        k_diff = ok and kdiff or "", switches = r.switches, t_err = ok and t_err or "",
      }
      io.stderr:write(("%s %-7s %-8g %s %-8s cpu %6.2fs  transient %.2e  steady A %.2e  D/2R %.2e  (%d springs differ, %d switches)\n"):format(
        scene.name, method, h, (locate and "located" or "       ") .. (mark and "+mark" or "     "), r.status, r.cpu,
        ok and err or 0 / 0, ok and rows[#rows].err_steady_A or 0 / 0, ok and rows[#rows].err_steady_AR or 0 / 0, kdiff,
        r.switches))
    end

    for _, m in ipairs(FIXED) do
      for _, dt in ipairs(DTS) do
        -- rk4 reaches the reference's accuracy before the finest dt, at 4 times the cost
        if m ~= "rk4" or dt >= 0.005 then
          for _, loc in ipairs { false, true } do add(m, dt, loc, case(scene, m, dt, loc)) end
        end
      end
      -- exp with the jump at t_on taken as such (see as_mark_velocity_full)
      if m == "exp" then
        for _, dt in ipairs(DTS) do add(m, dt, true, case(scene, m, dt, true, nil, true), true) end
      end
    end
    if not a.quick then
      for _, dt in ipairs(scene.paper_dts) do
        for _, loc in ipairs { false, true } do add("exp", dt, loc, case(scene, "exp", dt, loc)) end
        add("exp", dt, true, case(scene, "exp", dt, true, nil, true), true)
      end
    end
    for _, m in ipairs(ADAPTIVE) do
      for _, tol in ipairs(RTOLS) do add(m, tol, true, case(scene, m, tol, true)) end
    end
  end
end

-- scenes in their order, rows of a scene in the order they were run
local rank = {}
for i, sc in ipairs(SCENES) do rank[sc.name] = i end
for i, r in ipairs(rows) do r._i = i end
table.sort(rows, function(x, y)
  if x.scene ~= y.scene then return rank[x.scene] < rank[y.scene] end
  return x._i < y._i
end)
for _, r in ipairs(rows) do r._i = nil end
if not a.replot then L.csv(csv_path, cols, rows) end

-- the scenes present, in order
local present = {}
for _, sc in ipairs(SCENES) do
  for _, r in ipairs(rows) do
    if r.scene == sc.name then present[#present + 1] = sc; break end
  end
end
if #present == 0 then fail("no rows to draw") end

local function label(sr)
  if sr.adaptive then return sr.method .. " (rtol)" end
  return sr.method .. (sr.located and " + located switches" or "") .. (sr.marked and " + v(t_{on}) marked full" or "")
end

local FLOOR = 1e-9 -- errors below this are the reference's and the event tolerance's
-- errors above this are a switching sequence other than the reference's
-- (model 3: a whole ring switching about one time unit early gives 3e-2),
-- not a truncation error; the fit leaves them out
local CEIL = 1e-2
local blocks = {}
local per = {} -- per scene: wp[panel], ed[panel] plot items, fits, the runs without errors, the largest error
local fits_line = {}
for _, sc in ipairs(present) do
  local series, order = {}, {}
  local failed = { fixed = {}, adaptive = {} }
  local top, lo = 0, math.huge
  for _, r in ipairs(rows) do
    if r.scene == sc.name then
      local key = r.method .. (r.locate == 1 and (r.dt ~= "" and "_loc" or "") or "") .. (r.mark == 1 and "_mark" or "")
      if not series[key] then
        series[key] = { method = r.method, located = r.locate == 1 and r.dt ~= "", adaptive = r.dt == "",
          marked = r.mark == 1, rows = {} }
        order[#order + 1] = key
      end
      if r.status == "steady" then
        table.insert(series[key].rows, r)
        for _, c in ipairs { "err_transient", "err_steady_A", "err_steady_AR" } do
          top = math.max(top, r[c])
          if r[c] > 0 then lo = math.min(lo, r[c]) end
        end
      else
        table.insert(r.dt == "" and failed.adaptive or failed.fixed, {
          what = ("%s%s%s %g"):format(r.method, r.locate == 1 and r.dt ~= "" and " loc" or "",
            r.mark == 1 and "+mark" or "", r.dt ~= "" and r.dt or r.rtol),
          status = r.status, switches = tonumber(r.switches) })
      end
    end
  end
  local wp, ed, fits = { {}, {}, {} }, { {}, {} }, {}
  for _, key in ipairs(order) do
    local sr = series[key]
    local b = {}
    for _, r in ipairs(sr.rows) do
      b[#b + 1] = { r.cpu_s, r.err_transient, r.err_steady_A, r.err_steady_AR, r.dt ~= "" and r.dt or r.rtol }
    end
    table.sort(b, function(x, y) return x[5] > y[5] end)
    local bname = sc.name .. "_" .. key
    local style = ("lc rgb '%s' dt %d pt %d lw %d"):format(L.colors[sr.method], sr.located and 1 or (sr.adaptive and 1 or 2),
      sr.adaptive and 9 or (sr.marked and 5 or (sr.located and 7 or 6)), sr.marked and 2 or 1)
    -- fitted order on the three finest dt (or tolerances) whose error is
    -- above the reference's floor
    local xs, ys = {}, {}
    for i = #b, 1, -1 do
      if #xs < 3 and b[i][2] > FLOOR and b[i][2] < CEIL then table.insert(xs, 1, b[i][5]); table.insert(ys, 1, b[i][2]) end
    end
    local p = #xs == 3 and L.slope(xs, ys) or nil
    fits[key] = p
    fits_line[#fits_line + 1] = (" %s:%s %s"):format(sc.name, key, p and ("%.2f"):format(p) or "?")
    -- a series without a single steady run has nothing to draw (gnuplot
    -- refuses an empty data block); the panels list its runs
    if #b > 0 then
      blocks[#blocks + 1] = L.block(bname, b)
      for panel = 1, 3 do
        table.insert(wp[panel], ("$%s using 1:%d with linespoints %s title '%s'"):format(bname, panel + 1, style, label(sr)))
      end
      table.insert(ed[sr.adaptive and 2 or 1], ("$%s using 5:2 with linespoints %s title '%s: slope %s'"):format(
        bname, style, label(sr), p and ("%.2f"):format(p) or "?"))
    end
  end
  per[#per + 1] = { sc = sc, wp = wp, ed = ed, failed = failed, top = top, lo = lo }
end

-- one y range for a scene's panels: from 1e-11 (or the decade below its
-- smallest error) to 1e-2 (or the decade above its largest)
local function yrange(q)
  local top, lo = 1e-2, 1e-11
  if q.top > 0 then top = math.max(top, 10 ^ math.ceil(math.log(q.top, 10) - 1e-9)) end
  if q.lo < math.huge then lo = math.min(lo, 10 ^ math.floor(math.log(q.lo, 10) + 1e-9)) end
  return ("set yrange [%g:%g]"):format(lo, top)
end

-- the runs without a point in a panel, grouped by what became of them
local function failed_text(failed)
  local groups, order = {}, {}
  for _, w in ipairs(failed) do
    local key = w.status == "tmax" and ("no steady state by t = %g"):format(TMAX) or w.status
    if not groups[key] then groups[key] = { runs = {}, lo = math.huge, hi = 0 }; order[#order + 1] = key end
    local g = groups[key]
    g.runs[#g.runs + 1] = w.what
    if w.switches then g.lo, g.hi = math.min(g.lo, w.switches), math.max(g.hi, w.switches) end
  end
  local lines = { "not drawn:" }
  for _, key in ipairs(order) do
    local g = groups[key]
    lines[#lines + 1] = key .. (key ~= "diverged" and g.hi > 0
      and (g.lo == g.hi and ("\\n(%d switches)"):format(g.hi) or ("\\n(%d-%d switches)"):format(g.lo, g.hi)) or "") .. ":"
    local line = "  "
    for i, w in ipairs(g.runs) do
      if #line + #w > 44 then lines[#lines + 1] = line; line = "  " end
      line = line .. w .. (i < #g.runs and ", " or "")
    end
    lines[#lines + 1] = line
  end
  return table.concat(lines, "\\n")
end

-- a panel: its plot items (an empty frame when it has none), and the runs
-- that have no point in it, listed in the corner `at` ("top right" or
-- "top left", where the curves leave room)
local function plot(items, failed, at)
  local pre = ""
  if failed and #failed > 0 then
    local where = at == "top right" and "graph 0.98, graph 0.95 right" or "graph 0.02, graph 0.95 left"
    local text = failed_text(failed):gsub('"', "'")
    pre = ("set label 1 \"%s\" at %s front font ',8' tc rgb '#444444'\n"):format(text, where)
  end
  local body = #items == 0 and "set key off\nplot 1e-30 notitle with lines lc rgb '#ffffff'"
    or "plot " .. table.concat(items, ", \\\n  ")
  return pre .. body .. "\nunset label 1"
end

local n = #per
local wp_body = {
  ("set multiplot layout %d,3 title 'Work-precision, the paper''s protocol (swollen at p0 = 0.1 to t = 500, then the rule and the step to p): error against CPU time'"):format(n),
  "set logscale xy", "set format y '10^{%L}'", "set grid", "set key font ',8'",
  "set xlabel 'CPU seconds (whole protocol)'",
}
for _, q in ipairs(per) do
  local smp = q.sc.samples
  local t_on_span = ("t_{on}+%g .. t_{on}+%g"):format(smp[1], smp[#smp])
  wp_body[#wp_body + 1] = yrange(q)
  local titles = { q.sc.title .. ": transient, max rel. error of A(t), " .. t_on_span,
    q.sc.title .. ": steady A (stop at vtol 1e-6), rel. error", q.sc.title .. ": steady D/2R (stop at vtol 1e-6), rel. error" }
  local allfailed = {}
  for _, w in ipairs(q.failed.fixed) do allfailed[#allfailed + 1] = w end
  for _, w in ipairs(q.failed.adaptive) do allfailed[#allfailed + 1] = w end
  for panel = 1, 3 do
    -- the legend goes where the steady panel leaves room; the runs without
    -- errors are listed in the D/2R panel
    wp_body[#wp_body + 1] = ("%sset title \"%s\"\nset ylabel 'relative error'\n%s"):format(
      panel == 2 and "set key top right\n" or "unset key\n", titles[panel], plot(q.wp[panel], panel == 3 and allfailed or nil, "top right"))
  end
end
L.gnuplot(a.out .. "/work_precision", blocks, table.concat(wp_body, "\n"), { 1800, 560 * n + 90 })

local ed_body = {
  ("set multiplot layout %d,2 title 'Transient error of A(t) against dt and rtol (slopes fitted on the three finest points between 1e-9 and 1e-2; ? where fewer)'"):format(n),
  "set logscale xy", "set format y '10^{%L}'", "set format x '10^{%L}'", "set grid",
  "set ylabel 'relative error'",
}
for _, q in ipairs(per) do
  ed_body[#ed_body + 1] = yrange(q)
  ed_body[#ed_body + 1] = ("set title '%s: fixed-step methods'\nset xlabel 'dt'\nset key bottom right font ',8'\n%s"):format(
    q.sc.title, plot(q.ed[1], q.failed.fixed, "top left"))
  ed_body[#ed_body + 1] = ("set title '%s: adaptive pairs'\nset xlabel 'rtol (atol = rtol/1000)'\nset key bottom right font ',8'\n%s"):format(
    q.sc.title, plot(q.ed[2], q.failed.adaptive, "top left"))
end
L.gnuplot(a.out .. "/error_vs_dt", blocks, table.concat(ed_body, "\n"), { 1400, 520 * n + 80 })

io.stderr:write(("chart_work_precision: %d runs, %.0f s wall, %.0f s CPU; fitted orders:%s\n"):format(nruns,
  os.time() - wall0, os.clock(), table.concat(fits_line)))
