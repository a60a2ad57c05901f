/* The callback registry: hooks and watches in one array, in the order they
 * were added, with one add and one remove.
 *
 * Callbacks may add and remove callbacks (their own included) while a
 * pass over them runs, and passes may nest (a callback may step a clone).
 * So nothing is freed or moved while any pass runs: a removal marks the
 * record dead, passes skip dead records, and the outermost pass frees
 * them when it ends. A record added during a pass is appended and first
 * runs in the next pass, since a pass walks the count it started with.
 * Ids are a 64-bit counter that never repeats. A removed hook leaves a
 * tombstone (tombstones.c) for the checkpoints. */
#include "activeshell.h"
#include "internal.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static as_callback *append(as_shell *s, int type, as_trigger *trig, void *ud, void (*free_ud)(void *),
                           const char *name, const char *fallback)
{
    if (trig) {
        const as_trigger **others = malloc((size_t)(s->ncb ? s->ncb : 1) * sizeof *others);
        if (!others) {
            snprintf(s->err, sizeof s->err, "out of memory adding a callback");
            return NULL;
        }
        int n = 0;
        for (int i = 0; i < s->ncb; i++)
            if (s->cb[i].trigger) others[n++] = s->cb[i].trigger;
        int rc = as_trigger_check(trig, others, n, s->err, sizeof s->err);
        free(others);
        if (rc) return NULL;
    }
    if (s->ncb == s->cap_cb) {
        int cap = s->cap_cb ? 2 * s->cap_cb : 8;
        as_callback *c = realloc(s->cb, (size_t)cap * sizeof *c);
        if (!c) {
            snprintf(s->err, sizeof s->err, "out of memory adding a callback");
            return NULL;
        }
        s->cb = c;
        s->cap_cb = cap;
    }
    as_callback *c = &s->cb[s->ncb++];
    memset(c, 0, sizeof *c);
    c->id = ++s->next_id;
    c->type = type;
    c->trigger = trig;
    c->trigger_nodes = as_trigger_nodes(trig, LONG_MAX); /* (checked above: a tree) */
    c->ud = ud;
    c->free_ud = free_ud;
    snprintf(c->name, sizeof c->name, "%s", name ? name : fallback);
    return c;
}

long long as_add_hook_from(as_shell *s, int point, as_trigger *trig, as_hook_fn fn, void *ud,
                           void (*free_ud)(void *), int needs, const char *name, const char *origin)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    if (point < 0 || point >= AS_HOOK_COUNT || !fn) {
        snprintf(s->err, sizeof s->err, fn ? "bad hook point %d" : "hook at point %d: no function (fn is NULL)", point);
        return -1;
    }
    if (!origin) origin = "";
    if (strlen(origin) >= AS_HOOK_ORIGIN_MAX) { /* the file holds it whole, or its pairing would not hold */
        snprintf(s->err, sizeof s->err, "hook origin longer than %d bytes", AS_HOOK_ORIGIN_MAX - 1);
        return -1;
    }
    as_callback *c = append(s, point, trig, ud, free_ud, name, "hook");
    if (!c) return -1;
    c->hook_fn = fn;
    c->needs = needs;
    snprintf(c->origin, sizeof c->origin, "%s", origin);
    as_tombstone_supersede(s, point, c->name, c->origin, trig); /* it lives again: only this life counts */
    return c->id;
}

long long as_add_hook(as_shell *s, int point, as_trigger *trig, as_hook_fn fn, void *ud,
                      void (*free_ud)(void *), int needs, const char *name)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    return as_add_hook_from(s, point, trig, fn, ud, free_ud, needs, name, NULL);
}

long long as_add_watch(as_shell *s, int quantity, double threshold, int initial, as_trigger *trig,
                       as_watch_fn fn, void *ud, void (*free_ud)(void *), const char *name)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    if (quantity < 0 || quantity >= AS_Q_COUNT || !fn || !isfinite(threshold)) {
        snprintf(s->err, sizeof s->err, fn ? "bad watch (quantity %d, threshold %g)" : "watch: no function (fn is NULL)",
                 quantity, threshold);
        return -1;
    }
    signed char *side = as_counted_calloc((size_t)s->ns, 1, "watch", s->err, sizeof s->err);
    if (!side) return -1;
    as_callback *c = append(s, AS_CB_WATCH, trig, ud, free_ud, name, "watch");
    if (!c) {
        as_counted_free(side, (size_t)s->ns, 1);
        return -1;
    }
    c->watch_fn = fn;
    c->quantity = quantity;
    c->threshold = threshold;
    c->initial = initial;
    c->side = side;
    return c->id;
}

static void release(const as_shell *s, as_callback *c)
{
    /* (a tree edited to hold itself or a node twice would be walked for
     * ever or freed twice: its owner's to take apart, run.c) */
    if (!c->trigger_dropped) as_trigger_free(c->trigger);
    as_counted_free(c->side, (size_t)s->ns, 1);
    as_watch_bound_free(c->bound);
    if (c->free_ud) c->free_ud(c->ud);
}

/* Frees the dead records and closes the gaps (no pass is running). */
static void collect(as_shell *s)
{
    int k = 0;
    for (int i = 0; i < s->ncb; i++) {
        if (s->cb[i].dead) release(s, &s->cb[i]);
        else s->cb[k++] = s->cb[i];
    }
    s->ncb = k;
    s->cb_dead = 0;
}

static int remove_id(as_shell *s, long long id, int bury)
{
    for (int i = 0; i < s->ncb; i++)
        if (s->cb[i].id == id && !s->cb[i].dead) {
            if (bury) as_tombstone_bury(s, &s->cb[i]); /* its trigger's state now, for the checkpoints */
            s->cb[i].dead = 1;
            s->cb_dead++;
            if (s->cb_depth == 0) collect(s);
            return AS_OK;
        }
    snprintf(s->err, sizeof s->err, "no hook or watch with id %lld", id);
    return AS_EINVAL;
}

/* Passes over any shell's callbacks running on this thread: a callback of
 * one shell may remove another shell's hook, whose own pass count is 0
 * then (it is not running, or it runs the outer run that stepped this
 * one from a hook). */
static _Thread_local int passes_here;

/* A hook a callback (or a trigger's predicate) removes, inside a pass of
 * any shell's, leaves a tombstone: a resumed run installs it again and
 * would not take it off (the callback's removal was an event of a run,
 * which the resumed run does not live again). One the script removes
 * between runs (paper.run's own hooks at the preparation's end) leaves
 * none: the script's code does that again. */
int as_remove(as_shell *s, long long id)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    return remove_id(s, id, s->cb_depth > 0 || passes_here > 0);
}

int as_remove_again(as_shell *s, long long id)
{
    return remove_id(s, id, 1);
}

void as_callbacks_begin(as_shell *s)
{
    s->cb_depth++;
    passes_here++;
}

void as_callbacks_end(as_shell *s)
{
    passes_here--;
    if (--s->cb_depth == 0 && s->cb_dead) collect(s);
}

void as_callbacks_free(as_shell *s)
{
    for (int i = 0; i < s->ncb; i++) release(s, &s->cb[i]);
    free(s->cb);
    s->cb = NULL;
    s->ncb = s->cap_cb = s->cb_dead = 0;
    as_tombstones_free(s);
}

/* A period= kept its next mark and an at= its firing when s.t was set
 * back, so a periodic hook (a recorder, the stationary stop's samples)
 * went silent until t passed the old mark, and an at= never fired again.
 * Now each starts again from the new time, keeping its t0 and period, as
 * if installed then. A tree its owner edited past its check is left as
 * it is (the run refuses it). */
void as_callbacks_time_back(as_shell *s)
{
    for (int i = 0; i < s->ncb; i++) {
        as_callback *c = &s->cb[i];
        if (c->dead || !c->trigger || c->trigger_dropped || as_trigger_nodes(c->trigger, c->trigger_nodes) < 0) continue;
        as_trigger_reset(c->trigger, s->t);
    }
}

int as_callback_count(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    return s->ncb - s->cb_dead;
}

as_callback *as_callback_at(const as_shell *s, int i)
{
    AS_NEED(s, NULL, NULL, 0, NULL);
    for (int k = 0; k < s->ncb; k++)
        if (!s->cb[k].dead && i-- == 0) return &s->cb[k];
    return NULL;
}

int as_watch_count(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    int n = 0;
    for (int k = 0; k < s->ncb; k++) n += !s->cb[k].dead && s->cb[k].type == AS_CB_WATCH;
    return n;
}

as_watch *as_watch_at(const as_shell *s, int i)
{
    AS_NEED(s, NULL, NULL, 0, NULL);
    for (int k = 0; k < s->ncb; k++)
        if (!s->cb[k].dead && s->cb[k].type == AS_CB_WATCH && i-- == 0) return &s->cb[k];
    return NULL;
}
