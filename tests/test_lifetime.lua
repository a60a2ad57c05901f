-- A shell's lifetime against Lua code that runs inside its own methods.
-- A method's option table (__index, __len), a finalizer that an
-- allocation runs, a coroutine, a run observer: any of them may close the
-- shell (<close>) while the C function that called it still holds the
-- shell's arrays. The promise: no crash and no use of freed memory (this
-- file also runs under ASan and UBSan, tests/sanitize.sh), the shell
-- refused afterwards ("shell has been freed"), and a <close> with nothing
-- of the binding below it frees the arrays at once. Also: strings an
-- __index makes stay alive while a method uses them, a trigger table read
-- once, and the shell's metatable kept from scripts.
local T = dofile("tests/tap.lua")
local core = require "activeshell.core"

local function small() return shell.globe { ntheta = 5, nphi = 8, dt = 1e-2 } end
local function close(s) do local y <close> = s end end

-- Ways to close the shell from Lua code running inside a method.
local closers = {
  direct = function(s) close(s) end,
  -- a finalizer run by a collection inside the method
  finalizer = function(s)
    setmetatable({}, { __gc = function() close(s) end })
    collectgarbage()
    collectgarbage()
  end,
  coroutine = function(s) coroutine.wrap(function() close(s) end)() end,
  pcall = function(s) pcall(close, s) end,
}

-- The entry points that read a table (or vectors) while Lua code may run:
-- each gets a function that calls it with a proxy whose field `at` (or
-- __len) closes the shell.
local function proxy(vals, at, kill)
  return setmetatable({}, { __index = function(_, k)
    if k == at then kill() end
    return vals[k]
  end })
end
local f = function() end
local entries = {
  { "s:run{}", function(s, kill) return s:run(proxy({ max_steps = 3 }, "check_every", kill)) end },
  { "s:on(trigger every)", function(s, kill) return s:on("after_step", f, proxy({ every = 1 }, "every", kill)) end },
  { "s:on(trigger period, t0)", function(s, kill) return s:on("after_step", f, proxy({ period = 1 }, "t0", kill)) end },
  { "s:on(trigger all)", function(s, kill) return s:on("after_step", f, { all = { proxy({ every = 2 }, "phase", kill) } }) end },
  { "s:on(needs __len)", function(s, kill)
    return s:on("after_step", f, { needs = setmetatable({}, { __len = function() kill() return 0 end }) })
  end },
  { "s:watch{}", function(s, kill) return s:watch(proxy({ threshold = 0.1, fn = f }, "name", kill)) end },
  { "s:numerics{}", function(s, kill) return s:numerics(proxy({}, "samples", kill)) end },
  { "s:relax{}", function(s, kill) return s:relax(proxy({}, "max_iter", kill)) end },
  { "s:stability{}", function(s, kill) return s:stability(proxy({}, "vector", kill)) end },
  { "s:nudge(__len)", function(s, kill)
    return s:nudge(setmetatable({}, { __len = function() kill() return s.nv end }), 1)
  end },
  { "s:nudge(__index)", function(s, kill)
    local n = s.nv
    return s:nudge(setmetatable({}, { __len = function() return n end,
      __index = function(_, i) if i == n then kill() end return { 0, 0, 0 } end }), 1)
  end },
  { "s:write_vtk(field)", function(s, kill)
    local n = s.nv
    local field = setmetatable({}, { __len = function() return n end,
      __index = function(_, i) if i == n then kill() end return { 0, 0, 0 } end })
    return s:write_vtk(T.tmpdir() .. "/mode.vtp", { mode = field, faces = false })
  end },
  { "s.x[i] = {...}", function(s, kill) s.x[2] = proxy({ 0, 0, 0 }, 3, kill) end },
  { "s.v[i] = {...}", function(s, kill) s.v[2] = proxy({ 0, 0, 0 }, 3, kill) end },
}

local held, refused = 0, 0
local total = 0
for _, e in ipairs(entries) do
  for cname, closer in pairs(closers) do
    local s = small()
    local name = e[1] .. " closed by " .. cname
    pcall(e[2], s, function() closer(s) end)
    total = total + 1
    -- the shell is closed either way: refused from now on, and collectable
    local ok, err = pcall(function() return s.t end)
    if not ok and tostring(err):find("shell has been freed", 1, true) then refused = refused + 1
    else print("#   " .. name .. ": " .. tostring(err)) end
    s = nil
    collectgarbage()
    held = held + 1
  end
end
T.ok(held == total and refused == total,
  ("%d entry points x %d ways to close the shell inside them: no crash, then refused (%d of %d)"):format(
    #entries, 4, refused, total))

-- A run observer (core.on_run) that closes the shell: the run does not start.
do
  local s = small()
  local prev = core.on_run(function(sh) close(sh) end)
  local ok, err = pcall(s.step, s, 2)
  core.on_run(prev)
  T.ok(not ok and tostring(err):find("closed before its run could start", 1, true),
    "a run observer closing the shell: the run is refused (" .. tostring(err) .. ")")
end

-- A run observer whose object cannot be looked into (a number, an __index
-- that raises) or whose close raises: ignored, as its own errors are, and
-- the shell runs again (the API fuzzer's finding: the lookup raised out of
-- the run with the shell still marked running: every later run was refused
-- with "shell is running", and its arrays leaked, LeakSanitizer said)
do
  local objects = {0, "x", true, setmetatable({}, {__index = function() error("observer's __index") end}),
    {close = function() error("observer's close") end}, {close = 42}}
  local good = 0
  for _, o in ipairs(objects) do
    local s = small()
    core.on_run(function() return o end)
    local ok1, r1 = pcall(s.step, s, 2)
    local ok2, r2 = pcall(s.run, s, {max_steps = 3})
    core.on_run(nil)
    local ok3, r3 = pcall(s.step, s)
    if ok1 and r1 == "steps" and ok2 and r2 == "steps" and ok3 and r3 == "steps" and s.steps == 6 then good = good + 1
    else print("#   " .. tostring(r1) .. " / " .. tostring(r2) .. " / " .. tostring(r3)) end
  end
  T.ok(good == #objects, ("a run observer's object that cannot be closed: ignored, the shell runs on (%d of %d)"):format(good, #objects))
end

-- A callback closing its own shell mid-run: the run ends with an error,
-- and the arrays are freed once it is out (nothing of the binding below).
do
  local before = ACTIVESHELL_MEMORY()
  local s = small()
  local calls = 0
  s:on("after_step", function(sh) calls = calls + 1 close(sh) end)
  local ok, err = pcall(s.step, s, 50)
  T.ok(not ok and tostring(err):find("closed by a callback", 1, true) and calls == 1,
    "a hook closing its shell ends the run at that step (" .. calls .. " call)")
  T.ok(ACTIVESHELL_MEMORY() <= before + 4096, "... and its arrays are freed when the run returns")
end

-- <close> with nothing of the binding below frees at once, also inside
-- pcall; inside a method's Lua code the arrays wait for the collector.
do
  local s = small()
  collectgarbage()
  local base = ACTIVESHELL_MEMORY()
  local c = s:clone()
  local grown = ACTIVESHELL_MEMORY() - base
  close(c)
  T.ok(grown > 10000 and ACTIVESHELL_MEMORY() - base < grown / 4,
    ("<close> at a script's level frees the arrays at once (%d bytes, %d left)"):format(grown, ACTIVESHELL_MEMORY() - base))
  local c2 = s:clone()
  pcall(close, c2)
  T.ok(ACTIVESHELL_MEMORY() - base < grown / 4, "<close> inside pcall frees them at once too")
  local c3 = s:clone()
  pcall(function() return c3:run(proxy({ max_steps = 1 }, "vtol", function() close(c3) end)) end)
  T.ok(ACTIVESHELL_MEMORY() - base > grown / 2, "closed inside a method: the arrays are kept while the method may use them")
  c3 = nil
  collectgarbage()
  collectgarbage()
  T.ok(ACTIVESHELL_MEMORY() - base < grown / 4, "... and freed by the collector")
end

-- Strings an __index makes, used after more Lua code has run (a
-- collection in between): names of hooks and watches, a series' files,
-- an option key cleared while its field is read.
do
  local s = small()
  local function fresh(tag) return tag .. string.rep("q", 50) .. tostring(os.clock()) end
  local function collecting(vals, namekey, tag)
    return setmetatable(vals, { __index = function(_, k)
      if k == namekey then return fresh(tag) end
      if k == "every" then collectgarbage() collectgarbage() return 1 end
    end })
  end
  local id = s:on("after_step", f, collecting({}, "name", "hook"))
  local wid = s:watch(collecting({ threshold = 0.1, fn = f }, "name", "watch"))
  local names = {}
  for _, c in ipairs(s:stats().callbacks) do names[#names + 1] = c.name end
  T.ok(id and wid and #names == 2 and names[1]:find("^hookq") and names[2]:find("^watchq"),
    "hook and watch names made by __index survive a collection before they are copied")
  local dir = T.tmpdir()
  local list = {}
  for i = 1, 3 do
    list[i] = setmetatable({}, { __index = function(_, k)
      if k == "t" then collectgarbage() collectgarbage() return i end
      if k == "file" then return "step" .. i .. string.rep("f", 40) .. ".vtp" end
    end })
  end
  core.write_pvd(dir .. "/series.pvd", list)
  local pvd = T.read(dir .. "/series.pvd") or ""
  T.ok(select(2, pvd:gsub("step%d" .. string.rep("f", 40), "")) == 3, "a series' file names made by __index are written whole")
  local opts = {}
  local key = "field" .. string.rep("k", 60)
  local n = s.nv
  opts[key] = setmetatable({}, { __len = function() return n end, __index = function(_, i)
    if i == 1 then opts[key] = nil collectgarbage() collectgarbage() end
    return { 0, 0, 0 }
  end })
  local ok = pcall(s.write_vtk, s, dir .. "/k.vtp", opts)
  T.ok(ok and (T.read(dir .. "/k.vtp") or ""):find(key, 1, true), "a field whose key is cleared while it is read is written under its name")
  os.execute("rm -rf '" .. dir .. "'")
end

-- A trigger table is read once: an __index that answers otherwise the
-- second time cannot make the build differ from what was checked.
do
  local s = small()
  local reads = 0
  local t = setmetatable({}, { __index = function(_, k)
    if k == "all" then
      reads = reads + 1
      return reads == 1 and {} or "not a table"
    end
    if k == "every" then return 2 end
  end })
  local ok = pcall(s.on, s, "after_step", f, t)
  T.ok(ok and reads == 1, "a trigger's fields are read once (" .. reads .. ")")
  T.raises(function() s:on("after_step", f, { all = "x" }) end, "trigger 'all' must be a list of trigger tables",
    "a trigger list of the wrong type is named")
  -- one trigger table where a list is meant fired never (any) or always
  -- (all, never): it is refused, naming the list and the key
  for _, list in ipairs { "any", "all", "never" } do
    T.raises(function() s:on("after_step", f, { [list] = { every = 2 } }) end,
      ("trigger '%s' must be a list of trigger tables, as %s={{every=2}} (got the key 'every')"):format(list, list),
      list .. "={every=2} (a table, not a list of them) is refused")
  end
  T.raises(function() s:on("after_step", f, { any = { { every = 2 }, x = 1 } }) end, "got the key 'x'",
    "a list with a stray key is refused")
  T.raises(function() s:on("after_step", f, { any = { [0.5] = {} } }) end, "got a key of type number",
    "a list with a key that is no position is refused")
  local n, g = 0, shell.globe {}
  g:on("after_step", function() n = n + 1 end, { any = { { every = 2 }, { every = 3 } } })
  g:step(12)
  T.ok(n == 8, "any of two lists still fires on steps 2, 3, 4, 6, 8, 9, 10, 12 (" .. n .. ")")
  -- empty lists: any of none never fires, all of none and never of none always
  local got = {}
  for _, list in ipairs { "any", "all", "never" } do
    local k = 0
    local e = shell.globe {}
    local ok1, err = pcall(e.on, e, "after_step", function() k = k + 1 end, { [list] = {} })
    if ok1 then e:step(10) end
    got[#got + 1] = ok1 and k or tostring(err)
  end
  T.ok(got[1] == 0 and got[2] == 10 and got[3] == 10, ("any={}, all={}, never={} fire 0, 10, 10 of 10 steps (%s)"):format(
    table.concat(got, ", ")))
  local deep = { every = 2 }
  for _ = 1, 5 do local l = {} for i = 1, 16 do l[i] = deep end deep = { any = l } end
  -- (while 4369 distinct tables, 16 a list three deep, are a trigger)
  local function fresh(w, l)
    if l == 0 then return { every = 3 } end
    local t = {}
    for i = 1, w do t[i] = fresh(w, l - 1) end
    return { any = t }
  end
  T.ok(pcall(g.on, g, "after_step", function() end, fresh(16, 3)), "a trigger of 4369 tables, 16 a list three deep, is taken")
  T.raises(function() g:on("after_step", function() end, deep) end, "a trigger of more than 16384 tables",
    "16^5 tables (one shared table listed at each level) are refused before they are built (3 s and 180 MB before)")
end

-- The metatable is kept from scripts: getmetatable gives its name, so a
-- script cannot call __gc on a live shell or replace its getters; shells
-- are extended through shell.methods.
do
  local s = small()
  T.ok(getmetatable(s) == "activeshell.shell", "getmetatable(s) is the name, not the table")
  shell.methods.twice_area = function(sh) return 2 * sh:area() end
  T.ok(s:twice_area() == 2 * s:area(), "shell.methods still extends every shell")
  shell.methods.twice_area = nil
end

-- debug.getmetatable reaches the metamethods that getmetatable hides:
-- __gc on a live shell frees it (every later use says so), on a running
-- one waits for the run's end, and no metamethod takes a stranger.
do
  local mt = debug.getmetatable(small())
  local s, x = small(), nil
  x = s.x
  mt.__gc(s)
  local e1 = select(2, pcall(function() return s:area() end))
  local e2 = select(2, pcall(function() return s.x[1] end))
  local ok3 = pcall(function() return x[1] end)
  mt.__gc(s) -- twice
  T.ok(tostring(e1):find("shell has been freed", 1, true) and tostring(e2):find("shell has been freed", 1, true)
    and not ok3, "__gc through debug.getmetatable: the shell and its views say it was freed")
  local r = small()
  r:on("after_step", function(sh) mt.__gc(sh) end)
  local ran = pcall(r.run, r, { max_steps = 3, steady = false })
  T.ok(ran, "__gc from the running shell's own hook: the run ends normally")
  local strangers = 0
  for _, name in ipairs { "__gc", "__index", "__newindex", "__close", "__tostring" } do
    local f = mt[name]
    for _, v in ipairs { 42, "s", {}, setmetatable({}, mt), io.stdout } do
      local ok, err = pcall(f, v, "area", 1)
      if not ok and tostring(err):find("must be an activeshell.shell (got ", 1, true) and err.usage then strangers = strangers + 1 end
    end
  end
  T.ok(strangers == 25, ("every metamethod refuses a non-shell (%d of 25)"):format(strangers))
end

-- The REPL's completion never raises, whatever the metatables on the path.
do
  local raising = setmetatable({}, setmetatable({}, { __index = function() error("meta boom") end }))
  _G.__lifetime_t = raising
  local ok = pcall(ACTIVESHELL_COMPLETE, "__lifetime_t.")
  _G.__lifetime_t = setmetatable({}, { __index = function() error("boom") end })
  local ok2 = pcall(ACTIVESHELL_COMPLETE, "__lifetime_t.a.b")
  _G.__lifetime_t = nil
  T.ok(ok and ok2, "completion through a raising metatable or __index returns, no panic")
  _G.__lifetime_t = setmetatable({}, { __index = function() while true do end end })
  local ok3, list = pcall(ACTIVESHELL_COMPLETE, "__lifetime_t.a.")
  _G.__lifetime_t = nil
  T.ok(ok3 and #list == 0 and #ACTIVESHELL_COMPLETE("pri") >= 1,
    "completion through an __index that never returns gives up (it hung the Tab key), and completes after")
  _G.__lifetime_t = setmetatable({}, { __index = function() while true do pcall(function() while true do end end) end end })
  local ok4 = pcall(ACTIVESHELL_COMPLETE, "__lifetime_t.a.")
  _G.__lifetime_t = nil
  T.ok(ok4, "... also when the __index catches the first give-up in a pcall (it hung until SIGKILL)")
  local b = small()
  b:set_budget(10000)
  local calls = 0
  b:on("after_step", function()
    while calls < 100000 do calls = calls + 1; ACTIVESHELL_COMPLETE("s.") end
  end)
  local okb, eb = pcall(b.step, b, 1)
  T.ok(not okb and tostring(eb):find("budget", 1, true) and calls < 100000,
    ("a callback's budget still fires while it calls the completion (%d calls)"):format(calls))
end

os.exit(T.done())
