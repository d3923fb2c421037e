/*
 * plugins/solver/common/bk_spectrum.h - the stability limit of explicit
 * pseudo-dynamics: lambda_max(M^-1 K) by a Gershgorin bound or by Lanczos
 * in the M inner product, and the Rayleigh quotient v.K v / v.M v.
 *
 * bk_ = "backend kit": the static-inline helpers in plugins/solver/common/
 * that the minimisation backends share (a backend is one shared object and
 * links no common library).  Private to plugins/solver/; not an ABI.
 */
#ifndef LCEM_BK_SPECTRUM_H
#define LCEM_BK_SPECTRUM_H

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "lcem/solver.h"
#include "lcem_vec.h"
#include "bk_mass.h"
#include "bk_stiffness.h"

/* Rayleigh quotient v^T K v / v^T M v; kv is workspace (n). */
static inline int bk_rayleigh(bk_stiff *s, bk_mass *m, const double *v, double *kv, double *rq,
                              lcem_error *err)
{
    int rc = bk_stiff_apply(s, v, kv, err);
    if (rc < 0) return rc;
    double vmv = bk_mass_norm2(m, v);
    *rq = vmv > 0.0 ? lcem_vec_dot(v, kv, s->p->n) / vmv : 0.0;
    return 0;
}

/* The `estimate` option's values, in the order of its choices string
 * "auto|gershgorin|lanczos". */
enum bk_estimate { BK_EST_AUTO = 0, BK_EST_GERSHGORIN = 1, BK_EST_LANCZOS = 2 };

/* Gershgorin bound on the spectrum of M^-1 K for a lumped (diagonal) M:
 * max_i sum_j |K_ij| / m_i.  rowsum: workspace (n). */
static inline double bk_lambda_gershgorin(const lcem_csc *H, const double *hval, const bk_mass *m,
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
    for (int i = 0; i < n; i++) lam = fmax(lam, rowsum[i] / bk_mass_diag(m, i));
    return lam;
}

/* Largest eigenvalue of the k x k symmetric tridiagonal T (diagonal a,
 * off-diagonal b[0..k-2]) by Sturm bisection, and the last component of its
 * unit eigenvector by inverse iteration (T - sigma I with sigma just above
 * the eigenvalue is negative definite, so LU without pivoting is stable).
 * work: 2 k doubles. */
static inline double bk_tridiag_top(const double *a, const double *b, int k, double *slast,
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
static inline int bk_lambda_lanczos(bk_stiff *s, bk_mass *m, int k, double *work, double *lambda,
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
    lcem_vec_scale(q, 1.0 / sqrt(bk_mass_norm2(m, q)), n);
    lcem_vec_zero(qp, n);
    lcem_vec_zero(w, n);
    int steps = 0, rc = 0;
    for (int j = 0; j < k; j++) {
        if ((rc = bk_stiff_apply(s, q, kv, err)) < 0) break;
        al[j] = lcem_vec_dot(q, kv, n);
        if ((rc = bk_mass_solve(m, kv, w, err)) < 0) break;
        for (int64_t i = 0; i < n; i++) w[i] -= al[j] * q[i] + (j > 0 ? be[j - 1] * qp[i] : 0.0);
        be[j] = sqrt(fmax(bk_mass_norm2(m, w), 0.0));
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
    double theta = bk_tridiag_top(al, be, steps, &slast, tw);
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
static inline int bk_lambda_max(bk_stiff *s, bk_mass *m, int method, int lanczos_steps, double *work,
                                double *lambda, lcem_error *err)
{
    int gersh = method == BK_EST_GERSHGORIN;
    int rc;
    if (gersh) {
        if (!s->use_hessian || m->consistent)
            return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                  "the Gershgorin estimate needs Hessian values and the lumped mass");
        *lambda = bk_lambda_gershgorin(s->p->hess_pattern, s->hval, m, work);
    } else {
        rc = bk_lambda_lanczos(s, m, lanczos_steps, work, lambda, err);
        if (rc < 0) return rc;
        *lambda *= 1.05;
    }
    if (!(*lambda > 0.0) || !isfinite(*lambda))
        return lcem_error_set(err, LCEM_FAIL_NONFINITE,
                              "stability estimate lambda_max(M^-1 K) = %g: the problem has no "
                              "stiffness at the current point", *lambda);
    return 0;
}

#endif
