/* Triggers from Lua tables: {every=N, phase=, period=, t0=, at=, after=,
 * before=, when=function, all={...}, any={...}, never={...}}, read once
 * into a plain copy and built in two passes so that a bad table leaks
 * nothing. */
#include "activeshell.h"
#include "internal.h"
#include "lua_binding.h"

#include <lauxlib.h>
#include <lua.h>
#include <math.h>

#define AS_TRIGGER_MAX_NESTING 16 /* levels of all/any/never tables, and tables in one list */

/* A trigger's fields: its values, then its lists of trigger tables. */
static const char *const trigger_values[] = {"every", "phase", "period", "t0", "at", "after", "before", "when"};
static const char *const trigger_lists[] = {"all", "any", "never"};
enum { N_TRIGGER_VALUES = sizeof trigger_values / sizeof *trigger_values,
       N_TRIGGER_LISTS = sizeof trigger_lists / sizeof *trigger_lists };

/* acc and t under a new node of kind; with no memory for it, both are
 * freed and *oom set (the caller raises once all is freed). */
static as_trigger *combine(as_trigger *acc, as_trigger *t, int kind, int *oom)
{
    if (!acc) return t;
    as_trigger *c = as_trigger_new(kind);
    if (!c) {
        as_trigger_free(acc);
        as_trigger_free(t);
        *oom = 1;
        return NULL;
    }
    c->a = acc;
    c->b = t;
    return c;
}

/* Two passes over snapshot_trigger's plain copy of the table, whose shape
 * (tables, nesting, list lengths) it has checked: a dry one (dry = 1)
 * raises any error in the values before anything is allocated, so that a
 * bad trigger table leaks nothing; the second builds and raises nothing:
 * a node or callback it has no memory for sets *oom, and
 * as_lua_parse_trigger frees the tree. */
static as_trigger *parse_pass(lua_State *L, lshell *ls, int t, int dry, int *oom);

/* A new node, or NULL and *oom set. */
static as_trigger *new_node(int kind, int *oom)
{
    as_trigger *x = as_trigger_new(kind);
    if (!x) *oom = 1;
    return x;
}

/* Parses a list of trigger tables at stack index t and combines them. */
static as_trigger *parse_list(lua_State *L, lshell *ls, int t, int kind, int dry, int *oom)
{
    as_trigger *acc = NULL;
    lua_Integer n = luaL_len(L, t);
    for (lua_Integer i = 1; i <= n; i++) {
        lua_geti(L, t, i);
        as_trigger *x = parse_pass(L, ls, lua_gettop(L), dry, oom);
        lua_pop(L, 1);
        if (!dry) acc = combine(acc, x, kind, oom);
    }
    if (dry) return NULL;
    if (acc) return acc;
    /* an empty list: all of none is always, any of none is never, NOT(ALWAYS) */
    if (kind == AS_TRIG_AND) return new_node(AS_TRIG_ALWAYS, oom);
    as_trigger *no = new_node(AS_TRIG_NOT, oom);
    if (no && !(no->a = new_node(AS_TRIG_ALWAYS, oom))) {
        as_trigger_free(no);
        no = NULL;
    }
    return no;
}

/* A trigger's number field: 1 with *v set when present (NaN and the
 * infinities are refused: they would mean "always" or "never"), 0 when
 * absent. */
static int trigger_number(lua_State *L, int t, const char *k, double *v)
{
    int present = lua_getfield(L, t, k) != LUA_TNIL;
    lua_pop(L, 1);
    if (!present) return 0;
    *v = as_lua_opt_number(L, t, k, 0);
    if (!isfinite(*v)) as_lua_usagef(L, "trigger '%s' must be a finite number (got %f)", k, *v);
    return 1;
}


static as_trigger *parse_pass(lua_State *L, lshell *ls, int t, int dry, int *oom)
{
    as_trigger *acc = NULL, *x;
    if (dry) luaL_checkstack(L, 8, "trigger");
    else if (!lua_checkstack(L, 8)) { /* the collector may have shrunk the stack since the dry pass */
        *oom = 1;
        return NULL;
    }
    double v;
    if (trigger_number(L, t, "every", &v)) {
        /* bounded: a double beyond the range of long does not convert */
        if (v < 1 || v != floor(v) || v > 0x1p62) as_lua_usagef(L, "trigger 'every' must be a positive integer (got %f)", v);
        double phase = 0;
        trigger_number(L, t, "phase", &phase);
        if (phase != floor(phase) || fabs(phase) > 0x1p62) as_lua_usagef(L, "trigger 'phase' must be an integer (got %f)", phase);
        if (!dry && (x = new_node(AS_TRIG_EVERY, oom))) {
            x->n = (long)v;
            x->phase = (long)phase;
            acc = combine(acc, x, AS_TRIG_AND, oom);
        }
    }
    if (trigger_number(L, t, "period", &v)) {
        double period = as_lua_check_positive(L, v, "trigger 'period'"), t0 = ls->s->t;
        trigger_number(L, t, "t0", &t0);
        if (!dry && (x = new_node(AS_TRIG_PERIOD, oom))) {
            x->period = period;
            x->t0 = t0;
            acc = combine(acc, x, AS_TRIG_AND, oom);
        }
    }
    static const char *const times[] = {"at", "after", "before"};
    static const int kinds[] = {AS_TRIG_AT, AS_TRIG_AFTER, AS_TRIG_BEFORE};
    for (int i = 0; i < 3; i++) {
        if (!trigger_number(L, t, times[i], &v) || dry || !(x = new_node(kinds[i], oom))) continue;
        x->t0 = v;
        acc = combine(acc, x, AS_TRIG_AND, oom);
    }
    if (lua_getfield(L, t, "when") != LUA_TNIL) {
        if (!lua_isfunction(L, -1)) as_lua_usagef(L, "trigger 'when' must be a function (got %s)", luaL_typename(L, -1));
    }
    if (!dry && !lua_isnil(L, -1) && (x = new_node(AS_TRIG_PREDICATE, oom))) {
        x->pred = as_lua_pred_tramp;
        x->pred_ud = as_lua_new_callback(L, ls, lua_gettop(L), "trigger predicate");
        x->pred_free = as_lua_free_callback;
        if (!x->pred_ud) *oom = 1; /* (the node is freed with the tree: as_lua_free_callback takes NULL) */
        acc = combine(acc, x, AS_TRIG_AND, oom);
    }
    lua_pop(L, 1);
    static const int lk[N_TRIGGER_LISTS] = {AS_TRIG_AND, AS_TRIG_OR, AS_TRIG_OR}; /* all, any, never */
    for (int i = 0; i < N_TRIGGER_LISTS; i++) {
        if (lua_getfield(L, t, trigger_lists[i]) != LUA_TNIL) {
            x = parse_list(L, ls, lua_gettop(L), lk[i], dry, oom);
            if (i == 2 && !dry) {
                as_trigger *n = new_node(AS_TRIG_NOT, oom);
                if (n) n->a = x;
                else as_trigger_free(x);
                x = n;
            }
            if (!dry) acc = combine(acc, x, AS_TRIG_AND, oom);
        }
        lua_pop(L, 1);
    }
    return acc;
}

/* Pushes a plain copy of the trigger table at t: its fields read once
 * (an __index may answer differently each time, or raise), its lists
 * copied in turn. Both passes then read the copy, which runs no Lua code,
 * so what the dry pass accepted the second builds. */
#define AS_TRIGGER_MAX_TABLES 16384 /* in one trigger: a table listed many times counts each time */

static void snapshot_trigger(lua_State *L, int t, int depth, int *tables)
{
    if (lua_type(L, t) != LUA_TTABLE) as_lua_usagef(L, "trigger must be a table (got %s)", luaL_typename(L, t));
    if (depth > AS_TRIGGER_MAX_NESTING)
        as_lua_usagef(L, "trigger tables nested deeper than %d (or a table that contains itself)", AS_TRIGGER_MAX_NESTING);
    if (++*tables > AS_TRIGGER_MAX_TABLES)
        as_lua_usagef(L, "a trigger of more than %d tables (a table listed several times counts each time)",
                   AS_TRIGGER_MAX_TABLES);
    luaL_checkstack(L, 8, "trigger");
    lua_createtable(L, 0, 4);
    int c = lua_gettop(L);
    for (int i = 0; i < N_TRIGGER_VALUES; i++) {
        lua_getfield(L, t, trigger_values[i]);
        lua_setfield(L, c, trigger_values[i]);
    }
    for (int i = 0; i < N_TRIGGER_LISTS; i++) {
        const char *list = trigger_lists[i];
        if (lua_getfield(L, t, list) == LUA_TNIL) {
            lua_pop(L, 1);
            continue;
        }
        int l = lua_gettop(L);
        if (!lua_istable(L, l))
            as_lua_usagef(L, "trigger '%s' must be a list of trigger tables (got %s)", list, luaL_typename(L, l));
        lua_Integer n = luaL_len(L, l);
        if (n > AS_TRIGGER_MAX_NESTING || n < 0)
            as_lua_usagef(L, "a trigger list holds at most %d tables (got a length of %I)", AS_TRIGGER_MAX_NESTING, n);
        /* one trigger table where a list is meant (any={every=2}) is a list
         * of none, which would fire never (any) or always (all, never) */
        lua_pushnil(L);
        while (lua_next(L, l)) {
            lua_pop(L, 1);
            int isint;
            lua_Integer k = lua_tointegerx(L, -1, &isint);
            if (lua_type(L, -1) == LUA_TSTRING)
                as_lua_usagef(L, "trigger '%s' must be a list of trigger tables, as %s={{every=2}} (got the key '%s')", list,
                           list, lua_tostring(L, -1));
            if (!isint || lua_type(L, -1) != LUA_TNUMBER || k < 1 || k > n)
                as_lua_usagef(L, "trigger '%s' must be a list of trigger tables, as %s={{every=2}} (got a key of type %s)",
                           list, list, luaL_typename(L, -1));
        }
        lua_createtable(L, (int)n, 0);
        for (lua_Integer k = 1; k <= n; k++) {
            lua_geti(L, l, k);
            snapshot_trigger(L, lua_gettop(L), depth + 1, tables);
            lua_rawseti(L, l + 1, k);
            lua_pop(L, 1);
        }
        lua_setfield(L, c, list);
        lua_pop(L, 1);
    }
}

/* The trigger of the table at t (left off the stack as it was found). */
as_trigger *as_lua_parse_trigger(lua_State *L, lshell *ls, int t)
{
    int tables = 0;
    snapshot_trigger(L, t, 0, &tables);
    int c = lua_gettop(L);
    /* the field names held on the stack: the build pass then looks them up
     * without making a string (an allocation that could raise) */
    luaL_checkstack(L, N_TRIGGER_VALUES + N_TRIGGER_LISTS, "trigger");
    for (int k = 0; k < N_TRIGGER_VALUES; k++) lua_pushstring(L, trigger_values[k]);
    for (int k = 0; k < N_TRIGGER_LISTS; k++) lua_pushstring(L, trigger_lists[k]);
    int oom = 0;
    parse_pass(L, ls, c, 1, &oom);
    as_trigger *trig = parse_pass(L, ls, c, 0, &oom);
    lua_settop(L, c - 1);
    if (oom) {
        as_trigger_free(trig);
        luaL_error(L, "not enough memory");
    }
    return trig;
}
