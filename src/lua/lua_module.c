/* The module "activeshell.core": each concern of the binding registers its
 * functions, methods and properties here, and no file below calls back
 * into this one (lua_shell.c is the base the others build on). */
#include "activeshell.h"
#include "lua_shell.h"

#include <lauxlib.h>

void as_lua_register_props(lua_State *L);                            /* lua_props.c */
void as_lua_register_vtk(lua_State *L, int mod, int methods);        /* lua_vtk.c */
void as_lua_register_checkpoint(lua_State *L, int mod, int methods); /* lua_checkpoint.c */
void as_lua_register_numerics(lua_State *L, int mod, int methods);   /* lua_numerics.c */
void as_lua_register_export(lua_State *L, int mod, int methods);     /* lua_export.c */
void as_lua_register_stability(lua_State *L, int mod, int methods);  /* lua_stability.c */
void as_lua_register_files(lua_State *L, int mod);                   /* lua_files.c */
void as_lua_register_temp_dirs(lua_State *L, int mod);               /* lua_temp_dirs.c */
void as_lua_register_options(lua_State *L, int mod);                 /* lua_options.c */

int luaopen_activeshell_core(lua_State *L)
{
    lua_newtable(L);
    int mod = lua_gettop(L);
    int methods = as_lua_register_shell(L, mod);
    as_lua_register_props(L);
    as_lua_register_vtk(L, mod, methods);
    as_lua_register_checkpoint(L, mod, methods);
    as_lua_register_numerics(L, mod, methods);
    as_lua_register_export(L, mod, methods);
    as_lua_register_stability(L, mod, methods);
    as_lua_register_files(L, mod);
    as_lua_register_temp_dirs(L, mod);
    as_lua_register_options(L, mod);
    lua_setfield(L, mod, "methods"); /* the Lua side adds methods here */
    lua_pushstring(L, AS_VERSION);
    lua_setfield(L, mod, "version");
    return 1;
}
