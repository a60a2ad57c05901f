#!/bin/sh
# The C writers and reader outside the Lua library's util (issue 12, class
# 3): VTK snapshots and the raw checkpoint loader. A device is written
# through and stays a device, a FIFO is refused before any open (never
# blocks), a full disk is one line naming the path and no partial file.
n=0; AS=${AS:-./activeshell}; tmp=$(mktemp -d)
cleanup() { [ -n "$mnt" ] && umount "$tmp/full" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
mkfifo "$tmp/fifo"
$AS -e 's = shell.globe{} s:write_vtk("/dev/full")' 2>"$tmp/err"; rc=$?
[ $rc -ne 0 ] && [ "$(wc -l < "$tmp/err")" -eq 1 ] && grep -q "/dev/full': No space left" "$tmp/err"
ok $? "write_vtk to /dev/full: one line naming it, exit $rc"
$AS -e 's = shell.globe{} s:write_vtk("/dev/null", {faces = false}) s:write_vtk("'"$tmp"'/x.vtp", {faces = "/dev/null"})' && [ -c /dev/null ] && [ -s "$tmp/x.vtp" ]
ok $? "write_vtk to /dev/null: written through, still a device"
timeout 10 $AS -e 's = shell.globe{} s:write_vtk("'"$tmp/fifo"'")' 2>"$tmp/err"; rc=$?
[ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "a FIFO" "$tmp/err" && [ -p "$tmp/fifo" ]
ok $? "write_vtk to a FIFO: refused at once, the FIFO untouched"
timeout 10 $AS -e 'require("activeshell.core").load("'"$tmp/fifo"'")' 2>"$tmp/err"; rc=$?
[ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "a FIFO" "$tmp/err"
ok $? "core.load of a FIFO: refused before the open (no blocking)"
timeout 10 $AS -e 'require("activeshell.core").load("'"$tmp"'")' 2>"$tmp/err"; rc=$?
[ $rc -ne 0 ] && grep -q "a directory" "$tmp/err"; ok $? "core.load of a folder: refused"
$AS -e 's = shell.globe{} s:export("/dev/full")' 2>"$tmp/err"; rc=$?
[ $rc -ne 0 ] && [ -c /dev/full ] && grep -q "/dev/full': No space left" "$tmp/err"
ok $? "export to /dev/full: one line, the device stays a device"
timeout 10 $AS -e 's = shell.globe{} s:export("'"$tmp/fifo"'")' 2>"$tmp/err"; rc=$?
[ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "a FIFO" "$tmp/err" && [ -p "$tmp/fifo" ]
ok $? "export to a FIFO: refused at once, the FIFO untouched"
mkdir "$tmp/full"
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=64k none "$tmp/full" 2>/dev/null; then
    mnt=1
    $AS -e 's = shell.globe{} s:write_vtk("'"$tmp/full"'/x.vtp", {format = "ascii"})' 2>"$tmp/err"; rc=$?
    [ $rc -ne 0 ] && grep -q "No space left" "$tmp/err" && [ -z "$(ls -A "$tmp/full")" ]
    ok $? "write_vtk on a full disk: one line, no file and no .tmp left"
else
    echo "ok $((n = n + 1)) - write_vtk on a full disk # SKIP needs root to mount a small tmpfs"
fi
echo "1..$n"
