/*
 * activeshell: the generic ODE view and the adaptive Runge-Kutta pairs
 * (integrators.c, adaptive.c), for systems outside any shell: tests and
 * small models stepped by the same methods as the shell. A NULL, an
 * as_ode's array or force among them, is refused as activeshell.h's rule
 * says (NULL; the message in as_error(NULL)), and a pair given a system of
 * another size than its own is refused the same way.
 */
#ifndef ACTIVESHELL_ODE_H
#define ACTIVESHELL_ODE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" { /* a C++ program links the C names */
#endif

/* A system m x'' = -zeta x' + F(x) of n coordinates outside any shell,
 * stepped by the same integrators (tests, small models). The caller owns
 * the arrays. f holds F(x) while f_valid is set; the steppers keep the pair
 * true and count every call of force in force_evals. With AS_INT_EXP, v is
 * the half-step velocity v(t - h/2), as in the paper's scheme. */
typedef void (*as_force_fn)(void *ud, const double *x, double *f);
typedef struct as_ode {
    int n;
    double m, zeta, t;
    double *x, *v, *f;  /* n each */
    int f_valid;
    as_force_fn force;
    void *ud;
    double *work;       /* AS_ODE_WORK(n) doubles of workspace (the fixed steps'; NULL for a pair's) */
    long force_evals;
    /* threads of the paper's step (1: serial) and, when more, the part of
     * the coordinates thread t of nt updates (NULL: an even split is not
     * made; every thread then takes all, so leave threads at 1) */
    int threads;
    void (*partition)(void *ud, int t, int nt, int n, int *i0, int *i1);
} as_ode;
#define AS_ODE_WORK(n) (6 * (size_t)(n))
/* One step of h with a fixed-step method: AS_OK, AS_EINVAL (adaptive or
 * unknown method), AS_EDIVERGED (non-finite state). */
int as_ode_step(as_ode *o, int integrator, double h);

/* An embedded Runge-Kutta pair (AS_INT_BS32, AS_INT_DOPRI5) with error
 * control and dense output, for n coordinates. A step is accepted when the
 * RMS over x and v of err_i / (atol + rtol max(|y0_i|, |y1_i|)) is <= 1;
 * the next step follows Hairer's DOPRI5 control (safety 0.9, ratio in
 * [0.2, 10], no growth right after a rejection) without memory of earlier
 * steps, so that a run continued from a checkpoint is the same run. */
typedef struct as_adapt as_adapt;
as_adapt *as_adapt_new(int integrator, int n); /* NULL: bad method or no memory */
void as_adapt_free(as_adapt *a);
void as_adapt_set(as_adapt *a, double rtol, double atol, double hmax);
/* One accepted step from o->t, of at most tmax - o->t (landing on tmax
 * exactly); *h is the step to try first and is set to the next one.
 * AS_OK, or AS_EDIVERGED when the step size underflows or the state is
 * non-finite. Afterwards o->f holds F at the new state (first same as last). */
int as_adapt_step(as_adapt *a, as_ode *o, double *h, double tmax);
/* Positions and velocities at time t inside the last accepted step, from
 * its dense output (order 4 for dopri5, 3 for bs32); x or v may be NULL. */
void as_adapt_dense(const as_adapt *a, double t, double *x, double *v);
typedef struct as_adapt_stats {
    long accepted, rejected;
    double t0, h;       /* the last accepted step: [t0, t0 + h] */
} as_adapt_stats;
as_adapt_stats as_adapt_get_stats(const as_adapt *a);

#ifdef __cplusplus
}
#endif

#endif
