/*
 * plugins/solver/common/cholmod_util.h - header-only CHOLMOD helpers shared
 * by the backends that factorise a sparse symmetric matrix (newton, plbfgs):
 * ordering names, the common-object set-up from the `ordering`
 * and `supernodal` options, a cholmod_sparse view of an upper CSC array
 * triple, and the BLAS thread count of a solve (status names and the
 * positive-definiteness verdict: core/util/lcem_cholmod.h).
 */
#ifndef LCEM_CHOLMOD_UTIL_H
#define LCEM_CHOLMOD_UTIL_H

#include <dlfcn.h>
#include <stddef.h>
#include <suitesparse/cholmod.h>

#include "lcem_cholmod.h" /* status names, the positive-definiteness test */

/* The `ordering` option's values, in the order of its choices string
 * "amd|metis|auto". */
enum { SC_ORD_AMD = 0, SC_ORD_METIS = 1, SC_ORD_AUTO = 2 };

static inline const char *sc_chol_ordering_name(int ord)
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
static inline void sc_chol_start(cholmod_common *c, int ordering, int supernodal)
{
    cholmod_start(c);
    c->print = 0;
    c->error_handler = NULL;
    c->supernodal = supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
    if (ordering != SC_ORD_AUTO) {
        c->nmethods = 1;
        c->method[0].ordering = ordering == SC_ORD_AMD ? CHOLMOD_AMD : CHOLMOD_METIS;
        c->postorder = 1;
    }
}

/* A symmetric (upper-stored) CHOLMOD view of n x n CSC arrays owned by the
 * caller (CHOLMOD's matrix type has no const, hence private copies there). */
static inline cholmod_sparse sc_chol_view(size_t n, int *colptr, int *rowind, double *val)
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
static inline cholmod_dense sc_chol_dense_view(size_t n, double *x)
{
    cholmod_dense B = {0};
    B.nrow = B.d = B.nzmax = n;
    B.ncol = 1;
    B.x = x;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    return B;
}

/* The BLAS thread count during a solve.  OpenBLAS's idle worker threads
 * spin in sched_yield between calls; with CHOLMOD's many small supernodal
 * triangular solves between our own (multi-threaded) assembly calls they
 * take a third of the machine (perf, 100 x 40 Down-Up on 2 cores).  The
 * count is process-wide, so it is set for the solve and restored after.
 * Looked up with dlsym: no link-time dependence on OpenBLAS (another BLAS
 * simply has no such knob, and nthreads is then ignored). */
typedef struct sc_blas_threads {
    void (*set)(int);
    int saved; /* -1: nothing to restore */
} sc_blas_threads;

static inline void sc_blas_threads_limit(sc_blas_threads *b, int nthreads)
{
    b->saved = -1;
    b->set = NULL;
    if (nthreads <= 0) return; /* the library's own choice */
    void *set = dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
    void *get = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
    if (!set || !get) return;
    /* POSIX guarantees that dlsym's object pointer converts to a function pointer */
    int (*getf)(void);
    *(void **)&getf = get;
    *(void **)&b->set = set;
    b->saved = getf();
    b->set(nthreads);
}

static inline void sc_blas_threads_restore(sc_blas_threads *b)
{
    if (b->set && b->saved > 0) b->set(b->saved);
    b->saved = -1;
}

#endif
