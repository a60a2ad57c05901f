-- VTK output for ParaView. s:write_vtk(path [, {faces=, format=}]) (C:
-- src/io/vtk.c, written directly, no library) writes one snapshot as XML
-- PolyData: the springs (line cells) in path, the faces (polygons) in
-- path_faces.vtp; vtk.series writes a numbered series of them and the .pvd
-- file that lists them (springs as part 0, faces as part 1).
local core = require "activeshell.core"

local V = {}

-- vtk.write_pvd(path, {{t=, file=}, ...}): ParaView series file; file names
-- are read relative to the .pvd.
V.write_pvd = core.write_pvd

local util = require "activeshell.util"
local usage = util.misuse

-- vtk.series(s, prefix [, period [, opts]]) -> series
-- Writes prefix_0000.vtp (springs) and prefix_0000_faces.vtp now, then one
-- snapshot every `period` time units (default 1; or a trigger table as for
-- s:on, e.g. {every = 1000}) from an after_step hook, and rewrites
-- prefix.pvd (to a temporary name, then renamed) at each snapshot, so that
-- the series is valid at every moment, even while the run goes on. The
-- folder of prefix is created when missing. opts: format = "binary"
-- (default: appended raw, about half the bytes of ASCII) or "ascii";
-- faces = false (springs only).
-- The series has fields pvd, files (the springs files), faces (the faces
-- files), times, id and methods :write() (a snapshot now) and :close()
-- (removes the hook).
function V.series(s, prefix, period, opts)
  util.check("vtk.series", "the shell", s, "shell")
  if type(prefix) ~= "string" or prefix == "" then usage("vtk.series: prefix must be a non-empty string") end
  util.check_path(prefix, "vtk.series: prefix")
  local dir, base = prefix:match("^(.*/)([^/]*)$")
  if not dir then dir, base = "", prefix end
  if base == "" then usage(("vtk.series: prefix '%s' names a folder, not a file prefix"):format(prefix)) end
  local trig
  if period == nil or type(period) == "number" then
    period = period or 1
    util.check("vtk.series", "period", period, "positive")
    -- the first hook snapshot one period after the one written now
    trig = { period = period, t0 = s.t + period }
  elseif type(period) == "table" then
    trig = {}
    for k, v in pairs(period) do trig[k] = v end
  else
    usage("vtk.series: period must be a number or a trigger table")
  end
  trig.name = trig.name or "vtk"
  opts = opts or {}
  if type(opts) ~= "table" then usage("vtk.series: options must be a table") end
  util.strict_options("vtk.series", opts, { format = "any", faces = "any" })
  local format = opts.format or "binary"
  if format ~= "binary" and format ~= "ascii" then usage("vtk.series: format must be \"binary\" or \"ascii\"") end
  local with_faces = opts.faces ~= false
  if dir ~= "" then util.mkdir_p(dir) end -- (a file in the way: one line at the script's, not the core's error with a traceback)
  -- a series is many files: a second series on the same prefix (in this
  -- program or another) would mix its snapshots into this one's, so the
  -- series holds prefix.pvd.lock (util.hold) for its life; the file is
  -- removed when the series is closed or collected
  local held

  local ser = { prefix = prefix, pvd = prefix .. ".pvd", files = {}, faces = {}, times = {}, entries = {} }
  local function unlock()
    if held then held:release() end
    held = nil
  end
  function ser.write(self, sh)
    util.colon("series:write", self, ser)
    if not held then util.misuse("series:write: the series '%s' is closed", prefix) end
    sh = sh or s
    util.check("series:write", "the shell", sh, "shell")
    local k = #self.times
    local name, fname = ("%s_%04d.vtp"):format(base, k), ("%s_%04d_faces.vtp"):format(base, k)
    -- the core's reason, without this file's line (it is the series' failure;
  -- a second signal's stop passed on as it is)
    local ok, err = util.passed_on(pcall(sh.write_vtk, sh, dir .. name, { format = format, faces = with_faces and dir .. fname }))
    if not ok then
      util.error("vtk.series: " .. util.reason(err), { path = dir .. name })
    end
    self.entries[#self.entries + 1] = { t = sh.t, file = name, part = 0 }
    if with_faces then
      self.entries[#self.entries + 1] = { t = sh.t, file = fname, part = 1 }
      self.faces[#self.faces + 1] = dir .. fname
    end
    self.files[#self.files + 1] = dir .. name
    self.times[#self.times + 1] = sh.t
    core.write_pvd(self.pvd, self.entries)
  end
  function ser.close(self)
    util.colon("series:close", self, ser)
    if self.id then s:remove(self.id) end
    self.id = nil
    unlock()
  end
  -- the hook first: a trigger the core refuses is refused before any file is written
  local hooked, id = util.passed_on(pcall(s.on, s, "after_step", function(sh) ser:write(sh) end, trig))
  if not hooked then
    usage(("vtk.series: %s"):format((tostring(type(id) == "table" and id.message or id):gsub("^[^\n]-vtk%.lua:%d+: ", ""))))
  end
  ser.id = id
  local got, hold = util.passed_on(pcall(util.hold, prefix .. ".pvd", "the series"))
  if not got then
    ser:close()
    util.error("vtk.series: " .. util.reason(hold), { path = prefix })
  end
  held = hold
  local wrote, err = pcall(ser.write, ser, s)
  if not wrote then ser:close(); error(err, 0) end
  return setmetatable(ser, { __close = function(self) self:close() end, __gc = unlock })
end

return V
