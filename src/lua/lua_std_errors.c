/* Errors that Lua's own standard functions raise at a script's call: one
 * line at the script's line, without a traceback, with the exit status of
 * what they are, as the program's own functions' (lua_args.c).
 *
 * `warn({})`, `string.rep("x", 1e10)`, `setmetatable(1, 2)`,
 * `table.concat({{}})` raised "t.lua:2: bad argument #1 to 'warn' (string
 * expected, got table)", a traceback and exit 1, where the program's
 * functions say the same mistake in one line, exit 2. Lua's wording is
 * kept; what changes is the traceback (gone) and the status:
 *
 *   2  the function was given a wrong argument: Lua's "bad argument" and
 *      "bad self" (luaL_argerror), and every error of the base, string,
 *      table, math, utf8 and os functions, which come from their
 *      arguments ("resulting string too large", "invalid value (at index
 *      1) in table for 'concat'", "malformed pattern", "field 'day'
 *      missing in date table");
 *   1  the io and coroutine functions' other errors, which come from a
 *      file or a coroutine's state ("attempt to use a closed file",
 *      "cannot open file", "cannot resume dead coroutine").
 *
 * error() and assert() are the script's own errors, and require's
 * "module not found" lists the folders searched on many lines: those stay
 * as they were (a traceback, exit 1). So does a standard function called
 * wrongly from the library's own code (lua/activeshell): the library's
 * mistake, not the script's. A script's pcall sees Lua's own string, as
 * ever: only the program's message handler reads the class. Raised in a
 * coroutine, it is known by the coroutine's stack when the resume sees it
 * die (as_lua_coroutine_error, below).
 *
 * The functions are noted by identity right after luaL_openlibs, before
 * the program replaces some of them (load, coroutine.resume, os.exit...:
 * those raise their own usage errors). */
#include "lua_shell.h"

#include <lauxlib.h>
#include <lua.h>
#include <string.h>

#define STD_FUNCTIONS "activeshell.std_functions" /* registry: function -> exit status of its errors */

/* every function of table t (at the top) into the registry's set, with
 * status st */
static void note_table(lua_State *L, int set, int st)
{
    int t = lua_gettop(L);
    if (lua_type(L, t) != LUA_TTABLE) return;
    lua_pushnil(L);
    while (lua_next(L, t)) {
        if (lua_iscfunction(L, -1)) {
            lua_pushvalue(L, -1);
            lua_pushinteger(L, st);
            lua_rawset(L, set);
        }
        lua_pop(L, 1);
    }
}

void as_lua_note_std_functions(lua_State *L)
{
    lua_newtable(L);
    int set = lua_gettop(L);
    static const struct {
        const char *lib;
        int status;
    } libs[] = {{"string", 2}, {"table", 2}, {"math", 2}, {"utf8", 2}, {"os", 2}, {"io", 1}, {"coroutine", 1}};
    lua_pushglobaltable(L);
    note_table(L, set, 2); /* the base functions */
    lua_pop(L, 1);
    for (size_t i = 0; i < sizeof libs / sizeof libs[0]; i++) {
        lua_getglobal(L, libs[i].lib);
        note_table(L, set, libs[i].status);
        lua_pop(L, 1);
    }
    if (luaL_getmetatable(L, LUA_FILEHANDLE) == LUA_TTABLE) { /* a file's methods (f:read) and metamethods */
        note_table(L, set, 1);
        lua_getfield(L, -1, "__index");
        note_table(L, set, 1);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    static const char *own[] = {"error", "assert", "require"};
    for (size_t i = 0; i < sizeof own / sizeof own[0]; i++) {
        lua_getglobal(L, own[i]);
        lua_pushnil(L);
        lua_rawset(L, set);
    }
    lua_setfield(L, LUA_REGISTRYINDEX, STD_FUNCTIONS);
}

/* Is source (a chunk's name, "@file") one of the library's own files: in
 * the folder of activeshell.util? */
static int library_source(lua_State *L, const char *source)
{
    int top = lua_gettop(L), r = 0;
    lua_Debug ar;
    lua_getfield(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
    if (lua_getfield(L, -1, "activeshell.util") == LUA_TTABLE && lua_getfield(L, -1, "where") == LUA_TFUNCTION &&
        lua_getinfo(L, ">S", &ar) && ar.source[0] == '@') {
        const char *slash = strrchr(ar.source, '/');
        size_t n = slash ? (size_t)(slash - ar.source) + 1 : 0;
        r = n > 1 && !strncmp(source, ar.source, n);
    }
    lua_settop(L, top);
    return r;
}

/* The status of the errors of the function at the top (popped), or 0
 * when it is none of Lua's standard functions */
static int std_status(lua_State *L)
{
    lua_getfield(L, LUA_REGISTRYINDEX, STD_FUNCTIONS);
    int st = 0;
    if (lua_type(L, -1) == LUA_TTABLE) {
        lua_pushvalue(L, -2);
        lua_rawget(L, -2);
        st = (int)lua_tointeger(L, -1);
        lua_pop(L, 1);
    }
    lua_pop(L, 2);
    return st;
}

/* The line position of the first frame of co from level on that has
 * one, pushed on L ("file:line: ", the file's whole name), as
 * as_lua_where finds it on its own thread; 0 and nothing pushed when
 * none has */
static int where_in(lua_State *L, lua_State *co, int level)
{
    lua_Debug ar;
    for (int l = level; l < level + 8 && lua_getstack(co, l, &ar); l++)
        if (lua_getinfo(co, "Sl", &ar) && ar.currentline > 0) {
            lua_pushfstring(L, "%s:%d: ", ar.source[0] == '@' ? ar.source + 1 : ar.short_src, ar.currentline);
            return 1;
        } else if (strcmp(ar.what, "C")) /* a Lua function without a line (stripped) */
            break;
    return 0;
}

/* The error object of the message at index msg of L, when the function
 * at `level` of thread co raised it and is one of Lua's standard
 * functions called by the script (not by the library): pushed on L, 1;
 * else 0 and nothing pushed. co is L in a message handler (level 1, the
 * handler's caller), or a coroutine that died by the error (level 0: its
 * stack is kept until it is closed). */
static int std_error_of(lua_State *L, lua_State *co, int level, int msg)
{
    lua_Debug ar;
    if (lua_type(L, msg) != LUA_TSTRING || !lua_checkstack(co, 1)) return 0;
    if (!lua_getstack(co, level, &ar) || !lua_getinfo(co, "Sf", &ar)) return 0;
    if (co != L) lua_xmove(co, L, 1); /* the function, for std_status */
    int st = std_status(L);
    if (!st || strcmp(ar.what, "C")) return 0;
    /* the first Lua frame above: the script's, or the library's own */
    for (int l = level + 1; lua_getstack(co, l, &ar); l++) {
        if (!lua_getinfo(co, "S", &ar)) return 0;
        if (strcmp(ar.what, "C")) {
            if (library_source(L, ar.source)) return 0;
            break;
        }
    }
    /* Lua's message starts with its caller's position when that is Lua
     * code (luaL_where); else the script's line above is put first, as
     * the program's usage errors have it: in a coroutine whose body is
     * the standard function itself, its resumer's line */
    size_t n, w = 0;
    const char *text = lua_tolstring(L, msg, &n);
    if (lua_getstack(co, level + 1, &ar) && lua_getinfo(co, "Sl", &ar) && ar.currentline > 0) {
        lua_pushfstring(L, "%s:%d: ", ar.short_src, ar.currentline); /* luaL_where's */
        w = lua_rawlen(L, -1);
    } else lua_pushliteral(L, "");
    int placed = w > 0 && n >= w && !memcmp(text, lua_tostring(L, -1), w);
    lua_pop(L, 1);
    if (placed) lua_pushvalue(L, msg);
    else {
        if (!where_in(L, co, level)) {
            if (co != L) as_lua_where(L);
            else lua_pushliteral(L, "");
        }
        lua_pushvalue(L, msg);
        lua_concat(L, 2);
    }
    const char *body = text + (placed ? w : 0);
    if (!strncmp(body, "bad argument #", 14) || (!strncmp(body, "calling '", 9) && strstr(body, "' on bad self")))
        st = 2; /* luaL_argerror's, whatever the library */
    as_lua_push_error(L, lua_gettop(L), st, st == 2);
    lua_remove(L, -2); /* the message */
    return 1;
}

/* A coroutine's error reaches its resumer as Lua's string (resume
 * returns it, wrap raises it with its own position first), and by the
 * time the program's message handler runs, the coroutine's stack that
 * tells the class is gone (wrap closes it). So the resume notes a
 * standard function's error when the coroutine dies by it: the string
 * and its one-line object. The handler takes a message that is the
 * noted string, or ends with it (wrap's and error()'s position put
 * first, a wrap inside a wrap), for that error; a script's pcall still
 * gets Lua's string. */
#define COROUTINE_ERROR "activeshell.coroutine_std_error" /* registry: {string, object} */

/* Whether the string at index m is the noted coroutine error's string
 * or ends with it: then pushes the noted object, *whole tells which,
 * and returns 1; else 0 */
static int noted_error(lua_State *L, int m, int *whole)
{
    if (lua_type(L, m) != LUA_TSTRING) return 0;
    if (lua_getfield(L, LUA_REGISTRYINDEX, COROUTINE_ERROR) != LUA_TTABLE) {
        lua_pop(L, 1);
        return 0;
    }
    size_t n, k;
    const char *text = lua_tolstring(L, m, &n);
    lua_rawgeti(L, -1, 1);
    const char *noted = lua_tolstring(L, -1, &k);
    int r = noted && k > 0 && n >= k && !memcmp(text + n - k, noted, k);
    *whole = r && n == k;
    lua_pop(L, 1);
    if (r) lua_rawgeti(L, -1, 2);
    lua_remove(L, r ? -2 : -1);
    return r;
}

void as_lua_coroutine_error(lua_State *L, lua_State *co, int died)
{
    int m = lua_gettop(L), whole;
    if (died && std_error_of(L, co, 0, m)) {
        lua_createtable(L, 2, 0);
        lua_pushvalue(L, m);
        lua_rawseti(L, -2, 1);
        lua_insert(L, -2);
        lua_rawseti(L, -2, 2);
        lua_setfield(L, LUA_REGISTRYINDEX, COROUTINE_ERROR);
    } else if (!noted_error(L, m, &whole)) { /* (else the noted error passed on: a wrap inside co) */
        lua_pushnil(L);
        lua_setfield(L, LUA_REGISTRYINDEX, COROUTINE_ERROR);
    }
    lua_settop(L, m);
}

int as_lua_std_error(lua_State *L)
{
    int whole;
    if (!std_error_of(L, L, 1, 1)) {
        if (!noted_error(L, 1, &whole)) return 0;
        /* the noted message when it came whole (resume's, passed on by
         * assert), else as it came, a position first: the noted status */
        int obj = lua_gettop(L);
        lua_getfield(L, obj, "exit");
        int st = (int)lua_tointeger(L, -1);
        if (whole) lua_getfield(L, obj, "message");
        else lua_pushvalue(L, 1);
        as_lua_push_error(L, lua_gettop(L), st, st == 2);
    }
    lua_replace(L, 1);
    lua_settop(L, 1);
    return 1;
}
