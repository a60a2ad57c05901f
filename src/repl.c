/* The interactive REPL, after lua.c: a line is first tried as
 * `return <line>` so that expressions echo their values; an incomplete
 * chunk asks for a continuation line; errors return to the prompt; Ctrl-C
 * stops a run at a step boundary, or clears the line at the prompt. */
#include "activeshell.h"
#include "lua_shell.h"

#include <editline/readline.h>
#include <errno.h>
#include <sys/select.h>
#include <lauxlib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

/* Reads one line with libedit's callback interface, so that a Ctrl-C at
 * the prompt (select() interrupted by the signal) drops the line typed so
 * far and gives back an empty one. Returns NULL at end of input. */
static char *got_line;
static int line_ready;

static void on_line(char *line)
{
    got_line = line;
    line_ready = 1;
    rl_callback_handler_remove();
}

static char *read_line(lua_State *L, const char *prompt, int *eof)
{
    *eof = 0;
    line_ready = 0;
    got_line = NULL;
    rl_callback_handler_install(prompt, on_line);
    while (!line_ready) {
        fd_set fds;
        FD_ZERO(&fds);
        FD_SET(0, &fds);
        int r = select(1, &fds, NULL, NULL, NULL);
        if (r < 0 && errno == EINTR) {
            if (as_last_signal == SIGINT) {
                as_signals_reset();
                lua_sethook(L, NULL, 0, 0); /* armed by the signal; nothing to stop */
                rl_callback_handler_remove();
                fputs("^C\n", stdout);
                fflush(stdout);
                return strdup("");
            }
            continue;
        }
        if (r < 0) break;
        rl_callback_read_char();
    }
    if (!line_ready || !got_line) {
        if (!line_ready) rl_callback_handler_remove();
        *eof = 1;
        return NULL;
    }
    return got_line;
}

/* Compiles buf, first as an expression to echo, then as statements. */
static int load_chunk(lua_State *L, const char *buf)
{
    const char *ret = lua_pushfstring(L, "return %s;", buf);
    int status = luaL_loadbuffer(L, ret, strlen(ret), "=stdin");
    lua_remove(L, -2);
    if (status == LUA_OK) return status;
    lua_pop(L, 1);
    return luaL_loadbuffer(L, buf, strlen(buf), "=stdin");
}

static void print_results(lua_State *L, int base)
{
    int n = lua_gettop(L) - base;
    if (n <= 0) return;
    lua_getglobal(L, "print");
    lua_insert(L, base + 1);
    if (lua_pcall(L, n, 0, 0) != LUA_OK) {
        fprintf(stderr, "error printing results: %s\n", lua_tostring(L, -1));
        lua_pop(L, 1);
    }
}

int as_repl(lua_State *L)
{
    as_repl_active = 1;
    printf("activeshell %s (%s). `s = shell.globe{}` builds a shell; Ctrl-D quits.\n", AS_VERSION, LUA_RELEASE);
    read_history(NULL);
    for (;;) {
        int eof;
        char *line = read_line(L, "> ", &eof);
        if (eof) break;
        if (!*line) {
            free(line);
            continue;
        }
        char *chunk = strdup(line);
        int status = load_chunk(L, chunk);
        while (incomplete(L, status)) {
            char *more = read_line(L, ">> ", &eof);
            if (eof || !more) { /* Ctrl-D abandons the chunk */
                free(more);
                status = -1;
                break;
            }
            size_t n = strlen(chunk) + strlen(more) + 2;
            char *joined = malloc(n);
            snprintf(joined, n, "%s\n%s", chunk, more);
            free(chunk);
            free(more);
            chunk = joined;
            status = load_chunk(L, chunk);
        }
        if (*chunk) add_history(chunk);
        free(line);
        free(chunk);
        if (status == -1) continue;
        if (status != LUA_OK) {
            fprintf(stderr, "%s\n", lua_tostring(L, -1));
            lua_pop(L, 1);
            continue;
        }
        int base = lua_gettop(L) - 1;
        lua_pushcfunction(L, as_msghandler);
        lua_insert(L, base + 1);
        as_signals_reset();
        status = lua_pcall(L, 0, LUA_MULTRET, base + 1);
        lua_remove(L, base + 1);
        lua_sethook(L, NULL, 0, 0);
        if (status != LUA_OK) {
            fprintf(stderr, "%s\n", lua_tostring(L, -1));
            lua_pop(L, 1);
        } else print_results(L, base);
        lua_settop(L, base);
    }
    fputc('\n', stdout);
    write_history(NULL);
    as_signals_reset();
    as_repl_active = 0;
    return 0;
}
