-- Transitions against dt: the critical pressures of models 1, 2 and 3
-- (exact turn angle) located by bisection to `tol` at a range of time
-- steps, with spring switches taken at step ends (the paper's way) and with
-- each switch located inside its step (event location). Beside them, the
-- paper's brackets. Writes figures/numerics/transitions_dt.{csv,png,svg}.
-- Models 1 and 2 run their scripts (scripts/model*.lua, absorbing steady
-- state); model 3 runs scripts/figures/point.lua, whose window-means stop
-- also ends the runs whose polar springs chatter at chi_c (below p_c1);
-- its runs stop at t = 3000 at the latest (a run just above p_c3 with
-- located switches can lose axial symmetry and relax for thousands of
-- time units).
-- Runs that end without a steady (or stationary) state are left out of
-- the bisection (bisect.settled) and counted in the `unsettled` column.
-- usage: activeshell scripts/chart_transitions.lua [quick=true] [models=model3] [replot=true]
local shell = require "activeshell"
local bisect = require "activeshell.bisect"
local here = arg and arg[0] and arg[0]:match("^(.*)/") or "scripts"
local L = dofile(here .. "/chart_lib.lua")
local a = shell.args {
  quick = { false, "two time steps only (a smoke test of the script)" },
  tol = { 1e-5, "width of the final bracket" },
  out = { L.dir, "output folder" },
  models = { "model1,model2,model3", "models to run (comma separated); the others' rows are kept from the CSV" },
  replot = { false, "only redraw the chart from the CSV of an earlier run" },
}
local function fail(msg) error({ message = msg, usage = true }, 0) end
-- one entry per transition: its model, script, starting bracket, paper's bracket
local point = here .. "/figures/point.lua"
local TRANSITIONS = {
  { model = "model1", name = "p_c", lo = 0.064, hi = 0.067, paper = { 0.0653, 0.0654 } },
  { model = "model2", name = "p_c", lo = 0.069, hi = 0.072, paper = { 0.070, 0.071 } },
  { model = "model3", name = "p_c1", lo = 0.103, hi = 0.106, paper = { 0.104, 0.105 } },
  { model = "model3", name = "p_c2", lo = 0.177, hi = 0.180, paper = { 0.175, 0.18 } },
  { model = "model3", name = "p_c3", lo = 0.338, hi = 0.341, paper = { 0.339, 0.34 } },
}
local function eval_for(tr, dt, locate, prep)
  if tr.model == "model3" then
    return bisect.sweep_eval { script = point, args = { model = "model3", dt = dt, angle = "exact", locate = locate,
      tmax = 3000, state = prep }, shared_file = prep }
  end
  return bisect.sweep_eval { script = here .. "/" .. tr.model .. ".lua", args = { dt = dt, angle = "exact",
    locate = locate, tmax = 20000, prep = prep } }
end
local run = {}
for m in a.models:gmatch("[^,%s]+") do
  if not m:match("^model[123]$") then fail("models: unknown model " .. m .. " (model1, model2, model3)") end
  run[m] = true
end
local DTS = a.quick and { 0.04, 0.02 } or { 0.04, 0.02, 0.01, 0.005, 0.002, 0.001 }
local csv_path = a.out .. "/transitions_dt.csv"
L.mkdir(a.out)

-- rows of an earlier run: all of them to replot, those of the models not
-- run now otherwise (rows without a transition column are their model's p_c)
local rows = {}
local t0 = shell.now()
local old = L.read_rows(csv_path)
if not old and a.replot then fail("replot: no " .. csv_path) end
for _, r in ipairs(old or {}) do
  r.transition = r.transition or "p_c"
  if a.replot or not run[r.model] then rows[#rows + 1] = r end
end
if a.replot then
  local seen = {}
  DTS = {}
  for _, r in ipairs(rows) do
    if not seen[r.dt] then seen[r.dt] = true; DTS[#DTS + 1] = r.dt end
  end
  table.sort(DTS, function(x, y) return x > y end)
else
  -- the prepared states' folder: removed at the end, by an error or a stop
  -- too (os.tmpname's file, and the folder beside it, stayed)
  local scratch <close> = shell.util.temp_dir()
  local tmp = scratch.path
  for _, tr in ipairs(TRANSITIONS) do
    if run[tr.model] then
      for _, dt in ipairs(DTS) do
        for _, locate in ipairs { false, true } do
          -- one prepared state per model family and dt (point.lua's and the
          -- model scripts' caches are the same recipe, but keep them apart)
          local prep = ("%s/prep_%s_%g.ckpt"):format(tmp, tr.model == "model3" and "point" or "model", dt)
          local r = bisect.locate { eval = eval_for(tr, dt, locate, prep), lo = tr.lo, hi = tr.hi, tol = a.tol }
          rows[#rows + 1] = { model = tr.model, transition = tr.name, dt = dt, locate = locate and 1 or 0, lo = r.lo,
            hi = r.hi, p_c = r.p_c, discontinuous = r.discontinuous and 1 or 0, paper_lo = tr.paper[1],
            paper_hi = tr.paper[2], runs = r.evals, unsettled = #r.unsettled }
          print(("%s %s dt=%g %s: %s%s"):format(tr.model, tr.name, dt,
            locate and "located switches" or "switches at step ends", bisect.format(r),
            r.discontinuous and "" or " (no jump left: not a discontinuity in this bracket)"))
        end
      end
    end
  end
  scratch:remove()
  local order = {}
  for i, tr in ipairs(TRANSITIONS) do order[tr.model .. tr.name] = i end
  table.sort(rows, function(x, y)
    local i, j = order[x.model .. x.transition] or 99, order[y.model .. y.transition] or 99
    if i ~= j then return i < j end
    if x.dt ~= y.dt then return x.dt > y.dt end
    return x.locate < y.locate
  end)
  L.csv(csv_path, { "model", "transition", "dt", "locate", "lo", "hi", "p_c", "discontinuous", "paper_lo", "paper_hi",
    "runs", "unsettled" }, rows)
end

-- one panel per transition, its p_c on its own scale (spanning the data
-- and the paper's bracket, dashed)
local blocks, panels = {}, {}
local color = { model1 = "#1f77b4", model2 = "#d62728", model3 = "#2ca02c" }
for ti, tr in ipairs(TRANSITIONS) do
  local plots, ylo, yhi = {}, tr.paper[1], tr.paper[2]
  for _, locate in ipairs { 0, 1 } do
    local data = {}
    for _, r in ipairs(rows) do
      if r.model == tr.model and r.transition == tr.name and r.locate == locate then
        data[#data + 1] = { r.dt, r.p_c, r.lo, r.hi }
        ylo, yhi = math.min(ylo, r.lo), math.max(yhi, r.hi)
      end
    end
    local name = ("t%d_%d"):format(ti, locate)
    blocks[#blocks + 1] = L.block(name, data)
    plots[#plots + 1] = ("$%s using 1:2:3:4 with yerrorlines lw 2 pt %d lc rgb '%s' title '%s'"):format(name,
      locate == 1 and 7 or 4, locate == 1 and color[tr.model] or "gray20",
      locate == 1 and "switches located in the step" or "switches at step ends")
  end
  plots[#plots + 1] = ("%g with lines dt 2 lc rgb 'gray40' title 'paper: %g < p_c < %g', %g with lines dt 2 lc rgb 'gray40' notitle")
    :format(tr.paper[1], tr.paper[1], tr.paper[2], tr.paper[2])
  local pad = 0.1 * (yhi - ylo)
  panels[#panels + 1] = ("set title '%s, %s'\nset yrange [%.8g:%.8g]\nplot %s"):format(tr.model, tr.name:gsub("^p_(.*)$", "p_{%1}"), ylo - pad,
    yhi + pad, table.concat(plots, ", \\\n  "))
end
local body = ([[
set multiplot layout 2,3 title 'Critical pressures against the time step (exact turn angle; bisection to %g in p; bars: the bracket)'
set logscale x
set xlabel 'time step dt'
set ylabel 'critical pressure'
set key bottom right
set grid
set format y '%%.5f'
set xrange [%g:%g]
%s
]]):format(a.tol, DTS[#DTS] / 1.5, DTS[1] * 1.5, table.concat(panels, "\n"))
L.gnuplot(a.out .. "/transitions_dt", blocks, body, { 1500, 900 })
print(("transitions against dt: %d bisections in %.0f s -> %s/transitions_dt.{csv,png,svg}"):format(#rows,
  shell.now() - t0, a.out))
