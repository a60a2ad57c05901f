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
#define AS_MAX_VERTICES 2000000 /* largest network as_globe builds */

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
    AS_INT_BS32,    /* adaptive Bogacki-Shampine 3(2), dense output (adaptive.c) */
    AS_INT_DOPRI5,  /* adaptive Dormand-Prince 5(4), dense output (adaptive.c) */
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
    int exact_angle; /* 1 (default, the paper's equation): the exact turn angle, 2 asin(c/2);
                        0: the chord c = sqrt(2(1 - cos theta)) it approximates */
    int fix_drift;   /* 1: remove the mean force each evaluation (momentum-free shell; not the
                        paper's dynamics, whose pressure forces have a net part: as_net_force) */
    int pole;        /* turn of the meridians through a pole (pole.c): AS_POLE_CIRCLE (default) */
} as_dynamics;
enum as_pole_def { AS_POLE_CIRCLE = 0, AS_POLE_RING = 1 };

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
    double *work;         /* grid workspace of the fast kernels */
    int threads;          /* OpenMP threads of the force and curvature passes (1: serial) */
    double *par_work;     /* buffers of the threaded passes (as_set_threads) */
    int pole_sign[2];     /* orientation of the south, north polar triangles */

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

/* Threads of the force and curvature passes (OpenMP; 1, the default, is
 * the serial code). Results are bitwise the same for any number. It pays
 * on large networks only (above about 10,000 vertices); returns -1 with
 * s->err set if n is out of range or the build has no OpenMP. */
int as_set_threads(as_shell *s, int n);
int as_max_threads(void); /* 0 without OpenMP, else the processors OpenMP sees */
#define AS_MAX_THREADS 256

/* Forces: spring forces plus the paper's pressure forces into s->f. */
void as_forces(as_shell *s);
void as_spring_forces(as_shell *s, const double *x, double *f);
void as_pressure_forces(as_shell *s, const double *x, double p, double *f);
double as_spring_energy(const as_shell *s, const double *x);

/* Geometry and observables (at the current positions). */
double as_area(const as_shell *s);
double as_volume(const as_shell *s);
double as_pole_distance(const as_shell *s);
double as_equatorial_radius(const as_shell *s);
double as_aspect(const as_shell *s); /* D / (2 R_eq) */
double as_excited_fraction(const as_shell *s, int kind);
double as_max_speed(const as_shell *s);
/* Velocity of the centre of mass (equal masses: the mean velocity). */
void as_com_velocity(const as_shell *s, double vc[3]);
/* Largest vertex speed relative to the shell's rigid motion (the centre of
 * mass's velocity and, where the shape defines one, a rigid rotation):
 * what the steady-state test judges, so a shell that drifts under the net
 * force of the paper's pressure rule still reaches its absorbing state. */
double as_shape_speed(const as_shell *s);
/* Net force sum_i F_i at the current state (forces evaluated if stale):
 * p times the sum of the polar triangles' area vectors with the paper's
 * rule, nonzero on a north-south asymmetric shape. */
void as_net_force(as_shell *s, double fnet[3]);
double as_kinetic_energy(const as_shell *s);
/* Largest relative spread (max - min) / mean of the ring radii, over rings:
 * 0 for an axisymmetric shape. */
double as_asymmetry(const as_shell *s);
double as_max_force(const as_shell *s);

/* Per-spring quantity, recomputed only if positions or K changed. */
const double *as_quantity(as_shell *s, int quantity);
void as_curvature(as_shell *s, const double *x, int exact, double *chi);
/* Spring id of (kind, circle, index) as labelled in the paper (0-based):
 * lat: ring from the south pole, position along it; long: meridian,
 * position from the south pole. -1 if out of range. */
int as_spring_id(const as_shell *s, int kind, int circle, int index);
/* AS_POLE_RING: the 2 nphi polar springs' curvature rewritten as the turn at
 * their ring vertex over their length (an experiment; pole.c). */
void as_pole_curvature(const as_shell *s, const double *x, int exact, double *chi);
int as_pole_from_name(const char *name); /* "circle", "ring"; -1 if unknown */
const char *as_pole_name(int pole);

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

/* VTK output (vtk.c) */
/* Written directly (no library); ParaView opens both formats. Each file
 * goes to PATH.tmp first and is renamed onto PATH, so a reader never sees
 * a partial file.
 * Snapshot as XML PolyData (ASCII): points = vertices with point data
 * "velocity"; cells = the springs as lines, then the quadrilaterals and the
 * polar triangles as polygons. Cell data K, curvature, strain (Float64) and
 * kind (0 lat, 1 long), excited (K != K0) (Int32); a face carries the mean
 * K, curvature and strain of its edges, kind -1 and the number of its
 * excited edges. Field data: TimeValue (t), pressure, step.
 * AS_OK, or AS_EIO / AS_ENOMEM / AS_EINVAL with s->err set. */
int as_write_vtp(as_shell *s, const char *path);
/* ParaView series (.pvd): n data sets, files[i] at time times[i] (file
 * names as written: relative ones are read relative to the .pvd). */
int as_write_pvd(const char *path, int n, const double *times, const char *const *files, char *err,
                 size_t errlen);

/* Checkpoints (checkpoint.c) */
/* A binary file with the whole state: globe, dynamics, steady-state
 * definition, x, v, K, K0, l0, t, step, pressure, last_switch_t, switches,
 * force_evals, the force cache, and the state of every threshold watch (by
 * watch order), plus an opaque blob `extra` for the caller (the Lua side
 * keeps rule state there). Hooks and watch functions are code and are not
 * stored: after a load, re-create the same watches in the same order and
 * call as_restore_watches (the Lua binding does so at the first run). The
 * file carries a magic, a format version and an FNV-1a 64 checksum; it is
 * written to PATH.tmp, flushed and renamed onto PATH. A non-finite state
 * is not saved (AS_EINVAL), so a diverged run never replaces a good file.
 * Errors: AS_EIO (open, write, rename), AS_EINVAL (not a checkpoint,
 * truncated, corrupted, other version, bad values), AS_ENOMEM; the message
 * goes to err. */
#define AS_CHECKPOINT_VERSION 2 /* 2: fix_drift; version 1 files still load */
int as_save(const as_shell *s, const char *path, const void *extra, size_t extra_len, char *err,
            size_t errlen);
/* *out: a new shell; *extra (malloc'ed, free it; NULL when empty) and
 * *extra_len: the blob. extra and extra_len may be NULL to ignore it. */
int as_load(as_shell **out, const char *path, void **extra, size_t *extra_len, char *err, size_t errlen);
/* The same in memory: as_save_mem gives a malloc'ed *buf of *len bytes. */
int as_save_mem(const as_shell *s, const void *extra, size_t extra_len, void **buf, size_t *len, char *err,
                size_t errlen);
int as_load_mem(as_shell **out, const void *buf, size_t len, void **extra, size_t *extra_len, char *err,
                size_t errlen);
/* Watch states read by as_load wait with the shell until this call, which
 * applies them to the watches installed by then and drops them. Returns
 * the number restored (0: none waiting), or -1 with err set when the
 * installed watches differ from the saved ones (count, quantity,
 * threshold, trigger shape); they then start afresh. */
int as_restore_watches(as_shell *s, char *err, size_t errlen);
int as_pending_watches(const as_shell *s); /* watch states waiting, 0 if none */
uint64_t as_checksum(const void *data, size_t len); /* FNV-1a 64, as in the file */

/* Numerics (fire.c, adaptive.c) */
/* Order of accuracy of a method (exp 2, verlet 2, euler 1, gjf 2, rk4 4,
 * bs32 3, dopri5 5; 0 if unknown) and whether it chooses its own steps. */
int as_integrator_order(int integrator);
int as_integrator_adaptive(int integrator);

/* A system m x'' = -zeta x' + F(x) of n coordinates outside any shell,
 * stepped by the same integrators (tests, small models). The caller owns
 * the arrays. f holds F(x) while f_valid is set; the steppers keep the pair
 * true and count every call of force in force_evals. With AS_INT_EXP, v is
 * the half-step velocity v(t - h/2), as in the paper's scheme. */
typedef void (*as_force_fn)(void *ud, const double *x, double *f);
typedef struct as_ode {
    int n;
    double m, zeta, t;
    double *x, *v, *f;  /* n each */
    int f_valid;
    as_force_fn force;
    void *ud;
    double *work;       /* AS_ODE_WORK(n) doubles of workspace */
    long force_evals;
    const as_shell *shell; /* set by as_shell_ode: the paper's step runs on its threads */
} as_ode;
#define AS_ODE_WORK(n) (6 * (size_t)(n))
/* One step of h with a fixed-step method: AS_OK, AS_EINVAL (adaptive or
 * unknown method), AS_EDIVERGED (non-finite state). */
int as_ode_step(as_ode *o, int integrator, double h);
/* The shell seen as such a system: its x, v and force cache (evaluated
 * now if stale), workspace s->scratch. After stepping through the view,
 * as_shell_ode_sync records that the positions moved, keeps F cached when
 * o->f_valid, and sets s->t = o->t. */
as_ode as_shell_ode(as_shell *s);
void as_shell_ode_sync(as_shell *s, const as_ode *o);

/* An embedded Runge-Kutta pair (AS_INT_BS32, AS_INT_DOPRI5) with error
 * control and dense output, for n coordinates. A step is accepted when the
 * RMS over x and v of err_i / (atol + rtol max(|y0_i|, |y1_i|)) is <= 1;
 * the next step follows Hairer's DOPRI5 control (safety 0.9, ratio in
 * [0.2, 10], no growth right after a rejection) without memory of earlier
 * steps, so that a run continued from a checkpoint is the same run. */
typedef struct as_adapt as_adapt;
as_adapt *as_adapt_new(int integrator, int n); /* NULL: bad method or no memory */
void as_adapt_free(as_adapt *a);
void as_adapt_set(as_adapt *a, double rtol, double atol, double hmax);
/* One accepted step from o->t, of at most tmax - o->t (landing on tmax
 * exactly); *h is the step to try first and is set to the next one.
 * AS_OK, or AS_EDIVERGED when the step size underflows or the state is
 * non-finite. Afterwards o->f holds F at the new state (first same as last). */
int as_adapt_step(as_adapt *a, as_ode *o, double *h, double tmax);
/* Positions and velocities at time t inside the last accepted step, from
 * its dense output (order 4 for dopri5, 3 for bs32); x or v may be NULL. */
void as_adapt_dense(const as_adapt *a, double t, double *x, double *v);
typedef struct as_adapt_stats {
    long accepted, rejected;
    double t0, h;       /* the last accepted step: [t0, t0 + h] */
} as_adapt_stats;
as_adapt_stats as_adapt_get_stats(const as_adapt *a);

/* Numerics settings of a shell: the adaptive methods' tolerances, event
 * location and chattering detection. They live with the shell in an
 * after_step hook named "numerics", installed on first use (an adaptive
 * step or as_set_numerics) and freed with the shell; as_clone and
 * checkpoints do not carry them (a loaded or cloned shell has defaults). */
typedef struct as_numerics_def {
    double rtol, atol;  /* adaptive error tolerances (default 1e-6, 1e-9) */
    double hmax;        /* largest adaptive step (default inf) */
    int locate;         /* fixed-step methods: locate switches by bisection of
                           the step (default 0); the adaptive methods always
                           locate on their dense output */
    double event_tol;   /* a switch is applied at most this long after its
                           crossing (default 1e-6 time units) */
    int samples;        /* adaptive: points per step where the dense output
                           is checked for crossings, so that one reversing
                           inside a step is seen (default 4) */
    double chatter_dt;  /* a spring that switches again within this time is
                           chattering (default 1) */
} as_numerics_def;
as_numerics_def as_default_numerics(void);
/* AS_OK, AS_EINVAL (a bad value; message in s->err) or AS_ENOMEM. */
int as_set_numerics(as_shell *s, const as_numerics_def *d);
as_numerics_def as_get_numerics(as_shell *s); /* defaults when never set */

typedef struct as_numerics_stats {
    long accepted, rejected; /* adaptive steps */
    long events;             /* crossings located inside a step */
    long locate_evals;       /* force evaluations spent locating them */
    long switches;           /* K changes seen, all springs */
    long chattering;         /* springs that switched again within chatter_dt */
    double chatter_t;        /* time when the first one did (NAN: none) */
} as_numerics_stats;
as_numerics_stats as_get_numerics_stats(as_shell *s); /* zeros when never set */
/* Per spring: K changes seen since the numerics were installed, and in
 * *fast (if not NULL) how many of them came within chatter_dt of the
 * spring's previous one. NULL when the numerics are not installed. */
const long *as_switch_counts(as_shell *s, const long **fast);

/* The run loop's step (run.c). A fixed-step method makes as_step; with
 * locate set and watches without trigger, a step in which a watched
 * quantity changes side is cut by bisection so that it ends within
 * event_tol after the earliest crossing. An adaptive method makes one
 * accepted step, not past tmax, ends it just after the earliest crossing
 * found on its dense output, and keeps its step size in s->dyn.dt. The
 * watches then see the crossing at that time and switch there. */
int as_advance(as_shell *s, double tmax);
/* One step of length h of the fixed-step method (event location shortens
 * steps); as_step is as_step_dt(s, s->dyn.dt) for these. With exp and
 * h != dt the step ends with v(t + h), marked as such (below). */
int as_step_dt(as_shell *s, double h);
/* AS_OK, or AS_EDIVERGED with s->err set when x or v is non-finite or
 * runaway (beyond s->runaway_length). */
int as_check_state(as_shell *s);
/* Declares that s->v holds the full-step velocity v(t), e.g. a shell at
 * rest after a relaxation, before a pressure step or a switch made between
 * runs. The paper's scheme, which keeps v(t - dt/2), then converts it with
 * the force of its next step, so that a jump of the force at t costs no
 * first-order error (otherwise the step after a jump integrates the new
 * force over half a step too much). No effect on the other methods.
 * AS_OK or AS_ENOMEM. as_fire calls it when the method is exp. */
int as_mark_velocity_full(as_shell *s);
/* The conversion itself, made at the start of every step (and a no-op
 * unless v was marked): v(t) to exp's v(t - dt/2) with the current force. */
void as_sync_velocity(as_shell *s);

/* FIRE 2.0 (Bitzek et al. 2006; Guenole et al. 2020) with LAMMPS's
 * defaults: semi-implicit Euler, dtmax = 10 dt, dtmin = 0.02 dt, delay 20
 * steps, dt growth 1.1, shrink 0.5, alpha0 0.25, alpha shrink 0.99, half
 * step back on P <= 0, no vertex moving more than 0.1 per step; dt starts
 * at s->dyn.dt. Relaxes s at fixed K and pressure until the largest vertex
 * force is below ftol; leaves v = 0 (a full-step velocity, see
 * as_mark_velocity_full) and t unchanged. st->reason is
 * AS_STOP_STEADY (converged), AS_STOP_STEPS (max_iter reached),
 * AS_STOP_INTERRUPTED or AS_STOP_DIVERGED; st->steps counts iterations.
 * Returns AS_OK, AS_EINVAL (bad ftol or max_iter) or AS_EDIVERGED. */
int as_fire(as_shell *s, double ftol, long max_iter, as_run_stats *st);

#endif
