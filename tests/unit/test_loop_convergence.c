/* tests/unit/test_loop_convergence.c - convergence at extraordinary vertices
 * (loosely; docs/loop.md has the measured orders): the graph of a Gaussian
 * over the star of a vertex of valence 3, 5 and 8, interpolated on exact
 * refinements of the reference; the area excess converges at order > 3.5
 * and int |lap x|^2 to 5e-4 by h = 1/64; the default quadrature of
 * loop_quad.h is within 1e-5 of a much finer rule on those surfaces. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/loop_tables.h"
#include "fem/loop/meshgen.h"
#include "test_util.h"

#define AMP 0.2
#define SIG 0.08

static int graph(void *ud, const double X[3], double out[3], lcem_error *err)
{
    (void)ud, (void)err;
    out[0] = X[0], out[1] = X[1], out[2] = AMP * exp(-(X[0] * X[0] + X[1] * X[1]) / (SIG * SIG));
    return 0;
}

/* int over the plane: (lap f)^2 = 4 pi A^2 / s^2; the area excess by a
 * radial Gauss-Legendre rule (5 points on 2000 panels up to 10 s) */
static double lap2_exact(void) { return 4 * M_PI * AMP * AMP / (SIG * SIG); }

static double excess_exact(void)
{
    static const double x[3] = {0, 0.5384693101056831, 0.9061798459386640};
    static const double w[3] = {0.5688888888888889, 0.4786286704993665, 0.2369268850561891};
    double R = 10 * SIG, hp = R / 2000, s = 0;
    for (int p = 0; p < 2000; p++)
        for (int k = -2; k <= 2; k++) {
            double r = hp * (p + 0.5 + 0.5 * (k < 0 ? -x[-k] : x[k])), wk = 0.5 * hp * w[k < 0 ? -k : k];
            double g = 2 * r / (SIG * SIG) * AMP * exp(-r * r / (SIG * SIG));
            s += wk * g * g / (sqrt(1 + g * g) + 1) * r;
        }
    return 2 * M_PI * s;
}

/* area excess and int |lap x|^2 over the first ne elements */
static void integrals(const lcem_loop_net *net, const double *X, const double *x, int ne,
                      const lcem_loop_quad_opts *q, double out[2])
{
    lcem_loop_tables t;
    lcem_error err;
    CHECK(lcem_loop_tables_build(&t, net, X, q, 0, &err) == 0);
    out[0] = out[1] = 0;
    for (int e = 0; e < ne; e++) {
        int K = (int)(t.coff[e + 1] - t.coff[e]);
        for (int64_t p = t.qoff[e]; p < t.qoff[e + 1]; p++) {
            const double *W = t.W + t.woff[e] + (size_t)(p - t.qoff[e]) * K * LCEM_LOOP_NBLOCK;
            double B[4][3] = {{0}};
            for (int k = 0; k < K; k++)
                for (int b = 1; b < 4; b++)
                    for (int c = 0; c < 3; c++) B[b][c] += W[4 * k + b] * x[3 * t.ctrl[t.coff[e] + k] + c];
            double cr[3] = {B[1][1] * B[2][2] - B[1][2] * B[2][1], B[1][2] * B[2][0] - B[1][0] * B[2][2],
                            B[1][0] * B[2][1] - B[1][1] * B[2][0]};
            double c2 = cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2];
            out[0] += t.dA[p] * (c2 - 1) / (sqrt(c2) + 1);
            out[1] += t.dA[p] * (B[3][0] * B[3][0] + B[3][1] * B[3][1] + B[3][2] * B[3][2]);
        }
    }
    lcem_loop_tables_free(&t);
}

static void valence(int n)
{
    lcem_meshgen_out g;
    lcem_error err;
    lcem_trimesh *ph = NULL;
    lcem_loop_net *net[5] = {NULL};
    double *X[5] = {NULL};
    lcem_trimesh_opts o = {.planar = 1};
    CHECK(lcem_meshgen_star(n, 3, 0.25, &g, &err) == 0);
    CHECK(lcem_trimesh_create(g.nv, g.xyz, g.nt, g.tri, &o, &ph, &err) == 0);
    CHECK(ph && lcem_loop_net_create(ph, NULL, &net[0], &err) == 0);
    lcem_meshgen_free(&g);
    lcem_trimesh_destroy(&ph);
    if (!net[0]) return;
    int nx = net[0]->nphys + net[0]->nghost;
    X[0] = malloc(sizeof(double) * 3 * (size_t)nx);
    memcpy(X[0], net[0]->mesh->xyz, sizeof(double) * 3 * (size_t)nx);
    const double ea = excess_exact(), el = lap2_exact();
    double err_a[5], err_l[5];
    const lcem_loop_quad_opts qd = LCEM_LOOP_QUAD_DEFAULTS, qf = {.degree = 8, .ev_levels = 14, .ev_degree = 8};
    for (int l = 1; l <= 4; l++) {
        lcem_loop_prolong P;
        CHECK(lcem_loop_net_refine(net[l - 1], &net[l], &P, &err) == 0);
        int nf = P.nrow;
        X[l] = malloc(sizeof(double) * 3 * (size_t)nf);
        lcem_loop_prolong_apply(&P, X[l - 1], X[l]);
        lcem_loop_prolong_free(&P);
        if (l < 2) continue;
        double *x = malloc(sizeof(double) * 3 * (size_t)nf), res;
        CHECK(lcem_loop_net_interpolate(net[l], X[l], graph, NULL, x, &res, &err) == 0);
        int ne = 4 * n << (2 * l); /* the coarse first two rings */
        double I[2], J[2];
        integrals(net[l], X[l], x, ne, &qf, I);
        err_a[l] = fabs(I[0] - ea) / ea, err_l[l] = fabs(I[1] - el) / el;
        if (l == 3) { /* the default rule against the fine one on the same surface */
            integrals(net[l], X[l], x, ne, &qd, J);
            CHECK(fabs(J[0] - I[0]) < 1e-5 * fabs(I[0]) && fabs(J[1] - I[1]) < 1e-5 * I[1]);
        }
        fprintf(stderr, "valence %d, h = 1/%d: area excess error %.2e, int |lap x|^2 error %.2e\n", n, 4 << l, err_a[l],
                err_l[l]);
        free(x);
    }
    double oa = log2(err_a[3] / err_a[4]);
    fprintf(stderr, "valence %d: area order %.2f\n", n, oa);
    CHECK(oa > 3.5);
    CHECK(err_l[4] < 5e-4 && err_l[4] < err_l[2]);
    for (int l = 0; l <= 4; l++) {
        lcem_loop_net_destroy(&net[l]);
        free(X[l]);
    }
}

int main(void)
{
    valence(3);
    valence(5);
    valence(8);
    return test_summary("loop_convergence");
}
