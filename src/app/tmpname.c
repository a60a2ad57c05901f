/* os.tmpname as Lua's own (loslib.c, 5.4: a new empty file made by
 * mkstemp(3), its name returned), but under $TMPDIR when it is set, as
 * mktemp(1), mkstemp-based tools and the library's own temporary folders
 * and files do (lua_temp_dirs.c): Lua's hard-codes /tmp
 * (LUA_TMPNAMTEMPLATE), where a cluster's job may have no room or no
 * right to write. A $TMPDIR that cannot hold the file is an error naming
 * it, never a silent fall back to /tmp. */
#include "app.h"

#include <errno.h>
#include <lauxlib.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int l_tmpname(lua_State *L)
{
    const char *base = getenv("TMPDIR");
    if (!base || !*base) base = "/tmp";
    lua_pushfstring(L, "%s/lua_XXXXXX", base);
    char *buf = lua_newuserdatauv(L, lua_rawlen(L, -1) + 1, 0);
    strcpy(buf, lua_tostring(L, -2));
    int fd = mkstemp(buf);
    if (fd < 0) return luaL_error(L, "os.tmpname: cannot make a file in '%s' ($TMPDIR): %s", base, strerror(errno));
    close(fd);
    lua_pushstring(L, buf);
    return 1;
}

void as_replace_tmpname(lua_State *L)
{
    lua_getglobal(L, "os");
    if (!lua_istable(L, -1)) {
        lua_pop(L, 1);
        return;
    }
    lua_pushcfunction(L, l_tmpname);
    lua_setfield(L, -2, "tmpname");
    lua_pop(L, 1);
}
