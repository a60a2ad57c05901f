/* Checkpoints in Lua: s:save(path [, extra]) and shell.load(path) -> shell,
 * extra. The watch states of a loaded shell are applied at its first
 * s:run or s:step, to the watches the script has re-installed by then (the
 * same rules in the same order); with other rules they start afresh, as a
 * new rule does. s:restore_watches() does it explicitly and says why not. */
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
    const char *path = luaL_checkstring(L, 2);
    size_t xl = 0;
    const char *extra = luaL_optlstring(L, 3, NULL, &xl);
    char err[512];
    if (as_save(s, path, extra, xl, err, sizeof err)) return luaL_error(L, "save: %s", err);
    return 0;
}

/* shell.load(path) -> shell, extra ("" when the file has none) */
static int l_load(lua_State *L)
{
    const char *path = luaL_checkstring(L, 1);
    as_shell *s;
    void *extra;
    size_t xl;
    char err[512];
    if (as_load(&s, path, &extra, &xl, err, sizeof err)) return luaL_error(L, "load: %s", err);
    as_lua_push_shell(L, s);
    lua_pushlstring(L, extra ? extra : "", xl);
    free(extra);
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

/* An argument error raised by the wrapped function names it '?' (it was
 * called from C) and counts self; say it as the direct call would have. */
static int reraise(lua_State *L)
{
    const char *m = lua_tostring(L, -1);
    int k, at;
    lua_Debug ar;
    if (lua_type(L, -1) == LUA_TSTRING && sscanf(m, "bad argument #%d to '?' %n", &k, &at) == 1 && at > 0 &&
        lua_getstack(L, 0, &ar) && lua_getinfo(L, "n", &ar) && ar.name) {
        if (ar.namewhat && !strcmp(ar.namewhat, "method")) k--;
        lua_pushfstring(L, "bad argument #%d to '%s' %s", k, ar.name, m + at);
    }
    return lua_error(L);
}

/* Wraps s:run and s:step: waiting watch states are applied first. */
static int l_restoring(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    if (as_pending_watches(s)) {
        char err[8];
        as_restore_watches(s, err, sizeof err); /* other rules: they start afresh */
    }
    int n = lua_gettop(L);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_insert(L, 1);
    if (lua_pcall(L, n, LUA_MULTRET, 0) != LUA_OK) return reraise(L);
    return lua_gettop(L);
}

static void wrap(lua_State *L, int methods, const char *name)
{
    lua_getfield(L, methods, name);
    if (lua_isnil(L, -1)) {
        lua_pop(L, 1);
        return;
    }
    lua_pushcclosure(L, l_restoring, 1);
    lua_setfield(L, methods, name);
}

void as_lua_register_checkpoint(lua_State *L, int mod, int methods)
{
    lua_pushcfunction(L, l_save);
    lua_setfield(L, methods, "save");
    lua_pushcfunction(L, l_restore_watches);
    lua_setfield(L, methods, "restore_watches");
    lua_pushcfunction(L, l_load);
    lua_setfield(L, mod, "load");
    wrap(L, methods, "run");
    wrap(L, methods, "step");
}
