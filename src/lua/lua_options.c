/* Option tables and their slips of the keyboard: the one rule of "did you
 * mean" (as_lua_nearest, also the Lua library's util.nearest through
 * core.nearest) and the check that an option table names only known
 * keys. (The usage error they raise is lua_args.c's.) */
#include "activeshell.h"
#include "lua_binding.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <lua.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Edits (Levenshtein) from a to b when at most 2, else 3: only the band
 * |i - j| <= 2 of the table can hold a distance that small, so a name of
 * any length is compared in time linear in it (a 10 MB key is refused in
 * no time). */
enum { NEAR = 2, BAND = 2 * NEAR + 1, FAR = NEAR + 1 };
static size_t edits_within_2(const char *a, size_t na, const char *b, size_t nb)
{
    if ((na > nb ? na - nb : nb - na) > NEAR) return FAR;
    size_t prev[BAND], cur[BAND]; /* row i, offset o: column j = i - NEAR + o */
    for (int o = 0; o < BAND; o++) prev[o] = o < NEAR || (size_t)(o - NEAR) > nb ? FAR : (size_t)(o - NEAR);
    for (size_t i = 1; i <= na; i++) {
        size_t least = FAR;
        for (int o = 0; o < BAND; o++) {
            long long j = (long long)i - NEAR + o;
            size_t v = FAR;
            if (j == 0) v = i;
            else if (j > 0 && (size_t)j <= nb) {
                size_t up = o + 1 < BAND ? prev[o + 1] + 1 : FAR, left = o > 0 ? cur[o - 1] + 1 : FAR;
                v = prev[o] + (a[i - 1] != b[j - 1]);
                if (up < v) v = up;
                if (left < v) v = left;
            }
            cur[o] = v < FAR ? v : FAR;
            if (cur[o] < least) least = cur[o];
        }
        if (least == FAR) return FAR; /* every way on passes through this row's band */
        memcpy(prev, cur, sizeof prev);
    }
    return prev[nb - na + NEAR];
}

static int same_but_case(const char *a, const char *b, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        unsigned char x = (unsigned char)a[i], y = (unsigned char)b[i];
        if (x != y && !((x | 32) == (y | 32) && (x | 32) >= 'a' && (x | 32) <= 'z')) return 0;
    }
    return 1;
}

static int bytes_before(const char *a, size_t na, const char *b, size_t nb)
{
    int c = memcmp(a, b, na < nb ? na : nb);
    return c < 0 || (c == 0 && na < nb);
}

int as_lua_nearest(const char *k, size_t len, int n, const char *const *names, const size_t *lens)
{
    int best = -1;
    size_t best_d = FAR, best_l = 0;
    for (int i = 0; i < n; i++) {
        size_t m = lens[i], shorter = m < len ? m : len, l = m > len ? m - len : len - m;
        int prefix = shorter >= 3 && !memcmp(k, names[i], shorter);
        size_t d = m == len && same_but_case(k, names[i], len) ? 0 : prefix ? 1 : edits_within_2(k, len, names[i], m);
        if (d <= NEAR && (2 * d < len || prefix)
            && (best < 0 || d < best_d
                || (d == best_d && (l < best_l || (l == best_l && bytes_before(names[i], m, names[best], lens[best]))))))
            best = i, best_d = d, best_l = l;
    }
    return best;
}

/* The name of known (NULL-terminated, at most 64 read) nearest k, or NULL. */
static const char *nearest_known(const char *k, size_t len, const char *const *known)
{
    size_t lens[64];
    int n = 0;
    for (; n < 64 && known[n]; n++) lens[n] = strlen(known[n]);
    int i = as_lua_nearest(k, len, n, known, lens);
    return i < 0 ? NULL : known[i];
}

const char *as_lua_nearest_name(const char *k, const char *const *known)
{
    return nearest_known(k, strlen(k), known);
}

/* core.nearest(name, names) -> the name of the list names a slip of the
 * keyboard away from name, or nil (util.nearest checks the arguments). */
static int l_nearest(lua_State *L)
{
    size_t len;
    const char *k = as_lua_arg_string(L, 1, "the name", &len);
    as_lua_arg_type(L, 2, "the names", LUA_TTABLE);
    size_t n = lua_rawlen(L, 2);
    if (n > 1 << 20) return luaL_error(L, "nearest: a list of %I names (at most 2^20)", (lua_Integer)n);
    const char **names = lua_newuserdatauv(L, n * sizeof *names + 1, 0);
    size_t *lens = lua_newuserdatauv(L, n * sizeof *lens + 1, 0);
    for (size_t i = 0; i < n; i++) {
        /* raw reads and no Lua code run: the list, on the stack, keeps
         * each string (and its pointer) alive until the return */
        if (lua_rawgeti(L, 2, (lua_Integer)i + 1) != LUA_TSTRING)
            return luaL_error(L, "nearest: names[%I] is not a string", (lua_Integer)i + 1);
        names[i] = lua_tolstring(L, -1, &lens[i]);
        lua_pop(L, 1);
    }
    int i = as_lua_nearest(k, len, (int)n, names, lens);
    if (i < 0) lua_pushnil(L);
    else lua_pushlstring(L, names[i], lens[i]);
    return 1;
}

static void push_printable(lua_State *L, const char *k, size_t len);

/* The name the running C function was called by ("watch" for
 * s:watch{...}, "globe" for shell.globe{...}), or NULL (through pcall). */
static const char *running_name(lua_State *L)
{
    lua_Debug ar;
    if (!lua_getstack(L, 0, &ar) || !lua_getinfo(L, "n", &ar)) return NULL;
    return ar.name;
}

/* The value at the top of the stack, option k, is not of the kind
 * expected: a usage error in one line, "FILE:LINE: watch: bad field
 * 'threshold' (number expected, got string)", exit 2, as an unknown
 * option is (it was a runtime error with a traceback, exit 1). */
int as_lua_bad_field(lua_State *L, const char *k, const char *expected)
{
    const char *fname = running_name(L);
    lua_pushfstring(L, "%s%sbad field '%s' (%s expected, got %s)", fname ? fname : "", fname ? ": " : "", k, expected,
                    luaL_typename(L, -1));
    return as_lua_usage_error(L, lua_tostring(L, -1));
}

/* "did you mean 'NEAR'? it takes A, B, C" (without the first part when
 * near is NULL): the one wording of an unknown name's refusal. */
static void add_choices(luaL_Buffer *b, const char *near, const char *const *names)
{
    if (near) {
        luaL_addstring(b, "did you mean '");
        luaL_addstring(b, near);
        luaL_addstring(b, "'? ");
    }
    luaL_addstring(b, "it takes ");
    for (int j = 0; names[j]; j++) {
        if (j) luaL_addstring(b, ", ");
        luaL_addstring(b, names[j]);
    }
}

/* Argument i, a string that must be one of names (NULL-terminated): its
 * index, else a usage error naming the one meant, "on: unknown point
 * 'after_stp' (did you mean 'after_step'? it takes before_force,
 * after_step)" (luaL_checkoption said "bad argument #1 to 'on' (invalid
 * option 'after_stp')", a runtime error, exit 1). */
int as_lua_check_choice(lua_State *L, int i, const char *what, const char *const *names)
{
    size_t len;
    char the[64]; /* not pushed: a push would take a missing argument's place */
    snprintf(the, sizeof the, "the %s", what);
    const char *k = as_lua_arg_string(L, i, the, &len);
    for (int j = 0; names[j]; j++)
        if (strlen(names[j]) == len && !memcmp(k, names[j], len)) return j;
    const char *fname = running_name(L);
    const char *near = nearest_known(k, len, names);
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    if (fname) {
        luaL_addstring(&b, fname);
        luaL_addstring(&b, ": ");
    }
    luaL_addstring(&b, "unknown ");
    luaL_addstring(&b, what);
    luaL_addstring(&b, " '");
    luaL_pushresult(&b);
    push_printable(L, k, len);
    lua_concat(L, 2);
    luaL_buffinit(L, &b);
    luaL_addstring(&b, "' (");
    add_choices(&b, near, names);
    luaL_addstring(&b, ")");
    luaL_pushresult(&b);
    lua_concat(L, 2);
    return as_lua_usage_error(L, lua_tostring(L, -1));
}

double as_lua_opt_number(lua_State *L, int t, const char *k, double def)
{
    int ty = lua_getfield(L, t, k);
    double v = def;
    if (ty != LUA_TNIL) {
        /* a number, not a string that reads as one ({dt = "1e-3"} is a slip
         * of a script's own, as the library's util.check takes it) */
        if (ty != LUA_TNUMBER) as_lua_bad_field(L, k, "number");
        v = lua_tonumber(L, -1);
    }
    lua_pop(L, 1);
    return v;
}

/* The value at the top of the stack as option k's string (a number is
 * taken, as luaL_checkstring takes it): luaL_checkstring(L, -1) named no
 * option, only the slot ("bad argument #-2 to 'on'"). */
const char *as_lua_field_string(lua_State *L, const char *k)
{
    const char *v = lua_tostring(L, -1);
    if (!v) as_lua_bad_field(L, k, "string");
    return v;
}

int as_lua_opt_bool(lua_State *L, int t, const char *k, int def)
{
    int ty = lua_getfield(L, t, k);
    int v = def;
    if (ty != LUA_TNIL) {
        if (ty != LUA_TBOOLEAN) as_lua_bad_field(L, k, "boolean");
        v = lua_toboolean(L, -1);
    }
    lua_pop(L, 1);
    return v;
}

/* Positive, finite and normal (a denormal step or mass is no number a
 * step can use: t + dt == t, or F / m overflows). */
double as_lua_check_positive(lua_State *L, double v, const char *what)
{
    if (!(v >= DBL_MIN) || !isfinite(v)) {
        char got[32];
        snprintf(got, sizeof got, "%g", v); /* lua_pushfstring has no %g */
        as_lua_usagef(L, "%s must be a positive finite number (got %s)", what, got);
    }
    return v;
}

/* Pushes k (len bytes) as a message writes it, as util.printable does: a
 * line break, a NUL or another control character as \n, \r or \ddd (the
 * message stays one line, and a key with a NUL is seen whole). */
static void push_printable(lua_State *L, const char *k, size_t len)
{
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    for (size_t i = 0; i < len; i++) {
        char e[8];
        const char *esc = as_lua_escape_byte((unsigned char)k[i], 0, e);
        if (esc) luaL_addstring(&b, esc);
        else luaL_addchar(&b, k[i]);
    }
    luaL_pushresult(&b);
}

/* Refuses a key that known does not list, naming the one meant and the
 * ones taken: "run: unknown option 'tmx' (did you mean 'tmax'? it takes
 * tmax, steady, ...)", as util.strict_options says it. */
void as_lua_check_options(lua_State *L, int t, const char *const *known, const char *fname)
{
    t = lua_absindex(L, t);
    lua_pushnil(L);
    while (lua_next(L, t)) {
        lua_pop(L, 1);
        int is_name = lua_type(L, -1) == LUA_TSTRING;
        size_t len = 0;
        const char *k = is_name ? lua_tolstring(L, -1, &len) : NULL;
        int ok = 0;
        /* the whole key: "tmax\0x" is not tmax (strcmp stopped at the NUL) */
        for (int i = 0; is_name && known[i]; i++) ok |= strlen(known[i]) == len && !memcmp(k, known[i], len);
        if (ok) continue;
        int top = lua_gettop(L);
        luaL_Buffer b;
        luaL_buffinit(L, &b);
        add_choices(&b, is_name ? nearest_known(k, len, known) : NULL, known);
        luaL_pushresult(&b);
        if (!is_name) { /* as util.strict_options says it: a usage error, one line */
            int ty = lua_type(L, top);
            if (ty == LUA_TNUMBER || ty == LUA_TBOOLEAN) {
                luaL_tolstring(L, top, NULL);
                lua_pushfstring(L, "%s: an option's key must be a name (got %s %s; %s)", fname, luaL_typename(L, top),
                                lua_tostring(L, -1), lua_tostring(L, top + 1));
            } else {
                lua_pushfstring(L, "%s: an option's key must be a name (got %s; %s)", fname, luaL_typename(L, top),
                                lua_tostring(L, top + 1));
            }
        } else {
            push_printable(L, k, len);
            lua_pushfstring(L, "%s: unknown option '%s' (%s)", fname, lua_tostring(L, -1), lua_tostring(L, top + 1));
        }
        as_lua_usage_error(L, lua_tostring(L, -1));
    }
}

void as_lua_register_options(lua_State *L, int mod)
{
    lua_pushcfunction(L, l_nearest);
    lua_setfield(L, mod, "nearest");
}
