/* Spring curvature along the closed loops of the network (paper,
 * "Active Forces"): chi_i = (theta_i + theta_{i+1}) / (2 l_i), theta the
 * angle between spring i's tangent and its neighbour's along the loop,
 * taken as sqrt(2 (1 - cos theta)) = |t_i - t_{i-1}| as the paper writes,
 * or as the exact angle acos(t_{i-1} . t_i). */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <string.h>

static inline double tangent(const double *x, int a, int b, double *t)
{
    double dx = x[3 * b] - x[3 * a], dy = x[3 * b + 1] - x[3 * a + 1], dz = x[3 * b + 2] - x[3 * a + 2];
    double L = sqrt(dx * dx + dy * dy + dz * dz);
    t[0] = dx / L, t[1] = dy / L, t[2] = dz / L;
    return L;
}

static inline double turn(const double *t0, const double *t1, int exact)
{
    if (exact) {
        double c = t0[0] * t1[0] + t0[1] * t1[1] + t0[2] * t1[2];
        return acos(c > 1 ? 1 : c < -1 ? -1 : c);
    }
    double d0 = t1[0] - t0[0], d1 = t1[1] - t0[1], d2 = t1[2] - t0[2];
    return sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

void as_curvature(const as_shell *s, const double *x, int exact, double *chi)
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

static void spring_lengths(const as_shell *s, double *len)
{
    const double *x = s->x;
    for (int i = 0; i < s->ns; i++) {
        const double *a = x + 3 * s->sa[i], *b = x + 3 * s->sb[i];
        double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
        len[i] = sqrt(dx * dx + dy * dy + dz * dz);
    }
}

/* Per-spring quantities are cached until positions (or K, l0) change, so
 * that a rule, a protocol and an output reading the same step share one
 * computation. */
const double *as_quantity(as_shell *s, int q)
{
    unsigned long ver = s->geom_version * 1000003ul + s->k_version;
    if (q < 0 || q >= AS_Q_COUNT) return NULL;
    if (s->q_valid[q] && s->q_version[q] == ver) return s->q[q];
    double *out = s->q[q];
    switch (q) {
    case AS_Q_CURVATURE:
        as_curvature(s, s->x, s->dyn.exact_angle, out);
        break;
    case AS_Q_LENGTH:
        spring_lengths(s, out);
        break;
    case AS_Q_STRAIN:
    case AS_Q_TENSION: {
        const double *len = as_quantity(s, AS_Q_LENGTH);
        for (int i = 0; i < s->ns; i++) {
            double e = len[i] - s->l0[i];
            out[i] = q == AS_Q_STRAIN ? e / s->l0[i] : s->K[i] * e * e * e;
        }
        break;
    }
    }
    s->q_valid[q] = 1;
    s->q_version[q] = ver;
    return out;
}

static const char *qnames[AS_Q_COUNT] = {"curvature", "length", "strain", "tension"};

const char *as_quantity_name(int q)
{
    return q >= 0 && q < AS_Q_COUNT ? qnames[q] : "?";
}

int as_quantity_from_name(const char *name)
{
    for (int q = 0; q < AS_Q_COUNT; q++)
        if (!strcmp(name, qnames[q])) return q;
    return -1;
}
