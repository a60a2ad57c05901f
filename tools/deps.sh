#!/bin/sh
# Makes sure the Debian packages named on the command line are installed:
# installs them with apt-get when running as root, otherwise names them.
# --optional: packages that only some tests use (their tests say SKIP
# without them); a user who cannot install them is told, not stopped.
optional=""
[ "$1" = --optional ] && { optional=1; shift; }
missing=""
for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "deps: installing$missing"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing) >/dev/null && exit 0
    echo "deps: apt-get install$missing failed${optional:+ (the tests that use them are skipped)}" >&2
    [ -n "$optional" ] && exit 0
elif [ -n "$optional" ]; then
    echo "deps: not installed:$missing (the tests that use them are skipped; run: sudo apt-get install$missing)" >&2
    exit 0
else
    echo "deps: missing Debian packages:$missing (run: sudo apt-get install$missing)" >&2
fi
exit 1
