-- Stability of the paper's steady states, mode by mode: for models 1, 2
-- and 3 along the pressures of the paper's sweeps (figures/*_sweep.csv),
-- the protocol is run to its end state (shell.paper.run) and the linear
-- spectrum of that state with its K pattern frozen (s:stability) gives the
-- largest growth rate of each azimuthal number m. Critical pressures
-- (figures/critical_pressures.csv) are marked. A rate above 0 is a linear
-- instability of the symmetric shape; marginal springs (curvature within
-- tol of chi_c) are counted, as there the frozen-K linearisation is
-- one-sided. Writes figures/numerics/stability_modes.{csv,png,svg}.
-- usage: activeshell scripts/chart_stability_modes.lua [dt=0.01] [quick=true] [replot=true]
local shell = require "activeshell"
local here = arg and arg[0] and arg[0]:match("^(.*)/") or "scripts"
local L = dofile(here .. "/chart_lib.lua")
local a = shell.args {
  dt = { 1e-2, "time step of the runs" },
  quick = { false, "three pressures per model (a smoke test of the script)" },
  replot = { false, "draw from the CSV of an earlier run" },
  tol = { 1e-3, "marginal springs: |chi - chi_c| <= tol chi_c" },
  out = { L.dir, "output folder" },
}
L.mkdir(a.out)
local csv_path = a.out .. "/stability_modes.csv"

local MODELS = {
  { name = "model1", sweep = "figures/fig4_model1_sweep.csv", rule = shell.models.model1 },
  { name = "model2", sweep = "figures/figS5_model2_sweep.csv", rule = shell.models.model2 },
  { name = "model3", sweep = "figures/fig8_model3_sweep.csv", rule = shell.models.model3 },
}

local function pressures(path)
  local rows = assert(L.read_rows(path), "no sweep file " .. path)
  local ps = {}
  for _, r in ipairs(rows) do ps[#ps + 1] = r.p end
  if a.quick then ps = { ps[1], ps[#ps // 2 + 1], ps[#ps] } end
  return ps
end

-- the arguments of a model script, defaults but p, dt and the shared preparation
local function args(p, prep)
  local t = {}
  for k, v in pairs(shell.paper.arg_spec) do t[k] = v[1] end
  t.p, t.dt, t.prep = p, a.dt, prep
  return t
end

local rows = a.replot and assert(L.read_rows(csv_path), "replot: no " .. csv_path) or {}
local nm
if not a.replot then
  -- P.prepare writes it on the first run, loads it on the others; its
  -- folder goes at the end, by an error or a stop too (the file stayed)
  local scratch <close> = shell.util.temp_dir()
  local prep = scratch.path .. "/prep.ckpt"
  for _, M in ipairs(MODELS) do
    for _, p in ipairs(pressures(M.sweep)) do
      local s, f = shell.paper.run(M.name, M.rule {}, args(p, prep))
      local r = s:stability { vector = false, tol = a.tol }
      nm = #r.modes
      local row = { model = M.name, p = p, status = f.status, A = f.A, AR = f.AR, max_rate = r.max_rate,
        mode = r.mode, marginal = #r.marginal, rigid = r.rigid, method = r.method }
      for m = 0, nm - 1 do row["m" .. m] = r.modes[m + 1] end
      rows[#rows + 1] = row
      io.stderr:write(("%s p=%.5g max_rate=%.4g m=%d marginal=%d\n"):format(M.name, p, r.max_rate, r.mode, #r.marginal))
    end
  end
  scratch:remove()
  local cols = { "model", "p", "status", "A", "AR", "max_rate", "mode", "marginal", "rigid", "method" }
  for m = 0, nm - 1 do cols[#cols + 1] = "m" .. m end
  L.csv(csv_path, cols, rows)
end
nm = nm or 0
for k in pairs(rows[1]) do
  local m = tonumber(k:match("^m(%d+)$"))
  if m and m + 1 > nm then nm = m + 1 end
end

-- critical pressures: the middle of each bracket (exact angle, dt = 0.01, the plain variant)
local crit = {}
for _, r in ipairs(L.read_rows("figures/critical_pressures.csv") or {}) do
  if r.angle == "exact" and r.dt == 0.01 and (r.variant == nil or r.variant == "") and r.lo then
    crit[r.model] = crit[r.model] or {}
    table.insert(crit[r.model], { p = 0.5 * (r.lo + r.hi), name = r.transition })
  end
end

local blocks, body = {}, {
  "set multiplot layout 1,3 title 'Largest growth rate of each azimuthal mode m of the steady state (K frozen), " ..
    "against pressure; dashed: critical pressures; above 0: linearly unstable'",
  "set xlabel 'p'", "set ylabel 'largest Re s of mode m (1/time)'", "set grid", "set key outside right top",
  -- the stiff modes are overdamped, Re s -> -zeta / 2m = -3: the window is the part near 0
  "set yrange [-0.3:0.03]",
  "set style line 1 lc rgb '#000000' lw 1",
}
local colors = { "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b" }
for _, M in ipairs(MODELS) do
  local plots = {}
  for m = 0, nm - 1 do
    local b = {}
    for _, r in ipairs(rows) do
      if r.model == M.name then b[#b + 1] = { r.p, r["m" .. m] } end
    end
    local bn = ("%s_m%d"):format(M.name, m)
    blocks[#blocks + 1] = L.block(bn, b)
    local style = m < #colors and ("lc rgb '%s' lw 2 pt 7 ps 0.5"):format(colors[m + 1]) or "lc rgb '#bbbbbb' lw 1 pt 7 ps 0.3"
    local title = m < #colors and ("'m = %d'"):format(m) or (m == #colors and "'m >= " .. m .. "'" or "''")
    plots[#plots + 1] = ("$%s using 1:2 with linespoints %s title %s"):format(bn, style, title)
  end
  local mb = {}
  for _, r in ipairs(rows) do
    if r.model == M.name and r.marginal > 0 then mb[#mb + 1] = { r.p, r.max_rate } end
  end
  if #mb > 0 then
    blocks[#blocks + 1] = L.block(M.name .. "_marg", mb)
    plots[#plots + 1] = ("$%s_marg using 1:2 with points pt 6 ps 1.5 lc rgb 'black' title 'marginal springs'"):format(M.name)
  end
  local arrows = { "unset arrow" }
  for _, c in ipairs(crit[M.name] or {}) do
    arrows[#arrows + 1] = ("set arrow from %.10g, graph 0 to %.10g, graph 1 nohead dt 2 lc rgb 'black'"):format(c.p, c.p)
    arrows[#arrows + 1] = ("set label '%s' at %.10g, graph 0.97 left offset 0.3,0 font ',8' noenhanced"):format(c.name, c.p)
  end
  body[#body + 1] = table.concat(arrows, "\n")
  body[#body + 1] = ("set title '%s'\nset xzeroaxis lt -1 lw 1.5\nplot %s\nunset label"):format(M.name,
    table.concat(plots, ", \\\n  "))
end
L.gnuplot(a.out .. "/stability_modes", blocks, table.concat(body, "\n"), { 1800, 560 })
print(("chart_stability_modes: %d states; %s.{csv,png,svg}"):format(#rows, a.out .. "/stability_modes"))
