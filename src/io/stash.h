/* The states a checkpoint holds for the callbacks it cannot hold (watches
 * and hooks: their code is the caller's), kept with a loaded shell
 * (s->stash) until the caller has installed them again and
 * as_restore_watches puts the states back (restore.c). checkpoint.c
 * writes and reads them; restore.c pairs and frees them. */
#ifndef AS_STASH_H
#define AS_STASH_H

#include "internal.h"

/* Watch states read from a file, kept with the shell until the caller has
 * re-created the watches (as_restore_watches). */
typedef struct saved_watch {
    int quantity, initial, primed;
    double threshold;
    char name[48];
    as_trigger *trigger;
    signed char *side;
} saved_watch;

/* Hook trigger states read from a file (version 6 on), put back on the
 * hooks re-installed by then (as_restore_watches: hooks and their code are
 * not in the file). */
typedef struct saved_hook {
    int point;
    int removed;   /* a tombstone: the hook installed again that takes it is removed again */
    char name[48];
    char origin[AS_HOOK_ORIGIN_MAX]; /* "" none (a C caller's hook, a file before version 9) */
    as_trigger *trigger;
} saved_hook;

typedef struct stash {
    int n;
    saved_watch *w;
    int has_hooks; /* the file has a hooks section (version 6 on) */
    int nh;
    saved_hook *h;
    long step;     /* the shell's step at the load: a save after a step writes the live hooks */
} stash;

/* Frees a stash and what it holds (restore.c); NULL is a no-op. */
void as_stash_free(void *ud);

/* The stash is a field of the shell (s->stash), freed with it. */
static inline stash *find_stash(const as_shell *s)
{
    return s->stash;
}

#endif
