/*
 * core/io/vtu.c - VTK XML UnstructuredGrid / PVD writers and the atomic output
 * file they (and csvout.c) write through.  See vtu.h.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "io/vtu.h"

#include "fem/loop/loop.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>


/* ---- formatted text ----------------------------------------------------------- */

static LCEM_PRINTF(2, 3) void out_printf(lcem_outfile *o, const char *fmt, ...)
{
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n < 0) {
        if (!o->errnum) o->errnum = EINVAL;
        return;
    }
    if ((size_t)n < sizeof buf) {
        lcem_outfile_write(o, buf, (size_t)n);
        return;
    }
    char *big = malloc((size_t)n + 1);
    if (!big) {
        if (!o->errnum) o->errnum = ENOMEM;
        return;
    }
    va_start(ap, fmt);
    vsnprintf(big, (size_t)n + 1, fmt, ap);
    va_end(ap);
    lcem_outfile_write(o, big, (size_t)n);
    free(big);
}

/* XML attribute value: & < > " ' escaped. */
static const char *xml_escape(const char *s, char *buf, size_t size)
{
    size_t k = 0;
    for (; *s && k + 7 < size; s++) {
        const char *rep = NULL;
        switch (*s) {
        case '&': rep = "&amp;"; break;
        case '<': rep = "&lt;"; break;
        case '>': rep = "&gt;"; break;
        case '"': rep = "&quot;"; break;
        case '\'': rep = "&apos;"; break;
        default: break;
        }
        if (rep) {
            size_t l = strlen(rep);
            memcpy(buf + k, rep, l);
            k += l;
        } else {
            buf[k++] = *s;
        }
    }
    buf[k] = '\0';
    return buf;
}

/* Text for an XML comment: no "--" inside, no control characters. */
static const char *comment_safe(const char *s, char *buf, size_t size)
{
    size_t k = 0;
    for (; *s && k + 2 < size; s++) {
        char c = (unsigned char)*s < 0x20 ? ' ' : *s;
        if (c == '-' && k > 0 && buf[k - 1] == '-') buf[k++] = ' ';
        buf[k++] = c;
    }
    if (k > 0 && buf[k - 1] == '-') buf[k++] = ' ';
    buf[k] = '\0';
    return buf;
}

static int host_little_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 1;
}

/* ---- appended binary arrays ------------------------------------------------------ */

enum { SEC_POINTDATA, SEC_POINTS, SEC_CELLS };

typedef struct array_desc {
    const char *name;
    const char *type; /* VTK type name */
    size_t elsize;
    int ncomp;
    int64_t ntuples;
    int section;
    const char *unit; /* for the header comment; NULL = none */
} array_desc;

/* One array deflated block by block (compressed mode), kept in memory
 * until the XML, which needs every array's size, has been written. */
typedef struct zarray {
    unsigned char *data; /* the compressed blocks back to back */
    size_t len, cap;
    uint64_t *size;      /* compressed bytes of each block */
    size_t nb, ncap;
} zarray;

#define MAX_ARRAYS (LCEM_SAMPLE_MAX_FIELDS + 8)
#define BUF_BYTES 65536
/* zlib's fastest level: on Float64 fields it gives nearly the ratio of the
 * default level (docs/outputs.md measures both) in a fraction of the time */
#define ZLEVEL Z_BEST_SPEED

typedef struct vtu_writer {
    lcem_outfile o;
    const lcem_vtu_opts *opts;
    array_desc a[MAX_ARRAYS];
    uint64_t off[MAX_ARRAYS];
    zarray z[MAX_ARRAYS]; /* compressed mode only */
    int n;          /* arrays declared */
    int next;       /* next array to emit */
    uint64_t pos;   /* raw bytes of appended data emitted */
    uint64_t end;   /* where the current array ends */
    int misuse;     /* emission out of step with the declaration */
    int nomem;      /* compressed mode: out of memory */
    size_t nb;
    unsigned char buf[BUF_BYTES]; /* raw mode: output buffer; compressed: the block being filled */
} vtu_writer;

static uint64_t array_bytes(const array_desc *a)
{
    return (uint64_t)a->ntuples * (uint64_t)a->ncomp * a->elsize;
}

static void declare(vtu_writer *w, int section, const char *name, const char *type, size_t elsize, int ncomp,
                    int64_t ntuples, const char *unit)
{
    if (w->n >= MAX_ARRAYS) {
        w->misuse = 1;
        return;
    }
    /* declarations must come section by section: the offsets follow the list */
    if (w->n && w->a[w->n - 1].section > section) w->misuse = 1;
    w->a[w->n++] = (array_desc){name, type, elsize, ncomp, ntuples, section, unit};
}

static void flush_buf(vtu_writer *w)
{
    lcem_outfile_write(&w->o, w->buf, w->nb);
    w->nb = 0;
}

static int grow(void *pp, size_t *cap, size_t need, size_t elsize)
{
    if (need <= *cap) return 0;
    size_t c = *cap ? *cap : 16;
    while (c < need) c *= 2;
    void *p;
    memcpy(&p, pp, sizeof p);
    void *q = realloc(p, c * elsize);
    if (!q) return -1;
    memcpy(pp, &q, sizeof q);
    *cap = c;
    return 0;
}

/* Deflate the block in buf into the current array (compressed mode). */
static void deflate_block(vtu_writer *w)
{
    if (!w->nb || w->misuse || w->nomem) {
        w->nb = 0;
        return;
    }
    zarray *z = &w->z[w->next];
    uLongf dlen = compressBound((uLong)w->nb);
    if (grow(&z->data, &z->cap, z->len + dlen, 1) || grow(&z->size, &z->ncap, z->nb + 1, sizeof(uint64_t)) ||
        compress2(z->data + z->len, &dlen, w->buf, (uLong)w->nb, ZLEVEL) != Z_OK) {
        w->nomem = 1;
    } else {
        z->len += dlen;
        z->size[z->nb++] = dlen;
    }
    w->nb = 0;
}

static void put_bytes(vtu_writer *w, const void *p, size_t n)
{
    const unsigned char *c = p;
    w->pos += n;
    if (!w->opts->compress) {
        if (w->nb + n > BUF_BYTES) flush_buf(w);
        memcpy(w->buf + w->nb, c, n);
        w->nb += n;
        return;
    }
    while (n) { /* blocks of exactly LCEM_VTU_BLOCK raw bytes */
        size_t k = LCEM_VTU_BLOCK - w->nb < n ? LCEM_VTU_BLOCK - w->nb : n;
        memcpy(w->buf + w->nb, c, k);
        w->nb += k;
        c += k;
        n -= k;
        if (w->nb == LCEM_VTU_BLOCK) deflate_block(w);
    }
}

static void put_f64(vtu_writer *w, double v) { put_bytes(w, &v, sizeof v); }
static void put_i64(vtu_writer *w, int64_t v) { put_bytes(w, &v, sizeof v); }
static void put_i32(vtu_writer *w, int32_t v) { put_bytes(w, &v, sizeof v); }
static void put_u8(vtu_writer *w, uint8_t v) { put_bytes(w, &v, sizeof v); }

/* Start the next declared array: raw mode writes its byte count (its
 * offset must be where the XML said); compressed mode starts its blocks. */
static void begin_array(vtu_writer *w)
{
    if (w->next >= w->n || (!w->opts->compress && w->pos != w->off[w->next])) {
        w->misuse = 1;
        return;
    }
    uint64_t nbytes = array_bytes(&w->a[w->next]);
    if (!w->opts->compress) {
        put_bytes(w, &nbytes, sizeof nbytes);
        w->end = w->pos + nbytes;
    } else {
        w->end = w->pos + nbytes;
    }
}

static void end_array(vtu_writer *w)
{
    if (w->opts->compress && !w->misuse) deflate_block(w); /* the partial last block */
    if (w->pos != w->end) w->misuse = 1;
    w->next++;
}

/* An array of doubles with src_nc components per tuple, padded with zeros
 * to the declared ncomp. */
static void emit_f64(vtu_writer *w, const double *src, int src_nc)
{
    begin_array(w);
    if (w->misuse) return;
    const array_desc *a = &w->a[w->next];
    for (int64_t t = 0; t < a->ntuples; t++)
        for (int c = 0; c < a->ncomp; c++) put_f64(w, c < src_nc ? src[t * src_nc + c] : 0.0);
    end_array(w);
}

/* Bytes array k takes in the appended block. */
static uint64_t stored_bytes(const vtu_writer *w, int k)
{
    if (!w->opts->compress) return sizeof(uint64_t) + array_bytes(&w->a[k]);
    return sizeof(uint64_t) * (3 + w->z[k].nb) + w->z[k].len;
}

/* FieldData, inline ASCII: numbers with 17 digits, a string as its
 * character codes ending in 0 (VTK's ASCII form of a String array). */
static void write_fielddata(vtu_writer *w)
{
    const lcem_vtu_meta *m = w->opts->meta;
    if (!m || m->n == 0) return;
    lcem_outfile *o = &w->o;
    char esc[6 * 160];
    out_printf(o, "    <FieldData>\n");
    for (int k = 0; k < m->n; k++) {
        const lcem_vtu_value *v = &m->v[k];
        const char *type = v->kind == 's' ? "String" : v->kind == 'i' ? "Int64" : "Float64";
        out_printf(o, "      <DataArray type=\"%s\" Name=\"%s\" NumberOfTuples=\"%d\" format=\"ascii\">", type,
                   xml_escape(v->name, esc, sizeof esc), v->kind == 's' ? 1 : v->n);
        if (v->kind == 's') {
            /* ASCII only: VTK reads the codes as chars */
            for (const unsigned char *c = (const unsigned char *)v->s; *c; c++) out_printf(o, "%u ", *c < 128 ? *c : '?');
            out_printf(o, "0");
        } else {
            for (int i = 0; i < v->n; i++) {
                if (v->kind == 'i')
                    out_printf(o, "%s%lld", i ? " " : "", v->i[i]);
                else
                    out_printf(o, "%s%.17g", i ? " " : "", v->f[i]);
            }
        }
        out_printf(o, "</DataArray>\n");
    }
    out_printf(o, "    </FieldData>\n");
}

/* The XML part, with the offsets of the declared arrays. */
static void write_header(vtu_writer *w, int64_t npoints, int64_t ncells, const char *what)
{
    uint64_t off = 0;
    for (int k = 0; k < w->n; k++) {
        w->off[k] = off;
        off += stored_bytes(w, k);
    }
    lcem_outfile *o = &w->o;
    const char *bo = host_little_endian() ? "LittleEndian" : "BigEndian";
    char esc[6 * 128], com[256], ucom[64];
    out_printf(o, "<?xml version=\"1.0\"?>\n<!-- lcem %s: %s -->\n", LCEM_VERSION_STRING, what);
    for (int k = 0; k < w->n; k++)
        if (w->a[k].unit && w->a[k].section == SEC_POINTDATA)
            out_printf(o, "<!-- %s: %s -->\n", comment_safe(w->a[k].name, com, sizeof com),
                       comment_safe(w->a[k].unit[0] ? w->a[k].unit : "1", ucom, sizeof ucom));
    out_printf(o, "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\"%s>\n", bo,
               w->opts->compress ? " compressor=\"vtkZLibDataCompressor\"" : "");
    out_printf(o, "  <UnstructuredGrid>\n");
    write_fielddata(w);
    out_printf(o, "    <Piece NumberOfPoints=\"%lld\" NumberOfCells=\"%lld\">\n", (long long)npoints, (long long)ncells);
    static const char *const open_tag[] = {"      <PointData>\n", "      <Points>\n", "      <Cells>\n"};
    static const char *const close_tag[] = {"      </PointData>\n", "      </Points>\n", "      </Cells>\n"};
    for (int sec = SEC_POINTDATA; sec <= SEC_CELLS; sec++) {
        out_printf(o, "%s", open_tag[sec]);
        for (int k = 0; k < w->n; k++) {
            const array_desc *a = &w->a[k];
            if (a->section != sec) continue;
            out_printf(o,
                       "        <DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"appended\" "
                       "offset=\"%llu\"/>\n",
                       a->type, xml_escape(a->name, esc, sizeof esc), a->ncomp, (unsigned long long)w->off[k]);
        }
        out_printf(o, "%s", close_tag[sec]);
    }
    out_printf(o, "    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n_");
}

/* Compressed mode: every array's block header and blocks, after the XML. */
static void write_blocks(vtu_writer *w)
{
    for (int k = 0; k < w->n; k++) {
        const zarray *z = &w->z[k];
        const uint64_t raw = array_bytes(&w->a[k]);
        const uint64_t head[3] = {z->nb, LCEM_VTU_BLOCK, raw % LCEM_VTU_BLOCK};
        lcem_outfile_write(&w->o, head, sizeof head);
        if (z->nb) lcem_outfile_write(&w->o, z->size, sizeof(uint64_t) * z->nb);
        if (z->len) lcem_outfile_write(&w->o, z->data, z->len);
    }
}

/* The file: XML and arrays (raw mode streams the arrays after the XML;
 * compressed mode deflates them first, since the XML holds their sizes). */
static void write_file(vtu_writer *w, int64_t npoints, int64_t ncells, const char *what,
                       void (*body)(vtu_writer *, const void *), const void *ctx)
{
    if (w->opts->meta && w->opts->meta->failed) w->nomem = 1;
    if (!w->opts->compress) write_header(w, npoints, ncells, what);
    body(w, ctx);
    if (w->next != w->n) w->misuse = 1;
    if (w->opts->compress && !w->misuse && !w->nomem) {
        write_header(w, npoints, ncells, what);
        write_blocks(w);
    }
    flush_buf(w);
    out_printf(&w->o, "\n  </AppendedData>\n</VTKFile>\n");
}

static void writer_free(vtu_writer *w)
{
    for (int k = 0; k < MAX_ARRAYS; k++) {
        free(w->z[k].data);
        free(w->z[k].size);
    }
    free(w);
}

static int finish(vtu_writer *w, lcem_error *err)
{
    if (w->misuse || w->nomem) {
        lcem_outfile_abort(&w->o);
        if (w->nomem)
            return lcem_error_set(err, LCEM_ERR_NOMEM, "%s '%s': out of memory while compressing", w->o.what,
                                  w->o.shown);
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "%s '%s': the writer emitted its arrays out of step",
                              w->o.what, w->o.shown);
    }
    return lcem_outfile_commit(&w->o, err);
}

static const lcem_vtu_opts default_opts = LCEM_VTU_OPTS_DEFAULT;

/* ---- the sampled surface ----------------------------------------------------------- */

static void surface_body(vtu_writer *w, const void *ctx)
{
    const lcem_sample *smp = ctx;
    const int64_t ncell = smp->tri ? smp->ntri : 2 * (int64_t)(smp->nu - 1) * (smp->nv - 1);
    emit_f64(w, smp->X, 2);
    emit_f64(w, smp->normal, 3);
    for (int f = 0; f < smp->nfields; f++) emit_f64(w, smp->data[f], smp->ncomp[f]);
    emit_f64(w, smp->x, 3);
    /* each lattice square split along (1,1), counter-clockwise in X */
    const int64_t nu = smp->nu;
    begin_array(w);
    for (int64_t k = 0; smp->tri && k < 3 * smp->ntri && !w->misuse; k++) put_i64(w, smp->tri[k]);
    for (int j = 0; !smp->tri && j + 1 < smp->nv && !w->misuse; j++)
        for (int i = 0; i + 1 < smp->nu; i++) {
            int64_t p = (int64_t)j * nu + i;
            put_i64(w, p);
            put_i64(w, p + 1);
            put_i64(w, p + nu + 1);
            put_i64(w, p);
            put_i64(w, p + nu + 1);
            put_i64(w, p + nu);
        }
    end_array(w);
    begin_array(w);
    for (int64_t c = 0; c < ncell && !w->misuse; c++) put_i64(w, 3 * (c + 1));
    end_array(w);
    begin_array(w);
    for (int64_t c = 0; c < ncell && !w->misuse; c++) put_u8(w, 5); /* VTK_TRIANGLE */
    end_array(w);
}

int lcem_write_vtu(const char *path, const lcem_sample *smp, const lcem_vtu_opts *opts, lcem_error *err)
{
    if (!smp || smp->nu < 2 || (smp->nv < 2 && !smp->tri) || smp->npoints != (int64_t)smp->nu * smp->nv || !smp->X ||
        !smp->x || !smp->normal || smp->nfields < 0 || smp->nfields > LCEM_SAMPLE_MAX_FIELDS)
        return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write VTU file '%s': not a valid sample", path ? path : "");
    for (int64_t k = 0; smp->tri && k < 3 * smp->ntri; k++)
        if (smp->tri[k] < 0 || smp->tri[k] >= smp->npoints)
            return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write VTU file '%s': triangle %lld names point %lld of %lld",
                                  path ? path : "", (long long)(k / 3), (long long)smp->tri[k], (long long)smp->npoints);
    for (int f = 0; f < smp->nfields; f++)
        if (!smp->data[f] || smp->ncomp[f] < 1 || smp->ncomp[f] > 9)
            return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write VTU file '%s': sample field '%s' has %d components",
                                  path ? path : "", smp->names[f], smp->ncomp[f]);
    vtu_writer *w = calloc(1, sizeof *w);
    if (!w) return lcem_error_set(err, LCEM_ERR_NOMEM, "cannot write VTU file '%s': out of memory", path ? path : "");
    w->opts = opts ? opts : &default_opts;
    int rc = lcem_outfile_open(&w->o, path, "VTU file", err);
    if (rc) {
        writer_free(w);
        return rc;
    }
    const int64_t np = smp->npoints, ncell = smp->tri ? smp->ntri : 2 * (int64_t)(smp->nu - 1) * (smp->nv - 1);
    declare(w, SEC_POINTDATA, "X_ref", "Float64", 8, 3, np, "m");
    declare(w, SEC_POINTDATA, "normal", "Float64", 8, 3, np, "1");
    for (int f = 0; f < smp->nfields; f++)
        declare(w, SEC_POINTDATA, smp->names[f], "Float64", 8, smp->ncomp[f] == 2 ? 3 : smp->ncomp[f], np,
                smp->units[f]);
    declare(w, SEC_POINTS, "Points", "Float64", 8, 3, np, NULL);
    declare(w, SEC_CELLS, "connectivity", "Int64", 8, 1, 3 * ncell, NULL);
    declare(w, SEC_CELLS, "offsets", "Int64", 8, 1, ncell, NULL);
    declare(w, SEC_CELLS, "types", "UInt8", 1, 1, ncell, NULL);
    write_file(w, np, ncell, "sampled limit surface (points: deformed position x, m)", surface_body, smp);
    rc = finish(w, err);
    writer_free(w);
    return rc;
}

/* ---- the control net ----------------------------------------------------------------- */

static int square_used(const lcem_mesh *m, int i, int j)
{
    return lcem_mesh_node_used(m, i, j) && lcem_mesh_node_used(m, i + 1, j) && lcem_mesh_node_used(m, i + 1, j + 1) &&
           lcem_mesh_node_used(m, i, j + 1);
}

typedef struct net_ctx {
    const lcem_mesh *m;
    const double *x, *xref, *disp;
    int64_t nquad;
} net_ctx;

static void net_body(vtu_writer *w, const void *ctx)
{
    const net_ctx *c = ctx;
    const lcem_mesh *m = c->m;
    const int64_t np = m->nnodes;
    int i, j;
    begin_array(w);
    for (int64_t n = 0; n < np; n++) {
        lcem_mesh_node_ij(m, n, &i, &j);
        put_u8(w, (uint8_t)!lcem_mesh_is_physical(m, i, j));
    }
    end_array(w);
    begin_array(w);
    for (int64_t n = 0; n < np; n++) {
        lcem_mesh_node_ij(m, n, &i, &j);
        put_u8(w, (uint8_t)(lcem_mesh_node_used(m, i, j) != 0));
    }
    end_array(w);
    begin_array(w);
    for (int64_t n = 0; n < np; n++) {
        lcem_mesh_node_ij(m, n, &i, &j);
        put_i32(w, i);
        put_i32(w, j);
    }
    end_array(w);
    emit_f64(w, c->xref, 3);
    emit_f64(w, c->disp, 3);
    emit_f64(w, c->x, 3);
    begin_array(w);
    for (j = -1; j <= m->ny; j++)
        for (i = -1; i <= m->nx; i++)
            if (square_used(m, i, j)) {
                put_i64(w, lcem_mesh_node(m, i, j));
                put_i64(w, lcem_mesh_node(m, i + 1, j));
                put_i64(w, lcem_mesh_node(m, i + 1, j + 1));
                put_i64(w, lcem_mesh_node(m, i, j + 1));
            }
    end_array(w);
    begin_array(w);
    for (int64_t q = 0; q < c->nquad; q++) put_i64(w, 4 * (q + 1));
    end_array(w);
    begin_array(w);
    for (int64_t q = 0; q < c->nquad; q++) put_u8(w, 9); /* VTK_QUAD */
    end_array(w);
}

/* A net file's writer on path and the displacement x - xref of its np
 * control points (the caller frees both with net_close). */
static int net_open(const char *path, const lcem_scene *s, const lcem_vtu_opts *opts, int64_t np, vtu_writer **wp,
                    double **dp, lcem_error *err)
{
    const double *x = lcem_scene_configuration(s), *xref = lcem_scene_reference(s);
    double *disp = malloc(sizeof(double) * 3 * (size_t)np);
    vtu_writer *w = calloc(1, sizeof *w);
    *wp = NULL, *dp = NULL;
    if (!w || !disp) {
        free(w);
        free(disp);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "cannot write VTU file '%s': out of memory", path ? path : "");
    }
    w->opts = opts ? opts : &default_opts;
    for (int64_t k = 0; k < 3 * np; k++) disp[k] = x[k] - xref[k];
    int rc = lcem_outfile_open(&w->o, path, "VTU file", err);
    if (rc) {
        writer_free(w);
        free(disp);
        return rc;
    }
    *wp = w, *dp = disp;
    return LCEM_OK;
}

static int net_close(vtu_writer *w, double *disp, lcem_error *err)
{
    int rc = finish(w, err);
    writer_free(w);
    free(disp);
    return rc;
}

/* A Loop scene's control net: every vertex, physical then ghost, with the
 * triangles of the extended mesh (the ghost layer's included). */
typedef struct loop_net_ctx {
    const lcem_loop_net *net;
    const double *x, *xref, *disp;
} loop_net_ctx;

static void loop_net_body(vtu_writer *w, const void *ctx)
{
    const loop_net_ctx *c = ctx;
    const lcem_loop_net *net = c->net;
    const int np = net->nphys + net->nghost, nt = net->mesh->nt;
    begin_array(w);
    for (int v = 0; v < np; v++) put_u8(w, (uint8_t)(v >= net->nphys));
    end_array(w);
    begin_array(w);
    for (int v = 0; v < np; v++) put_u8(w, (uint8_t)net->vkind[v]);
    end_array(w);
    emit_f64(w, c->xref, 3);
    emit_f64(w, c->disp, 3);
    emit_f64(w, c->x, 3);
    begin_array(w);
    for (int k = 0; k < 3 * nt; k++) put_i64(w, net->mesh->tri[k]);
    end_array(w);
    begin_array(w);
    for (int t = 0; t < nt; t++) put_i64(w, 3 * (int64_t)(t + 1));
    end_array(w);
    begin_array(w);
    for (int t = 0; t < nt; t++) put_u8(w, 5); /* VTK_TRIANGLE */
    end_array(w);
}

static int write_loop_net(const char *path, const lcem_scene *s, const lcem_vtu_opts *opts, lcem_error *err)
{
    const lcem_loop_net *net = lcem_scene_loop_net(s);
    const int64_t np = net->nphys + net->nghost, nt = net->mesh->nt;
    vtu_writer *w;
    double *disp;
    int rc = net_open(path, s, opts, np, &w, &disp, err);
    if (rc) return rc;
    declare(w, SEC_POINTDATA, "ghost", "UInt8", 1, 1, np, "1");
    declare(w, SEC_POINTDATA, "kind", "UInt8", 1, 1, np, "1");
    declare(w, SEC_POINTDATA, "X_ref", "Float64", 8, 3, np, "m");
    declare(w, SEC_POINTDATA, "displacement", "Float64", 8, 3, np, "m");
    declare(w, SEC_POINTS, "Points", "Float64", 8, 3, np, NULL);
    declare(w, SEC_CELLS, "connectivity", "Int64", 8, 1, 3 * nt, NULL);
    declare(w, SEC_CELLS, "offsets", "Int64", 8, 1, nt, NULL);
    declare(w, SEC_CELLS, "types", "UInt8", 1, 1, nt, NULL);
    const loop_net_ctx c = {
        .net = net, .x = lcem_scene_configuration(s), .xref = lcem_scene_reference(s), .disp = disp};
    write_file(w, np, nt, "Loop control net with the ghost layer (points: control points x, m; kind: 0 interior, 1 "
               "boundary, 2 edge ghost, 3 corner ghost)", loop_net_body, &c);
    return net_close(w, disp, err);
}

int lcem_write_net_vtu(const char *path, const lcem_scene *s, const lcem_vtu_opts *opts, lcem_error *err)
{
    if (!s) return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write VTU file '%s': no scene", path ? path : "");
    if (lcem_scene_is_loop(s)) return write_loop_net(path, s, opts, err);
    const lcem_mesh *m = lcem_scene_mesh(s);
    const double *x = lcem_scene_configuration(s), *xref = lcem_scene_reference(s);
    const int64_t np = m->nnodes;
    int64_t nquad = 0;
    for (int j = -1; j <= m->ny; j++)
        for (int i = -1; i <= m->nx; i++) nquad += square_used(m, i, j);
    vtu_writer *w;
    double *disp;
    int rc = net_open(path, s, opts, np, &w, &disp, err);
    if (rc) return rc;
    declare(w, SEC_POINTDATA, "ghost", "UInt8", 1, 1, np, "1");
    declare(w, SEC_POINTDATA, "used", "UInt8", 1, 1, np, "1");
    declare(w, SEC_POINTDATA, "index", "Int32", 4, 2, np, "1");
    declare(w, SEC_POINTDATA, "X_ref", "Float64", 8, 3, np, "m");
    declare(w, SEC_POINTDATA, "displacement", "Float64", 8, 3, np, "m");
    declare(w, SEC_POINTS, "Points", "Float64", 8, 3, np, NULL);
    declare(w, SEC_CELLS, "connectivity", "Int64", 8, 1, 4 * nquad, NULL);
    declare(w, SEC_CELLS, "offsets", "Int64", 8, 1, nquad, NULL);
    declare(w, SEC_CELLS, "types", "UInt8", 1, 1, nquad, NULL);
    const net_ctx c = {.m = m, .x = x, .xref = xref, .disp = disp, .nquad = nquad};
    write_file(w, np, nquad, "box-spline control net with the ghost ring (points: control points x, m)", net_body, &c);
    return net_close(w, disp, err);
}

/* ---- FieldData lists ------------------------------------------------------------------ */

static lcem_vtu_value *meta_add(lcem_vtu_meta *m, const char *name, const char *unit, char kind)
{
    if (m->failed) return NULL;
    if (m->n == m->cap) {
        int cap = m->cap ? 2 * m->cap : 32;
        lcem_vtu_value *v = realloc(m->v, sizeof *v * (size_t)cap);
        if (!v) {
            m->failed = 1;
            return NULL;
        }
        m->v = v;
        m->cap = cap;
    }
    lcem_vtu_value *v = &m->v[m->n++];
    memset(v, 0, sizeof *v);
    v->kind = kind;
    size_t k = (size_t)snprintf(v->name, sizeof v->name, "%s", name);
    if (unit && unit[0] && strcmp(unit, "1") && k + 1 < sizeof v->name) {
        snprintf(v->name + k, sizeof v->name - k, "[%s]", unit);
        for (char *c = v->name + k; *c; c++)
            if (*c == ' ') *c = '.';
    }
    return v;
}

void lcem_vtu_meta_real(lcem_vtu_meta *m, const char *name, const char *unit, int n, const double *v)
{
    if (n < 1) return;
    if (n > 4) n = 4;
    int finite = 1;
    for (int k = 0; k < n; k++) finite &= isfinite(v[k]) != 0;
    lcem_vtu_value *e = meta_add(m, name, unit, finite ? 'f' : 's');
    if (!e) return;
    if (!finite) { /* VTK's ASCII reader has no inf/nan: say it in words */
        size_t k = 0;
        for (int i = 0; i < n && k < sizeof e->s; i++)
            k += (size_t)snprintf(e->s + k, sizeof e->s - k, "%s%g", i ? " " : "", v[i]);
        return;
    }
    e->n = n;
    memcpy(e->f, v, sizeof(double) * (size_t)n);
}

void lcem_vtu_meta_int(lcem_vtu_meta *m, const char *name, int n, const long long *v)
{
    if (n < 1) return;
    lcem_vtu_value *e = meta_add(m, name, NULL, 'i');
    if (!e) return;
    e->n = n > 4 ? 4 : n;
    memcpy(e->i, v, sizeof(long long) * (size_t)e->n);
}

void lcem_vtu_meta_string(lcem_vtu_meta *m, const char *name, const char *s)
{
    lcem_vtu_value *e = meta_add(m, name, NULL, 's');
    if (e) snprintf(e->s, sizeof e->s, "%s", s ? s : "");
}

void lcem_vtu_meta_free(lcem_vtu_meta *m)
{
    free(m->v);
    memset(m, 0, sizeof *m);
}

/* ---- PVD collections ---------------------------------------------------------------------- */

int lcem_write_pvd(const char *path, const char *const *files, const double *times, const int *parts, int n,
                   lcem_error *err)
{
    if (n < 1 || !files)
        return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write PVD file '%s': the collection is empty",
                              path ? path : "");
    for (int k = 0; k < n; k++) {
        if (!files[k] || !*files[k])
            return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write PVD file '%s': dataset %d has no file name",
                                  path ? path : "", k + 1);
        if (strlen(files[k]) > 4000)
            return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write PVD file '%s': dataset %d's name is too long",
                                  path ? path : "", k + 1);
        if (times && !isfinite(times[k]))
            return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write PVD file '%s': time %g of '%s' is not finite",
                                  path ? path : "", times[k], files[k]);
        if (parts && parts[k] < 0)
            return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write PVD file '%s': part %d of '%s' is negative",
                                  path ? path : "", parts[k], files[k]);
        /* one dataset per (time, part): ParaView would show only one of two */
        for (int j = 0; j < k; j++)
            if ((times ? times[j] == times[k] : 0) && (parts ? parts[j] : 0) == (parts ? parts[k] : 0))
                return lcem_error_set(err, LCEM_ERR_INVALID,
                                      "cannot write PVD file '%s': datasets %d ('%s') and %d ('%s') are both time %g, "
                                      "part %d; give them different times or parts",
                                      path ? path : "", j + 1, files[j], k + 1, files[k], times[k], parts ? parts[k] : 0);
    }
    lcem_outfile o;
    int rc = lcem_outfile_open(&o, path, "PVD file", err);
    if (rc) return rc;
    out_printf(&o, "<?xml version=\"1.0\"?>\n<!-- lcem %s: collection of %d datasets -->\n", LCEM_VERSION_STRING, n);
    out_printf(&o, "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"%s\">\n  <Collection>\n",
               host_little_endian() ? "LittleEndian" : "BigEndian");
    char *esc = malloc(6 * 4001);
    if (!esc) {
        lcem_outfile_abort(&o);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "cannot write PVD file '%s': out of memory", path);
    }
    for (int k = 0; k < n; k++)
        out_printf(&o, "    <DataSet timestep=\"%.17g\" group=\"\" part=\"%d\" file=\"%s\"/>\n",
                   times ? times[k] : (double)k, parts ? parts[k] : 0, xml_escape(files[k], esc, 6 * 4001));
    free(esc);
    out_printf(&o, "  </Collection>\n</VTKFile>\n");
    return lcem_outfile_commit(&o, err);
}
