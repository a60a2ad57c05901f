/* Tombstones: the hooks removed from a shell, kept for its checkpoints.
 *
 * A hook's code is not in a checkpoint: a resumed run installs its hooks
 * again (a model script's setup) and each takes the saved state of its
 * saved partner. A hook a callback removed during the run (a one-shot
 * that removed itself after it fired, one another callback took off) had
 * no partner, so its install on the resume started afresh and its past
 * at= fired again. Its tombstone is that partner: the point, name and a
 * copy of the trigger with its state when it was removed, saved as a
 * removed hook; the hook installed again that matches it is removed again
 * at once (checkpoint.c). A hook the script removes between runs leaves
 * none (as_remove, callbacks.c): its code removes it again on a resume.
 * A loaded tombstone that no hook installed again takes is kept as one of
 * the resumed shell's (as_tombstone_keep): the hook is still removed in
 * the run that never stopped, so a later part that installs it again must
 * find it.
 *
 * Only the latest life of a hook counts: a hook installed with the point,
 * name and trigger shape of a tombstone supersedes it (removed, then
 * installed again under that name), unless both have origins that differ
 * (another hook's code, as_add_hook_from; the closure's own values at
 * the origin's end are left out of this), which also bounds a script that
 * installs and removes a hook each step to one tombstone. A script that
 * names a new hook each time is bounded by AS_TOMBSTONES_MAX, the newest
 * kept. Kept in id order, the order the hooks were installed. */
#include "activeshell.h"
#include "internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The tree's kinds, counts, times and state; a predicate's function stays
 * with the hook (freed with it): a checkpoint never holds one. NULL with
 * no memory (*nomem set). */
static as_trigger *copy_tree(const as_trigger *t, int *nomem)
{
    if (!t || *nomem) return NULL;
    as_trigger *c = as_trigger_new(t->kind);
    if (!c) {
        *nomem = 1;
        return NULL;
    }
    c->n = t->n, c->phase = t->phase;
    c->t0 = t->t0, c->period = t->period, c->next = t->next, c->fired = t->fired;
    c->a = copy_tree(t->a, nomem);
    c->b = copy_tree(t->b, nomem);
    return c;
}

static void drop(as_shell *s, int i)
{
    as_trigger_free(s->tomb[i].trigger);
    memmove(&s->tomb[i], &s->tomb[i + 1], (size_t)(s->ntomb - i - 1) * sizeof *s->tomb);
    s->ntomb--;
}

/* Takes trig (freed here if there is no room); in id order, after those
 * of the same id. */
static void insert(as_shell *s, long long id, int point, const char *name, const char *origin, as_trigger *trig)
{
    if (s->ntomb == AS_TOMBSTONES_MAX) drop(s, 0); /* the oldest */
    if (s->ntomb == s->cap_tomb) {
        int cap = s->cap_tomb ? 2 * s->cap_tomb : 8;
        as_tombstone *t = realloc(s->tomb, (size_t)cap * sizeof *t);
        if (!t) {
            as_trigger_free(trig);
            return;
        }
        s->tomb = t;
        s->cap_tomb = cap;
    }
    /* by id: a callback may remove an older hook after a newer one */
    int at = s->ntomb;
    while (at > 0 && s->tomb[at - 1].id > id) at--;
    memmove(&s->tomb[at + 1], &s->tomb[at], (size_t)(s->ntomb - at) * sizeof *s->tomb);
    as_tombstone *t = &s->tomb[at];
    t->id = id;
    t->point = point;
    snprintf(t->name, sizeof t->name, "%s", name);
    snprintf(t->origin, sizeof t->origin, "%s", origin);
    t->trigger = trig;
    s->ntomb++;
}

void as_tombstone_bury(as_shell *s, const as_callback *c)
{
    if (c->type == AS_CB_WATCH) return; /* (a watch's state is checked by count and order, not matched) */
    /* a tree edited to hold itself or share nodes is never walked, nor
     * saved: the hook was left out of the file alive, and is now */
    if (c->trigger_dropped || (c->trigger && as_trigger_nodes(c->trigger, AS_TRIGGER_WALK_BUDGET) < 0)) return;
    int nomem = 0;
    as_trigger *copy = copy_tree(c->trigger, &nomem);
    if (nomem) { /* none: the hook starts afresh on a resume, as it did before tombstones */
        as_trigger_free(copy);
        return;
    }
    insert(s, c->id, c->type, c->name, c->origin, copy);
}

/* A removed hook of the saved run that the resumed one did not install
 * again: still removed there, so a later save must hold it (a third part
 * that installs it again removes it again, not fire it afresh). */
void as_tombstone_keep(as_shell *s, long long after_id, int point, const char *name, const char *origin,
                       as_trigger *trig)
{
    insert(s, after_id, point, name, origin, trig);
}

/* An origin's length without the closure's own values ("#" and 8 hex
 * digits, as the Lua binding ends it): a hook installed again from the
 * same place with other values (a step's number) is the same hook's
 * next life, as before the values were in the origin. */
static size_t place_length(const char *o)
{
    size_t n = strlen(o);
    return n >= 9 && o[n - 9] == '#' && strspn(o + n - 8, "0123456789abcdef") == 8 ? n - 9 : n;
}

/* Two origins that may name one hook: the same place, or either none
 * (unknown) */
static int origins_agree(const char *a, const char *b)
{
    size_t la = place_length(a), lb = place_length(b);
    return !a[0] || !b[0] || (la == lb && !memcmp(a, b, la));
}

void as_tombstone_supersede(as_shell *s, int point, const char *name, const char *origin, const as_trigger *trig)
{
    for (int i = s->ntomb - 1; i >= 0; i--)
        if (s->tomb[i].point == point && !strcmp(s->tomb[i].name, name) && origins_agree(s->tomb[i].origin, origin) &&
            as_trigger_same_shape(s->tomb[i].trigger, trig))
            drop(s, i);
}

void as_tombstones_free(as_shell *s)
{
    for (int i = 0; i < s->ntomb; i++) as_trigger_free(s->tomb[i].trigger);
    free(s->tomb);
    s->tomb = NULL;
    s->ntomb = s->cap_tomb = 0;
}
