/* How the meridians turn through a pole (s.pole). The paper's loops are
 * closed great circles, so the turn at a pole of the polar longitudinal
 * spring on meridian k is the angle between it and the spring on meridian
 * k + nphi/2 (AS_POLE_CIRCLE, the default, computed by the main kernel).
 * A pole is a vertex of nphi spokes rather than of one smooth loop, so
 * AS_POLE_RING, an alternative for experiments, drops the turn there: the
 * polar spring's curvature is the one turn it has, at its ring vertex,
 * over its length, chi = theta_ring / l. This post-pass rewrites only those
 * 2 nphi springs after the main curvature kernel. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <string.h>

static double unit(const double *x, int a, int b, double *t)
{
    double d[3] = {x[3 * b] - x[3 * a], x[3 * b + 1] - x[3 * a + 1], x[3 * b + 2] - x[3 * a + 2]};
    double L = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int i = 0; i < 3; i++) t[i] = d[i] / L;
    return L;
}

/* the turn from tangent t0 to t1: exact angle or the chord |t1 - t0| */
static double turn(const double *t0, const double *t1, int exact)
{
    double d0 = t1[0] - t0[0], d1 = t1[1] - t0[1], d2 = t1[2] - t0[2];
    double c = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    if (!exact) return c;
    double h = 0.5 * c;
    return 2 * asin(h > 1 ? 1 : h); /* (a NaN chord stays NaN) */
}

/* the vertex of spring sp that is not v */
static int other(const as_shell *s, int sp, int v) { return s->sa[sp] == v ? s->sb[sp] : s->sa[sp]; }

void as_pole_curvature(const as_shell *s, const double *x, int exact, double *chi)
{
    AS_NEED(s, NULL, NULL, 0, );
    AS_NEED(x, NULL, NULL, 0, );
    AS_NEED(chi, NULL, NULL, 0, );
    if (s->dyn.pole != AS_POLE_RING) return;
    int last = s->globe.ntheta - 1;
    for (int k = 0; k < s->globe.nphi; k++)
        for (int end = 0; end < 2; end++) {
            int pole = end ? s->north : s->south;
            int sp = as_spring_id(s, AS_LONG, k, end ? last : 0), nb = as_spring_id(s, AS_LONG, k, end ? last - 1 : 1);
            int ring = other(s, sp, pole), next = other(s, nb, ring);
            double t0[3], t1[3];
            double L = unit(x, pole, ring, t0);
            unit(x, ring, next, t1);
            chi[sp] = turn(t0, t1, exact) / L;
        }
}

int as_pole_from_name(const char *name)
{
    AS_NEED(name, NULL, NULL, 0, -1);
    if (!strcmp(name, "circle")) return AS_POLE_CIRCLE;
    if (!strcmp(name, "ring")) return AS_POLE_RING;
    return -1;
}

const char *as_pole_name(int pole) { return pole == AS_POLE_RING ? "ring" : pole == AS_POLE_CIRCLE ? "circle" : "?"; }
