/* Spring curvature along the closed loops of the network (paper,
 * "Active Forces"): chi_i = (theta_i + theta_{i+1}) / (2 l_i), theta the
 * angle between spring i's tangent and its neighbour's along the loop:
 * by default the exact angle (the paper's final equation), computed as
 * 2 asin(c / 2) from the chord c = |t_i - t_{i-1}|; with angle "chord",
 * c = sqrt(2 (1 - cos theta)) itself, the formula the paper approximates. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stddef.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#define R restrict
/* the loops below touch distinct rows; tell the vectoriser so */
#define EACH_K _Pragma("GCC ivdep") for

/* Fast curvature on the grid layout. Along a ring, theta at vertex k is
 * the turn between the tangents of springs k-1 and k. Along a great circle
 * the turn at an inner vertex is the same whichever way the circle is run,
 * so every meridian is treated alike, south to north; at a pole the circle
 * turns from meridian k + nphi/2 (arriving) to meridian k (leaving), which
 * is |u_k + u_{k+nphi/2}| for the south-to-north tangents u. */
/* asin(x) for 0 <= x <= 1, branch-free so that it vectorises: the rational
 * approximation of fdlibm's e_asin.c (relative error ~1e-16), with the
 * reduction asin(x) = pi/2 - 2 asin(sqrt((1 - x)/2)) above 1/2. */
static inline double asin_unit(double x)
{
    static const double p0 = 1.66666666666666657415e-01, p1 = -3.25565818622400915405e-01,
                        p2 = 2.01212532134862925881e-01, p3 = -4.00555345006794114027e-02,
                        p4 = 7.91534994289814532176e-04, p5 = 3.47933107596021167570e-05,
                        q1 = -2.40339491173441421878e+00, q2 = 2.02094576023350569471e+00,
                        q3 = -6.88283971605453293030e-01, q4 = 7.70381505559019352791e-02;
    int big = x > 0.5;
    double z = big ? 0.5 * (1 - x) : x * x;
    double y = big ? sqrt(z) : x;
    double r = z * (p0 + z * (p1 + z * (p2 + z * (p3 + z * (p4 + z * p5))))) /
               (1 + z * (q1 + z * (q2 + z * (q3 + z * q4))));
    double a = y + y * r;
    return big ? M_PI_2 - 2 * a : a;
}

/* asin_unit for 0 <= x <= 1/2, where it needs no square root. */
static inline double asin_small(double x)
{
    static const double p0 = 1.66666666666666657415e-01, p1 = -3.25565818622400915405e-01,
                        p2 = 2.01212532134862925881e-01, p3 = -4.00555345006794114027e-02,
                        p4 = 7.91534994289814532176e-04, p5 = 3.47933107596021167570e-05,
                        q1 = -2.40339491173441421878e+00, q2 = 2.02094576023350569471e+00,
                        q3 = -6.88283971605453293030e-01, q4 = 7.70381505559019352791e-02;
    double z = x * x;
    double r = z * (p0 + z * (p1 + z * (p2 + z * (p3 + z * (p4 + z * p5))))) /
               (1 + z * (q1 + z * (q2 + z * (q3 + z * q4))));
    return x + x * r;
}

/* Turn angles th[k] between unit tangents a[k] and b[k] (b negated when
 * sb = -1). The chord c = |b - a| = sqrt(2 (1 - cos theta)) is the paper's
 * formula; the exact angle is 2 asin(c / 2), which unlike acos(a . b)
 * keeps full precision for the small angles of a smooth shell. */
static void turns(int n, int exact, const double *R ax, const double *R ay, const double *R az,
                  const double *R bx, const double *R by, const double *R bz, double sb, double *R th)
{
    int big = 0; /* a turn above 60 degrees in this row (chord above 1) */
    EACH_K (int k = 0; k < n; k++) {
        double dx = sb * bx[k] - ax[k], dy = sb * by[k] - ay[k], dz = sb * bz[k] - az[k];
        double c = sqrt(dx * dx + dy * dy + dz * dz);
        th[k] = c;
        big |= c > 1;
    }
    if (!exact) return;
    /* the reduction's square root only where the row needs it (never on a
     * smooth shell): the same value either way */
    if (big)
        EACH_K (int k = 0; k < n; k++) {
            double h = 0.5 * th[k];
            th[k] = 2 * asin_unit(h < 1 ? h : 1);
        }
    else
        EACH_K (int k = 0; k < n; k++) th[k] = 2 * asin_small(0.5 * th[k]);
}

/* Unit tangents, lengths and 1/lengths of the segments a[k] -> b[k]: one
 * square root and one division per spring, reused by the force and chi. */
static void tangents(int n, const double *R ax, const double *R ay, const double *R az, const double *R bx,
                     const double *R by, const double *R bz, double *R tx, double *R ty, double *R tz, double *R tl,
                     double *R ti)
{
    EACH_K (int k = 0; k < n; k++) {
        double dx = bx[k] - ax[k], dy = by[k] - ay[k], dz = bz[k] - az[k];
        double L = sqrt(dx * dx + dy * dy + dz * dz), inv = 1 / L;
        tl[k] = L, ti[k] = inv, tx[k] = dx * inv, ty[k] = dy * inv, tz[k] = dz * inv;
    }
}

static void fill(int n, double v, double *R out)
{
    for (int k = 0; k < n; k++) out[k] = v;
}

/* Ring j: unit tangents and lengths of its springs into the grid, and the
 * curvature of its springs into chi. The tangent of spring k joins vertex
 * k to k+1 (ghost column); it is stored at column k of rx..rL. Uses
 * g->tmp[1]. */
static void ring_curvature(const as_grid *g, int j, int exact, double *chi)
{
    int nphi = g->nphi, W = g->W;
    double *th = g->tmp[1];
    size_t o = (size_t)j * W;
    const double *X = g->X + o, *Y = g->Y + o, *Z = g->Z + o;
    double *rx = g->rx + o, *ry = g->ry + o, *rz = g->rz + o, *rL = g->rL + o, *rI = g->rI + o;
    tangents(nphi, X, Y, Z, X + 1, Y + 1, Z + 1, rx, ry, rz, rL, rI);
    /* th[k]: turn at vertex k, between springs k-1 and k (spring -1 is
     * spring nphi-1), read in place */
    turns(nphi - 1, exact, rx, ry, rz, rx + 1, ry + 1, rz + 1, 1, th + 1);
    turns(1, exact, rx + nphi - 1, ry + nphi - 1, rz + nphi - 1, rx, ry, rz, 1, th);
    th[nphi] = th[0];
    double *R c = chi + (size_t)j * nphi;
    const double *R tir = rI, *R thr = th;
    EACH_K (int k = 0; k < nphi; k++) c[k] = (thr[k] + thr[k + 1]) * (0.5 * tir[k]);
}

/* Meridian layer i (south to north) joins ring i-1, or the south pole, to
 * ring i, or the north pole: its unit tangents and lengths into the grid.
 * Uses g->tmp[2]. */
static void layer_tangents(const as_shell *s, const as_grid *g, const double *x, int i)
{
    int nr = g->nr, nphi = g->nphi, W = g->W;
    double *px = g->tmp[2], *py = px + W, *pz = py + W;
    const double *ax, *ay, *az, *bx, *by, *bz;
    if (i == 0 || i == nr) {
        const double *P = x + 3 * (i == 0 ? s->south : s->north);
        fill(nphi, P[0], px), fill(nphi, P[1], py), fill(nphi, P[2], pz);
    }
    if (i == 0) ax = px, ay = py, az = pz;
    else ax = g->X + (size_t)(i - 1) * W, ay = g->Y + (size_t)(i - 1) * W, az = g->Z + (size_t)(i - 1) * W;
    if (i == nr) bx = px, by = py, bz = pz;
    else bx = g->X + (size_t)i * W, by = g->Y + (size_t)i * W, bz = g->Z + (size_t)i * W;
    size_t o = (size_t)i * nphi;
    tangents(nphi, ax, ay, az, bx, by, bz, g->ux + o, g->uy + o, g->uz + o, g->uL + o, g->uI + o);
}

/* Turn at the pole of great circle k: from -u[k+h] to u[k] (south), from
 * u[k] to -u[k+h] (north), i.e. |u[k] + u[k+h]| both ways. */
static void pole_turns(const as_shell *s, const as_grid *g, int exact, double *pole_s, double *pole_n)
{
    int nphi = g->nphi, h = nphi / 2;
    const double *ux = g->ux, *uy = g->uy, *uz = g->uz;
    size_t t = (size_t)(s->globe.ntheta - 1) * nphi;
    for (int half = 0; half < 2; half++) {
        int k0 = half ? h : 0, o0 = half ? 0 : h;
        turns(h, exact, ux + o0, uy + o0, uz + o0, ux + k0, uy + k0, uz + k0, -1, pole_s + k0);
        turns(h, exact, ux + t + o0, uy + t + o0, uz + t + o0, ux + t + k0, uy + t + k0, uz + t + k0, -1, pole_n + k0);
    }
}

/* Turn at the vertices of ring i, between meridian layers i and i+1. */
static void ring_turns(const as_grid *g, int i, int exact, double *th)
{
    size_t o = (size_t)i * g->nphi, n = g->nphi;
    turns(g->nphi, exact, g->ux + o, g->uy + o, g->uz + o, g->ux + o + n, g->uy + o + n, g->uz + o + n, 1, th);
}

/* Curvature of the springs of layer i from the turns at both ends. */
static void layer_curvature(const as_shell *s, const as_grid *g, int i, const double *R below,
                            const double *R above, double *chi)
{
    int nphi = g->nphi;
    size_t o = (size_t)i * nphi;
    const double *R I = g->uI + o;
    double *R c = chi + (size_t)g->nr * nphi + o;
    EACH_K (int k = 0; k < nphi; k++) c[k] = (below[k] + above[k]) * (0.5 * I[k]);
    (void)s;
}

/* Curvature of the springs of block [r0, r1) of rings (forces.c): its
 * rings, and the meridian layers r0..r1-1 (with layer nr, ending at the
 * north pole, in the last block). The rings' positions must be in the grid,
 * and those of the next block's first ring. The barrier waits for the
 * neighbouring blocks' tangents; outside a parallel region it does nothing.
 * Every value is computed alike in any block, so chi is bitwise the same
 * for any number of threads. */
void AS_K(as_grid_curvature_rows)(as_shell *s, const as_grid *g, const double *x, int exact, double *chi, int r0,
                                  int r1)
{
    int nr = g->nr, nth = s->globe.ntheta, l1 = r1 == nr ? nth : r1;
    if (r0 < r1) {
        for (int j = r0; j < r1; j++) ring_curvature(g, j, exact, chi);
        for (int i = r0; i < l1; i++) layer_tangents(s, g, x, i);
    }
#pragma omp barrier
    if (r0 >= r1) return;
    double *buf[2] = {g->tmp[3], g->tmp[4]}, *pole_s = g->tmp[5], *pole_n = g->tmp[6];
    if (r0 == 0 || l1 == nth) pole_turns(s, g, exact, pole_s, pole_n);
    int w = 0;
    const double *below = pole_s;
    if (r0 > 0) {
        ring_turns(g, r0 - 1, exact, buf[w]);
        below = buf[w], w ^= 1;
    }
    for (int i = r0; i < l1; i++) {
        const double *above = pole_n;
        if (i < nth - 1) {
            ring_turns(g, i, exact, buf[w]);
            above = buf[w], w ^= 1; /* this layer's upper turns are the next one's lower */
        }
        layer_curvature(s, g, i, below, above, chi);
        below = above;
    }
}

/* Curvature at x of block [r0, r1): its rings packed into the grid, then
 * as_grid_curvature_rows once the neighbouring block has packed its own.
 * Built once per kernel level. */
void AS_K(as_curvature_block)(as_shell *s, const as_grid *g, const double *x, int exact, double *chi, int r0, int r1)
{
    for (int j = r0; j < r1; j++) as_grid_pack_row(g, x, j);
#pragma omp barrier
    AS_K(as_grid_curvature_rows)(s, g, x, exact, chi, r0, r1);
}

/* The rest is built once (level 1) and calls the chosen level's kernels. */
#if AS_LEVEL == 1
void as_curvature(as_shell *s, const double *x, int exact, double *chi)
{
    as_curv_fn curvature_block = as_kernels()->curv;
    as_grid g;
    as_grid_map(s, &g);
    if (s->threads <= 1) {
        curvature_block(s, &g, x, exact, chi, 0, g.nr);
        return;
    }
#ifdef _OPENMP
#pragma omp parallel num_threads(s->threads)
    {
        int r0, r1;
        as_thread_block(g.nr, omp_get_thread_num(), omp_get_num_threads(), &r0, &r1);
        as_grid t = as_thread_grid(s, &g, omp_get_thread_num());
        curvature_block(s, &t, x, exact, chi, r0, r1);
    }
#endif
}
#endif
