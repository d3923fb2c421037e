/* core/fem/loop/loop_tables.c - basis tables of a Loop net (see loop_tables.h). */
#include "fem/loop/loop_tables.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void cross3(const double a[3], const double b[3], double c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* the frame: T1 = unit projection of e_x (or e_y near the normal) on the tangent plane */
static void frame(const double n[3], double T1[3], double T2[3])
{
    double d[3] = {1, 0, 0};
    if (fabs(n[0]) > cos(25.0 * M_PI / 180.0)) d[0] = 0, d[1] = 1;
    double dn = dot3(d, n);
    for (int c = 0; c < 3; c++) T1[c] = d[c] - dn * n[c];
    double l = sqrt(dot3(T1, T1));
    for (int c = 0; c < 3; c++) T1[c] /= l;
    cross3(n, T1, T2);
}

int lcem_loop_weights(int K, const double *N, const double *dN, const double *d2N, const double *P, double *W,
                      double *J_out, double Xp[3], int e, lcem_error *err)
{
    double X[3] = {0, 0, 0}, A[2][3] = {{0}}, A2[3][3] = {{0}};
    for (int k = 0; k < K; k++)
        for (int c = 0; c < 3; c++) {
            double p = P[3 * k + c];
            X[c] += N[k] * p;
            A[0][c] += dN[2 * k] * p;
            A[1][c] += dN[2 * k + 1] * p;
            for (int r = 0; r < 3; r++) A2[r][c] += d2N[3 * k + r] * p;
        }
    double nrm[3];
    cross3(A[0], A[1], nrm);
    double J = sqrt(dot3(nrm, nrm));
    if (!(J > 0) || !isfinite(J))
        return lcem_error_set(err, LCEM_ERR_INVALID, "reference surface degenerate in element %d (area element %g)", e,
                              J);
    /* metric, inverse metric, dual basis A^a = A^ab A_b */
    double g11 = dot3(A[0], A[0]), g22 = dot3(A[1], A[1]), g12 = dot3(A[0], A[1]);
    double det = g11 * g22 - g12 * g12;
    double G11 = g22 / det, G22 = g11 / det, G12 = -g12 / det;
    double Ad[2][3], n[3] = {nrm[0] / J, nrm[1] / J, nrm[2] / J}, T1[3], T2[3];
    for (int c = 0; c < 3; c++) {
        Ad[0][c] = G11 * A[0][c] + G12 * A[1][c];
        Ad[1][c] = G12 * A[0][c] + G22 * A[1][c];
    }
    frame(n, T1, T2);
    /* f_b = F T_b = sum_a x_,a (A^a . T_b), (7) */
    const double AT[2][2] = {{dot3(Ad[0], T1), dot3(Ad[0], T2)}, {dot3(Ad[1], T1), dot3(Ad[1], T2)}};
    /* lap x = A^ab (x_,ab - Gamma^g_ab x_,g), Gamma^g_ab = A^g . X_,ab, (B.2) */
    double Gam[2][3];
    for (int g = 0; g < 2; g++)
        for (int r = 0; r < 3; r++) Gam[g][r] = dot3(Ad[g], A2[r]);
    const double Gup[3] = {G11, 2 * G12, G22};
    for (int k = 0; k < K; k++) {
        double *w = W + 4 * k, n1 = dN[2 * k], n2 = dN[2 * k + 1];
        w[0] = N[k];
        w[1] = n1 * AT[0][0] + n2 * AT[1][0];
        w[2] = n1 * AT[0][1] + n2 * AT[1][1];
        double lap = 0;
        for (int r = 0; r < 3; r++) lap += Gup[r] * (d2N[3 * k + r] - Gam[0][r] * n1 - Gam[1][r] * n2);
        w[3] = lap;
    }
    *J_out = J;
    if (Xp) memcpy(Xp, X, sizeof X);
    return LCEM_OK;
}

void lcem_loop_tables_free(lcem_loop_tables *t)
{
    free(t->qoff), free(t->coff), free(t->ctrl), free(t->woff), free(t->W), free(t->dA), free(t->X), free(t->xi);
    free(t->boff), free(t->N), free(t->dN), free(t->d2N);
    memset(t, 0, sizeof *t);
}

/* sizes and offsets of every element */
static int layout(lcem_loop_tables *t, const lcem_loop_net *net, const lcem_loop_quad_opts *q, int keep,
                  int64_t *nw, int64_t *nb, lcem_error *err)
{
    t->qoff = malloc(sizeof(int64_t) * ((size_t)net->nelem + 1));
    t->coff = malloc(sizeof(int64_t) * ((size_t)net->nelem + 1));
    t->woff = malloc(sizeof(int64_t) * (size_t)net->nelem);
    if (keep) t->boff = malloc(sizeof(int64_t) * (size_t)net->nelem);
    if (!t->qoff || !t->coff || !t->woff || (keep && !t->boff))
        return lcem_error_set(err, LCEM_ERR_NOMEM, "loop tables: out of memory");
    t->qoff[0] = t->coff[0] = 0;
    *nw = *nb = 0;
    for (int e = 0; e < net->nelem; e++) {
        int irr[3];
        lcem_loop_quad_corners(&net->patch[e], irr);
        int nq = lcem_loop_quad_count(irr, q, err);
        if (nq < 0) return nq;
        int K = net->patch[e].nctrl;
        t->qoff[e + 1] = t->qoff[e] + nq;
        t->coff[e + 1] = t->coff[e] + K;
        t->woff[e] = *nw;
        *nw += (int64_t)nq * K * LCEM_LOOP_NBLOCK;
        if (keep) t->boff[e] = *nb;
        *nb += (int64_t)nq * K;
    }
    t->npoints = t->qoff[net->nelem];
    return 0;
}

static int alloc_arrays(lcem_loop_tables *t, int keep, int64_t nw, int64_t nb, lcem_error *err)
{
    size_t np = (size_t)t->npoints;
    t->ctrl = malloc(sizeof(int) * (size_t)t->coff[t->nelem]);
    t->W = malloc(sizeof(double) * (size_t)nw);
    t->dA = malloc(sizeof(double) * np);
    t->X = malloc(sizeof(double) * 2 * np);
    t->xi = malloc(sizeof(double) * 2 * np);
    if (keep) {
        t->N = malloc(sizeof(double) * (size_t)nb);
        t->dN = malloc(sizeof(double) * 2 * (size_t)nb);
        t->d2N = malloc(sizeof(double) * 3 * (size_t)nb);
    }
    if (!t->ctrl || !t->W || !t->dA || !t->X || !t->xi || (keep && (!t->N || !t->dN || !t->d2N)))
        return lcem_error_set(err, LCEM_ERR_NOMEM, "loop tables: out of memory for %lld points",
                              (long long)t->npoints);
    return 0;
}

/* one element: points, basis, weights */
static int element(lcem_loop_tables *t, const lcem_loop_net *net, const double *Xref, const lcem_loop_quad_opts *q,
                   int e, double *buf, lcem_error *err)
{
    const lcem_loop_patch *p = &net->patch[e];
    int K = p->nctrl, irr[3];
    int64_t q0 = t->qoff[e];
    int nq = (int)(t->qoff[e + 1] - q0);
    lcem_loop_quad_corners(p, irr);
    double *w = buf, *N = w + nq, *dN = N + (size_t)nq * K, *d2N = dN + (size_t)nq * K * 2, *P = d2N + (size_t)nq * K * 3;
    int n = lcem_loop_quad_points(irr, q, nq, t->xi + 2 * q0, w, err);
    if (n < 0) return n;
    int rc = lcem_loop_eval_batch(p, nq, t->xi + 2 * q0, N, dN, d2N, err);
    if (rc) return rc;
    for (int k = 0; k < K; k++) {
        t->ctrl[t->coff[e] + k] = p->ctrl[k];
        memcpy(P + 3 * k, Xref + 3 * p->ctrl[k], 3 * sizeof(double));
    }
    for (int j = 0; j < nq; j++) {
        double J, Xp[3];
        rc = lcem_loop_weights(K, N + (size_t)j * K, dN + (size_t)j * K * 2, d2N + (size_t)j * K * 3, P,
                               t->W + t->woff[e] + (size_t)j * K * LCEM_LOOP_NBLOCK, &J, Xp, e, err);
        if (rc) return rc;
        t->dA[q0 + j] = w[j] * J;
        t->X[2 * (q0 + j)] = Xp[0];
        t->X[2 * (q0 + j) + 1] = Xp[1];
    }
    if (t->boff) {
        memcpy(t->N + t->boff[e], N, sizeof(double) * (size_t)nq * K);
        memcpy(t->dN + 2 * t->boff[e], dN, sizeof(double) * (size_t)nq * K * 2);
        memcpy(t->d2N + 3 * t->boff[e], d2N, sizeof(double) * (size_t)nq * K * 3);
    }
    return 0;
}

int lcem_loop_tables_build(lcem_loop_tables *t, const lcem_loop_net *net, const double *Xref,
                           const lcem_loop_quad_opts *q, int keep_basis, lcem_error *err)
{
    memset(t, 0, sizeof *t);
    t->nelem = net->nelem;
    int64_t nw = 0, nb = 0;
    int rc = layout(t, net, q, keep_basis, &nw, &nb, err);
    if (!rc) rc = alloc_arrays(t, keep_basis, nw, nb, err);
    int maxq = 0;
    for (int e = 0; !rc && e < net->nelem; e++)
        if (t->qoff[e + 1] - t->qoff[e] > maxq) maxq = (int)(t->qoff[e + 1] - t->qoff[e]);
    double *buf = rc ? NULL : malloc(sizeof(double) * ((size_t)maxq * (1 + 6 * LCEM_LOOP_MAXCTRL) + 3 * LCEM_LOOP_MAXCTRL));
    if (!rc && !buf) rc = lcem_error_set(err, LCEM_ERR_NOMEM, "loop tables: out of memory");
    for (int e = 0; !rc && e < net->nelem; e++) rc = element(t, net, Xref, q, e, buf, err);
    free(buf);
    if (rc) {
        lcem_loop_tables_free(t);
        return rc;
    }
    double area = 0;
    for (int64_t k = 0; k < t->npoints; k++) area += t->dA[k];
    t->area = area;
    return 0;
}
