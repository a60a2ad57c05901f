/* The Lua binding: the only file of the core that includes lua.h. It turns
 * the C API into the module "activeshell.core", Lua callbacks into C hooks
 * and C error codes into Lua errors. Indices are 1-based here. */
#include "activeshell.h"
#include "internal.h"
#include "lua_shell.h"

#include <lauxlib.h>
#include <lua.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SHELL_MT "activeshell.shell"
#define VIEW_MT "activeshell.view"
#define STATS_MT "activeshell.runstats"

/* The userdata of a shell. L and self are set while a run is in progress so
 * that hooks can call back into the running thread with the shell. */
typedef struct lshell {
    as_shell *s;
    lua_State *L;    /* thread running s:run, NULL when idle */
    int self;        /* stack index of the shell userdata in L */
    int running;
    int err_ref;     /* message of the callback that failed */
    long budget;     /* instruction budget per callback (0: none) */
} lshell;

/* A Lua function registered as a hook, watch or trigger predicate. */
typedef struct lcallback {
    lshell *owner;
    lua_State *main;
    int ref;
    char what[48];
} lcallback;

volatile sig_atomic_t as_lua_in_run = 0;

static lshell *check_shell(lua_State *L, int i)
{
    lshell *ls = luaL_checkudata(L, i, SHELL_MT);
    if (!ls->s) luaL_error(L, "shell has been freed");
    return ls;
}

static void free_callback(void *ud)
{
    lcallback *cb = ud;
    if (!cb) return;
    luaL_unref(cb->main, LUA_REGISTRYINDEX, cb->ref);
    free(cb);
}

static lcallback *new_callback(lua_State *L, lshell *ls, int fn_index, const char *what)
{
    lcallback *cb = malloc(sizeof *cb);
    if (!cb) luaL_error(L, "out of memory");
    cb->owner = ls;
    lua_pushthread(L);
    lua_rawgeti(L, LUA_REGISTRYINDEX, LUA_RIDX_MAINTHREAD);
    cb->main = lua_tothread(L, -1);
    lua_pop(L, 2);
    lua_pushvalue(L, fn_index);
    cb->ref = luaL_ref(L, LUA_REGISTRYINDEX);
    snprintf(cb->what, sizeof cb->what, "%s", what);
    return cb;
}

static int traceback(lua_State *L)
{
    const char *msg = lua_tostring(L, 1);
    if (!msg) {
        if (luaL_callmeta(L, 1, "__tostring") && lua_type(L, -1) == LUA_TSTRING) return 1;
        msg = lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
    }
    luaL_traceback(L, L, msg, 1);
    return 1;
}

static void budget_hook(lua_State *L, lua_Debug *ar)
{
    (void)ar;
    luaL_error(L, "instruction budget of this callback exceeded");
}

/* Calls the function on top of the stack with nargs arguments below it
 * through the one protected wrapper; on error keeps the message and
 * returns -1, else leaves nres results. */
static int protected_call(lshell *ls, lcallback *cb, int nargs, int nres)
{
    lua_State *L = ls->L;
    int base = lua_gettop(L) - nargs;
    lua_pushcfunction(L, traceback);
    lua_insert(L, base);
    if (ls->budget > 0) lua_sethook(L, budget_hook, LUA_MASKCOUNT, (int)ls->budget);
    int rc = lua_pcall(L, nargs, nres, base);
    if (ls->budget > 0) lua_sethook(L, NULL, 0, 0);
    lua_remove(L, base);
    if (rc != LUA_OK) {
        const char *m = lua_tostring(L, -1);
        lua_pushfstring(L, "in %s: %s", cb->what, m ? m : "(error object)");
        luaL_unref(L, LUA_REGISTRYINDEX, ls->err_ref);
        ls->err_ref = luaL_ref(L, LUA_REGISTRYINDEX);
        lua_pop(L, 1);
        snprintf(ls->s->err, sizeof ls->s->err, "error in %s", cb->what);
        return -1;
    }
    return 0;
}

/* Hook trampoline: fn(s) -> nil | true (stop) | false */
static int hook_tramp(as_shell *s, void *ud)
{
    lcallback *cb = ud;
    lshell *ls = cb->owner;
    lua_State *L = ls->L;
    lua_rawgeti(L, LUA_REGISTRYINDEX, cb->ref);
    lua_pushvalue(L, ls->self);
    if (protected_call(ls, cb, 1, 1)) return AS_HOOK_ERROR;
    int stop = lua_toboolean(L, -1);
    lua_pop(L, 1);
    return stop ? AS_HOOK_STOP : AS_HOOK_CONTINUE;
}

static int pred_tramp(as_shell *s, void *ud)
{
    lcallback *cb = ud;
    lshell *ls = cb->owner;
    lua_State *L = ls->L;
    lua_rawgeti(L, LUA_REGISTRYINDEX, cb->ref);
    lua_pushvalue(L, ls->self);
    if (protected_call(ls, cb, 1, 1)) return -1;
    int r = lua_toboolean(L, -1);
    lua_pop(L, 1);
    return r;
}

/* Watch trampoline: fn(s, ids, dirs, initial), ids 1-based, dirs +1 or -1. */
static int watch_tramp(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    lcallback *cb = ud;
    lshell *ls = cb->owner;
    lua_State *L = ls->L;
    if (!lua_checkstack(L, 8)) return AS_HOOK_ERROR;
    lua_rawgeti(L, LUA_REGISTRYINDEX, cb->ref);
    lua_pushvalue(L, ls->self);
    lua_createtable(L, n, 0);
    lua_createtable(L, n, 0);
    for (int i = 0; i < n; i++) {
        lua_pushinteger(L, c[i].spring + 1);
        lua_rawseti(L, -3, i + 1);
        lua_pushinteger(L, c[i].dir);
        lua_rawseti(L, -2, i + 1);
    }
    lua_pushboolean(L, initial);
    if (protected_call(ls, cb, 4, 1)) return AS_HOOK_ERROR;
    int stop = lua_toboolean(L, -1);
    lua_pop(L, 1);
    return stop ? AS_HOOK_STOP : AS_HOOK_CONTINUE;
}

/* ---- argument helpers ---- */

double as_lua_opt_number(lua_State *L, int t, const char *k, double def)
{
    int ty = lua_getfield(L, t, k);
    double v = def;
    if (ty != LUA_TNIL) {
        int ok;
        v = lua_tonumberx(L, -1, &ok);
        if (!ok) luaL_error(L, "bad field '%s' (number expected, got %s)", k, luaL_typename(L, -1));
    }
    lua_pop(L, 1);
    return v;
}

static int opt_field_bool(lua_State *L, int t, const char *k, int def)
{
    int ty = lua_getfield(L, t, k);
    int v = def;
    if (ty != LUA_TNIL) {
        if (ty != LUA_TBOOLEAN) luaL_error(L, "bad field '%s' (boolean expected, got %s)", k, luaL_typename(L, -1));
        v = lua_toboolean(L, -1);
    }
    lua_pop(L, 1);
    return v;
}

void as_lua_check_options(lua_State *L, int t, const char *const *known, const char *fname)
{
    lua_pushnil(L);
    while (lua_next(L, t)) {
        lua_pop(L, 1);
        if (lua_type(L, -1) != LUA_TSTRING) luaL_error(L, "%s: option keys must be strings", fname);
        const char *k = lua_tostring(L, -1);
        int ok = 0;
        for (int i = 0; known[i]; i++) ok |= !strcmp(k, known[i]);
        if (!ok) luaL_error(L, "%s: unknown option '%s'", fname, k);
    }
}

static double check_positive(lua_State *L, double v, const char *what)
{
    if (!(v > 0) || !isfinite(v)) luaL_error(L, "%s must be a positive finite number (got %f)", what, v);
    return v;
}

/* ---- triggers from Lua tables: {every=N, phase=, period=, t0=, at=,
 * after=, before=, when=function, all={...}, any={...}, never={...}} ---- */

static as_trigger *combine(as_trigger *acc, as_trigger *t, int kind)
{
    if (!acc) return t;
    as_trigger *c = as_trigger_new(kind);
    if (!c) {
        as_trigger_free(acc);
        as_trigger_free(t);
        return NULL;
    }
    c->a = acc;
    c->b = t;
    return c;
}

/* Two passes: a dry one (dry = 1) raises any error before anything is
 * allocated, so that a bad trigger table leaks nothing; the second builds. */
static as_trigger *parse_pass(lua_State *L, lshell *ls, int t, int dry);

/* Parses a list of trigger tables at stack index t and combines them. */
static as_trigger *parse_list(lua_State *L, lshell *ls, int t, int kind, int dry)
{
    as_trigger *acc = NULL;
    luaL_checktype(L, t, LUA_TTABLE);
    for (lua_Integer i = 1, n = luaL_len(L, t); i <= n; i++) {
        lua_geti(L, t, i);
        as_trigger *x = parse_pass(L, ls, lua_gettop(L), dry);
        lua_pop(L, 1);
        if (!dry) acc = combine(acc, x, kind);
    }
    if (dry) return NULL;
    return acc ? acc : as_trigger_new(kind == AS_TRIG_AND ? AS_TRIG_ALWAYS : AS_TRIG_NOT);
}

static as_trigger *parse_pass(lua_State *L, lshell *ls, int t, int dry)
{
    as_trigger *acc = NULL, *x;
    if (lua_type(L, t) != LUA_TTABLE) luaL_error(L, "trigger must be a table (got %s)", luaL_typename(L, t));
    double v;
    if (!isnan(v = as_lua_opt_number(L, t, "every", NAN))) {
        /* bounded: a double beyond the range of long does not convert */
        if (v < 1 || v != floor(v) || v > 0x1p62) luaL_error(L, "trigger 'every' must be a positive integer (got %f)", v);
        double phase = as_lua_opt_number(L, t, "phase", 0);
        if (phase != floor(phase) || fabs(phase) > 0x1p62) luaL_error(L, "trigger 'phase' must be an integer (got %f)", phase);
        if (!dry) {
            x = as_trigger_new(AS_TRIG_EVERY);
            x->n = (long)v;
            x->phase = (long)phase;
            acc = combine(acc, x, AS_TRIG_AND);
        }
    }
    if (!isnan(v = as_lua_opt_number(L, t, "period", NAN))) {
        double period = check_positive(L, v, "trigger 'period'"), t0 = as_lua_opt_number(L, t, "t0", ls->s->t);
        if (!dry) {
            x = as_trigger_new(AS_TRIG_PERIOD);
            x->period = period;
            x->t0 = t0;
            acc = combine(acc, x, AS_TRIG_AND);
        }
    }
    static const char *const times[] = {"at", "after", "before"};
    static const int kinds[] = {AS_TRIG_AT, AS_TRIG_AFTER, AS_TRIG_BEFORE};
    for (int i = 0; i < 3; i++) {
        v = as_lua_opt_number(L, t, times[i], NAN);
        if (isnan(v) || dry) continue;
        x = as_trigger_new(kinds[i]);
        x->t0 = v;
        acc = combine(acc, x, AS_TRIG_AND);
    }
    if (lua_getfield(L, t, "when") != LUA_TNIL) {
        if (!lua_isfunction(L, -1)) luaL_error(L, "trigger 'when' must be a function (got %s)", luaL_typename(L, -1));
    }
    if (!dry && !lua_isnil(L, -1)) {
        x = as_trigger_new(AS_TRIG_PREDICATE);
        x->pred = pred_tramp;
        x->pred_ud = new_callback(L, ls, lua_gettop(L), "trigger predicate");
        acc = combine(acc, x, AS_TRIG_AND);
    }
    lua_pop(L, 1);
    static const char *const lists[] = {"all", "any", "never"};
    static const int lk[] = {AS_TRIG_AND, AS_TRIG_OR, AS_TRIG_OR};
    for (int i = 0; i < 3; i++) {
        if (lua_getfield(L, t, lists[i]) != LUA_TNIL) {
            x = parse_list(L, ls, lua_gettop(L), lk[i], dry);
            if (i == 2 && !dry) {
                as_trigger *n = as_trigger_new(AS_TRIG_NOT);
                n->a = x;
                x = n;
            }
            if (!dry) acc = combine(acc, x, AS_TRIG_AND);
        }
        lua_pop(L, 1);
    }
    return acc;
}

static as_trigger *parse_trigger(lua_State *L, lshell *ls, int t)
{
    parse_pass(L, ls, t, 1);
    return parse_pass(L, ls, t, 0);
}

/* Predicate callbacks inside a trigger hold registry refs; free them. */
static void free_trigger_callbacks(as_trigger *t)
{
    if (!t) return;
    if (t->kind == AS_TRIG_PREDICATE) {
        free_callback(t->pred_ud);
        t->pred_ud = NULL;
    }
    free_trigger_callbacks(t->a);
    free_trigger_callbacks(t->b);
}

/* ---- the shell object ---- */

/* s.threads = n (the value at index idx): a whole number 1..AS_MAX_THREADS. */
static void set_threads(lua_State *L, as_shell *s, int idx)
{
    int ok;
    lua_Integer n = lua_tointegerx(L, idx, &ok);
    if (!ok) luaL_error(L, "threads must be a whole number (got %s)", luaL_typename(L, idx));
    if (n < 1 || n > AS_MAX_THREADS) luaL_error(L, "threads must be 1..%d (got %d)", AS_MAX_THREADS, (int)n);
    if (as_set_threads(s, (int)n)) luaL_error(L, "%s", s->err);
}

/* The turn angle of the curvature by name: "exact" (the paper's equation,
 * the default) or "chord" (sqrt(2(1 - cos)), the approximation it cites). */
static int check_angle(lua_State *L, int idx)
{
    const char *a = lua_tostring(L, idx);
    if (lua_type(L, idx) == LUA_TSTRING && !strcmp(a, "exact")) return 1;
    if (lua_type(L, idx) == LUA_TSTRING && !strcmp(a, "chord")) return 0;
    return luaL_error(L, "angle must be \"exact\" or \"chord\" (got %s)", a ? a : luaL_typename(L, idx));
}

static int l_globe(lua_State *L)
{
    as_globe_def d = as_default_globe();
    static const char *const known[] = {"R", "ntheta", "nphi", "dt", "zeta", "m", "integrator", "threads", "angle", "fix_drift", NULL};
    if (!lua_isnoneornil(L, 1)) {
        luaL_checktype(L, 1, LUA_TTABLE);
        as_lua_check_options(L, 1, known, "globe");
        d.R = as_lua_opt_number(L, 1, "R", d.R);
        double nt = as_lua_opt_number(L, 1, "ntheta", d.ntheta), np = as_lua_opt_number(L, 1, "nphi", d.nphi);
        if (nt != floor(nt) || np != floor(np) || !isfinite(nt) || !isfinite(np))
            return luaL_error(L, "globe: ntheta and nphi must be integers");
        if (nt < 3 || nt > 2000) return luaL_error(L, "globe: ntheta must be between 3 and 2000 (got %f)", nt);
        if (np < 4 || np > 4000 || fmod(np, 2) != 0)
            return luaL_error(L, "globe: nphi must be even and between 4 and 4000 (got %f)", np);
        d.ntheta = (int)nt;
        d.nphi = (int)np;
    }
    lshell *ls = lua_newuserdatauv(L, sizeof *ls, 1);
    memset(ls, 0, sizeof *ls);
    ls->err_ref = LUA_NOREF;
    char err[256];
    if (as_globe(&ls->s, &d, err, sizeof err)) return luaL_error(L, "%s", err);
    luaL_setmetatable(L, SHELL_MT);
    lua_newtable(L); /* cache of views */
    lua_setiuservalue(L, -2, 1);
    if (!lua_isnoneornil(L, 1)) {
        as_dynamics *dy = &ls->s->dyn;
        dy->dt = check_positive(L, as_lua_opt_number(L, 1, "dt", dy->dt), "dt");
        dy->m = check_positive(L, as_lua_opt_number(L, 1, "m", dy->m), "m");
        dy->zeta = as_lua_opt_number(L, 1, "zeta", dy->zeta);
        if (!(dy->zeta >= 0) || !isfinite(dy->zeta)) return luaL_error(L, "zeta must be finite and >= 0");
        if (lua_getfield(L, 1, "integrator") != LUA_TNIL) {
            int i = as_integrator_from_name(luaL_checkstring(L, -1));
            if (i < 0) return luaL_error(L, "globe: unknown integrator '%s'", lua_tostring(L, -1));
            dy->integrator = i;
        }
        lua_pop(L, 1);
        if (lua_getfield(L, 1, "threads") != LUA_TNIL) set_threads(L, ls->s, -1);
        lua_pop(L, 1);
        if (lua_getfield(L, 1, "angle") != LUA_TNIL) dy->exact_angle = check_angle(L, -1);
        lua_pop(L, 1);
        if (lua_getfield(L, 1, "fix_drift") != LUA_TNIL) {
            luaL_argexpected(L, lua_isboolean(L, -1), 1, "boolean fix_drift");
            dy->fix_drift = lua_toboolean(L, -1);
        }
        lua_pop(L, 1);
    }
    return 1;
}

static int l_gc(lua_State *L)
{
    lshell *ls = luaL_checkudata(L, 1, SHELL_MT);
    if (ls->s) {
        for (int i = 0; i < ls->s->nhooks; i++) free_trigger_callbacks(ls->s->hooks[i].trigger);
        for (int i = 0; i < ls->s->nwatches; i++) free_trigger_callbacks(ls->s->watches[i].trigger);
        as_free(ls->s);
        ls->s = NULL;
    }
    luaL_unref(L, LUA_REGISTRYINDEX, ls->err_ref);
    ls->err_ref = LUA_NOREF;
    return 0;
}

static int l_tostring(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    as_shell *s = ls->s;
    lua_pushfstring(L, "shell(%d vertices, %d springs, t=%f, p=%f)", s->nv, s->ns, s->t, s->pressure);
    return 1;
}

/* ---- views: per-spring and per-vertex arrays without copying ---- */

enum view_field {
    V_K, V_L0, V_K0, V_CURV, V_LEN, V_STRAIN, V_TENSION, V_KIND, V_CIRCLE, V_INDEX,
    V_SA, V_SB, V_POS, V_VEL, V_FORCE, V_COUNT
};
static const char *const view_names[V_COUNT] = {
    "K", "l0", "K0", "curvature", "length", "strain", "tension", "kind", "circle", "index",
    "a", "b", "x", "v", "force"};

typedef struct lview {
    lshell *ls;
    int field;
} lview;

static int view_len(const lview *w)
{
    return w->field >= V_POS ? w->ls->s->nv : w->ls->s->ns;
}

static lview *check_view(lua_State *L, int i)
{
    lview *w = luaL_checkudata(L, i, VIEW_MT);
    if (!w->ls->s) luaL_error(L, "view of a freed shell");
    return w;
}

static int view_index_arg(lua_State *L, lview *w)
{
    int ok;
    lua_Integer i = lua_tointegerx(L, 2, &ok);
    if (!ok) luaL_error(L, "%s index must be an integer (got %s)", view_names[w->field], luaL_typename(L, 2));
    return (int)i;
}

static void push_vec3(lua_State *L, const double *p)
{
    lua_createtable(L, 3, 0);
    for (int k = 0; k < 3; k++) {
        lua_pushnumber(L, p[k]);
        lua_rawseti(L, -2, k + 1);
    }
}

static int l_view_index(lua_State *L)
{
    lview *w = check_view(L, 1);
    as_shell *s = w->ls->s;
    int i = view_index_arg(L, w), n = view_len(w);
    if (i < 1 || i > n) {
        lua_pushnil(L); /* ipairs stops here; out-of-range reads are nil */
        return 1;
    }
    i--;
    switch (w->field) {
    case V_K: lua_pushnumber(L, s->K[i]); break;
    case V_L0: lua_pushnumber(L, s->l0[i]); break;
    case V_K0: lua_pushnumber(L, s->K0[i]); break;
    case V_CURV: lua_pushnumber(L, as_quantity(s, AS_Q_CURVATURE)[i]); break;
    case V_LEN: lua_pushnumber(L, as_quantity(s, AS_Q_LENGTH)[i]); break;
    case V_STRAIN: lua_pushnumber(L, as_quantity(s, AS_Q_STRAIN)[i]); break;
    case V_TENSION: lua_pushnumber(L, as_quantity(s, AS_Q_TENSION)[i]); break;
    case V_KIND: lua_pushstring(L, s->kind[i] == AS_LAT ? "lat" : "long"); break;
    case V_CIRCLE: lua_pushinteger(L, s->circle[i] + 1); break;
    case V_INDEX: lua_pushinteger(L, s->index[i] + 1); break;
    case V_SA: lua_pushinteger(L, s->sa[i] + 1); break;
    case V_SB: lua_pushinteger(L, s->sb[i] + 1); break;
    case V_POS: push_vec3(L, s->x + 3 * i); break;
    case V_VEL: push_vec3(L, s->v + 3 * i); break;
    case V_FORCE: as_forces(s); push_vec3(L, s->f + 3 * i); break;
    }
    return 1;
}

static void read_vec3(lua_State *L, int idx, double *out)
{
    luaL_checktype(L, idx, LUA_TTABLE);
    for (int k = 0; k < 3; k++) {
        lua_geti(L, idx, k + 1);
        int ok;
        out[k] = lua_tonumberx(L, -1, &ok);
        if (!ok || !isfinite(out[k])) luaL_error(L, "vector component %d must be a finite number", k + 1);
        lua_pop(L, 1);
    }
}

static int l_view_newindex(lua_State *L)
{
    lview *w = check_view(L, 1);
    as_shell *s = w->ls->s;
    int i = view_index_arg(L, w), n = view_len(w);
    if (i < 1 || i > n) return luaL_error(L, "%s index %d out of range 1..%d", view_names[w->field], i, n);
    i--;
    switch (w->field) {
    case V_K:
        if (as_set_K(s, i, luaL_checknumber(L, 3))) return luaL_error(L, "K[%d]: %s", i + 1, s->err);
        break;
    case V_L0:
        if (as_set_l0(s, i, luaL_checknumber(L, 3))) return luaL_error(L, "l0[%d]: %s", i + 1, s->err);
        break;
    case V_K0: {
        double k = luaL_checknumber(L, 3);
        if (!(k >= 0) || !isfinite(k)) return luaL_error(L, "K0[%d] must be finite and >= 0", i + 1);
        s->K0[i] = k;
        break;
    }
    case V_POS:
    case V_VEL: {
        double p[3];
        read_vec3(L, 3, p);
        memcpy((w->field == V_POS ? s->x : s->v) + 3 * i, p, sizeof p);
        if (w->field == V_POS) as_touch_positions(s);
        break;
    }
    default:
        return luaL_error(L, "%s is read-only", view_names[w->field]);
    }
    return 0;
}

static int l_view_len(lua_State *L)
{
    lua_pushinteger(L, view_len(check_view(L, 1)));
    return 1;
}

static int l_view_tostring(lua_State *L)
{
    lview *w = check_view(L, 1);
    lua_pushfstring(L, "view(%s, %d)", view_names[w->field], view_len(w));
    return 1;
}

/* Pushes the (cached) view of field f of the shell at index 1. */
static void push_view(lua_State *L, lshell *ls, int f)
{
    lua_getiuservalue(L, 1, 1);
    if (lua_rawgeti(L, -1, f + 1) == LUA_TNIL) {
        lua_pop(L, 1);
        lview *w = lua_newuserdatauv(L, sizeof *w, 1);
        w->ls = ls;
        w->field = f;
        luaL_setmetatable(L, VIEW_MT);
        lua_pushvalue(L, 1);
        lua_setiuservalue(L, -2, 1); /* the view keeps its shell alive */
        lua_pushvalue(L, -1);
        lua_rawseti(L, -3, f + 1);
    }
    lua_remove(L, -2);
}

/* ---- methods ---- */

static int l_area(lua_State *L) { lua_pushnumber(L, as_area(check_shell(L, 1)->s)); return 1; }
static int l_volume(lua_State *L) { lua_pushnumber(L, as_volume(check_shell(L, 1)->s)); return 1; }
static int l_aspect(lua_State *L) { lua_pushnumber(L, as_aspect(check_shell(L, 1)->s)); return 1; }
static int l_pole_distance(lua_State *L) { lua_pushnumber(L, as_pole_distance(check_shell(L, 1)->s)); return 1; }
static int l_req(lua_State *L) { lua_pushnumber(L, as_equatorial_radius(check_shell(L, 1)->s)); return 1; }
static int l_max_speed(lua_State *L) { lua_pushnumber(L, as_max_speed(check_shell(L, 1)->s)); return 1; }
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
    return luaL_checkoption(L, i, NULL, kinds);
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
    lua_Integer at = luaL_optinteger(L, 3, 1);
    int nphi = s->globe.nphi, nth = s->globe.ntheta;
    if (at < 1 || at > nphi) return luaL_argerror(L, 3, lua_pushfstring(L, "must be in 1..%d", nphi));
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

/* Runs as_run with the Lua thread set up for callbacks; returns reason and
 * a stats table, or raises the error of a failing callback. */
static int do_run(lua_State *L, lshell *ls, const as_run_def *def)
{
    if (ls->running) return luaL_error(L, "shell is already running (a callback cannot run its own shell)");
    as_run_stats st;
    ls->L = L;
    ls->self = 1;
    ls->running = 1;
    as_lua_in_run = 1;
    as_run(ls->s, def, &st);
    as_lua_in_run = 0;
    /* a signal that stopped the loop also armed a hook to stop Lua code;
     * the run has stopped cleanly, so the script may go on to report it */
    if (st.reason == AS_STOP_INTERRUPTED) lua_sethook(L, NULL, 0, 0);
    ls->running = 0;
    ls->L = NULL;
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
    return 2;
}

static int l_step(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    lua_Integer n = luaL_optinteger(L, 2, 1);
    if (n < 0) return luaL_argerror(L, 2, "step count must be >= 0");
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
    luaL_checktype(L, 2, LUA_TTABLE);
    as_lua_check_options(L, 2, known, "run");
    as_run_def d;
    d.tmax = as_lua_opt_number(L, 2, "tmax", INFINITY);
    double dur = as_lua_opt_number(L, 2, "duration", NAN);
    if (!isnan(dur)) {
        if (!(dur >= 0) || !isfinite(dur)) return luaL_error(L, "run: duration must be finite and >= 0");
        d.tmax = fmin(d.tmax, s->t + dur);
    }
    if (isnan(d.tmax)) return luaL_error(L, "run: tmax must be a number, not NaN");
    double ms = as_lua_opt_number(L, 2, "max_steps", 0);
    if (ms < 0 || ms != floor(ms)) return luaL_error(L, "run: max_steps must be a non-negative integer");
    d.max_steps = (long)ms;
    d.steady = opt_field_bool(L, 2, "steady", 1);
    double vtol = as_lua_opt_number(L, 2, "vtol", s->steady.vtol);
    double settle = as_lua_opt_number(L, 2, "settle", s->steady.settle);
    double ce = as_lua_opt_number(L, 2, "check_every", s->steady.check_every);
    check_positive(L, vtol, "run: vtol");
    if (!(settle >= 0) || !isfinite(settle)) return luaL_error(L, "run: settle must be finite and >= 0");
    if (ce < 1 || ce != floor(ce)) return luaL_error(L, "run: check_every must be a positive integer");
    if (d.tmax == INFINITY && !d.steady && d.max_steps == 0)
        return luaL_error(L, "run: no stop criterion (give tmax, duration, max_steps or steady=true)");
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
    return luaL_checkoption(L, i, NULL, points);
}

static int needs_flags(lua_State *L, int t)
{
    int flags = 0;
    if (lua_getfield(L, t, "needs") != LUA_TNIL) {
        luaL_checktype(L, -1, LUA_TTABLE);
        for (lua_Integer i = 1, n = luaL_len(L, -1); i <= n; i++) {
            lua_geti(L, -1, i);
            const char *k = luaL_checkstring(L, -1);
            if (!strcmp(k, "curvature")) flags |= AS_NEED_CURVATURE;
            else if (!strcmp(k, "geometry")) flags |= AS_NEED_GEOMETRY;
            else if (!strcmp(k, "forces")) flags |= AS_NEED_FORCES;
            else luaL_error(L, "unknown need '%s' (curvature, geometry or forces)", k);
            lua_pop(L, 1);
        }
    }
    lua_pop(L, 1);
    return flags;
}

/* s:on(point, fn [, trigger]) -> id. The trigger table may also carry
 * name= and needs={...}. */
static int l_on(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    int point = hook_point(L, 2);
    luaL_checktype(L, 3, LUA_TFUNCTION);
    as_trigger *trig = NULL;
    int needs = 0;
    const char *name = "hook";
    if (!lua_isnoneornil(L, 4)) {
        luaL_checktype(L, 4, LUA_TTABLE);
        static const char *const known[] = {"every", "phase", "period", "t0", "at", "after", "before",
                                            "when", "all", "any", "never", "name", "needs", NULL};
        as_lua_check_options(L, 4, known, "on");
        needs = needs_flags(L, 4);
        if (lua_getfield(L, 4, "name") != LUA_TNIL) name = luaL_checkstring(L, -1);
        lua_pop(L, 1);
        trig = parse_trigger(L, ls, 4);
    }
    char what[48];
    snprintf(what, sizeof what, "%s callback '%s'", point ? "after_step" : "before_force", name);
    lcallback *cb = new_callback(L, ls, 3, what);
    int id = as_add_hook(ls->s, point, trig, hook_tramp, cb, free_callback, needs, name);
    if (id < 0) {
        free_trigger_callbacks(trig);
        as_trigger_free(trig);
        free_callback(cb);
        return luaL_error(L, "%s", ls->s->err);
    }
    lua_pushinteger(L, id);
    return 1;
}

/* s:watch{quantity="curvature", threshold=, fn=, initial=true, every=, name=} -> id */
static int l_watch(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    static const char *const known[] = {"quantity", "threshold", "fn", "initial", "every", "period", "name", NULL};
    as_lua_check_options(L, 2, known, "watch");
    int q = AS_Q_CURVATURE;
    if (lua_getfield(L, 2, "quantity") != LUA_TNIL) {
        q = as_quantity_from_name(luaL_checkstring(L, -1));
        if (q < 0) return luaL_error(L, "watch: unknown quantity '%s' (curvature, length, strain, tension)", lua_tostring(L, -1));
    }
    lua_pop(L, 1);
    if (lua_getfield(L, 2, "threshold") == LUA_TNIL) return luaL_error(L, "watch: threshold is required");
    lua_pop(L, 1);
    double thr = as_lua_opt_number(L, 2, "threshold", 0);
    if (!isfinite(thr)) return luaL_error(L, "watch: threshold must be finite");
    if (lua_getfield(L, 2, "fn") != LUA_TFUNCTION)
        return luaL_error(L, "watch: fn must be a function (got %s)", luaL_typename(L, -1));
    int initial = opt_field_bool(L, 2, "initial", 1);
    const char *name = "rule";
    if (lua_getfield(L, 2, "name") != LUA_TNIL) name = luaL_checkstring(L, -1);
    lua_pop(L, 1);
    as_trigger *trig = NULL;
    int has_every = lua_getfield(L, 2, "every") != LUA_TNIL;
    int has_period = lua_getfield(L, 2, "period") != LUA_TNIL;
    lua_pop(L, 2);
    if (has_every || has_period) trig = parse_trigger(L, ls, 2);
    char what[48];
    snprintf(what, sizeof what, "watch '%s'", name);
    lcallback *cb = new_callback(L, ls, lua_gettop(L), what);
    int id = as_add_watch(ls->s, q, thr, initial, trig, watch_tramp, cb, free_callback, name);
    if (id < 0) {
        as_trigger_free(trig);
        free_callback(cb);
        return luaL_error(L, "%s", ls->s->err);
    }
    lua_pushinteger(L, id);
    return 1;
}

static int l_remove(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    int id = (int)luaL_checkinteger(L, 2);
    as_shell *s = ls->s;
    for (int i = 0; i < s->nhooks; i++)
        if (s->hooks[i].id == id) free_trigger_callbacks(s->hooks[i].trigger);
    for (int i = 0; i < s->nwatches; i++)
        if (s->watches[i].id == id) free_trigger_callbacks(s->watches[i].trigger);
    if (as_remove(s, id)) return luaL_argerror(L, 2, s->err);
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
    lua_createtable(L, s->nhooks + s->nwatches, 0);
    int n = 0;
    for (int i = 0; i < s->nhooks; i++) {
        as_hook *h = &s->hooks[i];
        push_stat(L, h->name, h->point ? "after_step" : "before_force", h->calls, h->seconds, -1);
        lua_pushinteger(L, h->id);
        lua_setfield(L, -2, "id");
        lua_rawseti(L, -2, ++n);
    }
    for (int i = 0; i < s->nwatches; i++) {
        as_watch *w = &s->watches[i];
        push_stat(L, w->name, "watch", w->calls, w->seconds, w->crossings);
        lua_pushinteger(L, w->id);
        lua_setfield(L, -2, "id");
        lua_rawseti(L, -2, ++n);
    }
    lua_setfield(L, -2, "callbacks");
    return 1;
}

static int l_clone(lua_State *L)
{
    as_shell *c = as_clone(check_shell(L, 1)->s);
    if (!c) return luaL_error(L, "clone: out of memory");
    return as_lua_push_shell(L, c);
}

/* s:position(i) -> x, y, z */
static int l_position(lua_State *L)
{
    as_shell *s = check_shell(L, 1)->s;
    lua_Integer i = luaL_checkinteger(L, 2);
    luaL_argcheck(L, i >= 1 && i <= s->nv, 2, "vertex out of range");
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
    lua_Integer n = luaL_checkinteger(L, 2);
    luaL_argcheck(L, n >= 0 && n <= 0x7fffffff, 2, "budget must be in 0..2^31-1 instructions");
    ls->budget = (long)n;
    return 0;
}

static const luaL_Reg methods[] = {
    {"area", l_area}, {"volume", l_volume}, {"aspect", l_aspect}, {"pole_distance", l_pole_distance},
    {"equatorial_radius", l_req}, {"max_speed", l_max_speed}, {"max_force", l_max_force},
    {"shape_speed", l_shape_speed}, {"drift", l_drift}, {"net_force", l_net_force},
    {"kinetic_energy", l_ke}, {"asymmetry", l_asym}, {"stable_dt", l_stable_dt},
    {"spring_energy", l_energy}, {"fraction", l_fraction}, {"spectrum", l_spectrum}, {"step", l_step},
    {"run", l_run}, {"on", l_on}, {"watch", l_watch}, {"remove", l_remove}, {"stats", l_stats},
    {"clone", l_clone}, {"position", l_position}, {"reset_K", l_reset_K},
    {"set_budget", l_set_budget}, {"hash", l_hash}, {NULL, NULL}};

/* Scalar properties readable (and some writable) as s.name. */
static int l_index(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    as_shell *s = ls->s;
    const char *k = luaL_checkstring(L, 2);
    for (int f = 0; f < V_COUNT; f++)
        if (!strcmp(k, view_names[f])) {
            push_view(L, ls, f);
            return 1;
        }
    if (!strcmp(k, "t")) lua_pushnumber(L, s->t);
    else if (!strcmp(k, "pressure")) lua_pushnumber(L, s->pressure);
    else if (!strcmp(k, "dt")) lua_pushnumber(L, s->dyn.dt);
    else if (!strcmp(k, "zeta")) lua_pushnumber(L, s->dyn.zeta);
    else if (!strcmp(k, "m")) lua_pushnumber(L, s->dyn.m);
    else if (!strcmp(k, "steps")) lua_pushinteger(L, s->step);
    else if (!strcmp(k, "integrator")) lua_pushstring(L, as_integrator_name(s->dyn.integrator));
    else if (!strcmp(k, "fix_drift")) lua_pushboolean(L, s->dyn.fix_drift);
    else if (!strcmp(k, "angle")) lua_pushstring(L, s->dyn.exact_angle ? "exact" : "chord");
    else if (!strcmp(k, "exact_angle")) lua_pushboolean(L, s->dyn.exact_angle);
    else if (!strcmp(k, "pole")) lua_pushstring(L, as_pole_name(s->dyn.pole));
    else if (!strcmp(k, "threads")) lua_pushinteger(L, s->threads);
    else if (!strcmp(k, "nv")) lua_pushinteger(L, s->nv);
    else if (!strcmp(k, "ns")) lua_pushinteger(L, s->ns);
    else if (!strcmp(k, "nrings")) lua_pushinteger(L, s->nrings);
    else if (!strcmp(k, "nphi")) lua_pushinteger(L, s->globe.nphi);
    else if (!strcmp(k, "ntheta")) lua_pushinteger(L, s->globe.ntheta);
    else if (!strcmp(k, "R")) lua_pushnumber(L, s->globe.R);
    else if (!strcmp(k, "nquad")) lua_pushinteger(L, s->nquad);
    else if (!strcmp(k, "ntri")) lua_pushinteger(L, 4 * s->nquad + s->ntri);
    else if (!strcmp(k, "npolar")) lua_pushinteger(L, s->ntri);
    else if (!strcmp(k, "force_evals")) lua_pushinteger(L, s->force_evals);
    else if (!strcmp(k, "vtol")) lua_pushnumber(L, s->steady.vtol);
    else if (!strcmp(k, "settle")) lua_pushnumber(L, s->steady.settle);
    else if (!strcmp(k, "last_switch")) lua_pushnumber(L, s->last_switch_t);
    else if (!strcmp(k, "south")) lua_pushinteger(L, s->south + 1);
    else if (!strcmp(k, "north")) lua_pushinteger(L, s->north + 1);
    else {
        /* methods, then Lua-side extensions stored in the metatable */
        luaL_getmetatable(L, SHELL_MT);
        lua_getfield(L, -1, "methods");
        lua_getfield(L, -1, k);
    }
    return 1;
}

static int l_newindex(lua_State *L)
{
    lshell *ls = check_shell(L, 1);
    as_shell *s = ls->s;
    const char *k = luaL_checkstring(L, 2);
    if (ls->s->in_step) return luaL_error(L, "cannot change '%s' during a step", k);
    if (!strcmp(k, "integrator")) {
        int i = as_integrator_from_name(luaL_checkstring(L, 3));
        if (i < 0) return luaL_error(L, "unknown integrator '%s' (exp, verlet, euler, gjf, rk4, bs32, dopri5)", lua_tostring(L, 3));
        as_set_integrator(s, i);
        return 0;
    }
    if (!strcmp(k, "threads")) {
        set_threads(L, s, 3);
        return 0;
    }
    if (!strcmp(k, "fix_drift")) {
        luaL_checktype(L, 3, LUA_TBOOLEAN);
        s->dyn.fix_drift = lua_toboolean(L, 3);
        s->f_valid = 0; /* the cached forces were made under the other setting */
        return 0;
    }
    if (!strcmp(k, "exact_angle") || !strcmp(k, "angle")) { /* exact_angle: the boolean alias */
        int exact = k[0] == 'a' ? check_angle(L, 3) : (luaL_checktype(L, 3, LUA_TBOOLEAN), lua_toboolean(L, 3));
        s->dyn.exact_angle = exact;
        s->k_version++; /* invalidates cached curvature */
        return 0;
    }
    if (!strcmp(k, "pole")) { /* pole.c: how the meridians turn through a pole */
        int pole = lua_type(L, 3) == LUA_TSTRING ? as_pole_from_name(lua_tostring(L, 3)) : -1;
        if (pole < 0) return luaL_error(L, "pole must be \"circle\" or \"ring\" (got %s)", luaL_tolstring(L, 3, NULL));
        s->dyn.pole = pole;
        s->k_version++; /* invalidates cached curvature */
        return 0;
    }
    int ok;
    double v = lua_tonumberx(L, 3, &ok);
    int known = !strcmp(k, "pressure") || !strcmp(k, "dt") || !strcmp(k, "zeta") || !strcmp(k, "m") ||
                !strcmp(k, "t") || !strcmp(k, "vtol") || !strcmp(k, "settle");
    if (!known) return luaL_error(L, "shell has no writable field '%s'", k);
    if (!ok) return luaL_error(L, "%s must be a number (got %s)", k, luaL_typename(L, 3));
    if (!isfinite(v)) return luaL_error(L, "%s must be finite (got %f)", k, v);
    if (!strcmp(k, "pressure")) s->pressure = v;
    else if (!strcmp(k, "dt")) s->dyn.dt = check_positive(L, v, "dt");
    else if (!strcmp(k, "m")) s->dyn.m = check_positive(L, v, "m");
    else if (!strcmp(k, "zeta")) {
        if (v < 0) return luaL_error(L, "zeta must be >= 0 (got %f)", v);
        s->dyn.zeta = v;
    } else if (!strcmp(k, "t")) s->t = v;
    else if (!strcmp(k, "vtol")) s->steady.vtol = check_positive(L, v, "vtol");
    else if (!strcmp(k, "settle")) {
        if (v < 0) return luaL_error(L, "settle must be >= 0 (got %f)", v);
        s->steady.settle = v;
    }
    return 0;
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

int as_lua_push_shell(lua_State *L, as_shell *s)
{
    lshell *ls = lua_newuserdatauv(L, sizeof *ls, 1);
    memset(ls, 0, sizeof *ls);
    ls->err_ref = LUA_NOREF;
    ls->s = s;
    luaL_setmetatable(L, SHELL_MT);
    lua_newtable(L);
    lua_setiuservalue(L, -2, 1);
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

static const luaL_Reg module_fns[] = {{"globe", l_globe}, {"max_threads", l_max_threads}, {"interrupt", l_set_interrupt}, {"now", l_now}, {NULL, NULL}};

/* A run's statistics print as where the shell stands (REPL echo). */
static int l_stats_tostring(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    lua_getfield(L, 1, "t");
    lua_getfield(L, 1, "steps");
    lua_getfield(L, 1, "A");
    lua_getfield(L, 1, "AR");
    lua_getfield(L, 1, "wall_s");
    lua_pushfstring(L, "t=%f after %d steps, A=%f, D/2R=%f (%f s)", lua_tonumber(L, -5),
                    (int)lua_tointeger(L, -4), lua_tonumber(L, -3), lua_tonumber(L, -2), lua_tonumber(L, -1));
    return 1;
}

int luaopen_activeshell_core(lua_State *L)
{
    static const luaL_Reg stats_meta[] = {{"__tostring", l_stats_tostring}, {NULL, NULL}};
    static const luaL_Reg shell_meta[] = {{"__index", l_index}, {"__newindex", l_newindex}, {"__gc", l_gc},
                                          {"__close", l_gc}, {"__tostring", l_tostring}, {NULL, NULL}};
    static const luaL_Reg view_meta[] = {{"__index", l_view_index}, {"__newindex", l_view_newindex},
                                         {"__len", l_view_len}, {"__tostring", l_view_tostring}, {NULL, NULL}};
    luaL_newmetatable(L, STATS_MT);
    luaL_setfuncs(L, stats_meta, 0);
    lua_pop(L, 1);
    luaL_newmetatable(L, SHELL_MT);
    luaL_setfuncs(L, shell_meta, 0);
    luaL_newlib(L, methods);
    lua_setfield(L, -2, "methods");
    lua_pop(L, 1);
    luaL_newmetatable(L, VIEW_MT);
    luaL_setfuncs(L, view_meta, 0);
    lua_pop(L, 1);

    luaL_newlib(L, module_fns);
    int mod = lua_gettop(L);
    as_lua_register_extras(L, mod, methods_index(L));
    lua_pop(L, 1); /* methods */
    lua_pushstring(L, AS_VERSION);
    lua_setfield(L, -2, "version");
    luaL_getmetatable(L, SHELL_MT);
    lua_getfield(L, -1, "methods");
    lua_setfield(L, -3, "methods"); /* Lua side adds methods here */
    lua_pop(L, 1);
    return 1;
}
