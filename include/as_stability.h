/*
 * Linear stability of a shell's current state (stability.c): the spectrum
 * of m u'' = -zeta u' + J u, J the Jacobian of the total force (springs
 * and the paper's pressure forces, which are not a gradient, so J is not
 * symmetric) with the K pattern frozen. Mass and friction are scalars, so
 * every eigenvalue lambda of J gives the two rates s of m s^2 + zeta s =
 * lambda; the larger, s = (-zeta + sqrt(zeta^2 + 4 m lambda)) / (2 m)
 * (principal root), is the one reported. Same conventions as activeshell.h.
 */
#ifndef AS_STABILITY_H
#define AS_STABILITY_H

#include "activeshell.h"

#ifdef __cplusplus
extern "C" { /* a C++ program links the C names */
#endif

enum as_stab_method {
    AS_STAB_AUTO = 0, /* block when the state is C_nphi symmetric, else full */
    AS_STAB_FULL,     /* the whole 3N x 3N matrix (LAPACK dgeev) */
    AS_STAB_BLOCK     /* one block per azimuthal number m (zgeev); symmetric states only */
};

typedef struct as_stability_def {
    int method;       /* enum as_stab_method (default AUTO) */
    double tol;       /* marginal springs: |q - threshold| <= tol |threshold| (default 1e-3;
                         absolute where the threshold is 0) */
    double sym_tol;   /* largest departure from C_nphi symmetry, relative to R, that the
                         block path accepts (default 1e-9) */
    int vector;       /* 1 (default): compute the most unstable displacement field */
} as_stability_def;
as_stability_def as_default_stability(void);

typedef struct as_stability {
    int method;        /* the path taken: AS_STAB_FULL or AS_STAB_BLOCK */
    int n;             /* 3 nv eigenvalues of J */
    double *lam_re, *lam_im; /* eigenvalues of J */
    double *rate_re, *rate_im; /* their larger rates s (time^-1) */
    int *m;            /* azimuthal number |m| of each (full path: the eigenvector's
                          strongest Fourier content) */
    unsigned char *rigid_mode; /* 1 for the 6 removed as rigid motions */
    int nm;            /* nphi/2 + 1 */
    double *mode_rate; /* largest Re s of each m = 0..nphi/2, rigid modes left out */
    double max_rate, max_rate_im; /* the largest Re s but the rigid modes, and its Im s */
    int mode;          /* its m */
    int rigid;         /* modes removed as rigid that are >= 99% rigid motion (6 expected) */
    double rigid_lambda; /* largest |lambda| among the removed */
    double *vector;    /* 3 nv: Re of the eigenvector of max_rate, largest vertex
                          displacement 1; NULL unless asked */
    int nmarginal;
    int *marginal;     /* spring ids (0-based) near a watch's threshold */
} as_stability;

/* Size limits: the full path's coordinates (two dense n^2 matrices: 576 MB
 * at the limit), the block path's eigenvectors of all blocks, in bytes. */
#define AS_STAB_MAX_FULL 6000
#define AS_STAB_MAX_BLOCK_BYTES 5e8
/* AS_OK; AS_EINVAL (block path on an asymmetric state, a network above the
 * size limits, bad options; message
 * in s->err); AS_ENOMEM; AS_EDIVERGED (non-finite state or LAPACK failure).
 * On success *out owns its arrays: as_stability_free. d may be NULL (the
 * defaults), as_stability_free(NULL) does nothing; any other NULL is
 * refused as activeshell.h's rule says (NULL). */
int as_stability_compute(as_shell *s, const as_stability_def *d, as_stability *out);
void as_stability_free(as_stability *r);

/* Dense Jacobian dF/dx at x (column-major, 3 nv x 3 nv: J[r + c 3nv] =
 * dF_r/dx_c), with the current K, l0, pressure and fix_drift setting. */
void as_jacobian(const as_shell *s, const double *x, double *J);
/* Largest departure from C_nphi symmetry of positions (relative to R),
 * and 1 if K and l0 are the same along every orbit of springs, else 0. */
double as_symmetry_error(const as_shell *s, int *k_symmetric);

#ifdef __cplusplus
}
#endif

#endif
