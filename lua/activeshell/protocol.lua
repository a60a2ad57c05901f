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

-- The protocols that a driver (P.run) moves on between runs, per shell in
-- the order installed (weak: a shell collected takes its list along).
-- Each has :deadline() (its level's end, or nil), :due(s, reason) and
-- :advance(s, status) (true: p moved, the run goes on), :state() and
-- :restore(t) for the checkpoints.
local driven = setmetatable({}, { __mode = "k" })
-- The shells P.run runs now, -> whether the steady test is on in that run
local driving = setmetatable({}, { __mode = "k" })
local CHECK_EVERY = 100 -- the run's check interval (as_default_steady), passed to s:run by P.run

-- P.drive(s, obj): obj is moved on by P.run on s (its :install does it;
-- P.undrive(s, obj), from its :remove, ends it)
function P.drive(s, obj)
  util.check("protocol.drive", "the shell", s, "shell")
  util.check("protocol.drive", "the protocol", obj, "table")
  util.check("protocol.drive", "the protocol's name", obj.name, "name")
  for _, m in ipairs { "deadline", "due", "advance", "state", "restore" } do
    util.check("protocol.drive", ("the protocol's %s"):format(m), obj[m], "function")
  end
  driven[s] = driven[s] or {}
  table.insert(driven[s], obj)
end
function P.undrive(s, obj)
  util.check("protocol.undrive", "the shell", s, "shell")
  local list = driven[s] or {}
  for i = #list, 1, -1 do if list[i] == obj then table.remove(list, i) end end
end
-- P.running(s): whether P.run is running s now (a callback installs a
-- staircase during its run)
function P.running(s) return driving[s] ~= nil end

-- P.steady_due(s): whether the run the state is in tests it for the steady
-- state after this step's hooks (P.run's steady run, on its check step): a
-- checkpoint saved here holds a state that the run may find steady, and a
-- resumed run must decide as it would (s:is_steady), before its first step
function P.steady_due(s)
  util.check("protocol.steady_due", "the shell", s, "shell")
  return driving[s] == true and s.steps % CHECK_EVERY == 0
end

-- the earliest end of a level (a hold) among the protocols driven on s
local function next_stop(s)
  local t
  for _, obj in ipairs(driven[s] or {}) do
    local d = obj:deadline()
    if d and (not t or d < t) then t = d end
  end
  return t
end

-- The run stopped (steady, at a level's end, or by a staircase's hook):
-- each protocol whose level ends here moves on. -> whether one moved on
-- (the run goes on), and the status of the run's end when one ended it at
-- its last hold ("tmax": its hook stopped the run, which says "stopped")
local function move_on(s, reason)
  local moved, status = false, nil
  local list = {}
  for i, obj in ipairs(driven[s] or {}) do list[i] = obj end -- (one may remove another)
  for _, obj in ipairs(list) do
    if obj:due(s, reason) then
      local how = reason == "steady" and "steady" or "tmax"
      if obj:advance(s, how) then moved = true elseif reason == "stopped" then status = "tmax" end
    end
  end
  return moved, status
end

-- whether one of the protocols driven on s stopped the run by its hook
local function stopped_by_protocol(s)
  for _, obj in ipairs(driven[s] or {}) do if obj.stopped then return true end end
  return false
end

-- P.run(s, {tmax =, vtol =, settle =, steady_now =, held =}) -> reason, stats: s run
-- to its steady state or tmax under the protocols installed on it, as
-- paper.run runs a model (bitwise the same steps as one run):
-- - a protocol that still changes p later (protocol.last_event) holds the
--   steady stop off until then;
-- - a staircase's level ends at a steady stop or at its hold (the run's
--   end is the level's hold): the staircase moves on and the run goes on,
--   until its last level ends (the run's status is that level's).
-- steady_now: the state (a resumed one) is steady by the run's test on a
-- step the run tested (protocol.steady_due when it was saved): the run
-- stopped there. held(t): called before each run with the steady stop held
-- off until t.
function P.run(s, o)
  util.check("protocol.run", "the shell", s, "shell")
  o = util.strict_options("protocol.run", o, { tmax = "number", vtol = "positive", settle = "finite",
    steady_now = "boolean", held = "function" })
  local tmax = o.tmax or math.huge
  if tmax ~= tmax then util.misuse("protocol.run: tmax must be a number, not NaN") end
  local vtol, settle = o.vtol or s.vtol, o.settle or s.settle
  local function run(def)
    driving[s] = def.steady
    local done <close> = setmetatable({}, { __close = function() driving[s] = nil end })
    return s:run(def)
  end
  local reason, st
  local steady_now = o.steady_now
  while true do
    local hold, again = P.last_event(s), false
    local stop = next_stop(s)
    local limit = stop and math.min(stop, tmax) or tmax
    local held = hold and hold > s.t
    local at_stop = false
    if steady_now then -- (the run that never stopped stopped here, steady)
      steady_now = false
      reason, st = "steady", { reason = "steady", steps = 0, force_evals = 0, wall_s = 0, t = s.t }
      local later = P.last_event(s)
      again = later and later > s.t and s.t < tmax
    else
      if held and o.held then o.held(hold) end -- (paper.run's stationary stop: no window before it counts)
      if held then reason, st = run { tmax = math.min(hold, limit), steady = false } end
      at_stop = held and stop ~= nil and reason == "tmax" and s:time_reached(stop)
      if not at_stop and (not held or (reason == "tmax" and s.t < tmax)) then
        reason, st = run { tmax = limit, steady = true, vtol = vtol, settle = settle, check_every = CHECK_EVERY }
        local later = reason == "steady" and P.last_event(s)
        again = later and later > s.t and s.t < tmax
        at_stop = stop ~= nil and reason == "tmax" and s:time_reached(stop)
      end
    end
    -- (a steady state before a protocol's last change is not the run's:
    -- no level ends there)
    if (reason == "steady" and not again) or at_stop or (reason == "stopped" and stopped_by_protocol(s)) then
      local moved, status = move_on(s, reason)
      if moved then again = true
      elseif status then reason = status; st.stopped_by = nil; st.reason = status end
    end
    if not again then break end
  end
  return reason, st
end

-- P.states(s) -> the states of the protocols driven on s, in the order
-- installed, or nil when there are none (a checkpoint then holds nothing
-- more than before)
function P.states(s)
  local list = driven[s]
  if not list or #list == 0 then return nil end
  local out = {}
  for i, obj in ipairs(list) do out[i] = { name = obj.name, state = obj:state() } end
  return out
end

-- P.restore(s, saved) -> true, or nil and why: each protocol driven on s
-- (installed again, by a resumed run's setup) takes the state saved at
-- its place in the order
function P.restore(s, saved)
  util.check("protocol.restore", "the shell", s, "shell")
  local list = driven[s] or {}
  saved = type(saved) == "table" and saved or {}
  if #saved ~= #list then
    local names = {}
    for i, e in ipairs(saved) do names[i] = tostring(type(e) == "table" and e.name or "?") end
    return nil, ("the run had %d protocol%s that move on between runs (%s) when it was saved, and %d %s installed now"):format(
      #saved, #saved == 1 and "" or "s", #saved > 0 and table.concat(names, ", ") or "none", #list,
      #list == 1 and "is" or "are")
  end
  for i, obj in ipairs(list) do
    local e = saved[i]
    if type(e) ~= "table" or e.name ~= obj.name then
      return nil, ("protocol %d was a %s, not a %s"):format(i, tostring(type(e) == "table" and e.name), obj.name)
    end
    local ok, err = util.passed_on(pcall(obj.restore, obj, e.state))
    if not ok then return nil, ("the %s's state: %s"):format(obj.name, util.reason(err)) end
  end
  return true
end

return P
