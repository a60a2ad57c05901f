/* Per-spring quantities (curvature, length, strain, tension), computed on
 * demand and cached until positions, K or l0 change. This file sits above
 * the kernels: it decides whether the curvature comes alone (curvature.c)
 * or fused with the next step's forces (forces.c). */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <string.h>

static void spring_lengths(const as_shell *s, double *len)
{
    const double *x = s->x;
    for (int i = 0; i < s->ns; i++) {
        const double *a = x + 3 * s->sa[i], *b = x + 3 * s->sb[i];
        double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
        len[i] = sqrt(dx * dx + dy * dy + dz * dz);
    }
}

/* The version a cached quantity is valid for: positions, K and l0. */
static unsigned long quantity_version(const as_shell *s) { return s->geom_version * 1000003ul + s->k_version; }

static int cached(const as_shell *s, int q, unsigned long ver) { return s->q_valid[q] && s->q_version[q] == ver; }

/* Whether the curvature's pass at these positions also makes the next
 * step's forces (RK4 evaluates its own stages; a step's trial positions
 * are not the next step's; on the symmetric path the wedge makes its own,
 * which a network force never replaces, so the network's would be an
 * evaluation more). as_quantity and as_quantity_forces share it, so that
 * a skipped comparison makes the forces where a comparison would. */
static int makes_forces(const as_shell *s)
{
    return !as_forces_current(s) && s->dyn.integrator != AS_INT_RK4 && !s->in_step && !s->symmetry;
}

/* Per-spring quantities are cached until positions (or K, l0) change, so
 * that a rule, a protocol and an output reading the same step share one
 * computation. */
const double *as_quantity(as_shell *s, int q)
{
    AS_NEED(s, NULL, NULL, 0, NULL);
    unsigned long ver = quantity_version(s);
    if (q < 0 || q >= AS_Q_COUNT) return NULL;
    if (cached(s, q, ver)) return s->q[q];
    double *out = s->q[q];
    /* the next step's forces are at these positions: the curvature and
     * they in one pass, on the grid's rows while they hold the state
     * (resident.c), else at s->x, brought up to date first */
    int fused = q == AS_Q_CURVATURE && makes_forces(s) && s->curv_owed != ver + 1;
    int on_rows = fused && as_resident_curvature(s, out);
    if (!on_rows) as_resident_sync(s);
    switch (q) {
    case AS_Q_CURVATURE:
        if (on_rows) break;
        if (fused)
            as_forces_and_curvature(s, out);
        else as_curvature(s, s->x, s->dyn.exact_angle, out);
        as_pole_curvature(s, s->x, s->dyn.exact_angle, out); /* pole.c: the turn through a pole, if not the default */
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

/* What as_quantity(s, AS_Q_CURVATURE) does but the curvature: the next
 * step's forces at these positions, made and kept where its fused pass
 * makes and keeps them, and the same sync; so that a watch that skips its
 * comparison (watch_bound.c) leaves the run as it would have been, forces
 * that a callback, a sync or another path then takes included. A read of
 * the curvature at these positions then makes it alone (curv_owed), as
 * the comparison's cache would have given it: no forces, even after a
 * callback changed the pressure (which leaves the curvature's cache). */
void as_quantity_forces(as_shell *s)
{
    unsigned long ver = quantity_version(s);
    if (cached(s, AS_Q_CURVATURE, ver)) return;
    s->curv_owed = ver + 1;
    int fused = makes_forces(s);
    if (fused && as_resident_forces(s)) return;
    as_resident_sync(s);
    if (fused) as_forces(s);
}

static const char *qnames[AS_Q_COUNT] = {"curvature", "length", "strain", "tension"};

const char *as_quantity_name(int q)
{
    return q >= 0 && q < AS_Q_COUNT ? qnames[q] : "?";
}

int as_quantity_from_name(const char *name)
{
    AS_NEED(name, NULL, NULL, 0, -1);
    for (int q = 0; q < AS_Q_COUNT; q++)
        if (!strcmp(name, qnames[q])) return q;
    return -1;
}
