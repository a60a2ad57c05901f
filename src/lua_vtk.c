/* Lua binding of the VTK output (vtk.c), plus the two small system calls
 * the progress line needs (lua/activeshell/progress.lua):
 *   s:write_vtk(path [, {name = field}])  snapshot as .vtp; each field (a list of
 *                                        {x, y, z} per vertex, e.g. s:stability().vector)
 *                                        as point data
 *   core.write_pvd(path, {{t=, file=}, ...})  ParaView series file
 *   core.isatty(fd) -> boolean           is fd (0, 1, 2) a terminal? */
#include "activeshell.h"
#include "lua_shell.h"

#include <ctype.h>
#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <unistd.h>

#define MAX_FIELDS 16

/* Point-data field `name` at stack index i: nv vectors {x, y, z}. */
static double *read_field(lua_State *L, as_shell *s, int i, const char *name)
{
    for (const char *c = name; *c; c++)
        if (!(isalnum((unsigned char)*c) || *c == '_')) luaL_error(L, "write_vtk: field name '%s' must be letters, digits or _", name);
    if (!lua_istable(L, i) || luaL_len(L, i) != s->nv)
        return luaL_error(L, "write_vtk: field '%s' must be a list of %d vectors {x, y, z}", name, s->nv), NULL;
    double *v = lua_newuserdatauv(L, 3 * (size_t)s->nv * sizeof *v, 0); /* freed by the GC */
    for (int k = 0; k < s->nv; k++) {
        lua_geti(L, i, k + 1);
        for (int c = 0; c < 3; c++) {
            int ok = lua_istable(L, -1) && lua_geti(L, -1, c + 1) != LUA_TNIL;
            v[3 * k + c] = ok ? lua_tonumberx(L, -1, &ok) : 0;
            if (!ok || !isfinite(v[3 * k + c])) luaL_error(L, "write_vtk: field '%s' vertex %d is not a finite {x, y, z}", name, k + 1);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    lua_insert(L, 4); /* keep it below the iteration keys */
    return v;
}

static int l_write_vtk(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    const char *path = luaL_checkstring(L, 2);
    const char *names[MAX_FIELDS];
    const double *data[MAX_FIELDS];
    int n = 0;
    if (!lua_isnoneornil(L, 3)) {
        luaL_checktype(L, 3, LUA_TTABLE);
        lua_settop(L, 3);
        lua_pushnil(L);
        while (lua_next(L, 3)) {
            if (lua_type(L, -2) != LUA_TSTRING) return luaL_error(L, "write_vtk: field names must be strings");
            if (n == MAX_FIELDS) return luaL_error(L, "write_vtk: at most %d fields", MAX_FIELDS);
            names[n] = lua_tostring(L, -2); /* held by the table */
            data[n] = read_field(L, s, lua_gettop(L), names[n]);
            n++;
            lua_pop(L, 1);
        }
    }
    if (as_write_vtp_fields(s, path, n, names, data) != AS_OK) return luaL_error(L, "write_vtk: %s", s->err);
    return 0;
}

static int l_write_pvd(lua_State *L)
{
    const char *path = luaL_checkstring(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    lua_Integer n = luaL_len(L, 2);
    if (n > 0x7fffffff / (lua_Integer)sizeof(double)) return luaL_error(L, "write_pvd: too many entries");
    /* userdata, so that a Lua error below frees them */
    double *times = lua_newuserdatauv(L, (size_t)(n ? n : 1) * sizeof *times, 0);
    const char **files = lua_newuserdatauv(L, (size_t)(n ? n : 1) * sizeof *files, 0);
    for (lua_Integer i = 1; i <= n; i++) {
        lua_geti(L, 2, i);
        if (!lua_istable(L, -1)) return luaL_error(L, "write_pvd: entry %d is not a table {t=, file=}", (int)i);
        lua_getfield(L, -1, "t");
        int ok;
        times[i - 1] = lua_tonumberx(L, -1, &ok);
        if (!ok) return luaL_error(L, "write_pvd: entry %d: t must be a number", (int)i);
        lua_pop(L, 1);
        lua_getfield(L, -1, "file");
        if (lua_type(L, -1) != LUA_TSTRING) return luaL_error(L, "write_pvd: entry %d: file must be a string", (int)i);
        files[i - 1] = lua_tostring(L, -1);
        /* the string stays referenced by the entry table, which the list holds */
        lua_pop(L, 2);
    }
    char err[256];
    if (as_write_pvd(path, (int)n, times, files, err, sizeof err) != AS_OK) return luaL_error(L, "%s", err);
    return 0;
}

static int l_isatty(lua_State *L)
{
    lua_Integer fd = luaL_optinteger(L, 1, 2);
    luaL_argcheck(L, fd >= 0 && fd <= 1024, 1, "file descriptor out of range");
    lua_pushboolean(L, isatty((int)fd));
    return 1;
}

void as_lua_register_vtk(lua_State *L, int mod, int methods)
{
    lua_pushcfunction(L, l_write_vtk);
    lua_setfield(L, methods, "write_vtk");
    lua_pushcfunction(L, l_write_pvd);
    lua_setfield(L, mod, "write_pvd");
    lua_pushcfunction(L, l_isatty);
    lua_setfield(L, mod, "isatty");
}
