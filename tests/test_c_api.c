/* The public C API used as a careless program would (an adversarial pass
 * over include/activeshell.h): every case is refused with a message that
 * names it, or gives what the header promises; none crashes, hangs or
 * answers nonsense. Built with the sanitizers too (make check-sanitize). */
#include "activeshell.h"
#include "activeshell_ode.h"
#include "as_axial.h"
#include "as_stability.h"
#include "tap.h"

#include <ctype.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int fires(as_shell *s, void *ud) { (*(int *)ud)++; return AS_HOOK_CONTINUE; }
static int fails(as_shell *s, void *ud) { return AS_HOOK_ERROR; }
static int pred_fails(as_shell *s, void *ud) { return -1; }
static int watch_nothing(as_shell *s, const as_crossing *c, int n, int initial, void *ud) { return AS_HOOK_CONTINUE; }
/* a hook that tries to step and relax its own running shell */
static int steps_itself(as_shell *s, void *ud)
{
    int *rc = ud;
    as_run_stats st;
    rc[0] = as_step(s);
    rc[1] = as_fire(s, 1e-9, 10, &st);
    return AS_HOOK_STOP;
}

/* A trigger of kind with one field set; the hook's add must be refused
 * with a message holding want (the trigger is then the caller's). */
static void refused_trigger(const char *what, as_trigger *t, const char *want)
{
    as_shell *s = test_globe(15, 28);
    int calls = 0;
    long long id = as_add_hook(s, AS_HOOK_AFTER_STEP, t, fires, &calls, NULL, 0, what);
    ok(id < 0 && strstr(as_error(s), want), "a trigger with %s is refused: %s", what, as_error(s));
    if (id < 0) as_trigger_free(t);
    as_free(s);
}

static void test_triggers(void)
{
    as_trigger *t = as_trigger_new(AS_TRIG_EVERY);
    t->n = 0; /* a division by zero at the first step (SIGFPE) */
    refused_trigger("EVERY n = 0", t, "n must be 1..2^62");
    t = as_trigger_new(AS_TRIG_PREDICATE); /* pred NULL: a NULL call */
    refused_trigger("PREDICATE and no function", t, "pred is NULL");
    double periods[] = {0, -1, NAN, INFINITY, 5e-324};
    for (int i = 0; i < 5; i++) {
        t = as_trigger_new(AS_TRIG_PERIOD);
        t->period = periods[i];
        char what[64];
        snprintf(what, sizeof what, "PERIOD %g", periods[i]);
        refused_trigger(what, t, "trigger period (a positive finite number)");
    }
    t = as_trigger_new(99);
    refused_trigger("kind 99", t, "trigger kind (unknown)");
    t = as_trigger_new(AS_TRIG_AND);
    t->a = as_trigger_new(AS_TRIG_ALWAYS);
    refused_trigger("AND without b", t, "AND and OR take a and b");
    t = as_trigger_new(AS_TRIG_AT);
    t->t0 = NAN;
    refused_trigger("AT NaN", t, "t0 finite");

    /* a == b: one node freed twice */
    as_shell *s = test_globe(15, 28);
    int calls = 0;
    t = as_trigger_new(AS_TRIG_OR);
    t->a = t->b = as_trigger_new(AS_TRIG_ALWAYS);
    ok(as_add_hook(s, AS_HOOK_AFTER_STEP, t, fires, &calls, NULL, 0, "twice") < 0 && strstr(as_error(s), "two places"),
       "a trigger whose a and b are one node is refused: %s", as_error(s));
    t->b = NULL;
    as_trigger_free(t);
    /* a tree that holds itself: depth counted to the limit, not for ever */
    t = as_trigger_new(AS_TRIG_NOT);
    t->a = t;
    ok(as_add_hook(s, AS_HOOK_AFTER_STEP, t, fires, &calls, NULL, 0, "loop") < 0 && strstr(as_error(s), "deeper"),
       "a trigger that holds itself is refused: %s", as_error(s));
    free(t);
    /* one trigger given to two hooks */
    t = as_trigger_new(AS_TRIG_EVERY);
    t->n = 2;
    long long a = as_add_hook(s, AS_HOOK_AFTER_STEP, t, fires, &calls, NULL, 0, "first");
    long long b = as_add_hook(s, AS_HOOK_AFTER_STEP, t, fires, &calls, NULL, 0, "second");
    ok(a > 0 && b < 0 && strstr(as_error(s), "belongs to one callback"), "a trigger already given to a hook is refused: %s",
       as_error(s));
    ok(as_add_hook(s, 0, NULL, NULL, NULL, NULL, 0, "none") < 0 && strstr(as_error(s), "fn is NULL"),
       "a hook without a function is named so: %s", as_error(s));
    ok(as_add_watch(s, AS_Q_CURVATURE, 0.1, 1, NULL, NULL, NULL, NULL, "none") < 0 && strstr(as_error(s), "fn is NULL"),
       "a watch without a function is named so: %s", as_error(s));
    as_free(s); /* frees the first hook's trigger once */
}

static void test_runs(void)
{
    as_shell *s = test_globe(15, 28);
    as_run_stats st;
    as_run_def nan_tmax = {NAN, 100, 0};
    ok(as_run(s, &nan_tmax, &st) == AS_EINVAL && st.reason == AS_STOP_ERROR && strstr(as_error(s), "tmax is NaN"),
       "as_run with tmax = NaN is refused (it never ended): %s", as_error(s));
    /* a hook that fails without a message: the run names it */
    long long id = as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, fails, NULL, NULL, 0, "my_observer");
    as_run_def one = {1, 0, 0};
    int rc = as_run(s, &one, &st);
    ok(rc == AS_ECALLBACK && strstr(as_error(s), "my_observer"), "a hook's error without a message is named: %s",
       as_error(s));
    as_remove(s, id);
    as_trigger *p = as_trigger_new(AS_TRIG_PREDICATE);
    p->pred = pred_fails;
    int calls = 0;
    as_add_hook(s, AS_HOOK_AFTER_STEP, p, fires, &calls, NULL, 0, "judged");
    rc = as_run(s, &one, &st);
    ok(rc == AS_ECALLBACK && strstr(as_error(s), "judged"), "a predicate's error is named by its hook: %s", as_error(s));
    as_free(s);
    s = test_globe(15, 28);
    int got[2] = {0, 0};
    as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, steps_itself, got, NULL, 0, "self");
    long before = as_step_count(s);
    as_run(s, &one, &st);
    ok(got[0] == AS_EBUSY && got[1] == AS_EBUSY && as_step_count(s) == before + 1,
       "a hook's as_step and as_fire on its own running shell: AS_EBUSY, the run's one step only (%d %d, %ld steps)",
       got[0], got[1], as_step_count(s) - before);
    as_free(s);

    /* FIRE from a state whose forces are NaN: diverged, never converged */
    double bad[] = {NAN, INFINITY};
    for (int i = 0; i < 2; i++) {
        s = test_globe(15, 28);
        as_set_pressure(s, bad[i]);
        rc = as_fire(s, 1e-9, 1000, &st);
        ok(rc == AS_EDIVERGED && st.reason == AS_STOP_DIVERGED, "as_fire at p = %g: diverged (it said converged after 0 iterations; rc %d, reason %s)",
           bad[i], rc, as_stop_name(st.reason));
        ok(isnan(as_max_force(s)), "as_max_force at p = %g is NaN, not 0 (%g)", bad[i], as_max_force(s));
        as_free(s);
    }
    s = test_globe(15, 28);
    memset(&st, 0x55, sizeof st);
    rc = as_fire(s, 0, 10, &st);
    ok(rc == AS_EINVAL && st.reason == AS_STOP_ERROR && st.steps == 0,
       "a refused as_fire fills its stats as a refused as_run does (reason %d)", st.reason);
    /* a divergence outside as_run gives no hint of its own */
    as_set_pressure(s, 1000);
    rc = AS_OK;
    for (int k = 0; k < 100000 && rc == AS_OK; k++) rc = as_step(s);
    ok(rc == AS_EDIVERGED && !strstr(as_error(s), "below 0"), "as_step's divergence outside a run: no 'try dt below 0': %s",
       as_error(s));
    as_free(s);
}

static void test_saves(void)
{
    void *buf;
    size_t len;
    char err[256];
    as_shell *s = test_globe(15, 28);
    as_set_pressure(s, NAN);
    ok(as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err) == AS_EINVAL && strstr(err, "would not load back"),
       "a state with p = NaN is not saved (its file was refused by the loader): %s", err);
    as_set_pressure(s, 0.1);
    as_dynamics d = as_get_dynamics(s);
    d.dt = 1e-320;
    ok(as_set_dynamics(s, &d) == AS_EINVAL && strstr(as_error(s), "normal double"),
       "a denormal dt is refused when set (the loader refused its file): %s", as_error(s));
    ok(as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err) == AS_OK, "a good state is saved");
    as_shell *back = NULL;
    int rc = as_load_mem(&back, buf, len, NULL, NULL, err, sizeof err);
    ok(rc == AS_OK, "and loads back%s%s", rc ? ": " : "", rc ? err : "");
    as_free(back);
    back = NULL;
    as_set_memory_cap(as_memory_in_use() + 1); /* no room for another shell */
    rc = as_load_mem(&back, buf, len, NULL, NULL, err, sizeof err);
    as_set_memory_cap(0);
    ok(rc == AS_ENOMEM && !back && strstr(err, "memory cap"), "a load over the memory cap is AS_ENOMEM, not a bad file: %s",
       err);
    free(buf);
    /* a watch's trigger changed after the watch took it (the struct is
     * the caller's): the save refuses what the loader would */
    as_trigger *t = as_trigger_new(AS_TRIG_EVERY);
    t->n = 3;
    as_add_watch(s, AS_Q_CURVATURE, 0.1, 1, t, watch_nothing, NULL, NULL, "edited");
    t->n = LONG_MAX;
    rc = as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "watch 'edited' would not load back"), "a watch's trigger edited past the loader's rules is not saved: %s", err);
    t->n = 3;
    rc = as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err);
    ok(rc == AS_OK, "and is saved once it is good again");
    if (rc == AS_OK) free(buf);
    as_free(s);
}

/* The workspaces made after the network are counted against the memory
 * cap and refused over it with a message naming it; each is given back. */
static void test_workspaces_counted(void)
{
    char err[256];
    as_shell *s = test_globe(15, 28), *c = NULL;
    size_t base = as_memory_in_use();
    long long id = as_add_watch(s, AS_Q_CURVATURE, 0.1, 1, NULL, watch_nothing, NULL, NULL, "w");
    ok(id >= 0 && as_memory_in_use() == base + (size_t)as_spring_count(s), "a watch's sides are counted (%zu bytes)",
       as_memory_in_use() - base);
    as_remove(s, id);
    ok(as_memory_in_use() == base, "and given back when it is removed");
    as_set_memory_cap(base + 10);
    id = as_add_watch(s, AS_Q_CURVATURE, 0.1, 1, NULL, watch_nothing, NULL, NULL, "w");
    ok(id < 0 && strstr(as_error(s), "watch: the memory cap of"), "a watch over the cap is refused: %s", as_error(s));
    int rc = as_clone_into(&c, s, err, sizeof err);
    ok(rc == AS_ENOMEM && !c && strstr(err, "clone: the memory cap of"), "a clone over the cap says so: %s", err);
    ok(as_clone(s) == NULL, "as_clone over the cap is NULL");
    as_set_integrator(s, AS_INT_DOPRI5);
    as_run_def d = {.tmax = 0.01};
    as_run_stats st;
    rc = as_run(s, &d, &st);
    ok(rc == AS_ENOMEM && strstr(as_error(s), ": the memory cap of"), "an adaptive method's stages over the cap (%d): %s",
       rc, as_error(s));
    as_set_memory_cap(0);
    rc = as_run(s, &d, &st);
    ok(rc == AS_OK && as_memory_in_use() > base, "under no cap the stages are made and counted (%zu bytes)",
       as_memory_in_use() - base);
    as_set_integrator(s, AS_INT_EXP);
    rc = as_run(s, &d, &st);
    if (as_set_threads(s, 2) == AS_OK) { /* an OpenMP build */
        as_set_threads(s, 1);
        as_set_memory_cap(as_memory_in_use() + 10);
        rc = as_set_threads(s, 2);
        ok(rc == AS_ENOMEM && strstr(as_error(s), "threads: the memory cap of"), "threads' rows over the cap: %s", as_error(s));
        as_set_memory_cap(0);
    } else {
        tap_skip("threads' rows over the cap", "a build without OpenMP");
    }
    rc = as_clone_into(&c, s, err, sizeof err);
    ok(rc == AS_OK && c, "a clone under no cap is made");
    as_free(c);
    as_free(s);
    size_t after = as_memory_in_use();
    s = test_globe(15, 28);
    as_free(s);
    ok(as_memory_in_use() == after, "a shell freed gives back all it took, its workspaces too");
}

static void test_globes_and_indices(void)
{
    as_shell *s = NULL;
    char err[256];
    double radii[] = {1e308, 1e-300, 5e-324, 1e31, 1e-31};
    for (int i = 0; i < 5; i++) {
        as_globe_def d = as_default_globe();
        d.R = radii[i];
        ok(as_globe(&s, &d, err, sizeof err) == AS_EINVAL && strstr(err, "1e-30..1e30"),
           "a globe of R = %g is refused (its areas and forces were 0, inf or NaN): %s", radii[i], err);
    }
    as_globe_def d = as_default_globe();
    d.ntheta = 1001, d.nphi = 2000; /* 2,000,002 vertices */
    ok(as_globe(&s, &d, err, sizeof err) == AS_EINVAL && strstr(err, "limit"), "2,000,002 vertices are over the limit: %s",
       err);
    s = test_globe(15, 28);
    ok(as_set_K(s, 812, 1) == AS_EINVAL && strstr(as_error(s), "spring 812 out of range 0..811"),
       "as_set_K counts from 0 in its message: %s", as_error(s));
    ok(as_set_K(s, INT_MAX, 1) == AS_EINVAL && as_set_l0(s, INT_MAX, 1) == AS_EINVAL && as_set_K(s, -1, 1) == AS_EINVAL,
       "as_set_K and as_set_l0 at INT_MAX and -1: refused, no overflow (%s)", as_error(s));
    ok(!strcmp(as_pole_name(99), "?") && !strcmp(as_pole_name(AS_POLE_RING), "ring"), "as_pole_name(99) is \"?\"");
    as_free(s);
}

static void test_vtk_fields(void)
{
    char dir[] = "/tmp/as_capi_XXXXXX", path[64];
    if (!mkdtemp(dir)) return;
    snprintf(path, sizeof path, "%s/f.vtp", dir);
    as_shell *s = test_globe(15, 28);
    const double *k = as_positions(s); /* a data set: a vector per vertex */
    const char *bad_name[] = {"a\"<b>&"};
    const double *arrays[] = {k};
    int rc1 = as_write_vtp_fields(s, path, 1, bad_name, arrays);
    ok(rc1 == AS_EINVAL && strstr(as_error(s), "holds"), "a data set named with markup is refused (it wrote bad XML): %s",
       as_error(s));
    int rc2 = as_write_vtp_fields(s, path, -1, NULL, NULL), rc3 = as_write_vtp_fields(s, path, 2, NULL, NULL);
    const char *no_name[] = {NULL};
    int rc4 = as_write_vtp_fields(s, path, 1, no_name, arrays);
    FILE *f = fopen(path, "r");
    ok(rc2 == AS_EINVAL && rc3 == AS_EINVAL && rc4 == AS_EINVAL && !f,
       "-1 data sets, NULL names, a NULL name: refused, nothing written (%s)", as_error(s));
    if (f) fclose(f);
    const char *good[] = {"K_copy"};
    ok(as_write_vtp_fields(s, path, 1, good, arrays) == AS_OK, "a good data set is written");
    remove(path);
    rmdir(dir);
    as_free(s);
}

/* ---- NULL: the header's rule, walked over the whole public API ---- */

/* The cases' calls as written (NULL_CASE's #call), so that every function
 * of the header taking a pointer can be looked for among them. */
static const char *null_calls[256];
static int nnull_calls;

/* One NULL given: the call's result is its failure value (cond) and the
 * message "want" ("FUNCTION: ARG is NULL") is in as_error(NULL) and, when
 * the call had one to write, in where (s->err or err; NULL: none). */
static void null_case(const char *call, int cond, const char *want, const char *where)
{
    if (nnull_calls < 256) null_calls[nnull_calls++] = call;
    const char *msg = as_error(NULL);
    int said = !want || (strstr(msg, want) && (!where || strstr(where, want)));
    ok(cond && said, "%s: refused (%s)%s%s", call, cond ? "its failure value" : "NOT its failure value",
       said ? "" : ", message missing; as_error(NULL) says: ", said ? "" : msg);
}
#define NULL_CASE(call, cond, want, where) null_case(#call, ((void)(call), (cond)), want, where)

static int hook_nothing(as_shell *s, void *ud) { return AS_HOOK_CONTINUE; }
static void ode_spring(void *ud, const double *x, double *f) { f[0] = -x[0], f[1] = -x[1]; }
static void header_walked(const char *path, const char *stop, int at_least);

static void test_null_arguments(void)
{
    as_shell *none = NULL, *s = test_globe(15, 28), *o = (as_shell *)1;
    const double *x = as_positions(s);
    double *f = calloc(3 * (size_t)as_vertex_count(s), sizeof *f), *chi = calloc((size_t)as_spring_count(s), sizeof *chi);
    double v3[3] = {0, 0, 0}, r;
    const double *p = (const double *)1;
    int a = 0, b = 0, i = 0;
    long long id;
    char err[256] = "", dir[] = "/tmp/as_null_XXXXXX", path[64];
    if (!mkdtemp(dir)) return;
    snprintf(path, sizeof path, "%s/n", dir);
    as_dynamics d = as_get_dynamics(s);
    as_numerics_def nd = as_default_numerics();
    as_run_def def = {1, 0, 0};
    as_run_stats st;
    as_trigger *t = as_trigger_new(AS_TRIG_ALWAYS);
    void *buf = NULL;
    size_t len = 0;
    const long *fast = (const long *)1;
    as_dynamics dz;
    as_numerics_def nz;
    as_numerics_stats sz;
    double times[1] = {0};
    const char *files[1] = {"a.vtp"}, *names[1] = {"u"};
    const double *data[1] = {x};
    /* a NULL shell: the reads */
    NULL_CASE(i = as_vertex_count(none), i == -1, "as_vertex_count: s is NULL", NULL);
    NULL_CASE(i = as_spring_count(none), i == -1, "as_spring_count: s is NULL", NULL);
    NULL_CASE(r = as_time(none), isnan(r), "as_time: s is NULL", NULL);
    NULL_CASE(i = (int)as_step_count(none), i == -1, "as_step_count: s is NULL", NULL);
    NULL_CASE(r = as_get_pressure(none), isnan(r), "as_get_pressure: s is NULL", NULL);
    NULL_CASE(as_set_pressure(none, 1), 1, "as_set_pressure: s is NULL", NULL);
    NULL_CASE(p = as_positions(none), !p, "as_positions: s is NULL", NULL);
    NULL_CASE(p = as_velocities(none), !p, "as_velocities: s is NULL", NULL);
    NULL_CASE(p = as_spring_constants(none), !p, "as_spring_constants: s is NULL", NULL);
    NULL_CASE(p = as_rest_lengths(none), !p, "as_rest_lengths: s is NULL", NULL);
    NULL_CASE(as_spring_ends(none, 0, &a, &b), a == -1 && b == -1, "as_spring_ends: s is NULL", NULL);
    NULL_CASE(dz = as_get_dynamics(none), dz.dt == 0 && dz.m == 0, "as_get_dynamics: s is NULL", NULL);
    NULL_CASE(i = (int)as_force_evals(none), i == -1, "as_force_evals: s is NULL", NULL);
    NULL_CASE(i = as_watch_bound(none), i == -1, "as_watch_bound: s is NULL", NULL);
    NULL_CASE(as_set_watch_bound(none, 1), 1, "as_set_watch_bound: s is NULL", NULL);
    NULL_CASE(i = as_callback_count(none), i == -1, "as_callback_count: s is NULL", NULL);
    NULL_CASE(p = (const double *)as_callback_at(none, 0), !p, "as_callback_at: s is NULL", NULL);
    NULL_CASE(i = as_watch_count(none), i == -1, "as_watch_count: s is NULL", NULL);
    NULL_CASE(p = (const double *)as_watch_at(none, 0), !p, "as_watch_at: s is NULL", NULL);
    NULL_CASE(i = as_pending_watches(none), i == -1, "as_pending_watches: s is NULL", NULL);
    NULL_CASE(i = as_pending_hooks(none), i == -1, "as_pending_hooks: s is NULL", NULL);
    NULL_CASE(i = as_spring_id(none, AS_LAT, 0, 0), i == -1, "as_spring_id: s is NULL", NULL);
    NULL_CASE(p = as_quantity(none, AS_Q_LENGTH), !p, "as_quantity: s is NULL", NULL);
    NULL_CASE(nz = as_get_numerics(none), nz.rtol == 0 && nz.atol == 0, "as_get_numerics: s is NULL", NULL);
    NULL_CASE(sz = as_get_numerics_stats(none), sz.accepted == 0 && isnan(sz.chatter_t), "as_get_numerics_stats: s is NULL", NULL);
    NULL_CASE(p = (const double *)as_switch_counts(none, &fast), !p && !fast, "as_switch_counts: s is NULL", NULL);
    /* the observables: NaN */
    NULL_CASE(r = as_area(none), isnan(r), "as_area: s is NULL", NULL);
    NULL_CASE(r = as_volume(none), isnan(r), "as_volume: s is NULL", NULL);
    NULL_CASE(r = as_pole_distance(none), isnan(r), "as_pole_distance: s is NULL", NULL);
    NULL_CASE(r = as_equatorial_radius(none), isnan(r), "as_equatorial_radius: s is NULL", NULL);
    NULL_CASE(r = as_aspect(none), isnan(r), "as_aspect: s is NULL", NULL);
    NULL_CASE(r = as_excited_fraction(none, AS_LAT), isnan(r), "as_excited_fraction: s is NULL", NULL);
    NULL_CASE(r = as_max_speed(none), isnan(r), "as_max_speed: s is NULL", NULL);
    NULL_CASE(r = as_shape_speed(none), isnan(r), "as_shape_speed: s is NULL", NULL);
    NULL_CASE(i = as_steady_now(none, 1e-6, 5), i == 0, "as_steady_now: s is NULL", NULL);
    NULL_CASE(r = as_kinetic_energy(none), isnan(r), "as_kinetic_energy: s is NULL", NULL);
    NULL_CASE(r = as_asymmetry(none), isnan(r), "as_asymmetry: s is NULL", NULL);
    NULL_CASE(r = as_max_force(none), isnan(r), "as_max_force: s is NULL", NULL);
    NULL_CASE(r = as_stable_dt(none), isnan(r), "as_stable_dt: s is NULL", NULL);
    NULL_CASE(r = as_spring_energy(none, x), isnan(r), "as_spring_energy: s is NULL", NULL);
    NULL_CASE(r = as_spring_energy(s, NULL), isnan(r), "as_spring_energy: x is NULL", NULL);
    NULL_CASE(as_com_velocity(none, v3), isnan(v3[0]) && isnan(v3[2]), "as_com_velocity: s is NULL", NULL);
    NULL_CASE(as_com_velocity(s, NULL), 1, "as_com_velocity: vc is NULL", NULL);
    NULL_CASE(as_net_force(none, v3), isnan(v3[1]), "as_net_force: s is NULL", NULL);
    NULL_CASE(as_net_force(s, NULL), 1, "as_net_force: fnet is NULL", as_error(s));
    /* forces and curvature: nothing written, but for x NULL: the vector
     * to fill is NaN, as the header's rule says (it was left as it was) */
    NULL_CASE(as_forces(none), 1, "as_forces: s is NULL", NULL);
    NULL_CASE(as_spring_forces(none, x, f), 1, "as_spring_forces: s is NULL", NULL);
    f[0] = f[3 * (size_t)as_vertex_count(s) - 1] = 0;
    NULL_CASE(as_spring_forces(s, NULL, f), isnan(f[0]) && isnan(f[3 * (size_t)as_vertex_count(s) - 1]), "as_spring_forces: x is NULL", as_error(s));
    NULL_CASE(as_spring_forces(s, x, NULL), 1, "as_spring_forces: f is NULL", as_error(s));
    NULL_CASE(as_pressure_forces(none, x, 0.1, f), 1, "as_pressure_forces: s is NULL", NULL);
    f[0] = f[3 * (size_t)as_vertex_count(s) - 1] = 0;
    NULL_CASE(as_pressure_forces(s, NULL, 0.1, f), isnan(f[0]) && isnan(f[3 * (size_t)as_vertex_count(s) - 1]), "as_pressure_forces: x is NULL", as_error(s));
    NULL_CASE(as_pressure_forces(s, x, 0.1, NULL), 1, "as_pressure_forces: f is NULL", as_error(s));
    NULL_CASE(as_curvature(none, x, 1, chi), 1, "as_curvature: s is NULL", NULL);
    chi[0] = chi[as_spring_count(s) - 1] = 0;
    NULL_CASE(as_curvature(s, NULL, 1, chi), isnan(chi[0]) && isnan(chi[as_spring_count(s) - 1]), "as_curvature: x is NULL", as_error(s));
    NULL_CASE(as_curvature(s, x, 1, NULL), 1, "as_curvature: chi is NULL", as_error(s));
    NULL_CASE(as_pole_curvature(none, x, 1, chi), 1, "as_pole_curvature: s is NULL", NULL);
    NULL_CASE(as_pole_curvature(s, NULL, 1, chi), 1, "as_pole_curvature: x is NULL", NULL);
    NULL_CASE(as_pole_curvature(s, x, 1, NULL), 1, "as_pole_curvature: chi is NULL", NULL);
    /* the setters and actions: AS_EINVAL */
    NULL_CASE(i = as_set_dynamics(none, &d), i == AS_EINVAL, "as_set_dynamics: s is NULL", NULL);
    NULL_CASE(i = as_set_dynamics(s, NULL), i == AS_EINVAL, "as_set_dynamics: d is NULL", as_error(s));
    NULL_CASE(i = as_set_vertex(none, 0, v3, NULL), i == AS_EINVAL, "as_set_vertex: s is NULL", NULL);
    NULL_CASE(i = as_set_K(none, 0, 1), i == AS_EINVAL, "as_set_K: s is NULL", NULL);
    NULL_CASE(i = as_set_l0(none, 0, 1), i == AS_EINVAL, "as_set_l0: s is NULL", NULL);
    NULL_CASE(as_touch_positions(none), 1, "as_touch_positions: s is NULL", NULL);
    NULL_CASE(i = as_set_threads(none, 1), i == AS_EINVAL, "as_set_threads: s is NULL", NULL);
    NULL_CASE(i = as_set_integrator(none, AS_INT_EXP), i == AS_EINVAL, "as_set_integrator: s is NULL", NULL);
    NULL_CASE(i = as_mark_velocity_full(none), i == AS_EINVAL, "as_mark_velocity_full: s is NULL", NULL);
    NULL_CASE(i = as_set_numerics(none, &nd), i == AS_EINVAL, "as_set_numerics: s is NULL", NULL);
    NULL_CASE(i = as_set_numerics(s, NULL), i == AS_EINVAL, "as_set_numerics: d is NULL", as_error(s));
    NULL_CASE(i = as_step(none), i == AS_EINVAL, "as_step: s is NULL", NULL);
    memset(&st, 0x55, sizeof st);
    NULL_CASE(i = as_run(none, &def, &st), i == AS_EINVAL && st.reason == AS_STOP_ERROR && st.steps == 0, "as_run: s is NULL", NULL);
    NULL_CASE(i = as_stop_at(none, 1, "x"), i == AS_EINVAL, "as_stop_at: s is NULL", NULL);
    memset(&st, 0x55, sizeof st);
    NULL_CASE(i = as_run(s, NULL, &st), i == AS_EINVAL && st.reason == AS_STOP_ERROR, "as_run: def is NULL", as_error(s));
    memset(&st, 0x55, sizeof st);
    NULL_CASE(i = as_fire(none, 1e-6, 10, &st), i == AS_EINVAL && st.reason == AS_STOP_ERROR, "as_fire: s is NULL", NULL);
    NULL_CASE(id = as_add_hook(none, AS_HOOK_AFTER_STEP, NULL, hook_nothing, NULL, NULL, 0, "h"), id == -1, "as_add_hook: s is NULL", NULL);
    NULL_CASE(id = as_add_hook_from(none, AS_HOOK_AFTER_STEP, NULL, hook_nothing, NULL, NULL, 0, "h", "f.lua:1"), id == -1, "as_add_hook_from: s is NULL", NULL);
    NULL_CASE(id = as_add_watch(none, AS_Q_CURVATURE, 0.1, 1, NULL, watch_nothing, NULL, NULL, "w"), id == -1, "as_add_watch: s is NULL", NULL);
    NULL_CASE(i = as_remove(none, 1), i == AS_EINVAL, "as_remove: s is NULL", NULL);
    NULL_CASE(i = as_trigger_fires(none, t), i == -1, "as_trigger_fires: s is NULL", NULL);
    NULL_CASE(i = as_trigger_check(t, NULL, 2, err, sizeof err), i == AS_EINVAL, "as_trigger_check: others is NULL", err);
    /* the lifecycle: out and the source */
    NULL_CASE(i = as_globe(NULL, NULL, err, sizeof err), i == AS_EINVAL, "as_globe: out is NULL", err);
    NULL_CASE(o = as_clone(none), !o, "as_clone: src is NULL", NULL);
    o = (as_shell *)1;
    NULL_CASE(i = as_clone_into(&o, none, err, sizeof err), i == AS_EINVAL && !o, "as_clone_into: src is NULL", err);
    NULL_CASE(i = as_clone_into(NULL, s, err, sizeof err), i == AS_EINVAL, "as_clone_into: out is NULL", err);
    /* files */
    NULL_CASE(i = as_write_vtk(none, path, NULL, 0), i == AS_EINVAL, "as_write_vtk: s is NULL", NULL);
    NULL_CASE(i = as_write_vtp(none, path), i == AS_EINVAL, "as_write_vtp: s is NULL", NULL);
    NULL_CASE(i = as_write_vtp(s, NULL), i == AS_EINVAL, "as_write_vtp: path is NULL", as_error(s));
    NULL_CASE(i = as_write_vtk_fields(none, path, NULL, 0, 1, names, data), i == AS_EINVAL, "as_write_vtk_fields: s is NULL", NULL);
    NULL_CASE(i = as_write_vtp_fields(none, path, 1, names, data), i == AS_EINVAL, "as_write_vtp_fields: s is NULL", NULL);
    NULL_CASE(i = as_write_vtp_fields(s, NULL, 1, names, data), i == AS_EINVAL, "as_write_vtp_fields: path is NULL", as_error(s));
    /* the function called is named, not the one it calls (as_write_pvd_parts) */
    NULL_CASE(i = as_write_pvd(NULL, 1, times, files, err, sizeof err), i == AS_EINVAL, "as_write_pvd: path is NULL", err);
    NULL_CASE(i = as_write_pvd(path, 1, NULL, files, err, sizeof err), i == AS_EINVAL, "as_write_pvd: times is NULL", err);
    NULL_CASE(i = as_write_pvd(path, 1, times, NULL, err, sizeof err), i == AS_EINVAL, "as_write_pvd: files is NULL", err);
    NULL_CASE(i = as_write_pvd_parts(NULL, 1, times, files, NULL, err, sizeof err), i == AS_EINVAL, "as_write_pvd_parts: path is NULL", err);
    /* an array of data sets given a count but no pointer: by the rule too,
     * in as_error(NULL) (it was only "write_vtk: 1 data sets without ...") */
    NULL_CASE(i = as_write_vtk_fields(s, path, NULL, 0, 1, NULL, data), i == AS_EINVAL, "as_write_vtk_fields: names is NULL", as_error(s));
    NULL_CASE(i = as_write_vtk_fields(s, path, NULL, 0, 1, names, NULL), i == AS_EINVAL, "as_write_vtk_fields: data is NULL", as_error(s));
    NULL_CASE(i = as_write_vtp_fields(s, path, 1, NULL, data), i == AS_EINVAL, "as_write_vtp_fields: names is NULL", as_error(s));
    NULL_CASE(i = as_save(s, path, NULL, 4, err, sizeof err), i == AS_EINVAL, "as_save: extra is NULL", err);
    NULL_CASE(i = as_save_mem(s, NULL, 4, &buf, &len, err, sizeof err), i == AS_EINVAL && !buf, "as_save_mem: extra is NULL", err);
    NULL_CASE(i = as_write_pvd_parts(path, 1, times, NULL, NULL, err, sizeof err), i == AS_EINVAL, "as_write_pvd_parts: files is NULL", err);
    NULL_CASE(i = as_export_npz(none, path), i == AS_EINVAL, "as_export_npz: s is NULL", NULL);
    NULL_CASE(i = as_export_npz(s, NULL), i == AS_EINVAL, "as_export_npz: path is NULL", as_error(s));
    NULL_CASE(i = as_save(none, path, NULL, 0, err, sizeof err), i == AS_EINVAL, "as_save: s is NULL", err);
    NULL_CASE(i = as_save(s, NULL, NULL, 0, err, sizeof err), i == AS_EINVAL, "as_save: path is NULL", err);
    NULL_CASE(i = as_save_mem(none, NULL, 0, &buf, &len, err, sizeof err), i == AS_EINVAL && !buf, "as_save_mem: s is NULL", err);
    NULL_CASE(i = as_save_mem(s, NULL, 0, NULL, &len, err, sizeof err), i == AS_EINVAL, "as_save_mem: out is NULL", err);
    NULL_CASE(i = as_save_mem(s, NULL, 0, &buf, NULL, err, sizeof err), i == AS_EINVAL && !buf, "as_save_mem: out_len is NULL", err);
    NULL_CASE(i = as_load(NULL, path, NULL, NULL, err, sizeof err), i == AS_EINVAL, "as_load: out is NULL", err);
    o = (as_shell *)1;
    NULL_CASE(i = as_load(&o, NULL, NULL, NULL, err, sizeof err), i == AS_EINVAL && !o, "as_load: path is NULL", err);
    NULL_CASE(i = as_load_mem(NULL, x, 64, NULL, NULL, err, sizeof err), i == AS_EINVAL, "as_load_mem: out is NULL", err);
    o = (as_shell *)1;
    NULL_CASE(i = as_load_mem(&o, NULL, 64, NULL, NULL, err, sizeof err), i == AS_EINVAL && !o, "as_load_mem: data is NULL", err);
    NULL_CASE(i = as_restore_watches(none, err, sizeof err), i == -1, "as_restore_watches: s is NULL", err);
    NULL_CASE(len = (size_t)as_checksum(NULL, 4), len == 0, "as_checksum: data is NULL", NULL);
    /* names */
    NULL_CASE(i = as_pole_from_name(NULL), i == -1, "as_pole_from_name: name is NULL", NULL);
    NULL_CASE(i = as_integrator_from_name(NULL), i == -1, "as_integrator_from_name: name is NULL", NULL);
    NULL_CASE(i = as_quantity_from_name(NULL), i == -1, "as_quantity_from_name: name is NULL", NULL);
    /* as_axial.h and as_stability.h, by the same rule */
    as_stability sr;
    NULL_CASE(i = as_set_symmetry(none, AS_SYM_AXIAL), i == AS_EINVAL, "as_set_symmetry: s is NULL", NULL);
    NULL_CASE(i = as_get_symmetry(none), i == -1, "as_get_symmetry: s is NULL", NULL);
    NULL_CASE(i = as_symmetry_from_name(NULL), i == -1, "as_symmetry_from_name: name is NULL", NULL);
    a = 1;
    NULL_CASE(r = as_symmetry_error(none, &a), isnan(r) && a == 0, "as_symmetry_error: s is NULL", NULL);
    NULL_CASE(as_jacobian(none, x, f), 1, "as_jacobian: s is NULL", NULL);
    size_t n3 = 3 * (size_t)as_vertex_count(s);
    double *J = calloc(n3 * n3, sizeof *J);
    NULL_CASE(as_jacobian(s, NULL, J), J && isnan(J[0]) && isnan(J[n3 * n3 - 1]), "as_jacobian: x is NULL", NULL);
    free(J);
    NULL_CASE(as_jacobian(s, x, NULL), 1, "as_jacobian: J is NULL", NULL);
    memset(&sr, 0x55, sizeof sr);
    NULL_CASE(i = as_stability_compute(none, NULL, &sr), i == AS_EINVAL && !sr.lam_re, "as_stability_compute: s is NULL", NULL);
    NULL_CASE(i = as_stability_compute(s, NULL, NULL), i == AS_EINVAL, "as_stability_compute: r is NULL", as_error(s));
    NULL_CASE(as_stability_free(NULL), 1, NULL, NULL);
    /* the wedge kernel (as_axial.h) and activeshell_ode.h, for tests and small models, by the same rule */
    as_axial *w = as_axial_new(s), *wbad = NULL;
    as_shell *other = test_globe(13, 28);
    size_t nw3 = 3 * ((size_t)14 + 2); /* 14 rings and the poles */
    double *wx = calloc(nw3, sizeof *wx), *wf = calloc(nw3, sizeof *wf);
    ok(w && wx && wf && other, "a wedge, its rows and a network of other rings made");
    NULL_CASE(wbad = as_axial_new(none), !wbad, "as_axial_new: s is NULL", NULL);
    NULL_CASE(as_axial_forces(none, w, wx, wf), isnan(wf[0]) && isnan(wf[nw3 - 1]), "as_axial_forces: s is NULL", NULL);
    wf[0] = 0;
    NULL_CASE(as_axial_forces(s, NULL, wx, wf), isnan(wf[0]) && isnan(wf[nw3 - 1]), "as_axial_forces: a is NULL", NULL);
    NULL_CASE(as_axial_forces(s, w, NULL, wf), isnan(wf[0]), "as_axial_forces: w is NULL", NULL);
    NULL_CASE(as_axial_forces(s, w, wx, NULL), 1, "as_axial_forces: f is NULL", NULL);
    NULL_CASE(as_axial_forces(other, w, wx, wf), isnan(wf[0]), "as_axial_forces: the wedge was made for 14 rings of 28, the shell has 12 of 28", NULL);
    NULL_CASE(as_axial_pack(none, w, x, wx), 1, "as_axial_pack: s is NULL", NULL);
    NULL_CASE(as_axial_pack(s, NULL, x, wx), 1, "as_axial_pack: a is NULL", NULL);
    NULL_CASE(as_axial_pack(s, w, NULL, wx), 1, "as_axial_pack: x is NULL", NULL);
    NULL_CASE(as_axial_pack(s, w, x, NULL), 1, "as_axial_pack: w is NULL", NULL);
    NULL_CASE(as_axial_expand(none, w, wx, f), 1, "as_axial_expand: s is NULL", NULL);
    NULL_CASE(as_axial_expand(s, NULL, wx, f), 1, "as_axial_expand: a is NULL", NULL);
    NULL_CASE(as_axial_expand(s, w, NULL, f), 1, "as_axial_expand: w is NULL", NULL);
    NULL_CASE(as_axial_expand(s, w, wx, NULL), 1, "as_axial_expand: x is NULL", NULL);
    NULL_CASE(i = as_axial_run(none, w, 1), i == AS_EINVAL, "as_axial_run: s is NULL", NULL);
    NULL_CASE(i = as_axial_run(s, NULL, 1), i == AS_EINVAL, "as_axial_run: a is NULL", as_error(s));
    NULL_CASE(i = as_axial_run(other, w, 1), i == AS_EINVAL, "as_axial_run: the wedge was made for 14 rings of 28, the shell has 12 of 28", as_error(other));
    NULL_CASE(as_axial_free(NULL), 1, NULL, NULL);
    as_axial_free(w);
    as_free(other);
    free(wx), free(wf);
    double ox[2] = {1, 0}, ov[2] = {0, 0}, of[2], ow[AS_ODE_WORK(2)];
    as_ode ode = {2, 1, 6, 0, ox, ov, of, 0, NULL, NULL, ow, 0, 1, NULL};
    NULL_CASE(i = as_ode_step(NULL, AS_INT_EXP, 0.01), i == AS_EINVAL, "as_ode_step: o is NULL", NULL);
    NULL_CASE(i = as_ode_step(&ode, AS_INT_EXP, 0.01), i == AS_EINVAL && ode.t == 0, "as_ode_step: o->force is NULL", NULL);
    as_adapt *ad = as_adapt_new(AS_INT_DOPRI5, 2), *ad3 = as_adapt_new(AS_INT_DOPRI5, 3);
    double h = 0.01;
    NULL_CASE(i = as_adapt_step(NULL, &ode, &h, 1), i == AS_EINVAL, "as_adapt_step: a is NULL", NULL);
    NULL_CASE(i = as_adapt_step(ad, NULL, &h, 1), i == AS_EINVAL, "as_adapt_step: o is NULL", NULL);
    NULL_CASE(i = as_adapt_step(ad, &ode, NULL, 1), i == AS_EINVAL, "as_adapt_step: hp is NULL", NULL);
    NULL_CASE(i = as_adapt_step(ad, &ode, &h, 1), i == AS_EINVAL && ode.t == 0, "as_adapt_step: o->force is NULL", NULL);
    ode.force = ode_spring;
    ode.x = NULL;
    NULL_CASE(i = as_adapt_step(ad, &ode, &h, 1), i == AS_EINVAL && ode.t == 0, "as_adapt_step: o->x is NULL", NULL);
    ode.x = ox;
    NULL_CASE(i = as_adapt_step(ad3, &ode, &h, 1), i == AS_EINVAL && ode.t == 0,
              "as_adapt_step: the system has 2 coordinates, the pair was made for 3", NULL);
    NULL_CASE(as_adapt_set(NULL, 1e-6, 1e-9, 1), 1, "as_adapt_set: a is NULL", NULL);
    NULL_CASE(as_adapt_dense(NULL, 0, ox, ov), ox[0] == 1, "as_adapt_dense: a is NULL", NULL);
    as_adapt_stats ast = {1, 1, 1, 1};
    NULL_CASE(ast = as_adapt_get_stats(NULL), ast.accepted == 0 && ast.h == 0, "as_adapt_get_stats: a is NULL", NULL);
    NULL_CASE(as_adapt_free(NULL), 1, NULL, NULL);
    /* controls: the same calls with every pointer given work; a pair needs no workspace */
    ode.work = NULL;
    i = as_adapt_step(ad, &ode, &h, 1);
    ok(i == AS_OK && ode.t > 0, "as_adapt_step with every pointer given, and no workspace, steps (t = %g)", ode.t);
    NULL_CASE(i = as_ode_step(&ode, AS_INT_EXP, 0.01), i == AS_EINVAL, "as_ode_step: o->work is NULL", NULL);
    ode.work = ow;
    i = as_ode_step(&ode, AS_INT_EXP, 0.01);
    ok(i == AS_OK, "as_ode_step with every pointer given steps");
    as_adapt_free(ad), as_adapt_free(ad3);
    /* the NULLs the header allows: free(NULL)'s no-ops, no trigger, no message buffer */
    NULL_CASE(as_free(NULL), 1, NULL, NULL);
    NULL_CASE(as_trigger_free(NULL), 1, NULL, NULL);
    NULL_CASE(as_trigger_reset(NULL, 0), 1, NULL, NULL);
    NULL_CASE(i = as_trigger_depth(NULL), i == 0, NULL, NULL);
    NULL_CASE(i = as_trigger_check(NULL, NULL, 0, NULL, 0), i == AS_OK, NULL, NULL);
    NULL_CASE(p = (const double *)as_error(NULL), p && strstr((const char *)p, "is NULL"), NULL, NULL);
    NULL_CASE(i = as_set_vertex(s, 0, NULL, NULL), i == AS_OK, NULL, NULL);
    as_globe_def bad = {-1, 15, 28};
    o = (as_shell *)1;
    NULL_CASE(i = as_globe(&o, &bad, NULL, 256), i == AS_EINVAL && !o, NULL, NULL);
    NULL_CASE(i = as_load(&o, "/nonexistent/as_null", NULL, NULL, NULL, 0), i == AS_EIO && !o, NULL, NULL);
    o = NULL;
    NULL_CASE(i = as_clone_into(&o, s, NULL, 0), i == AS_OK && o, NULL, NULL);
    as_free(o);
    NULL_CASE(i = as_run(s, &def, NULL), i == AS_OK && as_time(s) >= 1 - 1e-9, NULL, NULL);
    ok(access(path, F_OK) != 0, "no call given a NULL wrote a file");
    remove(path);
    rmdir(dir);
    as_trigger_free(t);
    free(f), free(chi);
    as_free(s);

    /* every function of the public headers that takes a pointer is among
     * the cases */
    header_walked("include/activeshell.h", NULL, 80);
    header_walked("include/as_stability.h", NULL, 4);
    header_walked("include/as_axial.h", NULL, 9);
    header_walked("include/activeshell_ode.h", NULL, 6);
}

/* The functions of a header (up to the comment holding stop) that take a
 * pointer: each must be called by a NULL case. */
static void header_walked(const char *path, const char *stop, int at_least)
{
    FILE *h = fopen(path, "r");
    if (!h) {
        tap_skip("every function of a header that takes a pointer is walked", "the header is not found from here");
        return;
    }
    static char text[65536];
    size_t n = fread(text, 1, sizeof text - 1, h);
    fclose(h);
    text[n] = 0;
    char *end = stop ? strstr(text, stop) : NULL;
    if (end) *end = 0;
    for (char *c = strstr(text, "/*"); c; c = strstr(c, "/*")) { /* comments out */
        char *e = strstr(c + 2, "*/");
        size_t k = e ? (size_t)(e + 2 - c) : strlen(c);
        memset(c, ' ', k);
    }
    int listed = 0, missing = 0;
    char first[64] = "";
    for (char *c = text; (c = strstr(c, "as_")); c++) {
        if (c > text && (isalnum((unsigned char)c[-1]) || c[-1] == '_' || c[-1] == '(')) continue; /* (*as_hook_fn) */
        size_t k = 3;
        while (isalnum((unsigned char)c[k]) || c[k] == '_') k++;
        if (c[k] != '(' || k >= sizeof first) continue;
        char *close = strchr(c + k, ')');
        if (!close || !memchr(c + k, '*', (size_t)(close - c - k))) continue; /* no pointer taken */
        char name[64];
        memcpy(name, c, k + 1), name[k + 1] = 0; /* "as_run(" */
        listed++;
        int found = 0;
        for (int j = 0; j < nnull_calls && !found; j++) {
            const char *at = strstr(null_calls[j], name);
            found = at && (at == null_calls[j] || !(isalnum((unsigned char)at[-1]) || at[-1] == '_'));
        }
        if (!found && !missing++) snprintf(first, sizeof first, "%s", name);
    }
    ok(listed >= at_least && !missing, "the cases call each of %s's %d functions taking a pointer with a NULL (%d missing%s%s)",
       path, listed, missing, missing ? ", the first " : "", first);
}

/* ---- callbacks that change the run under it ---- */

static int frees_itself(as_shell *s, void *ud)
{
    as_free(s); /* refused: the run would step a freed network */
    (*(int *)ud)++;
    return AS_HOOK_CONTINUE;
}
static int edits_run(as_shell *s, void *ud)
{
    as_run_def *d = ud;
    d->tmax = NAN; /* the run's end, changed under it */
    d->max_steps = 0;
    return as_step_count(s) > 3000 ? AS_HOOK_STOP : AS_HOOK_CONTINUE; /* a safety net, were the edit taken */
}
/* ud: the trigger another hook holds; edited past the rules at step 5 */
static int edits_trigger(as_shell *s, void *ud)
{
    as_trigger *t = ud;
    if (as_step_count(s) == 5) {
        if (t->kind == AS_TRIG_EVERY) t->n = 0;
        else t->a = t; /* a NOT that holds itself */
    }
    return AS_HOOK_CONTINUE;
}

/* ud: a trigger another hook holds, an OR of two leaves; at step 5 edited
 * to hold itself on both sides (k = 0), or grown within the rules: a leaf
 * made an AND of two (k = 1) */
static int edits_or(as_shell *s, void *ud)
{
    as_trigger *t = ud;
    if (as_step_count(s) == 5 && t->kind == AS_TRIG_OR && t->b->kind == AS_TRIG_ALWAYS) {
        if (t->a->kind == AS_TRIG_BEFORE) { /* grown */
            as_trigger *g = as_trigger_new(AS_TRIG_AND);
            g->a = as_trigger_new(AS_TRIG_ALWAYS), g->b = as_trigger_new(AS_TRIG_ALWAYS);
            as_trigger_free(t->b);
            t->b = g;
        } else {
            as_trigger_free(t->a), as_trigger_free(t->b);
            t->a = t->b = t;
        }
    }
    return AS_HOOK_CONTINUE;
}

static void test_callbacks_change_the_run(void)
{
    as_shell *s = test_globe(15, 28);
    int calls = 0;
    as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, frees_itself, &calls, NULL, 0, "freer");
    as_run_def one = {0.005, 0, 0};
    as_run_stats st;
    int rc = as_run(s, &one, &st);
    ok(rc == AS_OK && calls == 5 && as_step_count(s) == 5 && strstr(as_error(NULL), "as_free: the shell is running"),
       "a hook's as_free of its own running shell is refused, the run goes on (rc %d, %d calls, %ld steps): %s", rc, calls,
       as_step_count(s), as_error(NULL));
    as_free(s); /* and freed after the run, once */

    s = test_globe(15, 28);
    as_run_def d = {1, 0, 0};
    as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, edits_run, &d, NULL, 0, "editor");
    rc = as_run(s, &d, &st);
    ok(rc == AS_OK && st.reason == AS_STOP_TMAX && st.steps == 1000,
       "a hook that sets the run's tmax to NaN does not change the run's end (it ran on; %s after %ld steps)",
       as_stop_name(st.reason), st.steps);
    as_free(s);

    for (int k = 0; k < 2; k++) {
        s = test_globe(15, 28);
        as_trigger *t = as_trigger_new(k ? AS_TRIG_NOT : AS_TRIG_EVERY), *at = as_trigger_new(AS_TRIG_AT);
        at->t0 = 1e9;
        if (k) t->a = at;
        else t->n = 2;
        as_add_hook(s, AS_HOOK_AFTER_STEP, t, fires, &calls, NULL, 0, "edited");
        as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, edits_trigger, t, NULL, 0, "editor");
        as_run_def ten = {INFINITY, 10, 0};
        rc = as_run(s, &ten, &st);
        ok(rc == AS_ECALLBACK && st.reason == AS_STOP_ERROR && as_step_count(s) == 6 &&
               strstr(as_error(s), k ? "hook 'edited': its trigger was changed after it was taken: nested deeper"
                                     : "hook 'edited': its trigger was changed after it was taken: trigger 'every' (n must"),
           "a hook's trigger edited mid-run (%s) stops the run naming it (it %s): %s", k ? "a NOT holding itself" : "every n = 0",
           k ? "recursed until the stack overflowed" : "divided by zero, SIGFPE", as_error(s));
        if (k) { /* a tree holding itself: the shell's as_free leaves it to its owner (it recursed for ever) */
            as_free(s);
            t->a = at; /* its own AT, which the edit lost */
            as_trigger_free(t);
        } else {
            as_trigger_free(at);
            as_free(s);
        }
    }
    /* an OR edited to hold itself on both sides: each walk (reads_state,
     * then the firing) took both ways at each of 64 levels, 2^64 paths, a
     * run that never ended; one grown within the rules goes on */
    for (int k = 0; k < 2; k++) {
        s = test_globe(15, 28);
        as_trigger *t = as_trigger_new(AS_TRIG_OR);
        t->a = as_trigger_new(k ? AS_TRIG_BEFORE : AS_TRIG_AT), t->b = as_trigger_new(AS_TRIG_ALWAYS);
        t->a->t0 = 1e9;
        calls = 0;
        as_add_hook(s, AS_HOOK_AFTER_STEP, t, fires, &calls, NULL, 0, "edited");
        as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, edits_or, t, NULL, 0, "editor");
        as_run_def ten = {INFINITY, 10, 0};
        double t0 = as_now();
        rc = as_run(s, &ten, &st);
        if (k)
            ok(rc == AS_OK && as_step_count(s) == 10 && calls == 10,
               "a hook's trigger grown within the rules mid-run is followed (rc %d, %ld steps, %d calls): %s", rc,
               as_step_count(s), calls, as_error(s));
        else
            ok(rc == AS_ECALLBACK && as_step_count(s) == 6 && as_now() - t0 < 10 &&
                   strstr(as_error(s), "hook 'edited': its trigger was changed after it was taken: nested deeper"),
               "a hook's trigger edited mid-run to an OR holding itself twice stops the run naming it (it ran for ever): %s",
               as_error(s));
        if (!k) {
            /* never walked again: a second run is refused at once, and the
             * shell's as_free leaves the tree to its owner (as_trigger_free
             * followed it for ever) */
            rc = as_run(s, &ten, &st);
            ok(rc == AS_ECALLBACK && as_step_count(s) == 7 && strstr(as_error(s), "hold itself or a node twice"),
               "... a second run is refused without walking it: %s", as_error(s));
            as_free(s);
            t->a = t->b = NULL;
            as_trigger_free(t);
        } else {
            as_free(s);
        }
    }
    /* taken so: a chain of 60 ORs each holding the next twice (2^60 paths;
     * its depth and its walk were followed down every one) is refused */
    s = test_globe(15, 28);
    as_trigger *chain[60];
    for (int k = 59; k >= 0; k--) {
        chain[k] = as_trigger_new(k == 59 ? AS_TRIG_ALWAYS : AS_TRIG_OR);
        if (k < 59) chain[k]->a = chain[k]->b = chain[k + 1];
    }
    double t0 = as_now();
    long long id = as_add_hook(s, AS_HOOK_AFTER_STEP, chain[0], fires, &calls, NULL, 0, "chain");
    ok(id < 0 && as_now() - t0 < 10 && strstr(as_error(s), "one node in two places"),
       "a trigger of 60 ORs each holding one node twice is refused at once: %s", as_error(s));
    /* the same chain met outside a run: its depth asked, and a watch's
     * tree edited into it saved; both walked every path (2^60) before
     * (alarm: a walk that never ends fails the test, not CI's clock) */
    alarm(60);
    t0 = as_now();
    int depth = as_trigger_depth(chain[0]);
    ok(depth > AS_TRIGGER_MAX_DEPTH && as_now() - t0 < 10,
       "as_trigger_depth of that chain is 'too deep' at once (%d, %.3f s)", depth, as_now() - t0);
    as_trigger *root = as_trigger_new(AS_TRIG_OR), *l = as_trigger_new(AS_TRIG_ALWAYS), *r = as_trigger_new(AS_TRIG_ALWAYS);
    root->a = l, root->b = r;
    id = as_add_watch(s, AS_Q_CURVATURE, 0.1, 1, root, watch_nothing, NULL, NULL, "shared");
    root->a = root->b = chain[0]; /* the struct is the caller's to write */
    void *buf = NULL;
    size_t len = 0;
    char err[256] = "";
    t0 = as_now();
    rc = id >= 0 ? as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err) : AS_OK;
    ok(id >= 0 && rc == AS_EINVAL && strstr(err, "would not load back") && as_now() - t0 < 10,
       "a watch's trigger edited to share nodes is not saved, at once (%.3f s): %s", as_now() - t0, err);
    if (rc == AS_OK) free(buf);
    alarm(0);
    root->a = l, root->b = r;
    as_free(s); /* frees root, l and r with the watch */
    for (int k = 0; k < 60; k++) free(chain[k]);
}

/* ---- how long as_callback_at's record stays where it is ---- */

/* The header: until a call that may add or remove a callback (or runs, or
 * frees); any other call leaves it. Checked here: the pointers of every
 * record are the same after reads, setters, forces, a save and a clone;
 * as_remove moves the later records down one (a pointer taken before then
 * holds the next record); an add past the array's room gives records that
 * are taken again by index. */
static void test_callback_at_lifetime(void)
{
    as_shell *s = test_globe(15, 28);
    int calls = 0;
    as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, fires, &calls, NULL, 0, "a");
    long long b = as_add_hook(s, AS_HOOK_BEFORE_FORCE, NULL, fires, &calls, NULL, 0, "b");
    as_add_watch(s, AS_Q_CURVATURE, 0.2, 1, NULL, watch_nothing, NULL, NULL, "w");
    as_callback *p[3];
    for (int i = 0; i < 3; i++) p[i] = as_callback_at(s, i);
    as_watch *w = as_watch_at(s, 0);
    /* calls that neither add, remove, run nor free */
    char err[256];
    void *buf = NULL;
    size_t len = 0;
    as_set_pressure(s, 0.05);
    as_forces(s);
    as_quantity(s, AS_Q_CURVATURE);
    as_set_K(s, 3, 0.5);
    as_callback_count(s);
    as_watch_count(s);
    as_save_mem(s, "x", 1, &buf, &len, err, sizeof err);
    free(buf);
    as_shell *c = as_clone(s);
    as_free(c);
    int same = w == p[2];
    for (int i = 0; i < 3; i++) same &= as_callback_at(s, i) == p[i];
    ok(same && as_watch_at(s, 0) == w, "as_callback_at's records stay where they are across reads, setters, forces, a save and a clone");
    ok(as_remove(s, b) == AS_OK && as_callback_at(s, 1) == p[1] && as_watch_at(s, 0) == p[1] && as_callback_at(s, 2) == NULL,
       "as_remove outside a run moves the later records down one: the watch's pointer of before is stale, the hook's now holds the watch");
    for (int i = 0; i < 40; i++) as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, fires, &calls, NULL, 0, "more");
    int fresh = as_callback_count(s) == 42;
    for (int i = 0; i < 42; i++) fresh &= as_callback_at(s, i) != NULL;
    ok(fresh && as_watch_at(s, 0) == as_callback_at(s, 1), "after adds past the array's room, every record taken again by index (42)");
    as_free(s);
}

/* ---- the messages count as the API does: from 0 ---- */

static void test_index_base(void)
{
    as_shell *s = test_globe(15, 28);
    int nv = as_vertex_count(s);
    double v[3] = {0, 0, 1e200}, x[3];
    int rc = as_set_vertex(s, nv, v, NULL);
    ok(rc == AS_EINVAL && strstr(as_error(s), "vertex 394 out of range 0..393"), "a range message counts from 0: %s", as_error(s));
    as_set_vertex(s, 77, NULL, v);
    for (int k = 0; k < 10 && rc != AS_EDIVERGED; k++) rc = as_step(s);
    ok(rc == AS_EDIVERGED && strstr(as_error(s), "near vertex 77:"),
       "a divergence at vertex 77 names vertex 77, as the range messages count (it said 78): %s", as_error(s));
    as_free(s);

    char err[256], dir[] = "/tmp/as_base_XXXXXX", path[64];
    s = test_globe(15, 28);
    double *xs = (double *)as_positions(s);
    xs[3 * 5 + 1] = NAN; /* written directly, as the header allows, then told */
    as_touch_positions(s);
    void *buf;
    size_t len;
    rc = as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "(vertex 5 at"), "a non-finite state's vertex counts from 0 (it said 6): %s", err);
    as_free(s);

    s = test_globe(15, 28);
    if (as_set_symmetry(s, AS_SYM_AXIAL) == AS_OK) {
        memcpy(x, as_positions(s) + 3 * 9, sizeof x);
        x[0] += 1e-3;
        as_set_vertex(s, 9, x, NULL);
        rc = as_step(s);
        ok(rc == AS_EINVAL && strstr(as_error(s), "vertex 9 is 0.001 off"), "the symmetric path's departure counts from 0 (it said 10): %s",
           as_error(s));
    } else {
        ok(0, "symmetry='axial' on the globe: %s", as_error(s));
    }
    as_free(s);

    if (!mkdtemp(dir)) return;
    snprintf(path, sizeof path, "%s/f.vtp", dir);
    s = test_globe(15, 28);
    const char *names[] = {"a", NULL};
    const double *arrays[] = {as_positions(s), as_positions(s)};
    rc = as_write_vtp_fields(s, path, 2, names, arrays);
    ok(rc == AS_EINVAL && strstr(as_error(s), "data set 1 has no name"), "a data set counts from 0 (it said 2): %s", as_error(s));
    double times[] = {0, NAN};
    const char *files[] = {"a.vtp", "b.vtp"};
    snprintf(path, sizeof path, "%s/f.pvd", dir);
    rc = as_write_pvd(path, 2, times, files, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "entry 1 has a non-finite time"), "a series' entry counts from 0 (it said 2): %s", err);
    as_free(s);
    rmdir(dir);
}

int main(void)
{
    test_triggers();
    test_runs();
    test_saves();
    test_workspaces_counted();
    test_globes_and_indices();
    test_vtk_fields();
    test_null_arguments();
    test_callbacks_change_the_run();
    test_callback_at_lifetime();
    test_index_base();
    return tap_done();
}
