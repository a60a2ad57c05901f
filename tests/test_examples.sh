#!/bin/sh
# Every example model runs (short, dt = 1e-2) and gives a sane result line;
# the sweep gives the same rows on 1 and 2 workers, and its job list and
# merge step work as GNU parallel and a SLURM array would use them.
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# the CSV without its wall_s column, found by name (it was the last one
# while scripts/sweep.lua sorted the columns)
nowall() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "wall_s") w = i }
    { out = ""; sep = ""; for (i = 1; i <= NF; i++) if (i != w) { out = out sep $i; sep = "," } print out }' "$1"; }
val() { echo "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }
run_example() { # name, condition on AR (awk), extra args
    r=$($AS examples/$1.lua p=0.06 dt=1e-2 tmax=800 $3 | grep '^result')
    echo "# $r"
    ar=$(val "$r" AR); st=$(val "$r" status)
    [ -n "$ar" ] && echo "$st $ar" | awk '{exit !(($1=="steady"||$1=="tmax") && ('"$2"'))}'
}
run_example hysteresis '$2 > 1'; ok $? "hysteresis band: prolate at p=0.06"
run_example delayed '$2 > 1'; ok $? "delayed activation: prolate at p=0.06"
run_example ramp '$2 < 1'; ok $? "pressure ramp from p0 = 0.1 down to 0.06 stays oblate (hysteresis: the step to 0.06 is prolate)"
run_example band '$2 < 1' "picture=$tmp/band.png"; ok $? "a stiffening band: oblate at p=0.06 (model 1's softening is prolate)"
bf=$(val "$r" f_long)
wide=$($AS examples/band.lua p=0.06 dt=1e-2 tmax=800 half_width=90 | grep '^result')
[ "$(val "$r" f_lat)" = 0 ] && [ "$(echo "$bf > 0 && $bf <= 1/3 && $bf < $(val "$wide" f_long)" | bc -l)" = 1 ]
ok $? "band: only the band's meridian springs stiffen (f_long=$bf, at most its 1/3; $(val "$wide" f_long) with the whole shell as the band)"
if command -v gnuplot >/dev/null; then
    [ -s $tmp/band.png ]; ok $? "band: picture= draws the end state"
else
    n=$((n + 1)); echo "ok $n - band: picture= draws the end state # SKIP gnuplot not installed"
fi
run_example osmotic '$2 > 1'; ok $? "volume feedback: prolate at p=0.06"
pe=$(val "$r" p_end)
[ -n "$pe" ] && [ "$(echo "$pe < 0.06 && $pe > 0" | bc)" = 1 ]; ok $? "its result line's p_end is the pressure it ended at, p V held (p_end=$pe, below p=0.06)"
# delay makes fewer springs switch than the sharp model 1 rule
d=$($AS examples/delayed.lua p=0.06 dt=1e-2 tmax=800 tau=20 | grep '^result')
m=$($AS scripts/model1.lua p=0.06 dt=1e-2 tmax=800 | grep '^result')
[ "$(echo "$(val "$d" f_long) < $(val "$m" f_long)" | bc)" = 1 ]; ok $? "a delay of 20 excites fewer springs than model 1 ($(val "$d" f_long) < $(val "$m" f_long))"
[ "$(val "$m" p_end)" = 0.06 ]; ok $? "model 1's p_end is its p (p_end=$(val "$m" p_end))"

# a pressure cycle (model 2): up to p_top and back, the run ends steady at
# p in model 2's state of the step to p (one branch here), and on the way
# down the area lags above the way up at the same p (the shape behind the
# pressure); plot= draws A against p from out=
c=$($AS examples/cycle.lua dt=1e-2 out=$tmp/cycle.csv plot=$tmp/cycle.png | grep '^result')
m2=$($AS scripts/model2.lua p=0.05 dt=1e-2 | grep '^result')
echo "# $c"
[ "$(val "$c" status)" = steady ] && [ "$(val "$c" p_end)" = 0.05 ] &&
    awk -v a="$(val "$c" A)" -v b="$(val "$m2" A)" 'BEGIN { exit !(a > 0 && (a - b) / b < 1e-3 && (b - a) / b < 1e-3) }'
ok $? "cycle: steady back at p_end=0.05, A=$(val "$c" A) as model 2's step to p=0.05 (A=$(val "$m2" A))"
lag=$(awk -F, 'NR > 2 && $1 > 1300 && $1 < 1900 && $2 >= 0.062 && !u { u = $3 } NR > 2 && $1 > 1900 && $2 <= 0.062 && !d { d = $3 }
    END { if (u > 0 && d > u * 1.01) print u, d }' $tmp/cycle.csv)
[ -n "$lag" ]; ok $? "cycle: at p=0.062 the area on the way down is above the way up (A up, down: $lag)"
if command -v gnuplot >/dev/null; then
    [ -s $tmp/cycle.png ]; ok $? "cycle: plot= draws A against p"
else
    n=$((n + 1)); echo "ok $n - cycle: plot= draws A against p # SKIP gnuplot not installed"
fi
# both branches (model 2): a staircase up 0.065, 0.07, 0.075 and down again,
# each step to its steady state; at p = 0.07 the way up is prolate, the way
# down still the inflated spheroid of 0.075 (hysteresis); out= holds the five
# steps, plot= draws them, one curve per branch
b=$($AS examples/branches.lua lo=0.065 hi=0.075 dp=0.005 out=$tmp/br.csv plot=$tmp/br.png)
echo "$b" | sed 's/^/# /'
up=$(echo "$b" | grep '^branch=up p=0.07 status=steady '); down=$(echo "$b" | grep '^branch=down p=0.07 status=steady ')
[ "$(echo "$b" | grep -c '^branch=.* status=steady ')" = 5 ] && [ -n "$up" ] && [ -n "$down" ] &&
    awk -v au="$(val "$up" A)" -v ru="$(val "$up" AR)" -v ad="$(val "$down" A)" -v rd="$(val "$down" AR)" \
        'BEGIN { exit !(ru > 1.2 && rd < 1 && ad > 3 * au) }'
ok $? "branches: at p=0.07 prolate on the way up (AR=$(val "$up" AR)), inflated on the way down (A=$(val "$down" A) > 3 x $(val "$up" A))"
[ "$(grep -c '^up,' $tmp/br.csv) $(grep -c '^down,' $tmp/br.csv)" = "3 2" ] && grep -q '^branch,p,status,t,A,AR,' $tmp/br.csv
ok $? "branches: out= holds the 3 steps up and 2 down, with its header"
if command -v gnuplot >/dev/null; then
    [ -s $tmp/br.png ]; ok $? "branches: plot= draws both branches"
else
    n=$((n + 1)); echo "ok $n - branches: plot= draws both branches # SKIP gnuplot not installed"
fi
# sweeps: identical results on 1 and 2 workers
for w in 1 2; do
    $AS scripts/sweep.lua script=scripts/passive.lua p=0.08,0.12 dt=1e-2 workers=$w out=$tmp/w$w.csv >/dev/null
done
nowall $tmp/w1.csv > $tmp/a; nowall $tmp/w2.csv > $tmp/b
[ -s $tmp/a ] && cmp -s $tmp/a $tmp/b; ok $? "sweep rows identical on 1 and 2 workers"
[ "$(wc -l < $tmp/w1.csv)" = 3 ]; ok $? "one CSV row per point"
# the job list, run as GNU parallel would, then merged
$AS scripts/sweep.lua script=scripts/passive.lua p=0.08,0.12 dt=1e-2 emit=parallel dir=$tmp/jobs > $tmp/jobs.txt
mkdir -p $tmp/jobs
if command -v parallel >/dev/null; then parallel -j 2 < $tmp/jobs.txt; else sh $tmp/jobs.txt; fi
$AS scripts/sweep.lua script=scripts/passive.lua p=0.08,0.12 dt=1e-2 merge=$tmp/jobs out=$tmp/merged.csv >/dev/null
nowall $tmp/merged.csv > $tmp/c
cmp -s $tmp/a $tmp/c; ok $? "job list + merge gives the same rows"
# the SLURM script's body with the task id set by hand
$AS scripts/sweep.lua script=scripts/passive.lua p=0.08,0.12 dt=1e-2 emit=slurm dir=$tmp/slurm >/dev/null
SLURM_ARRAY_TASK_ID=1 bash examples/slurm_sweep.sbatch $tmp/slurm && SLURM_ARRAY_TASK_ID=2 bash examples/slurm_sweep.sbatch $tmp/slurm
$AS scripts/sweep.lua script=scripts/passive.lua p=0.08,0.12 dt=1e-2 merge=$tmp/slurm out=$tmp/slurm.csv >/dev/null
nowall $tmp/slurm.csv > $tmp/d
cmp -s $tmp/a $tmp/d; ok $? "SLURM array tasks + merge give the same rows"
# a shared prepared state: made by the first point, loaded by the others, same rows
$AS scripts/sweep.lua script=scripts/model1.lua p=0.05,0.06 dt=1e-2 tmax=700 workers=2 out=$tmp/np.csv >/dev/null
$AS scripts/sweep.lua script=scripts/model1.lua p=0.05,0.06 dt=1e-2 tmax=700 workers=2 prep=$tmp/prep.ckpt out=$tmp/wp.csv >/dev/null
nowall $tmp/np.csv > $tmp/e; nowall $tmp/wp.csv > $tmp/f
[ -s $tmp/prep.ckpt ] && cmp -s $tmp/e $tmp/f; ok $? "sweep with prep=: the prepared state is saved once and gives the same rows"
# the model written out in the README runs as shown
awk '/^```lua$/{on=1; next} /^```$/{on=0} on' README.md > $tmp/readme_model.lua
r=$($AS $tmp/readme_model.lua p=0.05 dt=1e-2 tmax=700 | grep '^result')
echo "$r" | grep -q 'model=north'; ok $? "the README's model runs: $(echo "$r" | cut -d' ' -f2-4,9-12)"
echo "1..$n"
