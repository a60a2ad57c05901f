/* Lua binding of the NPZ export (export.c):
 *   s:export(path)   the state as an NPZ archive numpy's np.load reads */
#include "activeshell.h"
#include "internal.h"
#include "lua_shell.h"

#include <lauxlib.h>

static int l_export(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    const char *path = as_lua_check_path(L, 2, "export");
    if (as_export_npz(s, path) != AS_OK) return as_lua_io_error(L, "%s", s->err);
    lua_pushstring(L, path);
    return 1;
}

void as_lua_register_export(lua_State *L, int mod, int methods)
{
    (void)mod;
    lua_pushcfunction(L, l_export);
    lua_setfield(L, methods, "export");
}
