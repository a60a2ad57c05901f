/* Linear stability of the current state (include/as_stability.h): the
 * analytic Jacobian of the total force, and its spectrum either from the
 * whole matrix or block by block over the azimuthal Fourier modes of a
 * C_nphi-symmetric state.
 *
 * Blocks. Rotation T by alpha = 2 pi / nphi about z maps vertex (j, k) to
 * (j, k+1) and commutes with J on a symmetric state. The fields
 * u_(j,k) = e^{i m k alpha} e_c(k) / sqrt(nphi), e_c(k) the radial,
 * azimuthal and axial unit vectors of meridian k, are orthonormal and
 * span, with the poles' share, the subspace of T-eigenvalue e^{-i m alpha}.
 * A pole is fixed by T, so only its z (m = 0) and its x +- i y (m = +-1)
 * belong to a mode. B_m = V_m^H J V_m is then 3 nrings (+2 for m = 0, 1)
 * square, B_{-m} its conjugate, and by the symmetry one row vertex per
 * ring (meridian 0) gives all of B_m. */
#include "as_stability.h"
#include "internal.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* LAPACK (Fortran): the trailing lengths are gfortran's hidden string lengths. */
void dgeev_(const char *jobvl, const char *jobvr, const int *n, double *a, const int *lda, double *wr, double *wi,
            double *vl, const int *ldvl, double *vr, const int *ldvr, double *work, const int *lwork, int *info,
            size_t, size_t);
void zgeev_(const char *jobvl, const char *jobvr, const int *n, double complex *a, const int *lda, double complex *w,
            double complex *vl, const int *ldvl, double complex *vr, const int *ldvr, double complex *work,
            const int *lwork, double *rwork, int *info, size_t, size_t);

as_stability_def as_default_stability(void)
{
    as_stability_def d = {AS_STAB_AUTO, 1e-3, 1e-9, 1};
    return d;
}

/* One 3x3 block of J: b[3 i + j] = dF_(r,i) / dx_(c,j). */
typedef struct jblock {
    int r, c;
    double b[9];
} jblock;

typedef struct jlist {
    jblock *v;
    size_t n, cap;
} jlist;

static jblock *push(jlist *L, int r, int c)
{
    if (L->n == L->cap) {
        size_t cap = L->cap ? 2 * L->cap : 1024;
        jblock *v = realloc(L->v, cap * sizeof *v);
        if (!v) return NULL;
        L->v = v, L->cap = cap;
    }
    jblock *b = L->v + L->n++;
    b->r = r, b->c = c;
    return b;
}

/* [w]x scaled by h: the matrix of h w x (.) */
static void cross_mat(const double *w, double h, double *m)
{
    m[0] = 0, m[1] = -h * w[2], m[2] = h * w[1];
    m[3] = h * w[2], m[4] = 0, m[5] = -h * w[0];
    m[6] = -h * w[1], m[7] = h * w[0], m[8] = 0;
}

static int add_block(jlist *L, int r, int c, const double *m, double sign)
{
    jblock *b = push(L, r, c);
    if (!b) return -1;
    for (int i = 0; i < 9; i++) b->b[i] = sign * m[i];
    return 0;
}

/* Springs: f_a = -K e^3 n, n = (x_a - x_b)/L, e = L - l0, whose derivative
 * in x_a is -H with H = K (3 e^2 n n^T + e^3/L (I - n n^T)). */
static int spring_blocks(const as_shell *s, const double *x, jlist *L)
{
    for (int i = 0; i < s->ns; i++) {
        int a = s->sa[i], b = s->sb[i];
        double d[3] = {x[3 * a] - x[3 * b], x[3 * a + 1] - x[3 * b + 1], x[3 * a + 2] - x[3 * b + 2]};
        double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), e = len - s->l0[i];
        double n[3] = {d[0] / len, d[1] / len, d[2] / len}, H[9];
        double c1 = s->K[i] * 3 * e * e, c2 = s->K[i] * e * e * e / len;
        for (int p = 0; p < 3; p++)
            for (int q = 0; q < 3; q++) H[3 * p + q] = (c1 - c2) * n[p] * n[q] + (p == q ? c2 : 0);
        if (add_block(L, a, a, H, -1) || add_block(L, a, b, H, 1) || add_block(L, b, a, H, 1) ||
            add_block(L, b, b, H, -1))
            return -1;
    }
    return 0;
}

static void sub3(const double *a, const double *b, double *o)
{
    o[0] = a[0] - b[0], o[1] = a[1] - b[1], o[2] = a[2] - b[2];
}

/* Pressure: a triangle's area vector n = (b - a) x (c - a) / 2 has
 * dn/da = [c - b]x / 2, dn/db = [a - c]x / 2, dn/dc = [b - a]x / 2. A polar
 * triangle gives p n to its three vertices; a virtual triangle (quad edge
 * a b, quad centre m) to a and b, and m moves with each corner by 1/4. */
static int pressure_blocks(const as_shell *s, const double *x, double p, jlist *L)
{
    if (p == 0) return 0;
    double hp = 0.5 * p, w[3], D[3][9];
    for (int t = 0; t < s->ntri; t++) {
        const int *v = s->tri + 3 * t;
        for (int k = 0; k < 3; k++) {
            sub3(x + 3 * v[(k + 2) % 3], x + 3 * v[(k + 1) % 3], w); /* the other two, in order */
            cross_mat(w, hp, D[k]);
        }
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                if (add_block(L, v[r], v[c], D[c], 1)) return -1;
    }
    for (int qi = 0; qi < s->nquad; qi++) {
        const int *q = s->quad + 4 * qi;
        double m[3];
        for (int k = 0; k < 3; k++)
            m[k] = 0.25 * (x[3 * q[0] + k] + x[3 * q[1] + k] + x[3 * q[2] + k] + x[3 * q[3] + k]);
        for (int e = 0; e < 4; e++) {
            int a = q[e], b = q[(e + 1) & 3];
            double Da[9], Db[9], Dm[9], G[9];
            sub3(m, x + 3 * b, w), cross_mat(w, hp, Da);
            sub3(x + 3 * a, m, w), cross_mat(w, hp, Db);
            sub3(x + 3 * b, x + 3 * a, w), cross_mat(w, 0.25 * hp, Dm);
            for (int i = 0; i < 4; i++) {
                int c = q[i];
                for (int k = 0; k < 9; k++) G[k] = Dm[k] + (c == a ? Da[k] : 0) + (c == b ? Db[k] : 0);
                if (add_block(L, a, c, G, 1) || add_block(L, b, c, G, 1)) return -1;
            }
        }
    }
    return 0;
}

static int build_blocks(const as_shell *s, const double *x, jlist *L)
{
    L->v = NULL, L->n = L->cap = 0;
    if (spring_blocks(s, x, L) || pressure_blocks(s, x, s->pressure, L)) {
        free(L->v);
        L->v = NULL;
        return -1;
    }
    return 0;
}

/* fix_drift subtracts the mean force: column sums of J, per column vertex. */
static double *column_sums(const as_shell *s, const jlist *L)
{
    double *S = calloc(9 * (size_t)s->nv, sizeof *S);
    if (!S) return NULL;
    for (size_t i = 0; i < L->n; i++)
        for (int k = 0; k < 9; k++) S[9 * (size_t)L->v[i].c + k] += L->v[i].b[k];
    return S;
}

void as_jacobian(const as_shell *s, const double *x, double *J)
{
    AS_NEED(s, NULL, NULL, 0, );
    size_t n = 3 * (size_t)s->nv;
    if (!x && J) /* the matrix to fill is NaN (activeshell.h, NULL) */
        for (size_t i = 0; i < n * n; i++) J[i] = NAN;
    AS_NEED(x, NULL, NULL, 0, );
    AS_NEED(J, NULL, NULL, 0, );
    memset(J, 0, n * n * sizeof *J);
    jlist L;
    if (build_blocks(s, x, &L)) return; /* out of memory: J stays 0 */
    for (size_t i = 0; i < L.n; i++) {
        const jblock *b = L.v + i;
        for (int p = 0; p < 3; p++)
            for (int q = 0; q < 3; q++) J[(3 * (size_t)b->r + p) + (3 * (size_t)b->c + q) * n] += b->b[3 * p + q];
    }
    if (s->dyn.fix_drift) {
        double *S = column_sums(s, &L);
        if (S) {
            for (int c = 0; c < s->nv; c++)
                for (int r = 0; r < s->nv; r++)
                    for (int p = 0; p < 3; p++)
                        for (int q = 0; q < 3; q++)
                            J[(3 * (size_t)r + p) + (3 * (size_t)c + q) * n] -= S[9 * (size_t)c + 3 * p + q] / s->nv;
        }
        free(S);
    }
    free(L.v);
}

static inline int vid(const as_shell *s, int j, int k)
{
    return 1 + j * s->globe.nphi + k;
}

double as_symmetry_error(const as_shell *s, int *k_symmetric)
{
    if (!s && k_symmetric) *k_symmetric = 0;
    AS_NEED(s, NULL, NULL, 0, NAN);
    int nphi = s->globe.nphi;
    double alpha = 2 * M_PI / nphi, worst = 0;
    for (int j = 0; j < s->nrings; j++) {
        const double *p0 = s->x + 3 * vid(s, j, 0);
        for (int k = 1; k < nphi; k++) {
            double c = cos(k * alpha), sn = sin(k * alpha), *p = s->x + 3 * vid(s, j, k);
            double dx = p[0] - (c * p0[0] - sn * p0[1]), dy = p[1] - (sn * p0[0] + c * p0[1]), dz = p[2] - p0[2];
            double d = sqrt(dx * dx + dy * dy + dz * dz);
            worst = d > worst ? d : worst;
        }
    }
    for (int i = 0; i < 2; i++) {
        const double *p = s->x + 3 * (i ? s->north : s->south);
        double d = hypot(p[0], p[1]);
        worst = d > worst ? d : worst;
    }
    if (k_symmetric) {
        int sym = 1;
        /* lat springs ring by ring, long springs layer by layer: runs of nphi;
         * rest lengths were computed per spring, so equal to rounding */
        for (int i = 0; i < s->ns && sym; i += nphi)
            for (int k = 1; k < nphi; k++)
                sym &= s->K[i + k] == s->K[i] && fabs(s->l0[i + k] - s->l0[i]) <= 1e-12 * s->l0[i];
        *k_symmetric = sym;
    }
    return worst / s->globe.R;
}

/* The rigid motions, orthonormal: translations and rotations about the
 * centre of mass (6 vectors of 3 nv). */
static void rigid_basis(const as_shell *s, double *T)
{
    size_t n = 3 * (size_t)s->nv;
    double com[3] = {0, 0, 0};
    for (int i = 0; i < s->nv; i++)
        for (int c = 0; c < 3; c++) com[c] += s->x[3 * i + c] / s->nv;
    memset(T, 0, 6 * n * sizeof *T);
    for (int i = 0; i < s->nv; i++) {
        double r[3];
        sub3(s->x + 3 * i, com, r);
        for (int a = 0; a < 3; a++) {
            T[a * n + 3 * i + a] = 1;
            double w[3] = {0, 0, 0}, *t = T + (3 + a) * n + 3 * i;
            w[a] = 1;
            t[0] = w[1] * r[2] - w[2] * r[1], t[1] = w[2] * r[0] - w[0] * r[2], t[2] = w[0] * r[1] - w[1] * r[0];
        }
    }
    for (int a = 0; a < 6; a++) { /* Gram-Schmidt */
        double *ta = T + a * n;
        for (int b = 0; b < a; b++) {
            double d = 0, *tb = T + b * n;
            for (size_t i = 0; i < n; i++) d += ta[i] * tb[i];
            for (size_t i = 0; i < n; i++) ta[i] -= d * tb[i];
        }
        double nn = 0;
        for (size_t i = 0; i < n; i++) nn += ta[i] * ta[i];
        nn = nn > 0 ? 1 / sqrt(nn) : 0;
        for (size_t i = 0; i < n; i++) ta[i] *= nn;
    }
}

/* Share of the complex field u in the rigid motions. */
static double rigid_fraction(const double *T, size_t n, const double complex *u)
{
    double uu = 0, pp = 0;
    for (size_t i = 0; i < n; i++) uu += creal(u[i] * conj(u[i]));
    for (int a = 0; a < 6; a++) {
        double complex d = 0;
        for (size_t i = 0; i < n; i++) d += T[a * n + i] * u[i];
        pp += creal(d * conj(d));
    }
    return uu > 0 ? pp / uu : 0;
}

/* |m| whose Fourier content dominates the field u (local frame per meridian). */
static int dominant_m(const as_shell *s, const double complex *u, double *P)
{
    int nphi = s->globe.nphi, half = nphi / 2;
    double alpha = 2 * M_PI / nphi;
    for (int m = 0; m <= half; m++) P[m] = 0;
    for (int j = 0; j < s->nrings; j++)
        for (int c = 0; c < 3; c++)
            for (int m = 0; m < nphi; m++) {
                double complex a = 0;
                for (int k = 0; k < nphi; k++) {
                    const double complex *p = u + 3 * vid(s, j, k);
                    double ck = cos(k * alpha), sk = sin(k * alpha);
                    double complex q = c == 0 ? ck * p[0] + sk * p[1] : c == 1 ? -sk * p[0] + ck * p[1] : p[2];
                    a += q * cexp(-I * (double)m * k * alpha);
                }
                P[m <= half ? m : nphi - m] += creal(a * conj(a));
            }
    for (int i = 0; i < 2; i++) {
        const double complex *p = u + 3 * (i ? s->north : s->south);
        P[0] += creal(p[2] * conj(p[2]));
        P[1] += creal(p[0] * conj(p[0]) + p[1] * conj(p[1]));
    }
    int best = 0;
    for (int m = 1; m <= half; m++)
        if (P[m] > P[best]) best = m;
    return best;
}

/* s of m s^2 + zeta s = lambda with the larger real part. */
static double complex rate_of(const as_shell *s, double complex lam)
{
    double m = s->dyn.m, z = s->dyn.zeta;
    return (-z + csqrt(z * z + 4 * m * lam)) / (2 * m);
}

/* A real displacement field from a complex eigenvector: the phase that
 * makes its real part largest, scaled to a largest vertex displacement
 * of 1, sign fixed by the largest component. */
static void real_field(const as_shell *s, const double complex *u, double *out)
{
    size_t n = 3 * (size_t)s->nv;
    double complex q = 0;
    for (size_t i = 0; i < n; i++) q += u[i] * u[i];
    double complex ph = cexp(-0.5 * I * carg(q));
    double big = 0, comp = 0;
    for (size_t i = 0; i < n; i++) {
        out[i] = creal(ph * u[i]);
        if (fabs(out[i]) > fabs(comp)) comp = out[i];
    }
    for (int v = 0; v < s->nv; v++) {
        double *p = out + 3 * v, d = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        big = d > big ? d : big;
    }
    double sc = big > 0 ? (comp < 0 ? -1 : 1) / big : 0;
    for (size_t i = 0; i < n; i++) out[i] *= sc;
}

static int fail(as_shell *s, int rc, const char *msg)
{
    snprintf(s->err, sizeof s->err, "stability: %s", msg);
    return rc;
}

/* Rates of every eigenvalue, the largest rate of each m and the largest of
 * all but the rigid modes; returns the index of that one. */
static int summarise(as_shell *s, as_stability *r, const double *frac)
{
    int best = -1;
    for (int m = 0; m < r->nm; m++) r->mode_rate[m] = -INFINITY;
    for (int e = 0; e < r->n; e++) {
        double complex z = rate_of(s, r->lam_re[e] + I * r->lam_im[e]);
        r->rate_re[e] = creal(z), r->rate_im[e] = cimag(z);
        if (r->rigid_mode[e]) continue;
        if (r->rate_re[e] > r->mode_rate[r->m[e]]) r->mode_rate[r->m[e]] = r->rate_re[e];
        /* ties (conjugate pairs): the one with Im s >= 0 */
        if (best < 0 || r->rate_re[e] > r->rate_re[best] ||
            (r->rate_re[e] == r->rate_re[best] && r->rate_im[e] > r->rate_im[best]))
            best = e;
    }
    r->rigid = 0, r->rigid_lambda = 0;
    for (int e = 0; e < r->n; e++)
        if (r->rigid_mode[e]) {
            double a = hypot(r->lam_re[e], r->lam_im[e]);
            r->rigid += frac[e] >= 0.99;
            r->rigid_lambda = a > r->rigid_lambda ? a : r->rigid_lambda;
        }
    r->max_rate = best >= 0 ? r->rate_re[best] : NAN;
    r->max_rate_im = best >= 0 ? r->rate_im[best] : NAN;
    r->mode = best >= 0 ? r->m[best] : -1;
    return best;
}

/* Flags as rigid the k modes (among those with want[e]) of largest share. */
static void pick_rigid(as_stability *r, const double *frac, const unsigned char *want, int k)
{
    for (int i = 0; i < k; i++) {
        int best = -1;
        for (int e = 0; e < r->n; e++)
            if (want[e] && !r->rigid_mode[e] && (best < 0 || frac[e] > frac[best])) best = e;
        if (best >= 0) r->rigid_mode[best] = 1;
    }
}

/* LAPACK reports a NaN or an infinity in its matrix as an illegal argument
 * and ends the process (xerbla), exit 0: a finite state can still give
 * one (coinciding vertices, K or p near the largest double), so every
 * matrix is looked at before LAPACK sees it. */
static int all_finite(const double *a, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(a[i])) return 0;
    return 1;
}

static int not_finite(as_shell *s, const char *what)
{
    snprintf(s->err, sizeof s->err,
             "stability: the %s is not finite (NaN or infinity: coinciding vertices, or K, p or x near overflow)", what);
    return AS_EDIVERGED;
}

/* The whole matrix: dgeev with right eigenvectors, each labelled by its
 * dominant |m|; the 6 modes of largest rigid share are the rigid ones. */
static int full_path(as_shell *s, as_stability *r, const double *T, int want_vector)
{
    int n = 3 * s->nv, info = 0, lw = -1, rc = AS_OK;
    size_t nn = (size_t)n * n;
    double *J = malloc(nn * sizeof *J), *vr = malloc(nn * sizeof *vr), *work = NULL, q;
    double *frac = malloc((size_t)n * sizeof *frac), *P = malloc(((size_t)r->nm) * sizeof *P);
    unsigned char *all = malloc((size_t)n);
    double complex *u = malloc((size_t)n * sizeof *u);
    if (!J || !vr || !frac || !P || !u || !all) {
        rc = fail(s, AS_ENOMEM, "out of memory for the full matrix");
        goto done;
    }
    as_jacobian(s, s->x, J);
    if (!all_finite(J, nn)) {
        rc = not_finite(s, "Jacobian");
        goto done;
    }
    dgeev_("N", "V", &n, J, &n, r->lam_re, r->lam_im, NULL, &n, vr, &n, &q, &lw, &info, 1, 1);
    lw = info == 0 && q >= 1 ? (int)q : 4 * n;
    work = malloc((size_t)lw * sizeof *work);
    if (!work) {
        rc = fail(s, AS_ENOMEM, "out of memory for LAPACK's workspace");
        goto done;
    }
    dgeev_("N", "V", &n, J, &n, r->lam_re, r->lam_im, NULL, &n, vr, &n, work, &lw, &info, 1, 1);
    if (info != 0) {
        snprintf(s->err, sizeof s->err, "stability: dgeev failed (info %d)", info);
        rc = AS_EDIVERGED;
        goto done;
    }
    /* eigenvector e; a complex pair is stored as columns Re, Im at e, e + 1 */
    int *col = malloc((size_t)n * sizeof *col);
    if (!col) {
        rc = fail(s, AS_ENOMEM, "out of memory");
        goto done;
    }
    for (int e = 0; e < n; e++) {
        if (r->lam_im[e] > 0) col[e] = e, col[e + 1] = -(e + 1);
        else if (r->lam_im[e] == 0) col[e] = e;
    }
    for (int e = 0; e < n; e++) {
        all[e] = 1;
        if (col[e] < 0) { /* the conjugate of e - 1 */
            r->m[e] = r->m[e - 1], frac[e] = frac[e - 1];
            continue;
        }
        for (int i = 0; i < n; i++)
            u[i] = vr[i + (size_t)e * n] + (r->lam_im[e] != 0 ? I * vr[i + (size_t)(e + 1) * n] : 0);
        r->m[e] = dominant_m(s, u, P);
        frac[e] = rigid_fraction(T, (size_t)n, u);
    }
    pick_rigid(r, frac, all, 6);
    int best = summarise(s, r, frac);
    if (want_vector && best >= 0) {
        int e = col[best] < 0 ? best - 1 : best;
        double sg = col[best] < 0 ? -1 : 1;
        for (int i = 0; i < n; i++)
            u[i] = vr[i + (size_t)e * n] + (r->lam_im[best] != 0 ? sg * I * vr[i + (size_t)(e + 1) * n] : 0);
        r->vector = malloc((size_t)n * sizeof *r->vector);
        if (!r->vector) rc = fail(s, AS_ENOMEM, "out of memory for the vector");
        else real_field(s, u, r->vector);
    }
    free(col);
    r->method = AS_STAB_FULL;
done:
    free(J), free(vr), free(work), free(frac), free(P), free(u), free(all);
    return rc;
}

/* Basis field b of mode m, times coef, added to u (see the header comment):
 * b < 3 nrings is ring j = b / 3, component c = b % 3 (radial, azimuthal,
 * axial); then the south and the north pole (z for m = 0, x + i y for m = 1). */
static void basis_add(const as_shell *s, int m, int b, double complex coef, double complex *u)
{
    int nphi = s->globe.nphi, nr = s->nrings;
    double alpha = 2 * M_PI / nphi;
    if (b < 3 * nr) {
        int j = b / 3, c = b % 3;
        double complex a = coef / sqrt((double)nphi);
        for (int k = 0; k < nphi; k++) {
            double ck = cos(k * alpha), sk = sin(k * alpha);
            double complex w = a * cexp(I * (double)m * k * alpha), *p = u + 3 * vid(s, j, k);
            if (c == 0) p[0] += w * ck, p[1] += w * sk;
            else if (c == 1) p[0] -= w * sk, p[1] += w * ck;
            else p[2] += w;
        }
        return;
    }
    double complex *p = u + 3 * (b == 3 * nr ? s->south : s->north);
    if (m == 0) p[2] += coef;
    else p[0] += coef / sqrt(2.0), p[1] += I * coef / sqrt(2.0);
}

/* Block m's basis size. */
static int block_size(const as_shell *s, int m)
{
    return 3 * s->nrings + (m <= 1 ? 2 : 0);
}

/* Column b of block m into col: J applied to basis vector b (in v), with
 * fix_drift minus the field's mean force (S: column_sums), read on
 * meridian 0 and the poles (y, rows by slot) and scaled to the basis's
 * norm. v and y are workspaces of 3 nv and 3 (nrings + 2). */
static void block_column(const as_shell *s, const jlist *F, const int *slot, const double *S, int m, int b,
                         double complex *v, double complex *y, double complex *col)
{
    int nphi = s->globe.nphi, nr = s->nrings, nrows = nr + 2;
    memset(v, 0, 3 * (size_t)s->nv * sizeof *v);
    basis_add(s, m, b, 1, v);
    memset(y, 0, 3 * (size_t)nrows * sizeof *y);
    for (size_t i = 0; i < F->n; i++) {
        const jblock *jb = F->v + i;
        const double complex *vc = v + 3 * jb->c;
        double complex *yr = y + 3 * slot[jb->r];
        for (int p = 0; p < 3; p++)
            yr[p] += jb->b[3 * p] * vc[0] + jb->b[3 * p + 1] * vc[1] + jb->b[3 * p + 2] * vc[2];
    }
    if (S) { /* minus the mean force of the field */
        double complex mean[3] = {0, 0, 0};
        for (int c = 0; c < s->nv; c++)
            for (int p = 0; p < 3; p++)
                for (int k = 0; k < 3; k++) mean[p] += S[9 * (size_t)c + 3 * p + k] * v[3 * c + k] / s->nv;
        for (int i = 0; i < nrows; i++)
            for (int p = 0; p < 3; p++) y[3 * i + p] -= mean[p];
    }
    for (int j = 0; j < nr; j++)
        for (int c = 0; c < 3; c++) col[3 * j + c] = sqrt((double)nphi) * y[3 * j + c];
    for (int pl = 0; m <= 1 && pl < 2; pl++) {
        const double complex *yp = y + 3 * (nr + pl);
        col[3 * nr + pl] = m == 0 ? yp[2] : (yp[0] - I * yp[1]) / sqrt(2.0);
    }
}

/* Mode i of block m (column i of its eigenvectors V) as a field on the
 * whole network, into u (3 nv); conjugated for the block -m. */
static void block_mode_field(const as_shell *s, int m, const double complex *V, int i, int conjugate,
                             double complex *u)
{
    int nb = block_size(s, m), n = 3 * s->nv;
    memset(u, 0, (size_t)n * sizeof *u);
    for (int b = 0; b < nb; b++) basis_add(s, m, b, V[b + (size_t)i * nb], u);
    if (conjugate)
        for (int k = 0; k < n; k++) u[k] = conj(u[k]);
}

/* The e modes' rigid ones: two in m = 0 (z translation and rotation), two
 * in m = +1, and the conjugates of those in m = -1 (src: each mode's
 * block and signed column; want: a workspace of e). */
static void mark_rigid_blocks(as_stability *r, const double *frac, const int *src, unsigned char *want, int e)
{
    for (int k = 0; k < e; k++) want[k] = r->m[k] == 0;
    pick_rigid(r, frac, want, 2);
    for (int k = 0; k < e; k++) want[k] = r->m[k] == 1 && src[2 * k + 1] > 0;
    pick_rigid(r, frac, want, 2);
    for (int k = 0; k < e; k++)
        if (r->m[k] == 1 && src[2 * k + 1] < 0) /* the conjugates of the rigid m = 1 modes */
            for (int k2 = 0; k2 < e; k2++)
                if (r->rigid_mode[k2] && r->m[k2] == 1 && src[2 * k2 + 1] == -src[2 * k + 1]) r->rigid_mode[k] = 1;
}

/* One block per m = 0..nphi/2 from the rows of meridian 0 and the poles. */
static int block_path(as_shell *s, as_stability *r, const double *T, int want_vector)
{
    int nphi = s->globe.nphi, nr = s->nrings, half = nphi / 2, n = 3 * s->nv, rc = AS_OK;
    int nbmax = block_size(s, 0), nrows = nr + 2;
    jlist L, F = {0};
    if (build_blocks(s, s->x, &L)) return fail(s, AS_ENOMEM, "out of memory for the Jacobian");
    int *slot = malloc((size_t)s->nv * sizeof *slot);
    double *S = s->dyn.fix_drift ? column_sums(s, &L) : NULL;
    double complex *v = malloc((size_t)n * sizeof *v), *y = malloc(3 * (size_t)nrows * sizeof *y);
    double complex *B = malloc((size_t)nbmax * nbmax * sizeof *B), *w = malloc((size_t)nbmax * sizeof *w);
    /* every block's eigenvectors, kept for the rigid shares and the vector */
    double complex *vecs = malloc((size_t)(half + 1) * nbmax * nbmax * sizeof *vecs);
    int *src = malloc(2 * (size_t)n * sizeof *src); /* e -> (block, column), sign = conjugate */
    double *frac = calloc((size_t)n, sizeof *frac), *rwork = malloc(2 * (size_t)nbmax * sizeof *rwork);
    unsigned char *want = calloc((size_t)n, 1);
    double complex *work = NULL, *u = malloc((size_t)n * sizeof *u);
    int lw = -1, info = 0;
    if (!slot || (s->dyn.fix_drift && !S) || !v || !y || !B || !w || !vecs || !src || !frac || !rwork || !want || !u) {
        rc = fail(s, AS_ENOMEM, "out of memory for the blocks");
        goto done;
    }
    for (int i = 0; i < s->nv; i++) slot[i] = -1;
    for (int j = 0; j < nr; j++) slot[vid(s, j, 0)] = j;
    slot[s->south] = nr, slot[s->north] = nr + 1;
    for (size_t i = 0; i < L.n; i++)
        if (slot[L.v[i].r] >= 0) {
            jblock *b = push(&F, L.v[i].r, L.v[i].c);
            if (!b) {
                rc = fail(s, AS_ENOMEM, "out of memory for the blocks");
                goto done;
            }
            *b = L.v[i];
        }
    double complex q;
    zgeev_("N", "V", &nbmax, B, &nbmax, w, NULL, &nbmax, vecs, &nbmax, &q, &lw, rwork, &info, 1, 1);
    lw = info == 0 && creal(q) >= 1 ? (int)creal(q) : 4 * nbmax;
    work = malloc((size_t)lw * sizeof *work);
    if (!work) {
        rc = fail(s, AS_ENOMEM, "out of memory for LAPACK's workspace");
        goto done;
    }
    int e = 0;
    for (int m = 0; m <= half; m++) {
        int nb = block_size(s, m);
        double complex *V = vecs + (size_t)m * nbmax * nbmax;
        for (int b = 0; b < nb; b++) block_column(s, &F, slot, S, m, b, v, y, B + (size_t)b * nb);
        if (!all_finite((const double *)B, 2 * (size_t)nb * nb)) {
            char what[48];
            snprintf(what, sizeof what, "Jacobian's block m=%d", m);
            rc = not_finite(s, what);
            goto done;
        }
        zgeev_("N", "V", &nb, B, &nb, w, NULL, &nb, V, &nb, work, &lw, rwork, &info, 1, 1);
        if (info != 0) {
            snprintf(s->err, sizeof s->err, "stability: zgeev failed on block m=%d (info %d)", m, info);
            rc = AS_EDIVERGED;
            goto done;
        }
        int copies = m > 0 && m < half ? 2 : 1; /* B_{-m} = conj(B_m) */
        for (int c = 0; c < copies; c++)
            for (int i = 0; i < nb; i++, e++) {
                r->lam_re[e] = creal(w[i]), r->lam_im[e] = c ? -cimag(w[i]) : cimag(w[i]);
                r->m[e] = m;
                src[2 * e] = m, src[2 * e + 1] = c ? -(i + 1) : i + 1;
                if (m <= 1) { /* where the rigid motions live */
                    block_mode_field(s, m, V, i, c, u);
                    frac[e] = rigid_fraction(T, (size_t)n, u);
                }
            }
    }
    mark_rigid_blocks(r, frac, src, want, e);
    int best = summarise(s, r, frac);
    if (want_vector && best >= 0) {
        int m = src[2 * best], i = abs(src[2 * best + 1]) - 1;
        block_mode_field(s, m, vecs + (size_t)m * nbmax * nbmax, i, src[2 * best + 1] < 0, u);
        r->vector = malloc((size_t)n * sizeof *r->vector);
        if (!r->vector) rc = fail(s, AS_ENOMEM, "out of memory for the vector");
        else real_field(s, u, r->vector);
    }
    r->method = AS_STAB_BLOCK;
done:
    free(L.v), free(F.v), free(slot), free(S), free(v), free(y), free(B), free(w), free(vecs), free(src);
    free(frac), free(rwork), free(want), free(work), free(u);
    return rc;
}

/* Springs whose watched quantity lies within tol of a watch's threshold. */
static int find_marginal(as_shell *s, double tol, as_stability *r)
{
    unsigned char *hit = calloc((size_t)s->ns, 1);
    if (!hit) return -1;
    for (int w = 0, nw = as_watch_count(s); w < nw; w++) {
        const as_watch *wt = as_watch_at(s, w);
        const double *q = as_quantity(s, wt->quantity);
        double band = wt->threshold != 0 ? tol * fabs(wt->threshold) : tol;
        for (int i = 0; i < s->ns; i++)
            if (fabs(q[i] - wt->threshold) <= band) hit[i] = 1;
    }
    int n = 0;
    for (int i = 0; i < s->ns; i++) n += hit[i];
    r->marginal = malloc((size_t)(n ? n : 1) * sizeof *r->marginal);
    if (!r->marginal) {
        free(hit);
        return -1;
    }
    r->nmarginal = 0;
    for (int i = 0; i < s->ns; i++)
        if (hit[i]) r->marginal[r->nmarginal++] = i;
    free(hit);
    return 0;
}

void as_stability_free(as_stability *r)
{
    if (!r) return;
    free(r->lam_re), free(r->lam_im), free(r->rate_re), free(r->rate_im), free(r->m), free(r->rigid_mode);
    free(r->mode_rate), free(r->vector), free(r->marginal);
    memset(r, 0, sizeof *r);
}

int as_stability_compute(as_shell *s, const as_stability_def *def, as_stability *r)
{
    if (!s && r) memset(r, 0, sizeof *r);
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(r, s, NULL, 0, AS_EINVAL);
    as_stability_def d = def ? *def : as_default_stability();
    memset(r, 0, sizeof *r);
    if (d.method < AS_STAB_AUTO || d.method > AS_STAB_BLOCK) return fail(s, AS_EINVAL, "unknown method");
    if (!(d.tol >= 0) || !isfinite(d.tol)) return fail(s, AS_EINVAL, "tol must be a finite number >= 0");
    if (!(d.sym_tol >= 0) || !isfinite(d.sym_tol)) return fail(s, AS_EINVAL, "sym_tol must be a finite number >= 0");
    for (int i = 0; i < 3 * s->nv; i++)
        if (!isfinite(s->x[i])) return fail(s, AS_EDIVERGED, "the state is not finite");
    if (!(s->dyn.m > 0) || !(s->dyn.zeta >= 0)) return fail(s, AS_EINVAL, "needs m > 0 and zeta >= 0");
    int ksym;
    double asym = as_symmetry_error(s, &ksym);
    int sym = asym <= d.sym_tol && ksym;
    int method = d.method == AS_STAB_AUTO ? (sym ? AS_STAB_BLOCK : AS_STAB_FULL) : d.method;
    if (method == AS_STAB_BLOCK && !sym) {
        if (!ksym) return fail(s, AS_EINVAL, "method 'block' needs K and l0 equal along each ring and layer; use method='full'");
        snprintf(s->err, sizeof s->err,
                 "stability: method 'block' needs a C_nphi-symmetric state (departure %.3g of R > sym_tol %.3g); use method='full'",
                 asym, d.sym_tol);
        return AS_EINVAL;
    }
    int n = 3 * s->nv;
    /* dense matrices: the full path holds two of n^2, the block path every block's eigenvectors */
    double nb = 3.0 * s->nrings + 2, block_bytes = (s->globe.nphi / 2 + 1.0) * nb * nb * 16;
    if (method == AS_STAB_FULL && n > AS_STAB_MAX_FULL) {
        snprintf(s->err, sizeof s->err,
                 "stability: the full matrix of %d coordinates is too large (at most %d)%s", n, AS_STAB_MAX_FULL,
                 sym ? "; use method='block'" : "");
        return AS_EINVAL;
    }
    if (method == AS_STAB_BLOCK && block_bytes > AS_STAB_MAX_BLOCK_BYTES) {
        snprintf(s->err, sizeof s->err, "stability: the blocks of a %d x %d globe are too large (%.0f MB, at most %.0f)",
                 s->globe.ntheta, s->globe.nphi, block_bytes / 1e6, AS_STAB_MAX_BLOCK_BYTES / 1e6);
        return AS_EINVAL;
    }
    r->n = n;
    r->nm = s->globe.nphi / 2 + 1;
    r->lam_re = malloc((size_t)n * sizeof(double));
    r->lam_im = malloc((size_t)n * sizeof(double));
    r->rate_re = malloc((size_t)n * sizeof(double));
    r->rate_im = malloc((size_t)n * sizeof(double));
    r->m = malloc((size_t)n * sizeof(int));
    r->rigid_mode = calloc((size_t)n, 1);
    r->mode_rate = malloc((size_t)r->nm * sizeof(double));
    double *T = malloc(6 * (size_t)n * sizeof *T);
    int rc;
    if (!r->lam_re || !r->lam_im || !r->rate_re || !r->rate_im || !r->m || !r->rigid_mode || !r->mode_rate || !T)
        rc = fail(s, AS_ENOMEM, "out of memory");
    else {
        rigid_basis(s, T);
        rc = method == AS_STAB_BLOCK ? block_path(s, r, T, d.vector) : full_path(s, r, T, d.vector);
        if (rc == AS_OK && find_marginal(s, d.tol, r)) rc = fail(s, AS_ENOMEM, "out of memory");
    }
    free(T);
    if (rc != AS_OK) as_stability_free(r);
    return rc;
}
