/*
 * The C_nphi-symmetric subspace of the globe: a state invariant under
 * rotation by 2 pi / nphi about z is one meridian's nrings vertices and
 * the two poles (on the axis), the wedge, 3 (nrings + 2) doubles in that
 * order.
 *
 * The symmetric path (symmetry.c): with as_set_symmetry(s, AS_SYM_AXIAL)
 * as_step and as_run step the wedge alone, at about 1/nphi of the
 * network's cost. Everything else (as_positions, observables, outputs,
 * checkpoints, callbacks) still sees every vertex: the network is
 * expanded from the wedge before any callback runs and when a step or
 * run ends. Threshold watches see whole orbits of springs (a ring's
 * springs, or the same spring of every meridian) change side together,
 * in one batch. Fixed-step methods only; event location is refused. A
 * state off the subspace by more than 1e-9 R (positions, and velocities
 * in R per time unit), or with K or l0 differing along an orbit, is
 * refused with the vertex or spring named; within it, it is projected
 * onto the subspace.
 */
#ifndef AS_AXIAL_H
#define AS_AXIAL_H

#include "activeshell.h"

#ifdef __cplusplus
extern "C" { /* a C++ program links the C names */
#endif

enum as_symmetry { AS_SYM_NONE = 0, AS_SYM_AXIAL = 1 };
/* AS_OK; AS_EINVAL (the state is not symmetric, or an adaptive method; the
 * reason in as_error) or AS_ENOMEM. AS_SYM_NONE expands the state into
 * the whole network, which then steps as usual. */
int as_set_symmetry(as_shell *s, int symmetry);
int as_get_symmetry(const as_shell *s);
const char *as_symmetry_name(int symmetry);       /* "none", "axial" */
int as_symmetry_from_name(const char *name);      /* -1 if unknown */
/* A NULL to these four, and to the wedge kernel's functions below, is
 * refused as activeshell.h's rule says (NULL). */

/* The wedge kernel itself (tests, benchmarks). A wedge given a shell of
 * other rings than its own is refused in words, as_error(NULL). */
typedef struct as_axial as_axial;
/* Incidence of the wedge's vertices in s's network; NULL when out of memory. */
as_axial *as_axial_new(const as_shell *s);
void as_axial_free(as_axial *a);
/* Forces on the wedge vertices at wedge positions w (springs, pressure,
 * fix_drift as in as_eval_forces); the state must be C_nphi symmetric
 * with K and l0 equal along every orbit (as_symmetry_error). */
void as_axial_forces(const as_shell *s, as_axial *a, const double *w, double *f); /* a: its scratch rows */
/* Wedge from a whole-network array (positions or velocities), and back. */
void as_axial_pack(const as_shell *s, const as_axial *a, const double *x, double *w);
void as_axial_expand(const as_shell *s, const as_axial *a, const double *w, double *x);
/* nsteps of s's fixed-step method on the wedge, from s's x and v; then
 * the whole network's x, v, t, step and force_evals are updated. Hooks and
 * watches are not called. AS_OK, AS_EINVAL (adaptive method) or
 * AS_EDIVERGED, with s->err set. */
int as_axial_run(as_shell *s, as_axial *a, long nsteps);

#ifdef __cplusplus
}
#endif

#endif
