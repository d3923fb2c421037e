/* core/bc/weakbc.c - weakly imposed edges: the penalty energy (see weakbc.h).
 * One evaluation for both discretisations: points with a variable number of
 * control points, groups with their own stiffness. */
#include "bc/weakbc.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bc/edgefit.h"

void lcem_weak_free(lcem_weak *w)
{
    free(w->qstart);
    free(w->group);
    free(w->node);
    free(w->B);
    free(w->Bn);
    free(w->gam);
    free(w->slope);
    free(w->w);
    free(w->grp);
    free(w->lstart);
    free(w->line);
    free(w->sstart);
    free(w->sline);
    free(w->pdof);
    free(w->pmaster);
    free(w->pc);
    free(w->ps);
    free(w->hpos);
    free(w->hval);
    memset(w, 0, sizeof *w);
}

int lcem_weak_alloc_projection(lcem_weak *w, int64_t n, lcem_error *err)
{
    const size_t k = (size_t)(n ? n : 1);
    free(w->pdof), free(w->pmaster), free(w->pc), free(w->ps);
    w->pdof = malloc(sizeof(int64_t) * k);
    w->pmaster = malloc(sizeof(int64_t) * k);
    w->pc = malloc(sizeof(double) * k);
    w->ps = malloc(sizeof(double) * k);
    w->nproj = 0;
    if (!w->pdof || !w->pmaster || !w->pc || !w->ps)
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak edges' start (%lld coordinates)",
                              (long long)n);
    return LCEM_OK;
}

int lcem_weak_alloc(lcem_weak *w, int64_t nq, int64_t nent, int ngroup, int64_t nline, int64_t nsline, int64_t nproj,
                    lcem_error *err)
{
    memset(w, 0, sizeof *w);
    const size_t n = (size_t)(nq ? nq : 1), ne = (size_t)(nent ? nent : 1), ng = (size_t)(ngroup ? ngroup : 1);
    w->nq = nq;
    w->ngroup = ngroup;
    w->qstart = calloc(n + 1, sizeof(int64_t));
    w->group = calloc(n, sizeof(int));
    w->node = calloc(ne, sizeof(int64_t));
    w->B = calloc(ne, sizeof(double));
    w->Bn = calloc(ne, sizeof(double));
    w->gam = calloc(3 * n, sizeof(double));
    w->slope = calloc(3 * n, sizeof(double));
    w->w = calloc(n, sizeof(double));
    w->grp = calloc(ng, sizeof *w->grp);
    w->lstart = calloc(ng + 1, sizeof(int64_t));
    w->line = calloc((size_t)(nline ? nline : 1), sizeof(int64_t));
    w->sstart = calloc(ng + 1, sizeof(int64_t));
    w->sline = calloc((size_t)(nsline ? nsline : 1), sizeof(int64_t));
    int rc = !w->qstart || !w->group || !w->node || !w->B || !w->Bn || !w->gam || !w->slope || !w->w || !w->grp ||
                     !w->lstart || !w->line || !w->sstart || !w->sline
                 ? lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak edges (%lld points)", (long long)nq)
                 : lcem_weak_alloc_projection(w, nproj, err);
    if (rc) lcem_weak_free(w);
    return rc;
}

/* The structured mesh: a group per weak edge, 12 control points per point. */
int lcem_weak_build(lcem_weak *w, const lcem_mesh *m, const lcem_edge_spec e[4], lcem_error *err)
{
    int64_t nq = 0, nline = 0;
    int ngroup = 0;
    for (int ed = 0; ed < 4; ed++)
        if (e[ed].kind) {
            nq += 5 * (int64_t)lcem_edge_cells(m, ed);
            nline += lcem_edge_cells(m, ed) + 1;
            ngroup++;
        }
    int rc = lcem_weak_alloc(w, nq, 12 * nq, ngroup, nline, nline, 0, err);
    if (rc) return rc;
    int64_t q = 0;
    int gi = 0;
    for (int ed = 0; ed < 4 && !rc; ed++) {
        if (!e[ed].kind) continue;
        const int ncell = lcem_edge_cells(m, ed);
        const double h = lcem_edge_spacing(m, ed);
        lcem_weak_group *G = &w->grp[gi];
        *G = (lcem_weak_group){.kind = e[ed].kind, .owner = ed, .ncell = ncell};
        snprintf(G->name, sizeof G->name, "%s", lcem_owner_name(ed));
        int64_t *ln = w->line + w->lstart[gi];
        for (int k = 0; k <= ncell; k++) {
            int i, j;
            lcem_edge_node(m, ed, 0, k, &i, &j);
            ln[k] = lcem_mesh_node(m, i, j);
        }
        w->lstart[gi + 1] = w->lstart[gi] + ncell + 1;
        /* the slope is scaled on the edge line too */
        memcpy(w->sline + w->sstart[gi], ln, sizeof(int64_t) * (size_t)(ncell + 1));
        w->sstart[gi + 1] = w->lstart[gi + 1];
        for (int cell = 0; cell < ncell && !rc; cell++)
            for (int g = 0; g < 5 && !rc; g++, q++) {
                double t, wt;
                lcem_edge_gauss(g, &t, &wt);
                const double s = (cell + t) * h;
                int ni[12], nj[12];
                const int64_t o = 12 * q;
                lcem_edge_basis(m, ed, s, ni, nj, w->B + o, w->Bn + o);
                for (int k = 0; k < 12; k++) w->node[o + k] = lcem_mesh_node(m, ni[k], nj[k]);
                w->qstart[q + 1] = o + 12;
                w->group[q] = gi;
                w->w[q] = wt * h;
                rc = lcem_edge_curve(&e[ed], ed, s, w->gam + 3 * q, err);
                if (!rc && e[ed].kind == 2) rc = lcem_edge_slope(m, &e[ed], ed, s, w->slope + 3 * q, err);
            }
        gi++;
    }
    if (rc) lcem_weak_free(w);
    return rc;
}

int lcem_weak_scale(lcem_weak *w, int64_t nnodes, const double *hdiag, lcem_error *err)
{
    double *S = calloc(2 * (size_t)nnodes, sizeof(double));
    if (!S) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory scaling the weak edges");
    /* S[node], S[nnodes + node]: int B_k^2 ds and int (dB_k/dn)^2 ds */
    for (int64_t q = 0; q < w->nq; q++)
        for (int64_t k = w->qstart[q]; k < w->qstart[q + 1]; k++) {
            int64_t nd = w->node[k];
            S[nd] += w->w[q] * w->B[k] * w->B[k];
            S[nnodes + nd] += w->w[q] * w->Bn[k] * w->Bn[k];
        }
    int rc = LCEM_OK;
    for (int gi = 0; gi < w->ngroup && !rc; gi++) {
        lcem_weak_group *G = &w->grp[gi];
        const int64_t l0 = w->lstart[gi], nl = w->lstart[gi + 1] - l0;
        const int64_t m0 = w->sstart[gi], ns = w->sstart[gi + 1] - m0;
        double H = 0, s0 = 0, s1 = 0;
        for (int64_t k = 0; k < nl; k++) {
            int64_t nd = w->line[l0 + k];
            H += (hdiag[3 * nd] + hdiag[3 * nd + 1] + hdiag[3 * nd + 2]) / (3.0 * (double)nl);
            s0 += S[nd] / (double)nl;
        }
        for (int64_t k = 0; k < ns; k++) s1 += S[nnodes + w->sline[m0 + k]] / (double)ns;
        if (!(H > 0) || !isfinite(H) || !(s0 > 0) || (G->kind == 2 && !(s1 > 0)))
            rc = lcem_error_set(err, LCEM_ERR_INVALID,
                                "the weakly imposed %s: the enabled energy terms give no stiffness at the edge to "
                                "scale its penalty by (mean Hessian diagonal %g at the reference configuration)",
                                G->name, H);
        G->mu = LCEM_WEAK_BETA * H / s0;
        /* n^2 = (L_e / h)^2: a slope shift O(h^3), not O(h) (weakbc.h) */
        G->mun = G->kind == 2 ? LCEM_WEAK_BETA_SLOPE * (double)G->ncell * (double)G->ncell * H / s1 : 0;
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
    for (int64_t k = w->qstart[q]; k < w->qstart[q + 1]; k++) {
        const double *xk = x + 3 * w->node[k], b = w->B[k], bn = w->Bn[k];
        for (int c = 0; c < 3; c++) {
            r[c] += b * xk[c];
            rn[c] += bn * xk[c];
        }
    }
}

int lcem_pattern_find(const lcem_pattern *p, int64_t r, int64_t c)
{
    int lo = p->colptr[c], hi = p->colptr[c + 1] - 1;
    while (lo <= hi) {
        const int mid = lo + (hi - lo) / 2;
        if (p->rowind[mid] == r) return mid;
        if (p->rowind[mid] < r)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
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

/* Sort the (position, value) pairs and merge equal positions into w. */
static int merge_entries(lcem_weak *w, hentry *h, size_t n, lcem_error *err)
{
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
    if (!w->hpos || !w->hval) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak edges' Hessian");
    for (size_t k = 0; k < m; k++) {
        w->hpos[k] = h[k].pos;
        w->hval[k] = h[k].v;
    }
    w->nh = (int64_t)m;
    return LCEM_OK;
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
    size_t cap = 0; /* K (K + 1) / 2 node pairs per point, 3 coordinates */
    for (int64_t q = 0; q < w->nq; q++) {
        const size_t K = (size_t)(w->qstart[q + 1] - w->qstart[q]);
        cap += 3 * K * (K + 1) / 2;
    }
    hentry *h = malloc(sizeof(hentry) * (cap ? cap : 1));
    if (!h) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak edges' Hessian");
    size_t n = 0;
    for (int64_t q = 0; q < w->nq; q++) {
        const lcem_weak_group *G = &w->grp[w->group[q]];
        for (int64_t a = w->qstart[q]; a < w->qstart[q + 1]; a++)
            for (int64_t b = w->qstart[q]; b < w->qstart[q + 1]; b++) {
                const int64_t ra = w->node[a], cb = w->node[b];
                if (ra > cb) continue;
                const double v = w->w[q] * (G->mu * w->B[a] * w->B[b] + G->mun * w->Bn[a] * w->Bn[b]);
                for (int c = 0; c < 3; c++) {
                    const int pos = lcem_pattern_find(p, 3 * ra + c, 3 * cb + c);
                    if (pos < 0) {
                        free(h);
                        return lcem_error_set(err, LCEM_ERR_INTERNAL,
                                              "weak edge coupling of control points %lld and %lld outside the Hessian "
                                              "pattern", (long long)ra, (long long)cb);
                    }
                    h[n++] = (hentry){.pos = pos, .v = v};
                }
            }
    }
    int rc = merge_entries(w, h, n, err);
    free(h);
    if (!rc) w->hpat = p;
    return rc;
}

int lcem_weak_eval(lcem_weak *w, const double *x, double *g, double *hval, const lcem_pattern *pat, lcem_error *err)
{
    if (!w->scaled) return lcem_error_set(err, LCEM_ERR_INTERNAL, "weak edges evaluated before their penalty was scaled");
    double e = 0;
    for (int64_t q = 0; q < w->nq; q++) {
        const lcem_weak_group *G = &w->grp[w->group[q]];
        const double a = G->mu * w->w[q], an = G->mun * w->w[q];
        double r[3], rn[3];
        residual(w, q, x, r, rn);
        for (int c = 0; c < 3; c++) e += 0.5 * (a * r[c] * r[c] + an * rn[c] * rn[c]);
        if (g)
            for (int64_t k = w->qstart[q]; k < w->qstart[q + 1]; k++) {
                double *gk = g + 3 * w->node[k], b = a * w->B[k], bn = an * w->Bn[k];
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

void lcem_weak_reactions(const lcem_weak *w, const double *x, double total[LCEM_NREACTION][3])
{
    for (int64_t q = 0; q < w->nq; q++) {
        const lcem_weak_group *G = &w->grp[w->group[q]];
        double r[3], rn[3];
        residual(w, q, x, r, rn);
        const int slot = lcem_owner_slot(G->owner);
        for (int c = 0; c < 3 && slot >= 0; c++) total[slot][c] -= G->mu * w->w[q] * r[c];
    }
}

void lcem_weak_project(const lcem_weak *w, double *x)
{
    for (int64_t k = 0; k < w->nproj; k++)
        x[w->pdof[k]] = w->pc[k] + (w->pmaster[k] >= 0 ? w->ps[k] * x[w->pmaster[k]] : 0);
}
