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

/* Fast curvature on the grid layout. Along a ring, theta at vertex k is
 * the turn between the tangents of springs k-1 and k. Along a great circle
 * the turn at an inner vertex is the same whichever way the circle is run,
 * so every meridian is treated alike, south to north; at a pole the circle
 * turns from meridian k + nphi/2 (arriving) to meridian k (leaving), which
 * is |u_k + u_{k+nphi/2}| for the south-to-north tangents u. */
/* Chord of the turn between unit tangents a[k] and b[k] (b negated when
 * sb = -1). */
static inline double chord(const double *R ax, const double *R ay, const double *R az, const double *R bx,
                           const double *R by, const double *R bz, double sb, int k)
{
    double dx = sb * bx[k] - ax[k], dy = sb * by[k] - ay[k], dz = sb * bz[k] - az[k];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* Turn angles th[k] between unit tangents a[k] and b[k] (b negated when
 * sb = -1). The chord c = |b - a| = sqrt(2 (1 - cos theta)) is the paper's
 * formula; the exact angle is 2 asin(c / 2), which unlike acos(a . b)
 * keeps full precision for the small angles of a smooth shell. Where
 * inner[k] is 0 (a ghost column's turn) the value is computed but not
 * looked at. */
static void turns(int n, int exact, const double *R ax, const double *R ay, const double *R az,
                  const double *R bx, const double *R by, const double *R bz, double sb, const double *R inner,
                  double *R th)
{
    int big = 0; /* a turn above 60 degrees (chord above 1) */
    if (inner)
        EACH_K (int k = 0; k < n; k++) {
            double c = chord(ax, ay, az, bx, by, bz, sb, k);
            th[k] = c;
            big |= c * inner[k] > 1;
        }
    else
        EACH_K (int k = 0; k < n; k++) {
            double c = chord(ax, ay, az, bx, by, bz, sb, k);
            th[k] = c;
            big |= c > 1;
        }
    if (exact) as_exact_turns(n, big, th);
}

/* Unit tangent, length and 1/length of segment k, a[k] -> b[k]: one square
 * root and one division, reused by chi and the spring force. */
static inline double tangent_k(const double *R ax, const double *R ay, const double *R az, const double *R bx,
                               const double *R by, const double *R bz, double *R tx, double *R ty, double *R tz,
                               double *R ti, int k)
{
    double dx = bx[k] - ax[k], dy = by[k] - ay[k], dz = bz[k] - az[k];
    double L = sqrt(dx * dx + dy * dy + dz * dz), inv = 1 / L;
    ti[k] = inv, tx[k] = dx * inv, ty[k] = dy * inv, tz[k] = dz * inv;
    return L;
}

/* Unit tangents and 1/lengths of the segments a[k] -> b[k] and, when K is
 * given (the fused pass), the spring forces on a, K (L - l0)^3 t, into s. */
static void tangents(int n, const double *R ax, const double *R ay, const double *R az, const double *R bx,
                     const double *R by, const double *R bz, double *R tx, double *R ty, double *R tz, double *R ti,
                     const double *R K, const double *R l0, double *R sx, double *R sy, double *R sz)
{
    if (!K) {
        EACH_K (int k = 0; k < n; k++) tangent_k(ax, ay, az, bx, by, bz, tx, ty, tz, ti, k);
        return;
    }
    EACH_K (int k = 0; k < n; k++) {
        double e = tangent_k(ax, ay, az, bx, by, bz, tx, ty, tz, ti, k) - l0[k], c = K[k] * e * e * e;
        sx[k] = c * tx[k], sy[k] = c * ty[k], sz[k] = c * tz[k];
    }
}

/* chi of n springs from the turns at both ends and 1 / length. */
static void chi_row(int n, const double *R below, const double *R above, const double *R inv, double *R chi)
{
    EACH_K (int k = 0; k < n; k++) chi[k] = (below[k] + above[k]) * (0.5 * inv[k]);
}

/* Rings [c0, c1) (a chunk): unit tangents of their springs into the
 * chunk's rows (g->rx...), with forces their spring forces (g->sx...), and
 * the curvature of those springs into chi. The turn at column c is between springs c-1 and c, so the
 * springs of vertex k (column k+1) turn at columns k+1 and k+2. */
static void ring_curvature(const as_grid *g, int c0, int c1, int exact, int forces, double *chi)
{
    int nphi = g->nphi, W = g->W, n = (c1 - c0) * W;
    size_t o = (size_t)c0 * W;
    const double *X = g->X + o, *Y = g->Y + o, *Z = g->Z + o;
    tangents(n, X, Y, Z, X + 1, Y + 1, Z + 1, g->rx, g->ry, g->rz, g->rI, forces ? g->rK + o : NULL, g->rl0 + o,
             g->sx, g->sy, g->sz);
    /* from column 1: column 0 of the first row has no spring before it */
    turns(n - 1, exact, g->rx, g->ry, g->rz, g->rx + 1, g->ry + 1, g->rz + 1, 1, g->inner + 1, g->th + 1);
    for (int j = c0; j < c1; j++) {
        size_t m = (size_t)(j - c0) * W;
        chi_row(nphi, g->th + m + 1, g->th + m + 2, g->rI + m + 1, chi + (size_t)j * nphi);
    }
}

/* Tangents of n rows of segments a -> b, layers i.. of chunk c0, into
 * its layer rows (row m: layer c0 - 1 + m), with forces their spring
 * forces on the lower ends (g->lx..., the same rows). */
static void layer_rows(const as_grid *g, int n, const double *const a[3], const double *const b[3], int c0, int i,
                       int forces)
{
    size_t o = (size_t)(i - c0 + 1) * g->W, k = (size_t)i * g->W;
    tangents(n * g->W, a[0], a[1], a[2], b[0], b[1], b[2], g->ux + o, g->uy + o, g->uz + o, g->uI + o,
             forces ? g->uK + k : NULL, g->ul0 + k, g->lx + o, g->ly + o, g->lz + o);
}

/* Polar layer i (0 or nr) of chunk c0, from a row of copies of the pole's
 * position (g->row[0..2]). */
static void polar_tangents(const as_shell *s, const as_grid *g, const double *x, int c0, int i, int forces)
{
    int W = g->W;
    const double *p = x ? x + 3 * (i == 0 ? s->south : s->north) : g->px[i != 0];
    const double *const *pole = as_grid_pole_row(g, p);
    size_t r = i == 0 ? 0 : (size_t)(i - 1) * W;
    const double *ring[3] = {g->X + r, g->Y + r, g->Z + r};
    if (i == 0) layer_rows(g, 1, pole, ring, c0, i, forces);
    else layer_rows(g, 1, ring, pole, c0, i, forces);
}

/* Meridian layers [a, b] of chunk c0 (layer i joins ring i-1, or the south
 * pole, to ring i, or the north pole) into its layer rows: row m is layer
 * c0 - 1 + m. The inner layers in one loop. */
static void layer_tangents(const as_shell *s, const as_grid *g, const double *x, int c0, int a, int b, int forces)
{
    int nr = g->nr, W = g->W;
    if (a == 0) polar_tangents(s, g, x, c0, 0, forces);
    int i0 = a > 1 ? a : 1, i1 = b < nr - 1 ? b : nr - 1;
    if (i1 >= i0) {
        size_t lo = (size_t)(i0 - 1) * W, o = (size_t)i0 * W;
        const double *lower[3] = {g->X + lo, g->Y + lo, g->Z + lo}, *upper[3] = {g->X + o, g->Y + o, g->Z + o};
        layer_rows(g, i1 - i0 + 1, lower, upper, c0, i0, forces);
    }
    if (b == nr) polar_tangents(s, g, x, c0, nr, forces);
}

/* Turn at the pole of great circle k, from the layer row m of that pole:
 * from -u[k+h] to u[k] (south), from u[k] to -u[k+h] (north), i.e.
 * |u[k] + u[k+h]| both ways. In one call over the row's W columns (whole
 * vectors, aligned): against the row, a copy of it turned by h columns
 * (g->row, free here), the turns into g->th (free after the rings'), the
 * real columns to th. Each turn is the same operations on the same
 * values as in two calls of h (2026-12-18: those, with their scalar
 * remainders, took 4-5% of a run's active step at 394 vertices). */
static void pole_turns(const as_grid *g, int exact, int m, double *th)
{
    int h = g->nphi / 2, nphi = g->nphi, W = g->W;
    size_t t = (size_t)m * W; /* column 0 of the row; vertex k is column k + 1 */
    const double *u[3] = {g->ux + t, g->uy + t, g->uz + t};
    /* column c of the turned copy holds vertex (c - 1 + h) mod nphi */
    for (int c = 0; c < 3; c++) {
        double *w = g->row[c];
        const double *R a = u[c];
        w[0] = a[h];
        for (int k = 1; k <= nphi - h; k++) w[k] = a[k + h];
        for (int k = nphi - h + 1; k < W; k++) w[k] = a[k + h - nphi];
    }
    turns(W, exact, g->row[0], g->row[1], g->row[2], u[0], u[1], u[2], -1, NULL, g->th);
    for (int k = 0; k < nphi; k++) th[k] = g->th[k + 1];
}

/* Curvature of the springs of chunk [c0, c1) of block [r0, r1): its
 * rings', and its meridian layers' (layers c0..c1-1, with layer nr in the
 * last chunk). The rings' positions must be in the grid, with those of the
 * rings just below and above the chunk. Every term is computed from the
 * chunk's own rows (a block's first chunk computes the layer and turn
 * below it again, as the block below does), so chi is bitwise the same for
 * any blocks and threads. Leaves the tangents of the chunk's rings and of
 * layers c0..c1 in its rows for the forces (forces.c). The layer rows
 * c0 - 1 and c0 and the turn at ring c0 - 1 come from the chunk before,
 * which is full (ch rings). With forces, the springs' forces on their
 * first or lower ends go into the chunk's rows as well (g->sx, g->lx),
 * from the same square root and division. */
void AS_K(as_grid_curvature_chunk)(as_shell *s, const as_grid *g, const double *x, int exact, int forces,
                                   double *chi, int r0, int c0, int c1)
{
    int nr = g->nr, nphi = g->nphi, W = g->W, ch = g->ch, l1 = c1 == nr ? nr + 1 : c1;
    size_t nlat = (size_t)nr * nphi;
    ring_curvature(g, c0, c1, exact, forces, chi);
    int a = c0 == r0 ? (c0 > 0 ? c0 - 1 : 0) : c0 + 1; /* the first layer not carried */
    int i0 = c0 == r0 ? (c0 > 0 ? c0 - 1 : 0) : c0;    /* the first ring turn not carried */
    if (c0 > r0) {
        double *u[] = {g->ux, g->uy, g->uz, g->uI};
        /* rows ch, ch + 1 to 0, 1: they overlap when ch is 1 */
        for (int c = 0; c < 4; c++) memmove(u[c], u[c] + (size_t)ch * W, 2 * (size_t)W * sizeof(double));
        memcpy(g->mt, g->mt + (size_t)ch * W, W * sizeof(double));
    }
    layer_tangents(s, g, x, c0, a, c1, forces);
    /* turns at rings [i0, c1) between layers i and i+1, row m at ring c0 - 1 + m */
    int i1 = c1 < nr ? c1 : nr;
    if (i1 > i0) {
        size_t o = (size_t)(i0 - c0 + 1) * W;
        turns((i1 - i0) * W, exact, g->ux + o, g->uy + o, g->uz + o, g->ux + o + W, g->uy + o + W, g->uz + o + W, 1,
              NULL, g->mt + (size_t)(i0 - c0 + 1) * W);
    }
    if (c0 == 0) pole_turns(g, exact, 1, g->pole_s);
    if (c1 == nr) pole_turns(g, exact, nr - c0 + 1, g->pole_n);
    for (int i = c0; i < l1; i++) {
        size_t m = (size_t)(i - c0) * W;
        const double *below = i == 0 ? g->pole_s : g->mt + m + 1;
        const double *above = i == nr ? g->pole_n : g->mt + m + W + 1;
        chi_row(nphi, below, above, g->uI + m + W + 1, chi + nlat + (size_t)i * nphi);
    }
}

/* Curvature at x of block [r0, r1): its rings packed into the grid, then
 * chunk by chunk once the neighbouring blocks have packed theirs (the
 * barrier; outside a parallel region it does nothing). Built once per
 * kernel level. */
void AS_K(as_curvature_block)(as_shell *s, const as_grid *g, const double *x, int exact, double *chi, int r0, int r1)
{
    for (int j = r0; j < r1; j++) as_grid_pack_row(g, x, j);
#pragma omp barrier
    for (int c0 = r0; c0 < r1; c0 += g->ch)
        AS_K(as_grid_curvature_chunk)(s, g, x, exact, 0, chi, r0, c0, c0 + g->ch < r1 ? c0 + g->ch : r1);
}

/* The rest is built once (level 1) and calls the chosen level's kernels. */
#if AS_LEVEL == 1
void as_curvature(as_shell *s, const double *x, int exact, double *chi)
{
    AS_NEED(s, NULL, NULL, 0, );
    if (!x && chi) /* the vector to fill is NaN (activeshell.h, NULL) */
        for (int i = 0; i < s->ns; i++) chi[i] = NAN;
    AS_NEED(x, s, NULL, 0, );
    AS_NEED(chi, s, NULL, 0, );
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
