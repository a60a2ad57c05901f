/* VTK output for ParaView, written directly (no library): a snapshot as
 * XML PolyData (.vtp, ASCII) and a series file (.pvd) listing snapshots
 * with their times. Both are written to PATH.tmp and renamed, so a reader
 * (ParaView reloading a series while the run goes on) never sees half a
 * file. */
#include "activeshell.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || !errlen) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

/* Opens PATH.tmp for writing; *tmp receives the malloc'ed name. */
static FILE *open_tmp(const char *path, char **tmp, char *err, size_t errlen)
{
    size_t n = strlen(path) + 5;
    *tmp = malloc(n);
    if (!*tmp) {
        set_err(err, errlen, "out of memory");
        return NULL;
    }
    snprintf(*tmp, n, "%s.tmp", path);
    FILE *f = fopen(*tmp, "w");
    if (!f) {
        set_err(err, errlen, "cannot write '%s': %s", *tmp, strerror(errno));
        free(*tmp);
        *tmp = NULL;
    }
    return f;
}

/* Closes f and renames the temporary file onto path; on any write error
 * the temporary file is removed and path is left as it was. */
static int close_rename(FILE *f, char *tmp, const char *path, char *err, size_t errlen)
{
    int bad = ferror(f);
    int e = errno;
    if (fclose(f) != 0 && !bad) bad = 1, e = errno;
    if (bad) {
        set_err(err, errlen, "cannot write '%s': %s", tmp, strerror(e));
        remove(tmp);
        free(tmp);
        return AS_EIO;
    }
    if (rename(tmp, path) != 0) {
        set_err(err, errlen, "cannot rename '%s' to '%s': %s", tmp, path, strerror(errno));
        remove(tmp);
        free(tmp);
        return AS_EIO;
    }
    free(tmp);
    return AS_OK;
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

/* Per-cell values: springs first (lines), then quads, then triangles
 * (polys), as VTK orders the cells of a PolyData piece. A face carries the
 * mean of its edges' K, curvature and strain, kind -1 and, as "excited",
 * the number of its excited edges. */
typedef struct cells {
    int n;
    double *K, *chi, *strain;
    int *kind, *excited;
} cells;

static int face_values(const as_shell *s, const adjacency *a, const int *face, int nvert, const double *chi,
                       const double *strain, cells *c, int cell)
{
    double k = 0, x = 0, e = 0;
    int n = 0, ex = 0;
    for (int j = 0; j < nvert; j++) {
        int sp = edge_spring(a, face[j], face[(j + 1) % nvert]);
        if (sp < 0) continue; /* not a spring edge: leave it out of the mean */
        k += s->K[sp], x += chi[sp], e += strain[sp], n++;
        ex += s->K[sp] != s->K0[sp];
    }
    c->K[cell] = n ? k / n : 0;
    c->chi[cell] = n ? x / n : 0;
    c->strain[cell] = n ? e / n : 0;
    c->kind[cell] = -1;
    c->excited[cell] = ex;
    return n;
}

static void cells_free(cells *c)
{
    free(c->K);
    free(c->chi);
    free(c->strain);
    free(c->kind);
    free(c->excited);
}

static int cells_build(as_shell *s, cells *c)
{
    c->n = s->ns + s->nquad + s->ntri;
    size_t n = (size_t)c->n;
    c->K = malloc(n * sizeof *c->K);
    c->chi = malloc(n * sizeof *c->chi);
    c->strain = malloc(n * sizeof *c->strain);
    c->kind = malloc(n * sizeof *c->kind);
    c->excited = malloc(n * sizeof *c->excited);
    adjacency a = {0};
    if (!c->K || !c->chi || !c->strain || !c->kind || !c->excited || adjacency_build(s, &a)) {
        adjacency_free(&a);
        return AS_ENOMEM;
    }
    const double *chi = as_quantity(s, AS_Q_CURVATURE);
    const double *strain = as_quantity(s, AS_Q_STRAIN);
    for (int i = 0; i < s->ns; i++) {
        c->K[i] = s->K[i];
        c->chi[i] = chi[i];
        c->strain[i] = strain[i];
        c->kind[i] = s->kind[i];
        c->excited[i] = s->K[i] != s->K0[i];
    }
    int cell = s->ns;
    for (int q = 0; q < s->nquad; q++) face_values(s, &a, s->quad + 4 * q, 4, chi, strain, c, cell++);
    for (int t = 0; t < s->ntri; t++) face_values(s, &a, s->tri + 3 * t, 3, chi, strain, c, cell++);
    adjacency_free(&a);
    return AS_OK;
}

static void array_f64(FILE *f, const char *name, int ncomp, const double *v, size_t n)
{
    fprintf(f, "        <DataArray type=\"Float64\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"ascii\">\n", name, ncomp);
    /* one vector, or eight scalars, a line */
    size_t per = ncomp == 1 ? 8 : (size_t)ncomp;
    for (size_t i = 0; i < n; i++) {
        fprintf(f, "%s%.10g%s", i % per ? " " : "          ", v[i], i % per == per - 1 || i + 1 == n ? "\n" : "");
    }
    fputs("        </DataArray>\n", f);
}

static void array_i32(FILE *f, const char *name, const int *v, size_t n)
{
    fprintf(f, "        <DataArray type=\"Int32\" Name=\"%s\" format=\"ascii\">\n", name);
    for (size_t i = 0; i < n; i++) fprintf(f, "%s%d%s", i % 16 ? " " : "         ", v[i], i % 16 == 15 || i + 1 == n ? "\n" : "");
    fputs("        </DataArray>\n", f);
}

/* connectivity and offsets of n cells of `per` points each */
static void cell_block(FILE *f, const int *conn, int n, int per, int offset0)
{
    fputs("        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n", f);
    for (int i = 0; i < n; i++) {
        fputs("         ", f);
        for (int k = 0; k < per; k++) fprintf(f, " %d", conn[per * i + k]);
        fputc('\n', f);
    }
    fputs("        </DataArray>\n", f);
    fputs("        <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n", f);
    for (int i = 0; i < n; i++) fprintf(f, "%s%d%s", i % 16 ? " " : "         ", offset0 + per * (i + 1), i % 16 == 15 || i + 1 == n ? "\n" : "");
    fputs("        </DataArray>\n", f);
}

int as_write_vtp(as_shell *s, const char *path)
{
    return as_write_vtp_fields(s, path, 0, NULL, NULL);
}

int as_write_vtp_fields(as_shell *s, const char *path, int nfields, const char *const *names, const double *const *data)
{
    if (!s || !path || !*path) {
        if (s) set_err(s->err, sizeof s->err, "write_vtp: empty path");
        return AS_EINVAL;
    }
    cells c = {0};
    if (cells_build(s, &c)) {
        cells_free(&c);
        set_err(s->err, sizeof s->err, "write_vtp: out of memory");
        return AS_ENOMEM;
    }
    char *tmp;
    FILE *f = open_tmp(path, &tmp, s->err, sizeof s->err);
    if (!f) {
        cells_free(&c);
        return AS_EIO;
    }
    fputs("<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
          "  <PolyData>\n"
          "    <FieldData>\n",
          f);
    /* TimeValue is the name ParaView reads as the dataset's time */
    fprintf(f, "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">%.17g</DataArray>\n", s->t);
    fprintf(f, "      <DataArray type=\"Float64\" Name=\"pressure\" NumberOfTuples=\"1\" format=\"ascii\">%.17g</DataArray>\n", s->pressure);
    fprintf(f, "      <DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">%ld</DataArray>\n", s->step);
    fputs("    </FieldData>\n", f);
    fprintf(f, "    <Piece NumberOfPoints=\"%d\" NumberOfVerts=\"0\" NumberOfLines=\"%d\" NumberOfStrips=\"0\" NumberOfPolys=\"%d\">\n",
            s->nv, s->ns, s->nquad + s->ntri);
    fputs("      <PointData Vectors=\"velocity\">\n", f);
    array_f64(f, "velocity", 3, s->v, 3 * (size_t)s->nv);
    for (int i = 0; i < nfields; i++) array_f64(f, names[i], 3, data[i], 3 * (size_t)s->nv);
    fputs("      </PointData>\n      <CellData Scalars=\"K\">\n", f);
    array_f64(f, "K", 1, c.K, (size_t)c.n);
    array_f64(f, "curvature", 1, c.chi, (size_t)c.n);
    array_f64(f, "strain", 1, c.strain, (size_t)c.n);
    array_i32(f, "kind", c.kind, (size_t)c.n);
    array_i32(f, "excited", c.excited, (size_t)c.n);
    fputs("      </CellData>\n      <Points>\n", f);
    array_f64(f, "Points", 3, s->x, 3 * (size_t)s->nv);
    fputs("      </Points>\n      <Lines>\n", f);
    /* springs: ends interleaved as the connectivity of two-point lines */
    int *ends = malloc(2 * (size_t)s->ns * sizeof *ends);
    if (!ends) {
        fclose(f);
        remove(tmp);
        free(tmp);
        cells_free(&c);
        set_err(s->err, sizeof s->err, "write_vtp: out of memory");
        return AS_ENOMEM;
    }
    for (int i = 0; i < s->ns; i++) ends[2 * i] = s->sa[i], ends[2 * i + 1] = s->sb[i];
    cell_block(f, ends, s->ns, 2, 0);
    free(ends);
    fputs("      </Lines>\n      <Polys>\n", f);
    /* quads then triangles: one connectivity array, offsets running on */
    fputs("        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n", f);
    for (int q = 0; q < s->nquad; q++) {
        const int *v = s->quad + 4 * q;
        fprintf(f, "          %d %d %d %d\n", v[0], v[1], v[2], v[3]);
    }
    for (int t = 0; t < s->ntri; t++) {
        const int *v = s->tri + 3 * t;
        fprintf(f, "          %d %d %d\n", v[0], v[1], v[2]);
    }
    fputs("        </DataArray>\n        <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n", f);
    for (int i = 0, off = 0; i < s->nquad + s->ntri; i++) {
        off += i < s->nquad ? 4 : 3;
        fprintf(f, "%s%d%s", i % 16 ? " " : "         ", off, i % 16 == 15 || i + 1 == s->nquad + s->ntri ? "\n" : "");
    }
    fputs("        </DataArray>\n      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n", f);
    cells_free(&c);
    return close_rename(f, tmp, path, s->err, sizeof s->err);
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

int as_write_pvd(const char *path, int n, const double *times, const char *const *files, char *err, size_t errlen)
{
    if (!path || !*path || n < 0 || (n > 0 && (!times || !files))) {
        set_err(err, errlen, "write_pvd: bad arguments");
        return AS_EINVAL;
    }
    for (int i = 0; i < n; i++) {
        if (!files[i] || !*files[i]) {
            set_err(err, errlen, "write_pvd: entry %d has no file name", i + 1);
            return AS_EINVAL;
        }
        if (!isfinite(times[i])) {
            set_err(err, errlen, "write_pvd: entry %d has a non-finite time", i + 1);
            return AS_EINVAL;
        }
    }
    char *tmp;
    FILE *f = open_tmp(path, &tmp, err, errlen);
    if (!f) return AS_EIO;
    fputs("<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
          "  <Collection>\n",
          f);
    for (int i = 0; i < n; i++) {
        fprintf(f, "    <DataSet timestep=\"%.17g\" group=\"\" part=\"0\" file=\"", times[i]);
        put_attr(f, files[i]);
        fputs("\"/>\n", f);
    }
    fputs("  </Collection>\n</VTKFile>\n", f);
    return close_rename(f, tmp, path, err, errlen);
}
