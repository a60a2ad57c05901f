/* The run loop: triggers, hooks, threshold watches, stop criteria. The
 * loop knows hooks only as C function pointers; it never sees Lua. */
#include "activeshell.h"
#include "internal.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

volatile sig_atomic_t as_interrupted = 0;

double as_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* ---- triggers ---- */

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
    free(t);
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
static int reached(const as_shell *s, double t0)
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
        if (!reached(s, t->next)) return 0;
        /* next multiple of the period after now, so slow steps never queue */
        t->next = t->t0 + t->period * (floor((s->t - t->t0) / t->period + 1e-9) + 1);
        return 1;
    case AS_TRIG_AT:
        if (t->fired || !reached(s, t->t0)) return 0;
        t->fired = 1;
        return 1;
    case AS_TRIG_AFTER:
        return reached(s, t->t0);
    case AS_TRIG_BEFORE:
        return !reached(s, t->t0);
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

/* ---- hooks and watches ---- */

int as_add_hook(as_shell *s, int point, as_trigger *trig, as_hook_fn fn, void *ud,
                void (*free_ud)(void *), int needs, const char *name)
{
    if (point < 0 || point >= AS_HOOK_COUNT || !fn) {
        snprintf(s->err, sizeof s->err, "bad hook point %d", point);
        return -1;
    }
    if (s->nhooks == s->cap_hooks) {
        int cap = s->cap_hooks ? 2 * s->cap_hooks : 8;
        as_hook *h = realloc(s->hooks, cap * sizeof *h);
        if (!h) {
            snprintf(s->err, sizeof s->err, "out of memory adding a hook");
            return -1;
        }
        s->hooks = h;
        s->cap_hooks = cap;
    }
    as_hook *h = &s->hooks[s->nhooks++];
    memset(h, 0, sizeof *h);
    h->id = ++s->next_id;
    h->point = point;
    h->trigger = trig;
    h->fn = fn;
    h->ud = ud;
    h->free_ud = free_ud;
    h->needs = needs;
    snprintf(h->name, sizeof h->name, "%s", name ? name : "hook");
    return h->id;
}

int as_add_watch(as_shell *s, int quantity, double threshold, int initial, as_trigger *trig,
                 as_watch_fn fn, void *ud, void (*free_ud)(void *), const char *name)
{
    if (quantity < 0 || quantity >= AS_Q_COUNT || !fn || !isfinite(threshold)) {
        snprintf(s->err, sizeof s->err, "bad watch (quantity %d, threshold %g)", quantity, threshold);
        return -1;
    }
    if (s->nwatches == s->cap_watches) {
        int cap = s->cap_watches ? 2 * s->cap_watches : 4;
        as_watch *w = realloc(s->watches, cap * sizeof *w);
        if (!w) {
            snprintf(s->err, sizeof s->err, "out of memory adding a watch");
            return -1;
        }
        s->watches = w;
        s->cap_watches = cap;
    }
    signed char *side = calloc((size_t)s->ns, 1);
    if (!side) {
        snprintf(s->err, sizeof s->err, "out of memory adding a watch");
        return -1;
    }
    as_watch *w = &s->watches[s->nwatches++];
    memset(w, 0, sizeof *w);
    w->id = ++s->next_id;
    w->quantity = quantity;
    w->threshold = threshold;
    w->initial = initial;
    w->side = side;
    w->trigger = trig;
    w->fn = fn;
    w->ud = ud;
    w->free_ud = free_ud;
    snprintf(w->name, sizeof w->name, "%s", name ? name : "watch");
    return w->id;
}

int as_remove(as_shell *s, int id)
{
    for (int i = 0; i < s->nhooks; i++)
        if (s->hooks[i].id == id) {
            as_hook h = s->hooks[i];
            memmove(s->hooks + i, s->hooks + i + 1, (s->nhooks - i - 1) * sizeof h);
            s->nhooks--;
            as_trigger_free(h.trigger);
            if (h.free_ud) h.free_ud(h.ud);
            return AS_OK;
        }
    for (int i = 0; i < s->nwatches; i++)
        if (s->watches[i].id == id) {
            as_watch w = s->watches[i];
            memmove(s->watches + i, s->watches + i + 1, (s->nwatches - i - 1) * sizeof w);
            s->nwatches--;
            as_trigger_free(w.trigger);
            free(w.side);
            if (w.free_ud) w.free_ud(w.ud);
            return AS_OK;
        }
    snprintf(s->err, sizeof s->err, "no hook or watch with id %d", id);
    return AS_EINVAL;
}

static void compute_needs(as_shell *s, int needs)
{
    if (needs & AS_NEED_CURVATURE) as_quantity(s, AS_Q_CURVATURE);
    if (needs & AS_NEED_FORCES) as_forces(s);
}

/* Runs the hooks of one point whose trigger fires. Returns AS_STOP_NONE,
 * AS_STOP_USER or AS_STOP_ERROR. Hooks may remove hooks, so ids are
 * re-checked by position. */
static int run_hooks(as_shell *s, int point)
{
    for (int i = 0; i < s->nhooks; i++) {
        as_hook *h = &s->hooks[i];
        if (h->point != point) continue;
        int f = as_trigger_fires(s, h->trigger);
        if (f < 0) return AS_STOP_ERROR;
        if (!f) continue;
        compute_needs(s, h->needs);
        int id = h->id;
        double t0 = as_now();
        int r = h->fn(s, h->ud);
        /* the hook may have added or removed hooks: find it again */
        for (int j = 0; j < s->nhooks; j++)
            if (s->hooks[j].id == id) {
                s->hooks[j].calls++;
                s->hooks[j].seconds += as_now() - t0;
                i = j;
                break;
            }
        if (r == AS_HOOK_ERROR) return AS_STOP_ERROR;
        if (r == AS_HOOK_STOP) return AS_STOP_USER;
    }
    return AS_STOP_NONE;
}

/* Whether any spring is on another side of the threshold than last time:
 * a branch-free pass that vectorises, so the batch is built only on the
 * rare steps with a crossing. */
static int any_side_changed(const double *restrict q, const signed char *restrict side, double thr, int n)
{
    int any = 0;
    for (int k = 0; k < n; k++) any |= (q[k] < thr ? -1 : 1) != side[k];
    return any;
}

/* Compares each watched quantity with its threshold and hands the batch of
 * springs that changed side to the watch's function. */
static int run_watches(as_shell *s)
{
    for (int i = 0; i < s->nwatches; i++) {
        as_watch *w = &s->watches[i];
        int f = as_trigger_fires(s, w->trigger);
        if (f < 0) return AS_STOP_ERROR;
        if (!f && w->primed) continue;
        const double *q = as_quantity(s, w->quantity);
        int n = 0, initial = !w->primed;
        if (!initial && !any_side_changed(q, w->side, w->threshold, s->ns)) continue;
        for (int k = 0; k < s->ns; k++) {
            signed char side = q[k] < w->threshold ? -1 : 1;
            if (side != w->side[k] || (initial && w->initial)) {
                s->crossbuf[n].spring = k;
                s->crossbuf[n].dir = side;
                n++;
            }
            w->side[k] = side;
        }
        w->primed = 1;
        if (n == 0) continue;
        int id = w->id;
        double t0 = as_now();
        int r = w->fn(s, s->crossbuf, n, initial, w->ud);
        for (int j = 0; j < s->nwatches; j++)
            if (s->watches[j].id == id) {
                s->watches[j].calls++;
                s->watches[j].crossings += n;
                s->watches[j].seconds += as_now() - t0;
                i = j;
                break;
            }
        if (r == AS_HOOK_ERROR) return AS_STOP_ERROR;
        if (r == AS_HOOK_STOP) return AS_STOP_USER;
    }
    return AS_STOP_NONE;
}

/* Steady: the shape is still (every speed relative to the shell's rigid
 * motion below vtol: the paper's pressure rule has a net force on an
 * asymmetric shape, under which a finished shape drifts at constant speed)
 * and no spring switched for `settle` time. The state alone decides, so a
 * run continued from a checkpoint stops where the uninterrupted run would. */
static int is_steady(as_shell *s)
{
    double since = s->t - s->last_switch_t;
    return since >= s->steady.settle - 1e-9 && as_shape_speed(s) < s->steady.vtol;
}

int as_run(as_shell *s, const as_run_def *def, as_run_stats *st)
{
    double wall0 = as_now();
    long steps0 = s->step, fe0 = s->force_evals;
    int reason = AS_STOP_NONE, check = s->steady.check_every > 0 ? s->steady.check_every : 1;
    s->err[0] = 0; /* as_interrupted is left alone: a signal before the run stops it too */
    s->dt_hint = as_stable_dt(s);
    /* triggers keep their state across runs: `at` fires once ever, and a
     * period continues where it was (a resumed run writes no extra row) */
    /* a watch registered since the last step sees the state before the
     * first step, so a rule switched on at t acts at t */
    for (int i = 0; i < s->nwatches && !reason; i++)
        if (!s->watches[i].primed) reason = run_watches(s);
    while (!reason) {
        if (as_interrupted) {
            reason = AS_STOP_INTERRUPTED;
            break;
        }
        if (reached(s, def->tmax)) {
            reason = AS_STOP_TMAX;
            break;
        }
        if (def->max_steps > 0 && s->step - steps0 >= def->max_steps) {
            reason = AS_STOP_STEPS;
            break;
        }
        if ((reason = run_hooks(s, AS_HOOK_BEFORE_FORCE))) break;
        /* keep a stability estimate from a finite state for the message */
        if ((s->step - steps0) % 256 == 0) s->dt_hint = as_stable_dt(s);
        /* as_step, or an adaptive step / one cut at a located switch (adaptive.c) */
        if (as_advance(s, def->tmax)) {
            reason = AS_STOP_DIVERGED;
            break;
        }
        if (s->nwatches && (reason = run_watches(s))) break;
        if ((reason = run_hooks(s, AS_HOOK_AFTER_STEP))) break;
        /* on the absolute step grid, so a run continued from a checkpoint at
         * any step checks on the same steps as the run that never stopped */
        if (def->steady && s->step % check == 0 && is_steady(s))
            reason = AS_STOP_STEADY;
    }
    if (st) {
        st->reason = reason;
        st->steps = s->step - steps0;
        st->force_evals = s->force_evals - fe0;
        st->wall_s = as_now() - wall0;
    }
    return reason == AS_STOP_DIVERGED ? AS_EDIVERGED : reason == AS_STOP_ERROR ? AS_ECALLBACK : AS_OK;
}

const char *as_stop_name(int r)
{
    static const char *n[] = {"none", "steady", "tmax", "steps", "stopped", "interrupted", "diverged", "error"};
    return r >= 0 && r <= AS_STOP_ERROR ? n[r] : "?";
}
