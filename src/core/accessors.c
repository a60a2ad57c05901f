/* The public accessors of the opaque shell: reads of its state and the
 * setters that keep its caches valid (a write of x bumps the geometry
 * version, of K the spring version, so no stale force or curvature is
 * ever reused). */
#include "activeshell.h"
#include "internal.h"

#include <float.h>
#include <math.h>
#include <time.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

volatile sig_atomic_t as_interrupted = 0;

void as_interrupt(int on)
{
    as_interrupted = on != 0;
}

int as_interrupt_pending(void)
{
    return as_interrupted;
}

/* Monotonic, so timings never jump with the wall clock. */
double as_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* A read of a NULL shell answers its failure value (-1, NaN, NULL, a
 * struct of zeros), the message in as_error(NULL). */
int as_vertex_count(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, -1); return s->nv; }
int as_spring_count(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, -1); return s->ns; }
double as_time(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, NAN); return s->t; }
long as_step_count(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, -1); return s->step; }
double as_get_pressure(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, NAN); return s->pressure; }
void as_set_pressure(as_shell *s, double p) { AS_NEED(s, NULL, NULL, 0, ); s->pressure = p; }
const double *as_positions(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, NULL); return s->x; }
const double *as_velocities(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, NULL); return s->v; }
const double *as_spring_constants(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, NULL); return s->K; }
const double *as_rest_lengths(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, NULL); return s->l0; }
long long as_force_evals(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, -1); return s->force_evals; }
as_dynamics as_get_dynamics(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, (as_dynamics){0});
    return s->dyn;
}

/* The last refusal of a NULL argument on this thread (as_error(NULL)),
 * or of another call without a shell to hold its message:
 * per thread, so that one thread's slip is not read as another's. */
static _Thread_local char null_err[256];

const char *as_error(const as_shell *s) { return s ? s->err : null_err; }

void as_refuse(as_shell *s, char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(null_err, sizeof null_err, fmt, ap);
    va_end(ap);
    if (s) snprintf(s->err, sizeof s->err, "%s", null_err);
    if (err && errlen) snprintf(err, errlen, "%s", null_err);
}

void as_null_arg(as_shell *s, char *err, size_t errlen, const char *fn, const char *arg)
{
    as_refuse(s, err, errlen, "%s: %s is NULL", fn, arg);
}

void as_spring_ends(const as_shell *s, int spring, int *a, int *b)
{
    int ok = s && spring >= 0 && spring < s->ns;
    if (!s) as_null_arg(NULL, NULL, 0, __func__, "s");
    if (a) *a = ok ? s->sa[spring] : -1;
    if (b) *b = ok ? s->sb[spring] : -1;
}

/* What is wrong with d for any shell, or NULL: as_set_dynamics refuses
 * it, and the checkpoint loader a file that holds it. */
const char *as_dynamics_problem(const as_dynamics *d)
{
    return !(d->m > 0) || !isfinite(d->m)                                ? "m must be finite and > 0"
           : !(d->zeta >= 0) || !isfinite(d->zeta)                       ? "zeta must be finite and >= 0"
           : !(d->dt >= DBL_MIN) || !isfinite(d->dt)                     ? "dt must be finite and at least 2.2e-308 (a normal double)"
           : d->integrator < 0 || d->integrator >= AS_INT_COUNT          ? "unknown integrator"
           : (d->exact_angle != 0 && d->exact_angle != 1)                ? "exact_angle must be 0 or 1"
           : (d->fix_drift != 0 && d->fix_drift != 1)                    ? "fix_drift must be 0 or 1"
           : (d->pole != AS_POLE_CIRCLE && d->pole != AS_POLE_RING)      ? "pole must be AS_POLE_CIRCLE or AS_POLE_RING"
                                                                         : NULL;
}

/* A fixed-step method chosen after an adaptive one stepped: dyn.dt is the
 * adaptive method's last step (any size: the last fixed step passed tmax
 * by up to it), unless the caller set another since. The dt the caller
 * had set comes back, so the fixed steps are the ones asked for. */
void as_fixed_dt_back(as_shell *s, int integrator)
{
    if (integrator >= AS_INT_BS32) return; /* (the adaptive methods: bs32, dopri5) */
    if (s->dt_adapted > 0 && s->dyn.dt == s->dt_adapted && s->dt_asked > 0) {
        s->dyn.dt = s->dt_asked;
        if (s->step_rest > s->dyn.dt) s->step_rest = 0;
    }
    s->dt_adapted = 0;
}

int as_set_dynamics(as_shell *s, const as_dynamics *d)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(d, s, NULL, 0, AS_EINVAL);
    const char *bad = as_dynamics_problem(d);
    /* the adaptive methods (bs32, dopri5) cannot step the wedge (symmetry.c) */
    if (!bad && s->symmetry && d->integrator >= AS_INT_BS32) bad = "symmetry='axial' steps with a fixed-step method";
    if (bad) {
        snprintf(s->err, sizeof s->err, "dynamics: %s", bad);
        return AS_EINVAL;
    }
    if (d->exact_angle != s->dyn.exact_angle || d->pole != s->dyn.pole) s->k_version++; /* cached curvature is stale */
    if (d->fix_drift != s->dyn.fix_drift || d->m != s->dyn.m) s->f_valid = 0; /* cached forces too */
    int was_adapted = s->dt_adapted > 0 && d->dt == s->dt_adapted;
    s->dyn = *d;
    /* a fixed method with the dt read back from an adaptive run: the dt asked for (integrators.c) */
    if (was_adapted) as_fixed_dt_back(s, d->integrator);
    else if (d->integrator < AS_INT_BS32) s->dt_adapted = 0;
    if (s->step_rest > d->dt) s->step_rest = 0; /* a cut step's rest is part of one step of the new dt */
    return AS_OK;
}

int as_set_vertex(as_shell *s, int i, const double x[3], const double v[3])
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (i < 0 || i >= s->nv) {
        snprintf(s->err, sizeof s->err, "vertex %d out of range %d..%d", i + s->index_base, s->index_base,
                 s->nv - 1 + s->index_base);
        return AS_EINVAL;
    }
    for (int k = 0; k < 3; k++)
        if ((x && !isfinite(x[k])) || (v && !isfinite(v[k]))) {
            snprintf(s->err, sizeof s->err, "vertex %d: position and velocity must be finite", i + s->index_base);
            return AS_EINVAL;
        }
    if (x) {
        memcpy(s->x + 3 * i, x, 3 * sizeof(double));
        as_touch_positions(s);
    }
    if (v) {
        memcpy(s->v + 3 * i, v, 3 * sizeof(double));
        as_touch_velocities(s);
    }
    return AS_OK;
}

void as_touch_velocities(as_shell *s) { s->v_version++; }

int as_fail(as_shell *s, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->err, sizeof s->err, fmt, ap);
    va_end(ap);
    return code;
}

int as_fail_to(char *err, size_t errlen, int code, const char *fmt, ...)
{
    if (err && errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return code;
}

void as_set_watch_bound(as_shell *s, int on) { AS_NEED(s, NULL, NULL, 0, ); s->watch_bound = on != 0; }
int as_watch_bound(const as_shell *s) { AS_NEED(s, NULL, NULL, 0, -1); return s->watch_bound; }
