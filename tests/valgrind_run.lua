-- `make check-valgrind`: a few hundred steps that go through the binding's
-- main paths (rule, protocols, hooks, views, CSV output, checkpoints and a
-- refused corrupted file), short enough for valgrind.
local shell = require "activeshell"
local base = os.tmpname()
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.1
s:step(100)
local objs = { shell.models.model1 { chi_c = 0.1 }, shell.protocol.ramp { t0 = 1, t1 = 4, p0 = 0.1, p1 = 0.06 } }
for _, o in ipairs(objs) do o:install(s) end
local rec = shell.output.record(s, base .. ".csv", 0.5)
shell.checkpoint.every(s, 100, base .. ".ckpt", objs)
s:on("after_step", function(sh) local _ = sh.curvature[1] + sh:area() end, { every = 10, name = "probe" })
s:run { max_steps = 250, steady = false }
rec:close()
local b = shell.checkpoint.load(base .. ".ckpt", { shell.models.model1 { chi_c = 0.1 },
  shell.protocol.ramp { t0 = 1, t1 = 4, p0 = 0.1, p1 = 0.06 } })
b:run { max_steps = 50, steady = false }
assert(b.steps == s.steps and b.t == s.t, "continued to the same step")
local f = assert(io.open(base .. ".ckpt", "rb"))
local d = f:read("a")
f:close()
f = assert(io.open(base .. ".ckpt", "wb"))
f:write(d:sub(1, 100), "X", d:sub(102))
f:close()
assert(not pcall(shell.load, base .. ".ckpt"), "a corrupted checkpoint is refused")
local stats = s:stats()
assert(stats.steps == s.steps and #stats.callbacks >= 3)
os.remove(base .. ".ckpt")
os.remove(base .. ".csv")
os.remove(base)
print(("valgrind run: %d steps, %d switches, A = %.2f"):format(s.steps, objs[1].switches, s:area()))
