/* Per-spring quantities and the steady test's speed on the wedge: one
 * value per orbit of springs (every member has it by symmetry), defined
 * as the network's kernels define them (curvature.c, pole.c,
 * quantities.c, observables.c), from the rotated wedge positions. */
#include "as_axial.h"
#include "axial_internal.h"
#include "internal.h"

#include <math.h>

/* Unit tangent from a to b; returns the length. */
static double tangent(const double *a, const double *b, double *t)
{
    double d0 = b[0] - a[0], d1 = b[1] - a[1], d2 = b[2] - a[2];
    double L = sqrt(d0 * d0 + d1 * d1 + d2 * d2), rI = 1 / L;
    t[0] = d0 * rI, t[1] = d1 * rI, t[2] = d2 * rI;
    return L;
}

#define R restrict

/* The great circle's tangents (t = d / L, with L and 1 / L) and turns, by
 * rows so that the loops vectorise: th[m] is the turn from tangent m to
 * m + 1, shared by two springs. */
AS_CLONES static void circle_turns(int n, int exact, const double *R sx, const double *R sy, const double *R sz,
                                   double *R tx, double *R ty, double *R tz, double *R rI, double *R th)
{
    for (int m = 0; m + 1 < n; m++) {
        double dx = sx[m + 1] - sx[m], dy = sy[m + 1] - sy[m], dz = sz[m + 1] - sz[m];
        double r = 1 / sqrt(dx * dx + dy * dy + dz * dz);
        tx[m] = dx * r, ty[m] = dy * r, tz[m] = dz * r, rI[m] = r;
    }
    for (int m = 0; m + 2 < n; m++) {
        double dx = tx[m + 1] - tx[m], dy = ty[m + 1] - ty[m], dz = tz[m + 1] - tz[m];
        th[m] = sqrt(dx * dx + dy * dy + dz * dz);
    }
    if (exact) /* 2 asin(c / 2), as the network's kernel */
        for (int m = 0; m + 2 < n; m++) {
            double h = 0.5 * th[m];
            th[m] = 2 * as_asin_unit(h < 1 ? h : 1);
        }
}

/* Curvature of every orbit: a ring's springs turn by the same angle at
 * both ends; a meridian's springs lie on the great circle of meridians 0
 * and nphi/2, whose tangents and turns are computed once. */
static void curvature(const as_shell *s, as_axial *a, const double *w, double *q)
{
    int nr = a->nr, nphi = a->nphi, h = nphi / 2, exact = s->dyn.exact_angle, n = nr + 4;
    /* the circle's vertices, by rows: S, rings 0 .. nr - 1 on meridian 0, N,
     * with (0, h) before and (nr - 1, h) after; tangent m joins m and m + 1,
     * so spring i of the circle (i = 0 from the south pole) is tangent i + 1 */
    double *c = a->circle, *sx = c, *sy = c + n, *sz = c + 2 * n, *tx = c + 3 * n, *ty = c + 4 * n, *tz = c + 5 * n;
    double *rI = c + 6 * n, *th = c + 7 * n;
    double p[3];
    for (int m = 0; m < n; m++) { /* ring m - 2 on meridian 0 (the poles are wedge rows nr, nr + 1) */
        int j = m == 0 ? 0 : m == 1 ? nr : m == nr + 2 ? nr + 1 : m == nr + 3 ? nr - 1 : m - 2;
        if (m == 0 || m == nr + 3) as_axial_pos(a, w, j, h, p);
        else p[0] = w[3 * j], p[1] = w[3 * j + 1], p[2] = w[3 * j + 2];
        sx[m] = p[0], sy[m] = p[1], sz[m] = p[2];
    }
    circle_turns(n, exact, sx, sy, sz, tx, ty, tz, rI, th);
    /* a ring is a regular polygon of radius r: its side is 2 r sin(alpha/2)
     * and its tangents turn by alpha at every vertex (chord 2 sin(alpha/2));
     * ring j's curvature, in tx (free again) */
    double ring_turn = exact ? 2 * M_PI / nphi : a->ring_side, side = a->ring_side;
    for (int j = 0; j < nr; j++) tx[j] = ring_turn / (side * sqrt(w[3 * j] * w[3 * j] + w[3 * j + 1] * w[3 * j + 1]));
    for (int o = 0; o < a->norb; o++) {
        int sp = o * nphi, i = s->index[sp];
        if (s->kind[sp] == AS_LAT) q[o] = tx[a->orb_end[4 * o]];
        else if (s->dyn.pole == AS_POLE_RING && (i == 0 || i == nr)) q[o] = th[i == 0 ? 1 : nr] * rI[i + 1];
        else q[o] = (th[i] + th[i + 1]) * (0.5 * rI[i + 1]);
    }
}

static void lengths(const as_axial *a, const double *w, double *q)
{
    for (int o = 0; o < a->norb; o++) {
        const int *e = a->orb_end + 4 * o;
        double pa[3], pb[3], t[3];
        as_axial_pos(a, w, e[0], e[1], pa);
        as_axial_pos(a, w, e[2], e[3], pb);
        q[o] = tangent(pa, pb, t);
    }
}

const double *as_axial_quantity(const as_shell *s, as_axial *a, int quantity)
{
    if (quantity < 0 || quantity >= AS_Q_COUNT) return NULL;
    unsigned long ver = a->wver * 1000003ul + s->k_version;
    double *q = a->q[quantity];
    if (a->q_ver[quantity] == ver + 1) return q; /* + 1: 0 is never a valid stamp */
    if (quantity == AS_Q_CURVATURE) curvature(s, a, a->x, q);
    else if (quantity == AS_Q_LENGTH) lengths(a, a->x, q);
    else {
        const double *len = as_axial_quantity(s, a, AS_Q_LENGTH);
        for (int o = 0; o < a->norb; o++) {
            int sp = o * a->nphi;
            double e = len[o] - s->l0[sp];
            q[o] = quantity == AS_Q_STRAIN ? e / s->l0[sp] : s->K[sp] * e * e * e;
        }
    }
    a->q_ver[quantity] = ver + 1;
    return q;
}

/* as_shape_speed on the wedge: by symmetry the centre of mass and its
 * velocity lie on the axis and the only rigid rotation is about it, so
 * each ring vertex counts nphi times. */
double as_axial_shape_speed(const as_shell *s, const as_axial *a)
{
    const double *x = a->x, *v = a->v;
    int nr = a->nr;
    double vz = 0;
    for (int j = 0; j < a->nw; j++) vz += (j < nr ? a->nphi : 1) * v[3 * j + 2] / s->nv;
    double Lz = 0, Izz = 0;
    for (int j = 0; j < nr; j++) {
        const double *r = x + 3 * j, *u = v + 3 * j;
        Lz += a->nphi * (r[0] * u[1] - r[1] * u[0]);
        Izz += a->nphi * (r[0] * r[0] + r[1] * r[1]);
    }
    double wz = Izz > 0 ? Lz / Izz : 0, m = 0;
    for (int j = 0; j < a->nw; j++) {
        const double *r = x + 3 * j, *u = v + 3 * j;
        double u0 = u[0] + wz * r[1], u1 = u[1] - wz * r[0], u2 = u[2] - vz;
        double q = u0 * u0 + u1 * u1 + u2 * u2;
        m = q > m ? q : m;
    }
    return sqrt(m);
}
