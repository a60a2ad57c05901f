#!/bin/sh
# The build on a fresh machine: the Makefile installs the system packages
# (deps) and must read pkg-config only after they are there, with -j too.
# Simulated: a pkg-config that knows nothing until a slow fake deps has run.
n=0; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
real=$(command -v pkg-config) || { echo "ok 1 - build order # SKIP no pkg-config"; echo "1..1"; exit 0; }
mkdir -p "$tmp/bin"
cat > "$tmp/bin/pkg-config" <<SH
#!/bin/sh
[ -e "$tmp/installed" ] || exit 1
exec "$real" "\$@"
SH
cat > "$tmp/deps" <<SH
#!/bin/sh
sleep 1; touch "$tmp/installed"
SH
chmod +x "$tmp/bin/pkg-config" "$tmp/deps"
B=$tmp/build
# a Lua-side and a core object, in parallel, from an empty build folder
PATH="$tmp/bin:$PATH" make -j2 --no-print-directory BUILD="$B" DEPS_SH="$tmp/deps" \
    "$B/lua_files.o" "$B/chunks.o" "$B/grid.o" >"$tmp/log" 2>&1
rc=$?
ok $rc "make -j2 from an empty build folder compiles after deps (pkg-config missing until then)"
[ $rc -ne 0 ] && sed 's/^/#   /' "$tmp/log" | tail -8
ok "$(grep -q 'lua5.4' "$tmp/log"; echo $?)" "the compile line carries pkg-config's flags read after deps"
# the link flags, read the same way (make -n prints the program's link line)
line=$(PATH="$tmp/bin:$PATH" make -n --no-print-directory BUILD="$B" DEPS_SH="$tmp/deps" activeshell 2>&1 | grep -e '-o activeshell')
ok "$(echo "$line" | grep -q -e '-llua5.4'; echo $?)" "the link line has pkg-config's libraries"
# changed flags rebuild (an object built without OpenMP stayed in a
# program with it); unchanged ones do not
F=$tmp/flags-build
c() { make --no-print-directory BUILD="$F" "$@" "$F/grid.o" "$F/pole.o" 2>&1 | grep -c 'grid\.c'; }
first=$(c); again=$(c); other=$(c CFLAGS=-O1); same=$(c CFLAGS=-O1); back=$(c); par=$(c -j2); par2=$(c -j2)
[ "$first$again$other$same$back$par$par2" = 1010100 ]
ok $? "an object is built again when the flags change, and only then, with -j2 too (compiles: $first $again $other $same $back $par $par2)"
# the stamp compared as words: a line break more (as some runs read it
# back) is no change
printf '%s\n\n' "$(cat "$F/flags")" > "$F/flags.2" && mv "$F/flags.2" "$F/flags" && touch -d 2000-01-01 "$F/flags"
k=$(c); ok "$([ "$k" = 0 ]; echo $?)" "a stamp read back with a line break more is no change ($k compiles)"
# and the whole build, made by make test just before: nothing to do, with
# -j2 too (the stamp read back with its line break rebuilt all 49)
if [ -x ./activeshell ] && [ -f build/flags ]; then
    k=$(make -j2 --no-print-directory activeshell 2>&1 | grep -c '^cc\|^clang\|^gcc')
    ok "$([ "$k" = 0 ]; echo $?)" "make -j2 after a build compiles nothing ($k commands)"
    # make -n says the same (it listed every compile: the stamp's recipe
    # ran each time, and -n takes a recipe run for a change)
    k=$(make -n --no-print-directory activeshell 2>&1 | grep -c '^cc\|^clang\|^gcc\|^ar ')
    ok "$([ "$k" = 0 ]; echo $?)" "make -n after a build lists nothing to compile or archive ($k commands)"
fi
echo "1..$n"
