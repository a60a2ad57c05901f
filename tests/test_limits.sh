#!/bin/sh
# Limits (issue 12, class 2): --max-memory counts the shells' own C memory,
# a cap too small to start says so naming the cap, discarded clones are
# collected without collectgarbage(), and any number of script arguments
# works.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
for cap in 1e-9 0.0001 0.01; do
    $AS --max-memory=$cap -e 'print(1)' >"$tmp/out" 2>"$tmp/err"; rc=$?
    [ $rc -ne 0 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q -- "--max-memory $cap MB is too small to start" "$tmp/err"
    ok $? "--max-memory=$cap: one line naming the cap, exit $rc: $(cat "$tmp/err")"
done
# a cap 0.1 MB above what the Lua state holds once the library is loaded
# (measured, garbage and all: about 0.4 MB) holds the state but not a
# 394-vertex shell as well (its arrays and workspace, about 0.26 MB). (A
# fixed 0.4 MB left the library a few kB: any function added to it made
# the program fail to start instead.)
base=$($AS -e 'print((ACTIVESHELL_MEMORY()))')
# (in tenths of a MB, rounded up: the core's message prints the cap as %.1f)
cap=$(awk -v b="$base" 'BEGIN { c = (b + 0.1 * 1048576) / 1048576; t = int(c * 10); if (t < c * 10) t++; printf "%.1f", t / 10 }')
$AS --max-memory=$cap -e 's = shell.globe{}' 2>"$tmp/err"; rc=$?
[ $rc -ne 0 ] && grep -q "memory cap of $cap MB" "$tmp/err"
ok $? "a shell's arrays count against the cap ($cap MB, the library's $base bytes and 0.1 MB): $(head -1 "$tmp/err")"
out=$($AS -e 'local a = ACTIVESHELL_MEMORY(); local s = shell.globe{}; print(ACTIVESHELL_MEMORY() - a)')
[ "$out" -gt 200000 ]; ok $? "ACTIVESHELL_MEMORY counts a new shell's arrays (about 0.26 MB: $out bytes)"
$AS --max-memory=5 -e 'local s = shell.globe{}; for i = 1, 500 do local c = s:clone(); c:step(1) end; print("done")' >"$tmp/out" 2>"$tmp/err"
[ "$(cat "$tmp/out")" = done ]; ok $? "500 discarded clones under a 5 MB cap: collected without collectgarbage() $(cat "$tmp/err")"
# the cap reached inside a run (a watch's crossing tables): one line naming
# the cap and the watch, and the shell still steps once memory is back
cat > "$tmp/capwatch.lua" <<'LUA'
local s = shell.globe { ntheta = 300, nphi = 600 }
s:watch { threshold = 0.01, fn = function() end }
if arg[1] == "top" then s:step(1) end
local ok, err = pcall(s.step, s, 1)
assert(not ok and tostring(err):find("in watch 'rule': not enough memory", 1, true), tostring(err))
assert(pcall(s.step, s, 1) and s.steps >= 1, "the shell steps again")
print("stepped")
LUA
$AS --max-memory=105 "$tmp/capwatch.lua" >"$tmp/out" 2>"$tmp/err"; rc=$?
[ $rc -eq 0 ] && [ "$(cat "$tmp/out")" = stepped ]
ok $? "the cap reached in a watch: an error naming the watch, and the shell steps again $(head -1 "$tmp/err")"
$AS --max-memory=105 "$tmp/capwatch.lua" top >"$tmp/out" 2>"$tmp/err"; rc=$?
[ $rc -eq 1 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q "memory cap of 105 MB .* is reached: .*in watch 'rule': not enough memory" "$tmp/err"
ok $? "... and uncaught, one line naming the cap and the watch, exit $rc: $(head -1 "$tmp/err")"
# a clone, a load and a stability's result with the memory a few bytes short
# (tests/cap_push.lua): the cap counts a shell's arrays, so leaked ones
# left the memory full (the API fuzzer's finding; sanitize.sh runs it under
# LeakSanitizer, which sees the stability's sort order too)
$AS --max-memory=4 tests/cap_push.lua clone load >"$tmp/out" 2>"$tmp/err"; rc=$?
[ $rc -eq 0 ] && [ "$(grep -c 'bytes not given back' "$tmp/out")" -eq 2 ]
ok $? "a clone and a load that meet the cap give their arrays back, exit $rc: $(tr '\n' ' ' <"$tmp/out") $(head -1 "$tmp/err")"
# a script's own error that mentions memory is not the cap
$AS --max-memory=200 -e 'error("not enough memory, says the user")' >"$tmp/out" 2>"$tmp/err"; rc=$?
[ $rc -eq 1 ] && grep -q "says the user" "$tmp/err" && ! grep -q "memory cap" "$tmp/err"
ok $? "an error that only mentions memory is reported as itself: $(head -1 "$tmp/err")"
printf 'print(select("#", ...), #arg)\n' > "$tmp/args.lua"
for count in 20 85 300 5000; do
    out=$($AS "$tmp/args.lua" $(seq 1 $count) 2>&1)
    [ "$out" = "$count	$count" ]; ok $? "$count script arguments reach the script ($out)"
done
echo "1..$n"
