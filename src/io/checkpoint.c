/* Checkpoints: the whole state of a shell in one binary file, so that a run
 * stopped at a step boundary goes on bit for bit after a load.
 *
 * Layout, every number little-endian whatever the host:
 *   header (32 bytes): magic "ASHELLCK", u32 format version, u32 header
 *     size (32), u64 payload length, u64 FNV-1a 64 of the payload (version
 *     9 on: of the version, size and length's 16 bytes, then the payload;
 *     a version-9 file without hooks is a version-8 payload byte for byte,
 *     so a flipped version would load unseen)
 *   payload, in this order:
 *     globe: f64 R, i32 ntheta, i32 nphi; i32 nv, i32 ns (cross-checked)
 *     dynamics: f64 m, zeta, dt; i32 integrator, exact_angle; i32 fix_drift
 *       (version 2 on; version 1 files, without it, load with fix_drift 0);
 *       i32 pole (version 3 on; older files load with the default, circle);
 *       i32 symmetry, i32 v_full (version 4 on; older files load as none, and
 *       with v the scheme's own velocity; an axial shell whose state a
 *       callback took off the subspace is saved as none, so it loads)
 *     steady: f64 vtol, settle; i32 check_every
 *     f64 t; i64 step; f64 pressure, last_switch_t; i64 switches,
 *     force_evals; f64 runaway_length; f64 step_rest (version 5 on: the rest
 *     of a step cut at a located switch, the next step's length; older
 *     files load with 0, a step of dt)
 *     f64 x[3 nv], v[3 nv], K[ns], K0[ns], l0[ns]
 *     u8 forces cached; if 1, f64 f[3 nv] (so the next step evaluates
 *     forces exactly as the uninterrupted run would, force_evals included)
 *     u32 watches; each: i32 quantity, f64 threshold, u8 initial, u8
 *     primed, u8 name length, name, trigger tree, i8 side[ns]
 *     f64 dt_asked, dt_adapted (version 7 on; older files load with 0): an
 *       adaptive run's dt as the caller set it and the last step the
 *       method wrote, so a fixed method chosen after it steps as asked
 *     u32 hooks (version 6 on; older files have none): each hook in
 *       order, u8 point, u8 name length, name, trigger tree (its state:
 *       an at= that fired, a period's next mark), u8 removed (version 8
 *       on; older files: 0): 1 for a tombstone, a hook removed during the
 *       run (tombstones.c), in its place by id among the live ones; u8
 *       origin length, origin (version 9 on; older files: none): where the
 *       hook's code is, its first key on a resume; a hook whose tree would
 *       not load back is left out
 *     u8 landed (version 10 on; older files: 0): 1 when an adaptive run
 *       landed on tmax by its last step's dense output, then f64 the
 *       step's end time and f64 x[3 nv], v[3 nv], f[3 nv] at that end,
 *       which the next run goes back to (adaptive.c, as_adapt_take_back)
 *     u64 extra length, extra bytes (the caller's blob)
 *   a trigger tree: u8 kind (255: none); i64 n, phase; f64 t0, period,
 *     next; u8 fired; then the trees a and b.
 *
 * The topology is not stored: as_globe rebuilds it from the globe def.
 * Reading checks everything that could index memory or divide by zero
 * before use, and allocates only what the file's own size accounts for. */
#include "activeshell.h"
#include "as_axial.h"
#include "internal.h"
#include "stash.h"

#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define MAGIC "ASHELLCK"
#define HEADER 32
#define NO_TRIGGER 255
#define MAX_DEPTH 64 /* trigger trees deeper than this are refused */

/* FNV-1a 64 of len bytes, on from h */
static uint64_t fnv_on(uint64_t h, const unsigned char *p, size_t len)
{
    for (size_t i = 0; i < len; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

#define FNV_BASIS 0xcbf29ce484222325ULL

uint64_t as_checksum(const void *data, size_t len)
{
    if (len > 0) AS_NEED(data, NULL, NULL, 0, 0); /* 0, which len real bytes hash to with odds 2^-64 */
    return fnv_on(FNV_BASIS, data, len);
}

uint64_t as_checkpoint_sum(const unsigned char *file, size_t plen)
{
    uint32_t version = (uint32_t)file[8] | (uint32_t)file[9] << 8 | (uint32_t)file[10] << 16 | (uint32_t)file[11] << 24;
    uint64_t h = version >= 9 ? fnv_on(FNV_BASIS, file + 8, 16) : FNV_BASIS;
    return fnv_on(h, file + HEADER, plen);
}

/* ---- writing ---- */

typedef struct wbuf {
    unsigned char *p;
    size_t n, cap;
    int nomem;
} wbuf;

static void put(wbuf *b, const void *src, size_t len)
{
    if (b->nomem) return;
    if (len > b->cap - b->n) {
        size_t cap = b->cap ? b->cap : 4096;
        while (len > cap - b->n) {
            if (cap > SIZE_MAX / 2) {
                b->nomem = 1;
                return;
            }
            cap *= 2;
        }
        unsigned char *p = realloc(b->p, cap);
        if (!p) {
            b->nomem = 1;
            return;
        }
        b->p = p;
        b->cap = cap;
    }
    memcpy(b->p + b->n, src, len);
    b->n += len;
}

static void put_u64(wbuf *b, uint64_t v)
{
    unsigned char c[8];
    for (int i = 0; i < 8; i++) c[i] = (unsigned char)(v >> (8 * i));
    put(b, c, 8);
}

static void put_u32(wbuf *b, uint32_t v)
{
    unsigned char c[4];
    for (int i = 0; i < 4; i++) c[i] = (unsigned char)(v >> (8 * i));
    put(b, c, 4);
}

static void put_u8(wbuf *b, unsigned v)
{
    unsigned char c = (unsigned char)v;
    put(b, &c, 1);
}

static void put_i32(wbuf *b, int v) { put_u32(b, (uint32_t)v); }
static void put_i64(wbuf *b, long v) { put_u64(b, (uint64_t)(int64_t)v); }

static void put_f64(wbuf *b, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    put_u64(b, u);
}

static void put_f64s(wbuf *b, const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++) put_f64(b, v[i]);
}

static int put_trigger(wbuf *b, const as_trigger *t, int depth)
{
    if (!t) {
        put_u8(b, NO_TRIGGER);
        return 0;
    }
    if (depth >= MAX_DEPTH) return -1;
    if (as_trigger_node_problem(t, 0)) return -2; /* the loader would refuse it */
    put_u8(b, (unsigned)t->kind);
    put_i64(b, t->n);
    put_i64(b, t->phase);
    put_f64(b, t->t0);
    put_f64(b, t->period);
    put_f64(b, t->next);
    put_u8(b, t->fired != 0);
    int rc = put_trigger(b, t->a, depth + 1);
    return rc ? rc : put_trigger(b, t->b, depth + 1);
}

static int finite_all(const double *v, size_t n, size_t *where)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) {
            *where = i;
            return 0;
        }
    return 1;
}



/* A watch's parameters and flags; its trigger and sides follow. */
static void put_watch(wbuf *b, int quantity, double threshold, int initial, int primed, const char *name)
{
    size_t len = strnlen(name, 47);
    put_i32(b, quantity);
    put_f64(b, threshold);
    put_u8(b, initial != 0);
    put_u8(b, primed != 0);
    put_u8(b, (unsigned)len);
    put(b, name, len);
}

/* A hook's point, name, trigger tree, removed flag and origin: 1, or 0
 * where the tree would not load back (edited after it was taken: dropped,
 * sharing nodes, too deep, a bad node), which is left out: its hook then
 * starts afresh on a load, as a new one does. */
static int put_hook(wbuf *b, int point, const char *name, const char *origin, const as_trigger *trig, int dropped,
                    int removed)
{
    if (dropped || (trig && as_trigger_nodes(trig, AS_TRIGGER_WALK_BUDGET) < 0)) return 0;
    wbuf tree = {0};
    int rc = put_trigger(&tree, trig, 0);
    if (tree.nomem) b->nomem = 1;
    if (rc || tree.nomem) {
        free(tree.p);
        return 0;
    }
    size_t len = strnlen(name, 47);
    put_u8(b, (unsigned)point);
    put_u8(b, (unsigned)len);
    put(b, name, len);
    put(b, tree.p, tree.n);
    put_u8(b, removed != 0);
    size_t ol = strnlen(origin, AS_HOOK_ORIGIN_MAX - 1);
    put_u8(b, (unsigned)ol);
    put(b, origin, ol);
    free(tree.p);
    return 1;
}

static const char *checkpoint_problem(const as_shell *s); /* what would not load back, or NULL */

/* The globe, dynamics, counters and arrays, and F where the cache holds it
 * (a load then needs no evaluation to go on bitwise). */
static void put_state(wbuf *b, const as_shell *s)
{
    size_t nv3 = 3 * (size_t)s->nv, ns = (size_t)s->ns, at;
    put_f64(b, s->globe.R);
    put_i32(b, s->globe.ntheta);
    put_i32(b, s->globe.nphi);
    put_i32(b, s->nv);
    put_i32(b, s->ns);
    put_f64(b, s->dyn.m);
    put_f64(b, s->dyn.zeta);
    put_f64(b, s->dyn.dt);
    put_i32(b, s->dyn.integrator);
    put_i32(b, s->dyn.exact_angle);
    put_i32(b, s->dyn.fix_drift);
    put_i32(b, s->dyn.pole);
    put_i32(b, s->symmetry && as_sym_holds(s) ? s->symmetry : AS_SYM_NONE); /* a state off the subspace loads as none */
    put_i32(b, s->v_full);
    put_f64(b, s->steady.vtol);
    put_f64(b, s->steady.settle);
    put_i32(b, s->steady.check_every);
    put_f64(b, s->t);
    put_i64(b, s->step);
    put_f64(b, s->pressure);
    put_f64(b, s->last_switch_t);
    put_i64(b, s->switches);
    put_i64(b, s->force_evals);
    put_f64(b, s->runaway_length);
    put_f64(b, s->step_rest);
    put_f64s(b, s->x, nv3);
    put_f64s(b, s->v, nv3);
    put_f64s(b, s->K, ns);
    put_f64s(b, s->K0, ns);
    put_f64s(b, s->l0, ns);
    int cached = as_forces_current(s) && finite_all(s->f, nv3, &at);
    put_u8(b, (unsigned)cached);
    if (cached) put_f64s(b, s->f, nv3);
}

/* The watches: quantity, threshold, sides and trigger tree each. AS_OK,
 * or AS_EINVAL with the watch named where its tree would not load back. */
static int put_watches(wbuf *b, const as_shell *s, char *err, size_t errlen)
{
    /* Watch states read from a file and not applied yet are still the
     * truth while no installed watch has run (a load, then a save before
     * the first step): they are written instead. */
    const stash *st = find_stash(s);
    if (st && st->n == 0) st = NULL; /* (a file with hook states alone) */
    int nw = as_watch_count(s);
    for (int i = 0; st && i < nw; i++)
        if (as_watch_at(s, i)->primed) st = NULL;
    if (st) nw = st->n;
    put_u32(b, (uint32_t)nw);
    for (int i = 0; i < nw; i++) {
        const as_trigger *trig;
        const char *name;
        int dropped = 0; /* a tree holding itself or a node twice: not walked (run.c) */
        if (st) {
            const saved_watch *w = &st->w[i];
            put_watch(b, w->quantity, w->threshold, w->initial, w->primed, w->name);
            trig = w->trigger, name = w->name;
        } else {
            const as_watch *w = as_watch_at(s, i);
            put_watch(b, w->quantity, w->threshold, w->initial, w->primed, w->name);
            trig = w->trigger, name = w->name, dropped = w->trigger_dropped;
        }
        /* nor a tree edited to share nodes, which would be written down
         * every path */
        int trc = dropped || (trig && as_trigger_nodes(trig, AS_TRIGGER_WALK_BUDGET) < 0) ? -2 : put_trigger(b, trig, 0);
        if (trc == -2) /* a field changed after the watch took it (the struct is the caller's to write) */
            return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: the trigger of watch '%s' would not load back; not saved",
                        name);
        if (trc)
            return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: trigger of watch '%s' nested deeper than %d", name,
                        MAX_DEPTH);
        put(b, st ? st->w[i].side : as_watch_at(s, i)->side, (size_t)s->ns);
    }
    return AS_OK;
}

/* The hooks' trigger states: the stash's while they wait and the shell
 * has not stepped since its load (a load, then a save), else the live
 * hooks' and the tombstones'. A hook whose tree would not load back is
 * left out (put_hook), so the count is written once they are. */
static void put_hooks(wbuf *b, const as_shell *s)
{
    const stash *hs = find_stash(s);
    if (hs && (!hs->has_hooks || hs->step != s->step)) hs = NULL;
    size_t count_at = b->n;
    uint32_t nh = 0;
    put_u32(b, 0); /* filled in below */
    if (hs)
        for (int i = 0; i < hs->nh; i++)
            nh += put_hook(b, hs->h[i].point, hs->h[i].name, hs->h[i].origin, hs->h[i].trigger, 0, hs->h[i].removed);
    else /* the live hooks and the tombstones, both by id: in the order they were installed */
        for (int i = 0, k = 0; i < s->ncb || k < s->ntomb;) {
            const as_callback *c = i < s->ncb ? &s->cb[i] : NULL;
            if (c && (c->dead || c->type == AS_CB_WATCH)) {
                i++;
                continue;
            }
            if (!c || (k < s->ntomb && s->tomb[k].id < c->id)) { /* (no hook left: a tombstone is, by the loop's test) */
                const as_tombstone *t = &s->tomb[k++];
                nh += put_hook(b, t->point, t->name, t->origin, t->trigger, 0, 1);
            } else {
                nh += put_hook(b, c->type, c->name, c->origin, c->trigger, c->trigger_dropped, 0);
                i++;
            }
        }
    if (!b->nomem)
        for (int i = 0; i < 4; i++) b->p[count_at + i] = (unsigned char)(nh >> (8 * i));
}

int as_save_mem(const as_shell *s, const void *extra, size_t extra_len, void **out, size_t *out_len,
                char *err, size_t errlen)
{
    AS_NEED(out, NULL, err, errlen, AS_EINVAL);
    *out = NULL;
    AS_NEED(out_len, NULL, err, errlen, AS_EINVAL);
    *out_len = 0;
    AS_NEED(s, NULL, err, errlen, AS_EINVAL);
    size_t nv3 = 3 * (size_t)s->nv, at;
    if (s->in_step) return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: cannot save during a step");
    if (extra_len > 0) AS_NEED(extra, NULL, err, errlen, AS_EINVAL);
    /* a diverged state must never replace the last good checkpoint */
    if (!finite_all(s->x, nv3, &at) || !finite_all(s->v, nv3, &at))
        return as_fail_to(err, errlen, AS_EINVAL,
                    "checkpoint: the state is not finite (vertex %zu at t=%g); not saved", at / 3 + s->index_base, s->t);
    /* nor a file that would not load back */
    const char *bad = checkpoint_problem(s);
    if (bad) return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: the state's %s would not load back; not saved", bad);
    wbuf b = {0};
    unsigned char hdr[HEADER] = {0};
    put(&b, hdr, HEADER); /* filled in at the end */
    put_state(&b, s);
    int rc = put_watches(&b, s, err, errlen);
    if (rc) {
        free(b.p);
        return rc;
    }
    put_f64(&b, s->dt_asked);
    put_f64(&b, s->dt_adapted);
    put_hooks(&b, s);
    /* an adaptive run landed on tmax: the step's end it landed by (version 10) */
    double t_full;
    const double *full = as_adapt_landing(s, &t_full);
    put(&b, (const unsigned char[]){full != NULL}, 1);
    if (full) {
        put_f64(&b, t_full);
        for (size_t i = 0; i < 9 * (size_t)s->nv; i++) put_f64(&b, full[i]);
    }
    put_u64(&b, (uint64_t)extra_len);
    if (extra_len) put(&b, extra, extra_len);
    if (b.nomem) {
        free(b.p);
        return as_fail_to(err, errlen, AS_ENOMEM, "checkpoint: out of memory");
    }
    wbuf h = {.p = b.p, .n = 0, .cap = HEADER};
    put(&h, MAGIC, 8);
    put_u32(&h, AS_CHECKPOINT_VERSION);
    put_u32(&h, HEADER);
    put_u64(&h, (uint64_t)(b.n - HEADER));
    put_u64(&h, as_checkpoint_sum(b.p, b.n - HEADER));
    *out = b.p;
    *out_len = b.n;
    return AS_OK;
}

/* Writes all of buf to f and closes it; 0, or the errno of the first
 * failure (a full disk shows at fwrite, fflush, fsync or fclose). */
static int write_all(FILE *f, const void *buf, size_t len, int sync)
{
    int e = 0;
    if (fwrite(buf, 1, len, f) != len) e = errno ? errno : EIO;
    if (!e && fflush(f) != 0) e = errno;
    if (!e && sync && fsync(fileno(f)) != 0 && errno != EINVAL) e = errno; /* EINVAL: not syncable */
    if (fclose(f) != 0 && !e) e = errno;
    return e;
}

/* The folder of path, synced so that the rename itself is on disk. */
static void sync_folder(const char *path)
{
    const char *slash = strrchr(path, '/');
    char dir[4096];
    if (!slash) snprintf(dir, sizeof dir, ".");
    else if (slash == path) snprintf(dir, sizeof dir, "/");
    else if ((size_t)(slash - path) < sizeof dir) snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    else return;
    int fd = open(dir, O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
        fsync(fd);
        close(fd);
    }
}

int as_save(const as_shell *s, const char *path, const void *extra, size_t extra_len, char *err,
            size_t errlen)
{
    AS_NEED(s, NULL, err, errlen, AS_EINVAL);
    AS_NEED(path, NULL, err, errlen, AS_EINVAL);
    if (extra_len > 0) AS_NEED(extra, NULL, err, errlen, AS_EINVAL);
    /* a name that is not a regular file is never replaced: a character
     * device (/dev/null) is written through, anything else refused before
     * it is opened (a FIFO would block) */
    struct stat st;
    int direct = 0;
    char link[768];
    if (as_output_is_link(path, link, sizeof link))
        return as_fail_to(err, errlen, AS_EIO, "checkpoint: cannot write '%s': %s", path, link);
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        if (!S_ISCHR(st.st_mode))
            return as_fail_to(err, errlen, AS_EIO, "checkpoint: cannot write '%s': not a regular file (%s)", path,
                        S_ISDIR(st.st_mode) ? "a directory" : S_ISFIFO(st.st_mode) ? "a FIFO" : "a special file");
        direct = 1;
    }
    void *buf;
    size_t len;
    int rc = as_save_mem(s, extra, extra_len, &buf, &len, err, errlen);
    if (rc) return rc;
    if (direct) {
        FILE *f = fopen(path, "wb");
        int e = f ? write_all(f, buf, len, 0) : errno;
        free(buf);
        if (e) return as_fail_to(err, errlen, AS_EIO, "checkpoint: cannot write '%s': %s", path, strerror(e));
        return AS_OK;
    }
    size_t pl = strlen(path);
    char *tmp = malloc(pl + 5);
    if (!tmp) {
        free(buf);
        return as_fail_to(err, errlen, AS_ENOMEM, "checkpoint: out of memory");
    }
    int lock = -1; /* the temporary file's (tmplock.c), held until the rename */
    memcpy(tmp, path, pl);
    memcpy(tmp + pl, ".tmp", 5);
    /* temporary name, flushed to disk, then renamed: a reader or a crash
     * sees the old checkpoint or the new one, never half of one (a .tmp
     * that is not a regular file is refused by its lock) */
    char why[256];
    FILE *f = as_tmp_open(tmp, &lock, why, sizeof why);
    if (!f) {
        rc = as_fail_to(err, errlen, AS_EIO, "checkpoint: cannot write '%s': %s", path, why);
        goto out;
    }
    int e = write_all(f, buf, len, 1);
    if (e) {
        rc = as_fail_to(err, errlen, AS_EIO, "checkpoint: cannot write '%s': %s", path, strerror(e));
        remove(tmp);
        goto out;
    }
    if (rename(tmp, path)) {
        rc = as_fail_to(err, errlen, AS_EIO, "checkpoint: cannot rename '%s' to '%s': %s", tmp, path, strerror(errno));
        remove(tmp);
        goto out;
    }
    sync_folder(path);
out:
    as_tmp_unlock(lock);
    free(tmp);
    free(buf);
    return rc;
}

/* ---- reading ---- */

typedef struct rbuf {
    const unsigned char *p;
    size_t n, off;
    int short_read;
} rbuf;

static const unsigned char *take(rbuf *r, size_t len)
{
    if (r->short_read || len > r->n - r->off) {
        r->short_read = 1;
        return NULL;
    }
    const unsigned char *p = r->p + r->off;
    r->off += len;
    return p;
}

/* A name of nl bytes (nl below its room, checked by the caller) into dst,
 * NUL-terminated: 0, or -1 when the file ends first or it holds a NUL. */
static int get_name(rbuf *r, unsigned nl, char *dst)
{
    const unsigned char *name = take(r, nl);
    if (!name || memchr(name, 0, nl)) return -1;
    memcpy(dst, name, nl);
    dst[nl] = 0;
    return 0;
}

static uint64_t get_u64(rbuf *r)
{
    const unsigned char *c = take(r, 8);
    uint64_t v = 0;
    if (c)
        for (int i = 0; i < 8; i++) v |= (uint64_t)c[i] << (8 * i);
    return v;
}

static uint32_t get_u32(rbuf *r)
{
    const unsigned char *c = take(r, 4);
    uint32_t v = 0;
    if (c)
        for (int i = 0; i < 4; i++) v |= (uint32_t)c[i] << (8 * i);
    return v;
}

static unsigned get_u8(rbuf *r)
{
    const unsigned char *c = take(r, 1);
    return c ? *c : 0;
}

static int get_i32(rbuf *r) { return (int)(int32_t)get_u32(r); }
static long get_i64(rbuf *r) { return (long)(int64_t)get_u64(r); }

static double get_f64(rbuf *r)
{
    uint64_t u = get_u64(r);
    double v;
    memcpy(&v, &u, 8);
    return v;
}

static void get_f64s(rbuf *r, double *v, size_t n)
{
    for (size_t i = 0; i < n; i++) v[i] = get_f64(r);
}

static const char *get_trigger(rbuf *r, as_trigger **out, int depth)
{
    *out = NULL;
    unsigned kind = get_u8(r);
    if (r->short_read) return "trigger";
    if (kind == NO_TRIGGER) return NULL;
    if (kind > AS_TRIG_NOT) return "trigger kind";
    if (depth >= MAX_DEPTH) return "trigger nesting";
    as_trigger *t = as_trigger_new((int)kind);
    if (!t) return "out of memory";
    *out = t;
    t->n = get_i64(r);
    t->phase = get_i64(r);
    t->t0 = get_f64(r);
    t->period = get_f64(r);
    t->next = get_f64(r);
    t->fired = (int)get_u8(r);
    if (r->short_read) return "trigger";
    const char *e = get_trigger(r, &t->a, depth + 1);
    if (!e) e = get_trigger(r, &t->b, depth + 1);
    if (e) return e;
    /* the rules a callback's trigger is held to (triggers.c); its
     * predicate comes back from the live watch (as_restore_watches) */
    return as_trigger_node_problem(t, 0);
}

#define BAD(what)                                                                                            \
    do {                                                                                                     \
        rc = as_fail_to(err, errlen, AS_EINVAL, "checkpoint: malformed data (%s)%s", what,                          \
                  r.short_read ? ": the payload ends early" : "");                                           \
        goto out;                                                                                            \
    } while (0)

static int all_ok(const double *v, size_t n, double lo, int open)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i]) || v[i] < lo || (open && v[i] == lo)) return 0;
    return 1;
}

/* Checks a header of which `got` bytes are present, for a file of
 * file_len bytes; on success gives the payload length and checksum. */
static int check_header(const unsigned char *p, size_t got, uint64_t file_len, uint32_t *pversion, uint64_t *plen, uint64_t *sum,
                        char *err, size_t errlen)
{
    size_t m = got < 8 ? got : 8;
    if (got == 0 || memcmp(p, MAGIC, m))
        return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: not an activeshell checkpoint (%s)",
                    got ? "bad magic" : "empty file");
    if (got < HEADER)
        return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: truncated (%llu bytes, the header alone has %d)",
                    (unsigned long long)file_len, HEADER);
    rbuf h = {p, HEADER, 8, 0};
    uint32_t version = get_u32(&h), hsize = get_u32(&h);
    if (pversion) *pversion = version;
    *plen = get_u64(&h);
    *sum = get_u64(&h);
    if (version < 1 || version > AS_CHECKPOINT_VERSION)
        return as_fail_to(err, errlen, AS_EINVAL,
                    "checkpoint: format version %u is not supported (this build reads version %d)", version,
                    AS_CHECKPOINT_VERSION);
    if (hsize != HEADER)
        return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: corrupted header (header size %u)", hsize);
    if (*plen > file_len - HEADER)
        return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: truncated (%llu of %llu payload bytes present)",
                    (unsigned long long)(file_len - HEADER), (unsigned long long)*plen);
    if (*plen < file_len - HEADER)
        return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: corrupted (%llu bytes after the payload)",
                    (unsigned long long)(file_len - HEADER - *plen));
    return AS_OK;
}

/* What a checkpoint's values must be. The loader refuses a file that
 * breaks one; the saver refuses to write such a state (its file would
 * not load back). Each is 1 where the value is wrong. */
static int bad_steady(const as_steady_def *st)
{
    return !(st->vtol > 0) || !isfinite(st->vtol) || !(st->settle >= 0) || !isfinite(st->settle) || st->check_every < 1 ||
           st->check_every > 1000000000;
}

/* the counters as a run can make them (AS_COUNT_MAX) */
static int bad_counters(const as_shell *s)
{
    return !isfinite(s->t) || s->step < 0 || s->step > AS_COUNT_MAX || !isfinite(s->pressure) || isnan(s->last_switch_t) ||
           s->switches < 0 || s->switches > AS_COUNT_MAX || s->force_evals < 0 || s->force_evals > AS_COUNT_MAX ||
           !(s->runaway_length >= 0);
}

/* the rest of a step cut at a located switch is a part of one step */
static int bad_rest(const as_shell *s) { return !(s->step_rest >= 0) || !(s->step_rest <= s->dyn.dt); }

/* an adaptive run's dts: 0 (none) or a positive, finite, normal step */
static int bad_step(double h) { return h != 0 && !(h >= DBL_MIN && isfinite(h)); }
static int bad_adapted(const as_shell *s) { return bad_step(s->dt_asked) || bad_step(s->dt_adapted); }

static int bad_springs(const as_shell *s)
{
    size_t ns = (size_t)s->ns;
    return !all_ok(s->K, ns, 0, 0) || !all_ok(s->K0, ns, 0, 0) || !all_ok(s->l0, ns, 0, 1);
}

static const char *checkpoint_problem(const as_shell *s)
{
    if (as_dynamics_problem(&s->dyn)) return "dynamics (m, zeta, dt, integrator, angle, pole)";
    if (bad_steady(&s->steady)) return "steady state (vtol, settle, check_every)";
    if (bad_counters(s)) return "time, step or pressure";
    if (bad_rest(s)) return "the rest of a cut step (step_rest)";
    if (bad_adapted(s)) return "adaptive steps (dt_asked, dt_adapted)";
    if (bad_springs(s)) return "spring constants or rest lengths";
    return NULL;
}

/* The parts of as_load_mem. Each reads on from r into s and returns NULL,
 * OOM, or the name of what is malformed. */
#define OOM "\001out of memory"

/* Dynamics, steady-state definition, time, step and pressure. */
static const char *read_scalars(rbuf *rp, as_shell *s, uint32_t version, int *symmetry)
{
    as_dynamics *d = &s->dyn;
    d->m = get_f64(rp);
    d->zeta = get_f64(rp);
    d->dt = get_f64(rp);
    d->integrator = get_i32(rp);
    d->exact_angle = get_i32(rp);
    d->fix_drift = version >= 2 ? get_i32(rp) : 0;
    d->pole = version >= 3 ? get_i32(rp) : AS_POLE_CIRCLE;
    *symmetry = version >= 4 ? get_i32(rp) : AS_SYM_NONE;
    if (*symmetry != AS_SYM_NONE && *symmetry != AS_SYM_AXIAL) return "symmetry";
    s->v_full = version >= 4 ? get_i32(rp) : 0;
    if (s->v_full != 0 && s->v_full != 1) return "velocity kind (v_full)";
    if (rp->short_read || as_dynamics_problem(d)) return "dynamics";
    s->steady.vtol = get_f64(rp);
    s->steady.settle = get_f64(rp);
    s->steady.check_every = get_i32(rp);
    if (rp->short_read || bad_steady(&s->steady)) return "steady state";
    s->t = get_f64(rp);
    s->step = get_i64(rp);
    s->pressure = get_f64(rp);
    s->last_switch_t = get_f64(rp);
    s->switches = get_i64(rp);
    s->force_evals = get_i64(rp);
    s->runaway_length = get_f64(rp);
    s->step_rest = version >= 5 ? get_f64(rp) : 0;
    if (rp->short_read || bad_counters(s)) return "time, step or pressure";
    if (bad_rest(s)) return "the rest of a cut step (step_rest)";
    return NULL;
}

/* Positions, velocities, springs and the force cache. */
static const char *read_arrays(rbuf *rp, as_shell *s)
{
    int nv = s->nv, ns = s->ns;
    size_t nv3 = 3 * (size_t)nv, nsz = (size_t)ns;
    get_f64s(rp, s->x, nv3);
    get_f64s(rp, s->v, nv3);
    get_f64s(rp, s->K, nsz);
    get_f64s(rp, s->K0, nsz);
    get_f64s(rp, s->l0, nsz);
    if (rp->short_read) return "arrays";
    if (!all_ok(s->x, nv3, -INFINITY, 0) || !all_ok(s->v, nv3, -INFINITY, 0)) return "positions or velocities";
    if (bad_springs(s)) return "spring constants or rest lengths";
    unsigned cached = get_u8(rp);
    if (cached > 1) return "force cache flag";
    if (cached) {
        get_f64s(rp, s->f, nv3);
        if (rp->short_read || !all_ok(s->f, nv3, -INFINITY, 0)) return "forces";
    }
    /* new state: the cached quantities are stale */
    as_touch_positions(s);
    s->k_version++;
    if (cached) as_forces_stamp(s);

    return NULL;
}

/* The watch states, into *stp (NULL when there are none). */
static const char *read_watches(rbuf *rp, size_t nsz, stash **stp)
{
    stash *st = NULL;
    uint32_t nw = get_u32(rp);
    if (rp->short_read) return "watch count";
    /* each watch holds at least its side array and 16 bytes more */
    if (nw > (rp->n - rp->off) / (nsz + 16)) return "watch count";
    if (nw) {
        st = *stp = calloc(1, sizeof *st);
        if (st) st->w = calloc(nw, sizeof *st->w);
        if (!st || !st->w) return OOM;
    }
    for (uint32_t i = 0; i < nw; i++) {
        saved_watch *w = &st->w[st->n++];
        w->quantity = get_i32(rp);
        w->threshold = get_f64(rp);
        w->initial = (int)get_u8(rp);
        w->primed = (int)get_u8(rp);
        unsigned nl = get_u8(rp);
        if (rp->short_read || w->quantity < 0 || w->quantity >= AS_Q_COUNT || !isfinite(w->threshold) ||
            w->initial > 1 || w->primed > 1 || nl >= sizeof w->name)
            return "watch";
        if (get_name(rp, nl, w->name)) return "watch name";
        const char *e = get_trigger(rp, &w->trigger, 0);
        if (e) {
            if (!strcmp(e, "out of memory")) {
                return OOM;
            }
            return e;
        }
        const unsigned char *side = take(rp, nsz);
        if (!side) return "watch sides";
        w->side = malloc(nsz);
        if (!w->side) {
            return OOM;
        }
        memcpy(w->side, side, nsz);
        for (size_t k = 0; k < nsz; k++)
            if (w->side[k] < -1 || w->side[k] > 1) return "watch sides";
    }
    return NULL;
}

/* An adaptive run's landing on tmax (version 10 on): u8 0, or 1 and the
 * step's end it landed by, f64 t (after the state's) and x, v, f */
static const char *read_landing(rbuf *rp, as_shell *s)
{
    const unsigned char *flag = take(rp, 1);
    if (!flag || *flag > 1) return "landing";
    if (!*flag) return NULL;
    size_t n = 9 * (size_t)s->nv;
    double t_full = get_f64(rp);
    if (rp->short_read || !isfinite(t_full) || !(t_full > s->t) || !as_integrator_adaptive(s->dyn.integrator) ||
        n > (rp->n - rp->off) / 8)
        return "landing";
    double *full = malloc(n * sizeof *full);
    if (!full) return OOM;
    for (size_t i = 0; i < n; i++) full[i] = get_f64(rp);
    int rc = rp->short_read ? AS_EINVAL : as_adapt_set_landing(s, t_full, full);
    free(full);
    return rc == AS_ENOMEM ? OOM : rc ? "landing" : NULL;
}

/* The hooks' trigger states (version 6 on), into *stp (made when there is
 * none: a file with no watches); from version 8 on, with the tombstones. */
static const char *read_hooks(rbuf *rp, stash **stp, long step, uint32_t version)
{
    uint32_t nh = get_u32(rp);
    if (rp->short_read) return "hook count";
    /* each hook holds at least its point, name length and trigger kind
     * (and its removed flag, its origin's length) */
    if (nh > (rp->n - rp->off) / (version >= 9 ? 5 : version >= 8 ? 4 : 3)) return "hook count";
    stash *st = *stp;
    if (!st && !(st = *stp = calloc(1, sizeof *st))) return OOM;
    st->has_hooks = 1;
    st->step = step;
    if (nh && !(st->h = calloc(nh, sizeof *st->h))) return OOM;
    for (uint32_t i = 0; i < nh; i++) {
        saved_hook *h = &st->h[st->nh++];
        h->point = (int)get_u8(rp);
        unsigned nl = get_u8(rp);
        if (rp->short_read || (h->point != AS_CB_BEFORE_FORCE && h->point != AS_CB_AFTER_STEP) || nl >= sizeof h->name)
            return "hook";
        if (get_name(rp, nl, h->name)) return "hook name";
        const char *e = get_trigger(rp, &h->trigger, 0);
        if (e) return strcmp(e, "out of memory") ? e : OOM;
        if (version >= 8) {
            unsigned removed = get_u8(rp);
            if (rp->short_read || removed > 1) return "hook removed flag";
            h->removed = (int)removed;
        }
        if (version >= 9) {
            unsigned ol = get_u8(rp);
            if (rp->short_read || ol >= sizeof h->origin || get_name(rp, ol, h->origin)) return "hook origin";
        }
    }
    return NULL;
}

/* base: the shell's index_base, set before the checks of its state, so
 * that their messages count as the caller does (as_load_counting) */
static int load_mem(as_shell **out, const void *data, size_t len, void **extra, size_t *extra_len, char *err,
                    size_t errlen, int base)
{
    const unsigned char *p = data;
    uint64_t plen = 0, sum = 0; /* (set by check_header when it passes) */
    uint32_t version = 0;
    *out = NULL;
    if (extra) *extra = NULL;
    if (extra_len) *extra_len = 0;
    int hrc = check_header(p, len < HEADER ? len : HEADER, len, &version, &plen, &sum, err, errlen);
    if (hrc) return hrc;
    if (as_checkpoint_sum(p, (size_t)plen) != sum)
        return as_fail_to(err, errlen, AS_EINVAL, "checkpoint: checksum mismatch (the file is corrupted)");

    rbuf r = {p + HEADER, (size_t)plen, 0, 0};
    int rc = AS_OK;
    as_shell *s = NULL;
    stash *st = NULL;
    as_globe_def g;
    g.R = get_f64(&r);
    g.ntheta = get_i32(&r);
    g.nphi = get_i32(&r);
    int nv = get_i32(&r), ns = get_i32(&r);
    if (r.short_read) BAD("globe");
    /* sizes first, against what the payload holds, so that as_globe never
     * allocates more than the file accounts for */
    if (g.ntheta < 3 || g.ntheta > 2000 || g.nphi < 4 || g.nphi > 4000 || g.nphi % 2) BAD("globe size");
    long long nr = g.ntheta - 1, enr = nr * g.nphi + 2, ens = nr * g.nphi + (long long)g.nphi * g.ntheta;
    if (nv != enr || ns != ens) BAD("vertex or spring count");
    if ((unsigned long long)(6 * enr + 3 * ens) * 8 > r.n - r.off) BAD("arrays: the payload is too short");
    char gerr[256];
    int grc = as_globe(&s, &g, gerr, sizeof gerr);
    if (!grc) s->index_base = base;
    if (grc == AS_ENOMEM) { /* the memory cap, or no memory: the file is not to blame */
        rc = as_fail_to(err, errlen, AS_ENOMEM, "checkpoint: %s", gerr);
        goto out;
    }
    if (grc) {
        rc = as_fail_to(err, errlen, AS_EINVAL, "checkpoint: bad globe (%s)", gerr);
        goto out;
    }
    int symmetry;
    const char *e = read_scalars(&r, s, version, &symmetry);
    if (!e) e = read_arrays(&r, s);
    if (!e && symmetry && as_set_symmetry(s, symmetry)) { /* the state must be in the subspace it claims */
        rc = as_fail_to(err, errlen, AS_EINVAL, "checkpoint: %s", as_error(s));
        goto out;
    }
    if (!e) e = read_watches(&r, (size_t)ns, &st);
    if (!e && version >= 7) {
        s->dt_asked = get_f64(&r);
        s->dt_adapted = get_f64(&r);
        if (r.short_read || bad_adapted(s)) e = "adaptive steps (dt_asked, dt_adapted)";
    }
    if (!e && version >= 6) e = read_hooks(&r, &st, s->step, version);
    if (!e && version >= 10) e = read_landing(&r, s);
    if (e && e[0] == OOM[0]) {
        rc = as_fail_to(err, errlen, AS_ENOMEM, "checkpoint: out of memory");
        goto out;
    }
    if (e) BAD(e);
    uint64_t xl = get_u64(&r);
    if (r.short_read || xl != r.n - r.off) BAD("extra data length");
    if (st) {
        s->stash = st;
        s->stash_free = as_stash_free;
        st = NULL; /* owned by the shell now */
    }
    if (extra && xl) {
        *extra = malloc((size_t)xl);
        if (!*extra) {
            rc = as_fail_to(err, errlen, AS_ENOMEM, "checkpoint: out of memory for %llu bytes of extra data",
                      (unsigned long long)xl);
            goto out;
        }
        memcpy(*extra, r.p + r.off, (size_t)xl);
        if (extra_len) *extra_len = (size_t)xl;
    }
    *out = s;
    return AS_OK;
out:
    as_stash_free(st);
    as_free(s);
    return rc;
}

/* A message of the in-memory reader without its "checkpoint: " prefix. */
static const char *tail(const char *e)
{
    return strncmp(e, "checkpoint: ", 12) ? e : e + 12;
}

int as_load_mem(as_shell **out, const void *data, size_t len, void **extra, size_t *extra_len, char *err,
                size_t errlen)
{
    AS_NEED(out, NULL, err, errlen, AS_EINVAL);
    *out = NULL;
    if (len > 0) AS_NEED(data, NULL, err, errlen, AS_EINVAL);
    return load_mem(out, data, len, extra, extra_len, err, errlen, 0);
}

int as_load_counting(as_shell **out, const char *path, void **extra, size_t *extra_len, char *err, size_t errlen,
                     int base)
{
    *out = NULL;
    if (extra) *extra = NULL;
    if (extra_len) *extra_len = 0;
    /* what the path is, before the open: opening a FIFO for reading blocks */
    struct stat pre;
    if (stat(path, &pre) == 0 && !S_ISREG(pre.st_mode))
        return as_fail_to(err, errlen, AS_EIO, "checkpoint '%s': not a regular file (%s)", path,
                    S_ISDIR(pre.st_mode) ? "a directory" : S_ISFIFO(pre.st_mode) ? "a FIFO" : "a special file");
    FILE *f = fopen(path, "rb");
    if (!f) return as_fail_to(err, errlen, AS_EIO, "checkpoint '%s': cannot open: %s", path, strerror(errno));
    struct stat sb;
    if (fstat(fileno(f), &sb) || !S_ISREG(sb.st_mode)) {
        fclose(f);
        return as_fail_to(err, errlen, AS_EIO, "checkpoint '%s': not a regular file", path);
    }
    /* the header first: a large file that is not a checkpoint is refused
     * before anything is allocated for it */
    unsigned char hdr[HEADER];
    size_t got = fread(hdr, 1, HEADER, f);
    uint64_t plen, sum;
    char e[256];
    int rc = check_header(hdr, got, (uint64_t)sb.st_size, NULL, &plen, &sum, e, sizeof e);
    if (rc) {
        fclose(f);
        return as_fail_to(err, errlen, rc, "checkpoint '%s': %s", path, tail(e));
    }
    size_t len = (size_t)sb.st_size;
    unsigned char *buf = malloc(len);
    if (!buf) {
        fclose(f);
        return as_fail_to(err, errlen, AS_ENOMEM, "checkpoint '%s': out of memory for %zu bytes", path, len);
    }
    memcpy(buf, hdr, HEADER);
    got = fread(buf + HEADER, 1, len - HEADER, f);
    int rerr = ferror(f);
    fclose(f);
    if (rerr) {
        free(buf);
        return as_fail_to(err, errlen, AS_EIO, "checkpoint '%s': read error", path);
    }
    /* a file that shrank since fstat reads as truncated */
    rc = load_mem(out, buf, HEADER + got, extra, extra_len, e, sizeof e, base);
    free(buf);
    if (rc) return as_fail_to(err, errlen, rc, "checkpoint '%s': %s", path, tail(e));
    return AS_OK;
}

int as_load(as_shell **out, const char *path, void **extra, size_t *extra_len, char *err, size_t errlen)
{
    AS_ERR_BUF(err, errlen);
    AS_NEED(out, NULL, err, errlen, AS_EINVAL);
    *out = NULL;
    AS_NEED(path, NULL, err, errlen, AS_EINVAL);
    return as_load_counting(out, path, extra, extra_len, err, errlen, 0);
}
