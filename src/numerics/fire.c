/* FIRE 2.0 relaxation to a force-free state (Bitzek et al., PRL 97, 170201
 * (2006); Guenole et al., Comput. Mater. Sci. 175, 109584 (2020)), in the
 * form and with the defaults of LAMMPS's min_style fire. The paper's
 * pressure force is not the gradient of an energy, so a force-based method
 * is the one that applies; it follows F alone, without the physical
 * friction, and only the end state means anything. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define DELAY 20          /* steps before dt may grow, and at the start */
#define DT_GROW 1.1
#define DT_SHRINK 0.5
#define ALPHA0 0.25
#define ALPHA_SHRINK 0.99
#define TMAX 10.0         /* dtmax = TMAX dt */
#define TMIN 0.02         /* dtmin = TMIN dt */
#define DMAX 0.1          /* no coordinate moves further in one step */

static double dot(const double *a, const double *b, int n)
{
    double d = 0;
    for (int i = 0; i < n; i++) d += a[i] * b[i];
    return d;
}

int as_fire(as_shell *s, double ftol, long max_iter, as_run_stats *st)
{
    if (!s && st) memset(st, 0, sizeof *st), st->reason = AS_STOP_ERROR; /* as a refused as_run fills it */
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (s->running) {
        snprintf(s->err, sizeof s->err, "shell is running (a callback cannot step or run its own shell)");
        if (st) memset(st, 0, sizeof *st), st->reason = AS_STOP_ERROR;
        return AS_EBUSY;
    }
    if (!(ftol > 0) || max_iter < 1) {
        snprintf(s->err, sizeof s->err, "fire: ftol must be > 0 and max_iter >= 1 (got %g, %ld)", ftol, max_iter);
        if (st) memset(st, 0, sizeof *st), st->reason = AS_STOP_ERROR; /* as a refused as_run fills it */
        return AS_EINVAL;
    }
    /* the base step: the shell's dt, but not past the paper's scheme's
     * stability limit; after an adaptive run dt is that method's last
     * step, which can be far past it, and FIRE then diverged */
    const double wall0 = as_now(), m = s->dyn.m, dt0 = fmin(s->dyn.dt, as_stable_dt(s));
    const double dtmax = TMAX * dt0, dtmin = TMIN * dt0;
    const long fe0 = s->force_evals;
    const int n = 3 * s->nv;
    double *x = s->x, *v = s->v, dt = dt0, alpha = ALPHA0;
    long it = 0, last_negative = 0;
    int reason = AS_STOP_STEPS, v_reset = 1;
    s->err[0] = 0; /* as_interrupted is left alone, as in as_run */
    memset(v, 0, n * sizeof(double));
    as_forces(s);
    double fnow = as_max_norm3(s->f, s->nv);
    if (fnow < ftol) reason = AS_STOP_STEADY;
    while (reason == AS_STOP_STEPS && it < max_iter) {
        if (as_interrupted) {
            reason = AS_STOP_INTERRUPTED;
            break;
        }
        it++;
        const double *f = s->f;
        double P = dot(v, f, n), mix_v = 0, mix_f = 0;
        if (P > 0) {
            double ff = dot(f, f, n);
            mix_v = 1 - alpha;
            mix_f = ff <= 1e-20 ? 0 : alpha * sqrt(dot(v, v, n) / ff);
            if (it - last_negative > DELAY) {
                dt = fmin(dt * DT_GROW, dtmax);
                alpha *= ALPHA_SHRINK;
            }
        } else {
            last_negative = it;
            if (it >= DELAY) { /* no slowing down in the first steps */
                alpha = ALPHA0;
                if (dt * DT_SHRINK >= dtmin) dt *= DT_SHRINK;
            }
            /* half a step back: the step that overshot was too long */
            for (int i = 0; i < n; i++) x[i] -= 0.5 * dt * v[i];
            memset(v, 0, n * sizeof(double));
            if (it > 1) {
                as_touch_positions(s);
                as_forces(s);
                f = s->f;
            }
            v_reset = 1;
        }
        /* limit the step so that no coordinate moves more than DMAX */
        double vmax = 0;
        for (int i = 0; i < n; i++) vmax = fmax(vmax, fabs(v_reset ? dt * f[i] / m : v[i]));
        double h = dt * vmax > DMAX ? DMAX / vmax : dt;
        /* semi-implicit Euler with FIRE's velocity mixing */
        for (int i = 0; i < n; i++) {
            v[i] += h * f[i] / m;
            if (P > 0) v[i] = mix_v * v[i] + mix_f * f[i];
            x[i] += h * v[i];
        }
        v_reset = 0;
        as_touch_positions(s);
        as_forces(s);
        fnow = as_max_norm3(s->f, s->nv);
        if (!isfinite(fnow)) {
            reason = AS_STOP_DIVERGED;
            snprintf(s->err, sizeof s->err, "fire: non-finite forces after %ld iterations (dt=%g)", it, dt);
        } else if (fnow < ftol) {
            reason = AS_STOP_STEADY;
        }
    }
    memset(v, 0, n * sizeof(double));
    if (reason != AS_STOP_DIVERGED && as_check_state(s)) reason = AS_STOP_DIVERGED;
    /* at rest, v(t) = 0: for the paper's scheme, also the next step's start */
    if (reason != AS_STOP_DIVERGED && s->dyn.integrator == AS_INT_EXP) as_mark_velocity_full(s);
    if (st) {
        st->reason = reason;
        st->steps = it;
        st->force_evals = s->force_evals - fe0;
        st->wall_s = as_now() - wall0;
        st->stopped_by[0] = 0; /* FIRE runs no callbacks */
    }
    return reason == AS_STOP_DIVERGED ? AS_EDIVERGED : AS_OK;
}
