/* Triggers: when a hook or watch fires (every n steps, a period of time,
 * once at a time, before or after a time, a predicate, and their AND, OR
 * and NOT). Pure functions of the shell's step and time, plus the firing
 * state of AT and PERIOD, which checkpoints keep. */
#include "activeshell.h"
#include "internal.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>

as_trigger *as_trigger_new(int kind)
{
    as_trigger *t = calloc(1, sizeof *t);
    if (t) {
        t->kind = kind;
        t->n = 1;
        t->next = -INFINITY;
    }
    return t;
}

void as_trigger_free(as_trigger *t)
{
    if (!t) return;
    as_trigger_free(t->a);
    as_trigger_free(t->b);
    if (t->pred_free) t->pred_free(t->pred_ud);
    free(t);
}

int as_trigger_depth(const as_trigger *t)
{
    if (!t) return 0;
    int a = as_trigger_depth(t->a), b = as_trigger_depth(t->b);
    return 1 + (a > b ? a : b);
}

void as_trigger_reset(as_trigger *t, double t_now)
{
    if (!t) return;
    t->fired = 0;
    if (t->kind == AS_TRIG_PERIOD) t->next = t->t0 > t_now ? t->t0 : t_now;
    as_trigger_reset(t->a, t_now);
    as_trigger_reset(t->b, t_now);
}

/* Time comparisons: t is a sum of steps and carries their rounding, at
 * most half an ulp of t per step (5e-9 after 500,000 steps of 1e-3), so a
 * time counts as reached within that bound (never more than half a step). */
int as_time_reached(const as_shell *s, double t0)
{
    double drift = (double)s->step * DBL_EPSILON * fabs(t0);
    double tol = fmin(0.5 * s->dyn.dt, fmax(1e-9 * s->dyn.dt, drift));
    return s->t >= t0 - tol;
}

int as_trigger_fires(as_shell *s, as_trigger *t)
{
    if (!t) return 1;
    int a, b;
    switch (t->kind) {
    case AS_TRIG_ALWAYS:
        return 1;
    case AS_TRIG_EVERY:
        return (s->step - t->phase) % t->n == 0;
    case AS_TRIG_PERIOD:
        if (t->next == -INFINITY) t->next = t->t0;
        if (!as_time_reached(s, t->next)) return 0;
        {
            /* the next multiple of the period after now, so slow steps never
             * queue; and after the mark just reached, which a long run
             * reaches early (t's drift, as_time_reached): counted from
             * now alone, that mark came back and fired again a step later */
            double now = floor((s->t - t->t0) / t->period + 1e-9) + 1;
            double reached = floor((t->next - t->t0) / t->period + 1e-9) + 1;
            t->next = t->t0 + t->period * fmax(now, reached);
        }
        return 1;
    case AS_TRIG_AT:
        if (t->fired || !as_time_reached(s, t->t0)) return 0;
        t->fired = 1;
        return 1;
    case AS_TRIG_AFTER:
        return as_time_reached(s, t->t0);
    case AS_TRIG_BEFORE:
        return !as_time_reached(s, t->t0);
    case AS_TRIG_PREDICATE:
        return t->pred(s, t->pred_ud);
    case AS_TRIG_AND:
        a = as_trigger_fires(s, t->a);
        if (a <= 0) return a;
        return as_trigger_fires(s, t->b);
    case AS_TRIG_OR:
        /* both sides are asked, so stateful triggers see every step */
        a = as_trigger_fires(s, t->a);
        b = as_trigger_fires(s, t->b);
        if (a < 0 || b < 0) return -1;
        return a || b;
    case AS_TRIG_NOT:
        a = as_trigger_fires(s, t->a);
        return a < 0 ? -1 : !a;
    }
    return 0;
}
