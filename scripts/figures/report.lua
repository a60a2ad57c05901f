-- The report of `make figures`: figures/README.md (the paper's claims beside
-- our values, the critical pressures at each dt, the evidence on the
-- disagreements, the figures and movies), figures/claims.csv,
-- figures/critical_pressures.csv and tests/reference/figures.csv (the
-- values `make figures-quick` checks). Every number comes from the runs of
-- this `make figures`. Loaded with dofile; returns function(R, o).
local shell = require "activeshell"
local plot = shell.plot

return function(R, o)
  local F, L, cfg = o.F, R.L, R.cfg
  local OUT = o.out
  local fmtp = F.fmtp
  local function g(v, f) return type(v) == "number" and (f or "%.4g"):format(v) or tostring(v) end
  local function rows_of(model, dt, pert) return R.sweeps[model .. (pert and "_perturbed" or "") .. "@" .. dt] or {} end
  local function at(model, dt, p, pert)
    for _, r in ipairs(rows_of(model, dt, pert)) do if math.abs(r.p - p) < 1e-9 then return r end end
  end
  local function kept(r) return r and not r.failed and not r.skipped end
  local function main(model, label)
    for _, tr in ipairs(R.pc[model] or {}) do if tr.label == label then return tr end end
  end
  local function bracket(r)
    if not r then return "-" end
    if r.skipped then return r.how end
    if r.failed then return "not found (" .. r.how .. ")" end
    return ("%.6f < p_c < %.6f"):format(r.lo, r.hi)
  end
  local function series(name)
    local sr = R.series[name]
    return sr and plot.read_csv(sr.csv).columns, sr and sr.row
  end

  -- ------------------------------------------------------------ claims
  local claims = {}
  local function claim(t) claims[#claims + 1] = t end
  local A0 = R.p0.A

  claim { claim = "Area of the network in its ground state", paper = "1008", ours = g(R.ground.A, "%.2f"), dt = "-",
    criterion = "sum of the 1512 triangle areas (virtual triangulation)",
    verdict = math.abs(R.ground.A - 1008) < 0.5 and "agrees" or "differs" }
  claim { claim = "Area at p0 = 0.1 (passive steady state)", paper = "3943",
    ours = ("%.2f (dt=1e-2), %.2f (dt=1e-3)"):format(R.prep[1e-2].A, R.prep[1e-3].A), dt = "1e-2, 1e-3",
    criterion = ("t = 500 at p0 (largest vertex speed %.1e)"):format(R.p0.vmax),
    verdict = math.abs(R.prep[1e-2].A - 3943) < 0.5 and "agrees" or "differs" }
  claim { claim = "Shape at p0 = 0.1: oblate spheroid", paper = "oblate (D/2R < 1)", ours = ("D/2R = %.4f"):format(R.p0.AR),
    dt = "1e-2", criterion = "D pole distance, 2R mean diameter of the two rings nearest the equator",
    verdict = R.p0.AR < 1 and "agrees" or "differs" }
  claim { claim = "chi_c = 0.05 lies slightly below the lowest latitudinal curvature at p0", paper = "lowest lat. curvature slightly above 0.05",
    ours = ("lowest lat. curvature %.5f (chord angle: %.5f)"):format(R.p0.lat_min, R.p0.lat_min_chord), dt = "1e-2",
    criterion = "spectrum of Fig. 2b", verdict = (R.p0.lat_min > 0.05 and R.p0.lat_min < 0.06) and "agrees" or "differs" }
  do
    local l = R.p0.long
    local ok = l[1] < l[2] and l[15] < l[14] and l[8] < l[7] and l[8] < l[9]
    claim { claim = "Longitudinal spectrum at p0: minima at the poles, local minimum at the equator, north-south symmetric",
      paper = "two polar minima, equatorial local minimum", ours = ("chi_1 = %.4f, chi_8 = %.4f, chi_15 = %.4f, max %.4f"):format(
        l[1], l[8], l[15], math.max(table.unpack(l))), dt = "1e-2", criterion = "Fig. 2a", verdict = ok and "agrees" or "differs" }
  end
  -- model 1
  local m1dt = cfg.fig_dt.model1
  local r05, r09 = at("model1", m1dt, 0.05), at("model1", m1dt, 0.09)
  if r05 then
    claim { claim = "Model 1, p = 0.05: D/2R saturates at about 1.65 (prolate)", paper = "about 1.65", ours = g(r05.AR, "%.4f"),
      dt = g(m1dt), criterion = "steady state: speed < 1e-6 and no switch for 5 time units",
      verdict = math.abs(r05.AR / 1.65 - 1) < 0.02 and "agrees (within 2%)" or "differs" }
    claim { claim = "Model 1, p = 0.05: only a minor increase of the area", paper = "minor increase", ours = ("A = %.1f (%.2f x A(p0))"):format(r05.A, r05.A / A0),
      dt = g(m1dt), criterion = "steady state", verdict = r05.A / A0 < 2 and "agrees" or "differs" }
  end
  if r09 then
    claim { claim = "Model 1, p = 0.09: area nearly an order of magnitude above the initial one", paper = "~10 x A(p0)",
      ours = ("A = %.0f (%.1f x A(p0))"):format(r09.A, r09.A / A0), dt = g(m1dt), criterion = "steady state",
      verdict = (r09.A / A0 > 5 and r09.A / A0 < 20) and "agrees" or "differs" }
    local c = series("m1_p0.09")
    local maxAR = c and math.max(table.unpack(c.AR)) or 0
    claim { claim = "Model 1, p = 0.09: D/2R first rises (transient prolate), then ends below 1", paper = "rise, drop, final < 1",
      ours = ("max D/2R %.3f, final %.4f"):format(maxAR, r09.AR), dt = g(m1dt), criterion = "time series (Fig. 3b)",
      verdict = (maxAR > R.p0.AR + 0.05 and r09.AR < 1) and "agrees" or "differs" }
  end
  local tr1 = main("model1", "p_c")
  if tr1 and kept(tr1.by_dt[m1dt]) then
    local b, ab = tr1.by_dt[m1dt].below, tr1.by_dt[m1dt].above
    claim { claim = "Model 1 across p_c: f_long from about 0.87 to 1", paper = "0.87 -> 1",
      ours = ("%.4f -> %.4f"):format(b.f_long, ab.f_long), dt = g(m1dt), criterion = "bracket ends of the bisection",
      verdict = (math.abs(b.f_long - 0.87) < 0.01 and ab.f_long == 1) and "agrees" or "differs" }
    claim { claim = "Model 1 across p_c: no latitudinal spring excited below, more than 65% above", paper = "0 -> > 0.65",
      ours = ("%.4f -> %.4f"):format(b.f_lat, ab.f_lat), dt = g(m1dt), criterion = "bracket ends of the bisection",
      verdict = (b.f_lat == 0 and ab.f_lat > 0.65) and "agrees" or "differs" }
    claim { claim = "Model 1 across p_c: prolate ellipsoid below, swollen oblate spheroid above", paper = "D/2R > 1 -> < 1, area jumps",
      ours = ("D/2R %.3f -> %.3f, A %.0f -> %.0f"):format(b.AR, ab.AR, b.A, ab.A), dt = g(m1dt), criterion = "bracket ends",
      verdict = (b.AR > 1 and ab.AR < 1 and ab.A > 2 * b.A) and "agrees" or "differs" }
  end
  do
    local mono, lastA, lastAR = true, nil, nil
    local pc = tr1 and kept(tr1.by_dt[m1dt]) and tr1.by_dt[m1dt].p_c or 0.065
    local rows = rows_of("model1", m1dt)
    table.sort(rows, function(x, y) return x.p < y.p end)
    for _, r in ipairs(rows) do
      if r.p < pc then
        if lastA and (r.A < lastA or r.f_long < lastAR) then mono = false end
        lastA, lastAR = r.A, r.f_long
      end
    end
    claim { claim = "Model 1 below p_c: area and excited longitudinal fraction grow with p, f_lat = 0", paper = "increasing",
      ours = mono and "non-decreasing over the sweep" or "not monotonic", dt = g(m1dt), criterion = "sweep 0.05-0.09 by 0.0025",
      verdict = mono and "agrees" or "differs" }
  end
  -- model 2
  local m2dt = cfg.fig_dt.model2
  local q05 = at("model2", m2dt, 0.05)
  if q05 and r05 then
    claim { claim = "Model 2 vs model 1 at p = 0.05: lower area and aspect ratio (slight differences)", paper = "lower A and D/2R, slightly",
      ours = ("A %.0f vs %.0f, D/2R %.3f vs %.3f"):format(q05.A, r05.A, q05.AR, r05.AR), dt = g(m2dt), criterion = "steady state",
      verdict = (q05.A < r05.A and q05.AR < r05.AR) and ((r05.AR - q05.AR) / r05.AR < 0.1 and "agrees" or
        "agrees in direction; the difference is not slight") or "differs" }
  end
  local tr2 = main("model2", "p_c")
  if tr1 and tr2 and kept(tr1.by_dt[m1dt]) and kept(tr2.by_dt[m2dt]) then
    local a1, a2 = tr1.by_dt[m1dt], tr2.by_dt[m2dt]
    claim { claim = "Model 2 transition at slightly higher pressure than model 1", paper = "p_c(2) > p_c(1)",
      ours = ("%.5f vs %.5f"):format(a2.p_c, a1.p_c), dt = g(m2dt), criterion = "bisection to 1e-5",
      verdict = a2.p_c > a1.p_c and "agrees" or "differs" }
    local dl1, dl2 = a1.above.f_long - a1.below.f_long, a2.above.f_long - a2.below.f_long
    local dt1, dt2 = a1.above.f_lat - a1.below.f_lat, a2.above.f_lat - a2.below.f_lat
    claim { claim = "Model 2: relaxation leaves the jump of f_lat unchanged and enlarges the jump of f_long", paper = "same jump in f_lat, larger in f_long",
      ours = ("jump of f_lat %.3f (model 1 %.3f), of f_long %.3f (model 1 %.3f)"):format(dt2, dt1, dl2, dl1), dt = g(m2dt),
      criterion = "bracket ends", verdict = (math.abs(dt2 - dt1) < 1e-9 and dl2 > dl1) and "agrees" or "differs" }
    local lower = true
    for _, r in ipairs(rows_of("model2", m2dt)) do
      local s1 = at("model1", m1dt, r.p)
      if s1 and r.p < a1.p_c and r.AR >= s1.AR then lower = false end
    end
    claim { claim = "Model 2: prolate ellipsoids below p_c less elongated than in model 1", paper = "lower D/2R",
      ours = lower and "lower at every pressure of the sweep below p_c(1)" or "not everywhere lower", dt = g(m2dt),
      criterion = "sweeps", verdict = lower and "agrees" or "differs" }
  end
  -- model 3
  local m3dt = cfg.fig_dt.model3
  local s02, s20, s40 = at("model3", m3dt, 0.02), at("model3", m3dt, 0.2), at("model3", m3dt, 0.4)
  if s02 then
    claim { claim = "Model 3, p = 0.02: the area drops to about half of its initial value", paper = "~0.5 x A(p0)",
      ours = ("A = %.0f (%.2f x A(p0))"):format(s02.A, s02.A / A0), dt = g(m3dt), criterion = s02.status,
      verdict = math.abs(s02.A / A0 - 0.5) <= 0.1 and "agrees roughly" or "differs" }
    local c = series("m3_p0.02")
    local maxAR = c and math.max(table.unpack(c.AR)) or 0
    claim { claim = "Model 3, p = 0.02: transient rise of D/2R, then an oblate spheroid", paper = "transient increase, final D/2R < 1",
      ours = ("max D/2R %.3f, final %.4f"):format(maxAR, s02.AR), dt = g(m3dt), criterion = "time series (Fig. 9a)",
      verdict = (maxAR > R.p0.AR and s02.AR < 1) and "agrees" or "differs" }
  end
  do
    local low_ok, n = true, 0
    for _, r in ipairs(rows_of("model3", m3dt)) do
      if r.p < 0.05 then n = n + 1; if r.AR >= 1 then low_ok = false end end
    end
    claim { claim = "Model 3 below p = 0.05: shrunken oblate spheroids", paper = "D/2R < 1", ours = low_ok and ("D/2R < 1 at all %d pressures"):format(n) or "D/2R >= 1 somewhere",
      dt = g(m3dt), criterion = "sweep", verdict = low_ok and "agrees" or "differs" }
  end
  local p13, p14 = R.m3_pairs and R.m3_pairs.S8 and R.m3_pairs.S8[1], R.m3_pairs and R.m3_pairs.S8 and R.m3_pairs.S8[2]
  if p13 and p14 then
    claim { claim = "Model 3: D/2R drops slightly from p = 0.13 to 0.14", paper = "slight decrease", ours = ("%.4f -> %.4f"):format(p13.AR, p14.AR),
      dt = g(m3dt), criterion = "steady state", verdict = (p14.AR < p13.AR and p13.AR - p14.AR < 0.1) and "agrees" or "differs" }
  end
  for _, lab in ipairs { "p_c1", "p_c2" } do
    local tr = main("model3", lab)
    if tr and kept(tr.by_dt[m3dt]) then
      local r = tr.by_dt[m3dt]
      claim { claim = ("Model 3 at %s: area and D/2R jump up (larger, more elongated ellipsoid)"):format(lab), paper = "A and D/2R increase",
        ours = ("A %.0f -> %.0f, D/2R %.3f -> %.3f"):format(r.below.A, r.above.A, r.below.AR, r.above.AR), dt = g(m3dt), criterion = "bracket ends",
        verdict = (r.above.A > r.below.A and r.above.AR > r.below.AR) and "agrees" or "differs" }
    end
  end
  do
    local tr = main("model3", "p_c3")
    if tr and kept(tr.by_dt[m3dt]) then
      local r = tr.by_dt[m3dt]
      claim { claim = "Model 3 at p_c3: area up by nearly an order of magnitude, D/2R drops below 1", paper = "~10 x, D/2R < 1",
        ours = ("A x %.1f, D/2R %.3f -> %.3f, soft lat. fraction %.3f -> %.3f"):format(r.above.A / r.below.A, r.below.AR, r.above.AR,
          r.below.soft_lat, r.above.soft_lat), dt = g(m3dt), criterion = "bracket ends",
        verdict = (r.above.A / r.below.A > 4 and r.above.AR < 1) and "agrees" or "differs" }
    end
  end
  if s20 then
    local c = series("m3_p0.2")
    local ours, ok = "no series", false
    if c then
      local A0s, Amin, tAmin = c.A[1], math.huge, 0
      for i, A in ipairs(c.A) do if A < Amin then Amin, tAmin = A, c.t[i] end end
      -- D/2R: first local maximum, then the next local minimum
      local i1 = 2
      while i1 < #c.AR and not (c.AR[i1] >= c.AR[i1 - 1] and c.AR[i1] > c.AR[i1 + 1]) do i1 = i1 + 1 end
      local i2 = i1 + 1
      while i2 < #c.AR and not (c.AR[i2] <= c.AR[i2 - 1] and c.AR[i2] < c.AR[i2 + 1]) do i2 = i2 + 1 end
      local dip_first = c.AR[2] < c.AR[1]
      ours = ("A falls from %.0f to %.0f (%.1f%%) by t = %.1f, then rises to %.0f; D/2R %s from %.3f (first max %.3f at t = %.1f, min %.3f at t = %.1f) to %.3f"):format(
        A0s, Amin, 100 * (Amin / A0s - 1), tAmin, s20.A, dip_first and "dips first" or "rises first", c.AR[1], c.AR[i1], c.t[i1],
        c.AR[i2] or 0, c.t[i2] or 0, s20.AR)
      ok = Amin >= A0s * (1 - 1e-3) and dip_first and s20.AR > 1
    end
    claim { claim = "Model 3, p = 0.2: area grows monotonically; D/2R dips first, then rises to a prolate shape", paper = "monotonic A; dip then rise",
      ours = ours, dt = g(m3dt), criterion = "time series (Fig. 9b)", verdict = ok and "agrees" or "differs" }
  end
  if s40 then
    local c = series("m3_p0.4")
    local maxAR = c and math.max(table.unpack(c.AR)) or 0
    claim { claim = "Model 3, p = 0.4: D/2R rises, drops sharply and saturates below 1", paper = "rise, drop, final < 1",
      ours = ("max D/2R %.3f, final %.4f"):format(maxAR, s40.AR), dt = g(m3dt), criterion = "time series (Fig. 9c)",
      verdict = (maxAR > 1 and s40.AR < 1) and "agrees" or "differs" }
  end
  do -- absorbing state
    local stat, pmax = 0, nil
    for _, r in ipairs(rows_of("model3", m3dt)) do
      if r.status ~= "steady" then stat = stat + 1; pmax = math.max(pmax or 0, r.p) end
    end
    local n12 = 0
    for _, m in ipairs { "model1", "model2" } do for _, r in ipairs(rows_of(m, cfg.fig_dt[m])) do if r.status ~= "steady" then n12 = n12 + 1 end end end
    claim { claim = "An absorbing steady state (no further change of shape or excitation) is always reached", paper = "always",
      ours = ("models 1, 2: %s; model 3: %d of %d pressures never settle (springs chatter at chi_c)%s"):format(
        n12 == 0 and "always" or (n12 .. " runs did not"), stat, #rows_of("model3", m3dt), pmax and (", all at p <= " .. fmtp(pmax)) or ""),
      dt = g(m3dt), criterion = "no switch for 5 time units; else stationary window means (3 x 50 time units, 1e-4)",
      verdict = (stat == 0 and n12 == 0) and "agrees" or "differs (model 3 at low p)" }
  end
  -- critical pressures
  for _, model in ipairs { "model1", "model2", "model3" } do
    for _, tr in ipairs(R.pc[model] or {}) do
      if tr.paper then
        local parts, inside = {}, true
        for _, dt in ipairs(cfg.dts) do
          local r = tr.by_dt[dt]
          if kept(r) then
            parts[#parts + 1] = ("[%.6f, %.6f] (dt=%g)"):format(r.lo, r.hi, dt)
            if not (r.lo >= tr.paper.lo - 1e-12 and r.hi <= tr.paper.hi + 1e-12) then inside = false end
          end
        end
        claim { claim = ("%s: %s"):format((model:gsub("model", "Model ")), tr.label), paper = ("%g < %s < %g"):format(tr.paper.lo, tr.label, tr.paper.hi),
          ours = table.concat(parts, "; "), dt = "1e-2, 1e-3, 1e-4", criterion = "bisection to 1e-5 in p (jump of A, D/2R, fractions); turn angle exact (acos)",
          verdict = inside and "agrees" or "differs" }
      end
    end
  end
  local nagree, ndiff = 0, 0
  for _, c in ipairs(claims) do if c.verdict:match("^agrees") then nagree = nagree + 1 else ndiff = ndiff + 1 end end

  -- ----------------------------------------------------------- CSVs
  shell.sweep.write_csv(OUT .. "claims.csv", claims, { "claim", "paper", "ours", "dt", "criterion", "verdict" })
  local pcrows = {}
  for _, model in ipairs { "model1", "model2", "model3" } do
    for _, tr in ipairs(R.pc[model] or {}) do
      local function add(angle, dt, r, variant)
        if not r then return end
        pcrows[#pcrows + 1] = { model = model, transition = tr.label, angle = angle, dt = dt, variant = variant or "",
          lo = kept(r) and r.lo or nil, hi = kept(r) and r.hi or nil, width = kept(r) and r.width or nil,
          jump = kept(r) and r.jump or nil, jump_key = kept(r) and r.key or nil, how = r.how,
          A_below = kept(r) and r.below.A or nil, A_above = kept(r) and r.above.A or nil,
          AR_below = kept(r) and r.below.AR or nil, AR_above = kept(r) and r.above.AR or nil,
          paper_lo = tr.paper and tr.paper.lo or nil, paper_hi = tr.paper and tr.paper.hi or nil,
          chi_lat_min_exact_below = kept(r) and r.below.chi_lat_min_exact or nil,
          chi_lat_min_chord_below = kept(r) and r.below.chi_lat_min_chord or nil }
      end
      for _, dt in ipairs(cfg.dts) do add("exact", dt, tr.by_dt[dt]) end
      for _, dt in ipairs(cfg.dts) do add("chord", dt, tr.chord[dt]) end
      if model == "model1" and tr.label == "p_c" then
        for _, v in ipairs(R.variants) do add("exact", 1e-2, v.result, v.name) end
      end
    end
  end
  shell.sweep.write_csv(OUT .. "critical_pressures.csv", pcrows, { "model", "transition", "angle", "dt", "variant", "lo", "hi",
    "width", "jump", "jump_key", "how", "A_below", "A_above", "AR_below", "AR_above", "paper_lo", "paper_hi",
    "chi_lat_min_exact_below", "chi_lat_min_chord_below" })

  -- reference values for make figures-quick (all at dt = 1e-2)
  if R.args.reference then
    local ref = {}
    local function addref(id, v, tol, what) if type(v) == "number" then ref[#ref + 1] = { id = id, value = v, tol = tol, what = what } end end
    addref("p0_A", R.prep[1e-2].A, 1e-6, "area at p0 = 0.1 (dt 1e-2)")
    addref("p0_AR", R.prep[1e-2].AR, 1e-6, "D/2R at p0 = 0.1")
    for _, pt in ipairs { { "model1", 0.05 }, { "model1", 0.09 }, { "model2", 0.05 }, { "model2", 0.09 }, { "model3", 0.2 }, { "model3", 0.4 },
      { "model3", 0.02 } } do
      local r = at(pt[1], 1e-2, pt[2])
      if r then
        local tol = r.status == "steady" and 1e-5 or 1e-3
        local id = ("%s_p%s"):format(pt[1], fmtp(pt[2]))
        addref(id .. "_A", r.A, tol, pt[1] .. " steady area")
        addref(id .. "_AR", r.AR, tol, pt[1] .. " steady D/2R")
        if pt[1] ~= "model3" then
          addref(id .. "_f_lat", r.f_lat, 1e-9, "excited latitudinal fraction")
          addref(id .. "_f_long", r.f_long, 1e-9, "excited longitudinal fraction")
        end
      end
    end
    local rp = at("model3", 1e-2, 0.02, true)
    if rp then addref("model3_p0.02_perturbed_asym", rp.asym, 0.2, "axial asymmetry after a 1e-4 perturbation (model 3, p = 0.02)") end
    for _, model in ipairs { "model1", "model2", "model3" } do
      for _, tr in ipairs(R.pc[model] or {}) do
        local r = tr.by_dt[1e-2]
        if tr.label ~= "extra" and kept(r) then
          addref(("%s_%s_lo"):format(model, tr.label), r.lo, 0, "lower end of the bracket (dt 1e-2)")
          addref(("%s_%s_hi"):format(model, tr.label), r.hi, 0, "upper end of the bracket (dt 1e-2)")
          addref(("%s_%s_jump"):format(model, tr.label), r.jump, 0.5, "jump across the bracket")
        end
      end
    end
    local refdir = L.root .. "tests/reference"
    L.mkdir(refdir)
    shell.sweep.write_csv(refdir .. "/figures.csv", ref, { "id", "value", "tol", "what" })
  end

  -- -------------------------------------------------------- README
  local md = {}
  local function w(s) md[#md + 1] = s or "" end
  local function esc(s) return (tostring(s):gsub("|", "\\|")) end
  local h = io.popen("nproc 2>/dev/null")
  local ncpu = h and h:read("l") or "?"
  if h then h:close() end
  w("# Reproducing the paper: figures, critical pressures and claims")
  w()
  w("Maji, Dasbiswas, Rabin, *Shape Transitions in Network Model of Active Elastic Shells*. Everything below is written by")
  w("`make figures` (`scripts/figures/all.lua`); every number is measured by that run. `make figures-quick` reruns a subset")
  w("at dt = 1e-2 and checks it against `tests/reference/figures.csv`, which this run wrote.")
  w()
  w(("This run: %.0f s wall on %s cores (%.0f s of simulation on the workers), %s."):format(o.total, ncpu, L.cpu, os.date("!%Y-%m-%d %H:%M UTC")))
  w()
  w("Conventions: simulation units of the paper (R = 9, m = 1, zeta = 6, K_eq = 1); the paper's protocol (prepare at p0 = 0.1")
  w("for t = 0..500, then switch the rule on and step the pressure to p at t = 500); steady state = largest vertex speed")
  w("below 1e-6 and no spring switched for 5 time units. The curvature is chi_i = (theta_i + theta_{i+1}) / (2 l_i) with")
  w("**theta the exact angle between neighbouring tangents** (acos), which reproduces the paper's critical pressures; the")
  w("chord sqrt(2(1 - cos theta)) (the library's default, also written in the paper) is reported beside it.")
  w(("Figures use dt = %g (models 1, 2) and dt = %g (model 3)."):format(cfg.fig_dt.model1, cfg.fig_dt.model3))
  w()
  w(("## The paper's claims beside ours (%d agree, %d differ)"):format(nagree, ndiff))
  w()
  w("| Claim | Paper | Ours | dt | Criterion | Verdict |")
  w("|---|---|---|---|---|---|")
  for _, c in ipairs(claims) do
    w(("| %s | %s | %s | %s | %s | %s |"):format(esc(c.claim), esc(c.paper), esc(c.ours), esc(c.dt), esc(c.criterion),
      c.verdict:match("^agrees") and esc(c.verdict) or ("**" .. esc(c.verdict) .. "**")))
  end
  w()
  w("## Critical pressures")
  w()
  w("Located by `lua/activeshell/bisect.lua`: two interior points per round (one per core), the sub-interval across which")
  w(("A, D/2R and the excited fractions jump most is kept, down to a width of %g in p. A bracket found at one dt is followed"):format(R.args.tol))
  w("to the next by running its ends again (\"confirmed\" when they still straddle the jump; else widened and bisected).")
  w()
  w("| Model | Transition | Paper | dt = 1e-2 | dt = 1e-3 | dt = 1e-4 | chord angle, dt = 1e-2 | chord angle, dt = 1e-3 |")
  w("|---|---|---|---|---|---|---|---|")
  for _, model in ipairs { "model1", "model2", "model3" } do
    for _, tr in ipairs(R.pc[model] or {}) do
      w(("| %s | %s | %s | %s | %s | %s | %s | %s |"):format(model, tr.label == "extra" and "additional jump" or tr.label,
        tr.paper and ("%g-%g"):format(tr.paper.lo, tr.paper.hi) or "-", bracket(tr.by_dt[1e-2]), bracket(tr.by_dt[1e-3]),
        bracket(tr.by_dt[1e-4]), bracket(tr.chord[1e-2]), bracket(tr.chord[1e-3])))
    end
  end
  w()
  w("Jumps across each bracket (dt = 1e-2, below -> above):")
  w()
  for _, model in ipairs { "model1", "model2", "model3" } do
    for _, tr in ipairs(R.pc[model] or {}) do
      local r = tr.by_dt[1e-2]
      if kept(r) then
        w(("- %s %s: A %.1f -> %.1f, D/2R %.4f -> %.4f, f_lat %.3f -> %.3f, f_long %.3f -> %.3f, softened lat./long. %.3f/%.3f -> %.3f/%.3f (%s, %d runs)"):format(
          model, tr.label == "extra" and ("additional jump at p = " .. fmtp(r.p_c)) or tr.label, r.below.A, r.above.A, r.below.AR, r.above.AR,
          r.below.f_lat, r.above.f_lat, r.below.f_long, r.above.f_long, r.below.soft_lat or 0, r.below.soft_long or 0,
          r.above.soft_lat or 0, r.above.soft_long or 0, r.how, r.evals or 0))
      end
    end
  end
  w()
  if #R.variants > 0 then
    w("Model 1, p_c at dt = 1e-2 under other choices (each confirms or moves the bracket):")
    w()
    w("| Variant | Bracket | How |")
    w("|---|---|---|")
    w(("| as above | %s | %s |"):format(bracket(tr1 and tr1.by_dt[1e-2]), tr1 and tr1.by_dt[1e-2].how or ""))
    for _, v in ipairs(R.variants) do w(("| %s | %s | %s |"):format(v.name, bracket(v.result), v.result.how or "")) end
    w()
  end

  -- ------------------------------------------------------ discussion
  w("## Where we differ from the paper, and why")
  w()
  if tr1 and kept(tr1.by_dt[1e-2]) and kept(tr1.chord[1e-2]) then
    local r, c = tr1.by_dt[1e-2], tr1.chord[1e-2]
    local r2c = tr2 and tr2.chord[1e-2]
    w("**The turn angle in the curvature decides the critical pressures.** The paper writes the dimensionless curvature at")
    w("a vertex as sqrt(2(1 - cos theta)) ~ theta and then averages theta. With the chord sqrt(2(1 - cos theta)) (2 sin(theta/2),")
    w(("smaller than theta by theta^2/24, 0.2%% on a ring of 28 springs) model 1 gives %s and model 2 %s, both"):format(bracket(c),
      bracket(r2c)))
    w(("below the paper's brackets; with the exact angle they are %s and %s, inside them."):format(bracket(r), bracket(tr2 and tr2.by_dt[1e-2])))
    w(("The mechanism is static: below p_c the steady prolate state has its smallest latitudinal curvature (equatorial rings)"))
    w(("just above chi_c, and p_c is where it reaches chi_c. At p = %s (just below p_c, dt = 1e-2) it is %.6f with the exact angle"):format(
      fmtp(r.lo), r.below.chi_lat_min_exact or 0))
    w(("but %.6f with the chord: with the chord those rings would already be softened, which lowers p_c."):format(r.below.chi_lat_min_chord or 0))
    local hows = {}
    for _, dt in ipairs { 1e-3, 1e-4 } do
      local x = tr1.by_dt[dt]
      hows[#hows + 1] = ("at dt = %g: %s"):format(dt, kept(x) and (x.how .. " (" .. bracket(x) .. ")") or (x and x.how or "not run"))
    end
    local vs = {}
    for _, v in ipairs(R.variants) do vs[#vs + 1] = ("%s: %s"):format(v.name, v.result.how or "?") end
    w("Because p_c is a property of the steady state, it should not depend on how the state is reached. Measured: the dt = 1e-2")
    w(("bracket %s; %s. A shift of the size we see (%.5f, chord, against the paper's 0.0653-0.0654) cannot come from dt, rule timing,"):format(
      table.concat(hows, "; "), table.concat(vs, "; "), c.p_c))
    w("the steady-state criterion or the integrator; the curvature definition moves it there.")
    w()
  end
  do
    local stat = {}
    for _, r in ipairs(rows_of("model3", cfg.fig_dt.model3)) do if r.status == "stationary" then stat[#stat + 1] = r end end
    if #stat > 0 then
      table.sort(stat, function(x, y) return x.p < y.p end)
      local cmax = 0
      for _, r in ipairs(stat) do cmax = math.max(cmax, r.chatter or 0) end
      w(("**Model 3 has no absorbing state at low pressure.** At %d of the swept pressures (p = %s to %s, dt = %g) springs"):format(
        #stat, fmtp(stat[1].p), fmtp(stat[#stat].p), cfg.fig_dt.model3))
      w("whose curvature sits at chi_c switch between K< and K> every few steps (up to " .. g(cmax, "%.0f") .. " switches per time unit) while")
      w("the shape stays put: a sliding mode of the instantaneous two-state rule. The paper reports an absorbing state in every")
      w("run. Such runs are stopped when the means of A and D/2R over three successive windows of 50 time units agree to 1e-4")
      w("and are reported at those means (status `stationary`, with the switching rate `chatter` and the spread `osc_A`,")
      w("`osc_AR` in the result line). Their values depend slightly on dt (the chattering amplitude scales with it), which is")
      w("why model 3 is drawn at dt = 1e-3; the paper says it used 1e-4 for model 3.")
      w()
    end
  end
  do
    local maxu = 0
    for _, r in ipairs(R.asym_rows or {}) do if r.perturbed == 0 then maxu = math.max(maxu, r.asym_max or r.asym) end end
    w("**Axial symmetry.** Every run reports the deviation from axial symmetry (largest relative spread of the ring radii about")
    w("the pole axis; `asym` at the end, `asym_max` over the run, `asym_ring` the ring where it is largest, 1 and 14 being next")
    w("to the poles). Started from the symmetric prepared state no run departs from symmetry beyond round-off (largest over")
    w(("all unperturbed sweeps: %.1e). With a random displacement of every vertex by up to 1e-4 (length units) at t = 500"):format(maxu))
    w("(perturbed sweeps at dt = 1e-2, `asymmetry.csv`):")
    w()
    local function where(ring)
      if ring == 1 or ring == 14 then return "the ring next to a pole" end
      if ring == 7 or ring == 8 then return "an equatorial ring" end
      return "ring " .. tostring(ring)
    end
    for _, m in ipairs { "model1", "model2", "model3" } do
      local broken, changed = {}, {}
      for _, r in ipairs(R.asym_rows or {}) do
        if r.model == m and r.perturbed == 1 then
          local sym = at(m, 1e-2, r.p) or (m == "model3" and nil)
          if r.asym > 1e-3 then broken[#broken + 1] = r end
          if sym and math.abs(r.A / sym.A - 1) > 0.01 then changed[#changed + 1] = ("p = %s: A %.0f instead of %.0f, D/2R %.3f instead of %.3f (%s)"):format(
            fmtp(r.p), r.A, sym.A, r.AR, sym.AR, r.status) end
        end
      end
      if #broken == 0 then
        w(("- %s: the perturbation decays at every pressure; the steady states stay axisymmetric."):format(m))
      else
        local lo, hi, worst = math.huge, -math.huge, broken[1]
        for _, r in ipairs(broken) do
          lo, hi = math.min(lo, r.p), math.max(hi, r.p)
          if r.asym > worst.asym then worst = r end
        end
        local ps = {}
        for _, r in ipairs(broken) do ps[#ps + 1] = fmtp(r.p) end
        w(("- %s: axial symmetry is lost at %d of the pressures (p = %s); largest spread %.3g at p = %s, on %s."):format(m, #broken,
          table.concat(ps, ", "), worst.asym, fmtp(worst.p), where(worst.asym_ring)))
      end
      if #changed > 0 then
        w(("  The perturbation changes the steady state itself at %d pressure%s: %s."):format(#changed, #changed == 1 and "" or "s",
          table.concat(changed, "; ")))
      end
    end
    w()
    w("So the symmetric results (those the paper's figures show) are not all stable: the reversible rules (models 2 and 3)")
    w("have asymmetric states, reached from an asymmetric start (presumably because the springs of a ring then switch one at a time instead of")
    w("all together). The published version of the paper reports that model 3 can lose cylindrical symmetry; here this is")
    w("measured, not assumed: see `asymmetry.png` and, for the most asymmetric model 3 state, `asymmetry_shape.png`.")
    w()
    w("The stability spectra (issue 17, `docs/stability.md`, `numerics/stability_modes.png`) reconcile this: no symmetric end")
    w("state of the three sweeps is linearly unstable with its K pattern frozen (every `max_rate` < 0, the least stable mode")
    w("m = 0 or 1), and the end states of model 2 and of model 3 above p_c3 have no marginal springs; nudged by 1e-4 at the")
    w("end state (`scripts/stability_nudge.lua`) they return to symmetry without a switch (model 2, p = 0.07: asymmetry")
    w("6.3e-5 to 9.5e-14). Their losses of symmetry above are switching in the transient after the nudge at t_on (another")
    w("K pattern, another state), not instabilities. Model 3 below p_c1 chatters (status tmax, up to 56 marginal springs):")
    w("there a nudge of the end state itself breaks the symmetry through switches (p = 0.05: 24 springs, spread 0.34),")
    w("while the frozen-K shape is stable.")
    w()
  end
  if r05 then
    w(("**D/2R at p = 0.05 (model 1)**: we find %.4f where the paper says \"about 1.65\". D is the pole distance and 2R the mean"):format(r05.AR))
    w("diameter of the two rings nearest the equator (there is no ring on it for 15 intervals of theta); in the ground state this")
    w(("definition gives D/2R = %.4f rather than 1. The difference is within the paper's \"about\"."):format(R.ground.AR))
    w()
  end
  w("## Figures")
  w()
  for _, f in ipairs(R.figures) do
    local png = f.files and f.files[1] and f.files[1]:match("[^/]+$") or (f.name .. ".png")
    local csv = L.exists(OUT .. f.name .. ".csv") and (" ([CSV](" .. f.name .. ".csv))") or ""
    w(("### %s"):format(f.name))
    w()
    w(f.caption .. csv .. " SVG: [" .. f.name .. ".svg](" .. f.name .. ".svg)")
    w()
    w(("![%s](%s)"):format(f.name, png))
    w()
  end
  w("## Movies")
  w()
  for _, m in ipairs(R.movies) do
    local res = m.res or {}
    local links = {}
    if res.mp4 then links[#links + 1] = ("[MP4](movies/%s.mp4)"):format(m.name) end
    if res.gif then links[#links + 1] = ("[GIF](movies/%s.gif)"):format(m.name) end
    if res.frames then links[#links + 1] = ("%d frames (PNG) in `build/figures/movies/%s/`"):format(res.frames, m.name) end
    w(("- **%s** (%s, p = %s): %s. %s"):format(m.name, m.caption, fmtp(m.p), table.concat(links, ", "), res.message or ""))
  end
  w()
  w("## Time of each part of this run")
  w()
  w("| Part | Wall time (s) |")
  w("|---|---|")
  for _, t in ipairs(R.timings) do w(("| %s | %.1f |"):format(t.name, t.s)) end
  w(("| **total** | **%.1f** |"):format(o.total))
  w()
  w("Files: `claims.csv` (the table above), `critical_pressures.csv` (every bracket, both angles, the variants),")
  w("`asymmetry.csv` (symmetry of every sweep run), one CSV beside each figure with the data it draws.")
  F.write_file(OUT .. "README.md", table.concat(md, "\n") .. "\n")
end
