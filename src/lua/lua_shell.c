/* The Lua binding's shell: its userdata and lifetime, its methods, its
 * runs, and the module "activeshell.core"'s metatables. C error codes
 * become Lua errors here. The binding's other concerns are its sibling
 * files (lua_binding.h): callbacks, triggers, views, options, fields, the
 * run's observers (lua_run_observers.c).
 * Indices are 1-based here. */
#include "activeshell.h"
#include "as_axial.h"
#include "internal.h"
#include "lua_binding.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <lua.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <stdarg.h>
#include <stdint.h>
#include <strings.h>
#include <string.h>

volatile sig_atomic_t as_lua_in_run = 0;
int as_lua_closing = 0;

/* (a finalizer run by lua_close: its shell's memory was never freed,
 * found by LeakSanitizer) */
static int refuse_at_close(lua_State *L, const char *what)
{
    return luaL_error(L, "%s: no shell can be made while the program ends (in a finalizer run by its close: it would never be freed)", what);
}

/* The registry's set of pcall and xpcall as the base library made them:
 * the C functions that may be below a <close> that frees a shell. */
static const char pcalls_key = 0;

/* The shell at index i. A method called with a dot (s.area(), s.run{...})
 * gets no shell as its first argument: the refusal says so, as the
 * library's objects do (util.colon), rather than luaL's "bad argument #1
 * to 'area' (activeshell.shell expected, got no value)". */
static lshell *check_shell(lua_State *L, int i)
{
    lshell *ls = luaL_testudata(L, i, SHELL_MT);
    lua_Debug ar;
    if (!ls && i == 1 && lua_getstack(L, 0, &ar) && lua_getinfo(L, "n", &ar) && ar.name && *ar.namewhat)
        as_lua_usagef(L, "%s: call it with a colon, as s:%s(...) (activeshell.shell expected as its object, got %s)",
                      ar.name, ar.name, as_lua_push_got(L, 1));
    if (!ls) ls = as_lua_arg_udata(L, i, SHELL_MT, "the shell");
    if (!ls->s || ls->closed) luaL_error(L, "shell has been freed");
    return ls;
}

/* Whether a closed shell's arrays may be freed now: no C function of the
 * binding may be below us holding them. Lua code runs inside methods
 * (an option table's __index, a finalizer run by an allocation, a
 * callback), and any of it may close the shell. So the arrays are freed
 * at once only when the calling thread is the main one and nothing below
 * the caller (from level `from`) is a C function but pcall or xpcall;
 * otherwise when the run ends or the collector takes the shell, which it
 * cannot while a C function has it on its stack. */
static int free_is_safe(lua_State *L, int from)
{
    if (!lua_pushthread(L)) { /* a coroutine: its resumer may be a method */
        lua_pop(L, 1);
        return 0;
    }
    lua_pop(L, 1);
    if (!lua_checkstack(L, 3)) return 0;
    lua_Debug ar;
    int top = lua_gettop(L);
    for (int level = from; lua_getstack(L, level, &ar); level++) {
        if (!lua_getinfo(L, "Sf", &ar)) return 0; /* pushes the function */
        int plain = *ar.what != 'C';
        if (!plain && lua_rawgetp(L, LUA_REGISTRYINDEX, &pcalls_key) == LUA_TTABLE) {
            lua_pushvalue(L, -2);
            plain = lua_rawget(L, -2) != LUA_TNIL;
        }
        lua_settop(L, top);
        if (!plain) return 0;
    }
    return 1;
}

/* Frees a closed shell's arrays unless a run or a C function below may
 * still use them: then do_run, at the run's end, or the collector does. */
static void release_closed(lua_State *L, lshell *ls, int from)
{
    if (!ls->s || ls->running || !free_is_safe(L, from)) return;
    as_free(ls->s);
    ls->s = NULL;
}

/* ---- the shell object ---- */

/* s.threads = n (the value at index idx): a whole number 1..AS_MAX_THREADS. */
void as_lua_set_threads(lua_State *L, as_shell *s, int idx)
{
    int ok;
    lua_Integer n = lua_tointegerx(L, idx, &ok);
    if (!ok) as_lua_usagef(L, "threads must be a whole number (got %s)", luaL_typename(L, idx));
    if (n < 1 || n > AS_MAX_THREADS) as_lua_usagef(L, "threads must be 1..%d (got %I)", AS_MAX_THREADS, n);
    int rc = as_set_threads(s, (int)n);
    if (rc == AS_EINVAL) as_lua_usagef(L, "%s", s->err);
    if (rc) luaL_error(L, "%s", s->err); /* its rows over the memory cap: not the script's mistake */
}

/* The turn angle by name: "exact" (the paper's equation, the default) or
 * "chord" (sqrt(2(1 - cos)), the approximation it cites). */
int as_lua_check_angle(lua_State *L, int idx)
{
    const char *a = lua_tostring(L, idx);
    if (lua_type(L, idx) == LUA_TSTRING && !strcmp(a, "exact")) return 1;
    if (lua_type(L, idx) == LUA_TSTRING && !strcmp(a, "chord")) return 0;
    return as_lua_usagef(L, "angle must be \"exact\" or \"chord\" (got %s)", a ? a : luaL_typename(L, idx));
}

static int l_globe(lua_State *L)
{
    if (as_lua_closing) return refuse_at_close(L, "globe");
    as_globe_def d = as_default_globe();
    static const char *const known[] = {"R", "ntheta", "nphi", "dt", "zeta", "m", "integrator", "threads", "angle", "fix_drift", "symmetry", NULL};
    if (!lua_isnoneornil(L, 1)) {
        as_lua_arg_type(L, 1, "the options", LUA_TTABLE);
        as_lua_check_options(L, 1, known, "globe");
        d.R = as_lua_opt_number(L, 1, "R", d.R);
        double nt = as_lua_opt_number(L, 1, "ntheta", d.ntheta), np = as_lua_opt_number(L, 1, "nphi", d.nphi);
        if (nt != floor(nt) || np != floor(np) || !isfinite(nt) || !isfinite(np))
            return as_lua_usagef(L, "globe: ntheta and nphi must be integers");
        char got[32]; /* the integer as written (lua_pushfstring's %f writes 27.0) */
        if (nt < 3 || nt > 2000) {
            snprintf(got, sizeof got, "%.15g", nt);
            return as_lua_usagef(L, "globe: ntheta must be between 3 and 2000 (got %s)", got);
        }
        if (np < 4 || np > 4000 || fmod(np, 2) != 0) {
            snprintf(got, sizeof got, "%.15g", np);
            return as_lua_usagef(L, "globe: nphi must be even and between 4 and 4000 (got %s)", got);
        }
        d.ntheta = (int)nt;
        d.nphi = (int)np;
    }
    lshell *ls = lua_newuserdatauv(L, sizeof *ls, 1);
    memset(ls, 0, sizeof *ls);
    ls->err_ref = LUA_NOREF;
    char err[256];
    int grc = as_globe(&ls->s, &d, err, sizeof err);
    if (grc == AS_ENOMEM) { /* discarded shells may hold the memory: collect them, then try again */
        lua_gc(L, LUA_GCCOLLECT);
        grc = as_globe(&ls->s, &d, err, sizeof err);
    }
    if (grc == AS_EINVAL) return as_lua_usagef(L, "%s", err); /* R, or a network over the size limit */
    if (grc) return luaL_error(L, "%s", err);
    ls->s->index_base = 1; /* its messages count as Lua does */
    as_lua_memory_pressure(L, ls->s);
    luaL_setmetatable(L, SHELL_MT);
    lua_newtable(L); /* cache of views */
    lua_setiuservalue(L, -2, 1);
    if (!lua_isnoneornil(L, 1)) {
        as_dynamics *dy = &ls->s->dyn;
        dy->dt = as_lua_check_positive(L, as_lua_opt_number(L, 1, "dt", dy->dt), "dt");
        dy->m = as_lua_check_positive(L, as_lua_opt_number(L, 1, "m", dy->m), "m");
        dy->zeta = as_lua_opt_number(L, 1, "zeta", dy->zeta);
        if (!(dy->zeta >= 0) || !isfinite(dy->zeta)) return as_lua_usagef(L, "zeta must be finite and >= 0");
        if (lua_getfield(L, 1, "integrator") != LUA_TNIL) {
            int i = as_integrator_from_name(as_lua_field_string(L, "integrator"));
            if (i < 0) return as_lua_usagef(L, "globe: unknown integrator '%s'", as_lua_push_shown(L, -1));
            dy->integrator = i;
        }
        lua_pop(L, 1);
        if (lua_getfield(L, 1, "threads") != LUA_TNIL) as_lua_set_threads(L, ls->s, -1);
        lua_pop(L, 1);
        if (lua_getfield(L, 1, "angle") != LUA_TNIL) dy->exact_angle = as_lua_check_angle(L, -1);
        lua_pop(L, 1);
        if (lua_getfield(L, 1, "fix_drift") != LUA_TNIL) {
            if (!lua_isboolean(L, -1))
                return as_lua_usagef(L, "globe: fix_drift must be true or false (got %s)", luaL_typename(L, -1));
            dy->fix_drift = lua_toboolean(L, -1);
        }
        lua_pop(L, 1);
        if (lua_getfield(L, 1, "symmetry") != LUA_TNIL) { /* after the integrator, which it checks */
            int sym = lua_type(L, -1) == LUA_TSTRING ? as_symmetry_from_name(lua_tostring(L, -1)) : -1;
            if (sym < 0) return as_lua_usagef(L, "globe: symmetry must be \"none\" or \"axial\" (got %s)", as_lua_push_shown(L, -1));
            if (as_set_symmetry(ls->s, sym)) return as_lua_usagef(L, "globe: %s", as_error(ls->s));
        }
        lua_pop(L, 1);
    }
    return 1;
}

/* <close>: the shell takes no more calls; its arrays go now or, while
 * C code may still hold them, once it cannot (release_closed). */
static int l_close(lua_State *L)
{
    lshell *ls = as_lua_arg_udata(L, 1, SHELL_MT, "the shell");
    ls->closed = 1;
    release_closed(L, ls, 1);
    return 0;
}

/* The collector: nothing can hold the shell any more (a C function that
 * held it would have kept it reachable). */
static int l_gc(lua_State *L)
{
    lshell *ls = as_lua_arg_udata(L, 1, SHELL_MT, "the shell");
    if (ls->running) return 0; /* cannot happen: a run holds its shell on the stack */
    if (ls->s) {
        as_free(ls->s);
        ls->s = NULL;
    }
    luaL_unref(L, LUA_REGISTRYINDEX, ls->err_ref);
    ls->err_ref = LUA_NOREF;
    return 0;
}

/* A closed shell is "shell (closed)", as Lua's closed file is "file
 * (closed)": tostring of any value gives text (util.printable, a
 * message quoting it), where it raised "shell has been freed" */
static int l_tostring(lua_State *L)
{
    lshell *t = luaL_testudata(L, 1, SHELL_MT);
    if (t && (!t->s || t->closed)) {
        lua_pushliteral(L, "shell (closed)");
        return 1;
    }
    lshell *ls = check_shell(L, 1);
    as_shell *s = ls->s;
    lua_pushfstring(L, "shell(%d vertices, %d springs, t=%f, p=%f)", s->nv, s->ns, s->t, s->pressure);
    return 1;
}

/* ---- methods ---- */

static int l_area(lua_State *L) { lua_pushnumber(L, as_area(check_shell(L, 1)->s)); return 1; }
static int l_volume(lua_State *L) { lua_pushnumber(L, as_volume(check_shell(L, 1)->s)); return 1; }
static int l_aspect(lua_State *L) { lua_pushnumber(L, as_aspect(check_shell(L, 1)->s)); return 1; }
static int l_pole_distance(lua_State *L) { lua_pushnumber(L, as_pole_distance(check_shell(L, 1)->s)); return 1; }
static int l_req(lua_State *L) { lua_pushnumber(L, as_equatorial_radius(check_shell(L, 1)->s)); return 1; }
static int l_max_speed(lua_State *L) { lua_pushnumber(L, as_max_speed(check_shell(L, 1)->s)); return 1; }
/* s:time_reached(t [, now]) -> whether the run has reached time t (at s.t,
 * or at now), as its triggers count it: within the rounding a sum of
 * steps makes (the one rule the Lua side's marks and steps use too). */
static int l_time_reached(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    double t0 = as_lua_arg_number(L, 2, "the time"), now = as_lua_opt_arg_number(L, 3, "the time now", s->t);
    lua_pushboolean(L, as_time_reached_at(s, now, t0));
    return 1;
}
/* s:is_steady{vtol=, settle=} -> whether the state is steady by the run's
 * own test (its check steps make it; the shell's vtol and settle unless
 * given), the step grid not asked: a driver between runs decides as the
 * run would have. */
static int l_is_steady(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    as_shell *s = ls->s;
    static const char *const known[] = {"vtol", "settle", NULL};
    double vtol = s->steady.vtol, settle = s->steady.settle;
    if (!lua_isnoneornil(L, 2)) {
        as_lua_arg_type(L, 2, "the options", LUA_TTABLE);
        as_lua_check_options(L, 2, known, "is_steady");
        vtol = as_lua_opt_number(L, 2, "vtol", vtol);
        settle = as_lua_opt_number(L, 2, "settle", settle);
    }
    as_lua_check_positive(L, vtol, "is_steady: vtol");
    if (!(settle >= 0) || !isfinite(settle)) return as_lua_usagef(L, "is_steady: settle must be finite and >= 0");
    if (ls->running) return luaL_error(L, "shell is running (is_steady decides between runs)");
    lua_pushboolean(L, as_steady_now(s, vtol, settle));
    return 1;
}
/* s:stop_at(t [, name]) from a callback: the run in progress ends at the
 * first step boundary that reaches t, where tmax would (before that
 * step's hooks), stopped by name; math.huge cancels it */
static int l_stop_at(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    double t = as_lua_arg_number(L, 2, "the time");
    const char *name = as_lua_opt_arg_string(L, 3, "the name", "stop_at", NULL);
    if (t != t) return as_lua_usagef(L, "stop_at: the time must be a number, not NaN");
    if (!s->running) return as_lua_usagef(L, "stop_at: no run in progress (call it from a callback; a run's own end is its tmax)");
    as_stop_at(s, t, name);
    return 0;
}
static int l_shape_speed(lua_State *L) { lua_pushnumber(L, as_shape_speed(check_shell(L, 1)->s)); return 1; }
/* s:drift() -> speed, vx, vy, vz of the centre of mass */
static int l_drift(lua_State *L)
{
    double v[3];
    as_com_velocity(check_shell(L, 1)->s, v);
    lua_pushnumber(L, sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    for (int c = 0; c < 3; c++) lua_pushnumber(L, v[c]);
    return 4;
}
/* s:net_force() -> |F|, Fx, Fy, Fz: the sum of all vertex forces */
static int l_net_force(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    if (ls->s->in_step) return luaL_error(L, "net_force: not available during a step");
    double f[3];
    as_forces_for_reader(ls->s); /* on the symmetric path, the wedge's */
    as_net_force(ls->s, f);
    lua_pushnumber(L, sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]));
    for (int c = 0; c < 3; c++) lua_pushnumber(L, f[c]);
    return 4;
}
static int l_max_force(lua_State *L) { lua_pushnumber(L, as_max_force(check_shell(L, 1)->s)); return 1; }
static int l_ke(lua_State *L) { lua_pushnumber(L, as_kinetic_energy(check_shell(L, 1)->s)); return 1; }
static int l_asym(lua_State *L) { lua_pushnumber(L, as_asymmetry(check_shell(L, 1)->s)); return 1; }
static int l_stable_dt(lua_State *L) { lua_pushnumber(L, as_stable_dt(check_shell(L, 1)->s)); return 1; }
static int l_energy(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    lua_pushnumber(L, as_spring_energy(s, s->x));
    return 1;
}

static int check_kind(lua_State *L, int i)
{
    static const char *const kinds[] = {"lat", "long", NULL};
    return as_lua_check_choice(L, i, "spring kind", kinds);
}

static int l_fraction(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    lua_pushnumber(L, as_excited_fraction(s, check_kind(L, 2)));
    return 1;
}

/* s:spectrum("long" [, meridian]) : curvatures of one great half-circle,
 * south pole to north pole; s:spectrum("lat" [, index]) : one spring of
 * each ring, south to north (the paper's Figure 2). */
static int l_spectrum(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    int kind = check_kind(L, 2);
    lua_Integer at = as_lua_opt_arg_integer(L, 3, "the meridian or column", 1);
    int nphi = s->globe.nphi, nth = s->globe.ntheta;
    if (at < 1 || at > nphi) return as_lua_usagef(L, "spectrum: the meridian or column must be in 1..%d (got %I)", nphi, at);
    const double *chi = as_quantity(s, AS_Q_CURVATURE);
    if (kind == AS_LONG) {
        lua_createtable(L, nth, 0);
        for (int i = 0; i < nth; i++) {
            lua_pushnumber(L, chi[as_spring_id(s, AS_LONG, (int)at - 1, i)]);
            lua_rawseti(L, -2, i + 1);
        }
    } else {
        lua_createtable(L, s->nrings, 0);
        for (int j = 0; j < s->nrings; j++) {
            lua_pushnumber(L, chi[j * nphi + (at - 1)]);
            lua_rawseti(L, -2, j + 1);
        }
    }
    return 1;
}

/* The saved watches that the rules installed on a loaded shell do not
 * match (none installed: s:save and shell.load keep K and the watches'
 * sides, not the rules, which are code): one line on stderr, control
 * characters of a watch's name escaped, and the run goes on afresh. */
static void warn_rules_afresh(const char *why)
{
    fputs("activeshell: warning: ", stderr);
    as_lua_put_escaped(why, strlen(why));
    fputs(": the run goes on with the rules installed now, afresh (install the saved rules again before the run, "
          "or use shell.checkpoint.save and shell.checkpoint.load(path, {rule}))\n", stderr);
}

/* Runs as_run with the Lua thread set up for callbacks; returns reason and
 * a stats table, or raises the error of a failing callback. */
static int do_run(lua_State *L, lshell *ls, const as_run_def *def)
{
    if (ls->running) return luaL_error(L, "shell is running (a callback cannot step, run or relax its own shell)");
    if (as_pending_watches(ls->s) || as_pending_hooks(ls->s) > 0) { /* a loaded checkpoint's watch and hook states */
        char err[512];
        /* other rules: they start afresh, said in one line (shell.load then
         * a run without the rule again went on silently as another run) */
        if (as_restore_watches(ls->s, err, sizeof err) < 0) warn_rules_afresh(err);
    }
    int observer = as_lua_run_started(L, def, ls->s);
    if (ls->closed) { /* by the observer, or by Lua code run while the arguments were read */
        if (as_lua_run_observer_close(L, observer)) return lua_error(L);
        return luaL_error(L, "shell has been freed (closed before its run could start)");
    }
    as_run_stats st;
    ls->L = L;
    ls->self = 1;
    ls->running = 1;
    /* (a run inside another's callback: the outer one is still running) */
    sig_atomic_t outer_in_run = as_lua_in_run;
    as_lua_hook hook = as_lua_hook_get(L);
    as_lua_in_run = 1;
    as_run(ls->s, def, &st);
    as_lua_in_run = outer_in_run;
    int observer_stopped = as_lua_run_observer_close(L, observer); /* the interrupt on the stack: raised below */
    /* a second signal during the loop also armed a hook to stop Lua code;
     * the run has stopped cleanly, so the script may go on to report it.
     * The hook found before the run (an outer callback's instruction
     * budget) is put back, and left alone when no signal replaced it:
     * clearing it let that callback run on unbounded. */
    if (st.reason == AS_STOP_INTERRUPTED && lua_gethook(L) != hook.fn) as_lua_hook_put(L, hook);
    ls->running = 0;
    ls->L = NULL;
    if (!observer_stopped && st.reason != AS_STOP_ERROR && !ls->closed)
        observer_stopped = as_lua_run_ended(L, as_stop_name(st.reason));
    if (observer_stopped) { /* the stop wins over the run's own end: the callback's error is dropped */
        luaL_unref(L, LUA_REGISTRYINDEX, ls->err_ref);
        ls->err_ref = LUA_NOREF;
        if (ls->closed) release_closed(L, ls, 1);
        return lua_error(L);
    }
    if (ls->closed) { /* closed by a callback: the run is over, its arrays can go (level 1: our caller's) */
        char msg[sizeof ls->s->err];
        snprintf(msg, sizeof msg, "%s", st.reason == AS_STOP_ERROR ? ls->s->err : "");
        release_closed(L, ls, 1);
        if (st.reason != AS_STOP_ERROR) return luaL_error(L, "the shell was closed by a callback during the run");
        if (ls->err_ref == LUA_NOREF) return luaL_error(L, "%s", msg);
    }
    if (st.reason == AS_STOP_ERROR) {
        if (ls->err_ref != LUA_NOREF) {
            lua_rawgeti(L, LUA_REGISTRYINDEX, ls->err_ref);
            luaL_unref(L, LUA_REGISTRYINDEX, ls->err_ref);
            ls->err_ref = LUA_NOREF;
            return lua_error(L);
        }
        return luaL_error(L, "%s", ls->s->err);
    }
    return as_lua_push_run_result(L, ls->s, &st);
}

int as_lua_push_run_result(lua_State *L, as_shell *s, const as_run_stats *st)
{
    lua_pushstring(L, as_stop_name(st->reason));
    lua_createtable(L, 0, 9);
    luaL_setmetatable(L, STATS_MT);
    const struct { const char *k; double v; } nums[] = {
        {"t", s->t}, {"A", as_area(s)}, {"AR", as_aspect(s)}, {"wall_s", st->wall_s}};
    for (size_t i = 0; i < sizeof nums / sizeof *nums; i++) {
        lua_pushnumber(L, nums[i].v);
        lua_setfield(L, -2, nums[i].k);
    }
    lua_pushinteger(L, st->steps);
    lua_setfield(L, -2, "steps");
    lua_pushinteger(L, st->force_evals);
    lua_setfield(L, -2, "force_evals");
    lua_pushstring(L, as_stop_name(st->reason));
    lua_setfield(L, -2, "reason");
    if (st->reason == AS_STOP_DIVERGED) {
        lua_pushstring(L, s->err);
        lua_setfield(L, -2, "message");
    }
    if (st->reason == AS_STOP_USER) { /* which callback stopped it */
        lua_pushstring(L, st->stopped_by);
        lua_setfield(L, -2, "stopped_by");
    }
    return 2;
}

static int l_step(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    lua_Integer n = as_lua_opt_arg_integer(L, 2, "the step count", 1);
    if (n < 0) return as_lua_usagef(L, "step: the step count must be >= 0 (got %I)", n);
    as_run_def d = {INFINITY, (long)n, 0};
    if (n == 0) {
        lua_pushstring(L, "steps");
        return 1;
    }
    return do_run(L, ls, &d);
}

/* s:run{tmax=, steady=true, max_steps=, vtol=, settle=, check_every=} */
static int l_run(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    as_shell *s = ls->s;
    static const char *const known[] = {"tmax", "steady", "max_steps", "vtol", "settle", "check_every", "duration", NULL};
    as_lua_arg_type(L, 2, "the options", LUA_TTABLE);
    as_lua_check_options(L, 2, known, "run");
    as_run_def d;
    d.tmax = as_lua_opt_number(L, 2, "tmax", INFINITY);
    /* given, not NaN as "not given": duration = 0/0 ran to tmax unbounded */
    int has_duration = lua_getfield(L, 2, "duration") != LUA_TNIL;
    lua_pop(L, 1);
    double dur = as_lua_opt_number(L, 2, "duration", 0);
    if (has_duration) {
        if (!(dur >= 0) || !isfinite(dur)) return as_lua_usagef(L, "run: duration must be finite and >= 0");
        d.tmax = fmin(d.tmax, s->t + dur);
    }
    if (isnan(d.tmax)) return as_lua_usagef(L, "run: tmax must be a number, not NaN");
    double ms = as_lua_opt_number(L, 2, "max_steps", 0);
    if (!(ms >= 0) || ms != floor(ms) || ms > 0x1p62) return as_lua_usagef(L, "run: max_steps must be an integer in 0..2^62");
    d.max_steps = (long)ms;
    d.steady = as_lua_opt_bool(L, 2, "steady", 1);
    double vtol = as_lua_opt_number(L, 2, "vtol", s->steady.vtol);
    double settle = as_lua_opt_number(L, 2, "settle", s->steady.settle);
    double ce = as_lua_opt_number(L, 2, "check_every", s->steady.check_every);
    as_lua_check_positive(L, vtol, "run: vtol");
    if (!(settle >= 0) || !isfinite(settle)) return as_lua_usagef(L, "run: settle must be finite and >= 0");
    if (!(ce >= 1 && ce <= 1e9) || ce != floor(ce)) return as_lua_usagef(L, "run: check_every must be an integer in 1..10^9");
    if (d.tmax == INFINITY && !d.steady && d.max_steps == 0)
        return as_lua_usagef(L, "run: no stop criterion (give tmax, duration, max_steps or steady=true)");
    as_steady_def saved = s->steady;
    s->steady.vtol = vtol;
    s->steady.settle = settle;
    s->steady.check_every = (int)ce;
    int n = do_run(L, ls, &d);
    s->steady = saved;
    return n;
}

static int hook_point(lua_State *L, int i)
{
    static const char *const points[] = {"before_force", "after_step", NULL};
    return as_lua_check_choice(L, i, "point", points);
}

static int needs_flags(lua_State *L, int t)
{
    int flags = 0;
    if (lua_getfield(L, t, "needs") != LUA_TNIL) {
        if (!lua_istable(L, -1)) as_lua_bad_field(L, "needs", "table");
        for (lua_Integer i = 1, n = luaL_len(L, -1); i <= n; i++) {
            lua_geti(L, -1, i);
            const char *k = as_lua_field_string(L, "needs");
            if (!strcmp(k, "curvature")) flags |= AS_NEED_CURVATURE;
            else if (!strcmp(k, "geometry")) flags |= 0; /* accepted: observables are computed when read */
            else if (!strcmp(k, "forces")) flags |= AS_NEED_FORCES;
            else as_lua_usagef(L, "unknown need '%s' (curvature, geometry or forces)", k);
            lua_pop(L, 1);
        }
    }
    lua_pop(L, 1);
    return flags;
}

/* The id of a hook or watch just added; if the core refused it, its
 * trigger and callback are freed and the error raised. */
static int push_added(lua_State *L, lshell *ls, long long id, as_trigger *trig, lcallback *cb)
{
    if (id < 0) {
        as_trigger_free(trig);
        as_lua_free_callback(cb);
        return luaL_error(L, "%s", ls->s->err);
    }
    lua_pushinteger(L, id);
    return 1;
}

/* s:on(point, fn [, trigger]) -> id. The trigger table may also carry
 * name= and needs={...}. */
static int l_on(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    int point = hook_point(L, 2);
    as_lua_arg_type(L, 3, "the hook", LUA_TFUNCTION);
    as_trigger *trig = NULL;
    int needs = 0;
    const char *name = "hook";
    if (!lua_isnoneornil(L, 4)) {
        as_lua_arg_type(L, 4, "the trigger", LUA_TTABLE);
        static const char *const known[] = {"every", "phase", "period", "t0", "at", "after", "before",
                                            "when", "all", "any", "never", "name", "needs", NULL};
        as_lua_check_options(L, 4, known, "on");
        needs = needs_flags(L, 4);
        /* the name stays on the stack until it is copied: an __index may have made it */
        if (lua_getfield(L, 4, "name") != LUA_TNIL) name = as_lua_field_string(L, "name");
        trig = as_lua_parse_trigger(L, ls, 4);
    }
    char what[48], origin[AS_HOOK_ORIGIN_MAX];
    as_lua_callback_what(what, sizeof what, point ? "after_step callback" : "before_force callback", name);
    as_lua_function_origin(L, 3, origin, sizeof origin); /* a resume's first key: each hook its own saved state */
    lcallback *cb = as_lua_new_callback(L, ls, 3, what);
    if (!cb) {
        as_trigger_free(trig);
        return luaL_error(L, "not enough memory");
    }
    cb->print = as_lua_upvalue_print(L, 3);
    as_lua_tell_closures(ls, cb->print, origin, sizeof origin);
    return push_added(L, ls,
                      as_add_hook_from(ls->s, point, trig, as_lua_hook_tramp, cb, as_lua_free_callback, needs, name, origin),
                      trig, cb);
}

/* s:watch{quantity="curvature", threshold=, fn=, initial=true, every=, name=} -> id */
static int l_watch(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    as_lua_arg_type(L, 2, "the watch", LUA_TTABLE);
    static const char *const known[] = {"quantity", "threshold", "fn", "initial", "every", "period", "name", NULL};
    as_lua_check_options(L, 2, known, "watch");
    int q = AS_Q_CURVATURE;
    if (lua_getfield(L, 2, "quantity") != LUA_TNIL) {
        q = as_quantity_from_name(as_lua_field_string(L, "quantity"));
        if (q < 0) {
            static const char *const quantities[] = {"curvature", "length", "strain", "tension", NULL};
            const char *near = as_lua_nearest_name(lua_tostring(L, -1), quantities);
            return as_lua_usagef(L, "watch: unknown quantity '%s' (%s%s%sit takes curvature, length, strain, tension)",
                                 lua_tostring(L, -1), near ? "did you mean '" : "", near ? near : "", near ? "'? " : "");
        }
    }
    lua_pop(L, 1);
    if (lua_getfield(L, 2, "threshold") == LUA_TNIL) return as_lua_usagef(L, "watch: threshold is required");
    lua_pop(L, 1);
    double thr = as_lua_opt_number(L, 2, "threshold", 0);
    if (!isfinite(thr)) return as_lua_usagef(L, "watch: threshold must be finite");
    if (lua_getfield(L, 2, "fn") != LUA_TFUNCTION)
        return as_lua_usagef(L, "watch: fn must be a function (got %s)", luaL_typename(L, -1));
    int fn = lua_gettop(L);
    int initial = as_lua_opt_bool(L, 2, "initial", 1);
    const char *name = "rule";
    /* the name stays on the stack until it is copied: an __index may have made it */
    if (lua_getfield(L, 2, "name") != LUA_TNIL) name = as_lua_field_string(L, "name");
    as_trigger *trig = NULL;
    int has_every = lua_getfield(L, 2, "every") != LUA_TNIL;
    int has_period = lua_getfield(L, 2, "period") != LUA_TNIL;
    lua_pop(L, 2);
    if (has_every || has_period) trig = as_lua_parse_trigger(L, ls, 2);
    char what[48];
    as_lua_callback_what(what, sizeof what, "watch", name);
    lcallback *cb = as_lua_new_callback(L, ls, fn, what);
    if (!cb) {
        as_trigger_free(trig);
        return luaL_error(L, "not enough memory");
    }
    return push_added(L, ls, as_add_watch(ls->s, q, thr, initial, trig, as_lua_watch_tramp, cb, as_lua_free_callback, name), trig, cb);
}

/* s:remove(id): ids are exact integers; one never issued, already removed
 * or aliased (id + 2^32) names no callback and is refused. */
static int l_remove(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    int exact;
    lua_Integer id = lua_tointegerx(L, 2, &exact);
    if (!exact) return as_lua_usagef(L, "remove: the callback id must be an integer (got %s)", luaL_typename(L, 2));
    if (as_remove(ls->s, (long long)id)) return as_lua_usagef(L, "remove: %s", ls->s->err);
    return 0;
}

static void push_stat(lua_State *L, const char *name, const char *type, long calls, double sec, long extra)
{
    lua_createtable(L, 0, 5);
    lua_pushstring(L, name);
    lua_setfield(L, -2, "name");
    lua_pushstring(L, type);
    lua_setfield(L, -2, "type");
    lua_pushinteger(L, calls);
    lua_setfield(L, -2, "calls");
    lua_pushnumber(L, sec);
    lua_setfield(L, -2, "seconds");
    if (extra >= 0) {
        lua_pushinteger(L, extra);
        lua_setfield(L, -2, "crossings");
    }
}

/* s:stats() -> {force_evals=, steps=, callbacks={{name=, type=, calls=, seconds=}, ...}} */
static int l_stats(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    lua_createtable(L, 0, 4);
    lua_pushinteger(L, s->force_evals);
    lua_setfield(L, -2, "force_evals");
    lua_pushinteger(L, s->step);
    lua_setfield(L, -2, "steps");
    lua_pushinteger(L, s->switches);
    lua_setfield(L, -2, "switches");
    int n = as_callback_count(s);
    lua_createtable(L, n, 0);
    /* hooks first, then watches, each in the order they were added */
    for (int pass = 0, k = 0; pass < 2; pass++)
        for (int i = 0; i < n; i++) {
            const as_callback *c = as_callback_at(s, i);
            if ((c->type == AS_CB_WATCH) != pass) continue;
            static const char *const types[] = {"before_force", "after_step", "watch"};
            push_stat(L, c->name, types[c->type], c->calls, c->seconds, pass ? c->crossings : -1);
            if (pass) { /* a watch: steps compared, and steps its bound proved had no crossing */
                lua_pushinteger(L, c->compared);
                lua_setfield(L, -2, "compared");
                lua_pushinteger(L, c->skipped);
                lua_setfield(L, -2, "skipped");
                lua_pushnumber(L, as_watch_bound_radius(c));
                lua_setfield(L, -2, "bound");
            }
            lua_pushinteger(L, c->id);
            lua_setfield(L, -2, "id");
            lua_rawseti(L, -2, ++k);
        }
    lua_setfield(L, -2, "callbacks");
    return 1;
}

static int l_clone(lua_State *L)
{
    as_shell *src = check_shell(L, 1)->s, *c;
    char err[256];
    if (as_clone_into(&c, src, err, sizeof err)) { /* discarded shells may hold the memory: collect them, then try again */
        lua_gc(L, LUA_GCCOLLECT);
        if (as_clone_into(&c, src, err, sizeof err)) return luaL_error(L, "%s", err);
    }
    /* a state a callback took off the subspace is cloned as it is, on the
     * whole network (as a checkpoint saves it) */
    if (as_sym_holds(src) && as_set_symmetry(c, AS_SYM_AXIAL)) { /* out of memory */
        char msg[256];
        snprintf(msg, sizeof msg, "%s", as_error(c));
        as_free(c);
        return luaL_error(L, "clone: %s", msg);
    }
    return as_lua_push_shell(L, c);
}

/* s:position(i) -> x, y, z */
static int l_position(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    lua_Integer i = as_lua_arg_integer(L, 2, "the vertex");
    /* the range said: ids are 1-based (position(0) is the usual slip) */
    if (i < 1 || i > s->nv) as_lua_usagef(L, "position: vertex %I out of range 1..%d (ids are 1-based)", i, s->nv);
    for (int k = 0; k < 3; k++) lua_pushnumber(L, s->x[3 * (i - 1) + k]);
    return 3;
}

/* s:reset_K() : every spring back to its resting constant K0 */
static int l_reset_K(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    for (int i = 0; i < s->ns; i++) as_set_K(s, i, s->K0[i]);
    return 0;
}

/* s:hash() -> hex string: FNV-1a over the bytes of positions, velocities,
 * K and t, for determinism checks (same script, same bits). */
static int l_hash(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    size_t n3 = 3 * (size_t)s->nv * sizeof(double);
    uint64_t h[4] = {as_checksum(s->x, n3), as_checksum(s->v, n3), as_checksum(s->K, (size_t)s->ns * sizeof(double)),
                     as_checksum(&s->t, sizeof s->t)};
    char out[17];
    snprintf(out, sizeof out, "%016llx", (unsigned long long)as_checksum(h, sizeof h));
    lua_pushstring(L, out);
    return 1;
}

static int l_set_budget(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    int whole;
    lua_Integer n = lua_tointegerx(L, 2, &whole);
    if (!whole || n < 0 || n > 0x7fffffff)
        return as_lua_usagef(L, "set_budget: the budget must be a whole number of instructions in 0..2^31-1 (got %s)",
                             as_lua_push_shown(L, 2));
    ls->budget = (long)n;
    return 0;
}

static const luaL_Reg methods[] = {
    {"area", l_area}, {"volume", l_volume}, {"aspect", l_aspect}, {"pole_distance", l_pole_distance},
    {"equatorial_radius", l_req}, {"max_speed", l_max_speed}, {"time_reached", l_time_reached}, {"max_force", l_max_force},
    {"shape_speed", l_shape_speed}, {"is_steady", l_is_steady}, {"stop_at", l_stop_at}, {"drift", l_drift}, {"net_force", l_net_force},
    {"kinetic_energy", l_ke}, {"asymmetry", l_asym}, {"stable_dt", l_stable_dt},
    {"spring_energy", l_energy}, {"fraction", l_fraction}, {"spectrum", l_spectrum}, {"step", l_step},
    {"run", l_run}, {"on", l_on}, {"watch", l_watch}, {"remove", l_remove}, {"stats", l_stats},
    {"clone", l_clone}, {"position", l_position}, {"reset_K", l_reset_K},
    {"set_budget", l_set_budget}, {"hash", l_hash}, {NULL, NULL}};

/* s.name: a property's getter, a view, or a method (then the methods the
 * Lua side added), each found by one table lookup in the upvalues: 1 the
 * getters (a C function, or a view's number), 2 the methods. */
static int l_index(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    lua_settop(L, 2);
    lua_pushvalue(L, 2);
    int ty = lua_rawget(L, lua_upvalueindex(1));
    if (ty == LUA_TFUNCTION) {
        lua_CFunction get = lua_tocfunction(L, -1);
        if (!get) return luaL_error(L, "shell field '%s': its getter is not a C function", lua_tostring(L, 2));
        lua_pop(L, 1);
        return get(L); /* called directly: its errors point at the script's line */
    }
    if (ty == LUA_TNUMBER) {
        lua_Integer f = lua_tointeger(L, -1);
        lua_pop(L, 1);
        if (!as_lua_push_view(L, ls, f)) return luaL_error(L, "shell field '%s': no such view", lua_tostring(L, 2));
        return 1;
    }
    lua_pop(L, 1);
    lua_pushvalue(L, 2);
    if (lua_rawget(L, lua_upvalueindex(2)) != LUA_TNIL || lua_type(L, 2) != LUA_TSTRING) return 1;
    /* a name that is no field and no method: a slip (s.presure read as
     * nil, s:aera() "attempt to call a nil value"), named with the one
     * meant, a usage error at the script's line */
    const char *names[256];
    int n = 0;
    for (int u = 1; u <= 2; u++) {
        lua_pushnil(L);
        while (n < 255 && lua_next(L, lua_upvalueindex(u))) {
            lua_pop(L, 1);
            if (lua_type(L, -1) == LUA_TSTRING) names[n++] = lua_tostring(L, -1); /* the keys stay in their tables */
        }
        if (n >= 255) lua_pop(L, 1);
    }
    names[n] = NULL;
    const char *near = as_lua_nearest_name(lua_tostring(L, 2), names);
    return as_lua_usagef(L, "shell has no field or method '%s'%s%s%s", lua_tostring(L, 2), near ? " (did you mean '" : "",
                         near ? near : "", near ? "'?)" : "");
}

/* The message, after the position of the script's line that called the
 * running C function (a method's caller, or the assignment that called
 * __newindex; through a pcall between, as_lua_where). */
static void push_located(lua_State *L, const char *fmt, va_list ap)
{
    as_lua_where(L);
    lua_pushvfstring(L, fmt, ap);
    lua_concat(L, 2);
}

static int io_error_tostring(lua_State *L)
{
    lua_getfield(L, 1, "message");
    return 1;
}

/* An output or input that failed (a full disk, a FIFO): an error object
 * {message=, exit=1} with __tostring, located at the script's line, so
 * the program prints it as one line with no traceback. */
int as_lua_io_error(lua_State *L, const char *fmt, ...)
{
    va_list ap;
    lua_createtable(L, 0, 2);
    va_start(ap, fmt);
    push_located(L, fmt, ap);
    va_end(ap);
    lua_setfield(L, -2, "message");
    lua_pushinteger(L, 1);
    lua_setfield(L, -2, "exit");
    if (luaL_newmetatable(L, "activeshell.io_error")) {
        lua_pushcfunction(L, io_error_tostring);
        lua_setfield(L, -2, "__tostring");
    }
    lua_setmetatable(L, -2);
    return lua_error(L);
}

/* s.name = v: the property's setter (upvalue 1: the setters). */
static int l_newindex(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    const char *k = lua_tostring(L, 2);
    if (lua_type(L, 2) != LUA_TSTRING) return as_lua_usagef(L, "shell fields are named by strings");
    lua_pushvalue(L, 2);
    if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TFUNCTION) {
        lua_pushvalue(L, 2);
        int readable = lua_rawget(L, lua_upvalueindex(2)) != LUA_TNIL;
        /* a writable view given a value whole (s.K = 0.5, meant for every
         * spring): "read-only" alone read as if K could not be changed */
        static const char *const views[] = {"K", "l0", "K0", "x", "v", NULL};
        for (int i = 0; readable && views[i]; i++)
            if (!strcmp(k, views[i]))
                return as_lua_usagef(L,
                    "shell has no writable field '%s' (it is a view of the %s: write its elements, s.%s[i] = value)", k,
                    i < 3 ? "springs" : "vertices", k);
        if (readable) return as_lua_usagef(L, "shell has no writable field '%s' (it is read-only)", k);
        /* a slip of the keyboard names the field meant, as an option's does
         * (the names are the setters' keys, kept alive by their table) */
        const char *known[65];
        int n = 0;
        lua_pushnil(L);
        while (n < 64 && lua_next(L, lua_upvalueindex(1))) {
            lua_pop(L, 1);
            if (lua_type(L, -1) == LUA_TSTRING) known[n++] = lua_tostring(L, -1);
        }
        if (n == 64) lua_pop(L, 1);
        known[n] = NULL;
        const char *near = as_lua_nearest_name(k, known);
        if (near) return as_lua_usagef(L, "shell has no writable field '%s' (did you mean '%s'?)", k, near);
        return as_lua_usagef(L, "shell has no writable field '%s'", k);
    }
    lua_CFunction set = lua_tocfunction(L, -1);
    if (!set) return as_lua_usagef(L, "shell field '%s': its setter is not a C function", k);
    lua_settop(L, 3);
    if (ls->s->in_step) return as_lua_usagef(L, "cannot change '%s' during a step", k);
    return set(L);
}

/* Adds property rows to the getters and setters tables of the metatable. */
void as_lua_add_props(lua_State *L, const as_lua_prop *p)
{
    luaL_getmetatable(L, SHELL_MT);
    lua_getfield(L, -1, "get");
    lua_getfield(L, -2, "set");
    for (; p->name; p++) {
        lua_pushcfunction(L, p->get);
        lua_setfield(L, -3, p->name);
        if (p->set) {
            lua_pushcfunction(L, p->set);
            lua_setfield(L, -2, p->name);
        }
    }
    lua_pop(L, 3);
}

static int l_set_interrupt(lua_State *L)
{
    as_interrupted = lua_toboolean(L, 1);
    return 0;
}

/* Pushes the methods table of shells; returns its stack index. */
static int methods_index(lua_State *L)
{
    luaL_getmetatable(L, SHELL_MT);
    lua_getfield(L, -1, "methods");
    lua_remove(L, -2);
    return lua_gettop(L);
}

as_shell *as_lua_check_shell(lua_State *L, int i)
{
    return check_shell(L, i)->s;
}

/* A shell's arrays live outside Lua's heap, where its collector cannot see
 * them: a step of collection in proportion to their size keeps discarded
 * clones from piling up between collections. */
void as_lua_memory_pressure(lua_State *L, const as_shell *s)
{
    lua_gc(L, LUA_GCSTEP, (int)(s->bytes / 1024 > 1 << 20 ? 1 << 20 : s->bytes / 1024));
}

/* An empty shell object (no arrays yet), made in a protected call by
 * as_lua_push_shell. */
static int new_shell_object(lua_State *L)
{
    lshell *ls = lua_newuserdatauv(L, sizeof *ls, 1);
    memset(ls, 0, sizeof *ls);
    ls->err_ref = LUA_NOREF;
    luaL_setmetatable(L, SHELL_MT);
    lua_newtable(L);
    lua_setiuservalue(L, -2, 1);
    return 1;
}

/* Gives Lua a shell made in C (a clone, a load). Its object is made
 * first, protected: when there is no memory for it, s is freed and the
 * error raised (s, owned by nobody yet, leaked: LeakSanitizer under a
 * memory cap). */
int as_lua_push_shell(lua_State *L, as_shell *s)
{
    if (as_lua_closing) {
        as_free(s);
        return refuse_at_close(L, "a clone or a load");
    }
    lua_pushcfunction(L, new_shell_object);
    if (lua_pcall(L, 0, 1, 0) != LUA_OK) {
        as_free(s);
        return lua_error(L);
    }
    lshell *ls = lua_touserdata(L, -1);
    ls->s = s;
    s->index_base = 1; /* its messages count as Lua does */
    as_lua_memory_pressure(L, s);
    return 1;
}

/* shell.now() : monotonic wall clock in seconds */
static int l_now(lua_State *L)
{
    lua_pushnumber(L, as_now());
    return 1;
}

/* core.max_threads() -> the processors OpenMP sees; 0 in a build without it */
static int l_max_threads(lua_State *L)
{
    lua_pushinteger(L, as_max_threads());
    return 1;
}

/* core.is_closed_shell(v) -> true when v is a shell that was closed (its
 * calls refused: "shell has been freed"), false for anything else: the
 * library's check of a shell argument names it (util.check) */
static int l_is_closed_shell(lua_State *L)
{
    lshell *ls = luaL_testudata(L, 1, SHELL_MT);
    lua_pushboolean(L, ls && (!ls->s || ls->closed));
    return 1;
}

static const luaL_Reg module_fns[] = {{"globe", l_globe}, {"is_closed_shell", l_is_closed_shell}, {"max_threads", l_max_threads}, {"interrupt", l_set_interrupt}, {"now", l_now}, {"on_run", as_lua_set_on_run}, {"after_run", as_lua_set_after_run}, {NULL, NULL}};

/* A run's statistics print as where the shell stands (REPL echo). */
static int l_stats_tostring(lua_State *L)
{
    as_lua_arg_type(L, 1, "the run's statistics", LUA_TTABLE);
    lua_getfield(L, 1, "t");
    lua_getfield(L, 1, "steps");
    lua_getfield(L, 1, "A");
    lua_getfield(L, 1, "AR");
    lua_getfield(L, 1, "wall_s");
    lua_pushfstring(L, "t=%f after %d steps, A=%f, D/2R=%f (%f s)", lua_tonumber(L, -5),
                    (int)lua_tointeger(L, -4), lua_tonumber(L, -3), lua_tonumber(L, -2), lua_tonumber(L, -1));
    return 1;
}

/* Creates the metatables of shells, views and run statistics, and the
 * module's own functions into the table at index mod; the shell's
 * methods table is left on the stack for the other files to fill. The
 * shell's __index and __newindex look up their tables in upvalues. */
int as_lua_register_shell(lua_State *L, int mod)
{
    static const luaL_Reg stats_meta[] = {{"__tostring", l_stats_tostring}, {NULL, NULL}};
    static const luaL_Reg shell_meta[] = {{"__gc", l_gc}, {"__close", l_close}, {"__tostring", l_tostring}, {NULL, NULL}};
    luaL_newmetatable(L, STATS_MT);
    luaL_setfuncs(L, stats_meta, 0);
    lua_pop(L, 1);
    lua_createtable(L, 0, 2); /* pcall and xpcall, for free_is_safe */
    lua_rawgeti(L, LUA_REGISTRYINDEX, LUA_RIDX_GLOBALS);
    for (int i = 0; i < 2; i++)
        if (lua_getfield(L, -1, i ? "xpcall" : "pcall") == LUA_TFUNCTION && lua_iscfunction(L, -1)) {
            lua_pushboolean(L, 1);
            lua_rawset(L, -4);
        } else {
            lua_pop(L, 1);
        }
    lua_pop(L, 1);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &pcalls_key);
    luaL_newmetatable(L, SHELL_MT);
    int mt = lua_gettop(L);
    luaL_setfuncs(L, shell_meta, 0);
    /* getmetatable(s) gives this name, not the table: a script cannot call
     * __gc on a live shell or replace its getters (extend shells through
     * shell.methods) */
    lua_pushliteral(L, SHELL_MT);
    lua_setfield(L, mt, "__metatable");
    lua_newtable(L); /* getters: views by number, properties by function */
    as_lua_register_views(L, -1);
    lua_pushvalue(L, -1);
    lua_setfield(L, mt, "get");
    luaL_newlib(L, methods);
    lua_pushvalue(L, -1);
    lua_setfield(L, mt, "methods");
    lua_pushcclosure(L, l_index, 2);
    lua_setfield(L, mt, "__index");
    lua_newtable(L); /* setters */
    lua_pushvalue(L, -1);
    lua_setfield(L, mt, "set");
    lua_getfield(L, mt, "get");
    lua_pushcclosure(L, l_newindex, 2);
    lua_setfield(L, mt, "__newindex");
    lua_pop(L, 1); /* the metatable */
    luaL_setfuncs(L, module_fns, 0);
    return methods_index(L);
}
