/* Adaptive embedded Runge-Kutta pairs with dense output (Bogacki-Shampine
 * 3(2), Dormand-Prince 5(4)), event location for the threshold watches, and
 * the per-shell numerics settings and switch counters that serve them.
 *
 * Switching is a discontinuity of the force: a step that straddles a
 * crossing integrates the wrong force over part of the step and fixes the
 * switching time to the step grid. Here the step is cut at the earliest
 * crossing instead (on the dense output, or by bisection of a fixed step),
 * the watches switch there, and integration restarts from that time. */
#include "activeshell.h"
#include "internal.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the pairs ---- */

#define MAXS 7

typedef struct tableau {
    int stages;
    int q;              /* order of the lower solution: the step control exponent is 1/(q+1) */
    double c[MAXS];     /* the nodes: unread (the forces do not depend on t), kept so each tableau reads whole */
    double a[MAXS][MAXS];
    double e[MAXS];     /* b - b_hat: the error estimate is h sum e_i k_i */
} tableau;

/* Both are first-same-as-last: the last stage is the new solution, so its
 * derivative starts the next step. */
static const tableau BS32 = {
    4, 2,
    {0, 0.5, 0.75, 1},
    {{0}, {0.5}, {0, 0.75}, {2.0 / 9, 1.0 / 3, 4.0 / 9}},
    {-5.0 / 72, 1.0 / 12, 1.0 / 9, -1.0 / 8},
};

static const tableau DOPRI5 = {
    7, 4,
    {0, 0.2, 0.3, 0.8, 8.0 / 9, 1, 1},
    {{0},
     {0.2},
     {3.0 / 40, 9.0 / 40},
     {44.0 / 45, -56.0 / 15, 32.0 / 9},
     {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
     {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
     {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}},
    {71.0 / 57600, 0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200, 22.0 / 525, -1.0 / 40},
};

/* Hairer's continuous extension of DOPRI5 (contd5), order 4. */
static const double DENSE5[MAXS] = {-12715105075.0 / 11282082432.0, 0, 87487479700.0 / 32700410799.0,
                                    -10690763975.0 / 1880347072.0,  701980252875.0 / 199316789632.0,
                                    -1453857185.0 / 822651844.0,    69997945.0 / 29380423.0};

struct as_adapt {
    int method, n;
    const tableau *tb;
    double rtol, atol, hmax;
    as_adapt_stats st;
    double *x0, *v0, *x1, *v1, *f1; /* the last step's ends; F at its end */
    double *kx[MAXS], *kv[MAXS];    /* stage derivatives: velocities, accelerations */
    double *mem;
};

/* The stages' memory is counted against the shells' cap (as_counted_calloc). */
static size_t adapt_doubles(const as_adapt *a) { return (5 + 2 * (size_t)a->tb->stages) * (size_t)a->n; }

static as_adapt *adapt_new(int integrator, int n, char *err, size_t errlen)
{
    if (!as_integrator_adaptive(integrator) || n <= 0) {
        snprintf(err, errlen, "%s: not an adaptive method", as_integrator_name(integrator));
        return NULL;
    }
    as_adapt *a = calloc(1, sizeof *a);
    if (!a) {
        snprintf(err, errlen, "%s: out of memory", as_integrator_name(integrator));
        return NULL;
    }
    a->method = integrator;
    a->n = n;
    a->tb = integrator == AS_INT_DOPRI5 ? &DOPRI5 : &BS32;
    a->rtol = 1e-6, a->atol = 1e-9, a->hmax = INFINITY;
    int s = a->tb->stages;
    a->mem = as_counted_calloc(adapt_doubles(a), sizeof(double), as_integrator_name(integrator), err, errlen);
    if (!a->mem) {
        free(a);
        return NULL;
    }
    double *p = a->mem;
    a->x0 = p, p += n;
    a->v0 = p, p += n;
    a->x1 = p, p += n;
    a->v1 = p, p += n;
    a->f1 = p, p += n;
    for (int i = 0; i < s; i++) {
        a->kx[i] = p, p += n;
        a->kv[i] = p, p += n;
    }
    return a;
}

as_adapt *as_adapt_new(int integrator, int n)
{
    char err[160];
    return adapt_new(integrator, n, err, sizeof err);
}

void as_adapt_free(as_adapt *a)
{
    if (!a) return;
    as_counted_free(a->mem, adapt_doubles(a), sizeof(double));
    free(a);
}

void as_adapt_set(as_adapt *a, double rtol, double atol, double hmax)
{
    AS_NEED(a, NULL, NULL, 0, );
    a->rtol = rtol, a->atol = atol, a->hmax = hmax;
}

as_adapt_stats as_adapt_get_stats(const as_adapt *a)
{
    AS_NEED(a, NULL, NULL, 0, (as_adapt_stats){0});
    return a->st;
}

static void ode_eval(as_ode *o, const double *x, double *f)
{
    o->force(o->ud, x, f);
    o->force_evals++;
}

/* Stages 2..s of a step h from (x0, v0); the last one is left in x1, v1
 * with its force in f1. Returns the scaled RMS error. */
static double attempt(as_adapt *a, as_ode *o, double h)
{
    const tableau *tb = a->tb;
    const int n = a->n, S = tb->stages;
    const double m = o->m, z = o->zeta;
    for (int i = 1; i < S; i++) {
        const double *ai = tb->a[i];
        for (int j = 0; j < n; j++) {
            double dx = 0, dv = 0;
            for (int l = 0; l < i; l++) dx += ai[l] * a->kx[l][j], dv += ai[l] * a->kv[l][j];
            a->x1[j] = a->x0[j] + h * dx;
            a->v1[j] = a->v0[j] + h * dv;
        }
        double *f = i == S - 1 ? a->f1 : a->kv[i];
        ode_eval(o, a->x1, f);
        for (int j = 0; j < n; j++) {
            a->kx[i][j] = a->v1[j];
            a->kv[i][j] = (f[j] - z * a->v1[j]) / m;
        }
    }
    double sum = 0;
    for (int j = 0; j < n; j++) {
        double ex = 0, ev = 0;
        for (int l = 0; l < S; l++) ex += tb->e[l] * a->kx[l][j], ev += tb->e[l] * a->kv[l][j];
        double sx = a->atol + a->rtol * fmax(fabs(a->x0[j]), fabs(a->x1[j]));
        double sv = a->atol + a->rtol * fmax(fabs(a->v0[j]), fabs(a->v1[j]));
        ex *= h / sx, ev *= h / sv;
        sum += ex * ex + ev * ev;
    }
    return sqrt(sum / (2.0 * n));
}

int as_adapt_step(as_adapt *a, as_ode *o, double *hp, double tmax)
{
    AS_NEED(a, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(o, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(hp, NULL, NULL, 0, AS_EINVAL);
    if (as_ode_null(o, __func__, 0)) return AS_EINVAL; /* (no workspace: the pair has its own) */
    if (o->n != a->n) {
        as_refuse(NULL, NULL, 0, "as_adapt_step: the system has %d coordinates, the pair was made for %d", o->n, a->n);
        return AS_EINVAL;
    }
    const int n = a->n;
    const double m = o->m, z = o->zeta, expo = 1.0 / (a->tb->q + 1);
    if (!o->f_valid) {
        ode_eval(o, o->x, o->f);
        o->f_valid = 1;
    }
    memcpy(a->x0, o->x, n * sizeof(double));
    memcpy(a->v0, o->v, n * sizeof(double));
    for (int j = 0; j < n; j++) {
        a->kx[0][j] = a->v0[j];
        a->kv[0][j] = (o->f[j] - z * a->v0[j]) / m;
    }
    double h = fmin(*hp, a->hmax);
    int rejected = 0;
    for (;;) {
        if (!(h > 0) || h < 1e-14 * fmax(1.0, fabs(o->t))) return AS_EDIVERGED;
        int last = o->t + h >= tmax - 1e-12 * fmax(1.0, fabs(tmax));
        double hs = last ? tmax - o->t : h;
        if (!(hs > 0)) return AS_EINVAL;
        double err = attempt(a, o, hs);
        if (err <= 1) {
            double fac = err > 0 ? 0.9 * pow(err, -expo) : 10;
            fac = fmin(10, fmax(0.2, fac));
            if (rejected) fac = fmin(fac, 1);
            /* a step cut short at tmax says little about the next one */
            *hp = fmin(a->hmax, last ? fmax(h, hs * fac) : hs * fac);
            memcpy(o->x, a->x1, n * sizeof(double));
            memcpy(o->v, a->v1, n * sizeof(double));
            memcpy(o->f, a->f1, n * sizeof(double));
            o->f_valid = 1;
            a->st.t0 = o->t;
            a->st.h = hs;
            a->st.accepted++;
            o->t = last ? tmax : o->t + hs;
            return AS_OK;
        }
        a->st.rejected++;
        rejected = 1;
        /* NaN (a state blown up by a too long step) shrinks as hard as allowed */
        h = hs * (err > 1 ? fmax(0.2, 0.9 * pow(err, -expo)) : 0.2);
    }
}

void as_adapt_dense(const as_adapt *a, double t, double *x, double *v)
{
    AS_NEED(a, NULL, NULL, 0, );
    const int n = a->n;
    const double h = a->st.h, th = h > 0 ? (t - a->st.t0) / h : 1, th1 = 1 - th;
    if (a->method == AS_INT_DOPRI5) {
        /* y0 + th (dy + th1 (r3 + th (r4 + th1 r5))) per component */
        for (int pass = 0; pass < 2; pass++) {
            double *out = pass ? v : x;
            if (!out) continue;
            const double *y0 = pass ? a->v0 : a->x0, *y1 = pass ? a->v1 : a->x1;
            double *const *k = pass ? a->kv : a->kx;
            for (int j = 0; j < n; j++) {
                double dy = y1[j] - y0[j], r3 = h * k[0][j] - dy, r4 = dy - h * k[6][j] - r3, r5 = 0;
                for (int l = 0; l < 7; l++) r5 += DENSE5[l] * k[l][j];
                out[j] = y0[j] + th * (dy + th1 * (r3 + th * (r4 + th1 * h * r5)));
            }
        }
        return;
    }
    /* bs32: cubic Hermite through both ends and their derivatives */
    const double h00 = (1 + 2 * th) * th1 * th1, h10 = th * th1 * th1, h01 = th * th * (3 - 2 * th),
                 h11 = -th * th * th1;
    const int S = a->tb->stages;
    for (int j = 0; j < n; j++) {
        if (x) x[j] = h00 * a->x0[j] + h * h10 * a->kx[0][j] + h01 * a->x1[j] + h * h11 * a->kx[S - 1][j];
        if (v) v[j] = h00 * a->v0[j] + h * h10 * a->kv[0][j] + h01 * a->v1[j] + h * h11 * a->kv[S - 1][j];
    }
}

/* ---- per-shell numerics: settings, workspace, switch counters ---- */

typedef struct numerics {
    as_numerics_def def;
    as_numerics_stats st;
    as_adapt *adapt;      /* for the selected adaptive method, made on first use */
    double *xs, *vs, *fs; /* a saved state (3 nv each) */
    double *Kprev, *last_t;
    long *count, *fast;
    unsigned long kver;
    double *mem;
    size_t nmem, ncount; /* doubles of mem, longs of count and fast: counted (as_counted_calloc) */
    /* the last adaptive step's end, for a landing on tmax (as_adapt_land) */
    double step_end_t;
    unsigned long step_end_geom;
    /* a run landed on tmax: the full step's end it interpolated from (x, v,
     * f: 3 nv each, counted), taken back by the next run while the landed
     * state (its t, step and the hash of x and v) is untouched */
    double *full, full_t, landed_t;
    long landed_step;
    uint64_t landed_hash;
    int landed;
    int ncount_full; /* nv of full */
} numerics;

as_numerics_def as_default_numerics(void)
{
    as_numerics_def d = {1e-6, 1e-9, INFINITY, 0, 1e-6, 4, 1.0};
    return d;
}

/* After every step: which springs changed K since the last look, and
 * whether any did so again within chatter_dt of its previous switch. */
static int observe(as_shell *s, void *ud)
{
    numerics *nm = ud;
    if (s->k_version == nm->kver) return AS_HOOK_CONTINUE;
    nm->kver = s->k_version;
    for (int i = 0; i < s->ns; i++) {
        if (s->K[i] == nm->Kprev[i]) continue;
        nm->Kprev[i] = s->K[i];
        nm->count[i]++;
        nm->st.switches++;
        if (s->t - nm->last_t[i] < nm->def.chatter_dt && ++nm->fast[i] == 1) { /* a new chattering spring */
            nm->st.chattering++;
            if (nm->st.chattering == 1) nm->st.chatter_t = s->t;
        }
        nm->last_t[i] = s->t;
    }
    return AS_HOOK_CONTINUE;
}

static void numerics_free(void *ud)
{
    numerics *nm = ud;
    if (!nm) return;
    as_adapt_free(nm->adapt);
    as_counted_free(nm->mem, nm->nmem, sizeof(double));
    if (nm->full) as_counted_free(nm->full, 9 * (size_t)nm->ncount_full, sizeof(double));
    as_counted_free(nm->count, nm->ncount, sizeof(long));
    as_counted_free(nm->fast, nm->ncount, sizeof(long));
    free(nm);
}

static numerics *find(const as_shell *s)
{
    return s->numerics;
}

static int numerics_clone(as_shell *to, const as_shell *from);

static numerics *install(as_shell *s)
{
    numerics *nm = find(s);
    if (nm) return nm;
    size_t n = 3 * (size_t)s->nv, ns = (size_t)s->ns;
    nm = calloc(1, sizeof *nm);
    if (!nm) {
        snprintf(s->err, sizeof s->err, "numerics: out of memory");
        return NULL;
    }
    nm->nmem = 3 * n + 2 * ns, nm->ncount = ns;
    if (!(nm->mem = as_counted_calloc(nm->nmem, sizeof(double), "numerics", s->err, sizeof s->err))
        || !(nm->count = as_counted_calloc(ns, sizeof(long), "numerics", s->err, sizeof s->err))
        || !(nm->fast = as_counted_calloc(ns, sizeof(long), "numerics", s->err, sizeof s->err))) {
        numerics_free(nm);
        return NULL;
    }
    nm->def = as_default_numerics();
    nm->st.chatter_t = NAN;
    nm->xs = nm->mem, nm->vs = nm->xs + n, nm->fs = nm->vs + n;
    nm->Kprev = nm->fs + n, nm->last_t = nm->Kprev + ns;
    memcpy(nm->Kprev, s->K, ns * sizeof(double));
    for (size_t i = 0; i < ns; i++) nm->last_t[i] = -INFINITY;
    nm->kver = s->k_version;
    /* a field of the shell, not a hook: no script can see or remove it */
    s->numerics = nm;
    s->numerics_free = numerics_free;
    s->numerics_after_step = observe;
    s->numerics_clone = numerics_clone;
    return nm;
}

int as_set_numerics(as_shell *s, const as_numerics_def *d)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(d, s, NULL, 0, AS_EINVAL);
    const char *bad = !(d->rtol >= 0) || !isfinite(d->rtol)          ? "rtol must be finite and >= 0"
                      : !(d->atol >= 0) || !isfinite(d->atol)        ? "atol must be finite and >= 0"
                      : !(d->rtol > 0 || d->atol > 0)                ? "rtol and atol cannot both be 0"
                      /* as_adapt_step gives up below 1e-14 max(1, |t|) */
                      : !(d->hmax >= 1e-12)                          ? "hmax must be >= 1e-12 (a shorter step is an underflow)"
                      : !(d->event_tol >= DBL_MIN) || !isfinite(d->event_tol) ? "event_tol must be finite and > 0 (not denormal)"
                      : d->samples < 1 || d->samples > 1000          ? "samples must be in 1..1000"
                      : !(d->chatter_dt >= 0) || !isfinite(d->chatter_dt) ? "chatter_dt must be finite and >= 0"
                                                                     : NULL;
    if (bad) {
        snprintf(s->err, sizeof s->err, "numerics: %s", bad);
        return AS_EINVAL;
    }
    numerics *nm = install(s);
    if (!nm) return AS_ENOMEM;
    nm->def = *d;
    if (!d->locate) s->step_rest = 0;
    if (nm->adapt) as_adapt_set(nm->adapt, d->rtol, d->atol, d->hmax);
    return AS_OK;
}

as_numerics_def as_get_numerics(as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, (as_numerics_def){0}); /* rtol = atol = 0: never a setting */
    numerics *nm = find(s);
    return nm ? nm->def : as_default_numerics();
}

as_numerics_stats as_get_numerics_stats(as_shell *s)
{
    numerics *nm = s ? find(s) : NULL;
    as_numerics_stats z = {0, 0, 0, 0, 0, 0, NAN};
    AS_NEED(s, NULL, NULL, 0, z);
    if (!nm) return z;
    if (nm->adapt) {
        as_adapt_stats a = as_adapt_get_stats(nm->adapt);
        nm->st.accepted = a.accepted, nm->st.rejected = a.rejected;
    }
    return nm->st;
}

const long *as_switch_counts(as_shell *s, const long **fast)
{
    if (!s && fast) *fast = NULL;
    AS_NEED(s, NULL, NULL, 0, NULL);
    numerics *nm = find(s);
    if (fast) *fast = nm ? nm->fast : NULL;
    return nm ? nm->count : NULL;
}

/* ---- event location ---- */

static int located(const as_watch *w)
{
    return w->primed && !w->trigger;
}

static int any_located(const as_shell *s)
{
    for (int i = 0; i < s->ncb; i++)
        if (s->cb[i].type == AS_CB_WATCH && !s->cb[i].dead && located(&s->cb[i])) return 1;
    return 0;
}

/* 1 if some spring of a located watch is on the other side of its
 * threshold than the watch last saw it, at the current positions. */
static int crossed(as_shell *s)
{
    int found = 0, was = s->in_step;
    /* in a step, as_quantity computes curvature alone, not fused with the
     * forces at these trial positions */
    s->in_step = 1;
    for (int i = 0; i < s->ncb && !found; i++) {
        const as_watch *w = &s->cb[i];
        if (w->type != AS_CB_WATCH || w->dead || !located(w)) continue;
        found = as_sides_changed(s, as_quantity(s, w->quantity), w->side, w->threshold);
    }
    s->in_step = was;
    return found;
}

static void save_state(as_shell *s, numerics *nm)
{
    size_t n = 3 * (size_t)s->nv * sizeof(double);
    as_forces(s);
    memcpy(nm->xs, s->x, n);
    memcpy(nm->vs, s->v, n);
    memcpy(nm->fs, s->f, n);
}

/* Back to the saved state, its forces cached again. */
static void restore_state(as_shell *s, numerics *nm, double t, long step)
{
    size_t n = 3 * (size_t)s->nv * sizeof(double);
    memcpy(s->x, nm->xs, n);
    memcpy(s->v, nm->vs, n);
    memcpy(s->f, nm->fs, n);
    as_ode o = {0};
    o.f_valid = 1;
    o.t = t;
    as_shell_ode_sync(s, &o);
    s->step = step;
    s->v_full = 0; /* saved after as_sync_velocity */
}

/* A fixed step of h; if a watched quantity changed side in it, the step is
 * cut by bisection of its length to end within event_tol after the
 * earliest crossing, and the rest of it is taken as the next step, so that
 * the time grid stays that of dt. Sees only crossings still standing at
 * the end of the step. */
static int bisect_step(as_shell *s, numerics *nm, double h)
{
    const double t0 = s->t, tol = nm->def.event_tol;
    const long step0 = s->step;
    as_sync_velocity(s);
    save_state(s, nm);
    int rc = as_step_dt(s, h);
    double cut = h;
    if (!rc && crossed(s)) {
        long fe0 = s->force_evals;
        double lo = 0, hi = h;
        while (hi - lo > tol && !rc) {
            double mid = 0.5 * (lo + hi);
            if (mid <= lo || mid >= hi) break; /* no double between: as close as the arithmetic gets */
            restore_state(s, nm, t0, step0);
            if (!(rc = as_step_dt(s, mid))) {
                if (crossed(s)) hi = mid;
                else lo = mid;
            }
        }
        if (!rc && hi != h) {
            restore_state(s, nm, t0, step0);
            rc = as_step_dt(s, hi);
        }
        cut = hi;
        nm->st.events++;
        nm->st.locate_evals += s->force_evals - fe0;
    }
    s->step_rest = h - cut;
    return rc;
}

/* Where an adaptive step failed on a non-finite state: the error of every
 * try is NaN, so the step shrank to its underflow, and the message blamed
 * the tolerances. Names the pressure, else the first vertex whose
 * position, then velocity, then force is not finite (the state the step
 * started from, which a failed step leaves), as the fixed steps' message
 * names its vertex; 0 if all are finite. */
static int nonfinite_state(as_shell *s, int method)
{
    const char *name = as_integrator_name(method);
    s->div_vertex = -1;
    if (!isfinite(s->pressure)) {
        snprintf(s->err, sizeof s->err, "diverged at t=%.6g (step %ld): non-finite pressure (%g) with %s", s->t,
                 s->step, s->pressure, name);
        return 1;
    }
    static const char *const what[3] = {"position", "velocity", "force"};
    const double *const arr[3] = {s->x, s->v, s->f};
    for (int w = 0; w < 3; w++)
        for (int vi = 0; vi < s->nv; vi++) {
            const double *q = arr[w] + 3 * (size_t)vi;
            if (isfinite(q[0]) && isfinite(q[1]) && isfinite(q[2])) continue;
            s->div_vertex = vi;
            snprintf(s->err, sizeof s->err,
                     "diverged at t=%.6g (step %ld) near vertex %d: non-finite %s (%g, %g, %g) with %s", s->t, s->step,
                     vi + s->index_base, what[w], q[0], q[1], q[2], name);
            return 1;
        }
    return 0;
}

static int adaptive_step(as_shell *s, numerics *nm, double tmax)
{
    int method = s->dyn.integrator;
    if (!nm->adapt || nm->adapt->method != method) {
        as_adapt_free(nm->adapt);
        if (!(nm->adapt = adapt_new(method, 3 * s->nv, s->err, sizeof s->err))) return AS_ENOMEM;
        as_adapt_set(nm->adapt, nm->def.rtol, nm->def.atol, nm->def.hmax);
    }
    as_adapt_take_back(s); /* (s:step after a run that landed on tmax) */
    s->in_step = 1;
    as_ode o = as_shell_ode(s);
    double h = s->dyn.dt;
    /* a dt this method did not write (the first adaptive step, or a caller
     * who set s.dt since) is the caller's: a fixed method chosen later
     * takes it back (as_set_integrator) */
    if (s->dyn.dt != s->dt_adapted) s->dt_asked = s->dyn.dt;
    /* never cut to land on tmax: the run that goes on past it takes this
     * same step, so a run stopped at tmax lands there on this step's dense
     * output instead (as_adapt_land), and its continuation is that run */
    (void)tmax;
    int rc = as_adapt_step(nm->adapt, &o, &h, INFINITY);
    s->in_step = 0;
    if (rc) {
        if (nonfinite_state(s, method)) return AS_EDIVERGED;
        snprintf(s->err, sizeof s->err,
                 "%s: step size underflow at t=%.6g: no step down to %.3g met rtol = %g, atol = %g (the state diverges, "
                 "or the tolerances are too tight for doubles)",
                 as_integrator_name(method), s->t, 1e-14 * fmax(1.0, fabs(s->t)), nm->def.rtol, nm->def.atol);
        return AS_EDIVERGED;
    }
    s->dyn.dt = h;
    s->dt_adapted = h;
    s->step_rest = 0; /* a fixed step's rest (cut at a switch) means nothing once the steps adapt */
    as_shell_ode_sync(s, &o);
    s->step++;
    return as_check_state(s);
}

/* After an adaptive step: scans its dense output at `samples` points for a
 * side change (so that a crossing that reverses inside the step is seen if
 * it spans a sample), then bisects the first bracket to event_tol and
 * moves the state there. */
static int locate_dense(as_shell *s, numerics *nm)
{
    const as_adapt_stats a = as_adapt_get_stats(nm->adapt);
    const int S = nm->def.samples;
    const double tol = nm->def.event_tol;
    double lo = 0, hi = -1;
    save_state(s, nm); /* the step's end, forces cached */
    for (int j = 1; j < S && hi < 0; j++) {
        as_adapt_dense(nm->adapt, a.t0 + a.h * j / S, s->x, NULL);
        as_touch_positions(s);
        if (crossed(s)) hi = (double)j / S;
        else lo = (double)j / S;
    }
    if (hi < 0) {
        if (S > 1) restore_state(s, nm, s->t, s->step);
        if (!crossed(s)) return AS_OK;
        hi = 1;
    }
    while ((hi - lo) * a.h > tol) {
        double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break; /* no double between: as close as the arithmetic gets */
        as_adapt_dense(nm->adapt, a.t0 + a.h * mid, s->x, NULL);
        as_touch_positions(s);
        if (crossed(s)) hi = mid;
        else lo = mid;
    }
    if (hi == 1) {
        restore_state(s, nm, s->t, s->step);
    } else {
        as_adapt_dense(nm->adapt, a.t0 + a.h * hi, s->x, s->v);
        as_touch_positions(s);
        s->t = a.t0 + a.h * hi;
    }
    nm->st.events++;
    return AS_OK;
}

/* The hash of the state a landing left: x and v, bit for bit */
static uint64_t landed_hash(const as_shell *s)
{
    const unsigned char *p[2] = {(const unsigned char *)s->x, (const unsigned char *)s->v};
    size_t n = 3 * (size_t)s->nv * sizeof(double);
    uint64_t h = 0xcbf29ce484222325ULL; /* FNV-1a 64 */
    for (int k = 0; k < 2; k++)
        for (size_t i = 0; i < n; i++) h = (h ^ p[k][i]) * 0x100000001b3ULL;
    return h;
}

static int landing_untouched(const as_shell *s, const numerics *nm)
{
    return nm->landed && s->t == nm->landed_t && s->step == nm->landed_step && as_integrator_adaptive(s->dyn.integrator) &&
           landed_hash(s) == nm->landed_hash;
}

int as_adapt_land(as_shell *s, double tmax)
{
    numerics *nm = find(s);
    if (!nm || !nm->adapt || !as_integrator_adaptive(s->dyn.integrator) || !(s->t > tmax)) return 0;
    as_adapt_stats a = as_adapt_get_stats(nm->adapt);
    /* the state is the last adaptive step's end, untouched since (a
     * callback that moved it, or a located event, keeps its state) */
    if (s->t != nm->step_end_t || s->geom_version != nm->step_end_geom || !(a.t0 < tmax) || a.t0 + a.h != s->t) return 0;
    size_t n = 3 * (size_t)s->nv;
    if (!nm->full) {
        char why[160];
        if (!(nm->full = as_counted_calloc(3 * n, sizeof(double), "numerics", why, sizeof why))) return 0; /* stays past tmax */
        nm->ncount_full = s->nv;
    }
    as_forces(s); /* (cached: the step's own) */
    memcpy(nm->full, s->x, n * sizeof(double));
    memcpy(nm->full + n, s->v, n * sizeof(double));
    memcpy(nm->full + 2 * n, s->f, n * sizeof(double));
    nm->full_t = s->t;
    as_adapt_dense(nm->adapt, tmax, s->x, s->v);
    as_touch_positions(s);
    as_touch_velocities(s);
    s->t = tmax;
    nm->landed = 1;
    nm->landed_t = s->t;
    nm->landed_step = s->step;
    nm->landed_hash = landed_hash(s);
    return 1;
}

int as_adapt_take_back(as_shell *s)
{
    numerics *nm = find(s);
    if (!nm || !nm->landed) return 0;
    int back = landing_untouched(s, nm);
    nm->landed = 0;
    if (!back) return 0;
    size_t n = 3 * (size_t)s->nv;
    memcpy(s->x, nm->full, n * sizeof(double));
    memcpy(s->v, nm->full + n, n * sizeof(double));
    memcpy(s->f, nm->full + 2 * n, n * sizeof(double));
    as_touch_velocities(s);
    as_ode o = {0};
    o.f_valid = 1;
    o.t = nm->full_t;
    as_shell_ode_sync(s, &o); /* (positions moved, forces cached) */
    nm->step_end_t = s->t;
    nm->step_end_geom = s->geom_version;
    return 1;
}

const double *as_adapt_landing(const as_shell *s, double *t_full)
{
    const numerics *nm = find(s);
    if (!nm || !landing_untouched(s, nm)) return NULL;
    *t_full = nm->full_t;
    return nm->full;
}

int as_adapt_set_landing(as_shell *s, double t_full, const double *full)
{
    numerics *nm = find(s);
    if (!nm && !(nm = install(s))) return AS_ENOMEM;
    size_t n = 3 * (size_t)s->nv; /* (a shell's nv never changes: full, once made, fits) */
    if (!nm->full && !(nm->full = as_counted_calloc(3 * n, sizeof(double), "numerics", s->err, sizeof s->err)))
        return AS_ENOMEM;
    nm->ncount_full = s->nv;
    memcpy(nm->full, full, 3 * n * sizeof(double));
    nm->full_t = t_full;
    nm->landed = 1;
    nm->landed_t = s->t;
    nm->landed_step = s->step;
    nm->landed_hash = landed_hash(s);
    return AS_OK;
}

/* A clone keeps a landing on tmax, as a checkpoint does (format 10): the
 * clone run on is the original run on, bit for bit. (The settings are
 * not kept: a clone has the defaults, as a loaded shell has.) */
static int numerics_clone(as_shell *to, const as_shell *from)
{
    double t_full;
    const double *full = as_adapt_landing(from, &t_full);
    return full ? as_adapt_set_landing(to, t_full, full) : AS_OK;
}

int as_advance(as_shell *s, double tmax)
{
    numerics *nm = find(s);
    if (nm && nm->landed && !as_integrator_adaptive(s->dyn.integrator)) nm->landed = 0; /* a fixed method goes on from the landing */
    int fixed = !as_integrator_adaptive(s->dyn.integrator);
    if (fixed && (!nm || !nm->def.locate || !any_located(s))) {
        as_sync_velocity(s);
        return as_step_dt(s, s->dyn.dt); /* in a run, possibly on the grid (resident.c) */
    }
    /* located and adaptive steps read and restore s->x, s->v: never on the grid */
    as_resident_release(s);
    as_sync_velocity(s);
    int allowed = s->res_allowed, rc;
    s->res_allowed = 0;
    if (fixed) {
        rc = bisect_step(s, nm, s->step_rest > 0 ? s->step_rest : s->dyn.dt);
    } else if (!nm && !(nm = install(s))) {
        rc = AS_ENOMEM;
    } else {
        rc = adaptive_step(s, nm, tmax);
        if (!rc && any_located(s)) rc = locate_dense(s, nm);
        nm->step_end_t = s->t; /* (where a located event left it: a landing needs the step's own end) */
        nm->step_end_geom = s->geom_version;
    }
    s->res_allowed = allowed;
    return rc;
}

int as_locate_on_wedge(as_shell *s)
{
    numerics *nm = find(s);
    if (!s->symmetry || !nm || !nm->def.locate) return 0;
    snprintf(s->err, sizeof s->err,
             "symmetry='axial' does not locate switches inside a step (locate=true); set s.symmetry='none'");
    return 1;
}

/* One step of the selected method, then a finiteness check. */
int as_step(as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (s->running) { /* a callback of this shell's run: the run's step is under way */
        snprintf(s->err, sizeof s->err, "shell is running (a callback cannot step or run its own shell)");
        return AS_EBUSY;
    }
    if (s->symmetry) { /* the wedge's step, then the network expanded (symmetry.c) */
        if (as_locate_on_wedge(s)) return AS_EINVAL;
        int rc = as_sym_step(s);
        as_sym_sync(s);
        return rc;
    }
    if (as_integrator_adaptive(s->dyn.integrator)) return as_advance(s, INFINITY);
    return as_step_dt(s, s->dyn.dt);
}
