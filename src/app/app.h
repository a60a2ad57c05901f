/* The program's own parts (main.c, repl.c, signals.c, chunks.c, streams.c, ...): they reach the
 * core only through include/activeshell.h and Lua through lua_shell.h. */
#ifndef AS_APP_H
#define AS_APP_H

#include <lua.h>
#include <signal.h>
#include <stdio.h>

/* The REPL (repl.c): reads, evaluates and prints until end of input
 * (returns 1 when SIGTERM ended it, or when input that is not a terminal
 * had a chunk fail or could not be read); as_repl_complete pushes the list of
 * completions of a text, as Tab offers them. */
int as_repl(lua_State *L);
int as_repl_complete(lua_State *L, const char *text);

/* coroutines.c: coroutine.resume and coroutine.wrap, as Lua's, that keep
 * the chain of coroutines being resumed (as_running[0 .. as_nrunning-1],
 * the innermost last) so that a signal's hook reaches the one running. */
#define AS_RUNNING_MAX 256
extern lua_State *volatile as_running[AS_RUNNING_MAX];
extern volatile sig_atomic_t as_nrunning;
void as_track_coroutines(lua_State *L);

/* chunks.c: load, loadfile, dofile and require's Lua searcher load text
 * chunks only (a binary chunk is not verified by Lua and can crash it). */
void as_text_chunks_only(lua_State *L);

/* signals.c, shared by main.c and repl.c: message handler adding a traceback, and
 * the SIGINT/SIGTERM set-up that stops runs at a step boundary. */
int as_msghandler(lua_State *L);
void as_install_signals(void);               /* first thing in main */
void as_signals_attach(lua_State *L);         /* the state a second signal stops */
void as_signals_detach(void);                 /* before its close: signals only set the flags */
void as_signals_end(void);                    /* last thing in main: later signals blocked, a pending one counted */
extern volatile sig_atomic_t as_last_signal;
extern volatile sig_atomic_t as_repl_active; /* 1 while the REPL runs */
/* 1 while the line editor handles a key (its own code, which returns):
 * a third signal then never ends the program at once (signals.c) */
extern volatile sig_atomic_t as_line_editing;
void as_signals_reset(void);                  /* the REPL, at each prompt */

/* Lua's os functions as the program has them (main.c puts them in os):
 * execute.c: os.execute as Lua's, without system(3), which ignores SIGINT
 * in the program while the command runs (a Ctrl-C was lost to it);
 * tmpname.c: os.tmpname as Lua's, under $TMPDIR when it is set (Lua's
 * hard-codes /tmp). */
int as_os_execute(lua_State *L);
int as_os_tmpname(lua_State *L);

/* streams.c: standard output and standard error through a writer that
 * goes on after a signal cut a write (EINTR), installed first thing in
 * main (and so under Lua's print, io.stdout, io.stderr and the messages);
 * as_stdout_plain and as_stderr_plain are the C library's own streams,
 * for libedit, which needs their file descriptors; as_stdout_errno is
 * standard output's first failed write's errno, 0 if none. */
void as_std_streams_install(void);
FILE *as_stdout_plain(void);
FILE *as_stderr_plain(void);
int as_stdout_errno(void);

/* messages.c: a message on one line, its control characters escaped.
 * as_put_message prints prefix and message, keeping the lines of a
 * traceback the message handler appended (traced: as_lua_error_traced);
 * as_say prints "activeshell: " and a formatted message. */
void as_put_escaped(FILE *f, const char *m, size_t n);
void as_put_message(const char *prefix, const char *m, int traced);
void as_put_lua_message(const char *prefix, lua_State *L, int traced); /* the string atop L's stack, whole */
void as_say(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void as_install_warnings(lua_State *L); /* warn(), off until warn("@on") */

#endif
