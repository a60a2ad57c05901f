#!/bin/sh
# The program from the command line: bundled scripts and their result
# lines (the paper's acceptance numbers), and bad input.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# --- acceptance: the paper's numbers (dt = 1e-2 keeps CI fast; see README for dt = 1e-3)
r=$($AS scripts/passive.lua p=0.1 dt=1e-2 | grep '^result')
echo "# $r"
echo "$r" | awk '{for(i=2;i<=NF;i++){split($i,a,"=");v[a[1]]=a[2]}} END{exit !(v["status"]=="steady" && v["A"]>3941 && v["A"]<3945 && v["AR"]<1)}'
ok $? "passive p=0.1: steady, A = 3943, oblate"

r=$($AS scripts/model1.lua p=0.05 dt=1e-2 out=$tmp/m1.csv | grep '^result')
echo "# $r"
echo "$r" | awk '{for(i=2;i<=NF;i++){split($i,a,"=");v[a[1]]=a[2]}} END{exit !(v["status"]=="steady" && v["AR"]>1.55 && v["AR"]<1.75 && v["f_long"]>0.84 && v["f_long"]<0.9 && v["f_lat"]==0)}'
ok $? "model 1 p=0.05: prolate, D/2R about 1.65, f_long about 0.87, f_lat = 0"
echo "$r" | grep -Eq '^result status=[a-z]+ model=model1 p=[0-9.e-]+ dt=[0-9.e-]+ t=[0-9.e+-]+ steps=[0-9]+ wall_s=[0-9.e-]+ A=[0-9.e+-]+ AR=[0-9.e+-]+ f_lat=[0-9.e-]+ f_long=[0-9.e-]+'
ok $? "result line has the documented fields in order"
# the scripts that are not model scripts print the library's result fields
# too (output.state_fields), each the model scripts' name for the same
# thing, and their own beside them: passive.lua, the figures' point.lua
# and prepare.lua (they printed their own lists: no hash=, force_evals=,
# integrator=, F_net=, drift= or p_end= in point.lua's line)
names() { echo "$1" | tr ' ' '\n' | sed -n 's/=.*//p' | sort; }
names "$r" > $tmp/want
$AS scripts/figures/prepare.lua dt=1e-2 t_on=20 out=$tmp/prep20.ckpt > $tmp/prep.out
for run in "scripts/passive.lua p=0.1 dt=1e-2" "scripts/figures/point.lua model=model1 p=0.05 dt=1e-2 t_on=20 state=$tmp/prep20.ckpt" \
    "scripts/figures/prepare.lua dt=1e-2 t_on=20 out=$tmp/prep20b.ckpt"; do
    line=$($AS $run | grep '^result')
    missing=$(names "$line" | comm -13 - $tmp/want | tr '\n' ' ')
    [ -n "$line" ] && [ -z "$missing" ]; ok $? "${run%% *}: the model scripts' result fields (missing: ${missing:-none})"
done
head -1 $tmp/m1.csv | grep -q '^# simulation units: .*; t: time \[time\]; p: pressure \[force/length^2\]; A: area.*\[length^2\]'
ok $? "CSV: one leading # line with the units and meanings"
sed -n 2p $tmp/m1.csv | grep -qx 't,p,A,V,AR,f_lat,f_long,asym'
ok $? "CSV header: plain names t,p,A,V,AR,f_lat,f_long,asym"
rows=$(wc -l < $tmp/m1.csv)
[ "$rows" -gt 100 ] && [ ! -e $tmp/m1.csv.tmp ] && [ "$(grep -c '^#' $tmp/m1.csv)" = 1 ]
ok $? "CSV written ($rows lines) and renamed from its temporary name"
[ "$(tail -1 $tmp/m1.csv)" != "$(tail -2 $tmp/m1.csv | head -1)" ] && [ "$(sort $tmp/m1.csv | uniq -d | wc -l)" = 0 ]
ok $? "CSV: no repeated row (the last two differ)"
awk -F, 'NR > 2 && $1 < 500 { n++ } END { exit n != 0 }' $tmp/m1.csv
ok $? "CSV without record_prep starts at t_on"
$AS scripts/model1.lua p=0.05 dt=1e-2 tmax=510 every=1 record_prep=true out=$tmp/prep.csv > /dev/null
awk -F, 'NR > 2 { if ($1 < 500) { pre++; if ($2 != 0.1) bad++ } else post++ } END { exit !(pre >= 500 && post >= 10 && !bad) }' $tmp/prep.csv
ok $? "record_prep=true records the preparation (t < 500 at p0 = 0.1) and the run"
PY=""; for p in /usr/bin/python3 python3; do "$p" -c 'import pandas' 2>/dev/null && { PY=$p; break; }; done
if [ -n "$PY" ]; then
    "$PY" -c 'import sys, pandas as pd; df = pd.read_csv(sys.argv[1], comment="#"); assert len(df) > 100 and df.t.iloc[0] == 500 and df.A.iloc[-1] > 1000; assert (df.iloc[-1] != df.iloc[-2]).any()' $tmp/m1.csv
    ok $? "pandas.read_csv(comment='#') gives df.t, df.A; the last two rows differ"
else
    n=$((n + 1)); echo "ok $n - pandas reads the CSV # SKIP python3-pandas not installed"
fi

r=$($AS scripts/model1.lua p=0.09 dt=1e-2 | grep '^result')
echo "# $r"
echo "$r" | awk '{for(i=2;i<=NF;i++){split($i,a,"=");v[a[1]]=a[2]}} END{exit !(v["status"]=="steady" && v["A"]>20000 && v["AR"]<1 && v["f_lat"]>0.65 && v["f_long"]==1)}'
ok $? "model 1 p=0.09: oblate, area an order of magnitude up, f_lat > 0.65, f_long = 1"

# the steady criterion converges: the default vtol and a 1000x tighter one
# give A and D/2R equal to 4 significant digits (the issue's bar)
r1=$($AS scripts/passive.lua p=0.1 dt=1e-2 | grep '^result')
r2=$($AS scripts/passive.lua p=0.1 dt=1e-2 vtol=1e-9 | grep '^result')
printf '%s\n%s\n' "$r1" "$r2" | awk '{for(i=2;i<=NF;i++){split($i,a,"=");v[NR,a[1]]=a[2]}}
  END{dA=(v[1,"A"]-v[2,"A"])/v[2,"A"]; dR=(v[1,"AR"]-v[2,"AR"])/v[2,"AR"]; if(dA<0)dA=-dA; if(dR<0)dR=-dR; exit !(dA<1e-4 && dR<1e-4)}'
ok $? "steady A, D/2R at vtol=1e-6 equal those at vtol=1e-9 to 4 digits"

# determinism: the same script and arguments give the same bits (hash of the
# final positions, velocities, K and t), here through a reversible rule
h1=$($AS scripts/model3.lua p=0.2 dt=1e-2 tmax=560 | tr ' ' '\n' | sed -n 's/^hash=//p')
h2=$($AS scripts/model3.lua p=0.2 dt=1e-2 tmax=560 | tr ' ' '\n' | sed -n 's/^hash=//p')
[ -n "$h1" ] && [ "$h1" = "$h2" ]; ok $? "two runs give the same final-state hash ($h1)"

# --verbose reports the preparation and the callbacks; s:show() draws the shell
$AS -v scripts/model1.lua p=0.05 dt=1e-2 tmax=520 2> $tmp/verbose.err >/dev/null
grep -q '^prepared: t=500' $tmp/verbose.err && grep -q '^callback model1 .*watch' $tmp/verbose.err
ok $? "-v reports the prepared state and the callbacks' calls and time"
$AS -q scripts/model1.lua p=0.05 dt=1e-2 tmax=520 2> $tmp/quiet.err >/dev/null
[ ! -s $tmp/quiet.err ]; ok $? "-q prints nothing on stderr"
env -u DISPLAY $AS -e 's = shell.globe{} s:show("'$tmp'/show.png")' | grep -q "shape: $tmp/show.png" && [ -s $tmp/show.png ]
ok $? "s:show() draws the shell and says where"

# --- bad input: one clear line on stderr, non-zero exit
bad() { # name, expected pattern, command...
    name=$1; pat=$2; shift 2
    "$@" >$tmp/out 2>$tmp/err; rc=$?
    first=$(head -1 $tmp/err)
    if [ $rc -ne 0 ] && [ $rc -lt 128 ] && echo "$first" | grep -q -- "$pat"; then ok 0 "$name: $first"
    else ok 1 "$name (rc=$rc): $first"; fi
}
printf 'local x = = 1\n' > $tmp/syntax.lua
bad "syntax error" "syntax.lua:1:" $AS $tmp/syntax.lua
cat > $tmp/cb.lua <<'LUA'
local s = shell.globe { dt = 1e-2 }
s:on("after_step", function(sh) local t = nil; return t.x end, { every = 5, name = "broken" })
s:run { tmax = 1 }
LUA
bad "error inside a callback" "cb.lua:2:.*attempt to index" $AS $tmp/cb.lua
bad "wrong argument type" "p=abc: a number is expected" $AS scripts/model1.lua p=abc
bad "dt <= 0" "dt must be a positive finite number" $AS scripts/model1.lua dt=0
bad "negative dt" "dt must be a positive finite number" $AS scripts/model1.lua dt=-1e-3
bad "unknown argument" "unknown argument 'pressure'" $AS scripts/model1.lua pressure=0.1
bad "not key=value" "expected key=value" $AS scripts/model1.lua 0.05
bad "n_phi odd" "nphi must be even" $AS -e 'shell.globe{nphi=27}'
bad "missing script" "cannot open.*nosuch.lua" $AS nosuch.lua
bad "unknown option" "unknown option '--frobnicate'" $AS --frobnicate
bad "unwritable output, before the run" "cannot write output" $AS scripts/model1.lua out=/nonexistent/dir/x.csv
bad "runtime error in -e" "command line" $AS -e 'error("deliberate")'
bad "unknown integrator: one line with the accepted values" "integrator=foo: one of exp, verlet, euler, gjf, rk4, bs32, dopri5 is expected" $AS scripts/model1.lua integrator=foo
[ "$(wc -l < $tmp/err)" = 1 ]; ok $? "unknown integrator: exactly one line on stderr"
# a core function's unknown option is a usage error, as the library's: one
# line naming the script's line and the option meant, exit 2 (it was a
# runtime error with a traceback, exit 1)
for call in 'shell.globe{nph=28}' 's = shell.globe{ntheta=5, nphi=6} s:run{tmx=10}' \
    's = shell.globe{ntheta=5, nphi=6} s:on("after_step", print, {perod=1, name="x"})' \
    's = shell.globe{ntheta=5, nphi=6} s:watch{treshold=0.1, fn=print}' \
    's = shell.globe{ntheta=5, nphi=6} s:numerics{rtoll=1}' 's = shell.globe{ntheta=5, nphi=6} s:stability{metod="full"}'; do
    $AS -e "$call" >$tmp/out 2>$tmp/err; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "(command line):1: .*unknown option '.*' (did you mean '" $tmp/err
    ok $? "a core function's unknown option, $call: exit 2 (rc=$rc), one line: $(head -1 $tmp/err)"
done
bad "bad angle name" "angle=right: one of exact, chord is expected" $AS scripts/model1.lua angle=right
# a core function's option of the wrong type, and a name it does not take
# (a hook's point, a spring kind), are usage errors too: one line naming
# the script's line, the function and the option, exit 2 (they were
# runtime errors with a traceback, exit 1: "bad argument #1 to 'on'
# (invalid option 'after_stp')")
for c in 's:watch{threshold="0.05", fn=print}|watch: bad field .threshold. (number expected, got string)' \
    'shell.globe{R="9"}|globe: bad field .R. (number expected, got string)' \
    's:run{tmax="10"}|run: bad field .tmax. (number expected, got string)' \
    's:on("after_step", print, {every="10"})|on: bad field .every. (number expected, got string)' \
    's:watch{threshold=1, fn=print, initial="no"}|watch: bad field .initial. (boolean expected, got string)' \
    's:on("after_stp", print)|on: unknown point .after_stp. (did you mean .after_step.? it takes before_force, after_step)' \
    's:fraction("lats")|fraction: unknown spring kind .lats. (did you mean .lat.? it takes lat, long)' \
    's:spectrum("longitudinal")|spectrum: unknown spring kind .longitudinal. (did you mean .long.?' \
    's:watch{threshold=0.05, fn=print, quantity="curv"}|watch: unknown quantity .curv. (did you mean .curvature.? it takes' \
    's:watch{threshold=0.05}|watch: fn must be a function (got nil)' \
    's:on("after_step", print, {period=-1})|trigger .period. must be a positive finite number (got -1)' \
    's:on("after_step", print, {every=0})|trigger .every. must be a positive integer'; do
    call=${c%%|*}; want=${c#*|}
    printf 's = shell.globe{ntheta=5, nphi=6}\n%s\n' "$call" > $tmp/slip.lua
    $AS $tmp/slip.lua >$tmp/out 2>$tmp/err; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "^activeshell: $tmp/slip.lua:2: $want" $tmp/err
    ok $? "$call: exit 2 (rc=$rc), one line at the script's line: $(head -1 $tmp/err)"
done
for c in "scripts/time_to_answer.lua model=model4" "scripts/time_to_answer.lua angle=round" \
         "scripts/time_to_answer.lua integrator=x" "scripts/model2.lua integrator=x" "scripts/model3.lua angle=x"; do
    $AS $c >/dev/null 2>$tmp/err; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q ": one of .* is expected$" $tmp/err
    ok $? "$c: one line with the accepted values: $(head -1 $tmp/err)"
done
bad "passive: unknown integrator" "integrator=rk5: one of exp, " $AS scripts/passive.lua integrator=rk5
printf 's = shell.globe{}\ns.presure = 0.1\n' > $tmp/field.lua
bad "a field write names file:line" "field.lua:2: shell has no writable field 'presure'" $AS $tmp/field.lua
printf 's = shell.globe{}\ns.dt = -1\n' > $tmp/field2.lua
bad "a bad field value names file:line" "field2.lua:2: dt must be" $AS $tmp/field2.lua
$AS $tmp/cb.lua 2> $tmp/err
[ "$(grep -c 'stack traceback:' $tmp/err)" = 1 ]; ok $? "a callback error prints one traceback"
# options: getopt_long, grouped short options, --opt=value, --
$AS --max-memory=200 -e 'local used, cap = ACTIVESHELL_MEMORY() assert(cap == 200 * 1048576) print("cap ok")' | grep -qx "cap ok"
ok $? "--max-memory=200 sets a 200 MB cap"
$AS -m 50 -e 'local _, cap = ACTIVESHELL_MEMORY() assert(cap == 50 * 1048576)' && $AS --max-memory 50 -e 'assert(select(2, ACTIVESHELL_MEMORY()) == 50 * 1048576)'
ok $? "-m 50 and --max-memory 50"
$AS -qe 'print(ACTIVESHELL_VERBOSITY)' | grep -qx 0
ok $? "-qe CODE: quiet and a chunk, grouped"
printf 'print("args:", ...)\n' > $tmp/-dash.lua
$AS -- $tmp/-dash.lua x=1 --help | grep -qx "args:	x=1	--help"
ok $? "-- ends the options; the script's own arguments pass through"
$AS scripts/model1.lua p=0.05 dt=1e-2 p=0.06 >/dev/null 2>$tmp/err; rc=$?
[ $rc = 2 ] && grep -qx "activeshell: argument 'p' given twice (p=0.05, then p=0.06)" $tmp/err
ok $? "a repeated key is a usage error, exit 2, naming the key (rc=$rc): $(head -1 $tmp/err)"
# an error object of the library raised in a callback keeps its exit status
# and its one line, with the callback named
for kind in hook watch; do
    case $kind in
    hook) reg='s:on("after_step", function() util.usage("bad value x=3") end)' ;;
    watch) reg='s:watch { threshold = -1, fn = function() util.usage("bad value x=3") end }' ;;
    esac
    printf 'local util = require "activeshell.util"\nlocal s = shell.globe{}\n%s\ns:step(2)\n' "$reg" > $tmp/cbusage.lua
    $AS $tmp/cbusage.lua > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "in .*: bad value x=3$" $tmp/err
    ok $? "util.usage in a $kind: exit 2, one line (rc=$rc): $(head -1 $tmp/err)"
done
# values the core refuses as denormal are the scripts' usage errors: exit 2,
# one line, before the preparation
for kv in dt=1e-320 dt=5e-324 vtol=1e-320 every=1e-320; do
    $AS scripts/model1.lua $kv out=$tmp/den.csv > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "must be a positive finite number" $tmp/err
    ok $? "$kv: exit 2, one line (rc=$rc): $(head -1 $tmp/err)"
done
# print and io.write to a full disk: one line and a failure, not exit 0
for code in 'print(1)' 'io.write(string.rep("x", 100000))' 'print(1) os.exit(0)' 'print(1) os.exit(true, true)'; do
    $AS -e "$code" > /dev/full 2> $tmp/err; rc=$?
    [ $rc = 1 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "cannot write standard output" $tmp/err
    ok $? "$code to /dev/full: exit $rc, $(head -1 $tmp/err)"
done
# any table raised from a callback keeps its exit status, in one line
for case in '4|{message=42, exit=4}' '3|{exit=3}' '1|{}' '1|{message={}}'; do
    want=${case%%|*}; obj=${case#*|}
    $AS -e "s = shell.globe{} s:on('after_step', function() error($obj) end) s:step(2)" > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = $want ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "in after_step callback 'hook': " $tmp/err
    ok $? "error($obj) in a hook: exit $rc (want $want), one line: $(head -1 $tmp/err)"
done
printf 'local s = shell.globe{}\ns:on("after_step", function() s:save("/nonexistent/dir/c.ckpt") end)\ns:step(2)\n' > $tmp/cbsave.lua
$AS $tmp/cbsave.lua > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 1 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "in after_step callback 'hook': .*cannot write '/nonexistent/dir/c.ckpt'" $tmp/err
ok $? "a failed save in a hook: exit 1, one line (rc=$rc): $(head -1 $tmp/err)"
$AS -e 'shell.args({p = {1, ""}}, {"p=1", "p=2"})' 2>&1 | grep -q "argument 'p' given twice"
ok $? "shell.args refuses a repeated key too"
bad "--max-memory without a value" "option '--max-memory' needs an argument" $AS --max-memory
bad "--max-memory=abc" "max-memory needs a size in MB" $AS --max-memory=abc -e 'print(1)'
bad "unknown short option" "unknown option '-x'" $AS -x
# a wrong ACTIVESHELL_PROGRESS_INTERVAL is named as the variable (the
# message named progress.install's option, which no script had set)
for v in -1 abc inf; do
    out=$(ACTIVESHELL_PROGRESS_INTERVAL=$v $AS scripts/model1.lua 2>&1); rc=$?
    [ $rc = 2 ] && [ "$out" = "activeshell: ACTIVESHELL_PROGRESS_INTERVAL must be a number of seconds >= 0 (got '$v')" ]
    ok $? "ACTIVESHELL_PROGRESS_INTERVAL=$v: one line naming it, exit 2 (rc=$rc)"
done
# every -e runs, in its order (a second one replaced the first), and the
# first that fails stops the others
out=$($AS -e 'x = 1' -e 'x = x + 1' -e 'print(x)' 2>&1); ok $? "three -e chunks run in order ($out)"
[ "$out" = 2 ]; ok $? "... and share their globals"
out=$($AS -e 'error("first")' -e 'print("second")' 2>&1); rc=$?
[ $rc = 1 ] && ! echo "$out" | grep -q second; ok $? "a failing -e stops the ones after it (rc=$rc)"
$AS --help > $tmp/help
awk '/^ +(-|FILE)/ { n++; if (substr($0, 25, 1) != " " || substr($0, 26, 1) == " ") bad++ } END { exit !(n >= 9 && !bad) }' $tmp/help
ok $? "--help: the descriptions start in one column"
$AS scripts/model1.lua --help > $tmp/shelp
awk 'NR > 1 { if (substr($0, 20, 1) != " " || substr($0, 21, 1) == " " || substr($0, 33, 1) != " " || substr($0, 34, 1) == " ") bad++ } END { exit !(NR > 10 && !bad) }' $tmp/shelp
ok $? "script --help: the defaults start in one column (checkpoint_every fits)"
# resume=: a run saved by checkpoint= goes on from its file, bitwise the
# run that never stopped (model 1; a ramp protocol, whose setup runs again
# from the run's activation time; an osmotic lumen, whose setup keeps its
# nRT in the run table; a rule with a state of its own)
for case in "scripts/model1.lua p=0.05" "examples/ramp.lua" "examples/osmotic.lua p=0.09" "examples/delayed.lua p=0.06" "examples/cycle.lua T=300"; do
    whole=$($AS $case dt=1e-2 | grep -o 'hash=[0-9a-f]* ')
    $AS $case dt=1e-2 tmax=560 checkpoint=$tmp/rs.ckpt > $tmp/rs1 2>&1
    cont=$($AS $case dt=1e-2 resume=$tmp/rs.ckpt checkpoint=$tmp/rs.ckpt | grep -o 'hash=[0-9a-f]* ')
    [ -n "$whole" ] && [ "$whole" = "$cont" ] && grep -q 'status=tmax' $tmp/rs1
    ok $? "resume= continues $case bitwise ($whole, $cont)"
done
$AS scripts/model1.lua dt=1e-2 tmax=560 checkpoint=$tmp/rs.ckpt > /dev/null
bad "resume= at another dt" "resume=.*the run it holds has dt=0.01, not 0.001" $AS scripts/model1.lua resume=$tmp/rs.ckpt dt=1e-3
bad "resume= of another model" "the run it holds has model=model1, not model2" $AS scripts/model2.lua resume=$tmp/rs.ckpt
bad "resume= at another p" "the run it holds has p=0.05, not 0.06" $AS scripts/model1.lua resume=$tmp/rs.ckpt p=0.06
bad "resume= of a missing file" "resume=.*No such file" $AS scripts/model1.lua resume=$tmp/none.ckpt
$AS -e 's = shell.globe{ntheta=5, nphi=6} s:save("'$tmp'/plain.ckpt")'
bad "resume= of a state saved by s:save" "no run of a model script in it" $AS scripts/model1.lua resume=$tmp/plain.ckpt
bad "resume= and out= one file" "out= and resume= name the same file" $AS scripts/model1.lua resume=$tmp/rs.ckpt out=$tmp/rs.ckpt
# the run's other arguments are in the file: the ones paper.run uses are
# taken from it (locate, t_on, an adaptive run's dt), those the script has
# used are refused when they differ, given or not (a rule's chi_c, band,
# delayed.lua's tau, ramp.lua's ramp_time and p0); a tmax before the
# file's time, a run that ended steady and a split off the 0.05 marks of
# delayed.lua's hook
hash() { grep -o 'hash=[0-9a-f]* ' "$@"; }
whole=$($AS scripts/model1.lua dt=1e-2 locate=true | hash)
$AS scripts/model1.lua dt=1e-2 locate=true tmax=560 checkpoint=$tmp/rl.ckpt > /dev/null
cont=$($AS scripts/model1.lua dt=1e-2 resume=$tmp/rl.ckpt | hash)
[ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= of a locate=true run takes locate from the file ($whole, $cont)"
bad "resume= of a locate=true run with locate=false" "has locate=true, not false" $AS scripts/model1.lua resume=$tmp/rl.ckpt locate=false
bad "resume= at another chi_c" "has chi_c=0.05, not 0.06" $AS scripts/model1.lua resume=$tmp/rl.ckpt chi_c=0.06
$AS scripts/model2.lua dt=1e-2 band=0.01 tmax=560 checkpoint=$tmp/rb.ckpt > /dev/null
bad "resume= of a band=0.01 run without band" "has band=0.01, not 0 (the default; give band=0.01)" $AS scripts/model2.lua resume=$tmp/rb.ckpt
$AS examples/delayed.lua dt=1e-2 tau=7 tmax=560 checkpoint=$tmp/rd.ckpt > /dev/null
bad "resume= of a tau=7 run without tau" "has tau=7, not 5 (the default; give tau=7)" $AS examples/delayed.lua resume=$tmp/rd.ckpt
bad "resume= at another K_low" "has K_low=0.05, not 0.1" $AS examples/delayed.lua resume=$tmp/rd.ckpt tau=7 K_low=0.1
$AS examples/ramp.lua dt=1e-2 tmax=560 checkpoint=$tmp/rr.ckpt > /dev/null
bad "resume= at another ramp_time" "has ramp_time=200, not 100" $AS examples/ramp.lua resume=$tmp/rr.ckpt ramp_time=100
bad "resume= at another p0" "has p0=0.1, not 0.09" $AS examples/ramp.lua resume=$tmp/rr.ckpt p0=0.09
bad "resume= with a tmax before the file's time" "tmax=520 is before the time the file holds" $AS examples/ramp.lua resume=$tmp/rr.ckpt tmax=520
$AS scripts/model1.lua dt=1e-2 integrator=bs32 tmax=560 checkpoint=$tmp/ra.ckpt > /dev/null
$AS scripts/model1.lua resume=$tmp/ra.ckpt tmax=600 > $tmp/ra.out
grep -q ' dt=0.01 ' $tmp/ra.out; ok $? "resume= of an adaptive run: the result line's dt is the run's ($(grep -o ' dt=[^ ]*' $tmp/ra.out))"
# an adaptive run that ended at tmax, resumed to a later tmax: the run
# that never stopped, bit for bit (its last step was cut to land on tmax,
# a point the run going on steps over: another step grid, 55 steps for 54)
for m in dopri5 bs32; do
    A="scripts/model1.lua p=0.05 dt=1e-2 integrator=$m t_on=2"
    whole=$($AS $A tmax=6 | grep -o 'steps=[^ ]*\|force_evals=[^ ]*\|hash=[^ ]*' | tr '\n' ' ')
    rm -f $tmp/rl.ckpt; $AS $A tmax=4 checkpoint=$tmp/rl.ckpt > /dev/null 2>&1
    split=$($AS $A tmax=6 resume=$tmp/rl.ckpt 2>/dev/null | grep -o 'steps=[^ ]*\|force_evals=[^ ]*\|hash=[^ ]*' | tr '\n' ' ')
    [ -n "$whole" ] && [ "$whole" = "$split" ]; ok $? "resume= of a $m run that ended at tmax: the uninterrupted run's steps, force count and hash ($whole / $split)"
    # resumed to the same tmax: that end, landed, not its last step's end
    # past tmax (found by tests/fuzz_resume.lua: another hash, t=4.0004)
    first=$($AS $A tmax=4 | grep -o ' t=[^ ]*\|steps=[^ ]*\|force_evals=[^ ]*\|hash=[^ ]*' | tr '\n' ' ')
    again=$($AS $A tmax=4 resume=$tmp/rl.ckpt 2>/dev/null | grep -o ' t=[^ ]*\|steps=[^ ]*\|force_evals=[^ ]*\|hash=[^ ]*' | tr '\n' ' ')
    [ -n "$first" ] && [ "$first" = "$again" ]; ok $? "resume= of a $m run that ended at tmax, to the same tmax: that end ($first / $again)"
done
# an adaptive run cut at a tmax off the marks, resumed with its out=: the
# whole run's rows and the split's (the marks between tmax and the landed
# step's end, whose row hook fired there, were written again off the marks)
for m in dopri5 bs32; do
    A="scripts/model1.lua p=0.05 dt=1e-2 integrator=$m t_on=20"
    $AS $A tmax=60 out=$tmp/lw.csv > /dev/null 2>&1
    rm -f $tmp/lr.ckpt $tmp/lr.csv; $AS $A tmax=41.49 out=$tmp/lr.csv checkpoint=$tmp/lr.ckpt > /dev/null 2>&1
    $AS $A tmax=60 out=$tmp/lr.csv resume=$tmp/lr.ckpt > /dev/null 2>&1
    extra=$(diff $tmp/lw.csv $tmp/lr.csv | grep '^>' | cut -d, -f1 | tr -d '> ')
    [ "$(diff $tmp/lw.csv $tmp/lr.csv | grep -c '^<')" = 0 ] && [ "$extra" = 41.49 ]
    ok $? "resume= of a $m run cut at tmax=41.49 with its out=: the whole run's rows and the split's (more: $(echo $extra))"
done
# a finished rk4 run on the symmetric path resumed to its end: its whole
# result line but wall_s (F_net was the network's, not the wedge's)
A="scripts/model1.lua p=0.05 dt=1e-2 integrator=rk4 symmetry=axial t_on=20 tmax=60 checkpoint=$tmp/rk.ckpt"
first=$($AS $A 2>/dev/null | sed 's/ wall_s=[^ ]*//'); again=$($AS $A resume=$tmp/rk.ckpt 2>/dev/null | sed 's/ wall_s=[^ ]*//')
[ -n "$first" ] && [ "$first" = "$again" ]; ok $? "resume= of a finished rk4 run with symmetry=axial: its result line but wall_s ($(echo "$again" | grep -o 'F_net=[^ ]*'), $(echo "$first" | grep -o 'F_net=[^ ]*'))"
whole=$($AS scripts/model1.lua dt=1e-2 t_on=100 tmax=300 | hash)
$AS scripts/model1.lua dt=1e-2 t_on=100 tmax=160 checkpoint=$tmp/rt.ckpt > /dev/null
cont=$($AS scripts/model1.lua resume=$tmp/rt.ckpt tmax=300 2>&1 | hash)
[ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= of a t_on=100 run: the file's t_on ($whole, $cont)"
bad "resume= at another t_on" "has t_on=100, not 200" $AS scripts/model1.lua resume=$tmp/rt.ckpt tmax=600 t_on=200
$AS scripts/model1.lua dt=1e-2 checkpoint=$tmp/rsd.ckpt > $tmp/rsd.out
$AS scripts/model1.lua resume=$tmp/rsd.ckpt > $tmp/rsd2.out
[ "$(grep -o 'status=.*steps=[0-9]*' $tmp/rsd.out) $(hash $tmp/rsd.out)" = "$(grep -o 'status=.*steps=[0-9]*' $tmp/rsd2.out) $(hash $tmp/rsd2.out)" ]
ok $? "resume= of a run that ended steady: its end, not 100 steps more ($(grep -o 't=[0-9.]* steps=[0-9]*' $tmp/rsd2.out))"
whole=$($AS examples/delayed.lua dt=1e-2 | hash)
$AS examples/delayed.lua dt=1e-2 tmax=565.03 checkpoint=$tmp/rd2.ckpt > /dev/null
cont=$($AS examples/delayed.lua dt=1e-2 resume=$tmp/rd2.ckpt | hash)
[ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= of delayed.lua split off its hook's marks (t = 565.03) ($whole, $cont)"
# two steps installed latest first, both before the split: setup installs
# them again and they do not fire again (the earlier one's pressure came
# back over the later one's)
cat > $tmp/steps.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("steps", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  shell.protocol.step(run.t_on + 40, 0.07):install(s)
  shell.protocol.step(run.t_on + 20, 0.06):install(s)
end)
LUA
whole=$($AS $tmp/steps.lua dt=1e-2 | hash)
$AS $tmp/steps.lua dt=1e-2 tmax=560 checkpoint=$tmp/rst.ckpt > /dev/null
cont=$($AS $tmp/steps.lua dt=1e-2 resume=$tmp/rst.ckpt | hash)
[ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= with steps before the split installed again: not fired again ($whole, $cont)"
# every kind of hook trigger setup installs, each changing the pressure:
# resumed from splits before, at (t exactly an at= time), between and
# after their times, and a resume of a resumed run, each the uninterrupted
# hash. protocol.constant's at= (its install time: the file's on resume=)
# and the users' at= (also inside any and all) fired again, and a period
# without t0 counted from the file's time; the file holds the hooks'
# trigger states now (format 6), put back on the hooks setup installs again
cat > $tmp/hooks.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("hooks", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  local t1 = run.t_on
  local function bump(f) return function(sh) sh.pressure = sh.pressure * f end end
  shell.protocol.constant(0.06):install(s)
  s:on("before_force", bump(1.01), { at = t1 + 30, name = "at" })
  s:on("after_step", bump(1.002), { at = t1 + 33, name = "at_after" })
  s:on("after_step", bump(1.003), { any = { { at = t1 + 35 }, { at = t1 + 45 } }, name = "any_at" })
  s:on("before_force", bump(1.004), { all = { { every = 10 }, { at = t1 + 41.234 } }, name = "all_at" })
  s:on("before_force", bump(1 + 1e-6), { after = t1 + 50, name = "after" })
  s:on("after_step", bump(1 - 1e-6), { before = t1 + 20, name = "before" })
  s:on("before_force", bump(1 + 1e-4), { period = 7.3, name = "period" })
  s:on("after_step", bump(1 - 1e-4), { period = 3.1, t0 = 2.05, name = "period_t0" })
  s:on("before_force", bump(1 + 2e-4), { every = 37, name = "every" })
  s:on("after_step", bump(1 - 2e-4), { every = 53, phase = 5, name = "every_phase" })
end)
LUA
# resume_splits WHAT SCRIPT END SPLIT...: the script's run (dt=1e-2, to
# t = END) split at each time and resumed: each the uninterrupted hash;
# resume_twice: split at FIRST, resumed to SECOND and saved, resumed again
resume_splits() {
    what=$1 script=$2 end=$3; shift 3
    whole=$($AS $script dt=1e-2 tmax=$end | hash)
    for split in "$@"; do
        $AS $script dt=1e-2 tmax=$split checkpoint=$tmp/split.ckpt > /dev/null
        cont=$($AS $script dt=1e-2 tmax=$end resume=$tmp/split.ckpt 2>&1 | hash)
        [ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= with $what, split at t = $split ($whole, $cont)"
    done
}
resume_twice() { # WHAT SCRIPT END FIRST SECOND (after resume_splits, its $whole)
    $AS $2 dt=1e-2 tmax=$4 checkpoint=$tmp/split.ckpt > /dev/null
    $AS $2 dt=1e-2 tmax=$5 resume=$tmp/split.ckpt checkpoint=$tmp/split.ckpt > /dev/null
    cont=$($AS $2 dt=1e-2 tmax=$3 resume=$tmp/split.ckpt checkpoint=$tmp/split.ckpt 2>&1 | hash)
    [ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= of a resumed run with $1, split twice ($whole, $cont)"
}
resume_splits "hooks of every trigger kind" $tmp/hooks.lua 600 500.02 505 530 541.24 575.03
resume_twice "those hooks" $tmp/hooks.lua 600 531.5 541.235
# hooks removed during the run stay removed on resume= (format 8: the
# file holds them as removed, and the hook setup installs again that takes
# one is removed again at once): a one-shot at= that removes itself after
# it fires, a period and an at= that never fired, removed by another
# one-shot after 5 of the period's marks; each changes the pressure.
# Split before any removal, after the stopper, on the once's time, after
# it, and twice: each the uninterrupted hash (setup's install of a removed
# hook started afresh: its past at= fired again, the period went on)
cat > $tmp/gone.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("gone", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  local t1 = run.t_on
  local function bump(sh, f) sh.pressure = sh.pressure * f end
  local once, pulse, never, stopper
  once = s:on("before_force", function(sh) bump(sh, 1.01); sh:remove(once) end, { at = t1 + 30, name = "once" })
  pulse = s:on("after_step", function(sh) bump(sh, 1 + 1e-3) end, { period = 3.1, name = "pulse" })
  never = s:on("before_force", function(sh) bump(sh, 0.9) end, { at = t1 + 50, name = "never" })
  stopper = s:on("after_step", function(sh) sh:remove(pulse); sh:remove(never); sh:remove(stopper) end,
    { at = t1 + 13, name = "stopper" })
end)
LUA
resume_splits "hooks removed during the run" $tmp/gone.lua 560 505 515 530 535
resume_twice "removed hooks" $tmp/gone.lua 560 511 533
# a removed hook that the middle part of a run split in three does not
# install (its script has no "once"): that part's save holds it as removed
# still, so the third part's install of it is removed again (it was
# forgotten, and the once's past at= fired again at the third part's start)
grep -v 'name = "once"' $tmp/gone.lua > $tmp/gone_mid.lua
$AS $tmp/gone.lua dt=1e-2 tmax=560 > $tmp/three.out
$AS $tmp/gone.lua dt=1e-2 tmax=535 checkpoint=$tmp/three.ckpt > /dev/null
$AS $tmp/gone_mid.lua dt=1e-2 tmax=545 resume=$tmp/three.ckpt checkpoint=$tmp/three.ckpt > /dev/null 2>&1
whole=$(hash $tmp/three.out) cont=$($AS $tmp/gone.lua dt=1e-2 tmax=560 resume=$tmp/three.ckpt 2>&1 | hash)
[ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= in three parts, the middle one without a removed hook: still removed in the third ($whole, $cont)"
# two hooks of one point, name and trigger shape each (two unnamed
# period=5 hooks with their own t0 and functions; two at= hooks named
# "late" at their install time + 10 and + 20, so that on resume= no time
# matches), installed again in the other order: each takes its own saved
# state by its origin (the file and line of its function and of its s:on
# call, format 9), not the other's (they swapped states: the pulses on
# the other's marks, the late steps at the other's times)
cat > $tmp/twins.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("twins", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  local t1 = run.t_on
  local function bump(f) return function(sh) sh.pressure = sh.pressure * f end end
  local installs = {
    function() s:on("after_step", bump(1 + 1e-3), { period = 5, t0 = t1 + 1 }) end,
    function() s:on("after_step", bump(1 - 2e-3), { period = 5, t0 = t1 + 3 }) end,
    function() s:on("before_force", function(sh) sh.pressure = sh.pressure * 1.02 end, { at = s.t + 10, name = "late" }) end,
    function() s:on("before_force", function(sh) sh.pressure = sh.pressure * 0.97 end, { at = s.t + 20, name = "late" }) end,
  }
  for _, i in ipairs(run.resumed and { 4, 3, 2, 1 } or { 1, 2, 3, 4 }) do installs[i]() end
end)
LUA
resume_splits "two hooks of one name and shape each, installed again in the other order" $tmp/twins.lua 560 505 512 525
resume_twice "those hooks in the other order" $tmp/twins.lua 560 507 516
# closures of one line with one trigger (every=10), told apart by their
# upvalues alone (a name, a time), each removing itself at its own time,
# installed again in the other order on resume= (as a loop over pairs may):
# each takes its own saved state, the removed ones removed again (they
# paired by order: the wrong ones removed, another hash)
cat > $tmp/loop.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("loop", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  local due, stop = {}, { a = run.t_on + 10, b = run.t_on + 20, c = 1e9 }
  for _, name in ipairs(run.resumed and { "c", "b", "a" } or { "a", "b", "c" }) do
    local id, lim, f = nil, stop[name], 1 + name:byte() * 1e-6
    id = s:on("after_step", function(sh) due[name] = f; if sh.t > lim then sh:remove(id) end end, { every = 10 })
  end
  s:on("after_step", function(sh) -- the live ones' factors by name (their order would round otherwise)
    for _, n in ipairs { "a", "b", "c" } do sh.pressure = sh.pressure * (due[n] or 1) end
    due = {}
  end, { every = 10, name = "apply" })
end)
LUA
resume_splits "closures of one line told by their values, installed again in the other order" $tmp/loop.lua 560 505 515 525
resume_twice "those closures in the other order" $tmp/loop.lua 560 507 516
# a run a stop criterion ended resumes to that end (it stopped again a
# check later, at t = 602)
cat > $tmp/stop.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("st", shell.models.model1 { chi_c = a.chi_c }, a, function(s)
  shell.stop.when(function(sh) return sh.t > 600 end, 100, "late"):install(s)
end)
LUA
$AS $tmp/stop.lua dt=1e-2 checkpoint=$tmp/rsp.ckpt > $tmp/rsp.out
$AS $tmp/stop.lua resume=$tmp/rsp.ckpt > $tmp/rsp2.out
[ "$(grep -o 'status=.*steps=[0-9]*' $tmp/rsp.out) $(hash $tmp/rsp.out)" = "$(grep -o 'status=.*steps=[0-9]*' $tmp/rsp2.out) $(hash $tmp/rsp2.out)" ] && grep -q 'stopped_by=late' $tmp/rsp2.out
ok $? "resume= of a run a stop ended: its end ($(grep -o 't=[0-9.]* steps=[0-9]*' $tmp/rsp2.out))"
# a watch setup installs (after the rule's): resume= loaded the file with
# the rule's alone and refused it, exit 1 ("2 watches saved but 1
# installed"); the states are restored once setup has run, so the watch
# goes on with its sides (the crossings of the uninterrupted run)
cat > $tmp/sw.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("sw", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  run.n = run.n or 0
  s:watch { threshold = 0.055, fn = function() run.n = run.n + 1; io.stderr:write("n=", run.n, "\n") end, name = "mine" }
end)
LUA
whole=$($AS $tmp/sw.lua dt=1e-2 tmax=700 2>&1 | grep -o '^n=[0-9]*\|hash=[0-9a-f]*' | tail -2 | tr '\n' ' ')
$AS $tmp/sw.lua dt=1e-2 tmax=560 checkpoint=$tmp/sw.ckpt > /dev/null 2>&1
cont=$($AS $tmp/sw.lua resume=$tmp/sw.ckpt tmax=700 2>&1 | grep -o '^n=[0-9]*\|hash=[0-9a-f]*\|^activeshell.*' | tail -2 | tr '\n' ' ')
[ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= with a watch of setup's: its crossings and hash as the uninterrupted run's ($whole, $cont)"
# one a callback installed during the run is still refused, after setup
cat > $tmp/lw.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("lw", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  s:on("after_step", function(sh)
    if sh.t > 580 and not run.installed then
      run.installed = true
      sh:watch { threshold = 0.1, fn = function() end, name = "late" }
    end
  end, { every = 100 })
end)
LUA
$AS $tmp/lw.lua dt=1e-2 tmax=585 checkpoint=$tmp/lw.ckpt > /dev/null
bad "resume= of a run with a watch a callback installed" "resume=$tmp/lw.ckpt: checkpoint: 2 watches saved but 1 installed.*(after setup)" $AS $tmp/lw.lua resume=$tmp/lw.ckpt tmax=700
# a hook a callback installed during the run (a step at t = 590) is not in
# the file and setup does not install it again: the resumed run went on
# without it, silently another hash; it is named on resume= now, and a
# setup that installs all again (ramp.lua, the two steps above) says nothing
cat > $tmp/late.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("late", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  s:on("after_step", function(sh)
    if sh.t > 580 and not run.installed then
      run.installed = true
      shell.protocol.step(sh.t + 10, 0.07):install(sh)
    end
  end, { every = 100 })
end)
LUA
$AS $tmp/late.lua dt=1e-2 tmax=585 checkpoint=$tmp/late.ckpt > /dev/null
$AS $tmp/late.lua resume=$tmp/late.ckpt tmax=700 2> $tmp/late.err > /dev/null
grep -q "resume=: the run had before_force 'step' when it was saved, which setup did not install again" $tmp/late.err
ok $? "resume=: a hook installed during the run, not again by setup, is named: $(head -1 $tmp/late.err)"
$AS examples/ramp.lua dt=1e-2 tmax=560 checkpoint=$tmp/lr.ckpt > /dev/null
$AS examples/ramp.lua resume=$tmp/lr.ckpt tmax=600 2> $tmp/lr.err > /dev/null
$AS $tmp/steps.lua resume=$tmp/rst.ckpt 2>> $tmp/lr.err > /dev/null
[ ! -s $tmp/lr.err ]; ok $? "resume=: setup installing its hooks again is not warned about ($(head -1 $tmp/lr.err))"
# paper.run's own hooks are told by id, not name: a user's hook named as
# one of them ("csv") was left out of the check
sed 's/shell.protocol.step(sh.t + 10, 0.07):install(sh)/sh:on("after_step", function() end, { name = "csv" })/' $tmp/late.lua > $tmp/latecsv.lua
$AS $tmp/latecsv.lua dt=1e-2 tmax=585 checkpoint=$tmp/latecsv.ckpt out=$tmp/latecsv.csv > /dev/null
$AS $tmp/latecsv.lua resume=$tmp/latecsv.ckpt tmax=600 out=$tmp/latecsv2.csv 2> $tmp/latecsv.err > /dev/null
grep -q "resume=: the run had after_step 'csv' when it was saved, which setup did not install again" $tmp/latecsv.err && [ "$(wc -l < $tmp/latecsv.err)" = 1 ]
ok $? "resume=: a user's hook named csv, installed during the run, is named too (the run's own CSV hook is not): $(head -1 $tmp/latecsv.err)"
# out= of a resumed run named as the first part's: that part's rows are
# kept up to its last (the state resumed from), the continuation's follow
# (they replaced them: the first part lost); split on a mark, the whole
# run's file; off the marks, that and the split's row once
$AS scripts/model1.lua dt=1e-2 tmax=620 out=$tmp/ow.csv > /dev/null
$AS scripts/model1.lua dt=1e-2 tmax=560 out=$tmp/o1.csv checkpoint=$tmp/o1.ckpt > /dev/null
$AS scripts/model1.lua resume=$tmp/o1.ckpt tmax=620 out=$tmp/o1.csv > /dev/null
cmp -s $tmp/ow.csv $tmp/o1.csv; ok $? "resume= with the first part's out=: the whole run's rows (split at a mark, t = 560)"
$AS scripts/model1.lua dt=1e-2 tmax=560.3 out=$tmp/o2.csv checkpoint=$tmp/o2.ckpt > /dev/null
$AS scripts/model1.lua resume=$tmp/o2.ckpt tmax=620 out=$tmp/o2.csv > /dev/null
[ "$(diff $tmp/ow.csv $tmp/o2.csv | grep -c '^>')" = 1 ] && [ "$(diff $tmp/ow.csv $tmp/o2.csv | grep -c '^<')" = 0 ] &&
  diff $tmp/ow.csv $tmp/o2.csv | grep -q '^> 560.3,'
ok $? "resume= split off the marks (t = 560.3): the whole run's rows and the split's once"
# a published out= is checked against what the checkpoint recorded it held
# (its length and FNV-1a): one with a row before the split edited was
# joined by the split's row alone, the edited row kept
$AS scripts/model1.lua dt=1e-2 tmax=560.3 out=$tmp/o5.csv checkpoint=$tmp/o5.ckpt > /dev/null
sed -i '40s/,0\.05,/,0.0500000001,/' $tmp/o5.csv && cp $tmp/o5.csv $tmp/o5.before
bad "resume= with a published out= whose row 40 was edited" "out=$tmp/o5.csv is not the rows of the run resume=$tmp/o5.ckpt holds up to its state: its first [0-9]* bytes are not the ones written by then" \
  $AS scripts/model1.lua resume=$tmp/o5.ckpt tmax=620 out=$tmp/o5.csv
cmp -s $tmp/o5.csv $tmp/o5.before && [ ! -e $tmp/o5.csv.tmp ]; ok $? "resume= refused for an edited out=: the file left as it was, no .tmp"
$AS scripts/model1.lua resume=$tmp/o2.ckpt tmax=620 out=$tmp/o3.csv > /dev/null
[ "$(sed -n 3p $tmp/o3.csv | cut -d, -f1)" = 560.3 ]; ok $? "resume= with a new out=: the continuation's rows only"
cp $tmp/ow.csv $tmp/o4.csv
bad "resume= with out= of this series without the split's row" "out=$tmp/o4.csv holds this series but no row at the state resume=" $AS scripts/model1.lua resume=$tmp/o2.ckpt tmax=620 out=$tmp/o4.csv
[ $rc = 2 ] && cmp -s $tmp/ow.csv $tmp/o4.csv; ok $? "out= of another run's rows: exit 2 ($rc), the file untouched"
# a field of setup's run table that checkpoint= cannot save (resume= needs
# it): refused where it is put there, exit 2, one line naming it, before
# the run's first step (the save after it found it, exit 1: at the run's
# end or a signal, hours on, and that checkpoint lost)
bad=0; k=0
while IFS='|' read -r body want; do
    k=$((k + 1)); rm -f $tmp/rf.ckpt
    printf 'local a = shell.paper.args()\nshell.paper.run("rf", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)\n  %s\nend)\n' "$body" > $tmp/rf.lua
    $AS $tmp/rf.lua dt=1e-2 tmax=560 checkpoint=$tmp/rf.ckpt > $tmp/rf.out 2> $tmp/rf.err; rc=$?
    late=0; case $body in s:on*) late=1 ;; esac # (a callback's: after the first save)
    if [ $rc != 2 ] || [ "$(wc -l < $tmp/rf.err)" != 1 ] || ! grep -qF -- "$want" $tmp/rf.err || grep -q '^result' $tmp/rf.out ||
       { [ $late = 0 ] && [ -e $tmp/rf.ckpt ]; }; then
        bad=$((bad + 1)); echo "#   $body: rc=$rc $(head -1 $tmp/rf.err)"
    fi
done <<'CASES'
run.f = function() end|rf.lua:3: the run table: cannot save run.f, a function
run.u = io.stdout|cannot save run.u, a userdata
run.th = coroutine.create(print)|cannot save run.th, a thread
local t = {}; t.t = t; run.c = t|run.c.t contains itself
run.me = run|run.me contains itself
run.l = {}; run.l[1] = run.l|rf.lua:3: the run table: run.l.1 contains itself
run[0/0] = 1|cannot save a key NaN
run[{}] = 1|cannot save a key table
run[print] = 1|cannot save a key function
run.k = { [print] = 1 }|run.k has a key of type function
local t = {}; local x = t; for i = 1, 61 do x.n = {}; x = x.n end; run.deep = t|is nested deeper than 64
run.t = {}; run.t.f = print|rf.lua:3: the run table: cannot save run.t.f, a function
run.t = { u = {} }; run.t.u.v = coroutine.create(print)|rf.lua:3: the run table: cannot save run.t.u.v, a thread
s:on("after_step", function() run.t.f = print end, { every = 100 }); run.t = {}|rf.lua:3: the run table: cannot save run.t.f, a function
s:on("after_step", function() run.t.u[1] = print end, { every = 100 }); run.t = { u = {} }|rf.lua:3: the run table: cannot save run.t.u.1, a function
s:on("after_step", function() run.t.me = run end, { every = 100 }); run.t = {}|rf.lua:3: the run table: run.t.me contains itself
s:on("after_step", function() run.n = run.n or {}; run.n.f = print end, { every = 100 })|rf.lua:3: the run table: cannot save run.n.f, a function
s:on("after_step", function() table.insert(run.l, print) end, { every = 100 }); run.l = {}|the run table: cannot save run.l.1, a function
s:on("after_step", function() run.t[print] = 1 end, { every = 100 }); run.t = {}|cannot save a key function in run.t
s:on("after_step", function() run.late = print end, { every = 100 })|callback 'hook': /
rawset(run, "f", print)|setup's run table: cannot save run.f, a function
rawset(run, "c", {}); run.c.c = run|setup's run table: run.c.c contains itself
rawset(run, print, 1)|setup's run table: run has a key of type function
run.n = 1; run.n = print|cannot save run.n, a function
CASES
[ $bad = 0 ]; ok $? "a run table field checkpoint= cannot save: exit 2, one line naming it, before the run ($bad of $k not)"
printf 'local a = shell.paper.args()\nshell.paper.run("rf", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run) run.f = print end)\n' > $tmp/rf.lua
$AS $tmp/rf.lua dt=1e-2 tmax=560 | grep -q '^result status=tmax'; ok $? "without checkpoint= the run table may hold anything"
# what it can save comes back as it was: float and boolean keys, a float
# 1.0, -0.0, a NUL in a string, a field removed, a 60-deep table (the
# file's nesting limit, from its top), one a callback changes
cat > $tmp/rk.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("rk", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  if run.resumed then
    local k, x, d = run.keep, run.deep, 0
    while x.n do d, x = d + 1, x.n end
    io.stderr:write(("back %s %q %s %s %s %s %s %s\n"):format(math.type(k[1]), k[2], k[1.5], 1 / k.z, k[false],
      tostring(run.gone), d, run.n))
  else
    run.keep = { 1.0, "x\0y", [1.5] = true, z = -0.0, [false] = 1 }
    run.gone = 1; run.gone = nil
    local t = {}; local x = t; for i = 1, 60 do x.n = {}; x = x.n end; run.deep = t
  end
  run.n = run.n or 0
  s:on("after_step", function() run.n = run.n + 1 end, { every = 1000 })
end)
LUA
$AS $tmp/rk.lua dt=1e-2 tmax=560 checkpoint=$tmp/rk.ckpt > /dev/null && $AS $tmp/rk.lua resume=$tmp/rk.ckpt tmax=600 2> $tmp/rk.err > /dev/null
grep -qx 'back float "x\\0y" true -inf 1 nil 60 6' $tmp/rk.err; ok $? "the run table's fields come back as they were"
# the run table is a plain table to next, #, rawget and rawlen (an empty
# proxy before: next(run) was nil), and a field rawset puts there is saved
# (it was never: the proxy's own) or, if the file cannot hold it, refused
# where it is found: setup's before the first step (above), a callback's
# by the next save, in one line
cat > $tmp/rn.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("rn", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  if run.resumed then
    io.stderr:write(("kept %s %s\n"):format(tostring(run.raw), tostring(run.late)))
  else
    rawset(run, "raw", 42)
    run[1], run[2] = "x", "y"
  end
  local n, first = 0, next(run)
  for _ in next, run do n = n + 1 end
  io.stderr:write(("plain %s %d %d %d %s\n"):format(tostring(first ~= nil), n, #run, rawlen(run), tostring(rawget(run, "raw"))))
  s:on("after_step", function(sh) rawset(run, "late", (rawget(run, "late") or 0) + 1) end, { every = 1000 })
end)
LUA
$AS $tmp/rn.lua dt=1e-2 tmax=560 checkpoint=$tmp/rn.ckpt > /dev/null 2> $tmp/rn.err && $AS $tmp/rn.lua resume=$tmp/rn.ckpt tmax=600 2> $tmp/rn2.err > /dev/null
# (model, p, t_on, resumed, raw, 1, 2; resumed: late too)
[ "$(cat $tmp/rn.err)" = "plain true 7 2 2 42" ] && [ "$(head -1 $tmp/rn2.err)" = "kept 42 6" ] && [ "$(sed -n 2p $tmp/rn2.err)" = "plain true 8 2 2 42" ]
ok $? "the run table: next, # and rawget as on a plain table, rawset fields saved and back: $(cat $tmp/rn.err) / $(tr '\n' ' ' < $tmp/rn2.err)"
printf 'local a = shell.paper.args()\nshell.paper.run("rg", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)\n  s:on("after_step", function(sh) if sh.t > 530 then rawset(run, "g", print) end end, { every = 100 })\nend)\n' > $tmp/rg.lua
$AS $tmp/rg.lua dt=1e-2 tmax=600 checkpoint=$tmp/rg.ckpt checkpoint_every=1000 > $tmp/rg.out 2> $tmp/rg.err; rc=$?
[ $rc = 1 ] && [ "$(wc -l < $tmp/rg.err)" = 1 ] && grep -q 'checkpoint: the run table: cannot save run.g, a function (a callback gave an existing field that value, or put it there by rawset' $tmp/rg.err && grep -q '^result status=stopped' $tmp/rg.out
ok $? "a function a callback rawsets in run: refused by the next save, one line, exit 1 ($rc): $(head -1 $tmp/rg.err)"
# a last save that fails (here a function a callback put inside one of
# run's tables, found by that save) threw away the whole out= and the
# result line: both are written, the failure follows in one line, exit 1,
# and the checkpoint keeps the last save that worked (t_on's)
cat > $tmp/nm.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("nm", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  run.t = run.t or { f = 0 }
  s:on("after_step", function(sh) if sh.t > 580 then run.t.f = print end end, { every = 100 })
end)
LUA
$AS $tmp/nm.lua dt=1e-2 tmax=600 out=$tmp/nm.csv checkpoint=$tmp/nm.ckpt > $tmp/nm.out 2> $tmp/nm.err; rc=$?
t=$($AS -e "print(shell.load('$tmp/nm.ckpt').t)" 2>&1)
[ $rc = 1 ] && grep -q '^result status=tmax' $tmp/nm.out && [ "$(tail -1 $tmp/nm.csv | cut -d, -f1)" = 600 ] &&
  [ "$(wc -l < $tmp/nm.err)" = 1 ] && grep -q 'checkpoint: the run table: cannot save run.t.f, a function (a callback gave an existing field that value' $tmp/nm.err &&
  awk -v t="$t" 'BEGIN { exit !(t > 499 && t < 501) }'
ok $? "a failed last save: the CSV and the result line kept, exit 1 ($rc), one line, the file at t_on ($t): $(head -1 $tmp/nm.err)"
# a periodic save that fails (checkpoint_every=; here the same field, put
# there at t > 530, found by the save at t = 540) threw away the whole
# out= (left as .tmp) and the result line: the run stops at that save and
# keeps both, the failure follows in one line, exit 1, and the checkpoint
# keeps the save before (t = 530), whole (the full disk's case is in
# test_outputs.sh)
cat > $tmp/np.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("np", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  run.t = run.t or { f = 0 }
  s:on("after_step", function(sh) if sh.t > 530 then run.t.f = print end end, { every = 100 })
end)
LUA
$AS $tmp/np.lua dt=1e-2 tmax=600 out=$tmp/np.csv checkpoint=$tmp/np.ckpt checkpoint_every=1000 > $tmp/np.out 2> $tmp/np.err; rc=$?
t=$($AS -e "print(shell.load('$tmp/np.ckpt').t)" 2>&1)
last=$(tail -1 $tmp/np.csv 2>/dev/null | cut -d, -f1)
[ $rc = 1 ] && grep -q '^result status=stopped .*stopped_by=checkpoint' $tmp/np.out && [ ! -e $tmp/np.csv.tmp ] &&
  awk -v t="$last" 'BEGIN { exit !(t > 539 && t < 541) }' &&
  [ "$(wc -l < $tmp/np.err)" = 1 ] && grep -q 'checkpoint: the run table: cannot save run.t.f, a function (a callback gave an existing field that value' $tmp/np.err &&
  awk -v t="$t" 'BEGIN { exit !(t > 529 && t < 531) }' && [ ! -e $tmp/np.ckpt.tmp ]
ok $? "a failed periodic save: the run stops there, its CSV (to t=$last) and result line kept, exit 1 ($rc), one line, the file at the save before ($t): $(head -1 $tmp/np.err)"
# the tables inside run are guarded too (a callback's new field in one was
# found only by the next save, or the last, exit 1): a resumed run's,
# loaded from the file, as setup's; without checkpoint= none is touched,
# and a table with a metatable of its own is left alone (its fields found
# by the save, as an existing field given a new value by a callback)
cat > $tmp/ng.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("ng", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  run.list = run.list or {}
  run.deep = run.deep or { a = { b = {} } }
  local own = setmetatable({}, {})
  run.own = own
  io.stderr:write(("mt %s %s\n"):format(tostring(getmetatable(run.deep.a) ~= nil), tostring(getmetatable(run.own) == getmetatable(own))))
  s:on("after_step", function(sh)
    table.insert(run.list, sh.t)
    if sh.t > 580 then run.deep.a.b[#run.deep.a.b + 1] = { print } end
  end, { every = 100 })
end)
LUA
$AS $tmp/ng.lua dt=1e-2 tmax=570 checkpoint=$tmp/ng.ckpt > /dev/null 2> $tmp/ng.err1
$AS $tmp/ng.lua dt=1e-2 tmax=600 resume=$tmp/ng.ckpt checkpoint=$tmp/ng.ckpt > $tmp/ng.out 2> $tmp/ng.err; rc=$?
$AS $tmp/ng.lua dt=1e-2 tmax=600 > $tmp/ng2.out 2> $tmp/ng2.err; rc2=$?
[ $rc = 2 ] && [ "$(wc -l < $tmp/ng.err)" = 2 ] && grep -q "ng.lua:10: the run table: cannot save run.deep.a.b.1.1, a function" $tmp/ng.err &&
  ! grep -q '^result' $tmp/ng.out && [ "$(cat $tmp/ng.err1)" = "mt true true" ] && [ $rc2 = 0 ] && [ "$(cat $tmp/ng2.err)" = "mt false true" ]
ok $? "the run table's tables guarded, a resumed run's too: a callback's function 3 deep refused where it is put, exit 2 ($rc); none touched without checkpoint= ($rc2), nor one with a metatable: $(tail -1 $tmp/ng.err)"
# prep= with resume= was silently unused (resume= goes on from its file)
bad "prep= with resume=" "prep=$tmp/rk.prep and resume=$tmp/rk.ckpt: resume= goes on from the state its file holds" $AS $tmp/rk.lua resume=$tmp/rk.ckpt prep=$tmp/rk.prep
[ $rc = 2 ] && [ ! -e $tmp/rk.prep ]; ok $? "prep= with resume=: exit 2 ($rc), no prep= file written"
# a script's own parameters come first, then the standard ones (they were
# sorted in among the 22 standard ones)
$AS examples/delayed.lua --help > $tmp/ohelp
[ "$(sed -n 3p $tmp/ohelp | awk '{print $1}')" = K_low ] && [ "$(sed -n 4p $tmp/ohelp | awk '{print $1}')" = tau ] &&
    [ "$(sed -n 5p $tmp/ohelp)" = "  the standard arguments:" ] && grep -q '^  tmax ' $tmp/ohelp
ok $? "script --help: the script's own parameters first (K_low, tau), then the standard ones"
# the man page lists every option of --help, and the network's area
missing=""
for o in $(grep -oE -- '--[a-z-]+' $tmp/help | sort -u); do
    grep -q -- "$(echo "$o" | sed 's/-/\\\\-/g')" man/activeshell.1 || missing="$missing $o"
done
[ -z "$missing" ] && grep -q '1008.05' man/activeshell.1; ok $? "the man page lists every long option of --help (missing:${missing:- none}) and the area 1008.05"
a=$($AS -e 'print(("%.2f"):format(shell.globe{}:area()))')
[ "$a" = 1008.05 ]; ok $? "the ground-state network's area is the man page's 1008.05 (got $a)"
# the run fails before any time is spent: output check is the first thing
$AS scripts/model1.lua --help | grep -q "chi_c"
ok $? "script --help lists its parameters"
$AS --version | grep -q "activeshell 0"
ok $? "--version"

# every number of a result line is one a parser reads (pandas, awk): a
# decimal, or nan, inf, -inf for one that is not finite (never "-nan")
numbers_ok() { # result line file; prints the fields that are not
    tr ' ' '\n' < "$1" | grep -E '^(p|dt|t|steps|wall_s|A|AR|f_lat|f_long|F_net|V|asym|drift|force_evals|p_end)=' |
        grep -vE '=(-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?|nan|inf|-inf)$'
}
# --- signals: stop at a step boundary, flush, print the result line, exit 130/143
sig_test() { # signal, expected exit status
    $AS scripts/model1.lua p=0.05 dt=1e-3 out=$tmp/sig.csv > $tmp/sig.out 2>&1 &
    pid=$!; sleep 1; kill -$1 $pid; wait $pid; rc=$?
    grep -q '^result status=interrupted ' $tmp/sig.out && [ $rc = $2 ] && [ -s $tmp/sig.csv ] && [ ! -e $tmp/sig.csv.tmp ]
}
sig_test INT 130; ok $? "SIGINT: status=interrupted, exit 130, CSV closed"
bad_numbers=$(numbers_ok $tmp/sig.out)
[ -z "$bad_numbers" ] && ! grep -q nan $tmp/sig.out; ok $? "an interrupted run: every number of its result line finite and readable (not: ${bad_numbers:-none})"
# a requested checkpoint is written where the signal stopped the run, and continues it
# (model 3 at p = 0.02 chatters for ever, so the signal finds the active phase)
$AS scripts/model3.lua p=0.02 dt=1e-2 tmax=1e6 checkpoint=$tmp/sig.ckpt > $tmp/sig.out 2>&1 &
pid=$!; sleep 2; kill -INT $pid; wait $pid
t_stop=$(tr ' ' '\n' < $tmp/sig.out | sed -n 's/^t=//p')
t_ckpt=$($AS -e 'local r = shell.models.model3{} local s = shell.checkpoint.load("'$tmp/sig.ckpt'", {r}) print(("%g"):format(s.t)) s:step(10)')
[ -n "$t_stop" ] && [ "$(printf '%g' "$t_stop")" = "$t_ckpt" ]; ok $? "SIGINT with checkpoint=: the state at t=$t_stop is saved and loads (t=$t_ckpt)"
sig_test TERM 143; ok $? "SIGTERM: status=interrupted, exit 143, CSV closed"
# a script stuck in Lua code: the first signal only asks, the second stops it
printf 'while true do end\n' > $tmp/spin.lua
$AS $tmp/spin.lua 2> $tmp/spin.err & pid=$!
sleep 0.5; kill -INT $pid; sleep 0.3; kill -INT $pid; wait $pid; rc=$?
[ $rc = 130 ] && grep -q "interrupted" $tmp/spin.err; ok $? "a runaway script stops at the second SIGINT, exit 130"
# divergence: a clear message with a hint, status=diverged, non-zero exit
$AS scripts/passive.lua p=0.1 dt=0.3 > $tmp/div.out 2> $tmp/div.err; rc=$?
grep -q '^result status=diverged' $tmp/div.out && grep -q 'diverged at t=.*try dt below' $tmp/div.err && [ $rc = 1 ]
ok $? "divergence reported with the time, the vertex and a stable dt hint: $(head -1 $tmp/div.err)"
$AS scripts/model1.lua p=0.05 dt=1 > $tmp/div1.out 2>/dev/null; rc=$?
bad_numbers=$(numbers_ok $tmp/div1.out)
[ $rc = 1 ] && grep -q '^result status=diverged .* F_net=nan ' $tmp/div1.out && [ -z "$bad_numbers" ]
ok $? "a diverged run's result line: F_net=nan (not evaluated), every number readable (not: ${bad_numbers:-none})"
$AS scripts/model1.lua p=0.05 dt=1e-2 tmax=520 > $tmp/tmax1.out 2>&1; rc=$?
bad_numbers=$(numbers_ok $tmp/tmax1.out)
[ $rc = 0 ] && grep -q '^result status=tmax ' $tmp/tmax1.out && [ -z "$bad_numbers" ] && ! grep -q nan $tmp/tmax1.out
ok $? "a run to tmax: every number of its result line finite and readable (not: ${bad_numbers:-none})"
# a library function called with a wrong argument from a script: one line
# naming the script's line, the function and the argument; exit 2. So is a
# wrong type to a C method or to the program's coroutine.resume (Lua's
# "bad argument #1 to 'fraction' (string expected, got no value)" and a
# traceback, exit 1, before)
for call in 'shell.plot.shape(shell.globe{}, 42)|plot.shape: out must be a non-empty string (got number 42)' \
    'shell.sweep.run{script = "x.lua", points = {7}}|sweep.run: point 1 must be a table (got number 7)' \
    'shell.bisect.jumps({{p = 1}, {p = "x"}})|bisect.jumps: row 2'"'"'s p must be a finite number (got string "x")' \
    'shell.models.model1(0.05)|models.model1: its options must be a table (got number 0.05)' \
    'shell.bisect.locate{eval = print, lo = 0, hi = 1, per_round = 1025}|bisect.locate: per_round must be an integer 1..1024, the points of a round (got number 1025)' \
    'shell.bisect.locate{eval = print, lo = 1, hi = 0}|bisect.locate: lo and hi must be finite numbers with lo < hi (got number 1, number 0)' \
    'shell.protocol.ramp{t0 = 1, t1 = 0, p0 = 0, p1 = 1}|protocol.ramp: t1 must be after t0' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s.dt = -1|dt must be a positive finite number (got -1)' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s.presure = 1|shell has no writable field '"'"'presure'"'"' (did you mean '"'"'pressure'"'"'?)' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s.K[1] = -1|K[1]: spring constant must be finite and >= 0 (got -1)' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s.x[2] = {0, 0}|x[2]: component 3 must be a finite number (got nil)' \
    'shell.globe{R = 0}|globe: R must be a positive finite number within 1e-30..1e30 (got 0)' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s:run{tmax = 1, settle = -1}|run: settle must be finite and >= 0' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s:fraction()|fraction: argument #1 (the spring kind) must be a string (got no value)' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s:position("x")|position: argument #1 (the vertex) must be an integer (got string "x")' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s:watch(42)|watch: argument #1 (the watch) must be a table (got number 42)' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s:run(42)|run: argument #1 (the options) must be a table (got number 42)' \
    'local s = shell.globe{ntheta = 5, nphi = 6} s:step("x")|step: argument #1 (the step count) must be an integer (got string "x")' \
    'coroutine.resume(42)|resume: argument #1 (the coroutine) must be a coroutine (got number 42)' \
    'os.exit("x")|exit: argument #1 (the exit status) must be an integer (got string "x")' \
    'os.exit({}, true)|exit: argument #1 (the exit status) must be an integer (got table)'; do
    code=${call%%|*}; want=${call#*|}
    printf 'local shell = require "activeshell"\n\n%s\n' "$code" > $tmp/wrong.lua
    $AS $tmp/wrong.lua > $tmp/wrong.out 2>&1; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/wrong.out)" = 1 ] && [ "$(cat $tmp/wrong.out)" = "activeshell: $tmp/wrong.lua:3: $want" ]
    ok $? "a wrong argument from a script: one line, exit 2 (rc=$rc): $(head -1 $tmp/wrong.out)"
done
# a series plot of a column that is not there, is no list, holds no number,
# or of a file that is not there: one line at the script's line naming the
# column, where it was looked for, the nearest name and the columns there
# (a wrong name exit 2, data with nothing to draw exit 1; it said "plot:
# series: no column Area", no place, no list)
printf 't,A,AR\n1,100,1.1\n2,200,1.2\n' > $tmp/ser.csv; printf 't,A,AR\n' > $tmp/ser0.csv
printf 't,A,status\n1,2,steady\n' > $tmp/sert.csv; printf 'frames 15 28\nframe 1 2 3 4\n1 2 3\n' > $tmp/cut.frames
for call in "2|shell.plot.series{csv = '$tmp/ser.csv', y = {'A', 'Area'}}|plot.series: no column 'Area' in csv '$tmp/ser.csv' (did you mean 'A'? it has t, A, AR)" \
    "2|shell.plot.series{csv = '$tmp/ser.csv', y = 'A', y2 = 'Ar'}|plot.series: no column 'Ar' in csv '$tmp/ser.csv' (did you mean 'AR'? it has t, A, AR)" \
    "2|shell.plot.series{csv = '$tmp/ser.csv', x = 'time'}|plot.series: no column 'time' in csv '$tmp/ser.csv' (did you mean 't'? it has t, A, AR)" \
    "2|shell.plot.series{csv = '$tmp/ser.csv', y = 'zz'}|plot.series: no column 'zz' in csv '$tmp/ser.csv' (it has t, A, AR)" \
    "2|shell.plot.series{data = {columns = {t = {1}, A = 5}}}|plot.series: column 'A' of the data must be a list of numbers (got number 5)" \
    "2|shell.plot.series{data = {}}|plot.series: data must be a series {columns = {name = {numbers}}}, as plot.recorder or plot.read_csv give (it has no columns)" \
    "2|shell.plot.series{csv = '$tmp/ser.csv', y = {'A', 'AR'}, y2 = 'AR'}|plot.series: column 'AR' is in both y and y2: give it one axis" \
    "2|shell.plot.series{csv = '$tmp/ser.csv', y = {}}|plot.series: y and y2 name no column to draw" \
    "2|shell.plot.series{y = 'A'}|plot.series: give data= (a series) or csv= (a file)" \
    "2|shell.globe{}:plot{y = 'A'}|s:plot: no series (give data= or csv=, or start shell.plot.recorder(s))" \
    "2|local s = shell.globe{} shell.plot.recorder(s) s:plot{y = 'Volume'}|plot.series: no column 'Volume' in the recorder's series (did you mean 'V'? it has A, AR, D, KE, R_eq, V, asym, drift, f_lat, f_long, p, t, vmax)" \
    "1|shell.plot.series{csv = '$tmp/ser0.csv', y = 'A'}|plot.series: column 't' of csv '$tmp/ser0.csv' has nothing to draw: it has no rows" \
    "1|shell.plot.series{csv = '$tmp/sert.csv', y = 'status'}|plot.series: column 'status' of csv '$tmp/sert.csv' has nothing to draw: its values are not numbers (the first is string \"steady\")" \
    "1|shell.plot.series{csv = '$tmp/none.csv', y = 'A'}|plot.series: csv '$tmp/none.csv': cannot open: No such file or directory" \
    "1|shell.plot.read_csv('$tmp/none.csv')|csv '$tmp/none.csv': cannot open: No such file or directory" \
    "1|shell.plot.read_csv('$tmp')|csv '$tmp': not a regular file (a directory)" \
    "1|shell.plot.read_frames('$tmp/none.frames')|frames '$tmp/none.frames': cannot open: No such file or directory" \
    "1|shell.plot.read_frames('$tmp/ser.csv')|plot: '$tmp/ser.csv' is not a frames file (its first line is not \"frames NTHETA NPHI\")" \
    "1|shell.plot.read_frames('$tmp/cut.frames')|plot: frames '$tmp/cut.frames': frame 1 has 3 coordinates, not 3 x 394"; do
    code=${call#*|}; want=${code#*|}; code=${code%%|*}; rc_want=${call%%|*}
    printf 'local shell = require "activeshell"\n\n%s\n' "$code" > $tmp/wrong.lua
    $AS $tmp/wrong.lua > $tmp/wrong.out 2>&1; rc=$?
    [ $rc = $rc_want ] && [ "$(wc -l < $tmp/wrong.out)" = 1 ] && [ "$(cat $tmp/wrong.out)" = "activeshell: $tmp/wrong.lua:3: $want" ] && [ ! -e series.png ]
    ok $? "a plot's wrong column, data or file: one line at its place, exit $rc_want (rc=$rc): $(head -1 $tmp/wrong.out)"
done
if command -v gnuplot > /dev/null; then # a style gnuplot does not know: its own message, at the script's line
    printf 'local shell = require "activeshell"\n\nshell.plot.series{csv = "%s", with = "wiggles", out = "%s"}\n' $tmp/ser.csv $tmp/w.png > $tmp/wrong.lua
    $AS $tmp/wrong.lua > $tmp/wrong.out 2>&1; rc=$?
    [ $rc = 1 ] && [ "$(wc -l < $tmp/wrong.out)" = 1 ] && grep -q "^activeshell: $tmp/wrong.lua:3: plot: gnuplot failed (script kept in .*): .*" $tmp/wrong.out && [ ! -e $tmp/w.png ]
    ok $? "a series gnuplot refuses: one line at the script's line, exit 1, no picture (rc=$rc): $(head -1 $tmp/wrong.out)"
    kept=$(sed -n 's/.*(script kept in \([^)]*\.gp\)).*/\1/p' $tmp/wrong.out)
    [ -n "$kept" ] && rm -f "$kept" $(grep -o '/[^"]*/activeshell-[A-Za-z0-9]*\.csv' "$kept") # the script and the data it reads
fi
# a sweep whose points all fail says so and exits 1 (every job's status
# was echo's, so it exited 0 with rows of status=missing)
printf 'error("boom")\n' > $tmp/fails.lua
$AS scripts/sweep.lua script=$tmp/fails.lua p=1,2 out=$tmp/fails.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && [ "$(tail -1 $tmp/sw.out)" = "activeshell: sweep: point 1 did not produce a result line: it exited with status 1 (rows kept in $tmp/fails.csv)" ] && [ "$(grep -c missing $tmp/fails.csv)" = 2 ]
ok $? "a sweep of failing points exits 1 naming the first, its rows kept as missing (rc=$rc)"
# a point that exits 0 without a result line failed too; a point that
# exits 255 does not stop the others (xargs stops at a 255)
printf 'if arg[1] == "p=1" then os.exit(%s) end print("result status=steady")\n' 0 > $tmp/none0.lua
$AS scripts/sweep.lua script=$tmp/none0.lua p=1,2 workers=1 out=$tmp/n0.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "point 1 did not produce a result line" $tmp/sw.out && [ "$(grep -c steady $tmp/n0.csv)" = 1 ]
ok $? "a point that exits 0 without a result line fails the sweep (rc=$rc), the other's row kept"
printf 'if arg[1] == "p=1" then os.exit(255) end print("result status=steady")\n' > $tmp/e255.lua
$AS scripts/sweep.lua script=$tmp/e255.lua p=1,2,3 workers=1 out=$tmp/e255.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && [ "$(grep -c steady $tmp/e255.csv)" = 2 ] && ! grep -q aborting $tmp/sw.out
ok $? "a point that exits 255 leaves the others running (rc=$rc)"
printf 'local a = shell.args{p = {0, ""}, prep = {"", ""}} if a.p == 1 then error("first fails") end print("result status=steady")\n' > $tmp/pf.lua
$AS scripts/sweep.lua script=$tmp/pf.lua p=1,2 prep=$tmp/pf.dat workers=1 out=$tmp/pf.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "point 1 did not produce a result line" $tmp/sw.out
ok $? "with prep=, the first point's failure fails the sweep (rc=$rc)"
printf 'local a = shell.args{p = {0, ""}} if a.p == 1 then shell.interrupt(true) end local s = shell.globe{ntheta = 3, nphi = 4} print("result status=" .. s:run{max_steps = 5})\n' > $tmp/intr.lua
$AS scripts/sweep.lua script=$tmp/intr.lua p=1,2 workers=1 out=$tmp/intr.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "point 1 was interrupted by a signal of its own" $tmp/sw.out && [ "$(grep -c interrupted $tmp/intr.csv)" = 1 ]
ok $? "a point stopped on its own (not by the driver's signal) fails the sweep (rc=$rc)"
# binary chunks are never loaded: Lua does not verify bytecode, and a
# damaged one crashed the program (exit 139, 134) or looped past signals
cat > $tmp/gen.lua <<'LUA'
local d = string.dump(function(a) local t = {} for i = 1, 10 do t[i] = a .. i end return #t end)
local b = { d:byte(1, -1) } b[#b // 2] = 255 b[#b // 3] = 7
local f = io.open(arg[1], "wb") f:write(string.char(table.unpack(b))) f:close()
LUA
$AS $tmp/gen.lua $tmp/bc.lua
bins=0
for how in "$tmp/bc.lua" "- < $tmp/bc.lua" "-e dofile('$tmp/bc.lua')" "-e print(select(2,loadfile('$tmp/bc.lua')))" \
    "-e package.path='$tmp/?.lua;'..package.path;require('bc')" "-e print(select(2,load(string.dump(function() end))))" \
    "-e print(select(2,load(io.open('$tmp/bc.lua','rb'):read('a'),'x','b')))" \
    "-e local_,raw=debug.getupvalue(load,1);print(raw==nil,select(2,load(io.open('$tmp/bc.lua','rb'):read('a'))))"; do
    out=$(eval timeout 10 $AS $(echo "$how" | sed 's/^-e \(.*\)$/-e "\1"/') 2>&1); rc=$?
    if [ $rc -le 2 ] && echo "$out" | grep -q "binary chunk\|only text chunks"; then bins=$((bins + 1)); else echo "# $how: rc=$rc $out"; fi
done
[ $bins = 8 ]; ok $? "a binary chunk is refused in one line, never run: script, stdin, dofile, loadfile, require, load, mode b, no stock load behind debug.getupvalue ($bins of 8)"
# no C library: liblua's own luaopen_base, through package.loadlib or
# require's C searchers, put the stock loaders (and binary chunks) back
out=$($AS -e 'package.cpath = "/usr/lib/x86_64-linux-gnu/liblua5.4.so.0;/usr/lib/x86_64-linux-gnu/liblua5.4.so"
local ok = pcall(require, "base") local f, why = package.loadlib("libc.so.6", "abort")
print(ok, f, why, #package.searchers)' 2>&1); rc=$?
[ $rc = 0 ] && [ "$out" = "$(printf 'false\tnil\tC libraries are not loaded by activeshell (package.loadlib is off)\t2')" ]
ok $? "no C library is loaded: require's C searchers are gone and package.loadlib says so (got $out)"
printf 'coroutine.yield(6)\nreturn 7\n' > $tmp/y.lua
out=$($AS -e "local co = coroutine.wrap(function() return dofile('$tmp/y.lua') end) print(co(), co())" 2>&1)
[ "$out" = "$(printf '6\t7')" ]; ok $? "dofile's file can yield, as with stock Lua (got $out)"
printf 'return y or 2\n' > $tmp/t.lua
out=$($AS -e "print(load('return 1')() + load('return x', 'n', 't', {x = 5})() + loadfile('$tmp/t.lua', 't', {y = 1})() + dofile('$tmp/t.lua') + #select(2, pcall(load('return x', 'n', 't', nil))))" 2>&1)
[ "$out" -gt 9 ] 2>/dev/null; ok $? "text chunks load as before through load, loadfile and dofile, an explicit nil env kept (got $out)"
# scripts/sweep.lua: --help lists its arguments; a missing script is
# refused before a worker starts or out= is written; a grid whose product
# is beyond 10^7 points is refused before it is built (it took 4 GB); a
# step finer than 12 digits keeps its points apart (11 equal p=1 points)
$AS scripts/sweep.lua --help > $tmp/sh.out 2>&1; rc=$?
[ $rc = 0 ] && grep -q "script=FILE.lua" $tmp/sh.out && grep -q "merge=DIR" $tmp/sh.out
ok $? "scripts/sweep.lua --help lists its arguments (rc=$rc)"
(cd $tmp && "$OLDPWD/$AS" "$OLDPWD/scripts/sweep.lua" script=$tmp/nosuch.lua p=1,2 > $tmp/sh.out 2>&1); rc=$?
[ $rc = 2 ] && [ "$(cat $tmp/sh.out)" = "activeshell: sweep: script=$tmp/nosuch.lua: no such file" ] && [ ! -e $tmp/sweep.csv ]
ok $? "a sweep of a missing script: one line, exit 2, nothing written (rc=$rc)"
printf 'print("result status=steady")\n' > $tmp/ok1.lua
timeout 20 $AS scripts/sweep.lua script=$tmp/ok1.lua p=0:1:1e-4 q=0:1:1e-4 emit=parallel > $tmp/sh.out 2>&1; rc=$?
[ $rc = 2 ] && grep -q "grid: the values of p, q make more than 10^7 points" $tmp/sh.out
ok $? "a grid of 10^8 points is refused before it is built (rc=$rc)"
n_distinct=$($AS scripts/sweep.lua script=$tmp/ok1.lua p=1:1.000000000001:1e-13 emit=parallel | grep -o "p=[0-9.e+-]*" | sort -u | wc -l)
[ "$n_distinct" = 11 ]; ok $? "a range finer than 12 digits keeps its 11 points apart ($n_distinct distinct)"
# scripts/time_to_answer.lua leaves nothing in the temporary folder (an
# empty /tmp/lua_XXXXXX every run, and its prep folder on a failure),
# checks out= before the curve and refuses dt=0 as a usage error
mkdir -p $tmp/tt
TMPDIR=$tmp/tt $AS scripts/time_to_answer.lua p_lo=0.05 p_hi=0.051 workers=2 stability=false > $tmp/tta.out 2>&1; rc=$?
[ $rc = 0 ] && grep -q "^time to answer" $tmp/tta.out && [ -z "$(ls -A $tmp/tt)" ]
ok $? "time_to_answer.lua runs and leaves nothing in TMPDIR (rc=$rc: $(ls -A $tmp/tt | head -3 | tr '\n' ' '))"
TMPDIR=$tmp/tt $AS scripts/time_to_answer.lua p_lo=0.05 p_hi=0.051 workers=1 dt=0.7 > $tmp/tta.out 2>&1; rc=$?
[ $rc != 0 ] && [ -z "$(ls -A $tmp/tt)" ]; ok $? "a failed time_to_answer.lua leaves nothing in TMPDIR either (rc=$rc)"
t0=$(date +%s%N); $AS scripts/time_to_answer.lua out=$tmp/missing/x.csv > $tmp/tta.out 2>&1; rc=$?; ms=$((($(date +%s%N) - t0) / 1000000))
[ $rc = 1 ] && grep -q "cannot write out= '$tmp/missing/x.csv'" $tmp/tta.out && [ $ms -lt 2000 ]
ok $? "time_to_answer.lua checks out= before the curve ($ms ms, rc=$rc)"
$AS scripts/time_to_answer.lua dt=0 > $tmp/tta.out 2>&1; rc=$?
[ $rc = 2 ] && [ "$(cat $tmp/tta.out)" = "activeshell: dt must be a positive finite number (got 0)" ]
ok $? "time_to_answer.lua dt=0: one line, exit 2 (rc=$rc)"
# a sweep's own folder goes whatever way the sweep ends (a failed point
# raises after its rows); a TMPDIR that cannot hold one is one line
mkdir -p $tmp/swt
TMPDIR=$tmp/swt $AS scripts/sweep.lua script=$tmp/fails.lua p=1,2 workers=1 out=$tmp/swt.csv > /dev/null 2>&1; rc=$?
[ $rc = 1 ] && [ -z "$(ls -A $tmp/swt)" ]; ok $? "a failed sweep leaves no folder in TMPDIR (rc=$rc: $(ls -A $tmp/swt))"
out=$(TMPDIR=$tmp/none $AS scripts/sweep.lua script=$tmp/ok1.lua p=1 out=$tmp/swn.csv 2>&1); rc=$?
[ $rc = 1 ] && [ "$out" = "activeshell: cannot make a temporary folder in '$tmp/none': No such file or directory" ]
ok $? "a TMPDIR without room for the sweep's folder: one line (rc=$rc: $out)"
out=$($AS -e 'shell.sweep.range(1, 1 + 1e-15, 1e-16)' 2>&1); rc=$?
[ $rc = 1 ] || [ $rc = 2 ]; echo "$out" | grep -q "below the spacing of doubles"; ok $? "a range step below the doubles' spacing is refused (rc=$rc)"
# two points given one checkpoint= (or out=) would replace each other's
# files, or meet each other's lock as their timing fell: refused at once
out=$($AS scripts/sweep.lua script=scripts/model1.lua p=0.05,0.06 t_on=0.05 tmax=2 checkpoint=$tmp/shared.ck workers=2 out=$tmp/sh.csv 2>&1); rc=$?
[ $rc = 2 ] && [ "$out" = "activeshell: sweep: points 1 and 2 would both write checkpoint=$tmp/shared.ck, each replacing the other's; give each point its own" ] && [ ! -e $tmp/sh.csv ]
ok $? "a sweep whose points share a checkpoint= is refused at once (rc=$rc)"
# a point printing two result lines names no one result: it fails the
# sweep, and its row says so (the last line was kept as the point's)
printf 'print("result status=steady A=1") if arg[1] == "p=2" then print("result status=steady A=2") end\n' > $tmp/two.lua
$AS scripts/sweep.lua script=$tmp/two.lua p=1,2 workers=1 out=$tmp/two.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && [ "$(tail -1 $tmp/sw.out)" = "activeshell: sweep: point 2 printed 2 result lines, one is expected (rows kept in $tmp/two.csv)" ] && [ "$(grep -c ambiguous $tmp/two.csv)" = 1 ] && [ "$(grep -c steady $tmp/two.csv)" = 1 ]
ok $? "a point with two result lines fails the sweep (rc=$rc), its row status=ambiguous: $(tail -1 $tmp/sw.out)"
$AS scripts/sweep.lua script=$tmp/two.lua p=1,2 emit=parallel dir=$tmp/twod | sh
$AS scripts/sweep.lua script=$tmp/two.lua p=1,2 merge=$tmp/twod out=$tmp/twom.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "merge: 1 of 2 points have no one result line" $tmp/sw.out
ok $? "merge= exits 1 on a point with two result lines (rc=$rc)"
# a point that printed its result line, then exited nonzero (os.exit, an
# error after it, a last checkpoint save that failed) counted as done and
# fine: its row keeps its numbers with status=failed, result_status= and
# exit=, and the sweep (and merge=) exits 1 naming it; a divergence's
# exit 1 is its result's
cat > $tmp/fa.lua <<'LUA'
local a = shell.args{p = {0, ""}}
print(("result status=%s p=%d A=1.5"):format(a.p == 4 and "diverged" or "tmax", a.p))
if a.p == 2 then os.exit(3) elseif a.p == 3 then error("late") elseif a.p == 4 then os.exit(1) end
LUA
fa_rows() { # the CSV's rows as p:status:result_status:exit:A
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
        { print $c["p"] ":" $c["status"] ":" $c["result_status"] ":" $c["exit"] ":" $c["A"] }' "$1" | sort | tr '\n' ' '
}
want="1:tmax:::1.5 2:failed:tmax:3:1.5 3:failed:tmax:1:1.5 4:diverged:::1.5 "
$AS scripts/sweep.lua script=$tmp/fa.lua p=1,2,3,4 workers=2 out=$tmp/fa.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && [ "$(tail -1 $tmp/sw.out)" = "activeshell: sweep: point 2 printed its result line (status=tmax) but exited with status 3 (2 of 4 points failed after their result) (rows kept in $tmp/fa.csv)" ] &&
  [ "$(fa_rows $tmp/fa.csv)" = "$want" ]
ok $? "points that failed after their result line: rows status=failed with exit=, numbers kept, the sweep exits 1 (rc=$rc): $(fa_rows $tmp/fa.csv)"
$AS scripts/sweep.lua script=$tmp/fa.lua p=1,2,3,4 emit=parallel dir=$tmp/fad > $tmp/fa.jobs && mkdir -p $tmp/fad && sh $tmp/fa.jobs 2> /dev/null
$AS scripts/sweep.lua script=$tmp/fa.lua p=1,2,3,4 merge=$tmp/fad out=$tmp/fam.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "merge: point 2 printed its result line (status=tmax) but exited with status 3" $tmp/sw.out &&
  [ "$(fa_rows $tmp/fam.csv)" = "$want" ]
ok $? "the job list (as GNU parallel runs it) and merge=: the same rows and exit 1 (rc=$rc)"
$AS scripts/sweep.lua script=$tmp/fa.lua p=2 emit=slurm dir=$tmp/fas > /dev/null && SLURM_ARRAY_TASK_ID=1 bash examples/slurm_sweep.sbatch $tmp/fas > /dev/null 2>&1; rc=$?
[ $rc = 3 ] && [ "$(cat $tmp/fas/point_0001.exit)" = 3 ]; ok $? "a SLURM task: the point's exit status, kept beside its result ($rc)"
# the real case: a last checkpoint save that fails (nm.lua above)
$AS scripts/sweep.lua script=$tmp/nm.lua p=0.05 dt=1e-2 tmax=600 checkpoint=$tmp/swnm.ckpt out=$tmp/swnm.csv > $tmp/sw.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "point 1 printed its result line (status=tmax) but exited with status 1" $tmp/sw.out &&
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next } { exit !($c["status"] == "failed" && $c["exit"] == 1 && $c["t"] == 600 && length($c["hash"]) == 16) }' $tmp/swnm.csv
ok $? "a point whose last save failed: status=failed exit=1, its t and hash kept (rc=$rc)"
# a script named like an option is swept (the job line ends the options with --)
mkdir -p $tmp/dash && printf 'print("result status=steady p=" .. arg[1]:sub(3))\n' > $tmp/dash/-x.lua
(cd $tmp/dash && "$OLDPWD/$AS" "$OLDPWD/scripts/sweep.lua" script=-x.lua p=1,2 out=d.csv > /dev/null 2>&1); rc=$?
[ $rc = 0 ] && [ "$(grep -c steady $tmp/dash/d.csv)" = 2 ]
ok $? "a script named -x.lua is swept (rc=$rc)"
# scripts/sweep.lua: a parameter named _ is a parameter (it was the
# single point's sentinel, and the grid was dropped); a key given twice is refused
[ "$($AS scripts/sweep.lua script=scripts/passive.lua _=1,2 p=0.1,0.12 emit=parallel | wc -l)" = 4 ]
ok $? "scripts/sweep.lua _=1,2 p=0.1,0.12: 4 points"
$AS scripts/sweep.lua script=scripts/passive.lua p=1 p=2 emit=parallel > $tmp/tw.out 2>&1; rc=$?
[ $rc = 2 ] && grep -q "argument 'p' given twice" $tmp/tw.out; ok $? "scripts/sweep.lua p=1 p=2: refused, exit 2"
# warn(): off until warn("@on"), then one escaped line a warning (it printed nothing)
# os.tmpname and the library's scratch files (core.temp_file: plot.lua's)
# are made under $TMPDIR, as mktemp's (Lua's os.tmpname hard-codes /tmp);
# a $TMPDIR that cannot hold them is one line naming it
mkdir -p $tmp/tn
out=$(TMPDIR=$tmp/tn $AS -e 'local a, b = os.tmpname(), require("activeshell.core").temp_file(".gp") print(a) print(b)' 2>&1); rc=$?
[ $rc = 0 ] && [ -f "$(echo "$out" | sed -n 1p)" ] && [ -f "$(echo "$out" | sed -n 2p)" ] &&
    echo "$out" | sed -n 1p | grep -q "^$tmp/tn/lua_[A-Za-z0-9]\{6\}$" && echo "$out" | sed -n 2p | grep -q "^$tmp/tn/activeshell-[A-Za-z0-9]\{6\}\.gp$"
ok $? "os.tmpname and the scratch files are made in TMPDIR (rc=$rc): $(echo $out)"
rm -f $tmp/tn/*
out=$(TMPDIR=$tmp/none $AS -e 'os.tmpname()' 2>&1 | head -1); rc=$?
[ "$out" = "activeshell: (command line):1: os.tmpname: cannot make a file in '$tmp/none' (\$TMPDIR): No such file or directory" ]
ok $? "os.tmpname with a TMPDIR that is missing: one line naming it: $out"
# a util.temp_dir folder goes at os.exit too (no <close> or __gc runs
# then: the fuzzers' own folders stayed at each failing run); a kept one stays
mkdir -p $tmp/te
TMPDIR=$tmp/te $AS -e 'local t <close> = shell.util.temp_dir() io.open(t.path .. "/f", "w"):close() shell.util.temp_dir():keep() os.exit(3)'; rc=$?
[ $rc = 3 ] && [ "$(ls -A $tmp/te | wc -l)" = 1 ] && [ -z "$(ls -A $tmp/te/*)" ]
ok $? "os.exit removes the program's temporary folders but a kept one (rc=$rc: $(ls -A $tmp/te | tr '\n' ' '))"
# and a util.temp_file too, unless kept or no longer the file it made (a
# name removed and made again is another's); none went before, at os.exit
mkdir -p $tmp/tf
TMPDIR=$tmp/tf $AS -e 'local u = shell.util local a, k, r = u.temp_file(".a"), u.temp_file(".k"), u.temp_file(".r")
k:keep() local p = r.path r:remove() io.open(p, "w"):close() u.temp_file(".b") os.exit(4)'; rc=$?
[ $rc = 4 ] && [ "$(ls -A $tmp/tf | sed 's/^activeshell-[A-Za-z0-9]*//' | sort | tr '\n' ' ')" = ".k .r " ]
ok $? "os.exit removes the program's util.temp_file files but a kept one and one made again (rc=$rc: $(ls -A $tmp/tf | tr '\n' ' '))"
if command -v gnuplot > /dev/null; then # keep_data= onto a folder: refused in one line, no scratch data left
    mkdir -p $tmp/kd $tmp/kd.t
    out=$(TMPDIR=$tmp/kd.t $AS -e "shell.plot.shape(shell.globe{}, '$tmp/kd/a.png', {keep_data = '$tmp/kd'})" 2>&1 | head -1)
    [ "$out" = "activeshell: cannot write picture data '$tmp/kd': it is a directory" ] && [ -z "$(ls -A $tmp/kd.t)" ]
    ok $? "plot.shape keep_data= a folder: one line, no scratch data left in TMPDIR ($(ls -A $tmp/kd.t)): $out"
fi
w=$($AS -e 'warn("hidden") warn("@on") warn("a\nb ", "c") warn("@off") warn("gone")' 2>&1 >/dev/null)
[ "$w" = 'activeshell: warning: a\nb c' ]; ok $? "warn() as in lua: off, then @on prints one line: $w"
w=$($AS -e 'warn("p", "@on") warn("after") warn("a", "@off")' 2>&1 >/dev/null)
[ "$w" = "$(printf 'activeshell: warning: after\nactiveshell: warning: a@off')" ]; ok $? "warn(): a last piece @on is a control while off, a piece of a printed warning is text (as lua)"
# an error in a finalizer whose object is no string: Lua's warning said
# only "error object is not a string"; now the object's message field,
# else its type (no __tostring: it would run inside the collector), in one line; a finalizer's error leaves
# the exit status as it was (a warning, as Lua has it), on at the close
# and during the run, in a coroutine too
cat > $tmp/gcerr.lua <<'LUA'
warn("@on")
A = setmetatable({}, { __gc = function() error({ message = "a table's message" }) end })
B = setmetatable({}, { __gc = function() error(setmetatable({}, { __tostring = function() return "its tostring" end })) end })
C = setmetatable({}, { __gc = function() shell.util.error("util.error's object") end })
D = setmetatable({}, { __gc = function() error(setmetatable({}, { __tostring = function() error("no") end })) end })
E = setmetatable({}, { __gc = function() error(42) end })
F = setmetatable({}, { __gc = function() error({ message = "line\nbreak" }) end })
warn("error in ", "__gc", " (", "error object is not a string", ")") -- a script's own warning of those words
local x = setmetatable({}, { __gc = function() error({ message = "during the run" }) end }); x = nil; collectgarbage()
coroutine.wrap(function()
  local y = setmetatable({}, { __gc = function() error({ message = "in a coroutine" }) end }); y = nil; collectgarbage()
end)()
print("end")
LUA
$AS $tmp/gcerr.lua > $tmp/gc.out 2> $tmp/gc.err; rc=$?
w() { grep -cxF "activeshell: warning: error in __gc ($1)" $tmp/gc.err; }
[ $rc = 0 ] && [ "$(cat $tmp/gc.out)" = end ] && [ "$(wc -l < $tmp/gc.err)" = 9 ] && [ "$(w "a table's message")" = 1 ] &&
  [ "$(w "util.error's object")" = 1 ] && [ "$(w "error object is a table value")" = 2 ] &&
  [ "$(w 42)" = 1 ] && [ "$(w 'line\nbreak')" = 1 ] && [ "$(w "error object is not a string")" = 1 ] &&
  [ "$(w "during the run")" = 1 ] && [ "$(w "in a coroutine")" = 1 ]
ok $? "an error object in a finalizer is named (its message, its type), one line each, exit 0 (rc=$rc): $(tr '\n' '|' < $tmp/gc.err)"
# the warning runs no Lua code inside the collector: a __tostring that
# collects ran the other finalizers inside this one's warning, their
# lines inside its line (incremental and generational mode)
for mode in incremental generational; do
    cat > $tmp/gcnest.lua <<LUA
warn("@on") collectgarbage("$mode")
local E = setmetatable({}, { __tostring = function() collectgarbage() collectgarbage("step") return "E" end })
for i = 1, 300 do setmetatable({}, { __gc = function() error(E) end }) end
collectgarbage() collectgarbage()
local t = {} for i = 1, 1000 do t[i] = { i } end
print(#t)
LUA
    $AS $tmp/gcnest.lua > $tmp/gc.out 2> $tmp/gc.err; rc=$?
    [ $rc = 0 ] && [ "$(cat $tmp/gc.out)" = 1000 ] && [ "$(wc -l < $tmp/gc.err)" = 300 ] &&
      [ "$(grep -cxF 'activeshell: warning: error in __gc (error object is a table value)' $tmp/gc.err)" = 300 ]
    ok $? "300 finalizers' errors whose __tostring collects ($mode): 300 warnings of one line each, the script goes on (rc=$rc, $(wc -l < $tmp/gc.err) lines)"
done
# a finalizer's error while a coroutine's to-be-closed variables run
# (coroutine.close, a wrap's close after its error): the object is on the
# closed coroutine's stack, which was not in the chain (the caller's top
# was named: "thread value", the wrap's own error)
cat > $tmp/gcclose.lua <<'LUA'
warn("@on")
local function closing() return setmetatable({}, { __close = function()
  for i = 1, 3 do setmetatable({}, { __gc = function() error({ message = "in a close" }) end }) end
  collectgarbage()
end }) end
local co = coroutine.create(function() local c <close> = closing() coroutine.yield() end)
coroutine.resume(co)
print(coroutine.close(co))
print(pcall(coroutine.wrap(function() local c <close> = closing() error({ message = "the wrap's error" }) end)))
LUA
$AS $tmp/gcclose.lua > $tmp/gc.out 2> $tmp/gc.err; rc=$?
[ $rc = 0 ] && [ "$(wc -l < $tmp/gc.err)" = 6 ] && [ "$(grep -cxF 'activeshell: warning: error in __gc (in a close)' $tmp/gc.err)" = 6 ]
ok $? "a finalizer's error while coroutine.close or a wrap's close runs a __close: its own object named, 6 lines (rc=$rc): $(sort -u $tmp/gc.err | tr '\n' '|')"
# a shell made in a finalizer that the program's close runs: Lua gives it
# no finalizer then, so it was never freed (LeakSanitizer); refused, said
# as the error of that __gc (a warning, shown after warn("@on"))
printf 'warn("@on")\nH = shell.globe{ntheta = 4, nphi = 6}\nH:save(%s)\nA = setmetatable({}, {__gc = function() local s = shell.globe{ntheta = 4, nphi = 6} end})\nB = setmetatable({}, {__gc = function() local c = H:clone() end})\nC = setmetatable({}, {__gc = function() local l = shell.load(%s) end})\n' "'$tmp/fin.ckpt'" "'$tmp/fin.ckpt'" > $tmp/fin.lua
$AS $tmp/fin.lua > $tmp/fin.out 2>&1; rc=$?
# (the load's is the library's error object, a table: its message is
# shown too, where Lua's warning said "error object is not a string")
[ $rc = 0 ] && [ "$(grep -c '^activeshell: warning: error in __gc (.*fin.lua:[45]: [a-z ]*: no shell can be made while the program ends' $tmp/fin.out)" = 2 ] &&
  [ "$(grep -c '^activeshell: warning: error in __gc (a clone or a load: no shell can be made while the program ends' $tmp/fin.out)" = 1 ] &&
  [ "$(grep -c '^activeshell: warning: error in __gc' $tmp/fin.out)" = 3 ] && [ "$(wc -l < $tmp/fin.out)" = 3 ]
ok $? "a shell made (globe, clone, load) in a finalizer at the program's end: refused, one line each (rc=$rc): $(tail -1 $tmp/fin.out)"
# and by every other way the state is closed: os.exit(code, true) closed
# it without the refusal (the shells made then were never freed), also
# from a coroutine; an error at the top level, and a SIGINT, go by main's end
for end in 'os.exit(0, true)' 'os.exit(1, true)' 'os.exit(false, true)' 'coroutine.wrap(function() os.exit(3, true) end)()' \
    'error("at the top")' 'os.execute("kill -INT $PPID")'; do
    want=0
    case $end in *'(1, true)'* | *false* | error*) want=1 ;; *'(3, true)'*) want=3 ;; *kill*) want=130 ;; esac
    { cat $tmp/fin.lua; echo "$end"; } > $tmp/fin_end.lua
    $AS $tmp/fin_end.lua > $tmp/fin.out 2>&1; rc=$?
    [ $rc = $want ] && [ "$(grep -c '^activeshell: warning: error in __gc (.*fin_end.lua:[45]: [a-z ]*: no shell can be made while the program ends' $tmp/fin.out)" = 2 ] &&
      [ "$(grep -c '^activeshell: warning: error in __gc (.*no shell can be made while the program ends' $tmp/fin.out)" = 3 ]
    ok $? "a shell made in a finalizer at the program's end by $end: refused, one line each, exit $want (rc=$rc): $(grep -c 'no shell can be made' $tmp/fin.out) refused"
done
# s:save and shell.load keep the watches' sides, not the rules (code): a
# loaded shell run without its rule installed again said nothing and went
# on as another run; now one warning line names it, the run goes on (exit
# 0). Installed again, no warning and the run's own continuation
cat > $tmp/norule.lua <<'LUA'
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.1
s:run { tmax = 500, steady = false }
shell.models.model1 {}:install(s)
s.pressure = 0.05
s:step(1000)
s:save(arg[1])
s:step(5000)
local b = shell.load(arg[1])
if arg[2] == "again" then shell.models.model1 {}:install(b) end
b:step(5000)
print(b:hash() == s:hash() and "same" or "other")
LUA
o=$($AS $tmp/norule.lua $tmp/norule.ck 2> $tmp/norule.err); rc=$?
[ $rc = 0 ] && [ "$o" = other ] && [ "$(wc -l < $tmp/norule.err)" = 1 ] &&
    grep -q '^activeshell: warning: checkpoint: 1 watch saved but 0 installed; .*shell.checkpoint.load(path, {rule})' $tmp/norule.err
ok $? "a loaded shell run without its rule: one warning line naming it, exit 0 ($(cat $tmp/norule.err))"
o=$($AS $tmp/norule.lua $tmp/norule.ck again 2> $tmp/norule.err); rc=$?
[ $rc = 0 ] && [ "$o" = same ] && [ ! -s $tmp/norule.err ]
ok $? "the rule installed again after shell.load: no warning, the run's own continuation ($o)"

# a hook or watch that stops the run by a value that is not a boolean
# (return #ids: most often a slip): the run stops as before, and its first
# such stop says what stopped it, in one line, with the callback's name
# (control characters escaped) and the value; true, false and nil say nothing
cat > $tmp/valstop.lua <<'LUA'
local shell = require "activeshell"
local kind = arg[1]
local s = shell.globe { dt = 1e-2 }
local values = { number = 3, float = 0.1, string = ("x"):rep(60), table = {}, ["true"] = true, ["false"] = false }
local v = values[kind]
s:on("after_step", function(sh) if sh.steps >= 2 then return v end end, { name = "my\nhook" })
print(s:run { tmax = 0.1 })
print(s:run { tmax = 0.2 })
LUA
for kind in number float string table true false; do
    o=$($AS $tmp/valstop.lua $kind 2> $tmp/valstop.err); rc=$?
    stops=$(echo "$o" | grep -c '^stopped')
    case $kind in
    number) want='^activeshell: note: after_step callback .my\\nhook. returned number 3, which stops the run (any value but nil and false does): return true to stop it, nothing to go on$' ;;
    float) want='returned number 0.1, which stops the run' ;;
    string) want='returned string "x\{40\}\.\.\.", which stops the run' ;;
    table) want='returned table, which stops the run' ;;
    *) want='' ;;
    esac
    if [ -n "$want" ]; then
        [ $rc = 0 ] && [ "$stops" = 2 ] && [ "$(wc -l < $tmp/valstop.err)" = 1 ] && grep -q "$want" $tmp/valstop.err
        ok $? "a hook returning a $kind stops the run, and its first stop says so in one line ($(tr '\\' / < $tmp/valstop.err))"
    else
        want_stops=0; [ $kind = true ] && want_stops=2
        [ $rc = 0 ] && [ ! -s $tmp/valstop.err ] && [ "$stops" = $want_stops ]
        ok $? "a hook returning $kind says nothing ($stops stops)"
    fi
done
cat > $tmp/valwatch.lua <<'LUA'
local shell = require "activeshell"
local s = shell.paper.prepare { dt = 1e-2 }
s.pressure = 0.05
s:watch { threshold = 0.05, name = "count", fn = function(_, ids) return #ids end }
print(s:run { tmax = 1000 })
LUA
o=$($AS $tmp/valwatch.lua 2> $tmp/valwatch.err); rc=$?
[ $rc = 0 ] && echo "$o" | grep -q '^stopped' && [ "$(wc -l < $tmp/valwatch.err)" = 1 ] &&
    grep -q "^activeshell: note: watch 'count' returned number [0-9]*, which stops the run" $tmp/valwatch.err
ok $? "a watch returning #ids stops the run at its first crossing, and says so ($(cat $tmp/valwatch.err))"

# a run at tmax whose springs still switch (model 3 chattering) points to
# window= in one note; quiet (-q), with window=, or with no recent switch, none
$AS scripts/model3.lua dt=1e-2 tmax=600 > /dev/null 2> $tmp/chat.err
[ "$(wc -l < $tmp/chat.err)" = 1 ] && grep -q '^activeshell: note: springs were still switching at tmax (the last at t=[0-9.]*), .*window=50 stops it once A and D/2R are stationary' $tmp/chat.err
ok $? "model 3 at tmax while its springs switch: one note pointing to window= ($(cat $tmp/chat.err | cut -c1-80))"
$AS -q scripts/model3.lua dt=1e-2 tmax=600 > /dev/null 2> $tmp/chat.err; q=$(wc -c < $tmp/chat.err)
$AS scripts/model3.lua dt=1e-2 tmax=700 window=50 > /dev/null 2> $tmp/chat.err; w=$(wc -c < $tmp/chat.err)
$AS scripts/model1.lua dt=1e-2 tmax=600 > /dev/null 2> $tmp/chat.err; m=$(wc -c < $tmp/chat.err)
[ "$q" = 0 ] && [ "$w" = 0 ] && [ "$m" = 0 ]
ok $? "no such note with -q ($q bytes), with window= ($w), or without a switch near tmax (model 1: $m)"
# with window=, a run whose three windows never closed before tmax could
# not have stopped by it: one note says so (it said nothing: window=1e300,
# or tmax=600 after t_on=500, ran to tmax as if the shape never settled)
$AS scripts/model3.lua dt=1e-2 tmax=600 window=50 > /dev/null 2> $tmp/chat.err
[ "$(wc -l < $tmp/chat.err)" = 1 ] && grep -q '^activeshell: note: springs were still switching at tmax=600, but only 2 windows of window=50 closed, and the stationary stop compares three' $tmp/chat.err
ok $? "window=50 at tmax=600: one note that three windows never closed ($(cut -c1-90 < $tmp/chat.err))"
$AS scripts/model3.lua dt=1e-2 tmax=700 window=1e300 > /dev/null 2> $tmp/chat.err
grep -q 'only 0 windows of window=1e+300 closed' $tmp/chat.err
ok $? "window=1e300: the note says no window closed ($(cut -c1-90 < $tmp/chat.err))"

# vtk.series under a prefix whose folder is a file: one line, no traceback
# (the sweep fuzzer's seed 910104: the core's mkdir error raised with one)
touch $tmp/afile
$AS -e "local s = shell.globe{ntheta=4, nphi=6} local v = shell.vtk.series(s, '$tmp/afile/o', 0.01)" > /dev/null 2> $tmp/vtkdir.err; rc=$?
[ $rc = 1 ] && [ "$(wc -l < $tmp/vtkdir.err)" = 1 ] && grep -q "^activeshell: cannot make folder '.*afile/': .*not a folder" $tmp/vtkdir.err
ok $? "vtk.series under a file for a folder: one line, exit 1 ($(head -c 120 $tmp/vtkdir.err))"
# the note of a stop by a value is one line of UTF-8 text whatever the
# script's bytes: a byte of no character (a name or string value with
# \255, Latin-1 text) is escaped as \ddd, as a control character is in
# every message (\n, \r, \ddd: one convention, as_lua_escape_byte); a
# long name is cut at a character with "..." and its quote closed (it
# was cut at 48 bytes, mid-character, the quote lost); a string value
# cut at 40 bytes keeps whole characters; NaN reads "nan" (the C
# library's "-nan"); a value's __tostring or __name is never run
cat > $tmp/valbytes.lua <<'LUA'
local shell = require "activeshell"
local s = shell.globe { dt = 1e-2 }
local odd = setmetatable({}, { __tostring = function() error("ran its __tostring") end, __name = "evil\n" })
local cases = {
  { "caf\233\255", "x" }, { ("n"):rep(11) .. ("\195\169"):rep(20), 1 }, { "v", "a" .. ("\195\169"):rep(30) },
  { "nan", 0 / 0 }, { "tbl", odd }, { "min", math.mininteger }, { "neg0", -0.0 },
}
for _, c in ipairs(cases) do
  local v = c[2]
  local id = s:on("after_step", function() return v end, { name = c[1] })
  s:run { tmax = s.t + 0.05 }
  s:remove(id)
end
print("done")
LUA
o=$($AS $tmp/valbytes.lua 2> $tmp/valbytes.err); rc=$?
[ $rc = 0 ] && [ "$o" = done ] && [ "$(wc -l < $tmp/valbytes.err)" = 7 ] && iconv -f UTF-8 -t UTF-8 $tmp/valbytes.err > /dev/null 2>&1 &&
    grep -q "callback 'caf\\\\233\\\\255' returned string \"x\"" $tmp/valbytes.err &&
    grep -q "callback 'n\{11\}\(é\)*\.\.\.' returned number 1," $tmp/valbytes.err &&
    grep -q 'returned string "a\(é\)\{19\}\.\.\.",' $tmp/valbytes.err &&
    grep -q "callback 'nan' returned number nan," $tmp/valbytes.err &&
    grep -q "callback 'tbl' returned table," $tmp/valbytes.err &&
    grep -q "callback 'min' returned number -9223372036854775808," $tmp/valbytes.err &&
    grep -q "callback 'neg0' returned number -0," $tmp/valbytes.err
ok $? "the notes of stops by odd values and names are 7 lines of UTF-8, cut at characters, quotes closed, no metamethod run ($(tr '\\' / < $tmp/valbytes.err | cut -c1-90 | tr '\n' '|'))"
echo "1..$n"
