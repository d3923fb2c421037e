/*
 * plugins/solver/common/bk_stiffness.h - products K v with the reduced Hessian K
 * (exact values where the problem has them, else gradient differences).
 *
 * bk_ = "backend kit": the static-inline helpers in plugins/solver/common/
 * that the minimisation backends share (a backend is one shared object and
 * links no common library).  Private to plugins/solver/; not an ABI.
 */
#ifndef LCEM_BK_STIFFNESS_H
#define LCEM_BK_STIFFNESS_H

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lcem/solver.h"
#include "lcem_csc.h"
#include "lcem_vec.h"
#include "bk_problem.h"

/* K v at a base point z0 (with gradient g0).  With use_hessian the reduced
 * Hessian is evaluated once per bk_stiff_at (exact, no PSD projection) and
 * applied as a sparse product; otherwise K v is the forward difference
 * (g(z0 + h v) - g(z0)) / h with |h v|_inf = sqrt(eps) * length scale,
 * shrunk by 10 until the probe is admissible. */
typedef struct bk_stiff {
    const lcem_problem *p;
    int use_hessian;
    double *hval;        /* nnz of hess_pattern, owned */
    const double *z0;    /* borrowed, valid between bk_stiff_at and the next move */
    const double *g0;
    double *zt, *gt;     /* owned */
    double lscale;
    long *nevals, *nhess; /* counters, borrowed */
} bk_stiff;

static inline void bk_stiff_free(bk_stiff *s)
{
    free(s->hval);
    free(s->zt);
    free(s->gt);
    s->hval = s->zt = s->gt = NULL;
}

static inline int bk_stiff_init(bk_stiff *s, const lcem_problem *p, int use_hessian, long *nevals,
                                long *nhess, lcem_error *err)
{
    memset(s, 0, sizeof *s);
    s->p = p;
    s->nevals = nevals;
    s->nhess = nhess;
    s->use_hessian = use_hessian && p->hess_pattern && p->hessian;
    if (use_hessian && !s->use_hessian)
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                              "a Hessian-based estimate was requested, but some energy term "
                              "provides no Hessian");
    s->zt = bk_alloc(p->n);
    s->gt = bk_alloc(p->n);
    if (s->use_hessian) s->hval = bk_alloc(p->hess_pattern->colptr[p->hess_pattern->ncol]);
    if (!s->zt || !s->gt || (s->use_hessian && !s->hval)) {
        bk_stiff_free(s);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for stiffness probes (n = %lld)",
                              (long long)p->n);
    }
    return 0;
}

static inline int bk_stiff_at(bk_stiff *s, const double *z0, const double *g0, lcem_error *err)
{
    s->z0 = z0;
    s->g0 = g0;
    s->lscale = bk_length_scale(s->p, z0);
    if (!s->use_hessian) return 0;
    int rc = s->p->hessian(s->p->ctx, z0, s->hval, 0u, err);
    if (s->nhess) (*s->nhess)++;
    if (rc < 0) return rc;
    int64_t nnz = s->p->hess_pattern->colptr[s->p->hess_pattern->ncol];
    if (!lcem_vec_finite(s->hval, nnz))
        return lcem_error_set(err, LCEM_FAIL_NONFINITE, "the Hessian has non-finite entries");
    return 0;
}

/* kv = K v.  Returns LCEM_FAIL_NONFINITE if no admissible probe was found. */
static inline int bk_stiff_apply(bk_stiff *s, const double *v, double *kv, lcem_error *err)
{
    const lcem_problem *p = s->p;
    if (s->use_hessian) {
        lcem_csc_symv(p->hess_pattern, s->hval, v, kv);
        return 0;
    }
    double vn = lcem_vec_norm_inf(v, p->n);
    if (vn == 0.0) {
        lcem_vec_zero(kv, p->n);
        return 0;
    }
    double h = sqrt(DBL_EPSILON) * s->lscale / vn;
    for (int tries = 0; tries < 12; tries++, h *= 0.1) {
        double f;
        lcem_vec_waxpy(s->zt, s->z0, h, v, p->n);
        int rc = bk_eval(p, s->zt, &f, s->gt, s->nevals, err);
        if (rc < 0) return rc;
        if (f < INFINITY) {
            for (int64_t k = 0; k < p->n; k++) kv[k] = (s->gt[k] - s->g0[k]) / h;
            return 0;
        }
    }
    return lcem_error_set(err, LCEM_FAIL_NONFINITE,
                          "no admissible finite-difference probe around the current point");
}

#endif
