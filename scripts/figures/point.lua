-- One run of the paper's protocol from the prepared state: at t_on the rule
-- of the model is switched on and the pressure stepped from p0 to p; the
-- run goes on to the absorbing steady state (the same criterion as
-- scripts/model*.lua). Prints a result line; optionally writes the time
-- series, movie frames and the final spectra and shape.
-- With symmetry=axial the run (after the preparation, which is the
-- network's) steps one meridian and the poles (s.symmetry = "axial"); the
-- result line says symmetry= and cpu_s= (os.clock around the run alone).
-- usage: activeshell scripts/figures/point.lua model=model1 p=0.05 dt=1e-2 state=FILE
local shell = require "activeshell"
local util = require "activeshell.util"
local here = arg[0]:match("^(.*/)") or "./"
local L = dofile(here .. "lib.lua")
local spec = shell.paper.arg_spec
local a = shell.args {
  model = { "model1", "model1, model2, model3 or passive" },
  p = { 0.05, "pressure after activation" },
  dt = { spec.dt[1], "time step" },
  state = { "", "prepared state at p0 (a checkpoint: computed and saved there if missing); empty: prepare here" },
  angle = { "exact", "turn angle in the curvature: exact (acos) or chord (sqrt(2(1-cos)))" },
  tmax = { spec.tmax[1], spec.tmax[2] },
  vtol = { spec.vtol[1], spec.vtol[2] },
  settle = { spec.settle[1], spec.settle[2] },
  chi_c = { spec.chi_c[1], spec.chi_c[2] },
  p0 = { spec.p0[1], spec.p0[2] },
  t_on = { spec.t_on[1], spec.t_on[2] },
  integrator = { spec.integrator[1], spec.integrator[2] },
  locate = { spec.locate[1], spec.locate[2] },
  series = { "", "CSV time series (t, p, A, V, AR, f_lat, f_long, asym)" },
  every = { 0.5, "time series sampling period" },
  frames = { "", "frames file for a movie" },
  frame_every = { 5.0, "movie frame period" },
  final = { "", "prefix of the final spectra (PREFIX.spec.csv) and shape (PREFIX.frame)" },
  window = { 50.0, "chattering: stop when the window means of A and D/2R stay put (0: never)" },
  wtol = { 1e-4, "chattering: relative change of the window means accepted as stationary" },
  rule_every = { 1, "check the rule every N steps (1: every step, as the paper)" },
  perturb = { 0.0, "random displacement (length units) of every vertex at t_on: tests axial symmetry" },
  seed = { 1, "seed of the perturbation" },
  pole = { "circle", "turn of the meridians through a pole: circle (default) or ring (docs/pole.md)" },
  count = { false, "count switches per spring (polar longitudinal springs apart; sw_* result fields)" },
  stability = { false, "the end state's spectrum in the whole network (s.symmetry = 'none', K frozen): max_rate=, mode=, marginal=" },
  symmetry = { "none", "none: step the whole network; axial: one meridian and the poles (the run after t_on)",
    choices = { "none", "axial" } },
}
if a.angle ~= "exact" and a.angle ~= "chord" then
  error({ message = "angle must be exact or chord", usage = true }, 0)
end
if a.symmetry == "axial" and (a.perturb > 0 or a.locate) then
  error({ message = "symmetry=axial runs a symmetric state with fixed steps: not with perturb= or locate=true", usage = true }, 0)
end
-- the paper's checks of the numbers a run shares with scripts/model*.lua
-- (dt, tmax and t_on, p and p0, vtol, settle, integrator)
shell.paper.check { p = a.p, dt = a.dt, tmax = a.tmax, vtol = a.vtol, settle = a.settle, chi_c = a.chi_c, p0 = a.p0,
  t_on = a.t_on, integrator = a.integrator, angle = a.angle, every = a.every }
local now = shell.now or os.clock
local wall0 = now()
local s = shell.paper.prepare { dt = a.dt, p0 = a.p0, t_on = a.t_on, integrator = a.integrator,
  prep = a.state ~= "" and a.state or nil }
s.integrator = a.integrator
s.exact_angle = a.angle == "exact"
if a.pole ~= "circle" then s.pole = a.pole end
if a.locate then s:numerics { locate = true } end
local t_on, steps0 = s.t, s.steps
-- the preparation is the network's (one checkpoint for both paths): the
-- wedge is taken from it here
if a.symmetry ~= "none" then s.symmetry = a.symmetry end
if a.perturb > 0 then
  math.randomseed(a.seed)
  local X = s.x
  for i = 1, s.nv do
    local x = X[i]
    X[i] = { x[1] + a.perturb * (2 * math.random() - 1), x[2] + a.perturb * (2 * math.random() - 1),
      x[3] + a.perturb * (2 * math.random() - 1) }
  end
end
local asym_0 = s:asymmetry()
s.pressure = a.p
local rule = L.rule(a.model, a)
if a.rule_every > 1 then
  -- an experiment on rule timing: the rule's watch checks every N steps
  local watch = shell.methods.watch
  shell.methods.watch = function(sh, o) o.every = a.rule_every; return watch(sh, o) end
  rule:install(s)
  shell.methods.watch = watch
else
  rule:install(s)
end

-- A reversible rule can chatter (model 3 at low pressure): springs at chi_c
-- switch back and forth while the shape no longer changes, so the
-- absorbing-state criterion is never met. Such a run is stopped as
-- "stationary" by the library's criterion (stop.stationary: the window
-- means of A and D/2R agree to wtol over three windows while springs still
-- switch); it reports the last window's means, switching rate and spread.
local chatter, osc_A, osc_AR, mean_A, mean_AR, mean_fl, mean_fo = 0, 0, 0, nil, nil, nil, nil
local stationary
if a.window > 0 then
  stationary = shell.stop.stationary { window = a.window, wtol = a.wtol, switches = function() return rule.switches end }
  stationary:install(s)
end

-- Switches per spring (a.count): every crossing of chi_c switches a spring
-- of model 3, so a second watch counts them, in buckets of window/10 so that
-- the last window's counts are known at the stop. Polar: the 2 nphi
-- longitudinal springs at a pole, whose curvature depends on s.pole.
local counts
if a.count then
  local nb, bw = 11, (a.window > 0 and a.window or 50) / 10
  counts = { total = {}, bucket = {}, b = {}, bw = bw, nb = nb }
  for k = 0, nb - 1 do counts.bucket[k], counts.b[k] = {}, -1 end
  s:watch { quantity = "curvature", threshold = a.chi_c, name = "count", fn = function(sh, ids)
    local b = math.floor((sh.t - t_on) / bw)
    local slot = b % nb
    if counts.b[slot] ~= b then counts.bucket[slot], counts.b[slot] = {}, b end
    local bk = counts.bucket[slot]
    for i = 1, #ids do
      local id = ids[i]
      counts.total[id] = (counts.total[id] or 0) + 1
      bk[id] = (bk[id] or 0) + 1
    end
  end }
end

-- deviation from axial symmetry, watched through the whole run
local asym_max, asym_t = s:asymmetry(), s.t
s:on("after_step", function(sh)
  local d = sh:asymmetry()
  if d > asym_max then asym_max, asym_t = d, sh.t end
end, { period = 1.0, name = "asymmetry" })

local rec, frames
if a.series ~= "" then
  rec = shell.output.csv(a.series, shell.output.series_columns)
  rec:row(s:observe())
  s:on("after_step", function(sh) rec:row(sh:observe()) end, { period = a.every, name = "csv" })
end
if a.frames ~= "" then frames = shell.plot.record_frames(s, a.frames, a.frame_every) end

local cpu0 = os.clock()
local reason, st = s:run { tmax = a.tmax, steady = true, vtol = a.vtol, settle = a.settle }
local cpu_s = os.clock() - cpu0
local run_symmetry = s.symmetry -- the path the run took (the stability check below expands it)
local r = stationary and stationary.result
if reason == "stopped" and r then
  reason = "stationary"
  chatter, osc_A, osc_AR, mean_A, mean_AR, mean_fl, mean_fo = r.chatter, r.osc_A, r.osc_AR, r.A, r.AR, r.f_lat, r.f_long
end
if rec then rec:row(s:observe()); rec:close() end
if frames then frames:add(shell.plot.capture(s)); frames:close() end
local d = s:asymmetry()
if d > asym_max then asym_max, asym_t = d, s.t end

if a.final ~= "" then
  local long, lat = s:spectrum("long", 1), s:spectrum("lat", 1)
  local K = s.K
  local cols = { i = {}, chi_long = {}, K_long = {}, chi_lat = {}, K_lat = {} }
  -- K of the springs the spectra show: meridian 1 from the south pole, and
  -- the first spring of each ring (the spring ids follow s.kind/circle/index)
  local kind, circle, index = s.kind, s.circle, s.index
  local klong, klat = {}, {}
  for i = 1, s.ns do
    if kind[i] == "long" and circle[i] == 1 then klong[index[i]] = K[i] end
    if kind[i] == "lat" and index[i] == 1 then klat[circle[i]] = K[i] end
  end
  for i = 1, #long do
    cols.i[i], cols.chi_long[i], cols.K_long[i] = i, long[i], klong[i]
    cols.chi_lat[i], cols.K_lat[i] = lat[i], klat[i]
  end
  shell.plot.write_csv(a.final .. ".spec.csv", cols, { "i", "chi_long", "K_long", "chi_lat", "K_lat" })
  local w = shell.plot.frame_writer(a.final .. ".frame", s)
  w:add(shell.plot.capture(s))
  w:close()
end

-- the smallest latitudinal curvature of the final state under both
-- definitions of the turn angle (what decides when the equatorial rings
-- soften in models 1 and 2)
local function lat_min(sh)
  local m, C, kinds = math.huge, sh.curvature, sh.kind
  for i = 1, sh.ns do if kinds[i] == "lat" and C[i] < m then m = C[i] end end
  return m
end
-- where the shape is least axisymmetric: the ring (1 = next to the south
-- pole) with the largest relative spread of distances from the pole axis
local function worst_ring(sh)
  local X, nphi = sh.x, sh.nphi
  local ps, pn = X[sh.south], X[sh.north]
  local u = { pn[1] - ps[1], pn[2] - ps[2], pn[3] - ps[3] }
  local uu = u[1] ^ 2 + u[2] ^ 2 + u[3] ^ 2
  local best, bj = -1, 0
  for j = 1, sh.nrings do
    local lo, hi, sum = math.huge, 0, 0
    for k = 1, nphi do
      local x = X[1 + (j - 1) * nphi + k]
      local w = { x[1] - ps[1], x[2] - ps[2], x[3] - ps[3] }
      local c1, c2, c3 = u[2] * w[3] - u[3] * w[2], u[3] * w[1] - u[1] * w[3], u[1] * w[2] - u[2] * w[1]
      local r = math.sqrt((c1 * c1 + c2 * c2 + c3 * c3) / uu)
      lo, hi, sum = math.min(lo, r), math.max(hi, r), sum + r
    end
    local d = (hi - lo) / (sum / nphi)
    if d > best then best, bj = d, j end
  end
  return bj
end
local asym_ring = worst_ring(s)

local exact0 = s.exact_angle
s.exact_angle = true
local chi_lat_min_exact = lat_min(s)
s.exact_angle = false
local chi_lat_min_chord = lat_min(s)
s.exact_angle = exact0

local swf = {}
if counts then
  local kinds, index, nth = s.kind, s.index, s.ntheta
  local function polar(id) return kinds[id] == "long" and (index[id] == 1 or index[id] == nth) end
  local bend = math.floor((s.t - t_on) / counts.bw)
  local win = {}
  for k = 0, counts.nb - 1 do
    local b = counts.b[k]
    if b > bend - 10 and b <= bend then for id, n in pairs(counts.bucket[k]) do win[id] = (win[id] or 0) + n end end
  end
  local f = { sw_polar = 0, sw_other = 0, sw_win_polar = 0, sw_win_other = 0, sw_springs_polar = 0, sw_springs_other = 0,
    sw_win_springs_polar = 0, sw_win_springs_other = 0, sw_max = 0 }
  for id, n in pairs(counts.total) do
    local w = polar(id) and "polar" or "other"
    f["sw_" .. w], f["sw_springs_" .. w] = f["sw_" .. w] + n, f["sw_springs_" .. w] + 1
  end
  for id, n in pairs(win) do
    local w = polar(id) and "polar" or "other"
    f["sw_win_" .. w], f["sw_win_springs_" .. w] = f["sw_win_" .. w] + n, f["sw_win_springs_" .. w] + 1
    f.sw_max = math.max(f.sw_max, n)
  end
  f.sw_window = 10 * counts.bw
  swf = f
end

local o = s:observe()
-- a stationary (chattering) run reports the means over its last window:
-- the springs at chi_c flicker, so the values at the stop are one draw
local A_last, AR_last = o.A, o.AR
if reason == "stationary" then o.A, o.AR, o.f_lat, o.f_long = mean_A, mean_AR, mean_fl, mean_fo end
-- springs softened (K < K0) of each kind: in model 3 every spring is
-- excited (softened or stiffened), so these are its discrete state
local nsoft, nstiff, nkind = { lat = 0, long = 0 }, 0, { lat = 0, long = 0 }
local K, K0, kinds = s.K, s.K0, s.kind
for i = 1, s.ns do
  local k = kinds[i]
  nkind[k] = nkind[k] + 1
  if K[i] < K0[i] then nsoft[k] = nsoft[k] + 1 elseif K[i] > K0[i] then nstiff = nstiff + 1 end
end
-- the end state's linear stability in the whole network (every azimuthal
-- mode, not only the symmetric subspace's m = 0), the K pattern frozen
local stab = {}
if a.stability and reason ~= "diverged" then
  s.symmetry = "none"
  local r = s:stability { vector = false }
  stab = { max_rate = r.max_rate, mode = r.mode, marginal = #r.marginal, stab_method = r.method, rigid = r.rigid }
end
-- the library's result fields (as the model scripts print them: hash,
-- force_evals, integrator, drift, F_net, p_end...), then this script's own
local fields = shell.output.state_fields(s, { status = reason, stats = st, model = a.model, p = a.p, dt = a.dt,
  wall_s = now() - wall0 })
for k, v in pairs {
  status = reason, model = a.model, p = a.p, dt = a.dt, t = s.t, steps = s.steps - steps0,
  wall_s = now() - wall0, A = o.A, AR = o.AR, f_lat = o.f_lat, f_long = o.f_long, asym = o.asym,
  asym_max = asym_max, asym_t = asym_t, V = o.V, D = o.D, R_eq = o.R_eq, angle = a.angle,
  t_steady = s.t - t_on, switches = rule.switches, n_stiff = nstiff, chatter = chatter,
  osc_A = osc_A, osc_AR = osc_AR, A_last = A_last, AR_last = AR_last,
  chi_lat_min_exact = chi_lat_min_exact, chi_lat_min_chord = chi_lat_min_chord, asym_0 = asym_0, asym_ring = asym_ring,
  perturb = a.perturb > 0 and a.perturb or nil,
  rule_every = a.rule_every > 1 and a.rule_every or nil,
  locate = a.locate and 1 or nil,
  soft_lat = nsoft.lat / nkind.lat, soft_long = nsoft.long / nkind.long,
  pole = a.pole ~= "circle" and a.pole or nil,
  sw_polar = swf.sw_polar, sw_other = swf.sw_other, sw_springs_polar = swf.sw_springs_polar,
  sw_springs_other = swf.sw_springs_other, sw_win_polar = swf.sw_win_polar, sw_win_other = swf.sw_win_other,
  sw_win_springs_polar = swf.sw_win_springs_polar, sw_win_springs_other = swf.sw_win_springs_other,
  sw_max = swf.sw_max, sw_window = swf.sw_window, symmetry = run_symmetry, cpu_s = cpu_s,
  max_rate = stab.max_rate, mode = stab.mode, marginal = stab.marginal, stab_method = stab.stab_method, rigid = stab.rigid,
  A_full = util.full(o.A), AR_full = util.full(o.AR), -- every digit, for comparisons (A, AR: 6 digits)
} do fields[k] = v end
shell.output.result(fields)
if reason == "diverged" then
  io.stderr:write("activeshell: ", st.message or "diverged", "\n")
  os.exit(1)
end
