/* The program's messages on standard error: one line each, whatever they
 * quote. A line break or another control character in a message (a file
 * name given with one, a value quoted back) is written as an escape, \n or
 * \ddd; a Lua traceback that the message handler appended after it keeps
 * its lines. */
#include "app.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TRACEBACK "\nstack traceback:"

void as_put_escaped(FILE *f, const char *m, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)m[i];
        if (c == '\n') fputs("\\n", f);
        else if (c == '\r') fputs("\\r", f);
        else if ((c < 32 && c != '\t') || c == 127) fprintf(f, "\\%03d", c);
        else fputc(c, f); /* UTF-8's bytes are >= 128: kept */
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

static void on_warning(void *ud, const char *msg, int tocont)
{
    (void)ud;
    /* a control message: a last piece starting with @, unless it ends a
     * warning being printed (as lua's warnfoff and warnfon) */
    if (!warning_open && !tocont && *msg == '@') {
        if (!strcmp(msg, "@on")) warnings_on = 1;
        else if (!strcmp(msg, "@off")) warnings_on = 0;
        return;
    }
    if (!warnings_on) return; /* pieces of a warning not printed */
    if (!warning_open) fputs("activeshell: warning: ", stderr);
    as_put_escaped(stderr, msg, strlen(msg));
    warning_open = tocont;
    if (!tocont) fputc('\n', stderr);
}

void as_install_warnings(lua_State *L) { lua_setwarnf(L, on_warning, NULL); }
