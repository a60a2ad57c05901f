#!/bin/sh
# The symmetric path against the whole network (full tier only): the quick
# acceptance of scripts/symmetry_check.lua (one pressure per model: models
# 1-3, model 3 where its rule chatters, and passive) must give every row's
# A and D/2R to 1e-6 relative, with the same status; the speed is not
# asserted (timings are noisy); every batch of a watch on the wedge is made
# of whole orbits. Bad arguments give one line and exit 1.
n=0; AS=./activeshell
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
out=$($AS -q scripts/symmetry_check.lua quick=true bench_steps=0 2>&1); rc=$?
echo "$out" | sed 's/^/# /'
[ $rc -eq 0 ]; ok $? "symmetry_check quick=true exits 0 (rc $rc)"
for m in model1 model2 model3 passive; do
    row=$(echo "$out" | grep "^$m ")
    echo "$row" | grep -q ' agree$'; ok $? "$m: A and D/2R agree to 1e-6 ($(echo "$row" | awk '{print "dA/A " $7 ", dAR/AR " $10}'))"
done
echo "$out" | grep -q '^4 of 4 rows agree$'; ok $? "4 of 4 rows agree"
echo "$out" | grep -q 'model3 .* stationary stationary'; ok $? "model 3 at p = 0.05 stops on window means on both paths"
for m in model1 model3; do
    b=$(echo "$out" | grep "^watch batches ($m" | sed 's/.*axial //')
    echo "$b" | awk '{exit !($1 > 0 && $1 == $6)}'; ok $? "$m: every batch of a watch on the wedge is whole orbits ($b)"
done
bad=$($AS -q scripts/symmetry_check.lua rtol=-1 2>&1); rc=$?
[ $rc -ne 0 ] && [ "$(echo "$bad" | wc -l)" -eq 1 ]; ok $? "rtol=-1 refused in one line: $bad"
bad=$($AS -q scripts/figures/point.lua symmetry=axial perturb=1e-4 2>&1); rc=$?
[ $rc -ne 0 ] && echo "$bad" | grep -q 'not with perturb'; ok $? "point.lua symmetry=axial perturb= refused: $(echo "$bad" | head -1)"
bad=$($AS -q scripts/figures/point.lua symmetry=wedge 2>&1); rc=$?
[ $rc -ne 0 ]; ok $? "point.lua symmetry=wedge refused: $(echo "$bad" | head -1)"
echo "1..$n"
