/* The update with the kept forces (an active step, resident.c): step_exp's
 * operations on rings [r0, r1) of the rows, in place (no pass reads them
 * meanwhile), and on a pole whose ring the block holds; x^2 + v^2 into
 * the 16 lanes of a. Built once per kernel level (kernels.c), like the
 * force pass whose in-pass step it shares (update.h). */
#include "activeshell.h"
#include "internal.h"
#include "update.h"

void AS_K(as_resident_sweep)(as_resident *r, int r0, int r1, double e1, double e2, double h, double *a)
{
    size_t o = (size_t)r0 * r->W;
    for (int c = 0; c < 3; c++)
        as_resident_update(r->X[r->cur][c] + o, r->X[r->cur][c] + o, r->V[c] + o, r->F[c] + o, r->mask + o, r1 - r0,
                           r->nphi, r->W, e1, e2, h, a);
    if (r0 == 0) as_resident_pole_update(r->ps, r->vs, r->fs, e1, e2, h, a);
    if (r1 == r->nr) as_resident_pole_update(r->pn, r->vn, r->fn, e1, e2, h, a);
}
