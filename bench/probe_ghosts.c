/* Probe (issue 16, not part of make bench): what do the ghost columns
 * cost? At nphi = 28 a grid row is 32 wide (grid.c: nphi + 3 rounded up
 * to 8), so an eighth of every row loop is ghosts. The loops of a step at
 * 394 vertices, on rows held in L1, timed over three layouts, alternated
 * in one process, best of each:
 *   pad32  the grid as it is: 14 rings of 32 columns, column c vertex
 *          (c - 1) mod 28, each ring its own ring_row (forces.c);
 *   flat30 one ghost each side (vertex 27, vertices 0..27, vertex 0): rows
 *          of 30, contiguous, each loop one flat loop over all of them
 *          (420 = 52.5 vectors against 56), which needs no fix-up in these
 *          loops (the turns' last column reads column 1's, chi_row);
 *   flat28 no ghosts: 392 = 49 vectors, with the ring's wrap made in the
 *          loops: a lane at column 27 reads its next column from 27 back
 *          (x0n, x1n, the tangents' b), one at column 0 its previous
 *          spring from 27 on, and its previous quadrilateral's B and C
 *          from the wrap quadrilaterals (column 27's), made first in a
 *          pre-pass of 14 quadrilaterals in two vectors;
 *   flat28nofix the same loops without any fix-up (wrong at the wrap): the
 *          bound on what removing the ghosts could save.
 * The loops: "rows", ring_row with pressure (quad_v, the vertex sums, the
 * d + c row handed on); "tans", the ring springs' tangents with their
 * forces (curvature.c, one square root and one division a spring);
 * "layers", the 13 inner layers' tangents (rows a ring apart, no wrap).
 * flat28's and flat30's forces are checked bitwise against pad32's.
 *   gcc -O3 -march=x86-64-v4 -ffp-contract=off -fno-math-errno -Isrc/core \
 *       bench/probe_ghosts.c -o /tmp/probe_ghosts -lm && /tmp/probe_ghosts 8
 * The argument is the number of alternations (best of them is printed,
 * with the spread). Prints ns per call and cycles per vector of 8
 * columns at the 3.375 GHz that the measured FMA peak implies.
 */
#define AS_LEVEL 4
#include "quad_v.h"
#include "simd.h"
#include <immintrin.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NPHI 28
#define NR 15 /* rings in the rows; ring_row runs on the first 14 (quads to the next) */
#define NQ (NR - 1)
#define CAP (NR * 32 + 64)
#define A64 __attribute__((aligned(64)))

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* one layout's rows; every array has 32 doubles of slack before it */
typedef struct {
    int W, n;                                          /* row width, NQ * W (the loops' length) */
    double X[3][CAP + 32] A64, S[3][CAP + 32] A64;     /* positions; ring spring forces */
    double Lr[3][CAP + 32] A64;                        /* layer forces: below ring j at j W, above at (j+1) W */
    double Q[3][CAP + 32] A64, F[3][CAP + 32] A64;     /* flat d + c rows; forces */
    double T[4][CAP + 32] A64, SS[3][CAP + 32] A64;    /* tangents, 1/L; their spring forces */
    double U[4][CAP + 32] A64, LS[3][CAP + 32] A64;    /* layer tangents, layer forces */
    double K[CAP + 32] A64, L0[CAP + 32] A64;
    double Bw[3][CAP + 32] A64, Cw[3][CAP + 32] A64;   /* flat28: the wrap quads' B, C at each ring's column 0 */
    double first[CAP + 32] A64, last[CAP + 32] A64;    /* flat28: all-ones bits at columns 0 and 27 */
    unsigned char hasf[CAP / 8 + 8], hasl[CAP / 8 + 8]; /* flat28: vector o / 8 has a column 0, a column 27 */
} layout;
#define OFF 32
#define P(a) ((a) + OFF)

static layout pad32, flat30, flat28;

/* vertex k of ring j */
static void vert(int j, int k, double x[3])
{
    double th = 0.2 + 0.18 * j, ph = 2 * M_PI * k / NPHI;
    x[0] = (1 + 0.01 * sin(3 * j + k)) * sin(th) * cos(ph);
    x[1] = (1 + 0.01 * cos(2 * j + k)) * sin(th) * sin(ph);
    x[2] = cos(th);
}
static double spring_val(int j, int k, int c) { return sin(0.1 * (j * NPHI + k) + c); }
static double layer_val(int i, int k, int c) { return cos(0.13 * (i * NPHI + k) + c); }

/* column c of a row of width W holds vertex col_vertex(c, W) */
static int col_vertex(int c, int W)
{
    if (W == NPHI) return c;
    return (c - 1 + NPHI) % NPHI;
}

static void fill(layout *g, int W)
{
    memset(g, 0, sizeof *g);
    g->W = W, g->n = NQ * W;
    for (int j = 0; j < NR; j++)
        for (int c = 0; c < W; c++) {
            int k = col_vertex(c, W), o = j * W + c;
            double x[3];
            vert(j, k, x);
            for (int i = 0; i < 3; i++) {
                P(g->X[i])[o] = x[i];
                P(g->S[i])[o] = spring_val(j, k, i);
                P(g->Lr[i])[o] = layer_val(j, k, i);
            }
            P(g->K)[o] = 1 + 0.1 * k, P(g->L0)[o] = 0.1;
            P(g->first)[o] = W == NPHI && c == 0 ? 1 : 0;
            P(g->last)[o] = W == NPHI && c == NPHI - 1 ? 1 : 0;
        }
    for (int o = 0; o < NR * W; o++) {
        g->hasf[o / AS_VW] |= W == NPHI && o % W == 0;
        g->hasl[o / AS_VW] |= W == NPHI && o % W == NPHI - 1;
    }
    for (int o = 0; o < NR * W; o++) { /* as bit masks */
        long long m1 = P(g->first)[o] != 0 ? -1LL : 0, m2 = P(g->last)[o] != 0 ? -1LL : 0;
        memcpy(&P(g->first)[o], &m1, 8), memcpy(&P(g->last)[o], &m2, 8);
    }
}

AS_VINLINE as_vd sel(as_vd m, as_vd a, as_vd b) /* a where m's bits are set, else b */
{
    return (as_vd)(((as_vi)m & (as_vi)a) | (~(as_vi)m & (as_vi)b));
}

AS_VINLINE as_vd spring_part(as_vd sk, as_vd sk1, as_vd lk, as_vd lkW) { return ((0.0 + (sk - sk1)) - lk) + lkW; }

/* one step of ring_row (forces.c, emit, below, above) at columns o.. of
 * flat rows of width W; fix: flat28's wrap */
AS_VINLINE void row_v2(layout *g, int W, int fixl, int fix, double hp, int o, as_vd sp[3], as_vd bp[3], as_vd cp[3])
{
    as_vd A[3], B[3], C[3], D[3], x0[3], x1[3], x0n[3], x1n[3];
    as_vd mf = fix ? as_vload(P(g->first) + o) : (as_vd){0}, ml = fixl ? as_vload(P(g->last) + o) : (as_vd){0};
    for (int i = 0; i < 3; i++) {
        const double *X = P(g->X[i]);
        x0[i] = as_vload(X + o), x1[i] = as_vload(X + o + W);
        x0n[i] = as_vnext(x0[i], as_vload(X + o + AS_VW)), x1n[i] = as_vnext(x1[i], as_vload(X + o + W + AS_VW));
        if (fixl) x0n[i] = sel(ml, as_vload(X + o + 1 - NPHI), x0n[i]), x1n[i] = sel(ml, as_vload(X + o + W + 1 - NPHI), x1n[i]);
    }
    quad_v(x0, x0n, x1, x1n, hp, A, B, C, D);
    for (int i = 0; i < 3; i++) {
        as_vd sk = as_vload(P(g->S[i]) + o), s1 = as_vprev(sp[i], sk), b1 = as_vprev(bp[i], B[i]),
              c1 = as_vprev(cp[i], C[i]);
        if (fix)
            s1 = sel(mf, as_vload(P(g->S[i]) + o + NPHI - 1), s1), b1 = sel(mf, as_vload(P(g->Bw[i]) + o), b1),
            c1 = sel(mf, as_vload(P(g->Cw[i]) + o), c1);
        as_vd f = spring_part(sk, s1, as_vload(P(g->Lr[i]) + o), as_vload(P(g->Lr[i]) + o + W));
        sp[i] = sk;
        f = f + as_vload(P(g->Q[i]) + o);
        f = f + (A[i] + b1);
        as_vstore(P(g->F[i]) + o, f);
        as_vstore(P(g->Q[i]) + o + W, D[i] + c1);
        bp[i] = B[i], cp[i] = C[i];
    }
}

AS_VINLINE void row_v(layout *g, int W, int fix, double hp, int o, as_vd sp[3], as_vd bp[3], as_vd cp[3])
{
    row_v2(g, W, fix, fix, hp, o, sp, bp, cp);
}

/* pad32: ring by ring, as forces.c (the d + c rows flat here too, so that
 * all layouts read the same row below) */
__attribute__((noinline)) static void rows_pad(layout *g, double hp)
{
    for (int j = 0; j < NQ; j++) {
        const as_vd z = {0};
        as_vd sp[3] = {z, z, z}, bp[3] = {z, z, z}, cp[3] = {z, z, z};
        for (int k = 0; k < g->W; k += AS_VW) row_v(g, g->W, 0, hp, j * g->W + k, sp, bp, cp);
    }
}

/* the wrap quads (column 27 to column 0 of each ring) in two vectors */
AS_VINLINE void wrap_quads(layout *g, double hp)
{
    for (int v = 0; v < NQ; v += AS_VW) {
        double t[4][3][AS_VW] A64;
        for (int l = 0; l < AS_VW; l++) {
            int j = v + l < NQ ? v + l : NQ - 1, o = j * NPHI;
            for (int i = 0; i < 3; i++) {
                const double *X = P(g->X[i]);
                t[0][i][l] = X[o + NPHI - 1], t[1][i][l] = X[o], t[2][i][l] = X[o + 2 * NPHI - 1],
                t[3][i][l] = X[o + NPHI];
            }
        }
        as_vd x0[3], x0n[3], x1[3], x1n[3], A[3], B[3], C[3], D[3];
        for (int i = 0; i < 3; i++)
            x0[i] = as_vload(t[0][i]), x0n[i] = as_vload(t[1][i]), x1[i] = as_vload(t[2][i]),
            x1n[i] = as_vload(t[3][i]);
        quad_v(x0, x0n, x1, x1n, hp, A, B, C, D);
        for (int l = 0; l < AS_VW && v + l < NQ; l++)
            for (int i = 0; i < 3; i++) P(g->Bw[i])[(v + l) * NPHI] = B[i][l], P(g->Cw[i])[(v + l) * NPHI] = C[i][l];
    }
}

__attribute__((noinline)) static void rows_flat(layout *g, double hp)
{
    const as_vd z = {0};
    as_vd sp[3] = {z, z, z}, bp[3] = {z, z, z}, cp[3] = {z, z, z};
    for (int o = 0; o < g->n; o += AS_VW) row_v(g, g->W, 0, hp, o, sp, bp, cp);
}

/* the fix-ups only on the vectors that hold a wrap column */
__attribute__((noinline)) static void rows_flat28br(layout *g, double hp)
{
    wrap_quads(g, hp);
    const as_vd z = {0};
    as_vd sp[3] = {z, z, z}, bp[3] = {z, z, z}, cp[3] = {z, z, z};
    for (int o = 0; o < g->n; o += AS_VW) {
        int f = g->hasf[o / AS_VW], l = g->hasl[o / AS_VW];
        if (f && l) row_v2(g, NPHI, 1, 1, hp, o, sp, bp, cp);
        else if (f) row_v2(g, NPHI, 0, 1, hp, o, sp, bp, cp);
        else if (l) row_v2(g, NPHI, 1, 0, hp, o, sp, bp, cp);
        else row_v2(g, NPHI, 0, 0, hp, o, sp, bp, cp);
    }
}

__attribute__((noinline)) static void wrap_only(layout *g, double hp) { wrap_quads(g, hp); }

__attribute__((noinline)) static void rows_flat28(layout *g, double hp)
{
    wrap_quads(g, hp);
    const as_vd z = {0};
    as_vd sp[3] = {z, z, z}, bp[3] = {z, z, z}, cp[3] = {z, z, z};
    for (int o = 0; o < g->n; o += AS_VW) row_v(g, NPHI, 1, hp, o, sp, bp, cp);
}

/* tangents and forces of segments a -> b (curvature.c, tangents); fix: b
 * of a column 27 from 27 back */
AS_VINLINE void tan_v(layout *g, const double *const a[3], const double *const b[3], double *const t[4],
                      double *const s[3], int fix, int o)
{
    as_vd d[3];
    as_vd ml = fix ? as_vload(P(g->last) + o) : (as_vd){0};
    for (int i = 0; i < 3; i++) {
        as_vd bv = as_vload(b[i] + o);
        if (fix) bv = sel(ml, as_vload(b[i] + o - NPHI), bv);
        d[i] = bv - as_vload(a[i] + o);
    }
    as_vd q = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    as_vd Lv = (as_vd)_mm512_sqrt_pd((__m512d)q), inv = 1.0 / Lv;
    as_vstore(t[3] + o, inv);
    as_vd e = Lv - as_vload(P(g->L0) + o), c = as_vload(P(g->K) + o) * e * e * e;
    for (int i = 0; i < 3; i++) {
        as_vd ti = d[i] * inv;
        as_vstore(t[i] + o, ti);
        as_vstore(s[i] + o, c * ti);
    }
}

__attribute__((noinline)) static void tans(layout *g, int fix)
{
    const double *a[3] = {P(g->X[0]), P(g->X[1]), P(g->X[2])}, *b[3] = {a[0] + 1, a[1] + 1, a[2] + 1};
    double *t[4] = {P(g->T[0]), P(g->T[1]), P(g->T[2]), P(g->T[3])}, *s[3] = {P(g->SS[0]), P(g->SS[1]), P(g->SS[2])};
    if (fix)
        for (int o = 0; o < g->n; o += AS_VW) tan_v(g, a, b, t, s, 1, o);
    else
        for (int o = 0; o < g->n; o += AS_VW) tan_v(g, a, b, t, s, 0, o);
}

/* the 13 inner layers: ring i - 1 to ring i, i = 1..13 */
__attribute__((noinline)) static void layers(layout *g)
{
    int W = g->W, n = (NQ - 1) * W;
    const double *a[3] = {P(g->X[0]), P(g->X[1]), P(g->X[2])}, *b[3] = {a[0] + W, a[1] + W, a[2] + W};
    double *t[4] = {P(g->U[0]), P(g->U[1]), P(g->U[2]), P(g->U[3])}, *s[3] = {P(g->LS[0]), P(g->LS[1]), P(g->LS[2])};
    for (int o = 0; o < n; o += AS_VW) tan_v(g, a, b, t, s, 0, o);
}

/* the rational part of fdlibm's asin (internal.h, as_asin_ratio) */
static inline double asin_ratio(double z)
{
    static const double p0 = 1.66666666666666657415e-01, p1 = -3.25565818622400915405e-01,
                        p2 = 2.01212532134862925881e-01, p3 = -4.00555345006794114027e-02,
                        p4 = 7.91534994289814532176e-04, p5 = 3.47933107596021167570e-05,
                        q1 = -2.40339491173441421878e+00, q2 = 2.02094576023350569471e+00,
                        q3 = -6.88283971605453293030e-01, q4 = 7.70381505559019352791e-02;
    return z * (p0 + z * (p1 + z * (p2 + z * (p3 + z * (p4 + z * p5))))) /
           (1 + z * (q1 + z * (q2 + z * (q3 + z * q4))));
}

/* the ring turns on the tangent rows (curvature.c, turns and
 * as_exact_turns: the chord's square root, the asin's division), in one
 * auto-vectorised loop as there; wrong at flat28's wrap (no fix: a bound) */
__attribute__((noinline)) static void turns(layout *g)
{
    int n = g->n - 1;
    const double *restrict ax = P(g->T[0]), *restrict ay = P(g->T[1]), *restrict az = P(g->T[2]);
    double *restrict th = P(g->U[3]) + 1;
#pragma GCC ivdep
    for (int k = 0; k < n; k++) {
        double dx = ax[k + 1] - ax[k], dy = ay[k + 1] - ay[k], dz = az[k + 1] - az[k];
        double h = 0.5 * sqrt(dx * dx + dy * dy + dz * dz);
        th[k] = 2 * (h + h * asin_ratio(h * h));
    }
}

/* the resident update (update.h: v = v e1 + e2 f, x += h v, three planes)
 * over the rows, then the ghost columns refilled (none in flat28) */
__attribute__((noinline)) static void update(layout *g)
{
    int n = g->n, W = g->W;
    for (int i = 0; i < 3; i++) {
        double *restrict x = P(g->SS[i]), *restrict v = P(g->LS[i]);
        const double *restrict f = P(g->F[i]);
        for (int o = 0; o < n; o += AS_VW) {
            as_vd vk = as_vload(v + o) * 0.99 + 1e-3 * as_vload(f + o);
            as_vstore(v + o, vk), as_vstore(x + o, as_vload(x + o) + 1e-3 * vk);
        }
        if (W != NPHI)
            for (int j = 0; j < NQ; j++) {
                double *rx = x + j * W, *rv = v + j * W;
                rx[0] = rx[NPHI], rv[0] = rv[NPHI];
                for (int c = NPHI + 1; c < W; c++) rx[c] = rx[c - NPHI], rv[c] = rv[c - NPHI];
            }
    }
}

/* column of vertex k of ring j in layout g */
static int at(const layout *g, int j, int k) { return j * g->W + (g->W == NPHI ? k : k + 1); }

static int same(double a, double b) { return !memcmp(&a, &b, sizeof a); }

/* flat28's and flat30's forces, d rows, tangents, against pad32's */
static int check(const layout *g, const char *name)
{
    int bad = 0;
    for (int j = 0; j < NQ; j++)
        for (int k = 0; k < NPHI; k++)
            for (int i = 0; i < 3; i++) {
                int p = at(&pad32, j, k), q = at(g, j, k);
                bad += !same(P(pad32.F[i])[p], P(g->F[i])[q]);
                bad += !same(P(pad32.Q[i])[p + pad32.W], P(g->Q[i])[q + g->W]);
                bad += !same(P(pad32.T[i])[p], P(g->T[i])[q]) + !same(P(pad32.SS[i])[p], P(g->SS[i])[q]);
                if (j < NQ - 1) bad += !same(P(pad32.LS[i])[p], P(g->LS[i])[q]);
            }
    printf("%s against pad32: %s (%d values differ)\n", name, bad ? "DIFFER" : "bitwise equal", bad);
    return bad;
}

enum { ROWS, TANS, LAYERS, TURNS, UPDATE, NLOOP };
static const char *loop_name[NLOOP] = {"rows", "tans", "layers", "turns", "update"};
enum { PAD32, FLAT30, FLAT28, FLAT28BR, NOFIX, NVAR };
static const char *vname[NVAR] = {"pad32", "flat30", "flat28", "flat28br", "flat28nofix"};
static layout *vg[NVAR] = {&pad32, &flat30, &flat28, &flat28, &flat28};

static void run_rows(int v)
{
    if (v == PAD32) rows_pad(vg[v], 0.1);
    else if (v == FLAT30 || v == NOFIX) rows_flat(vg[v], 0.1);
    else if (v == FLAT28) rows_flat28(vg[v], 0.1);
    else rows_flat28br(vg[v], 0.1);
}

static double timed(int loop, int v, int reps)
{
    double t0 = now();
    for (int r = 0; r < reps; r++) {
        if (loop == ROWS) run_rows(v);
        else if (loop == TANS) tans(vg[v], v == FLAT28 || v == FLAT28BR);
        else if (loop == LAYERS) layers(vg[v]);
        else if (loop == TURNS) turns(vg[v]);
        else update(vg[v]);
    }
    return (now() - t0) / reps * 1e9;
}

int main(int argc, char **argv)
{
    int alts = argc > 1 ? atoi(argv[1]) : 8, reps = argc > 2 ? atoi(argv[2]) : 20000;
    fill(&pad32, 32), fill(&flat30, 30), fill(&flat28, NPHI);
    int bad = 0;
    /* one call of each, then the check */
    for (int v = PAD32; v <= FLAT28BR; v++) {
        layout *g = vg[v];
        for (int c = 0; c < 3; c++) memset(g->Q[c], 0, sizeof g->Q[c]), memset(g->F[c], 0, sizeof g->F[c]);
        run_rows(v), tans(g, v >= FLAT28), layers(g);
        if (v > PAD32) bad += check(g, vname[v]);
    }
    double best[NVAR][NLOOP], worst[NVAR][NLOOP], wbest = INFINITY;
    for (int v = 0; v < NVAR; v++)
        for (int l = 0; l < NLOOP; l++) best[v][l] = INFINITY, worst[v][l] = 0;
    for (int a = 0; a < alts; a++) {
        for (int l = 0; l < NLOOP; l++)
            for (int v = 0; v < NVAR; v++) {
                if (l >= LAYERS && v >= FLAT28BR) continue; /* no fix made: flat28's */
                double t = timed(l, v, reps);
                best[v][l] = fmin(best[v][l], t), worst[v][l] = fmax(worst[v][l], t);
            }
        double t0 = now();
        for (int r = 0; r < reps; r++) wrap_only(&flat28, 0.1);
        wbest = fmin(wbest, (now() - t0) / reps * 1e9);
    }
    for (int v = FLAT28BR; v < NVAR; v++)
        for (int l = LAYERS; l < NLOOP; l++) best[v][l] = best[FLAT28][l], worst[v][l] = worst[FLAT28][l];
    printf("%d alternations of %d calls; ns per call, best (worst of the alternations),\n", alts, reps);
    printf("%-12s", "layout");
    for (int l = 0; l < NLOOP; l++) printf(" | %6s ns (worst) /pad32", loop_name[l]);
    printf(" | sum ns  /pad32\n");
    for (int v = 0; v < NVAR; v++) {
        double sum = 0, sum0 = 0;
        printf("%-12s", vname[v]);
        for (int l = 0; l < NLOOP; l++) {
            printf(" | %9.1f (%5.0f) %6.3f", best[v][l], worst[v][l], best[v][l] / best[0][l]);
            sum += best[v][l], sum0 += best[0][l];
        }
        printf(" | %6.1f %7.3f\n", sum, sum / sum0);
    }
    printf("flat28's pre-pass of wrap quadrilaterals alone: %.1f ns\n", wbest);
    printf("pad32 cycles per vector at 3.375 GHz: rows %.1f, tans %.1f, turns %.1f (56 vectors), layers %.1f (52)\n",
           best[0][ROWS] * 3.375 / 56, best[0][TANS] * 3.375 / 56, best[0][TURNS] * 3.375 / 56,
           best[0][LAYERS] * 3.375 / 52);
    return bad != 0;
}
