/* Which kernels run (issue 16): one portable build holds the force and
 * curvature kernels for AVX-512 (x86-64-v4), AVX2/FMA (x86-64-v3) and
 * baseline x86-64, and the widest the processor runs is chosen at the
 * first use, or the one AS_KERNELS names (avx512, avx2, baseline).
 *
 * The levels give the same bits: the build contracts no FMA (the
 * Makefile says -ffp-contract=off, which clang needs and GCC's -std=c11
 * implies; tests/test_kernels.sh checks that the program has no FMA
 * instruction), the kernels use only +, -, *, / and sqrt,
 * which IEEE rounds alike at any width, and no reduction is reordered by
 * the vectoriser (no -ffast-math). tests/test_core.c checks it. */
#include "activeshell.h"
#include "internal.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct as_pass;
void as_grid_pass_v1(as_shell *, struct as_pass *, const double *, double *, double *, int, int);
void as_curvature_block_v1(as_shell *, const as_grid *, const double *, int, double *, int, int);
void as_resident_sweep_v1(struct as_resident *, int, int, double, double, double, double *);
#ifdef AS_DISPATCH
void as_grid_pass_v3(as_shell *, struct as_pass *, const double *, double *, double *, int, int);
void as_curvature_block_v3(as_shell *, const as_grid *, const double *, int, double *, int, int);
void as_resident_sweep_v3(struct as_resident *, int, int, double, double, double, double *);
void as_grid_pass_v4(as_shell *, struct as_pass *, const double *, double *, double *, int, int);
void as_curvature_block_v4(as_shell *, const as_grid *, const double *, int, double *, int, int);
void as_resident_sweep_v4(struct as_resident *, int, int, double, double, double, double *);
#endif

/* widest first */
static const as_kernel_level levels[] = {
#ifdef AS_DISPATCH
    {"avx512", as_grid_pass_v4, as_curvature_block_v4, as_resident_sweep_v4},
    {"avx2", as_grid_pass_v3, as_curvature_block_v3, as_resident_sweep_v3},
#endif
    {"baseline", as_grid_pass_v1, as_curvature_block_v1, as_resident_sweep_v1},
};
#define NLEVELS ((int)(sizeof levels / sizeof levels[0]))

/* GCC 12 names the levels; clang 14 knows only single features, so
 * there a level is its vector features (every processor with them has
 * the level's others: movbe, lzcnt, f16c, xsave) */
#if defined(__clang__)
#define HAS_V3() (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") && \
                  __builtin_cpu_supports("bmi2"))
#define HAS_V4() (HAS_V3() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && \
                  __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl"))
#else
#define HAS_V3() __builtin_cpu_supports("x86-64-v3")
#define HAS_V4() __builtin_cpu_supports("x86-64-v4")
#endif

static int supported(const as_kernel_level *k)
{
#ifdef AS_DISPATCH
    __builtin_cpu_init();
    if (k->pass == as_grid_pass_v4) return HAS_V4();
    if (k->pass == as_grid_pass_v3) return HAS_V3();
#endif
    (void)k;
    return 1;
}

static const as_kernel_level *chosen;
static char env_err[160];
static pthread_once_t once = PTHREAD_ONCE_INIT;

static const as_kernel_level *by_name(const char *name)
{
    for (int i = 0; i < NLEVELS; i++)
        if (!strcmp(levels[i].name, name)) return &levels[i];
    return NULL;
}

/* From AS_KERNELS, else the widest supported; a bad AS_KERNELS leaves the
 * widest in use and a message for as_kernels_check. */
static void choose(void)
{
    int i = 0;
    while (i < NLEVELS - 1 && !supported(&levels[i])) i++;
    chosen = &levels[i];
    const char *e = getenv("AS_KERNELS");
    if (!e || !*e) return;
    const as_kernel_level *k = by_name(e);
    if (!k) {
        char names[64] = "";
        for (int j = 0; j < NLEVELS; j++)
            snprintf(names + strlen(names), sizeof names - strlen(names), "%s%s", j ? ", " : "", levels[j].name);
        snprintf(env_err, sizeof env_err, "AS_KERNELS=%.40s: unknown kernel level (this build has %s)", e, names);
    } else if (!supported(k)) {
        snprintf(env_err, sizeof env_err, "AS_KERNELS=%s: this processor does not run those kernels", e);
    } else {
        chosen = k;
    }
}

const as_kernel_level *as_kernels(void)
{
    pthread_once(&once, choose);
    return chosen;
}

int as_kernels_check(char *err, size_t errlen)
{
    pthread_once(&once, choose);
    if (!env_err[0]) return 0;
    snprintf(err, errlen, "%s", env_err);
    return -1;
}

int as_kernels_force(const char *name)
{
    pthread_once(&once, choose);
    const as_kernel_level *k = by_name(name);
    if (!k || !supported(k)) return -1;
    chosen = k;
    return 0;
}
