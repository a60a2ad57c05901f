-- s:export(path): the state as NPZ. The archive's layout is checked here
-- (zip members, stored, .npy headers); numpy (python3-numpy) reads it
-- back and every value must be the shell's, bit for bit; without numpy
-- that part is skipped with a message.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"

local tmp = T.tmpdir()
local read = T.read
local function q(s) return "'" .. s:gsub("'", "'\\''") .. "'" end

local s = shell.globe { dt = 1e-2 }
s.pressure = 0.05
s:step(150)
s.K[7] = 0.05
local path = tmp .. "/state.npz"
T.ok(s:export(path) == path and read(path) and not read(path .. ".tmp"), "export writes the file, no temporary left")

local z = read(path)
local names = {}
local pos = 1
while z:sub(pos, pos + 3) == "PK\3\4" do
  local method, _, _, crc, csize, usize, nl, el = string.unpack("<I2 I2 I2 I4 I4 I4 I2 I2", z, pos + 8)
  local name = z:sub(pos + 30, pos + 29 + nl)
  local data = pos + 30 + nl + el
  local hlen = string.unpack("<I2", z, data + 8)
  names[#names + 1] = { name = name, method = method, csize = csize, usize = usize,
    magic = z:sub(data, data + 7), header = z:sub(data + 10, data + 9 + hlen), hlen = hlen }
  pos = data + csize
end
local list = {}
for i, m in ipairs(names) do list[i] = m.name end
T.ok(table.concat(list, " ") == "x.npy v.npy springs.npy K.npy K0.npy l0.npy kind.npy t.npy pressure.npy step.npy",
  "members: " .. table.concat(list, " "))
local good = true
for _, m in ipairs(names) do
  good = good and m.method == 0 and m.csize == m.usize and m.magic == "\x93NUMPY\1\0" and (10 + m.hlen) % 64 == 0
    and m.header:sub(-1) == "\n"
end
T.ok(good, "stored members; .npy 1.0 headers padded to 64 bytes")
T.ok(names[1].header:find("'descr': '<f8', 'fortran_order': False, 'shape': (394, 3)", 1, true) ~= nil
  and names[3].header:find("'<i4'", 1, true) and names[3].header:find("(812, 2)", 1, true)
  and names[8].header:find("'shape': ()", 1, true) ~= nil, "dtypes and shapes in the headers")
T.ok(z:find("PK\5\6", 1, true) ~= nil and z:find("PK\1\2", 1, true) ~= nil, "central directory and its end record")

T.raises(function() s:export(tmp .. "/no/such/dir/x.npz") end, "cannot write", "export into a missing folder")
T.raises(function() s:export() end, "string expected", "export without a path")
T.ok(not read(tmp .. "/no/such/dir/x.npz.tmp"), "a failed export leaves nothing")

-- numpy reads it back: every value printed with repr (exact) and compared
local py
for _, cand in ipairs { "/usr/bin/python3", "python3" } do
  if os.execute(cand .. " -c 'import numpy' >/dev/null 2>&1") then py = cand; break end
end
if not py then
  T.n = T.n + 1
  print(("ok %d - numpy reads the NPZ back # SKIP python3-numpy not installed (apt-get install python3-numpy)"):format(T.n))
else
  local script = tmp .. "/read.py"
  local f = assert(io.open(script, "w"))
  f:write([[
import sys, numpy as np
d = np.load(sys.argv[1])
for k in d.files:
    a = d[k]
    print(k, a.dtype.str, "x".join(map(str, a.shape)) or "-", " ".join(repr(float(v)) if a.dtype.kind == "f" else str(int(v)) for v in a.ravel()))
]])
  f:close()
  local out = io.popen(py .. " " .. q(script) .. " " .. q(path) .. " 2>&1")
  local got = {}
  for line in out:lines() do
    local k, dtype, shape, vals = line:match("^(%S+) (%S+) (%S+) ?(.*)$")
    if k then
      local v = {}
      for tok in vals:gmatch("%S+") do v[#v + 1] = tonumber(tok) end
      got[k] = { dtype = dtype, shape = shape, v = v }
    else io.stderr:write(line, "\n") end
  end
  out:close()
  local function same(name, n, value)
    local g = got[name]
    if not g or #g.v ~= n then return false end
    for i = 1, n do if g.v[i] ~= value(i) then return false end end
    return true
  end
  T.ok(got.x and got.x.shape == "394x3" and same("x", 3 * 394, function(i)
    return select((i - 1) % 3 + 1, s:position((i - 1) // 3 + 1)) end), "numpy: x is the positions, bit for bit")
  local vel = s.v
  T.ok(got.v and same("v", 3 * 394, function(i) return vel[(i - 1) // 3 + 1][(i - 1) % 3 + 1] end), "numpy: v is the velocities")
  T.ok(got.springs and got.springs.dtype == "<i4" and got.springs.shape == "812x2" and same("springs", 2 * 812, function(i)
    local k = (i - 1) // 2 + 1
    return (i % 2 == 1 and s.a[k] or s.b[k]) - 1 end), "numpy: springs are the ends (0-based)")
  T.ok(same("K", 812, function(i) return s.K[i] end) and got.K.v[7] == 0.05, "numpy: K (with the changed spring)")
  T.ok(same("K0", 812, function(i) return s.K0[i] end) and same("l0", 812, function(i) return s.l0[i] end), "numpy: K0 and l0")
  T.ok(same("kind", 812, function(i) return s.kind[i] == "lat" and 0 or 1 end), "numpy: kind 0 lat, 1 long")
  T.ok(got.t and got.t.shape == "-" and got.t.v[1] == s.t and got.pressure.v[1] == 0.05 and got.step.v[1] == 150,
    "numpy: scalars t, pressure, step")
end

os.execute("rm -rf " .. q(tmp))
T.done()
