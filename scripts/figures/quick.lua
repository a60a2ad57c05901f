-- `make figures-quick`: a regression check of the reproduction in about a
-- minute. Reruns a subset at dt = 1e-2 (the prepared state, steady states
-- of models 1-3, the symmetry test, every critical pressure's bracket) and
-- compares it with tests/reference/figures.csv, written by the last full
-- `make figures`. A bracket passes when its two ends, run again, still lie
-- on the two sides of the jump. Exit status 1 on any mismatch.
--   activeshell scripts/figures/quick.lua [ref=tests/reference/figures.csv]
local shell = require "activeshell"
local Q = require("activeshell.util").quote -- POSIX single quotes: no path reaches a shell unquoted
local here = arg[0]:match("^(.*/)") or "./"
local L = dofile(here .. "lib.lua")
local C = dofile(here .. "critical.lua")(L)
local B = shell.bisect

local a = shell.args {
  ref = { L.root .. "tests/reference/figures.csv", "reference values (written by make figures)" },
}
local T0 = shell.now()
L.work = os.getenv("FIGURES_WORK") or (L.root .. "build/figures-quick")
os.execute("rm -rf " .. Q(L.work))
L.mkdir(L.work)
L.freeze_program()

local ref = {}
do
  local f = io.open(a.ref)
  if not f then
    io.stderr:write(("figures-quick: no reference values in %s (run make figures first)\n"):format(a.ref))
    os.exit(1)
  end
  f:read("l")
  for line in f:lines() do
    local id, v, tol = line:match("^([^,]+),([^,]+),([^,]+)")
    if id then ref[id] = { value = tonumber(v), tol = tonumber(tol) } end
  end
  f:close()
end

local now = {}
-- the prepared state
do
  local s = L.load_state(L.prepared(1e-2), 1e-2)
  now.p0_A, now.p0_AR = s:area(), s:aspect()
end
-- steady states
local pts = { { "model1", 0.05 }, { "model1", 0.09 }, { "model2", 0.05 }, { "model2", 0.09 }, { "model3", 0.2 },
  { "model3", 0.4 }, { "model3", 0.02 } }
local list = {}
for i, pt in ipairs(pts) do list[i] = { model = pt[1], dt = 1e-2, p = pt[2] } end
list[#list + 1] = { model = "model3", dt = 1e-2, p = 0.02, perturb = 1e-4 }
local rows = L.run(list)
for i, pt in ipairs(pts) do
  local id = ("%s_p%s"):format(pt[1], (("%.6f"):format(pt[2]):gsub("0+$", ""):gsub("%.$", "")))
  local r = rows[i]
  now[id .. "_A"], now[id .. "_AR"] = r.A, r.AR
  if pt[1] ~= "model3" then now[id .. "_f_lat"], now[id .. "_f_long"] = r.f_lat, r.f_long end
end
now["model3_p0.02_perturbed_asym"] = rows[#rows].asym

-- critical pressures: the reference brackets, run again at dt = 1e-2
local keys = { model1 = B.default_keys, model2 = B.default_keys, model3 = { "A", "AR", "soft_lat" } }
local brackets = {}
for id in pairs(ref) do
  local model, label = id:match("^(model%d)_(p_c%d?)_lo$")
  if model then brackets[#brackets + 1] = { model = model, label = label } end
end
table.sort(brackets, function(x, y) return x.model .. x.label < y.model .. y.label end)
local confirmed = {}
for _, b in ipairs(brackets) do
  local id = b.model .. "_" .. b.label
  local prev = { lo = ref[id .. "_lo"].value, hi = ref[id .. "_hi"].value, jump = ref[id .. "_jump"].value }
  local r = C.follow(prev, b.model, "exact", 1e-2, { tol = 1e-5, keys = keys[b.model], attempts = 1 })
  confirmed[id] = r
  if not r.failed then
    now[id .. "_lo"], now[id .. "_hi"], now[id .. "_jump"] = r.lo, r.hi, r.jump
  end
end

-- compare
local fails, n = 0, 0
local ids = {}
for id in pairs(ref) do ids[#ids + 1] = id end
table.sort(ids)
print(("%-36s %16s %16s %10s  %s"):format("value", "reference", "now", "rel. diff", "check"))
for _, id in ipairs(ids) do
  local rv, v = ref[id], now[id]
  local ok, diff
  if v == nil then
    ok, diff = false, "missing"
  else
    diff = rv.value ~= 0 and math.abs(v - rv.value) / math.abs(rv.value) or math.abs(v)
    ok = diff <= rv.tol
    diff = ("%.2e"):format(diff)
  end
  local what = ""
  local cid = id:match("^(model%d_p_c%d?)_")
  if cid and confirmed[cid] then
    ok = not confirmed[cid].failed and confirmed[cid].how == "confirmed" and (id:match("_jump$") and ok or true)
    what = confirmed[cid].how
  end
  n = n + 1
  if not ok then fails = fails + 1 end
  print(("%-36s %16.10g %16s %10s  %s %s"):format(id, rv.value, v and ("%.10g"):format(v) or "-", diff, ok and "ok" or "FAIL", what))
end
print(("figures-quick: %d of %d values agree with %s (%.0f s)"):format(n - fails, n, a.ref, shell.now() - T0))
if fails > 0 then os.exit(1) end
