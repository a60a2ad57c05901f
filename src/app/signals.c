/* The program's signals and its one Lua message handler, shared by the
 * batch mode (main.c) and the REPL (repl.c). */
#include "activeshell.h"
#include "app.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <signal.h>
#include <string.h>

static lua_State *globalL;

volatile sig_atomic_t as_last_signal = 0;

static void lstop(lua_State *L, lua_Debug *ar)
{
    (void)ar;
    lua_sethook(L, NULL, 0, 0);
    luaL_error(L, "interrupted!");
}

/* The first signal sets a flag: a run stops at the next step boundary, and
 * a run started later returns at once, so a batch script still reports
 * its result. Lua code is stopped by a hook at its next instruction only
 * when that is what the user means: at the REPL outside a run (a runaway
 * loop), or at a second signal (a runaway callback, a script that ignores
 * the first). */
volatile sig_atomic_t as_repl_active = 0;
static volatile sig_atomic_t signals_seen = 0;

static void on_signal(int sig)
{
    as_last_signal = sig;
    as_interrupt(1);
    signals_seen++;
    int hook = (as_repl_active && !as_lua_in_run) || signals_seen > 1;
    if (globalL && hook) lua_sethook(globalL, lstop, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
}

void as_signals_reset(void)
{
    signals_seen = 0;
    as_last_signal = 0;
    as_interrupt(0);
}

void as_install_signals(lua_State *L)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    globalL = L;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

volatile int as_error_status = 0;

int as_msghandler(lua_State *L)
{
    as_error_status = 1;
    const char *msg = lua_tostring(L, 1);
    /* an error from a callback carries its own traceback already (the
     * binding's protected call): one is enough */
    if (msg && strstr(msg, "\nstack traceback:")) return 1;
    if (!msg) {
        if (luaL_callmeta(L, 1, "__tostring") && lua_type(L, -1) == LUA_TSTRING) return 1;
        if (lua_istable(L, 1)) { /* {message=..., exit=2 | usage=true}: no traceback, its exit status */
            int isnum;
            lua_getfield(L, 1, "exit");
            lua_Integer code = lua_tointegerx(L, -1, &isnum);
            lua_getfield(L, 1, "usage");
            as_error_status = isnum && code > 0 && code < 126 ? (int)code : lua_toboolean(L, -1) ? 2 : 1;
            lua_pop(L, 2);
            lua_getfield(L, 1, "message");
            if (lua_isstring(L, -1)) return 1;
        }
        msg = lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
    }
    luaL_traceback(L, L, msg, 1);
    return 1;
}

