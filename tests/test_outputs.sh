#!/bin/sh
# Outputs and the shell (issue 12, classes 3, 4's sweep driver and 6): a
# failed write ends the run with one line naming the path and the reason,
# never leaving a partial file under the final name; a device or FIFO is
# never replaced; conflicts and bad folders are refused before any work; a
# FIFO is never opened for reading; no path or value reaches a shell
# unquoted; a signal to the sweep driver stops its workers and keeps the
# rows that finished. AS=./activeshell-san runs it under the sanitizers.
n=0; AS=${AS:-./activeshell}; tmp=$(mktemp -d); mounts=""
cleanup() { for m in $mounts; do umount "$m" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
now() { date +%s%N; }
# fails PATTERN CMD...: exit status 1 or 2 (not a crash, not a timeout), the
# first line of stderr matches PATTERN, and no result line was printed
fails() {
    pat=$1; shift
    timeout 60 "$@" > $tmp/out 2> $tmp/err; rc=$?
    first=$(head -1 $tmp/err)
    [ $rc -ne 0 ] && [ $rc -lt 124 ] && echo "$first" | grep -q -- "$pat" && ! grep -q '^result' $tmp/out
    r=$?
    [ $r -ne 0 ] && echo "#   rc=$rc: $first"
    return $r
}
mkfifo $tmp/fifo
M1="scripts/model1.lua p=0.05 dt=1e-2"

# ---- targets that are not regular files: written through or refused, never replaced
fails "cannot write output '/dev/full': No space left on device" $AS $M1 tmax=600 out=/dev/full && [ $(wc -l < $tmp/err) = 1 ]
ok $? "out=/dev/full: one line with the path and the reason"
fails "checkpoint: cannot write '/dev/full': No space left on device" $AS -e 'shell.globe{}:save("/dev/full")' && [ $(wc -l < $tmp/err) = 1 ]
ok $? "s:save('/dev/full'): the reason, not a replaced device"
fails "cannot write the result line to standard output: No space left on device" sh -c "$AS scripts/passive.lua p=0.1 dt=1e-2 > /dev/full"
ok $? "standard output on /dev/full: the result line's loss is an error, not exit 0"
[ -c /dev/full ] && [ -c /dev/null ]; ok $? "/dev/full and /dev/null are still character devices"
$AS $M1 tmax=600 out=/dev/null checkpoint=/dev/null > $tmp/out 2>&1 && grep -q '^result status=tmax' $tmp/out && [ -c /dev/null ]
ok $? "out=/dev/null checkpoint=/dev/null: written through"
# a picture to a character device: gnuplot loses a failed write there
# (a snapshot to /dev/full exited 0); it is drawn to a scratch file, then
# written to the device through checked writes
if command -v gnuplot >/dev/null 2>&1; then
    ln -s /dev/full $tmp/full.png; ln -s /dev/null $tmp/null.png
    fails "cannot write picture '$tmp/full.png': No space left on device" $AS -e "shell.globe{}:snapshot('$tmp/full.png')" && [ $(wc -l < $tmp/err) = 1 ]
    ok $? "a picture to /dev/full (a link named .png): one line, the path and the reason"
    $AS -e "shell.plot.series{data = {columns = {t = {1, 2}, A = {1, 2}}}, y = 'A', out = '$tmp/null.png'}" > $tmp/out 2>&1; rc=$?
    [ $rc = 0 ] && [ -L $tmp/null.png ] && [ -c /dev/null ]; ok $? "a picture to /dev/null: written through, the link and the device left (rc=$rc)"
fi
for arg in out checkpoint prep; do
    fails "a FIFO" $AS $M1 tmax=600 $arg=$tmp/fifo
    ok $? "$arg=FIFO refused before the work, never opened"
done
fails "a character device" $AS $M1 tmax=600 prep=/dev/full
ok $? "prep=/dev/full: not a regular file"
fails "not a regular file (a FIFO)" timeout 10 $AS -e "shell.load('$tmp/fifo')"
ok $? "shell.load(FIFO) refused without blocking"
fails "a FIFO" timeout 10 $AS -e "shell.checkpoint.load('$tmp/fifo')"
ok $? "checkpoint.load(FIFO) refused without blocking"
fails "a FIFO" timeout 10 $AS -e "shell.globe{}:save('$tmp/fifo')"
ok $? "s:save(FIFO) refused without blocking"
[ -p $tmp/fifo ]; ok $? "the FIFO is still a FIFO"
# a symbolic link at an output's name: the .tmp renamed onto it would
# replace the link by a file (the link lost, its target stale); refused in
# one line before any work, the link and its target left as they were
mkdir -p $tmp/ln/dir $tmp/ln/ro; echo kept > $tmp/ln/file; echo kept > $tmp/ln/ro/file; chmod 555 $tmp/ln/ro
ln -s file $tmp/ln/to_file; ln -s nowhere $tmp/ln/dangling; ln -s loop_b $tmp/ln/loop_a; ln -s loop_a $tmp/ln/loop_b
ln -s dir $tmp/ln/to_dir; ln -s ro/file $tmp/ln/to_ro
links_kept() {
    [ -L $tmp/ln/to_file ] && [ -L $tmp/ln/dangling ] && [ -L $tmp/ln/loop_a ] && [ -L $tmp/ln/to_dir ] && [ -L $tmp/ln/to_ro ] &&
    [ "$(cat $tmp/ln/file)" = kept ] && [ "$(cat $tmp/ln/ro/file)" = kept ] && [ ! -e $tmp/ln/nowhere ] &&
    [ -z "$(ls $tmp/ln/dir)" ] && [ -z "$(ls $tmp/ln | grep -e tmp -e ok)" ]
}
for l in to_file:"to 'file')" dangling:"which is not there" loop_a:"a loop of links" to_ro:"to 'ro/file')" to_dir:"it is a directory"; do
    name=${l%%:*}; pat=${l#*:}
    for arg in out checkpoint; do
        fails "$pat" $AS $M1 tmax=600 $arg=$tmp/ln/$name && [ $(wc -l < $tmp/err) = 1 ] && links_kept
        ok $? "$arg= a link ($name): refused in one line before the work, the link kept"
    done
done
for call in "s:save(L)" "s:export(L)" "s:write_vtk(L)" "s:write_vtk(L .. '.ok', {faces = L})" "shell.util.write_file(L, 'x')" \
            "shell.output.csv(L, shell.output.series_columns):close()" "shell.vtk.write_pvd(L, {})"; do
    for name in to_file dangling loop_a to_ro; do
        fails "symbolic link" $AS -e "local s = shell.globe{ntheta = 6, nphi = 8} local L = '$tmp/ln/$name' $call" &&
            [ $(wc -l < $tmp/err) = 1 ] && links_kept
        ok $? "$call to a link ($name): refused in one line, the link kept"
    done
done
$AS -e "shell.util.write_file('$tmp/ln/to_dir/through', 'x')" && [ -f $tmp/ln/dir/through ] && rm $tmp/ln/dir/through
ok $? "a linked folder on the way is followed (only the last name is refused)"
chmod 755 $tmp/ln/ro

# ---- only an explicit close publishes: an error, the end of the program,
# os.exit and a second signal leave neither the file nor its .tmp
C="local w = shell.output.csv('$tmp/fin.csv', shell.output.series_columns) w:row(shell.globe{}:observe())"
$AS -e "$C error('boom')" 2>/dev/null
[ ! -e $tmp/fin.csv ] && [ ! -e $tmp/fin.csv.tmp ]; ok $? "an error before the close: no CSV, no .tmp"
$AS -e "$C" 2>/dev/null
[ ! -e $tmp/fin.csv ] && [ ! -e $tmp/fin.csv.tmp ]; ok $? "the end of the program (lua_close) without a close: no CSV, no .tmp"
$AS -e "$C os.exit(0, true)" 2>/dev/null
[ ! -e $tmp/fin.csv ] && [ ! -e $tmp/fin.csv.tmp ]; ok $? "os.exit(0, true) without a close: no CSV, no .tmp"
$AS -e "$C local x <close> = w error('boom')" 2>/dev/null
[ ! -e $tmp/fin.csv ] && [ ! -e $tmp/fin.csv.tmp ]; ok $? "__close on an error: no CSV, no .tmp"
# two signals: the first stops the run, the second stops the script in a loop
cat > $tmp/sig2.lua <<LUA
local rec = shell.output.csv('$tmp/sig.csv', shell.output.series_columns)
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.1
io.stdout:write("go\n"); io.stdout:flush()
while true do rec:row(s:observe()) end
LUA
$AS $tmp/sig2.lua > $tmp/sig.out 2>/dev/null & pid=$!
i=0; while [ $i -lt 100 ] && ! grep -q go $tmp/sig.out 2>/dev/null; do sleep 0.05; i=$((i + 1)); done
kill -INT $pid; sleep 0.2; kill -INT $pid; wait $pid; rc=$?
[ $rc = 130 ] && [ ! -e $tmp/sig.csv ] && [ ! -e $tmp/sig.csv.tmp ]; ok $? "a second SIGINT in the middle of the rows: exit $rc, no CSV, no .tmp"

# ---- conflicts, refused before any work
echo old > $tmp/x
for pair in "out=$tmp/x checkpoint=$tmp/x" "out=$tmp/x prep=$tmp/./x" "checkpoint=$tmp/x prep=$tmp//x"; do
    fails "name the same file" $AS $M1 $pair
    ok $? "$pair: refused"
done
[ "$(cat $tmp/x)" = old ]; ok $? "the file named twice is untouched"
fails "NUL byte" $AS -e 'shell.output.csv("'$tmp'/n\0ul.csv", shell.output.series_columns)'
ok $? "an output name with a NUL byte is refused"
fails "NUL byte" $AS -e 'shell.globe{}:save("'$tmp'/n\0ul.ckpt")'
ok $? "a checkpoint name with a NUL byte is refused"
[ ! -e $tmp/n ]; ok $? "nothing written under the name cut at the NUL"
# a prepared state of another network, with the right recipe
$AS -e 'shell.globe{dt=1e-2, ntheta=8, nphi=8}:save("'$tmp'/other.ckpt", "prepared dt=0.01 p0=0.1 t_on=500 integrator=exp")'
fails "another network" $AS $M1 prep=$tmp/other.ckpt
ok $? "prep= made for another network is refused"
# a preparation at a dt 3e-16 from the run's: its recipe said dt=0.01 in
# 12 digits, and a run at dt=0.01 loaded it (the result line said 0.01)
$AS scripts/model1.lua p=0.05 dt=0.0100000000000003 tmax=600 prep=$tmp/near.ckpt > /dev/null
fails "holds another preparation (prepared dt=0.0100000000000003 " $AS scripts/model1.lua p=0.05 dt=0.01 tmax=600 prep=$tmp/near.ckpt
ok $? "prep= made at a dt 3e-16 away is another preparation"
$AS -e 'local s = shell.globe{dt=0.0100000000000003} s.pressure = 0.1 s:save("'$tmp'/old.ckpt", "prepared dt=0.01 p0=0.1 t_on=500 integrator=exp")'
fails "was made with dt=0.0100000000000003, not 0.01" $AS scripts/model1.lua p=0.05 dt=0.01 tmax=600 prep=$tmp/old.ckpt
ok $? "an older file whose 12-digit recipe matches is refused by the dt its state holds"
for m in dopri5 bs32; do
    $AS scripts/model1.lua integrator=$m t_on=2 tmax=3 dt=0.01 prep=$tmp/ad_$m.ckpt > /dev/null 2>&1
    $AS scripts/model1.lua integrator=$m t_on=2 tmax=3 dt=0.01 prep=$tmp/ad_$m.ckpt > $tmp/out 2>&1; rc=$?
    [ $rc = 0 ] && grep -q '^result' $tmp/out; ok $? "prep= made with $m loads on its next use (its dt adapted; rc=$rc)"
done

# ---- missing and read-only folders: refused before the work (which takes
# seconds at dt=1e-3; the refusal is immediate)
ro=$tmp/ro; mkdir $ro
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=64k,ro none $ro 2>/dev/null; then mounts="$mounts $ro"; else chmod 555 $ro; fi
for d in $tmp/missing $ro; do
    for arg in out checkpoint prep; do
        t0=$(now)
        fails "cannot write" $AS scripts/model1.lua p=0.05 dt=1e-3 $arg=$d/f
        r=$?; ms=$(( ($(now) - t0) / 1000000 ))
        [ $r = 0 ] && [ $ms -lt 3000 ]; ok $? "$arg= in $(basename $d) folder: refused in $ms ms, before the preparation"
    done
    t0=$(now)
    fails "cannot write" $AS scripts/sweep.lua script=scripts/model1.lua p=0.05,0.06 dt=1e-3 out=$d/s.csv
    r=$?; ms=$(( ($(now) - t0) / 1000000 ))
    [ $r = 0 ] && [ $ms -lt 3000 ]; ok $? "sweep out= in $(basename $d) folder: refused in $ms ms, before the first point"
done

# ---- a full disk: the run fails naming the path and the reason; the old
# file is kept whole, no .tmp is left
if [ "$(id -u)" = 0 ] && mkdir $tmp/full && mount -t tmpfs -o size=64k none $tmp/full 2>/dev/null; then
    mounts="$mounts $tmp/full"
    echo old > $tmp/full/x.csv; echo old > $tmp/full/c.ckpt; echo old > $tmp/full/s.csv
    cat /dev/zero > $tmp/full/filler 2>/dev/null
    fails "cannot write output '$tmp/full/x.csv': No space left on device" $AS $M1 tmax=600 out=$tmp/full/x.csv && [ $(wc -l < $tmp/err) = 1 ]
    ok $? "out= on a full disk: one line, the path and the reason"
    fails "cannot write '$tmp/full/c.ckpt': No space left on device" $AS $M1 tmax=600 checkpoint=$tmp/full/c.ckpt && [ $(wc -l < $tmp/err) = 1 ]
    ok $? "checkpoint= on a full disk: the path and the reason"
    fails "No space left on device" env TMPDIR=$tmp $AS scripts/sweep.lua script=scripts/passive.lua p=0.1 dt=1e-2 out=$tmp/full/s.csv
    ok $? "sweep out= on a full disk: the path and the reason"
    if command -v gnuplot >/dev/null 2>&1; then
        fails "full/a.png" $AS -e "shell.globe{}:snapshot('$tmp/full/a.png')"
        ok $? "a picture on a full disk: an error naming it"
        [ ! -e $tmp/full/a.png ] && [ ! -e $tmp/full/a.png.tmp ]; ok $? "no partial picture"
    fi
    [ "$(cat $tmp/full/x.csv)$(cat $tmp/full/c.ckpt)$(cat $tmp/full/s.csv)" = oldoldold ]
    ok $? "the old CSV, checkpoint and sweep rows are whole"
    [ -z "$(ls $tmp/full | grep '\.tmp$')" ]; ok $? "no .tmp left on the full disk"
fi

# a disk with room for one checkpoint: the first save fits, the next (its
# .tmp beside the old one) does not; the run stops there, keeps its out=
# (elsewhere) and its result line (both were thrown away), reports the
# save in one line after them, and the last whole checkpoint stays loadable
if [ "$(id -u)" = 0 ] && mkdir $tmp/small && mount -t tmpfs -o size=64k none $tmp/small 2>/dev/null; then
    mounts="$mounts $tmp/small"
    timeout 60 $AS $M1 tmax=600 out=$tmp/small.csv checkpoint=$tmp/small/c.ckpt checkpoint_every=500 > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 1 ] && head -1 $tmp/err | grep -q "cannot write '$tmp/small/c.ckpt': No space left on device"
    ok $? "checkpoint_every= on a disk that fills: the run stops with one line naming the path (rc=$rc: $(head -1 $tmp/err))"
    [ $(wc -l < $tmp/err) = 1 ]; ok $? "... one line only, no traceback"
    grep -q '^result status=stopped .*stopped_by=checkpoint' $tmp/out && [ -s $tmp/small.csv ] && [ ! -e $tmp/small.csv.tmp ] &&
        [ "$(tail -1 $tmp/small.csv | cut -d, -f1)" = "$(sed 's/.* t=\([^ ]*\) .*/\1/' $tmp/out)" ]
    ok $? "... the result line and out= up to the failed save kept ($(tail -1 $tmp/small.csv | cut -d, -f1))"
    $AS -e "local s = shell.load('$tmp/small/c.ckpt') assert(s.steps > 0)" && [ ! -e $tmp/small/c.ckpt.tmp ]
    ok $? "the last checkpoint is whole and loads, no .tmp left"
fi

# a refused resume= puts a killed run's rows back in out='s .tmp (the
# continuation's open wrote over them; their only copy is in memory): with
# a plain io.open, unchecked, a disk that filled meanwhile (here by the
# rule's restore, during the load) lost them silently; now the write is
# checked and atomic (a new file renamed over the .tmp), and its failure
# said in one line after the refusal's. On a disk that was full before
# (their own room given back by the open), they are put back whole.
if [ "$(id -u)" = 0 ] && mkdir $tmp/back && mount -t tmpfs -o size=64k none $tmp/back 2>/dev/null; then
    mounts="$mounts $tmp/back"
    cat > $tmp/fill.lua <<'LUA'
local a = shell.paper.args()
local rule = shell.models.model1 { chi_c = a.chi_c }
local restore = rule.restore
function rule.restore(self, t)
  local fill = os.getenv("AS_TEST_FILL")
  if fill then os.execute("cat /dev/zero > '" .. fill .. "' 2>/dev/null") end
  return restore(self, t)
end
shell.paper.run("model1", rule, a)
LUA
    # (a whole run's file as its .tmp: a killed run's, cut at its last
    # checkpoint; the checkpoint made as one older than its record of
    # out='s bytes, which keeps the .tmp where it is, never rewritten)
    $AS $tmp/fill.lua p=0.05 dt=1e-2 tmax=600 out=$tmp/back/k.csv checkpoint=$tmp/k.new > /dev/null 2>&1
    $AS -e "local s, st = shell.checkpoint.load('$tmp/k.new') st.paper.out = nil
      local o = {} for k, v in pairs(st) do o[k] = { state = function() return v end } end
      shell.checkpoint.save(s, '$tmp/k.ckpt', o)"
    mv $tmp/back/k.csv $tmp/back/k.csv.tmp; cp $tmp/back/k.csv.tmp $tmp/k.killed
    AS_TEST_FILL=$tmp/back/filler timeout 60 $AS $tmp/fill.lua resume=$tmp/k.ckpt tmax=700 p=0.3 out=$tmp/back/k.csv > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 2 ] && [ $(wc -l < $tmp/err) = 2 ] && head -1 $tmp/err | grep -q "the run it holds has p=0.05, not 0.3" &&
        sed -n 2p $tmp/err | grep -q "cannot put the killed run's rows ($(wc -c < $tmp/k.killed) bytes) back in '$tmp/back/k.csv.tmp': No space left on device"
    ok $? "a refused resume= whose killed rows cannot go back (the disk filled during its load): said in one line after the refusal (rc=$rc: $(sed -n 2p $tmp/err))"
    [ -z "$(ls $tmp/back | grep -v '^filler$' | grep -v '^k.csv.tmp$')" ] && [ ! -e $tmp/back/k.csv ]
    ok $? "... no file but the .tmp left, nothing published ($(ls $tmp/back | tr '\n' ' '))"
    rm -f $tmp/back/filler; cp $tmp/k.killed $tmp/back/k.csv.tmp; cat /dev/zero > $tmp/back/filler 2>/dev/null
    timeout 60 $AS $tmp/fill.lua resume=$tmp/k.ckpt tmax=700 p=0.3 out=$tmp/back/k.csv > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 2 ] && [ $(wc -l < $tmp/err) = 1 ] && cmp -s $tmp/k.killed $tmp/back/k.csv.tmp
    ok $? "a refused resume= on a disk full before it: the killed rows put back whole (rc=$rc)"
    # with the record (a checkpoint of now), the .tmp is never rewritten
    rm -f $tmp/back/filler; ino=$(stat -c %i $tmp/back/k.csv.tmp)
    AS_TEST_FILL=$tmp/back/filler timeout 60 $AS $tmp/fill.lua resume=$tmp/k.new tmax=700 p=0.3 out=$tmp/back/k.csv > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 2 ] && [ $(wc -l < $tmp/err) = 1 ] && cmp -s $tmp/k.killed $tmp/back/k.csv.tmp && [ "$(stat -c %i $tmp/back/k.csv.tmp)" = $ino ]
    ok $? "... and one whose checkpoint records out='s rows, on the disk that fills: the .tmp left as it was, the same file (rc=$rc)"
fi

# ---- no string reaches a shell: a folder named with $(...), backticks and '
H="$tmp/\$(touch PWNED)\`touch PWNED\`'q"
mkdir -p "$H"; cp scripts/passive.lua "$H/passive.lua"
cat > $tmp/inject.lua <<'LUA'
local H = arg[1]
local util = shell.util
util.mkdir_p(H .. "/sub/$(touch PWNED)")
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.1
local rec = shell.plot.recorder(s, { period = 1 })
s:run { tmax = 3, steady = false }
if shell.plot.available() then
  s:snapshot(H .. "/shape.png")
  s:plot { y = "A", out = H .. "/area.png" }
  local frames = { shell.plot.capture(s), shell.plot.capture(s) }
  shell.plot.movie(frames, H .. "/movie", { gif = true })
end
os.remove(H .. "/shape.png") -- show draws it again and prints the path
s:show(H .. "/shape.png")
local rows = shell.sweep.run { script = H .. "/passive.lua", args = { dt = 1e-2, tmax = 5 }, points = { { p = 0.1 },
  { p = "$(touch PWNED)" }, { p = "`touch PWNED`" }, { p = "';touch PWNED;'" } }, dir = H .. "/sweep",
  out = H .. "/sweep.csv", workers = 2, allow_failures = true }
print("rows", #rows, rows[1].status)
local L = dofile(arg[2] .. "/scripts/chart_lib.lua")
L.mkdir(H .. "/chart/$(touch PWNED)")
L.gnuplot(H .. "/chart/c", { "$d << EOD\n1 2\n2 3\nEOD" }, "plot $d with lines", { 300, 200 })
local F = dofile(arg[2] .. "/scripts/figures/lib.lua")
F.mkdir(H .. "/fig/$(touch PWNED)")
LUA
(cd $tmp && DISPLAY= "$OLDPWD/$AS" -q $tmp/inject.lua "$H" "$OLDPWD" > $tmp/inj.out 2> $tmp/inj.err)
rc=$?
[ $rc = 0 ] && grep -q "^rows	4	tmax" $tmp/inj.out && [ -d "$H/sub/\$(touch PWNED)" ] && [ -d "$H/chart/\$(touch PWNED)" ] \
    && [ -d "$H/fig/\$(touch PWNED)" ]
ok $? "plots, movie, show, sweep and mkdir work in a folder named with \$(...), backticks and ' (rc=$rc)"
[ -z "$(find $tmp -name PWNED)" ] && [ ! -e PWNED ]; ok $? "no command in a path or value ran (no PWNED)"
if command -v gnuplot >/dev/null 2>&1; then
    [ -s "$H/shape.png" ] && [ -s "$H/area.png" ] && [ -s "$H/movie/frame_0002.png" ] && [ -s "$H/chart/c.png" ]
    ok $? "the pictures are there"
fi

# ---- scripts/sweep.lua's out= keeps the documented columns: the swept
# parameters, the result line's fields in its order, the rest (the script
# wrote out= a second time, sorted by name; merge= sorted it too)
cat > $tmp/cols.lua <<'LUA'
local a = shell.args { p = { 1, "p" } }
print(("result status=steady model=c p=%s dt=0.01 t=1 steps=1 wall_s=0 A=1 AR=1 f_lat=0 f_long=0 zz=1"):format(a.p))
LUA
want="p,status,model,dt,t,steps,wall_s,A,AR,f_lat,f_long,zz"
$AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 workers=1 out=$tmp/cols.csv > /dev/null 2>&1; rc=$?
[ $rc = 0 ] && [ "$(head -1 $tmp/cols.csv)" = $want ] && [ "$(wc -l < $tmp/cols.csv)" = 3 ]
ok $? "scripts/sweep.lua: out= has the swept parameter, then the result line's order (rc=$rc): $(head -1 $tmp/cols.csv)"
$AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 emit=parallel dir=$tmp/colsd | sh
$AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 merge=$tmp/colsd out=$tmp/colsm.csv > /dev/null 2>&1; rc=$?
[ $rc = 0 ] && [ "$(head -1 $tmp/colsm.csv)" = $want ]; ok $? "... and merge= the same (rc=$rc): $(head -1 $tmp/colsm.csv)"
# out= that cannot be written after the points ran (/dev/full, a disk
# full by then): the points' results stay in their folder, which the one
# line names, and merge= from it writes every row (the folder was removed,
# the rows lost)
$AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 workers=2 out=/dev/full > /dev/null 2> $tmp/err; rc=$?
kept=$(sed -n "s/.*results are kept in \([^:]*\):.*/\1/p" $tmp/err)
$AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 merge="$kept" out=$tmp/rescued.csv > /dev/null 2>&1
[ $rc = 1 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "^activeshell: cannot write out= '/dev/full': No space left on device" $tmp/err &&
    [ -n "$kept" ] && [ "$(wc -l < $tmp/rescued.csv)" = 3 ] && [ "$(head -1 $tmp/rescued.csv)" = $want ]
ok $? "a sweep whose out= fails at its write: one line naming the kept results, merge= rescues both rows (rc=$rc): $(cat $tmp/err)"
[ -n "$kept" ] && case "$kept" in "${TMPDIR:-/tmp}"/*) rm -rf -- "$kept" ;; esac # (a sweep's folder: under TMPDIR)

# without xargs (or setsid) the sweep says so before any point, out= left
# as it was (each point read as one that "did not produce a result line")
mkdir $tmp/nb; for t in sh rm mkdir cat kill nproc sleep setsid env; do p=$(command -v $t) && ln -s "$p" $tmp/nb/$t; done
echo old > $tmp/nox.csv
env PATH=$tmp/nb $AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 out=$tmp/nox.csv > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 1 ] && [ "$(cat $tmp/err)" = "activeshell: sweep: cannot start the workers: xargs is not installed (the sweep needs setsid and GNU xargs)" ] &&
    [ "$(cat $tmp/nox.csv)" = old ] && [ ! -e $tmp/nox.csv.tmp ]
ok $? "a sweep without xargs on PATH: one line naming it, out= kept (rc=$rc): $(head -1 $tmp/err)"
# a point without a result line is named with its exit status (an
# os.exit(7), a worker killed by SIGKILL: the message said nothing of why)
printf 'local a = shell.args { p = { 1, "p" } }\nif a.p == 1 then os.exit(7) end\nos.execute("kill -KILL $PPID")\n' > $tmp/dies.lua
for w in 1 2; do
    $AS scripts/sweep.lua script=$tmp/dies.lua p=$w,3 workers=1 out=$tmp/dies$w.csv > $tmp/out 2> $tmp/err; rc=$?
    want="exited with status 7"; [ $w = 2 ] && want="exited with status 137 (killed by signal 9)"
    [ $rc = 1 ] && tail -1 $tmp/err | grep -q "sweep: point 1 did not produce a result line: it $want (rows kept in" &&
        [ "$(sed -n 2p $tmp/dies$w.csv)" = "$w,missing,$(echo "$want" | cut -d' ' -f4)" ]
    ok $? "a point that $(echo "$want" | cut -d' ' -f1-4 | sed 's/exited/exits/') is named with it, its row keeps exit= (rc=$rc): $(tail -1 $tmp/err)"
done

# found by make fuzz-sweep (tests/fuzz_sweep.lua): out= naming the points'
# own script replaced it with the rows (a sweep and merge=, under any
# spelling); a FIFO in merge='s folder blocked it for ever; workers= above
# 2^31 - 1 was xargs' three-line refusal, and every point read as missing
for how in "out=$tmp/own.lua" "out=$tmp/./own.lua" "merge=$tmp/colsd out=$tmp/own.lua"; do
    cp $tmp/cols.lua $tmp/own.lua
    (cd $tmp && $OLDPWD/$AS $OLDPWD/scripts/sweep.lua script=own.lua p=1,2 $how) > $tmp/out 2> $tmp/err; rc=$?
    [ $rc = 2 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "out= and the script name the same file" $tmp/err && cmp -s $tmp/cols.lua $tmp/own.lua
    ok $? "a sweep's $how naming its script: refused in one line, the script kept (rc=$rc): $(head -1 $tmp/err)"
done
mkdir $tmp/fifod; mkfifo $tmp/fifod/point_0001.txt $tmp/fifod/point_0002.exit
printf 'result status=steady p=2 t=1\n' > $tmp/fifod/point_0002.txt
timeout -k 5 20 $AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 merge=$tmp/fifod out=$tmp/fifo.csv > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 1 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "merge: 1 of 2 points have no one result line" $tmp/err &&
    [ "$(wc -l < $tmp/fifo.csv)" = 3 ] && grep -q '^2,steady' $tmp/fifo.csv && [ -p $tmp/fifod/point_0001.txt ]
ok $? "merge= with FIFOs among the point files: never opened, that point missing, the other's row (rc=$rc): $(head -1 $tmp/err)"
$AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 workers=99999999999 out=$tmp/many.csv > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 0 ] && [ ! -s $tmp/err ] && [ "$(grep -c ',steady,' $tmp/many.csv)" = 2 ]
ok $? "workers=99999999999: the points run, as many at once as there are (rc=$rc): $(head -1 $tmp/err)"

# a signal while the driver's own commands ran: nproc's read interrupted
# was a Lua error of the library's with its traceback (found by
# tests/fuzz_sweep.lua, a Ctrl-C at 47 ms); the temporary folder's rm -rf
# ran under os.execute, whose system() ignores SIGINT (a SIGINT then was
# lost: exit 0), and is now removed without a child process
mkdir $tmp/slow; printf '#!/bin/sh\nsleep 2; echo 2\n' > $tmp/slow/nproc
printf '#!/bin/sh\necho "$*" >> %s/rm.log; kill -INT $DRIVER; sleep 0.3; exec /bin/rm "$@"\n' "$tmp" > $tmp/slow/rm
chmod +x $tmp/slow/nproc $tmp/slow/rm
env PATH=$tmp/slow:$PATH $AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 out=$tmp/np.csv > $tmp/out 2> $tmp/err & pid=$!
sleep 0.7; kill -INT $pid; wait $pid; rc=$?
[ $rc = 130 ] && [ "$(wc -l < $tmp/err)" = 1 ] && grep -q "^activeshell: sweep: interrupted: 0 of 2 points finished" $tmp/err
ok $? "SIGINT while nproc runs: exit 130, one line, no Lua error of the library (rc=$rc): $(head -1 $tmp/err)"
sh -c 'DRIVER=$$ exec env PATH='"$tmp/slow:$PATH $AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 workers=1 out=$tmp/rm.csv" > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 0 ] && [ ! -e $tmp/rm.log ] && [ "$(grep -c ',steady,' $tmp/rm.csv)" = 2 ]
ok $? "the sweep's temporary folder is removed without running rm (under os.execute a SIGINT then was lost; rc=$rc): $(cat $tmp/rm.log 2>/dev/null)"

# util.mkdir_p (emit='s dir=, the movie's folder, the charts') ran
# `mkdir -p` under io.popen: a Ctrl-C killed it and read as "cannot make
# folder: mkdir failed"; it is core.mkdir now, no child process
mkdir $tmp/mkb; printf '#!/bin/sh\necho "$*" >> %s/mkdir.log; exec /bin/mkdir "$@"\n' "$tmp" > $tmp/mkb/mkdir; chmod +x $tmp/mkb/mkdir
env PATH=$tmp/mkb:$PATH $AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 emit=slurm dir="$tmp/mk d/new" > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 0 ] && [ ! -e $tmp/mkdir.log ] && [ "$(wc -l < "$tmp/mk d/new/jobs.txt")" = 2 ]
ok $? "emit=slurm's dir= made without running mkdir (rc=$rc): $(cat $tmp/mkdir.log 2>/dev/null)$(head -1 $tmp/err)"
$AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 emit=slurm dir=$tmp/cols.lua/x > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 1 ] && [ "$(cat $tmp/err)" = "activeshell: cannot make folder '$tmp/cols.lua/x': '$tmp/cols.lua': not a folder" ]
ok $? "a dir= under a file: one line naming the file in the way (rc=$rc): $(head -1 $tmp/err)"

# ---- signals to the sweep driver: passed to the workers, the finished rows
# kept, exit 130 (SIGINT) or 143 (SIGTERM), within about a second
cat > $tmp/drv.lua <<'LUA'
local dir = arg[1]
shell.sweep.run { script = "scripts/passive.lua", args = { p = 0.08 }, grid = { dt = { 1e-2, 1e-4, 2e-4 } },
  workers = 2, dir = dir, out = dir .. ".csv" }
LUA
for sig in INT TERM; do
    d=$tmp/sw$sig
    $AS $tmp/drv.lua $d > $tmp/drv.out 2> $tmp/drv.err &
    pid=$!
    i=0; while [ $i -lt 600 ] && ! grep -q '^result' $d/point_0001.txt 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
    sleep 0.3
    t0=$(now); kill -$sig $pid
    w=0; while kill -0 $pid 2>/dev/null && [ $w -lt 100 ]; do sleep 0.05; w=$((w + 1)); done
    ms=$(( ($(now) - t0) / 1000000 ))
    kill -KILL $pid 2>/dev/null; wait $pid; rc=$?
    want=130; [ $sig = TERM ] && want=143
    [ $rc = $want ] && [ $ms -lt 2500 ]; ok $? "SIG$sig to the sweep driver: exit $rc in $ms ms"
    grep -q "interrupted: 1 of 3 points finished" $tmp/drv.err; ok $? "SIG$sig: one line says what finished: $(head -1 $tmp/drv.err)"
    # a stopped point says interrupted (or missing, when stopped before its script started)
    [ "$(grep -c ',steady,' $d.csv)" = 1 ] && [ "$(wc -l < $d.csv)" = 4 ] && [ "$(grep -Ec ',(interrupted|missing),' $d.csv)" = 2 ]
    ok $? "SIG$sig: the finished row is kept, the stopped points say so"
    sleep 0.2
    [ -z "$(ps -eo args | grep -F "$d" | grep -v grep)" ]; ok $? "SIG$sig: no worker left running"
done
# SIGKILL to the driver (or the OOM killer) passes on nothing: its
# watcher beside xargs sees it gone and stops the workers within seconds
# (they ran every point left: here minutes); the points' folder is kept
cat > $tmp/drv_long.lua <<'LUA'
local dir = arg[1]
shell.sweep.run { script = "scripts/passive.lua", args = { p = 0.0801 }, grid = { dt = { 1e-5, 2e-5 } },
  workers = 2, dir = dir, out = dir .. ".csv" }
LUA
# (the workers' own command lines hold p=0.0801; their sh wrappers' also
# the folder; the program may be ./activeshell-san)
d=$tmp/swKILL
$AS $tmp/drv_long.lua $d > /dev/null 2>&1 &
pid=$!
workers() { ps -eo args | grep -F 'p=0.0801' | grep -v -e grep -e ' sh -c ' -e '^sh -c' | grep -c 'passive.lua'; }
i=0; while [ $i -lt 600 ] && [ "$(workers)" -lt 2 ]; do sleep 0.1; i=$((i + 1)); done
running=$(workers)
kill -KILL $pid; wait $pid 2>/dev/null
w=0; while [ -n "$(ps -eo args | grep -F -e "$d" -e 'p=0.0801' | grep -v grep)" ] && [ $w -lt 150 ]; do sleep 0.1; w=$((w + 1)); done
[ "$running" = 2 ] && [ $w -lt 150 ] && [ -d $d ]
ok $? "SIGKILL to the sweep driver: its $running running workers stopped in $((w / 10)).$((w % 10)) s (at most 15), the points' folder kept"
for p in $(ps -eo pid,args | grep -F -e "$d" -e 'p=0.0801' | grep -v grep | awk '{print $1}'); do kill -KILL $p 2>/dev/null; done
# the temporary folder of a SIGKILLed sweep (no dir=) stayed for ever:
# nothing of the driver runs then. The folder records its owner (pid,
# start time, boot, host, namespace), and the next sweep removes those
# whose owner is gone and that hold no finished point; one that holds
# finished points' results (their only copy) stays, named in one line.
# Never listed: a live program's, a kept one (out= failed: merge= needs
# it), a user's folder of the same name without the record, one recorded
# on another host; a record whose pid lives again in another process, or
# of another boot, is gone
td=$tmp/tmpd; mkdir $td
kept=$(TMPDIR=$td $AS -e 'local t = shell.util.temp_dir() t:keep() print(t.path)')
TMPDIR=$td $AS -e 'local t = shell.util.temp_dir() io.stdout:write(t.path, "\n") io.stdout:flush() os.execute("sleep 60")' > $tmp/live.out 2>&1 & live=$!
TMPDIR=$td $AS scripts/sweep.lua script=scripts/passive.lua p=0.0802 dt=1e-5,2e-5 workers=2 out=$tmp/k9s.csv > /dev/null 2>&1 & pid=$!
i=0; while [ $i -lt 300 ] && { [ "$(ls $td/activeshell.*/jobs.txt 2>/dev/null | wc -l)" = 0 ] || [ ! -s $tmp/live.out ]; }; do sleep 0.1; i=$((i + 1)); done
killed=$(dirname "$(ls $td/activeshell.*/jobs.txt)")
kill -KILL $pid; wait $pid 2>/dev/null
w=0; while [ -n "$(ps -eo args | grep -F 'p=0.0802' | grep -v grep)" ] && [ $w -lt 150 ]; do sleep 0.1; w=$((w + 1)); done
mkdir $td/activeshell.USER01
me=$(cat /proc/sys/kernel/random/boot_id) host=$(hostname) ns=$(readlink /proc/self/ns/pid)
forge() { mkdir $td/activeshell.$1 && echo "$2" > $td/activeshell.$1/.activeshell-owner; }
forge REUSE1 "pid=$$ start=1 boot=$me host=$host ns=$ns"     # this shell's pid, another start
forge OTHER1 "pid=999999999 start=1 boot=$me host=other.host ns=$ns"
forge BOOT01 "pid=$$ start=1 boot=00000000-0000-0000-0000-000000000000 host=$host ns=$ns"
forge RESULT "pid=999999999 start=1 boot=$me host=$host ns=$ns"
printf 'a\nb\n' > $td/activeshell.RESULT/jobs.txt
printf 'result status=steady model=c p=1 dt=0.01 t=1 steps=1 wall_s=0 A=1 AR=1 f_lat=0 f_long=0\n' > $td/activeshell.RESULT/point_0001.txt
# (points the watcher stopped: their lines say interrupted, no result)
forge INTRPT "pid=999999999 start=1 boot=$me host=$host ns=$ns"
printf 'a\nb\n' > $td/activeshell.INTRPT/jobs.txt
printf 'result status=interrupted model=c p=1 dt=0.01 t=1 steps=1 wall_s=0 A=1 AR=1 f_lat=0 f_long=0\n' > $td/activeshell.INTRPT/point_0001.txt
[ -n "$killed" ] && [ -d "$killed" ] && [ -s $tmp/live.out ]; ready=$?
TMPDIR=$td $AS scripts/sweep.lua script=$tmp/cols.lua p=1,2 workers=1 out=$tmp/k9t.csv > /dev/null 2> $tmp/err; rc=$?
left=$(cd $td && ls | tr '\n' ' ')
[ $ready = 0 ] && [ $rc = 0 ] && [ ! -e "$killed" ] && [ -d "$(cat $tmp/live.out)" ] && [ -d "$kept" ] && [ -d $td/activeshell.USER01 ] &&
    [ -d $td/activeshell.OTHER1 ] && [ ! -e $td/activeshell.REUSE1 ] && [ ! -e $td/activeshell.BOOT01 ] && [ ! -e $td/activeshell.INTRPT ] &&
    [ -d $td/activeshell.RESULT ] && [ "$(ls $td | wc -l)" = 5 ] && [ "$(grep -c ',steady,' $tmp/k9t.csv)" = 2 ] &&
    [ "$(cat $tmp/err)" = "activeshell: sweep: a killed sweep left its finished points' results in $td/activeshell.RESULT (1 of 2 points): the same sweep with merge=FOLDER writes their rows; remove the folder when done" ]
ok $? "a SIGKILLed sweep's temporary folder is removed by the next sweep (also one whose points say interrupted), one with finished points kept and named in one line; a live program's, a kept one, a user's and another host's stay (rc=$rc; left: $left) $(head -1 $tmp/err)"
kill $(cat /proc/$live/task/$live/children) 2>/dev/null; wait $live 2>/dev/null # (its sleep: it waits for it)
# --- two programs given one output: the second is refused while the
# first writes (the .tmp's lock, src/io/tmplock.c); the first's file is
# published whole, with nothing of the second in it
d=$tmp/two; mkdir -p $d
cat > $d/hold.lua <<'LUA'
local shell = require "activeshell"
local w = shell.util.open(arg[1])
w:write("first program\n")
shell.util.write_file(arg[1] .. ".ready", "")
while not shell.util.exists(arg[2]) do os.execute("sleep 0.05") end
w:write("first program, end\n")
w:close()
LUA
hold() { $AS $d/hold.lua "$1" $d/go & pid=$!; i=0; while [ ! -e "$1.ready" ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done; }
hold $d/out.csv
for call in 'shell.util.write_file("OUT", "second")' 'shell.globe{}:save("OUT")' 'shell.globe{}:write_vtk("OUT")' \
    'shell.globe{}:export("OUT")' 'shell.output.csv("OUT", {{"t", "time"}})'; do
    code=$(echo "$call" | sed "s|OUT|$d/out.csv|")
    $AS -e "$code" > $d/b.out 2>&1; rc=$?
    [ $rc = 1 ] && [ "$(wc -l < $d/b.out)" = 1 ] && grep -q "another writer is writing it ('$d/out.csv.tmp' is locked)" $d/b.out
    ok $? "while another program writes out.csv, $(echo "$call" | cut -d'(' -f1 | sed 's/shell\.//') is refused in one line: $(cat $d/b.out)"
done
$AS scripts/model1.lua p=0.05 dt=1e-2 out=$d/out.csv > $d/b.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "another writer is writing it" $d/b.out && ! grep -q '^result' $d/b.out
ok $? "a model script given the same out= is refused before its preparation (rc=$rc)"
$AS scripts/sweep.lua script=scripts/passive.lua p=0.1,0.12 dt=1e-2 out=$d/out.csv > $d/b.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "another writer is writing it" $d/b.out && ! grep -q 'points in' $d/b.out
ok $? "a sweep given the same out= is refused before its first point (rc=$rc)"
$AS -e "shell.util.check_output('$d/out.csv')" > $d/b.out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "another writer is writing it" $d/b.out && [ -e $d/out.csv.tmp ]
ok $? "util.check_output of an output another program writes: refused, its .tmp left alone (it made and removed one)"
touch $d/go; wait $pid
[ "$(cat $d/out.csv)" = "$(printf 'first program\nfirst program, end')" ] && [ ! -e $d/out.csv.tmp ]
ok $? "the first program's file is published whole, nothing of the others in it"
rm -f $d/go $d/out.csv.ready
if command -v gnuplot > /dev/null; then
    hold $d/pic.png
    $AS -e "shell.plot.figure('$d/pic.png', 'plot x')" > $d/b.out 2>&1; rc=$?
    [ $rc = 1 ] && grep -q "cannot write picture '$d/pic.png': another writer is writing it" $d/b.out
    ok $? "a picture another program writes is refused before gnuplot runs: $(cat $d/b.out)"
    touch $d/go; wait $pid; rm -f $d/go
else
    n=$((n + 1)); echo "ok $n - a picture another program writes is refused # SKIP gnuplot is not installed"
fi
# a run's checkpoint= is saved many times: a second program given it is
# refused at its start (the two overwrote each other's saves in turn)
$AS scripts/model3.lua p=0.02 dt=1e-2 tmax=1e6 checkpoint=$d/run.ckpt checkpoint_every=1000 > /dev/null 2>&1 & pid=$!
i=0; while [ ! -e $d/run.ckpt.lock ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
$AS scripts/model1.lua p=0.05 dt=1e-2 checkpoint=$d/run.ckpt > $d/b.out 2>&1; rc=$?
[ $rc = 1 ] && [ "$(wc -l < $d/b.out)" = 1 ] && grep -q "cannot write checkpoint= '$d/run.ckpt': another writer is writing it" $d/b.out
ok $? "a second program's checkpoint= is refused at its start (rc=$rc): $(cat $d/b.out)"
kill -INT $pid; wait $pid; rc=$?
[ $rc = 130 ] && [ ! -e $d/run.ckpt.lock ] && $AS -e "shell.load('$d/run.ckpt')"
ok $? "the first run, interrupted, saved its checkpoint whole and let its lock go (rc=$rc)"
# a lock file that was there before is the user's: locked, never removed
echo "mine" > $d/own.lock
$AS scripts/model1.lua p=0.05 dt=1e-2 t_on=0.05 tmax=0.1 checkpoint=$d/own > /dev/null 2>&1; rc=$?
[ $rc = 0 ] && [ "$(cat $d/own.lock)" = mine ]; ok $? "a CHECKPOINT.lock that was there is left as it was (rc=$rc)"
# PATH.lock is removed by its holder while it still holds it, and an
# acquirer whose name no longer gives the file it locked takes the lock
# again (src/io/tmplock.c): one left by a killed program was never removed
# (only a lock file the holder had made was), and stayed after every run
$AS scripts/model3.lua p=0.02 dt=1e-2 tmax=1e6 checkpoint=$d/k9.ckpt > /dev/null 2>&1 & pid=$!
i=0; while [ ! -e $d/k9.ckpt.lock ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
kill -KILL $pid; wait $pid 2> /dev/null
[ -e $d/k9.ckpt.lock ]; left=$?
$AS scripts/model1.lua p=0.05 dt=1e-2 t_on=0.05 tmax=0.1 checkpoint=$d/k9.ckpt > /dev/null 2>&1; rc=$?
[ $left = 0 ] && [ $rc = 0 ] && [ ! -e $d/k9.ckpt.lock ]
ok $? "a CHECKPOINT.lock a SIGKILL left blocks nothing, and the next run's normal end removes it (rc=$rc)"
cat > $d/errs.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("model1", shell.models.model1 {}, a, function() error("setup fails", 0) end)
LUA
: > $d/k9.ckpt.lock
$AS $d/errs.lua p=0.05 dt=1e-2 t_on=0.05 tmax=0.1 checkpoint=$d/k9.ckpt > /dev/null 2>&1; rc=$?
[ $rc = 1 ] && [ ! -e $d/k9.ckpt.lock ]; ok $? "... and a run that ends in an error (rc=$rc)"
: > $d/k9.ckpt.lock
$AS scripts/model3.lua p=0.02 dt=1e-2 tmax=1e6 checkpoint=$d/k9.ckpt > /dev/null 2>&1 & pid=$!
i=0; while [ ! -e $d/k9.ckpt ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
sleep 0.2; kill -INT $pid; wait $pid; rc=$?
[ $rc = 130 ] && [ ! -e $d/k9.ckpt.lock ]; ok $? "... and a run stopped by SIGINT (rc=$rc)"
: > $d/vl.pvd.lock; : > $d/ev.ckpt.lock
$AS -e "local s = shell.globe{} local v = shell.vtk.series(s, '$d/vl', 1) v:close()
  local id, h = shell.checkpoint.every(s, 10, '$d/ev.ckpt', {}) h:remove()" > $d/b.out 2>&1; rc=$?
[ $rc = 0 ] && [ ! -e $d/vl.pvd.lock ] && [ ! -e $d/ev.ckpt.lock ]
ok $? "... and a VTK series' prefix.pvd.lock and checkpoint.every's PATH.lock, closed (rc=$rc: $(head -1 $d/b.out))"
# a script that leaves by os.exit without closing its state collects
# nothing: its PATH.lock files were left (as a killed program's); they go
# at the exit while still held (lua_files.c remove_at_exit), but one with
# bytes in it, the user's, stays
printf mine > $d/ox2.ckpt.lock
$AS -e "local s = shell.globe{} local v = shell.vtk.series(s, '$d/ox', 1)
  local id, h = shell.checkpoint.every(s, 10, '$d/ox.ckpt', {}) local k = shell.util.hold('$d/ox2.ckpt', 'checkpoint') os.exit(3)" > $d/b.out 2>&1; rc=$?
[ $rc = 3 ] && [ ! -e $d/ox.pvd.lock ] && [ ! -e $d/ox.ckpt.lock ] && [ "$(cat $d/ox2.ckpt.lock)" = mine ]
ok $? "os.exit(3) without a close: a VTK series' and checkpoint.every's lock files gone, a user's with bytes kept (rc=$rc: $(ls $d | grep '^ox.*lock$' | tr '\n' ' '))"
$AS -e "shell.paper.run('m', {install = function(self, s) s:on('after_step', function() os.exit(5) end, {every = 10}) end},
  shell.paper.args({}, {'p=0.05', 'dt=1e-2', 'tmax=600', 'checkpoint=$d/ox3.ckpt'}))" > $d/b.out 2>&1; rc=$?
[ $rc = 5 ] && [ ! -e $d/ox3.ckpt.lock ]
ok $? "a model run whose callback calls os.exit(5): its CHECKPOINT.lock gone (rc=$rc: $(ls $d | grep '^ox3' | tr '\n' ' '))"
# two programs racing for one lock, 3000 times each, the holder removing
# the lock file at each release: never two holders at once (each writes
# its name in a file while it holds the lock and reads it back; an
# acquirer that kept the lock of an unlinked file, the name not compared
# again, was caught some 5 times a run)
cat > $d/race.lua <<'LUA'
local util = shell.util
local path, owner, n, me = arg[1], arg[2], tonumber(arg[3]), arg[4]
while not util.exists(arg[5]) do end -- both start together
local got, refused, both = 0, 0, 0
for _ = 1, n do
  local ok, h = pcall(util.hold, path, "race")
  if ok then
    got = got + 1
    local f = assert(io.open(owner, "w")); f:write(me); f:close()
    for _ = 1, 3000 do end
    f = assert(io.open(owner, "r")); local who = f:read("a"); f:close()
    if who ~= me then both = both + 1 end
    h:close()
  else
    refused = refused + 1
  end
  for _ = 1, 1000 do end -- (the other's turn)
end
print(("%s got=%d refused=%d both=%d"):format(me, got, refused, both))
LUA
$AS $d/race.lua $d/race.ckpt $d/owner 3000 A $d/rgo > $d/ra.out 2>&1 & p1=$!
$AS $d/race.lua $d/race.ckpt $d/owner 3000 B $d/rgo > $d/rb.out 2>&1 & p2=$!
sleep 0.3; touch $d/rgo; wait $p1; wait $p2
grep -q "^A got=[0-9]* refused=[0-9]* both=0$" $d/ra.out && grep -q "^B got=[0-9]* refused=[0-9]* both=0$" $d/rb.out &&
    [ $(cat $d/ra.out $d/rb.out | sed 's/.*got=\([0-9]*\) .*/\1/' | paste -sd+ | bc) -gt 100 ] && [ ! -e $d/race.ckpt.lock ]
ok $? "two programs racing for one PATH.lock, its holder removing it: never two holders at once, none left ($(cat $d/ra.out $d/rb.out | tr '\n' ' '))"
$AS -e "local s = shell.globe{} local v = shell.vtk.series(s, '$d/closed/ser', 1) v:close() v:write()" > $d/b.out 2>&1; rc=$?
[ $rc = 2 ] && grep -q "series:write: the series '$d/closed/ser' is closed" $d/b.out && [ ! -e $d/closed/ser_0001.vtp ]
ok $? "a closed series writes nothing more (it wrote without its lock; rc=$rc)"
# a VTK series is many files: a second series on its prefix, in another
# program or in the same one, is refused before it writes a file (it
# overwrote the first's snapshots, a mix of two runs in one series)
cat > $d/series.lua <<'LUA'
local shell = require "activeshell"
local s = shell.globe{ntheta = 6, nphi = 8}
local ser = shell.vtk.series(s, arg[1], 1)
local ok, e = pcall(shell.vtk.series, s, arg[1], 1)
print("same program: " .. tostring(e and (e.message or e)))
shell.util.write_file(arg[1] .. ".ready", "")
while not shell.util.exists(arg[2]) do s:run{duration = 1, steady = false} os.execute("sleep 0.05") end
LUA
$AS $d/series.lua $d/vs/f $d/vgo > $d/vs.out 2>&1 & pid=$!
i=0; while [ ! -e $d/vs/f.ready ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
$AS -e "shell.vtk.series(shell.globe{}, '$d/vs/f', 1)" > $d/b.out 2>&1; rc=$?
[ $rc = 1 ] && [ "$(wc -l < $d/b.out)" = 1 ] && grep -q "vtk.series: cannot write the series '$d/vs/f.pvd': another writer is writing it ('$d/vs/f.pvd.lock' is locked)" $d/b.out
ok $? "a second program's vtk.series on the same prefix is refused in one line (rc=$rc): $(cat $d/b.out)"
touch $d/vgo; wait $pid; rc=$?
[ $rc = 0 ] && grep -q "same program: vtk.series: cannot write the series" $d/vs.out && [ ! -e $d/vs/f.pvd.lock ] && [ -e $d/vs/f_0001.vtp ]
ok $? "a second series on the prefix in the same program is refused; the lock file goes with the program (rc=$rc)"
# a FIFO where a .tmp goes is refused at once by every writer, never opened to wait
mkfifo $d/f.npz.tmp $d/f.vtp.tmp $d/f.pvd.tmp $d/g_faces.vtp.tmp
for call in 's:export("D/f.npz")' 's:write_vtk("D/f.vtp", {faces = false})' 's:write_vtk("D/g.vtp")' \
    'shell.vtk.write_pvd("D/f.pvd", {})'; do
    code=$(echo "$call" | sed "s|D/|$d/|g")
    timeout 10 $AS -e "local s = shell.globe{}; $code" > $d/b.out 2>&1; rc=$?
    [ $rc = 1 ] && grep -q "is in the way (not a regular file)" $d/b.out
    ok $? "a FIFO at the .tmp: $(echo "$call" | cut -d'(' -f1) refused at once (rc=$rc): $(head -1 $d/b.out)"
done
[ -p $d/f.npz.tmp ] && [ -p $d/g_faces.vtp.tmp ]; ok $? "the FIFOs are still FIFOs"
hold $d/k.csv; kill -9 $pid; wait $pid 2>/dev/null
$AS -e "shell.util.write_file('$d/k.csv', 'after\n')" && [ "$(cat $d/k.csv)" = after ] && [ ! -e $d/k.csv.tmp ]
ok $? "a writer killed with -9 holds nothing: the next program writes the output"
echo "1..$n"
