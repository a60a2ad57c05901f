/*
 * The C_nphi-symmetric subspace of the globe (axial.c): a state invariant
 * under rotation by 2 pi / nphi about z is one meridian's nrings vertices
 * and the two poles (on the axis). The wedge holds them in that order,
 * 3 (nrings + 2) doubles. A first piece of the symmetric fast path of
 * issue 17: the wedge kernel, its expansion and a stepping loop; the run
 * loop's hooks, watches and steady test are not wired to it yet.
 */
#ifndef AS_AXIAL_H
#define AS_AXIAL_H

#include "activeshell.h"

typedef struct as_axial as_axial;
/* Incidence of the wedge's vertices in s's network; NULL when out of memory. */
as_axial *as_axial_new(const as_shell *s);
void as_axial_free(as_axial *a);
/* Forces on the wedge vertices at wedge positions w (springs, pressure,
 * fix_drift as in as_eval_forces); the state must be C_nphi symmetric
 * with K and l0 equal along every orbit (as_symmetry_error). */
void as_axial_forces(const as_shell *s, const as_axial *a, const double *w, double *f);
/* Wedge from a whole-network array (positions or velocities), and back. */
void as_axial_pack(const as_shell *s, const as_axial *a, const double *x, double *w);
void as_axial_expand(const as_shell *s, const as_axial *a, const double *w, double *x);
/* nsteps of s's fixed-step method on the wedge, from s's x and v; then
 * the whole network's x, v, t, step and force_evals are updated. Hooks and
 * watches are not called. AS_OK, AS_EINVAL (adaptive method) or
 * AS_EDIVERGED, with s->err set. */
int as_axial_run(as_shell *s, as_axial *a, long nsteps);

#endif
