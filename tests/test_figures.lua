-- The helpers of the paper's reproduction: activeshell.bisect on known
-- functions, activeshell.plot (shape pictures, frames, series) with gnuplot.
-- The reproduction itself is checked by `make figures-quick`.
package.path = "tests/?.lua;" .. package.path
local T = require "tap"
local shell = require "activeshell"
local B, plot = shell.bisect, shell.plot

-- a step at 0.3217 on a slope: located to 1e-5 with two points per round
local calls = 0
local function eval(ps)
  local rows = {}
  for i, p in ipairs(ps) do
    calls = calls + 1
    rows[i] = { A = 100 + 10 * p + (p > 0.3217 and 50 or 0), AR = 1 + 0.1 * p }
  end
  return rows
end
local r = B.locate { eval = eval, lo = 0.2, hi = 0.5 }
T.ok(r.lo <= 0.3217 and r.hi >= 0.3217 and r.width <= 1e-5, "bisect brackets the step to 1e-5")
T.ok(r.discontinuous and r.key == "A", "the step is a discontinuity in A")
T.ok(r.rounds == math.ceil(math.log(0.3 / 1e-5, 3)), ("bisect: %d rounds of 2 points (3x narrower each)"):format(r.rounds))
T.ok(calls == 2 + 2 * r.rounds, "endpoints plus two points per round")
local smooth = B.locate { eval = function(ps)
  local rows = {}
  for i, p in ipairs(ps) do rows[i] = { A = math.exp(20 * p) } end
  return rows
end, lo = 0, hi = 0.1, tol = 1e-5 }
T.ok(not smooth.discontinuous, "a steep smooth change is not a discontinuity")
local three = B.locate { eval = eval, lo = 0.2, hi = 0.5, per_round = 3, tol = 1e-4 }
T.ok(three.lo <= 0.3217 and three.hi >= 0.3217 and three.width <= 1e-4, "three points per round")
local js = B.jumps({ { p = 0.1, A = 1 }, { p = 0.2, A = 1.1 }, { p = 0.3, A = 5 }, { p = 0.4, A = 5.2 } }, { keys = { "A" } })
T.ok(js[1].lo == 0.2 and js[1].hi == 0.3, "jumps: the largest step of a scan first")
T.raises(function() B.locate { eval = eval, lo = 0.5, hi = 0.2 } end, "lo < hi", "bisect refuses lo >= hi")
-- a run that never settled (status tmax) has its observables wherever it
-- stopped: a point at 0.5 that looks like the low branch must not pull the
-- bracket away from the real step at 0.3217
local function eval_tmax(ps)
  local rows = {}
  for i, p in ipairs(ps) do
    local stuck = math.abs(p - 0.5) < 1e-12
    rows[i] = { status = stuck and "tmax" or "steady", A = stuck and 50 or 100 + 10 * p + (p > 0.3217 and 50 or 0) }
  end
  return rows
end
local u = B.locate { eval = eval_tmax, lo = 0.1, hi = 0.7, keys = { "A" } }
T.ok(u.lo <= 0.3217 and u.hi >= 0.3217 and #u.unsettled == 1 and math.abs(u.unsettled[1] - 0.5) < 1e-12 and not u.stuck,
  ("an unsettled run is skipped, the step is still found (%s)"):format(B.format(u)))
local all_stuck = B.locate { eval = function(ps)
  local rows = {}
  for i in ipairs(ps) do rows[i] = { status = "tmax", A = 1 } end
  return rows
end, lo = 0, hi = 1, rlo = { A = 1 }, rhi = { A = 2 } }
T.ok(all_stuck.stuck and all_stuck.width == 1 and B.format(all_stuck):find("no run of a round settled"),
  "a round with no settled run stops the search and says so")

-- two steps in one interval (a second transition the largest hides), and a
-- state that goes back and forth (not monotone in p): the bisection
-- follows the largest jump and lists the others it left behind
T.ok(r.single and #r.others == 0 and smooth.single, "one step, or a smooth change: a single crossing, no others")
local function steps(ps)
  local rows = {}
  for i, p in ipairs(ps) do rows[i] = { A = 100 + 3 * p + (p > 0.31 and 50 or 0) + (p > 0.43 and 20 or 0) } end
  return rows
end
local two = B.locate { eval = steps, lo = 0.2, hi = 0.5, keys = { "A" }, tol = 1e-6 }
T.ok(two.single, "a smaller step in another third of the first round is not seen by the criterion alone")
two = B.locate { eval = steps, lo = 0.2, hi = 0.5, keys = { "A" }, tol = 1e-6, min_other = 0.05 }
local other = two.others[1]
T.ok(two.lo <= 0.31 and two.hi >= 0.31 and not two.single and #two.others == 1 and other.lo <= 0.43 and other.hi >= 0.43
  and other.key == "A" and other.d > 0, ("two steps: the larger located, the other left behind and listed ([%g, %g])"):format(
  other and other.lo or 0, other and other.hi or 0))
local back = B.locate { eval = steps, lo = other.lo, hi = other.hi, rlo = other.rlo, rhi = other.rhi, keys = { "A" }, tol = 1e-6 }
T.ok(back.lo <= 0.43 and back.hi >= 0.43 and back.width <= 1e-6 and back.single and back.discontinuous,
  "and bisected from its entry it is located, a discontinuity of its own")
local slope = B.locate { eval = function(ps)
  local rows = {}
  for i, p in ipairs(ps) do rows[i] = { A = 100 + 30 * p + (p > 0.31 and 50 or 0) } end
  return rows
end, lo = 0.2, hi = 0.5, keys = { "A" }, tol = 1e-6, min_other = 0.05 }
T.ok(slope.single, "a smooth slope beside the step is no other jump")
local function flips(ps) -- above 0.3 in [0.3, 0.30002) and from 0.30004 on: back below between
  local rows = {}
  for i, p in ipairs(ps) do
    local up = (p > 0.3 and p < 0.30002) or p >= 0.30004
    rows[i] = { A = 100 + (up and 50 or 0) }
  end
  return rows
end
local bump = B.locate { eval = function(ps)
  local rows = {}
  for i, p in ipairs(ps) do rows[i] = { A = 100 + ((p > 0.25 and p < 0.45) and 50 or 0) } end
  return rows
end, lo = 0.2, hi = 0.5, rlo = { A = 100 }, rhi = { A = 100 }, keys = { "A" }, tol = 1e-4 }
T.ok(not bump.single and not bump.discontinuous, "ends alike and a bump inside: not a single crossing (it said single)")
local fl = B.locate { eval = flips, lo = 0.2, hi = 0.5, keys = { "A" }, tol = 1e-6 }
T.ok(not fl.single and #fl.others >= 1, ("a state that flips back is not a single crossing (%d others)"):format(#fl.others))

-- pictures
local tmp = T.tmpdir()
if plot.available() then
  local s = shell.globe { dt = 1e-2 }
  s.pressure = 0.1
  local rec = plot.recorder(s, { period = 1 })
  s:run { tmax = 20, steady = false }
  local files = s:snapshot(tmp .. "/shape.png", { svg = true, marks = true })
  local f = io.open(tmp .. "/shape.png", "rb")
  local head = f and f:read(8)
  if f then f:close() end
  T.ok(head == "\137PNG\r\n\26\n" and #files == 2, "s:snapshot writes a PNG and an SVG")
  T.ok(rec.n >= 20 and #rec.columns.A == rec.n, "plot.recorder keeps the series")
  local pf = s:plot { y = { "A" }, out = tmp .. "/area.png" }
  T.ok(io.open(pf[1]) ~= nil, "s:plot draws the last recorder")
  -- y2: a column of its own scale (D/2R of about 1 beside an area of
  -- thousands) drawn against the right axis, with its tics and label; y
  -- alone keeps them on one axis. Measured in the SVG: the height in
  -- pixels that each curve spans, and the right axis' label
  local function svg_of(o)
    o.out, o.data = tmp .. "/axes.svg", { columns = { t = { 1, 2, 3 }, A = { 1000, 2000, 3000 }, AR = { 1.1, 1.2, 1.4 } } }
    plot.series(o)
    local fh = io.open(tmp .. "/axes.svg")
    local text = fh and fh:read("a") or ""
    if fh then fh:close() end
    return text
  end
  local function span(svg, n) -- the vertical pixels of curve n: its group's path, but the key's sample (of 2 points)
    local d = svg:match('id="gnuplot_plot_' .. n .. '".-d=\'([^\']*)\'') or ""
    local best = 0
    for line in d:gmatch("M[^M]*") do
      local lo, hi, pts = math.huge, -math.huge, 0
      for y in line:gmatch("[ML][%d.]+,([%d.]+)") do lo, hi, pts = math.min(lo, tonumber(y)), math.max(hi, tonumber(y)), pts + 1 end
      if pts > 2 then best = math.max(best, hi - lo) end
    end
    return best
  end
  local two = svg_of { y = "A", y2 = "AR" }
  local one = svg_of { y = { "A", "AR" } }
  T.ok(span(two, 1) > 100 and span(two, 2) > 0.8 * span(two, 1) and two:find(">aspect ratio D/2R</tspan>", 1, true) ~= nil
    and two:find("(right axis)", 1, true) ~= nil,
    ("plot.series y2: AR on the right axis spans the height as A does (%.0f and %.0f px), labelled"):format(span(two, 2), span(two, 1)))
  T.ok(span(one, 1) > 100 and span(one, 2) < 0.05 * span(one, 1) and not one:find("right axis", 1, true),
    ("plot.series y = {A, AR}: still one axis, AR flat beside A (%.0f and %.0f px)"):format(span(one, 2), span(one, 1)))
  -- the key goes below the panel, where it hid no curve (it sat at the
  -- top left, over a sweep's D/2R); a column's own name is drawn as
  -- written (A_up was A with a subscript u); by= draws one curve per
  -- value of a column (a staircase's up and down branches), each through
  -- its own rows only
  local function svg_with(o)
    o.out = tmp .. "/by.svg"
    plot.series(o)
    return T.read(tmp .. "/by.svg") or ""
  end
  local function curve_points(svg, n) -- points of curve n's data path (not the key's sample of 2)
    local d = svg:match('id="gnuplot_plot_' .. n .. '".-d=\'([^\']*)\'') or ""
    local most = 0
    for line in d:gmatch("M[^M]*") do
      local pts = select(2, line:gsub("[ML][%d.]+,[%d.]+", ""))
      if pts > 2 then most = math.max(most, pts) end
    end
    return most
  end
  local staircase = { columns = { p = { 1, 2, 3, 3, 2, 1 }, A_up = { 1, 2, 3, 6, 5, 4 },
    branch = { "up", "up", "up", "down", "down", "down" } } }
  local bottom = 0 -- the panel's frame: its lowest y
  for y in (two:match("d='(M[%d., L]+Z)") or ""):gmatch(",([%d.]+)") do bottom = math.max(bottom, tonumber(y)) end
  local key_y = tonumber(two:match('id="gnuplot_plot_1".-d=\'M[%d.]+,([%d.]+)') or "0")
  T.ok(bottom > 0 and key_y > bottom, ("plot.series: the key is below the panel (its first sample at y = %g, the frame's bottom at %g)"):format(key_y, bottom))
  local plain = svg_with { data = { columns = { t = { 1, 2, 3 }, A_up = { 1, 2, 4 } } }, y = "A_up" }
  T.ok(plain:find(">A_up</text>", 1, true) ~= nil, "plot.series: a column's own name A_up is drawn as written, not as A with a subscript u")
  T.ok(select(2, plain:gsub(">A_up</text>", "")) == 1, "plot.series: one curve has no key, its y label names it (the name once in the picture)")
  local by = svg_with { data = staircase, x = "p", y = "A_up", by = "branch" }
  T.ok(by:find(">A_up (up)</text>", 1, true) and by:find(">A_up (down)</text>", 1, true),
    "plot.series by=: one curve per value, titled by it")
  T.ok(curve_points(by, 1) == 3 and curve_points(by, 2) == 3 and not by:find('id="gnuplot_plot_3"', 1, true),
    ("plot.series by=: each branch's curve goes through its 3 rows only (%d and %d points)"):format(curve_points(by, 1), curve_points(by, 2)))
  T.raises(function() plot.series { data = staircase, x = "p", y = "A_up", by = "brnch", out = tmp .. "/by.svg" } end,
    "no column 'brnch' in the data (did you mean 'branch'?", "plot.series by=: a column not there is named, with the nearest")
  -- by_style = "dash": one colour per y column, one dash pattern per value
  -- of by (each by= curve had a colour of its own: A up and V up looked
  -- alike, A up and A down apart); colors= names the colours; key= places
  -- the key or hides it
  local function styles(svg) -- title -> {stroke, dash} of each curve's data path (more than 2 points)
    local got, starts = {}, {}
    for at in svg:gmatch('()<g id="gnuplot_plot_%d+" >') do starts[#starts + 1] = at end
    for i, at in ipairs(starts) do -- (a curve's text runs to the next curve's: its groups nest)
      local body = svg:sub(at, (starts[i + 1] or #svg + 1) - 1)
      local title = body:match("<title>(.-)</title>")
      for attrs, d in body:gmatch("<path ([^>]-)d='([^']*)'") do
        if select(2, d:gsub("[ML][%d.]+,[%d.]+", "")) > 2 and title and not got[title] then -- (the last runs on to the frame's)
          got[title] = { attrs:match("stroke='(rgb%([^)]*%))'"), attrs:match("stroke%-dasharray='([^']*)'") or "solid" }
        end
      end
    end
    return got
  end
  local two_cols = { columns = { p = { 1, 2, 3, 3, 2, 1 }, A = { 1, 2, 3, 6, 5, 4 }, V = { 2, 3, 4, 7, 6, 5 },
    branch = { "up", "up", "up", "down", "down", "down" } } }
  local dashed = styles(svg_with { data = two_cols, x = "p", y = "A", y2 = "V", by = "branch", by_style = "dash" })
  local au, ad, vu, vd = dashed["area A (up)"], dashed["area A (down)"], dashed["volume V (up) (right axis)"],
    dashed["volume V (down) (right axis)"]
  T.ok(au and ad and vu and vd and au[1] == ad[1] and vu[1] == vd[1] and au[1] ~= vu[1] and au[2] == vu[2]
    and ad[2] == vd[2] and au[2] ~= ad[2],
    ("plot.series by_style=\"dash\": a colour per y column, a dash pattern per value (A up %s %s, A down %s %s, V up %s %s)"):format(
      tostring(au and au[1]), tostring(au and au[2]), tostring(ad and ad[1]), tostring(ad and ad[2]), tostring(vu and vu[1]),
      tostring(vu and vu[2])))
  local coloured = styles(svg_with { data = two_cols, x = "p", y = "A", by = "branch", colors = { "red", "#0000ff" } })
  local colour_by = styles(svg_with { data = two_cols, x = "p", y = "A", by = "branch" })
  T.ok(coloured["area A (up)"] and coloured["area A (up)"][1] == "rgb(255,   0,   0)" and coloured["area A (down)"][1] == "rgb(  0,   0, 255)"
    and colour_by["area A (up)"] and colour_by["area A (up)"][1] ~= colour_by["area A (down)"][1]
    and colour_by["area A (up)"][2] == "solid" and colour_by["area A (down)"][2] == "solid",
    "plot.series colors= gives the curves their colours; by= alone still gives each its own, solid")
  local function key_at(svg) -- the first key entry's text position, or nil when there is no key
    return svg:match('<g transform="translate%(([%d.]+),([%d.]+)%)"[^>]*text%-anchor="end">%s*<text><tspan[^>]*>area A %(up%)')
  end
  local kx, ky = key_at(svg_with { data = two_cols, x = "p", y = "A", by = "branch", key = "top left" })
  local bx, by_ = key_at(svg_with { data = two_cols, x = "p", y = "A", by = "branch", key = "bottom right" })
  local hidden = svg_with { data = two_cols, x = "p", y = "A", by = "branch", key = false }
  local single = svg_with { data = staircase, x = "p", y = "A_up", key = true }
  T.ok(kx and bx and tonumber(kx) < tonumber(bx) and tonumber(ky) < tonumber(by_) and tonumber(ky) < 300
    and not hidden:find(">area A (up)</tspan>", 1, true) and select(2, single:gsub(">A_up</text>", "")) == 2,
    ("plot.series key=: \"top left\" (%s, %s) above and left of \"bottom right\" (%s, %s), false hides it, true shows one curve's"):format(
      tostring(kx), tostring(ky), tostring(bx), tostring(by_)))
  for _, c in ipairs {
    { { by_style = "dash" }, "plot.series: by_style needs by= (the column whose values split the rows into curves)" },
    { { by = "branch", by_style = "dashes" }, 'plot.series: by_style must be "color" (a colour per curve) or "dash"' },
    { { by = "branch", colors = { "red", "orang" } }, "plot.series: colors[2] must be a gnuplot colour name or \"#rrggbb\" (got string \"orang\"; did you mean 'orange'?)" },
    { { by = "branch", colors = { "red" } }, "plot.series: colors has 1 colour for 2 curves: give one for each" },
    { { by = "branch", by_style = "dash", y2 = "V", colors = { "red" } }, "plot.series: colors has 1 colour for 2 y columns" },
    { { key = "top lft" }, 'plot.series: key must be true, false, "below", "above", "outside" or a place inside the panel' },
    { { key = "left right" }, "plot.series: key must be" }, { { key = 3 }, "(got number 3)" },
    { { colors = "red" }, "plot.series: option colors must be a list" },
  } do
    local o = c[1]
    o.data, o.x, o.y, o.out = two_cols, "p", "A", tmp .. "/bad.svg"
    T.raises(function() plot.series(o) end, c[2], "plot.series refuses in one line: " .. c[2])
  end
  local w = plot.frame_writer(tmp .. "/m.frames", s)
  w:add(plot.capture(s))
  s.K[5] = 0.05
  w:add(plot.capture(s))
  w:close()
  local frs = plot.read_frames(tmp .. "/m.frames")
  T.ok(#frs == 2 and frs[2].st:sub(5, 5) == "-" and frs[1].st:sub(5, 5) == "0", "frames keep positions and spring states")
  T.ok(math.abs(frs[1].x[3] - s.x[1][3]) < 1e-4 * math.abs(s.x[1][3]), "frames keep positions")
  local m = plot.movie(frs, tmp .. "/movie", { fixed_range = true })
  T.ok(m.frames == 2 and io.open(tmp .. "/movie/frame_0002.png") ~= nil, "plot.movie draws the frames")
  T.ok(m.message:find("ffmpeg") ~= nil, "plot.movie says what it did about ffmpeg")
  -- the movies keep their colours (scripts/figures/figlib.lua F.movie): a
  -- first frame of resting springs only, then softened and stiffened ones
  local G = dofile("scripts/figures/gif.lua")
  local F = dofile("scripts/figures/figlib.lua")
  local f0 = plot.capture(s)
  f0.st = ("0"):rep(#f0.st)
  local f1 = plot.capture(s)
  f1.st = ("-+0"):rep(#f1.st // 3 + 1):sub(1, #f1.st)
  local f2 = plot.capture(s)
  f2.st = ("+-"):rep(#f2.st // 2 + 1):sub(1, #f2.st)
  local mv = F.movie({ f0, f1, f2 }, tmp .. "/cmovie", { out = tmp .. "/cmovie", fixed_range = true, size = { 320, 350 } })
  local frs3 = G.read(mv.gif, { only = 2 })
  T.ok(frs3 and #frs3 == 3, "F.movie: an animated GIF of 3 frames")
  T.ok(frs3 and G.coloured(frs3[2]) > 50, ("F.movie: the second frame has coloured pixels (%d)"):format(frs3 and G.coloured(frs3[2]) or -1))
else
  T.skip("F.movie draws colour", "gnuplot is not installed")
end
os.execute("rm -rf " .. tmp)

-- the committed movies of make figures are in colour: a middle frame of
-- each has softened or stiffened (red, blue) pixels
do
  local G = dofile("scripts/figures/gif.lua")
  for k = 1, 7 do
    local path = ("figures/movies/M%d.gif"):format(k)
    local all, err = G.read(path, { only = 0 })
    if not all then
      T.ok(false, ("%s: %s"):format(path, err))
    else
      local mid = #all // 2 + 1
      local frs = G.read(path, { only = mid })
      local n = G.coloured(frs[mid])
      T.ok(n > 0, ("%s: %d frames, middle frame %d has %d coloured pixels"):format(path, #all, mid, n))
    end
  end
end

-- the regression check of the reproduction (make figures-quick), when a
-- full make figures has left its reference values
if io.open("tests/reference/figures.csv") then
  local prog = ACTIVESHELL_PROGRAM or "./activeshell"
  local h = io.popen(("%q -q scripts/figures/quick.lua 2>&1"):format(prog))
  local out = h:read("a")
  local ok = h:close()
  if not ok then print("# " .. out:gsub("\n", "\n# ")) end
  T.ok(ok, "make figures-quick: " .. (out:match("figures%-quick: ([^\n]*)") or "no summary"))
end
T.done()
