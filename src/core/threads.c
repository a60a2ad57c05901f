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

int as_set_threads(as_shell *s, int n)
{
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
        double *w = calloc(thread_doubles(s, n), sizeof(double));
        if (!w) {
            snprintf(s->err, sizeof s->err, "threads: out of memory for %d threads", n);
            return AS_ENOMEM;
        }
        free(s->par_work);
        s->par_work = w;
    } else if (n == 1) {
        free(s->par_work);
        s->par_work = NULL;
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
