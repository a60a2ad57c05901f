/* Writes valid checkpoints into a folder (the first argument), as the
 * starting corpus of fuzz_checkpoint: small globes with and without forces
 * cached, watches of each trigger kind, waiting watch states, extra data,
 * hooks with trigger states (format 6) and one a callback removed, saved
 * as removed (format 8), one with an origin (format 9). */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int nop(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    (void)s, (void)c, (void)n, (void)initial, (void)ud;
    return AS_HOOK_CONTINUE;
}

/* a hook that removes itself the first time it runs (its id in *ud) */
static int remove_self(as_shell *s, void *ud)
{
    as_remove(s, *(long long *)ud);
    return AS_HOOK_CONTINUE;
}

static int hook_nop(as_shell *s, void *ud)
{
    (void)s, (void)ud;
    return AS_HOOK_CONTINUE;
}

static int write_seed(const char *dir, int k, const as_shell *s, const char *extra)
{
    char path[4096], err[256];
    snprintf(path, sizeof path, "%s/seed-%d.ckpt", dir, k);
    if (as_save(s, path, extra, extra ? strlen(extra) : 0, err, sizeof err)) {
        fprintf(stderr, "seeds: %s\n", err);
        return 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: seeds DIR\n");
        return 2;
    }
    as_globe_def d = as_default_globe();
    d.ntheta = 3;
    d.nphi = 4;
    as_shell *s;
    char err[256];
    int bad = 0;
    if (as_globe(&s, &d, err, sizeof err)) return 1;
    bad |= write_seed(argv[1], 0, s, NULL);
    s->pressure = 0.05;
    as_trigger *every = as_trigger_new(AS_TRIG_EVERY), *period = as_trigger_new(AS_TRIG_PERIOD);
    every->n = 2;
    period->period = 0.1;
    as_trigger *both = as_trigger_new(AS_TRIG_OR), *not = as_trigger_new(AS_TRIG_NOT);
    both->a = as_trigger_new(AS_TRIG_AT);
    both->a->t0 = 0.5;
    both->b = not;
    not->a = as_trigger_new(AS_TRIG_BEFORE);
    not->a->t0 = 0.2;
    as_add_watch(s, AS_Q_CURVATURE, 0.1, 1, NULL, nop, NULL, NULL, "chi");
    as_add_watch(s, AS_Q_STRAIN, 0.01, 0, every, nop, NULL, NULL, "strain");
    as_add_watch(s, AS_Q_LENGTH, 7.0, 1, period, nop, NULL, NULL, "length");
    as_add_watch(s, AS_Q_TENSION, 1e-3, 1, both, nop, NULL, NULL, "tension");
    as_run_def r = {INFINITY, 20, 0};
    as_run(s, &r, NULL);
    bad |= write_seed(argv[1], 1, s, "extra\001data");
    as_forces(s); /* forces cached */
    bad |= write_seed(argv[1], 2, s, NULL);
    /* a loaded shell whose watch states still wait */
    char path[4096];
    snprintf(path, sizeof path, "%s/seed-1.ckpt", argv[1]);
    as_shell *t;
    if (as_load(&t, path, NULL, NULL, err, sizeof err) == AS_OK) {
        t->dyn.integrator = AS_INT_COUNT - 1;
        bad |= write_seed(argv[1], 3, t, "x");
        as_free(t);
    }
    /* hooks: an at= that fired, a period on its marks, an OR of two at=
     * (with an origin), and a one-shot that removed itself (a tombstone) */
    as_trigger *at = as_trigger_new(AS_TRIG_AT), *marks = as_trigger_new(AS_TRIG_PERIOD);
    as_trigger *either = as_trigger_new(AS_TRIG_OR), *once = as_trigger_new(AS_TRIG_AT);
    if (at && marks && either && once) {
        at->t0 = s->t + 0.05;
        marks->period = 0.03;
        either->a = as_trigger_new(AS_TRIG_AT), either->b = as_trigger_new(AS_TRIG_AT);
        if (either->a && either->b) either->a->t0 = s->t + 0.02, either->b->t0 = s->t + 0.5;
        once->t0 = s->t + 0.04;
        static long long once_id;
        as_add_hook(s, AS_HOOK_BEFORE_FORCE, at, hook_nop, NULL, NULL, 0, "at");
        as_add_hook(s, AS_HOOK_AFTER_STEP, marks, hook_nop, NULL, NULL, 0, "marks");
        as_add_hook_from(s, AS_HOOK_AFTER_STEP, either, hook_nop, NULL, NULL, 0, "either", "seeds.lua:3@seeds.lua:9");
        once_id = as_add_hook(s, AS_HOOK_BEFORE_FORCE, once, remove_self, &once_id, NULL, 0, "once");
        as_run_def r2 = {s->t + 0.1, 0, 0};
        as_run(s, &r2, NULL);
        bad |= write_seed(argv[1], 4, s, NULL);
    }
    as_free(s);
    return bad;
}
