/* The paper's update on the grid's rows (the grid-resident state,
 * resident.c), in the vectors of the kernel level's native width
 * (simd.h): the in-pass step (forces.c, chunk by chunk) and the sweep
 * after a fused pass (sweep.c) share it. Included by the kernel sources
 * only, so that each level has its own copy: a vector wider than the
 * level's registers is kept in memory by the compiler (measured: the
 * update in eight-wide vectors took 17 instructions a double at AVX2,
 * 31-42% of a run's step's instructions). */
#ifndef AS_UPDATE_H
#define AS_UPDATE_H

#include "internal.h"
#include "simd.h"

/* The 16 lanes of a sum by index: lane l gets the terms of indices l,
 * l + 16, l + 32.. in that order, from 16 / AS_VW vectors, so that every
 * width adds the same terms in the same order (the same bits), with
 * independent additions to overlap. */
#define AS_SUM_VECTORS (16 / AS_VW)

/* nrows rows (W wide, a multiple of 8) from their forces f, as step_exp's:
 * v = v e1 + e2 f, then xo = xi + h v; whole rows, the ghost columns too.
 * A ghost column c in 1..W-2 needs no copy after: where its x, v and f
 * hold a real column's bits, as the pass makes them (its stencils at c
 * read columns c - 1 .. c + 1 only, all copies there, in the real
 * column's order: forces.c, curvature.c), the same operations give it the
 * same bits. Columns 0 and W-1 do not: their stencils reach past the row
 * (column 0 reads zeros before it, W-1 the next row), so their x is
 * copied from the real columns after the update, and their v is never
 * read. (With every ghost of x and v copied, a run's step at 394
 * vertices took 8-9% longer passive, 4-5% active: performance-history.md.)
 * In the same loop the new
 * state's x^2 + v^2 of the real columns (mask 1; a ghost's term is +0
 * whatever it holds) into the 16 lanes of a by index, in order: the sum
 * as_check_state makes (a in the rows' memory, not on the stack, whose
 * over-aligned vector slots AddressSanitizer's fake stack does not
 * honour). xo may be xi (in place: each element is read before it is
 * written), so they are not restrict. */
AS_VINLINE void as_resident_update(const double *xi, double *xo, double *restrict v, const double *restrict f,
                                   const double *restrict mask, int nrows, int nphi, int W, double e1, double e2,
                                   double h, double *restrict a)
{
    const as_vd zero = {0};
    as_vd acc[AS_SUM_VECTORS];
    for (int q = 0; q < AS_SUM_VECTORS; q++) acc[q] = as_vload(a + q * AS_VW);
    size_t n = (size_t)nrows * W;
    for (size_t k0 = 0; k0 < n; k0 += 16)
#pragma GCC unroll 8
        for (int q = 0; q < AS_SUM_VECTORS; q++) {
            size_t k = k0 + (size_t)q * AS_VW;
            if (k >= n) break; /* (n is a multiple of 8, not of 16) */
            as_vd vk = as_vload(v + k) * e1 + e2 * as_vload(f + k);
            as_vd xk = as_vload(xi + k) + h * vk;
            as_vstore(v + k, vk), as_vstore(xo + k, xk);
            /* the mask's 1 selects the term (1 y is y), its 0 gives +0 */
            acc[q] += (as_vd)((as_vi)(xk * xk + vk * vk) & (as_vload(mask + k) != zero));
        }
    for (int q = 0; q < AS_SUM_VECTORS; q++) as_vstore(a + q * AS_VW, acc[q]);
    for (int j = 0; j < nrows; j++) { /* (as as_fill_ghosts: column W - 1 - nphi is already new) */
        double *row = xo + (size_t)j * W;
        row[0] = row[nphi], row[W - 1] = row[W - 1 - nphi];
    }
}

/* A pole's update, as step_exp's, its x^2 + v^2 into lane 0 of a. */
static inline void as_resident_pole_update(double *x, double *v, const double *f, double e1, double e2, double h,
                                           double *a)
{
    for (int c = 0; c < 3; c++) {
        v[c] = v[c] * e1 + e2 * f[c];
        x[c] += h * v[c];
        a[0] += x[c] * x[c] + v[c] * v[c];
    }
}

#endif
