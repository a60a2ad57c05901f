/* The program's messages on standard error: one line each, whatever they
 * quote. A line break or another control character in a message (a file
 * name given with one, a value quoted back) is written as an escape, \n or
 * \ddd; a Lua traceback that the message handler appended after it keeps
 * its lines. */
#include "app.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TRACEBACK "\nstack traceback:"

void as_put_escaped(FILE *f, const char *m, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        char e[8];
        const char *esc = as_lua_escape_byte((unsigned char)m[i], 0, e);
        if (esc) fputs(esc, f);
        else fputc(m[i], f); /* UTF-8's bytes are >= 128: kept */
    }
}

/* m is n bytes: a NUL inside is one more byte to escape (\000), not the
 * end of the message (error("a\0b") was printed "a") */
static void put_message(const char *prefix, const char *m, size_t n, int traced)
{
    if (!m) m = "(an error without a message)", n = strlen(m);
    /* the handler's traceback is the last one: a message that quotes the
     * words itself stays escaped */
    const char *tb = NULL, *end = m + n;
    if (traced)
        for (const char *p = memmem(m, n, TRACEBACK, sizeof TRACEBACK - 1); p;
             p = memmem(p + 1, (size_t)(end - p - 1), TRACEBACK, sizeof TRACEBACK - 1))
            tb = p;
    fputs(prefix, stderr);
    as_put_escaped(stderr, m, (size_t)((tb ? tb : end) - m));
    if (tb) fwrite(tb, 1, (size_t)(end - tb), stderr);
    fputc('\n', stderr);
}

void as_put_message(const char *prefix, const char *m, int traced)
{
    put_message(prefix, m, m ? strlen(m) : 0, traced);
}

void as_put_lua_message(const char *prefix, lua_State *L, int traced)
{
    size_t n = 0;
    const char *m = lua_tolstring(L, -1, &n);
    put_message(prefix, m, n, traced);
}

void as_say(const char *fmt, ...)
{
    char buf[2048], *big = NULL;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n >= (int)sizeof buf && (big = malloc((size_t)n + 1))) { /* a long one whole (else cut) */
        va_start(ap, fmt);
        vsnprintf(big, (size_t)n + 1, fmt, ap);
        va_end(ap);
    }
    as_put_message("activeshell: ", big ? big : buf, 0);
    free(big);
}

/* Lua's warn(): off until warn("@on"), as in the stock interpreter
 * (luaL_newstate sets the same; the program makes its state with its own
 * allocator, so it sets it here). A warning is one line: "activeshell:
 * warning: " and its pieces, escaped. */
static int warnings_on;
static int warning_open; /* a printed warning whose pieces go on */
static char head[32];    /* the first bytes of the warning being printed */
static size_t head_len;

/* The thread whose stack holds a finalizer's error: the one running (the
 * innermost coroutine resumed, coroutines.c), or the main thread, which
 * runs the finalizers of the state's close. NULL when unknown. */
static lua_State *running_thread(lua_State *main_L)
{
    if (as_lua_closing || as_nrunning == 0) return main_L;
    return as_nrunning <= AS_RUNNING_MAX ? as_running[as_nrunning - 1] : NULL;
}

/* What an error object that is no string says, for Lua's warning of an
 * error in a finalizer ("error in __gc (error object is not a string)":
 * util.error's objects and the interrupt are tables). Lua's collector
 * warns before it pops the object, so it is the top of the thread that ran
 * the finalizer (lgc.c, GCTM). Its message field is found by lua_next,
 * which allocates nothing and runs no Lua code: the warning comes from
 * inside the collector, where Lua runs no code of its own choosing (a
 * __tostring called here could call collectgarbage(), which would run
 * other finalizers inside this one and print their warnings inside this
 * line). NULL when the top is a string (a script's own warn() of those
 * words). */
static const char *gc_error_text(lua_State *T, char *buf, size_t n)
{
    if (!T || lua_status(T) != LUA_OK || lua_gettop(T) < 1 || lua_type(T, -1) == LUA_TSTRING || !lua_checkstack(T, 3))
        return NULL;
    int t = lua_type(T, -1);
    if (t == LUA_TNUMBER) {
        snprintf(buf, n, LUA_NUMBER_FMT, (LUAI_UACNUMBER)lua_tonumber(T, -1));
        return buf;
    }
    if (t == LUA_TTABLE) {
        lua_pushnil(T);
        while (lua_next(T, -2)) {
            if (lua_type(T, -2) == LUA_TSTRING && !strcmp(lua_tostring(T, -2), "message") && lua_type(T, -1) == LUA_TSTRING) {
                snprintf(buf, n, "%s", lua_tostring(T, -1));
                lua_pop(T, 2);
                return buf;
            }
            lua_pop(T, 1);
        }
    }
    snprintf(buf, n, "error object is a %s value", lua_typename(T, t));
    return buf;
}

static void on_warning(void *ud, const char *msg, int tocont)
{
    /* a control message: a last piece starting with @, unless it ends a
     * warning being printed (as lua's warnfoff and warnfon) */
    if (!warning_open && !tocont && *msg == '@') {
        if (!strcmp(msg, "@on")) warnings_on = 1;
        else if (!strcmp(msg, "@off")) warnings_on = 0;
        return;
    }
    if (!warnings_on) return; /* pieces of a warning not printed */
    if (!warning_open) {
        fputs("activeshell: warning: ", stderr);
        head_len = 0;
    }
    char said[1024];
    const char *text = NULL;
    if (head_len == sizeof "error in __gc (" - 1 && !memcmp(head, "error in __gc (", head_len) &&
        !strcmp(msg, "error object is not a string"))
        text = gc_error_text(running_thread(ud), said, sizeof said);
    size_t len = strlen(msg);
    if (head_len + len <= sizeof head) memcpy(head + head_len, msg, len), head_len += len;
    else head_len = sizeof head + 1; /* (longer than any head looked for) */
    as_put_escaped(stderr, text ? text : msg, strlen(text ? text : msg));
    warning_open = tocont;
    if (!tocont) fputc('\n', stderr);
}

void as_install_warnings(lua_State *L) { lua_setwarnf(L, on_warning, L); }
