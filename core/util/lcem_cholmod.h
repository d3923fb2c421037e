/*
 * core/util/lcem_cholmod.h - CHOLMOD status names and the
 * positive-definiteness verdict of a factor (private, header-only).
 *
 * Shared by the core (stability) and the backends that factorise (newton,
 * plbfgs).  Guarded so that every file may include it: the helpers exist
 * only where CHOLMOD's header is in the translation unit, i.e. after
 * <suitesparse/cholmod.h>, or when the build defines LCEM_HAVE_CHOLMOD (the
 * header is then included here).  In a file built without CHOLMOD this
 * header declares nothing, and a call to a helper is a compile error
 * (implicit declaration) rather than a silent fallback.
 */
#ifndef LCEM_UTIL_CHOLMOD_H
#define LCEM_UTIL_CHOLMOD_H

#if defined(LCEM_HAVE_CHOLMOD) && !defined(CHOLMOD_OK)
#include <suitesparse/cholmod.h>
#endif

#if defined(CHOLMOD_OK)

#include <stddef.h>

/* A readable name of a cholmod_common.status value: 0 ok, negative fatal,
 * positive a warning (CHOLMOD_NOT_POSDEF is the one Newton acts on). */
static inline const char *lcem_cholmod_status_name(int status)
{
    switch (status) {
    case CHOLMOD_OK: return "ok";
    case CHOLMOD_NOT_INSTALLED: return "method not installed";
    case CHOLMOD_OUT_OF_MEMORY: return "out of memory";
    case CHOLMOD_TOO_LARGE: return "integer overflow (matrix too large)";
    case CHOLMOD_INVALID: return "invalid input";
    case CHOLMOD_GPU_PROBLEM: return "GPU problem";
    case CHOLMOD_NOT_POSDEF: return "not positive definite";
    case CHOLMOD_DSMALL: return "tiny diagonal entry";
    default: return "unknown status";
    }
}

/* 1 if the matrix factored into L (by cholmod_factorize with common c) is
 * positive definite, else 0.  For LL' (supernodal, or simplicial LL')
 * CHOLMOD's own verdict decides: status NOT_POSDEF or a factorisation that
 * stopped at column L->minor < n.  A simplicial LDL' factor also needs
 * every pivot D_jj > 0: CHOLMOD's LDL' runs through negative pivots (an
 * indefinite matrix then factors "successfully"), and D_jj is the first
 * entry of column j of L->x. */
static inline int lcem_cholmod_posdef(const cholmod_factor *L, const cholmod_common *c)
{
    if (c->status == CHOLMOD_NOT_POSDEF || L->minor < L->n) return 0;
    if (!L->is_super && !L->is_ll) {
        const int *lp = L->p;
        const double *lx = L->x;
        for (size_t j = 0; j < L->n; j++)
            if (!(lx[lp[j]] > 0.0)) return 0;
    }
    return 1;
}

#endif /* CHOLMOD_OK */
#endif
