/* The run's observers, set from Lua: core.on_run(fn), called as every
 * s:run and s:step starts (what it returns is closed when the run ends:
 * the progress line), and core.after_run(fn), called once the run has
 * ended and the shell is let go (stop.lua's criteria made and never
 * installed). Kept in the registry; do_run (lua_shell.c) calls them. Their
 * errors are their own and ignored, but for the interrupt (a second
 * signal's stop), which is passed on. */
#include "internal.h" /* the shell's steady.vtol, handed to the observer */
#include "lua_binding.h"

#include <lauxlib.h>
#include <lua.h>
#include <math.h>

#define RUN_OBSERVER "activeshell.run_observer"
#define RUN_ENDED "activeshell.run_ended"

/* argument 1, a function or nil, kept in the registry under key */
static int set_run_function(lua_State *L, const char *key, const char *what)
{
    if (!lua_isnil(L, 1)) as_lua_arg_type(L, 1, what, LUA_TFUNCTION);
    lua_settop(L, 1);
    lua_setfield(L, LUA_REGISTRYINDEX, key);
    return 0;
}

/* core.on_run(fn): fn(s, tmax, vtol) is called before every s:run and
 * s:step (tmax nil when none, vtol nil when the run does not stop at the
 * steady state) and may return an object whose :close() is called when
 * the run ends, however it ends (the progress line uses this). nil clears. */
int as_lua_set_on_run(lua_State *L) { return set_run_function(L, RUN_OBSERVER, "the observer"); }

/* core.after_run(fn): fn(s, reason) is called when every s:run and s:step
 * has ended (but for an error), the shell let go (stop.lua says there the
 * stop criteria made and never installed). nil clears. */
int as_lua_set_after_run(lua_State *L) { return set_run_function(L, RUN_ENDED, "the function"); }

/* The interrupt (a second signal's stop, src/app/signals.c: a table with
 * interrupt=true) at idx: never one of the observer's own errors. */
static int is_interrupt(lua_State *L, int idx)
{
    if (!lua_istable(L, idx)) return 0;
    lua_pushliteral(L, "interrupt");
    lua_rawget(L, idx < 0 ? idx - 1 : idx);
    int r = lua_toboolean(L, -1);
    lua_pop(L, 1);
    return r;
}

/* Starts the observer of a run; returns the registry ref of what it gave
 * (LUA_NOREF: nothing). Its errors are its own business: ignored, but for
 * the interrupt, which is raised (nothing of the run is set up yet): it
 * was swallowed, and the Lua code a second signal stops went on. */
int as_lua_run_started(lua_State *L, const as_run_def *def, const as_shell *s)
{
    if (lua_getfield(L, LUA_REGISTRYINDEX, RUN_OBSERVER) != LUA_TFUNCTION) {
        lua_pop(L, 1);
        return LUA_NOREF;
    }
    lua_pushvalue(L, 1);
    if (isfinite(def->tmax)) lua_pushnumber(L, def->tmax);
    else lua_pushnil(L);
    if (def->steady) lua_pushnumber(L, s->steady.vtol);
    else lua_pushnil(L);
    int rc = lua_pcall(L, 3, 1, 0);
    if (rc != LUA_OK && is_interrupt(L, -1)) lua_error(L);
    if (rc != LUA_OK || lua_isnil(L, -1)) {
        lua_pop(L, 1);
        return LUA_NOREF;
    }
    return luaL_ref(L, LUA_REGISTRYINDEX);
}

/* obj:close(), if obj has one; called protected by as_lua_run_observer_close. */
static int close_observer(lua_State *L)
{
    if (lua_getfield(L, 1, "close") != LUA_TFUNCTION) return 0;
    lua_insert(L, -2);
    lua_call(L, 1, 0);
    return 0;
}

/* Ends the run's observer: its close, and looking it up (a number, an
 * __index that raises), are protected, as its start is: an error there
 * jumped out of do_run with the shell still marked running, and the
 * shell then refused every run and was never freed. Returns 1 with the
 * interrupt left on the stack when that is what stopped it, for do_run to
 * raise once the shell is let go. */
int as_lua_run_observer_close(lua_State *L, int ref)
{
    if (ref == LUA_NOREF) return 0;
    lua_pushcfunction(L, close_observer);
    lua_rawgeti(L, LUA_REGISTRYINDEX, ref);
    luaL_unref(L, LUA_REGISTRYINDEX, ref);
    if (lua_pcall(L, 1, 0, 0) == LUA_OK) return 0;
    if (is_interrupt(L, -1)) return 1;
    lua_pop(L, 1);
    return 0;
}

/* Calls core.after_run's function with the shell (arg 1) and the run's
 * reason; its errors are ignored, as the observer's are, but for the
 * interrupt, left on the stack (returns 1) for do_run to raise. */
int as_lua_run_ended(lua_State *L, const char *reason)
{
    if (lua_getfield(L, LUA_REGISTRYINDEX, RUN_ENDED) != LUA_TFUNCTION) {
        lua_pop(L, 1);
        return 0;
    }
    lua_pushvalue(L, 1);
    lua_pushstring(L, reason);
    if (lua_pcall(L, 2, 0, 0) == LUA_OK) return 0;
    if (is_interrupt(L, -1)) return 1;
    lua_pop(L, 1);
    return 0;
}
