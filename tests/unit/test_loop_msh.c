/* tests/unit/test_loop_msh.c - the gmsh MSH 4.1 reader without gmsh: small
 * ASCII and binary files written here, read back (groups, entities, tags,
 * unused nodes dropped, boundary tags, a clockwise mesh reversed), and one
 * clean error with file:line (or byte) and the offending value for every
 * kind of bad file. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fem/loop/loop.h"
#include "fem/loop/msh.h"
#include "test_util.h"

static char dir[256];

static const char *write_file(const char *name, const void *data, size_t n)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (f) {
        fwrite(data, 1, n, f);
        fclose(f);
    }
    return path;
}

/* A unit square: 5 nodes (node 9 at the centre, 10 unused), 4 triangles
 * around the centre, 4 boundary lines on curves 1..4 in two physical
 * groups, and a physical point. */
static const char *square =
    "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
    "$PhysicalNames\n3\n1 10 \"left edge\"\n1 11 \"rest\"\n2 20 \"sheet\"\n$EndPhysicalNames\n"
    "$Entities\n1 4 1 0\n"
    "1 0 0 0 0\n"
    "1 0 0 0 1 0 0 1 11 2 1 -2\n2 1 0 0 1 1 0 1 11 2 2 -3\n3 0 1 0 1 1 0 1 11 2 3 -4\n4 0 0 0 0 1 0 1 10 2 4 -1\n"
    "1 0 0 0 1 1 0 1 20 4 1 2 3 4\n$EndEntities\n"
    "$Nodes\n3 6 1 10\n"
    "0 1 0 1\n10\n5 5 0\n"
    "1 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
    "2 1 1 1\n9\n0.5 0.5 0 0.5 0.5\n$EndNodes\n"
    "$Elements\n6 9 1 30\n"
    "1 1 1 1\n11 1 2\n1 2 1 1\n12 2 3\n1 3 1 1\n13 3 4\n1 4 1 1\n14 4 1\n"
    "2 1 2 4\n21 1 2 9\n22 2 3 9\n23 3 4 9\n24 4 1 9\n"
    "0 1 15 1\n30 1\n$EndElements\n"
    "$NodeData\n1\n\"junk\"\n$EndNodeData\n";

static void test_square(void)
{
    lcem_msh m;
    lcem_error err = {0};
    const char *path = write_file("square.msh", square, strlen(square));
    CHECK(lcem_msh_read(path, &m, &err) == 0);
    if (err.code) fprintf(stderr, "%s\n", err.msg);
    CHECK(m.nv == 5 && m.nt == 4 && m.nline == 4 && m.npoint == 1 && !m.binary);
    CHECK(m.ngroups == 3 && m.nentities == 6);
    int g = lcem_msh_group_find(&m, "left edge", 1);
    CHECK(g == 0 && m.groups[g].tag == 10);
    CHECK(lcem_msh_group_find(&m, "sheet", 2) == 2 && lcem_msh_group_find(&m, "sheet", 1) == -1);
    CHECK(lcem_msh_entity_in(&m, 1, 4, 10) && !lcem_msh_entity_in(&m, 1, 3, 10) && lcem_msh_entity_in(&m, 1, 3, 11));
    /* node 10 is unused and dropped; the centre (tag 9) is vertex 4 */
    CHECK(m.vtag[4] == 9 && m.xyz[3 * 4] == 0.5 && m.vline[4] == 35);
    CHECK(m.ttag[2] == 23 && m.tline[2] == 50 && m.tentity[2] == 1);
    CHECK(m.point[0] == 0);
    lcem_trimesh *t = NULL;
    int *bt = NULL;
    CHECK(lcem_msh_trimesh(&m, &t, &bt, &err) == 0);
    if (t) {
        CHECK(t->nloops == 1 && t->valence[4] == 4);
        int seen[5] = {0};
        for (int h = 0; h < 3 * t->nt; h++) {
            if (t->twin[h] >= 0) {
                CHECK(bt[h] == -1);
                continue;
            }
            CHECK(bt[h] >= 1 && bt[h] <= 4);
            seen[bt[h]]++;
            /* curve k runs from node k to node k % 4 + 1 */
            long a = m.vtag[t->tri[h]], b = m.vtag[lcem_trimesh_he_to(t, h)];
            CHECK((a == bt[h] && b == bt[h] % 4 + 1) || (b == bt[h] && a == bt[h] % 4 + 1));
        }
        for (int k = 1; k <= 4; k++) CHECK(seen[k] == 1);
        /* the net accepts the tags */
        lcem_loop_net *n = NULL;
        CHECK(lcem_loop_net_create(t, bt, &n, &err) == 0);
        if (n) CHECK(n->nelem == 4 && n->nev == 4); /* four corners of 1 triangle, centre valence 4 */
        lcem_loop_net_destroy(&n);
    }
    free(bt);
    lcem_trimesh_destroy(&t);
    lcem_msh_free(&m);
    CHECK(m.xyz == NULL && m.nv == 0);

    /* clockwise triangles: accepted, reversed */
    char *cw = strdup(square);
    char *p = strstr(cw, "21 1 2 9\n22 2 3 9\n23 3 4 9\n24 4 1 9\n");
    memcpy(p, "21 2 1 9\n22 3 2 9\n23 4 3 9\n24 1 4 9\n", 36);
    path = write_file("cw.msh", cw, strlen(cw));
    free(cw);
    CHECK(lcem_msh_read(path, &m, &err) == 0);
    CHECK(lcem_msh_trimesh(&m, &t, &bt, &err) == 0);
    if (t) {
        CHECK(t->flipped);
        int nb = 0;
        for (int h = 0; h < 3 * t->nt; h++) nb += t->twin[h] < 0 && bt[h] >= 1;
        CHECK(nb == 4);
    }
    free(bt);
    lcem_trimesh_destroy(&t);
    lcem_msh_free(&m);
}

/* binary version of the square's nodes and triangles (no entities, no names) */
typedef struct bbuf {
    unsigned char *p;
    size_t n;
} bbuf;
static void put(bbuf *b, const void *p, size_t sz) { memcpy(b->p + b->n, p, sz), b->n += sz; }
static void str(bbuf *b, const char *s) { put(b, s, strlen(s)); }
static void sz(bbuf *b, uint64_t v) { put(b, &v, 8); }
static void i32(bbuf *b, int32_t v) { put(b, &v, 4); }
static void dbl(bbuf *b, double v) { put(b, &v, 8); }

static size_t binary_square(unsigned char *buf, int truncate)
{
    bbuf b = {buf, 0};
    str(&b, "$MeshFormat\n4.1 1 8\n");
    i32(&b, 1);
    str(&b, "\n$EndMeshFormat\n$Nodes\n");
    sz(&b, 1), sz(&b, 5), sz(&b, 1), sz(&b, 9);
    i32(&b, 2), i32(&b, 1), i32(&b, 0), sz(&b, 5);
    const long tags[5] = {1, 2, 3, 4, 9};
    const double xy[5][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}};
    for (int k = 0; k < 5; k++) sz(&b, (uint64_t)tags[k]);
    for (int k = 0; k < 5; k++) dbl(&b, xy[k][0]), dbl(&b, xy[k][1]), dbl(&b, 0);
    str(&b, "\n$EndNodes\n$Elements\n");
    sz(&b, 1), sz(&b, 4), sz(&b, 21), sz(&b, 24);
    i32(&b, 2), i32(&b, 1), i32(&b, 2), sz(&b, 4);
    for (int k = 0; k < 4; k++) sz(&b, 21 + k), sz(&b, k + 1), sz(&b, (k + 1) % 4 + 1), sz(&b, 9);
    if (truncate) return b.n - 12;
    str(&b, "\n$EndElements\n");
    return b.n;
}

static void test_binary(void)
{
    unsigned char buf[2048];
    size_t n = binary_square(buf, 0);
    lcem_msh m;
    lcem_error err = {0};
    const char *path = write_file("bin.msh", buf, n);
    CHECK(lcem_msh_read(path, &m, &err) == 0);
    if (err.code) fprintf(stderr, "%s\n", err.msg);
    CHECK(m.binary && m.nv == 5 && m.nt == 4 && m.xyz[3 * 4 + 1] == 0.5 && m.tri[3 * 3 + 1] == 0);
    lcem_msh_free(&m);
    n = binary_square(buf, 1);
    path = write_file("bintrunc.msh", buf, n);
    CHECK(lcem_msh_read(path, &m, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, "bintrunc.msh: byte ") && strstr(err.msg, "end of file in binary data"));
}

/* a copy of the square with `from` replaced by `to`; expect the error */
static void bad(int line, const char *name, const char *from, const char *to, const char *want1, const char *want2)
{
    char *s = malloc(strlen(square) + strlen(to) + 1);
    const char *p = strstr(square, from);
    CHECK(p != NULL);
    if (!p) return;
    size_t k = (size_t)(p - square);
    memcpy(s, square, k);
    strcpy(s + k, to);
    strcat(s, p + strlen(from));
    const char *path = write_file(name, s, strlen(s));
    free(s);
    lcem_msh m;
    lcem_error err = {0};
    int rc = lcem_msh_read(path, &m, &err);
    if (!rc) {
        lcem_trimesh *t = NULL;
        int *bt = NULL;
        rc = lcem_msh_trimesh(&m, &t, &bt, &err);
        lcem_trimesh_destroy(&t);
        free(bt);
        lcem_msh_free(&m);
    }
    CHECK(rc != 0);
    if (!strstr(err.msg, want1) || (want2 && !strstr(err.msg, want2))) {
        fprintf(stderr, "test_loop_msh.c:%d: message \"%s\" lacks \"%s\" / \"%s\"\n", line, err.msg, want1,
                want2 ? want2 : "");
        CHECK(0);
    }
}
#define BAD(name, from, to, w1, w2) bad(__LINE__, name, from, to, w1, w2)

static void test_bad(void)
{
    lcem_msh m;
    lcem_error err;
    char path[512];
    snprintf(path, sizeof path, "%s/missing.msh", dir);
    CHECK(lcem_msh_read(path, &m, &err) == LCEM_ERR_IO && strstr(err.msg, "missing.msh: cannot open"));
    write_file("empty.msh", "", 0);
    snprintf(path, sizeof path, "%s/empty.msh", dir);
    CHECK(lcem_msh_read(path, &m, &err) == LCEM_ERR_INVALID && strstr(err.msg, "empty file"));

    BAD("v22.msh", "4.1 0 8", "2.2 0 8", "v22.msh:2: MSH format version 2.2 is not supported", NULL);
    BAD("v40.msh", "4.1 0 8", "4.0 0 8", "v40.msh:2:", "version 4.0");
    BAD("ft.msh", "4.1 0 8", "4.1 2 8", "ft.msh:2: file-type 2", NULL);
    BAD("ds.msh", "4.1 0 8", "4.1 0 4", "ds.msh:2: data-size 4", NULL);
    BAD("notmsh.msh", "$MeshFormat", "$Mesh", "notmsh.msh:1: not a gmsh mesh", "'$Mesh'");
    BAD("num.msh", "1 1 0\n0 1 0\n", "1 1 0\n0 1x 0\n", "num.msh:32: expected a node coordinate", "'1x'");
    BAD("hex.msh", "1 1 0\n0 1 0\n", "1 1 0\n0x1 1 0\n", "hex.msh:32: expected a node coordinate", "'0x1'");
    BAD("nan.msh", "1 1 0\n0 1 0\n", "1 1 0\nnan 1 0\n", "nan.msh:32: expected a node coordinate", "'nan'");
    BAD("tag.msh", "22 2 3 9\n", "22 2 3 99\n", "tag.msh:49: element 22 refers to node 99", NULL);
    BAD("quad.msh", "2 1 2 4\n21 1 2 9\n22 2 3 9\n23 3 4 9\n24 4 1 9\n", "2 1 3 1\n21 1 2 3 4\n",
        "quad.msh:48: element 21 has type 3 (quadrangle)", "-order 1");
    BAD("count.msh", "$Elements\n6 9 1 30", "$Elements\n6 10 1 30", "count.msh:", "announces 10 elements");
    BAD("nodecount.msh", "$Nodes\n3 6 1 10", "$Nodes\n3 7 1 10", "nodecount.msh:", "announces 7 nodes");
    BAD("dup.msh", "1\n2\n3\n4\n0 0 0", "1\n2\n3\n1\n0 0 0", "dup.msh:", "node tag 1 is defined twice");
    BAD("line.msh", "12 2 3\n", "12 1 3\n", "line.msh:42: line (nodes 1 3) on curve 2 is not an edge", NULL);
    BAD("quote.msh", "1 10 \"left edge\"", "1 10 left", "quote.msh:6: physical name must be quoted", NULL);
    BAD("end.msh", "$EndEntities", "$EndEntity", "end.msh:", "expected $EndEntities, found '$EndEntity'");
    BAD("vol.msh", "2 1 2 4\n21", "3 1 4 1\n41 1 2 3 9\n2 1 2 3\n21", "vol.msh:48: element 41 is a volume element",
        NULL);
    BAD("zero.msh", "21 1 2 9", "0 1 2 9", "zero.msh:48: element tag = 0", NULL);
    BAD("skip.msh", "$NodeData\n1\n\"junk\"\n$EndNodeData\n", "$NodeData\n1\n", "skip.msh:", "has no $EndNodeData");
    /* mesh errors name gmsh's tags and lines: a third triangle on edge 1-2 */
    BAD("nonmanifold.msh", "0 1 15 1\n30 1\n", "2 1 2 1\n25 2 1 9\n", "nonmanifold.msh:",
        "non-manifold edge (vertices 9 1): shared by 3 triangles (21, 24, 25)");
    BAD("inverted.msh", "0.5 0.5 0 0.5 0.5", "1.5 0.5 0 0.5 0.5", "inverted.msh:49: triangle 22 (vertices 2 3 9) is inverted", NULL);
    BAD("notri.msh", "2 1 2 4\n21 1 2 9\n22 2 3 9\n23 3 4 9\n24 4 1 9\n", "0 1 15 4\n21 1\n22 2\n23 3\n24 4\n",
        "notri.msh:", "no triangles");
    /* truncated in the middle of the nodes */
    const char *cut = strstr(square, "0.5 0.5 0 0.5");
    const char *tp = write_file("trunc.msh", square, (size_t)(cut - square) + 8);
    CHECK(lcem_msh_read(tp, &m, &err) == LCEM_ERR_INVALID && strstr(err.msg, "trunc.msh:35: unexpected end of file"));
}

/* every prefix of the ASCII and binary files, and single corrupted bytes:
 * a clean error or a valid mesh, never a crash (valgrind-clean) */
static void test_truncated(void)
{
    unsigned char bin[2048];
    size_t nb = binary_square(bin, 0), na = strlen(square);
    int bad = 0, ok = 0;
    for (int which = 0; which < 2; which++) {
        const unsigned char *src = which ? bin : (const unsigned char *)square;
        size_t n = which ? nb : na;
        for (size_t cut = 0; cut < n; cut += which ? 1 : 3) {
            const char *path = write_file("cut.msh", src, cut);
            lcem_msh m;
            lcem_error err = {0};
            int rc = lcem_msh_read(path, &m, &err);
            if (rc) bad += err.msg[0] != 0 && strstr(err.msg, "cut.msh") != NULL;
            else ok++, lcem_msh_free(&m);
        }
        unsigned char *cp = malloc(n);
        for (size_t k = 0; k < n; k += 5) {
            memcpy(cp, src, n);
            cp[k] ^= 0x5a;
            const char *path = write_file("cut.msh", cp, n);
            lcem_msh m;
            lcem_error err = {0};
            if (!lcem_msh_read(path, &m, &err)) {
                lcem_trimesh *t = NULL;
                int *bt = NULL;
                if (!lcem_msh_trimesh(&m, &t, &bt, &err)) ok++;
                lcem_trimesh_destroy(&t);
                free(bt);
                lcem_msh_free(&m);
            }
        }
        free(cp);
    }
    /* every failing prefix named the file */
    CHECK(bad > 0); /* (and ok counts the corruptions that still make a valid mesh) */
    int nfail = 0;
    for (size_t cut = 0; cut + 1 < na; cut += 3) {
        const char *path = write_file("cut.msh", square, cut);
        lcem_msh m;
        lcem_error err = {0};
        if (lcem_msh_read(path, &m, &err)) nfail += strstr(err.msg, "cut.msh") == NULL;
        else lcem_msh_free(&m);
    }
    CHECK(nfail == 0);
}

int main(void)
{
    snprintf(dir, sizeof dir, "%s", "/tmp/lcem_test_msh_XXXXXX");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    test_square();
    test_binary();
    test_bad();
    test_truncated();
    /* clean up the files written */
    const char *names[] = {"square.msh", "cw.msh", "bin.msh", "bintrunc.msh", "empty.msh", "v22.msh", "v40.msh",
                           "ft.msh", "ds.msh", "notmsh.msh", "num.msh", "hex.msh", "nan.msh", "tag.msh", "quad.msh", "trunc.msh",
                           "count.msh", "nodecount.msh", "dup.msh", "line.msh", "quote.msh", "end.msh", "vol.msh",
                           "zero.msh", "skip.msh", "cut.msh", "nonmanifold.msh", "inverted.msh", "notri.msh"};
    for (size_t k = 0; k < sizeof names / sizeof *names; k++) {
        char p[512];
        snprintf(p, sizeof p, "%s/%s", dir, names[k]);
        unlink(p);
    }
    rmdir(dir);
    return test_summary("loop_msh");
}
