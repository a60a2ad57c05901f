-- Transitions against dt: the critical pressure of models 1 and 2 (exact
-- turn angle) located by bisection to `tol` at a range of time steps, with
-- spring switches taken at step ends (the paper's way) and with each switch
-- located inside its step (event location). Beside them, the paper's
-- brackets. Writes figures/numerics/transitions_dt.{csv,png,svg}.
-- usage: activeshell scripts/chart_transitions.lua [quick=true]
local shell = require "activeshell"
local bisect = require "activeshell.bisect"
local here = arg and arg[0] and arg[0]:match("^(.*)/") or "scripts"
local L = dofile(here .. "/chart_lib.lua")
local a = shell.args {
  quick = { false, "two time steps only (a smoke test of the script)" },
  tol = { 1e-5, "width of the final bracket" },
  out = { L.dir, "output folder" },
  replot = { false, "only redraw the chart from the CSV of an earlier run" },
}
local MODELS = {
  { name = "model1", lo = 0.064, hi = 0.067, paper = { 0.0653, 0.0654 } },
  { name = "model2", lo = 0.069, hi = 0.072, paper = { 0.070, 0.071 } },
}
local DTS = a.quick and { 0.04, 0.02 } or { 0.04, 0.02, 0.01, 0.005, 0.002, 0.001 }
local tmp = os.tmpname() .. ".d"
os.execute("mkdir -p " .. tmp)
L.mkdir(a.out)

local rows = {}
local t0 = shell.now()
if a.replot then
  local csv = shell.plot.read_csv(a.out .. "/transitions_dt.csv")
  for i = 1, csv.n do
    local r = {}
    for _, name in ipairs(csv.names) do r[name] = csv.columns[name][i] end
    rows[i] = r
  end
  DTS = {}
  for _, r in ipairs(rows) do if r.model == MODELS[1].name and r.locate == 0 then DTS[#DTS + 1] = r.dt end end
end
for _, m in ipairs(a.replot and {} or MODELS) do
  for _, dt in ipairs(DTS) do
    for _, locate in ipairs { false, true } do
      local args = { dt = dt, exact_angle = true, locate = locate, tmax = 20000,
        prep = ("%s/prep_%g.ckpt"):format(tmp, dt) }
      local eval = bisect.sweep_eval { script = here .. "/" .. m.name .. ".lua", args = args }
      local r = bisect.locate { eval = eval, lo = m.lo, hi = m.hi, tol = a.tol }
      rows[#rows + 1] = { model = m.name, dt = dt, locate = locate and 1 or 0, lo = r.lo, hi = r.hi, p_c = r.p_c,
        paper_lo = m.paper[1], paper_hi = m.paper[2], runs = r.evals }
      print(("%s dt=%g %s: %s"):format(m.name, dt, locate and "located switches" or "switches at step ends",
        bisect.format(r)))
    end
  end
end
os.execute("rm -rf " .. tmp)
if not a.replot then
  L.csv(a.out .. "/transitions_dt.csv", { "model", "dt", "locate", "lo", "hi", "p_c", "paper_lo", "paper_hi", "runs" }, rows)
end

-- one panel per model, its p_c on its own scale, the paper's bracket dashed
local blocks, panels = {}, {}
for mi, m in ipairs(MODELS) do
  local plots = {}
  for _, locate in ipairs { 0, 1 } do
    local data = {}
    for _, r in ipairs(rows) do
      if r.model == m.name and r.locate == locate then data[#data + 1] = { r.dt, r.p_c, r.lo, r.hi } end
    end
    local name = ("%s_%d"):format(m.name, locate)
    blocks[#blocks + 1] = L.block(name, data)
    plots[#plots + 1] = ("$%s using 1:2:3:4 with yerrorlines lw 2 pt %d lc rgb '%s' title '%s, %s'"):format(name,
      locate == 1 and 7 or 4, mi == 1 and "#1f77b4" or "#d62728", m.name,
      locate == 1 and "switches located in the step" or "switches at step ends")
  end
  plots[#plots + 1] = ("%g with lines dt 2 lc rgb 'gray40' title 'paper: %g < p_c < %g', %g with lines dt 2 lc rgb 'gray40' notitle")
    :format(m.paper[1], m.paper[1], m.paper[2], m.paper[2])
  panels[#panels + 1] = ("set title '%s'\nset yrange [%g:%g]\nplot %s"):format(m.name, m.paper[1] - 0.0004,
    m.paper[2] + 0.0004, table.concat(plots, ", \\\n  "))
end
local body = ([[
set multiplot layout 1,2 title 'Critical pressure against the time step (exact turn angle; bisection to %g in p; bars: the bracket)'
set logscale x
set xlabel 'time step dt'
set ylabel 'critical pressure p_c'
set key bottom right
set grid
set xrange [%g:%g]
%s
]]):format(a.tol, DTS[#DTS] / 1.5, DTS[1] * 1.5, table.concat(panels, "\n"))
L.gnuplot(a.out .. "/transitions_dt", blocks, body, { 1400, 520 })
print(("transitions against dt: %d bisections in %.0f s -> %s/transitions_dt.{csv,png,svg}"):format(#rows,
  shell.now() - t0, a.out))
