#!/bin/sh
# The sweep and output fuzzer (tests/fuzz_sweep.lua) in make test: one
# fixed seed of a few cases with ./activeshell (make fuzz-sweep runs many
# under ASan/UBSan), the same draw twice, and its oracle on a program that
# answers nothing.
n=0; AS=${AS:-./activeshell}; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
$AS tests/fuzz_sweep.lua seed=1 n=10 as=$AS > $tmp/out 2>&1; rc=$?
[ $rc = 0 ] && grep -q "seed 1, 10 cases (.*), 0 failed" $tmp/out
ok $? "seed 1, 10 cases: no crash, hang, report, lost file, spilled message, left worker or wrong exit status (rc=$rc): $(grep -v '^#' $tmp/out | tail -1)"
$AS tests/fuzz_sweep.lua seed=7 n=3 print=1 as=true > $tmp/a 2>&1; $AS tests/fuzz_sweep.lua seed=7 n=3 print=1 as=true > $tmp/b 2>&1
sed 's/activeshell\.[A-Za-z0-9]*/TMP/g' $tmp/a > $tmp/a2; sed 's/activeshell\.[A-Za-z0-9]*/TMP/g' $tmp/b > $tmp/b2
cmp -s $tmp/a2 $tmp/b2 && grep -q "^-- case 3 of seed 7" $tmp/a; ok $? "a seed draws the same cases each time"
$AS tests/fuzz_sweep.lua seed=2 n=3 only=sweep as=true keep=$tmp/kept > $tmp/out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "seed 2, 3 cases (sweep 3), [1-3] failed" $tmp/out && [ -n "$(ls $tmp/kept)" ]
ok $? "the oracle fails a program that answers nothing, and keeps its case (rc=$rc): $(tail -1 $tmp/out)"
echo "1..$n"
