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

void as_resident_free(as_shell *s)
{
    if (!s->res) return;
    as_memory_account(-(long long)s->res->bytes);
    free(s->res->mem);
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
    if (as_memory_over_cap(n * sizeof(double))) return NULL;
    as_resident *r = calloc(1, sizeof *r);
    double *mem = calloc(n, sizeof(double));
    if (!r || !mem) {
        free(r), free(mem);
        return NULL;
    }
    r->nr = g.nr, r->nphi = g.nphi, r->W = g.W;
    r->mem = mem, r->bytes = n * sizeof(double);
    as_memory_account((long long)r->bytes);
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

int as_resident_curvature(as_shell *s, double *chi)
{
    as_resident *r = s->res;
    /* the rows hold the state (ahead of s->x, or synced and untouched since) */
    if (!r || !rows_current(s, r) || !s->res_allowed || s->res_off || s->dyn.pole != AS_POLE_CIRCLE ||
        s->dyn.fix_drift || s->in_step)
        return 0;
    as_forces_curvature_resident(s, r, chi);
    s->force_evals++;
    r->f_ok = 1, r->f_handed = 0;
    r->f_geom = s->geom_version, r->f_kver = s->k_version, r->f_p = s->pressure;
    /* s->x current (a hook's curvature): the forces go to s->f at once, as
     * the AoS fused pass's would, so that reading them costs no pass */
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
