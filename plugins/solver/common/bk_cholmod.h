/*
 * plugins/solver/common/bk_cholmod.h - CHOLMOD set-up for the backends that
 * factorise a sparse symmetric matrix (newton, plbfgs): ordering names, the
 * common object from the `ordering` and `supernodal` options, and
 * cholmod_sparse / cholmod_dense views of the backend's arrays (status
 * names and the positive-definiteness verdict: core/util/lcem_cholmod.h,
 * included here).
 *
 * bk_ = "backend kit": the static-inline helpers in plugins/solver/common/
 * that the minimisation backends share (a backend is one shared object and
 * links no common library).  Private to plugins/solver/; not an ABI.
 */
#ifndef LCEM_BK_CHOLMOD_H
#define LCEM_BK_CHOLMOD_H

#include <stddef.h>
#include <suitesparse/cholmod.h>

#include "lcem_cholmod.h" /* status names, the positive-definiteness test */

/* The `ordering` option's values, in the order of its choices string
 * "amd|metis|auto". */
enum { BK_ORD_AMD = 0, BK_ORD_METIS = 1, BK_ORD_AUTO = 2 };

static inline const char *bk_chol_ordering_name(int ord)
{
    switch (ord) {
    case CHOLMOD_NATURAL: return "natural";
    case CHOLMOD_GIVEN: return "given";
    case CHOLMOD_AMD: return "AMD";
    case CHOLMOD_METIS: return "METIS";
    case CHOLMOD_NESDIS: return "NESDIS";
    case CHOLMOD_COLAMD: return "COLAMD";
    case CHOLMOD_POSTORDERED: return "postordered";
    default: return "unknown";
    }
}

/* cholmod_start plus the options: no printing inside the library (status
 * codes carry the news), the factor type, and a fixed ordering unless auto
 * (CHOLMOD's default: AMD, and METIS too when AMD's fill is poor). */
static inline void bk_chol_start(cholmod_common *c, int ordering, int supernodal)
{
    cholmod_start(c);
    c->print = 0;
    c->error_handler = NULL;
    c->supernodal = supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
    if (ordering != BK_ORD_AUTO) {
        c->nmethods = 1;
        c->method[0].ordering = ordering == BK_ORD_AMD ? CHOLMOD_AMD : CHOLMOD_METIS;
        c->postorder = 1;
    }
}

/* A symmetric (upper-stored) CHOLMOD view of n x n CSC arrays owned by the
 * caller (CHOLMOD's matrix type has no const, hence private copies there). */
static inline cholmod_sparse bk_chol_view(size_t n, int *colptr, int *rowind, double *val)
{
    cholmod_sparse A = {0};
    A.nrow = A.ncol = n;
    A.nzmax = (size_t)colptr[n];
    A.p = colptr;
    A.i = rowind;
    A.x = val;
    A.stype = 1;
    A.itype = CHOLMOD_INT;
    A.xtype = CHOLMOD_REAL;
    A.dtype = CHOLMOD_DOUBLE;
    A.sorted = 1;
    A.packed = 1;
    return A;
}

/* A one-column dense view of x[n]. */
static inline cholmod_dense bk_chol_dense_view(size_t n, double *x)
{
    cholmod_dense B = {0};
    B.nrow = B.d = B.nzmax = n;
    B.ncol = 1;
    B.x = x;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    return B;
}

#endif
