#!/bin/sh
# make test's share of the API fuzzer (tests/fuzz_api.lua; make fuzz-api
# runs it for many seeds under ASan/UBSan): three fixed seeds of a few
# short programs each with the plain program, a few seconds; and the
# oracle itself, on kept programs that break it.
cd "$(dirname "$0")/.." || exit 1
AS=${AS:-./activeshell}
root=$(pwd)
case $AS in /*) ;; *) AS=$root/$AS ;; esac
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
for seed in 1 2 3; do
    mkdir -p "$tmp/t$seed"
    # from a folder of its own: nothing it writes can land in the tree
    (cd "$tmp/t$seed" && TMPDIR="$tmp/t$seed" timeout -k 5 120 "$AS" "$root/tests/fuzz_api.lua" seed=$seed n=4) >"$tmp/out" 2>&1
    rc=$?
    line=$(grep '^fuzz_api: seed=' "$tmp/out")
    good=1
    [ "$rc" -eq 0 ] && ! grep -Eq 'FAIL|Sanitizer|runtime error' "$tmp/out" && good=0
    ok $good "fuzz_api seed=$seed: 4 programs, no failure ($line)"
    [ "$good" -ne 0 ] && grep -E 'FAIL' "$tmp/out" | head -5 | sed 's/^/#   /'
    # the draws reach the binding: calls that returned and calls that raised
    r=$(echo "$line" | sed -n 's/.* ok=\([0-9]*\) raised=\([0-9]*\).*/\1 \2/p')
    set -- $r
    ok $([ "${1:-0}" -gt 50 ] && [ "${2:-0}" -gt 50 ]; echo $?) "fuzz_api seed=$seed: calls returned (${1:-0}) and raised (${2:-0})"
done
# the same seed draws the same programs (a failure is replayed by its seed)
"$AS" tests/fuzz_api.lua seed=7 start=3 n=1 print=1 >"$tmp/a" 2>&1
"$AS" tests/fuzz_api.lua seed=7 start=3 n=1 print=1 >"$tmp/b" 2>&1
ok $(cmp -s "$tmp/a" "$tmp/b" && [ -s "$tmp/a" ]; echo $?) "a seed and a program number draw the same program twice"
# the oracle: a kept program whose call raises two lines, or a library error of its own, fails it
printf '%s\n' 'C(1, 1, function() error("one\ntwo", 0) end)' >"$tmp/p1.lua"
TMPDIR="$tmp" "$AS" tests/fuzz_api.lua replay="$tmp/p1.lua" >"$tmp/out" 2>&1
ok $([ $? -ne 0 ] && grep -q 'an error of more than one line' "$tmp/out"; echo $?) "the oracle fails an error of two lines"
printf '%s\n' 'C(1, 1, function() error("bad argument #-2 to '"'"'on'"'"' (table expected, got number)") end)' >"$tmp/p2.lua"
TMPDIR="$tmp" "$AS" tests/fuzz_api.lua replay="$tmp/p2.lua" >"$tmp/out" 2>&1
ok $([ $? -ne 0 ] && grep -q 'naming a stack slot' "$tmp/out"; echo $?) "the oracle fails an error that names a stack slot"
printf '%s\n' 'C(1, 1, function() error("/x/lua/activeshell/util.lua:12: attempt to index a nil value", 0) end)' >"$tmp/p3.lua"
TMPDIR="$tmp" "$AS" tests/fuzz_api.lua replay="$tmp/p3.lua" >"$tmp/out" 2>&1
ok $([ $? -ne 0 ] && grep -q 'the library failed with a Lua error of its own' "$tmp/out"; echo $?) "the oracle fails the library's own Lua error"
printf '%s\n' 'C(1, 1, function() return SH(shell.globe{ntheta = 4, nphi = 4}):step(2) end)' >"$tmp/p4.lua"
TMPDIR="$tmp" "$AS" tests/fuzz_api.lua replay="$tmp/p4.lua" >"$tmp/out" 2>&1
ok $? "a kept program that breaks nothing passes"
echo "1..$n"
