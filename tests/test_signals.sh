#!/bin/sh
# Signals at odd moments (issue 12, class 4): SIGINT or SIGTERM during the
# preparation phase of a model run still writes the requested checkpoint,
# which then loads at the time where the run stopped; the run exits 130
# or 143 with its result line.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# (SIGHUP, a closed terminal or a dropped ssh, killed the run with no
# checkpoint and no result line; it is handled as SIGTERM, exit 129)
for sig in INT TERM HUP; do
    want=130; [ $sig = TERM ] && want=143; [ $sig = HUP ] && want=129
    ck=$tmp/prep_$sig.ckpt
    $AS scripts/model1.lua p=0.05 dt=1e-3 checkpoint=$ck >$tmp/out 2>$tmp/err & pid=$!
    sleep 0.4; kill -$sig $pid; wait $pid; rc=$?
    [ $rc = $want ] && grep -q "status=interrupted" $tmp/out; ok $? "SIG$sig in the preparation: exit $rc, status=interrupted"
    t=$($AS -e "print(shell.load('$ck').t)" 2>&1)
    awk -v t="$t" 'BEGIN { exit !(t ~ /^[0-9.e+-]+$/ && t + 0 >= 0 && t + 0 < 500) }'; ok $? "SIG$sig in the preparation: the checkpoint holds the state where it stopped (t=$t)"
done
# resume= goes on with the preparation a signal stopped, to the run's end
# (it was refused: "no run of a model script in it")
whole=$($AS scripts/model1.lua p=0.05 dt=1e-3 tmax=520 | grep -o 'hash=[0-9a-f]* ')
cont=$($AS scripts/model1.lua resume=$tmp/prep_INT.ckpt tmax=520 2>$tmp/err | grep -o 'hash=[0-9a-f]* ')
[ -n "$whole" ] && [ "$whole" = "$cont" ]; ok $? "resume= of a preparation stopped by SIGINT: the uninterrupted run ($whole, $cont) $(head -1 $tmp/err)"
# with out= and record_prep, the resumed preparation's rows are on its
# marks (k every = 0.5), as the run's
$AS scripts/model1.lua dt=2e-3 tmax=520 checkpoint=$tmp/rp.ckpt > /dev/null 2>&1 & pid=$!
sleep 0.3; kill -INT $pid; wait $pid
$AS scripts/model1.lua dt=2e-3 tmax=520 resume=$tmp/rp.ckpt out=$tmp/rp.csv record_prep=true > /dev/null 2>&1
second=$(sed -n 4p $tmp/rp.csv | cut -d, -f1)
awk -v t="$second" 'BEGIN { exit !(t != "" && t * 2 == int(t * 2 + 0.5)) }'; ok $? "resume= of a preparation with record_prep: its rows on the marks of 0.5 (second row t=$second)"
# out= without record_prep starts at t_on: a signal in the preparation
# wrote its end state there, one row at t < t_on
$AS scripts/model1.lua dt=2e-3 tmax=520 out=$tmp/np.csv > /dev/null 2>&1 & pid=$!
sleep 0.3; kill -INT $pid; wait $pid
[ "$(wc -l < $tmp/np.csv)" = 2 ]; ok $? "SIGINT in the preparation without record_prep: out= holds no row ($(tail -n +3 $tmp/np.csv | cut -c1-30))"
# the preparation's rows kept when resume= is given the first part's out=
# (they were replaced): the uninterrupted file and the split's row once
$AS scripts/model1.lua dt=2e-3 tmax=520 out=$tmp/rw.csv record_prep=true > /dev/null 2>&1
$AS scripts/model1.lua dt=2e-3 tmax=520 checkpoint=$tmp/rq.ckpt out=$tmp/rq.csv record_prep=true > /dev/null 2>&1 & pid=$!
sleep 0.3; kill -INT $pid; wait $pid
$AS scripts/model1.lua dt=2e-3 tmax=520 resume=$tmp/rq.ckpt out=$tmp/rq.csv record_prep=true > /dev/null 2>&1
[ "$(diff $tmp/rw.csv $tmp/rq.csv | grep -c '^[<>]')" -le 1 ] && [ "$(diff $tmp/rw.csv $tmp/rq.csv | grep -c '^<')" = 0 ] &&
  [ "$(wc -l < $tmp/rw.csv)" -gt 500 ]
ok $? "resume= of a preparation with its out=: the uninterrupted rows and at most the split's ($(diff $tmp/rw.csv $tmp/rq.csv | grep -c '^>') more)"
# SIGKILL (a node lost, the OOM killer): out= is left as its PATH.tmp,
# which the continuation's open wrote over, the first part's rows lost;
# the rows are flushed with each checkpoint now, and resume= with that
# out= keeps those before the checkpoint: the uninterrupted file and the
# split's row
$AS scripts/model1.lua dt=1e-3 t_on=10 tmax=700 out=$tmp/kw.csv > /dev/null 2>&1
$AS scripts/model1.lua dt=1e-3 t_on=10 tmax=700 checkpoint=$tmp/k9.ckpt checkpoint_every=7777 out=$tmp/k9.csv > /dev/null 2>&1 & pid=$!
sleep 0.6; kill -KILL $pid; wait $pid 2>/dev/null
[ -e $tmp/k9.csv.tmp ] && [ ! -e $tmp/k9.csv ]; left=$?
[ -e $tmp/k9.ckpt.lock ]; lock_left=$?
$AS scripts/model1.lua resume=$tmp/k9.ckpt checkpoint=$tmp/k9.ckpt tmax=700 out=$tmp/k9.csv > /dev/null 2>&1
[ $left = 0 ] && [ "$(diff $tmp/kw.csv $tmp/k9.csv | grep -c '^>')" -le 1 ] && [ "$(diff $tmp/kw.csv $tmp/k9.csv | grep -c '^<')" = 0 ] &&
  [ ! -e $tmp/k9.csv.tmp ]
ok $? "resume= after SIGKILL with its out=: the uninterrupted rows and at most the split's ($(diff $tmp/kw.csv $tmp/k9.csv | grep -c '^[<>]') differ of $(wc -l < $tmp/kw.csv))"
# the killed run's CHECKPOINT.lock (empty) stayed beside the checkpoint
# after the resume= that went on from it had ended (util.hold removed only
# a lock file it made; tests/stress_signals.sh found it)
[ $lock_left = 0 ] && [ ! -e $tmp/k9.ckpt.lock ]
ok $? "... and the killed run's CHECKPOINT.lock is gone when that resume= ends (it stayed)"
# the killed run's PATH.tmp is its rows' only copy, and the continuation's
# open writes over it: a resume= refused (a slip, p=) threw them away, so
# the right one after it lost the first part; a continuation that fails
# after copying them (its setup raises) leaves them there too, as a kill
cat > $tmp/kf.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("model1", shell.models.model1 { chi_c = a.chi_c }, a, function(s, run)
  if run.resumed and os.getenv("AS_TEST_FAIL") then error("setup fails", 0) end
end)
LUA
$AS $tmp/kf.lua dt=1e-3 t_on=10 tmax=700 out=$tmp/kx.csv > /dev/null 2>&1
$AS $tmp/kf.lua dt=1e-3 t_on=10 tmax=700 checkpoint=$tmp/kr.ckpt checkpoint_every=7777 out=$tmp/kr.csv > /dev/null 2>&1 & pid=$!
sleep 0.6; kill -KILL $pid; wait $pid 2>/dev/null
cp $tmp/kr.csv.tmp $tmp/kr.killed 2>/dev/null
$AS $tmp/kf.lua resume=$tmp/kr.ckpt checkpoint=$tmp/kr.ckpt tmax=700 p=0.3 out=$tmp/kr.csv > /dev/null 2>&1; rc=$?
[ $rc = 2 ] && cmp -s $tmp/kr.killed $tmp/kr.csv.tmp && [ ! -e $tmp/kr.csv ]
ok $? "resume= refused after SIGKILL (exit $rc): the killed run's out= .tmp is left as it was (it was removed)"
AS_TEST_FAIL=1 $AS $tmp/kf.lua resume=$tmp/kr.ckpt checkpoint=$tmp/kr.ckpt tmax=700 out=$tmp/kr.csv > /dev/null 2>&1; rc=$?
$AS $tmp/kf.lua resume=$tmp/kr.ckpt checkpoint=$tmp/kr.ckpt tmax=700 out=$tmp/kr.csv > /dev/null 2>&1
[ $rc = 1 ] && [ "$(diff $tmp/kx.csv $tmp/kr.csv | grep -c '^>')" -le 1 ] && [ "$(diff $tmp/kx.csv $tmp/kr.csv | grep -c '^<')" = 0 ] &&
  [ ! -e $tmp/kr.csv.tmp ]
ok $? "... and after a continuation that failed (exit $rc), the next resume= has the uninterrupted rows ($(diff $tmp/kx.csv $tmp/kr.csv | grep -c '^[<>]') differ of $(wc -l < $tmp/kx.csv))"
# A killed run's .tmp was checked to be this run's by its header only, and
# its rows were taken up to the checkpoint's time whatever they were: a
# .tmp of another run, one that lost rows (flushed, never synced: a
# machine's crash), or one edited, was joined silently. Each checkpoint
# now syncs the rows first and records what out= holds (its length, the
# FNV-1a of those bytes); resume= takes exactly those bytes, or refuses
# the file in one line, leaving it as it is. (The run kills itself at a
# time: the same file each time.)
cat > $tmp/kk.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("model1", shell.models.model1 { chi_c = a.chi_c }, a, function(s)
  local at = tonumber(os.getenv("AS_TEST_KILL_AT") or "")
  s:on("after_step", function(sh)
    if at and sh.t >= at then
      local f = io.open("/proc/self/stat"); local pid = f:read("a"):match("^(%d+)"); f:close()
      os.execute("kill -" .. (os.getenv("AS_TEST_KILL_SIG") or "KILL") .. " " .. pid)
    end
  end, { period = 1, name = "killer" })
end)
LUA
K="dt=1e-2 t_on=10 tmax=300"
$AS $tmp/kk.lua $K out=$tmp/ref.csv > /dev/null 2>&1
AS_TEST_KILL_AT=200 $AS $tmp/kk.lua $K checkpoint=$tmp/kk.ckpt checkpoint_every=3333 out=$tmp/kk.csv > /dev/null 2>&1
AS_TEST_KILL_AT=200 $AS $tmp/kk.lua $K chi_c=0.06 checkpoint=$tmp/ko.ckpt checkpoint_every=3333 out=$tmp/ko.csv > /dev/null 2>&1
AS_TEST_KILL_AT=200 $AS $tmp/kk.lua $K checkpoint=$tmp/kn.ckpt checkpoint_every=3333 > /dev/null 2>&1
cp $tmp/kk.csv.tmp $tmp/kk.killed; cp $tmp/kk.ckpt $tmp/kk.saved
# resume_with NAME: resume= kk.saved with out=NAME.csv, whose .tmp is NAME.tmp's copy
resume_with() {
    rm -f $tmp/$1.csv; cp $tmp/$1.tmp $tmp/$1.csv.tmp; cp ${2:-$tmp/kk.saved} $tmp/$1.ckpt
    ino=$(stat -c %i $tmp/$1.csv.tmp)
    $AS $tmp/kk.lua resume=$tmp/$1.ckpt checkpoint=$tmp/$1.ckpt tmax=300 out=$tmp/$1.csv > $tmp/out 2> $tmp/err; rc=$?
}
joined() { [ $rc = 0 ] && [ "$(diff $tmp/ref.csv $tmp/$1.csv | grep -c '^>')" -le 1 ] && [ "$(diff $tmp/ref.csv $tmp/$1.csv | grep -c '^<')" = 0 ] && [ ! -e $tmp/$1.csv.tmp ]; }
refused() {
    [ $rc = 2 ] && [ $(wc -l < $tmp/err) = 1 ] && grep -q "out=$tmp/$1.csv: '$tmp/$1.csv.tmp' $2" $tmp/err &&
        cmp -s $tmp/$1.tmp $tmp/$1.csv.tmp && [ "$(stat -c %i $tmp/$1.csv.tmp)" = $ino ] && [ ! -e $tmp/$1.csv ] && ! grep -q '^result' $tmp/out
}
cp $tmp/kk.killed $tmp/same.tmp; resume_with same
joined same; ok $? "resume= after SIGKILL, the .tmp checked against the checkpoint's record: the uninterrupted rows and the split's (rc=$rc)"
cp $tmp/ko.csv.tmp $tmp/other.tmp; resume_with other
refused other "is not the rows of the run resume=$tmp/other.ckpt holds up to its state: its first"
ok $? "a killed run's .tmp of another run (chi_c=0.06, the same series): refused in one line, left as it is (rc=$rc: $(head -1 $tmp/err))"
sed '100,110d' $tmp/kk.killed > $tmp/lost.tmp; resume_with lost
refused lost "is not the rows of the run resume=$tmp/lost.ckpt holds up to its state: it has "
ok $? "a .tmp that lost rows before the checkpoint: refused, left as it is (rc=$rc: $(head -1 $tmp/err))"
sed '50s/,0.05,/,0.06,/' $tmp/kk.killed > $tmp/edit.tmp; resume_with edit
refused edit "is not the rows of the run resume=$tmp/edit.ckpt holds up to its state: its first [0-9]* bytes are not the ones written by then"
ok $? "a .tmp edited by hand (one value): refused, left as it is (rc=$rc)"
{ cat $tmp/kk.killed; printf '200.5,0.05,389'; } > $tmp/long.tmp; resume_with long
joined long; ok $? "a .tmp with a cut row after the checkpoint's bytes (a crash's): joined exactly there (rc=$rc)"
cp $tmp/kk.killed $tmp/noout.tmp; resume_with noout $tmp/kn.ckpt
refused noout "holds rows, but the run resume=$tmp/noout.ckpt holds wrote no out=: they are another run's"
ok $? "a .tmp beside the checkpoint of a run without out=: refused, left as it is (rc=$rc: $(head -1 $tmp/err))"
# a checkpoint older than the record: its .tmp joined as before, by time
$AS -e "local s, st = shell.checkpoint.load('$tmp/kk.saved') st.paper.out = nil
  local o = {} for k, v in pairs(st) do o[k] = { state = function() return v end } end
  shell.checkpoint.save(s, '$tmp/older.ckpt', o)"
cp $tmp/kk.killed $tmp/old.tmp; resume_with old $tmp/older.ckpt
joined old; ok $? "a checkpoint without the record (older): the .tmp's rows before its time, as before (rc=$rc)"
# The rows at a phase's first step: a resume= from the switch's own
# checkpoint (a kill at the first step after it, before any periodic
# save) lacked the row at t_on + dt, which the uninterrupted run's row
# hook writes at that step (its first mark, t_on, fired there)
AS_TEST_KILL_AT=10 $AS $tmp/kk.lua $K checkpoint=$tmp/sw.ckpt checkpoint_every=3333 out=$tmp/sw.csv > /dev/null 2>&1
$AS $tmp/kk.lua resume=$tmp/sw.ckpt checkpoint=$tmp/sw.ckpt tmax=300 out=$tmp/sw.csv > $tmp/out 2> $tmp/err; rc=$?
joined sw; ok $? "resume= from the switch's checkpoint (killed at t_on + dt): every row, t_on + dt's too (rc=$rc; $(diff $tmp/ref.csv $tmp/sw.csv | grep -c '^<') missing)"
# a resume= killed while it copies out='s rows into its .tmp leaves a cut
# copy there: the next resume= took it over the whole out= (its rows lost,
# silently, or refused by the record); a .tmp that out= begins with is
# that copy, and out= is joined
AS_TEST_KILL_AT=200 AS_TEST_KILL_SIG=INT $AS $tmp/kk.lua $K checkpoint=$tmp/cp.ckpt out=$tmp/cp.csv > /dev/null 2>&1
cp $tmp/cp.csv $tmp/cp.whole; cp $tmp/cp.ckpt $tmp/cp.saved
$AS -e "local s, st = shell.checkpoint.load('$tmp/cp.saved') st.paper.out = nil
  local o = {} for k, v in pairs(st) do o[k] = { state = function() return v end } end
  shell.checkpoint.save(s, '$tmp/cp.older', o)"
for ck in saved older; do
    cp $tmp/cp.whole $tmp/cp.csv; head -c 16384 $tmp/cp.whole > $tmp/cp.csv.tmp; cp $tmp/cp.$ck $tmp/cp.ckpt
    $AS $tmp/kk.lua resume=$tmp/cp.ckpt checkpoint=$tmp/cp.ckpt tmax=300 out=$tmp/cp.csv > $tmp/out 2> $tmp/err; rc=$?
    joined cp; ok $? "a cut copy of out= in its .tmp (a resume= killed while copying), checkpoint $ck: out= joined whole (rc=$rc; $(diff $tmp/ref.csv $tmp/cp.csv | grep -c '^<') missing; $(head -c 100 $tmp/err))"
done
# a .tmp that is not a copy of out= is still refused (another run's rows)
cp $tmp/cp.whole $tmp/cp.csv; sed '30s/,0.05,/,0.06,/' $tmp/cp.whole | head -c 16384 > $tmp/cp.csv.tmp; cp $tmp/cp.saved $tmp/cp.ckpt
$AS $tmp/kk.lua resume=$tmp/cp.ckpt checkpoint=$tmp/cp.ckpt tmax=300 out=$tmp/cp.csv > $tmp/out 2> $tmp/err; rc=$?
[ $rc = 2 ] && [ -e $tmp/cp.csv.tmp ] && cmp -s $tmp/cp.whole $tmp/cp.csv
ok $? "a .tmp beside out= that out= does not begin with: refused as before, both left (rc=$rc)"
# a second SIGINT stops the script's Lua code, and the rows went with it
# (rec:abort removed the .tmp) though a checkpoint stood over them: the
# resumed file began at the checkpoint's time. Once synced for a
# checkpoint, they are left in the .tmp, as a killed run's, and joined
cat > $tmp/k2.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("model1", shell.models.model1 { chi_c = a.chi_c }, a, function(s)
  s:on("after_step", function(sh)
    if sh.t >= 200 then
      local f = io.open("/proc/self/stat"); local pid = f:read("a"):match("^(%d+)"); f:close()
      -- (from the background: sh's system() ignores SIGINT while its child runs)
      os.execute("(sleep 0.1; kill -INT " .. pid .. "; sleep 0.2; kill -INT " .. pid .. ") &")
      while true do end -- (Lua code the second signal stops)
    end
  end, { period = 1, name = "killer" })
end)
LUA
$AS $tmp/k2.lua $K checkpoint=$tmp/k2.ckpt checkpoint_every=3333 out=$tmp/k2.csv > $tmp/out 2> $tmp/err; rc1=$?
[ -e $tmp/k2.csv.tmp ] && [ ! -e $tmp/k2.csv ]; left=$?
$AS $tmp/kk.lua resume=$tmp/k2.ckpt checkpoint=$tmp/k2.ckpt tmax=300 out=$tmp/k2.csv > $tmp/out 2> $tmp/err; rc=$?
[ $rc1 = 130 ] && [ $left = 0 ] && joined k2
ok $? "a second SIGINT in a run with checkpoint=: its rows left in the .tmp and joined by resume= (exit $rc1, .tmp left: $left, rc=$rc, $(diff $tmp/ref.csv $tmp/k2.csv | grep -c '^<') missing)"
# a second SIGINT in the middle of out='s close (after the file's close,
# before its rename: the signal stress, INT2 at the run, 1 of 20) left the
# writer to __gc, which removed the .tmp though the last checkpoint stood
# over its rows: resume= wrote the continuation's alone. Rows synced for a
# checkpoint are now left by every abort (util's w:keep_on_abort)
cat > $tmp/k3.lua <<'LUA'
local util = require "activeshell.util"
local probe = util.open(os.getenv("AS_TEST_PROBE"))
local W = getmetatable(probe).__index
probe:abort()
local close = W.close
W.close = function(self)
  if self.path:match("k3%.csv$") then -- (the interrupt's own error, as signals.c raises it)
    self.f:close(); self.f = nil
    error({ message = "interrupted!" })
  end
  return close(self)
end
local a = shell.paper.args()
shell.paper.run("model1", shell.models.model1 { chi_c = a.chi_c }, a)
LUA
AS_TEST_PROBE=$tmp/probe $AS $tmp/k3.lua $K checkpoint=$tmp/k3.ckpt checkpoint_every=3333 out=$tmp/k3.csv > $tmp/out 2> $tmp/err; rc1=$?
[ -e $tmp/k3.csv.tmp ] && [ ! -e $tmp/k3.csv ]; left=$?
$AS $tmp/kk.lua resume=$tmp/k3.ckpt checkpoint=$tmp/k3.ckpt tmax=300 out=$tmp/k3.csv > $tmp/out 2> $tmp/err; rc=$?
[ $rc1 != 0 ] && [ $left = 0 ] && joined k3
ok $? "a second SIGINT in out='s close: its rows left in the .tmp and joined by resume= (exit $rc1, .tmp left: $left, rc=$rc, $(diff $tmp/ref.csv $tmp/k3.csv | grep -c '^<') missing)"
# a preparation a signal stopped without record_prep wrote out='s header
# alone; resume= with that out= was refused as another run's rows
# (a preparation of 10^6 steps, a second or more; the signal 0.25 s after the exec)
Q="dt=2e-3 t_on=2000 tmax=2001"
$AS scripts/model1.lua $Q out=$tmp/pr.ref > /dev/null 2>&1
env --default-signal=INT $AS scripts/model1.lua $Q checkpoint=$tmp/pr.ckpt out=$tmp/pr.csv > $tmp/out 2> $tmp/err & pid=$!
i=0; exe=$(readlink -f $AS)
while [ $i -lt 2000 ] && [ "$(readlink /proc/$pid/exe 2>/dev/null)" != "$exe" ]; do i=$((i + 1)); done
sleep 0.25; kill -INT $pid; wait $pid; rc1=$?
rows=$(($(wc -l < $tmp/pr.csv) - 2))
$AS scripts/model1.lua $Q resume=$tmp/pr.ckpt checkpoint=$tmp/pr.ckpt out=$tmp/pr.csv > $tmp/out 2> $tmp/err; rc=$?
[ $rc1 = 130 ] && [ $rows = 0 ] && [ $rc = 0 ] && cmp -s $tmp/pr.ref $tmp/pr.csv
ok $? "a preparation stopped by SIGINT (no record_prep: out= the header alone), resumed with that out=: the uninterrupted rows (exit $rc1, $rows rows, then rc=$rc: $(head -c 120 $tmp/err))"
# A SIGINT between the preparation's end and the run's first step (here
# in setup): the run stopped at once, its rule's K set, and its end row was
# left out by "s.t >= t_on", the prepared t being 499.99999999969 for
# t_on=500: out= held no row of the state its checkpoint holds, and
# resume= refused it as another run's ("no row at the state resume=
# starts from", found by the signal stress: INT2 at the preparation's end)
cat > $tmp/sw.lua <<'LUA'
local a = shell.paper.args()
shell.paper.run("model1", shell.models.model1 {}, a, function(s, run)
  if os.getenv("AS_TEST_SETUP_INT") and not run.resumed then
    local f = io.open("/proc/self/stat"); local pid = f:read("a"):match("^(%d+)"); f:close()
    os.execute("(sleep 0.05; kill -INT " .. pid .. ") &")
    local c = os.clock(); while os.clock() - c < 1 do end -- (the signal comes in setup)
  end
end)
LUA
W="p=0.05 dt=0.01 tmax=700"
for rp in false true; do
    $AS scripts/model1.lua $W record_prep=$rp out=$tmp/sw_$rp.ref > $tmp/sw.out 2>&1
    ref_hash=$(grep -o 'hash=[0-9a-f]*' $tmp/sw.out)
    AS_TEST_SETUP_INT=1 $AS $tmp/sw.lua $W record_prep=$rp checkpoint=$tmp/sw_$rp.ckpt out=$tmp/sw_$rp.csv > /dev/null 2>&1; rc1=$?
    $AS $tmp/sw.lua $W record_prep=$rp resume=$tmp/sw_$rp.ckpt checkpoint=$tmp/sw_$rp.ckpt out=$tmp/sw_$rp.csv > $tmp/sw.out 2> $tmp/err; rc=$?
    [ $rc1 = 130 ] && [ $rc = 0 ] && [ "$(grep -o 'hash=[0-9a-f]*' $tmp/sw.out)" = "$ref_hash" ] &&
        [ "$(diff $tmp/sw_$rp.ref $tmp/sw_$rp.csv | grep -c '^<')" = 0 ] && [ "$(diff $tmp/sw_$rp.ref $tmp/sw_$rp.csv | grep -c '^>')" -le 1 ]
    ok $? "a SIGINT before the run's first step (record_prep=$rp): resume= with that out= has the uninterrupted rows and hash (exit $rc1, then rc=$rc: $(head -c 120 $tmp/err))"
done
# a second SIGINT after the checkpoint of a preparation a signal stopped
# (its Lua code stopped before out= was closed): rec:abort removed the
# .tmp, never synced for that checkpoint, and the resumed out= began at
# its time, the preparation's rows lost. They are now synced and
# recorded with it, left in the .tmp and joined
cat > $tmp/p2.lua <<'LUA'
local a = shell.paper.args()
local core, ck = require "activeshell.core", require "activeshell.checkpoint"
local function self_int(delay)
  local f = io.open("/proc/self/stat"); local pid = f:read("a"):match("^(%d+)"); f:close()
  os.execute(("(sleep %s; kill -INT %s) &"):format(delay, pid))
end
local globe, fired = core.globe, false
core.globe = function(...) -- (a hook of the preparation's: the first SIGINT at t = 100)
  local s = globe(...)
  s:on("after_step", function(sh) if sh.t >= 100 and not fired then fired = true; self_int(0.05) end end,
    { period = 1, name = "killer" })
  return s
end
local save = ck.save
ck.save = function(s, ...) -- (the second once the preparation's checkpoint is written)
  local r = table.pack(save(s, ...))
  if s.t < 500 then self_int(0.1); while true do end end
  return table.unpack(r, 1, r.n)
end
shell.paper.run("model1", shell.models.model1 {}, a)
LUA
for rp in false true; do
    $AS $tmp/p2.lua $W record_prep=$rp checkpoint=$tmp/p2_$rp.ckpt out=$tmp/p2_$rp.csv > /dev/null 2>&1; rc1=$?
    [ -e $tmp/p2_$rp.csv.tmp ]; left=$?
    $AS scripts/model1.lua $W record_prep=$rp resume=$tmp/p2_$rp.ckpt checkpoint=$tmp/p2_$rp.ckpt out=$tmp/p2_$rp.csv > $tmp/sw.out 2> $tmp/err; rc=$?
    [ $rc1 = 130 ] && [ $left = 0 ] && [ $rc = 0 ] && [ ! -e $tmp/p2_$rp.csv.tmp ] &&
        [ "$(diff $tmp/sw_$rp.ref $tmp/p2_$rp.csv | grep -c '^<')" = 0 ] && [ "$(diff $tmp/sw_$rp.ref $tmp/p2_$rp.csv | grep -c '^>')" -le 1 ]
    ok $? "a second SIGINT after a stopped preparation's checkpoint (record_prep=$rp): its rows left in the .tmp and joined ($rc1, .tmp left: $left, rc=$rc, $(diff $tmp/sw_$rp.ref $tmp/p2_$rp.csv | grep -c '^<') missing)"
done
# a resume= of a run that ended steady wrote its first save (before the
# run) without that end: killed before its last save, it left a
# checkpoint the next resume= ran on from, to the next check (t=1392,
# not 1391; the signal stress: RKILL at result)
cat > $tmp/ks.lua <<'LUA'
local a = shell.paper.args()
local ck = require "activeshell.checkpoint"
local save, n = ck.save, 0
ck.save = function(...) -- (killed right after its first save)
  local r = table.pack(save(...))
  n = n + 1
  if n == 1 then
    local f = io.open("/proc/self/stat"); local pid = f:read("a"):match("^(%d+)"); f:close()
    os.execute("kill -KILL " .. pid)
  end
  return table.unpack(r, 1, r.n)
end
shell.paper.run("model1", shell.models.model1 {}, a)
LUA
S="p=0.05 dt=0.01 tmax=2500"
end_of() { grep -o 'status=[a-z]* .* t=[0-9.]* steps=[0-9]*' "$1"; grep -o 'hash=[0-9a-f]*' "$1"; }
$AS scripts/model1.lua $S checkpoint=$tmp/ks.ckpt > $tmp/ks.ref 2>&1
$AS $tmp/ks.lua $S resume=$tmp/ks.ckpt checkpoint=$tmp/ks.ckpt > /dev/null 2>&1; rc1=$?
$AS scripts/model1.lua $S resume=$tmp/ks.ckpt checkpoint=$tmp/ks.ckpt > $tmp/ks.out 2>&1; rc=$?
[ $rc1 = 137 ] && [ $rc = 0 ] && grep -q 'status=steady' $tmp/ks.ref && [ "$(end_of $tmp/ks.out | sed 's/wall_s=[^ ]* //')" = "$(end_of $tmp/ks.ref | sed 's/wall_s=[^ ]* //')" ]
ok $? "a resume= of a run that ended steady, killed after its first save, resumed again: the same end (exit $rc1, then $(grep -o 't=[0-9.]* steps=[0-9]*' $tmp/ks.out))"
# the first milliseconds of the program, while the outputs are examined
# and opened (a Ctrl-C there was lost when the library asked sh, whose
# system() ignores SIGINT while its child runs): the run is interrupted or
# killed by the signal, never finished. A job started with & ignores
# SIGINT, as a terminal's run does not: env gives it the default back, and
# the delay counts from the program's exec (its /proc exe is the program).
exe=$(readlink -f $AS)
for sig in INT TERM; do
    want=130; [ $sig = TERM ] && want=143
    bad=0
    for d in $(seq 0.002 0.002 0.060); do
        rm -f $tmp/e.csv $tmp/e.ckpt
        env --default-signal=INT $AS scripts/model1.lua dt=0.01 tmax=3000 out=$tmp/e.csv checkpoint=$tmp/e.ckpt >$tmp/out 2>$tmp/err & pid=$!
        i=0
        while [ $i -lt 2000 ] && [ "$(readlink /proc/$pid/exe 2>/dev/null)" != "$exe" ]; do i=$((i + 1)); done
        sleep $d; kill -$sig $pid; wait $pid; rc=$?
        if [ $rc != $want ] || grep -q "cannot examine" $tmp/err; then bad=$((bad + 1)); echo "#   SIG$sig at ${d}s: exit $rc $(head -1 $tmp/err)"; fi
    done
    [ $bad = 0 ]; ok $? "SIG$sig every 2 ms of the first 60 ms (30 runs): exit $want each time, never finished or misread ($bad)"
done
# Lua code that loops inside a coroutine stops at the second signal, as
# on the main thread: the hook was set on the main thread only, and such a
# loop ignored every SIGINT and SIGTERM (kill -9 ended it); also a loop in
# a __close that coroutine.close runs, or a wrap's close after its error,
# in the coroutine closed (they ignored both SIGINTs, not in the chain)
mk="io.open('$tmp/co.mark', 'w'):close() while true do end"
for how in wrap resume nested close wrap_close; do
    case $how in
    close) loop="local co = coroutine.create(function() local c <close> = setmetatable({}, {__close = function() $mk end}) coroutine.yield() end) coroutine.resume(co) coroutine.close(co)" ;;
    wrap_close) loop="coroutine.wrap(function() local c <close> = setmetatable({}, {__close = function() $mk end}) error('x') end)()" ;;
    wrap) loop='coroutine.wrap(function() while true do end end)()' ;;
    resume) loop='local co = coroutine.create(function() while true do end end) while true do coroutine.resume(co) end' ;;
    nested) loop='coroutine.wrap(function() coroutine.wrap(function() while true do end end)() end)()' ;;
    esac
    rm -f $tmp/co.mark
    case $how in close | wrap_close) ;; *) loop="io.open('$tmp/co.mark', 'w'):close() $loop" ;; esac
    $AS -e "$loop" > $tmp/out 2> $tmp/err & pid=$!
    i=0; while [ ! -e $tmp/co.mark ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
    kill -INT $pid; sleep 0.2; kill -INT $pid
    i=0; while kill -0 $pid 2>/dev/null && [ $i -lt 100 ]; do sleep 0.05; i=$((i + 1)); done
    kill -KILL $pid 2>/dev/null; wait $pid; rc=$?
    [ $rc = 130 ] && [ "$(cat $tmp/err)" = "activeshell: interrupted!" ]; ok $? "a loop in a coroutine ($how) stops at the second SIGINT: exit 130 in one line (rc=$rc): $(head -1 $tmp/err)"
done
# SIGHUP ignored from the start (nohup) stays ignored: the run goes on
sh -c "trap '' HUP; exec $AS -e 'local s = shell.globe{} os.execute(\"kill -HUP \$PPID\") print(s:run{max_steps = 10, steady = false})'" > $tmp/out 2>&1; rc=$?
[ $rc = 0 ] && grep -q "after 10 steps" $tmp/out; ok $? "SIGHUP ignored by the caller (nohup) stays ignored: the run finishes, exit 0 (rc=$rc)"
# a signal while gnuplot draws (a stand-in that says when it starts, then
# draws): system() ignored SIGINT while its child ran, so SIGINT to the
# program alone was lost (the picture drawn, exit 0), and SIGINT to its
# process group (Ctrl-C) killed gnuplot and read as its failure (exit 1,
# "gnuplot failed ...: " and nothing after it)
if command -v gnuplot >/dev/null 2>&1 && command -v setsid >/dev/null 2>&1; then
    printf '#!/bin/sh\ncp "$1" "$GP_MARK.gp"; : > "$GP_MARK"\nsleep 1\nexec gnuplot "$@"\n' > $tmp/gp; chmod +x $tmp/gp
    for whom in program group; do
        rm -f $tmp/gp.mark $tmp/pic.png
        GNUPLOT=$tmp/gp GP_MARK=$tmp/gp.mark TMPDIR=$tmp setsid $AS -e "shell.globe{}:snapshot('$tmp/pic.png')" > $tmp/out 2> $tmp/err & pid=$!
        i=0; while [ ! -e $tmp/gp.mark ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i + 1)); done
        if [ $whom = program ]; then kill -INT $pid; else kill -INT -$pid; fi
        wait $pid; rc=$?
        if [ $whom = program ]; then
            [ $rc = 130 ] && [ -s $tmp/pic.png ]; ok $? "SIGINT to the program while gnuplot draws: the picture is finished, exit 130 (rc=$rc) $(head -1 $tmp/err)"
        else
            # (and no scratch data left in $TMPDIR, named nowhere: it was)
            data=$(grep -o "$tmp/activeshell-[A-Za-z0-9]*\.dat" $tmp/gp.mark.gp | head -1)
            [ $rc = 130 ] && [ "$(cat $tmp/err)" = "activeshell: (command line):1: plot: gnuplot was stopped by a signal (SIGINT): no picture drawn" ] &&
                [ ! -e $tmp/pic.png ] && [ ! -e $tmp/pic.png.tmp ] && [ -n "$data" ] && [ ! -e "$data" ]
            ok $? "SIGINT to its group (Ctrl-C) while gnuplot draws: one line, exit 130, no picture, .tmp or scratch data (rc=$rc, ${data:-no data named}): $(head -1 $tmp/err)"
            rm -f "$data"
        fi
    done
    # gnuplot failing keeps its script, named in the one line, and the
    # data it reads (to reproduce the failure); each failure names its own
    printf '#!/bin/sh\necho "line 1: unknown terminal" >&2\nexit 1\n' > $tmp/gpbad; chmod +x $tmp/gpbad
    GNUPLOT=$tmp/gpbad TMPDIR=$tmp $AS -e "local s = shell.globe{} for i = 1, 2 do print(select(2, pcall(s.snapshot, s, '$tmp/bad.png'))) end" > $tmp/out 2> $tmp/err; rc=$?
    gps=$(grep -o "$tmp/activeshell-[A-Za-z0-9]*\.gp" $tmp/out | sort -u)
    all=1; for g in $gps; do d=$(grep -o "$tmp/activeshell-[A-Za-z0-9]*\.dat" $g | head -1); [ -s "$g" ] && [ -s "$d" ] || all=0; rm -f "$g" "$d"; done
    [ $rc = 0 ] && [ "$(echo $gps | wc -w)" = 2 ] && [ $all = 1 ] && [ "$(grep -c "plot: gnuplot failed (script kept in $tmp/activeshell-.*\.gp): line 1: unknown terminal$" $tmp/out)" = 2 ]
    ok $? "gnuplot failing twice: each names its own kept script, which with its data is there (rc=$rc): $(head -1 $tmp/out)"
fi
# a signal that cuts a blocked write to standard output (a pipe whose
# reader waits, a slow terminal) loses nothing: the write goes on where it
# stopped (the C library dropped the cut bytes and marked the stream
# failed: a run stopped by Ctrl-C at its step boundary, the session then
# fine, ended "cannot write standard output", status 1; the terminal
# fuzzer, tests/fuzz_tty.lua, found it)
mkfifo $tmp/slow
cat > $tmp/slow.in <<'L'
s = shell.globe{dt = 1e-2}
s:on("after_step", function() print(("y"):rep(99)) end)
r = s:run{tmax = 1e9, steady = false}
print("END", r)
L
(sleep 1.2; cat) < $tmp/slow > $tmp/slow.out & rd=$!
$AS -i < $tmp/slow.in > $tmp/slow 2> $tmp/slow.err & pid=$!
sleep 0.7; kill -INT $pid; wait $pid; rc=$?; wait $rd
bad=$(grep -cv '^\(y\{99\}\|END	interrupted\|1\)$' $tmp/slow.out)
[ $rc = 0 ] && [ ! -s $tmp/slow.err ] && [ "$bad" = 0 ] && grep -q "^END	interrupted$" $tmp/slow.out && [ "$(grep -c "^y" $tmp/slow.out)" -gt 600 ]
ok $? "SIGINT while a write to a stalled pipe blocks: the run stops, every line whole, no message, exit 0 (rc=$rc, $bad bad lines): $(head -1 $tmp/slow.err)"
# the same on standard error, which kept the C library's stream: a write
# that a signal cut with nothing written yet (the pipe full) was dropped,
# a line of io.stderr:write or a piece of a message lost. Lines written in
# a loop, and an error's message after the pipe was filled, each under a
# SIGINT while the reader waits: every byte arrives
rm -f $tmp/slow
mkfifo $tmp/slow
(sleep 1.2; cat) < $tmp/slow > $tmp/slowe.out & rd=$!
$AS -e 'for i = 1, 3000 do io.stderr:write(("e"):rep(99), "\n") end for i = 1, 3000 do io.stderr:write(("f"):rep(99) .. "\n") end' 2> $tmp/slow & pid=$!
sleep 0.5; kill -INT $pid; wait $pid; rc=$?; wait $rd
bad=$(grep -cv '^\(e\{99\}\|f\{99\}\)$' $tmp/slowe.out)
[ $rc = 130 ] && [ "$bad" = 0 ] && [ "$(grep -c '^e' $tmp/slowe.out)" = 3000 ] && [ "$(grep -c '^f' $tmp/slowe.out)" = 3000 ]
ok $? "SIGINT while io.stderr:write to a stalled pipe blocks: all 6000 lines whole, exit 130 (rc=$rc, $bad bad, $(wc -l < $tmp/slowe.out) lines)"
(sleep 1.2; cat) < $tmp/slow > $tmp/slowe.out & rd=$!
$AS -e 'io.stderr:write(("e"):rep(65535), "\n") error(("x"):rep(5000), 0)' 2> $tmp/slow & pid=$!
sleep 0.5; kill -INT $pid; wait $pid; rc=$?; wait $rd
[ $rc = 130 ] && [ "$(sed -n 2p $tmp/slowe.out)" = "activeshell: $(printf "%5000s" | tr ' ' x)" ] && [ "$(sed -n 3p $tmp/slowe.out)" = "stack traceback:" ] && [ "$(tail -1 $tmp/slowe.out)" = "	(command line):1: in main chunk" ]
ok $? "SIGINT while an error's message to a full pipe blocks: the message and its traceback whole, exit 130 (rc=$rc, $(sed -n 2p $tmp/slowe.out | wc -c) bytes)"
# os.execute is Lua's without system(3), which ignored SIGINT in the program
# while the command ran: a Ctrl-C (to the group) killed the command and
# the run went on to tmax with exit 0, and a SIGINT to the program alone
# was lost. Now the run stops at its next step boundary after the command
# (status=interrupted, exit 130), which keeps its results; SIGTERM waits
# for the command too, and a second SIGINT stops the Lua code after it
cat > $tmp/ex.lua <<'L'
s = shell.globe{dt = 1e-2}
local got
s:on("after_step", function() if not got then got = {os.execute(arg[1])} end end)
r = s:run{tmax = 3000, steady = false}
print("END", r, s.t, got[1], got[2], got[3])
L
ended() { awk -v w="$1" '$1 == "END" && $2 " " $4 " " $5 " " $6 == w && $3 < 1 { f = 1 } END { exit !f }' $tmp/ex.out; }
if command -v setsid >/dev/null 2>&1; then
    setsid $AS $tmp/ex.lua "sleep 2" > $tmp/ex.out 2> $tmp/ex.err & pid=$!
    sleep 0.5; kill -INT -$pid; wait $pid; rc=$?
    [ $rc = 130 ] && ended "interrupted nil signal 2" && [ ! -s $tmp/ex.err ]
    ok $? "Ctrl-C (the group) during a callback's os.execute: the run stops after it, exit 130 (rc=$rc): $(cat $tmp/ex.out $tmp/ex.err)"
fi
$AS $tmp/ex.lua "sleep 1; exit 3" > $tmp/ex.out 2> $tmp/ex.err & pid=$!
sleep 0.5; kill -INT $pid; wait $pid; rc=$?
[ $rc = 130 ] && ended "interrupted nil exit 3" && [ ! -s $tmp/ex.err ]
ok $? "SIGINT to the program alone during os.execute: the command ends, then the run stops, exit 130 (rc=$rc): $(cat $tmp/ex.out $tmp/ex.err)"
$AS $tmp/ex.lua "sleep 1.5" > $tmp/ex.out 2> $tmp/ex.err & pid=$!
sleep 0.5; kill -TERM $pid; wait $pid; rc=$?
[ $rc = 143 ] && ended "interrupted true exit 0" && [ ! -s $tmp/ex.err ]
ok $? "SIGTERM during os.execute: the command ends, then the run stops, exit 143 (rc=$rc): $(cat $tmp/ex.out $tmp/ex.err)"
$AS $tmp/ex.lua "sleep 1.5" > $tmp/ex.out 2> $tmp/ex.err & pid=$!
sleep 0.5; kill -INT $pid; sleep 0.3; kill -INT $pid; wait $pid; rc=$?
[ $rc = 130 ] && [ ! -s $tmp/ex.out ] && [ "$(cat $tmp/ex.err)" = "activeshell: in after_step callback 'hook': interrupted!" ]
ok $? "a second SIGINT during os.execute: the Lua code stops after the command, one line, exit 130 (rc=$rc): $(cat $tmp/ex.out $tmp/ex.err)"
out=$($AS -e 'print(os.execute()) print(os.execute("true")) print(os.execute("exit 3")) print(os.execute("kill -9 $$"))
  print(os.execute("-x")) print(select(2, pcall(os.execute, {})))' 2>/dev/null)
[ "$out" = "$(printf 'true\ntrue\texit\t0\nnil\texit\t3\nnil\tsignal\t9\nnil\texit\t2\n(command line):2: argument #1 (the command) must be a string (got table)')" ]
ok $? "os.execute's results are Lua's (a shell there; exit 0, 3; a signal; sh's own exit 2 at a command named like an option, as system() gives it; a wrong type, the program's usage error): $(echo $out)"
# a signal before the handlers were set (while the Lua state was made and
# its libraries opened) killed the program with no message and no result
# line; they are set first thing in main now, so it stops the run as any
# first signal does. strace delivers it at a system call of those
# moments: the first ioctl (standard output's isatty, main's first look),
# the readlink of /proc/self/exe (the package path, in the state's set-up)
if command -v strace >/dev/null 2>&1 && strace -o /dev/null true 2>/dev/null; then
    for at in ioctl:INT:130 readlink:TERM:143 readlink:HUP:129; do
        call=${at%%:*}; sig=${at#*:}; want=${sig#*:}; sig=${sig%:*}
        strace -o /dev/null -e trace=$call -e inject=$call:signal=SIG$sig:when=1 \
            $AS scripts/model1.lua p=0.05 dt=0.01 tmax=600 checkpoint=$tmp/early.ckpt > $tmp/early.out 2> $tmp/early.err; rc=$?
        t=$($AS -e "print(shell.load('$tmp/early.ckpt').t)" 2>&1)
        [ $rc = $want ] && grep -q "^result status=interrupted .* t=0 " $tmp/early.out && [ "$t" = 0.0 ] &&
            [ "$(wc -l < $tmp/early.err)" = 1 ] && grep -q "^activeshell: interrupted during the preparation at t=0; " $tmp/early.err
        ok $? "SIG$sig at the program's first $call, before the run: status=interrupted, its one line, the checkpoint at t=0, exit $want (rc=$rc, t=$t) $(head -c 80 $tmp/early.out)"
        rm -f $tmp/early.ckpt
    done
    # and at the end: a signal after the exit status was chosen (during the
    # last flush of standard output, or lua_close) was lost, exit 0
    for at in INT:130 TERM:143; do
        sig=${at%:*}; want=${at#*:}
        strace -o /dev/null -e trace=write -e inject=write:signal=SIG$sig:when=1 $AS -e 'io.write(("x"):rep(100))' > $tmp/late.out 2> $tmp/late.err; rc=$?
        [ $rc = $want ] && [ "$(cat $tmp/late.out)" = "$(printf "%100s" | tr ' ' x)" ] && [ ! -s $tmp/late.err ]
        ok $? "SIG$sig at the last flush of standard output: exit $want, the output whole (rc=$rc, $(wc -c < $tmp/late.out) bytes) $(head -1 $tmp/late.err)"
    done
fi
# after the state's close: the handler pointed at it to the end, so a
# second signal during os.exit's exit (its handlers, the libraries'
# destructors: here one that raises two SIGINTs) set a hook in the freed
# state (valgrind: an invalid read in lua_sethook from on_signal). The
# close detaches it first (as_signals_detach).
if command -v valgrind >/dev/null 2>&1 && command -v cc >/dev/null 2>&1; then
    printf '#include <signal.h>\n__attribute__((destructor)) static void late(void) { raise(SIGINT); raise(SIGINT); }\n' > $tmp/late.c
    if cc -shared -fPIC -o $tmp/late.so $tmp/late.c 2>/dev/null; then
        for end in 'os.exit(0, true)' 'io.write("x") os.exit(3, true)'; do
            LD_PRELOAD=$tmp/late.so valgrind -q --error-exitcode=99 $AS -e "$end" > $tmp/vg.out 2> $tmp/vg.err; rc=$?
            want=0; case $end in *3*) want=3 ;; esac
            [ $rc = $want ] && ! grep -q "Invalid" $tmp/vg.err
            ok $? "two SIGINTs after $end closed the state: no use of the freed state (valgrind), exit $want (rc=$rc) $(grep -m1 -A1 Invalid $tmp/vg.err | tr '\n' ' ')"
        done
    fi
fi
# the first failed write's reason is named, where "a write failed" said none
out=$($AS -e 'for i = 1, 1e4 do print(("z"):rep(50)) end' 2>&1 >/dev/full); rc=$?
[ $rc = 1 ] && [ "$out" = "activeshell: cannot write standard output: No space left on device" ]; ok $? "print to /dev/full: exit 1, the system's reason (rc=$rc): $out"
# code no stop hook reaches ends at the third signal, a second after the
# second, at once and in one line, with the signal's status (it ran on
# after any number of signals, until SIGKILL): a looping finalizer (Lua
# runs __gc with hooks off), one in a callback under an instruction
# budget, one at the program's end, a C call that does not return (a
# pattern of exponential backtracking), a loop whose pcall catches the stop
cat > $tmp/st_gc.lua <<'L'
setmetatable({}, {__gc = function() while true do end end}); collectgarbage()
L
cat > $tmp/st_budget.lua <<'L'
local s = shell.globe{ntheta = 6, nphi = 8}
s:set_budget(1000)
s:on("after_step", function() setmetatable({}, {__gc = function() while true do end end}); collectgarbage() end)
s:step(3)
L
cat > $tmp/st_exit.lua <<'L'
G = setmetatable({}, {__gc = function() while true do end end})
L
cat > $tmp/st_find.lua <<'L'
print(string.find(("a"):rep(40), ("a*"):rep(40) .. "b"))
L
cat > $tmp/st_pcall.lua <<'L'
while true do pcall(function() while true do end end) end
L
third() { # third SIG SCRIPT: the status, and the first line of stderr in $tmp/st.err
    $AS "$2" > /dev/null 2> $tmp/st.err & p=$!
    sleep 0.3; kill -$1 $p; sleep 0.1; kill -$1 $p; sleep 1.1; kill -$1 $p
    i=0; while kill -0 $p 2>/dev/null && [ $i -lt 30 ]; do sleep 0.1; i=$((i + 1)); done
    kill -KILL $p 2>/dev/null; wait $p
}
for c in gc:INT:130 budget:INT:130 exit:TERM:143 find:INT:130 pcall:HUP:129; do
    name=${c%%:*}; rest=${c#*:}; sig=${rest%%:*}; want=${rest#*:}
    third $sig $tmp/st_$name.lua; rc=$?
    [ $rc = $want ] && [ "$(wc -l < $tmp/st.err)" = 1 ] && grep -q "^activeshell: a third signal: ending at once" $tmp/st.err
    ok $? "a third SIG$sig ends $name at once, one line, exit $rc (it ran on: 137 after SIGKILL): $(head -1 $tmp/st.err)"
done
# ... but not a third that comes within a second of the second (a fast
# triple press leaves the orderly stop its time): a fourth, later, does
$AS $tmp/st_pcall.lua > /dev/null 2> $tmp/st.err & p=$!
sleep 0.3; kill -INT $p; sleep 0.1; kill -INT $p; sleep 0.1; kill -INT $p; sleep 0.5
kill -0 $p 2>/dev/null; alive=$?
sleep 0.6; kill -INT $p; i=0; while kill -0 $p 2>/dev/null && [ $i -lt 30 ]; do sleep 0.1; i=$((i + 1)); done
kill -KILL $p 2>/dev/null; wait $p; rc=$?
[ $alive = 0 ] && [ $rc = 130 ]; ok $? "a third signal within a second of the second does not end at once; a fourth a second later does (alive=$alive, rc=$rc)"
echo "1..$n"
