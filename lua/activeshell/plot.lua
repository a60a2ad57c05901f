-- Pictures with gnuplot: shapes of the shell as 3D wireframes (springs
-- coloured by state) and plots of recorded series. Each figure is written as
-- PNG (pngcairo) and, on request, SVG with the same drawing commands.
--
--   s:snapshot("shape.png")                 -- the shell now (also .svg)
--   s:snapshot("shape.png", { svg = true, title = "p = 0.05", marks = true })
--   local rec = shell.plot.recorder(s, { period = 1 })   -- in-memory series
--   s:run { ... }
--   s:plot { y = { "A" }, out = "area.png" }  -- the last recorder of s
--   shell.plot.series { csv = "run.csv", x = "t", y = "A", y2 = "AR", out = "run.png" } -- AR on the right axis
--
-- A shape is drawn from a frame: positions and the state of every spring
-- (resting K = K0, softened K < K0, stiffened K > K0), taken with
-- plot.capture(s); frames can be written to and read from text files, so a
-- worker process records a movie and another process draws it. The
-- projection is orthographic, seen from elevation `elev` and azimuth `az`
-- (degrees); springs behind the shell are drawn lighter.
local util = require "activeshell.util"
local P = {}

P.gnuplot = os.getenv("GNUPLOT") or "gnuplot"
P.font = "Sans,12"
P.colors = { rest = "#3a3a3a", soft = "#d62728", stiff = "#1f5fbf", virtual = "#2ca02c", mark = "#e08000" }
P.labels = { rest = "resting (K = K_{eq})", soft = "softened (K < K_{eq})", stiff = "stiffened (K > K_{eq})" }

-- (at the script's line: "plot: gnuplot was stopped by a signal" had none)
local function fail(msg) util.error(util.where() .. "plot: " .. msg) end
-- a file that cannot be read as what it should be, at the script's line
local function bad_file(path, msg) util.error(util.where() .. "plot: " .. msg, { path = path }) end
local check, strict = util.check, util.strict_options

-- The options of a wireframe panel (P.wire), and of the pictures made of
-- them (P.shape, P.movie, P.bounds): name -> kind (util.check).
P.wire_options = { elev = "finite", az = "finite", title = "string", key = "boolean", range = "list",
  triangulation = "boolean", marks = "boolean", label = "string", back = "boolean" }
local function picture_options(fname, o, extra)
  o = strict(fname, o, P.wire_options, extra)
  if o.range then
    for i = 1, 4 do check(fname, ("range[%d]"):format(i), o.range[i], "finite") end
  end
  return o
end
-- P.wire_part(o) -> a new table of the wireframe's own options of a
-- picture's o, for P.wire (which refuses the picture's others)
function P.wire_part(o)
  check("plot.wire_part", "o", o, "table")
  local w = {}
  for k in pairs(P.wire_options) do w[k] = o[k] end
  return w
end

-- Is gnuplot installed?
function P.available()
  local h = io.popen(util.quote(P.gnuplot) .. " --version 2>/dev/null")
  local v = h and h:read("a") or ""
  if h then h:close() end
  return v:match("gnuplot") ~= nil
end

-- A string for gnuplot, double-quoted. A backquote would run a command
-- (gnuplot substitutes `...` in double-quoted strings): it goes as \140.
function P.quote(s)
  local q = tostring(s):gsub('\\', '\\\\'):gsub('"', '\\"'):gsub('\n', '\\n'):gsub('`', '\\140')
  return '"' .. q .. '"'
end

-- a scratch file: made empty under $TMPDIR (or /tmp) by mkstemps, so it
-- is this program's alone (os.tmpname's name with a suffix added was free
-- for another program to take meanwhile), and owned from its making
-- (util.temp_file: a stop anywhere before its removal leaves it to the
-- collector, which removes it)
local function scratch(suffix)
  local ok, f = util.passed_on(pcall(util.temp_file, suffix))
  if not ok then util.error("plot: " .. util.reason(f)) end
  return f
end

-- P.run(script): runs a gnuplot script; errors with gnuplot's message.
-- Every name reaches the shell through util.quote.
function P.run(script)
  check("plot.run", "the gnuplot script", script, "string")
  local gp = scratch(".gp")
  local path = gp.path
  -- a stop (a second signal) while the script is written or gnuplot runs
  -- removes the script: only gnuplot's own failure keeps it, named
  local ran, ok, msg, how, code = pcall(function()
    util.write_file(path, script, { temp = true })
    return util.execute(("%s %s"):format(util.quote(P.gnuplot), util.quote(path)))
  end)
  if not ran then gp:remove(); error(ok, 0) end
  if not ok and (how == "signal" or util.interrupted()) then
    -- a Ctrl-C (the terminal's group: gnuplot too) or a kill: the picture
    -- is not made, and the program's signal status follows
    gp:remove()
    local names = { [2] = "SIGINT", [15] = "SIGTERM", [9] = "SIGKILL", [1] = "SIGHUP" }
    local why = how == "signal" and (names[code] or ("signal " .. tostring(code))) or ("exit status " .. tostring(code))
    fail(("gnuplot was stopped by a signal (%s): no picture drawn"):format(why))
  end
  if not ok then
    -- one line: gnuplot's own message repeats the script's line and marks
    -- it with a caret; its last line says what is wrong and where
    local last = ""
    for line in msg:gmatch("[^\n]+") do if line:find("%S") then last = line end end
    gp:keep()
    util.error(("%splot: gnuplot failed (script kept in %s): %s"):format(util.where(), path, last:gsub("^%s+", ""):sub(1, 500)),
      { script = path })
  end
  gp:remove()
  return msg
end

-- with_data(data, fn, ...) -> fn(...), the scratch data file removed
-- after it, unless gnuplot failed (the script it kept, named in the
-- message, reads it, to reproduce the failure): a Ctrl-C while gnuplot
-- drew, or any other error, left it in $TMPDIR, named nowhere.
local function with_data(data, fn, ...)
  local ok, res = pcall(fn, ...)
  if ok or not (type(res) == "table" and res.script) then data:remove() else data:keep() end
  if not ok then error(res, 0) end
  return res
end

local function terminal(kind, w, h)
  if kind == "svg" then
    return ("set terminal svg size %d,%d dynamic enhanced font %s background rgb 'white'"):format(w, h, P.quote(P.font))
  end
  return ("set terminal pngcairo size %d,%d enhanced font %s background rgb 'white'"):format(w, h, P.quote(P.font))
end

-- P.figure(out, body, o): draws `body` (gnuplot commands without terminal or
-- output) into out (a .png path, or a base name without extension) as PNG,
-- and as SVG too when o.svg is true. o.size = {w, h} in pixels.
-- Returns the list of files written.
function P.figure(out, body, o)
  check("plot.figure", "out", out, "name")
  check("plot.figure", "the gnuplot commands", body, "string")
  o = strict("plot.figure", o, { svg = "boolean", size = "size" })
  local base = out:gsub("%.png$", ""):gsub("%.svg$", "")
  local w, h = (o.size or {})[1] or 900, (o.size or {})[2] or 600
  local kinds = {}
  if out:match("%.svg$") then kinds = { "svg" } else kinds = { "png" } end
  if o.svg and kinds[1] == "png" then kinds[2] = "svg" end
  local parts, files, pending = {}, {}, {}
  for _, k in ipairs(kinds) do
    local file = base .. "." .. k
    files[#files + 1] = file
    pending[#pending + 1] = P.output(file)
    parts[#parts + 1] = terminal(k, w, h)
    parts[#parts + 1] = "set output " .. P.quote(pending[#pending].name)
    parts[#parts + 1] = body
    parts[#parts + 1] = "unset multiplot\nset output\nreset"
  end
  local ok, err = pcall(P.run, table.concat(parts, "\n") .. "\n")
  for _, o in ipairs(pending) do
    if ok then o:publish() else o:abort() end
  end
  if not ok then error(err, 0) end
  return files
end

-- The end of a complete picture: a PNG's IEND chunk, an SVG's closing tag,
-- a GIF's trailer (a full disk leaves a picture cut short).
local function complete(path, data)
  if #data == 0 then return false end
  if path:match("%.png$") then return data:sub(-12):find("IEND", 1, true) ~= nil end
  if path:match("%.svg$") then return data:sub(-64):find("</svg>", 1, true) ~= nil end
  if path:match("%.gif$") then return data:sub(-1) == ";" end
  return true
end

-- P.output(path) -> {name = what gnuplot should write, publish(), abort()}:
-- a picture goes to path.tmp and is renamed onto path only when gnuplot
-- succeeded and the file is complete; for a character device (/dev/null)
-- it goes to a scratch file, then through util.open's checked writes (a
-- write error is lost inside gnuplot: a picture to /dev/full exited 0);
-- a folder, FIFO or missing folder is refused first.
function P.output(path)
  local kind = util.check_output(path, "picture")
  local o = { path = path, name = path .. ".tmp" }
  if kind == "char" then o.device, o.scratch = true, scratch(path:match("%.%w+$")); o.name = o.scratch.path end
  if not o.device then -- held until the rename, as util.open's (src/io/tmplock.c)
    local made
    o.lock, made = require("activeshell.core").lock(o.name)
    if not o.lock then util.error(("plot: cannot write '%s': %s"):format(path, made), { path = path }) end
  end
  local function release(self) if self.lock then self.lock:release() end end
  function o.abort(self)
    if self.scratch then self.scratch:remove() else os.remove(self.name) end
    release(self)
  end
  function o.publish(self)
    local f = io.open(self.name, "rb")
    local data = f and f:read("a") or ""
    if f then f:close() end
    if not complete(self.path, data) then
      self:abort()
      util.error(("plot: cannot write '%s': gnuplot left it incomplete (%d bytes; is the disk full?)"):format(
        self.path, #data), { path = self.path })
    end
    if self.device then
      self.scratch:remove()
      return util.write_file(self.path, data, { what = "picture" })
    end
    local ok, err = os.rename(self.name, self.path)
    if not ok then
      self:abort()
      util.error(("plot: cannot rename onto '%s': %s"):format(self.path, err), { path = self.path })
    end
    release(self)
  end
  return o
end

-- ---- frames: the state of a shell for drawing ----

local topo_cache = {}

-- P.topology(s) -> {nv, ns, nphi, nrings, south, north, a, b, kind}
-- (1-based vertex ids), cached per network size.
function P.topology(s)
  check("plot.topology", "the shell", s, "shell")
  local key = ("%d:%d:%d"):format(s.nv, s.ns, s.nphi)
  if topo_cache[key] then return topo_cache[key] end
  local t = { nv = s.nv, ns = s.ns, nphi = s.nphi, ntheta = s.ntheta, nrings = s.nrings,
    south = s.south, north = s.north, a = {}, b = {}, kind = {} }
  local A, Bv, Kd = s.a, s.b, s.kind
  for i = 1, s.ns do t.a[i], t.b[i], t.kind[i] = A[i], Bv[i], Kd[i] end
  topo_cache[key] = t
  return t
end

-- Topology of the default-shaped globe with ntheta, nphi (for frames read
-- back from files).
function P.topology_of(ntheta, nphi)
  check("plot.topology_of", "ntheta", ntheta, "integer"); check("plot.topology_of", "nphi", nphi, "integer")
  local core = require "activeshell.core"
  return P.topology(core.globe { ntheta = ntheta, nphi = nphi })
end

-- P.capture(s [, extra]) -> frame {t, p, A, AR, x = flat positions,
-- st = string, one character per spring: '0' rest, '-' softened, '+'
-- stiffened; topo}. Fields of `extra` are copied into the frame.
function P.capture(s, extra)
  check("plot.capture", "the shell", s, "shell")
  check("plot.capture", "extra", extra, "table?")
  local x, X = {}, s.x
  for i = 1, s.nv do
    local v = X[i]
    x[3 * i - 2], x[3 * i - 1], x[3 * i] = v[1], v[2], v[3]
  end
  local st, K, K0 = {}, s.K, s.K0
  for i = 1, s.ns do
    local k, k0 = K[i], K0[i]
    st[i] = k < k0 and "-" or k > k0 and "+" or "0"
  end
  local fr = { t = s.t, p = s.pressure, A = s:area(), AR = s:aspect(), x = x, st = table.concat(st),
    topo = P.topology(s) }
  for k, v in pairs(extra or {}) do fr[k] = v end
  return fr
end

-- Frames file: a header line "frames ntheta nphi", then per frame a line
-- "frame t p A AR", a line of 3 nv positions and a line of spring states.
function P.frame_writer(path, s)
  check("plot.frame_writer", "the shell", s, "shell")
  local f = util.open(path, { what = "frames" })
  f:write(("frames %d %d\n"):format(s.ntheta, s.nphi))
  local w = { path = path, n = 0 }
  function w.add(self, fr)
    util.colon("frames:add", self, w)
    check("frames:add", "the frame", fr, "frame")
    f:write(("frame %.10g %.10g %.10g %.10g\n"):format(fr.t, fr.p, fr.A, fr.AR))
    local xs = {}
    for i = 1, #fr.x do xs[i] = ("%.6g"):format(fr.x[i]) end
    f:write(table.concat(xs, " "), "\n", fr.st, "\n")
    self.n = self.n + 1
  end
  function w.close(self)
    util.colon("frames:close", self, w)
    if not f then return end
    local ff = f
    f = nil
    ff:close()
  end
  function w.abort(self)
    util.colon("frames:abort", self, w)
    if f then f:abort(); f = nil end
  end
  return setmetatable(w, { __gc = function(self) self:abort() end })
end

-- P.read_frames(path) -> list of frames
function P.read_frames(path)
  util.check_input(path, "frames") -- a FIFO is refused, never opened
  local f = io.open(path)
  if not f then bad_file(path, ("cannot read frames '%s'"):format(path)) end
  local head = f:read("l") or ""
  local nt, np = head:match("^frames (%d+) (%d+)$")
  nt, np = math.tointeger(tonumber(nt)), math.tointeger(tonumber(np))
  if not nt or not np then f:close(); bad_file(path, ("'%s' is not a frames file (its first line is not \"frames NTHETA NPHI\")"):format(path)) end
  local made, topo = util.passed_on(pcall(P.topology_of, nt, np))
  if not made then f:close(); bad_file(path, ("frames '%s': no network of %d x %d: %s"):format(path, nt, np, tostring(topo))) end
  local out = {}
  -- a file cut short or changed by hand: one line naming the frame
  local function bad(why)
    f:close()
    bad_file(path, ("frames '%s': frame %d %s"):format(path, #out + 1, why))
  end
  while true do
    local l = f:read("l")
    if not l then break end
    local t, p, A, AR = l:match("^frame (%S+) (%S+) (%S+) (%S+)$")
    if not t then break end
    t, p, A, AR = tonumber(t), tonumber(p), tonumber(A), tonumber(AR)
    if not (t and p and A and AR) then bad("has a header that is not four numbers") end
    local xs, x = f:read("l"), {}
    if not xs then bad("is cut short") end
    for v in xs:gmatch("%S+") do
      x[#x + 1] = tonumber(v)
      if not x[#x] then bad(("has a position that is not a number (%q)"):format(v:sub(1, 20))) end
    end
    if #x ~= 3 * topo.nv then bad(("has %d coordinates, not 3 x %d"):format(#x, topo.nv)) end
    local st = f:read("l")
    if not st or #st ~= topo.ns or st:find("[^0+-]") then bad(("has no line of %d spring states (0, - or +)"):format(topo.ns)) end
    out[#out + 1] = { t = t, p = p, A = A, AR = AR, x = x, st = st, topo = topo }
  end
  f:close()
  return out
end

-- P.record_frames(s, path, period) -> writer; records a frame every
-- `period` of time (and now) into a frames file; w:close() (or w:remove())
-- after the run removes the hook and publishes the file.
function P.record_frames(s, path, period)
  check("plot.record_frames", "the shell", s, "shell")
  check("plot.record_frames", "period", period, "positive?")
  local w = P.frame_writer(path, s)
  w:add(P.capture(s))
  w.id = s:on("after_step", function(sh) w:add(P.capture(sh)) end, { period = period, name = "frames" })
  local close_file, abort_file = w.close, w.abort
  -- (a second signal's stop in the removal is raised once the file is
  -- closed: it was swallowed)
  local function unhook(self)
    local stop = self.id and util.tidy(s.remove, s, self.id)
    self.id = nil
    return stop
  end
  local function raise(stop) if stop then error(stop, 0) end end
  function w.close(self) util.colon("frames:close", self, w); local stop = unhook(self); close_file(self); raise(stop) end
  function w.abort(self) util.colon("frames:abort", self, w); local stop = unhook(self); abort_file(self); raise(stop) end
  w.remove = w.close
  return w
end

-- ---- wireframe drawing ----

local function camera(o)
  local e, a = math.rad(o.elev or 12), math.rad(o.az or 8)
  local c = { math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e) } -- towards the viewer
  local u = { -math.sin(a), math.cos(a), 0 }                                     -- screen right
  local v = { -math.sin(e) * math.cos(a), -math.sin(e) * math.sin(a), math.cos(e) } -- screen up
  return c, u, v
end

local function mix(hex, f)
  -- blend a colour with white (f = 0: colour, 1: white)
  local r, g, b = tonumber(hex:sub(2, 3), 16), tonumber(hex:sub(4, 5), 16), tonumber(hex:sub(6, 7), 16)
  local function m(c) return math.floor(c + (255 - c) * f + 0.5) end
  return ("#%02x%02x%02x"):format(m(r), m(g), m(b))
end

-- Quadrilaterals of the globe (from the latitudinal springs: ring j,
-- position k and ring j+1, position k), as vertex ids.
local function quads(topo)
  local q, nphi = {}, topo.nphi
  for j = 0, topo.nrings - 2 do
    for k = 1, nphi do
      local s1, s2 = j * nphi + k, (j + 1) * nphi + k
      q[#q + 1] = { topo.a[s1], topo.b[s1], topo.b[s2], topo.a[s2] }
    end
  end
  return q
end

-- P.wire(frame, datafile, o) -> gnuplot commands drawing the frame as one
-- 2D panel (the data go to datafile). Options: elev, az, title, key (true),
-- range ({umin, umax, vmin, vmax} in picture coordinates; default: fit),
-- triangulation (virtual triangles of the pressure forces, Figure S1),
-- marks (pole distance D and equatorial diameter 2R, Figure S3), label
-- (text under the shape; default t, p, A, D/2R), back (draw hidden springs,
-- default true).
local function project(fr, o)
  local topo, x = fr.topo, fr.x
  local c, u, v = camera(o)
  local n = topo.nv
  local cx, cy, cz = 0, 0, 0
  for i = 1, n do cx, cy, cz = cx + x[3 * i - 2], cy + x[3 * i - 1], cz + x[3 * i] end
  cx, cy, cz = cx / n, cy / n, cz / n
  local P2 = {}
  local umin, umax, vmin, vmax = math.huge, -math.huge, math.huge, -math.huge
  for i = 1, n do
    local px, py, pz = x[3 * i - 2] - cx, x[3 * i - 1] - cy, x[3 * i] - cz
    local a, b, d = px * u[1] + py * u[2] + pz * u[3], px * v[1] + py * v[2] + pz * v[3], px * c[1] + py * c[2] + pz * c[3]
    P2[i] = { a, b, d }
    umin, umax = math.min(umin, a), math.max(umax, a)
    vmin, vmax = math.min(vmin, b), math.max(vmax, b)
  end
  return P2, { umin, umax, vmin, vmax }
end

-- P.bounds(frames, o) -> {umin, umax, vmin, vmax}: the picture range that
-- holds every frame (a movie drawn at one scale).
function P.bounds(frames, o)
  check("plot.bounds", "frames", frames, "list")
  for i, fr in ipairs(frames) do check("plot.bounds", ("frame %d"):format(i), fr, "frame") end
  o = picture_options("plot.bounds", o, {})
  local b = { math.huge, -math.huge, math.huge, -math.huge }
  for _, fr in ipairs(frames) do
    local _, r = project(fr, o or {})
    b = { math.min(b[1], r[1]), math.max(b[2], r[2]), math.min(b[3], r[3]), math.max(b[4], r[4]) }
  end
  return b
end

-- The segments of the frame's springs (and, with o.triangulation, of the
-- virtual triangulation), by side and class: name -> lines, and the names
-- in the order first met.
local function wire_blocks(fr, P2, o)
  local topo = fr.topo
  local code = { ["0"] = "rest", ["-"] = "soft", ["+"] = "stiff" }
  local blocks = {} -- name -> list of lines
  local order = {}
  local function add(name, i, j)
    local bl = blocks[name]
    if not bl then bl = {}; blocks[name] = bl; order[#order + 1] = name end
    bl[#bl + 1] = ("%.5g %.5g\n%.5g %.5g\n"):format(P2[i][1], P2[i][2], P2[j][1], P2[j][2])
  end
  local back = o.back ~= false
  for s = 1, topo.ns do
    local a, b = topo.a[s], topo.b[s]
    local depth = P2[a][3] + P2[b][3]
    local cl = code[fr.st:sub(s, s)] or "rest"
    if depth >= 0 then add("front_" .. cl, a, b) elseif back then add("back_" .. cl, a, b) end
  end
  if o.triangulation then
    for _, q in ipairs(quads(topo)) do
      local mu, mv, md = 0, 0, 0
      for k = 1, 4 do mu, mv, md = mu + P2[q[k]][1], mv + P2[q[k]][2], md + P2[q[k]][3] end
      mu, mv, md = mu / 4, mv / 4, md / 4
      local name = md >= 0 and "front_virtual" or (back and "back_virtual")
      if name then
        for k = 1, 4 do
          local bl = blocks[name]
          if not bl then bl = {}; blocks[name] = bl; order[#order + 1] = name end
          bl[#bl + 1] = ("%.5g %.5g\n%.5g %.5g\n"):format(mu, mv, P2[q[k]][1], P2[q[k]][2])
        end
      end
    end
  end
  return blocks, order
end

-- The D and 2R arrows: pole to pole, and across the ring nearest the
-- equator, through the pair of opposite vertices most nearly in the
-- picture plane.
local function wire_marks(topo, P2)
  local marks = {}
  local sp, np_ = topo.south, topo.north
  marks[#marks + 1] = { P2[sp][1], P2[sp][2], P2[np_][1], P2[np_][2], "D" }
  local nphi, j = topo.nphi, topo.nrings // 2 -- ring index (0-based) nearest the equator
  local best, bi
  for k = 1, nphi // 2 do
    local i1, i2 = 2 + j * nphi + (k - 1), 2 + j * nphi + (k - 1 + nphi // 2)
    local d = math.abs(P2[i1][3]) + math.abs(P2[i2][3])
    if not best or d < best then best, bi = d, { i1, i2 } end
  end
  local i1, i2 = bi[1], bi[2]
  marks[#marks + 1] = { P2[i1][1], P2[i1][2], P2[i2][1], P2[i2][2], "2R" }
  return marks
end

-- The data file: one index block per class, back to front; returns the
-- names in the order written.
local function write_blocks(datafile, blocks)
  local f = util.open(datafile, { temp = true })
  local draw = {}
  local function emit(name)
    if not blocks[name] then return end
    f:write(table.concat(blocks[name], "\n"), "\n\n")
    draw[#draw + 1] = name
  end
  for _, cl in ipairs({ "virtual", "rest", "soft", "stiff" }) do emit("back_" .. cl) end
  for _, cl in ipairs({ "virtual", "rest", "soft", "stiff" }) do emit("front_" .. cl) end
  f:close()
  return draw
end

function P.wire(fr, datafile, o)
  check("plot.wire", "the frame", fr, "frame")
  check("plot.wire", "the data file", datafile, "string")
  o = picture_options("plot.wire", o, {})
  local P2, bb = project(fr, o)
  if o.range then bb = o.range end
  local umin, umax, vmin, vmax = bb[1], bb[2], bb[3], bb[4]
  local blocks = wire_blocks(fr, P2, o)
  local marks = o.marks and wire_marks(fr.topo, P2) or {}
  local draw = write_blocks(datafile, blocks)
  local cmds = {}
  local padu, padv = 0.06 * (umax - umin) + 0.5, 0.06 * (vmax - vmin) + 0.5
  -- a panel of a multiplot must not inherit the settings of the others
  cmds[#cmds + 1] = "set datafile separator whitespace; unset logscale; unset xlabel; unset ylabel; unset y2label"
  cmds[#cmds + 1] = "unset border; unset xtics; unset ytics; unset x2tics; unset y2tics; unset grid"
  cmds[#cmds + 1] = "unset label; unset arrow; unset object; unset format"
  cmds[#cmds + 1] = "set size ratio -1"
  local label = o.label
  if label == nil then
    label = ("t = %.6g,  p = %.6g\nA = %.5g,  D/2R = %.4g"):format(fr.t, fr.p, fr.A, fr.AR)
  end
  local head = (label and label ~= "") and 0.14 * (vmax - vmin) or 0
  cmds[#cmds + 1] = ("set xrange [%.5g:%.5g]; set yrange [%.5g:%.5g]"):format(umin - padu, umax + padu,
    vmin - padv - (o.key ~= false and 0.12 * (vmax - vmin) or 0), vmax + padv + head)
  cmds[#cmds + 1] = "set title " .. P.quote(o.title or "")
  if o.key ~= false then
    cmds[#cmds + 1] = "set key bottom center horizontal samplen 1.5 spacing 1 font " .. P.quote(P.font:gsub(",%d+$", ",10"))
  else
    cmds[#cmds + 1] = "unset key"
  end
  if label and label ~= "" then
    cmds[#cmds + 1] = ("set label 1 %s at graph 0.02, graph 0.98 left front font %s"):format(P.quote(label),
      P.quote(P.font:gsub(",%d+$", ",10")))
  end
  for i, m in ipairs(marks) do
    cmds[#cmds + 1] = ("set arrow %d from %.5g,%.5g to %.5g,%.5g heads size screen 0.012,20 lw 2.5 lc rgb '%s' front"):format(
      i, m[1], m[2], m[3], m[4], P.colors.mark)
    local mx, my = 0.3 * m[1] + 0.7 * m[3], 0.3 * m[2] + 0.7 * m[4]
    cmds[#cmds + 1] = ("set label %d %s at %.5g,%.5g offset 0.8,0.8 front textcolor rgb '%s' font %s"):format(
      10 + i, P.quote(m[5]), mx, my, P.colors.mark, P.quote(P.font:gsub(",%d+$", ",14")))
  end
  local clauses = {}
  local seen = {}
  for k, name in ipairs(draw) do
    local side, cl = name:match("^(%a+)_(%a+)$")
    local col = P.colors[cl]
    local lw = cl == "virtual" and 0.6 or (cl == "rest" and 1.2 or 1.8)
    if side == "back" then col = mix(col, 0.72); lw = lw * 0.7 end
    local title = "notitle"
    if side == "front" and not seen[cl] then
      seen[cl] = true
      title = "title " .. P.quote(cl == "virtual" and "virtual triangulation" or P.labels[cl])
    end
    local dt = cl == "virtual" and " dt 3" or ""
    clauses[#clauses + 1] = ("%s index %d with lines lw %.2f lc rgb '%s'%s %s"):format(
      k == 1 and P.quote(datafile) or "''", k - 1, lw, col, dt, title)
  end
  if #clauses == 0 then clauses[1] = "NaN notitle" end
  cmds[#cmds + 1] = "plot " .. table.concat(clauses, ", \\\n  ")
  return table.concat(cmds, "\n")
end

-- P.shape(frame_or_shell, out, o): one wireframe picture (PNG; SVG too
-- with o.svg). o.size = {w, h}; other options as P.wire. Returns files.
function P.shape(fr, out, o)
  if getmetatable(fr) == "activeshell.shell" then fr = P.capture(fr) end
  check("plot.shape", "the frame", fr, "frame")
  check("plot.shape", "out", out, "name")
  o = picture_options("plot.shape", o, { svg = "boolean", size = "size", keep_data = "name" })
  local data = scratch(".dat")
  local function draw()
    local files = P.figure(out, P.wire(fr, data.path, P.wire_part(o)), { svg = o.svg, size = o.size or { 700, 760 } })
    -- o.keep_data: a copy written as any output (its os.rename failed
    -- unsaid onto a folder or another file system, the scratch file left)
    if o.keep_data then util.write_file(o.keep_data, util.read_file(data.path), { what = "picture data" }) end
    return files
  end
  return with_data(data, draw)
end

-- s:snapshot(path [, o]) : the shell now, as P.shape.
function P.snapshot(s, path, o)
  check("s:snapshot", "the shell", s, "shell")
  check("s:snapshot", "path", path, "name")
  return P.shape(P.capture(s), path, o)
end

-- P.movie(frames, dir, o) -> {frames = n, gif = path|nil, mp4 = path|nil,
-- message = text}: draws every frame as dir/frame_NNNN.png in one gnuplot
-- process; joins them into OUT.mp4 with ffmpeg when it is installed, and
-- (o.gif ~= false) into an animated OUT.gif with gnuplot's gif terminal;
-- OUT is o.out, by default dir. o.fixed_range: one scale for all frames.
function P.movie(frames, dir, o)
  check("plot.movie", "frames", frames, "list")
  if #frames == 0 then util.misuse("plot.movie: no frames to draw") end
  for i, fr in ipairs(frames) do check("plot.movie", ("frame %d"):format(i), fr, "frame") end
  check("plot.movie", "dir", dir, "name")
  o = picture_options("plot.movie", o, { size = "size", fixed_range = "boolean", gif = "boolean", delay = "count",
    out = "name", fps = "positive" })
  util.mkdir_p(dir)
  for i = 1, math.huge do -- the frames of an older movie (numbered from 1)
    if not os.remove(("%s/frame_%04d.png"):format(dir, i)) then break end
  end
  local w, h = (o.size or {})[1] or 640, (o.size or {})[2] or 700
  local parts = { terminal("png", w, h) }
  local gif = {}
  local datas = {}
  -- with o.fixed_range one picture range for the whole movie, so the
  -- change of size is seen
  local range = o.fixed_range and P.bounds(frames, P.wire_part(o)) or nil
  for i, fr in ipairs(frames) do
    local data = ("%s/.frame_%04d.dat"):format(dir, i)
    datas[#datas + 1] = data
    local oo = P.wire_part(o)
    oo.range = range or o.range
    local body = P.wire(fr, data, oo)
    parts[#parts + 1] = ("set output %s\n%s\nset output"):format(P.quote(("%s/frame_%04d.png"):format(dir, i)), body)
    gif[#gif + 1] = body
  end
  P.run(table.concat(parts, "\n") .. "\n")
  local res = { frames = #frames, dir = dir }
  if o.gif ~= false then
    local delay = o.delay or 8
    local gpath = (o.out or dir) .. ".gif"
    local gout = P.output(gpath)
    local g = { ("set terminal gif animate delay %d loop 0 optimize size %d,%d enhanced font %s"):format(delay,
      math.floor(w * 0.75), math.floor(h * 0.75), P.quote(P.font:gsub(",%d+$", ",10"))),
      "set output " .. P.quote(gout.name) }
    for _, b in ipairs(gif) do g[#g + 1] = b end
    g[#g + 1] = "set output"
    local ok, err = pcall(P.run, table.concat(g, "\n") .. "\n")
    if not ok then gout:abort(); error(err, 0) end
    gout:publish()
    res.gif = gpath
  end
  for _, d in ipairs(datas) do os.remove(d) end
  local has_ffmpeg = util.has_command("ffmpeg")
  if has_ffmpeg then
    local mp4 = (o.out or dir) .. ".mp4"
    local ok = util.execute(("ffmpeg -loglevel error -y -framerate %d -i %s -pix_fmt yuv420p -vf 'scale=trunc(iw/2)*2:trunc(ih/2)*2' %s"):format(
      math.tointeger(o.fps or 12) or 12, util.quote(dir .. "/frame_%04d.png"), util.quote(mp4)))
    if ok then res.mp4 = mp4 end
    res.message = ok and ("movie: " .. mp4) or "movie: ffmpeg failed; frames kept in " .. dir
  else
    res.message = ("movie: ffmpeg is not installed, MP4 skipped (%d frames in %s/%s)"):format(#frames, dir,
      res.gif and (", animated GIF " .. res.gif) or "")
  end
  return res
end

-- ---- series ----

-- P.recorder(s [, o]) -> series {columns = {t = {...}, A = {...}, ...}, n}
-- recording s:observe() every o.period (default 1) of time; s:plot uses the
-- last recorder of s. recorder:stop() removes the hook.
local last_recorder = setmetatable({}, { __mode = "k" })
function P.recorder(s, o)
  check("plot.recorder", "the shell", s, "shell")
  o = strict("plot.recorder", o, { period = "positive" })
  local rec = { columns = {}, n = 0, names = {} }
  local function add(sh)
    local obs = sh:observe()
    if rec.n == 0 then
      for k, v in pairs(obs) do if type(v) == "number" then rec.columns[k] = {}; rec.names[#rec.names + 1] = k end end
      table.sort(rec.names)
    end
    rec.n = rec.n + 1
    for k, col in pairs(rec.columns) do col[rec.n] = obs[k] end
  end
  add(s)
  rec.id = s:on("after_step", function(sh) add(sh) end, { period = o.period or 1, name = "plot.recorder" })
  function rec.stop(self)
    util.colon("recorder:stop", self, rec)
    if self.id then s:remove(self.id); self.id = nil end
  end
  rec.remove = rec.stop -- the handle every installer returns
  last_recorder[s] = rec
  return rec
end

-- Reads a CSV (leading "#" comment lines skipped; header names, units in
-- [brackets] dropped) into columns.
function P.read_csv(path)
  util.check_input(path, "csv") -- a FIFO is refused, never opened
  local f = io.open(path)
  if not f then bad_file(path, ("cannot read csv '%s'"):format(path)) end
  local text = f:read("a") or ""
  f:close()
  -- the leading comment lines ("#"), then the records (a quoted field may
  -- span lines, and stays text)
  local at = 1
  while text:sub(at, at) == "#" do at = (text:find("\n", at, true) or #text) + 1 end
  local rows = util.csv_rows(text:sub(at))
  local names = {}
  for _, name in ipairs(rows[1] or {}) do names[#names + 1] = (name:gsub("%s*%[.*%]%s*$", "")) end
  local cols, n = {}, 0
  for _, nm in ipairs(names) do cols[nm] = {} end
  for r = 2, #rows do
    local row = rows[r]
    n = n + 1
    for i, cell in ipairs(row) do
      if names[i] then cols[names[i]][n] = (not row.quoted[i] and tonumber(cell)) or cell end
    end
  end
  return { columns = cols, n = n, names = names }
end

-- P.write_csv(path, columns, names): columns[name][i]; the file is written
-- to path.tmp and renamed.
function P.write_csv(path, cols, names)
  check("plot.write_csv", "columns", cols, "table")
  check("plot.write_csv", "names", names, "list")
  for _, nm in ipairs(names) do check("plot.write_csv", ("column %s"):format(tostring(nm)), cols[nm], "list?") end
  local n = 0
  for _, nm in ipairs(names) do n = math.max(n, #(cols[nm] or {})) end
  local rows = {}
  for i = 1, n do
    local row = {}
    for _, nm in ipairs(names) do row[nm] = (cols[nm] or {})[i] end
    rows[i] = row
  end
  require("activeshell.output").write_rows(path, rows, names)
end

local AXIS = { t = "time t", A = "area A", AR = "aspect ratio D/2R", V = "volume V", f_lat = "f_{ex} (latitudinal)",
  f_long = "f_{ex} (longitudinal)", asym = "ring radius spread", p = "pressure p", D = "pole distance D",
  R_eq = "equatorial radius R", vmax = "largest vertex speed", KE = "kinetic energy" }

-- The columns a series has, for a message: a CSV's in its header's order,
-- a table's sorted.
local function column_names(data)
  if type(data.names) == "table" and #data.names > 0 then return data.names end
  local names = {}
  for k in pairs(data.columns) do if type(k) == "string" then names[#names + 1] = k end end
  table.sort(names)
  return names
end

-- A column of the series that is not there, not a list, or holds no
-- number is refused in one line at the script's line: the name, where it
-- was looked for, the nearest name there and the columns there are
-- ("plot.series: no column 'Area' in csv 'run.csv' (did you mean 'A'? it
-- has t, p, A, V, AR)"). The name is a script's mistake (exit 2); a column
-- with nothing to draw is the data's (exit 1).
local function series_column(data, name, where, any_values)
  local names = column_names(data)
  local col = data.columns[name]
  if col == nil then
    -- a slip of spelling, else a column's meaning asked for by its word
    -- ("Area" for A, "time" for t, "aspect" for AR)
    local near = util.nearest(name, names)
    for _, k in ipairs(names) do
      local meaning = (AXIS[k] or ""):lower()
      if not near and #name >= 3 and meaning:find(name:lower(), 1, true) == 1 then near = k end
    end
    util.misuse("plot.series: no column '%s' in %s (%sit has %s)", util.printable(name), where,
      near and ("did you mean '%s'? "):format(near) or "", #names > 0 and table.concat(names, ", ") or "no columns")
  end
  if type(col) ~= "table" then
    util.misuse("plot.series: column '%s' of %s must be a list of numbers (got %s)", util.printable(name), where,
      util.describe(col))
  end
  if any_values then return col end -- (by=: text or numbers)
  local n, first = 0, nil
  for _, v in pairs(col) do
    if type(v) == "number" then n = n + 1 elseif first == nil then first = v end
  end
  if n == 0 then
    local why = first ~= nil and ("its values are not numbers (the first is %s)"):format(util.describe(first))
      or "it has no rows"
    util.error(("%splot.series: column '%s' of %s has nothing to draw: %s"):format(util.where(), util.printable(name),
      where, why))
  end
  return col
end

-- The y columns of an option (a name or a list of names), checked.
local function y_names(o, key, default)
  local v = o[key]
  if type(v) == "table" then
    for i, y in ipairs(v) do check("plot.series", ("%s[%d]"):format(key, i), y, "string") end
    return v
  end
  check("plot.series", key, v, "string?")
  return v and { v } or default
end

-- P.series{data = series | csv = path, x = "t", y = {names} | name,
-- y2 = {names} | name, by =, out =, title =, xlabel =, ylabel =, y2label =,
-- logy =, svg =, size =, with = "lines"}: one panel, one curve per
-- y column against the left axis and per y2 column against the right one
-- (its own scale and label: D/2R of about 1 beside an area of thousands);
-- with by = a column, one curve per y column and per value of that column
-- (a staircase's "up" and "down" branches). Returns the files written.
local SERIES_OPTIONS = { data = "table", csv = "name", x = "string", y = "any", y2 = "any", by = "string", out = "name",
  title = "string", xlabel = "string", ylabel = "string", y2label = "string", logy = "boolean",
  svg = "boolean", size = "size", with = "string", by_style = "string", colors = "list", key = "any" }

-- gnuplot's colour names (5.4's `show colornames`): a colors= entry is one
-- of them or "#rrggbb", checked here, so a slip is one line naming it
-- rather than gnuplot's error after the data were written
local COLOR_NAMES -- (made at its first use: no picture needs it but one with colors=)
local function color_names()
  if COLOR_NAMES then return COLOR_NAMES end
  COLOR_NAMES = {}
  for name in ([[white black dark-grey red web-green web-blue dark-magenta dark-cyan dark-orange dark-yellow royalblue
  goldenrod dark-spring-green purple steelblue dark-red dark-chartreuse orchid aquamarine brown yellow turquoise grey0
  grey10 grey20 grey30 grey40 grey50 grey60 grey70 grey grey80 grey90 grey100 light-red light-green light-blue
  light-magenta light-cyan light-goldenrod light-pink light-turquoise gold green dark-green spring-green forest-green
  sea-green blue dark-blue midnight-blue navy medium-blue skyblue cyan magenta dark-turquoise dark-pink coral
  light-coral orange-red salmon dark-salmon khaki dark-khaki dark-goldenrod beige olive orange violet dark-violet plum
  dark-plum dark-olivegreen orangered4 brown4 sienna4 orchid4 mediumpurple3 slateblue1 yellow4 sienna1 tan1
  sandybrown light-salmon pink khaki1 lemonchiffon bisque honeydew slategrey seagreen antiquewhite chartreuse
  greenyellow gray light-gray light-grey dark-gray slategray gray0 gray10 gray20 gray30 gray40 gray50 gray60 gray70
  gray80 gray90 gray100]]):gmatch("%S+") do COLOR_NAMES[#COLOR_NAMES + 1] = name; COLOR_NAMES[name] = true end
  return COLOR_NAMES
end

local function check_colors(colors, needed, what)
  local COLOR_NAMES = color_names()
  for i, c in ipairs(colors) do
    if type(c) ~= "string" or not (COLOR_NAMES[c] or c:match("^#%x%x%x%x%x%x$")) then
      local near = type(c) == "string" and util.nearest(c, COLOR_NAMES)
      util.misuse("plot.series: colors[%d] must be a gnuplot colour name or \"#rrggbb\" (got %s%s)", i, util.describe(c),
        near and ("; did you mean '%s'?"):format(near) or "")
    end
  end
  if #colors < needed then
    util.misuse("plot.series: colors has %d colour%s for %d %s: give one for each", #colors, #colors == 1 and "" or "s",
      needed, what)
  end
end

-- by=: each curve split into one per value of that column, the values in
-- the order they first come, and rows (1..n) sorted in place so that each
-- value's rows are together, in their order: no curve has a gap inside it
-- for gnuplot to join or break. Returns the curves and the by column.
local function split_by(data, by, where, curves, rows, n)
  local group = series_column(data, by, where, true)
  local values, first = {}, {}
  for i = 1, n do
    local v = group[i]
    if v ~= nil and not first[v] then first[v] = i; values[#values + 1] = v end
  end
  if #values == 0 then
    util.error(("%splot.series: column '%s' of %s has nothing to draw: it has no rows"):format(util.where(),
      util.printable(by), where))
  end
  local split = {}
  for ci, c in ipairs(curves) do
    for vi, v in ipairs(values) do
      split[#split + 1] = { name = c.name, col = c.col, right = c.right, value = v, column = ci, nth = vi }
    end
  end
  table.sort(rows, function(i, j)
    local gi, gj = first[group[i]] or math.huge, first[group[j]] or math.huge
    if gi ~= gj then return gi < gj end
    return i < j
  end)
  return split, group
end

-- key= as gnuplot's key command: nil the default (below the panel, none
-- for one curve), false none, true the default even for one curve, or a
-- place: "below", "above", "outside" (right of the panel), or inside it
-- by the words top, bottom, left, right, center ("top left", "bottom").
-- Below the panel it never hides a curve; one curve needs none, the y
-- label names it.
local function key_command(key, ncurves)
  -- a smaller font: gnuplot's estimate of the widths then fits two long
  -- entries, "aspect ratio D/2R (down) (right axis)", on a row
  local font = " font " .. P.quote(P.font:gsub(",%d+$", ",10"))
  if key == nil then return ncurves > 1 and "set key below horizontal" .. font or "unset key" end
  if key == false then return "unset key" end
  if key == true or key == "below" then return "set key below horizontal" .. font end
  if key == "above" then return "set key above horizontal" .. font end
  if key == "outside" then return "set key outside right top vertical" .. font end
  local function refuse()
    util.misuse("plot.series: key must be true, false, \"below\", \"above\", \"outside\" or a place inside the panel "
      .. "of the words top, bottom, left, right, center, such as \"top left\" (got %s)", util.describe(key))
  end
  if type(key) ~= "string" then refuse() end
  local h, v, words = nil, nil, 0 -- ("center" takes the place left unnamed, both when alone)
  for w in key:gmatch("%S+") do
    words = words + 1
    if w == "top" or w == "bottom" then
      if v then refuse() end
      v = w
    elseif w == "left" or w == "right" then
      if h then refuse() end
      h = w
    elseif w ~= "center" then refuse() end
  end
  if words == 0 or words > 2 then refuse() end
  return ("set key inside %s %s vertical opaque%s"):format(h or "center", v or "center", font)
end
-- gnuplot's enhanced text reads _ ^ { } @ & ~ as markup: a column's own
-- name ("A_up") is drawn as it is written, not as A with a subscript u
local function label_text(text, plain)
  return P.quote(text) .. ((plain and text:find("[_^{}@&~]")) and " noenhanced" or "")
end
-- (where: what the data are called in a message, s:plot's "the
-- recorder's series"; by default "csv 'PATH'" or "the data")
local function draw_series(o, where)
  check("plot.series", "its options", o, "table")
  check("plot.series", "where", where, "string?")
  strict("plot.series", o, SERIES_OPTIONS)
  -- the style goes into gnuplot's command unquoted: words and numbers
  -- only, so that it can never end the command (";") or call system()
  if o.with ~= nil and not o.with:match("^%a[%w%s%.]*$") then
    util.misuse("plot.series: with must be a gnuplot style of words and numbers, such as \"linespoints\" (got %s)", util.describe(o.with))
  end
  if o.by_style ~= nil and o.by_style ~= "color" and o.by_style ~= "dash" then
    util.misuse("plot.series: by_style must be \"color\" (a colour per curve) or \"dash\" (a colour per y column, "
      .. "a dash pattern per value of by) (got %s)", util.describe(o.by_style))
  end
  if o.by_style ~= nil and o.by == nil then
    util.misuse("plot.series: by_style needs by= (the column whose values split the rows into curves)")
  end
  local ys = y_names(o, "y", { "A" })
  local y2s = y_names(o, "y2", {})
  for _, y in ipairs(y2s) do
    for _, y1 in ipairs(ys) do
      if y == y1 then util.misuse("plot.series: column '%s' is in both y and y2: give it one axis", util.printable(y)) end
    end
  end
  if #ys + #y2s == 0 then util.misuse("plot.series: y and y2 name no column to draw") end
  if not o.data and not o.csv then util.misuse("plot.series: give data= (a series) or csv= (a file)") end
  local data = o.data
  if not data then
    local ok, read = pcall(P.read_csv, o.csv)
    if not ok then -- a missing or unreadable file: its message, at the script's line
      if util.is_error(read) then read.message = util.where() .. "plot.series: " .. util.reason(read) end
      error(read, 0)
    end
    data = read
  end
  where = where or (o.data and "the data" or ("csv '%s'"):format(o.csv))
  if type(data.columns) ~= "table" then
    util.misuse("plot.series: data must be a series {columns = {name = {numbers}}}, as plot.recorder or plot.read_csv give (it has no columns)")
  end
  local xname = o.x or "t"
  local xcol = series_column(data, xname, where)
  -- the curves: each y column, on its axis; with by=, one per value of
  -- that column too, in the order the values first come
  local curves, n = {}, #xcol
  for i, y in ipairs(ys) do curves[i] = { name = y, col = series_column(data, y, where) } end
  for _, y in ipairs(y2s) do curves[#curves + 1] = { name = y, col = series_column(data, y, where), right = true } end
  for _, c in ipairs(curves) do n = math.max(n, #c.col) end
  local rows, group = {}, nil -- the rows in drawing order; each row's value of by=
  for i = 1, n do rows[i] = i end
  if o.by then curves, group = split_by(data, o.by, where, curves, rows, n) end
  local cols, names = { x = {} }, { "x" }
  for k, i in ipairs(rows) do cols.x[k] = xcol[i] end
  for j, c in ipairs(curves) do
    local key = "y" .. j
    cols[key], names[j + 1] = {}, key
    for k, i in ipairs(rows) do
      if c.value == nil or group[i] == c.value then cols[key][k] = c.col[i] end
    end
  end
  local dat = scratch(".csv")
  P.write_csv(dat.path, cols, names)
  local function label(list)
    if #list ~= 1 then return '""' end
    return label_text(AXIS[list[1]] or list[1], not AXIS[list[1]])
  end
  -- the curves' colours and dashes: by default each its own colour
  -- (gnuplot's cycle); by_style="dash", a colour per y column and a dash
  -- pattern (and point type) per value of by; colors= names the colours
  local dash = o.by_style == "dash"
  if o.colors then check_colors(o.colors, dash and #ys + #y2s or #curves, dash and "y columns" or "curves") end
  local cmds = { "set datafile separator ','", key_command(o.key, #curves), "set grid",
    "set xlabel " .. (o.xlabel and P.quote(o.xlabel) or label({ xname })),
    "set ylabel " .. (o.ylabel and P.quote(o.ylabel) or label(ys)),
    "set title " .. P.quote(o.title or "") }
  if o.logy then cmds[#cmds + 1] = "set logscale y" end
  if #y2s > 0 then
    -- the right axis' own tics and label; the left one's tics no longer mirrored onto it
    cmds[#cmds + 1] = "set ytics nomirror; set y2tics; set y2label " .. (o.y2label and P.quote(o.y2label) or label(y2s))
  end
  local clauses = {}
  for j, c in ipairs(curves) do
    local text = (AXIS[c.name] or c.name) .. (c.value ~= nil and (" (" .. tostring(c.value) .. ")") or "")
      .. (c.right and " (right axis)" or "")
    local colour_of = dash and (c.column or j) or j
    local style = o.colors and (" lc rgb " .. P.quote(o.colors[colour_of])) or (dash and (" lc " .. colour_of) or "")
    if dash then style = style .. (" dt %d"):format(c.nth or 1) .. ((o.with or ""):find("points") and (" pt %d"):format(c.nth or 1) or "") end
    clauses[j] = ("%s using 1:%d%s with %s lw 2%s title %s"):format(j == 1 and P.quote(dat.path) or "''", j + 1,
      c.right and " axes x1y2" or "", o.with or "lines", style,
      label_text(text, not AXIS[c.name] or (c.value ~= nil and tostring(c.value):find("[_^{}@&~]"))))
  end
  cmds[#cmds + 1] = "plot " .. table.concat(clauses, ", ")
  return with_data(dat, P.figure, o.out or "series.png", table.concat(cmds, "\n"), { svg = o.svg, size = o.size })
end
P.series = draw_series

-- s:plot{...}: P.series of o.data, o.csv, or the last recorder of s.
function P.plot_method(s, o)
  check("s:plot", "the shell", s, "shell")
  o = strict("s:plot", o, SERIES_OPTIONS)
  local where
  if not o.data and not o.csv then
    o.data = last_recorder[s] or util.misuse("s:plot: no series (give data= or csv=, or start shell.plot.recorder(s))")
    where = "the recorder's series"
  end
  return draw_series(o, where)
end

-- Adds s:snapshot and s:plot to every shell.
function P.install(methods)
  check("plot.install", "methods", methods, "table")
  methods.snapshot = P.snapshot
  methods.plot = P.plot_method
end

return P
