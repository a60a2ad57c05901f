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

/* The turns of the great circle: th[m] from tangent m to m + 1, shared by
 * two springs; the chord |t1 - t0|, or the exact angle 2 asin(c / 2) as
 * the network's kernel. */
AS_CLONES static void circle_turns(int n, int exact, const double *R tx, const double *R ty, const double *R tz,
                                   double *R th)
{
    int big = 0; /* a turn above 60 degrees (chord above 1) */
    for (int m = 0; m + 2 < n; m++) {
        double dx = tx[m + 1] - tx[m], dy = ty[m + 1] - ty[m], dz = tz[m + 1] - tz[m];
        th[m] = sqrt(dx * dx + dy * dy + dz * dz);
        big |= th[m] > 1;
    }
    if (exact) as_exact_turns(n - 2, big, th);
}

/* 1 / length of each ring's springs, from (j, 0) to (j, 1), as the force
 * kernel computes it (axial.c, lat_springs). */
static void ring_inverse_lengths(const as_axial *a, const double *w)
{
    double c = a->c[1], sn = a->s[1];
    for (int j = 0; j < a->nr; j++) {
        const double *p = w + 3 * j;
        double dx = p[0] - (c * p[0] - sn * p[1]), dy = p[1] - (sn * p[0] + c * p[1]), dz = p[2] - p[2];
        a->rIlat[j] = 1 / sqrt(dx * dx + dy * dy + dz * dz);
    }
}

/* Curvature of every orbit: a ring is a regular polygon, whose tangents
 * turn by alpha at every vertex (chord 2 sin(alpha/2)), at both ends of
 * each of its springs; a meridian's springs lie on the great circle of
 * meridians 0 and nphi/2. The circle's tangents and the rings' lengths
 * are the force kernel's when it has just run at these positions
 * (a->rows_ok), else computed here. */
static void curvature(const as_shell *s, as_axial *a, const double *w, double *q)
{
    int nr = a->nr, nphi = a->nphi, exact = s->dyn.exact_angle, n = nr + 4;
    if (!a->rows_ok) {
        as_axial_circle(a, w);
        ring_inverse_lengths(a, w);
    }
    double *rI = AS_CIRCLE_RI(a), *th = AS_CIRCLE_TH(a);
    circle_turns(n, exact, AS_CIRCLE_TX(a), AS_CIRCLE_TY(a), AS_CIRCLE_TZ(a), th);
    double ring_turn = exact ? 2 * M_PI / nphi : a->ring_side;
    for (int o = 0; o < a->norb; o++) {
        int sp = o * nphi, i = s->index[sp];
        if (s->kind[sp] == AS_LAT) q[o] = ring_turn * a->rIlat[a->orb_end[4 * o]];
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
