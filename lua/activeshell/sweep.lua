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
local S = {}

local function fail(msg) error({ message = "sweep: " .. msg, usage = true }, 0) end

-- Numbers from a to b step h, inclusive (rounded to avoid drift).
function S.range(a, b, h)
  if not (h and h > 0) then fail("range step must be > 0") end
  local out, n = {}, math.floor((b - a) / h + 1e-9)
  for i = 0, n do out[#out + 1] = tonumber(("%.12g"):format(a + i * h)) end
  return out
end

-- All combinations of the grid's values, in a fixed order (keys sorted).
function S.expand(grid)
  local keys = {}
  for k in pairs(grid) do keys[#keys + 1] = k end
  table.sort(keys)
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

local function quote(s)
  s = tostring(s)
  if s:match("^[%w%._/=:+-]+$") then return s end
  return "'" .. s:gsub("'", "'\\''") .. "'"
end

local function fmtval(v)
  if math.type(v) == "float" then return ("%.17g"):format(v) end
  return tostring(v)
end

-- The program running this script (so workers use the same build).
local function program()
  return ACTIVESHELL_PROGRAM or "activeshell"
end

-- Parses "result k=v k=v ..." into a table (numbers converted).
function S.parse_result(line)
  if not line or not line:match("^result ") then return nil end
  local r = {}
  for k, v in line:gmatch("(%S+)=(%S+)") do r[k] = tonumber(v) or v end
  return r
end

local function command(o, i, point)
  local parts = { quote(o.program or program()), "-q", quote(o.script) }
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

local function points_of(o)
  if type(o.script) ~= "string" then fail("script is required") end
  local points = o.points or (o.grid and S.expand(o.grid))
  if type(points) ~= "table" or #points == 0 then fail("give points = {...} or grid = {...}") end
  return points
end

-- The job list: one self-contained command per point, writing its result
-- line into dir/point_NNNN.txt (for GNU parallel, SLURM arrays, ...).
function S.jobs(o)
  local points = points_of(o)
  local dir = o.dir or "sweep"
  local lines = {}
  for i, p in ipairs(points) do
    lines[i] = ("%s > %s"):format(command(o, i, p), quote(("%s/point_%04d.txt"):format(dir, i)))
  end
  return lines
end

-- Writes the job list to a file (one command per line) and the directory.
function S.write_jobs(o, path)
  os.execute("mkdir -p " .. quote(o.dir or "sweep"))
  local f = assert(io.open(path, "w"))
  for _, l in ipairs(S.jobs(o)) do f:write(l, "\n") end
  f:close()
end

-- Collects the result lines of a job list's points into rows (in order).
function S.merge(o)
  local points = points_of(o)
  local rows = {}
  for i, p in ipairs(points) do
    local f = io.open(("%s/point_%04d.txt"):format(o.dir or "sweep", i))
    local row
    if f then
      for line in f:lines() do row = S.parse_result(line) or row end
      f:close()
    end
    row = row or { status = "missing" }
    for k, v in pairs(p) do row[k] = v end
    rows[i] = row
  end
  if o.out then S.write_csv(o.out, rows, o.columns) end
  return rows
end

local function nproc()
  local p = io.popen("nproc 2>/dev/null")
  local n = p and tonumber(p:read("l"))
  if p then p:close() end
  return n or 1
end

-- Runs every point on `workers` processes (default: all cores) with
-- xargs -P, then merges. Returns the rows in point order.
function S.run(o)
  local points = points_of(o)
  local workers = o.workers or nproc()
  if math.type(workers) ~= "integer" or workers < 1 then fail("workers must be a positive integer") end
  local dir = o.dir or os.tmpname() .. ".d"
  local jobs_path = dir .. "/jobs.txt"
  local oo = {}
  for k, v in pairs(o) do oo[k] = v end
  oo.dir = dir
  S.write_jobs(oo, jobs_path)
  local t0 = os.time()
  -- a file the points share (a prepared state: o.shared_file, or the model
  -- scripts' prep=FILE) not made yet: the first point makes it alone, the
  -- others then load it
  local prep = o.shared_file or (o.args and o.args.prep)
  local jobs_from = jobs_path
  if prep and prep ~= "" and not io.open(prep) then
    local first = io.open(jobs_path):read("l")
    os.execute(first)
    jobs_from = dir .. "/rest.txt"
    os.execute(("tail -n +2 %s > %s"):format(quote(jobs_path), quote(jobs_from)))
  end
  local ok = os.execute(("xargs -P %d -d '\\n' -I CMD sh -c CMD < %s"):format(workers, quote(jobs_from)))
  local rows = S.merge(oo)
  if not o.dir then os.execute("rm -rf " .. quote(dir)) end
  if not ok and not o.allow_failures then
    for i, r in ipairs(rows) do
      if r.status == "missing" then fail(("point %d did not produce a result line"):format(i)) end
    end
  end
  return rows, os.time() - t0
end

-- CSV of rows: given columns, or the union of keys (sorted).
S.write_csv = require("activeshell.output").write_rows

return S
