/*
 * plugins/solver/common/bk_cholmod.h - CHOLMOD set-up for the backends that
 * factorise a sparse symmetric matrix (newton, plbfgs): ordering names, the
 * common object from the `ordering` and `supernodal` options, the check of
 * the Hessian pattern, cholmod_sparse / cholmod_dense views of the
 * backend's arrays, and one factorisation with its solves (bk_chol) (status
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
#include <stdint.h>
#include <suitesparse/cholmod.h>

#include "lcem/solver.h"

#include "lcem_cholmod.h" /* status names, the positive-definiteness test */
#include "lcem_vec.h"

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

/* The reduced Hessian pattern as CHOLMOD takes it: n x n, upper, and n
 * within CHOLMOD's int indices.  Returns 0, or LCEM_ERR_INVALID (err
 * filled, naming the backend) for any other pattern. */
static inline int bk_chol_check_pattern(const lcem_problem *p, const char *backend, lcem_error *err)
{
    const lcem_csc *H = p->hess_pattern;
    int64_t n = p->n;
    if (H->ncol != n || H->nrow != n || !H->upper || n > 0x7fffffff)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "%s: reduced Hessian pattern is %d x %d (upper = %d), expected "
                              "%lld x %lld upper", backend, H->nrow, H->ncol, H->upper, (long long)n,
                              (long long)n);
    return 0;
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

/* One sparse Cholesky factorisation of a fixed pattern and its solves: the
 * common object, the factor, and the workspace that cholmod_solve2 reuses
 * from one solve to the next.  Zero-initialised: nothing to free.  The
 * error messages name the backend. */
typedef struct bk_chol {
    cholmod_common c;
    int started;              /* cholmod_start done */
    cholmod_factor *L;
    cholmod_dense *X, *Y, *E; /* solve workspace */
} bk_chol;

/* cholmod_start with the options (bk_chol_start), then the symbolic
 * analysis of A.  Returns 0, LCEM_ERR_UNSUPPORTED if the ordering asked for
 * METIS and this CHOLMOD has none (its Partition module answers
 * CHOLMOD_NOT_INSTALLED), or LCEM_FAIL_LINALG with CHOLMOD's status. */
static inline int bk_chol_analyze(bk_chol *k, cholmod_sparse *A, int ordering, int supernodal,
                                  const char *backend, lcem_error *err)
{
    bk_chol_start(&k->c, ordering, supernodal);
    k->started = 1;
    k->L = cholmod_analyze(A, &k->c);
    if (k->L) return 0;
    if (k->c.status == CHOLMOD_NOT_INSTALLED)
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                              "%s: ordering = 'metis' but this CHOLMOD build has no METIS (Partition "
                              "module); use 'amd' or 'auto'", backend);
    return lcem_error_set(err, LCEM_FAIL_LINALG, "%s: cholmod_analyze failed: %s", backend,
                          lcem_cholmod_status_name(k->c.status));
}

/* Numeric factorisation of A + shift I; *posdef = lcem_cholmod_posdef of
 * the result.  Returns 0 or LCEM_FAIL_LINALG (CHOLMOD failed outright). */
static inline int bk_chol_factor(bk_chol *k, cholmod_sparse *A, double shift, int *posdef, const char *backend,
                                 lcem_error *err)
{
    double beta[2] = {shift, 0.0};
    *posdef = 0;
    if (!cholmod_factorize_p(A, beta, NULL, 0, k->L, &k->c) || k->c.status < 0)
        return lcem_error_set(err, LCEM_FAIL_LINALG, "%s: cholmod_factorize failed: %s", backend,
                              lcem_cholmod_status_name(k->c.status));
    *posdef = lcem_cholmod_posdef(k->L, &k->c);
    return 0;
}

/* x = (L L')^-1 b for the right-hand side B (a view of b, B->nrow rows).
 * Returns 0 or LCEM_FAIL_LINALG. */
static inline int bk_chol_solve(bk_chol *k, cholmod_dense *B, double *x, const char *backend, lcem_error *err)
{
    if (!cholmod_solve2(CHOLMOD_A, k->L, B, NULL, &k->X, NULL, &k->Y, &k->E, &k->c))
        return lcem_error_set(err, LCEM_FAIL_LINALG, "%s: cholmod_solve failed: %s", backend,
                              lcem_cholmod_status_name(k->c.status));
    lcem_vec_copy(x, k->X->x, (int64_t)B->nrow);
    return 0;
}

static inline void bk_chol_free(bk_chol *k)
{
    if (k->started) {
        cholmod_free_dense(&k->X, &k->c);
        cholmod_free_dense(&k->Y, &k->c);
        cholmod_free_dense(&k->E, &k->c);
        cholmod_free_factor(&k->L, &k->c);
        cholmod_finish(&k->c);
    }
    k->started = 0;
}

#endif
