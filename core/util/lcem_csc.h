/*
 * core/util/lcem_csc.h - products with a symmetric matrix stored as the
 * upper triangle of a CSC pattern (private, header-only).
 *
 * Shared by the core and the plugins.  The storage is lcem_csc's (see
 * lcem/solver.h): column j holds rows rowind[colptr[j]] .. rowind[colptr[j+1]-1],
 * every stored row <= j, values in val[] at the same positions.
 */
#ifndef LCEM_UTIL_CSC_H
#define LCEM_UTIL_CSC_H

#include "lcem/solver.h"

/* y = A x for the n x n symmetric A whose upper triangle is (colptr,
 * rowind, val).  y must not alias x.  The summation order is fixed: y is
 * zeroed; column by column, the off-diagonal entry (i, j) adds a x_j to y_i
 * at once, while the diagonal and the mirrored entries a x_i are summed in
 * one accumulator that is added to y_j after the column.  With rows sorted
 * within each column (lcem_csc's rule: the diagonal comes last) this gives
 * the same bits as adding every product straight into y entry by entry, the
 * order of the core's former copies (stability, check). */
static inline void lcem_csc_symv_raw(int n, const int *colptr, const int *rowind, const double *val,
                                     const double *x, double *y)
{
    for (int i = 0; i < n; i++) y[i] = 0.0;
    for (int j = 0; j < n; j++) {
        double xj = x[j], s = 0.0;
        for (int q = colptr[j]; q < colptr[j + 1]; q++) {
            int i = rowind[q];
            double a = val[q];
            if (i == j) {
                s += a * xj;
            } else {
                y[i] += a * xj;
                s += a * x[i];
            }
        }
        y[j] += s;
    }
}

/* y = A x for a square upper-stored lcem_csc A (A->upper = 1) with values
 * val (A->colptr[A->ncol] of them). */
static inline void lcem_csc_symv(const lcem_csc *A, const double *val, const double *x, double *y)
{
    lcem_csc_symv_raw(A->ncol, A->colptr, A->rowind, val, x, y);
}

#endif
