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

/* The turn from t0 to t1: the chord |t1 - t0|, or the exact angle 2 asin(c/2). */
static double turn(const double *t0, const double *t1, int exact)
{
    double d0 = t1[0] - t0[0], d1 = t1[1] - t0[1], d2 = t1[2] - t0[2];
    double c = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    if (!exact) return c;
    double h = 0.5 * c;
    return 2 * asin(h < 1 ? h : 1);
}

/* Curvature of every orbit: a ring's springs turn by the same angle at
 * both ends; a meridian's springs lie on the great circle of meridians 0
 * and nphi/2, whose tangents and turns are computed once. */
static void curvature(const as_shell *s, as_axial *a, const double *w, double *q)
{
    int nr = a->nr, nphi = a->nphi, h = nphi / 2, exact = s->dyn.exact_angle, n = nr + 4;
    /* the great circle's vertices seq[-1 .. nr + 2] (S, rings 0 .. nr - 1 on
     * meridian 0, N, with (0, h) before and (nr - 1, h) after) and its
     * tangents: tan[m] is the tangent of spring m - 1 of the circle */
    double (*seq)[3] = (double (*)[3])a->circle, (*tan)[3] = (double (*)[3])(a->circle + 3 * n), *Lm = a->circle + 6 * n;
    double *th = a->circle + 7 * n; /* th[m]: the turn from tan[m] to tan[m + 1], shared by two springs */
    as_axial_pos(a, w, 0, h, seq[0]);
    as_axial_pos(a, w, nr, 0, seq[1]);
    for (int r = 0; r < nr; r++) as_axial_pos(a, w, r, 0, seq[r + 2]);
    as_axial_pos(a, w, nr + 1, 0, seq[nr + 2]);
    as_axial_pos(a, w, nr - 1, h, seq[nr + 3]);
    for (int m = 0; m + 1 < n; m++) Lm[m] = tangent(seq[m], seq[m + 1], tan[m]);
    for (int m = 0; m + 2 < n; m++) th[m] = turn(tan[m], tan[m + 1], exact);
    double side = 2 * sin(M_PI / nphi); /* a ring's side over its radius */
    for (int o = 0; o < a->norb; o++) {
        int sp = o * nphi;
        const int *e = a->orb_end + 4 * o; /* ja, ka, jb, kb */
        if (s->kind[sp] == AS_LONG) {
            int i = s->index[sp]; /* t_i is tan[i + 1] */
            double L = Lm[i + 1];
            if (s->dyn.pole == AS_POLE_RING && (i == 0 || i == nr)) q[o] = th[i == 0 ? 1 : nr] / L;
            else q[o] = (th[i] + th[i + 1]) * (0.5 / L);
            continue;
        }
        /* a ring is a regular polygon of radius r: its side is 2 r sin(alpha/2)
         * and its tangents turn by alpha at every vertex (chord 2 sin(alpha/2)) */
        const double *pj = w + 3 * e[0];
        double L = side * sqrt(pj[0] * pj[0] + pj[1] * pj[1]);
        q[o] = (exact ? 2 * M_PI / nphi : side) / L;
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
