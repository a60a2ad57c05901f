/* Entry points of the Lua binding: for the program (src/app: main.c,
 * repl.c, ...) and for the binding's own files, which share its private
 * types through lua_binding.h as well. Nothing here shows the core's
 * structs: src/app is compiled without src/core on its include path. */
#ifndef AS_LUA_SHELL_H
#define AS_LUA_SHELL_H

#include <lua.h>
#include <signal.h>

/* Opens the module "activeshell.core". */
int luaopen_activeshell_core(lua_State *L);

/* 1 while a shell is running inside s:run or s:step. */
extern volatile sig_atomic_t as_lua_in_run;

/* Set by main just before lua_close: a shell made then (by a finalizer
 * that close runs) would never be freed, since Lua registers no finalizer
 * during close, so globe{}, a clone and a load refuse it. */
extern int as_lua_closing;

/* For the binding's other files (lua_*.c): the shell at stack index i
 * (raises a Lua error if it is not one), and a new shell userdata that
 * takes ownership of s. */
struct as_shell;
struct as_shell *as_lua_check_shell(lua_State *L, int i);
int as_lua_push_shell(lua_State *L, struct as_shell *s);
void as_lua_memory_pressure(lua_State *L, const struct as_shell *s);

/* Option tables: the number at field k of the table at index t (def when
 * absent; an error naming the field when not a number), and a check that
 * every key of the table is one of `known` (NULL-terminated). */
double as_lua_opt_number(lua_State *L, int t, const char *k, double def);
const char *as_lua_field_string(lua_State *L, const char *k);
void as_lua_check_options(lua_State *L, int t, const char *const *known, const char *fname);
int as_lua_usage_error(lua_State *L, const char *msg); /* raises {message, usage = true, exit = 2} */
/* Pushes the program's error object for the message at index m: {message=,
 * exit=status, usage=true when usage}, with util.Error's metatable (so
 * util.is_error and tostring know it); as_lua_usage_error raises one. */
void as_lua_push_error(lua_State *L, int m, int status, int usage);
int as_lua_usagef(lua_State *L, const char *fmt, ...); /* the same, formatted as lua_pushfstring */
/* Option k (at the top of the stack) is not a value of the kind expected:
 * a usage error naming the function and the option. */
int as_lua_bad_field(lua_State *L, const char *k, const char *expected);
/* Argument i as the index of one of names (NULL-terminated), else a usage
 * error naming what it is ("point") and the one meant. */
int as_lua_check_choice(lua_State *L, int i, const char *what, const char *const *names);
/* Arguments (lua_args.c): argument i of the running C function as the
 * type named (what luaL_check* took), else a usage error in one line at
 * the script's line, "NAME: argument #N (WHAT) must be a string (got no
 * value)"; the opt_ forms give def for none or nil. as_lua_arg_error
 * raises "NAME: argument #N (WHAT) PROBLEM" for a wrong value. */
int as_lua_arg_error(lua_State *L, int i, const char *what, const char *problem);
int as_lua_arg_expected(lua_State *L, int i, const char *what, const char *expected);
const char *as_lua_arg_string(lua_State *L, int i, const char *what, size_t *len);
const char *as_lua_opt_arg_string(lua_State *L, int i, const char *what, const char *def, size_t *len);
lua_Number as_lua_arg_number(lua_State *L, int i, const char *what);
lua_Number as_lua_opt_arg_number(lua_State *L, int i, const char *what, lua_Number def);
lua_Integer as_lua_arg_integer(lua_State *L, int i, const char *what);
lua_Integer as_lua_opt_arg_integer(lua_State *L, int i, const char *what, lua_Integer def);
void as_lua_arg_type(lua_State *L, int i, const char *what, int t);
void *as_lua_arg_udata(lua_State *L, int i, const char *tname, const char *what);
const char *as_lua_push_got(lua_State *L, int i); /* "no value", "number 42", "activeshell.view", ... */
const char *as_lua_push_shown(lua_State *L, int i); /* "42", "x", else as as_lua_push_got: never an address */
/* Pushes "file:line: " of the script line that called the running C
 * function, through C callers between (pcall(s.run, s, t): luaL_where's
 * level 1 is pcall, which has no line), or "" when none has one. */
void as_lua_where(lua_State *L);
/* The one rule of "did you mean" (lua_options.c; util.nearest is it too):
 * the index of the name of names[0..n) (lens[i] bytes each) a slip of
 * the keyboard away from k (len bytes), or -1; and the name of the
 * NULL-terminated list known nearest the string k, or NULL. */
int as_lua_nearest(const char *k, size_t len, int n, const char *const *names, const size_t *lens);
const char *as_lua_nearest_name(const char *k, const char *const *known);

/* Pushes what a run returns to Lua: the reason and a stats table (steps,
 * force_evals, wall_s, t, A, AR, reason, message); returns 2. */
struct as_run_stats;
int as_lua_push_run_result(lua_State *L, struct as_shell *s, const struct as_run_stats *st);

/* lua_shell.c: the shell's metatables and the module's functions into
 * the table at index mod; pushes the methods table and returns its index. */
int as_lua_register_shell(lua_State *L, int mod);

/* Properties (lua_props.c and others): s.name read by get(L) with the
 * shell at 1, written by set(L) with the shell at 1, key 2, value 3
 * (NULL: read-only). Both are called directly from __index/__newindex. */
typedef struct as_lua_prop {
    const char *name;
    lua_CFunction get, set;
} as_lua_prop;
void as_lua_add_props(lua_State *L, const as_lua_prop *props);
/* The one message handler (callbacks, the program, the REPL): an error
 * object's message without a traceback, else the message with one (not
 * a second one); as_lua_error_status is the exit status it asks for (an
 * object's `exit`, 2 for `usage`, else 1). */
int as_lua_msghandler(lua_State *L);
/* lua_std_errors.c: Lua's standard functions noted (right after
 * luaL_openlibs); an error one of them raised at a script's call, at
 * index 1 of a message handler, made the one-line error object of its
 * class (exit 2 for a wrong argument, 1 for a file's or a coroutine's
 * state; its files' names as Lua cut them): 1, else 0 and nothing
 * changed */
void as_lua_note_std_functions(lua_State *L);
int as_lua_std_error(lua_State *L);
/* ... and the error at L's top that a coroutine co resumed from L gave:
 * died when co died by it (not a resume refused). A standard function's
 * error noted, so that the handler knows it when it reaches the top
 * (passed on by wrap, or by assert(coroutine.resume(co))) */
void as_lua_coroutine_error(lua_State *L, lua_State *co, int died);
void as_lua_full_sources(lua_State *L);
/* lua_args.c: the one escape of the program's messages and notes for
 * byte c: "\\n", "\\r", or "\\ddd" (decimal, as a Lua string writes it)
 * for another control byte, a tab kept; with always, "\\ddd" for any
 * byte but a tab (a byte of no UTF-8 character in a note). NULL: c is
 * written as it is. e is where a "\\ddd" is made (8 bytes). */
const char *as_lua_escape_byte(unsigned char c, int always, char e[8]); /* the cut file names ("...tail") in the string on the top, put back whole */
extern volatile int as_lua_error_status;
/* 1 when the handler's message ends with a traceback (a script's error),
 * 0 for the library's error objects (their one line) */
extern volatile int as_lua_error_traced;
/* Raises an output's or input's failure as an error object (one line). */
int as_lua_io_error(lua_State *L, const char *fmt, ...);
/* lua_temp_dirs.c: the folder of temporary files, $TMPDIR or /tmp; a new
 * empty file there, stem XXXXXX suffix, made by mkstemps(3): its name
 * pushed and 0, or the errno and nothing pushed. */
const char *as_lua_temp_base(void);
int as_lua_push_temp_file(lua_State *L, const char *stem, const char *suffix);
/* A file name argument: a string, not empty, without a NUL (lua_files.c). */
const char *as_lua_check_path(lua_State *L, int i, const char *what);
/* Shared value checks: a turn angle name (1 exact, 0 chord); threads. */
int as_lua_check_angle(lua_State *L, int idx);
void as_lua_set_threads(lua_State *L, struct as_shell *s, int idx);

#endif
