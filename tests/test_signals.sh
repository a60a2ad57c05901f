#!/bin/sh
# Signals at odd moments (issue 12, class 4): SIGINT or SIGTERM during the
# preparation phase of a model run still writes the requested checkpoint,
# which then loads at the time where the run stopped; the run exits 130
# or 143 with its result line.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
for sig in INT TERM; do
    want=130; [ $sig = TERM ] && want=143
    ck=$tmp/prep_$sig.ckpt
    $AS scripts/model1.lua p=0.05 dt=1e-3 checkpoint=$ck >$tmp/out 2>$tmp/err & pid=$!
    sleep 0.4; kill -$sig $pid; wait $pid; rc=$?
    [ $rc = $want ] && grep -q "status=interrupted" $tmp/out; ok $? "SIG$sig in the preparation: exit $rc, status=interrupted"
    t=$($AS -e "print(shell.load('$ck').t)" 2>&1)
    awk -v t="$t" 'BEGIN { exit !(t ~ /^[0-9.e+-]+$/ && t + 0 >= 0 && t + 0 < 500) }'; ok $? "SIG$sig in the preparation: the checkpoint holds the state where it stopped (t=$t)"
done
echo "1..$n"
