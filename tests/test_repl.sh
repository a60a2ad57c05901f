#!/bin/sh
# The REPL in a real pseudo-terminal (tmux): echo of expressions,
# multi-line input, errors return to the prompt, Ctrl-C stops a run at a
# step boundary with the state intact, Ctrl-C clears the line at the
# prompt and stops a runaway loop, Ctrl-C at >> drops the whole chunk, Tab
# completes Lua names, tables print as listings, the history goes to its
# own file under a temporary HOME (never the user's), SIGTERM at the prompt
# exits 143, Ctrl-D quits; and the REPL with a pipe or /dev/null as input
# runs its lines and exits at end of input.
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
[ -x ./activeshell ] || { echo "not ok 1 - ./activeshell is not built"; exit 1; }
# a temporary HOME: no test writes the user's history
home=$(mktemp -d /tmp/as-home.XXXXXX)
export HOME="$home"
unset ACTIVESHELL_HISTORY

# --- standard input not a terminal: lines run, end of input ends it
r=$(printf 'x = 6 * 7\nx\nfor i = 1, 2 do\nprint("l" .. i)\nend\n' | timeout 10 ./activeshell -i 2>&1); rc=$?
[ $rc = 0 ] && [ "$(printf '%s\n' "$r" | tr '\n' ' ')" = "42 l1 l2 " ]; ok $? "piped input: the lines run, echo, and the REPL exits 0 at end of input (rc=$rc)"
# a local ends with its chunk, each line here: said once, on stderr (a
# `local s = ...` then `s:step()` found s nil, unsaid); the lines run on, exit 0
printf 'local x = 5\nx\nlocal y = 1\ny = 2\ny\n' | timeout 10 ./activeshell -i > $home/o 2> $home/e; rc=$?
[ $rc = 0 ] && [ "$(tr '\n' ' ' < $home/o)" = "nil 2 " ] && [ "$(wc -l < $home/e)" = 1 ] &&
    grep -q '^activeshell: note: a local lasts for its own chunk only, .*without `local` to keep x' $home/e
ok $? "piped input: a local is said once to last for its chunk only (rc=$rc): $(cat $home/e)"
# a view echoes its values as a table does, the first 60 and the rest
# counted (it echoed view(K, 812) alone)
r=$(printf 's = shell.globe{}\ns.K[3] = 2\ns.K\n' | timeout 10 ./activeshell -i 2>&1); rc=$?
[ $rc = 0 ] && [ "$(echo "$r" | head -2 | tr -d '\n')" = "view(K, 812) {  1.0, 1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0," ] &&
    echo "$r" | grep -qx '  ... (752 more)'
ok $? "piped input: s.K echoes its values, the first 60 and the rest counted (rc=$rc): $(echo "$r" | head -2 | tr -d '\n')"
# a view of positions echoes its first vertices' coordinates (each was
# {...3}), in 6 digits, the rest counted
r=$(printf 's = shell.globe{}\ns.x\n' | timeout 10 ./activeshell -i 2>&1); rc=$?
[ $rc = 0 ] && [ "$(echo "$r" | head -2 | tr -d '\n')" = "view(x, 394) {  {0, 0, -9}, {1.87121, 0, -8.80333}, {1.82429, 0.416382, -8.80333}," ] &&
    echo "$r" | grep -qx '  ... (382 more)' && ! echo "$r" | grep -q '{\.\.\.3}'
ok $? "piped input: s.x echoes its first vertices' coordinates, the rest counted (rc=$rc): $(echo "$r" | head -2 | tr -d '\n')"
# help: the screen alone; help(f) a function's signature and meaning; a
# script's own help (given with -i) is kept
r=$(printf 'help\ns = shell.globe{}\nhelp(s.run)\nhelp("output.result")\nhelp("s:rnu")\nprint("after")\n' | timeout 10 ./activeshell -i 2>&1); rc=$?
[ $rc = 1 ] && echo "$r" | head -1 | grep -q '^activeshell, active elastic shells' && echo "$r" | grep -q '^  s = shell.globe{} ' &&
    echo "$r" | grep -q '^Reference: docs/lua-api.md' && echo "$r" | grep -q '^s:run{tmax=, duration=' &&
    echo "$r" | grep -q '^shell.output.result(fields) | shell.output.result(s \[, o\])' &&
    echo "$r" | grep -qx "help: no entry for 's:rnu' (did you mean 's:run'?) (help(shell) lists the modules, help(s) a shell's methods)" &&
    echo "$r" | grep -qx after
ok $? "piped input: help shows the screen, help(s.run) and help(\"output.result\") their entries, a wrong name one line with the nearest (rc=$rc)"
printf 'function help() print("mine") end\n' > $home/own.lua
r=$(printf 'help()\n' | timeout 10 ./activeshell -i $home/own.lua 2>&1)
[ "$r" = mine ]; ok $? "a script's own help, given with -i, is kept: $r"
timeout 10 ./activeshell -i < /dev/null > /dev/null 2>&1; rc=$?
[ $rc = 0 ]; ok $? "stdin /dev/null: exits at once (rc=$rc; 124 is a hang)"
start=$(date +%s)
sleep 5 | ./activeshell -i > /dev/null 2>&1 & pid=$!
sleep 1
cpu=$(ps -o time= -p $pid | tr -d ' :'); kill -TERM $pid; wait $pid; rc=$?
[ "$cpu" -eq 0 ] 2>/dev/null && [ $rc = 143 ]; ok $? "waiting on a pipe takes no CPU (ps time $cpu) and SIGTERM exits 143 (rc=$rc)"
printf 'error("deliberate")\nprint("after")\n' | ./activeshell -i > $home/o 2> $home/e
grep -q deliberate $home/e && grep -qx after $home/o && [ ! -e $home/.activeshell_history ]
ok $? "piped input: an error returns to the loop; no history written"
# a NUL byte cut the rest of its line silently; a chunk cut by the end of
# input was dropped silently; two keys that render alike lost a value
printf 'print(1)\0print(2)\nprint(3)\n' | ./activeshell -i > $home/o 2> $home/e
[ "$(cat $home/o)" = 3 ] && grep -q "a chunk with a NUL byte is not run" $home/e; ok $? "piped input: a line with a NUL byte is said and not run"
printf 'if true then\nprint("in")\0x\nend\nprint("next")\n' | ./activeshell -i > $home/o 2> $home/e
[ "$(cat $home/o)" = next ]; ok $? "piped input: a NUL byte inside a chunk drops the whole chunk, not one line of it ($(cat $home/o | tr '\n' ' '))"
printf 'if false then\nprint(1)\0junk\nprint("NOT RUN")\nend\nprint("after")\n' | ./activeshell -i > $home/o 2> $home/e
[ "$(cat $home/o)" = after ]; ok $? "... read to its end, so that none of its lines runs as code of its own ($(cat $home/o | tr '\n' ' '))"
printf 'print(1)\nfor i = 1, 2 do\nprint(i)\n' | ./activeshell -i > $home/o 2> $home/e
[ "$(cat $home/o)" = 1 ] && grep -q "'end' expected" $home/e; ok $? "piped input ending inside a chunk: its syntax error is said: $(cat $home/e)"
# input that is not a terminal: a chunk that failed, or input that cannot
# be read, ends with exit 1 (it was 0, whatever failed), the rest still run
printf 'error("x")\nprint("after")\n' | ./activeshell -i > $home/o 2> $home/e; rc=$?
[ $rc = 1 ] && grep -qx after $home/o; ok $? "piped input: a runtime error makes the exit status 1, the lines after it run (rc=$rc)"
for chunk in 'x = = 1' 'for i = 1, 2 do' 'print(1)\0'; do
    printf "$chunk\n" | ./activeshell -i > $home/o 2> $home/e; rc=$?
    [ $rc = 1 ] && [ "$(wc -l < $home/e)" = 1 ]; ok $? "piped input: a syntax error, the end inside a chunk, a NUL: exit 1 in one line (rc=$rc): $(cat $home/e)"
done
# an echo that fails (a __tostring that raises) lost the chunk's answer:
# exit 1 too (it was 0)
printf 'setmetatable({}, {__tostring = function() error("no") end})\nprint("after")\n' | ./activeshell -i > $home/o 2> $home/e; rc=$?
[ $rc = 1 ] && grep -qx after $home/o && [ "$(wc -l < $home/e)" = 1 ] && grep -q "error printing results: .*no" $home/e
ok $? "piped input: an echo whose __tostring raises is said in one line, exit 1, the lines after it run (rc=$rc): $(cat $home/e)"
./activeshell -i <&- > $home/o 2> $home/e; rc=$?
[ $rc = 1 ] && grep -qx "activeshell: cannot read standard input: Bad file descriptor" $home/e; ok $? "a closed stdin is said, exit 1 (it read as an empty input, exit 0; rc=$rc): $(cat $home/e)"
./activeshell -i < / > $home/o 2> $home/e; rc=$?
[ $rc = 1 ] && grep -q "cannot read standard input: Is a directory" $home/e; ok $? "a folder as stdin: said, exit 1 (rc=$rc)"
r=$(printf '{[{}] = 1, [{}] = 2}\n' | ./activeshell -i 2>&1)
echo "$r" | grep -q "= 1" && echo "$r" | grep -q "= 2"; ok $? "the echo keeps both values of keys that render alike: $r"

r=$(printf 's = shell.globe{}\ns:observe()\n{1, "two", {3}, k = true}\n' | ./activeshell -i 2>&1)
echo "$r" | grep -q "A = 1008.05" && echo "$r" | grep -qx '{1, "two", {...1}, k = true}' && ! echo "$r" | grep -q "table: 0x"
ok $? "tables print their keys and values, flat and shallow"
r=$(./activeshell -e 's = shell.globe{}
local function has(list, x) for _, v in ipairs(list) do if v == x then return true end end return false end
local c = ACTIVESHELL_COMPLETE
local methods = c("s:")
local only_calls = true
for _, m in ipairs(methods) do only_calls = only_calls and m:match("^s:[%w_]+%($") ~= nil end
print(c("s:ar")[1], #c("s:ar"), c("shell.prog")[1], has(c("s.press"), "s.pressure"), has(c("s."), "s.K"),
  has(c("wh"), "while"), has(c("shell.vtk.se"), "shell.vtk.series("), only_calls and #methods > 30, #c("nosuch.x"))')
[ "$r" = "s:area(	1	shell.progress	true	true	true	true	true	0" ]; ok $? "completions: s:ar -> s:area(, module fields, shell fields, keywords, methods only after ':' ($r)"
# Tab on a table of 100000 keys: each candidate was compared with every
# other (minutes for 200000, the REPL frozen and deaf to Ctrl-C)
r=$(timeout 20 ./activeshell -e 'big = {} for i = 1, 100000 do big["k" .. i] = i end big.k1x = print
local c = ACTIVESHELL_COMPLETE print(#c("big.k"), c("big.k1x")[1], #c("big.k1x"))'); rc=$?
[ $rc = 0 ] && [ "$r" = "100001	big.k1x(	1" ]; ok $? "completion of a table of 100000 keys: at once, each once (rc=$rc: $r)"
if ! command -v tmux >/dev/null; then echo "# SKIP tmux not installed: the terminal cases"; echo "1..$n"; rm -rf "$home"; exit 0; fi
sock=$(mktemp -u /tmp/as-repl.XXXXXX)
T="tmux -S $sock"
exec 2>/dev/null # tmux chatter; the TAP lines say what failed
out=$(mktemp)
# (the socket too: tmux kill-server leaves it)
trap '$T kill-server 2>/dev/null; rm -f "$sock" "$out" "$out.done" "$out.rc"; rm -rf "$home"' EXIT
$T new-session -d -x 160 -y 60 "HOME=$home ./activeshell -i; echo EXITED > $out.done; sleep 2"
type_line() { $T send-keys -l "$1"; $T send-keys Enter; sleep 0.3; }
screen() { $T capture-pane -p -S -200 > "$out"; }
wait_for() { # pattern, seconds
    i=0; while [ $i -lt $(($2 * 10)) ]; do screen; grep -q -- "$1" "$out" && return 0; sleep 0.1; i=$((i + 1)); done; return 1
}
wait_for "Ctrl-D quits" 5; ok $? "banner"
type_line 's = shell.globe{dt=1e-2}'
type_line 's.pressure = 0.1'
type_line '6 * 7'
wait_for "^42" 3; ok $? "an expression echoes its value"
type_line 'for i = 1, 3 do'
type_line '  print("line" .. i)'
type_line 'end'
wait_for "line3" 3; ok $? "multi-line input continues with >>"
type_line 'error("deliberate")'
wait_for "deliberate" 3; ok $? "an error is reported"
type_line 's:run{tmax = 1e9, steady = false}'
sleep 1.5
screen; grep -q "t=[0-9.e+]*/1e+09  [0-9]* steps/s  A=" "$out"; ok $? "a long s:run shows the progress line"
$T send-keys C-c
wait_for "interrupted[[:space:]]*t=.*after" 5; ok $? "Ctrl-C stops a run at a step boundary and says where it stands"
type_line 'print("t>0:", s.t > 0, "area:", s:area() > 1008)'
wait_for "t>0:.*true.*area:.*true" 3; ok $? "the state is intact after the interrupted run"
# a run inside a callback's (another shell's step) left the outer run
# marked as Lua code outside any run: Ctrl-C then raised in the callback
type_line 'b = shell.globe{ntheta = 4, nphi = 6}; id = s:on("after_step", function() b:step(1); local x = 0; for i = 1, 2e4 do x = x + i end end, {name = "inner"})'
type_line 's:run{tmax = 1e9, steady = false}'
sleep 1.5
$T send-keys C-c
i=0; while [ $i -lt 50 ]; do screen; [ "$(grep -c "interrupted[[:space:]]*t=.*after" "$out")" -ge 2 ] && break; grep -q "callback 'inner'" "$out" && break; sleep 0.1; i=$((i + 1)); done
[ "$(grep -c "interrupted[[:space:]]*t=.*after" "$out")" -ge 2 ] && ! grep -q "callback 'inner'" "$out"
ok $? "Ctrl-C during a run whose callback ran another shell's: it stops at a step boundary, no error in the callback"
type_line 's:remove(id)'
type_line 's:step(100)'
wait_for "after 100 steps" 3; ok $? "s:step prints where the shell stands"
$T send-keys -l 'this line is abandoned'; sleep 0.2; $T send-keys C-c; sleep 0.3
type_line 'print("after" .. "ctrl-c")'
wait_for "^afterctrl-c" 3; ok $? "Ctrl-C at the prompt clears the line"
type_line 'while true do end'
sleep 0.5
$T send-keys C-c
wait_for "interrupted!" 5; ok $? "Ctrl-C stops a runaway Lua loop"
type_line 'print("still" .. "alive")'
wait_for "^stillalive" 3; ok $? "the REPL survives"
# a loop inside a coroutine (the hook was set on the main thread only:
# Ctrl-C never stopped it)
type_line 'coroutine.wrap(function() while true do end end)()'
sleep 0.5
$T send-keys C-c
type_line 'print("co" .. "alive")'
wait_for "^coalive" 5; ok $? "Ctrl-C stops a runaway loop inside a coroutine, and the REPL answers"
type_line 'for i = 1, 2 do'
type_line '  print("dropped" .. "chunk")'
$T send-keys C-c; sleep 0.3
type_line 'print("fresh" .. "chunk")'
wait_for "^freshchunk" 3 && ! grep -q "^droppedchunk" "$out"; ok $? "Ctrl-C at >> drops the whole pending chunk"
$T send-keys -l 'print(s:ar'; $T send-keys Tab; sleep 0.3; $T send-keys -l '))'; $T send-keys Enter; sleep 0.3
wait_for "print(s:area())" 3 && grep -A1 "print(s:area())" "$out" | grep -q "^[0-9][0-9.]*$"; ok $? "Tab completes s:ar to s:area("
$T send-keys -l 'print(shell.prog'; $T send-keys Tab; sleep 0.3; $T send-keys -l '.ins'; $T send-keys Tab; sleep 0.3
$T send-keys -l ' == nil)'; $T send-keys Enter; sleep 0.3
wait_for "print(shell.progress.install( == nil)" 3; ok $? "Tab completes module fields: shell.prog -> shell.progress, .ins -> .install("
$T send-keys -l 'print(s.press'; $T send-keys Tab; sleep 0.3; $T send-keys -l ')'; $T send-keys Enter; sleep 0.3
wait_for "print(s.pressure)" 3; ok $? "Tab completes a shell's fields: s.press -> s.pressure"
type_line 's:observe()'
wait_for "A = [0-9.]*, AR = " 3 && ! grep -q "table: 0x" "$out"; ok $? "a table prints its keys and values"
$T send-keys C-d
i=0; while [ ! -s "$out.done" ] && [ $i -lt 30 ]; do sleep 0.1; i=$((i + 1)); done
[ -s "$out.done" ]; ok $? "Ctrl-D quits"
# (libedit's file encodes spaces as \040)
grep -q 'ctrl-c' "$home/.activeshell_history" && grep -q "s:observe()" "$home/.activeshell_history"
ok $? "history written to \$HOME/.activeshell_history"
# ACTIVESHELL_HISTORY names another file; SIGTERM at the prompt ends with 143
$T new-session -d -s two -x 160 -y 20 "ACTIVESHELL_HISTORY=$home/other.hist HOME=$home ./activeshell -i; echo \$? > $out.rc; sleep 2"
i=0; while [ $i -lt 50 ]; do $T capture-pane -t two -p > "$out"; grep -q "Ctrl-D quits" "$out" && break; sleep 0.1; i=$((i + 1)); done
$T send-keys -t two -l 'print("into" .. "other")'; $T send-keys -t two Enter; sleep 0.3
pid=$($T list-panes -t two -F '#{pane_pid}')
child=$(pgrep -P "$pid" activeshell | head -1)
kill -TERM "$child"
i=0; while [ ! -s "$out.rc" ] && [ $i -lt 50 ]; do sleep 0.1; i=$((i + 1)); done
[ "$(cat "$out.rc" 2>/dev/null)" = 143 ]; ok $? "SIGTERM at the prompt: exit 143 (got $(cat "$out.rc" 2>/dev/null))"
$T has-session -t two 2>/dev/null; ok $? "SIGTERM reached the REPL only, not its process group (the pane's shell lives on)"
grep -q 'into' "$home/other.hist" && ! grep -q 'into' "$home/.activeshell_history"; ok $? "ACTIVESHELL_HISTORY overrides the history file"
# SIGHUP at the prompt (the terminal closed) ends the session as SIGTERM
# does, the history written, exit 129 (it killed the REPL, the history lost)
rm -f "$out.rc"
$T new-session -d -s five -x 160 -y 20 "ACTIVESHELL_HISTORY=$home/hup.hist HOME=$home ./activeshell -i; echo \$? > $out.rc; sleep 2"
i=0; while [ $i -lt 100 ]; do $T capture-pane -t five -p > "$out"; grep -q "Ctrl-D quits" "$out" && break; sleep 0.1; i=$((i + 1)); done
$T send-keys -t five -l 'print("before" .. "hup")'; $T send-keys -t five Enter; sleep 0.3
pid=$($T list-panes -t five -F '#{pane_pid}'); child=$(pgrep -P "$pid" activeshell | head -1)
kill -HUP "$child"
i=0; while [ ! -s "$out.rc" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
[ "$(cat "$out.rc" 2>/dev/null)" = 129 ] && grep -q 'beforehup\|before' "$home/hup.hist"; ok $? "SIGHUP at the prompt: exit 129 (got $(cat "$out.rc" 2>/dev/null)), the history written"
$T kill-session -t five 2>/dev/null
# SIGTERM while Tab's completion runs an __index (a slow one): seen when
# the key returns, exit 143 (the REPL went on, the signal lost)
rm -f "$out.rc"
$T new-session -d -s four -x 160 -y 20 "ACTIVESHELL_HISTORY= HOME=$home ./activeshell -i; echo \$? > $out.rc; sleep 2"
i=0; while [ $i -lt 50 ]; do $T capture-pane -t four -p > "$out"; grep -q "Ctrl-D quits" "$out" && break; sleep 0.1; i=$((i + 1)); done
$T send-keys -t four -l 't = setmetatable({}, {__index = function() for i = 1, 30 do string.rep("x", 1e8) end end})'
$T send-keys -t four Enter; sleep 0.3
$T send-keys -t four -l 't.a.'; $T send-keys -t four Tab; sleep 0.3
pid=$($T list-panes -t four -F '#{pane_pid}'); child=$(pgrep -P "$pid" activeshell | head -1)
kill -TERM "$child"
i=0; while [ ! -s "$out.rc" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
[ "$(cat "$out.rc" 2>/dev/null)" = 143 ]; ok $? "SIGTERM during Tab's completion: exit 143 (got $(cat "$out.rc" 2>/dev/null))"
$T kill-session -t four 2>/dev/null
# Ctrl-C three times, 1.3 s apart, while Tab lists a table of 2,000,000
# keys: the completion is given up and the REPL answers. The third signal
# (a second after the second) ended the REPL at once, as it ends code that
# does not stop (make fuzz-tty, seed 900007, under ASan with 100,000 keys)
rm -f "$out.rc"
$T new-session -d -s six -x 160 -y 20 "ACTIVESHELL_HISTORY= HOME=$home ./activeshell -i; echo \$? > $out.rc; sleep 2"
i=0; while [ $i -lt 100 ]; do $T capture-pane -t six -p > "$out"; grep -q "Ctrl-D quits" "$out" && break; sleep 0.1; i=$((i + 1)); done
$T send-keys -t six -l "k = {} for i = 1, 2000000 do k['n' .. i] = i end print('MADE' .. 'K')"; $T send-keys -t six Enter
i=0; while [ $i -lt 300 ]; do $T capture-pane -t six -p > "$out"; grep -q "^MADEK" "$out" && break; sleep 0.1; i=$((i + 1)); done
$T send-keys -t six -l 'k.'; $T send-keys -t six Tab; sleep 0.1
for _ in 1 2 3; do $T send-keys -t six C-c; sleep 1.3; done
$T send-keys -t six C-u; $T send-keys -t six -l 'print("tab" .. "alive")'; $T send-keys -t six Enter
i=0; while [ $i -lt 100 ]; do $T capture-pane -t six -p > "$out"; grep -q "^tabalive" "$out" && break; [ -s "$out.rc" ] && break; sleep 0.1; i=$((i + 1)); done
grep -q "^tabalive" "$out" && [ ! -s "$out.rc" ]; ok $? "Ctrl-C three times during a long Tab: the completion is given up, the REPL answers (exit $(cat "$out.rc" 2>/dev/null))"
$T kill-session -t six 2>/dev/null
# a history file that is a FIFO is not opened (read_history waited on it:
# no prompt, and Ctrl-D hung again writing it)
mkfifo "$home/fifo.hist"; rm -f "$out.rc"
$T new-session -d -s three -x 160 -y 20 "ACTIVESHELL_HISTORY=$home/fifo.hist HOME=$home ./activeshell -i; echo \$? > $out.rc; sleep 2"
# (waits of up to 10 s: a loaded machine starts the program slowly)
i=0; while [ $i -lt 100 ]; do $T capture-pane -t three -p > "$out"; grep -q "> *$" "$out" && break; sleep 0.1; i=$((i + 1)); done
$T send-keys -t three -l 'print(6 * 7)'; $T send-keys -t three Enter
i=0; while [ $i -lt 100 ]; do $T capture-pane -t three -p > "$out"; grep -q "^42" "$out" && break; sleep 0.1; i=$((i + 1)); done
grep -q "^42" "$out" && grep -q "history file '$home/fifo.hist' is not a regular file" "$out"; ok $? "a FIFO as the history file: one line, and the REPL answers"
$T send-keys -t three C-d
i=0; while [ ! -s "$out.rc" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
[ "$(cat "$out.rc" 2>/dev/null)" = 0 ] && [ -p "$home/fifo.hist" ]; ok $? "Ctrl-D quits at once (exit $(cat "$out.rc" 2>/dev/null)), the FIFO left a FIFO"
$T kill-session -t three 2>/dev/null
echo "1..$n"
