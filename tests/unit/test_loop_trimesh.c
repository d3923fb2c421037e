/* tests/unit/test_loop_trimesh.c - the unstructured triangle mesh: adjacency,
 * fans, boundary loops and valences of valid meshes, and one clean error
 * (naming the triangle or vertex, with file:line when given) for every kind
 * of bad input. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/trimesh.h"
#include "test_util.h"

/* three-direction lattice of nx x ny squares, optionally without the
 * squares [hx0, hx1) x [hy0, hy1) (a hole) */
typedef struct lattice {
    int nv, nt;
    double *xyz;
    int *tri;
} lattice;

static lattice make_lattice(int nx, int ny, int hx0, int hx1, int hy0, int hy1)
{
    lattice L;
    L.nv = (nx + 1) * (ny + 1);
    L.xyz = malloc(sizeof(double) * 3 * (size_t)L.nv);
    L.tri = malloc(sizeof(int) * 6 * (size_t)nx * ny);
    for (int j = 0; j <= ny; j++)
        for (int i = 0; i <= nx; i++) {
            double *p = L.xyz + 3 * (j * (nx + 1) + i);
            p[0] = i;
            p[1] = j;
            p[2] = 0;
        }
    L.nt = 0;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            if (i >= hx0 && i < hx1 && j >= hy0 && j < hy1) continue;
            int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
            int *t = L.tri + 3 * L.nt;
            t[0] = a, t[1] = b, t[2] = c;
            t[3] = a, t[4] = c, t[5] = d;
            L.nt += 2;
        }
    return L;
}

static void free_lattice(lattice *L)
{
    free(L->xyz);
    free(L->tri);
}

static void test_lattice(void)
{
    lattice L = make_lattice(6, 4, -1, -1, -1, -1);
    lcem_trimesh *m = NULL;
    lcem_error err = {0};
    lcem_trimesh_opts o = {.planar = 1};
    CHECK(lcem_trimesh_create(L.nv, L.xyz, L.nt, L.tri, &o, &m, &err) == 0);
    if (!m) {
        fprintf(stderr, "%s\n", err.msg);
        return;
    }
    CHECK(m->nloops == 1);
    CHECK(m->loop_start[1] == 2 * (6 + 4));
    CHECK(m->ncomponents == 1);
    CHECK(!m->flipped);
    /* interior vertices have valence 6 and the lattice's fan */
    int v = 2 * 7 + 3, nb[16], tr[16];
    CHECK(!m->on_boundary[v] && m->valence[v] == 6);
    CHECK(lcem_trimesh_fan(m, v, nb, tr, 16) == 6);
    /* counter-clockwise: consecutive neighbours turn left around v */
    for (int k = 0; k < 6; k++) {
        const double *c = m->xyz + 3 * v, *a = m->xyz + 3 * nb[k], *b = m->xyz + 3 * nb[(k + 1) % 6];
        double cr = (a[0] - c[0]) * (b[1] - c[1]) - (a[1] - c[1]) * (b[0] - c[0]);
        CHECK(cr > 0);
    }
    /* corners: (0,0) has 2 triangles, (6,0) has 1 */
    CHECK(m->on_boundary[0] && m->ntri_at[0] == 2 && m->valence[0] == 3);
    CHECK(m->ntri_at[6] == 1 && m->valence[6] == 2);
    /* a boundary fan starts at the end of the outgoing boundary edge */
    int n0 = lcem_trimesh_fan(m, 0, nb, NULL, 16);
    CHECK(n0 == 3 && nb[0] == 1 && nb[2] == 7);
    /* the boundary loop runs counter-clockwise: interior on the left */
    for (int k = 0; k < m->loop_start[1]; k++) {
        int h = m->loop_he[k];
        CHECK(m->twin[h] < 0);
        int nxt = m->loop_he[(k + 1) % m->loop_start[1]];
        CHECK(lcem_trimesh_he_to(m, h) == lcem_trimesh_he_from(m, nxt));
    }
    double area = 0;
    for (int t = 0; t < m->nt; t++) area += lcem_trimesh_area2d(m, t);
    CHECK_REL(area, 24.0, 1e-14);
    lcem_trimesh_destroy(&m);
    CHECK(m == NULL);

    /* clockwise as a whole: accepted and reversed */
    for (int t = 0; t < L.nt; t++) {
        int s = L.tri[3 * t + 1];
        L.tri[3 * t + 1] = L.tri[3 * t + 2];
        L.tri[3 * t + 2] = s;
    }
    CHECK(lcem_trimesh_create(L.nv, L.xyz, L.nt, L.tri, &o, &m, &err) == 0);
    CHECK(m && m->flipped);
    if (m) CHECK(lcem_trimesh_area2d(m, 0) > 0);
    lcem_trimesh_destroy(&m);
    free_lattice(&L);

    /* a hole: two loops, 8 boundary edges around the 2 x 1 hole */
    L = make_lattice(6, 4, 2, 4, 1, 2);
    CHECK(lcem_trimesh_create(L.nv, L.xyz, L.nt, L.tri, &o, &m, &err) == 0);
    if (m) {
        CHECK(m->nloops == 2);
        int n1 = m->loop_start[1] - m->loop_start[0], n2 = m->loop_start[2] - m->loop_start[1];
        CHECK((n1 == 20 && n2 == 6) || (n1 == 6 && n2 == 20));
    }
    lcem_trimesh_destroy(&m);
    free_lattice(&L);
}

/* closed octahedron in 3-D: no boundary, valence 4 everywhere */
static void test_octahedron(void)
{
    const double x[6 * 3] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    const int t[8 * 3] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    lcem_trimesh *m = NULL;
    lcem_error err = {0};
    CHECK(lcem_trimesh_create(6, x, 8, t, NULL, &m, &err) == 0);
    if (!m) {
        fprintf(stderr, "%s\n", err.msg);
        return;
    }
    CHECK(m->nloops == 0);
    for (int v = 0; v < 6; v++) CHECK(m->valence[v] == 4 && !m->on_boundary[v]);
    for (int h = 0; h < 24; h++) CHECK(m->twin[h] >= 0 && m->twin[m->twin[h]] == h);
    lcem_trimesh_destroy(&m);
}

/* expect failure whose message contains every string in want (NULL-terminated) */
static void expect_fail(int line, int nv, const double *xyz, int nt, const int *tri, const lcem_trimesh_opts *o,
                        const char *const *want)
{
    lcem_trimesh *m = (lcem_trimesh *)&m; /* must be reset to NULL */
    lcem_error err = {0};
    int rc = lcem_trimesh_create(nv, xyz, nt, tri, o, &m, &err);
    CHECK(rc == LCEM_ERR_INVALID);
    CHECK(m == NULL);
    for (int k = 0; want[k]; k++)
        if (!strstr(err.msg, want[k])) {
            fprintf(stderr, "test_loop_trimesh.c:%d: message \"%s\" lacks \"%s\"\n", line, err.msg, want[k]);
            CHECK(0);
        }
}
#define EXPECT_FAIL(nv, x, nt, t, o, ...)                                  \
    do {                                                                   \
        const char *w_[] = {__VA_ARGS__, NULL};                            \
        expect_fail(__LINE__, nv, x, nt, t, o, w_);                        \
    } while (0)

static void test_bad(void)
{
    lcem_trimesh_opts o = {.planar = 1};
    lattice L = make_lattice(4, 4, -1, -1, -1, -1);

    int *t = malloc(sizeof(int) * 3 * (size_t)L.nt);
    double *x = malloc(sizeof(double) * 3 * (size_t)(L.nv + 1));
#define RESET() (memcpy(t, L.tri, sizeof(int) * 3 * (size_t)L.nt), memcpy(x, L.xyz, sizeof(double) * 3 * (size_t)L.nv))

    RESET();
    t[3 * 5 + 1] = 99;
    EXPECT_FAIL(L.nv, x, L.nt, t, &o, "triangle 5", "vertex index 99");
    RESET();
    t[3 * 7 + 2] = t[3 * 7];
    EXPECT_FAIL(L.nv, x, L.nt, t, &o, "triangle 7", "repeats a vertex");
    RESET();
    x[3 * 4 + 1] = NAN;
    EXPECT_FAIL(L.nv, x, L.nt, t, &o, "vertex 4", "non-finite");
    RESET();
    x[3 * 4 + 2] = 0.5;
    EXPECT_FAIL(L.nv, x, L.nt, t, &o, "vertex 4", "z = 0.5");
    /* vertex 12 moved onto vertex 11 */
    RESET();
    x[3 * 12] = x[3 * 11] + 1e-13;
    x[3 * 12 + 1] = x[3 * 11 + 1];
    EXPECT_FAIL(L.nv, x, L.nt, t, &o, "vertex 12", "duplicates vertex 11");
    /* an extra vertex that no triangle uses */
    RESET();
    x[3 * L.nv] = 10, x[3 * L.nv + 1] = 10, x[3 * L.nv + 2] = 0;
    EXPECT_FAIL(L.nv + 1, x, L.nt, t, &o, "vertex 25", "belongs to no triangle");
    /* one triangle reversed: inconsistent orientation with its neighbours */
    RESET();
    {
        int s = t[3 * 9 + 1];
        t[3 * 9 + 1] = t[3 * 9 + 2];
        t[3 * 9 + 2] = s;
    }
    EXPECT_FAIL(L.nv, x, L.nt, t, &o, "oriented inconsistently", "9");
    /* collinear triangle: vertex 6 (interior) moved onto the edge 1-7 */
    RESET();
    x[3 * 6] = 1.5, x[3 * 6 + 1] = 0.5;
    EXPECT_FAIL(L.nv, x, L.nt, t, &o, "degenerate", "area");
    /* a folded vertex: vertex 6 pushed across its neighbours */
    RESET();
    x[3 * 6] = 2.5, x[3 * 6 + 1] = 0.3;
    EXPECT_FAIL(L.nv, x, L.nt, t, &o, "inverted", "signed area");

    /* a file name and lines are carried into messages */
    {
        int lines[32];
        long tags[32];
        for (int k = 0; k < L.nt; k++) lines[k] = 100 + k, tags[k] = 1000 + k;
        lcem_trimesh_opts of = {.planar = 1, .source = "sheet.msh", .tline = lines, .ttag = tags};
        RESET();
        t[3 * 3 + 2] = t[3 * 3 + 1];
        EXPECT_FAIL(L.nv, x, L.nt, t, &of, "sheet.msh:103: triangle 1003", "repeats a vertex");
    }
    free(t);
    free(x);
    free_lattice(&L);

    /* non-manifold edge: three triangles on edge 0-1 */
    {
        const double xx[] = {0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0, 0.5, 0.5, 1};
        const int tt[] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
        EXPECT_FAIL(5, xx, 3, tt, NULL, "non-manifold edge", "shared by 3 triangles");
    }
    /* non-manifold vertex: two triangles touching at vertex 0 (bow tie) */
    {
        const double xx[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0};
        const int tt[] = {0, 1, 2, 0, 3, 4};
        EXPECT_FAIL(5, xx, 2, tt, &o, "vertex 0", "non-manifold");
    }
    /* two closed fans at one vertex: two tetrahedra sharing vertex 0 */
    {
        const double xx[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1};
        const int tt[] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3, 0, 5, 4, 0, 4, 6, 0, 6, 5, 4, 5, 6};
        EXPECT_FAIL(7, xx, 8, tt, NULL, "vertex 0", "do not form one fan");
    }
    /* valence 2 in the interior: a two-triangle pillow */
    {
        const double xx[] = {0, 0, 0, 1, 0, 0, 0, 1, 1};
        const int tt[] = {0, 1, 2, 0, 2, 1};
        EXPECT_FAIL(3, xx, 2, tt, NULL, "interior vertex of valence 2");
    }
    /* valence above the limit: a fan of 20 triangles */
    {
        double xx[21 * 3];
        int tt[20 * 3];
        xx[0] = xx[1] = xx[2] = 0;
        for (int k = 0; k < 20; k++) {
            xx[3 * (k + 1)] = cos(2 * M_PI * k / 20);
            xx[3 * (k + 1) + 1] = sin(2 * M_PI * k / 20);
            xx[3 * (k + 1) + 2] = 0;
            tt[3 * k] = 0, tt[3 * k + 1] = k + 1, tt[3 * k + 2] = (k + 1) % 20 + 1;
        }
        EXPECT_FAIL(21, xx, 20, tt, &o, "vertex 0", "valence 20", "limit 16");
        lcem_trimesh_opts o8 = {.planar = 1, .max_valence = 8};
        EXPECT_FAIL(21, xx, 20, tt, &o8, "limit 8");
    }
    /* counts and NULL output */
    {
        const double xx[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
        const int tt[] = {0, 1, 2};
        EXPECT_FAIL(3, xx, 0, tt, NULL, "no triangles");
        EXPECT_FAIL(2, xx, 1, tt, NULL, "2 vertices");
        lcem_error err;
        CHECK(lcem_trimesh_create(3, xx, 1, tt, NULL, NULL, &err) == LCEM_ERR_INVALID);
    }
}

int main(void)
{
    test_lattice();
    test_octahedron();
    test_bad();
    return test_summary("loop_trimesh");
}
