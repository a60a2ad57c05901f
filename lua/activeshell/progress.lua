-- Progress line for long runs: one line on stderr, rewritten in place with
-- a carriage return, showing the time reached, steps per second, the area
-- A, the aspect ratio D/2R and (given tmax) the estimated time left. It is
-- shown only when stderr is a terminal (so logs and pipes stay clean) and
-- never when ACTIVESHELL_VERBOSITY is 0 (-q).
local core = require "activeshell.core"

local P = {}

local function usage(msg) error({ message = msg, usage = true }, 0) end

-- "45s", "12m05s", "3h20m"
function P.duration(sec)
  if sec ~= sec or sec == math.huge then return "?" end
  sec = math.floor(sec + 0.5)
  if sec < 60 then return ("%ds"):format(sec) end
  if sec < 3600 then return ("%dm%02ds"):format(sec // 60, sec % 60) end
  return ("%dh%02dm"):format(sec // 3600, sec % 3600 // 60)
end

local known = { tmax = true, interval = true, every = true, check = true, stream = true, force = true, width = true }

-- progress.install(s, opts) -> progress
-- opts: tmax (for the time left), interval (wall seconds between updates,
-- default 0.5; checked every `check` steps, default 25), every (update every
-- N steps instead), stream (default io.stderr), force (show even when
-- stderr is not a terminal), width (columns, default $COLUMNS or 80).
-- progress:update() redraws now; progress:done() clears the line and
-- removes the hook (also on <close>). progress.active says whether a line
-- is shown at all.
function P.install(s, opts)
  opts = opts or {}
  if type(opts) ~= "table" then usage("progress.install: options must be a table") end
  for k in pairs(opts) do
    if not known[k] then usage(("progress.install: unknown option '%s'"):format(tostring(k))) end
  end
  local tmax = opts.tmax
  if tmax ~= nil and type(tmax) ~= "number" then usage("progress.install: tmax must be a number") end
  local interval = opts.interval or 0.5
  if type(interval) ~= "number" or not (interval >= 0) then usage("progress.install: interval must be a number >= 0") end
  for _, k in ipairs { "every", "check" } do
    local v = opts[k]
    if v ~= nil and (math.type(v) ~= "integer" or v < 1) then
      usage(("progress.install: %s must be a positive integer"):format(k))
    end
  end

  local p = { active = false }
  local mt = { __close = function(self) self:done() end }
  function p.update() end
  function p.done() end
  local verbosity = rawget(_G, "ACTIVESHELL_VERBOSITY")
  if verbosity == 0 or not (opts.force or core.isatty(2)) then return setmetatable(p, mt) end

  local stream = opts.stream or io.stderr
  local width = opts.width or tonumber(os.getenv("COLUMNS") or "") or 80
  local clock = core.now
  local w0, t0 = clock(), s.t
  local last_w, last_step, shown = w0, s.steps, 0
  local rate = 0
  p.active = true

  function p.update(self, sh)
    sh = sh or s
    local now = clock()
    if now > last_w then rate = (sh.steps - last_step) / (now - last_w) end
    last_w, last_step = now, sh.steps
    local parts = {}
    parts[1] = tmax and tmax < math.huge and ("t=%.4g/%.4g"):format(sh.t, tmax) or ("t=%.4g"):format(sh.t)
    parts[#parts + 1] = ("%.0f steps/s"):format(rate)
    parts[#parts + 1] = ("A=%.5g"):format(sh:area())
    parts[#parts + 1] = ("D/2R=%.4f"):format(sh:aspect())
    if tmax and tmax < math.huge then
      local done_t = sh.t - t0
      local left = done_t > 0 and (tmax - sh.t) * (now - w0) / done_t or math.huge
      parts[#parts + 1] = "left " .. P.duration(math.max(left, 0))
    end
    local line = table.concat(parts, "  ")
    -- a wrapped line could not be rewritten with \r
    if #line > width - 1 then line = line:sub(1, width - 1) end
    stream:write("\r", line, (" "):rep(math.max(shown - #line, 0)))
    stream:flush()
    shown = #line
  end

  function p.done(self)
    if self.id then s:remove(self.id) end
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

return P
