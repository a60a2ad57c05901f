-- s.pole (src/core/pole.c): how the meridians turn through a pole. "circle" (the
-- default) is the main kernel's great circle; "ring" rewrites the 56 polar
-- longitudinal springs as theta_ring / l. Checked against a scalar
-- computation here from the positions.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"

local s = shell.globe { dt = 1e-2 }
s.pressure = 0.1
s:run { tmax = 30, steady = false }
-- an asymmetric shape, so that the two ends of a polar spring differ
math.randomseed(7)
local X = s.x
for i = 1, s.nv do
  local x = X[i]
  X[i] = { x[1] + 0.05 * (2 * math.random() - 1), x[2] + 0.05 * (2 * math.random() - 1), x[3] + 0.05 * (2 * math.random() - 1) }
end
T.ok(s.pole == "circle", "s.pole is circle by default")

local function unit(a, b)
  local p, q = s.x[a], s.x[b]
  local d = { q[1] - p[1], q[2] - p[2], q[3] - p[3] }
  local L = math.sqrt(d[1] ^ 2 + d[2] ^ 2 + d[3] ^ 2)
  return { d[1] / L, d[2] / L, d[3] / L }, L
end
local function angle(t0, t1, exact)
  local c = math.sqrt((t1[1] - t0[1]) ^ 2 + (t1[2] - t0[2]) ^ 2 + (t1[3] - t0[3]) ^ 2)
  return exact and 2 * math.asin(math.min(c / 2, 1)) or c
end
local nth = s.ntheta
local function is_polar(i) return s.kind[i] == "long" and (s.index[i] == 1 or s.index[i] == nth) end
local by = {}
for i = 1, s.ns do if s.kind[i] == "long" then by[s.circle[i] .. ":" .. s.index[i]] = i end end
local function other(i, v) return s.a[i] == v and s.b[i] or s.a[i] end

local before = {}
for i = 1, s.ns do before[i] = s.curvature[i] end
for _, angle_name in ipairs { "exact", "chord" } do
  s.angle = angle_name
  s.pole = "circle"
  local circ = {}
  for i = 1, s.ns do circ[i] = s.curvature[i] end
  s.pole = "ring"
  T.ok(s.pole == "ring", "s.pole reads back")
  local worst, npolar, same, moved = 0, 0, true, 0
  for i = 1, s.ns do
    local c = s.curvature[i]
    if is_polar(i) then
      npolar = npolar + 1
      local south = s.index[i] == 1
      local pole = south and s.south or s.north
      local ring = other(i, pole)
      local nb = by[s.circle[i] .. ":" .. (south and 2 or nth - 1)]
      local t0, L = unit(pole, ring)
      local t1 = unit(ring, other(nb, ring))
      local ref = angle(t0, t1, angle_name == "exact") / L
      worst = math.max(worst, math.abs(c - ref) / ref)
      if c ~= circ[i] then moved = moved + 1 end
    elseif c ~= circ[i] then
      same = false
    end
  end
  T.ok(npolar == 2 * s.nphi, ("%d polar longitudinal springs"):format(npolar))
  T.ok(worst < 1e-12, ("angle=%s: the polar springs are theta_ring / l (largest relative difference %.1e)"):format(angle_name, worst))
  T.ok(moved == npolar, ("angle=%s: ring differs from circle at all %d polar springs of the distorted shell"):format(angle_name, moved))
  T.ok(same, ("angle=%s: every other spring keeps the main kernel's curvature, bit for bit"):format(angle_name))
end
s.angle = "exact"
s.pole = "circle"
local back = true
for i = 1, s.ns do if s.curvature[i] ~= before[i] then back = false end end
T.ok(back, "s.pole = circle restores the default curvature")
T.raises(function() s.pole = "axis" end, 'pole must be "circle" or "ring"', "an unknown pole definition is refused")
T.raises(function() s.pole = 1 end, 'pole must be "circle" or "ring"', "a number is refused")
T.done()
