-- key=value arguments of a script, checked against what the script declares:
--   local a = shell.args{
--     p   = {0.05, "pressure after activation"},
--     out = {"",   "CSV file for the time series"},
--   }
-- Types follow the defaults (number, integer, string, boolean). A
-- `choices = {...}` field lists the accepted values of a string. Unknown
-- keys, a key given twice, malformed values, values outside the choices,
-- NaN and infinities are refused with a one-line error; `--help` lists the
-- parameters and exits.
local function fail(msg) require("activeshell.util").usage(msg) end

local function convert(key, default, text, choices)
  if choices then
    for _, c in ipairs(choices) do if text == tostring(c) then return text end end
    local list = {}
    for i, c in ipairs(choices) do list[i] = tostring(c) end
    fail(("argument %s=%s: one of %s is expected"):format(key, text, table.concat(list, ", ")))
  end
  local ty = math.type(default) or type(default)
  if ty == "integer" then
    -- math.tointeger is nil for fractions and for values beyond 64 bits
    local v = tonumber(text)
    local whole = v and math.tointeger(v)
    if not whole then
      -- a fraction for an integer default (T = {600, ...}, a duration):
      -- the script, not the value, decides; said so that it can be fixed
      local why = v and v == v and v ~= math.huge and v ~= -math.huge
        and (" (the script declares %s an integer, its default %d: a default written %d.0 takes any number)"):format(key,
          default, default) or ""
      fail(("argument %s=%s: an integer is expected%s"):format(key, text, why))
    end
    return whole
  elseif ty == "float" then
    local v = tonumber(text)
    if not v then fail(("argument %s=%s: a number is expected"):format(key, text)) end
    if v ~= v or v == math.huge or v == -math.huge then
      fail(("argument %s=%s: a finite number is expected"):format(key, text))
    end
    return v + 0.0
  elseif ty == "boolean" then
    if text == "true" or text == "1" or text == "yes" then return true end
    if text == "false" or text == "0" or text == "no" then return false end
    fail(("argument %s=%s: true or false is expected"):format(key, text))
  end
  return text
end

local function usage(spec, script)
  -- the script's own parameters first (paper.spec marks them), then the
  -- standard ones, each group in alphabetical order
  local keys, own = {}, {}
  for k, d in pairs(spec) do keys[#keys + 1] = k; own[k] = type(d) == "table" and d.own or false end
  table.sort(keys, function(x, y) if own[x] ~= own[y] then return own[x] end return x < y end)
  local lines = { ("usage: activeshell %s [key=value ...]"):format(script or "SCRIPT"),
    "  key               default      meaning" }
  local wk, wd = 16, 12 -- columns as wide as the widest key and default
  for _, k in ipairs(keys) do
    local d = tostring(spec[k][1])
    wk, wd = math.max(wk, #k), math.max(wd, d == "" and 2 or #d)
  end
  local fmt = "  %-" .. wk .. "s  %-" .. wd .. "s %s"
  lines[2] = fmt:format("key", "default", "meaning")
  for i, k in ipairs(keys) do
    local d = spec[k]
    local def = tostring(d[1])
    if i > 1 and own[keys[i - 1]] and not own[k] then lines[#lines + 1] = "  the standard arguments:" end
    lines[#lines + 1] = fmt:format(k, def == "" and '""' or def, d[2] or "")
  end
  return table.concat(lines, "\n")
end

-- parse(spec [, list]) : list defaults to the script's arguments (arg[1..]).
return function(spec, list)
  local util = require "activeshell.util"
  util.check("args", "the parameters", spec, "table")
  util.check("args", "the argument list", list, "list?")
  list = list or arg or {}
  local out = {}
  for k, d in pairs(spec) do
    if type(k) ~= "string" or not k:match("^[%a_][%w_]*$") then
      fail(("%sargs: a parameter's name must be a word (got %s)"):format(util.where(), util.describe(k)))
    end
    if type(d) ~= "table" then
      -- at the script's line, with the form it takes
      local scalar = type(d) == "number" or type(d) == "boolean" or type(d) == "string"
      fail(("%sargs: parameter %s needs {default, help}%s (got %s)"):format(util.where(), k,
        scalar and (", as %s = { %s, \"what it is\" }"):format(k, type(d) == "string" and ("%q"):format(d) or tostring(d)) or "",
        util.describe(d)))
    end
    local ty = type(d[1])
    if ty ~= "number" and ty ~= "string" and ty ~= "boolean" then
      fail(("%sargs: parameter %s's default must be a number, a string or a boolean (got %s)"):format(util.where(), k,
        util.describe(d[1])))
    end
    util.check("args", ("parameter %s's help"):format(k), d[2], "string?")
    util.check("args", ("parameter %s's choices"):format(k), d.choices, "list?")
    out[k] = d[1]
  end
  local given = {}
  for i = 1, #list do
    local item = list[i]
    if type(item) ~= "string" then fail(("argument %d: a string key=value is expected (got %s)"):format(i, util.describe(item))) end
    if item == "--help" or item == "-h" then
      print(usage(spec, arg and arg[0]))
      os.exit(0)
    end
    local k, v = item:match("^([%a_][%w_]*)=(.*)$")
    if not k then fail(("argument '%s': expected key=value"):format(item)) end
    if spec[k] == nil then
      local keys = {}
      for name in pairs(spec) do keys[#keys + 1] = name end
      table.sort(keys)
      local near = util.nearest(k, keys)
      fail(("unknown argument '%s' (%sknown: %s)"):format(k, near and ("did you mean '%s'? "):format(near) or "",
        table.concat(keys, ", ")))
    end
    if given[k] then fail(("argument '%s' given twice (%s, then %s)"):format(k, given[k], item)) end
    given[k] = item
    out[k] = convert(k, spec[k][1], v, spec[k].choices)
  end
  util.args_given[out] = given -- what was given, not defaulted (paper.check's conflicts)
  return out
end
