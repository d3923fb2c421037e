/* core/bc/reduce.c - reduced Hessian pattern and scatter (see reduce.h). */
#include "bc/reduce.h"

#include <stdlib.h>
#include <string.h>

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* z index and coefficient of full dof k, or -1 */
static int64_t zof(const lcem_dofmap *d, int64_t k, double *s)
{
    if (d->kind[k] == LCEM_DOF_FREE) {
        *s = 1;
        return d->zidx[k];
    }
    if (d->kind[k] == LCEM_DOF_DEPENDENT) {
        *s = d->s[k];
        return d->zidx[d->master[k]];
    }
    return -1;
}

int lcem_reduced_build(lcem_reduced *r, const lcem_pattern *full, const lcem_dofmap *d, lcem_error *err)
{
    memset(r, 0, sizeof *r);
    int n = (int)d->n_free;
    r->n = n;
    r->full_nnz = full->nnz;
    int *cnt = calloc((size_t)n + 1, sizeof(int));
    r->map = malloc(sizeof(int) * (size_t)(full->nnz ? full->nnz : 1));
    r->coef = malloc(sizeof(double) * (size_t)(full->nnz ? full->nnz : 1));
    if (!cnt || !r->map || !r->coef) {
        free(cnt);
        lcem_reduced_free(r);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the reduced Hessian");
    }
    /* pass 1: count candidates per reduced column (with duplicates) */
    for (int c = 0; c < full->n; c++) {
        double sc, sr;
        int64_t zc = zof(d, c, &sc);
        if (zc < 0) continue;
        for (int p = full->colptr[c]; p < full->colptr[c + 1]; p++) {
            int64_t zr = zof(d, full->rowind[p], &sr);
            if (zr < 0) continue;
            cnt[(zr > zc ? zr : zc) + 1]++;
        }
    }
    for (int i = 0; i < n; i++) cnt[i + 1] += cnt[i];
    int total = cnt[n];
    int *rows = malloc(sizeof(int) * (size_t)(total ? total : 1));
    int *fill = malloc(sizeof(int) * (size_t)(n ? n : 1));
    if (!rows || !fill) {
        free(cnt);
        free(rows);
        free(fill);
        lcem_reduced_free(r);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the reduced Hessian");
    }
    memcpy(fill, cnt, sizeof(int) * (size_t)n);
    for (int c = 0; c < full->n; c++) {
        double sc, sr;
        int64_t zc = zof(d, c, &sc);
        if (zc < 0) continue;
        for (int p = full->colptr[c]; p < full->colptr[c + 1]; p++) {
            int64_t zr = zof(d, full->rowind[p], &sr);
            if (zr < 0) continue;
            int64_t lo = zr < zc ? zr : zc, hi = zr < zc ? zc : zr;
            rows[fill[hi]++] = (int)lo;
        }
    }
    /* sort and unique each column */
    r->colptr = malloc(sizeof(int) * ((size_t)n + 1));
    if (!r->colptr) {
        free(cnt);
        free(rows);
        free(fill);
        lcem_reduced_free(r);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the reduced Hessian");
    }
    int nnz = 0;
    for (int c = 0; c < n; c++) {
        int a = cnt[c], b = cnt[c + 1];
        qsort(rows + a, (size_t)(b - a), sizeof(int), cmp_int);
        r->colptr[c] = nnz;
        for (int p = a; p < b; p++)
            if (p == a || rows[p] != rows[p - 1]) rows[nnz++] = rows[p];
    }
    r->colptr[n] = nnz;
    r->nnz = nnz;
    r->rowind = rows; /* keeps the (larger) buffer: nnz <= total */
    free(cnt);
    free(fill);
    /* the scatter map */
    for (int c = 0; c < full->n; c++) {
        double sc = 0, sr = 0;
        int64_t zc = zof(d, c, &sc);
        for (int p = full->colptr[c]; p < full->colptr[c + 1]; p++) {
            int rr = full->rowind[p];
            int64_t zr = zc < 0 ? -1 : zof(d, rr, &sr);
            if (zr < 0) {
                r->map[p] = -1;
                r->coef[p] = 0;
                continue;
            }
            int64_t lo = zr < zc ? zr : zc, hi = zr < zc ? zc : zr;
            const int *beg = r->rowind + r->colptr[hi], *end = r->rowind + r->colptr[hi + 1];
            int key = (int)lo;
            const int *f = bsearch(&key, beg, (size_t)(end - beg), sizeof(int), cmp_int);
            r->map[p] = (int)(f - r->rowind);
            /* an off-diagonal full entry stands for two entries of the
             * symmetric matrix; both land on a reduced diagonal */
            r->coef[p] = sr * sc * ((rr != c && zr == zc) ? 2.0 : 1.0);
        }
    }
    return LCEM_OK;
}

void lcem_reduced_free(lcem_reduced *r)
{
    free(r->colptr);
    free(r->rowind);
    free(r->map);
    free(r->coef);
    memset(r, 0, sizeof *r);
}

void lcem_reduced_apply(const lcem_reduced *r, const double *full, double *red)
{
    memset(red, 0, sizeof(double) * (size_t)r->nnz);
    for (int p = 0; p < r->full_nnz; p++)
        if (r->map[p] >= 0) red[r->map[p]] += r->coef[p] * full[p];
}
