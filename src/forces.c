/* Fast forces: cubic springs and the paper's hydrostatic forces on the
 * grid layout (grid.c), every loop at unit stride over a ring. They compute
 * what reference.c states plainly, in another order of summation. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <string.h>

#define R restrict
/* the loops below touch distinct rows; tell the vectoriser so */
#define EACH_K _Pragma("GCC ivdep") for

/* One force evaluation: the grid, and the poles kept apart. */
typedef struct pass {
    as_grid g;
    double ps[3], pn[3]; /* pole positions */
    double fs[3], fn[3]; /* pole forces */
} pass;

static void begin(as_shell *s, pass *P, const double *x)
{
    as_grid_map(s, &P->g);
    as_grid_pack(s, &P->g, x);
    memcpy(P->ps, x + 3 * s->south, sizeof P->ps);
    memcpy(P->pn, x + 3 * s->north, sizeof P->pn);
    memset(P->fs, 0, sizeof P->fs);
    memset(P->fn, 0, sizeof P->fn);
    memset(P->g.FX, 0, 3 * (size_t)P->g.nr * P->g.W * sizeof(double));
}

/* Spring force on the first end, for d = second - first: K (L - l0)^3 / L. */
static inline double spring_coef(double dx, double dy, double dz, double K, double l0)
{
    double L = sqrt(dx * dx + dy * dy + dz * dz), e = L - l0;
    return K * e * e * e / L;
}

/* Latitudinal springs of ring j: (j,k) -> (j,k+1). */
static void lat_springs(const as_shell *s, pass *P, int j)
{
    const as_grid *g = &P->g;
    int nphi = g->nphi;
    size_t o = (size_t)j * g->W;
    const double *R X = g->X + o, *R Y = g->Y + o, *R Z = g->Z + o;
    double *R FX = g->FX + o, *R FY = g->FY + o, *R FZ = g->FZ + o;
    const double *R K = s->K + (size_t)j * nphi, *R l0 = s->l0 + (size_t)j * nphi;
    double *R sx = g->tmp[0], *R sy = g->tmp[1], *R sz = g->tmp[2];
    EACH_K (int k = 0; k < nphi; k++) {
        double dx = X[k + 1] - X[k], dy = Y[k + 1] - Y[k], dz = Z[k + 1] - Z[k];
        double c = spring_coef(dx, dy, dz, K[k], l0[k]);
        sx[k] = c * dx, sy[k] = c * dy, sz[k] = c * dz;
    }
    /* vertex k is the first end of spring k and the second of spring k-1 */
    FX[0] += sx[0] - sx[nphi - 1], FY[0] += sy[0] - sy[nphi - 1], FZ[0] += sz[0] - sz[nphi - 1];
    EACH_K (int k = 1; k < nphi; k++) {
        FX[k] += sx[k] - sx[k - 1];
        FY[k] += sy[k] - sy[k - 1];
        FZ[k] += sz[k] - sz[k - 1];
    }
}

/* Springs between a pole and its ring. The force on the pole is
 * c (ring - pole) whichever end the pole is, and the ring gets minus it. */
static void polar_springs(const as_shell *s, pass *P, int row, const double *pole, double *fpole, size_t sbase)
{
    const as_grid *g = &P->g;
    int nphi = g->nphi;
    size_t o = (size_t)row * g->W;
    const double *R X = g->X + o, *R Y = g->Y + o, *R Z = g->Z + o;
    double *R FX = g->FX + o, *R FY = g->FY + o, *R FZ = g->FZ + o;
    const double *R K = s->K + sbase, *R l0 = s->l0 + sbase;
    double px = pole[0], py = pole[1], pz = pole[2], ax = 0, ay = 0, az = 0;
    EACH_K (int k = 0; k < nphi; k++) {
        double dx = X[k] - px, dy = Y[k] - py, dz = Z[k] - pz; /* pole -> ring */
        double c = spring_coef(dx, dy, dz, K[k], l0[k]);
        double fx = c * dx, fy = c * dy, fz = c * dz; /* on the pole, towards the ring */
        FX[k] -= fx, FY[k] -= fy, FZ[k] -= fz;
        ax += fx, ay += fy, az += fz;
    }
    fpole[0] += ax, fpole[1] += ay, fpole[2] += az;
}

/* Longitudinal springs between rings i-1 and i. */
static void long_springs(const as_shell *s, pass *P, int i, size_t sbase)
{
    const as_grid *g = &P->g;
    size_t o0 = (size_t)(i - 1) * g->W, o1 = (size_t)i * g->W;
    const double *R X0 = g->X + o0, *R Y0 = g->Y + o0, *R Z0 = g->Z + o0;
    const double *R X1 = g->X + o1, *R Y1 = g->Y + o1, *R Z1 = g->Z + o1;
    double *R FX0 = g->FX + o0, *R FY0 = g->FY + o0, *R FZ0 = g->FZ + o0;
    double *R FX1 = g->FX + o1, *R FY1 = g->FY + o1, *R FZ1 = g->FZ + o1;
    const double *R K = s->K + sbase, *R l0 = s->l0 + sbase;
    EACH_K (int k = 0; k < g->nphi; k++) {
        double dx = X1[k] - X0[k], dy = Y1[k] - Y0[k], dz = Z1[k] - Z0[k];
        double c = spring_coef(dx, dy, dz, K[k], l0[k]);
        FX0[k] += c * dx, FY0[k] += c * dy, FZ0[k] += c * dz;
        FX1[k] -= c * dx, FY1[k] -= c * dy, FZ1[k] -= c * dz;
    }
}

static void springs(const as_shell *s, pass *P)
{
    int nr = P->g.nr, nphi = P->g.nphi;
    size_t nlat = (size_t)nr * nphi;
    for (int j = 0; j < nr; j++) lat_springs(s, P, j);
    polar_springs(s, P, 0, P->ps, P->fs, nlat);
    for (int i = 1; i < nr; i++) long_springs(s, P, i, nlat + (size_t)i * nphi);
    polar_springs(s, P, nr - 1, P->pn, P->fn, nlat + (size_t)nr * nphi);
}

/* Spring forces from the unit tangents and lengths that the curvature pass
 * left in the grid: on the first end K (L - l0)^3 t, no square root. */
static void springs_from_tangents(const as_shell *s, pass *P)
{
    const as_grid *g = &P->g;
    int nr = g->nr, nphi = g->nphi, W = g->W;
    double *R sx = g->tmp[0], *R sy = g->tmp[1], *R sz = g->tmp[2];
    for (int j = 0; j < nr; j++) {
        size_t o = (size_t)j * W;
        const double *R tx = g->rx + o, *R ty = g->ry + o, *R tz = g->rz + o, *R L = g->rL + o;
        const double *R K = s->K + (size_t)j * nphi, *R l0 = s->l0 + (size_t)j * nphi;
        double *R FX = g->FX + o, *R FY = g->FY + o, *R FZ = g->FZ + o;
        EACH_K (int k = 0; k < nphi; k++) {
            double e = L[k] - l0[k], c = K[k] * e * e * e;
            sx[k] = c * tx[k], sy[k] = c * ty[k], sz[k] = c * tz[k];
        }
        FX[0] += sx[0] - sx[nphi - 1], FY[0] += sy[0] - sy[nphi - 1], FZ[0] += sz[0] - sz[nphi - 1];
        EACH_K (int k = 1; k < nphi; k++) {
            FX[k] += sx[k] - sx[k - 1];
            FY[k] += sy[k] - sy[k - 1];
            FZ[k] += sz[k] - sz[k - 1];
        }
    }
    size_t nlat = (size_t)nr * nphi;
    for (int i = 0; i < s->globe.ntheta; i++) {
        size_t o = (size_t)i * nphi;
        const double *R ux = g->ux + o, *R uy = g->uy + o, *R uz = g->uz + o, *R L = g->uL + o;
        const double *R K = s->K + nlat + o, *R l0 = s->l0 + nlat + o;
        EACH_K (int k = 0; k < nphi; k++) {
            double e = L[k] - l0[k], c = K[k] * e * e * e;
            sx[k] = c * ux[k], sy[k] = c * uy[k], sz[k] = c * uz[k]; /* on the lower end */
        }
        if (i > 0) { /* lower end: ring i-1 */
            size_t r = (size_t)(i - 1) * W;
            double *R FX = g->FX + r, *R FY = g->FY + r, *R FZ = g->FZ + r;
            EACH_K (int k = 0; k < nphi; k++) FX[k] += sx[k], FY[k] += sy[k], FZ[k] += sz[k];
        } else {
            double ax = 0, ay = 0, az = 0;
            for (int k = 0; k < nphi; k++) ax += sx[k], ay += sy[k], az += sz[k];
            P->fs[0] += ax, P->fs[1] += ay, P->fs[2] += az;
        }
        if (i < nr) { /* upper end: ring i */
            size_t r = (size_t)i * W;
            double *R FX = g->FX + r, *R FY = g->FY + r, *R FZ = g->FZ + r;
            EACH_K (int k = 0; k < nphi; k++) FX[k] -= sx[k], FY[k] -= sy[k], FZ[k] -= sz[k];
        } else {
            double ax = 0, ay = 0, az = 0;
            for (int k = 0; k < nphi; k++) ax += sx[k], ay += sy[k], az += sz[k];
            P->fn[0] -= ax, P->fn[1] -= ay, P->fn[2] -= az;
        }
    }
}

/* Quadrilaterals between rings j and j+1. With m the centre and primes
 * measured from it, the virtual triangle (a, b, m) has area vector
 * (b - a) x (m - a) / 2 = a' x b' / 2, and goes to a and b. */
static void quads(pass *P, int j, double hp)
{
    const as_grid *g = &P->g;
    int nphi = g->nphi;
    size_t o0 = (size_t)j * g->W, o1 = (size_t)(j + 1) * g->W;
    const double *R X0 = g->X + o0, *R Y0 = g->Y + o0, *R Z0 = g->Z + o0;
    const double *R X1 = g->X + o1, *R Y1 = g->Y + o1, *R Z1 = g->Z + o1;
    double *R FX0 = g->FX + o0, *R FY0 = g->FY + o0, *R FZ0 = g->FZ + o0;
    double *R FX1 = g->FX + o1, *R FY1 = g->FY + o1, *R FZ1 = g->FZ + o1;
    double *R bx = g->tmp[0], *R by = g->tmp[1], *R bz = g->tmp[2];
    double *R cx = g->tmp[3], *R cy = g->tmp[4], *R cz = g->tmp[5];
    EACH_K (int k = 0; k < nphi; k++) {
        /* a = (j,k), b = (j,k+1), c = (j+1,k+1), d = (j+1,k) */
        double mx = 0.25 * (X0[k] + X0[k + 1] + X1[k + 1] + X1[k]);
        double my = 0.25 * (Y0[k] + Y0[k + 1] + Y1[k + 1] + Y1[k]);
        double mz = 0.25 * (Z0[k] + Z0[k + 1] + Z1[k + 1] + Z1[k]);
        double ax = X0[k] - mx, ay = Y0[k] - my, az = Z0[k] - mz;
        double Bx = X0[k + 1] - mx, By = Y0[k + 1] - my, Bz = Z0[k + 1] - mz;
        double Cx = X1[k + 1] - mx, Cy = Y1[k + 1] - my, Cz = Z1[k + 1] - mz;
        double dx = X1[k] - mx, dy = Y1[k] - my, dz = Z1[k] - mz;
        double abx = ay * Bz - az * By, aby = az * Bx - ax * Bz, abz = ax * By - ay * Bx;
        double bcx = By * Cz - Bz * Cy, bcy = Bz * Cx - Bx * Cz, bcz = Bx * Cy - By * Cx;
        double cdx = Cy * dz - Cz * dy, cdy = Cz * dx - Cx * dz, cdz = Cx * dy - Cy * dx;
        double dax = dy * az - dz * ay, day = dz * ax - dx * az, daz = dx * ay - dy * ax;
        FX0[k] += hp * (abx + dax), FY0[k] += hp * (aby + day), FZ0[k] += hp * (abz + daz);
        FX1[k] += hp * (cdx + dax), FY1[k] += hp * (cdy + day), FZ1[k] += hp * (cdz + daz);
        bx[k] = hp * (abx + bcx), by[k] = hp * (aby + bcy), bz[k] = hp * (abz + bcz);
        cx[k] = hp * (bcx + cdx), cy[k] = hp * (bcy + cdy), cz[k] = hp * (bcz + cdz);
    }
    /* b and c of quad k are the vertices k+1 */
    FX0[0] += bx[nphi - 1], FY0[0] += by[nphi - 1], FZ0[0] += bz[nphi - 1];
    FX1[0] += cx[nphi - 1], FY1[0] += cy[nphi - 1], FZ1[0] += cz[nphi - 1];
    EACH_K (int k = 1; k < nphi; k++) {
        FX0[k] += bx[k - 1], FY0[k] += by[k - 1], FZ0[k] += bz[k - 1];
        FX1[k] += cx[k - 1], FY1[k] += cy[k - 1], FZ1[k] += cz[k - 1];
    }
}

/* Polar triangles (pole, (row,k), (row,k+1)), oriented by sign; the full
 * area vector goes to all three vertices. */
static void polar_tris(pass *P, int row, const double *pole, double *fpole, double hp)
{
    const as_grid *g = &P->g;
    int nphi = g->nphi;
    size_t o = (size_t)row * g->W;
    const double *R X = g->X + o, *R Y = g->Y + o, *R Z = g->Z + o;
    double *R FX = g->FX + o, *R FY = g->FY + o, *R FZ = g->FZ + o;
    double *R nx = g->tmp[0], *R ny = g->tmp[1], *R nz = g->tmp[2];
    double px = pole[0], py = pole[1], pz = pole[2], sx = 0, sy = 0, sz = 0;
    EACH_K (int k = 0; k < nphi; k++) {
        double ax = X[k] - px, ay = Y[k] - py, az = Z[k] - pz;
        double bx = X[k + 1] - px, by = Y[k + 1] - py, bz = Z[k + 1] - pz;
        double cx = hp * (ay * bz - az * by), cy = hp * (az * bx - ax * bz), cz = hp * (ax * by - ay * bx);
        nx[k] = cx, ny[k] = cy, nz[k] = cz;
        FX[k] += cx, FY[k] += cy, FZ[k] += cz;
        sx += cx, sy += cy, sz += cz;
    }
    FX[0] += nx[nphi - 1], FY[0] += ny[nphi - 1], FZ[0] += nz[nphi - 1];
    EACH_K (int k = 1; k < nphi; k++) FX[k] += nx[k - 1], FY[k] += ny[k - 1], FZ[k] += nz[k - 1];
    fpole[0] += sx, fpole[1] += sy, fpole[2] += sz;
}

static void pressure(const as_shell *s, pass *P, double p)
{
    double hp = 0.5 * p;
    for (int j = 0; j + 1 < P->g.nr; j++) quads(P, j, hp);
    polar_tris(P, 0, P->ps, P->fs, hp * s->pole_sign[0]);
    polar_tris(P, P->g.nr - 1, P->pn, P->fn, hp * s->pole_sign[1]);
}

/* Adds the grid's forces to f. */
static void finish(as_shell *s, pass *P, double *f)
{
    double *tmp = s->scratch + 30 * (size_t)s->nv; /* clear of the integrators' use */
    as_grid_unpack_forces(s, &P->g, P->fs, P->fn, tmp);
    for (int i = 0, n = 3 * s->nv; i < n; i++) f[i] += tmp[i];
}

void as_spring_forces(as_shell *s, const double *x, double *f)
{
    pass P;
    begin(s, &P, x);
    springs(s, &P);
    finish(s, &P, f);
}

void as_pressure_forces(as_shell *s, const double *x, double p, double *f)
{
    pass P;
    begin(s, &P, x);
    pressure(s, &P, p);
    finish(s, &P, f);
}

/* Total force, written (not added) into f. */
void as_eval_forces(as_shell *s, const double *x, double *f)
{
    pass P;
    begin(s, &P, x);
    springs(s, &P);
    if (s->pressure != 0) pressure(s, &P, s->pressure);
    as_grid_unpack_forces(s, &P.g, P.fs, P.fn, f);
    s->force_evals++;
}

void as_forces_and_curvature(as_shell *s, double *chi)
{
    pass P;
    begin(s, &P, s->x);
    as_grid_curvature(s, &P.g, s->x, s->dyn.exact_angle, chi);
    springs_from_tangents(s, &P);
    if (s->pressure != 0) pressure(s, &P, s->pressure);
    as_grid_unpack_forces(s, &P.g, P.fs, P.fn, s->f);
    s->force_evals++;
    as_forces_stamp(s);
}

void as_forces(as_shell *s)
{
    if (as_forces_current(s)) return;
    as_eval_forces(s, s->x, s->f);
    as_forces_stamp(s);
}
