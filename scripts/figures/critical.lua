-- Critical pressures: the discontinuities of the steady state in p, found
-- in a scan, located by activeshell.bisect to `tol` at one time step, then
-- followed to the next time step (the old bracket's ends are run again; if
-- they still straddle the jump the bracket holds, else it is widened and
-- bisected again). Loaded with dofile; returns a constructor taking the
-- figure library (lib.lua).
local shell = require "activeshell"
local B = shell.bisect

return function(L)
  local C = {}

  -- Seeds: the steps of a scan at least `min` large and at least
  -- `contrast` times the steps on either side (a discontinuity stands out
  -- of the smooth variation around it), sorted by p.
  function C.seeds(rows, o)
    local js = B.jumps(rows, { keys = o.keys, min = 0 })
    table.sort(js, function(a, b) return a.lo < b.lo end)
    local out = {}
    for i, j in ipairs(js) do
      local nb = math.max(js[i - 1] and js[i - 1].d or 0, js[i + 1] and js[i + 1].d or 0)
      if j.d >= (o.min or 0) and j.d >= (o.contrast or 1.5) * nb then out[#out + 1] = j end
    end
    return out
  end

  -- Labels the transitions of a model with the paper's: each reported
  -- bracket goes to the nearest transition within 0.01; others are "extra".
  function C.assign(list, paper)
    for _, tr in ipairs(list) do tr.label, tr.paper = "extra", nil end
    for _, pc in ipairs(paper or {}) do
      local best, bt
      for _, tr in ipairs(list) do
        local d = math.abs(tr.by_dt[tr.first_dt].p_c - 0.5 * (pc.lo + pc.hi))
        if d < 0.01 and tr.label == "extra" and (not best or d < best) then best, bt = d, tr end
      end
      if bt then bt.label, bt.paper = pc.label, pc end
    end
  end

  local function log(msg) L.log("  " .. msg) end

  -- C.locate(model, angle, dt, seed, o): bisects a seed {lo, hi, rlo, rhi}.
  -- With o.min_other, each sub-interval the bisection left behind with a
  -- jump that large is bisected too (one level: what those leave behind is
  -- counted, not followed); r.also holds those that are discontinuities.
  function C.locate(model, angle, dt, seed, o)
    local eval = L.evaluator(model, dt, angle, o.extra)
    local r = B.locate { eval = eval, lo = seed.lo, hi = seed.hi, rlo = seed.rlo, rhi = seed.rhi, tol = o.tol,
      per_round = o.per_round or 2, keys = o.keys, log = log, min_other = o.min_other }
    r.dt, r.angle, r.model, r.how = dt, angle, model, "bisected"
    r.also, r.also_left = {}, 0
    for _, other in ipairs(o.min_other and r.others or {}) do
      log(("another jump %.4g across [%.7f, %.7f]: bisected too"):format(other.d, other.lo, other.hi))
      local x = B.locate { eval = eval, lo = other.lo, hi = other.hi, rlo = other.rlo, rhi = other.rhi, tol = o.tol,
        per_round = o.per_round or 2, keys = o.keys, log = log, min_other = o.min_other }
      -- a left-behind sub-interval already narrower than tol is a jump at
      -- the resolution asked for, as a located bracket is
      if x.discontinuous or x.rounds == 0 then r.also[#r.also + 1] = x end
      r.also_left = r.also_left + #x.others
    end
    table.sort(r.also, function(x, y) return x.p_c < y.p_c end)
    return r
  end

  -- C.follow(prev, model, angle, dt, o): the transition of `prev` (a result
  -- at another dt or with other arguments) at this dt.
  function C.follow(prev, model, angle, dt, o)
    local J = prev.jump
    local m = 0
    for attempt = 1, o.attempts or 5 do
      local lo, hi = prev.lo - m, prev.hi + m
      local rows = L.evaluator(model, dt, angle, o.extra)({ lo, hi })
      local d = B.distance(rows[1], rows[2], o.keys)
      log(("follow dt=%g %s: [%.7f, %.7f] jump %.4g (was %.4g)"):format(dt, angle, lo, hi, d, J))
      if d >= 0.5 * J then
        local r
        if hi - lo <= o.tol * (1 + 1e-9) then
          r = { lo = lo, hi = hi, p_c = 0.5 * (lo + hi), width = hi - lo, below = rows[1], above = rows[2], jump = d,
            key = select(2, B.distance(rows[1], rows[2], o.keys)), jump0 = J, discontinuous = true, rounds = 1,
            evals = 2, tol = o.tol }
          r.how = "confirmed"
        else
          r = B.locate { eval = L.evaluator(model, dt, angle, o.extra), lo = lo, hi = hi, rlo = rows[1], rhi = rows[2],
            tol = o.tol, per_round = o.per_round or 2, keys = o.keys, log = log }
          r.rounds, r.evals = r.rounds + attempt, r.evals + 2 * attempt
          r.how = "widened and bisected"
        end
        r.dt, r.angle, r.model = dt, angle, model
        return r
      end
      m = m == 0 and 4 * math.max(prev.hi - prev.lo, o.tol) or 4 * m
    end
    return { failed = true, dt = dt, angle = angle, model = model, how = "not found near the other bracket" }
  end

  -- The paper's label of a transition (nearest reported bracket within 0.01).
  function C.label(p, paper)
    local best, bl
    for _, pc in ipairs(paper or {}) do
      local d = math.abs(p - 0.5 * (pc.lo + pc.hi))
      if d < 0.01 and (not best or d < best) then best, bl = d, pc end
    end
    return bl
  end

  return C
end
