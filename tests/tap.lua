-- A tiny TAP helper for the Lua tests: ok(cond, name), raises(fn, pattern, name).
local T = { n = 0, failed = 0 }
function T.ok(cond, name)
  T.n = T.n + 1
  if not cond then T.failed = T.failed + 1 end
  print(("%s %d - %s"):format(cond and "ok" or "not ok", T.n, name))
  return cond
end
-- fn must raise an error whose message matches pattern (plain find)
function T.raises(fn, pattern, name)
  local ok, err = pcall(fn)
  local msg = type(err) == "table" and err.message or tostring(err)
  local good = not ok and msg:find(pattern, 1, true) ~= nil
  if not good then print("#   got: " .. (ok and "no error" or msg)) end
  return T.ok(good, name)
end
-- a test that cannot run here: TAP's "ok N # SKIP reason", counted as
-- skipped (tests/run.sh), never as passed
function T.skip(name, reason)
  T.n = T.n + 1
  print(("ok %d - %s # SKIP %s"):format(T.n, name, reason))
end
-- T.threads(list) -> the thread counts of list that this build can run:
-- all of them, or only 1 without OpenMP (make OPENMP=), where s.threads > 1
-- is refused; the others are said once, as a skip.
function T.threads(list)
  if require("activeshell.core").max_threads() > 0 then return list end
  if not T.said_threads then
    T.said_threads = true
    T.skip("the cases on more than one thread", "this build has no OpenMP (make OPENMP=)")
  end
  local out = {}
  for _, n in ipairs(list) do if n == 1 then out[#out + 1] = 1 end end
  return out
end
function T.near(a, b, tol, name)
  local good = math.abs(a - b) <= tol
  if not good then print(("#   got %.10g, want %.10g +- %g"):format(a, b, tol)) end
  return T.ok(good, name)
end
-- a fresh temporary directory, and the contents of a file (nil if missing).
-- Each is removed by T.done, or, when the test fails midway (an error),
-- when the state is closed (the sentinel's __gc): a test leaves nothing
-- in $TMPDIR (tests/run.sh checks).
local made = setmetatable({}, { __gc = function(t) T.cleanup() end })
function T.cleanup()
  local remove = require("activeshell.core").remove_tree
  for i = #made, 1, -1 do pcall(remove, made[i]); made[i] = nil end
end
-- T.drop_kept(err): a gnuplot failure made on purpose keeps its script
-- (err.script, named in the message) and the scratch data it reads, to
-- reproduce it: the test removes them, as it made them
function T.drop_kept(err)
  local script = type(err) == "table" and err.script
  if not script then return end
  local text = T.read(script) or ""
  for data in text:gmatch('"([^"]*/activeshell%-%w+%.%w+)"') do os.remove(data) end
  os.remove(script)
end
function T.tmpdir()
  local p = io.popen("mktemp -d")
  local dir = p and p:read("l")
  if p then p:close() end
  assert(dir and dir ~= "", "mktemp -d failed")
  made[#made + 1] = dir
  return dir
end
function T.read(path)
  local f = io.open(path, "rb")
  if not f then return nil end
  local s = f:read("a")
  f:close()
  return s
end
-- the library's interrupt, as a second signal raises it from a hook (a
-- table whose message is "interrupted!", with interrupt=true: util.is_interrupt), and
-- T.stopped_at(target, call) -> true when call, stopped by it as target
-- returns (a return hook at the inner call), comes out as that stop, and
-- what it came out as
T.INTERRUPT = setmetatable({ message = "interrupted!", interrupt = true }, { __tostring = function(e) return e.message end })
function T.stopped_at(target, call)
  debug.sethook(function()
    if debug.getinfo(2, "f").func == target then debug.sethook(); error(T.INTERRUPT, 0) end
  end, "r")
  local ok, err = pcall(call)
  debug.sethook()
  return not ok and err == T.INTERRUPT, err
end
function T.done()
  T.cleanup()
  print("1.." .. T.n)
  if T.failed > 0 then os.exit(1) end
end
return T
