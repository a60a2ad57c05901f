#!/bin/sh
# Prints the widest x86-64 level this processor supports (AVX-512, AVX2, or
# the baseline), for the fast kernels that vectorise over rings.
f=/proc/cpuinfo
has() { grep -qw "$1" "$f" 2>/dev/null; }
if has avx512f && has avx512vl && has avx512bw && has avx512dq && has avx512cd; then echo -march=x86-64-v4
elif has avx2 && has fma && has bmi2; then echo -march=x86-64-v3
elif has sse4_2; then echo -march=x86-64-v2
else echo; fi
