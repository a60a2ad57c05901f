/* coroutine.resume, coroutine.wrap and coroutine.close as Lua's own
 * (lcorolib.c, 5.4), but keeping the chain of coroutines being resumed, for the signal
 * handler (signals.c): a Lua hook belongs to one thread, so the one it set
 * on the main thread never fired in a coroutine, and a runaway loop there
 * (coroutine.wrap(function() while true do end end)()) ignored every
 * Ctrl-C, SIGINT and SIGTERM, at the REPL and in a script. */
#include "app.h"
#include "lua_shell.h"

#include <lauxlib.h>

lua_State *volatile as_running[AS_RUNNING_MAX];
volatile sig_atomic_t as_nrunning = 0;

/* co becomes the innermost of the chain; returns the depth that
 * chain_leave restores */
static int chain_enter(lua_State *co)
{
    int depth = as_nrunning;
    if (depth < AS_RUNNING_MAX) as_running[depth] = co;
    as_nrunning = depth + 1; /* (after the slot is written: the handler reads up to the count) */
    return depth;
}

static void chain_leave(int depth) { as_nrunning = depth; }

/* Closes co (lua_resetthread) with co the innermost of the chain: its
 * to-be-closed variables run in co, where the signal handler's hook must
 * fire and a finalizer's error is on co's stack (messages.c) */
static int close_in_chain(lua_State *co)
{
    int depth = chain_enter(co);
    int status = lua_resetthread(co);
    chain_leave(depth);
    return status;
}

/* Resumes co with narg arguments from L: the number of results moved to
 * L, or -1 with the error on L (lcorolib.c's auxresume). */
static int auxresume(lua_State *L, lua_State *co, int narg)
{
    if (!lua_checkstack(co, narg)) {
        lua_pushliteral(L, "too many arguments to resume");
        return -1;
    }
    lua_xmove(L, co, narg);
    int could_run = lua_status(co) == LUA_OK || lua_status(co) == LUA_YIELD; /* (not dead by an error) */
    int nres, depth = chain_enter(co);
    int status = lua_resume(co, L, narg, &nres);
    chain_leave(depth);
    if (status == LUA_OK || status == LUA_YIELD) {
        if (!lua_checkstack(L, nres + 1)) {
            lua_pop(co, nres);
            lua_pushliteral(L, "too many results to resume");
            return -1;
        }
        lua_xmove(co, L, nres);
        return nres;
    }
    lua_xmove(co, L, 1); /* the error */
    /* co died by it, its stack kept until closed, or the resume was refused
     * (a dead coroutine, a running one: co's status unchanged) */
    as_lua_coroutine_error(L, co, could_run && lua_status(co) != LUA_OK);
    return -1;
}

static lua_State *getco(lua_State *L, int idx)
{
    lua_State *co = lua_tothread(L, idx);
    if (!co) as_lua_arg_expected(L, idx, "the coroutine", "a coroutine");
    return co;
}

static int l_resume(lua_State *L)
{
    lua_State *co = getco(L, 1);
    int r = auxresume(L, co, lua_gettop(L) - 1);
    if (r < 0) {
        lua_pushboolean(L, 0);
        lua_insert(L, -2);
        return 2;
    }
    lua_pushboolean(L, 1);
    lua_insert(L, -(r + 1));
    return r + 1;
}

static int auxwrap(lua_State *L)
{
    lua_State *co = lua_tothread(L, lua_upvalueindex(1));
    int r = auxresume(L, co, lua_gettop(L));
    if (r < 0) {
        int stat = lua_status(co);
        if (stat != LUA_OK && stat != LUA_YIELD) { /* an error in the coroutine: its to-be-closed variables closed */
            stat = close_in_chain(co);
            lua_xmove(co, L, 1);
        }
        if (stat != LUA_ERRMEM && lua_type(L, -1) == LUA_TSTRING) {
            luaL_where(L, 1);
            lua_insert(L, -2);
            lua_concat(L, 2);
        }
        return lua_error(L);
    }
    return r;
}

/* coroutine.close as Lua's (lcorolib.c, luaB_close), the coroutine in
 * the chain while its to-be-closed variables run: a loop in one of their
 * __close ignored every signal (the hook went to the caller) */
static int l_close(lua_State *L)
{
    lua_State *co = getco(L, 1);
    int status = lua_status(co);
    lua_Debug ar;
    if (co == L || (status == LUA_OK && lua_getstack(co, 0, &ar))) /* running, or normal (it resumed another) */
        return luaL_error(L, "cannot close a %s coroutine", co == L ? "running" : "normal");
    if (close_in_chain(co) == LUA_OK) {
        lua_pushboolean(L, 1);
        return 1;
    }
    lua_pushboolean(L, 0);
    lua_xmove(co, L, 1); /* the error */
    return 2;
}

static int l_wrap(lua_State *L)
{
    as_lua_arg_type(L, 1, "the function", LUA_TFUNCTION);
    lua_State *co = lua_newthread(L);
    lua_pushvalue(L, 1);
    lua_xmove(L, co, 1);
    lua_pushcclosure(L, auxwrap, 1);
    return 1;
}

void as_track_coroutines(lua_State *L)
{
    lua_getglobal(L, "coroutine");
    if (lua_istable(L, -1)) {
        lua_pushcfunction(L, l_resume);
        lua_setfield(L, -2, "resume");
        lua_pushcfunction(L, l_wrap);
        lua_setfield(L, -2, "wrap");
        lua_pushcfunction(L, l_close);
        lua_setfield(L, -2, "close");
    }
    lua_pop(L, 1);
}
