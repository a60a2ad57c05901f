/* Fast forces: cubic springs and the paper's hydrostatic forces on the
 * grid layout (grid.c), each kernel one loop over whole padded rows. They
 * compute what reference.c states plainly, in another order of summation
 * (and the quadrilaterals' shares by an identity, quad_v.h).
 *
 * A pass works on a block of rings [r0, r1): all of them when serial, one
 * block per thread with s->threads > 1, and within it on chunks of g->ch
 * rings whose per-thread rows stay in cache. A block adds terms to its own
 * rings only; a meridian layer or quadrilateral row on the block's edge is
 * computed by both blocks it touches (the same operations, so the same
 * bits), each keeping its own half and throwing the other away. Every
 * vertex receives its terms in one fixed order (ring_row) whatever the
 * blocks and chunks, so the forces are bitwise the same for any number of
 * threads. */
#include "activeshell.h"
#include "internal.h"
#include "quad_v.h"
#include "simd.h"
#include "update.h"

#include <math.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* ring_row reads one vector past a row: the arrays' slack must hold it */
_Static_assert(AS_VW <= AS_GRID_SLACK, "a vector is wider than the grid's slack");

#define R restrict

/* One force evaluation: the grid, and the poles kept apart. */
typedef struct as_pass {
    as_grid g;
    double ps[3], pn[3]; /* pole positions */
    double fs[3], fn[3]; /* pole forces */
    double p;            /* pressure */
    int parts;           /* PARTS_* */
    as_update_fn up;     /* set: the forces go to up as they are complete, not to f */
    void *up_ud;
    /* set: the grid-resident step (resident.c): each chunk's update made
     * on the rows, the new positions into Xo (the current set itself when
     * serial, the other set with threads), x^2 + v^2 into acc's 16 lanes */
    as_resident *res;
    int store;           /* with res: the forces into res->F (the fused pass), no update */
    double *Xo[3];
    double e1, e2, h;
    double *acc;
} pass;
enum { PARTS_SPRINGS = 1, PARTS_PRESSURE = 2 };

/* Forces on the first ends a of the springs a[k] -> b[k]: K (L - l0)^3
 * times the unit tangent d / L, in the operations of the fused pass's
 * tangents (curvature.c), so that a force is the same bits whichever pass
 * made it: a run that reads the curvature steps as one that does not. */
static void spring_vectors(int n, const double *R ax, const double *R ay, const double *R az, const double *R bx,
                           const double *R by, const double *R bz, const double *R K, const double *R l0,
                           double *R sx, double *R sy, double *R sz)
{
    EACH_K (int k = 0; k < n; k++) {
        double dx = bx[k] - ax[k], dy = by[k] - ay[k], dz = bz[k] - az[k];
        double L = sqrt(dx * dx + dy * dy + dz * dz), inv = 1 / L, e = L - l0[k], c = K[k] * e * e * e;
        sx[k] = c * (dx * inv), sy[k] = c * (dy * inv), sz[k] = c * (dz * inv);
    }
}

/* Layers [a, b] of chunk c0 into its layer force rows (row m: layer
 * c0 - 1 + m): the force of each spring on its lower end (a ring or the
 * south pole). */
static void layers(const pass *P, int c0, int a, int b)
{
    const as_grid *g = &P->g;
    int W = g->W, nr = g->nr;
    if (a > b) return;
    size_t o = (size_t)a * W, d = (size_t)(a - c0 + 1) * W;
    double *lx = g->lx + d, *ly = g->ly + d, *lz = g->lz + d;
    if (a == 0) {
        const double *const *p = as_grid_pole_row(g, P->ps);
        spring_vectors(W, p[0], p[1], p[2], g->X, g->Y, g->Z, g->uK, g->ul0, lx, ly, lz);
        a++, o += W, lx += W, ly += W, lz += W;
    }
    int i1 = b < nr - 1 ? b : nr - 1; /* the inner layers, ring to ring */
    if (i1 >= a) {
        size_t lo = o - W, n = (size_t)(i1 - a + 1) * W;
        spring_vectors((int)n, g->X + lo, g->Y + lo, g->Z + lo, g->X + o, g->Y + o, g->Z + o, g->uK + o, g->ul0 + o,
                       lx, ly, lz);
        o += n, lx += n, ly += n, lz += n;
    }
    if (b == nr) {
        const double *const *p = as_grid_pole_row(g, P->pn);
        size_t lo = o - W;
        spring_vectors(W, g->X + lo, g->Y + lo, g->Z + lo, p[0], p[1], p[2], g->uK + o, g->ul0 + o, lx, ly, lz);
    }
}

/* Sum over the real columns of layer row m, times sign, in column order. */
static void pole_sum(const as_grid *g, int m, double sign, double out[3])
{
    const double *x = g->lx + (size_t)m * g->W, *y = g->ly + (size_t)m * g->W, *z = g->lz + (size_t)m * g->W;
    double ax = 0, ay = 0, az = 0;
    for (int k = 1; k <= g->nphi; k++) ax += sign * x[k], ay += sign * y[k], az += sign * z[k];
    out[0] = ax, out[1] = ay, out[2] = az;
}

/* The springs' part of a vertex's force (vertex k is the first end of
 * ring spring k and the second of spring k-1; it is its lower layer's
 * upper end, and its upper layer's lower end), from s[k] and s[k-1]. */
AS_VINLINE as_vd spring_part(as_vd sk, as_vd sk1, as_vd lk, as_vd lkW) { return ((0.0 + (sk - sk1)) - lk) + lkW; }

/* One ring's row, VW columns at a time, with the neighbouring columns
 * shuffled from registers (simd.h). With emit, its forces into F: the
 * springs' part (s: its ring springs, l: its lower layer, l + W its
 * upper), plus with below the shares of the quadrilateral row below it
 * (d[]: a vertex's d plus the c of the quad before), plus with above those
 * of the row above (its a plus the b of the quad before), in one fixed
 * order (a missing part is never added: a sum that starts at +0 is never
 * -0, so adding +0 would change nothing). With above, the row above is
 * computed here from X0 (this ring) and X1 (the next), and its d + c
 * replaces the row below's in d[] for the next ring. The flags are
 * constants at each call. Column 0 (a ghost) reads zeros for the column
 * before it. */
AS_VINLINE void ring_row(int W, double hp, int emit, int below, int above, const double *const X0[3],
                         const double *const X1[3], const double *const s[3], const double *const l[3],
                         double *const d[3], double *const F[3])
{
    const as_vd z = {0};
    as_vd sp[3] = {z, z, z}, bp[3] = {z, z, z}, cp[3] = {z, z, z}; /* the column before: s, b, c */
    for (int k = 0; k < W; k += AS_VW) {
        as_vd A[3], B[3], C[3], D[3];
        if (above) { /* (the columns k.. loaded again, not kept: fewer registers held across the loop) */
            as_vd x0[3], x1[3], x0n[3], x1n[3];
            for (int i = 0; i < 3; i++) {
                x0[i] = as_vload(X0[i] + k), x1[i] = as_vload(X1[i] + k);
                x0n[i] = as_vnext(x0[i], as_vload(X0[i] + k + AS_VW)), x1n[i] = as_vnext(x1[i], as_vload(X1[i] + k + AS_VW));
            }
            quad_v(x0, x0n, x1, x1n, hp, A, B, C, D);
        }
        for (int i = 0; i < 3; i++) {
            if (emit) {
                as_vd sk = as_vload(s[i] + k);
                as_vd f = spring_part(sk, as_vprev(sp[i], sk), as_vload(l[i] + k), as_vload(l[i] + k + W));
                sp[i] = sk;
                if (below) f = f + as_vload(d[i] + k);
                if (above) f = f + (A[i] + as_vprev(bp[i], B[i]));
                as_vstore(F[i] + k, f);
            }
            if (above) {
                as_vstore(d[i] + k, D[i] + as_vprev(cp[i], C[i]));
                bp[i] = B[i], cp[i] = C[i];
            }
        }
    }
}

static void clear_rows(double *const v[3], size_t m, size_t n, int W)
{
    for (int c = 0; c < 3; c++) memset(v[c] + m * W, 0, n * W * sizeof(double));
}

/* Row m1 of three arrays copied to row 0: what a chunk hands the next. */
static void carry_row(double *const v[3], size_t m1, int W)
{
    for (int c = 0; c < 3; c++) memcpy(v[c], v[c] + m1 * W, W * sizeof(double));
}

/* The forces of chunk [c0, c1) of block [r0, ...), ring by ring: its
 * springs' part (s, l: the chunk's rows), and with pressure the shares of
 * the quadrilaterals below and above it, into F. The shares from the row
 * below the chunk are in g->qd: left by the chunk before, or
 * computed here at the block's first ring (that row's other shares
 * belong to the block below); ring 0 has none, ring nr - 1 none above. */
static void chunk_forces(const pass *P, int r0, int c0, int c1, int pressure, double hp, double *const s[3],
                         double *const l[3], double *const F[3])
{
    const as_grid *g = &P->g;
    int W = g->W, nr = g->nr;
    const double *X[3] = {g->X, g->Y, g->Z};
    if (pressure && c0 > 0 && c0 == r0) {
        size_t o = (size_t)(c0 - 1) * W;
        const double *X0[3] = {X[0] + o, X[1] + o, X[2] + o}, *X1[3] = {X0[0] + W, X0[1] + W, X0[2] + W};
        ring_row(W, hp, 0, 0, 1, X0, X1, NULL, NULL, g->qd, NULL);
    }
    for (int j = c0; j < c1; j++) {
        size_t o = (size_t)j * W, m = (size_t)(j - c0) * W;
        const double *X0[3] = {X[0] + o, X[1] + o, X[2] + o}, *X1[3] = {X0[0] + W, X0[1] + W, X0[2] + W};
        const double *sj[3] = {s[0] + m, s[1] + m, s[2] + m}, *lj[3] = {l[0] + m, l[1] + m, l[2] + m};
        double *Fj[3] = {F[0] + m, F[1] + m, F[2] + m};
        if (!pressure) ring_row(W, hp, 1, 0, 0, X0, X1, sj, lj, NULL, Fj);
        else if (j < nr - 1 && j > 0) ring_row(W, hp, 1, 1, 1, X0, X1, sj, lj, g->qd, Fj);
        else if (j < nr - 1) ring_row(W, hp, 1, 0, 1, X0, X1, sj, lj, g->qd, Fj);
        else if (j > 0) ring_row(W, hp, 1, 1, 0, X0, X1, sj, lj, g->qd, Fj);
        else ring_row(W, hp, 1, 0, 0, X0, X1, sj, lj, g->qd, Fj);
    }
}

/* The ring and layer springs of chunk [c0, c1): sx on the first ends of
 * ring springs, the layers c0..c1 on their lower ends in lx (layer c0
 * carried from the chunk before, unless c0 is the block's first ring);
 * fused, the curvature has made them. Then the poles' shares. */
static void chunk_springs(pass *P, int fused, int r0, int c0, int c1)
{
    const as_grid *g = &P->g;
    int W = g->W, nr = g->nr, n = (c1 - c0) * W;
    size_t o = (size_t)c0 * W;
    double pole[3];
    if (!fused) {
        layers(P, c0, c0 == r0 ? c0 : c0 + 1, c1);
        spring_vectors(n, g->X + o, g->Y + o, g->Z + o, g->X + o + 1, g->Y + o + 1, g->Z + o + 1, g->rK + o,
                       g->rl0 + o, g->sx, g->sy, g->sz);
    }
    if (c0 == 0) {
        pole_sum(g, 1, 1, pole);
        for (int c = 0; c < 3; c++) P->fs[c] += pole[c];
    }
    if (c1 == nr) {
        /* on the north pole, minus the force on the ring's end (summed
         * as the scalar pass of each kind did) */
        pole_sum(g, c1 - c0 + 1, fused ? 1 : -1, pole);
        for (int c = 0; c < 3; c++)
            if (fused) P->fn[c] -= pole[c];
            else P->fn[c] += pole[c];
    }
}

/* Polar triangles (pole, (row,k), (row,k+1)), oriented by sign, of ring
 * row in force row m of its chunk; the full area vector goes to all three
 * vertices: F[k] gets (F[k] + n[k]) + n[k-1], the triangle before from a
 * shuffle of registers (simd.h), not a row stored and read back shifted
 * (2026-12-18: the reload across two stores took 4% of a run's step at
 * 394 vertices). Column 0 (a ghost, its force unused) gets +0 for the
 * triangle before it. */
static void polar_tris(const pass *P, int row, int m, const double *pole, double *fpole, double hp)
{
    const as_grid *g = &P->g;
    int W = g->W;
    size_t o = (size_t)row * g->W, of = (size_t)m * g->W;
    const double *X[3] = {g->X + o, g->Y + o, g->Z + o};
    double *F[3] = {g->FX + of, g->FY + of, g->FZ + of}, *n[3] = {g->row[0], g->row[1], g->row[2]};
    const as_vd z = {0};
    as_vd pv[3], before[3] = {z, z, z};
    for (int c = 0; c < 3; c++) pv[c] = z + pole[c];
    for (int k = 0; k < W; k += AS_VW) {
        as_vd a[3], b[3], c[3];
        for (int i = 0; i < 3; i++) a[i] = as_vload(X[i] + k) - pv[i], b[i] = as_vload(X[i] + k + 1) - pv[i];
        c[0] = hp * (a[1] * b[2] - a[2] * b[1]), c[1] = hp * (a[2] * b[0] - a[0] * b[2]),
        c[2] = hp * (a[0] * b[1] - a[1] * b[0]);
        for (int i = 0; i < 3; i++) {
            as_vstore(n[i] + k, c[i]);
            as_vstore(F[i] + k, (as_vload(F[i] + k) + c[i]) + as_vprev(before[i], c[i]));
            before[i] = c[i];
        }
    }
    /* the real columns, in order */
    double sx = 0, sy = 0, sz = 0;
    for (int k = 1; k <= g->nphi; k++) sx += n[0][k], sy += n[1][k], sz += n[2][k];
    fpole[0] += sx, fpole[1] += sy, fpole[2] += sz;
}

/* The resident step of chunk [c0, c1)'s rings from its force rows
 * (as_resident_update: step_exp's operations, so the same bits), and of a
 * pole whose force the chunk completes. Serially the positions are updated
 * in place: the chunks after this one read rings c1 and up only (the
 * layer and quadrilateral rows below are carried). With threads a
 * neighbouring block reads the edge ring of this one, so the new
 * positions go to the other set. */
static void chunk_resident(const pass *P, int c0, int c1)
{
    const as_grid *g = &P->g;
    as_resident *r = P->res;
    const double *const Xi[3] = {g->X, g->Y, g->Z}, *const F[3] = {g->FX, g->FY, g->FZ};
    size_t o0 = (size_t)c0 * g->W;
    for (int c = 0; c < 3; c++)
        as_resident_update(Xi[c] + o0, P->Xo[c] + o0, r->V[c] + o0, F[c], r->mask + o0, c1 - c0, g->nphi, g->W, P->e1,
                           P->e2, P->h, P->acc);
    if (c0 == 0) as_resident_pole_update(r->ps, r->vs, P->fs, P->e1, P->e2, P->h, P->acc);
    if (c1 == g->nr) as_resident_pole_update(r->pn, r->vn, P->fn, P->e1, P->e2, P->h, P->acc);
}

/* The forces of chunk [c0, c1)'s rings, from its force rows, into f; or
 * with an update into g->fr, with a pole's in front or behind where the
 * chunk completes it (the poles are the first and last vertices), handed
 * to the update at once. */
static void chunk_out(const pass *P, int c0, int c1, double *f)
{
    const as_grid *g = &P->g;
    int nphi = g->nphi, a = 3 * (1 + c0 * nphi), b = 3 * (1 + c1 * nphi);
    if (P->res && P->store) { /* (the rows' forces are in res->F already) */
        if (c0 == 0) memcpy(P->res->fs, P->fs, sizeof P->fs);
        if (c1 == g->nr) memcpy(P->res->fn, P->fn, sizeof P->fn);
    }
    if (P->res && !P->store) chunk_resident(P, c0, c1);
    if (P->res) return;
    double *out = P->up ? g->fr + 3 : f + a;
    for (int j = c0; j < c1; j++) as_grid_unpack_row(g, j - c0, out + (size_t)3 * (j - c0) * nphi);
    if (!P->up) return;
    if (c1 == g->nr) memcpy(out + (b - a), P->fn, sizeof P->fn), b += 3;
    if (c0 == 0) memcpy(g->fr, P->fs, sizeof P->fs), out = g->fr, a = 0;
    P->up(P->up_ud, out, a, b);
}

/* One pass over block [r0, r1): the forces of P->parts at x into the
 * rings' rows of f, or with P->up to it (a pole's once it is complete:
 * after the first chunk, the last), with the curvature into chi when chi
 * is given (the fused pass of an active step). The barrier waits for the neighbouring
 * blocks' rings to be packed; outside a parallel region it does nothing.
 * Then chunk by chunk, so that a chunk's rows stay in cache: curvature
 * and spring forces, quadrilaterals, each vertex's sum, the polar
 * triangles, the forces out. Without springs their part is zero, which
 * adds nothing to the bits: a sum that starts at +0 is never -0 (in
 * round-to-nearest, x + y is -0 only if both are). Built once per kernel
 * level. */
void AS_K(as_grid_pass)(as_shell *s, pass *P, const double *x, double *f, double *chi, int r0, int r1)
{
    const as_grid *g = &P->g;
    int W = g->W, nr = g->nr, springs = chi || (P->parts & PARTS_SPRINGS);
    int pressure = (P->parts & PARTS_PRESSURE) && P->p != 0;
    double hp = 0.5 * P->p;
    if (x)
        for (int j = r0; j < r1; j++) as_grid_pack_row(g, x, j);
#pragma omp barrier
    /* ring j's lower layer is at row j - c0 + 1 of the layer rows */
    double *const sv[3] = {g->sx, g->sy, g->sz}, *const lv[3] = {g->lx + W, g->ly + W, g->lz + W};
    for (int c0 = r0; c0 < r1; c0 += g->ch) {
        int c1 = c0 + g->ch < r1 ? c0 + g->ch : r1;
        /* the fused pass on the resident rows writes the forces where they
         * are kept (res->F), not into the chunk's rows */
        if (P->res && P->store) {
            size_t o = (size_t)c0 * W;
            P->g.FX = P->res->F[0] + o, P->g.FY = P->res->F[1] + o, P->g.FZ = P->res->F[2] + o;
        }
        double *const F[3] = {g->FX, g->FY, g->FZ};
        if (chi) AS_K(as_grid_curvature_chunk)(s, g, x, s->dyn.exact_angle, 1, chi, r0, c0, c1);
        if (springs) chunk_springs(P, chi != NULL, r0, c0, c1);
        else clear_rows(sv, 0, c1 - c0, W), clear_rows(lv, 0, c1 - c0 + 1, W);
        chunk_forces(P, r0, c0, c1, pressure, hp, sv, lv, F);
        if (pressure && c0 == 0) polar_tris(P, 0, 0, P->ps, P->fs, hp * s->pole_sign[0]);
        if (pressure && c1 == nr) polar_tris(P, nr - 1, nr - 1 - c0, P->pn, P->fn, hp * s->pole_sign[1]);
        chunk_out(P, c0, c1, f);
        carry_row(lv, c1 - c0, W);
    }
}

/* The rest is built once (level 1) and calls the chosen level's pass. */
#if AS_LEVEL == 1
static void begin(as_shell *s, pass *P, const double *x, int parts, double p)
{
    P->up = NULL;
    P->res = NULL;
    P->acc = NULL;
    as_grid_map(s, &P->g);
    P->g.px[0] = P->g.px[1] = NULL;
    memcpy(P->ps, x + 3 * s->south, sizeof P->ps);
    memcpy(P->pn, x + 3 * s->north, sizeof P->pn);
    memset(P->fs, 0, sizeof P->fs);
    memset(P->fn, 0, sizeof P->fn);
    P->parts = parts;
    P->p = p;
}

/* Adds the forces of `parts` at x (pressure p) to f. */
static void add_parts(as_shell *s, const double *x, double p, int parts, double *f)
{
    double *tmp = AS_SCRATCH_UNPACK(s); /* clear of the integrators' part */
    pass P;
    begin(s, &P, x, parts, p);
    as_kernels()->pass(s, &P, x, tmp, NULL, 0, P.g.nr);
    memcpy(tmp + 3 * s->south, P.fs, 3 * sizeof(double));
    memcpy(tmp + 3 * s->north, P.fn, 3 * sizeof(double));
    for (int i = 0, n = 3 * s->nv; i < n; i++) f[i] += tmp[i];
}

/* x NULL: the vector to fill is NaN (activeshell.h, NULL) */
static void nan_fill(double *v, size_t n)
{
    if (v)
        for (size_t i = 0; i < n; i++) v[i] = NAN;
}

void as_spring_forces(as_shell *s, const double *x, double *f)
{
    AS_NEED(s, NULL, NULL, 0, );
    if (!x) nan_fill(f, 3 * (size_t)s->nv);
    AS_NEED(x, s, NULL, 0, );
    AS_NEED(f, s, NULL, 0, );
    add_parts(s, x, 0, PARTS_SPRINGS, f);
}

void as_pressure_forces(as_shell *s, const double *x, double p, double *f)
{
    AS_NEED(s, NULL, NULL, 0, );
    if (!x) nan_fill(f, 3 * (size_t)s->nv);
    AS_NEED(x, s, NULL, 0, );
    AS_NEED(f, s, NULL, 0, );
    add_parts(s, x, p, PARTS_PRESSURE, f);
}

/* fix_drift: subtracts the mean force, so the centre of mass feels none
 * (an option: the paper's pressure rule has a net force on asymmetric
 * shapes, and its dynamics keeps it). */
static void remove_mean(double *f, int nv)
{
    double m[3] = {0, 0, 0};
    for (int i = 0; i < nv; i++)
        for (int c = 0; c < 3; c++) m[c] += f[3 * i + c];
    for (int c = 0; c < 3; c++) m[c] /= nv;
    for (int i = 0; i < nv; i++)
        for (int c = 0; c < 3; c++) f[3 * i + c] -= m[c];
}

/* P's pass over all rings: serially, or one block of rings per thread,
 * each with its own temporaries and its 16 lanes of P->acc; the poles'
 * forces come back from the blocks of the polar rings. */
static void run_blocks(as_shell *s, pass *P, const double *x, double *f, double *chi)
{
    as_pass_fn pass_rows = as_kernels()->pass;
    int nr = P->g.nr;
    if (s->threads <= 1) {
        pass_rows(s, P, x, f, chi, 0, nr);
        return;
    }
#ifdef _OPENMP
#pragma omp parallel num_threads(s->threads)
    {
        int r0, r1, t = omp_get_thread_num();
        as_thread_block(nr, t, omp_get_num_threads(), &r0, &r1);
        pass T = *P;
        T.g = as_thread_grid(s, &P->g, t);
        if (P->acc) T.acc = P->acc + 16 * t;
        pass_rows(s, &T, x, f, chi, r0, r1);
        if (r0 < r1 && r0 == 0) memcpy(P->fs, T.fs, sizeof P->fs);
        if (r0 < r1 && r1 == nr) memcpy(P->fn, T.fn, sizeof P->fn);
    }
#endif
}

/* The total force at x into f, or with up (f NULL) to it. */
static void full_pass(as_shell *s, const double *x, double *f, double *chi, as_update_fn up, void *ud)
{
    pass P;
    begin(s, &P, x, PARTS_SPRINGS | PARTS_PRESSURE, s->pressure);
    P.up = up, P.up_ud = ud;
    run_blocks(s, &P, x, f, chi);
    if (up) return;
    memcpy(f + 3 * s->south, P.fs, 3 * sizeof(double));
    memcpy(f + 3 * s->north, P.fn, 3 * sizeof(double));
    if (s->dyn.fix_drift) remove_mean(f, s->nv);
}

/* Total force, written (not added) into f. */
void as_eval_forces(as_shell *s, const double *x, double *f)
{
    full_pass(s, x, f, NULL, NULL, NULL);
    s->force_evals++;
}

int as_forces_update(as_shell *s, as_update_fn up, void *ud)
{
    if (s->dyn.fix_drift) return 0;
    full_pass(s, s->x, NULL, NULL, up, ud);
    s->force_evals++;
    return 1;
}

/* A pass on the resident rows: the grid's positions are the current set. */
static void begin_resident(as_shell *s, pass *P, as_resident *r)
{
    begin(s, P, s->x, PARTS_SPRINGS | PARTS_PRESSURE, s->pressure); /* (s->x's poles replaced) */
    memcpy(P->ps, r->ps, sizeof P->ps), memcpy(P->pn, r->pn, sizeof P->pn);
    P->g.X = r->X[r->cur][0], P->g.Y = r->X[r->cur][1], P->g.Z = r->X[r->cur][2];
    P->g.px[0] = r->ps, P->g.px[1] = r->pn;
    P->res = r;
    P->store = 0;
}

void as_forces_curvature_resident(as_shell *s, as_resident *r, double *chi)
{
    pass P;
    begin_resident(s, &P, r);
    P.store = 1;
    run_blocks(s, &P, NULL, NULL, chi);
}

void as_forces_store_resident(as_shell *s, as_resident *r)
{
    pass P;
    begin_resident(s, &P, r);
    P.store = 1;
    run_blocks(s, &P, NULL, NULL, NULL);
}

void as_forces_resident(as_shell *s, as_resident *r, double e1, double e2, double h, double *acc)
{
    pass P;
    begin_resident(s, &P, r);
    int out = s->threads > 1 ? 1 - r->cur : r->cur;
    for (int c = 0; c < 3; c++) P.Xo[c] = r->X[out][c];
    P.e1 = e1, P.e2 = e2, P.h = h, P.acc = acc;
    run_blocks(s, &P, NULL, NULL, NULL);
    r->cur = out;
}

void as_forces_and_curvature(as_shell *s, double *chi)
{
    full_pass(s, s->x, s->f, chi, NULL, NULL);
    s->force_evals++;
    as_forces_stamp(s);
}

void as_forces(as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, );
    if (as_forces_current(s)) return;
    as_eval_forces(s, s->x, s->f);
    as_forces_stamp(s);
}
#endif
