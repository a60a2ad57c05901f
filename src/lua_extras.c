/* Registration of the binding's other files. Each concern of the binding
 * (checkpoints, VTK output, numerics, ...) lives in its own lua_*.c with a
 * register function called from here. */
#include "lua_shell.h"

void as_lua_register_vtk(lua_State *L, int mod, int methods); /* lua_vtk.c */
void as_lua_register_checkpoint(lua_State *L, int mod, int methods); /* lua_checkpoint.c */
void as_lua_register_numerics(lua_State *L, int mod, int methods); /* lua_numerics.c */
void as_lua_register_stability(lua_State *L, int mod, int methods); /* lua_stability.c */

void as_lua_register_extras(lua_State *L, int mod, int methods)
{
    (void)L, (void)mod, (void)methods;
    as_lua_register_vtk(L, mod, methods);
    as_lua_register_checkpoint(L, mod, methods);
    as_lua_register_numerics(L, mod, methods);
    as_lua_register_stability(L, mod, methods);
}
