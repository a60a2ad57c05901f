/* The wedge's private layout (axial.c, axial_quantities.c, symmetry.c):
 * the orbit representatives and the wedge's own state. */
#ifndef AS_AXIAL_INTERNAL_H
#define AS_AXIAL_INTERNAL_H

#include "activeshell.h"
#include "activeshell_ode.h"
#include "internal.h"

struct as_axial {
    int nr, nphi, nw;       /* rings, meridians, wedge vertices (nr + 2) */
    double *c, *s;          /* cos, sin of k alpha */
    /* the orbit representatives: ring j's spring from (j, 0) to (j, 1),
     * meridian 0's springs from the south pole, and the two polar
     * triangles (their corners as slots k nw + w of P, below) */
    int *lat_id, *long_id;
    int tri[2][3];
    double *x, *v, *f, *work; /* the wedge's state, 3 nw each; work AS_ODE_WORK */
    double *P, *F;          /* per evaluation: wedge positions on meridians 0 and 1, forces,
                               by slots k nw + w, x y z rows of M each */
    int M;
    int qslot[4];           /* the quadrilaterals' corners (axial.c, quads) */
    double *qrows;          /* their shares by rows of a chunk (axial.c) */
    double *KL, *G;         /* K and l0 by rows (4 nr + 2), per evaluation meridian 0's pulls (3 rows of nr + 1) */
    unsigned long kl_ver;   /* k_version + 1 when KL was copied */
    /* the shell's symmetric mode (symmetry.c) */
    as_ode o;               /* the wedge as a system: o.f is kept between steps */
    int ahead;              /* the wedge is newer than the shell's x and v */
    int synced_running;     /* the last expansion was for callbacks inside a run */
    unsigned long geom;     /* the shell's geom_version after the last expansion */
    unsigned long kver;     /* K pattern and pressure that o.f was computed with */
    unsigned long kver_checked; /* K pattern last found symmetric by orbits */
    double p;
    int fix_drift;          /* ... and fix_drift */
    unsigned long wver;     /* bumped at every wedge step: the quantities' cache */
    int norb;               /* orbits of springs: runs of nphi ids (as_axial_new checks) */
    int *orb_end;           /* per orbit, its first spring's ends: wedge vertex, meridian; twice */
    double *q[AS_Q_COUNT];  /* per orbit: a quantity on the wedge */
    double *circle;         /* the great circle's rows (as_axial_circle): 9 (nr + 4) */
    double *rIlat;          /* 1 / length of each ring's springs (the forces leave it) */
    int rows_ok;            /* circle and rIlat hold the wedge's x (symmetry.c keeps it) */
    double ring_side;       /* a ring's side over its radius, 2 sin(pi / nphi) */
    unsigned long q_ver[AS_Q_COUNT];
};


/* Vertex v of the network as (wedge vertex w, meridian k): rings are
 * 0 .. nr - 1, then the south and the north pole (k = 0). */
static inline void as_axial_locate(const as_shell *s, int v, int *w, int *k)
{
    if (v == s->south || v == s->north) *w = s->nrings + (v == s->north), *k = 0;
    else *w = (v - 1) / s->globe.nphi, *k = (v - 1) % s->globe.nphi;
}

/* The great circle's rows for wedge positions w (axial.c), and where each
 * lies in a->circle: vertices (3 rows), tangents, lengths, 1 / lengths,
 * turns, each of nr + 4. */
void as_axial_circle(const struct as_axial *a, const double *w);
#define AS_CIRCLE_ROW(a, k) ((a)->circle + (size_t)(k) * ((a)->nr + 4))
#define AS_CIRCLE_TX(a) AS_CIRCLE_ROW(a, 3)
#define AS_CIRCLE_TY(a) AS_CIRCLE_ROW(a, 4)
#define AS_CIRCLE_TZ(a) AS_CIRCLE_ROW(a, 5)
#define AS_CIRCLE_L(a) AS_CIRCLE_ROW(a, 6)
#define AS_CIRCLE_RI(a) AS_CIRCLE_ROW(a, 7)
#define AS_CIRCLE_TH(a) AS_CIRCLE_ROW(a, 8)

/* The position of (wedge vertex j, meridian k) from wedge positions w. */
static inline void as_axial_pos(const struct as_axial *a, const double *w, int j, int k, double *out)
{
    if (k < 0) k += a->nphi; /* k is within one turn of 0 .. nphi - 1 */
    else if (k >= a->nphi) k -= a->nphi;
    const double *p = w + 3 * j;
    if (j >= a->nr) k = 0; /* a pole */
    out[0] = a->c[k] * p[0] - a->s[k] * p[1];
    out[1] = a->s[k] * p[0] + a->c[k] * p[1];
    out[2] = p[2];
}

#endif
