/* tests/unit/test_refine.c - exact refinement of the control net: random
 * control nets on non-square rectangles give the same limit surface
 * (position, first and second derivatives) and the same Laplacian energy
 * before and after one and two refinements; the coarsest level's start
 * (quasi-interpolant of a finer surface) reproduces cubics. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/refine.h"
#include "solve/solve.h"
#include "fem/sample.h"
#include "fem/tables.h"
#include "test_util.h"

static double urand(unsigned *state)
{
    *state = *state * 1103515245u + 12345u;
    return ((*state >> 8) & 0xffffff) / (double)0x1000000;
}

/* int |lap x|^2 dA by the degree-4 rule (exact: |lap x|^2 is quartic on
 * every element of the mesh and of its refinements) */
static double laplacian_energy(const lcem_mesh *m, const double *x)
{
    lcem_quad_rule rule;
    lcem_tables tab;
    lcem_error err;
    CHECK(lcem_quadrature_triangle(4, &rule, &err) == 0);
    CHECK(lcem_tables_build(&tab, m, &rule, NULL, &err) == 0);
    double E = 0;
    for (int64_t e = 0; e < m->nelem; e++) {
        int64_t nodes[12], cl = lcem_tables_class(&tab, e);
        lcem_mesh_patch(m, e, nodes);
        for (int q = 0; q < tab.nq; q++) {
            const double *W = tab.W + ((size_t)cl * tab.nq + q) * 12 * LCEM_NBLOCK;
            double l[3] = {0, 0, 0};
            for (int k = 0; k < 12; k++)
                for (int c = 0; c < 3; c++) l[c] += W[LCEM_NBLOCK * k + 3] * x[3 * nodes[k] + c];
            E += tab.dA[cl * tab.nq + q] * (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
        }
    }
    lcem_tables_free(&tab);
    return E;
}

/* Largest |d_a - d_b| over random points, relative to the largest |d_a| of
 * each derivative order (value, first, second). */
static void compare_surfaces(const lcem_mesh *ma, const double *xa, const lcem_mesh *mb, const double *xb,
                             unsigned *seed, double err_out[3])
{
    static const int order[6] = {0, 1, 1, 2, 2, 2};
    double diff[3] = {0, 0, 0}, scale[3] = {0, 0, 0};
    for (int p = 0; p < 2000; p++) {
        double X[2] = {urand(seed) * ma->l1, urand(seed) * ma->l2};
        if (p < 4) { /* the corners too */
            X[0] = (p & 1) ? ma->l1 : 0;
            X[1] = (p & 2) ? ma->l2 : 0;
        }
        double da[6][3], db[6][3];
        lcem_surface_eval(ma, xa, X, da);
        lcem_surface_eval(mb, xb, X, db);
        for (int r = 0; r < 6; r++)
            for (int c = 0; c < 3; c++) {
                diff[order[r]] = fmax(diff[order[r]], fabs(da[r][c] - db[r][c]));
                scale[order[r]] = fmax(scale[order[r]], fabs(da[r][c]));
            }
    }
    for (int k = 0; k < 3; k++) err_out[k] = diff[k] / scale[k];
}

static void test_random_net(int nx, int ny, double l1, double l2, unsigned seed)
{
    lcem_mesh m[3];
    lcem_error err;
    double *x[3];
    for (int k = 0; k < 3; k++) {
        CHECK(lcem_mesh_init(&m[k], l1, l2, nx << k, ny << k, &err) == 0);
        x[k] = malloc(sizeof(double) * 3 * (size_t)m[k].nnodes);
        for (int64_t n = 0; n < 3 * m[k].nnodes; n++) x[k][n] = NAN; /* every used node must be written */
    }
    for (int j = -1; j <= ny + 1; j++)
        for (int i = -1; i <= nx + 1; i++) {
            double *p = x[0] + 3 * lcem_mesh_node(&m[0], i, j);
            p[0] = i * m[0].h1 + 0.3 * m[0].h1 * (urand(&seed) - 0.5);
            p[1] = j * m[0].h2 + 0.3 * m[0].h2 * (urand(&seed) - 0.5);
            p[2] = 0.5 * l2 * (urand(&seed) - 0.5);
        }
    CHECK(lcem_refine_net(&m[0], x[0], &m[1], x[1], &err) == 0);
    CHECK(lcem_refine_net(&m[1], x[1], &m[2], x[2], &err) == 0);
    for (int k = 1; k < 3; k++)
        for (int64_t n = 0; n < 3 * m[k].nnodes; n++) CHECK(isfinite(x[k][n]));
    double E0 = laplacian_energy(&m[0], x[0]);
    for (int k = 1; k < 3; k++) {
        double e[3];
        compare_surfaces(&m[0], x[0], &m[k], x[k], &seed, e);
        double Ek = laplacian_energy(&m[k], x[k]);
        printf("refine %dx%d -> %dx%d: max rel. difference value %.2e, first %.2e, second derivatives %.2e; "
               "int |lap x|^2 %.17g vs %.17g (rel. %.2e)\n",
               nx, ny, m[k].nx, m[k].ny, e[0], e[1], e[2], E0, Ek, fabs(Ek - E0) / E0);
        CHECK(e[0] < 1e-13);
        CHECK(e[1] < 1e-13);
        CHECK(e[2] < 1e-13);
        CHECK_REL(Ek, E0, 1e-12);
    }
    /* not a refinement: refused with the sizes */
    CHECK(lcem_refine_net(&m[0], x[0], &m[0], x[1], &err) == LCEM_ERR_INVALID && strstr(err.msg, "refinement"));
    for (int k = 0; k < 3; k++) free(x[k]);
}

static int cubic(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud, (void)err;
    double a = X[0] * 1e3, b = X[1] * 1e3; /* mm */
    out[0] = X[0] + 1e-4 * (a * a * b - 0.5 * a);
    out[1] = X[1] + 1e-4 * (b * b * b - a * b);
    out[2] = 1e-4 * (a * a * a - 2 * a * b * b + b * b + 0.3);
    return LCEM_OK;
}

/* The coarse start: quasi-interpolant of a finer scene's surface; exact for
 * a cubic.  Then refined back: the scene-level round trip. */
static void test_scene_transfer(void)
{
    lcem_scene_opts oc = LCEM_SCENE_OPTS_DEFAULT, of = LCEM_SCENE_OPTS_DEFAULT;
    oc.cells[0] = 5, oc.cells[1] = 2, oc.threads = 1;
    of.cells[0] = 10, of.cells[1] = 4, of.threads = 1;
    lcem_scene *c = NULL, *f = NULL;
    lcem_error err;
    CHECK(lcem_scene_create(&c, &oc, &err) == 0);
    CHECK(lcem_scene_create(&f, &of, &err) == 0);
    if (!c || !f) return;
    CHECK(lcem_scene_set_configuration(f, cubic, NULL, &err) == 0);
    CHECK(lcem_scene_interpolate_from(c, f, &err) == 0);
    lcem_mesh mc;
    CHECK(lcem_mesh_init(&mc, oc.size[0], oc.size[1], 5, 2, &err) == 0);
    unsigned seed = 7;
    double worst = 0;
    for (int p = 0; p < 500; p++) {
        double X[2] = {urand(&seed) * oc.size[0], urand(&seed) * oc.size[1]}, d[6][3], q[3];
        lcem_surface_eval(&mc, lcem_scene_x(c), X, d);
        cubic(NULL, X, q, &err);
        for (int k = 0; k < 3; k++) worst = fmax(worst, fabs(d[0][k] - q[k]));
    }
    printf("quasi-interpolant of a cubic from a 10x4 onto a 5x2 scene: max error %.2e m\n", worst);
    CHECK(worst < 1e-15);
    CHECK(lcem_scene_refine_from(f, c, &err) == 0);
    CHECK(lcem_scene_refine_from(c, f, &err) == LCEM_ERR_INVALID);
    lcem_scene_destroy(&c);
    lcem_scene_destroy(&f);
}

int main(void)
{
    test_random_net(5, 3, 1.3, 0.7, 12345u);
    test_random_net(7, 4, 10e-3, 4e-3, 777u);
    test_random_net(1, 1, 2.0, 0.5, 99u);
    test_scene_transfer();
    return test_summary("refine");
}
