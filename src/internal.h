/* Declarations shared by the core's source files; not part of the API. */
#ifndef AS_INTERNAL_H
#define AS_INTERNAL_H

#include "activeshell.h"
#include <signal.h>

/* Set by a signal handler; the run loop stops at the next step boundary. */
extern volatile sig_atomic_t as_interrupted;

/* Total force (springs + pressure) at positions x into f; counts one force
 * evaluation. */
void as_eval_forces(as_shell *s, const double *x, double *f);

double as_now(void); /* monotonic wall clock, seconds */

/* s->f holds F(s->x) for the current positions, spring constants and
 * pressure; as_forces_stamp records that it now does. */
static inline int as_forces_current(const as_shell *s)
{
    return s->f_valid && s->f_geom == s->geom_version && s->f_kver == s->k_version && s->f_p == s->pressure;
}
static inline void as_forces_stamp(as_shell *s)
{
    s->f_valid = 1;
    s->f_geom = s->geom_version;
    s->f_kver = s->k_version;
    s->f_p = s->pressure;
}

/* The grid layout of the fast kernels (grid.c). Rows are rings (0 next to
 * the south pole), W = nphi + 1 columns with a ghost column. */
typedef struct as_grid {
    int nr, nphi, W;
    double *X, *Y, *Z;      /* positions, nr rows of W */
    double *FX, *FY, *FZ;   /* forces, nr rows of W */
    double *rx, *ry, *rz, *rL; /* ring unit tangents and lengths, spring k of row j at j W + k */
    double *ux, *uy, *uz, *uL; /* longitudinal unit tangents and lengths, ntheta layers of nphi */
    double *rI, *uI;        /* 1 / length of those springs, for chi without a division */
    double *tmp[8];         /* per-row temporaries of 3 W */
} as_grid;
size_t as_grid_doubles(int nrings, int nphi, int ntheta);
void as_grid_map(as_shell *s, as_grid *g);
/* Positions x (AoS) of ring j into its grid row, with the ghost column;
 * inline, so that each kernel level (below) has its own copy. */
static inline void as_grid_pack_row(const as_grid *g, const double *x, int j)
{
    int nphi = g->nphi, W = g->W;
    const double *src = x + 3 * (1 + (size_t)j * nphi);
    double *X = g->X + (size_t)j * W, *Y = g->Y + (size_t)j * W, *Z = g->Z + (size_t)j * W;
    for (int k = 0; k < nphi; k++) {
        X[k] = src[3 * k];
        Y[k] = src[3 * k + 1];
        Z[k] = src[3 * k + 2];
    }
    X[nphi] = X[0], Y[nphi] = Y[0], Z[nphi] = Z[0];
}
/* Grid forces of ring j (ghost column unused) into f. */
static inline void as_grid_unpack_row(const as_grid *g, int j, double *f)
{
    int nphi = g->nphi, W = g->W;
    double *dst = f + 3 * (1 + (size_t)j * nphi);
    const double *FX = g->FX + (size_t)j * W, *FY = g->FY + (size_t)j * W, *FZ = g->FZ + (size_t)j * W;
    for (int k = 0; k < nphi; k++) {
        dst[3 * k] = FX[k];
        dst[3 * k + 1] = FY[k];
        dst[3 * k + 2] = FZ[k];
    }
}

/* Kernel levels (kernels.c): with AS_DISPATCH the kernels of forces.c and
 * curvature.c are built three times, for baseline x86-64 (level 1),
 * x86-64-v3 (AVX2/FMA) and x86-64-v4 (AVX-512), each copy named with
 * AS_K(name) = name_v1, _v3, _v4; one is chosen at run time. The other
 * code of those files is built once, in level 1. Without AS_DISPATCH
 * there is one level, built for whatever -march says. */
#ifndef AS_LEVEL
#define AS_LEVEL 1
#endif
#define AS_K(n) AS_K_(n, AS_LEVEL)
#define AS_K_(n, l) AS_K__(n, l)
#define AS_K__(n, l) n##_v##l
/* The integrators' loops are cloned per level by the compiler (selected by
 * cpuid alone, not AS_KERNELS): bitwise the same at every level, as above. */
#if defined(AS_DISPATCH) && defined(__GNUC__) && !defined(__clang__)
#define AS_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define AS_CLONES
#endif
struct as_pass;
typedef void (*as_pass_fn)(as_shell *s, struct as_pass *P, const double *x, double *f, double *chi, int r0, int r1);
typedef void (*as_curv_fn)(as_shell *s, const as_grid *g, const double *x, int exact, double *chi, int r0, int r1);
typedef struct as_kernel_level {
    const char *name; /* "avx512", "avx2", "baseline" */
    as_pass_fn pass;  /* forces.c: one pass over a block of rings */
    as_curv_fn curv;  /* curvature.c: curvature alone of a block */
} as_kernel_level;
/* The level in use: AS_KERNELS from the environment if set, else the
 * widest this processor runs. as_kernels_check fails with a message for a
 * bad or unsupported AS_KERNELS (as_globe calls it). */
const as_kernel_level *as_kernels(void);
int as_kernels_check(char *err, size_t errlen);
/* Forces one level by name (tests, benchmarks); -1 if unknown or not
 * supported by this processor or build. */
int as_kernels_force(const char *name);
/* Forces and curvature at s->x in one pass (forces.c): s->f is left valid
 * for the next step, which evaluates forces at the same positions. */
void as_forces_and_curvature(as_shell *s, double *chi);
void as_grid_unpack_forces(const as_shell *s, const as_grid *g, const double *fs, const double *fn, double *f);

/* Threads (threads.c): ring t of nt blocks is [r0, r1); each thread has
 * its own row temporaries, in s->par_work. */
static inline void as_thread_block(int nr, int t, int nt, int *r0, int *r1)
{
    *r0 = (int)((long)nr * t / nt);
    *r1 = (int)((long)nr * (t + 1) / nt);
}
as_grid as_thread_grid(const as_shell *s, const as_grid *g, int thread);
/* Curvature of the springs of rings [r0, r1) and of their meridian layers
 * (curvature.c), from the packed grid; keeps the unit tangents and lengths
 * of those springs in the grid for the fused force pass, which calls it
 * inside its parallel region. */
void AS_K(as_grid_curvature_rows)(as_shell *s, const as_grid *g, const double *x, int exact, double *chi, int r0,
                                  int r1);

/* Straightforward scalar versions (reference.c): the physics stated
 * plainly, the fast kernels' test oracle and the benchmark's baseline. */
void as_spring_forces_ref(const as_shell *s, const double *x, double *f);
void as_pressure_forces_ref(const as_shell *s, const double *x, double p, double *f);
void as_curvature_ref(const as_shell *s, const double *x, int exact, double *chi);

#endif
