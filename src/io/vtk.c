/* VTK output for ParaView, written directly (no library): a snapshot as
 * XML PolyData (.vtp; binary appended raw blocks, or ASCII), the springs
 * in one file and the faces in another, and a series file (.pvd) listing
 * snapshots with their times. Both are written to PATH.tmp and renamed, so a reader
 * (ParaView reloading a series while the run goes on) never sees half a
 * file. */
#include "activeshell.h"
#include "internal.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <sys/stat.h>

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || !errlen) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

/* Opens PATH.tmp for writing; *tmp receives the malloc'ed name and *lock
 * the temporary file's lock (tmplock.c), held until the rename.
 * A target that exists and is not a regular file is never replaced: a
 * character device (/dev/null, /dev/full) is written through (*tmp stays
 * NULL), anything else (a folder, a FIFO, a socket) refused. */
static FILE *open_tmp(const char *path, char **tmp, int *lock, char *err, size_t errlen)
{
    struct stat st;
    *tmp = NULL;
    *lock = -1;
    char link[768];
    if (as_output_is_link(path, link, sizeof link)) {
        set_err(err, errlen, "cannot write '%s': %s", path, link);
        return NULL;
    }
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        if (!S_ISCHR(st.st_mode)) {
            set_err(err, errlen, "cannot write '%s': not a regular file (%s)", path,
                    S_ISDIR(st.st_mode) ? "a directory" : S_ISFIFO(st.st_mode) ? "a FIFO" : "a special file");
            return NULL;
        }
        FILE *f = fopen(path, "wb");
        if (!f) set_err(err, errlen, "cannot write '%s': %s", path, strerror(errno));
        return f;
    }
    size_t n = strlen(path) + 5;
    *tmp = malloc(n);
    if (!*tmp) {
        set_err(err, errlen, "out of memory");
        return NULL;
    }
    snprintf(*tmp, n, "%s.tmp", path);
    char why[256];
    FILE *f = as_tmp_open(*tmp, lock, why, sizeof why);
    if (!f) {
        set_err(err, errlen, "cannot write '%s': %s", path, why);
        free(*tmp);
        *tmp = NULL;
    }
    return f;
}

/* Closes f and renames the temporary file onto path; on any write error
 * the temporary file is removed and path is left as it was. */
/* A temporary file closed and checked, waiting for its rename (a
 * snapshot's two files are published together, or neither is). */
typedef struct pending {
    char *tmp;
    const char *path;
    int lock;
} pending;

static int close_rename(FILE *f, char *tmp, int lock, const char *path, char *err, size_t errlen, pending *defer)
{
    /* every failure shows: a full disk at fflush, fsync or fclose */
    int bad = ferror(f) || fflush(f) != 0;
    int e = errno ? errno : EIO;
    if (!bad && tmp && fsync(fileno(f)) != 0 && errno != EINVAL) bad = 1, e = errno;
    if (fclose(f) != 0 && !bad) bad = 1, e = errno;
    if (bad) {
        set_err(err, errlen, "cannot write '%s': %s", tmp ? tmp : path, strerror(e));
        if (tmp) remove(tmp);
        as_tmp_unlock(lock);
        free(tmp);
        return AS_EIO;
    }
    if (!tmp) return AS_OK; /* a device, written through */
    if (defer) {
        defer->tmp = tmp, defer->path = path, defer->lock = lock;
        return AS_OK;
    }
    int rc = AS_OK;
    if (rename(tmp, path) != 0) {
        set_err(err, errlen, "cannot rename '%s' to '%s': %s", tmp, path, strerror(errno));
        remove(tmp);
        rc = AS_EIO;
    }
    as_tmp_unlock(lock);
    free(tmp);
    return rc;
}

/* Adjacency of the network (CSR), to find the spring on a face's edge. */
typedef struct adjacency {
    int *off, *nb, *sp;
} adjacency;

static int adjacency_build(const as_shell *s, adjacency *a)
{
    a->off = calloc((size_t)s->nv + 1, sizeof *a->off);
    a->nb = malloc(2 * (size_t)s->ns * sizeof *a->nb);
    a->sp = malloc(2 * (size_t)s->ns * sizeof *a->sp);
    int *fill = calloc((size_t)s->nv, sizeof *fill);
    if (!a->off || !a->nb || !a->sp || !fill) {
        free(fill);
        return AS_ENOMEM;
    }
    for (int i = 0; i < s->ns; i++) a->off[s->sa[i] + 1]++, a->off[s->sb[i] + 1]++;
    for (int v = 0; v < s->nv; v++) a->off[v + 1] += a->off[v];
    for (int i = 0; i < s->ns; i++) {
        int u = s->sa[i], w = s->sb[i];
        int j = a->off[u] + fill[u]++;
        a->nb[j] = w, a->sp[j] = i;
        j = a->off[w] + fill[w]++;
        a->nb[j] = u, a->sp[j] = i;
    }
    free(fill);
    return AS_OK;
}

static void adjacency_free(adjacency *a)
{
    free(a->off);
    free(a->nb);
    free(a->sp);
}

static int edge_spring(const adjacency *a, int u, int w)
{
    for (int j = a->off[u]; j < a->off[u + 1]; j++)
        if (a->nb[j] == w) return a->sp[j];
    return -1;
}

/* ---- one XML PolyData file: arrays either inline as ASCII or appended
 * raw (each block a UInt64 byte count, then the little-endian values) */

typedef enum { T_F64, T_I32 } vtype;

typedef struct varray {
    const char *name;
    vtype type;
    int ncomp;
    size_t n; /* values (tuples x components) */
    const void *data;
} varray;

typedef struct vwriter {
    FILE *f;
    int ascii;
    uint64_t offset; /* of the next appended block */
    varray queue[32]; /* appended blocks, in the order declared */
    int nqueue, overflow;
} vwriter;

static void array_xml(vwriter *w, const char *name, vtype type, int ncomp, const void *data, size_t n)
{
    FILE *f = w->f;
    const char *tn = type == T_F64 ? "Float64" : "Int32";
    fprintf(f, "        <DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"%s\"", tn, name, ncomp,
            w->ascii ? "ascii" : "appended");
    if (!w->ascii) {
        if (w->nqueue == (int)(sizeof w->queue / sizeof w->queue[0])) {
            w->overflow = 1;
            return;
        }
        fprintf(f, " offset=\"%llu\"/>\n", (unsigned long long)w->offset);
        w->queue[w->nqueue++] = (varray){name, type, ncomp, n, data};
        w->offset += 8 + n * (type == T_F64 ? 8 : 4);
        return;
    }
    fputs(">\n", f);
    size_t per = ncomp == 1 ? (type == T_F64 ? 8 : 16) : (size_t)ncomp;
    for (size_t i = 0; i < n; i++) {
        fputs(i % per ? " " : "          ", f);
        if (type == T_F64) fprintf(f, "%.10g", ((const double *)data)[i]);
        else fprintf(f, "%d", ((const int *)data)[i]);
        if (i % per == per - 1 || i + 1 == n) fputc('\n', f);
    }
    fputs("        </DataArray>\n", f);
}

static void appended_blocks(vwriter *w)
{
    if (w->ascii) return;
    fputs("  <AppendedData encoding=\"raw\">\n   _", w->f);
    for (int i = 0; i < w->nqueue; i++) {
        const varray *a = &w->queue[i];
        uint64_t bytes = a->n * (a->type == T_F64 ? 8 : 4);
        fwrite(&bytes, sizeof bytes, 1, w->f); /* little-endian machines only (checked) */
        if (a->n) fwrite(a->data, a->type == T_F64 ? 8 : 4, a->n, w->f);
    }
    fputs("\n  </AppendedData>\n", w->f);
}

static void file_head(vwriter *w, const as_shell *s)
{
    fprintf(w->f, "<?xml version=\"1.0\"?>\n"
                  "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
                  "  <PolyData>\n"
                  "    <FieldData>\n");
    /* TimeValue is the name ParaView reads as the dataset's time; field
     * data stays ASCII (three numbers) */
    fprintf(w->f, "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">%.17g</DataArray>\n", s->t);
    fprintf(w->f, "      <DataArray type=\"Float64\" Name=\"pressure\" NumberOfTuples=\"1\" format=\"ascii\">%.17g</DataArray>\n", s->pressure);
    fprintf(w->f, "      <DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">%ld</DataArray>\n", s->step);
    fputs("    </FieldData>\n", w->f);
}

static void file_tail(vwriter *w)
{
    fputs("    </Piece>\n  </PolyData>\n", w->f);
    appended_blocks(w);
    fputs("</VTKFile>\n", w->f);
}

/* Extra point data of the springs file (as_write_vtp_fields): vectors per
 * vertex, such as a stability mode. */
typedef struct vfields {
    int n;
    const char *const *names;
    const double *const *data;
} vfields;

static void points_block(vwriter *w, const as_shell *s, const vfields *fx)
{
    fputs("      <PointData Vectors=\"velocity\">\n", w->f);
    array_xml(w, "velocity", T_F64, 3, s->v, 3 * (size_t)s->nv);
    for (int k = 0; fx && k < fx->n; k++) array_xml(w, fx->names[k], T_F64, 3, fx->data[k], 3 * (size_t)s->nv);
    fputs("      </PointData>\n", w->f);
}

static void points_coords(vwriter *w, const as_shell *s)
{
    fputs("      <Points>\n", w->f);
    array_xml(w, "Points", T_F64, 3, s->x, 3 * (size_t)s->nv);
    fputs("      </Points>\n", w->f);
}

static int little_endian(void)
{
    const uint16_t one = 1;
    return *(const unsigned char *)&one == 1;
}

/* The springs: 394 points, 812 line cells with their own arrays. */
static int write_springs(as_shell *s, const char *path, int ascii, const vfields *fx, pending *defer)
{
    size_t ns = (size_t)s->ns;
    int *ends = malloc(2 * ns * sizeof *ends), *offs = malloc(ns * sizeof *offs);
    int *kind = malloc(ns * sizeof *kind), *state = malloc(ns * sizeof *state);
    int rc = AS_ENOMEM, lock = -1;
    char *tmp = NULL;
    FILE *f = NULL;
    if (!ends || !offs || !kind || !state) {
        set_err(s->err, sizeof s->err, "write_vtk: out of memory");
        goto done;
    }
    for (size_t i = 0; i < ns; i++) {
        ends[2 * i] = s->sa[i], ends[2 * i + 1] = s->sb[i];
        offs[i] = 2 * (int)(i + 1);
        kind[i] = s->kind[i];
        state[i] = s->K[i] != s->K0[i];
    }
    const double *chi = as_quantity(s, AS_Q_CURVATURE);
    const double *strain = as_quantity(s, AS_Q_STRAIN);
    const double *tension = as_quantity(s, AS_Q_TENSION);
    f = open_tmp(path, &tmp, &lock, s->err, sizeof s->err);
    if (!f) {
        rc = AS_EIO;
        goto done;
    }
    vwriter w = {.f = f, .ascii = ascii};
    file_head(&w, s);
    fprintf(f, "    <Piece NumberOfPoints=\"%d\" NumberOfVerts=\"0\" NumberOfLines=\"%d\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
            s->nv, s->ns);
    points_block(&w, s, fx);
    fputs("      <CellData Scalars=\"K\">\n", f);
    array_xml(&w, "K", T_F64, 1, s->K, ns);
    array_xml(&w, "K0", T_F64, 1, s->K0, ns);
    array_xml(&w, "curvature", T_F64, 1, chi, ns);
    array_xml(&w, "strain", T_F64, 1, strain, ns);
    array_xml(&w, "tension", T_F64, 1, tension, ns);
    array_xml(&w, "kind", T_I32, 1, kind, ns);
    array_xml(&w, "state", T_I32, 1, state, ns);
    fputs("      </CellData>\n", f);
    points_coords(&w, s);
    fputs("      <Lines>\n", f);
    array_xml(&w, "connectivity", T_I32, 1, ends, 2 * ns);
    array_xml(&w, "offsets", T_I32, 1, offs, ns);
    fputs("      </Lines>\n", f);
    file_tail(&w);
    rc = close_rename(f, tmp, lock, path, s->err, sizeof s->err, defer);
    tmp = NULL;
done:
    free(tmp);
    free(ends), free(offs), free(kind), free(state);
    return rc;
}

/* Area of the polygon v[0..n-1] (half the norm of the sum of the cross
 * products about its first vertex). */
static double face_area(const double *x, const int *v, int n)
{
    double a[3] = {0, 0, 0};
    const double *p0 = x + 3 * v[0];
    for (int k = 1; k + 1 < n; k++) {
        const double *p1 = x + 3 * v[k], *p2 = x + 3 * v[k + 1];
        double u[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        double w[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        a[0] += u[1] * w[2] - u[2] * w[1];
        a[1] += u[2] * w[0] - u[0] * w[2];
        a[2] += u[0] * w[1] - u[1] * w[0];
    }
    return 0.5 * sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

/* The faces: the same points (no point data: the velocity is in the
 * springs file), 364 quads then 56 triangles, with face arrays only:
 * area, K_mean (mean K of the edge springs), excited_edges. */
static int write_faces(as_shell *s, const char *path, int ascii, pending *defer)
{
    int nf = s->nquad + s->ntri;
    size_t nconn = 4 * (size_t)s->nquad + 3 * (size_t)s->ntri;
    int *conn = malloc(nconn * sizeof *conn), *offs = malloc((size_t)nf * sizeof *offs);
    int *excited = malloc((size_t)nf * sizeof *excited);
    double *area = malloc((size_t)nf * sizeof *area), *kmean = malloc((size_t)nf * sizeof *kmean);
    adjacency a = {0};
    int rc = AS_ENOMEM;
    char *tmp = NULL;
    if (!conn || !offs || !excited || !area || !kmean || adjacency_build(s, &a)) {
        set_err(s->err, sizeof s->err, "write_vtk: out of memory");
        goto done;
    }
    size_t c = 0;
    for (int i = 0; i < nf; i++) {
        int n = i < s->nquad ? 4 : 3;
        const int *v = i < s->nquad ? s->quad + 4 * i : s->tri + 3 * (i - s->nquad);
        double k = 0;
        int ne = 0, ex = 0;
        for (int j = 0; j < n; j++) {
            conn[c++] = v[j];
            int sp = edge_spring(&a, v[j], v[(j + 1) % n]);
            if (sp < 0) continue; /* not a spring edge: left out of the mean */
            k += s->K[sp], ne++;
            ex += s->K[sp] != s->K0[sp];
        }
        offs[i] = (int)c;
        area[i] = face_area(s->x, v, n);
        kmean[i] = ne ? k / ne : 0;
        excited[i] = ex;
    }
    int lock;
    FILE *f = open_tmp(path, &tmp, &lock, s->err, sizeof s->err);
    if (!f) {
        rc = AS_EIO;
        goto done;
    }
    vwriter w = {.f = f, .ascii = ascii};
    file_head(&w, s);
    fprintf(f, "    <Piece NumberOfPoints=\"%d\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"%d\">\n",
            s->nv, nf);
    fputs("      <CellData Scalars=\"K_mean\">\n", f);
    array_xml(&w, "area", T_F64, 1, area, (size_t)nf);
    array_xml(&w, "K_mean", T_F64, 1, kmean, (size_t)nf);
    array_xml(&w, "excited_edges", T_I32, 1, excited, (size_t)nf);
    fputs("      </CellData>\n", f);
    points_coords(&w, s);
    fputs("      <Polys>\n", f);
    array_xml(&w, "connectivity", T_I32, 1, conn, nconn);
    array_xml(&w, "offsets", T_I32, 1, offs, (size_t)nf);
    fputs("      </Polys>\n", f);
    file_tail(&w);
    rc = close_rename(f, tmp, lock, path, s->err, sizeof s->err, defer);
    tmp = NULL;
done:
    free(tmp);
    adjacency_free(&a);
    free(conn), free(offs), free(excited), free(area), free(kmean);
    return rc;
}

static int write_vtk(as_shell *s, const char *springs_path, const char *faces_path, int ascii, const vfields *fx)
{
    int springs = springs_path && *springs_path, faces = faces_path && *faces_path;
    if (!springs && !faces) {
        set_err(s->err, sizeof s->err, "write_vtk: empty path");
        return AS_EINVAL;
    }
    if (!ascii && !little_endian()) ascii = 1; /* raw blocks are written as the machine holds them */
    pending p[2] = {{NULL, NULL, -1}, {NULL, NULL, -1}};
    int rc = springs ? write_springs(s, springs_path, ascii, fx, &p[0]) : AS_OK;
    if (!rc && faces) rc = write_faces(s, faces_path, ascii, &p[1]);
    for (int k = 0; k < 2; k++) { /* both written: publish both; else neither */
        if (!p[k].tmp) continue;
        if (!rc && rename(p[k].tmp, p[k].path) != 0) {
            set_err(s->err, sizeof s->err, "cannot rename '%s' to '%s': %s", p[k].tmp, p[k].path, strerror(errno));
            rc = AS_EIO;
        }
        if (rc) remove(p[k].tmp);
        as_tmp_unlock(p[k].lock);
        free(p[k].tmp);
    }
    return rc;
}

int as_write_vtk(as_shell *s, const char *springs_path, const char *faces_path, int ascii)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    return write_vtk(s, springs_path, faces_path, ascii, NULL);
}

/* A caller's data sets: their count, arrays and names, each name an XML
 * attribute written as it is (no markup, no control character). */
static int check_fields(as_shell *s, int nfields, const char *const *names, const double *const *data)
{
    if (nfields < 0 || nfields > 4096 || (nfields > 0 && (!names || !data))) {
        snprintf(s->err, sizeof s->err, "write_vtk: %d data sets%s", nfields,
                 nfields < 0 || nfields > 4096 ? " (0..4096 may be given)" : " without their names or arrays (NULL)");
        return AS_EINVAL;
    }
    for (int i = 0; i < nfields; i++) {
        const char *n = names[i];
        if (!n || !*n || !data[i]) {
            snprintf(s->err, sizeof s->err, "write_vtk: data set %d has no %s", i + s->index_base,
                     !data[i] && n && *n ? "array" : "name");
            return AS_EINVAL;
        }
        for (const char *c = n; *c; c++)
            if (strchr("<>&\"'", *c) || (unsigned char)*c < 32 || *c == 127) {
                snprintf(s->err, sizeof s->err, "write_vtk: data set %d's name holds '%c' (no markup or control characters)",
                         i + s->index_base, (unsigned char)*c < 32 || *c == 127 ? '?' : *c);
                return AS_EINVAL;
            }
    }
    return AS_OK;
}

int as_write_vtk_fields(as_shell *s, const char *springs_path, const char *faces_path, int ascii, int nfields,
                        const char *const *names, const double *const *data)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    if (nfields > 0) AS_NEED(names, s, NULL, 0, AS_EINVAL);
    if (nfields > 0) AS_NEED(data, s, NULL, 0, AS_EINVAL);
    if (check_fields(s, nfields, names, data)) return AS_EINVAL;
    vfields fx = {nfields, names, data};
    return write_vtk(s, springs_path, faces_path, ascii, &fx);
}

int as_write_vtp(as_shell *s, const char *path)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(path, s, NULL, 0, AS_EINVAL);
    return as_write_vtk(s, path, NULL, 0);
}

int as_write_vtp_fields(as_shell *s, const char *path, int nfields, const char *const *names, const double *const *data)
{
    AS_NEED(s, NULL, NULL, 0, AS_EINVAL);
    AS_NEED(path, s, NULL, 0, AS_EINVAL);
    if (nfields > 0) AS_NEED(names, s, NULL, 0, AS_EINVAL);
    if (nfields > 0) AS_NEED(data, s, NULL, 0, AS_EINVAL);
    return as_write_vtk_fields(s, path, NULL, 0, nfields, names, data);
}

/* A file name as an XML attribute value. */
static void put_attr(FILE *f, const char *v)
{
    for (; *v; v++) {
        switch (*v) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        case '\'': fputs("&apos;", f); break;
        default: fputc(*v, f);
        }
    }
}

int as_write_pvd_parts(const char *path, int n, const double *times, const char *const *files, const int *parts,
                       char *err, size_t errlen)
{
    AS_NEED(path, NULL, err, errlen, AS_EINVAL);
    if (n > 0) AS_NEED(times, NULL, err, errlen, AS_EINVAL);
    if (n > 0) AS_NEED(files, NULL, err, errlen, AS_EINVAL);
    if (!*path || n < 0) {
        set_err(err, errlen, "write_pvd: bad arguments");
        return AS_EINVAL;
    }
    for (int i = 0; i < n; i++) {
        if (!files[i] || !*files[i]) {
            set_err(err, errlen, "write_pvd: entry %d has no file name", i); /* 0-based, as the C API counts */
            return AS_EINVAL;
        }
        if (!isfinite(times[i])) {
            set_err(err, errlen, "write_pvd: entry %d has a non-finite time", i);
            return AS_EINVAL;
        }
    }
    char *tmp;
    int lock;
    FILE *f = open_tmp(path, &tmp, &lock, err, errlen);
    if (!f) return AS_EIO;
    fputs("<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
          "  <Collection>\n",
          f);
    for (int i = 0; i < n; i++) {
        fprintf(f, "    <DataSet timestep=\"%.17g\" group=\"\" part=\"%d\" file=\"", times[i], parts ? parts[i] : 0);
        put_attr(f, files[i]);
        fputs("\"/>\n", f);
    }
    fputs("  </Collection>\n</VTKFile>\n", f);
    return close_rename(f, tmp, lock, path, err, errlen, NULL);
}

int as_write_pvd(const char *path, int n, const double *times, const char *const *files, char *err, size_t errlen)
{
    /* its own name in the refusals ("as_write_pvd: path is NULL") */
    AS_NEED(path, NULL, err, errlen, AS_EINVAL);
    if (n > 0) AS_NEED(times, NULL, err, errlen, AS_EINVAL);
    if (n > 0) AS_NEED(files, NULL, err, errlen, AS_EINVAL);
    return as_write_pvd_parts(path, n, times, files, NULL, err, errlen);
}
