/* Threads for large networks: the force and curvature passes split the
 * rings into one block per OpenMP thread (forces.c says how the blocks
 * meet so that the results are bitwise those of one thread). Here: the
 * setting, and each thread's temporaries. Without OpenMP the build is
 * serial and only 1 thread is accepted. */
#include "activeshell.h"
#include "internal.h"

#include <stdio.h>
#include <stdlib.h>
#ifdef _OPENMP
#include <omp.h>
#endif

int as_max_threads(void)
{
#ifdef _OPENMP
    return omp_get_num_procs();
#else
    return 0;
#endif
}

static size_t thread_doubles(const as_shell *s, int threads)
{
    return (size_t)threads * as_grid_temp_doubles(s->globe.nphi);
}

/* The threaded passes' rows, given back (counted: as_counted_calloc). */
static void free_thread_rows(as_shell *s)
{
    as_counted_free(s->par_work, s->par_doubles, sizeof(double));
    s->par_work = NULL;
    s->par_doubles = 0;
}

int as_set_threads(as_shell *s, int n)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (n < 1 || n > AS_MAX_THREADS) {
        snprintf(s->err, sizeof s->err, "threads must be 1..%d, got %d", AS_MAX_THREADS, n);
        return AS_EINVAL;
    }
#ifndef _OPENMP
    if (n > 1) {
        snprintf(s->err, sizeof s->err, "threads: this build has no OpenMP (make OPENMP=-fopenmp)");
        return AS_EINVAL;
    }
#endif
    if (n > 1 && n != s->threads) {
        size_t nd = thread_doubles(s, n);
        double *w = as_counted_calloc(nd, sizeof(double), "threads", s->err, sizeof s->err);
        if (!w) return AS_ENOMEM;
        free_thread_rows(s);
        s->par_work = w;
        s->par_doubles = nd;
    } else if (n == 1) {
        free_thread_rows(s);
    }
    s->threads = n;
    return 0;
}

as_grid as_thread_grid(const as_shell *s, const as_grid *g, int thread)
{
    as_grid t = *g;
    as_grid_temps(&t, s->par_work + (size_t)thread * as_grid_temp_doubles(s->globe.nphi));
    return t;
}

/* The watch's scan (run.c) of one side of thr per spring, from k = a to b. */
AS_CLONES static int sides_scan(const double *restrict q, const signed char *restrict side, double thr, size_t a,
                                size_t b)
{
    int any = 0;
    for (size_t k = a; k < b; k++) any |= (q[k] < thr ? -1 : 1) != side[k];
    return any;
}

/* With threads each thread scans the springs of its block of rings (the
 * rings' rows of q and their layers', the north layer with the last
 * block), which the threaded pass that made q left in its core's cache:
 * one thread scanning them all read half of them from the other core.
 * Below THREADED_SCAN springs one thread scans: a parallel region costs
 * more than the scan saves (measured: a run's active step at 6610
 * vertices, 19,600 springs, 42 us on 2 threads with the serial scan, 46
 * with the threaded one; at 41,722 vertices, 123,000 springs, 261-267
 * against 218-227). */
#define THREADED_SCAN 32768
int as_sides_changed(const as_shell *s, const double *q, const signed char *side, double thr)
{
    int nr = s->nrings, nphi = s->globe.nphi;
    size_t nlat = (size_t)nr * nphi;
    if (s->threads <= 1 || s->ns < THREADED_SCAN || (size_t)s->ns != nlat + (size_t)(nr + 1) * nphi)
        return sides_scan(q, side, thr, 0, s->ns);
    int any = 0;
#ifdef _OPENMP
#pragma omp parallel num_threads(s->threads) reduction(| : any)
    {
        int r0, r1;
        as_thread_block(nr, omp_get_thread_num(), omp_get_num_threads(), &r0, &r1);
        if (r0 < r1)
            any |= sides_scan(q, side, thr, (size_t)r0 * nphi, (size_t)r1 * nphi) |
                   sides_scan(q, side, thr, nlat + (size_t)r0 * nphi, nlat + (size_t)(r1 == nr ? nr + 1 : r1) * nphi);
    }
#endif
    return any;
}
