/* tests/unit/test_constraints.c - boundary conditions: accuracy of
 * positioned and clamped edges under refinement, elimination versus
 * equality constraints (KKT) on a convex problem, reaction forces of a
 * homogeneous stretch, pinning, the mean gauge of a free sheet, and clear
 * errors (strong rows); consistent corners of the joint fit; the weak
 * penalty: its derivatives, the patch test of a harmonic cubic and the
 * convergence order with four prescribed edges (Laplacian energy, where the
 * strong rows lose the order), and its reactions. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bc/constraints.h"
#include "bc/gauge.h"
#include "bc/weakbc.h"
#include "problem/problem.h"
#include "scene/scene.h"
#include "test_dense.h"
#include "test_util.h"
#include "test_weak.h"

static lcem_prob *prob_of(lcem_scene *s)
{
    lcem_prob *p = NULL;
    lcem_error err;
    if (lcem_scene_problem(s, &p, &err)) fprintf(stderr, "problem: %s\n", err.msg);
    return p;
}

static const lcem_dofmap *map_of(lcem_scene *s) { return lcem_prob_dofmap(prob_of(s)); }

/* Energy and full gradient g at x. */
static void eval_x(lcem_scene *s, const double *x, double *f, double *g)
{
    lcem_error err;
    lcem_prob_eval e = {.want = LCEM_WANT_GRAD, .grad = g};
    if (lcem_prob_eval_full(prob_of(s), x, &e, &err)) fprintf(stderr, "eval: %s\n", err.msg);
    *f = e.total;
}

static const double L1 = 10e-3, L2 = 4e-3, ANG = 80.0 * M_PI / 180.0;

/* the paper's arc (share/lcem/geometry.lua does the same in Lua) */
typedef struct arc {
    double x, sign;
} arc;
static int arc_fn(void *ud, double s, double out[3], lcem_error *err)
{
    (void)err;
    const arc *a = ud;
    double R = L2 / ANG, phi = (s - L2 / 2) / R;
    out[0] = a->x;
    out[1] = L2 / 2 + R * sin(phi);
    out[2] = a->sign * R * (cos(phi) - cos(ANG / 2));
    return 0;
}

/* A scene whose prescribed edges become constraint rows (impose = strong);
 * weak edges are tested with make_weak. */
static lcem_scene *make_impose(int nx, int ny, int impose);
static lcem_scene *make(int nx, int ny) { return make_impose(nx, ny, LCEM_IMPOSE_STRONG); }

static lcem_scene *make_impose(int nx, int ny, int impose)
{
    lcem_scene_opts o = LCEM_SCENE_OPTS_DEFAULT;
    o.cells[0] = nx;
    o.cells[1] = ny;
    o.quad_degree = 4;
    o.threads = 1;
    o.impose = impose;
    lcem_scene *s;
    lcem_error err;
    if (lcem_scene_create(&s, &o, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        exit(1);
    }
    return s;
}

static void test_edge_accuracy(int clamped)
{
    double prev = 0;
    int cells[3][2] = {{10, 4}, {20, 8}, {40, 16}};
    arc left = {0, -1}, right = {L1, 1};
    for (int k = 0; k < 3; k++) {
        lcem_scene *s = make(cells[k][0], cells[k][1]);
        lcem_error err;
        int kind = clamped ? LCEM_BC_CLAMPED : LCEM_BC_POSITIONED;
        CHECK(lcem_scene_set_edge(s, LCEM_EDGE_LEFT, kind, arc_fn, &left, NULL, NULL, &err) == 0);
        CHECK(lcem_scene_set_edge(s, LCEM_EDGE_RIGHT, kind, arc_fn, &right, NULL, NULL, &err) == 0);
        int rcs = lcem_scene_set_configuration(s, NULL, NULL, &err);
        if (rcs) fprintf(stderr, "error: %s\n", err.msg);
        CHECK(rcs == 0);
        CHECK(lcem_dofmap_residual(map_of(s), lcem_scene_x(s)) < 1e-15);
        double dmax = 0, smax = 0;
        for (int e = 0; e < 2; e++)
            for (int i = 0; i <= 400; i++) {
                double sa = L2 * i / 400.0, p[3], dn[3], g[3];
                lcem_edge_trace(lcem_scene_mesh(s), e, lcem_scene_x(s), sa, p, dn);
                arc_fn(e ? (void *)&right : (void *)&left, sa, g, &err);
                double d = sqrt(pow(p[0] - g[0], 2) + pow(p[1] - g[1], 2) + pow(p[2] - g[2], 2));
                if (d > dmax) dmax = d;
                double ref[3] = {e ? -1.0 : 1.0, 0, 0};
                double ds = sqrt(pow(dn[0] - ref[0], 2) + pow(dn[1] - ref[1], 2) + pow(dn[2] - ref[2], 2));
                if (ds > smax) smax = ds;
            }
        fprintf(stderr, "%s arc %dx%d: max |trace - gamma| = %.3e m", clamped ? "clamped" : "positioned",
                cells[k][0], cells[k][1], dmax);
        if (clamped) fprintf(stderr, ", max slope error %.3e", smax);
        if (k) fprintf(stderr, ", order %.2f", log(prev / dmax) / log(2.0));
        fprintf(stderr, "\n");
        if (k) CHECK(log(prev / dmax) / log(2.0) > 3.0);
        prev = dmax;
        lcem_scene_destroy(&s);
    }
    CHECK(prev < 1e-8);
}

/* ---- convex problem: elimination versus KKT ---------------------------------- */

static int k_convex(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    /* w = 1e-8 |lap x|^2 + |x - (X1, X2, 0)|^2 */
    for (size_t q = 0; q < in->n; q++) {
        const double *u = in->u + q * 6, *X = in->X + 2 * q;
        double dx[3] = {u[0] - X[0], u[1] - X[1], u[2]};
        out->w[q] = 1e-8 * (u[3] * u[3] + u[4] * u[4] + u[5] * u[5]) + dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
        if (out->dw)
            for (int c = 0; c < 3; c++) {
                out->dw[q * 6 + c] = 2 * dx[c];
                out->dw[q * 6 + 3 + c] = 2e-8 * u[3 + c];
            }
        if (out->d2w) {
            memset(out->d2w + q * 36, 0, 36 * sizeof(double));
            for (int c = 0; c < 3; c++) {
                out->d2w[q * 36 + c * 6 + c] = 2;
                out->d2w[q * 36 + (3 + c) * 6 + 3 + c] = 2e-8;
            }
        }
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
static const lcem_energy_ops ops_convex = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "convex", "test", NULL, 0,
                                           LCEM_IN_POS | LCEM_IN_LAPX, LCEM_ENERGY_HESSIAN, k_create, k_destroy,
                                           k_convex, NULL, 0, NULL};

static void dense_from_upper(int n, const int *cp, const int *ri, const double *v, double *D)
{
    memset(D, 0, sizeof(double) * (size_t)n * n);
    for (int c = 0; c < n; c++)
        for (int p = cp[c]; p < cp[c + 1]; p++) {
            D[ri[p] * n + c] += v[p];
            if (ri[p] != c) D[c * n + ri[p]] += v[p];
        }
}

static void test_elimination_vs_kkt(void)
{
    lcem_scene *s = make(5, 3);
    lcem_error err;
    arc left = {0, -1}, right = {L1, 1};
    lcem_scene_add_term(s, "convex", &ops_convex, NULL, NULL, NULL, &err);
    lcem_scene_set_edge(s, LCEM_EDGE_LEFT, LCEM_BC_POSITIONED, arc_fn, &left, NULL, NULL, &err);
    lcem_scene_set_edge(s, LCEM_EDGE_RIGHT, LCEM_BC_CLAMPED, arc_fn, &right, NULL, NULL, &err);
    CHECK(lcem_scene_set_configuration(s, NULL, NULL, &err) == 0);
    const lcem_reduced *red = lcem_prob_reduced(prob_of(s), &err);
    const lcem_pattern *pat = lcem_prob_pattern(prob_of(s), &err);
    CHECK(red != NULL && pat != NULL);
    const lcem_dofmap *d = map_of(s);
    int n = (int)d->n_free, N = (int)d->n_full, m = (int)d->m;
    /* reduced: the quadratic's minimiser z = z0 - H^-1 g */
    double *z = malloc(sizeof(double) * n), *g = malloc(sizeof(double) * N), *gz = malloc(sizeof(double) * n);
    double *Hr = malloc(sizeof(double) * red->nnz), *D = malloc(sizeof(double) * (size_t)n * n);
    double *hfull = malloc(sizeof(double) * (size_t)pat->nnz);
    double f;
    eval_x(s, lcem_scene_x(s), &f, g);
    lcem_dofmap_reduce(d, g, gz);
    lcem_dofmap_restrict(d, lcem_scene_x(s), z);
    lcem_assembler a;
    lcem_prob_assembler(prob_of(s), &a);
    double e[LCEM_MAX_TERMS];
    lcem_asm_out out = {.energy = e, .grad = g, .hval = hfull, .hflags = 0, .elem_energy = NULL, .admissible = 1,
                        .bad_element = -1};
    CHECK(lcem_assemble(&a, lcem_scene_x(s), &out, &err) == 0);
    lcem_reduced_apply(red, hfull, Hr);
    dense_from_upper(n, red->colptr, red->rowind, Hr, D);
    CHECK(test_dense_solve(n, D, gz) == 0);
    for (int k = 0; k < n; k++) z[k] -= gz[k];
    double *xr = malloc(sizeof(double) * N);
    lcem_dofmap_expand(d, z, xr);
    /* full: [H A^T; A 0] [dx; lam] = [-g; b - A x0] */
    int K = N + m;
    double *KKT = calloc((size_t)K * K, sizeof(double)), *rhs = calloc((size_t)K, sizeof(double));
    double *Hf = malloc(sizeof(double) * (size_t)N * N);
    dense_from_upper(N, pat->colptr, pat->rowind, hfull, Hf);
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) KKT[(size_t)i * K + j] = Hf[(size_t)i * N + j];
    for (int r = 0; r < m; r++)
        for (int q = d->rowptr[r]; q < d->rowptr[r + 1]; q++) {
            KKT[(size_t)(N + r) * K + d->colind[q]] = d->val[q];
            KKT[(size_t)d->colind[q] * K + N + r] = d->val[q];
        }
    eval_x(s, lcem_scene_x(s), &f, g);
    for (int i = 0; i < N; i++) rhs[i] = -g[i];
    for (int r = 0; r < m; r++) {
        double ax = 0;
        for (int q = d->rowptr[r]; q < d->rowptr[r + 1]; q++) ax += d->val[q] * lcem_scene_x(s)[d->colind[q]];
        rhs[N + r] = d->b[r] - ax;
    }
    CHECK(test_dense_solve(K, KKT, rhs) == 0);
    double dmax = 0, scale = 0;
    for (int i = 0; i < N; i++) {
        double xk = lcem_scene_x(s)[i] + rhs[i];
        if (fabs(xk - xr[i]) > dmax) dmax = fabs(xk - xr[i]);
        if (fabs(xr[i]) > scale) scale = fabs(xr[i]);
    }
    fprintf(stderr, "elimination vs KKT: max |x_elim - x_kkt| = %.3e (scale %.3e), %d free, %d constraints\n",
            dmax, scale, n, m);
    CHECK(dmax <= 1e-10 * scale);
    /* the multipliers are the gradient at the pivots: reactions */
    eval_x(s, xr, &f, g);
    double lmax = 0, lerr = 0;
    for (int r = 0; r < m; r++) {
        double lam = -rhs[N + r]; /* KKT sign: H dx + A^T lam' = -g  ->  g = -A^T lam' */
        lerr = fmax(lerr, fabs(lam - g[d->row_dof[r]]));
        lmax = fmax(lmax, fabs(lam));
    }
    fprintf(stderr, "multipliers vs gradient at pivots: max diff %.3e (scale %.3e)\n", lerr, lmax);
    CHECK(lerr <= 1e-8 * lmax);
    free(z);
    free(g);
    free(gz);
    free(Hr);
    free(D);
    free(hfull);
    free(xr);
    free(KKT);
    free(rhs);
    free(Hf);
    lcem_scene_destroy(&s);
}

/* ---- reactions of a homogeneous stretch -------------------------------------- */

static double LAM1 = 1.1, LAM2 = 0.95;
static int line_fn(void *ud, double s, double out[3], lcem_error *err)
{
    (void)err;
    int e = *(const int *)ud;
    switch (e) {
    case 0: out[0] = 0; out[1] = LAM2 * s; break;
    case 1: out[0] = LAM1 * L1; out[1] = LAM2 * s; break;
    case 2: out[0] = LAM1 * s; out[1] = 0; break;
    default: out[0] = LAM1 * s; out[1] = LAM2 * L2; break;
    }
    out[2] = 0;
    return 0;
}
static int map_stretch(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud;
    (void)err;
    out[0] = LAM1 * X[0];
    out[1] = LAM2 * X[1];
    out[2] = 0;
    return 0;
}
/* neo-Hookean-like W = (C11 + C22 - 2)/2 - log(det)/2 + C12^2 (shear), stress S = dW/dC */
static int k_nh(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *C = in->u + 3 * q;
        double det = C[0] * C[1] - C[2] * C[2];
        out->w[q] = det > 0 ? 0.5 * (C[0] + C[1] - 2) - 0.5 * log(det) + C[2] * C[2] : INFINITY;
        if (out->dw) {
            out->dw[3 * q] = 0.5 - 0.5 * C[1] / det;
            out->dw[3 * q + 1] = 0.5 - 0.5 * C[0] / det;
            out->dw[3 * q + 2] = C[2] / det + 2 * C[2];
        }
    }
    return 0;
}
static const lcem_energy_ops ops_nh = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "nh", "test", NULL, 0,
                                       LCEM_IN_CBAR, 0, k_create, k_destroy, k_nh, NULL, 0, NULL};

static void test_reactions(void)
{
    lcem_scene *s = make(8, 4);
    lcem_error err;
    static int ids[4] = {0, 1, 2, 3};
    lcem_scene_add_term(s, "nh", &ops_nh, NULL, NULL, NULL, &err);
    for (int e = 0; e < 4; e++)
        CHECK(lcem_scene_set_edge(s, (lcem_edge)e, LCEM_BC_POSITIONED, line_fn, &ids[e], NULL, NULL, &err) == 0);
    CHECK(lcem_scene_set_configuration(s, map_stretch, NULL, &err) == 0);
    for (int e = 0; e < 4; e++) {
        double dmax = 0, L = e < 2 ? L2 : L1;
        for (int i = 0; i <= 200; i++) {
            double sa = L * i / 200.0, p[3], dn[3], g[3];
            lcem_edge_trace(lcem_scene_mesh(s), e, lcem_scene_x(s), sa, p, dn);
            line_fn(&ids[e], sa, g, &err);
            for (int c = 0; c < 3; c++) dmax = fmax(dmax, fabs(p[c] - g[c]));
        }
        fprintf(stderr, "homogeneous stretch: edge %d trace error %.3e m\n", e, dmax);
        CHECK(dmax < 1e-12); /* relative 1e-10 of the sheet size */
    }
    lcem_eval_result r;
    CHECK(lcem_scene_evaluate(s, &r, NULL, &err) == 0);
    fprintf(stderr, "homogeneous stretch: gnorm %.3e (should vanish), corner mismatch %.3e m\n", r.gnorm,
            map_of(s)->mismatch);
    CHECK(r.gnorm < 1e-8);
    double R[LCEM_NREACTION][3];
    CHECK(lcem_scene_reactions(s, R, &err) == 0);
    for (int c = 0; c < 3; c++) CHECK_ABS(R[0][c] + R[1][c] + R[2][c] + R[3][c], 0.0, 1e-11); /* balance, forces ~1e-3 N */
    lcem_scene_destroy(&s);

    /* uniaxial stretch, top and bottom free: S22 = 0 needs lam2 = 1 for this
     * W, so the homogeneous state is the equilibrium; the traction on the
     * right edge is P e1 = 2 F S e1 and its total is P11 times the edge's
     * reference length */
    LAM2 = 1.0;
    s = make(8, 4);
    lcem_scene_add_term(s, "nh", &ops_nh, NULL, NULL, NULL, &err);
    lcem_scene_set_edge(s, LCEM_EDGE_LEFT, LCEM_BC_POSITIONED, line_fn, &ids[0], NULL, NULL, &err);
    lcem_scene_set_edge(s, LCEM_EDGE_RIGHT, LCEM_BC_POSITIONED, line_fn, &ids[1], NULL, NULL, &err);
    CHECK(lcem_scene_set_configuration(s, map_stretch, NULL, &err) == 0);
    CHECK(lcem_scene_evaluate(s, &r, NULL, &err) == 0);
    CHECK(r.gnorm < 1e-8);
    CHECK(lcem_scene_reactions(s, R, &err) == 0);
    double S11 = 0.5 - 0.5 / (LAM1 * LAM1), fx = 2 * LAM1 * S11 * L2;
    fprintf(stderr, "uniaxial stretch %.2f: gnorm %.3e, right-edge reaction %.15e N, exact P11 l2 = %.15e N\n", LAM1,
            r.gnorm, R[1][0], fx);
    CHECK_ABS(R[1][0], fx, 1e-9 * fx);
    CHECK_ABS(R[0][0], -fx, 1e-9 * fx);
    CHECK_ABS(R[1][1], 0.0, 1e-9 * fx);
    CHECK_ABS(R[1][2], 0.0, 1e-9 * fx);
    LAM2 = 0.95;
    lcem_scene_destroy(&s);
}

static void test_errors_and_pinning(void)
{
    lcem_scene *s = make(6, 4);
    lcem_error err;
    arc left = {0, 1};
    static int bottom = 2;
    CHECK(lcem_scene_set_edge(s, LCEM_EDGE_LEFT, LCEM_BC_POSITIONED, arc_fn, &left, NULL, NULL, &err) == 0);
    CHECK(lcem_scene_set_edge(s, LCEM_EDGE_LEFT, LCEM_BC_CLAMPED, arc_fn, &left, NULL, NULL, &err) != 0);
    CHECK(strstr(err.msg, "left edge is prescribed twice") != NULL);
    /* the stretch's bottom line starts at (0,0,0); the arc at (0, 0.1586e-3, 0) */
    CHECK(lcem_scene_set_edge(s, LCEM_EDGE_BOTTOM, LCEM_BC_POSITIONED, line_fn, &bottom, NULL, NULL, &err) == 0);
    CHECK(lcem_scene_build_constraints(s, &err) != 0);
    fprintf(stderr, "expected error: %s\n", err.msg);
    CHECK(strstr(err.msg, "contradictory constraints") != NULL);
    lcem_scene_destroy(&s);

    s = make(6, 4);
    CHECK(lcem_scene_set_pinning(s, 1, &err) == 0);
    CHECK(lcem_scene_build_constraints(s, &err) == 0);
    CHECK(map_of(s)->m == 6 + 6); /* 3-2-1 pinning + two unused ghost corners */
    lcem_scene_destroy(&s);
}

/* a non-rigid shape: stretched, sheared and bent out of plane, asymmetrically */
static int map_bent(void *ud, const double X[2], double x[3], lcem_error *err)
{
    (void)ud, (void)err;
    x[0] = 1.05 * X[0] + 0.1 * X[1];
    x[1] = 0.97 * X[1];
    x[2] = 0.2 * X[0] * X[0] / L1 + 0.05 * X[0] * X[1] / L2;
    return 0;
}

/* x <- Q x + c: a rotation by 0.7 rad about (1, 2, 3)/|.|, then a shift */
static void move_rigidly(int64_t n, double *x)
{
    double a[3] = {1, 2, 3}, na = sqrt(14.0), c = cos(0.7), sn = sin(0.7);
    for (int k = 0; k < 3; k++) a[k] /= na;
    const double shift[3] = {3e-3, -1e-3, 2e-3};
    for (int64_t i = 0; i < n; i++) {
        double *v = x + 3 * i, d = a[0] * v[0] + a[1] * v[1] + a[2] * v[2];
        double cr[3] = {a[1] * v[2] - a[2] * v[1], a[2] * v[0] - a[0] * v[2], a[0] * v[1] - a[1] * v[0]};
        for (int k = 0; k < 3; k++) v[k] = v[k] * c + cr[k] * sn + a[k] * d * (1 - c) + shift[k];
    }
}

static double dist(const double *x, int64_t i, int64_t j)
{
    double d = 0;
    for (int k = 0; k < 3; k++) d += (x[3 * i + k] - x[3 * j + k]) * (x[3 * i + k] - x[3 * j + k]);
    return sqrt(d);
}

/* The mean gauge: its conditions hold after placing, the placing is rigid,
 * and the placed sheet does not depend on where the sheet was (the point of
 * a gauge: only the shape decides the result). */
static void test_mean_gauge(void)
{
    lcem_scene *s = make(8, 6);
    lcem_error err;
    CHECK(lcem_scene_gauge_floats(s) == 1); /* the default for a free sheet */
    CHECK(lcem_scene_set_configuration(s, map_bent, NULL, &err) == 0);
    const int64_t n = lcem_scene_ncontrol(s);
    const double *w = lcem_scene_lumped(s), *X = lcem_scene_reference(s);
    double *a = malloc(sizeof(double) * 3 * (size_t)n), *b = malloc(sizeof(double) * 3 * (size_t)n);
    CHECK(a && b);
    memcpy(a, lcem_scene_configuration(s), sizeof(double) * 3 * (size_t)n);
    /* the pins hold the configuration where it is: applying the constraints
     * moves no used control point (the pins at the reference would) */
    CHECK(lcem_scene_apply_constraints(s, &err) == 0);
    CHECK(map_of(s)->m == 6 + 6);
    double moved = 0;
    for (int64_t i = 0; i < 3 * n; i++)
        if (w[i / 3] > 0) moved = fmax(moved, fabs(a[i] - lcem_scene_configuration(s)[i]));
    CHECK(moved == 0);
    memcpy(b, a, sizeof(double) * 3 * (size_t)n);
    move_rigidly(n, b);
    double disp[3], rot[3];
    lcem_gauge_residual(n, w, X, b, disp, rot);
    CHECK(fabs(disp[0]) + fabs(disp[1]) + fabs(disp[2]) > 1e-3); /* it was moved */
    const double d0 = dist(b, n / 3, 2 * n / 3);
    lcem_gauge_mean(n, w, X, a, NULL);
    lcem_gauge_mean(n, w, X, b, NULL);
    lcem_gauge_residual(n, w, X, b, disp, rot);
    for (int k = 0; k < 3; k++) {
        CHECK(fabs(disp[k]) < 1e-15);
        CHECK(fabs(rot[k]) < 1e-13 * L1 * L1);
    }
    CHECK(fabs(dist(b, n / 3, 2 * n / 3) - d0) < 1e-14);
    double dmax = 0;
    for (int64_t i = 0; i < 3 * n; i++)
        if (w[i / 3] > 0) dmax = fmax(dmax, fabs(a[i] - b[i]));
    CHECK(dmax < 1e-14);
    free(a);
    free(b);
    /* the pins and a prescribed edge turn it off */
    CHECK(lcem_scene_set_pinning(s, 1, &err) == 0);
    CHECK(lcem_scene_gauge_floats(s) == 0 && lcem_scene_has_support(s));
    CHECK(lcem_scene_set_pinning(s, 0, &err) == 0);
    arc left = {0, 1};
    CHECK(lcem_scene_set_edge(s, LCEM_EDGE_LEFT, LCEM_BC_POSITIONED, arc_fn, &left, NULL, NULL, &err) == 0);
    CHECK(lcem_scene_gauge_floats(s) == 0);
    lcem_scene_destroy(&s);
    /* gauge = none: the rigid motions stay free */
    lcem_scene_opts o = LCEM_SCENE_OPTS_DEFAULT;
    o.cells[0] = 4, o.cells[1] = 2, o.gauge = LCEM_GAUGE_NONE;
    CHECK(lcem_scene_create(&s, &o, &err) == 0);
    CHECK(lcem_scene_gauge_floats(s) == 0 && !lcem_scene_has_support(s));
    lcem_scene_destroy(&s);
    o.pin = 1;
    CHECK(lcem_scene_create(&s, &o, &err) != 0);
    CHECK(strstr(err.msg, "contradict") != NULL);
}

/* ---- corners and the weak penalty ---------------------------------------------- */

/* z = A (a^3 - 3 a b^2), a = X1/L1, b = X2/L1: a harmonic cubic, exactly in
 * the spline space (|lap x|^2 integrates to 0); EXPK != 0: the harmonic
 * A exp(k (X1 - L1)) cos(k X2) instead (smooth, not a spline); BIHARM: the
 * biharmonic cubic A (a^3 + b^3), in the spline space but not harmonic
 * (lap z = 6 A (X1 + X2) / L1^3: a bending moment at every edge) */
static double EXPK = 0;
static int BIHARM = 0;
static const double AMP = 1e-3;
static void harmonic(const double X[2], double out[3])
{
    const double A = AMP;
    double a = X[0] / L1, b = X[1] / L1;
    out[0] = X[0];
    out[1] = X[1];
    out[2] = BIHARM ? A * (a * a * a + b * b * b)
             : EXPK ? A * exp(EXPK * (X[0] - L1)) * cos(EXPK * X[1])
                    : A * (a * a * a - 3 * a * b * b);
}
/* BIHARM: the derivative of the map along edge e's inward normal (the
 * clamped slope) */
static int biharm_slope(void *ud, double s, double out[3], lcem_error *err)
{
    (void)err;
    int e = *(const int *)ud;
    double X[2] = {e == 0 ? 0 : e == 1 ? L1 : s, e == 2 ? 0 : e == 3 ? L2 : s};
    double sign = e == 0 || e == 2 ? 1.0 : -1.0, t = e < 2 ? X[0] / L1 : X[1] / L1;
    out[0] = e < 2 ? sign : 0;
    out[1] = e < 2 ? 0 : sign;
    out[2] = sign * 3 * AMP * t * t / L1;
    return 0;
}
static int harmonic_map(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud;
    (void)err;
    harmonic(X, out);
    return 0;
}
static int harmonic_edge(void *ud, double s, double out[3], lcem_error *err)
{
    (void)err;
    int e = *(const int *)ud;
    double X[2] = {e == 0 ? 0 : e == 1 ? L1 : s, e == 2 ? 0 : e == 3 ? L2 : s};
    harmonic(X, out);
    return 0;
}
/* w = |lap x|^2 (1 J per m^2 of (1/m)^2): declares LCEM_IN_LAPX */
static int k_lap(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *u = in->u + 3 * q;
        out->w[q] = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        if (out->dw)
            for (int c = 0; c < 3; c++) out->dw[3 * q + c] = 2 * u[c];
        if (out->d2w) {
            memset(out->d2w + 9 * q, 0, 9 * sizeof(double));
            for (int c = 0; c < 3; c++) out->d2w[9 * q + 4 * c] = 2;
        }
    }
    return 0;
}
static const lcem_energy_ops ops_lap = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "lap", "test", NULL, 0,
                                        LCEM_IN_LAPX, LCEM_ENERGY_HESSIAN, k_create, k_destroy, k_lap, NULL, 0, NULL};

static void trace_error(lcem_scene *s, double *emax)
{
    static int ids[4] = {0, 1, 2, 3};
    lcem_error err;
    *emax = 0;
    for (int e = 0; e < 4; e++) {
        double L = e < 2 ? L2 : L1;
        for (int i = 0; i <= 400; i++) {
            double sa = L * i / 400.0, p[3], dn[3], g[3];
            lcem_edge_trace(lcem_scene_mesh(s), e, lcem_scene_x(s), sa, p, dn);
            harmonic_edge(&ids[e], sa, g, &err);
            for (int c = 0; c < 3; c++) *emax = fmax(*emax, fabs(p[c] - g[c]));
        }
    }
}

/* Strong rows, four positioned edges: the joint fit reproduces a cubic's
 * traces, corners included, to the refinement's stopping precision (1e-7 of
 * the amplitude; fitted one edge after the other, the later edge's rows at
 * a corner were dropped and its trace there was off by 4.6e-6 m, 5e-3 of
 * the amplitude, on 10 x 4 cells); every dropped relation is implied, none
 * disagrees. */
static void test_corner_fit(void)
{
    static int ids[4] = {0, 1, 2, 3};
    EXPK = 0;
    for (int k = 0; k < 3; k++) {
        lcem_scene *s = make(10 << k, 4 << k);
        lcem_error err;
        for (int e = 0; e < 4; e++)
            CHECK(lcem_scene_set_edge(s, (lcem_edge)e, LCEM_BC_POSITIONED, harmonic_edge, &ids[e], NULL, NULL, &err) ==
                  0);
        CHECK(lcem_scene_set_configuration(s, NULL, NULL, &err) == 0);
        double emax;
        trace_error(s, &emax);
        fprintf(stderr, "strong corners %dx%d: max |trace - cubic| = %.3e m, corner mismatch %.3e m, %ld implied rows\n",
                10 << k, 4 << k, emax, map_of(s)->mismatch, map_of(s)->dropped);
        CHECK(emax < 1e-10); /* the cubic's amplitude is 1e-3 m */
        CHECK(map_of(s)->mismatch < 1e-10);
        CHECK(map_of(s)->dropped == 36); /* 3 per corner and coordinate */
        lcem_scene_destroy(&s);
    }
}

/* The penalty's gradient and Hessian against central differences of its
 * energy (the problem adds them to every evaluation of a scene with weak edges). */
static void test_weak_derivatives(void)
{
    static int ids[4] = {0, 1, 2, 3};
    lcem_scene *s = make_impose(5, 3, LCEM_IMPOSE_WEAK);
    lcem_error err;
    EXPK = 300;
    CHECK(lcem_scene_set_edge(s, LCEM_EDGE_LEFT, LCEM_BC_CLAMPED, harmonic_edge, &ids[0], NULL, NULL, &err) == 0);
    CHECK(lcem_scene_set_edge(s, LCEM_EDGE_RIGHT, LCEM_BC_POSITIONED, harmonic_edge, &ids[1], NULL, NULL, &err) == 0);
    CHECK(lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err) >= 0);
    CHECK(lcem_scene_set_configuration(s, harmonic_map, NULL, &err) == 0);
    const lcem_pattern *pat = lcem_prob_pattern(prob_of(s), &err);
    CHECK(pat != NULL);
    lcem_weak *w = pat ? map_of(s)->weak : NULL;
    CHECK(w != NULL);
    if (!w) {
        lcem_scene_destroy(&s);
        return;
    }
    /* scale it by a unit diagonal, then perturb x off the curves */
    const lcem_mesh *mesh = lcem_scene_mesh(s);
    const int64_t N = 3 * mesh->nnodes;
    double *ones = malloc(sizeof(double) * N), *x = malloc(sizeof(double) * N);
    for (int64_t k = 0; k < N; k++) ones[k] = 1;
    CHECK(lcem_weak_scale(w, mesh->nnodes, ones, &err) == 0);
    for (int64_t k = 0; k < N; k++) x[k] = lcem_scene_x(s)[k] + 1e-5 * sin(1.7 * k);
    CHECK(weak_fd_check(w, N, pat, x, "rectangle"));
    free(ones);
    free(x);
    lcem_scene_destroy(&s);
}

/* Minimise |lap x|^2 over the free control points with four edges from the
 * map of harmonic() (positioned, or clamped with BIHARM's slopes): one Newton
 * step (the energy is quadratic), dense. */
static double solve_harmonic(int nx, int ny, int impose)
{
    static int ids[4] = {0, 1, 2, 3};
    lcem_scene *s = make_impose(nx, ny, impose);
    lcem_error err;
    for (int e = 0; e < 4; e++)
        CHECK(lcem_scene_set_edge(s, (lcem_edge)e, BIHARM ? LCEM_BC_CLAMPED : LCEM_BC_POSITIONED, harmonic_edge,
                                  &ids[e], BIHARM ? biharm_slope : NULL, BIHARM ? &ids[e] : NULL, &err) == 0);
    CHECK(lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err) >= 0);
    CHECK(lcem_scene_set_configuration(s, NULL, NULL, &err) == 0);
    const lcem_reduced *red = lcem_prob_reduced(prob_of(s), &err);
    CHECK(red != NULL);
    const lcem_dofmap *d = map_of(s);
    int n = (int)d->n_free;
    double *gz = malloc(sizeof(double) * n), *z = malloc(sizeof(double) * n);
    double *Hr = malloc(sizeof(double) * red->nnz), *D = malloc(sizeof(double) * (size_t)n * n);
    /* through the problem: the weak penalty is part of every evaluation */
    lcem_dofmap_restrict(d, lcem_scene_x(s), z);
    lcem_prob_eval ev = {.want = LCEM_WANT_HESS, .grad = gz, .hess = Hr};
    CHECK(lcem_prob_eval_free(prob_of(s), z, &ev, &err) == 0);
    dense_from_upper(n, red->colptr, red->rowind, Hr, D);
    CHECK(test_dense_solve(n, D, gz) == 0);
    for (int k = 0; k < n; k++) z[k] -= gz[k];
    lcem_dofmap_expand(d, z, lcem_scene_x(s));
    lcem_eval_result r;
    CHECK(lcem_scene_evaluate(s, &r, NULL, &err) == 0);
    free(gz);
    free(z);
    free(Hr);
    free(D);
    lcem_scene_destroy(&s);
    return r.term[0];
}

/* The weak edges keep the order of the basis where strong rows lose it:
 * the harmonic cubic is reproduced (energy 0: the patch test; strong rows
 * pin its trace-invisible strip modes and leave 1e-2 of the energy scale
 * 0.14 J), and the smooth harmonic converges at order 4. */
static void test_weak_order(void)
{
    EXPK = 0;
    double ec = solve_harmonic(10, 4, LCEM_IMPOSE_WEAK), es = solve_harmonic(10, 4, LCEM_IMPOSE_STRONG);
    fprintf(stderr, "harmonic cubic, 10x4, four positioned edges: |lap x|^2 energy weak %.3e J, strong %.3e J\n", ec, es);
    CHECK(ec < 1e-20);
    CHECK(es > 1e-4); /* the defect the penalty removes (not a requirement, a witness) */
    EXPK = 300;
    double e1 = solve_harmonic(10, 4, LCEM_IMPOSE_WEAK), e2 = solve_harmonic(20, 8, LCEM_IMPOSE_WEAK);
    double p = log(e1 / e2) / log(2.0);
    fprintf(stderr, "harmonic exp, four positioned edges, weak: %.4e J (10x4), %.4e J (20x8), order %.2f\n", e1, e2, p);
    CHECK(p > 3.5);
    EXPK = 0;
}

/* Four weakly clamped edges, the biharmonic cubic: the map is in the spline
 * space and minimises |lap x|^2 under its own traces and slopes, so the
 * error is the penalty's alone.  The slope's dual is the moment 2 lap x,
 * O(1) at the edge: a slope penalty scaled like the terms' Hessian (~1/h)
 * shifts the energy at order 1 asymptotically (measured with that scaling,
 * beta 1000: order 2.28 between 10x4 and 20x8, this check fails); scaled
 * with (L_e/h)^2 more (weakbc.h), at order 3 like the trace's (3.05). */
static void test_weak_clamped_order(void)
{
    BIHARM = 1;
    const double A = AMP;
    const double exact = 36 * A * A / pow(L1, 6) *
                         (L1 * L1 * L1 * L2 / 3 + L1 * L2 * L2 * L2 / 3 + L1 * L1 * L2 * L2 / 2);
    double es = solve_harmonic(10, 4, LCEM_IMPOSE_STRONG);
    double e1 = solve_harmonic(10, 4, LCEM_IMPOSE_WEAK), e2 = solve_harmonic(20, 8, LCEM_IMPOSE_WEAK);
    double d1 = fabs(e1 - exact) / exact, d2 = fabs(e2 - exact) / exact, p = log(d1 / d2) / log(2.0);
    fprintf(stderr,
            "biharmonic cubic, four clamped edges: exact %.6e J, strong %.6e J (10x4); weak %.6e J (10x4, rel. error "
            "%.2e), %.6e J (20x8, %.2e), order %.2f\n",
            exact, es, e1, d1, e2, d2, p);
    CHECK(fabs(es - exact) <= 1e-6 * exact); /* the strong fit reproduces a cubic: the reference is right */
    CHECK(d1 < 1e-2);
    CHECK(p > 2.5);
    BIHARM = 0;
}

int main(void)
{
    test_edge_accuracy(0);
    test_edge_accuracy(1);
    test_elimination_vs_kkt();
    test_reactions();
    test_errors_and_pinning();
    test_mean_gauge();
    test_corner_fit();
    test_weak_derivatives();
    test_weak_order();
    test_weak_clamped_order();
    return test_summary("test_constraints");
}
