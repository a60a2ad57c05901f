-- The protocols that move on between runs (protocol.staircase), and the
-- run that moves them: protocol.run, paper.run's loop. Loaded when first
-- used (protocol.lua forwards to it), so a script without one pays
-- nothing at the start.
local util = require "activeshell.util"
local protocol = require "activeshell.protocol"
local P = {}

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
local function move_on(s, reason, means)
  local moved, status = false, nil
  local list = {}
  for i, obj in ipairs(driven[s] or {}) do list[i] = obj end -- (one may remove another)
  for _, obj in ipairs(list) do
    if obj:due(s, reason) then
      local how = (reason == "steady" or reason == "stationary") and reason or "tmax"
      if obj:advance(s, how, means) then moved = true elseif reason == "stopped" then status = "tmax" end
    end
  end
  return moved, status
end

-- whether one of the protocols driven on s ended the run (st: its stats),
-- by the end it set during it (a staircase installed by a callback)
local function stopped_by_protocol(s, st)
  for _, obj in ipairs(driven[s] or {}) do
    if type(obj.stopped_run) == "function" and obj:stopped_run(s, st) then return true end
  end
  return false
end

-- the status of the last level when every protocol driven on s has ended
-- (a staircase's done), or nil (none driven, or one goes on)
local function ended_level(s)
  local list, status, t = driven[s] or {}, nil, nil
  if #list == 0 then return nil end
  for _, obj in ipairs(list) do
    if not obj.done then return nil end
    local last = type(obj.rows) == "table" and obj.rows[#obj.rows]
    if last and (not t or last.t >= t) then status, t = last.status, last.t end
  end
  return status or "tmax"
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
-- off until t. ended(st): for a run a callback stopped, the status of a
-- level that stop ends ("stationary": paper.run's window=) and the level's
-- means of A, AR, f_lat, f_long (its row's), or nil.
function P.run(s, o)
  util.check("protocol.run", "the shell", s, "shell")
  o = util.strict_options("protocol.run", o, { tmax = "number", vtol = "positive", settle = "finite",
    steady_now = "boolean", held = "function", ended = "function" })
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
  -- every staircase driven here has ended (its last level recorded: a
  -- resume= of its finished run): the run ended there, with the last
  -- level's status; it was held at that level's pressure on to tmax
  local ended = ended_level(s)
  if ended then return ended, { reason = ended, steps = 0, force_evals = 0, wall_s = 0, t = s.t } end
  while true do
    local hold, again = protocol.last_event(s), false
    local stop = next_stop(s)
    local limit = stop and math.min(stop, tmax) or tmax
    local held = hold and hold > s.t
    local at_stop = false
    if steady_now then -- (the run that never stopped stopped here, steady)
      steady_now = false
      reason, st = "steady", { reason = "steady", steps = 0, force_evals = 0, wall_s = 0, t = s.t }
      local later = protocol.last_event(s)
      again = later and later > s.t and s.t < tmax
    else
      if held and o.held then o.held(hold) end -- (paper.run's stationary stop: no window before it counts)
      if held then reason, st = run { tmax = math.min(hold, limit), steady = false } end
      at_stop = held and stop ~= nil and reason == "tmax" and s:time_reached(stop)
      if not at_stop and (not held or (reason == "tmax" and s.t < tmax)) then
        reason, st = run { tmax = limit, steady = true, vtol = vtol, settle = settle, check_every = CHECK_EVERY }
        local later = reason == "steady" and protocol.last_event(s)
        again = later and later > s.t and s.t < tmax
        at_stop = stop ~= nil and reason == "tmax" and s:time_reached(stop)
      end
    end
    -- (a steady state before a protocol's last change is not the run's:
    -- no level ends there)
    -- (a criterion's stop that ends a level: a stationary chattering shape)
    local ended_as, means
    local by_protocol = reason == "stopped" and stopped_by_protocol(s, st)
    if reason == "stopped" and not by_protocol and o.ended then ended_as, means = o.ended(st) end
    if (reason == "steady" and not again) or at_stop or by_protocol or ended_as then
      local moved, status = move_on(s, ended_as or reason, means)
      if moved then again = true
      elseif status then reason = status; st.stopped_by = nil; st.reason = status end
    end
    if not again then break end
  end
  return reason, st
end

-- P.describe(s) -> where the protocols driven on s are ("level 3/9
-- p=0.07": the progress line's label), or nil when none is
function P.describe(s)
  local words = {}
  for _, obj in ipairs(driven[s] or {}) do
    if type(obj.describe) == "function" then words[#words + 1] = obj:describe() end
  end
  return #words > 0 and table.concat(words, " ") or nil
end

-- P.outputs(s) -> {{what, path}, ...}: the files the protocols driven on
-- s write ("levels=" of a staircase), for a caller's check that no two
-- outputs are one file (util.distinct)
function P.outputs(s)
  util.check("protocol.outputs", "the shell", s, "shell")
  local out = {}
  for _, obj in ipairs(driven[s] or {}) do
    if type(obj.path) == "string" then out[#out + 1] = { "levels=", obj.path } end
  end
  return out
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
