-- Helpers of the chart scripts (scripts/chart_*.lua): CSV output, a
-- least-squares slope, and gnuplot drawing each chart as PNG and SVG.
-- Loaded with dofile by the scripts; `make chart` does not run it.
local L = {}
local util = require "activeshell.util"

L.dir = "figures/numerics"

L.mkdir = util.mkdir_p

-- rows: list of tables; cols: column names in order
function L.csv(path, cols, rows)
  require("activeshell.output").write_rows(path, rows, cols)
end

-- rows of a CSV written by L.csv, as tables keyed by column name; nil if
-- there is no such file (the charts' replot= and partial reruns)
function L.read_rows(path)
  if not util.is_file(path) then return nil end
  local csv = require("activeshell.plot").read_csv(path)
  local rows = {}
  for i = 1, csv.n do
    local r = {}
    for _, name in ipairs(csv.names) do r[name] = csv.columns[name][i] end
    rows[i] = r
  end
  return rows
end

-- slope of log y against log x over the pairs with both positive and finite
function L.slope(xs, ys)
  local n, mx, my = 0, 0, 0
  local lx, ly = {}, {}
  for i = 1, #xs do
    local x, y = xs[i], ys[i]
    if x and y and x > 0 and y > 0 and y < math.huge then
      n = n + 1
      lx[n], ly[n] = math.log(x), math.log(y)
      mx, my = mx + lx[n], my + ly[n]
    end
  end
  if n < 2 then return nil end
  mx, my = mx / n, my / n
  local sxy, sxx = 0, 0
  for i = 1, n do
    sxy = sxy + (lx[i] - mx) * (ly[i] - my)
    sxx = sxx + (lx[i] - mx) ^ 2
  end
  return sxy / sxx
end

-- One data block for gnuplot: rows of numbers, NaN-free.
function L.block(name, rows)
  local t = { ("$%s << EOD"):format(name) }
  for _, r in ipairs(rows) do
    local ok = true
    for _, v in ipairs(r) do ok = ok and v == v and v ~= math.huge and v ~= -math.huge end
    if ok then
      local s = {}
      for i, v in ipairs(r) do s[i] = ("%.10g"):format(v) end
      t[#t + 1] = table.concat(s, " ")
    end
  end
  t[#t + 1] = "EOD"
  return table.concat(t, "\n")
end

-- Writes base.gp from the data blocks and the plot commands, once for the
-- PNG and once for the SVG terminal. Returns true if gnuplot succeeded.
function L.gnuplot(base, blocks, body, size)
  size = size or { 1400, 500 }
  local gp = base .. ".gp"
  local gq = require("activeshell.plot").quote
  local f = util.open(gp)
  f:write(table.concat(blocks, "\n"), "\n")
  for _, term in ipairs {
    ("set terminal pngcairo size %d,%d font 'sans,10'\nset output %s"):format(size[1], size[2], gq(base .. ".png")),
    ("set terminal svg size %d,%d font 'sans,10'\nset output %s"):format(size[1], size[2], gq(base .. ".svg")),
  } do
    f:write(term, "\n", body, "\nunset multiplot\nset output\n")
  end
  f:close()
  local ok = os.execute("gnuplot " .. util.quote(gp))
  if ok then os.remove(gp) end
  return ok
end

L.colors = { exp = "#1f77b4", verlet = "#ff7f0e", euler = "#2ca02c", gjf = "#d62728", rk4 = "#9467bd",
  bs32 = "#8c564b", dopri5 = "#e377c2" }

return L
