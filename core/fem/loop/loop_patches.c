/* core/fem/loop/loop_patches.c - pattern, pair positions and the cluster
 * schedule of an unstructured discretisation (see loop_patches.h). */
#include "fem/loop/loop_patches.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

void lcem_loop_patches_free(lcem_loop_patches *p)
{
    free(p->pat.colptr), free(p->pat.rowind), free(p->roff), free(p->rank);
    free(p->cstart), free(p->cluster), free(p->estart), free(p->elem);
    memset(p, 0, sizeof *p);
}

static int nomem(lcem_error *err) { return lcem_error_set(err, LCEM_ERR_NOMEM, "loop patches: out of memory"); }

/* The vertices coupled with each vertex c and not above it (sorted,
 * including c): lists[start[c] .. start[c+1]-1]. */
static int coupled(const lcem_loop_tables *t, int64_t nn, int64_t **start_out, int **list_out, lcem_error *err)
{
    int64_t *start = calloc((size_t)nn + 1, sizeof(int64_t));
    if (!start) return nomem(err);
    for (int64_t e = 0; e < t->nelem; e++) {
        const int *c = t->ctrl + t->coff[e];
        int K = (int)(t->coff[e + 1] - t->coff[e]);
        for (int ka = 0; ka < K; ka++)
            for (int kb = 0; kb < K; kb++) {
                if (ka != kb && c[ka] == c[kb]) {
                    free(start);
                    return lcem_error_set(err, LCEM_ERR_INVALID,
                                          "element %lld holds control point %d twice (its patch is degenerate)",
                                          (long long)e, c[ka]);
                }
                if (c[ka] < c[kb]) start[c[kb] + 1]++;
            }
    }
    for (int64_t v = 0; v < nn; v++) start[v + 1] += start[v] + 1; /* + the vertex itself */
    int *list = malloc(sizeof(int) * (size_t)(start[nn] ? start[nn] : 1));
    int64_t *fill = malloc(sizeof(int64_t) * (size_t)(nn ? nn : 1));
    if (!list || !fill) {
        free(start), free(list), free(fill);
        return nomem(err);
    }
    for (int64_t v = 0; v < nn; v++) {
        list[start[v]] = (int)v;
        fill[v] = start[v] + 1;
    }
    for (int64_t e = 0; e < t->nelem; e++) {
        const int *c = t->ctrl + t->coff[e];
        int K = (int)(t->coff[e + 1] - t->coff[e]);
        for (int ka = 0; ka < K; ka++)
            for (int kb = 0; kb < K; kb++)
                if (c[ka] < c[kb]) list[fill[c[kb]]++] = c[ka];
    }
    /* sort and drop repeats in place, compacting the lists */
    int64_t w = 0, s0 = 0;
    for (int64_t v = 0; v < nn; v++) {
        int64_t s1 = start[v + 1];
        qsort(list + s0, (size_t)(s1 - s0), sizeof(int), cmp_int);
        start[v] = w;
        for (int64_t k = s0; k < s1; k++)
            if (k == s0 || list[k] != list[k - 1]) list[w++] = list[k];
        s0 = s1;
    }
    start[nn] = w;
    free(fill);
    *start_out = start;
    *list_out = list;
    return 0;
}

static int build_pattern(lcem_loop_patches *p, lcem_error *err)
{
    const lcem_loop_tables *t = p->tab;
    const int64_t nn = p->nnodes;
    int64_t *start = NULL;
    int *list = NULL;
    int rc = coupled(t, nn, &start, &list, err);
    if (rc) return rc;
    /* 3 (len - 1) + (b + 1) entries in column (c, b) */
    int64_t nnz = 0;
    for (int64_t c = 0; c < nn; c++) nnz += 9 * (start[c + 1] - start[c] - 1) + 6;
    if (3 * nn >= INT_MAX || nnz >= INT_MAX) {
        free(start), free(list);
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop patches: a Hessian of %lld entries exceeds int indices",
                              (long long)nnz);
    }
    lcem_pattern *pt = &p->pat;
    pt->n = (int)(3 * nn);
    pt->nnz = (int)nnz;
    pt->colptr = malloc(sizeof(int) * ((size_t)pt->n + 1));
    pt->rowind = malloc(sizeof(int) * (size_t)(nnz ? nnz : 1));
    p->roff = malloc(sizeof(int64_t) * ((size_t)t->nelem + 1));
    if (!pt->colptr || !pt->rowind || !p->roff) {
        free(start), free(list);
        return nomem(err);
    }
    int q = 0;
    for (int64_t c = 0; c < nn; c++)
        for (int b = 0; b < 3; b++) {
            pt->colptr[3 * c + b] = q;
            for (int64_t k = start[c]; k < start[c + 1]; k++) {
                int r = list[k], na = r == c ? b + 1 : 3;
                for (int a = 0; a < na; a++) pt->rowind[q++] = 3 * r + a;
            }
        }
    pt->colptr[pt->n] = q;
    p->roff[0] = 0;
    for (int64_t e = 0; e < t->nelem; e++) {
        int64_t K = t->coff[e + 1] - t->coff[e];
        p->roff[e + 1] = p->roff[e] + K * K;
    }
    p->rank = malloc(sizeof(int) * (size_t)(p->roff[t->nelem] ? p->roff[t->nelem] : 1));
    if (!p->rank) {
        free(start), free(list);
        return nomem(err);
    }
    for (int64_t e = 0; e < t->nelem; e++) {
        const int *c = t->ctrl + t->coff[e];
        int K = (int)(t->coff[e + 1] - t->coff[e]);
        for (int ka = 0; ka < K; ka++)
            for (int kb = 0; kb < K; kb++) {
                int r = c[ka], col = c[kb], rk = -1;
                if (r <= col) {
                    const int *l = list + start[col], *f = bsearch(&r, l, (size_t)(start[col + 1] - start[col]),
                                                                  sizeof(int), cmp_int);
                    rk = (int)(f - l);
                }
                p->rank[p->roff[e] + K * ka + kb] = rk;
            }
    }
    free(start), free(list);
    return 0;
}

/* Bands of X2 as clusters (see the header): band of each element. */
static void bands(const lcem_loop_tables *t, const double *Xref, int *band, int *nband)
{
    double ymin = INFINITY, ymax = -INFINITY, R = 0;
    for (int64_t e = 0; e < t->nelem; e++) {
        const int *c = t->ctrl + t->coff[e];
        int K = (int)(t->coff[e + 1] - t->coff[e]);
        double y0 = Xref[3 * c[0] + 1];
        for (int k = 0; k < K; k++) R = fmax(R, fabs(Xref[3 * c[k] + 1] - y0));
        ymin = fmin(ymin, y0), ymax = fmax(ymax, y0);
    }
    double w = 2.0 * R;
    int nb = 1;
    if (w > 0 && isfinite(ymax - ymin)) {
        double r = floor((ymax - ymin) / w);
        nb = r < 1e6 ? (int)r + 1 : 1000000;
    }
    for (int64_t e = 0; e < t->nelem; e++) {
        int b = nb > 1 ? (int)floor((Xref[3 * t->ctrl[t->coff[e]] + 1] - ymin) / w) : 0;
        band[e] = b < 0 ? 0 : b >= nb ? nb - 1 : b;
    }
    *nband = nb;
}

/* Greedy colouring of the bands by shared control points. */
static int colour(lcem_loop_patches *p, const int *band, int nb, int *col, lcem_error *err)
{
    const lcem_loop_tables *t = p->tab;
    uint64_t *vb = malloc(sizeof(uint64_t) * (size_t)(t->coff[t->nelem] ? t->coff[t->nelem] : 1));
    if (!vb) return nomem(err);
    int64_t n = 0;
    for (int64_t e = 0; e < t->nelem; e++)
        for (int64_t k = t->coff[e]; k < t->coff[e + 1]; k++) vb[n++] = (uint64_t)t->ctrl[k] << 32 | (uint32_t)band[e];
    qsort(vb, (size_t)n, sizeof *vb, cmp_u64);
    /* conflicting band pairs (lo, hi): from each vertex's distinct bands */
    size_t ne = 0, cap = 16;
    uint64_t *ed = malloc(sizeof(uint64_t) * cap);
    int rc = ed ? 0 : nomem(err);
    for (int64_t i = 0; !rc && i < n;) {
        int64_t j = i;
        while (j < n && vb[j] >> 32 == vb[i] >> 32) j++;
        for (int64_t a = i; a < j && !rc; a++)
            for (int64_t b = a + 1; b < j; b++) {
                uint32_t ba = (uint32_t)vb[a], bb = (uint32_t)vb[b];
                if (ba == bb) continue;
                if (ne == cap) {
                    uint64_t *g = realloc(ed, sizeof(uint64_t) * (cap *= 2));
                    if (!g) {
                        rc = nomem(err);
                        break;
                    }
                    ed = g;
                }
                ed[ne++] = (uint64_t)bb << 32 | ba; /* bb > ba: sorted */
            }
        i = j;
    }
    free(vb);
    if (rc) {
        free(ed);
        return rc;
    }
    qsort(ed, ne, sizeof *ed, cmp_u64); /* by the later band, then the earlier one */
    for (int b = 0; b < nb; b++) col[b] = -1;
    size_t k = 0;
    int *stamp = calloc((size_t)nb + 1, sizeof(int)); /* stamp[c] = b + 1: colour c taken for band b */
    if (!stamp) {
        free(ed);
        return nomem(err);
    }
    for (int b = 0; b < nb; b++) {
        for (; k < ne && (int)(ed[k] >> 32) == b; k++) stamp[col[(uint32_t)ed[k]]] = b + 1;
        int c = 0;
        while (stamp[c] == b + 1) c++;
        col[b] = c;
    }
    free(stamp);
    free(ed);
    return 0;
}

static int schedule(lcem_loop_patches *p, const double *Xref, lcem_error *err)
{
    const lcem_loop_tables *t = p->tab;
    int *band = malloc(sizeof(int) * (size_t)(t->nelem ? t->nelem : 1)), nb = 1;
    if (!band) return nomem(err);
    bands(t, Xref, band, &nb);
    int *col = malloc(sizeof(int) * (size_t)nb);
    p->estart = calloc((size_t)nb + 1, sizeof(int64_t));
    p->elem = malloc(sizeof(int) * (size_t)(t->nelem ? t->nelem : 1));
    p->cluster = malloc(sizeof(int) * (size_t)nb);
    int rc = col && p->estart && p->elem && p->cluster ? colour(p, band, nb, col, err) : nomem(err);
    if (!rc) {
        p->ncluster = nb;
        for (int64_t e = 0; e < t->nelem; e++) p->estart[band[e] + 1]++;
        for (int b = 0; b < nb; b++) p->estart[b + 1] += p->estart[b];
        int64_t *fill = malloc(sizeof(int64_t) * (size_t)nb);
        if (!fill) rc = nomem(err);
        for (int b = 0; !rc && b < nb; b++) fill[b] = p->estart[b];
        for (int64_t e = 0; !rc && e < t->nelem; e++) p->elem[fill[band[e]]++] = (int)e;
        free(fill);
        int nc = 0;
        for (int b = 0; b < nb; b++) nc = col[b] + 1 > nc ? col[b] + 1 : nc;
        p->ncolour = nc;
        p->cstart = calloc((size_t)nc + 1, sizeof(int));
        if (!rc && !p->cstart) rc = nomem(err);
        for (int c = 0, q = 0; !rc && c < nc; c++) {
            p->cstart[c] = q;
            for (int b = 0; b < nb; b++)
                if (col[b] == c) p->cluster[q++] = b;
            p->cstart[c + 1] = q;
        }
    }
    free(band);
    free(col);
    return rc;
}

int lcem_loop_patches_build(lcem_loop_patches *p, const lcem_loop_tables *t, int64_t nnodes, const double *Xref,
                            lcem_error *err)
{
    memset(p, 0, sizeof *p);
    p->tab = t;
    p->nnodes = nnodes;
    for (int64_t e = 0; e < t->nelem; e++) {
        int K = (int)(t->coff[e + 1] - t->coff[e]), nq = (int)(t->qoff[e + 1] - t->qoff[e]);
        if (K > p->maxk) p->maxk = K;
        if (nq > p->maxq) p->maxq = nq;
    }
    int rc = build_pattern(p, err);
    if (!rc) rc = schedule(p, Xref, err);
    if (rc) lcem_loop_patches_free(p);
    return rc;
}

void lcem_loop_patches_lumped(const lcem_loop_patches *p, double *lumped)
{
    const lcem_loop_tables *t = p->tab;
    memset(lumped, 0, sizeof(double) * (size_t)p->nnodes);
    for (int64_t e = 0; e < t->nelem; e++) {
        int K = (int)(t->coff[e + 1] - t->coff[e]);
        for (int64_t q = t->qoff[e]; q < t->qoff[e + 1]; q++) {
            const double *W = t->W + t->woff[e] + (size_t)(q - t->qoff[e]) * K * LCEM_LOOP_NBLOCK;
            for (int k = 0; k < K; k++) lumped[t->ctrl[t->coff[e] + k]] += W[LCEM_LOOP_NBLOCK * k] * t->dA[q];
        }
    }
}

void lcem_loop_patches_mass(const lcem_loop_patches *p, double *val)
{
    const lcem_loop_tables *t = p->tab;
    memset(val, 0, sizeof(double) * (size_t)p->pat.nnz);
    for (int64_t e = 0; e < t->nelem; e++) {
        int K = (int)(t->coff[e + 1] - t->coff[e]);
        const int *ctrl = t->ctrl + t->coff[e];
        for (int ka = 0; ka < K; ka++)
            for (int kb = 0; kb < K; kb++) {
                if (ctrl[ka] > ctrl[kb]) continue;
                double m = 0;
                for (int64_t q = t->qoff[e]; q < t->qoff[e + 1]; q++) {
                    const double *W = t->W + t->woff[e] + (size_t)(q - t->qoff[e]) * K * LCEM_LOOP_NBLOCK;
                    m += W[LCEM_LOOP_NBLOCK * ka] * W[LCEM_LOOP_NBLOCK * kb] * t->dA[q];
                }
                for (int c = 0; c < 3; c++) val[lcem_loop_patches_pos(p, e, K, ctrl, ka, c, kb, c)] += m;
            }
    }
}
