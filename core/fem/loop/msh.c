/* core/fem/loop/msh.c - the gmsh MSH 4.1 reader (see msh.h).  The whole file
 * is read into memory; a cursor walks it, counting lines, and every value
 * goes through one of the get_* functions, which know whether the section's
 * data are ASCII or binary and name the position on failure. */
#include "fem/loop/msh.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/grow.h"

#define MSH_MAX_BYTES 2000000000L
#define MSH_MAX_COUNT 100000000L

typedef struct rd {
    const char *path;
    char *buf;
    size_t len, pos;
    int line;   /* 1-based line of pos (ASCII parts) */
    int binary; /* 1: the current section's data are binary */
    lcem_error *err;
} rd;

static LCEM_PRINTF(2, 3) int fail(rd *r, const char *fmt, ...)
{
    char msg[LCEM_ERROR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (r->binary) lcem_error_set(r->err, LCEM_ERR_INVALID, "%s: byte %zu: %s", r->path, r->pos, msg);
    else lcem_error_set(r->err, LCEM_ERR_INVALID, "%s:%d: %s", r->path, r->line, msg);
    return LCEM_ERR_INVALID;
}

static void skip_ws(rd *r)
{
    while (r->pos < r->len) {
        char c = r->buf[r->pos];
        if (c == '\n') r->line++;
        else if (c != ' ' && c != '\t' && c != '\r') break;
        r->pos++;
    }
}

/* next whitespace-delimited ASCII token (truncated to cap - 1 characters) */
static int token(rd *r, char *tok, size_t cap)
{
    skip_ws(r);
    size_t n = 0;
    while (r->pos < r->len) {
        char c = r->buf[r->pos];
        if (c == ' ' || c == '\t' || c == '\r' || c == '\n') break;
        if (n + 1 < cap) tok[n++] = c;
        r->pos++;
    }
    tok[n] = '\0';
    return n > 0;
}

static int get_long(rd *r, long *v, const char *what)
{
    char tok[64];
    if (!token(r, tok, sizeof tok)) return fail(r, "unexpected end of file, expected %s", what);
    char *end;
    errno = 0;
    long x = strtol(tok, &end, 10);
    if (*end || errno) return fail(r, "expected %s (an integer), found '%s'", what, tok);
    *v = x;
    return 0;
}

static int get_raw(rd *r, void *p, size_t n, const char *what)
{
    if (r->pos + n > r->len) return fail(r, "unexpected end of file in binary data, expected %s", what);
    memcpy(p, r->buf + r->pos, n);
    r->pos += n;
    return 0;
}

/* a non-negative count (size_t in binary) */
static int get_count(rd *r, long *v, const char *what)
{
    if (r->binary) {
        uint64_t x = 0;
        if (get_raw(r, &x, 8, what)) return LCEM_ERR_INVALID;
        if (x > (uint64_t)LONG_MAX) return fail(r, "%s = %llu is out of range", what, (unsigned long long)x);
        *v = (long)x;
    } else if (get_long(r, v, what)) {
        return LCEM_ERR_INVALID;
    }
    if (*v < 0) return fail(r, "%s = %ld is negative", what, *v);
    return 0;
}

/* an int (int32 in binary) */
static int get_int(rd *r, int *v, const char *what)
{
    if (r->binary) {
        int32_t x = 0;
        if (get_raw(r, &x, 4, what)) return LCEM_ERR_INVALID;
        *v = x;
        return 0;
    }
    long x = 0;
    if (get_long(r, &x, what)) return LCEM_ERR_INVALID;
    if (x < INT_MIN || x > INT_MAX) return fail(r, "%s = %ld is out of range", what, x);
    *v = (int)x;
    return 0;
}

/* a node or element tag (size_t in binary) */
static int get_tag(rd *r, long *v, const char *what)
{
    if (get_count(r, v, what)) return LCEM_ERR_INVALID;
    if (*v < 1) return fail(r, "%s = %ld, gmsh tags start at 1", what, *v);
    return 0;
}

static int get_double(rd *r, double *v, const char *what)
{
    if (r->binary) {
        if (get_raw(r, v, 8, what)) return LCEM_ERR_INVALID;
    } else {
        char tok[128];
        if (!token(r, tok, sizeof tok)) return fail(r, "unexpected end of file, expected %s", what);
        /* decimal notation only: strtod would also take hexadecimal, "inf" and "nan" */
        if (strspn(tok, "0123456789+-.eE") != strlen(tok))
            return fail(r, "expected %s (a number), found '%s'", what, tok);
        char *end;
        errno = 0;
        *v = strtod(tok, &end);
        if (*end || errno == ERANGE) return fail(r, "expected %s (a number), found '%s'", what, tok);
    }
    if (!isfinite(*v)) return fail(r, "%s is not finite (%g)", what, *v);
    return 0;
}

/* the end of a section: "$End<name>" (after the newline that ends binary data) */
static int expect_end(rd *r, const char *name)
{
    int was = r->binary;
    r->binary = 0;
    char tok[64], want[64];
    snprintf(want, sizeof want, "$End%s", name);
    if (!token(r, tok, sizeof tok) || strcmp(tok, want))
        return fail(r, "expected %s, found '%s'%s", want, tok, was ? " (truncated or malformed binary data)" : "");
    return 0;
}

/* skip an unknown section up to its $End line */
static int skip_section(rd *r, const char *name)
{
    char want[80];
    snprintf(want, sizeof want, "$End%s", name + 1);
    size_t wl = strlen(want);
    for (;;) {
        while (r->pos < r->len && r->buf[r->pos] != '$') {
            if (r->buf[r->pos] == '\n') r->line++;
            r->pos++;
        }
        if (r->pos >= r->len) return fail(r, "section %s has no %s", name, want);
        if (r->len - r->pos >= wl && !memcmp(r->buf + r->pos, want, wl)) {
            r->pos += wl;
            return 0;
        }
        r->pos++;
    }
}

/* ---- sections ---------------------------------------------------------------- */

static int read_format(rd *r, lcem_msh *m)
{
    char ver[64];
    if (!token(r, ver, sizeof ver)) return fail(r, "unexpected end of file in $MeshFormat");
    if (strcmp(ver, "4.1"))
        return fail(r, "MSH format version %s is not supported: lcem reads version 4.1 (gmsh -format msh41)", ver);
    long ft = -1, ds = -1;
    if (get_long(r, &ft, "file-type") || get_long(r, &ds, "data-size")) return LCEM_ERR_INVALID;
    if (ft != 0 && ft != 1) return fail(r, "file-type %ld is neither 0 (ASCII) nor 1 (binary)", ft);
    if (ds != 8) return fail(r, "data-size %ld is not supported (8 expected)", ds);
    m->binary = ft == 1;
    if (m->binary) {
        while (r->pos < r->len && r->buf[r->pos] != '\n') r->pos++;
        if (r->pos < r->len) r->pos++, r->line++;
        int32_t one = 0;
        r->binary = 1;
        if (get_raw(r, &one, 4, "the endianness marker")) return LCEM_ERR_INVALID;
        if (one != 1) return fail(r, "binary file of the other endianness (marker %d): not supported", (int)one);
    }
    return expect_end(r, "MeshFormat");
}

static int read_names(rd *r, lcem_msh *m)
{
    long n;
    if (get_count(r, &n, "the number of physical names")) return LCEM_ERR_INVALID;
    if (n > 100000) return fail(r, "%ld physical names is too many", n);
    free(m->groups);
    m->groups = calloc((size_t)(n ? n : 1), sizeof *m->groups);
    if (!m->groups) return lcem_error_set(r->err, LCEM_ERR_NOMEM, "%s: out of memory", r->path);
    m->ngroups = 0;
    for (long k = 0; k < n; k++) {
        lcem_msh_group *g = &m->groups[m->ngroups];
        if (get_int(r, &g->dim, "physical dimension") || get_int(r, &g->tag, "physical tag")) return LCEM_ERR_INVALID;
        if (g->dim < 0 || g->dim > 3) return fail(r, "physical dimension %d outside 0..3", g->dim);
        skip_ws(r);
        if (r->pos >= r->len || r->buf[r->pos] != '"') return fail(r, "physical name must be quoted (\"...\")");
        size_t s = ++r->pos, e = s;
        while (e < r->len && r->buf[e] != '"' && r->buf[e] != '\n') e++;
        if (e >= r->len || r->buf[e] != '"') return fail(r, "physical name has no closing quote");
        if (e - s >= LCEM_MSH_NAME_MAX) return fail(r, "physical name longer than %d characters", LCEM_MSH_NAME_MAX - 1);
        memcpy(g->name, r->buf + s, e - s);
        g->name[e - s] = '\0';
        r->pos = e + 1;
        m->ngroups++;
    }
    return expect_end(r, "PhysicalNames");
}

static int read_entities(rd *r, lcem_msh *m)
{
    long cnt[4], total = 0;
    const char *what[4] = {"the number of points", "the number of curves", "the number of surfaces",
                           "the number of volumes"};
    for (int d = 0; d < 4; d++) {
        if (get_count(r, &cnt[d], what[d])) return LCEM_ERR_INVALID;
        total += cnt[d];
    }
    if (total > MSH_MAX_COUNT) return fail(r, "%ld entities is too many", total);
    m->entities = calloc((size_t)(total ? total : 1), sizeof *m->entities);
    if (!m->entities) return lcem_error_set(r->err, LCEM_ERR_NOMEM, "%s: out of memory", r->path);
    for (int d = 0; d < 4; d++)
        for (long k = 0; k < cnt[d]; k++) {
            lcem_msh_entity *en = &m->entities[m->nentities++];
            en->dim = d;
            double x;
            long np, nb;
            if (get_int(r, &en->tag, "entity tag")) return LCEM_ERR_INVALID;
            for (int c = 0; c < (d == 0 ? 3 : 6); c++)
                if (get_double(r, &x, d == 0 ? "a point coordinate" : "a bounding-box coordinate")) return LCEM_ERR_INVALID;
            if (get_count(r, &np, "the number of physical tags")) return LCEM_ERR_INVALID;
            if (np > 10000) return fail(r, "entity %d has %ld physical tags", en->tag, np);
            en->phys = malloc(sizeof(int) * (size_t)(np ? np : 1));
            if (!en->phys) return lcem_error_set(r->err, LCEM_ERR_NOMEM, "%s: out of memory", r->path);
            en->nphys = (int)np;
            for (long j = 0; j < np; j++)
                if (get_int(r, &en->phys[j], "a physical tag")) return LCEM_ERR_INVALID;
            if (d == 0) continue;
            if (get_count(r, &nb, "the number of bounding entities")) return LCEM_ERR_INVALID;
            if (nb > MSH_MAX_COUNT) return fail(r, "entity %d has %ld bounding entities", en->tag, nb);
            for (long j = 0; j < nb; j++) {
                int b;
                if (get_int(r, &b, "a bounding entity tag")) return LCEM_ERR_INVALID;
            }
        }
    return expect_end(r, "Entities");
}

typedef struct nodes {
    long n;
    long *tag;
    double *xyz;
    int *line;
} nodes;

static int read_nodes(rd *r, nodes *nd)
{
    long nblk, nn, mn, mx;
    if (get_count(r, &nblk, "the number of node blocks") || get_count(r, &nn, "the number of nodes") ||
        get_count(r, &mn, "the smallest node tag") || get_count(r, &mx, "the largest node tag"))
        return LCEM_ERR_INVALID;
    if (nn > MSH_MAX_COUNT) return fail(r, "%ld nodes is more than the %ld supported", nn, MSH_MAX_COUNT);
    nd->tag = malloc(sizeof(long) * (size_t)(nn ? nn : 1));
    nd->xyz = malloc(sizeof(double) * 3 * (size_t)(nn ? nn : 1));
    nd->line = malloc(sizeof(int) * (size_t)(nn ? nn : 1));
    if (!nd->tag || !nd->xyz || !nd->line) return lcem_error_set(r->err, LCEM_ERR_NOMEM, "%s: out of memory", r->path);
    nd->n = 0;
    for (long b = 0; b < nblk; b++) {
        int edim, etag, par;
        long cnt;
        if (get_int(r, &edim, "entity dimension") || get_int(r, &etag, "entity tag") ||
            get_int(r, &par, "parametric flag") || get_count(r, &cnt, "the number of nodes in the block"))
            return LCEM_ERR_INVALID;
        if (edim < 0 || edim > 3) return fail(r, "entity dimension %d outside 0..3", edim);
        if (par != 0 && par != 1) return fail(r, "parametric flag %d is neither 0 nor 1", par);
        if (cnt > nn - nd->n) return fail(r, "node block of %ld nodes exceeds the %ld announced", cnt, nn);
        for (long k = 0; k < cnt; k++)
            if (get_tag(r, &nd->tag[nd->n + k], "node tag")) return LCEM_ERR_INVALID;
        int ncoord = 3 + (par ? edim : 0);
        for (long k = 0; k < cnt; k++) {
            if (!r->binary) skip_ws(r); /* (in binary data those bytes are numbers) */
            nd->line[nd->n + k] = r->binary ? (int)(r->pos < INT_MAX ? r->pos : INT_MAX) : r->line;
            for (int c = 0; c < ncoord; c++) {
                double x;
                if (get_double(r, &x, "a node coordinate")) return LCEM_ERR_INVALID;
                if (c < 3) nd->xyz[3 * (nd->n + k) + c] = x;
            }
        }
        nd->n += cnt;
    }
    if (nd->n != nn) return fail(r, "$Nodes announces %ld nodes but its blocks hold %ld", nn, nd->n);
    return expect_end(r, "Nodes");
}

/* nodes per element for gmsh's element types (0: unknown) */
static int type_nodes(int type)
{
    static const int n[32] = {0, 2, 3, 4, 4, 8, 6, 5, 3, 6, 9, 10, 27, 18, 14, 1, 8, 20, 15, 13, 9, 10, 12, 15, 15, 21,
                              4, 5, 6, 20, 35, 56};
    return type > 0 && type < 32 ? n[type] : 0;
}

typedef struct elems {
    long nt, nl, np;
    long *tri;     /* 3 node tags per triangle */
    long *ttag;
    int *tline, *tent;
    long *lin;     /* 2 node tags per line */
    long *ltag;
    int *lline, *lent;
    long *pt;
    int *pent;
} elems;

typedef struct ecap {
    long t, tt, tl, te, l, lt, ll, le, p, pe;
} ecap;

static int store(rd *r, elems *el, ecap *cap, int type, int etag, long tag, const long *nds, int line)
{
    int oom = 0;
    if (type == 2) {
        oom |= lcem_loop_grow((void **)&el->tri, &cap->t, 3 * (el->nt + 1), sizeof(long));
        oom |= lcem_loop_grow((void **)&el->ttag, &cap->tt, el->nt + 1, sizeof(long));
        oom |= lcem_loop_grow((void **)&el->tline, &cap->tl, el->nt + 1, sizeof(int));
        oom |= lcem_loop_grow((void **)&el->tent, &cap->te, el->nt + 1, sizeof(int));
        if (!oom) {
            memcpy(el->tri + 3 * el->nt, nds, 3 * sizeof(long));
            el->ttag[el->nt] = tag, el->tline[el->nt] = line, el->tent[el->nt] = etag;
            el->nt++;
        }
    } else if (type == 1) {
        oom |= lcem_loop_grow((void **)&el->lin, &cap->l, 2 * (el->nl + 1), sizeof(long));
        oom |= lcem_loop_grow((void **)&el->ltag, &cap->lt, el->nl + 1, sizeof(long));
        oom |= lcem_loop_grow((void **)&el->lline, &cap->ll, el->nl + 1, sizeof(int));
        oom |= lcem_loop_grow((void **)&el->lent, &cap->le, el->nl + 1, sizeof(int));
        if (!oom) {
            memcpy(el->lin + 2 * el->nl, nds, 2 * sizeof(long));
            el->ltag[el->nl] = tag, el->lline[el->nl] = line, el->lent[el->nl] = etag;
            el->nl++;
        }
    } else {
        oom |= lcem_loop_grow((void **)&el->pt, &cap->p, el->np + 1, sizeof(long));
        oom |= lcem_loop_grow((void **)&el->pent, &cap->pe, el->np + 1, sizeof(int));
        if (!oom) {
            el->pt[el->np] = nds[0], el->pent[el->np] = etag;
            el->np++;
        }
    }
    return oom ? lcem_error_set(r->err, LCEM_ERR_NOMEM, "%s: out of memory", r->path) : 0;
}

static int check_type(rd *r, int edim, int type, long tag)
{
    static const char *known[32] = {"", "line", "triangle", "quadrangle", "tetrahedron", "hexahedron", "prism",
                                    "pyramid", "3-node line", "6-node triangle", "9-node quadrangle"};
    int nn = type_nodes(type);
    if (!nn) return fail(r, "element %ld has unknown element type %d", tag, type);
    if (type == 1 || type == 2 || type == 15) return 0;
    if (edim == 3) return fail(r, "element %ld is a volume element (type %d): lcem needs a surface mesh (gmsh -2)", tag, type);
    return fail(r, "element %ld has type %d (%s): lcem needs 3-node triangles and 2-node lines (mesh with gmsh -2 "
                   "-order 1, without recombination)",
                tag, type, type < 11 ? known[type] : "higher order");
}

static int read_elements(rd *r, elems *el)
{
    long nblk, ne, mn, mx, seen = 0;
    ecap cap = {0};
    if (get_count(r, &nblk, "the number of element blocks") || get_count(r, &ne, "the number of elements") ||
        get_count(r, &mn, "the smallest element tag") || get_count(r, &mx, "the largest element tag"))
        return LCEM_ERR_INVALID;
    if (ne > MSH_MAX_COUNT) return fail(r, "%ld elements is more than the %ld supported", ne, MSH_MAX_COUNT);
    for (long b = 0; b < nblk; b++) {
        int edim, etag, type;
        long cnt;
        if (get_int(r, &edim, "entity dimension") || get_int(r, &etag, "entity tag") ||
            get_int(r, &type, "element type") || get_count(r, &cnt, "the number of elements in the block"))
            return LCEM_ERR_INVALID;
        if (cnt > ne - seen) return fail(r, "element block of %ld elements exceeds the %ld announced", cnt, ne);
        int nn = type_nodes(type);
        for (long k = 0; k < cnt; k++) {
            long tag, nds[64];
            if (!r->binary) skip_ws(r);
            int line = r->binary ? (int)(r->pos < INT_MAX ? r->pos : INT_MAX) : r->line;
            if (get_tag(r, &tag, "element tag")) return LCEM_ERR_INVALID;
            if (check_type(r, edim, type, tag)) return LCEM_ERR_INVALID;
            for (int j = 0; j < nn; j++)
                if (get_tag(r, &nds[j], "element node tag")) return LCEM_ERR_INVALID;
            if (store(r, el, &cap, type, etag, tag, nds, line)) return LCEM_ERR_NOMEM;
        }
        seen += cnt;
    }
    if (seen != ne) return fail(r, "$Elements announces %ld elements but its blocks hold %ld", ne, seen);
    return expect_end(r, "Elements");
}

/* ---- assembly of the result --------------------------------------------------------- */

typedef struct tagidx {
    long tag;
    long idx;
} tagidx;

static int cmp_tag(const void *a, const void *b)
{
    long x = ((const tagidx *)a)->tag, y = ((const tagidx *)b)->tag;
    return x < y ? -1 : x > y;
}

static long find_tag(const tagidx *s, long n, long tag)
{
    long lo = 0, hi = n - 1;
    while (lo <= hi) {
        long mid = lo + (hi - lo) / 2;
        if (s[mid].tag == tag) return s[mid].idx;
        if (s[mid].tag < tag) lo = mid + 1;
        else hi = mid - 1;
    }
    return -1;
}

static int lookup(rd *r, const tagidx *s, long n, long tag, int line, long elem, long *idx)
{
    *idx = find_tag(s, n, tag);
    if (*idx < 0) {
        r->line = line;
        return fail(r, "element %ld refers to node %ld, which no $Nodes block defines", elem, tag);
    }
    return 0;
}

static int assemble(rd *r, const nodes *nd, const elems *el, lcem_msh *m)
{
    tagidx *s = malloc(sizeof *s * (size_t)(nd->n ? nd->n : 1));
    long *map = malloc(sizeof(long) * (size_t)(nd->n ? nd->n : 1));
    int rc = 0;
    if (!s || !map) {
        free(s), free(map);
        return lcem_error_set(r->err, LCEM_ERR_NOMEM, "%s: out of memory", r->path);
    }
    for (long k = 0; k < nd->n; k++) s[k].tag = nd->tag[k], s[k].idx = k, map[k] = -1;
    qsort(s, (size_t)nd->n, sizeof *s, cmp_tag);
    for (long k = 1; k < nd->n && !rc; k++)
        if (s[k].tag == s[k - 1].tag) {
            r->line = nd->line[s[k].idx];
            rc = fail(r, "node tag %ld is defined twice (also at %s %d)", s[k].tag, r->binary ? "byte" : "line",
                      nd->line[s[k - 1].idx]);
        }
    /* used nodes in file order */
    for (long t = 0; t < 3 * el->nt && !rc; t++) {
        long i;
        rc = lookup(r, s, nd->n, el->tri[t], el->tline[t / 3], el->ttag[t / 3], &i);
        if (!rc) map[i] = 0;
    }
    m->nv = 0;
    for (long k = 0; k < nd->n; k++)
        if (map[k] == 0) map[k] = m->nv++;
    m->nt = (int)el->nt;
    m->nline = (int)el->nl;
    m->npoint = (int)el->np;
    m->xyz = malloc(sizeof(double) * 3 * (size_t)(m->nv + 1));
    m->vtag = malloc(sizeof(long) * (size_t)(m->nv + 1));
    m->vline = malloc(sizeof(int) * (size_t)(m->nv + 1));
    m->tri = malloc(sizeof(int) * 3 * (size_t)(m->nt + 1));
    m->ttag = malloc(sizeof(long) * (size_t)(m->nt + 1));
    m->tline = malloc(sizeof(int) * (size_t)(m->nt + 1));
    m->tentity = malloc(sizeof(int) * (size_t)(m->nt + 1));
    m->line = malloc(sizeof *m->line * (size_t)(m->nline + 1));
    m->lentity = malloc(sizeof(int) * (size_t)(m->nline + 1));
    m->lline = malloc(sizeof(int) * (size_t)(m->nline + 1));
    m->point = malloc(sizeof(int) * (size_t)(m->npoint + 1));
    m->pentity = malloc(sizeof(int) * (size_t)(m->npoint + 1));
    if (!rc && (!m->xyz || !m->vtag || !m->vline || !m->tri || !m->ttag || !m->tline || !m->tentity || !m->line ||
                !m->lentity || !m->lline || !m->point || !m->pentity))
        rc = lcem_error_set(r->err, LCEM_ERR_NOMEM, "%s: out of memory", r->path);
    for (long k = 0; k < nd->n && !rc; k++)
        if (map[k] >= 0) {
            memcpy(m->xyz + 3 * map[k], nd->xyz + 3 * k, 3 * sizeof(double));
            m->vtag[map[k]] = nd->tag[k];
            m->vline[map[k]] = nd->line[k];
        }
    for (long t = 0; t < el->nt && !rc; t++) {
        for (int j = 0; j < 3; j++) m->tri[3 * t + j] = (int)map[find_tag(s, nd->n, el->tri[3 * t + j])];
        m->ttag[t] = el->ttag[t], m->tline[t] = el->tline[t], m->tentity[t] = el->tent[t];
    }
    for (long l = 0; l < el->nl && !rc; l++) {
        for (int j = 0; j < 2 && !rc; j++) {
            long i;
            rc = lookup(r, s, nd->n, el->lin[2 * l + j], el->lline[l], el->ltag[l], &i);
            if (!rc && map[i] < 0) {
                r->line = el->lline[l];
                rc = fail(r, "line element %ld: node %ld is not a vertex of any triangle", el->ltag[l],
                          el->lin[2 * l + j]);
            }
            if (!rc) m->line[l][j] = (int)map[i];
        }
        m->lentity[l] = el->lent[l], m->lline[l] = el->lline[l];
    }
    for (long p = 0; p < el->np && !rc; p++) {
        long i = find_tag(s, nd->n, el->pt[p]);
        m->point[p] = i >= 0 ? (int)map[i] : -1;
        m->pentity[p] = el->pent[p];
    }
    free(s);
    free(map);
    return rc;
}

/* ---- driver -------------------------------------------------------------------------- */

static void free_parts(nodes *nd, elems *el)
{
    free(nd->tag), free(nd->xyz), free(nd->line);
    free(el->tri), free(el->ttag), free(el->tline), free(el->tent);
    free(el->lin), free(el->ltag), free(el->lline), free(el->lent);
    free(el->pt), free(el->pent);
}

static int load(const char *path, rd *r, lcem_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) return lcem_error_set(err, LCEM_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    long n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
    if (n < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return lcem_error_set(err, LCEM_ERR_IO, "%s: cannot determine the size (not a regular file?)", path);
    }
    if (n > MSH_MAX_BYTES) {
        fclose(f);
        return lcem_error_set(err, LCEM_ERR_INVALID, "%s: %ld bytes is larger than the %ld supported", path, n,
                              MSH_MAX_BYTES);
    }
    r->buf = malloc((size_t)n + 1);
    if (!r->buf) {
        fclose(f);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "%s: out of memory for %ld bytes", path, n);
    }
    size_t got = fread(r->buf, 1, (size_t)n, f);
    int bad = ferror(f);
    fclose(f);
    if (bad || got != (size_t)n) {
        free(r->buf);
        r->buf = NULL;
        return lcem_error_set(err, LCEM_ERR_IO, "%s: read error after %zu of %ld bytes", path, got, n);
    }
    r->buf[n] = '\0';
    r->len = (size_t)n;
    r->line = 1;
    return 0;
}

static int sections(rd *r, lcem_msh *m, nodes *nd, elems *el)
{
    int have_format = 0, have_nodes = 0, have_elems = 0;
    char tok[64];
    for (;;) {
        r->binary = 0;
        if (!token(r, tok, sizeof tok)) break;
        if (!have_format && strcmp(tok, "$MeshFormat"))
            return fail(r, "not a gmsh mesh: the file must start with $MeshFormat, found '%s'", tok);
        if (tok[0] != '$') return fail(r, "expected a section ($Name), found '%s'", tok);
        /* a binary section's data start after its header line */
        int bin = m->binary && (!strcmp(tok, "$Entities") || !strcmp(tok, "$Nodes") || !strcmp(tok, "$Elements"));
        if (bin) {
            while (r->pos < r->len && r->buf[r->pos] != '\n') r->pos++;
            if (r->pos < r->len) r->pos++, r->line++;
            r->binary = 1;
        }
        int rc = 0;
        if (!strcmp(tok, "$MeshFormat")) rc = read_format(r, m), have_format = 1;
        else if (!strcmp(tok, "$PhysicalNames")) rc = read_names(r, m);
        else if (!strcmp(tok, "$Entities")) rc = m->entities ? fail(r, "a second $Entities section") : read_entities(r, m);
        else if (!strcmp(tok, "$Nodes")) rc = have_nodes++ ? fail(r, "a second $Nodes section") : read_nodes(r, nd);
        else if (!strcmp(tok, "$Elements"))
            rc = have_elems++ ? fail(r, "a second $Elements section") : read_elements(r, el);
        else rc = skip_section(r, tok);
        if (rc) return rc;
    }
    if (!have_format) return fail(r, "empty file: not a gmsh mesh");
    if (!have_nodes) return fail(r, "no $Nodes section");
    if (!have_elems) return fail(r, "no $Elements section");
    if (el->nt == 0) return fail(r, "the mesh has no triangles (mesh the surfaces: gmsh -2)");
    return 0;
}

int lcem_msh_read(const char *path, lcem_msh *m, lcem_error *err)
{
    memset(m, 0, sizeof *m);
    if (!path) return lcem_error_set(err, LCEM_ERR_INVALID, "msh: path is NULL");
    snprintf(m->source, sizeof m->source, "%s", path);
    rd r = {.path = m->source, .err = err};
    int rc = load(path, &r, err);
    if (rc) return rc;
    nodes nd = {0};
    elems el = {0};
    rc = sections(&r, m, &nd, &el);
    if (!rc) rc = assemble(&r, &nd, &el, m);
    free_parts(&nd, &el);
    free(r.buf);
    if (rc) lcem_msh_free(m);
    return rc;
}

void lcem_msh_free(lcem_msh *m)
{
    if (!m) return;
    free(m->xyz), free(m->vtag), free(m->vline);
    free(m->tri), free(m->ttag), free(m->tline), free(m->tentity);
    free(m->line), free(m->lentity), free(m->lline);
    free(m->point), free(m->pentity);
    free(m->groups);
    for (int k = 0; k < m->nentities; k++) free(m->entities[k].phys);
    free(m->entities);
    char src[sizeof m->source];
    memcpy(src, m->source, sizeof src);
    memset(m, 0, sizeof *m);
    memcpy(m->source, src, sizeof src);
}

int lcem_msh_group_find(const lcem_msh *m, const char *name, int dim)
{
    for (int k = 0; k < m->ngroups; k++)
        if ((dim < 0 || m->groups[k].dim == dim) && !strcmp(m->groups[k].name, name)) return k;
    return -1;
}

int lcem_msh_entity_in(const lcem_msh *m, int dim, int tag, int phys)
{
    for (int k = 0; k < m->nentities; k++) {
        const lcem_msh_entity *e = &m->entities[k];
        if (e->dim != dim || e->tag != tag) continue;
        for (int j = 0; j < e->nphys; j++)
            if (e->phys[j] == phys) return 1;
    }
    return 0;
}

typedef struct ekey {
    int64_t key;
    int id;
} ekey;

static int cmp_ekey(const void *a, const void *b)
{
    int64_t x = ((const ekey *)a)->key, y = ((const ekey *)b)->key;
    return x < y ? -1 : x > y;
}

int lcem_msh_trimesh(const lcem_msh *m, lcem_trimesh **mesh, int **btag_out, lcem_error *err)
{
    *mesh = NULL;
    *btag_out = NULL;
    int planar = 1;
    for (int v = 0; v < m->nv; v++) planar &= m->xyz[3 * v + 2] == 0.0;
    lcem_trimesh_opts o = {.planar = planar, .source = m->source, .vtag = m->vtag, .ttag = m->ttag,
                           .vline = m->binary ? NULL : m->vline, .tline = m->binary ? NULL : m->tline};
    int rc = lcem_trimesh_create(m->nv, m->xyz, m->nt, m->tri, &o, mesh, err);
    if (rc) return rc;
    const lcem_trimesh *t = *mesh;
    int *bt = malloc(sizeof(int) * 3 * (size_t)t->nt);
    ekey *k = malloc(sizeof *k * 3 * (size_t)t->nt);
    if (!bt || !k) {
        free(bt), free(k);
        lcem_trimesh_destroy(mesh);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "%s: out of memory", m->source);
    }
    int nk = 0;
    for (int h = 0; h < 3 * t->nt; h++) {
        bt[h] = t->twin[h] < 0 ? 0 : -1;
        int a = t->tri[h], b = lcem_trimesh_he_to(t, h), lo = a < b ? a : b, hi = a ^ b ^ lo;
        if (t->twin[h] < 0 || h < t->twin[h]) k[nk++] = (ekey){(int64_t)lo * t->nv + hi, h};
    }
    qsort(k, (size_t)nk, sizeof *k, cmp_ekey);
    for (int l = 0; l < m->nline && !rc; l++) {
        int a = m->line[l][0], b = m->line[l][1], lo = a < b ? a : b, hi = a ^ b ^ lo;
        ekey want = {(int64_t)lo * t->nv + hi, 0};
        ekey *f = bsearch(&want, k, (size_t)nk, sizeof *k, cmp_ekey);
        if (!f) {
            rc = lcem_error_set(err, LCEM_ERR_INVALID,
                                "%s:%d: line (nodes %ld %ld) on curve %d is not an edge of the triangle mesh",
                                m->source, m->lline[l], m->vtag[a], m->vtag[b], m->lentity[l]);
        } else if (t->twin[f->id] < 0) {
            bt[f->id] = m->lentity[l]; /* interior lines (embedded curves) tag nothing */
        }
    }
    free(k);
    if (rc) {
        free(bt);
        lcem_trimesh_destroy(mesh);
        return rc;
    }
    *btag_out = bt;
    return 0;
}
