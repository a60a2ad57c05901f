#!/bin/sh
# The REPL in a real pseudo-terminal (tmux): echo of expressions,
# multi-line input, errors return to the prompt, Ctrl-C stops a run at a
# step boundary with the state intact, Ctrl-C clears the line at the
# prompt and stops a runaway loop, Ctrl-D quits.
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
if ! command -v tmux >/dev/null; then echo "1..0 # SKIP tmux not installed"; exit 0; fi
[ -x ./activeshell ] || { echo "not ok 1 - ./activeshell is not built"; exit 1; }
sock=$(mktemp -u /tmp/as-repl.XXXXXX)
T="tmux -S $sock"
exec 2>/dev/null # tmux chatter; the TAP lines say what failed
out=$(mktemp)
trap '$T kill-server 2>/dev/null; rm -f "$out" "$out.done"' EXIT
$T new-session -d -x 160 -y 60 "./activeshell -i; echo EXITED > $out.done; sleep 2"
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
$T send-keys C-c
wait_for "interrupted[[:space:]]*t=.*after" 5; ok $? "Ctrl-C stops a run at a step boundary and says where it stands"
type_line 'print("t>0:", s.t > 0, "area:", s:area() > 1008)'
wait_for "t>0:.*true.*area:.*true" 3; ok $? "the state is intact after the interrupted run"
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
$T send-keys C-d
i=0; while [ ! -s "$out.done" ] && [ $i -lt 30 ]; do sleep 0.1; i=$((i + 1)); done
[ -s "$out.done" ]; ok $? "Ctrl-D quits"
echo "1..$n"
