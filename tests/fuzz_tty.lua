-- The terminal fuzzer: random REPL sessions typed into a real
-- pseudo-terminal (tmux), where tests/fuzz_repl.lua reads a pipe. It draws
-- what a user's hands do: chunks typed whole or in part, line editing
-- (arrows, Home/End, Ctrl-A/E/K/U/W, Backspace, Delete, Escape and meta
-- keys), Tab completion anywhere in a line, the history (Up, Down, Ctrl-R),
-- window resizes, and Ctrl-C at random moments: at the prompt, inside a
-- multi-line chunk, during a long s:run, in a runaway loop or one inside a
-- coroutine, during a completion of a huge table.
--
-- The oracle, per session: after the keys, Ctrl-C and a typed sentinel
-- line must echo (the REPL answers); Ctrl-D at the prompt then ends it with
-- status 0 (at a terminal an error does not change it); no sanitizer
-- report, no crash, no hang; the history file holds the sentinel.
--
--   ./activeshell tests/fuzz_tty.lua seed=N n=K [as=./activeshell-san] [keep=DIR]
--   ./activeshell tests/fuzz_tty.lua replay=DIR/tty_seedN_sessionK.txt [as=...]
local a = shell.args {
  seed = { 1, "the random seed" }, n = { 4, "sessions" }, as = { "./activeshell-san", "the program under test" },
  keep = { "", "a folder for the failing sessions' keys (kept there)" },
  replay = { "", "a kept session's file: type its keys again (n = 1)" },
}
local util = shell.util
package.path = "tests/?.lua;" .. package.path
local report = require "fuzz_report"
if not util.has_command("tmux") then
  print("fuzz_tty: # SKIP tmux is not installed")
  return
end
math.randomseed(a.seed)
local R = math.random
local function pick(list) return list[R(#list)] end

local SETUP = {
  "s = shell.globe{dt = 1e-2}; s.pressure = 0.1",
  "big = {} for i = 1, 100000 do big['k' .. i] = i end",
  "t = setmetatable({}, {__tostring = function() error('E: tostring raised') end})",
  "c = {} c.c = c",
}
-- whole chunks (typed, then Enter)
local CHUNKS = {
  "1 + 2", "s:area()", "s:step(50)", "s", "t", "c", "big.k1", "error('E: deliberate')", "nil + 1", "x = (",
  "s:run{tmax = 1e9, steady = false}", "while true do end", "coroutine.wrap(function() while true do end end)()",
  "for i = 1, 3 do", "print('in' .. 'side')", "end", "local q <close> = shell.globe{ntheta = 3, nphi = 4}",
  "s.K[1] = 0.5", "s.K[0] = 1", "s:on('after_step', function() end, {name = 'h'})", "s:stats()",
  "('x'):rep(3000)", "print(('y'):rep(400))", "'\u{e9}\u{4e2d}\u{1f600}'", "{1, 2, {3, k = 'v'}}",
}
-- prefixes worth a Tab
local PREFIXES = { "s:", "s.", "shell.", "shell.pl", "big.k1", "big.", "c.c.c.", "t.", "", "util", "string.", "io.", "s:ru" }
local KEYS = { "Left", "Right", "Home", "End", "Up", "Down", "BSpace", "DC", "C-a", "C-e", "C-k", "C-u", "C-w", "C-l",
  "Escape", "M-b", "M-f", "M-BSpace", "C-t", "C-y", "PPage", "NPage", "F1", "IC" }

local function action()
  local r = R(100)
  if r <= 30 then return { "line", pick(CHUNKS) }
  elseif r <= 45 then return { "text", pick(PREFIXES) }
  elseif r <= 58 then return { "key", "Tab" }
  elseif r <= 78 then return { "key", pick(KEYS) }
  elseif r <= 83 then return { "key", "C-r" }
  elseif r <= 86 then return { "resize", R(20, 200), R(5, 70) }
  elseif r <= 96 then return { "key", "C-c" }
  else return { "key", "Enter" } end
end

local function session()
  local acts = {}
  for _ = 1, R(1, 3) do acts[#acts + 1] = { "line", pick(SETUP) } end
  for _ = 1, R(15, 40) do acts[#acts + 1] = action() end
  return acts
end

local function describe(acts)
  local t = {}
  for i, x in ipairs(acts) do t[i] = x[1] .. " " .. tostring(x[2]) .. (x[3] and (" " .. x[3]) or "") end
  return table.concat(t, "\n") .. "\n"
end

-- a kept session's file back into its actions (describe's lines)
local function replayed(path)
  local acts = {}
  for line in util.read_file(path):gmatch("([^\n]*)\n") do
    local kind, rest = line:match("^(%a+) ?(.*)$")
    if kind == "resize" then
      local x, y = rest:match("^(%d+) (%d+)$")
      acts[#acts + 1] = { kind, tonumber(x), tonumber(y) }
    elseif kind then acts[#acts + 1] = { kind, rest } end
  end
  return acts
end
if a.replay ~= "" then a.n = 1 end

local tmp <close> = util.temp_dir()
local T -- the tmux command of this session's own server (a socket each: a
-- server the last session killed may still hold its socket a moment)
local function tmux(args) return os.execute(T .. " " .. args .. " >/dev/null 2>&1") end
local function screen()
  local h = io.popen(T .. " capture-pane -p -S -3000 2>/dev/null")
  local s = h:read("a") or ""
  h:close()
  return s
end
-- libedit writes a history line's spaces and controls as \ddd (vis(3))
local function unvis(text) return (text:gsub("\\(%d%d%d)", function(d) return string.char(tonumber(d, 8)) end)) end
local function sleep(sec) os.execute(("sleep %.2f"):format(sec)) end

local failed = 0
for k = 1, a.n do
  local acts = a.replay ~= "" and replayed(a.replay) or session()
  T = "tmux -S " .. util.quote(("%s/sock%d"):format(tmp.path, k))
  local err, rcf, hist = tmp.path .. "/err", tmp.path .. "/rc", tmp.path .. "/history"
  os.remove(rcf); os.remove(err); os.remove(hist)
  local env = "ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ACTIVESHELL_HISTORY=" ..
    util.quote(hist) .. " HOME=" .. util.quote(tmp.path)
  local cmd = ("%s timeout --foreground 300 %s -i 2> %s; echo $? > %s; sleep 30"):format(env, util.quote(a.as), util.quote(err),
    util.quote(rcf))
  tmux("new-session -d -x 120 -y 40 " .. util.quote(cmd))
  for _ = 1, 80 do -- the banner: the REPL reads the terminal from here
    if screen():find("Ctrl-D quits", 1, true) or util.exists(rcf) then break end
    sleep(0.1)
  end
  for _, x in ipairs(acts) do
    if util.exists(rcf) then break end -- it ended (the oracle says so below)
    if x[1] == "line" then tmux("send-keys -l " .. util.quote(x[2])); tmux("send-keys Enter")
    elseif x[1] == "text" then tmux("send-keys -l " .. util.quote(x[2]))
    elseif x[1] == "key" then tmux("send-keys " .. x[2])
    else tmux(("resize-window -x %d -y %d"):format(x[2], x[3])) end
    sleep(R(0, 25) / 100)
  end
  -- the REPL must answer: leave a search (C-g), stop whatever runs, drop
  -- the pending chunk (C-c), clear the line, then the sentinel
  local alive, ended = false, false
  for _ = 1, 3 do
    tmux("send-keys C-g"); sleep(0.1); tmux("send-keys C-c"); sleep(0.3); tmux("send-keys C-c"); sleep(0.3)
    tmux("send-keys C-u"); tmux("send-keys -l " .. util.quote("print('TTY' .. '-ALIVE')")); tmux("send-keys Enter")
    for _ = 1, 40 do
      if screen():find("\nTTY%-ALIVE") then alive = true break end
      ended = util.exists(rcf)
      if ended then break end
      sleep(0.25)
    end
    if alive or ended then break end
  end
  local why, last_screen
  if ended and not alive then
    why, last_screen = ("the REPL ended before the sentinel line (status %s)"):format(util.read_file(rcf):match("%d+")), screen()
  elseif not alive then why, last_screen = "the REPL did not answer the sentinel line after Ctrl-C", screen() end
  if alive then
    tmux("send-keys C-u"); tmux("send-keys C-d")
    for _ = 1, 40 do
      if util.exists(rcf) then break end
      sleep(0.25)
    end
  end
  local rc = tonumber(util.exists(rcf) and (util.read_file(rcf):match("%d+")) or "")
  local se = util.exists(err) and util.read_file(err) or ""
  if se:find("Sanitizer") or se:find("runtime error") then
    why = "a sanitizer's report: " .. util.printable(se:match("[^\n]*Sanitizer[^\n]*") or se:match("[^\n]*runtime error[^\n]*"))
  elseif not why and rc == nil then why = "Ctrl-D at the prompt did not end the REPL"
  elseif not why and rc ~= 0 then why = ("exit status %d after Ctrl-D"):format(rc)
  elseif not why and not (util.exists(hist) and unvis(util.read_file(hist)):find("TTY' .. '-ALIVE", 1, true)) then
    why = "the history file does not hold the sentinel line: " ..
      util.printable((util.exists(hist) and util.read_file(hist) or "(none)"):sub(-300))
  end
  tmux("kill-server")
  if why then
    failed = failed + 1
    local base = ("tty_seed%d_session%d"):format(a.seed, k)
    report(a.keep, ("seed %d session %d"):format(a.seed, k), why,
      { { base .. ".txt", describe(acts) }, last_screen and { base .. ".screen", last_screen } or nil }, se)
  end
end
print(("fuzz_tty: seed %d, %d sessions, %d failed"):format(a.seed, a.n, failed))
if failed > 0 then os.exit(1) end
