#!/bin/sh
# The REPL fuzzer (tests/fuzz_repl.lua) in make test: one fixed seed of a
# few sessions with ./activeshell (make fuzz-repl runs many under
# ASan/UBSan), the same draw twice, and its oracle on a program that is
# no REPL at all.
n=0; AS=${AS:-./activeshell}; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
$AS tests/fuzz_repl.lua seed=1 n=6 as=$AS > $tmp/out 2>&1; rc=$?
[ $rc = 0 ] && grep -q "seed 1, 6 sessions, 0 failed" $tmp/out; ok $? "seed 1, 6 sessions: no crash, hang, report, spilled message or wrong exit status (rc=$rc): $(grep -v '^#' $tmp/out | tail -1)"
$AS tests/fuzz_repl.lua seed=7 n=2 print=1 as=$AS > $tmp/a 2>&1; $AS tests/fuzz_repl.lua seed=7 n=2 print=1 as=$AS > $tmp/b 2>&1
cmp -s $tmp/a $tmp/b && grep -q "^-- session 2 of seed 7" $tmp/a; ok $? "a seed draws the same sessions each time"
$AS tests/fuzz_repl.lua seed=1 n=2 as=true keep=$tmp/kept > $tmp/out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "seed 1, 2 sessions, 2 failed" $tmp/out && [ -s $tmp/kept/seed1_session1.txt ] && [ -s $tmp/kept/seed1_session2.txt ]
ok $? "the oracle fails a program that answers nothing, and keeps its session (rc=$rc)"
echo "1..$n"
