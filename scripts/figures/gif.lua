-- A small GIF reader (no library needed): the frames of an animated GIF,
-- each with its colour table and decoded pixel indices, so that a test can
-- check what a movie shows (tests/test_figures.lua). Loaded with dofile;
-- returns { read = function(path) -> frames | nil, err }.
local G = {}

local function lzw(data, min_size, npix)
  local clear, stop = 1 << min_size, (1 << min_size) + 1
  local dict, size, nextc, prev
  local function reset()
    dict = {}
    for i = 0, clear - 1 do dict[i] = { i } end
    size, nextc, prev = min_size + 1, clear + 2, nil
  end
  reset()
  local out, n = {}, 0
  local bitpos, nbits = 0, #data * 8
  while bitpos + size <= nbits and n < npix do
    local code = 0
    for b = 0, size - 1 do
      local p = bitpos + b
      if (data:byte((p >> 3) + 1) >> (p & 7)) & 1 == 1 then code = code | (1 << b) end
    end
    bitpos = bitpos + size
    if code == clear then
      reset()
    elseif code == stop then
      break
    else
      local entry
      if dict[code] then
        entry = dict[code]
      elseif prev and code == nextc then
        entry = { table.unpack(prev) }
        entry[#entry + 1] = prev[1]
      else
        return nil, "bad LZW code " .. code
      end
      for _, v in ipairs(entry) do n = n + 1; out[n] = v end
      if prev and nextc < 4096 then
        local e = { table.unpack(prev) }
        e[#e + 1] = entry[1]
        dict[nextc] = e
        nextc = nextc + 1
        if nextc == (1 << size) and size < 12 then size = size + 1 end
      end
      prev = entry
    end
  end
  return out
end

local function palette(s, pos, packed)
  local n = 1 << ((packed & 7) + 1)
  local pal = {}
  for i = 0, n - 1 do
    local r, g, b = s:byte(pos + 3 * i, pos + 3 * i + 2)
    pal[i] = { r, g, b }
  end
  return pal, pos + 3 * n
end

local function subblocks(s, pos)
  local parts = {}
  while true do
    local len = s:byte(pos)
    if not len then return nil, pos end
    pos = pos + 1
    if len == 0 then break end
    parts[#parts + 1] = s:sub(pos, pos + len - 1)
    pos = pos + len
  end
  return table.concat(parts), pos
end

-- frames: { w, h, left, top, pal (index -> {r, g, b}), px (1-based list of
-- indices, row by row), transparent (index or nil) }
-- o.only = k: decode the pixels of frame k only (the others have px = nil).
function G.read(path, o)
  o = o or {}
  local f = io.open(path, "rb")
  if not f then return nil, "cannot open " .. path end
  local s = f:read("a")
  f:close()
  if s:sub(1, 3) ~= "GIF" then return nil, path .. " is not a GIF" end
  local W, H, packed = string.unpack("<I2I2B", s, 7)
  local pos = 14
  local gpal
  if packed & 0x80 ~= 0 then gpal, pos = palette(s, pos, packed) end
  local frames, transparent = {}, nil
  while pos <= #s do
    local b = s:byte(pos)
    if b == 0x3B then break end
    if b == 0x21 then
      local label = s:byte(pos + 1)
      local data
      data, pos = subblocks(s, pos + 2)
      if not data then return nil, "truncated extension" end
      if label == 0xF9 and #data >= 4 then
        transparent = (data:byte(1) & 1 == 1) and data:byte(4) or nil
      end
    elseif b == 0x2C then
      local left, top, w, h, ip = string.unpack("<I2I2I2I2B", s, pos + 1)
      pos = pos + 10
      local pal = gpal
      if ip & 0x80 ~= 0 then pal, pos = palette(s, pos, ip) end
      local min_size = s:byte(pos)
      local data
      data, pos = subblocks(s, pos + 1)
      if not data then return nil, "truncated image data" end
      local px, err
      if not o.only or o.only == #frames + 1 then
        px, err = lzw(data, min_size, w * h)
        if not px then return nil, err end
      end
      frames[#frames + 1] = { w = w, h = h, left = left, top = top, pal = pal, px = px, transparent = transparent,
        screen = { W, H } }
      transparent = nil
    else
      return nil, ("unknown GIF block 0x%02x at byte %d"):format(b, pos)
    end
  end
  return frames
end

-- The number of drawn (not transparent) pixels of a frame whose colour is
-- not a grey: max - min of r, g, b above tol (default 40).
function G.coloured(fr, tol)
  tol = tol or 40
  local n = 0
  for _, i in ipairs(fr.px or {}) do
    if i ~= fr.transparent then
      local c = fr.pal[i]
      if c and math.max(c[1], c[2], c[3]) - math.min(c[1], c[2], c[3]) > tol then n = n + 1 end
    end
  end
  return n
end

return G
