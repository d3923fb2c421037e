/*
 * plugins/solver/common/linesearch.h - header-only helpers shared by the
 * minimisation backends (each backend is one shared object and links no
 * common library, so everything here is static inline):
 *
 *   (vectors, upper-CSC products and status names: core/util/lcem_vec.h,
 *   lcem_csc.h and lcem_status.h, shared with the core)
 *   sc_eval       one counted evaluation that never lets NaN through
 *   sc_mass       the mass operator M (lumped or consistent) and M^-1
 *   sc_stiff      products K v with K the reduced Hessian (exact values if
 *                 the problem has them, else gradient differences)
 *   sc_lambda_*   the stability estimate of explicit pseudo-dynamics: the
 *                 largest eigenvalue of M^-1 K (Gershgorin bound or Lanczos)
 *   sc_armijo     a +inf-aware backtracking Armijo line search
 *
 * Conventions: n is the number of free variables; work arrays are owned by
 * the caller unless a *_init function allocated them (then *_free releases
 * them).  Functions that can fail return 0, a negative lcem status with err
 * filled, or a positive lcem_solver_status (LCEM_FAIL_* are negative too).
 */
#ifndef LCEM_SOLVER_COMMON_LINESEARCH_H
#define LCEM_SOLVER_COMMON_LINESEARCH_H

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lcem/solver.h"
#include "lcem_csc.h"
#include "lcem_status.h"
#include "lcem_vec.h"

/* ---------------------------------------------------------------- vectors */

/* Allocate n doubles (at least one, so that n = 0 is not a failure). */
static inline double *sc_alloc(int64_t n)
{
    return (double *)calloc((size_t)(n > 0 ? n : 1), sizeof(double));
}

/* ------------------------------------------------------- sparse symmetric */

/* ------------------------------------------------------------- evaluation */

/* One evaluation of the reduced energy and gradient, counted in *nevals.
 * A NaN or -inf energy, a non-finite gradient or a non-finite z all become
 * f = +INFINITY ("inadmissible, step too long"), so no NaN ever reaches a
 * line search, an integrator or the monitor.  Negative return: the host's
 * own error (err filled by the host). */
static inline int sc_eval(const lcem_problem *p, const double *z, double *f, double *g, long *nevals,
                          lcem_error *err)
{
    if (!lcem_vec_finite(z, p->n)) {
        *f = INFINITY;
        return 0;
    }
    int rc = p->eval(p->ctx, z, f, g, err);
    if (nevals) (*nevals)++;
    if (rc < 0) return rc;
    if (isnan(*f) || *f == -INFINITY) *f = INFINITY;
    if (*f < INFINITY && g && !lcem_vec_finite(g, p->n)) *f = INFINITY;
    return 0;
}

/* The shared gradient norm, or the plain 2-norm if the host gives none. */
static inline double sc_gnorm(const lcem_problem *p, const double *g)
{
    return p->gnorm ? p->gnorm(p->ctx, g) : lcem_vec_norm(g, p->n);
}

static inline void sc_log(const lcem_problem *p, int level, const char *msg)
{
    if (p->log) p->log(p->ctx, level, msg);
}

/* ------------------------------------------------------------ mass matrix */

/* The mass operator.  Lumped: the diagonal prob->mass_lumped (unit masses if
 * the host gives none).  Consistent: prob->mass_pattern/mass_val, with M^-1
 * applied by conjugate gradients preconditioned with diag(M) (the consistent
 * mass matrix is well conditioned, so a handful of iterations reach cg_rtol). */
typedef struct sc_mass {
    int64_t n;
    int consistent;
    const double *lumped; /* borrowed; NULL = unit masses */
    const lcem_csc *pat;  /* borrowed (consistent) */
    const double *val;    /* borrowed (consistent) */
    double *diag, *r, *s, *q; /* CG workspace (consistent only), owned */
    double cg_rtol;
    int cg_maxit;
    long cg_iters; /* total CG iterations so far */
} sc_mass;

static inline void sc_mass_free(sc_mass *m)
{
    free(m->diag);
    free(m->r);
    free(m->s);
    free(m->q);
    m->diag = m->r = m->s = m->q = NULL;
}

static inline int sc_mass_init(sc_mass *m, const lcem_problem *p, int consistent, double cg_rtol,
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
    m->diag = sc_alloc(p->n);
    m->r = sc_alloc(p->n);
    m->s = sc_alloc(p->n);
    m->q = sc_alloc(p->n);
    if (!m->diag || !m->r || !m->s || !m->q) {
        sc_mass_free(m);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %lld CG vectors", (long long)p->n);
    }
    for (int j = 0; j < m->pat->ncol; j++)
        for (int q = m->pat->colptr[j]; q < m->pat->colptr[j + 1]; q++)
            if (m->pat->rowind[q] == j) m->diag[j] = m->val[q];
    for (int64_t k = 0; k < p->n; k++)
        if (!(m->diag[k] > 0.0)) {
            sc_mass_free(m);
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "consistent mass diagonal %lld is %g, expected > 0", (long long)k,
                                  m->diag[k]);
        }
    return 0;
}

/* Lumped (diagonal) mass of variable k. */
static inline double sc_mass_diag(const sc_mass *m, int64_t k)
{
    if (m->consistent) return m->diag[k];
    return m->lumped ? m->lumped[k] : 1.0;
}

/* y = M x */
static inline void sc_mass_apply(const sc_mass *m, const double *x, double *y)
{
    if (m->consistent) {
        lcem_csc_symv(m->pat, m->val, x, y);
        return;
    }
    for (int64_t k = 0; k < m->n; k++) y[k] = (m->lumped ? m->lumped[k] : 1.0) * x[k];
}

/* x^T M x */
static inline double sc_mass_norm2(sc_mass *m, const double *x)
{
    if (m->consistent) {
        lcem_csc_symv(m->pat, m->val, x, m->q);
        return lcem_vec_dot(x, m->q, m->n);
    }
    double s = 0.0;
    for (int64_t k = 0; k < m->n; k++) s += (m->lumped ? m->lumped[k] : 1.0) * x[k] * x[k];
    return s;
}

/* x^T M y */
static inline double sc_mass_dot(sc_mass *m, const double *x, const double *y)
{
    if (m->consistent) {
        lcem_csc_symv(m->pat, m->val, y, m->q);
        return lcem_vec_dot(x, m->q, m->n);
    }
    double s = 0.0;
    for (int64_t k = 0; k < m->n; k++) s += (m->lumped ? m->lumped[k] : 1.0) * x[k] * y[k];
    return s;
}

/* x = M^-1 b.  Consistent: PCG, x on entry is the initial guess (warm start
 * from the previous solve); fails with LCEM_FAIL_LINALG if cg_maxit
 * iterations do not reach |r| <= cg_rtol |b|. */
static inline int sc_mass_solve(sc_mass *m, const double *b, double *x, lcem_error *err)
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

/* Characteristic length of the free variables (m): the larger of |z|_inf and
 * sqrt(mean lumped mass) (the mass is an area, so this is about a mesh
 * spacing).  Used to size finite-difference probes. */
static inline double sc_length_scale(const lcem_problem *p, const double *z)
{
    double mm = 0.0;
    if (p->mass_lumped && p->n > 0) {
        for (int64_t k = 0; k < p->n; k++) mm += p->mass_lumped[k];
        mm /= (double)p->n;
    }
    double l = fmax(lcem_vec_norm_inf(z, p->n), sqrt(mm));
    return l > 0.0 ? l : 1.0;
}

/* ------------------------------------------------------- energy noise */

/* The rounding noise of the energy near z (J), by Moré and Wild's ECnoise
 * (SIAM J. Sci. Comput. 33, 2011): f at the 8 points z + (j - 4) h s,
 * j = 0..7, along a fixed pseudo-random direction s (|s|_inf = 1); the
 * k-th differences of those values, scaled by gamma_k = (k!)^2/(2k)!, have
 * the variance of the noise once the smooth part is negligible.  The
 * estimate is the first level k in 2..5 that agrees to a factor 4 with the
 * levels k - 1 and k + 1 and whose differences change sign.  h starts at 1e-9 times the
 * length scale; too few distinct values multiply it by 100, a smooth trend
 * divides it by 100 (at most 4 tries).
 *
 * Why backends need it: Pi is a sum over quadrature points of densities
 * that are differences of O(1) terms (the nematic reference subtracts
 * W(g0) at every point), so its rounding error is eps * sum |w_q W_q|:
 * 7e-21 J on the Down-Up sheet, 240 eps |Pi| at its minimum.  An energy-based comparison with a
 * noise allowance of a few eps |Pi| then ranks points by rounding noise.
 * Returns 0 (then *noise >= 8 eps |f0|), or a negative error. */
static inline int sc_fnoise(const lcem_problem *p, const double *z, double f0, long *nevals,
                            double *noise, lcem_error *err)
{
    int64_t n = p->n;
    *noise = 8.0 * DBL_EPSILON * fabs(f0);
    double *work = sc_alloc(2 * n), *s = work, *zt = work + n;
    if (!work) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the noise probe (n = %lld)", (long long)n);
    uint64_t seed = 0x2545f4914f6cdd1dull;
    for (int64_t i = 0; i < n; i++) {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        s[i] = (seed >> 63) ? 1.0 : -1.0;
    }
    double L = sc_length_scale(p, z), h = 1e-9 * L;
    int rc = 0;
    for (int attempt = 0; attempt < 4; attempt++) {
        double fv[8], d[8];
        int ndistinct = 0;
        for (int j = 0; j < 8; j++) {
            if (j == 4) {
                fv[j] = f0;
                continue;
            }
            lcem_vec_waxpy(zt, z, (double)(j - 4) * h, s, n);
            if ((rc = sc_eval(p, zt, &fv[j], NULL, nevals, err)) < 0) goto done;
            if (!(fv[j] < INFINITY)) { /* too far: back off */
                h *= 0.01;
                goto next;
            }
        }
        for (int j = 0; j < 8; j++) {
            int dup = 0;
            for (int i = 0; i < j; i++) dup |= fv[i] == fv[j];
            ndistinct += !dup;
        }
        if (ndistinct < 6) { /* h below the resolution of z or of f */
            h *= 100.0;
            continue;
        }
        {
            double lev[7] = {0}, gam = 1.0;
            int sgn[7] = {0};
            for (int j = 0; j < 8; j++) d[j] = fv[j];
            for (int k = 1; k <= 6; k++) {
                for (int j = 0; j < 8 - k; j++) d[j] = d[j + 1] - d[j];
                double mx = -INFINITY, mn = INFINITY, sum = 0.0;
                for (int j = 0; j < 8 - k; j++) {
                    mx = fmax(mx, d[j]);
                    mn = fmin(mn, d[j]);
                    sum += d[j] * d[j];
                }
                sgn[k] = mx > 0.0 && mn < 0.0;
                gam *= 0.5 * (double)k / (2.0 * k - 1.0); /* (k!)^2/(2k)! */
                lev[k] = sqrt(gam * sum / (double)(8 - k));
            }
            for (int k = 2; k <= 5; k++) {
                double lo = fmin(lev[k - 1], fmin(lev[k], lev[k + 1]));
                double hi = fmax(lev[k - 1], fmax(lev[k], lev[k + 1]));
                if (sgn[k] && hi <= 4.0 * lo) {
                    *noise = fmax(*noise, lev[k]);
                    goto done;
                }
            }
            h *= 0.01; /* a smooth trend dominates: closer */
        }
    next:;
    }
done:
    free(work);
    return rc;
}

/* ------------------------------------------------------ stiffness product */

/* K v at a base point z0 (with gradient g0).  With use_hessian the reduced
 * Hessian is evaluated once per sc_stiff_at (exact, no PSD projection) and
 * applied as a sparse product; otherwise K v is the forward difference
 * (g(z0 + h v) - g(z0)) / h with |h v|_inf = sqrt(eps) * length scale,
 * shrunk by 10 until the probe is admissible. */
typedef struct sc_stiff {
    const lcem_problem *p;
    int use_hessian;
    double *hval;        /* nnz of hess_pattern, owned */
    const double *z0;    /* borrowed, valid between sc_stiff_at and the next move */
    const double *g0;
    double *zt, *gt;     /* owned */
    double lscale;
    long *nevals, *nhess; /* counters, borrowed */
} sc_stiff;

static inline void sc_stiff_free(sc_stiff *s)
{
    free(s->hval);
    free(s->zt);
    free(s->gt);
    s->hval = s->zt = s->gt = NULL;
}

static inline int sc_stiff_init(sc_stiff *s, const lcem_problem *p, int use_hessian, long *nevals,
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
    s->zt = sc_alloc(p->n);
    s->gt = sc_alloc(p->n);
    if (s->use_hessian) s->hval = sc_alloc(p->hess_pattern->colptr[p->hess_pattern->ncol]);
    if (!s->zt || !s->gt || (s->use_hessian && !s->hval)) {
        sc_stiff_free(s);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for stiffness probes (n = %lld)",
                              (long long)p->n);
    }
    return 0;
}

static inline int sc_stiff_at(sc_stiff *s, const double *z0, const double *g0, lcem_error *err)
{
    s->z0 = z0;
    s->g0 = g0;
    s->lscale = sc_length_scale(s->p, z0);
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
static inline int sc_stiff_apply(sc_stiff *s, const double *v, double *kv, lcem_error *err)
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
        int rc = sc_eval(p, s->zt, &f, s->gt, s->nevals, err);
        if (rc < 0) return rc;
        if (f < INFINITY) {
            for (int64_t k = 0; k < p->n; k++) kv[k] = (s->gt[k] - s->g0[k]) / h;
            return 0;
        }
    }
    return lcem_error_set(err, LCEM_FAIL_NONFINITE,
                          "no admissible finite-difference probe around the current point");
}

/* Rayleigh quotient v^T K v / v^T M v; kv is workspace (n). */
static inline int sc_rayleigh(sc_stiff *s, sc_mass *m, const double *v, double *kv, double *rq,
                              lcem_error *err)
{
    int rc = sc_stiff_apply(s, v, kv, err);
    if (rc < 0) return rc;
    double vmv = sc_mass_norm2(m, v);
    *rq = vmv > 0.0 ? lcem_vec_dot(v, kv, s->p->n) / vmv : 0.0;
    return 0;
}

/* ---------------------------------------------------- stability estimate */

enum sc_estimate { SC_EST_AUTO = 0, SC_EST_GERSHGORIN = 1, SC_EST_LANCZOS = 2 };

/* Gershgorin bound on the spectrum of M^-1 K for a lumped (diagonal) M:
 * max_i sum_j |K_ij| / m_i.  rowsum: workspace (n). */
static inline double sc_lambda_gershgorin(const lcem_csc *H, const double *hval, const sc_mass *m,
                                          double *rowsum)
{
    int n = H->ncol;
    for (int i = 0; i < n; i++) rowsum[i] = 0.0;
    for (int j = 0; j < n; j++)
        for (int q = H->colptr[j]; q < H->colptr[j + 1]; q++) {
            int i = H->rowind[q];
            double a = fabs(hval[q]);
            rowsum[j] += a;
            if (i != j) rowsum[i] += a;
        }
    double lam = 0.0;
    for (int i = 0; i < n; i++) lam = fmax(lam, rowsum[i] / sc_mass_diag(m, i));
    return lam;
}

/* Largest eigenvalue of the k x k symmetric tridiagonal T (diagonal a,
 * off-diagonal b[0..k-2]) by Sturm bisection, and the last component of its
 * unit eigenvector by inverse iteration (T - sigma I with sigma just above
 * the eigenvalue is negative definite, so LU without pivoting is stable).
 * work: 2 k doubles. */
static inline double sc_tridiag_top(const double *a, const double *b, int k, double *slast,
                                    double *work)
{
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < k; i++) {
        double r = (i > 0 ? fabs(b[i - 1]) : 0.0) + (i < k - 1 ? fabs(b[i]) : 0.0);
        lo = fmin(lo, a[i] - r);
        hi = fmax(hi, a[i] + r);
    }
    double spread = fmax(hi - lo, DBL_MIN);
    for (int it = 0; it < 200 && hi - lo > 4.0 * DBL_EPSILON * fmax(fabs(hi), fabs(lo)); it++) {
        double x = 0.5 * (lo + hi), d = 1.0;
        int below = 0; /* eigenvalues < x */
        for (int i = 0; i < k; i++) {
            d = (a[i] - x) - (i > 0 ? b[i - 1] * b[i - 1] / d : 0.0);
            if (d == 0.0) d = -DBL_EPSILON * spread;
            below += d < 0.0;
        }
        if (below == k) hi = x;
        else lo = x;
    }
    double theta = hi, sigma = hi + 1e-10 * spread;
    double *y = work, *u = work + k;
    for (int i = 0; i < k; i++) y[i] = 1.0;
    for (int rep = 0; rep < 3; rep++) {
        /* solve (T - sigma I) y_new = y: LU with u = pivots */
        for (int i = 0; i < k; i++) {
            u[i] = (a[i] - sigma) - (i > 0 ? b[i - 1] * b[i - 1] / u[i - 1] : 0.0);
            if (i > 0) y[i] -= b[i - 1] / u[i - 1] * y[i - 1];
        }
        for (int i = k - 1; i >= 0; i--) y[i] = (y[i] - (i < k - 1 ? b[i] * y[i + 1] : 0.0)) / u[i];
        double nr = 0.0;
        for (int i = 0; i < k; i++) nr += y[i] * y[i];
        nr = sqrt(nr);
        if (!(nr > 0.0) || !isfinite(nr)) break;
        for (int i = 0; i < k; i++) y[i] /= nr;
    }
    *slast = isfinite(y[k - 1]) ? fabs(y[k - 1]) : 1.0;
    return theta;
}

/* lambda_max(M^-1 K) by k steps of Lanczos in the M inner product (M^-1 K
 * is symmetric there), from a fixed pseudo-random start (reproducible bits),
 * returned as the Zhou-Li upper estimate theta_max + |beta_k s_k| (largest
 * Ritz value plus its residual norm): Ritz values approach lambda_max from
 * below, the residual term makes the estimate safe in practice even where
 * the top of the spectrum is dense, which defeats the power method.
 * work: 4 n doubles. */
static inline int sc_lambda_lanczos(sc_stiff *s, sc_mass *m, int k, double *work, double *lambda,
                                    lcem_error *err)
{
    int64_t n = s->p->n;
    if (k > n) k = (int)n;
    if (k < 1) k = 1;
    double *q = work, *qp = work + n, *kv = work + 2 * n, *w = work + 3 * n;
    double *t = (double *)malloc(sizeof(double) * 4 * (size_t)k);
    if (!t) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %d Lanczos steps", k);
    double *al = t, *be = t + k, *tw = t + 2 * k;
    uint64_t seed = 0x9e3779b97f4a7c15ull;
    for (int64_t i = 0; i < n; i++) {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        q[i] = (double)(seed >> 11) * (2.0 / 9007199254740992.0) - 1.0;
    }
    lcem_vec_scale(q, 1.0 / sqrt(sc_mass_norm2(m, q)), n);
    lcem_vec_zero(qp, n);
    lcem_vec_zero(w, n);
    int steps = 0, rc = 0;
    for (int j = 0; j < k; j++) {
        if ((rc = sc_stiff_apply(s, q, kv, err)) < 0) break;
        al[j] = lcem_vec_dot(q, kv, n);
        if ((rc = sc_mass_solve(m, kv, w, err)) < 0) break;
        for (int64_t i = 0; i < n; i++) w[i] -= al[j] * q[i] + (j > 0 ? be[j - 1] * qp[i] : 0.0);
        be[j] = sqrt(fmax(sc_mass_norm2(m, w), 0.0));
        steps = j + 1;
        if (!(be[j] > 1e-13 * fabs(al[j])) || !isfinite(be[j])) {
            be[j] = isfinite(be[j]) ? be[j] : 0.0;
            break; /* invariant subspace: the Ritz values are exact */
        }
        for (int64_t i = 0; i < n; i++) {
            qp[i] = q[i];
            q[i] = w[i] / be[j];
        }
    }
    if (rc < 0) {
        free(t);
        return rc;
    }
    double slast;
    double theta = sc_tridiag_top(al, be, steps, &slast, tw);
    *lambda = theta + fabs(be[steps - 1]) * slast;
    free(t);
    return 0;
}

/* lambda_max(M^-1 K) at s's base point by the requested method.  auto is
 * Lanczos (with Hessian products when the problem has Hessians): on the
 * sheet the Gershgorin bound is 2.9 times lambda_max (20 x 8 cells), which
 * costs a factor 1.7 in the explicit step, while Lanczos is within 0.1 %.
 * The Lanczos value is returned 5 % high: at dt = 2/omega_max exactly the
 * top mode of the leapfrog neither grows nor decays whatever the damping
 * (a root at -1), so a tight estimate with safety = 1 would never converge;
 * with the headroom that mode decays like the others for eta dt < 0.4.
 * work: 4 n doubles. */
static inline int sc_lambda_max(sc_stiff *s, sc_mass *m, int method, int lanczos_steps, double *work,
                                double *lambda, lcem_error *err)
{
    int gersh = method == SC_EST_GERSHGORIN;
    int rc;
    if (gersh) {
        if (!s->use_hessian || m->consistent)
            return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                  "the Gershgorin estimate needs Hessian values and the lumped mass");
        *lambda = sc_lambda_gershgorin(s->p->hess_pattern, s->hval, m, work);
    } else {
        rc = sc_lambda_lanczos(s, m, lanczos_steps, work, lambda, err);
        if (rc < 0) return rc;
        *lambda *= 1.05;
    }
    if (!(*lambda > 0.0) || !isfinite(*lambda))
        return lcem_error_set(err, LCEM_FAIL_NONFINITE,
                              "stability estimate lambda_max(M^-1 K) = %g: the problem has no "
                              "stiffness at the current point", *lambda);
    return 0;
}

/* ------------------------------------------------------------ line search */

/* Backtracking Armijo search along a descent direction d from z (energy f0,
 * gradient g0): trial points z + alpha d for alpha = alpha0, then shrinking.
 * An inadmissible trial (f = +inf) halves alpha; a finite trial that fails
 * the sufficient-decrease test f <= f0 + c1 alpha g0.d moves alpha to the
 * minimiser of the quadratic interpolant, kept in [0.1, 0.5] alpha.
 * Near a minimiser the predicted decrease sinks below the rounding of f, so
 * a trial is also accepted if f <= f0 + fnoise and the shared gradient norm
 * has dropped (this keeps Newton's quadratic convergence down to the
 * tolerance instead of stalling on rounding noise).
 * On success (0) zt/ft/gt/alpha hold the accepted trial; LCEM_FAIL_STALLED
 * if d is not a descent direction or max_trials trials fail; negative: a
 * host error. */
typedef struct sc_ls_opts {
    double c1;        /* sufficient decrease, e.g. 1e-4 */
    double fnoise;    /* rounding level of f (J), e.g. 16 eps |f| */
    int max_trials;   /* e.g. 60 */
    double wolfe_eps; /* > 0: also accept a trial with f <= f0 + wolfe_eps
                         whose slope along d lies in Hager and Zhang's
                         approximate Wolfe band 0.9 g0.d <= gt.d <= -0.8 g0.d
                         (SIAM J. Optim. 16, 2005; for a quadratic: 0.1 to 1.8
                         times the exact line minimiser).  The slope is
                         accurate long after f stops resolving the steps, so
                         this keeps quasi-Newton steps of the right length
                         where the Armijo test only sees rounding noise;
                         unlike the gradient-norm test it also accepts the
                         good steps that raise |g| on the way down.
                         0: off */
} sc_ls_opts;

static inline int sc_armijo(const lcem_problem *p, const sc_ls_opts *o, const double *z, double f0,
                            const double *g0, const double *d, double alpha0, double *zt, double *ft,
                            double *gt, double *alpha, long *nevals, lcem_error *err)
{
    int64_t n = p->n;
    double gd = lcem_vec_dot(g0, d, n);
    if (!(gd < 0.0)) return LCEM_FAIL_STALLED;
    double gn0 = -1.0; /* computed lazily */
    double a = alpha0;
    for (int t = 0; t < o->max_trials; t++) {
        lcem_vec_waxpy(zt, z, a, d, n);
        int rc = sc_eval(p, zt, ft, gt, nevals, err);
        if (rc < 0) return rc;
        if (*ft < INFINITY) {
            if (*ft <= f0 + o->c1 * a * gd) {
                *alpha = a;
                return 0;
            }
            if (o->wolfe_eps > 0.0 && *ft <= f0 + o->wolfe_eps) {
                double gtd = lcem_vec_dot(gt, d, n);
                if (gtd >= 0.9 * gd && gtd <= -0.8 * gd) {
                    *alpha = a;
                    return 0;
                }
            }
            if (*ft <= f0 + o->fnoise) {
                if (gn0 < 0.0) gn0 = sc_gnorm(p, g0);
                if (sc_gnorm(p, gt) < gn0) {
                    *alpha = a;
                    return 0;
                }
            }
            double den = 2.0 * (*ft - f0 - gd * a);
            double an = den > 0.0 ? -gd * a * a / den : 0.5 * a;
            a = fmin(fmax(an, 0.1 * a), 0.5 * a);
        } else {
            a *= 0.5;
        }
    }
    return LCEM_FAIL_STALLED;
}

/* ------------------------------------------------------- result handling */

static inline LCEM_PRINTF(2, 3) void sc_message(lcem_solver_result *res, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(res->message, sizeof res->message, fmt, ap);
    va_end(ap);
}

/* Default message for a finished run, if the backend set none. */
static inline void sc_finish_message(lcem_solver_result *res, const char *name, int status, long iter,
                                     const lcem_error *err)
{
    if (res->message[0]) return;
    if (status < 0 && err && err->msg[0])
        snprintf(res->message, sizeof res->message, "%s: %.*s", name, 200, err->msg);
    else
        snprintf(res->message, sizeof res->message, "%s: %s after %ld iterations", name,
                 lcem_solver_status_name(status), iter);
}

/* Report one iterate; returns report()'s value (0 or a positive stop). */
static inline int sc_report(const lcem_problem *p, long iter, long nevals, double f, const double *g,
                            double step, const double *z)
{
    lcem_iterate it = {.iter = iter, .nevals = nevals, .f = f, .g = g, .step = step};
    int rc = p->report ? p->report(p->ctx, &it, z) : 0;
    return rc > 0 ? rc : 0;
}

/* Reset what a backend reports (multipliers untouched). */
static inline void sc_res_init(lcem_solver_result *res)
{
    res->status = 0;
    res->iterations = res->evaluations = res->hessians = 0;
    res->f = NAN;
    res->message[0] = '\0';
    res->have_multipliers = 0;
}

/* Evaluate the start point.  Returns 0, a negative host error, or
 * LCEM_FAIL_NONFINITE (err filled) if the start is inadmissible. */
static inline int sc_start(const lcem_problem *p, const double *z, double *f, double *g, long *nevals,
                           lcem_error *err)
{
    int rc = sc_eval(p, z, f, g, nevals, err);
    if (rc < 0) return rc;
    if (!(*f < INFINITY))
        return lcem_error_set(err, LCEM_FAIL_NONFINITE,
                              "the energy at the start point is not finite (inadmissible start)");
    return 0;
}

#endif
