/* The state as NPZ, the archive numpy's np.load reads (no library): a zip
 * with stored (uncompressed) members, each a .npy file (format 1.0: magic,
 * a Python-dict header padded to 64 bytes, then the raw little-endian
 * array). Written to PATH.tmp, every write checked, renamed when complete. */
#include "activeshell.h"
#include "internal.h"

#include <errno.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <sys/stat.h>

#define MAX_MEMBERS 16

typedef struct member {
    char name[32];
    uint32_t crc, size, offset;
} member;

typedef struct npz {
    FILE *f;
    uint32_t pos;
    int n, bad;
    member m[MAX_MEMBERS];
} npz;

static uint32_t crc_table[256];

static void crc_init(void)
{
    for (uint32_t i = 0; i < 256; i++) {
        uint32_t c = i;
        for (int k = 0; k < 8; k++) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        crc_table[i] = c;
    }
}

static uint32_t crc_update(uint32_t crc, const void *data, size_t n)
{
    const unsigned char *p = data;
    crc = ~crc;
    while (n--) crc = crc_table[(crc ^ *p++) & 0xff] ^ (crc >> 8);
    return ~crc;
}

static void put(npz *z, const void *p, size_t n)
{
    if (n && fwrite(p, 1, n, z->f) != n) z->bad = 1;
    z->pos += (uint32_t)n;
}

static void put16(npz *z, unsigned v)
{
    unsigned char b[2] = {(unsigned char)v, (unsigned char)(v >> 8)};
    put(z, b, 2);
}

static void put32(npz *z, uint32_t v)
{
    unsigned char b[4] = {(unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16), (unsigned char)(v >> 24)};
    put(z, b, 4);
}

static int little_endian(void)
{
    const uint16_t one = 1;
    return *(const unsigned char *)&one == 1;
}

/* One member name.npy: an array of rows x cols (cols 0: a vector of rows;
 * rows -1: a scalar) of descr "<f8", "<i4" or "<i8" (esize bytes each). */
static void add_array(npz *z, const char *name, const char *descr, size_t esize, const void *data, long rows, int cols)
{
    if (z->n == MAX_MEMBERS) {
        z->bad = 1;
        return;
    }
    char shape[64], header[256];
    if (rows < 0) snprintf(shape, sizeof shape, "()");
    else if (!cols) snprintf(shape, sizeof shape, "(%ld,)", rows);
    else snprintf(shape, sizeof shape, "(%ld, %d)", rows, cols);
    int hl = snprintf(header, sizeof header, "{'descr': '%s', 'fortran_order': False, 'shape': %s, }", descr, shape);
    int total = 10 + hl + 1; /* magic, version, length; the header ends in \n */
    int pad = (64 - total % 64) % 64;
    memset(header + hl, ' ', (size_t)pad);
    header[hl + pad] = '\n';
    uint16_t hlen = (uint16_t)(hl + pad + 1);
    unsigned char pre[10] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, (unsigned char)hlen, (unsigned char)(hlen >> 8)};
    size_t count = rows < 0 ? 1 : (size_t)rows * (size_t)(cols ? cols : 1);
    size_t nbytes = count * esize;

    member *m = &z->m[z->n++];
    snprintf(m->name, sizeof m->name, "%s.npy", name);
    m->size = (uint32_t)(sizeof pre + hlen + nbytes);
    m->crc = crc_update(crc_update(crc_update(0, pre, sizeof pre), header, hlen), data, nbytes);
    m->offset = z->pos;
    /* local file header: stored, no data descriptor, DOS date 1980-01-01 */
    size_t nl = strlen(m->name);
    put32(z, 0x04034b50);
    put16(z, 20), put16(z, 0), put16(z, 0), put16(z, 0), put16(z, 0x21);
    put32(z, m->crc), put32(z, m->size), put32(z, m->size);
    put16(z, (unsigned)nl), put16(z, 0);
    put(z, m->name, nl);
    put(z, pre, sizeof pre);
    put(z, header, hlen);
    put(z, data, nbytes);
}

static void finish(npz *z)
{
    uint32_t cd = z->pos;
    for (int i = 0; i < z->n; i++) {
        member *m = &z->m[i];
        size_t nl = strlen(m->name);
        put32(z, 0x02014b50);
        put16(z, 20), put16(z, 20), put16(z, 0), put16(z, 0), put16(z, 0), put16(z, 0x21);
        put32(z, m->crc), put32(z, m->size), put32(z, m->size);
        put16(z, (unsigned)nl), put16(z, 0), put16(z, 0), put16(z, 0), put16(z, 0);
        put32(z, 0), put32(z, m->offset);
        put(z, m->name, nl);
    }
    uint32_t cd_size = z->pos - cd;
    put32(z, 0x06054b50);
    put16(z, 0), put16(z, 0), put16(z, (unsigned)z->n), put16(z, (unsigned)z->n);
    put32(z, cd_size), put32(z, cd), put16(z, 0);
}

int as_export_npz(as_shell *s, const char *path)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(path, s, NULL, 0, AS_EINVAL);
    if (!*path) return as_fail(s, AS_EINVAL, "export: empty path");
    if (!little_endian()) return as_fail(s, AS_EINVAL, "export: a big-endian machine is not supported");
    /* a zip without zip64: every offset must fit 32 bits */
    if ((double)s->nv * 48 + (double)s->ns * 40 > 3.5e9) return as_fail(s, AS_EINVAL, "export: network too large for NPZ");
    if (!crc_table[1]) crc_init();
    int *ends = malloc(2 * (size_t)s->ns * sizeof *ends);
    int *kind = malloc((size_t)s->ns * sizeof *kind);
    size_t n = strlen(path) + 5;
    char *tmp = malloc(n);
    if (!ends || !kind || !tmp) {
        free(ends), free(kind), free(tmp);
        return as_fail(s, AS_ENOMEM, "export: out of memory");
    }
    for (int i = 0; i < s->ns; i++) ends[2 * i] = s->sa[i], ends[2 * i + 1] = s->sb[i], kind[i] = s->kind[i];
    snprintf(tmp, n, "%s.tmp", path);
    /* a target that is not a regular file is never replaced: a character
     * device is written through, anything else refused */
    struct stat st;
    int direct = 0;
    char link[768];
    if (as_output_is_link(path, link, sizeof link)) {
        free(ends), free(kind), free(tmp);
        return as_fail(s, AS_EIO, "export: cannot write '%s': %s", path, link);
    }
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        if (!S_ISCHR(st.st_mode)) {
            free(ends), free(kind), free(tmp);
            return as_fail(s, AS_EIO, "export: cannot write '%s': not a regular file (%s)", path,
                        S_ISDIR(st.st_mode) ? "a directory" : S_ISFIFO(st.st_mode) ? "a FIFO" : "a special file");
        }
        direct = 1;
    }
    /* the temporary file under its lock (tmplock.c), held until the rename */
    char why[256];
    int lock = -1;
    npz z = {0};
    z.f = direct ? fopen(path, "wb") : as_tmp_open(tmp, &lock, why, sizeof why);
    if (!z.f) {
        if (direct) snprintf(why, sizeof why, "%s", strerror(errno));
        free(ends), free(kind), free(tmp);
        return as_fail(s, AS_EIO, "export: cannot write '%s': %s", path, why);
    }
    int64_t step = s->step;
    add_array(&z, "x", "<f8", 8, s->x, s->nv, 3);
    add_array(&z, "v", "<f8", 8, s->v, s->nv, 3);
    add_array(&z, "springs", "<i4", 4, ends, s->ns, 2);
    add_array(&z, "K", "<f8", 8, s->K, s->ns, 0);
    add_array(&z, "K0", "<f8", 8, s->K0, s->ns, 0);
    add_array(&z, "l0", "<f8", 8, s->l0, s->ns, 0);
    add_array(&z, "kind", "<i4", 4, kind, s->ns, 0);
    add_array(&z, "t", "<f8", 8, &s->t, -1, 0);
    add_array(&z, "pressure", "<f8", 8, &s->pressure, -1, 0);
    add_array(&z, "step", "<i8", 8, &step, -1, 0);
    finish(&z);
    free(ends), free(kind);
    int e = errno;
    if (fflush(z.f) != 0) z.bad = 1, e = errno;
    if (ferror(z.f)) z.bad = 1;
    if (!z.bad && !direct && fsync(fileno(z.f)) != 0 && errno != EINVAL) z.bad = 1, e = errno;
    if (fclose(z.f) != 0 && !z.bad) z.bad = 1, e = errno;
    if (z.bad) {
        if (!direct) remove(tmp);
        as_tmp_unlock(lock);
        free(tmp);
        return as_fail(s, AS_EIO, "export: cannot write '%s': %s", path, strerror(e ? e : EIO));
    }
    if (direct) {
        free(tmp);
        return AS_OK;
    }
    if (rename(tmp, path) != 0) {
        e = errno;
        remove(tmp);
        as_tmp_unlock(lock);
        free(tmp);
        return as_fail(s, AS_EIO, "export: cannot rename '%s.tmp' to '%s': %s", path, path, strerror(e));
    }
    as_tmp_unlock(lock);
    free(tmp);
    return AS_OK;
}
