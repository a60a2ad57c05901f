/* The activeshell program: runs a Lua script with key=value arguments, a
 * chunk given with -e, or the interactive REPL with -i. */
#include "activeshell.h"
#include "app.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <lualib.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef AS_DATADIR
#define AS_DATADIR "/usr/local/share/activeshell"
#endif


/* The Lua state's allocator counts its bytes, so that --max-memory can cap
 * what a script may allocate (an allocation past the cap fails, and Lua
 * raises "not enough memory" where it happened). */
static size_t lua_bytes, lua_byte_cap;
static const char *cap_text; /* --max-memory as given, for messages */

static void *counting_alloc(void *ud, void *ptr, size_t osize, size_t nsize)
{
    (void)ud;
    size_t old = ptr ? osize : 0;
    if (nsize == 0) {
        free(ptr);
        lua_bytes -= old;
        return NULL;
    }
    /* the cap counts the shells' C memory too (as_memory_in_use) */
    if (lua_byte_cap && nsize > old && lua_bytes + as_memory_in_use() + (nsize - old) > lua_byte_cap) return NULL;
    void *p = realloc(ptr, nsize);
    if (p) lua_bytes = lua_bytes - old + nsize;
    return p;
}

static int l_memory(lua_State *L)
{
    lua_pushinteger(L, (lua_Integer)(lua_bytes + as_memory_in_use())); /* the shells count too */
    lua_pushinteger(L, (lua_Integer)lua_byte_cap);
    return 2;
}
/* ACTIVESHELL_COMPLETE(text) -> the REPL's completions of text (a list) */
static int l_complete(lua_State *L)
{
    return as_repl_complete(L, as_lua_arg_string(L, 1, "the text", NULL));
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: activeshell [options] [--] [FILE.lua [key=value ...]]\n"
            "  FILE.lua key=value     run a script (- reads it from stdin); arguments reach it\n"
            "                         as `arg` and through shell.args{...}; each key once;\n"
            "                         `FILE.lua --help` lists its parameters\n"
            "  -e, --execute CODE     run a chunk of Lua (before FILE, if both; several run in order)\n"
            "  -i, --interactive      the REPL (after FILE and -e, if given)\n"
            "  -m, --max-memory MB    cap the memory of the Lua state and the shells' arrays\n"
            "  -q, --quiet            no progress output\n"
            "  -v, --verbose          more output\n"
            "  -h, --help             this help\n"
            "      --version          the version\n"
            "  --                     ends the options (a script named like an option)\n"
            "exit status: 0 success, 1 error (script or run), 2 usage (an option, a script argument),\n"
            "             130 interrupted (SIGINT), 143 terminated (SIGTERM), 129 hung up (SIGHUP)\n");
}

/* A key given twice among the script's key=value arguments is a usage
 * error (the last one winning silently hides a typo). Returns 0 or 2. */
static int check_repeated_keys(int argc, char **argv, int first)
{
    for (int i = first; i < argc; i++) {
        const char *eq = strchr(argv[i], '=');
        if (!eq || eq == argv[i]) continue;
        size_t n = (size_t)(eq - argv[i]);
        for (int j = first; j < i; j++)
            if (!strncmp(argv[j], argv[i], n + 1)) {
                as_say("argument '%.*s' given twice (%s, then %s)", (int)n, argv[i], argv[j], argv[i]);
                return 2;
            }
    }
    return 0;
}

/* package.path: the lua/ folder beside the program (a build tree), then
 * the installed share folder. */
static void set_paths(lua_State *L, const char *argv0)
{
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) {
        snprintf(exe, sizeof exe, "%s", argv0);
        n = (ssize_t)strlen(exe);
    }
    exe[n] = 0;
    lua_pushstring(L, exe); /* sweeps start their workers with this program */
    lua_setglobal(L, "ACTIVESHELL_PROGRAM");
    char *slash = strrchr(exe, '/');
    if (slash) *slash = 0;
    else snprintf(exe, sizeof exe, ".");
    lua_getglobal(L, "package");
    lua_getfield(L, -1, "path");
    /* made by Lua whole: a fixed buffer of 3 PATH_MAX could not hold four
     * copies of a long program path and the old path (gcc -O1 warned) */
    lua_pushfstring(L, "%s/lua/?.lua;%s/lua/?/init.lua;%s/../share/activeshell/lua/?.lua;%s/../share/activeshell/lua/?/init.lua;%s/lua/?.lua;%s/lua/?/init.lua;%s",
                    exe, exe, exe, exe, AS_DATADIR, AS_DATADIR, lua_tostring(L, -1));
    lua_remove(L, -2);
    lua_setfield(L, -2, "path");
    lua_getfield(L, -1, "preload");
    lua_pushcfunction(L, luaopen_activeshell_core);
    lua_setfield(L, -2, "activeshell.core");
    lua_pop(L, 2);
}

/* Lua's memory error, alone or as a callback's ("in watch 'x': not enough
 * memory"): its first line is, or ends with, the message. */
static int memory_message(const char *m)
{
    static const char tail[] = "not enough memory";
    size_t n = strcspn(m, "\n"), t = sizeof tail - 1;
    return n == t ? !strncmp(m, tail, t) : n > t + 1 && !strncmp(m + n - t - 2, ": ", 2) && !strncmp(m + n - t, tail, t);
}

/* Runs the function on the stack with nargs arguments; prints the error as
 * "activeshell: message" and returns 1 on failure. */
static int docall(lua_State *L, int nargs)
{
    int base = lua_gettop(L) - nargs;
    lua_pushcfunction(L, as_msghandler);
    lua_insert(L, base);
    int rc = lua_pcall(L, nargs, 0, base);
    lua_remove(L, base);
    /* a memory error rethrown by Lua code (the progress wrapper of s:run
     * on a terminal) arrives as a plain error with the same message */
    const char *m = rc != LUA_OK ? lua_tostring(L, -1) : NULL;
    if (lua_byte_cap && (rc == LUA_ERRMEM || (m && memory_message(m)))) {
        /* where it was reached, when that is known (a callback's name) */
        const char *at = m && strncmp(m, "not enough memory", 17) ? m : "";
        as_say("the memory cap of %s MB (--max-memory: the Lua state and the shells) is reached%s%.*s",
                cap_text, *at ? ": " : "", (int)strcspn(at, "\n"), at);
        lua_pop(L, 1);
        return 1;
    }
    if (rc != LUA_OK) {
        as_put_lua_message("activeshell: ", L, as_lua_error_traced);
        lua_pop(L, 1);
        return as_lua_error_status > 0 ? as_lua_error_status : 1;
    }
    return 0;
}

static int exit_code(int failed)
{
    if (as_last_signal == SIGINT) return 130;
    if (as_last_signal == SIGTERM) return 143;
    if (as_last_signal == SIGHUP) return 129;
    return failed; /* 0, 1, or the status an error object asks for (2: usage) */
}

/* The Lua state's set-up, protected (a memory error here is reported, not
 * a panic): libraries, the program's globals and arg. Its argument is
 * the setup_args below, as a light userdata. */
typedef struct setup_args {
    char **argv;
    int argc, first_arg, verbosity;
} setup_args;

/* Every close of the Lua state (main's end, os.exit(code, true), a failed
 * start): as_lua_closing first, so that a finalizer the close runs cannot
 * make a shell (Lua gives it no finalizer then: its arrays were never
 * freed). os.exit's close went without it. */
static void close_state(lua_State *L)
{
    as_lua_closing = 1;
    as_signals_detach();
    lua_close(L);
}

/* os.exit as Lua's (loslib.c), its close the program's (close_state) */
static int os_exit(lua_State *L)
{
    int status;
    if (lua_isboolean(L, 1)) status = lua_toboolean(L, 1) ? EXIT_SUCCESS : EXIT_FAILURE;
    else status = (int)as_lua_opt_arg_integer(L, 1, "the exit status", EXIT_SUCCESS);
    if (lua_toboolean(L, 2)) close_state(L);
    exit(status);
}

/* os.execute, os.tmpname and os.exit as the program has them (app.h, above) */
static void replace_os_functions(lua_State *L)
{
    static const luaL_Reg ours[] = {{"execute", as_os_execute}, {"tmpname", as_os_tmpname}, {"exit", os_exit}, {NULL, NULL}};
    if (lua_getglobal(L, "os") == LUA_TTABLE) luaL_setfuncs(L, ours, 0);
    lua_pop(L, 1);
}

static int setup(lua_State *L)
{
    const setup_args *sa = lua_touserdata(L, 1);
    char **argv = sa->argv;
    int argc = sa->argc, first_arg = sa->first_arg, verbosity = sa->verbosity;
    luaL_openlibs(L);
    as_lua_note_std_functions(L); /* before the program replaces some */
    as_text_chunks_only(L);
    as_track_coroutines(L);
    replace_os_functions(L);
    lua_pushcfunction(L, l_memory); /* ACTIVESHELL_MEMORY() -> bytes in use, cap (0: none) */
    lua_setglobal(L, "ACTIVESHELL_MEMORY");
    lua_pushcfunction(L, l_complete);
    lua_setglobal(L, "ACTIVESHELL_COMPLETE");
    set_paths(L, argv[0]);
    lua_pushinteger(L, verbosity);
    lua_setglobal(L, "ACTIVESHELL_VERBOSITY");
    /* arg[0] = script, arg[1..] = its arguments, as lua.c does */
    lua_createtable(L, argc, 1);
    for (int i = first_arg; i < argc; i++) {
        lua_pushstring(L, argv[i]);
        lua_rawseti(L, -2, i - first_arg);
    }
    lua_setglobal(L, "arg");
    return 0;
}

/* What the command line asks for. */
typedef struct options {
    const char **code; /* the -e chunks, run in their order */
    int ncode;
    const char *file;
    int interactive, verbosity, first_arg;
} options;

/* What is wrong with the option argv[optind - 1] that getopt_long
 * refused, in one line: a long option is named in full, given an
 * argument it does not take, or abbreviated to more than one. */
static void bad_option(const char *bad, int optopt_, const struct option *longopts)
{
    if (bad && !strncmp(bad, "--", 2) && bad[2] && bad[2] != '=') {
        const char *name = bad + 2, *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        const struct option *hit = NULL;
        int hits = 0;
        char list[256] = "";
        for (const struct option *lo = longopts; lo->name; lo++) {
            if (strncmp(lo->name, name, len)) continue;
            if (strlen(lo->name) == len) { /* named in full: no abbreviation */
                hit = lo, hits = 1;
                break;
            }
            hit = lo, hits++;
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s--%s", hits > 1 ? ", " : "", lo->name);
        }
        if (hits > 1) {
            as_say("option '--%.*s' is ambiguous (%s)", (int)(len > 60 ? 60 : len), name, list);
            return;
        }
        if (hit && eq && hit->has_arg == no_argument) {
            as_say("option '--%s' takes no argument (got '%.60s')", hit->name, bad);
            return;
        }
        if (hit && !eq && hit->has_arg == required_argument) {
            as_say("option '--%s' needs an argument", hit->name);
            return;
        }
    } else if (optopt_ && strchr("em", optopt_)) {
        as_say("option '-%c' needs an argument", optopt_);
        return;
    } else if (optopt_) {
        as_say("unknown option '-%c' (see --help)", optopt_);
        return;
    }
    as_say("unknown option '%.60s%s' (see --help)", bad ? bad : "?",
            bad && strlen(bad) > 60 ? "..." : "");
}

/* Parses the options (getopt_long) into *o: -1 to go on, else the exit
 * status (0 after --help or --version, 2 for a usage error). */
static int parse_options(int argc, char **argv, options *o)
{
    enum { OPT_VERSION = 256 };
    static const struct option longopts[] = {
        {"execute", required_argument, NULL, 'e'}, {"interactive", no_argument, NULL, 'i'},
        {"max-memory", required_argument, NULL, 'm'}, {"quiet", no_argument, NULL, 'q'},
        {"verbose", no_argument, NULL, 'v'}, {"help", no_argument, NULL, 'h'},
        {"version", no_argument, NULL, OPT_VERSION}, {NULL, 0, NULL, 0}};
    *o = (options){NULL, 0, NULL, 0, 1, argc};
    o->code = malloc((size_t)argc * sizeof *o->code); /* at most one chunk an argument */
    if (!o->code) {
        as_say("out of memory");
        return 1;
    }
    opterr = 0; /* our own messages, one line each */
    int c;
    /* "+": options end at the script's name; its own arguments (even
     * --help) are the script's */
    while ((c = getopt_long(argc, argv, "+e:im:qvh", longopts, NULL)) != -1) {
        switch (c) {
        case 'h': usage(stdout); return 0;
        case OPT_VERSION: printf("activeshell %s (%s)\n", AS_VERSION, LUA_RELEASE); return 0;
        case 'e': o->code[o->ncode++] = optarg; break;
        case 'i': o->interactive = 1; break;
        case 'q': o->verbosity = 0; break;
        case 'v': o->verbosity = 2; break;
        case 'm': {
            char *end = NULL;
            double mb = strtod(optarg, &end);
            if (end == optarg || *end || !(mb > 0) || mb > 1e7) {
                as_say("--max-memory needs a size in MB greater than 0 (got '%s')", optarg);
                return 2;
            }
            lua_byte_cap = (size_t)ceil(mb * 1048576.0); /* never 0, which would mean no cap */
            cap_text = optarg;
            break;
        }
        default: bad_option(argv[optind - 1], optopt, longopts); return 2;
        }
    }
    if (optind < argc) {
        o->file = argv[optind];
        o->first_arg = optind;
        if (check_repeated_keys(argc, argv, o->first_arg + 1)) return 2;
    }
    if (!o->ncode && !o->file && !o->interactive) {
        if (isatty(0)) o->interactive = 1;
        else o->file = "-";
    }
    return -1;
}

/* A new Lua state with the program's globals and the library loaded, or
 * NULL after one line on stderr. */
static lua_State *new_state(char **argv, int argc, const options *o)
{
    lua_State *L = lua_newstate(counting_alloc, NULL);
    if (!L) {
        if (cap_text) as_say("--max-memory %s MB is too small to start", cap_text);
        else as_say("cannot create Lua state (out of memory)");
        return NULL;
    }
    as_install_warnings(L);
    as_set_memory_cap(lua_byte_cap);
    setup_args sa = {argv, argc, o->first_arg, o->verbosity};
    lua_pushcfunction(L, setup);
    lua_pushlightuserdata(L, &sa);
    if (lua_pcall(L, 1, 0, 0) != LUA_OK) { /* a cap too small to start, or no memory at all */
        if (cap_text)
            as_say("--max-memory %s MB is too small to start (%s)", cap_text, lua_tostring(L, -1));
        else as_say("cannot start: %s", lua_tostring(L, -1));
        close_state(L);
        return NULL;
    }
    as_signals_attach(L);
    /* preload the library so that -e and the REPL see `shell` */
    lua_getglobal(L, "require");
    lua_pushstring(L, "activeshell");
    lua_pushcfunction(L, as_msghandler);
    lua_insert(L, -3);
    if (lua_pcall(L, 1, 1, -3) != LUA_OK) {
        as_put_lua_message("activeshell: cannot load the Lua library: ", L, as_lua_error_traced);
        close_state(L);
        return NULL;
    }
    lua_setglobal(L, "shell");
    lua_pop(L, 1);
    return L;
}

/* A syntax error names the file as Lua cuts a long name (lobject.c,
 * luaO_chunkid: "..." and its last LUA_IDSIZE - 4 bytes): printed whole
 * (no Lua allocation here, outside any protected call). */
static void put_load_error(lua_State *L, const char *file)
{
    size_t n = strlen(file), tail = LUA_IDSIZE - 4;
    const char *m = lua_tostring(L, -1);
    if (m && n + 1 > LUA_IDSIZE && !strncmp(m, "...", 3) && !strncmp(m + 3, file + n - tail, tail) && m[3 + tail] == ':') {
        char *whole = malloc(n + strlen(m + 3 + tail) + 1);
        if (whole) {
            strcpy(whole, file);
            strcat(whole, m + 3 + tail);
            as_put_message("activeshell: ", whole, 0);
            free(whole);
            return;
        }
    }
    as_put_lua_message("activeshell: ", L, 0);
}

/* Runs the script file with its arguments: 0, or the failure's status. */
static int run_file(lua_State *L, const char *file, char **argv, int argc, int first_arg)
{
    int st = luaL_loadfilex(L, strcmp(file, "-") ? file : NULL, "t");
    if (st != LUA_OK) {
        put_load_error(L, file);
        return 1;
    }
    if (!lua_checkstack(L, argc - first_arg + 8)) { /* any number of arguments, or one clear line */
        as_say("too many script arguments (%d)", argc - first_arg - 1);
        return 2;
    }
    int n = 0;
    for (int i = first_arg + 1; i < argc; i++, n++) lua_pushstring(L, argv[i]);
    return docall(L, n);
}

/* What print and io.write left in standard output: 1, said in one line,
 * if it was lost (a full disk, a closed pipe), where an exit 0 would say
 * all went well. */
static int stdout_lost(void)
{
    int flushed = fflush(stdout) == 0, e = as_stdout_errno() ? as_stdout_errno() : errno;
    if (flushed && !ferror(stdout)) return 0;
    as_say("cannot write standard output: %s", flushed && !as_stdout_errno() ? "a write failed" : strerror(e));
    return 1;
}

/* The same check when a script leaves by os.exit, which never returns to
 * main: its status becomes 1. */
static volatile int stdout_checked = 0;
static void check_stdout_at_exit(void)
{
    if (!stdout_checked && stdout_lost()) _exit(1);
}

static lua_State *L_main;

int main(int argc, char **argv)
{
    as_install_signals();
    as_std_streams_install();
    atexit(check_stdout_at_exit);
    options o;
    int rc = parse_options(argc, argv, &o);
    if (rc >= 0 || !(L_main = new_state(argv, argc, &o))) {
        free(o.code);
        return rc >= 0 ? rc : 1;
    }
    lua_State *L = L_main;
    int failed = 0;
    for (int i = 0; i < o.ncode && !failed; i++) { /* each -e in its order, as lua does */
        char name[48]; /* the second and later named by their place: which one failed */
        if (i) snprintf(name, sizeof name, "=(command line, -e #%d)", i + 1);
        if (luaL_loadbufferx(L, o.code[i], strlen(o.code[i]), i ? name : "=(command line)", "t") != LUA_OK) {
            as_put_lua_message("activeshell: ", L, 0);
            failed = 1;
        } else failed = docall(L, 0);
    }
    if (!failed && o.file) failed = run_file(L, o.file, argv, argc, o.first_arg);
    if (!failed && o.interactive) failed = as_repl(L);
    if (!failed && !as_last_signal && stdout_lost()) failed = 1; /* (a failure already reported has its own line) */
    stdout_checked = 1;
    close_state(L);
    free(o.code);
    as_signals_end(); /* the status counts a signal up to here, the last flush's and lua_close's too */
    return exit_code(failed);
}
