-- `make figures`: every figure of the paper (main text and supplement, the
-- diagram of Figure S2 aside), the movies, the critical pressures at each
-- time step and the table of the paper's claims beside our values, written
-- into figures/ (PNG, SVG, CSV, README.md). Runs go to worker processes on
-- all cores (scripts/figures/point.lua), each starting from the prepared
-- state at p0 = 0.1 saved once per time step.
--   activeshell scripts/figures/all.lua [dt4=auto|all|none] [movies=true] [resume=false]
local shell = require "activeshell"
local Q = require("activeshell.util").quote -- POSIX single quotes: no path reaches a shell unquoted
local here = arg[0]:match("^(.*/)") or "./"
local L = dofile(here .. "lib.lua")
local F = dofile(here .. "figlib.lua")
local C = dofile(here .. "critical.lua")(L)
local plot, B = shell.plot, shell.bisect

local a = shell.args {
  dt4 = { "all", "dt = 1e-4 for the paper's transitions: all, auto (model 1 and those not converged from 1e-2 to 1e-3), none" },
  movies = { true, "draw the movies M1-M7" },
  resume = { false, "reuse runs kept in build/figures/runs (development; make figures starts afresh)" },
  reference = { true, "write tests/reference/figures.csv (the values make figures-quick checks)" },
  tol = { 1e-5, "tolerance in p of the critical pressures" },
  small = { false, "development: coarse grids, model 3 at dt = 1e-2, no dt = 1e-4" },
}
L.resume = a.resume
local T0 = shell.now()
local timings = {}
local function stage(name, fn)
  local t0 = shell.now()
  L.log(("== %s"):format(name))
  fn()
  timings[#timings + 1] = { name = name, s = shell.now() - t0 }
  L.log(("   %s: %.1f s (elapsed %.1f s)"):format(name, shell.now() - t0, shell.now() - T0))
end

if not plot.available() then error("make figures needs gnuplot (Debian: gnuplot-nox; make deps installs it)", 0) end
if not a.resume then os.execute("rm -rf " .. Q(L.work)) end
L.mkdir(L.work)
L.mkdir(L.out)
L.freeze_program()
local OUT = L.out .. "/"

-- ---------------------------------------------------------------- config
local cfg = {
  -- the figures at the paper's dt = 1e-3 (its Methods); sweeps at 1e-2 too,
  -- where the transitions are first bracketed
  fig_dt = { model1 = 1e-3, model2 = 1e-3, model3 = 1e-3 },
  dts = { 1e-2, 1e-3, 1e-4 },
  grid = {
    model1 = shell.sweep.range(0.05, 0.09, 0.0025),
    model2 = shell.sweep.range(0.05, 0.09, 0.0025),
    -- below the figures' range, for the paper's "increasing the pressure
    -- increases the fraction of activated longitudinal springs" below p_c
    model1_low = { 0.005, 0.01, 0.02, 0.03, 0.04 },
  },
  -- the smallest jump (|ln A ratio| or |d D/2R| or |d f|) that counts as a transition in a scan
  min_jump = { model1 = 0.08, model2 = 0.08, model3 = 0.08 },
  -- inside a bracket, the smallest jump across a sub-interval the bisection
  -- left behind that is bisected too (a second transition, or a state that
  -- is not monotone in p): half the scan's, well above the smooth change
  -- across a third of a scan interval (about 0.02 in ln A)
  min_other = 0.04,
  keys = { model1 = B.default_keys, model2 = B.default_keys, model3 = { "A", "AR", "soft_lat" } },
  paper_pc = {
    model1 = { { lo = 0.0653, hi = 0.0654, label = "p_c" } },
    model2 = { { lo = 0.070, hi = 0.071, label = "p_c" } },
    model3 = { { lo = 0.104, hi = 0.105, label = "p_c1" }, { lo = 0.175, hi = 0.18, label = "p_c2" },
      { lo = 0.339, hi = 0.34, label = "p_c3" } },
  },
}
do -- model 3: 0.02-0.4 by 0.01, the inset 0.1-0.2 by 0.005
  local seen, g = {}, {}
  for _, list in ipairs { shell.sweep.range(0.02, 0.40, 0.01), shell.sweep.range(0.10, 0.20, 0.005) } do
    for _, p in ipairs(list) do
      local k = ("%.6f"):format(p)
      if not seen[k] then seen[k] = true; g[#g + 1] = tonumber(k) end
    end
  end
  table.sort(g)
  cfg.grid.model3 = g
end
if a.small then
  cfg.grid.model1 = shell.sweep.range(0.05, 0.09, 0.01)
  cfg.grid.model2 = shell.sweep.range(0.05, 0.09, 0.01)
  cfg.grid.model3 = { 0.02, 0.06, 0.09, 0.1, 0.11, 0.13, 0.14, 0.17, 0.18, 0.2, 0.3, 0.33, 0.34, 0.4 }
  cfg.fig_dt = { model1 = 1e-2, model2 = 1e-2, model3 = 1e-2 }
  a.dt4 = "none"
end
local MODELS = { "model1", "model2", "model3" }

local R = { sweeps = {}, scans = {}, pc = {}, variants = {}, series = {}, figures = {}, claims = {}, movies = {} }
local function fig(name, caption, files)
  R.figures[#R.figures + 1] = { name = name, caption = caption, files = files }
end

-- ------------------------------------------------------ prepared states
stage("prepared states", function()
  local dts = { 1e-2, 1e-3 }
  if a.dt4 ~= "none" then dts[#dts + 1] = 1e-4 end
  L.prepare_all(dts)
  R.prep = {}
  for _, dt in ipairs(dts) do
    local s = L.load_state(L.state_path(dt), dt)
    R.prep[dt] = s:observe()
    R.prep[dt].lat_min_exact, R.prep[dt].lat_min_chord = nil, nil
  end
end)

-- ------------------------------------------- Figures 1, S1, S3 and 2
stage("network (Fig. 1, S1, S3, 2)", function()
  local g = shell.globe {}
  R.ground = { A = g:area(), AR = g:aspect(), nv = g.nv, ns = g.ns, tri = g.ntri, quads = g.nquad, polar = g.npolar }
  fig("fig1_network", "Figure 1: the network in its ground state (R = 9; 394 vertices, 812 springs).",
    plot.shape(g, OUT .. "fig1_network.png", { svg = true, title = "Figure 1: ground state of the network",
      label = ("R = 9, %d vertices, %d springs\nA = %.1f"):format(g.nv, g.ns, g:area()) }))
  fig("figS1_triangulation", "Figure S1: the virtual triangulation (quadrilateral centres joined to their corners) used for the pressure forces.",
    plot.shape(g, OUT .. "figS1_triangulation.png", { svg = true, triangulation = true,
      title = "Figure S1: virtual triangulation", label = ("%d triangles (%d quadrilaterals x 4 + %d polar)"):format(
        g.ntri, g.nquad, g.npolar) }))
  local s = L.load_state(L.state_path(1e-2), 1e-2)
  s.exact_angle = true
  local o = s:observe()
  R.p0 = { A = o.A, AR = o.AR, D = o.D, R_eq = o.R_eq, dt = 1e-2, t = s.t, vmax = o.vmax }
  fig("figS3_p0_state", "Figure S3: the steady state at p0 = 0.1 (dt = 1e-2), pole distance D and equatorial diameter 2R marked.",
    plot.shape(s, OUT .. "figS3_p0_state.png", { svg = true, marks = true, title = "Figure S3: steady state at p_0 = 0.1",
      label = ("A = %.1f, D = %.3f, 2R = %.3f, D/2R = %.4f"):format(o.A, o.D, 2 * o.R_eq, o.AR) }))
  -- Figure 2: spectra at p0 under both definitions of the turn angle
  local cols = { i = {}, chi_long = {}, chi_lat = {}, chi_long_chord = {}, chi_lat_chord = {} }
  local le, la = s:spectrum("long", 1), s:spectrum("lat", 1)
  s.exact_angle = false
  local lc, lac = s:spectrum("long", 1), s:spectrum("lat", 1)
  s.exact_angle = true
  for i = 1, 15 do cols.i[i], cols.chi_long[i], cols.chi_lat[i], cols.chi_long_chord[i], cols.chi_lat_chord[i] = i, le[i], la[i], lc[i], lac[i] end
  local prefix = L.work .. "/p0_spectrum"
  plot.write_csv(prefix .. ".spec.csv", { i = cols.i, chi_long = cols.chi_long, chi_lat = cols.chi_lat, K_long = {}, K_lat = {} },
    { "i", "chi_long", "K_long", "chi_lat", "K_lat" })
  plot.write_csv(OUT .. "fig2_spectra_p0_both_angles.csv", cols, { "i", "chi_long", "chi_lat", "chi_long_chord", "chi_lat_chord" })
  fig("fig2_spectra_p0", "Figure 2: curvatures at p0 = 0.1 of (a) the 15 springs of one meridian and (b) one spring per latitude ring; chi_c = 0.05 (green).",
    F.spectra { out = OUT .. "fig2_spectra_p0", title = "Figure 2: steady-state curvatures at p_0 = 0.1",
      runs = { { spec = prefix, label = "p_0 = 0.1", tag = "p0" } }, order = { "long", "lat" } })
  local m, mc = math.huge, math.huge
  for i = 1, 14 do m, mc = math.min(m, la[i]), math.min(mc, lac[i]) end
  R.p0.lat_min, R.p0.lat_min_chord = m, mc
  local lm = math.huge
  for i = 1, 15 do lm = math.min(lm, le[i]) end
  R.p0.long_min = lm
  R.p0.long = le
end)

-- ------------------------------------------------------------- sweeps
stage("steady-state sweeps", function()
  local list = {}
  local function add(model, dt, ps, extra)
    for _, p in ipairs(ps) do
      local t = { model = model, dt = dt, p = p }
      for k, v in pairs(extra or {}) do t[k] = v end
      list[#list + 1] = t
    end
  end
  -- figure sweeps at each model's figure dt; model 3 also scanned at 1e-2;
  -- perturbed companions (perturb = 1e-4 at t_on) at 1e-2 for the symmetry test
  for _, m in ipairs(MODELS) do add(m, cfg.fig_dt[m], cfg.grid[m]) end
  for _, m in ipairs(MODELS) do if cfg.fig_dt[m] ~= 1e-2 then add(m, 1e-2, cfg.grid[m]) end end
  -- model 3 with the other definition of the turn through the pole (docs/pole.md)
  add("model3", 1e-2, cfg.grid.model3, { pole = "ring" })
  for _, m in ipairs(MODELS) do add(m, 1e-2, cfg.grid[m], { perturb = 1e-4 }) end
  local low = #list + 1 -- model 1 below the figures' range
  add("model1", cfg.fig_dt.model1, cfg.grid.model1_low)
  local rows = L.run(list)
  for i, t in ipairs(list) do
    local key = (i >= low and "model1_low" or t.model .. (t.perturb and "_perturbed" or "") .. (t.pole and "_" .. t.pole or ""))
      .. "@" .. t.dt
    R.sweeps[key] = R.sweeps[key] or {}
    table.insert(R.sweeps[key], rows[i])
  end
end)

-- ------------------------------------------------ model 3 chattering
-- Switches counted per spring (point.lua count=true) at pressures where
-- model 3 never reached an absorbing state, under both definitions of the
-- turn through a pole (docs/pole.md); at most to t = 1500 (1000 after t_on).
stage("model 3 chattering (switches per spring, pole definitions)", function()
  local dt = cfg.fig_dt.model3
  local ps = {}
  for _, r in ipairs(R.sweeps["model3@" .. dt] or {}) do if r.status ~= "steady" then ps[#ps + 1] = r.p end end
  table.sort(ps)
  -- at most 6 of them, spread over the range (each run is up to 1e6 steps)
  if #ps > 6 then
    local sel = {}
    for k = 0, 5 do sel[#sel + 1] = ps[1 + math.floor(k * (#ps - 1) / 5 + 0.5)] end
    ps = sel
  end
  local list = {}
  for _, pole in ipairs { "circle", "ring" } do
    for _, p in ipairs(ps) do
      list[#list + 1] = { model = "model3", dt = dt, p = p, count = true, tmax = 1500.0, pole = pole ~= "circle" and pole or nil }
    end
  end
  local rows = L.run(list)
  R.chatter = { circle = {}, ring = {}, dt = dt, tmax = 1500 }
  for i, t in ipairs(list) do table.insert(R.chatter[t.pole or "circle"], rows[i]) end
end)

local function sweep_rows(model, dt, perturbed)
  return R.sweeps[model .. (perturbed and "_perturbed" or "") .. "@" .. dt]
end

-- ------------------------------------------------- critical pressures
local function kept(r) return r and not r.failed end

stage("critical pressures", function()
  local function opts(model, extra)
    return { tol = a.tol, keys = cfg.keys[model], extra = extra, min_other = cfg.min_other }
  end
  -- 1. dt = 1e-2: every seed of every model bisected, all in lockstep
  local tasks, owners = {}, {}
  for _, model in ipairs(MODELS) do
    R.pc[model] = {}
    for _, seed in ipairs(C.seeds(sweep_rows(model, 1e-2), { keys = cfg.keys[model], min = cfg.min_jump[model] })) do
      L.log(("%s: transition between p = %g and %g (jump %.3g in %s)"):format(model, seed.lo, seed.hi, seed.d, seed.key))
      tasks[#tasks + 1] = function() return C.locate(model, "exact", 1e-2, seed, opts(model)) end
      owners[#owners + 1] = model
    end
  end
  R.pc_ring = {}
  for _, seed in ipairs(C.seeds(R.sweeps["model3_ring@0.01"], { keys = cfg.keys.model3, min = cfg.min_jump.model3 })) do
    L.log(("model3, pole=ring: transition between p = %g and %g (jump %.3g in %s)"):format(seed.lo, seed.hi, seed.d, seed.key))
    tasks[#tasks + 1] = function() return C.locate("model3", "exact", 1e-2, seed, opts("model3", { pole = "ring" })) end
    owners[#owners + 1] = "ring"
  end
  for i, r in ipairs(L.batch(tasks)) do
    if owners[i] == "ring" then
      if r.discontinuous then R.pc_ring[#R.pc_ring + 1] = r end
    elseif r.discontinuous then
      table.insert(R.pc[owners[i]], { by_dt = { [1e-2] = r }, chord = {}, first_dt = 1e-2 })
    else
      L.log(("  %s near p = %.5f: a steep but continuous change, not a discontinuity (dropped)"):format(owners[i], r.p_c))
    end
  end
  for _, model in ipairs(MODELS) do
    table.sort(R.pc[model], function(x, y) return x.by_dt[1e-2].p_c < y.by_dt[1e-2].p_c end)
    C.assign(R.pc[model], cfg.paper_pc[model])
  end
  -- 2. followed to dt = 1e-3; the chord angle at dt = 1e-2; model 1's
  -- variants (steady-state criterion, rule timing, integrator, time limit)
  local tr1
  for _, t in ipairs(R.pc.model1) do if t.label == "p_c" then tr1 = t end end
  local variants = {
    { name = "strict steady state (vtol = 1e-8, settle = 50)", extra = { vtol = 1e-8, settle = 50.0 } },
    { name = "rule checked every 10 steps", extra = { rule_every = 10 } },
    { name = "velocity Verlet integrator", extra = { integrator = "verlet" } },
    { name = "run to t = 3500 (no steady-state stop)", extra = { tmax = 3500.0, vtol = 1e-300 } },
  }
  tasks = {}
  local put = {}
  for _, model in ipairs(MODELS) do
    for _, tr in ipairs(R.pc[model]) do
      tasks[#tasks + 1] = function() return C.follow(tr.by_dt[1e-2], model, "exact", 1e-3, opts(model)) end
      put[#put + 1] = function(r) tr.by_dt[1e-3] = r end
      if tr.label ~= "extra" then
        tasks[#tasks + 1] = function() return C.follow(tr.by_dt[1e-2], model, "chord", 1e-2, opts(model)) end
        put[#put + 1] = function(r) tr.chord[1e-2] = r end
      end
    end
  end
  if tr1 then
    for _, v in ipairs(variants) do
      tasks[#tasks + 1] = function() return C.follow(tr1.by_dt[1e-2], "model1", "exact", 1e-2, opts("model1", v.extra)) end
      put[#put + 1] = function(r) v.result = r; R.variants[#R.variants + 1] = v end
    end
  end
  for i, r in ipairs(L.batch(tasks)) do put[i](r) end
  -- 3. dt = 1e-4 where asked (a.dt4); the chord angle at dt = 1e-3
  tasks, put = {}, {}
  for _, model in ipairs(MODELS) do
    for _, tr in ipairs(R.pc[model]) do
      local r2, r3 = tr.by_dt[1e-2], tr.by_dt[1e-3]
      local converged = kept(r3) and math.abs(r3.p_c - r2.p_c) <= a.tol
      tr.converged_1e3 = converged
      local want = tr.label ~= "extra" and kept(r3) and
        (a.dt4 == "all" or (a.dt4 == "auto" and (model == "model1" or not converged)))
      if want then
        tasks[#tasks + 1] = function() return C.follow(r3, model, "exact", 1e-4, opts(model)) end
        put[#put + 1] = function(r) tr.by_dt[1e-4] = r end
      else
        tr.by_dt[1e-4] = { skipped = true, how = (converged and tr.label ~= "extra") and "not run: converged at dt = 1e-2 and 1e-3" or
          (a.dt4 == "none" and "not run (dt4=none)" or tr.label == "extra" and "not run (not one of the paper's transitions)" or "not run") }
      end
      if model ~= "model3" and kept(tr.chord[1e-2]) then
        tasks[#tasks + 1] = function() return C.follow(tr.chord[1e-2], model, "chord", 1e-3, opts(model)) end
        put[#put + 1] = function(r) tr.chord[1e-3] = r end
      end
    end
  end
  for i, r in ipairs(L.batch(tasks)) do put[i](r) end
end)

-- --------------------------------------------- runs with time series
-- The pressures on both sides of a transition shown in the figures: the
-- paper's pair when it straddles our bracket, else our bracket's ends.
local function main_tr(model, label)
  for _, tr in ipairs(R.pc[model] or {}) do if tr.label == label then return tr end end
end
local function pair(model, label, dt, paper_lo, paper_hi)
  local tr = main_tr(model, label)
  local r = tr and tr.by_dt[dt]
  if kept(r) and paper_lo <= r.lo and paper_hi >= r.hi then
    return paper_lo, paper_hi, "the paper's pressures (they straddle our p_c)"
  elseif kept(r) then
    return r.lo, r.hi, "the ends of our bracket (the paper's pressures lie on one side of our p_c)"
  end
  return paper_lo, paper_hi, "the paper's pressures (our transition was not located)"
end

local P = {}
P.m1_lo, P.m1_hi, P.m1_why = pair("model1", "p_c", cfg.fig_dt.model1, 0.0653, 0.0654)
P.m2_lo, P.m2_hi, P.m2_why = pair("model2", "p_c", cfg.fig_dt.model2, 0.070, 0.071)
P.m3_1lo, P.m3_1hi, P.m3_1why = pair("model3", "p_c1", cfg.fig_dt.model3, 0.104, 0.105)
P.m3_2lo, P.m3_2hi, P.m3_2why = pair("model3", "p_c2", cfg.fig_dt.model3, 0.175, 0.18)
P.m3_3lo, P.m3_3hi, P.m3_3why = pair("model3", "p_c3", cfg.fig_dt.model3, 0.339, 0.34)
R.pairs = P

local SERIES = {
  { name = "m1_p0.05", model = "model1", p = 0.05, movie = "M2" },
  { name = "m1_p0.09", model = "model1", p = 0.09, movie = "M1" },
  { name = "m1_below", model = "model1", p = P.m1_lo, movie = "M3" },
  { name = "m1_above", model = "model1", p = P.m1_hi, movie = "M4" },
  { name = "m2_p0.05", model = "model2", p = 0.05 },
  { name = "m2_p0.09", model = "model2", p = 0.09 },
  { name = "m3_p0.02", model = "model3", p = 0.02, movie = "M5" },
  { name = "m3_p0.2", model = "model3", p = 0.2, movie = "M6" },
  { name = "m3_p0.4", model = "model3", p = 0.4, movie = "M7" },
}
stage("time series and movie frames", function()
  L.mkdir(L.work .. "/series")
  local list = {}
  for i, sr in ipairs(SERIES) do
    local dt = cfg.fig_dt[sr.model]
    -- about 100 frames over the run: its length from the steady-state sweep
    local dur = 500
    for _, r in ipairs(sweep_rows(sr.model, dt) or {}) do
      if math.abs(r.p - sr.p) < 0.003 then dur = r.t_steady end
    end
    list[i] = { model = sr.model, dt = dt, p = sr.p, series = ("%s/series/%s.csv"):format(L.work, sr.name),
      every = math.max(0.1, math.min(2.0, dur / 1500)) }
    if sr.movie then
      list[i].frames = ("%s/series/%s.frames"):format(L.work, sr.name)
      list[i].frame_every = math.max(0.5, math.floor(dur / 100 + 0.5))
    end
  end
  -- in the same batch: the steady states the figures show beside the series
  local nser = #list
  for _, p in ipairs { P.m2_lo, P.m2_hi } do list[#list + 1] = { model = "model2", dt = cfg.fig_dt.model2, p = p } end
  for _, p in ipairs { P.m3_1lo, P.m3_1hi, 0.13, 0.14, P.m3_2lo, P.m3_2hi, P.m3_3lo, P.m3_3hi } do
    list[#list + 1] = { model = "model3", dt = cfg.fig_dt.model3, p = p }
  end
  local rows = L.run(list)
  for i, sr in ipairs(SERIES) do
    sr.row, sr.csv, sr.frames = rows[i], list[i].series, list[i].frames
    R.series[sr.name] = sr
  end
end)

local function frame_of(row)
  return plot.read_frames(row.final .. ".frame")[1]
end
local function lbl(p) return "p = " .. F.fmtp(p) end
local function pcs_of(model, dt, with_extra)
  local out = {}
  for _, tr in ipairs(R.pc[model] or {}) do
    local r = tr.by_dt[dt]
    if kept(r) and (with_extra or tr.label ~= "extra") then
      local name = tr.label == "extra" and "jump" or tr.label:gsub("^p_c(%d)$", "p_{c%1}"):gsub("^p_c$", "p_c")
      out[#out + 1] = { p = r.p_c, label = ("%s = %s"):format(name, F.fmtp(r.p_c)), short = name }
    end
  end
  return out
end

-- -------------------------------------------------------------- model 1
stage("model 1 (Fig. 3-7)", function()
  local S = R.series
  local dt = cfg.fig_dt.model1
  fig("fig3_model1_time", "Figure 3: model 1, (a) area and (b) aspect ratio against time for p = 0.05 (black) and 0.09 (red); rule on and pressure stepped at t = 500.",
    F.timeseries { out = OUT .. "fig3_model1_time", title = ("Figure 3: model 1 (dt = %g)"):format(dt), t_on = 500,
      runs = { { csv = S["m1_p0.05"].csv, label = "p = 0.05", tag = "p0.05" }, { csv = S["m1_p0.09"].csv, label = "p = 0.09", tag = "p0.09" } } })
  local pcs = pcs_of("model1", dt, true)
  fig("fig4_model1_sweep", ("Figure 4: model 1, steady area (black) and D/2R (red) against p; transition (green) located by bisection at dt = %g; shapes at p = %s and %s (%s)."):format(
      dt, F.fmtp(P.m1_lo), F.fmtp(P.m1_hi), P.m1_why),
    F.sweep { out = OUT .. "fig4_model1_sweep", title = ("Figure 4: model 1, steady state against pressure (dt = %g)"):format(dt),
      rows = sweep_rows("model1", dt), pcs = pcs,
      shapes = { { frame = frame_of(S.m1_below.row), title = "below: " .. lbl(P.m1_lo) },
        { frame = frame_of(S.m1_above.row), title = "above: " .. lbl(P.m1_hi) } } })
  fig("fig5_model1_time_near_pc", ("Figure 5: model 1, area and D/2R against time just below (p = %s, black) and just above (p = %s, red) the transition."):format(
      F.fmtp(P.m1_lo), F.fmtp(P.m1_hi)),
    F.timeseries { out = OUT .. "fig5_model1_time_near_pc", title = "Figure 5: model 1 near the transition", t_on = 500,
      runs = { { csv = S.m1_below.csv, label = lbl(P.m1_lo), tag = "below" }, { csv = S.m1_above.csv, label = lbl(P.m1_hi), tag = "above" } } })
  fig("fig6_model1_fractions", "Figure 6: model 1, fractions of excited longitudinal and latitudinal springs in the steady state against p.",
    F.fractions { out = OUT .. "fig6_model1_fractions", title = ("Figure 6: model 1, excited fractions (dt = %g)"):format(dt),
      rows = sweep_rows("model1", dt), pcs = pcs })
  fig("fig7_model1_spectra", ("Figure 7: model 1, steady curvature spectra of (a) latitudinal and (b) longitudinal springs below (p = %s) and above (p = %s) the transition."):format(
      F.fmtp(P.m1_lo), F.fmtp(P.m1_hi)),
    F.spectra { out = OUT .. "fig7_model1_spectra", title = "Figure 7: model 1, curvature spectra across the transition",
      order = { "lat", "long" }, runs = { { spec = S.m1_below.row.final, label = lbl(P.m1_lo), tag = "below" },
        { spec = S.m1_above.row.final, label = lbl(P.m1_hi), tag = "above" } } })
end)

-- -------------------------------------------------------------- model 2
stage("model 2 (Fig. S4-S6)", function()
  local S = R.series
  local dt = cfg.fig_dt.model2
  fig("figS4_model2_time", "Figure S4: model 2, (a) area and (b) D/2R against time for p = 0.05 (black) and 0.09 (red).",
    F.timeseries { out = OUT .. "figS4_model2_time", title = ("Figure S4: model 2 (dt = %g)"):format(dt), t_on = 500,
      runs = { { csv = S["m2_p0.05"].csv, label = "p = 0.05", tag = "p0.05" }, { csv = S["m2_p0.09"].csv, label = "p = 0.09", tag = "p0.09" } } })
  local ends = L.steady("model2", dt, { P.m2_lo, P.m2_hi })
  R.m2_pair_rows = ends
  local pcs = pcs_of("model2", dt, true)
  fig("figS5_model2_sweep", ("Figure S5: model 2, steady area and D/2R against p, transition marked; shapes at p = %s and %s (%s)."):format(
      F.fmtp(P.m2_lo), F.fmtp(P.m2_hi), P.m2_why),
    F.sweep { out = OUT .. "figS5_model2_sweep", title = ("Figure S5: model 2, steady state against pressure (dt = %g)"):format(dt),
      rows = sweep_rows("model2", dt), pcs = pcs,
      shapes = { { frame = frame_of(ends[1]), title = "below: " .. lbl(P.m2_lo) }, { frame = frame_of(ends[2]), title = "above: " .. lbl(P.m2_hi) } } })
  fig("figS6_model2_fractions", "Figure S6: model 2, fractions of excited springs in the steady state against p.",
    F.fractions { out = OUT .. "figS6_model2_fractions", title = ("Figure S6: model 2, excited fractions (dt = %g)"):format(dt),
      rows = sweep_rows("model2", dt), pcs = pcs })
end)

-- -------------------------------------------------------------- model 3
stage("model 3 (Fig. 8, 9, S7-S10)", function()
  local S = R.series
  local dt = cfg.fig_dt.model3
  local pcs = pcs_of("model3", dt, true)
  fig("fig8_model3_sweep", ("Figure 8: model 3 (K< = 0.2, K> = 5), steady area and D/2R against p (dt = %g) with the transitions located by bisection (green), inset 0.1 <= p <= 0.2 (above the data, so that it hides none); shapes at p = 0.02, 0.2, 0.4. Runs that never reach an absorbing state (chattering springs) are shown at their stationary window means."):format(dt),
    F.sweep { out = OUT .. "fig8_model3_sweep", title = ("Figure 8: model 3, steady state against pressure (dt = %g)"):format(dt),
      rows = sweep_rows("model3", dt), pcs = pcs, inset = { 0.1, 0.2 }, inset_at = { 0.30, 0.47 }, inset_size = { 0.42, 0.36 }, logA = true,
      yrange = { 1000, 2e6 }, y2range = { 0.88, 1.9 }, inset_xtics = 0.05,
      shapes = { { frame = frame_of(S["m3_p0.02"].row), title = "p = 0.02" }, { frame = frame_of(S["m3_p0.2"].row), title = "p = 0.2" },
        { frame = frame_of(S["m3_p0.4"].row), title = "p = 0.4" } } })
  fig("fig9_model3_time", "Figure 9: model 3, area (black, left axis) and D/2R (red, right axis) against time for p = 0.02, 0.2 and 0.4.",
    F.timeseries3 { out = OUT .. "fig9_model3_time", title = ("Figure 9: model 3 (dt = %g)"):format(dt),
      runs = { { csv = S["m3_p0.02"].csv, label = "p = 0.02", tag = "p0.02" }, { csv = S["m3_p0.2"].csv, label = "p = 0.2", tag = "p0.2" },
        { csv = S["m3_p0.4"].csv, label = "p = 0.4", tag = "p0.4" } } })
  local pairs_ = {
    { "figS7_model3_spectra_pc1", "S7", P.m3_1lo, P.m3_1hi, "p_c1: " .. P.m3_1why },
    { "figS8_model3_spectra_0.13_0.14", "S8", 0.13, 0.14, "the paper's pressures" },
    { "figS9_model3_spectra_pc2", "S9", P.m3_2lo, P.m3_2hi, "p_c2: " .. P.m3_2why },
    { "figS10_model3_spectra_pc3", "S10", P.m3_3lo, P.m3_3hi, "p_c3: " .. P.m3_3why },
  }
  local ps = {}
  for _, pr in ipairs(pairs_) do ps[#ps + 1] = pr[3]; ps[#ps + 1] = pr[4] end
  local rows = L.steady("model3", dt, ps)
  R.m3_pairs = {}
  for i, pr in ipairs(pairs_) do
    local lo, hi = rows[2 * i - 1], rows[2 * i]
    R.m3_pairs[pr[2]] = { lo, hi }
    fig(pr[1], ("Figure %s: model 3, curvature spectra of (a) longitudinal and (b) latitudinal springs at p = %s and %s (%s)."):format(
        pr[2], F.fmtp(pr[3]), F.fmtp(pr[4]), pr[5]),
      F.spectra { out = OUT .. pr[1], title = ("Figure %s: model 3, curvature spectra at p = %s and %s (dt = %g)"):format(pr[2],
          F.fmtp(pr[3]), F.fmtp(pr[4]), dt), order = { "long", "lat" },
        runs = { { spec = lo.final, label = lbl(pr[3]), tag = "lo" }, { spec = hi.final, label = lbl(pr[4]), tag = "hi" } } })
  end
end)

-- -------------------------------------------------- axial symmetry
stage("axial symmetry", function()
  -- final and largest ring-radius spread of every figure sweep, unperturbed
  -- (figure dt) and perturbed by 1e-4 at t_on (dt = 1e-2)
  local cols, names = {}, {}
  local cmds = { "set datafile separator ','", "set grid", "set logscale y", "set format y '10^{%L}'",
    "set key outside right", "set xlabel " .. plot.quote(F.units.p),
    "set ylabel 'deviation from axial symmetry (largest relative spread of ring radii)'",
    "set title 'Axial symmetry of the steady states: unperturbed runs (open) and runs perturbed by 10^{-4} at t_{on} (filled)'" }
  local clauses = {}
  local csv = OUT .. "asymmetry.csv"
  local all = {}
  for mi, m in ipairs(MODELS) do
    for _, pert in ipairs { false, true } do
      local dt = pert and 1e-2 or cfg.fig_dt[m]
      local rows = sweep_rows(m, dt, pert)
      for _, r in ipairs(rows) do
        all[#all + 1] = { model = m, perturbed = pert and 1 or 0, dt = dt, p = r.p, asym = r.asym, asym_max = r.asym_max,
          asym_ring = r.asym_ring, A = r.A, AR = r.AR, status = r.status }
      end
    end
  end
  shell.sweep.write_csv(csv, all, { "model", "perturbed", "dt", "p", "asym", "asym_max", "asym_ring", "A", "AR", "status" })
  local col = { model1 = "#000000", model2 = "#1f5fbf", model3 = "#d62728" }
  for _, m in ipairs(MODELS) do
    for _, pert in ipairs { 0, 1 } do
      clauses[#clauses + 1] = ("%s using (strcol(1) eq %s && $2 == %d ? $4 : NaN):($5 > 1e-17 ? $5 : 1e-17) with points pt %d ps 1.2 lc rgb '%s' title %s"):format(
        #clauses == 0 and plot.quote(csv) or "''", plot.quote(m), pert, pert == 1 and 7 or 6, col[m],
        plot.quote(m .. (pert == 1 and ", perturbed" or "")))
    end
  end
  cmds[#cmds + 1] = "plot " .. table.concat(clauses, ", \\\n  ")
  fig("asymmetry", "Deviation from axial symmetry in every steady state of the sweeps (largest relative spread of the ring radii about the pole axis), without and with a 1e-4 random perturbation at t_on.",
    plot.figure(OUT .. "asymmetry.png", table.concat(cmds, "\n"), { svg = true, size = { 1300, 600 } }))
  R.asym_rows = all
  -- the symmetry-broken shape with the largest spread (if any)
  local worst
  for _, r in ipairs(sweep_rows("model3", 1e-2, true)) do
    if not worst or r.asym > worst.asym then worst = r end
  end
  if worst and worst.asym > 1e-3 then
    R.asym_worst = worst
    fig("asymmetry_shape", ("Model 3 at p = %s after a 1e-4 perturbation (dt = 1e-2): the polar fans lose axial symmetry (ring %d spread %.3g)."):format(
        F.fmtp(worst.p), worst.asym_ring, worst.asym),
      plot.shape(frame_of(worst), OUT .. "asymmetry_shape.png", { svg = true, elev = 35,
        title = ("model 3, p = %s, perturbed by 10^{-4} at t_{on}"):format(F.fmtp(worst.p)) }))
  end
end)

-- -------------------------------------------------------------- movies
stage("movies M1-M7", function()
  -- the pressure once, in the caption; the frames say t, A, D/2R
  local captions = {
    M1 = "model 1, p = %s", M2 = "model 1, p = %s", M3 = "model 1, just below p_c (p = %s)", M4 = "model 1, just above p_c (p = %s)",
    M5 = "model 3, p = %s", M6 = "model 3, p = %s", M7 = "model 3, p = %s" }
  local function label(fr, i)
    local head = i == 1 and ("t = %.6g: activation (rule on, p stepped)"):format(fr.t) or ("t = %.6g"):format(fr.t)
    return ("%s\nA = %.5g,  D/2R = %.4g"):format(head, fr.A, fr.AR)
  end
  L.mkdir(OUT .. "movies")
  L.mkdir(L.work .. "/movies")
  os.execute("rm -rf " .. Q(OUT .. "movies/M1")) -- frames of older runs
  for k = 2, 7 do os.execute("rm -rf " .. Q(OUT .. "movies/M" .. k)) end
  for _, sr in ipairs(SERIES) do
    if sr.movie then
      if a.movies then
        local all = plot.read_frames(sr.frames)
        -- at most about 60 frames (the GIFs are committed): every k-th, and the last
        local frames, k = {}, math.max(1, math.ceil(#all / 60))
        for i = 1, #all, k do frames[#frames + 1] = all[i] end
        if frames[#frames] ~= all[#all] then frames[#frames + 1] = all[#all] end
        -- frames under build/figures/movies (regenerated, not kept), the
        -- joined movie in figures/movies
        local cap = captions[sr.movie]:format(F.fmtp(sr.p))
        local res = F.movie(frames, L.work .. "/movies/" .. sr.movie, { out = OUT .. "movies/" .. sr.movie,
          title = ("%s: %s"):format(sr.movie, cap), fixed_range = true, label = label })
        res.first_t = frames[1].t
        L.log("  " .. res.message)
        R.movies[#R.movies + 1] = { name = sr.movie, caption = cap, p = sr.p, res = res }
      else
        R.movies[#R.movies + 1] = { name = sr.movie, caption = captions[sr.movie]:format(F.fmtp(sr.p)), p = sr.p, res = { message = "skipped (movies=false)" } }
      end
    end
  end
end)

R.timings = timings
R.cfg = cfg
R.args = a
R.L = L
stage("report (figures/README.md)", function()
  local report = dofile(here .. "report.lua")
  report(R, { out = OUT, total = shell.now() - T0, F = F, B = B })
end)
L.log(("make figures: %.1f s wall, %.0f s of runs on the workers"):format(shell.now() - T0, L.cpu))
