-- Helpers every part of the Lua library shares, so that each promise is
-- kept in one place: the error object, POSIX shell quoting, path checks,
-- mkdir -p, the atomic writer and the result line.
--
--   local util = require "activeshell.util"
--   local w <close> = util.open("run.csv")  -- writes run.csv.tmp
--   w:write("t,A\n")                           -- raises on a failed write
--   w:close()                                  -- flush, sync, rename
--
-- A writer is published (renamed onto its name) only by an explicit,
-- successful :close() (or leaving a <close> scope without an error); a
-- finaliser (__gc, __close on an error, the end of the program) removes the
-- temporary file instead.
local U = {}

-- ---- the error object ----

-- Errors of the library are tables {message=, usage=, path=, reason=}
-- printed through __tostring (one line, no traceback). usage = true marks
-- a mistake in the arguments (the program's exit status 2 where main
-- honours `exit`); others are failures of the run or the system (1).
U.Error = {}
U.Error.__index = U.Error
U.Error.__tostring = function(e) return e.message end

function U.is_error(e) return getmetatable(e) == U.Error end

-- U.error(message [, fields]) raises an error object; fields (usage, path,
-- reason, ...) are copied into it.
-- fields.level, as error()'s level, prefixes the position of that caller.
function U.error(msg, fields)
  fields = fields or {}
  if fields.level then
    local up = 1 -- level 1 is the function that called U.error (or U.usage)
    if debug.getinfo(2, "f").func == U.usage then up = 2 end
    local info = debug.getinfo(fields.level + up, "Sl")
    if info and info.currentline and info.currentline > 0 then msg = U.source_name(info) .. ":" .. info.currentline .. ": " .. msg end
  end
  local e = { message = tostring(msg), exit = 1 }
  for k, v in pairs(fields) do if k ~= "level" then e[k] = v end end
  if e.usage then e.exit = 2 end
  error(setmetatable(e, U.Error), 0)
end

-- The error a second SIGINT or SIGTERM raises to stop the Lua code
-- (src/app/signals.c: {message = "interrupted!"}, raised by a hook, also
-- as a C function returns). U.passed_on(pcall(...)) passes it on as it
-- is; a pcall of the library's that made its own message of it (a save's
-- "file:line: interrupted!") had it taken for that call's failure: a
-- periodic save in a run stopped "stopped_by=checkpoint". A callback's
-- copy of it ("in watch 'x': interrupted!") keeps its field interrupt=true.
function U.is_interrupt(err)
  return type(err) == "table" and (rawget(err, "interrupt") == true or rawget(err, "message") == "interrupted!")
end
function U.passed_on(ok, ...)
  if not ok and U.is_interrupt((...)) then error((...), 0) end
  return ok, ...
end
-- U.tidy(f, ...) -> nil, or that stop: f(...) as a cleanup whose failure
-- does not matter (a hook already removed, a file already closed), but
-- the stop caught there is returned, for the caller to raise once the rest
-- of its cleanup is done: swallowed, it was lost (the Lua code went on).
function U.tidy(f, ...)
  local ok, err = pcall(f, ...)
  if not ok and U.is_interrupt(err) then return err end
end

-- U.usage(message): an error in the script's arguments or options.
function U.usage(msg, fields)
  local f = { usage = true }
  for k, v in pairs(fields or {}) do f[k] = v end
  U.error(msg, f)
end

-- ---- arguments of the library's functions ----

-- The folder of the library's own files: a frame there is the library's,
-- not the script's.
local LIB_SOURCE = "@" .. (debug.getinfo(1, "S").source:match("^@(.*/)[^/]*$") or "\0")

-- U.source_name(info) -> the chunk's name of a debug.getinfo "S" table: a
-- file's whole (short_src cuts a long one to 60 bytes, "...tail")
function U.source_name(info)
  U.check("util.source_name", "info", info, "table")
  U.check("util.source_name", "info.source", info.source, "string")
  return info.source:sub(1, 1) == "@" and info.source:sub(2) or info.short_src or info.source
end

-- U.where() -> "file:line: " of the innermost line of a script (the first
-- Lua function on the stack that is not the library's), or "".
function U.where()
  for level = 2, 100 do
    local info = debug.getinfo(level, "Sl")
    if not info then break end
    if info.what ~= "C" and info.currentline > 0 and info.source:sub(1, #LIB_SOURCE) ~= LIB_SOURCE then
      return U.source_name(info) .. ":" .. info.currentline .. ": "
    end
  end
  return ""
end

-- U.misuse(fmt, ...): a script's mistake in calling the library, refused
-- in one line that starts with the script's file:line (U.where). The
-- message is fmt:format(...), or fmt itself when nothing follows it.
function U.misuse(fmt, ...)
  U.usage(U.where() .. (select("#", ...) > 0 and fmt:format(...) or fmt))
end

local function is_shell(v) return getmetatable(v) == "activeshell.shell" end
-- a closed shell refuses every call ("shell has been freed", at the
-- library's line): a function given one says so at the script's
local function is_closed_shell(v) return is_shell(v) and require("activeshell.core").is_closed_shell(v) end

-- A frame's topology (plot.topology): a globe's counts, and every vertex
-- id in range; checked once per table (a movie's frames share one).
local topology_seen = setmetatable({}, { __mode = "k" })
local function topology_ok(topo)
  if topology_seen[topo] then return true end
  local nv, ns, nrings, nphi = topo.nv, topo.ns, topo.nrings, topo.nphi
  local function count(n) return math.type(n) == "integer" and n >= 1 and n < 1 << 31 end
  if not (count(nv) and count(ns) and count(nrings) and count(nphi)) then return false end
  if nphi < 4 or nv ~= nrings * nphi + 2 then return false end
  local function id(i) return math.type(i) == "integer" and i >= 1 and i <= nv end
  if not (id(topo.south) and id(topo.north) and type(topo.a) == "table" and type(topo.b) == "table") then return false end
  for i = 1, ns do if not (id(topo.a[i]) and id(topo.b[i])) then return false end end
  topology_seen[topo] = true
  return true
end
local function finite(v) return type(v) == "number" and v == v and v ~= math.huge and v ~= -math.huge end

-- The kinds U.check knows: what a value of it is called, and its test.
local KINDS = {
  table = { "a table", function(v) return type(v) == "table" end },
  list = { "a list (a table)", function(v) return type(v) == "table" end },
  string = { "a string", function(v) return type(v) == "string" end },
  name = { "a non-empty string", function(v) return type(v) == "string" and v ~= "" end },
  number = { "a number", function(v) return type(v) == "number" end },
  finite = { "a finite number", finite },
  -- as the core takes them: a normal double (a denormal step or period is
  -- refused there), a count of at most 2^62 (its bound of steps)
  positive = { "a positive finite number (at least 2.2250738585072014e-308)", function(v)
    return finite(v) and v >= 2.2250738585072014e-308 end },
  integer = { "an integer", function(v) return math.type(v) == "integer" end },
  count = { "a positive integer (at most 2^62)", function(v) return math.type(v) == "integer" and v >= 1 and v <= 1 << 62 end },
  boolean = { "true or false", function(v) return type(v) == "boolean" end },
  ["function"] = { "a function", function(v) return type(v) == "function" end },
  any = { "any value", function() return true end },
  shell = { "a shell", function(v) return is_shell(v) and not is_closed_shell(v) end },
  -- what plot.capture makes of a shell: positions, spring states, topology
  frame = { "a frame (plot.capture(s) makes one)", function(v)
    local topo = type(v) == "table" and v.topo
    if not (type(topo) == "table" and topology_ok(topo) and type(v.x) == "table" and type(v.st) == "string"
        and #v.st >= topo.ns and type(v.t) == "number" and type(v.p) == "number" and type(v.A) == "number"
        and type(v.AR) == "number") then
      return false
    end
    local x = v.x
    for i = 1, 3 * topo.nv do if type(x[i]) ~= "number" then return false end end -- (a diverged shell's NaN is drawn as gnuplot can)
    return true
  end },
  size = { "a pair {width, height} of positive integers", function(v)
    return type(v) == "table" and math.type(v[1]) == "integer" and math.type(v[2]) == "integer" and v[1] > 0 and v[2] > 0
  end },
}

-- What a wrong value was, for the message: its type, and a scalar's value.
function U.describe(v)
  if is_shell(v) then return is_closed_shell(v) and "a closed shell" or "a shell" end
  local t = type(v)
  if t == "string" then
    local q = ("%q"):format(#v > 40 and v:sub(1, 40) .. "..." or v):gsub("\\\n", "\\n")
    return "string " .. q
  end
  if t == "number" or t == "boolean" then return t .. " " .. tostring(v) end
  return t == "nil" and "nothing" or t
end

-- U.check(fname, what, value, kind) -> value: a usage error, positioned at
-- the script's line, when value is not of kind (a key of KINDS; "kind?"
-- also takes nil): "plot.shape: out must be a string (got number 42)".
function U.check(fname, what, v, kind)
  local optional = type(kind) == "string" and kind:sub(-1) == "?"
  local k = KINDS[optional and kind:sub(1, -2) or kind]
  if not k then U.misuse("util.check: unknown kind %s", U.describe(kind)) end
  if (v == nil and optional) or k[2](v) then return v end
  if is_closed_shell(v) and k == KINDS.shell then U.misuse("%s: %s must be an open shell (got a closed shell)", fname, what) end
  U.misuse("%s: %s must be %s (got %s)", fname, what, k[1], U.describe(v))
end

-- U.colon(method, self [, obj]): the usual slip of obj.method(...) for
-- obj:method(...) refused in one line: self must be obj (or, without obj,
-- a table: an object of the library's, or one made from it).
function U.colon(method, self, obj)
  if rawequal(self, obj) or (obj == nil and type(self) == "table") then return end
  U.misuse("%s: call it with a colon, as %s(...) (its object was %s)", method, method, U.describe(self))
end

-- U.options(fname, o, spec) -> o (a new empty table for nil): o must be a
-- table, and each field named in spec of its kind or nil (U.check).
-- Fields that spec does not name are left alone.
function U.options(fname, o, spec)
  U.check("util.options", "spec", spec, "table")
  if o == nil then return {} end
  U.check(fname, "its options", o, "table")
  for key, kind in pairs(spec) do
    local v = o[key]
    if v ~= nil then U.check(fname, "option " .. key, v, kind) end
  end
  return o
end

-- U.nearest(name, names) -> the name of names a slip of the keyboard away
-- from name (the same but for case, one the start of the other with 3
-- letters or more, or at most 2 edits and fewer than half its letters),
-- or nil. Of two as near, the one of the closer length, then the first in
-- alphabetical order.
function U.nearest(name, names)
  U.check("util.nearest", "name", name, "string")
  U.check("util.nearest", "names", names, "list")
  for i, n in ipairs(names) do U.check("util.nearest", ("names[%d]"):format(i), n, "string") end
  -- the core's rule, the one the options of its own functions are checked by
  return require("activeshell.core").nearest(name, names)
end

-- U.strict_options(fname, o, spec [, more...]) -> o: U.options over the
-- specs together, and a field that none of them names is refused as an
-- unknown option ("models.model1: unknown option 'chi' (did you mean
-- 'chi_c'? it takes K_low, chi_c)"): a typo is an error, not a default.
function U.strict_options(fname, o, spec, ...)
  local all = {}
  for _, sp in ipairs { spec, ... } do
    U.check("util.strict_options", "spec", sp, "table")
    for k, kind in pairs(sp) do all[k] = kind end
  end
  o = U.options(fname, o, all)
  for key in pairs(o) do
    if all[key] == nil then
      local names = {}
      for k in pairs(all) do names[#names + 1] = k end
      table.sort(names)
      local takes = #names > 0 and "it takes " .. table.concat(names, ", ") or "it takes none"
      if type(key) ~= "string" then
        U.misuse("%s: an option's key must be a name (got %s; %s)", fname, U.describe(key), takes)
      end
      local near = U.nearest(key, names)
      U.misuse("%s: unknown option '%s' (%s%s)", fname, U.printable(key),
        near and ("did you mean '%s'? "):format(near) or "", takes)
    end
  end
  return o
end

-- ---- shell quoting ----

-- U.quote(s) -> s as one POSIX shell word: single quotes, a ' inside as
-- '\''. Nothing inside single quotes is expanded ($, `, \, globbing); a NUL
-- byte cannot be passed to a program at all and is refused.
function U.quote(s)
  s = tostring(s)
  if s:find("\0", 1, true) then U.usage(("a NUL byte cannot be passed to a program (in %q)"):format(s)) end
  if s ~= "" and s:match("^[%w%._/=:+,@%%-]+$") and s:sub(1, 1) ~= "-" then return s end
  return "'" .. s:gsub("'", "'\\''") .. "'"
end

-- U.command{argv...} -> a command line with every word quoted.
function U.command(argv)
  U.check("util.command", "argv", argv, "list")
  local parts = {}
  for i, a in ipairs(argv) do parts[i] = U.quote(a) end
  return table.concat(parts, " ")
end

-- U.has_command(name) -> true when the program name is on PATH, asked of
-- the system (core.find_program), not of a shell: a SIGINT during
-- os.execute's `command -v` was lost, and a Ctrl-C killed the shell and
-- read as the program missing
function U.has_command(name)
  U.check("util.has_command", "the name", name, "string")
  if name == "" or name:find("\0", 1, true) then return false end
  return require("activeshell.core").find_program(name) ~= nil
end

-- U.execute(cmd) -> ok, output, how, code: runs the command line cmd (its
-- words quoted by the caller) with its standard error joined to its
-- output, which is returned, and the status as io.popen's close gives it
-- (how "exit" or "signal"). Not os.execute: system() ignores SIGINT while
-- its child runs, so a Ctrl-C sent to this program alone was lost (a
-- script that drew a picture went on and exited 0), and one sent to the
-- terminal's group killed the child and read as the child's failure.
function U.execute(cmd)
  U.check("util.execute", "the command", cmd, "string")
  local h, err = io.popen(cmd .. " 2>&1")
  if not h then return false, tostring(err), "exit", 127 end
  local parts = {}
  while true do
    local chunk, _, code = h:read(4096)
    if chunk then parts[#parts + 1] = chunk
    elseif code ~= 4 then break end -- 4: EINTR, a signal came; the child goes on
  end
  local ok, how, code = h:close()
  return ok == true, table.concat(parts), how, code
end

-- ---- paths ----

-- U.check_path(path, what) -> path: a non-empty string without a NUL
-- byte (the C library would silently cut the name there).
-- what a file is to its caller, for messages ("input", "checkpoint"): a
-- string, or nil for the default (a table was quoted by its address:
-- "cannot write table: 0x55d0 'out.csv'")
local function check_role(fname, what)
  if what ~= nil and type(what) ~= "string" then
    U.misuse("%s: what must be a string naming the file (got %s)", fname, U.describe(what))
  end
end

function U.check_path(path, what)
  check_role("util.check_path", what)
  what = what or "path"
  if type(path) ~= "string" or path == "" then
    U.misuse("%s: a file name is required (%s)", what, path == "" and "got an empty string"
      or "string expected, got " .. type(path))
  end
  if path:find("\0", 1, true) then
    U.misuse("%s '%s': a file name cannot contain a NUL byte", what, (path:gsub("%z", "\\0")))
  end
  return path
end

-- U.kind(path) -> "file", "directory", "fifo", "char" (a character device
-- such as /dev/null), "block", "socket", "other", or nil when nothing is
-- there. Asked of stat(2) (core.kinds), so that nothing is opened: opening
-- a FIFO would block.
-- U.kinds(a [, b]) -> the kinds of a and b (see U.kind).
function U.kinds(a, b)
  U.check_path(a)
  if b then U.check_path(b) end
  local ka, kb = require("activeshell.core").kinds(a, b)
  return ka or nil, kb or nil
end

function U.kind(path) return (U.kinds(path)) end

function U.exists(path) return U.kind(path) ~= nil end
function U.is_file(path) return U.kind(path) == "file" end
function U.is_dir(path) return U.kind(path) == "directory" end

local KIND_WORDS = { fifo = "a FIFO", char = "a character device", block = "a block device", socket = "a socket",
  other = "not a regular file", directory = "a directory" }

-- U.dirname(path) -> the folder holding path ("." for a bare name).
function U.dirname(path)
  U.check("util.dirname", "path", path, "string")
  local d = path:match("^(.*)/[^/]*$")
  if d == nil then return "." end
  if d == "" then return "/" end
  return d
end

-- The system's reason from a message of io.open ("name: reason").
local function reason_of(msg, name)
  msg = tostring(msg)
  if name and msg:sub(1, #name + 2) == name .. ": " then return msg:sub(#name + 3) end
  return msg
end

-- U.mkdir_p(dir): dir and its parents (as mkdir -p, by core.mkdir: no
-- child process, where `mkdir -p` under io.popen was killed by a Ctrl-C
-- and read as "mkdir failed"); an error names the folder and the reason.
function U.mkdir_p(dir)
  U.check_path(dir, "mkdir")
  if U.kind(dir) == "directory" then return dir end
  local ok, err = U.passed_on(pcall(require("activeshell.core").mkdir, dir))
  if not ok or U.kind(dir) ~= "directory" then
    local why = ok and "not made" or U.reason(err):gsub("^cannot create folder ", "")
    if why:sub(1, #dir + 4) == "'" .. dir .. "': " then why = why:sub(#dir + 5) end
    U.error(("cannot make folder '%s': %s"):format(dir, why), { path = dir })
  end
  return dir
end

-- U.reason(err) -> the message of an error value (an error object's, or
-- the string) without a leading "file:line: ": the reason, where the
-- caller names its own failure
function U.reason(err)
  return (tostring(type(err) == "table" and err.message or err):gsub("^[^\n]-:%d+: ", ""))
end

-- U.args_given[a] -> {key = "key=value"} of the arguments that the
-- command line gave to the table a of shell.args (weak: no table kept)
U.args_given = setmetatable({}, { __mode = "k" })

-- U.hold(path, what) -> an object to close: the lock of PATH.lock
-- (src/io/tmplock.c), held while an output made of many writes is being
-- made (a run's checkpoints, a VTK series), so that a second program (or
-- a second writer here) is refused at its start instead of writing over
-- the first's files in turn. Closing it, or its collection, removes the
-- lock file while it still holds its lock (lock:remove: the file it
-- holds, and empty, as the library makes them: one with bytes in it is
-- someone's, kept); one left by a killed program blocks nothing, and the
-- next holder removes it (it stayed for ever: only a file the holder had
-- made was removed). A character device (checkpoint=/dev/null) is held by
-- no file.
local Hold = {}
Hold.__index = Hold
function Hold:release()
  if self.lock then
    -- (before the release: an acquirer that locks the unlinked file after
    -- it finds the name gone, and takes the lock again: src/io/tmplock.c)
    self.lock:remove(self.name)
    self.lock:release()
    self.lock = nil
  end
end
Hold.close = Hold.release
Hold.__close = Hold.release
Hold.__gc = Hold.release
function U.hold(path, what)
  check_role("util.hold", what)
  what = what or "output" -- (it said "cannot write nil 'PATH'")
  U.check_path(path, what)
  if U.kind(path) == "char" then return setmetatable({}, Hold) end
  local name = path .. ".lock"
  local lock, made = require("activeshell.core").lock(name)
  if not lock then U.error(("cannot write %s '%s': %s"):format(what, path, made), { path = path }) end
  -- (an os.exit without closing the state collects nothing: the file was
  -- left, as a killed program's; it goes at the exit while still held)
  lock:remove_at_exit(name)
  return setmetatable({ name = name, lock = lock, made = made }, Hold)
end

-- U.temp_dir() -> a new folder of the program's own, as an object to
-- close: `local tmp <close> = util.temp_dir()`, then tmp.path. Leaving its
-- scope, normally or by an error (a signal's included), removes it and
-- what it holds; tmp:remove() does it sooner, and tmp:keep() leaves it
-- (the only copy of what it holds, say) for the caller to name. The
-- folder records its owner (src/lua/lua_temp_dirs.c), so that one a
-- killed program left (SIGKILL: nothing could remove it) is listed by
-- U.stale_temp_dirs(), once its owner is gone; a kept one loses its
-- record (it is the caller's to name, and never listed).
local TempDir = {}
TempDir.__index = TempDir
-- (core.remove_tree, not os.execute's rm -rf: a SIGINT meanwhile was lost)
function TempDir:remove()
  if self.path and not self.kept then require("activeshell.core").remove_tree(self.path) end
  self.kept = true
end
function TempDir:keep()
  if self.path and not self.kept then require("activeshell.core").temp_dir_keep(self.path) end
  self.kept = true
end
TempDir.__close = TempDir.remove
TempDir.__gc = TempDir.remove
-- (made with its metatable by core.temp_dir itself: a stop at its return
-- leaves a TempDir for the collector, not a folder no one owns)
function U.temp_dir()
  local ok, tmp = U.passed_on(pcall(require("activeshell.core").temp_dir, TempDir))
  if not ok then U.error(U.reason(tmp)) end
  return tmp
end

-- U.temp_file([suffix]) -> a new empty file of the program's own under
-- $TMPDIR (mkstemps: its name no other program's), as an object to close:
-- f.path; leaving its scope, f:remove() or its collection removes it, and
-- f:keep() leaves it (a script kept to reproduce a failure); one neither
-- removed nor kept goes at the exit, os.exit's included. Every removal
-- goes through the object, so that the name, free again, is never removed
-- later as another program's file.
local TempFile = {}
TempFile.__index = TempFile
-- (either way the exit leaves the name alone: free again, it may be another's)
function TempFile:remove()
  if self.path and not self.kept then
    os.remove(self.path)
    require("activeshell.core").temp_file_forget(self.path)
  end
  self.kept = true
end
function TempFile:keep()
  if self.path and not self.kept then require("activeshell.core").temp_file_forget(self.path) end
  self.kept = true
end
TempFile.__close = TempFile.remove
TempFile.__gc = TempFile.remove
function U.temp_file(suffix)
  -- (here, at the script's line: the core's refusal inside the pcall below
  -- was rewritten as a runtime error at this file's)
  U.check("util.temp_file", "suffix", suffix, "string?")
  if #(suffix or "") > 32 or (suffix or ""):find("/", 1, true) then
    U.misuse("util.temp_file: suffix must be at most 32 bytes, without '/' (got %s)", U.describe(suffix))
  end
  local ok, f = U.passed_on(pcall(require("activeshell.core").temp_file, suffix, TempFile))
  if not ok then U.error(U.reason(f)) end
  return f
end

-- U.stale_temp_dirs() -> the temporary folders (U.temp_dir's) under
-- $TMPDIR that a program now gone left: none when they cannot be listed.
function U.stale_temp_dirs()
  local ok, dirs = U.passed_on(pcall(require("activeshell.core").stale_temp_dirs))
  return ok and dirs or {}
end

-- U.check_input(path, what) -> path: an existing regular file that can be
-- read; refused before it is opened when it is a FIFO, a device or a
-- folder (a FIFO would block the open).
function U.check_input(path, what)
  check_role("util.check_input", what)
  what = what or "input"
  U.check_path(path, what)
  local k = U.kind(path)
  -- (at the script's line: plot.read_csv of a missing file had none)
  if k == nil then U.error(("%s%s '%s': cannot open: No such file or directory"):format(U.where(), what, path), { path = path }) end
  if k ~= "file" then
    U.error(("%s%s '%s': not a regular file (%s)"):format(U.where(), what, path, KIND_WORDS[k]), { path = path })
  end
  return path
end

-- A new file's folder, named when it is missing or not a folder (the
-- system's reason named the .tmp: "'d/x.csv.tmp': No such file or directory").
local function check_folder(what, path)
  local folder = path:match("^(.*)/[^/]*$")
  if not folder or folder == "" then return end
  local fk = U.kind(folder)
  if fk == nil then
    U.error(("cannot write %s '%s': its folder '%s' does not exist"):format(what, path, folder), { path = path })
  elseif fk ~= "directory" then
    U.error(("cannot write %s '%s': '%s' is not a folder"):format(what, path, folder), { path = path })
  end
end

-- A symbolic link at an output's name would be replaced by the file (the
-- .tmp renamed onto it): refused, naming its target (src/io/tmplock.c).
local function refuse_link(what, path)
  local why = require("activeshell.core").link_refused(path)
  if why then U.error(("cannot write %s '%s': %s"):format(what, path, why), { path = path, usage = true }) end
end

-- U.check_output(path, what) -> kind of what is there now: refuses, before
-- any work, a name the atomic writer could not publish (a folder, a FIFO,
-- a socket, a block device; a missing or unwritable folder, found by
-- creating and removing the temporary file).
function U.check_output(path, what)
  check_role("util.check_output", what)
  what = what or "output"
  U.check_path(path, what)
  refuse_link(what, path)
  local k, tk = U.kinds(path, path .. ".tmp")
  if k == "char" then
    local f, err = io.open(path, "ab")
    if not f then U.error(("cannot write %s '%s': %s"):format(what, path, reason_of(err, path)), { path = path }) end
    f:close()
    return k
  end
  if k ~= nil and k ~= "file" then
    U.error(("cannot write %s '%s': it is %s"):format(what, path, KIND_WORDS[k]), { path = path, usage = true })
  end
  if k == nil then check_folder(what, path) end
  local tmp = path .. ".tmp"
  if tk ~= nil and tk ~= "file" then
    U.error(("cannot write %s '%s': '%s' is in the way (%s)"):format(what, path, tmp, KIND_WORDS[tk]), { path = path })
  end
  -- the folder's and the .tmp's writability, probed under the .tmp's lock:
  -- a .tmp made and removed without it could be another writer's by then
  local lock, made = require("activeshell.core").lock(tmp)
  if not lock then U.error(("cannot write %s '%s': %s"):format(what, path, made), { path = path }) end
  if made then os.remove(tmp) end
  lock:release()
  return k
end

-- A path as the system sees it, for comparing names: "./a//b/" -> "a/b".
local function normal(path)
  local abs = path:sub(1, 1) == "/"
  local parts = {}
  for seg in path:gmatch("[^/]+") do
    if seg == ".." and #parts > 0 and parts[#parts] ~= ".." then parts[#parts] = nil
    elseif seg ~= "." then parts[#parts + 1] = seg end
  end
  return (abs and "/" or "") .. table.concat(parts, "/")
end

-- U.distinct{{what, path}, ...}: refuses the same file named for two
-- outputs (or an output and an input); empty names are skipped. Names are
-- compared as the system reads them, and an existing file also by its
-- device and inode (core.file_id): a script named by its absolute path
-- and out= by a relative one are one file.
function U.distinct(list)
  U.check("util.distinct", "its list", list, "list")
  local seen = {}
  for i, e in ipairs(list) do
    U.check("util.distinct", ("entry %d"):format(i), e, "table")
    local what, path = e[1], e[2]
    if path and path ~= "" then
      U.check_path(path, what)
      -- a character device (/dev/null) may take any number of outputs
      if U.kind(path) ~= "char" then
        local n, id = normal(path), require("activeshell.core").file_id(path)
        local other = seen[n] or (id and seen["\0" .. id])
        if other then U.usage(("%s and %s name the same file '%s'"):format(other, what, path), { path = path }) end
        seen[n] = what
        if id then seen["\0" .. id] = what end
      end
    end
  end
end

-- ---- the atomic writer ----

local Writer = {}
Writer.__index = Writer

-- The temporary files of this program's open writers, by the file they
-- are (device and inode, whatever the spelling of the name): a second
-- writer of one path would write into the first's file and the first's
-- close would publish both. Weak: an abandoned writer goes with the
-- collector (its finalizer removes its file).
local open_tmp = setmetatable({}, { __mode = "v" })
local function forget(w)
  if w.key and open_tmp[w.key] == w then open_tmp[w.key] = nil end
end
local function open_writer(name)
  local id = require("activeshell.core").file_id(name)
  if not id then return nil end
  -- perhaps abandoned: let the collector finish it first (holding no
  -- reference to it meanwhile)
  if open_tmp[id] and not open_tmp[id].done then collectgarbage() end
  local other = open_tmp[id]
  return other and not other.done and other or nil
end

local function writer_fail(w, what, err)
  local reason = reason_of(err, w.name)
  w:abort()
  U.error(("cannot %s %s '%s': %s"):format(what, w.what, w.path, reason), { path = w.path, reason = reason })
end

-- a writer with o.keep: the bytes after the kept ones are dropped at its
-- first write (or its close), never before (a refused resume= leaves the
-- .tmp as it was)
local function drop_rest(w)
  if not w.keep then return end
  local ok, err = w.lock:truncate(w.keep)
  w.keep = nil
  if not ok then writer_fail(w, "write", err) end
end

-- w:write(...) -> w; any failure removes the temporary file and raises
-- (but a writer of o.keep's: its .tmp is left, the kept bytes first).
function Writer:write(...)
  if not self.f then U.error(("cannot write %s '%s': the file is closed"):format(self.what, self.path), { path = self.path }) end
  drop_rest(self)
  local ok, err = self.f:write(...)
  if not ok then writer_fail(self, "write", err) end
  return self
end

function Writer:flush()
  if not self.f then return self end
  local ok, err = self.f:flush()
  if not ok then writer_fail(self, "write", err) end
  return self
end

-- w:fsync() -> w: flushed, and the temporary file's data on the disk
-- (fsync); a failure as a failed write's. A device is only flushed.
function Writer:fsync()
  self:flush()
  if self.f and not self.direct then
    local ok, why = require("activeshell.core").fsync(self.name)
    if not ok then writer_fail(self, "sync", why) end
  end
  return self
end

-- w:kept() -> the bytes o.keep kept (what the .tmp held at the open: as
-- many as it had, up to o.keep), read from the locked file
function Writer:kept()
  if not (self.f and self.kept_bytes) then return nil end
  local f = self.f
  f:seek("set", 0)
  local text = f:read(self.kept_bytes) or ""
  f:seek("set", self.kept_bytes)
  return text
end

-- w:close() -> path: flush, close, sync, then rename onto the final name.
-- Closing twice is a no-op; a failure leaves the final name untouched.
function Writer:close()
  if self.done then return self.path end
  local f = self.f
  if not f then U.error(("cannot close '%s': it was abandoned"):format(self.path), { path = self.path }) end
  drop_rest(self)
  local ok, err = f:flush()
  local cok, cerr = f:close()
  self.f = nil
  if not ok or not cok then writer_fail(self, "write", err or cerr) end
  if not self.direct then
    if self.sync then
      local synced, why = require("activeshell.core").fsync(self.name)
      if not synced then writer_fail(self, "sync", why) end
    end
    local rok, rerr = os.rename(self.name, self.path)
    if not rok then writer_fail(self, "rename the temporary file onto", reason_of(rerr, self.name)) end
  end
  self.done = true
  forget(self)
  if self.lock then self.lock:release() end -- after the rename: see U.open
  return self.path
end

-- w:abort(): the temporary file is removed, the final name never touched
-- (but o.keep's, and once w:keep_on_abort() has run: left as it is).
function Writer:abort()
  if self.done then return end
  self.done = true
  forget(self)
  local stop = self.f and U.tidy(self.f.close, self.f)
  self.f = nil
  if not self.direct and not self.kept_bytes and not self.leave_tmp then os.remove(self.name) end
  if self.lock then self.lock:release() end
  if stop then error(stop, 0) end
end

-- w:keep_on_abort(): the temporary file holds bytes that something else
-- now refers to (paper.run's out=: rows a checkpoint recorded), so every
-- abort from here on leaves it as a killed writer would: a failed write
-- or close, and a close that a second signal stopped half-way, whose
-- writer __gc then collected (it removed the .tmp: every row was lost).
function Writer:keep_on_abort()
  self.leave_tmp = true
  return self
end

-- w:leave(): closed where it stands, the temporary file left as a killed
-- writer leaves it (flushed, never renamed), the final name never touched:
-- for a file whose rows a later run takes from there (paper.run's out= of
-- a run resume= continues).
function Writer:leave()
  if self.done then return end
  self.done = true
  forget(self)
  local stop
  if self.f then stop = U.tidy(self.f.flush, self.f); stop = U.tidy(self.f.close, self.f) or stop end
  self.f = nil
  if self.lock then self.lock:release() end
  if stop then error(stop, 0) end
end

-- w:replace(text) -> true, or nil and the system's reason: closed, the
-- temporary file made to hold text instead, never renamed onto the final
-- name: for the rows a killed run left there, which a refused resume= of
-- paper.run puts back (their only copy was in memory). Under the .tmp's
-- lock, atomically: what this writer wrote there is emptied (its room on
-- a full disk is text's), then core.replace writes text to a new file
-- beside it, synced, and renames it over; a failure leaves the .tmp empty.
function Writer:replace(text)
  if self.done then return nil, "the writer was closed" end
  self.done = true
  forget(self)
  local stop = self.f and U.tidy(self.f.close, self.f)
  self.f = nil
  local ok, why = true, nil
  if not self.direct then ok, why = require("activeshell.core").replace(self.name, text, true) end
  if self.lock then self.lock:release() end
  if stop then error(stop, 0) end
  return ok, why
end

Writer.__gc = function(w) w:abort() end

-- U.is_writer(v): is v a writer of U.open?
function U.is_writer(v) return getmetatable(v) == Writer end
Writer.__close = function(w, err)
  if err ~= nil then w:abort() else w:close() end
end

-- U.open(path [, o]) -> writer for path (o.sync = false: no fsync; o.temp:
-- a scratch file the library names itself, neither examined nor synced;
-- o.keep = n: the .tmp there is opened as it is, not emptied, to go on
-- after its first n bytes, w:kept() reads them, and what followed them is
-- dropped only at the first write or the close; an abort leaves the .tmp:
-- paper.run's resume= of a killed run's out=).
-- An existing character device (/dev/null) is written through; a folder,
-- FIFO, socket or block device is refused.
function U.open(path, o)
  o = U.strict_options("util.open", o, { what = "string", sync = "boolean", temp = "boolean", keep = "integer" })
  U.check_path(path, o.what or "output")
  local k, tk
  if not o.temp then
    refuse_link(o.what or "output", path)
    k, tk = U.kinds(path, path .. ".tmp")
  end
  if k ~= nil and k ~= "file" and k ~= "char" then
    U.error(("cannot write %s '%s': it is %s"):format(o.what or "output", path, KIND_WORDS[k]),
      { path = path, usage = true })
  end
  local w = { what = o.what or "output", path = path, direct = k == "char", sync = o.sync ~= false and not o.temp }
  w.name = w.direct and path or path .. ".tmp"
  if k == nil then check_folder(w.what, path) end
  if not w.direct then
    if tk ~= nil and tk ~= "file" then
      U.error(("cannot write %s '%s': '%s' is in the way (%s)"):format(w.what, path, w.name, KIND_WORDS[tk]),
        { path = path })
    end
    local other = open_writer(w.name)
    if other then
      U.error(("cannot write %s '%s': another writer in this program has it open (%s); close that one first")
        :format(w.what, path, other.what), { path = path })
    end
    -- another program writing the same output holds the temporary file's
    -- lock (src/io/tmplock.c) from before its truncation until after its
    -- rename: writing into it too would publish a mix of both
    if not o.temp then
      local lock, made = require("activeshell.core").lock(w.name)
      if not lock then U.error(("cannot write %s '%s': %s"):format(w.what, path, made), { path = path }) end
      w.lock, w.made = lock, made
    end
  end
  if o.keep and (w.direct or o.temp or tk ~= "file" or o.keep < 0) then
    if w.lock then w.lock:release() end
    U.error(("cannot write %s '%s': no '%s' to keep"):format(w.what, path, w.name), { path = path })
  end
  local f, err = io.open(w.name, w.direct and "ab" or o.keep and "r+b" or "wb")
  if not f then
    if w.lock then
      if w.made then os.remove(w.name) end -- never another's file
      w.lock:release()
    end
    U.error(("cannot write %s '%s': %s"):format(w.what, path, reason_of(err, w.name)), { path = path })
  end
  w.f = f
  if o.keep then
    w.kept_bytes = math.min(o.keep, f:seek("end") or 0)
    w.keep = w.kept_bytes
    f:seek("set", w.kept_bytes)
  end
  if not w.direct then
    w.key = require("activeshell.core").file_id(w.name)
    if w.key then open_tmp[w.key] = w end
  end
  return setmetatable(w, Writer)
end

-- U.write_file(path, text [, o]): the whole file at once, atomically.
function U.write_file(path, text, o)
  if type(text) ~= "number" then U.check("util.write_file", "text", text, "string") end
  local w = U.open(path, o)
  w:write(text)
  return w:close()
end

-- U.read_file(path [, what]) -> contents of a regular file (refused before
-- opening when it is a FIFO or a device).
function U.read_file(path, what)
  check_role("util.read_file", what)
  U.check_input(path, what)
  local f, err = io.open(path, "rb")
  if not f then U.error(("cannot read %s '%s': %s"):format(what or "input", path, reason_of(err, path))) end
  local s, rerr = f:read("a")
  f:close()
  if not s then U.error(("cannot read %s '%s': %s"):format(what or "input", path, tostring(rerr))) end
  return s
end

-- ---- the result line ----

-- a NaN is written "nan" whatever its sign bit (printf's "-nan" of 0/0
-- read as another word to awk and to a script that matched "nan"); an
-- overflow is "inf" or "-inf", as printf writes it
local function g(v)
  if math.type(v) == "integer" then return tostring(v) end
  if v ~= v then return "nan" end
  if type(v) == "number" then return ("%.6g"):format(v) end
  return tostring(v)
end

U.result_order = { "status", "model", "p", "dt", "t", "steps", "wall_s", "A", "AR", "f_lat", "f_long" }
-- the run's own parameters, echoed so that they read back as given: a
-- pressure bisected to 1e-8 must not print as its neighbour
U.result_exact = { p = true, dt = true }

-- U.exact_number(v) -> v in 12 digits where they read back as v, else in
-- all 17 (a prep= recipe's numbers: its cache files keep this text)
function U.exact_number(v)
  U.check("util.exact_number", "v", v, "number")
  local short = ("%.12g"):format(v)
  return tonumber(short) == v and short or ("%.17g"):format(v)
end

-- the result line's p and dt: %.6g where it reads back as v, else exact
local function exact(v)
  if math.type(v) ~= "float" or v ~= v then return g(v) end
  local text = ("%.6g"):format(v)
  return tonumber(text) == v and text or U.exact_number(v)
end

-- U.result_line(fields [, o]) -> "result k=v ...": the fields of
-- U.result_order first, the others sorted; numbers as %.6g, but p and dt
-- (U.result_exact) in as many digits as read back (o.format: a function
-- of a value, e.g. full precision for files read back).
function U.result_line(fields, o)
  U.check("util.result_line", "fields", fields, "table")
  o = U.strict_options("util.result_line", o, { format = "function", order = "list" })
  local fmt = g
  if o.format then
    fmt = function(v)
      local text = o.format(v)
      if type(text) ~= "string" and type(text) ~= "number" then
        U.misuse("util.result_line: format must return a string (got %s)", U.describe(text))
      end
      return text
    end
  end
  local order = o.order or U.result_order
  local parts, seen = { "result" }, {}
  -- one line of key=value words (util.parse_result reads it back): a key
  -- is a name, a value has no space, no line break and no "="
  local function field(k)
    local text = tostring((fmt == g and U.result_exact[k] and exact or fmt)(fields[k]))
    if type(k) ~= "string" or not k:match("^[%a_][%w_]*$") then
      U.misuse("result line: a field's name must be a word (got %s)", U.describe(k))
    end
    if text == "" or text:find("[%s=]") then
      U.misuse("result line: field %s = %s: a value must be one word without '='", k, U.describe(text))
    end
    parts[#parts + 1] = k .. "=" .. text
  end
  for _, k in ipairs(order) do
    if fields[k] ~= nil then field(k) end
    seen[k] = true
  end
  local extra = {}
  for k in pairs(fields) do if not seen[k] then extra[#extra + 1] = k end end
  table.sort(extra, function(a, b) return tostring(a) < tostring(b) end)
  for _, k in ipairs(extra) do field(k) end
  return table.concat(parts, " ")
end

-- U.printable(text) -> text for a message line: a line break or another
-- control character written as \n, \r or \ddd, as the program's own
-- error printer writes them (src/app/messages.c).
function U.printable(text)
  return (tostring(text):gsub("[%c\127]", function(c)
    if c == "\t" then return c end
    return c == "\n" and "\\n" or c == "\r" and "\\r" or ("\\%03d"):format(c:byte())
  end))
end

-- ---- CSV fields (RFC 4180) ----

-- U.csv_field(text) -> text as one CSV field: quoted, its quotes doubled,
-- when it holds a comma, a quote or a line break (a claim's text, a
-- variant's name), starts with # (a comment line to readers), or reads
-- as a number (" 12 ", "1e5": a reader would make a number of it); else
-- as it is.
function U.csv_field(text)
  text = tostring(text)
  if not (text:find('[,"\r\n]') or text:sub(1, 1) == "#" or tonumber(text)) then return text end
  return '"' .. text:gsub('"', '""') .. '"'
end

-- U.csv_rows(text) -> the records of a CSV text: each a list of its
-- fields, with .quoted[i] true for a field that was quoted (text, never a
-- number). A quoted field may hold commas, quotes and line breaks.
function U.csv_rows(text)
  U.check("util.csv_rows", "text", text, "string")
  local rows, row, quoted, i, n = {}, {}, {}, 1, #text
  local function close_row() row.quoted = quoted; rows[#rows + 1] = row; row, quoted = {}, {} end
  while i <= n do
    local inside = ""
    if text:sub(i, i) == '"' then
      local parts, j = {}, i + 1
      while true do
        local q = text:find('"', j, true)
        if not q then parts[#parts + 1] = text:sub(j); i = n + 1; break end
        parts[#parts + 1] = text:sub(j, q - 1)
        if text:sub(q + 1, q + 1) == '"' then parts[#parts + 1] = '"'; j = q + 2
        else i = q + 1; break end
      end
      inside = table.concat(parts)
      quoted[#row + 1] = true
    end
    -- the field runs to the next comma or line break; what follows a
    -- closing quote belongs to it (as Python's csv reads '"a" ,b')
    local stop = text:find("[,\r\n]", i) or n + 1
    row[#row + 1] = inside .. text:sub(i, stop - 1)
    i = stop
    local c = text:sub(i, i)
    if c == "," then
      i = i + 1
      if i > n then row[#row + 1] = ""; close_row() end
    else -- a line break (\n or \r\n) or the end: the record ends
      if c == "\r" and text:sub(i + 1, i + 1) == "\n" then i = i + 1 end
      i = i + 1
      close_row()
    end
  end
  return rows
end

-- U.csv_split(line) -> the fields of one CSV line, quoted ones unquoted.
function U.csv_split(line)
  U.check("util.csv_split", "line", line, "string")
  return U.csv_rows(line)[1] or { "" }
end

-- U.full(v): a value written so that it reads back exactly.
function U.full(v)
  if v ~= v then return "nan" end -- as the result line's (g above)
  if math.type(v) == "float" then return ("%.17g"):format(v) end
  return tostring(v)
end

-- U.parse_result(line) -> table of the fields of "result k=v ..."
-- (numbers converted), or nil when the line is not a result line.
function U.parse_result(line)
  if type(line) ~= "string" or not line:match("^result ") then return nil end
  local r = {}
  for k, v in line:gmatch("(%S+)=(%S+)") do r[k] = tonumber(v) or v end
  return r
end

-- ---- signals ----

-- U.interrupted() -> true once the program has received SIGINT or SIGTERM
-- (a run started then returns at once: a tiny shell is asked).
local probe
function U.interrupted()
  local core = require "activeshell.core"
  probe = probe or core.globe { ntheta = 3, nphi = 4 }
  return (probe:run { max_steps = 1, steady = false }) == "interrupted"
end

return U
