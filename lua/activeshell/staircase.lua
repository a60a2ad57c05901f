-- The quasi-static staircase (protocol.staircase): p steps through a list
-- of levels, each held until the shell is steady there (the run's own
-- steady test: vtol, settle) or for `hold` time units. A level ends
-- between runs: protocol.run (paper.run's loop) runs to the steady state
-- or to the level's hold, and the staircase then records the settled
-- state and sets the next level's p, as a loop over s:run would, bit for
-- bit. Its state (the level, since when, the rows) is saved with a
-- checkpoint (:state, :restore; paper.run does it).
local util = require "activeshell.util"
local F = "protocol.staircase"
local S = {}

-- The columns of a level's row and of levels= (examples/branches.lua's
-- out= columns first: its file's contract), '# name: meaning [unit]'.
S.columns = {
  { "branch", "up or down: the direction p came from (the first level: the direction to the second)" },
  { "p", "pressure of the level", "force/length^2" },
  { "status", "how the level ended: steady, or tmax (held for hold)" },
  { "t", "time the level ended (settled)", "time" },
  { "A", "area of the network", "length^2" },
  { "AR", "aspect ratio D/2R", "1" },
  { "V", "enclosed volume", "length^3" },
  { "f_lat", "excited fraction of the latitudinal springs", "1" },
  { "f_long", "excited fraction of the longitudinal springs", "1" },
  { "level", "index of the level in ps" },
  { "t_start", "time the level began", "time" },
  { "steps", "step count when the level ended" },
  { "asym", "largest relative spread of a ring's radii", "1" },
  { "hash", "s:hash() of the settled state" },
}

-- The levels from..to by step (both ends on the grid as sweep.range
-- makes it, 12 digits), and back down without the top with back=true.
local function levels_between(o)
  local from = util.check(F, "from", o.from, "finite")
  local to = util.check(F, "to", o.to, "finite")
  local step = util.check(F, "step", o.step, "positive")
  local range = require("activeshell.sweep").range
  local ps
  if to >= from then ps = range(from, to, step)
  else -- downwards: the upward range of the negated ends, negated
    ps = range(-from, -to, step)
    for i, p in ipairs(ps) do ps[i] = -p end
  end
  if o.back then
    for i = #ps - 1, 1, -1 do ps[#ps + 1] = ps[i] end
  end
  return ps
end

local function check_levels(o)
  if o.ps ~= nil then
    if o.from ~= nil or o.to ~= nil or o.step ~= nil or o.back ~= nil then
      util.misuse("%s: give ps, or from, to and step (with back), not both", F)
    end
    util.check(F, "ps", o.ps, "list")
    local n = #o.ps
    if n < 1 then util.misuse("%s: ps must be a non-empty list of pressures", F) end
    local ps = {}
    for i = 1, n do ps[i] = util.check(F, ("ps[%d]"):format(i), o.ps[i], "finite") end
    return ps
  end
  if o.from == nil and o.to == nil and o.step == nil then
    util.misuse("%s: the levels are required: ps = {p1, p2, ...}, or from, to and step (with back = true)", F)
  end
  return levels_between(o)
end

-- up or down for level i (the first: towards the second)
local function branch(ps, i)
  if i == 1 then return (ps[2] or ps[1]) >= ps[1] and "up" or "down" end
  return ps[i] >= ps[i - 1] and "up" or "down"
end

local Staircase = {}
Staircase.__index = Staircase

function S.new(o)
  util.check(F, "its options", o, "table")
  util.strict_options(F, o, { ps = "any", from = "any", to = "any", step = "any", back = "boolean", hold = "any",
    levels = "string", on_level = "function" })
  local self = setmetatable({ name = "staircase", ps = check_levels(o) }, Staircase)
  if o.hold ~= nil then
    self.hold = util.check(F, "hold", o.hold, "positive") -- (0, negative, NaN, inf refused; leave it out for none)
  end
  if o.levels ~= nil then
    if o.levels == "" then util.misuse("%s: levels must be a file name (got an empty string)", F) end
    self.path = o.levels
  end
  self.on_level = o.on_level
  self.rows, self.level = {}, 1
  return self
end

-- st:install(s) -> st: p = ps[1] now; the levels follow when protocol.run
-- (paper.run) runs s. On another shell it leaves the one before and
-- starts afresh.
function Staircase:install(s)
  util.colon("staircase:install", self)
  util.check("staircase:install", "the shell", s, "shell")
  if self.path then util.check_output(self.path, "levels=") end -- before the run, not at its first level
  if self.shell then self:remove() end
  self.shell, self.level, self.t0, self.done, self.rows = s, 1, s.t, false, {}
  -- the state's pressure before the first level's: a restore (a resumed
  -- run) puts it back, as the file holds it
  self.loaded_p = s.pressure
  s.pressure = self.ps[1]
  local protocol = require "activeshell.protocol"
  protocol.drive(s, self)
  -- installed by a callback while protocol.run runs s: that run's end was
  -- set without this hold, so it is set now, where the run's tmax would
  -- be (later levels begin between runs, whose end the driver sets). A
  -- before_force hook that stopped the run there had run the hooks
  -- installed before it at that step, and the next run ran them again.
  if self.hold and protocol.running(s) then
    s:stop_at(self.t0 + self.hold, "staircase")
    self.armed = true
  end
  return self
end

function Staircase:remove()
  util.colon("staircase:remove", self)
  local s = self.shell
  if not s then return end
  self:disarm()
  require("activeshell.protocol").undrive(s, self)
  self.shell = nil
end

-- the run's end a level begun during a run set, once the level has ended
-- (or the staircase is removed while that run goes on: the run goes on)
function Staircase:disarm()
  util.colon("staircase:disarm", self)
  local s = self.shell
  if self.armed and s and require("activeshell.protocol").running(s) then s:stop_at(math.huge) end
  self.armed = nil
end

-- whether the run that just ended (its stats st) was ended by the end this
-- staircase set
function Staircase:stopped_run(s, st)
  util.colon("staircase:stopped_run", self)
  return self.armed == true and self.shell == s and type(st) == "table" and st.stopped_by == "staircase"
end

-- the time the current level's hold ends (nil: no hold, or the staircase is done)
function Staircase:deadline()
  util.colon("staircase:deadline", self)
  if self.done or not self.hold or not self.shell then return nil end
  return self.t0 + self.hold
end

-- whether the level ends now: at a steady stop, or at its hold (the run's
-- tmax, or the run's end it set when a callback installed it)
function Staircase:due(s, reason)
  util.colon("staircase:due", self)
  util.check("staircase:due", "the shell", s, "shell")
  util.check("staircase:due", "the reason", reason, "string")
  if self.done or self.shell ~= s then return false end
  if reason == "steady" or reason == "stationary" then return true end
  local d = self:deadline()
  return d ~= nil and s:time_reached(d)
end

-- where it is, for the progress line: "level 3/9 p=0.07"
function Staircase:describe()
  util.colon("staircase:describe", self)
  if self.done then return ("levels done (%d)"):format(#self.ps) end
  return ("level %d/%d p=%g"):format(self.level, #self.ps, self.ps[self.level])
end

-- Records the level's settled state (status steady, stationary or tmax;
-- means: a stationary level's window means of A, AR, f_lat, f_long, which
-- its row gives), writes levels=, and moves to the
-- next level: true when there is one (the run goes on).
function Staircase:advance(s, status, means)
  util.colon("staircase:advance", self)
  util.check("staircase:advance", "the shell", s, "shell")
  if status ~= "steady" and status ~= "tmax" and status ~= "stationary" then
    util.misuse("staircase:advance: the status must be steady, stationary or tmax (got %s)", util.describe(status))
  end
  if self.shell ~= s then util.misuse("staircase:advance: the staircase is not installed on this shell") end
  if self.done then util.misuse("staircase:advance: the staircase has ended (its last level is recorded)") end
  local o = s:observe()
  local row = { branch = branch(self.ps, self.level), p = s.pressure, status = status, t = s.t, A = o.A, AR = o.AR,
    V = o.V, f_lat = o.f_lat, f_long = o.f_long, level = self.level, t_start = self.t0, steps = s.steps,
    asym = o.asym, hash = s:hash() }
  -- a stationary level (its springs still switching) is its last window's
  -- means, as the result line's: the state flickers
  if means ~= nil then
    util.check("staircase:advance", "the means", means, "table")
    for _, k in ipairs { "A", "AR", "f_lat", "f_long" } do
      row[k] = util.check("staircase:advance", "the means' " .. k, means[k], "number")
    end
  end
  self.rows[#self.rows + 1] = row
  self:disarm()
  if self.path then self:write(self.path) end
  if self.on_level then self.on_level(S.copy(row), s) end
  if self.level >= #self.ps then
    self.done = true
    return false
  end
  self.level, self.t0 = self.level + 1, s.t
  s.pressure = self.ps[self.level]
  return true
end

function S.copy(row)
  local c = {}
  for k, v in pairs(row) do c[k] = v end
  return c
end

-- st:levels() -> the rows of the levels ended so far (copies), in order
function Staircase:levels()
  util.colon("staircase:levels", self)
  local out = {}
  for i, r in ipairs(self.rows) do out[i] = S.copy(r) end
  return out
end

-- st:write(path): the rows so far as a CSV (PATH.tmp, renamed: a run
-- stopped at any moment leaves the file whole, the levels ended by then)
function Staircase:write(path)
  util.colon("staircase:write", self)
  util.check_path(path, "staircase:write")
  require("activeshell.output").write_rows(path, self.rows, S.columns)
end

-- What a checkpoint keeps: the levels (to check the file is this
-- staircase's), the level, since when, the rows.
function Staircase:state()
  util.colon("staircase:state", self)
  return { ps = self.ps, hold = self.hold or false, level = self.level, t0 = self.t0, done = self.done,
    rows = self.rows }
end

function Staircase:restore(t)
  util.colon("staircase:restore", self)
  if type(t) ~= "table" or type(t.ps) ~= "table" or math.type(t.level) ~= "integer" or type(t.t0) ~= "number"
    or type(t.rows) ~= "table" then
    util.error("a staircase's state must hold ps, level, t0 and rows")
  end
  if #t.ps ~= #self.ps then
    util.error(("the staircase saved has %d levels, this one %d"):format(#t.ps, #self.ps))
  end
  for i, p in ipairs(self.ps) do
    if t.ps[i] ~= p then
      util.error(("the staircase saved has ps[%d] = %.17g, this one %.17g"):format(i, t.ps[i], p))
    end
  end
  if (t.hold or nil) ~= self.hold then
    util.error(("the staircase saved has hold = %s, this one %s"):format(tostring(t.hold or "none"),
      tostring(self.hold or "none")))
  end
  if t.level < 1 or t.level > #self.ps then util.error(("a staircase's level must be in 1..%d"):format(#self.ps)) end
  self.level, self.t0, self.done = t.level, t.t0, t.done == true
  self.rows = {}
  for i, r in ipairs(t.rows) do self.rows[i] = S.copy(r) end
  -- install set p to the first level's: the loaded state's pressure is the run's
  if self.shell and self.loaded_p then self.shell.pressure = self.loaded_p end
end

return S
