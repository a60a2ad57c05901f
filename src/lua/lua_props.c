/* The shell's scalar fields as Lua properties: s.t, s.dt, s.angle, ...
 * Each is a row {name, get, set} of a table; the binding's __index finds
 * a property's getter by one table lookup (then a method), as liolib.c
 * finds a file's methods, and __newindex its setter. A setter receives
 * the shell at 1, the key at 2 and the value at 3; the dispatcher has
 * already refused writes during a step. Other files register their own
 * rows (lua_numerics.c: rtol, atol). */
#include "activeshell.h"
#include "as_axial.h"
#include "internal.h"
#include "lua_shell.h"

#include <float.h>
#include <lauxlib.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define S(L) as_lua_check_shell(L, 1)

/* A number to store: finite (and for most fields bounded below). */
static double number_arg(lua_State *L, const char *k)
{
    int ok;
    double v = lua_tonumberx(L, 3, &ok);
    if (!ok) as_lua_usagef(L, "%s must be a number (got %s)", k, luaL_typename(L, 3));
    if (!isfinite(v)) as_lua_usagef(L, "%s must be finite (got %s)", k, lua_tostring(L, 3));
    return v;
}

static double positive_arg(lua_State *L, const char *k)
{
    double v = number_arg(L, k);
    if (!(v >= DBL_MIN)) as_lua_usagef(L, "%s must be a positive finite number (got %s)", k, lua_tostring(L, 3));
    return v;
}

static double nonnegative_arg(lua_State *L, const char *k)
{
    double v = number_arg(L, k);
    if (!(v >= 0)) as_lua_usagef(L, "%s must be >= 0 (got %s)", k, lua_tostring(L, 3));
    return v;
}

static int boolean_arg(lua_State *L, const char *k)
{
    if (!lua_isboolean(L, 3)) as_lua_usagef(L, "%s must be true or false (got %s)", k, luaL_typename(L, 3));
    return lua_toboolean(L, 3);
}

static int get_t(lua_State *L) { lua_pushnumber(L, S(L)->t); return 1; }
static int get_pressure(lua_State *L) { lua_pushnumber(L, S(L)->pressure); return 1; }
static int get_dt(lua_State *L) { lua_pushnumber(L, S(L)->dyn.dt); return 1; }
static int get_zeta(lua_State *L) { lua_pushnumber(L, S(L)->dyn.zeta); return 1; }
static int get_m(lua_State *L) { lua_pushnumber(L, S(L)->dyn.m); return 1; }
static int get_steps(lua_State *L) { lua_pushinteger(L, S(L)->step); return 1; }
static int get_integrator(lua_State *L) { lua_pushstring(L, as_integrator_name(S(L)->dyn.integrator)); return 1; }
static int get_fix_drift(lua_State *L) { lua_pushboolean(L, S(L)->dyn.fix_drift); return 1; }
static int get_angle(lua_State *L) { lua_pushstring(L, S(L)->dyn.exact_angle ? "exact" : "chord"); return 1; }
static int get_exact_angle(lua_State *L) { lua_pushboolean(L, S(L)->dyn.exact_angle); return 1; }
static int get_threads(lua_State *L) { lua_pushinteger(L, S(L)->threads); return 1; }
static int get_nv(lua_State *L) { lua_pushinteger(L, S(L)->nv); return 1; }
static int get_ns(lua_State *L) { lua_pushinteger(L, S(L)->ns); return 1; }
static int get_nrings(lua_State *L) { lua_pushinteger(L, S(L)->nrings); return 1; }
static int get_nphi(lua_State *L) { lua_pushinteger(L, S(L)->globe.nphi); return 1; }
static int get_ntheta(lua_State *L) { lua_pushinteger(L, S(L)->globe.ntheta); return 1; }
static int get_R(lua_State *L) { lua_pushnumber(L, S(L)->globe.R); return 1; }
static int get_nquad(lua_State *L) { lua_pushinteger(L, S(L)->nquad); return 1; }
static int get_ntri(lua_State *L) { lua_pushinteger(L, 4 * S(L)->nquad + S(L)->ntri); return 1; }
static int get_npolar(lua_State *L) { lua_pushinteger(L, S(L)->ntri); return 1; }
static int get_force_evals(lua_State *L) { lua_pushinteger(L, S(L)->force_evals); return 1; }
static int get_vtol(lua_State *L) { lua_pushnumber(L, S(L)->steady.vtol); return 1; }
static int get_settle(lua_State *L) { lua_pushnumber(L, S(L)->steady.settle); return 1; }
static int get_last_switch(lua_State *L) { lua_pushnumber(L, S(L)->last_switch_t); return 1; }
/* the end of the adaptive step that a landing on tmax keeps (the next run
 * goes on from it, and that step's callbacks saw it), or nil */
static int get_landing_step_end(lua_State *L)
{
    double t_full;
    if (as_adapt_landing(S(L), &t_full)) lua_pushnumber(L, t_full);
    else lua_pushnil(L);
    return 1;
}
static int get_south(lua_State *L) { lua_pushinteger(L, S(L)->south + 1); return 1; }
static int get_north(lua_State *L) { lua_pushinteger(L, S(L)->north + 1); return 1; }

static int set_t(lua_State *L)
{
    as_shell *s = S(L);
    double t = number_arg(L, "t"), before = s->t;
    s->t = t;
    if (t < before) as_callbacks_time_back(s); /* (the hooks' time triggers start again from t) */
    return 0;
}
static int set_pressure(lua_State *L) { S(L)->pressure = number_arg(L, "pressure"); return 0; }
/* the rest of a step cut at a located switch is at most one step: a dt
 * set below it drops it (the next step is the new dt), so that a saved
 * rest never exceeds its dt (the checkpoint refuses one that does) */
static int set_dt(lua_State *L)
{
    as_shell *s = S(L);
    s->dyn.dt = positive_arg(L, "dt");
    if (s->step_rest > s->dyn.dt) s->step_rest = 0;
    return 0;
}
static int set_m(lua_State *L) { S(L)->dyn.m = positive_arg(L, "m"); return 0; }
static int set_zeta(lua_State *L) { S(L)->dyn.zeta = nonnegative_arg(L, "zeta"); return 0; }
static int set_vtol(lua_State *L) { S(L)->steady.vtol = positive_arg(L, "vtol"); return 0; }
static int set_settle(lua_State *L) { S(L)->steady.settle = nonnegative_arg(L, "settle"); return 0; }

static int set_integrator(lua_State *L)
{
    if (lua_type(L, 3) != LUA_TSTRING && lua_type(L, 3) != LUA_TNUMBER)
        as_lua_usagef(L, "integrator must be a name, one of exp, verlet, euler, gjf, rk4, bs32, dopri5 (got %s)",
                           as_lua_push_got(L, 3));
    int i = as_integrator_from_name(lua_tostring(L, 3));
    if (lua_type(L, 3) != LUA_TSTRING || i < 0)
        as_lua_usagef(L, "unknown integrator '%s' (exp, verlet, euler, gjf, rk4, bs32, dopri5)", as_lua_push_shown(L, 3));
    if (as_set_integrator(S(L), i)) as_lua_usagef(L, "%s", as_error(S(L)));
    return 0;
}

static int set_threads(lua_State *L)
{
    as_lua_set_threads(L, S(L), 3);
    return 0;
}

static int set_fix_drift(lua_State *L)
{
    as_shell *s = S(L);
    s->dyn.fix_drift = boolean_arg(L, "fix_drift");
    s->f_valid = 0; /* the cached forces were made under the other setting */
    return 0;
}

/* s.watch_bound: the watches skip the steps their bound proves have no
 * crossing (the same bits either way; watch_bound.c) */
static int get_watch_bound(lua_State *L) { lua_pushboolean(L, as_watch_bound(S(L))); return 1; }
static int set_watch_bound(lua_State *L)
{
    as_set_watch_bound(S(L), boolean_arg(L, "watch_bound"));
    return 0;
}

static int set_angle(lua_State *L)
{
    as_shell *s = S(L);
    int exact = as_lua_check_angle(L, 3);
    if (exact != s->dyn.exact_angle) s->k_version++; /* invalidates cached curvature */
    s->dyn.exact_angle = exact;
    return 0;
}

static int set_exact_angle(lua_State *L) /* the boolean alias of angle */
{
    as_shell *s = S(L);
    int exact = boolean_arg(L, "exact_angle");
    if (exact != s->dyn.exact_angle) s->k_version++;
    s->dyn.exact_angle = exact;
    return 0;
}

static int get_pole(lua_State *L) { lua_pushstring(L, as_pole_name(S(L)->dyn.pole)); return 1; }

static int set_pole(lua_State *L) /* pole.c: how the meridians turn through a pole */
{
    as_shell *s = S(L);
    int pole = lua_type(L, 3) == LUA_TSTRING ? as_pole_from_name(lua_tostring(L, 3)) : -1;
    if (pole < 0) as_lua_usagef(L, "pole must be \"circle\" or \"ring\" (got %s)", as_lua_push_shown(L, 3));
    if (pole != s->dyn.pole) s->k_version++; /* invalidates cached curvature */
    s->dyn.pole = pole;
    return 0;
}

static int get_symmetry(lua_State *L) { lua_pushstring(L, as_symmetry_name(as_get_symmetry(S(L)))); return 1; }

/* symmetry.c: "axial" steps one meridian and the poles, "none" the network */
static int set_symmetry(lua_State *L)
{
    as_shell *s = S(L);
    int sym = lua_type(L, 3) == LUA_TSTRING ? as_symmetry_from_name(lua_tostring(L, 3)) : -1;
    if (sym < 0) as_lua_usagef(L, "symmetry must be \"none\" or \"axial\" (got %s)", as_lua_push_shown(L, 3));
    if (as_set_symmetry(s, sym)) as_lua_usagef(L, "%s", as_error(s));
    return 0;
}

static const as_lua_prop props[] = {
    {"t", get_t, set_t},
    {"pressure", get_pressure, set_pressure},
    {"dt", get_dt, set_dt},
    {"zeta", get_zeta, set_zeta},
    {"m", get_m, set_m},
    {"steps", get_steps, NULL},
    {"integrator", get_integrator, set_integrator},
    {"fix_drift", get_fix_drift, set_fix_drift},
    {"angle", get_angle, set_angle},
    {"exact_angle", get_exact_angle, set_exact_angle},
    {"pole", get_pole, set_pole},
    {"symmetry", get_symmetry, set_symmetry},
    {"threads", get_threads, set_threads},
    {"watch_bound", get_watch_bound, set_watch_bound},
    {"nv", get_nv, NULL},
    {"ns", get_ns, NULL},
    {"nrings", get_nrings, NULL},
    {"nphi", get_nphi, NULL},
    {"ntheta", get_ntheta, NULL},
    {"R", get_R, NULL},
    {"nquad", get_nquad, NULL},
    {"ntri", get_ntri, NULL},
    {"npolar", get_npolar, NULL},
    {"force_evals", get_force_evals, NULL},
    {"vtol", get_vtol, set_vtol},
    {"settle", get_settle, set_settle},
    {"last_switch", get_last_switch, NULL},
    {"landing_step_end", get_landing_step_end, NULL},
    {"south", get_south, NULL},
    {"north", get_north, NULL},
    {NULL, NULL, NULL}};

void as_lua_register_props(lua_State *L)
{
    as_lua_add_props(L, props);
}
