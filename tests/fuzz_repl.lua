-- The REPL fuzzer: random sessions of REPL input, each fed to the program's
-- REPL on a pipe (`AS -i < session`), under ASan/UBSan with
-- ./activeshell-san (`make fuzz-repl`). A session is a list of chunks
-- drawn from a grammar of what a demanding or hostile user types: echoes of
-- hostile tables (cycles, a __tostring that raises, huge ones), completions
-- of hostile paths (ACTIVESHELL_COMPLETE: the Tab key's own code), errors
-- of every kind (huge, multi-line, with NUL, non-strings, deep), coroutines,
-- shells made, stepped and closed, multi-line chunks, syntax errors, lines
-- of control and invalid UTF-8 bytes, NUL bytes, very long lines, warn(),
-- and sometimes os.exit or input that ends inside a chunk.
--
-- The oracle, per session: no sanitizer report, no crash (a signal), no
-- hang (timeout 60); the exit status is os.exit's when the session ends
-- with one, else 0 or 1, and 1 when a chunk is known to fail; the REPL
-- reached the session's last line (FUZZ-END on stdout); every line on
-- stderr is a message's first line (one the grammar can make) or part of a
-- traceback, so a message never spills on a second line.
--
--   ./activeshell tests/fuzz_repl.lua seed=N n=K [as=./activeshell-san] [keep=DIR] [print=1]
local a = shell.args {
  seed = { 1, "the random seed" }, n = { 10, "sessions" }, as = { "./activeshell-san", "the program under test" },
  keep = { "", "a folder for the failing sessions (kept there)" }, print = { 0, "1: print each session's input" },
}
local util = shell.util
package.path = "tests/?.lua;" .. package.path
local report = require "fuzz_report"
math.randomseed(a.seed)
local R = math.random
local function pick(list) return list[R(#list)] end

-- a line of bytes that can never open a chunk (no letter, quote, bracket
-- or dash): a syntax error on its own, the next chunk unaffected
local function garbage()
  local bytes = { 1, 2, 7, 8, 11, 12, 14, 27, 31, 127, 128, 160, 192, 200, 237, 240, 255, 254, 36, 63, 33, 64, 48, 57, 0 }
  local t = {}
  for i = 1, R(1, 120) do t[i] = string.char(pick(bytes)) end
  return table.concat(t)
end

-- Each entry: a chunk's text (lines joined by \n), or a function that
-- draws one; a chunk marked F is known to fail (the exit status is 1).
local F = {}
local function fails(s) F[s] = true return s end
local SETUP = {
  "t = setmetatable({}, {__tostring = function() error('E: tostring raised') end})",
  "c = {} c.c = c c[c] = c",
  "big = {} for i = 1, 3000 do big[i] = i big['k' .. i] = i end",
  "u = setmetatable({}, {__index = function() while true do end end})",
  "r = setmetatable({}, {__index = function(_, k) error(setmetatable({}, {__tostring = function() error('E: in tostring') end})) end})",
  "s = shell.globe{ntheta = 3, nphi = 4}",
  "do local q <close> = shell.globe{ntheta = 3, nphi = 4} Q = q end",
  "co = coroutine.create(function(...) coroutine.yield(...) return 'E: done' end)",
}
local UNITS = {
  "1 + 2", "'a' .. 'b'", "{1, 2, k = true, {3}}", "nil", "0/0, -0.0, math.huge, math.mininteger, 2^63",
  "{[{}] = 1, [true] = 2, [1.5] = 3, [-1] = 4, ['a b'] = 5}",
  "t", "c", "big", "u", "r", "{t, c, u}",
  "setmetatable({}, {__tostring = function() return 42 end})",
  "setmetatable({}, {__name = 'x\\0y'})",
  function() return ("#ACTIVESHELL_COMPLETE(%q)"):format(pick { "t.", "c.c.c.c.", "big.k1", "u.x.", "r.a.b", "s:", "s.x", "Q:", "co.",
    "shell.", "shell.plot.", "", ".", ":", "..", "a:b:c", ("a."):rep(R(1, 300)), ("x"):rep(R(1, 5000)) }) end,
  function() return ("#ACTIVESHELL_COMPLETE(%q)"):format(garbage()) end,
  fails "error('E: plain')", fails "error({message = 'E: object'})", fails "error('E: a\\nb\\0c\\r\\27[31m')",
  fails "error(nil)", fails "error(42)", fails "error(setmetatable({}, {__tostring = function() return 'E: ts' end}))",
  fails "error(setmetatable({}, {__tostring = function() error('E: nested') end}))",
  fails "local function f(n) if n == 0 then error('E: deep') end return f(n - 1) end f(150)",
  fails "local function r2() return 1 + r2() end r2()",
  fails "(nil)()", fails "string.rep('x', -1) .. nil", fails "local x <close> = 42",
  function() return fails(("error('E: ' .. ('x'):rep(%d))"):format(R(1, 200000))) end,
  fails "coroutine.wrap(function() error('E: in a coroutine') end)()",
  "coroutine.resume(co, 1, 2)", "coroutine.resume(co)", "coroutine.resume(co)", "coroutine.resume(coroutine.running())",
  fails "coroutine.yield()", "coroutine.wrap(function() coroutine.yield(1) end)()", "coroutine.close(coroutine.create(print))",
  "coroutine.wrap(function() return coroutine.wrap(function() return 'E: inner' end)() end)()",
  "s", "s.t", "s:step(5)", "s:run{max_steps = 20, steady = false}", "s:observe()", "s.x[1]", "Q", "collectgarbage()",
  "s:on('after_step', function() error('E: in a hook') end, {name = 'E: bad\\nname'})",
  "for i = 1, 2 do\nprint(i)\nend", "local q = {\n1,\n2\n}\nq", "x = [[\nlong\n]]\nx", "--[[\ncomment\n]]", "function G()\nreturn 1\nend\nG()",
  fails "x = = 1", fails "end", fails "goto nowhere", fails "::a:: ::a::", fails "local x <const> = 1; x = 2", fails "break",
  fails "load('\\27Lua')()", "load(string.dump(print))",
  function() return fails(garbage()) end,
  function() return ("x = '%s'\nprint(#x)"):format(("a"):rep(R(1, 300000))) end,
  "warn('@on')", "warn('E: a warning', 'x\\ny')", "warn('@off')",
  "for i = 1, 2000 do io.write(i, ' ') end print()",
  "print(('\\0\\1\\255'):rep(10))",
}

local function session()
  local chunks, fail = {}, false
  for _ = 1, R(1, 4) do chunks[#chunks + 1] = pick(SETUP) end
  for _ = 1, R(10, 40) do
    local u = pick(UNITS)
    if type(u) == "function" then u = u() end
    fail = fail or F[u] or false
    chunks[#chunks + 1] = u
  end
  chunks[#chunks + 1] = "print('FUZZ' .. '-END')"
  local exit = nil
  local tail = R(10)
  if tail == 1 then chunks[#chunks + 1] = "for i = 1, 2 do"; fail = true -- input ending inside a chunk
  elseif tail == 2 then exit = R(0, 5); chunks[#chunks + 1] = ("os.exit(%d)"):format(exit)
  elseif tail == 3 then exit = 1; chunks[#chunks + 1] = "os.exit(false, true)" end
  return table.concat(chunks, "\n") .. "\n", fail, exit
end

-- a message's first line, as the grammar can make them
-- (Lua's own without a position too: a yield outside a coroutine, a line
-- that starts with ESC read as a binary chunk; and a hook's error raised
-- by s:step, "in after_step callback 'NAME': ...")
local HEADS = { "^stdin:", "^activeshell:", "^%(error object", "^E:", "^42$", "^interrupted", "^error printing results:",
  "^attempt to yield", "^C stack overflow", "^attempt to load a binary chunk", "^in after_step callback '" }
local function bad_stderr(err)
  for line in err:gmatch("([^\n]*)\n") do
    if line:find("Sanitizer") or line:find("runtime error") then return "a sanitizer's report: " .. line end
    local ok = line == "stack traceback:" or line:sub(1, 1) == "\t"
    for _, h in ipairs(HEADS) do ok = ok or line:find(h) ~= nil end
    if not ok then return "a line that starts no message (a message on two lines?): " .. util.printable(line:sub(1, 120)) end
  end
end

local tmp <close> = util.temp_dir()
local failed = 0
for k = 1, a.n do
  local text, must_fail, exit = session()
  local inp, out, err = tmp.path .. "/in", tmp.path .. "/out", tmp.path .. "/err"
  util.write_file(inp, text, { sync = false })
  if a.print == 1 then io.write(("-- session %d of seed %d\n"):format(k, a.seed), text) end
  local env = "ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ACTIVESHELL_HISTORY="
  local _, _, rc = os.execute(("%s timeout 60 %s -i < %s > %s 2> %s"):format(env, util.quote(a.as), util.quote(inp),
    util.quote(out), util.quote(err)))
  local so, se = util.read_file(out), util.read_file(err)
  local why
  if rc == 124 then why = "a hang (timeout 60)"
  elseif rc > 128 then why = ("killed by signal %d"):format(rc - 128)
  else why = bad_stderr(se) end
  if not why then
    if exit then
      if rc ~= exit then why = ("exit status %d, not os.exit's %d"):format(rc, exit) end
    elseif rc ~= 0 and rc ~= 1 then why = ("exit status %d"):format(rc)
    elseif must_fail and rc ~= 1 then why = "exit status 0 after a chunk that fails" end
  end
  if not why and not so:find("FUZZ-END", 1, true) then why = "the REPL never reached the session's last line" end
  if why then
    failed = failed + 1
    report(a.keep, ("seed %d session %d"):format(a.seed, k), why, { { ("seed%d_session%d.txt"):format(a.seed, k), text } }, se)
  end
end
print(("fuzz_repl: seed %d, %d sessions, %d failed"):format(a.seed, a.n, failed))
if failed > 0 then os.exit(1) end
