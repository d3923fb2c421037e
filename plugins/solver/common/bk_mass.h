/*
 * plugins/solver/common/bk_mass.h - the mass operator M of the pseudo-dynamics
 * backends (dynrelax, fire): lumped or consistent, products and M^-1.
 *
 * bk_ = "backend kit": the static-inline helpers in plugins/solver/common/
 * that the minimisation backends share (a backend is one shared object and
 * links no common library).  Private to plugins/solver/; not an ABI.
 */
#ifndef LCEM_BK_MASS_H
#define LCEM_BK_MASS_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lcem/solver.h"
#include "lcem_csc.h"
#include "lcem_vec.h"
#include "bk_problem.h"

/* The mass operator.  Lumped: the diagonal prob->mass_lumped (unit masses if
 * the host gives none).  Consistent: prob->mass_pattern/mass_val, with M^-1
 * applied by conjugate gradients preconditioned with diag(M) (the consistent
 * mass matrix is well conditioned, so a handful of iterations reach cg_rtol). */
typedef struct bk_mass {
    int64_t n;
    int consistent;
    const double *lumped; /* borrowed; NULL = unit masses */
    const lcem_csc *pat;  /* borrowed (consistent) */
    const double *val;    /* borrowed (consistent) */
    double *diag, *r, *s, *q; /* CG workspace (consistent only), owned */
    double cg_rtol;
    int cg_maxit;
    long cg_iters; /* total CG iterations so far */
} bk_mass;

static inline void bk_mass_free(bk_mass *m)
{
    free(m->diag);
    free(m->r);
    free(m->s);
    free(m->q);
    m->diag = m->r = m->s = m->q = NULL;
}

static inline int bk_mass_init(bk_mass *m, const lcem_problem *p, int consistent, double cg_rtol,
                               lcem_error *err)
{
    memset(m, 0, sizeof *m);
    m->n = p->n;
    m->lumped = p->mass_lumped;
    m->cg_rtol = cg_rtol > 0 ? cg_rtol : 1e-12;
    m->cg_maxit = 1000;
    if (m->lumped) {
        for (int64_t k = 0; k < p->n; k++)
            if (!(m->lumped[k] > 0.0) || !isfinite(m->lumped[k]))
                return lcem_error_set(err, LCEM_ERR_INVALID,
                                      "lumped mass of free variable %lld is %g, expected > 0",
                                      (long long)k, m->lumped[k]);
    }
    if (!consistent) return 0;
    if (!p->mass_pattern || !p->mass_val)
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                              "consistent mass requested, but the problem provides no consistent "
                              "mass matrix (mass_pattern is NULL)");
    if (p->mass_pattern->ncol != p->n || !p->mass_pattern->upper)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "consistent mass matrix is %d x %d (upper = %d), expected %lld x %lld upper",
                              p->mass_pattern->nrow, p->mass_pattern->ncol, p->mass_pattern->upper,
                              (long long)p->n, (long long)p->n);
    m->consistent = 1;
    m->pat = p->mass_pattern;
    m->val = p->mass_val;
    m->diag = bk_alloc(p->n);
    m->r = bk_alloc(p->n);
    m->s = bk_alloc(p->n);
    m->q = bk_alloc(p->n);
    if (!m->diag || !m->r || !m->s || !m->q) {
        bk_mass_free(m);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %lld CG vectors", (long long)p->n);
    }
    for (int j = 0; j < m->pat->ncol; j++)
        for (int q = m->pat->colptr[j]; q < m->pat->colptr[j + 1]; q++)
            if (m->pat->rowind[q] == j) m->diag[j] = m->val[q];
    for (int64_t k = 0; k < p->n; k++)
        if (!(m->diag[k] > 0.0)) {
            bk_mass_free(m);
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "consistent mass diagonal %lld is %g, expected > 0", (long long)k,
                                  m->diag[k]);
        }
    return 0;
}

/* Lumped (diagonal) mass of variable k. */
static inline double bk_mass_diag(const bk_mass *m, int64_t k)
{
    if (m->consistent) return m->diag[k];
    return m->lumped ? m->lumped[k] : 1.0;
}

/* y = M x */
static inline void bk_mass_apply(const bk_mass *m, const double *x, double *y)
{
    if (m->consistent) {
        lcem_csc_symv(m->pat, m->val, x, y);
        return;
    }
    for (int64_t k = 0; k < m->n; k++) y[k] = (m->lumped ? m->lumped[k] : 1.0) * x[k];
}

/* x^T M y */
static inline double bk_mass_dot(bk_mass *m, const double *x, const double *y)
{
    if (m->consistent) {
        lcem_csc_symv(m->pat, m->val, y, m->q);
        return lcem_vec_dot(x, m->q, m->n);
    }
    double s = 0.0;
    for (int64_t k = 0; k < m->n; k++) s += (m->lumped ? m->lumped[k] : 1.0) * x[k] * y[k];
    return s;
}

/* x^T M x (the same operations as bk_mass_dot(m, x, x), so the same bits) */
static inline double bk_mass_norm2(bk_mass *m, const double *x) { return bk_mass_dot(m, x, x); }

/* x = M^-1 b.  Consistent: PCG, x on entry is the initial guess (warm start
 * from the previous solve); fails with LCEM_FAIL_LINALG if cg_maxit
 * iterations do not reach |r| <= cg_rtol |b|. */
static inline int bk_mass_solve(bk_mass *m, const double *b, double *x, lcem_error *err)
{
    int64_t n = m->n;
    if (!m->consistent) {
        for (int64_t k = 0; k < n; k++) x[k] = b[k] / (m->lumped ? m->lumped[k] : 1.0);
        return 0;
    }
    double bn = lcem_vec_norm(b, n);
    if (bn == 0.0) {
        lcem_vec_zero(x, n);
        return 0;
    }
    if (!lcem_vec_finite(x, n)) lcem_vec_zero(x, n);
    double *r = m->r, *s = m->s, *q = m->q;
    lcem_csc_symv(m->pat, m->val, x, q);
    for (int64_t k = 0; k < n; k++) r[k] = b[k] - q[k];
    double rz = 0.0;
    for (int64_t k = 0; k < n; k++) {
        s[k] = r[k] / m->diag[k];
        rz += r[k] * s[k];
    }
    for (int it = 0; it <= m->cg_maxit; it++) {
        if (lcem_vec_norm(r, n) <= m->cg_rtol * bn) return 0;
        if (it == m->cg_maxit) break;
        lcem_csc_symv(m->pat, m->val, s, q);
        double sq = lcem_vec_dot(s, q, n);
        if (!(sq > 0.0)) break;
        double a = rz / sq, rz1 = 0.0;
        for (int64_t k = 0; k < n; k++) {
            x[k] += a * s[k];
            r[k] -= a * q[k];
            rz1 += r[k] * r[k] / m->diag[k];
        }
        double beta = rz1 / rz;
        rz = rz1;
        for (int64_t k = 0; k < n; k++) s[k] = r[k] / m->diag[k] + beta * s[k];
        m->cg_iters++;
    }
    return lcem_error_set(err, LCEM_FAIL_LINALG,
                          "conjugate gradients on the consistent mass matrix did not reach "
                          "relative residual %g in %d iterations (residual %g)",
                          m->cg_rtol, m->cg_maxit, lcem_vec_norm(r, n) / bn);
}

#endif
