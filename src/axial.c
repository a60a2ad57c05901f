/* The C_nphi-symmetric subspace (include/as_axial.h): one meridian's
 * vertices and the two poles are the state; a neighbour on meridian k is
 * the wedge vertex rotated by k 2 pi / nphi. Forces come from one element
 * of each orbit (springs, faces), evaluated as reference.c states them. */
#include "as_axial.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* One element of each orbit (springs, polar triangles, quadrilaterals of
 * meridian 0): its vertices as (wedge vertex, meridian k). */
typedef struct element {
    int kind;   /* 0 spring, 1 polar triangle, 2 quadrilateral */
    int id;     /* spring id (for K and l0) */
    int nv;
    int w[4], k[4];
} element;

struct as_axial {
    int nr, nphi, nw;       /* rings, meridians, wedge vertices (nr + 2) */
    double *c, *s;          /* cos, sin of k alpha */
    int nel;
    element *el;
    double *x, *v, *f, *work; /* the wedge's state, 3 nw each; work AS_ODE_WORK */
};

static void locate(const as_shell *s, int v, int *w, int *k)
{
    if (v == s->south || v == s->north) *w = s->nrings + (v == s->north), *k = 0;
    else *w = (v - 1) / s->globe.nphi, *k = (v - 1) % s->globe.nphi;
}

static void add_element(const as_shell *s, as_axial *a, int kind, int id, const int *verts, int nv)
{
    element *e = a->el + a->nel++;
    e->kind = kind, e->id = id, e->nv = nv;
    for (int i = 0; i < nv; i++) locate(s, verts[i], &e->w[i], &e->k[i]);
}

as_axial *as_axial_new(const as_shell *s)
{
    as_axial *a = calloc(1, sizeof *a);
    if (!a) return NULL;
    int nphi = s->globe.nphi, nr = s->nrings;
    a->nr = nr, a->nphi = nphi, a->nw = nr + 2;
    size_t n3 = 3 * (size_t)a->nw;
    a->c = malloc((size_t)nphi * sizeof *a->c);
    a->s = malloc((size_t)nphi * sizeof *a->s);
    a->x = calloc(n3, sizeof *a->x), a->v = calloc(n3, sizeof *a->v), a->f = calloc(n3, sizeof *a->f);
    a->work = calloc(AS_ODE_WORK(n3), sizeof *a->work);
    a->el = malloc((4 * (size_t)nr + 4) * sizeof *a->el);
    if (!a->c || !a->s || !a->x || !a->v || !a->f || !a->work || !a->el) {
        as_axial_free(a);
        return NULL;
    }
    for (int k = 0; k < nphi; k++) a->c[k] = cos(2 * M_PI * k / nphi), a->s[k] = sin(2 * M_PI * k / nphi);
    for (int j = 0; j < nr; j++) { /* lat springs k = 0 */
        int sp = as_spring_id(s, AS_LAT, j, 0), v[2] = {s->sa[sp], s->sb[sp]};
        add_element(s, a, 0, sp, v, 2);
    }
    for (int i = 0; i <= nr; i++) { /* long springs of meridian 0 */
        int sp = as_spring_id(s, AS_LONG, 0, i), v[2] = {s->sa[sp], s->sb[sp]};
        add_element(s, a, 0, sp, v, 2);
    }
    add_element(s, a, 1, -1, s->tri, 3);
    add_element(s, a, 1, -1, s->tri + 3 * nphi, 3);
    for (int j = 0; j + 1 < nr; j++) add_element(s, a, 2, -1, s->quad + 4 * (size_t)j * nphi, 4);
    return a;
}

void as_axial_free(as_axial *a)
{
    if (!a) return;
    free(a->c), free(a->s), free(a->x), free(a->v), free(a->f), free(a->work), free(a->el);
    free(a);
}

static inline void area_vec(const double *a, const double *b, const double *c, double *n)
{
    double u0 = b[0] - a[0], u1 = b[1] - a[1], u2 = b[2] - a[2];
    double w0 = c[0] - a[0], w1 = c[1] - a[1], w2 = c[2] - a[2];
    n[0] = 0.5 * (u1 * w2 - u2 * w1);
    n[1] = 0.5 * (u2 * w0 - u0 * w2);
    n[2] = 0.5 * (u0 * w1 - u1 * w0);
}

/* By symmetry, the force on wedge vertex j is the sum, over the orbit
 * representatives, of what each gives its vertex (j, k), rotated back by
 * -k; a pole gets nphi times the axial part of its share. */
void as_axial_forces(const as_shell *s, const as_axial *a, const double *w, double *f)
{
    double p = s->pressure;
    memset(f, 0, 3 * (size_t)a->nw * sizeof *f);
    for (int i = 0; i < a->nel; i++) {
        const element *e = a->el + i;
        double P[4][3], F[4][3] = {{0}};
        if (e->kind && p == 0) continue;
        for (int v = 0; v < e->nv; v++) {
            const double *q = w + 3 * e->w[v];
            double c = a->c[e->k[v]], sn = a->s[e->k[v]];
            P[v][0] = c * q[0] - sn * q[1], P[v][1] = sn * q[0] + c * q[1], P[v][2] = q[2];
        }
        if (e->kind == 0) { /* F = -K (|d| - l0)^3 d/|d| on the first end */
            double dx = P[0][0] - P[1][0], dy = P[0][1] - P[1][1], dz = P[0][2] - P[1][2];
            double L = sqrt(dx * dx + dy * dy + dz * dz), x = L - s->l0[e->id];
            double c = -s->K[e->id] * x * x * x / L;
            F[0][0] = c * dx, F[0][1] = c * dy, F[0][2] = c * dz;
            F[1][0] = -F[0][0], F[1][1] = -F[0][1], F[1][2] = -F[0][2];
        } else if (e->kind == 1) { /* the full area vector to all three */
            double n[3];
            area_vec(P[0], P[1], P[2], n);
            for (int v = 0; v < 3; v++) F[v][0] = p * n[0], F[v][1] = p * n[1], F[v][2] = p * n[2];
        } else { /* virtual triangles (edge, centre) to the edge's ends */
            double m[3], n[3];
            for (int k = 0; k < 3; k++) m[k] = 0.25 * (P[0][k] + P[1][k] + P[2][k] + P[3][k]);
            for (int v = 0; v < 4; v++) {
                int b = (v + 1) & 3;
                area_vec(P[v], P[b], m, n);
                for (int k = 0; k < 3; k++) F[v][k] += p * n[k], F[b][k] += p * n[k];
            }
        }
        for (int v = 0; v < e->nv; v++) {
            double *fo = f + 3 * e->w[v], c = a->c[e->k[v]], sn = a->s[e->k[v]];
            if (e->w[v] >= a->nr) {
                fo[2] += a->nphi * F[v][2];
                continue;
            }
            fo[0] += c * F[v][0] + sn * F[v][1], fo[1] += -sn * F[v][0] + c * F[v][1], fo[2] += F[v][2];
        }
    }
    if (s->dyn.fix_drift) { /* the mean force of the whole network is axial */
        double fz = f[3 * a->nr + 2] + f[3 * (a->nr + 1) + 2];
        for (int j = 0; j < a->nr; j++) fz += a->nphi * f[3 * j + 2];
        fz /= s->nv;
        for (int i = 0; i < a->nw; i++) f[3 * i + 2] -= fz;
    }
}

/* Position of vertex v from the wedge positions w. */
static inline void pos(const as_shell *s, const as_axial *a, const double *w, int v, double *out)
{
    int j, k;
    locate(s, v, &j, &k);
    const double *p = w + 3 * j;
    out[0] = a->c[k] * p[0] - a->s[k] * p[1];
    out[1] = a->s[k] * p[0] + a->c[k] * p[1];
    out[2] = p[2];
}

void as_axial_pack(const as_shell *s, const as_axial *a, const double *x, double *w)
{
    for (int j = 0; j < a->nr; j++) memcpy(w + 3 * j, x + 3 * (1 + j * a->nphi), 3 * sizeof *w);
    memcpy(w + 3 * a->nr, x + 3 * s->south, 3 * sizeof *w);
    memcpy(w + 3 * (a->nr + 1), x + 3 * s->north, 3 * sizeof *w);
}

void as_axial_expand(const as_shell *s, const as_axial *a, const double *w, double *x)
{
    for (int v = 0; v < s->nv; v++) pos(s, a, w, v, x + 3 * v);
}

typedef struct as_axial_ode_ud {
    const as_shell *s;
    const as_axial *a;
} as_axial_ode_ud;

static void wedge_force(void *ud, const double *x, double *f)
{
    const as_axial_ode_ud *u = ud;
    as_axial_forces(u->s, u->a, x, f);
}

int as_axial_run(as_shell *s, as_axial *a, long nsteps)
{
    size_t n3 = 3 * (size_t)a->nw;
    as_axial_ode_ud ud = {s, a};
    as_sync_velocity(s); /* a full-step v (after a relaxation) to exp's half step, as as_step does */
    as_axial_pack(s, a, s->x, a->x);
    as_axial_pack(s, a, s->v, a->v);
    as_ode o = {(int)n3, s->dyn.m, s->dyn.zeta, s->t, a->x, a->v, a->f, 0, wedge_force, &ud, a->work, 0, NULL};
    int rc = AS_OK;
    for (long i = 0; i < nsteps && rc == AS_OK; i++) {
        rc = as_ode_step(&o, s->dyn.integrator, s->dyn.dt);
        s->step++;
    }
    as_axial_expand(s, a, a->x, s->x);
    as_axial_expand(s, a, a->v, s->v);
    s->t = o.t;
    s->force_evals += o.force_evals;
    as_touch_positions(s);
    if (rc != AS_OK) snprintf(s->err, sizeof s->err, "axial: %s", rc == AS_EINVAL ? "needs a fixed-step method" : "diverged");
    return rc;
}
