#!/bin/sh
# make install / make uninstall. The folders come from the Makefile through
# the environment (AS_*), never through a shell command line, so a name is
# never split or run; each is quoted here.
#   install:   the program, the library and headers, the man page, the Lua
#              library, the scripts and examples, the pkg-config file
#   uninstall: exactly the files install writes, then the folders of its
#              own that are left empty; nothing else, however the folders
#              are named (a user's file in share/activeshell stays)
set -e
what=$1
die() { echo "make $what: $*" >&2; exit 1; }
nl='
'
for v in AS_PREFIX AS_BINDIR AS_LIBDIR AS_INCLUDEDIR AS_MAN1DIR AS_DATADIR; do
    eval "d=\${$v}"
    [ -n "$d" ] || die "${v#AS_} is empty"
    case "$d" in
    /*) ;;
    *) die "${v#AS_} must be an absolute path (got '$d')" ;;
    esac
    # the pkg-config file and the program's own search take these names
    # as words: a space, quote or backslash would be cut there
    case "$d" in
    *[[:space:]\"\'\\\$\`#]*) die "${v#AS_} '$d' holds a space, a quote, a backslash, \$, \` or # (pkg-config cannot name it)" ;;
    esac
done
case "$AS_DESTDIR" in
*"$nl"*) die "DESTDIR holds a line break" ;;
"" | /*) ;;
*) die "DESTDIR must be empty or an absolute path (got '$AS_DESTDIR')" ;;
esac
# the program finds its Lua library in ../share/activeshell beside its own
# folder (src/app/main.c): another data folder would leave it without one
# (the names compared without trailing slashes or /. , and // as /)
trim() { p=$(printf '%s' "$1" | sed 's|//*|/|g'); while :; do case "$p" in */ | */.) p=${p%/}; p=${p%/.} ;; *) break ;; esac; done; printf '%s' "$p"; }
bin=$(trim "$AS_BINDIR")
want="${bin%/*}/share/activeshell"
[ "$(trim "$AS_DATADIR")" = "$want" ] ||
    die "ASDATADIR must be $want, where the program in $AS_BINDIR looks for its Lua library (got '$AS_DATADIR')"
D=$AS_DESTDIR
headers="activeshell.h activeshell_ode.h as_stability.h as_axial.h"
# the files of the scripts and examples, relative to their folders
tree() { (cd "$1" && find . -type f | sed 's|^\./||'); }

case "$what" in
install)
    install -d "$D$AS_BINDIR" "$D$AS_LIBDIR/pkgconfig" "$D$AS_INCLUDEDIR" "$D$AS_MAN1DIR" \
        "$D$AS_DATADIR/lua/activeshell" "$D$AS_DATADIR/scripts" "$D$AS_DATADIR/examples"
    install -m 755 activeshell "$D$AS_BINDIR/activeshell"
    install -m 644 "$AS_BUILD/libactiveshell.a" "$D$AS_LIBDIR/libactiveshell.a"
    for h in $headers; do install -m 644 "include/$h" "$D$AS_INCLUDEDIR/$h"; done
    install -m 644 man/activeshell.1 "$D$AS_MAN1DIR/activeshell.1"
    install -m 644 lua/activeshell/*.lua "$D$AS_DATADIR/lua/activeshell/"
    cp -R scripts/. "$D$AS_DATADIR/scripts/"
    if [ -d examples ]; then cp -R examples/. "$D$AS_DATADIR/examples/"; fi
    # the values put in by awk from the environment, as plain text (no sed
    # pattern, no gsub replacement in which & or \ would mean something)
    awk 'function put(line, key, val,   i) {
             while ((i = index(line, key)) > 0) line = substr(line, 1, i - 1) val substr(line, i + length(key))
             return line }
         { l = put($0, "@PREFIX@", ENVIRON["AS_PREFIX"]); l = put(l, "@LIBDIR@", ENVIRON["AS_LIBDIR"])
           l = put(l, "@INCLUDEDIR@", ENVIRON["AS_INCLUDEDIR"]); l = put(l, "@VERSION@", ENVIRON["AS_VER"])
           l = put(l, "@OPENMP@", ENVIRON["AS_OPENMP"]); print put(l, "@LAPACK@", ENVIRON["AS_LAPACK"]) }' \
        tools/activeshell.pc.in > "$D$AS_LIBDIR/pkgconfig/activeshell.pc"
    ;;
uninstall)
    rm -f "$D$AS_BINDIR/activeshell" "$D$AS_LIBDIR/libactiveshell.a" "$D$AS_MAN1DIR/activeshell.1" \
        "$D$AS_LIBDIR/pkgconfig/activeshell.pc"
    for h in $headers; do rm -f "$D$AS_INCLUDEDIR/$h"; done
    for f in lua/activeshell/*.lua; do rm -f "$D$AS_DATADIR/$f"; done
    tree scripts | while IFS= read -r f; do rm -f "$D$AS_DATADIR/scripts/$f"; done
    [ -d examples ] && tree examples | while IFS= read -r f; do rm -f "$D$AS_DATADIR/examples/$f"; done
    # the folders install made, by name, deepest first, where nothing is
    # left (an empty folder of yours beside them stays)
    {
        echo lua/activeshell; echo lua
        for sub in scripts examples; do
            [ -d "$sub" ] && (cd "$sub" && find . -type d | sed 's|^\./||; s|^\.$||') | while IFS= read -r d; do
                echo "$sub${d:+/$d}"
            done
        done
    } | awk '{ print length($0) "\t" $0 }' | sort -rn | cut -f2- | while IFS= read -r d; do
        [ -d "$D$AS_DATADIR/$d" ] && [ ! -L "$D$AS_DATADIR/$d" ] && rmdir "$D$AS_DATADIR/$d" 2>/dev/null || true
    done
    [ -d "$D$AS_DATADIR" ] && [ ! -L "$D$AS_DATADIR" ] && rmdir "$D$AS_DATADIR" 2>/dev/null || true
    ;;
*) die "install.sh install|uninstall" ;;
esac
