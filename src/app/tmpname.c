/* os.tmpname as Lua's own (loslib.c, 5.4: a new empty file made by
 * mkstemp(3), its name returned), but under $TMPDIR when it is set, as
 * mktemp(1), mkstemp-based tools and the library's own temporary folders
 * and files do (lua_temp_dirs.c): Lua's hard-codes /tmp
 * (LUA_TMPNAMTEMPLATE), where a cluster's job may have no room or no
 * right to write. A $TMPDIR that cannot hold the file is an error naming
 * it, never a silent fall back to /tmp. */
#include "app.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <string.h>

int as_os_tmpname(lua_State *L)
{
    int e = as_lua_push_temp_file(L, "lua_", "");
    if (e) return luaL_error(L, "os.tmpname: cannot make a file in '%s' ($TMPDIR): %s", as_lua_temp_base(), strerror(e));
    return 1;
}
