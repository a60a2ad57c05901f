-- A randomized fuzzer of the Lua API (make fuzz-api; tests/fuzz_api.sh runs
-- it for many seeds under ASan/UBSan, tests/test_fuzz_api.sh a few fixed
-- seeds in make test). It draws random programs against the binding: shells
-- of small and edge sizes, then random calls of every method and field
-- (steps, runs, hooks and watches with their triggers, removals, numerics,
-- FIRE, stability, nudges, views read and written, checkpoints saved,
-- loaded, cut and forged, exports, rules, closes and collections), with
-- arguments drawn from hostile classes (NaN, infinities, -0, huge and tiny
-- numbers, 2^53, the integers' ends, wrong types, empty, huge and
-- self-holding tables, tables whose metamethods raise or close a shell,
-- strings with NUL, out-of-range indices, a freed shell), and callbacks
-- that make such calls on their own running shell, stop it, raise a string,
-- a table or nothing, yield, collect, close it.
--
-- No hostile value is ever a path to write: every output goes to the
-- program's own temporary folder (P), a device, or is refused before
-- anything is written (the harnesses run it from a folder of their own too).
--
-- A program is Lua text, one call a line, each call through one protected
-- call (C below). The oracle: every error is one line (a traceback may
-- follow) that says something; the library's own code never fails with a
-- Lua error of its own ("attempt to index ..." located in lua/activeshell/);
-- every live shell still answers after the call; no call runs past a
-- limit. A crash (a signal, a sanitizer's report) or a hang is the
-- harness's to see (tests/fuzz_api.sh): the program about to run is written
-- to keep= first, so the one that died is there to replay.
--
--   activeshell tests/fuzz_api.lua seed=N [n=PROGRAMS] [start=K] [len=CALLS] [keep=FILE] [verbose=1]
--   activeshell tests/fuzz_api.lua replay=FILE       runs one kept program
--   activeshell tests/fuzz_api.lua seed=N start=K n=1 print=1   prints program K of seed N
local shell = require "activeshell"
local core = require "activeshell.core"
local util = shell.util

local A = {}
for _, a in ipairs(arg or {}) do
  local k, v = a:match("^([%w_]+)=(.*)$")
  if not k then io.stderr:write("fuzz_api: argument '" .. a .. "' is not key=value\n"); os.exit(2) end
  A[k] = v
end
local function int_arg(k, d)
  local v = A[k] and math.tointeger(tonumber(A[k]))
  if A[k] and not v then io.stderr:write("fuzz_api: " .. k .. " must be an integer\n"); os.exit(2) end
  return v or d
end
local SEED, NPROG, START, LEN = int_arg("seed", 1), int_arg("n", 10), int_arg("start", 1), int_arg("len", 40)
local VERBOSE = A.verbose == "1"
local SLOW = tonumber(A.slow or "60") -- seconds one call may take before it counts as a hang
-- cap=1: the program runs under a memory cap (activeshell -m MB): calls then
-- also run with the memory filled to a few chunks short of it (HOGGED)
local CAP = A.cap == "1"

------------------------------------------------------------------------
-- the generator: a program's text from (seed, program)
------------------------------------------------------------------------
local rs
local function rnd() -- xorshift64
  rs = rs ~ (rs << 13); rs = rs ~ (rs >> 7); rs = rs ~ (rs << 17)
  return rs
end
local function R(n) return (rnd() >> 11) % n + 1 end -- 1..n
local function chance(p) return (rnd() >> 11) / 2 ^ 53 < p end
local function pick(t) return t[R(#t)] end

local NUM = {"(0/0)", "math.huge", "-math.huge", "(-0.0)", "0", "-1", "1e308", "-1e308", "5e-324", "1e-300",
  "2^53", "(2^53 + 1)", "2^63", "math.maxinteger", "math.mininteger", "0.5", "1e-12", "2^31", "2^32",
  "-2^31", "1e15", "1", "2", "3", "7", "1.5", "-0.5", "(1 << 62)", "2^-1022", "2^1023"}
local STR = {'""', '"a\\0b"', '"exact"', '"chord"', '"none"', '"axial"', '"curvature"', '"length"', '"strain"',
  '"tension"', '"lat"', '"long"', '"after_step"', '"before_force"', "LONGSTR", '"\\r\\1\\127"', '"1e3"', '"nan"',
  '"exp"', '"bs32"', '"dopri5"', '"circle"', '"ring"', '"x y"', '"%s%n"', '"auto"', '"full"', '"block"'}
local OTHER = {"nil", "true", "false", "{}", "BIG", "SELF", "TRAP", "CLOSER", "function() end", "F", "SH1()",
  "VIEW()", "coroutine.create(function() end)", "{1, 2, 3}", "{0/0, 0, 0}", "{1e308, 1e308, 1e308}", "io.stdout",
  "{{}}", "{x = 1}", "setmetatable({}, {__index = function() return 0/0 end})"}
local INTEGRATORS = {}
for _, m in ipairs(core.integrators) do INTEGRATORS[#INTEGRATORS + 1] = ('"%s"'):format(m.name) end

local function num() return pick(NUM) end
local function any()
  local c = R(10)
  if c <= 4 then return num() elseif c <= 7 then return pick(STR) else return pick(OTHER) end
end
-- a plausible value (mostly), else a hostile one of any type
local function val(good, p)
  if chance(p or 0.75) then return good() end
  return any()
end
local function small_int(a, b) return tostring(a + R(b - a + 1) - 1) end
local function small_pos() return pick {"0.01", "0.1", "1", "0.001", "0.5", "2", "1e-4", "5"} end
-- a period, now and then one whose count of marks or next mark overflows
-- a double once t is far (GOOD.t's 1e10; far_mark, src/run/triggers.c)
local function period_val() return chance(0.1) and pick {"1e-300", "1e308"} or small_pos() end

local gen_stmt -- forward
local depth = 0

-- the text of a shell expression: one of the program's (S[k] may be nil or
-- freed: SHK picks another then), or the running shell inside a callback
local function shexpr(own)
  if own and chance(0.7) then return own end
  if chance(0.04) then return "F" end
  return ("SHK(%d)"):format(R(4))
end

-- a callback's function: its body runs a few calls (each protected) on
-- the first firings and now and then after, and its tail may stop the run,
-- raise, yield or close
local function gen_fn(kind)
  local own = "s"
  local body = {}
  if depth < 2 then
    depth = depth + 1
    for _ = 1, R(3) do body[#body + 1] = gen_stmt(own) end
    depth = depth - 1
  end
  local tails = {"", "", "", "if n > 4 then return true end", "if n == 3 then error('fuzz: raised by a callback') end",
    "if n == 2 then error(FZ) end", "if n == 2 then error() end", "if n == 2 then coroutine.yield() end",
    "if n == 3 then collectgarbage() end", "if n == 2 then CLOSE(s) end", "return 0",
    "if n == 2 then error(setmetatable({}, {__tostring = function() error('fuzz: tostring raised') end})) end",
    "if n == 2 then error(setmetatable({}, {__tostring = function() return 'fuzz: two\\nlines' end})) end",
    "if n % 5 == 0 then return n end", "if n == 2 then s.dt = " .. num() .. " end"}
  local tail = pick(tails)
  if kind == "watch" and chance(0.5) then -- the springs that crossed, written
    body[#body + 1] = pick {"C(0, 53, function() return SETV(s, 'K', type(a1) == 'table' and a1[1] or 1, " .. pick {"0.05", "0", "1e300", "5"} .. ") end)",
      "C(0, 53, function() return SETV(s, 'l0', type(a1) == 'table' and a1[#a1] or 1, " .. pick {"0.05", "1e-300", "7"} .. ") end)",
      "C(0, 53, function() return type(a1) == 'table' and s:remove(ID[1] or 0) end)"}
  end
  if kind == "when" then tail = pick {"return n % 2 == 0", "return true", "return nil", "error('fuzz: when raised')",
    "return 0/0", "if n == 2 then coroutine.yield() end return true"} end
  return ("(function() local n = 0 return function(s, a1, a2, a3) n = n + 1 if n <= 2 or n %% 11 == 0 then %s end %s end end)()")
    :format(table.concat(body, " "), tail)
end

local function gen_trigger(d)
  d = d or 0
  local t = {}
  local keys = {"every", "phase", "period", "t0", "at", "after", "before", "when", "all", "any", "never", "name", "needs"}
  for _ = 1, R(3) - 1 do
    local k = pick(keys)
    if k == "every" then t[#t + 1] = "every = " .. val(function() return small_int(1, 5) end)
    elseif k == "phase" then t[#t + 1] = "phase = " .. val(function() return small_int(0, 3) end)
    elseif k == "period" then t[#t + 1] = "period = " .. val(period_val)
    elseif k == "t0" or k == "at" or k == "after" or k == "before" then t[#t + 1] = k .. " = " .. val(small_pos)
    elseif k == "when" then t[#t + 1] = "when = " .. (chance(0.8) and gen_fn("when") or any())
    elseif k == "name" then t[#t + 1] = "name = " .. val(function() return '"h' .. R(9) .. '"' end)
    elseif k == "needs" then t[#t + 1] = "needs = " .. val(function() return pick {'{"curvature"}', '{"forces"}', '{"geometry"}', '{"curvature", "forces"}'} end)
    elseif d < 3 then
      local parts = {}
      for _ = 1, R(3) - 1 do parts[#parts + 1] = chance(0.9) and gen_trigger(d + 1) or any() end
      t[#t + 1] = k .. " = {" .. table.concat(parts, ", ") .. "}"
    end
  end
  if chance(0.05) then t[#t + 1] = "[" .. any() .. "] = " .. any() end
  if chance(0.03) then return pick {"TRAP", "CLOSER", "SELF", "BIG"} end
  return "{" .. table.concat(t, ", ") .. "}"
end

local function opts(spec, p)
  local t = {}
  local keys = {}
  for k in pairs(spec) do keys[#keys + 1] = k end
  table.sort(keys) -- pairs' order is not the same from one process to the next: the draws' is
  for _, k in ipairs(keys) do if chance(0.5) then t[#t + 1] = k .. " = " .. val(spec[k], p) end end
  if p ~= 1 and chance(0.04) then t[#t + 1] = '["' .. pick {"bogus", "tmaxx", "x"} .. '"] = 1' end
  if p ~= 1 and chance(0.03) then return pick {"TRAP", "CLOSER", "nil", "42"} end
  return "{" .. table.concat(t, ", ") .. "}"
end

local function globe_opts(first)
  if first or chance(0.85) then -- small shells, valid sizes, mostly
    return opts({ntheta = function() return small_int(3, 8) end, nphi = function() return tostring(2 * R(6) + 2) end,
      dt = function() return pick {"0.01", "0.001", "0.05"} end, zeta = function() return pick {"0", "6", "1"} end,
      m = function() return pick {"1", "0.5"} end, integrator = function() return pick(INTEGRATORS) end,
      threads = function() return pick {"1", "2", "3"} end, angle = function() return pick {'"exact"', '"chord"'} end,
      fix_drift = function() return pick {"true", "false"} end, symmetry = function() return pick {'"none"', '"axial"'} end,
      R = function() return pick {"9", "1", "0.5"} end}, first and 1 or 0.95)
  end
  return pick {"{ntheta = 2000, nphi = 4, dt = 0.01}", "{ntheta = 3, nphi = 4000, dt = 0.01}", "{ntheta = 3, nphi = 4}",
    "{ntheta = 2001}", "{nphi = 4002}", "{nphi = 5}", "{ntheta = 3.5}", "{R = 1e-30}", "{R = 1e30}", "{R = 1e-31}",
    "{dt = 5e-324}", "{dt = 1e300}", "{m = 1e-300}", "{zeta = 1e308}", "{ntheta = 4, nphi = 4, symmetry = 'axial', integrator = 'dopri5'}",
    "{threads = 256, ntheta = 4, nphi = 4}", "{threads = 257}", "{ntheta = " .. num() .. "}", "{nphi = " .. num() .. "}",
    "{dt = " .. num() .. "}", "{R = " .. num() .. "}", "{zeta = " .. num() .. "}", "{integrator = " .. any() .. "}", any()}
end

local FIELDS_RW = {"t", "pressure", "dt", "zeta", "m", "integrator", "fix_drift", "angle", "exact_angle", "pole", "symmetry",
  "threads", "watch_bound", "vtol", "settle", "rtol", "atol"}
local FIELDS_RO = {"steps", "nv", "ns", "nrings", "nphi", "ntheta", "R", "nquad", "ntri", "npolar", "force_evals",
  "last_switch", "south", "north"}
local VIEWS = {"x", "v", "force", "K", "l0", "K0", "curvature", "length", "strain", "tension", "kind", "circle", "index", "theta0", "a", "b"}
local GOOD = {
  t = function() return pick {"0", "1", "100", "-1", "1e10"} end, pressure = function() return pick {"0.05", "0", "-0.1", "1"} end,
  dt = function() return pick {"0.01", "0.001", "0.1"} end, zeta = function() return pick {"6", "0", "1"} end,
  m = function() return pick {"1", "2"} end, integrator = function() return pick(INTEGRATORS) end,
  fix_drift = function() return pick {"true", "false"} end, angle = function() return pick {'"exact"', '"chord"'} end,
  exact_angle = function() return pick {"true", "false"} end, pole = function() return pick {'"circle"', '"ring"'} end,
  symmetry = function() return pick {'"none"', '"axial"'} end, threads = function() return pick {"1", "2", "3"} end,
  watch_bound = function() return pick {"true", "false"} end, vtol = function() return pick {"1e-6", "1e-3"} end,
  settle = function() return pick {"0", "5"} end, rtol = function() return pick {"1e-6", "1e-3"} end,
  atol = function() return pick {"1e-9", "1e-6"} end}
local OBS = {"area", "volume", "aspect", "pole_distance", "equatorial_radius", "max_speed", "max_force", "shape_speed", "drift",
  "net_force", "kinetic_energy", "spring_energy", "asymmetry", "stable_dt", "hash", "stats", "fractions", "observe", "chatter",
  "switch_counts", "mark_velocity_full", "reset_K", "pending_hooks", "restore_watches", "numerics"}
local PATHS = {"P(1)", "P(2)", "P(3)", "P('cut')", "P('junk')", "P('missing')", "DIRP()", '"/dev/full"', '"/dev/null"',
  'P("a\\0b")', '""', "P('fifo')", "P(string.rep('d', 300))"}

local function index()
  return pick {"1", "2", "0", "-1", "N(sx)", "N(sx) + 1", "math.maxinteger", "math.mininteger", "(0/0)", "1.5", "2^53",
    "'1'", "nil", "R(N(sx))", "R(N(sx))", "R(N(sx))", "true"}
end

-- one call, as the text of a function returning its results; sx is the shell
local CALLS
CALLS = {
  function(sx) return ("%s:step(%s)"):format(sx, val(function() return small_int(0, 30) end)) end,
  function(sx)
    return ("%s:run(%s)"):format(sx, opts {tmax = function() return pick {"T(" .. sx .. ", 0.2)", "T(" .. sx .. ", 1)", "0", "-1"} end,
      duration = small_pos, max_steps = function() return small_int(0, 200) end, steady = function() return pick {"true", "false"} end,
      vtol = function() return pick {"1e-6", "1"} end, settle = function() return pick {"0", "5"} end,
      check_every = function() return small_int(1, 20) end})
  end,
  function(sx) return ("%s:run{max_steps = %s, steady = false}"):format(sx, small_int(1, 100)) end,
  function(sx) return ("ADD(%s:on(%s, %s, %s))"):format(sx, val(function() return pick {'"after_step"', '"before_force"'} end, 0.9),
    chance(0.9) and gen_fn("hook") or any(), chance(0.8) and gen_trigger() or any()) end,
  function(sx)
    local o = opts {quantity = function() return pick {'"curvature"', '"length"', '"strain"', '"tension"'} end,
      initial = function() return pick {"true", "false"} end, every = function() return small_int(1, 4) end,
      period = period_val, name = function() return '"w' .. R(9) .. '"' end}
    if o:sub(1, 1) == "{" then -- a threshold and a function, mostly
      local thr = val(function() return pick {"0.2", "0", "0.05", "1", "-1", "1e300", "0.1"} end, chance(0.9) and 1 or 0)
      local fn = chance(0.95) and gen_fn("watch") or any()
      o = ("{threshold = %s, fn = %s, %s"):format(thr, fn, o:sub(2))
    end
    return ("ADD(%s:watch(%s))"):format(sx, o)
  end,
  function(sx) return ("%s:remove(%s)"):format(sx, val(function() return ("ID[%d]"):format(R(3)) end, 0.9)) end,
  function(sx) return ("%s:remove(%s)"):format(sx, pick {"ID[1] + 2^32", "ID[1] + (1 << 32)", "-1", "0", "math.maxinteger", "1.5", "(0/0)", "'x'"}) end,
  function(sx) return ("%s:%s()"):format(sx, pick(OBS)) end,
  function(sx) return ("%s:%s(%s)"):format(sx, pick(OBS), any()) end,
  function(sx) return ("%s.%s"):format(sx, pick(FIELDS_RW)) end,
  function(sx) return ("%s.%s"):format(sx, pick(FIELDS_RO)) end,
  function(sx) local f = pick(FIELDS_RW); return ("SET(%s, %q, %s)"):format(sx, f, val(GOOD[f], 0.6)) end,
  function(sx) return ("SET(%s, %s, %s)"):format(sx, pick {'"steps"', '"nv"', '"bogus"', '"dtt"', '"x"', "1", "true"}, any()) end,
  function(sx) local v = pick(VIEWS); return ("%s.%s[%s]"):format(sx, v, (index():gsub("sx", sx))) end,
  function(sx) local v = pick(VIEWS); return ("#%s.%s, tostring(%s.%s)"):format(sx, v, sx, v) end,
  function(sx)
    local v = pick {"x", "v", "K", "l0", "K0", "x", "K", "curvature", "kind"}
    local good = (v == "x" or v == "v") and function() return pick {"{1, 2, 3}", "{0, 0, 0}", "{1e-300, 0, 9}", "{0/0, 0, 0}", "{1, 2}", "{1, 2, 3, 4}", "{'1', 2, 3}"} end
      or function() return pick {"0", "1", "0.05", "5", "-1", "(0/0)", "1e308", "math.huge"} end
    return ("SETV(%s, %q, %s, %s)"):format(sx, v, (index():gsub("sx", sx)), val(good, 0.8))
  end,
  function(sx) return ("SCAN(%s.%s)"):format(sx, pick(VIEWS)) end,
  function(sx) return ("%s:fraction(%s)"):format(sx, val(function() return pick {'"lat"', '"long"'} end)) end,
  function(sx) return ("%s:spectrum(%s, %s)"):format(sx, val(function() return pick {'"lat"', '"long"'} end), val(function() return "1" end, 0.5)) end,
  function(sx) return ("%s:position(%s)"):format(sx, (index():gsub("sx", sx))) end,
  function(sx) return ("%s:time_reached(%s%s)"):format(sx, val(small_pos), chance(0.5) and ", " .. val(small_pos) or "") end,
  function(sx)
    return ("%s:numerics(%s)"):format(sx, opts {rtol = function() return pick {"1e-6", "1e-3"} end, atol = function() return pick {"1e-9", "1e-6"} end,
      hmax = function() return pick {"0.1", "1", "0"} end, locate = function() return pick {"true", "false"} end,
      event_tol = function() return pick {"1e-9", "1e-3"} end, samples = function() return small_int(1, 20) end,
      chatter_dt = function() return pick {"0", "0.1"} end})
  end,
  function(sx) -- max_iter always bounded (FIRE calls no callback: the watchdog cannot stop it; the default 10^6 is long)
    local it = chance(0.85) and small_int(1, 300) or pick {"0", "-1", "(0/0)", "1.5", "'x'", "1e16", "math.huge", "{}"}
    return ("%s:relax{max_iter = %s, ftol = %s}"):format(sx, it, val(function() return pick {"1e-3", "1e-6", "1"} end))
  end,
  function(sx) return ("STAB(%s, %s)"):format(sx, opts {method = function() return pick {'"auto"', '"full"', '"block"'} end,
    tol = function() return pick {"1e-8", "1e-3"} end, sym_tol = function() return pick {"1e-8", "1e-3"} end,
    vector = function() return pick {"true", "false"} end}) end,
  function(sx) return ("%s:nudge(%s, %s)"):format(sx, val(function() return "FIELD(" .. sx .. ")" end), val(function() return pick {"1e-3", "0", "-1e-2"} end)) end,
  function(sx) return ("SH(%s:clone())"):format(sx) end,
  function(sx) return ("%s:set_budget(%s)"):format(sx, val(function() return pick {"0", "100000", "50", "2^31 - 1"} end)) end,
  function(sx) return ("%s:save(%s%s)"):format(sx, pick {"P(1)", "P(2)", "P(3)", "P(1)", "P(2)", "P(3)", "P(1)", "P(2)", "P(3)", "P('fifo')",
    '"/dev/full"', 'P("a\\0b")', '""', "DIRP()", "P(string.rep('d', 300))", "{}", "nil"}, chance(0.7) and "" or ", " .. any()) end,
  function(sx) return ("SH(shell.load(%s))"):format(chance(0.6) and ("SAVED(%s)"):format(sx) or pick(PATHS)) end,
  function(sx) return ("CUT(%s, %s)"):format(pick {"P(1)", "P(2)", "P(3)"}, pick {"0", "1", "7", "64", "200", "-5", "-1", "1000"}) end,
  function(sx) return ("FLIP(%s, %s)"):format(pick {"P(1)", "P(2)", "P(3)"}, small_int(1, 400)) end,
  function(sx) return ("shell.checkpoint.save(%s, %s, RULES(%s))"):format(sx, pick {"P(1)", "P(2)", "P(3)", "P('junk')"}, sx) end,
  function(sx) return ("SH(shell.checkpoint.load(%s, {%s}))"):format(chance(0.6) and ("SAVED(%s)"):format(sx) or pick(PATHS), chance(0.5) and "shell.models.model1{}" or "") end,
  function(sx) return ("HANDLE(shell.checkpoint.every(%s, %s, %s, {}))"):format(sx, val(function() return small_int(1, 20) end), pick {"P(4)", "P(5)"}) end,
  function(sx) return ("UNHANDLE(%d)"):format(R(3)) end,
  function(sx) return ("%s:export(%s)"):format(sx, pick {"P('n.npz')", "P(1)", '"/dev/full"', 'P("a\\0b")', "DIRP()"}) end,
  function(sx) return ("%s:write_vtk(%s, %s)"):format(sx, pick {"P('v.vtp')", '"/dev/full"', 'P("a\\0b")', "DIRP()"},
    opts {faces = function() return pick {"false", "P('f.vtp')", "true"} end, format = function() return pick {'"ascii"', '"binary"'} end,
      mode = function() return "FIELD(" .. sx .. ")" end}) end,
  function(sx) return ("RULE(%s, %q, %s)"):format(sx, pick {"model1", "model2", "model3", "threshold", "none"},
    opts {chi_c = function() return pick {"0.05", "0.2", "0"} end, K_low = function() return pick {"0.05", "0.2"} end,
      band = function() return pick {"0", "0.01"} end}) end,
  function(sx) return ("PROTO(%s, %s)"):format(sx, pick {"shell.protocol.constant(" .. val(small_pos) .. ")",
    "shell.protocol.step(" .. val(small_pos) .. ", " .. val(small_pos) .. ")",
    "shell.protocol.ramp{t0 = 0, t1 = " .. val(small_pos) .. ", p0 = 0, p1 = " .. val(small_pos) .. "}",
    "shell.stop.when(function(s) return s.steps > 5 end, " .. val(function() return small_int(1, 5) end) .. ")",
    "shell.stop.stationary{window = " .. val(small_pos) .. ", wtol = " .. val(small_pos) .. "}"}) end,
  function(sx) return ("CLOSE(%s)"):format(sx) end,
  function(sx) return ("DROP(%d)"):format(R(4)) end,
  function() return pick {"collectgarbage()", 'collectgarbage("step")', "shell.interrupt(true)", "shell.interrupt(false)"} end,
  function() return ("core.on_run(%s)"):format(pick {"nil", "nil", gen_fn("observer"), "OBSERVER(" .. gen_fn("close") .. ")", any()}) end,
  function() return ("SH(shell.globe(%s))"):format(globe_opts()) end,
  function(sx) return ("tostring(%s)"):format(sx) end,
  function(sx) return ("shell.checkpoint.decode(shell.checkpoint.encode(%s))"):format(any()) end,
  function(sx) return ("shell.checkpoint.decode(%s)"):format(pick {"''", "'\\0\\0\\0'", "string.rep('z', 64)", "LONGSTR", any()}) end,
  function(sx) return ("shell.vtk.write_pvd(P('s.pvd'), %s)"):format(pick {"{{t = 0, file = 'a.vtp'}}", "{}", "{{t = 0/0, file = 'a'}}", "{{t = 1}}", any()}) end,
  function(sx) return ("SERIES(%s, %s)"):format(sx, val(function() return small_pos() end)) end,
  function(sx) -- another call inside a coroutine: a callback's yield there meets the C boundary
    local k = pick {1, 2, 3, 4, 5, 8, 12, 16, 23, 24, 27, 41}
    return ("CO(function() return %s end)"):format(CALLS[k](sx))
  end,
  function(sx) -- another call with the memory filled close to the cap (cap=1; else as it is)
    local k = pick {1, 2, 3, 4, 5, 8, 12, 16, 17, 22, 23, 24, 25, 26, 28, 29, 31, 32, 33, 36, 37, 38, 44, 46}
    return ("HOGGED(function() return %s end)"):format(CALLS[k](sx))
  end,
  function(sx) -- hooks and watches, saved in their run, loaded, installed again the same, run on (their states restored)
    local point = pick {'"after_step"', '"before_force"'}
    local trig, fn = chance(0.9) and gen_trigger() or "nil", gen_fn("hook")
    local w = ("{threshold = %s, fn = %s, initial = %s%s}"):format(pick {"0.2", "0.05", "0.12"}, gen_fn("watch"),
      pick {"true", "false"}, chance(0.5) and ", every = " .. small_int(1, 3) or "")
    return ("RELOAD(%s, function(s) ADD(s:on(%s, %s, %s)) ADD(s:watch(%s)) end, %s, %s)"):format(sx, point, fn, trig, w,
      small_int(1, 12), pick {"P(6)", "P(6)", "P('junk')"})
  end,
  function() -- a view of a shell closed after it was taken
    return pick {"FV[1]", "#FV", "tostring(FV)", "SETV(FVS, 'x', 1, {1, 2, 3})", "SCAN(FV)", "FK[1]", "SETV(FVS, 'K', 1, 2)"}
  end,
}
-- the draws' weights: steps, runs, hooks and watches more often
local WEIGHTS = {8, 8, 6, 7, 5, 4, 2, 5, 3, 3, 2, 6, 2, 4, 2, 5, 2, 1, 1, 2, 1, 2, 2, 1, 2, 2, 1, 3, 3, 1, 1, 2, 2, 2, 1, 1, 1, 3, 2, 2, 2, 2, 2, 2, 3, 1, 1, 1, 1, 3, 4, 4, 1}
assert(#WEIGHTS == #CALLS, "fuzz_api: a weight for each kind of call")
if CAP then WEIGHTS[#WEIGHTS - 2] = 60 end -- under a cap, most calls run with the memory filled
local TOTAL = 0
for _, w in ipairs(WEIGHTS) do TOTAL = TOTAL + w end
local function draw_call()
  local r = R(TOTAL)
  for i, w in ipairs(WEIGHTS) do
    if r <= w then return i end
    r = r - w
  end
end

local site = 0
function gen_stmt(own)
  site = site + 1
  local k = draw_call()
  local sx = shexpr(own)
  return ("C(%d, %d, function() return %s end)"):format(site, k, CALLS[k](sx))
end

local function gen_program(seed, prog)
  rs = (seed * 0x9E3779B97F4A7C15) ~ (prog * 0xBF58476D1CE4E5B9) ~ 0x94D049BB133111EB
  if rs == 0 then rs = 1 end
  for _ = 1, 4 do rnd() end
  site, depth = 0, 0
  local lines = {("-- fuzz_api seed=%d program=%d"):format(seed, prog)}
  for i = 1, R(3) do lines[#lines + 1] = ("C(0, 0, function() return SH(shell.globe(%s)) end)"):format(globe_opts(i == 1)) end
  for _ = 1, LEN do lines[#lines + 1] = gen_stmt(nil) end
  return table.concat(lines, "\n") .. "\n"
end

------------------------------------------------------------------------
-- the runner: the helpers a program calls, and the oracle
------------------------------------------------------------------------
local stats = {calls = 0, ok = 0, raised = 0, slow = 0, programs = 0, failures = 0, skipped = 0}
local per_kind = {}
local failures = {}
local current = {}

local function fail(what)
  stats.failures = stats.failures + 1
  failures[#failures + 1] = ("seed=%d program=%d: %s"):format(current.seed or -1, current.prog or -1, what)
  io.stderr:write("fuzz_api: FAIL seed=" .. tostring(current.seed) .. " program=" .. tostring(current.prog) .. ": " .. what .. "\n")
end

-- the message of an error value: nil for the program's own objects
local function message_of(e)
  if type(e) == "string" then return e end
  if type(e) == "table" then
    if rawget(e, "fuzz") then return nil end
    local mt = getmetatable(e)
    if mt and mt.__tostring then
      local ok, m = pcall(tostring, e)
      if ok and type(m) == "string" and m:find("^fuzz: ") then return nil end -- the program's own
      if ok then return m end
      if type(m) == "string" and m:find("fuzz: tostring raised", 1, true) then return nil end
      return "<an error object whose __tostring raised>"
    end
    if type(e.message) == "string" then return e.message end
    return nil -- a table the program raised from a callback (error(FZ) or error(setmetatable(...))) comes back as it was
  end
  if e == nil then return nil end -- error() from a callback: raised as it was
  return "<" .. type(e) .. " error value>"
end

local function check_message(where, e)
  local m = message_of(e)
  if m == nil then return end
  if m:find("fuzz: ", 1, true) then return end -- a callback's own raise, wrapped by the run
  local head = m:match("^(.-)\nstack traceback:") or m
  if head:find("\n", 1, true) then fail(where .. ": an error of more than one line: " .. ("%q"):format(m:sub(1, 400))) end
  local said = head:gsub("^[^\n]-:%d+: ", ""):gsub("^%s+", "")
  if said == "" then fail(where .. ": an error that says nothing: " .. ("%q"):format(m)) end
  -- the library's own code failing on a value it was given (it promises a usage error)
  local lib = head:match("lua/activeshell/[%w_]+%.lua:%d+: attempt to [^\n]*") or head:match("lua/activeshell/[%w_]+%.lua:%d+: bad argument[^\n]*")
  if lib then fail(where .. ": the library failed with a Lua error of its own: " .. lib) end
  -- an argument named by a stack slot (luaL_check* on a field read onto the stack): it names no option
  local slot = head:match("bad argument #%-%d+[^\n]*") or head:match("bad argument #0[^\n]*")
  if slot then fail(where .. ": an error naming a stack slot, not the argument or option: " .. slot) end
  if head:find("C stack overflow", 1, true) or head:find("stack overflow", 1, true) then
    fail(where .. ": a stack overflow: " .. head:sub(1, 200))
  end
end

local now = shell.now
local T0, WDN, INNER = now(), 0, 0
local call_depth = 0

local function new_env(dir)
  local E = setmetatable({}, {__index = _G})
  local S, ID, HANDLES, RULESET = {}, {}, {}, {}
  E.shell, E.core, E.S, E.ID = shell, core, S, ID
  E.LONGSTR = string.rep("long", CAP and 2500 or 25000)
  local big = {}
  for i = 1, CAP and 3000 or 100000 do big[i] = i end
  E.BIG = big
  local selft = {}
  selft[1], selft.t, selft.all = selft, selft, {selft}
  E.SELF = selft
  E.TRAP = setmetatable({}, {__index = function() error("fuzz: trap __index") end, __len = function() error("fuzz: trap __len") end,
    __pairs = function() error("fuzz: trap __pairs") end})
  E.FZ = {fuzz = true}
  E.N = function(s) local ok, n = pcall(function() return s.nv end); return ok and n or 3 end
  E.R = function(n) return type(n) == "number" and n >= 1 and R(math.floor(n)) or 1 end
  E.T = function(s, d) local ok, t = pcall(function() return s.t end); return (ok and t or 0) + d end
  -- a freed shell
  do
    local f = shell.globe {ntheta = 3, nphi = 4}
    do local y <close> = f end
    E.F = f
  end
  local function close(s) do local y <close> = s end end
  do -- views of a shell closed after they were taken (FVS: a table holding them as fields)
    local g = shell.globe {ntheta = 3, nphi = 4}
    E.FV, E.FK = g.x, g.K
    E.FVS = {x = g.x, K = g.K}
    close(g)
  end
  function E.HOGGED(f)
    if not CAP then return f() end
    local hog, chunk = {}, 1 << 16
    pcall(function() while true do hog[#hog + 1] = string.rep("h", chunk - 32) .. #hog end end)
    for _ = 1, R(6) - 1 do hog[#hog] = nil end -- the room the call has: 0 to 5 chunks
    if R(2) == 1 then pcall(function() while true do hog[#hog + 1] = string.rep("s", 999) .. #hog end end) end -- or less
    collectgarbage()
    local r = table.pack(pcall(f))
    hog = nil
    collectgarbage()
    if not r[1] then error(r[2], 0) end
    return table.unpack(r, 2, r.n)
  end
  -- install (the same text twice: the same shapes and names), run, save, load, install again, run on
  function E.RELOAD(s, install, n, path)
    install(s)
    s:step(n)
    s:save(E.P(6))
    if path ~= E.P(6) then E.FLIP(E.P(6), n * 37) end
    local s2 = E.SH(shell.load(path))
    install(s2)
    local pending = s2:pending_hooks()
    return s2:step(n), pending, s2:hash() == s:hash()
  end
  function E.CO(f)
    local co = coroutine.create(f)
    local r = table.pack(coroutine.resume(co))
    if not r[1] then error(r[2], 0) end
    return table.unpack(r, 2, r.n)
  end
  E.CLOSE = close
  E.CLOSER = setmetatable({}, {__index = function() for _, s in pairs(S) do pcall(close, s) break end return nil end})
  local function watchdog(s)
    s:on("after_step", function() WDN = WDN + 1; if WDN > 300 or now() - T0 > 3 then return true end end, {every = 16, name = "watchdog"})
  end
  function E.SH(s, ...)
    if type(s) == "userdata" then
      pcall(watchdog, s)
      S[#S + 1] = s
      if #S > 6 then table.remove(S, 1) end
    end
    return s, ...
  end
  local function live(s) return s and pcall(function() return s.t end) end
  function E.SHK(k) -- shell k, or (mostly) another live one when it is gone or freed
    if S[k] and (live(S[k]) or R(5) == 1) then return S[k] end
    for i = #S, 1, -1 do if live(S[i]) then return S[i] end end
    return S[k] or E.F
  end
  E.SH1 = function() return E.SHK(1) end
  E.VIEW = function() local ok, v = pcall(function() return E.SHK(1).x end); return ok and v or {} end
  function E.ADD(id, ...)
    if math.type(id) == "integer" then table.insert(ID, 1, id); if #ID > 8 then ID[#ID] = nil end end
    return id, ...
  end
  function E.SET(s, k, v) s[k] = v end
  function E.SETV(s, view, i, v) local w = s[view]; w[i] = v end
  function E.SCAN(v) local n = 0; for _, x in ipairs(v) do n = n + 1 end; return n, tostring(v), #v end
  local stabs = 0
  function E.STAB(s, o) -- small shells, a few per program (a dense eigenproblem each)
    stabs = stabs + 1
    if E.N(s) > 150 or stabs > 12 then return "skipped" end
    return s:stability(o)
  end
  function E.FIELD(s)
    local n = E.N(s)
    if n > 20000 then return {} end
    local f = {}
    for i = 1, n do f[i] = {math.sin(i), math.cos(3 * i), math.sin(7 * i)} end
    return f
  end
  E.P = function(k) return dir .. "/f" .. tostring(k) end
  os.execute("mkfifo " .. util.quote(E.P("fifo")) .. " 2>/dev/null")
  -- a checkpoint of shell s just saved (its watches' and hooks' states in it), or where one was
  function E.SAVED(s) local p = E.P(R(3)); pcall(function() s:save(p) end); return p end
  E.DIRP = function() return dir end
  -- a checkpoint cut to n bytes (n < 0: n bytes off its end) into P('cut'), and one with a byte changed into P('junk')
  function E.CUT(path, n)
    local f = io.open(path, "rb"); if not f then return nil end
    local b = f:read("a"); f:close()
    b = n >= 0 and b:sub(1, n) or b:sub(1, #b + n)
    local g = assert(io.open(E.P("cut"), "wb")); g:write(b); g:close()
    return #b
  end
  function E.FLIP(path, at)
    local f = io.open(path, "rb"); if not f then return nil end
    local b = f:read("a"); f:close()
    if #b == 0 then return nil end
    at = (at - 1) % #b + 1
    b = b:sub(1, at - 1) .. string.char((b:byte(at) + 1 + at % 200) % 256) .. b:sub(at + 1)
    local g = assert(io.open(E.P("junk"), "wb")); g:write(b); g:close()
    return at
  end
  function E.RULES(s) return RULESET[s] or {} end
  function E.RULE(s, name, o)
    local r = shell.models[name](o)
    r:install(s)
    RULESET[s] = RULESET[s] or {}
    table.insert(RULESET[s], r)
    return r
  end
  function E.PROTO(s, p) return p:install(s) end
  function E.HANDLE(id, h, ...)
    E.ADD(id)
    if h then HANDLES[#HANDLES + 1] = h end
    return id, h, ...
  end
  function E.UNHANDLE(k) local h = HANDLES[k]; if h then HANDLES[k] = false; return h:remove() end end
  function E.SERIES(s, period) local se = shell.vtk.series(s, E.P("ser/s"), period); HANDLES[#HANDLES + 1] = se; return se end
  function E.DROP(k) S[k] = nil; collectgarbage() end
  function E.OBSERVER(close_fn) return function(s) return {close = close_fn} end end
  E.coroutine = coroutine
  -- one protected call: counted, timed, its error checked, the shells checked after it
  function E.C(site_no, kind, f)
    -- a top-level call is one the program's own lines make (a memory error
    -- inside this function, under a cap, could leave a depth count wrong)
    local okd, caller = pcall(debug.getinfo, 3, "f")
    local top = okd and caller and caller.func == E.MAIN or (not okd and call_depth == 0)
    if top then T0, WDN, INNER = now(), 0, 0 end
    -- callbacks that install callbacks can multiply their work: past a
    -- bound per top-level call their calls are skipped (the runs then end
    -- by the watchdog)
    if not top then
      INNER = INNER + 1
      if INNER > 3000 or now() - T0 > 4 then stats.skipped = stats.skipped + 1; return end
    end
    call_depth = call_depth + 1
    local t0 = now()
    local res = table.pack(pcall(f))
    call_depth = call_depth - 1
    local el = now() - t0
    stats.calls = stats.calls + 1
    local pk = per_kind[kind] or {ok = 0, raised = 0}
    per_kind[kind] = pk
    local where = ("call %d (kind %d)"):format(site_no, kind)
    if res[1] then
      stats.ok = stats.ok + 1
      pk.ok = pk.ok + 1
    else
      stats.raised = stats.raised + 1
      pk.raised = pk.raised + 1
      check_message(where, res[2])
      if VERBOSE then io.stderr:write(("  %s raised: %s\n"):format(where, tostring(message_of(res[2])):sub(1, 300))) end
    end
    if el > SLOW then stats.slow = stats.slow + 1; fail(("%s took %.1f s"):format(where, el)) end
    if top then -- every live shell still answers
      for i, s in pairs(S) do
        local ok, e = pcall(function() return s.t, s.nv, s:stats(), tostring(s), #s.x end)
        if not ok then
          local m = tostring(message_of(e))
          if not m:find("shell has been freed", 1, true) then fail(("%s: shell %d no longer answers: %s"):format(where, i, m)) end
        end
      end
    end
    return table.unpack(res, 2, res.n)
  end
  function E.finish()
    pcall(shell.interrupt, false)
    pcall(core.on_run, nil)
    for k, h in pairs(HANDLES) do if h then pcall(function() h:remove() end) end; HANDLES[k] = nil end
    for i, s in pairs(S) do -- the last word: every live shell steps or says why not in one line
      E.C(-1, -1, function() return s:step(1) end)
      E.C(-2, -2, function() return s:hash(), s:stats() end)
      S[i] = nil
    end
    collectgarbage()
  end
  return E
end

local function run_text(text, name)
  local dir <close> = util.temp_dir()
  local E = new_env(dir.path)
  local chunk, err = load(text, "=" .. name, "t", E)
  if not chunk then fail("the program does not compile: " .. err); return end
  E.MAIN = chunk
  local function raised_outside(what, ok, e)
    if ok then return end
    local m = message_of(e)
    if CAP and m and m:find("not enough memory", 1, true) then m = nil end -- the fuzzer's own bookkeeping, at the cap
    if m and not m:find("fuzz: ", 1, true) then fail(what .. " raised outside its calls: " .. tostring(m):sub(1, 300)) end
  end
  raised_outside("the program", pcall(chunk))
  -- the last word's own bookkeeping (E.C's tables and names) can meet the
  -- cap as the program's can: shells still live hold it there
  raised_outside("the program's finish", pcall(E.finish))
  -- the program's shells go before its folder's close, which needs room
  E, chunk = nil, nil
  collectgarbage()
  stats.programs = stats.programs + 1
end

if A.replay then
  local f = assert(io.open(A.replay, "rb"))
  local text = f:read("a")
  f:close()
  current = {seed = -1, prog = -1}
  run_text(text, A.replay)
else
  for prog = START, START + NPROG - 1 do
    current = {seed = SEED, prog = prog}
    local text = gen_program(SEED, prog)
    if A.print == "1" then io.write(text) end
    if A.keep then -- written before it runs: a crash leaves it for the harness
      local f = assert(io.open(A.keep, "wb"))
      f:write(text)
      f:close()
    end
    if A.print ~= "1" then
      local before = stats.failures
      run_text(text, ("fuzz[%d:%d]"):format(SEED, prog))
      if stats.failures > before then
        io.stderr:write(("fuzz_api: the failing program (seed=%d start=%d n=1 replays it):\n%s"):format(SEED, prog, text))
      end
    end
  end
end

if VERBOSE then
  local kinds = {}
  for k in pairs(per_kind) do kinds[#kinds + 1] = k end
  table.sort(kinds)
  for _, k in ipairs(kinds) do io.stderr:write(("  kind %d: %d ok, %d raised\n"):format(k, per_kind[k].ok, per_kind[k].raised)) end
end
print(("fuzz_api: seed=%d programs=%d calls=%d ok=%d raised=%d skipped=%d failures=%d"):format(SEED, stats.programs, stats.calls,
  stats.ok, stats.raised, stats.skipped, stats.failures))
if stats.failures > 0 then os.exit(1) end
