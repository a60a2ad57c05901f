/* Errors from a shell's field writes (s.presure = 1, s.dt = -1) name the
 * script's file:line. The binding's __newindex is reached through C
 * wrappers (lua_numerics.c), so its luaL_error finds no Lua line; this
 * outermost wrapper adds the position of the assignment itself. */
#include "lua_shell.h"

#include <lauxlib.h>
#include <string.h>

#define SHELL_MT "activeshell.shell"

static int l_newindex_where(lua_State *L)
{
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_insert(L, 1);
    if (lua_pcall(L, lua_gettop(L) - 1, 0, 0) == LUA_OK) return 0;
    if (lua_type(L, -1) == LUA_TSTRING) {
        luaL_where(L, 1); /* the Lua code that assigned */
        size_t nw;
        const char *w = lua_tolstring(L, -1, &nw);
        if (nw && strncmp(lua_tostring(L, -2), w, nw)) {
            lua_insert(L, -2);
            lua_concat(L, 2);
        } else lua_pop(L, 1);
    }
    return lua_error(L);
}

void as_lua_register_where(lua_State *L, int mod, int methods)
{
    (void)mod, (void)methods;
    luaL_getmetatable(L, SHELL_MT);
    lua_getfield(L, -1, "__newindex");
    lua_pushcclosure(L, l_newindex_where, 1);
    lua_setfield(L, -2, "__newindex");
    lua_pop(L, 1);
}
