/* The usage error (one line at the script's line, exit 2), and the
 * arguments of the C functions a script calls (the shell's methods, the
 * module's and the program's functions), each read through one of these,
 * so a wrong type is a usage error in one line at the script's line,
 * "fraction: argument #1 (the spring kind) must be a string (got no
 * value)", exit 2, as a wrong value is (luaL_check* raised "bad argument
 * #1 to 'fraction' (string expected, got no value)", a runtime error with
 * a traceback, exit 1). They take what luaL_check* took (a number for a
 * string, a numeric string for a number), so no call that ran is refused. */
#include "lua_shell.h"

#include <lauxlib.h>
#include <lua.h>
#include <stdarg.h>
#include <string.h>

/* "file:line: " of the first caller with a line (through C callers
 * between: pcall(s.run, s, t)), or "" */
void as_lua_where(lua_State *L)
{
    lua_Debug ar;
    for (int level = 1; level <= 8 && lua_getstack(L, level, &ar); level++)
        if (lua_getinfo(L, "Sl", &ar) && ar.currentline > 0) {
            /* a file's whole name: short_src cuts a long one ("...tail") */
            lua_pushfstring(L, "%s:%d: ", ar.source[0] == '@' ? ar.source + 1 : ar.short_src, ar.currentline);
            return;
        } else if (strcmp(ar.what, "C")) /* a Lua function without a line (stripped): as luaL_where */
            break;
    lua_pushliteral(L, "");
}

/* as_lua_usage_error with the message formatted as lua_pushfstring does */
int as_lua_usagef(lua_State *L, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    const char *msg = lua_pushvfstring(L, fmt, ap);
    va_end(ap);
    return as_lua_usage_error(L, msg);
}

/* A usage error as the Lua library raises one (util.usage): a table
 * {message = "WHERE: msg", usage = true, exit = 2} with the library's
 * error metatable when it is loaded, so the program prints one line and
 * exits 2, and util.is_error and tostring know it. */
int as_lua_usage_error(lua_State *L, const char *msg)
{
    as_lua_where(L);
    lua_pushstring(L, msg);
    lua_concat(L, 2);
    as_lua_push_error(L, lua_gettop(L), 2, 1);
    return lua_error(L);
}

void as_lua_push_error(lua_State *L, int m, int status, int usage)
{
    lua_createtable(L, 0, 3);
    lua_pushvalue(L, m);
    lua_setfield(L, -2, "message");
    if (usage) {
        lua_pushboolean(L, 1);
        lua_setfield(L, -2, "usage");
    }
    lua_pushinteger(L, status);
    lua_setfield(L, -2, "exit");
    int e = lua_gettop(L);
    lua_getfield(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
    if (lua_getfield(L, -1, "activeshell.util") == LUA_TTABLE && lua_getfield(L, -1, "Error") == LUA_TTABLE)
        lua_setmetatable(L, e);
    lua_settop(L, e);
}

/* Raises "NAME: argument #N (WHAT) PROBLEM": NAME the running function
 * as it was called, N counted as the script wrote it (without a method's
 * object, as luaL_argerror counts). */
int as_lua_arg_error(lua_State *L, int i, const char *what, const char *problem)
{
    lua_Debug ar;
    const char *name = NULL;
    if (lua_getstack(L, 0, &ar) && lua_getinfo(L, "n", &ar)) {
        name = ar.name;
        if (ar.namewhat && !strcmp(ar.namewhat, "method") && --i == 0) /* obj:m() with obj of another kind */
            return as_lua_usagef(L, "%s: its object (%s) %s", name, what, problem);
    }
    return as_lua_usagef(L, "%s%sargument #%d (%s) %s", name ? name : "", name ? ": " : "", i, what, problem);
}

/* Pushes the string at i as a message quotes it: its first 40 bytes and
 * "..." when longer, so that a message stays one line of bounded length
 * (a 1 MB wrong value was quoted whole), a NUL byte written \000 as the
 * printer writes the other control bytes: the message is formatted on
 * with %s, which ended the value there ("a\0b" was quoted "a") */
#define QUOTED_MAX 40
static const char *push_cut(lua_State *L, int i)
{
    size_t n;
    const char *v = lua_tolstring(L, i, &n);
    size_t shown = n <= QUOTED_MAX ? n : QUOTED_MAX;
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    for (size_t k = 0; k < shown; k++)
        if (v[k]) luaL_addchar(&b, v[k]);
        else luaL_addstring(&b, "\\000");
    if (shown < n) luaL_addstring(&b, "...");
    luaL_pushresult(&b);
    return lua_tostring(L, -1);
}

/* Pushes what the value at i is, for a message, as util.describe says
 * it: "no value", a scalar's type and value (a string's first 40 bytes),
 * a userdata's kind (its metatable's __name). */
const char *as_lua_push_got(lua_State *L, int i)
{
    i = lua_absindex(L, i);
    int t = lua_type(L, i);
    if (t == LUA_TNONE) return lua_pushliteral(L, "no value");
    if (t == LUA_TSTRING) {
        lua_pushfstring(L, "string \"%s\"", push_cut(L, i));
        lua_remove(L, -2);
        return lua_tostring(L, -1);
    }
    if (t == LUA_TNUMBER || t == LUA_TBOOLEAN) {
        const char *v = luaL_tolstring(L, i, NULL);
        lua_pushfstring(L, "%s %s", lua_typename(L, t), v);
        lua_remove(L, -2);
        return lua_tostring(L, -1);
    }
    if (luaL_getmetafield(L, i, "__name") == LUA_TSTRING) { /* (a table can fake one of any length) */
        push_cut(L, -1);
        lua_remove(L, -2);
        return lua_tostring(L, -1);
    }
    return lua_pushstring(L, luaL_typename(L, i));
}

/* Pushes the value at i as a message quotes a wrong value: a string or a
 * number as its text (as luaL_tolstring wrote them; a string cut at 40
 * bytes), anything else by
 * what it is (as_lua_push_got), never by its address ("table: 0x55d0"). */
const char *as_lua_push_shown(lua_State *L, int i)
{
    int t = lua_type(L, i);
    if (t == LUA_TSTRING) return push_cut(L, i);
    if (t == LUA_TNUMBER) return luaL_tolstring(L, i, NULL);
    return as_lua_push_got(L, i);
}

/* Argument i is not `expected` ("a string"): the usage error saying so.
 * (What it got is read first: a push would take a missing argument's
 * place.) */
int as_lua_arg_expected(lua_State *L, int i, const char *what, const char *expected)
{
    const char *got = as_lua_push_got(L, i);
    return as_lua_arg_error(L, i, what, lua_pushfstring(L, "must be %s (got %s)", expected, got));
}

const char *as_lua_arg_string(lua_State *L, int i, const char *what, size_t *len)
{
    int t = lua_type(L, i);
    if (t != LUA_TSTRING && t != LUA_TNUMBER) as_lua_arg_expected(L, i, what, "a string");
    return lua_tolstring(L, i, len);
}

const char *as_lua_opt_arg_string(lua_State *L, int i, const char *what, const char *def, size_t *len)
{
    if (lua_isnoneornil(L, i)) {
        if (len) *len = def ? strlen(def) : 0;
        return def;
    }
    return as_lua_arg_string(L, i, what, len);
}

lua_Number as_lua_arg_number(lua_State *L, int i, const char *what)
{
    int ok;
    lua_Number v = lua_tonumberx(L, i, &ok);
    if (!ok) as_lua_arg_expected(L, i, what, "a number");
    return v;
}

lua_Number as_lua_opt_arg_number(lua_State *L, int i, const char *what, lua_Number def)
{
    return lua_isnoneornil(L, i) ? def : as_lua_arg_number(L, i, what);
}

lua_Integer as_lua_arg_integer(lua_State *L, int i, const char *what)
{
    int ok;
    lua_Integer v = lua_tointegerx(L, i, &ok);
    if (!ok) as_lua_arg_expected(L, i, what, "an integer");
    return v;
}

lua_Integer as_lua_opt_arg_integer(lua_State *L, int i, const char *what, lua_Integer def)
{
    return lua_isnoneornil(L, i) ? def : as_lua_arg_integer(L, i, what);
}

/* Argument i of Lua type t (LUA_TTABLE, LUA_TFUNCTION). */
void as_lua_arg_type(lua_State *L, int i, const char *what, int t)
{
    if (lua_type(L, i) == t) return;
    as_lua_arg_expected(L, i, what, t == LUA_TTABLE ? "a table" : t == LUA_TFUNCTION ? "a function" : lua_typename(L, t));
}

/* Argument i, a userdata of metatable tname (an object the module made). */
void *as_lua_arg_udata(lua_State *L, int i, const char *tname, const char *what)
{
    void *p = luaL_testudata(L, i, tname);
    if (!p) {
        const char *got = as_lua_push_got(L, i); /* before any push: argument i may be none */
        as_lua_arg_error(L, i, what, lua_pushfstring(L, "must be %s %s (got %s)", strchr("aeiou", *tname) ? "an" : "a", tname, got));
    }
    return p;
}

/* The length of the well-formed UTF-8 sequence at s[0..n) (1 to 4), or 0
 * where the bytes there are not one (a stray continuation byte, a lead
 * byte without its continuations, an overlong form, a surrogate, a code
 * point above U+10FFFF). */
static size_t utf8_length(const unsigned char *s, size_t n)
{
    unsigned char c = s[0];
    size_t len = c < 0x80 ? 1 : c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    if (len == 0 || len > n) return 0;
    for (size_t i = 1; i < len; i++)
        if ((s[i] & 0xc0) != 0x80) return 0;
    if (len == 3 && c == 0xe0 && s[1] < 0xa0) return 0; /* overlong */
    if (len == 3 && c == 0xed && s[1] >= 0xa0) return 0; /* a surrogate */
    if (len == 4 && c == 0xf0 && s[1] < 0x90) return 0; /* overlong */
    if (len == 4 && c == 0xf4 && s[1] >= 0x90) return 0; /* above U+10FFFF */
    return len;
}

const char *as_lua_escape_byte(unsigned char c, int always, char e[8])
{
    if (c == '\n') return "\\n";
    if (c == '\r') return "\\r";
    if ((c < 32 && c != '\t') || c == 127 || (always && c != '\t')) {
        snprintf(e, 8, "\\%03d", c); /* decimal, as Lua writes a byte in a string */
        return e;
    }
    return NULL;
}

void as_lua_put_escaped(const char *s, size_t n)
{
    const unsigned char *u = (const unsigned char *)s;
    for (size_t i = 0; i < n;) {
        size_t len = utf8_length(u + i, n - i);
        /* a control character, or a byte of no character, escaped as the
         * messages are: the note is one line of UTF-8 text whatever the
         * script's bytes were */
        char e[8];
        const char *esc = as_lua_escape_byte(u[i], len == 0, e);
        if (esc) {
            fputs(esc, stderr);
            i++;
        } else {
            fwrite(u + i, 1, len, stderr);
            i += len;
        }
    }
}

size_t as_lua_utf8_cut(const char *s, size_t n, size_t max)
{
    if (n <= max) return n;
    size_t k = max;
    /* back off over the continuation bytes of a character the cut would split */
    while (k > 0 && max - k < 3 && ((unsigned char)s[k] & 0xc0) == 0x80) k--;
    return ((unsigned char)s[k] & 0xc0) == 0x80 ? max : k;
}
