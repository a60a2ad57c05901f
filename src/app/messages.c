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

void as_put_message(const char *prefix, const char *m, int traced)
{
    if (!m) m = "(an error without a message)";
    /* the handler's traceback is the last one: a message that quotes the
     * words itself stays escaped */
    const char *tb = NULL;
    if (traced)
        for (const char *p = strstr(m, TRACEBACK); p; p = strstr(p + 1, TRACEBACK)) tb = p;
    fputs(prefix, stderr);
    as_put_escaped(stderr, m, tb ? (size_t)(tb - m) : strlen(m));
    fprintf(stderr, "%s\n", tb ? tb : "");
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
