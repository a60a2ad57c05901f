/* The globe network: vertices on latitude rings and meridians, springs along
 * both, quadrilateral and polar-triangle faces, and the closed loops along
 * which spring curvature is measured. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

as_globe_def as_default_globe(void)
{
    as_globe_def d = {9.0, 15, 28};
    return d;
}

as_steady_def as_default_steady(void)
{
    as_steady_def d = {1e-6, 5.0, 100};
    return d;
}

/* Vertex id of ring j (0 = next to the south pole), meridian k (mod nphi). */
static int vid(const as_shell *s, int j, int k)
{
    int nphi = s->globe.nphi;
    return 1 + j * nphi + ((k % nphi) + nphi) % nphi;
}

static int lat_spring(const as_shell *s, int j, int k)
{
    return j * s->globe.nphi + ((k % s->globe.nphi) + s->globe.nphi) % s->globe.nphi;
}

/* Longitudinal springs are numbered layer by layer (position i from the
 * south pole, then meridian k), so that a layer is contiguous for the fast
 * kernels. */
static int long_spring(const as_shell *s, int k, int i)
{
    return s->nrings * s->globe.nphi + i * s->globe.nphi + k;
}

int as_spring_id(const as_shell *s, int kind, int circle, int index)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    if (kind == AS_LAT) {
        if (circle < 0 || circle >= s->nrings || index < 0 || index >= s->globe.nphi) return -1;
        return lat_spring(s, circle, index);
    }
    if (kind != AS_LONG || circle < 0 || circle >= s->globe.nphi || index < 0 || index >= s->globe.ntheta)
        return -1;
    return long_spring(s, circle, index);
}

static int validate(const as_globe_def *d, char *err, size_t errlen)
{
    /* a length's cube (a volume, a cubic force) and its square's square
     * must stay normal doubles: outside, areas and forces are 0, inf or NaN */
    if (!(d->R >= 1e-30 && d->R <= 1e30)) {
        snprintf(err, errlen, "globe: R must be a positive finite number within 1e-30..1e30 (got %g)", d->R);
        return AS_EINVAL;
    }
    if (d->ntheta < 3 || d->ntheta > 2000) {
        snprintf(err, errlen, "globe: ntheta must be between 3 and 2000 (got %d)", d->ntheta);
        return AS_EINVAL;
    }
    if (d->nphi < 4 || d->nphi > 4000 || d->nphi % 2) {
        snprintf(err, errlen, "globe: nphi must be even and between 4 and 4000 (got %d)", d->nphi);
        return AS_EINVAL;
    }
    /* about 2 KiB of state and workspace per vertex: refuse what cannot be meant */
    if ((long)(d->ntheta - 1) * d->nphi + 2 > AS_MAX_VERTICES) {
        snprintf(err, errlen, "globe: %d x %d is %ld vertices, more than the limit of %d", d->ntheta, d->nphi,
                 (long)(d->ntheta - 1) * d->nphi + 2, AS_MAX_VERTICES);
        return AS_EINVAL;
    }
    return AS_OK;
}

/* Allocations of one shell: whether any failed, and the bytes taken, so
 * that a memory cap (as_set_memory_cap, --max-memory) sees the shells too. */
typedef struct alloc {
    int fail;
    size_t bytes;
} alloc;

static void *xcalloc(size_t n, size_t size, alloc *a)
{
    void *p = calloc(n ? n : 1, size);
    if (!p) a->fail = 1;
    else a->bytes += (n ? n : 1) * size;
    return p;
}
/* Orient a polar triangle so that its area vector points away from the
 * centre of the globe. */
static void orient_outward(const double *x, int *t)
{
    const double *a = x + 3 * t[0], *b = x + 3 * t[1], *c = x + 3 * t[2];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    double cx = a[0] + b[0] + c[0], cy = a[1] + b[1] + c[1], cz = a[2] + b[2] + c[2];
    if (n[0] * cx + n[1] * cy + n[2] * cz < 0) {
        int tmp = t[1];
        t[1] = t[2];
        t[2] = tmp;
    }
}

/* The arrays of a shell of s->nv vertices and s->ns springs; 0 or 1 on
 * any failed allocation. */
static int allocate(as_shell *s)
{
    int nphi = s->globe.nphi, nth = s->globe.ntheta, nr = s->nrings;
    alloc a = {0, 0};
    size_t nv3 = 3 * (size_t)s->nv, ns = (size_t)s->ns;
    s->x = xcalloc(nv3, sizeof(double), &a);
    s->v = xcalloc(nv3, sizeof(double), &a);
    s->f = xcalloc(nv3, sizeof(double), &a);
    s->scratch = xcalloc(AS_SCRATCH_DOUBLES(s->nv), sizeof(double), &a);
    s->work = xcalloc(as_grid_doubles(nr, nphi, nth), sizeof(double), &a);
    s->sa = xcalloc(ns, sizeof(int), &a);
    s->sb = xcalloc(ns, sizeof(int), &a);
    s->kind = xcalloc(ns, 1, &a);
    s->circle = xcalloc(ns, sizeof(int), &a);
    s->index = xcalloc(ns, sizeof(int), &a);
    s->K = xcalloc(ns, sizeof(double), &a);
    s->K0 = xcalloc(ns, sizeof(double), &a);
    s->l0 = xcalloc(ns, sizeof(double), &a);
    for (int q = 0; q < AS_Q_COUNT; q++) s->q[q] = xcalloc(ns, sizeof(double), &a);
    s->quad = xcalloc(4 * (size_t)s->nquad, sizeof(int), &a);
    s->tri = xcalloc(3 * (size_t)s->ntri, sizeof(int), &a);
    s->loop_off = xcalloc((size_t)s->nloops + 1, sizeof(int), &a);
    s->loop_v = xcalloc(ns, sizeof(int), &a);
    s->loop_s = xcalloc(ns, sizeof(int), &a);
    s->crossbuf = xcalloc(ns, sizeof(as_crossing), &a);
    s->bytes = a.bytes;
    as_memory_account((long long)a.bytes);
    return a.fail;
}

/* Vertices of the ground-state sphere: theta measured from the south
 * pole, as the paper labels. */
static void place_vertices(as_shell *s)
{
    const double R = s->globe.R;
    int nphi = s->globe.nphi, nth = s->globe.ntheta, nr = s->nrings;
    double *x = s->x;
    x[3 * s->south + 2] = -R;
    x[3 * s->north + 2] = R;
    for (int j = 0; j < nr; j++) {
        double th = M_PI * (j + 1) / nth;
        for (int k = 0; k < nphi; k++) {
            double ph = 2 * M_PI * k / nphi;
            double *p = x + 3 * vid(s, j, k);
            p[0] = R * sin(th) * cos(ph);
            p[1] = R * sin(th) * sin(ph);
            p[2] = -R * cos(th);
        }
    }

}

/* Springs, labelled as in the paper's Figure 2; rest lengths are the
 * ground state's, K = K0 = 1. */
static void build_springs(as_shell *s)
{
    int nphi = s->globe.nphi, nth = s->globe.ntheta, nr = s->nrings;
    const double *x = s->x;
    /* Latitudinal springs, ring by ring from the south pole. */
    for (int j = 0; j < nr; j++)
        for (int k = 0; k < nphi; k++) {
            int i = lat_spring(s, j, k);
            s->sa[i] = vid(s, j, k);
            s->sb[i] = vid(s, j, k + 1);
            s->kind[i] = AS_LAT;
            s->circle[i] = j;
            s->index[i] = k;
        }
    /* Longitudinal springs along each meridian from the south pole. */
    for (int k = 0; k < nphi; k++)
        for (int i = 0; i < nth; i++) {
            int sp = long_spring(s, k, i);
            s->sa[sp] = i == 0 ? s->south : vid(s, i - 1, k);
            s->sb[sp] = i == nr ? s->north : vid(s, i, k);
            s->kind[sp] = AS_LONG;
            s->circle[sp] = k;
            s->index[sp] = i;
        }
    for (int i = 0; i < s->ns; i++) {
        const double *a = x + 3 * s->sa[i], *b = x + 3 * s->sb[i];
        s->l0[i] = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                        (a[2] - b[2]) * (a[2] - b[2]));
        s->K[i] = s->K0[i] = 1.0;
    }

}

/* Quadrilaterals and polar triangles, all oriented outward. */
static void build_faces(as_shell *s)
{
    int nphi = s->globe.nphi, nr = s->nrings;
    const double *x = s->x;
    /* Quadrilaterals: phi direction then north, counter-clockwise seen from
     * outside, so (b - a) x (d - a) points outward. */
    for (int j = 0; j + 1 < nr; j++)
        for (int k = 0; k < nphi; k++) {
            int *q = s->quad + 4 * ((size_t)j * nphi + k);
            q[0] = vid(s, j, k);
            q[1] = vid(s, j, k + 1);
            q[2] = vid(s, j + 1, k + 1);
            q[3] = vid(s, j + 1, k);
        }
    for (int k = 0; k < nphi; k++) {
        int *t = s->tri + 3 * k;
        t[0] = s->south, t[1] = vid(s, 0, k), t[2] = vid(s, 0, k + 1);
        orient_outward(x, t);
        t = s->tri + 3 * (nphi + k);
        t[0] = s->north, t[1] = vid(s, nr - 1, k), t[2] = vid(s, nr - 1, k + 1);
        orient_outward(x, t);
    }
    /* +1 where (pole, ring k, ring k+1) is outward, -1 where it was swapped */
    s->pole_sign[0] = s->tri[1] == vid(s, 0, 0) ? 1 : -1;
    s->pole_sign[1] = s->tri[3 * nphi + 1] == vid(s, nr - 1, 0) ? 1 : -1;

}

static void build_loops(as_shell *s)
{
    int nphi = s->globe.nphi, nth = s->globe.ntheta, nr = s->nrings;
    /* Curvature loops: each latitude ring, then the great circles made of
     * meridian k (south to north) and meridian k + nphi/2 (north to south). */
    int n = 0, L = 0;
    for (int j = 0; j < nr; j++) {
        s->loop_off[L++] = n;
        for (int k = 0; k < nphi; k++, n++) {
            s->loop_v[n] = vid(s, j, k);
            s->loop_s[n] = lat_spring(s, j, k);
        }
    }
    for (int k = 0; k < nphi / 2; k++) {
        int k2 = k + nphi / 2;
        s->loop_off[L++] = n;
        for (int i = 0; i < nth; i++, n++) {
            int sp = long_spring(s, k, i);
            s->loop_v[n] = s->sa[sp];
            s->loop_s[n] = sp;
        }
        for (int i = nth - 1; i >= 0; i--, n++) {
            int sp = long_spring(s, k2, i);
            s->loop_v[n] = s->sb[sp];
            s->loop_s[n] = sp;
        }
    }
    s->loop_off[L] = n;
}

/* A new shell's s->watch_bound, from the environment (internal.h). */
int as_watch_bound_default(char *err, size_t errlen)
{
    const char *e = getenv("AS_WATCH_BOUND");
    if (!e || !*e || !strcmp(e, "on")) return 1;
    if (!strcmp(e, "off")) return 0;
    snprintf(err, errlen, "AS_WATCH_BOUND=%.40s: must be on or off", e);
    return -1;
}

int as_globe(as_shell **out, const as_globe_def *def, char *err, size_t errlen)
{
    AS_ERR_BUF(err, errlen);
    AS_NEED(out, NULL, err, errlen, AS_EINVAL);
    as_globe_def d = def ? *def : as_default_globe();
    int rc = validate(&d, err, errlen);
    if (!rc && as_kernels_check(err, errlen)) rc = AS_EINVAL; /* a bad AS_KERNELS */
    int bound = rc ? 0 : as_watch_bound_default(err, errlen);
    if (bound < 0) rc = AS_EINVAL; /* a bad AS_WATCH_BOUND */
    *out = NULL;
    if (rc) return rc;

    as_shell *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "globe: out of memory");
        return AS_ENOMEM;
    }
    int nphi = d.nphi, nth = d.ntheta, nr = nth - 1;
    s->globe = d;
    s->watch_bound = bound;
    s->nrings = nr;
    s->nv = nr * nphi + 2;
    s->ns = nr * nphi + nphi * nth;
    s->nquad = (nr - 1) * nphi;
    s->ntri = 2 * nphi;
    s->nloops = nr + nphi / 2;
    s->south = 0;
    s->north = s->nv - 1;
    s->dyn = (as_dynamics){1.0, 6.0, 1e-3, AS_INT_EXP, 1, 0, AS_POLE_CIRCLE}; /* the exact turn angle: the paper's equation */
    s->steady = as_default_steady();
    s->div_vertex = -1;
    s->threads = 1;
    if (allocate(s)) {
        as_network_free(s);
        snprintf(err, errlen, "globe: out of memory for %d vertices", nr * nphi + 2);
        return AS_ENOMEM;
    }
    if (as_memory_over_cap(0)) { /* counted with its arrays: over the cap, it is given back */
        size_t b = s->bytes;
        as_network_free(s);
        snprintf(err, errlen, "globe: the memory cap of %.1f MB is reached (this network takes %.2f MB)",
                 as_memory_cap() / 1048576.0, b / 1048576.0);
        return AS_ENOMEM;
    }
    place_vertices(s);
    build_springs(s);
    build_faces(s);
    build_loops(s);
    s->runaway_length = 1e6 * d.R;
    s->geom_version = 1;
    *out = s;
    return AS_OK;
}

/* The network's own memory; as_free (lifecycle.c) frees what the layers
 * above attached first. */
void as_network_free(as_shell *s)
{
    if (!s) return;
    as_memory_account(-(long long)s->bytes);
    as_resident_free(s);
    free(s->x), free(s->v), free(s->f), free(s->scratch), free(s->work);
    as_counted_free(s->par_work, s->par_doubles, sizeof(double)); /* threads' rows (threads.c) */
    free(s->sa), free(s->sb), free(s->kind), free(s->circle), free(s->index);
    free(s->K), free(s->K0), free(s->l0);
    for (int q = 0; q < AS_Q_COUNT; q++) free(s->q[q]);
    free(s->quad), free(s->tri), free(s->loop_off), free(s->loop_v), free(s->loop_s);
    free(s->crossbuf);
    free(s);
}

as_shell *as_clone(const as_shell *src)
{
    AS_NEED(src, NULL, NULL, 0, NULL);
    as_shell *s;
    return as_clone_into(&s, src, NULL, 0) ? NULL : s;
}

int as_clone_into(as_shell **out, const as_shell *src, char *err, size_t errlen)
{
    AS_ERR_BUF(err, errlen);
    AS_NEED(out, NULL, err, errlen, AS_EINVAL);
    *out = NULL;
    AS_NEED(src, NULL, err, errlen, AS_EINVAL);
    as_shell *s;
    int rc = as_globe(&s, &src->globe, err, errlen);
    if (rc) {
        if (!strncmp(err, "globe: ", 7)) memcpy(err, "clone", 5); /* the same length */
        return rc;
    }
    size_t nv3 = 3 * (size_t)s->nv, ns = (size_t)s->ns;
    memcpy(s->x, src->x, nv3 * sizeof(double));
    memcpy(s->v, src->v, nv3 * sizeof(double));
    memcpy(s->K, src->K, ns * sizeof(double));
    memcpy(s->K0, src->K0, ns * sizeof(double));
    memcpy(s->l0, src->l0, ns * sizeof(double));
    s->dyn = src->dyn;
    s->steady = src->steady;
    s->t = src->t;
    s->step = src->step;
    s->pressure = src->pressure;
    s->last_switch_t = src->last_switch_t;
    s->runaway_length = src->runaway_length;
    s->step_rest = src->step_rest;
    s->dt_adapted = src->dt_adapted;
    s->dt_asked = src->dt_asked;
    s->v_full = src->v_full; /* which velocity v holds (as_mark_velocity_full) */
    s->watch_bound = src->watch_bound;
    if (src->threads > 1 && (rc = as_set_threads(s, src->threads))) {
        snprintf(err, errlen, "clone: %.200s", s->err);
        as_network_free(s);
        return rc;
    }
    as_touch_positions(s);
    if (src->numerics_clone && (rc = src->numerics_clone(s, src))) { /* (out of memory) */
        snprintf(err, errlen, "clone: %.200s", s->err);
        if (s->numerics_free) s->numerics_free(s->numerics);
        as_network_free(s);
        return rc;
    }
    *out = s;
    return AS_OK;
}

/* Spring i exists: AS_OK, else AS_EINVAL with the range in the shell's
 * index base (the C API counts from 0, the Lua binding from 1). */
static int check_spring_index(as_shell *s, int i)
{
    if (i >= 0 && i < s->ns) return AS_OK;
    snprintf(s->err, sizeof s->err, "spring %d out of range %d..%d", i + s->index_base, s->index_base,
             s->ns - 1 + s->index_base);
    return AS_EINVAL;
}

/* A spring's K or l0 set to v: a change is a switch (counted, its time
 * kept) and bumps k_version, which the force and curvature caches and the
 * grid's copy of K and l0 key on; setting the same value is no switch. */
static void put_spring_value(as_shell *s, double *slot, double v)
{
    if (*slot == v) return;
    *slot = v;
    s->k_version++;
    s->last_switch_t = s->t;
    s->switches++;
}

int as_set_K(as_shell *s, int i, double K)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (check_spring_index(s, i)) return AS_EINVAL;
    if (!(K >= 0) || !isfinite(K)) {
        snprintf(s->err, sizeof s->err, "spring constant must be finite and >= 0 (got %g)", K);
        return AS_EINVAL;
    }
    put_spring_value(s, &s->K[i], K);
    return AS_OK;
}

int as_set_l0(as_shell *s, int i, double l0)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (check_spring_index(s, i)) return AS_EINVAL;
    if (!(l0 > 0) || !isfinite(l0)) {
        snprintf(s->err, sizeof s->err, "rest length must be finite and > 0 (got %g)", l0);
        return AS_EINVAL;
    }
    put_spring_value(s, &s->l0[i], l0);
    return AS_OK;
}

void as_touch_positions(as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, );
    s->geom_version++;
}
