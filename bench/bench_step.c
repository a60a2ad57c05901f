/* The cost of one step, fast kernels against the straightforward scalar
 * ones (reference.c), side by side in one process, for three network
 * sizes. Reports microseconds per step, achieved GFLOP/s against a counted
 * flop budget, cost per vertex, and the peak memory. */
#include "activeshell.h"
#include "internal.h"
#include "floor.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

/* Flops per step, counting a sqrt or a division as one: a spring 22 (d,
 * |d|, (L - l0)^3 K / L, two scatters), a quadrilateral 72 (its four
 * shares by the diagonals, 60, and their 12 additions into the vertices'
 * sums; forces.c quad_v), a polar triangle 30, a coordinate 4 in the
 * integrator; curvature 23 per spring (tangent, turn, chi). */
static double flops_step(const as_shell *s) { return 22.0 * s->ns + 72.0 * s->nquad + 30.0 * s->ntri + 12.0 * s->nv; }
static double flops_curv(const as_shell *s) { return 23.0 * s->ns; }

/* Square roots and divisions per step, as the kernels are written
 * (forces.c, curvature.c): a passive step one of each per spring
 * (|d| and K (L - l0)^3 / L); an active step's fused pass per spring a
 * tangent (sqrt, 1/L, reused for the force and chi) and a turn (the
 * chord's sqrt; the exact angle's asin adds a division, and a sqrt only
 * in a row with a turn above 60 degrees, none on these shapes). */
static void divsqrt(const as_shell *s, int active, double *nsqrt, double *ndiv)
{
    double ns = s->ns;
    *nsqrt = ns, *ndiv = ns;
    if (active) *nsqrt = 2 * ns, *ndiv = ns + (s->dyn.exact_angle ? ns : 0);
}

/* The floor of one step in microseconds: its divisions and square roots
 * at the measured throughput plus its other flops at FMA peak, or its
 * compulsory bytes (x, v, K, l0 read, x, v and an active step's chi
 * written) at the bandwidth measured at this size, whichever binds. */
static double floor_us(const as_shell *s, const as_floor_rates *m, double bw, int active, const char **binds)
{
    double nsq, ndv;
    divsqrt(s, active, &nsq, &ndv);
    double flops = flops_step(s) + (active ? flops_curv(s) : 0) - nsq - ndv;
    double compute = (nsq / m->gsqrt + ndv / m->gdiv + flops / m->gflops) * 1e-3;
    double bytes = 8.0 * (12.0 * s->nv + 2.0 * s->ns + (active ? s->ns : 0));
    double mem = bytes / bw * 1e6;
    *binds = compute >= mem ? "divs" : "bytes";
    return fmax(compute, mem);
}

typedef void (*kernel)(as_shell *);

static void fast_step(as_shell *s) { as_step(s); }
/* an active step as the run loop makes it: the step, then the curvature a
 * watch reads, computed together with the next step's forces */
static void fast_curv(as_shell *s) { as_step(s); as_quantity(s, AS_Q_CURVATURE); }
/* a passive step with its forces evaluated first: the paper's update is
 * then its own sweep over x, v and f, not made inside the force pass */
static void separate_step(as_shell *s) { as_forces(s); as_step(s); }

/* The paper's scheme with the plain scalar kernels. */
static void ref_step(as_shell *s)
{
    const double dt = s->dyn.dt, e1 = exp(-s->dyn.zeta * dt), e2 = exp(-0.5 * s->dyn.zeta * dt) * dt;
    memset(s->f, 0, 3 * (size_t)s->nv * sizeof(double));
    as_spring_forces_ref(s, s->x, s->f);
    as_pressure_forces_ref(s, s->x, s->pressure, s->f);
    for (int i = 0; i < 3 * s->nv; i++) {
        s->v[i] = s->v[i] * e1 + e2 * s->f[i];
        s->x[i] += dt * s->v[i];
    }
}
static void ref_curv(as_shell *s) { ref_step(s); as_curvature_ref(s, s->x, 0, s->q[0]); }

/* n steps in one run (as_run): the paper's steps on the grid-resident
 * state (resident.c), no pack and no unpack; active with a watch that
 * reads the curvature every step (its function never called: the
 * threshold is never crossed), as a model's rule does near its
 * threshold. The watches' bound is off: with it, this watch would never
 * compute the curvature (bench/watch_bound.lua measures what it saves). */
static int never(as_shell *s, const as_crossing *c, int n, int initial, void *ud) { return AS_HOOK_CONTINUE; }
static double run_us(as_shell *s, int active, int n)
{
    long long id = active ? as_add_watch(s, AS_Q_CURVATURE, 1e300, 0, NULL, never, NULL, NULL, "bench") : 0;
    int bound = as_watch_bound(s);
    as_set_watch_bound(s, 0);
    double best = INFINITY;
    for (int rep = 0; rep < 5; rep++) {
        as_run_def r = {INFINITY, n, 0};
        double t0 = as_now();
        as_run(s, &r, NULL);
        best = fmin(best, (as_now() - t0) / n * 1e6);
    }
    if (active) as_remove(s, id);
    as_set_watch_bound(s, bound);
    return best;
}

/* Steps of each timed run: at least 200, so that a run's first step (the
 * rows packed, a watch's first look on the AoS path) and its end (the
 * rows synced back) weigh little, as in a real run of many thousands. */
static int run_steps(const as_shell *s) { return (int)fmax(200, 2e6 / s->nv / 10); }

/* Best of five timings of n calls, in microseconds per call. */
static double time_us(as_shell *s, kernel k, int n)
{
    double best = INFINITY;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = as_now();
        for (int i = 0; i < n; i++) k(s);
        best = fmin(best, (as_now() - t0) / n * 1e6);
    }
    return best;
}

static as_shell *prepared(int ntheta, int nphi)
{
    as_globe_def d = as_default_globe();
    d.ntheta = ntheta, d.nphi = nphi;
    as_shell *s;
    char err[256];
    if (as_globe(&s, &d, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    /* a swollen, moving state: the kernels do the same work at any state */
    s->pressure = 0.1;
    s->dyn.dt = 1e-3;
    as_run_def r = {5.0, 0, 0};
    as_run(s, &r, NULL);
    return s;
}

/* Kernel levels (kernels.c) side by side, from the same state: the
 * active step at each level this processor runs (as_step with the
 * curvature), or with runs the steps of a run (the grid-resident state:
 * the pass and the sweep, sweep.c), passive and active. The states must
 * stay bitwise equal. The widest is left in use. */
static void level_table(int sizes[][2], int first, int nsizes, int runs)
{
    static const char *lv[] = {"baseline", "avx2", "avx512"};
    int w = runs ? 17 : 9;
    if (runs) printf("# the steps of a run (as_run) at each kernel level, passive / active, best of 5; bitwise: states equal\n");
    else printf("# the active step at each kernel level (AS_KERNELS), best of 5, same run; bitwise: states equal\n");
    printf("%-9s %7s |", "network", "verts");
    for (int l = 0; l < 3; l++) printf(" %*s", w, lv[l]);
    printf(" | %s\n", "bitwise");
    for (int c = first; c < nsizes; c++) {
        as_shell *s = prepared(sizes[c][0], sizes[c][1]);
        int n = (int)fmax(20, 2e6 / s->nv / 10);
        size_t bytes = 3 * (size_t)s->nv * sizeof(double);
        as_shell *ref = NULL;
        int equal = 1;
        printf("%3dx%-5d %7d |", sizes[c][0], sizes[c][1], s->nv);
        for (int l = 0; l < 3; l++) {
            if (as_kernels_force(lv[l])) {
                printf(" %*s", w, "-");
                continue;
            }
            as_shell *t = as_clone(s);
            if (!t) exit(1);
            if (runs) {
                double pas = run_us(t, 0, run_steps(s)), act = run_us(t, 1, run_steps(s));
                as_state_sync(t);
                printf(" %8.2f %8.2f", pas, act);
            } else {
                printf(" %9.2f", time_us(t, fast_curv, n));
            }
            if (!ref) ref = t;
            else {
                equal = equal && !memcmp(t->x, ref->x, bytes) && !memcmp(t->v, ref->v, bytes);
                as_free(t);
            }
        }
        printf(" | %s\n", equal ? "yes" : "NO");
        as_free(ref), as_free(s);
    }
}

/* A copy of s on t threads (the thread tables' subjects); exits with the
 * reason if it cannot be made. */
static as_shell *clone_on_threads(const as_shell *s, int t)
{
    as_shell *c = as_clone(s);
    if (!c || as_set_threads(c, t)) {
        fprintf(stderr, "threads: %s\n", c ? c->err : "out of memory");
        exit(1);
    }
    return c;
}

/* The steps of a run on threads (the pass and, in an active step, the
 * sweep, by blocks of rings), passive then active, from the same state,
 * against one thread; the states must stay bitwise equal. */
static void thread_run_table(int sizes[][2], int first, int nsizes, int procs)
{
    printf("# the steps of a run (as_run) on threads, passive / active, best of 5; speed-up against 1 thread\n");
    printf("%-9s %7s | %17s", "network", "verts", "1 thr us");
    for (int t = 2; t <= procs && t <= 4; t++) printf(" %10d thr us %15s", t, "speedup");
    printf(" | bitwise\n");
    for (int c = first; c < nsizes; c++) {
        as_shell *s = prepared(sizes[c][0], sizes[c][1]);
        int n = run_steps(s);
        size_t bytes = 3 * (size_t)s->nv * sizeof(double);
        as_shell *t1 = as_clone(s);
        if (!t1) exit(1);
        double p1 = run_us(t1, 0, n), a1 = run_us(t1, 1, n);
        as_state_sync(t1);
        printf("%3dx%-5d %7d | %8.2f %8.2f", sizes[c][0], sizes[c][1], s->nv, p1, a1);
        int equal = 1;
        for (int t = 2; t <= procs && t <= 4; t++) {
            as_shell *tt = clone_on_threads(s, t);
            double pt = run_us(tt, 0, n), at = run_us(tt, 1, n);
            as_state_sync(tt);
            equal = equal && !memcmp(tt->x, t1->x, bytes) && !memcmp(tt->v, t1->v, bytes);
            printf(" %8.2f %8.2f %7.2f %7.2f", pt, at, p1 / pt, a1 / at);
            as_free(tt);
        }
        printf(" | %s\n", equal ? "yes" : "NO");
        as_free(t1), as_free(s);
    }
}

int main(int argc, char **argv)
{
    int sizes[][2] = {{15, 28}, {60, 112}, {150, 280}};
    /* --quick: the 394-vertex rows only; --large: the 41,722-vertex ones */
    const char *opt = argc > 1 ? argv[1] : "";
    int first = !strcmp(opt, "--large") ? 2 : 0, nsizes = !strcmp(opt, "--quick") ? 1 : 3;
    printf("# one step of the paper's scheme (forces + integration), and with curvature (an active model)\n");
    printf("%-9s %7s | %9s %9s %6s | %9s %9s %6s | %8s %8s\n", "network", "verts", "step us", "scalar", "ratio",
           "+curv us", "scalar", "ratio", "GFLOP/s", "ns/vert");
    double base_per_vertex = 0;
    for (int c = first; c < nsizes; c++) {
        as_shell *s = prepared(sizes[c][0], sizes[c][1]);
        int n = (int)fmax(20, 2e6 / s->nv / 10);
        double a = time_us(s, fast_step, n), b = time_us(s, ref_step, n);
        double ac = time_us(s, fast_curv, n), bc = time_us(s, ref_curv, n);
        double gf = (flops_step(s) + flops_curv(s)) / (ac * 1e3);
        double per_vertex = ac * 1e3 / s->nv;
        if (c == first) base_per_vertex = per_vertex;
        printf("%3dx%-5d %7d | %9.2f %9.2f %6.2f | %9.2f %9.2f %6.2f | %8.2f %8.2f (x%.2f)\n", sizes[c][0], sizes[c][1],
               s->nv, a, b, b / a, ac, bc, bc / ac, gf, per_vertex, per_vertex / base_per_vertex);
        as_free(s);
    }
    /* The floor: this machine's rates, measured here, beside each size's
     * timings; the floors use the best rates seen in the whole run. */
    as_floor_rates m = {0};
    double a[3], ac[3], bw[3], run_p[3], run_a[3];
    as_shell *sh[3];
    for (int c = first; c < nsizes; c++) {
        as_floor_measure(&m);
        as_shell *s = sh[c] = prepared(sizes[c][0], sizes[c][1]);
        int n = (int)fmax(20, 2e6 / s->nv / 10);
        double bytes, sec = as_floor_stream_seconds(s->nv, s->ns, &bytes);
        bw[c] = bytes / sec;
        a[c] = time_us(s, fast_step, n), ac[c] = time_us(s, fast_curv, n);
        /* the step a run makes (the grid-resident state), on clones: a run moves the state */
        as_shell *p = as_clone(s), *q = as_clone(s);
        if (!p || !q) exit(1);
        run_p[c] = run_us(p, 0, run_steps(s)), run_a[c] = run_us(q, 1, run_steps(s));
        as_free(p), as_free(q);
        as_floor_measure(&m);
    }
    printf("# the floor: FMA peak %.1f GFLOP/s, sqrt %.2f G/s, div %.2f G/s (%d-wide; best seen in this run),\n"
           "# bandwidth of the compulsory traffic measured at each size\n",
           m.gflops, m.gsqrt, m.gdiv, m.width);
    int pipes_apart = m.gmix > 1.5 * fmax(m.gadd, m.gmul); /* side by side they reach more than either alone */
    printf("# without FMA (the kernels contract none, so that every level gives the same bits): adds alone\n"
           "# %.1f G/s, multiplies alone %.1f G/s, both side by side %.1f G/s: %s\n",
           m.gadd, m.gmul, m.gmix,
           pipes_apart ? "separate pipes, so a kernel whose adds\n# outnumber its multiplies is bound by the add rate"
                 : "shared pipes, so a kernel is bound by\n# its adds and multiplies together");
    printf("%-9s %7s | %9s | %9s %9s %6s %5s | %9s %9s %6s %5s\n", "network", "verts", "GB/s", "step us", "floor",
           "ratio", "binds", "active us", "floor", "ratio", "binds");
    for (int c = first; c < nsizes; c++) {
        const char *b1, *b2;
        double f1 = floor_us(sh[c], &m, bw[c], 0, &b1), f2 = floor_us(sh[c], &m, bw[c], 1, &b2);
        printf("%3dx%-5d %7d | %9.1f | %9.2f %9.2f %6.2f %5s | %9.2f %9.2f %6.2f %5s\n", sizes[c][0], sizes[c][1],
               sh[c]->nv, bw[c] / 1e9, a[c], f1, a[c] / f1, b1, ac[c], f2, ac[c] / f2, b2);
    }
    /* The same floors against the steps of a run, and issue 16's target
     * (at most 1.5x the floor at 394 and 41,722 vertices), judged here. */
    printf("# the steps of a run (as_run: x and v in the grid layout; active: a watch reads chi), same floors;\n"
           "# target (issue 16): at most 1.5x the floor at 394 and 41,722 vertices\n");
    printf("%-9s %7s | %9s %9s %6s | %9s %9s %6s | %s\n", "network", "verts", "run us", "floor", "ratio", "active us",
           "floor", "ratio", "target");
    for (int c = first; c < nsizes; c++) {
        const char *b;
        double f1 = floor_us(sh[c], &m, bw[c], 0, &b), f2 = floor_us(sh[c], &m, bw[c], 1, &b);
        int judged = sh[c]->nv == 394 || sh[c]->nv == 41722, met = run_p[c] <= 1.5 * f1 && run_a[c] <= 1.5 * f2;
        printf("%3dx%-5d %7d | %9.2f %9.2f %6.2f | %9.2f %9.2f %6.2f | %s\n", sizes[c][0], sizes[c][1], sh[c]->nv,
               run_p[c], f1, run_p[c] / f1, run_a[c], f2, run_a[c] / f2, !judged ? "-" : met ? "met" : "not met");
        as_free(sh[c]);
    }
    /* The update inside the force pass (integrators.c, as_forces_update)
     * against its own sweep, alternately, from the same state; the states
     * must stay bitwise equal. */
    printf("# a passive step: the update inside the force pass against its own sweep after the forces,\n"
           "# alternately, best of 25; bitwise: states equal\n");
    printf("%-9s %7s | %9s %9s %6s | %s\n", "network", "verts", "in pass", "separate", "ratio", "bitwise");
    for (int c = first; c < nsizes; c++) {
        as_shell *s = prepared(sizes[c][0], sizes[c][1]), *p = as_clone(s), *q = as_clone(s);
        if (!p || !q) exit(1);
        int n = (int)fmax(20, 2e6 / s->nv / 10);
        double in = INFINITY, apart = INFINITY;
        for (int rep = 0; rep < 5; rep++)
            in = fmin(in, time_us(p, fast_step, n)), apart = fmin(apart, time_us(q, separate_step, n));
        int equal = !memcmp(p->x, q->x, 3 * (size_t)s->nv * sizeof(double));
        printf("%3dx%-5d %7d | %9.2f %9.2f %6.3f | %s\n", sizes[c][0], sizes[c][1], s->nv, in, apart, apart / in,
               equal ? "yes" : "NO");
        as_free(s), as_free(p), as_free(q);
    }
    /* Steps in a run on the grid-resident state against the same run on
     * the AoS path (s->res_off: pack and unpack every step, the update a
     * sweep over s->x, s->v), alternately, from the same state. */
    printf("# steps in one run (as_run): x and v kept in the grid layout against the AoS path (res_off),\n"
           "# alternately, best of 25; active: a watch reads the curvature every step; bitwise: states equal\n");
    printf("%-9s %7s | %9s %9s %6s | %9s %9s %6s | %s\n", "network", "verts", "grid us", "AoS us", "ratio",
           "active", "AoS us", "ratio", "bitwise");
    for (int c = first; c < nsizes; c++) {
        as_shell *s = prepared(sizes[c][0], sizes[c][1]), *p = as_clone(s), *q = as_clone(s);
        as_shell *pa = as_clone(s), *qa = as_clone(s);
        if (!p || !q || !pa || !qa) exit(1);
        q->res_off = qa->res_off = 1;
        int n = run_steps(s);
        double r = INFINITY, o = INFINITY, ra = INFINITY, oa = INFINITY;
        for (int rep = 0; rep < 5; rep++) {
            r = fmin(r, run_us(p, 0, n)), o = fmin(o, run_us(q, 0, n));
            ra = fmin(ra, run_us(pa, 1, n)), oa = fmin(oa, run_us(qa, 1, n));
        }
        size_t nb = 3 * (size_t)s->nv * sizeof(double);
        int equal = !memcmp(p->x, q->x, nb) && !memcmp(p->v, q->v, nb) && !memcmp(pa->x, qa->x, nb) &&
                    !memcmp(pa->v, qa->v, nb);
        printf("%3dx%-5d %7d | %9.2f %9.2f %6.3f | %9.2f %9.2f %6.3f | %s\n", sizes[c][0], sizes[c][1], s->nv, r, o,
               o / r, ra, oa, oa / ra, equal ? "yes" : "NO");
        as_free(s), as_free(p), as_free(q), as_free(pa), as_free(qa);
    }
    level_table(sizes, first, nsizes, 0);
    level_table(sizes, first, nsizes, 1);
    /* Threads (OpenMP): the active step on 1 and more threads, from the
     * same state, side by side; the states must stay bitwise equal. */
    int procs = as_max_threads();
    if (procs < 2) {
        printf("# threads: %s\n", procs ? "one processor only, not measured" : "this build has no OpenMP");
    } else {
        printf("# the active step on threads (s.threads), best of 5; speed-up against 1 thread, same run\n");
        printf("%-9s %7s | %9s", "network", "verts", "1 thr us");
        for (int t = 2; t <= procs && t <= 4; t++) printf(" %6d thr %7s", t, "speedup");
        printf(" | bitwise\n");
        for (int c = first; c < nsizes; c++) {
            as_shell *s = prepared(sizes[c][0], sizes[c][1]);
            int n = (int)fmax(20, 2e6 / s->nv / 10);
            as_shell *t1 = as_clone(s);
            if (!t1) {
                fprintf(stderr, "threads: out of memory\n");
                exit(1);
            }
            double one = time_us(t1, fast_curv, n);
            printf("%3dx%-5d %7d | %9.2f", sizes[c][0], sizes[c][1], s->nv, one);
            int equal = 1;
            for (int t = 2; t <= procs && t <= 4; t++) {
                as_shell *tt = clone_on_threads(s, t), *ref = clone_on_threads(s, 1);
                double us = time_us(tt, fast_curv, n);
                for (int i = 0; i < 5 * n; i++) fast_curv(ref);
                equal = equal && !memcmp(tt->x, ref->x, 3 * (size_t)s->nv * sizeof(double));
                printf(" %6.2f us %7.2f", us, one / us);
                as_free(tt), as_free(ref);
            }
            printf(" | %s\n", equal ? "yes" : "NO");
            as_free(t1), as_free(s);
        }
        thread_run_table(sizes, first, nsizes, procs);
    }
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("# flop budget per step: 22/spring + 72/quad + 30/polar triangle + 4/coordinate; curvature 23/spring\n");
    printf("# peak memory (max RSS) of this benchmark: %.1f MiB\n", ru.ru_maxrss / 1024.0);
    return 0;
}
