#!/bin/sh
# The work-precision chart's smoke test (quick=true, about 10 s): both
# scenes run, the CSV keeps its columns, a diverged run leaves no errors,
# and the charts are drawn (where gnuplot is installed).
n=0; AS=./activeshell; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
$AS scripts/chart_work_precision.lua quick=true out=$tmp > $tmp/log 2>&1; rc=$?
[ "$rc" = 0 ]; ok $? "quick=true runs (exit $rc)"
tail -3 $tmp/log | sed 's/^/# /' | cut -c1-160
csv=$tmp/work_precision.csv
head -1 $csv | grep -q '^method,locate,mark,dt,rtol,status,cpu_s,force_evals,steps,events,t_steady,err_transient,steady_A,err_steady_A,steady_AR,err_steady_AR,k_diff,scene,p,'
ok $? "CSV columns: the earlier ones in their order, then scene and p"
col() { head -1 $csv | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
sc=$(col scene); st=$(col status); et=$(col err_transient)
for s in model1 model3; do
    k=$(awk -F, -v c=$sc -v s=$s -v st=$st -v et=$et 'NR>1 && $c==s && $st=="steady" && $et>0' $csv | wc -l)
    [ "$k" -ge 20 ]; ok $? "scene $s: $k steady runs with a transient error"
done
bad=$(awk -F, -v st=$st -v et=$et 'NR>1 && $st!="steady" && $et!=""' $csv | wc -l)
[ "$bad" = 0 ]; ok $? "runs that did not reach the steady state have no errors"
if command -v gnuplot >/dev/null; then
    for f in work_precision.png work_precision.svg error_vs_dt.png error_vs_dt.svg; do
        [ -s $tmp/$f ]; ok $? "drawn: $f"
    done
    $AS scripts/chart_work_precision.lua replot=true out=$tmp > $tmp/log2 2>&1
    ok $? "replot=true redraws from the CSV"
fi
echo "1..$n"
