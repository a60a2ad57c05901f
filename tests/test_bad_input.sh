#!/bin/sh
# Bad input, tried and listed: every case must fail with a clear first line
# on stderr that names the problem, a non-zero exit below 128 (no crash),
# and leave no half-written output behind.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then printf "ok %d - %s\n" $n "$2"; else printf "not ok %d - %s\n" $n "$2"; fi; }
printf 'local x = = 1\n' > $tmp/syntax.lua
printf 'for i = 1, 3 do\n' > $tmp/eof.lua
printf 'error("deliberate failure")\n' > $tmp/runtime.lua
printf 'this is not a checkpoint' > $tmp/garbage.ckpt
mkdir $tmp/adir
$AS -e 's = shell.globe{dt=1e-2} s:save(arg and "'$tmp'/good.ckpt" or "")' 2>/dev/null
head -c 2000 $tmp/good.ckpt > $tmp/truncated.ckpt 2>/dev/null
cp $tmp/good.ckpt $tmp/flipped.ckpt 2>/dev/null && printf '\377' | dd of=$tmp/flipped.ckpt bs=1 seek=200 conv=notrunc 2>/dev/null
cb() { # a script whose callback of the given kind fails
    cat > $tmp/cb_$1.lua <<LUA
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.1
$2
s:run { tmax = 2 }
LUA
    echo $tmp/cb_$1.lua
}
# expected pattern in the first stderr line | command
while IFS='|' read -r pat cmd; do
    [ -z "$pat" ] && continue
    case "$pat" in \#*) continue ;; esac
    eval "$AS $cmd" > $tmp/out 2> $tmp/err; rc=$?
    first=$(head -1 $tmp/err)
    if [ $rc -ne 0 ] && [ $rc -lt 128 ] && echo "$first" | grep -q -- "$pat"; then ok 0 "$cmd -> $first"
    else ok 1 "$cmd (rc=$rc) -> $first"; fi
done <<EOF_CASES
# scripts
syntax.lua:1:|$tmp/syntax.lua
eof.lua:.*expected|$tmp/eof.lua
deliberate failure|$tmp/runtime.lua
cannot open.*nosuch.lua|nosuch.lua
cannot read|$tmp/adir
# callbacks of every kind
after_step callback 'boom'.*cb_after|$(cb after 's:on("after_step", function() error("x") end, { name = "boom" })')
before_force callback 'boom'.*cb_before|$(cb before 's:on("before_force", function() error("x") end, { name = "boom" })')
watch 'rule'.*cb_watch|$(cb watch 's:watch { threshold = 0.2, fn = function() error("x") end }')
trigger predicate.*cb_pred|$(cb pred 's:on("after_step", function() end, { when = function() error("x") end })')
cb_proto.lua:3: pressure protocol returned nil, not a number (protocol.fn's function must return the pressure)|$(cb proto 'shell.protocol.fn(function() return nil end):install(s)')
cb_stop.*x|$(cb stop 'shell.stop.when(function() error("x") end, 1):install(s)')
instruction budget|$(cb budget 's:set_budget(1000) s:on("after_step", function() while true do end end)')
# key=value arguments of the bundled scripts
p=abc: a number is expected|scripts/model1.lua p=abc
exact_angle=true and angle=chord say two things|scripts/model1.lua exact_angle=true angle=chord
exact_angle=false and angle=exact say two things|scripts/model1.lua exact_angle=false angle=exact
checkpoint_every=100 saves to checkpoint=, which is not given|scripts/model1.lua checkpoint_every=100
p0 must be >= 0 (got -1)|scripts/model2.lua p0=-1
chi_c must be >= 0 (got -1): a curvature is never negative|examples/north.lua chi_c=-1
chi_c - band must be >= 0 (got chi_c=0.01, band=0.02)|scripts/model2.lua chi_c=0.01 band=0.02
models.model3: K_high must be >= 0 (got -5)|-e 'shell.models.model3{K_high=-5}'
models.model1: K_low must be a finite number|-e 'shell.models.model1{K_low="x"}'
rule: chi_c must be >= 0 (got -0.1)|-e 'shell.models.model1{chi_c=-0.1}'
stop.area_outside: lo must be <= hi (got lo=20000, hi=0)|-e 'shell.stop.area_outside(20000, 0)'
(command line):1: paper.run: the rule's install takes one parameter, but it is called as rule:install(s)|-e 'shell.paper.run("m", { install = function(s) s:watch{} end }, shell.paper.args({}, {}))'
(command line):1: paper.run: the rule must be a table (got the function shell.models.model1: call it, as shell.models.model1{})|-e 'shell.paper.run("m", shell.models.model1, shell.paper.args({}, {}))'
(command line):1: args: parameter tau needs {default, help}, as tau = { 5, "what it is" } (got number 5)|-e 'shell.paper.args({ tau = 5 }, {})'
(command line):1: args: parameter f needs {default, help} (got function)|-e 'shell.args({ f = print }, {})'
argument n=2.5: an integer is expected (the script declares n an integer, its default 3: a default written 3.0 takes any number)|-e 'shell.args({ n = { 3, "count" } }, { "n=2.5" })'
argument n=abc: an integer is expected$|-e 'shell.args({ n = { 3, "count" } }, { "n=abc" })'
ramp_time must be > 0 (got 0)|examples/ramp.lua ramp_time=0
model must be model1, model2 or model3 (got model4)|examples/branches.lua model=model4
half_width must be > 0 (got 0)|examples/band.lua half_width=0
K_high must be >= 0 (got -1)|examples/band.lua K_high=-1
need dp > 0 and lo < hi (got dp=0.0025 lo=0.08 hi=0.06)|examples/branches.lua lo=0.08 hi=0.06
plot= draws from out=, which is not given|examples/branches.lua plot=$tmp/never.png
p= is the staircase's: give lo=, hi= and dp=|examples/branches.lua p=0.07
p must be >= 0|scripts/model1.lua p=-0.1
dt must be a positive finite number|scripts/model1.lua dt=0
dt must be a positive finite number|scripts/model1.lua dt=-1e-3
finite number|scripts/model1.lua dt=1e999
a number is expected|scripts/model1.lua dt=nan
dt must be a positive finite number (got 9.99989e-321)|scripts/model1.lua dt=1e-320
dt must be a positive finite number (got 4.94066e-324)|scripts/model1.lua dt=5e-324
tmax must be > 0|scripts/model1.lua tmax=0
tmax=100 ends before the rule is switched on at t_on=500|scripts/model1.lua tmax=100
tmax=1 ends when the rule is switched on at t_on=1|scripts/model1.lua t_on=1 tmax=1 dt=0.01
tmax=0.5 ends before the rule is switched on at t_on=1|scripts/figures/point.lua t_on=1 tmax=0.5 dt=0.01
p0 must be >= 0 (got -1)|scripts/figures/point.lua p0=-1
dt=5000 is longer than the preparation (t_on=500)|scripts/time_to_answer.lua dt=5000
dt=1e+300 is longer than the preparation (t_on=500)|scripts/model1.lua dt=1e300
dt=600 is longer than the preparation|scripts/model2.lua dt=600
dt=10 is longer than the run after the switch (tmax - t_on = 5)|scripts/model3.lua t_on=20 tmax=25 dt=10
dt=10 is longer than the run (tmax=5)|scripts/passive.lua dt=10 tmax=5
every must be a positive finite number|scripts/model1.lua every=0
every must be a positive finite number|scripts/model1.lua out=$tmp/e.csv every=1e-320
vtol must be a positive finite number|scripts/model1.lua vtol=-1
vtol must be a positive finite number|scripts/model1.lua vtol=1e-320
integrator=leapfrog: one of exp, verlet|scripts/model1.lua integrator=leapfrog dt=1e-2 t_on=1
true or false|scripts/model1.lua exact_angle=maybe
symmetry=foo: one of none, axial|scripts/model1.lua symmetry=foo
integrator=dopri5 chooses its own steps|scripts/model1.lua symmetry=axial integrator=dopri5
does not locate switches inside a step|scripts/model1.lua symmetry=axial locate=true
unknown argument 'pressure'|scripts/model1.lua pressure=0.1
expected key=value|scripts/model1.lua 0.05
a number is expected|scripts/model3.lua band=wide
a number is expected|scripts/passive.lua p=high
p must be >= 0 (got -1)|scripts/stability_check.lua p=-1
the passive shell at p=1e+300 did not relax (diverged|scripts/stability_check.lua p=1e300
cannot write output|scripts/model1.lua out=/nonexistent/dir/x.csv
cannot write output|scripts/model1.lua out=$tmp/adir
# public functions with wrong types and ranges
nphi must be even|-e 'shell.globe{nphi=27}'
symmetry must be "none" or "axial"|-e 'shell.globe{symmetry="radial"}'
steps with a fixed-step method|-e 'shell.globe{integrator="dopri5", symmetry="axial"}'
vertex 5 is 0.1 off the C_28-symmetric|-e 's = shell.globe{} local x = s.x[5] s.x[5] = {x[1] + 0.1, x[2], x[3]} s.symmetry = "axial"'
nphi must be even|-e 'shell.globe{nphi=2}'
ntheta must be between 3|-e 'shell.globe{ntheta=2}'
R must be a positive|-e 'shell.globe{R=0/0}'
dt must be a positive|-e 'shell.globe{dt=0}'
number expected|-e 'shell.globe{R="big"}'
more than the limit|-e 'shell.globe{ntheta=2000, nphi=4000}'
K\[1\]: spring constant must be finite and >= 0|-e 's = shell.globe{} s.K[1] = -1'
out of range|-e 's = shell.globe{} s.K[9999] = 1'
(command line):1: position: vertex 0 out of range 1..394 (ids are 1-based)|-e 's = shell.globe{} print(s:position(0))'
read-only|-e 's = shell.globe{} s.kind[1] = "lat"'
no writable field|-e 's = shell.globe{} s.temperature = 300'
no writable field 'presure' (did you mean 'pressure'?)|-e 's = shell.globe{} s.presure = 0.1'
no writable field 'K' (it is a view of the springs: write its elements, s.K\[i\] = value)|-e 's = shell.globe{} s.K = 0.5'
no writable field 'curvature' (it is read-only)|-e 's = shell.globe{} s.curvature = 0.5'
K\[1\]: a number is expected (got string)|-e 's = shell.globe{} s.K[1] = "soft"'
l0\[2\]: a number is expected (got nil)|-e 's = shell.globe{} s.l0[2] = nil'
x\[1\]: a table {x, y, z} is expected (got number)|-e 's = shell.globe{} s.x[1] = 0/0'
v\[3\]: component 2 must be a finite number (got string)|-e 's = shell.globe{} s.v[3] = {0, "fast", 0}'
x\[2\]: component 3 must be a finite number (got inf)|-e 's = shell.globe{} s.x[2] = {0, 0, 1/0}'
area: call it with a colon, as s:area(...) (activeshell.shell expected as its object, got no value)|-e 's = shell.globe{} print(s.area())'
run: call it with a colon, as s:run(...)|-e 's = shell.globe{} s.run{tmax = 1}'
pressure must be finite|-e 's = shell.globe{} s.pressure = 1/0'
on: unknown point 'soon' (it takes before_force, after_step)|-e 's = shell.globe{} s:on("soon", print)'
positive integer|-e 's = shell.globe{} s:on("after_step", print, {every = -3})'
unknown quantity|-e 's = shell.globe{} s:watch{threshold=1, fn=print, quantity="colour"}'
no stop criterion|-e 's = shell.globe{} s:run{steady=false}'
# checkpoints
load:|-e 'shell.load("$tmp/garbage.ckpt")'
(command line):1: save: checkpoint: cannot write '/nonexistent/a.ck'|-e 'shell.globe{}:save("/nonexistent/a.ck")'
load:|-e 'shell.load("$tmp/truncated.ckpt")'
load:|-e 'shell.load("$tmp/flipped.ckpt")'
load:|-e 'shell.load("$tmp/none.ckpt")'
load:|scripts/model1.lua dt=1e-2 prep=$tmp/garbage.ckpt
# the program's own options
option '-e' needs an argument|-e
unknown option '--frobnicate'|--frobnicate
option '--help' takes no argument (got '--help=1')|--help=1
option '--ver' is ambiguous (--verbose, --version)|--ver
option '--execute' needs an argument|--exec
needs a size in MB|--max-memory lots -e 'print(1)'
memory cap of 20 MB|--max-memory 20 -e 'local t = {} for i = 1, 1e8 do t[i] = i end'
EOF_CASES
[ $n -ge 40 ]; ok $? "at least 40 bad inputs tried ($n)"

# An error that quotes a line break or another control character (a file
# name, a value, a message) is still one line: the character is escaped
NL='
'
one_line() { # $1: what; the command is the rest
    what=$1; shift
    "$@" > $tmp/out 2> $tmp/err; rc=$?
    lines=$(sed '/^stack traceback:/,$d' $tmp/err | wc -l)
    [ $rc -ne 0 ] && [ $rc -lt 128 ] && [ "$lines" -eq 1 ] && grep -q '\\n\|\\001' $tmp/err
    ok $? "$what: one line, escaped (rc=$rc, $lines lines): $(head -1 $tmp/err)"
}
one_line "a script's name" $AS "$tmp/no${NL}such.lua"
one_line "s:save's file" $AS -e 'shell.globe{dt=1e-2}:save("/nonexistent/a\nb")'
one_line "util.open's file" $AS -e 'require("activeshell.util").open("/nonexistent/a\nb")'
one_line "out=" $AS scripts/model1.lua dt=1e-2 "out=/nonexistent/a${NL}b.csv"
one_line "a value of a model script" $AS scripts/model1.lua "p=0.05${NL}x"
one_line "a parameter's name" $AS scripts/model1.lua "p${NL}x=1"
one_line "TMPDIR (util.temp_dir)" env "TMPDIR=/nonexistent/a${NL}b" $AS -e 'require("activeshell.util").temp_dir()'
one_line "a script's own error" $AS -e 'error("x\1y")'
one_line "a callback's error" $AS -e 's = shell.globe{dt=1e-2} s:on("after_step", function() error("a\nb") end) s:step()'
one_line "a script given on standard input" sh -c "printf 'error(\"a\\\\nb\")' | $AS -"
one_line "a script argument given twice" $AS scripts/model1.lua p=1 "p=2${NL}x"
one_line "an unknown long option" $AS "--zz${NL}x"
one_line "an option's stray argument" $AS "--quiet=${NL}x"
one_line "--max-memory's size" $AS -m "1${NL}x" -e 1
one_line "a callback's name" $AS -e 's = shell.globe{dt=1e-2} s:on("after_step", function() error("boom") end, {name = "n\nx"}) s:step()'
# a message that quotes the words of a traceback gets the real one after it
$AS -e 'error("x\nstack traceback:\nINJECT")' > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 1 ] && ! grep -qx 'INJECT' $tmp/err && grep -q 'x\\nstack traceback:\\nINJECT' $tmp/err && grep -qx 'stack traceback:' $tmp/err
ok $? "a message quoting 'stack traceback:' is escaped and the real traceback follows: $(head -1 $tmp/err)"
# a callback's traceback keeps its lines through a coroutine (wrap puts a
# position before the message, and it was flattened into the first line)
$AS -e 's = shell.globe{dt=1e-2} s:on("after_step", function() error("a\nb") end) coroutine.wrap(function() s:step() end)()' > $tmp/out 2> $tmp/err
[ "$(grep -c 'stack traceback:' $tmp/err)" = 1 ] && grep -qx 'stack traceback:' $tmp/err && grep -q "in method 'step'" $tmp/err && head -1 $tmp/err | grep -q 'a\\nb$'
ok $? "a callback's error through a coroutine: one escaped line, then its one traceback: $(head -1 $tmp/err)"
printf 'error("a\\nINJECT")\n' | $AS -i > $tmp/out 2> $tmp/err
! grep -qx 'INJECT' $tmp/err && grep -q 'a\\nINJECT' $tmp/err
ok $? "the REPL prints an error on one line too: $(head -1 $tmp/err)"
# a NUL byte in a message ended it there (the printer took it for a C
# string, and so did the traceback's maker): the rest is escaped, \000
$AS -e 'error("a\0b: the rest")' > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 1 ] && head -1 $tmp/err | grep -q 'a\\000b: the rest$' && grep -qx 'stack traceback:' $tmp/err
ok $? "a message with a NUL byte is printed whole, the NUL escaped (rc=$rc): $(head -1 $tmp/err)"
printf 'error({message = "m\\0n: the rest"})\n' | $AS -i > $tmp/out 2> $tmp/err
[ "$(cat $tmp/err)" = 'm\000n: the rest' ]; ok $? "... an error object's message too, in the REPL: $(cat $tmp/err)"
ls $tmp/adir | grep -q . ; [ $? -ne 0 ]; ok $? "no output left behind in a refused output directory"
# a wrong value with a NUL byte, quoted back by a C usage error, ended at
# the NUL (formatted on with %s: "a\0b" quoted "a"): escaped, whole
for code in 's.integrator = "ab\0cd"' 's:position("ab\0cd")' 'shell.globe{integrator = "ab\0cd"}' 's:set_budget("ab\0cd")'; do
    $AS -e "local s = shell.globe{ntheta = 4, nphi = 4} $code" > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -qF 'ab\000cd' $tmp/err
    ok $? "$code: the value quoted whole, its NUL escaped (rc=$rc): $(cat $tmp/err)"
done
# a chunk's name with a line break split its traceback line in two: each
# traceback line is one line, the name escaped (\n) as in the message
for name in '=two\nlines' '@file\nname.lua' '=cr\rand\001'; do
    $AS -e "local f = load('local x = nil + 1', '$name') f()" > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 1 ] && [ "$(wc -l < $tmp/err)" = 4 ] && sed -n 3p $tmp/err | grep -q ":1: in local 'f'$" &&
        ! grep -v '^activeshell: \|^stack traceback:$\|^	' $tmp/err
    ok $? "a chunk named $name: its traceback lines whole (rc=$rc): $(tr '\n' '|' < $tmp/err)"
done
# a script's whole name at FILE:LINE, however long its path (a long
# TMPDIR, a deep folder): Lua cuts a chunk's name to 60 bytes ("...tail")
# in error's position, a runtime error's, a syntax error's and the
# traceback's, and the library's util.where and the C usage errors used
# that cut name too
long=$tmp/$(printf 'a%.0s' $(seq 1 100))/$(printf 'b%.0s' $(seq 1 100))/$(printf 'c%.0s' $(seq 1 100))
mkdir -p $long
long_case() { # NAME WANT_RC LINE_WANTED CODE: the code as $long/NAME.lua
    printf '%b' "$4" > $long/$1.lua
    $AS $long/$1.lua > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = $2 ] && head -1 $tmp/err | grep -qF "$3"
    ok $? "a script by a path of ${#long}+ bytes, $1: its whole name in the message (rc=$rc): $(head -1 $tmp/err | cut -c1-40)...$(head -1 $tmp/err | rev | cut -c1-50 | rev)"
}
long_case error 1 "activeshell: $long/error.lua:2: boom" 'local x = 1\nerror("boom")\n'
grep -qF "$long/error.lua:2: in main chunk" $tmp/err; ok $? "... and in its traceback"
long_case runtime 1 "activeshell: $long/runtime.lua:2: attempt to index" 'local t\nlocal y = t.x\n'
long_case callback 1 "$long/callback.lua:2: in the hook" 'local s = shell.globe { ntheta = 4, nphi = 6 }\ns:on("after_step", function() error("in the hook") end)\ns:run { tmax = 1 }\n'
long_case usage_c 2 "activeshell: $long/usage_c.lua:2: threads must be" 'local s = shell.globe { ntheta = 4, nphi = 6 }\ns.threads = 0\n'
long_case usage_lua 2 "activeshell: $long/usage_lua.lua:1: bad x" 'shell.util.misuse("bad %s", "x")\n'
long_case syntax 1 "activeshell: $long/syntax.lua:1: unexpected symbol" 'local x = = 1\n'
printf 'local M = {}\nfunction M.f() error("in the module") end\nreturn M\n' > $long/mod.lua
long_case module 1 "activeshell: $long/mod.lua:2: in the module" "dofile('$long/mod.lua').f()\n"
# a wrong value quoted by a C usage error stays a bounded line: a 1 MB
# string (or a table faking a __name of 1 MB) was quoted whole
big='string.rep("x", 1000000)'
for call in "s.integrator = $big" "shell.globe{ntheta = 4, nphi = 6, integrator = $big}" "s.pole = $big" \
    "s.symmetry = $big" "shell.globe{ntheta = 4, nphi = 6, symmetry = $big}" "s:set_budget($big)" "s:step($big)" \
    "s:step(setmetatable({}, {__name = $big}))" "require('activeshell.core').kill(setmetatable({}, {__name = $big}))"; do
    $AS -e "s = shell.globe{ntheta = 4, nphi = 6} $call" > $tmp/big.out 2>&1; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/big.out)" = 1 ] && [ "$(wc -c < $tmp/big.out)" -lt 300 ] && grep -q 'xxx\.\.\.' $tmp/big.out
    ok $? "a 1 MB wrong value is quoted cut, one line under 300 bytes, exit 2: $call (rc=$rc, $(wc -c < $tmp/big.out) bytes)"
done
echo "1..$n"
