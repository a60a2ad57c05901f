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
T.ok(last:match("^t=1/1  %d+ steps/s  A=[%d.]+  D/2R=[%d.]+  left 0s *$") ~= nil, "last update: " .. last)
T.ok(last:find(("A=%.5g"):format(s:area()), 1, true) ~= nil and last:find(("D/2R=%.4f"):format(s:aspect()), 1, true) ~= nil,
  "A and D/2R are the shell's")
local mid = text:match("\r(t=0%.5/1[^\r]*)")
T.ok(mid ~= nil and mid:match("left %d+s") ~= nil, "halfway: a time left is estimated")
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
T.ok(not text:find("left", 1, true) and text:find("t=1.2", 1, true) and longest <= 29, "no tmax: no estimate; width 30 kept")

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
else
  for _, name in ipairs { "on a terminal: the line is shown", "-q on a terminal: no line" } do
    T.n = T.n + 1
    print(("ok %d - %s # SKIP no script(1)"):format(T.n, name))
  end
end

os.execute("rm -rf '" .. tmp .. "'")
T.done()
