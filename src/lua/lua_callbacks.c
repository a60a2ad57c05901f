/* Lua functions as the core's callbacks (hooks, watches, trigger
 * predicates): each is called through one protected trampoline, so that
 * nothing a callback does (an error, a memory error in making its
 * arguments, a spent instruction budget, closing its own shell) leaves the
 * C run loop mid-step; its error is kept for the run to raise. Also the
 * program's one message handler. */
#include "activeshell.h"
#include "internal.h"
#include "lua_binding.h"

#include <lauxlib.h>
#include <lua.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void as_lua_free_callback(void *ud)
{
    lcallback *cb = ud;
    if (!cb) return;
    luaL_unref(cb->main, LUA_REGISTRYINDEX, cb->ref);
    free(cb);
}

static int ref_value(lua_State *L)
{
    lua_pushinteger(L, luaL_ref(L, LUA_REGISTRYINDEX));
    return 1;
}

/* The callback of the function at fn_index (absolute), or NULL when there
 * is no memory for it. It never raises: the callers free what they built
 * before (a trigger's nodes) and raise then, so a memory error leaks
 * nothing. */
lcallback *as_lua_new_callback(lua_State *L, lshell *ls, int fn_index, const char *what)
{
    lcallback *cb = malloc(sizeof *cb);
    if (!cb || !lua_checkstack(L, 3)) {
        free(cb);
        return NULL;
    }
    cb->owner = ls;
    cb->print = 0;
    cb->told_value_stop = 0;
    lua_pushthread(L);
    lua_rawgeti(L, LUA_REGISTRYINDEX, LUA_RIDX_MAINTHREAD);
    cb->main = lua_tothread(L, -1);
    lua_pop(L, 2);
    lua_pushcfunction(L, ref_value); /* luaL_ref may raise a memory error: protected */
    lua_pushvalue(L, fn_index);
    if (lua_pcall(L, 1, 1, 0) != LUA_OK) {
        lua_pop(L, 1);
        free(cb);
        return NULL;
    }
    cb->ref = (int)lua_tointeger(L, -1);
    lua_pop(L, 1);
    snprintf(cb->what, sizeof cb->what, "%s", what);
    return cb;
}

/* A chunk's name as an origin counts it: a file without its folder (a
 * resumed run started from another folder names it alike), a chunk made
 * from a string by the FNV-1a 64 of its text. */
static void chunk_name(const lua_Debug *ar, char *out, size_t len)
{
    const char *src = ar->source;
    if (src[0] == '@') {
        const char *slash = strrchr(src, '/');
        snprintf(out, len, "%s", slash ? slash + 1 : src + 1);
    } else if (src[0] == '=') {
        snprintf(out, len, "%s", src + 1);
    } else {
        snprintf(out, len, "string %016llx", (unsigned long long)as_checksum(src, ar->srclen));
    }
}

/* FNV-1a 64, one more run of bytes into h (as_checksum's, taken in parts) */
static uint64_t fnv_more(uint64_t h, const void *data, size_t len)
{
    const unsigned char *b = data;
    for (size_t i = 0; i < len; i++) h = (h ^ b[i]) * 0x100000001b3ULL;
    return h;
}

/* The closure's own values, for its origin: a hash of its upvalues that are
 * numbers, strings or booleans (the loop's variable a closure captures),
 * each with its place and type; the others (tables, functions, the shell)
 * count by their type alone. 0 when it has none of the three: closures of
 * one line are then told apart by their order alone. */
static uint64_t upvalue_print(lua_State *L, int fn_index)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    int scalars = 0;
    for (int i = 1; lua_getupvalue(L, fn_index, i); i++) {
        int t = lua_type(L, -1);
        unsigned char tag = (unsigned char)(t == LUA_TNUMBER && lua_isinteger(L, -1) ? 'i' : 'a' + t);
        h = fnv_more(h, &tag, 1);
        if (t == LUA_TNUMBER) {
            lua_Integer n = lua_tointeger(L, -1);
            lua_Number x = lua_tonumber(L, -1);
            h = tag == 'i' ? fnv_more(h, &n, sizeof n) : fnv_more(h, &x, sizeof x);
        } else if (t == LUA_TSTRING) {
            size_t len;
            const char *str = lua_tolstring(L, -1, &len);
            h = fnv_more(fnv_more(h, &len, sizeof len), str, len);
        } else if (t == LUA_TBOOLEAN) {
            unsigned char b = (unsigned char)lua_toboolean(L, -1);
            h = fnv_more(h, &b, 1);
        }
        scalars += t == LUA_TNUMBER || t == LUA_TSTRING || t == LUA_TBOOLEAN;
        lua_pop(L, 1);
    }
    return scalars ? h : 0;
}

/* A hook's origin (as_add_hook_from), for the function at fn_index that
 * s:on is given: "file:line" of its definition, then "@file:line" of the
 * s:on call (the nearest Lua caller). The definition alone would not tell
 * apart two hooks whose functions one helper makes (`bump(1.01)`); the
 * call does. Only the nearest: a hook a library installs for its caller
 * (checkpoint.every's, a protocol object's) is named by the library's
 * lines, wherever it is called from, so a resumed run that calls it from
 * elsewhere still has its origin (and a load then a save the file the run
 * wrote). Closures installed by one loop share an origin (their order
 * then pairs them, or their own values: as_lua_tell_closures). "" for a C
 * function, which has no line of its own. */
void as_lua_function_origin(lua_State *L, int fn_index, char *out, size_t len)
{
    lua_Debug ar;
    char def[AS_HOOK_ORIGIN_MAX], call[AS_HOOK_ORIGIN_MAX] = "";
    out[0] = 0;
    lua_pushvalue(L, fn_index);
    if (!lua_getinfo(L, ">S", &ar) || ar.linedefined < 0 || !strcmp(ar.what, "C")) return;
    chunk_name(&ar, def, sizeof def);
    int line = ar.linedefined, at = -1;
    for (int level = 1; at < 0 && lua_getstack(L, level, &ar); level++)
        if (lua_getinfo(L, "Sl", &ar) && ar.currentline >= 0) { /* (a C caller, pcall: the next) */
            chunk_name(&ar, call, sizeof call);
            at = ar.currentline;
        }
    /* each file cut to half the room the lines leave (':', 11 digits each,
     * '@', the NUL) */
    int room = ((int)len - 26) / 2;
    if (room < 0) room = 0;
    snprintf(out, len, "%.*s:%d@%.*s:%d", room, def, line, room, call, at);
}

/* "#" and 8 hex digits of a function's own values after origin, where
 * there is room and it has any */
static void add_print(uint64_t print, char *origin, size_t len)
{
    size_t used = strlen(origin);
    if (print && used + 10 <= len) snprintf(origin + used, len - used, "#%08llx", (unsigned long long)(print & 0xffffffffULL));
}

uint64_t as_lua_upvalue_print(lua_State *L, int fn_index) { return upvalue_print(L, lua_absindex(L, fn_index)); }

void as_lua_tell_closures(lshell *ls, uint64_t print, char *origin, size_t len)
{
    size_t n = strlen(origin);
    if (!n) return;
    int twins = 0;
    for (int i = 0; i < as_callback_count(ls->s); i++) {
        as_callback *c = as_callback_at(ls->s, i);
        if (c->type == AS_CB_WATCH || c->hook_fn != as_lua_hook_tramp || strncmp(c->origin, origin, n) ||
            (c->origin[n] && c->origin[n] != '#'))
            continue;
        twins = 1;
        if (!c->origin[n]) add_print(((lcallback *)c->ud)->print, c->origin, sizeof c->origin); /* the first of them */
    }
    if (twins) add_print(print, origin, len);
}

volatile int as_lua_error_status = 0;
volatile int as_lua_error_traced = 0;

/* The last message the handler gave a traceback (or keep_error made of
 * one): a message that arrives with one already is passed on only when it
 * is that one, so a message that merely quotes "stack traceback:" (a
 * script's own, a file name) gets the handler's own traceback after it. */
static void mark_traced(lua_State *L, int idx)
{
    lua_pushvalue(L, idx);
    lua_setfield(L, LUA_REGISTRYINDEX, "activeshell.traced");
}

/* ... or that one with something put before it (a coroutine's wrap, an
 * error() that adds its position): the traceback is still its end */
static int is_traced(lua_State *L, int idx)
{
    lua_getfield(L, LUA_REGISTRYINDEX, "activeshell.traced");
    size_t n = 0, m = 0;
    const char *mark = lua_type(L, -1) == LUA_TSTRING ? lua_tolstring(L, -1, &m) : NULL;
    const char *msg = lua_type(L, idx) == LUA_TSTRING ? lua_tolstring(L, idx, &n) : NULL;
    int r = mark && msg && m > 0 && n >= m && !memcmp(msg + n - m, mark, m);
    lua_pop(L, 1);
    return r;
}

/* Whether name holds a byte that would break a line (a line break, a
 * control byte; a tab is kept, as the printer keeps it) */
static int breaks_line(const char *name)
{
    char e[8];
    for (const unsigned char *p = (const unsigned char *)name; *p; p++)
        if (as_lua_escape_byte(*p, 0, e)) return 1;
    return 0;
}

/* In the string on the top, name replaced by its escaped form (\n, \r,
 * \ddd, as messages.c prints a message's) */
static void escape_name(lua_State *L, const char *name)
{
    const char *m = lua_tostring(L, -1);
    if (!m || !breaks_line(name) || !strstr(m, name)) return;
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    for (const unsigned char *p = (const unsigned char *)name; *p; p++) {
        char e[8];
        const char *esc = as_lua_escape_byte(*p, 0, e);
        if (esc) luaL_addstring(&b, esc);
        else luaL_addchar(&b, (char)*p);
    }
    luaL_pushresult(&b);
    luaL_gsub(L, m, name, lua_tostring(L, -1));
    lua_remove(L, -2); /* the escaped name */
    lua_remove(L, -2); /* the string before */
}

/* Lua cuts a file chunk's name to LUA_IDSIZE ("...tail") in the positions
 * it writes (error's, a runtime error's, a syntax error's, the
 * traceback's): the cut name of each file on the first levels of the
 * stack is put back whole in the string on the top (a long TMPDIR, a
 * script given by a long path). A chunk's name with a line break
 * (load(code, "=a\nb")) is escaped there, so that a traceback line is one
 * line (it was split in two). */
void as_lua_full_sources(lua_State *L)
{
    lua_Debug ar;
    const char *done = NULL;
    for (int level = 0; level < 32 && lua_getstack(L, level, &ar); level++) {
        if (!lua_getinfo(L, "S", &ar)) continue;
        if (ar.source[0] == '@' && !strncmp(ar.short_src, "...", 3) && ar.source != done) {
            done = ar.source;
            const char *m = lua_tostring(L, -1);
            if (m && strstr(m, ar.short_src)) {
                luaL_gsub(L, m, ar.short_src, ar.source + 1);
                lua_remove(L, -2);
            }
        }
        if (ar.source[0] == '@' || ar.source[0] == '=') escape_name(L, ar.source + 1);
        escape_name(L, ar.short_src);
    }
}

/* A standard function's error made its one-line object (lua_std_errors.c),
 * its message with the files' whole names */
static int std_error(lua_State *L)
{
    if (!as_lua_std_error(L)) return 0;
    lua_getfield(L, 1, "message");
    as_lua_full_sources(L);
    lua_setfield(L, 1, "message");
    return 1;
}

int as_lua_msghandler(lua_State *L)
{
    as_lua_error_status = 1;
    as_lua_error_traced = 0;
    std_error(L); /* (a standard function's error: its one-line object, read below) */
    if (lua_istable(L, 1)) { /* {message=..., exit=2 | usage=true}: no traceback, its exit status */
        int isnum;
        lua_getfield(L, 1, "exit");
        lua_Integer code = lua_tointegerx(L, -1, &isnum);
        lua_getfield(L, 1, "usage");
        as_lua_error_status = isnum && code > 0 && code < 126 ? (int)code : lua_toboolean(L, -1) ? 2 : 1;
        lua_pop(L, 2);
        lua_getfield(L, 1, "message");
        if (lua_isstring(L, -1)) return 1;
        lua_pop(L, 1);
    }
    const char *msg = lua_tostring(L, 1);
    /* an error from a callback carries its own traceback already (the
     * protected call of the callback): one is enough */
    if (msg && is_traced(L, 1)) return as_lua_error_traced = 1;
    if (!msg) {
        if (luaL_callmeta(L, 1, "__tostring") && lua_type(L, -1) == LUA_TSTRING) return 1;
        lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
    } else lua_pushvalue(L, 1);
    /* the message, then the traceback: joined here, since luaL_traceback
     * takes the message as a C string and cut it at a NUL byte */
    lua_pushliteral(L, "\n");
    luaL_traceback(L, L, NULL, 1);
    lua_concat(L, 3);
    as_lua_full_sources(L);
    mark_traced(L, -1);
    as_lua_error_traced = 1;
    return 1;
}

as_lua_hook as_lua_hook_get(lua_State *L)
{
    return (as_lua_hook){lua_gethook(L), lua_gethookmask(L), lua_gethookcount(L)};
}

void as_lua_hook_put(lua_State *L, as_lua_hook h) { lua_sethook(L, h.fn, h.mask, h.count); }

/* Once the budget is spent the hook fires on every instruction, so a
 * pcall inside the callback cannot swallow it: each instruction after the
 * pcall raises again, until the error leaves the callback. */
static void budget_hook(lua_State *L, lua_Debug *ar)
{
    (void)ar;
    lua_sethook(L, budget_hook, LUA_MASKCOUNT, 1);
    luaL_error(L, "instruction budget of this callback exceeded");
}

/* What a trampoline hands its protected call: the callback, and for a
 * watch the springs that crossed. */
typedef struct tramp_args {
    lcallback *cb;
    const as_crossing *c;
    int n, initial, watch;
} tramp_args;

/* Inside the protection (args: tramp_args, the shell): the callback's
 * arguments are made here, so that a memory error in making them (the
 * cap reached by a watch's tables) is caught like the callback's own. */
static int tramp_call(lua_State *L)
{
    const tramp_args *a = lua_touserdata(L, 1);
    lua_rawgeti(L, LUA_REGISTRYINDEX, a->cb->ref);
    lua_pushvalue(L, 2);
    if (a->watch) {
        lua_createtable(L, a->n, 0);
        lua_createtable(L, a->n, 0);
        for (int i = 0; i < a->n; i++) {
            lua_pushinteger(L, a->c[i].spring + 1);
            lua_rawseti(L, -3, i + 1);
            lua_pushinteger(L, a->c[i].dir);
            lua_rawseti(L, -2, i + 1);
        }
        lua_pushboolean(L, a->initial);
    }
    lua_call(L, a->watch ? 4 : 1, 1);
    return 1;
}

/* A callback's message handler: an error object (a table: {message=,
 * exit=}, util.error's) is kept whole, so that the program still prints
 * it as one line and exits with its status; anything else as the
 * program's. */
static int callback_msghandler(lua_State *L)
{
    if (lua_istable(L, 1) || std_error(L)) return 1; /* its message made a string by keep_error */
    return as_lua_msghandler(L);
}

/* Keeps a failed callback's error, "in <what>: <message>", in the
 * registry for do_run to raise (protected: it allocates). An error object
 * is copied with its fields and metatable, its message so prefixed. */
static int keep_error(lua_State *L)
{
    lshell *ls = lua_touserdata(L, 2);
    const lcallback *cb = lua_touserdata(L, 3);
    if (lua_istable(L, 1)) {
        lua_createtable(L, 0, 4);
        lua_pushnil(L);
        while (lua_next(L, 1)) {
            lua_pushvalue(L, -2);
            lua_insert(L, -2);
            lua_rawset(L, 4);
        }
        lua_getfield(L, 1, "message"); /* read again: an __index may answer otherwise */
        const char *m = lua_tostring(L, -1);
        lua_pushfstring(L, "in %s: %s", cb->what, m ? m : "(error object)");
        lua_setfield(L, 4, "message");
        lua_pop(L, 1);
        if (lua_getmetatable(L, 1)) lua_setmetatable(L, 4);
    } else {
        const char *m = lua_tostring(L, 1);
        lua_pushfstring(L, "in %s: %s", cb->what, m ? m : "(error object)");
        if (is_traced(L, 1)) mark_traced(L, -1); /* the callback's traceback, passed on as it is */
    }
    luaL_unref(L, LUA_REGISTRYINDEX, ls->err_ref);
    ls->err_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    return 0;
}

/* Calls the callback through the one protected wrapper, with nothing
 * allocated outside a protected call (the run loop is C: an error that
 * escaped would leave it mid-step). On error keeps the message and
 * returns -1; else leaves its one result on the stack. */
static int protected_call(lshell *ls, tramp_args *a)
{
    lua_State *L = ls->L;
    lcallback *cb = a->cb;
    if (!lua_checkstack(L, 6)) {
        snprintf(ls->s->err, sizeof ls->s->err, "error in %s: Lua stack overflow", cb->what);
        return -1;
    }
    int base = lua_gettop(L) + 1;
    lua_pushcfunction(L, callback_msghandler);
    lua_pushcfunction(L, tramp_call);
    lua_pushlightuserdata(L, a);
    lua_pushvalue(L, ls->self);
    /* the budget's hook is this call's only: the hook before it (an outer
     * callback's budget, on a shell that one runs) comes back after it,
     * whatever the callback did to ls->budget. Cleared by the budget read
     * again, a callback's s:set_budget(0) left the hook armed (it raised
     * later, outside any callback, at every instruction), and an inner
     * callback's run cleared an outer one's (it ran on unbounded). A hook
     * set meanwhile (a signal's) is left as it is. */
    as_lua_hook prev = as_lua_hook_get(L);
    int budget = ls->budget > 0;
    if (budget) lua_sethook(L, budget_hook, LUA_MASKCOUNT, (int)ls->budget);
    int rc = lua_pcall(L, 2, 1, base);
    if (budget && lua_gethook(L) == budget_hook) as_lua_hook_put(L, prev);
    lua_remove(L, base);
    if (rc == LUA_OK) return 0;
    snprintf(ls->s->err, sizeof ls->s->err, "error in %s", cb->what);
    lua_pushcfunction(L, keep_error);
    lua_insert(L, -2);
    lua_pushlightuserdata(L, ls);
    lua_pushlightuserdata(L, cb);
    if (lua_pcall(L, 3, 0, 0) != LUA_OK) { /* no memory even for the message */
        lua_pop(L, 1);
        luaL_unref(L, LUA_REGISTRYINDEX, ls->err_ref);
        ls->err_ref = LUA_NOREF;
        snprintf(ls->s->err, sizeof ls->s->err, "error in %s: %s", cb->what,
                 rc == LUA_ERRMEM ? "not enough memory" : "(its message could not be kept: not enough memory)");
    }
    return -1;
}

/* After a callback that closed its own shell: the run stops there (the
 * shell takes no more calls), and do_run raises the error. */
static int closed_by_callback(lshell *ls)
{
    if (!ls->closed) return 0;
    lua_pop(ls->L, 1);
    snprintf(ls->s->err, sizeof ls->s->err, "the shell was closed by a callback during the run");
    return 1;
}

/* A hook or watch stops the run by any value but nil and false (Lua's
 * truth, the documented contract). One that is not a boolean (return
 * #ids, a count left at the end of a loop) is most often a slip, so its
 * first such stop says what stopped the run, in one line. Written with
 * nothing allocated: the run loop is outside any protected call here. */
static void tell_value_stop(lua_State *L, lcallback *cb)
{
    if (lua_isboolean(L, -1) || cb->told_value_stop) return;
    cb->told_value_stop = 1;
    fputs("activeshell: note: ", stderr);
    as_lua_put_escaped(cb->what, strlen(cb->what));
    fputs(" returned ", stderr);
    int t = lua_type(L, -1);
    if (t == LUA_TNUMBER && lua_isinteger(L, -1)) fprintf(stderr, "number %lld", (long long)lua_tointeger(L, -1));
    else if (t == LUA_TNUMBER && isnan(lua_tonumber(L, -1))) fputs("number nan", stderr); /* (the C library's sign: -nan) */
    else if (t == LUA_TNUMBER) fprintf(stderr, "number %.14g", lua_tonumber(L, -1));
    else if (t == LUA_TSTRING) {
        size_t n;
        const char *v = lua_tolstring(L, -1, &n); /* a string already: no conversion, nothing allocated */
        size_t shown = as_lua_utf8_cut(v, n, 40);
        fputs("string \"", stderr);
        as_lua_put_escaped(v, shown);
        fputs(shown < n ? "...\"" : "\"", stderr);
    } else fputs(lua_typename(L, t), stderr); /* (the type alone: a __name or __tostring would run the script's code) */
    fputs(", which stops the run (any value but nil and false does): return true to stop it, nothing to go on\n", stderr);
}

void as_lua_callback_what(char *what, size_t size, const char *kind, const char *name)
{
    size_t fixed = strlen(kind) + 4, n = strlen(name); /* fixed: the space, the quotes, the NUL */
    if (fixed + n <= size) {
        snprintf(what, size, "%s '%s'", kind, name);
        return;
    }
    size_t room = size > fixed + 3 ? size - fixed - 3 : 0; /* (3: the "...") */
    snprintf(what, size, "%s '%.*s...'", kind, (int)as_lua_utf8_cut(name, n, room), name);
}

/* Hook trampoline: fn(s) -> nil | true (stop) | false */
int as_lua_hook_tramp(as_shell *s, void *ud)
{
    (void)s;
    tramp_args a = {ud, NULL, 0, 0, 0};
    lshell *ls = a.cb->owner;
    if (protected_call(ls, &a) || closed_by_callback(ls)) return AS_HOOK_ERROR;
    int stop = lua_toboolean(ls->L, -1);
    if (stop) tell_value_stop(ls->L, a.cb);
    lua_pop(ls->L, 1);
    return stop ? AS_HOOK_STOP : AS_HOOK_CONTINUE;
}

int as_lua_pred_tramp(as_shell *s, void *ud)
{
    (void)s;
    tramp_args a = {ud, NULL, 0, 0, 0};
    lshell *ls = a.cb->owner;
    if (protected_call(ls, &a) || closed_by_callback(ls)) return -1;
    int r = lua_toboolean(ls->L, -1);
    lua_pop(ls->L, 1);
    return r;
}

/* Watch trampoline: fn(s, ids, dirs, initial), ids 1-based, dirs +1 or -1. */
int as_lua_watch_tramp(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    (void)s;
    tramp_args a = {ud, c, n, initial, 1};
    lshell *ls = a.cb->owner;
    if (protected_call(ls, &a) || closed_by_callback(ls)) return AS_HOOK_ERROR;
    int stop = lua_toboolean(ls->L, -1);
    if (stop) tell_value_stop(ls->L, a.cb);
    lua_pop(ls->L, 1);
    return stop ? AS_HOOK_STOP : AS_HOOK_CONTINUE;
}
