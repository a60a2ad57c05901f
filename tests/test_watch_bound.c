/* The watches' bound (src/run/watch_bound.c), held to its claim directly:
 * with no vertex farther than the bound's radius from where the watch
 * compared, no spring is on another side of the threshold. The runs of
 * tests/test_watch_bound.lua cannot tell a bound that is too generous by
 * 60 times (a smooth shell moves its vertices together, far from the
 * worst case), so here the vertices move the worst way for the spring
 * nearest its threshold (along the gradient of its curvature, each vertex
 * by the radius), and at random; and the bound must be tight within a
 * stated factor (the same push made larger crosses soon), so that it is
 * not vacuous either. Also the positions' passes on the grid's rows
 * against the same on s->x (resident.c). Prints TAP. */
#include "activeshell.h"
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

static int never(as_shell *s, const as_crossing *c, int n, int initial, void *ud) { return AS_HOOK_CONTINUE; }

static as_watch *watch_of(as_shell *s, long long id)
{
    for (int i = 0; i < s->ncb; i++)
        if (s->cb[i].id == id) return &s->cb[i];
    return NULL;
}

/* a swollen shape, moving, with mixed spring constants; rough 1 adds
 * noise, 2 makes one spring short */
static as_shell *shape(int rough)
{
    as_shell *s = test_globe(15, 28);
    s->pressure = 0.1;
    s->dyn.dt = 1e-2;
    for (int i = 0; i < s->ns; i++) s->K[i] = i % 5 == 0 ? 0.3 : 1.0;
    s->k_version++;
    as_run_def d = {INFINITY, 2500, 0};
    as_run(s, &d, NULL);
    if (rough == 1) {
        unsigned seed = 7;
        for (int i = 0; i < 3 * s->nv; i++) s->x[i] += 0.05 * urand(&seed);
        as_touch_positions(s);
    }
    if (rough == 2) { /* lat spring 100 shortened to a tenth: its neighbours' bounds hang on it */
        double *a = s->x + 3 * s->sa[100], *b = s->x + 3 * s->sb[100];
        for (int c = 0; c < 3; c++) b[c] = a[c] + 0.1 * (b[c] - a[c]);
        as_touch_positions(s);
    }
    return s;
}

static void set_x(as_shell *s, const double *x)
{
    memcpy(s->x, x, 3 * (size_t)s->nv * sizeof *x);
    as_touch_positions(s);
}

static double chi_at(as_shell *s, int k) { return as_quantity(s, AS_Q_CURVATURE)[k]; }

/* the springs whose side of thr differs from the one at side[] */
static int crossed(as_shell *s, const signed char *side, double thr)
{
    const double *q = as_quantity(s, AS_Q_CURVATURE);
    int n = 0;
    for (int i = 0; i < s->ns; i++) n += (q[i] < thr ? -1 : 1) != side[i];
    return n;
}

/* One case: a watch at threshold thr on s as it is. Returns the factor
 * by which the worst push must grow to cross (0 if the bound is empty),
 * and counts failures of the claim into *bad. */
static double one_case(as_shell *s, double thr, int *bad)
{
    int nv = s->nv, ns = s->ns;
    size_t n3 = 3 * (size_t)nv;
    long long id = as_add_watch(s, AS_Q_CURVATURE, thr, 0, NULL, never, NULL, NULL, "t");
    as_watch *w = watch_of(s, id);
    const double *q = as_quantity(s, AS_Q_CURVATURE);
    signed char *side = malloc(ns);
    double *x0 = malloc(n3 * sizeof *x0), *g = malloc(n3 * sizeof *g), *x = malloc(n3 * sizeof *x);
    int kmin = 0;
    for (int i = 0; i < ns; i++) {
        side[i] = q[i] < thr ? -1 : 1;
        if (fabs(q[i] - thr) < fabs(q[kmin] - thr)) kmin = i;
    }
    as_watch_bound_set(s, w, q);
    double r = as_watch_bound_radius(w), factor = 0;
    memcpy(x0, s->x, n3 * sizeof *x0);
    if (r > 0) {
        /* the gradient of the nearest spring's curvature, by central differences */
        double c0 = chi_at(s, kmin), h = 1e-6;
        for (size_t i = 0; i < n3; i++) {
            memcpy(x, x0, n3 * sizeof *x);
            x[i] += h;
            set_x(s, x);
            double cp = chi_at(s, kmin);
            x[i] -= 2 * h;
            set_x(s, x);
            g[i] = (cp - chi_at(s, kmin)) / (2 * h);
        }
        double toward = c0 < thr ? 1 : -1; /* the push moves chi toward thr */
        /* each vertex by 0.999 r along its gradient (the worst first-order
         * push), the rest at random by 0.999 r */
        unsigned seed = 3;
        for (int v = 0; v < nv; v++) {
            double *gv = g + 3 * v, norm = sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
            double d[3] = {urand(&seed), urand(&seed), urand(&seed)};
            if (norm > 0) d[0] = toward * gv[0], d[1] = toward * gv[1], d[2] = toward * gv[2];
            double dn = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            for (int c = 0; c < 3; c++) x[3 * v + c] = x0[3 * v + c] + 0.999 * r * d[c] / dn;
        }
        set_x(s, x);
        if (crossed(s, side, thr)) (*bad)++;
        /* at random, every vertex by 0.999 r */
        for (int rep = 0; rep < 40; rep++) {
            for (int v = 0; v < nv; v++) {
                double d[3] = {urand(&seed), urand(&seed), urand(&seed)};
                double dn = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                for (int c = 0; c < 3; c++) x[3 * v + c] = x0[3 * v + c] + 0.999 * r * d[c] / dn;
            }
            set_x(s, x);
            if (crossed(s, side, thr)) (*bad)++;
        }
        /* the worst push made larger: where does the spring cross? */
        for (double f = 1.5; f <= 4096 && !factor; f *= 1.5) {
            for (int v = 0; v < nv; v++) {
                double *gv = g + 3 * v, norm = sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
                for (int c = 0; c < 3; c++) x[3 * v + c] = x0[3 * v + c] + (norm > 0 ? f * r * toward * gv[c] / norm : 0);
            }
            set_x(s, x);
            if ((chi_at(s, kmin) < thr ? -1 : 1) != side[kmin]) factor = f;
        }
        if (!factor) factor = INFINITY;
    }
    set_x(s, x0);
    as_remove(s, id);
    free(side), free(x0), free(g), free(x);
    return factor;
}

static void test_claim(void)
{
    int cases = 0, empty = 0, bad = 0;
    double worst = 0, best = INFINITY;
    for (int rough = 0; rough < 3; rough++)
        for (int exact = 0; exact < 2; exact++)
            for (int pole = 0; pole < 2; pole++) {
                as_shell *s = shape(rough);
                s->dyn.exact_angle = exact;
                s->dyn.pole = pole ? AS_POLE_RING : AS_POLE_CIRCLE;
                as_touch_positions(s);
                const double *q = as_quantity(s, AS_Q_CURVATURE);
                /* thresholds a little above and below a lat, a long and a polar
                 * spring's curvature, and one in the middle of them all */
                int ks[] = {rough == 2 ? 99 : 100, rough == 2 ? 101 : 500, s->ns - 3};
                double th[7];
                int nt = 0;
                for (int j = 0; j < 3; j++)
                    th[nt++] = q[ks[j]] * (1 + 2e-3), th[nt++] = q[ks[j]] * (1 - 2e-3);
                th[nt++] = 0.5 * (q[100] + q[500]);
                for (int t = 0; t < nt; t++) {
                    double f = one_case(s, th[t], &bad);
                    cases++;
                    if (f == 0) {
                        empty++;
                        continue;
                    }
                    worst = f > worst ? f : worst, best = f < best ? f : best;
                }
                as_free(s);
            }
    ok(bad == 0, "no spring crosses with every vertex within the bound: the worst push and 40 random ones, %d cases (%d failures)",
       cases, bad);
    ok(empty <= cases / 4, "the bound is not empty in %d of %d cases", cases - empty, cases);
    /* The factor is how loose the bound is on these shapes: the push that
     * crosses is 3 to 30 times the radius (the worst tangent turn for each
     * of a spring's three tangents, the halving). A bound 4 times too
     * generous fails the check above; one looser than 50 times would
     * skip less than it could. */
    ok(best > 1 && worst <= 50, "the worst push crosses at %.3g to %.3g times the radius (bound tight within 50x)", best,
       worst);
}

/* A ring turn of theta degrees at the end of lat spring 66 (a 10 x 20
 * globe): its next vertex placed so. */
static as_shell *sharp_turn(double theta)
{
    as_shell *s = test_globe(10, 20);
    int i = 66, nb = 67; /* ring 3's springs 6 and 7: a -> b -> c */
    double *a = s->x + 3 * s->sa[i], *b = s->x + 3 * s->sb[i], *c = s->x + 3 * s->sb[nb];
    double u[3], n[3] = {0, 0, 1}, L = 0, un = 0, nn = 0;
    for (int k = 0; k < 3; k++) u[k] = b[k] - a[k], L += u[k] * u[k];
    L = sqrt(L);
    for (int k = 0; k < 3; k++) u[k] /= L, un += u[k] * n[k];
    for (int k = 0; k < 3; k++) n[k] -= un * u[k], nn += n[k] * n[k];
    double th = theta * M_PI / 180;
    for (int k = 0; k < 3; k++) c[k] = b[k] + L * (cos(th) * u[k] + sin(th) * n[k] / sqrt(nn));
    as_touch_positions(s);
    return s;
}

/* Turns near 180 degrees: there the exact angle's arcsine magnifies the
 * chord's rounding without bound (the adversarial pass's finding: at
 * 179.99999 degrees a push within the old bound flipped a side that had
 * not truly crossed). The bound keeps every turn below 120 degrees, so a
 * shape where some spring's two turns sum to more gets none; below that
 * the claim holds as on smooth shapes. (Moving one ring vertex makes two
 * more turns sharp: a 30 degree turn gives sums up to 97 degrees, a 40
 * degree one 116, 100 degrees 224.) */
static void test_sharp_turns(void)
{
    double thetas[] = {30, 100, 121, 150, 179.99999};
    for (int t = 0; t < 5; t++)
        for (int exact = 0; exact < 2; exact++) {
            as_shell *s = sharp_turn(thetas[t]);
            s->dyn.exact_angle = exact;
            as_touch_positions(s);
            const double *q = as_quantity(s, AS_Q_CURVATURE), *len = as_quantity(s, AS_Q_LENGTH);
            double smax = 0, chi = q[66];
            for (int i = 0; i < s->ns; i++) smax = fmax(smax, 2 * len[i] * q[i]);
            int bad = 0, with = 0;
            for (int sign = -1; sign <= 1; sign += 2) {
                with += one_case(s, chi * (1 + sign * 1e-9), &bad) != 0;
                with += one_case(s, chi * (1 + sign * 1e-3), &bad) != 0;
            }
            int sharp = smax >= 2 * M_PI / 3;
            ok(bad == 0 && (sharp ? with == 0 : with == 4),
               "a %g degree turn (%s angle; turns summing to %.1f degrees at most): %s, no crossing within it", thetas[t],
               exact ? "exact" : "chord", smax * 180 / M_PI, sharp ? "no bound" : "a bound at four thresholds near it");
            as_free(s);
        }
}

/* After a skipped comparison a read of the curvature makes it alone
 * (as_curvature), where the run that compared would read the fused
 * pass's: the two must have the same bits, at every kernel level, on one
 * thread and two, from s->x and from the grid's rows. */
static void test_curvature_alone(void)
{
    const char *levels[] = {"avx512", "avx2", "baseline"};
    const char *in_use = as_kernels()->name;
    for (int l = 0; l < 3; l++) {
        if (as_kernels_force(levels[l])) continue;
        for (int rough = 0; rough < 3; rough++)
            for (int threads = 1; threads <= 2; threads++)
                for (int exact = 0; exact < 2; exact++) {
                    as_shell *s = shape(rough);
                    if (threads > 1 && as_set_threads(s, threads)) break;
                    s->dyn.exact_angle = exact;
                    int ns = s->ns, aos = 0, on_rows = 0;
                    double *alone = malloc(ns * sizeof *alone), *fused = malloc(ns * sizeof *fused);
                    /* on s->x: the AoS fused pass */
                    as_touch_positions(s);
                    as_curvature(s, s->x, exact, alone);
                    as_forces_and_curvature(s, fused);
                    for (int i = 0; i < ns; i++) aos += !memcmp(alone + i, fused + i, sizeof *alone);
                    /* on the rows: a resident step, the fused pass there, then alone at the same positions */
                    s->res_allowed = 1;
                    as_touch_positions(s);
                    int ready = as_resident_ready(s, s->dyn.dt);
                    if (ready) {
                        as_resident_step(s, 0.99, 0.01, s->dyn.dt);
                        ready = as_resident_curvature(s, fused);
                        as_resident_sync(s);
                        as_curvature(s, s->x, exact, alone);
                        for (int i = 0; i < ns; i++) on_rows += !memcmp(alone + i, fused + i, sizeof *alone);
                    }
                    ok(aos == ns && ready && on_rows == ns,
                       "%s, shape %d, %d thread%s, %s angle: the curvature alone = the fused pass's, bitwise (%d, on the rows %d, of %d)",
                       levels[l], rough, threads, threads > 1 ? "s" : "", exact ? "exact" : "chord", aos, on_rows, ns);
                    free(alone), free(fused);
                    as_free(s);
                }
    }
    as_kernels_force(in_use);
}

/* The passes on the rows give what they give on s->x. */
static void test_rows(void)
{
    as_shell *s = shape(0);
    double h = s->dyn.dt;
    s->res_allowed = 1;
    ok(as_resident_ready(s, h), "the rows can step");
    as_resident_step(s, 0.99, 0.01, h);
    double *lr2 = malloc(s->ns * sizeof *lr2), *la2 = malloc(s->ns * sizeof *la2);
    as_positions_spring_len2(s, lr2);
    size_t nr = as_positions_doubles(s);
    double *cr = malloc(nr * sizeof *cr), *ca = malloc(nr * sizeof *ca); /* (the rows take the more) */
    int lr = as_positions_copy(s, cr);
    as_resident_sync(s);
    int ls = as_positions_copy(s, ca); /* synced, untouched: the rows still hold the state */
    as_touch_positions(s);             /* (the same positions, but the rows no longer name them) */
    as_positions_spring_len2(s, la2);
    int la = as_positions_copy(s, ca);
    ok(lr == 1 && ls == 1 && la == 0,
       "a copy of the rows while they hold the state (ahead, or synced and untouched), else of s->x");
    int differ = 0;
    for (int i = 0; i < s->ns; i++) differ += lr2[i] != la2[i] || !(lr2[i] > 0);
    ok(differ == 0, "every spring's length: the same bits on the rows and on s->x (%d differ)", differ);
    as_resident_step(s, 0.99, 0.01, h);
    double mr = as_positions_moved2(s, cr, 1);
    ok(as_positions_moved2(s, ca, 0) == INFINITY && !as_positions_within(s, ca, 0, 1e300),
       "a copy of the other layout: moved infinitely far, never within");
    ok(mr > 0 && as_positions_within(s, cr, 1, mr) && !as_positions_within(s, cr, 1, nextafter(mr, 0)),
       "within the largest move and not within a hair less (rows)");
    as_resident_sync(s);
    double ma = as_positions_moved2(s, ca, 0);
    ok(ma == mr && as_positions_within(s, ca, 0, ma) && !as_positions_within(s, ca, 0, nextafter(ma, 0)),
       "the largest move: the same on the rows and on s->x (%.17g, %.17g)", mr, ma);
    /* a NaN in a row, or in s->x: no move is within any bound */
    as_resident_step(s, 0.99, 0.01, h);
    as_resident *r = s->res;
    double keep = r->X[r->cur][1][r->W + 3];
    r->X[r->cur][1][r->W + 3] = NAN;
    as_positions_spring_len2(s, lr2);
    ok(isnan(as_positions_moved2(s, cr, 1)) && !as_positions_within(s, cr, 1, 1e300) && isnan(lr2[s->globe.nphi + 2]),
       "a NaN on the rows: moved NaN, never within, its springs' lengths NaN");
    r->X[r->cur][1][r->W + 3] = keep;
    as_resident_sync(s);
    s->x[7] = NAN;
    ok(isnan(as_positions_moved2(s, ca, 0)) && !as_positions_within(s, ca, 0, 1e300),
       "a NaN in s->x: moved NaN, never within");
    free(cr), free(ca), free(lr2), free(la2);
    as_free(s);
}

/* The bound's own refusals: a NaN curvature, a margin of zero, another
 * quantity. */
static void test_refusals(void)
{
    as_shell *s = shape(0);
    const double *q = as_quantity(s, AS_Q_CURVATURE);
    long long id = as_add_watch(s, AS_Q_CURVATURE, q[10], 0, NULL, never, NULL, NULL, "t");
    as_watch *w = watch_of(s, id);
    as_watch_bound_set(s, w, q);
    ok(as_watch_bound_radius(w) == 0, "a threshold equal to a spring's curvature: no bound");
    double *nq = malloc(s->ns * sizeof *nq);
    memcpy(nq, q, s->ns * sizeof *nq);
    nq[3] = NAN;
    w->threshold = 0.5 * (q[100] + q[500]);
    as_watch_bound_set(s, w, nq);
    ok(as_watch_bound_radius(w) == 0, "a NaN curvature: no bound");
    as_watch_bound_set(s, w, q);
    ok(as_watch_bound_radius(w) > 0, "the same watch at a finite curvature: a bound");
    s->watch_bound = 0;
    as_watch_bound_set(s, w, q);
    ok(as_watch_bound_radius(w) == 0 && !as_watch_bound_holds(s, w), "s->watch_bound = 0: no bound");
    s->watch_bound = 1;
    as_watch_bound_set(s, w, q);
    s->dyn.exact_angle = !s->dyn.exact_angle;
    ok(!as_watch_bound_holds(s, w), "the angle changed since the comparison: the bound does not hold");
    /* over the memory cap, a new watch makes no bound (and counts what it has) */
    s->dyn.exact_angle = !s->dyn.exact_angle;
    long long id3 = as_add_watch(s, AS_Q_CURVATURE, w->threshold, 0, NULL, never, NULL, NULL, "capped");
    as_watch *w3 = watch_of(s, id3);
    size_t before = as_memory_in_use();
    as_set_memory_cap(before + 64);
    as_watch_bound_set(s, w3, q);
    int capped = as_watch_bound_radius(w3) == 0 && as_memory_in_use() <= before + 64;
    as_set_memory_cap(0);
    as_watch_bound_set(s, w3, q);
    size_t with = as_memory_in_use();
    as_remove(s, id3);
    ok(capped && with > before && as_memory_in_use() == before - (size_t)s->ns, /* the watch's sides go with it */
       "over the memory cap: no bound; under it the bound's arrays are counted (%zu bytes) and given back", with - before);
    /* a loaded checkpoint's watch states: the sides are another run's, so the bound goes */
    {
        void *buf;
        size_t len;
        char err[256];
        as_shell *c = NULL;
        int saved = !as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err) &&
                    !as_load_mem(&c, buf, len, NULL, NULL, err, sizeof err);
        if (saved) {
            /* the same watches in the same order, then a bound made before the states are applied */
            for (int i = 0; i < s->ncb; i++)
                as_add_watch(c, s->cb[i].quantity, s->cb[i].threshold, s->cb[i].initial, NULL, never, NULL, NULL, "w");
            as_watch *cw = &c->cb[0];
            as_watch_bound_set(c, cw, as_quantity(c, AS_Q_CURVATURE));
            double r0 = as_watch_bound_radius(cw);
            int n = as_restore_watches(c, err, sizeof err);
            ok(r0 > 0 && n > 0 && as_watch_bound_radius(cw) == 0, "a loaded checkpoint's watch states drop the bound (%d restored)", n);
            as_free(c);
        } else {
            ok(0, "a checkpoint in memory: %s", err);
        }
        free(buf);
    }
    long long id2 = as_add_watch(s, AS_Q_LENGTH, 1e9, 0, NULL, never, NULL, NULL, "len");
    as_watch *w2 = watch_of(s, id2);
    as_watch_bound_set(s, w2, as_quantity(s, AS_Q_LENGTH));
    ok(as_watch_bound_radius(w2) == 0, "a watch of the length: no bound (only the curvature's is proved)");
    free(nq);
    as_free(s);
}

int main(void)
{
    test_claim();
    test_sharp_turns();
    test_curvature_alone();
    test_rows();
    test_refusals();
    return tap_done();
}
