-- Checkpoints of a whole run: the shell's own state (the C side: positions,
-- velocities, springs, time, step, pressure, watch states) and the state of
-- the Lua objects that drive it (rules, or any object with :state() and
-- :restore(t)), kept in the file's extra data.
--
--   checkpoint.save(s, path, {rule, protocol})
--   local s = checkpoint.load(path, {rule, protocol}) -- installs, restores
--   checkpoint.every(s, 1000, path, {rule, protocol}) -- every 1000 steps
--
-- Objects are given as a list (installed again in that order, which keeps
-- the order of their watches and hooks) or as a table keyed by name (sorted
-- names). Pressure protocols keep no state of their own (but a staircase,
-- whose :state() and :restore(t) keep its level: give it here too, as
-- paper.run does through protocol.states): their hooks fire
-- by time or step, both come back with the shell, and so do the hooks'
-- trigger states (an at= that fired, a period's marks: format 6), put on
-- the hooks installed again at s:restore_watches or the first run. The extra data is
-- binary (string.pack) and is decoded, never run as code.
local core = require "activeshell.core"
local util = require "activeshell.util"
local C = {}

-- C.load_file(path) -> shell, extra: shell.load, with a FIFO, a socket or a
-- device refused before the open (opening a FIFO would block).
function C.load_file(path)
  util.check_path(path, "load") -- (a string: shell.load(42) read a file named 42)
  local k = util.kind(path)
  if k ~= nil and k ~= "file" and k ~= "directory" then
    util.error(("load: checkpoint '%s': not a regular file (%s)"):format(path,
      ({ fifo = "a FIFO", char = "a character device", block = "a block device", socket = "a socket" })[k]
        or "a special file"), { path = path })
  end
  -- the core's message, without the position of this line (it is the
  -- library's, not the script's): one line, as the refusals above
  local ok, s, extra = util.passed_on(pcall(core.load, path))
  if not ok then
    local msg = type(s) == "table" and s.message or tostring(s)
    util.error((msg:gsub("^[^\n]-checkpoint%.lua:%d+: ", "")), { path = path })
  end
  return s, extra
end

-- s:save(path [, extra]) with a name checked first: a NUL byte would cut
-- the name in C (the C side refuses names that are not regular files).
local c_save = core.methods.save
function C.save_file(s, path, extra)
  -- (a path is a string: s:save(42) wrote a file named 42)
  util.check_path(path, "save")
  if extra ~= nil and type(extra) ~= "string" and type(extra) ~= "number" then
    util.misuse("save: the extra data must be a string (string expected, got %s)", type(extra))
  end
  -- the C side's message is one line: raised as an error object, it
  -- prints without a traceback (a second signal's stop passed on as it is)
  local ok, err = util.passed_on(pcall(c_save, s, path, extra))
  -- at the script's line: the C side's place was this line of ours
  -- ("checkpoint.lua:57: save: ..."); a usage error stays one (a wrong
  -- shell, a wrong type of extra: exit 2)
  if not ok then
    local msg = type(err) == "table" and err.message or tostring(err)
    local usage = type(err) == "table" and err.usage or nil
    util.error(util.where() .. (msg:gsub("^[^\n]-checkpoint%.lua:%d+: ", "")), { path = path, usage = usage })
  end
end
if c_save and c_save ~= C.save_file then core.methods.save = C.save_file end

local MAGIC = "ASLUA1\n"
local MAX_DEPTH = 64

local function fail(msg)
  util.error("checkpoint: " .. msg)
end

-- Total order on keys, so that equal states encode to equal bytes.
local function key_order(a, b)
  local ta, tb = type(a), type(b)
  if ta ~= tb then return ta < tb end
  if ta == "boolean" then return (not a) and b end
  return a < b
end

-- where a value is, for a message ("state.objects.run.f"): the chain of
-- its tables and its key, made into a string only when a message needs it
-- (a string per value made a table of 2e6 numbers take 20 s to save)
local function path_of(where, key)
  local text = type(where) == "string" and where or path_of(where[1], where[2])
  if key == nil then return text end
  return text .. "." .. tostring(key)
end

local function encode(v, out, depth, where, open, key)
  local ty = math.type(v) or type(v)
  if ty == "integer" then
    out[#out + 1] = string.pack("<c1i8", "i", v) -- (one string: a concatenation too made saves slow)
  elseif ty == "float" then
    out[#out + 1] = string.pack("<c1d", "d", v)
  elseif ty == "string" then
    out[#out + 1] = string.pack("<c1s4", "s", v)
  elseif ty == "boolean" then
    out[#out + 1] = v and "T" or "F"
  elseif ty == "table" then
    if open[v] then fail(path_of(where, key) .. " contains itself") end
    if depth >= MAX_DEPTH then fail(path_of(where, key) .. " is nested deeper than " .. MAX_DEPTH) end
    open[v] = true
    local here = key == nil and where or { where, key }
    local keys, kinds = {}, nil
    for k in pairs(v) do
      local kt = type(k)
      if kt ~= "string" and kt ~= "number" and kt ~= "boolean" then
        fail(("%s has a key of type %s"):format(path_of(here), kt))
      end
      kinds = (kinds == nil or kinds == kt) and kt or false
      keys[#keys + 1] = k
    end
    -- keys all numbers or all strings: the order key_order gives, at the
    -- speed of the plain comparison
    if kinds == "number" or kinds == "string" then table.sort(keys) else table.sort(keys, key_order) end
    out[#out + 1] = string.pack("<c1I4", "t", #keys)
    for _, k in ipairs(keys) do
      encode(k, out, depth + 1, here, open)
      encode(v[k], out, depth + 1, here, open, k)
    end
    open[v] = nil
  else
    fail(("cannot save %s, a %s"):format(path_of(where, key), ty))
  end
end

-- C.encode(v) -> string: booleans, numbers (exactly), strings and tables
-- of them.
function C.encode(v)
  local out = { MAGIC }
  encode(v, out, 0, "state", {})
  return table.concat(out)
end

-- C.unsaveable(v, where [, depth [, inside]]) -> nil if C.encode could
-- keep v, else why not, naming the value from where ("cannot save run.f, a
-- function"); depth is the one v has in the file (the nesting limit counts
-- from the file's top), inside a set of the tables v will sit in (v holding
-- one of them is a cycle): found before the save that needs it.
function C.unsaveable(v, where, depth, inside)
  util.check("checkpoint.unsaveable", "where", where, "string")
  local open = {}
  for t in pairs(inside or {}) do open[t] = true end
  local ok, err = util.passed_on(pcall(encode, v, {}, depth or 0, where, open))
  if ok then return nil end
  return (tostring(type(err) == "table" and err.message or err):gsub("^checkpoint: ", ""))
end

-- string.unpack, whose "data string too short" would reach the user
-- with this file's name and line in it
local function unpack(fmt, s, pos)
  local ok, v, nxt = util.passed_on(pcall(string.unpack, fmt, s, pos))
  if not ok then fail(("malformed state data (cut short at byte %d)"):format(pos - 1)) end
  return v, nxt
end

local function decode(s, pos, depth)
  local tag = s:sub(pos, pos)
  pos = pos + 1
  if tag == "i" then return unpack("<i8", s, pos) end
  if tag == "d" then return unpack("<d", s, pos) end
  if tag == "s" then return unpack("<s4", s, pos) end
  if tag == "T" then return true, pos end
  if tag == "F" then return false, pos end
  if tag ~= "t" then fail(("malformed state data (tag %q at byte %d)"):format(tag, pos - 1)) end
  if depth >= MAX_DEPTH then fail("malformed state data (nested too deep)") end
  local n
  n, pos = unpack("<I4", s, pos)
  if n > (#s - pos + 1) // 2 then fail("malformed state data (table size)") end
  local t = {}
  for _ = 1, n do
    local k, v
    k, pos = decode(s, pos, depth + 1)
    if type(k) == "table" or k ~= k then fail("malformed state data (key)") end
    v, pos = decode(s, pos, depth + 1)
    t[k] = v
  end
  return t, pos
end

-- C.decode(string) -> v, the inverse of C.encode; malformed data is an
-- error "checkpoint: malformed state data (...)".
function C.decode(s)
  if type(s) ~= "string" or s:sub(1, #MAGIC) ~= MAGIC then fail("no state data (not written by checkpoint.save)") end
  local ok, v, pos = util.passed_on(pcall(decode, s, #MAGIC + 1, 0))
  if not ok then
    local msg = tostring(v)
    if not msg:find("^checkpoint: ") then msg = "checkpoint: malformed state data (" .. msg .. ")" end
    util.error(msg)
  end
  if pos ~= #s + 1 then fail("malformed state data (trailing bytes)") end
  return v
end

-- Keys of the objects table: list order, else sorted.
local function keys_of(objects, fname)
  if objects == nil then return {} end
  if type(objects) ~= "table" then util.misuse("%s: objects must be a table (got %s)", fname, type(objects)) end
  local keys = {}
  for k in pairs(objects) do
    if type(k) ~= "string" and math.type(k) ~= "integer" then
      util.misuse("%s: objects are keyed by names or list positions (got a key %s)", fname,
        util.describe(k))
    end
    keys[#keys + 1] = k
  end
  table.sort(keys, key_order)
  for _, k in ipairs(keys) do
    if type(objects[k]) ~= "table" then
      util.misuse("%s: object %s is a %s, not an object", fname, tostring(k), type(objects[k]))
    end
  end
  return keys
end

-- checkpoint.save(s, path [, objects]): the shell and each object's
-- :state() in one file (written to path.tmp and renamed).
function C.save(s, path, objects)
  util.check("checkpoint.save", "the shell", s, "shell")
  local states = {}
  for _, k in ipairs(keys_of(objects, "checkpoint.save")) do
    local o = objects[k]
    if type(o.state) == "function" then states[k] = o:state() end
  end
  s:save(path, C.encode { version = 1, objects = states })
end

-- checkpoint.load(path [, objects]) -> s, states. Each object given is
-- installed on the new shell (o:install(s), in list order) and then given
-- its saved state (o:restore(t)); the objects must then hold every watch
-- the saved shell had, or the load fails. states[key] is what each object
-- saved. Without objects, install the rules yourself before the first run.
-- opts.watches = false: the watches' states wait for more watches to be
-- installed (a model script's setup), for s:restore_watches() or the
-- first run.
function C.load(path, objects, opts)
  local keys = keys_of(objects, "checkpoint.load")
  opts = util.strict_options("checkpoint.load", opts, { watches = "boolean" })
  local s, extra = C.load_file(path)
  -- the run's last step began at most a step before the file (a cut step
  -- is shorter), an adaptive method's at most 5 of its next (its step
  -- grows by 0.2 to 10 times, src/numerics/adaptive.c): a step protocol
  -- reached there fired before the file
  -- (a file before version 6: since then the file holds the hooks'
  -- trigger states, put back on the hooks installed again, exactly)
  local adaptive = s.integrator == "bs32" or s.integrator == "dopri5"
  if s:pending_hooks() == nil then require("activeshell.protocol").resumed(s, s.t - (adaptive and 5 or 1) * s.dt) end
  local states = {}
  if extra ~= "" then
    -- the file named in the message: "checkpoint.load: 'PATH': malformed ..."
    local ok, data = util.passed_on(pcall(C.decode, extra))
    if not ok then
      util.error(("checkpoint.load: '%s': %s"):format(path, tostring(type(data) == "table" and data.message or data)
        :gsub("^checkpoint: ", "")), { path = path })
    end
    states = type(data) == "table" and type(data.objects) == "table" and data.objects
    if not states then util.error(("checkpoint.load: '%s': malformed state data (no objects)"):format(path), { path = path }) end
  end
  for _, k in ipairs(keys) do
    local o = objects[k]
    if type(o.install) == "function" then o:install(s) end
    if type(o.restore) == "function" then
      if states[k] == nil then
        util.error(("checkpoint.load: '%s' holds no state for object %s"):format(path, tostring(k)), { level = 2 })
      end
      -- a state the file holds is the file's problem: named with it
      local ok, err = util.passed_on(pcall(o.restore, o, states[k]))
      if not ok then
        util.error(("checkpoint.load: '%s': the state of object %s: %s"):format(path, tostring(k), util.reason(err)),
          { path = path })
      end
    end
  end
  -- the watches of the objects take their saved states now, so that a save
  -- before the first step (checkpoint.every) writes them whole
  if objects ~= nil and opts.watches ~= false then
    local n, msg = s:restore_watches()
    if not n then util.error(("checkpoint.load: '%s': %s"):format(path, msg), { level = 2 }) end
  end
  return s, states
end

-- checkpoint.every(s, n, path [, objects]) -> hook id, handle: saves now
-- (so an unwritable path fails before the run) and after every step whose
-- number is a multiple of n. Each save replaces the last one whole.
-- handle:remove() stops the saves.
function C.every(s, n, path, objects)
  util.check("checkpoint.every", "the shell", s, "shell")
  util.check("checkpoint.every", "n (steps)", n, "count")
  if type(path) ~= "string" or path == "" then util.misuse("checkpoint.every: a file name is required") end
  keys_of(objects, "checkpoint.every")
  -- PATH.lock while the saves go on: a second program (or a second every)
  -- given the same file is refused now, not left to replace these saves
  -- in turn; the hook keeps it, so a handle thrown away keeps it too
  local held = util.hold(path, "checkpoint")
  -- the hook first, then the save: the file then holds the hooks the saves
  -- from the run will (the hooks' trigger states are in it), so a load,
  -- then every, writes the very file the run wrote
  local made, id = pcall(s.on, s, "after_step", function(sh) local _ = held; C.save(sh, path, objects) end,
    { every = n, name = "checkpoint" })
  if not made then held:release(); error(id, 0) end
  local saved, err = pcall(C.save, s, path, objects)
  if not saved then err = util.tidy(s.remove, s, id) or err; held:release(); error(err, 0) end
  -- the hook holds the lock; the handle only reaches it (weakly), so a
  -- hook removed by s:remove(id) lets it go when it is collected
  local reach = setmetatable({ held = held }, { __mode = "v" })
  local handle = { id = id }
  function handle.remove(self)
    util.colon("handle:remove", self, handle)
    if self.id then
      local stop = util.tidy(s.remove, s, self.id) -- (already gone when s:remove(id) took it)
      self.id = nil
      if reach.held then reach.held:release() end
      if stop then error(stop, 0) end
    end
  end
  return id, handle
end

return C
