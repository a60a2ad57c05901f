/* Shape observables: pole distance, equatorial radius, aspect ratio,
 * excited fractions, speeds and departure from axial symmetry. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>

double as_pole_distance(const as_shell *s)
{
    const double *a = s->x + 3 * s->south, *b = s->x + 3 * s->north;
    double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* Distance of vertex v from the line through the two poles. */
static double axis_distance(const as_shell *s, int v)
{
    const double *a = s->x + 3 * s->south, *b = s->x + 3 * s->north, *p = s->x + 3 * v;
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double w[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    double c[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    return sqrt((c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) / uu);
}

static double ring_radius(const as_shell *s, int j, double *rmin, double *rmax)
{
    double sum = 0, lo = INFINITY, hi = 0;
    for (int k = 0; k < s->globe.nphi; k++) {
        double r = axis_distance(s, 1 + j * s->globe.nphi + k);
        sum += r;
        lo = r < lo ? r : lo;
        hi = r > hi ? r : hi;
    }
    if (rmin) *rmin = lo;
    if (rmax) *rmax = hi;
    return sum / s->globe.nphi;
}

/* Mean axis distance of the ring on the equator, or of the two rings
 * nearest it when ntheta is odd (the paper's 15 gives rings 7 and 8). */
double as_equatorial_radius(const as_shell *s)
{
    int nth = s->globe.ntheta;
    if (nth % 2 == 0) return ring_radius(s, nth / 2 - 1, 0, 0);
    return 0.5 * (ring_radius(s, nth / 2 - 1, 0, 0) + ring_radius(s, nth / 2, 0, 0));
}

double as_aspect(const as_shell *s)
{
    return as_pole_distance(s) / (2 * as_equatorial_radius(s));
}

double as_asymmetry(const as_shell *s)
{
    double worst = 0;
    for (int j = 0; j < s->nrings; j++) {
        double lo, hi, mean = ring_radius(s, j, &lo, &hi);
        double d = (hi - lo) / mean;
        worst = d > worst ? d : worst;
    }
    return worst;
}

double as_excited_fraction(const as_shell *s, int kind)
{
    int n = 0, ex = 0;
    for (int i = 0; i < s->ns; i++)
        if (s->kind[i] == kind) {
            n++;
            ex += s->K[i] != s->K0[i];
        }
    return n ? (double)ex / n : 0;
}

double as_max_speed(const as_shell *s)
{
    double m = 0;
    for (int i = 0; i < s->nv; i++) {
        const double *v = s->v + 3 * i;
        double q = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        m = q > m ? q : m;
    }
    return sqrt(m);
}

double as_kinetic_energy(const as_shell *s)
{
    double e = 0;
    for (int i = 0; i < 3 * s->nv; i++) e += s->v[i] * s->v[i];
    return 0.5 * s->dyn.m * e;
}

double as_max_force(const as_shell *s)
{
    as_forces((as_shell *)s);
    double m = 0;
    for (int i = 0; i < s->nv; i++) {
        const double *f = s->f + 3 * i;
        double q = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
        m = q > m ? q : m;
    }
    return sqrt(m);
}

/* Linearised stability limit of the paper's scheme from the stiffest
 * spring: a vertex joined by springs of stiffness k_i = 3 K (L - l0)^2 has
 * omega^2 <= 2 sum k_i / m; the scheme needs omega dt < 2 (small zeta dt). */
double as_stable_dt(as_shell *s)
{
    const double *len = as_quantity(s, AS_Q_LENGTH);
    double kmax = 0;
    for (int i = 0; i < s->ns; i++) {
        double e = len[i] - s->l0[i];
        double k = 3 * s->K[i] * e * e;
        kmax = k > kmax ? k : kmax;
    }
    /* at most 4 springs (28 at a pole, but those are soft) share a vertex */
    double w = sqrt(2 * 4 * kmax / s->dyn.m);
    return w > 0 ? 2 / w : INFINITY;
}
