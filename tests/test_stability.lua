-- s:stability{} and s:nudge from Lua: the passive state at p = 0.1 on the
-- paper's network is stable with 6 rigid modes, a nudge along its least
-- stable mode decays at the predicted rate, the mode writes to VTK, and bad
-- arguments give one-line errors. (The block = full checks are in
-- tests/test_stability.c, on small networks.)
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"

local s = shell.globe { dt = 1e-2 }
s.pressure = 0.1
local reason = s:relax { ftol = 1e-10, max_iter = 1000000 }
T.ok(reason == "steady", "passive p = 0.1 relaxed (" .. reason .. ")")
local r = s:stability {}
T.ok(r.method == "block", "auto takes the block path on the symmetric state")
T.ok(r.max_rate < 0, ("passive p = 0.1 is stable: max_rate = %.6g (m = %d)"):format(r.max_rate, r.mode))
T.ok(r.rigid == 6, ("6 rigid modes removed (%d, |lambda| <= %.2g)"):format(r.rigid, r.rigid_lambda))
T.ok(r.max_force < 1e-9, ("max_force: the state is an equilibrium (%.1e)"):format(r.max_force))
T.ok(#r.modes == s.nphi // 2 + 1, "modes: one rate per m = 0..nphi/2")
local top = -math.huge
for m = 1, #r.modes do top = math.max(top, r.modes[m]) end
T.ok(top == r.max_rate and r.modes[r.mode + 1] == r.max_rate, "max_rate is the largest of modes, at modes[mode + 1]")
T.ok(#r.rates == 3 * s.nv and r.rates[1].re >= r.rates[#r.rates].re, "rates: 3 nv of them, largest first")
T.ok(#r.vector == s.nv and #r.vector[1] == 3, "vector: one {x, y, z} per vertex")
T.ok(#r.marginal == 0, "no watches, no marginal springs")

-- VTK point data
local tmp = T.tmpdir()
s:write_vtk(tmp .. "/mode.vtp", { mode = r.vector })
local text = T.read(tmp .. "/mode.vtp") or ""
T.ok(text:find('Name="mode" NumberOfComponents="3"', 1, true) ~= nil, "the vector writes to VTK as point data 'mode'")

-- a nudge along the least stable mode decays at its rate
local x0 = {}
for i = 1, s.nv do x0[i] = s.x[i] end
local w = r.vector
local function amplitude(sh)
  local a, ww = 0, 0
  for i = 1, sh.nv do
    local p = sh.x[i]
    for c = 1, 3 do
      a = a + (p[c] - x0[i][c]) * w[i][c]
      ww = ww + w[i][c] * w[i][c]
    end
  end
  return a / ww
end
T.ok(math.abs(r.max_rate_im) < 1e-9, ("the least stable mode is not oscillatory (Im s = %.1g)"):format(r.max_rate_im))
s:nudge(w, 1e-3)
s:run { tmax = s.t + 5, steady = false } -- the fast partner (rate -zeta - s) dies out
local t1, a1 = s.t, amplitude(s)
local span = math.log(10) / -r.max_rate -- a decade of decay
s:run { tmax = t1 + span, steady = false }
local a2 = amplitude(s)
local measured = math.log(a2 / a1) / (s.t - t1)
T.ok(a2 < a1 / 5 and math.abs(measured / r.max_rate - 1) < 0.1,
  ("nudged along vector, it decays over a decade at %.5g (predicted %.5g)"):format(measured, r.max_rate))

-- an unstable state: latitudinal rest lengths 1.7 times the ground state's,
-- p = 0.02 (the rings want to be longer than the meridians let them: they
-- buckle in m = 6). Nudged along vector, it grows at max_rate over a decade.
local u = shell.globe {} -- FIRE from dt = 1e-3: it stays symmetric to 1e-14 (from 1e-2 the unstable modes grow to 1e-10)
for i = 1, u.ns do if u.kind[i] == "lat" then u.l0[i] = u.l0[i] * 1.7 end end
u.pressure = 0.02
u:relax { ftol = 1e-10, max_iter = 100000 }
u.dt = 1e-2
local ru = u:stability {}
T.ok(ru.method == "block", ("symmetric to %.1g: the block path"):format(u:asymmetry()))
T.ok(ru.max_rate > 0 and ru.mode == 6 and #ru.marginal == 0,
  ("frustrated shell: unstable, max_rate = %.5g in m = %d"):format(ru.max_rate, ru.mode))
for i = 1, u.nv do x0[i] = u.x[i] end
w = ru.vector
u:nudge(w, 1e-5)
u:run { tmax = u.t + 20, steady = false }
t1, a1 = u.t, amplitude(u)
u:run { tmax = t1 + math.log(10) / ru.max_rate, steady = false }
local a3 = amplitude(u)
measured = math.log(a3 / a1) / (u.t - t1)
T.ok(a3 > 9 * a1 and math.abs(measured / ru.max_rate - 1) < 0.1,
  ("nudged along vector, it grows over a decade (%.3g to %.3g) at %.5g (predicted %.5g)"):format(a1, a3, measured, ru.max_rate))

-- the paper's model 1 at p = 0.05 (dt = 1e-2: the same end state as 1e-3) is
-- stable; 139,100 steps, left out under the sanitizers (make check-sanitize)
if os.getenv("ASAN_OPTIONS") then
  T.n = T.n + 2
  print(("ok %d - model 1 at p = 0.05 # SKIP under the sanitizers"):format(T.n - 1))
  print(("ok %d - stability=true on the result line # SKIP under the sanitizers"):format(T.n))
else
local m1 = {}
for k, v in pairs(shell.paper.arg_spec) do m1[k] = v[1] end
m1.p, m1.dt, m1.stability = 0.05, 1e-2, true
local s1, f1 = shell.paper.run("model1", shell.models.model1 {}, m1)
local r1 = s1:stability {}
T.ok(f1.max_rate == r1.max_rate and f1.mode == r1.mode and f1.marginal == #r1.marginal,
  "stability=true puts max_rate=, mode=, marginal= on the result line")
T.ok(r1.max_rate < 0 and r1.rigid == 6, ("model 1 at p = 0.05 is stable: max_rate = %.5g (m = %d), %d rigid, %d marginal"):format(
  r1.max_rate, r1.mode, r1.rigid, #r1.marginal))
end

-- the passive script's result line with stability=true
local pipe = io.popen("./activeshell scripts/passive.lua p=0.1 dt=0.01 stability=true 2>&1")
local line = pipe:read("a"):gsub("%s+$", "")
pipe:close()
local mr = tonumber(line:match(" max_rate=(%S+)"))
T.ok(mr and mr < 0 and line:find(" mode=1") and line:find(" marginal=0"),
  "scripts/passive.lua stability=true: " .. (line:match("marginal=.*") or line))

-- bad input
local function err(f) local ok, e = pcall(f); return not ok and tostring(e) or "" end
T.ok(err(function() s:stability { method = "lu" } end):find("method must be 'auto', 'full' or 'block'"), "unknown method")
T.ok(err(function() s:stability { bogus = 1 } end):find("unknown option 'bogus'"), "unknown option")
T.ok(err(function() s:stability { tol = "x" } end):find("'tol'"), "tol must be a number")
T.ok(err(function() s:stability { vector = 1 } end):find("vector must be a boolean"), "vector must be a boolean")
T.ok(err(function() s:nudge({ { 1, 2, 3 } }, 1) end):find("must hold " .. s.nv), "nudge: wrong length")
T.ok(err(function() s:nudge(w, 0 / 0) end):find("finite"), "nudge: NaN amplitude")
T.ok(err(function() s:write_vtk(tmp .. "/m.vtp", { mode = { 1 } }) end):find("list of " .. s.nv), "write_vtk: bad field")
s:nudge({ table.unpack(w) }, 0) -- no-op, still fine
local a = s:clone()
a.x[5] = { a.x[5][1] + 1e-3, a.x[5][2], a.x[5][3] }
T.ok(err(function() a:stability { method = "block" } end):find("C_nphi%-symmetric"), "block path refuses an asymmetric state")
local big = shell.globe { ntheta = 40, nphi = 60 }
big.x[5] = { big.x[5][1] + 1e-3, big.x[5][2], big.x[5][3] }
T.ok(err(function() big:stability {} end):find("too large"), "a full matrix above the size limit is refused, not allocated")
-- a finite state whose Jacobian is not: LAPACK ended the process (exit 0,
-- pcall could not catch it); each is refused in one line, both paths
do
  local cases = {
    { "p = 1e308", function(t) t.pressure = 1e308 end },
    { "K = 1e308 on one spring (full only: not symmetric)", function(t) t.K[1] = 1e308 end, "full" },
    { "K = 1e308 on every spring", function(t) for i = 1, t.ns do t.K[i] = 1e308 end end },
    { "two vertices at one point (full only)", function(t) t.x[t.b[1]] = t.x[t.a[1]] end, "full" },
    { "every vertex at the origin", function(t) for i = 1, t.nv do t.x[i] = { 0, 0, 0 } end end },
  }
  for _, c in ipairs(cases) do
    for _, method in ipairs(c[3] and { c[3] } or { "full", "block" }) do
      local t = shell.globe {}
      c[2](t)
      local ok, e = pcall(t.stability, t, { method = method })
      T.ok(not ok and tostring(e):find("is not finite", 1, true), ("%s, method=%s: refused (%s)"):format(c[1], method,
        tostring(e)))
    end
  end
end
T.done()
