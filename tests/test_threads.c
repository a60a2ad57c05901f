/* The threaded force and curvature passes (threads.c) against the serial
 * ones: the same bits for any number of threads, on several network
 * shapes, with and without pressure, for the paper's and the exact angle,
 * and over whole steps of every integrator. Prints TAP. */
#include "activeshell.h"
#include "internal.h"
#include "tap.h"

#include <stdlib.h>
#include <string.h>

static double urand(unsigned *state)
{
    *state = *state * 1103515245u + 12345u;
    return ((*state >> 8) & 0xffff) / 65536.0 - 0.5;
}

/* a swollen, perturbed shape with mixed spring constants, as in a model run */
static as_shell *scene(int ntheta, int nphi, int threads)
{
    as_shell *s = test_globe(ntheta, nphi);
    unsigned seed = 7;
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] = 1.4 * s->x[i] + 0.3 * urand(&seed);
    for (int i = 0; i < s->ns; i++) s->K[i] = i % 7 == 0 ? 5.0 : i % 3 == 0 ? 0.2 : 1.0;
    s->k_version++;
    as_touch_positions(s);
    if (as_set_threads(s, threads)) {
        fprintf(stderr, "%s\n", s->err);
        exit(1);
    }
    return s;
}

static int same(const double *a, const double *b, int n) { return memcmp(a, b, n * sizeof *a) == 0; }

static void test_passes(int ntheta, int nphi, int threads)
{
    for (int press = 0; press < 2; press++) {
        as_shell *a = scene(ntheta, nphi, 1), *b = scene(ntheta, nphi, threads);
        a->pressure = b->pressure = press ? 0.13 : 0;
        int n = 3 * a->nv;
        double *fa = calloc(n, sizeof *fa), *fb = calloc(n, sizeof *fb);
        as_eval_forces(a, a->x, fa);
        as_eval_forces(b, b->x, fb);
        ok(same(fa, fb, n), "%dx%d, %d threads, p=%g: forces bitwise the serial ones", ntheta, nphi, threads,
           a->pressure);
        for (int exact = 0; exact < 2; exact++) {
            double *ca = calloc(a->ns, sizeof *ca), *cb = calloc(a->ns, sizeof *cb);
            a->dyn.exact_angle = b->dyn.exact_angle = exact;
            as_touch_positions(a), as_touch_positions(b);
            as_forces_and_curvature(a, ca);
            as_forces_and_curvature(b, cb);
            ok(same(ca, cb, a->ns) && same(a->f, b->f, n), "%dx%d, %d threads, p=%g, %s angle: fused pass bitwise",
               ntheta, nphi, threads, a->pressure, exact ? "exact" : "paper's");
            as_curvature(a, a->x, exact, ca);
            as_curvature(b, b->x, exact, cb);
            ok(same(ca, cb, a->ns), "%dx%d, %d threads: curvature alone bitwise (%s angle)", ntheta, nphi, threads,
               exact ? "exact" : "paper's");
            free(ca), free(cb);
        }
        free(fa), free(fb);
        as_free(a), as_free(b);
    }
}

/* whole steps with the curvature read every step (an active model) */
static void test_steps(int integrator)
{
    as_shell *a = scene(31, 56, 1), *b = scene(31, 56, 2);
    for (as_shell **p = (as_shell *[]){a, b, NULL}; *p; p++) {
        as_set_integrator(*p, integrator);
        (*p)->dyn.dt = 1e-3;
        (*p)->pressure = 0.05;
    }
    for (int k = 0; k < 20; k++) {
        as_step(a), as_step(b);
        as_quantity(a, AS_Q_CURVATURE), as_quantity(b, AS_Q_CURVATURE);
    }
    ok(same(a->x, b->x, 3 * a->nv) && same(a->v, b->v, 3 * a->nv) && a->force_evals == b->force_evals,
       "%s: 20 steps on 2 threads end bitwise where the serial ones do", as_integrator_name(integrator));
    as_shell *c = as_clone(b);
    ok(c && c->threads == 2, "a clone keeps its threads");
    as_free(a), as_free(b), as_free(c);
}

static void test_errors(void)
{
    as_shell *s = test_globe(15, 28);
    ok(as_set_threads(s, 0) == AS_EINVAL && strstr(s->err, "threads must be"), "0 threads refused: %s", s->err);
    ok(as_set_threads(s, AS_MAX_THREADS + 1) == AS_EINVAL, "more than AS_MAX_THREADS refused");
    ok(as_set_threads(s, 1) == 0 && s->threads == 1 && !s->par_work, "back to 1 thread frees the buffers");
    as_free(s);
}

/* The watch's scan (as_sides_changed) on threads covers every spring
 * once: on networks above its threshold for threads (32768 springs) and
 * below, on 1 to 8 threads (more threads than rings leaves blocks
 * empty), one spring's side flipped at a time, at every block's edges
 * (both ends of its rings' rows and of its layers'), the north layer and
 * random places, is seen; with none flipped nothing is; a NaN counts as
 * the side at or above the threshold, as the serial scan's. */
static void test_sides(void)
{
    int shapes[][2] = {{60, 280}, {5, 4000}, {120, 150}, {15, 28}}, good = 1, checks = 0;
    for (int c = 0; c < 4; c++) {
        as_shell *s = test_globe(shapes[c][0], shapes[c][1]);
        int ns = s->ns, nr = s->nrings, nphi = s->globe.nphi;
        double *q = malloc(ns * sizeof *q);
        signed char *side = malloc(ns);
        unsigned seed = 11 + c;
        for (int k = 0; k < ns; k++) {
            q[k] = k % 97 == 0 ? NAN : urand(&seed);
            side[k] = q[k] < 0.1 ? -1 : 1;
        }
        for (int t = 1; t <= 8; t++) {
            if (as_set_threads(s, t)) break;
            good &= !as_sides_changed(s, q, side, 0.1), checks++;
            int at[64], n = 0;
            for (int b = 0; b < t && n < 56; b++) { /* each block's edges */
                int r0, r1;
                as_thread_block(nr, b, t, &r0, &r1);
                if (r0 == r1) continue;
                int l1 = r1 == nr ? nr + 1 : r1;
                at[n++] = r0 * nphi, at[n++] = r1 * nphi - 1;
                at[n++] = nr * nphi + r0 * nphi, at[n++] = nr * nphi + l1 * nphi - 1;
            }
            at[n++] = ns - 1, at[n++] = 0;
            for (int r = 0; r < 6; r++) at[n++] = (int)((urand(&seed) + 0.5) * ns) % ns;
            for (int i = 0; i < n; i++) {
                side[at[i]] = (signed char)-side[at[i]];
                good &= as_sides_changed(s, q, side, 0.1) == 1, checks++;
                side[at[i]] = (signed char)-side[at[i]];
            }
        }
        free(q), free(side);
        as_free(s);
    }
    ok(good, "the watch's scan on 1 to 8 threads sees a single spring that changed side at every block's edges, the "
             "north layer and random places, and none when none did (%d scans, 4 networks, above and below its "
             "threshold for threads)",
       checks);
}

int main(void)
{
    test_errors();
    if (as_max_threads() == 0) {
        as_shell *s = test_globe(15, 28);
        ok(as_set_threads(s, 2) == AS_EINVAL && strstr(s->err, "OpenMP"), "a build without OpenMP refuses 2 threads: %s",
           s->err);
        as_free(s);
        return tap_done();
    }
    /* 60x112: blocks of several chunks of rings (grid.c); 5x2100: chunks of one ring */
    int shapes[][2] = {{15, 28}, {3, 4}, {4, 6}, {8, 10}, {60, 112}, {5, 2100}};
    for (int c = 0; c < (int)(sizeof shapes / sizeof shapes[0]); c++)
        for (int t = 2; t <= 3; t++) test_passes(shapes[c][0], shapes[c][1], t);
    /* the blocks' first rings (ring_row's shares-only row below) at each
     * kernel level's vector width, not only the widest's: 8 threads on
     * 3x4 leave 6 blocks empty, on 60x112 give blocks of one chunk and of
     * two */
    static const char *levels[] = {"baseline", "avx2", "avx512"};
    int level_shapes[][3] = {{60, 112, 3}, {60, 112, 8}, {5, 2100, 3}, {3, 4, 8}, {8, 10, 5}};
    for (int l = 0; l < 3; l++) {
        if (as_kernels_force(levels[l])) continue;
        printf("# kernels: %s\n", levels[l]);
        for (int c = 0; c < 5; c++) test_passes(level_shapes[c][0], level_shapes[c][1], level_shapes[c][2]);
    }
    for (int i = 0; i < AS_INT_COUNT; i++) test_steps(i);
    test_sides();
    return tap_done();
}
