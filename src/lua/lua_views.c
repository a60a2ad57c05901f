/* Views: a shell's per-spring and per-vertex arrays read and written
 * from Lua without copying (s.K[i], s.x[i], ...), 1-based, range-checked
 * as 64-bit integers before any narrowing. */
#include "activeshell.h"
#include "internal.h"
#include "lua_binding.h"

#include <lauxlib.h>
#include <lua.h>
#include <math.h>
#include <string.h>

enum view_field {
    V_K, V_L0, V_K0, V_CURV, V_LEN, V_STRAIN, V_TENSION, V_KIND, V_CIRCLE, V_INDEX, V_THETA0,
    V_SA, V_SB, V_POS, V_VEL, V_FORCE, V_COUNT
};
static const char *const view_names[V_COUNT] = {
    "K", "l0", "K0", "curvature", "length", "strain", "tension", "kind", "circle", "index", "theta0",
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
    lview *w = as_lua_arg_udata(L, i, VIEW_MT, "the view");
    if (!w->ls->s || w->ls->closed) luaL_error(L, "view of a freed shell");
    return w;
}

/* The index as an exact integer; anything outside 1..n (2^32 + 1
 * included: no narrowing before the range check) comes back as 0. */
static int view_index_arg(lua_State *L, lview *w, int n)
{
    int ok;
    lua_Integer i = lua_tointegerx(L, 2, &ok);
    if (!ok) as_lua_usagef(L, "%s index must be an integer (got %s)", view_names[w->field], luaL_typename(L, 2));
    return i >= 1 && i <= n ? (int)i : 0;
}

static void push_vec3(lua_State *L, const double *p)
{
    lua_createtable(L, 3, 0);
    for (int k = 0; k < 3; k++) {
        lua_pushnumber(L, p[k]);
        lua_rawseti(L, -2, k + 1);
    }
}

/* The polar angle of spring i's middle on the ground-state sphere, from
 * the south pole as the paper counts (0 south, pi north), in radians: a
 * ring's angle pi (j+1)/ntheta, or a meridian's spring midway between its
 * ends' rings, pi (i+1/2)/ntheta. A function of the topology only, so a
 * rule that picks a band of latitudes by it picks the same springs at any
 * time of any run. Written as pi times m/(2 ntheta), a fraction of
 * integers: the spring at the equator is pi/2 to the bit, and a rule's
 * "theta0 > math.pi / 2" leaves it out on every machine. */
static double rest_polar_angle(const as_shell *s, int i)
{
    int m = s->kind[i] == AS_LAT ? 2 * (s->circle[i] + 1) : 2 * s->index[i] + 1;
    return M_PI * ((double)m / (2.0 * s->globe.ntheta));
}

static int l_view_index(lua_State *L)
{
    lview *w = check_view(L, 1);
    as_shell *s = w->ls->s;
    int n = view_len(w), i = view_index_arg(L, w, n);
    if (i == 0) {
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
    case V_THETA0: lua_pushnumber(L, rest_polar_angle(s, i)); break;
    case V_SA: lua_pushinteger(L, s->sa[i] + 1); break;
    case V_SB: lua_pushinteger(L, s->sb[i] + 1); break;
    case V_POS: push_vec3(L, s->x + 3 * i); break;
    case V_VEL: push_vec3(L, s->v + 3 * i); break;
    case V_FORCE: as_forces_for_reader(s); push_vec3(L, s->f + 3 * i); break;
    }
    return 1;
}

/* The vector {x, y, z} written to element i (0-based) of view w, named as
 * the script wrote it: "x[3]: a table {x, y, z} is expected (got number)",
 * not "bad argument #3 to 'newindex'". */
static void read_vec3(lua_State *L, const lview *w, int i, double *out)
{
    if (!lua_istable(L, 3))
        as_lua_usagef(L, "%s[%d]: a table {x, y, z} is expected (got %s)", view_names[w->field], i + 1, luaL_typename(L, 3));
    for (int k = 0; k < 3; k++) {
        lua_geti(L, 3, k + 1);
        int ok;
        out[k] = lua_tonumberx(L, -1, &ok);
        if (!ok)
            as_lua_usagef(L, "%s[%d]: component %d must be a finite number (got %s)", view_names[w->field], i + 1, k + 1,
                          luaL_typename(L, -1));
        if (!isfinite(out[k]))
            as_lua_usagef(L, "%s[%d]: component %d must be a finite number (got %f)", view_names[w->field], i + 1, k + 1,
                          (lua_Number)out[k]);
        lua_pop(L, 1);
    }
}

/* The number written to element i (0-based) of a view: "K[3]: a number is
 * expected (got string)", not "bad argument #3 to 'newindex'". */
static double view_number(lua_State *L, const lview *w, int i)
{
    int ok;
    double v = lua_tonumberx(L, 3, &ok);
    if (!ok) {
        as_lua_usagef(L, "%s[%d]: a number is expected (got %s)", view_names[w->field], i + 1, luaL_typename(L, 3));
    }
    return v;
}

static int l_view_newindex(lua_State *L)
{
    lview *w = check_view(L, 1);
    as_shell *s = w->ls->s;
    int n = view_len(w), i = view_index_arg(L, w, n);
    if (i == 0) return as_lua_usagef(L, "%s index %s out of range 1..%d", view_names[w->field], luaL_tolstring(L, 2, NULL), n);
    i--;
    switch (w->field) {
    case V_K:
        if (as_set_K(s, i, view_number(L, w, i))) return as_lua_usagef(L, "K[%d]: %s", i + 1, s->err);
        break;
    case V_L0:
        if (as_set_l0(s, i, view_number(L, w, i))) return as_lua_usagef(L, "l0[%d]: %s", i + 1, s->err);
        break;
    case V_K0: {
        double k = view_number(L, w, i);
        if (!(k >= 0) || !isfinite(k)) return as_lua_usagef(L, "K0[%d] must be finite and >= 0", i + 1);
        s->K0[i] = k;
        break;
    }
    case V_POS:
    case V_VEL: {
        double p[3];
        read_vec3(L, w, i, p);
        as_resident_sync(s); /* a no-op: Lua runs between runs or in a synced callback */
        memcpy((w->field == V_POS ? s->x : s->v) + 3 * i, p, sizeof p);
        if (w->field == V_POS) as_touch_positions(s);
        else as_touch_velocities(s);
        break;
    }
    default:
        return as_lua_usagef(L, "%s is read-only", view_names[w->field]);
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

int as_lua_push_view(lua_State *L, lshell *ls, lua_Integer f)
{
    if (f < 0 || f >= V_COUNT) return 0;
    lua_getiuservalue(L, 1, 1);
    if (lua_rawgeti(L, -1, f + 1) == LUA_TNIL) {
        lua_pop(L, 1);
        lview *w = lua_newuserdatauv(L, sizeof *w, 1);
        w->ls = ls;
        w->field = (int)f;
        luaL_setmetatable(L, VIEW_MT);
        lua_pushvalue(L, 1);
        lua_setiuservalue(L, -2, 1); /* the view keeps its shell alive */
        lua_pushvalue(L, -1);
        lua_rawseti(L, -3, f + 1);
    }
    lua_remove(L, -2);
    return 1;
}

void as_lua_register_views(lua_State *L, int getters)
{
    static const luaL_Reg view_meta[] = {{"__index", l_view_index}, {"__newindex", l_view_newindex},
                                         {"__len", l_view_len}, {"__tostring", l_view_tostring}, {NULL, NULL}};
    luaL_newmetatable(L, VIEW_MT);
    luaL_setfuncs(L, view_meta, 0);
    lua_pop(L, 1);
    getters = lua_absindex(L, getters);
    for (int f = 0; f < V_COUNT; f++) {
        lua_pushinteger(L, f);
        lua_setfield(L, getters, view_names[f]);
    }
}
