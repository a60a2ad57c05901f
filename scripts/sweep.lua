-- Command-line sweeps: runs SCRIPT over a range or list of values of one or
-- more parameters on all cores, writing one CSV row per point.
--   activeshell scripts/sweep.lua script=scripts/model1.lua p=0.05:0.09:0.01 dt=1e-2 out=sweep.csv
-- A value a:b:h is a range, a,b,c a list; anything else is passed through.
-- emit=parallel prints the job list (for GNU parallel / --sshloginfile);
-- emit=slurm writes DIR/jobs.txt for examples/slurm_sweep.sbatch; merge=DIR
-- collects the results of such a job list.
local shell = require "activeshell"
local sweep = shell.sweep
local opts = { workers = nil, out = "sweep.csv", emit = "", dir = "sweep", merge = "" }
local grid, fixed, script = {}, {}, nil
local function fail(msg) error({ message = msg, usage = true }, 0) end
local given = {}
local HELP = [[
usage: activeshell scripts/sweep.lua script=FILE.lua [key=a:b:h | key=a,b,c | key=value ...] [options]
  script=FILE.lua  the script run at each point (its own key=value arguments)
  key=a:b:h        a range of values from a to b by h; key=a,b,c a list; key=value passed to every point
  out=FILE.csv     one row per point: its parameters and its result line's fields (default sweep.csv)
  workers=N        points run at once (default: the number of cores)
  emit=parallel    print the job list (GNU parallel); emit=slurm writes DIR/jobs.txt
  dir=DIR          with emit=: where the jobs write their result lines (default sweep)
  merge=DIR        collect the results of an emitted job list into out=
  prep=FILE        (passed to the points) the first point makes it alone, the others load it]]
for _, a in ipairs(arg) do
  if a == "--help" or a == "-h" then print(HELP) os.exit(0) end
end
for _, a in ipairs(arg) do
  local k, v = a:match("^([%a_][%w_]*)=(.*)$")
  if not k then fail(("argument '%s': expected key=value"):format(a)) end
  if given[k] then fail(("argument '%s' given twice (%s, then %s)"):format(k, given[k], a)) end
  given[k] = a
  if k == "script" then script = v
  elseif k == "workers" then opts.workers = math.tointeger(tonumber(v)) or fail("workers must be an integer")
  elseif opts[k] ~= nil then opts[k] = v
  else
    local a1, b1, h1 = v:match("^([^:]+):([^:]+):([^:]+)$")
    if a1 and tonumber(a1) and tonumber(b1) and tonumber(h1) then
      grid[k] = sweep.range(tonumber(a1), tonumber(b1), tonumber(h1))
    elseif v:find(",") then
      grid[k] = {}
      for item in v:gmatch("[^,]+") do grid[k][#grid[k] + 1] = tonumber(item) or item end
    else
      fixed[k] = tonumber(v) or v
    end
  end
end
if not script then fail("sweep: script=FILE.lua is required") end
-- the script looked at before any worker starts or any file is written
do
  local kind = shell.util.kind(script)
  if kind == nil then fail(("sweep: script=%s: no such file"):format(script)) end
  if kind ~= "file" then fail(("sweep: script=%s is not a file"):format(script)) end
end
local o = { script = script, args = fixed, grid = grid, workers = opts.workers, dir = opts.dir }
if next(grid) == nil then o.grid = nil; o.points = { {} } end -- no range or list: one point
if opts.merge ~= "" then
  o.dir = opts.merge
  -- merge writes out= with the columns in their documented order (the
  -- swept parameters, the result line's, the rest; sweep.columns)
  o.out = opts.out
  local rows = sweep.merge(o)
  local missing = 0
  for _, r in ipairs(rows) do if r.status == "missing" or r.status == "ambiguous" then missing = missing + 1 end end
  if missing > 0 then -- the rows are kept, and the exit status says that some are missing
    shell.util.error(("merge: %d of %d points have no one result line in %s (rows kept in %s)"):format(missing, #rows,
      opts.merge, opts.out))
  end
  -- a point that printed its result line, then failed: its row is kept
  -- (status=failed, exit=), and the exit status says so
  local failed = sweep.failed_message(rows)
  if failed then shell.util.error(("merge: %s (rows kept in %s)"):format(failed, opts.out)) end
  print(("merged %d points into %s"):format(#rows, opts.out))
elseif opts.emit == "parallel" then
  shell.util.mkdir_p(opts.dir) -- the jobs write their result lines there
  for _, l in ipairs(sweep.jobs(o)) do print(l) end
elseif opts.emit == "slurm" then
  sweep.write_jobs(o, opts.dir .. "/jobs.txt")
  print(("wrote %s/jobs.txt: submit with sbatch --array=1-%d examples/slurm_sweep.sbatch %s"):format(opts.dir, #sweep.jobs(o), opts.dir))
elseif opts.emit ~= "" then
  fail("emit must be parallel or slurm")
else
  o.dir = nil
  o.out = opts.out -- checked before the first point; on a signal the rows that finished are kept there
  -- run has written out= (its columns in order): writing it again here
  -- sorted them by name, and on a nearly full disk failed after the
  -- first, whole file was in place
  local rows, secs = sweep.run(o)
  print(("sweep: %d points in %d s on %s workers -> %s"):format(#rows, secs, tostring(o.workers or "all"), opts.out))
end
