/* Entry points of the Lua binding, for the program (main.c, repl.c). */
#ifndef AS_LUA_SHELL_H
#define AS_LUA_SHELL_H

#include <lua.h>
#include <signal.h>

/* Opens the module "activeshell.core". */
int luaopen_activeshell_core(lua_State *L);

/* 1 while a shell is running inside s:run or s:step. */
extern volatile sig_atomic_t as_lua_in_run;

/* For the binding's other files (lua_*.c): the shell at stack index i
 * (raises a Lua error if it is not one), and a new shell userdata that
 * takes ownership of s. */
struct as_shell;
struct as_shell *as_lua_check_shell(lua_State *L, int i);
int as_lua_push_shell(lua_State *L, struct as_shell *s);

/* Option tables: the number at field k of the table at index t (def when
 * absent; an error naming the field when not a number), and a check that
 * every key of the table is one of `known` (NULL-terminated). */
double as_lua_opt_number(lua_State *L, int t, const char *k, double def);
void as_lua_check_options(lua_State *L, int t, const char *const *known, const char *fname);

/* Pushes what a run returns to Lua: the reason and a stats table (steps,
 * force_evals, wall_s, t, A, AR, reason, message); returns 2. */
struct as_run_stats;
int as_lua_push_run_result(lua_State *L, struct as_shell *s, const struct as_run_stats *st);

/* Registers the functions of the binding's other files: module table at
 * index mod, shell methods table at index methods (lua_extras.c). */
void as_lua_register_extras(lua_State *L, int mod, int methods);

/* The REPL (repl.c): reads, evaluates and prints until end of input
 * (returns 1 when SIGTERM ended it); as_repl_complete pushes the list of
 * completions of a text, as Tab offers them. */
int as_repl(lua_State *L);
int as_repl_complete(lua_State *L, const char *text);

/* Shared by main.c and repl.c: message handler adding a traceback, and
 * the SIGINT/SIGTERM set-up that stops runs at a step boundary. */
int as_msghandler(lua_State *L);
void as_install_signals(lua_State *L);
extern volatile sig_atomic_t as_last_signal;
extern volatile sig_atomic_t as_repl_active; /* 1 while the REPL runs */
void as_signals_reset(void);                  /* the REPL, at each prompt */

#endif
