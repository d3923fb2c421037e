/*
 * core/bc/reduce.h - the Hessian of the eliminated problem, Z^T H Z.
 *
 * Z has at most one nonzero per row (constraints.h), so every entry of the
 * full Hessian lands in at most one entry of the reduced one, with a fixed
 * coefficient: the reduction is a precomputed scatter.
 */
#ifndef LCEM_REDUCE_H
#define LCEM_REDUCE_H

#include "bc/constraints.h"
#include "lcem/common.h"
#include "fem/pattern.h"

typedef struct lcem_reduced {
    int n, nnz;
    int full_nnz;
    int *colptr, *rowind; /* upper CSC of the reduced Hessian */
    int *map;             /* per full entry: reduced entry, or -1 */
    double *coef;         /* per full entry: its coefficient */
} lcem_reduced;

int lcem_reduced_build(lcem_reduced *r, const lcem_pattern *full, const lcem_dofmap *d, lcem_error *err);
void lcem_reduced_free(lcem_reduced *r);
/* red (r->nnz) = Z^T H Z from the full upper values */
void lcem_reduced_apply(const lcem_reduced *r, const double *full, double *red);

#endif
