/* Numerics: measured order of every fixed-step method (damped linear
 * oscillator, network), bounded energy of the symplectic ones, tolerance
 * and dense output of the adaptive pairs, event location (a known crossing
 * time, simultaneous crossings, a crossing that reverses inside one step),
 * switch counting for chattering, FIRE against damped dynamics, and the
 * paper's step made inside the force pass against the separate one.
 * Prints TAP; measured numbers go into the test names. */
#include "activeshell.h"
#include "internal.h"
#include "tap.h"

#include <math.h>
#include <string.h>

static as_shell *globe(void)
{
    return test_globe(15, 28);
}

/* Least-squares slope of log e against log h. */
static double slope(const double *h, const double *e, int n)
{
    double mx = 0, my = 0, sxy = 0, sxx = 0;
    for (int i = 0; i < n; i++) mx += log(h[i]) / n, my += log(e[i]) / n;
    for (int i = 0; i < n; i++) {
        sxy += (log(h[i]) - mx) * (log(e[i]) - my);
        sxx += (log(h[i]) - mx) * (log(h[i]) - mx);
    }
    return sxy / sxx;
}

/* ---- the damped linear oscillator x'' = -zeta x' - k x, x(0) = 1, v(0) = 0 ---- */

static const double OSC_K = 4, OSC_Z = 0.5;

static void osc_force(void *ud, const double *x, double *f)
{
    (void)ud;
    f[0] = -OSC_K * x[0];
}

static void osc_exact(double t, double *x, double *v)
{
    double g = OSC_Z / 2, w = sqrt(OSC_K - g * g), b = g / w, e = exp(-g * t), c = cos(w * t), s = sin(w * t);
    *x = e * (c + b * s);
    *v = e * (-g * (c + b * s) + w * (b * c - s));
}

/* Position error at T = 10 after N steps; for exp the start is the
 * half-step velocity v(-h/2) (consistent) or v(0) taken for it (naive). */
static double osc_error(int integrator, int N, int naive)
{
    const double T = 10, h = T / N;
    double x, v, f, w[AS_ODE_WORK(1)], xe, ve;
    as_ode o = {1, 1.0, OSC_Z, 0, &x, &v, &f, 0, osc_force, NULL, w, 0, 1, NULL};
    osc_exact(0, &x, &v);
    if (integrator == AS_INT_EXP && !naive) osc_exact(-h / 2, &xe, &v);
    for (int i = 0; i < N; i++) as_ode_step(&o, integrator, h);
    osc_exact(T, &xe, &ve);
    return fabs(x - xe);
}

static void test_order_oscillator(void)
{
    for (int m = 0; m < AS_INT_COUNT; m++) {
        if (as_integrator_adaptive(m)) continue;
        double h[5], e[5];
        for (int j = 0; j < 5; j++) {
            h[j] = 10.0 / (50 << j);
            e[j] = osc_error(m, 50 << j, 0);
        }
        double p = slope(h, e, 5);
        ok(fabs(p - as_integrator_order(m)) < 0.2, "oscillator: %s order %.2f (expected %d; error %.2g at h=%.3g)",
           as_integrator_name(m), p, as_integrator_order(m), e[4], h[4]);
    }
    /* the paper's scheme keeps v(n - 1/2): started from v(0) in its place,
     * the start costs an O(h) error that stays */
    double h[5], e[5];
    for (int j = 0; j < 5; j++) h[j] = 10.0 / (50 << j), e[j] = osc_error(AS_INT_EXP, 50 << j, 1);
    double p = slope(h, e, 5);
    ok(p < 1.4, "oscillator: exp started with v(0) as v(-h/2) is first order (%.2f)", p);
}

/* ---- the network: swelling at p = 0.1 from the ground state at rest ---- */

static as_shell *swelling(void)
{
    as_shell *s = globe();
    s->pressure = 0.1;
    return s;
}

/* T of dynamics with fixed steps dt; for exp a consistent half-step start:
 * v(-dt/2) = v(0) - dt/2 a(0) + O(dt^2). */
static void run_fixed(as_shell *s, int integrator, double dt, double T)
{
    s->dyn.integrator = integrator;
    s->dyn.dt = dt;
    if (integrator == AS_INT_EXP) {
        as_forces(s);
        for (int i = 0; i < 3 * s->nv; i++) s->v[i] -= 0.5 * dt * (s->f[i] - s->dyn.zeta * s->v[i]) / s->dyn.m;
    }
    for (long i = 0, n = lround(T / dt); i < n; i++) as_step(s);
}

static double max_diff(const double *a, const double *b, int n)
{
    double m = 0;
    for (int i = 0; i < n; i++) m = fmax(m, fabs(a[i] - b[i]));
    return m;
}

static void test_order_network(void)
{
    const double T = 3;
    as_shell *ref = swelling();
    run_fixed(ref, AS_INT_RK4, 1e-3, T);
    for (int m = 0; m < AS_INT_COUNT; m++) {
        if (as_integrator_adaptive(m)) continue;
        double h[4], e[4];
        for (int j = 0; j < 4; j++) {
            h[j] = (m == AS_INT_RK4 ? 0.1 : 0.04) / (1 << j);
            as_shell *s = swelling();
            run_fixed(s, m, h[j], T);
            e[j] = max_diff(s->x, ref->x, 3 * s->nv);
            as_free(s);
        }
        double p = slope(h, e, 4);
        ok(fabs(p - as_integrator_order(m)) < 0.2, "network: %s order %.2f (expected %d; error %.2g at dt=%.3g)",
           as_integrator_name(m), p, as_integrator_order(m), e[3], h[3]);
    }
    as_free(ref);
}

/* A pressure step from rest (the paper's switch-on at t_on): the paper's
 * scheme keeps v(t - dt/2), so the step after the jump integrates the new
 * force over half a step too much, an O(dt) error, unless the velocity is
 * known to be v(t) (as_mark_velocity_full; as_fire marks it). */
static void test_jump(void)
{
    const double T = 2;
    as_shell *rest = swelling();
    as_fire(rest, 1e-9, 100000, NULL); /* marks v(t); each clone below chooses (clones keep the mark) */
    as_shell *ref = as_clone(rest);
    ref->pressure = 0.05;
    run_fixed(ref, AS_INT_RK4, 1e-3, T);
    double p[2], h[4], e[2][4];
    for (int mark = 0; mark < 2; mark++) {
        for (int j = 0; j < 4; j++) {
            h[j] = 0.04 / (1 << j);
            as_shell *s = as_clone(rest);
            s->dyn.integrator = AS_INT_EXP;
            s->v_full = mark; /* without: v(t) taken for exp's half-step velocity */
            s->pressure = 0.05;
            s->dyn.dt = h[j];
            as_run_def run = {T - 0.5 * h[j], 0, 0};
            as_run(s, &run, NULL);
            e[mark][j] = max_diff(s->x, ref->x, 3 * s->nv);
            as_free(s);
        }
        p[mark] = slope(h, e[mark], 4);
    }
    ok(p[0] < 1.3 && fabs(p[1] - 2) < 0.2,
       "pressure step from rest: exp order %.2f with v(t) marked (error %.2g at dt=%.3g), %.2f without (%.2g)", p[1],
       e[1][3], h[3], p[0], e[0][3]);
    as_shell *f = swelling();
    as_fire(f, 1e-6, 100000, NULL);
    ok(as_get_numerics_stats(f).switches == 0 && f->v_full == 1 && as_callback_count(f) == 0, "fire under exp marks v(t) = 0 for the next step");
    as_free(f);
    as_free(ref);
    as_free(rest);
}

/* ---- energy of an undamped spring network ---- */

static double energy(as_shell *s)
{
    return as_spring_energy(s, s->x) + as_kinetic_energy(s);
}

static void test_energy(void)
{
    const double dt = 0.05;
    const long N = 20000;
    for (int m = 0; m < AS_INT_COUNT; m++) {
        if (as_integrator_adaptive(m)) continue;
        as_shell *s = globe();
        unsigned seed = 7;
        for (int i = 0; i < 3 * s->nv; i++) {
            seed = seed * 1103515245u + 12345u;
            s->x[i] += 0.6 * (((seed >> 8) & 0xffff) / 65536.0 - 0.5);
        }
        as_touch_positions(s);
        s->dyn.zeta = 0;
        s->dyn.dt = dt;
        s->dyn.integrator = m;
        double E0 = energy(s), dev = 0, drift_a = 0, drift_b = 0;
        for (long i = 1; i <= N; i++) {
            as_step(s);
            double d = (energy(s) - E0) / E0;
            dev = fmax(dev, fabs(d));
            if (i > N - N / 10) drift_b += d / (N / 10);
            else if (i > N / 10 && i <= N / 5) drift_a += d / (N / 10);
        }
        if (m == AS_INT_RK4) {
            /* not symplectic: it loses energy steadily */
            ok(drift_b < drift_a && drift_b < 0,
               "energy: rk4 drifts (mean %.2g after 10%% of the run, %.2g at the end)",
               drift_a, drift_b);
        } else {
            /* symplectic: the error oscillates and does not grow */
            ok(dev < 0.05 && fabs(drift_b - drift_a) < 0.01,
               "energy: %s bounded over %ld steps (largest %.2g, mean %.2g early, %.2g late)", as_integrator_name(m), N,
               dev, drift_a, drift_b);
        }
        as_free(s);
    }
}

/* ---- adaptive pairs: tolerance and dense output ---- */

static void test_adaptive_oscillator(void)
{
    for (int m = AS_INT_BS32; m <= AS_INT_DOPRI5; m++) {
        double err[3], dense[3];
        long evals[3];
        int landed = 1;
        /* the local error is controlled; the global one accumulates over
         * the steps (measured: 3.8 tol for dopri5, 25 tol for bs32) */
        const double tols[3] = {1e-5, 1e-7, 1e-9}, bound = m == AS_INT_DOPRI5 ? 10 : 50;
        for (int k = 0; k < 3; k++) {
            double x, v, f, xe, ve;
            as_ode o = {1, 1.0, OSC_Z, 0, &x, &v, &f, 0, osc_force, NULL, NULL, 0, 1, NULL};
            osc_exact(0, &x, &v);
            as_adapt *a = as_adapt_new(m, 1);
            as_adapt_set(a, tols[k], tols[k], INFINITY);
            double h = 1e-2, e = 0, d = 0;
            while (o.t < 10) {
                if (as_adapt_step(a, &o, &h, 10) != AS_OK) { /* (a refusal never loops) */
                    landed = 0;
                    break;
                }
                osc_exact(o.t, &xe, &ve);
                e = fmax(e, fmax(fabs(x - xe), fabs(v - ve)));
                as_adapt_stats st = as_adapt_get_stats(a);
                for (int j = 1; j < 4; j++) {
                    double t = st.t0 + st.h * j / 4, xd, vd;
                    as_adapt_dense(a, t, &xd, &vd);
                    osc_exact(t, &xe, &ve);
                    d = fmax(d, fmax(fabs(xd - xe), fabs(vd - ve)));
                }
            }
            err[k] = e, dense[k] = d, evals[k] = o.force_evals;
            landed &= o.t == 10;
            as_adapt_free(a);
        }
        int meets = 1, prop = 1;
        for (int k = 0; k < 3; k++) meets &= err[k] < bound * tols[k] && dense[k] < 2 * bound * tols[k];
        for (int k = 0; k < 2; k++) prop &= err[k] / err[k + 1] > 30 && err[k] / err[k + 1] < 300;
        ok(meets,
           "oscillator: %s global error within %g tol (%.3g, %.3g, %.3g at tol 1e-5, 1e-7, 1e-9; %ld..%ld evals)",
           as_integrator_name(m), bound, err[0], err[1], err[2], evals[0], evals[2]);
        ok(meets, "oscillator: %s dense output within %g tol (%.2g, %.2g, %.2g)", as_integrator_name(m), 2 * bound,
           dense[0], dense[1], dense[2]);
        ok(landed, "oscillator: %s lands on tmax exactly", as_integrator_name(m));
        ok(prop, "oscillator: %s error proportional to tol (ratios %.0f, %.0f for 100)", as_integrator_name(m),
           err[0] / err[1], err[1] / err[2]);
    }
}

static void test_adaptive_network(void)
{
    const double T = 3;
    as_shell *ref = swelling();
    run_fixed(ref, AS_INT_RK4, 1e-3, T);
    for (int m = AS_INT_BS32; m <= AS_INT_DOPRI5; m++) {
        double e[2];
        long fe[2];
        for (int k = 0; k < 2; k++) {
            as_shell *s = swelling();
            as_set_integrator(s, m);
            as_numerics_def d = as_default_numerics();
            d.rtol = k ? 1e-9 : 1e-7;
            d.atol = d.rtol;
            as_set_numerics(s, &d);
            as_run_def run = {T, 0, 0};
            as_run_stats st;
            as_run(s, &run, &st);
            e[k] = max_diff(s->x, ref->x, 3 * s->nv) / 10; /* relative to |x| ~ 10 */
            fe[k] = st.force_evals;
            if (k == 0) ok(s->t == T, "network: %s run ends on tmax exactly (t = %.17g)", as_integrator_name(m), s->t);
            as_free(s);
        }
        ok(e[0] < 25 * 1e-7 && e[1] < 25 * 1e-9 && e[1] < e[0],
           "network: %s relative error %.2g at rtol 1e-7 (%ld evals), %.2g at 1e-9 (%ld evals)",
           as_integrator_name(m), e[0],
           fe[0], e[1], fe[1]);
    }
    as_free(ref);
}

/* An adaptive method given a non-finite state or pressure: every try's
 * error is NaN, and the message said "step size underflow ... (the state
 * diverges, or the tolerances are too tight)". It names what is not
 * finite, as the fixed steps' divergence does, and the run is diverged;
 * a finite state whose tolerances no step meets still says underflow. */
static void test_adaptive_nonfinite(void)
{
    enum { PRESSURE, POSITION, VELOCITY, FORCE, CASES };
    static const char *const want[CASES] = {"non-finite pressure", "near vertex 37: non-finite position",
                                            "near vertex 37: non-finite velocity", "non-finite force"};
    static const double bad[2] = {NAN, INFINITY};
    for (int m = AS_INT_BS32; m <= AS_INT_DOPRI5; m++)
        for (int c = 0; c < CASES; c++)
            for (int b = 0; b < (c == FORCE ? 1 : 2); b++) {
                as_shell *s = swelling();
                as_set_integrator(s, m);
                if (c == PRESSURE) as_set_pressure(s, bad[b]);
                if (c == POSITION) s->x[3 * 37 + 1] = bad[b];
                if (c == VELOCITY) s->v[3 * 37 + 2] = -bad[b];
                if (c == FORCE) memcpy(&s->x[3 * 37], &s->x[3 * 38], 3 * sizeof(double)); /* a spring of length 0 */
                as_touch_positions(s);
                as_run_def run = {1, 0, 0};
                as_run_stats st;
                int rc = as_run(s, &run, &st);
                const char *e = as_error(s);
                ok(rc == AS_EDIVERGED && st.reason == AS_STOP_DIVERGED && strstr(e, want[c]) && strstr(e, "diverged at t=") &&
                       strstr(e, as_integrator_name(m)) && !strstr(e, "underflow") && (c == PRESSURE || s->div_vertex >= 0),
                   "%s given a non-finite %s (%g): diverged (rc %d, reason %d), \"%s\"", as_integrator_name(m),
                   c == PRESSURE ? "pressure" : c == POSITION ? "position" : c == VELOCITY ? "velocity" : "force",
                   c == FORCE ? NAN : bad[b], rc, st.reason, e);
                as_free(s);
            }
    for (int m = AS_INT_BS32; m <= AS_INT_DOPRI5; m++) {
        as_shell *s = swelling();
        as_set_integrator(s, m);
        as_numerics_def d = as_default_numerics();
        d.rtol = 0, d.atol = 1e-300; /* no step meets them */
        as_set_numerics(s, &d);
        int rc = as_step(s);
        ok(rc == AS_EDIVERGED && strstr(as_error(s), "step size underflow"),
           "%s on a finite state with tolerances no step meets: still underflow (\"%s\")", as_integrator_name(m),
           as_error(s));
        as_free(s);
    }
}

/* ---- event location ---- */

typedef struct event_log {
    int n;
    double t[8];
    int count[8], spring[8], dir[8];
    double K_after; /* K given to the springs that cross (< 0: none) */
} event_log;

static int log_events(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    event_log *lg = ud;
    if (initial || lg->n == 8) return AS_HOOK_CONTINUE;
    lg->t[lg->n] = s->t;
    lg->count[lg->n] = n;
    lg->spring[lg->n] = c[0].spring;
    lg->dir[lg->n] = c[0].dir;
    lg->n++;
    if (lg->K_after >= 0)
        for (int i = 0; i < n; i++) as_set_K(s, c[i].spring, lg->K_after);
    return AS_HOOK_CONTINUE;
}

/* Free vertices (K = 0, p = 0) launched radially at speed u: the shell
 * dilates uniformly, r(t) = R + u (1 - e^{-zeta t}) / zeta, so every spring
 * length scales with r(t)/R and the longest springs (the two equatorial
 * rings, 56 of them) reach a threshold at one known time. */
static double dilation(as_shell *s, double u, double t_star, double *thr, int *nlong)
{
    const double R = s->globe.R, z = s->dyn.zeta;
    for (int i = 0; i < s->ns; i++) as_set_K(s, i, 0);
    s->switches = 0;
    for (int i = 0; i < s->nv; i++)
        for (int k = 0; k < 3; k++) s->v[3 * i + k] = u * s->x[3 * i + k] / R;
    const double *len = as_quantity(s, AS_Q_LENGTH);
    double lmax = 0;
    for (int i = 0; i < s->ns; i++) lmax = fmax(lmax, len[i]);
    *nlong = 0;
    for (int i = 0; i < s->ns; i++) *nlong += len[i] > lmax * (1 - 1e-12);
    *thr = lmax * (R + u * (1 - exp(-z * t_star)) / z) / R;
    return t_star;
}

static void test_event_exact(void)
{
    const double u = 3, t_star = 0.123456789, tol = 1e-6;
    for (int m = 0; m < AS_INT_COUNT; m++) {
        for (int locate = 1; locate >= 0; locate--) {
            int adaptive = as_integrator_adaptive(m);
            if (adaptive && !locate) continue;
            as_shell *s = globe();
            double thr;
            int nlong;
            dilation(s, u, t_star, &thr, &nlong);
            as_set_integrator(s, m);
            /* first order needs a finer step for its positions to be close */
            s->dyn.dt = adaptive ? 1e-2 : m == AS_INT_EULER ? 2e-4 : 2e-3;
            if (m == AS_INT_EXP) /* the exact half-step velocity of the free motion */
                for (int i = 0; i < 3 * s->nv; i++) s->v[i] *= exp(0.5 * s->dyn.zeta * s->dyn.dt);
            as_numerics_def d = as_default_numerics();
            d.locate = locate;
            d.event_tol = tol;
            d.rtol = 1e-10, d.atol = 1e-12;
            as_set_numerics(s, &d);
            event_log lg = {0};
            lg.K_after = 1; /* the switch changes the dynamics from then on */
            as_add_watch(s, AS_Q_LENGTH, thr, 0, NULL, log_events, &lg, NULL, "test");
            as_run_def run = {0.3, 0, 0};
            as_run(s, &run, NULL);
            double dt_err = lg.n ? lg.t[0] - t_star : NAN;
            as_numerics_stats st = as_get_numerics_stats(s);
            /* fixed steps: the positions carry an O(dt^p) error (measured
             * constant below 2), which moves their crossing that much */
            double pos = adaptive ? 0 : 2 * pow(s->dyn.dt, as_integrator_order(m));
            if (locate) {
                double bound = tol + pos;
                ok(lg.n >= 1 && dt_err >= -pos - 1e-12 && dt_err <= bound,
                   "events: %s switches %.2g after the exact crossing time (bound %.2g; %ld located, %ld evals for it)",
                   as_integrator_name(m), dt_err, bound, st.events, st.locate_evals);
                ok(lg.n >= 1 && lg.count[0] == nlong && lg.dir[0] == 1,
                   "events: %s reports the %d simultaneous crossings in one batch (%d)", as_integrator_name(m), nlong,
                   lg.n ? lg.count[0] : 0);
            } else {
                ok(lg.n >= 1 && dt_err >= -pos && dt_err <= s->dyn.dt + pos && dt_err > 10 * tol,
                   "events: %s without location switches at the step end, %.2g late (dt %.3g)", as_integrator_name(m),
                   dt_err, s->dyn.dt);
            }
            as_free(s);
        }
    }
}

/* The dilation again, with the longest springs switching on (K = 1e4) when
 * they reach the threshold, so that they pull back from then on: a force
 * discontinuity at a known time. State at T against a tight dopri5 run. */
static as_shell *switching_run(int m, double dt, int locate, double tol)
{
    const double u = 3, t_star = 0.123456789;
    as_shell *s = globe();
    double thr;
    int nlong;
    dilation(s, u, t_star, &thr, &nlong);
    as_set_integrator(s, m);
    s->dyn.dt = dt;
    if (m == AS_INT_EXP)
        for (int i = 0; i < 3 * s->nv; i++) s->v[i] *= exp(0.5 * s->dyn.zeta * dt);
    as_numerics_def d = as_default_numerics();
    d.locate = locate;
    d.event_tol = tol;
    d.rtol = d.atol = 1e-12;
    as_set_numerics(s, &d);
    event_log *lg = calloc(1, sizeof *lg);
    lg->K_after = 1e4; /* stiff enough for the jump to dominate the error */
    as_add_watch(s, AS_Q_LENGTH, thr, 0, NULL, log_events, lg, free, "switch");
    /* a grid point just short of T: the fixed-step runs end on it */
    as_run_def run = {0.5 - (as_integrator_adaptive(m) ? 0 : 0.5 * dt), 0, 0};
    as_run(s, &run, NULL);
    return s;
}

static void test_order_with_switch(void)
{
    as_shell *ref = switching_run(AS_INT_DOPRI5, 1e-3, 1, 1e-12);
    for (int m = 0; m < AS_INT_COUNT; m++) {
        if (as_integrator_adaptive(m)) continue;
        double p[2], e[2][4], h[4];
        for (int locate = 0; locate < 2; locate++) {
            for (int j = 0; j < 4; j++) {
                h[j] = (m == AS_INT_RK4 ? 0.02 : 0.01) / (1 << j);
                as_shell *s = switching_run(m, h[j], locate, 1e-12);
                e[locate][j] = max_diff(s->x, ref->x, 3 * s->nv);
                as_free(s);
            }
            p[locate] = slope(h, e[locate], 4);
        }
        int order = as_integrator_order(m);
        /* without location the switch waits for the step's end: an O(dt)
         * error whose size depends on where t* falls in the step, so only
         * reported */
        ok(fabs(p[1] - order) < 0.2,
           "switching: %s order %.2f with the switch located (error %.2g at dt=%.3g); without: %.2f (%.2g)",
           as_integrator_name(m), p[1], e[1][3], h[3], p[0], e[0][3]);
    }
    as_free(ref);
}

/* One vertex flies past its neighbour along a straight line (no forces,
 * no friction): the spring's length dips below the threshold between two
 * known times t1 and t2, both inside one step of 0.1. */
static void test_event_reversal(void)
{
    const double H = 0.1, rho = 0.49, t1_want = 0.105;
    for (int m = AS_INT_BS32; m <= AS_INT_DOPRI5; m++) {
        for (int samples = 1; samples <= 8; samples += 7) {
            as_shell *s = globe();
            for (int i = 0; i < s->ns; i++) as_set_K(s, i, 0);
            s->dyn.zeta = 0;
            int k = as_spring_id(s, AS_LONG, 3, 7), a = s->sa[k], b = s->sb[k];
            double d0[3], e[3], L0 = 0, dd = 0;
            for (int c = 0; c < 3; c++) d0[c] = s->x[3 * a + c] - s->x[3 * b + c], L0 += d0[c] * d0[c];
            L0 = sqrt(L0);
            /* a unit vector across the spring: the outward normal at b */
            for (int c = 0; c < 3; c++) e[c] = s->x[3 * b + c], dd += e[c] * d0[c] / L0;
            double en = 0;
            for (int c = 0; c < 3; c++) e[c] -= dd * d0[c] / L0, en += e[c] * e[c];
            for (int c = 0; c < 3; c++) e[c] /= sqrt(en);
            /* d(t) = d0 (1 - t/Tc) + rho L0 e t/Tc; below 0.5 L0 for tau in (tau1, tau2) */
            double A = 1 + rho * rho, tau1 = (2 - sqrt(4 - 4 * A * 0.75)) / (2 * A), Tc = t1_want / tau1;
            double uu = 0, du = 0, dd0 = L0 * L0, thr = 0.5 * L0, uv[3];
            for (int c = 0; c < 3; c++) {
                uv[c] = (-d0[c] + rho * L0 * e[c]) / Tc;
                s->v[3 * a + c] = uv[c];
                uu += uv[c] * uv[c], du += d0[c] * uv[c];
            }
            double disc = sqrt(du * du - uu * (dd0 - thr * thr));
            double t1 = (-du - disc) / uu, t2 = (-du + disc) / uu;
            as_set_integrator(s, m);
            s->dyn.dt = H;
            as_numerics_def d = as_default_numerics();
            d.hmax = H;
            d.samples = samples;
            as_set_numerics(s, &d);
            event_log lg = {0};
            lg.K_after = -1;
            as_add_watch(s, AS_Q_LENGTH, thr, 0, NULL, log_events, &lg, NULL, "flyby");
            as_run_def run = {0.35, 0, 0};
            as_run(s, &run, NULL);
            if (samples == 1) {
                ok(lg.n == 0 && floor(t1 / H) == floor(t2 / H),
                   "reversal: %s with the step ends alone misses a dip inside one step (%.4f..%.4f)",
                   as_integrator_name(m),
                   t1, t2);
            } else {
                int good = lg.n == 2 && lg.spring[0] == k && lg.spring[1] == k && lg.dir[0] == -1 && lg.dir[1] == 1 &&
                           lg.count[0] == 1 && lg.count[1] == 1;
                double e1 = good ? lg.t[0] - t1 : NAN, e2 = good ? lg.t[1] - t2 : NAN;
                ok(good && e1 >= -1e-12 && e1 <= d.event_tol && e2 >= -1e-12 && e2 <= d.event_tol,
                   "reversal: %s with %d samples finds the dip: down %.2g and up %.2g after the exact times",
                   as_integrator_name(m), samples, e1, e2);
            }
            as_free(s);
        }
    }
}

/* ---- chattering: K changes counted per spring ---- */

static int flipper(as_shell *s, void *ud)
{
    (void)ud;
    as_set_K(s, 0, s->K[0] == 1 ? 2 : 1);               /* every step */
    if (s->step % 200 == 0) as_set_K(s, 1, s->K[1] == 1 ? 2 : 1); /* every 2 time units */
    return AS_HOOK_CONTINUE;
}

static void test_chatter(void)
{
    as_shell *s = globe();
    s->dyn.dt = 1e-2;
    as_numerics_def d = as_default_numerics();
    d.chatter_dt = 1;
    as_set_numerics(s, &d);
    as_add_hook(s, AS_HOOK_BEFORE_FORCE, NULL, flipper, NULL, NULL, 0, "flipper");
    as_run_def run = {10, 0, 0};
    as_run(s, &run, NULL);
    const long *fast, *count = as_switch_counts(s, &fast);
    as_numerics_stats st = as_get_numerics_stats(s);
    ok(count && count[0] == 1000 && count[1] == 5 && count[2] == 0,
       "chatter: switches counted per spring (%ld, %ld, %ld)",
       count ? count[0] : -1, count ? count[1] : -1, count ? count[2] : -1);
    ok(st.chattering == 1 && fast[0] == 999 && fast[1] == 0 && fabs(st.chatter_t - 0.02) < 1e-9,
       "chatter: only the spring switching every step is reported (%ld springs, first at t=%.3g)", st.chattering,
       st.chatter_t);
    ok(st.switches == 1005, "chatter: %ld switches in all", st.switches);
    as_free(s);
    as_shell *p = globe();
    ok(as_switch_counts(p, NULL) == NULL && p->numerics == NULL, "a shell that asks for nothing carries no numerics");
    as_free(p);
}

/* ---- FIRE ---- */

static void test_fire(void)
{
    as_shell *dyn = globe();
    dyn->pressure = 0.1;
    dyn->dyn.dt = 1e-2;
    as_run_def run = {2000, 0, 1};
    as_run_stats sd, sf;
    as_run(dyn, &run, &sd);
    as_shell *fr = globe();
    fr->pressure = 0.1;
    fr->dyn.dt = 1e-2;
    int rc = as_fire(fr, 1e-6, 100000, &sf);
    double Ad = as_area(dyn), Af = as_area(fr), dx = max_diff(dyn->x, fr->x, 3 * dyn->nv);
    ok(rc == AS_OK && sf.reason == AS_STOP_STEADY && as_max_force(fr) < 1e-6,
       "fire: converged to |F|max < 1e-6 in %ld iterations", sf.steps);
    ok(fabs(Af - 3942.8) < 0.05 && fabs(Af - Ad) < 5e-3 && dx < 1e-4,
       "fire: A = %.5f, damped dynamics %.5f (vtol 1e-6; largest position difference %.2g)", Af, Ad, dx);
    ok(sd.force_evals >= 10 * sf.force_evals,
       "fire: %ld force evaluations against %ld for damped dynamics at dt=1e-2 (%.0fx)",
       sf.force_evals, sd.force_evals, (double)sd.force_evals / sf.force_evals);
    ok(as_max_speed(fr) == 0 && fr->t == 0, "fire: leaves v = 0 and t unchanged");
    ok(as_fire(fr, -1, 10, &sf) == AS_EINVAL, "fire: a bad ftol is refused (%s)", fr->err);
    as_free(dyn);
    as_free(fr);
}

/* The paper's step made inside the force pass (a step whose forces are
 * not known yet) against the same step after the forces were evaluated
 * apart: the same bits, the same force evaluations, on shapes of one and
 * of several chunks of rings, serial and on 2 threads; and the divergence
 * check still sees a non-finite vertex, at its place. */
static void test_exp_in_pass(void)
{
    int shapes[][2] = {{15, 28}, {3, 4}, {60, 112}, {5, 2100}};
    for (int c = 0; c < 4; c++)
        for (int threads = 1; threads <= 2; threads++) {
            as_shell *a = test_globe(shapes[c][0], shapes[c][1]), *b = test_globe(shapes[c][0], shapes[c][1]);
            int n = 3 * a->nv, same = 1, bad = shapes[c][0] * shapes[c][1] / 2;
            a->pressure = b->pressure = 0.1;
            if (threads > 1 && (as_set_threads(a, threads) || as_set_threads(b, threads))) {
                ok(1, "exp in the pass, %dx%d: # SKIP no OpenMP", shapes[c][0], shapes[c][1]);
                as_free(a), as_free(b);
                continue;
            }
            for (int i = 0; i < 20 && same; i++) {
                as_forces(b);
                same = !as_step(a) && !as_step(b) && !memcmp(a->x, b->x, n * sizeof(double)) &&
                       !memcmp(a->v, b->v, n * sizeof(double)) && a->t == b->t;
            }
            ok(same && a->force_evals == b->force_evals && !as_forces_current(a),
               "exp in the pass, %dx%d on %d thread(s): the separate step's bits and force evaluations (%ld, %ld)",
               shapes[c][0], shapes[c][1], threads, a->force_evals, b->force_evals);
            a->v[3 * bad + 1] = NAN;
            int rc = as_step(a);
            ok(rc == AS_EDIVERGED && a->div_vertex == bad, "exp in the pass, %dx%d on %d thread(s): divergence at vertex %d seen (%d)",
               shapes[c][0], shapes[c][1], threads, bad, a->div_vertex);
            as_free(a), as_free(b);
        }
}

int main(void)
{
    test_order_oscillator();
    test_order_network();
    test_jump();
    test_energy();
    test_adaptive_oscillator();
    test_adaptive_network();
    test_adaptive_nonfinite();
    test_event_exact();
    test_order_with_switch();
    test_event_reversal();
    test_chatter();
    test_fire();
    test_exp_in_pass();
    return tap_done();
}
