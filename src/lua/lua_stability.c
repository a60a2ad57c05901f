/* Lua binding of the stability spectrum (stability.c):
 *   s:stability{method=, tol=, sym_tol=, vector=} -> table
 *       max_rate, max_rate_im, mode, modes (modes[m + 1] for m = 0..nphi/2),
 *       rigid, rigid_lambda, max_force (largest vertex force), method, vector (nv {x, y, z}), marginal (spring
 *       ids), rates (every eigenvalue lambda of J with its larger rate s:
 *       {re=, im= (of s), lambda_re=, lambda_im=, m=, rigid=}, largest re first)
 *   s:nudge(field, amplitude)   x += amplitude * field (a list of {x, y, z}) */
#include "activeshell.h"
#include "internal.h"
#include "as_stability.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static int check_method(lua_State *L, int t)
{
    static const char *const names[] = {"auto", "full", "block", NULL};
    lua_getfield(L, t, "method");
    int m = lua_isnil(L, -1) ? AS_STAB_AUTO : -1;
    if (m < 0) {
        const char *v = lua_tostring(L, -1);
        for (int i = 0; v && names[i]; i++)
            if (!strcmp(v, names[i])) m = i;
        if (m < 0) as_lua_usagef(L, "stability: method must be 'auto', 'full' or 'block' (got %s)", v ? v : luaL_typename(L, -1));
    }
    lua_pop(L, 1);
    return m;
}

static void push_vectors(lua_State *L, const double *v, int nv)
{
    lua_createtable(L, nv, 0);
    for (int i = 0; i < nv; i++) {
        lua_createtable(L, 3, 0);
        for (int c = 0; c < 3; c++) {
            lua_pushnumber(L, v[3 * i + c]);
            lua_rawseti(L, -2, c + 1);
        }
        lua_rawseti(L, -2, i + 1);
    }
}

static void set_num(lua_State *L, const char *k, double v)
{
    lua_pushnumber(L, v);
    lua_setfield(L, -2, k);
}

/* rates sorted by real part, largest first */
static const as_stability *sort_r;
static int by_rate(const void *a, const void *b)
{
    double x = sort_r->rate_re[*(const int *)a], y = sort_r->rate_re[*(const int *)b];
    return x < y ? 1 : x > y ? -1 : 0;
}

static void push_result(lua_State *L, as_shell *s, const as_stability *r)
{
    lua_createtable(L, 0, 12);
    set_num(L, "max_rate", r->max_rate);
    set_num(L, "max_rate_im", r->max_rate_im);
    lua_pushinteger(L, r->mode);
    lua_setfield(L, -2, "mode");
    lua_createtable(L, r->nm, 0);
    for (int m = 0; m < r->nm; m++) {
        lua_pushnumber(L, r->mode_rate[m]);
        lua_rawseti(L, -2, m + 1);
    }
    lua_setfield(L, -2, "modes");
    lua_pushinteger(L, r->rigid);
    lua_setfield(L, -2, "rigid");
    set_num(L, "rigid_lambda", r->rigid_lambda);
    set_num(L, "max_force", as_max_force(s)); /* about 0 where the linearisation point is an equilibrium */
    lua_pushstring(L, r->method == AS_STAB_BLOCK ? "block" : "full");
    lua_setfield(L, -2, "method");
    if (r->vector) {
        push_vectors(L, r->vector, s->nv);
        lua_setfield(L, -2, "vector");
    }
    lua_createtable(L, r->nmarginal, 0);
    for (int i = 0; i < r->nmarginal; i++) {
        lua_pushinteger(L, r->marginal[i] + 1);
        lua_rawseti(L, -2, i + 1);
    }
    lua_setfield(L, -2, "marginal");
    /* a userdata, not malloc: a memory error in the tables below leaked it */
    int *order = lua_newuserdatauv(L, (size_t)r->n * sizeof *order, 0);
    for (int i = 0; i < r->n; i++) order[i] = i;
    sort_r = r;
    qsort(order, (size_t)r->n, sizeof *order, by_rate);
    lua_createtable(L, r->n, 0);
    for (int i = 0; i < r->n; i++) {
        int e = order[i];
        lua_createtable(L, 0, 6);
        set_num(L, "re", r->rate_re[e]);
        set_num(L, "im", r->rate_im[e]);
        set_num(L, "lambda_re", r->lam_re[e]);
        set_num(L, "lambda_im", r->lam_im[e]);
        lua_pushinteger(L, r->m[e]);
        lua_setfield(L, -2, "m");
        lua_pushboolean(L, r->rigid_mode[e]);
        lua_setfield(L, -2, "rigid");
        lua_rawseti(L, -2, i + 1);
    }
    lua_remove(L, -2); /* order */
    lua_setfield(L, -2, "rates");
}

/* The result lives in a userdata while Lua tables are built, so that a
 * Lua error (out of memory) still frees it. */
static int gc_result(lua_State *L)
{
    as_stability_free(lua_touserdata(L, 1));
    return 0;
}

static int l_stability(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    as_stability_def d = as_default_stability();
    if (!lua_isnoneornil(L, 2)) {
        static const char *const known[] = {"method", "tol", "sym_tol", "vector", NULL};
        as_lua_arg_type(L, 2, "the options", LUA_TTABLE);
        as_lua_check_options(L, 2, known, "stability");
        d.method = check_method(L, 2);
        d.tol = as_lua_opt_number(L, 2, "tol", d.tol);
        d.sym_tol = as_lua_opt_number(L, 2, "sym_tol", d.sym_tol);
        lua_getfield(L, 2, "vector");
        if (!lua_isnil(L, -1) && !lua_isboolean(L, -1)) return as_lua_usagef(L, "stability: vector must be a boolean");
        if (!lua_isnil(L, -1)) d.vector = lua_toboolean(L, -1);
        lua_pop(L, 1);
    }
    if (s->in_step) return luaL_error(L, "stability: cannot be computed during a step");
    as_stability *r = lua_newuserdatauv(L, sizeof *r, 0);
    memset(r, 0, sizeof *r);
    lua_createtable(L, 0, 1);
    lua_pushcfunction(L, gc_result);
    lua_setfield(L, -2, "__gc");
    lua_setmetatable(L, -2);
    if (as_stability_compute(s, &d, r) != AS_OK) return luaL_error(L, "%s", s->err);
    push_result(L, s, r);
    as_stability_free(r);
    return 1;
}

static int l_nudge(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    as_lua_arg_type(L, 2, "the field", LUA_TTABLE);
    double a = as_lua_arg_number(L, 3, "the amplitude");
    if (!isfinite(a)) return as_lua_usagef(L, "nudge: amplitude must be finite");
    if (s->in_step) return luaL_error(L, "nudge: cannot move the shell during a step");
    if (luaL_len(L, 2) != s->nv) return as_lua_usagef(L, "nudge: the field must hold %d vectors {x, y, z}", s->nv);
    double *d = lua_newuserdatauv(L, 3 * (size_t)s->nv * sizeof *d, 0);
    for (int i = 0; i < s->nv; i++) {
        lua_geti(L, 2, i + 1);
        for (int c = 0; c < 3; c++) {
            int ok = lua_istable(L, -1) && lua_geti(L, -1, c + 1) != LUA_TNIL;
            d[3 * i + c] = ok ? lua_tonumberx(L, -1, &ok) : 0;
            if (!ok || !isfinite(d[3 * i + c])) return as_lua_usagef(L, "nudge: vertex %d is not a finite {x, y, z}", i + 1);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    /* every new position made before any is written: an overflow (a
     * finite field times a finite amplitude) leaves the shell as it was */
    for (int i = 0; i < 3 * s->nv; i++) {
        d[i] = s->x[i] + a * d[i];
        if (!isfinite(d[i])) {
            char amp[32];
            snprintf(amp, sizeof amp, "%g", a);
            return as_lua_usagef(L, "nudge: vertex %d would move to a non-finite position (amplitude %s times the field "
                                 "overflows)", i / 3 + 1, amp);
        }
    }
    memcpy(s->x, d, 3 * (size_t)s->nv * sizeof *d);
    as_touch_positions(s);
    return 0;
}

void as_lua_register_stability(lua_State *L, int mod, int methods)
{
    (void)mod;
    lua_pushcfunction(L, l_stability);
    lua_setfield(L, methods, "stability");
    lua_pushcfunction(L, l_nudge);
    lua_setfield(L, methods, "nudge");
}
