-- Stability map: the largest stable dt of every fixed-step method against
-- pressure (0.02 to 0.4), for the passive shell (K = 1) and with every
-- spring stiffened to K = 5 (model 3's excited springs), found by bisection
-- on dt; the linear prediction s:stable_dt() from the stiffest spring is
-- overlaid. At each pressure the shell is first relaxed to its steady state
-- (FIRE); a dt counts as stable when, from that state nudged by 1e-6 at
-- every coordinate, N steps stay within 1e-3 of it.
-- Writes figures/numerics/stability.{csv,png,svg}.
-- usage: activeshell scripts/chart_stability.lua [quick=true] [steps=2000]
local shell = require "activeshell"
local core = require "activeshell.core"
local here = arg and arg[0] and arg[0]:match("^(.*)/") or "scripts"
local L = dofile(here .. "/chart_lib.lua")
local a = shell.args {
  quick = { false, "fewer pressures (a smoke test of the script)" },
  steps = { 2000, "steps a stable dt must survive" },
  out = { L.dir, "output folder" },
}

local METHODS = { "exp", "verlet", "euler", "gjf", "rk4" }
local PRESSURES = a.quick and { 0.05, 0.2 } or { 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4 }
local STIFF = { 1, 5 }
local BISECT = a.quick and 4 or 7 -- halvings of the bracket's log width: 2^(1/2^7) ~ 0.5 %

-- The relaxed steady state at pressure p with every K (and K0) set to k.
local function steady(p, k)
  local s = core.globe { dt = 1e-2 }
  for i = 1, s.ns do s.K0[i] = k; s.K[i] = k end
  s.pressure = p
  local r, st = s:relax { ftol = 1e-9, max_iter = 200000 }
  return s, r, st
end

local function nudge(s)
  local seed = 12345
  for i = 1, s.nv do
    local p = s.x[i]
    for c = 1, 3 do
      seed = (seed * 1103515245 + 12345) % 2147483648
      p[c] = p[c] + 1e-6 * (seed / 2147483648 - 0.5) * 2
    end
    s.x[i] = p
  end
end

local function stable(eq, xeq, method, dt)
  local c = eq:clone()
  c.integrator = method
  c.dt = dt
  nudge(c)
  local r = c:step(a.steps)
  if r == "diverged" then return false end
  local dev = 0
  for i = 1, c.nv do
    local p, q = c.x[i], xeq[i]
    for k = 1, 3 do dev = math.max(dev, math.abs(p[k] - q[k])) end
  end
  return dev < 1e-3
end

-- Largest stable dt up to DT_MAX: bracket by doubling or halving from a
-- guess, then bisect on a log scale. nil if even guess/64 is unstable.
-- (exp's damping factor e^{-zeta dt} keeps soft states "stable" at any dt,
-- while the motion itself freezes: hence the cap.)
local DT_MAX = 1.0
local function largest(eq, xeq, method, guess)
  local lo, hi
  guess = math.min(guess, DT_MAX)
  if stable(eq, xeq, method, guess) then
    lo = guess
    while lo < DT_MAX and stable(eq, xeq, method, math.min(2 * lo, DT_MAX)) do lo = math.min(2 * lo, DT_MAX) end
    if lo >= DT_MAX then return DT_MAX end
    hi = math.min(2 * lo, DT_MAX)
  else
    hi = guess
    while hi > guess / 64 and not stable(eq, xeq, method, hi / 2) do hi = hi / 2 end
    lo = hi / 2
    if not stable(eq, xeq, method, lo) then return nil end
  end
  for _ = 1, BISECT do
    local mid = math.sqrt(lo * hi)
    if stable(eq, xeq, method, mid) then lo = mid else hi = mid end
  end
  return lo
end

local c0, t0 = os.clock(), os.time()
L.mkdir(a.out)
local rows = {}
for _, k in ipairs(STIFF) do
  for _, p in ipairs(PRESSURES) do
    local eq, r = steady(p, k)
    local pred = eq:stable_dt()
    local xeq = {}
    for i = 1, eq.nv do xeq[i] = eq.x[i] end
    local row = { K = k, p = p, relax = r, area = eq:area(), predicted = pred }
    for _, m in ipairs(METHODS) do row[m] = largest(eq, xeq, m, pred) or "" end
    rows[#rows + 1] = row
    io.stderr:write(("K=%g p=%.2f (%s, A=%.1f): predicted %.4f;"):format(k, p, r, row.area, pred))
    for _, m in ipairs(METHODS) do io.stderr:write((" %s %s"):format(m, row[m] ~= "" and ("%.4f"):format(row[m]) or "-")) end
    io.stderr:write("\n")
  end
end

local cols = { "K", "p", "relax", "area", "predicted" }
for _, m in ipairs(METHODS) do cols[#cols + 1] = m end
L.csv(a.out .. "/stability.csv", cols, rows)

local blocks, body = {}, {
  "set multiplot layout 1,2 title 'Largest stable dt against pressure (bisection; " .. a.steps
    .. " steps from the relaxed state nudged by 1e-6; searched up to dt = 1)'",
  "set logscale y", "set grid", "set key top right font ',9'", "set xlabel 'pressure p'",
  "set ylabel 'largest stable dt'", "set format y '%g'",
}
for _, k in ipairs(STIFF) do
  local plots = {}
  for _, m in ipairs(METHODS) do
    local b = {}
    for _, r in ipairs(rows) do
      if r.K == k and r[m] ~= "" then b[#b + 1] = { r.p, r[m] } end
    end
    local name = ("%s_K%d"):format(m, k)
    blocks[#blocks + 1] = L.block(name, b)
    -- verlet and gjf coincide within 1 %: verlet drawn wide and dashed under gjf
    local style = m == "verlet" and "lw 4 dt 2 pt 6 ps 1.5" or "lw 1 pt 7"
    plots[#plots + 1] = ("$%s using 1:2 with linespoints lc rgb '%s' %s title '%s'"):format(name, L.colors[m], style, m)
  end
  local b = {}
  for _, r in ipairs(rows) do if r.K == k then b[#b + 1] = { r.p, r.predicted } end end
  blocks[#blocks + 1] = L.block("pred_K" .. k, b)
  plots[#plots + 1] = ("$pred_K%d using 1:2 with lines lc rgb 'black' dt 2 lw 2 title 's:stable\\_dt() (linear, stiffest spring)'"):format(k)
  body[#body + 1] = ("set title '%s'\nplot %s"):format(k == 1 and "passive shell (K = 1)" or "all springs stiffened, K = 5",
    table.concat(plots, ", \\\n  "))
end
L.gnuplot(a.out .. "/stability", blocks, table.concat(body, "\n"), { 1400, 600 })
io.stderr:write(("chart_stability: %d states, %.0f s CPU, %d s wall\n"):format(#rows, os.clock() - c0, os.time() - t0))
