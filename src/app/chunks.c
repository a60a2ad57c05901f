/* Text chunks only. Lua runs a binary chunk (string.dump's output, luac's)
 * without verifying its bytecode: a malformed or hostile one reads and
 * writes outside the interpreter's memory (exit 139 or 134), or loops
 * where no signal reaches it. The program's own loads (the script, -e, the
 * REPL) ask for text, and load, loadfile, dofile and require's Lua
 * searcher are replaced by versions that load text only; a binary chunk
 * is then refused with Lua's own one line ("attempt to load a binary
 * chunk (mode is 't')"). */
#include "app.h"

#include <lauxlib.h>
#include <string.h>

/* The base library's load or loadfile (upvalue 1) with its mode argument
 * (at position mode_at) replaced by "t"; an env argument passed on as
 * given (an explicit nil differs from none). */
static int call_text_only(lua_State *L, int mode_at)
{
    int n = lua_gettop(L);
    if (n >= mode_at && !lua_isnoneornil(L, mode_at)) {
        const char *mode = luaL_checkstring(L, mode_at);
        if (strchr(mode, 'b') && !strchr(mode, 't'))
            return luaL_error(L, "binary chunks are not loaded (mode '%s'): only text chunks are", mode);
    }
    int args = n > mode_at ? n : mode_at;
    lua_pushvalue(L, lua_upvalueindex(1));
    for (int i = 1; i <= args; i++) {
        if (i == mode_at) lua_pushliteral(L, "t");
        else if (i > n) lua_pushnil(L); /* none before the mode: nil, as the base functions read it */
        else lua_pushvalue(L, i);
    }
    lua_call(L, args, LUA_MULTRET);
    return lua_gettop(L) - n;
}

static int l_load(lua_State *L) { return call_text_only(L, 3); }
static int l_loadfile(lua_State *L) { return call_text_only(L, 2); }

static int l_dofile(lua_State *L)
{
    const char *name = luaL_optstring(L, 1, NULL);
    lua_settop(L, 1);
    if (luaL_loadfilex(L, name, "t") != LUA_OK) return lua_error(L);
    lua_call(L, 0, LUA_MULTRET);
    return lua_gettop(L) - 1;
}

/* require's Lua searcher (package.searchers[2]) loading text only: the
 * file found along package.path by package.searchpath. */
static int l_search_lua(lua_State *L)
{
    const char *name = luaL_checkstring(L, 1);
    lua_getglobal(L, "package");
    lua_getfield(L, -1, "searchpath");
    lua_pushstring(L, name);
    lua_getfield(L, -3, "path");
    lua_call(L, 2, 2);
    if (lua_isnil(L, -2)) return 1; /* searchpath's message: where it looked */
    lua_pop(L, 1);
    const char *file = lua_tostring(L, -1);
    if (luaL_loadfilex(L, file, "t") != LUA_OK)
        return luaL_error(L, "error loading module '%s' from file '%s':\n\t%s", name, file, lua_tostring(L, -1));
    lua_pushstring(L, file);
    return 2;
}

void as_text_chunks_only(lua_State *L)
{
    static const struct { const char *name; lua_CFunction f; } wrapped[] = {{"load", l_load}, {"loadfile", l_loadfile}};
    for (size_t i = 0; i < sizeof wrapped / sizeof *wrapped; i++) {
        lua_getglobal(L, wrapped[i].name);
        lua_pushcclosure(L, wrapped[i].f, 1);
        lua_setglobal(L, wrapped[i].name);
    }
    lua_pushcfunction(L, l_dofile);
    lua_setglobal(L, "dofile");
    lua_getglobal(L, "package");
    lua_getfield(L, -1, "searchers");
    lua_pushcfunction(L, l_search_lua);
    lua_rawseti(L, -2, 2);
    lua_pop(L, 2);
}
