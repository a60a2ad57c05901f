#!/bin/sh
# A second signal's stop (src/app/signals.c: {message = "interrupted!",
# interrupt = true}) stays the stop wherever the Lua code was: in each
# kind of callback a run calls, in the observer a run starts and closes,
# in a picture's gnuplot and a sweep's points. A user's pcall around it
# sees util.is_interrupt(err) true, and the program exits 130 in one line.
# Before, a callback's copy ("in watch 'rule': interrupted!") was not
# recognised (is_interrupt false, util.passed_on took it for a failure),
# and the observer (core.on_run, the progress line's) swallowed it: the
# Lua code went on. Each case sends the program two SIGINTs from inside the
# callback (the first stops the run at its next step, the second the Lua
# code); a paper.run given one prints its result line, status=interrupted.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
cat > $tmp/kinds.lua <<'LUA'
local shell = require "activeshell"
local util, core = shell.util, require "activeshell.core"
local kind, tmp = arg[1], arg[2]
local pid = io.open("/proc/self/stat"):read("n")
-- two SIGINTs, a moment apart (one pending would take the second in);
-- TERM ignored: a sweep's driver passes the first on to its points
local twice = ("trap '' TERM; kill -INT %d; sleep 0.3; kill -INT %d; sleep 0.5"):format(pid, pid)
local function stop_here() os.execute(twice); local x = 0; for i = 1, 10 do x = x + i end; return x end
local s = shell.globe { ntheta = 4, nphi = 6, dt = 1e-2 }
local cases = {
  hook = function() s:on("after_step", stop_here); s:run { tmax = 1 } end,
  watch = function() s:watch { threshold = 0.2, fn = stop_here }; s:run { tmax = 1 } end,
  trigger = function() s:on("after_step", function() end, { when = function() stop_here(); return false end }); s:run { tmax = 1 } end,
  stop = function() shell.stop.when(function() stop_here(); return false end, 1):install(s); s:run { tmax = 1 } end,
  progress = function() core.on_run(function() stop_here() end); s:run { tmax = 1 } end,
  progress_close = function() core.on_run(function() return { close = stop_here } end); s:run { tmax = 1 } end,
  -- a run inside a callback: the inner one's copy, copied again by the outer
  nested = function()
    local inner = shell.globe { ntheta = 4, nphi = 6, dt = 1e-2 }
    inner:on("after_step", stop_here)
    s:on("after_step", function() inner:run { tmax = 1 } end)
    s:run { tmax = 1 }
  end,
  paper = function()
    local a = shell.paper.args({}, { "p=0.05", "dt=0.01", "t_on=1", "tmax=3" })
    shell.paper.run("rg", shell.models.model1 { chi_c = a.chi_c }, a, function(sh)
      sh:on("after_step", function(x) if x.t > 2 then stop_here() end end)
    end)
  end,
  plot = function()
    local fake = tmp .. "/gnuplot"
    util.write_file(fake, "#!/bin/sh\n" .. twice .. "\n")
    os.execute("chmod +x " .. util.quote(fake))
    shell.plot.gnuplot = fake
    shell.plot.figure(tmp .. "/fig.png", "plot x")
  end,
  sweep = function()
    local point = tmp .. "/point.lua"
    util.write_file(point, ("os.execute(%q); print('result status=tmax t=0')\n"):format(twice))
    shell.sweep.run { script = point, points = { { p = 0.1 } }, workers = 1 }
  end,
}
local ok, err = pcall(cases[kind])
print(("%s: ok=%s is_interrupt=%s passed_on=%s"):format(kind, tostring(ok), tostring(util.is_interrupt(err)),
  tostring(not pcall(util.passed_on, ok, err))))
if not ok then error(err, 0) end
print("went on")
LUA
for kind in hook watch trigger stop progress progress_close nested paper plot sweep; do
    $AS $tmp/kinds.lua $kind $tmp > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 130 ] && grep -qx "$kind: ok=false is_interrupt=true passed_on=true" $tmp/out && ! grep -q "went on" $tmp/out &&
        [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "^activeshell: .*interrupted!$" $tmp/err
    ok $? "a second SIGINT in a $kind: is_interrupt and passed_on see it, exit 130 in one line (rc=$rc): $(cat $tmp/out $tmp/err | tr '\n' ' ')"
done
# one SIGINT from a callback of paper.run's run: it stops at the next step
# and prints its result line
cat > $tmp/one.lua <<'LUA'
local pid = io.open("/proc/self/stat"):read("n")
local a = shell.paper.args({}, { "p=0.05", "dt=0.01", "t_on=1", "tmax=3" })
shell.paper.run("rg", shell.models.model1 { chi_c = a.chi_c }, a, function(sh)
  sh:on("after_step", function(x) if x.t > 2 then os.execute("kill -INT " .. pid .. "; sleep 0.2") end end)
end)
LUA
$AS $tmp/one.lua > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 130 ] && grep -q "^result status=interrupted " $tmp/out && [ ! -s $tmp/err ]
ok $? "one SIGINT in paper.run's callback: result status=interrupted, exit 130 (rc=$rc): $(cut -c1-60 $tmp/out) $(cat $tmp/err)"
echo "1..$n"
