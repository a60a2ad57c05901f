/* Lua binding of the numerics (adaptive.c, fire.c):
 *   s.integrator = "dopri5" | "bs32"   (lua_shell.c; names from the core)
 *   s.rtol, s.atol                      adaptive tolerances, read and write
 *   s:numerics{rtol=, atol=, hmax=, locate=, event_tol=, samples=, chatter_dt=}
 *                                       sets any of them; s:numerics() -> the
 *                                       settings and counters in one table
 *   s:relax{ftol=1e-6, max_iter=1e6} -> reason, {steps, force_evals, wall_s, fmax}
 *   s:chatter() -> {{spring=, switches=, fast=}, ...} for the springs that
 *                  switched again within chatter_dt
 *   s:switch_counts() -> per-spring K changes (nil until the numerics exist)
 *   s:mark_velocity_full()  s.v is v(t) (at rest, before a jump): see
 *                           as_mark_velocity_full
 *   core.integrators -> {{name=, order=, adaptive=}, ...} */
#include "activeshell.h"
#include "internal.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <math.h>
#include <string.h>

#define SHELL_MT "activeshell.shell"

static void push_numerics(lua_State *L, as_shell *s)
{
    as_numerics_def d = as_get_numerics(s);
    as_numerics_stats st = as_get_numerics_stats(s);
    lua_createtable(L, 0, 14);
    const struct { const char *k; double v; } nums[] = {
        {"rtol", d.rtol}, {"atol", d.atol}, {"hmax", d.hmax}, {"event_tol", d.event_tol},
        {"chatter_dt", d.chatter_dt}, {"chatter_t", st.chatter_t}};
    for (size_t i = 0; i < sizeof nums / sizeof *nums; i++) {
        lua_pushnumber(L, nums[i].v);
        lua_setfield(L, -2, nums[i].k);
    }
    const struct { const char *k; long v; } ints[] = {
        {"samples", d.samples}, {"accepted", st.accepted}, {"rejected", st.rejected}, {"events", st.events},
        {"locate_evals", st.locate_evals}, {"switches", st.switches}, {"chattering", st.chattering}};
    for (size_t i = 0; i < sizeof ints / sizeof *ints; i++) {
        lua_pushinteger(L, ints[i].v);
        lua_setfield(L, -2, ints[i].k);
    }
    lua_pushboolean(L, d.locate);
    lua_setfield(L, -2, "locate");
}

/* s:numerics{...} sets; s:numerics() reads. */
static int l_numerics(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    if (!lua_isnoneornil(L, 2)) {
        as_lua_arg_type(L, 2, "the options", LUA_TTABLE);
        static const char *const known[] = {"rtol",      "atol",    "hmax",       "locate",
                                            "event_tol", "samples", "chatter_dt", NULL};
        as_lua_check_options(L, 2, known, "numerics");
        if (s->in_step) return luaL_error(L, "numerics: cannot change them during a step");
        as_numerics_def d = as_get_numerics(s);
        d.rtol = as_lua_opt_number(L, 2, "rtol", d.rtol);
        d.atol = as_lua_opt_number(L, 2, "atol", d.atol);
        d.hmax = as_lua_opt_number(L, 2, "hmax", d.hmax);
        d.event_tol = as_lua_opt_number(L, 2, "event_tol", d.event_tol);
        d.chatter_dt = as_lua_opt_number(L, 2, "chatter_dt", d.chatter_dt);
        double sm = as_lua_opt_number(L, 2, "samples", d.samples);
        if (sm != floor(sm) || sm < 1 || sm > 1000)
            return as_lua_usagef(L, "numerics: samples must be an integer in 1..1000");
        d.samples = (int)sm;
        if (lua_getfield(L, 2, "locate") != LUA_TNIL) {
            if (!lua_isboolean(L, -1)) return as_lua_usagef(L, "numerics: locate must be a boolean");
            d.locate = lua_toboolean(L, -1);
        }
        lua_pop(L, 1);
        if (as_set_numerics(s, &d)) return luaL_error(L, "%s", s->err);
    }
    push_numerics(L, s);
    return 1;
}

/* s:relax{ftol=, max_iter=} -> reason, stats */
static int l_relax(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    double ftol = 1e-6, it = 1e6;
    if (!lua_isnoneornil(L, 2)) {
        as_lua_arg_type(L, 2, "the options", LUA_TTABLE);
        static const char *const known[] = {"ftol", "max_iter", NULL};
        as_lua_check_options(L, 2, known, "relax");
        ftol = as_lua_opt_number(L, 2, "ftol", ftol);
        it = as_lua_opt_number(L, 2, "max_iter", it);
    }
    if (!(ftol > 0) || !isfinite(ftol)) return as_lua_usagef(L, "relax: ftol must be a positive finite number");
    if (!(it >= 1) || it != floor(it) || it > 1e15) return as_lua_usagef(L, "relax: max_iter must be a positive integer");
    if (s->in_step || s->running) return luaL_error(L, "relax: shell is running (a callback cannot relax its own shell)");
    as_run_stats st;
    as_fire(s, ftol, (long)it, &st);
    as_lua_push_run_result(L, s, &st);
    lua_pushnumber(L, as_max_force(s));
    lua_setfield(L, -2, "fmax");
    return 2;
}

static int l_chatter(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    const long *fast, *count = as_switch_counts(s, &fast);
    lua_newtable(L);
    for (int i = 0, n = 0; count && i < s->ns; i++) {
        if (!fast[i]) continue;
        lua_createtable(L, 0, 3);
        lua_pushinteger(L, i + 1);
        lua_setfield(L, -2, "spring");
        lua_pushinteger(L, count[i]);
        lua_setfield(L, -2, "switches");
        lua_pushinteger(L, fast[i]);
        lua_setfield(L, -2, "fast");
        lua_rawseti(L, -2, ++n);
    }
    return 1;
}

/* s:mark_velocity_full(): s.v is v(t), not the paper's v(t - dt/2) */
static int l_mark_velocity_full(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    if (as_mark_velocity_full(s)) return luaL_error(L, "%s", s->err);
    return 0;
}

static int l_switch_counts(lua_State *L)
{
    as_shell *s = as_lua_check_shell(L, 1);
    const long *count = as_switch_counts(s, NULL);
    if (!count) {
        lua_pushnil(L);
        return 1;
    }
    lua_createtable(L, s->ns, 0);
    for (int i = 0; i < s->ns; i++) {
        lua_pushinteger(L, count[i]);
        lua_rawseti(L, -2, i + 1);
    }
    return 1;
}

/* s.rtol and s.atol: properties (lua_props.c's registry). */
static int get_tol(lua_State *L, int rel)
{
    as_numerics_def d = as_get_numerics(as_lua_check_shell(L, 1));
    lua_pushnumber(L, rel ? d.rtol : d.atol);
    return 1;
}
static int get_rtol(lua_State *L) { return get_tol(L, 1); }
static int get_atol(lua_State *L) { return get_tol(L, 0); }

static int set_tol(lua_State *L, int rel)
{
    as_shell *s = as_lua_check_shell(L, 1);
    as_numerics_def d = as_get_numerics(s);
    int ok;
    double v = lua_tonumberx(L, 3, &ok);
    if (!ok) return as_lua_usagef(L, "%s must be a number (got %s)", rel ? "rtol" : "atol", luaL_typename(L, 3));
    *(rel ? &d.rtol : &d.atol) = v;
    if (as_set_numerics(s, &d)) return as_lua_usagef(L, "%s", s->err);
    return 0;
}
static int set_rtol(lua_State *L) { return set_tol(L, 1); }
static int set_atol(lua_State *L) { return set_tol(L, 0); }

void as_lua_register_numerics(lua_State *L, int mod, int methods)
{
    static const luaL_Reg fns[] = {{"numerics", l_numerics}, {"relax", l_relax}, {"chatter", l_chatter},
                                   {"switch_counts", l_switch_counts}, {"mark_velocity_full", l_mark_velocity_full},
                                   {NULL, NULL}};
    for (const luaL_Reg *r = fns; r->name; r++) {
        lua_pushcfunction(L, r->func);
        lua_setfield(L, methods, r->name);
    }
    static const as_lua_prop props[] = {{"rtol", get_rtol, set_rtol}, {"atol", get_atol, set_atol}, {NULL, NULL, NULL}};
    as_lua_add_props(L, props);
    lua_createtable(L, AS_INT_COUNT, 0);
    for (int i = 0; i < AS_INT_COUNT; i++) {
        lua_createtable(L, 0, 3);
        lua_pushstring(L, as_integrator_name(i));
        lua_setfield(L, -2, "name");
        lua_pushinteger(L, as_integrator_order(i));
        lua_setfield(L, -2, "order");
        lua_pushboolean(L, as_integrator_adaptive(i));
        lua_setfield(L, -2, "adaptive");
        lua_rawseti(L, -2, i + 1);
    }
    lua_setfield(L, mod, "integrators");
}
