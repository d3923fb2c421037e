/*
 * plugins/solver/common/bk_armijo.h - the +inf-aware backtracking Armijo line
 * search of the Newton-type backends (newton, plbfgs).
 *
 * bk_ = "backend kit": the static-inline helpers in plugins/solver/common/
 * that the minimisation backends share (a backend is one shared object and
 * links no common library).  Private to plugins/solver/; not an ABI.
 */
#ifndef LCEM_BK_ARMIJO_H
#define LCEM_BK_ARMIJO_H

#include <math.h>
#include <stdint.h>

#include "lcem/solver.h"
#include "lcem_vec.h"
#include "bk_problem.h"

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
typedef struct bk_ls_opts {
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
} bk_ls_opts;

static inline int bk_armijo(const lcem_problem *p, const bk_ls_opts *o, const double *z, double f0,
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
        int rc = bk_eval(p, zt, ft, gt, nevals, err);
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
                if (gn0 < 0.0) gn0 = bk_gnorm(p, g0);
                if (bk_gnorm(p, gt) < gn0) {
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

#endif
