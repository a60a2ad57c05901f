/* Fixed-step integrators of m dv/dt = -zeta v + F(r). Each advances s->x
 * and s->v by one step of s->dyn.dt. For AS_INT_EXP (the paper's scheme)
 * s->v holds the half-step velocity v(n - 1/2), as in the supplement. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *names[AS_INT_COUNT] = {"exp", "verlet", "euler", "gjf", "rk4"};

const char *as_integrator_name(int i)
{
    return i >= 0 && i < AS_INT_COUNT ? names[i] : "?";
}

int as_integrator_from_name(const char *name)
{
    for (int i = 0; i < AS_INT_COUNT; i++)
        if (!strcmp(name, names[i])) return i;
    return -1;
}

int as_set_integrator(as_shell *s, int i)
{
    if (i < 0 || i >= AS_INT_COUNT) {
        snprintf(s->err, sizeof s->err, "unknown integrator %d", i);
        return AS_EINVAL;
    }
    s->dyn.integrator = i;
    return AS_OK;
}

/* Paper, supplement eq. 5 and 6. */
static void step_exp(as_shell *s)
{
    const double dt = s->dyn.dt, m = s->dyn.m;
    const double e1 = exp(-s->dyn.zeta * dt), e2 = exp(-0.5 * s->dyn.zeta * dt) * dt / m;
    as_forces(s);
    double *x = s->x, *v = s->v;
    const double *f = s->f;
    for (int i = 0, n = 3 * s->nv; i < n; i++) {
        v[i] = v[i] * e1 + e2 * f[i];
        x[i] += dt * v[i];
    }
}

/* Semi-implicit Euler: v += dt (F - zeta v)/m; x += dt v. */
static void step_euler(as_shell *s)
{
    const double dt = s->dyn.dt, m = s->dyn.m, z = s->dyn.zeta;
    as_forces(s);
    double *x = s->x, *v = s->v;
    const double *f = s->f;
    for (int i = 0, n = 3 * s->nv; i < n; i++) {
        v[i] += dt * (f[i] - z * v[i]) / m;
        x[i] += dt * v[i];
    }
}

/* Velocity Verlet with friction treated by the trapezoidal rule in the
 * velocity update (explicit in positions). */
static void step_verlet(as_shell *s)
{
    const double dt = s->dyn.dt, m = s->dyn.m, z = s->dyn.zeta;
    as_forces(s);
    double *x = s->x, *v = s->v, *f = s->f;
    int n = 3 * s->nv;
    for (int i = 0; i < n; i++) {
        double a = (f[i] - z * v[i]) / m;
        v[i] += 0.5 * dt * a;
        x[i] += dt * v[i];
    }
    s->geom_version++;
    as_forces(s);
    const double c = 1.0 / (1.0 + 0.5 * dt * z / m);
    for (int i = 0; i < n; i++) v[i] = (v[i] + 0.5 * dt * f[i] / m) * c;
}

/* Gronbech-Jensen & Farago (Mol. Phys. 111, 983, 2013), no noise. */
static void step_gjf(as_shell *s)
{
    const double dt = s->dyn.dt, m = s->dyn.m, z = s->dyn.zeta;
    const double b = 1.0 / (1.0 + z * dt / (2 * m)), a = (1.0 - z * dt / (2 * m)) * b;
    as_forces(s);
    double *x = s->x, *v = s->v, *f = s->f, *fo = s->scratch;
    int n = 3 * s->nv;
    for (int i = 0; i < n; i++) {
        fo[i] = f[i];
        x[i] += b * dt * v[i] + b * dt * dt / (2 * m) * f[i];
    }
    s->geom_version++;
    as_forces(s);
    for (int i = 0; i < n; i++) v[i] = a * v[i] + dt / (2 * m) * (a * fo[i] + f[i]);
}

/* Classic RK4 on (x, v); four force evaluations per step. */
static void step_rk4(as_shell *s)
{
    const double dt = s->dyn.dt, m = s->dyn.m, z = s->dyn.zeta;
    int n = 3 * s->nv;
    double *x = s->x, *v = s->v;
    double *xs = s->scratch, *kx = xs + n, *kv = kx + n, *ax = kv + n, *av = ax + n, *ft = av + n;
    static const double c[4] = {0, 0.5, 0.5, 1}, w[4] = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6};
    memset(ax, 0, 2 * (size_t)n * sizeof(double));
    for (int st = 0; st < 4; st++) {
        const double *px = x, *pv = v;
        if (st) {
            for (int i = 0; i < n; i++) {
                xs[i] = x[i] + c[st] * dt * kx[i];
                kx[i] = v[i] + c[st] * dt * kv[i]; /* velocity at the stage */
            }
            px = xs;
            pv = kx;
        }
        as_eval_forces(s, px, ft);
        for (int i = 0; i < n; i++) {
            double vel = pv[i];
            kv[i] = (ft[i] - z * vel) / m;
            kx[i] = vel;
            ax[i] += w[st] * kx[i];
            av[i] += w[st] * kv[i];
        }
    }
    for (int i = 0; i < n; i++) {
        x[i] += dt * ax[i];
        v[i] += dt * av[i];
    }
}

static void (*const steppers[AS_INT_COUNT])(as_shell *) = {step_exp, step_verlet, step_euler,
                                                            step_gjf, step_rk4};

/* One step, then a finiteness check on the new state. */
int as_step(as_shell *s)
{
    s->in_step = 1;
    steppers[s->dyn.integrator](s);
    s->geom_version++;
    s->t += s->dyn.dt;
    s->step++;
    s->in_step = 0;
    double sum = 0;
    const double *x = s->x, *v = s->v;
    for (int i = 0, n = 3 * s->nv; i < n; i++) sum += x[i] * x[i] + v[i] * v[i];
    if (!isfinite(sum) || sum > s->runaway_length * s->runaway_length * s->nv) {
        s->div_vertex = -1;
        for (int i = 0; i < s->nv && s->div_vertex < 0; i++)
            for (int k = 0; k < 3; k++)
                if (!isfinite(x[3 * i + k]) || !isfinite(v[3 * i + k]) ||
                    fabs(x[3 * i + k]) > s->runaway_length) {
                    s->div_vertex = i;
                    break;
                }
        int n = snprintf(s->err, sizeof s->err,
                         "diverged at t=%.6g (step %ld) near vertex %d: non-finite or runaway state with dt=%g",
                         s->t, s->step, s->div_vertex + 1, s->dyn.dt);
        if (isfinite(s->dt_hint) && n > 0 && (size_t)n < sizeof s->err)
            snprintf(s->err + n, sizeof s->err - n, "; try dt below %.3g (linear estimate from the stiffest spring)",
                     s->dt_hint);
        return AS_EDIVERGED;
    }
    return AS_OK;
}
