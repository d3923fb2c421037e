/* tests/unit/test_writers.c - the VTU / control-net / PVD / CSV writers: a
 * small scene with local kernels (one with output fields) is sampled and
 * written to a temporary directory; the files are parsed back (XML header,
 * counts, every field, the appended-data layout, values), the CSV's grid
 * structure is checked, and unwritable paths must fail cleanly with the
 * path in the message and no file (or temporary) left behind. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <zlib.h>

#include "fem/sample.h"
#include "io/csvout.h"
#include "io/fielddata.h"
#include "io/outfile.h"
#include "io/vtu.h"
#include "problem/problem.h"
#include "scene/scene.h"
#include "test_util.h"

/* ---- a scene with local kernels ------------------------------------------------ */

/* w = (C11 - 1)^2 + (C22 - 1)^2 + 2 C12^2 */
static int k_mem(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *C = in->u + q * in->nin;
        out->w[q] = pow(C[0] - 1, 2) + pow(C[1] - 1, 2) + 2 * C[2] * C[2];
        if (out->dw) {
            out->dw[q * in->nin] = 2 * (C[0] - 1);
            out->dw[q * in->nin + 1] = 2 * (C[1] - 1);
            out->dw[q * in->nin + 2] = 4 * C[2];
        }
    }
    return 0;
}

/* fields: director_ref (2) = E1, wrinkle (1) = lam1^2 - lam2^2 */
static int k_mem_fields(const void *st, const lcem_qp_data *in, double *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *e = in->eig + 4 * q;
        out[3 * q] = e[2];
        out[3 * q + 1] = e[3];
        out[3 * q + 2] = e[0] - e[1];
    }
    return 0;
}

/* w = |lap x|^2 */
static int k_lap(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *L = in->u + q * 3;
        out->w[q] = L[0] * L[0] + L[1] * L[1] + L[2] * L[2];
        if (out->dw)
            for (int c = 0; c < 3; c++) out->dw[q * 3 + c] = 2 * L[c];
    }
    return 0;
}

static int k_create(void **st, const lcem_param_value *v, lcem_error *err)
{
    (void)v;
    (void)err;
    *st = (void *)1;
    return 0;
}
static void k_destroy(void *st) { (void)st; }

static const lcem_field_spec mem_fields[] = {
    {.name = "director_ref", .ncomp = 2, .unit = "1", .doc = "E1"},
    {.name = "wrinkle", .ncomp = 1, .unit = "1", .doc = "lam1^2 - lam2^2"},
};
static const lcem_energy_ops ops_mem = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "mem", "test", NULL, 0,
                                        LCEM_IN_CBAR | LCEM_IN_EIG, 0, k_create, k_destroy, k_mem, mem_fields, 2,
                                        k_mem_fields};
static const lcem_energy_ops ops_lap = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "lap", "test", NULL, 0,
                                        LCEM_IN_LAPX, 0, k_create, k_destroy, k_lap, NULL, 0, NULL};

static int map_dome(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud;
    (void)err;
    out[0] = X[0] * (1 + 0.05 * X[1]);
    out[1] = X[1] + 0.02 * X[0] * X[0];
    out[2] = 0.1 * X[0] * (1.2 - X[0]) + 0.03 * X[1] * X[1];
    return 0;
}

enum { NX = 6, NY = 4, SUB = 2 };

static lcem_scene *make_scene(void)
{
    lcem_scene_opts o = LCEM_SCENE_OPTS_DEFAULT;
    o.size[0] = 1.2;
    o.size[1] = 0.8;
    o.cells[0] = NX;
    o.cells[1] = NY;
    o.threads = 1;
    lcem_scene *s = NULL;
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_create(&s, &o, &err) || lcem_scene_add_term(s, "mem", &ops_mem, NULL, NULL, NULL, &err) < 0 ||
        lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err) < 0 ||
        lcem_scene_set_configuration(s, map_dome, NULL, &err)) {
        fprintf(stderr, "scene: %s\n", err.msg);
        exit(1);
    }
    return s;
}

/* ---- reading files back ------------------------------------------------------------ */

static char tmpdir[512];

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    if (b) b[n] = '\0';
    fclose(f);
    *len = (size_t)n;
    return b;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Number of entries of dir whose name starts with prefix. */
static int count_prefixed(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (!strncmp(e->d_name, prefix, strlen(prefix))) n++;
    closedir(d);
    return n;
}

/* Value of attribute `name` in the tag text [tag, end): copied into out. */
static int attr(const char *tag, const char *end, const char *name, char *out, size_t size)
{
    char key[64];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *p = strstr(tag, key);
    if (!p || p >= end) return 0;
    p += strlen(key);
    const char *q = strchr(p, '"');
    if (!q || q > end || (size_t)(q - p) >= size) return 0;
    memcpy(out, p, (size_t)(q - p));
    out[q - p] = '\0';
    return 1;
}

typedef struct parsed_array {
    char type[16], name[256];
    int ncomp, section; /* 0 PointData, 1 Points, 2 Cells */
    unsigned long long offset, nbytes;
    const unsigned char *data; /* the raw values (after the byte count, or inflated) */
    unsigned char *inflated;   /* compressed files: the inflated blocks (owned) */
} parsed_array;

/* A FieldData array: its type, name, tuples and ASCII text. */
typedef struct parsed_field {
    char type[16], name[256], text[4096];
    int ntuples;
} parsed_field;

typedef struct parsed_vtu {
    char *buf;
    size_t len;
    int compressed;
    long long npoints, ncells;
    int n, nfield;
    parsed_array a[80];
    parsed_field f[200];
} parsed_vtu;

static void parsed_free(parsed_vtu *v)
{
    for (int k = 0; k < v->n; k++) free(v->a[k].inflated);
    free(v->buf);
}

/* The FieldData block of [root, app), if any. */
static void parse_fielddata(parsed_vtu *v, const char *root, const char *app)
{
    const char *p = strstr(root, "<FieldData>"), *e = p ? strstr(p, "</FieldData>") : NULL;
    if (!p) return;
    CHECK(e && e < app && e < strstr(root, "<Piece "));
    char val[64];
    while (e && (p = strstr(p, "<DataArray ")) && p < e && v->nfield < 200) {
        const char *gt = strchr(p, '>'), *close = strstr(p, "</DataArray>");
        CHECK(gt && close && close < e);
        if (!gt || !close) return;
        parsed_field *f = &v->f[v->nfield++];
        CHECK(attr(p, gt, "type", f->type, sizeof f->type));
        CHECK(attr(p, gt, "Name", f->name, sizeof f->name));
        CHECK(attr(p, gt, "NumberOfTuples", val, sizeof val));
        f->ntuples = atoi(val);
        CHECK(attr(p, gt, "format", val, sizeof val) && !strcmp(val, "ascii"));
        size_t n = (size_t)(close - gt - 1);
        CHECK(n < sizeof f->text);
        if (n >= sizeof f->text) n = sizeof f->text - 1;
        memcpy(f->text, gt + 1, n);
        f->text[n] = '\0';
        p = close;
    }
}

static const parsed_field *find_field(const parsed_vtu *v, const char *name)
{
    for (int k = 0; k < v->nfield; k++)
        if (!strcmp(v->f[k].name, name)) return &v->f[k];
    return NULL;
}

/* A String FieldData array decoded from its character codes (ending in 0). */
static void field_string(const parsed_field *f, char *out, size_t size)
{
    size_t k = 0;
    const char *p = f ? f->text : "0";
    char *q;
    for (long c; (c = strtol(p, &q, 10)) != 0 && q != p && k + 1 < size; p = q) out[k++] = (char)c;
    out[k] = '\0';
}

/* Compressed array at data0 + a->offset: the UInt64 block header, then the
 * blocks, each inflated on its own.  Returns the bytes it occupies, 0 on a
 * malformed header. */
static unsigned long long inflate_array(parsed_array *a, const unsigned char *data0, size_t avail)
{
    uint64_t head[3];
    if (avail < sizeof head) return 0;
    memcpy(head, data0 + a->offset, sizeof head);
    const uint64_t nb = head[0], bs = head[1], last = head[2];
    if (avail < 8 * (3 + nb) || (nb && bs == 0)) return 0;
    uint64_t *size = malloc(8 * (nb ? nb : 1));
    memcpy(size, data0 + a->offset + 24, 8 * nb);
    unsigned long long used = 8 * (3 + nb), raw = nb ? (nb - 1) * bs + (last ? last : bs) : 0;
    a->inflated = malloc(raw ? raw : 1);
    a->nbytes = raw;
    const unsigned char *blk = data0 + a->offset + used;
    unsigned long long out = 0;
    int ok = 1;
    for (uint64_t b = 0; b < nb && ok; b++) {
        uLongf want = (uLongf)(b + 1 == nb && last ? last : bs);
        if (used + size[b] > avail) ok = 0;
        if (ok) ok = uncompress(a->inflated + out, &want, blk, (uLong)size[b]) == Z_OK &&
                     want == (b + 1 == nb && last ? last : bs);
        out += want;
        blk += size[b];
        used += size[b];
    }
    free(size);
    CHECK(ok && out == raw);
    a->data = a->inflated;
    return ok ? used : 0;
}

static size_t type_size(const char *t)
{
    if (!strcmp(t, "Float64") || !strcmp(t, "Int64") || !strcmp(t, "UInt64")) return 8;
    if (!strcmp(t, "Int32") || !strcmp(t, "Float32")) return 4;
    if (!strcmp(t, "UInt8")) return 1;
    return 0;
}

/* Parse a VTU written by lcem_write_vtu / lcem_write_net_vtu; checks the
 * layout of the appended block (counts consistent, arrays back to back,
 * the closing tags right after the last one).  Returns 0 if well formed. */
static int parse_vtu(const char *path, parsed_vtu *v)
{
    memset(v, 0, sizeof *v);
    v->buf = slurp(path, &v->len);
    if (!v->buf) return -1;
    const char *b = v->buf;
    CHECK(!strncmp(b, "<?xml version=\"1.0\"?>\n", 22));
    const char *root = strstr(b, "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"");
    CHECK(root != NULL);
    if (!root) return -1;
    const char *rootend = strchr(root, '>');
    CHECK(rootend && strstr(root, "header_type=\"UInt64\"") != NULL && strstr(root, "header_type=\"UInt64\"") < rootend);
    const char *comp = strstr(root, " compressor=\"vtkZLibDataCompressor\"");
    v->compressed = comp && comp < rootend;
    const uint16_t one = 1;
    unsigned char lb;
    memcpy(&lb, &one, 1);
    CHECK(strstr(root, lb == 1 ? "byte_order=\"LittleEndian\"" : "byte_order=\"BigEndian\"") != NULL);
    const char *app = strstr(root, "<AppendedData encoding=\"raw\">\n_");
    CHECK(app != NULL);
    if (!app) return -1;
    const unsigned char *data0 = (const unsigned char *)app + strlen("<AppendedData encoding=\"raw\">\n_");
    const char *piece = strstr(root, "<Piece ");
    char val[256];
    CHECK(piece && attr(piece, app, "NumberOfPoints", val, sizeof val));
    v->npoints = atoll(val);
    CHECK(piece && attr(piece, app, "NumberOfCells", val, sizeof val));
    v->ncells = atoll(val);
    parse_fielddata(v, root, app);
    const char *sec_open[3] = {"<PointData>", "<Points>", "<Cells>"};
    const char *sec_close[3] = {"</PointData>", "</Points>", "</Cells>"};
    for (int s = 0; s < 3; s++) {
        const char *p = strstr(root, sec_open[s]), *e = p ? strstr(p, sec_close[s]) : NULL;
        CHECK(p && e && e < app);
        if (!p || !e) return -1;
        while ((p = strstr(p, "<DataArray ")) && p < e) {
            const char *end = strstr(p, "/>");
            parsed_array *a = &v->a[v->n++];
            a->section = s;
            CHECK(attr(p, end, "type", a->type, sizeof a->type));
            CHECK(attr(p, end, "Name", a->name, sizeof a->name));
            CHECK(attr(p, end, "NumberOfComponents", val, sizeof val));
            a->ncomp = atoi(val);
            CHECK(attr(p, end, "format", val, sizeof val) && !strcmp(val, "appended"));
            CHECK(attr(p, end, "offset", val, sizeof val));
            a->offset = strtoull(val, NULL, 10);
            p = end;
        }
    }
    /* the arrays back to back in declaration order, each with its byte count */
    unsigned long long pos = 0;
    for (int k = 0; k < v->n; k++) {
        parsed_array *a = &v->a[k];
        CHECK(a->offset == pos);
        const size_t start = (size_t)(data0 - (const unsigned char *)b);
        if (start + a->offset + 8 > v->len) return -1;
        if (v->compressed) {
            unsigned long long used = inflate_array(a, data0, v->len - start - a->offset);
            CHECK(used > 0);
            if (!used) return -1;
            pos += used;
        } else {
            memcpy(&a->nbytes, data0 + a->offset, 8);
            a->data = data0 + a->offset + 8;
            pos += 8 + a->nbytes;
        }
        long long tuples = a->section == 2 ? (!strcmp(a->name, "connectivity") ? -1 : v->ncells) : v->npoints;
        if (tuples >= 0) CHECK(a->nbytes == (unsigned long long)tuples * (unsigned long long)a->ncomp * type_size(a->type));
    }
    const char *tail = "\n  </AppendedData>\n</VTKFile>\n";
    size_t at = (size_t)(data0 - (const unsigned char *)b) + pos;
    CHECK(at + strlen(tail) == v->len);
    if (at + strlen(tail) != v->len) return -1;
    CHECK(!memcmp(b + at, tail, strlen(tail)));
    return 0;
}

static const parsed_array *find_array(const parsed_vtu *v, const char *name, int section)
{
    for (int k = 0; k < v->n; k++)
        if (v->a[k].section == section && !strcmp(v->a[k].name, name)) return &v->a[k];
    return NULL;
}

static double f64_at(const parsed_array *a, int64_t k)
{
    double d;
    memcpy(&d, a->data + 8 * k, 8);
    return d;
}

static int64_t i64_at(const parsed_array *a, int64_t k)
{
    int64_t d;
    memcpy(&d, a->data + 8 * k, 8);
    return d;
}

/* ---- tests ---------------------------------------------------------------------------- */

static void path_in(char *buf, size_t size, const char *name) { snprintf(buf, size, "%s/%s", tmpdir, name); }

/* The FieldData lcem_fielddata_scene gave the file: the scene's energies
 * to the last bit, its mesh, its terms. */
static void check_fielddata(const parsed_vtu *v, lcem_scene *s)
{
    lcem_eval_result ev;
    lcem_error err;
    CHECK(lcem_scene_evaluate(s, &ev, NULL, &err) == 0);
    const parsed_field *f = find_field(v, "energy.total[J]");
    CHECK(f && !strcmp(f->type, "Float64") && f->ntuples == 1 && strtod(f->text, NULL) == ev.total);
    f = find_field(v, "energy.mem[J]");
    CHECK(f && strtod(f->text, NULL) == ev.term[0]);
    f = find_field(v, "energy.lap[J]");
    CHECK(f && strtod(f->text, NULL) == ev.term[1]);
    CHECK(ev.term[0] > 0 && ev.term[1] > 0);
    f = find_field(v, "mesh.cells");
    CHECK(f && !strcmp(f->type, "Int64") && f->ntuples == 2);
    char str[256];
    snprintf(str, sizeof str, "%d %d", NX, NY);
    CHECK(f && !strcmp(f->text, str));
    f = find_field(v, "mesh.size[m]");
    CHECK(f && f->ntuples == 2 && !strcmp(f->text, "1.2 0.80000000000000004"));
    f = find_field(v, "term.mem.plugin");
    CHECK(f && !strcmp(f->type, "String"));
    field_string(f, str, sizeof str);
    CHECK(!strcmp(str, "mem"));
    field_string(find_field(v, "lcem.version"), str, sizeof str);
    CHECK(!strcmp(str, LCEM_VERSION_STRING));
    CHECK(find_field(v, "term.lap.enabled") && !strcmp(find_field(v, "term.lap.enabled")->text, "1"));
}

static void test_vtu(lcem_scene *s, const lcem_sample *smp, int compress)
{
    char path[600];
    path_in(path, sizeof path, compress ? "surf_z.vtu" : "surf.vtu");
    lcem_error err;
    lcem_error_clear(&err);
    lcem_vtu_meta meta = {0};
    CHECK(lcem_fielddata_scene(&meta, s, NULL, -1, &err) == 0);
    const lcem_vtu_opts vo = {.compress = compress, .meta = &meta};
    int rc = lcem_write_vtu(path, smp, &vo, &err);
    lcem_vtu_meta_free(&meta);
    CHECK(rc == 0);
    if (rc) fprintf(stderr, "  %s\n", err.msg);
    parsed_vtu v;
    CHECK(parse_vtu(path, &v) == 0);
    CHECK(v.compressed == compress);
    check_fielddata(&v, s);
    const int64_t np = smp->npoints, nc = 2 * (int64_t)(smp->nu - 1) * (smp->nv - 1);
    CHECK(v.npoints == np);
    CHECK(v.ncells == nc);
    CHECK(np == (int64_t)(NX * SUB + 1) * (NY * SUB + 1));
    /* every field, X_ref and normal, with its components (2 padded to 3) */
    CHECK(find_array(&v, "X_ref", 0) && find_array(&v, "X_ref", 0)->ncomp == 3);
    CHECK(find_array(&v, "normal", 0) && find_array(&v, "normal", 0)->ncomp == 3);
    CHECK(v.n == 2 + smp->nfields + 1 + 3);
    for (int f = 0; f < smp->nfields; f++) {
        const parsed_array *a = find_array(&v, smp->names[f], 0);
        CHECK(a != NULL);
        if (!a) {
            fprintf(stderr, "  field '%s' missing\n", smp->names[f]);
            continue;
        }
        CHECK(!strcmp(a->type, "Float64"));
        CHECK(a->ncomp == (smp->ncomp[f] == 2 ? 3 : smp->ncomp[f]));
        int bad = 0;
        for (int64_t p = 0; p < np; p++)
            for (int c = 0; c < a->ncomp; c++) {
                double want = c < smp->ncomp[f] ? smp->data[f][p * smp->ncomp[f] + c] : 0.0;
                double got = f64_at(a, p * a->ncomp + c);
                if (memcmp(&want, &got, 8)) bad++;
            }
        CHECK(bad == 0);
    }
    CHECK(lcem_sample_field(smp, "displacement") >= 0);
    CHECK(lcem_sample_field(smp, "energy_density.mem") >= 0);
    CHECK(lcem_sample_field(smp, "energy_density.lap") >= 0);
    CHECK(lcem_sample_field(smp, "mem.director_ref") >= 0);
    CHECK(lcem_sample_field(smp, "mem.wrinkle") >= 0);
    /* points are the deformed surface, X_ref the reference points, bit for bit */
    const parsed_array *P = find_array(&v, "Points", 1), *X = find_array(&v, "X_ref", 0);
    CHECK(P && P->ncomp == 3 && !strcmp(P->type, "Float64"));
    int badp = 0, badx = 0;
    for (int64_t p = 0; P && X && p < np; p++)
        for (int c = 0; c < 3; c++) {
            if (f64_at(P, 3 * p + c) != smp->x[3 * p + c]) badp++;
            if (f64_at(X, 3 * p + c) != (c < 2 ? smp->X[2 * p + c] : 0.0)) badx++;
        }
    CHECK(badp == 0);
    CHECK(badx == 0);
    /* the surface is the map: x(X) of the corner points (the quasi-interpolant
     * is exact for cubics, the spline reproduces them) */
    double want[3];
    map_dome(NULL, smp->X + 2 * (np - 1), want, NULL);
    for (int c = 0; c < 3; c++) CHECK_ABS(smp->x[3 * (np - 1) + c], want[c], 1e-12);
    /* cells: triangles of valid points, offsets 3, 6, ..., type 5 */
    const parsed_array *C = find_array(&v, "connectivity", 2), *O = find_array(&v, "offsets", 2),
                       *T = find_array(&v, "types", 2);
    CHECK(C && O && T);
    if (C && O && T) {
        CHECK(C->nbytes == (unsigned long long)(3 * nc * 8));
        int bad = 0;
        for (int64_t k = 0; k < 3 * nc; k++)
            if (i64_at(C, k) < 0 || i64_at(C, k) >= np) bad++;
        for (int64_t k = 0; k < nc; k++) {
            if (i64_at(O, k) != 3 * (k + 1)) bad++;
            if (T->data[k] != 5) bad++;
        }
        CHECK(bad == 0);
        /* the first square: (0,0) (1,0) (1,1) and (0,0) (1,1) (0,1) */
        int64_t nu = smp->nu;
        CHECK(i64_at(C, 0) == 0 && i64_at(C, 1) == 1 && i64_at(C, 2) == nu + 1);
        CHECK(i64_at(C, 3) == 0 && i64_at(C, 4) == nu + 1 && i64_at(C, 5) == nu);
        /* triangles counter-clockwise in the reference plane */
        int cw = 0;
        for (int64_t t = 0; t < nc; t++) {
            const double *a = smp->X + 2 * i64_at(C, 3 * t), *b = smp->X + 2 * i64_at(C, 3 * t + 1),
                         *c = smp->X + 2 * i64_at(C, 3 * t + 2);
            if ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= 0) cw++;
        }
        CHECK(cw == 0);
    }
    CHECK(strstr(v.buf, "<!-- energy_density.mem: J/m^2 -->") != NULL);
    CHECK(count_prefixed(tmpdir, compress ? ".surf_z.vtu.tmp." : ".surf.vtu.tmp.") == 0);
    parsed_free(&v);
}

static void test_net(lcem_scene *s, int compress)
{
    char path[600];
    path_in(path, sizeof path, compress ? "net_z.vtu" : "net.vtu");
    lcem_error err;
    lcem_error_clear(&err);
    lcem_vtu_meta meta = {0};
    CHECK(lcem_fielddata_scene(&meta, s, NULL, -1, &err) == 0);
    const lcem_vtu_opts vo = {.compress = compress, .meta = &meta};
    int rc = lcem_write_net_vtu(path, s, &vo, &err);
    lcem_vtu_meta_free(&meta);
    CHECK(rc == 0);
    if (rc) fprintf(stderr, "  %s\n", err.msg);
    parsed_vtu v;
    CHECK(parse_vtu(path, &v) == 0);
    CHECK(v.compressed == compress);
    check_fielddata(&v, s);
    const lcem_mesh *m = lcem_scene_mesh(s);
    CHECK(v.npoints == (long long)(NX + 3) * (NY + 3));
    CHECK(v.npoints == lcem_scene_ncontrol(s));
    CHECK(v.ncells == (long long)(NX + 2) * (NY + 2) - 2);
    const char *names[] = {"ghost", "used", "index", "X_ref", "displacement"};
    for (int k = 0; k < 5; k++) CHECK(find_array(&v, names[k], 0) != NULL);
    const parsed_array *g = find_array(&v, "ghost", 0), *u = find_array(&v, "used", 0),
                       *ix = find_array(&v, "index", 0), *P = find_array(&v, "Points", 1),
                       *C = find_array(&v, "connectivity", 2), *T = find_array(&v, "types", 2);
    CHECK(g && u && ix && P && C && T);
    if (g && u && ix && P && C && T) {
        CHECK(!strcmp(g->type, "UInt8") && !strcmp(ix->type, "Int32") && ix->ncomp == 2);
        int nghost = 0, nunused = 0, badij = 0, badx = 0;
        const double *x = lcem_scene_x(s);
        for (int64_t n = 0; n < v.npoints; n++) {
            nghost += g->data[n];
            nunused += !u->data[n];
            int32_t ij[2];
            memcpy(ij, ix->data + 8 * n, 8);
            if (lcem_mesh_node(m, ij[0], ij[1]) != n) badij++;
            if (g->data[n] != !lcem_mesh_is_physical(m, ij[0], ij[1])) badij++;
            for (int c = 0; c < 3; c++)
                if (f64_at(P, 3 * n + c) != x[3 * n + c]) badx++;
        }
        CHECK(nghost == (NX + 3) * (NY + 3) - (NX + 1) * (NY + 1));
        CHECK(nunused == 2);
        CHECK(badij == 0);
        CHECK(badx == 0);
        CHECK(C->nbytes == (unsigned long long)(4 * v.ncells * 8));
        int badt = 0;
        for (long long k = 0; k < v.ncells; k++) badt += T->data[k] != 9;
        CHECK(badt == 0);
        /* no quad uses an unused ghost corner */
        int badq = 0;
        for (long long k = 0; k < 4 * v.ncells; k++) badq += !u->data[i64_at(C, k)];
        CHECK(badq == 0);
    }
    parsed_free(&v);
}

static void test_pvd(void)
{
    char path[600];
    path_in(path, sizeof path, "run.pvd");
    const char *files[] = {"stage1.vtu", "stage 2 & <x>.vtu"};
    const double times[] = {0.5, 2};
    lcem_error err;
    lcem_error_clear(&err);
    CHECK(lcem_write_pvd(path, files, times, NULL, 2, &err) == 0);
    size_t len;
    char *b = slurp(path, &len);
    CHECK(b != NULL);
    if (b) {
        CHECK(strstr(b, "<VTKFile type=\"Collection\" version=\"0.1\"") != NULL);
        CHECK(strstr(b, "<DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"stage1.vtu\"/>") != NULL);
        CHECK(strstr(b, "<DataSet timestep=\"2\" group=\"\" part=\"0\" file=\"stage 2 &amp; &lt;x&gt;.vtu\"/>") != NULL);
        CHECK(strstr(b, "</Collection>\n</VTKFile>\n") != NULL);
        free(b);
    }
    /* default times 0, 1, ... */
    CHECK(lcem_write_pvd(path, files, NULL, NULL, 2, &err) == 0);
    b = slurp(path, &len);
    CHECK(b && strstr(b, "timestep=\"1\" group=\"\" part=\"0\" file=\"stage 2") != NULL);
    free(b);
    /* a surface and its net: one time, two parts */
    const double same[] = {0, 0};
    const int parts[] = {0, 1};
    CHECK(lcem_write_pvd(path, files, same, parts, 2, &err) == 0);
    b = slurp(path, &len);
    CHECK(b && strstr(b, "<DataSet timestep=\"0\" group=\"\" part=\"1\" file=\"stage 2") != NULL);
    free(b);
    /* bad input: nothing written, the previous file is kept */
    const double nan_t[] = {0, NAN};
    CHECK(lcem_write_pvd(path, files, nan_t, NULL, 2, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, path) != NULL);
    CHECK(lcem_write_pvd(path, files, times, NULL, 0, &err) == LCEM_ERR_INVALID);
    /* two datasets at one time and part: ParaView would show one of them */
    CHECK(lcem_write_pvd(path, files, same, NULL, 2, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, "both time 0, part 0") != NULL);
    const int neg[] = {0, -1};
    CHECK(lcem_write_pvd(path, files, times, neg, 2, &err) == LCEM_ERR_INVALID);
    b = slurp(path, &len);
    CHECK(b && strstr(b, "part=\"1\"") != NULL);
    free(b);
}

/* Arrays over many zlib blocks, some ending exactly on a block boundary
 * (the header's last-block size 0): the compressed file inflates to the
 * raw file's bytes, array by array. */
static void test_blocks(void)
{
    enum { N = 128 }; /* 16384 points: a scalar Float64 field is exactly 2 blocks */
    lcem_sample p;
    memset(&p, 0, sizeof p);
    p.nu = p.nv = N;
    p.npoints = N * N;
    p.X = malloc(sizeof(double) * 2 * N * N);
    p.x = malloc(sizeof(double) * 3 * N * N);
    p.normal = malloc(sizeof(double) * 3 * N * N);
    p.nfields = 2;
    snprintf(p.names[0], sizeof p.names[0], "scalar");
    snprintf(p.names[1], sizeof p.names[1], "vector");
    p.ncomp[0] = 1;
    p.ncomp[1] = 3;
    p.data[0] = malloc(sizeof(double) * N * N);
    p.data[1] = malloc(sizeof(double) * 3 * N * N);
    unsigned st = 7;
    for (int64_t k = 0; k < N * N; k++) {
        p.X[2 * k] = (double)(k % N) / N;
        p.X[2 * k + 1] = (double)(k / N) / N;
        for (int c = 0; c < 3; c++) {
            st = st * 1103515245u + 12345u;
            p.x[3 * k + c] = p.X[2 * k + (c % 2)] + 1e-3 * (st >> 8) / 16777216.0;
            p.normal[3 * k + c] = c == 2;
            p.data[1][3 * k + c] = sin(0.01 * (double)k + c);
        }
        p.data[0][k] = (double)(st >> 4);
    }
    char raw[600], z[600];
    path_in(raw, sizeof raw, "blocks.vtu");
    path_in(z, sizeof z, "blocks_z.vtu");
    lcem_error err;
    const lcem_vtu_opts ro = {.compress = 0}, zo = {.compress = 1};
    CHECK(lcem_write_vtu(raw, &p, &ro, &err) == 0);
    CHECK(lcem_write_vtu(z, &p, &zo, &err) == 0);
    parsed_vtu a, b;
    CHECK(parse_vtu(raw, &a) == 0 && parse_vtu(z, &b) == 0);
    CHECK(!a.compressed && b.compressed && a.n == b.n);
    int same = a.n == b.n, exact = 0;
    for (int k = 0; k < a.n && k < b.n; k++) {
        same &= a.a[k].nbytes == b.a[k].nbytes && !memcmp(a.a[k].data, b.a[k].data, a.a[k].nbytes);
        exact += a.a[k].nbytes % LCEM_VTU_BLOCK == 0 && a.a[k].nbytes > LCEM_VTU_BLOCK;
    }
    CHECK(same);
    CHECK(exact >= 3); /* scalar, vector, X_ref ... end on a block boundary */
    CHECK(b.len < a.len);
    parsed_free(&a);
    parsed_free(&b);
    lcem_sample_free(&p);
}

/* Count lines; checks the grid structure: header, then nv blocks of nu rows
 * each followed by one blank line. */
static void test_csv(const lcem_sample *smp)
{
    char path[600];
    path_in(path, sizeof path, "surf.csv");
    lcem_error err;
    lcem_error_clear(&err);
    int rc = lcem_write_sample_csv(path, smp, &err);
    CHECK(rc == 0);
    if (rc) fprintf(stderr, "  %s\n", err.msg);
    size_t len;
    char *b = slurp(path, &len);
    CHECK(b != NULL);
    if (!b) return;
    CHECK(len > 0 && b[len - 1] == '\n');
    /* header */
    char *nl = strchr(b, '\n');
    CHECK(nl != NULL);
    if (!nl) return;
    *nl = '\0';
    /* every column with its unit: none for the dimensionless director and wrinkle */
    const char *want = "X1[m],X2[m],x[m],y[m],z[m],displacement_1[m],displacement_2[m],displacement_3[m],"
                       "energy_density.mem[J/m^2],mem.director_ref_1,mem.director_ref_2,mem.wrinkle,"
                       "energy_density.lap[J/m^2]";
    int ncol = 5;
    for (int f = 0; f < smp->nfields; f++) ncol += smp->ncomp[f];
    CHECK(ncol == 13);
    CHECK(!strcmp(b, want));
    if (strcmp(b, want)) fprintf(stderr, "  header '%s'\n  wanted '%s'\n", b, want);
    /* body */
    long rows = 0, blanks = 0, bad_structure = 0, bad_cols = 0, bad_vals = 0, in_row = 0;
    char *p = nl + 1;
    while (*p) {
        char *e = strchr(p, '\n');
        if (!e) {
            bad_structure++;
            break;
        }
        *e = '\0';
        if (!*p) {
            blanks++;
            if (in_row != smp->nu) bad_structure++;
            in_row = 0;
        } else {
            int commas = 0;
            for (char *q = p; *q; q++) commas += *q == ',';
            if (commas != ncol - 1) bad_cols++;
            /* X1, X2, x, y, z and the first field read back to 12 digits */
            char *q = p;
            double v[6];
            for (int k = 0; k < 6; k++) {
                v[k] = strtod(q, &q);
                if (*q == ',') q++;
            }
            const int64_t pt = rows;
            double ref[6] = {smp->X[2 * pt], smp->X[2 * pt + 1], smp->x[3 * pt], smp->x[3 * pt + 1], smp->x[3 * pt + 2],
                             smp->data[0][pt * smp->ncomp[0]]};
            for (int k = 0; k < 6; k++)
                if (!(fabs(v[k] - ref[k]) <= 1e-11 * fmax(1e-300, fabs(ref[k])))) bad_vals++;
            rows++;
            in_row++;
        }
        p = e + 1;
    }
    CHECK(rows == smp->npoints);
    CHECK(blanks == smp->nv);
    CHECK(in_row == 0); /* the file ends with a row's blank line */
    CHECK(bad_structure == 0);
    CHECK(bad_cols == 0);
    CHECK(bad_vals == 0);
    free(b);
}

/* A hand-made sample with awkward field names. */
static void synthetic(lcem_sample *p, const char *name)
{
    memset(p, 0, sizeof *p);
    p->nu = p->nv = 2;
    p->npoints = 4;
    p->X = calloc(8, sizeof(double));
    p->x = calloc(12, sizeof(double));
    p->normal = calloc(12, sizeof(double));
    p->nfields = 1;
    snprintf(p->names[0], sizeof p->names[0], "%s", name);
    p->ncomp[0] = 1;
    p->data[0] = calloc(4, sizeof(double));
    for (int k = 0; k < 4; k++) {
        p->X[2 * k] = p->x[3 * k] = k % 2;
        p->X[2 * k + 1] = p->x[3 * k + 1] = k / 2;
        p->normal[3 * k + 2] = 1;
        p->data[0][k] = k == 3 ? INFINITY : k;
    }
}

static void test_names(void)
{
    char path[600];
    lcem_error err;
    lcem_sample p;
    synthetic(&p, "a\"<&>'b");
    path_in(path, sizeof path, "names.vtu");
    CHECK(lcem_write_vtu(path, &p, NULL, &err) == 0);
    parsed_vtu v;
    CHECK(parse_vtu(path, &v) == 0);
    CHECK(v.compressed); /* the default */
    CHECK(find_array(&v, "a&quot;&lt;&amp;&gt;&apos;b", 0) != NULL);
    const parsed_array *a = find_array(&v, "a&quot;&lt;&amp;&gt;&apos;b", 0);
    CHECK(a && isinf(f64_at(a, 3)));
    parsed_free(&v);
    /* FieldData: escaped names, non-ASCII and non-finite values in words */
    lcem_vtu_meta meta = {0};
    const double inf = INFINITY, two[2] = {1.5, -2};
    const long long big = 1LL << 40;
    lcem_vtu_meta_real(&meta, "e<&>", "N m", 1, &inf);
    lcem_vtu_meta_real(&meta, "pair", "m", 2, two);
    lcem_vtu_meta_int(&meta, "count", 1, &big);
    lcem_vtu_meta_string(&meta, "text", "a\"b \xc3\xa9");
    const lcem_vtu_opts vo = {.compress = 0, .meta = &meta};
    CHECK(lcem_write_vtu(path, &p, &vo, &err) == 0);
    lcem_vtu_meta_free(&meta);
    CHECK(parse_vtu(path, &v) == 0);
    const parsed_field *f = find_field(&v, "e&lt;&amp;&gt;[N.m]");
    char str[64];
    field_string(f, str, sizeof str);
    CHECK(f && !strcmp(f->type, "String") && !strcmp(str, "inf"));
    CHECK(find_field(&v, "pair[m]") && !strcmp(find_field(&v, "pair[m]")->text, "1.5 -2"));
    CHECK(find_field(&v, "count") && !strcmp(find_field(&v, "count")->text, "1099511627776"));
    field_string(find_field(&v, "text"), str, sizeof str);
    CHECK(!strcmp(str, "a\"b ??"));
    parsed_free(&v);
    /* a name that would break the CSV: refused before anything is written */
    path_in(path, sizeof path, "names.csv");
    CHECK(lcem_write_sample_csv(path, &p, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, path) != NULL && strstr(err.msg, "a\"<&>'b") != NULL);
    CHECK(!exists(path));
    lcem_sample_free(&p);
    synthetic(&p, "ok");
    CHECK(lcem_write_sample_csv(path, &p, &err) == 0);
    size_t len;
    char *b = slurp(path, &len);
    CHECK(b && !strcmp(b, "X1[m],X2[m],x[m],y[m],z[m],ok\n0,0,0,0,0,0\n1,0,1,0,0,1\n\n0,1,0,1,0,2\n1,1,1,1,0,inf\n\n"));
    free(b);
    /* a unit with a space is written with '.', one with a comma is refused */
    snprintf(p.units[0], sizeof p.units[0], "N m");
    CHECK(lcem_write_sample_csv(path, &p, &err) == 0);
    b = slurp(path, &len);
    const char *head = "X1[m],X2[m],x[m],y[m],z[m],ok[N.m]\n";
    CHECK(b && !strncmp(b, head, strlen(head)));
    free(b);
    snprintf(p.units[0], sizeof p.units[0], "N,m");
    CHECK(lcem_write_sample_csv(path, &p, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, "unit 'N,m' of field 'ok'") != NULL);
    lcem_sample_free(&p);
}

typedef int (*write_fn)(const char *path, void *ctx, lcem_error *err);
static const lcem_sample *g_smp;
static lcem_scene *g_scene;
static int w_vtu(const char *path, void *c, lcem_error *err) { (void)c; return lcem_write_vtu(path, g_smp, NULL, err); }
static int w_net(const char *path, void *c, lcem_error *err) { (void)c; return lcem_write_net_vtu(path, g_scene, NULL, err); }
static int w_csv(const char *path, void *c, lcem_error *err) { (void)c; return lcem_write_sample_csv(path, g_smp, err); }
static int w_pvd(const char *path, void *c, lcem_error *err)
{
    (void)c;
    const char *f[] = {"a.vtu"};
    return lcem_write_pvd(path, f, NULL, NULL, 1, err);
}

/* The path rules of outfile.h for every writer: a missing directory is
 * created; a "directory" that is a file, a target that is a directory or a
 * device are refused before anything is written; a symlink is written
 * through (the link stays a link); no temporary is ever left behind. */
static void test_unwritable(void)
{
    char dir[600];
    path_in(dir, sizeof dir, "unwritable");
    CHECK(mkdir(dir, 0700) == 0);
    struct {
        const char *name;
        write_fn fn;
    } w[] = {{"VTU", w_vtu}, {"net", w_net}, {"CSV", w_csv}, {"PVD", w_pvd}};
    char plain[700], isdir[700], path[800], link[700], real[700];
    snprintf(plain, sizeof plain, "%s/plain_file", dir);
    FILE *f = fopen(plain, "w");
    fputs("x\n", f);
    fclose(f);
    snprintf(isdir, sizeof isdir, "%s/a_directory", dir);
    mkdir(isdir, 0755);
    snprintf(real, sizeof real, "%s/real_target", dir);
    snprintf(link, sizeof link, "%s/the_link", dir);
    for (size_t k = 0; k < sizeof w / sizeof w[0]; k++) {
        lcem_error err;
        /* missing directories are created */
        snprintf(path, sizeof path, "%s/no/such/dir/out.x", dir);
        lcem_error_clear(&err);
        int rc = w[k].fn(path, NULL, &err);
        CHECK(rc == 0);
        struct stat st;
        CHECK(stat(path, &st) == 0 && S_ISREG(st.st_mode));
        if (rc) fprintf(stderr, "  %s: '%s'\n", w[k].name, err.msg);
        unlink(path);
        /* parent is a regular file */
        snprintf(path, sizeof path, "%s/out.x", plain);
        lcem_error_clear(&err);
        CHECK(w[k].fn(path, NULL, &err) == LCEM_ERR_IO);
        CHECK(strstr(err.msg, plain) != NULL && strstr(err.msg, "not a directory") != NULL);
        /* the target is a directory: refused, the directory untouched */
        lcem_error_clear(&err);
        CHECK(w[k].fn(isdir, NULL, &err) == LCEM_ERR_IO);
        CHECK(strstr(err.msg, isdir) != NULL && strstr(err.msg, "a directory") != NULL);
        if (k == 0) fprintf(stderr, "  e.g. %s\n", err.msg);
        CHECK(stat(isdir, &st) == 0 && S_ISDIR(st.st_mode));
        CHECK(count_prefixed(dir, ".a_directory.tmp.") == 0);
        /* a device node: refused, never replaced */
        lcem_error_clear(&err);
        CHECK(w[k].fn("/dev/null", NULL, &err) == LCEM_ERR_IO);
        CHECK(strstr(err.msg, "character device") != NULL);
        CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode));
        /* a symlink to a regular file is written through */
        f = fopen(real, "w");
        fputs("old\n", f);
        fclose(f);
        unlink(link);
        CHECK(symlink("real_target", link) == 0);
        lcem_error_clear(&err);
        CHECK(w[k].fn(link, NULL, &err) == 0);
        CHECK(lstat(link, &st) == 0 && S_ISLNK(st.st_mode));
        CHECK(stat(real, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 4);
        /* a dangling symlink is refused */
        unlink(real);
        lcem_error_clear(&err);
        CHECK(w[k].fn(link, NULL, &err) == LCEM_ERR_IO);
        CHECK(strstr(err.msg, link) != NULL);
        unlink(link);
        /* empty file name */
        lcem_error_clear(&err);
        CHECK(w[k].fn("", NULL, &err) < 0);
        CHECK(err.msg[0] != '\0');
    }
    /* a temporary of a dead process (a SIGKILLed run) is removed by the next
     * write of the same file; one of a live process is kept */
    {
        char stale[800], live[800], target[700];
        snprintf(target, sizeof target, "%s/res.csv", dir);
        snprintf(stale, sizeof stale, "%s/.res.csv.tmp.%d.AbCdEf", dir, 999999999);
        snprintf(live, sizeof live, "%s/.res.csv.tmp.%d.AbCdEf", dir, 1);
        fclose(fopen(stale, "w"));
        fclose(fopen(live, "w"));
        lcem_error err;
        lcem_error_clear(&err);
        CHECK(w_csv(target, NULL, &err) == 0);
        struct stat st;
        CHECK(stat(stale, &st) != 0);
        CHECK(stat(live, &st) == 0);
        unlink(live);
        unlink(target);
    }
    CHECK(count_prefixed(dir, ".") == 2); /* only "." and "..": no temporary left */
    char cmd[800];
    snprintf(cmd, sizeof cmd, "rm -rf '%s/no'", dir);
    CHECK(system(cmd) == 0);
    rmdir(isdir);
    unlink(plain);
    CHECK(rmdir(dir) == 0);
}

/* A live file with a head (the history CSV) appears under its name only
 * with the head in it, replacing an older file atomically, and keeps every
 * complete line written after it; abort removes it. */
static void test_live(void)
{
    char path[700];
    snprintf(path, sizeof path, "%s/live.csv", tmpdir);
    FILE *f = fopen(path, "w");
    fputs("an older run's rows\n1\n2\n", f);
    fclose(f);
    lcem_outfile o;
    lcem_error err;
    lcem_error_clear(&err);
    CHECK(lcem_outfile_open_live(&o, path, "history", "a,b\n", &err) == 0);
    char buf[64] = {0};
    f = fopen(path, "r");
    CHECK(f && fread(buf, 1, sizeof buf - 1, f) == 4);
    if (f) fclose(f);
    CHECK(strcmp(buf, "a,b\n") == 0);
    CHECK(count_prefixed(tmpdir, ".live.csv.tmp.") == 0);
    fputs("1,2\n", o.f);
    memset(buf, 0, sizeof buf);
    f = fopen(path, "r");
    CHECK(f && fread(buf, 1, sizeof buf - 1, f) == 8); /* line-buffered: the row is there before commit */
    if (f) fclose(f);
    CHECK(strcmp(buf, "a,b\n1,2\n") == 0);
    CHECK(lcem_outfile_commit(&o, &err) == 0);
    struct stat st;
    CHECK(stat(path, &st) == 0 && st.st_size == 8);
    /* abort removes the live file; a missing directory is created */
    snprintf(path, sizeof path, "%s/live_dir/h.csv", tmpdir);
    CHECK(lcem_outfile_open_live(&o, path, "history", "x\n", &err) == 0);
    CHECK(stat(path, &st) == 0 && st.st_size == 2);
    lcem_outfile_abort(&o);
    CHECK(stat(path, &st) != 0);
    char dir[720];
    snprintf(dir, sizeof dir, "%s/live_dir", tmpdir);
    CHECK(rmdir(dir) == 0);
}

static void cleanup(void)
{
    DIR *d = opendir(tmpdir);
    if (!d) return;
    struct dirent *e;
    char p[1024];
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        snprintf(p, sizeof p, "%s/%s", tmpdir, e->d_name);
        unlink(p);
    }
    closedir(d);
    rmdir(tmpdir);
}

int main(void)
{
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/lcem_writers_XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 1;
    }
    lcem_scene *s = make_scene();
    lcem_sample smp;
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_sample(s, SUB, &smp, &err)) {
        fprintf(stderr, "sample: %s\n", err.msg);
        return 1;
    }
    g_smp = &smp;
    g_scene = s;
    test_vtu(s, &smp, 0);
    test_vtu(s, &smp, 1);
    test_net(s, 0);
    test_net(s, 1);
    test_blocks();
    test_pvd();
    test_csv(&smp);
    test_names();
    test_unwritable();
    test_live();
    cleanup();
    lcem_sample_free(&smp);
    lcem_scene_destroy(&s);
    return test_summary("test_writers");
}
