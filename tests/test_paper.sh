#!/bin/sh
# The paper by default: with no angle argument, the model scripts put each
# of the paper's five transitions inside the paper's bracket (the state at
# the bracket's lower end is the one below the transition, at its upper
# end the one above); the chord, an option, does not for model 1. And a
# north-south asymmetric rule, whose shell drifts under the net pressure
# force, reaches its steady state. dt = 1e-2 (the same brackets as 1e-3:
# figures/README.md).
n=0; AS=./activeshell
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
val() { echo "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }
res() { $AS scripts/$1.lua dt=1e-2 p=$2 $3 | grep '^result'; }
# check LO HI CONDITION DESCRIPTION: awk condition on a (below) and b (above)
pair() { # model lo hi awk-condition description [extra args]
    lo=$(res $1 $2 "$6"); hi=$(res $1 $3 "$6")
    echo "# $lo"; echo "# $hi"
    awk -v alo="$(val "$lo" A)" -v rlo="$(val "$lo" AR)" -v ahi="$(val "$hi" A)" -v rhi="$(val "$hi" AR)" \
        "BEGIN { exit !(alo != \"\" && ahi != \"\" && ($4)) }"
    ok $? "$1: $5 between p = $2 and $3 (the paper's bracket)"
}
pair model1 0.0653 0.0654 'rlo > 1.2 && rhi < 1' "prolate to oblate"
pair model2 0.07 0.071 'rlo > 1.2 && rhi < 1' "prolate to oblate"
pair model3 0.104 0.105 'ahi / alo > 1.05' "p_c1: area jumps up by more than 5%" tmax=1500
pair model3 0.175 0.18 'ahi / alo > 1.08' "p_c2: area jumps up by more than 8%"
pair model3 0.339 0.34 'rlo > 1 && rhi < 1' "p_c3: prolate to oblate"
# the chord puts model 1's transition below the bracket: oblate at both ends
r=$(res model1 0.0653 angle=chord); echo "# $r"
[ "$(val "$r" angle)" = chord ] && awk -v r="$(val "$r" AR)" 'BEGIN { exit !(r < 1) }'
ok $? "angle=chord: model 1 is already oblate at p = 0.0653 (its p_c is 0.06491)"
r=$(res model1 0.0653); [ "$(val "$r" angle)" = exact ]; ok $? "the result line says angle=exact by default"

# an asymmetric rule: steady, drifting at F_net / (N zeta), the same shape with fix_drift
a=$($AS examples/north.lua p=0.05 dt=1e-2 | grep '^result'); echo "# $a"
b=$($AS examples/north.lua p=0.05 dt=1e-2 fix_drift=true | grep '^result'); echo "# $b"
[ "$(val "$a" status)" = steady ]; ok $? "north-only rule reaches status=steady although the shell drifts"
awk -v d="$(val "$a" drift)" -v f="$(val "$a" F_net)" 'BEGIN { v = f / (394 * 6); exit !(d > 1e-4 && (d - v) / v < 1e-3 && (v - d) / v < 1e-3) }'
ok $? "its drift speed is the terminal speed F_net / (N zeta) of the net pressure force"
[ "$(val "$b" status)" = steady ] && awk -v d="$(val "$b" drift)" -v f="$(val "$b" F_net)" 'BEGIN { exit !(d < 1e-12 && f < 1e-9) }'
ok $? "fix_drift=true: no net force, no drift"
awk -v a="$(val "$a" A)" -v b="$(val "$b" A)" -v r="$(val "$a" AR)" -v q="$(val "$b" AR)" \
    'BEGIN { exit !((a - b) / a < 1e-5 && (b - a) / a < 1e-5 && (r - q) / r < 1e-5 && (q - r) / r < 1e-5) }'
ok $? "fix_drift=true gives the same A and D/2R to 1e-5"
