/* The cost of a step on the symmetric subspace (src/numerics/axial.c: one meridian
 * and the poles) against a step of the whole network (as_step, the fast
 * kernels), side by side in one process on the paper's globe (15 x 28) at
 * p = 0.05, in 21 alternating rounds; reports microseconds per step and their
 * ratio (best round of each), and the largest position difference after
 * the same number of steps. The wedge run includes its expansion into the
 * whole network at the end of each round. */
#include "activeshell.h"
#include "as_axial.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 5000;
    int ntheta = argc > 2 ? atoi(argv[2]) : 15, nphi = argc > 3 ? atoi(argv[3]) : 28;
    as_globe_def d = as_default_globe();
    d.ntheta = ntheta, d.nphi = nphi;
    as_shell *full, *wedge;
    char err[256];
    if (as_globe(&full, &d, err, sizeof err) || as_globe(&wedge, &d, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    full->pressure = wedge->pressure = 0.05;
    as_axial *a = as_axial_new(wedge);
    double best_full = INFINITY, best_wedge = INFINITY;
    for (int round = 0; round < 21; round++) {
        double t0 = as_now();
        for (long i = 0; i < n; i++) as_step(full);
        double t1 = as_now();
        as_axial_run(wedge, a, n);
        double t2 = as_now();
        best_full = fmin(best_full, (t1 - t0) / n), best_wedge = fmin(best_wedge, (t2 - t1) / n);
    }
    double dx = 0;
    for (int i = 0; i < 3 * full->nv; i++) dx = fmax(dx, fabs(full->x[i] - wedge->x[i]));
    printf("globe %d x %d (%d vertices), p = 0.05, %ld steps a round, best of 21: network %.3f us/step, "
           "wedge %.3f us/step, ratio %.1f; largest position difference after %ld steps %.1e\n",
           ntheta, nphi, full->nv, n, 1e6 * best_full, 1e6 * best_wedge, best_full / best_wedge, full->step, dx);
    as_axial_free(a);
    as_free(full);
    as_free(wedge);
    return 0;
}
