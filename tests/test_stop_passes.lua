-- A second signal's stop passes through every pcall of the library's.
-- The signal's hook (src/app/signals.c) raises {message = "interrupted!"}
-- at the next instruction, also as a C function returns, and only once: a
-- library pcall that swallowed it (a cleanup's, a probe's) lost the stop
-- (the Lua code went on), and one that made its own message of it ("per_run
-- must hold one integer format", "no network of 4 x 6: interrupted!")
-- misreported it. The walk: for each library call below, the interrupt is
-- raised as the callee of the library's 1st pcall is called, then as it
-- returns, then at the 2nd, and so on until the call makes no more; each
-- must come out as the interrupt, as util.is_interrupt knows it (through a
-- callback: as its copy, "in after_step ...: interrupted!", which keeps
-- interrupt=true).
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local util = shell.util
local tmp = T.tmpdir()

local INT = T.INTERRUPT
local function is_stop(err) return util.is_interrupt(err) end
local function library(info) return info and info.source:find("/activeshell/[%w_]+%.lua$") ~= nil end

-- the interrupt at the n-th call or return of a function a library pcall
-- called (the call: one that raises never returns):
-- where it was raised (nil when the call made fewer), and the call's end
local function stopped_at(n, call)
  local seen, where = 0, nil
  debug.sethook(function()
    local under = debug.getinfo(3, "f")
    if not (under and under.func == pcall) then return end
    local caller = debug.getinfo(4, "Slf")
    if not library(caller) then return end
    if caller.func == util.tidy then caller = debug.getinfo(5, "Sl") end -- (the cleanup's own place)
    seen = seen + 1
    if seen == n then
      debug.sethook()
      where = caller.short_src:match("[%w_]+%.lua$") .. ":" .. caller.currentline
      error(INT, 0)
    end
  end, "cr")
  local ok, err = pcall(call)
  debug.sethook()
  collectgarbage() -- a lock or a writer the stop left is let go before the next
  return where, ok, err
end

local function walk(name, call)
  local bad, sites, at, listed = {}, 0, {}, {}
  for n = 1, 200 do
    local where, _, err = stopped_at(n, call)
    if not where then break end
    sites = sites + 1
    if not listed[where] then listed[where] = true; at[#at + 1] = where end
    if not is_stop(err) then
      bad[#bad + 1] = ("%s (got %s)"):format(where, tostring(type(err) == "table" and err.message or err))
    end
  end
  T.ok(sites > 0 and #bad == 0, ("%s: the stop at each of %d calls and returns under its pcalls (%s) comes out as the interrupt%s"):format(name,
    sites, table.concat(at, " "), #bad > 0 and (": not at " .. table.concat(bad, "; ")) or ""))
end

-- the temporary folders made, and the scratch files: the stop at
-- core.temp_dir's or core.temp_file's return (the wrapper's) left the
-- folder or file, whose name had not reached the library yet; each is
-- made with its owner now (util.temp_dir's, util.temp_file's object),
-- which the collection after each stopped call removes
local core = require "activeshell.core"
local function path_of(x) return type(x) == "table" and x.path or x end
local made_dirs, temp_dir = {}, core.temp_dir
core.temp_dir = function(...) local d = temp_dir(...); made_dirs[#made_dirs + 1] = path_of(d); return d end
local made_files, temp_file = {}, core.temp_file
core.temp_file = function(...) local f = temp_file(...); made_files[#made_files + 1] = path_of(f); return f end

-- (a shell of each call's own: a hook a stopped call left on it adds pcalls)
local function globe() return shell.globe { ntheta = 4, nphi = 6, dt = 1e-2 } end
local n = 0
local function path(stem) n = n + 1; return ("%s/%s_%d"):format(tmp, stem, n) end

walk("util.temp_dir", function() local d <close> = util.temp_dir() end)
walk("util.stale_temp_dirs", function() util.stale_temp_dirs() end)
walk("a writer's abort", function() local w = util.open(path("a")); w:write("x"); w:abort() end)
walk("a writer's leave", function() local w = util.open(path("l")); w:write("x"); w:leave() end)
walk("a writer's replace", function() local w = util.open(path("r")); w:write("x"); w:replace("y") end)
walk("checkpoint.every and its handle's remove", function()
  local s = globe()
  local _, h = shell.checkpoint.every(s, 5, path("every"), {})
  s:run { tmax = s.t + 0.1 }
  h:remove()
end)
walk("checkpoint.every whose first save fails", function()
  shell.checkpoint.every(globe(), 5, path("fail"), { { state = function() return print end, restore = function() end } })
end)
walk("output.record and its close", function()
  local s = globe()
  local rec = shell.output.record(s, path("rec") .. ".csv", 0.05)
  s:run { tmax = s.t + 0.1 }
  rec:close()
end)
local frames = path("frames")
walk("plot.record_frames and its close", function()
  local s = globe()
  local w = shell.plot.record_frames(s, frames, 0.05)
  s:run { tmax = s.t + 0.1 }
  w:close()
end)
walk("plot.read_frames", function() shell.plot.read_frames(frames) end)
walk("vtk.series", function() local ser <close> = shell.vtk.series(globe(), path("vtk")) end)
walk("sweep's per_run check", function() shell.sweep.jobs { script = "x.lua", points = { {}, {} }, per_run = "r_%d.csv" } end)
local script = path("point") .. ".lua"
util.write_file(script, 'print("result status=tmax t=0")\n')
walk("sweep.run", function()
  shell.sweep.run { script = script, points = { { p = 0.1 } }, workers = 1, out = path("sweep") .. ".csv" }
end)
if shell.plot.available() then
  walk("plot.figure", function() shell.plot.figure(path("fig") .. ".png", "plot x") end)
  walk("plot.shape", function() shell.plot.shape(shell.plot.read_frames(frames)[1], path("shape") .. ".png") end)
  walk("plot.movie", function() shell.plot.movie(shell.plot.read_frames(frames), path("movie")) end)
else
  T.skip("plot.figure, plot.shape and plot.movie", "gnuplot is not installed")
end
-- paper.run's own, and a save that fails on the run table (its message made
-- by a pcall of util.error)
walk("paper.run with out=, checkpoint= and a save refused", function()
  local a = shell.paper.args({}, { "p=0.05", "dt=0.01", "tmax=30", "t_on=10", "checkpoint_every=500",
    "checkpoint=" .. path("ck"), "out=" .. path("out") .. ".csv" })
  shell.paper.run("rg", shell.models.model1 { chi_c = a.chi_c }, a, function(sh, run)
    sh:on("after_step", function(x) if x.t > 20 then rawset(run, "g", print) end end, { every = 100 })
  end)
end)

core.temp_dir = temp_dir
collectgarbage()
local left = {}
for _, d in ipairs(made_dirs) do if util.kind(d) then left[#left + 1] = d; core.remove_tree(d) end end
for _, f in ipairs(made_files) do if util.kind(f) then left[#left + 1] = f; os.remove(f) end end
local made = #made_dirs + #made_files
-- a stop while gnuplot runs (at util.execute's return: a second signal)
-- removes the script (it was left, named nowhere)
if shell.plot.available() then
  made_files = {}
  local stopped = T.stopped_at(util.execute, function() shell.plot.figure(path("fig") .. ".png", "plot x") end)
  collectgarbage()
  local kept = made_files[1] and util.kind(made_files[1])
  T.ok(stopped and #made_files == 1 and not kept, ("a stop while gnuplot runs comes out as the stop and removes its script (%s)"):format(
    tostring(made_files[1])))
  if kept then os.remove(made_files[1]) end
end
T.ok(made > 0 and #left == 0, ("the stops left none of the %d temporary folders and scratch files made, one at each return of core.temp_dir and core.temp_file among them (%d left: %s)"):format(
  made, #left, table.concat(left, " ")))
os.execute("rm -rf -- " .. util.quote(tmp))
T.done()
