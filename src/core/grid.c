/* The grid layout used by the fast kernels. The globe's ring vertices form
 * an nrings x nphi grid; the kernels copy positions into structure-of-
 * arrays rows with one ghost column (column nphi repeats column 0), so that
 * every loop over a ring runs at unit stride and vectorises. The poles are
 * kept apart. Forces come back through the same layout. */
#include "activeshell.h"
#include "internal.h"

#include <string.h>

size_t as_grid_doubles(int nrings, int nphi, int ntheta)
{
    size_t W = (size_t)nphi + 1, cells = (size_t)nrings * W;
    /* X Y Z, FX FY FZ, ring tangents, lengths and 1/lengths (5), long
     * tangents, lengths and 1/lengths per layer (5), per-ring temporaries
     * (8 rows of 3 W) */
    return 11 * cells + 5 * (size_t)ntheta * nphi + 8 * 3 * W + 64;
}

void as_grid_map(as_shell *s, as_grid *g)
{
    int nr = s->nrings, nphi = s->globe.nphi;
    size_t W = (size_t)nphi + 1, cells = (size_t)nr * W;
    double *w = s->work;
    g->nr = nr;
    g->nphi = nphi;
    g->W = (int)W;
    g->X = w, g->Y = w + cells, g->Z = w + 2 * cells;
    g->FX = w + 3 * cells, g->FY = w + 4 * cells, g->FZ = w + 5 * cells;
    g->rx = w + 6 * cells, g->ry = w + 7 * cells, g->rz = w + 8 * cells, g->rL = w + 9 * cells;
    g->rI = w + 10 * cells;
    w += 11 * cells;
    size_t lay = (size_t)s->globe.ntheta * nphi;
    g->ux = w, g->uy = w + lay, g->uz = w + 2 * lay, g->uL = w + 3 * lay, g->uI = w + 4 * lay;
    w += 5 * lay;
    for (int i = 0; i < 8; i++) g->tmp[i] = w + i * 3 * W;
}

/* Grid forces plus the pole forces into f. */
void as_grid_unpack_forces(const as_shell *s, const as_grid *g, const double *fs, const double *fn, double *f)
{
    for (int j = 0; j < g->nr; j++) as_grid_unpack_row(g, j, f);
    memcpy(f + 3 * s->south, fs, 3 * sizeof(double));
    memcpy(f + 3 * s->north, fn, 3 * sizeof(double));
}
