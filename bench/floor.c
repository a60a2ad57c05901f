/* This machine's floor, measured rather than assumed (issue 16): the FMA
 * rate, the square-root and division throughput, and the bandwidth of the
 * step's compulsory traffic, each by a small microbenchmark at the widest
 * vector level the processor has. bench_step.c turns them into a floor
 * per network size. */
#include "floor.h"
#include "activeshell.h"
#include "internal.h"

#include <immintrin.h>
#include <math.h>
#include <stdlib.h>

#define R restrict

/* Best of nine of a timed function, seconds. */
static double best(double (*fn)(long, double *), long n, double *sink)
{
    double b = INFINITY;
    for (int r = 0; r < 9; r++) {
        double t0 = as_now();
        *sink += fn(n, sink);
        b = fmin(b, as_now() - t0);
    }
    return b;
}

/* 16 independent FMA chains (latency 4-5 cycles, 2 ports: 10 in flight
 * suffice), multiplier near 1 so the values stay normal. */
#define CHAINS(T, set1, fma, add, red)                                                                     \
    T a[16];                                                                                               \
    for (int i = 0; i < 16; i++) a[i] = set1(1.0 + i * 1e-3);                                              \
    T m = set1(1.0 + 1e-12), c = set1(1e-15);                                                              \
    for (long k = 0; k < n; k++)                                                                           \
        for (int i = 0; i < 16; i++) a[i] = fma(a[i], m, c);                                               \
    for (int i = 1; i < 16; i++) a[0] = add(a[0], a[i]);                                                   \
    return red(a[0]);

__attribute__((target("avx512f"))) static double red8(__m512d v) { return _mm512_reduce_add_pd(v); }
__attribute__((target("avx512f"))) static double fma512(long n, double *sink)
{
    (void)sink;
    CHAINS(__m512d, _mm512_set1_pd, _mm512_fmadd_pd, _mm512_add_pd, red8)
}
__attribute__((target("avx2,fma"))) static double red4(__m256d v)
{
    double t[4];
    _mm256_storeu_pd(t, v);
    return t[0] + t[1] + t[2] + t[3];
}
__attribute__((target("avx2,fma"))) static double fma256(long n, double *sink)
{
    (void)sink;
    CHAINS(__m256d, _mm256_set1_pd, _mm256_fmadd_pd, _mm256_add_pd, red4)
}
/* baseline x86-64: SSE2, a multiply and an add (no FMA unit to use) */
static double red2(__m128d v)
{
    double t[2];
    _mm_storeu_pd(t, v);
    return t[0] + t[1];
}
static inline __m128d muladd2(__m128d a, __m128d m, __m128d c) { return _mm_add_pd(_mm_mul_pd(a, m), c); }
static double fma128(long n, double *sink)
{
    (void)sink;
    CHAINS(__m128d, _mm_set1_pd, muladd2, _mm_add_pd, red2)
}

/* The same chains of adds alone and of multiplies alone, and eight of
 * each side by side (MIXED): the kernels contract no FMA (so that every
 * level gives the same bits), and where adds and multiplies issue to
 * pipes of their own, a kernel whose adds outnumber its multiplies is
 * bound by the add rate. */
#define MIXED(T, set1, mul, add, red)                                                                      \
    T a[16];                                                                                               \
    for (int i = 0; i < 16; i++) a[i] = set1(1.0 + i * 1e-3);                                              \
    T m = set1(1.0 + 1e-12), c = set1(1e-15);                                                              \
    for (long k = 0; k < n; k++)                                                                           \
        for (int i = 0; i < 8; i++) a[i] = add(a[i], c), a[i + 8] = mul(a[i + 8], m);                      \
    for (int i = 1; i < 16; i++) a[0] = add(a[0], a[i]);                                                   \
    return red(a[0]);
/* add##W, mul##W, mix##W for one vector type (target: its attribute) */
#define ADD_MUL(W, T, target, set1, addop, mulop, red)                                                     \
    target static inline T add3_##W(T a, T m, T c) { return (void)m, addop(a, c); }                        \
    target static inline T mul3_##W(T a, T m, T c) { return (void)c, mulop(a, m); }                        \
    target static double add##W(long n, double *sink) { (void)sink; CHAINS(T, set1, add3_##W, addop, red) } \
    target static double mul##W(long n, double *sink) { (void)sink; CHAINS(T, set1, mul3_##W, addop, red) } \
    target static double mix##W(long n, double *sink) { (void)sink; MIXED(T, set1, mulop, addop, red) }
ADD_MUL(512, __m512d, __attribute__((target("avx512f"))), _mm512_set1_pd, _mm512_add_pd, _mm512_mul_pd, red8)
ADD_MUL(256, __m256d, __attribute__((target("avx2,fma"))), _mm256_set1_pd, _mm256_add_pd, _mm256_mul_pd, red4)
ADD_MUL(128, __m128d, , _mm_set1_pd, _mm_add_pd, _mm_mul_pd, red2)

/* Square roots or divisions with independent inputs: 8 registers of
 * inputs, each stepped by an add so nothing is loop-invariant. */
#define DIVSQRT(T, set1, add, op, red)                                                                     \
    T x[8], acc[8];                                                                                        \
    for (int i = 0; i < 8; i++) x[i] = set1(1.5 + i), acc[i] = set1(0);                                    \
    T e = set1(1e-9), one = set1(1.0);                                                                     \
    for (long k = 0; k < n; k++)                                                                           \
        for (int i = 0; i < 8; i++) acc[i] = add(acc[i], op), x[i] = add(x[i], e);                         \
    for (int i = 1; i < 8; i++) acc[0] = add(acc[0], acc[i]);                                              \
    (void)one;                                                                                             \
    return red(acc[0]);

__attribute__((target("avx512f"))) static double sqrt512(long n, double *s)
{
    (void)s;
    DIVSQRT(__m512d, _mm512_set1_pd, _mm512_add_pd, _mm512_sqrt_pd(x[i]), red8)
}
__attribute__((target("avx512f"))) static double div512(long n, double *s)
{
    (void)s;
    DIVSQRT(__m512d, _mm512_set1_pd, _mm512_add_pd, _mm512_div_pd(one, x[i]), red8)
}
__attribute__((target("avx2,fma"))) static double sqrt256(long n, double *s)
{
    (void)s;
    DIVSQRT(__m256d, _mm256_set1_pd, _mm256_add_pd, _mm256_sqrt_pd(x[i]), red4)
}
__attribute__((target("avx2,fma"))) static double div256(long n, double *s)
{
    (void)s;
    DIVSQRT(__m256d, _mm256_set1_pd, _mm256_add_pd, _mm256_div_pd(one, x[i]), red4)
}
static double sqrt128(long n, double *s)
{
    (void)s;
    DIVSQRT(__m128d, _mm_set1_pd, _mm_add_pd, _mm_sqrt_pd(x[i]), red2)
}
static double div128(long n, double *s)
{
    (void)s;
    DIVSQRT(__m128d, _mm_set1_pd, _mm_add_pd, _mm_div_pd(one, x[i]), red2)
}

/* Peak rates are maxima: each call measures again and keeps the best
 * seen, so that a moment of load on a shared machine does not lower them. */
void as_floor_measure(as_floor_rates *r)
{
    double sink = 0;
    long n = 1000000, m = 100000;
    __builtin_cpu_init();
    int w = __builtin_cpu_supports("avx512f") ? 8 : __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 4 : 2;
    double (*fm)(long, double *) = w == 8 ? fma512 : w == 4 ? fma256 : fma128;
    double (*sq)(long, double *) = w == 8 ? sqrt512 : w == 4 ? sqrt256 : sqrt128;
    double (*dv)(long, double *) = w == 8 ? div512 : w == 4 ? div256 : div128;
    r->width = w;
    r->gflops = fmax(r->gflops, 16.0 * w * 2 * n / best(fm, n, &sink) / 1e9);
    r->gsqrt = fmax(r->gsqrt, 8.0 * w * m / best(sq, m, &sink) / 1e9);
    r->gdiv = fmax(r->gdiv, 8.0 * w * m / best(dv, m, &sink) / 1e9);
    double (*ad)(long, double *) = w == 8 ? add512 : w == 4 ? add256 : add128;
    double (*mu)(long, double *) = w == 8 ? mul512 : w == 4 ? mul256 : mul128;
    r->gadd = fmax(r->gadd, 16.0 * w * n / best(ad, n, &sink) / 1e9);
    r->gmul = fmax(r->gmul, 16.0 * w * n / best(mu, n, &sink) / 1e9);
    double (*mx)(long, double *) = w == 8 ? mix512 : w == 4 ? mix256 : mix128;
    r->gmix = fmax(r->gmix, 16.0 * w * n / best(mx, n, &sink) / 1e9);
    r->sink += sink;
}

/* The step's compulsory traffic as one sweep: read x, v (3 nv each) and
 * K, l0 (ns each), write x and v, in the way the integrator touches them.
 * Cloned for the vector levels so that the sweep is as wide as the
 * machine allows. */
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) static double
sweep(double *R x, double *R v, const double *R K, const double *R l0, long n3, long ns)
{
    double a = 0.999, b = 1e-3, sum = 0;
    for (long i = 0; i < n3; i++) {
        v[i] = a * v[i] + b * x[i];
        x[i] = x[i] + b * v[i];
    }
    for (long i = 0; i < ns; i++) sum += K[i] * l0[i];
    return sum;
}

double as_floor_stream_seconds(int nv, int ns, double *bytes)
{
    long n3 = 3L * nv;
    double *x = calloc(n3, sizeof *x), *v = calloc(n3, sizeof *v);
    double *K = calloc(ns, sizeof *K), *l0 = calloc(ns, sizeof *l0);
    if (!x || !v || !K || !l0) abort();
    for (long i = 0; i < n3; i++) x[i] = 1 + 1e-3 * i, v[i] = 1e-3;
    for (long i = 0; i < ns; i++) K[i] = 1, l0[i] = 1;
    /* repeat until at least ~20 ms per timing */
    long reps = (long)fmax(1, 4e6 / (double)(n3 + ns));
    double b = INFINITY, sink = 0;
    for (int r = 0; r < 9; r++) {
        double t0 = as_now();
        for (long k = 0; k < reps; k++) sink += sweep(x, v, K, l0, n3, ns);
        b = fmin(b, (as_now() - t0) / reps);
    }
    *bytes = 8.0 * (4 * n3 + 2 * ns);
    free(x), free(v), free(K), free(l0);
    return sink == 12345.678 ? b * 1.000001 : b; /* keeps the sums alive */
}
