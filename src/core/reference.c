/* Straightforward scalar forces: one loop over springs, one over faces,
 * scattering into the vertices. They define the physics plainly; the fast
 * kernels in forces.c must agree with them (tests/test_core.c), and the
 * benchmark runs them side by side as the baseline. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <string.h>

/* F = -K (|d| - l0)^3 d/|d| on the first end, the opposite on the second. */
void as_spring_forces_ref(const as_shell *s, const double *x, double *f)
{
    const int *sa = s->sa, *sb = s->sb;
    const double *K = s->K, *l0 = s->l0;
    for (int i = 0; i < s->ns; i++) {
        const double *a = x + 3 * sa[i], *b = x + 3 * sb[i];
        double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
        double L = sqrt(dx * dx + dy * dy + dz * dz);
        double e = L - l0[i];
        double c = -K[i] * e * e * e / L;
        double *fa = f + 3 * sa[i], *fb = f + 3 * sb[i];
        fa[0] += c * dx, fa[1] += c * dy, fa[2] += c * dz;
        fb[0] -= c * dx, fb[1] -= c * dy, fb[2] -= c * dz;
    }
}


static inline void add3(double *f, double p, const double *n)
{
    f[0] += p * n[0], f[1] += p * n[1], f[2] += p * n[2];
}

/* Vertex l receives p times the full area vector of every triangle that
 * meets at it (paper eq. 1); a virtual triangle (two quad vertices and the
 * quad's centre) gives its area vector to its two real vertices. A
 * quadrilateral's corners and centre are measured from its first corner
 * (area vectors do not change under a translation), so that no digits
 * are lost far from the origin. */
void as_pressure_forces_ref(const as_shell *s, const double *x, double p, double *f)
{
    if (p == 0) return;
    double n[3];
    for (int t = 0; t < s->ntri; t++) {
        const int *v = s->tri + 3 * t;
        as_area_vec(x + 3 * v[0], x + 3 * v[1], x + 3 * v[2], n);
        add3(f + 3 * v[0], p, n), add3(f + 3 * v[1], p, n), add3(f + 3 * v[2], p, n);
    }
    for (int qi = 0; qi < s->nquad; qi++) {
        const int *q = s->quad + 4 * qi;
        double d[4][3], c[3];
        for (int v = 0; v < 4; v++)
            for (int k = 0; k < 3; k++) d[v][k] = x[3 * q[v] + k] - x[3 * q[0] + k];
        for (int k = 0; k < 3; k++) c[k] = 0.25 * (d[0][k] + d[1][k] + d[2][k] + d[3][k]);
        for (int e = 0; e < 4; e++) {
            as_area_vec(d[e], d[(e + 1) & 3], c, n);
            add3(f + 3 * q[e], p, n), add3(f + 3 * q[(e + 1) & 3], p, n);
        }
    }
}


/* Curvature along each closed loop, one vertex after the other. */
static inline double tangent(const double *x, int a, int b, double *t)
{
    double dx = x[3 * b] - x[3 * a], dy = x[3 * b + 1] - x[3 * a + 1], dz = x[3 * b + 2] - x[3 * a + 2];
    double L = sqrt(dx * dx + dy * dy + dz * dz);
    t[0] = dx / L, t[1] = dy / L, t[2] = dz / L;
    return L;
}

static inline double turn(const double *t0, const double *t1, int exact)
{
    if (exact) { /* atan2(|t0 x t1|, t0 . t1): accurate at every angle */
        double cx = t0[1] * t1[2] - t0[2] * t1[1], cy = t0[2] * t1[0] - t0[0] * t1[2], cz = t0[0] * t1[1] - t0[1] * t1[0];
        return atan2(sqrt(cx * cx + cy * cy + cz * cz), t0[0] * t1[0] + t0[1] * t1[1] + t0[2] * t1[2]);
    }
    double d0 = t1[0] - t0[0], d1 = t1[1] - t0[1], d2 = t1[2] - t0[2];
    return sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

void as_curvature_ref(const as_shell *s, const double *x, int exact, double *chi)
{
    for (int L = 0; L < s->nloops; L++) {
        const int *v = s->loop_v + s->loop_off[L], *sp = s->loop_s + s->loop_off[L];
        int n = s->loop_off[L + 1] - s->loop_off[L];
        double tp[3], tc[3], tn[3];
        tangent(x, v[n - 1], v[0], tp);
        double lc = tangent(x, v[0], v[1 % n], tc);
        double th_in = turn(tp, tc, exact);
        for (int j = 0; j < n; j++) {
            int j1 = (j + 1) % n, j2 = (j + 2) % n;
            double ln = tangent(x, v[j1], v[j2], tn);
            double th_out = turn(tc, tn, exact);
            chi[sp[j]] = (th_in + th_out) / (2 * lc);
            th_in = th_out;
            lc = ln;
            tc[0] = tn[0], tc[1] = tn[1], tc[2] = tn[2];
        }
    }
}

