/* A loaded shell's watch and hook states put back on the callbacks the
 * caller installs again (as_restore_watches): the watches one for one, in
 * order; the hooks paired with the saved ones by origin, point, name,
 * trigger shape and times (restore_hooks), the tombstones among them
 * removed again or kept. The states themselves are read and written by
 * checkpoint.c, into the stash (stash.h). */
#include "activeshell.h"
#include "internal.h"
#include "stash.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void as_stash_free(void *ud)
{
    stash *st = ud;
    if (!st) return;
    for (int i = 0; i < st->n; i++) {
        as_trigger_free(st->w[i].trigger);
        free(st->w[i].side);
    }
    for (int i = 0; i < st->nh; i++) as_trigger_free(st->h[i].trigger);
    free(st->w);
    free(st->h);
    free(st);
}

int as_pending_watches(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    stash *st = find_stash(s);
    return st ? st->n : 0;
}

int as_pending_hooks(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, -1);
    stash *st = find_stash(s);
    return st && st->has_hooks ? st->nh : -1;
}

/* Same shape and parameters; the state (t0, next, fired) may differ. */
static int same_trigger(const as_trigger *a, const as_trigger *b)
{
    if (!a || !b) return a == b;
    if (a->kind != b->kind) return 0;
    if (a->kind == AS_TRIG_EVERY && (a->n != b->n || a->phase != b->phase)) return 0;
    if (a->kind == AS_TRIG_PERIOD && a->period != b->period) return 0;
    if ((a->kind == AS_TRIG_AT || a->kind == AS_TRIG_AFTER || a->kind == AS_TRIG_BEFORE) && a->t0 != b->t0)
        return 0;
    return same_trigger(a->a, b->a) && same_trigger(a->b, b->b);
}

/* The same trigger with the same times, a period's t0 included (the
 * pairing's first pass): a period given its own t0 (closures a loop
 * installs on one line, each its t0) keeps it on a resumed run, whatever
 * the order it is installed in again; one whose t0 defaulted to its
 * install time then has the resume's and pairs in order. same_trigger
 * leaves a period's t0 out, as a watch's is checked by it. */
static int same_times(const as_trigger *a, const as_trigger *b)
{
    if (!a || !b) return a == b;
    if (a->kind == AS_TRIG_PERIOD && a->t0 != b->t0) return 0;
    return same_trigger(a, b) && same_times(a->a, b->a) && same_times(a->b, b->b);
}

/* A PERIOD trigger's t0 defaults to the time it was made, so the saved one
 * is put back with its phase. */
static void copy_trigger_state(as_trigger *to, const as_trigger *from)
{
    if (!to || !from) return;
    to->t0 = from->t0;
    to->next = from->next;
    to->fired = from->fired;
    copy_trigger_state(to->a, from->a);
    copy_trigger_state(to->b, from->b);
}

/* The pairing of the live hooks with the saved ones (restore_hooks). */
typedef struct pairing {
    stash *st;
    as_callback **live;
    int n;
    int *match;           /* per live hook: its saved one, or -1 */
    int *taken;           /* per saved hook */
    char *live_alone;     /* an origin whose code no saved hook of its point, name and shape has */
    char *saved_alone;    /* an origin whose code no live hook of its point, name and shape has */
} pairing;

static int same_key(const saved_hook *h, const as_callback *c)
{
    return h->point == c->type && !strcmp(h->name, c->name) && as_trigger_same_shape(h->trigger, c->trigger);
}

/* The rounds by origin: the same whole origin (the code and the places
 * that installed it), then the same code (the part before '@': installed
 * from elsewhere, say through checkpoint.load's objects), then none. */
enum { BY_NONE, BY_CODE, BY_WHOLE };

static int same_origin(const char *a, const char *b, int level)
{
    if (!a[0] || !b[0]) return 0;
    if (level == BY_WHOLE) return !strcmp(a, b);
    size_t la = strcspn(a, "@"), lb = strcspn(b, "@");
    return la == lb && !memcmp(a, b, la);
}

/* The origins' say: in the first round only the same origin pairs; in
 * the second, one of no origin (a C caller's, a file before version 9)
 * pairs as before, and so do two whose origins have no partner of that
 * key on the other side (the script was edited: a function moved). */
static int origins_allow(const pairing *p, int i, int k, int by_origin)
{
    const char *lo = p->live[i]->origin, *so = p->st->h[k].origin;
    if (by_origin) return same_origin(lo, so, by_origin);
    return !lo[0] || !so[0] || (p->live_alone[i] && p->saved_alone[k]);
}

/* Live hooks i and m are ordered against each other: the same point, name
 * and shape (and, in the round by origin, the same origin). */
static int one_group(const pairing *p, int i, int m, int by_origin)
{
    const as_callback *a = p->live[i], *b = p->live[m];
    return a->type == b->type && !strcmp(a->name, b->name) && as_trigger_same_shape(a->trigger, b->trigger) &&
           (!by_origin || same_origin(a->origin, b->origin, by_origin));
}

/* One round over the hooks still unpaired: first those with the same
 * times, a period's own t0 included (the first such saved one not taken,
 * wherever it is: a script may install them in another order), then
 * those with the same times but a period's t0 (as before that first pass),
 * then the rest, each between the pairs
 * made in its group (one_group), in order, by the first whose times
 * differ (a hook whose saved partner is gone starts afresh rather than
 * take the next one's times). */
static void pair_round(pairing *p, int by_origin)
{
    const stash *st = p->st;
    for (int pass = 0; pass < 3; pass++)
        for (int i = 0; i < p->n; i++) {
            if (p->match[i] >= 0) continue;
            int from = 0, end = st->nh;
            for (int m = i - 1; pass == 2 && m >= 0; m--)
                if (p->match[m] >= 0 && one_group(p, i, m, by_origin)) {
                    from = p->match[m] + 1;
                    break;
                }
            for (int m = i + 1; pass == 2 && m < p->n; m++)
                if (p->match[m] >= 0 && one_group(p, i, m, by_origin)) {
                    end = p->match[m];
                    break;
                }
            /* (the same times wherever they are: two hooks of one name
             * installed again in the other order matched in order only,
             * and an at= that had fired took no state and fired again) */
            for (int k = from; k < end; k++) {
                const saved_hook *h = &st->h[k];
                if (p->taken[k] || !same_key(h, p->live[i]) || !origins_allow(p, i, k, by_origin) ||
                    (pass == 0 && !same_times(h->trigger, p->live[i]->trigger)) ||
                    (pass == 1 && !same_trigger(h->trigger, p->live[i]->trigger)))
                    continue;
                p->match[i] = k, p->taken[k] = 1;
                break;
            }
        }
}

/* Each live hook takes the trigger state of a saved one of the same point,
 * name and shape: first one of the same origin (where its code is, from
 * format 9: two such hooks installed again in another order, or with
 * other times, keep their own states), then the rest as before the
 * origins (pair_round; protocol.constant's at= is the time it is
 * installed: on a resumed run, the file's). Its times and state are then
 * the saved hook's, so it fires as the hook of the run that never stopped
 * (an at= that fired there does not fire again; a period keeps its
 * marks). A hook whose match is a tombstone (removed during the run,
 * tombstones.c) takes its state and is removed again, so it stays removed
 * (and is a tombstone of this shell's). A hook with no saved match (one
 * new to the resumed run) starts afresh, as now; a tombstone no hook
 * takes stays one of this shell's, where it was among the hooks, so a
 * save of the resumed run holds it still. Returns the number restored,
 * or -1 with no memory. */
static int restore_hooks(as_shell *s, stash *st)
{
    int n = 0, restored = 0;
    for (int i = 0; i < s->ncb; i++) n += !s->cb[i].dead && s->cb[i].type != AS_CB_WATCH && !s->cb[i].trigger_dropped;
    if (!st->nh) return 0;
    int room = n ? n : 1;
    pairing p = {st, malloc((size_t)room * sizeof *p.live), 0, malloc((size_t)room * sizeof *p.match),
                 calloc((size_t)st->nh, sizeof *p.taken), calloc((size_t)room, 1), calloc((size_t)st->nh, 1)};
    long long *gone = malloc((size_t)room * sizeof *gone); /* the ids of those that take a tombstone */
    long long *place = malloc((size_t)st->nh * sizeof *place);
    if (!p.live || !p.match || !p.taken || !p.live_alone || !p.saved_alone || !gone || !place) {
        free(p.live), free(p.match), free(p.taken), free(p.live_alone), free(p.saved_alone), free(gone), free(place);
        return -1;
    }
    for (int i = 0; i < s->ncb; i++)
        if (!s->cb[i].dead && s->cb[i].type != AS_CB_WATCH && !s->cb[i].trigger_dropped) {
            p.match[p.n] = -1;
            p.live[p.n++] = &s->cb[i];
        }
    for (int i = 0; i < n; i++) p.live_alone[i] = p.live[i]->origin[0] != 0;
    for (int k = 0; k < st->nh; k++) p.saved_alone[k] = st->h[k].origin[0] != 0;
    for (int i = 0; i < n; i++)
        for (int k = 0; k < st->nh; k++)
            if (same_origin(p.live[i]->origin, st->h[k].origin, BY_CODE) && same_key(&st->h[k], p.live[i]))
                p.live_alone[i] = p.saved_alone[k] = 0;
    pair_round(&p, BY_WHOLE);
    pair_round(&p, BY_CODE);
    pair_round(&p, BY_NONE);
    int ngone = 0;
    for (int i = 0; i < n; i++)
        if (p.match[i] >= 0) {
            const saved_hook *h = &st->h[p.match[i]];
            copy_trigger_state(p.live[i]->trigger, h->trigger);
            /* and its origin, where it has one: the saved run's hook it is
             * (a save of this run then writes the file the run wrote) */
            if (h->origin[0]) snprintf(p.live[i]->origin, sizeof p.live[i]->origin, "%s", h->origin);
            restored++;
            if (st->h[p.match[i]].removed) gone[ngone++] = p.live[i]->id;
        }
    /* the place of each tombstone no hook took: after the live hook that
     * took the saved hook before it (its place in a later save) */
    long long after = 0;
    for (int k = 0; k < st->nh; k++) {
        for (int i = 0; i < n; i++)
            if (p.match[i] == k) after = p.live[i]->id;
        place[k] = after;
    }
    /* by id, after the walk: a removal outside a pass moves the records */
    for (int i = 0; i < ngone; i++) as_remove_again(s, gone[i]);
    for (int k = 0; k < st->nh; k++)
        if (st->h[k].removed && !p.taken[k]) {
            saved_hook *h = &st->h[k];
            as_tombstone_keep(s, place[k], h->point, h->name, h->origin, h->trigger);
            h->trigger = NULL; /* the shell's now */
        }
    free(p.live), free(p.match), free(p.taken), free(p.live_alone), free(p.saved_alone), free(gone), free(place);
    return restored;
}

int as_restore_watches(as_shell *s, char *err, size_t errlen)
{
    AS_NEED(s, NULL, err, errlen, -1);
    stash *st = find_stash(s);
    if (!st) return 0;
    /* the hooks' first, whatever the watches' verdict */
    if (st->has_hooks) restore_hooks(s, st);
    int n = st->n, rc = n, nw = as_watch_count(s);
    if (n == 0) { /* no watch states: new rules start afresh */
    } else if (nw != n) {
        rc = -1;
        as_fail_to(err, errlen, AS_EINVAL,
             "checkpoint: %d watch%s saved but %d installed; re-install the same rules in the same order",
             n, n == 1 ? "" : "es", nw);
    }
    for (int i = 0; rc > 0 && i < n; i++) {
        const saved_watch *sw = &st->w[i];
        const as_watch *w = as_watch_at(s, i);
        if (w->quantity != sw->quantity || w->threshold != sw->threshold || !same_trigger(w->trigger, sw->trigger)) {
            rc = -1;
            as_fail_to(err, errlen, AS_EINVAL,
                 "checkpoint: watch %d ('%s') differs from the saved one ('%s': %s, threshold %g)", i + s->index_base,
                 w->name, sw->name, as_quantity_name(sw->quantity), sw->threshold);
        }
    }
    for (int i = 0; rc > 0 && i < n; i++) {
        const saved_watch *sw = &st->w[i];
        as_watch *w = as_watch_at(s, i);
        w->primed = sw->primed;
        memcpy(w->side, sw->side, (size_t)s->ns);
        as_watch_bound_drop(w); /* proved for the sides it saw, not these */
        copy_trigger_state(w->trigger, sw->trigger);
    }
    /* applied or refused, the stash has served */
    as_stash_free(st);
    s->stash = NULL;
    s->stash_free = NULL;
    return rc;
}
