-- Parameter sweeps: independent runs of a script over a list or grid of
-- points, on N local worker processes (one Lua state each), or printed as a
-- job list for GNU parallel or a SLURM array. Every point is its own
-- process with its own key=value arguments, so results do not depend on N.
--
--   local rows = shell.sweep.run {
--     script = "scripts/model1.lua", args = { dt = 1e-2 },
--     grid = { p = shell.sweep.range(0.05, 0.09, 0.01) },   -- or points = {{p=..}, ...}
--     workers = 2, out = "sweep.csv",
--     shared_file = nil,  -- a file the first point writes and the others read
--   }
--
-- Each row is the point's parameters plus the fields of its result line.
local util = require "activeshell.util"
local core = require "activeshell.core"
local S = {}

local function fail(msg) util.usage("sweep: " .. msg) end

-- Numbers from a to b step h, inclusive (rounded to avoid drift).
function S.range(a, b, h)
  util.check("sweep.range", "the first value", a, "finite"); util.check("sweep.range", "the last value", b, "finite")
  util.check("sweep.range", "the step", h, "positive")
  -- the count of steps, also where b - a overflows (-1e308 to 1e308 by
  -- 1e307 is 21 points; it was refused as "more than 10^7 points")
  local span = (b - a) / h
  if span == math.huge then span = b / h - a / h end
  if span > 1e7 then fail(("range %g to %g by %g is more than 10^7 points"):format(a, b, h)) end
  -- (it was an empty list, refused later as "grid.p must be a non-empty
  -- list": a message that did not say the range was backwards)
  if b < a then fail(("range %g to %g by %g has no points: the last value is below the first"):format(a, b, h)) end
  local out, n = {}, math.floor(span + 1e-9)
  -- point i, in halves where i h overflows (the same bits elsewhere)
  local function at(i)
    local v = a + i * h
    if v == math.huge or v == -math.huge then v = (a / 2 + i * (h / 2)) * 2 end
    return v
  end
  -- 12 digits take the sum's noise away (0.1 + 3 * 0.1 is 0.4); a step
  -- finer than that keeps every digit, never two equal points
  local rounded = true
  for i = 0, n do
    out[i + 1] = tonumber(("%.12g"):format(at(i)))
    if i > 0 and out[i + 1] == out[i] then rounded = false break end
  end
  if not rounded then
    out = {}
    for i = 0, n do
      out[i + 1] = at(i)
      if i > 0 and out[i + 1] == out[i] then
        fail(("range %.17g to %.17g by %g: the step is below the spacing of doubles there"):format(a, b, h))
      end
    end
  end
  return out
end

-- All combinations of the grid's values, in a fixed order (keys sorted).
function S.expand(grid)
  util.check("sweep.expand", "the grid", grid, "table")
  local keys = {}
  for k in pairs(grid) do
    if type(k) ~= "string" then fail(("grid: keys are parameter names (got %s)"):format(util.describe(k))) end
    keys[#keys + 1] = k
  end
  table.sort(keys)
  -- the grid's size before it is built: each list may be long, their
  -- product too long to hold
  local total = 1
  for _, k in ipairs(keys) do
    total = total * (type(grid[k]) == "table" and math.max(#grid[k], 1) or 1)
    if total > 1e7 then fail(("grid: the values of %s make more than 10^7 points"):format(table.concat(keys, ", "))) end
  end
  local points = { {} }
  for _, k in ipairs(keys) do
    local vals = grid[k]
    if type(vals) ~= "table" or #vals == 0 then fail(("grid.%s must be a non-empty list"):format(k)) end
    local nextp = {}
    for _, p in ipairs(points) do
      for _, v in ipairs(vals) do
        local q = {}
        for kk, vv in pairs(p) do q[kk] = vv end
        q[k] = v
        nextp[#nextp + 1] = q
      end
    end
    points = nextp
  end
  return points
end

-- One word of a job line: quoted by util.quote; a newline would split the
-- line of the job list (one command per line), so it is refused.
local function quote(s)
  s = tostring(s)
  if s:find("[\n\r]") then fail(("a value cannot contain a line break (%q)"):format(s)) end
  return util.quote(s)
end

local fmtval = util.full -- a value as it reads back exactly

-- The program the workers run: o.program, else S.program, else the one
-- running this script (ACTIVESHELL_PROGRAM, set by main), so workers use
-- the same build.
S.program = nil
local function program()
  return S.program or rawget(_G, "ACTIVESHELL_PROGRAM") or "activeshell"
end

-- Parses "result k=v k=v ..." into a table (numbers converted).
S.parse_result = util.parse_result

local function command(o, i, point)
  local parts = { quote(o.program or program()), "-q", "--", quote(o.script) } -- a script named -x.lua is no option
  local keys = {}
  local all = {}
  for k, v in pairs(o.args or {}) do all[k] = v end
  for k, v in pairs(point) do all[k] = v end
  if o.per_run then all.out = o.per_run:format(i) end
  for k in pairs(all) do keys[#keys + 1] = k end
  table.sort(keys)
  for _, k in ipairs(keys) do parts[#parts + 1] = quote(k .. "=" .. fmtval(all[k])) end
  return table.concat(parts, " ")
end

local function points_of(o, fname)
  util.check(fname, "its options", o, "table")
  if type(o.script) ~= "string" then fail("script is required") end
  util.strict_options(fname, o, { script = "string", points = "list", grid = "table", args = "table", dir = "string",
    out = "string", program = "string", per_run = "string", columns = "list", shared_file = "string",
    allow_failures = "boolean", workers = "any" })
  local points = o.points or (o.grid and S.expand(o.grid))
  if type(points) ~= "table" or #points == 0 then fail("give points = {...} or grid = {...}") end
  for i, p in ipairs(points) do
    util.check(fname, ("point %d"):format(i), p, "table")
    for k in pairs(p) do
      if type(k) ~= "string" or not k:match("^[%a_][%w_]*$") then
        fail(("point %d: a parameter's name must be a word (got %s)"):format(i, util.describe(k)))
      end
    end
  end
  -- an output two points would write (each a program of its own): they
  -- would replace each other's files, or be refused by one another's
  -- lock as their timing falls; refused at once instead
  for _, k in ipairs { "checkpoint", "out" } do
    local first = {}
    for i, p in ipairs(points) do
      local v = p[k]
      if v == nil then v = (o.args or {})[k] end
      if k == "out" and o.per_run then v = nil end
      if type(v) == "string" and v ~= "" then
        if first[v] then
          fail(("points %d and %d would both write %s=%s, each replacing the other's; give each point its own")
            :format(first[v], i, k, v))
        end
        first[v] = i
      end
    end
  end
  if o.per_run then -- a file per point: one integer in the pattern, and distinct names
    local ok1, a = util.passed_on(pcall(string.format, o.per_run, 1))
    local ok2, b = util.passed_on(pcall(string.format, o.per_run, 2))
    if not (ok1 and ok2) or a == b then
      fail(("per_run=%q must hold one integer format such as run_%%04d.csv"):format(o.per_run))
    end
  end
  return points
end

-- The job list: one self-contained command per point, writing its result
-- line into dir/point_NNNN.txt and its exit status into dir/point_NNNN.exit
-- (for GNU parallel, SLURM arrays, ...): a point that printed its result
-- and then failed (its last checkpoint save) looked done and fine. The
-- line's own status is the point's ((exit $s), also under set -e: the
-- || keeps the status file written).
function S.jobs(o)
  local points = points_of(o, "sweep.jobs")
  local dir = o.dir or "sweep"
  local lines = {}
  for i, p in ipairs(points) do
    local base = ("%s/point_%04d"):format(dir, i)
    lines[i] = ("s=0; %s > %s || s=$?; echo $s > %s; (exit $s)"):format(command(o, i, p), quote(base .. ".txt"),
      quote(base .. ".exit"))
  end
  return lines
end

-- Writes the job list to a file (one command per line) and the directory.
function S.write_jobs(o, path)
  points_of(o, "sweep.write_jobs")
  local lines = S.jobs(o)
  util.mkdir_p(o.dir or "sweep")
  util.write_file(path, table.concat(lines, "\n") .. "\n")
end

-- The exit status a job wrote beside its result (nil: none, or not whole).
local function exit_status(path)
  local f = util.kind(path) == "file" and io.open(path) -- (a FIFO would block)
  if not f then return nil end
  local text = f:read("a")
  f:close()
  return math.tointeger(tonumber(text and text:match("^(%d+)\n$")))
end

-- A result line followed by a nonzero exit: a failure after it (a last
-- checkpoint save that failed), but the exits the result explains (a
-- divergence's 1, a signal's 130 or 143 with status=interrupted).
local function failed_after(row, code)
  if not code or code == 0 then return false end
  if row.status == "diverged" and code == 1 then return false end
  if row.status == "interrupted" and (code == 130 or code == 143) then return false end
  return true
end

-- Collects the result lines of a job list's points into rows (in order).
-- A point that printed its result line and then exited nonzero keeps its
-- numbers, with status="failed", result_status= the line's status and
-- exit= the exit status.
function S.merge(o)
  local points = points_of(o, "sweep.merge")
  if o.out then util.distinct { { "out=", o.out }, { "the script", o.script } } end
  local rows = {}
  for i, p in ipairs(points) do
    local base = ("%s/point_%04d"):format(o.dir or "sweep", i)
    -- only a regular file is read: a FIFO there blocked the open for ever
    local f = util.kind(base .. ".txt") == "file" and io.open(base .. ".txt")
    local row, lines = nil, 0
    if f then
      -- only whole lines count: a worker stopped mid-write (a full disk)
      -- leaves a cut line, whose last number would be wrong
      for line in (f:read("a") or ""):gmatch("([^\n]*)\n") do
        local r = S.parse_result(line)
        if r then row, lines = r, lines + 1 end
      end
      f:close()
    end
    -- two result lines (a script that ran two models) name no one result
    if lines > 1 then row = { status = "ambiguous", result_lines = lines } end
    local code = lines <= 1 and exit_status(base .. ".exit")
    if row and lines == 1 and failed_after(row, code) then
      row.result_status, row.status, row.exit = row.status, "failed", code
    end
    -- a point without a result line keeps its exit status, for the message
    -- that names it (an os.exit(7) or a crash said nothing of why)
    row = row or { status = "missing", exit = code or nil }
    for k, v in pairs(p) do row[k] = v end
    rows[i] = row
  end
  if o.out then S.write_csv(o.out, rows, o.columns or S.columns(rows, points)) end
  return rows
end

-- S.columns(rows, points) -> the CSV's columns of a sweep: the swept
-- parameters first (sorted), then the result line's fields in its order
-- (util.result_order), then the others sorted (p was the 15th of 20).
function S.columns(rows, points)
  util.check("sweep.columns", "rows", rows, "list")
  util.check("sweep.columns", "points", points, "list")
  local swept, seen, cols = {}, {}, {}
  for _, pt in ipairs(points) do for k in pairs(pt) do if not seen[k] then seen[k] = true; swept[#swept + 1] = k end end end
  table.sort(swept)
  for _, k in ipairs(swept) do cols[#cols + 1] = k end
  local have = {}
  for _, r in ipairs(rows) do for k in pairs(r) do have[k] = true end end
  for _, k in ipairs(util.result_order) do
    if have[k] and not seen[k] then seen[k] = true; cols[#cols + 1] = k end
  end
  local rest = {}
  for k in pairs(have) do if not seen[k] then rest[#rest + 1] = k end end
  table.sort(rest, function(a, b) return tostring(a) < tostring(b) end)
  for _, k in ipairs(rest) do cols[#cols + 1] = k end
  return cols
end

-- (a signal while nproc ran made the read return nil, "Interrupted
-- system call", 4, all three given to tonumber: a Lua error of the
-- library's, with its traceback, instead of the sweep's one line)
local function nproc()
  local p = io.popen("nproc 2>/dev/null")
  if not p then return 1 end
  local line
  repeat
    local l, _, code = p:read("l")
    line = l
  until l or code ~= 4 -- 4: EINTR, nproc goes on
  p:close()
  return tonumber(line) or 1
end

-- Runs the job list at jobs_path on `workers` processes (xargs -P) in a
-- session of their own, so that only the driver sends them a signal:
-- SIGINT or SIGTERM to the driver is passed on (as SIGTERM) and the
-- workers stop at their next step boundary, writing their result lines.
-- Returns "done" or "interrupted" and the status of xargs.
-- each job says "done" on the pipe and exits with its command's status, so
-- that xargs' status says whether any point failed (255 as 1: xargs would
-- stop the other points at a 255)
-- A watcher beside xargs stops the workers when the driver is gone (killed
-- by SIGKILL or the OOM killer, it can pass on no signal): without it they
-- ran every point left. It polls the driver ($PPID) while xargs ($$) lives,
-- holds neither the pipe nor fd 3, and ignores the TERM it sends its group.
local WATCH = '(trap "" TERM; while kill -0 $$ 2>/dev/null; do kill -0 $PPID 2>/dev/null || '
  .. '{ kill -s TERM -- -$$; sleep 2; kill -s KILL -- -$$; exit 0; }; sleep 1; done) </dev/null >/dev/null 2>&1 3>&- & '
local POOL = 'echo $$; ' .. WATCH .. 'exec xargs -P "$1" -d "\\n" -I CMD sh -c "CMD; s=\\$?; echo done; [ \\$s = 255 ] && s=1; exit \\$s" < "$2"'
local function pool(workers, jobs_path)
  if util.interrupted() then return "interrupted" end
  -- fd 3, a copy of the pipe, is held by every worker: the end of input
  -- means that each of them has exited, its result written
  local h = io.popen(("exec 3>&1; exec setsid sh -c %s sh %d %s"):format(util.quote(POOL), workers,
    util.quote(jobs_path)))
  if not h then util.error("sweep: cannot start the workers") end
  local pgid
  local stopped = false
  local function stop(sig)
    if stopped or not pgid then return end
    stopped = true
    -- (core.kill and util.execute, not os.execute: system() ignores SIGINT
    -- while its child runs, so a signal then was lost)
    core.kill(-pgid, sig)
    -- workers that do not stop within about a second are killed
    util.execute(("(for i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15; do sleep 0.1; kill -s 0 -- -%d 2>/dev/null || exit 0;"
      .. " done; kill -s KILL -- -%d) >/dev/null 2>&1 </dev/null 3>&- &"):format(pgid, pgid))
  end
  local ok, err = pcall(function()
    while not pgid do
      local first, _, code = h:read("l")
      if first then pgid = tonumber(first) elseif code ~= 4 then return end
    end
    if util.interrupted() then stop("TERM") end
    while true do
      local line, _, code = h:read("l")
      if line == nil and code ~= 4 then break end -- the end: every worker has exited
      if code == 4 or util.interrupted() then stop("TERM") end -- 4: EINTR, a signal came
    end
  end)
  if not ok then -- a second signal (or an error) inside the driver: no worker is left behind
    if pgid then core.kill(-pgid, "KILL") end
    h:close()
    error(err, 0)
  end
  -- the end of input: xargs has exited too, unreaped, so its group is
  -- still ours to end: the watcher goes now, not up to a second later
  if pgid then core.kill(-pgid, "KILL") end
  local _, _, code = h:close()
  return (stopped or util.interrupted()) and "interrupted" or "done", code
end

-- The temporary folders of sweeps killed outright (SIGKILL, the OOM
-- killer: nothing of the driver could remove them), found by their owner
-- records (util.stale_temp_dirs): one without a finished point is removed;
-- one with finished points' results is their only copy, so it stays and is
-- named in one line (merge= with it writes their rows), at each sweep
-- until its owner removes it.
local function tidy_killed_sweeps()
  local named = {}
  for _, d in ipairs(util.stale_temp_dirs()) do
    local finished = 0
    local jobs = util.kind(d .. "/jobs.txt") == "file" and io.open(d .. "/jobs.txt")
    local n = jobs and select(2, (jobs:read("a") or ""):gsub("\n", "")) or 0
    if jobs then jobs:close() end
    for i = 1, n do
      local path = ("%s/point_%04d.txt"):format(d, i)
      local f = util.kind(path) == "file" and io.open(path)
      if f then
        for line in (f:read("a") or ""):gmatch("([^\n]*)\n") do
          -- (a point the watcher stopped, status=interrupted, did not
          -- finish: under load its line was written, and the folder kept)
          local r = S.parse_result(line)
          if r and r.status ~= "interrupted" then finished = finished + 1 break end
        end
        f:close()
      end
    end
    if finished == 0 then require("activeshell.core").remove_tree(d)
    else named[#named + 1] = ("%s (%d of %d points)"):format(d, finished, n) end
  end
  if #named > 0 then
    io.stderr:write(("activeshell: sweep: a killed sweep left its finished points' results in %s: the same sweep with merge=FOLDER writes their rows; remove the folder when done\n")
      :format(table.concat(named, ", ")))
  end
end

-- Runs every point on `workers` processes (default: all cores) with
-- xargs -P, then merges. Returns the rows in point order. Every output is
-- checked before the first point (o.out, a shared file); a signal stops
-- the workers, keeps the rows that finished (written to o.out) and raises
-- "sweep: interrupted" (the program then exits 130 or 143), with the rows
-- in the error's field `rows`.
function S.run(o)
  local points = points_of(o, "sweep.run")
  local workers = o.workers or nproc()
  if math.type(workers) ~= "integer" or workers < 1 then fail("workers must be a positive integer") end
  local prep = o.shared_file or (o.args and o.args.prep)
  if prep == "" then prep = nil end
  -- (out= naming the points' script replaced it with the rows)
  util.distinct { { "out=", o.out }, { "the shared file", prep }, { "the script", o.script } }
  if o.out then util.check_output(o.out, "out=") end
  -- out= is held open from now (its .tmp locked): a second program given
  -- the same out= is refused at its start, not after its points have run
  local out_w <close> = o.out and util.open(o.out, { what = "out=" }) or nil
  local prep_kind = prep and util.kind(prep)
  if prep and prep_kind ~= nil then util.check_input(prep, "the shared file")
  elseif prep then util.check_output(prep, "the shared file") end
  for i, p in ipairs(points) do command(o, i, p) end -- refuses what a job line cannot carry
  -- the pool's tools, before any point: without them no point ran, and
  -- each read as one that "did not produce a result line"
  for _, tool in ipairs { "setsid", "xargs" } do
    if not util.has_command(tool) then
      util.error(("sweep: cannot start the workers: %s is not installed (the sweep needs setsid and GNU xargs)"):format(tool))
    end
  end
  local dir = o.dir
  -- a folder of its own when none is given: removed when run returns or
  -- raises (an interrupted sweep, a second signal, an error of a point)
  if not dir then tidy_killed_sweeps() end
  local tmp <close> = not dir and util.temp_dir() or nil
  dir = dir or tmp.path
  local jobs_path = dir .. "/jobs.txt"
  local oo = {}
  for k, v in pairs(o) do oo[k] = v end
  oo.dir, oo.out = dir, nil
  S.write_jobs(oo, jobs_path)
  local t0 = os.time()
  -- a file the points share (a prepared state: o.shared_file, or the model
  -- scripts' prep=FILE) not made yet: the first point makes it alone, the
  -- others then load it
  local jobs_from = jobs_path
  local how = "done"
  if prep and prep_kind == nil then
    local lines = S.jobs(oo)
    util.write_file(dir .. "/first.txt", lines[1] .. "\n", { sync = false })
    util.write_file(dir .. "/rest.txt", table.concat(lines, "\n", 2) .. (#lines > 1 and "\n" or ""), { sync = false })
    how = pool(1, dir .. "/first.txt")
    jobs_from = dir .. "/rest.txt"
  end
  -- at most a worker per point: xargs refuses -P above 2^31 - 1 (its
  -- message spilled on three lines, and every point read as missing)
  if how == "done" and #points > (jobs_from == jobs_path and 0 or 1) then how = pool(math.min(workers, #points), jobs_from) end
  local rows = S.merge(oo)
  if out_w then
    -- (a second signal's stop goes on as it is, the folder removed, as
    -- anywhere in the sweep: it was reported as out='s failure)
    local ok, err = util.passed_on(pcall(function()
      S.write_csv(out_w, rows, o.columns or S.columns(rows, points))
      out_w:close()
    end))
    if not ok then
      -- (a full disk, /dev/full) the points' outputs are then the rows'
      -- only copy: their folder stays, and merge= writes them elsewhere
      if tmp then tmp:keep() end
      util.error(("%s (the points' results are kept in %s: the same sweep with merge=%s and another out= writes their rows)")
        :format(util.reason(err), dir, dir), { rows = rows, dir = dir })
    end
  end
  if tmp then tmp:remove() end
  if how == "interrupted" then
    local n = 0
    for _, r in ipairs(rows) do
      if r.status ~= "missing" and r.status ~= "interrupted" and r.status ~= "ambiguous" then n = n + 1 end
    end
    util.error(("sweep: interrupted: %d of %d points finished%s"):format(n, #rows,
      o.out and (", rows kept in " .. o.out) or ""), { rows = rows, interrupted = true })
  end

  -- a point without a result line failed, whatever its exit status said;
  -- one stopped by a signal of its own (the driver was not) did not finish
  if not o.allow_failures then
    local kept = o.out and (" (rows kept in " .. o.out .. ")") or ""
    for i, r in ipairs(rows) do
      if r.status == "missing" then
        local why = ""
        if r.exit then
          why = (": it exited with status %d%s"):format(r.exit, r.exit > 128 and r.exit < 160
            and (" (killed by signal %d)"):format(r.exit - 128) or "")
        end
        util.error(("sweep: point %d did not produce a result line%s%s"):format(i, why, kept))
      end
      if r.status == "ambiguous" then
        util.error(("sweep: point %d printed %d result lines, one is expected%s"):format(i, r.result_lines, kept))
      end
      if r.status == "interrupted" then util.error(("sweep: point %d was interrupted by a signal of its own%s"):format(i, kept)) end
    end
    local msg = S.failed_message(rows)
    if msg then util.error("sweep: " .. msg .. kept) end
  end
  return rows, os.time() - t0
end

-- S.failed_message(rows) -> nil, or a line naming the points that printed
-- their result line and then failed (status="failed"): the first, its
-- exit status and the result's status, and how many.
function S.failed_message(rows)
  util.check("sweep.failed_message", "rows", rows, "list")
  local first, n = nil, 0
  for i, r in ipairs(rows) do
    util.check("sweep.failed_message", ("row %d"):format(i), r, "table")
    if r.status == "failed" then n, first = n + 1, first or i end
  end
  if n == 0 then return nil end
  local r = rows[first]
  return ("point %d printed its result line (status=%s) but exited with status %s%s"):format(first,
    tostring(r.result_status), tostring(r.exit), n > 1 and (" (%d of %d points failed after their result)"):format(n, #rows) or "")
end

-- CSV of rows: given columns, or the union of keys (sorted).
S.write_csv = require("activeshell.output").write_rows

return S
