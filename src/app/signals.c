/* The program's signals and its one Lua message handler, shared by the
 * batch mode (main.c) and the REPL (repl.c). */
#include "activeshell.h"
#include "app.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* the state whose Lua code a signal may stop; NULL before it exists and
 * from just before its close (as_signals_detach) */
static _Atomic(lua_State *) globalL;
static atomic_int handlers_in; /* handlers running now (one may run on another thread: OpenMP's) */

volatile sig_atomic_t as_last_signal = 0;

/* Raised by the hook: an error object ({message=, interrupt=true}), so the
 * program prints one line, not the traceback of wherever the Lua code was
 * (a second signal while the outputs are closed); the exit status is the
 * signal's. The field travels with the copy a callback's error makes ("in
 * watch 'x': interrupted!", lua_callbacks.c), so util.is_interrupt still
 * knows it there. */
static int interrupt_tostring(lua_State *L)
{
    lua_getfield(L, 1, "message");
    return 1;
}

/* set while a signal's stop is wanted: a coroutine whose hook was armed
 * but that yielded before it fired must not stop at a later resume */
static volatile sig_atomic_t stop_wanted = 0;

static void lstop(lua_State *L, lua_Debug *ar)
{
    (void)ar;
    lua_sethook(L, NULL, 0, 0);
    if (!stop_wanted) return;
    lua_createtable(L, 0, 2);
    lua_pushliteral(L, "interrupted!");
    lua_setfield(L, -2, "message");
    lua_pushboolean(L, 1);
    lua_setfield(L, -2, "interrupt");
    if (luaL_newmetatable(L, "activeshell.interrupt")) { /* tostring(err) in a script's pcall */
        lua_pushcfunction(L, interrupt_tostring);
        lua_setfield(L, -2, "__tostring");
    }
    lua_setmetatable(L, -2);
    lua_error(L);
}

/* The first signal sets a flag: a run stops at the next step boundary, and
 * a run started later returns at once, so a batch script still reports
 * its result. Lua code is stopped by a hook at its next instruction only
 * when that is what the user means: at the REPL outside a run (a runaway
 * loop), or at a second signal (a runaway callback, a script that ignores
 * the first). */
volatile sig_atomic_t as_repl_active = 0;
static volatile sig_atomic_t signals_seen = 0;

/* The third signal, a second or more after the second, ends the program
 * at once, as a kill does: the stop the second armed is a Lua hook, and
 * no hook reaches a finalizer (Lua runs __gc with hooks off, also at the
 * program's end), a C function that does not return (a string.find of
 * exponential backtracking) or a loop whose pcall catches the stop. The
 * pause keeps a fast double press from cutting the orderly stop short. */
static struct timespec second_at;
/* Not while the line editor handles a key: a Tab that lists 100,000
 * names (or waits for its "y or n") returns on its own, and three presses
 * of Ctrl-C there ended the REPL (make fuzz-tty, seed 900007). Lua code
 * the completion runs (an __index on the path) clears it again. */
volatile sig_atomic_t as_line_editing = 0;

static void end_at_once(int sig)
{
    static const char msg[] = "activeshell: a third signal: ending at once (the code running did not stop at the "
                              "second: a finalizer, a C function, or a pcall that catches the stop); outputs are left "
                              "as a killed run leaves them\n";
    ssize_t w = write(2, msg, sizeof msg - 1);
    (void)w;
    _exit(128 + sig);
}

static void on_signal(int sig)
{
    atomic_fetch_add(&handlers_in, 1);
    as_last_signal = sig;
    as_interrupt(1);
    signals_seen++;
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (signals_seen == 2) second_at = now;
    if (signals_seen > 2 && !as_line_editing && (now.tv_sec - second_at.tv_sec) + (now.tv_nsec - second_at.tv_nsec) * 1e-9 >= 1.0)
        end_at_once(sig);
    int hook = (as_repl_active && !as_lua_in_run) || signals_seen > 1;
    lua_State *L = atomic_load(&globalL); /* read once: the close may clear it meanwhile */
    if (L && hook) {
        stop_wanted = 1;
        /* every thread of the chain: the one running stops at once, and
         * each resumer as the error reaches it (coroutine.resume returns it) */
        lua_sethook(L, lstop, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
        int n = as_nrunning < AS_RUNNING_MAX ? as_nrunning : AS_RUNNING_MAX;
        for (int i = 0; i < n; i++)
            if (as_running[i]) lua_sethook(as_running[i], lstop, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
    }
    atomic_fetch_sub(&handlers_in, 1);
}

void as_signals_reset(void)
{
    stop_wanted = 0;
    signals_seen = 0;
    as_last_signal = 0;
    as_interrupt(0);
}

/* First thing in main: a signal that came before the handlers (while the
 * Lua state was made and its libraries opened) killed the program with no
 * message and no result line. Until as_signals_attach it only sets the
 * flags, so a run started later returns at once, as after any first
 * signal. */
void as_install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    /* a hangup (the terminal closed, ssh gone) as SIGTERM: it killed a run
     * with no checkpoint, no result line, and the REPL's history unsaved;
     * under nohup (ignored from the start) it stays ignored */
    struct sigaction old;
    if (sigaction(SIGHUP, NULL, &old) == 0 && old.sa_handler != SIG_IGN) sigaction(SIGHUP, &sa, NULL);
}

void as_signals_attach(lua_State *L) { atomic_store(&globalL, L); }

/* Just before the state's close: a signal from now on only sets the flags.
 * The handler pointed at the state until the end (a second signal during
 * os.exit's exit handlers, after lua_close, set a hook in freed memory);
 * one running on another thread is waited for (microseconds). */
void as_signals_detach(void)
{
    atomic_store(&globalL, NULL);
    while (atomic_load(&handlers_in) > 0) sched_yield();
}

/* Last thing in main: the signals are blocked and one still pending is
 * taken as received, so that the exit status says it. A signal that came
 * after the status was chosen (during the last flush of standard output
 * or lua_close) was lost: exit 0. */
void as_signals_end(void)
{
    sigset_t set, pending;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGHUP);
    sigprocmask(SIG_BLOCK, &set, NULL);
    if (!as_last_signal && sigpending(&pending) == 0) {
        if (sigismember(&pending, SIGINT)) as_last_signal = SIGINT;
        else if (sigismember(&pending, SIGTERM)) as_last_signal = SIGTERM;
        else if (sigismember(&pending, SIGHUP)) as_last_signal = SIGHUP;
    }
}

/* The one message handler is the binding's (lua_shell.c). */
int as_msghandler(lua_State *L)
{
    return as_lua_msghandler(L);
}

