-- shell.help (the REPL's `help`): its one table of descriptions covers
-- every public shell method and library module function, and names
-- nothing that is not there (so it cannot go stale); help(f), help(name),
-- help(module) and help(s) give the entry; a wrong question is one line.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local H = shell.help

-- the library's public names, found by walking it (H.names does the same
-- walk; this one is the test's own, so a name H.names missed is caught)
local public = {}
for k, v in pairs(shell.methods) do if type(v) == "function" then public["s:" .. k] = true end end
for k, v in pairs(shell) do
  if type(v) == "function" then public["shell." .. k] = true
  elseif type(v) == "table" and k ~= "methods" and k ~= "help" then
    for f, g in pairs(v) do if type(g) == "function" then public["shell." .. k .. "." .. f] = true end end
  end
end
public["shell.args"] = true -- (a module that is a function)
local missing, stale, broken = {}, {}, {}
for name in pairs(public) do if H.entries[name] == nil then missing[#missing + 1] = name end end
for name, e in pairs(H.entries) do
  if not public[name] and name ~= "shell.help" then stale[#stale + 1] = name end
  if type(e) == "string" then
    local to = H.entries[e:match("^= (.*)$") or ""]
    if type(to) ~= "table" then broken[#broken + 1] = name .. " " .. e end
  elseif type(e) ~= "table" or type(e[1]) ~= "string" or type(e[2]) ~= "string" or e[1] == "" or e[2] == ""
      or e[1]:find("\n") or e[2]:find("\n") then
    broken[#broken + 1] = name
  end
end
table.sort(missing); table.sort(stale); table.sort(broken)
local n = 0
for _ in pairs(public) do n = n + 1 end
T.ok(#missing == 0 and n > 150, ("help covers every shell method and library function (%d; missing: %s)"):format(n,
  table.concat(missing, ", ")))
T.ok(#stale == 0, "help names nothing the library does not have: " .. table.concat(stale, ", "))
T.ok(#broken == 0, "each entry is a one-line signature and a one-line meaning, or a second name of one: " .. table.concat(broken, ", "))
local walked = 0
for _ in pairs(H.names()) do walked = walked + 1 end
T.ok(walked == n, ("help.names walks the same names (%d, the test's %d)"):format(walked, n))

-- each entry's signature begins with its own name (or the name it is of)
local unnamed = {}
for name, e in pairs(H.entries) do
  if type(e) == "table" and name ~= "shell.help" then
    local sig = e[1]:match("^[^%s({]+")
    local short = name:gsub("^shell%.plot%.plot_method$", "s:plot"):gsub("^shell%.plot%.snapshot$", "s:snapshot")
      :gsub("^shell%.checkpoint%.load_file$", "shell.load")
    if sig ~= short then unnamed[#unnamed + 1] = name .. " (" .. tostring(sig) .. ")" end
  end
end
table.sort(unnamed)
T.ok(#unnamed == 0, "each signature names its function: " .. table.concat(unnamed, ", "))

-- the answers
local s = shell.globe { ntheta = 5, nphi = 6 }
T.ok(H.text(s.run):find("^s:run{tmax=") and H.text(s.run):find("steady state", 1, true),
  "help(s.run): the method's signature and meaning")
T.ok(H.text("s:watch") == H.text(s.watch) and H.text("watch") == H.text(s.watch) and H.text("s.watch") == H.text(s.watch),
  "help(\"s:watch\"), help(\"watch\"), help(\"s.watch\"): the method by name")
T.ok(H.text(shell.output.result):find("^shell.output.result%(fields%)") and H.text("output.result") == H.text(shell.output.result),
  "help(shell.output.result) and help(\"output.result\"): a library function")
T.ok(H.text(shell.load):find("^shell.load%(path%)") and H.text(shell.load):find("(also shell.checkpoint.load_file)", 1, true),
  "help(shell.load): one function of two names says both")
local mod = H.text(shell.stop)
T.ok(mod:find("shell.stop.when", 1, true) and mod:find("shell.stop.area_outside", 1, true) and not mod:find("shell.output", 1, true),
  "help(shell.stop): the module's functions")
local all = H.text(s)
local every = true
for k in pairs(shell.methods) do every = every and all:find("\n  s:" .. k .. "\n", 1, true) ~= nil end
T.ok(every, "help(s): every method of a shell, one line each")
T.ok(H.text() == H.screen and tostring(H) == H.screen and H.screen:find("shell.globe{}", 1, true)
  and H.screen:find("docs/lua-api.md", 1, true) and H.screen:find("s:run", 1, true) and H.screen:find("s:save", 1, true),
  "help alone: the screen (make a shell, step, observe, views, save, quit, the docs)")
local wide = 0
for l in H.screen:gmatch("[^\n]+") do wide = math.max(wide, #l) end
T.ok(wide <= 80, ("the screen fits 80 columns (its widest line %d)"):format(wide))
T.raises(function() H.text("s:rnu") end, "help: no entry for 's:rnu' (did you mean 's:run'?)", "help(\"s:rnu\"): the nearest name")
T.raises(function() H.text(42) end, "help: give a library function, a shell method, a module, a shell or a name",
  "help(42): said in one line")
T.raises(function() H.text(print) end, "help: this function is none of the library's", "help(print): not the library's")
T.raises(function() H.text({}) end, "help: this table is none of the library's modules", "help({}): not a module")
T.raises(function() H(1, 2) end, "help: one thing at a time", "help(a, b): one at a time")
T.done()
