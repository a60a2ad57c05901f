-- A clone, a load and a stability's result made while the memory cap is
-- nearly reached (run by tests/sanitize.sh under `-m 4`, where
-- LeakSanitizer fails a leak, and by tests/test_limits.sh with the plain
-- program, where the cap counts a shell's arrays): the memory is filled to
-- a few bytes short of what the call needs, swept across the bytes its
-- last allocations take, so that the memory error falls after its C
-- arrays were made, when their Lua object or the result's tables are. What
-- was allocated is given back every time (the API fuzzer's finding: a
-- clone's and a load's arrays and a stability's sort order leaked there,
-- and a load's extra bytes). Prints one line per call and exits 1 when
-- memory was not given back.
local what = #arg > 0 and arg or { "clone", "load", "stability" }
local s = shell.globe { ntheta = 5, nphi = 6 }
local path = os.tmpname()
s:save(path, "extra bytes")
local calls = {
  clone = function() return s:clone() end,
  load = function() return shell.load(path) end,
  stability = function() return s:stability {} end,
}
local hold = {}
for i = 1, 4096 do hold[i] = false end -- made now: its array part never grows
local function used() return (ACTIVESHELL_MEMORY()) end
local _, cap = ACTIVESHELL_MEMORY()
local function fill(room) -- until about `room` bytes are left (100 to 200 more)
  collectgarbage()
  local k, free = 0, cap - used() - room
  while free > 3000 do -- a string's making takes about twice its size
    k = k + 1
    hold[k] = string.rep("x", free // 3)
    collectgarbage()
    free = cap - used() - room
  end
  while free > 200 do -- made in place (below luaL_Buffer's size): its size only, no garbage
    k = k + 1
    hold[k] = string.rep("y", math.min(900, free - 100))
    free = cap - used() - room
  end
  return k
end
local bad = 0
for _, name in ipairs(what) do
  local f = calls[name]
  collectgarbage()
  local m0 = used()
  local r = f()
  collectgarbage()
  local need = used() - m0
  r = nil
  collectgarbage()
  local base = used()
  local failed = 0
  for room = need - 600, need + 64, 8 do
    local k = fill(room)
    if not pcall(f) then failed = failed + 1 end
    for i = 1, k do hold[i] = false end
  end
  collectgarbage()
  local lost = used() - base
  if lost > 4096 then bad = bad + 1 end
  print(("%s: %d tries of %d failed for memory, %d bytes not given back"):format(name, failed, 84, lost))
end
os.remove(path)
if bad > 0 then os.exit(1) end
