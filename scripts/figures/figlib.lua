-- Figure builders of the paper's figure types (gnuplot, through
-- activeshell.plot): time series of A and D/2R, steady state against
-- pressure with the transitions marked and shapes below, fractions of
-- excited springs, curvature spectra. Each writes PNG and SVG and the CSV
-- of what it draws. Loaded with dofile by the figure scripts.
local shell = require "activeshell"
local util = require "activeshell.util"
local Q = util.quote -- POSIX single quotes: no path reaches a shell unquoted
local plot = shell.plot
local F = {}

local q = plot.quote
F.units = {
  t = "time t (simulation units)",
  A = "area A (simulation units)",
  AR = "aspect ratio D/2R",
  p = "pressure p (simulation units)",
  chi = "curvature {/Symbol c}_i (1/length, simulation units)",
  f = "fraction of excited springs f_{ex}",
}
F.colors = { "#000000", "#d62728", "#1f5fbf", "#2ca02c", "#9467bd", "#8c564b" }
F.green = "#2ca02c"

-- A tick step of about n intervals over [lo, hi]: 1, 2 or 5 times a power of ten.
local function tick_step(lo, hi, n)
  local raw = (hi - lo) / (n or 5)
  local e = 10 ^ math.floor(math.log(raw, 10))
  for _, m in ipairs { 1, 2, 5, 10 } do if m * e >= raw then return m * e end end
  return 10 * e
end
F.tick_step = tick_step
-- A range holding every value with a margin (the curves never touch the axes).
local function padded(lo, hi, f)
  local d = hi - lo
  if d <= 0 then d = math.abs(hi) * 0.1 + 1e-12 end
  return lo - (f or 0.06) * d, hi + (f or 0.06) * d
end

local function fmtp(p) return (("%.6f"):format(p):gsub("0+$", ""):gsub("%.$", "")) end
F.fmtp = fmtp

local write_file = require("activeshell.util").write_file

-- Joins CSV time series of several runs into one CSV (columns
-- <label>_t, <label>_A, <label>_AR, ...) written next to the figure.
local function join_series(out_csv, runs, keys)
  local cols, names = {}, {}
  for _, r in ipairs(runs) do
    local d = plot.read_csv(r.csv)
    for _, k in ipairs(keys) do
      local name = r.tag .. "_" .. k
      cols[name] = d.columns[k]
      names[#names + 1] = name
    end
  end
  plot.write_csv(out_csv, cols, names)
  return names
end

-- F.timeseries{out=, title=, runs = {{csv=, label=, tag=}}, t_on=500,
-- layout = "side" | "stacked"}: (a) A(t) and (b) D/2R(t), one curve per run.
function F.timeseries(o)
  local keys = { "t", "A", "AR", "f_lat", "f_long", "asym" }
  local csv = o.out .. ".csv"
  join_series(csv, o.runs, keys)
  local nk = #keys
  -- the key under each panel, never over a curve
  local cmds = { "set datafile separator ','", "set grid", "set key below horizontal height 1",
    ("set multiplot layout 1,2 title %s"):format(q(o.title or "")) }
  local function panel(letter, col, ylabel, logy)
    cmds[#cmds + 1] = ("set title %s"):format(q("(" .. letter .. ")"))
    cmds[#cmds + 1] = "set xlabel " .. q(F.units.t)
    cmds[#cmds + 1] = "set ylabel " .. q(ylabel)
    cmds[#cmds + 1] = logy and "set logscale y" or "unset logscale y"
    if o.t_on then cmds[#cmds + 1] = ("set arrow 1 from %g, graph 0 to %g, graph 1 nohead dt 2 lc rgb '#888888'"):format(o.t_on, o.t_on) end
    local cl = {}
    for i, r in ipairs(o.runs) do
      cl[i] = ("%s using %d:%d with lines lw 2 lc rgb '%s' title %s"):format(i == 1 and q(csv) or "''",
        (i - 1) * nk + 1, (i - 1) * nk + col, r.color or F.colors[i], q(r.label))
    end
    cmds[#cmds + 1] = "plot " .. table.concat(cl, ", ")
  end
  panel("a", 2, F.units.A, o.logy)
  panel("b", 3, F.units.AR, false)
  cmds[#cmds + 1] = "unset multiplot"
  return plot.figure(o.out .. ".png", table.concat(cmds, "\n"), { svg = true, size = o.size or { 1300, 520 } })
end

-- F.timeseries3{out=, title=, runs={{csv=, label=, tag=}}}: one panel per
-- run with A (left axis) and D/2R (right axis) against time (Figure 9).
function F.timeseries3(o)
  local keys = { "t", "A", "AR", "f_lat", "f_long", "asym" }
  local csv = o.out .. ".csv"
  join_series(csv, o.runs, keys)
  local nk = #keys
  local n = #o.runs
  local cmds = { "set datafile separator ','", "set grid",
    ("set multiplot layout 1,%d title %s"):format(n, q(o.title or "")),
    "set ytics nomirror", "set y2tics", "set key below horizontal height 1" }
  for i, r in ipairs(o.runs) do
    -- ranges from the data with margins (a dip at the start stays inside),
    -- x ticks about 5 apart so their labels never run together
    local d = plot.read_csv(r.csv).columns
    local function span(col)
      local lo, hi = math.huge, -math.huge
      for _, v in ipairs(col) do
        v = tonumber(v)
        if v then lo, hi = math.min(lo, v), math.max(hi, v) end
      end
      return lo, hi
    end
    local t0, t1 = span(d.t)
    local a0, a1 = padded(span(d.A))
    local r0, r1 = padded(span(d.AR))
    cmds[#cmds + 1] = ("set xrange [%.10g:%.10g]; set xtics %.10g"):format(t0, t1, tick_step(t0, t1, 4))
    cmds[#cmds + 1] = ("set yrange [%.10g:%.10g]; set y2range [%.10g:%.10g]"):format(a0, a1, r0, r1)
    cmds[#cmds + 1] = ("set title %s"):format(q(("(%s) %s"):format(string.char(96 + i), r.label)))
    cmds[#cmds + 1] = "set xlabel " .. q(F.units.t)
    cmds[#cmds + 1] = "set ylabel " .. q(F.units.A)
    cmds[#cmds + 1] = "set y2label " .. q(F.units.AR) .. " textcolor rgb '#d62728'"
    cmds[#cmds + 1] = ("plot %s using %d:%d axes x1y1 with lines lw 2 lc rgb '#000000' title 'A', '' using %d:%d axes x1y2 with lines lw 2 lc rgb '#d62728' title 'D/2R'"):format(
      q(csv), (i - 1) * nk + 1, (i - 1) * nk + 2, (i - 1) * nk + 1, (i - 1) * nk + 3)
  end
  cmds[#cmds + 1] = "unset multiplot"
  return plot.figure(o.out .. ".png", table.concat(cmds, "\n"), { svg = true, size = o.size or { 1500, 500 } })
end

-- F.sweep{out=, title=, rows=, pcs = {{p=, label=}}, inset = {lo, hi},
-- shapes = {{frame=, title=}}}: steady A (black dots, left axis) and
-- D/2R (red squares, right axis) against p; green dashed lines at the
-- transitions; optional inset over [lo, hi]; shapes drawn below.
function F.sweep(o)
  local csv = o.out .. ".csv"
  local rows = {}
  for i, r in ipairs(o.rows) do rows[i] = r end
  table.sort(rows, function(x, y) return x.p < y.p end)
  shell.sweep.write_csv(csv, rows, { "p", "A", "AR", "f_lat", "f_long", "soft_lat", "soft_long", "asym", "asym_max",
    "status", "t_steady", "dt", "angle", "chatter" })
  local cmds = { "set datafile separator ','" }
  local nshape = o.shapes and #o.shapes or 0
  local top = nshape > 0 and 0.58 or 1.0
  cmds[#cmds + 1] = ("set multiplot title %s"):format(q(o.title or ""))
  local function main_plot(xr, small)
    cmds[#cmds + 1] = "set grid"
    cmds[#cmds + 1] = "set ytics nomirror; set y2tics; set xtics nomirror"
    cmds[#cmds + 1] = (o.logA and not small) and "set logscale y" or "unset logscale y"
    if xr then cmds[#cmds + 1] = ("set xrange [%g:%g]"):format(xr[1], xr[2]) else cmds[#cmds + 1] = "set autoscale x" end
    -- o.yrange, o.y2range: room above the data of the main plot for the inset
    if not small and o.yrange then cmds[#cmds + 1] = ("set yrange [%g:%g]"):format(o.yrange[1], o.yrange[2]) else cmds[#cmds + 1] = "set autoscale y" end
    if not small and o.y2range then cmds[#cmds + 1] = ("set y2range [%g:%g]"):format(o.y2range[1], o.y2range[2]) else cmds[#cmds + 1] = "set autoscale y2" end
    cmds[#cmds + 1] = (small and o.inset_xtics) and ("set xtics %g"):format(o.inset_xtics) or "set xtics autofreq"
    if small then
      cmds[#cmds + 1] = "unset xlabel; unset ylabel; unset y2label; unset key; unset title"
    else
      cmds[#cmds + 1] = "set xlabel " .. q(F.units.p)
      cmds[#cmds + 1] = "set ylabel " .. q(F.units.A)
      cmds[#cmds + 1] = "set y2label " .. q(F.units.AR) .. " textcolor rgb '#d62728'"
      cmds[#cmds + 1] = "set key " .. (o.key or "outside top center horizontal maxrows 1") .. " box opaque"
      cmds[#cmds + 1] = "unset title"
    end
    cmds[#cmds + 1] = "unset arrow; unset label"
    for i, pc in ipairs(o.pcs or {}) do
      if not xr or (pc.p >= xr[1] and pc.p <= xr[2]) then
        cmds[#cmds + 1] = ("set arrow %d from %.8g, graph 0 to %.8g, graph 1 nohead dt 2 lw 2 lc rgb '%s' back"):format(
          i, pc.p, pc.p, F.green)
        if not small then
          cmds[#cmds + 1] = ("set label %d %s at %.8g, graph %.2f left offset 0.4,0 front textcolor rgb '%s' font %s"):format(
            i, q(pc.short or pc.label), pc.p, i % 2 == 1 and 0.04 or 0.10, F.green, q(plot.font:gsub(",%d+$", ",10")))
        end
      end
    end
    local filter = xr and ("($1>=%g && $1<=%g ? $%%d : NaN)"):format(xr[1], xr[2]) or "$%d"
    local c2, c3 = filter:format(2), filter:format(3)
    local pcl = ""
    if not small and o.pcs and #o.pcs > 0 then
      pcl = (", NaN with lines dt 2 lw 2 lc rgb '%s' title 'transitions (bisection)'"):format(F.green)
    end
    cmds[#cmds + 1] = ("plot %s using 1:(%s) axes x1y1 with points pt 7 ps %s lc rgb '#000000' title 'A', '' using 1:(%s) axes x1y2 with points pt 5 ps %s lc rgb '#d62728' title 'D/2R'%s"):format(
      q(csv), c2, small and "0.8" or "1.2", c3, small and "0.8" or "1.1", pcl)
  end
  cmds[#cmds + 1] = ("set origin 0,%g; set size 1,%g"):format(1 - top, top - 0.04)
  cmds[#cmds + 1] = "set lmargin 12; set rmargin 12"
  main_plot(o.xrange, false)
  if o.inset then
    cmds[#cmds + 1] = ("set origin %g,%g; set size %g,%g"):format(o.inset_at and o.inset_at[1] or 0.38,
      (1 - top) + top * (o.inset_at and o.inset_at[2] or 0.35), o.inset_size and o.inset_size[1] or 0.36,
      top * (o.inset_size and o.inset_size[2] or 0.45))
    cmds[#cmds + 1] = "set lmargin 8; set rmargin 8"
    cmds[#cmds + 1] = "set object 1 rectangle from graph 0,0 to graph 1,1 behind fc rgb 'white' fs solid 1.0 border lc rgb '#888888'"
    main_plot(o.inset, true)
    cmds[#cmds + 1] = "unset object 1"
  end
  cmds[#cmds + 1] = "unset lmargin; unset rmargin; unset y2tics; unset y2label; set ytics mirror"
  -- the shapes' data: a folder of the program's own, removed by an error
  -- or a stop too (beside o.out, they stayed)
  local scratch <close> = util.temp_dir()
  for i, sh in ipairs(o.shapes or {}) do
    local data = ("%s/shape%d.dat"):format(scratch.path, i)
    cmds[#cmds + 1] = ("set origin %g,0; set size %g,%g"):format((i - 1) / nshape, 1 / nshape, 1 - top - 0.01)
    cmds[#cmds + 1] = plot.wire(sh.frame, data, { title = sh.title, key = i == 1, label = sh.label })
  end
  cmds[#cmds + 1] = "unset multiplot"
  local files = plot.figure(o.out .. ".png", table.concat(cmds, "\n"), { svg = true,
    size = o.size or { 1100, nshape > 0 and 1050 or 620 } })
  return files
end

-- F.fractions{out=, title=, rows=, pcs=}: f_lat and f_long against p.
function F.fractions(o)
  local csv = o.out .. ".csv"
  local rows = {}
  for i, r in ipairs(o.rows) do rows[i] = r end
  table.sort(rows, function(x, y) return x.p < y.p end)
  shell.sweep.write_csv(csv, rows, { "p", "f_lat", "f_long", "A", "AR", "dt", "angle" })
  -- the lines join neighbouring pressures only where no transition lies
  -- between them (a blank line breaks a gnuplot line)
  local scratch <close> = util.temp_file(".dat") -- removed by an error or a stop too
  local dat = scratch.path
  local f = assert(io.open(dat, "w"))
  for i, r in ipairs(rows) do
    if i > 1 then
      for _, pc in ipairs(o.pcs or {}) do
        if rows[i - 1].p < pc.p and pc.p < r.p then f:write("\n"); break end
      end
    end
    f:write(("%.10g %.10g %.10g\n"):format(r.p, r.f_lat, r.f_long))
  end
  f:close()
  local cmds = { "set grid", "set key below horizontal height 1",
    "set xlabel " .. q(F.units.p), "set ylabel " .. q(F.units.f), "set yrange [-0.05:1.1]",
    "set title " .. q(o.title or "") }
  for i, pc in ipairs(o.pcs or {}) do
    cmds[#cmds + 1] = ("set arrow %d from %.8g, graph 0 to %.8g, graph 1 nohead dt 2 lw 2 lc rgb '%s'"):format(i, pc.p, pc.p, F.green)
    cmds[#cmds + 1] = ("set label %d %s at %.8g, graph 0.5 left offset 0.4,0 textcolor rgb '%s'"):format(i, q(pc.short or pc.label), pc.p, F.green)
  end
  local pcl = (o.pcs and #o.pcs > 0) and (", NaN with lines dt 2 lw 2 lc rgb '%s' title 'transitions (bisection)'"):format(F.green) or ""
  cmds[#cmds + 1] = ("plot %s using 1:3 with linespoints pt 7 lw 1.5 lc rgb '#000000' title 'longitudinal', '' using 1:2 with linespoints pt 5 lw 1.5 lc rgb '#d62728' title 'latitudinal'%s"):format(q(dat), pcl)
  return plot.figure(o.out .. ".png", table.concat(cmds, "\n"), { svg = true, size = o.size or { 900, 600 } })
end

-- F.spectra{out=, title=, runs = {{spec=prefix, label=}}, order = {"long",
-- "lat"}, chi_c = 0.05}: curvature of the springs of one meridian (15, south
-- to north pole) and of one spring per ring (14), with chi_c.
function F.spectra(o)
  local csv = o.out .. ".csv"
  local cols, names = {}, {}
  for _, r in ipairs(o.runs) do
    local d = plot.read_csv(r.spec .. ".spec.csv")
    for _, k in ipairs({ "i", "chi_long", "K_long", "chi_lat", "K_lat" }) do
      local name = r.tag .. "_" .. k
      cols[name], names[#names + 1] = d.columns[k], name
    end
  end
  plot.write_csv(csv, cols, names)
  local order = o.order or { "long", "lat" }
  local cmds = { "set datafile separator ','", "set grid", "set key below horizontal height 1",
    ("set multiplot layout 1,2 title %s"):format(q(o.title or "")) }
  local what = { long = "longitudinal springs along one meridian (south to north pole)",
    lat = "latitudinal springs, one per ring (south to north)" }
  for pi, kind in ipairs(order) do
    cmds[#cmds + 1] = ("set title %s"):format(q(("(%s) %s"):format(string.char(96 + pi), what[kind])))
    cmds[#cmds + 1] = "set xlabel 'spring index i'"
    cmds[#cmds + 1] = "set ylabel " .. q(F.units.chi)
    cmds[#cmds + 1] = ("set xrange [0.5:%d.5]; set xtics 1"):format(kind == "long" and 15 or 14)
    local col = kind == "long" and 2 or 4
    -- the range holds chi_c with a margin, so its line is never on the axis
    local lo, hi = o.chi_c or 0.05, o.chi_c or 0.05
    for _, r in ipairs(o.runs) do
      for _, v in ipairs(cols[r.tag .. "_chi_" .. kind]) do
        v = tonumber(v)
        if v then lo, hi = math.min(lo, v), math.max(hi, v) end
      end
    end
    cmds[#cmds + 1] = ("set yrange [%.10g:%.10g]"):format(padded(lo, hi, 0.08))
    local cl = {}
    for i, r in ipairs(o.runs) do
      cl[i] = ("%s using %d:%d with linespoints pt %d ps 1.2 lw 2 lc rgb '%s' title %s"):format(i == 1 and q(csv) or "''",
        (i - 1) * 5 + 1, (i - 1) * 5 + col, i == 1 and 7 or 5, r.color or F.colors[i], q(r.label))
    end
    cl[#cl + 1] = ("%g with lines dt 2 lw 2 lc rgb '%s' title %s"):format(o.chi_c or 0.05, F.green,
      q(("{/Symbol c}_c = %g"):format(o.chi_c or 0.05)))
    cmds[#cmds + 1] = "plot " .. table.concat(cl, ", ")
  end
  cmds[#cmds + 1] = "unset multiplot"
  return plot.figure(o.out .. ".png", table.concat(cmds, "\n"), { svg = true, size = o.size or { 1300, 540 } })
end

-- F.movie(frames, dir, o): plot.movie's PNG frames, and the animated GIF
-- drawn here so that it keeps its colours: gnuplot's gif terminal takes the
-- palette of the first frame (the activation, every spring resting, grey),
-- so later red and blue springs fell back to greys. The first frame here
-- allocates every spring colour (1-pixel marks in a corner), and every frame
-- has the full legend. o.label(fr, i) gives the text under each frame.
-- PNG frames in dir (and an MP4 where ffmpeg is installed), as plot.movie.
local function mixw(hex, f)
  local r, g, b = tonumber(hex:sub(2, 3), 16), tonumber(hex:sub(4, 5), 16), tonumber(hex:sub(6, 7), 16)
  local function m(c) return math.floor(c + (255 - c) * f + 0.5) end
  return ("#%02x%02x%02x"):format(m(r), m(g), m(b))
end
function F.movie(frames, dir, o)
  os.execute(("mkdir -p %s && rm -f %s/frame_*.png"):format(Q(dir), Q(dir)))
  local w, h = (o.size or {})[1] or 640, (o.size or {})[2] or 700
  -- the bounds of the camera's view alone (o's label is a function of a
  -- frame here, which plot.bounds, a picture's options, refuses)
  local range = o.fixed_range and plot.bounds(frames, { elev = o.elev, az = o.az }) or nil
  local gpath = (o.out or dir) .. ".gif"
  local png = { ("set terminal pngcairo size %d,%d enhanced font %s background rgb 'white'"):format(w, h, q(plot.font)) }
  local g = { ("set terminal gif animate delay %d loop 0 optimize size %d,%d enhanced font %s"):format(o.delay or 8,
    math.floor(w * 0.75), math.floor(h * 0.75), q(plot.font:gsub(",%d+$", ",10"))), "set output " .. q(gpath) }
  local scratch <close> = util.temp_dir() -- the frames' data, removed by an error or a stop too
  local classes = { "rest", "soft", "stiff" }
  local code = { rest = "0", soft = "-", stiff = "+" }
  for i, fr in ipairs(frames) do
    local data = ("%s/frame_%04d.dat"):format(scratch.path, i)
    local oo = plot.wire_part(o) -- the wireframe's options of o (plot.wire refuses the movie's)
    oo.range = range or o.range
    if type(o.label) == "function" then oo.label = o.label(fr, i) end
    local body = plot.wire(fr, data, oo)
    -- the legend lists every state, present in this frame or not
    local extra = {}
    for _, cl in ipairs(classes) do
      if not fr.st:find(code[cl], 1, true) then
        extra[#extra + 1] = ("NaN with lines lw 1.8 lc rgb '%s' title %s"):format(plot.colors[cl], q(plot.labels[cl]))
      end
    end
    if #extra > 0 then body = body .. ", " .. table.concat(extra, ", ") end
    png[#png + 1] = ("set output %s\n%s\nset output"):format(q(("%s/frame_%04d.png"):format(dir, i)), body)
    if i == 1 then
      local marks = {}
      for k, cl in ipairs(classes) do
        for j, c in ipairs { plot.colors[cl], mixw(plot.colors[cl], 0.72) } do
          local x0 = 0.001 * (2 * k + j)
          marks[#marks + 1] = ("set object %d rectangle from screen %g,0 to screen %g,0.002 fc rgb '%s' fs solid noborder front"):format(
            90 + 2 * k + j, x0, x0 + 0.001, c)
        end
      end
      -- after the panel's own "unset object", before its plot command
      local at = body:find("\nplot ", 1, true)
      body = body:sub(1, at) .. table.concat(marks, "\n") .. body:sub(at)
    end
    g[#g + 1] = body
  end
  g[#g + 1] = "set output"
  plot.run(table.concat(png, "\n") .. "\n")
  plot.run(table.concat(g, "\n") .. "\n")
  scratch:remove()
  local res = { frames = #frames, dir = dir, gif = gpath }
  if os.execute("command -v ffmpeg >/dev/null 2>&1") then
    local mp4 = (o.out or dir) .. ".mp4"
    if os.execute(("ffmpeg -loglevel error -y -framerate %d -i %s -pix_fmt yuv420p -vf 'scale=trunc(iw/2)*2:trunc(ih/2)*2' %s"):format(
      o.fps or 12, Q(dir .. "/frame_%04d.png"), Q(mp4))) then res.mp4 = mp4 end
  end
  res.message = ("%d frames (PNG) in %s, animated GIF %s%s"):format(#frames, dir, gpath,
    res.mp4 and (", MP4 " .. res.mp4) or " (no MP4: ffmpeg is not installed or failed)")
  return res
end

F.write_file = write_file
return F
