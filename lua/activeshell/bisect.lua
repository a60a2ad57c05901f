-- Locating discontinuities of a steady state in a parameter (the critical
-- pressures of the paper). A transition is bracketed, then the bracket is
-- narrowed: each round evaluates `per_round` interior points (in parallel,
-- one per core) and keeps the sub-interval across which the observables
-- jump the most, until the bracket is narrower than `tol` (1e-5 by default).
--
--   local bisect = require "activeshell.bisect"
--   local eval = bisect.sweep_eval { script = "scripts/model1.lua", args = { dt = 1e-2 } }
--   local r = bisect.locate { eval = eval, lo = 0.06, hi = 0.07 }
--   print(r.lo, r.hi, r.jump, r.key)
--
-- An evaluation returns one row per point: a table of observables (the
-- fields of a result line: A, AR, f_lat, f_long, ...). The jump between two
-- rows is the largest change over `keys`: |ln(A2/A1)| for areas and volumes,
-- the absolute difference for the others (aspect ratio, fractions).
local B = {}

B.default_keys = { "A", "AR", "f_lat", "f_long" }
local LOG_KEYS = { A = true, V = true }

local util = require "activeshell.util"
local function fail(msg) util.error("bisect: " .. msg) end
-- a wrong argument of locate: a usage error naming the script's line
local function misuse(msg) util.misuse("bisect.locate: " .. msg) end
local check, strict = util.check, util.strict_options

-- B.distance(r1, r2 [, keys]) -> d, key: the jump between two rows.
function B.distance(r1, r2, keys)
  check("bisect.distance", "row 1", r1, "table"); check("bisect.distance", "row 2", r2, "table")
  check("bisect.distance", "keys", keys, "list?")
  local d, which = 0, nil
  for _, k in ipairs(keys or B.default_keys) do
    local a, b = r1[k], r2[k]
    if type(a) == "number" and type(b) == "number" and a == a and b == b then -- NaN says nothing of a jump
      local x
      if LOG_KEYS[k] and a > 0 and b > 0 then x = math.abs(math.log(b / a)) else x = math.abs(b - a) end
      if x > d or not which then d, which = x, k end
    end
  end
  return d, which
end

-- B.jumps(rows [, o]) -> list of brackets {lo=, hi=, rlo=, rhi=, d=, key=}
-- between consecutive rows (sorted by o.param, "p" by default) whose jump is
-- at least o.min (default 0), largest first. Seeds for B.locate.
function B.jumps(rows, o)
  check("bisect.jumps", "rows", rows, "list")
  o = strict("bisect.jumps", o, { param = "string", keys = "list", min = "number" })
  local param, keys = o.param or "p", o.keys or B.default_keys
  local sorted = {}
  for i, r in ipairs(rows) do
    check("bisect.jumps", ("row %d"):format(i), r, "table")
    check("bisect.jumps", ("row %d's %s"):format(i, param), r[param], "finite")
    sorted[i] = r
  end
  table.sort(sorted, function(a, b) return a[param] < b[param] end)
  local out = {}
  for i = 1, #sorted - 1 do
    local a, b = sorted[i], sorted[i + 1]
    local d, key = B.distance(a, b, keys)
    if d >= (o.min or 0) then
      out[#out + 1] = { lo = a[param], hi = b[param], rlo = a, rhi = b, d = d, key = key }
    end
  end
  table.sort(out, function(x, y) return x.d > y.d end)
  return out
end

-- A row whose run ended without a steady (or stationary) state, at its time
-- limit or diverged, says nothing about where the steady state jumps: its
-- observables are wherever the run stopped. Such rows are left out.
function B.settled(row)
  check("bisect.settled", "row", row, "table")
  local st = row.status
  return st == nil or st == "steady" or st == "stationary"
end

-- B.locate{eval=, lo=, hi=, tol=1e-5, per_round=2, keys=, rlo=, rhi=, log=, settled=B.settled, min_other=}
-- eval(list of parameter values) -> list of rows (same order). rlo and rhi
-- are the rows at lo and hi when already known. Interior rows for which
-- settled(row) is false are skipped (listed in `unsettled`); when a whole
-- round is unsettled the bracket cannot narrow and the search stops there
-- (`stuck` = true, width > tol); so it does when tol is below the spacing
-- of doubles there (`precision` = true). Returns
--   { lo=, hi=, p_c=, width=, below=row, above=row, jump=, key=, jump0=,
--     discontinuous=, rounds=, evals=, unsettled={p, ...}, stuck=, precision=,
--     history={{lo=, hi=, points=, rows=}}, others={{lo=, hi=, rlo=, rhi=, d=,
--     key=, round=}, ...}, single= }
-- `discontinuous` is true when the jump across the final bracket, relative
-- to the jump across the initial one, is larger than the square root of the
-- ratio of their widths: a smooth change shrinks in proportion to the
-- bracket (ratio ~ w/w0), a discontinuity does not (ratio ~ 1); a bracket
-- that held several steps keeps the largest of them, and `others` lists
-- the sub-intervals it left behind whose jump is at least o.min_other, or
-- without it passes the same criterion (a second transition, or a state
-- that is not monotone in the parameter; bisect each with B.locate to
-- place it; with both ends alike, any change inside is one). Three
-- points cannot tell a step from a smooth change, so the criterion alone
-- misses a second step in another third of the first rounds: give
-- min_other (a jump no smooth change makes across one sub-interval) to
-- see it. `single` is true when there are none: as far
-- as the rounds saw, the state crosses once.
function B.locate(o)
  if type(o) ~= "table" or type(o.eval) ~= "function" then misuse("eval (a function) is required") end
  local lo, hi = o.lo, o.hi
  if type(lo) ~= "number" or type(hi) ~= "number" or not (lo < hi) or lo == -math.huge or hi == math.huge then
    misuse(("lo and hi must be finite numbers with lo < hi (got %s, %s)"):format(util.describe(lo), util.describe(hi)))
  end
  strict("bisect.locate", o, { eval = "function", lo = "number", hi = "number", tol = "number", per_round = "count",
    keys = "list", log = "function", settled = "function", rlo = "table", rhi = "table", min_other = "positive" })
  local tol, n = o.tol or 1e-5, o.per_round or 2
  if not (tol > 0) then misuse(("tol must be > 0 (got %s)"):format(util.describe(tol))) end
  if math.type(n) ~= "integer" or n < 1 or n > 1024 then
    misuse(("per_round must be an integer 1..1024, the points of a round (got %s)"):format(util.describe(n)))
  end
  local keys, log = o.keys or B.default_keys, o.log or function() end
  local settled = o.settled or B.settled
  local evals, unsettled, stuck, precision = 0, {}, false, false
  local rlo, rhi = o.rlo, o.rhi
  if not rlo or not rhi then
    local need = {}
    if not rlo then need[#need + 1] = lo end
    if not rhi then need[#need + 1] = hi end
    local rows = o.eval(need)
    if type(rows) ~= "table" or type(rows[1]) ~= "table" or (#need == 2 and type(rows[2]) ~= "table") then
      fail("eval must return a list of rows (tables), one per point")
    end
    evals = evals + #need
    if not rlo then rlo = rows[1]; rhi = rhi or rows[2] else rhi = rows[1] end
  end
  local jump0, width0 = B.distance(rlo, rhi, keys), hi - lo
  local history, rounds, others = {}, 0, {}
  -- a jump across a sub-interval that a smooth change would not make
  local function jumps(d, w)
    if o.min_other then return d >= o.min_other end
    -- ends alike and a change inside: the state went and came back
    if jump0 == 0 then return d > 0 end
    return jump0 > 0 and d > 0 and d / jump0 > math.sqrt(w / width0)
  end
  log(("bracket [%.7f, %.7f] jump %.4g"):format(lo, hi, jump0))
  while hi - lo > tol do
    local ps = {}
    for k = 1, n do ps[k] = lo + (hi - lo) * k / (n + 1) end
    -- a tol below the doubles' spacing at lo: no point lies inside any more
    if not (ps[1] > lo and ps[n] < hi and hi - lo < math.huge) then
      precision = true
      log("no double lies inside the bracket: it stays")
      break
    end
    local rows = o.eval(ps)
    if type(rows) ~= "table" then fail("eval must return a list of rows (tables), one per point") end
    evals = evals + n
    rounds = rounds + 1
    local seqp, seqr = { lo }, { rlo }
    for k = 1, n do
      if type(rows[k]) ~= "table" then fail(("eval returned no row for %g"):format(ps[k])) end
      if settled(rows[k]) then
        seqp[#seqp + 1], seqr[#seqr + 1] = ps[k], rows[k]
      else
        unsettled[#unsettled + 1] = ps[k]
        log(("p = %.7f did not settle (%s): skipped"):format(ps[k], tostring(rows[k].status)))
      end
    end
    history[rounds] = { lo = lo, hi = hi, points = ps, rows = rows }
    if #seqp == 1 then
      stuck = true
      log("no point of this round settled: the bracket stays")
      break
    end
    seqp[#seqp + 1], seqr[#seqr + 1] = hi, rhi
    local best, bi, ds = -1, 1, {}
    for k = 1, #seqp - 1 do
      local d, dk = B.distance(seqr[k], seqr[k + 1], keys)
      ds[k] = { d, dk }
      if d > best then best, bi = d, k end
    end
    for k = 1, #seqp - 1 do
      if k ~= bi and jumps(ds[k][1], seqp[k + 1] - seqp[k]) then
        others[#others + 1] = { lo = seqp[k], hi = seqp[k + 1], rlo = seqr[k], rhi = seqr[k + 1], d = ds[k][1],
          key = ds[k][2], round = rounds }
        log(("round %d: another jump %.4g across [%.7f, %.7f] (left behind)"):format(rounds, ds[k][1], seqp[k], seqp[k + 1]))
      end
    end
    lo, hi, rlo, rhi = seqp[bi], seqp[bi + 1], seqr[bi], seqr[bi + 1]
    log(("round %d: [%.7f, %.7f] jump %.4g"):format(rounds, lo, hi, best))
  end
  local jump, key = B.distance(rlo, rhi, keys)
  return {
    lo = lo, hi = hi, p_c = 0.5 * (lo + hi), width = hi - lo, below = rlo, above = rhi,
    jump = jump, key = key, jump0 = jump0, width0 = width0,
    discontinuous = jump0 > 0 and jump / jump0 > math.sqrt((hi - lo) / width0),
    rounds = rounds, evals = evals, history = history, tol = tol, unsettled = unsettled, stuck = stuck,
    precision = precision, others = others, single = #others == 0,
  }
end

-- B.sweep_eval{script=, args=, workers=, param="p", dir=, shared_file=} ->
-- eval function that runs the script once per point on worker processes
-- (activeshell.sweep) and returns the rows parsed from its result lines.
-- shared_file: a file the first point writes and the others read (see
-- activeshell.sweep; args.prep is one already).
function B.sweep_eval(o)
  check("bisect.sweep_eval", "its options", o, "table")
  check("bisect.sweep_eval", "script", o.script, "string")
  strict("bisect.sweep_eval", o, { script = "string", param = "string", args = "table", workers = "count",
    dir = "string", program = "string", shared_file = "string" })
  local sweep = require "activeshell.sweep"
  local param = o.param or "p"
  return function(ps)
    local points = {}
    for i, p in ipairs(ps) do points[i] = { [param] = p } end
    local rows = sweep.run { script = o.script, args = o.args, points = points, workers = o.workers,
      dir = o.dir, program = o.program, shared_file = o.shared_file }
    for i, r in ipairs(rows) do
      if r.status == "missing" or r.status == "ambiguous" then fail(("no result for %s=%.10g"):format(param, ps[i])) end
      r[param] = ps[i]
    end
    return rows
  end
end

-- B.format(r) -> one line: "p_c in [lo, hi] (width w; jump d in key)".
function B.format(r)
  check("bisect.format", "the result (of bisect.locate)", r, "table")
  check("bisect.format", "unsettled", r.unsettled, "list?")
  check("bisect.format", "lo", r.lo, "number"); check("bisect.format", "hi", r.hi, "number")
  check("bisect.format", "width", r.width, "number"); check("bisect.format", "jump", r.jump, "number")
  local extra = ""
  if r.unsettled and #r.unsettled > 0 then extra = ("; %d unsettled run(s) skipped"):format(#r.unsettled) end
  if r.stuck then extra = extra .. "; stopped: no run of a round settled" end
  if r.precision then extra = extra .. "; stopped: no double lies inside the bracket" end
  return ("p_c in [%.7f, %.7f] (width %.2g; jump %.3g in %s%s%s)"):format(r.lo, r.hi, r.width, r.jump,
    tostring(r.key), r.discontinuous and "" or "; NOT discontinuous", extra)
end

return B
