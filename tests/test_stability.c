/* Stability spectra (src/run/stability.c): the analytic Jacobian against finite
 * differences of the force routine, and the block spectrum against the
 * full matrix on three symmetric states. Small globes, so LAPACK's full
 * path takes a fraction of a second. Prints TAP. */
#include "activeshell.h"
#include "as_stability.h"
#include "internal.h"
#include "tap.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double urand(unsigned *state)
{
    *state = *state * 1103515245u + 12345u;
    return ((*state >> 8) & 0xffff) / 65536.0 - 0.5;
}

/* Largest |J - central difference of F| over the largest |J| entry. */
static double fd_error(as_shell *s)
{
    int n = 3 * s->nv;
    double *J = malloc((size_t)n * n * sizeof *J), *x = malloc(n * sizeof *x);
    double *fp = malloc(n * sizeof *fp), *fm = malloc(n * sizeof *fm), h = 1e-6, worst = 0, big = 0;
    as_jacobian(s, s->x, J);
    memcpy(x, s->x, n * sizeof *x);
    for (int c = 0; c < n; c++) {
        x[c] = s->x[c] + h;
        as_eval_forces(s, x, fp);
        x[c] = s->x[c] - h;
        as_eval_forces(s, x, fm);
        x[c] = s->x[c];
        for (int r = 0; r < n; r++) {
            double fd = (fp[r] - fm[r]) / (2 * h), a = J[r + (size_t)c * n];
            worst = fmax(worst, fabs(fd - a));
            big = fmax(big, fabs(a));
        }
    }
    free(J), free(x), free(fp), free(fm);
    return worst / big;
}

static void test_jacobian(void)
{
    as_shell *s = test_globe(7, 10);
    unsigned seed = 7;
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] *= 1.1, s->x[i] += 0.3 * urand(&seed); /* stretched, asymmetric */
    for (int i = 0; i < s->ns; i++) s->K[i] = 1 + urand(&seed);
    as_touch_positions(s);
    s->pressure = 0.07;
    double e = fd_error(s);
    ok(e < 1e-7, "Jacobian = finite differences of the forces (springs + pressure): rel. error %.2e", e);
    s->dyn.fix_drift = 1;
    e = fd_error(s);
    ok(e < 1e-7, "with fix_drift as well: rel. error %.2e", e);
    s->pressure = 0, s->dyn.fix_drift = 0;
    e = fd_error(s);
    ok(e < 1e-7, "springs alone: rel. error %.2e", e);
    as_free(s);
}

/* Largest distance from each block eigenvalue to its nearest unused full one. */
static double spectrum_distance(const as_stability *a, const as_stability *b)
{
    int n = a->n;
    unsigned char *used = calloc(n, 1);
    double worst = 0, big = 1;
    for (int i = 0; i < n; i++) big = fmax(big, hypot(b->lam_re[i], b->lam_im[i]));
    for (int i = 0; i < n; i++) {
        int best = -1;
        double bd = INFINITY;
        for (int j = 0; j < n; j++) {
            double d = hypot(a->lam_re[i] - b->lam_re[j], a->lam_im[i] - b->lam_im[j]);
            if (!used[j] && d < bd) bd = d, best = j;
        }
        used[best] = 1;
        worst = fmax(worst, bd);
    }
    free(used);
    return worst / big;
}

/* A relaxed symmetric state: pressure p, optionally a K pattern by orbits. */
static as_shell *state(double p, int pattern, int fix_drift)
{
    as_shell *s = test_globe(9, 12);
    s->pressure = p;
    s->dyn.fix_drift = fix_drift;
    for (int i = 0; i < s->ns && pattern; i++) {
        int orbit = i / s->globe.nphi; /* lat rings, then long layers */
        if (pattern == 1 && orbit % 3 == 1) s->K[i] = 0.05;           /* model 1-like: softened rings */
        if (pattern == 2) s->K[i] = orbit % 2 ? 5 : 0.2;                /* model 3-like */
    }
    s->k_version++;
    as_run_stats st;
    as_fire(s, 1e-10, 200000, &st);
    if (st.reason != AS_STOP_STEADY) fprintf(stderr, "# relaxation: %s after %ld\n", as_stop_name(st.reason), st.steps);
    return s;
}

static void test_blocks(void)
{
    struct { double p; int pattern, drift; const char *what; } cases[] = {
        {0.1, 0, 0, "passive p = 0.1"}, {0.05, 1, 0, "softened rings, p = 0.05"},
        {0.08, 2, 1, "K = 5 / 0.2 by orbits, p = 0.08, fix_drift"}};
    for (int c = 0; c < 3; c++) {
        as_shell *s = state(cases[c].p, cases[c].pattern, cases[c].drift);
        int ksym;
        double asym = as_symmetry_error(s, &ksym);
        as_stability_def d = as_default_stability();
        as_stability full, block;
        d.method = AS_STAB_FULL;
        int rf = as_stability_compute(s, &d, &full);
        d.method = AS_STAB_BLOCK;
        int rb = as_stability_compute(s, &d, &block);
        ok(rf == AS_OK && rb == AS_OK && ksym && asym < 1e-9, "%s: both paths run (asymmetry %.1e)", cases[c].what, asym);
        if (rf || rb) continue;
        double dist = spectrum_distance(&block, &full);
        ok(dist < 1e-8, "%s: block spectrum = full spectrum to %.1e (< 1e-8)", cases[c].what, dist);
        ok(fabs(block.max_rate - full.max_rate) < 1e-8 && block.mode == full.mode,
           "%s: max_rate %.6g (m = %d) block, %.6g (m = %d) full", cases[c].what, block.max_rate, block.mode,
           full.max_rate, full.mode);
        ok(block.rigid == 6 && full.rigid == 6, "%s: 6 rigid modes found (block %d, full %d; |lambda| <= %.1e)",
           cases[c].what, block.rigid, full.rigid, fmax(block.rigid_lambda, full.rigid_lambda));
        int same = 1;
        for (int m = 0; m < block.nm; m++) same &= fabs(block.mode_rate[m] - full.mode_rate[m]) < 1e-8;
        ok(same, "%s: largest rate of each m agrees between the paths", cases[c].what);
        /* the vector is a unit-amplitude eigenvector: J u = lambda u for real lambda */
        if (block.max_rate_im == 0 && block.vector) {
            int n = 3 * s->nv;
            double *J = malloc((size_t)n * n * sizeof *J), res = 0, lam = 0;
            as_jacobian(s, s->x, J);
            double zs = block.max_rate;
            lam = s->dyn.m * zs * zs + s->dyn.zeta * zs;
            for (int r = 0; r < n; r++) {
                double y = 0;
                for (int k = 0; k < n; k++) y += J[r + (size_t)k * n] * block.vector[k];
                res = fmax(res, fabs(y - lam * block.vector[r]));
            }
            ok(res < 1e-8, "%s: J vector = lambda vector (residual %.1e)", cases[c].what, res);
            free(J);
        }
        as_stability_free(&full);
        as_stability_free(&block);
        as_free(s);
    }
}

static void test_errors(void)
{
    as_shell *s = test_globe(7, 10);
    unsigned seed = 3;
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] += 1e-3 * urand(&seed);
    as_touch_positions(s);
    as_stability_def d = as_default_stability();
    as_stability r;
    d.method = AS_STAB_BLOCK;
    ok(as_stability_compute(s, &d, &r) == AS_EINVAL && strstr(s->err, "symmetric"),
       "block path refuses an asymmetric state: %s", s->err);
    d.method = AS_STAB_AUTO;
    ok(as_stability_compute(s, &d, &r) == AS_OK && r.method == AS_STAB_FULL, "auto takes the full path there");
    as_stability_free(&r);
    d.tol = -1;
    ok(as_stability_compute(s, &d, &r) == AS_EINVAL, "negative tol refused: %s", s->err);
    s->x[5] = NAN;
    d.tol = 1e-3;
    ok(as_stability_compute(s, &d, &r) == AS_EDIVERGED, "non-finite state refused: %s", s->err);
    as_free(s);
}

int main(void)
{
    test_jacobian();
    test_blocks();
    test_errors();
    return tap_done();
}
