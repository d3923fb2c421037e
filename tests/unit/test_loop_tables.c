/* tests/unit/test_loop_tables.c - quadrature and basis tables of a Loop net.
 *
 *  - composite rule: weights sum to the parameter triangle's area, every
 *    polynomial of the base degree in (xi1, xi2) is integrated exactly, the
 *    point count of loop_quad.h;
 *  - on the three-direction rectangle the tables (control points, block
 *    weights, area weights, reference points) equal core/tables.c's for the
 *    flat sheet to round-off;
 *  - the identity deformation of non-affine references (stars of valence 3,
 *    5, 8 and a curved reference): f_1 = T_1, f_2 = T_2 (Cbar = I) at every
 *    point, lap X = 0 on a planar reference and normal to a curved one.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/loop_tables.h"
#include "fem/loop/meshgen.h"
#include "fem/mesh.h"
#include "fem/tables.h"
#include "test_util.h"

static void test_quad(void)
{
    lcem_error err;
    const int cases[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 1}, {1, 1, 1}};
    for (int c = 0; c < 4; c++)
        for (int L = 0; L <= 5; L++) {
            lcem_loop_quad_opts o = {.degree = 6, .ev_levels = L, .ev_degree = 5};
            int n = lcem_loop_quad_count(cases[c], &o, &err);
            int s = cases[c][0] + cases[c][1] + cases[c][2];
            int nq = s ? 7 : 12;
            CHECK(n == (s == 0 ? 12 : L == 0 ? 7 : nq * ((4 - s) + s * (3 * (L - 1) + 1))));
            double *xi = malloc(sizeof(double) * 2 * (size_t)n), *w = malloc(sizeof(double) * (size_t)n);
            CHECK(lcem_loop_quad_points(cases[c], &o, n, xi, w, &err) == n);
            /* int_T xi1^a xi2^b = a! b! / (a + b + 2)! */
            int deg = s ? 5 : 6;
            double worst = 0;
            for (int a = 0; a <= deg; a++)
                for (int b = 0; a + b <= deg; b++) {
                    double sum = 0, ex = tgamma(a + 1) * tgamma(b + 1) / tgamma(a + b + 3);
                    for (int q = 0; q < n; q++) sum += w[q] * pow(xi[2 * q], a) * pow(xi[2 * q + 1], b);
                    worst = fmax(worst, fabs(sum - ex) / ex);
                }
            CHECK_ABS(worst, 0, 1e-13);
            for (int q = 0; q < n; q++) CHECK(xi[2 * q] >= 0 && xi[2 * q + 1] >= 0 && xi[2 * q] + xi[2 * q + 1] <= 1);
            free(xi);
            free(w);
        }
    lcem_loop_quad_opts bad = {.degree = 13, .ev_levels = 2, .ev_degree = 4};
    const int irr[3] = {1, 0, 0};
    CHECK(lcem_loop_quad_count(irr, &bad, &err) == LCEM_ERR_INVALID && strstr(err.msg, "degree 13"));
    bad.degree = 4, bad.ev_levels = 31;
    CHECK(lcem_loop_quad_count(irr, &bad, &err) == LCEM_ERR_INVALID && strstr(err.msg, "ev_levels = 31"));
}

static lcem_trimesh *planar(lcem_meshgen_out *g)
{
    lcem_trimesh *m = NULL;
    lcem_error err;
    lcem_trimesh_opts o = {.planar = 1};
    CHECK(lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &o, &m, &err) == 0);
    return m;
}

/* the Loop tables of the lattice rectangle against core/tables.c */
static void test_structured(void)
{
    enum { NX = 6, NY = 4 };
    const double l1 = 3e-3, l2 = 1.6e-3, h1 = l1 / NX, h2 = l2 / NY;
    lcem_meshgen_out g = {0};
    g.nv = (NX + 1) * (NY + 1);
    g.xyz = calloc(3 * (size_t)g.nv, sizeof(double));
    g.tri = malloc(sizeof(int) * 6 * NX * NY);
    for (int j = 0; j <= NY; j++)
        for (int i = 0; i <= NX; i++) g.xyz[3 * (j * (NX + 1) + i)] = i * h1, g.xyz[3 * (j * (NX + 1) + i) + 1] = j * h2;
    for (int j = 0; j < NY; j++)
        for (int i = 0; i < NX; i++) {
            int a = j * (NX + 1) + i, b = a + 1, c = a + NX + 2, d = a + NX + 1, *t = g.tri + 3 * g.nt;
            t[0] = a, t[1] = b, t[2] = c, t[3] = a, t[4] = c, t[5] = d;
            g.nt += 2;
        }
    lcem_trimesh *ph = planar(&g);
    lcem_loop_net *net = NULL;
    lcem_error err;
    CHECK(ph && lcem_loop_net_create(ph, NULL, &net, &err) == 0);
    if (!net) return;
    lcem_loop_quad_opts qo = LCEM_LOOP_QUAD_DEFAULTS;
    lcem_loop_tables lt;
    CHECK(lcem_loop_tables_build(&lt, net, net->mesh->xyz, &qo, 0, &err) == 0);
    lcem_mesh sm;
    lcem_quad_rule rule;
    lcem_tables st;
    CHECK(lcem_mesh_init(&sm, l1, l2, NX, NY, &err) == 0);
    CHECK(lcem_quadrature_triangle(4, &rule, &err) == 0);
    CHECK(lcem_tables_build(&st, &sm, &rule, NULL, &err) == 0);
    double dW[4] = {0, 0, 0, 0}, sW[4] = {0, 0, 0, 0}, ddA = 0, dX = 0;
    for (int e = 0; e < net->nelem; e++) {
        int i, j, o;
        lcem_mesh_element(&sm, e, &i, &j, &o);
        int64_t nodes[12];
        lcem_mesh_patch(&sm, e, nodes);
        CHECK(lt.qoff[e + 1] - lt.qoff[e] == st.nq && lt.coff[e + 1] - lt.coff[e] == 12);
        /* the Loop local point of each structured local point, by position */
        int map[12];
        for (int k = 0; k < 12; k++) {
            int ni, nj;
            lcem_mesh_node_ij(&sm, nodes[k], &ni, &nj);
            map[k] = -1;
            for (int l = 0; l < 12; l++) {
                const double *x = net->mesh->xyz + 3 * lt.ctrl[lt.coff[e] + l];
                if (lround(x[0] / h1) == ni && lround(x[1] / h2) == nj) map[k] = l;
            }
            CHECK(map[k] >= 0);
            if (map[k] < 0) return;
        }
        const double *Ws = st.W + (size_t)lcem_tables_class(&st, e) * st.nq * 12 * LCEM_NBLOCK;
        for (int q = 0; q < st.nq; q++) {
            const double *Wl = lt.W + lt.woff[e] + (size_t)q * 12 * LCEM_LOOP_NBLOCK;
            for (int k = 0; k < 12; k++)
                for (int b = 0; b < 4; b++) {
                    dW[b] = fmax(dW[b], fabs(Wl[4 * map[k] + b] - Ws[(size_t)q * 48 + 4 * k + b]));
                    sW[b] = fmax(sW[b], fabs(Ws[(size_t)q * 48 + 4 * k + b]));
                }
            int64_t cls = lcem_tables_class(&st, e);
            ddA = fmax(ddA, fabs(lt.dA[lt.qoff[e] + q] - st.dA[cls * st.nq + q]) / st.dA[cls * st.nq + q]);
            dX = fmax(dX, fabs(lt.X[2 * (lt.qoff[e] + q)] - (i * h1 + st.X[2 * (cls * st.nq + q)])));
            dX = fmax(dX, fabs(lt.X[2 * (lt.qoff[e] + q) + 1] - (j * h2 + st.X[2 * (cls * st.nq + q) + 1])));
        }
    }
    fprintf(stderr, "rectangle vs core/tables.c: W %.1e %.1e %.1e %.1e (relative), dA %.1e, X %.1e m\n", dW[0] / sW[0],
            dW[1] / sW[1], dW[2] / sW[2], dW[3] / sW[3], ddA, dX);
    for (int b = 0; b < 4; b++) CHECK_ABS(dW[b] / sW[b], 0, 1e-13);
    CHECK_ABS(ddA, 0, 1e-13);
    CHECK_ABS(dX, 0, 1e-17);
    CHECK_REL(lt.area, l1 * l2, 1e-13);
    lcem_tables_free(&st);
    lcem_loop_tables_free(&lt);
    lcem_loop_net_destroy(&net);
    lcem_trimesh_destroy(&ph);
    lcem_meshgen_free(&g);
}

/* identity deformation of the reference itself */
static void test_identity(int n, double curv)
{
    lcem_meshgen_out g;
    lcem_error err;
    CHECK(lcem_meshgen_star(n, 4, 0.25, &g, &err) == 0);
    lcem_trimesh *ph = planar(&g);
    lcem_loop_net *net = NULL;
    CHECK(ph && lcem_loop_net_create(ph, NULL, &net, &err) == 0);
    if (!net) return;
    int nx = net->nphys + net->nghost;
    double *X = malloc(sizeof(double) * 3 * (size_t)nx);
    memcpy(X, net->mesh->xyz, sizeof(double) * 3 * (size_t)nx);
    for (int v = 0; v < nx; v++) X[3 * v + 2] = curv * (X[3 * v] * X[3 * v] + 0.5 * X[3 * v + 1] * X[3 * v + 1]);
    lcem_loop_quad_opts qo = {.degree = 4, .ev_levels = 5, .ev_degree = 4};
    lcem_loop_tables t;
    CHECK(lcem_loop_tables_build(&t, net, X, &qo, 1, &err) == 0);
    double df = 0, dl = 0, lmax = 0;
    for (int e = 0; e < t.nelem; e++) {
        int K = (int)(t.coff[e + 1] - t.coff[e]);
        for (int64_t q = t.qoff[e]; q < t.qoff[e + 1]; q++) {
            const double *W = t.W + t.woff[e] + (size_t)(q - t.qoff[e]) * K * 4;
            double P[4][3] = {{0}};
            for (int k = 0; k < K; k++)
                for (int b = 0; b < 4; b++)
                    for (int c = 0; c < 3; c++) P[b][c] += W[4 * k + b] * X[3 * t.ctrl[t.coff[e] + k] + c];
            /* Cbar = I */
            double c11 = P[1][0] * P[1][0] + P[1][1] * P[1][1] + P[1][2] * P[1][2];
            double c22 = P[2][0] * P[2][0] + P[2][1] * P[2][1] + P[2][2] * P[2][2];
            double c12 = P[1][0] * P[2][0] + P[1][1] * P[2][1] + P[1][2] * P[2][2];
            df = fmax(df, fmax(fabs(c11 - 1), fmax(fabs(c22 - 1), fabs(c12))));
            /* lap X is normal: no component along f_1, f_2 */
            double t1 = 0, t2 = 0, l2 = 0;
            for (int c = 0; c < 3; c++) t1 += P[3][c] * P[1][c], t2 += P[3][c] * P[2][c], l2 += P[3][c] * P[3][c];
            dl = fmax(dl, fmax(fabs(t1), fabs(t2)));
            lmax = fmax(lmax, sqrt(l2));
            if (curv == 0) CHECK(fabs(P[1][0] - 1) < 1e-12 && fabs(P[2][1] - 1) < 1e-12); /* the frame is (e_x, e_y) */
        }
    }
    fprintf(stderr, "valence %d, curvature %g: %lld points, max |Cbar - I| %.1e, max tangential lap X %.1e (|lap X| <= %.2g)\n",
            n, curv, (long long)t.npoints, df, dl, lmax);
    CHECK_ABS(df, 0, 1e-12);
    CHECK_ABS(dl, 0, 1e-9 * fmax(1.0, lmax));
    if (curv == 0) CHECK_ABS(lmax, 0, 1e-8);
    else CHECK(lmax > 0.1);
    /* the raw basis is kept and consistent with the position weights */
    if (t.N) CHECK(t.N[t.boff[0]] == t.W[t.woff[0]]);
    lcem_loop_tables_free(&t);
    free(X);
    lcem_loop_net_destroy(&net);
    lcem_trimesh_destroy(&ph);
    lcem_meshgen_free(&g);
}

int main(void)
{
    test_quad();
    test_structured();
    for (int n = 3; n <= 8; n += n == 3 ? 2 : 3) {
        test_identity(n, 0.0);
        test_identity(n, 0.8);
    }
    return test_summary("loop_tables");
}
