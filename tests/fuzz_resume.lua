-- The restart fuzzer: the promise that a run continued from its checkpoint
-- gives the bits of the run never stopped (README, docs/reliability.md
-- "Bitwise continuation from any step"), tested at random over the class.
-- Each case draws a model script (scripts/model1-3.lua, the examples that
-- take checkpoint= and resume=, examples/branches.lua's staircase) with
-- its pressure near and away from the critical ones, dt, the integrator,
-- angle=, symmetry=, fix_drift, locate, window=, the script's own
-- protocol arguments, t_on, checkpoint_every=, out=, record_prep and
-- prep=; or a script of its own (an "api" case: shell.globe with threads=,
-- a model's rule, shell.checkpoint.save and .load in another process).
-- It runs the case once uninterrupted, then again stopped at drawn moments
-- (SIGINT or SIGTERM at a random delay, SIGKILL at a random delay and a
-- resume from the last periodic checkpoint, or tmax cut and then
-- extended), in two or three parts, each continued with resume=.
--
-- The oracle, per case: each part's exit status that of its stop (130,
-- 143, 137, or 0 when the run ended first) and no traceback; the last
-- part's result line equal to the uninterrupted one's in every field but
-- wall_s (status, t, steps, force_evals, hash, A, ...), and its exit
-- status; out= (or branches.lua's series=) the uninterrupted rows, row by
-- row, none lost or doubled, with at most one more row at each split's
-- time (docs/models.md: "with the split's row when the split is off the
-- every marks"); a staircase's levels file the uninterrupted one's bytes.
--
--   ./activeshell tests/fuzz_resume.lua seed=N n=K [case=K] [as=./activeshell] [only=int|term|kill|tmax]
--       [kind=api|script] [script=NAME] [keep=DIR] [print=1]
local a = shell.args {
  seed = { 1, "the random seed" }, n = { 10, "cases" }, as = { "./activeshell", "the program under test" },
  keep = { "", "a folder for the failing cases' commands (kept there)" }, print = { 0, "1: print each case's commands" },
  only = { "", "draw only stops of this kind (int, term, kill, tmax)" },
  kind = { "", "draw only cases of this kind (script, api)" },
  script = { "", "draw only this script (model1, ramp, branches, ...)" },
  case = { 0, "run only this case of the seed (0: cases 1 to n)" },
}
local util = shell.util
local Q = util.quote
local now = require("activeshell.core").now
local R = math.random
local function pick(list) return list[R(#list)] end
local function chance(p) return R() < p end
local function uniform(lo, hi) return lo + (hi - lo) * R() end
if not util.is_file("scripts/model1.lua") then error("run from the repository's root") end
local function abs(p) return p:sub(1, 1) == "/" and p or (os.getenv("PWD") .. "/" .. p) end
local AS = a.as:find("/") and abs(a.as) or a.as
local MAX_THREADS = math.max(1, shell.max_threads())

-- ---- the draws ----
local INTEGRATORS = { "exp", "exp", "exp", "verlet", "euler", "gjf", "rk4", "bs32", "dopri5" }
local SLOW = { verlet = 2, euler = 2, gjf = 2, rk4 = 4 } -- (no grid-resident path: keep their runs short)

-- the script's own arguments, drawn; p near and away from its critical pressures
local SCRIPTS = {
  model1 = { file = "scripts/model1.lua", p = { 0.04, 0.05, 0.06, 0.064, 0.065, 0.066, 0.07, 0.077, 0.078, 0.079 } },
  model2 = { file = "scripts/model2.lua", p = { 0.05, 0.065, 0.07, 0.071, 0.0725, 0.075 },
    own = function(w) if chance(0.3) then w.band = pick { 0.001, 0.003 } end end },
  model3 = { file = "scripts/model3.lua", p = { 0.03, 0.05, 0.06, 0.07 },
    own = function(w) if chance(0.3) then w.band = pick { 0.001, 0.003 } end end },
  ramp = { file = "examples/ramp.lua", p = { 0.05, 0.065, 0.07 },
    own = function(w) w.ramp_time = pick { 20, 50, 200 } end },
  osmotic = { file = "examples/osmotic.lua", p = { 0.05, 0.07 } },
  delayed = { file = "examples/delayed.lua", p = { 0.05, 0.065 },
    own = function(w) w.tau = pick { 1, 5 } end },
  hysteresis = { file = "examples/hysteresis.lua", p = { 0.05, 0.065, 0.07 } },
  north = { file = "examples/north.lua", p = { 0.05, 0.07 } },
  band = { file = "examples/band.lua", p = { 0.05, 0.07 },
    own = function(w) w.half_width = pick { 20, 30 } end },
  cycle = { file = "examples/cycle.lua", p = { 0.05, 0.06 },
    own = function(w) w.hold = pick { 50, 100 }; w.T = pick { 50, 100, 150 }; w.p_top = pick { 0.065, 0.072 } end,
    span = function(w) return w.hold + 2 * w.T + 100 end },
  branches = { file = "examples/branches.lua", staircase = true,
    own = function(w)
      w.lo = pick { 0.06, 0.065 }; w.dp = pick { 0.0025, 0.005 }; w.hi = w.lo + w.dp * pick { 1, 2 }
      w.hold = pick { 100, 200, 400 }; w.model = pick { "model1", "model2", "model3" }
    end,
    span = function(w) return w.hold * 2 * (math.floor((w.hi - w.lo) / w.dp + 0.5) + 1) + 50 end },
}
local SCRIPT_NAMES = { "model1", "model1", "model1", "model2", "model2", "model3", "model3", "ramp", "osmotic",
  "delayed", "hysteresis", "north", "band", "cycle", "branches", "branches" }

-- a case of a model script: its arguments (w), drawn
local function draw_script_case(c)
  local name = a.script ~= "" and a.script or pick(SCRIPT_NAMES)
  local S = SCRIPTS[name] or error("no such script: " .. name)
  c.name, c.file = name, S.file
  local w = {}
  c.w = w
  w.dt = chance(0.8) and 1e-2 or 5e-3
  w.integrator = pick(INTEGRATORS)
  local slow = SLOW[w.integrator] or 1
  if chance(0.25) then w.angle = "chord" end
  -- (the symmetric path steps with a fixed step and locates nothing: refused otherwise)
  if chance(0.2) then w.locate = true
  elseif w.integrator ~= "bs32" and w.integrator ~= "dopri5" and chance(0.3) then w.symmetry = "axial" end
  if chance(0.2) then w.fix_drift = true end
  if name == "model3" and chance(0.5) then w.window = 50 end
  if not S.staircase then w.p = pick(S.p) end
  if S.own then S.own(w) end
  -- (a shorter preparation keeps the slow integrators' cases near a second)
  w.t_on = (slow > 1 or w.dt < 1e-2) and pick { 50, 100 } or pick { 50, 100, 500 }
  local span = S.span and S.span(w) or pick { 100, 300, 600, 1200 }
  if slow > 1 then span = math.min(span, pick { 100, 200, 300 }) end
  if w.symmetry == "axial" then span = span * 2 end
  w.tmax = w.t_on + span
  if chance(0.6) then
    if S.staircase then w.series = "o.csv"; if chance(0.7) then w.out = "levels.csv" end
    else w.out = "o.csv" end
    if chance(0.5) then w.every = pick { 0.5, 1, 2.5, 7 } end
    if chance(0.2) then w.record_prep = true end
  end
  if chance(0.2) then w.settle = pick { 2, 10 } end
  if chance(0.05) then w.stability = true end -- (its fields on the result line: the end state's spectrum)
  c.every = pick { 0, 0, 137, 1000, 5000, 20000 }
  c.prep = chance(0.15) -- a run makes prep= (its result the loading runs' too), the uninterrupted run and the first part load it
  c.ref_ckpt = chance(0.3) -- the uninterrupted run with checkpoint= too
end

-- a script of its own: its arguments, drawn
local API = [[
local shell = require "activeshell"
local a = shell.args { mode = { "full", "full, first or rest" }, ckpt = { "c.ckpt", "the checkpoint" },
  model = { "model1", "the rule" }, p = { 0.05, "p" }, dt = { 1e-2, "dt" }, integrator = { "exp", "integrator" },
  threads = { 1, "threads" }, threads2 = { 1, "the second part's threads" }, angle = { "exact", "angle" },
  fix_drift = { false, "fix_drift" }, symmetry = { "none", "symmetry" }, locate = { false, "locate" },
  t_on = { 100.0, "t_on" }, t1 = { 0.0, "the first part's tmax (0: tmax)" }, tmax = { 300.0, "tmax" } }
local rule = shell.models[a.model] { chi_c = 0.05 }
local s, reason, st
if a.mode == "rest" then
  s = shell.checkpoint.load(a.ckpt, { rule })
  s.threads = a.threads2
else
  s = shell.globe { dt = a.dt, integrator = a.integrator, threads = a.threads, angle = a.angle,
    fix_drift = a.fix_drift, symmetry = a.symmetry }
  s.pressure = 0.1
  if s:run { tmax = a.t_on, steady = false } == "interrupted" then os.exit(130) end -- (no file: nothing to go on from)
  rule:install(s)
  s.pressure = a.p
end
if a.locate then s:numerics { locate = true } end -- (not in the file: set again after a load)
reason, st = s:run { tmax = a.mode == "first" and a.t1 > 0 and a.t1 or a.tmax }
if a.mode == "first" then shell.checkpoint.save(s, a.ckpt, { rule }) end
shell.output.result(s, { stats = st, model = a.model, p = a.p })
if reason == "interrupted" then os.exit(130) end
]]
local function draw_api_case(c)
  c.name, c.api = "api", true
  local w = {}
  c.w = w
  w.model = pick { "model1", "model2", "model3" }
  w.p = pick { 0.05, 0.065, 0.07, 0.078 }
  w.dt = chance(0.8) and 1e-2 or 5e-3
  w.integrator = pick(INTEGRATORS)
  w.threads = R(1, math.min(2, MAX_THREADS)); w.threads2 = R(1, math.min(2, MAX_THREADS))
  if chance(0.25) then w.angle = "chord" end
  -- (the symmetric path steps with a fixed step and locates nothing: refused otherwise)
  if chance(0.2) then w.locate = true
  elseif w.integrator ~= "bs32" and w.integrator ~= "dopri5" and chance(0.3) then w.symmetry = "axial" end
  if chance(0.2) then w.fix_drift = true end
  w.t_on = pick { 50, 100 }
  -- (two threads on a machine whose cores are busy wait for each other at
  -- every pass: 30 times slower at 2 cores' load; kept to exp, short)
  if w.threads > 1 or w.threads2 > 1 then w.integrator, w.locate = "exp", nil end
  local costly = SLOW[w.integrator] or w.locate or w.threads > 1 or w.threads2 > 1
  w.tmax = w.t_on + (costly and pick { 50, 100 } or pick { 200, 500 })
end

-- ---- running a part ----
-- argv's words quoted; a signal sent after delay seconds; a hang killed at 120 s
local function run(dir, argv, sig)
  local cmd = {}
  for i, w in ipairs(argv) do cmd[i] = Q(w) end
  local send = ""
  if sig then
    send = ("sleep %.3f; /bin/kill -s %s $a 2>/dev/null; "):format(sig.delay, sig.name)
  end
  -- (env: a command run in the background by sh ignores SIGINT from its
  -- start, and so would the program until it sets its handlers)
  local sh = ("cd %s || exit 1; env --default-signal=INT,TERM %s > out 2> err & a=$!; (sleep 120; kill -KILL $a 2>/dev/null && echo > hang) "
    .. "> /dev/null 2>&1 & w=$!; %swait $a; echo $? > rc; kill $w 2>/dev/null; true")
    :format(Q(dir), table.concat(cmd, " "), send)
  local t0 = now()
  os.execute("sh -c " .. Q(sh) .. " < /dev/null 2> /dev/null")
  local wall = now() - t0
  local rc = tonumber(util.read_file(dir .. "/rc"):match("%d+"))
  if util.exists(dir .. "/hang") then rc = 124; os.remove(dir .. "/hang") end
  return rc, util.read_file(dir .. "/out"), util.read_file(dir .. "/err"), wall, table.concat(cmd, " ")
end

-- key=value words of a table, sorted (booleans as true; nil left out)
local function words(w, extra)
  local keys, out = {}, {}
  for k in pairs(w) do keys[#keys + 1] = k end
  table.sort(keys)
  for _, k in ipairs(keys) do
    local v = w[k]
    if type(v) == "number" then -- (the fewest digits that read back as the number drawn)
      for _, f in ipairs { "%.6g", "%.12g", "%.17g" } do
        if tonumber(f:format(v)) == v then v = f:format(v) break end
      end
    end
    out[#out + 1] = k .. "=" .. tostring(v)
  end
  for _, x in ipairs(extra or {}) do out[#out + 1] = x end
  return out
end

-- the result line's fields, by name
local function result_of(so)
  local line = so:match("\n?(result [^\n]*)\n?[^\n]*$") or so:match("(result [^\n]*)")
  if not line then return nil end
  local f = {}
  for k, v in line:gmatch("(%S+)=(%S*)") do f[k] = v end
  return f, line
end
-- every field but wall_s the same, and the same set of fields
local function same_result(ref, got)
  for k, v in pairs(ref) do
    if k ~= "wall_s" and got[k] ~= v then return ("%s=%s, the uninterrupted run's %s"):format(k, tostring(got[k]), v) end
  end
  for k, v in pairs(got) do
    if ref[k] == nil then return ("%s=%s, a field the uninterrupted run's line has not"):format(k, v) end
  end
end

local function bad_stderr(err)
  for line in err:gmatch("([^\n]*)\n?") do
    if line:find("stack traceback") or line:find("attempt to ") or line:find("bad argument #")
      or line:find("Sanitizer") or line:find("runtime error") then return "stderr: " .. util.printable(line) end
  end
end

-- the checkpoint's time, exactly (nil: no file, or unreadable)
local function file_time(dir, path)
  if not util.is_file(dir .. "/" .. path) then return nil end
  local h = io.popen(("cd %s && %s -e %s 2>&1"):format(Q(dir), Q(AS),
    Q(("print(('%%.17g'):format(shell.load(%q).t))"):format(path))))
  local got = h:read("a")
  h:close()
  return tonumber(got)
end

-- the rows of a CSV (its # line and header first), as lines
local function lines_of(text)
  local l = {}
  for line in text:gmatch("([^\n]*)\n") do l[#l + 1] = line end
  return l
end
-- got holds ref's rows in order, none lost or doubled, and no other row
-- but at most one at each split's time (its t within the CSV's 10 digits)
local function same_rows(ref, got, splits)
  local A, B = lines_of(ref), lines_of(got)
  if #A < 2 then return "the uninterrupted run's CSV has no header" end
  local i, j, extra = 1, 1, {}
  while i <= #A or j <= #B do
    if i <= #A and j <= #B and A[i] == B[j] then i, j = i + 1, j + 1
    else
      local t = j <= #B and j > 2 and tonumber(B[j]:match("^([^,]*),"))
      local split
      for k, ts in ipairs(splits) do
        if t and not extra[k] and math.abs(t - ts) <= 1e-9 * math.max(1, math.abs(ts)) then split = k break end
      end
      if split then extra[split] = true; j = j + 1
      elseif j > #B then return ("row %d of %d lost (%s)"):format(i, #A, A[i])
      elseif i > #A then return ("row %d (%s) after the uninterrupted run's last"):format(j, B[j])
      else return ("line %d is '%s', the uninterrupted run's '%s'"):format(j, B[j], A[i]) end
    end
  end
end

-- ---- a case ----
local STOPS = { "int", "int", "term", "kill", "kill", "tmax", "tmax" }
local function draw_stop(c, k)
  local kind = a.only ~= "" and a.only or pick(STOPS)
  if c.api and kind ~= "tmax" then kind = "int" end -- (a script of its own saves at its end only, and exits 130)
  return { kind = kind }
end

local counts = { cases = 0, parts = 0, by = {} }
local function count(key) counts.by[key] = (counts.by[key] or 0) + 1 end

local function one_case(dir, k)
  local c = {}
  local kind = a.kind ~= "" and a.kind or (chance(0.15) and "api" or "script")
  if kind == "api" then draw_api_case(c) else draw_script_case(c) end
  local w = c.w
  local log = {}
  local file
  if c.api then file = "own.lua"; util.write_file(dir .. "/own.lua", API, { sync = false }) else file = abs(c.file) end
  local CK = "c.ckpt"
  local base = {}
  for key, v in pairs(w) do base[key] = v end
  -- the uninterrupted run
  local ref_w = {}
  for key, v in pairs(base) do ref_w[key] = v end
  if c.api then ref_w.mode = "full" end
  if ref_w.out then ref_w.out = "ref_" .. ref_w.out end
  if ref_w.series then ref_w.series = "ref_" .. ref_w.series end
  local made -- (prep=: a run that makes the file first, whose result is the loading runs' too)
  if c.prep then
    ref_w.prep = "prep.ckpt"
    local mw = {}
    for key, v in pairs(base) do mw[key] = v end
    mw.out, mw.series, mw.prep = nil, nil, "prep.ckpt"
    local margv = { AS, file }
    for _, x in ipairs(words(mw)) do margv[#margv + 1] = x end
    local _, so, _, _, cmd = run(dir, margv)
    log[#log + 1] = cmd
    made = result_of(so)
  end
  if c.ref_ckpt then ref_w.checkpoint = "ref.ckpt"; if c.every > 0 then ref_w.checkpoint_every = c.every end end
  local argv = { AS, file }
  for _, x in ipairs(words(ref_w)) do argv[#argv + 1] = x end
  local rc0, so0, se0, wall0, cmd0 = run(dir, argv)
  log[#log + 1] = cmd0
  local ref, refline = result_of(so0)
  if rc0 == 124 then return "fail", "the uninterrupted run hung (killed after 120 s)", log end
  if not ref then -- (the draws give no refused combination)
    return "fail", ("the uninterrupted run has no result line (rc=%d): %s"):format(rc0, util.printable(se0:sub(1, 300))), log
  end
  local why = bad_stderr(se0)
  if why then return "fail", "the uninterrupted run: " .. why, log end
  if c.prep then
    why = made and same_result(made, ref) or not made and "no result line"
    if why then return "fail", "the run that loaded prep= against the run that made it: " .. why, log end
  end
  -- the interrupted one, in parts
  local nparts = (not c.api and chance(0.3)) and 3 or 2 -- (a script of its own: saved once, then the rest)
  local splits = {}
  local t_file -- the time the checkpoint holds, after each part
  local last = {}
  for part = 1, nparts do
    local pw = {}
    for key, v in pairs(base) do pw[key] = v end
    if c.api then pw.mode = part == 1 and "first" or "rest"; pw.ckpt = CK
    else
      pw.checkpoint = CK
      if c.every > 0 then pw.checkpoint_every = c.every end
      if part > 1 then pw.resume = CK
      elseif c.prep then pw.prep = "prep.ckpt" end
    end
    local sig, stop
    if part < nparts then
      stop = draw_stop(c, part)
      local t_from = math.max(t_file or 0, w.t_on)
      if stop.kind == "tmax" then
        -- a cut after the switch (a tmax before t_on + dt is refused),
        -- on the step grid or off it, extended by the next part
        local t1 = math.floor(uniform(t_from + 1, w.tmax - 1) / w.dt + 0.5) * w.dt
        if chance(0.5) then t1 = t1 + w.dt * uniform(0.1, 0.9) end
        if t1 <= t_from + 1 then stop.kind = "int"
        elseif c.api then pw.t1 = t1 else pw.tmax = t1 end
        stop.t1 = t1
      end
      if stop.kind ~= "tmax" then
        local name = ({ int = "INT", term = "TERM", kill = "KILL" })[stop.kind]
        -- (one in ten at start-up, the first 50 ms, where a signal before
        -- main kills the program as any: nothing written, as documented)
        local early = stop.kind ~= "kill" and chance(0.1)
        sig = { name = name, delay = early and uniform(0, 0.05) or math.max(0.05, uniform(stop.kind == "kill" and 0.3 or 0.02, 1.1) * wall0) }
      end
      count("stop " .. stop.kind)
    end
    local pargv = { AS, file }
    for _, x in ipairs(words(pw)) do pargv[#pargv + 1] = x end
    local file_before = util.is_file(dir .. "/" .. CK) and util.read_file(dir .. "/" .. CK)
    local rc, so, se, _, cmd = run(dir, pargv, sig)
    log[#log + 1] = cmd .. (sig and (" [SIG%s after %.3f s]"):format(sig.name, sig.delay) or "")
    counts.parts = counts.parts + 1
    why = bad_stderr(se)
    if why then return "fail", ("part %d: %s"):format(part, why), log end
    local f = result_of(so)
    local expect = stop and ({ int = 130, term = 143, kill = 137, tmax = 0 })[stop.kind] or rc0
    if rc ~= expect and not (stop and rc == 0) then
      return "fail", ("part %d: exit status %d, expected %d (stderr: %s)"):format(part, rc, expect, util.printable(se:sub(-300))), log
    end
    if c.api and rc == 130 and not util.is_file(dir .. "/" .. CK) then
      return "skip", "a script of its own interrupted in its preparation (no file)", log
    end
    local file_now = util.is_file(dir .. "/" .. CK) and util.read_file(dir .. "/" .. CK)
    if sig and rc == expect and so == "" and se == "" and file_now == file_before and sig.name ~= "KILL" then
      -- stopped before main (the system loading the program): nothing
      -- written, the file as it was (docs/reliability.md, its limits)
      count("signal before main")
      if not file_now then return "skip", "signalled before main, no file yet", log end
    elseif stop and stop.kind == "kill" and rc == 137 then
      -- (killed: the last periodic checkpoint holds where it goes on)
      if not util.is_file(dir .. "/" .. CK) then
        return "skip", "killed before its first save", log
      end
    elseif not f then
      return "fail", ("part %d: no result line (rc=%d, stderr: %s)"):format(part, rc, util.printable(se:sub(-300))), log
    end
    if c.api and rc == 0 and part < nparts and f.status ~= "tmax" and f.status ~= "interrupted" then
      -- (a script of its own that ended before its stop: that is its end)
      last = f
      break
    end
    if part < nparts then
      t_file = file_time(dir, CK)
      if not t_file then return "fail", ("part %d: the checkpoint %s is missing or unreadable"):format(part, CK), log end
      splits[#splits + 1] = t_file
    end
    if f and f.status == "interrupted" and rc ~= 130 and rc ~= 143 then
      return "fail", ("part %d: status=interrupted with exit status %d"):format(part, rc), log
    end
    last = f or last
    last.rc = rc
  end
  counts.cases = counts.cases + 1
  local rc_last = last.rc
  last.rc = nil
  why = same_result(ref, last)
  if why then return "fail", "the continued run's result line: " .. why .. "\n#   uninterrupted: " .. refline, log end
  if rc_last and rc_last ~= rc0 then return "fail", ("the continued run exits %d, the uninterrupted run %d"):format(rc_last, rc0), log end
  for _, col in ipairs { "out", "series" } do
    local name = w[col]
    if name and not (c.name == "branches" and col == "out") then
      local A = util.read_file(dir .. "/ref_" .. name)
      if not util.is_file(dir .. "/" .. name) then return "fail", col .. "=" .. name .. " is missing after the last part", log end
      why = same_rows(A, util.read_file(dir .. "/" .. name), splits)
      if why then return "fail", ("%s=: %s"):format(col, why), log end
    end
  end
  if c.name == "branches" and w.out then -- (none when no level ended)
    local function levels(path) return util.is_file(path) and util.read_file(path) end
    if levels(dir .. "/ref_" .. w.out) ~= levels(dir .. "/" .. w.out) then
      return "fail", "the levels file out= is not the uninterrupted run's", log
    end
  end
  for _, left in ipairs { CK .. ".tmp", CK .. ".lock", "o.csv.tmp", "o.csv.lock" } do
    if util.exists(dir .. "/" .. left) then return "fail", left .. " left after the last part", log end
  end
  count("script " .. c.name)
  count("integrator " .. w.integrator)
  count("dt " .. w.dt)
  count("angle " .. (w.angle or "exact"))
  count("symmetry " .. (w.symmetry or "none"))
  if w.fix_drift then count("fix_drift") end
  if w.locate then count("locate") end
  if w.window then count("window=50") end
  if w.out or w.series then count("out=") end
  if w.record_prep then count("record_prep") end
  if w.stability then count("stability") end
  if c.prep then count("prep=") end
  if not c.api then count("checkpoint_every " .. c.every) end
  if c.api then count("threads " .. w.threads .. "->" .. w.threads2) end
  count("parts " .. nparts)
  count("status " .. tostring(ref.status))
  return "ok", nil, log
end

local root <close> = util.temp_dir()
local failed, skipped = 0, {}
for k = a.case > 0 and a.case or 1, a.case > 0 and a.case or a.n do
  math.randomseed(a.seed, k) -- (each case its own draws, whatever the cases before it did)
  local dir = ("%s/fzr_%d_%d"):format(root.path, a.seed, k)
  util.mkdir_p(dir)
  local verdict, why, log = one_case(dir, k)
  if a.print == 1 then
    print(("-- case %d of seed %d: %s"):format(k, a.seed, verdict))
    for _, l in ipairs(log) do print("#   " .. util.printable(l)) end
  end
  if verdict == "skip" then skipped[#skipped + 1] = why end
  if verdict == "fail" then
    failed = failed + 1
    local kept = ""
    if a.keep ~= "" then
      util.mkdir_p(a.keep)
      kept = ("%s/seed%d_case%d.sh"):format(a.keep, a.seed, k)
      util.write_file(kept, table.concat(log, "\n") .. "\n", { sync = false })
      kept = " (kept in " .. kept .. ")"
    end
    print(("not ok - seed %d case %d: %s%s"):format(a.seed, k, why, kept))
    print(("#   in a fresh folder (again: ./activeshell tests/fuzz_resume.lua seed=%d case=%d print=1; the signals' moments are delays, which a loaded machine shifts):"):format(a.seed, k))
    for _, l in ipairs(log) do print("#   " .. util.printable(l)) end
  end
  os.execute("rm -rf -- " .. Q(dir))
end
local by = {}
for key, v in pairs(counts.by) do by[#by + 1] = key .. " " .. v end
table.sort(by)
print("# covered: " .. table.concat(by, ", "))
for _, s in ipairs(skipped) do print("# skipped: " .. s) end
print(("fuzz_resume: seed %d, %d cases (%d compared, %d parts, %d skipped), %d failed"):format(a.seed, a.case > 0 and 1 or a.n, counts.cases,
  counts.parts, #skipped, failed))
if failed > 0 then os.exit(1) end
