-- The paper's protocol: the network is swollen at p0 = 0.1 from its ground
-- state for t = 0..t_on (500), then at t_on the rule is switched on and the
-- pressure stepped to p; the run goes on to the absorbing steady state.
local output = require "activeshell.output"
local progress = require "activeshell.progress"
local util = require "activeshell.util"
local P = {}
local integrators = {}
for i, m in ipairs(require("activeshell.core").integrators) do integrators[i] = m.name end
P.integrators = integrators -- the accepted values of integrator=

-- Standard arguments of the bundled model scripts.
P.arg_spec = {
  p = { 0.05, "pressure after activation" },
  dt = { 1e-3, "time step" },
  tmax = { 5000.0, "time limit (the run stops earlier at the steady state)" },
  out = { "", "CSV file for the time series (t, p, A, V, AR, f_lat, f_long, asym)" },
  every = { 0.5, "CSV sampling period (time units)" },
  record_prep = { false, "with out=: also record the preparation (t = 0..t_on; not when prep= loads it)" },
  p0 = { 0.1, "preparation pressure" },
  t_on = { 500.0, "time at which the rule and the pressure step are switched on" },
  chi_c = { 0.05, "critical curvature" },
  vtol = { 1e-6, "steady state: shape speed (largest vertex speed, rigid motion removed) below this" },
  settle = { 5.0, "steady state: no spring switched for this long" },
  integrator = { "exp", "exp (paper), verlet, euler, gjf, rk4, bs32, dopri5", choices = integrators },
  prep = { "", "file caching the prepared state: computed once, then loaded" },
  angle = { "exact", "turn angle in the curvature: exact (the paper's equation) or chord (sqrt(2(1 - cos)))",
    choices = { "exact", "chord" } },
  exact_angle = { "", "alias of angle: true is angle=exact, false angle=chord" },
  fix_drift = { false, "remove the mean force each step (a momentum-free shell; not the paper's dynamics)" },
  locate = { false, "locate each spring switch inside its step (event location) instead of at step ends" },
  checkpoint = { "", "file for the run's state (with the rule's): saved when the run stops, also on a signal" },
  checkpoint_every = { 0, "with checkpoint=: also save every this many steps (0: only at the end)" },
  resume = { "", "continue the run a checkpoint= file holds (with its rule's state), bitwise: no preparation" },
  symmetry = { "none", "axial: step one meridian and the poles (C_nphi-symmetric states, about 1/nphi of the cost); none: the whole network",
    choices = { "none", "axial" } },
  stability = { false, "linear stability of the end state (K frozen): max_rate=, mode=, marginal= on the result line" },
  window = { 0.0, "chattering: stop as status=stationary once springs still switch but the means of A and D/2R over three windows of this length agree to wtol (0: never; the paper's absorbing state only)" },
  wtol = { 1e-4, "with window=: relative change of the window means accepted as stationary" },
}

-- P.spec([extra]) -> a copy of P.arg_spec with the entries of extra added
-- (or replaced); the standard spec itself is never changed.
function P.spec(extra)
  util.check("paper.spec", "the extra parameters", extra, "table?")
  local spec = {}
  for k, v in pairs(P.arg_spec) do -- each entry copied whole (default, help, choices)
    local e = {}
    for f, x in pairs(v) do e[f] = x end
    spec[k] = e
  end
  for k, v in pairs(extra or {}) do -- the script's own: --help lists them first
    local e = { own = true }
    if type(v) == "table" then for f, x in pairs(v) do e[f] = x end else e = v end
    spec[k] = e
  end
  return spec
end

-- P.args([extra [, list]]) -> the parsed arguments of a model script: the
-- standard ones and extra's ({default, help} each), from list (default:
-- the script's arguments).
function P.args(extra, list)
  return require("activeshell.args")(P.spec(extra), list)
end

-- The verbosity: a field of the arguments (a.verbosity), else the
-- program's -q/-v (the global ACTIVESHELL_VERBOSITY main sets), else 1.
function P.verbosity(a)
  util.check("paper.verbosity", "the arguments", a, "table?")
  return (a and a.verbosity) or rawget(_G, "ACTIVESHELL_VERBOSITY") or 1
end

-- The error a second SIGINT or SIGTERM raises to stop the Lua code: a
-- pcall of the run's own (a row, a sync, a save) passes it on, never
-- taking it for that call's failure (a second SIGINT during a periodic
-- save ended the run "stopped" by the checkpoint, its result line printed)
local passed_on = util.passed_on

-- The t0 of a row hook (period, from origin: the time the uninterrupted
-- run installed it) put on a resumed shell: its marks not yet recorded.
-- A mark fires at the first step that reaches it, so one at the state's
-- own time was recorded, unless that state is origin itself, the hook's
-- install, whose mark fires at the next step (a resume= from the
-- switch's checkpoint lacked the row at t_on + dt).
local function resumed_t0(s, period, origin)
  if s.t < origin + 0.5 * s.dt then return origin end
  return P.first_mark(s, period, origin)
end

-- Prepares the swollen state: ground state, pressure p0, run to t_on. With
-- o.prep a file name, the state is computed once, saved there, and loaded
-- by every later run that asks for the same preparation (a sweep's points).
-- With o.rec (a CSV recorder) and o.record_prep, the preparation is
-- recorded too, every o.every time units.
-- paper.prepare's options: name -> kind (util.check)
P.prepare_options = { dt = "positive", p0 = "finite", t_on = "finite", integrator = "string", symmetry = "string",
  prep = "string", ntheta = "integer", nphi = "integer", record_prep = "boolean", every = "positive", rec = "table" }
-- (paper.run passes its whole argument table: the options it does not
-- name are the run's, not typos)
-- (from: a shell whose preparation a signal stopped, loaded by resume=;
-- it goes on from there to t_on)
local function prepare(o, strict, from)
  util.check("paper.prepare", "its options", o, "table")
  util.check("paper.prepare", "dt", o.dt, "positive")
  if strict then util.strict_options("paper.prepare", o, P.prepare_options)
  else util.options("paper.prepare", o, P.prepare_options) end
  local core = require "activeshell.core"
  local p0, t_on = o.p0 or 0.1, o.t_on or 500
  -- each number exactly (util.exact_number): a dt 3e-16 from 0.01 is
  -- another preparation (its file's recipe said 0.01, and a run at
  -- dt=0.01 loaded it)
  local exact = util.exact_number
  local recipe = ("prepared dt=%s p0=%s t_on=%s integrator=%s"):format(exact(o.dt), exact(p0), exact(t_on),
    o.integrator or "exp")
  -- the symmetric path's preparation agrees with the network's to rounding, not bitwise
  if o.symmetry == "axial" then recipe = recipe .. " symmetry=axial" end
  local cache = o.prep and o.prep ~= "" and o.prep or nil
  local gdef = { dt = o.dt, integrator = o.integrator, ntheta = o.ntheta, nphi = o.nphi }
  -- the core's refusal of a bad network or integrator: one line, without
  -- the position of the line here (the library's, not the script's)
  local function globe()
    local made, s = util.passed_on(pcall(core.globe, gdef))
    if not made then util.misuse("paper.prepare: %s", (tostring(s):gsub("^[^\n]-paper%.lua:%d+: ", ""))) end
    return s
  end
  if o.symmetry ~= nil and o.symmetry ~= "none" and o.symmetry ~= "axial" then
    util.misuse("paper.prepare: symmetry must be \"none\" or \"axial\" (got %s)", util.describe(o.symmetry))
  end
  local function symmetric(s) -- a loaded preparation is the network's state: the wedge is taken from it
    if o.symmetry and o.symmetry ~= "none" then s.symmetry = o.symmetry end
    return s
  end
  if cache then -- (not with from: paper.run refuses prep= with resume=)
    util.check_path(cache, "prep=")
    local kind = util.kind(cache)
    if kind == "file" then
      local s, extra = require("activeshell.checkpoint").load_file(cache)
      if extra ~= recipe then
        -- what the file holds, printable: a run's checkpoint holds its rules' state (binary), not a recipe
        local held = extra:match("^[%w_=.,:+%- ]*$") and #extra <= 200 and extra ~= "" and extra
          or ("%d bytes of a run's own state, not a preparation's recipe: a checkpoint= file?"):format(#extra)
        util.usage(("prep=%s holds another preparation (%s), not %s"):format(cache, held, recipe), { path = cache })
      end
      -- the recipe names the numbers of the run; the network is that of the
      -- shell the preparation would build
      local ref = globe()
      for _, k in ipairs { "ntheta", "nphi", "nv", "ns", "R" } do
        if s[k] ~= ref[k] then
          util.usage(("prep=%s holds a state of another network (%s=%s, not %s)"):format(cache, k, tostring(s[k]),
            tostring(ref[k])), { path = cache })
        end
      end
      -- a file written before the recipe's numbers were exact: its state
      -- still says the dt and pressure it was made with
      -- (an adaptive method's dt is its last step, not the one asked for)
      local adaptive = o.integrator == "bs32" or o.integrator == "dopri5"
      for _, q in ipairs { { "dt", adaptive and o.dt or s.dt, o.dt }, { "p0", s.pressure, p0 } } do
        if q[2] ~= q[3] then
          util.usage(("prep=%s was made with %s=%.17g, not %.17g"):format(cache, q[1], q[2], q[3]), { path = cache })
        end
      end
      return symmetric(s), "tmax", { steps = 0, loaded = true }
    elseif kind ~= nil then
      util.check_input(cache, "prep=") -- a folder, a FIFO, a device: refused, never opened
    end
    util.check_output(cache, "prep=") -- before the preparation, not after it
  end
  local s = from or symmetric(globe())
  if not from then s.pressure = p0 end
  local rec_id
  if o.rec and o.record_prep then
    o.rec:row(s:observe())
    -- (a preparation resumed: rows on its marks, k every)
    rec_id = s:on("after_step", function(sh) o.rec:row(sh:observe()) end,
      { period = o.every or 0.5, t0 = from and resumed_t0(s, o.every or 0.5, 0) or s.t, name = "csv" })
  end
  local reason, st
  do
    local bar <close> = progress.install(s, { tmax = t_on, label = "preparing" })
    reason, st = s:run { tmax = t_on, steady = false }
  end
  if rec_id then s:remove(rec_id) end
  if cache and reason == "tmax" then s:save(cache, recipe) end
  return s, reason, st
end
function P.prepare(o) return prepare(o, true) end

-- a run that ends before the switch, or a step longer than a phase,
-- would report the prepared state (0 steps, status=tmax) as the model's
local function check_phases(a)
  local bad = util.usage
  if a.tmax <= a.t_on and a.t_on > 0 then
    bad(("tmax=%g ends %s the rule is switched on at t_on=%g"):format(a.tmax, a.tmax < a.t_on and "before" or "when",
      a.t_on))
  end
  if a.t_on > 0 and a.dt > a.t_on then
    bad(("dt=%g is longer than the preparation (t_on=%g): no step would be taken"):format(a.dt, a.t_on))
  end
  if a.tmax > a.t_on and a.dt > a.tmax - a.t_on then
    bad(a.t_on > 0 and ("dt=%g is longer than the run after the switch (tmax - t_on = %g)"):format(a.dt, a.tmax - a.t_on)
      or ("dt=%g is longer than the run (tmax=%g)"):format(a.dt, a.tmax))
  end
end

function P.check(a)
  util.check("paper.check", "the arguments", a, "table")
  local bad = util.usage
  -- a table made by hand takes the defaults of what it lacks; each
  -- standard argument is of its default's type
  for k, d in pairs(P.arg_spec) do
    local v = a[k]
    if v == nil then a[k] = d[1]
    elseif type(v) ~= type(d[1]) then
      bad(("%sargument %s: a %s is expected (got %s)"):format(util.where(), k, type(d[1]), util.describe(v)))
    elseif v ~= v or ((v == math.huge or v == -math.huge) and k ~= "tmax") then
      bad(("%sargument %s: a finite number is expected (got %s)"):format(util.where(), k, util.describe(v)))
    end
  end
  if a.settle < 0 then bad(("settle must be >= 0 (got %g)"):format(a.settle)) end
  if a.window < 0 then bad(("window must be >= 0 (got %g; 0: no stationary stop)"):format(a.window)) end
  if a.t_on < 0 then bad(("t_on must be >= 0 (got %g)"):format(a.t_on)) end
  local ea = a.exact_angle or ""
  local given = util.args_given[a] or {}
  local says = (ea == "true" or ea == "1" or ea == "yes") and "exact"
    or (ea == "false" or ea == "0" or ea == "no") and "chord" or nil
  if says and a.angle ~= says and (a.angle == "chord" or given.angle) then
    bad(("exact_angle=%s and angle=%s say two things: give one"):format(ea, a.angle))
  end
  if says then a.angle = says
  elseif ea ~= "" then bad(("argument exact_angle=%s: true or false is expected"):format(ea)) end
  if a.angle ~= nil and a.angle ~= "exact" and a.angle ~= "chord" then bad(("argument angle=%s: one of exact, chord is expected"):format(a.angle)) end
  if a.integrator ~= nil then
    local known = false
    for _, m in ipairs(integrators) do known = known or m == a.integrator end
    if not known then
      bad(("argument integrator=%s: one of %s is expected"):format(a.integrator, table.concat(integrators, ", ")))
    end
  end
  -- as the core checks them (a denormal step or tolerance is refused
  -- there, after the preparation): a positive, finite, normal number
  local function positive(k)
    local v = a[k]
    if not (v >= 2.2250738585072014e-308 and v < math.huge) then
      bad(("%s must be a positive finite number (got %s)"):format(k, ("%g"):format(v)))
    end
  end
  positive("dt")
  if not (a.tmax > 0) then bad(("tmax must be > 0 (got %g)"):format(a.tmax)) end
  -- (a resumed run's t_on and dt are its file's: checked once they are known)
  if (a.resume or "") == "" then check_phases(a) end
  positive("every")
  positive("vtol")
  positive("wtol")
  if a.window > 0 then
    positive("window")
    -- its 50 samples a window on steps of their own: a shorter window
    -- closes at every step, and three steps that barely move read as rest
    if a.window < 50 * a.dt then
      bad(("window=%g is shorter than 50 steps (dt=%g): its 50 samples a window would share steps; give window >= %g"):format(
        a.window, a.dt, 50 * a.dt))
    end
  end
  if a.p < 0 then bad(("p must be >= 0 (got %g)"):format(a.p)) end
  if a.p0 < 0 then bad(("p0 must be >= 0 (got %g)"):format(a.p0)) end
  -- the critical curvature: a curvature is never negative, so a rule of
  -- chi_c < 0 would never switch a spring, and the run would say nothing
  if a.chi_c < 0 then
    bad(("chi_c must be >= 0 (got %g): a curvature is never negative, so no spring would switch"):format(a.chi_c))
  end
  if a.symmetry ~= nil and a.symmetry ~= "none" and a.symmetry ~= "axial" then
    bad(("argument symmetry=%s: one of none, axial is expected"):format(a.symmetry))
  end
  if a.symmetry == "axial" then -- the wedge steps with a fixed-step method, at step ends (src/numerics/symmetry.c)
    if a.integrator == "bs32" or a.integrator == "dopri5" then
      bad(("symmetry=axial steps with a fixed-step method; integrator=%s chooses its own steps"):format(a.integrator))
    end
    if a.locate then bad("symmetry=axial does not locate switches inside a step; leave locate=false") end
  end
end

-- The arguments that say how a run stops or what it writes, not which run
-- it is: a resumed run may be given others (a later tmax, a new out=).
-- Every other argument (a script's own too: examples/delayed.lua's tau, a
-- rule's chi_c) is saved with the checkpoint and checked on resume=.
local NOT_THE_RUN = { tmax = true, vtol = true, settle = true, out = true, every = true, record_prep = true,
  checkpoint = true, checkpoint_every = true, resume = true, prep = true, stability = true, exact_angle = true,
  verbosity = true, rec = true }
-- the standard arguments paper.run itself uses after the file is loaded:
-- taken from the file when not given (the others were read by the script
-- before paper.run, to build its rule: another value is refused)
local TAKEN = { p = true, dt = true, integrator = true, angle = true, fix_drift = true, symmetry = true,
  locate = true, p0 = true, t_on = true }

-- the run's arguments, as the checkpoint keeps them
local function run_args(a)
  local saved = {}
  for k, v in pairs(a) do
    local ty = type(v)
    if type(k) == "string" and not NOT_THE_RUN[k] and (ty == "number" or ty == "string" or ty == "boolean") then
      saved[k] = v
    end
  end
  return saved
end

local function same(x, y) return x == y or (x ~= x and y ~= y) end

-- A run resumed from its checkpoint (resume=): the file's model, p and
-- dynamics are the run's. An argument given that says otherwise is
-- refused (it would be another run, not this one continued); the ones not
-- given are taken from the file, so the result line is the run's.
local function resumed_args(s, saved, name, a, args)
  local given = util.args_given[a] or {}
  if given.exact_angle then given = setmetatable({ angle = true }, { __index = given }) end
  local function show(v) return util.printable(type(v) == "number" and util.exact_number(v) or tostring(v)) end
  local function refuse(what, file, asked, hint)
    util.usage(("resume=%s: the run it holds has %s=%s, not %s%s"):format(util.printable(a.resume), what,
      show(file), show(asked), hint or ""))
  end
  if type(saved) ~= "table" or type(saved.model) ~= "string" or type(saved.p) ~= "number" then
    util.usage(("resume=%s: no run of a model script in it (a checkpoint= file of one resumes)"):format(
      util.printable(a.resume)))
  end
  if saved.model ~= name then refuse("model", saved.model, name) end
  local preparing = saved.preparing == true -- stopped before t_on: no angle, fix_drift or t_on set yet
  if not preparing and type(saved.t_on) ~= "number" then
    util.usage(("resume=%s: the run it holds has no activation time"):format(util.printable(a.resume)))
  end
  if given.p and a.p ~= saved.p then refuse("p", saved.p, a.p) end
  a.p = saved.p
  local adaptive = s.integrator == "bs32" or s.integrator == "dopri5"
  for _, k in ipairs(preparing and { "integrator", "symmetry", "dt" }
    or { "integrator", "angle", "fix_drift", "symmetry", "dt" }) do
    local have = s[k]
    if not (k == "dt" and adaptive) and given[k] and a[k] ~= have then refuse(k, have, a[k]) end
    if not (k == "dt" and adaptive) then a[k] = have end
  end
  -- the run's other arguments (a checkpoint= file keeps them all): the
  -- ones paper.run uses from here on are taken from the file when not
  -- given; the ones the script has used already (its rule's) must be the
  -- file's, given or not
  if type(args) == "table" then
    local keys = {}
    for k in pairs(args) do if type(k) == "string" then keys[#keys + 1] = k end end
    table.sort(keys)
    for _, k in ipairs(keys) do
      local v, mine = args[k], a[k]
      if mine ~= nil and not NOT_THE_RUN[k] and not same(mine, v) then
        if TAKEN[k] and not given[k] then a[k] = v
        else
          refuse(k, v, mine, (TAKEN[k] or given[k]) and "" or (" (the default; give %s=%s)"):format(k, show(v)))
        end
      end
    end
  end
  -- the phases with the file's t_on and dt; a tmax a step or more before
  -- the file's time would report its state as a run that ended earlier
  -- (a fixed-step run ends at the first t >= tmax)
  check_phases(a)
  if not preparing and a.tmax <= s.t - s.dt * (1 - 1e-6) then
    util.usage(("resume=%s: tmax=%g is before the time the file holds (t=%.17g)"):format(util.printable(a.resume),
      a.tmax, s.t))
  end
end

-- P.first_mark(s, period [, origin]) -> the first time origin + k period
-- (k an integer, origin 0 by default) that s has not reached, as the core
-- counts a time reached (as_time_reached: within the rounding of t): the
-- t0 of a period trigger that fires on the same marks however late it is
-- installed. A period counts from the time its hook is installed, so a
-- hook installed again on a resumed run fired on other steps than the
-- run's (examples/delayed.lua split at t = 565.03). An adaptive state
-- landed on tmax counts from the end of the step it landed by
-- (s.landing_step_end): its next run goes on from there, and that step's
-- callbacks fired on the marks up to it (a resume= wrote the row of a mark
-- between tmax and that end a second time, off the run's marks).
function P.first_mark(s, period, origin)
  util.check("paper.first_mark", "the shell", s, "shell")
  util.check("paper.first_mark", "the period", period, "positive")
  util.check("paper.first_mark", "the origin", origin, "finite?")
  origin = origin or 0
  local now = s.landing_step_end or s.t
  local k = math.max(0, math.floor((now - origin) / period))
  -- a period below the resolution of t there (1e-300 at t = 1: k + 1
  -- periods made the same double, and the loop never ended) or marks
  -- past the largest double (origin = -1e308: inf) have no first mark
  local function none()
    util.misuse("paper.first_mark: no mark of period %s from origin %s after t = %.17g (the period is below the resolution of t there, or the mark is not a finite number)", tostring(period), tostring(origin), now)
  end
  while s:time_reached(origin + k * period, now) do
    if origin + (k + 1) * period == origin + k * period then none() end
    k = k + 1
  end
  local mark = origin + k * period
  if mark ~= mark or mark == math.huge or mark == -math.huge then none() end
  return mark
end

-- The run table setup fills, with checkpoint= given: a field the file
-- cannot hold (a function, a userdata, a thread, a table that contains
-- itself or is nested past the file's limit, a key that is no string,
-- number or boolean) was found only by the save after it, at the run's end
-- or a signal hours on, and that checkpoint lost. Each new field is
-- refused as it is put in run (one line, exit 2, at the script's line),
-- and so is each new field of a table inside run (one put there, or one
-- the run table held when setup returned: each is guarded too, unless it
-- has a metatable of its own), by setup or by a callback; the whole table
-- is checked once setup returns (a field given a new value, one put there
-- by rawset), before the first step. Left to the next save, which names
-- it (paper.run's explain): an existing field given a value the file
-- cannot hold by a callback, and what rawset or a table with a metatable
-- of its own holds. (setup needs the prepared shell: no earlier than
-- that.) The fields stay in run itself, and in its tables, so next, #,
-- rawget and rawset work as on a plain table (an empty proxy made
-- next(run) nil, and a rawset field was never saved).
local RUN_DEPTH = 2 -- the run table's depth in the file: state.objects.run
local guard_table -- (below)
local function guarded_set(where, depth, inside)
  local ckpt = require "activeshell.checkpoint"
  return function(t, k, v) -- (a key not yet in t)
    local kt = type(k)
    if k ~= k or (kt ~= "string" and kt ~= "number" and kt ~= "boolean") then
      util.misuse("the run table: checkpoint= cannot save a key %s%s (strings, numbers and booleans it can)",
        k ~= k and "NaN" or util.describe(k), where == "run" and "" or " in " .. where)
    end
    local here = where .. "." .. tostring(k)
    local why = v ~= nil and ckpt.unsaveable(v, here, depth + 1, inside) -- (nil: none)
    if why then util.misuse("the run table: %s (checkpoint= keeps it for resume=)", why) end
    if type(v) == "table" then guard_table(v, here, depth + 1, inside) end
    rawset(t, k, v)
  end
end
-- t, a table at where (depth in the file) inside the tables of inside (a
-- set: t holding one of them is a cycle), and the tables in it: their new
-- fields checked as run's (a table with a metatable of its own is left
-- alone, and so is one guarded already, from the first place it was met)
guard_table = function(t, where, depth, inside)
  if getmetatable(t) ~= nil then return end
  local within = { [t] = true }
  for u in pairs(inside) do within[u] = true end
  setmetatable(t, { __newindex = guarded_set(where, depth, within) })
  for k, v in next, t do
    if type(v) == "table" and not within[v] then guard_table(v, where .. "." .. tostring(k), depth + 1, within) end
  end
end
local function guarded_run(store)
  return setmetatable(store, { __newindex = guarded_set("run", RUN_DEPTH, { [store] = true }) })
end
-- the tables run holds when setup has returned (a resumed run's from the
-- file, setup's by rawset), guarded as those put there by assignment
local function guard_fields(store)
  for k, v in next, store do
    if type(v) == "table" and v ~= store then guard_table(v, "run." .. tostring(k), RUN_DEPTH + 1, { [store] = true }) end
  end
end

-- The callbacks of s but watches (the core checks those on a load) and
-- paper.run's own hooks (their ids in own: its CSV, saves and progress
-- line; by name, a user's hook called "csv" went unchecked), as "type
-- name" sorted: what a resumed run's setup must install again.
local function callbacks_of(s, own)
  local list = {}
  for _, c in ipairs(s:stats().callbacks) do
    if c.type ~= "watch" and not own[c.id] then list[#list + 1] = ("%s '%s'"):format(c.type, c.name) end
  end
  table.sort(list)
  return list
end

-- resume='s file loaded with the rule; the watches' states are applied
-- once setup has installed its own too (a watch of setup's made the load
-- refuse every such file: 2 saved, 1 installed). Returns the shell and the
-- file's saved states, or, for a preparation a signal stopped, nil, nil and
-- its shell: it goes on to t_on, then the run starts as one that never
-- stopped. A file that is not this run's is refused naming the argument
-- that differs (resumed_args), else with the load's own error.
local function load_resumed(name, rule, a, ckpt)
  local loaded, got, st_or = util.passed_on(pcall(ckpt.load, a.resume, { rule }, { watches = false }))
  local preparing
  if not loaded then
    -- a state saved without a model script's run (s:save, checkpoint.save),
    -- or one of another run (another chi_c or band: its watches differ):
    -- the file read without the rule says which argument differs
    local bare, s2, states2 = util.passed_on(pcall(ckpt.load, a.resume))
    if bare then
      local ps = type(states2.paper) == "table" and states2.paper or {}
      resumed_args(s2, states2.run, name, a, ps.args)
      preparing = type(states2.run) == "table" and states2.run.preparing == true and s2
    end
    if not preparing then error(got, 0) end
  elseif type(st_or.run) == "table" and st_or.run.preparing == true then -- (a rule without watches or state)
    resumed_args(got, st_or.run, name, a, type(st_or.paper) == "table" and st_or.paper.args or nil)
    preparing = ckpt.load(a.resume)
  end
  if preparing then return nil, nil, preparing end
  return got, st_or
end

-- How the file's run ended, where that is the resumed run's end too
-- ({status=, stopped_by=}; false where it had not ended so): steady at
-- these vtol and settle (going on would step to the next check and report
-- another state), stationary (window= and wtol= are the file's: run
-- arguments), or stopped by a callback (it would stop again at its next
-- check).
local function saved_end(paper_state, a)
  if paper_state.status == "steady" and same(paper_state.vtol, a.vtol) and same(paper_state.settle, a.settle) then
    return { status = "steady" }
  elseif paper_state.status == "stationary" then
    return { status = "stationary" }
  elseif paper_state.status == "stopped" and type(paper_state.stopped_by) == "string" then
    return { status = "stopped", stopped_by = paper_state.stopped_by }
  end
  return false
end

-- out= opened before the long run, so an unwritable path fails first.
-- Returns its writer (nil without out=) and what keep_rows (in P.run)
-- joins on a resume: earlier (the first part's rows), earlier_cut (true:
-- they are a killed run's PATH.tmp), keep (the checkpoint's record of the
-- .tmp's bytes, checked: they stay in place).
local function open_series(a, ckpt)
  local rec
  -- a resumed run's first part's series: the PATH.tmp a killed run left
  -- (newer than out=, which its writer would have renamed it to; a live
  -- one's is refused by the open), else out= itself; read before the open
  -- below writes over the .tmp
  -- A killed run's .tmp is checked against what its checkpoint says
  -- out= held when it was saved (synced first: rec:sync): that many bytes,
  -- their FNV-1a; then the join is exact, those bytes kept where they
  -- are and the rest dropped (the continuation writes it again). A .tmp
  -- of another run, one that lost rows (a machine's crash before they
  -- reached the disk) or one edited is refused, left as it is; so is one
  -- beside the checkpoint of a run that had no out=. A checkpoint older
  -- than the record: the rows before its time, as before.
  local earlier, earlier_cut, keep
  if a.out ~= "" and a.resume ~= "" then
    local tmp = a.out .. ".tmp"
    -- a .tmp whose bytes out= begins with is the part of its copy that a
    -- resume= killed while copying out='s rows left (a cut prefix): out=
    -- holds all of it and more (the .tmp was taken over the whole out=,
    -- its rows lost, or refused by the record)
    local has_tmp = util.is_file(tmp)
    local whole = util.is_file(a.out) and util.read_file(a.out, "output") or nil
    local part = has_tmp and whole and util.read_file(tmp, "output") or nil
    if part and #part <= #whole and whole:sub(1, #part) == part then has_tmp = false end
    -- what the checkpoint says out= held at its save (rec:sync): false for
    -- a run without out=, nil for a file older than the record
    local mark
    if has_tmp or whole then
      local loaded, _, states = util.passed_on(pcall(ckpt.load, a.resume))
      local paper_state = loaded and type(states) == "table" and type(states.paper) == "table" and states.paper or {}
      local m = paper_state.out
      if m == false then
        mark = false
      elseif type(m) == "table" and math.tointeger(m.bytes) and type(m.fnv) == "string" then
        mark = { bytes = math.tointeger(m.bytes), fnv = m.fnv }
      end
    end
    if has_tmp then
      if mark == false then
        util.usage(("out=%s: '%s' holds rows, but the run resume=%s holds wrote no out=: they are another run's (left as they are); give out= another name, or remove it"):format(
          util.printable(a.out), util.printable(tmp), util.printable(a.resume)), { path = tmp })
      elseif mark then
        keep = mark
      else
        earlier, earlier_cut = part or util.read_file(tmp, "output"), true
      end
    elseif whole then
      -- a published out= (the run stopped, or ended, and closed it) is
      -- checked against the record too: it must begin with the bytes the
      -- save held (the rows after them, the end's among them, are the
      -- run's last; the join is at the state's row, as without a record)
      if mark then
        local why = output.unlike_record(whole, mark)
        if why then
          util.usage(("out=%s is not the rows of the run resume=%s holds up to its state: %s (another run's, or rows changed); it is left as it is: give out= another name, or remove it"):format(
            util.printable(a.out), util.printable(a.resume), why), { path = a.out })
        end
      end
      earlier, earlier_cut = whole, false
    end
  end
  if keep then
    local why
    rec, why = output.csv(a.out, output.series_columns, { keep = keep })
    if not rec then
      util.usage(("out=%s: '%s' is not the rows of the run resume=%s holds up to its state: %s (another run's, or rows lost or changed); it is left as it is: give out= another name, or remove it"):format(
        util.printable(a.out), util.printable(a.out .. ".tmp"), util.printable(a.resume), why), { path = a.out .. ".tmp" })
    end
  elseif a.out ~= "" then
    rec = output.csv(a.out, output.series_columns)
  end
  -- (the killed run's .tmp, written over by that open, is its rows' only
  -- copy: a refused or failed continuation leaves them there again)
  if rec and earlier_cut then rec:leave_on_abort(earlier) end
  return rec, earlier, earlier_cut, keep
end

-- A signal during the preparation: the requested checkpoint still holds
-- where the run stopped (the preparation's state, no rule yet; shell.load
-- reads it), and resume= goes on with the preparation (the run table says
-- so). The rows so far are synced and recorded, as with the run's saves:
-- a second SIGINT after this save stopped the Lua code and rec:abort
-- removed the .tmp, the preparation's rows lost; now they are left there,
-- checked and joined by resume=.
local function save_interrupted_prep(s, name, a, rec)
  local args = run_args(a)
  local mark = false
  if rec then mark = rec:sync() end
  require("activeshell.checkpoint").save(s, a.checkpoint, {
    run = { state = function() return { model = name, p = a.p, preparing = true } end },
    paper = { state = function() return { args = args, status = "interrupted", out = mark } end } })
  io.stderr:write(("activeshell: interrupted during the preparation at t=%g; %s holds that state (no rule; resume= goes on from it)\n"):format(
    s.t, util.printable(a.checkpoint)))
end

-- A hook a callback installed during the run (a protocol at some time) is
-- not in the file, and setup does not install it again: the run goes on
-- without it, silently another run, so a resumed run says which of the
-- file's callbacks (had, callbacks_of's list at the save) are not there
-- now (a missing watch is refused before, by s:restore_watches).
local function warn_missing_callbacks(s, own, had)
  local missing, now = {}, {}
  for _, c in ipairs(callbacks_of(s, own)) do now[c] = (now[c] or 0) + 1 end
  for _, c in ipairs(had) do
    if type(c) == "string" then
      if (now[c] or 0) > 0 then now[c] = now[c] - 1 else missing[#missing + 1] = c end
    end
  end
  if #missing > 0 then
    io.stderr:write(("activeshell: resume=: the run had %s when it was saved, which setup did not install again (one installed during the run is not in the file): the run may not continue bitwise\n")
      :format(util.printable(table.concat(missing, ", "))))
  end
end

-- A run at tmax whose springs still switch (within settle of the end:
-- what kept it from steady) chatters, most likely (model 3 at low
-- pressure): window= is the way to stop such a run, said once. With
-- window=, a run whose three windows never closed (a window as long as
-- the run, a tmax just after t_on) could not have stopped by it: said, as
-- a window=0 run is told of window=. Not with -q.
local function note_still_switching(s, a, reason, stationary)
  local switching = reason == "tmax" and s.t - s.last_switch < a.settle and P.verbosity(a) >= 1
  if switching and a.window == 0 then
    io.stderr:write(("activeshell: note: springs were still switching at tmax (the last at t=%.6g), so the run never became steady; if the rule chatters (springs switching back and forth at chi_c while the shape is at rest), window=50 stops it once A and D/2R are stationary (docs/models.md)\n"):format(s.last_switch))
  end
  local closed = switching and stationary and #stationary:state().w.means
  if closed and closed < 3 then
    io.stderr:write(("activeshell: note: springs were still switching at tmax=%.6g, but only %d window%s of window=%.6g closed, and the stationary stop compares three: give a longer tmax or a shorter window\n"):format(
      a.tmax, closed, closed == 1 and "" or "s", a.window))
  end
end

-- paper.run's own arguments, refused in one line at the script's line
-- (util.misuse): the name, the rule and its install, a and setup.
local function check_run_call(name, rule, a, setup)
  util.check("paper.run", "the model's name", name, "string")
  -- a model's constructor given for the rule (shell.models.model1, not
  -- shell.models.model1{}): said as such
  if type(rule) == "function" then
    for model, f in pairs(require("activeshell.models")) do
      if f == rule then util.misuse("paper.run: the rule must be a table (got the function shell.models.%s: call it, as shell.models.%s{})", model, model) end
    end
  end
  util.check("paper.run", "the rule", rule, "table")
  util.check("paper.run", "the rule's install", rule.install, "function")
  -- rule:install(s) passes the rule first: function rule.install(s) got
  -- the rule as its shell ("attempt to call a nil value (method 'watch')")
  local ins = debug.getinfo(rule.install, "u")
  if ins and ins.nparams == 1 and not ins.isvararg then
    util.misuse("paper.run: the rule's install takes one parameter, but it is called as rule:install(s): write function rule:install(s) or function rule.install(self, s)")
  end
  util.check("paper.run", "the arguments (paper.args)", a, "table")
  util.check("paper.run", "setup", setup, "function?")
end

-- Runs one model end to end and prints the result line. `rule` is a rule
-- object (activeshell.models: anything with :install(s)); `setup(s, run)`,
-- if given, runs after the rule is installed (protocols, extra hooks), with
-- run = {resumed=, t_on=, model=, p=}, a table whose other fields setup may
-- fill and a checkpoint= file keeps (resume=: setup runs again on the
-- loaded state, with the run table saved).
-- Returns the shell and the result fields.
function P.run(name, rule, a, setup)
  check_run_call(name, rule, a, setup)
  P.check(a)
  local wall0 = require("activeshell.core").now()
  -- every output is checked before any work: two names for one file, a
  -- missing or read-only folder, a FIFO or a folder where a file should be
  util.distinct { { "out=", a.out }, { "checkpoint=", a.checkpoint }, { "prep=", a.prep } }
  if (a.checkpoint_every or 0) < 0 then util.usage("checkpoint_every must be >= 0") end
  if (a.checkpoint_every or 0) > 0 and a.checkpoint == "" then
    util.usage(("checkpoint_every=%g saves to checkpoint=, which is not given"):format(a.checkpoint_every))
  end
  if a.checkpoint ~= "" then util.check_output(a.checkpoint, "checkpoint=") end
  -- the run saves its checkpoint many times: a second program given the
  -- same checkpoint= is refused now, not left to overwrite this one's saves
  local ckpt_held <close> = a.checkpoint ~= "" and util.hold(a.checkpoint, "checkpoint=") or nil
  local ckpt = require "activeshell.checkpoint"
  -- resume= may be the checkpoint= it goes on saving, not out= or prep=
  if a.resume ~= "" then
    -- resume= goes on from its file's state (the preparation done, or the
    -- rest of it from there): a prep= beside it was neither loaded nor
    -- written, silently
    if a.prep ~= "" then
      util.usage(("prep=%s and resume=%s: resume= goes on from the state its file holds, so prep= would not be used; give one"):format(
        util.printable(a.prep), util.printable(a.resume)))
    end
    util.distinct { { "out=", a.out }, { "resume=", a.resume } }
    util.check_input(a.resume, "resume=")
  end
  local rec, earlier, earlier_cut, keep = open_series(a, ckpt)
  a.rec = rec
  local s, reason, st
  local resumed = a.resume ~= ""
  local run = {} -- what setup keeps across a resume (saved with the checkpoint)
  local file_ended = false -- how a resumed file's run ended, if steady, stationary or stopped (saved_end)
  local had_callbacks -- a resumed run's: the callbacks its file's run had
  local steady_due -- a resumed run's: its file was saved on a step the run tested for the steady state
  local saved_protocols -- a resumed run's: the states of its staircases (protocol.states)
  local protocol = require "activeshell.protocol"
  local own = {} -- the ids of paper.run's own hooks (callbacks_of)
  local save_failed -- a checkpoint save's error (periodic or the last), raised after the result line
  local file_states -- a resumed run's: the states its file's objects saved
  local stationary -- window=: the stop of a chattering run (stop.stationary)
  -- whether the run these stats are of was stopped by it (not by a hook of
  -- the same name: it stopped only if it holds a result)
  local function by_stationary(stats)
    return stationary and stationary.result and stats and stats.stopped_by == stationary.name
  end
  -- out= of the same name as the first part's: its rows up to the state
  -- resume= starts from are kept (they were replaced by the continuation's);
  -- a file of this series without that state's row is another run's (a
  -- killed run's PATH.tmp: its rows before that time, flushed with each save)
  local function keep_rows(from, preparing)
    if not rec or keep then return end -- (keep: the .tmp's rows, checked, are there)
    local got = rec:resume(earlier, from:observe(), earlier_cut)
    -- a preparation a signal stopped without record_prep wrote no row (its
    -- file is the header alone): nothing to join, the rows start at t_on
    -- (it was refused, as another run's)
    local after_header = got == false and earlier:match("^[^\n]*\n[^\n]*\n()")
    if after_header and after_header > #earlier and preparing and not a.record_prep then
      return
    end
    if got == false then
      util.usage(("out=%s holds this series but no row at the state resume=%s starts from (t=%.17g): another run's rows would be joined to this one's; give out= a new name or remove the file"):format(
        util.printable(a.out), util.printable(a.resume), from.t))
    end
  end
  if resumed then
    local got, states, preparing = load_resumed(name, rule, a, ckpt)
    if preparing then
      resumed = false
      keep_rows(preparing, true)
      s, reason, st = prepare(a, false, preparing)
    else
      s = got
      file_states = states
      local paper_state = type(states.paper) == "table" and states.paper or {}
      had_callbacks = type(paper_state.callbacks) == "table" and paper_state.callbacks or nil
      steady_due = paper_state.steady_due == true
      saved_protocols = states.protocols
      resumed_args(s, states.run, name, a, paper_state.args)
      keep_rows(s) -- (once the file is known to be this run's)
      file_ended = saved_end(paper_state, a)
      if type(rule.state) ~= "function" then -- its memory besides K and the watches' sides is not in the file
        io.stderr:write(("activeshell: resume=: the rule '%s' has no state(): what it keeps besides K starts afresh, so the run may not continue bitwise\n")
          :format(util.printable(tostring(rule.name or name))))
      end
      reason, st, run = "tmax", {}, states.run
    end
  else
    s, reason, st = prepare(a, false)
  end
  a.rec = nil
  local verbose = P.verbosity(a) >= 2
  if verbose then
    io.stderr:write(("prepared: t=%g A=%.6g D/2R=%.6g max speed %.2g (%s)\n"):format(s.t, s:area(), s:aspect(),
      s:max_speed(), resumed and "resumed from " .. a.resume or st.loaded and "loaded from " .. a.prep or reason))
  end
  if reason == "interrupted" and a.checkpoint ~= "" then save_interrupted_prep(s, name, a, rec) end
  local switched = reason == "tmax" -- the run after the switch began (its t_on row written)
  if reason == "tmax" then -- prepared: switch the rule on, step the pressure
    if not resumed then -- (a resumed run's pressure, dynamics and rule are its file's)
      s.pressure = a.p
      s.angle = a.angle
      s.fix_drift = a.fix_drift
      rule:install(s)
    end
    if a.locate then s:numerics { locate = true } end
    -- setup runs again on a resumed run: run.t_on is the activation time
    -- (s.t is where the file stopped), run.resumed says to leave the file's
    -- pressure alone, and the fields setup puts in run come back
    local store = run
    if a.checkpoint ~= "" then run = guarded_run(store) end
    run.model, run.p, run.t_on, run.resumed = name, a.p, run.t_on or s.t, resumed
    if setup then setup(s, run) end
    -- a staircase's levels= (known once setup has installed it) is no other
    -- output of the run: refused before the run, where it clobbered out= or
    -- the checkpoint at its first level's end
    local outputs = require("activeshell.protocol").outputs(s)
    if #outputs > 0 then
      -- (resume= may be the checkpoint= it goes on saving)
      local all = { { "out=", a.out }, { "checkpoint=", a.checkpoint }, { "prep=", a.prep },
        { "resume=", a.resume ~= a.checkpoint and a.resume or "" } }
      for _, e in ipairs(outputs) do all[#all + 1] = e end
      util.distinct(all)
    end
    if resumed then
      -- a staircase's level and rows (setup installed it again at its first level)
      local ok, why = protocol.restore(s, saved_protocols)
      if not ok then util.usage(("resume=%s: %s (after setup)"):format(util.printable(a.resume), why), { path = a.resume }) end
      local n, msg = s:restore_watches()
      if not n then util.error(("resume=%s: %s (after setup)"):format(util.printable(a.resume), msg), { path = a.resume }) end
    end
    if had_callbacks then warn_missing_callbacks(s, own, had_callbacks) end
    local why = a.checkpoint ~= "" and ckpt.unsaveable(store, "run", RUN_DEPTH)
    if why then util.usage(("paper.run: setup's run table: %s (checkpoint= keeps it for resume=)"):format(why)) end
    if a.checkpoint ~= "" then guard_fields(store) end
    -- a save that failed on the run table: what a callback did to it that
    -- the guard cannot see, named as the run table's field
    local function explain(err)
      local bad = ckpt.unsaveable(store, "run", RUN_DEPTH)
      if not bad then return err end
      local _, named = pcall(util.error, ("checkpoint: the run table: %s (a callback gave an existing field that value, or put it there by rawset or in a table with a metatable of its own, after setup: found by this save; checkpoint= keeps the run table for resume=)"):format(bad))
      return named
    end
    local failed -- a failed write stops the run; it is reported after it, in one line
    if rec then
      rec:row(s:observe())
      own[s:on("after_step", function(sh)
        local ok, err = passed_on(pcall(rec.row, rec, sh:observe()))
        if not ok then failed = err; return true end
      end, { period = a.every, t0 = resumed and resumed_t0(s, a.every, run.t_on) or s.t, name = "csv" })] = true -- (a resumed run's rows at the run's marks)
    end
    -- what resume= needs besides the rule: the run's model and its p, its
    -- arguments, and (in the last save) how it ended
    local args, ended, ended_by = run_args(a), nil, nil
    -- what out= holds at each save, its rows synced first (rec:sync): a
    -- resume= from this file checks a killed run's .tmp against it (false:
    -- no out=, so a .tmp there is another run's)
    local out_mark = false
    local function sync_rows() if rec then out_mark = rec:sync() end end
    -- window=: a chattering run stopped once its shape is stationary; its
    -- windows are saved with the checkpoint, so resume= goes on with them
    if a.window > 0 then
      stationary = require("activeshell.stop").stationary { window = a.window, wtol = a.wtol }
      own[stationary:install(s, resumed and resumed_t0(s, stationary.period, run.t_on) or nil)] = true
      -- (a file before window= holds none: its windows start at the resume)
      local saved = file_states and file_states.stationary
      if saved ~= nil then
        local ok, err = util.passed_on(pcall(stationary.restore, stationary, saved))
        if not ok then
          util.error(("resume=%s: the state of its stationary stop: %s"):format(util.printable(a.resume), util.reason(err)), { path = a.resume })
        end
      end
      if file_ended and file_ended.status == "stationary" and not stationary.result then
        util.error(("resume=%s: its run ended stationary, but the file holds no result of its stationary stop (a damaged file)"):format(
          util.printable(a.resume)), { path = a.resume })
      end
    end
    local objects = { rule, stationary = stationary, run = { state = function()
      local saved = {}
      for k, v in pairs(run) do if k ~= "resumed" then saved[k] = v end end
      return saved
    end }, paper = { state = function()
      -- (a resumed run that ended steady or stopped: that end from its
      -- first save on; the save before the run said none, and a resume=
      -- killed between it and its last save left a file that ran on to
      -- the next check, t=1392 for 1391)
      local done = file_ended or {}
      return { args = args, status = ended or done.status, stopped_by = ended_by or done.stopped_by, vtol = a.vtol,
        settle = a.settle, callbacks = callbacks_of(s, own), out = out_mark,
        steady_due = protocol.steady_due(s) or nil }
    end }, protocols = { state = function() return protocol.states(s) end } } -- (nil without a staircase: no field)
    if a.checkpoint ~= "" then
      sync_rows() -- (the rows with the save, as below)
      ckpt.save(s, a.checkpoint, objects) -- an unwritable path fails now
      if a.checkpoint_every > 0 then -- as checkpoint.every; a failed save stops the run, reported after it
        own[s:on("after_step", function(sh)
          -- the rows so far on disk with it: a run killed later leaves them
          -- in out='s PATH.tmp, where resume= finds them
          -- (synced: a machine's crash after the save loses none of them)
          if rec then
            local ok, err = passed_on(pcall(sync_rows))
            if not ok then failed = err; return true end
          end
          -- a failed save (a full disk; a field a callback put inside one
          -- of run's tables) threw away the CSV and the result line: the
          -- run stops here and keeps both, as a failed last save does (the
          -- file keeps the save before, whole)
          local ok, err = passed_on(pcall(ckpt.save, sh, a.checkpoint, objects))
          if not ok then save_failed = explain(err); return true end
        end, { every = a.checkpoint_every, name = "checkpoint" })] = true
      end
    end
    -- (a staircase's level first: protocol.describe)
    local bar <close> = progress.install(s, { tmax = a.tmax, vtol = a.vtol, label = protocol.describe })
    if bar.id then own[bar.id] = true end
    -- a pressure protocol that still changes p later (a step, the end of a
    -- ramp): the state before it is no steady state of the run's, so the
    -- run goes to it first, then looks for one (the same steps and bits as
    -- one run: fixed steps end at the first t >= tmax)
    -- A protocol installed during the run (by a callback) holds it too: a
    -- steady stop before its last change goes on to it.
    -- A staircase (protocol.staircase) moves on at each steady state or
    -- hold, and the run goes on to its last level's (protocol.run).
    if file_ended then reason, st = file_ended.status, { stopped_by = file_ended.stopped_by }
    else
      -- (a file saved on a step the run tested for the steady state, which
      -- it found steady there: the run stopped there, and a staircase moved on)
      local steady_now = resumed and steady_due and s:is_steady { vtol = a.vtol, settle = a.settle }
      -- (no stationary window before p's last change counts)
      local held = stationary and function(hold) stationary:after(hold) end or nil
      -- a staircase's level that becomes stationary ends there, as a steady
      -- one does: the next level's windows start afresh
      local ended = stationary and function(stats)
        if by_stationary(stats) then
          local r = stationary.result -- (its means of A, AR, f_lat, f_long are the level's row)
          stationary:after(s.t)
          return "stationary", r
        end
      end or nil
      reason, st = protocol.run(s, { tmax = a.tmax, vtol = a.vtol, settle = a.settle, steady_now = steady_now,
        held = held, ended = ended })
    end
    if failed then
      if rec then rec:abort() end
      error(failed, 0)
    end
    if reason == "stopped" and by_stationary(st) then reason = "stationary" end
    -- the state where the run stopped (steady, tmax, or a signal): it can be
    -- continued with shell.checkpoint.load(path, {rule})
    note_still_switching(s, a, reason, stationary)
    ended, ended_by = reason, reason == "stopped" and st and type(st.stopped_by) == "string" and st.stopped_by or nil
    -- a failed last save (a full disk; a field a callback put inside one of
    -- run's tables) threw away the CSV, whole, and the result line with
    -- it: both are written, the failure reported after them (exit 1; the
    -- file keeps the last save that worked)
    -- (after a periodic save failed, none: the file keeps the one before)
    if a.checkpoint ~= "" and reason ~= "diverged" and not save_failed then
      if rec then
        local ok, err = passed_on(pcall(sync_rows))
        if not ok then rec:abort(); error(err, 0) end
      end
      local ok, err = passed_on(pcall(ckpt.save, s, a.checkpoint, objects))
      if not ok then save_failed = explain(err) end
    end
  end
  if rec then
    -- (a preparation a signal stopped is recorded only with record_prep:
    -- its end state was a row of a file that starts at t_on)
    -- (switched, not s.t >= t_on: the prepared t is t_on to rounding,
    -- 499.99999999969 for 500 at dt=0.01, and a run a signal stopped
    -- before its first step, its rule's K already set, wrote no row of the
    -- state its checkpoint holds: resume= refused the out= as another run's)
    if reason ~= "interrupted" or switched or a.record_prep then rec:row(s:observe()) end
    rec:close()
  end
  local fields = output.state_fields(s, { status = reason, model = name, p = a.p, dt = a.dt,
    wall_s = require("activeshell.core").now() - wall0, stats = st })
  -- a stationary run's shape flickers with its switching springs: A, D/2R
  -- and the excited fractions are its last window's means (the state's
  -- own values are A_last and AR_last; hash is the state's)
  local still = reason == "stationary" and stationary and stationary.result
  if still then
    fields.A_last, fields.AR_last = fields.A, fields.AR
    fields.A, fields.AR, fields.f_lat, fields.f_long = still.A, still.AR, still.f_lat, still.f_long
    fields.chatter, fields.osc_A, fields.osc_AR = still.chatter, still.osc_A, still.osc_AR
  end
  if verbose then
    for _, c in ipairs(s:stats().callbacks) do
      io.stderr:write(("callback %-14s %-12s %8d calls %9.4f s%s\n"):format(c.name, c.type, c.calls, c.seconds,
        c.crossings and (" %d crossings"):format(c.crossings) or ""))
    end
  end
  if a.stability and reason ~= "diverged" then P.add_stability(s, fields) end
  output.result(fields)
  if reason == "diverged" then util.error(st.message or "diverged") end -- after the result line
  if save_failed then error(save_failed, 0) end
  return s, fields
end

-- The end state's spectrum (s:stability, the K pattern frozen) on the
-- result line: the largest growth rate but the rigid modes, its azimuthal
-- number and the springs within tolerance of a threshold.
function P.add_stability(s, fields)
  util.check("paper.add_stability", "the shell", s, "shell")
  util.check("paper.add_stability", "fields", fields, "table")
  local r = s:stability { vector = false }
  fields.max_rate, fields.mode, fields.marginal = r.max_rate, r.mode, #r.marginal
  return r
end

return P
