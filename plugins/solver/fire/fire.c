/*
 * plugins/solver/fire/fire.c - FIRE, the fast inertial relaxation engine
 * (Bitzek, Koskinen, Gaehler, Moseler, Gumbsch, PRL 97, 170201, 2006) with
 * the integrator and the backtracking of FIRE 2.0 (Guenole et al., Comput.
 * Mater. Sci. 175, 109584, 2020).
 *
 * Mass-weighted: the pseudo-dynamics is M z'' = -grad Pi with M the lumped
 * mass, and the velocity mixing v <- (1 - alpha) v + alpha |v| F^ is done in
 * the mass metric (|v|_M = sqrt(v.M v), F^ = -M^-1 g / |g|_{M^-1}), which is
 * plain FIRE in the coordinates M^(1/2) z.  The power is P = -g.v.
 * Semi-implicit Euler: v += dt M^-1 F, mix, z += dt v.
 *
 * dt0 comes from the stability estimate shared with dynrelax:
 * dt0 = dt0_factor * 2 / sqrt(lambda_max(M^-1 K)), dt_max = dt_max_factor *
 * dt0, dt_min = 0.02 dt0; the defaults (0.05, 10) put dt_max at half the
 * stability limit of the start, so the largest steps stay stable.
 * P <= 0: dt *= f_dec (not below dt_min), alpha = alpha_start,
 * z -= dt v / 2, v = 0 (FIRE 2.0).  A trial point that
 * is inadmissible (+inf) or raises the energy by more than energy_tol is
 * not taken: back to the last evaluated point, v = 0, dt *= f_dec (without
 * the dt_min floor, so the step always shrinks below the barrier).
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcem/plugin.h"
#include "lcem/solver.h"
#include "lcem_status.h"
#include "lcem_vec.h"
#include "bk_mass.h"
#include "bk_problem.h"
#include "bk_result.h"
#include "bk_spectrum.h"
#include "bk_stiffness.h"

enum {
    P_DT0_FACTOR,
    P_DT_MAX_FACTOR,
    P_N_MIN,
    P_F_INC,
    P_F_DEC,
    P_ALPHA_START,
    P_F_ALPHA,
    P_ESTIMATE,
    P_LANCZOS_STEPS,
    P_ENERGY_TOL,
    P_N_NEG_MAX,
    P_REFRESH,
    P_COUNT
};

static const lcem_param_spec fire_params[P_COUNT] = {
    [P_DT0_FACTOR] = {"dt0_factor", LCEM_PARAM_REAL, "1", 0.05, 0.0, 1.0, NULL, {0, 0},
                      LCEM_PARAM_MIN_OPEN,
                      "initial step as a fraction of the stability limit: dt0 = dt0_factor * 2 / "
                      "sqrt(lambda_max(M^-1 K)) (with dt_max_factor 10: dt_max = half the limit)"},
    [P_DT_MAX_FACTOR] = {"dt_max_factor", LCEM_PARAM_REAL, "1", 10.0, 1.0, 1000.0, NULL, {0, 0}, 0,
                         "largest step as a multiple of dt0 (Bitzek et al.: 10)"},
    [P_N_MIN] = {"n_min", LCEM_PARAM_INT, "1", 5, 0, 1e6, NULL, {0, 0}, 0,
                 "steps with P > 0 before dt may grow (N_min)"},
    [P_F_INC] = {"f_inc", LCEM_PARAM_REAL, "1", 1.1, 1.0, 2.0, NULL, {0, 0}, 0,
                 "factor by which dt grows after n_min steps with P > 0"},
    [P_F_DEC] = {"f_dec", LCEM_PARAM_REAL, "1", 0.5, 0.0, 1.0, NULL, {0, 0},
                 LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN, "factor by which dt shrinks when P <= 0"},
    [P_ALPHA_START] = {"alpha_start", LCEM_PARAM_REAL, "1", 0.1, 0.0, 1.0, NULL, {0, 0},
                       LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                       "velocity mixing parameter after a restart"},
    [P_F_ALPHA] = {"f_alpha", LCEM_PARAM_REAL, "1", 0.99, 0.0, 1.0, NULL, {0, 0}, LCEM_PARAM_MIN_OPEN,
                   "factor by which alpha shrinks after n_min steps with P > 0"},
    [P_ESTIMATE] = {"estimate", LCEM_PARAM_ENUM, "1", 0, 0, 0, "auto|gershgorin|lanczos", {0, 0}, 0,
                    "how lambda_max(M^-1 K) for dt0 is estimated: Gershgorin bound on the Hessian, "
                    "Lanczos with the Zhou-Li upper estimate plus 5 % (Hessian products or "
                    "gradient differences), auto (= lanczos: Gershgorin is 3x high on the sheet)"},
    [P_LANCZOS_STEPS] = {"lanczos_steps", LCEM_PARAM_INT, "1", 30, 2, 1000, NULL, {0, 0}, 0,
                         "Lanczos steps of the estimate"},
    [P_ENERGY_TOL] = {"energy_tol", LCEM_PARAM_REAL, "1", 1e-4, 0.0, 1.0, NULL, {0, 0}, 0,
                      "a trial point whose energy exceeds the last one by more than energy_tol * "
                      "(|Pi| + energy released so far) is not taken"},
    [P_N_NEG_MAX] = {"n_neg_max", LCEM_PARAM_INT, "1", 2000, 1, 1e9, NULL, {0, 0}, 0,
                     "consecutive steps with P <= 0 after which the run counts as stalled"},
    [P_REFRESH] = {"refresh", LCEM_PARAM_INT, "1", 500, 0, 1e9, NULL, {0, 0}, 0,
                   "accepted steps between re-estimates of lambda_max, which reset dt0, dt_max and "
                   "dt_min (0 = only at the start)"},
};

typedef struct fire_opts {
    double dt0_factor, dt_max_factor, f_inc, f_dec, alpha_start, f_alpha, energy_tol;
    long n_min, n_neg_max, refresh;
    int estimate, lanczos_steps;
} fire_opts;

static int fire_create(void **state, const lcem_param_value *v, lcem_error *err)
{
    fire_opts *o = calloc(1, sizeof *o);
    if (!o) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for fire options");
    o->dt0_factor = v[P_DT0_FACTOR].r;
    o->dt_max_factor = v[P_DT_MAX_FACTOR].r;
    o->n_min = (long)v[P_N_MIN].i;
    o->f_inc = v[P_F_INC].r;
    o->f_dec = v[P_F_DEC].r;
    o->alpha_start = v[P_ALPHA_START].r;
    o->f_alpha = v[P_F_ALPHA].r;
    o->estimate = (int)v[P_ESTIMATE].i;
    o->lanczos_steps = (int)v[P_LANCZOS_STEPS].i;
    o->energy_tol = v[P_ENERGY_TOL].r;
    o->n_neg_max = (long)v[P_N_NEG_MAX].i;
    o->refresh = (long)v[P_REFRESH].i;
    *state = o;
    return 0;
}

static void fire_destroy(void *state) { free(state); }

enum { W_X, W_G, W_V, W_A, W_XA, W_XT, W_GT, W_XB, W_EST, W_COUNT };

static int fire_minimize(void *state, const lcem_problem *p, double *z, lcem_solver_result *res,
                         lcem_error *err)
{
    const fire_opts *o = state;
    int64_t n = p->n;
    long nev = 0, nh = 0, iter = 0, npos = 0, nneg = 0, nrej = 0;
    double *w[W_COUNT] = {0};
    bk_mass mass = {0};
    bk_stiff st = {0};
    int status = 0;
    double f = INFINITY, fb = INFINITY, dt = 0.0, lam = 0.0;

    bk_res_init(res);
    for (int k = 0; k < W_COUNT; k++)
        if (!(w[k] = bk_alloc(k == W_EST ? 4 * n : n))) {
            status = lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory (n = %lld)", (long long)n);
            goto out;
        }
    double *x = w[W_X], *g = w[W_G], *v = w[W_V], *a = w[W_A], *xa = w[W_XA], *xt = w[W_XT];
    double *gt = w[W_GT], *xb = w[W_XB];

    lcem_vec_copy(x, z, n);
    if ((status = bk_start(p, x, &f, g, &nev, err)) != 0) goto out;
    lcem_vec_copy(xa, x, n);
    lcem_vec_copy(xb, x, n);
    fb = f;
    if ((status = bk_report(p, 0, nev, f, g, 0.0, x)) != 0 || n == 0) {
        if (!status) status = LCEM_CONVERGED_GRAD;
        goto out;
    }
    if ((status = bk_mass_init(&mass, p, 0, 0.0, err)) != 0) goto out;
    int have_h = p->hess_pattern && p->hessian;
    if ((status = bk_stiff_init(&st, p, o->estimate == BK_EST_GERSHGORIN ? 1 : have_h, &nev, &nh,
                                err)) != 0)
        goto out;
    if ((status = bk_stiff_at(&st, x, g, err)) != 0) goto out;
    if ((status = bk_lambda_max(&st, &mass, o->estimate, o->lanczos_steps, w[W_EST], &lam, err)) != 0)
        goto out;
    double dt0 = o->dt0_factor * 2.0 / sqrt(lam);
    double dt_max = o->dt_max_factor * dt0, dt_min = 0.02 * dt0;
    const double f_start = f;
    double alpha = o->alpha_start, fa = f; /* fa: energy at xa, the last evaluated point */
    dt = dt0;
    lcem_vec_zero(v, n);
    int fresh = 1; /* v was zeroed on purpose: no power to judge yet */

    for (;;) {
        double P = -lcem_vec_dot(g, v, n);
        if (fresh) {
            fresh = 0;
            P = 0.0;
        } else if (P > 0.0) {
            npos++;
            nneg = 0;
            if (npos > o->n_min) {
                dt = fmin(dt * o->f_inc, dt_max);
                alpha *= o->f_alpha;
            }
        } else {
            npos = 0;
            if (++nneg > o->n_neg_max) {
                bk_message(res, "fire: %ld consecutive steps without descent (P <= 0)", nneg - 1);
                status = lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
                goto out;
            }
            if (dt * o->f_dec >= dt_min) dt *= o->f_dec;
            alpha = o->alpha_start;
            lcem_vec_axpy(x, -0.5 * dt, v, n); /* FIRE 2.0: back half a step */
            lcem_vec_zero(v, n);
        }
        /* semi-implicit Euler with mixing in the mass metric */
        (void)bk_mass_solve(&mass, g, a, err); /* lumped: a division, cannot fail */
        lcem_vec_axpy(v, -dt, a, n);
        if (P > 0.0) {
            double vn = sqrt(bk_mass_norm2(&mass, v)), gn = sqrt(lcem_vec_dot(g, a, n));
            double c = gn > 0.0 ? alpha * vn / gn : 0.0;
            for (int64_t k = 0; k < n; k++) v[k] = (1.0 - alpha) * v[k] - c * a[k];
        }
        lcem_vec_waxpy(xt, x, dt, v, n);
        double ft;
        if ((status = bk_eval(p, xt, &ft, gt, &nev, err)) != 0) goto out;
        double tol = o->energy_tol * (fabs(fa) + (f_start - fb)) + 32.0 * DBL_EPSILON * fabs(fa);
        if (!(ft < INFINITY) || !(ft <= fa + tol)) {
            /* inadmissible or uphill: back to the last evaluated point */
            nrej++;
            lcem_vec_copy(x, xa, n);
            lcem_vec_zero(v, n);
            dt *= o->f_dec;
            alpha = o->alpha_start;
            npos = 0;
            fresh = 1;
            if (dt < 1e-12 * dt0) {
                bk_message(res, "fire: no admissible step down to dt = %g (dt0 = %g)", dt, dt0);
                status = lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
                goto out;
            }
            continue;
        }
        double step = 0.0;
        for (int64_t k = 0; k < n; k++) step += (xt[k] - xa[k]) * (xt[k] - xa[k]);
        lcem_vec_copy(x, xt, n);
        lcem_vec_copy(xa, xt, n);
        lcem_vec_copy(g, gt, n);
        f = fa = ft;
        iter++;
        if (f < fb) {
            fb = f;
            lcem_vec_copy(xb, x, n);
        }
        if ((status = bk_report(p, iter, nev, f, g, sqrt(step), x)) != 0) break;
        /* The start's stiffness can be far from the run's: at C = I the kinked
         * lambda_max of the unconstrained term puts 1/smoothing into the
         * Hessian, and dt_max fixed there stalls the run (scripts/hard/flat_start.lua). */
        if (o->refresh > 0 && iter % o->refresh == 0) {
            if ((status = bk_stiff_at(&st, x, g, err)) != 0) goto out;
            if ((status = bk_lambda_max(&st, &mass, o->estimate, o->lanczos_steps, w[W_EST], &lam, err)) != 0)
                goto out;
            dt0 = o->dt0_factor * 2.0 / sqrt(lam);
            dt_max = o->dt_max_factor * dt0;
            dt_min = 0.02 * dt0;
            dt = fmin(fmax(dt, dt_min), dt_max);
        }
    }

out:
    if (w[W_XB] && fb < INFINITY) {
        int converged = status == LCEM_CONVERGED_GRAD || status == LCEM_CONVERGED_ENERGY;
        /* converged: the point the host accepted; otherwise the lowest energy */
        if (converged || !(fb < f)) {
            lcem_vec_copy(z, w[W_XA], n);
        } else {
            lcem_vec_copy(z, w[W_XB], n);
            f = fb;
        }
    }
    res->status = status;
    res->iterations = iter;
    res->evaluations = nev;
    res->hessians = nh;
    res->f = f;
    if (status > 0)
        bk_message(res, "fire: %s after %ld steps (%ld trial points not taken), dt = %.3e",
                   lcem_solver_status_name(status), iter, nrej, dt);
    bk_finish_message(res, "fire", status, iter, err);
    bk_stiff_free(&st);
    bk_mass_free(&mass);
    for (int k = 0; k < W_COUNT; k++) free(w[k]);
    return status;
}

static const lcem_solver_ops fire_ops = {
    .abi_version = LCEM_SOLVER_ABI_VERSION,
    .struct_size = sizeof(lcem_solver_ops),
    .name = "fire",
    .summary = "FIRE (Bitzek et al. 2006, FIRE 2.0 integrator): mass-weighted inertial relaxation "
               "with adaptive step and velocity mixing",
    .params = fire_params,
    .n_params = P_COUNT,
    .requires = 0,
    .create = fire_create,
    .destroy = fire_destroy,
    .minimize = fire_minimize,
};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_SOLVER, LCEM_SOLVER_ABI_VERSION, &fire_ops)
