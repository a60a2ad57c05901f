/* Checkpoints (checkpoint.c): a run continued from a checkpoint is bitwise
 * the uninterrupted run, for every integrator and with watches of every
 * trigger kind; every field round-trips; a flipped byte anywhere, every
 * truncation, another version, bad values behind a valid checksum, missing
 * and unwritable files are each refused with a message. Prints TAP. */
#include "activeshell.h"
#include "as_axial.h"
#include "internal.h"
#include "tap.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static as_shell *globe(int ntheta, int nphi) { return test_globe(ntheta, nphi); }

/* FNV-1a 64 written out again, so the test checks the documented format
 * and not only that the library agrees with itself. */
static uint64_t fnv_on(uint64_t h, const unsigned char *p, size_t n)
{
    while (n--) h = (h ^ *p++) * 1099511628211ULL;
    return h;
}

static uint64_t fnv(const unsigned char *p, size_t n) { return fnv_on(14695981039346656037ULL, p, n); }

/* the file's checksum by its version: from 9 on, the header's version,
 * size and length are hashed before the payload */
static uint64_t file_sum(const unsigned char *b, size_t len)
{
    uint64_t h = b[8] >= 9 || b[9] || b[10] || b[11] ? fnv(b + 8, 16) : fnv(b, 0);
    return fnv_on(h, b + 32, len - 32);
}

static void put_le(unsigned char *p, uint64_t v, int n)
{
    for (int i = 0; i < n; i++) p[i] = (unsigned char)(v >> (8 * i));
}

static void fix_checksum(unsigned char *buf, size_t len)
{
    put_le(buf + 24, file_sum(buf, len), 8);
}

/* ---- watches used by the continuation test ---- */

/* Model 1 in C: a spring whose curvature falls below the threshold
 * softens to 0.05, irreversibly. Its memory is K itself. */
static int model1(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    long *reports = ud;
    *reports += n + (initial ? 1000000 : 0);
    for (int i = 0; i < n; i++)
        if (c[i].dir < 0 && s->K[c[i].spring] == s->K0[c[i].spring]) as_set_K(s, c[i].spring, 0.05);
    return AS_HOOK_CONTINUE;
}

/* Counts reports only: shows whether sides and trigger state came back. */
static int counter(as_shell *s, const as_crossing *c, int n, int initial, void *ud)
{
    (void)s, (void)c;
    long *reports = ud;
    *reports += n + (initial ? 1000000 : 0);
    return AS_HOOK_CONTINUE;
}

typedef struct rules {
    long reports[3];
} rules;

/* Thresholds fixed once (prepare), so that springs cross them during the
 * continued stretch of the test. */
static double thr_chi, thr_strain, thr_len;

static void install(as_shell *s, rules *r)
{
    memset(r, 0, sizeof *r);
    as_add_watch(s, AS_Q_CURVATURE, thr_chi, 1, NULL, model1, &r->reports[0], NULL, "model1");
    as_trigger *every = as_trigger_new(AS_TRIG_EVERY);
    every->n = 3;
    every->phase = 1;
    as_add_watch(s, AS_Q_STRAIN, thr_strain, 1, every, counter, &r->reports[1], NULL, "strain/3");
    as_trigger *period = as_trigger_new(AS_TRIG_PERIOD);
    period->period = 0.07;
    period->t0 = s->t;
    as_add_watch(s, AS_Q_LENGTH, thr_len, 0, period, counter, &r->reports[2], NULL, "length/period");
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(as_shell *s, int q)
{
    double *v = malloc((size_t)s->ns * sizeof *v);
    memcpy(v, as_quantity(s, q), (size_t)s->ns * sizeof *v);
    qsort(v, (size_t)s->ns, sizeof *v, cmp_double);
    double m = v[s->ns / 2];
    free(v);
    return m;
}

static int same_doubles(const double *a, const double *b, size_t n)
{
    return memcmp(a, b, n * sizeof *a) == 0;
}

static int same_state(const as_shell *a, const as_shell *b)
{
    size_t nv3 = 3 * (size_t)a->nv, ns = (size_t)a->ns;
    return a->nv == b->nv && same_doubles(a->x, b->x, nv3) && same_doubles(a->v, b->v, nv3) &&
           same_doubles(a->K, b->K, ns) && same_doubles(a->K0, b->K0, ns) && same_doubles(a->l0, b->l0, ns) &&
           !memcmp(&a->t, &b->t, sizeof a->t) && a->step == b->step && a->pressure == b->pressure &&
           !memcmp(&a->last_switch_t, &b->last_switch_t, sizeof(double)) && a->switches == b->switches &&
           a->force_evals == b->force_evals;
}

static as_shell *prepared;

static void prepare(void)
{
    prepared = globe(15, 28);
    prepared->dyn.dt = 1e-2;
    prepared->pressure = 0.1;
    as_run_def d = {INFINITY, 300, 0};
    as_run(prepared, &d, NULL);
}

/* Thresholds: medians of a passive run with this integrator at the middle
 * of the continued stretch, so that springs cross them there. */
static void set_thresholds(int integrator)
{
    as_shell *dry = as_clone(prepared);
    as_set_integrator(dry, integrator);
    as_run_def mid = {INFINITY, 195, 0};
    as_run(dry, &mid, NULL);
    thr_chi = median(dry, AS_Q_CURVATURE);
    thr_strain = median(dry, AS_Q_STRAIN);
    thr_len = median(dry, AS_Q_LENGTH);
    as_free(dry);
}

/* N steps, save, M more; against: load, re-install, restore, M steps. */
static void test_continuation(int integrator)
{
    const char *name = as_integrator_name(integrator);
    char path[] = "/tmp/as_ckpt_cont.XXXXXX", err[256];
    int fd = mkstemp(path);
    close(fd);
    as_shell *a = as_clone(prepared);
    as_set_integrator(a, integrator);
    set_thresholds(integrator);
    rules ra, rb;
    install(a, &ra);
    as_run_def n = {INFINITY, 120, 0}, m = {INFINITY, 150, 0};
    as_run(a, &n, NULL);
    long sw0 = a->switches, rep0[3];
    memcpy(rep0, ra.reports, sizeof rep0);
    int rc = as_save(a, path, "rules", 5, err, sizeof err);
    ok(rc == AS_OK, "%s: save (%s)", name, rc ? err : "ok");
    as_run(a, &m, NULL);

    as_shell *b;
    void *extra;
    size_t xl;
    rc = as_load(&b, path, &extra, &xl, err, sizeof err);
    ok(rc == AS_OK && xl == 5 && !memcmp(extra, "rules", 5), "%s: load with its extra data (%s)", name,
       rc ? err : "ok");
    if (rc) return;
    free(extra);
    ok(as_pending_watches(b) == 3, "%s: three watch states wait for their watches", name);
    install(b, &rb);
    int nr = as_restore_watches(b, err, sizeof err);
    ok(nr == 3 && as_pending_watches(b) == 0 && b->stash == NULL, "%s: restored %d watches, none waiting", name,
       nr);
    as_run(b, &m, NULL);
    ok(same_state(a, b), "%s: continued run is bitwise the uninterrupted one (x, v, K, t, step, force_evals)",
       name);
    int same_reports = 1;
    for (int k = 0; k < 3; k++) same_reports &= rb.reports[k] == ra.reports[k] - rep0[k];
    ok(same_reports, "%s: each watch reports the same crossings after the load (%ld %ld %ld vs %ld %ld %ld)",
       name, rb.reports[0], rb.reports[1], rb.reports[2], ra.reports[0] - rep0[0], ra.reports[1] - rep0[1],
       ra.reports[2] - rep0[2]);
    ok(a->switches > sw0 && ra.reports[0] > rep0[0] && ra.reports[1] > rep0[1] && ra.reports[2] > rep0[2],
       "%s: the continued stretch is not idle (%ld switches; every watch fired)", name, a->switches - sw0);
    as_free(a);
    as_free(b);
    remove(path);
}

/* Without restoring, a re-installed watch reports everything again: the
 * watch state in the file is what makes the difference. */
static void test_unrestored_differs(void)
{
    set_thresholds(AS_INT_EXP);
    as_shell *a = as_clone(prepared), *b;
    rules ra, rb;
    install(a, &ra);
    as_run_def n = {INFINITY, 50, 0}, m = {INFINITY, 20, 0};
    as_run(a, &n, NULL);
    void *buf;
    size_t len;
    char err[256];
    as_save_mem(a, NULL, 0, &buf, &len, err, sizeof err);
    long r0 = ra.reports[1];
    as_run(a, &m, NULL);
    as_load_mem(&b, buf, len, NULL, NULL, err, sizeof err);
    free(buf);
    install(b, &rb);
    as_run(b, &m, NULL);
    ok(rb.reports[1] != ra.reports[1] - r0, "control: without as_restore_watches the strain watch reports anew");
    as_free(a);
    as_free(b);
}

/* Load, re-install, save before any step: the same bytes, the waiting
 * watch states included (checkpoint.every saves at once after a load). */
static void test_resave(void)
{
    as_shell *a = as_clone(prepared), *b;
    rules r;
    install(a, &r);
    as_run_def n = {INFINITY, 40, 0};
    as_run(a, &n, NULL);
    void *b1, *b2;
    size_t l1, l2;
    char err[256];
    as_save_mem(a, "x", 1, &b1, &l1, err, sizeof err);
    as_load_mem(&b, b1, l1, NULL, NULL, err, sizeof err);
    int rc = as_save_mem(b, "x", 1, &b2, &l2, err, sizeof err);
    ok(rc == AS_OK && l1 == l2 && !memcmp(b1, b2, l1), "load then save: the same bytes");
    free(b2);
    install(b, &r);
    rc = as_save_mem(b, "x", 1, &b2, &l2, err, sizeof err);
    ok(rc == AS_OK && l1 == l2 && !memcmp(b1, b2, l1), "load, re-install, save: the same bytes (states still waiting)");
    free(b2);
    as_free(b);
    free(b1);
    as_free(a);
}

static void test_fields(void)
{
    as_shell *s = globe(5, 6), *t;
    s->dyn = (as_dynamics){1.5, 4.25, 3e-3, AS_INT_GJF, 1, 1, AS_POLE_RING}; /* fix_drift and pole too */
    s->steady = (as_steady_def){2e-7, 3.5, 17};
    s->t = 12.375;
    s->step = 123456789012L;
    s->pressure = -0.0625;
    s->last_switch_t = 11.5;
    s->switches = 42;
    s->force_evals = 77;
    s->runaway_length = 1234.5;
    for (int i = 0; i < 3 * s->nv; i++) s->x[i] += 1e-3 * sin(i), s->v[i] = cos(3.0 * i);
    for (int i = 0; i < s->ns; i++) s->K[i] = 0.5 + i, s->K0[i] = 2.0 / (i + 1), s->l0[i] *= 1.01;
    as_touch_positions(s);
    as_forces(s);
    long fe = s->force_evals;
    const unsigned char blob[] = {0, 1, 2, 0, 255, 'x'};
    void *buf, *extra;
    size_t len, xl;
    char err[256];
    int rc = as_save_mem(s, blob, sizeof blob, &buf, &len, err, sizeof err);
    ok(rc == AS_OK && !memcmp(buf, "ASHELLCK", 8), "save to memory, magic first");
    const unsigned char *b = buf;
    uint64_t plen = 0, sum = 0;
    for (int i = 7; i >= 0; i--) plen = plen << 8 | b[16 + i], sum = sum << 8 | b[24 + i];
    ok(b[8] == AS_CHECKPOINT_VERSION && b[12] == 32 && plen == len - 32 && sum == fnv_on(fnv(b + 8, 16), b + 32, len - 32),
       "header: version, size, payload length, FNV-1a 64 of the version, size and length, then the payload");
    rc = as_load_mem(&t, buf, len, &extra, &xl, err, sizeof err);
    ok(rc == AS_OK, "load from memory (%s)", rc ? err : "ok");
    if (rc) return;
    ok(t->globe.R == s->globe.R && t->globe.ntheta == 5 && t->globe.nphi == 6 && t->nv == s->nv,
       "globe round trip");
    ok(!memcmp(&t->dyn, &s->dyn, sizeof s->dyn) && !memcmp(&t->steady, &s->steady, sizeof s->steady),
       "dynamics and steady-state definition round trip");
    ok(same_state(s, t) && t->runaway_length == s->runaway_length, "state round trip, bit for bit");
    ok(!memcmp(t->sa, s->sa, s->ns * sizeof *s->sa) && !memcmp(t->sb, s->sb, s->ns * sizeof *s->sb) &&
           !memcmp(t->quad, s->quad, 4 * s->nquad * sizeof *s->quad),
       "topology rebuilt identically");
    ok(xl == sizeof blob && !memcmp(extra, blob, xl), "binary extra data round trip");
    as_forces(t);
    ok(t->force_evals == fe && same_doubles(t->f, s->f, 3 * (size_t)s->nv),
       "force cache comes back: no extra force evaluation");
    ok(as_pending_watches(t) == 0 && as_pending_hooks(t) == 0 && as_watch_count(t) == 0, "no watches or hooks saved, none waiting");
    free(extra);
    as_free(t);
    rc = as_load_mem(&t, buf, len, NULL, NULL, err, sizeof err);
    ok(rc == AS_OK, "extra data may be ignored");
    as_free(t);
    /* a version-3 file (no symmetry and v_full fields, 8 bytes after the
     * pole, no step_rest, 8 bytes after runaway_length, no adaptive dts
     * and no hooks, the 16 bytes and the u32 count before the extra data's
     * length and its 6 bytes) still loads */
    unsigned char *v3 = malloc(len);
    size_t dts_at = len - 6 - 8 - 1 - 4 - 16; /* (version 10: a landing's byte before the extra length) */
    memcpy(v3, buf, 32 + 64);
    memcpy(v3 + 32 + 64, buf + 32 + 72, 148 - 72);
    memcpy(v3 + 32 + 64 + 148 - 72, buf + 32 + 156, dts_at - 32 - 156);
    memcpy(v3 + dts_at - 16, buf + dts_at + 21, 14);
    put_le(v3 + 8, 3, 4);
    put_le(v3 + 16, len - 37 - 32, 8);
    fix_checksum(v3, len - 37);
    rc = as_load_mem(&t, v3, len - 37, NULL, NULL, err, sizeof err);
    ok(rc == AS_OK && same_state(s, t) && as_get_symmetry(t) == AS_SYM_NONE && as_pending_hooks(t) == -1,
       "a version-3 file loads, symmetry none, no hook states (%s)", rc ? err : "ok");
    if (!rc) as_free(t);
    free(v3);
    /* a file claiming the symmetric path for a state that is not symmetric */
    memcpy((unsigned char *)buf + 32 + 64, "\1\0\0\0", 4);
    fix_checksum(buf, len);
    rc = as_load_mem(&t, buf, len, NULL, NULL, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "checkpoint: symmetry='axial'"), "a non-symmetric state saved as axial is refused: %s", err);
    free(buf);
    rc = as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err);
    rc |= as_load_mem(&t, buf, len, &extra, &xl, err, sizeof err);
    ok(rc == AS_OK && extra == NULL && xl == 0, "no extra data: NULL, 0");
    as_free(t);
    free(buf);
    s->x[7] = NAN;
    rc = as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "not finite") && strstr(err, "vertex 2 at"),
       "a non-finite state is not saved, its vertex named 0-based (%s)", err);
    as_free(s);
}

/* A small checkpoint with a watch, for the exhaustive corruption tests. */
static unsigned char *small_checkpoint(size_t *len)
{
    set_thresholds(AS_INT_EXP);
    as_shell *s = globe(3, 4);
    rules r;
    s->pressure = 0.1;
    install(s, &r);
    as_run_def d = {INFINITY, 5, 0};
    as_run(s, &d, NULL);
    void *buf;
    char err[256];
    if (as_save_mem(s, "abc", 3, &buf, len, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    as_free(s);
    return buf;
}

static void test_corruption(void)
{
    size_t len;
    unsigned char *good = small_checkpoint(&len), *b = malloc(len);
    char err[256];
    as_shell *s;
    int refused = 0, msgs = 0, checksum = 0;
    for (size_t i = 0; i < len; i++)
        for (int bit = 0; bit < 8; bit += 3) {
            memcpy(b, good, len);
            b[i] ^= (unsigned char)(1 << bit);
            err[0] = 0;
            if (as_load_mem(&s, b, len, NULL, NULL, err, sizeof err) != AS_OK) refused++;
            else as_free(s);
            msgs += strncmp(err, "checkpoint: ", 12) == 0;
            checksum += i >= 32 && strstr(err, "checksum mismatch") != NULL;
        }
    ok(refused == 3 * (int)len && msgs == refused, "every flipped bit (%d tries over %zu bytes) is refused with a message",
       3 * (int)len, len);
    ok(checksum == 3 * (int)(len - 32), "a flipped payload bit is a checksum mismatch");
    memcpy(b, good, len);
    b[0] = 'X';
    ok(as_load_mem(&s, b, len, NULL, NULL, err, sizeof err) && strstr(err, "not an activeshell checkpoint"),
       "wrong magic: %s", err);
    memcpy(b, good, len);
    put_le(b + 8, AS_CHECKPOINT_VERSION + 1, 4);
    char want_v[64];
    snprintf(want_v, sizeof want_v, "version %d is not supported", AS_CHECKPOINT_VERSION + 1);
    ok(as_load_mem(&s, b, len, NULL, NULL, err, sizeof err) && strstr(err, want_v), "wrong version: %s", err);

    int trunc = 0;
    for (size_t n = 0; n < len; n++) {
        err[0] = 0;
        if (as_load_mem(&s, good, n, NULL, NULL, err, sizeof err) != AS_OK)
            trunc += n == 0 ? strstr(err, "empty file") != NULL : strstr(err, "truncated") != NULL;
        else as_free(s);
    }
    ok(trunc == (int)len, "every truncation (0..%zu bytes) is refused as truncated (empty: as empty)", len - 1);

    /* bad values behind a valid checksum: offsets of the payload layout */
    struct {
        size_t off;
        uint64_t v;
        int n;
        const char *want;
    } bad[] = {
        {32 + 8, 1, 4, "globe size"},      /* ntheta */
        {32 + 12, 5, 4, "globe size"},     /* odd nphi */
        {32 + 16, 11, 4, "vertex or spring count"},
        {32 + 48, 99, 4, "dynamics"},      /* integrator */
        {32 + 40, 0, 8, "dynamics"},       /* dt = 0 */
        {32 + 56, 2, 4, "dynamics"},       /* fix_drift neither 0 nor 1 */
        {32 + 60, 7, 4, "dynamics"},       /* no such pole definition */
        {32 + 64, 5, 4, "symmetry"},       /* no such symmetry */
        {32 + 68, 2, 4, "v_full"},         /* neither 0 nor 1 */
        {32 + 88, 0, 4, "steady state"},   /* check_every */
        {32 + 100, (uint64_t)-5, 8, "time, step or pressure"}, /* step */
        {32 + 88, 1000000001, 4, "steady state"}, /* check_every above a run's 10^9 */
        {32 + 148, 0x7ff8000000000000ULL, 8, "step_rest"}, /* step_rest = NaN */
        {32 + 148, 0xbff0000000000000ULL, 8, "step_rest"}, /* step_rest = -1 */
        {32 + 148, 0x7e37e43c8800759cULL, 8, "step_rest"}, /* step_rest = 1e300: one step of it */
        {32 + 148, 0x3ff0000000000000ULL, 8, "step_rest"}, /* step_rest = 1, beyond the file's dt */
        {32 + 156, 0x7ff8000000000000ULL, 8, "positions or velocities"}, /* x[0] = NaN */
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        memcpy(b, good, len);
        put_le(b + bad[k].off, bad[k].v, bad[k].n);
        fix_checksum(b, len);
        err[0] = 0;
        int rc = as_load_mem(&s, b, len, NULL, NULL, err, sizeof err);
        ok(rc == AS_EINVAL && strstr(err, bad[k].want), "valid checksum, bad %s refused: %s", bad[k].want, err);
        if (!rc) as_free(s);
    }
    /* the last watch's side array ends 32 bytes before the end (f64
     * dt_asked, dt_adapted, u32 hooks, u8 landing, u64 extra length +
     * "abc"); the adaptive dts; the extra length itself */
    memcpy(b, good, len);
    b[len - 33] = 7;
    fix_checksum(b, len);
    ok(as_load_mem(&s, b, len, NULL, NULL, err, sizeof err) && strstr(err, "watch sides"), "bad side: %s", err);
    for (int k = 0; k < 2; k++) {
        memcpy(b, good, len);
        put_le(b + len - 32 + 8 * k, k ? 0x7ff8000000000000ULL : 0x7ff0000000000000ULL, 8); /* dt_asked +inf, dt_adapted NaN */
        fix_checksum(b, len);
        ok(as_load_mem(&s, b, len, NULL, NULL, err, sizeof err) && strstr(err, "adaptive steps"), "bad adaptive dt: %s", err);
    }
    memcpy(b, good, len);
    put_le(b + len - 31, 0x0000000000000001ULL, 8); /* a denormal dt_asked */
    fix_checksum(b, len);
    ok(as_load_mem(&s, b, len, NULL, NULL, err, sizeof err) && strstr(err, "adaptive steps"), "denormal adaptive dt: %s", err);
    memcpy(b, good, len);
    put_le(b + len - 11, 4, 8);
    fix_checksum(b, len);
    ok(as_load_mem(&s, b, len, NULL, NULL, err, sizeof err) && strstr(err, "extra data length"),
       "bad extra length: %s", err);
    /* trailing bytes and a header that promises more than there is */
    unsigned char *longer = malloc(len + 4);
    memcpy(longer, good, len);
    memset(longer + len, 0, 4);
    ok(as_load_mem(&s, longer, len + 4, NULL, NULL, err, sizeof err) && strstr(err, "after the payload"),
       "trailing bytes: %s", err);
    free(longer);
    memcpy(b, good, len);
    put_le(b + 16, (uint64_t)1 << 62, 8);
    ok(as_load_mem(&s, b, len, NULL, NULL, err, sizeof err) && strstr(err, "truncated"),
       "a huge payload length is truncation, not an allocation: %s", err);
    free(b);
    free(good);
}

static void test_files(void)
{
    char dir[] = "/tmp/as_ckpt_dir.XXXXXX", path[512], tmp[600], err[256];
    if (!mkdtemp(dir)) return;
    snprintf(path, sizeof path, "%s/c.ckpt", dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    as_shell *s = globe(4, 6), *t;
    int rc = as_save(s, path, NULL, 0, err, sizeof err);
    struct stat sb;
    ok(rc == AS_OK && stat(tmp, &sb) != 0, "save leaves no temporary file");
    s->x[0] = INFINITY;
    rc = as_save(s, path, NULL, 0, err, sizeof err);
    ok(rc == AS_EINVAL && as_load(&t, path, NULL, NULL, err, sizeof err) == AS_OK,
       "a diverged state leaves the previous checkpoint intact");
    as_free(t);
    s->x[0] = 0;

    size_t len;
    unsigned char *good = small_checkpoint(&len);
    FILE *f = fopen(path, "wb");
    fwrite(good, 1, len / 2, f);
    fclose(f);
    rc = as_load(&t, path, NULL, NULL, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "truncated") && strstr(err, path), "truncated file: %s", err);
    f = fopen(path, "wb");
    fwrite(good, 1, 20, f);
    fclose(f);
    rc = as_load(&t, path, NULL, NULL, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "truncated"), "file shorter than a header: %s", err);
    f = fopen(path, "wb");
    good[len - 1] ^= 1;
    fwrite(good, 1, len, f);
    fclose(f);
    rc = as_load(&t, path, NULL, NULL, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "checksum"), "corrupted file: %s", err);
    f = fopen(path, "wb");
    fputs("-- a Lua script, not a checkpoint\n", f);
    fclose(f);
    rc = as_load(&t, path, NULL, NULL, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "not an activeshell checkpoint"), "some other file: %s", err);
    f = fopen(path, "wb");
    fclose(f);
    rc = as_load(&t, path, NULL, NULL, err, sizeof err);
    ok(rc == AS_EINVAL && strstr(err, "empty"), "empty file: %s", err);
    remove(path);
    rc = as_load(&t, path, NULL, NULL, err, sizeof err);
    ok(rc == AS_EIO && strstr(err, "cannot open"), "missing file: %s", err);
    rc = as_load(&t, dir, NULL, NULL, err, sizeof err);
    ok(rc == AS_EIO && strstr(err, "not a regular file"), "a directory: %s", err);
    snprintf(path, sizeof path, "%s/no/such/dir/c.ckpt", dir);
    rc = as_save(s, path, NULL, 0, err, sizeof err);
    ok(rc == AS_EIO && strstr(err, "cannot write"), "unwritable path: %s", err);
    free(good);
    as_free(s);
    rmdir(dir);
}

static void test_restore_mismatch(void)
{
    size_t len;
    unsigned char *buf = small_checkpoint(&len);
    char err[256];
    as_shell *s;
    as_load_mem(&s, buf, len, NULL, NULL, err, sizeof err);
    long reports = 0;
    as_add_watch(s, AS_Q_CURVATURE, 0.07, 1, NULL, counter, &reports, NULL, "other");
    int rc = as_restore_watches(s, err, sizeof err);
    ok(rc == -1 && strstr(err, "3 watches saved but 1 installed") && as_pending_watches(s) == 0,
       "other rules: not restored, said why (%s)", err);
    ok(as_restore_watches(s, err, sizeof err) == 0, "nothing waits after a refusal");
    as_free(s);
    as_load_mem(&s, buf, len, NULL, NULL, err, sizeof err);
    rules r;
    install(s, &r);
    as_watch_at(s, 1)->threshold = 0.31;
    rc = as_restore_watches(s, err, sizeof err);
    ok(rc == -1 && strstr(err, "watch 1 ("), "a different threshold is named, 0-based: %s", err);
    as_free(s);
    as_load_mem(&s, buf, len, NULL, NULL, err, sizeof err);
    install(s, &r);
    as_watch_at(s, 1)->trigger->n = 4;
    ok(as_restore_watches(s, err, sizeof err) == -1, "a different trigger is refused: %s", err);
    as_free(s);
    as_load_mem(&s, buf, len, NULL, NULL, err, sizeof err);
    as_free(s); /* freed while states still wait: no leak (sanitizers) */
    free(buf);
}

/* Hook trigger states (version 6): an at= that fired, a period's marks and
 * an at= inside an OR come back on the hooks installed again (by point,
 * name and shape, in order; the times of a hook whose times differ, as
 * protocol.constant's at= = its install time, are the saved one's); a hook
 * of another name or shape starts afresh; a hook whose tree was edited to
 * hold itself is left out of the file; a bad hook section is refused. */
static int count_hook(as_shell *s, void *ud)
{
    (void)s;
    ++*(long *)ud;
    return AS_HOOK_CONTINUE;
}

static as_trigger *at(double t0)
{
    as_trigger *t = as_trigger_new(AS_TRIG_AT);
    t->t0 = t0;
    return t;
}

static as_trigger *period(double p, double t0)
{
    as_trigger *t = as_trigger_new(AS_TRIG_PERIOD);
    t->period = p, t->t0 = t0;
    return t;
}

static as_trigger *or_of(as_trigger *a, as_trigger *b)
{
    as_trigger *t = as_trigger_new(AS_TRIG_OR);
    t->a = a, t->b = b;
    return t;
}

/* the hooks a "script" installs, all at the shell's time (t = now) */
static void hooks(as_shell *s, long *calls, double now)
{
    as_add_hook(s, AS_HOOK_BEFORE_FORCE, at(now), count_hook, &calls[0], NULL, 0, "constant");
    as_add_hook(s, AS_HOOK_BEFORE_FORCE, at(0.055), count_hook, &calls[1], NULL, 0, "at");
    as_add_hook(s, AS_HOOK_AFTER_STEP, period(0.03, now), count_hook, &calls[2], NULL, 0, "period");
    as_add_hook(s, AS_HOOK_AFTER_STEP, or_of(at(0.02), at(0.5)), count_hook, &calls[3], NULL, 0, "any");
}

static void test_hook_states(void)
{
    as_shell *a = globe(5, 6), *b = NULL;
    long ca[4] = {0}, cb[4] = {0};
    char err[256];
    as_dynamics dy = a->dyn;
    dy.dt = 0.01;
    as_set_dynamics(a, &dy);
    hooks(a, ca, a->t);
    as_run_def d = {.tmax = INFINITY, .max_steps = 7};
    as_run(a, &d, NULL); /* t = 0.07: constant, at and any's first fired, the period at 0, 0.03, 0.06 */
    long period_before = ca[2];
    void *buf;
    size_t len;
    int rc = as_save_mem(a, NULL, 0, &buf, &len, err, sizeof err);
    rc |= as_load_mem(&b, buf, len, NULL, NULL, err, sizeof err);
    ok(rc == AS_OK && as_pending_hooks(b) == 4 && as_pending_hooks(a) == -1, "4 hook states saved and waiting (%s)",
       rc ? err : "ok");
    hooks(b, cb, b->t); /* installed again: constant's at= is now the file's time */
    as_add_hook(b, AS_HOOK_BEFORE_FORCE, at(0.0), count_hook, &cb[0], NULL, 0, "new"); /* no saved one: fresh */
    long fresh = cb[0];
    ok(as_restore_watches(b, err, sizeof err) == 0 && as_pending_hooks(b) == -1, "restored (no watches), none waiting");
    d.max_steps = 60;
    as_run(a, &d, NULL);
    as_run(b, &d, NULL);
    ok(cb[0] == fresh + 1 && cb[1] == 0 && cb[2] == ca[2] - period_before && cb[3] == 1 && period_before == 3,
       "after the load: constant and at not again, the period on its marks (%ld of %ld), the OR's second once (%ld)",
       cb[2], ca[2] - period_before, cb[3]);
    ok(as_callback_at(b, 0)->trigger->t0 == 0, "a hook whose at= differs takes the saved time (%g)",
       as_callback_at(b, 0)->trigger->t0);
    as_free(b);
    /* another name, another shape: afresh */
    as_load_mem(&b, buf, len, NULL, NULL, err, sizeof err);
    long cc[2] = {0};
    as_add_hook(b, AS_HOOK_BEFORE_FORCE, at(0.055), count_hook, &cc[0], NULL, 0, "other");
    as_add_hook(b, AS_HOOK_AFTER_STEP, at(0.02), count_hook, &cc[1], NULL, 0, "any");
    as_restore_watches(b, err, sizeof err);
    d.max_steps = 1;
    as_run(b, &d, NULL);
    ok(cc[0] == 1 && cc[1] == 1, "a hook of another name or trigger shape starts afresh (%ld, %ld)", cc[0], cc[1]);
    as_free(b);
    /* same times first: a hook of the same name and shape whose saved
     * partner is gone (removed during the run) starts afresh, and does not
     * take the state (and the time) of the next one */
    {
        as_shell *c = globe(5, 6), *e = NULL;
        as_set_dynamics(c, &dy);
        long cx[2] = {0};
        as_add_hook(c, AS_HOOK_BEFORE_FORCE, at(0.5), count_hook, &cx[1], NULL, 0, "hook");
        d.max_steps = 7;
        as_run(c, &d, NULL);
        void *cbuf;
        size_t clen;
        rc = as_save_mem(c, NULL, 0, &cbuf, &clen, err, sizeof err);
        rc |= as_load_mem(&e, cbuf, clen, NULL, NULL, err, sizeof err);
        if (!rc) {
            as_add_hook(e, AS_HOOK_BEFORE_FORCE, at(0.02), count_hook, &cx[0], NULL, 0, "hook"); /* removed in the run */
            as_add_hook(e, AS_HOOK_BEFORE_FORCE, at(0.5), count_hook, &cx[1], NULL, 0, "hook");
            as_restore_watches(e, err, sizeof err);
            d.max_steps = 1;
            as_run(e, &d, NULL);
        }
        ok(!rc && as_callback_at(e, 0)->trigger->t0 == 0.02 && cx[0] == 1 && cx[1] == 0,
           "same times first: a hook whose saved partner is gone starts afresh (t0 %g, %ld calls)",
           e ? as_callback_at(e, 0)->trigger->t0 : -1.0, cx[0]);
        free(cbuf);
        as_free(e);
        as_free(c);
    }
    /* the same times matched wherever they are: two hooks of one name
     * installed again in the other order (the one whose at= had fired
     * found no saved state after its partner's, and fired again) */
    {
        as_shell *c = globe(5, 6), *e = NULL;
        as_set_dynamics(c, &dy);
        long cx[2] = {0};
        as_add_hook(c, AS_HOOK_BEFORE_FORCE, at(0.02), count_hook, &cx[0], NULL, 0, "hook");
        as_add_hook(c, AS_HOOK_BEFORE_FORCE, at(0.5), count_hook, &cx[1], NULL, 0, "hook");
        d.max_steps = 7;
        as_run(c, &d, NULL);
        long fired = cx[0];
        void *cbuf;
        size_t clen;
        rc = as_save_mem(c, NULL, 0, &cbuf, &clen, err, sizeof err);
        rc |= as_load_mem(&e, cbuf, clen, NULL, NULL, err, sizeof err);
        if (!rc) {
            as_add_hook(e, AS_HOOK_BEFORE_FORCE, at(0.5), count_hook, &cx[1], NULL, 0, "hook");
            as_add_hook(e, AS_HOOK_BEFORE_FORCE, at(0.02), count_hook, &cx[0], NULL, 0, "hook");
            as_restore_watches(e, err, sizeof err);
            d.max_steps = 1;
            as_run(e, &d, NULL);
        }
        ok(!rc && fired == 1 && cx[0] == 1 && cx[1] == 0,
           "the same times wherever they are: two hooks installed again in the other order, the at= not again (%ld calls)",
           cx[0]);
        free(cbuf);
        as_free(e);
        as_free(c);
    }
    /* a load, then a save before any step writes the states that wait */
    as_load_mem(&b, buf, len, NULL, NULL, err, sizeof err);
    void *again;
    size_t len2;
    rc = as_save_mem(b, NULL, 0, &again, &len2, err, sizeof err);
    ok(rc == AS_OK && len2 == len && !memcmp(again, buf, len), "a load, then a save: the very same bytes");
    free(again);
    as_free(b);
    /* a bad point, a name with a NUL, a hook count beyond the payload */
    unsigned char *bad = malloc(len);
    memcpy(bad, buf, len);
    /* the hooks' section: found from the end, 8 bytes (extra length 0) back, then the hooks */
    size_t hooks_end = len - 8, first = 0;
    for (size_t k = 32; k + 4 < hooks_end; k++) /* the u32 4 just before "constant"'s point, name length, name */
        if (bad[k] == 4 && !bad[k + 1] && !bad[k + 2] && !bad[k + 3] && bad[k + 4] == 0 && bad[k + 5] == 8 &&
            !memcmp(bad + k + 6, "constant", 8))
            first = k;
    ok(first > 0, "the hooks' section found in the file");
    const struct { size_t off; unsigned char v; const char *want; } cases[] = {
        {4, 7, "hook"}, {5, 60, "hook"}, {7, 0, "hook name"}, {0, 200, "hook count"}, {14, 99, "trigger kind"},
        {58, 2, "hook removed flag"}}; /* (after "constant"'s at= tree: 42 bytes and two empty branches) */
    for (size_t k = 0; first && k < sizeof cases / sizeof *cases; k++) {
        memcpy(bad, buf, len);
        bad[first + cases[k].off] = cases[k].v;
        fix_checksum(bad, len);
        err[0] = 0;
        rc = as_load_mem(&b, bad, len, NULL, NULL, err, sizeof err);
        ok(rc == AS_EINVAL && strstr(err, cases[k].want), "a bad hook section is refused: %s", err);
        if (!rc) as_free(b);
    }
    free(bad);
    free(buf);
    /* a hook whose tree was edited to hold itself is left out (never walked) */
    as_callback *c = as_callback_at(a, 3);
    as_trigger *keep = c->trigger->b;
    c->trigger->b = c->trigger;
    c->trigger_dropped = 1;
    rc = as_save_mem(a, NULL, 0, &buf, &len, err, sizeof err);
    rc |= as_load_mem(&b, buf, len, NULL, NULL, err, sizeof err);
    ok(rc == AS_OK && as_pending_hooks(b) == 3, "a hook edited to hold itself is left out of the file (%d saved)",
       as_pending_hooks(b));
    c->trigger->b = keep;
    c->trigger_dropped = 0;
    free(buf);
    as_free(b);
    as_free(a);
}

/* Tombstones (format 8): hooks a callback removed during the run are
 * saved as removed, and the same hooks installed again on the load are
 * removed again at once: a one-shot at= that removed itself after it
 * fired, an at= it removed before that one ever fired. One the caller
 * removes between runs leaves none (its code does that again). A hook
 * removed, then installed again with its point, name and shape, counts
 * once (its latest life); a hook installed and removed many times leaves
 * one; distinct names are capped at AS_TOMBSTONES_MAX. A removed flag
 * other than 0 or 1 is refused, and a version-7 file (no flags) loads
 * with its hooks live. */
typedef struct once_ud {
    long calls;
    long long id, other; /* its own, to remove itself, and another's (0: none) */
} once_ud;

static int once_hook(as_shell *s, void *ud)
{
    once_ud *o = ud;
    o->calls++;
    as_remove(s, o->id);
    if (o->other) as_remove(s, o->other);
    return AS_HOOK_CONTINUE;
}

/* the hooks a "script" installs: a one-shot at 0.02 that removes itself
 * and an at= 0.5 before it fires, and a period that stays */
static void gone_hooks(as_shell *s, once_ud *once, long *calls)
{
    once->id = as_add_hook(s, AS_HOOK_BEFORE_FORCE, at(0.02), once_hook, once, NULL, 0, "once");
    once->other = as_add_hook(s, AS_HOOK_BEFORE_FORCE, at(0.5), count_hook, &calls[0], NULL, 0, "never");
    as_add_hook(s, AS_HOOK_AFTER_STEP, period(0.03, 0), count_hook, &calls[1], NULL, 0, "period");
}

static int saved_hooks(const as_shell *s, as_shell **loaded)
{
    void *buf;
    size_t len;
    char err[256];
    *loaded = NULL;
    int rc = as_save_mem(s, NULL, 0, &buf, &len, err, sizeof err);
    if (!rc) rc = as_load_mem(loaded, buf, len, NULL, NULL, err, sizeof err);
    if (!rc) free(buf);
    return rc ? -2 : as_pending_hooks(*loaded);
}

/* fn(s) inside a pass over the callbacks, as a callback runs it: one step */
typedef struct in_pass {
    void (*fn)(as_shell *);
} in_pass;

static int in_pass_hook(as_shell *s, void *ud)
{
    ((in_pass *)ud)->fn(s);
    return AS_HOOK_CONTINUE;
}

static void during_a_step(as_shell *s, void (*fn)(as_shell *))
{
    in_pass p = {fn};
    long long id = as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, in_pass_hook, &p, NULL, 0, "in_pass");
    as_run_def d = {.tmax = INFINITY, .max_steps = 1};
    as_run(s, &d, NULL);
    as_remove(s, id); /* between runs: no tombstone */
}

static long sink;

static void again_same_shape(as_shell *s)
{
    as_remove(s, as_add_hook(s, AS_HOOK_BEFORE_FORCE, at(0.02), count_hook, &sink, NULL, 0, "x"));
    as_add_hook(s, AS_HOOK_BEFORE_FORCE, at(0.05), count_hook, &sink, NULL, 0, "x");
}

static void again_other_shape(as_shell *s)
{
    as_remove(s, as_add_hook(s, AS_HOOK_AFTER_STEP, NULL, count_hook, &sink, NULL, 0, "y"));
    as_add_hook(s, AS_HOOK_AFTER_STEP, period(0.1, 0), count_hook, &sink, NULL, 0, "y");
}

static void churn(as_shell *s)
{
    for (int i = 0; i < 3000; i++)
        as_remove(s, as_add_hook(s, AS_HOOK_AFTER_STEP, at(i * 0.01), count_hook, &sink, NULL, 0, "tick"));
}

static void many_names(as_shell *s)
{
    for (int i = 0; i < 1500; i++) {
        char name[16];
        snprintf(name, sizeof name, "h%d", i);
        as_remove(s, as_add_hook(s, AS_HOOK_AFTER_STEP, at(0.5), count_hook, &sink, NULL, 0, name));
    }
}

static void remove_h(as_shell *s)
{
    as_remove(s, as_callback_at(s, 0)->id);
}

/* The file of len bytes at p made one of an older version: the byte at
 * offset at (a field that version does not have) cut out, its length and
 * checksum made again */
static void older_file(unsigned char *p, size_t len, size_t at, int version)
{
    memmove(p + at, p + at + 1, len - at - 1);
    put_le(p + 8, (uint64_t)version, 4);
    put_le(p + 16, len - 1 - 32, 8);
    fix_checksum(p, len - 1);
}

/* The file of len bytes at p loaded, its hook "h" (an at= 0.5) installed
 * again and restored: the hooks then live, or -1 (err says why) */
static int reloaded_h(const unsigned char *p, size_t len, char *err)
{
    as_shell *b;
    if (as_load_mem(&b, p, len, NULL, NULL, err, 256)) return -1;
    as_add_hook(b, AS_HOOK_AFTER_STEP, at(0.5), count_hook, &sink, NULL, 0, "h");
    as_restore_watches(b, err, 256);
    int n = as_callback_count(b);
    as_free(b);
    return n;
}

/* a hook of another shell's, taken off from this one's callback */
static long long victim;
static as_shell *victim_shell;

static int take_other(as_shell *s, void *ud)
{
    (void)s, (void)ud;
    as_remove(victim_shell, victim);
    return AS_HOOK_CONTINUE;
}

static void test_tombstones(void)
{
    as_shell *a = globe(5, 6), *b = NULL, *c = NULL;
    char err[256];
    as_dynamics dy = a->dyn;
    dy.dt = 0.01;
    as_set_dynamics(a, &dy);
    once_ud oa = {0}, ob = {0};
    long ca[2] = {0}, cb[2] = {0};
    gone_hooks(a, &oa, ca);
    as_run_def d = {.tmax = INFINITY, .max_steps = 7};
    as_run(a, &d, NULL); /* the once fired and removed itself and the never */
    long period_before = ca[1];
    int n = saved_hooks(a, &b);
    ok(oa.calls == 1 && as_callback_count(a) == 1 && n == 3, "2 removed hooks and 1 live saved (%d)", n);
    gone_hooks(b, &ob, cb); /* installed again */
    int restored = as_restore_watches(b, err, sizeof err);
    ok(restored == 0 && as_callback_count(b) == 1 && as_pending_hooks(b) == -1,
       "installed again: the 2 removed ones removed again at once (%d live)", as_callback_count(b));
    n = saved_hooks(b, &c); /* a resume of a resumed run: saved as removed again */
    ok(n == 3, "a save of the resumed shell holds them as removed again (%d)", n);
    as_free(c);
    d.max_steps = 60;
    as_run(a, &d, NULL);
    as_run(b, &d, NULL);
    ok(ob.calls == 0 && cb[0] == 0 && ca[0] == 0 && cb[1] == ca[1] - period_before && same_state(a, b),
       "after the load: the once and the never-fired not called, the period on its marks (%ld of %ld), the same state",
       cb[1], ca[1] - period_before);
    as_free(b);
    as_free(a);
    /* the caller's removal between runs leaves none */
    a = globe(5, 6);
    as_remove(a, as_add_hook(a, AS_HOOK_AFTER_STEP, at(0.5), count_hook, &sink, NULL, 0, "h"));
    n = saved_hooks(a, &b);
    ok(n == 0, "a hook removed between runs leaves no removed state (%d saved)", n);
    as_free(b);
    /* the latest life: removed, then installed again with the same point,
     * name and shape, it counts once, live; with another shape, both */
    during_a_step(a, again_same_shape);
    n = saved_hooks(a, &b);
    as_add_hook(b, AS_HOOK_BEFORE_FORCE, at(0.05), count_hook, &sink, NULL, 0, "x");
    as_restore_watches(b, err, sizeof err);
    ok(n == 1 && as_callback_count(b) == 1, "removed, then installed again: its latest life alone, live (%d saved)", n);
    as_free(b);
    during_a_step(a, again_other_shape);
    n = saved_hooks(a, &b);
    ok(n == 3, "removed, then installed again with another shape: both (%d saved)", n);
    as_free(b);
    /* bounded: installed and removed 3000 times under one name, 1500
     * distinct names, capped */
    during_a_step(a, churn);
    n = saved_hooks(a, &b);
    ok(n == 4 && a->ntomb == 2, "a hook installed and removed 3000 times: one removed hook (%d saved)", n);
    as_free(b);
    during_a_step(a, many_names);
    n = saved_hooks(a, &b);
    ok(a->ntomb == AS_TOMBSTONES_MAX && n == AS_TOMBSTONES_MAX + 2 && !strcmp(a->tomb[AS_TOMBSTONES_MAX - 1].name, "h1499"),
       "1500 distinct names: the newest %d kept (%d saved)", AS_TOMBSTONES_MAX, n);
    as_free(b);
    as_free(a);

    /* one hook: removed or live by its flag, the byte before its origin's
     * length (0: a C caller's hook has none) and the extra data's length;
     * a version-8 file (the origin's length cut out) loads it removed, a
     * version-7 file (the flag cut out too) live */
    a = globe(5, 6);
    as_add_hook(a, AS_HOOK_AFTER_STEP, at(0.5), count_hook, &sink, NULL, 0, "h");
    void *buf;
    size_t len;
    int rc = as_save_mem(a, NULL, 0, &buf, &len, err, sizeof err);
    unsigned char *p = buf;
    older_file(p, len, len - 9, 9); /* a version-9 file: the landing's byte (0, none) cut out */
    len--;
    ok(rc == AS_OK && p[len - 10] == 0 && p[len - 9] == 0, "a live hook's removed flag is 0, its origin none");
    p[len - 10] = 1; /* removed */
    fix_checksum(p, len);
    int live = reloaded_h(p, len, err);
    ok(live == 0, "a hook saved as removed: installed again, removed again (%s)", live < 0 ? err : "ok");
    older_file(p, len, len - 9, 8); /* the origin's length */
    live = reloaded_h(p, len - 1, err);
    ok(live == 0, "a version-8 file: its removed hook removed again (%s)", live < 0 ? err : "ok");
    older_file(p, len - 1, len - 10, 7); /* the removed flag */
    live = reloaded_h(p, len - 2, err);
    ok(live == 1, "a version-7 file: its hooks live, none removed (%s)", live < 0 ? err : "ok");
    free(buf);
    /* removed by a callback as it runs: in the file as removed */
    during_a_step(a, remove_h);
    n = saved_hooks(a, &b);
    ok(n == 1 && as_callback_count(a) == 0, "a hook a callback removed, saved as removed (%d)", n);
    as_free(b);
    as_free(a);
    /* removed by another shell's callback, its own shell not running
     * (its pass count 0): in the file as removed too (it was not) */
    a = globe(5, 6);
    as_shell *o = globe(3, 4);
    victim_shell = a;
    victim = as_add_hook(a, AS_HOOK_AFTER_STEP, at(0.5), count_hook, &sink, NULL, 0, "h");
    as_add_hook(o, AS_HOOK_AFTER_STEP, NULL, take_other, NULL, NULL, 0, "taker");
    as_run_def one = {.tmax = INFINITY, .max_steps = 1};
    as_run(o, &one, NULL);
    n = saved_hooks(a, &b);
    ok(as_callback_count(a) == 0 && n == 1 && a->ntomb == 1, "a hook another shell's callback removed: saved as removed (%d)", n);
    as_free(b);
    as_free(o);
    as_free(a);
}

/* Hook origins (format 9, as_add_hook_from): two hooks of one point, name
 * and shape keep their own saved states when installed again in another
 * order, also when no time matches (the at= made at install time), also
 * when installed from elsewhere (the same code, the part before '@'); a
 * hook whose code moved (an edited script) pairs as before, and so does a
 * hook of no origin. The origin is in the file, a bad one refused. A
 * removed hook keeps its origin: a hook of another origin does not
 * supersede it. A removed hook no hook takes on a load stays one of the
 * loaded shell's (its next save holds it, a third load removes it again). */
static long long add_from(as_shell *s, as_trigger *t, const char *origin, long *calls)
{
    return as_add_hook_from(s, AS_HOOK_AFTER_STEP, t, count_hook, calls, NULL, 0, NULL, origin);
}

/* b loaded from a's save, its two hooks installed by fn, restored: the
 * first live hook's and the second's t0 */
static int reinstall(const as_shell *a, void (*fn)(as_shell *), double *t0, double *t1)
{
    as_shell *b;
    char err[256];
    void *buf;
    size_t len;
    *t0 = *t1 = -1;
    if (as_save_mem(a, NULL, 0, &buf, &len, err, sizeof err)) return -1;
    int rc = as_load_mem(&b, buf, len, NULL, NULL, err, sizeof err);
    free(buf);
    if (rc) return -1;
    fn(b);
    as_restore_watches(b, err, sizeof err);
    *t0 = as_callback_at(b, 0)->trigger->t0, *t1 = as_callback_at(b, 1)->trigger->t0;
    as_free(b);
    return 0;
}

static void reversed(as_shell *b) /* the saved run's two, in the other order */
{
    add_from(b, period(0.03, 0.5), "x.lua:2@x.lua:10", &sink);
    add_from(b, period(0.03, 0.5), "x.lua:1@x.lua:9", &sink);
}

static void reversed_from_elsewhere(as_shell *b) /* the same functions, s:on called elsewhere */
{
    add_from(b, period(0.03, 0.5), "x.lua:2@load.lua:4", &sink);
    add_from(b, period(0.03, 0.5), "x.lua:1@load.lua:3", &sink);
}

static void edited(as_shell *b) /* both moved: no origin matches */
{
    add_from(b, period(0.03, 0.5), "x.lua:12@x.lua:20", &sink);
    add_from(b, period(0.03, 0.5), "x.lua:11@x.lua:19", &sink);
}

static void one_edited(as_shell *b) /* the first moved, the second as saved */
{
    add_from(b, period(0.03, 0.5), "x.lua:5@x.lua:20", &sink);
    add_from(b, period(0.03, 0.5), "x.lua:1@x.lua:9", &sink);
}

static void no_origin(as_shell *b) /* a C caller's: as before the origins */
{
    as_add_hook(b, AS_HOOK_AFTER_STEP, period(0.03, 0.5), count_hook, &sink, NULL, 0, NULL);
    as_add_hook(b, AS_HOOK_AFTER_STEP, period(0.03, 0.5), count_hook, &sink, NULL, 0, NULL);
}

static void late_reversed(as_shell *b) /* at= made at the install time: none as saved */
{
    as_add_hook_from(b, AS_HOOK_BEFORE_FORCE, at(0.9), count_hook, &sink, NULL, 0, "late", "x.lua:4@x.lua:12");
    as_add_hook_from(b, AS_HOOK_BEFORE_FORCE, at(0.8), count_hook, &sink, NULL, 0, "late", "x.lua:3@x.lua:11");
}

static void remove_x(as_shell *s) { as_remove(s, as_callback_at(s, 0)->id); }

static void test_hook_origins(void)
{
    as_shell *a = globe(5, 6), *b = NULL, *c = NULL;
    char err[256];
    double t0, t1;
    as_dynamics dy = a->dyn;
    dy.dt = 0.01;
    as_set_dynamics(a, &dy);
    add_from(a, period(0.03, 0.0), "x.lua:1@x.lua:9", &sink);
    add_from(a, period(0.03, 0.01), "x.lua:2@x.lua:10", &sink);
    as_run_def d = {.tmax = INFINITY, .max_steps = 7};
    as_run(a, &d, NULL);
    int rc = reinstall(a, reversed, &t0, &t1);
    ok(!rc && t0 == 0.01 && t1 == 0.0, "two hooks of one name and period installed again in the other order: each its own t0 (%g, %g)",
       t0, t1);
    rc = reinstall(a, reversed_from_elsewhere, &t0, &t1);
    ok(!rc && t0 == 0.01 && t1 == 0.0, "the same, installed from elsewhere: paired by their code (%g, %g)", t0, t1);
    rc = reinstall(a, edited, &t0, &t1);
    ok(!rc && t0 == 0.0 && t1 == 0.01, "both moved to other lines: paired in order, as before the origins (%g, %g)", t0, t1);
    rc = reinstall(a, one_edited, &t0, &t1);
    ok(!rc && t0 == 0.01 && t1 == 0.0, "one moved: the other by its origin, the moved one the rest (%g, %g)", t0, t1);
    rc = reinstall(a, no_origin, &t0, &t1);
    ok(!rc && t0 == 0.0 && t1 == 0.01, "hooks of no origin: paired in order, as before (%g, %g)", t0, t1);
    /* the origins are in the file, and a save of the loaded shell writes them again */
    void *buf, *again;
    size_t len, len2;
    rc = as_save_mem(a, NULL, 0, &buf, &len, err, sizeof err);
    ok(!rc && memmem(buf, len, "\x0fx.lua:1@x.lua:9", 16) && memmem(buf, len, "\x10x.lua:2@x.lua:10", 17),
       "the origins saved, after their lengths");
    rc = as_load_mem(&b, buf, len, NULL, NULL, err, sizeof err);
    if (!rc) rc = as_save_mem(b, NULL, 0, &again, &len2, err, sizeof err);
    ok(!rc && len2 == len && !memcmp(again, buf, len), "a load, then a save: the very same bytes, origins included");
    if (!rc) free(again);
    if (b) {
        reversed(b);
        as_restore_watches(b, err, sizeof err);
        d.max_steps = 1;
        as_run(b, &d, NULL);
        d.max_steps = 7;
        rc = as_save_mem(b, NULL, 0, &again, &len2, err, sizeof err);
    }
    ok(b && !rc && memmem(again, len2, "\x0fx.lua:1@x.lua:9", 16) && memmem(again, len2, "\x10x.lua:2@x.lua:10", 17),
       "installed again in the other order, run, saved: the origins again (%s)", rc ? err : "ok");
    if (b && !rc) free(again);
    as_free(b);
    free(buf);
    as_free(a);
    /* at= hooks made at the install time: no time as saved, paired by origin */
    a = globe(5, 6);
    as_set_dynamics(a, &dy);
    as_add_hook_from(a, AS_HOOK_BEFORE_FORCE, at(0.5), count_hook, &sink, NULL, 0, "late", "x.lua:3@x.lua:11");
    as_add_hook_from(a, AS_HOOK_BEFORE_FORCE, at(0.6), count_hook, &sink, NULL, 0, "late", "x.lua:4@x.lua:12");
    as_run(a, &d, NULL);
    rc = reinstall(a, late_reversed, &t0, &t1);
    ok(!rc && t0 == 0.6 && t1 == 0.5, "two at= of one name, no time as saved, the other order: each its own time (%g, %g)", t0, t1);
    as_free(a);
    /* a bad origin: 64 bytes or more, a NUL, past the payload's end (the
     * one hook's origin of 15 bytes ends 8 bytes, the extra data's length,
     * before the file's end); one too long refused at the add */
    a = globe(5, 6);
    add_from(a, at(0.5), "o.lua:1@o.lua:2", &sink);
    rc = as_save_mem(a, NULL, 0, &buf, &len, err, sizeof err);
    unsigned char *p = buf;
    if (!rc) older_file(p, len, len - 9, 9), len--; /* a version-9 file: the landing's byte (0, none) cut out */
    ok(!rc && p[len - 24] == 15 && !memcmp(p + len - 23, "o.lua:1@o.lua:2", 15), "one hook's origin, before the extra data's length");
    const struct { size_t off; unsigned char v; } bad[] = {{24, 64}, {20, 0}, {24, 255}, {24, 16}};
    for (size_t k = 0; !rc && k < sizeof bad / sizeof *bad; k++) {
        unsigned char *q = malloc(len);
        memcpy(q, p, len);
        q[len - bad[k].off] = bad[k].v;
        fix_checksum(q, len);
        err[0] = 0;
        int lrc = as_load_mem(&b, q, len, NULL, NULL, err, sizeof err);
        ok(lrc == AS_EINVAL && strstr(err, "(hook origin)") && !strchr(err, '\n'), "a bad hook origin is refused: %s", err);
        if (!lrc) as_free(b);
        free(q);
    }
    free(buf);
    char longer[AS_HOOK_ORIGIN_MAX + 1];
    memset(longer, 'o', AS_HOOK_ORIGIN_MAX);
    longer[AS_HOOK_ORIGIN_MAX] = 0;
    as_trigger *t = at(0.5);
    ok(add_from(a, t, longer, &sink) < 0 && strstr(as_error(a), "hook origin longer than 63 bytes"),
       "an origin too long is refused at the add: %s", as_error(a));
    as_trigger_free(t);
    as_free(a);
    /* a removed hook keeps its origin: a hook of another origin installed
     * after it does not supersede it, one of its origin does */
    a = globe(5, 6);
    add_from(a, at(0.5), "x.lua:1@x.lua:9", &sink);
    during_a_step(a, remove_x);
    add_from(a, at(0.7), "x.lua:2@x.lua:10", &sink);
    int n = saved_hooks(a, &b);
    ok(n == 2 && a->ntomb == 1 && !strcmp(a->tomb[0].origin, "x.lua:1@x.lua:9"),
       "a removed hook keeps its origin, not superseded by a hook of another (%d saved)", n);
    if (b) {
        add_from(b, at(0.9), "x.lua:2@x.lua:10", &sink);
        add_from(b, at(0.8), "x.lua:1@x.lua:9", &sink);
        as_restore_watches(b, err, sizeof err);
    }
    ok(b && as_callback_count(b) == 1 && as_callback_at(b, 0)->trigger->t0 == 0.7,
       "installed again in the other order: the removed one removed again, the other live with its time");
    as_free(b);
    add_from(a, at(0.5), "x.lua:1@x.lua:9", &sink);
    n = saved_hooks(a, &b);
    ok(n == 2 && a->ntomb == 0, "a hook of its origin installed again supersedes it (%d saved, all live)", n);
    as_free(b);
    as_free(a);
    /* a removed hook no hook takes on a load: the loaded shell's still,
     * saved after a step; a third load that installs it removes it again */
    a = globe(5, 6);
    as_set_dynamics(a, &dy);
    add_from(a, at(0.02), "x.lua:1@x.lua:9", &sink);
    during_a_step(a, remove_x);
    add_from(a, period(0.03, 0), "x.lua:2@x.lua:10", &sink);
    n = saved_hooks(a, &b);
    if (b) {
        add_from(b, period(0.03, 0), "x.lua:2@x.lua:10", &sink); /* not the removed one */
        as_restore_watches(b, err, sizeof err);
        d.max_steps = 3;
        as_run(b, &d, NULL);
    }
    int n2 = b ? saved_hooks(b, &c) : -1;
    ok(n == 2 && b && b->ntomb == 1 && n2 == 2, "a removed hook the load did not install: the shell's, saved again (%d, %d)", n, n2);
    long calls = 0;
    if (c) {
        add_from(c, at(0.02), "x.lua:1@x.lua:9", &calls);
        add_from(c, period(0.03, 0), "x.lua:2@x.lua:10", &sink);
        as_restore_watches(c, err, sizeof err);
        as_run(c, &d, NULL);
    }
    ok(c && as_callback_count(c) == 1 && calls == 0, "a third load that installs it removes it again (%ld calls)", calls);
    as_free(c);
    as_free(b);
    as_free(a);
}

/* An adaptive run stopped at tmax lands there by its last step's dense
 * output and keeps that step's end, so a run to T extended to 2 T is the
 * run to 2 T bit for bit, in memory and through a file (format 10); a
 * version-9 file of a landed state loads with no landing; a bad landing
 * is refused; a landed state moved before the next run goes on from where
 * it was moved; a clone of the landed state keeps its landing. */
static as_shell *adaptive_globe(int m)
{
    as_shell *s = globe(6, 8);
    as_set_integrator(s, m);
    as_set_pressure(s, 0.05);
    return s;
}

static void test_landing(void)
{
    char err[256];
    for (int m = 0; m < AS_INT_COUNT; m++) {
        if (!as_integrator_adaptive(m)) continue;
        const char *name = as_integrator_name(m);
        as_run_def to2 = {2, 0, 0}, to1 = {1, 0, 0};
        as_shell *a = adaptive_globe(m), *b = adaptive_globe(m);
        as_run(a, &to2, NULL);
        as_run(b, &to1, NULL);
        ok(b->t == 1 && a->t == 2, "%s: a run to tmax lands there exactly (t = %.17g, %.17g)", name, b->t, a->t);
        void *buf;
        size_t len;
        int rc = as_save_mem(b, NULL, 0, &buf, &len, err, sizeof err);
        unsigned char *p = buf;
        size_t block = 1 + 8 + 9 * 8 * (size_t)b->nv;
        ok(!rc && p[8] == 10 && p[len - 8 - block] == 1, "%s: the landed state's file holds the step's end (format 10)", name);
        as_shell *c = NULL, *d = NULL;
        rc = rc ? rc : as_load_mem(&c, p, len, NULL, NULL, err, sizeof err);
        if (!rc) as_run(c, &to2, NULL);
        /* a clone keeps the landing too (its step's end), and the original's
         * stays; a clone counts its own force evaluations and switches */
        as_shell *k = as_clone(b);
        if (k) {
            as_run(k, &to2, NULL);
            k->force_evals += b->force_evals, k->switches += b->switches;
        }
        ok(k && same_state(a, k), "%s: a clone of the landed state run to 2: the run to 2 bit for bit (%ld, %ld steps)", name,
           a->step, k ? k->step : -1L);
        as_free(k);
        as_run(b, &to2, NULL);
        ok(!rc && same_state(a, b) && same_state(a, c),
           "%s: run to 1, then to 2, in memory and through a file: the run to 2 bit for bit (%ld, %ld, %ld steps)", name,
           a->step, b->step, c ? c->step : -1L);
        /* malformed: the flag, the time */
        unsigned char *q = malloc(len);
        memcpy(q, p, len);
        q[len - 8 - block] = 2;
        fix_checksum(q, len);
        err[0] = 0;
        int lrc = as_load_mem(&d, q, len, NULL, NULL, err, sizeof err);
        ok(lrc == AS_EINVAL && strstr(err, "(landing)"), "%s: a landing flag of 2 refused: %s", name, err);
        if (!lrc) as_free(d);
        memcpy(q, p, len);
        put_le(q + len - 8 - block + 1, 0x3ff0000000000000ULL, 8); /* t = 1, not after the landed state's */
        fix_checksum(q, len);
        err[0] = 0;
        lrc = as_load_mem(&d, q, len, NULL, NULL, err, sizeof err);
        ok(lrc == AS_EINVAL && strstr(err, "(landing)"), "%s: a landing's step ending at the landed time refused: %s", name, err);
        if (!lrc) as_free(d);
        /* version 9: the block cut out (its flag 0), and it loads as landed nowhere */
        size_t at = len - 8 - block, l9 = at + 1 + 8; /* the flag 0, then the extra data's length */
        memcpy(q, p, len);
        q[at] = 0;
        memmove(q + at + 1, q + len - 8, 8);
        older_file(q, l9, at, 9);
        lrc = as_load_mem(&d, q, l9 - 1, NULL, NULL, err, sizeof err);
        ok(lrc == AS_OK && d->t == 1, "%s: a version-9 file of the landed state loads, at t = %.17g (%s)", name, lrc ? -1.0 : d->t,
           lrc ? err : "ok");
        if (!lrc) {
            as_run(d, &to2, NULL);
            ok(d->t == 2 && !same_state(a, d), "%s: ... and runs on from the landed state itself (t = %.17g)", name, d->t);
            as_free(d);
        }
        free(q);
        /* a landed state moved: the next run goes on from it, not from the step's end */
        as_shell *e = adaptive_globe(m);
        as_run(e, &to1, NULL);
        e->x[0] += 1e-9;
        as_touch_positions(e);
        as_run(e, &to2, NULL);
        ok(e->t == 2 && !same_state(a, e) && e->step < a->step + 50, "%s: a landed state moved goes on from where it was moved", name);
        free(buf);
        as_free(a), as_free(b), as_free(c), as_free(e);
    }
}

int main(void)
{
    prepare();
    test_landing();
    for (int i = 0; i < AS_INT_COUNT; i++) test_continuation(i);
    test_unrestored_differs();
    test_resave();
    test_fields();
    test_corruption();
    test_files();
    test_restore_mismatch();
    test_hook_states();
    test_tombstones();
    test_hook_origins();
    as_free(prepared);
    return tap_done();
}
