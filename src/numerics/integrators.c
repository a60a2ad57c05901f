/* Fixed-step integrators of m dv/dt = -zeta v + F(r), written once for a
 * generic system (as_ode) and applied to the shell through a view of its
 * state and force cache. For AS_INT_EXP (the paper's scheme) v holds the
 * half-step velocity v(n - 1/2), as in the supplement. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <stdio.h>
#include <string.h>

static const char *names[AS_INT_COUNT] = {"exp", "verlet", "euler", "gjf", "rk4", "bs32", "dopri5"};
static const int orders[AS_INT_COUNT] = {2, 2, 1, 2, 4, 3, 5};

const char *as_integrator_name(int i)
{
    return i >= 0 && i < AS_INT_COUNT ? names[i] : "?";
}

int as_integrator_from_name(const char *name)
{
    AS_NEED(name, NULL, NULL, 0, -1);
    for (int i = 0; i < AS_INT_COUNT; i++)
        if (!strcmp(name, names[i])) return i;
    return -1;
}

int as_integrator_order(int i)
{
    return i >= 0 && i < AS_INT_COUNT ? orders[i] : 0;
}

int as_integrator_adaptive(int i)
{
    return i == AS_INT_BS32 || i == AS_INT_DOPRI5;
}

int as_set_integrator(as_shell *s, int i)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (i < 0 || i >= AS_INT_COUNT) {
        snprintf(s->err, sizeof s->err, "unknown integrator %d", i);
        return AS_EINVAL;
    }
    if (s->symmetry && as_integrator_adaptive(i)) { /* the wedge steps with a fixed-step method (symmetry.c) */
        snprintf(s->err, sizeof s->err, "symmetry='axial' steps with a fixed-step method; set s.symmetry='none' before choosing %s",
                 as_integrator_name(i));
        return AS_EINVAL;
    }
    as_fixed_dt_back(s, i);
    s->dyn.integrator = i;
    return AS_OK;
}

/* ---- the steppers, on a generic system ---- */

static void eval(as_ode *o, const double *x, double *f)
{
    o->force(o->ud, x, f);
    o->force_evals++;
}

/* F at the current positions, from the cache when it is valid. */
static const double *force_now(as_ode *o)
{
    if (!o->f_valid) {
        eval(o, o->x, o->f);
        o->f_valid = 1;
    }
    return o->f;
}

/* The coordinates [i0, i1) this thread updates: the system's partition
 * (for a shell, the vertices of the thread's block of rings, whose forces
 * it computed, so they stay in its cache), all of them outside a parallel
 * region or without a partition. */
static void thread_range(const as_ode *o, int *i0, int *i1)
{
    *i0 = 0, *i1 = o->n;
#ifdef _OPENMP
    int nt = omp_get_num_threads();
    if (nt > 1 && o->partition) o->partition(o->ud, omp_get_thread_num(), nt, o->n, i0, i1);
#endif
}

static inline int thread_num(void)
{
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
}

/* The threads' partial sums of x^2 + v^2 in thread order, not an OpenMP
 * reduction's unspecified order (from 3 threads on its rounding depends
 * on which thread ends first): the divergence verdict at the runaway bound
 * is then the same in every run, and the same as the in-pass step's. */
static double thread_sum(const double *part, int n)
{
    double sum = 0;
    for (int t = 0; t < n; t++) sum += part[t];
    return sum;
}

/* A shell's partition: coordinates of the vertices of ring block t of nt. */
static void shell_partition(void *ud, int t, int nt, int n, int *i0, int *i1)
{
    const as_shell *s = ud;
    int r0, r1, nr = s->nrings, nphi = s->globe.nphi;
    as_thread_block(nr, t, nt, &r0, &r1);
    if (r0 == r1) { /* more threads than rings: nothing, not a pole (the block that has ring 0 or nr - 1 has it) */
        *i0 = *i1 = 0;
        return;
    }
    *i0 = r0 == 0 ? 0 : 3 * (1 + r0 * nphi);
    *i1 = r1 == nr ? n : 3 * (1 + r1 * nphi);
}

/* The sum of x^2 + v^2 over [i0, i1) is made in eight partial sums, as
 * one long chain of dependent additions would cost more than the rest of
 * the step: coordinate i0 + k goes to acc[k mod 8], those of the last,
 * partial eight (from tail on) to acc[0]. */
static inline int norm_tail(int i0, int i1) { return i0 + (i1 - i0) / 8 * 8; }

/* Adds coordinates [a, b) of that sum to acc, in increasing order: the
 * same bits whether [i0, i1) comes in one range or in consecutive ones. */
static inline void norm_add(double acc[8], const double *x, const double *v, int i0, int tail, int a, int b)
{
    double s[8]; /* in registers: acc might alias x or v */
    memcpy(s, acc, sizeof s);
    int i = a, e = b < tail ? b : tail;
    for (; i < e && (i - i0) % 8; i++) s[(i - i0) % 8] += x[i] * x[i] + v[i] * v[i];
    for (; i + 8 <= e; i += 8)
        for (int k = 0; k < 8; k++) s[k] += x[i + k] * x[i + k] + v[i + k] * v[i + k];
    for (; i < e; i++) s[(i - i0) % 8] += x[i] * x[i] + v[i] * v[i];
    for (; i < b; i++) s[0] += x[i] * x[i] + v[i] * v[i];
    memcpy(acc, s, sizeof s);
}

static inline double sum8(const double acc[8])
{
    return ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
}

/* Coordinates updated before their squares are summed: a multiple of 8,
 * so that the sum is state_norm's, and small enough to stay in L1. */
#define TILE 512

/* The paper's update of coordinates [a, b) with their forces f[0 .. b - a):
 * the half-step kick, then the drift; the new state's x^2 + v^2 added to
 * acc (the sum of [i0, i1), norm_add) while the coordinates are in cache,
 * so that the divergence check needs no second pass over x and v. */
AS_CLONES static void exp_range(double *restrict x, double *restrict v, const double *restrict f, int a, int b,
                                double e1, double e2, double h, double acc[8], int i0, int tail)
{
    for (int t = a; t < b; t += TILE) {
        int t1 = b - t > TILE ? t + TILE : b;
        for (int i = t; i < t1; i++) {
            v[i] = v[i] * e1 + e2 * f[i - a];
            x[i] += h * v[i];
        }
        norm_add(acc, x, v, i0, tail, t, t1);
    }
}

/* The paper's update of coordinates [i0, i1); returns the new state's sum
 * of x^2 + v^2 over them, the bits of state_norm's. */
static double exp_update(double *x, double *v, const double *f, int i0, int i1, double e1, double e2, double h)
{
    double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    exp_range(x, v, f + i0, i0, i1, e1, e2, h, acc, i0, norm_tail(i0, i1));
    return sum8(acc);
}

/* exp's two factors for (zeta, h, m); they change only with these, and
 * two exp() a step are a tenth of the symmetric path's step. The decay
 * rate of m dv/dt = -zeta v + F is zeta / m (the supplement's eq. 5 is
 * written for m = 1, where the bits are those of zeta). */
static void exp_factors(double z, double h, double m, double *e1, double *e2)
{
    static _Thread_local double cz = NAN, ch, cm, c1, c2;
    if (z != cz || h != ch || m != cm) {
        const double g = z / m;
        cz = z, ch = h, cm = m, c1 = exp(-g * h), c2 = exp(-0.5 * g * h) * h / m;
    }
    *e1 = c1, *e2 = c2;
}

/* Paper, supplement eq. 5 and 6, for a step h after steps of hv (the step
 * that v's half-step refers to). For h != hv (a step cut short by event
 * location) the same scheme is taken in its kick-drift-kick form: v is
 * first brought to the full step with F(r_n), then the step of h ends with
 * the full-step velocity v(t + h) (as_advance turns it back into a
 * half-step one with the force that holds after the switch). Returns 1
 * with the new state's sum of x^2 + v^2 in *norm when the update made it,
 * else 0. */
static int step_exp(as_ode *o, double h, double hv, double *norm)
{
    const double m = o->m, z = o->zeta;
    const double *f = force_now(o);
    double *x = o->x, *v = o->v;
    int n = o->n;
    if (h == hv) {
        double e1, e2;
        exp_factors(z, h, m, &e1, &e2);
        int threads = o->threads;
        double sum = 0;
        if (threads <= 1) {
            sum = exp_update(x, v, f, 0, n, e1, e2, h);
        } else {
            double part[threads]; /* added in thread order (thread_sum) */
            memset(part, 0, sizeof part);
#pragma omp parallel num_threads(threads)
            {
                int i0, i1;
                thread_range(o, &i0, &i1);
                part[thread_num()] = exp_update(x, v, f, i0, i1, e1, e2, h);
            }
            sum = thread_sum(part, threads);
        }
        o->f_valid = 0;
        *norm = sum;
        return 1;
    }
    const double g = z / m, ea = exp(-0.5 * g * hv), eh = exp(-0.5 * g * h);
    for (int i = 0; i < n; i++) {
        double vfull = ea * v[i] + 0.5 * hv * f[i] / m;
        v[i] = eh * (vfull + 0.5 * h * f[i] / m);
        x[i] += h * v[i];
    }
    eval(o, x, o->f);
    o->f_valid = 1;
    for (int i = 0; i < n; i++) v[i] = eh * v[i] + 0.5 * h * o->f[i] / m;
    return 0;
}

/* Semi-implicit Euler: v += h (F - zeta v)/m; x += h v. */
static void step_euler(as_ode *o, double h)
{
    const double m = o->m, z = o->zeta;
    const double *f = force_now(o);
    double *x = o->x, *v = o->v;
    for (int i = 0; i < o->n; i++) {
        v[i] += h * (f[i] - z * v[i]) / m;
        x[i] += h * v[i];
    }
    o->f_valid = 0;
}

/* Velocity Verlet with friction treated by the trapezoidal rule in the
 * velocity update (explicit in positions). F at the new positions stays
 * cached for the next step: one force evaluation per step. */
static void step_verlet(as_ode *o, double h)
{
    const double m = o->m, z = o->zeta;
    const double *f = force_now(o);
    double *x = o->x, *v = o->v;
    int n = o->n;
    for (int i = 0; i < n; i++) {
        double a = (f[i] - z * v[i]) / m;
        v[i] += 0.5 * h * a;
        x[i] += h * v[i];
    }
    eval(o, x, o->f);
    const double c = 1.0 / (1.0 + 0.5 * h * z / m);
    for (int i = 0; i < n; i++) v[i] = (v[i] + 0.5 * h * o->f[i] / m) * c;
}

/* Gronbech-Jensen & Farago (Mol. Phys. 111, 983, 2013), no noise; one
 * force evaluation per step as for Verlet. */
static void step_gjf(as_ode *o, double h)
{
    const double m = o->m, z = o->zeta;
    const double b = 1.0 / (1.0 + z * h / (2 * m)), a = (1.0 - z * h / (2 * m)) * b;
    const double *f = force_now(o);
    double *x = o->x, *v = o->v, *fo = o->work;
    int n = o->n;
    for (int i = 0; i < n; i++) {
        fo[i] = f[i];
        x[i] += b * h * v[i] + b * h * h / (2 * m) * f[i];
    }
    eval(o, x, o->f);
    for (int i = 0; i < n; i++) v[i] = a * v[i] + h / (2 * m) * (a * fo[i] + o->f[i]);
}

/* Classic RK4 on (x, v); four force evaluations per step (the first from
 * the cache when it is valid). */
static void step_rk4(as_ode *o, double h)
{
    const double m = o->m, z = o->zeta;
    int n = o->n;
    double *x = o->x, *v = o->v;
    double *xs = o->work, *kx = xs + n, *kv = kx + n, *ax = kv + n, *av = ax + n, *ft = av + n;
    static const double c[4] = {0, 0.5, 0.5, 1}, w[4] = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6};
    memset(ax, 0, 2 * (size_t)n * sizeof(double));
    for (int st = 0; st < 4; st++) {
        const double *pv = v, *fs;
        if (st) {
            for (int i = 0; i < n; i++) {
                xs[i] = x[i] + c[st] * h * kx[i];
                kx[i] = v[i] + c[st] * h * kv[i]; /* velocity at the stage */
            }
            pv = kx;
            eval(o, xs, ft);
            fs = ft;
        } else {
            fs = force_now(o);
        }
        for (int i = 0; i < n; i++) {
            double vel = pv[i];
            kv[i] = (fs[i] - z * vel) / m;
            kx[i] = vel;
            ax[i] += w[st] * kx[i];
            av[i] += w[st] * kv[i];
        }
    }
    for (int i = 0; i < n; i++) {
        x[i] += h * ax[i];
        v[i] += h * av[i];
    }
    o->f_valid = 0;
}

/* One step; 1 with the new state's sum of x^2 + v^2 in *norm if the
 * method made it on the way (the paper's scheme), else 0. */
static int fixed_step(as_ode *o, int integrator, double h, double hv, double *norm)
{
    switch (integrator) {
    case AS_INT_EXP: return step_exp(o, h, hv, norm);
    case AS_INT_VERLET: step_verlet(o, h); break;
    case AS_INT_EULER: step_euler(o, h); break;
    case AS_INT_GJF: step_gjf(o, h); break;
    case AS_INT_RK4: step_rk4(o, h); break;
    }
    return 0;
}

int as_ode_null(const as_ode *o, const char *fn, int work)
{
    const char *arg = !o->x       ? "o->x"
                      : !o->v     ? "o->v"
                      : !o->f     ? "o->f"
                      : !o->force ? "o->force"
                      : work && !o->work ? "o->work"
                                         : NULL;
    if (arg) as_null_arg(NULL, NULL, 0, fn, arg);
    return arg != NULL;
}

int as_ode_step(as_ode *o, int integrator, double h)
{
    AS_NEED(o, NULL, NULL, 0, AS_EINVAL);
    if (as_ode_null(o, __func__, 1)) return AS_EINVAL;
    if (integrator < 0 || integrator >= AS_INT_COUNT || as_integrator_adaptive(integrator)) return AS_EINVAL;
    double sum = 0;
    if (!fixed_step(o, integrator, h, h, &sum)) /* exp's update sums x^2 + v^2 as it goes */
        for (int i = 0; i < o->n; i++) sum += o->x[i] * o->x[i] + o->v[i] * o->v[i];
    o->t += h;
    return isfinite(sum) ? AS_OK : AS_EDIVERGED;
}

/* ---- the shell as a system ---- */

static void shell_force(void *ud, const double *x, double *f)
{
    as_eval_forces(ud, x, f);
}

as_ode as_shell_ode(as_shell *s)
{
    as_forces(s);
    as_ode o = {3 * s->nv, s->dyn.m, s->dyn.zeta, s->t, s->x, s->v, s->f, 1, shell_force, s, AS_SCRATCH_ODE(s), 0,
                s->threads, shell_partition};
    return o;
}

void as_shell_ode_sync(as_shell *s, const as_ode *o)
{
    s->geom_version++;
    if (o->f_valid) as_forces_stamp(s);
    else s->f_valid = 0;
    s->t = o->t;
}

/* Sum of x^2 + v^2 over [i0, i1) (norm_add). */
AS_CLONES static double state_norm(const double *x, const double *v, int i0, int i1)
{
    double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    norm_add(acc, x, v, i0, norm_tail(i0, i1), i0, i1);
    return sum8(acc);
}

/* The verdict on a state whose sum of x^2 + v^2 is sum (as_check_state). */
static int check_sum(as_shell *s, double sum)
{
    const double *x = s->x, *v = s->v;
    if (isfinite(sum) && sum <= s->runaway_length * s->runaway_length * s->nv) return AS_OK;
    /* the vertex to name: the first non-finite one, else the first of those
     * that add most to the sum (a runaway velocity counts as much as a
     * position; "first of" to rounding, so that a symmetric shell names the
     * same vertex on either path) */
    double worst = 0;
    s->div_vertex = -1;
    for (int pass = 0; pass < 2 && s->div_vertex < 0; pass++)
        for (int vi = 0; vi < s->nv; vi++) {
            double q = 0;
            for (int k = 0; k < 3; k++) q += x[3 * vi + k] * x[3 * vi + k] + v[3 * vi + k] * v[3 * vi + k];
            if (!isfinite(q) || (pass == 1 && q >= (1 - 1e-9) * worst)) {
                s->div_vertex = vi;
                break;
            }
            worst = q > worst ? q : worst;
        }
    int n = snprintf(s->err, sizeof s->err,
                     "diverged at t=%.6g (step %ld) near vertex %d: non-finite or runaway state with dt=%g", s->t,
                     s->step, s->div_vertex + s->index_base, s->dyn.dt);
    /* the hint is as_run's (outside a run, or from a state with no stable
     * step, there is none to give) */
    if (isfinite(s->dt_hint) && s->dt_hint > 0 && n > 0 && (size_t)n < sizeof s->err)
        snprintf(s->err + n, sizeof s->err - n, "; try dt below %.3g (linear estimate from the stiffest spring)",
                 s->dt_hint);
    return AS_EDIVERGED;
}

int as_check_state(as_shell *s)
{
    const double *x = s->x, *v = s->v;
    int n = 3 * s->nv;
    double sum = 0;
    if (s->threads <= 1) {
        sum = state_norm(x, v, 0, n);
    } else {
        /* each thread reads its own block (the state stays in its cache) */
        double part[s->threads];
        memset(part, 0, sizeof part);
#pragma omp parallel num_threads(s->threads)
        {
            int i0 = 0, i1 = n;
#ifdef _OPENMP
            shell_partition(s, omp_get_thread_num(), omp_get_num_threads(), n, &i0, &i1);
#endif
            part[thread_num()] = state_norm(x, v, i0, i1);
        }
        sum = thread_sum(part, s->threads);
    }
    return check_sum(s, sum);
}

/* A velocity marked as v(t) goes back to the paper's half-step one, with
 * the force that holds now (after a switch made at t: the kick-drift-kick
 * form of the scheme, exact at the switching time). */
void as_sync_velocity(as_shell *s)
{
    if (!s->v_full) return;
    as_resident_sync(s);
    as_touch_velocities(s);
    s->v_full = 0;
    if (s->dyn.integrator != AS_INT_EXP) return;
    as_forces(s);
    const double dt = s->dyn.dt, m = s->dyn.m, e = exp(0.5 * (s->dyn.zeta / m) * dt);
    for (int i = 0, n = 3 * s->nv; i < n; i++) s->v[i] = e * (s->v[i] - 0.5 * dt * s->f[i] / m);
}

int as_mark_velocity_full(as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    s->v_full = 1;
    return AS_OK;
}

/* The paper's step made by the force pass itself (as_forces_update), a
 * chunk of rings at a time while its forces are in cache, so that f is
 * neither written out nor read back: the same operations as step_exp's,
 * so the same bits. Each thread's coordinates ([i0, i1): the partition of
 * step_exp's update) sum their x^2 + v^2 in their own lanes. */
typedef struct exp_lanes {
    _Alignas(64) double acc[8];
    int i0, tail, ready;
} exp_lanes;
typedef struct exp_pass {
    as_shell *s;
    double e1, e2, h;
    exp_lanes *lanes; /* one per thread */
} exp_pass;

static void exp_in_pass(void *ud, const double *f, int a, int b)
{
    exp_pass *E = ud;
    int t = 0, nt = 1, i0 = 0, i1 = 3 * E->s->nv;
#ifdef _OPENMP
    t = omp_get_thread_num(), nt = omp_get_num_threads();
#endif
    exp_lanes *L = &E->lanes[t];
    if (!L->ready) {
        if (nt > 1) shell_partition(E->s, t, nt, i1, &i0, &i1);
        L->i0 = i0, L->tail = norm_tail(i0, i1), L->ready = 1;
    }
    exp_range(E->s->x, E->s->v, f, a, b, E->e1, E->e2, E->h, L->acc, L->i0, L->tail);
}

/* 1 with the step made and the new state's sum of x^2 + v^2 in *norm
 * when the forces at the start of the step are not known yet (a step
 * after a passive one), else 0. */
static int step_exp_in_pass(as_shell *s, double h, double *norm)
{
    if (s->dyn.integrator != AS_INT_EXP || h != s->dyn.dt || as_forces_current(s)) return 0;
    exp_lanes lanes[s->threads];
    memset(lanes, 0, sizeof lanes);
    exp_pass E = {s, 0, 0, h, lanes};
    exp_factors(s->dyn.zeta, h, s->dyn.m, &E.e1, &E.e2);
    if (!as_forces_update(s, exp_in_pass, &E)) return 0;
    double part[s->threads];
    for (int t = 0; t < s->threads; t++) part[t] = sum8(lanes[t].acc);
    *norm = thread_sum(part, s->threads);
    as_ode o = {0};
    o.t = s->t + h;
    as_shell_ode_sync(s, &o); /* moved, the forces not known at the new positions */
    return 1;
}

int as_step_dt(as_shell *s, double h)
{
    if (as_integrator_adaptive(s->dyn.integrator)) {
        snprintf(s->err, sizeof s->err, "as_step_dt: %s chooses its own steps", names[s->dyn.integrator]);
        return AS_EINVAL;
    }
    /* in a run, the paper's passive step on the grid-resident state
     * (resident.c); any other step first brings s->x, s->v up to date */
    int resident = as_resident_ready(s, h);
    if (!resident) as_resident_release(s);
    as_sync_velocity(s);
    s->in_step = 1;
    double norm;
    int summed = 0;
    if (resident) {
        double e1, e2;
        exp_factors(s->dyn.zeta, h, s->dyn.m, &e1, &e2);
        norm = as_resident_step(s, e1, e2, h);
        s->t += h;
        s->step++;
        s->in_step = 0;
        if (isfinite(norm) && norm <= (1 - 1e-9) * (s->runaway_length * s->runaway_length * s->nv)) return AS_OK;
        /* near the runaway bound or past it, the verdict is the AoS step's:
         * its sum, in its order (the rows' differs in rounding), which is
         * as_check_state's */
        as_resident_sync(s); /* the vertex to name is read from s->x, s->v */
        return as_check_state(s);
    }
    summed = step_exp_in_pass(s, h, &norm);
    if (!summed) {
        as_ode o = as_shell_ode(s);
        summed = fixed_step(&o, s->dyn.integrator, h, s->dyn.dt, &norm);
        o.t += h;
        as_shell_ode_sync(s, &o);
    }
    s->step++;
    s->in_step = 0;
    /* a step of another length leaves exp with the full-step velocity */
    if (s->dyn.integrator == AS_INT_EXP && h != s->dyn.dt) as_mark_velocity_full(s);
    /* the update summed the new state already when it could */
    return summed ? check_sum(s, norm) : as_check_state(s);
}

