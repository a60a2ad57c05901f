#!/bin/sh
# `make check-sanitize`: the C tests, the Lua tests (the API test among
# them) and a short model-1 run, built with AddressSanitizer and UndefinedBehavior-
# Sanitizer (build-san/, ./activeshell-san). A report of either aborts its
# program, LeakSanitizer fails it at exit; one failure fails the check.
cd "$(dirname "$0")/.." || exit 1
ASAN_OPTIONS=detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1:check_initialization_order=1
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export ASAN_OPTIONS UBSAN_OPTIONS
pass=0; fail=0; log=$(mktemp); tmp=$(mktemp -d)
trap 'rm -rf "$log" "$tmp"' EXIT
# (UBSan's report is "file:line:col: runtime error: ..."; a test's own
# words, "a runtime error, exit 1", are not one)
check() {
    name=$1; shift
    "$@" >"$log" 2>&1
    rc=$?
    if [ "$rc" -ne 0 ] || grep -q '^not ok' "$log" || grep -Eq 'Sanitizer|: runtime error: ' "$log"; then
        echo "not ok - $name (exit $rc)"; grep -E '^not ok|ERROR|: runtime error: |SUMMARY' "$log" | head -20
        tail -5 "$log"; fail=$((fail + 1))
    else
        echo "ok - $name"; pass=$((pass + 1))
    fi
}
for t in build-san/test_*; do [ -x "$t" ] && check "$t" "$t"; done
for t in tests/test_*.lua; do check "$t" ./activeshell-san "$t"; done
# the hostile outputs, paths and signals of tests/test_outputs.sh (issue 12)
check "outputs, quoting and sweep signals (hostile cases)" env AS=./activeshell-san sh tests/test_outputs.sh
check "Lua's standard functions' errors (one line, its status)" env AS=./activeshell-san sh tests/test_std_errors.sh
check "the C writers and reader (hostile targets)" env AS=./activeshell-san sh tests/test_outputs_core.sh
check "triggers built at the memory cap (no leak)" ./activeshell-san -m 20 tests/cap_triggers.lua
check "a clone, a load and a stability at the memory cap (no leak)" ./activeshell-san -m 4 tests/cap_push.lua
# a shell made by a finalizer that the program's end runs: refused (it was never freed)
printf 'H = shell.globe{ntheta = 4, nphi = 6}\nA = setmetatable({}, {__gc = function() local s = shell.globe{ntheta = 4, nphi = 6} end})\nB = setmetatable({}, {__gc = function() local c = H:clone() end})\n' > "$tmp/fin.lua"
check "a shell made in a finalizer at the program's end (no leak)" ./activeshell-san "$tmp/fin.lua"
{ cat "$tmp/fin.lua"; echo 'os.exit(0, true)'; } > "$tmp/fin_exit.lua"
check "a shell made in a finalizer that os.exit(0, true) runs (no leak)" ./activeshell-san "$tmp/fin_exit.lua"
# the API fuzzer's random programs (tests/fuzz_api.lua), seeds 1 to 4 (make fuzz-api runs many)
check "API fuzzer, seeds 1-4" env AS=./activeshell-san FUZZ_OUT="$tmp/fuzz" sh tests/fuzz_api.sh 4 10 1
check "model 1, short run" ./activeshell-san scripts/model1.lua p=0.05 dt=1e-2 t_on=2 tmax=4 out="$tmp/m1.csv"
echo "sanitize: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
