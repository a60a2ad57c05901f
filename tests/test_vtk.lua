-- VTK output: s:write_vtk (XML PolyData), vtk.write_pvd and vtk.series.
-- Checks the files are well-formed XML (xmllint or python3), that every
-- array has the size VTK expects from the piece's counts, and that the
-- numbers are the shell's.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"

local tmp = T.tmpdir()
local read = T.read
local function exists(path) return read(path) ~= nil end
local function q(s) return "'" .. s:gsub("'", "'\\''") .. "'" end

-- well-formed XML, by whichever checker is installed
local checker
if os.execute("command -v xmllint >/dev/null 2>&1") then
  checker = function(p) return os.execute("xmllint --noout " .. q(p) .. " 2>/dev/null") end
elseif os.execute("command -v python3 >/dev/null 2>&1") then
  checker = function(p)
    return os.execute("python3 -c 'import sys, xml.dom.minidom as m; m.parse(sys.argv[1])' " .. q(p) .. " 2>/dev/null")
  end
end
local function wellformed(path, name)
  if not checker then
    print("ok " .. (T.n + 1) .. " - " .. name .. " # SKIP no xmllint or python3")
    T.n = T.n + 1
    return
  end
  T.ok(checker(path), name)
end

-- the sections and arrays of a .vtp, parsed with patterns (the layout is ours)
local function parse_vtp(text)
  local v = { arrays = {} }
  local piece = text:match("<Piece([^>]*)>")
  for k, n in (piece or ""):gmatch('(%w+)="(%d+)"') do v[k] = tonumber(n) end
  for _, sec in ipairs { "FieldData", "PointData", "CellData", "Points", "Lines", "Polys" } do
    local body = text:match("<" .. sec .. "[^>]*>(.-)</" .. sec .. ">") or ""
    local arrays = {}
    for attrs, data in body:gmatch("<DataArray([^>]*)>(.-)</DataArray>") do
      local a = { ncomp = tonumber(attrs:match('NumberOfComponents="(%d+)"') or "1"), type = attrs:match('type="(%w+)"') }
      for tok in data:gmatch("%S+") do a[#a + 1] = tonumber(tok) or tok end
      arrays[attrs:match('Name="([^"]*)"')] = a
    end
    v.arrays[sec] = arrays
  end
  return v
end

local function all(list, pred)
  for i = 1, #list do if not pred(list[i], i) then return false end end
  return true
end

-- ---- one snapshot of a deformed shell with a few excited springs
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.05
s:step(100)
local excited = { 3, 100, 500, 700 }
for _, i in ipairs(excited) do s.K[i] = 0.05 end
local path = tmp .. "/one.vtp"
local sp, fp = s:write_vtk(path, { format = "ascii" })
T.ok(sp == path and fp == tmp .. "/one_faces.vtp", "write_vtk returns the springs file and the faces file")
T.ok(exists(path) and exists(fp) and not exists(path .. ".tmp"), "write_vtk writes both files and no temporary is left")
wellformed(path, "springs snapshot is well-formed XML")
wellformed(fp, "faces snapshot is well-formed XML")
local text = read(path)
T.ok(text:find('<VTKFile type="PolyData"', 1, true) ~= nil, "VTKFile of type PolyData")
local v = parse_vtp(text)
T.ok(v.NumberOfPoints == 394 and v.NumberOfLines == 812 and v.NumberOfPolys == 0 and v.NumberOfVerts == 0
  and v.NumberOfStrips == 0, "springs piece: 394 points, 812 lines, no polys")

local P, C = v.arrays.Points.Points, v.arrays.CellData
T.ok(P and P.ncomp == 3 and #P == 3 * 394, "1182 point coordinates")
local maxdx = 0
for i = 1, 394 do
  local x, y, z = s:position(i)
  maxdx = math.max(maxdx, math.abs(P[3 * i - 2] - x), math.abs(P[3 * i - 1] - y), math.abs(P[3 * i] - z))
end
T.ok(maxdx < 1e-8, "points are the vertex positions")
local vel = v.arrays.PointData.velocity
T.ok(vel and vel.ncomp == 3 and #vel == 3 * 394 and all(vel, function(x) return type(x) == "number" end),
  "point data velocity: 394 vectors")
local vmax = 0
for i = 1, 394 do vmax = math.max(vmax, math.sqrt(vel[3 * i - 2] ^ 2 + vel[3 * i - 1] ^ 2 + vel[3 * i] ^ 2)) end
T.near(vmax, s:max_speed(), 1e-8, "velocity is the vertices' velocity")

local names = {}
for name in pairs(C) do names[#names + 1] = name end
table.sort(names)
T.ok(table.concat(names, " ") == "K K0 curvature kind state strain tension", "spring cell data: " .. table.concat(names, " "))
for _, name in ipairs(names) do
  T.ok(#C[name] == 812, "cell data " .. name .. " has one value per spring (812)")
end
T.ok(C.kind.type == "Int32" and C.state.type == "Int32" and C.K.type == "Float64", "array types")
local curv, strain, tension = s.curvature, s.strain, s.tension
T.ok(all(C.kind, function(k, i) return k == (s.kind[i] == "lat" and 0 or 1) end), "kind: 0 lat, 1 long")
T.ok(all(C.K, function(k, i) return k == s.K[i] end) and all(C.K0, function(k, i) return k == s.K0[i] end), "K and K0 per spring")
T.ok(all(C.curvature, function(c, i) return math.abs(c - curv[i]) <= 1e-9 * math.max(1, math.abs(c)) end),
  "curvature per spring")
T.ok(all(C.strain, function(e, i) return math.abs(e - strain[i]) <= 1e-9 end), "strain per spring")
T.ok(all(C.tension, function(e, i) return math.abs(e - tension[i]) <= 1e-9 * math.max(1, math.abs(e)) end), "tension per spring")
local nex = 0
for i = 1, 812 do nex = nex + C.state[i] end
T.ok(nex == #excited and C.state[3] == 1 and C.state[100] == 1 and C.state[1] == 0, "state marks K != K0")

-- topology: lines are the springs
local L = v.arrays.Lines
T.ok(#L.connectivity == 1624 and #L.offsets == 812 and L.offsets[812] == 1624, "lines: 812 two-point cells")
T.ok(all(L.connectivity, function(c, j)
  local i = (j + 1) // 2
  return c == (j % 2 == 1 and s.a[i] or s.b[i]) - 1
end), "line connectivity = spring ends (0-based)")
local F = v.arrays.FieldData
T.ok(F.TimeValue and F.TimeValue[1] == s.t and F.step[1] == 100, "field data TimeValue and step")

-- the faces file: polygons with face arrays only
local fv = parse_vtp(read(fp))
T.ok(fv.NumberOfPoints == 394 and fv.NumberOfLines == 0 and fv.NumberOfPolys == 420, "faces piece: 394 points, 420 polys")
T.ok(fv.NumberOfPoints - 812 + fv.NumberOfPolys == 2, "V - E + F = 2: a closed surface")
local FC = fv.arrays.CellData
names = {}
for name in pairs(FC) do names[#names + 1] = name end
table.sort(names)
T.ok(table.concat(names, " ") == "K_mean area excited_edges", "face cell data only: " .. table.concat(names, " "))
local fex, asum = 0, 0
for i = 1, 420 do fex = fex + FC.excited_edges[i]; asum = asum + FC.area[i] end
T.ok(fex == 2 * #excited, "each excited spring is an edge of two faces (face edges found)")
T.near(asum, s:area(), 1e-6 * s:area(), "the face areas sum to the network's area")
T.ok(all(FC.K_mean, function(k) return k > 0.05 - 1e-12 and k <= 1 + 1e-12 end), "K_mean is a mean of edge K")
local Pl = fv.arrays.Polys
T.ok(#Pl.connectivity == 364 * 4 + 56 * 3 and #Pl.offsets == 420 and Pl.offsets[420] == #Pl.connectivity,
  "polys: 364 quads and 56 triangles")
local edges = {}
for i = 1, 812 do
  local a, b = s.a[i] - 1, s.b[i] - 1
  edges[math.min(a, b) .. ":" .. math.max(a, b)] = true
end
local good, prev = true, 0
for c = 1, 420 do
  local off = Pl.offsets[c]
  local n = off - prev
  if n ~= (c <= 364 and 4 or 3) then good = false end
  for k = 1, n do
    local a, b = Pl.connectivity[prev + k], Pl.connectivity[prev + k % n + 1]
    if not (a >= 0 and a < 394) or not edges[math.min(a, b) .. ":" .. math.max(a, b)] then good = false end
  end
  prev = off
end
T.ok(good, "every polygon edge is a spring")

-- binary (the default): appended raw blocks, the same numbers bit for bit
local bp = tmp .. "/bin.vtp"
s:write_vtk(bp, { faces = false })
T.ok(not exists(tmp .. "/bin_faces.vtp"), "faces = false: the springs only")
local bt = read(bp)
local start = bt:find("<AppendedData encoding=\"raw\">%s*_")
local base = start and select(2, bt:find("<AppendedData encoding=\"raw\">%s*_")) + 1
local decoded, all_same = {}, true
for attrs in bt:gmatch("<DataArray([^>]*format=\"appended\"[^>]*)/>") do
  local name, ty, off = attrs:match('Name="([^"]*)"'), attrs:match('type="(%w+)"'), tonumber(attrs:match('offset="(%d+)"'))
  local bytes = string.unpack("<I8", bt, base + off)
  local fmt, size = ty == "Float64" and "<d" or "<i4", ty == "Float64" and 8 or 4
  local vals = {}
  for i = 0, bytes // size - 1 do vals[#vals + 1] = string.unpack(fmt, bt, base + off + 8 + i * size) end
  decoded[name] = vals
end
T.ok(base and bt:find('header_type="UInt64"', 1, true) and decoded.K and #decoded.K == 812 and #decoded.Points == 1182,
  "binary: appended blocks with UInt64 byte counts, K and Points decoded")
for i = 1, 812 do if decoded.K[i] ~= s.K[i] or decoded.kind[i] ~= (s.kind[i] == "lat" and 0 or 1) then all_same = false end end
for i = 1, 394 do
  local x, y, z = s:position(i)
  if decoded.Points[3 * i - 2] ~= x or decoded.Points[3 * i - 1] ~= y or decoded.Points[3 * i] ~= z then all_same = false end
end
T.ok(all_same, "binary: K, kind and the positions exactly")
T.ok(#bt < #text, ("binary smaller than ASCII here (%d vs %d bytes)"):format(#bt, #text))

-- VTK's own reader, when python3-vtk9 is installed
local vpy
for _, cand in ipairs { "/usr/bin/python3", "python3" } do
  if os.execute(cand .. " -c 'import vtk' >/dev/null 2>&1") then vpy = cand; break end
end
if vpy then
  local cmd = vpy .. [[ -c 'import sys, vtk
r = vtk.vtkXMLPolyDataReader(); r.SetFileName(sys.argv[1]); r.Update(); o = r.GetOutput()
k = o.GetCellData().GetArray("K")
print(o.GetNumberOfPoints(), o.GetNumberOfCells(), o.GetNumberOfLines(), k.GetNumberOfTuples() if k else -1)' ]]
  local got = io.popen(cmd .. q(bp) .. " 2>&1"):read("a")
  T.ok(got:match("^394 812 812 812") ~= nil, "VTK's reader: 394 points, the 812 springs as cells with K: " .. got)
else
  T.n = T.n + 1
  print(("ok %d - VTK's reader # SKIP python3-vtk9 not installed"):format(T.n))
end

-- errors are Lua errors naming the file; nothing is left behind
T.raises(function() s:write_vtk(tmp .. "/no/such/dir/x.vtp") end, "cannot write", "write_vtk to a missing folder")
T.raises(function() s:write_vtk() end, "string expected", "write_vtk without a path")
T.raises(function() shell.vtk.write_pvd(tmp .. "/x.pvd", { { t = "soon", file = "a.vtp" } }) end, "t must be a number",
  "write_pvd with a bad time")
T.raises(function() shell.vtk.write_pvd(tmp .. "/x.pvd", { { t = 0 } }) end, "file must be a string", "write_pvd without file")
T.raises(function() shell.vtk.write_pvd(tmp .. "/x.pvd", { { t = 0 / 0, file = "a" } }) end, "non-finite", "write_pvd NaN time")
T.ok(not exists(tmp .. "/x.pvd") and not exists(tmp .. "/x.pvd.tmp"), "failed write_pvd leaves no file")

-- file names are escaped in the .pvd
shell.vtk.write_pvd(tmp .. "/esc.pvd", { { t = 0, file = [[a&b<"c'.vtp]] }, { t = 1.5, file = "d.vtp" } })
wellformed(tmp .. "/esc.pvd", "pvd with & < \" ' in a file name is well-formed")
T.ok(read(tmp .. "/esc.pvd"):find('file="a&amp;b&lt;&quot;c&apos;.vtp"', 1, true) ~= nil, "file name escaped")

-- ---- a series during a run; the .pvd is valid after every snapshot
local r = shell.globe { dt = 1e-2 }
r.pressure = 0.05
local prefix = tmp .. "/run"
local ser = shell.vtk.series(r, prefix, 0.5)
local checks, bad = 0, 0
r:on("after_step", function(sh)
  local p = read(prefix .. ".pvd")
  local n = 0
  for _ in p:gmatch("<DataSet ") do n = n + 1 end
  checks = checks + 1
  if n ~= #ser.entries or not p:find("</VTKFile>%s*$") then bad = bad + 1 end
end, { every = 10 })
r:run { tmax = 2, steady = false }
T.ok(#ser.files == 5, ("five snapshots at t = 0, 0.5, ..., 2 (got %d)"):format(#ser.files))
T.ok(all(ser.times, function(t, i) return math.abs(t - 0.5 * (i - 1)) < 1.5e-2 end), "snapshot times one period apart")
T.ok(checks > 0 and bad == 0, "pvd complete whenever read during the run")
T.ok(all(ser.files, function(f) return exists(f) end), "every snapshot file exists")
T.ok(exists(prefix .. "_0000.vtp") and exists(prefix .. "_0004.vtp"), "files named prefix_NNNN.vtp")
wellformed(prefix .. ".pvd", "series pvd is well-formed XML")
T.ok(read(prefix .. "_0004.vtp"):find("</AppendedData>\n</VTKFile>\n$") ~= nil, "last snapshot (binary: raw blocks, not plain XML) is complete")
local pvd = read(prefix .. ".pvd")
local listed = {}
for ts, file in pvd:gmatch('<DataSet timestep="([^"]+)"[^>]- file="([^"]+)"') do listed[#listed + 1] = { tonumber(ts), file } end
T.ok(#listed == 10 and all(listed, function(e, i)
  local k = (i - 1) // 2
  return e[2] == ("run_%04d%s.vtp"):format(k, i % 2 == 0 and "_faces" or "") and e[1] == ser.times[k + 1]
end), "pvd lists every snapshot (springs, faces), relative to itself, with its time")
T.ok(select(2, pvd:gsub('part="1"', "")) == 5 and select(2, pvd:gsub('part="0"', "")) == 5, "springs are part 0, faces part 1")
T.ok(pvd:find('type="Collection"', 1, true) ~= nil, "pvd is a Collection")
local left = io.popen("ls " .. q(tmp) .. " | grep -c '\\.tmp$'"):read("l")
T.ok(left == "0", "no temporary files left")
ser:close()
r:run { duration = 1, steady = false }
T.ok(#ser.files == 5 and not exists(prefix .. "_0005.vtp"), "close() stops the series")

local n = 0
local ser2 = shell.vtk.series(r, tmp .. "/steps", { every = 20 })
r:step(60)
T.ok(#ser2.files == 4, "series with a trigger table {every = 20}: 1 + 3 snapshots")
ser2:close()

T.raises(function() shell.vtk.series(r, "") end, "prefix", "empty prefix")
T.raises(function() shell.vtk.series(r, tmp .. "/") end, "names a folder", "prefix that is a folder")
T.raises(function() shell.vtk.series(r, tmp .. "/x", -1) end, "positive", "negative period")
local made = shell.vtk.series(r, tmp .. "/new/deeper/x", 1)
made:close()
T.ok(exists(tmp .. "/new/deeper/x_0000.vtp") and exists(tmp .. "/new/deeper/x.pvd"), "series creates its folder")
T.raises(function() shell.vtk.series(r, path .. "/x", 1) end, "cannot make folder", "series below a file: a clear error")
T.raises(function() shell.vtk.series(r, tmp .. "/y", 1, { format = "xml" }) end, "format must be", "bad format")
local asc = shell.vtk.series(r, tmp .. "/asc", 1, { format = "ascii", faces = false })
asc:close()
T.ok(read(tmp .. "/asc_0000.vtp"):find('format="ascii"', 1, true) and not exists(tmp .. "/asc_0000_faces.vtp"),
  "series format = ascii, faces = false")

os.execute("rm -rf " .. q(tmp))
T.done()
