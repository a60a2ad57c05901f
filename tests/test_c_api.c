/* The public C API used as a careless program would (an adversarial pass
 * over include/activeshell.h): every case is refused with a message that
 * names it, or gives what the header promises; none crashes, hangs or
 * answers nonsense. Built with the sanitizers too (make check-sanitize). */
#include "activeshell.h"
#include "tap.h"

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

int main(void)
{
    test_triggers();
    test_runs();
    test_saves();
    test_workspaces_counted();
    test_globes_and_indices();
    test_vtk_fields();
    return tap_done();
}
