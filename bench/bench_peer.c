/* The peer side by side (issue 16 item 6; `make bench-peer`, not a test):
 * activeshell against LAMMPS (Debian's `lammps`, serial) on the same
 * network, swollen at p = 0.1 so the springs are stretched, kicked a little
 * (a fixed pseudo-random displacement), then run from rest without
 * pressure (LAMMPS has none). LAMMPS gets the exact cubic spring
 * (bond_style class2 with K2 = K3 = 0, K4 = K/4: F = -K (r - l0)^3). Time
 * per step: activeshell's exp (the paper's scheme, the default) and verlet
 * against fix nve + fix viscous, run alternately, best of 3 each. Agreement: activeshell's gjf against fix
 * langevin at T = 0 with gjf vfull and damp = m / zeta, 1000 steps.
 * usage: bench_peer [--quick] [LMP]   (LMP: the LAMMPS binary, default lmp;
 * BENCH_PEER_KEEP=1 keeps the LAMMPS files) */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static as_shell *swollen(int ntheta, int nphi)
{
    as_globe_def d = as_default_globe();
    d.ntheta = ntheta, d.nphi = nphi;
    as_shell *s;
    char err[256];
    if (as_globe(&s, &d, err, sizeof err)) {
        fprintf(stderr, "bench_peer: %s\n", err);
        exit(1);
    }
    s->pressure = 0.1;
    s->dyn.dt = 1e-3;
    as_run_def r = {5.0, 0, 0};
    as_run(s, &r, NULL);
    /* a fine network swells little in t = 5: a fixed pseudo-random kick of
     * a tenth of the mean rest length stretches every size, so that the
     * trajectories' check has motion to compare */
    double l0 = 0;
    for (int i = 0; i < s->ns; i++) l0 += s->l0[i] / s->ns;
    unsigned seed = 12345;
    for (int i = 0; i < 3 * s->nv; i++) {
        seed = seed * 1103515245u + 12345u;
        s->x[i] += 0.1 * l0 * (((seed >> 8) & 0xffff) / 65536.0 - 0.5);
    }
    /* from rest, without pressure, with GJF: what LAMMPS can run */
    s->pressure = 0;
    memset(s->v, 0, 3 * (size_t)s->nv * sizeof(double));
    as_set_integrator(s, AS_INT_GJF);
    as_touch_positions(s);
    return s;
}

/* The network as a LAMMPS data file (atom_style bond); one bond type per
 * distinct (K, l0). */
static void write_data(const as_shell *s, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        perror(path);
        exit(1);
    }
    int *type = malloc(s->ns * sizeof *type), ntypes = 0;
    double (*coef)[2] = malloc(s->ns * sizeof *coef);
    for (int i = 0; i < s->ns; i++) {
        int t = 0;
        while (t < ntypes && !(coef[t][0] == s->K[i] && coef[t][1] == s->l0[i])) t++;
        if (t == ntypes) coef[ntypes][0] = s->K[i], coef[ntypes][1] = s->l0[i], ntypes++;
        type[i] = t + 1;
    }
    double lo = 0;
    for (int i = 0; i < 3 * s->nv; i++) lo = fmax(lo, fabs(s->x[i]));
    lo = lo + 5;
    fprintf(f, "LAMMPS data file: activeshell globe %dx%d, swollen at p = 0.1\n\n", s->globe.ntheta, s->globe.nphi);
    fprintf(f, "%d atoms\n%d bonds\n1 atom types\n%d bond types\n\n", s->nv, s->ns, ntypes);
    for (int c = 0; c < 3; c++) fprintf(f, "%g %g %clo %chi\n", -lo, lo, "xyz"[c], "xyz"[c]);
    fprintf(f, "\nMasses\n\n1 %.17g\n\nBond Coeffs # class2\n\n", s->dyn.m);
    for (int t = 0; t < ntypes; t++) fprintf(f, "%d %.17g 0 0 %.17g\n", t + 1, coef[t][1], coef[t][0] / 4);
    fprintf(f, "\nAtoms # bond\n\n");
    for (int i = 0; i < s->nv; i++)
        fprintf(f, "%d 1 1 %.17g %.17g %.17g\n", i + 1, s->x[3 * i], s->x[3 * i + 1], s->x[3 * i + 2]);
    fprintf(f, "\nVelocities\n\n");
    for (int i = 0; i < s->nv; i++)
        fprintf(f, "%d %.17g %.17g %.17g\n", i + 1, s->v[3 * i], s->v[3 * i + 1], s->v[3 * i + 2]);
    fprintf(f, "\nBonds\n\n");
    for (int i = 0; i < s->ns; i++) fprintf(f, "%d %d %d %d\n", i + 1, type[i], s->sa[i] + 1, s->sb[i] + 1);
    fclose(f);
    free(type), free(coef);
}

/* timing (gjf = 0): fix nve + fix viscous zeta, LAMMPS's cheapest damped
 * dynamics, against activeshell's verlet (the same scheme: velocity
 * Verlet, friction as a force); check (gjf = 1): fix langevin at T = 0 with
 * gjf vfull, damp = m / zeta, against activeshell's gjf, with the final
 * positions written for comparison. */
static void write_input(const as_shell *s, const char *path, const char *data, int gjf, long steps)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        perror(path);
        exit(1);
    }
    fprintf(f, "units lj\natom_style bond\nboundary f f f\nbond_style class2\nread_data %s\n", data);
    /* no pair forces; no atom sorting (the springs never change partners) */
    fprintf(f, "pair_style none\natom_modify sort 0 0.0\n");
    fprintf(f, "comm_modify cutoff 0.2\ntimestep %.17g\n", s->dyn.dt);
    if (gjf) /* LAMMPS wants the langevin gjf fix before fix nve */
        fprintf(f, "fix 1 all langevin 0.0 0.0 %.17g 12345 gjf vfull\nfix 2 all nve\n", s->dyn.m / s->dyn.zeta);
    else
        fprintf(f, "fix 1 all nve\nfix 2 all viscous %.17g\n", s->dyn.zeta);
    fprintf(f, "thermo %ld\nrun %ld\n", steps, steps);
    if (gjf) fprintf(f, "write_dump all custom final.dump id x y z modify sort id format float %%.17g\n");
    fclose(f);
}

/* LAMMPS's own loop time (its log's "Loop time of T on 1 procs for N
 * steps"), microseconds per step; the final positions into x. */
static double run_lammps(const char *lmp, const char *dir, int nv, long steps, double *x)
{
    char cmd[1024], path[512], line[512];
    snprintf(cmd, sizeof cmd, "cd %s && %s -in in.lmp -log log.lmp -screen none > out.txt 2>&1", dir, lmp);
    if (system(cmd) != 0) {
        fprintf(stderr, "bench_peer: LAMMPS failed: %s (see %s/out.txt, log.lmp)\n", cmd, dir);
        exit(1);
    }
    snprintf(path, sizeof path, "%s/log.lmp", dir);
    FILE *f = fopen(path, "r");
    double t = -1;
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, "Loop time of ", 13)) t = atof(line + 13);
    if (f) fclose(f);
    if (t < 0) {
        fprintf(stderr, "bench_peer: no loop time in %s/log.lmp\n", dir);
        exit(1);
    }
    if (!x) return t / steps * 1e6;
    snprintf(path, sizeof path, "%s/final.dump", dir);
    f = fopen(path, "r");
    int got = 0;
    while (f && fgets(line, sizeof line, f)) {
        int id;
        double a, b, c;
        if (sscanf(line, "%d %lf %lf %lf", &id, &a, &b, &c) == 4 && id >= 1 && id <= nv)
            x[3 * (id - 1)] = a, x[3 * (id - 1) + 1] = b, x[3 * (id - 1) + 2] = c, got++;
    }
    if (f) fclose(f);
    if (got != nv) {
        fprintf(stderr, "bench_peer: could not read %d positions in %s/final.dump\n", nv, dir);
        exit(1);
    }
    return t / steps * 1e6;
}

int main(int argc, char **argv)
{
    int quick = argc > 1 && !strcmp(argv[1], "--quick");
    const char *lmp = argc > 1 + quick ? argv[1 + quick] : "lmp";
    int sizes[][2] = {{15, 28}, {60, 112}, {150, 280}};
    int nsizes = quick ? 1 : 3;
    char dir[] = "/tmp/bench_peer.XXXXXX";
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    /* serial LAMMPS, allowed as root (its MPI refuses otherwise) */
    setenv("OMP_NUM_THREADS", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    printf("# activeshell against LAMMPS (bond_style class2, K4 = K/4), p = 0, from a swollen state at rest;\n"
           "# us per step: activeshell exp (the paper's scheme, default) and verlet against fix nve + fix viscous,\n"
           "# alternately, best of 3 each\n"
           "# (LAMMPS's own loop time); agreement: 1000 steps of activeshell gjf against fix langevin T=0 gjf vfull\n"
           "# kernels: %s\n",
           as_kernels()->name);
    printf("%-9s %7s %6s | %9s %9s %9s | %7s %7s | %9s %9s %6s | %s\n", "network", "verts", "steps", "exp", "verlet",
           "LAMMPS", "/exp", "/verlet", "gjf |dx|", "moved", "", ">=5x");
    int bad = 0;
    for (int c = 0; c < nsizes; c++) {
        as_shell *s = swollen(sizes[c][0], sizes[c][1]);
        long steps = s->nv < 1000 ? 20000 : s->nv < 10000 ? 2000 : 400;
        char data[600], in[600];
        snprintf(data, sizeof data, "%s/data.lmp", dir);
        snprintf(in, sizeof in, "%s/in.lmp", dir);
        write_data(s, data);
        double *xl = malloc(3 * (size_t)s->nv * sizeof *xl), a = INFINITY, av = INFINITY, l = INFINITY, dx = 0;
        for (int rep = 0; rep < 3; rep++) {
            for (int k = 0; k < 2; k++) { /* the paper's scheme (the default), and verlet */
                as_shell *t = as_clone(s);
                as_set_integrator(t, k ? AS_INT_VERLET : AS_INT_EXP);
                as_run_def r = {INFINITY, steps, 0};
                as_run_stats st;
                as_run(t, &r, &st);
                double us = st.wall_s / steps * 1e6;
                if (k) av = fmin(av, us);
                else a = fmin(a, us);
                as_free(t);
            }
            write_input(s, in, "data.lmp", 0, steps);
            l = fmin(l, run_lammps(lmp, dir, s->nv, steps, NULL));
        }
        /* the trajectories: 1000 gjf steps on both sides */
        long check = 1000;
        as_shell *t = as_clone(s);
        as_run_def r = {INFINITY, check, 0};
        as_run(t, &r, NULL);
        write_input(s, in, "data.lmp", 1, check);
        run_lammps(lmp, dir, s->nv, check, xl);
        double moved = 0; /* how far the check run went, to judge dx against */
        for (int i = 0; i < 3 * s->nv; i++) dx = fmax(dx, fabs(t->x[i] - xl[i])), moved = fmax(moved, fabs(t->x[i] - s->x[i]));
        as_free(t);
        int agree = dx < 1e-9;
        bad |= !agree;
        /* issue 16's target: the paper's scheme at least 5x faster than LAMMPS at every size */
        printf("%3dx%-5d %7d %6ld | %9.2f %9.2f %9.2f | %6.2fx %6.2fx | %9.2g %9.2g %s | %s\n", sizes[c][0], sizes[c][1],
               s->nv, steps, a, av, l, l / a, l / av, dx, moved, agree ? "agree" : "DIFFER",
               l / a >= 5 ? "met" : "not met");
        free(xl);
        as_free(s);
    }
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (getenv("BENCH_PEER_KEEP")) printf("# files kept in %s\n", dir), *cmd = 0;
    if (*cmd && system(cmd)) return 1;
    return bad;
}
