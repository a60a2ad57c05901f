-- Pressure protocols. Each returns an object with :install(s) that registers
-- a before_force hook; `every` (steps) sets the cadence at which a
-- continuous protocol is evaluated (default: every step).
local util = require "activeshell.util"
local P = {}

local function check_num(fname, v, what) return util.check(fname, what, v, "finite") end

-- The protocols' hooks installed on each shell, hook id -> time of the
-- last change (weak: a shell collected takes its entry along), for
-- P.last_event. Per shell and hook: one object installed on two shells
-- (or twice on one) still counts on each.
local installed = setmetatable({}, { __mode = "k" })

-- Shells continued from a checkpoint (P.resumed): shell -> {steps, the
-- start time of the step before the file}, until the shell steps on.
local resumed = setmetatable({}, { __mode = "k" })

-- P.resumed(s, t_prev): s continues a run from a checkpoint whose last
-- step began at t_prev (checkpoint.load says so). Until s steps on, a step
-- installed with its time already reached at t_prev fired in the run
-- before the file was saved, and does not fire again: fired again, it put
-- back its pressure over a later change (two steps installed latest
-- first, resumed after both, ran at the earlier one's pressure).
function P.resumed(s, t_prev)
  util.check("protocol.resumed", "the shell", s, "shell")
  util.check("protocol.resumed", "t_prev", t_prev, "finite")
  resumed[s] = { steps = s.steps, t_prev = t_prev }
end

-- whether a step at t fired before s's checkpoint (as the core counts a
-- time reached, as_time_reached, at the start of the step before it)
local function fired_before(s, t)
  local r = resumed[s]
  if not r or r.steps ~= s.steps then return false end
  return s:time_reached(t, r.t_prev)
end

-- The object's :install(s) returns the hook id; :remove() takes the hook
-- off the shell it was last installed on. `last` is the time of the
-- protocol's last change of p (a number, or a function of the shell it
-- goes on; nil: none known, as for p = fn(s)).
local function hook(name, fn, trigger, last)
  return {
    name = name,
    install = function(self, s)
      util.colon("protocol:install", self)
      util.check("protocol:install", "the shell", s, "shell")
      -- a trigger may depend on the shell it goes on (a time of its own)
      local t = type(trigger) == "function" and trigger(s) or trigger or {}
      t.name = name
      self.id = s:on("before_force", fn, t)
      self.shell = s
      local last_t = type(last) == "function" and last(s) or last
      if last_t then
        installed[s] = installed[s] or {}
        installed[s][self.id] = last_t
      end
      return self.id
    end,
    remove = function(self)
      util.colon("protocol:remove", self)
      if self.id and self.shell then self.shell:remove(self.id) end
      if self.shell and self.id and installed[self.shell] then installed[self.shell][self.id] = nil end
      self.id, self.shell = nil, nil
    end,
  }
end

-- P.last_event(s) -> the latest time at which a protocol installed on s
-- still changes p (a step's time, a ramp's t1, a table's last point), or
-- nil when none is known. A steady state reached before it is not the
-- protocol's: paper.run runs to it before it looks for one, and a script
-- of its own can do the same, s:run{tmax = P.last_event(s)} first.
function P.last_event(s)
  util.check("protocol.last_event", "the shell", s, "shell")
  local ids = installed[s]
  if not ids or next(ids) == nil then return nil end
  -- a hook taken off by s:remove(id), not protocol:remove(), counts no more
  local live = {}
  for _, c in ipairs(s:stats().callbacks) do live[c.id] = true end
  local t
  for id, last in pairs(ids) do
    if not live[id] then ids[id] = nil
    elseif not t or last > t then t = last end
  end
  return t
end

-- p constant from now on.
function P.constant(p)
  check_num("protocol.constant", p, "p")
  -- once, at the first step after it is installed
  return hook("constant", function(s) s.pressure = p end, function(s) return { at = s.t } end)
end

-- p0 before t, p1 from t on.
function P.step(t, p1)
  check_num("protocol.step", t, "t"); check_num("protocol.step", p1, "p1")
  return hook("step", function(s) s.pressure = p1 end, function(s)
    if fired_before(s, t) then return { at = t, before = t } end -- (never: it fired before the file)
    return { at = t }
  end, t)
end

-- linear from p0 at t0 to p1 at t1, constant outside.
function P.ramp(o)
  util.check("protocol.ramp", "its options", o, "table")
  util.strict_options("protocol.ramp", o, { every = "count", t0 = "any", t1 = "any", p0 = "any", p1 = "any" })
  local t0, t1, p0, p1 = check_num("protocol.ramp", o.t0, "t0"), check_num("protocol.ramp", o.t1, "t1"),
    check_num("protocol.ramp", o.p0, "p0"), check_num("protocol.ramp", o.p1, "p1")
  if t1 <= t0 then util.misuse("protocol.ramp: t1 must be after t0") end
  return hook("ramp", function(s)
    local u = (s.t - t0) / (t1 - t0)
    u = u < 0 and 0 or (u > 1 and 1 or u)
    s.pressure = p0 + u * (p1 - p0)
  end, { every = o.every or 1 }, t1)
end

-- piecewise linear through {{t, p}, ...} (sorted by t; two points at one
-- time are a jump to the second), constant outside.
function P.table(points, o)
  if type(points) ~= "table" or #points < 1 then util.misuse("protocol.table: a list of {t, p} is required") end
  -- a plain copy of the points, read once: the hook walks it by #
  local copy = {}
  for i, q in ipairs(points) do
    util.check("protocol.table", ("point %d"):format(i), q, "table")
    copy[i] = { q[1], q[2] }
    check_num("protocol.table", q[1], ("point %d's t"):format(i)); check_num("protocol.table", q[2], ("point %d's p"):format(i))
    -- two points at one time are a jump (a staircase needs no short ramps)
    if i > 1 and q[1] < points[i - 1][1] then util.misuse("protocol.table: times must not decrease") end
  end
  if #copy < 1 then util.misuse("protocol.table: a list of {t, p} is required") end
  points = copy
  o = util.strict_options("protocol.table", o, { every = "count" })
  local j = 1
  return hook("table", function(s)
    local t = s.t
    while j < #points and points[j + 1][1] <= t do j = j + 1 end
    local a, b = points[j], points[j + 1]
    if t < points[1][1] or not b then s.pressure = (t < points[1][1]) and points[1][2] or a[2]; return end
    s.pressure = a[2] + (t - a[1]) / (b[1] - a[1]) * (b[2] - a[2])
  end, { every = o.every or 1 }, points[#points][1])
end

-- any function of the state: p = fn(s), e.g. feedback from the volume.
function P.fn(fn, o)
  if type(fn) ~= "function" then util.misuse("protocol.fn: a function is required") end
  o = util.strict_options("protocol.fn", o, { every = "count", needs = "list" })
  for i, need in ipairs(o.needs or {}) do
    if need ~= "curvature" and need ~= "forces" and need ~= "geometry" then
      util.misuse("protocol.fn: needs[%d] must be curvature, forces or geometry (got %s)", i,
        util.describe(need))
    end
  end
  -- the place of the function that gives p, where a wrong return is mended
  local info = debug.getinfo(fn, "S")
  local at = info and info.linedefined and info.linedefined > 0 and (util.source_name(info) .. ":" .. info.linedefined .. ": ") or ""
  return hook("function", function(s)
    local p = fn(s)
    if type(p) ~= "number" or p ~= p then
      util.error(at .. "pressure protocol returned " .. (p == nil and "nil" or util.describe(p))
        .. ", not a number (protocol.fn's function must return the pressure)")
    end
    s.pressure = p
  end, { every = o.every or 1, needs = o.needs })
end

-- ---- protocols that move on when the run stops (protocol.staircase) ----

-- P.staircase{ps = {p1, p2, ...} | from =, to =, step = [, back = true],
-- hold =, levels = PATH, on_level = fn(row, s)}: lua/activeshell/staircase.lua.
function P.staircase(o) return require("activeshell.staircase").new(o) end

-- The driver of such protocols (lua/activeshell/driver.lua, loaded when
-- first used): P.run(s, {tmax, vtol, settle, steady_now}) runs s as
-- paper.run does; P.drive(s, obj) and P.undrive(s, obj) register one;
-- P.running(s), P.steady_due(s), P.describe(s), P.outputs(s); P.states(s) and
-- P.restore(s, saved) for the checkpoints. (Named here, so that they are
-- listed with the rest.)
for _, name in ipairs { "run", "drive", "undrive", "running", "steady_due", "describe", "states", "restore", "outputs" } do
  P[name] = function(...) return require("activeshell.driver")[name](...) end
end

return P
