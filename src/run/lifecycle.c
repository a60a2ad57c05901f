/* The end of a shell's life: what the run layer attached to it (callbacks,
 * the numerics' state, a checkpoint's waiting watch states), through their
 * own free functions, then the network itself. Here, above both, so that
 * the network (network.c) knows nothing of callbacks. */
#include "activeshell.h"
#include "internal.h"

void as_free(as_shell *s)
{
    if (!s) return; /* as free(NULL) */
    /* its own callback freeing the running shell: the run would step a
     * freed network; it is left for the caller to free after as_run */
    if (s->running) {
        as_refuse(s, NULL, 0, "as_free: the shell is running (a callback cannot free its own shell; free it after as_run returns)");
        return;
    }
    as_callbacks_free(s);
    if (s->numerics_free) s->numerics_free(s->numerics);
    if (s->stash_free) s->stash_free(s->stash);
    as_sym_free(s);
    as_network_free(s);
}
