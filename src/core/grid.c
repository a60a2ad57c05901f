/* The grid layout used by the fast kernels (internal.h says what each
 * column holds). The globe's ring vertices form an nrings x nphi grid; the
 * kernels copy positions into structure-of-arrays rows padded with ghost
 * columns to a multiple of 8 doubles, so that each kernel is one loop
 * over whole rows at unit stride, with no remainder. The poles are kept
 * apart. K and l0 are kept in the same layout, copied when they change. */
#include "activeshell.h"
#include "internal.h"

#include <stdint.h>

/* The temporaries of a thread cover this many doubles of rows at most, so
 * that a chunk of rings stays in L1/L2 on large networks. */
#define CHUNK_DOUBLES 2048

static int width(int nphi) { return (nphi + 3 + 7) / 8 * 8; }
static int chunk_rows(int W) { return W < CHUNK_DOUBLES ? CHUNK_DOUBLES / W : 1; }
static size_t slot(size_t rows, int W) { return rows * (size_t)W + 2 * AS_GRID_SLACK; }

size_t as_grid_doubles(int nrings, int nphi, int ntheta)
{
    int W = width(nphi);
    size_t rings = slot(nrings, W), layers = slot(ntheta, W);
    /* X Y Z, K, l0 (5); K and l0 of the layers; the inner mask;
     * alignment; the serial temporaries */
    return 5 * rings + 2 * layers + slot(chunk_rows(W), W) + 8 + as_grid_temp_doubles(nphi);
}

/* Consecutive arrays of n rows from *w. */
static double *take(double **w, size_t rows, int W)
{
    double *p = *w + AS_GRID_SLACK;
    *w += slot(rows, W);
    return p;
}

/* K and l0 into the padded layout: column c of a row holds spring
 * (c - 1) mod nphi of that ring or layer. */
static void copy_springs(const as_shell *s, const as_grid *g)
{
    int nr = g->nr, nphi = g->nphi, W = g->W;
    size_t nlat = (size_t)nr * nphi;
    for (int j = 0; j < nr; j++)
        for (int c = 0; c < W; c++) {
            size_t i = (size_t)j * nphi + (size_t)((c + nphi - 1) % nphi), o = (size_t)j * W + c;
            g->rK[o] = s->K[i], g->rl0[o] = s->l0[i];
        }
    for (int j = 0; j <= nr; j++)
        for (int c = 0; c < W; c++) {
            size_t i = nlat + (size_t)j * nphi + (size_t)((c + nphi - 1) % nphi), o = (size_t)j * W + c;
            g->uK[o] = s->K[i], g->ul0[o] = s->l0[i];
        }
    for (int j = 0; j < g->ch; j++)
        for (int c = 0; c < W; c++) g->inner[(size_t)j * W + c] = c >= 1 && c <= W - 2;
}

void as_grid_map(as_shell *s, as_grid *g)
{
    int nr = s->nrings, nphi = s->globe.nphi, W = width(nphi);
    /* rows start on a 64-byte boundary */
    double *w = (double *)(((uintptr_t)s->work + 63) & ~(uintptr_t)63);
    g->nr = nr, g->nphi = nphi, g->W = W, g->ch = chunk_rows(W);
    double **ring[] = {&g->X, &g->Y, &g->Z, &g->rK, &g->rl0};
    double **layer[] = {&g->uK, &g->ul0};
    for (size_t i = 0; i < sizeof ring / sizeof *ring; i++) *ring[i] = take(&w, nr, W);
    for (size_t i = 0; i < sizeof layer / sizeof *layer; i++) *layer[i] = take(&w, nr + 1, W);
    g->inner = take(&w, g->ch, W);
    as_grid_temps(g, NULL);
    if (s->grid_kver != s->k_version + 1) {
        copy_springs(s, g);
        s->grid_kver = s->k_version + 1;
    }
}

size_t as_grid_temp_doubles(int nphi)
{
    int W = width(nphi), ch = chunk_rows(W);
    return 11 * slot(ch, W) + slot(ch + 1, W) + 7 * slot(ch + 2, W) + 6 * slot(1, W) + slot(3 * (size_t)ch, W) +
           2 * slot(1, nphi) + 8;
}

/* Per-thread temporaries from base (64-byte aligned here); NULL: the
 * serial ones, after the grid in s->work. */
void as_grid_temps(as_grid *g, double *base)
{
    int W = g->W, ch = g->ch;
    double *w = base ? (double *)(((uintptr_t)base + 63) & ~(uintptr_t)63) : g->inner - AS_GRID_SLACK + slot(ch, W);
    double **r[] = {&g->rx, &g->ry, &g->rz, &g->rI}, **u[] = {&g->ux, &g->uy, &g->uz, &g->uI};
    for (int c = 0; c < 4; c++) *r[c] = take(&w, ch, W), *u[c] = take(&w, ch + 2, W);
    g->FX = take(&w, ch, W), g->FY = take(&w, ch, W), g->FZ = take(&w, ch, W);
    g->sx = take(&w, ch, W), g->sy = take(&w, ch, W), g->sz = take(&w, ch, W), g->th = take(&w, ch, W);
    g->lx = take(&w, ch + 2, W), g->ly = take(&w, ch + 2, W), g->lz = take(&w, ch + 2, W), g->mt = take(&w, ch + 1, W);
    for (int c = 0; c < 3; c++) g->qd[c] = take(&w, 1, W);
    for (int i = 0; i < 3; i++) g->row[i] = take(&w, 1, W);
    g->fr = take(&w, 3 * (size_t)ch, W);
    g->pole_s = take(&w, 1, g->nphi), g->pole_n = take(&w, 1, g->nphi);
}
