/* The run loop: hooks, threshold watches, stop criteria. The loop knows
 * callbacks only as C function pointers (callbacks.c); it never sees Lua. */
#include "activeshell.h"
#include "as_axial.h"
#include "internal.h"

#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>




/* Does a trigger read the state (a predicate is a function of the shell)?
 * Looked no deeper than a trigger may be: one edited to hold itself after
 * it was taken is refused by as_trigger_fires_for, not followed here. */
static int reads_state(const as_trigger *t, int depth)
{
    return t && depth <= AS_TRIGGER_MAX_DEPTH &&
           (t->kind == AS_TRIG_PREDICATE || reads_state(t->a, depth + 1) || reads_state(t->b, depth + 1));
}

/* Whether callback i's trigger fires (1, 0, -1 error); a trigger that
 * reads the state gets it up to date first (the symmetric path's network,
 * the grid's x and v: as_state_sync). */
static int callback_fires(as_shell *s, int i)
{
    as_callback *c = &s->cb[i];
    const char *kind = c->type == AS_CB_WATCH ? "watch" : "hook";
    /* a tree with more nodes than it was taken with (or deeper) may hold
     * itself or a node twice, which no walk should follow (an OR holding
     * itself twice, or a chain of them, has 2^64 paths): checked whole,
     * once, before either walk below */
    if (c->trigger_dropped)
        return as_fail(s, AS_EINVAL, "%s '%s': its trigger was changed after it was taken to hold itself or a node twice "
                       "(it is its owner's to free: remove the %s)", kind, c->name, kind), -1;
    if (c->trigger && as_trigger_nodes(c->trigger, c->trigger_nodes) < 0) {
        int walkable;
        const char *why = as_trigger_problem(c->trigger, &walkable);
        if (why) {
            /* a tree too deep or holding a node twice is never walked
             * again, by a run, a save or the free (as_trigger_free recursed
             * for ever, or freed a node twice, in the caller's as_free
             * after this run): its owner, who edited it, takes it apart */
            if (!walkable) c->trigger_dropped = 1;
            return as_fail(s, AS_EINVAL, "%s '%s': its trigger was changed after it was taken: %s", kind, c->name, why),
                   -1;
        }
        c->trigger_nodes = as_trigger_nodes(c->trigger, LONG_MAX); /* grown within the rules */
    }
    if (reads_state(c->trigger, 0)) as_state_sync(s);
    return as_trigger_fires_for(s, c->trigger, kind, c->name);
}

/* A callback (or its trigger's predicate) that reported an error without
 * saying what: the message names it. */
static void blame(as_shell *s, int i)
{
    if (!s->err[0]) snprintf(s->err, sizeof s->err, "%s '%s' reported an error", s->cb[i].type == AS_CB_WATCH ? "watch" : "hook",
                             s->cb[i].name);
}

/* A callback asked the run to stop: its name, for as_run_stats. */
static void stopper(as_shell *s, int i) { snprintf(s->stopped_by, sizeof s->stopped_by, "%s", s->cb[i].name); }

static void compute_needs(as_shell *s, int needs)
{
    if (needs & AS_NEED_CURVATURE) as_quantity(s, AS_Q_CURVATURE);
    if (needs & AS_NEED_FORCES) as_forces_for_reader(s);
}

/* Runs the hooks of one point whose trigger fires. Returns AS_STOP_NONE,
 * AS_STOP_USER or AS_STOP_ERROR. The pass walks the records present at
 * its start by index (an added hook may move the array); removed ones are
 * dead until the pass ends, so removing a hook never skips the next. */
static int run_hooks(as_shell *s, int point)
{
    int n = s->ncb, reason = AS_STOP_NONE;
    as_callbacks_begin(s);
    for (int i = 0; i < n && !reason; i++) {
        if (s->cb[i].dead || s->cb[i].type != point) continue;
        int f = callback_fires(s, i);
        if (f < 0) reason = AS_STOP_ERROR, blame(s, i);
        if (f <= 0 || s->cb[i].dead) continue; /* its own trigger may have removed it */
        as_state_sync(s); /* the symmetric path's network, the grid's x and v: up to date for the hook */
        compute_needs(s, s->cb[i].needs);
        double t0 = as_now();
        int r = s->cb[i].hook_fn(s, s->cb[i].ud);
        s->cb[i].calls++;
        s->cb[i].seconds += as_now() - t0;
        if (r == AS_HOOK_ERROR) reason = AS_STOP_ERROR;
        else if (r == AS_HOOK_STOP) reason = AS_STOP_USER, stopper(s, i);
        if (reason == AS_STOP_ERROR) blame(s, i);
    }
    as_callbacks_end(s);
    return reason;
}

/* Whether any spring is on another side of the threshold than last time:
 * a branch-free pass that vectorises, so the batch is built only on the
 * rare steps with a crossing. On the symmetric path q has one value per
 * orbit of g springs, whose first one stands for all; the network's scan
 * is the core's (as_sides_changed: cloned per level, on threads by
 * blocks of rings). */
static inline int any_side_changed(const double *restrict q, const signed char *restrict side, double thr, int n,
                                   int g)
{
    int any = 0;
    for (int k = 0; k < n; k++) any |= (q[k] < thr ? -1 : 1) != side[k * g];
    return any;
}

/* Compares each watched quantity with its threshold and hands the batch of
 * springs that changed side to the watch's function. On the symmetric
 * path the quantity is the wedge's, by orbit: an orbit's springs cross
 * together and come in one batch. */
static int run_watches(as_shell *s)
{
    int n = s->ncb, reason = AS_STOP_NONE;
    as_callbacks_begin(s);
    for (int i = 0; i < n && !reason; i++) {
        if (s->cb[i].dead || s->cb[i].type != AS_CB_WATCH) continue;
        int f = callback_fires(s, i);
        if (f < 0) reason = AS_STOP_ERROR, blame(s, i);
        if (f < 0 || s->cb[i].dead || (!f && s->cb[i].primed)) continue;
        as_watch *w = &s->cb[i];
        /* no spring can have crossed: no curvature to compute, only the
         * next step's forces that its pass would have made, where it would
         * have kept them (so the run is the one that compares, to the bit) */
        if (w->primed && as_watch_bound_holds(s, w)) {
            as_quantity_forces(s);
            w->skipped++;
            continue;
        }
        int g = s->symmetry ? s->globe.nphi : 1, norb = s->ns / g;
        const double *q = s->symmetry ? as_sym_quantity(s, w->quantity) : as_quantity(s, w->quantity);
        if (!q) {
            reason = AS_STOP_ERROR;
            break;
        }
        int nc = 0, initial = !w->primed;
        w->compared++;
        if (!initial && !(g == 1 ? as_sides_changed(s, q, w->side, w->threshold)
                                 : any_side_changed(q, w->side, w->threshold, norb, g))) {
            as_watch_bound_set(s, w, q);
            continue;
        }
        for (int o = 0; o < norb; o++) {
            signed char side = q[o] < w->threshold ? -1 : 1;
            for (int k = o * g; k < (o + 1) * g; k++) {
                /* the first comparison reports every spring with initial,
                 * none without it (it only learns their sides) */
                if (initial ? w->initial : side != w->side[k]) {
                    s->crossbuf[nc].spring = k;
                    s->crossbuf[nc].dir = side;
                    nc++;
                }
                w->side[k] = side;
            }
        }
        w->primed = 1;
        as_watch_bound_set(s, w, q); /* at the positions q was computed at, before fn can move them */
        if (nc == 0) continue;
        as_state_sync(s);
        double t0 = as_now();
        int r = w->watch_fn(s, s->crossbuf, nc, initial, w->ud);
        w = &s->cb[i];
        w->calls++;
        w->crossings += nc;
        w->seconds += as_now() - t0;
        if (r == AS_HOOK_ERROR) reason = AS_STOP_ERROR;
        else if (r == AS_HOOK_STOP) reason = AS_STOP_USER, stopper(s, i);
        if (reason == AS_STOP_ERROR) blame(s, i);
    }
    as_callbacks_end(s);
    return reason;
}

/* Any watch not yet primed (registered since the last step)? */
static int unprimed_watch(const as_shell *s)
{
    for (int i = 0; i < s->ncb; i++)
        if (!s->cb[i].dead && s->cb[i].type == AS_CB_WATCH && !s->cb[i].primed) return 1;
    return 0;
}

/* Steady: the shape is still (every speed relative to the shell's rigid
 * motion below vtol: the paper's pressure rule has a net force on an
 * asymmetric shape, under which a finished shape drifts at constant speed)
 * and no spring switched for `settle` time. The state alone decides, so a
 * run continued from a checkpoint stops where the uninterrupted run would. */
static int is_steady(as_shell *s)
{
    double since = s->t - s->last_switch_t;
    if (since < s->steady.settle - 1e-9) return 0;
    if (!s->symmetry) as_state_sync(s); /* the network's speed reads s->x, s->v */
    return (s->symmetry ? as_sym_shape_speed(s) : as_shape_speed(s)) < s->steady.vtol;
}

int as_steady_now(as_shell *s, double vtol, double settle)
{
    AS_NEED(s, NULL, NULL, 0, 0);
    if (s->running) return 0; /* a run's own test is made on its check steps */
    as_steady_def saved = s->steady;
    s->steady.vtol = vtol;
    s->steady.settle = settle;
    int steady = is_steady(s);
    s->steady = saved;
    return steady;
}

/* A run refused before its first step: no step taken, reason error. */
static int refuse(as_run_stats *st, int code)
{
    if (st) memset(st, 0, sizeof *st), st->reason = AS_STOP_ERROR;
    return code;
}

/* What refuses a run before its first step: AS_OK, or the code with the
 * reason in s->err (a re-entrant run, a dt that cannot move t, a NaN
 * tmax, locate on the symmetric path). */
static int check_run_start(as_shell *s, const as_run_def *def)
{
    if (s->running) {
        snprintf(s->err, sizeof s->err, "shell is running (a callback cannot step or run its own shell)");
        return AS_EBUSY;
    }
    /* a step that cannot move t (t + dt == t, or a denormal dt) would loop
     * forever: refused before the first step */
    if (!(s->dyn.dt >= DBL_MIN) || !(s->t + s->dyn.dt > s->t)) {
        snprintf(s->err, sizeof s->err, "dt = %g cannot advance t = %.17g (t + dt == t, or dt denormal)", s->dyn.dt,
                 s->t);
        return AS_EINVAL;
    }
    if (!isfinite(s->t + s->dyn.dt)) {
        snprintf(s->err, sizeof s->err, "dt = %g would carry t = %.17g past the largest double", s->dyn.dt, s->t);
        return AS_EINVAL;
    }
    if (def->tmax != def->tmax) { /* never reached: the run would not end */
        snprintf(s->err, sizeof s->err, "tmax is NaN (INFINITY: no time limit)");
        return AS_EINVAL;
    }
    if (as_locate_on_wedge(s)) return AS_EINVAL;
    return AS_OK;
}

int as_run(as_shell *s, const as_run_def *def, as_run_stats *st)
{
    if (!s || !def) refuse(st, AS_EINVAL); /* st says so; AS_NEED returns, naming the NULL */
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(def, s, NULL, 0, AS_EINVAL);
    /* read once: the struct is the caller's, and a callback that changed
     * it (tmax to NaN) changed the run's end under it */
    const as_run_def copy = *def;
    def = &copy;
    int refused = check_run_start(s, def);
    if (refused) return refuse(st, refused);
    s->running = 1;
    as_state_release(s);  /* the grid's rows are packed again at the first step */
    s->res_allowed = 1;   /* the paper's passive steps on the grid (resident.c) */
    double wall0 = as_now();
    long steps0 = s->step, fe0 = s->force_evals;
    int reason = AS_STOP_NONE, check = s->steady.check_every > 0 ? s->steady.check_every : 1, out_of_memory = 0;
    double ended_at = INFINITY; /* the end a callback set (as_stop_at), once the run stopped there */
    double end_in_step = INFINITY; /* ... the one set when the last step began */
    s->err[0] = 0; /* as_interrupted is left alone: a signal before the run stops it too */
    s->stopped_by[0] = 0;
    s->run_end = INFINITY;
    s->dt_hint = as_stable_dt(s);
    /* a run that landed on tmax goes on from the step it landed by: the
     * run that never stopped (adaptive.c). Not a run to a tmax the landed
     * state has reached: it takes no step, and the landing stays (taken
     * back, it ended at the step's end past tmax; a loaded file has no
     * dense output to land again by) */
    double t_full;
    if (!(as_adapt_landing(s, &t_full) && as_time_reached(s, def->tmax))) as_adapt_take_back(s);
    /* triggers keep their state across runs: `at` fires once ever, and a
     * period continues where it was (a resumed run writes no extra row) */
    /* a watch registered since the last step sees the state before the
     * first step, so a rule switched on at t acts at t */
    if (unprimed_watch(s)) reason = run_watches(s);
    /* Each pass: the stops, the before_force hooks, the step, the watches
     * on its new state, the numerics' bookkeeping, the after_step hooks,
     * the steady test. A checkpoint saved at a step's end holds what the
     * next pass reads, so a run resumed from it takes the uninterrupted
     * run's steps; one an after_step hook saved comes before that step's
     * steady test, which a resumed driver makes with as_steady_now. */
    while (!reason) {
        if (as_interrupted) {
            reason = AS_STOP_INTERRUPTED;
            break;
        }
        if (as_time_reached(s, def->tmax)) {
            reason = AS_STOP_TMAX;
            break;
        }
        if (def->max_steps > 0 && s->step - steps0 >= def->max_steps) {
            reason = AS_STOP_STEPS;
            break;
        }
        /* a callback's end of this run, where tmax's is: before any hook
         * of the step (a before_force hook that stopped there had run the
         * hooks before it, which the next run ran at that step again) */
        if (s->run_end < INFINITY && as_time_reached(s, s->run_end)) {
            reason = AS_STOP_USER;
            ended_at = s->run_end;
            snprintf(s->stopped_by, sizeof s->stopped_by, "%s", s->run_end_by);
            break;
        }
        if ((reason = run_hooks(s, AS_HOOK_BEFORE_FORCE))) break;
        /* keep a stability estimate from a finite state for the message */
        if (!s->symmetry && (s->step - steps0) % 256 == 0) {
            as_state_sync(s);
            s->dt_hint = as_stable_dt(s);
        }
        /* as_step, or an adaptive step / one cut at a located switch (adaptive.c) */
        double t_before = s->t;
        long step_before = s->step;
        end_in_step = s->run_end;
        /* a callback may have switched the symmetric path, or locate, on
         * since the run began: the wedge would step over the switches */
        int rc = as_locate_on_wedge(s) ? AS_EINVAL : s->symmetry ? as_sym_step(s) : as_advance(s, def->tmax);
        if (rc) { /* the symmetric path refuses a state that left the subspace; a workspace over the memory cap */
            reason = rc == AS_EDIVERGED ? AS_STOP_DIVERGED : AS_STOP_ERROR;
            if (rc == AS_ENOMEM) out_of_memory = 1;
            break;
        }
        if (s->step != step_before && !(s->t > t_before)) { /* t reached the end of its resolution */
            snprintf(s->err, sizeof s->err, "time stopped advancing at t = %.17g (dt = %g is below its resolution)",
                     s->t, s->dyn.dt);
            reason = AS_STOP_ERROR;
            break;
        }
        if (!isfinite(s->t + s->dyn.dt)) { /* the next step would carry t past the largest double */
            snprintf(s->err, sizeof s->err, "time cannot advance past t = %.17g (dt = %g)", s->t, s->dyn.dt);
            reason = AS_STOP_ERROR;
            break;
        }
        if ((reason = run_watches(s))) break;
        if (s->numerics_after_step) s->numerics_after_step(s, s->numerics);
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
        snprintf(st->stopped_by, sizeof st->stopped_by, "%s", reason == AS_STOP_USER ? s->stopped_by : "");
    }
    s->running = 0;
    s->res_allowed = 0;
    s->run_end = INFINITY;
    as_state_release(s); /* the symmetric path's network, the grid's x and v: up to date when the run ends */
    /* an adaptive run past tmax on its last step: the state at tmax, by
     * that step's dense output, after every callback of the step saw the
     * step's own end, as the run that goes on sees it */
    if (reason == AS_STOP_TMAX) as_adapt_land(s, def->tmax);
    /* ... and on the end as_stop_at set, as on that tmax, when it was set
     * before the last step, which passed it (one set after the step, for a
     * time it had passed, ends the run at the step's end) */
    else if (ended_at < INFINITY && ended_at == end_in_step) as_adapt_land(s, ended_at);
    return reason == AS_STOP_DIVERGED ? AS_EDIVERGED
           : reason == AS_STOP_ERROR ? (out_of_memory ? AS_ENOMEM : AS_ECALLBACK)
                                     : AS_OK;
}

int as_stop_at(as_shell *s, double t, const char *name)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (!s->running || t != t) {
        as_refuse(s, NULL, 0, "%s", !s->running ? "stop_at: no run in progress (a run's own end is its tmax)" : "stop_at: the time is NaN");
        return AS_EINVAL;
    }
    s->run_end = t;
    snprintf(s->run_end_by, sizeof s->run_end_by, "%s", name ? name : "stop_at");
    return AS_OK;
}

const char *as_stop_name(int r)
{
    static const char *n[] = {"none", "steady", "tmax", "steps", "stopped", "interrupted", "diverged", "error"};
    return r >= 0 && r <= AS_STOP_ERROR ? n[r] : "?";
}
