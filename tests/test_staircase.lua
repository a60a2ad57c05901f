-- protocol.staircase: quasi-static levels of p, each held until the shell
-- is steady (the run's test) or for `hold`, under paper.run (and
-- protocol.run): the levels advance on both ends, bitwise the loop over
-- s:run it replaces, its state survives a checkpoint and a resume= (mid-
-- level, and exactly at a level's end), a callback may install it during
-- the run, and hostile options are refused in one line.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local P = shell.protocol
local dir = T.tmpdir()

local function args(extra)
  local a = shell.paper.args({}, {})
  a.ntheta, a.nphi, a.dt, a.t_on, a.tmax, a.p = 5, 6, 0.01, 1.0, 2000.0, 0.05
  for k, v in pairs(extra or {}) do a[k] = v end
  return a
end
local quiet = io.output()
local function run(setup, extra)
  io.output(dir .. "/stdout.txt")
  local ok, s, f = pcall(shell.paper.run, "m", shell.models.model2(), args(extra), setup)
  io.output(quiet)
  if not ok then error(s, 0) end
  return s, f
end
local PS = { 0.05, 0.06, 0.07, 0.06 }

-- the loop it replaces: each level to its steady state, at most hold
local function by_hand(ps, hold)
  local a = args()
  local s = shell.paper.prepare { dt = a.dt, p0 = a.p0, t_on = a.t_on, ntheta = 5, nphi = 6 }
  s.pressure, s.angle = a.p, a.angle
  shell.models.model2():install(s)
  local rows = {}
  for i, p in ipairs(ps) do
    s.pressure = p
    local why = s:run { tmax = hold and s.t + hold or a.tmax, vtol = a.vtol, settle = a.settle }
    rows[i] = { status = why, t = s.t, hash = s:hash() }
  end
  return s, rows
end
local function same_rows(rows, hand)
  if #rows ~= #hand then return false end
  for i, r in ipairs(rows) do
    if r.status ~= hand[i].status or r.t ~= hand[i].t or r.hash ~= hand[i].hash then return false end
  end
  return true
end

-- levels advance on the steady state: every level steady, bitwise the loop
local st1 = P.staircase { ps = PS, levels = dir .. "/l1.csv" }
local s1, f1 = run(function(s) st1:install(s) end)
local r1 = st1:levels()
local _, hand1 = by_hand(PS)
T.ok(#r1 == 4 and r1[1].status == "steady" and r1[4].status == "steady" and f1.status == "steady"
  and f1.p_end == 0.06 and s1.pressure == 0.06 and f1.hash == r1[4].hash,
  ("four levels, each steady; the result line is the last level's (p_end = %g, %s)"):format(f1.p_end, f1.status))
T.ok(same_rows(r1, hand1), "the levels' ends (status, t, hash) are those of a loop over s:run, bit for bit")
T.ok(r1[2].t_start == r1[1].t and r1[2].level == 2 and r1[1].branch == "up" and r1[4].branch == "down"
  and r1[3].p == 0.07, "each level starts where the one before ended; branch up, then down")
local text = T.read(dir .. "/l1.csv")
local lines = {}
for line in text:gmatch("[^\n]+") do lines[#lines + 1] = line end
T.ok(#lines == 6 and lines[1]:find("^# branch: ") and lines[1]:find("p: pressure of the level %[force/length%^2%]")
  and lines[2]:find("^branch,p,status,t,A,AR,V,f_lat,f_long,level,t_start,steps,asym,hash$")
  and lines[6]:find(",steady,"), "levels= holds the '# name: meaning [unit]' header, the columns and one row per level")

-- levels advance on hold: a level not steady within hold ends there, tmax
local st2 = P.staircase { ps = PS, hold = 3.0 }
local _, f2 = run(function(s) st2:install(s) end)
local r2 = st2:levels()
local _, hand2 = by_hand(PS, 3.0)
T.ok(#r2 == 4 and r2[1].status == "tmax" and math.abs(r2[1].t - r2[1].t_start - 3) < 0.011 and f2.status == "tmax"
  and same_rows(r2, hand2), ("held for hold: each level ends tmax at t_start + 3 (%g), the run too, bitwise the loop"):format(
  r2[1].t - r2[1].t_start))
-- a run's tmax inside the staircase ends it there (the level in progress)
local st3 = P.staircase { ps = PS }
local _, f3 = run(function(s) st3:install(s) end, { tmax = r1[2].t + 5 })
T.ok(f3.status == "tmax" and #st3:levels() == 2 and f3.p_end == 0.07,
  ("tmax in the third level: status tmax, two levels recorded, p_end = %g"):format(f3.p_end))

-- from, to, step, back: up and back down without the top twice
local st4 = P.staircase { from = 0.06, to = 0.08, step = 0.01, back = true }
T.ok(table.concat(st4.ps, " ") == "0.06 0.07 0.08 0.07 0.06", "from/to/step with back: " .. table.concat(st4.ps, " "))
local st5 = P.staircase { from = 0.08, to = 0.06, step = 0.01 }
T.ok(table.concat(st5.ps, " ") == "0.08 0.07 0.06", "from above to: downwards " .. table.concat(st5.ps, " "))

-- hostile options: one line each, usage errors
for _, c in ipairs {
  { {}, "the levels are required" },
  { { ps = {} }, "ps must be a non%-empty list" },
  { { ps = { 0.05, 0 / 0 } }, "ps%[2%] must be a finite number %(got number" },
  { { ps = { 0.05, "x" } }, "ps%[2%] must be a finite number %(got string" },
  { { ps = 0.05 }, "ps must be a list" },
  { { ps = { 0.05 }, hold = 0 }, "hold must be a positive finite number" },
  { { ps = { 0.05 }, hold = -1 }, "hold must be a positive finite number" },
  { { ps = { 0.05 }, hold = 0 / 0 }, "hold must be a positive finite number" },
  { { ps = { 0.05 }, hold = "3" }, "hold must be a positive finite number" },
  { { ps = { 0.05 }, hols = 3 }, "unknown option 'hols' %(did you mean 'hold'" },
  { { ps = { 0.05 }, from = 0.05 }, "give ps, or from, to and step" },
  { { from = 0.05, to = 0.06 }, "step must be a positive" },
  { { from = 0.05, to = 0.06, step = 0 }, "step must be a positive" },
  { { ps = { 0.05 }, levels = "" }, "levels must be a file name" },
  { { ps = { 0.05 }, on_level = 1 }, "option on_level must be a function" },
} do
  local ok, err = pcall(P.staircase, c[1])
  local msg = tostring(type(err) == "table" and err.message or err)
  T.ok(not ok and type(err) == "table" and err.usage and msg:find(c[2]) and not msg:find("\n"),
    ("refused in one line (usage): %s"):format(msg))
end
T.raises(function() P.staircase { ps = { 0.05 } }:install(42) end, "staircase:install: the shell must be a shell",
  "install checks its shell")
T.raises(function() P.staircase { ps = { 0.05 }, levels = dir .. "/no/such/dir/l.csv" }:install(shell.globe { ntheta = 5, nphi = 6 }) end,
  "levels=", "an unwritable levels= is refused at the install, before the run")

-- checkpoint and resume=: split at a time inside a level, and on the
-- state where a level ends (steady; held), the file saved before the
-- staircase moved on (the run's periodic save on that step): the same
-- levels and the same end as the run in one
local function split(st_opts, cut)
  local whole = P.staircase(st_opts)
  local _, fw = run(function(s) whole:install(s) end)
  -- the first part: a tmax inside the staircase (cut.tmax), or a copy of
  -- the periodic save made on the step where level cut.level ended
  local ck, copy = dir .. "/st.ckpt", dir .. "/st_copy.ckpt"
  os.remove(ck); os.remove(copy)
  local first = P.staircase(st_opts)
  local at_steps = cut.level and whole:levels()[cut.level].steps
  local copied = false
  local function setup(s)
    first:install(s)
    s:on("before_force", function(sh)
      if at_steps and sh.steps == at_steps and not copied then
        copied = true
        local f = assert(io.open(ck, "rb")); local d = f:read("a"); f:close()
        f = assert(io.open(copy, "wb")); f:write(d); f:close()
      end
    end, { name = "copier" })
  end
  run(setup, { tmax = cut.tmax or 2000.0, checkpoint = ck, checkpoint_every = at_steps and 100 or 0 })
  local from = at_steps and copy or ck
  local again = P.staircase(st_opts)
  local sr, fr = run(function(s) again:install(s); s:on("before_force", function() end, { name = "copier" }) end,
    { resume = from })
  return fw, fr, whole:levels(), again:levels(), at_steps and copied
end
local function same_levels(a, b)
  if #a ~= #b then return false end
  for i = 1, #a do
    for _, k in ipairs { "status", "t", "t_start", "hash", "p", "level", "steps" } do
      if a[i][k] ~= b[i][k] then return false end
    end
  end
  return true
end
do
  local fw, fr, lw, lr = split({ ps = PS }, { tmax = r1[2].t - 7.3 })
  T.ok(fw.hash == fr.hash and fw.steps == fr.steps and same_levels(lw, lr),
    ("resume= from inside level 2: the levels and end of the run in one (%s, %s)"):format(fw.hash, fr.hash))
  fw, fr, lw, lr = split({ ps = PS }, { tmax = r1[2].t })
  T.ok(fw.hash == fr.hash and same_levels(lw, lr), "resume= from level 2's end, the staircase moved on: the run in one")
  local copied
  fw, fr, lw, lr, copied = split({ ps = PS }, { level = 2 })
  T.ok(copied and fw.hash == fr.hash and fw.steps == fr.steps and same_levels(lw, lr),
    ("resume= from the save on the step where level 2 is steady (before it moved on): the run in one (%s, %s)"):format(
      fw.hash, fr.hash))
  fw, fr, lw, lr, copied = split({ ps = PS, hold = 3.0 }, { level = 2 })
  T.ok(copied and fw.hash == fr.hash and same_levels(lw, lr) and lr[2].status == "tmax",
    "resume= from the save on the step where level 2's hold ends: the run in one")
  fw, fr, lw, lr = split({ ps = PS, hold = 3.0 }, { tmax = r2[1].t + 1.234 })
  T.ok(fw.hash == fr.hash and same_levels(lw, lr), "resume= from inside a held level: the run in one")
end
-- a resume= whose setup installs another staircase is refused, naming it
do
  local ck = dir .. "/other.ckpt"
  run(function(s) P.staircase { ps = PS }:install(s) end, { tmax = r1[2].t - 7.3, checkpoint = ck })
  local ok, err = pcall(run, function(s) P.staircase { ps = { 0.05, 0.06 } }:install(s) end, { resume = ck })
  T.ok(not ok and tostring(err.message or err):find("the staircase saved has 4 levels, this one 2"),
    "resume= with another staircase: refused (" .. tostring(type(err) == "table" and err.message or err) .. ")")
  ok, err = pcall(run, nil, { resume = ck })
  T.ok(not ok and tostring(err.message or err):find("the run had 1 protocol that move on between runs"),
    "resume= whose setup installs no staircase: refused (" .. tostring(type(err) == "table" and err.message or err) .. ")")
end

-- installed by a callback during the run: the run goes on through its
-- levels (it would have stopped at the first steady state), its first hold
-- ends that run
do
  local st = P.staircase { ps = PS }
  local s, f = run(function(s, r)
    s:on("before_force", function(sh) st:install(sh) end, { at = r.t_on + 3, name = "later" })
  end)
  local rows = st:levels()
  T.ok(#rows == 4 and rows[1].t_start > 3.9 and f.status == "steady" and s.pressure == 0.06,
    ("a staircase installed at t = %g by a callback: 4 levels, steady at the last"):format(rows[1] and rows[1].t_start or -1))
  local sh = P.staircase { ps = PS, hold = 3.0 }
  -- (a hook installed before it, counting its calls at each step)
  local calls, twice = {}, 0
  local _, fh = run(function(s, r)
    s:on("before_force", function(x) calls[x.steps] = (calls[x.steps] or 0) + 1 end, { name = "count" })
    s:on("before_force", function(x) sh:install(x) end, { at = r.t_on + 3, name = "later" })
  end)
  local rh = sh:levels()
  T.ok(#rh == 4 and rh[1].status == "tmax" and math.abs(rh[1].t - rh[1].t_start - 3) < 0.011 and fh.status == "tmax"
    and fh.stopped_by == nil, ("its first hold (begun inside the run) ends it there: %g after its start, the run tmax"):format(
    rh[1] and rh[1].t - rh[1].t_start or -1))
  for _, n in pairs(calls) do if n > 1 then twice = twice + 1 end end
  T.ok(twice == 0 and calls[rh[1].steps] == 1,
    ("... and a hook installed before it runs once at each step, its first hold's end too (%d steps twice)"):format(twice))
end

-- a staircase a callback installed: resume= with setup installing it on the resumed run
do
  local function setup_for(st)
    return function(s, r)
      if r.resumed then st:install(s)
      else s:on("before_force", function(sh) st:install(sh) end, { at = r.t_on + 3, name = "later" }) end
    end
  end
  for _, hold in ipairs { false, 3.0 } do
    local o = { ps = PS, hold = hold or nil }
    local whole = P.staircase(o)
    local _, fw = run(setup_for(whole))
    -- (cut inside the first level, begun inside the run, and the second)
    for level, back in ipairs { 1, 1.5 } do
      local ck = dir .. "/cb.ckpt"
      os.remove(ck)
      run(setup_for(P.staircase(o)), { tmax = whole:levels()[level].t - back, checkpoint = ck })
      local again = P.staircase(o)
      io.stderr:write("# (a warning of the hooks setup does not install again is expected:)\n")
      local _, fr = run(setup_for(again), { resume = ck })
      T.ok(fw.hash == fr.hash and same_levels(whole:levels(), again:levels()),
        ("installed by a callback%s, resumed inside level %d with setup installing it: the run in one (%s, %s)"):format(
          hold and " with a hold" or "", level, fw.hash, fr.hash))
    end
  end
end

-- protocol.run without paper.run: the same levels on a shell of one's own
do
  local a = args()
  local s = shell.paper.prepare { dt = a.dt, p0 = a.p0, t_on = a.t_on, ntheta = 5, nphi = 6 }
  s.pressure, s.angle = a.p, a.angle
  shell.models.model2():install(s)
  local st = P.staircase { ps = PS }:install(s)
  local why = P.run(s, { tmax = a.tmax, vtol = a.vtol, settle = a.settle })
  T.ok(why == "steady" and same_rows(st:levels(), hand1), "protocol.run on a script's own shell: the same levels")
  T.raises(function() P.run(s, { tmax = 0 / 0 }) end, "tmax must be a number, not NaN", "protocol.run refuses a NaN tmax")
  T.raises(function() P.run(s, { tmx = 1 }) end, "unknown option 'tmx'", "protocol.run refuses an unknown option")
  -- checkpoint.load with the staircase as an object: installed and restored
  local s2 = shell.paper.prepare { dt = a.dt, p0 = a.p0, t_on = a.t_on, ntheta = 5, nphi = 6 }
  s2.pressure, s2.angle = a.p, a.angle
  local rule = shell.models.model2()
  rule:install(s2)
  local st2 = P.staircase { ps = PS }:install(s2)
  P.run(s2, { tmax = hand1[2].t + 2.5, vtol = a.vtol, settle = a.settle })
  local path = dir .. "/own.ckpt"
  shell.checkpoint.save(s2, path, { rule, st2 })
  local st3 = P.staircase { ps = PS }
  local s3 = shell.checkpoint.load(path, { shell.models.model2(), st3 })
  T.ok(s3.pressure == 0.07 and st3.level == 3 and #st3:levels() == 2, "checkpoint.load restores its level, rows and p")
  P.run(s3, { tmax = a.tmax, vtol = a.vtol, settle = a.settle })
  T.ok(s3:hash() == s:hash() and same_rows(st3:levels(), hand1), "and protocol.run goes on to the same end")
end
os.execute("rm -rf '" .. dir .. "'")
T.done()
