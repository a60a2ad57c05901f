/* Checkpoints in Lua: s:save(path [, extra]) and shell.load(path) -> shell,
 * extra. The watch states of a loaded shell are applied at its first
 * s:run or s:step (lua_shell.c's do_run), to the watches the script has
 * re-installed by then (the same rules in the same order); with other
 * rules they start afresh, as a new rule does. s:restore_watches() does it
 * explicitly and says why not. */
#include "activeshell.h"
#include "internal.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <lua.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* s:save(path [, extra]) */
static int l_save(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    const char *path = as_lua_check_path(L, 2, "save");
    size_t xl = 0;
    const char *extra = as_lua_opt_arg_string(L, 3, "the extra bytes", NULL, &xl);
    char err[512];
    if (as_save(s, path, extra, xl, err, sizeof err)) return as_lua_io_error(L, "save: %s", err);
    return 0;
}

/* (bytes, n) -> the string of n bytes at bytes ("" for NULL) */
static int push_bytes(lua_State *L)
{
    const char *b = lua_touserdata(L, 1);
    lua_pushlstring(L, b ? b : "", (size_t)lua_tointeger(L, 2));
    return 1;
}

/* shell.load(path) -> shell, extra ("" when the file has none) */
static int l_load(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "load");
    as_shell *s;
    void *extra;
    size_t xl;
    char err[512];
    int rc = as_load_counting(&s, path, &extra, &xl, err, sizeof err, 1);
    if (rc == AS_ENOMEM) { /* discarded shells may hold the memory: collect them, then try again */
        lua_gc(L, LUA_GCCOLLECT);
        rc = as_load_counting(&s, path, &extra, &xl, err, sizeof err, 1);
    }
    if (rc) return as_lua_io_error(L, "load: %s", err);
    /* the extra bytes made a string first, protected, and freed either
     * way; then the shell (as_lua_push_shell frees it if it cannot be
     * pushed): a memory error in either leaked the shell or the bytes */
    lua_pushcfunction(L, push_bytes);
    lua_pushlightuserdata(L, extra);
    lua_pushinteger(L, (lua_Integer)xl);
    int prc = lua_pcall(L, 2, 1, 0);
    free(extra);
    if (prc != LUA_OK) {
        as_free(s);
        return lua_error(L);
    }
    as_lua_push_shell(L, s);
    lua_insert(L, -2);
    return 2;
}

/* s:restore_watches() -> number restored | nil, reason */
static int l_restore_watches(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    char err[512];
    int n = as_restore_watches(s, err, sizeof err);
    if (n < 0) {
        luaL_pushfail(L);
        lua_pushstring(L, err);
        return 2;
    }
    lua_pushinteger(L, n);
    return 1;
}

/* s:pending_hooks() -> the number of hook trigger states a loaded file
 * holds (a removed hook's too, version 8), waiting for
 * s:restore_watches() or the first run; nil when none were read (a shell
 * not loaded, a file before version 6, or applied) */
static int l_pending_hooks(lua_State *L)
{
    int n = as_pending_hooks(as_lua_check_shell(L, 1));
    if (n < 0) lua_pushnil(L);
    else lua_pushinteger(L, n);
    return 1;
}

void as_lua_register_checkpoint(lua_State *L, int mod, int methods)
{
    lua_pushcfunction(L, l_pending_hooks);
    lua_setfield(L, methods, "pending_hooks");
    lua_pushcfunction(L, l_save);
    lua_setfield(L, methods, "save");
    lua_pushcfunction(L, l_restore_watches);
    lua_setfield(L, methods, "restore_watches");
    lua_pushcfunction(L, l_load);
    lua_setfield(L, mod, "load");
}
