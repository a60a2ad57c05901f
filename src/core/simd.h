/* Vectors of the kernel level's native width (GCC vector extensions), for
 * the kernels whose stencils read a neighbouring column: the neighbour's
 * value comes from a shuffle of two vectors already in registers, so that
 * a row's stencil is made in one loop, without rows stored only to be
 * read back shifted (forces.c, ring_row). Only IEEE +, -, * are
 * applied to them, lane by lane, so every width gives the same bits
 * (kernels.c). Included by the kernel sources only, once per level. */
#ifndef AS_SIMD_H
#define AS_SIMD_H

#ifndef AS_LEVEL
#define AS_LEVEL 1
#endif
#if AS_LEVEL == 4
#define AS_VW 8 /* zmm */
#elif AS_LEVEL == 3
#define AS_VW 4 /* ymm */
#else
#define AS_VW 2 /* xmm: SSE2, the x86-64 baseline */
#endif

typedef double as_vd __attribute__((vector_size(AS_VW * sizeof(double))));
typedef long long as_vi __attribute__((vector_size(AS_VW * sizeof(double))));

/* the lanes of (before, here) that make columns k-1.., and of (here,
 * after) columns k+1.. */
#if AS_VW == 8
#define AS_PREV_LANES 7, 8, 9, 10, 11, 12, 13, 14
#define AS_NEXT_LANES 1, 2, 3, 4, 5, 6, 7, 8
#elif AS_VW == 4
#define AS_PREV_LANES 3, 4, 5, 6
#define AS_NEXT_LANES 1, 2, 3, 4
#else
#define AS_PREV_LANES 1, 2
#define AS_NEXT_LANES 1, 2
#endif
/* GCC's two-vector shuffle takes a vector of lanes, clang's the lanes */
#if defined(__clang__)
#define AS_SHUFFLE(a, b, lanes) __builtin_shufflevector(a, b, lanes)
#else
#define AS_SHUFFLE(a, b, lanes) __builtin_shuffle(a, b, (as_vi){lanes})
#endif

#define AS_VINLINE static inline __attribute__((always_inline))

/* Loads and stores at any 8-byte boundary, typed as doubles (so that the
 * compiler knows they modify no pointer, as a memcpy might) */
typedef double as_vdu __attribute__((vector_size(AS_VW * sizeof(double)), aligned(sizeof(double))));
AS_VINLINE as_vd as_vload(const double *p) { return *(const as_vdu *)p; }
AS_VINLINE void as_vstore(double *p, as_vd v) { *(as_vdu *)p = v; }
/* Columns k-1 .. k+VW-2 from the vectors of columns k-VW.. and k.. */
AS_VINLINE as_vd as_vprev(as_vd before, as_vd here) { return AS_SHUFFLE(before, here, AS_PREV_LANES); }
/* Columns k+1 .. k+VW from the vectors of columns k.. and k+VW.. */
AS_VINLINE as_vd as_vnext(as_vd here, as_vd after) { return AS_SHUFFLE(here, after, AS_NEXT_LANES); }

#endif
