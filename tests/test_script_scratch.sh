#!/bin/sh
# The bundled scripts' scratch files go on an error (or a stop) too: they
# are util.temp_dir's folders and util.temp_file's files, removed when
# their scope ends however it ends. Before, chart_transitions.lua's
# os.tmpname file and the folder beside it, chart_stability_modes.lua's
# prepared state, figlib.lua's fractions data (in TMPDIR) and its sweep
# shapes' and movie frames' data (beside the output) stayed after an
# error. Each case injects the error (-e runs before the script, in its
# state) after the scratch exists, not the long chart: a TMPDIR of the
# case's own and the output folder must hold no scratch after it.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# case NAME WANT -e CODE FILE ARGS...: runs it with TMPDIR=$tmp/t, output in $tmp/o
case_() {
    name=$1; want=$2; shift 2
    rm -rf $tmp/t $tmp/o; mkdir -p $tmp/t $tmp/o
    TMPDIR=$tmp/t $AS "$@" > $tmp/out 2> $tmp/err; rc=$?
    left=$(ls -A $tmp/t; find $tmp/o -name '*.dat')
    [ $rc != 0 ] && grep -q "$want" $tmp/err && [ -z "$left" ]
    ok $? "$name: the error ends it (rc=$rc: $(head -1 $tmp/err)) and no scratch is left ($(echo $left))"
}
case_ "chart_transitions.lua, an error at its first bisection" "injected at the bisection" \
    -e 'require("activeshell.bisect").locate = function() error("injected at the bisection") end' \
    scripts/chart_transitions.lua quick=true models=model1 out=$tmp/o
case_ "chart_stability_modes.lua, an error after its first run wrote the prepared state" "injected after the first run" \
    -e 'local run = shell.paper.run
        shell.paper.run = function(name, rule, a) a.t_on, a.tmax = 1, 2; run(name, rule, a); error("injected after the first run") end' \
    scripts/chart_stability_modes.lua quick=true dt=0.05 out=$tmp/o
cat > $tmp/figlib.lua <<'LUA'
local F = dofile("scripts/figures/figlib.lua")
local out, which = arg[1], arg[2]
local rows = { { p = 0.05, f_lat = 0.1, f_long = 0.2, A = 1400, AR = 0.9 }, { p = 0.06, f_lat = 0.2, f_long = 0.3, A = 1500, AR = 0.95 } }
local frame = shell.plot.capture(shell.globe { ntheta = 4, nphi = 6 })
local fail = function() error("injected at the picture") end
if which == "fractions" then
  os.execute("mkdir -p " .. shell.util.quote(out .. "/fr.png")) -- a folder where the picture goes: refused
  F.fractions { out = out .. "/fr", rows = rows }
elseif which == "sweep" then
  shell.plot.figure = fail
  F.sweep { out = out .. "/sw", rows = rows, shapes = { { frame = frame, title = "a" } } }
else
  shell.plot.run = fail
  F.movie({ frame, frame }, out .. "/movie", {})
end
LUA
for which in fractions sweep movie; do
    want="injected at the picture"; [ $which = fractions ] && want="is a directory"
    case_ "figlib.lua's $which, an error at its picture" "$want" $tmp/figlib.lua $tmp/o $which
done
echo "1..$n"
