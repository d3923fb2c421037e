/* tests/unit/test_assembly.c - the discretisation end to end, with energy
 * kernels defined here (no plugins): exact area, polynomial reproduction of
 * the kinematic blocks (the second derivatives x_ab of LCEM_IN_D2X too, and
 * x_11 + x_22 = lap x on a curved reference), exact int |lap x|^2 for
 * quadratic fields, the Laplacian energy of a cylinder under refinement,
 * L2-projection order, Taylor tests of the assembled chain rule (with a
 * term of f and x_ab), bit-identical threads, and the nodal scalar
 * reference operator against the LCEM_HESS_SCALAR Hessian. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/assembly.h"
#include "solve/check.h"
#include "fem/mass.h"
#include "fem/pattern.h"
#include "scene/scene.h"
#include "problem/problem.h"
#include "test_kernels.h"
#include "test_util.h"

/* ---- local kernels ---------------------------------------------------------- */

/* A cubic map and its derivatives. */
static void cubic(const double X[2], double x[3], double d1[3], double d2[3], double lap[3])
{
    double a = X[0], b = X[1];
    x[0] = a + 0.3 * a * a * b - 0.2 * b * b * b;
    x[1] = b + 0.1 * a * a * a + 0.5 * a * b;
    x[2] = 0.7 * a * a - 0.4 * a * b * b + 0.2;
    d1[0] = 1 + 0.6 * a * b;
    d1[1] = 0.3 * a * a + 0.5 * b;
    d1[2] = 1.4 * a - 0.4 * b * b;
    d2[0] = 0.3 * a * a - 0.6 * b * b;
    d2[1] = 1 + 0.5 * a;
    d2[2] = -0.8 * a * b;
    lap[0] = 0.6 * b - 1.2 * b;
    lap[1] = 0.6 * a;
    lap[2] = 1.4 - 0.8 * a;
}

static int map_cubic(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud;
    (void)err;
    double d1[3], d2[3], l[3];
    cubic(X, out, d1, d2, l);
    return 0;
}

/* w = |x - q|^2 + |f1 - q_1|^2 + |f2 - q_2|^2 + |lap - lap q|^2: zero iff the
 * spline reproduces the cubic and its derivatives at every point. */
static int k_repro(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *u = in->u + q * in->nin;
        double x[3], d1[3], d2[3], l[3], w = 0;
        cubic(in->X + 2 * q, x, d1, d2, l);
        for (int c = 0; c < 3; c++) {
            w += pow(u[c] - x[c], 2) + pow(u[3 + c] - d1[c], 2) + pow(u[6 + c] - d2[c], 2) +
                 pow(u[9 + c] - l[c], 2);
        }
        out->w[q] = w;
        if (out->dw) memset(out->dw + q * in->nin, 0, sizeof(double) * (size_t)in->nin);
    }
    return 0;
}

/* The cubic's second derivatives x_11, x_12, x_22 (9 numbers). */
static void cubic_d2(const double X[2], double D[9])
{
    double a = X[0], b = X[1];
    const double v[9] = {0.6 * b, 0.6 * a, 1.4, 0.6 * a, 0.5, -0.8 * b, -1.2 * b, 0.0, -0.8 * a};
    memcpy(D, v, sizeof v);
}

/* w = |x - q|^2 + sum_ab |x_ab - q_ab|^2 + |lap x - x_11 - x_22|^2, inputs
 * POS, LAPX, D2X: zero iff x_ab reproduces the cubic's and its trace is the
 * Laplacian block. */
static int k_repro2(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *u = in->u + q * in->nin, *L = u + 3, *D = u + 6;
        double x[3], d1[3], d2[3], l[3], dd[9], w = 0;
        cubic(in->X + 2 * q, x, d1, d2, l);
        cubic_d2(in->X + 2 * q, dd);
        for (int c = 0; c < 3; c++) w += pow(u[c] - x[c], 2) + pow(L[c] - D[c] - D[6 + c], 2);
        for (int i = 0; i < 9; i++) w += pow(D[i] - dd[i], 2);
        out->w[q] = w;
        if (out->dw) memset(out->dw + q * in->nin, 0, sizeof(double) * (size_t)in->nin);
    }
    return 0;
}

/* w = |lap x - x_11 - x_22|^2 (inputs LAPX, D2X), for the curved reference. */
static int k_trace(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *u = in->u + q * in->nin, *L = u, *D = u + 3;
        double w = 0;
        for (int c = 0; c < 3; c++) w += pow(L[c] - D[c] - D[6 + c], 2);
        out->w[q] = w;
        if (out->dw) memset(out->dw + q * in->nin, 0, sizeof(double) * (size_t)in->nin);
    }
    return 0;
}

/* A bending-like kernel of f and x_ab (inputs GRAD, D2X; u = f1, f2, x_11,
 * x_12, x_22): w = s^2 + |x_11|^2 |f2|^2 + (x_12 . f2) with s = f1 . x_22, so
 * that every block pair of the core's chain rule for D2X is exercised. */
static int k_d2(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *u = in->u + q * 15, *f1 = u, *f2 = u + 3, *x11 = u + 6, *x12 = u + 9, *x22 = u + 12;
        const double s = f1[0] * x22[0] + f1[1] * x22[1] + f1[2] * x22[2];
        const double a = x11[0] * x11[0] + x11[1] * x11[1] + x11[2] * x11[2];
        const double b = f2[0] * f2[0] + f2[1] * f2[1] + f2[2] * f2[2];
        out->w[q] = s * s + a * b + x12[0] * f2[0] + x12[1] * f2[1] + x12[2] * f2[2];
        if (out->dw) {
            double *g = out->dw + q * 15;
            for (int c = 0; c < 3; c++) {
                g[c] = 2 * s * x22[c];
                g[3 + c] = 2 * a * f2[c] + x12[c];
                g[6 + c] = 2 * b * x11[c];
                g[9 + c] = f2[c];
                g[12 + c] = 2 * s * f1[c];
            }
        }
        if (out->d2w) {
            double *H = out->d2w + q * 225;
            memset(H, 0, 225 * sizeof(double));
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) {
                    H[i * 15 + j] = 2 * x22[i] * x22[j];                                     /* f1 f1 */
                    H[i * 15 + 12 + j] = H[(12 + j) * 15 + i] = 2 * x22[i] * f1[j] + (i == j ? 2 * s : 0);
                    H[(12 + i) * 15 + 12 + j] = 2 * f1[i] * f1[j];                           /* x22 x22 */
                    H[(6 + i) * 15 + 3 + j] = H[(3 + j) * 15 + 6 + i] = 4 * x11[i] * f2[j]; /* x11 f2 */
                }
                H[(3 + i) * 15 + 3 + i] = 2 * a;
                H[(6 + i) * 15 + 6 + i] = 2 * b;
                H[(9 + i) * 15 + 3 + i] = H[(3 + i) * 15 + 9 + i] = 1; /* x12 f2 */
            }
        }
    }
    return 0;
}

static const lcem_energy_ops ops_repro = OPS("repro", LCEM_IN_POS | LCEM_IN_GRAD | LCEM_IN_LAPX, k_repro);
static const lcem_energy_ops ops_lap = OPS("lap", LCEM_IN_LAPX, k_lap);
static const lcem_energy_ops ops_mem = OPS("mem", LCEM_IN_CBAR, k_mem);
static const lcem_energy_ops ops_pos = OPS("pos", LCEM_IN_POS | LCEM_IN_GRAD, k_pos);
static const lcem_energy_ops ops_repro2 = OPS("repro2", LCEM_IN_POS | LCEM_IN_LAPX | LCEM_IN_D2X, k_repro2);
static const lcem_energy_ops ops_trace = OPS("trace", LCEM_IN_LAPX | LCEM_IN_D2X, k_trace);
static const lcem_energy_ops ops_d2 = OPS("d2", LCEM_IN_GRAD | LCEM_IN_D2X, k_d2);

static lcem_scene *make(double l1, double l2, int nx, int ny, int deg, int threads)
{
    lcem_scene_opts o = LCEM_SCENE_OPTS_DEFAULT;
    o.size[0] = l1;
    o.size[1] = l2;
    o.cells[0] = nx;
    o.cells[1] = ny;
    o.quad_degree = deg;
    o.threads = threads;
    lcem_scene *s = NULL;
    lcem_error err;
    if (lcem_scene_create(&s, &o, &err)) {
        fprintf(stderr, "scene: %s\n", err.msg);
        exit(1);
    }
    return s;
}

static double energy_of(lcem_scene *s)
{
    lcem_eval_result r;
    lcem_error err;
    if (lcem_scene_evaluate(s, &r, NULL, &err)) {
        fprintf(stderr, "evaluate: %s\n", err.msg);
        exit(1);
    }
    return r.total;
}

/* ---- tests -------------------------------------------------------------------- */

static void test_area(void)
{
    for (int deg = 1; deg <= 8; deg++) {
        lcem_scene *s = make(1.3, 0.7, 7, 5, deg, 1);
        CHECK_REL(lcem_scene_tables(s)->area, 1.3 * 0.7, 1e-14);
        /* lumped masses sum to the area (partition of unity) */
        double sum = 0;
        for (int64_t k = 0; k < lcem_scene_mesh(s)->nnodes; k++) sum += lcem_scene_lumped(s)[k];
        CHECK_REL(sum, 1.3 * 0.7, 1e-13);
        lcem_scene_destroy(&s);
    }
}

static void test_reproduction(void)
{
    lcem_scene *s = make(1.0, 0.8, 6, 5, 6, 2);
    lcem_error err;
    CHECK(lcem_scene_add_term(s, "repro", &ops_repro, NULL, NULL, NULL, &err) == 0);
    CHECK(lcem_scene_set_configuration(s, map_cubic, NULL, &err) == 0);
    double e = energy_of(s);
    CHECK_ABS(e, 0.0, 1e-24); /* squares of errors: 1e-12 per component */
    lcem_scene_destroy(&s);
    /* x_ab, alone and next to the first-derivative term */
    for (int both = 0; both < 2; both++) {
        s = make(1.0, 0.8, 6, 5, 6, 2);
        if (both) CHECK(lcem_scene_add_term(s, "repro", &ops_repro, NULL, NULL, NULL, &err) >= 0);
        CHECK(lcem_scene_add_term(s, "repro2", &ops_repro2, NULL, NULL, NULL, &err) >= 0);
        CHECK(lcem_scene_set_configuration(s, map_cubic, NULL, &err) == 0);
        e = energy_of(s);
        fprintf(stderr, "cubic reproduction of x_ab%s: energy %.3e\n", both ? " (with repro)" : "", e);
        CHECK_ABS(e, 0.0, 1e-24);
        lcem_scene_destroy(&s);
    }
}

static int map_quad(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud;
    (void)err;
    out[0] = X[0] + 0.5 * X[0] * X[0];
    out[1] = X[1] - 0.25 * X[1] * X[1] + X[0] * X[1];
    out[2] = 1.5 * X[0] * X[0] + 0.75 * X[1] * X[1];
    return 0;
}

static void test_lap_quadratic(void)
{
    /* lap x = (1, -0.5, 3 + 1.5): constant, int |lap x|^2 = |.|^2 A exactly */
    for (int deg = 4; deg <= 8; deg += 2) {
        lcem_scene *s = make(1.0, 0.6, 5, 3, deg, 1);
        lcem_error err;
        g_cbar = 1.0;
        lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err);
        lcem_scene_set_configuration(s, map_quad, NULL, &err);
        double expect = (1.0 + 0.25 + 4.5 * 4.5) * 0.6;
        CHECK_REL(energy_of(s), expect, 1e-13);
        lcem_scene_destroy(&s);
    }
}

static double R_cyl = 2.8648e-3;
static int map_cyl(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud;
    (void)err;
    double phi = (X[1] - 2e-3) / R_cyl;
    out[0] = X[0];
    out[1] = 2e-3 + R_cyl * sin(phi);
    out[2] = R_cyl * (cos(phi) - 1);
    return 0;
}

static void test_cylinder(void)
{
    /* the paper's Up-Up cylinder: cbar t A / R^2, cbar t = mu t ell^2 */
    const double mut = 7.937, ell = 0.2806e-3, A = 10e-3 * 4e-3;
    g_cbar = mut * ell * ell;
    double exact = g_cbar * A / (R_cyl * R_cyl), err_prev = 0;
    int cells[3][2] = {{10, 4}, {20, 8}, {40, 16}};
    for (int k = 0; k < 3; k++) {
        lcem_scene *s = make(10e-3, 4e-3, cells[k][0], cells[k][1], 6, 2);
        lcem_error err;
        lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err);
        lcem_scene_set_configuration(s, map_cyl, NULL, &err);
        double e = energy_of(s), er = fabs(e - exact) / exact;
        fprintf(stderr, "cylinder %dx%d: E = %.12e J, exact %.12e, rel err %.3e", cells[k][0], cells[k][1], e,
                exact, er);
        if (k) fprintf(stderr, ", order %.2f", log(err_prev / er) / log(2.0));
        fprintf(stderr, "\n");
        if (k) CHECK(log(err_prev / er) / log(2.0) > 3.5);
        err_prev = er;
        lcem_scene_destroy(&s);
    }
    CHECK(err_prev < 1e-4);
    g_cbar = 1.0;
}

static double smooth(double a, double b) { return sin(2.0 * a) * cos(1.5 * b) + 0.3 * exp(a * b); }

/* L2 projection of a smooth scalar: solve M c = (f, B) by CG on component 0. */
static double l2_error(int nx, int ny)
{
    lcem_scene *s = make(1.0, 1.0, nx, ny, 8, 1);
    lcem_error err;
    lcem_prob *pr;
    lcem_scene_problem(s, &pr, &err);
    const lcem_pattern *p = lcem_prob_pattern(pr, &err);
    double *M = malloc(sizeof(double) * (size_t)p->nnz);
    lcem_mass_consistent(lcem_scene_mesh(s), lcem_scene_tables(s), p, M);
    int64_t nn = lcem_scene_mesh(s)->nnodes;
    double *rhs = calloc((size_t)nn, sizeof(double)), *c = calloc((size_t)nn, sizeof(double));
    const int nq = lcem_scene_tables(s)->nq;
    for (int64_t e = 0; e < lcem_scene_mesh(s)->nelem; e++) {
        int64_t nodes[12];
        int ci, cj, o;
        lcem_mesh_element(lcem_scene_mesh(s), e, &ci, &cj, &o);
        lcem_mesh_patch(lcem_scene_mesh(s), e, nodes);
        const double *W = lcem_scene_tables(s)->W + (size_t)(e & 1) * nq * 48, *dA = lcem_scene_tables(s)->dA + (size_t)(e & 1) * nq;
        const double *Xr = lcem_scene_tables(s)->X + (size_t)(e & 1) * nq * 2;
        for (int q = 0; q < nq; q++) {
            double f = smooth(ci * lcem_scene_mesh(s)->h1 + Xr[2 * q], cj * lcem_scene_mesh(s)->h2 + Xr[2 * q + 1]);
            for (int k = 0; k < 12; k++) rhs[nodes[k]] += dA[q] * W[(q * 12 + k) * 4] * f;
        }
    }
    /* scalar matrix: the (0,0) coordinate block of M (x) I3 */
    double *Ap = malloc(sizeof(double) * (size_t)nn), *r = malloc(sizeof(double) * (size_t)nn),
           *d = malloc(sizeof(double) * (size_t)nn);
#define MATVEC(x, y)                                                                  \
    do {                                                                              \
        memset(y, 0, sizeof(double) * (size_t)nn);                                    \
        for (int64_t col = 0; col < nn; col++)                                        \
            for (int q2 = p->colptr[3 * col]; q2 < p->colptr[3 * col + 1]; q2++) {    \
                int row = p->rowind[q2];                                              \
                if (row % 3) continue;                                                \
                y[row / 3] += M[q2] * x[col];                                         \
                if (row / 3 != col) y[col] += M[q2] * x[row / 3];                     \
            }                                                                         \
        for (int64_t k2 = 0; k2 < nn; k2++)                                           \
            if (lcem_scene_lumped(s)[k2] == 0) y[k2] = x[k2];                                    \
    } while (0)
    memcpy(r, rhs, sizeof(double) * (size_t)nn);
    memcpy(d, r, sizeof(double) * (size_t)nn);
    double rr = 0, r0;
    for (int64_t k = 0; k < nn; k++) rr += r[k] * r[k];
    r0 = rr;
    for (int it = 0; it < 5000 && rr > 1e-30 * r0; it++) {
        MATVEC(d, Ap);
        double dAd = 0;
        for (int64_t k = 0; k < nn; k++) dAd += d[k] * Ap[k];
        double al = rr / dAd, rn = 0;
        for (int64_t k = 0; k < nn; k++) {
            c[k] += al * d[k];
            r[k] -= al * Ap[k];
            rn += r[k] * r[k];
        }
        for (int64_t k = 0; k < nn; k++) d[k] = r[k] + rn / rr * d[k];
        rr = rn;
    }
#undef MATVEC
    double e2 = 0;
    for (int64_t e = 0; e < lcem_scene_mesh(s)->nelem; e++) {
        int64_t nodes[12];
        int ci, cj, o;
        lcem_mesh_element(lcem_scene_mesh(s), e, &ci, &cj, &o);
        lcem_mesh_patch(lcem_scene_mesh(s), e, nodes);
        const double *W = lcem_scene_tables(s)->W + (size_t)(e & 1) * nq * 48, *dA = lcem_scene_tables(s)->dA + (size_t)(e & 1) * nq;
        const double *Xr = lcem_scene_tables(s)->X + (size_t)(e & 1) * nq * 2;
        for (int q = 0; q < nq; q++) {
            double f = smooth(ci * lcem_scene_mesh(s)->h1 + Xr[2 * q], cj * lcem_scene_mesh(s)->h2 + Xr[2 * q + 1]), fh = 0;
            for (int k = 0; k < 12; k++) fh += W[(q * 12 + k) * 4] * c[nodes[k]];
            e2 += dA[q] * (f - fh) * (f - fh);
        }
    }
    free(M);
    free(rhs);
    free(c);
    free(Ap);
    free(r);
    free(d);
    lcem_scene_destroy(&s);
    return sqrt(e2);
}

static void test_l2_projection(void)
{
    double e1 = l2_error(4, 4), e2 = l2_error(8, 8), e3 = l2_error(16, 16);
    double o1 = log(e1 / e2) / log(2.0), o2 = log(e2 / e3) / log(2.0);
    fprintf(stderr, "L2 projection errors %.3e %.3e %.3e, orders %.2f %.2f\n", e1, e2, e3, o1, o2);
    CHECK(o2 >= 3.8);
}

static int map_wavy(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud;
    (void)err;
    out[0] = X[0] * (1 + 0.05 * sin(3 * X[1]));
    out[1] = X[1] * (1 - 0.03 * cos(2 * X[0]));
    out[2] = 0.1 * sin(X[0] + 2 * X[1]);
    return 0;
}

static void test_taylor(void)
{
    lcem_scene *s = make(1.0, 0.7, 6, 4, 4, 2);
    lcem_error err;
    lcem_scene_add_term(s, "mem", &ops_mem, NULL, NULL, NULL, &err);
    lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err);
    lcem_scene_add_term(s, "pos", &ops_pos, NULL, NULL, NULL, &err);
    lcem_scene_add_term(s, "d2", &ops_d2, NULL, NULL, NULL, &err);
    lcem_scene_set_configuration(s, map_wavy, NULL, &err);
    lcem_check_result r;
    int rc = lcem_scene_check_ex(s, 7u, 0.05, &r, &err);
    for (int t = 0; t < r.nterms; t++)
        fprintf(stderr, "check %-4s slopes %.3f %.3f%s\n", r.label[t], r.slope1[t], r.slope2[t], r.pass[t] ? "" : " FAILED");
    CHECK(rc == 0);
    CHECK(r.nterms == 4);
    for (int t = 0; t < 4; t++) CHECK(r.pass[t]);
    lcem_scene_destroy(&s);
}

static void test_threads_identical(void)
{
    double *g[2], *h[2], e[2];
    int nnz = 0;
    for (int k = 0; k < 2; k++) {
        lcem_scene *s = make(1.0, 0.7, 9, 13, 4, k + 1);
        lcem_error err;
        lcem_scene_add_term(s, "mem", &ops_mem, NULL, NULL, NULL, &err);
        lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err);
        lcem_scene_add_term(s, "d2", &ops_d2, NULL, NULL, NULL, &err);
        lcem_scene_set_configuration(s, map_wavy, NULL, &err);
        lcem_prob *pr;
        lcem_scene_problem(s, &pr, &err);
        nnz = lcem_prob_pattern(pr, &err)->nnz;
        size_t nf = 3 * (size_t)lcem_scene_mesh(s)->nnodes;
        g[k] = malloc(sizeof(double) * nf);
        h[k] = malloc(sizeof(double) * (size_t)nnz);
        lcem_assembler a;
        lcem_prob_assembler(pr, &a);
        double et[LCEM_MAX_TERMS];
        lcem_asm_out out = {.energy = et, .grad = g[k], .hval = h[k], .hflags = 0, .elem_energy = NULL,
                            .admissible = 1, .bad_element = -1};
        CHECK(lcem_assemble(&a, lcem_scene_x(s), &out, &err) == 0);
        e[k] = et[0] + et[1] + et[2];
        if (k == 1) CHECK(memcmp(g[0], g[1], sizeof(double) * nf) == 0);
        lcem_scene_destroy(&s);
    }
    CHECK(e[0] == e[1]);
    CHECK(memcmp(h[0], h[1], sizeof(double) * (size_t)nnz) == 0);
    for (int k = 0; k < 2; k++) {
        free(g[k]);
        free(h[k]);
    }
}

/* The nodal scalar reference operator K (kval, 12 x 12 element matrices on
 * the nodal pattern) is the LCEM_HESS_SCALAR Hessian of the 3 x 3 path:
 * hval = K (x) I3 entry by entry to the bit, nothing between different
 * coordinates; K is the same for 1 and 2 threads, and symmetric to
 * rounding (each triangle summed in its own order). */
static void test_scalar_nodal(void)
{
    double *kv[2] = {NULL, NULL};
    int knnz = 0;
    for (int k = 0; k < 2; k++) {
        lcem_scene *s = make(1.0, 0.7, 9, 7, 4, k + 1);
        lcem_error err;
        lcem_scene_add_term(s, "mem", &ops_mem, NULL, NULL, NULL, &err);
        lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err);
        lcem_scene_add_term(s, "d2", &ops_d2, NULL, NULL, NULL, &err); /* the x_ab blocks too */
        lcem_scene_set_configuration(s, map_wavy, NULL, &err);
        lcem_prob *pr;
        CHECK(lcem_scene_problem(s, &pr, &err) == 0);
        const lcem_pattern *pat = lcem_prob_pattern(pr, &err);
        CHECK(pat != NULL);
        const lcem_mesh *m = lcem_scene_mesh(s);
        lcem_pattern np;
        CHECK(lcem_pattern_build_nodal(&np, m, &err) == 0);
        CHECK(np.nodal == 1 && np.n == m->nnodes);
        size_t nf = 3 * (size_t)m->nnodes;
        double *g = malloc(sizeof(double) * nf), *h = malloc(sizeof(double) * (size_t)pat->nnz);
        kv[k] = malloc(sizeof(double) * (size_t)np.nnz);
        knnz = np.nnz;
        lcem_assembler a;
        lcem_prob_assembler(pr, &a);
        a.npat = &np;
        double et[LCEM_MAX_TERMS];
        lcem_asm_out out = {.energy = et, .grad = g, .hval = h, .hflags = LCEM_HESS_SCALAR, .kval = kv[k],
                            .admissible = 1, .bad_element = -1};
        CHECK(lcem_assemble(&a, lcem_scene_x(s), &out, &err) == 0);
        /* without a gradient kval is refused, not silently wrong */
        lcem_asm_out bad = {.energy = et, .kval = kv[k], .admissible = 1, .bad_element = -1};
        CHECK(lcem_assemble(&a, lcem_scene_x(s), &bad, &err) == LCEM_ERR_INTERNAL);
        CHECK(lcem_assemble(&a, lcem_scene_x(s), &out, &err) == 0);
        double worst = 0, scale = 0, cross = 0;
        long same = 0;
        for (int j = 0; j < pat->n; j++)
            for (int q = pat->colptr[j]; q < pat->colptr[j + 1]; q++) {
                int i = pat->rowind[q];
                if (i % 3 != j % 3) {
                    cross = fmax(cross, fabs(h[q]));
                    continue;
                }
                int r = i / 3, c = j / 3, pos = -1;
                for (int t = np.colptr[r]; t < np.colptr[r + 1]; t++) /* K's (row r, column c) */
                    if (np.rowind[t] == c) pos = t;
                CHECK(pos >= 0);
                if (pos < 0) continue;
                worst = fmax(worst, fabs(h[q] - kv[k][pos]));
                scale = fmax(scale, fabs(h[q]));
                same++;
            }
        CHECK(same == 3L * (np.nnz + np.n) / 2); /* the upper triangle of K (x) I3 */
        CHECK(scale > 0 && worst == 0); /* the same sums in the same order: the same bits */
        CHECK(cross == 0);
        double asym = 0;
        for (int r = 0; r < np.n; r++)
            for (int t = np.colptr[r]; t < np.colptr[r + 1]; t++) {
                int c = np.rowind[t];
                for (int u = np.colptr[c]; u < np.colptr[c + 1]; u++)
                    if (np.rowind[u] == r) asym = fmax(asym, fabs(kv[k][u] - kv[k][t]));
            }
        CHECK(asym <= 1e-13 * scale);
        /* the problem's LCEM_HESS_SCALAR Hessian goes the nodal way: the same values */
        lcem_prob_eval pe = {.want = LCEM_WANT_HESS, .hflags = LCEM_HESS_SCALAR};
        CHECK(lcem_prob_eval_full(pr, lcem_scene_x(s), &pe, &err) == 0);
        double dev = 0;
        long nz_cross = 0;
        for (int j = 0; j < pat->n; j++)
            for (int q = pat->colptr[j]; q < pat->colptr[j + 1]; q++) {
                dev = fmax(dev, fabs(pe.hess[q] - h[q]));
                nz_cross += pat->rowind[q] % 3 != j % 3 && pe.hess[q] != 0;
            }
        CHECK(dev == 0); /* the nodal path sums in the 3 x 3 path's order */
        CHECK(nz_cross == 0);
        CHECK(pe.total == et[0] + et[1] + et[2]);
        free(g);
        free(h);
        lcem_pattern_free(&np);
        lcem_scene_destroy(&s);
    }
    CHECK(memcmp(kv[0], kv[1], sizeof(double) * (size_t)knnz) == 0);
    free(kv[0]);
    free(kv[1]);
}

static void test_inversion(void)
{
    lcem_scene *s = make(1.0, 1.0, 4, 4, 4, 1);
    lcem_error err;
    lcem_scene_add_term(s, "mem", &ops_mem, NULL, NULL, NULL, &err);
    /* squash the sheet flat along X1 in its middle: det Cbar = 0 there */
    double *x = lcem_scene_x(s);
    for (int j = -1; j <= 5; j++)
        for (int i = 0; i <= 4; i++) x[3 * lcem_mesh_node(lcem_scene_mesh(s), i, j)] = 0.5;
    lcem_eval_result r;
    CHECK(lcem_scene_evaluate(s, &r, NULL, &err) == 0);
    CHECK(r.admissible == 0);
    CHECK(isinf(r.total) && r.total > 0);
    lcem_scene_destroy(&s);
}

/* w = (C11 - 1)^2 + (C22 - 1)^2 + C12^2: zero iff Cbar = I */
static int k_iso(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *C = in->u + 3 * q;
        out->w[q] = (C[0] - 1) * (C[0] - 1) + (C[1] - 1) * (C[1] - 1) + C[2] * C[2];
        if (out->dw)
            for (int k = 0; k < 3; k++) out->dw[3 * q + k] = k < 2 ? 2 * (C[k] - 1) : 2 * C[2];
    }
    return 0;
}
static const lcem_energy_ops ops_iso = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "iso", "test", NULL, 0,
                                        LCEM_IN_CBAR, 0, k_create, k_destroy, k_iso, NULL, 0, NULL};

/* A curved reference: the cylinder itself.  The identity deformation has
 * Cbar = I, and lap x is the mean-curvature vector (Laplace-Beltrami of the
 * position, (B.2)), |lap x| = 1/R, so int |lap x|^2 dA = A / R^2 with A the
 * curved sheet's area. */
static void test_curved_reference(void)
{
    double prev = 0;
    int cells[3][2] = {{10, 4}, {20, 8}, {40, 16}};
    for (int k = 0; k < 3; k++) {
        lcem_scene *s = make(10e-3, 4e-3, cells[k][0], cells[k][1], 6, 2);
        lcem_error err;
        g_cbar = 1.0;
        CHECK(lcem_scene_set_reference(s, map_cyl, NULL, &err) == 0);
        lcem_scene_add_term(s, "iso", &ops_iso, NULL, NULL, NULL, &err);
        lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err);
        lcem_scene_add_term(s, "trace", &ops_trace, NULL, NULL, NULL, &err);
        CHECK(lcem_scene_set_configuration(s, map_cyl, NULL, &err) == 0);
        lcem_eval_result r;
        CHECK(lcem_scene_evaluate(s, &r, NULL, &err) == 0);
        double A = 10e-3 * 4e-3, exact = A / (R_cyl * R_cyl), er = fabs(r.term[1] - exact) / exact;
        fprintf(stderr, "curved reference %dx%d: area %.12e (exact %.12e), int (Cbar - I)^2 %.3e, int |lap x|^2 rel err %.3e",
                cells[k][0], cells[k][1], lcem_scene_tables(s)->area, A, r.term[0], er);
        if (k) fprintf(stderr, ", order %.2f", log(prev / er) / log(2.0));
        fprintf(stderr, "\n");
        CHECK(r.term[0] < 1e-12);
        fprintf(stderr, "curved reference %dx%d: int |lap x - x_11 - x_22|^2 = %.3e (int |lap x|^2 = %.3e)\n",
                cells[k][0], cells[k][1], r.term[2], r.term[1]);
        CHECK(r.term[2] <= 1e-24 * r.term[1]);
        if (k) CHECK(log(prev / er) / log(2.0) > 1.8);
        prev = er;
        lcem_scene_destroy(&s);
    }
}

int main(void)
{
    test_area();
    test_reproduction();
    test_lap_quadratic();
    test_cylinder();
    test_l2_projection();
    test_taylor();
    test_threads_identical();
    test_scalar_nodal();
    test_inversion();
    test_curved_reference();
    return test_summary("test_assembly");
}
