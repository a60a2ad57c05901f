/* Text chunks only, and no C library. Lua runs a binary chunk (string.dump's output, luac's)
 * without verifying its bytecode: a malformed or hostile one reads and
 * writes outside the interpreter's memory (exit 139 or 134), or loops
 * where no signal reaches it. The program's own loads (the script, -e, the
 * REPL) ask for text, and load, loadfile, dofile and require's Lua
 * searcher are replaced by versions that load text only. They are the
 * base library's (lbaselib.c) with the mode fixed, written out here rather
 * than wrapping the stock functions, which debug.getupvalue would hand
 * back. A binary chunk is refused as Lua refuses a chunk its mode does not
 * allow: nil and "attempt to load a binary chunk (mode is 't')". */
#include "app.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <string.h>

/* The mode actually used for a mode asked for: text whenever text was
 * allowed ("bt", "t"); NULL for a mode that allows none ("b"). */
static const char *text_mode(lua_State *L, int idx)
{
    const char *mode = as_lua_opt_arg_string(L, idx, "the mode", "bt", NULL);
    return strchr(mode, 't') ? "t" : NULL;
}

/* fail and the reason, as for any chunk a mode refuses */
static int no_text(lua_State *L, int idx)
{
    luaL_pushfail(L);
    lua_pushfstring(L, "only text chunks are loaded, and mode '%s' allows none",
                    as_lua_opt_arg_string(L, idx, "the mode", "bt", NULL));
    return 2;
}

/* load's and loadfile's ending (lbaselib.c's load_aux): the function, its
 * first upvalue set to env when one was given, or fail and the message. */
static int load_result(lua_State *L, int status, int envidx)
{
    if (status == LUA_OK) {
        if (envidx != 0) {
            lua_pushvalue(L, envidx);
            if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
        }
        return 1;
    }
    luaL_pushfail(L);
    lua_insert(L, -2);
    return 2;
}

static int l_loadfile(lua_State *L)
{
    const char *fname = as_lua_opt_arg_string(L, 1, "the file name", NULL, NULL);
    const char *mode = text_mode(L, 2);
    if (!mode) return no_text(L, 2);
    int env = !lua_isnone(L, 3) ? 3 : 0;
    return load_result(L, luaL_loadfilex(L, fname, mode), env);
}

#define RESERVED_SLOT 5 /* keeps the reader's last piece alive */

static const char *reader(lua_State *L, void *ud, size_t *size)
{
    (void)ud;
    luaL_checkstack(L, 2, "too many nested functions");
    lua_pushvalue(L, 1);
    lua_call(L, 0, 1);
    if (lua_isnil(L, -1)) {
        lua_pop(L, 1);
        *size = 0;
        return NULL;
    }
    if (!lua_isstring(L, -1)) luaL_error(L, "reader function must return a string");
    lua_replace(L, RESERVED_SLOT);
    return lua_tolstring(L, RESERVED_SLOT, size);
}

static int l_load(lua_State *L)
{
    size_t len;
    const char *s = lua_tolstring(L, 1, &len);
    const char *mode = text_mode(L, 3);
    if (!mode) return no_text(L, 3);
    int env = !lua_isnone(L, 4) ? 4 : 0, status;
    if (s) {
        status = luaL_loadbufferx(L, s, len, as_lua_opt_arg_string(L, 2, "the chunk's name", s, NULL), mode);
    } else {
        const char *chunkname = as_lua_opt_arg_string(L, 2, "the chunk's name", "=(load)", NULL);
        if (!lua_isfunction(L, 1)) as_lua_arg_expected(L, 1, "the chunk", "a string or a function");
        lua_settop(L, RESERVED_SLOT);
        status = lua_load(L, reader, NULL, chunkname, mode);
    }
    return load_result(L, status, env);
}

static int dofile_done(lua_State *L, int status, lua_KContext ctx)
{
    (void)status, (void)ctx;
    return lua_gettop(L) - 1;
}

static int l_dofile(lua_State *L)
{
    const char *fname = as_lua_opt_arg_string(L, 1, "the file name", NULL, NULL);
    lua_settop(L, 1);
    if (luaL_loadfilex(L, fname, "t") != LUA_OK) return lua_error(L);
    lua_callk(L, 0, LUA_MULTRET, 0, dofile_done); /* a yield inside the file, as stock dofile allows */
    return dofile_done(L, 0, 0);
}

/* require's Lua searcher (package.searchers[2]) loading text only: the
 * file found along package.path by package.searchpath. */
static int l_search_lua(lua_State *L)
{
    const char *name = as_lua_arg_string(L, 1, "the module's name", NULL);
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

/* package.loadlib and require's C searchers would open any shared
 * library and call any symbol in it as a Lua function: liblua's own
 * luaopen_base puts the stock loaders back (binary chunks again), and
 * libc's abort is one call away. The program loads no C module. */
static int l_no_loadlib(lua_State *L)
{
    luaL_pushfail(L);
    lua_pushliteral(L, "C libraries are not loaded by activeshell (package.loadlib is off)");
    lua_pushliteral(L, "absent");
    return 3;
}

void as_text_chunks_only(lua_State *L)
{
    static const luaL_Reg base[] = {{"load", l_load}, {"loadfile", l_loadfile}, {"dofile", l_dofile}, {NULL, NULL}};
    lua_pushglobaltable(L);
    luaL_setfuncs(L, base, 0);
    lua_pop(L, 1);
    lua_getglobal(L, "package");
    lua_pushcfunction(L, l_no_loadlib);
    lua_setfield(L, -2, "loadlib");
    lua_pushliteral(L, "");
    lua_setfield(L, -2, "cpath");
    lua_getfield(L, -1, "searchers"); /* preload, Lua files (text only); no C searchers */
    lua_pushcfunction(L, l_search_lua);
    lua_rawseti(L, -2, 2);
    for (lua_Integer i = luaL_len(L, -1); i > 2; i--) {
        lua_pushnil(L);
        lua_rawseti(L, -2, i);
    }
    lua_pop(L, 2);
}
