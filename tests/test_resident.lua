-- The grid-resident state from Lua (src/core/resident.c): a run's passive
-- steps of the paper's scheme keep x and v in the grid layout; whatever a
-- script sees or does mid-run must be what it would see or do between
-- steps of the AoS path. Here: hooks reading and writing the state, a
-- checkpoint taken inside a run and continued, the integrator switched
-- mid-run, s:step after a run, threads, and divergence named at a vertex.
-- tests/test_resident.c compares the steps themselves on several shapes.
local T = dofile("tests/tap.lua")
local shell = require "activeshell"

local function swollen(threads)
  local s = shell.globe { dt = 1e-2 }
  s.pressure = 0.1
  if threads then s.threads = threads end
  return s
end

-- the state hashed the same way whatever holds it
local function state(s) return s:hash() end

-- 1. a hook reading x every 10 steps sees the state of the step it runs
-- after (against a clone stepped to the same step), and the run's hash is
-- that of the run without the hook
for _, threads in ipairs(T.threads { 1, 2 }) do
  local a, b = swollen(threads), swollen(threads)
  local seen, good = 0, true
  local ref = swollen(threads)
  a:on("after_step", function(sh)
    ref:step(sh.steps - ref.steps)
    seen = seen + 1
    good = good and sh.x[37][2] == ref.x[37][2] and sh.v[200][3] == ref.v[200][3] and sh:hash() == ref:hash()
  end, { every = 10 })
  a:step(300)
  b:step(300)
  T.ok(good and seen == 30, ("%d thread(s): a hook reading x and v every 10 steps sees the current state (%d reads)"):format(threads, seen))
  T.ok(state(a) == state(b), ("%d thread(s): the reading hook leaves the run's hash unchanged"):format(threads))
end

-- 2. a hook writing x, v and K mid-run is honoured: the same as stopping
-- the run there, writing, and running on
do
  local function write(sh)
    local p = sh.x[50]
    sh.x[50] = { p[1] * 1.01, p[2], p[3] }
    local v = sh.v[120]
    sh.v[120] = { v[1], v[2] + 0.02, v[3] }
    sh.K[7] = 3.0
  end
  local a, b = swollen(), swollen()
  a:on("after_step", function(sh) if sh.steps == 140 then write(sh) end end)
  a:step(300)
  b:step(140)
  write(b)
  b:step(160)
  T.ok(state(a) == state(b), "a hook writing x, v and K at step 140 is honoured, bitwise as a write between runs")
  local c = swollen()
  c:on("after_step", function(sh) if sh.steps == 140 then local v = sh.v[5]; sh.v[5] = { v[1] + 0.01, v[2], v[3] } end end)
  c:step(300)
  local d = swollen()
  d:step(300)
  T.ok(state(c) ~= state(d), "a hook writing v alone changes the run (the grid's copy is not reused)")
end

-- 3. a checkpoint taken inside a run (from a hook), loaded and run on,
-- ends bitwise where the uninterrupted run does
do
  local dir = T.tmpdir()
  local path = dir .. "/mid.ckpt"
  local a = swollen()
  a:on("after_step", function(sh) if sh.steps == 170 then sh:save(path) end end)
  a:step(400)
  local b = shell.load(path)
  T.ok(b.steps == 170, "the checkpoint was taken at step 170 (" .. b.steps .. ")")
  b:step(230)
  T.ok(state(a) == state(b), "a checkpoint saved mid-run and continued is bitwise the uninterrupted run")
  os.remove(path)
  os.remove(dir)
end

-- 4. the integrator switched mid-run (to verlet and back), against the
-- same switches made between runs
do
  local a, b = swollen(), swollen()
  a:on("after_step", function(sh)
    if sh.steps == 100 then sh.integrator = "verlet" elseif sh.steps == 150 then sh.integrator = "exp" end
  end)
  a:step(250)
  b:step(100)
  b.integrator = "verlet"
  b:step(50)
  b.integrator = "exp"
  b:step(100)
  T.ok(state(a) == state(b), "switching integrator mid-run (exp, verlet, exp) is bitwise the same switches between runs")
end

-- 5. s:step after a run, and runs in pieces, against one run
do
  local a, b = swollen(), swollen()
  a:run { max_steps = 500, steady = false }
  b:run { max_steps = 123, steady = false }
  for _ = 1, 7 do b:step(1) end
  b:step(370)
  T.ok(state(a) == state(b), "one run of 500 steps is bitwise runs of 123, 7 single steps and 370")
end

-- 6. threads: the same hash on 1 and 2 threads
if #T.threads { 2 } > 0 then
  local a, b = swollen(1), swollen(2)
  a:step(400)
  b:step(400)
  T.ok(state(a) == state(b), "400 grid-resident steps: the same hash on 1 and 2 threads")
end

-- 7. divergence: a runaway velocity set by a hook is found at its vertex
for _, threads in ipairs(T.threads { 1, 2 }) do
  local s = swollen(threads)
  s:on("after_step", function(sh) if sh.steps == 20 then sh.v[77] = { 0, 0, 1e200 } end end)
  local reason, st = s:run { max_steps = 100, steady = false }
  T.ok(reason == "diverged" and s.steps == 21 and st.message:find("near vertex 77", 1, true) ~= nil,
    ("%d thread(s): a runaway velocity is found at its vertex (%s, step %d: %s)"):format(threads, reason, s.steps, st.message or ""))
end

-- 8. the steady stop: the same step and hash whether a hook reads the
-- state or not (the steady test syncs first)
do
  local a, b = swollen(), swollen()
  local n = 0
  b:on("after_step", function(sh) n = n + sh.x[1][3] * 0 + 1 end, { every = 33 })
  local ra = a:run { tmax = 2000, steady = true, vtol = 1e-5 }
  local rb = b:run { tmax = 2000, steady = true, vtol = 1e-5 }
  T.ok(ra == "steady" and rb == "steady" and a.steps == b.steps and state(a) == state(b) and n > 0,
    ("a steady run stops at the same step (%d, %s) with a reading hook or without"):format(a.steps, ra))
end

T.done()
