#!/bin/sh
# Runs every test program; each prints TAP ("ok N - ..." / "not ok N - ...").
# Ends with one line "N passed, N failed"; exits non-zero on any failure.
cd "$(dirname "$0")/.." || exit 1
# Every test runs with TMPDIR a fresh folder of the run's own, and must
# leave it empty: what one leaves there (a folder not removed, a kept
# gnuplot script) fails that test, named, and is then removed. The
# program honours TMPDIR everywhere (os.tmpname, its scratch files and
# folders), so nothing reaches /tmp by another way.
scratch=$(mktemp -d -t as-tests.XXXXXX) || exit 1
trap 'rm -rf "$scratch"' EXIT
log=$scratch/log; mkdir "$scratch/tmp"
export TMPDIR=$scratch/tmp
pass=0; fail=0; skip=0
run() {
    name=$1; shift
    printf '# %s\n' "$name"
    "$@" >"$log" 2>&1
    rc=$?
    left=$(ls -A "$TMPDIR")
    if [ -n "$left" ]; then
        echo "not ok - $name left in TMPDIR: $(echo $left | cut -c1-300)" >> "$log"
        find "$TMPDIR" -mindepth 1 -maxdepth 1 -exec rm -rf {} +
    fi
    grep -E '^(not )?ok ' "$log" | grep '^not ok' | sed 's/^/  /'
    # a skipped test (ok N ... # SKIP reason) is counted apart, not as passed
    k=$(grep '^ok ' "$log" | grep -ci '# skip'); p=$(( $(grep -c '^ok ' "$log") - k )); f=$(grep -c '^not ok ' "$log")
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
        echo "  not ok - $name exited with status $rc"; tail -5 "$log" | sed 's/^/    /'; f=1
    fi
    printf '  %s: %d passed, %d failed%s\n' "$name" "$p" "$f" "$([ "$k" -gt 0 ] && echo ", $k skipped")"
    pass=$((pass + p)); fail=$((fail + f)); skip=$((skip + k))
}
# --fast (make check): the unit tests only; the integration runs are the rest
FAST="tests/test_api.lua tests/test_hostile.lua tests/test_checkpoint.lua tests/test_continuation.lua tests/test_help.lua"
for t in build/test_*; do case $t in *.d) continue ;; esac; [ -x "$t" ] && run "$t (C)" "$t"; done
if [ "$1" = --fast ]; then
    for t in $FAST; do run "$t" ./activeshell "$t"; done
else
    for t in tests/test_*.lua; do run "$t" ./activeshell "$t"; done
    for t in tests/test_*.sh; do run "$t" sh "$t"; done
fi
echo "$pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ]
