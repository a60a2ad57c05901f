/* The symmetric path (s.symmetry = "axial", issue 17): a C_nphi-symmetric
 * shell is stepped as one meridian and the two poles, the wedge of
 * axial.c. While a run steps, the wedge is the state of record; the
 * shell's x and v are expanded from it whenever anything else may read
 * them (before every callback, at the end of a step or run), and packed
 * back before the next step, where a change that left the symmetric
 * subspace (a callback's, or one made between runs) is refused. */
#include "as_axial.h"
#include "axial_internal.h"
#include "internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* A state within this of the subspace (times R for positions, R per unit
 * time for velocities) is projected onto it; farther away it is refused. */
#define SYM_TOL 1e-9

static const char *names[] = {"none", "axial"};

const char *as_symmetry_name(int sym) { return sym == AS_SYM_AXIAL ? names[1] : names[0]; }

int as_symmetry_from_name(const char *name)
{
    AS_NEED(name, NULL, NULL, 0, -1);
    for (int i = 0; i < 2; i++)
        if (!strcmp(name, names[i])) return i;
    return -1;
}

int as_get_symmetry(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    return s->symmetry;
}

/* Largest departure of array y (positions or velocities) from the
 * rotations of its meridian 0, and of the poles from the axis; *at is
 * the vertex where it is largest (or the first non-finite one). */
static double departure(const as_shell *s, const as_axial *a, const double *y, int *at)
{
    double worst2 = 0;
    *at = -1;
    for (int j = 0; j < a->nr; j++) {
        const double *p0 = y + 3 * (1 + (size_t)j * a->nphi), *p = p0;
        for (int k = 0; k < a->nphi; k++, p += 3) {
            double d0 = p[0] - (a->c[k] * p0[0] - a->s[k] * p0[1]);
            double d1 = p[1] - (a->s[k] * p0[0] + a->c[k] * p0[1]), d2 = p[2] - p0[2];
            double d = d0 * d0 + d1 * d1 + d2 * d2;
            if (!(d <= worst2)) worst2 = d, *at = (int)(p - y) / 3;
        }
    }
    for (int i = 0; i < 2; i++) {
        const double *p = y + 3 * (i ? s->north : s->south);
        double d = p[0] * p[0] + p[1] * p[1] + 0 * p[2]; /* 0 p[2]: a non-finite height shows too */
        if (!(d <= worst2)) worst2 = d, *at = i ? s->north : s->south;
    }
    return sqrt(worst2);
}

/* The first spring whose K or l0 differs from its orbit's first (orbits
 * are runs of nphi ids), or -1. */
static int orbit_mismatch(const as_shell *s, int nphi)
{
    for (int r = 0; r < s->ns; r += nphi)
        for (int i = r; i < r + nphi; i++)
            if (s->K[i] != s->K[r] || fabs(s->l0[i] - s->l0[r]) > 1e-12 * s->l0[r]) return i;
    return -1;
}

int as_sym_holds(const as_shell *s)
{
    const as_axial *a = s->axial;
    int at;
    if (!a) return 0;
    double R = s->globe.R, dx = departure(s, a, s->x, &at), dv = departure(s, a, s->v, &at);
    return orbit_mismatch(s, a->nphi) < 0 && dx <= SYM_TOL * R && dv <= SYM_TOL * R;
}

/* Is the shell in the subspace the wedge can step? AS_OK, or AS_EINVAL
 * with the reason; `how` says what put it there. */
static int check_subspace(as_shell *s, as_axial *a, const char *how)
{
    int nphi = a->nphi, at = -1; /* (set by departure; unread where the positions are not checked) */
    if (as_integrator_adaptive(s->dyn.integrator))
        return as_fail(s, AS_EINVAL, "symmetry='axial' steps with a fixed-step method; %s chooses its own steps",
                    as_integrator_name(s->dyn.integrator));
    int i = s->k_version == a->kver_checked ? -1 : orbit_mismatch(s, nphi);
    if (i >= 0) {
        int r = i - i % nphi;
        return as_fail(s, AS_EINVAL,
                    "symmetry='axial': spring %d has another %s than spring %d of its orbit (%s); "
                    "set s.symmetry='none' to break the symmetry",
                    i + s->index_base, s->K[i] != s->K[r] ? "K" : "l0", r + s->index_base, how);
    }
    a->kver_checked = s->k_version;
    double R = s->globe.R, dx = s->geom_version == a->geom ? 0 : departure(s, a, s->x, &at);
    if (!(dx <= SYM_TOL * R))
        return as_fail(s, AS_EINVAL,
                    "symmetry='axial': vertex %d is %.3g off the C_%d-symmetric positions (%s; tolerance %g R); "
                    "set s.symmetry='none' to break the symmetry",
                    at + s->index_base, dx, nphi, how, SYM_TOL);
    double dv = departure(s, a, s->v, &at);
    if (!(dv <= SYM_TOL * R))
        return as_fail(s, AS_EINVAL,
                    "symmetry='axial': vertex %d's velocity is %.3g off the C_%d-symmetric field (%s; tolerance %g R); "
                    "set s.symmetry='none' to break the symmetry",
                    at + s->index_base, dv, nphi, how, SYM_TOL);
    return AS_OK;
}

static void wedge_force(void *ud, const double *x, double *f)
{
    as_shell *s = ud;
    as_axial_forces(s, s->axial, x, f);
    s->axial->rows_ok = x == s->axial->x; /* its circle rows hold the wedge's x (an RK4 stage's are other) */
}

int as_set_symmetry(as_shell *s, int sym)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (sym != AS_SYM_NONE && sym != AS_SYM_AXIAL) return as_fail(s, AS_EINVAL, "symmetry must be 'none' or 'axial'");
    if (sym == s->symmetry) return AS_OK;
    if (sym == AS_SYM_NONE) {
        as_sym_sync(s);
        as_axial_free(s->axial);
        s->axial = NULL;
        s->symmetry = AS_SYM_NONE;
        return AS_OK;
    }
    as_axial *a = as_axial_new(s);
    if (!a) return as_fail(s, AS_ENOMEM, "symmetry='axial': out of memory");
    a->geom = a->kver_checked = (unsigned long)-1; /* nothing checked yet */
    int rc = check_subspace(s, a, "the current state");
    if (rc) {
        as_axial_free(a);
        return rc;
    }
    a->o = (as_ode){3 * a->nw, s->dyn.m, s->dyn.zeta, s->t, a->x, a->v, a->f, 0, wedge_force, s, a->work, 0, 1, NULL};
    s->axial = a;
    s->symmetry = AS_SYM_AXIAL;
    return AS_OK;
}

void as_sym_free(as_shell *s)
{
    as_axial_free(s->axial);
    s->axial = NULL;
}

/* o.f, kept between steps (verlet, gjf), was made for these (and for the
 * positions, which pack compares): K and l0, the pressure and fix_drift
 * (which the network's setter marks by s->f_valid, a flag the wedge's own
 * o.f does not see). Checked whenever the wedge is packed, so that
 * as_sym_sync never hands the network a force of another state. */
static void forces_follow(as_shell *s, as_axial *a)
{
    if (s->k_version != a->kver || s->pressure != a->p || s->dyn.fix_drift != a->fix_drift) a->o.f_valid = 0;
    a->kver = s->k_version, a->p = s->pressure, a->fix_drift = s->dyn.fix_drift;
}

/* The shell's state into the wedge, before a step: checked, then meridian
 * 0 and the poles taken (exactly the wedge if nothing moved them). */
static int pack(as_shell *s, as_axial *a)
{
    as_sync_velocity(s); /* a full-step v (after a relaxation or a cut) to exp's half step, as as_step does */
    int rc = check_subspace(s, a, a->synced_running ? "changed by a callback or a rule" : "changed since the last step");
    if (rc) return rc;
    as_axial_pack(s, a, s->x, a->x);
    as_axial_pack(s, a, s->v, a->v);
    a->rows_ok = 0;
    if (s->geom_version != a->geom) a->o.f_valid = 0; /* moved: the cached wedge force is stale */
    forces_follow(s, a);
    /* the per-orbit quantities were cached for the wedge of the last step;
     * a change made since (a callback scaling the shell, or one between
     * runs) would otherwise be read back as the old lengths */
    a->wver++;
    a->ahead = 1;
    return AS_OK;
}

void as_sym_sync(as_shell *s)
{
    as_axial *a = s->axial;
    if (!a || !a->ahead) return;
    as_axial_expand(s, a, a->x, s->x);
    as_axial_expand(s, a, a->v, s->v);
    as_touch_positions(s);
    /* a force the wedge keeps for its next step (verlet, gjf) is the
     * network's too: readers need no evaluation, a checkpoint stores it,
     * and a loaded shell's first step takes it back (take_forces) */
    if (a->o.f_valid) {
        as_axial_expand(s, a, a->f, s->f);
        as_forces_stamp(s);
    }
    a->geom = s->geom_version;
    a->synced_running = s->running; /* handed to callbacks, or the run is over */
    a->ahead = 0;
}

void as_state_sync(as_shell *s)
{
    as_sym_sync(s);
    as_resident_sync(s);
}

void as_state_release(as_shell *s)
{
    as_sym_sync(s);
    as_resident_release(s);
}

/* The wedge takes the network's current force when it has none (a shell
 * loaded from a checkpoint, cloned, or just switched to axial), as the run
 * that never stopped kept it: verlet and gjf keep the force of a step's
 * end, and with exp the watch's curvature pass made the next step's (as
 * the network's fused pass does). Bitwise the same step and no extra
 * evaluation. Only a force that is exactly the expansion of its meridian
 * (the one as_sym_sync wrote, from a valid wedge force) is taken, so a
 * network evaluation, which rounds otherwise, never replaces the wedge's;
 * a method whose wedge force was not valid at the sync (rk4) finds none. */
static void take_forces(as_shell *s, as_axial *a)
{
    int at;
    if (!as_forces_current(s) || departure(s, a, s->f, &at) != 0) return;
    as_axial_pack(s, a, s->f, a->f);
    a->o.f_valid = 1;
}


/* as_check_state's test on the wedge (each ring vertex counting nphi
 * times); on failure the shell gets the network's message, which names
 * the vertex. */
static int check_wedge(as_shell *s, const as_axial *a)
{
    /* the rings' rows, then the poles'; in 4 partial sums (one chain of
     * dependent additions costs more than the wedge's update; the sum only
     * decides divergence) */
    const double *x = a->x, *v = a->v;
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0, pole = 0;
    int n = 3 * a->nr, i = 0;
    for (; i + 4 <= n; i += 4) {
        s0 += x[i] * x[i] + v[i] * v[i], s1 += x[i + 1] * x[i + 1] + v[i + 1] * v[i + 1];
        s2 += x[i + 2] * x[i + 2] + v[i + 2] * v[i + 2], s3 += x[i + 3] * x[i + 3] + v[i + 3] * v[i + 3];
    }
    for (; i < n; i++) s0 += x[i] * x[i] + v[i] * v[i];
    for (i = n; i < 3 * a->nw; i++) pole += x[i] * x[i] + v[i] * v[i];
    double sum = a->nphi * ((s0 + s1) + (s2 + s3)) + pole;
    if (isfinite(sum) && sum <= s->runaway_length * s->runaway_length * s->nv) return AS_OK;
    as_sym_sync(s);
    return as_check_state(s);
}

int as_sym_step(as_shell *s)
{
    as_axial *a = s->axial;
    int rc, packed = !a->ahead;
    if (packed && (rc = pack(s, a))) return rc;
    forces_follow(s, a); /* (nothing changes while the wedge is ahead: callbacks run after as_sym_sync) */
    /* only from the network's state just packed: while the wedge is ahead,
     * s->f is the force of an older state that s->x still holds */
    if (packed && !a->o.f_valid) take_forces(s, a);
    as_ode *o = &a->o; /* the rest of the view is set once (as_set_symmetry) */
    long fe = o->force_evals;
    o->m = s->dyn.m, o->zeta = s->dyn.zeta, o->t = s->t;
    rc = as_ode_step(o, s->dyn.integrator, s->dyn.dt);
    /* the step moved x after its last force evaluation unless it kept that
     * force (verlet and gjf end with one at the new x) */
    a->rows_ok &= o->f_valid;
    s->t = o->t;
    s->step++;
    s->force_evals += o->force_evals - fe;
    a->wver++;
    return rc == AS_OK ? check_wedge(s, a) : (as_sym_sync(s), as_check_state(s));
}

/* The wedge's force at its positions, counted, and kept for its next step
 * (as a step's own evaluation would be). */
static void keep_wedge_force(as_shell *s, as_axial *a)
{
    wedge_force(s, a->x, a->f);
    a->o.f_valid = 1;
    a->o.force_evals++, s->force_evals++;
}

const double *as_sym_quantity(as_shell *s, int quantity)
{
    as_axial *a = s->axial;
    int packed = !a->ahead;
    if (packed && pack(s, a)) return NULL;
    /* the next step's forces are at these positions: taken back from a
     * state just packed, or computed now, with the curvature from the same
     * tangents and lengths (RK4 evaluates its own stages), as the network's
     * fused pass does */
    if (quantity == AS_Q_CURVATURE && !a->o.f_valid && s->dyn.integrator != AS_INT_RK4) {
        forces_follow(s, a);
        if (packed) take_forces(s, a);
        if (!a->o.f_valid) keep_wedge_force(s, a);
    }
    return as_axial_quantity(s, a, quantity);
}

/* Whether the wedge holds the network's positions: expanded from it at
 * the last sync and not moved since, or a network that is exactly the
 * expansion of its meridian 0 and whose K and l0 are the orbits' (a shell
 * loaded from a symmetric run's checkpoint, a clone), whose positions it
 * then takes: such a state packs without losing a bit, so its reader gets
 * the wedge's force, as the run that never stopped did there (a resume= of
 * a finished rk4 run reported another F_net). */
static int wedge_has_positions(as_shell *s, as_axial *a)
{
    if (s->geom_version == a->geom) return 1;
    int at;
    if ((s->k_version != a->kver_checked && orbit_mismatch(s, a->nphi) >= 0) || departure(s, a, s->x, &at) != 0)
        return 0;
    as_axial_pack(s, a, s->x, a->x);
    a->rows_ok = 0;
    a->wver++; /* (the per-orbit quantities were of other positions) */
    a->o.f_valid = 0;
    a->geom = s->geom_version;
    return 1;
}

/* The forces for a reader (a view, a hook's needs, the net force) on the
 * symmetric path: made on the wedge and kept there for its next step, and
 * expanded into the network's forces, as a step's end would. A network
 * evaluation rounds otherwise, the wedge could not take it back, and a
 * hook that only reads s.force cost an evaluation more a step (RK4's
 * first stage takes the kept force too). Only while the network holds
 * exactly the wedge's expansion (wedge_has_positions): the read never
 * projects a state a callback moved nor converts a marked velocity; any
 * other state's forces are the network's. */
void as_forces_for_reader(as_shell *s)
{
    as_axial *a = s->axial;
    if (a && !a->ahead && !as_forces_current(s) && wedge_has_positions(s, a)) {
        forces_follow(s, a);
        if (!a->o.f_valid) keep_wedge_force(s, a);
        as_axial_expand(s, a, a->f, s->f);
        as_forces_stamp(s);
    }
    as_forces(s);
}

/* The steady test's speed, always from the wedge: after a callback has
 * expanded it, the network's as_shape_speed rounds differently, and a hook
 * that only reads the state moved the step where the run stopped. A state
 * a callback took off the subspace falls back to the network's speed (the
 * next step refuses it). */
double as_sym_shape_speed(as_shell *s)
{
    as_axial *a = s->axial;
    if (!a->ahead) {
        if (pack(s, a)) {
            s->err[0] = 0; /* the refusal is the next step's to report; a steady stop is no error */
            return as_shape_speed(s);
        }
        /* packed here, the next step packs nothing: it takes the network's
         * force now, as as_sym_step does (a resume= from a save on a steady
         * check step, whose s:is_steady packed: its first step evaluated
         * the force the file held, one force evaluation more) */
        forces_follow(s, a);
        if (!a->o.f_valid) take_forces(s, a);
    }
    return as_axial_shape_speed(s, a);
}
