/* Unit tests of the C core: topology, geometry, forces, curvature,
 * triggers, watches, divergence. Prints TAP. */
#include "activeshell.h"
#include "internal.h"
#include "tap.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static as_shell *globe(int ntheta, int nphi) { return test_globe(ntheta, nphi); }

static double urand(unsigned *state)
{
    *state = *state * 1103515245u + 12345u;
    return ((*state >> 8) & 0xffff) / 65536.0 - 0.5;
}

static void perturb(as_shell *s, double amp, unsigned seed)
{
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] += amp * urand(&seed);
    as_touch_positions(s);
}

static void test_topology(void)
{
    as_shell *s = globe(15, 28);
    int nlat = 0, nlong = 0;
    for (int i = 0; i < s->ns; i++) {
        if (s->kind[i] == AS_LAT) nlat++;
        else nlong++;
    }
    ok(s->nv == 394 && s->ns == 812, "394 vertices, 812 springs (got %d, %d)", s->nv, s->ns);
    ok(nlat == 392 && nlong == 420, "392 latitudinal, 420 longitudinal (got %d, %d)", nlat, nlong);
    ok(s->nquad == 364 && s->ntri == 56 && 4 * s->nquad + s->ntri == 1512,
       "364 quadrilaterals, 56 polar triangles, 1512 triangles");
    /* triangles meeting at each vertex: 28 at a pole, 6 next to it, 8 else */
    int *cnt = calloc(s->nv, sizeof *cnt);
    for (int t = 0; t < s->ntri; t++)
        for (int k = 0; k < 3; k++) cnt[s->tri[3 * t + k]]++;
    for (int q = 0; q < s->nquad; q++)
        for (int k = 0; k < 4; k++) cnt[s->quad[4 * q + k]] += 2;
    int good = cnt[s->south] == 28 && cnt[s->north] == 28;
    for (int v = 1; v < s->nv - 1; v++) {
        int ring = (v - 1) / 28;
        good &= cnt[v] == ((ring == 0 || ring == 13) ? 6 : 8);
    }
    ok(good, "triangles per vertex: 28 at the poles, 6 next to them, 8 elsewhere");
    free(cnt);
    /* every spring is in exactly one curvature loop */
    int *seen = calloc(s->ns, sizeof *seen);
    for (int j = 0; j < s->loop_off[s->nloops]; j++) seen[s->loop_s[j]]++;
    good = s->nloops == 28;
    for (int i = 0; i < s->ns; i++) good &= seen[i] == 1;
    ok(good, "14 rings + 14 great circles cover each spring once");
    ok(s->loop_off[15] - s->loop_off[14] == 30, "a great circle has 30 springs");
    free(seen);
    /* labels: longitudinal index 0 touches the south pole */
    int sp = as_spring_id(s, AS_LONG, 5, 0);
    ok(s->sa[sp] == s->south && s->index[sp] == 0 && s->circle[sp] == 5, "longitudinal labels start at the south pole");
    as_free(s);
}

static void test_geometry(void)
{
    as_shell *s = globe(15, 28);
    double A = as_area(s), V = as_volume(s), Vs = 4.0 / 3 * M_PI * 729;
    ok(fabs(A - 1008) < 0.5, "ground-state area %.3f (paper: 1008)", A);
    ok(V > 0.97 * Vs && V < Vs, "ground-state volume %.1f, 97-100%% of the sphere's %.1f", V, Vs);
    ok(fabs(as_pole_distance(s) - 18) < 1e-12, "pole distance 2R");
    ok(s->dyn.exact_angle == 1, "the exact turn angle is the default (the paper's equation)");
    /* with the chord, the curvature of a regular polygon inscribed in a
     * circle of radius r is 1/r */
    s->dyn.exact_angle = 0;
    s->k_version++;
    const double *chi = as_quantity(s, AS_Q_CURVATURE);
    double worst = 0;
    for (int i = 0; i < s->ns; i++) {
        double r = s->kind[i] == AS_LONG ? 9 : 9 * sin(M_PI * (s->circle[i] + 1) / 15);
        worst = fmax(worst, fabs(chi[i] * r - 1));
    }
    ok(worst < 1e-12, "ground-state curvature is 1/radius of the circle (worst rel. error %.2g)", worst);
    s->dyn.exact_angle = 1;
    s->k_version++;
    chi = as_quantity(s, AS_Q_CURVATURE);
    /* exact angle: theta = 2 pi / N, l = 2 r sin(pi / N) */
    double c = chi[s->nrings * 28] * 9, want = (2 * M_PI / 30) / (2 * sin(M_PI / 30));
    ok(fabs(c - want) < 1e-12, "exact-angle curvature of a great circle (%.12f vs %.12f)", c, want);
    as_free(s);
}

/* Spring forces are minus the gradient of E = sum K (L - l0)^4 / 4. */
static void test_spring_forces(void)
{
    as_shell *s = globe(15, 28);
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] *= 1.3;
    perturb(s, 0.5, 7);
    for (int i = 0; i < s->ns; i++) s->K[i] = 0.5 + (i % 7) * 0.2;
    double *f = calloc(3 * s->nv, sizeof *f);
    as_spring_forces(s, s->x, f);
    double worst = 0, scale = 0, h = 1e-6;
    for (int i = 0; i < 3 * s->nv; i += 7) {
        double x0 = s->x[i];
        s->x[i] = x0 + h;
        double Ep = as_spring_energy(s, s->x);
        s->x[i] = x0 - h;
        double Em = as_spring_energy(s, s->x);
        s->x[i] = x0;
        double fd = -(Ep - Em) / (2 * h);
        worst = fmax(worst, fabs(fd - f[i]));
        scale = fmax(scale, fabs(f[i]));
    }
    ok(worst < 1e-6 * scale, "spring forces match finite differences of the energy (%.2g of %.2g)", worst, scale);
    free(f);
    as_free(s);
}

static void cross_half(const double *a, const double *b, const double *c, double *n)
{
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = 0.5 * (u[1] * w[2] - u[2] * w[1]);
    n[1] = 0.5 * (u[2] * w[0] - u[0] * w[2]);
    n[2] = 0.5 * (u[0] * w[1] - u[1] * w[0]);
}

/* Pressure force at a vertex, built by hand from the paper's definition:
 * the vertex of ring j, meridian k sits in four quadrilaterals; in each it
 * belongs to two virtual triangles (itself, a neighbour, the centre). */
static void test_pressure_forces(void)
{
    as_shell *s = globe(15, 28);
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] *= 1.5;
    perturb(s, 0.8, 11);
    double p = 0.37;
    double *f = calloc(3 * s->nv, sizeof *f);
    as_pressure_forces(s, s->x, p, f);
#define V(j, k) (1 + (j) * 28 + (((k) % 28) + 28) % 28)
    int j = 6, k = 3, v = V(j, k);
    double sum[3] = {0, 0, 0};
    /* quads with corners (jj, kk) (jj, kk+1) (jj+1, kk+1) (jj+1, kk), counter-clockwise outside */
    for (int dj = -1; dj <= 0; dj++)
        for (int dk = -1; dk <= 0; dk++) {
            int q[4] = {V(j + dj, k + dk), V(j + dj, k + dk + 1), V(j + dj + 1, k + dk + 1), V(j + dj + 1, k + dk)};
            double c[3] = {0, 0, 0};
            for (int e = 0; e < 4; e++)
                for (int d = 0; d < 3; d++) c[d] += 0.25 * s->x[3 * q[e] + d];
            for (int e = 0; e < 4; e++) {
                int a = q[e], b = q[(e + 1) % 4];
                if (a != v && b != v) continue;
                double n[3];
                cross_half(s->x + 3 * a, s->x + 3 * b, c, n);
                for (int d = 0; d < 3; d++) sum[d] += p * n[d];
            }
        }
    double err = 0;
    for (int d = 0; d < 3; d++) err = fmax(err, fabs(sum[d] - f[3 * v + d]));
    ok(err < 1e-12, "pressure force at a regular vertex: sum of its 8 virtual triangles (err %.2g)", err);
    /* the south pole: 28 polar triangles, oriented outward (force points down) */
    double ps[3] = {0, 0, 0};
    for (int kk = 0; kk < 28; kk++) {
        double n[3];
        cross_half(s->x + 3 * s->south, s->x + 3 * V(0, kk + 1), s->x + 3 * V(0, kk), n);
        for (int d = 0; d < 3; d++) ps[d] += p * n[d];
    }
    err = 0;
    for (int d = 0; d < 3; d++) err = fmax(err, fabs(ps[d] - f[3 * s->south + d]));
    ok(err < 1e-12 && f[3 * s->south + 2] < 0, "pressure force at the south pole: 28 outward triangles (err %.2g)", err);
    /* the net force of the paper's rule: p times the sum of the polar
     * triangles' area vectors (the real triangles weigh 3, the virtual 2),
     * zero on a north-south symmetric shape, not on an asymmetric one */
    as_shell *g = globe(15, 28);
    for (int i = 0; i < g->nv; i++)
        if (g->x[3 * i + 2] > 0) g->x[3 * i] *= 1.2, g->x[3 * i + 1] *= 1.2; /* widen the north */
    as_touch_positions(g);
    double *fg = calloc(3 * g->nv, sizeof *fg), tot[3] = {0, 0, 0}, fnet[3] = {0, 0, 0};
    as_pressure_forces(g, g->x, p, fg);
    for (int i = 0; i < g->nv; i++)
        for (int d = 0; d < 3; d++) fnet[d] += fg[3 * i + d];
    for (int t = 0; t < g->ntri; t++) {
        double n[3];
        cross_half(g->x + 3 * g->tri[3 * t], g->x + 3 * g->tri[3 * t + 1], g->x + 3 * g->tri[3 * t + 2], n);
        for (int d = 0; d < 3; d++) tot[d] += p * n[d];
    }
    err = 0;
    for (int d = 0; d < 3; d++) err = fmax(err, fabs(fnet[d] - tot[d]));
    ok(err < 1e-9 && fabs(fnet[2]) > 1e-3, "net pressure force = p x sum of polar area vectors on an asymmetric shape (%.3g, err %.2g)",
       fnet[2], err);
    double fn2[3];
    g->pressure = p;
    as_net_force(g, fn2);
    ok(fabs(fn2[2] - fnet[2]) < 1e-9 * (1 + fabs(fnet[2])), "as_net_force reports it (springs add none: %.3g)", fn2[2]);
    free(fg);
    as_free(g);
#undef V
    free(f);
    as_free(s);
}

/* The kernel levels (kernels.c) give the same bits: every pass, 30
 * active steps, and steps of runs on the grid's rows (resident.c: 20
 * passive, the update inside the pass; then 20 active, a watch reading
 * the curvature every step, the update a sweep after the fused pass,
 * sweep.c) at each level the processor runs, on 1 to 3 threads (with
 * threads the update inside the pass writes into the other set of rows),
 * against baseline on one thread. */
static const char *levels[] = {"avx512", "avx2", "baseline"};

static int never_fires(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    (void)s, (void)c, (void)n, (void)initial, (void)ud;
    return AS_HOOK_CONTINUE;
}

static void level_run(const char *level, int ntheta, int nphi, int threads, double *out)
{
    as_shell *s = globe(ntheta, nphi);
    if (as_set_threads(s, threads)) {
        fprintf(stderr, "level_run: %s\n", s->err);
        exit(1);
    }
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] *= 1.3;
    perturb(s, 0.4, 5);
    for (int i = 0; i < s->ns; i++) s->K[i] = i % 5 == 0 ? 3.0 : 1.0;
    s->k_version++;
    s->pressure = 0.17;
    as_kernels_force(level);
    int n = 3 * s->nv, m = s->ns;
    memset(out, 0, (5 * (size_t)n + 3 * m) * sizeof *out);
    as_spring_forces(s, s->x, out);
    as_pressure_forces(s, s->x, 0.23, out + n);
    as_eval_forces(s, s->x, out + 2 * n);
    as_curvature(s, s->x, 0, out + 3 * n);
    as_touch_positions(s);
    s->dyn.exact_angle = 1;
    as_forces_and_curvature(s, out + 3 * n + m);
    for (int k = 0; k < 30; k++) as_step(s), as_quantity(s, AS_Q_CURVATURE);
    memcpy(out + 3 * n + 2 * m, s->q[AS_Q_CURVATURE], m * sizeof *out);
    as_run_def passive = {INFINITY, 20, 0}, active = {INFINITY, 20, 0};
    as_run(s, &passive, NULL);
    as_add_watch(s, AS_Q_CURVATURE, 1e300, 0, NULL, never_fires, NULL, NULL, "levels");
    as_run(s, &active, NULL);
    memcpy(out + 3 * n + 3 * m, s->x, n * sizeof *out); /* (the run leaves them synced) */
    memcpy(out + 4 * n + 3 * m, s->v, n * sizeof *out);
    as_free(s);
}

static void test_levels(void)
{
    int shapes[][2] = {{15, 28}, {3, 4}, {8, 10}, {9, 22}, {60, 112}};
    for (int c = 0; c < 5; c++) {
        as_shell *g = globe(shapes[c][0], shapes[c][1]);
        size_t len = 5 * 3 * (size_t)g->nv + 3 * (size_t)g->ns;
        as_free(g);
        double *base = calloc(len, sizeof *base), *got = calloc(len, sizeof *got);
        level_run("baseline", shapes[c][0], shapes[c][1], 1, base);
        int most = as_max_threads() > 1 ? 3 : 1;
        for (int l = 0; l < 3; l++) {
            if (as_kernels_force(levels[l])) {
                ok(1, "%dx%d: %s kernels: not run by this processor (skipped)", shapes[c][0], shapes[c][1], levels[l]);
                continue;
            }
            for (int t = l == 2 ? 2 : 1; t <= most; t++) {
                level_run(levels[l], shapes[c][0], shapes[c][1], t, got);
                ok(!memcmp(base, got, len * sizeof *got),
                   "%dx%d: %s kernels on %d thread%s bitwise the baseline ones on one (forces, curvature, 30 active "
                   "steps, a run's 20 passive and 20 active steps)",
                   shapes[c][0], shapes[c][1], levels[l], t, t > 1 ? "s" : "");
            }
        }
        free(base), free(got);
    }
    ok(as_kernels_force("baseline") == 0 && !strcmp(as_kernels()->name, "baseline"), "baseline kernels can be forced");
    ok(as_kernels_force("sse9") == -1, "an unknown kernel level is refused");
}

/* A force component that is zero is +0, never -0: ring 0 has no
 * quadrilateral row below it and ring nr - 1 none above, and the pass
 * skips those shares rather than adding +0, which is the same bits only
 * because a vertex's sum starts at +0 (0.0 + ...) and so is never -0.
 * Springs with K = 0 give spring terms of either sign of zero, a pressure
 * of +-1e-323 on a shrunken shape shares of either sign of zero; every
 * component of the total force must be +0, at every level, on 1 to 3
 * threads (a sum started from a spring term or a share gives -0). */
static void test_signed_zeros(void)
{
    int shapes[][2] = {{3, 4}, {15, 28}, {5, 2100}}, good = 1, tried = 0;
    for (int l = 0; l < 3; l++) {
        if (as_kernels_force(levels[l])) continue;
        for (int c = 0; c < 3; c++)
            for (int threads = 1; threads <= 3; threads++)
                for (int sign = -1; sign <= 1; sign += 2) {
                    as_shell *s = globe(shapes[c][0], shapes[c][1]);
                    for (int i = 0; i < 3 * s->nv; i++) s->x[i] *= 1e-3;
                    perturb(s, 1e-4, 9);
                    for (int i = 0; i < s->ns; i++) s->K[i] = 0;
                    s->k_version++;
                    s->pressure = sign * 1e-323;
                    if (as_set_threads(s, threads)) break;
                    int n = 3 * s->nv;
                    double *f = malloc(n * sizeof *f);
                    as_eval_forces(s, s->x, f);
                    for (int i = 0; i < n; i++) good &= f[i] == 0 && !signbit(f[i]);
                    tried++;
                    free(f);
                    as_free(s);
                }
    }
    ok(good && tried > 0, "K = 0, p = +-1e-323: every force component +0, never -0 (%d passes: levels, 1 to 3 threads)",
       tried);
}

static int count_calls(as_shell *s, void *ud)
{
    (*(int *)ud)++;
    return AS_HOOK_CONTINUE;
}

static void test_triggers(void)
{
    as_shell *s = globe(15, 28);
    s->pressure = 0.1;
    int every = 0, period = 0, at = 0, both = 0, never = 0;
    as_trigger *t = as_trigger_new(AS_TRIG_EVERY);
    t->n = 10;
    as_add_hook(s, AS_HOOK_AFTER_STEP, t, count_calls, &every, NULL, 0, "every");
    t = as_trigger_new(AS_TRIG_PERIOD);
    t->period = 0.25;
    as_add_hook(s, AS_HOOK_AFTER_STEP, t, count_calls, &period, NULL, 0, "period");
    t = as_trigger_new(AS_TRIG_AT);
    t->t0 = 0.5;
    as_add_hook(s, AS_HOOK_AFTER_STEP, t, count_calls, &at, NULL, 0, "at");
    as_trigger *a = as_trigger_new(AS_TRIG_EVERY), *b = as_trigger_new(AS_TRIG_AFTER);
    a->n = 100;
    b->t0 = 0.5;
    t = as_trigger_new(AS_TRIG_AND);
    t->a = a, t->b = b;
    as_add_hook(s, AS_HOOK_AFTER_STEP, t, count_calls, &both, NULL, 0, "and");
    t = as_trigger_new(AS_TRIG_NOT);
    t->a = as_trigger_new(AS_TRIG_ALWAYS);
    as_add_hook(s, AS_HOOK_BEFORE_FORCE, t, count_calls, &never, NULL, 0, "not");
    as_run_def d = {1.0, 0, 0};
    as_run_stats st;
    as_run(s, &d, &st);
    ok(st.reason == AS_STOP_TMAX && st.steps == 1000, "run to tmax=1 takes 1000 steps (got %ld)", st.steps);
    ok(every == 100, "every 10 steps: 100 calls (got %d)", every);
    ok(period == 4 || period == 5, "every 0.25 time units: 4-5 calls (got %d)", period);
    ok(at == 1, "at t=0.5: once (got %d)", at);
    ok(both == 6, "every 100 steps from t=0.5 on (steps 500..1000): 6 calls (got %d)", both);
    ok(never == 0, "not(always) never fires");
    as_free(s);
}

/* A period trigger over a long run fires once a period: its time is a sum
 * of steps, and after some 300,000 steps of 1e-3 it reaches a mark early
 * (within as_time_reached's drift); the mark must not fire again a step
 * later (it did on every period from t = 313.5 on, doubling a run's rows) */
static void test_period_drift(void)
{
    as_shell *s = globe(15, 28);
    as_trigger *t = as_trigger_new(AS_TRIG_PERIOD);
    t->period = 0.5;
    long fires = 0;
    double last = -1, gap = INFINITY;
    for (long k = 0; k < 1200000; k++) { /* t = 1200 at dt = 1e-3, summed as a run sums it */
        s->t += s->dyn.dt;
        s->step++;
        if (as_trigger_fires(s, t)) {
            if (last >= 0 && s->t - last < gap) gap = s->t - last;
            last = s->t;
            fires++;
        }
    }
    ok(fires == 2401 && gap > 0.49, "a period of 0.5 over t = 1200 at dt = 1e-3: %ld fires (2401 expected), closest two %.4g apart",
       fires, gap);
    as_trigger_free(t);
    as_free(s);
}

typedef struct {
    int calls, initial_n, crossings;
} watch_log;

static int log_watch(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    watch_log *w = ud;
    w->calls++;
    if (initial) w->initial_n = n;
    else w->crossings += n;
    return AS_HOOK_CONTINUE;
}

static void test_watch(void)
{
    as_shell *s = globe(15, 28);
    watch_log lg = {0};
    /* ground-state latitudinal curvature ranges from 1/9 up; threshold 0.15
     * puts the rings near the equator below it */
    as_add_watch(s, AS_Q_CURVATURE, 0.15, 1, NULL, log_watch, &lg, NULL, "test");
    s->pressure = 0.1; /* swelling lowers every curvature */
    as_run_def d = {20, 0, 0};
    as_run(s, &d, NULL);
    ok(lg.initial_n == 812, "initial check reports every spring (%d)", lg.initial_n);
    ok(lg.crossings > 0 && lg.calls >= 2, "swelling makes springs cross (%d crossings in %d calls)", lg.crossings, lg.calls);
    as_free(s);
    /* without initial, the first comparison only learns the sides: no
     * call then (it reported all 812 springs, as crossings, before) */
    s = globe(15, 28);
    watch_log quiet = {0};
    as_add_watch(s, AS_Q_CURVATURE, 0.15, 0, NULL, log_watch, &quiet, NULL, "test");
    as_run_def one = {s->dyn.dt, 0, 0};
    as_run(s, &one, NULL);
    ok(quiet.calls == 0, "initial = 0: the first comparison calls nobody (%d calls, %d springs)", quiet.calls,
       quiet.crossings);
    s->pressure = 0.1;
    as_run(s, &d, NULL);
    ok(quiet.initial_n == 0 && quiet.crossings > 0 && quiet.crossings < 812,
       "initial = 0: then only real crossings, never an initial call (%d crossings)", quiet.crossings);
    as_free(s);
}

/* The watch's batches against a plain recount every step (the scan's
 * pre-pass must miss no change anywhere in the springs): an after_step
 * hook, which runs after the watches, recomputes each spring's side. */
typedef struct recount {
    signed char *side;
    int step_n, mismatch, checked, total;
} recount;

static int count_batch(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    recount *r = ud;
    if (!initial) r->step_n += n;
    return AS_HOOK_CONTINUE;
}

static int recount_hook(as_shell *s, void *ud)
{
    recount *r = ud;
    const double *q = as_quantity(s, AS_Q_CURVATURE);
    int n = 0;
    for (int k = 0; k < s->ns; k++) {
        signed char side = q[k] < 0.15 ? -1 : 1;
        n += side != r->side[k];
        r->side[k] = side;
    }
    r->mismatch += n != r->step_n;
    r->checked++;
    r->total += n;
    r->step_n = 0;
    return AS_HOOK_CONTINUE;
}

static void test_watch_recount(void)
{
    as_shell *s = globe(15, 28);
    recount r = {calloc(s->ns, 1), 0, 0, 0, 0};
    const double *q = as_quantity(s, AS_Q_CURVATURE);
    for (int k = 0; k < s->ns; k++) r.side[k] = q[k] < 0.15 ? -1 : 1;
    as_add_watch(s, AS_Q_CURVATURE, 0.15, 0, NULL, count_batch, &r, NULL, "batch");
    as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, recount_hook, &r, NULL, AS_NEED_CURVATURE, "recount");
    s->pressure = 0.1;
    as_run_def d = {20, 0, 0};
    as_run(s, &d, NULL);
    ok(r.mismatch == 0 && r.total > 0 && r.checked > 1000,
       "the watch's batches equal a plain recount on each of %d steps (%d crossings)", r.checked, r.total);
    free(r.side);
    as_free(s);
}

/* A single spring crossing anywhere, the vector tails included, is found. */
typedef struct last_batch {
    int n, spring, dir;
} last_batch;

static int keep_batch(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    last_batch *b = ud;
    b->n = n, b->spring = n ? c[0].spring : -1, b->dir = n ? c[0].dir : 0;
    return AS_HOOK_CONTINUE;
}

static void test_watch_single(void)
{
    as_shell *g = globe(15, 28);
    int ns = g->ns, picks[] = {0, 1, 401, ns - 9, ns - 1}, good = 1;
    as_free(g);
    for (int i = 0; i < 5; i++) {
        as_shell *s = globe(15, 28);
        last_batch b = {0, -1, 0};
        as_add_watch(s, AS_Q_STRAIN, 0.5, 0, NULL, keep_batch, &b, NULL, "one");
        as_run_def one = {INFINITY, 1, 0};
        as_run(s, &one, NULL);
        int k = picks[i];
        as_set_l0(s, k, 0.5 * s->l0[k]); /* strain 1 > 0.5: this spring alone crosses */
        b.n = 0;
        as_run(s, &one, NULL);
        good &= b.n == 1 && b.spring == k && b.dir == 1;
        as_free(s);
    }
    ok(good, "one spring crossing alone (springs 0, 1, 401, ns-9, ns-1) is reported alone");
}

static void test_passive_steady(void)
{
    as_shell *s = globe(15, 28);
    s->pressure = 0.1;
    s->dyn.dt = 1e-2;
    as_run_def d = {2000, 0, 1};
    as_run_stats st;
    as_run(s, &d, &st);
    double A = as_area(s), AR = as_aspect(s);
    ok(st.reason == AS_STOP_STEADY, "passive p=0.1 reaches the steady state (t=%.1f)", s->t);
    ok(fabs(A - 3943) / 3943 < 5e-4, "steady area %.2f (paper: 3943)", A);
    ok(AR < 1, "oblate: D/2R = %.4f < 1 (paper Figure S3)", AR);
    const double *chi = as_quantity(s, AS_Q_CURVATURE);
    double lon[15]; /* meridian 0, south to north */
    for (int i = 0; i < 15; i++) lon[i] = chi[as_spring_id(s, AS_LONG, 0, i)];
    int poles_min = 1;
    for (int i = 1; i < 14; i++) poles_min &= lon[0] < lon[i] && lon[14] < lon[i];
    ok(poles_min, "longitudinal spectrum: minima at the poles");
    ok(lon[7] < lon[6] && lon[7] < lon[8], "longitudinal spectrum: local minimum at the equator");
    double lat[14];
    for (int j = 0; j < 14; j++) lat[j] = chi[j * 28];
    int par = 1;
    for (int j = 0; j < 6; j++) par &= lat[j] > lat[j + 1] && lat[13 - j] > lat[12 - j];
    ok(par && lat[6] > 0.05 && lat[6] < 0.06, "latitudinal spectrum parabolic, minimum %.4f just above chi_c", lat[6]);
    /* north-south and rotational symmetry are kept */
    ok(as_asymmetry(s) < 1e-10, "axisymmetric to round-off (%.2g)", as_asymmetry(s));
    as_free(s);
}

static void test_divergence(void)
{
    as_shell *s = globe(15, 28);
    s->pressure = 0.1;
    s->dyn.dt = 0.5;
    as_run_def d = {1e4, 0, 0};
    as_run_stats st;
    int rc = as_run(s, &d, &st);
    ok(rc == AS_EDIVERGED && st.reason == AS_STOP_DIVERGED, "dt=0.5 diverges and is reported (%s)", s->err);
    ok(strstr(s->err, "dt") != NULL, "the message suggests a time step");
    as_free(s);
    char err[256];
    as_globe_def g = as_default_globe();
    g.nphi = 27;
    ok(as_globe(&s, &g, err, sizeof err) == AS_EINVAL && strstr(err, "nphi"), "odd nphi refused: %s", err);
    g.nphi = 28;
    g.ntheta = 2;
    ok(as_globe(&s, &g, err, sizeof err) == AS_EINVAL && strstr(err, "ntheta"), "ntheta=2 refused: %s", err);
}


/* The fast grid kernels agree with the plain reference loops. */
static void test_fast_vs_reference(void)
{
    /* 60x112: several chunks of rings (grid.c); 5x2100: chunks of one ring */
    int shapes[][2] = {{15, 28}, {3, 4}, {8, 10}, {60, 112}, {5, 2100}};
    for (int c = 0; c < (int)(sizeof shapes / sizeof shapes[0]); c++) {
        as_shell *s = globe(shapes[c][0], shapes[c][1]);
        for (int i = 0; i < 3 * s->nv; i++) s->x[i] *= 1.7;
        perturb(s, 0.6, 3 + c);
        for (int i = 0; i < s->ns; i++) s->K[i] = 0.3 + (i % 5) * 0.4;
        int n = 3 * s->nv;
        double *f1 = calloc(n, sizeof *f1), *f2 = calloc(n, sizeof *f2);
        double *c1 = calloc(s->ns, sizeof *c1), *c2 = calloc(s->ns, sizeof *c2);
        as_spring_forces(s, s->x, f1);
        as_pressure_forces(s, s->x, 0.23, f1);
        as_spring_forces_ref(s, s->x, f2);
        as_pressure_forces_ref(s, s->x, 0.23, f2);
        double err = 0, scale = 0;
        for (int i = 0; i < n; i++) err = fmax(err, fabs(f1[i] - f2[i])), scale = fmax(scale, fabs(f2[i]));
        ok(err <= 1e-12 * scale, "%dx%d: fast forces = reference (%.2g of %.2g)", shapes[c][0], shapes[c][1], err, scale);
        s->pressure = 0.23;
        as_eval_forces(s, s->x, f1);
        err = 0;
        for (int i = 0; i < n; i++) err = fmax(err, fabs(f1[i] - f2[i]));
        ok(err <= 1e-12 * scale, "%dx%d: total force = reference", shapes[c][0], shapes[c][1]);
        for (int exact = 0; exact < 2; exact++) {
            as_curvature(s, s->x, exact, c1);
            as_curvature_ref(s, s->x, exact, c2);
            err = 0, scale = 0;
            for (int i = 0; i < s->ns; i++) err = fmax(err, fabs(c1[i] - c2[i])), scale = fmax(scale, fabs(c2[i]));
            ok(err <= 1e-12 * scale, "%dx%d: fast curvature = reference (%s angle, %.2g)", shapes[c][0], shapes[c][1],
               exact ? "exact" : "paper's", err);
        }
        /* the fused pass (forces and curvature together): the plain pass's
         * forces to the bit, so a run that reads the curvature steps alike */
        as_touch_positions(s);
        as_forces_and_curvature(s, c1);
        ok(!memcmp(s->f, f1, n * sizeof *f1), "%dx%d: fused pass's forces = plain pass's, bitwise", shapes[c][0], shapes[c][1]);
        as_curvature_ref(s, s->x, s->dyn.exact_angle, c2);
        double ef = 0, ec = 0, sc = 0;
        for (int i = 0; i < n; i++) ef = fmax(ef, fabs(s->f[i] - f2[i]));
        for (int i = 0; i < s->ns; i++) ec = fmax(ec, fabs(c1[i] - c2[i])), sc = fmax(sc, fabs(c2[i]));
        /* K e^3 t rounds differently from K e^3 d / L; on the tiny, strongly
         * perturbed shapes the spring terms are far larger than their sum */
        ok(ef <= 1e-10 * scale && ec <= 1e-12 * sc && s->f_valid, "%dx%d: fused forces + curvature = reference (%.2g, %.2g)",
           shapes[c][0], shapes[c][1], ef / scale, ec / sc);
        free(f1), free(f2), free(c1), free(c2);
        as_free(s);
    }
}

/* The pressure forces on hostile geometries against the paper's rule
 * evaluated in quad precision (reference.c's loops, in __float128):
 * strongly non-planar quadrilaterals; collapsed ones (an edge's two
 * corners coincident, all four corners of a quadrilateral, a whole ring at
 * one point); coordinates of 1e150 and of 1e-150; a shell 1e8 from the
 * origin. On 1 and 3 threads. The shares by the diagonals (forces.c,
 * quad_v) are differences of neighbours, so they keep 1e-13 of the
 * force's scale everywhere, also far from the origin, where a centre
 * subtracted from the corners (reference.c, and the kernel before the
 * diagonals) loses digits (1e-9 at 1e8): there the double reference is
 * not compared. Every force finite, and the total force (springs too,
 * but at 1e150, where the cubic springs overflow, and on the collapsed
 * shape, where a spring of length 0 gives NaN) has no -0. */
#ifdef __SIZEOF_FLOAT128__
typedef __float128 exact;
#else
typedef long double exact;
#endif
static void exact_area(const double *a, const double *b, const exact *c, double p, exact *f0, exact *f1, exact *f2)
{
    exact u[3] = {(exact)b[0] - a[0], (exact)b[1] - a[1], (exact)b[2] - a[2]};
    exact w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    exact n[3] = {(u[1] * w[2] - u[2] * w[1]) / 2, (u[2] * w[0] - u[0] * w[2]) / 2, (u[0] * w[1] - u[1] * w[0]) / 2};
    for (int d = 0; d < 3; d++) {
        f0[d] += p * n[d], f1[d] += p * n[d];
        if (f2) f2[d] += p * n[d];
    }
}

static void exact_pressure(const as_shell *s, const double *x, double p, double *out)
{
    exact *f = calloc(3 * (size_t)s->nv, sizeof *f);
    for (int t = 0; t < s->ntri; t++) {
        const int *v = s->tri + 3 * t;
        exact c[3] = {x[3 * v[2]], x[3 * v[2] + 1], x[3 * v[2] + 2]};
        exact_area(x + 3 * v[0], x + 3 * v[1], c, p, f + 3 * v[0], f + 3 * v[1], f + 3 * v[2]);
    }
    for (int qi = 0; qi < s->nquad; qi++) {
        const int *q = s->quad + 4 * qi;
        exact c[3];
        for (int d = 0; d < 3; d++)
            c[d] = ((exact)x[3 * q[0] + d] + x[3 * q[1] + d] + x[3 * q[2] + d] + x[3 * q[3] + d]) / 4;
        for (int e = 0; e < 4; e++) {
            int a = q[e], b = q[(e + 1) & 3];
            exact_area(x + 3 * a, x + 3 * b, c, p, f + 3 * a, f + 3 * b, NULL);
        }
    }
    for (int i = 0; i < 3 * s->nv; i++) out[i] = (double)f[i];
    free(f);
}

enum { H_NONPLANAR, H_COLLAPSED, H_HUGE, H_TINY, H_FAR, H_KINDS };
static const char *hostile_name[] = {"strongly non-planar", "collapsed quadrilaterals (coincident corners)",
                                     "coordinates of 1e150", "coordinates of 1e-150", "1e8 from the origin"};

static void hostile_shape(as_shell *s, int kind, unsigned seed)
{
    int nphi = s->globe.nphi, nr = s->nrings;
    double *x = s->x;
#define HV(j, k) (x + 3 * (1 + (j) * nphi + ((k) % nphi)))
    for (int i = 0; i < 3 * s->nv; i++) {
        double r = urand(&seed);
        if (kind == H_NONPLANAR) x[i] += 2.0 * r;
        else if (kind == H_COLLAPSED) x[i] += 0.3 * r;
        else if (kind == H_HUGE) x[i] = (x[i] + 0.5 * r) * 1e150;
        else if (kind == H_TINY) x[i] = (x[i] + 0.5 * r) * 1e-150;
        else x[i] += 0.3 * r + (i % 3 == 0 ? 1e8 : i % 3 == 1 ? -3e7 : 2e8);
    }
    if (kind == H_COLLAPSED) {
        for (int j = 0; j < nr; j += 2) /* edges: (j, k+1) onto (j, k) */
            for (int k = 0; k < nphi; k += 3) memcpy(HV(j, k + 1), HV(j, k), 3 * sizeof *x);
        for (int j = 1; j + 1 < nr; j += 3) /* whole quadrilaterals onto their corner a */
            for (int k = 1; k < nphi; k += 4)
                memcpy(HV(j, k + 1), HV(j, k), 3 * sizeof *x), memcpy(HV(j + 1, k), HV(j, k), 3 * sizeof *x),
                    memcpy(HV(j + 1, k + 1), HV(j, k), 3 * sizeof *x);
        for (int k = 1; k < nphi; k++) memcpy(HV(nr / 2, k), HV(nr / 2, 0), 3 * sizeof *x); /* a ring at a point */
    }
#undef HV
    as_touch_positions(s);
}

static void test_pressure_hostile(void)
{
    /* 5x2100: chunks of one ring; 60x112: several chunks and blocks */
    int shapes[][2] = {{3, 4}, {15, 28}, {5, 2100}, {60, 112}};
    int most = as_max_threads() > 1 ? 3 : 1;
    for (int kind = 0; kind < H_KINDS; kind++) {
        double worst = 0, worst_ref = 0;
        int good = 1, runs = 0;
        for (int c = 0; c < 4; c++)
            for (int threads = 1; threads <= most; threads += 2) {
                as_shell *s = globe(shapes[c][0], shapes[c][1]);
                if (as_set_threads(s, threads)) break;
                hostile_shape(s, kind, 17 + 5 * c + kind);
                int n = 3 * s->nv;
                double p = 0.37, scale = 0, err = 0, eref = 0;
                double *f = calloc(n, sizeof *f), *fr = calloc(n, sizeof *fr), *fx = malloc(n * sizeof *fx);
                as_pressure_forces(s, s->x, p, f);
                as_pressure_forces_ref(s, s->x, p, fr);
                exact_pressure(s, s->x, p, fx);
                for (int i = 0; i < n; i++) scale = fmax(scale, fabs(fx[i]));
                for (int i = 0; i < n; i++) {
                    err = fmax(err, fabs(f[i] - fx[i]) / scale), eref = fmax(eref, fabs(fr[i] - fx[i]) / scale);
                    good &= isfinite(f[i]);
                }
                good &= isfinite(scale) && scale > 0 && err <= 1e-13 && eref <= 1e-13;
                worst = fmax(worst, err), worst_ref = fmax(worst_ref, eref);
                if (kind != H_HUGE && kind != H_COLLAPSED) { /* (a spring of length 0 gives NaN) */
                    s->pressure = p;
                    as_eval_forces(s, s->x, f);
                    for (int i = 0; i < n; i++) good &= isfinite(f[i]) && !(f[i] == 0 && signbit(f[i]));
                }
                runs++;
                free(f), free(fr), free(fx);
                as_free(s);
            }
#ifndef __SIZEOF_FLOAT128__
        if (kind == H_FAR) {
            ok(1, "pressure forces 1e8 from the origin # SKIP no __float128 here");
            continue;
        }
#endif
        ok(good && runs > 0,
           "pressure forces, %s: fast and reference.c within 1e-13 of the exact rule (worst %.2g and %.2g of the scale); finite (%d runs)",
           hostile_name[kind], worst, worst_ref, runs);
    }
}

int main(void)
{
    /* the reference checks at every kernel level, the widest last (in use after) */
    for (int l = 2; l >= 0; l--)
        if (!as_kernels_force(levels[l])) {
            printf("# kernels: %s\n", levels[l]);
            test_fast_vs_reference();
            test_pressure_hostile();
        }
    test_levels();
    test_signed_zeros();
    for (int l = 0; l < 3; l++)
        if (!as_kernels_force(levels[l])) break;
    test_topology();
    test_geometry();
    test_spring_forces();
    test_pressure_forces();
    test_triggers();
    test_period_drift();
    test_watch();
    test_watch_recount();
    test_watch_single();
    test_passive_steady();
    test_divergence();
    return tap_done();
}
