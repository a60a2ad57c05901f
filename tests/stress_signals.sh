#!/bin/sh
# Randomized signal stress (issue 12, class 4, tested as a class): a short
# model run (scripts/model1.lua p=0.05 dt=0.01 tmax=2500, steady at
# t=1391, about a second) is given SIGINT, SIGTERM, a second SIGINT
# shortly after the first, or SIGKILL, at a random moment: at start-up,
# during the preparation, anywhere, during a checkpoint save (its .tmp
# seen), near the end, after the result line; or SIGINT/SIGKILL and then a
# SIGKILL during the resume=. After each: the exit status (130, 143, 137;
# 0 only if the run ended before the signal came); the result line
# (status=interrupted, or the run's own end); out= absent or whole (the
# header, every row 8 numbers, a line break at the end) and a prefix of the
# uninterrupted run's rows (bar the split's); no out= .tmp left but by a
# SIGKILL; the checkpoint absent or loadable; then resume= from it with
# out= to the end: the uninterrupted run's status, t, steps and hash, and
# its out= rows, all columns, row by row (at most the split's row more);
# no stray .tmp or .lock left after that completed resume=.
#
#   sh tests/stress_signals.sh [N [SEED]]     (or STRESS_N=, STRESS_SEED=)
#   make stress STRESS_N=40 STRESS_SEED=...
#
# STRESS_KINDS (INT TERM INT2 KILL RKILL), STRESS_MOMENTS (startup early
# preparation anywhere run save end result; early needs strace) and STRESS_EVERY (the
# checkpoint_every= drawn from: 0 300 5000 40000) narrow the draws.
# The seed is printed: the same seed replays the same signals, moments and
# options (the moments are delays, so a loaded machine shifts them a bit).
cd "$(dirname "$0")/.." || exit 1
N=${1:-${STRESS_N:-40}}
SEED=${2:-${STRESS_SEED:-$(awk 'BEGIN { srand(); print int(rand() * 1000000) }')}}
AS=./activeshell; exe=$(readlink -f $AS)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
BASE="p=0.05 dt=0.01 tmax=2500"
narrowed=$(for v in STRESS_KINDS STRESS_MOMENTS STRESS_EVERY; do eval "x=\${$v-}"; [ -n "$x" ] && printf "%s='%s' " $v "$x"; done)
echo "# stress_signals: N=$N seed=$SEED (replay: ${narrowed}sh tests/stress_signals.sh $N $SEED; $(awk -W version 2>/dev/null | head -1 | cut -d' ' -f1-2) draws them)"
n=0; failed=0
ok() {
    n=$((n + 1))
    if [ "$1" = 0 ]; then echo "ok $n - $2"
    else echo "not ok $n - $2"; failed=$((failed + 1)); fi
}
now_ms() { date +%s%N | cut -c1-13; }
field() { grep '^result ' "$1" | tail -1 | tr ' ' '\n' | sed -n "s/^$2=//p"; }
# well-formed out=: the comment line, the header, rows of 8 numbers, the
# file's last byte a line break
wellformed() {
    [ -s "$1" ] && [ "$(tail -c 1 "$1" | od -An -c | tr -d ' ')" = '\n' ] &&
    awk -F, 'NR == 1 { if ($0 !~ /^# /) exit 1; next }
        NR == 2 { if ($0 != "t,p,A,V,AR,f_lat,f_long,asym") exit 1; next }
        { if (NF != 8) exit 1
          for (i = 1; i <= 8; i++) if ($i !~ /^[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$/) exit 1 }' "$1"
}
# rows of $1 against the reference $2: "MISSING EXTRA" (diff's < and >)
rowdiff() { diff "$2" "$1" > "$tmp/diff"; echo "$(grep -c '^<' "$tmp/diff") $(grep -c '^>' "$tmp/diff")"; }
# start the program (SIGINT at its default: a job started with & ignores
# it), wait until it is the program (its exec done)
start() {
    out=$1; shift
    env --default-signal=INT $AS scripts/model1.lua "$@" > "$out" 2> "$out.err" & pid=$!
    i=0
    while [ $i -lt 2000 ] && [ "$(readlink /proc/$pid/exe 2>/dev/null)" != "$exe" ]; do i=$((i + 1)); done
}
# the moment "early": strace delivers the signal at a system call of the
# program's start, before the script (the signal handlers are set first
# thing in main: a signal there stopped it with no message, no result
# line): the first ioctl (main's isatty), the readlink in the state's
# set-up, or the open of one of the library's modules (draws $3)
EARLY_POINTS="ioctl readlink init args protocol util stop models output paper progress checkpoint sweep"
can_strace() { command -v strace >/dev/null 2>&1 && strace -o /dev/null true 2>/dev/null; }
inject_at() { # point signal -> strace's options
    case $1 in
    ioctl|readlink) echo "-e trace=$1 -e inject=$1:signal=SIG$2:when=1" ;;
    *) echo "-e trace=openat -P $(dirname $exe)/lua/activeshell/$1.lua -e inject=openat:signal=SIG$2:when=1" ;;
    esac
}
start_early() {
    out=$1 sig=$2 u=$3; shift 3
    np=$(echo $EARLY_POINTS | wc -w); k=$(awk -v u=$u -v n=$np 'BEGIN { print int(u * n) + 1 }')
    point=$(echo $EARLY_POINTS | cut -d' ' -f$k)
    opts=$(inject_at $point $sig)
    env --default-signal=INT strace -o /dev/null $opts $AS scripts/model1.lua "$@" > "$out" 2> "$out.err" & pid=$!
    sent=1; wait $pid 2>/dev/null; rc=$?
}
# deliver $1 at moment $2 (draws $3 in [0,1)); sets sent=1 if the program
# was still there to take it
deliver() {
    sig=$1 m=$2 u=$3
    case $m in
    startup) sleep "$(awk -v u=$u 'BEGIN { printf "%.4f", 0.03 * u }')" ;;
    preparation) sleep "$(awk -v u=$u -v w=$PREP 'BEGIN { printf "%.4f", 0.02 + (w - 0.02) * u }')" ;;
    anywhere) sleep "$(awk -v u=$u -v w=$WALL 'BEGIN { printf "%.4f", w * u }')" ;;
    end) sleep "$(awk -v u=$u -v w=$WALL 'BEGIN { printf "%.4f", w * (0.85 + 0.2 * u) }')" ;;
    # the run after the switch (the first checkpoint, at t_on, written),
    # then a random moment of it
    run) while [ ! -e "$ck" ] && kill -0 $pid 2>/dev/null; do :; done
        sleep "$(awk -v u=$u -v w=$WALL 'BEGIN { printf "%.4f", 0.6 * w * u }')" ;;
    # a periodic save: the next after a random moment of the run
    save) while [ ! -e "$ck" ] && kill -0 $pid 2>/dev/null; do :; done
        sleep "$(awk -v u=$u -v w=$WALL 'BEGIN { printf "%.4f", 0.6 * w * u }')"
        i=0; while [ $i -lt 3000000 ] && [ ! -e "$ck.tmp" ] && kill -0 $pid 2>/dev/null; do i=$((i + 1)); done ;;
    result) while ! has_result && kill -0 $pid 2>/dev/null; do :; done ;;
    esac
    sent=0
    if [ "$sig" = INT2 ]; then
        kill -INT $pid 2>/dev/null && sent=1
        # (at once, or within a few ms: the first signal's run stops and
        # closes its outputs in about a millisecond)
        v=$(awk -v u=$u 'BEGIN { v = (u * 7919) % 1; printf "%.4f", v < 0.5 ? 0 : 0.008 * (v - 0.5) }')
        [ "$v" = 0.0000 ] || sleep $v
        kill -INT $pid 2>/dev/null
    else
        kill -$sig $pid 2>/dev/null && sent=1
    fi
    wait $pid 2>/dev/null; rc=$?
}
# the result line on the program's standard output yet (read, no fork)
has_result() {
    while IFS= read -r l; do case $l in "result "*) return 0 ;; esac; done < "$tmp/out"
    return 1
}
strays() { ls -a "$tmp/w" | grep -E '\.(tmp|lock)$' | tr '\n' ' '; }

# the uninterrupted references, with and without record_prep (no checkpoint=)
for rp in false true; do
    t0=$(now_ms)
    $AS scripts/model1.lua $BASE record_prep=$rp out=$tmp/ref_$rp.csv > $tmp/ref_$rp.out 2>&1 || { echo "Bail out! reference run failed"; exit 1; }
    t1=$(now_ms)
done
WALL=$(awk -v a=$t0 -v b=$t1 'BEGIN { printf "%.3f", (b - a) / 1000 }')
PREP=$(awk -v w=$WALL 'BEGIN { printf "%.3f", w * 0.3 }')
REF_HASH=$(field $tmp/ref_false.out hash); REF_T=$(field $tmp/ref_false.out t)
REF_STEPS=$(field $tmp/ref_false.out steps); REF_STATUS=$(field $tmp/ref_false.out status)
[ "$REF_HASH" = "$(field $tmp/ref_true.out hash)" ]; ok $? "the references agree with and without record_prep (hash=$REF_HASH t=$REF_T, ${WALL}s)"

EARLY=""; can_strace && EARLY=early
it=0
while [ $it -lt "$N" ]; do
    it=$((it + 1))
    # this iteration's draws, from the seed and its number alone
    set -- $(awk -v s="$SEED" -v i=$it 'BEGIN { srand((s * 1009 + i) % 2147483647); for (k = 0; k < 8; k++) printf "%.6f ", rand() }')
    kinds=${STRESS_KINDS:-INT TERM INT2 KILL RKILL}; moments=${STRESS_MOMENTS:-startup preparation anywhere run save end result}
    nk=$(echo $kinds | wc -w); nm=$(echo $moments | wc -w)
    kind=$(echo $kinds | cut -d' ' -f$(awk -v u=$1 -v k=$nk 'BEGIN { print int(u * k) + 1 }'))
    moment=$(echo $moments | cut -d' ' -f$(awk -v u=$2 -v m=$nm 'BEGIN { print int(u * m) + 1 }'))
    everys=${STRESS_EVERY:-0 300 5000 40000}; ne=$(echo $everys | wc -w)
    every=$(echo $everys | cut -d' ' -f$(awk -v u=$4 -v e=$ne 'BEGIN { print int(u * e) + 1 }'))
    # early (needs strace) one time in ten, from the eighth draw, so that a
    # seed's other draws stay as they were before it
    [ -z "${STRESS_MOMENTS-}" ] && [ -n "$EARLY" ] && awk -v u=$8 'BEGIN { exit !(u >= 0.3 && u < 0.4) }' && moment=early
    [ $moment = save ] && every=300
    # (strace injects one signal at one kind of call: early is one signal)
    [ $moment = early ] && [ $kind = INT2 ] && kind=INT
    rp=$(awk -v u=$5 'BEGIN { print u < 0.5 ? "false" : "true" }')
    u=$3 u_resume=$7 u_first=$6
    first=$kind; [ $kind = RKILL ] && first=$(awk -v u=$u_first 'BEGIN { print u < 0.5 ? "INT" : "KILL" }')
    rm -rf "$tmp/w"; mkdir "$tmp/w"; ck=$tmp/w/run.ckpt; csv=$tmp/w/run.csv
    args="$BASE record_prep=$rp checkpoint=$ck checkpoint_every=$every out=$csv"
    what="#$it $kind at $moment (u=$u) checkpoint_every=$every record_prep=$rp"
    if [ $moment = early ]; then
        start_early $tmp/out $first $u $args
        what="$what ($point)"
    else
        start $tmp/out $args
        deliver $first $moment $u
    fi
    status=$(field $tmp/out status)
    case $first in INT|INT2) want=130 ;; TERM) want=143 ;; KILL) want=137 ;; esac
    bad=""
    # the exit status and the result line
    if [ $sent = 0 ]; then
        [ $rc = 0 ] && [ "$status" = "$REF_STATUS" ] || bad="$bad; ended before the signal, yet exit $rc status=$status"
    elif [ $first = KILL ]; then
        # (0: kill found the program's zombie, its run whole)
        [ $rc = 137 ] || { [ $rc = 0 ] && [ "$status" = "$REF_STATUS" ]; } || bad="$bad; exit $rc, not 137"
    else
        # (0: the signal came as the program ended, its run whole, or to
        # its zombie: kill cannot tell)
        [ $rc = $want ] || { [ $rc = 0 ] && [ "$status" = "$REF_STATUS" ]; } || bad="$bad; exit $rc, not $want"
        # (early: no result line only when a second SIGINT stopped the Lua code)
        [ $moment = early ] && [ -z "$status" ] && [ $first != INT2 ] && bad="$bad; no result line after SIG$first at $point"
        if [ -z "$status" ]; then
            # no result line: the signal came before the handlers (nothing
            # written), or a second SIGINT stopped the Lua code
            if [ $first != INT2 ] && { [ -e $ck ] || [ -e $csv ] || [ -e $csv.tmp ]; }; then
                bad="$bad; no result line, yet $(ls $tmp/w | tr '\n' ' ') written"
            fi
        elif [ "$status" != interrupted ] && [ "$status" != "$REF_STATUS" ]; then bad="$bad; status=$status"
        fi
        [ -n "$status" ] && [ ! -e $ck ] && bad="$bad; a result line (status=$status) but no checkpoint"
        [ -n "$status" ] && [ ! -e $csv ] && bad="$bad; a result line (status=$status) but no out="
        # (a second SIGINT that stopped the script's Lua code leaves rows a
        # checkpoint stands over in the .tmp, for resume=)
        [ -e $csv.tmp ] && ! { [ $first = INT2 ] && [ -z "$status" ] && [ -e $ck ]; } && bad="$bad; out='s .tmp left after SIG$first"
        [ -e $ck.tmp ] && bad="$bad; checkpoint='s .tmp left after SIG$first"
    fi
    grep -qi "traceback" $tmp/out.err && bad="$bad; a traceback: $(head -1 $tmp/out.err)"
    # out= absent or whole, a prefix of the reference's rows (bar the split's)
    if [ -e $csv ]; then
        if ! wellformed $csv; then bad="$bad; out= not whole ($(wc -l < $csv) lines, last: $(tail -1 $csv | cut -c1-40))"
        else
            rows=$(($(wc -l < $csv) - 2))
            # the file's rows: the reference's first ones, the last maybe the split's
            head -n $((rows + 2)) $tmp/ref_$rp.csv > $tmp/prefix
            [ "$status" = "$REF_STATUS" ] && cp $tmp/ref_$rp.csv $tmp/prefix
            set -- $(rowdiff $csv $tmp/prefix)
            [ "$2" -le 1 ] && [ "$1" -le 1 ] || bad="$bad; out= is not the run's rows ($1 missing, $2 other of $rows)"
        fi
    fi
    # the checkpoint absent or loadable, then resume= to the end
    resumed=no
    if [ -e $ck ]; then
        t=$($AS -e "print(shell.load('$ck').t)" 2>&1)
        case $t in [0-9]*) ;; *) bad="$bad; the checkpoint does not load: $t" ;; esac
        if [ $kind = RKILL ]; then
            # a SIGKILL during the resume=, then resume= again
            start $tmp/rout $args resume=$ck
            sleep "$(awk -v u=$u_resume -v w=$WALL 'BEGIN { printf "%.4f", w * u }')"
            kill -KILL $pid 2>/dev/null && what="$what, SIGKILL at $(awk -v u=$u_resume -v w=$WALL 'BEGIN { printf "%.3f", w * u }')s of the resume="
            wait $pid 2>/dev/null
            t=$($AS -e "print(shell.load('$ck').t)" 2>&1)
            case $t in [0-9]*) ;; *) bad="$bad; the checkpoint does not load after the killed resume=: $t" ;; esac
        fi
        $AS scripts/model1.lua $args resume=$ck > $tmp/rout 2> $tmp/rout.err; rrc=$?
        resumed=yes
        if [ $rrc != 0 ]; then bad="$bad; resume= exit $rrc: $(head -1 $tmp/rout.err)"
        else
            for f in status t steps hash; do
                eval "r=\$REF_$(echo $f | tr a-z A-Z)"
                [ "$(field $tmp/rout $f)" = "$r" ] || bad="$bad; resume= $f=$(field $tmp/rout $f), not $r"
            done
            if ! wellformed $csv; then bad="$bad; the resumed out= is not whole"
            else
                set -- $(rowdiff $csv $tmp/ref_$rp.csv)
                [ "$1" = 0 ] && [ "$2" -le 1 ] || bad="$bad; the resumed out= rows: $1 of the reference's missing, $2 other ($(grep '^[<>]' $tmp/diff | head -2 | cut -c1-40 | tr '\n' ' '))"
            fi
        fi
        s=$(strays); [ -z "$s" ] || bad="$bad; left after the completed resume=: $s"
    fi
    [ -z "$bad" ]; ok $? "$what: exit $rc status=${status:-none}$([ $sent = 0 ] && echo ' (ended first)') resumed=$resumed${bad}"
done
echo "# seed=$SEED: $failed of $n failed"
echo "1..$n"
