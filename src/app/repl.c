/* The interactive REPL, after lua.c: a line is first tried as
 * `return <line>` so that expressions echo their values (tables as a flat,
 * shallow listing); an incomplete chunk asks for a continuation line;
 * errors return to the prompt; Ctrl-C stops a run at a step boundary, or
 * drops the pending input at the prompt; SIGTERM at the prompt ends the
 * program (143). Tab completes Lua names. On a terminal, lines are read
 * with libedit and kept in ~/.activeshell_history ($ACTIVESHELL_HISTORY);
 * from a pipe or a file, lines are read plainly until end of input, and a
 * chunk that failed makes the exit status 1. */
#include "activeshell.h"
#include "app.h"
#include "lua_shell.h"

#include <editline/readline.h>
#include <errno.h>
#include <sys/select.h>
#include <sys/stat.h>
#include <lauxlib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define EOFMARK "<eof>"

static int incomplete(lua_State *L, int status)
{
    if (status == LUA_ERRSYNTAX) {
        size_t lmsg;
        const char *msg = lua_tolstring(L, -1, &lmsg);
        if (lmsg >= sizeof EOFMARK - 1 && !strcmp(msg + lmsg - (sizeof EOFMARK - 1), EOFMARK)) {
            lua_pop(L, 1);
            return 1;
        }
    }
    return 0;
}

enum { LINE_OK, LINE_EOF, LINE_INTERRUPTED, LINE_TERMINATED };

static int tty_in;   /* stdin is a terminal: libedit; else plain reads */
static lua_State *complete_L;

/* A signal that arrived while waiting for input: SIGINT drops the input,
 * SIGTERM or SIGHUP ends the REPL (main's exit status: 143 or 129). */
static int ending_signal;
static int signal_status(lua_State *L)
{
    int sig = as_last_signal;
    as_signals_reset();
    lua_sethook(L, NULL, 0, 0); /* armed by the signal; nothing to stop */
    if (sig == SIGTERM || sig == SIGHUP) {
        ending_signal = sig;
        return LINE_TERMINATED;
    }
    return LINE_INTERRUPTED;
}

/* libedit's callback interface, so that a signal during select() is seen
 * here at once. */
static char *got_line;
static int line_ready;

static void on_line(char *line)
{
    got_line = line;
    line_ready = 1;
    rl_callback_handler_remove();
}

/* A signal seen while a line was being read: the line is given up. */
static int leave_prompt(lua_State *L)
{
    int st = signal_status(L);
    rl_callback_handler_remove();
    fputs(st == LINE_INTERRUPTED ? "^C\n" : "\n", stdout);
    fflush(stdout);
    return st;
}

static int read_tty(lua_State *L, const char *prompt, char **out)
{
    line_ready = 0;
    got_line = NULL;
    rl_callback_handler_install(prompt, on_line);
    while (!line_ready) {
        fd_set fds;
        FD_ZERO(&fds);
        FD_SET(0, &fds);
        int r = select(1, &fds, NULL, NULL, NULL);
        if (r < 0 && errno == EINTR) {
            if (as_last_signal) return leave_prompt(L);
            continue;
        }
        if (r < 0) break;
        as_line_editing = 1;
        rl_callback_read_char();
        as_line_editing = 0;
        /* one that came while a key ran code (Tab's completion): seen now */
        if (as_last_signal && !line_ready) return leave_prompt(L);
    }
    if (!line_ready || !got_line) {
        if (!line_ready) rl_callback_handler_remove();
        return LINE_EOF;
    }
    *out = got_line;
    return LINE_OK;
}

static int line_had_nul; /* a plain line held a NUL: its chunk is read to its end and dropped */
/* Input that is not a terminal (a pipe, a file): a chunk that failed, or
 * input that could not be read, makes the exit status 1 at its end, as a
 * script's error does (it was 0, so `... | activeshell -i` passed in CI) */
static int plain_failed;

/* A pipe or a file: one line with getline (no prompt, no editing). */
static int read_plain(lua_State *L, char **out)
{
    char *buf = NULL;
    size_t cap = 0;
    for (;;) {
        errno = 0;
        ssize_t n = getline(&buf, &cap, stdin);
        if (n >= 0) {
            if (n > 0 && buf[n - 1] == '\n') buf[n - 1] = 0, n--;
            /* the text before the NUL still shapes the chunk (where it
             * ends); the chunk is read to its end and not run */
            if (memchr(buf, 0, (size_t)n)) line_had_nul = 1;
            *out = buf;
            return LINE_OK;
        }
        if (errno == EINTR && as_last_signal) {
            clearerr(stdin);
            free(buf);
            return signal_status(L);
        }
        if (errno == EINTR) {
            clearerr(stdin);
            continue;
        }
        if (ferror(stdin)) { /* a closed stdin (EBADF), a folder (EISDIR): said, not taken for its end */
            as_say("cannot read standard input: %s", strerror(errno ? errno : EIO));
            plain_failed = 1;
        }
        free(buf);
        return LINE_EOF;
    }
}

static int read_line(lua_State *L, const char *prompt, char **out)
{
    *out = NULL;
    if (as_last_signal) return signal_status(L); /* came during the last chunk's output */
    return tty_in ? read_tty(L, prompt, out) : read_plain(L, out);
}

/* Each chunk typed is a scope of its own, so a local ends with it:
 * `local s = shell.globe{}` then `s:step()` found s nil, unsaid. The
 * first chunk of a session that begins with `local` and runs says so. */
static int said_local;
static int begins_with_local(const char *chunk)
{
    while (*chunk == ' ' || *chunk == '\t') chunk++;
    return !strncmp(chunk, "local", 5) && (chunk[5] == ' ' || chunk[5] == '\t');
}

/* Compiles buf, first as an expression to echo, then as statements. */
static int load_chunk(lua_State *L, const char *buf)
{
    const char *ret = lua_pushfstring(L, "return %s;", buf);
    int status = luaL_loadbufferx(L, ret, strlen(ret), "=stdin", "t");
    lua_remove(L, -2);
    if (status == LUA_OK) return status;
    lua_pop(L, 1);
    return luaL_loadbufferx(L, buf, strlen(buf), "=stdin", "t");
}

/* ---- echo of results: a table as its keys and values, one level deep */

static int is_name(const char *s)
{
    if (!s || !(*s == '_' || (*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z'))) return 0;
    for (s++; *s; s++)
        if (!(*s == '_' || (*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9'))) return 0;
    return 1;
}

/* Pushes a short rendering of the value at idx: strings quoted, a nested
 * table as {...} with its size. */
static void push_brief(lua_State *L, int idx)
{
    idx = lua_absindex(L, idx);
    if (lua_type(L, idx) == LUA_TSTRING) {
        lua_getglobal(L, "string");
        lua_getfield(L, -1, "format");
        lua_remove(L, -2);
        lua_pushstring(L, "%q");
        lua_pushvalue(L, idx);
        if (lua_pcall(L, 2, 1, 0) != LUA_OK) {
            lua_pop(L, 1);
            lua_pushvalue(L, idx);
        }
    } else if (lua_type(L, idx) == LUA_TTABLE && !luaL_getmetafield(L, idx, "__tostring")) {
        lua_Integer n = 0;
        lua_pushnil(L);
        while (lua_next(L, idx)) n++, lua_pop(L, 1);
        lua_pushfstring(L, "{...%d}", (int)n);
    } else {
        if (lua_type(L, idx) == LUA_TTABLE) lua_pop(L, 1); /* the __tostring found */
        luaL_tolstring(L, idx, NULL);
    }
}

static int key_order(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

#define TABLE_SHOWN 60 /* entries listed; the rest are counted */
#define VERTICES_SHOWN 12 /* a vertex view's vertices listed, their coordinates in 6 digits */

static int push_layout(lua_State *L, int idx, int count, int more);

/* Pushes the listing of the table at 1: the array part in order, then
 * the other keys sorted; on one line when it fits in 80 columns, else one
 * entry a line. Arg 2, when given, is the length of the list the table
 * begins (a view's, of which it holds the first TABLE_SHOWN). Runs under
 * lua_pcall (print_results; l_view_listing's call is inside its own). */
static int l_table_listing(lua_State *L)
{
    as_lua_arg_type(L, 1, "the table", LUA_TTABLE);
    lua_Integer n = lua_isinteger(L, 2) ? lua_tointeger(L, 2) : (lua_Integer)lua_rawlen(L, 1);
    lua_settop(L, 1);
    int count = 0, more = 0;
    lua_newtable(L); /* 2: entries (strings) */
    for (lua_Integer i = 1; i <= n; i++) {
        if (count >= TABLE_SHOWN) {
            more++;
            continue;
        }
        lua_rawgeti(L, 1, i);
        push_brief(L, -1);
        lua_rawseti(L, 2, ++count);
        lua_pop(L, 1);
    }
    /* the other keys: each entry "key = value", sorted by its text (two
     * keys may render alike, {[{}] = 1, [{}] = 2}: each keeps its value) */
    int nk = 0;
    lua_newtable(L); /* 3: entries "key = value", in order found */
    lua_pushnil(L);
    while (lua_next(L, 1)) {
        int array_key = lua_isinteger(L, -2) && lua_tointeger(L, -2) >= 1 && lua_tointeger(L, -2) <= n;
        if (!array_key) {
            if (lua_type(L, -2) == LUA_TSTRING && is_name(lua_tostring(L, -2))) lua_pushvalue(L, -2);
            else {
                push_brief(L, -2);
                lua_pushfstring(L, "[%s]", lua_tostring(L, -1));
                lua_remove(L, -2);
            }
            push_brief(L, -2);
            lua_pushfstring(L, "%s = %s", lua_tostring(L, -2), lua_tostring(L, -1));
            lua_rawseti(L, 3, ++nk);
            lua_pop(L, 2); /* the rendered key and value */
        }
        lua_pop(L, 1);
    }
    const char **keys = lua_newuserdatauv(L, sizeof *keys * (size_t)(nk ? nk : 1), 0);
    for (int i = 0; i < nk; i++) {
        lua_rawgeti(L, 3, i + 1);
        keys[i] = lua_tostring(L, -1); /* kept alive by table 3 */
        lua_pop(L, 1);
    }
    qsort(keys, (size_t)nk, sizeof *keys, key_order);
    for (int i = 0; i < nk; i++) {
        if (count >= TABLE_SHOWN) {
            more++;
            continue;
        }
        lua_pushstring(L, keys[i]);
        lua_rawseti(L, 2, ++count);
    }
    return push_layout(L, 2, count, more);
}

/* Pushes the entries (strings) 1..count of the table at idx between
 * braces, and "... (more more)": on one line when they fit in 80 columns,
 * else filling lines of up to 78. */
static int push_layout(lua_State *L, int idx, int count, int more)
{
    idx = lua_absindex(L, idx);
    luaL_Buffer parts;
    size_t width = 2;
    for (int i = 1; i <= count; i++) {
        lua_rawgeti(L, idx, i);
        width += lua_rawlen(L, -1) + 2;
        lua_pop(L, 1);
    }
    int one_line = width <= 80 && !more;
    luaL_buffinit(L, &parts);
    luaL_addstring(&parts, "{");
    size_t col = 1; /* entries fill lines of up to 78 columns */
    for (int i = 1; i <= count; i++) {
        lua_rawgeti(L, idx, i);
        size_t len = lua_rawlen(L, -1);
        if (!one_line && (i == 1 || col + len + 2 > 78)) {
            luaL_addstring(&parts, "\n  ");
            col = 2;
        } else if (i > 1) {
            luaL_addstring(&parts, " ");
            col++;
        }
        luaL_addvalue(&parts);
        col += len;
        if (i < count || more) luaL_addstring(&parts, ","), col++;
    }
    if (more) {
        lua_pushfstring(L, "\n  ... (%d more)", more);
        luaL_addvalue(&parts);
    }
    if (!one_line && count) luaL_addstring(&parts, "\n");
    luaL_addstring(&parts, "}");
    luaL_pushresult(&parts);
    return 1;
}

/* A vertex view (arg 1, of n vertices) echoes its first VERTICES_SHOWN
 * vertices' coordinates, {x, y, z} each in 6 digits, and the rest counted:
 * its entries, tables, echoed as {...3} each. */
static int vertex_listing(lua_State *L, lua_Integer n)
{
    lua_Integer shown = n < VERTICES_SHOWN ? n : VERTICES_SHOWN;
    lua_createtable(L, (int)shown, 0); /* 2: the entries */
    for (lua_Integer i = 1; i <= shown; i++) {
        char text[128] = "{";
        size_t at = 1;
        lua_geti(L, 1, i);
        for (int k = 1; k <= 3; k++) {
            lua_geti(L, -1, k);
            int isnum = 0;
            double c = (double)lua_tonumberx(L, -1, &isnum);
            lua_pop(L, 1);
            at += (size_t)snprintf(text + at, sizeof text - at, isnum ? "%s%.6g" : "%s?", k > 1 ? ", " : "", c);
        }
        lua_pop(L, 1);
        snprintf(text + at, sizeof text - at, "}");
        lua_pushstring(L, text);
        lua_rawseti(L, 2, i);
    }
    push_layout(L, 2, (int)shown, (int)(n - shown)); /* 3 */
    luaL_tolstring(L, 1, NULL);                      /* 4: view(x, 394) */
    lua_pushfstring(L, "%s %s", lua_tostring(L, 4), lua_tostring(L, 3));
    return 1;
}

/* A view (s.K, s.curvature, s.x) echoes as its name and length, then its
 * values as a table's listing, the first TABLE_SHOWN and the rest
 * counted: it echoed view(K, 812) alone, and a spring's value took a
 * loop. The view is arg 1 (the binding's VIEW_MT). Runs under lua_pcall. */
static int l_view_listing(lua_State *L)
{
    luaL_checkudata(L, 1, "activeshell.view");
    lua_Integer n = luaL_len(L, 1), shown = n < TABLE_SHOWN ? n : TABLE_SHOWN;
    if (n > 0 && lua_geti(L, 1, 1) == LUA_TTABLE) { /* a vertex view (s.x, s.v, s.force): {x, y, z} each */
        lua_pop(L, 1);
        return vertex_listing(L, n);
    }
    lua_pop(L, 1);
    lua_pushcfunction(L, l_table_listing);
    lua_createtable(L, shown > 0 ? (int)shown : 0, 0); /* (only what is shown: s.x of a large shell was copied whole) */
    for (lua_Integer i = 1; i <= shown; i++) {
        lua_geti(L, 1, i);
        lua_rawseti(L, -2, i);
    }
    lua_pushinteger(L, n);
    lua_call(L, 2, 1); /* 2: the listing */
    luaL_tolstring(L, 1, NULL); /* 3: view(K, 812) */
    lua_pushfstring(L, "%s %s", lua_tostring(L, 3), lua_tostring(L, 2));
    return 1;
}

/* Returns 1 when the echo itself failed (a __tostring that raises). */
static int print_results(lua_State *L, int base)
{
    int n = lua_gettop(L) - base;
    if (n <= 0) return 0;
    /* tables without __tostring become their listing, and views theirs */
    for (int i = base + 1; i <= base + n; i++) {
        if (luaL_testudata(L, i, "activeshell.view")) {
            lua_pushcfunction(L, l_view_listing);
            lua_pushvalue(L, i);
            if (lua_pcall(L, 1, 1, 0) == LUA_OK) lua_replace(L, i);
            else lua_pop(L, 1); /* left to print as it is */
            continue;
        }
        if (lua_type(L, i) != LUA_TTABLE || luaL_getmetafield(L, i, "__tostring") != LUA_TNIL) {
            if (lua_type(L, i) == LUA_TTABLE) lua_pop(L, 1);
            continue;
        }
        lua_pushcfunction(L, l_table_listing);
        lua_pushvalue(L, i);
        if (lua_pcall(L, 1, 1, 0) == LUA_OK) lua_replace(L, i);
        else lua_pop(L, 1); /* left to print as it is */
    }
    lua_getglobal(L, "print");
    lua_insert(L, base + 1);
    if (lua_pcall(L, n, 0, 0) != LUA_OK) {
        as_put_lua_message("error printing results: ", L, 0);
        lua_pop(L, 1);
        return 1;
    }
    return 0;
}

/* ---- completion of Lua names */

static const char *const keywords[] = {"and", "break", "do", "else", "elseif", "end", "false", "for", "function",
                                       "goto", "if", "in", "local", "nil", "not", "or", "repeat", "return", "then",
                                       "true", "until", "while", NULL};

/* Fields of a shell that its __index computes (no table lists them):
 * probed one by one, so that a name the binding no longer has drops out. */
static const char *const shell_fields[] = {
    "t", "pressure", "dt", "zeta", "m", "steps", "integrator", "fix_drift", "angle", "exact_angle", "threads", "nv",
    "ns", "nrings", "nphi", "ntheta", "R", "nquad", "ntri", "npolar", "force_evals", "vtol", "settle", "last_switch",
    "south", "north", "rtol", "atol", "K", "l0", "K0", "curvature", "length", "strain", "tension", "kind", "circle",
    "index", "theta0", "a", "b", "x", "v", "force", NULL};

static char **cands;
static int ncands, capcands, cand_next;

static void add_cand(const char *prefix, const char *name, int is_function)
{
    if (ncands == capcands) {
        int c = capcands ? 2 * capcands : 64;
        char **more = realloc(cands, sizeof *cands * (size_t)c);
        if (!more) return;
        cands = more, capcands = c;
    }
    size_t n = strlen(prefix) + strlen(name) + 2;
    char *s = malloc(n);
    if (!s) return;
    snprintf(s, n, "%s%s%s", prefix, name, is_function ? "(" : "");
    cands[ncands++] = s; /* a method found twice (table and metatable): once, in unique_cands */
}

/* Sorted, each once: a search of the list at each add made Tab on a
 * table of 200000 keys take minutes (quadratic), with the REPL frozen. */
static void unique_cands(void)
{
    if (ncands < 2) return;
    qsort(cands, (size_t)ncands, sizeof *cands, key_order);
    int k = 1;
    for (int i = 1; i < ncands; i++) {
        if (!strcmp(cands[i], cands[k - 1])) free(cands[i]);
        else cands[k++] = cands[i];
    }
    ncands = k;
}

/* Adds the string keys of the table at idx that start with `start`. */
static void add_keys(lua_State *L, int idx, const char *prefix, const char *start, int functions_only)
{
    idx = lua_absindex(L, idx);
    size_t ns = strlen(start);
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        if (as_last_signal) { /* Ctrl-C during a long Tab: the completion is given up */
            lua_pop(L, 2);
            return;
        }
        if (lua_type(L, -2) == LUA_TSTRING) {
            const char *k = lua_tostring(L, -2);
            int fn = lua_type(L, -1) == LUA_TFUNCTION;
            if (is_name(k) && !strncmp(k, start, ns) && (fn || !functions_only)) add_cand(prefix, k, fn);
        }
        lua_pop(L, 1);
    }
}

static int l_index_safe(lua_State *L)
{
    lua_gettable(L, 1);
    return 1;
}

/* The candidates for the value at idx, reached by `prefix` ("s:", "shell."). */
static void add_members(lua_State *L, int idx, const char *prefix, const char *start, int functions_only)
{
    idx = lua_absindex(L, idx);
    if (lua_type(L, idx) == LUA_TTABLE) add_keys(L, idx, prefix, start, functions_only);
    if (!lua_getmetatable(L, idx)) return;
    int mt = lua_gettop(L);
    /* raw, as the interpreter reads a metatable: a metatable's own
     * metatable runs no code here */
    lua_pushliteral(L, "__index");
    if (lua_rawget(L, mt) == LUA_TTABLE) add_keys(L, -1, prefix, start, functions_only);
    lua_pop(L, 1);
    lua_pushliteral(L, "methods");
    if (lua_rawget(L, mt) == LUA_TTABLE) add_keys(L, -1, prefix, start, functions_only);
    lua_pop(L, 1);
    if (lua_type(L, idx) == LUA_TUSERDATA && !functions_only) {
        size_t ns = strlen(start);
        for (const char *const *f = shell_fields; *f; f++) {
            if (strncmp(*f, start, ns)) continue;
            lua_pushcfunction(L, l_index_safe);
            lua_pushvalue(L, idx);
            lua_pushstring(L, *f);
            if (lua_pcall(L, 2, 1, 0) == LUA_OK && !lua_isnil(L, -1) && lua_type(L, -1) != LUA_TFUNCTION)
                add_cand(prefix, *f, 0);
            lua_pop(L, 1);
        }
    }
    lua_pop(L, 1);
}

/* Collects the completions of text: "na" (globals, keywords), "a.b.na"
 * (fields), "a.b:na" (methods). Names are looked up, never evaluated:
 * no code of the line runs (an __index on the path may; it is called
 * protected, and so is the whole collection, in collect). */
static void collect_names(lua_State *L, const char *text)
{
    for (int i = 0; i < ncands; i++) free(cands[i]);
    ncands = 0;
    const char *sep = strrchr(text, '.'), *colon = strrchr(text, ':');
    if (colon && (!sep || colon > sep)) sep = colon;
    int top = lua_gettop(L);
    if (!sep) {
        lua_pushglobaltable(L);
        add_members(L, -1, "", text, 0);
        size_t n = strlen(text);
        for (const char *const *k = keywords; *k; k++)
            if (n && !strncmp(*k, text, n)) add_cand("", *k, 0);
        lua_settop(L, top);
        return;
    }
    /* walk the path before the separator, name by name */
    lua_pushglobaltable(L);
    const char *p = text;
    while (p < sep) {
        const char *q = p;
        while (q < sep && *q != '.' && *q != ':') q++;
        if (q == p || q - p > 200) break;
        char name[256];
        memcpy(name, p, (size_t)(q - p));
        name[q - p] = 0;
        if (!is_name(name) || (lua_type(L, -1) != LUA_TTABLE && lua_type(L, -1) != LUA_TUSERDATA)) {
            lua_settop(L, top);
            return;
        }
        lua_pushcfunction(L, l_index_safe);
        lua_insert(L, -2);
        lua_pushstring(L, name);
        if (lua_pcall(L, 2, 1, 0) != LUA_OK) {
            lua_settop(L, top);
            return;
        }
        p = q < sep ? q + 1 : q;
    }
    char prefix[512];
    size_t np = (size_t)(sep - text) + 1;
    if (np >= sizeof prefix) {
        lua_settop(L, top);
        return;
    }
    memcpy(prefix, text, np);
    prefix[np] = 0;
    add_members(L, -1, prefix, sep + 1, *sep == ':');
    lua_settop(L, top);
}

static int collect_call(lua_State *L)
{
    collect_names(L, lua_touserdata(L, 1));
    return 0;
}

/* An __index on the path that never returns would hang the Tab key:
 * the collection gives up after this many VM instructions. */
#define COMPLETION_BUDGET 1000000

static void completion_budget(lua_State *L, lua_Debug *ar)
{
    (void)ar;
    /* from now on at every instruction: a pcall inside the __index
     * catches one error, not the next */
    lua_sethook(L, completion_budget, LUA_MASKCOUNT, 1);
    luaL_error(L, "completion: gave up (an __index on the path runs too long)");
}

/* The completions of text, or none if collecting them failed (a memory
 * error, a metatable that raises or loops): completion never ends the
 * REPL. */
static void collect(lua_State *L, const char *text)
{
    if (!lua_checkstack(L, 2)) return;
    /* a hook already set (a callback's budget, a signal's stop) is left
     * alone: setting it again would restart its count */
    int own = lua_gethook(L) == NULL;
    if (own) lua_sethook(L, completion_budget, LUA_MASKCOUNT, COMPLETION_BUDGET);
    lua_pushcfunction(L, collect_call);
    lua_pushlightuserdata(L, (void *)text);
    sig_atomic_t editing = as_line_editing;
    as_line_editing = 0; /* an __index's C call (a string.find) may never return */
    if (lua_pcall(L, 1, 0, 0) != LUA_OK) lua_pop(L, 1);
    as_line_editing = editing;
    if (own) lua_sethook(L, NULL, 0, 0);
    if (as_last_signal) /* given up: no list for the line editor to work through */
        for (; ncands > 0; ncands--) free(cands[ncands - 1]);
    unique_cands();
}

static char *generator(const char *text, int state)
{
    if (!state) {
        collect(complete_L, text);
        cand_next = 0;
    }
    return cand_next < ncands ? strdup(cands[cand_next++]) : NULL;
}

static char **complete(const char *text, int start, int end)
{
    (void)start, (void)end;
    rl_attempted_completion_over = 1; /* Lua names only, never file names */
    rl_completion_append_character = '\0';
    return rl_completion_matches(text, generator);
}

/* For the tests: shell.core's completion without a terminal. */
int as_repl_complete(lua_State *L, const char *text)
{
    collect(L, text);
    lua_createtable(L, ncands, 0);
    for (int i = 0; i < ncands; i++) {
        lua_pushstring(L, cands[i]);
        lua_rawseti(L, -2, i + 1);
    }
    return 1;
}

/* ---- history */

static char *history_path(void)
{
    const char *env = getenv("ACTIVESHELL_HISTORY");
    if (env) return *env ? strdup(env) : NULL; /* empty: no history file */
    const char *home = getenv("HOME");
    if (!home || !*home) return NULL;
    size_t n = strlen(home) + sizeof "/.activeshell_history";
    char *p = malloc(n);
    if (p) snprintf(p, n, "%s/.activeshell_history", home);
    return p;
}

/* `help` at the prompt: the library's shell.help (lua/activeshell/help.lua,
 * loaded as it is asked for), unless the script given with -i defined a
 * help of its own. Under lua_pcall (put_help): a failure (a memory cap)
 * leaves the prompt without it. The globals are read and written raw: a
 * script's metamethod there runs no code. */
static int l_put_help(lua_State *L)
{
    lua_pushglobaltable(L); /* 1 */
    lua_pushliteral(L, "help");
    if (lua_rawget(L, 1) != LUA_TNIL) return 0;
    lua_pushliteral(L, "shell");
    if (lua_rawget(L, 1) != LUA_TTABLE) return 0;
    lua_pushliteral(L, "help");
    lua_pushliteral(L, "help");
    if (lua_gettable(L, -3) == LUA_TNIL) return 0; /* (init.lua's __index loads it) */
    lua_rawset(L, 1);
    return 0;
}

static void put_help(lua_State *L)
{
    lua_pushcfunction(L, l_put_help);
    if (lua_pcall(L, 0, 0, 0) != LUA_OK) lua_pop(L, 1);
}

/* On a terminal: the banner and the line editor (completion, history).
 * Returns the history file to keep (malloc'd), or NULL for none. */
static char *start_line_editor(void)
{
    printf("activeshell %s (%s). `s = shell.globe{}` builds a shell; `help` says more; Tab completes; Ctrl-D quits.\n",
           AS_VERSION, LUA_RELEASE);
    rl_readline_name = "activeshell";
    rl_outstream = as_stdout_plain(); /* the terminal's own file: libedit asks its descriptor */
    rl_catch_signals = 0; /* ours: libedit's would pass SIGTERM on to the whole process group */
    rl_attempted_completion_function = complete;
    rl_basic_word_break_characters = " \t\n\"\\'`@$><=;|&{(,+-*/%^~#[]}";
    rl_completer_word_break_characters = (char *)rl_basic_word_break_characters;
    char *hist = history_path();
    /* read_history opens the file to wait on a FIFO (the prompt never
     * came), and would read a device: only a regular file is kept */
    struct stat st;
    if (hist && !strcmp(hist, "/dev/null")) { /* the usual way to keep none: said by asking */
        free(hist);
        hist = NULL;
    } else if (hist && stat(hist, &st) == 0 && !S_ISREG(st.st_mode)) {
        as_say("history file '%s' is not a regular file; history is not kept", hist);
        free(hist);
        hist = NULL;
    }
    /* libedit takes its error stream and that stream's descriptor from
     * stderr when it starts: the C library's own (ours has none) */
    FILE *ours = stderr;
    stderr = as_stderr_plain();
    rl_initialize();
    stderr = ours;
    using_history();
    stifle_history(1000);
    if (hist) read_history(hist);
    return hist;
}

/* The chunk that begins with line (taken over), with continuation lines
 * read while it is incomplete; returns it (malloc'd). *status is
 * load_chunk's (the compiled chunk or its error on the stack), or -1 where
 * the chunk was abandoned (nothing on the stack); *st is the last
 * read_line's status. */
static char *read_chunk(lua_State *L, char *line, int *status, int *st)
{
    char *chunk = line;
    *status = load_chunk(L, chunk);
    while (incomplete(L, *status)) {
        char *more;
        *st = read_line(L, ">> ", &more);
        if (*st != LINE_OK) { /* Ctrl-D or Ctrl-C abandons the whole chunk */
            if (*st == LINE_EOF && !tty_in && load_chunk(L, chunk) != LUA_OK) {
                /* piped input that ends inside a chunk: said, not dropped */
                as_put_lua_message("", L, 0);
                lua_pop(L, 1);
                plain_failed = 1;
            }
            *status = -1;
            break;
        }
        size_t n = strlen(chunk) + strlen(more) + 2;
        char *joined = malloc(n);
        if (!joined) {
            free(more);
            *status = -1;
            break;
        }
        snprintf(joined, n, "%s\n%s", chunk, more);
        free(chunk);
        free(more);
        chunk = joined;
        *status = load_chunk(L, chunk);
    }
    return chunk;
}

/* Runs the compiled chunk on top of the stack under the message handler
 * and prints what it returns; a failure is one message (a piped session
 * then exits non-zero). The stack is left as it was below the chunk. */
static void run_chunk(lua_State *L, int has_local)
{
    int base = lua_gettop(L) - 1;
    lua_pushcfunction(L, as_msghandler);
    lua_insert(L, base + 1);
    as_signals_reset();
    int status = lua_pcall(L, 0, LUA_MULTRET, base + 1);
    lua_remove(L, base + 1);
    lua_sethook(L, NULL, 0, 0);
    if (status != LUA_OK) {
        as_put_lua_message("", L, as_lua_error_traced);
        lua_pop(L, 1);
        plain_failed |= !tty_in;
    } else if (print_results(L, base)) plain_failed |= !tty_in; /* the chunk's answer was lost */
    if (status == LUA_OK && has_local && !said_local) {
        said_local = 1;
        fflush(stdout);
        as_say("note: a local lasts for its own chunk only, and each line here is one: "
               "write `x = ...` without `local` to keep x for the next lines");
    }
    lua_settop(L, base);
    fflush(stdout);
}

int as_repl(lua_State *L)
{
    as_repl_active = 1;
    tty_in = isatty(0);
    complete_L = L;
    char *hist = NULL;
    put_help(L);
    if (tty_in) hist = start_line_editor();
    int terminated = 0;
    for (;;) {
        char *line;
        int st = read_line(L, "> ", &line);
        if (st == LINE_EOF) break;
        if (st == LINE_TERMINATED) {
            terminated = 1;
            break;
        }
        if (st == LINE_INTERRUPTED) continue;
        if (!*line && !line_had_nul) {
            free(line);
            continue;
        }
        int status;
        char *chunk = read_chunk(L, line, &status, &st);
        if (tty_in && *chunk && status != -1) add_history(chunk);
        int has_local = begins_with_local(chunk);
        free(chunk);
        if (line_had_nul) { /* a chunk with part of a line cut away is not the chunk written */
            line_had_nul = 0;
            if (status != -1) { /* the compiled chunk, or its error, goes unused */
                lua_pop(L, 1);
                fprintf(stderr, "stdin: a chunk with a NUL byte is not run\n");
                plain_failed |= !tty_in;
            }
            continue;
        }
        if (st == LINE_TERMINATED) {
            terminated = 1;
            break;
        }
        if (status == -1) continue;
        if (status != LUA_OK) { /* a syntax error: one line */
            as_put_lua_message("", L, 0);
            lua_pop(L, 1);
            plain_failed |= !tty_in;
            continue;
        }
        run_chunk(L, has_local);
        if (as_last_signal == SIGTERM || as_last_signal == SIGHUP) { /* came at the end of a chunk: ends the session */
            ending_signal = as_last_signal;
            terminated = 1;
            break;
        }
        as_signals_reset();
    }
    if (tty_in) {
        if (!terminated) fputc('\n', stdout);
        if (hist) write_history(hist);
        free(hist);
    }
    for (int i = 0; i < ncands; i++) free(cands[i]);
    free(cands);
    cands = NULL, ncands = capcands = 0;
    as_repl_active = 0;
    if (terminated) {
        as_last_signal = ending_signal ? ending_signal : SIGTERM; /* main's exit status: 143 or 129 */
        ending_signal = 0;
        return 1;
    }
    as_signals_reset();
    int failed = plain_failed;
    plain_failed = 0;
    return failed;
}
