/*
 * activeshell: a simulator of active elastic shells (Maji, Dasbiswas, Rabin,
 * "Shape Transitions in Network Model of Active Elastic Shells").
 *
 * Public C API. The core never prints and never longjmps: functions return
 * AS_OK or an error code and leave a message in as_shell.err. Units are the
 * paper's simulation units (length: the globe radius R = 9 is 9 units; time:
 * m = 1, zeta = 6; pressure: force per area).
 *
 * Indices in this API are 0-based; the Lua binding presents them 1-based.
 */
#ifndef ACTIVESHELL_H
#define ACTIVESHELL_H

#include <stddef.h>
#include <stdint.h>

#define AS_VERSION "0.1.0"

enum as_status {
    AS_OK = 0,
    AS_EINVAL,    /* bad argument value */
    AS_ENOMEM,    /* allocation failed */
    AS_EDIVERGED, /* non-finite or runaway state */
    AS_ECALLBACK, /* a hook reported an error (message in err) */
    AS_EIO        /* file could not be read or written */
};

/* Why a run stopped (as_run). */
enum as_stop {
    AS_STOP_NONE = 0,
    AS_STOP_STEADY,      /* absorbing state reached */
    AS_STOP_TMAX,        /* time limit */
    AS_STOP_STEPS,       /* step budget of as_run exhausted */
    AS_STOP_USER,        /* a hook asked to stop */
    AS_STOP_INTERRUPTED, /* as_shell.interrupt was set (SIGINT) */
    AS_STOP_DIVERGED,    /* non-finite or runaway state */
    AS_STOP_ERROR        /* a hook failed */
};

enum as_spring_kind { AS_LAT = 0, AS_LONG = 1 };

/* Integrators. AS_INT_EXP is the paper's scheme (supplement eq. 5, 6). */
enum as_integrator {
    AS_INT_EXP = 0, /* v(n+1/2) = v(n-1/2) e^{-z dt} + e^{-z dt/2} dt F/m */
    AS_INT_VERLET,  /* velocity Verlet, friction in the force (explicit) */
    AS_INT_EULER,   /* semi-implicit (symplectic) Euler */
    AS_INT_GJF,     /* Gronbech-Jensen & Farago (2013), zero temperature */
    AS_INT_RK4,     /* classic fourth-order Runge-Kutta */
    AS_INT_COUNT
};

/* Per-spring quantities that hooks and threshold watches can read. */
enum as_quantity {
    AS_Q_CURVATURE = 0, /* chi_i = (theta_i + theta_{i+1}) / (2 l_i) */
    AS_Q_LENGTH,        /* |d| */
    AS_Q_STRAIN,        /* (|d| - l0) / l0 */
    AS_Q_TENSION,       /* K (|d| - l0)^3 */
    AS_Q_COUNT
};

/* Hook points of the run loop. */
enum as_hook_point {
    AS_HOOK_BEFORE_FORCE = 0, /* before forces at r_n: protocols, rules */
    AS_HOOK_AFTER_STEP,       /* after r_{n+1}, t += dt: observers, stops */
    AS_HOOK_COUNT
};

/* What a hook returns. */
enum as_hook_result { AS_HOOK_CONTINUE = 0, AS_HOOK_STOP = 1, AS_HOOK_ERROR = -1 };

/* Geometry of the globe network. */
typedef struct as_globe_def {
    double R;   /* radius of the ground-state sphere (default 9) */
    int ntheta; /* intervals of theta: ntheta - 1 latitude rings (default 15) */
    int nphi;   /* meridians, even (default 28) */
} as_globe_def;
as_globe_def as_default_globe(void);

/* Dynamics parameters. */
typedef struct as_dynamics {
    double m;     /* vertex mass (default 1) */
    double zeta;  /* friction coefficient (default 6) */
    double dt;    /* time step (default 1e-3) */
    int integrator;
    int exact_angle; /* 1: theta = acos(t_a . t_b); 0 (paper): sqrt(2(1-cos)) */
} as_dynamics;

/* Steady state: the paper's absorbing state. The run is steady when the
 * largest vertex speed stayed below vtol and no spring switched for
 * `settle` time units. Checked every `check_every` steps. */
typedef struct as_steady_def {
    double vtol;
    double settle;
    int check_every;
} as_steady_def;
as_steady_def as_default_steady(void);

/* Triggers decide on which steps a hook fires; they compose. */
enum as_trigger_kind {
    AS_TRIG_ALWAYS = 0,
    AS_TRIG_EVERY,      /* every n steps, at steps with (step - phase) % n == 0 */
    AS_TRIG_PERIOD,     /* every dt_obs of time, first at t0 */
    AS_TRIG_AT,         /* once, on the first step with t >= t0 */
    AS_TRIG_AFTER,      /* every step with t >= t0 */
    AS_TRIG_BEFORE,     /* every step with t < t0 */
    AS_TRIG_PREDICATE,  /* a function decides */
    AS_TRIG_AND,
    AS_TRIG_OR,
    AS_TRIG_NOT
};
typedef struct as_shell as_shell;
typedef struct as_trigger as_trigger;
struct as_trigger {
    int kind;
    long n, phase;      /* EVERY */
    double t0, period;  /* PERIOD, AT, AFTER, BEFORE */
    double next;        /* PERIOD/AT state: next time it fires */
    int fired;          /* AT state */
    int (*pred)(as_shell *, void *ud); /* PREDICATE: 1 fire, 0 not, -1 error */
    void *pred_ud;
    as_trigger *a, *b;  /* AND, OR (a, b), NOT (a); owned by this trigger */
};
as_trigger *as_trigger_new(int kind);
void as_trigger_free(as_trigger *t);
/* Resets firing state (AT, PERIOD) so that a trigger can be reused. */
void as_trigger_reset(as_trigger *t, double t_now);

/* Flags: what a hook reads, so the loop computes it first on firing steps. */
enum as_needs {
    AS_NEED_CURVATURE = 1,
    AS_NEED_GEOMETRY = 2, /* area, volume, aspect ratio */
    AS_NEED_FORCES = 4
};

typedef int (*as_hook_fn)(as_shell *, void *ud);

typedef struct as_hook {
    int id;
    int point;
    as_trigger *trigger; /* owned; NULL = every step */
    as_hook_fn fn;
    void *ud;
    void (*free_ud)(void *ud);
    int needs;
    long calls;
    double seconds;      /* wall time spent inside fn */
    char name[48];
} as_hook;

/* A crossing reported by a threshold watch: spring id and the side it is on
 * now (+1 above the threshold, -1 below). */
typedef struct as_crossing {
    int spring;
    int dir;
} as_crossing;

/* Threshold watch: the core checks one per-spring quantity against a
 * threshold on every step (or every `every` steps) and hands the batch of
 * springs that changed side to fn. With `initial` set, the first check
 * reports every spring on its current side. */
typedef int (*as_watch_fn)(as_shell *, const as_crossing *c, int n, int initial, void *ud);
typedef struct as_watch {
    int id;
    int quantity;
    double threshold;
    int initial;         /* report every spring at the first check */
    int primed;          /* first check done */
    signed char *side;   /* per spring: +1 above, -1 below */
    as_trigger *trigger; /* owned; NULL = every step */
    as_watch_fn fn;
    void *ud;
    void (*free_ud)(void *ud);
    long calls, crossings;
    double seconds;
    char name[48];
} as_watch;

/* Statistics of one as_run call. */
typedef struct as_run_stats {
    int reason;            /* enum as_stop */
    long steps;
    long force_evals;
    double wall_s;
} as_run_stats;

struct as_shell {
    as_globe_def globe;
    as_dynamics dyn;
    as_steady_def steady;

    /* topology (fixed after as_globe) */
    int nv, ns;           /* vertices, springs */
    int nrings;           /* latitude rings = ntheta - 1 */
    int south, north;     /* pole vertex ids */
    int *sa, *sb;         /* spring ends */
    unsigned char *kind;  /* AS_LAT / AS_LONG */
    int *circle;          /* lat: ring 0..nrings-1 from the south pole;
                             long: meridian 0..nphi-1 */
    int *index;           /* lat: position 0..nphi-1 along the ring;
                             long: 0..ntheta-1 from the south pole */
    int nquad, ntri;      /* quadrilaterals, polar triangles */
    int *quad;            /* 4 per quad, counter-clockwise seen from outside */
    int *tri;             /* 3 per polar triangle, same orientation */
    int nloops;           /* curvature loops: rings, then great circles */
    int *loop_off;        /* nloops + 1 offsets into loop_v / loop_s */
    int *loop_v;          /* vertex sequence of each closed loop */
    int *loop_s;          /* loop_s[j] joins loop_v[j] and loop_v[j+1] */

    /* state */
    double *x, *v, *f;    /* 3 per vertex: position, velocity, force */
    double *x0;           /* ground-state positions */
    double *K, *K0, *l0;  /* spring constant, resting K, rest length */
    double t;
    long step;
    double pressure;
    long force_evals;
    unsigned long geom_version; /* bumped whenever x changes */
    unsigned long k_version;    /* bumped whenever K or l0 changes */
    /* s->f holds F(x) for this (geometry, K, pressure), if f_valid */
    unsigned long f_geom, f_kver;
    double f_p;
    int f_valid;

    /* lazily computed per-spring quantities, valid at geom_version / K */
    double *q[AS_Q_COUNT];
    unsigned long q_version[AS_Q_COUNT];
    int q_valid[AS_Q_COUNT];
    double *scratch;      /* integrator workspace */

    /* steady-state bookkeeping */
    double last_switch_t; /* time of the last K change by a watch */
    long switches;        /* K changes made through as_set_K during runs */

    /* run loop */
    as_hook *hooks;
    int nhooks, cap_hooks, next_id;
    as_watch *watches;
    int nwatches, cap_watches;
    as_crossing *crossbuf;
    double runaway_length; /* a spring longer than this is a runaway (0: off) */
    volatile int interrupt; /* set from a signal handler to stop at a step */
    int in_step;            /* 1 while a step is in progress */
    int div_vertex;         /* where divergence was detected (-1 none) */
    double dt_hint;         /* stable dt estimate at the start of the run */
    char err[256];
};

/* Lifecycle. */
int as_globe(as_shell **out, const as_globe_def *def, char *err, size_t errlen);
void as_free(as_shell *s);
as_shell *as_clone(const as_shell *s); /* state and topology; no hooks */

/* Spring parameters; as_set_K records a switch for the steady criterion. */
int as_set_K(as_shell *s, int spring, double K);
int as_set_l0(as_shell *s, int spring, double l0);
void as_touch_positions(as_shell *s); /* call after writing s->x directly */

/* Forces: spring forces plus the paper's pressure forces into s->f. */
void as_forces(as_shell *s);
void as_spring_forces(const as_shell *s, const double *x, double *f);
void as_pressure_forces(const as_shell *s, const double *x, double p, double *f);
double as_spring_energy(const as_shell *s, const double *x);

/* Geometry and observables (at the current positions). */
double as_area(const as_shell *s);
double as_volume(const as_shell *s);
double as_pole_distance(const as_shell *s);
double as_equatorial_radius(const as_shell *s);
double as_aspect(const as_shell *s); /* D / (2 R_eq) */
double as_excited_fraction(const as_shell *s, int kind);
double as_max_speed(const as_shell *s);
double as_kinetic_energy(const as_shell *s);
/* Largest relative spread (max - min) / mean of the ring radii, over rings:
 * 0 for an axisymmetric shape. */
double as_asymmetry(const as_shell *s);
double as_max_force(const as_shell *s);

/* Per-spring quantity, recomputed only if positions or K changed. */
const double *as_quantity(as_shell *s, int quantity);
void as_curvature(const as_shell *s, const double *x, int exact, double *chi);

/* Integration. as_step makes one step; as_run steps until a stop. */
int as_set_integrator(as_shell *s, int integrator);
const char *as_integrator_name(int integrator);
int as_integrator_from_name(const char *name);
int as_step(as_shell *s);
typedef struct as_run_def {
    double tmax;     /* stop at t >= tmax (inf: none) */
    long max_steps;  /* stop after this many steps (<= 0: none) */
    int steady;      /* stop at the steady state */
} as_run_def;
int as_run(as_shell *s, const as_run_def *def, as_run_stats *st);

/* Hooks and watches. Returns an id > 0, or -1 with s->err set. */
int as_add_hook(as_shell *s, int point, as_trigger *trig, as_hook_fn fn, void *ud,
                void (*free_ud)(void *), int needs, const char *name);
int as_add_watch(as_shell *s, int quantity, double threshold, int initial, as_trigger *trig,
                 as_watch_fn fn, void *ud, void (*free_ud)(void *), const char *name);
int as_remove(as_shell *s, int id); /* a hook or watch; AS_OK or AS_EINVAL */
int as_trigger_fires(as_shell *s, as_trigger *t); /* 1, 0, or -1 (error) */

/* Stable time step estimate from the stiffest spring (linearised). */
double as_stable_dt(as_shell *s);

const char *as_stop_name(int reason);
const char *as_quantity_name(int q);
int as_quantity_from_name(const char *name);

#endif
