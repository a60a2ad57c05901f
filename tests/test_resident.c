/* The grid-resident state (src/core/resident.c): a run's passive steps of
 * the paper's scheme, made on the grid's rows with no pack and no unpack,
 * against the same steps made one by one through as_step (the AoS path,
 * which never keeps the rows): bitwise the same positions, velocities,
 * times and force counts on several network shapes, serial and on 2
 * threads; hooks that read the state mid-run see the current one, hooks
 * that write x, v or K are honoured, a switch of integrator mid-run, a
 * step after a run, and divergence named at the same vertex. Prints TAP. */
#include "activeshell.h"
#include "internal.h"
#include "tap.h"
#include "update.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double urand(unsigned *state)
{
    *state = *state * 1103515245u + 12345u;
    return ((*state >> 8) & 0xffff) / 65536.0 - 0.5;
}

/* a swollen, perturbed, moving shape with mixed spring constants */
static as_shell *scene(int ntheta, int nphi, int threads)
{
    as_shell *s = test_globe(ntheta, nphi);
    unsigned seed = 11;
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] = 1.3 * s->x[i] + 0.05 * urand(&seed);
    for (int i = 0; i < 3 * s->nv; i++) s->v[i] = 0.1 * urand(&seed);
    for (int i = 0; i < s->ns; i++) s->K[i] = i % 7 == 0 ? 5.0 : i % 3 == 0 ? 0.2 : 1.0;
    s->k_version++;
    as_touch_positions(s);
    s->pressure = 0.07;
    s->dyn.dt = 1e-3;
    if (as_set_threads(s, threads)) {
        fprintf(stderr, "%s\n", s->err);
        exit(1);
    }
    return s;
}

static int same_state(const as_shell *a, const as_shell *b)
{
    size_t n = 3 * (size_t)a->nv * sizeof(double);
    return !memcmp(a->x, b->x, n) && !memcmp(a->v, b->v, n) && a->t == b->t && a->step == b->step &&
           a->force_evals == b->force_evals;
}

static int run_steps(as_shell *s, long n)
{
    as_run_def d = {INFINITY, n, 0};
    as_run_stats st;
    return as_run(s, &d, &st);
}

/* one step at a time outside a run: the AoS path */
static int aos_steps(as_shell *s, long n)
{
    for (long k = 0; k < n; k++) {
        int rc = as_step(s);
        if (rc) return rc;
    }
    return AS_OK;
}

static int resident_steps_made(const as_shell *s) { return s->res != NULL; }

static void test_shapes(void)
{
    static const int shapes[][2] = {{15, 28}, {3, 4}, {60, 112}, {5, 2100}};
    for (int i = 0; i < 4; i++)
        for (int threads = 1; threads <= tap_threads(2); threads++) {
            int nt = shapes[i][0], np = shapes[i][1];
            long n = nt * np > 5000 ? 40 : 200;
            as_shell *a = scene(nt, np, 1), *b = scene(nt, np, threads);
            aos_steps(a, n);
            /* in three runs: each ends synced and the next packs again */
            run_steps(b, n / 2), run_steps(b, n / 4), run_steps(b, n - n / 2 - n / 4);
            ok(resident_steps_made(b) && same_state(a, b), "%dx%d, %d thread%s: %ld grid-resident steps bitwise the AoS ones",
               nt, np, threads, threads > 1 ? "s" : "", n);
            as_free(a), as_free(b);
        }
}

/* a model-like rule: a watch on the curvature that switches K where it
 * crosses, so that steps alternate between the kept forces (no switch)
 * and a pass (after one) */
static int rule(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    for (int i = 0; i < n; i++) as_set_K(s, c[i].spring, c[i].dir > 0 ? 2.0 : 0.5);
    return AS_HOOK_CONTINUE;
}

static void test_active(void)
{
    static const int shapes[][2] = {{15, 28}, {3, 4}, {60, 112}, {5, 2100}};
    for (int i = 0; i < 4; i++)
        for (int threads = 1; threads <= tap_threads(2); threads++) {
            int nt = shapes[i][0], np = shapes[i][1];
            long n = nt * np > 5000 ? 40 : 300;
            as_shell *a = scene(nt, np, 1), *b = scene(nt, np, threads);
            a->res_off = 1; /* the oracle: every step on s->x, s->v */
            const double *chi = as_quantity(a, AS_Q_CURVATURE);
            double sorted = 0; /* a threshold near the median curvature, so that springs cross */
            for (int k = 0; k < a->ns; k++) sorted += chi[k] / a->ns;
            for (as_shell **p = (as_shell *[]){a, b, NULL}; *p; p++)
                as_add_watch(*p, AS_Q_CURVATURE, sorted, 1, NULL, rule, NULL, NULL, "rule");
            run_steps(a, n / 2), run_steps(a, n - n / 2);
            run_steps(b, n / 2), run_steps(b, n - n / 2);
            int switched = 0;
            for (int k = 0; k < a->ns; k++) switched += a->K[k] == 2.0 || a->K[k] == 0.5;
            ok(resident_steps_made(b) && !resident_steps_made(a) && same_state(a, b) &&
                   !memcmp(a->K, b->K, a->ns * sizeof(double)) && switched > 0,
               "%dx%d, %d thread%s: %ld active steps (a watch switching K, %d springs switched) on the grid bitwise the AoS ones",
               nt, np, threads, threads > 1 ? "s" : "", n, switched);
            as_free(a), as_free(b);
        }
}

/* ---- hooks ---- */

static int force_reader(as_shell *s, void *ud)
{
    double *acc = ud;
    const double *f = s->f; /* what a hook with needs = forces reads */
    for (int i = 0; i < 3 * s->nv; i++) *acc += f[i] * (i % 5 + 1);
    return AS_HOOK_CONTINUE;
}

/* dt changed by a hook (the step made ahead by the fused pass is then
 * not taken: the update is a sweep with the new factors), pressure too
 * (the forces are then evaluated again) */
static int retime(as_shell *s, void *ud)
{
    as_dynamics d = as_get_dynamics(s);
    if (as_step_count(s) == 150) d.dt = 2e-3, as_set_dynamics(s, &d);
    if (as_step_count(s) == 200) as_set_pressure(s, 0.08);
    return AS_HOOK_CONTINUE;
}

/* the watch of test_active with a hook every 9 steps that needs the forces:
 * the fused pass's forces handed to s->f at the sync, no evaluation more */
static void test_active_hooked(int threads)
{
    as_shell *a = scene(15, 28, 1), *b = scene(15, 28, threads);
    a->res_off = 1;
    double sa = 0, sb = 0;
    for (as_shell **p = (as_shell *[]){a, b, NULL}; *p; p++) {
        as_add_watch(*p, AS_Q_CURVATURE, 0.05, 0, NULL, rule, NULL, NULL, "rule");
        as_trigger *t = as_trigger_new(AS_TRIG_EVERY);
        t->n = 9;
        as_add_hook(*p, AS_HOOK_AFTER_STEP, t, force_reader, *p == a ? &sa : &sb, NULL, AS_NEED_FORCES, "forces");
        as_add_hook(*p, AS_HOOK_AFTER_STEP, NULL, retime, NULL, NULL, 0, "retime");
    }
    run_steps(a, 300), run_steps(b, 300);
    ok(resident_steps_made(b) && same_state(a, b) && sa == sb && !memcmp(a->K, b->K, a->ns * sizeof(double)),
       "%d thread%s: active steps with a hook every 9 steps reading the forces, dt and p changed mid-run: bitwise the "
       "AoS path, the same forces seen and the same force count (%ld)", threads, threads > 1 ? "s" : "", b->force_evals);
    as_free(a), as_free(b);
}

typedef struct probe {
    long every;
    int n;
    long step[64];
    double sum[64]; /* a checksum of x and v as the hook saw them */
} probe;

static double state_sum(const as_shell *s)
{
    const double *x = as_positions(s), *v = as_velocities(s);
    double a = 0;
    for (int i = 0; i < 3 * s->nv; i++) a += (i + 1) * x[i] + (i + 7) * v[i];
    return a;
}

static int reader(as_shell *s, void *ud)
{
    probe *p = ud;
    if (p->n < 64) p->step[p->n] = as_step_count(s), p->sum[p->n++] = state_sum(s);
    return AS_HOOK_CONTINUE;
}

static void test_reader(int threads)
{
    as_shell *a = scene(15, 28, 1), *b = scene(15, 28, threads), *c = scene(15, 28, threads);
    probe p = {0};
    as_trigger *t = as_trigger_new(AS_TRIG_EVERY);
    t->n = 7, t->phase = 0;
    as_add_hook(b, AS_HOOK_AFTER_STEP, t, reader, &p, NULL, 0, "reader");
    run_steps(b, 100);
    run_steps(c, 100);
    int good = p.n == 14;
    for (int k = 0, j = 0; k < 100 && good; k++) {
        aos_steps(a, 1);
        if (a->step % 7 == 0) good = p.step[j] == a->step && p.sum[j] == state_sum(a), j++;
    }
    ok(good, "%d thread%s: an after_step hook every 7 steps reads the current x and v (%d reads)", threads,
       threads > 1 ? "s" : "", p.n);
    ok(same_state(a, b) && same_state(b, c), "%d thread%s: the run with a reading hook ends bitwise where the run without does",
       threads, threads > 1 ? "s" : "");
    as_free(a), as_free(b), as_free(c);
}

/* what a writing hook does at step 13 (x, v, K), at step 20 (v alone),
 * at 27 (x alone), at 33 (the integrator), at 40 (back to exp) */
static void writes(as_shell *s)
{
    long k = as_step_count(s);
    double x[3], v[3];
    if (k == 13 || k == 27) {
        memcpy(x, as_positions(s) + 3 * 5, sizeof x);
        x[1] += 1e-3;
        as_set_vertex(s, 5, x, k == 13 ? (double[3]){0.01, 0.02, -0.03} : NULL);
        if (k == 13) as_set_K(s, 3, 2.5);
    }
    if (k == 20) {
        memcpy(v, as_velocities(s) + 3 * 9, sizeof v);
        v[2] -= 0.05;
        as_set_vertex(s, 9, NULL, v);
        memcpy(v, as_velocities(s) + 3 * s->north, sizeof v);
        v[0] += 0.01;
        as_set_vertex(s, s->north, NULL, v); /* a pole */
    }
    if (k == 33) as_set_integrator(s, AS_INT_VERLET);
    if (k == 40) as_set_integrator(s, AS_INT_EXP);
}

static int writer(as_shell *s, void *ud)
{
    writes(s);
    return AS_HOOK_CONTINUE;
}

static void test_writer(int threads)
{
    as_shell *a = scene(15, 28, 1), *b = scene(15, 28, threads), *c = scene(15, 28, threads);
    as_add_hook(b, AS_HOOK_AFTER_STEP, NULL, writer, NULL, NULL, 0, "writer");
    for (int k = 0; k < 60; k++) aos_steps(a, 1), writes(a);
    run_steps(b, 60);
    run_steps(c, 60);
    ok(same_state(a, b), "%d thread%s: a hook writing x, v, K and the integrator mid-run is honoured, bitwise as between AoS steps",
       threads, threads > 1 ? "s" : "");
    ok(!same_state(b, c), "%d thread%s: (and the writes change the run)", threads, threads > 1 ? "s" : "");
    as_free(a), as_free(b), as_free(c);
}

/* a before_force hook: it runs before the step, with the state the step
 * will read */
static int before(as_shell *s, void *ud)
{
    if (as_step_count(s) == 10) {
        double v[3] = {0, 0, 0.2};
        as_set_vertex(s, 30, NULL, v);
    }
    return AS_HOOK_CONTINUE;
}

static void test_before_force(void)
{
    as_shell *a = scene(15, 28, 1), *b = scene(15, 28, 1);
    as_add_hook(b, AS_HOOK_BEFORE_FORCE, NULL, before, NULL, NULL, 0, "before");
    for (int k = 0; k < 30; k++) before(a, NULL), aos_steps(a, 1);
    run_steps(b, 30);
    ok(same_state(a, b), "a before_force hook's write of v is what the next grid step reads");
    as_free(a), as_free(b);
}

static void test_step_after_run(void)
{
    as_shell *a = scene(15, 28, 1), *b = scene(15, 28, 1);
    aos_steps(a, 50);
    run_steps(b, 45);
    aos_steps(b, 5);
    ok(same_state(a, b), "as_step after a run continues from the run's end, bitwise");
    run_steps(a, 20), run_steps(b, 20);
    ok(same_state(a, b), "and a run after as_step, bitwise");
    as_free(a), as_free(b);
}

/* ---- divergence ---- */

static int kick(as_shell *s, void *ud)
{
    int *vertex = ud;
    if (as_step_count(s) == 12) {
        double v[3] = {0, 1e200, 0};
        as_set_vertex(s, *vertex, NULL, v);
    }
    return AS_HOOK_CONTINUE;
}

static int poison(as_shell *s, void *ud)
{
    int *vertex = ud;
    if (as_step_count(s) == 12) {
        s->x[3 * *vertex + 2] = NAN; /* what a hostile C caller could do */
        as_touch_positions(s);
    }
    return AS_HOOK_CONTINUE;
}

static void test_divergence(int threads)
{
    int vertices[] = {17, 200, 0, 393};
    for (int i = 0; i < 4; i++)
        for (int nan = 0; nan < 2; nan++) {
            int vx = vertices[i];
            as_shell *a = scene(15, 28, 1), *b = scene(15, 28, threads);
            as_hook_fn fn = nan ? poison : kick;
            int rca = AS_OK;
            a->dt_hint = as_stable_dt(a); /* what as_run keeps for the message */
            for (int k = 0; k < 30 && !rca; k++) rca = aos_steps(a, 1), fn(a, &vx);
            as_add_hook(b, AS_HOOK_AFTER_STEP, NULL, fn, &vx, NULL, 0, "kick");
            int rcb = run_steps(b, 30);
            ok(rca == AS_EDIVERGED && rcb == AS_EDIVERGED && a->div_vertex == b->div_vertex &&
                   (nan || b->div_vertex == vx) && !strcmp(a->err, b->err) && same_state(a, b),
               "%d thread%s: %s at vertex %d: diverged at step %ld, vertex %d named (AoS: %d), the same message", threads,
               threads > 1 ? "s" : "", nan ? "a NaN position" : "a runaway velocity", vx, b->step, b->div_vertex,
               a->div_vertex);
            as_free(a), as_free(b);
        }
}

/* A NaN or infinite velocity put at a ring's first or last real vertex
 * (grid columns 1 and nphi, the ones the ghost columns copy), on rings
 * 0, 7 and 13: its x^2 + v^2 reaches the grid step's sum only through
 * that column (the neighbours' forces are read at the old positions), so
 * a mask that dropped an edge column, or a ghost term that spoiled the
 * sum, gives another verdict or step than the AoS path's. */
typedef struct edge_kick {
    int vertex;
    double value;
} edge_kick;

static int edge(as_shell *s, void *ud)
{
    edge_kick *e = ud;
    if (as_step_count(s) == 12) {
        s->v[3 * e->vertex + 1] = e->value; /* a hostile C caller: as_set_vertex refuses non-finite values */
        as_touch_velocities(s);
    }
    return AS_HOOK_CONTINUE;
}

static void test_divergence_edges(int threads)
{
    const double values[] = {NAN, INFINITY, -INFINITY};
    int rings[] = {0, 7, 13}, good = 1, runs = 0;
    for (int r = 0; r < 3; r++)
        for (int first = 0; first < 2; first++)
            for (int i = 0; i < 3; i++) {
                edge_kick e = {1 + rings[r] * 28 + (first ? 0 : 27), values[i]};
                as_shell *a = scene(15, 28, 1), *b = scene(15, 28, threads);
                int rca = AS_OK;
                a->dt_hint = as_stable_dt(a);
                for (int k = 0; k < 30 && !rca; k++) rca = aos_steps(a, 1), edge(a, &e);
                as_add_hook(b, AS_HOOK_AFTER_STEP, NULL, edge, &e, NULL, 0, "edge");
                int rcb = run_steps(b, 30);
                int same = rca == AS_EDIVERGED && rcb == AS_EDIVERGED && a->step == 13 && b->step == 13 &&
                           b->div_vertex == e.vertex && a->div_vertex == b->div_vertex && !strcmp(a->err, b->err);
                if (!same)
                    fprintf(stderr, "# vertex %d, v = %g: AoS rc %d step %ld vertex %d, grid rc %d step %ld vertex %d\n",
                            e.vertex, e.value, rca, a->step, a->div_vertex, rcb, b->step, b->div_vertex);
                good &= same, runs++;
                as_free(a), as_free(b);
            }
    ok(good, "%d thread%s: a NaN or infinite velocity at a ring's first or last vertex (%d runs): diverged at step 13, "
       "that vertex named, as on the AoS path", threads, threads > 1 ? "s" : "", runs);
}

/* What as_resident_update must leave in row j's column col (update.h):
 * step_exp's v and x of that column's own x0, v0 and f, in every column
 * but 0 and W - 1, whose x is a copy of the new x of column nphi or
 * W - 1 - nphi, and whose v is not looked at. Returns the column they
 * come from. */
static int update_want(const double *x0, const double *v0, const double *f, int nphi, int W, int j, int col,
                       double e1, double e2, double h, double *xk, double *vk)
{
    int src = col == 0 ? nphi : col == W - 1 ? W - 1 - nphi : col;
    size_t s = (size_t)j * W + src;
    *vk = v0[s] * e1 + e2 * f[s], *xk = x0[s] + h * *vk;
    return src;
}

static int same_bits(double a, double b) { return !memcmp(&a, &b, sizeof a); }
/* a ghost's own update of junk: the same bits, or NaN both (which NaN an
 * operation passes on depends on its operands' order, as compiled) */
static int same_junk(double a, double b) { return same_bits(a, b) || (isnan(a) && isnan(b)); }

/* nrows rows, their ghost columns filled (as the pass leaves x, v and f). */
static void fill_rows(double *p, int nrows, int nphi, int W)
{
    for (int j = 0; j < nrows; j++) as_fill_ghosts(p + (size_t)j * W, nphi, W);
}

/* as_resident_update itself (update.h, built here at the baseline level), on rows whose ghost columns
 * hold NaN, infinities and values whose square overflows, in x, v and f:
 * every column's v and x are step_exp's bits of its own, but for x in
 * columns 0 and W - 1, copies of the real columns (update_want), and the
 * 16 lanes get exactly the real columns' x^2 + v^2 of the new state, by
 * index, in order (a ghost's term +0 by the mask of bits: a product with
 * the 0/1 mask would give NaN there). Then on rows whose ghosts hold
 * copies, as the pass makes them: the new ghosts are copies of the new
 * real columns, x in every column, v in all but 0 and W - 1. */
static void test_update_direct(void)
{
    static const int shapes[][2] = {{4, 8}, {4, 16}, {6, 16}, {10, 16}, {28, 32}, {30, 40}, {62, 72}};
    const double junk[] = {NAN, INFINITY, -INFINITY, 1e300, -NAN};
    int good = 1;
    for (int c = 0; c < 7; c++)
        for (int inplace = 0; inplace < 2; inplace++)
            for (int copies = 0; copies < 2; copies++) {
                int nphi = shapes[c][0], W = shapes[c][1], nrows = 3;
                size_t n = (size_t)nrows * W;
                double *xi = calloc(n, sizeof *xi), *xo = calloc(n, sizeof *xo), *v = calloc(n, sizeof *v);
                double *f = calloc(n, sizeof *f), *m = calloc(n, sizeof *m), *x0 = calloc(n, sizeof *x0),
                       *v0 = calloc(n, sizeof *v0);
                double a[16], want[16];
                unsigned seed = 3 + c;
                for (size_t k = 0; k < n; k++) {
                    int col = (int)(k % W), real = col >= 1 && col <= nphi;
                    m[k] = real;
                    xi[k] = real ? 10 * urand(&seed) : junk[k % 5];
                    v[k] = real ? urand(&seed) : junk[(k + 1) % 5];
                    f[k] = real ? 3 * urand(&seed) : junk[(k + 2) % 5];
                }
                if (copies) fill_rows(xi, nrows, nphi, W), fill_rows(v, nrows, nphi, W), fill_rows(f, nrows, nphi, W);
                for (int l = 0; l < 16; l++) a[l] = want[l] = 0.25 * l;
                memcpy(x0, xi, n * sizeof *xi), memcpy(v0, v, n * sizeof *v);
                const double e1 = 0.99, e2 = 1e-3, h = 1e-2;
                double *out = inplace ? xi : xo;
                as_resident_update(xi, out, v, f, m, nrows, nphi, W, e1, e2, h, a);
                for (int j = 0; j < nrows; j++)
                    for (int col = 0; col < W; col++) {
                        size_t k = (size_t)j * W + col, r = (size_t)j * W + (col + nphi - 1) % nphi + 1;
                        double xk, vk;
                        int src = update_want(x0, v0, f, nphi, W, j, col, e1, e2, h, &xk, &vk);
                        int (*eq)(double, double) = src >= 1 && src <= nphi ? same_bits : same_junk;
                        good &= eq(out[k], xk) && (src != col || eq(v[k], vk));
                        if (copies)
                            good &= same_bits(out[k], out[r]) && (col == 0 || col == W - 1 || same_bits(v[k], v[r]));
                        if (col >= 1 && col <= nphi) want[k % 16] += xk * xk + vk * vk;
                    }
                good &= !memcmp(a, want, sizeof a);
                free(xi), free(xo), free(v), free(f), free(m), free(x0), free(v0);
            }
    ok(good, "as_resident_update (baseline) with NaN, infinities and overflowing values in the ghost columns of x, v and f: the "
             "real columns' bits, the ghosts' own (x in columns 0 and W - 1 copies), the 16 lanes exactly the real "
             "columns' sums; with ghosts that are copies, copies (7 widths, in place and not)");
}

/* The resident update (update.h) at every kernel level, through the
 * sweep (sweep.c, as_kernels()->sweep), on rows whose ghost columns hold
 * NaN, infinities and values whose square overflows, in x, v and f: the
 * columns' v and x are step_exp's bits of their own, but for x in
 * columns 0 and W - 1, copies of the real columns (update_want), and
 * with ghosts that are copies the new ghosts copies too; the 16 lanes
 * get exactly the real columns' x^2 + v^2 of the new state, by index, in
 * order (a ghost's term +0 by the mask of bits: a product with the 0/1 mask would give NaN there),
 * then the poles' terms. Row counts odd and even, so that the rows' length
 * is not always a multiple of 16 (the last lanes' vectors then have no
 * terms: each level's loop stops short). The update in place, as the
 * sweep makes it; the pass's update into another set is the same code. */
static void test_update_ghosts(void)
{
    static const int shapes[][3] = {{4, 8, 3}, {4, 16, 3}, {6, 16, 2}, {10, 16, 5}, {28, 32, 3},
                                    {28, 32, 15}, {30, 40, 3}, {62, 72, 1}, {3, 8, 1}};
    static const char *levels[] = {"baseline", "avx2", "avx512"};
    const double junk[] = {NAN, INFINITY, -INFINITY, 1e300, -NAN};
    const char *in_use = as_kernels()->name; /* (AS_KERNELS's, kept for the tests after this one) */
    int good = 1, tried = 0;
    for (int l = 0; l < 3; l++) {
        if (as_kernels_force(levels[l])) continue;
        for (int c = 0; c < (int)(sizeof shapes / sizeof *shapes); c++)
            for (int copies = 0; copies < 2; copies++) {
                int nphi = shapes[c][0], W = shapes[c][1], nrows = shapes[c][2];
                size_t n = (size_t)nrows * W;
                as_resident r = {0};
                double *x[3], *x0[3], *v0[3];
                for (int k = 0; k < 3; k++) {
                    r.X[0][k] = calloc(n, sizeof(double)), r.V[k] = calloc(n, sizeof(double));
                    r.F[k] = calloc(n, sizeof(double));
                    x[k] = r.X[0][k], x0[k] = calloc(n, sizeof(double)), v0[k] = calloc(n, sizeof(double));
                }
                r.mask = calloc(n, sizeof(double));
                r.nr = nrows, r.nphi = nphi, r.W = W, r.cur = 0;
                unsigned seed = 3 + c + 100 * l;
                for (size_t k = 0; k < n; k++) {
                    int col = (int)(k % W), real = col >= 1 && col <= nphi;
                    r.mask[k] = real;
                    for (int d = 0; d < 3; d++) {
                        x[d][k] = real ? 10 * urand(&seed) : junk[(k + d) % 5];
                        r.V[d][k] = real ? urand(&seed) : junk[(k + d + 1) % 5];
                        r.F[d][k] = real ? 3 * urand(&seed) : junk[(k + d + 2) % 5];
                    }
                }
                for (int d = 0; d < 3 && copies; d++)
                    fill_rows(x[d], nrows, nphi, W), fill_rows(r.V[d], nrows, nphi, W),
                        fill_rows(r.F[d], nrows, nphi, W);
                for (int d = 0; d < 3; d++) {
                    r.ps[d] = urand(&seed), r.pn[d] = urand(&seed), r.vs[d] = urand(&seed), r.vn[d] = urand(&seed);
                    r.fs[d] = urand(&seed), r.fn[d] = urand(&seed);
                    memcpy(x0[d], x[d], n * sizeof(double)), memcpy(v0[d], r.V[d], n * sizeof(double));
                }
                double a[16], want[16], ps[3], vs[3], pn[3], vn[3];
                memcpy(ps, r.ps, sizeof ps), memcpy(vs, r.vs, sizeof vs), memcpy(pn, r.pn, sizeof pn);
                memcpy(vn, r.vn, sizeof vn);
                for (int k = 0; k < 16; k++) a[k] = want[k] = 0.25 * k;
                const double e1 = 0.99, e2 = 1e-3, h = 1e-2;
                as_kernels()->sweep(&r, 0, nrows, e1, e2, h, a);
                for (int d = 0; d < 3; d++)
                    for (int j = 0; j < nrows; j++)
                        for (int col = 0; col < W; col++) {
                            size_t k = (size_t)j * W + col, rk = (size_t)j * W + (col + nphi - 1) % nphi + 1;
                            double xk, vk;
                            int src = update_want(x0[d], v0[d], r.F[d], nphi, W, j, col, e1, e2, h, &xk, &vk);
                            int (*eq)(double, double) = src >= 1 && src <= nphi ? same_bits : same_junk;
                            good &= eq(x[d][k], xk) && (src != col || eq(r.V[d][k], vk));
                            if (copies)
                                good &= same_bits(x[d][k], x[d][rk]) &&
                                        (col == 0 || col == W - 1 || same_bits(r.V[d][k], r.V[d][rk]));
                            if (col >= 1 && col <= nphi) want[k % 16] += xk * xk + vk * vk;
                        }
                for (int pole = 0; pole < 2; pole++) /* (as as_resident_pole_update: lane 0, after the rows) */
                    for (int d = 0; d < 3; d++) {
                        double *pp = pole ? pn : ps, *pv = pole ? vn : vs, f = pole ? r.fn[d] : r.fs[d];
                        pv[d] = pv[d] * e1 + e2 * f;
                        pp[d] += h * pv[d];
                        want[0] += pp[d] * pp[d] + pv[d] * pv[d];
                    }
                good &= !memcmp(a, want, sizeof a) && !memcmp(ps, r.ps, sizeof ps) && !memcmp(pn, r.pn, sizeof pn);
                tried++;
                for (int k = 0; k < 3; k++) free(r.X[0][k]), free(r.V[k]), free(r.F[k]), free(x0[k]), free(v0[k]);
                free(r.mask);
            }
    }
    as_kernels_force(in_use);
    ok(good && tried >= 18, "the resident update at every level (%d sweeps) with NaN, infinities and overflowing "
                            "values in the ghost columns of x, v and f: the real columns' bits, the ghosts' own (x "
                            "in columns 0 and W - 1 copies), the 16 lanes exactly the real columns' sums, then the "
                            "poles'; with ghosts that are copies, copies",
       tried);
}

/* ---- callbacks other than hooks that write the state ---- */

/* a predicate that writes v at steps divisible by 9 (a trigger is a
 * function of the shell: the run loop syncs before it) and fires on even
 * steps, and a watch that also moves a vertex and kicks another */
static int pred_writer(as_shell *s, void *ud)
{
    if (s->step % 9 == 0) {
        double v[3] = {s->v[15] + 1e-4, s->v[16], s->v[17]};
        as_set_vertex(s, 5, NULL, v);
    }
    return s->step % 2 == 0;
}
static int noop(as_shell *s, void *ud) { return AS_HOOK_CONTINUE; }
static int rule_writer(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    rule(s, c, n, initial, ud);
    double x[3] = {s->x[27] * 1.0001, s->x[28], s->x[29]}, v[3] = {s->v[24] + 1e-3, s->v[25], s->v[26]};
    as_set_vertex(s, 9, x, NULL);
    as_set_vertex(s, 8, NULL, v);
    return AS_HOOK_CONTINUE;
}

static void test_callback_writers(int threads)
{
    for (int kind = 0; kind < 3; kind++) {
        as_shell *a = scene(15, 28, 1), *b = scene(15, 28, threads);
        a->res_off = 1;
        for (as_shell **p = (as_shell *[]){a, b, NULL}; *p; p++) {
            as_trigger *tr = NULL;
            if (kind == 0) { /* a predicate writing v, on a passive run */
                tr = as_trigger_new(AS_TRIG_PREDICATE);
                tr->pred = pred_writer;
                as_add_hook(*p, AS_HOOK_BEFORE_FORCE, tr, noop, NULL, NULL, 0, "pred");
            } else if (kind == 1) { /* a watch's function writing x and v */
                as_add_watch(*p, AS_Q_CURVATURE, 0.11, 1, NULL, rule_writer, NULL, NULL, "rule");
            } else { /* the same watch checked every 4 steps (passive steps between) */
                tr = as_trigger_new(AS_TRIG_EVERY);
                tr->n = 4;
                as_add_watch(*p, AS_Q_CURVATURE, 0.11, 1, tr, rule_writer, NULL, NULL, "rule");
            }
        }
        int rca = run_steps(a, 200), rcb = run_steps(b, 200);
        static const char *what[] = {"a trigger predicate writing v", "a watch's function writing x and v",
                                     "a watch every 4 steps writing x and v"};
        ok(!rca && !rcb && resident_steps_made(b) && same_state(a, b) && !memcmp(a->K, b->K, a->ns * sizeof(double)),
           "%d thread%s: %s, 200 steps: bitwise the AoS path", threads, threads > 1 ? "s" : "", what[kind]);
        as_free(a), as_free(b);
    }
}

/* The runaway bound (s->runaway_length) met to the last bit: the grid
 * step sums x^2 + v^2 in the rows' order, the AoS step in its lanes, and
 * the two differ in rounding. Bisected on the AoS path to the two
 * neighbouring lengths where its verdict flips, the grid must give the
 * same verdicts (on 2 threads, after one step, it said diverged where
 * the AoS path went on). */
static int diverges(double len, int off, int threads, int active, long steps)
{
    as_shell *s = scene(15, 28, threads);
    s->res_off = off;
    s->runaway_length = len;
    if (active) as_add_watch(s, AS_Q_CURVATURE, 0.11, 0, NULL, rule, NULL, NULL, "rule");
    int rc = run_steps(s, steps);
    as_free(s);
    return rc == AS_EDIVERGED;
}

static void test_runaway_bound(void)
{
    for (int threads = 1; threads <= tap_threads(3); threads++)
        for (int active = 0; active <= 1; active++)
            for (long steps = 1; steps <= 3; steps += 2) {
                double lo = 0, hi = 1e3; /* the AoS path: diverged at lo, not at hi */
                while (nextafter(lo, hi) < hi) {
                    double mid = 0.5 * (lo + hi);
                    if (!(mid > lo && mid < hi)) mid = nextafter(lo, hi);
                    if (diverges(mid, 1, threads, active, steps)) lo = mid;
                    else hi = mid;
                }
                int good = diverges(lo, 1, threads, active, steps) && !diverges(hi, 1, threads, active, steps) &&
                           diverges(lo, 0, threads, active, steps) && !diverges(hi, 0, threads, active, steps);
                ok(good, "%d thread%s, %s, %ld step%s: the runaway bound between %.17g and the next double, the AoS verdicts",
                   threads, threads > 1 ? "s" : "", active ? "active" : "passive", steps, steps > 1 ? "s" : "", lo);
            }
}

/* The memory cap reached at the first grid step, where the rows are
 * allocated: the run goes on on the AoS path, bitwise, with no rows; once
 * the cap is lifted the next run has them, and freeing the shell gives
 * their bytes back to the count. */
static void test_memory_cap(void)
{
    for (int active = 0; active <= 1; active++) {
        size_t m00 = as_memory_in_use();
        as_shell *a = scene(15, 28, 1);
        size_t m0 = as_memory_in_use();
        as_shell *b = scene(15, 28, 1);
        a->res_off = 1;
        if (active)
            for (as_shell **p = (as_shell *[]){a, b, NULL}; *p; p++)
                as_add_watch(*p, AS_Q_CURVATURE, 0.11, 0, NULL, rule, NULL, NULL, "rule");
        size_t m1 = as_memory_in_use();
        as_set_memory_cap(m1 + 64); /* the rows need tens of kB */
        int rca = run_steps(a, 150), rcb = run_steps(b, 150);
        int capped = !resident_steps_made(b) && as_memory_in_use() == m1 && same_state(a, b);
        as_set_memory_cap(0);
        rca |= run_steps(a, 150), rcb |= run_steps(b, 150);
        int rows = resident_steps_made(b) && as_memory_in_use() > m1;
        ok(!rca && !rcb && capped && rows && same_state(a, b),
           "%s: the memory cap reached at the rows' allocation: 150 steps on the AoS path, then 150 with the rows once "
           "lifted, bitwise the AoS run",
           active ? "active" : "passive");
        /* (a's watch has counted its bound since m0 was read: freed with a) */
        as_free(b);
        size_t mb = as_memory_in_use();
        as_free(a);
        ok(as_memory_in_use() == m00 && (active || mb == m0),
           "%s: freeing the shells gives the rows' (and the watches' bounds') bytes back (%zu, %zu before them)",
           active ? "active" : "passive", as_memory_in_use(), m00);
    }
}

int main(void)
{
    test_shapes();
    test_active();
    test_update_direct();
    test_update_ghosts();
    for (int t = 1; t <= tap_threads(2); t++)
        test_reader(t), test_writer(t), test_divergence(t), test_active_hooked(t), test_callback_writers(t);
    for (int t = 1; t <= tap_threads(3); t++) test_divergence_edges(t);
    test_before_force();
    test_step_after_run();
    test_memory_cap();
    test_runaway_bound();
    return tap_done();
}
