#!/bin/sh
# The restart fuzzer (tests/fuzz_resume.lua) in make test: one fixed seed
# of a few cases (make fuzz-resume runs many), and its oracle on programs
# that break the promise: one that answers nothing, and one whose resumed
# runs print another hash.
n=0; AS=${AS:-./activeshell}; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
$AS tests/fuzz_resume.lua seed=25 n=3 as=$AS > $tmp/out 2>&1; rc=$?
[ $rc = 0 ] && grep -q "seed 25, 3 cases (3 compared, .*), 0 failed" $tmp/out
ok $? "seed 25, 3 cases: each resumed run's result line but wall_s and its out= rows the uninterrupted run's (rc=$rc): $(tail -1 $tmp/out)"
$AS tests/fuzz_resume.lua seed=2 n=2 kind=script as=true > $tmp/out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "seed 2, 2 cases .*, 2 failed" $tmp/out
ok $? "the oracle fails a program that answers nothing (rc=$rc): $(tail -1 $tmp/out)"
# (a resumed run's hash changed in its last digit)
cat > $tmp/wrong <<EOS
#!/bin/sh
case "\$*" in *resume=*) "$PWD/activeshell" "\$@" > "$tmp/o.\$\$"; rc=\$?; sed 's/\\(hash=[0-9a-f]*\\)[0-9a-f]/\\1x/' "$tmp/o.\$\$"; rm -f "$tmp/o.\$\$"; exit \$rc ;; esac
exec "$PWD/activeshell" "\$@"
EOS
chmod +x $tmp/wrong
$AS tests/fuzz_resume.lua seed=25 n=3 kind=script only=tmax as=$tmp/wrong keep=$tmp/kept > $tmp/out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "3 failed" $tmp/out && grep -q "the continued run's result line: hash=" $tmp/out && [ -n "$(ls $tmp/kept)" ]
ok $? "the oracle fails a program whose resumed runs print another hash, and keeps the cases (rc=$rc): $(tail -1 $tmp/out)"
# (a resumed run's out= with a row of the first part's dropped)
cat > $tmp/drop <<EOS
#!/bin/sh
case "\$*" in *resume=*) "$PWD/activeshell" "\$@"; rc=\$?; [ -f o.csv ] && sed -i 9d o.csv; exit \$rc ;; esac
exec "$PWD/activeshell" "\$@"
EOS
chmod +x $tmp/drop
$AS tests/fuzz_resume.lua seed=2 n=3 kind=script script=model1 only=tmax as=$tmp/drop > $tmp/out 2>&1; rc=$?
[ $rc = 1 ] && grep -q "out=: line 9 is" $tmp/out
ok $? "the oracle fails a program whose resumed runs lose a row of out= (rc=$rc): $(tail -1 $tmp/out)"
echo "1..$n"
