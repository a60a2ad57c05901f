#!/bin/sh
# The kernel levels of the one portable build (src/core/kernels.c) from the
# command line: AS_KERNELS forces one, each gives the same final state as
# the others, and a bad value is refused with a message naming it.
n=0; AS=./activeshell
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
hash_of() { AS_KERNELS=$1 $AS scripts/model1.lua p=0.06 dt=1e-2 tmax=300 2>&1 | tr ' ' '\n' | sed -n 's/^hash=//p'; }
h0=$(hash_of baseline)
[ -n "$h0" ]; ok $? "AS_KERNELS=baseline runs model 1 (hash $h0)"
for k in avx2 avx512; do
    out=$(AS_KERNELS=$k $AS -e 'require("activeshell").globe()' 2>&1)
    if echo "$out" | grep -q "does not run those kernels"; then
        ok 0 "$k: not run by this processor (skipped)"
        continue
    fi
    h=$(hash_of $k)
    [ -n "$h" ] && [ "$h" = "$h0" ]; ok $? "AS_KERNELS=$k: the same final-state hash as baseline ($h)"
done
h=$(hash_of "")
[ "$h" = "$h0" ]; ok $? "the default (widest) kernels: the same hash ($h)"
out=$(AS_KERNELS=sse9 $AS scripts/model1.lua p=0.06 dt=1e-2 tmax=1 2>&1); rc=$?
[ $rc -ne 0 ] && echo "$out" | grep -q "AS_KERNELS=sse9: unknown kernel level"; ok $? "AS_KERNELS=sse9 refused, nonzero exit: $(echo "$out" | head -1)"
echo "1..$n"
