/* core/bc/weakbc.c - weakly imposed edges: the penalty energy (see weakbc.h). */
#include "bc/weakbc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bc/edgefit.h"

void lcem_weak_free(lcem_weak *w)
{
    free(w->edge);
    free(w->node);
    free(w->B);
    free(w->Bn);
    free(w->gam);
    free(w->slope);
    free(w->w);
    free(w->pdof);
    free(w->pmaster);
    free(w->pc);
    free(w->ps);
    free(w->hpos);
    free(w->hval);
    memset(w, 0, sizeof *w);
}

int lcem_weak_build(lcem_weak *w, const lcem_mesh *m, const lcem_edge_spec e[4], lcem_error *err)
{
    memset(w, 0, sizeof *w);
    int64_t nq = 0;
    for (int ed = 0; ed < 4; ed++) {
        w->kind[ed] = e[ed].kind;
        if (e[ed].kind) nq += 5 * (int64_t)lcem_edge_cells(m, ed);
    }
    w->nq = nq;
    w->NX = m->NX;
    const size_t n = (size_t)(nq ? nq : 1);
    w->edge = malloc(n);
    w->node = malloc(sizeof(int64_t) * 12 * n);
    w->B = malloc(sizeof(double) * 12 * n);
    w->Bn = malloc(sizeof(double) * 12 * n);
    w->gam = malloc(sizeof(double) * 3 * n);
    w->slope = calloc(3 * n, sizeof(double));
    w->w = malloc(sizeof(double) * n);
    if (!w->edge || !w->node || !w->B || !w->Bn || !w->gam || !w->slope || !w->w) {
        lcem_weak_free(w);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak edges");
    }
    int64_t q = 0;
    int rc = LCEM_OK;
    for (int ed = 0; ed < 4 && !rc; ed++) {
        if (!e[ed].kind) continue;
        const int ncell = lcem_edge_cells(m, ed);
        const double h = lcem_edge_spacing(m, ed);
        for (int cell = 0; cell < ncell && !rc; cell++)
            for (int g = 0; g < 5 && !rc; g++, q++) {
                double t, wt;
                lcem_edge_gauss(g, &t, &wt);
                const double s = (cell + t) * h;
                int ni[12], nj[12];
                lcem_edge_basis(m, ed, s, ni, nj, w->B + 12 * q, w->Bn + 12 * q);
                for (int k = 0; k < 12; k++) w->node[12 * q + k] = lcem_mesh_node(m, ni[k], nj[k]);
                w->edge[q] = (int8_t)ed;
                w->w[q] = wt * h;
                rc = lcem_edge_curve(&e[ed], ed, s, w->gam + 3 * q, err);
                if (!rc && e[ed].kind == 2) rc = lcem_edge_slope(m, &e[ed], ed, s, w->slope + 3 * q, err);
            }
    }
    if (rc) lcem_weak_free(w);
    return rc;
}

int lcem_weak_scale(lcem_weak *w, const lcem_mesh *m, const double *hdiag, lcem_error *err)
{
    double *S = calloc(2 * (size_t)m->nnodes, sizeof(double));
    if (!S) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory scaling the weak edges");
    /* S[node], S[nnodes + node]: int B_k^2 ds and int (dB_k/dn)^2 ds */
    for (int64_t q = 0; q < w->nq; q++)
        for (int k = 0; k < 12; k++) {
            int64_t nd = w->node[12 * q + k];
            S[nd] += w->w[q] * w->B[12 * q + k] * w->B[12 * q + k];
            S[m->nnodes + nd] += w->w[q] * w->Bn[12 * q + k] * w->Bn[12 * q + k];
        }
    int rc = LCEM_OK;
    for (int ed = 0; ed < 4 && !rc; ed++) {
        if (!w->kind[ed]) continue;
        const int n = lcem_edge_cells(m, ed);
        double H = 0, s0 = 0, s1 = 0;
        for (int k = 0; k <= n; k++) {
            int i, j;
            lcem_edge_node(m, ed, 0, k, &i, &j);
            int64_t nd = lcem_mesh_node(m, i, j);
            H += (hdiag[3 * nd] + hdiag[3 * nd + 1] + hdiag[3 * nd + 2]) / (3.0 * (n + 1));
            s0 += S[nd] / (n + 1);
            s1 += S[m->nnodes + nd] / (n + 1);
        }
        if (!(H > 0) || !isfinite(H))
            rc = lcem_error_set(err, LCEM_ERR_INVALID,
                                "the weakly imposed %s: the enabled energy terms give no stiffness at the edge to "
                                "scale its penalty by (mean Hessian diagonal %g at the reference configuration)",
                                lcem_owner_name(ed), H);
        w->mu[ed] = LCEM_WEAK_BETA * H / s0;
        /* n^2 = (L_e / h)^2: a slope shift O(h^3), not O(h) (weakbc.h) */
        w->mun[ed] = w->kind[ed] == 2 ? LCEM_WEAK_BETA_SLOPE * (double)n * (double)n * H / s1 : 0;
    }
    free(S);
    w->scaled = !rc;
    return rc;
}

/* The residuals of point q: r = x(s_q) - gamma_q, rn = dx/dn(s_q) - slope_q. */
static void residual(const lcem_weak *w, int64_t q, const double *x, double r[3], double rn[3])
{
    for (int c = 0; c < 3; c++) {
        r[c] = -w->gam[3 * q + c];
        rn[c] = -w->slope[3 * q + c];
    }
    for (int k = 0; k < 12; k++) {
        const double *xk = x + 3 * w->node[12 * q + k], b = w->B[12 * q + k], bn = w->Bn[12 * q + k];
        for (int c = 0; c < 3; c++) {
            r[c] += b * xk[c];
            rn[c] += bn * xk[c];
        }
    }
}

typedef struct hentry {
    int pos;
    double v;
} hentry;

static int cmp_pos(const void *a, const void *b)
{
    const hentry *x = a, *y = b;
    return (x->pos > y->pos) - (x->pos < y->pos);
}

/* The constant Hessian of the penalty as merged (position, value) pairs of
 * pattern p (the same value for the three coordinates). */
static int hessian_entries(lcem_weak *w, const lcem_pattern *p, lcem_error *err)
{
    free(w->hpos);
    free(w->hval);
    w->hpos = NULL;
    w->hval = NULL;
    w->hpat = NULL;
    w->nh = 0;
    const size_t cap = (size_t)w->nq * 78 * 3; /* 12 * 13 / 2 node pairs per point, 3 coordinates */
    hentry *h = malloc(sizeof(hentry) * (cap ? cap : 1));
    if (!h) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak edges' Hessian");
    size_t n = 0;
    for (int64_t q = 0; q < w->nq; q++) {
        const int ed = w->edge[q];
        for (int a = 0; a < 12; a++)
            for (int b = 0; b < 12; b++) {
                const int64_t ra = w->node[12 * q + a], cb = w->node[12 * q + b];
                if (ra > cb) continue;
                const int o = lcem_pattern_offset(p, (int)(ra % w->NX - cb % w->NX), (int)(ra / w->NX - cb / w->NX));
                if (o < 0 || p->rank[cb * LCEM_STENCIL + o] < 0) {
                    free(h);
                    return lcem_error_set(err, LCEM_ERR_INTERNAL, "weak edge coupling outside the Hessian pattern");
                }
                const double v = w->w[q] * (w->mu[ed] * w->B[12 * q + a] * w->B[12 * q + b] +
                                            w->mun[ed] * w->Bn[12 * q + a] * w->Bn[12 * q + b]);
                for (int c = 0; c < 3; c++) h[n++] = (hentry){.pos = lcem_pattern_pos(p, cb, c, o, c), .v = v};
            }
    }
    qsort(h, n, sizeof(hentry), cmp_pos);
    size_t m = 0;
    for (size_t k = 0; k < n; k++) {
        if (m && h[m - 1].pos == h[k].pos)
            h[m - 1].v += h[k].v;
        else
            h[m++] = h[k];
    }
    w->hpos = malloc(sizeof(int) * (m ? m : 1));
    w->hval = malloc(sizeof(double) * (m ? m : 1));
    if (!w->hpos || !w->hval) {
        free(h);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak edges' Hessian");
    }
    for (size_t k = 0; k < m; k++) {
        w->hpos[k] = h[k].pos;
        w->hval[k] = h[k].v;
    }
    free(h);
    w->nh = (int64_t)m;
    w->hpat = p;
    return LCEM_OK;
}

int lcem_weak_eval(lcem_weak *w, const double *x, double *g, double *hval, const lcem_pattern *pat, lcem_error *err)
{
    if (!w->scaled) return lcem_error_set(err, LCEM_ERR_INTERNAL, "weak edges evaluated before their penalty was scaled");
    double e = 0;
    for (int64_t q = 0; q < w->nq; q++) {
        const int ed = w->edge[q];
        const double a = w->mu[ed] * w->w[q], an = w->mun[ed] * w->w[q];
        double r[3], rn[3];
        residual(w, q, x, r, rn);
        for (int c = 0; c < 3; c++) e += 0.5 * (a * r[c] * r[c] + an * rn[c] * rn[c]);
        if (g)
            for (int k = 0; k < 12; k++) {
                double *gk = g + 3 * w->node[12 * q + k], b = a * w->B[12 * q + k], bn = an * w->Bn[12 * q + k];
                for (int c = 0; c < 3; c++) gk[c] += b * r[c] + bn * rn[c];
            }
    }
    w->energy = e;
    if (hval) {
        if (w->hpat != pat) {
            int rc = hessian_entries(w, pat, err);
            if (rc) return rc;
        }
        for (int64_t k = 0; k < w->nh; k++) hval[w->hpos[k]] += w->hval[k];
    }
    return LCEM_OK;
}

void lcem_weak_reactions(const lcem_weak *w, const double *x, double total[4][3])
{
    for (int64_t q = 0; q < w->nq; q++) {
        const int ed = w->edge[q];
        double r[3], rn[3];
        residual(w, q, x, r, rn);
        for (int c = 0; c < 3; c++) total[ed][c] -= w->mu[ed] * w->w[q] * r[c];
    }
}

void lcem_weak_project(const lcem_weak *w, double *x)
{
    for (int64_t k = 0; k < w->nproj; k++)
        x[w->pdof[k]] = w->pc[k] + (w->pmaster[k] >= 0 ? w->ps[k] * x[w->pmaster[k]] : 0);
}
