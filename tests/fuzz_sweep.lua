-- The sweep and output fuzzer: random invocations of scripts/sweep.lua (a
-- run, merge=, emit=) and random output and picture calls (util.write_file,
-- output.csv, s:save, s:write_vtk, s:export, vtk.write_pvd, vtk.series,
-- s:snapshot, plot.series), each run as its own program under ASan/UBSan
-- with ./activeshell-san (`make fuzz-sweep`), in a folder of its own.
-- Drawn: grids (ranges, lists, edge and non-finite numbers, bad keys, huge
-- and backwards ranges), worker counts, points that succeed, fail, exit,
-- are killed, print two result lines or none or a cut one, or run long;
-- out=, merge= and dir= paths (fresh, an existing good file, a folder,
-- /dev/null, /dev/full, a FIFO, a missing folder, links, a .tmp in the way,
-- names with spaces, quotes, line breaks and $(...), too long, the point's
-- own script); merge folders of good, cut, doubled, FIFO and folder point
-- files; two writers of one output at once; SIGINT or SIGTERM at a random
-- moment, to the program or to its process group (a Ctrl-C).
--
-- The oracle, per case: no sanitizer report, no hang (timeout 60), no
-- crash (a signal other than the one sent); the exit status 130 or 143
-- after a signal it received, 2 for a usage error drawn, nonzero for a bad
-- output drawn, 0 when nothing bad was drawn; every stderr line a message
-- (`activeshell: ...`), a point's traceback or its shell's notice of its
-- death, never the library's own Lua error; the files the case protects
-- (an existing good file, the point's script, a FIFO, the devices) left as
-- they were, or for out= on a failure a whole CSV of the rows; no .tmp or
-- .lock left, no temporary folder left but one the message names, no
-- worker left running.
--
--   ./activeshell tests/fuzz_sweep.lua seed=N n=K [as=./activeshell-san] [keep=DIR] [print=1]
local a = shell.args {
  seed = { 1, "the random seed" }, n = { 10, "cases" }, as = { "./activeshell-san", "the program under test" },
  keep = { "", "a folder for the failing cases' commands (kept there)" }, print = { 0, "1: print each case's command" },
  only = { "", "draw only cases of this kind (sweep, merge, emit, output, twice)" },
}
local util = shell.util
local Q = util.quote
math.randomseed(a.seed)
local R = math.random
local function pick(list) return list[R(#list)] end
local function chance(p) return R() < p end
local SWEEP = util.is_file("scripts/sweep.lua") and "scripts/sweep.lua" or error("run from the repository's root")
local AS = a.as
local function abs(p) return p:sub(1, 1) == "/" and p or (os.getenv("PWD") .. "/" .. p) end
AS = AS:find("/") and abs(AS) or AS
SWEEP = abs(SWEEP)
local HAS_GNUPLOT = util.has_command("gnuplot")

-- the point's script: its mode says what it does
local POINT = [[
local a = shell.args { p = { 1, "p" }, mode = { "ok", "what the point does" }, q = { "x", "another value" },
  dt = { "x", "a value" } }
local m = a.mode
if m == "err" then error("E: the point failed") end
if m == "exit" then os.exit(7) end
if m == "kill" then os.execute("kill -KILL $PPID") end
if m == "none" then return end
if m == "cut" then io.write("result status=steady p=1 t=") return end
local st = "steady"
if m == "slow" then
  local s = shell.globe { ntheta = 6, nphi = 8 }
  st = s:run { max_steps = 400000, steady = false }
  if st == "steps" then st = "tmax" end
end
print(shell.util.result_line { status = st, p = a.p, t = 1, q = a.q })
if m == "twice" then print(shell.util.result_line { status = "steady", p = a.p, t = 2 }) end
if m == "after" then io.stdout:flush() os.exit(3) end
if st == "interrupted" then os.exit(130) end
]]
local GOOD = "p,status,t\n1,steady,1\n# the good file's own bytes\n"

-- ---- paths of a case, each with what is expected of it ----
-- bad = a write there must fail (nonzero exit); prot = the file's bytes
-- must be kept (or, for out=, a whole CSV on a failure)
local function out_path()
  return pick {
    { "o.csv" }, { "o.csv" }, { "sub/o.csv" },
    { "good.csv", prot = true },
    { "link.csv", bad = true },                   -- a link to good.csv: refused, the link and good.csv kept
    { "dangling.csv", bad = true },               -- a link to nothing: refused, the link kept
    { "a b'c\"d $(touch PWNED) `x`.csv" },
    { "line\nbreak.csv" },
    { ".", bad = true }, { "sub", bad = true }, { "sub/", bad = true },
    { "/dev/null", device = true }, { "/dev/full", bad = true, device = true }, { "full.csv", bad = true, device = true },
    { "fifo", bad = true }, { "nope/o.csv", bad = true }, { "afile/o.csv", bad = true },
    { "blocked.csv", bad = true }, { "fblocked.csv", bad = true },
    { ("x"):rep(300) .. ".csv", bad = true },
    { "", bad = true, usage = true },
    { "pt.lua", bad = true, script = true },      -- the points' own script
  }
end

local function setup_dir(dir)
  util.mkdir_p(dir .. "/sub"); util.mkdir_p(dir .. "/tmpd"); util.mkdir_p(dir .. "/blocked.csv.tmp")
  util.write_file(dir .. "/pt.lua", POINT, { sync = false })
  util.write_file(dir .. "/good.csv", GOOD, { sync = false })
  util.write_file(dir .. "/good.png", GOOD, { sync = false })
  util.mkdir_p(dir .. "/blocked.png.tmp")
  util.write_file(dir .. "/afile", "a file, not a folder\n", { sync = false })
  os.execute(("cd %s && mkfifo fifo fblocked.csv.tmp && ln -s good.csv link.csv && ln -s nowhere/x dangling.csv && ln -s /dev/full full.csv && mkfifo fifo.png && ln -s /dev/full fullp.png && ln -s /dev/null nullp.png")
    :format(Q(dir)))
end

-- the files a case must leave as they were
local function snapshot(dir)
  local kinds = {}
  for _, f in ipairs { "pt.lua", "good.csv", "good.png", "afile", "fifo", "fifo.png", "fblocked.csv.tmp", "blocked.csv.tmp",
    "blocked.png.tmp" } do
    local path = dir .. "/" .. f
    kinds[f] = (util.kind(path) or "nothing") .. (util.is_file(path) and ("=" .. util.read_file(path)) or "")
  end
  -- the links as links (an output named by a link to a file, or to
  -- nothing, is refused: the link and its file kept)
  local h = io.popen("cd " .. Q(dir) .. " && stat -c '%F %N' link.csv dangling.csv full.csv fullp.png nullp.png /dev/full /dev/null 2>&1")
  kinds.links = h:read("a")
  h:close()
  return kinds
end

-- ---- sweep arguments ----
local MODES_OK = { "ok", "ok", "ok", "slow" }
local MODES_BAD = { "err", "exit", "kill", "none", "cut", "twice", "after" }
local function grid_arg(c)
  local kind = R(12)
  if kind <= 3 then -- a list of modes
    local m = {}
    for i = 1, R(1, 4) do
      if chance(0.2) then m[i] = pick(MODES_BAD); c.point_fails = true else m[i] = pick(MODES_OK) end
      if m[i] == "slow" then c.slow = true end
    end
    return "mode=" .. table.concat(m, ","), #m
  elseif kind <= 6 then -- a good range
    local lo, h = pick { 0, 1, -1, 0.05, 1e-300, 1e300 }, pick { 0.1, 1, 0.25, 3 }
    local n = R(0, 3)
    local hi = lo + n * h
    if lo == 1e300 then h, hi = 1e299, 1e300 + n * 1e299 end
    if lo == 1e-300 then h, hi = 1e-301, 1e-300 + n * 1e-301 end
    return ("q=%.17g:%.17g:%.17g"):format(lo, hi, h), nil
  elseif kind <= 8 then -- a list of values, numbers or words
    local v = {}
    for i = 1, R(1, 3) do v[i] = pick { "1", "2.5", "-0", "1e-320", "0x10", "word", "2^53" } end
    return "q=" .. table.concat(v, ","), nil
  elseif kind <= 9 then -- no range: a value passed on as it is (q is text to the point)
    return pick { "q=nan:1:0.1", "q=0:inf:1", "q=1:2", "q==", "q=0:1:0.5:3", "q=a:b:c" }, nil
  else -- a bad one
    c.usage_or_fail = true
    return pick { "q=1:0:0.1", "q=0:1:0", "q=0:1:-1", "q=0:1:1e-300", "q=0:1e308:1e-310", "q=,", "q=,,,",
      "1q=2", "q", "=3", "q=0:1:1e-320", "q=-1e308:1e308:1e300", "p=1,2 p=3", "script=pt.lua" }, nil
  end
end

local function sweep_case(c)
  local args = { "script=" .. pick { "pt.lua", "pt.lua", "pt.lua", "./pt.lua", "missing.lua", "sub", "fifo" } }
  if args[1] ~= "script=pt.lua" and args[1] ~= "script=./pt.lua" then c.bad_input = true end
  local points, keys = 1, {}
  for _ = 1, R(0, 2) do
    local g, n = grid_arg(c)
    local key = g:match("^([%w_]+)=")
    if key and keys[key] then c.usage = true end
    if key then keys[key] = true end
    args[#args + 1] = g
    if n then points = points * n end
  end
  if chance(0.3) then
    local w = pick { "1", "2", "3", "0", "-1", "1.5", "x", "99999999999", "2147483648", "1000000000", "0x2" }
    args[#args + 1] = "workers=" .. w
    if not math.tointeger(tonumber(w)) or math.tointeger(tonumber(w)) < 1 then c.usage = true end
  end
  local o = out_path()
  c.out = o
  args[#args + 1] = "out=" .. o[1]
  if chance(0.1) then args[#args + 1] = "dt=" .. pick { "1e-2", "'$(touch PWNED)'", "-x", "--help" } end
  return args
end

local function merge_case(c, dir)
  -- a folder of point files as a job list leaves them
  local md = dir .. "/" .. pick { "m", "m", "m d'q", "nope", "afile" }
  local npts = R(1, 4)
  if md:find("nope$") or md:find("afile$") then c.point_fails = true
  else
    util.mkdir_p(md)
    for i = 1, npts do
      local base = ("%s/point_%04d"):format(md, i)
      local what = R(10)
      c.point_fails_before = c.point_fails
      if what <= 5 then
        util.write_file(base .. ".txt", ("result status=steady p=%d t=1\n"):format(i), { sync = false })
        util.write_file(base .. ".exit", "0\n", { sync = false })
      else
        c.point_fails = true
        if what == 6 then util.write_file(base .. ".txt", "result status=steady p=1 t=", { sync = false })
        elseif what == 7 then util.write_file(base .. ".txt", "result status=steady p=1\nresult status=steady p=2\n", { sync = false })
        elseif what == 8 then os.execute("mkfifo " .. Q(base .. ".txt") .. " " .. Q(base .. ".exit"))
        elseif what == 9 then util.mkdir_p(base .. ".txt")
        else
          util.write_file(base .. ".txt", "result status=steady p=1 t=1\n", { sync = false })
          -- (an exit file that is no whole status says nothing: the row stands)
          local e = pick { "3\n", "x", "", "99999999999999999999\n" }
          if e ~= "3\n" and what == 10 then c.point_fails = c.point_fails_before end
          util.write_file(base .. ".exit", e, { sync = false })
        end
      end
    end
  end
  local o = out_path()
  c.out = o
  return { "script=pt.lua", ("mode=%s"):format(("ok,"):rep(npts):sub(1, -2)), "merge=" .. md, "out=" .. o[1] }
end

local function emit_case(c, dir)
  local kind = pick { "parallel", "slurm", "bogus" }
  if kind == "bogus" then c.usage = true end
  local d = pick { "jobs", "jobs", "j b'q", "afile", "/dev/full", "sub/x/y" }
  if d == "afile" or d == "/dev/full" then c.bad_input = true end
  c.emit = kind
  return { "script=pt.lua", "mode=ok,ok", "emit=" .. kind, "dir=" .. d }
end

-- ---- output and picture calls: a chunk for -e ----
local function picture_path()
  return pick {
    { "o.png" }, { "sub/o.svg" }, { "sub" }, { "good.png", prot = true }, { "nullp.png", device = true },
    { "fullp.png", bad = true, device = true }, { "fifo.png", bad = true }, { "nope/o.png", bad = true },
    { "a b'c\"d $(touch PWNED) `x`.png" }, { "line\nbreak.png" }, { "blocked.png", bad = true },
    { ("x"):rep(300) .. ".png", bad = true },
  }
end

local SERIES = "local s = shell.globe{ntheta=4, nphi=6} local v = shell.vtk.series(s, %s, 0.01) s:run{max_steps = 5, steady = false} v:close()"
local function output_call(c)
  local o = out_path()
  if o.script then o = { "pt.lua", prot = true } end -- asked for: a file like any other here
  c.out = o
  local P = ("%q"):format(o[1])
  local calls = {
    ("shell.util.write_file(%s, ('x'):rep(%d))"):format(P, R(0, 200000)),
    ("local r = shell.output.csv(%s, shell.output.series_columns) local s = shell.globe{ntheta=4, nphi=6} for i = 1, %d do r:row(s:observe()) s:step(1) end r:close()"):format(P, R(1, 50)),
    ("shell.output.write_rows(%s, {{a = 1, b = 'x,y'}, {a = 0/0, b = '\\n'}})"):format(P),
    ("shell.globe{ntheta=4, nphi=6}:save(%s)"):format(P),
    ("shell.globe{ntheta=4, nphi=6}:write_vtk(%s, {format = %q})"):format(P, pick { "ascii", "binary" }),
    ("shell.globe{ntheta=4, nphi=6}:write_vtk(%s, {faces = %s})"):format(P, P),
    ("shell.globe{ntheta=4, nphi=6}:export(%s)"):format(P),
    ("shell.vtk.write_pvd(%s, {{t = %s, file = %q}})"):format(P, pick { "0", "1e300", "-0.0", "0/0", "math.huge" },
      pick { "a.vtp", "a\"b<c>&'.vtp", "x\ny.vtp", "" }),
    SERIES:format(P),
    ("local w = shell.util.open(%s) w:write('partial') error('E: before the close')"):format(P),
    ("local w = shell.util.open(%s) w:write('partial') os.exit(0, true)"):format(P),
  }
  if HAS_GNUPLOT then
    local pp = picture_path()
    local PP = ("%q"):format(pp[1])
    calls[#calls + 1] = { pp, ("shell.globe{ntheta=4, nphi=6}:snapshot(%s, {title = 'a\"b`x`$(y)\\n'})"):format(PP) }
    calls[#calls + 1] = { pp, ("shell.plot.series{data = {columns = {t = {1, 2, 3}, A = {1, 0/0, 1e300}}}, y = 'A', out = %s}"):format(PP) }
  end
  local i = R(#calls)
  if i == 10 or i == 11 then c.no_publish = true end -- the file is never published
  if i == 10 then c.fails = true end
  -- (nothing is written, so no bad output shows: exit 0)
  if i == 11 and c.out.device then c.out = { c.out[1], prot = c.out.prot, device = c.out.device, script = c.out.script } end
  local call = calls[i]
  if type(call) == "table" then -- a picture: its own names (a base name draws NAME.png)
    c.out, call = call[1], call[2]
    if c.out[1] == "sub" then c.out = { "sub.png" } end
    c.picture = true
  end
  if i == 6 then c.fails, c.traceback = true, true end -- the faces file is the springs file: refused
  if i == 10 then c.traceback = true end
  if i == 9 then -- a prefix: its files are PREFIX_0000.vtp and PREFIX.pvd (and it makes its folder)
    c.prefix = true
    local pre = c.out[1]
    if pre:find("^/dev/") then pre = "dev.csv" end -- (/dev/null_0000.vtp: a file in /dev)
    c.out = { pre, bad = pre == "" or pre == "sub/" or pre == "afile/o.csv" or #pre > 255, usage = pre == "" or nil }
    call = SERIES:format(("%q"):format(pre))
  end
  -- a core function's refusal of its argument (a non-finite time, an
  -- empty name) is an error with its traceback, exit 1, as the core's are
  if i == 8 and (call:find("t = 0/0", 1, true) or call:find("math.huge", 1, true) or call:find('file = ""', 1, true)) then
    c.fails, c.traceback = true, true
  end
  return call
end

-- ---- running one program ----
-- The program in a session and group of its own (setsid: the same pid),
-- a watchdog beside it (60 s, then SIGKILL: a hang); the signal to it
-- alone or to its group (a Ctrl-C), sent only while it lives (not a
-- zombie: the kill of one that had exited reads as sent).
local function run(dir, argv, sig)
  local cmd = {}
  for i, w in ipairs(argv) do cmd[i] = Q(w) end
  -- (with a signal, no leak check: LeakSanitizer's scan at the exit, after
  -- the status is chosen, is a window where a signal changes nothing)
  local env = "ASAN_OPTIONS=detect_leaks=" .. (sig and 0 or 1) .. " UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 TMPDIR=" .. Q(dir .. "/tmpd")
  local send = ""
  if sig then
    send = ("sleep %.3f; s=$(cut -d' ' -f3 /proc/$a/stat 2>/dev/null); "
      .. "if [ -n \"$s\" ] && [ \"$s\" != Z ]; then /bin/kill -s %s %s$a && echo sent > sent; fi; ")
      :format(sig.delay, sig.name, sig.group and "-- -" or "")
  end
  -- (env: a command run in the background by sh ignores SIGINT from its
  -- start, and so would the program until it sets its handlers)
  local sh = ("cd %s || exit 1; %s env --default-signal=INT,TERM setsid %s > out 2> err & a=$!; (sleep 60; kill -KILL $a 2>/dev/null && echo > hang) "
    .. "> /dev/null 2>&1 & w=$!; %swait $a; echo $? > rc; kill $w 2>/dev/null; pkill -P $w sleep 2>/dev/null; true")
    :format(Q(dir), env, table.concat(cmd, " "), send)
  os.execute("sh -c " .. Q(sh) .. " < /dev/null 2> /dev/null")
  local rc = tonumber(util.read_file(dir .. "/rc"):match("%d+"))
  if util.exists(dir .. "/hang") then rc = 124; os.remove(dir .. "/hang") end
  local sent = util.exists(dir .. "/sent")
  os.remove(dir .. "/sent")
  return rc, util.read_file(dir .. "/out"), util.read_file(dir .. "/err"), sent, table.concat(cmd, " ")
end

-- the processes still running in a case's folder (its workers), by pid
local function left_running(dir)
  local h = io.popen("ps -eo pid=,args=")
  local pids = {}
  for l in h:lines() do
    local pid, args = l:match("^%s*(%d+)%s+(.*)$")
    if pid and args:find(dir, 1, true) and not args:find("ps -eo", 1, true) then pids[#pids + 1] = pid end
  end
  h:close()
  return pids
end

local SH_NOTICES = { "^Killed$", "^Aborted", "^Segmentation fault", "^Terminated$", "^sh: %d+: ?kill: No such process" }
local function bad_stderr(err)
  for line in err:gmatch("([^\n]*)\n") do
    if line:find("Sanitizer") or line:find("runtime error") then return "a sanitizer's report: " .. line end
    if line:find("attempt to %a+ a") or line:find("bad argument #") then return "a Lua error of the library: " .. line end
    if line:find("PWNED") and line:find("not found") then return "a value reached a shell: " .. line end
    local ok = line:find("^activeshell: ") or line == "stack traceback:" or line:sub(1, 1) == "\t"
    for _, h in ipairs(SH_NOTICES) do ok = ok or line:find(h) end
    if not ok then return "a line that is no message (a message on two lines?): " .. util.printable(line:sub(1, 160)) end
  end
  if err ~= "" and err:sub(-1) ~= "\n" then return "stderr does not end with a line break" end
end

-- a CSV written whole: a header, rows of as many fields, a final line break
local function whole_csv(text)
  if text == "" or text:sub(-1) ~= "\n" then return false end
  local rows = util.csv_rows(text)
  if #rows < 1 then return false end
  for _, r in ipairs(rows) do if #r ~= #rows[1] then return false end end
  return true
end

local function check(c, dir, before, rc, so, se, sent)
  if rc == 124 then return "a hang (timeout 60)" end
  local why = bad_stderr(se)
  if why then return why end
  local sig = c.sig
  if sent then
    local want = sig.name == "INT" and 130 or 143
    -- the signal reached the program while it ran: its status says so
    -- (but a program that failed first may report its failure)
    if rc ~= want and not (rc == 1 or rc == 2) then return ("exit status %d after SIG%s, not %d"):format(rc, sig.name, want) end
    if rc == 0 then return ("exit status 0 after SIG%s: the signal was lost"):format(sig.name) end
  else
    if rc > 128 then return ("killed by signal %d"):format(rc - 128) end
    if c.usage and rc ~= 2 then return ("exit status %d for a usage error"):format(rc) end
    local badly = c.usage or c.bad_input or c.out and c.out.bad or c.point_fails or c.fails or c.usage_or_fail
    if badly and rc == 0 and not c.emit then return "exit status 0 after a bad input" end
    if not badly and rc ~= 0 then return ("exit status %d with nothing bad drawn"):format(rc) end
  end
  if rc ~= 0 then
    local last = se:match("([^\n]*)\n$") or ""
    local msg
    for l in se:gmatch("[^\n]+") do if l:find("^activeshell: ") then msg = l end end
    -- (none: a signal's default action, before the program set its handlers)
    if not msg and not (sent and rc == (sig.name == "INT" and 130 or 143)) then return "a failure without a message" end
    if last:sub(1, 1) == "\t" and not c.point_fails and not c.traceback then
      -- (a point's error has its traceback; the driver's one line is last)
      return "a traceback after the program's own message"
    end
  end
  -- the files the case protects: out='s own may change when the program
  -- succeeded, or (a sweep's rows kept on a failure) to a whole CSV
  local after = snapshot(dir)
  local target = c.out and not c.out.script and c.out[1]:gsub("^%./", "")
  for f, k in pairs(before) do
    local now = after[f]
    if now ~= k then
      local sweep_rows = (c.kind == "sweep" or c.kind == "merge") and util.is_file(dir .. "/" .. f)
        and whole_csv(util.read_file(dir .. "/" .. f))
      -- (a signal after an output's rename: the status says the signal)
      if not (f == target and (rc == 0 or sweep_rows or sent)) then
        return ("%s changed (%s)"):format(f, util.printable(after[f]:sub(1, 80)))
      end
    end
  end
  if rc == 0 and c.out and c.out[1] ~= "" and not c.out.device and not c.no_publish and not c.emit and not c.prefix then
    if not util.is_file(dir .. "/" .. c.out[1]) then return "exit status 0 and no out= file" end
  end
  if c.no_publish and not c.out.device and not c.out.prot and not c.out.bad and c.out[1] ~= "" then
    if util.exists(dir .. "/" .. c.out[1]) then return "an unpublished writer's file exists" end
  end
  -- no .tmp or .lock left (the case's own in-the-way ones aside)
  local h = io.popen("cd " .. Q(dir) .. " && find . -name '*.tmp' -o -name '*.lock' -o -name '*.tmp.*'")
  for l in h:lines() do
    if l ~= "./blocked.csv.tmp" and l ~= "./fblocked.csv.tmp" and l ~= "./blocked.png.tmp" then
      h:close()
      return "left behind: " .. util.printable(l)
    end
  end
  h:close()
  -- no temporary folder left, but one the message names (merge= rescues it)
  local t = io.popen("ls -A " .. Q(dir .. "/tmpd"))
  for l in t:lines() do
    if not se:find(l, 1, true) and not sent then t:close() return "a temporary folder left: " .. l end
  end
  t:close()
  if util.exists(dir .. "/PWNED") then return "a value reached a shell (PWNED made)" end
  return nil
end

local root <close> = util.temp_dir()
local failed, kinds = 0, {}
for k = 1, a.n do
  local dir = ("%s/fzsw_%d_%d"):format(root.path, a.seed, k)
  util.mkdir_p(dir)
  setup_dir(dir)
  local c = {}
  local kind0 = a.only ~= "" and a.only or pick { "sweep", "sweep", "sweep", "sweep", "merge", "emit", "output", "output", "twice" }
  local kind = kind0
  c.kind = kind
  kinds[kind] = (kinds[kind] or 0) + 1
  local argv
  if kind == "sweep" then argv = { AS, SWEEP }; for _, w in ipairs(sweep_case(c)) do argv[#argv + 1] = w end
  elseif kind == "merge" then argv = { AS, SWEEP }; for _, w in ipairs(merge_case(c, dir)) do argv[#argv + 1] = w end
  elseif kind == "emit" then argv = { AS, SWEEP }; for _, w in ipairs(emit_case(c, dir)) do argv[#argv + 1] = w end
  else argv = { AS, "-e", output_call(c) } end
  if kind ~= "twice" and chance(kind == "sweep" and 0.35 or 0.15) then
    c.sig = { name = pick { "INT", "TERM" }, delay = R() * (c.slow and 1.5 or 0.6), group = chance(0.3) }
  end
  local before = snapshot(dir)
  local why, cmdline
  if kind == "twice" then
    -- two programs writing one output at once: each whole or refused in
    -- one line; the file afterwards the one or the other's, never a mix
    local name = pick { "o.csv", "good.csv", "sub/o.csv" }
    local n1, n2 = R(1, 3000000), R(1, 3000000)
    local function w(nn, ch) return { AS, "-e", ("shell.util.write_file(%q, ('%s'):rep(%d))"):format(name, ch, nn) } end
    local c1, c2 = {}, {}
    for i, x in ipairs(w(n1, "a")) do c1[i] = Q(x) end
    for i, x in ipairs(w(n2, "b")) do c2[i] = Q(x) end
    cmdline = table.concat(c1, " ") .. " & " .. table.concat(c2, " ")
    os.execute(("cd %s && (timeout 60 %s > out1 2> err1; echo $? > rc1) & (cd %s && timeout 60 %s > out2 2> err2; echo $? > rc2); wait")
      :format(Q(dir), table.concat(c1, " "), Q(dir), table.concat(c2, " ")))
    os.execute("sleep 0.1; while [ ! -s " .. Q(dir .. "/rc1") .. " ]; do sleep 0.1; done")
    local got = util.read_file(dir .. "/" .. name)
    local rcs = { tonumber(util.read_file(dir .. "/rc1")), tonumber(util.read_file(dir .. "/rc2")) }
    for i = 1, 2 do
      local e = util.read_file(dir .. "/err" .. i)
      if rcs[i] ~= 0 and not (rcs[i] == 1 and e:find("^activeshell: [^\n]*another writer[^\n]*\n$")) then
        why = ("writer %d: exit status %d: %s"):format(i, rcs[i], util.printable(e:sub(1, 200)))
      end
    end
    if not why and got ~= ("a"):rep(n1) and got ~= ("b"):rep(n2) then why = ("the file is neither writer's (%d bytes)"):format(#got) end
    if not why and rcs[1] ~= 0 and rcs[2] ~= 0 then why = "both writers refused" end
  else
    local rc, so, se, sent
    rc, so, se, sent, cmdline = run(dir, argv, c.sig)
    why = check(c, dir, before, rc, so, se, sent)
    if why then why = why .. (" (rc=%d; stderr: %s)"):format(rc, util.printable(se:sub(-300))) end
  end
  -- no worker left running (the driver stops them within seconds)
  local pids
  for _ = 1, 40 do
    pids = left_running(dir)
    if #pids == 0 then break end
    os.execute("sleep 0.1")
  end
  if #pids > 0 then
    why = why or ("%d processes left running in the case's folder"):format(#pids)
    for _, p in ipairs(pids) do os.execute("kill -KILL " .. p .. " 2>/dev/null") end
  end
  local sigtext = c.sig and (" [SIG%s%s after %.3f s]"):format(c.sig.name, c.sig.group and " to the group" or "", c.sig.delay) or ""
  if a.print == 1 then print(("-- case %d of seed %d (%s): %s%s"):format(k, a.seed, kind, util.printable(cmdline), sigtext)) end
  if why then
    failed = failed + 1
    local kept = ""
    if a.keep ~= "" then
      util.mkdir_p(a.keep)
      kept = ("%s/seed%d_case%d.sh"):format(a.keep, a.seed, k)
      util.write_file(kept, "# " .. sigtext .. "\n" .. cmdline .. "\n", { sync = false })
      kept = " (kept in " .. kept .. ")"
    end
    print(("not ok - seed %d case %d (%s): %s%s"):format(a.seed, k, kind, why, kept))
    print("#   " .. util.printable(cmdline) .. sigtext)
  end
  os.execute("rm -rf -- " .. Q(dir))
end
local counts = {}
for kk, v in pairs(kinds) do counts[#counts + 1] = kk .. " " .. v end
table.sort(counts)
print(("fuzz_sweep: seed %d, %d cases (%s), %d failed"):format(a.seed, a.n, table.concat(counts, ", "), failed))
if failed > 0 then os.exit(1) end
