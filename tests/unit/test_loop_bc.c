/* tests/unit/test_loop_bc.c - positioned and clamped edges on curved
 * outlines (loop_bc.h).
 *
 *  - an affine map is reproduced on the edges (trace and slope) to round-off;
 *  - annulus and disc (every boundary vertex with 3 triangles): the edge
 *    curve depends on constrained points only (leakage 0, and it does not move
 *    when every free point moves); trace error order > 3.5 for both kinds,
 *    slope error order > 2.5 for clamped edges, on a smooth non-affine map;
 *  - dependent ghosts follow their masters (x_g = 2 d - x_c);
 *  - at a lattice rectangle's corners (1 and 2 triangles) the default fixes
 *    the interior neighbours (no leakage), ties_only reports a leakage;
 *  - bad specifications fail with the offending value.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/loop_bc.h"
#include "fem/loop/meshgen.h"
#include "test_util.h"

static int affine = 0;

static void phi(const double X[3], double x[3], double D[3][2])
{
    double a = X[0], b = X[1];
    if (affine) {
        x[0] = 1.1 * a + 0.2 * b + 0.3, x[1] = -0.1 * a + 0.9 * b, x[2] = 0.4 * a - 0.3 * b + 0.05;
        D[0][0] = 1.1, D[0][1] = 0.2, D[1][0] = -0.1, D[1][1] = 0.9, D[2][0] = 0.4, D[2][1] = -0.3;
        return;
    }
    x[0] = a + 0.05 * b * b, x[1] = b - 0.04 * a * b, x[2] = 0.3 * a * a - 0.2 * b * b + 0.1 * a * b;
    D[0][0] = 1, D[0][1] = 0.1 * b, D[1][0] = -0.04 * b, D[1][1] = 1 - 0.04 * a;
    D[2][0] = 0.6 * a + 0.1 * b, D[2][1] = -0.4 * b + 0.1 * a;
}

static int target(void *ud, int tag, const double X[3], const double nu[3], double x[3], double s[3], lcem_error *err)
{
    (void)ud;
    if (tag == 99) return lcem_error_set(err, LCEM_ERR_CALLBACK, "curve undefined at (%g, %g)", X[0], X[1]);
    double D[3][2];
    phi(X, x, D);
    for (int c = 0; c < 3; c++) s[c] = D[c][0] * nu[0] + D[c][1] * nu[1];
    return 0;
}

typedef struct res {
    double trace, slope, leak, drift;
} res;

static res run(lcem_meshgen_out *g, int kind)
{
    res r = {0, 0, 0, 0};
    lcem_error err;
    lcem_trimesh *ph = NULL;
    lcem_loop_net *net = NULL;
    lcem_trimesh_opts o = {.planar = 1};
    CHECK(lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &o, &ph, &err) == 0);
    CHECK(ph && lcem_loop_net_create(ph, NULL, &net, &err) == 0);
    if (!net) return r;
    int tags[4], kinds[4];
    for (int k = 0; k < ph->nloops; k++) tags[k] = k, kinds[k] = kind;
    int nx = net->nphys + net->nghost;
    double *x = malloc(sizeof(double) * 3 * (size_t)nx);
    memcpy(x, net->mesh->xyz, sizeof(double) * 3 * (size_t)nx);
    lcem_loop_bc_spec spec = {.ntags = ph->nloops, .tags = tags, .kind = kinds, .target = target};
    lcem_loop_bc bc;
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == 0);
    lcem_loop_bc_apply(&bc, x);
    r.leak = bc.leakage;
    /* dependent ghosts */
    for (int v = 0; v < nx; v++)
        if (bc.kind[v] == LCEM_LOOP_DOF_DEPENDENT) {
            CHECK(kind == LCEM_LOOP_EDGE_POSITIONED && v >= net->nphys && bc.s[v] == -1);
            CHECK(bc.kind[bc.master[v]] == LCEM_LOOP_DOF_FREE);
            CHECK_ABS(x[3 * v] + x[3 * bc.master[v]], bc.c[3 * v], 1e-15);
        }
    double *p0 = malloc(sizeof(double) * 3 * 3 * (size_t)net->nelem * 8);
    for (int pass = 0; pass < 2; pass++) {
        int np = 0;
        for (int h = 0; h < 3 * net->nelem; h++) {
            if (net->btag[h] < 0) continue;
            for (int j = 0; j < 8; j++) {
                double X[3], nu[3], p[3], s[3], y[3], D[3][2];
                CHECK(lcem_loop_bc_trace(net, net->mesh->xyz, x, h / 3, h % 3, (j + 0.5) / 8, X, nu, p, s, &err) == 0);
                phi(X, y, D);
                for (int c = 0; c < 3; c++) {
                    double sc = D[c][0] * nu[0] + D[c][1] * nu[1];
                    if (pass == 0) {
                        r.trace = fmax(r.trace, fabs(p[c] - y[c]));
                        r.slope = fmax(r.slope, fabs(s[c] - sc));
                        p0[3 * np + c] = p[c];
                    } else {
                        r.drift = fmax(r.drift, fabs(p[c] - p0[3 * np + c]));
                    }
                }
                np++;
            }
        }
        /* move every free point a lot; the edge curve must not move */
        for (int v = 0; v < nx; v++)
            if (bc.kind[v] == LCEM_LOOP_DOF_FREE)
                for (int c = 0; c < 3; c++) x[3 * v + c] += 0.3 * sin(3.0 * v + c);
        lcem_loop_bc_apply(&bc, x);
    }
    free(p0);
    lcem_loop_bc_free(&bc);
    free(x);
    lcem_loop_net_destroy(&net);
    lcem_trimesh_destroy(&ph);
    return r;
}

static void test_orders(const char *name, int (*gen)(double h, lcem_meshgen_out *g, lcem_error *e))
{
    for (int kind = 1; kind <= 2; kind++) {
        res prev = {0, 0, 0, 0};
        for (int l = 0; l < 3; l++) {
            lcem_meshgen_out g;
            lcem_error err;
            CHECK(gen(0.25 / (1 << l), &g, &err) == 0);
            res r = run(&g, kind);
            lcem_meshgen_free(&g);
            fprintf(stderr, "%s %s h/%d: trace %.2e slope %.2e leakage %.1e drift %.1e\n", name,
                    kind == 1 ? "positioned" : "clamped", 1 << l, r.trace, r.slope, r.leak, r.drift);
            CHECK_ABS(r.leak, 0, 1e-14);
            CHECK_ABS(r.drift, 0, 1e-13);
            if (l) {
                CHECK(log2(prev.trace / r.trace) > 3.5);
                if (kind == 2) CHECK(log2(prev.slope / r.slope) > 2.5);
            }
            prev = r;
        }
    }
}

static int gen_annulus(double h, lcem_meshgen_out *g, lcem_error *e) { return lcem_meshgen_annulus(0.4, 1.0, h, g, e); }
static int gen_disc(double h, lcem_meshgen_out *g, lcem_error *e) { return lcem_meshgen_disc(1.0, h, g, e); }

static void test_affine(void)
{
    affine = 1;
    for (int kind = 1; kind <= 2; kind++) {
        lcem_meshgen_out g;
        lcem_error err;
        CHECK(lcem_meshgen_annulus(0.4, 1.0, 0.3, &g, &err) == 0);
        res r = run(&g, kind);
        lcem_meshgen_free(&g);
        CHECK_ABS(r.trace, 0, 1e-13);
        if (kind == 2) CHECK_ABS(r.slope, 0, 1e-12);
    }
    affine = 0;
}

static lcem_trimesh *rectangle(int nx, int ny)
{
    lcem_meshgen_out g = {0};
    g.nv = (nx + 1) * (ny + 1);
    g.xyz = calloc(3 * (size_t)g.nv, sizeof(double));
    g.tri = malloc(sizeof(int) * 6 * (size_t)nx * ny);
    for (int j = 0; j <= ny; j++)
        for (int i = 0; i <= nx; i++) g.xyz[3 * (j * (nx + 1) + i)] = i * 0.25, g.xyz[3 * (j * (nx + 1) + i) + 1] = j * 0.25;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1, *t = g.tri + 3 * g.nt;
            t[0] = a, t[1] = b, t[2] = c, t[3] = a, t[4] = c, t[5] = d;
            g.nt += 2;
        }
    lcem_trimesh *m = NULL;
    lcem_error err;
    lcem_trimesh_opts o = {.planar = 1};
    CHECK(lcem_trimesh_create(g.nv, g.xyz, g.nt, g.tri, &o, &m, &err) == 0);
    lcem_meshgen_free(&g);
    return m;
}

static void test_corners_and_errors(void)
{
    lcem_trimesh *ph = rectangle(6, 4);
    lcem_loop_net *net = NULL;
    lcem_error err;
    CHECK(ph && lcem_loop_net_create(ph, NULL, &net, &err) == 0);
    if (!net) return;
    int nx = net->nphys + net->nghost;
    double *x = malloc(sizeof(double) * 3 * (size_t)nx);
    memcpy(x, net->mesh->xyz, sizeof(double) * 3 * (size_t)nx);
    int tags[2] = {0, 0}, kinds[2] = {LCEM_LOOP_EDGE_POSITIONED, LCEM_LOOP_EDGE_POSITIONED};
    lcem_loop_bc_spec spec = {.ntags = 1, .tags = tags, .kind = kinds, .target = target};
    lcem_loop_bc bc;
    /* a rectangle's corners have 1 and 2 triangles: by default their interior
     * neighbours are fixed and the curve depends on constrained points only;
     * with ties only the curve there keeps free weights */
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == 0);
    CHECK_ABS(bc.leakage, 0, 1e-14);
    int nfixed = 0;
    for (int v = 0; v < net->nphys; v++) nfixed += bc.kind[v] == LCEM_LOOP_DOF_FIXED && !ph->on_boundary[v];
    CHECK(nfixed == 2); /* the interior neighbours of the two corners with 2 triangles */
    lcem_loop_bc_free(&bc);
    spec.ties_only = 1;
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == 0);
    CHECK(bc.leakage > 1e-3 && bc.leakage < 0.2);
    lcem_loop_bc_free(&bc);
    spec.ties_only = 0;
    kinds[0] = LCEM_LOOP_EDGE_CLAMPED;
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == 0);
    CHECK_ABS(bc.leakage, 0, 1e-14);
    lcem_loop_bc_free(&bc);
    /* bad input */
    tags[0] = 7;
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == LCEM_ERR_INVALID &&
          strstr(err.msg, "no boundary edge has tag 7"));
    tags[0] = 0, spec.ntags = 2;
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == LCEM_ERR_INVALID &&
          strstr(err.msg, "tag 0 is prescribed twice"));
    spec.ntags = 1, kinds[0] = 5;
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == LCEM_ERR_INVALID && strstr(err.msg, "kind 5"));
    kinds[0] = 1, spec.nsamples = 9;
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == LCEM_ERR_INVALID &&
          strstr(err.msg, "nsamples = 9"));
    spec.nsamples = 0;
    for (int h = 0; h < 3 * net->nelem; h++)
        if (net->btag[h] == 0) net->btag[h] = 99; /* the target refuses tag 99 */
    tags[0] = 99;
    CHECK(lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err) == LCEM_ERR_CALLBACK &&
          strstr(err.msg, "boundary tag 99: curve undefined at"));
    CHECK(lcem_loop_bc_trace(net, net->mesh->xyz, x, 0, 3, 0.5, NULL, NULL, NULL, NULL, &err) == LCEM_ERR_INVALID);
    free(x);
    lcem_loop_net_destroy(&net);
    lcem_trimesh_destroy(&ph);
}

int main(void)
{
    test_affine();
    test_orders("annulus", gen_annulus);
    test_orders("disc", gen_disc);
    test_corners_and_errors();
    return test_summary("loop_bc");
}
