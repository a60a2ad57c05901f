#!/bin/sh
# The kernel levels of the one portable build (src/core/kernels.c) from the
# command line: AS_KERNELS forces one, each gives the same final state as
# the others, and a bad value is refused with a message naming it.
n=0; AS=./activeshell
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
hash_of() { AS_KERNELS=$1 $AS scripts/model1.lua p=0.06 dt=1e-2 t_on=100 tmax=300 2>&1 | tr ' ' '\n' | sed -n 's/^hash=//p'; }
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
# a checkpoint carries no kernel level: one saved at baseline and resumed at
# the widest (another machine, say) goes on to the uninterrupted run's bits
t=$(mktemp -d); trap 'rm -rf "$t"' EXIT # (whichever $t is then: a failure midway leaves none)
AS_KERNELS=baseline $AS scripts/model1.lua p=0.06 dt=1e-2 t_on=100 tmax=200 checkpoint="$t/ck" >/dev/null 2>&1
h=$($AS scripts/model1.lua p=0.06 dt=1e-2 t_on=100 tmax=300 checkpoint="$t/ck" resume="$t/ck" 2>&1 | tr ' ' '\n' | sed -n 's/^hash=//p')
[ -n "$h" ] && [ "$h" = "$h0" ]; ok $? "saved at baseline at t = 200, resumed at the widest level: the uninterrupted hash ($h)"
rm -rf "$t"
out=$(AS_KERNELS=sse9 $AS scripts/model1.lua p=0.06 dt=1e-2 tmax=600 2>&1); rc=$?
[ $rc -ne 0 ] && echo "$out" | grep -q "AS_KERNELS=sse9: unknown kernel level"; ok $? "AS_KERNELS=sse9 refused, nonzero exit: $(echo "$out" | head -1)"
# no FMA anywhere in the program: a contracted a*b + c rounds once, so
# the AVX2 and AVX-512 code would no longer give baseline's bits (clang
# contracts by default; the Makefile says -ffp-contract=off)
fma_count() { objdump -d "$@" 2>/dev/null | grep -c 'vfmadd\|vfmsub\|vfnmadd\|vfnmsub'; }
if command -v objdump >/dev/null 2>&1; then
    c=$(fma_count $AS)
    [ "$c" = 0 ]; ok $? "no FMA instruction in $AS (found $c)"
    if command -v clang >/dev/null 2>&1; then
        t=$(mktemp -d)
        objs="$t/forces-v3.o $t/curvature-v3.o $t/sweep-v3.o $t/forces-v4.o $t/curvature-v4.o $t/sweep-v4.o"
        make -s CC=clang BUILD="$t" $objs >/dev/null 2>&1
        c=$(fma_count $objs)
        [ -f "$t/sweep-v4.o" ] && [ "$c" = 0 ]; ok $? "no FMA instruction in the AVX2 and AVX-512 kernels built by clang with the Makefile's flags (found $c)"
        rm -rf "$t"
    else
        n=$((n + 1)); echo "ok $n - the kernels built by clang # SKIP clang is not installed"
    fi
else
    n=$((n + 1)); echo "ok $n - no FMA in the program # SKIP objdump is not installed"
fi
# the kernels at each level with clang too (make fuzz builds the core with
# it; the vector shuffles are spelled differently there, src/core/simd.h)
if command -v clang >/dev/null 2>&1; then
    for l in 1 3 4; do
        m=""; [ $l -gt 1 ] && m="-march=x86-64-v$l -DAS_DISPATCH"
        err=$(clang -std=c11 -D_GNU_SOURCE -Iinclude -Isrc/core -fsyntax-only -Wno-unknown-pragmas $m -DAS_LEVEL=$l \
            src/core/forces.c src/core/curvature.c src/core/sweep.c 2>&1)
        [ -z "$err" ]; ok $? "the level-$l kernels compile with clang${err:+: $(echo "$err" | head -1)}"
    done
    # every source, as make CC=clang builds it (clang 14 knows no
    # __builtin_cpu_supports("x86-64-v4"), and GCC's ivdep is no pragma of its)
    flags="-std=c11 -ffp-contract=off -D_GNU_SOURCE -DAS_DISPATCH -Wall -Wextra -Wshadow -Wno-unused-parameter -Werror -fopenmp"
    err=$(clang $flags -Iinclude -Isrc/core -Isrc/lua -Isrc/app $(pkg-config --cflags lua5.4 libedit 2>/dev/null) -fsyntax-only \
        src/*/*.c 2>&1)
    [ -z "$err" ]; ok $? "every source compiles with clang, no warning (make CC=clang)${err:+: $(echo "$err" | head -1)}"
else
    n=$((n + 1)); echo "ok $n - the kernels with clang # SKIP clang is not installed"
fi
echo "1..$n"
