#!/bin/sh
# The docs' examples run as written, and say what they print.
#
# The rule (README.md, docs/*.md below, man/activeshell.1):
# - A ```lua fence is runnable code: the block is run as a script by
#   ./activeshell, alone, and must exit 0. A line `<!-- run: ARGS -->` just
#   before the fence gives it arguments (only those the text says the
#   script takes, such as dt=1e-2, to keep this test short).
# - A fragment (it uses a variable of the text around it, or shows a
#   signature) has `<!-- fragment: why -->` just before its ```lua fence:
#   it is compiled, not run. Nothing is skipped silently: the counts of
#   both are printed per file.
# - A ```sh fence is run as a shell script, with `activeshell` on PATH
#   (and the temporary folder below for its /tmp/).
# - An indented command line `./activeshell ...` (or `$ ./activeshell`)
#   is run and must exit 0, unless costly() below names it with its
#   reason (printed, and counted per file). A `result ...` line shown under it
#   must match the run's, field by field (all but wall_s; `...` stands for
#   the fields left out).
# - The man page's .nf examples: a Lua one runs as a script, a command one
#   as a shell script.
# Everything runs in a temporary folder holding ./activeshell, scripts/
# and examples/ (links to this tree), so that files the examples write
# (run.csv, run.pvd, ...) land there. The claims the text makes beside a
# block (what it prints, the numbers of a run) are read from the docs.
n=0; root=$(pwd); tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
export TMPDIR=$tmp # the sweeps' own folders too
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
val() { echo "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }
# same DOC VALUE: VALUE rounded to DOC's decimals is DOC
same() { awk -v d="$1" -v v="$2" 'BEGIN { k = index(d, ".") ? length(d) - index(d, ".") : 0
    exit !(v != "" && sprintf("%." k "f", v) == sprintf("%." k "f", d)) }'; }
# flat FILE: the file's text on one line (claims cross line ends)
flat() { tr '\n' ' ' < "$1" | tr -s ' '; }
w=$tmp/w; mkdir -p $w/bin $tmp/b
ln -s "$root/activeshell" $w/activeshell; ln -s "$root/activeshell" $w/bin/activeshell
ln -s "$root/scripts" $w/scripts; ln -s "$root/examples" $w/examples
AS=$w/activeshell
in_w() { (cd $w && PATH=$w/bin:$PATH "$@"); }

# --- the blocks of the Markdown files -----------------------------------
# blocks FILE: one manifest line per block, KIND LINE BLOCKFILE ARGS
# (KIND lua, fragment, sh, cmd; a cmd's next line, when it is a result
# line, goes to BLOCKFILE.result)
blocks() {
    awk -v dir="$tmp/b" -v tag="$(echo "$1" | tr '/.' '__')" '
    function open(kind) { k++; file = dir "/" tag "_" k
        a = prev; if (!sub(/^<!-- run: /, "", a) || !sub(/ -->$/, "", a)) a = ""
        printf "%s %d %s %s\n", kind, NR, file, kind == "cmd" ? "" : a }
    fence && /^```/ { fence = 0; prev = $0; next }
    fence == 2 { print > file; next }
    fence { next }
    /^```lua$/ { fence = 2; open(prev ~ /^<!-- fragment/ ? "fragment" : "lua"); next }
    /^```sh$/ { fence = 2; open("sh"); next }
    /^```/ { fence = 1; next }
    /^    (\$ )?\.\/activeshell / { sub(/^    (\$ )?/, ""); open("cmd"); print > file; cmd = 1; prev = $0; next }
    cmd && /^    result / { sub(/^    /, ""); print > (file ".result") }
    { cmd = 0; if ($0 != "") prev = $0 }
    ' "$1"
}
# costly CMD: the reason a command is not run here, or nothing
costly() {
    case $1 in
    *sweep.lua*p=0.05:0.09:0.001*dt=1e-3*) echo "41 points at dt = 1e-3, a minute on 2 cores" ;;
    *time_to_answer.lua*) echo "make answer's whole curves, minutes" ;;
    esac
}
# result lines: every field the doc shows (but wall_s) is the run's
result_matches() { # doc-line run-line
    for kv in $(echo "$1" | cut -d' ' -f2-); do
        case $kv in ...|wall_s=*) continue ;; esac
        [ "$(val "$2" "${kv%%=*}")" = "${kv#*=}" ] || { echo "#   $kv: the run has ${kv%%=*}=$(val "$2" "${kv%%=*}")"; return 1; }
    done
}
for f in README.md docs/models.md docs/lua-api.md docs/outputs.md docs/numerics.md docs/stability.md; do
    blocks $f > $tmp/manifest
    nl=0; nf=0; nsh=0; nc=0; ns=0
    while read -r kind line b args; do
        case $kind in
        lua)
            nl=$((nl + 1))
            # shellcheck disable=SC2086
            in_w timeout 120 $AS $b $args > $b.out 2> $b.err < /dev/null
            rc=$?; [ $rc = 0 ] || sed 's/^/#   /' $b.err | tail -5
            ok $rc "$f:$line: the lua block runs${args:+ ($args)}" ;;
        fragment)
            nf=$((nf + 1))
            BLOCK=$b $AS -e 'local p = os.getenv("BLOCK"); local h = assert(io.open(p)); assert(load(h:read("a"), "=block"))' 2> $b.err < /dev/null
            rc=$?; [ $rc = 0 ] || sed 's/^/#   /' $b.err
            ok $rc "$f:$line: the fragment compiles" ;;
        sh)
            nsh=$((nsh + 1))
            sed "s|/tmp/|$w/|g" $b > $b.sh # its files in our folder, not in /tmp
            in_w timeout 120 sh $b.sh > $b.out 2> $b.err < /dev/null
            rc=$?; [ $rc = 0 ] || sed 's/^/#   /' $b.err | tail -5
            ok $rc "$f:$line: the sh block runs" ;;
        cmd)
            c=$(cat $b); why=$(costly "$c")
            if [ -n "$why" ]; then
                ns=$((ns + 1)); echo "# $f:$line: not run: $c ($why)"; continue
            fi
            nc=$((nc + 1))
            in_w timeout 120 sh -c "$c" > $b.out 2> $b.err < /dev/null
            rc=$?; [ $rc = 0 ] || sed 's/^/#   /' $b.err | tail -5
            ok $rc "$f:$line: runs: $c"
            if [ -s $b.result ]; then
                result_matches "$(cat $b.result)" "$(grep '^result' $b.out)"
                ok $? "$f:$line: its result line is the doc's (but wall_s)"
            fi ;;
        esac
    done < $tmp/manifest
    echo "# $f: $nl lua blocks run, $nf fragments compiled, $nsh sh blocks, $nc commands run, $ns not run (costly)"
done

# --- the man page's examples (.nf ... .fi) -------------------------------
# roff's escapes back to the characters a reader types
awk -v dir="$tmp/b" '
    /^\.nf$/ { k++; on = 1; file = dir "/man_" k; print "man " NR " " file; next }
    /^\.fi$/ { on = 0; next }
    on { gsub(/\\-/, "-"); gsub(/\\\(aq/, "\047"); gsub(/\\\(dq/, "\""); print > file }
' man/activeshell.1 > $tmp/manifest
nl=0; nc=0; ns=0
while read -r kind line b; do
    case $(head -1 $b) in
    local*) nl=$((nl + 1)); in_w timeout 60 $AS $b > $b.out 2> $b.err < /dev/null
        ok $? "man/activeshell.1:$line: the Lua example runs as a script" ;;
    "activeshell PREFIX/"*) ns=$((ns + 1)); echo "# man/activeshell.1:$line: not run: an installed tree's path (README.md's run, checked above)" ;;
    activeshell*) nc=$((nc + 1)); in_w timeout 60 sh $b > $b.out 2> $b.err < /dev/null
        rc=$?; [ $rc = 0 ] || sed 's/^/#   /' $b.err | tail -5
        ok $rc "man/activeshell.1:$line: runs: $(head -1 $b)" ;;
    *) ns=$((ns + 1)); echo "# man/activeshell.1:$line: not run: $(head -1 $b) (not this program)" ;;
    esac
done < $tmp/manifest
echo "# man/activeshell.1: $nl Lua examples run, $nc commands run, $ns not run"

# --- what the text says beside the blocks --------------------------------
b=$tmp/b
# blk TEXT FILE-TAG: the block of that file holding TEXT
blk() { grep -lF -- "$1" $b/$2_* | grep -v '\.[a-z]*$' | head -1; }
# the README's model and the tutorial's first block are examples/north.lua
e=$(in_w $AS examples/north.lua p=0.05 dt=1e-2 | grep '^result')
for x in README_md docs_models_md; do
    h=$(grep '^result' "$(blk 'shell.paper.run("north"' $x).out"); [ -n "$h" ] && [ "$(val "$h" hash)" = "$(val "$e" hash)" ]
    ok $? "$x: the block is examples/north.lua's model (the same hash at p=0.05 dt=1e-2)"
done
# docs/lua-api.md's contents list (its lines before the first section):
# every `## ` section has its one line, linked by its GitHub anchor, and
# every link there names a section that is there (none stale)
slug() { echo "$1" | tr 'A-Z' 'a-z' | sed 's/[^a-z0-9 _-]//g; s/ /-/g'; }
awk '/^## / { exit } /^- \[.*\]\(#[^)]*\): / { sub(/^- \[[^]]*\]\(#/, ""); sub(/\).*/, ""); print }' docs/lua-api.md > $tmp/toc
sed -n 's/^##* //p' docs/lua-api.md | while read -r h; do slug "$h"; done > $tmp/anchors
missing=""
for h in $(sed -n 's/^## //p' docs/lua-api.md | while read -r h; do slug "$h"; done); do
    grep -qx -- "$h" $tmp/toc || missing="$missing $h"
done
stale=""
for a in $(cat $tmp/toc); do grep -qx -- "$a" $tmp/anchors || stale="$stale $a"; done
[ -z "$missing" ] && [ -z "$stale" ] && [ "$(sed -n 's/^## //p' docs/lua-api.md | wc -l)" -gt 15 ]
ok $? "docs/lua-api.md: its contents list has a line for every '## ' section ($(wc -l < $tmp/toc) lines; missing:${missing:- none}; stale:${stale:- none})"
# docs/lua-api.md's usage block is what --help prints
awk '/^## The program/ { on = 1; next } on && /^    / { sub(/^    /, ""); print; got = 1; next } got { exit }' docs/lua-api.md > $tmp/usage
$AS --help > $tmp/help
diff $tmp/usage $tmp/help | sed 's/^/#   /'; cmp -s $tmp/usage $tmp/help
ok $? "docs/lua-api.md: the usage shown is --help's"
# docs/lua-api.md's table of the model scripts' arguments is --help's: the
# same keys, the same defaults (as numbers where they are)
in_w $AS scripts/model1.lua --help | awk 'NR > 2 { print $1, $2 }' | sort > $tmp/hk
awk -F'|' '/^## The model scripts/ { on = 1 } /^## The result line/ { on = 0 }
    on && /^\| `[a-z_0-9]*` \|/ { k = $2; gsub(/[ `]/, "", k); d = $3; gsub(/ /, "", d); print k, d }' docs/lua-api.md | sort > $tmp/dk
join -a1 -a2 -e - -o 0,1.2,2.2 $tmp/hk $tmp/dk | awk '{ same = ($2 == $3) || ($2 ~ /^[0-9.e+-]+$/ && $2 + 0 == $3 + 0); if (!same) { print "#   " $0; bad = 1 } }
    END { exit bad || NR < 20 }'
ok $? "docs/lua-api.md: the model scripts' argument table has --help's keys and defaults"
# docs/outputs.md's exit statuses are --help's
x=$(grep '^Exit status:' docs/outputs.md | grep -o '[0-9][0-9]*' | sort -n | tr '\n' ' ')
y=$(sed -n '/^exit status:/,$p' $tmp/help | grep -o '[0-9][0-9]* [a-z]' | cut -d' ' -f1 | sort -n | tr '\n' ' ')
[ -n "$x" ] && [ "$x" = "$y" ]; ok $? "docs/outputs.md: the exit statuses are --help's ($x; --help: $y)"
# docs/models.md: the script without shell.paper.run prints what the text says
c=$(flat docs/models.md | sed -n 's/.*This one ran as shown, to `steady` at t = \([0-9.]*\) with A = \([0-9.]*\) and D\/2R = \([0-9.]*\):.*/\1 \2 \3/p')
set -- $(cat "$(blk 'shell.output.record(s, "run.csv"' docs_models_md).out")
[ "$1" = steady ] && same "$(echo $c | cut -d' ' -f1)" "$2" && same "$(echo $c | cut -d' ' -f2)" "$3" && same "$(echo $c | cut -d' ' -f3)" "$4"
ok $? "docs/models.md: the script without shell.paper.run ends steady at t, A, D/2R = $c (it printed $*)"
# ... and its result line is paper.run's: the first eleven fields in order, the state's after them
r=$(grep '^result ' "$(blk 'shell.output.record(s, "run.csv"' docs_models_md).out")
echo "$r" | grep -q '^result status=steady model=mine p=0.06 dt=0.01 t=[0-9.]* steps=[0-9]* wall_s=[0-9.e-]* A=[0-9.]* AR=[0-9.]* f_lat=[0-9.e-]* f_long=[0-9.e-]* F_net=.* V=.* angle=exact .*hash=[0-9a-f]* integrator=exp p_end=0.06 symmetry=none$' &&
    same "$(echo $c | cut -d' ' -f2)" "$(val "$r" A)"
ok $? "docs/models.md: the script's own result line (output.result(s, o)) has paper.run's fields: $r"
# docs/models.md: the staircase's levels are what the text says: all steady,
# the last at t, and at p = 0.07 prolate up, inflated down (A, D/2R each)
c=$(flat docs/models.md | sed -n 's/.*are all steady, the last at t = \([0-9.]*\)\. At p = 0.07 the way up is the prolate shape (A = \([0-9.]*\), D\/2R = \([0-9.]*\)) and the way down the inflated spheroid (A = \([0-9.]*\), D\/2R = \([0-9.]*\))\..*/\1 \2 \3 \4 \5/p')
o=$(blk 'shell.protocol.staircase { from = 0.065' docs_models_md).out
up=$(grep '^up	0.07	steady	' $o | sed 's/.*A=\([^ ]*\) AR=\(.*\)/\1 \2/'); down=$(grep '^down	0.07	steady	' $o | sed 's/.*A=\([^ ]*\) AR=\(.*\)/\1 \2/')
set -- $c
[ "$#" = 5 ] && [ "$(grep -c '	steady	' $o)" = 5 ] && same "$1" "$(val "$(grep '^result' $o)" t)" && same "$2" "${up% *}" &&
    same "$3" "${up#* }" && same "$4" "${down% *}" && same "$5" "${down#* }"
ok $? "docs/models.md: the staircase's five levels steady, the last at t = $1, at p = 0.07 up (A, D/2R) $up, down $down, as the text says ($c)"
# docs/models.md: a checkpointed run resumed gives the one run's hash, as the text says
h=$(flat docs/models.md | sed -n "s/.*gives model 1's hash \([0-9a-f]*\), as one run does.*/\1/p")
in_w $AS scripts/model1.lua dt=1e-2 tmax=800 checkpoint=ck > /dev/null
r=$(in_w $AS scripts/model1.lua dt=1e-2 resume=ck checkpoint=ck | grep '^result')
o=$(in_w $AS scripts/model1.lua dt=1e-2 | grep '^result')
[ -n "$h" ] && [ "$(val "$r" hash)" = "$h" ] && [ "$(val "$o" hash)" = "$h" ]
ok $? "docs/models.md: tmax=800 checkpoint=ck then resume=ck gives hash $h, as one run does"
# docs/models.md: the slow cycle nearly closes, with the arguments the text gives
c=$(flat docs/models.md | sed -n 's/.*at `T = 3000`\(.*\)(\([0-9]*\) and \([0-9]*\) at p = 0.062, dt = 1e-2).*/\1|\2 \3/p')
x=$(echo "${c%|*}" | grep -o 'tmax=[0-9]*')
in_w $AS examples/cycle.lua dt=1e-2 T=3000 $x out=cycle3.csv > /dev/null
set -- ${c#*|} $(awk -F, 'NR > 2 && $2 >= 0.062 && !u { u = $3; t = $1 } NR > 2 && u && $1 > t && $2 <= 0.062 && !d { d = $3 } END { print u, d }' $w/cycle3.csv)
[ $# = 4 ] && same $1 $3 && same $2 $4
ok $? "docs/models.md: examples/cycle.lua T=3000 $x: A up and down at p = 0.062 as the text says ($*)"
# docs/numerics.md: model 1 at dt = 1e-2, the default vtol and 1e-8
c=$(flat docs/numerics.md | sed -n 's/.*model 1 at p = 0.05 gives A = \([0-9.]*\) and D\/2R = \([0-9.]*\) with the default. With vtol = 1e-8 it gives A = \([0-9.]*\) and D\/2R = \([0-9.]*\),.*the rerun stopped at t = \([0-9]*\) and t = \([0-9]*\)\..*/\1 \2 \3 \4 \5 \6/p')
set -- $c
r=$($AS scripts/model1.lua p=0.05 dt=1e-2 | grep '^result'); q=$($AS scripts/model1.lua p=0.05 dt=1e-2 vtol=1e-8 | grep '^result')
[ $# = 6 ] && same $1 "$(val "$r" A)" && same $2 "$(val "$r" AR)" && same $3 "$(val "$q" A)" && same $4 "$(val "$q" AR)" &&
    same $5 "$(val "$r" t)" && same $6 "$(val "$q" t)"
ok $? "docs/numerics.md: model 1, dt = 1e-2: A, D/2R, t = $1 $2 $5 and at vtol=1e-8 $3 $4 $6"
# docs/stability.md: the symmetric path's block and model script
[ "$(cut -f1 "$(blk 'shell.globe { symmetry = "axial" }' docs_stability_md).out")" = axial ]; ok $? "docs/stability.md: the block prints \"axial\" first"
r=$($AS scripts/model1.lua p=0.05 dt=1e-2 symmetry=axial | grep '^result')
[ "${r##* }" = symmetry=axial ]; ok $? "docs/stability.md: model1.lua symmetry=axial: the result line ends with symmetry=axial"
# docs/stability.md: the nudge table's row of the command shown under it
row=$(grep '^| model 2, p = 0.07 |' docs/stability.md)
out=$($AS scripts/stability_nudge.lua model=model2 p=0.07 | grep '^nudge')
echo "# $out"
echo "$row|$out" | awk -F'|' '
    function sig(d, v) { m = d; sub(/e.*/, "", m); gsub(/[^0-9]/, "", m); sub(/^0+/, "", m); return sprintf("%." length(m) "g", v) + 0 == d + 0 }
    { split($3, a, /[ (),]+/); split($4, b, / -> /); o = $7
      match(o, /max_rate=[^ ]*/); mr = substr(o, RSTART + 9, RLENGTH - 9)
      match(o, /asymmetry [^ ]*/); a0 = substr(o, RSTART + 10, RLENGTH - 10)
      match(o, /, [^ ]* after [0-9]* more/); a1 = substr(o, RSTART + 2); sub(/ .*/, "", a1)
      exit !(sig(a[2], mr) && o ~ "\\(m=" a[3] "\\), marginal=" a[4] ";" && sig(b[1], a0) && sig(b[2], a1) && o ~ "; " ($5 + 0) " springs") }'
ok $? "docs/stability.md: stability_nudge.lua model=model2 p=0.07 gives the table's row ($row)"
# docs/outputs.md: the VTK sizes the measuring block gives
set -- $(awk '$NF ~ /vr.vtp$/ { s1 = $5 } $NF ~ /vr_faces.vtp$/ { f1 = $5 } $NF ~ /vra.vtp$/ { s2 = $5 } $NF ~ /vra_faces.vtp$/ { f2 = $5 }
    END { print s1, f1, s1 + f1, s2, f2, s2 + f2 }' $b/docs_outputs_md_*.out)
t=$(grep -E '^\| (binary \(the default\)|ascii) \|' docs/outputs.md | tr -d ', B' | awk -F'|' '{ printf "%s %s %s ", $3, $4, $5 }')
[ "$t" = "$1 $2 $3 $4 $5 $6 " ]; ok $? "docs/outputs.md: the VTK frame sizes are the block's (table: $t; the block: $*)"
# man/activeshell.1: the area it names, and the series it says to open
x=$(cat "$(blk 'print(shell.globe{}:area())' man).out")
same 1008.05 "$x"; ok $? "man/activeshell.1: the ground state's area is 1008.05 ($x)"
[ -s $w/run.pvd ] && [ -s $w/run_0050.vtp ]; ok $? "man/activeshell.1: the VTK example writes run.pvd and its snapshots"
echo "1..$n"
