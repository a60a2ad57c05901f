-- Outputs: CSV time series (written through util.open: a temporary name,
-- every write checked, renamed only by an explicit close, so a file is
-- never half-written) and the one-line result.
local O = {}

-- A number for a CSV cell: a NaN with its sign bit cleared, so that
-- printf writes "nan", never "-nan" (0/0 has the bit set), as the result
-- line does (util.result_line)
local function cell(v)
  if v ~= v then return math.abs(v) end
  return v
end

local util = require "activeshell.util"

-- O.unlike_record(text, mark) -> nil when text begins with the mark.bytes
-- bytes whose FNV-1a is mark.fnv (what rec:sync said a file held), else
-- why not, in words
function O.unlike_record(text, mark)
  util.check("output.unlike_record", "text", text, "string")
  util.check("output.unlike_record", "mark", mark, "table")
  util.check("output.unlike_record", "mark.bytes", mark.bytes, "integer")
  util.check("output.unlike_record", "mark.fnv", mark.fnv, "string")
  if #text < mark.bytes then return ("it has %d bytes, not the %d written by then"):format(#text, mark.bytes) end
  local h = ("%016x"):format(require("activeshell.core").fnv1a(text:sub(1, mark.bytes)))
  if h ~= mark.fnv then
    return ("its first %d bytes are not the ones written by then (their FNV-1a is %s, not %s)"):format(mark.bytes, h,
      util.printable(mark.fnv))
  end
end

-- O.csv(path, columns) -> recorder with :row(values), :flush(), :close().
-- columns: list of {name, meaning [, unit]}. The file starts with one
-- comment line "# name: meaning [unit]; ..." (opts.note first; for
-- O.series_columns O.units_note), then a header of the plain
-- names, so that pandas.read_csv(path, comment="#") gives df.t, df.A.
-- A row equal to the one before is not written again (a run's final row
-- that the sampling hook already wrote).
-- A column {name, meaning [, unit]}: its meaning and unit checked, and
-- its entry in the first "# " line ("name: meaning [unit]"), as O.csv and
-- O.write_rows write it.
local function check_column_doc(fname, i, c)
  util.check(fname, ("column %d's meaning"):format(i), c[2], "string?")
  util.check(fname, ("column %d's unit"):format(i), c[3], "string?")
end
local function column_doc(c)
  local d = c[2] and c[2] ~= "" and (c[1] .. ": " .. c[2]) or c[1]
  return c[3] and (d .. " [" .. c[3] .. "]") or d
end

function O.csv(path, columns, opts)
  util.check("output.csv", "columns", columns, "list")
  for i, c in ipairs(columns) do
    util.check("output.csv", ("column %d"):format(i), c, "table")
    util.check("output.csv", ("column %d's name"):format(i), c[1], "string")
    if not c[1]:match("^[%a_][%w_%.]*$") then
      util.misuse("output.csv: column %d's name must be a word, for the header (got %s)", i,
        util.describe(c[1]))
    end
    check_column_doc("output.csv", i, c)
  end
  opts = util.strict_options("output.csv", opts, { note = "string", keep = "table" })
  for i, text in ipairs { opts.note or "", table.unpack(columns) } do
    for _, t in ipairs(type(text) == "table" and { text[2] or "", text[3] or "" } or { text }) do
      if t:find("[\r\n]") then
        util.misuse("output.csv: %s must be one line (got %s)", i == 1 and "the note" or ("column %d's meaning and unit"):format(i - 1), util.describe(t))
      end
    end
  end
  local core = require "activeshell.core"
  local keep = opts.keep
  if keep then
    util.check("output.csv", "keep.bytes", keep.bytes, "integer")
    util.check("output.csv", "keep.fnv", keep.fnv, "string")
  end
  local f = util.open(path, { what = "output", keep = keep and keep.bytes })
  local names, doc = {}, {}
  local note = opts.note or (columns == O.series_columns and O.units_note)
  if note then doc[1] = note end
  for i, c in ipairs(columns) do
    names[i] = c[1]
    doc[#doc + 1] = column_doc(c)
  end
  local header = { "# " .. table.concat(doc, "; "), table.concat(names, ",") }
  -- every byte written is counted and hashed (FNV-1a, as the checkpoint's
  -- checksum): rec:sync() says how much of the file is on the disk, and
  -- what (paper.run saves it with each checkpoint)
  local bytes, hash = 0, core.fnv1a("")
  local function put(text)
    f:write(text)
    bytes, hash = bytes + #text, core.fnv1a(text, hash)
  end
  local rec = { path = path, rows = 0 }
  local left, copied -- rec:leave_on_abort's text; rec:resume's rows written
  local last
  if keep then
    -- the .tmp's first keep.bytes bytes must be those (this series' header
    -- first): else they are another run's, or lost rows; the .tmp is left
    -- as it was
    local text = f:kept()
    local why = O.unlike_record(text, keep)
    if not why and text:sub(1, #header[1] + #header[2] + 2) ~= header[1] .. "\n" .. header[2] .. "\n" then
      why = "it starts with another header"
    end
    if why then
      f:leave()
      return nil, why
    end
    bytes, hash = #text, core.fnv1a(text)
    rec.rows = select(2, text:gsub("\n", "")) - 2
    last = rec.rows > 0 and text:match("[^\n]*\n$") or nil
    copied = true
  else
    put(header[1] .. "\n" .. header[2] .. "\n")
  end
  local fmt = {}
  for i = 1, #columns do fmt[i] = "%.10g" end
  local line_fmt = table.concat(fmt, ",") .. "\n"
  function rec.row(self, v)
    util.colon("rec:row", self, rec)
    -- a script's mistake, refused at its line (exit 2)
    local function refuse(msg) util.usage(util.where() .. ("output '%s': "):format(path) .. msg, { path = path }) end
    if not f then util.error(("%soutput '%s': a row after the file was closed"):format(util.where(), path), { path = path }) end
    if type(v) ~= "table" then refuse(("a row is a table of the columns (got %s)"):format(type(v))) end
    local vals = {}
    for i, n in ipairs(names) do
      vals[i] = cell(v[n])
      if tonumber(vals[i]) == nil then
        local why = util.describe(v[n])
        if v[n] == nil then -- a slip of the column's name: the row's names, and the nearest
          local has = {}
          for k in pairs(v) do if type(k) == "string" then has[#has + 1] = k end end
          table.sort(has)
          local near = util.nearest(n, has)
          why = ("nil; %sthe row has %s"):format(near and ("did you mean '%s'? "):format(near) or "",
            #has > 0 and table.concat(has, ", ") or "no names")
        end
        refuse(("column '%s' of row %d must be a number (got %s)"):format(n, self.rows + 1, why))
      end
    end
    local line = line_fmt:format(table.unpack(vals))
    if line == last then return end
    last = line
    put(line)
    self.rows = self.rows + 1
    if self.rows % 1000 == 0 then f:flush() end
  end
  -- rec:resume(text, v [, cut]) -> the rows copied; or nil when text (an
  -- earlier file's contents) is not of this series (nil, or another
  -- header); or false when it has no row v (another run's): the rows of an
  -- earlier part of the series written first, those before its row v (its
  -- last: the state a continuation starts from, and writes again), so that
  -- a resumed run's out= of the same name holds the whole run (paper.run;
  -- it held the continuation only, the first part's rows lost). cut: the
  -- text of a run killed mid-way (its PATH.tmp): the rows before v's time,
  -- wherever it ends.
  function rec.resume(self, text, v, cut)
    util.colon("rec:resume", self, rec)
    util.check("rec:resume", "the earlier text", text, "string?")
    util.check("rec:resume", "the row", v, "table")
    if self.rows > 0 or not f or keep then util.error(("output '%s': rec:resume after the first row"):format(path)) end
    if not text then return nil end
    local h1, h2, pos = text:match("^([^\n]*)\n([^\n]*)\n()")
    if h1 ~= header[1] or h2 ~= header[2] then return nil end
    local vals = {}
    for i, n in ipairs(names) do vals[i] = cell(tonumber(v[n]) or 0 / 0) end
    local kept
    if cut then
      -- (the rows print the first column with 10 digits: within that of v's, at v)
      local t = vals[1]
      local before, n = t - math.max(math.abs(t) * 1e-9, 1e-300), 0
      local lines = {}
      for line in text:sub(pos):gmatch("[^\n]*\n") do -- (a last line cut short is left out)
        local first = tonumber(line:match("^[^,\n]*"))
        if first and first < before then n = n + 1; lines[n] = line end
      end
      kept = table.concat(lines)
    else
      local at = text:find("\n" .. line_fmt:format(table.unpack(vals)), pos - 1, true)
      if not at then return false end
      kept = text:sub(pos, at)
    end
    put(kept)
    copied = true
    local n = select(2, kept:gsub("\n", ""))
    last = n > 0 and kept:match("[^\n]*\n$") or last
    self.rows = n
    return n
  end
  function rec.flush(self) util.colon("rec:flush", self, rec); if f then f:flush() end end
  -- rec:sync() -> {bytes =, fnv =, rows =}: the rows so far flushed and
  -- synced (fsync; a device only flushed), and what the file then holds:
  -- its length, the FNV-1a 64 of those bytes (16 hex digits) and the rows
  -- (paper.run saves it with each checkpoint: resume= checks a killed
  -- run's .tmp against it, and joins there)
  function rec.sync(self)
    util.colon("rec:sync", self, rec)
    if not f then util.error(("output '%s': rec:sync after the file was closed"):format(path), { path = path }) end
    f:fsync()
    f:keep_on_abort() -- (rec:abort's, and its own close failed or stopped: the .tmp is left)
    return { bytes = bytes, fnv = ("%016x"):format(hash), rows = self.rows }
  end
  function rec.close(self)
    util.colon("rec:close", self, rec)
    if not f then return end
    local w = f
    f = nil
    w:close()
  end
  -- rec:leave_on_abort(text): this file's PATH.tmp held text (a killed
  -- run's rows, the only copy: resume= reads them there), which the open
  -- wrote over; abandoned, it is left as a killed run leaves it: its rows
  -- once rec:resume has copied them (with the ones written since), else
  -- text again (a refused resume= had thrown them away)
  function rec.leave_on_abort(self, text)
    util.colon("rec:leave_on_abort", self, rec)
    util.check("rec:leave_on_abort", "text", text, "string")
    left = text
  end
  -- abandoned (an error, a second signal, the end of the program): the
  -- temporary file goes (but for rec:leave_on_abort, and once rec:sync has
  -- run: a checkpoint then holds what these rows were, and resume= joins
  -- them, as a killed run's; a second SIGINT threw away every row a
  -- checkpoint stood over, and the resumed file began at its time), the
  -- final name is never touched
  function rec.abort(self)
    util.colon("rec:abort", self, rec)
    if not f then return end
    local w = f
    f = nil
    if left == nil then return w:abort() end -- (after rec:sync, w:keep_on_abort: the .tmp left)
    if copied then return w:leave() end
    -- (checked and atomic: a new file renamed over the .tmp, under its
    -- lock; with a plain io.open a full disk lost them silently). A
    -- failure is said in one line: an abort is on the way out of an error,
    -- whose message goes on
    local ok, why = w:replace(left)
    if not ok then
      io.stderr:write(("activeshell: cannot put the killed run's rows (%d bytes) back in '%s.tmp': %s; they are lost\n")
        :format(#left, util.printable(path), util.printable(why)))
      return nil, why
    end
  end
  return setmetatable(rec, { __close = function(self, err) if err ~= nil then self:abort() else self:close() end end,
    __gc = function(self) self:abort() end })
end

-- O.write_rows(path, rows [, columns]): a CSV of tables, one row each, in
-- the given column order (default: every key, sorted); numbers as %.10g,
-- integers whole, a text with a comma, quote or line break quoted (RFC
-- 4180); written to path.tmp and renamed. path may be a writer of
-- util.open instead, which the caller then closes. A column is a name,
-- or {name, meaning [, unit]} as O.csv takes: the meanings then go in a
-- first "# " line, as O.csv writes them (a table was written as its
-- address, "table: 0x...", and every cell empty).
function O.write_rows(path, rows, columns)
  util.check("output.write_rows", "rows", rows, "list")
  for i, r in ipairs(rows) do util.check("output.write_rows", ("row %d"):format(i), r, "table") end
  util.check("output.write_rows", "columns", columns, "list?")
  local doc
  if columns then
    local names = {}
    for i, c in ipairs(columns) do
      if type(c) == "table" and type(c[1]) == "string" then
        check_column_doc("output.write_rows", i, c)
        doc = doc or {}
        doc[#doc + 1] = column_doc(c):gsub("[\r\n]", " ")
        names[i] = c[1]
      elseif type(c) == "string" then
        names[i] = c
      else
        util.misuse("output.write_rows: column %d must be a name or {name, meaning [, unit]} (got %s)", i,
          util.describe(c))
      end
    end
    columns = names
  else
    local seen = {}
    columns = {}
    for _, r in ipairs(rows) do
      for k in pairs(r) do if not seen[k] then seen[k] = true; columns[#columns + 1] = k end end
    end
    table.sort(columns)
  end
  local f = util.is_writer(path) and path or util.open(path)
  local names = {}
  for i, c in ipairs(columns) do names[i] = util.csv_field(c) end
  if doc then f:write("# ", table.concat(doc, "; "), "\n") end
  f:write(table.concat(names, ","), "\n")
  for _, r in ipairs(rows) do
    local vals = {}
    for i, c in ipairs(columns) do
      local v = r[c]
      if math.type(v) == "integer" then vals[i] = tostring(v)
      elseif type(v) == "number" then vals[i] = ("%.10g"):format(cell(v))
      else vals[i] = v == nil and "" or util.csv_field(v) end
    end
    f:write(table.concat(vals, ","), "\n")
  end
  if f ~= path then f:close() end
end

-- The time series of the paper's runs: {name, meaning, unit}, in the
-- simulation's units (O.units_note), written as the CSV's comment line.
O.units_note = "simulation units: vertex mass m = 1, spring constant K = 1, ground-state radius R = 9 (length), "
  .. "damping time m/zeta = 1/6 (time)"
O.series_columns = {
  { "t", "time", "time" }, { "p", "pressure", "force/length^2" }, { "A", "area of the network", "length^2" },
  { "V", "enclosed volume", "length^3" }, { "AR", "aspect ratio D/2R, pole distance over equatorial diameter", "1" },
  { "f_lat", "excited fraction of the latitudinal springs", "1" },
  { "f_long", "excited fraction of the longitudinal springs", "1" },
  { "asym", "largest relative spread of a ring's radii, (max - min)/mean", "1" },
}

-- Records s:observe() into a CSV at every `period` of time.
-- Returns the recorder: rec:close() removes the hook and publishes the
-- file; rec:remove() is the same (every installer's handle has it).
function O.record(s, path, period)
  util.check("output.record", "the shell", s, "shell")
  util.check("output.record", "period", period, "positive?")
  local rec = O.csv(path, O.series_columns)
  rec:row(s:observe())
  rec.id = s:on("after_step", function(sh) rec:row(sh:observe()) end, { period = period or 0.1, name = "csv" })
  local close_file, abort_file = rec.close, rec.abort
  -- (a second signal's stop in the removal is raised once the file is
  -- closed: it was swallowed)
  local function unhook(self)
    local stop = self.id and util.tidy(s.remove, s, self.id)
    self.id = nil
    return stop
  end
  local function raise(stop) if stop then error(stop, 0) end end
  function rec.close(self) util.colon("rec:close", self, rec); local stop = unhook(self); close_file(self); raise(stop) end
  function rec.abort(self) util.colon("rec:abort", self, rec); local stop = unhook(self); abort_file(self); raise(stop) end
  rec.remove = rec.close
  return rec
end

-- A callback's name as one word of the result line: a space, "=", "%" or
-- a control character as %XX, an empty name as "" (a stop named "my stop"
-- made the result line refuse it, after the whole run).
function O.result_word(text)
  util.check("output.result_word", "text", text, "string")
  if text == "" then return '""' end
  return (text:gsub("[%s=%%%c\127]", function(c) return ("%%%02X"):format(c:byte()) end))
end

-- (wall_s by default: the seconds since the library was loaded, which the
-- program does as it starts: the whole script's, as paper.run's)
local loaded_at = require("activeshell.core").now()

-- The default model name: the script's own, without its folder and .lua
-- (scripts/mine.lua -> mine), as one word; "script" without one (-e).
local function script_name()
  local a = rawget(_G, "arg")
  local path = type(a) == "table" and type(a[0]) == "string" and a[0] or ""
  local base = path:match("([^/]*)$"):gsub("%.lua$", "")
  return O.result_word(base ~= "" and base ~= "-" and base or "script")
end

-- O.state_fields(s [, o]) -> the result line's fields for the state of s,
-- as shell.paper.run prints them: the run's status (o.status, else
-- o.stats.reason: a run's stats, s:run's second result), model (o.model,
-- default the script's name), p (o.p, default s.pressure), dt (o.dt,
-- default s.dt), wall_s (o.wall_s, default the seconds since the program
-- started), and the state's t, steps, A, V, AR, f_lat, f_long, asym,
-- drift, F_net (nan after a divergence: a runaway state's forces are not
-- evaluated), force_evals, hash, angle, integrator, symmetry, p_end, and
-- with status "stopped" stopped_by (o.stats.stopped_by, as one word).
local STATE_OPTIONS = { status = "name", stats = "table", model = "name", p = "number", dt = "number",
  wall_s = "number" }
function O.state_fields(s, o)
  util.check("output.state_fields", "the shell", s, "shell")
  o = util.strict_options("output.state_fields", o, STATE_OPTIONS)
  local st = o.stats or {}
  local status = o.status or st.reason
  if type(status) ~= "string" or status == "" then
    util.misuse("output.state_fields: give status= (the run's reason, such as \"steady\") or stats= (s:run's second result)")
  end
  if o.stats then util.check("output.state_fields", "stats.stopped_by", st.stopped_by, "string?") end
  -- (in paper.run's order: s:observe first, then the count of force
  -- evaluations, before F_net, which may evaluate the forces)
  local obs = s:observe()
  local force_evals = s.force_evals
  local F_net = status ~= "diverged" and s:net_force() or 0 / 0
  return {
    status = status, model = o.model or script_name(), p = o.p or s.pressure, dt = o.dt or s.dt, t = s.t,
    steps = s.steps, wall_s = o.wall_s or require("activeshell.core").now() - loaded_at, A = obs.A, AR = obs.AR,
    f_lat = obs.f_lat, f_long = obs.f_long, asym = obs.asym, V = obs.V, integrator = s.integrator,
    force_evals = force_evals, hash = s:hash(), angle = s.angle, drift = obs.drift, F_net = F_net,
    symmetry = s.symmetry,
    p_end = s.pressure, -- where a protocol moved it from p (a ramp, examples/osmotic.lua's p V = const)
    stopped_by = status == "stopped" and st.stopped_by and O.result_word(st.stopped_by) or nil, -- the callback (a stop criterion's name)
  }
end

-- The result line: `result status=.. model=.. p=.. dt=.. t=.. steps=.. wall_s=..
-- A=.. AR=.. f_lat=.. f_long=..` followed by extra fields (util.result_line).
-- O.result(fields) prints those fields; O.result(s [, o]) prints
-- O.state_fields(s, o) and returns the line and the fields.
function O.result(fields, o)
  if getmetatable(fields) == "activeshell.shell" then
    local f = O.state_fields(fields, o)
    return O.result(f), f
  end
  util.check("output.result", "fields", fields, "table")
  if o ~= nil then util.misuse("output.result: options go with a shell, result(s, {...}); a table of fields comes alone") end
  local line = util.result_line(fields)
  local ok, err = io.stdout:write(line, "\n")
  if ok then ok, err = io.stdout:flush() end
  if not ok then util.error("cannot write the result line to standard output: " .. tostring(err)) end
  return line
end

return O
