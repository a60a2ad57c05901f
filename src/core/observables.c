/* Shape observables: area, volume, spring energy, pole distance, equatorial radius, aspect ratio,
 * excited fractions, speeds and departure from axial symmetry. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>

/* ---- area, volume and the springs' energy ---- */

double as_spring_energy(const as_shell *s, const double *x)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
    AS_NEED(x, NULL, NULL, 0, NAN);
    double E = 0;
    for (int i = 0; i < s->ns; i++) {
        const double *a = x + 3 * s->sa[i], *b = x + 3 * s->sb[i];
        double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
        double e = sqrt(dx * dx + dy * dy + dz * dz) - s->l0[i];
        E += 0.25 * s->K[i] * e * e * e * e;
    }
    return E;
}


static inline void quad_centre(const double *x, const int *q, double *c)
{
    for (int k = 0; k < 3; k++)
        c[k] = 0.25 * (x[3 * q[0] + k] + x[3 * q[1] + k] + x[3 * q[2] + k] + x[3 * q[3] + k]);
}

/* Sum of |a| and of a . r_a / 3 over all 1512 triangles: area and volume. */
static void area_volume(const as_shell *s, double *A, double *V)
{
    const double *x = s->x;
    double n[3], c[3], area = 0, vol = 0;
    for (int t = 0; t < s->ntri; t++) {
        const int *v = s->tri + 3 * t;
        const double *a = x + 3 * v[0];
        as_area_vec(a, x + 3 * v[1], x + 3 * v[2], n);
        area += sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        vol += (n[0] * a[0] + n[1] * a[1] + n[2] * a[2]) / 3;
    }
    for (int qi = 0; qi < s->nquad; qi++) {
        const int *q = s->quad + 4 * qi;
        quad_centre(x, q, c);
        for (int e = 0; e < 4; e++) {
            const double *a = x + 3 * q[e];
            as_area_vec(a, x + 3 * q[(e + 1) & 3], c, n);
            area += sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            vol += (n[0] * a[0] + n[1] * a[1] + n[2] * a[2]) / 3;
        }
    }
    *A = area;
    *V = vol;
}

double as_area(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
    double A, V;
    area_volume(s, &A, &V);
    return A;
}

double as_volume(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
    double A, V;
    area_volume(s, &A, &V);
    return V;
}

double as_pole_distance(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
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
    AS_NEED(s, NULL, NULL, 0, NAN);
    int nth = s->globe.ntheta;
    if (nth % 2 == 0) return ring_radius(s, nth / 2 - 1, 0, 0);
    return 0.5 * (ring_radius(s, nth / 2 - 1, 0, 0) + ring_radius(s, nth / 2, 0, 0));
}

double as_aspect(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
    return as_pole_distance(s) / (2 * as_equatorial_radius(s));
}

double as_asymmetry(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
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
    AS_NEED(s, NULL, NULL, 0, NAN);
    int n = 0, ex = 0;
    for (int i = 0; i < s->ns; i++)
        if (s->kind[i] == kind) {
            n++;
            ex += s->K[i] != s->K0[i];
        }
    return n ? (double)ex / n : 0;
}

double as_max_norm3(const double *a, int n)
{
    double m = 0;
    for (int i = 0; i < n; i++) {
        const double *p = a + 3 * i;
        double q = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        /* a NaN stays: a NaN force or speed is never a small one (FIRE
         * called a NaN state converged, its largest force 0) */
        m = q > m || q != q ? q : m;
    }
    return sqrt(m);
}

double as_max_speed(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
    return as_max_norm3(s->v, s->nv);
}

void as_com_velocity(const as_shell *s, double vc[3])
{
    AS_NEED(vc, NULL, NULL, 0, );
    if (!s) vc[0] = vc[1] = vc[2] = NAN; /* no shell: nothing to average */
    AS_NEED(s, NULL, NULL, 0, );
    double m[3] = {0, 0, 0};
    for (int i = 0; i < s->nv; i++)
        for (int c = 0; c < 3; c++) m[c] += s->v[3 * i + c];
    for (int c = 0; c < 3; c++) vc[c] = m[c] / s->nv;
}

/* Solves the symmetric 3x3 system I w = L by Cramer's rule; 0 if I is
 * too close to singular for a rotation to be defined (a collapsed shape). */
static int solve3(const double I[3][3], const double L[3], double w[3])
{
    double det = I[0][0] * (I[1][1] * I[2][2] - I[1][2] * I[2][1]) - I[0][1] * (I[1][0] * I[2][2] - I[1][2] * I[2][0]) +
                 I[0][2] * (I[1][0] * I[2][1] - I[1][1] * I[2][0]);
    double tr = I[0][0] + I[1][1] + I[2][2];
    if (!(fabs(det) > 1e-12 * tr * tr * tr)) return 0;
    for (int c = 0; c < 3; c++) {
        double M[3][3];
        for (int r = 0; r < 3; r++)
            for (int k = 0; k < 3; k++) M[r][k] = k == c ? L[r] : I[r][k];
        w[c] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det;
    }
    return 1;
}

double as_shape_speed(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
    int n = s->nv;
    double vc[3], xc[3] = {0, 0, 0};
    as_com_velocity(s, vc);
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) xc[c] += s->x[3 * i + c] / n;
    /* rigid rotation about the centre: I w = L (angular momentum) */
    double I[3][3] = {{0}}, L[3] = {0, 0, 0}, w[3] = {0, 0, 0};
    for (int i = 0; i < n; i++) {
        double r[3], u[3];
        for (int c = 0; c < 3; c++) r[c] = s->x[3 * i + c] - xc[c], u[c] = s->v[3 * i + c] - vc[c];
        double rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        L[0] += r[1] * u[2] - r[2] * u[1];
        L[1] += r[2] * u[0] - r[0] * u[2];
        L[2] += r[0] * u[1] - r[1] * u[0];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) I[a][b] += (a == b ? rr : 0) - r[a] * r[b];
    }
    if (!solve3(I, L, w)) w[0] = w[1] = w[2] = 0;
    double m = 0;
    for (int i = 0; i < n; i++) {
        double r[3], u[3];
        for (int c = 0; c < 3; c++) r[c] = s->x[3 * i + c] - xc[c];
        u[0] = s->v[3 * i] - vc[0] - (w[1] * r[2] - w[2] * r[1]);
        u[1] = s->v[3 * i + 1] - vc[1] - (w[2] * r[0] - w[0] * r[2]);
        u[2] = s->v[3 * i + 2] - vc[2] - (w[0] * r[1] - w[1] * r[0]);
        double q = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        m = q > m ? q : m;
    }
    return sqrt(m);
}

void as_net_force(as_shell *s, double fnet[3])
{
    AS_NEED(fnet, s, NULL, 0, );
    if (!s) fnet[0] = fnet[1] = fnet[2] = NAN;
    AS_NEED(s, NULL, NULL, 0, );
    as_forces(s);
    fnet[0] = fnet[1] = fnet[2] = 0;
    for (int i = 0; i < s->nv; i++)
        for (int c = 0; c < 3; c++) fnet[c] += s->f[3 * i + c];
}

double as_kinetic_energy(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
    double e = 0;
    for (int i = 0; i < 3 * s->nv; i++) e += s->v[i] * s->v[i];
    return 0.5 * s->dyn.m * e;
}

double as_max_force(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
    as_forces((as_shell *)s);
    return as_max_norm3(s->f, s->nv);
}

/* Linearised stability limit of the paper's scheme from the stiffest
 * spring: a vertex joined by springs of stiffness k_i = 3 K (L - l0)^2 has
 * omega^2 <= 2 sum k_i / m; the scheme needs omega dt < 2 (small zeta dt). */
double as_stable_dt(as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NAN);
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
