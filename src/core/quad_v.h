/* A row of quadrilaterals' pressure shares in vectors of the kernel
 * level's width (forces.c, ring_row; bench/probe_fusion.c). */
#ifndef AS_QUAD_V_H
#define AS_QUAD_V_H

#include "simd.h"

/* Quadrilaterals between rings j and j+1, VW at a time: quad_v gives
 * quads k.. their shares, A to a = (j,k), D to d = (j+1,k), B to b =
 * (j,k+1), C to c = (j+1,k+1), from the columns k.. (x0 of ring j, x1 of
 * ring j+1) and k+1.. (x0n, x1n). With m the centre and primes measured
 * from it, the virtual triangle (a, b, m) has area vector a' x b' / 2 and
 * goes to a and b, so a's share is a' x b' + d' x a' = a' x (b - d) (times
 * hp), one cross product with a diagonal. With p = c - a, q = d - b and
 * w = (a - b) + (c - d), a' = w/4 - p/2, b' = -q/2 - w/4, c' = w/4 + p/2,
 * d' = q/2 - w/4, and the four shares are N - U, N - V, N + U, N + V with
 * N = (hp/2) p x q, U = (hp/4) w x q, V = (hp/4) w x p: the centre drops
 * out, 60 operations a quad instead of 84 (docs/performance-history.md). */
/* a - b in the cross products (bench/probe_fusion.c -DFMA_ADDS times them
 * issued to the FMA pipes instead: no faster, docs/performance.md) */
#ifndef AS_CROSS_DIFF
#define AS_CROSS_DIFF(a, b) ((a) - (b))
#endif

AS_VINLINE void quad_v(const as_vd x0[3], const as_vd x0n[3], const as_vd x1[3], const as_vd x1n[3], double hp,
                       as_vd A[3], as_vd B[3], as_vd C[3], as_vd D[3])
{
    as_vd p[3], q[3], ph[3], wq[3];
    for (int i = 0; i < 3; i++) {
        p[i] = x1n[i] - x0[i], q[i] = x1[i] - x0n[i];
        ph[i] = (0.5 * hp) * p[i], wq[i] = (0.25 * hp) * ((x0[i] - x0n[i]) + (x1n[i] - x1[i]));
    }
#define AS_CROSS(u, v) {AS_CROSS_DIFF(u[1] * v[2], u[2] * v[1]), AS_CROSS_DIFF(u[2] * v[0], u[0] * v[2]), \
                        AS_CROSS_DIFF(u[0] * v[1], u[1] * v[0])}
    as_vd N[3] = AS_CROSS(ph, q), U[3] = AS_CROSS(wq, q), V[3] = AS_CROSS(wq, p);
#undef AS_CROSS
    for (int i = 0; i < 3; i++) A[i] = N[i] - U[i], B[i] = N[i] - V[i], C[i] = N[i] + U[i], D[i] = N[i] + V[i];
}

#endif
