/* The wedge kernel of the symmetric subspace (src/numerics/axial.c) against the
 * whole network: forces on the wedge vertices, and a run of the wedge
 * against a run of the network, on symmetric states. Prints TAP. */
#include "activeshell.h"
#include "as_axial.h"
#include "as_stability.h"
#include "internal.h"
#include "tap.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static as_shell *state(double p, int pattern, int fix_drift)
{
    as_shell *s = test_globe(15, 28);
    s->pressure = p;
    s->dyn.fix_drift = fix_drift;
    for (int i = 0; i < s->ns && pattern; i++) {
        int orbit = i / s->globe.nphi;
        if (pattern == 1 && orbit % 3 == 1) s->K[i] = 0.05;
        if (pattern == 2) s->K[i] = orbit % 2 ? 5 : 0.2;
    }
    s->k_version++;
    as_run_stats st;
    as_fire(s, 1e-8, 3000, &st); /* some way towards the steady state: forces not all small */
    return s;
}

/* The wedge's per-orbit quantities (axial_quantities.c) and the steady
 * test's speed equal the network's on a symmetric moving state, for both
 * turn angles and both pole definitions. */
static void wedge_quantities(as_shell *s, const char *what)
{
    ok(as_set_symmetry(s, AS_SYM_AXIAL) == AS_OK, "%s: the state is on the symmetric subspace (%s)", what, s->err);
    int nphi = s->globe.nphi;
    for (int variant = 0; variant < 4; variant++) {
        s->dyn.exact_angle = variant & 1, s->dyn.pole = variant & 2 ? AS_POLE_RING : AS_POLE_CIRCLE;
        s->k_version++;
        for (int q = 0; q < AS_Q_COUNT; q++) {
            const double *net = as_quantity(s, q), *orb = as_sym_quantity(s, q);
            double err = 0, big = 0;
            for (int i = 0; i < s->ns; i++) {
                err = fmax(err, fabs(net[i] - orb[i / nphi]));
                big = fmax(big, fabs(net[i]));
            }
            ok(orb && err <= 1e-11 * big, "%s: wedge %s = network's (%s angle, pole %s): %.1e of %.2g", what,
               as_quantity_name(q), variant & 1 ? "exact" : "chord", as_pole_name(s->dyn.pole), err, big);
        }
    }
    s->dyn.exact_angle = 1, s->dyn.pole = AS_POLE_CIRCLE;
    s->k_version++;
    /* to the network's own departure from symmetry in v (the wedge takes meridian 0's) */
    double dv = 0, alpha = 2 * M_PI / nphi;
    for (int j = 0; j < s->nrings; j++)
        for (int k = 0; k < nphi; k++) {
            const double *v0 = s->v + 3 * (1 + j * nphi), *v = v0 + 3 * k;
            double c = cos(k * alpha), sn = sin(k * alpha);
            dv = fmax(dv, hypot(hypot(v[0] - (c * v0[0] - sn * v0[1]), v[1] - (sn * v0[0] + c * v0[1])), v[2] - v0[2]));
        }
    double vn = as_shape_speed(s), vw = as_sym_shape_speed(s), vmax = as_max_speed(s);
    ok(fabs(vn - vw) <= 1e-12 * vmax + 4 * dv, "%s: wedge shape speed = network's (%.10g, %.10g; largest speed %.2g, v off symmetry by %.1e)",
       what, vw, vn, vmax, dv);
    as_set_symmetry(s, AS_SYM_NONE);
}

/* The largest difference between the wedge's forces (as_axial_forces)
 * and the network's on the wedge vertices, and in *big the size of the
 * terms they are differences of (the tensions and p R^2). With same, also
 * whether a second evaluation gives the same bits (nothing the kernel
 * leaves in its rows changes the next). */
static double wedge_force_error(as_shell *s, as_axial *a, double *big, int *same)
{
    int nw = s->nrings + 2;
    double *w = malloc(3 * nw * sizeof *w), *fw = malloc(3 * nw * sizeof *fw), *fw2 = malloc(3 * nw * sizeof *fw2);
    double *F = malloc(3 * (size_t)s->nv * sizeof *F), *ff = malloc(3 * nw * sizeof *ff);
    as_axial_pack(s, a, s->x, w);
    as_axial_forces(s, a, w, fw);
    as_eval_forces(s, s->x, F);
    as_axial_pack(s, a, F, ff);
    double err = 0;
    *big = fabs(s->pressure) * s->globe.R * s->globe.R;
    const double *ten = as_quantity(s, AS_Q_TENSION);
    for (int i = 0; i < s->ns; i++) *big = fmax(*big, fabs(ten[i]));
    for (int i = 0; i < 3 * nw; i++) err = fmax(err, fabs(fw[i] - ff[i]));
    if (same) {
        as_axial_forces(s, a, w, fw2);
        *same = memcmp(fw, fw2, 3 * nw * sizeof *fw) == 0;
    }
    free(w), free(fw), free(fw2), free(F), free(ff);
    return err;
}

/* The wedge's forces where its quadrilaterals' chunks (QCH = 16 a chunk,
 * read in place from the rows of slots, axial.c) begin, end and overrun:
 * ntheta - 2 = 1, 2, 15, 16, 17, 31, 32, 33 and 49 quadrilaterals a
 * meridian, with pressure of both signs and K by orbits, off the ground
 * state so that every term is non-zero. */
static void wedge_forces_by_size(void)
{
    static const int nts[] = {3, 4, 17, 18, 19, 33, 34, 35, 51}, nps[] = {4, 12, 28};
    static const double ps[] = {0.07, -0.04};
    for (size_t it = 0; it < sizeof nts / sizeof *nts; it++)
        for (size_t ip = 0; ip < sizeof nps / sizeof *nps; ip++)
            for (size_t ik = 0; ik < sizeof ps / sizeof *ps; ik++) {
                int nt = nts[it], np = nps[ip], same = 0;
                as_shell *s = test_globe(nt, np);
                s->pressure = ps[ik];
                for (int i = 0; i < s->ns; i++) s->K[i] = (i / np) % 3 == 1 ? 0.3 : 1;
                s->k_version++;
                as_run_stats st;
                as_fire(s, 1e-8, 300, &st);
                as_axial *a = as_axial_new(s);
                double big = 0, err = a ? wedge_force_error(s, a, &big, &same) : NAN;
                ok(a && isfinite(err) && err <= 1e-12 * big && same,
                   "%dx%d p = %g (%d quadrilaterals a meridian): wedge forces = network's (%.1e of %.2g), the same bits again",
                   nt, np, s->pressure, nt - 2, err, big);
                as_axial_free(a);
                as_free(s);
            }
}

/* Coincident vertices make a tangent NaN and its turns' chords NaN. The
 * wedge's turns and the network's give NaN for the same springs and the
 * same values elsewhere, whether or not a turn above 60 degrees (the
 * arcsine's other branch) is in the same pass, for both pole definitions
 * (and the reference's for the circle's): rings 0 and 1 put on each
 * other, ring 3 pulled in to the axis for the sharp turns. */
static void degenerate_turns(void)
{
    for (int v = 0; v < 4; v++) {
        int sharp = v & 1, ring = v >> 1;
        as_shell *s = test_globe(9, 12);
        int nphi = s->globe.nphi;
        s->dyn.pole = ring ? AS_POLE_RING : AS_POLE_CIRCLE;
        for (int k = 0; k < nphi; k++) {
            memcpy(s->x + 3 * (1 + nphi + k), s->x + 3 * (1 + k), 3 * sizeof(double));
            for (int c = 0; c < 2 && sharp; c++) s->x[3 * (1 + 3 * nphi + k) + c] *= 0.01;
        }
        as_touch_positions(s);
        int on = as_set_symmetry(s, AS_SYM_AXIAL) == AS_OK;
        const double *net = as_quantity(s, AS_Q_CURVATURE), *orb = on ? as_sym_quantity(s, AS_Q_CURVATURE) : NULL;
        double *ref = malloc(s->ns * sizeof *ref);
        if (!ring) as_curvature_ref(s, s->x, 1, ref);
        else memcpy(ref, net, s->ns * sizeof *ref);
        int nan = 0, agree = orb != NULL, big = 0;
        for (int i = 0; i < s->ns && orb; i++) {
            double w = orb[i / nphi];
            nan += isnan(net[i]);
            agree &= isnan(net[i]) == isnan(w) && isnan(net[i]) == isnan(ref[i]);
            if (!isnan(net[i])) agree &= fabs(net[i] - w) <= 1e-11 * fabs(net[i]) && fabs(net[i] - ref[i]) <= 1e-11 * fabs(net[i]);
            big |= !isnan(net[i]) && net[i] * s->globe.R > 3;
        }
        ok(agree && nan > 0 && big == sharp,
           "coincident rings%s, pole %s: NaN curvature on the same %d springs on the wedge and the network%s, the rest equal",
           sharp ? " and a sharp turn" : "", as_pole_name(s->dyn.pole), nan, ring ? "" : " and the reference");
        free(ref);
        as_set_symmetry(s, AS_SYM_NONE);
        as_free(s);
    }
}

int main(void)
{
    struct { double p; int pattern, drift; const char *what; } cases[] = {
        {0.1, 0, 0, "passive p = 0.1"}, {0.05, 1, 0, "softened rings p = 0.05"},
        {0.08, 2, 1, "K = 5 / 0.2 by orbits p = 0.08, fix_drift"}, {0, 0, 0, "ground state, p = 0"}};
    for (int c = 0; c < 4; c++) {
        as_shell *s = state(cases[c].p, cases[c].pattern, cases[c].drift);
        int ksym;
        double asym = as_symmetry_error(s, &ksym);
        as_axial *a = as_axial_new(s);
        double big, err = wedge_force_error(s, a, &big, NULL);
        ok(ksym && asym < 1e-12 && err <= 1e-12 * fmax(big, 1e-300), "%s: wedge forces = network forces (%.1e, terms of %.2g; asymmetry %.0e)",
           cases[c].what, err, big, asym);
        /* the same run on the wedge and on the network */
        as_sync_velocity(s); /* FIRE's full-step v to exp's half step, before the clone (which drops the mark) */
        as_shell *b = as_clone(s);
        b->dyn.fix_drift = s->dyn.fix_drift;
        for (int i = 0; i < 500; i++) as_step(s);
        int rc = as_axial_run(b, a, 500);
        double dx = 0;
        for (int i = 0; i < 3 * s->nv; i++) dx = fmax(dx, fabs(s->x[i] - b->x[i]));
        printf("# network run: asymmetry %.1e after 500 steps\n", as_symmetry_error(s, NULL));
        wedge_quantities(s, cases[c].what);
        ok(rc == AS_OK && dx < 1e-10 * s->globe.R && b->step == s->step && fabs(b->t - s->t) < 1e-12,
           "%s: 500 steps on the wedge = 500 on the network (largest difference %.1e)", cases[c].what, dx);
        as_free(b);
        as_axial_free(a);
        as_free(s);
    }
    wedge_forces_by_size();
    degenerate_turns();
    as_shell *s = test_globe(15, 28);
    as_axial *a = as_axial_new(s);
    s->dyn.integrator = AS_INT_DOPRI5;
    ok(as_axial_run(s, a, 1) == AS_EINVAL, "adaptive method refused: %s", s->err);
    as_axial_free(a);
    as_free(s);
    return tap_done();
}
