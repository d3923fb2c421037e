/* core/fem/loop/loop_sample.c - samples of a Loop scene (see loop_sample.h). */
#include "fem/loop/loop_sample.h"

#include "fem/loop/loop_locate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The sample point index of local lattice point (i, j) of element e (sub
 * points per edge): vertices, then edges (each owned by its half-edge of
 * lower index), then interiors. */
typedef struct numbering {
    const lcem_loop_net *net;
    int sub;
    int64_t *ebase;  /* 3 nelem: first point of the half-edge's edge, or -1: its twin owns it */
    int64_t ibase;   /* first interior point */
    int64_t npoints;
} numbering;

static int number_points(numbering *n, const lcem_loop_net *net, int sub, lcem_error *err)
{
    const int nh = 3 * net->nelem;
    n->net = net;
    n->sub = sub;
    n->ebase = malloc(sizeof(int64_t) * (size_t)nh);
    if (!n->ebase) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the sample of %d elements", net->nelem);
    int64_t next = net->nphys;
    for (int h = 0; h < nh; h++) {
        const int tw = net->mesh->twin[h];
        const int owned = tw < 0 || tw >= nh || tw > h;
        n->ebase[h] = owned ? next : -1;
        if (owned) next += sub - 1;
    }
    n->ibase = next;
    n->npoints = next + (int64_t)net->nelem * (sub - 1) * (sub - 2) / 2;
    return LCEM_OK;
}

/* the point on half-edge h at m / sub from its start (0 < m < sub) */
static int64_t edge_point(const numbering *n, int h, int m)
{
    if (n->ebase[h] >= 0) return n->ebase[h] + m - 1;
    const int tw = n->net->mesh->twin[h];
    return n->ebase[tw] + (n->sub - m) - 1;
}

static int64_t point_index(const numbering *n, int e, int i, int j)
{
    const int sub = n->sub, *t = n->net->mesh->tri + 3 * e;
    if (i == 0 && j == 0) return t[0];
    if (i == sub) return t[1];
    if (j == sub) return t[2];
    if (j == 0) return edge_point(n, 3 * e, i);            /* t0 -> t1 */
    if (i + j == sub) return edge_point(n, 3 * e + 1, j);  /* t1 -> t2 */
    if (i == 0) return edge_point(n, 3 * e + 2, sub - j);  /* t2 -> t0 */
    /* interior: rows j = 1 .. sub - 2, i = 1 .. sub - 1 - j */
    int64_t k = 0;
    for (int r = 1; r < j; r++) k += sub - 1 - r;
    return n->ibase + (int64_t)e * (sub - 1) * (sub - 2) / 2 + k + (i - 1);
}

/* Solve the 2x2 system J^T y = r for the chain rule: J[a][i] = dX_a/dxi_i. */
static int inv2(const double J[2][2], double Ji[2][2])
{
    const double det = J[0][0] * J[1][1] - J[0][1] * J[1][0];
    if (!(fabs(det) > 0)) return -1;
    Ji[0][0] = J[1][1] / det, Ji[0][1] = -J[0][1] / det;
    Ji[1][0] = -J[1][0] / det, Ji[1][1] = J[0][0] / det;
    return 0;
}

/* The primal blocks at (e, xi) (derivatives at xd): x, f_a = dx/dX_a, lap x
 * and x_ab, with the reference point X. */
static int primal_at(const lcem_loop_net *net, const double *xref, const double *x, int e, const double xi[2],
                     const double xd[2], double X[2], double P[LCEM_NPRIMAL], double H[3][3], lcem_error *err)
{
    double R[3], r1[2][3], r2[3][3], p[3], d1[2][3], d2[3][3];
    int rc = lcem_loop_net_eval(net, xref, e, xi[0], xi[1], R, NULL, NULL, err);
    if (!rc) rc = lcem_loop_net_eval(net, x, e, xi[0], xi[1], p, NULL, NULL, err);
    if (!rc) rc = lcem_loop_net_eval(net, xref, e, xd[0], xd[1], NULL, r1, r2, err);
    if (!rc) rc = lcem_loop_net_eval(net, x, e, xd[0], xd[1], NULL, d1, d2, err);
    if (rc) return rc;
    const double J[2][2] = {{r1[0][0], r1[1][0]}, {r1[0][1], r1[1][1]}}; /* J[a][i] = dX_a / dxi_i */
    double Ji[2][2];                                                     /* Ji[i][a] = dxi_i / dX_a */
    if (inv2(J, Ji))
        return lcem_error_set(err, LCEM_ERR_NUMERIC, "sample: the reference of element %d is degenerate at (%g, %g)", e,
                              xd[0], xd[1]);
    memset(P, 0, sizeof(double) * LCEM_NPRIMAL);
    memcpy(P, p, sizeof p);
    for (int a = 0; a < 2; a++)
        for (int c = 0; c < 3; c++) P[3 * (1 + a) + c] = Ji[0][a] * d1[0][c] + Ji[1][a] * d1[1][c];
    /* x_xi_i xi_j = sum_ab x_ab J_ai J_bj + sum_a f_a X_a,ij: M = J^T H J */
    static const int ij[3][2] = {{0, 0}, {0, 1}, {1, 1}};
    for (int c = 0; c < 3; c++) {
        double M[2][2];
        for (int k = 0; k < 3; k++) {
            double m = d2[k][c] - P[3 + c] * r2[k][0] - P[6 + c] * r2[k][1];
            M[ij[k][0]][ij[k][1]] = M[ij[k][1]][ij[k][0]] = m;
        }
        for (int k = 0; k < 3; k++) {
            const int a = ij[k][0], b = ij[k][1];
            double h = 0;
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 2; j++) h += Ji[i][a] * M[i][j] * Ji[j][b];
            H[k][c] = h;
            P[3 * (LCEM_NBLOCK + k) + c] = h;
        }
        P[9 + c] = H[0][c] + H[2][c]; /* lap x on the planar reference */
    }
    X[0] = R[0], X[1] = R[1];
    return LCEM_OK;
}

/* Each term's field parameter row at the element's quadrature point nearest X. */
static void nearest_rows(const lcem_assembler *a, const lcem_loop_tables *tab, int e, const double X[2],
                         const double **rows)
{
    int64_t best = tab->qoff[e];
    double bd = INFINITY;
    for (int64_t q = tab->qoff[e]; q < tab->qoff[e + 1]; q++) {
        const double dx = tab->X[2 * q] - X[0], dy = tab->X[2 * q + 1] - X[1];
        if (dx * dx + dy * dy < bd) bd = dx * dx + dy * dy, best = q;
    }
    for (int t = 0; t < a->nterms; t++)
        rows[t] = a->terms[t]->field ? a->terms[t]->field + (size_t)best * a->terms[t]->nfield : NULL;
}

/* Sample point pt: the limit surface at (e, xi), its derivatives at xd. */
static int put_point(const lcem_assembler *a, const lcem_loop_net *net, const lcem_loop_tables *tab,
                     const double *xref, const double *x, int e, const double xi[2], const double xd[2],
                     lcem_sample *out, const lcem_sample_ix *ix, int64_t pt, lcem_error *err)
{
    double X[2], P[LCEM_NPRIMAL], H[3][3];
    const double *rows[LCEM_MAX_TERMS];
    int rc = primal_at(net, xref, x, e, xi, xd, X, P, H, err);
    if (rc) return rc;
    nearest_rows(a, tab, e, X, rows);
    return lcem_sample_put(a, out, ix, pt, X, P, H, rows, err);
}

static int put_triangles(const numbering *n, lcem_sample *out, lcem_error *err)
{
    const int sub = n->sub;
    out->ntri = (int64_t)n->net->nelem * sub * sub;
    out->tri = malloc(sizeof(int64_t) * 3 * (size_t)out->ntri);
    if (!out->tri) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %lld sample triangles", (long long)out->ntri);
    int64_t k = 0;
    for (int e = 0; e < n->net->nelem; e++)
        for (int j = 0; j < sub; j++)
            for (int i = 0; i + j < sub; i++) {
                int64_t *t = out->tri + 3 * k++;
                t[0] = point_index(n, e, i, j), t[1] = point_index(n, e, i + 1, j), t[2] = point_index(n, e, i, j + 1);
                if (i + j + 1 < sub) {
                    t = out->tri + 3 * k++;
                    t[0] = point_index(n, e, i + 1, j), t[1] = point_index(n, e, i + 1, j + 1);
                    t[2] = point_index(n, e, i, j + 1);
                }
            }
    return LCEM_OK;
}

int lcem_loop_sample(const lcem_assembler *a, const lcem_loop_net *net, const lcem_loop_tables *tab, const double *xref,
                     const double *x, int sub, unsigned what, lcem_sample *out, lcem_error *err)
{
    memset(out, 0, sizeof *out);
    if (sub < 1 || sub > LCEM_SAMPLE_MAX_SUB)
        return lcem_error_set(err, LCEM_ERR_INVALID, "sampling %d points per element edge: use 1 .. %d", sub,
                              LCEM_SAMPLE_MAX_SUB);
    numbering n = {0};
    int rc = number_points(&n, net, sub, err);
    if (rc) return rc;
    lcem_sample_ix ix;
    unsigned char *done = calloc((size_t)n.npoints, 1);
    rc = done ? lcem_sample_layout(a, n.npoints, what, out, &ix, err)
              : lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %lld sample points", (long long)n.npoints);
    out->nu = (int)n.npoints, out->nv = 1;
    if (!rc) rc = put_triangles(&n, out, err);
    const double nudge = 0x1p-20;
    for (int e = 0; e < net->nelem && !rc; e++)
        for (int j = 0; j <= sub && !rc; j++)
            for (int i = 0; i + j <= sub && !rc; i++) {
                const int64_t pt = point_index(&n, e, i, j);
                if (done[pt]) continue; /* each point once, from its first element */
                done[pt] = 1;
                const double xi[2] = {(double)i / sub, (double)j / sub};
                const int corner = (i == 0 && j == 0) || i == sub || j == sub;
                const double xd[2] = {corner ? xi[0] + nudge * (1.0 / 3 - xi[0]) : xi[0],
                                      corner ? xi[1] + nudge * (1.0 / 3 - xi[1]) : xi[1]};
                rc = put_point(a, net, tab, xref, x, e, xi, xd, out, &ix, pt, err);
            }
    free(done);
    free(n.ebase);
    if (rc) lcem_sample_free(out);
    return rc < 0 ? rc : LCEM_OK;
}

int lcem_loop_sample_points(const lcem_assembler *a, const lcem_loop_net *net, const lcem_loop_tables *tab,
                            const double *xref, const double *x, const double *X, int64_t n, unsigned what,
                            lcem_sample *out, lcem_error *err)
{
    memset(out, 0, sizeof *out);
    lcem_loop_locator loc;
    int rc = lcem_loop_locator_build(&loc, net, xref, err);
    if (rc) return rc;
    lcem_sample_ix ix;
    rc = lcem_sample_layout(a, n, what, out, &ix, err);
    out->nu = (int)n, out->nv = 1;
    for (int64_t k = 0; k < n && !rc; k++) {
        int e;
        double xi[2];
        rc = lcem_loop_locate(&loc, X + 2 * k, &e, xi, err);
        if (rc) {
            lcem_error_prefix(err, "point %lld: ", (long long)k + 1);
            break;
        }
        /* into_triangle (loop_locate.c) already moved a vertex 1e-12 inside */
        rc = put_point(a, net, tab, xref, x, e, xi, xi, out, &ix, k, err);
        if (!rc) memcpy(out->X + 2 * k, X + 2 * k, sizeof(double) * 2); /* the point asked for, not its round-off */
    }
    lcem_loop_locator_free(&loc);
    if (rc) lcem_sample_free(out);
    return rc < 0 ? rc : LCEM_OK;
}
