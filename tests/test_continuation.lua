-- Bitwise continuation from any step (issue 12, class 5): for every
-- integrator, with a rule installed, a run saved at a random step (not a
-- multiple of the steady-state check interval) and continued from the
-- file ends at the same step with the same hash as the run that never
-- stopped. A small network keeps it fast; the code paths are the same.
local T = dofile("tests/tap.lua")
local shell = require "activeshell"
local ckpt = shell.checkpoint
local dir = T.tmpdir()
local function prepared(integ)
  local s = shell.globe { ntheta = 8, nphi = 12, dt = 2e-2, integrator = integ }
  s.pressure = 0.1
  s:run { tmax = 20, steady = false }
  s.pressure = 0.05
  return s
end
math.randomseed(7)
for _, integ in ipairs { "exp", "verlet", "euler", "gjf", "rk4", "bs32", "dopri5" } do
  local base = prepared(integ)
  local p = dir .. "/base.ckpt"
  base:save(p)
  local function fresh() local s = shell.load(p); return s end
  local run = { tmax = 3000, steady = true, vtol = 1e-5, settle = 1 }
  local a = fresh(); local rule = shell.models.model1 { chi_c = 0.1 }; rule:install(a)
  local ra, sa = a:run(run)
  T.ok(ra == "steady" and a:stats().switches > 0, integ .. ": the uninterrupted run switches springs and ends steady")
  for k = 1, 3 do
    local cut = math.random(1, sa.steps - 1)
    local b = fresh(); local rb = shell.models.model1 { chi_c = 0.1 }; rb:install(b)
    b:run { tmax = 3000, max_steps = cut, steady = true, vtol = 1e-5, settle = 1 }
    ckpt.save(b, dir .. "/c.ckpt", { rb })
    local c = ckpt.load(dir .. "/c.ckpt", { shell.models.model1 { chi_c = 0.1 } })
    local rc = c:run(run)
    T.ok(rc == ra and c.steps == a.steps and c:hash() == a:hash(), ("%s: continued from step %d ends at step %d (%d), %s"):format(integ, b.steps, c.steps, a.steps, rc))
  end
end
os.execute("rm -rf '" .. dir .. "'")
T.done()
