/* The update with the kept forces (an active step, resident.c): step_exp's
 * operations on the rows, in place (no pass reads them meanwhile). Built
 * once per kernel level (kernels.c), like the force pass whose in-pass
 * step it shares (update.h). */
#include "activeshell.h"
#include "internal.h"
#include "update.h"

void AS_K(as_resident_sweep)(as_resident *r, double e1, double e2, double h, double *a)
{
    for (int c = 0; c < 3; c++)
        as_resident_update(r->X[r->cur][c], r->X[r->cur][c], r->V[c], r->F[c], r->mask, r->nr, r->nphi, r->W, e1, e2,
                           h, a);
    as_resident_pole_update(r->ps, r->vs, r->fs, e1, e2, h, a);
    as_resident_pole_update(r->pn, r->vn, r->fn, e1, e2, h, a);
}
