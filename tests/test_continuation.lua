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
-- With located switches (locate=true), a step cut at a crossing leaves
-- its rest as the next step: a checkpoint right after such a cut holds it
-- (format 5), so the continued run stays on the dt grid
for _, integ in ipairs { "exp", "verlet", "rk4" } do
  local base = shell.globe { dt = 0.01, integrator = integ }
  base.pressure = 0.1
  base:run { tmax = 500, steady = false }
  base.pressure = 0.05
  local run = { tmax = 520, steady = false }
  local function fresh()
    local s = base:clone()
    s:numerics { locate = true }
    return s
  end
  local a = fresh(); shell.models.model1 {}:install(a); a:run(run)
  local b = fresh(); local rb = shell.models.model1 {}; rb:install(b)
  local saved_t
  b:on("after_step", function(sh)
    local off = math.abs(sh.t / sh.dt - math.floor(sh.t / sh.dt + 0.5)) > 1e-6
    if off and not saved_t then ckpt.save(sh, dir .. "/cut.ckpt", { rb }); saved_t = sh.t end
  end)
  b:run(run)
  local c = saved_t and ckpt.load(dir .. "/cut.ckpt", { shell.models.model1 {} })
  if c then c:numerics { locate = true }; c:run(run) end
  T.ok(c and c.steps == a.steps and c.force_evals == a.force_evals and c:hash() == a:hash(),
    ("%s, locate=true: saved right after a cut step (t=%s), continued to the same step, force count and hash"):format(
      integ, tostring(saved_t)))
end
-- On the symmetric path the wedge keeps the force the watch's curvature
-- pass made for the next step; a loaded shell takes it back from the file
-- (exactly the expansion the sync wrote), so the continued run makes no
-- force evaluation more
for _, integ in ipairs { "exp", "euler", "verlet", "rk4" } do
  local base = shell.globe { dt = 0.01, integrator = integ, symmetry = "axial" }
  base.pressure = 0.1
  base:run { tmax = 500, steady = false }
  base.pressure = 0.05
  local run = { tmax = 520, steady = false }
  local a = base:clone(); shell.models.model1 {}:install(a); a:run(run)
  local b = base:clone(); local rb = shell.models.model1 {}; rb:install(b)
  b:run { tmax = 520, max_steps = 777, steady = false }
  ckpt.save(b, dir .. "/axial.ckpt", { rb })
  local c = ckpt.load(dir .. "/axial.ckpt", { shell.models.model1 {} })
  c:run(run)
  T.ok(c.symmetry == "axial" and c.steps == a.steps and c.force_evals == a.force_evals and c:hash() == a:hash(),
    ("%s, symmetry=axial: continued from step %d to the same step, hash and force count (%d, %d)"):format(
      integ, b.steps, c.force_evals, a.force_evals))
end
os.execute("rm -rf '" .. dir .. "'")
T.done()
