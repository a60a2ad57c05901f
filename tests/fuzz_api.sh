#!/bin/sh
# The API fuzzer's harness (make fuzz-api): tests/fuzz_api.lua for SEEDS
# seeds from FIRST, N programs each, under AS (./activeshell-san by
# default, built by make fuzz-api), each seed's process under `timeout`.
# Every third seed runs under a memory cap (-m 32, cap=1: calls with the
# memory filled to a few chunks short of it). A seed fails when its process dies by a signal, a sanitizer reports, it
# runs past its time, or the fuzzer's oracle fails; the harness then prints
# the seed, what it said and the program that was running (the fuzzer
# writes each program to keep= before it runs it), kept in FUZZ_OUT (a
# folder; a mktemp one by default) as seed-N.lua, to replay with
#   AS tests/fuzz_api.lua replay=seed-N.lua
#   sh tests/fuzz_api.sh SEEDS [N] [FIRST]
cd "$(dirname "$0")/.." || exit 1
seeds=${1:-20}; n=${2:-20}; first=${3:-$(( $(date +%s) % 100000 ))}
AS=${AS:-./activeshell-san}
root=$(pwd)
case $AS in /*) ;; *) AS=$root/$AS ;; esac
ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1}
UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export ASAN_OPTIONS UBSAN_OPTIONS
limit=$((60 + 20 * n))
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
out=${FUZZ_OUT:-$(mktemp -d)}
mkdir -p "$out" || exit 1
echo "fuzz-api: $seeds seeds from $first, $n programs each, $AS (failing programs go to $out)"
pass=0; fail=0; programs=0; calls=0; ok=0; raised=0
s=$first
while [ "$s" -lt $((first + seeds)) ]; do
    mkdir -p "$tmp/t"
    # every third seed under a memory cap, its calls run with the memory filled close to it (cap=1)
    cap=; capa=
    [ $((s % 3)) -eq 0 ] && cap="-m 32" && capa=cap=1
    # run from a folder of its own: nothing it writes can land in the tree
    (cd "$tmp/t" && TMPDIR="$tmp/t" timeout -k 5 "$limit" "$AS" $cap "$root/tests/fuzz_api.lua" seed="$s" n="$n" \
        keep="$tmp/prog.lua" $capa) >"$tmp/log" 2>&1
    rc=$?
    rm -rf "$tmp/t"
    line=$(grep '^fuzz_api: seed=' "$tmp/log" | tail -1)
    if [ "$rc" -ne 0 ] || [ -z "$line" ] || grep -Eq 'Sanitizer|runtime error' "$tmp/log"; then
        fail=$((fail + 1))
        why="exit $rc"; [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ] && why="timed out after $limit s"
        [ "$rc" -gt 128 ] && [ "$rc" -ne 137 ] && why="killed by signal $((rc - 128))"
        cp "$tmp/prog.lua" "$out/seed-$s.lua" 2>/dev/null
        echo "not ok - seed $s ($why); program: $out/seed-$s.lua (replay: $AS $cap tests/fuzz_api.lua replay=$out/seed-$s.lua $capa; or seed=$s start=PROGRAM n=1)"
        grep -E 'FAIL|ERROR|runtime error|SUMMARY|^    #[0-9]' "$tmp/log" | head -30 | sed 's/^/    /'
        tail -3 "$tmp/log" | cut -c1-400 | sed 's/^/    /'
    else
        pass=$((pass + 1))
    fi
    if [ -n "$line" ]; then
        for k in programs calls ok raised; do
            v=$(echo "$line" | sed -n "s/.* $k=\([0-9]*\).*/\1/p")
            eval "$k=\$((\$$k + ${v:-0}))"
        done
    fi
    s=$((s + 1))
done
echo "fuzz-api: $pass seeds passed, $fail failed; $programs programs, $calls calls ($ok returned, $raised raised)"
[ -z "$FUZZ_OUT" ] && rmdir "$out" 2>/dev/null # a folder of ours with no failing program in it
[ "$fail" -eq 0 ]
