/* The core's own structs and the declarations its source files share
 * (and the Lua binding, which wraps them); not part of the API: programs
 * see include/activeshell.h only. */
#ifndef AS_INTERNAL_H
#define AS_INTERNAL_H

#include "activeshell.h"
#include "activeshell_ode.h"
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdint.h>
#include <string.h>

/* Hooks and watches are one record in one registry (callbacks.c), in the
 * order they were added. Ids are unique for the life of the shell and
 * never reused, so a stale id never names another callback. A callback
 * removed while a pass runs (from a callback or a trigger) is marked dead,
 * skipped, and freed when the outermost pass ends; one added during a
 * pass first runs in the next one. */
typedef struct as_crossing_bound as_crossing_bound;
enum as_callback_type { AS_CB_BEFORE_FORCE = AS_HOOK_BEFORE_FORCE, AS_CB_AFTER_STEP = AS_HOOK_AFTER_STEP, AS_CB_WATCH };
struct as_callback {
    long long id;
    int type;            /* enum as_callback_type */
    int dead;            /* removed during a pass; freed at its end */
    as_trigger *trigger; /* owned; NULL = every step */
    long trigger_nodes;  /* its nodes when taken (or last checked whole): a run's walk goes no further */
    int trigger_dropped; /* its tree was edited to hold itself or a node twice: never walked or freed again */
    void *ud;
    void (*free_ud)(void *ud);
    long calls;
    double seconds;      /* wall time spent inside the function */
    char name[48];
    /* hooks */
    char origin[AS_HOOK_ORIGIN_MAX]; /* where its code is ("" none: as_add_hook_from) */
    as_hook_fn hook_fn;
    int needs;
    /* watches */
    as_watch_fn watch_fn;
    int quantity;
    double threshold;
    int initial;         /* report every spring at the first check */
    int primed;          /* first check done */
    signed char *side;   /* per spring: +1 above, -1 below */
    long crossings;
    long compared;       /* steps the quantity was compared with the threshold */
    long skipped;        /* steps the bound proved that no spring could cross (watch_bound.c) */
    as_crossing_bound *bound; /* NULL until the first comparison that can use one */
};

/* A hook removed from the shell, as checkpoints keep it (tombstones.c):
 * the same hook installed again on a resume is removed again at once,
 * rather than start afresh (its at=, already past, fired again). */
typedef struct as_tombstone {
    long long id;        /* the removed hook's: its place among the live ones in a checkpoint */
    int point;           /* AS_HOOK_BEFORE_FORCE or AS_HOOK_AFTER_STEP */
    char name[48];
    char origin[AS_HOOK_ORIGIN_MAX]; /* the removed hook's ("" none) */
    as_trigger *trigger; /* a copy of its tree and state at the removal, predicates without functions */
} as_tombstone;
/* The most a shell keeps (the newest): bounds a script that names a new
 * hook at each step and removes it. */
#define AS_TOMBSTONES_MAX 1024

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
    /* the version + 1 at which a watch skipped the comparison that would
     * have cached the curvature (as_quantity_forces): a read there then
     * makes the curvature alone, as the cache would have given it, and no
     * forces (0: none) */
    unsigned long curv_owed;
    double *scratch;      /* AS_SCRATCH_DOUBLES: the integrators', then the force pass's (below) */
    double *work;         /* grid workspace of the fast kernels */
    int threads;          /* OpenMP threads of the force and curvature passes (1: serial) */
    double *par_work;     /* buffers of the threaded passes (as_set_threads) */
    size_t par_doubles;   /* their size, counted against the memory cap */
    int pole_sign[2];     /* orientation of the south, north polar triangles */

    size_t bytes;         /* its arrays' size, counted in as_memory_in_use */
    int v_full;           /* v holds v(t), not exp's v(t - dt/2): a cut step, a mark */

    /* steady-state bookkeeping */
    double last_switch_t; /* time of the last K change by a watch */
    long switches;        /* K changes made through as_set_K during runs */

    /* run loop: the callback registry (callbacks.c) */
    as_callback *cb;
    int ncb, cap_cb;
    int cb_depth;         /* passes in progress (callbacks may nest them) */
    int cb_dead;          /* callbacks marked dead, freed when cb_depth is 0 */
    long long next_id;
    as_tombstone *tomb;   /* removed hooks, by id (tombstones.c) */
    int ntomb, cap_tomb;
    int running;          /* 1 inside as_run: re-entrant runs are refused */
    as_crossing *crossbuf;
    /* state of the numerics (adaptive.c) and a loaded checkpoint's watch
     * states waiting for their watches (checkpoint.c): owned, freed with
     * the shell through their own functions, never seen as callbacks */
    void *numerics;
    void (*numerics_free)(void *);
    int (*numerics_after_step)(as_shell *, void *);
    int (*numerics_clone)(as_shell *to, const as_shell *from); /* what a clone keeps of them (as_clone_into) */
    void *stash;
    void (*stash_free)(void *);
    double runaway_length; /* a spring longer than this is a runaway (0: off) */
    double step_rest;      /* what is left of a fixed step cut at a located switch (adaptive.c): the next step's
                            * length, kept in checkpoints so that a continued run stays on the dt grid */
    /* an adaptive method (bs32, dopri5) keeps its step in dyn.dt: the last
     * one it wrote (0: none since the last switch), and the dt it found
     * there first (the caller's), put back when a fixed-step method is
     * chosen while dyn.dt is still the adaptive one's (adaptive.c) */
    double dt_adapted, dt_asked;
    /* (the fields above: as_fixed_dt_back, accessors.c, puts dt_asked back
     * when a fixed method is chosen) */
    int in_step;            /* 1 while a step is in progress */
    int div_vertex;         /* where divergence was detected (-1 none) */
    int index_base;         /* the base of the vertex, spring, watch and data set numbers its messages name: 0, as
                             * the C API counts (as_globe); 1 on a shell the Lua binding holds, as Lua counts */
    double dt_hint;         /* stable dt estimate at the start of the run */
    /* the symmetric path (symmetry.c): AS_SYM_AXIAL steps the wedge, owned */
    int symmetry;
    struct as_axial *axial;
    char err[256];
    char stopped_by[64]; /* the callback that stopped the last run (as_run_stats) */
    double run_end;        /* the run's end a callback set (as_stop_at; INFINITY: none) */
    char run_end_by[64];   /* ... and who set it, the run's stopped_by there */
    unsigned long grid_kver; /* k_version + 1 when s->work holds the padded K, l0 (grid.c); 0: never copied */
    /* the grid-resident state (resident.c): during a run, the paper's
     * passive steps keep x and v in the grid layout, and s->x, s->v lag
     * behind it until as_state_sync */
    struct as_resident *res; /* owned; NULL until the first such step */
    unsigned long v_version; /* bumped whenever v alone changes (as_touch_velocities) */
    int res_allowed;         /* 1 while the run loop may step on the grid (as_run) */
    int res_off;             /* tests: never step on the grid (the AoS path, as an oracle) */
    int watch_bound;         /* watches skip the steps their bound proves have no crossing (watch_bound.c) */
};

/* Area vector 0.5 (b - a) x (c - a) of a triangle: the pressure rule,
 * the area and volume, and the wedge kernel share it. */
static inline void as_area_vec(const double *a, const double *b, const double *c, double *n)
{
    double u0 = b[0] - a[0], u1 = b[1] - a[1], u2 = b[2] - a[2];
    double w0 = c[0] - a[0], w1 = c[1] - a[1], w2 = c[2] - a[2];
    n[0] = 0.5 * (u1 * w2 - u2 * w1);
    n[1] = 0.5 * (u2 * w0 - u0 * w2);
    n[2] = 0.5 * (u0 * w1 - u1 * w0);
}

/* The scratch layout: the integrators' workspace of the shell's ODE view
 * (AS_ODE_WORK(3 nv)), then the force pass's unpack buffer (3 nv), so
 * that a force evaluation inside a step never overwrites a stage. */
#define AS_SCRATCH_ODE(s) ((s)->scratch)
#define AS_SCRATCH_UNPACK(s) ((s)->scratch + AS_ODE_WORK(3 * (size_t)(s)->nv))
#define AS_SCRATCH_DOUBLES(nv) (AS_ODE_WORK(3 * (size_t)(nv)) + 3 * (size_t)(nv))

/* The shell seen as a generic system (integrators.c): its x, v and force
 * cache (evaluated now if stale), workspace s->scratch. After stepping
 * through the view, as_shell_ode_sync records that the positions moved,
 * keeps F cached when o->f_valid, and sets s->t = o->t. */
as_ode as_shell_ode(as_shell *s);
void as_shell_ode_sync(as_shell *s, const as_ode *o);

/* The run loop's step (adaptive.c). A fixed-step method makes as_step; with
 * locate set and watches without trigger, a step in which a watched
 * quantity changes side is cut by bisection so that it ends within
 * event_tol after the earliest crossing. An adaptive method makes one
 * accepted step (never cut at tmax: as_adapt_land), ends it just after the earliest crossing
 * found on its dense output, and keeps its step size in s->dyn.dt. The
 * watches then see the crossing at that time and switch there. */
int as_advance(as_shell *s, double tmax);
/* An adaptive run that passed tmax on its last step (never cut to land
 * there: the run that goes on takes that step) lands on tmax by the step's
 * dense output, keeping the step's end; as_adapt_take_back, at the next
 * run's start or step, goes back to that end while the landed state is
 * untouched (its t, step, x and v bit for bit), so that the continued run
 * is the run that never stopped. Each returns 1 when it did so. */
int as_adapt_land(as_shell *s, double tmax);
int as_adapt_take_back(as_shell *s);
/* For checkpoints (format 10) and clones: the step's end a landing keeps (x, v, f:
 * 3 nv each) and its time, or NULL when none is (none, or its landed
 * state was touched); a loaded one put back, the loaded state its landing */
const double *as_adapt_landing(const as_shell *s, double *t_full);
int as_adapt_set_landing(as_shell *s, double t_full, const double *full);
/* One step of length h of the fixed-step method (event location shortens
 * steps); as_step is as_step_dt(s, s->dyn.dt) for these. With exp and
 * h != dt the step ends with v(t + h), marked as such (below). */
int as_step_dt(as_shell *s, double h);
/* AS_OK, or AS_EDIVERGED with s->err set when x or v is non-finite or
 * runaway (beyond s->runaway_length). */
int as_check_state(as_shell *s);
/* The conversion itself, made at the start of every step (and a no-op
 * unless v was marked): v(t) to exp's v(t - dt/2) with the current force. */
void as_sync_velocity(as_shell *s);


/* The symmetric path's steps (symmetry.c), for the run loop: one step of
 * the wedge (as_step_dt's contract; s->x and s->v then lag behind it),
 * the expansion that brings them up to date (a no-op when they are), a
 * per-spring quantity by orbit (orbit o is springs o nphi .. o nphi +
 * nphi - 1; NULL with s->err set if the state left the subspace), the
 * steady test's speed, and the count of orbits. */
int as_sym_step(as_shell *s);
/* The symmetric path with event location asked for (adaptive.c): 1,
 * refused with the reason in s->err, as the wedge has no located steps. */
int as_locate_on_wedge(as_shell *s);
void as_sym_sync(as_shell *s);
const double *as_sym_quantity(as_shell *s, int quantity);
double as_sym_shape_speed(as_shell *s);
/* as_forces for a reader: on the symmetric path made on the wedge and kept
 * for its next step (symmetry.c), so that a read costs no evaluation more */
void as_forces_for_reader(as_shell *s);
/* Is s on the symmetric path with its state still in the subspace (what a
 * checkpoint records; a state a callback took off it is saved as none)? */
int as_sym_holds(const as_shell *s);
void as_sym_free(as_shell *s);
/* The wedge's per-orbit quantity and shape speed (axial_quantities.c). */
const double *as_axial_quantity(const as_shell *s, struct as_axial *a, int quantity);
double as_axial_shape_speed(const as_shell *s, const struct as_axial *a);

/* The grid-resident state (resident.c). While a run steps with the
 * paper's scheme, x and v live in padded rows of the grid layout, the
 * poles apart: a passive step is made on them inside the force pass, an
 * active one is a sweep with the forces that the watch's fused pass (on
 * the rows too) kept in F; no pack and no unpack. s->x and s->v are then
 * stale (res->ahead). as_state_sync brings them up to date (and
 * the symmetric path's network, as_sym_sync): the run loop calls it before
 * anything reads the state, and at the end of every run. The rows stay
 * valid after a sync while nothing writes x or v (geom_version and
 * v_version tell), so a hook that only reads costs one unpack. */
typedef struct as_resident {
    int nr, nphi, W;
    int cur;                /* which of the two position sets is current */
    int ahead;              /* s->x, s->v are stale: the rows are the state */
    int valid;              /* the rows hold the state of (geom, vver) */
    unsigned long geom, vver;
    double *X[2][3];        /* positions, nr rows of W with ghost columns (as_grid's), two sets */
    double *V[3];           /* velocities, with ghost columns (0 and W - 1 stale during a run: update.h) */
    double *mask;           /* nr rows: 1 in the real columns, 0 in the ghosts */
    double *lanes;          /* 16 partial sums of x^2 + v^2 per thread (AS_MAX_THREADS) */
    double ps[3], pn[3], vs[3], vn[3]; /* the poles */
    /* the forces of an active step's fused pass (as_quantity's curvature),
     * kept for the next step's update, valid for (f_geom, f_kver, f_p) */
    double *F[3], fs[3], fn[3];
    int f_ok;
    int f_handed;           /* copied to s->f (as_resident_sync): valid only while s->f is */
    unsigned long f_geom, f_kver;
    double f_p;
    double *mem;
    size_t bytes;
} as_resident;
/* Brings s->x and s->v up to date (a no-op when they are), from the
 * symmetric path's wedge and from the grid's rows (symmetry.c: the run
 * loop's one sync); as_state_release also drops the rows, so that the
 * next grid step packs them again. */
void as_state_sync(as_shell *s);
void as_state_release(as_shell *s);
/* The grid's part alone (resident.c), for the core and the integrators:
 * a flag test when s->x and s->v are current. */
void as_resident_sync(as_shell *s);
void as_resident_release(as_shell *s);
/* Records that v alone changed (accessors.c; x: as_touch_positions). */
void as_touch_velocities(as_shell *s);
/* A fixed-step method (integrator) chosen after an adaptive one stepped:
 * the dt the caller had set back in dyn.dt, unless another was set since
 * (accessors.c; as_set_integrator and as_set_dynamics call it). */
void as_fixed_dt_back(as_shell *s, int integrator);
void as_resident_free(as_shell *s);
/* Can step h be made on the grid now (in a run, exp, h = dt, no force
 * known, no fix_drift, not the symmetric path)? as_resident_ready also
 * has the rows allocated. */
int as_resident_can_step(const as_shell *s, double h);
int as_resident_ready(as_shell *s, double h);
/* The positions as the state holds them now: the rows while they hold
 * the state (ahead of s->x, or synced and untouched since: layout 1),
 * else s->x (layout 0); for the watches' bound
 * (watch_bound.c), which must not sync the state every step. The doubles
 * a copy takes now; a copy (returns its layout); the largest squared
 * distance of a vertex from a copy (+inf for a copy of the other layout,
 * NaN where a position is not finite), and whether every one is at most
 * lim2 (one vectorised pass; 0 for the other layout or a NaN); each
 * spring's squared length, in spring order. */
/* Non-negative doubles are ordered as their bits are, so that a max or a
 * min of squares or distances is one of int64s, which vectorises (one of
 * doubles does not: it must keep a NaN); the NaNs are found apart. */
static inline int64_t as_bits_of(double d)
{
    int64_t b;
    memcpy(&b, &d, sizeof b);
    return b;
}
static inline double as_double_of(int64_t b)
{
    double d;
    memcpy(&d, &b, sizeof d);
    return d;
}
size_t as_positions_doubles(const as_shell *s);
int as_positions_copy(const as_shell *s, double *dst);
double as_positions_moved2(const as_shell *s, const double *ref, int layout);
int as_positions_within(const as_shell *s, const double *ref, int layout, double lim2);
void as_positions_spring_len2(const as_shell *s, double *len2);
/* That step (exp's factors e1, e2): packs the rows if they are not valid,
 * then one force pass that updates each chunk as its forces are complete.
 * Returns the new state's sum of x^2 + v^2 (in another order than
 * as_check_state's: it only decides divergence). */
double as_resident_step(as_shell *s, double e1, double e2, double h);
/* The curvature into chi with the forces at the rows kept in r->F (the
 * fused pass of an active step), when s->x is stale; 0 if it cannot be
 * made there (then the caller syncs and takes the AoS pass). */
int as_resident_curvature(as_shell *s, double *chi);
/* The same pass's forces alone, kept as it keeps them (for a watch that
 * skips its comparison, watch_bound.c): 0 if they cannot be made there. */
int as_resident_forces(as_shell *s);
/* The fused pass on the rows (forces.c): chi, and the forces into r->F;
 * and its forces alone. */
void as_forces_store_resident(as_shell *s, as_resident *r);
void as_forces_curvature_resident(as_shell *s, as_resident *r, double *chi);
/* The pass itself (forces.c): forces at the current rows, each chunk's
 * v = v e1 + e2 f, x += h v made on them; acc gets each thread's 16
 * partial sums of x^2 + v^2 (as_resident_update). */
void as_forces_resident(as_shell *s, as_resident *r, double e1, double e2, double h, double *acc);

/* The largest Euclidean norm of n vectors of 3 (observables.c). */
double as_max_norm3(const double *a, int n);

/* Formats the message into s->err and returns code (accessors.c): the
 * one way a core function reports an error with a message. */
int as_fail(as_shell *s, int code, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* The same into a caller's buffer (err may be NULL or errlen 0: no
 * message), for the functions that take one (checkpoints). */
int as_fail_to(char *err, size_t errlen, int code, const char *fmt, ...) __attribute__((format(printf, 4, 5)));

/* The public API's rule for a NULL pointer (include/activeshell.h, NULL):
 * the call is refused with its failure value, and the message naming the
 * function and the argument ("as_run: s is NULL") goes to the calling
 * thread's own buffer, which as_error(NULL) reads, to s->err when a
 * writable shell is at hand (else pass NULL) and to err when the function
 * takes one (else NULL, 0). fail is empty in a function returning void. */
void as_null_arg(as_shell *s, char *err, size_t errlen, const char *fn, const char *arg);
/* The same for any refusal: the message into the thread's buffer, s->err, err. */
void as_refuse(as_shell *s, char *err, size_t errlen, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
#define AS_NEED(p, s, err, errlen, fail)                 \
    do {                                                 \
        if (!(p)) {                                      \
            as_null_arg((s), (err), (errlen), __func__, #p); \
            return fail;                                 \
        }                                                \
    } while (0)
/* The same rule for the arrays and the force of an as_ode (activeshell_ode.h)
 * given to fn, its workspace too when work is set (the fixed steps'):
 * nonzero, and refused in words, when one is NULL. */
int as_ode_null(const as_ode *o, const char *fn, int work);
/* err may be NULL or errlen 0 (the message is then not kept): a function
 * taking err points it at a buffer of its own first, so that no path
 * writes or reads through NULL. */
#define AS_ERR_BUF(err, errlen)                                        \
    char as_own_err_[256];                                             \
    if (!(err) || !(errlen)) (err) = as_own_err_, (errlen) = sizeof as_own_err_

/* as_load for a shell whose messages count from base (its index_base):
 * the Lua binding's, whose file's refusals (a vertex off the symmetric
 * subspace) then name the vertex as Lua does (checkpoint.c). */
int as_load_counting(as_shell **out, const char *path, void **extra, size_t *extra_len, char *err, size_t errlen,
                     int base);
/* A checkpoint's checksum (checkpoint.c), of the file whose header and
 * plen payload bytes start at file, by its version: FNV-1a 64 of the
 * payload, from version 9 on after the header's version, size and length */
uint64_t as_checkpoint_sum(const unsigned char *file, size_t plen);

/* Set by a signal handler; the run loop stops at the next step boundary. */
extern volatile sig_atomic_t as_interrupted;

/* Total force (springs + pressure) at positions x into f; counts one force
 * evaluation. */
void as_eval_forces(as_shell *s, const double *x, double *f);


/* Has t reached t0, within the rounding that a sum of steps carries? */
int as_time_reached(const as_shell *s, double t0);
/* The same rule for a time `now` of s's run other than s->t (the start of
 * the step before a checkpoint, say): s's step count and dt set the
 * rounding allowed. */
int as_time_reached_at(const as_shell *s, double now, double t0);
/* A pass over the callbacks (callbacks.c): removals inside it are deferred
 * to the end of the outermost one. as_callbacks_free frees them all. */
void as_callbacks_begin(as_shell *s);
void as_callbacks_end(as_shell *s);
void as_callbacks_free(as_shell *s);
/* The shell's time set back (s.t lowered): every callback's time trigger
 * re-armed from now, as a fresh install's (as_trigger_reset) */
void as_callbacks_time_back(as_shell *s);
/* Tombstones (tombstones.c): as_remove buries a hook a callback removes
 * (a copy of its trigger; none without memory: it then starts afresh on
 * a resume, as before); as_add_hook supersedes those of its point, name
 * and trigger shape whose origin is its own or none, or any when it has
 * none (that hook lives again: only its latest life counts); freed with
 * the callbacks. as_remove_again (callbacks.c) is as_remove burying
 * always: for the hook a load matched to a tombstone, removed again
 * outside a run and a tombstone again. as_tombstone_keep takes a loaded
 * tombstone no hook took (its tree, owned now), placed after the live
 * hook of id after_id (0: first), so s's saves write it again. */
int as_remove_again(as_shell *s, long long id);
void as_tombstone_bury(as_shell *s, const as_callback *c);
void as_tombstone_keep(as_shell *s, long long after_id, int point, const char *name, const char *origin,
                       as_trigger *trig);
void as_tombstone_supersede(as_shell *s, int point, const char *name, const char *origin, const as_trigger *trig);
void as_tombstones_free(as_shell *s);
/* The same kinds in the same places and the same counts (every's n and
 * phase, a period's length); the times may differ (triggers.c). */
int as_trigger_same_shape(const as_trigger *a, const as_trigger *b);
/* The network's arrays and the shell itself (network.c), without what the
 * run layer attached (callbacks, numerics, stash): as_free does both. */
void as_network_free(as_shell *s);
/* The shells' memory (memory.c): add or remove bytes; would `more`
 * bytes go over the cap? */
void as_memory_account(long long delta);
int as_memory_over_cap(size_t more);
size_t as_memory_cap(void);
/* What is wrong with a dynamics for any shell, or NULL (accessors.c). */
const char *as_dynamics_problem(const as_dynamics *d);
/* A workspace made after the network (threads' rows, an adaptive method's
 * stages, a watch's sides), counted against the cap as the network's
 * arrays are: zeroed, or NULL when calloc fails or it would pass the cap,
 * and then err says which ("WHAT: ..."). as_counted_free takes the n and
 * size it was made with and gives back their bytes. */
void *as_counted_calloc(size_t n, size_t size, const char *what, char *err, size_t errlen);
void as_counted_free(void *p, size_t n, size_t size);

/* s->f holds F(s->x) for the current positions, spring constants and
 * pressure; as_forces_stamp records that it now does. */
static inline int as_forces_current(const as_shell *s)
{
    return s->f_valid && s->f_geom == s->geom_version && s->f_kver == s->k_version && s->f_p == s->pressure;
}
static inline void as_forces_stamp(as_shell *s)
{
    s->f_valid = 1;
    s->f_geom = s->geom_version;
    s->f_kver = s->k_version;
    s->f_p = s->pressure;
}

/* The grid layout of the fast kernels (grid.c). Rows are rings (0 next to
 * the south pole) of W columns, W a multiple of 8 and at least nphi + 3:
 * column c holds vertex (c - 1) mod nphi, so column 0 is a ghost of vertex
 * nphi - 1 and the columns past nphi repeat vertices 0, 1, ... A kernel
 * runs as one loop over whole rows, without remainders: the ghost columns
 * compute copies (or, in the last column, a value across two rows) that
 * are never used. Ring spring c joins columns c and c + 1 (columns 0 to
 * nphi are real springs); meridian layer i joins ring i - 1 (or the south
 * pole) to ring i (or the north pole). The kernels work chunk by chunk,
 * ch rings at a time, in per-thread rows that stay in cache. Every array
 * has AS_GRID_SLACK doubles of slack on each side, so a loop may read a
 * vector past its last row (ring_row reads the columns k + VW.., simd.h;
 * forces.c checks that a vector fits). */
#define AS_GRID_SLACK 8
typedef struct as_grid {
    int nr, nphi, W;
    int ch;                 /* rings per chunk */
    double *X, *Y, *Z;      /* positions, nr rows */
    double *rK, *rl0;       /* K and l0 of the ring springs, nr rows (as_grid_map copies them) */
    double *uK, *ul0;       /* of the layers, nr + 1 rows (row i: layer i) */
    double *inner;          /* ch rows: 1 where a ring turn joins two real springs, else 0 */
    /* per-thread rows of a chunk of rings c0..c1-1 (as_grid_temps) */
    double *rx, *ry, *rz, *rI; /* ch rows: its ring springs' unit tangents and 1 / lengths */
    double *ux, *uy, *uz, *uI; /* ch + 2 rows: the same of layers c0-1..c1 */
    double *FX, *FY, *FZ;   /* ch rows: the rings' forces */
    double *sx, *sy, *sz;   /* ch rows: ring spring forces on their first ends */
    double *lx, *ly, *lz;   /* ch + 2 rows: layers c0-1..c1's spring forces on their lower ends */
    double *th, *mt;        /* ch rows: ring turns; ch + 1 rows: meridian turns at rings c0-1..c1-1 */
    double *qd[3];          /* one row: the shares d + c of the quadrilateral row below the ring (forces.c) */
    double *row[3];         /* one row each: a pole's positions, or the polar triangles' area vectors */
    double *fr;             /* 3 ch rows: a chunk's forces, AoS, and a pole's, for an update (as_forces_update) */
    double *pole_s, *pole_n; /* turns at the poles, nphi each */
    const double *px[2];    /* the poles' positions when the pass has no x (the resident state) */
} as_grid;
size_t as_grid_doubles(int nrings, int nphi, int ntheta);
/* The grid of s->work; the padded K and l0 are refreshed when k_version
 * has changed since the last copy. */
void as_grid_map(as_shell *s, as_grid *g);
/* The per-thread temporaries: their size, and their place from base. */
size_t as_grid_temp_doubles(int nphi);
void as_grid_temps(as_grid *g, double *base);
/* A row's ghost columns from its real ones (1..nphi): column 0 is column
 * nphi, columns nphi + 1.. are columns 1.., as the layout says. */
static inline void as_fill_ghosts(double *row, int nphi, int W)
{
    row[0] = row[nphi];
    for (int c = nphi + 1; c < W; c++) row[c] = row[c - nphi];
}
/* One ring's nphi vertices (AoS, src) into rows X, Y, Z of W columns,
 * with the ghost columns; inline, so that each kernel level (below) has
 * its own copy. */
static inline void as_pack_row(const double *src, int nphi, int W, double *X, double *Y, double *Z)
{
    for (int k = 0; k < nphi; k++) {
        X[k + 1] = src[3 * k];
        Y[k + 1] = src[3 * k + 1];
        Z[k + 1] = src[3 * k + 2];
    }
    as_fill_ghosts(X, nphi, W), as_fill_ghosts(Y, nphi, W), as_fill_ghosts(Z, nphi, W);
}
/* The real columns of rows X, Y, Z (from column 1) back to nphi vertices, AoS. */
static inline void as_unpack_row(const double *X, const double *Y, const double *Z, int nphi, double *dst)
{
    for (int k = 0; k < nphi; k++) {
        dst[3 * k] = X[k];
        dst[3 * k + 1] = Y[k];
        dst[3 * k + 2] = Z[k];
    }
}
/* Positions x (AoS) of ring j into its grid row. */
static inline void as_grid_pack_row(const as_grid *g, const double *x, int j)
{
    size_t o = (size_t)j * g->W;
    as_pack_row(x + 3 * (1 + (size_t)j * g->nphi), g->nphi, g->W, g->X + o, g->Y + o, g->Z + o);
}
/* A row of W copies of a pole's position, in g->row[0..2]: a polar layer
 * as a row of segments. */
static inline const double *const *as_grid_pole_row(const as_grid *g, const double *pole)
{
    for (int c = 0; c < 3; c++)
        for (int k = 0; k < g->W; k++) g->row[c][k] = pole[c];
    return (const double *const *)g->row;
}
/* The forces of the ring in row m of the chunk's force rows (ghost
 * columns unused), AoS into dst (3 nphi). */
static inline void as_grid_unpack_row(const as_grid *g, int m, double *dst)
{
    size_t o = (size_t)m * g->W + 1;
    as_unpack_row(g->FX + o, g->FY + o, g->FZ + o, g->nphi, dst);
}

/* Kernel levels (kernels.c): with AS_DISPATCH the kernels of forces.c and
 * curvature.c are built three times, for baseline x86-64 (level 1),
 * x86-64-v3 (AVX2/FMA) and x86-64-v4 (AVX-512), each copy named with
 * AS_K(name) = name_v1, _v3, _v4; one is chosen at run time (sweep.c
 * too). The other
 * code of those files is built once, in level 1. Without AS_DISPATCH
 * there is one level, built for whatever -march says. */
#ifndef AS_LEVEL
#define AS_LEVEL 1
#endif
#define AS_K(n) AS_K_(n, AS_LEVEL)
#define AS_K_(n, l) AS_K__(n, l)
#define AS_K__(n, l) n##_v##l
/* The integrators' loops are cloned per level by the compiler (selected by
 * cpuid alone, not AS_KERNELS): bitwise the same at every level, as above. */
/* The largest count a run makes or takes (steps, switches, force
 * evaluations, a trigger's every and phase): max_steps is at most 2^62,
 * so one near 2^63 would overflow at the next step. */
#define AS_COUNT_MAX (1L << 62)

/* A trigger node's fields as runs and checkpoints take them (triggers.c):
 * the reason it is refused, or NULL; with_functions: a PREDICATE must
 * hold its function (a saved one holds none until it is restored). */
const char *as_trigger_node_problem(const as_trigger *t, int with_functions);
/* as_trigger_fires for the run loop: a tree its owner edited past those
 * rules after the callback took it (the struct is the caller's) is -1
 * with the message naming its owner (kind "hook", its name), never
 * followed (an 'every' of n = 0 divided by zero, a NOT holding itself
 * recursed for ever). */
int as_trigger_fires_for(as_shell *s, as_trigger *t, const char *kind, const char *name);
/* The nodes of a trigger tree, or -1 when it has more than budget or is
 * deeper than AS_TRIGGER_MAX_DEPTH: a walk bounded by both, which the run
 * loop makes before following a tree its owner may have edited (one
 * holding itself, or one node twice down a chain of ORs, was walked for
 * ever: 2^64 paths). */
long as_trigger_nodes(const as_trigger *t, long budget);
/* What is wrong with trigger t alone by as_trigger_check's rules (in its
 * words less their prefix), or NULL; *walkable is 0 when t is deeper than
 * a trigger may be or holds a node twice, which no walk may follow. */
const char *as_trigger_problem(const as_trigger *t, int *walkable);
/* More nodes than a trigger built by any caller holds (the Lua binding's
 * are at most some 10^5): a tree past it shares nodes (2^64 paths down a
 * chain of ORs each holding one node twice) and is never walked whole. */
#define AS_TRIGGER_WALK_BUDGET (1L << 22)

/* The kernels' loops touch distinct rows: EACH_K (int k = 0; ...) tells
 * the vectoriser so, in each compiler's words. */
#if defined(__clang__)
#define EACH_K _Pragma("clang loop vectorize(assume_safety)") for
#else
#define EACH_K _Pragma("GCC ivdep") for
#endif
#if defined(AS_DISPATCH) && defined(__GNUC__) && !defined(__clang__)
#define AS_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define AS_CLONES
#endif
struct as_pass;
/* x NULL: the positions are in the grid already (the resident state) */
typedef void (*as_pass_fn)(as_shell *s, struct as_pass *P, const double *x, double *f, double *chi, int r0, int r1);
typedef void (*as_curv_fn)(as_shell *s, const as_grid *g, const double *x, int exact, double *chi, int r0, int r1);
struct as_resident;
typedef void (*as_sweep_fn)(struct as_resident *r, int r0, int r1, double e1, double e2, double h, double *acc);
typedef struct as_kernel_level {
    const char *name;   /* "avx512", "avx2", "baseline" */
    as_pass_fn pass;    /* forces.c: one pass over a block of rings */
    as_curv_fn curv;    /* curvature.c: curvature alone of a block */
    as_sweep_fn sweep;  /* sweep.c: the resident update of rings [r0, r1) with the kept forces, x^2 + v^2
                         * into acc's 16 lanes */
} as_kernel_level;
/* The level in use: AS_KERNELS from the environment if set, else the
 * widest this processor runs. as_kernels_check fails with a message for a
 * bad or unsupported AS_KERNELS (as_globe calls it). */
const as_kernel_level *as_kernels(void);
int as_kernels_check(char *err, size_t errlen);
/* Forces one level by name (tests, benchmarks); -1 if unknown or not
 * supported by this processor or build. */
int as_kernels_force(const char *name);
/* Forces and curvature at s->x in one pass (forces.c): s->f is left valid
 * for the next step, which evaluates forces at the same positions. */
void as_forces_and_curvature(as_shell *s, double *chi);
/* A step's update made inside the force pass, while each chunk's forces
 * are in cache (as_forces_update): up(ud, f, a, b) gets the complete forces
 * f[0 .. b - a) of coordinates [a, b) and may change those coordinates of
 * s->x and s->v, which the pass does not read again. Each thread hands out
 * its block's coordinates once, in increasing order, a chunk of rings at
 * a time (with the south pole in front of the first, the north pole
 * behind the last). */
typedef void (*as_update_fn)(void *ud, const double *f, int a, int b);
/* The forces at s->x handed to up; s->f is not written. Counts one force
 * evaluation. Returns 0, having done nothing, where the forces cannot be
 * handed out before all are known (fix_drift subtracts their mean). */
int as_forces_update(as_shell *s, as_update_fn up, void *ud);

/* Threads (threads.c): ring t of nt blocks is [r0, r1); each thread has
 * its own temporaries (as_grid_temps), in s->par_work. */
static inline void as_thread_block(int nr, int t, int nt, int *r0, int *r1)
{
    *r0 = (int)((long)nr * t / nt);
    *r1 = (int)((long)nr * (t + 1) / nt);
}
as_grid as_thread_grid(const as_shell *s, const as_grid *g, int thread);
/* Whether any spring's q is on another side of thr than side[] says
 * (-1 below, 1 at or above): the watch's scan of the network (run.c, and
 * adaptive.c's search for a located switch), on threads by blocks of
 * rings with s->threads > 1. */
int as_sides_changed(const as_shell *s, const double *q, const signed char *side, double thr);

/* A watch's bound (watch_bound.c): whether this step can be proved to
 * have no crossing from how far the vertices moved since the watch last
 * compared (then it skips the comparison), and the bound made at a
 * comparison (when s->watch_bound). The default of a new shell, from
 * AS_WATCH_BOUND (network.c): 1 or 0, -1 with a message for a bad
 * value. */
int as_watch_bound_holds(as_shell *s, as_watch *w);
/* What as_quantity(s, AS_Q_CURVATURE) does but the curvature: the next
 * step's forces made where its fused pass makes them (quantities.c), for a
 * watch that skips its comparison. */
void as_quantity_forces(as_shell *s);
void as_watch_bound_set(as_shell *s, as_watch *w, const double *q);
void as_watch_bound_free(as_crossing_bound *b);
/* Forgets the bound, for a writer of the watch's sides (a loaded checkpoint). */
void as_watch_bound_drop(as_watch *w);
/* How far every vertex may move before the watch compares again (0: it
 * compares at the next step). */
double as_watch_bound_radius(const as_watch *w);
int as_watch_bound_default(char *err, size_t errlen);
/* Curvature of the springs of chunk [c0, c1) of block [r0, r1) and of its
 * meridian layers (curvature.c), from the packed grid; with forces, also
 * those springs' forces into the chunk's rows, for the fused force pass,
 * which calls it chunk by chunk. */
void AS_K(as_grid_curvature_chunk)(as_shell *s, const as_grid *g, const double *x, int exact, int forces,
                                   double *chi, int r0, int c0, int c1);

/* The exact turn angle's arcsine (curvature.c's kernels, and the wedge's
 * curvature, axial_quantities.c, so that both paths round alike). */
/* The rational part of fdlibm's e_asin.c: asin(x) = x + x R(x^2) for
 * 0 <= x <= 1/2 (relative error ~1e-16). */
static inline double as_asin_ratio(double z)
{
    static const double p0 = 1.66666666666666657415e-01, p1 = -3.25565818622400915405e-01,
                        p2 = 2.01212532134862925881e-01, p3 = -4.00555345006794114027e-02,
                        p4 = 7.91534994289814532176e-04, p5 = 3.47933107596021167570e-05,
                        q1 = -2.40339491173441421878e+00, q2 = 2.02094576023350569471e+00,
                        q3 = -6.88283971605453293030e-01, q4 = 7.70381505559019352791e-02;
    return z * (p0 + z * (p1 + z * (p2 + z * (p3 + z * (p4 + z * p5))))) /
           (1 + z * (q1 + z * (q2 + z * (q3 + z * q4))));
}
/* asin(x) for 0 <= x <= 1, branch-free so that it vectorises, with the
 * reduction asin(x) = pi/2 - 2 asin(sqrt((1 - x)/2)) above 1/2. */
static inline double as_asin_unit(double x)
{
    int big = x > 0.5;
    double z = big ? 0.5 * (1 - x) : x * x;
    double y = big ? sqrt(z) : x;
    double a = y + y * as_asin_ratio(z);
    return big ? M_PI_2 - 2 * a : a;
}
/* as_asin_unit for 0 <= x <= 1/2, where it needs no square root. */
static inline double as_asin_small(double x) { return x + x * as_asin_ratio(x * x); }
/* The exact turn angles 2 asin(c / 2) of n chords c in th, in place, big
 * if a chord is above 1 (a turn above 60 degrees): the reduction's square
 * root only where it is needed (never on a smooth shell), the same value
 * either way, and NaN for a NaN chord (coincident vertices) in both, as
 * the reference's. The network's kernels (curvature.c) and the wedge's
 * (axial_quantities.c) share it, so that both paths round alike. */
static inline void as_exact_turns(int n, int big, double *restrict th)
{
    if (big)
        for (int k = 0; k < n; k++) {
            double h = 0.5 * th[k];
            th[k] = 2 * as_asin_unit(h > 1 ? 1 : h);
        }
    else
        for (int k = 0; k < n; k++) th[k] = 2 * as_asin_small(0.5 * th[k]);
}

/* Straightforward scalar versions (reference.c): the physics stated
 * plainly, the fast kernels' test oracle and the benchmark's baseline. */
void as_spring_forces_ref(const as_shell *s, const double *x, double *f);
void as_pressure_forces_ref(const as_shell *s, const double *x, double p, double *f);
void as_curvature_ref(const as_shell *s, const double *x, int exact, double *chi);

/* The lock of an output's temporary file (io/tmplock.c): a descriptor of
 * tmp (made when missing: *created) holding an exclusive flock(2), or -1
 * with the reason in why (another writer holds it, tmp is not a regular
 * file, the system's refusal; it names tmp). Taken before tmp is
 * truncated, given back after its rename or removal. */
int as_tmp_lock(const char *tmp, int *created, char *why, size_t whylen);
/* tmp opened for writing, emptied, under its lock (*lock, held until the
 * caller's rename or removal: as_tmp_unlock), or NULL with the reason in
 * why (a file the lock made is removed again). */
FILE *as_tmp_open(const char *tmp, int *lock, char *why, size_t whylen);
void as_tmp_unlock(int fd);
/* 1, with the reason in why, when path is a symbolic link that an atomic
 * writer would replace by a regular file (a link to a file, a dangling
 * link, a loop); 0 otherwise, a link to a device (/dev/stdout) or a
 * folder included, which the writer judges by what it reaches. */
int as_output_is_link(const char *path, char *why, size_t whylen);

#endif
