/* The binding's own types and entry points, shared by its files
 * (lua_*.c) and seen by nothing else: the shell's userdata, a Lua
 * callback, and what each concern gives the others. The program's view
 * of the binding is lua_shell.h. */
#ifndef AS_LUA_BINDING_H
#define AS_LUA_BINDING_H

#include "activeshell.h"
#include "lua_shell.h"

#include <lua.h>
#include <stdint.h>

#define SHELL_MT "activeshell.shell"
#define VIEW_MT "activeshell.view"
#define STATS_MT "activeshell.runstats"

/* The userdata of a shell. L and self are set while a run is in progress so
 * that hooks can call back into the running thread with the shell. */
typedef struct lshell {
    as_shell *s;
    lua_State *L;    /* thread running s:run, NULL when idle */
    int self;        /* stack index of the shell userdata in L */
    int running;
    int closed;      /* closed (<close>): no method takes it any more; its arrays (s) are
                      * freed once no C code can hold them (release_closed) */
    int err_ref;     /* message of the callback that failed */
    long budget;     /* instruction budget per callback (0: none) */
} lshell;

/* A Lua function registered as a hook, watch or trigger predicate. */
typedef struct lcallback {
    lshell *owner;
    lua_State *main;
    int ref;
    char what[48];
    uint64_t print;  /* a hook's own values when it was installed (as_lua_upvalue_print) */
    int told_value_stop; /* its note on a stop by a value that is not a boolean was written */
} lcallback;

/* lua_callbacks.c: a Lua function as a C callback (NULL when there is no
 * memory for it; it never raises), its free, and the trampolines the run
 * loop calls (each runs the function protected, keeps its error for the
 * run to raise, and stops the run when the callback closed its shell). */
lcallback *as_lua_new_callback(lua_State *L, lshell *ls, int fn_index, const char *what);
/* "file:line@file:line": where the function is defined, and where s:on
 * was called; "" for a C function */
void as_lua_function_origin(lua_State *L, int fn_index, char *out, size_t len);
/* Closures of one line (a loop's): where the shell has a Lua hook of that
 * origin already, "#" and 8 hex digits of the new one's print end the
 * origin, and that of each such hook that has none yet (its own print).
 * The print (as_lua_upvalue_print, taken at the install) hashes the
 * function's upvalues that are numbers, strings or booleans (the loop's
 * variable), the rest by type. A resumed run's closures installed in
 * another order (a loop over pairs) then keep their own states (they
 * swapped them, a removed one's too); a hook alone on its line keeps the
 * plain origin, so a value that differs between a run and its resume (a
 * file name) changes nothing. */
uint64_t as_lua_upvalue_print(lua_State *L, int fn_index);
void as_lua_tell_closures(lshell *ls, uint64_t print, char *origin, size_t len);
/* A thread's hook as lua_sethook takes it, kept to be put back: a
 * callback's budget or a run sets its own over the one it found (an outer
 * callback's budget) */
typedef struct as_lua_hook {
    lua_Hook fn;
    int mask, count;
} as_lua_hook;
as_lua_hook as_lua_hook_get(lua_State *L);
void as_lua_hook_put(lua_State *L, as_lua_hook h);
void as_lua_free_callback(void *ud);
int as_lua_hook_tramp(as_shell *s, void *ud);
int as_lua_pred_tramp(as_shell *s, void *ud);
int as_lua_watch_tramp(as_shell *s, const as_crossing *c, int n, int initial, void *ud);

/* lua_args.c: n bytes of s on stderr, control characters and bytes of
 * no UTF-8 character escaped as messages are (as_lua_escape_byte: a note
 * names what a script named, one line of text whatever the name holds);
 * as_lua_utf8_cut: the length of s's
 * first max bytes or fewer that splits no character (n when n <= max) */
void as_lua_put_escaped(const char *s, size_t n);
size_t as_lua_utf8_cut(const char *s, size_t n, size_t max);

/* lua_callbacks.c: what[size] = "<kind> '<name>'", the name cut at a
 * character with "..." where it is too long, so the quote closes */
void as_lua_callback_what(char *what, size_t size, const char *kind, const char *name);

/* lua_options.c: a boolean option (def when absent) and a positive,
 * finite, normal number (an error naming what otherwise). */
int as_lua_opt_bool(lua_State *L, int t, const char *k, int def);
double as_lua_check_positive(lua_State *L, double v, const char *what);

/* lua_triggers.c: the trigger of the trigger table at t, read once (its
 * predicates become callbacks of ls); raises on a bad table, leaking
 * nothing. */
as_trigger *as_lua_parse_trigger(lua_State *L, lshell *ls, int t);

/* lua_views.c: the views' metatable, and their names into the getters
 * table at index getters (name -> view number); pushes the (cached) view
 * number f of the shell ls at index 1, 0 when f names no view. */
void as_lua_register_views(lua_State *L, int getters);
int as_lua_push_view(lua_State *L, lshell *ls, lua_Integer f);

/* lua_run_observers.c: core.on_run and core.after_run (the module's
 * functions); a run's start calls the observer (the registry ref of what
 * it gave, or LUA_NOREF), its end closes that (1: the interrupt stopped
 * it, left on the stack), and once the shell is let go the after-run
 * function gets the reason (1 likewise). */
int as_lua_set_on_run(lua_State *L);
int as_lua_set_after_run(lua_State *L);
int as_lua_run_started(lua_State *L, const as_run_def *def, const as_shell *s);
int as_lua_run_observer_close(lua_State *L, int ref);
int as_lua_run_ended(lua_State *L, const char *reason);

#endif
