#!/bin/sh
# The source tree's layers (docs/architecture.md): each file uses only its
# own layer and those below it (core < numerics < run < io < lua < app),
# by the functions it calls and the headers it includes; no file-level
# cycle; no core/numerics/run/io file sees Lua; the program (src/app)
# sees the core through the public header only.
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
cd "$(dirname "$0")/.." || exit 1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
rank() { case $1 in core) echo 1 ;; numerics) echo 2 ;; run) echo 3 ;; io) echo 4 ;; lua) echo 5 ;; app) echo 6 ;; esac; }

# which file defines each as_ function (a definition starts a line, ends with '{' soon after)
for f in src/*/*.c; do
    awk -v f="$f" '/^[a-zA-Z][^;(]*[ *]as_[a-zA-Z0-9_]+\(/ && !/;/ { line = $0; sub(/\(.*/, "", line); n = split(line, w, /[ *]+/); print w[n], f }' "$f"
done | sort -u > "$tmp/defs"
# calls: each file's as_ identifiers defined in another file
: > "$tmp/edges"
for f in src/*/*.c; do
    # comments out (the compiler's own stripper, no includes expanded)
    ${CC:-cc} -fpreprocessed -dD -E -P "$f" 2>/dev/null | grep -o 'as_[a-zA-Z0-9_]*' | sort -u > "$tmp/ids"
    awk -v f="$f" 'NR == FNR { want[$1] = 1; next } ($1 in want) && $2 != f { print f, $2 }' "$tmp/ids" "$tmp/defs" >> "$tmp/edges"
done
sort -u "$tmp/edges" -o "$tmp/edges"
up=$(while read -r a b; do
    la=$(echo "$a" | cut -d/ -f2); lb=$(echo "$b" | cut -d/ -f2)
    [ "$(rank "$lb")" -gt "$(rank "$la")" ] && echo "$a -> $b"
done < "$tmp/edges")
[ -z "$up" ]; ok $? "no call goes up a layer${up:+: $(echo $up)}"
# cycles: repeatedly drop files that call nothing left; what remains is cyclic
cp "$tmp/edges" "$tmp/e"
while :; do
    cut -d' ' -f1 "$tmp/e" | sort -u > "$tmp/callers"
    awk 'NR == FNR { c[$1] = 1; next } ($2 in c)' "$tmp/callers" "$tmp/e" > "$tmp/e2"
    if cmp -s "$tmp/e" "$tmp/e2"; then break; fi
    mv "$tmp/e2" "$tmp/e"
done
[ ! -s "$tmp/e" ]; ok $? "no file-level cycle in src/$( [ -s "$tmp/e" ] && echo ": $(cat "$tmp/e" | tr '\n' ' ')")"
lua=$(grep -l '#include [<"]\(lua\|lauxlib\|lualib\|lua_shell\)' src/core/* src/numerics/* src/run/* src/io/* 2>/dev/null)
[ -z "$lua" ]; ok $? "no core, numerics, run or io file includes a Lua header${lua:+: $lua}"
priv=$(grep -l '#include "internal.h"' src/app/* 2>/dev/null)
[ -z "$priv" ]; ok $? "src/app reaches the core only through include/activeshell.h${priv:+: $priv}"
pub=$(grep -n '^struct as_shell {\|^struct as_callback {' include/*.h)
[ -z "$pub" ]; ok $? "the shell and callback structs are private (include/ has handles only)"
[ "$(wc -l < "$tmp/defs")" -gt 100 ]; ok $? "the check sees the core's functions ($(wc -l < "$tmp/defs") definitions)"
echo "1..$n"
