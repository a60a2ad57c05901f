#!/bin/sh
# A staircase (protocol.staircase, examples/branches.lua) stopped by SIGINT
# in the middle: its levels file holds the levels ended by then, whole (the
# rows of the run that never stopped), the checkpoint loads, and resume=
# goes on to the uninterrupted end: the same hash and the same levels file.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
hash() { grep '^result ' "$1" | tr ' ' '\n' | sed -n 's/^hash=//p'; }
run="examples/branches.lua lo=0.065 hi=0.075 dp=0.005 dt=2e-3"
$AS $run out=$tmp/whole.csv > $tmp/whole.out 2>&1
rows=$(tail -n +3 $tmp/whole.csv | wc -l)
[ "$rows" = 5 ] && grep -q '^result status=steady ' $tmp/whole.out; ok $? "the staircase in one run: 5 levels, steady ($rows rows)"
$AS $run out=$tmp/part.csv checkpoint=$tmp/part.ckpt > $tmp/part.out 2>&1 & pid=$!
i=0 # SIGINT once two levels have ended (the file is written at each level's end)
while [ $i -lt 600 ] && [ "$(tail -n +3 $tmp/part.csv 2>/dev/null | wc -l)" -lt 2 ]; do sleep 0.05; i=$((i + 1)); done
kill -INT $pid; wait $pid; rc=$?
got=$(tail -n +3 $tmp/part.csv | wc -l)
[ $rc = 130 ] && grep -q '^result status=interrupted ' $tmp/part.out; ok $? "SIGINT mid-staircase: exit $rc, status=interrupted"
head -n $((got + 2)) $tmp/whole.csv | cmp -s - $tmp/part.csv && [ "$got" -ge 2 ] && [ "$got" -lt 5 ] && [ ! -e $tmp/part.csv.tmp ]
ok $? "the levels file is whole: the header and the first $got levels of the run in one, no .tmp left"
t=$($AS -e "print(shell.load('$tmp/part.ckpt').t)" 2>&1)
awk -v t="$t" 'BEGIN { exit !(t ~ /^[0-9.e+-]+$/ && t + 0 > 500) }'; ok $? "the checkpoint loads, at the time the run stopped (t=$t)"
$AS $run out=$tmp/part.csv resume=$tmp/part.ckpt > $tmp/resumed.out 2>&1
[ -n "$(hash $tmp/whole.out)" ] && [ "$(hash $tmp/whole.out)" = "$(hash $tmp/resumed.out)" ] && cmp -s $tmp/whole.csv $tmp/part.csv
ok $? "resume= goes on to the uninterrupted end: hash $(hash $tmp/resumed.out), the same levels file"
# levels= is no other output of the run: the same file as checkpoint= or
# resume= is refused before the run (exit 2, one line), nothing written and
# the resume= file as it was (it was clobbered at the first level's end)
$AS $run out=$tmp/same.ckpt checkpoint=$tmp/same.ckpt > /dev/null 2> $tmp/same.err; rc=$?
[ $rc = 2 ] && [ "$(wc -l < $tmp/same.err)" = 1 ] && grep -q "checkpoint= and levels= name the same file" $tmp/same.err && [ ! -e $tmp/same.ckpt ]
ok $? "levels= the same file as checkpoint=: refused before the run, exit $rc ($(cat $tmp/same.err))"
cp $tmp/part.ckpt $tmp/keep.ckpt
$AS $run out=$tmp/keep.ckpt resume=$tmp/keep.ckpt > /dev/null 2> $tmp/same.err; rc=$?
[ $rc = 2 ] && grep -q "resume= and levels= name the same file" $tmp/same.err && cmp -s $tmp/part.ckpt $tmp/keep.ckpt
ok $? "levels= the same file as resume=: refused, the file as it was, exit $rc ($(cat $tmp/same.err))"
# a staircase whose last level ended at its hold (status=tmax) before the
# run's tmax, resumed: that end, not the last level's pressure held on to
# tmax (found by tests/fuzz_resume.lua: t=750 for 600, another A and hash)
held="examples/branches.lua lo=0.06 hi=0.065 dp=0.005 hold=100 t_on=100 dt=1e-2 tmax=750"
$AS $held out=$tmp/held.csv checkpoint=$tmp/held.ckpt > $tmp/held.out 2>&1
cp $tmp/held.csv $tmp/held1.csv
$AS $held out=$tmp/held.csv checkpoint=$tmp/held.ckpt resume=$tmp/held.ckpt > $tmp/held2.out 2>&1
a=$(grep '^result' $tmp/held.out | sed 's/ wall_s=[^ ]*//'); b=$(grep '^result' $tmp/held2.out | sed 's/ wall_s=[^ ]*//')
echo "$a" | grep -q ' t=400 ' && [ "$a" = "$b" ] && cmp -s $tmp/held.csv $tmp/held1.csv
ok $? "resume= of a staircase ended at its last hold: that end, its result line but wall_s and its levels ($(echo "$b" | grep -o ' t=[^ ]*\| hash=[^ ]*' | tr -d '\n'))"
echo "1..$n"
