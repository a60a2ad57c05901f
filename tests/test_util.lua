-- activeshell.util and the promises built on it: shell quoting (no string
-- reaches a shell), the atomic writer (nothing lost, nothing replaced),
-- path checks, result lines, the error object, installers' handles.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local util = require "activeshell.util"
local q = util.quote
local tmp = T.tmpdir()

-- ---- quoting: every hostile string reaches the program as itself ----
local hostile = { "$(touch PWNED)", "`touch PWNED`", "a'b", "'; touch PWNED; '", "\\", "$HOME", "*", "-n", "",
  "a b\tc", "\n$(touch PWNED)\n", "'$(touch PWNED)'", "\"$(touch PWNED)\"", "x;touch PWNED", "|touch PWNED",
  "&& touch PWNED", "$((1+1))", "!!", "~", "{a,b}", "'\\''" }
local same = 0
for _, s in ipairs(hostile) do
  local h = io.popen("cd " .. q(tmp) .. " && printf %s " .. q(s))
  local got = h:read("a")
  h:close()
  if got == s then same = same + 1 else print("#   quoted " .. ("%q"):format(s) .. " came back as " .. ("%q"):format(got)) end
end
T.ok(same == #hostile, ("util.quote: %d of %d hostile strings reach printf unchanged"):format(same, #hostile))
T.ok(T.read(tmp .. "/PWNED") == nil, "util.quote: no string ran a command")
T.raises(function() q("a\0b") end, "NUL", "util.quote refuses a NUL byte")
T.ok(util.command { "printf", "%s|", "a b", "$(x)" } == "printf '%s|' 'a b' '$(x)'", "util.command quotes each word")

-- ---- util.has_command: a program on PATH, asked of the system ----
-- (it asked a shell's `command -v`, under os.execute: a SIGINT then was
-- lost, a Ctrl-C read as the program missing; and a builtin such as cd
-- counted as a program)
do
  local bin = tmp .. "/hc_bin"
  os.execute("mkdir -p " .. q(bin) .. " && printf '#!/bin/sh\n' > " .. q(bin .. "/runs") .. " && chmod +x " .. q(bin .. "/runs")
    .. " && printf x > " .. q(bin .. "/plain") .. " && mkdir " .. q(bin .. "/adir"))
  local code = ("local u = require 'activeshell.util' print(u.has_command('runs'), u.has_command('plain'), "
    .. "u.has_command('adir'), u.has_command('cd'), u.has_command('nope'), u.has_command(%q))"):format(bin .. "/runs")
  local h = io.popen(("PATH=%s %s -e %s 2>&1"):format(q(bin), q(rawget(_G, "ACTIVESHELL_PROGRAM") or "./activeshell"), q(code)))
  local got = h:read("a")
  h:close()
  T.ok(got == "true\tfalse\tfalse\tfalse\tfalse\ttrue\n",
    "util.has_command: an executable file on PATH or named by its path; not a plain file, a folder, a builtin (cd), a missing one: "
    .. util.printable(got))
end

-- ---- path checks ----
os.execute("mkfifo " .. q(tmp .. "/fifo"))
local f = io.open(tmp .. "/file", "w"); f:write("x"); f:close()
T.ok(util.kind(tmp .. "/file") == "file" and util.kind(tmp) == "directory" and util.kind(tmp .. "/fifo") == "fifo"
  and util.kind("/dev/null") == "char" and util.kind(tmp .. "/none") == nil, "util.kind: file, folder, FIFO, device, missing")
T.ok(util.is_file(tmp .. "/file") and util.is_dir(tmp) and util.exists(tmp .. "/fifo") and not util.exists(tmp .. "/none"),
  "util.is_file, is_dir, exists")
T.raises(function() util.check_path("a\0b") end, "NUL byte", "a path with a NUL byte is refused")
T.raises(function() util.check_path("") end, "file name is required", "an empty path is refused")
T.raises(function() util.check_output(tmp .. "/no/such/x.csv", "out=") end,
  "cannot write out= '" .. tmp .. "/no/such/x.csv': its folder '" .. tmp .. "/no/such' does not exist",
  "an output in a missing folder is refused, naming the folder (it named the .tmp)")
T.raises(function() util.open(tmp .. "/no/such/x.csv") end, "its folder '" .. tmp .. "/no/such' does not exist",
  "util.open: the same")
T.raises(function() util.check_output(tmp .. "/file/x.csv", "out=") end, "'" .. tmp .. "/file' is not a folder",
  "an output under a file: the file is not a folder")
T.raises(function() util.check_output(tmp, "out=") end, "it is a directory", "an output that is a folder is refused")
T.raises(function() util.check_output(tmp .. "/fifo", "out=") end, "a FIFO", "an output that is a FIFO is refused")
T.raises(function() util.check_input(tmp .. "/fifo", "prep=") end, "not a regular file (a FIFO)",
  "an input that is a FIFO is refused before it is opened")
T.ok(util.check_output("/dev/null") == "char", "a character device is an output written through")
local conflicts = { { "a.csv", "./a.csv" }, { "d/a", "d//a" }, { "d/a", "d/./a" }, { "d/e/../a", "d/a" }, { "/x/y", "/x//y/" } }
local refused = 0
for _, c in ipairs(conflicts) do
  if not pcall(util.distinct, { { "out=", c[1] }, { "checkpoint=", c[2] } }) then refused = refused + 1 end
end
T.ok(refused == #conflicts, ("util.distinct: %d of %d spellings of one file refused"):format(refused, #conflicts))
T.ok(pcall(util.distinct, { { "out=", "a.csv" }, { "checkpoint=", "b.ckpt" }, { "prep=", "" } }), "distinct names pass")

-- mkdir -p through the quoting helper: hostile names are made literally
local dir = tmp .. "/$(touch PWNED)/`touch PWNED`/it's"
util.mkdir_p(dir)
T.ok(util.is_dir(dir) and T.read(tmp .. "/PWNED") == nil, "util.mkdir_p makes a hostile name literally, runs nothing")
T.raises(function() util.mkdir_p(tmp .. "/file/sub") end, "cannot make folder", "mkdir_p under a file: an error")

-- ---- the atomic writer ----
local target = tmp .. "/out.csv"
local w = util.open(target)
w:write("a,b\n", "1,2\n")
T.ok(T.read(target) == nil and T.read(target .. ".tmp") ~= nil, "a writer writes the .tmp beside the target")
w:close()
T.ok(T.read(target) == "a,b\n1,2\n" and T.read(target .. ".tmp") == nil, "an explicit close publishes it")
-- every way of abandoning a writer keeps the old file whole
local ways = {
  abort = function() local x = util.open(target); x:write("partial"); x:abort() end,
  gc = function() do local x = util.open(target); x:write("partial") end; collectgarbage(); collectgarbage() end,
  close_on_error = function()
    pcall(function() local x <close> = util.open(target); x:write("partial"); error("boom") end)
  end,
  error_in_write = function() pcall(function() local x = util.open(target); x:write({}) end); collectgarbage() end,
}
local kept = 0
for name, fn in pairs(ways) do
  fn()
  if T.read(target) == "a,b\n1,2\n" and T.read(target .. ".tmp") == nil then kept = kept + 1
  else print("#   " .. name .. " left " .. tostring(T.read(target))) end
end
T.ok(kept == 4, ("abort, __gc, __close on an error, a failed write: %d of 4 keep the old file, no .tmp"):format(kept))
do
  local x <close> = util.open(target)
  x:write("new\n")
end
T.ok(T.read(target) == "new\n", "leaving a <close> scope without an error publishes")
-- two writers of one path in one program would share the .tmp (one inode):
-- the second is refused while the first is open, and allowed once it is not
do
  local target = tmp .. "/two.csv"
  local a = util.open(target)
  a:write("first\n")
  T.raises(function() util.open(target) end, "another writer in this program has it open",
    "a second writer of an open path is refused")
  T.raises(function() shell.output.csv(target, { { "t", "1" } }) end, "another writer in this program has it open",
    "... also through shell.output.csv")
  a:close()
  T.ok(T.read(target) == "first\n", "the first writer's file is published whole")
  local b = util.open(target)
  b:write("second\n")
  b:close()
  local c = util.open(target)
  c:abort()
  do local d = util.open(target) d:write("gone") end
  collectgarbage()
  collectgarbage()
  local e = util.open(target)
  e:write("third\n")
  e:close()
  T.ok(T.read(target) == "third\n", "closed, aborted and collected writers free the path for the next")
  -- one file under two spellings: a linked folder, a relative name
  os.execute("mkdir -p " .. q(tmp .. "/real") .. " && ln -sfn real " .. q(tmp .. "/link"))
  local a2 = util.open(tmp .. "/real/same.csv")
  T.raises(function() util.open(tmp .. "/link/same.csv") end, "another writer in this program has it open",
    "the same file through a linked folder is refused")
  T.raises(function() util.open(tmp .. "/real/../real/same.csv") end, "another writer in this program has it open",
    "... and under another spelling")
  a2:write("kept\n")
  a2:close()
  T.ok(T.read(tmp .. "/real/same.csv") == "kept\n", "the first writer's file is whole")
  -- writers abandoned without a close never block the path
  local blocked = 0
  for i = 1, 200 do
    local ok, x = pcall(util.open, tmp .. "/real/loop.csv")
    if not ok then blocked = blocked + 1 else x:write(i, "\n") if i % 2 == 0 then x:close() end end
  end
  T.ok(blocked == 0 and T.read(tmp .. "/real/loop.csv") == "200\n",
    ("abandoned writers (100 of 200) never block the next open (%d blocked)"):format(blocked))
end
-- a recorder's row names what is wrong with it
do
  local rec = shell.output.csv(tmp .. "/rows.csv", { { "t", "time" }, { "A", "area" } })
  T.raises(function() rec:row { t = 1 } end, "column 'A' of row 1 must be a number (got nil; the row has t)", "a row without a column names it")
  -- a slip of a column's name: the row's names and the nearest, at the
  -- script's line, a usage error (it said "(got nil)", no place, exit 1)
  local ok, e = pcall(function() rec:row { t = 1, a = 2 } end)
  local here = debug.getinfo(1, "S").short_src
  T.ok(not ok and util.is_error(e) and e.exit == 2 and tostring(e):find(here .. ":%d+: output '.-rows.csv': column 'A' of row 1 must be a number %(got nil; did you mean 'a'%? the row has a, t%)$") ~= nil,
    ("a row with a slip of a column's name: the place, the nearest, the row's names, exit 2 (%s)"):format(tostring(e)))
  T.raises(function() rec:row { t = 1, A = "x" } end, 'column \'A\' of row 1 must be a number (got string "x")', "a row's text value is shown")
  T.raises(function() rec:row(5) end, "a row is a table of the columns (got number)", "a row that is not a table is named")
  rec:row { t = 1, A = 2 }
  rec:close()
  T.ok((T.read(tmp .. "/rows.csv") or ""):find("\n1,2\n$"), "the good row is written")
end
-- a NaN cell (a diverged run's last row) is "nan" whatever its sign bit,
-- as on the result line, in a recorder's rows and in write_rows' rows
do
  local nan, pnan = 0 / 0, -(0 / 0)
  local rec = shell.output.csv(tmp .. "/nan.csv", { { "t", "time" }, { "A", "area" }, { "V", "volume" } })
  rec:row { t = 1, A = nan, V = pnan }
  rec:row { t = 2, A = math.huge, V = -math.huge }
  rec:close()
  shell.output.write_rows(tmp .. "/nanrows.csv", { { t = 1, A = nan, V = pnan } }, { "t", "A", "V" })
  local a, b = T.read(tmp .. "/nan.csv") or "", T.read(tmp .. "/nanrows.csv") or ""
  T.ok(a:find("\n1,nan,nan\n2,inf,%-inf\n$") and b == "t,A,V\n1,nan,nan\n",
    ("CSV rows: every NaN as nan, overflows as inf and -inf (%q, %q)"):format(a:match("[^\n]*\n[^\n]*\n$") or a, b))
end
-- write_rows' columns as output.csv takes them, {name, meaning [, unit]}:
-- the names in the header, the meanings in its "# " line (a table was
-- written as "table: 0x..." with every cell empty); anything else refused
do
  local path = tmp .. "/meanings.csv"
  shell.output.write_rows(path, { { p = 0.05, A = 2 }, { p = 0.06, A = 3 } }, { { "p", "pressure" }, { "A", "area", "length^2" } })
  local text = T.read(path) or ""
  T.ok(text == "# p: pressure; A: area [length^2]\np,A\n0.05,2\n0.06,3\n",
    ("write_rows with {name, meaning [, unit]} columns: the meanings line, the names, the cells (%q)"):format(text))
  local back = shell.plot.read_csv(path)
  T.ok(back.columns.A and back.columns.A[2] == 3, "read_csv reads it back past the meanings line")
  T.raises(function() shell.output.write_rows(path, { { p = 1 } }, { "p", 5 }) end,
    "output.write_rows: column 2 must be a name or {name, meaning [, unit]} (got number 5)", "write_rows names a column that is no name")
end
-- a full device: the error names the path and the system's reason; the
-- device stays a device
local ok, err = pcall(function() local x = util.open("/dev/full"); x:write(("x"):rep(100000)); x:close() end)
T.ok(not ok and tostring(err):find("'/dev/full'", 1, true) and tostring(err):find("No space left on device", 1, true),
  "a write to /dev/full fails naming the path and the reason: " .. tostring(err))
T.ok(util.kind("/dev/full") == "char", "/dev/full is still a character device")
T.ok(pcall(util.write_file, "/dev/null", "discarded") and util.kind("/dev/null") == "char", "/dev/null is written through")
T.raises(function() util.open(tmp .. "/fifo") end, "a FIFO", "a FIFO target is refused, not opened")
T.ok(util.kind(tmp .. "/fifo") == "fifo", "the FIFO is left as it was")
T.raises(function() util.open(tmp) end, "a directory", "a folder target is refused")
os.execute("mkfifo " .. q(tmp .. "/blocked.csv.tmp"))
T.raises(function() util.open(tmp .. "/blocked.csv") end, "in the way", "a FIFO where the .tmp goes is refused")
T.ok(getmetatable(err) == util.Error and tostring(err) == err.message, "failures are error objects with __tostring")
T.ok(util.read_file(target) == "new\n", "util.read_file")
T.raises(function() util.read_file(tmp .. "/fifo") end, "a FIFO", "util.read_file refuses a FIFO")

-- ---- error objects ----
local _, ue = pcall(util.usage, "bad argument x")
T.ok(util.is_error(ue) and ue.usage and ue.exit == 2 and tostring(ue) == "bad argument x", "usage errors: exit 2")
local _, re = pcall(util.error, "the run failed", { path = "p" })
T.ok(util.is_error(re) and not re.usage and re.exit == 1 and re.path == "p", "other errors: exit 1, fields kept")

-- ---- result lines: encode and parse are inverse ----
local fields = { status = "steady", model = "m", p = 0.05, steps = 1200, hash = "abc123", zeta = 1.5, A = 3943.25 }
local line = util.result_line(fields, { format = util.full })
local back = util.parse_result(line)
local same_fields = true
for k, v in pairs(fields) do same_fields = same_fields and back[k] == v end
T.ok(line:match("^result status=steady model=m p=") and same_fields, "result_line then parse_result gives the fields back")
T.ok(util.parse_result("not a result") == nil and shell.sweep.parse_result == util.parse_result,
  "parse_result: nil for other lines; sweep uses the one parser")
T.ok(util.result_line { A = 0.1234567891, steps = 7 } == "result steps=7 A=0.123457", "result_line: %.6g, integers whole")
-- the run's p and dt read back as given, in as few digits as do
for _, c in ipairs { { 0.05, "0.05" }, { 0.050000001, "0.050000001" }, { 0.1 + 0.2, "0.30000000000000004" },
                     { 1e-3, "0.001" }, { 0.0500001, "0.0500001" }, { 2, "2" } } do
  local line = util.result_line { p = c[1], dt = c[1] }
  T.ok(line == ("result p=%s dt=%s"):format(c[2], c[2]) and util.parse_result(line).p == c[1],
       ("result_line: p and dt %s read back exactly (%s)"):format(c[2], line))
end

-- a value that is no number (a diverged run's F_net, a runaway state's A)
-- is one word whatever its sign bit: "nan", never printf's "-nan" of 0/0;
-- an overflow "inf" or "-inf" (each field's formatter: %.6g, p and dt's
-- exact one, util.full)
local nan, pnan = 0 / 0, -(0 / 0)
for _, fmt in ipairs { false, util.full } do
  local o = fmt and { format = fmt } or nil
  local nl = util.result_line({ p = nan, dt = pnan, t = nan, A = pnan, F_net = nan, V = math.huge, drift = -math.huge }, o)
  T.ok(nl == "result p=nan dt=nan t=nan A=nan F_net=nan V=inf drift=-inf",
    ("result_line%s: every NaN as nan, overflows as inf and -inf (%s)"):format(fmt and " with util.full" or "", nl))
end

-- ---- output.state_fields: a script's own result line, as paper.run's ----
do
  local s = shell.globe { dt = 1e-2 }
  s.pressure = 0.1
  shell.stop.when(function(sh) return sh.t >= 0.5 end, 10, "my stop"):install(s)
  local reason, st = s:run { tmax = 10, steady = false }
  local evals = s.force_evals -- (before F_net, which evaluates the forces)
  local f = shell.output.state_fields(s, { stats = st, model = "mine" })
  local want = { status = "stopped", model = "mine", p = 0.1, dt = 1e-2, t = s.t, steps = s.steps, A = s:area(),
    AR = s:aspect(), f_lat = s:fraction("lat"), f_long = s:fraction("long"), asym = s:asymmetry(), V = s:volume(),
    integrator = "exp", force_evals = evals, hash = s:hash(), angle = "exact", drift = (s:drift()),
    F_net = s:net_force(), symmetry = "none", p_end = 0.1, stopped_by = "my%20stop" }
  local wrong = {}
  for k, v in pairs(want) do if f[k] ~= v then wrong[#wrong + 1] = ("%s=%s (want %s)"):format(k, tostring(f[k]), tostring(v)) end end
  for k in pairs(f) do if want[k] == nil and k ~= "wall_s" then wrong[#wrong + 1] = "extra " .. k end end
  T.ok(reason == "stopped" and #wrong == 0 and type(f.wall_s) == "number" and f.wall_s >= 0,
    "output.state_fields: the state's fields, status and stopped_by from the run's stats: " .. table.concat(wrong, ", "))
  local g = shell.output.state_fields(s, { status = "diverged", p = 0.05, dt = 0.5, wall_s = 3 })
  T.ok(g.F_net ~= g.F_net and g.p == 0.05 and g.dt == 0.5 and g.wall_s == 3 and g.p_end == 0.1 and g.stopped_by == nil,
    "output.state_fields: the caller's status, p, dt and wall_s; F_net nan after a divergence")
  T.raises(function() shell.output.state_fields(s) end, "give status= (the run's reason",
    "output.state_fields: no status and no stats is refused in one line")
  T.raises(function() shell.output.state_fields(s, { stat = st }) end, "unknown option 'stat' (did you mean 'stats'",
    "output.state_fields: options are strict")
  T.raises(function() shell.output.result(f, { model = "x" }) end, "options go with a shell",
    "output.result: a table of fields takes no options")
  -- output.result(s, o): the one line, the first eleven fields in order, the rest sorted
  local h = io.popen([[./activeshell -q -e 's = shell.globe{dt = 1e-2} local r, st = s:run{tmax = 0.2, steady = false}
local line, f = shell.output.result(s, {stats = st}) io.stderr:write(tostring(line == shell.util.result_line(f)))' 2>&1]])
  local out = h:read("a")
  h:close()
  local keys = {}
  for k in (out:match("^result [^\n]*") or ""):gmatch(" ([%w_]+)=") do keys[#keys + 1] = k end
  local rest = { table.unpack(keys, 12) }
  local sorted_rest = { table.unpack(rest) }
  table.sort(sorted_rest)
  T.ok(table.concat(keys, " ", 1, 11) == "status model p dt t steps wall_s A AR f_lat f_long"
    and table.concat(rest, " ") == table.concat(sorted_rest, " ") and #keys == 21
    and out:find("model=script ", 1, true) and out:find("status=tmax ", 1, true) and out:find("\ntrue$"),
    "output.result(s, o) prints the one line, canonical order, model the script's name: " .. out)
end

-- a point file cut mid-line (a worker stopped by a full disk) is not a row
util.mkdir_p(tmp .. "/sw")
util.write_file(tmp .. "/sw/point_0001.txt", "result status=steady A=3943.25 AR=0.92\n")
util.write_file(tmp .. "/sw/point_0002.txt", "result status=steady A=39")
local mrows = shell.sweep.merge { script = "x.lua", points = { { p = 1 }, { p = 2 } }, dir = tmp .. "/sw" }
T.ok(mrows[1].A == 3943.25 and mrows[2].status == "missing" and mrows[2].A == nil,
  "sweep.merge: a whole result line is a row, a cut one is missing")
-- a backwards range is said as one (it was an empty list, refused later as
-- "grid.p must be a non-empty list"); a range of one point is kept
T.raises(function() shell.sweep.range(1, 0, 0.1) end, "range 1 to 0 by 0.1 has no points: the last value is below the first",
  "sweep.range: a backwards range is named as one")
T.ok(#shell.sweep.range(1, 1, 0.1) == 1, "sweep.range: a range from a to a is one point")
-- a range whose b - a overflows a double: its points counted all the same
-- (it was refused as "more than 10^7 points")
do
  local ok, r = pcall(shell.sweep.range, -1e308, 1e308, 1e307)
  T.ok(ok and #r == 21 and r[1] == -1e308 and r[21] == 1e308 and r[11] == 0,
    "sweep.range(-1e308, 1e308, 1e307): 21 points, the ends and 0 among them (" .. (ok and #r or tostring(r)) .. ")")
  T.raises(function() shell.sweep.range(-1e308, 1e308, 1e300) end, "is more than 10^7 points",
    "sweep.range: an overflowing range of too many points is still refused")
end
-- the sweep's CSV: the swept parameters first, then the result line's order, then the rest
util.write_file(tmp .. "/sw/point_0002.txt", "result status=steady model=m p=2 dt=0.01 t=5 A=4000 zeta_x=1 hash=ab\n")
shell.sweep.merge { script = "x.lua", points = { { tau = 1 }, { tau = 2 } }, dir = tmp .. "/sw", out = tmp .. "/sw.csv" }
local head = io.open(tmp .. "/sw.csv"):read("l")
T.ok(head == "tau,status,model,p,dt,t,A,AR,hash,zeta_x", "sweep CSV columns: swept, the result line's, the rest: " .. head)

-- ---- installers return handles that remove themselves ----
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.1
local rec = shell.output.record(s, tmp .. "/rec.csv", 0.1)
s:run { tmax = 0.5, steady = false }
rec:close()
local ok2, e2 = pcall(s.run, s, { tmax = 1, steady = false })
T.ok(ok2, "output.record: after :close() the next run works (the hook went with it): " .. tostring(e2))
T.ok(#s:stats().callbacks == 0, "output.record: :close() removed its hook")
local rec2 = shell.output.record(s, tmp .. "/rec2.csv", 0.1)
rec2:remove()
T.ok(#s:stats().callbacks == 0 and T.read(tmp .. "/rec2.csv") ~= nil, "output.record: :remove() removes and publishes")
local fw = shell.plot.record_frames(s, tmp .. "/f.frames", 0.5)
s:run { tmax = 2, steady = false }
fw:close()
T.ok(#s:stats().callbacks == 0 and pcall(s.run, s, { tmax = 2.5, steady = false }), "plot.record_frames: :close() removes its hook")
local pr = shell.plot.recorder(s, { period = 1 })
pr:remove()
T.ok(#s:stats().callbacks == 0, "plot.recorder: :remove()")
local id, h = shell.checkpoint.every(s, 10, tmp .. "/c.ckpt")
T.ok(math.type(id) == "integer" and #s:stats().callbacks == 1, "checkpoint.every still returns the hook id")
h:remove()
T.ok(#s:stats().callbacks == 0, "checkpoint.every: its handle's :remove()")

local removed = 0
local objs = { shell.protocol.step(1, 0.2), shell.protocol.ramp { t0 = 0, t1 = 1, p0 = 0, p1 = 1 },
  shell.protocol.table { { 0, 0.1 }, { 1, 0.2 } }, shell.protocol.fn(function() return 0.1 end),
  shell.protocol.constant(0.1), shell.stop.when(function() return false end), shell.models.model1(),
  shell.models.model3 { band = 0.01 } }
for _, o in ipairs(objs) do
  o:install(s)
  local had = #s:stats().callbacks
  o:remove()
  if had > 0 and #s:stats().callbacks == 0 then removed = removed + 1 end
end
T.ok(removed == #objs, ("protocols, stop criteria, rules: %d of %d objects :remove() what they installed"):format(removed, #objs))
T.ok(pcall(s.run, s, { tmax = s.t + 0.5, steady = false }), "the shell runs after the removals")

-- ---- error objects carry the caller's position, as error(msg, 2) did ----
local _, pe = pcall(function() shell.protocol.step("soon", 0.1) end)
T.ok(util.is_error(pe) and pe.usage and tostring(pe):find("test_util.lua:%d+: protocol.step: t must be a finite number"),
  "a usage error names the script's line: " .. tostring(pe))

-- ---- paper.args copies the standard spec ----
local before = {}
for k in pairs(shell.paper.arg_spec) do before[#before + 1] = k end
local a = shell.paper.args({ ramp_time = { 200.0, "ramp" } }, { "p=0.07", "ramp_time=50" })
local after = 0
for _ in pairs(shell.paper.arg_spec) do after = after + 1 end
T.ok(a.p == 0.07 and a.ramp_time == 50 and a.dt == 1e-3, "paper.args(extra, list) parses the standard and extra arguments")
T.ok(after == #before and shell.paper.arg_spec.ramp_time == nil, "paper.args leaves shell.paper.arg_spec unchanged")
local sp = shell.paper.spec { x = { 1, "x" } }
sp.p[1] = 99
T.ok(shell.paper.arg_spec.p[1] == 0.05, "paper.spec: a deep copy")
T.ok(shell.paper.verbosity { verbosity = 0 } == 0 and shell.paper.verbosity {} == (rawget(_G, "ACTIVESHELL_VERBOSITY") or 1),
  "verbosity: a field, the program's setting as fallback")

-- ---- checkpoints: NUL names, FIFOs ----
T.raises(function() s:save(tmp .. "/x\0y") end, "NUL byte", "s:save refuses a NUL byte in the name")
T.ok(T.read(tmp .. "/x") == nil, "... and writes nothing under the cut name")
T.raises(function() shell.load(tmp .. "/fifo") end, "not a regular file (a FIFO)", "shell.load refuses a FIFO before opening")
T.raises(function() shell.checkpoint.load(tmp .. "/fifo") end, "a FIFO", "checkpoint.load refuses a FIFO")
T.raises(function() s:save(tmp .. "/fifo") end, "a FIFO", "s:save refuses a FIFO target")
T.ok(util.kind(tmp .. "/fifo") == "fifo", "the FIFO is still a FIFO")
T.raises(function() s:save() end, "string expected", "s:save without a name: the usual argument error")

-- ---- CSV text fields: a comma, a quote or a line break is quoted ----
do
  local rows = { { claim = "A, B and C", n = 1, v = 0.5 }, { claim = 'the "exact" angle', n = 2, v = 1 / 3 },
    { claim = "plain", n = 3 } }
  local path = tmp .. "/claims.csv"
  shell.sweep.write_csv(path, rows, { "claim", "n", "v" })
  local back = shell.plot.read_csv(path)
  T.ok(back.n == 3 and back.columns.claim[1] == "A, B and C" and back.columns.claim[2] == 'the "exact" angle'
    and back.columns.n[3] == 3 and back.columns.v[1] == 0.5, "write_rows quotes a text with a comma or a quote; read_csv reads it back")
  local py = io.popen(("python3 -c 'import csv,sys; r=list(csv.reader(open(sys.argv[1]))); "
    .. "print(len(r), set(len(x) for x in r), r[1][0], r[2][0])' %s 2>&1"):format(q(path)))
  local out = py:read("a"); py:close()
  T.ok(out == '4 {3} A, B and C the "exact" angle\n', "Python's csv reader sees 3 fields in every row: " .. out)
  -- texts with line breaks, a column named #id, texts that read as numbers
  local hostile = { "two\nlines", "cr\r\nlf", " 12 ", "1e5", "0x10", "#not a comment", 'q"', "" }
  local rows2 = {}
  for i, t in ipairs(hostile) do rows2[i] = { ["#id"] = i, text = t, v = i / 3 } end
  local p2 = tmp .. "/hostile.csv"
  shell.sweep.write_csv(p2, rows2, { "#id", "text", "v" })
  local b2 = shell.plot.read_csv(p2)
  local same = b2.n == #hostile and b2.names[1] == "#id"
  for i, t in ipairs(hostile) do
    same = same and b2.columns.text[i] == t and b2.columns["#id"][i] == i and b2.columns.v[i] == tonumber(("%.10g"):format(i / 3))
  end
  T.ok(same, ("read_csv gives back %d rows of hostile texts as text (line breaks, ' 12 ', 1e5, 0x10, #) and a column #id (%d rows, first column %s)"):format(
    #hostile, b2.n, tostring(b2.names[1])))
  py = io.popen(("python3 -c 'import csv,sys; r=list(csv.reader(open(sys.argv[1], newline=\"\"))); print(len(r), r[1][1] == \"two\\nlines\", r[3][1])' %s 2>&1"):format(q(p2)))
  out = py:read("a"); py:close()
  T.ok(out == "9 True  12 \n", "Python's csv reader sees the same 8 rows and texts: " .. out)
  local r = util.csv_rows('"ab"cd,e\n"name" ,x\n')
  T.ok(#r == 2 and r[1][1] == "abcd" and r[1][2] == "e" and r[2][1] == "name " and r[2][2] == "x",
    "util.csv_rows: what follows a closing quote stays in its field (it began a record of its own)")
  local f = util.csv_split('"x, y",,"a ""q""",z')
  T.ok(#f == 4 and f[1] == "x, y" and f[2] == "" and f[3] == 'a "q"' and f[4] == "z", "util.csv_split: quoted, empty, doubled quotes")
end

-- ---- strict options: a typo is refused, naming the option meant ----
do
  local spec = { chi_c = "finite", K_low = "finite", band = "number" }
  local ok, e = pcall(util.strict_options, "m", { chi_c = 0.1, K_low = 1 }, spec)
  T.ok(ok and e.chi_c == 0.1, "util.strict_options: known options pass and o is returned")
  T.ok(next(util.strict_options("m", nil, spec)) == nil, "util.strict_options: nil is an empty table")
  local function msg(o, ...) local okk, err = pcall(util.strict_options, "m", o, spec, ...); return not okk and tostring(err) or "accepted" end
  T.ok(msg { chi = 1 }:find("m: unknown option 'chi' (did you mean 'chi_c'? it takes K_low, band, chi_c)", 1, true),
    "a start of a name: " .. msg { chi = 1 })
  T.ok(msg { k_low = 1 }:find("did you mean 'K_low'?", 1, true), "another case")
  T.ok(msg { chic = 1 }:find("did you mean 'chi_c'?", 1, true), "a letter fewer")
  T.ok(msg { xyz = 1 }:find("m: unknown option 'xyz' (it takes K_low, band, chi_c)", 1, true), "nothing near")
  T.ok(msg { "positional" }:find("m: an option's key must be a name (got number 1; it takes", 1, true), "a positional entry")
  T.ok(msg { chi_c = "a" }:find("m: option chi_c must be a finite number", 1, true), "a known option's kind is checked")
  T.ok(msg({ extra = 1 }, { extra = "any" }) == "accepted", "several specs are one")
  T.ok(msg { ["a\nb"] = 1 }:find("unknown option 'a\\nb'", 1, true), "a key's control characters are written out")
  local lax = util.options("m", { chi = 1 }, spec)
  T.ok(lax.chi == 1, "util.options itself still leaves unnamed fields alone (its documented contract)")
  T.ok(util.nearest("tmx", { "tmax", "steady" }) == "tmax" and util.nearest("ab", { "abc" }) == nil
    and util.nearest("x", { "y" }) == nil and util.nearest("max_step", { "max_steps", "tmax" }) == "max_steps"
    and util.nearest("record_prepx", { "rec", "record_prep" }) == "record_prep"
    and util.nearest("record_prepx", { "record_prep", "rec" }) == "record_prep"
    and util.nearest("ab1", { "ab3", "ab2" }) == "ab2",
    "util.nearest: edits, starts, short names; a tie to the closer length, then alphabetical, whatever the order")
do -- the core's banded distance against the whole Levenshtein table, the rule written out plainly
  local function edits(a, b)
    local prev = {}
    for j = 0, #b do prev[j] = j end
    for i = 1, #a do
      local cur = { [0] = i }
      for j = 1, #b do cur[j] = math.min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a:byte(i) == b:byte(j) and 0 or 1)) end
      prev = cur
    end
    return prev[#b]
  end
  local function plain(name, names)
    local best, best_d, best_l
    for _, n in ipairs(names) do
      local short, long = name, n
      if #short > #long then short, long = long, short end
      local l, prefix = math.abs(#n - #name), #short >= 3 and long:sub(1, #short) == short
      local d = n:lower() == name:lower() and 0 or prefix and 1 or edits(name, n)
      if d <= 2 and (2 * d < #name or prefix)
          and (not best_d or d < best_d or d == best_d and (l < best_l or l == best_l and n < best)) then
        best, best_d, best_l = n, d, l
      end
    end
    return best
  end
  -- letters of both cases, so that the case-insensitive match is compared too
  local letters = "abcAB"
  local rng, word = 12345, function(r, n) local t = {} for i = 1, n do local k = 1 + r() % #letters t[i] = letters:sub(k, k) end return table.concat(t) end
  local function r() rng = (rng * 1103515245 + 12345) % 2147483648 return rng >> 8 end
  local differ, tried = 0, 3000
  for _ = 1, tried do
    local names = {}
    for i = 1, 1 + r() % 4 do names[i] = word(r, r() % 8) end
    local name = word(r, r() % 8)
    if util.nearest(name, names) ~= plain(name, names) then differ = differ + 1 end
  end
  local big = ("a"):rep(10 * 1024 * 1024)
  local slip = big:sub(1, 5000000) .. "b" .. big:sub(5000002) -- one edit in the middle: the band's own work
  T.ok(differ == 0 and util.nearest(big .. "b", { big, "x" }) == big and util.nearest("abc", { big }) == nil
    and util.nearest(slip, { "x", big }) == big,
    ("util.nearest: the same names as the plain rule in %d random cases (%d differ), 10 MB names"):format(tried, differ))
end
end

-- ---- temp_dir: removed at its scope's end, unless kept ----
do
  local gone, kept
  do
    local d <close> = util.temp_dir()
    gone = d.path
    local f = io.open(d.path .. "/x", "w"); f:write("x"); f:close()
  end
  do
    local d <close> = util.temp_dir()
    kept = d.path
    d:keep()
  end
  T.ok(util.kind(gone) == nil and util.kind(kept) == "directory",
    "util.temp_dir: removed with what it holds when its scope ends; tmp:keep() leaves it")
  os.execute("rm -rf -- " .. q(kept))
end

-- ---- temp_file: an empty file of the program's own, removed as temp_dir's ----
do
  local base = os.getenv("TMPDIR") or "/tmp"
  local closed, kept, collected, removed
  do
    local f <close> = util.temp_file(".x")
    closed = f.path
    T.ok(closed:sub(1, #base + 1) == base .. "/" and closed:match("%.x$") and util.kind(closed) == "file" and
      #util.read_file(closed) == 0, "util.temp_file: a new empty file under $TMPDIR with its suffix (" .. closed .. ")")
  end
  do local f <close> = util.temp_file(); kept = f.path; f:keep() end
  do local f = util.temp_file(); removed = f.path; f:remove(); f:remove() end
  collected = util.temp_file().path
  collectgarbage(); collectgarbage()
  T.ok(util.kind(closed) == nil and util.kind(kept) == "file" and util.kind(removed) == nil and util.kind(collected) == nil,
    "util.temp_file: removed when its scope ends, by f:remove() (once) and by its collection; f:keep() leaves it")
  os.remove(kept)
  T.raises(function() util.temp_file("a/b") end, "suffix", "util.temp_file: a suffix with '/' is refused")
end

-- core.temp_dir and core.temp_file take any table as the owner's
-- metatable (the object is the caller's; what it names goes at the exit
-- all the same): its path is set raw, so no __newindex runs between the
-- making and the owner (one that raised left the name no one's; one that
-- kept it left the object without a path)
do
  local core = require "activeshell.core"
  local stolen
  for _, make in ipairs { core.temp_dir, function(mt) return core.temp_file(".x", mt) end } do
    local ok, o = pcall(make, { __newindex = function() error("no fields here") end })
    local ok2, o2 = pcall(make, { __newindex = function(_, _, v) stolen = v end })
    T.ok(ok and type(rawget(o, "path")) == "string" and ok2 and type(rawget(o2, "path")) == "string" and stolen == nil,
      "a foreign metatable's __newindex never runs: the owner holds its path (" .. tostring(ok and o.path or o) .. ")")
    for _, x in ipairs { ok and o, ok2 and o2 } do if x and rawget(x, "path") then core.remove_tree(rawget(x, "path")) end end
  end
end

-- A second signal's stop at the very return of core.temp_file or
-- core.temp_dir (the signal's hook fires as a C function returns): the
-- file or folder was made but its name, a string, never reached the
-- caller, and stayed (removed only at the exit, for a folder). Both are
-- made with their owner now, which the collection removes.
do
  local core = require "activeshell.core"
  local base = os.getenv("TMPDIR") or "/tmp"
  local function ours()
    local n, p = 0, io.popen("ls -A " .. q(base))
    for name in p:lines() do if name:match("^activeshell[.-]") then n = n + 1 end end
    p:close()
    return n
  end
  local before = ours()
  local cases = {
    { "util.temp_file", core.temp_file, function() local f <close> = util.temp_file(".gp") end },
    { "util.temp_dir", core.temp_dir, function() local d <close> = util.temp_dir() end },
    { "a picture's scratch files", core.temp_file, function() shell.plot.figure(tmp .. "/stop.png", "plot x") end },
  }
  for _, c in ipairs(cases) do
    local passed, err = T.stopped_at(c[2], c[3])
    collectgarbage(); collectgarbage()
    T.ok(passed and ours() == before, ("a stop at the return of %s's maker comes out as the stop and leaves nothing (%d of ours before, %d after; got %s)"):format(
      c[1], before, ours(), tostring(type(err) == "table" and err.message or err)))
  end
end

-- A second signal's stop (raised by the signal's hook, also as a C function
-- returns) passes through the library's own pcalls of its file calls as it
-- is: a VTK series' frame, its hook and its lock, and mkdir_p made their
-- messages of it ("vtk.series: interrupted!", "cannot make folder ...:
-- interrupted!"), a failure of theirs. Raised by a return hook at the inner
-- call.
do
  local INT, stopped_at = T.INTERRUPT, T.stopped_at
  local core = require "activeshell.core"
  local s = shell.globe { ntheta = 4, nphi = 6 }
  local cases = {
    { "vtk.series' frame", s.write_vtk, function() shell.vtk.series(s, tmp .. "/int_a") end },
    { "vtk.series' hook", s.on, function() shell.vtk.series(s, tmp .. "/int_b") end },
    { "vtk.series' lock", util.hold, function() shell.vtk.series(s, tmp .. "/int_c") end },
    { "util.mkdir_p", core.mkdir, function() util.mkdir_p(tmp .. "/int_d/e") end },
  }
  for _, c in ipairs(cases) do
    local passed, err = stopped_at(c[2], c[3])
    T.ok(passed, ("a second signal's stop in %s passes on as it is (got %s)"):format(c[1],
      tostring(type(err) == "table" and err.message or err)))
  end
  collectgarbage()
end

os.execute("rm -rf " .. q(tmp))
T.done()
