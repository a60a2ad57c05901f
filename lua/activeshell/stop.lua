-- Stopping criteria besides the core's steady state and time limit: each
-- installs an after_step hook that returns true to stop the run (the run's
-- reason is then "stopped").
local util = require "activeshell.util"
local core = require "activeshell.core"
local S = {}

local function is_shell(v) return getmetatable(v) == "activeshell.shell" end

-- The criteria made without a shell and not yet installed, in the order
-- made, with where the script made each: `shell.stop.when(pred)` alone
-- does nothing, and the run went to tmax unsaid. The end of every run
-- (core.after_run) says each once, and lets it go. Held strongly: a
-- criterion dropped at once (the commonest slip) must still be said,
-- whenever the collector runs.
local waiting = {}
local function forget(crit)
  for i, c in ipairs(waiting) do
    if c == crit then table.remove(waiting, i); return end
  end
end
local function say_uninstalled(s, reason)
  if #waiting == 0 then return end
  local said = waiting
  waiting = {}
  local ok, t = pcall(function() return s.t end) -- (a shell a callback closed has none)
  for _, c in ipairs(said) do
    io.stderr:write(("activeshell: warning: %sthe stop criterion '%s' made here is installed on no shell, so it "
      .. "took no part in this run (%s at t=%.6g): install it before the run (crit:install(s)), or make it with "
      .. "shell.stop.when(s, pred, ...)\n"):format(util.printable(c.made_at), util.printable(c.name), tostring(reason),
      ok and t or 0 / 0))
  end
end
core.after_run(say_uninstalled)

-- a criterion made by make(...) and installed on s at once (the forms with
-- a shell first), so it is not among the waiting ones
local function installed_on(s, make, ...)
  local crit = make(...)
  forget(crit)
  crit:install(s)
  return crit
end

-- stop when pred(s) is true (Lua's truth: any value but nil and false,
-- 0 included), checked every `every` steps (default 100). `name` (default
-- "stop") is the hook's, which a run's stats give as stopped_by (and
-- paper.run's result line) when it stops the run. S.when(s, pred, ...)
-- installs it on s at once.
function S.when(pred, every, name, ...)
  if is_shell(pred) then return installed_on(pred, S.when, every, name, ...) end
  if type(pred) ~= "function" then util.misuse("stop.when: a function is required") end
  util.check("stop.when", "every", every, "count?")
  util.check("stop.when", "name", name, "string?")
  local crit = {
    name = name or "stop",
    made_at = util.where(),
    install = function(self, s)
      util.colon("stop:install", self)
      util.check("stop:install", "the shell", s, "shell")
      self.id = s:on("after_step", function(sh) return pred(sh) and true or false end,
        { every = every or 100, name = name or "stop" })
      self.shell = s
      forget(self)
      return self.id
    end,
    remove = function(self) -- takes the hook off the shell it was installed on
      util.colon("stop:remove", self)
      forget(self)
      if self.id and self.shell then self.shell:remove(self.id) end
      self.id, self.shell = nil, nil
    end,
  }
  waiting[#waiting + 1] = crit
  return crit
end

-- stop when the area leaves [lo, hi]; S.area_outside(s, lo, hi [, every])
-- installs it on s at once.
function S.area_outside(lo, hi, every, ...)
  if is_shell(lo) then return installed_on(lo, S.area_outside, hi, every, ...) end
  util.check("stop.area_outside", "lo", lo, "number"); util.check("stop.area_outside", "hi", hi, "number")
  -- lo above hi leaves no area inside: the run would stop at its first check
  if not (lo <= hi) then util.misuse("stop.area_outside: lo must be <= hi (got lo=%g, hi=%g): no area lies between them", lo, hi) end
  return S.when(function(s) local A = s:area(); return A < lo or A > hi end, every, "area_outside")
end

-- Chattering: springs whose curvature sits at a threshold can switch back
-- and forth every few steps while the shape no longer changes (a sliding
-- mode, model 3 at low pressure), so the absorbing-state criterion (no
-- switch for `settle`) is never met and the run goes on to tmax.
-- S.stationary{window=50, wtol=1e-4} stops such a run once springs still
-- switch but the means of A and D/2R over three successive windows of
-- `window` time units agree to `wtol` (relative). A, D/2R and the excited
-- fractions are sampled 50 times a window. After the stop, obj.result
-- holds the last window's means (A, AR, f_lat, f_long), its switches per
-- time unit (chatter) and the spread of A (relative) and of D/2R in it
-- (osc_A, osc_AR); nil while the run has not stopped by it.
-- `switches` (default: the shell's count of K changes, s:stats().switches)
-- gives a running count of switches; :state() and :restore(t) keep the
-- windows in a checkpoint (checkpoint.save(s, path, {rule, stationary})).
-- s.t set back (between runs) drops the windows: they start again there.
local STATIONARY = { window = "positive", wtol = "positive", name = "name", switches = "function" }
local SAMPLES = 50 -- per window
local RESULT_FIELDS = { "A", "AR", "f_lat", "f_long", "chatter", "osc_A", "osc_AR" } -- (obj.result's)

function S.stationary(o)
  o = util.strict_options("stop.stationary", o or {}, STATIONARY)
  local window, wtol, name = o.window or 50, o.wtol or 1e-4, o.name or "stationary"
  local count = o.switches or function(s) return s:stats().switches end
  local w -- the windows' accumulators (one table: :state() saves it whole)
  -- need: the samples that close the window. The first holds its own
  -- first sample at t0 and 50 more; the next begin after the sample that
  -- closed the last. Counted, not timed alone: measured from a sample's
  -- time, a window of steps that do not divide the period closed a sample
  -- late whenever its first step overshot its mark more than its last did,
  -- or t's rounding drifted past 1e-9 (dt=0.03: 9 of 31 windows held 51
  -- samples, 51 time units). Its time still closes a window whose marks a
  -- long step passed (an adaptive step, a dt raised since the install).
  local function fresh(s, means, after, need)
    return { sumA = 0, sumR = 0, sumL = 0, sumO = 0, n = 0, sw0 = count(s), t0 = s.t, means = means or {}, after = after, need = need,
      loA = math.huge, hiA = -math.huge, loR = math.huge, hiR = -math.huge }
  end
  local obj = { name = name, period = window / SAMPLES } -- (period: the samples' spacing in time)
  local last_t = -math.huge -- the last sample's time (not saved: a restored window's t0 bounds it)
  local function sample(sh)
    -- s.t set back since (s.t = 0, between runs): the windows start again
    -- here, this sample the first, so that none mixes the two times
    if sh.t < math.max(w.t0, last_t) then w, obj.result = fresh(sh, nil, w.after, SAMPLES + 1), nil end
    last_t = sh.t
    local A, R = sh:area(), sh:aspect()
    local fl, fo = sh:fractions()
    w.sumA, w.sumR, w.sumL, w.sumO, w.n = w.sumA + A, w.sumR + R, w.sumL + fl, w.sumO + fo, w.n + 1
    w.loA, w.hiA, w.loR, w.hiR = math.min(w.loA, A), math.max(w.hiA, A), math.min(w.loR, R), math.max(w.hiR, R)
    if not (w.need and w.n >= w.need) and sh.t - w.t0 < window - 1e-9 then return false end -- (a state saved before need: by time alone)
    -- a window begun before `after` (a protocol's last change of p) is no
    -- window of the state after it: the windows start again from here
    if w.t0 < w.after - 1e-9 then w = fresh(sh, nil, w.after, SAMPLES); return false end
    local sw, means = count(sh) - w.sw0, w.means
    means[#means + 1] = { w.sumA / w.n, w.sumR / w.n }
    -- three windows suffice: the oldest is dropped (a long run's list stays short)
    if #means > 3 then table.remove(means, 1) end
    local stop = sw > 0 and #means >= 3
    if stop then
      for k = #means - 2, #means - 1 do
        for m = 1, 2 do
          local x, y = means[k][m], means[#means][m]
          -- (written so that a NaN mean, which compares false, never agrees)
          if not (math.abs(x - y) <= wtol * math.abs(y)) then stop = false end
        end
      end
    end
    if stop then
      local last = means[#means]
      obj.result = { chatter = sw / window, osc_A = (w.hiA - w.loA) / last[1], osc_AR = w.hiR - w.loR,
        A = last[1], AR = last[2], f_lat = w.sumL / w.n, f_long = w.sumO / w.n }
    end
    w = fresh(sh, means, w.after, SAMPLES)
    return stop
  end
  -- obj:install(s [, t0]): t0 is the samples' origin (default s.t); a run
  -- continued from a checkpoint gives the first of the uninterrupted run's
  -- marks not yet reached (paper.first_mark), so the samples fall on its steps
  function obj.install(self, s, t0)
    util.colon("stationary:install", self, obj)
    util.check("stationary:install", "the shell", s, "shell")
    util.check("stationary:install", "t0", t0, "finite?")
    -- a sample a step at most: a window shorter than 50 steps would close
    -- at every step, and three steps that barely move would read as rest
    if obj.period < s.dt then
      util.misuse("stationary:install: window=%g is shorter than 50 steps of this shell (dt=%g): give window >= %g", window, s.dt, 50 * s.dt)
    end
    w, obj.result, last_t = fresh(s, nil, -math.huge, SAMPLES + 1), nil, -math.huge -- (a checkpoint's windows come back by :restore, after this)
    self.id = s:on("after_step", sample, { period = obj.period, t0 = t0 or s.t, name = name })
    self.shell = s
    return self.id
  end
  function obj.remove(self)
    util.colon("stationary:remove", self, obj)
    if self.id and self.shell then self.shell:remove(self.id) end
    self.id, self.shell = nil, nil
  end
  -- obj:after(t): no window begun before t counts (paper.run holds the
  -- stop until a protocol's last change of p, as it holds the steady state)
  function obj.after(self, t)
    util.colon("stationary:after", self, obj)
    util.check("stationary:after", "t", t, "number")
    -- (+inf or NaN would hold the stop for ever, silently)
    if not (t < math.huge) then util.misuse("stationary:after: t must be a time below +inf (got %s)", tostring(t)) end
    if not w then util.misuse("stationary:after: install it on a shell first") end
    w.after = t
  end
  function obj.state(self)
    util.colon("stationary:state", self, obj)
    -- (window: a state's means are of its own window length; restore refuses another)
    return { w = w, result = obj.result, window = window }
  end
  function obj.restore(self, t)
    util.colon("stationary:restore", self, obj)
    util.check("stationary:restore", "its state", t, "table")
    -- (a file's data is decoded, never run; what it holds is checked here,
    -- not met as an arithmetic error or a NaN mean in the middle of the run:
    -- a NaN sum made every comparison fail, and read as stationary)
    if t.window ~= nil and t.window ~= window then -- (a state before this field: no window to check)
      util.misuse("stationary:restore: its windows are %s time units long, not window=%g", tostring(t.window), window)
    end
    local sw = t.w
    util.check("stationary:restore", "its windows", sw, "table")
    local function field(k, kind) util.check("stationary:restore", "its windows' " .. k, sw[k], kind) end
    for _, k in ipairs { "sumA", "sumR", "sumL", "sumO", "sw0", "t0" } do field(k, "finite") end
    field("n", "integer")
    if sw.need ~= nil then field("need", "count") end -- (a state saved before it was kept has none)
    if sw.n < 0 then util.misuse("stationary:restore: its windows' n is %d (a count of samples, at least 0)", sw.n) end
    -- (the extremes of an empty window are +-inf; never NaN)
    for _, k in ipairs { "after", "loA", "hiA", "loR", "hiR" } do
      field(k, "number")
      if sw[k] ~= sw[k] then util.misuse("stationary:restore: its windows' %s is NaN", k) end
    end
    if sw.after == math.huge then util.misuse("stationary:restore: its windows' after is +inf (the stop held for ever)") end
    -- (a state landed on tmax by an adaptive method: its last step's
    -- callbacks, a window's first sample among them, saw that step's end)
    local now = self.shell and (self.shell.landing_step_end or self.shell.t)
    if self.shell and sw.t0 > now then
      util.misuse("stationary:restore: its window begins at t=%.17g, after the shell's t=%.17g: it is another run's", sw.t0, now)
    end
    util.check("stationary:restore", "its windows' means", sw.means, "list")
    if #sw.means > 3 then util.misuse("stationary:restore: its windows' means hold %d windows (at most 3)", #sw.means) end
    for i, m in ipairs(sw.means) do
      util.check("stationary:restore", ("its windows' means[%d]"):format(i), m, "table")
      util.check("stationary:restore", ("its windows' means[%d][1]"):format(i), m[1], "finite")
      util.check("stationary:restore", ("its windows' means[%d][2]"):format(i), m[2], "finite")
    end
    local r = t.result
    util.check("stationary:restore", "its result", r, "table?")
    -- (a result is what paper.run's result line prints: every field a number)
    for _, k in ipairs(r and RESULT_FIELDS or {}) do util.check("stationary:restore", "its result's " .. k, r[k], "finite") end
    w, obj.result = sw, r
  end
  return obj
end

return S
