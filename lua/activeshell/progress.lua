-- Progress line for long runs: one line on stderr, rewritten in place with
-- a carriage return, showing the time reached, steps per second, the area
-- A, the aspect ratio D/2R and (given tmax) the wall time left, labelled
-- "to tmax"; given vtol, also the wall time until the largest vertex speed
-- reaches vtol at its recent exponential rate of decay ("steady in"). It
-- is shown only when stderr is a terminal (so logs and pipes stay clean)
-- and never when ACTIVESHELL_VERBOSITY is 0 (-q).
local core = require "activeshell.core"

local P = {}

local util = require "activeshell.util"
local usage = util.misuse

-- "45s", "12m05s", "3h20m"
function P.duration(sec)
  util.check("progress.duration", "seconds", sec, "number")
  if sec ~= sec or sec == math.huge then return "?" end
  sec = math.floor(sec + 0.5)
  if sec < 60 then return ("%ds"):format(sec) end
  if sec < 3600 then return ("%dm%02ds"):format(sec // 60, sec % 60) end
  return ("%dh%02dm"):format(sec // 3600, sec % 3600 // 60)
end

-- shells that show a line now (so that a run shows one line, not two)
local attached = setmetatable({}, { __mode = "k" })

-- the options: those checked below take any value here
local known = { tmax = "any", interval = "any", every = "any", check = "any", stream = "any", force = "boolean",
  width = "count", label = "any", vtol = "any" }

-- progress.install's options, each refused in one line at the script's
-- line; returns them (a table for nil) and the interval between updates
-- (opts.interval, else $ACTIVESHELL_PROGRESS_INTERVAL, else 0.5 s).
local function checked_options(opts)
  opts = opts or {}
  if type(opts) ~= "table" then usage("progress.install: options must be a table") end
  util.strict_options("progress.install", opts, known)
  if opts.stream ~= nil and not (io.type(opts.stream) == "file" or (type(opts.stream) == "table"
      and type(opts.stream.write) == "function" and type(opts.stream.flush) == "function")) then
    usage(("progress.install: stream must be a file (or a table with write and flush; got %s)"):format(
      util.describe(opts.stream)))
  end
  local tmax, vtol, label = opts.tmax, opts.vtol, opts.label
  if tmax ~= nil and type(tmax) ~= "number" then usage("progress.install: tmax must be a number") end
  if vtol ~= nil and (type(vtol) ~= "number" or not (vtol > 0)) then usage("progress.install: vtol must be a number > 0") end
  if label ~= nil and type(label) ~= "string" and type(label) ~= "function" then
    usage("progress.install: label must be a string or a function of the shell")
  end
  local interval = opts.interval
  if interval == nil then -- the environment's, named as such when it is wrong
    local env = os.getenv("ACTIVESHELL_PROGRESS_INTERVAL")
    interval = env and env ~= "" and tonumber(env) or 0.5
    if env and env ~= "" and not (tonumber(env) and tonumber(env) >= 0 and tonumber(env) < math.huge) then
      util.usage(("ACTIVESHELL_PROGRESS_INTERVAL must be a number of seconds >= 0 (got '%s')"):format(env))
    end
  end
  if type(interval) ~= "number" or not (interval >= 0) then usage("progress.install: interval must be a number >= 0") end
  for _, k in ipairs { "every", "check" } do
    local v = opts[k]
    if v ~= nil and (math.type(v) ~= "integer" or v < 1) then
      usage(("progress.install: %s must be a positive integer"):format(k))
    end
  end
  return opts, interval
end

-- progress.install(s, opts) -> progress
-- opts: tmax (for the time left), vtol (for the time to the steady
-- state), label (a word shown first, e.g. "preparing"; or a function of
-- the shell giving it, or nil, at each update: a staircase's level), interval (wall seconds between updates,
-- default $ACTIVESHELL_PROGRESS_INTERVAL or 0.5; checked every `check` steps, default 25), every (update every
-- N steps instead), stream (default io.stderr), force (show even when
-- stderr is not a terminal), width (columns, default $COLUMNS or 80).
-- progress:update() redraws now; progress:done() clears the line and
-- removes the hook (also on <close>). progress.active says whether a line
-- is shown at all.
function P.install(s, opts)
  util.check("progress.install", "the shell", s, "shell")
  local interval
  opts, interval = checked_options(opts)
  local tmax, vtol, label = opts.tmax, opts.vtol, opts.label

  local p = { active = false }
  local mt = { __close = function(self) self:done() end }
  function p.update() end
  function p.done() end
  local verbosity = rawget(_G, "ACTIVESHELL_VERBOSITY")
  if verbosity == 0 or not (opts.force or core.isatty(2)) then return setmetatable(p, mt) end

  attached[s] = (attached[s] or 0) + 1
  local stream = opts.stream or io.stderr
  local width = opts.width or tonumber(os.getenv("COLUMNS") or "") or 80
  local clock = core.now
  local w0, t0 = clock(), s.t
  local last_w, last_step, shown = w0, s.steps, 0
  local rate = 0
  local speed_t, speed_log -- the last sample of log(max speed), for its decay rate
  p.active = true

  -- wall seconds until the largest speed decays to vtol at its rate since
  -- the last update; nil while it does not decay
  local function to_steady(sh, wall_per_t)
    if not vtol then return nil end
    local v = sh:max_speed()
    if not (v > 0) then return nil end
    local lv, est = math.log(v), nil
    if speed_t and sh.t > speed_t then
      local k = (speed_log - lv) / (sh.t - speed_t) -- decay rate per unit time
      if k > 0 then est = math.max(lv - math.log(vtol), 0) / k * wall_per_t end
    end
    speed_t, speed_log = sh.t, lv
    return est
  end

  function p.update(self, sh)
    util.colon("progress:update", self, p)
    sh = sh or s
    util.check("progress:update", "the shell", sh, "shell")
    local now = clock()
    if now > last_w then rate = (sh.steps - last_step) / (now - last_w) end
    last_w, last_step = now, sh.steps
    local parts = {}
    local shown_label = label
    if type(label) == "function" then shown_label = label(sh) end
    if shown_label ~= nil then parts[1] = tostring(shown_label) end
    parts[#parts + 1] = tmax and tmax < math.huge and ("t=%.4g/%.4g"):format(sh.t, tmax) or ("t=%.4g"):format(sh.t)
    parts[#parts + 1] = ("%.0f steps/s"):format(rate)
    parts[#parts + 1] = ("A=%.5g"):format(sh:area())
    parts[#parts + 1] = ("D/2R=%.4f"):format(sh:aspect())
    local done_t = sh.t - t0
    local wall_per_t = done_t > 0 and (now - w0) / done_t or math.huge
    local steady = to_steady(sh, wall_per_t)
    if steady then parts[#parts + 1] = "steady in ~" .. P.duration(steady) end
    if tmax and tmax < math.huge then
      parts[#parts + 1] = P.duration(math.max((tmax - sh.t) * wall_per_t, 0)) .. " to tmax"
    end
    local line = table.concat(parts, "  ")
    -- a wrapped line could not be rewritten with \r
    if #line > width - 1 then line = line:sub(1, width - 1) end
    stream:write("\r", line, (" "):rep(math.max(shown - #line, 0)))
    stream:flush()
    shown = #line
  end

  function p.done(self)
    util.colon("progress:done", self, p)
    if self.id then
      s:remove(self.id)
      attached[s] = (attached[s] or 1) > 1 and attached[s] - 1 or nil
    end
    self.id = nil
    if shown > 0 then
      stream:write("\r", (" "):rep(shown), "\r")
      stream:flush()
    end
    shown = 0
  end

  -- a script that forgot done(): the line is blanked when p is collected
  -- (at exit at the latest); the hook is left alone, the shell may be gone
  mt.__gc = function()
    if shown > 0 then pcall(stream.write, stream, "\r", (" "):rep(shown), "\r") end
  end

  local hook
  if opts.every then
    hook = function(sh) p:update(sh) end
  else
    hook = function(sh) if clock() - last_w >= interval then p:update(sh) end end
  end
  p.id = s:on("after_step", hook, { every = opts.every or opts.check or 25, name = "progress" })
  return setmetatable(p, mt)
end

-- Every s:run and s:step shows the line on a terminal (scripts, the REPL),
-- unless the shell shows one already (shell.paper.run's, a script's own):
-- the core calls this before each run (core.on_run) and closes what it
-- returns when the run ends. Nothing is wrapped, so the methods' own
-- errors and tracebacks are untouched.
function P.auto(s, tmax, vtol)
  util.check("progress.auto", "the shell", s, "shell")
  util.check("progress.auto", "tmax", tmax, "number?"); util.check("progress.auto", "vtol", vtol, "number?")
  if attached[s] or rawget(_G, "ACTIVESHELL_VERBOSITY") == 0 or not core.isatty(2) then return nil end
  if tmax and not (tmax > s.t and tmax < math.huge) then tmax = nil end
  local bar = P.install(s, { tmax = tmax, vtol = vtol })
  return { close = function() bar:done() end }
end
-- kept for scripts that called it: the observer is on whatever the methods
function P.wrap() core.on_run(P.auto) end
if core.isatty(2) and rawget(_G, "ACTIVESHELL_VERBOSITY") ~= 0 then core.on_run(P.auto) end

return P
