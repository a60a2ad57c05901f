#!/bin/sh
# The terminal fuzzer (tests/fuzz_tty.lua) in make test: one fixed seed of
# two sessions typed into tmux with ./activeshell (make fuzz-tty runs many
# under ASan/UBSan), and its oracle on a program that is no REPL at all.
n=0; AS=${AS:-./activeshell}; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
if ! command -v tmux >/dev/null; then echo "ok 1 - the terminal fuzzer # SKIP tmux is not installed"; echo "1..1"; exit 0; fi
$AS tests/fuzz_tty.lua seed=1 n=2 as=$AS > $tmp/out 2>&1; rc=$?
[ $rc = 0 ] && grep -q "seed 1, 2 sessions, 0 failed" $tmp/out; ok $? "seed 1, 2 sessions at a terminal: the REPL answers after Ctrl-C, ends 0 at Ctrl-D, keeps its history (rc=$rc): $(grep -v '^#' $tmp/out | tail -1)"
$AS tests/fuzz_tty.lua seed=1 n=1 as=true keep=$tmp/kept > $tmp/out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "ended before the sentinel" $tmp/out && [ -s $tmp/kept/tty_seed1_session1.txt ]
ok $? "the oracle fails a program that answers nothing, and keeps its keys (rc=$rc)"
$AS tests/fuzz_tty.lua replay=$tmp/kept/tty_seed1_session1.txt as=$AS > $tmp/out 2>&1; rc=$?
[ $rc = 0 ] && grep -q "1 sessions, 0 failed" $tmp/out; ok $? "a kept session types again with replay= (rc=$rc)"
echo "1..$n"
