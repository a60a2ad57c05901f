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

int as_trigger_same_shape(const as_trigger *a, const as_trigger *b)
{
    if (!a || !b) return a == b;
    if (a->kind != b->kind) return 0;
    if (a->kind == AS_TRIG_EVERY && (a->n != b->n || a->phase != b->phase)) return 0;
    if (a->kind == AS_TRIG_PERIOD && a->period != b->period) return 0;
    return as_trigger_same_shape(a->a, b->a) && as_trigger_same_shape(a->b, b->b);
}

/* depth, counted no further than limit + 1 (a tree that holds itself
 * would recurse for ever) */
static int depth_to(const as_trigger *t, int limit)
{
    if (!t) return 0;
    if (limit < 0) return 1;
    int a = depth_to(t->a, limit - 1), b = depth_to(t->b, limit - 1);
    return 1 + (a > b ? a : b);
}

/* A tree edited to share nodes (or hold itself) is counted as too deep
 * before its depth is walked: depth_to follows every path, 2^64 of them
 * down a chain of ORs each holding one node twice. */
int as_trigger_depth(const as_trigger *t)
{
    if (as_trigger_nodes(t, AS_TRIGGER_WALK_BUDGET) < 0) return AS_TRIGGER_MAX_DEPTH + 1;
    return depth_to(t, AS_TRIGGER_MAX_DEPTH);
}

/* The nodes of a tree, appended to a list (*n of them), walked no deeper
 * than a trigger may be and no further than budget entries: a tree its
 * owner made to hold itself, or a node reached twice (a == b, or a chain
 * of ORs each holding one node twice: 2^64 paths), is never walked whole.
 * 0; 1: deeper than AS_TRIGGER_MAX_DEPTH; 2: more than budget entries;
 * -1: no memory. */
enum { WALK_DEEP = 1, WALK_LONG = 2 };
static int gather(const as_trigger *t, const as_trigger ***list, size_t *n, size_t *cap, int depth, size_t budget)
{
    if (!t) return 0;
    if (depth >= AS_TRIGGER_MAX_DEPTH) return WALK_DEEP;
    if (*n >= budget) return WALK_LONG;
    if (*n == *cap) {
        size_t c = *cap ? 2 * *cap : 16;
        const as_trigger **l = realloc(*list, c * sizeof *l);
        if (!l) return -1;
        *list = l, *cap = c;
    }
    (*list)[(*n)++] = t;
    int rc = gather(t->a, list, n, cap, depth + 1, budget);
    return rc ? rc : gather(t->b, list, n, cap, depth + 1, budget);
}

static int by_address(const void *a, const void *b)
{
    const as_trigger *x = *(const as_trigger *const *)a, *y = *(const as_trigger *const *)b;
    return x < y ? -1 : x > y;
}

static int has_duplicate(const as_trigger **list, size_t n)
{
    qsort(list, n, sizeof *list, by_address);
    for (size_t i = 1; i < n; i++)
        if (list[i] == list[i - 1]) return 1;
    return 0;
}

/* t's nodes appended to the list from *n: 0, or WALK_DEEP, or WALK_LONG
 * for a node reached twice (found once a walk outgrows the nodes it has
 * met: in time about the distinct nodes', never the paths'), or -1. The
 * list's order is kept only when it returns 0. */
static int collect(const as_trigger *t, const as_trigger ***list, size_t *n, size_t *cap)
{
    size_t from = *n;
    for (size_t budget = from + 64;; budget = from + 2 * (budget - from)) {
        *n = from;
        int rc = gather(t, list, n, cap, 0, budget);
        if (rc != WALK_LONG) return rc;
        if (has_duplicate(*list, *n)) return WALK_LONG;
    }
}

static long nodes_to(const as_trigger *t, long budget, int depth)
{
    if (!t) return 0;
    if (budget <= 0 || depth >= AS_TRIGGER_MAX_DEPTH) return -1;
    long a = nodes_to(t->a, budget - 1, depth + 1);
    if (a < 0) return -1;
    long b = nodes_to(t->b, budget - 1 - a, depth + 1);
    return b < 0 ? -1 : 1 + a + b;
}

long as_trigger_nodes(const as_trigger *t, long budget) { return nodes_to(t, budget, 0); }

/* One node's fields, as a run and a checkpoint take them (the loader, io/
 * checkpoint.c, refuses a file by the same rules, so whatever a callback
 * may hold saves and loads back): the reason, or NULL. */
const char *as_trigger_node_problem(const as_trigger *t, int with_functions)
{
    int k = t->kind;
    if (k < AS_TRIG_ALWAYS || k > AS_TRIG_NOT) return "trigger kind (unknown)";
    if (t->fired != 0 && t->fired != 1) return "trigger state (fired is 0 or 1)";
    if (k == AS_TRIG_EVERY && (t->n < 1 || t->n > AS_COUNT_MAX)) return "trigger 'every' (n must be 1..2^62)";
    if (t->phase < -AS_COUNT_MAX || t->phase > AS_COUNT_MAX) return "trigger 'phase' (within +-2^62)";
    if (k == AS_TRIG_PERIOD && !(t->period >= DBL_MIN && isfinite(t->period)))
        return "trigger period (a positive finite number)";
    if (!isfinite(t->t0) || isnan(t->next) || t->next == INFINITY) return "trigger time (t0 finite, next not NaN or +inf)";
    if (with_functions && k == AS_TRIG_PREDICATE && !t->pred) return "trigger predicate (pred is NULL)";
    int need_a = k == AS_TRIG_AND || k == AS_TRIG_OR || k == AS_TRIG_NOT, need_b = k == AS_TRIG_AND || k == AS_TRIG_OR;
    if (!need_a != !t->a || !need_b != !t->b)
        return "trigger operands (AND and OR take a and b, NOT takes a, the others none)";
    return NULL;
}

/* What can be wrong with a tree, in as_trigger_check's words less their
 * prefix (a run names an edited tree's fault in these, run.c). */
enum { TREE_OK, TREE_DEEP, TREE_SHARED, TREE_NODE, TREE_NOMEM };
#define AS_STR_(x) #x
#define AS_STR(x) AS_STR_(x)
static const char DEEP_WHY[] = "nested deeper than " AS_STR(AS_TRIGGER_MAX_DEPTH) " (or a tree that holds itself)";
static const char SHARED_WHY[] = "one node in two places (a trigger belongs to one callback)";
static const char NOMEM_WHY[] = "out of memory checking a trigger";

/* t's nodes appended to the list (from *n), checked by a single tree's
 * rules: TREE_OK, or what is wrong (*why; with TREE_NODE, *node is the
 * node at fault). */
static int check_tree(const as_trigger *t, const as_trigger ***list, size_t *n, size_t *cap, const char **why,
                      const as_trigger **node)
{
    size_t from = *n;
    int rc = collect(t, list, n, cap);
    if (rc == WALK_DEEP) return *why = DEEP_WHY, TREE_DEEP;
    if (rc == WALK_LONG) return *why = SHARED_WHY, TREE_SHARED;
    if (rc < 0) return *why = NOMEM_WHY, TREE_NOMEM;
    for (size_t i = from; i < *n; i++)
        if ((*why = as_trigger_node_problem((*list)[i], 1))) return *node = (*list)[i], TREE_NODE;
    /* a node in two places (a == b) would be freed twice */
    if (has_duplicate(*list + from, *n - from)) return *why = SHARED_WHY, TREE_SHARED;
    return TREE_OK;
}

const char *as_trigger_problem(const as_trigger *t, int *walkable)
{
    const as_trigger **list = NULL, *node = NULL;
    size_t n = 0, cap = 0;
    const char *why = NULL;
    int tree = t ? check_tree(t, &list, &n, &cap, &why, &node) : TREE_OK;
    free(list);
    *walkable = tree != TREE_DEEP && tree != TREE_SHARED;
    return tree == TREE_OK ? NULL : why;
}

int as_trigger_check(const as_trigger *t, const as_trigger *const *others, int nothers, char *err, size_t errlen)
{
    AS_ERR_BUF(err, errlen);
    if (nothers > 0) AS_NEED(others, NULL, err, errlen, AS_EINVAL);
    if (!t) return AS_OK;
    const as_trigger **list = NULL, *node = NULL;
    size_t n = 0, cap = 0;
    const char *why = NULL;
    int tree = check_tree(t, &list, &n, &cap, &why, &node);
    /* the others: other callbacks' trees (checked when they were taken),
     * none of whose nodes t may hold */
    for (int i = 0; tree == TREE_OK && i < nothers; i++) {
        int rc = collect(others[i], &list, &n, &cap);
        if (rc > 0) tree = TREE_SHARED, why = SHARED_WHY;
        else if (rc < 0) tree = TREE_NOMEM, why = NOMEM_WHY;
    }
    if (tree == TREE_OK && has_duplicate(list, n)) tree = TREE_SHARED, why = SHARED_WHY;
    free(list);
    switch (tree) {
    case TREE_DEEP: snprintf(err, errlen, "trigger %s", why); return AS_EINVAL;
    case TREE_SHARED: snprintf(err, errlen, "bad trigger: %s", why); return AS_EINVAL;
    case TREE_NODE: snprintf(err, errlen, "bad trigger (kind %d): %s", node->kind, why); return AS_EINVAL;
    case TREE_NOMEM: snprintf(err, errlen, "%s", why); return AS_ENOMEM;
    }
    return AS_OK;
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
int as_time_reached_at(const as_shell *s, double now, double t0)
{
    double drift = (double)s->step * DBL_EPSILON * fabs(t0);
    double tol = fmin(0.5 * s->dyn.dt, fmax(1e-9 * s->dyn.dt, drift));
    return now >= t0 - tol;
}

int as_time_reached(const as_shell *s, double t0) { return as_time_reached_at(s, s->t, t0); }

/* A period's next mark where the doubles above overflowed: a count of
 * periods past DBL_MAX (1e10 after t0 at a period of 1e-300) or a mark's
 * product (t0 = -1.7e308, a period of 1e308). next = +inf stopped the run
 * with "its trigger was changed after it was taken". Made again in long
 * double, whose range holds both: a mark beyond every double never comes
 * (DBL_MAX), and marks denser than t's doubles are reached by the next
 * step, as any period shorter than the step; mark is the one just
 * reached. Only this case: the usual marks keep their bits. */
static double far_mark(const as_shell *s, const as_trigger *t, double mark)
{
    long double p = t->period, t0 = t->t0;
    long double now = floorl(((long double)s->t - t0) / p) + 1;
    long double reached = floorl(((long double)mark - t0) / p) + 1;
    long double next = t0 + p * fmaxl(now, reached);
    if (next > DBL_MAX) return DBL_MAX;
    double d = (double)next;
    return d > s->t ? d : nextafter(s->t, INFINITY);
}

static int fires(as_shell *s, as_trigger *t, int depth, const char *kind, const char *name)
{
    if (!t) return 1;
    const char *bad = depth > AS_TRIGGER_MAX_DEPTH ? "nested deeper than 64, or a tree that holds itself"
                                                   : as_trigger_node_problem(t, 1);
    if (bad) {
        if (name) as_fail(s, AS_EINVAL, "%s '%s': its trigger was changed after it was taken: %s", kind, name, bad);
        else as_fail(s, AS_EINVAL, "%s: bad trigger: %s", kind, bad);
        return -1;
    }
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
            double next = t->t0 + t->period * fmax(now, reached);
            t->next = isfinite(next) ? next : far_mark(s, t, t->next);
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
        a = fires(s, t->a, depth + 1, kind, name);
        if (a <= 0) return a;
        return fires(s, t->b, depth + 1, kind, name);
    case AS_TRIG_OR:
        /* both sides are asked, so stateful triggers see every step */
        a = fires(s, t->a, depth + 1, kind, name);
        if (a < 0) return -1; /* (an error stops the run: b need not see the step) */
        b = fires(s, t->b, depth + 1, kind, name);
        if (b < 0) return -1;
        return a || b;
    case AS_TRIG_NOT:
        a = fires(s, t->a, depth + 1, kind, name);
        return a < 0 ? -1 : !a;
    }
    return 0;
}

int as_trigger_fires_for(as_shell *s, as_trigger *t, const char *kind, const char *name)
{
    return fires(s, t, 0, kind, name);
}

int as_trigger_fires(as_shell *s, as_trigger *t)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    return fires(s, t, 0, "as_trigger_fires", NULL);
}
