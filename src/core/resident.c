/* The grid-resident state (internal.h): during a run, the paper's steps
 * keep x and v in the grid layout's padded rows, so that the force pass
 * reads the positions where the last step wrote them and neither packs
 * nor unpacks. Here: the rows, packing them from s->x and s->v, the sync
 * that brings those up to date, the step (a pass that updates each chunk,
 * forces.c, or a sweep with the forces the watch's fused pass kept) and
 * that fused pass's entry. The arithmetic of the update is step_exp's, so
 * the bits are those of the AoS step. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#define R restrict

void as_resident_free(as_shell *s)
{
    if (!s->res) return;
    as_counted_free(s->res->mem, s->res->bytes / sizeof(double), sizeof(double));
    free(s->res);
    s->res = NULL;
}

/* The rows, allocated at the first grid step (NULL if out of memory:
 * the step then falls back to the AoS one). */
static as_resident *rows(as_shell *s)
{
    if (s->res) return s->res;
    as_grid g;
    as_grid_map(s, &g);
    size_t slot = (size_t)g.nr * g.W + 2 * AS_GRID_SLACK, n = 13 * slot + 16 * AS_MAX_THREADS + 8;
    char err[160]; /* no message: the step falls back to the AoS one */
    as_resident *r = calloc(1, sizeof *r);
    double *mem = r ? as_counted_calloc(n, sizeof(double), "rows", err, sizeof err) : NULL;
    if (!mem) {
        free(r);
        return NULL;
    }
    r->nr = g.nr, r->nphi = g.nphi, r->W = g.W;
    r->mem = mem, r->bytes = n * sizeof(double);
    double *w = (double *)(((uintptr_t)mem + 63) & ~(uintptr_t)63);
    for (int b = 0; b < 2; b++)
        for (int c = 0; c < 3; c++) r->X[b][c] = w + AS_GRID_SLACK, w += slot;
    for (int c = 0; c < 3; c++) r->V[c] = w + AS_GRID_SLACK, w += slot;
    for (int c = 0; c < 3; c++) r->F[c] = w + AS_GRID_SLACK, w += slot;
    r->lanes = w, w += 16 * AS_MAX_THREADS;
    r->mask = w + AS_GRID_SLACK;
    for (int j = 0; j < g.nr; j++)
        for (int k = 0; k < g.W; k++) r->mask[(size_t)j * g.W + k] = k >= 1 && k <= g.nphi;
    s->res = r;
    return r;
}

/* Column c of a row holds vertex (c - 1) mod nphi (internal.h). */
static void pack_rows(const as_resident *r, const double *x, double *const dst[3])
{
    for (int j = 0; j < r->nr; j++) {
        size_t o = (size_t)j * r->W;
        as_pack_row(x + 3 * (1 + (size_t)j * r->nphi), r->nphi, r->W, dst[0] + o, dst[1] + o, dst[2] + o);
    }
}

static void unpack_rows(const as_resident *r, double *const src[3], double *x)
{
    for (int j = 0; j < r->nr; j++) {
        size_t o = (size_t)j * r->W + 1;
        as_unpack_row(src[0] + o, src[1] + o, src[2] + o, r->nphi, x + 3 * (1 + (size_t)j * r->nphi));
    }
}

static void pack(as_shell *s, as_resident *r)
{
    pack_rows(r, s->x, r->X[r->cur]);
    pack_rows(r, s->v, r->V);
    memcpy(r->ps, s->x + 3 * s->south, sizeof r->ps), memcpy(r->pn, s->x + 3 * s->north, sizeof r->pn);
    memcpy(r->vs, s->v + 3 * s->south, sizeof r->vs), memcpy(r->vn, s->v + 3 * s->north, sizeof r->vn);
    r->valid = 1;
    r->f_ok = 0;
    r->geom = s->geom_version, r->vver = s->v_version;
}

/* The sum of nt threads' 16 lanes. */
static double lanes_sum(const double *acc, int nt)
{
    double sum = 0;
    for (int t = 0; t < nt; t++)
        for (int l = 0; l < 16; l++) sum += acc[16 * t + l];
    return sum;
}

/* The rows hold the state that s->x, s->v name. */
static int rows_current(const as_shell *s, const as_resident *r)
{
    return r->valid && r->geom == s->geom_version && r->vver == s->v_version;
}

/* r->F holds the forces at the rows for the current K and pressure. Once
 * handed to s->f, they are what s->f holds: a setter that drops s->f
 * (fix_drift, m: s->f_valid = 0) drops them too, as the AoS path then
 * evaluates the forces again (other bits than the fused pass's). */
static int forces_current(const as_shell *s, const as_resident *r)
{
    return r->f_ok && r->f_geom == s->geom_version && r->f_kver == s->k_version && r->f_p == s->pressure &&
           (!r->f_handed || as_forces_current(s));
}

void as_resident_sync(as_shell *s)
{
    as_resident *r = s->res;
    if (!r) return;
    if (r->ahead) {
        unpack_rows(r, r->X[r->cur], s->x);
        unpack_rows(r, r->V, s->v);
        memcpy(s->x + 3 * s->south, r->ps, sizeof r->ps), memcpy(s->x + 3 * s->north, r->pn, sizeof r->pn);
        memcpy(s->v + 3 * s->south, r->vs, sizeof r->vs), memcpy(s->v + 3 * s->north, r->vn, sizeof r->vn);
        /* geom_version already names this state (the step bumped it) */
        r->ahead = 0;
    }
    /* the fused pass's forces, which the AoS path would have in s->f (a
     * hook that needs them, or a checkpoint, then takes them) */
    if (rows_current(s, r) && forces_current(s, r) && !as_forces_current(s)) {
        unpack_rows(r, r->F, s->f);
        memcpy(s->f + 3 * s->south, r->fs, sizeof r->fs), memcpy(s->f + 3 * s->north, r->fn, sizeof r->fn);
        as_forces_stamp(s);
        r->f_handed = 1;
    }
}

void as_resident_release(as_shell *s)
{
    as_resident_sync(s);
    if (s->res) s->res->valid = 0;
}

int as_resident_can_step(const as_shell *s, double h)
{
    return s->res_allowed && !s->res_off && !s->symmetry && s->dyn.integrator == AS_INT_EXP && h == s->dyn.dt &&
           !s->v_full && !s->dyn.fix_drift;
}

/* r->F now holds the forces at the rows for this K and pressure. */
static void keep_forces(const as_shell *s, as_resident *r)
{
    r->f_ok = 1, r->f_handed = 0;
    r->f_geom = s->geom_version, r->f_kver = s->k_version, r->f_p = s->pressure;
}

/* The fused pass can be made on the rows: they hold the state (ahead of
 * s->x, or synced and untouched since), in a run of the paper's scheme. */
static int fused_on_rows(const as_shell *s, const as_resident *r)
{
    return r && rows_current(s, r) && s->res_allowed && !s->res_off && s->dyn.pole == AS_POLE_CIRCLE &&
           !s->dyn.fix_drift && !s->in_step;
}

int as_resident_curvature(as_shell *s, double *chi)
{
    as_resident *r = s->res;
    if (!fused_on_rows(s, r)) return 0;
    /* forces the rows kept already (a watch's bound made them,
     * as_resident_forces) come again with the curvature, the same bits:
     * not counted twice */
    int counted = forces_current(s, r);
    as_forces_curvature_resident(s, r, chi);
    if (!counted) s->force_evals++;
    keep_forces(s, r);
    /* s->x current (a hook's curvature): the forces go to s->f at once, as
     * the AoS fused pass's would, so that reading them costs no pass */
    if (!r->ahead) as_resident_sync(s);
    return 1;
}

int as_resident_forces(as_shell *s)
{
    as_resident *r = s->res;
    if (!fused_on_rows(s, r)) return 0;
    if (!forces_current(s, r)) {
        as_forces_store_resident(s, r);
        s->force_evals++;
        keep_forces(s, r);
    }
    if (!r->ahead) as_resident_sync(s);
    return 1;
}

/* The sweep with the kept forces: serially, or with threads by the force
 * pass's blocks of rings (as_thread_block), each into its own 16 lanes,
 * so that a thread updates the rows whose forces it made, still in its
 * core's cache (one thread sweeping them all read the other's rows from
 * its core: a run's active step at 41,722 vertices took longer on two
 * threads than on one). The state's bits are each element's own, the
 * same for any blocks; the lanes' sum is the threaded pass's. */
static void sweep_rows(as_shell *s, as_resident *r, double e1, double e2, double h, double *acc)
{
    as_sweep_fn sweep = as_kernels()->sweep;
    if (s->threads <= 1) {
        sweep(r, 0, r->nr, e1, e2, h, acc);
        return;
    }
#ifdef _OPENMP
#pragma omp parallel num_threads(s->threads)
    {
        int r0, r1, t = omp_get_thread_num();
        as_thread_block(r->nr, t, omp_get_num_threads(), &r0, &r1);
        if (r0 < r1) sweep(r, r0, r1, e1, e2, h, acc + 16 * t);
    }
#endif
}

double as_resident_step(as_shell *s, double e1, double e2, double h)
{
    as_resident *r = rows(s);
    if (!r) return -1; /* never: as_step_dt checks first (as_resident_ready) */
    if (!rows_current(s, r)) {
        r->ahead = 0; /* (it never is with stale versions: writers sync first) */
        pack(s, r);
    }
    /* a force known at the start of the step that the rows do not have
     * (the AoS path's: the first step of a run after a watch's first look,
     * or a hook's as_forces) is packed too, and the update is a sweep */
    if (as_forces_current(s) && !forces_current(s, r)) {
        pack_rows(r, s->f, r->F);
        memcpy(r->fs, s->f + 3 * s->south, sizeof r->fs), memcpy(r->fn, s->f + 3 * s->north, sizeof r->fn);
        r->f_ok = 1;
        r->f_geom = s->geom_version, r->f_kver = s->k_version, r->f_p = s->pressure;
    }
    int nt = s->threads > 1 ? s->threads : 1;
    double *acc = r->lanes;
    memset(acc, 0, 16 * (size_t)nt * sizeof(double));
    if (forces_current(s, r)) {
        sweep_rows(s, r, e1, e2, h, acc);
    } else {
        as_forces_resident(s, r, e1, e2, h, acc);
        s->force_evals++;
    }
    double sum = lanes_sum(acc, nt);
    r->f_ok = 0;
    s->geom_version++;
    s->f_valid = 0;
    r->geom = s->geom_version, r->vver = s->v_version;
    r->ahead = 1;
    return sum;
}

int as_resident_ready(as_shell *s, double h) { return as_resident_can_step(s, h) && rows(s) != NULL; }

/* ---- the positions where the state holds them (internal.h) ---- */

/* The rows while they hold the state (ahead of s->x, or synced and
 * untouched since): the copy and the passes read them then, so that a
 * bound made after a sync (a hook's, or a curvature made on s->x) holds
 * on the rows of the next step. s->x holds the state when the rows are
 * not ahead. */
static const as_resident *rows_holding(const as_shell *s)
{
    return s->res && rows_current(s, s->res) ? s->res : NULL;
}

/* The rows if a copy of that layout can be compared now, else NULL; ok
 * says whether it can be compared at all. */
static const as_resident *rows_for(const as_shell *s, int layout, int *ok)
{
    const as_resident *r = rows_holding(s);
    *ok = layout == 1 ? r != NULL : !(s->res && s->res->ahead);
    return layout == 1 ? r : NULL;
}

size_t as_positions_doubles(const as_shell *s)
{
    const as_resident *r = rows_holding(s);
    return r ? 3 * (size_t)r->nr * r->W + 6 : 3 * (size_t)s->nv;
}

/* a copy of the rows is their three planes of nr W, then the poles */
int as_positions_copy(const as_shell *s, double *dst)
{
    const as_resident *r = rows_holding(s);
    if (!r) {
        memcpy(dst, s->x, 3 * (size_t)s->nv * sizeof *dst);
        return 0;
    }
    size_t n = (size_t)r->nr * r->W;
    for (int c = 0; c < 3; c++) memcpy(dst + c * n, r->X[r->cur][c], n * sizeof *dst);
    memcpy(dst + 3 * n, r->ps, sizeof r->ps), memcpy(dst + 3 * n + 3, r->pn, sizeof r->pn);
    return 1;
}

static inline double dist2(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

/* The largest (x - rx)^2 + (y - ry)^2 + (z - rz)^2 of n, NaN if one is. */
AS_CLONES static double max_move2(const double *R x, const double *R y, const double *R z, const double *R rx,
                                  const double *R ry, const double *R rz, size_t n)
{
    int64_t m = 0;
    int nan = 0;
    for (size_t i = 0; i < n; i++) {
        double dx = x[i] - rx[i], dy = y[i] - ry[i], dz = z[i] - rz[i], d = dx * dx + dy * dy + dz * dz;
        int64_t b = as_bits_of(d);
        nan |= d != d;
        m = b > m ? b : m;
    }
    return nan ? NAN : as_double_of(m);
}

static double max_keep_nan(double m, double d) { return d > m || d != d ? d : m; }

double as_positions_moved2(const as_shell *s, const double *ref, int layout)
{
    int ok;
    const as_resident *r = rows_for(s, layout, &ok);
    if (!ok) return INFINITY;
    double m = 0;
    if (!r) {
        for (int i = 0; i < s->nv; i++) m = max_keep_nan(m, dist2(s->x + 3 * i, ref + 3 * i));
        return m;
    }
    size_t n = (size_t)r->nr * r->W;
    double *const *X = r->X[r->cur];
    /* the ghost columns too: whatever they hold, they can only make it larger */
    m = max_move2(X[0], X[1], X[2], ref, ref + n, ref + 2 * n, n);
    m = max_keep_nan(m, dist2(r->ps, ref + 3 * n));
    return max_keep_nan(m, dist2(r->pn, ref + 3 * n + 3));
}

/* Whether every (x - rx)^2 + (y - ry)^2 + (z - rz)^2 of n is at most lim
 * (not for a NaN): the per-step test, one vectorised pass. */
AS_CLONES static int all_within(const double *R x, const double *R y, const double *R z, const double *R rx,
                                const double *R ry, const double *R rz, size_t n, double lim)
{
    int out = 0;
    for (size_t i = 0; i < n; i++) {
        double dx = x[i] - rx[i], dy = y[i] - ry[i], dz = z[i] - rz[i];
        out |= !(dx * dx + dy * dy + dz * dz <= lim);
    }
    return !out;
}

int as_positions_within(const as_shell *s, const double *ref, int layout, double lim2)
{
    int ok;
    const as_resident *r = rows_for(s, layout, &ok);
    if (!ok) return 0;
    if (!r) {
        for (int i = 0; i < s->nv; i++)
            if (!(dist2(s->x + 3 * i, ref + 3 * i) <= lim2)) return 0;
        return 1;
    }
    size_t n = (size_t)r->nr * r->W;
    double *const *X = r->X[r->cur];
    return all_within(X[0], X[1], X[2], ref, ref + n, ref + 2 * n, n, lim2) && dist2(r->ps, ref + 3 * n) <= lim2 &&
           dist2(r->pn, ref + 3 * n + 3) <= lim2;
}

/* Every spring's squared length, in spring order: on the rows, ring j's
 * spring k joins columns k + 1 and k + 2 (the last one back to column 1),
 * and layer i's spring k ring i - 1 (or the south pole) and ring i (or
 * the north pole) at column k + 1 (network.c numbers them so). */
void as_positions_spring_len2(const as_shell *s, double *len2)
{
    const as_resident *r = rows_holding(s);
    if (!r) {
        for (int i = 0; i < s->ns; i++) len2[i] = dist2(s->x + 3 * s->sa[i], s->x + 3 * s->sb[i]);
        return;
    }
    double *const *X = r->X[r->cur];
    int W = r->W, nphi = r->nphi, nr = r->nr;
    for (int j = 0; j < nr; j++)
        for (int k = 0; k < nphi; k++) {
            size_t a = (size_t)j * W + k + 1, b = (size_t)j * W + (k + 1) % nphi + 1;
            double p[3] = {X[0][a], X[1][a], X[2][a]}, q[3] = {X[0][b], X[1][b], X[2][b]};
            len2[(size_t)j * nphi + k] = dist2(p, q);
        }
    for (int i = 0; i <= nr; i++)
        for (int k = 0; k < nphi; k++) {
            size_t a = (size_t)(i - 1) * W + k + 1, b = (size_t)i * W + k + 1;
            double p[3], q[3];
            for (int c = 0; c < 3; c++) {
                p[c] = i == 0 ? r->ps[c] : X[c][a];
                q[c] = i == nr ? r->pn[c] : X[c][b];
            }
            len2[(size_t)nr * nphi + (size_t)i * nphi + k] = dist2(p, q);
        }
}
