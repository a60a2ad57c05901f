/*
 * activeshell: a simulator of active elastic shells (Maji, Dasbiswas, Rabin,
 * "Shape Transitions in Network Model of Active Elastic Shells").
 *
 * Public C API. The core never prints and never longjmps. One convention:
 * a function that acts returns enum as_status (AS_OK, or an error code
 * with the message in as_error(s)); one that creates returns the object or
 * NULL; one that finds returns an id, index or count, -1 for none or an
 * error (ids of callbacks are > 0). Units are the
 * paper's simulation units (length: the globe radius R = 9 is 9 units; time:
 * m = 1, zeta = 6; pressure: force per area).
 *
 * Indices in this API are 0-based; the Lua binding presents them 1-based.
 * So are the numbers its messages give: a vertex, spring, watch, data set
 * or series entry that a message names ("near vertex 77", "spring 812 out
 * of range 0..811") counts from 0 (a shell the Lua binding holds names
 * them from 1, as its user counts).
 * A shell belongs to one thread at a time, and a callback may not step,
 * run or free the shell that called it: as_step, as_run and as_fire are
 * then AS_EBUSY and as_free does nothing (as_error(NULL) says so). A run
 * reads its as_run_def once, and a trigger edited past as_trigger_check's
 * rules after a callback took it stops the run with AS_ECALLBACK, naming
 * the callback; one edited to hold itself or a node twice is never walked
 * again (a later run stops at that callback, a save of its watch is
 * refused) and as_free leaves that tree to the caller who edited it.
 *
 * NULL. A pointer may be NULL only where this header says so: as_globe's
 * def (the defaults), as_set_vertex's x or v, as_spring_ends's a and b,
 * the stats of as_run and as_fire, a callback's name, trigger (fires
 * always), ud and free_ud, as_switch_counts's fast, as_write_vtk's one
 * path, as_load's extra and extra_len, an array whose count is 0 (as_save's
 * extra, as_checksum's data, the data sets of as_write_vtk_fields and the
 * entries of as_write_pvd), as_write_pvd_parts's parts (all 0), a NULL
 * trigger to as_trigger_check and as_trigger_depth, every err (or errlen 0: the
 * message is then not kept), and free(NULL)'s no-ops as_free(NULL),
 * as_trigger_free(NULL) and as_trigger_reset(NULL, t). Any other NULL is
 * refused, never followed: the call returns its failure value (AS_EINVAL
 * for a status, -1 for an id, index or count, NaN for a quantity, NULL for
 * a pointer, 0 from as_checksum, all fields 0 for a struct, nothing done
 * for a void; a vector it was to fill is NaN, ids -1) and the message
 * "FUNCTION: ARG is NULL" goes to as_error(s) when s is a shell it may
 * change (not const), to err when it takes one, and always to
 * as_error(NULL): the calling thread's last such refusal.
 */
#ifndef ACTIVESHELL_H
#define ACTIVESHELL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" { /* a C++ program links the C names */
#endif

/* Handles: the structs are the core's own (src/core/internal.h). */
typedef struct as_shell as_shell;
typedef struct as_callback as_callback; /* a hook or watch record */
typedef struct as_callback as_watch;

#define AS_VERSION "0.1.0"
#define AS_MAX_VERTICES 2000000 /* largest network as_globe builds */

enum as_status {
    AS_OK = 0,
    AS_EINVAL,    /* bad argument value */
    AS_ENOMEM,    /* allocation failed */
    AS_EDIVERGED, /* non-finite or runaway state */
    AS_ECALLBACK, /* a hook reported an error (message in err) */
    AS_EIO,       /* file could not be read or written */
    AS_EBUSY      /* the shell is running: a callback called as_run on it */
};

/* Why a run stopped (as_run). */
enum as_stop {
    AS_STOP_NONE = 0,
    AS_STOP_STEADY,      /* absorbing state reached */
    AS_STOP_TMAX,        /* time limit */
    AS_STOP_STEPS,       /* step budget of as_run exhausted */
    AS_STOP_USER,        /* a hook asked to stop */
    AS_STOP_INTERRUPTED, /* as_interrupt(1) was called (SIGINT, SIGTERM) */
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
    double R;   /* radius of the ground-state sphere (default 9; 1e-30..1e30) */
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
/* The run's own steady test on the state now, at vtol and settle (the one
 * a run with steady makes on its check steps): lets a driver between runs
 * (a resumed staircase, lua/activeshell/protocol.lua) decide as the run
 * would have at that step. */
int as_steady_now(as_shell *s, double vtol, double settle);

/* Triggers decide on which steps a hook fires; they compose. */
enum as_trigger_kind {
    AS_TRIG_ALWAYS = 0,
    AS_TRIG_EVERY,      /* every n steps, at steps with (step - phase) % n == 0 */
    AS_TRIG_PERIOD,     /* every `period` of time, first at t0 */
    AS_TRIG_AT,         /* once, on the first step with t >= t0 */
    AS_TRIG_AFTER,      /* every step with t >= t0 */
    AS_TRIG_BEFORE,     /* every step with t < t0 */
    AS_TRIG_PREDICATE,  /* a function decides */
    AS_TRIG_AND,
    AS_TRIG_OR,
    AS_TRIG_NOT
};
typedef struct as_trigger as_trigger;
struct as_trigger {
    int kind;
    long n, phase;      /* EVERY */
    double t0, period;  /* PERIOD, AT, AFTER, BEFORE */
    double next;        /* PERIOD/AT state: next time it fires */
    int fired;          /* AT state */
    int (*pred)(as_shell *, void *ud); /* PREDICATE: 1 fire, 0 not, -1 error */
    void *pred_ud;
    void (*pred_free)(void *ud);        /* frees pred_ud with the trigger (or NULL) */
    as_trigger *a, *b;  /* AND, OR (a, b), NOT (a); owned by this trigger */
};
as_trigger *as_trigger_new(int kind);
void as_trigger_free(as_trigger *t);
/* Resets firing state (AT, PERIOD) so that a trigger can be reused. */
void as_trigger_reset(as_trigger *t, double t_now);

/* Flags: what a hook reads, so the loop computes it first on firing steps. */
enum as_needs {
    AS_NEED_CURVATURE = 1,
    AS_NEED_FORCES = 4
};

typedef int (*as_hook_fn)(as_shell *, void *ud);

/* A crossing reported by a threshold watch: spring id and the side it is on
 * now (+1 above the threshold, -1 below). */
typedef struct as_crossing {
    int spring;
    int dir;
} as_crossing;

/* Threshold watch: the core checks one per-spring quantity against a
 * threshold on every step (or when its trigger fires) and hands the batch
 * of springs that changed side to fn. With `initial` set, the first check
 * reports every spring on its current side. */
typedef int (*as_watch_fn)(as_shell *, const as_crossing *c, int n, int initial, void *ud);

/* Statistics of one as_run call. */
typedef struct as_run_stats {
    int reason;            /* enum as_stop */
    long steps;
    long force_evals;
    double wall_s;
    char stopped_by[64];   /* reason AS_STOP_USER: the name of the hook or watch that stopped it ("" otherwise) */
} as_run_stats;

/* Accessors: the shell is opaque. Arrays are the core's own (0-based,
 * 3 per vertex for x and v), valid until the next change of the shell;
 * write through the setters, which keep the caches valid. */
int as_vertex_count(const as_shell *s);
int as_spring_count(const as_shell *s);
double as_time(const as_shell *s);
long as_step_count(const as_shell *s);
double as_get_pressure(const as_shell *s);
void as_set_pressure(as_shell *s, double p);
const double *as_positions(const as_shell *s);
const double *as_velocities(const as_shell *s);
const double *as_spring_constants(const as_shell *s);
const double *as_rest_lengths(const as_shell *s);
void as_spring_ends(const as_shell *s, int spring, int *a, int *b);
as_dynamics as_get_dynamics(const as_shell *s);
int as_set_dynamics(as_shell *s, const as_dynamics *d); /* AS_OK or AS_EINVAL (message in as_error) */
int as_set_vertex(as_shell *s, int vertex, const double x[3], const double v[3]); /* either may be NULL */
const char *as_error(const as_shell *s); /* the last error's message; NULL: this thread's last NULL refused */
long long as_force_evals(const as_shell *s);

/* A signal handler's way to stop every run at its next step boundary
 * (async-signal-safe); as_interrupt(0) clears it. */
void as_interrupt(int on);
int as_interrupt_pending(void);
/* The memory of all shells' arrays, in bytes, and a cap on it (0: none):
 * as_globe, as_load and as_clone_into refuse a shell that would go over it
 * (AS_ENOMEM, message naming the cap; as_clone returns NULL). It counts
 * the arrays of the network (positions, springs, the grid, caches) and the
 * workspaces made later: threads' buffers (as_set_threads), an adaptive
 * method's stages (the run that needs them), a watch's sides, the grid's
 * rows and the watches' bound; a workspace over the cap is refused
 * (AS_ENOMEM) or, for the bound, not made. The program's --max-memory
 * sets it. */
size_t as_memory_in_use(void);
void as_set_memory_cap(size_t bytes);
/* Monotonic wall clock in seconds. */
double as_now(void);

/* Lifecycle. */
int as_globe(as_shell **out, const as_globe_def *def, char *err, size_t errlen);
void as_free(as_shell *s);
as_shell *as_clone(const as_shell *src); /* state and topology (and an adaptive run's landing on tmax); no hooks; NULL without memory */
/* as_clone with its reason: AS_OK, or AS_ENOMEM with err naming the cap
 * or the memory that was missing ("clone: the memory cap of ..."). */
int as_clone_into(as_shell **out, const as_shell *src, char *err, size_t errlen);

/* Spring parameters (springs 0..ns-1; AS_EINVAL outside, or for K < 0,
 * l0 <= 0 or a non-finite value); a change of either records a switch for
 * the steady criterion (counted, its time kept: Lua's s.last_switch); the
 * same value again is none. */
int as_set_K(as_shell *s, int spring, double K);
int as_set_l0(as_shell *s, int spring, double l0);
void as_touch_positions(as_shell *s); /* call after writing s->x directly */

/* Threads of the force and curvature passes (OpenMP; 1, the default, is
 * the serial code). Results are bitwise the same for any number. It pays
 * on large networks only (above about 10,000 vertices); AS_EINVAL if n
 * is out of range or the build has no OpenMP, AS_ENOMEM (as_error). */
int as_set_threads(as_shell *s, int n);
int as_max_threads(void); /* 0 without OpenMP, else the processors OpenMP sees */
#define AS_MAX_THREADS 256

/* The watches' bound (on by default): a threshold watch of the curvature
 * skips the steps on which it can prove, from how far the vertices moved
 * since it last compared, that no spring crossed, and the curvature is
 * then not computed. The results are bitwise those of comparing at every
 * step, force_evals included; only the work differs. The environment's
 * AS_WATCH_BOUND=on|off sets a new shell's default. */
void as_set_watch_bound(as_shell *s, int on);
int as_watch_bound(const as_shell *s);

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
/* Largest force on a vertex; NaN where any force is (never 0 then). */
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
    double tmax;     /* stop at t >= tmax (INFINITY: none; NaN is refused) */
    long max_steps;  /* stop after this many steps (<= 0: none) */
    int steady;      /* stop at the steady state */
} as_run_def;
/* AS_OK; AS_EDIVERGED (reason diverged); AS_ENOMEM (a workspace the run
 * needed is over the memory cap, or missing); AS_ECALLBACK for another
 * error (a callback's, or the run's own); AS_EINVAL or AS_EBUSY when it is
 * refused before its first step. The message is in as_error. */
int as_run(as_shell *s, const as_run_def *def, as_run_stats *st);
/* From a callback: the run in progress ends at the first step boundary
 * whose time reaches t, where tmax would end it (after the last step's
 * hooks, before the next step's), with reason AS_STOP_USER and
 * stopped_by name. A later call replaces it; INFINITY cancels it; it ends
 * with the run. AS_EINVAL outside a run, or for a NaN t. */
int as_stop_at(as_shell *s, double t, const char *name);

/* Hooks and watches. Returns an id > 0, or -1 with s->err set; on failure
 * the trigger and ud are not taken (the caller frees them). */
long long as_add_hook(as_shell *s, int point, as_trigger *trig, as_hook_fn fn, void *ud,
                      void (*free_ud)(void *), int needs, const char *name);
/* as_add_hook with the hook's origin: where its code is, at most
 * AS_HOOK_ORIGIN_MAX - 1 bytes (longer is refused). The part before an
 * '@' names the code, the whole also the place that installed it: the
 * Lua binding gives "file:line@file:line", its function's definition and
 * its s:on call, the files without their folders. A resumed run pairs
 * each hook installed again first with the saved state of a hook of the
 * same whole origin, then of the same code (checkpoint.c, format 9), so
 * two hooks of one point, name and trigger shape installed in another
 * order keep their own states. NULL or "" is none (as_add_hook's: such a
 * hook is paired as before, by point, name, shape and order). Given at
 * the add, not after it: the add's supersession of removed hooks (only a
 * hook's latest life counts) is by origin too. */
#define AS_HOOK_ORIGIN_MAX 64
long long as_add_hook_from(as_shell *s, int point, as_trigger *trig, as_hook_fn fn, void *ud,
                           void (*free_ud)(void *), int needs, const char *name, const char *origin);
long long as_add_watch(as_shell *s, int quantity, double threshold, int initial, as_trigger *trig,
                       as_watch_fn fn, void *ud, void (*free_ud)(void *), const char *name);
int as_remove(as_shell *s, long long id); /* a hook or watch; AS_OK or AS_EINVAL; a hook a callback removes
                                             * (any shell's callback, on this thread) is kept as removed for
                                             * checkpoints (as_pending_hooks) */
/* The live callbacks in order: as_callback_count, then as_callback_at(s, i)
 * for i below it; the k-th live watch (0-based) or NULL. The record is the
 * registry's own, in one array that moves, so the pointer is valid only
 * until the next call that may add or remove a callback on s: as_add_hook
 * and as_add_watch (the array may be reallocated), as_remove (outside a
 * run the records after it move down one), as_run, as_step, as_fire and
 * as_trigger_fires (callbacks and predicates may add or remove, and a
 * run's end frees the records removed during it), and as_free. Any other
 * call leaves it where it is (tested: reads, setters, forces, saves and
 * clones of s). After one of those, take it again by its index. */
int as_callback_count(const as_shell *s);
as_callback *as_callback_at(const as_shell *s, int i); /* like strchr: const in, writable out */
as_watch *as_watch_at(const as_shell *s, int k);
int as_watch_count(const as_shell *s);
/* Depth of a trigger tree (counted to AS_TRIGGER_MAX_DEPTH + 1); deeper is
 * refused. */
int as_trigger_depth(const as_trigger *t);
/* AS_OK, or AS_EINVAL with the reason in err: a node's fields (EVERY's
 * n >= 1, PERIOD's period > 0 and t0 finite, AT/AFTER/BEFORE's t0 not NaN,
 * PREDICATE's pred, AND/OR's a and b, NOT's a, a known kind), the depth,
 * and no node twice in t or shared with the trees in others (the triggers
 * of the callbacks already added): a trigger belongs to one callback,
 * which frees it. as_add_hook and as_add_watch check with it. */
int as_trigger_check(const as_trigger *t, const as_trigger *const *others, int nothers, char *err, size_t errlen);
#define AS_TRIGGER_MAX_DEPTH 64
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
 * A snapshot as XML PolyData in two files, both with the vertices as
 * points and field data TimeValue (t), pressure, step: springs_path holds
 * point data "velocity" and the springs as line cells with cell data K, K0,
 * curvature, strain, tension (Float64), kind (0 lat, 1 long) and state
 * (1 excited: K != K0) (Int32); faces_path holds the quadrilaterals, then
 * the polar triangles, as polygons with cell data area, K_mean (mean K of
 * the edge springs) (Float64) and excited_edges (Int32). Either path may be
 * NULL (not written). ascii: 0 binary (appended raw blocks, UInt64
 * headers), 1 ASCII. as_write_vtp(s, path) is the springs file, binary.
 * AS_OK, or AS_EIO / AS_ENOMEM / AS_EINVAL with s->err set. */
int as_write_vtk(as_shell *s, const char *springs_path, const char *faces_path, int ascii);
int as_write_vtp(as_shell *s, const char *path);
/* The same with nfields more point vectors (3 per vertex), e.g. a mode shape. */
/* The same with extra point data: nfields vectors per vertex (3 nv
 * doubles each), named names[k] (a stability mode, a displacement). */
int as_write_vtk_fields(as_shell *s, const char *springs_path, const char *faces_path, int ascii, int nfields,
                        const char *const *names, const double *const *data);
int as_write_vtp_fields(as_shell *s, const char *path, int nfields, const char *const *names, const double *const *data);
/* ParaView series (.pvd): n data sets, files[i] at time times[i] (file
 * names as written: relative ones are read relative to the .pvd). */
int as_write_pvd(const char *path, int n, const double *times, const char *const *files, char *err,
                 size_t errlen);
/* The same with parts[i], the block of each data set (NULL: all 0). */
int as_write_pvd_parts(const char *path, int n, const double *times, const char *const *files, const int *parts,
                       char *err, size_t errlen);
/* The state as NPZ (export.c), numpy's np.load format: x, v (nv x 3
 * float64), springs (ns x 2 int32, 0-based vertex ids), K, K0, l0 (ns
 * float64), kind (ns int32: 0 lat, 1 long), t, pressure (float64
 * scalars), step (int64 scalar). Written to PATH.tmp and renamed.
 * AS_OK, or AS_EIO / AS_ENOMEM / AS_EINVAL with s->err set. */
int as_export_npz(as_shell *s, const char *path);

/* Checkpoints (checkpoint.c) */
/* A binary file with the whole state: globe, dynamics, steady-state
 * definition, x, v, K, K0, l0, t, step, pressure, last_switch_t, switches,
 * force_evals, the force cache, and the state of every threshold watch (by
 * watch order), plus an opaque blob `extra` for the caller (the Lua side
 * keeps rule state there). Hooks and watch functions are code and are not
 * stored: after a load, re-create the same watches in the same order and
 * call as_restore_watches (the Lua binding does so at the first run). The
 * hooks' trigger states are stored too (version 6): the same call puts
 * them back on the hooks re-created by then (by point, name and trigger
 * shape, in order), so an at= that fired before the save does not fire
 * again and a period keeps its marks; and so are the hooks a callback
 * removed before the save (version 8: tombstones), so that one installed
 * again is removed again at once. The
 * file carries a magic, a format version and an FNV-1a 64 checksum; it is
 * written to PATH.tmp, flushed and renamed onto PATH. A non-finite state
 * is not saved (AS_EINVAL), so a diverged run never replaces a good file;
 * nor is one the loader would refuse (a NaN pressure, say): the message
 * names the part.
 * Errors: AS_EIO (open, write, rename), AS_EINVAL (not a checkpoint,
 * truncated, corrupted, other version, bad values), AS_ENOMEM; the message
 * goes to err. */
#define AS_CHECKPOINT_VERSION 10 /* 2: fix_drift, 3: pole, 4: symmetry, 5: step_rest, 6: hook triggers, 7: an adaptive run's asked dt, 8: removed hooks, 9: hook origins, 10: an adaptive run's landing on tmax; older files still load */
int as_save(const as_shell *s, const char *path, const void *extra, size_t extra_len, char *err,
            size_t errlen);
/* *out: a new shell; *extra (malloc'ed, free it; NULL when empty) and
 * *extra_len: the blob. extra and extra_len may be NULL to ignore it. */
int as_load(as_shell **out, const char *path, void **extra, size_t *extra_len, char *err, size_t errlen);
/* The same in memory: as_save_mem gives a malloc'ed *out of *out_len bytes. */
int as_save_mem(const as_shell *s, const void *extra, size_t extra_len, void **out, size_t *out_len, char *err,
                size_t errlen);
int as_load_mem(as_shell **out, const void *data, size_t len, void **extra, size_t *extra_len, char *err,
                size_t errlen);
/* Watch states read by as_load wait with the shell until this call, which
 * applies them to the watches installed by then and drops them. Returns
 * the number restored (0: none waiting), or -1 with err set when the
 * installed watches differ from the saved ones (count, quantity,
 * threshold, trigger shape); they then start afresh. */
int as_restore_watches(as_shell *s, char *err, size_t errlen);
int as_pending_watches(const as_shell *s); /* watch states waiting, 0 if none */
/* Hook trigger states waiting (0 or more), or -1 when none were read: a
 * shell not loaded, a file before version 6, or the states applied. Each
 * hook re-created by as_restore_watches takes the state of a saved one of
 * the same point, name and trigger shape (kinds, every's n and phase, a
 * period's length): first one of the same origin (version 9; both have
 * one, as_add_hook_from), then, for the rest, one whose origin is none,
 * or which no hook of that key has on the other side (a function moved
 * to another line); among these, keeping the order of both: those with
 * the same times first, then the rest, between those, by the first whose
 * times differ; its times and state become the saved one's. A hook with
 * none starts afresh. The count holds the removed hooks too (version 8:
 * those a callback or a trigger's predicate removed, not those removed
 * between runs): one re-created that takes the state of a removed one is
 * removed again at once, so it stays removed as in the run that never
 * stopped; a removed one no hook takes stays a removed hook of s, saved
 * again by s's next save. A hook removed, then installed again with the
 * same point, name and trigger shape (and origin, where both have one),
 * counts once: its latest life; at most AS_TOMBSTONES_MAX (1024) removed
 * hooks are kept, the newest. */
int as_pending_hooks(const as_shell *s);
uint64_t as_checksum(const void *data, size_t len); /* FNV-1a 64, as in the file */

/* Numerics (fire.c, adaptive.c) */
/* Order of accuracy of a method (exp 2, verlet 2, euler 1, gjf 2, rk4 4,
 * bs32 3, dopri5 5; 0 if unknown) and whether it chooses its own steps. */
int as_integrator_order(int integrator);
int as_integrator_adaptive(int integrator);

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

/* Declares that s->v holds the full-step velocity v(t), e.g. a shell at
 * rest after a relaxation, before a pressure step or a switch made between
 * runs. The paper's scheme, which keeps v(t - dt/2), then converts it with
 * the force of its next step, so that a jump of the force at t costs no
 * first-order error (otherwise the step after a jump integrates the new
 * force over half a step too much). No effect on the other methods.
 * AS_OK or AS_ENOMEM. as_fire calls it when the method is exp. */
int as_mark_velocity_full(as_shell *s);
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

#ifdef __cplusplus
}
#endif

#endif
