#!/bin/sh
# make install / uninstall into temporary prefixes: the installed program
# runs from elsewhere without LUA_PATH, the C core builds against the
# installed header and library through pkg-config, and uninstall leaves
# no file behind.
n=0; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
skip() { n=$((n + 1)); echo "ok $n - $1 # SKIP $2"; }
top=$(pwd)
P=$tmp/prefix

make -s install PREFIX="$P" >"$tmp/log" 2>&1
rc=$?
ok $rc "make install PREFIX=$P"
if [ $rc -ne 0 ]; then sed 's/^/#   /' "$tmp/log" | tail -20; echo "1..$n"; exit 1; fi
missing=""
for f in bin/activeshell lib/libactiveshell.a include/activeshell.h lib/pkgconfig/activeshell.pc \
         share/man/man1/activeshell.1 share/activeshell/lua/activeshell/init.lua \
         share/activeshell/scripts/model1.lua share/activeshell/examples; do
    [ -e "$P/$f" ] || missing="$missing $f"
done
ok "$([ -z "$missing" ]; echo $?)" "installed files present${missing:+ (missing:$missing)}"
nlua=$(ls lua/activeshell/*.lua | wc -l); ilua=$(ls "$P"/share/activeshell/lua/activeshell/*.lua | wc -l)
ok "$([ "$nlua" -eq "$ilua" ]; echo $?)" "every Lua module installed ($ilua of $nlua)"
[ -x "$P/bin/activeshell" ]
ok $? "installed program is executable"

# run from another folder, no LUA_PATH, no build tree in reach
out=$(cd "$tmp" && env -u LUA_PATH -u LUA_PATH_5_4 "$P/bin/activeshell" -e 'print(shell.globe{}:area())' 2>&1)
ok "$(echo "$out" | grep -Eq '^10[01][0-9]\.[0-9]+$'; echo $?)" "installed program runs a chunk from another folder: A = $out"
where=$(cd "$tmp" && env -u LUA_PATH -u LUA_PATH_5_4 "$P/bin/activeshell" -e 'print(package.searchpath("activeshell", package.path))' 2>&1)
where=$(readlink -f "$where")
ok "$(case "$where" in "$(readlink -f "$P")"/share/activeshell/lua/*) echo 0;; *) echo 1;; esac)" "modules come from the installed share folder: $where"
cat > "$tmp/tiny.lua" <<'LUA'
local s = shell.globe { dt = 1e-2 }
s.pressure = 0.05
local ser = shell.vtk.series(s, "snap", 0.25)
s:run { tmax = 0.5, steady = false }
print(#ser.files, s.t)
LUA
out=$(cd "$tmp" && "$P/bin/activeshell" tiny.lua 2>&1)
ok "$(echo "$out" | grep -Eq '^3[[:space:]]+0\.5' && [ -s "$tmp/snap.pvd" ]; echo $?)" "installed program runs a script (VTK series): $out"
out=$(cd "$tmp" && "$P/bin/activeshell" "$P/share/activeshell/scripts/model1.lua" --help 2>&1)
ok "$(echo "$out" | grep -q 'usage'; echo $?)" "an installed bundled script answers --help"
v=$("$P/bin/activeshell" --version | awk '{print $2}')
grep -q "^\.TH ACTIVESHELL 1 .*\"activeshell $v\"" "$P/share/man/man1/activeshell.1"
ok $? "man page names version $v"
if command -v man >/dev/null 2>&1; then
    MANWIDTH=80 man -l "$P/share/man/man1/activeshell.1" 2>"$tmp/manerr" | grep -q 'EXIT STATUS' && [ ! -s "$tmp/manerr" ]
    ok $? "man page renders without warnings"
else skip "man page renders" "no man"; fi

# the C core through pkg-config
if command -v pkg-config >/dev/null 2>&1; then
    cat > "$tmp/prog.c" <<'C'
#include <activeshell.h>
#include <stdio.h>
int main(void)
{
    char err[256];
    as_shell *s;
    as_globe_def d = as_default_globe();
    if (as_globe(&s, &d, err, sizeof err) != AS_OK) return 1;
    as_set_pressure(s, 0.1);
    if (as_step(s) != AS_OK || as_step_count(s) != 1) return 2;
    printf("%d %d %.1f\n", as_vertex_count(s), as_spring_count(s), as_area(s));
    int rc = as_write_vtp(s, "c.vtp");
    as_free(s);
    return rc;
}
C
    # a static library: its OpenMP runtime and -lm come with --static (Libs.private)
    flags=$(PKG_CONFIG_PATH=$P/lib/pkgconfig pkg-config --static --cflags --libs activeshell)
    ok $? "pkg-config --static finds activeshell: $flags"
    plain=$(PKG_CONFIG_PATH=$P/lib/pkgconfig pkg-config --libs activeshell)
    priv=$(sed -n 's/^Libs.private: *//p' "$P/lib/pkgconfig/activeshell.pc")
    case "$plain" in *openmp*) false ;; *) echo "$priv" | grep -q -- '-lm' ;; esac
    ok $? "-fopenmp and -lm in Libs.private, not in Libs ($plain | $priv)"
    (cd "$tmp" && ${CC:-cc} -std=c11 -o prog prog.c $flags) >"$tmp/cc.log" 2>&1
    ok $? "a C program compiles and links against the installed core"
    [ -s "$tmp/cc.log" ] && sed 's/^/#   /' "$tmp/cc.log"
    out=$(cd "$tmp" && ./prog)
    ok "$(echo "$out" | grep -Eq '^394 812 100[0-9]\.[0-9]$' && [ -s "$tmp/c.vtp" ]; echo $?)" "it runs (nv ns A, and writes a .vtp): $out"
    # and from C++: the headers declare C names (extern "C")
    if command -v g++ >/dev/null 2>&1; then
        cp "$tmp/prog.c" "$tmp/prog.cc"
        (cd "$tmp" && g++ -o progxx prog.cc $flags && ./progxx) >"$tmp/cxx.log" 2>&1
        ok $? "a C++ program links against the installed core and runs ($(tail -1 "$tmp/cxx.log"))"
    else skip "a C++ program" "no g++"; fi
    printf '#include <activeshell.h>\nint f(as_shell *s) { return s->nv; }\n' > "$tmp/peek.c"
    ! (cd "$tmp" && ${CC:-cc} -std=c11 -c peek.c $flags) >/dev/null 2>&1
    ok $? "the shell is opaque: a program cannot read its fields"
else
    skip "pkg-config" "no pkg-config"; skip "Libs.private" "no pkg-config"; skip "C program" "no pkg-config"; skip "it runs" "no pkg-config"
fi

make -s uninstall PREFIX="$P" >"$tmp/log" 2>&1
ok $? "make uninstall"
left=$(find "$P" ! -type d | sed "s|^$P/||")
ok "$([ -z "$left" ] && [ ! -e "$P/share/activeshell" ]; echo $?)" "uninstall leaves no file${left:+ (left: $(echo $left))}"

# DESTDIR: staged under DESTDIR, files name the final PREFIX
D=$tmp/stage
make -s install DESTDIR="$D" PREFIX=/opt/as >"$tmp/log" 2>&1 && [ -x "$D/opt/as/bin/activeshell" ] &&
    grep -q '^prefix=/opt/as$' "$D/opt/as/lib/pkgconfig/activeshell.pc"
ok $? "DESTDIR staging; the pkg-config file names the final prefix"
out=$(cd "$tmp" && "$D/opt/as/bin/activeshell" -e 'print(shell.globe{}.nv)' 2>&1)
ok "$([ "$out" = 394 ]; echo $?)" "a staged (moved) tree still finds its modules"
make -s uninstall DESTDIR="$D" PREFIX=/opt/as >"$tmp/log" 2>&1
left=$(find "$D" ! -type d)
ok "$([ -z "$left" ]; echo $?)" "uninstall with DESTDIR leaves no file"

# hostile folder names: never split, never run, never a removal outside
H=$tmp/hostile; mkdir -p "$H/work/q/share/activeshell"; touch "$H/p" "$H/work/q/share/activeshell/data"
(cd "$H/work" && make -s -f "$top/Makefile" -C "$top" install PREFIX="$H/p q") >"$tmp/log" 2>&1; rc=$?
[ $rc -ne 0 ] && grep -q "PREFIX '$H/p q' holds a space" "$tmp/log" && [ ! -e "$top/q" ] && [ -f "$H/p" ]
ok $? "PREFIX with a space is refused in one line, nothing made ($(head -1 "$tmp/log"))"
(cd "$H/work" && make -s -C "$top" uninstall PREFIX="$H/p q") >"$tmp/log" 2>&1
[ -f "$H/p" ] && [ -f "$H/work/q/share/activeshell/data" ] && [ ! -e "$top/q" ]
ok $? "uninstall with such a PREFIX removes nothing (the file $H/p and ./q/share/activeshell stay)"
make -s install PREFIX="$H/a&b|c" >"$tmp/log" 2>&1 && grep -qxF "prefix=$H/a&b|c" "$H/a&b|c/lib/pkgconfig/activeshell.pc" &&
    [ ! -e "$top/b" ] && [ ! -e "$top/c" ]
ok $? "PREFIX with & and | installs there, named as it is in the pkg-config file"
echo "a user's notes" > "$H/a&b|c/share/activeshell/notes.txt"
make -s uninstall PREFIX="$H/a&b|c" >"$tmp/log" 2>&1
left=$(cd "$H/a&b|c" && find . -type f)
ok "$([ "$left" = ./share/activeshell/notes.txt ]; echo $?)" "uninstall removes only what install wrote: a user's file in share/activeshell stays (left: $left)"
# uninstall removes the folders install made, never a folder of yours
U=$tmp/u; mkdir -p "$U/share/activeshell/scripts/project/results" "$U/share/activeshell/examples/todo" "$U/share/activeshell/lua/plugins"
make -s uninstall PREFIX="$U" >"$tmp/log" 2>&1
[ -d "$U/share/activeshell/scripts/project/results" ] && [ -d "$U/share/activeshell/examples/todo" ] && [ -d "$U/share/activeshell/lua/plugins" ]
ok $? "uninstall where nothing was installed leaves your empty folders in share/activeshell"
bad=0
for v in "PREFIX=$tmp/h#x" "DESTDIR=rel" "DESTDIR=-x" "ASDATADIR=$tmp/data"; do
    make -s install PREFIX="$tmp/q" "$v" >"$tmp/log" 2>&1 && bad=$((bad + 1))
    [ "$(wc -l < "$tmp/log")" -le 2 ] && grep -q "^make install: " "$tmp/log" || bad=$((bad + 1))
done
[ $bad = 0 ] && [ ! -e "$tmp/q" ] && [ ! -e "$top/rel" ] && [ ! -e "$tmp/data" ]
ok $? "a # in PREFIX, a relative or dash DESTDIR, an ASDATADIR the program would not find: refused in one line, nothing made"
# BINDIR spelled with a trailing // or /. is the same folder
B2=$tmp/b2
make -s install PREFIX="$B2" BINDIR="$B2/bin//." >"$tmp/log" 2>&1 && out=$(cd "$tmp" && "$B2/bin/activeshell" -e 'io.write(7)' 2>&1)
ok "$([ "$out" = 7 ]; echo $?)" "BINDIR=PREFIX/bin//. installs a program that finds its library ($(head -1 "$tmp/log")$out)"
make -s uninstall PREFIX="$B2" BINDIR="$B2/bin//." >/dev/null 2>&1
cd "$top" || exit 1
echo "1..$n"
