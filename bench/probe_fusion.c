/* Probe (issue 16, not part of make bench): does a divider-bound loop hide
 * under an add-bound one when the two are fused? Three loops on rows held
 * in L1, 15 rings of 32 columns at AVX-512: "rows", ring_row's work with
 * pressure (forces.c: quad_v and the vertex sums); "tans", the fused
 * pass's tangents with their spring forces (curvature.c: one square root
 * and one division a spring); "fused", both in one loop, per tangent
 * vectors in each ring_row iteration. Prints cycles per 8 columns at the
 * clock implied by the measured FMA peak (3.375 GHz). If the core
 * overlapped them, fused would be near max(rows, tans), not their sum.
 *   gcc -O3 -march=x86-64-v4 -ffp-contract=off -fno-math-errno -Isrc/core \
 *       bench/probe_fusion.c -o /tmp/probe_fusion -lm && /tmp/probe_fusion 1
 * With -DRSQRT the tangents take 1/L from vrsqrt14pd and two Newton steps
 * instead of a square root and a division (add -ffp-contract=fast to
 * contract them into FMA). With -DFMA_ADDS the quadrilaterals' cross
 * products make their differences as -(b * 1) + a, the same bits on the
 * FMA pipes, which an add-bound loop would leave idle.
 */
#define AS_LEVEL 4
#ifdef FMA_ADDS
#include <immintrin.h>
static inline __attribute__((always_inline)) __m512d one_opaque(void) {
    __m512d one = _mm512_set1_pd(1.0);
    __asm__("" : "+v"(one)); /* so that the product is not folded back into a subtraction */
    return one;
}
#define AS_CROSS_DIFF(a, b) ((as_vd)_mm512_fnmadd_pd((__m512d)(b), one_opaque(), (__m512d)(a)))
#endif
#include "quad_v.h"
#include "simd.h"
#include <immintrin.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#define W 32
#define NR 15
static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
static double X[3][(4 * NR + 1) * W + 16] __attribute__((aligned(64)));
static double S[3][4 * NR * W + 16] __attribute__((aligned(64))),
    L[3][(4 * NR + 2) * W + 16] __attribute__((aligned(64)));
static double D[3][W + 16] __attribute__((aligned(64))), F[3][4 * NR * W + 16] __attribute__((aligned(64)));
static double T[4][(4 * NR + 1) * W + 16] __attribute__((aligned(64))),
    SS[3][(4 * NR + 1) * W + 16] __attribute__((aligned(64)));
static double K[(4 * NR + 1) * W + 16], L0[(4 * NR + 1) * W + 16];
AS_VINLINE void tan_v(const double *ax, const double *ay, const double *az, const double *bx, const double *by,
                      const double *bz, const double *k, const double *l0, double *tx, double *ty, double *tz,
                      double *ti, double *sx, double *sy, double *sz, int o) {
    as_vd dx = as_vload(bx + o) - as_vload(ax + o), dy = as_vload(by + o) - as_vload(ay + o),
          dz = as_vload(bz + o) - as_vload(az + o);
    as_vd q = dx * dx + dy * dy + dz * dz;
#ifdef RSQRT /* issue 16's item 2: the hardware's 14-bit 1/sqrt, two Newton steps */
    as_vd y = (as_vd)_mm512_rsqrt14_pd((__m512d)q), hq = 0.5 * q;
    y = y * (1.5 - hq * y * y);
    y = y * (1.5 - hq * y * y);
    as_vd inv = y, Lv = q * y;
#else
    as_vd Lv = (as_vd)_mm512_sqrt_pd((__m512d)q), inv = 1.0 / Lv;
#endif
    as_vd t0 = dx * inv, t1 = dy * inv, t2 = dz * inv;
    as_vstore(ti + o, inv);
    as_vstore(tx + o, t0);
    as_vstore(ty + o, t1);
    as_vstore(tz + o, t2);
    as_vd e = Lv - as_vload(l0 + o), c = as_vload(k + o) * e * e * e;
    as_vstore(sx + o, c * t0);
    as_vstore(sy + o, c * t1);
    as_vstore(sz + o, c * t2);
}
AS_VINLINE void row_v(int j, double hp, int k, as_vd sp[3], as_vd bp[3], as_vd cp[3]) {
    size_t o = (size_t)j * W;
    as_vd A[3], B[3], C[3], Dd[3], x0[3], x1[3], x0n[3], x1n[3];
    for (int i = 0; i < 3; i++) {
        x0[i] = as_vload(X[i] + o + k);
        x1[i] = as_vload(X[i] + o + W + k);
        x0n[i] = as_vnext(x0[i], as_vload(X[i] + o + k + 8));
        x1n[i] = as_vnext(x1[i], as_vload(X[i] + o + W + k + 8));
    }
    quad_v(x0, x0n, x1, x1n, hp, A, B, C, Dd);
    for (int i = 0; i < 3; i++) {
        as_vd sk = as_vload(S[i] + o + k);
        as_vd f = ((0.0 + (sk - as_vprev(sp[i], sk))) - as_vload(L[i] + o + k)) + as_vload(L[i] + o + k + W);
        sp[i] = sk;
        f = f + as_vload(D[i] + k);
        f = f + (A[i] + as_vprev(bp[i], B[i]));
        as_vstore(F[i] + o + k, f);
        as_vstore(D[i] + k, Dd[i] + as_vprev(cp[i], C[i]));
        bp[i] = B[i];
        cp[i] = C[i];
    }
}
__attribute__((noinline)) void rows(double hp) {
    for (int j = 0; j < NR - 1; j++) {
        const as_vd z = {0};
        as_vd sp[3] = {z, z, z}, bp[3] = {z, z, z}, cp[3] = {z, z, z};
        for (int k = 0; k < W; k += 8)
            row_v(j, hp, k, sp, bp, cp);
    }
}
__attribute__((noinline)) void tans(int nrow) {
    for (int o = 0; o < nrow * W; o += 8)
        tan_v(X[0], X[1], X[2], X[0] + 1, X[1] + 1, X[2] + 1, K, L0, T[0], T[1], T[2], T[3], SS[0], SS[1], SS[2], o);
}
__attribute__((noinline)) void fused(double hp, int per) {
    for (int j = 0; j < NR - 1; j++) {
        const as_vd z = {0};
        as_vd sp[3] = {z, z, z}, bp[3] = {z, z, z}, cp[3] = {z, z, z};
        for (int k = 0; k < W; k += 8) {
            row_v(j, hp, k, sp, bp, cp);
            for (int r = 0; r < per; r++) {
                int o = (j * per + r) * W + k;
                if (o < 4 * NR * W)
                    tan_v(X[0], X[1], X[2], X[0] + 1, X[1] + 1, X[2] + 1, K, L0, T[0], T[1], T[2], T[3], SS[0], SS[1],
                          SS[2], o);
            }
        }
    }
}
int main(int argc, char **argv) {
    int per = argc > 1 ? atoi(argv[1]) : 1;
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < (4 * NR + 1) * W + 16; i++)
            X[c][i] = sin(i * 0.37 + c) + 2 * c + i * 0.01;
    for (int i = 0; i < (4 * NR + 1) * W + 16; i++)
        K[i] = 1, L0[i] = 0.9;
    int n = 200000;
    double best[3] = {1e9, 1e9, 1e9};
    for (int rep = 0; rep < 5; rep++) {
        double t0 = now();
        for (int i = 0; i < n; i++)
            rows(0.1);
        double a = (now() - t0) / n;
        t0 = now();
        for (int i = 0; i < n; i++)
            tans((NR - 1) * per);
        double b = (now() - t0) / n;
        t0 = now();
        for (int i = 0; i < n; i++)
            fused(0.1, per);
        double c = (now() - t0) / n;
        best[0] = fmin(best[0], a), best[1] = fmin(best[1], b), best[2] = fmin(best[2], c);
    }
    double cyc = 3.375e9 / ((NR - 1) * 4);
    printf("per=%d, cycles per 8 columns: rows %.1f  tans %.1f  sum %.1f  fused %.1f\n", per, best[0] * cyc,
           best[1] * cyc, (best[0] + best[1]) * cyc, best[2] * cyc);
}
