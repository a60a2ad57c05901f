-- The paper's claims beside our values (figures/README.md, claims.csv).
-- Each claim quotes the paper's visible text, states its criterion (the
-- test below, printed beside it) and gets its verdict from that test:
-- agrees, partly (the test's weaker form holds) or differs. Loaded with
-- dofile by report.lua; returns function(R, h) -> list of claims, where h
-- holds report.lua's helpers (at, rows_of, main, kept, series, g, fmtp).
local shell = require "activeshell"
local plot = shell.plot

return function(R, h)
  local cfg, at, rows_of, main, kept, series, g, fmtp = R.cfg, h.at, h.rows_of, h.main, h.kept, h.series, h.g, h.fmtp
  local claims = {}
  local function claim(t)
    assert(t.verdict == "agrees" or t.verdict == "partly" or t.verdict == "differs", t.claim)
    claims[#claims + 1] = t
  end
  local function verdict(ok, part) return ok and "agrees" or (part and "partly" or "differs") end
  local A0 = R.p0.A
  -- the final spectra of a run, as numbers (the latitudinal columns are one shorter)
  local function spec(row)
    if not (row and row.final) then return nil end
    local c, out = plot.read_csv(row.final .. ".spec.csv").columns, {}
    for k, col in pairs(c) do
      out[k] = {}
      for _, v in ipairs(col) do
        v = tonumber(v)
        if not v then break end
        out[k][#out[k] + 1] = v
      end
    end
    return out
  end
  -- largest drop between successive samples of c[key] after t_from, relative
  -- the largest relative drop of c[key] between samples after t_from, and
  -- the time of the last drop (nil: none)
  local function max_drop(c, key, t_from)
    local d, last = 0, nil
    for i = 2, #c[key] do
      local drop = (c[key][i - 1] - c[key][i]) / math.abs(c[key][i - 1])
      if c.t[i] > t_from and drop > 0 then d, last = math.max(d, drop), c.t[i] end
    end
    return d, last
  end
  -- time after t_on at which A of run 2 first differs from run 1 by more than tol
  local function diverge(c1, c2, t_on, tol)
    local j = 1
    for i, t in ipairs(c1.t) do
      while j < #c2.t - 1 and c2.t[j + 1] < t do j = j + 1 end
      if t > c2.t[#c2.t] then return nil end
      if c2.t[j] <= t and t <= c2.t[j + 1] then
        local w = (t - c2.t[j]) / (c2.t[j + 1] - c2.t[j])
        local A2 = c2.A[j] + w * (c2.A[j + 1] - c2.A[j])
        if math.abs(A2 / c1.A[i] - 1) > tol then return t - t_on end
      end
    end
  end

  -- ---------------------------------------------------------- network
  do
    local n = R.ground
    local ok = n.nv == 394 and n.ns == 812 and n.quads == 364 and n.polar == 56 and n.tri == 1512
    claim { claim = "The network: 394 vertices, 812 springs, 364 quadrilaterals, 56 polar triangles, 1456 + 56 triangles",
      paper = "\"The 394 vertices ... 812 non-linear springs ... 364 quadrilaterals and 28+28=56 polar triangles\"; \"1456 non-polar triangles\"",
      ours = ("%d vertices, %d springs, %d quadrilaterals, %d polar triangles, %d triangles"):format(n.nv, n.ns, n.quads, n.polar, n.tri),
      dt = "-", criterion = "every count equal", verdict = verdict(ok) }
  end
  do
    local x = R.prep[1e-2].A / R.ground.A
    claim { claim = "p0 = 0.1 swells the ground state about four-fold in area", paper = "\"about a four-fold increase in the surface area\"",
      ours = ("A(p0) / A(ground) = %.2f / %.2f = %.3f"):format(R.prep[1e-2].A, R.ground.A, x), dt = "1e-2",
      criterion = "agrees: 3.5 <= ratio <= 4.5; partly: 3 <= ratio <= 5", verdict = verdict(x >= 3.5 and x <= 4.5, x >= 3 and x <= 5) }
  end
  claim { claim = "Shape at p0 = 0.1: oblate spheroid", paper = "\"The network takes an oblate spheroid shape in steady state with p_0 = 0.1\"",
    ours = ("D/2R = %.4f"):format(R.p0.AR), dt = "1e-2", criterion = "D/2R < 1 (D pole distance, 2R mean diameter of the two rings nearest the equator)",
    verdict = verdict(R.p0.AR < 1) }
  claim { claim = "chi_c = 0.05 lies slightly below the lowest latitudinal curvature at p0",
    paper = "\"chi_c=0.05, a value which lies slightly below the lower cutoff of the curvature spectrum of latitudinal springs\"",
    ours = ("lowest lat. curvature %.5f (chord angle: %.5f)"):format(R.p0.lat_min, R.p0.lat_min_chord), dt = "1e-2",
    criterion = "agrees: 0.05 < min < 0.06 (\"slightly\": within 20%); partly: min > 0.05",
    verdict = verdict(R.p0.lat_min > 0.05 and R.p0.lat_min < 0.06, R.p0.lat_min > 0.05) }
  do
    local l = R.p0.long
    local ok = l[1] < l[2] and l[15] < l[14] and l[8] < l[7] and l[8] < l[9]
    local sym = 0
    for i = 1, 7 do sym = math.max(sym, math.abs(l[i] - l[16 - i]) / l[i]) end
    claim { claim = "Longitudinal spectrum at p0: minima at the poles, local minimum at the equator, north-south symmetric",
      paper = "\"two symmetric minima at the poles and a local minimum at the equator\"",
      ours = ("chi_1 = %.4f, chi_8 = %.4f, chi_15 = %.4f, max %.4f; north-south asymmetry %.1e"):format(l[1], l[8], l[15],
        math.max(table.unpack(l)), sym), dt = "1e-2", criterion = "chi_1 < chi_2, chi_15 < chi_14, chi_8 < chi_7, chi_9; |chi_i - chi_{16-i}| / chi_i < 1e-6",
      verdict = verdict(ok and sym < 1e-6) }
  end

  -- ---------------------------------------------------------- model 1
  local m1dt = cfg.fig_dt.model1
  local r05, r09 = at("model1", m1dt, 0.05), at("model1", m1dt, 0.09)
  if r05 then
    local e = math.abs(r05.AR / 1.65 - 1)
    claim { claim = "Model 1, p = 0.05: D/2R saturates at about 1.65 (prolate)", paper = "\"saturates at a value of about 1.65\"", ours = g(r05.AR, "%.4f"),
      dt = g(m1dt), criterion = "agrees: within 2% of 1.65; partly: within 5%", verdict = verdict(e < 0.02, e < 0.05) }
    local c = series("m1_p0.05")
    if c then
      local d = max_drop(c, "AR", 500)
      claim { claim = "Model 1, p = 0.05: D/2R increases monotonically with time", paper = "\"the aspect ratio increases monotonically with time and saturates\"",
        ours = ("largest drop between samples %.2e (relative), D/2R %.4f -> %.4f"):format(d, c.AR[1], c.AR[#c.AR]), dt = g(m1dt),
        criterion = "agrees: no drop > 1e-4 after t_on; partly: final > initial and no drop > 1%",
        verdict = verdict(d <= 1e-4, d <= 0.01 and c.AR[#c.AR] > c.AR[1]) }
    end
    local x = r05.A / A0
    claim { claim = "Model 1, p = 0.05: only a minor increase of the area", paper = "\"only a minor increase of the area is observed\"",
      ours = ("A = %.1f (%.2f x A(p0))"):format(r05.A, x), dt = g(m1dt),
      criterion = "agrees: 1 < A/A(p0) < 2 (minor beside the x10 at p = 0.09); partly: < 3", verdict = verdict(x > 1 and x < 2, x > 1 and x < 3) }
  end
  if r09 then
    local x = r09.A / A0
    claim { claim = "Model 1, p = 0.09: area nearly an order of magnitude above the initial one", paper = "\"nearly an order of magnitude higher than the initial area\"",
      ours = ("A = %.0f (%.1f x A(p0))"):format(r09.A, x), dt = g(m1dt), criterion = "agrees: 7 <= A/A(p0) <= 13; partly: 4 <= ratio <= 20",
      verdict = verdict(x >= 7 and x <= 13, x >= 4 and x <= 20) }
    local c = series("m1_p0.09")
    local maxAR = c and math.max(table.unpack(c.AR)) or 0
    claim { claim = "Model 1, p = 0.09: D/2R first rises (transient prolate), then ends below 1", paper = "\"first increases with time and then drops sharply ... saturates at a value below unity\"",
      ours = ("max D/2R %.3f (from %.3f), final %.4f"):format(maxAR, R.p0.AR, r09.AR), dt = g(m1dt),
      criterion = "max D/2R > D/2R(p0) + 0.05 and final < 1", verdict = verdict(maxAR > R.p0.AR + 0.05 and r09.AR < 1) }
  end
  local tr1 = main("model1", "p_c")
  if tr1 and kept(tr1.by_dt[m1dt]) then
    local b, ab = tr1.by_dt[m1dt].below, tr1.by_dt[m1dt].above
    claim { claim = "Model 1 across p_c: f_long from about 0.87 to 1", paper = "\"f_ex increases from about 0.87 to unity\"",
      ours = ("%.4f -> %.4f"):format(b.f_long, ab.f_long), dt = g(m1dt), criterion = "|f_long(below) - 0.87| < 0.01 and f_long(above) = 1 (bracket ends)",
      verdict = verdict(math.abs(b.f_long - 0.87) < 0.01 and ab.f_long == 1) }
    claim { claim = "Model 1 across p_c: no latitudinal spring excited below, more than 65% above", paper = "\"only longitudinal springs are excited\" -> \"more than 65% of the latitudinal springs\"",
      ours = ("%.4f -> %.4f"):format(b.f_lat, ab.f_lat), dt = g(m1dt), criterion = "f_lat(below) = 0 and f_lat(above) > 0.65 (bracket ends)",
      verdict = verdict(b.f_lat == 0 and ab.f_lat > 0.65) }
    claim { claim = "Model 1 across p_c: prolate ellipsoid below, swollen oblate spheroid above", paper = "\"A discontinuous transition from prolate ellipsoidal to spheroidal shape accompanied by a jump of the total area\"",
      ours = ("D/2R %.3f -> %.3f, A %.0f -> %.0f"):format(b.AR, ab.AR, b.A, ab.A), dt = g(m1dt), criterion = "D/2R > 1 below, < 1 above, A(above) > 2 A(below)",
      verdict = verdict(b.AR > 1 and ab.AR < 1 and ab.A > 2 * b.A) }
  end
  do
    local pc = tr1 and kept(tr1.by_dt[m1dt]) and tr1.by_dt[m1dt].p_c or 0.065
    local rows = {}
    for _, r in ipairs(rows_of("model1", m1dt)) do if r.p < pc then rows[#rows + 1] = r end end
    table.sort(rows, function(x, y) return x.p < y.p end)
    local incA, nondecF, flat0 = true, true, true
    for i, r in ipairs(rows) do
      if i > 1 and r.A <= rows[i - 1].A then incA = false end
      if i > 1 and r.f_long < rows[i - 1].f_long then nondecF = false end
      if r.f_lat ~= 0 then flat0 = false end
    end
    if #rows >= 2 then
      local f1, f2 = rows[1].f_long, rows[#rows].f_long
      claim { claim = "Model 1 below p_c: the area grows with p, f_lat = 0", paper = "\"increasing the pressure increases ... the surface area\" (\"the latitudinal springs are not activated\")",
        ours = ("A %.0f -> %.0f over p = %s-%s (%d pressures), f_lat = 0: %s"):format(rows[1].A, rows[#rows].A, fmtp(rows[1].p), fmtp(rows[#rows].p), #rows, tostring(flat0)),
        dt = g(m1dt), criterion = "A strictly increasing over the sweep below p_c and f_lat = 0", verdict = verdict(incA and flat0) }
      -- the figures' range (0.05 up) against the whole of p < p_c: the
      -- fraction may be saturated in the first and still grow in the second
      local all = {}
      for _, r in ipairs(rows_of("model1_low", m1dt)) do all[#all + 1] = r end
      for _, r in ipairs(rows) do all[#all + 1] = r end
      table.sort(all, function(x, y) return x.p < y.p end)
      local nondec, sat = true, nil
      for i, r in ipairs(all) do
        if i > 1 and r.f_long < all[i - 1].f_long then nondec = false end
        if not sat and r.f_long == all[#all].f_long then sat = r.p end
      end
      local a1, a2 = all[1].f_long, all[#all].f_long
      claim { claim = "Model 1 below p_c: the excited longitudinal fraction grows with p", paper = "\"increasing the pressure increases both the fraction of activated longitudinal springs ...\"",
        ours = ("f_long %.4f -> %.4f over p = %s-%s (%d pressures), at %.4f from p = %s on; over the figures' p = %s-%s: %.4f -> %.4f"):format(
          a1, a2, fmtp(all[1].p), fmtp(all[#all].p), #all, a2, fmtp(sat), fmtp(rows[1].p), fmtp(rows[#rows].p), f1, f2),
        dt = g(m1dt), criterion = "agrees: over p < p_c never decreasing and f_long(last) > f_long(first); partly: so only over the figures' 0.05 <= p < p_c; differs: constant or decreasing over both",
        verdict = verdict(nondec and a2 > a1, nondecF and f2 > f1) }
    end
  end
  if tr1 and kept(tr1.by_dt[m1dt]) then
    local sb, sa, fa, fb = series("m1_below"), series("m1_above"), series("m1_p0.05"), series("m1_p0.09")
    if sb and sa and fa and fb then
      local tn, tf = diverge(sb, sa, 500, 0.01), diverge(fa, fb, 500, 0.01)
      claim { claim = "Model 1 (Fig. 5 vs Fig. 3): histories on both sides of p_c coincide at first and diverge late; away from p_c much sooner",
        paper = "\"the initial increase of the volume and the aspect ratio is identical\" ... \"the time at which the dynamical histories diverge from each other is much shorter\"",
        ours = ("A differs by 1%% after %s (p = %s vs %s) and after %s (p = 0.05 vs 0.09)"):format(tn and g(tn, "%.1f") or "never", fmtp(R.pairs.m1_lo),
          fmtp(R.pairs.m1_hi), tf and g(tf, "%.1f") or "never"), dt = g(m1dt),
        criterion = "agrees: divergence time near p_c >= 3 x that away from it; partly: longer", verdict = verdict(tn and tf and tn >= 3 * tf, tn and tf and tn > tf) }
      local dA, lastA = max_drop(sb, "A", 500)
      local dR, lastR = max_drop(sb, "AR", 500)
      -- where the drops are: the step from p0 down to p deflates the shell
      -- before the softened springs swell it
      local function until_(last) return last and (", all by t = %s"):format(g(last, "%.1f")) or "" end
      claim { claim = "Model 1 just below p_c: A and D/2R increase monotonically with time", paper = "\"Below the transition, at p=0.0653, both the area and the aspect ratio increase monotonically with time\"",
        ours = ("largest drop between samples: A %.2e%s, D/2R %.2e%s (p = %s; the pressure steps down from p0 = 0.1 at t_on = 500)"):format(
          dA, until_(lastA), dR, until_(lastR), fmtp(R.pairs.m1_lo)), dt = g(m1dt),
        criterion = "agrees: no drop > 1e-4 after t_on; partly: none > 1%", verdict = verdict(dA <= 1e-4 and dR <= 1e-4, dA <= 0.01 and dR <= 0.01) }
    end
  end
  -- additional discontinuities of models 1 and 2 (the paper shows one in 0.05-0.09)
  for _, model in ipairs { "model1", "model2" } do
    local extra = {}
    for _, tr in ipairs(R.pc[model] or {}) do
      local r = tr.by_dt[cfg.fig_dt[model]]
      if tr.label == "extra" and kept(r) then extra[#extra + 1] = r end
    end
    local parts = {}
    for _, r in ipairs(extra) do
      parts[#parts + 1] = ("%.6f < p < %.6f: f_lat %.3f -> %.3f, A %+.1f%%, D/2R %.4f -> %.4f"):format(r.lo, r.hi, r.below.f_lat, r.above.f_lat,
        100 * (r.above.A / r.below.A - 1), r.below.AR, r.above.AR)
    end
    claim { claim = ("%s: one discontinuity in 0.05 <= p <= 0.09"):format((model:gsub("model", "Model "))),
      paper = "\"A discontinuous transition ... is observed at p=p_c\" (one dashed line in Fig. 4 / S5)",
      ours = #extra == 0 and "none besides p_c" or ("a second one at " .. table.concat(parts, "; ")), dt = g(cfg.fig_dt[model]),
      criterion = "no discontinuity besides p_c located by bisection (jump > 0.08 in ln A, D/2R or a fraction between sweep neighbours)",
      verdict = verdict(#extra == 0) }
  end

  -- ---------------------------------------------------------- model 2
  local m2dt = cfg.fig_dt.model2
  local q05 = at("model2", m2dt, 0.05)
  if q05 and r05 then
    local dA, dR = 1 - q05.A / r05.A, 1 - q05.AR / r05.AR
    claim { claim = "Model 2 vs model 1 at p = 0.05: lower area and aspect ratio (slight differences)", paper = "\"Slight differences ... at lower pressure, p = 0.05: ... lower area and aspect ratio compared to model 1\" (SI)",
      ours = ("A %.0f vs %.0f (-%.0f%%), D/2R %.3f vs %.3f (-%.0f%%)"):format(q05.A, r05.A, 100 * dA, q05.AR, r05.AR, 100 * dR), dt = g(m2dt),
      criterion = "agrees: both lower by less than 10%; partly: both lower", verdict = verdict(dA > 0 and dR > 0 and dA < 0.1 and dR < 0.1, dA > 0 and dR > 0) }
  end
  local tr2 = main("model2", "p_c")
  if tr1 and tr2 and kept(tr1.by_dt[m1dt]) and kept(tr2.by_dt[m2dt]) then
    local a1, a2 = tr1.by_dt[m1dt], tr2.by_dt[m2dt]
    claim { claim = "Model 2 transition at a slightly higher pressure than model 1", paper = "\"the transition is shifted to slightly higher pressures\" (SI)",
      ours = ("%.5f vs %.5f (+%.1f%%)"):format(a2.p_c, a1.p_c, 100 * (a2.p_c / a1.p_c - 1)), dt = g(m2dt),
      criterion = "agrees: p_c(1) < p_c(2) < 1.15 p_c(1) (slightly); partly: p_c(2) > p_c(1)", verdict = verdict(a2.p_c > a1.p_c and a2.p_c < 1.15 * a1.p_c, a2.p_c > a1.p_c) }
    local dl1, dl2 = a1.above.f_long - a1.below.f_long, a2.above.f_long - a2.below.f_long
    local dt1, dt2 = a1.above.f_lat - a1.below.f_lat, a2.above.f_lat - a2.below.f_lat
    claim { claim = "Model 2: the jump of f_lat as in model 1, the jump of f_long larger", paper = "\"relaxation does not affect the size of the jump in the fraction of excited latitudinal springs but increases the discontinuity in the fraction of excited longitudinal springs\" (SI)",
      ours = ("jump of f_lat %.3f (model 1 %.3f), of f_long %.3f (model 1 %.3f)"):format(dt2, dt1, dl2, dl1), dt = g(m2dt),
      criterion = "equal jumps of f_lat (to 1e-9) and a larger jump of f_long", verdict = verdict(math.abs(dt2 - dt1) < 1e-9 and dl2 > dl1) }
    local lower, n = 0, 0
    for _, r in ipairs(rows_of("model2", m2dt)) do
      local s1 = at("model1", m1dt, r.p)
      if s1 and r.p < a1.p_c then n = n + 1; if r.AR < s1.AR then lower = lower + 1 end end
    end
    claim { claim = "Model 2: prolate ellipsoids below p_c less elongated than in model 1", paper = "\"the aspect ratios of the prolate ellipsoids for p < p_c are lower in model 2 than in model 1\" (SI)",
      ours = ("lower at %d of %d pressures below p_c(1)"):format(lower, n), dt = g(m2dt), criterion = "agrees: lower at every pressure; partly: at most",
      verdict = verdict(n > 0 and lower == n, n > 0 and 2 * lower > n) }
  end

  -- ---------------------------------------------------------- model 3
  local m3dt = cfg.fig_dt.model3
  local s02, s10, s20, s40 = at("model3", m3dt, 0.02), at("model3", m3dt, 0.1), at("model3", m3dt, 0.2), at("model3", m3dt, 0.4)
  if s02 then
    local x = s02.A / A0
    claim { claim = "Model 3, p = 0.02: the area drops to about half of its initial value", paper = "\"the area of the spheroid drops to about half of its initial value\"",
      ours = ("A = %.0f (%.2f x A(p0), %s)"):format(s02.A, x, s02.status), dt = g(m3dt), criterion = "agrees: 0.425 <= A/A(p0) <= 0.575 (half, +-15%); partly: 0.35-0.65",
      verdict = verdict(x >= 0.425 and x <= 0.575, x >= 0.35 and x <= 0.65) }
    local c = series("m3_p0.02")
    local maxAR = c and math.max(table.unpack(c.AR)) or 0
    claim { claim = "Model 3, p = 0.02: transient rise of D/2R, then an oblate spheroid", paper = "\"transient increase of the aspect ratio ... relaxes to an oblate spheroidal shape\"",
      ours = ("max D/2R %.3f (from %.3f), final %.4f"):format(maxAR, R.p0.AR, s02.AR), dt = g(m3dt), criterion = "max D/2R > D/2R(p0) and final < 1",
      verdict = verdict(maxAR > R.p0.AR and s02.AR < 1) }
  end
  if s10 then
    claim { claim = "Model 3 at p = p0 = 0.1: the network shrinks", paper = "\"if the pressure is not changed from its initial value of 0.1 ... leading to the shrinking of the network\"",
      ours = ("A = %.0f (%.2f x A(p0), %s)"):format(s10.A, s10.A / A0, s10.status), dt = g(m3dt), criterion = "A < A(p0)", verdict = verdict(s10.A < A0) }
  end
  do
    local low_ok, n = true, 0
    for _, r in ipairs(rows_of("model3", m3dt)) do
      if r.p < 0.05 then n = n + 1; if r.AR >= 1 or r.A >= A0 then low_ok = false end end
    end
    claim { claim = "Model 3 below p = 0.05: shrunken oblate spheroids", paper = "\"At the lowest pressures (below p=0.05) ... a shrunken oblate spheroid\"",
      ours = low_ok and ("D/2R < 1 and A < A(p0) at all %d pressures"):format(n) or "not at every pressure", dt = g(m3dt),
      criterion = "D/2R < 1 and A < A(p0) at every swept p < 0.05", verdict = verdict(low_ok and n > 0) }
  end
  do
    local rows = {}
    for _, r in ipairs(rows_of("model3", m3dt)) do rows[#rows + 1] = r end
    table.sort(rows, function(x, y) return x.p < y.p end)
    local bad = {}
    for i = 2, #rows do if rows[i].A <= rows[i - 1].A then bad[#bad + 1] = ("%s -> %s"):format(fmtp(rows[i - 1].p), fmtp(rows[i].p)) end end
    claim { claim = "Model 3: the area increases with pressure", paper = "\"While surface area always increased with increasing pressure\"",
      ours = #bad == 0 and ("increasing over all %d pressures (%s-%s)"):format(#rows, fmtp(rows[1].p), fmtp(rows[#rows].p)) or
        ("decreases at %d of %d steps (%s)"):format(#bad, #rows - 1, table.concat(bad, ", ")), dt = g(m3dt),
      criterion = "agrees: A strictly increasing between every pair of neighbouring swept pressures; partly: at all but one",
      verdict = verdict(#bad == 0, #bad == 1) }
  end
  do -- jumps of model 3 below p_c1, where the paper says the change is continuous
    local extra, pc1 = {}, main("model3", "p_c1")
    for _, tr in ipairs(R.pc.model3 or {}) do
      local r = tr.by_dt[m3dt]
      if tr.label == "extra" and kept(r) and pc1 and kept(pc1.by_dt[m3dt]) and r.p_c < pc1.by_dt[m3dt].p_c then
        local r2 = tr.by_dt[1e-2]
        extra[#extra + 1] = ("%.6f < p < %.6f (dt = %g; %s at dt = 1e-2): A %+.1f%%, D/2R %.4f -> %.4f, softened long. %.3f -> %.3f"):format(
          r.lo, r.hi, m3dt, kept(r2) and ("%.6f-%.6f"):format(r2.lo, r2.hi) or "-", 100 * (r.above.A / r.below.A - 1), r.below.AR, r.above.AR,
          r.below.soft_long or 0, r.above.soft_long or 0)
      end
    end
    claim { claim = "Model 3 below p_c1: area and D/2R increase continuously with p", paper = "\"towards the first transition at 0.104<p_c1<0.105, both the area and the aspect ratio increase continuously\"",
      ours = #extra == 0 and "no discontinuity found below p_c1" or ("a discontinuity at " .. table.concat(extra, "; ")), dt = g(m3dt),
      criterion = "no discontinuity located by bisection below p_c1", verdict = verdict(#extra == 0) }
  end
  -- the spring-by-spring mechanisms of Figures S7-S10 (K of meridian 1 and of one spring per ring)
  local function kchange(lo, hi)
    local a, b = spec(lo), spec(hi)
    if not (a and b) then return nil end
    local t = { down = {}, up = {}, lat_lo = {}, lat_hi = {}, long_hi = {} }
    for i = 1, #a.K_long do
      if a.K_long[i] > 1 and b.K_long[i] < 1 then t.down[#t.down + 1] = i end
      if a.K_long[i] < 1 and b.K_long[i] > 1 then t.up[#t.up + 1] = i end
      t.long_hi[i] = b.K_long[i]
    end
    for i = 1, #a.K_lat do t.lat_lo[i], t.lat_hi[i] = a.K_lat[i], b.K_lat[i] end
    return t
  end
  local function all(list, f) for i = 1, #list do if not f(list[i], i) then return false end end return true end
  local function ids(l) return #l == 0 and "none" or table.concat(l, ", ") end
  local P = R.pairs
  local S = R.m3_pairs or {}
  if S.S7 then
    local k = kchange(S.S7[1], S.S7[2])
    if k then
      local eq = #k.down > 0 and all(k.down, function(i) return i >= 6 and i <= 10 end)
      local lat5 = all(k.lat_lo, function(v) return v > 1 end) and all(k.lat_hi, function(v) return v > 1 end)
      claim { claim = "Model 3 at p_c1 (Fig. S7): longitudinal springs around the equator soften; every latitudinal spring stays stiff",
        paper = "\"some of the longitudinal bonds (located around the equator), from above to below chi_c ... all the latitudinal springs ... remain at K>=5\"",
        ours = ("meridian springs 5 -> 0.2: %s; 0.2 -> 5: %s; latitudinal all at K> on both sides: %s (p = %s, %s)"):format(ids(k.down), ids(k.up),
          tostring(lat5), fmtp(P.m3_1lo), fmtp(P.m3_1hi)), dt = g(m3dt),
        criterion = "some springs 5 -> 0.2, all of them with index 6-10 of 15 (around the equator, 8); every latitudinal K = 5 at both pressures",
        verdict = verdict(eq and lat5, #k.down > 0 and lat5) }
    end
  end
  if S.S8 then
    local lo, hi = S.S8[1], S.S8[2]
    local k = kchange(lo, hi)
    if k then
      local has = function(l, i) for _, v in ipairs(l) do if v == i then return true end end return false end
      local nn = has(k.down, 7) and has(k.down, 9)
      local nnn = has(k.up, 6) and has(k.up, 10)
      local lat5 = all(k.lat_lo, function(v) return v > 1 end) and all(k.lat_hi, function(v) return v > 1 end)
      claim { claim = "Model 3 from p = 0.13 to 0.14 (Fig. S8): neighbours of the equatorial springs soften, next neighbours stiffen",
        paper = "\"longitudinal springs that are nearest neighbors to equatorial springs, decrease below chi_c ... next nearest neighbors ... increase above chi_c\"",
        ours = ("meridian springs 5 -> 0.2: %s; 0.2 -> 5: %s; latitudinal all at K>: %s"):format(ids(k.down), ids(k.up), tostring(lat5)), dt = g(m3dt),
        criterion = "springs 7 and 9 (beside the equatorial 8) 5 -> 0.2, 6 and 10 0.2 -> 5, every latitudinal K = 5",
        verdict = verdict(nn and nnn and lat5, (nn or nnn) and lat5) }
      claim { claim = "Model 3: D/2R drops slightly from p = 0.13 to 0.14", paper = "\"The net effect ... is to slightly decrease the aspect ratio\"",
        ours = ("%.4f -> %.4f"):format(lo.AR, hi.AR), dt = g(m3dt), criterion = "agrees: decrease by less than 5%; partly: any decrease",
        verdict = verdict(hi.AR < lo.AR and (lo.AR - hi.AR) / lo.AR < 0.05, hi.AR < lo.AR) }
    end
  end
  if S.S9 then
    local k = kchange(S.S9[1], S.S9[2])
    if k then
      local between = function(i) return (i >= 2 and i <= 7) or (i >= 9 and i <= 14) end
      local ok = #k.down > 0 and #k.up > 0 and all(k.down, between) and all(k.up, between)
      claim { claim = "Model 3 at p_c2 (Fig. S9): springs between the poles and the equator switch both ways",
        paper = "\"springs situated between the poles and the equator (some of them decrease below chi_c and others increase above chi_c)\"",
        ours = ("meridian springs 5 -> 0.2: %s; 0.2 -> 5: %s (p = %s, %s)"):format(ids(k.down), ids(k.up), fmtp(P.m3_2lo), fmtp(P.m3_2hi)), dt = g(m3dt),
        criterion = "agrees: some springs each way, all with index 2-7 or 9-14; partly: switches one way only, between pole and equator",
        verdict = verdict(ok, (#k.down > 0 or #k.up > 0) and all(k.down, between) and all(k.up, between)) }
    end
  end
  if S.S10 then
    local k = kchange(S.S10[1], S.S10[2])
    if k then
      local n, inner = #k.lat_hi, 0
      for i = 2, n - 1 do if k.lat_lo[i] > 1 and k.lat_hi[i] < 1 then inner = inner + 1 end end
      local polar_stiff = k.lat_hi[1] > 1 and k.lat_hi[n] > 1
      local long_soft = all(k.long_hi, function(v) return v < 1 end)
      claim { claim = "Model 3 at p_c3 (Fig. S10): most latitudinal springs but the polar circles soften; above, every longitudinal spring is soft",
        paper = "\"most of the latitudinal springs (except those on the polar circles) changing from above to below chi_c (above this transition all the longitudinal springs have curvatures below chi_c)\"",
        ours = ("rings 2-%d softened: %d of %d; polar rings stiff above: %s; every meridian spring soft above: %s"):format(n - 1, inner, n - 2,
          tostring(polar_stiff), tostring(long_soft)), dt = g(m3dt),
        criterion = "more than half of rings 2-13 5 -> 0.2, rings 1 and 14 at K = 5 above, every meridian K = 0.2 above",
        verdict = verdict(2 * inner > n - 2 and polar_stiff and long_soft, 2 * inner > n - 2) }
    end
  end
  for _, lab in ipairs { "p_c1", "p_c2" } do
    local tr = main("model3", lab)
    if tr and kept(tr.by_dt[m3dt]) then
      local r = tr.by_dt[m3dt]
      claim { claim = ("Model 3 at %s: area and D/2R jump up (larger, more elongated ellipsoid)"):format(lab), paper = "\"a discontinuous jump in the area and the aspect ratio as the ellipsoid becomes larger and more elongated\"",
        ours = ("A %.0f -> %.0f, D/2R %.3f -> %.3f"):format(r.below.A, r.above.A, r.below.AR, r.above.AR), dt = g(m3dt), criterion = "A and D/2R both larger above (bracket ends)",
        verdict = verdict(r.above.A > r.below.A and r.above.AR > r.below.AR) }
    end
  end
  do
    local tr = main("model3", "p_c3")
    if tr and kept(tr.by_dt[m3dt]) then
      local r = tr.by_dt[m3dt]
      local x = r.above.A / r.below.A
      claim { claim = "Model 3 at p_c3: area up by nearly an order of magnitude, D/2R drops below 1", paper = "\"area that increases by nearly an order of magnitude and of aspect ratio that drops below unity\"",
        ours = ("A x %.1f (%.0f -> %.0f), D/2R %.3f -> %.3f"):format(x, r.below.A, r.above.A, r.below.AR, r.above.AR), dt = g(m3dt),
        criterion = "agrees: 7 <= A ratio <= 13 and D/2R(above) < 1; partly: ratio >= 4 and D/2R(above) < 1",
        verdict = verdict(x >= 7 and x <= 13 and r.above.AR < 1, x >= 4 and r.above.AR < 1) }
    end
  end
  if s20 then
    local c = series("m3_p0.2")
    local ours, ok, part = "no series", false, false
    if c then
      local A0s, Amin, tAmin = c.A[1], math.huge, 0
      for i, A in ipairs(c.A) do if A < Amin then Amin, tAmin = A, c.t[i] end end
      local i1 = 2
      while i1 < #c.AR and not (c.AR[i1] >= c.AR[i1 - 1] and c.AR[i1] > c.AR[i1 + 1]) do i1 = i1 + 1 end
      local i2 = i1 + 1
      while i2 < #c.AR and not (c.AR[i2] <= c.AR[i2 - 1] and c.AR[i2] < c.AR[i2 + 1]) do i2 = i2 + 1 end
      local dip_first = c.AR[2] < c.AR[1]
      ours = ("A falls from %.0f to %.0f (%.1f%%) by t = %.1f, then rises to %.0f; D/2R %s from %.3f (first max %.3f at t = %.1f, min %.3f at t = %.1f) to %.3f"):format(
        A0s, Amin, 100 * (Amin / A0s - 1), tAmin, s20.A, dip_first and "dips first" or "rises first", c.AR[1], c.AR[i1], c.t[i1],
        c.AR[i2] or 0, c.t[i2] or 0, s20.AR)
      ok = Amin >= A0s * (1 - 1e-3) and dip_first and s20.AR > 1
      part = s20.A > A0s and s20.AR > 1
    end
    claim { claim = "Model 3, p = 0.2: area grows monotonically; D/2R dips first, then rises to a prolate shape",
      paper = "\"monotonic increase of the total area with time up to saturation\"; \"The aspect ratio first dips ... and then increases\"",
      ours = ours, dt = g(m3dt), criterion = "agrees: A never below A(t_on) by 0.1%, D/2R falls first, final D/2R > 1; partly: final A > A(t_on) and final D/2R > 1 only",
      verdict = verdict(ok, part) }
  end
  if s40 then
    local c = series("m3_p0.4")
    local maxAR = c and math.max(table.unpack(c.AR)) or 0
    claim { claim = "Model 3, p = 0.4: D/2R rises, drops sharply and saturates below 1", paper = "\"the aspect ratio increases ... drops sharply ... and finally saturates at a value below unity\"",
      ours = ("max D/2R %.3f, final %.4f"):format(maxAR, s40.AR), dt = g(m3dt), criterion = "max D/2R > 1 and final < 1",
      verdict = verdict(maxAR > 1 and s40.AR < 1) }
  end
  do -- absorbing state
    local n12, n3, stat, pmax = 0, 0, 0, nil
    for _, m in ipairs { "model1", "model2" } do
      for _, r in ipairs(rows_of(m, cfg.fig_dt[m])) do n12 = n12 + 1; if r.status ~= "steady" then stat = stat + 1 end end
    end
    claim { claim = "Models 1 and 2: an absorbing steady state is always reached", paper = "\"an absorbing state ... in which no further changes of shape and no further excitations of springs were possible, was always reached\"",
      ours = ("%d of %d runs of the sweeps steady"):format(n12 - stat, n12), dt = g(m1dt),
      criterion = "every sweep run ends steady (largest speed in the centre-of-mass frame < 1e-6, no switch for 5 time units)", verdict = verdict(stat == 0) }
    stat = 0
    for _, r in ipairs(rows_of("model3", m3dt)) do
      n3 = n3 + 1
      if r.status ~= "steady" then stat = stat + 1; pmax = math.max(pmax or 0, r.p) end
    end
    claim { claim = "Model 3: an absorbing steady state is always reached", paper = "\"no further changes of shape and no further excitations of springs ... always reached\"",
      ours = ("%d of %d pressures never settle: the shape is stationary but springs at chi_c keep switching%s"):format(stat, n3,
        pmax and (", all at p <= " .. fmtp(pmax)) or ""), dt = g(m3dt),
      criterion = "every sweep run ends steady (no switch for 5 time units); partly: only in shape (stationary window means)",
      verdict = verdict(stat == 0, true) }
  end
  -- critical pressures
  for _, model in ipairs { "model1", "model2", "model3" } do
    for _, tr in ipairs(R.pc[model] or {}) do
      if tr.paper then
        local parts, inside, n = {}, true, 0
        for _, dt in ipairs(cfg.dts) do
          local r = tr.by_dt[dt]
          if kept(r) then
            n = n + 1
            parts[#parts + 1] = ("[%.6f, %.6f] (dt=%g)"):format(r.lo, r.hi, dt)
            if not (r.lo >= tr.paper.lo - 1e-12 and r.hi <= tr.paper.hi + 1e-12) then inside = false end
          end
        end
        claim { claim = ("%s: %s"):format((model:gsub("model", "Model ")), tr.label), paper = ("%g < %s < %g"):format(tr.paper.lo, tr.label, tr.paper.hi),
          ours = table.concat(parts, "; "), dt = "1e-2, 1e-3, 1e-4 (ours: the paper's 1e-3 and one each side)",
          criterion = "our bracket (bisection to 1e-5 in p) inside the paper's at every dt run; exact turn angle",
          verdict = verdict(inside and n > 0) }
      end
    end
  end
  return claims
end
