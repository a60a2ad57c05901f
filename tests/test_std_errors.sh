#!/bin/sh
# Lua's own standard functions given a wrong argument at a script's line
# (src/lua/lua_std_errors.c): one line naming the script's line, Lua's
# wording, no traceback, and the documented status (docs/lua-api.md, Exit
# status and errors): 2 for a wrong argument (Lua's "bad argument", and
# every error of the base, string, table, math, utf8 and os functions), 1
# for the io and coroutine functions' other errors (a file's, a
# coroutine's state). error(), assert() and a Lua runtime error keep their
# traceback and exit 1; a script's pcall still gets Lua's string. The
# functions are walked (the base library, string, table, math, utf8, os,
# io, coroutine, a file's methods), each called with 8 wrong values in its
# first argument; each call that raises is run as its own script, and
# again inside coroutine.wrap (the same line and status; a pcall there,
# of a wrap, and resume's result still get Lua's string).
# AS=./activeshell-san runs it under the sanitizers.
n=0; AS=${AS:-./activeshell}; tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
case $AS in /*) ;; *) AS=$PWD/$AS ;; esac
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# runs CODE as line 2 of a script in $tmp (its side effects stay there)
run() { printf 'local _ = 1\n%s\n' "$1" > $tmp/w/s.lua; (cd $tmp/w && timeout 20 "$AS" s.lua < /dev/null > out 2> err); }
mkdir $tmp/w
# the walk: "status<TAB>call" for each function and wrong value whose call
# the function itself refuses (its own error, not error's), and the status
# the documentation gives its class
cat > $tmp/walk.lua <<'LUA'
local skip = { error = 1, assert = 1, require = 1, load = 1, loadfile = 1, dofile = 1, print = 1, ["os.exit"] = 1,
  ["os.execute"] = 1, ["os.tmpname"] = 1, ["coroutine.resume"] = 1, ["coroutine.wrap"] = 1, ["coroutine.close"] = 1,
  ["io.read"] = 1, ["io.lines"] = 1, ["io.popen"] = 1, pcall = 1, xpcall = 1, collectgarbage = 1 }
local values = { "", "nil", "{}", "true", "print", "-1", "1e10", "io.stdout" }
local libs = { _G = 2, string = 2, table = 2, math = 2, utf8 = 2, os = 2, io = 1, coroutine = 1 }
local names = {}
for lib in pairs(libs) do
  for k, f in pairs(_G[lib]) do
    local name = lib == "_G" and k or lib .. "." .. k
    if type(f) == "function" and not skip[name] and not debug.getinfo(f, "S").source:find("^@") then
      names[#names + 1] = { name, f, libs[lib] }
    end
  end
end
for _, m in ipairs { "read", "write", "lines", "seek", "setvbuf", "flush", "close" } do
  names[#names + 1] = { "io.stderr:" .. m, function(...) return io.stderr[m](io.stderr, ...) end, 1, io.stderr[m] }
end
table.sort(names, function(a, b) return a[1] < b[1] end)
for _, e in ipairs(names) do
  local name, f, st, own = e[1], e[2], e[3], e[4] or e[2]
  for _, v in ipairs(values) do
    local by_itself
    local ok, msg = xpcall(f, function(m) by_itself = debug.getinfo(2, "f").func == own return m end,
      load("return " .. (v == "" and "nil" or v))())
    if v == "" then ok, msg = xpcall(f, function(m) by_itself = debug.getinfo(2, "f").func == own return m end) end
    if not ok and by_itself and type(msg) == "string" then
      local status = (msg:find("bad argument #", 1, true) or msg:find("on bad self", 1, true)) and 2 or st
      local call = name:find(":", 1, true) and name .. "(" .. v .. ")" or name .. "(" .. v .. ")"
      io.write(status, "\t", call, "\n")
      break
    end
  end
end
LUA
$AS $tmp/walk.lua > $tmp/calls || echo "not ok - the walk failed"
count=$(wc -l < $tmp/calls)
[ "$count" -ge 90 ]; ok $? "the walk found $count standard functions that refuse a wrong value (at least 90)"
bad=0; badlist=""
while IFS="$(printf '\t')" read -r want call; do
    run "$call"; rc=$?
    lines=$(wc -l < $tmp/w/err)
    if [ $rc != "$want" ] || [ "$lines" != 1 ] || ! grep -q '^activeshell: s.lua:2: ' $tmp/w/err || grep -Eq 'traceback|Sanitizer|runtime error' $tmp/w/err; then
        bad=$((bad + 1)); [ $bad -le 5 ] && badlist="$badlist [$call: rc=$rc want $want, $lines lines: $(head -c 200 $tmp/w/err)]"
    fi
done < $tmp/calls
[ $bad = 0 ]; ok $? "each of the $count calls: one line at the script's line, no traceback, the documented status ($bad failed)$badlist"
# the same calls inside a coroutine: its error reaches the resumer (wrap
# raises it) as Lua's string, and the program still knows it by the
# coroutine's stack as the resume saw it (src/app/coroutines.c)
bad=0; badlist=""; m=0
while IFS="$(printf '\t')" read -r want call; do
    case $call in coroutine.yield*) continue ;; esac
    m=$((m + 1))
    run "coroutine.wrap(function() $call end)()"; rc=$?
    lines=$(wc -l < $tmp/w/err)
    if [ $rc != "$want" ] || [ "$lines" != 1 ] || ! grep -q '^activeshell: s.lua:2: ' $tmp/w/err || grep -Eq 'traceback|Sanitizer|runtime error' $tmp/w/err; then
        bad=$((bad + 1)); [ $bad -le 5 ] && badlist="$badlist [$call: rc=$rc want $want, $lines lines: $(head -c 200 $tmp/w/err)]"
    fi
done < $tmp/calls
[ $bad = 0 ] && [ $m -ge 90 ]; ok $? "each of the $m calls inside coroutine.wrap: one line at the script's line, no traceback, the documented status ($bad failed)$badlist"
# the brief's and the classes' examples, with what each says
while IFS="$(printf '\t')" read -r want pat call; do
    run "$call"; rc=$?
    [ $rc = "$want" ] && [ $(wc -l < $tmp/w/err) = 1 ] && grep -q "^activeshell: \(in after_step callback 'hook': \)\?s.lua:2: .*$pat" $tmp/w/err
    ok $? "$call: exit $want, one line ($(head -c 160 $tmp/w/err))"
done <<'CASES'
2	bad argument #1 to 'warn'	warn({})
2	resulting string too large	string.rep("x", 1e10)
2	resulting string too large	local s = ("x"):rep(1e10)
2	bad argument #1 to 'setmetatable'	setmetatable(1, 2)
2	bad argument #1 to 'select'	select('x')
2	invalid value (table) at index 1 in table for 'concat'	table.concat({{}})
2	bad argument #2 to 'format'	string.format("%d", 1.5)
2	invalid conversion	string.format("%y", 1)
2	wrong number of arguments to 'insert'	table.insert({}, 1, 2, 3)
2	malformed pattern	string.find("x", "[")
2	field 'day' missing in date table	os.time({year = 2000, month = 1})
2	interval is empty	math.random(2, 1)
2	cannot change a protected metatable	setmetatable(setmetatable({}, {__metatable = 1}), {})
2	'__tostring' must return a string	tostring(setmetatable({}, {__tostring = function() return {} end}))
2	bad argument #3 to 'rep'	local s = shell.globe{ntheta = 4, nphi = 4} s:on("after_step", function() string.rep("x", 1, {}) end) s:run{tmax = 1}
1	cannot open file '/nonexistent/x'	for l in io.lines("/nonexistent/x") do end
1	attempt to use a closed file	local f = io.tmpfile() f:close() f:read()
1	attempt to yield from outside a coroutine	coroutine.yield(1)
2	s.lua:2: resulting string too large	coroutine.wrap(function() return string.rep("x", 1e10) end)()
2	s.lua:2: bad argument #3 to 'rep'	assert(coroutine.resume(coroutine.create(function() string.rep("x", 1, {}) end)))
2	bad argument #3 to 'rep'	local ok, e = coroutine.resume(coroutine.create(function() string.rep("x", 1, {}) end)) error(e, 0)
2	bad argument #1 to 'setmetatable'	coroutine.wrap(function() coroutine.wrap(function() setmetatable(1, 2) end)() end)()
2	resulting string too large	coroutine.wrap(string.rep)("x", 1e10)
2	resulting string too large	assert(coroutine.resume(coroutine.create(string.rep), "x", 1e10))
2	bad argument #3 to 'rep'	local f = coroutine.wrap(function() coroutine.yield() string.rep("x", 1, {}) end) f() f()
1	cannot open file '/nonexistent/x'	coroutine.wrap(function() for l in io.lines("/nonexistent/x") do end end)()
CASES
# what stays as it was: the script's own error() and assert(), a Lua
# runtime error, a script's pcall
for call in 'error("mine")' 'assert(false, "mine")' 'local x = nil + 1'; do
    run "$call"; rc=$?
    [ $rc = 1 ] && grep -q "traceback" $tmp/w/err; ok $? "$call: a runtime error, exit 1, its traceback kept"
done
run 'local ok, e = pcall(string.rep, "x", 1e10) io.write(type(e), " ", e, "\n")'; rc=$?
[ $rc = 0 ] && grep -qx "string resulting string too large" $tmp/w/out; ok $? "a script's pcall gets Lua's own string"
run 'coroutine.wrap(function() local ok, e = pcall(string.rep, "x", 1e10) io.write(type(e), " ", e, "\n") end)()'; rc=$?
[ $rc = 0 ] && grep -qx "string resulting string too large" $tmp/w/out; ok $? "a script's pcall inside a coroutine gets Lua's own string"
run 'local ok, e = pcall(coroutine.wrap(function() string.rep("x", 1e10) end)) io.write(type(e), " ", e, "\n") print(e:match("too large"))'; rc=$?
[ $rc = 0 ] && [ "$(cat $tmp/w/out)" = "$(printf 'string s.lua:2: resulting string too large\ntoo large')" ]; ok $? "a script's pcall of a wrap gets Lua's own string ($(head -c 100 $tmp/w/out | tr '\n' ' '))"
run 'local ok, e = coroutine.resume(coroutine.create(function() string.rep("x", 1e10) end)) io.write(type(e), " ", e, "\n")'; rc=$?
[ $rc = 0 ] && grep -qx "string s.lua:2: resulting string too large" $tmp/w/out; ok $? "coroutine.resume returns Lua's own string"
# the script's own error() inside a coroutine keeps its traceback, and a
# dead coroutine resumed again is not taken for the error it died by
for call in 'coroutine.wrap(function() error("mine") end)()' \
    'local co = coroutine.create(function() string.rep("x", 1, {}) end) coroutine.resume(co) assert(coroutine.resume(co))'; do
    run "$call"; rc=$?
    [ $rc = 1 ] && grep -q "traceback" $tmp/w/err && ! grep -q "bad argument" $tmp/w/err; ok $? "$call: exit 1, its traceback kept"
done
echo "1..$n"
