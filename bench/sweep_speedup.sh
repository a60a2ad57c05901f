#!/bin/sh
# A sweep on 1 worker and on 2, side by side: the speed-up, and the rows
# must be identical (results do not depend on the worker count).
cd "$(dirname "$0")/.." || exit 1
t=$(mktemp -d)
for w in 1 2; do
    s=$(date +%s.%N)
    ./activeshell scripts/sweep.lua script=scripts/model1.lua p=0.05:0.08:0.01 dt=1e-2 workers=$w out=$t/w$w.csv >/dev/null || exit 1
    e=$(date +%s.%N)
    echo "$w $(echo "$e - $s" | bc)" >> $t/times
done
# wall_s differs run to run; compare everything else (its column found by name)
nowall() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "wall_s") w = i }
    { out = ""; sep = ""; for (i = 1; i <= NF; i++) if (i != w) { out = out sep $i; sep = "," } print out }' "$1"; }
nowall $t/w1.csv > $t/a; nowall $t/w2.csv > $t/b
if cmp -s $t/a $t/b; then same=identical; else same=DIFFERENT; fi
awk -v same=$same 'NR==1{a=$2} NR==2{b=$2} END{printf "sweep of 4 model-1 points: 1 worker %.2f s, 2 workers %.2f s, speed-up %.2f; rows %s\n", a, b, a/b, same}' $t/times
rm -rf $t
