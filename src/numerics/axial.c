/* The C_nphi-symmetric subspace (include/as_axial.h): one meridian's
 * vertices and the two poles are the state; a neighbour on meridian k is
 * the wedge vertex rotated by k 2 pi / nphi. Forces come from one element
 * of each orbit (springs, faces), evaluated as reference.c states them. */
#include "as_axial.h"
#include "axial_internal.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define R restrict

/* The quadrilaterals are made QCH at a time (quads, below). */
#define QCH 16

/* Vertex v's slot in P and F: k nw + w, for meridians k = 0 and 1. */
static int slot(const as_shell *s, const as_axial *a, int v)
{
    int w, k;
    as_axial_locate(s, v, &w, &k);
    return k * a->nw + w;
}

/* Orbits of springs under the rotation are runs of nphi ids: ring by ring,
 * layer by layer (network.c numbers them so). */
static int orbits_are_runs(const as_shell *s)
{
    int nphi = s->globe.nphi;
    if (s->ns % nphi) return 0;
    for (int i = 0; i < s->ns; i++) {
        int r = i - i % nphi;
        if (s->kind[i] != s->kind[r] || (s->kind[i] == AS_LAT ? s->circle[i] != s->circle[r] : s->index[i] != s->index[r]))
            return 0;
    }
    return 1;
}

as_axial *as_axial_new(const as_shell *s)
{
    AS_NEED(s, NULL, NULL, 0, NULL);
    as_axial *a = calloc(1, sizeof *a);
    if (!a) return NULL;
    int nphi = s->globe.nphi, nr = s->nrings;
    a->nr = nr, a->nphi = nphi, a->nw = nr + 2;
    size_t n3 = 3 * (size_t)a->nw;
    a->c = malloc((size_t)nphi * sizeof *a->c);
    a->s = malloc((size_t)nphi * sizeof *a->s);
    a->x = calloc(n3, sizeof *a->x), a->v = calloc(n3, sizeof *a->v), a->f = calloc(n3, sizeof *a->f);
    a->work = calloc(AS_ODE_WORK(n3), sizeof *a->work);
    a->lat_id = malloc((size_t)nr * sizeof *a->lat_id), a->long_id = malloc(((size_t)nr + 1) * sizeof *a->long_id);
    /* rows of slots with room for a chunk of quadrilaterals read past the
     * last slot: a chunk's unused lanes read other slots or the rows'
     * zero tails, and are never added to F */
    a->M = (2 * a->nw + QCH + 7) / 8 * 8;
    a->P = calloc(3 * (size_t)a->M, sizeof *a->P), a->F = calloc(3 * (size_t)a->M, sizeof *a->F);
    a->qrows = calloc(12 * QCH, sizeof *a->qrows);
    a->KL = malloc((4 * (size_t)nr + 2) * sizeof *a->KL), a->G = calloc(3 * ((size_t)nr + 1), sizeof *a->G);
    a->rIlat = malloc((size_t)nr * sizeof *a->rIlat);
    if (!a->c || !a->s || !a->x || !a->v || !a->f || !a->work || !a->lat_id || !a->long_id || !a->P || !a->F || !a->qrows || !a->KL || !a->G || !a->rIlat) {
        as_axial_free(a);
        return NULL;
    }
    for (int k = 0; k < nphi; k++) a->c[k] = cos(2 * M_PI * k / nphi), a->s[k] = sin(2 * M_PI * k / nphi);
    a->ring_side = 2 * sin(M_PI / nphi);
    for (int j = 0; j < nr; j++) a->lat_id[j] = as_spring_id(s, AS_LAT, j, 0);
    for (int i = 0; i <= nr; i++) a->long_id[i] = as_spring_id(s, AS_LONG, 0, i);
    int regular = 1; /* every representative on meridians 0 and 1, the quadrilaterals alike */
    for (int t = 0; t < 2; t++) /* the south pole's triangles come first, then the north's */
        for (int v = 0; v < 3; v++) {
            a->tri[t][v] = slot(s, a, s->tri[3 * (size_t)t * nphi + v]);
            regular &= a->tri[t][v] < 2 * a->nw;
        }
    /* the quadrilateral between rings j and j + 1 and meridians 0 and 1:
     * corner v in slot qslot[v] + j of the rotated positions, for every j */
    for (int j = 0; j + 1 < nr; j++)
        for (int v = 0; v < 4; v++) {
            int sl = slot(s, a, s->quad[4 * (size_t)j * nphi + v]);
            if (j == 0) a->qslot[v] = sl;
            regular &= sl < 2 * a->nw && sl == a->qslot[v] + j;
        }
    if (!regular || !orbits_are_runs(s)) { /* the kernel, quantities and watches rely on both */
        as_axial_free(a);
        return NULL;
    }
    a->norb = s->ns / nphi;
    a->circle = malloc(9 * ((size_t)nr + 4) * sizeof *a->circle);
    a->orb_end = malloc(4 * (size_t)a->norb * sizeof *a->orb_end);
    if (!a->orb_end) {
        as_axial_free(a);
        return NULL;
    }
    for (int o = 0; o < a->norb; o++) {
        int *e = a->orb_end + 4 * o;
        as_axial_locate(s, s->sa[o * nphi], &e[0], &e[1]);
        as_axial_locate(s, s->sb[o * nphi], &e[2], &e[3]);
    }
    for (int q = 0; q < AS_Q_COUNT; q++)
        if (!(a->q[q] = malloc((size_t)a->norb * sizeof *a->q[q])) || !a->circle) {
            as_axial_free(a);
            return NULL;
        }
    return a;
}

void as_axial_free(as_axial *a)
{
    if (!a) return;
    free(a->c), free(a->s), free(a->x), free(a->v), free(a->f), free(a->work), free(a->lat_id), free(a->long_id);
    free(a->P), free(a->F);
    free(a->qrows), free(a->KL), free(a->G), free(a->rIlat);
    for (int q = 0; q < AS_Q_COUNT; q++) free(a->q[q]);
    free(a->circle), free(a->orb_end);
    free(a);
}


/* The great circle of meridians 0 and nphi/2 by rows (a->circle): its
 * vertices seq[-1 .. nr + 2] (S, rings 0 .. nr - 1 on meridian 0, N, with
 * (0, nphi/2) before and (nr - 1, nphi/2) after), then each tangent m
 * from vertex m to m + 1: unit t, length L and 1 / L. Meridian 0's spring
 * i (i = 0 from the south pole) is tangent i + 1. The forces and the
 * curvature share it. */
AS_CLONES static void circle_tangents(int n, const double *R sx, const double *R sy, const double *R sz, double *R tx,
                                      double *R ty, double *R tz, double *R L, double *R rI)
{
    for (int m = 0; m + 1 < n; m++) {
        double dx = sx[m + 1] - sx[m], dy = sy[m + 1] - sy[m], dz = sz[m + 1] - sz[m];
        double len = sqrt(dx * dx + dy * dy + dz * dz), r = 1 / len;
        tx[m] = dx * r, ty[m] = dy * r, tz[m] = dz * r, L[m] = len, rI[m] = r;
    }
}

void as_axial_circle(const as_axial *a, const double *w)
{
    int nr = a->nr, n = nr + 4;
    double *c = a->circle, *sx = c, *sy = c + n, *sz = c + 2 * n, p[3];
    /* S, rings 0 .. nr - 1, N are wedge rows nr, 0 .. nr - 1, nr + 1 */
    for (int r = 0; r < nr; r++) sx[r + 2] = w[3 * r], sy[r + 2] = w[3 * r + 1], sz[r + 2] = w[3 * r + 2];
    for (int e = 0; e < 2; e++) {
        const double *q = w + 3 * (nr + e);
        int m = e ? nr + 2 : 1;
        sx[m] = q[0], sy[m] = q[1], sz[m] = q[2];
    }
    as_axial_pos(a, w, 0, a->nphi / 2, p);
    sx[0] = p[0], sy[0] = p[1], sz[0] = p[2];
    as_axial_pos(a, w, nr - 1, a->nphi / 2, p);
    sx[n - 1] = p[0], sy[n - 1] = p[1], sz[n - 1] = p[2];
    circle_tangents(n, sx, sy, sz, AS_CIRCLE_TX(a), AS_CIRCLE_TY(a), AS_CIRCLE_TZ(a), AS_CIRCLE_L(a), AS_CIRCLE_RI(a));
}

/* The ring springs, from (j, 0) to (j, 1) (slots j and nw + j of the
 * rows P), by rings so that their square roots and divisions vectorise;
 * 1 / length kept in rIlat for the curvature. F = -K (L - l0)^3 d / L on
 * the first end, the opposite on the second. */
AS_CLONES static void lat_springs(int nr, int nw, const double *R px, const double *R py, const double *R pz,
                                  const double *R K, const double *R l0, double *R rIlat, double *R fx,
                                  double *R fy, double *R fz)
{
    for (int j = 0; j < nr; j++) {
        double dx = px[j] - px[nw + j], dy = py[j] - py[nw + j], dz = pz[j] - pz[nw + j];
        double len = sqrt(dx * dx + dy * dy + dz * dz), r = 1 / len, e = len - l0[j], c = -K[j] * e * e * e * r;
        rIlat[j] = r;
        fx[j] += c * dx, fy[j] += c * dy, fz[j] += c * dz;
        fx[nw + j] -= c * dx, fy[nw + j] -= c * dy, fz[nw + j] -= c * dz;
    }
}

/* Meridian 0's springs from the circle's tangents: spring i pulls its
 * lower end by K (L - l0)^3 along t and its upper end back (G: rows of
 * nr + 1). Ring j takes spring j + 1's pull and spring j's opposite; the
 * poles (slots nr, nr + 1) take the polar springs'. */
AS_CLONES static void long_springs(int nr, const double *R tx, const double *R ty, const double *R tz, const double *R L,
                                   const double *R K, const double *R l0, double *R gx, double *R gy, double *R gz,
                                   double *const F[3])
{
    for (int i = 0; i <= nr; i++) {
        double e = L[i + 1] - l0[i], g = K[i] * e * e * e;
        gx[i] = g * tx[i + 1], gy[i] = g * ty[i + 1], gz[i] = g * tz[i + 1];
    }
    const double *G[3] = {gx, gy, gz};
    for (int c = 0; c < 3; c++) {
        double *R f = F[c];
        const double *R g = G[c];
        for (int j = 0; j < nr; j++) f[j] += g[j + 1] - g[j];
        f[nr] += g[0], f[nr + 1] -= g[nr];
    }
}

/* The full area vector to all three vertices (slots of the rows P, F). */
static inline void polar_tri(const int *slots, const double *const P[3], double p, double *const F[3])
{
    double v[3][3], n[3];
    for (int k = 0; k < 3; k++)
        for (int c = 0; c < 3; c++) v[k][c] = P[c][slots[k]];
    as_area_vec(v[0], v[1], v[2], n);
    for (int k = 0; k < 3; k++)
        for (int c = 0; c < 3; c++) F[c][slots[k]] += p * n[c];
}

/* The quadrilaterals, QCH at a time: corner v of quadrilateral j is slot
 * qslot[v] + j (as_axial_new checks that every one is laid out alike), so
 * a chunk's corners are QCH consecutive slots of the rows P, read in
 * place; past the last quadrilateral they are harmless values that are
 * never added. The shares go to rows (a->qrows), then to F corner by
 * corner. */

/* as_area_vec(a, b, m), with a and b corners, at lane j */
#define AREA(n, a, b)                                                                                     \
    double n##x, n##y, n##z;                                                                              \
    {                                                                                                     \
        double u0 = b##x[j] - a##x[j], u1 = b##y[j] - a##y[j], u2 = b##z[j] - a##z[j];                    \
        double w0 = mx - a##x[j], w1 = my - a##y[j], w2 = mz - a##z[j];                                   \
        n##x = 0.5 * (u1 * w2 - u2 * w1), n##y = 0.5 * (u2 * w0 - u0 * w2), n##z = 0.5 * (u0 * w1 - u1 * w0); \
    }
#define SHARE(o, e, d) o[j] = p * (e##x + d##x), o[QCH + j] = p * (e##y + d##y), o[2 * QCH + j] = p * (e##z + d##z)

/* Each corner's share: the area vectors of the two virtual triangles (edge,
 * centre m) it ends, times p; corner v's x, y, z shares into rows 3v.. of
 * sh. */
AS_CLONES static void quad_shares(double p, const double *R px, const double *R py, const double *R pz, int s0, int s1,
                                  int s2, int s3, double *R sh)
{
    /* (read only, and overlapping: not restrict) */
    const double *ax = px + s0, *ay = py + s0, *az = pz + s0, *bx = px + s1, *by = py + s1, *bz = pz + s1;
    const double *cx = px + s2, *cy = py + s2, *cz = pz + s2, *dx = px + s3, *dy = py + s3, *dz = pz + s3;
    double *R o0 = sh, *R o1 = sh + 3 * QCH, *R o2 = sh + 6 * QCH, *R o3 = sh + 9 * QCH;
    for (int j = 0; j < QCH; j++) {
        double mx = 0.25 * (ax[j] + bx[j] + cx[j] + dx[j]);
        double my = 0.25 * (ay[j] + by[j] + cy[j] + dy[j]);
        double mz = 0.25 * (az[j] + bz[j] + cz[j] + dz[j]);
        AREA(ea, a, b)
        AREA(eb, b, c)
        AREA(ec, c, d)
        AREA(ed, d, a)
        SHARE(o0, ea, ed); /* corner v ends edges v and v - 1 */
        SHARE(o1, eb, ea);
        SHARE(o2, ec, eb);
        SHARE(o3, ed, ec);
    }
}
#undef AREA
#undef SHARE

static void quads(const as_axial *a, const double *const P[3], double p, double *const F[3])
{
    double *R sh = a->qrows;
    for (int j0 = 0; j0 < a->nr - 1; j0 += QCH) {
        int n = a->nr - 1 - j0 < QCH ? a->nr - 1 - j0 : QCH;
        const int *q = a->qslot;
        quad_shares(p, P[0], P[1], P[2], q[0] + j0, q[1] + j0, q[2] + j0, q[3] + j0, sh);
        for (int v = 0; v < 4; v++)
            for (int c = 0; c < 3; c++) {
                double *R f = F[c] + q[v] + j0;
                const double *R o = sh + (3 * v + c) * QCH;
                for (int j = 0; j < n; j++) f[j] += o[j];
            }
    }
}

/* The public entries' rule (activeshell.h, NULL), and a wedge made for
 * another network's rings refused: nonzero when refused. */
static int wedge_refused(const as_shell *s, const as_axial *a, const char *fn)
{
    if (!s || !a) {
        as_null_arg(NULL, NULL, 0, fn, !s ? "s" : "a");
        return 1;
    }
    if (a->nr == s->nrings && a->nphi == s->globe.nphi) return 0;
    as_refuse(NULL, NULL, 0, "%s: the wedge was made for %d rings of %d, the shell has %d of %d", fn, a->nr, a->nphi,
              s->nrings, s->globe.nphi);
    return 1;
}

/* By symmetry, the force on wedge vertex j is the sum, over the orbit
 * representatives (on meridians 0 and 1), of what each gives its vertex
 * (j, k), rotated back by -k; a pole gets nphi times the axial part of
 * its share. */
void as_axial_forces(const as_shell *s, as_axial *a, const double *w, double *f)
{
    if (wedge_refused(s, a, __func__) || !w || !f) {
        if (!w || !f) as_null_arg(NULL, NULL, 0, __func__, !w ? "w" : "f");
        size_t n3 = a ? 3 * (size_t)a->nw : s ? 3 * ((size_t)s->nrings + 2) : 0; /* a vector to fill is NaN */
        for (size_t i = 0; f && i < n3; i++) f[i] = NAN;
        return;
    }
    double p = s->pressure, c = a->c[1], sn = a->s[1];
    int nw = a->nw, nr = a->nr, M = a->M;
    double *const P[3] = {a->P, a->P + M, a->P + 2 * M}, *const F[3] = {a->F, a->F + M, a->F + 2 * M};
    for (int j = 0; j < nw; j++) {
        const double *q = w + 3 * j;
        P[0][j] = q[0], P[1][j] = q[1], P[2][j] = q[2];
        P[0][nw + j] = c * q[0] - sn * q[1], P[1][nw + j] = sn * q[0] + c * q[1], P[2][nw + j] = q[2];
    }
    for (int k = 0; k < 3; k++) memset(F[k], 0, 2 * (size_t)nw * sizeof *F[k]);
    /* K and l0 by rows, copied when they change */
    double *R Kr = a->KL, *R lr = Kr + nr, *R Km = lr + nr, *R lm = Km + nr + 1;
    if (a->kl_ver != s->k_version + 1) {
        for (int j = 0; j < nr; j++) Kr[j] = s->K[a->lat_id[j]], lr[j] = s->l0[a->lat_id[j]];
        for (int i = 0; i <= nr; i++) Km[i] = s->K[a->long_id[i]], lm[i] = s->l0[a->long_id[i]];
        a->kl_ver = s->k_version + 1; /* + 1: 0 is never a copy */
    }
    lat_springs(nr, nw, P[0], P[1], P[2], Kr, lr, a->rIlat, F[0], F[1], F[2]);
    as_axial_circle(a, w);
    long_springs(nr, AS_CIRCLE_TX(a), AS_CIRCLE_TY(a), AS_CIRCLE_TZ(a), AS_CIRCLE_L(a), Km, lm, a->G, a->G + nr + 1,
                 a->G + 2 * (nr + 1), F);
    for (int i = 0; i < 2 && p != 0; i++) polar_tri(a->tri[i], (const double *const *)P, p, F); /* after the springs */
    if (p != 0) quads(a, (const double *const *)P, p, F);
    for (int j = 0; j < nr; j++) {
        double f0x = F[0][j], f0y = F[1][j], f0z = F[2][j], f1x = F[0][nw + j], f1y = F[1][nw + j], f1z = F[2][nw + j];
        double *o = f + 3 * j;
        o[0] = f0x + c * f1x + sn * f1y, o[1] = f0y - sn * f1x + c * f1y, o[2] = f0z + f1z;
    }
    for (int j = nr; j < nw; j++) f[3 * j] = f[3 * j + 1] = 0, f[3 * j + 2] = a->nphi * F[2][j];
    if (s->dyn.fix_drift) { /* the mean force of the whole network is axial */
        double fz = f[3 * nr + 2] + f[3 * (nr + 1) + 2];
        for (int j = 0; j < nr; j++) fz += a->nphi * f[3 * j + 2];
        fz /= s->nv;
        for (int i = 0; i < nw; i++) f[3 * i + 2] -= fz;
    }
}

void as_axial_pack(const as_shell *s, const as_axial *a, const double *x, double *w)
{
    if (wedge_refused(s, a, __func__)) return;
    AS_NEED(x, NULL, NULL, 0, );
    AS_NEED(w, NULL, NULL, 0, );
    for (int j = 0; j < a->nr; j++) memcpy(w + 3 * j, x + 3 * (1 + j * a->nphi), 3 * sizeof *w);
    memcpy(w + 3 * a->nr, x + 3 * s->south, 3 * sizeof *w);
    memcpy(w + 3 * (a->nr + 1), x + 3 * s->north, 3 * sizeof *w);
}

void as_axial_expand(const as_shell *s, const as_axial *a, const double *w, double *x)
{
    if (wedge_refused(s, a, __func__)) return;
    AS_NEED(w, NULL, NULL, 0, );
    AS_NEED(x, NULL, NULL, 0, );
    for (int j = 0; j < a->nr; j++) {
        const double *p = w + 3 * j;
        double *o = x + 3 * (1 + (size_t)j * a->nphi);
        for (int k = 0; k < a->nphi; k++, o += 3) {
            o[0] = a->c[k] * p[0] - a->s[k] * p[1];
            o[1] = a->s[k] * p[0] + a->c[k] * p[1];
            o[2] = p[2];
        }
    }
    for (int i = 0; i < 2; i++) /* the poles, as as_axial_pos puts them (k = 0) */
        as_axial_pos(a, w, a->nr + i, 0, x + 3 * (i ? s->north : s->south));
}

typedef struct as_axial_ode_ud {
    const as_shell *s;
    as_axial *a;
} as_axial_ode_ud;

static void wedge_force(void *ud, const double *x, double *f)
{
    const as_axial_ode_ud *u = ud;
    as_axial_forces(u->s, u->a, x, f);
}

int as_axial_run(as_shell *s, as_axial *a, long nsteps)
{
    if (wedge_refused(s, a, __func__)) return s ? as_fail(s, AS_EINVAL, "%s", as_error(NULL)) : AS_EINVAL;
    size_t n3 = 3 * (size_t)a->nw;
    as_axial_ode_ud ud = {s, a};
    as_sync_velocity(s); /* a full-step v (after a relaxation) to exp's half step, as as_step does */
    as_axial_pack(s, a, s->x, a->x);
    as_axial_pack(s, a, s->v, a->v);
    as_ode o = {(int)n3, s->dyn.m, s->dyn.zeta, s->t, a->x, a->v, a->f, 0, wedge_force, &ud, a->work, 0, 1, NULL};
    int rc = AS_OK;
    for (long i = 0; i < nsteps && rc == AS_OK; i++) {
        rc = as_ode_step(&o, s->dyn.integrator, s->dyn.dt);
        s->step += rc != AS_EINVAL; /* a refused method took no step */
    }
    as_axial_expand(s, a, a->x, s->x);
    as_axial_expand(s, a, a->v, s->v);
    s->t = o.t;
    s->force_evals += o.force_evals;
    as_touch_positions(s);
    if (rc != AS_OK) snprintf(s->err, sizeof s->err, "axial: %s", rc == AS_EINVAL ? "needs a fixed-step method" : "diverged");
    return rc;
}
