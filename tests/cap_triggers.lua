-- Triggers and callbacks made while the memory cap is reached (run by
-- tests/sanitize.sh under `-m 20`, where LeakSanitizer fails a leak): the
-- trigger's C nodes made before a memory error are freed. Trial k leaves
-- a little more room than trial k - 1, so the error falls at every point
-- of the building in turn. (It leaked 83,808 bytes in 933 allocations
-- over 300 trials before the build pass stopped raising.)
local s = shell.globe { ntheta = 5, nphi = 8, dt = 1e-2 }
local f = function() return true end
local function trig()
  local l = {}
  for i = 1, 16 do l[i] = { when = f, every = 1 } end
  return { all = l, any = { { when = f } }, never = { { when = f, at = 1 } } }
end
local added, failed = 0, 0
for trial = 1, tonumber(arg[1] or 150) do
  collectgarbage()
  collectgarbage()
  local pad = nil
  pcall(function() while true do pad = { pad } end end) -- fill the cap
  for _ = 1, 20 + trial * 2 do pad = pad[1] end -- give back a little
  local ok = pcall(function() return s:on("after_step", f, trig()) end)
  if ok then added = added + 1 else failed = failed + 1 end
  pad = nil
end
collectgarbage()
print(("triggers at the cap: %d added, %d refused"):format(added, failed))
assert(added > 0 and failed > 0, "the trials must fall on both sides of the cap")
s:step(2) -- the added hooks run
