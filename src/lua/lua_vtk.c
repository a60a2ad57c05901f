/* Lua binding of the VTK output (vtk.c), plus the two small system calls
 * the progress line needs (lua/activeshell/progress.lua):
 *   s:write_vtk(path [, {faces=, format=}]) -> springs file, faces file
 *       a snapshot: the springs in path, the faces in faces= (default
 *       path with .vtp replaced by _faces.vtp; false: none); format
 *       "binary" (default, appended raw) or "ascii"
 *   core.write_pvd(path, {{t=, file= [, part=]}, ...})  ParaView series file
 *   core.isatty(fd) -> boolean           is fd (0, 1, 2) a terminal? */
#include "activeshell.h"
#include "internal.h"
#include "lua_shell.h"

#include <ctype.h>
#include <math.h>
#include <lauxlib.h>
#include <stdlib.h>
#include <unistd.h>

#include <errno.h>
#include <string.h>
#include <sys/stat.h>

#define MAX_FIELDS 16

/* Point-data field `name` at stack index i: nv vectors {x, y, z}, copied
 * into a userdata left on the stack (freed by the collector). */
static double *read_field(lua_State *L, as_shell *s, int i, const char *name)
{
    for (const char *c = name; *c; c++)
        if (!(isalnum((unsigned char)*c) || *c == '_'))
            as_lua_usagef(L, "write_vtk: field name '%s' must be letters, digits or _", name);
    if (!lua_istable(L, i) || luaL_len(L, i) != s->nv)
        return as_lua_usagef(L, "write_vtk: field '%s' must be a list of %d vectors {x, y, z}", name, s->nv), NULL;
    double *v = lua_newuserdatauv(L, 3 * (size_t)s->nv * sizeof *v, 0);
    for (int k = 0; k < s->nv; k++) {
        lua_geti(L, i, k + 1);
        for (int c = 0; c < 3; c++) {
            int ok = lua_istable(L, -1) && lua_geti(L, -1, c + 1) != LUA_TNIL;
            v[3 * k + c] = ok ? lua_tonumberx(L, -1, &ok) : 0;
            if (!ok || !isfinite(v[3 * k + c]))
                as_lua_usagef(L, "write_vtk: field '%s' vertex %d is not a finite {x, y, z}", name, k + 1);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    return v;
}

/* s:write_vtk(path [, {faces=, format=, NAME = field, ...}]): the keys
 * faces and format are options; any other key names a point-data field. */
static int l_write_vtk(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    const char *path = as_lua_check_path(L, 2, "write_vtk");
    int ascii = 0;
    const char *faces = NULL;
    int want_faces = 1;
    const char *fnames[MAX_FIELDS];
    const double *fdata[MAX_FIELDS];
    int nf = 0;
    if (!lua_isnoneornil(L, 3)) {
        as_lua_arg_type(L, 3, "the options", LUA_TTABLE);
        lua_settop(L, 3);
        lua_pushnil(L);
        while (lua_next(L, 3)) {
            if (lua_type(L, -2) != LUA_TSTRING) return as_lua_usagef(L, "write_vtk: option keys must be strings");
            const char *k = lua_tostring(L, -2);
            if (strcmp(k, "faces") && strcmp(k, "format")) {
                if (nf == MAX_FIELDS) return as_lua_usagef(L, "write_vtk: at most %d fields", MAX_FIELDS);
                /* the key kept on the stack: the field's reader may run Lua
                 * code (__index, __len) that clears it from the table */
                fnames[nf] = k;
                lua_pushvalue(L, -2);
                lua_insert(L, 4);
                fdata[nf] = read_field(L, s, lua_gettop(L), k);
                lua_insert(L, 4); /* the copy below the iteration's key and value */
                nf++;
            }
            lua_pop(L, 1);
        }
        lua_getfield(L, 3, "format");
        if (!lua_isnil(L, -1)) {
            const char *fmt = lua_tostring(L, -1);
            if (lua_type(L, -1) != LUA_TSTRING || (strcmp(fmt, "binary") && strcmp(fmt, "ascii")))
                return as_lua_usagef(L, "write_vtk: format must be \"binary\" or \"ascii\"");
            ascii = fmt[0] == 'a';
        }
        lua_getfield(L, 3, "faces");
        if (lua_type(L, -1) == LUA_TBOOLEAN) want_faces = lua_toboolean(L, -1);
        else if (lua_type(L, -1) == LUA_TSTRING) faces = as_lua_check_path(L, -1, "write_vtk: faces");
        else if (!lua_isnil(L, -1)) return as_lua_usagef(L, "write_vtk: faces must be a file name or a boolean");
        /* format and faces stay on the stack: an __index may have made them */
    }
    if (want_faces && !faces) { /* run_0003.vtp -> run_0003_faces.vtp */
        size_t n = strlen(path);
        if (n > 4 && !strcmp(path + n - 4, ".vtp")) n -= 4;
        faces = lua_pushfstring(L, "%s_faces.vtp", lua_pushlstring(L, path, n));
    }
    if (!want_faces) faces = NULL;
    if (faces && !strcmp(faces, path)) return as_lua_usagef(L, "write_vtk: the faces file is the springs file '%s'", path);
    if (as_write_vtk_fields(s, path, faces, ascii, nf, fnames, fdata) != AS_OK) return as_lua_io_error(L, "write_vtk: %s", s->err);
    lua_pushstring(L, path);
    if (faces) lua_pushstring(L, faces);
    else lua_pushnil(L);
    return 2;
}

static int l_write_pvd(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "write_pvd");
    as_lua_arg_type(L, 2, "the entries", LUA_TTABLE);
    lua_Integer n = luaL_len(L, 2);
    if (n < 0 || n > 0x7fffffff / (lua_Integer)sizeof(double))
        return as_lua_usagef(L, "write_pvd: the entries' length must be 0..%d (got %I)", 0x7fffffff / (int)sizeof(double), n);
    /* userdata, so that a Lua error below frees them */
    double *times = lua_newuserdatauv(L, (size_t)(n ? n : 1) * sizeof *times, 0);
    const char **files = lua_newuserdatauv(L, (size_t)(n ? n : 1) * sizeof *files, 0);
    int *parts = lua_newuserdatauv(L, (size_t)(n ? n : 1) * sizeof *parts, 0);
    lua_createtable(L, (int)n, 0); /* the file names, kept: an __index may have made them */
    int names = lua_gettop(L);
    for (lua_Integer i = 1; i <= n; i++) {
        lua_geti(L, 2, i);
        if (!lua_istable(L, -1)) return as_lua_usagef(L, "write_pvd: entry %d is not a table {t=, file=}", (int)i);
        lua_getfield(L, -1, "t");
        int ok;
        times[i - 1] = lua_tonumberx(L, -1, &ok);
        if (!ok) return as_lua_usagef(L, "write_pvd: entry %d: t must be a number", (int)i);
        if (!isfinite(times[i - 1])) return as_lua_usagef(L, "write_pvd: entry %d has a non-finite time", (int)i); /* as Lua counts */
        lua_pop(L, 1);
        lua_getfield(L, -1, "file");
        if (lua_type(L, -1) != LUA_TSTRING) return as_lua_usagef(L, "write_pvd: entry %d: file must be a string", (int)i);
        files[i - 1] = as_lua_check_path(L, -1, "write_pvd: an entry's file");
        lua_rawseti(L, names, i);
        lua_getfield(L, -1, "part");
        lua_Integer part = lua_isnil(L, -1) ? 0 : lua_tointegerx(L, -1, &ok);
        if (!lua_isnil(L, -1) && (!ok || part < 0 || part > 1000))
            return as_lua_usagef(L, "write_pvd: entry %d: part must be an integer 0..1000", (int)i);
        parts[i - 1] = (int)part;
        lua_pop(L, 2);
    }
    char err[256];
    if (as_write_pvd_parts(path, (int)n, times, files, parts, err, sizeof err) != AS_OK) return as_lua_io_error(L, "%s", err);
    return 0;
}

void as_lua_register_vtk(lua_State *L, int mod, int methods)
{
    lua_pushcfunction(L, l_write_vtk);
    lua_setfield(L, methods, "write_vtk");
    lua_pushcfunction(L, l_write_pvd);
    lua_setfield(L, mod, "write_pvd");
}
