-- The progress line (lua/activeshell/progress.lua) and shell.isatty: shown
-- on a terminal only, silent with -q, one carriage-return-updated line
-- that is cleared at the end.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local progress = shell.progress

local tmp = T.tmpdir()
local read = T.read
local function hooks(s)
  local n = 0
  for _, c in ipairs(s:stats().callbacks) do if c.name == "progress" then n = n + 1 end end
  return n
end

T.ok(progress.duration(45) == "45s" and progress.duration(725) == "12m05s" and progress.duration(12000) == "3h20m"
  and progress.duration(1 / 0) == "?", "durations: 45s, 12m05s, 3h20m, ?")
T.ok(type(shell.isatty(2)) == "boolean" and type(shell.isatty(0)) == "boolean", "shell.isatty returns a boolean")

-- forced onto a file: the line's content and format
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.05
local out = assert(io.open(tmp .. "/line", "w+b"))
local p = progress.install(s, { force = true, stream = out, every = 10, tmax = 1 })
T.ok(p.active and hooks(s) == 1, "force: active, one hook")
s:run { tmax = 1, steady = false }
out:flush()
local text = read(tmp .. "/line")
local updates = select(2, text:gsub("\r", "\r"))
T.ok(updates == 10, ("one update every 10 steps over 100 steps (got %d)"):format(updates))
T.ok(not text:find("\n", 1, true), "no newline: the line is rewritten in place")
local last = text:match("\r([^\r]*)$")
T.ok(last:match("^t=1/1  %d+ steps/s  A=[%d.]+  D/2R=[%d.]+  0s to tmax *$") ~= nil, "last update: " .. last)
T.ok(last:find(("A=%.5g"):format(s:area()), 1, true) ~= nil and last:find(("D/2R=%.4f"):format(s:aspect()), 1, true) ~= nil,
  "A and D/2R are the shell's")
local mid = text:match("\r(t=0%.5/1[^\r]*)")
T.ok(mid ~= nil and mid:match("  %d+s to tmax") ~= nil, "halfway: the time left to tmax is estimated and labelled")
p:done()
out:flush()
text = read(tmp .. "/line")
local width = #last:gsub(" +$", "")
T.ok(text:sub(-(width + 2)) == "\r" .. (" "):rep(width) .. "\r", "done() blanks the line and returns the cursor")
T.ok(hooks(s) == 0, "done() removes the hook")
p:done()
T.ok(#read(tmp .. "/line") == #text, "done() twice writes nothing more")
out:close()

-- no tmax: no time left; the width is respected
out = assert(io.open(tmp .. "/narrow", "w+b"))
p = progress.install(s, { force = true, stream = out, every = 5, width = 30 })
s:step(20)
p:done()
out:close()
text = read(tmp .. "/narrow")
local longest = 0
for seg in text:gmatch("[^\r]+") do longest = math.max(longest, #seg) end
T.ok(not text:find("to tmax", 1, true) and text:find("t=1.2", 1, true) and longest <= 29, "no tmax: no estimate; width 30 kept")

-- label and the time to the steady state: the largest speed decays
out = assert(io.open(tmp .. "/steady", "w+b"))
local r = shell.globe { dt = 1e-2 }
r.pressure = 0.1
r:step(50)
p = progress.install(r, { force = true, stream = out, every = 20, tmax = 1e4, vtol = 1e-6, label = "preparing" })
r:run { tmax = 1e4, steady = true, max_steps = 3000 }
p:done()
out:close()
text = read(tmp .. "/steady")
T.ok(text:find("\rpreparing  t=", 1, true) ~= nil, "label shown first")
local est = {}
for e in text:gmatch("steady in ~(%w+)") do est[#est + 1] = e end
T.ok(#est > 10 and text:find("%d+m?%d*s to tmax") ~= nil, ("a time to the steady state (%d estimates, last %s) beside the time to tmax"):format(#est, est[#est] or "none"))
T.raises(function() progress.install(s, { vtol = 0 }) end, "vtol must be a number > 0", "vtol = 0")
-- a function label, asked at each update: a staircase's level (paper.run
-- passes protocol.describe, nil without one)
do
  local g = shell.globe { ntheta = 5, nphi = 6, dt = 1e-2 }
  g.pressure = 0.1
  shell.protocol.staircase { ps = { 0.05, 0.06 }, hold = 2 }:install(g)
  local o = assert(io.open(tmp .. "/levels", "w+b"))
  local q = progress.install(g, { force = true, stream = o, every = 20, label = shell.protocol.describe })
  shell.protocol.run(g, { tmax = 100 })
  q:done(); o:close()
  local lt = read(tmp .. "/levels")
  T.ok(lt:find("\rlevel 1/2 p=0.05  t=", 1, true) and lt:find("\rlevel 2/2 p=0.06  t=", 1, true),
    "a function label: the staircase's level at each update")
  T.ok(shell.protocol.describe(shell.globe { ntheta = 5, nphi = 6 }) == nil, "no staircase: no label")
  T.raises(function() progress.install(g, { label = 42 }) end, "label must be a string or a function", "label 42")
end

-- wall-clock interval: interval = 0 updates at each check
out = assert(io.open(tmp .. "/interval", "w+b"))
do
  local pc <close> = progress.install(s, { force = true, stream = out, interval = 0, check = 4 })
  s:step(20)
end
out:close()
text = read(tmp .. "/interval")
T.ok(select(2, text:gsub("\r", "")) == 5 + 2, "interval 0, check 4: 5 updates, then <close> clears the line")
T.ok(hooks(s) == 0, "<close> removes the hook")

-- quiet: nothing, even when forced
ACTIVESHELL_VERBOSITY = 0
p = progress.install(s, { force = true, every = 1 })
T.ok(not p.active and hooks(s) == 0, "ACTIVESHELL_VERBOSITY = 0: no line, no hook")
p:done()
ACTIVESHELL_VERBOSITY = 1

T.raises(function() progress.install(s, { tmx = 1 }) end, "unknown option 'tmx'", "unknown option")
T.raises(function() progress.install(s, { every = 0 }) end, "every must be a positive integer", "every = 0")
T.raises(function() progress.install(s, { interval = -1 }) end, "interval", "negative interval")

-- the program: stderr a file -> silent; stderr a terminal -> a line; -q -> silent
local script = tmp .. "/run.lua"
local f = assert(io.open(script, "w"))
f:write([[
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.05
local p = shell.progress.install(s, { tmax = 0.5, every = 10 })
io.stdout:write("isatty(2)=", tostring(shell.isatty(2)), " active=", tostring(p.active), "\n")
s:run { tmax = 0.5, steady = false }
p:done()
]])
f:close()
os.execute(("./activeshell %s >%s/o1 2>%s/e1 </dev/null"):format(script, tmp, tmp))
T.ok(read(tmp .. "/e1") == "" and read(tmp .. "/o1"):find("isatty(2)=false active=false", 1, true),
  "stderr not a terminal: nothing on stderr")
os.execute(("./activeshell -e 'print(shell.isatty(0))' >%s/o0 </dev/null"):format(tmp))
T.ok(read(tmp .. "/o0") == "false\n", "shell.isatty(0) is false for /dev/null")
-- script(1) gives the program a terminal
if os.execute("command -v script >/dev/null 2>&1") then
  local cmd = "script -qec %q %s/tty </dev/null >/dev/null 2>&1"
  os.execute(cmd:format("./activeshell " .. script, tmp))
  local tty = read(tmp .. "/tty") or ""
  T.ok(tty:find("active=true", 1, true) and tty:find("\rt=0.5/0.5  ", 1, true) ~= nil, "on a terminal: the line is shown")
  os.execute(cmd:format("./activeshell -q " .. script, tmp))
  tty = read(tmp .. "/tty") or ""
  T.ok(tty:find("active=false", 1, true) and not tty:find("steps/s", 1, true), "-q on a terminal: no line")
  -- a plain s:run or s:step, without progress.install, shows the line too
  f = assert(io.open(tmp .. "/plain.lua", "w"))
  f:write("local s = shell.globe { dt = 1e-2 } s.pressure = 0.05 s:run { tmax = 40, steady = false } s:step(2000)\n")
  f:close()
  local fast = "ACTIVESHELL_PROGRESS_INTERVAL=0 " -- an update at each check: runs shorter than 0.5 s show it
  os.execute(fast .. cmd:format("./activeshell " .. tmp .. "/plain.lua", tmp))
  tty = read(tmp .. "/tty") or ""
  T.ok(tty:find("\rt=[%d.]+/40  %d+ steps/s") and tty:find("to tmax", 1, true) and tty:find("\rt=4[%d.]+  %d+ steps/s"),
    "a plain s:run and s:step show the line on a terminal")
  -- the paper's preparation shows it, labelled
  os.execute(fast .. cmd:format("./activeshell scripts/model1.lua p=0.05 dt=1e-2 tmax=520", tmp))
  tty = read(tmp .. "/tty") or ""
  T.ok(tty:find("\rpreparing  t=[%d.]+/500") ~= nil and tty:find("\rt=5[%d.]+/520") ~= nil,
    "model1: the preparation and the run show the line")
else
  for _, name in ipairs { "on a terminal: the line is shown", "-q on a terminal: no line",
    "a plain s:run and s:step show the line on a terminal", "model1: the preparation and the run show the line" } do
    T.n = T.n + 1
    print(("ok %d - %s # SKIP no script(1)"):format(T.n, name))
  end
end

-- the wrapped s:run and s:step (as on a terminal) keep their results and errors
do
  local w = shell.globe { dt = 1e-2 }
  local before = { pcall(function() w:run(5) end) }
  local before_step = { pcall(function() w:step(1.5) end) }
  progress.wrap() -- the run observer, as on a terminal
  local after = { pcall(function() w:run(5) end) }
  local after_step = { pcall(function() w:step(1.5) end) }
  local function msg(e) return (tostring(e):gsub("^[^:]+:%d+: ", "")) end -- the lines differ
  T.ok(msg(before[2]) == msg(after[2]) and msg(before_step[2]) == msg(after_step[2]),
    "observed: the same error messages: " .. tostring(after[2]))
  local reason, st = w:run { duration = 0.05, steady = false }
  T.ok(reason == "tmax" and st.steps == 5 and hooks(w) == 0, "wrapped: s:run returns its reason and stats; no hook left")
end

os.execute("rm -rf '" .. tmp .. "'")
T.done()
