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
    [P_DT0_FACTOR] = {.key = "dt0_factor", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0.05,
                      .min = 0.0, .max = 1.0, .flags = LCEM_PARAM_MIN_OPEN,
                      .doc = "initial step as a fraction of the stability limit: dt0 = dt0_factor * 2 / "
                             "sqrt(lambda_max(M^-1 K)) (with dt_max_factor 10: dt_max = half the limit)"},
    [P_DT_MAX_FACTOR] = {.key = "dt_max_factor", .type = LCEM_PARAM_REAL, .unit = "1", .def = 10.0,
                         .min = 1.0, .max = 1000.0,
                         .doc = "largest step as a multiple of dt0 (Bitzek et al.: 10)"},
    [P_N_MIN] = {.key = "n_min", .type = LCEM_PARAM_INT, .unit = "1", .def = 5,
                 .min = 0, .max = 1e6,
                 .doc = "steps with P > 0 before dt may grow (N_min)"},
    [P_F_INC] = {.key = "f_inc", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1.1,
                 .min = 1.0, .max = 2.0,
                 .doc = "factor by which dt grows after n_min steps with P > 0"},
    [P_F_DEC] = {.key = "f_dec", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0.5,
                 .min = 0.0, .max = 1.0, .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                 .doc = "factor by which dt shrinks when P <= 0"},
    [P_ALPHA_START] = {.key = "alpha_start", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0.1,
                       .min = 0.0, .max = 1.0, .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                       .doc = "velocity mixing parameter after a restart"},
    [P_F_ALPHA] = {.key = "f_alpha", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0.99,
                   .min = 0.0, .max = 1.0, .flags = LCEM_PARAM_MIN_OPEN,
                   .doc = "factor by which alpha shrinks after n_min steps with P > 0"},
    [P_ESTIMATE] = {.key = "estimate", .type = LCEM_PARAM_ENUM, .unit = "1",
                    .choices = "auto|gershgorin|lanczos",
                    .doc = "how lambda_max(M^-1 K) for dt0 is estimated: Gershgorin bound on the Hessian, "
                           "Lanczos with the Zhou-Li upper estimate plus 5 % (Hessian products or "
                           "gradient differences), auto (= lanczos: Gershgorin is 3x high on the sheet)"},
    [P_LANCZOS_STEPS] = {.key = "lanczos_steps", .type = LCEM_PARAM_INT, .unit = "1", .def = 30,
                         .min = 2, .max = 1000,
                         .doc = "Lanczos steps of the estimate"},
    [P_ENERGY_TOL] = {.key = "energy_tol", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-4,
                      .min = 0.0, .max = 1.0,
                      .doc = "a trial point whose energy exceeds the last one by more than energy_tol * "
                             "(|Pi| + energy released so far) is not taken"},
    [P_N_NEG_MAX] = {.key = "n_neg_max", .type = LCEM_PARAM_INT, .unit = "1", .def = 2000,
                     .min = 1, .max = 1e9,
                     .doc = "consecutive steps with P <= 0 after which the run counts as stalled"},
    [P_REFRESH] = {.key = "refresh", .type = LCEM_PARAM_INT, .unit = "1", .def = 500,
                   .min = 0, .max = 1e9,
                   .doc = "accepted steps between re-estimates of lambda_max, which reset dt0, dt_max and "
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

enum { W_X, W_G, W_V, W_A, W_XA, W_XT, W_GT, W_XB, W_COUNT };

/* One minimize call: the problem, the work arrays, M and K, and the state
 * of the relaxation. */
typedef struct fire_run {
    const fire_opts *o;
    const lcem_problem *p;
    int64_t n;
    double *w[W_COUNT];
    double *est; /* 4 n: workspace of the lambda_max estimate */
    bk_mass mass;
    bk_stiff st;
    long nev, nh, iter, npos, nneg, nrej;
    double f, fb, fa, f_start; /* energies at x, at xb (lowest), at xa (last evaluated), at the start */
    double lam, dt, dt0, dt_max, dt_min, alpha;
    int fresh; /* v was zeroed on purpose: no power to judge yet */
} fire_run;

/* The step bounds from lambda_max(M^-1 K) at x: dt0 = dt0_factor * 2 /
 * sqrt(lambda_max), dt_max = dt_max_factor dt0, dt_min = 0.02 dt0. */
static int fire_bounds(fire_run *r, lcem_error *err)
{
    const fire_opts *o = r->o;
    int status = bk_stiff_at(&r->st, r->w[W_X], r->w[W_G], err);
    if (status == 0) status = bk_lambda_max(&r->st, &r->mass, o->estimate, o->lanczos_steps, r->est, &r->lam, err);
    if (status) return status;
    r->dt0 = o->dt0_factor * 2.0 / sqrt(r->lam);
    r->dt_max = o->dt_max_factor * r->dt0;
    r->dt_min = 0.02 * r->dt0;
    return 0;
}

/* Allocation, the start (iteration 0), M, K and the first step bounds.
 * Returns 0 to iterate, or the run's status. */
static int fire_setup(fire_run *r, const double *z, lcem_error *err)
{
    const lcem_problem *p = r->p;
    int64_t n = r->n;
    if (bk_alloc_all(r->w, W_COUNT, n) || !(r->est = bk_alloc(4 * n)))
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory (n = %lld)", (long long)n);
    double *x = r->w[W_X], *g = r->w[W_G];
    lcem_vec_copy(x, z, n);
    int status = bk_start(p, x, &r->f, g, &r->nev, err);
    if (status) return status;
    lcem_vec_copy(r->w[W_XA], x, n);
    lcem_vec_copy(r->w[W_XB], x, n);
    r->fb = r->f;
    if ((status = bk_report_start(p, r->nev, r->f, g, x)) != 0) return status;
    if ((status = bk_mass_init(&r->mass, p, 0, 0.0, err)) != 0) return status;
    int have_h = p->hess_pattern && p->hessian;
    if ((status = bk_stiff_init(&r->st, p, r->o->estimate == BK_EST_GERSHGORIN ? 1 : have_h, &r->nev, &r->nh,
                                err)) != 0)
        return status;
    if ((status = fire_bounds(r, err)) != 0) return status;
    r->f_start = r->fa = r->f;
    r->alpha = r->o->alpha_start;
    r->dt = r->dt0;
    lcem_vec_zero(r->w[W_V], n);
    r->fresh = 1;
    return 0;
}

/* FIRE's power rule: with P = -g.v > 0 for more than n_min steps dt grows
 * and alpha shrinks; P <= 0 shrinks dt (not below dt_min), resets alpha and
 * goes back half a step with v = 0 (FIRE 2.0).  Returns P (0 after a
 * deliberate v = 0), or LCEM_FAIL_STALLED in *status after n_neg_max
 * steps without descent. */
static double fire_power(fire_run *r, int *status, lcem_solver_result *res, lcem_error *err)
{
    const fire_opts *o = r->o;
    double *v = r->w[W_V];
    double P = -lcem_vec_dot(r->w[W_G], v, r->n);
    *status = 0;
    if (r->fresh) {
        r->fresh = 0;
        return 0.0;
    }
    if (P > 0.0) {
        r->npos++;
        r->nneg = 0;
        if (r->npos > o->n_min) {
            r->dt = fmin(r->dt * o->f_inc, r->dt_max);
            r->alpha *= o->f_alpha;
        }
        return P;
    }
    r->npos = 0;
    if (++r->nneg > o->n_neg_max) {
        bk_message(res, "fire: %ld consecutive steps without descent (P <= 0)", r->nneg - 1);
        *status = lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
        return P;
    }
    if (r->dt * o->f_dec >= r->dt_min) r->dt *= o->f_dec;
    r->alpha = o->alpha_start;
    lcem_vec_axpy(r->w[W_X], -0.5 * r->dt, v, r->n); /* FIRE 2.0: back half a step */
    lcem_vec_zero(v, r->n);
    return P;
}

/* A trial point that is inadmissible or uphill is not taken: back to the
 * last evaluated point with v = 0 and dt *= f_dec (no dt_min floor, so the
 * step always shrinks below the barrier). */
static int fire_reject(fire_run *r, lcem_solver_result *res, lcem_error *err)
{
    r->nrej++;
    lcem_vec_copy(r->w[W_X], r->w[W_XA], r->n);
    lcem_vec_zero(r->w[W_V], r->n);
    r->dt *= r->o->f_dec;
    r->alpha = r->o->alpha_start;
    r->npos = 0;
    r->fresh = 1;
    if (r->dt < 1e-12 * r->dt0) {
        bk_message(res, "fire: no admissible step down to dt = %g (dt0 = %g)", r->dt, r->dt0);
        return lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
    }
    return 0;
}

/* One step: power rule, semi-implicit Euler with mixing in the mass
 * metric, reject or accept, report, refresh of the step bounds.  Returns 0
 * to go on, or the run's status. */
static int fire_iterate(fire_run *r, lcem_solver_result *res, lcem_error *err)
{
    const fire_opts *o = r->o;
    int64_t n = r->n;
    double *x = r->w[W_X], *g = r->w[W_G], *v = r->w[W_V], *a = r->w[W_A], *xa = r->w[W_XA];
    double *xt = r->w[W_XT], *gt = r->w[W_GT];
    int status;
    double P = fire_power(r, &status, res, err);
    if (status) return status;
    (void)bk_mass_solve(&r->mass, g, a, err); /* lumped: a division, cannot fail */
    lcem_vec_axpy(v, -r->dt, a, n);
    if (P > 0.0) {
        double vn = sqrt(bk_mass_norm2(&r->mass, v)), gn = sqrt(lcem_vec_dot(g, a, n));
        double c = gn > 0.0 ? r->alpha * vn / gn : 0.0;
        for (int64_t k = 0; k < n; k++) v[k] = (1.0 - r->alpha) * v[k] - c * a[k];
    }
    lcem_vec_waxpy(xt, x, r->dt, v, n);
    double ft;
    if ((status = bk_eval(r->p, xt, &ft, gt, &r->nev, err)) != 0) return status;
    double tol = o->energy_tol * (fabs(r->fa) + (r->f_start - r->fb)) + 32.0 * DBL_EPSILON * fabs(r->fa);
    if (!(ft < INFINITY) || !(ft <= r->fa + tol)) return fire_reject(r, res, err);
    double step = 0.0;
    for (int64_t k = 0; k < n; k++) step += (xt[k] - xa[k]) * (xt[k] - xa[k]);
    lcem_vec_copy(x, xt, n);
    lcem_vec_copy(xa, xt, n);
    lcem_vec_copy(g, gt, n);
    r->f = r->fa = ft;
    r->iter++;
    if (r->f < r->fb) {
        r->fb = r->f;
        lcem_vec_copy(r->w[W_XB], x, n);
    }
    if ((status = bk_report(r->p, r->iter, r->nev, r->f, g, sqrt(step), x)) != 0) return status;
    /* The start's stiffness can be far from the run's: at C = I the kinked
     * lambda_max of the unconstrained term puts 1/smoothing into the
     * Hessian, and dt_max fixed there stalls the run (scripts/hard/flat_start.lua). */
    if (o->refresh > 0 && r->iter % o->refresh == 0) {
        if ((status = fire_bounds(r, err)) != 0) return status;
        r->dt = fmin(fmax(r->dt, r->dt_min), r->dt_max);
    }
    return 0;
}

static int fire_minimize(void *state, const lcem_problem *p, double *z, lcem_solver_result *res,
                         lcem_error *err)
{
    int status = bk_begin(p, res, "fire", err);
    if (status) return status;
    fire_run r = {.o = state, .p = p, .n = p->n, .f = INFINITY, .fb = INFINITY};
    status = fire_setup(&r, z, err);
    while (status == 0) status = fire_iterate(&r, res, err);

    double f = r.f;
    if (r.w[W_XB] && r.fb < INFINITY) {
        int converged = status == LCEM_CONVERGED_GRAD || status == LCEM_CONVERGED_ENERGY;
        /* converged: the point the host accepted; otherwise the lowest energy */
        if (converged || !(r.fb < f)) {
            lcem_vec_copy(z, r.w[W_XA], r.n);
        } else {
            lcem_vec_copy(z, r.w[W_XB], r.n);
            f = r.fb;
        }
    }
    bk_result_set(res, status, r.iter, r.nev, r.nh, f);
    if (status > 0)
        bk_message(res, "fire: %s after %ld steps (%ld trial points not taken), dt = %.3e",
                   lcem_solver_status_name(status), r.iter, r.nrej, r.dt);
    bk_finish_message(res, "fire", status, r.iter, err);
    bk_stiff_free(&r.st);
    bk_mass_free(&r.mass);
    free(r.est);
    bk_free_all(r.w, W_COUNT);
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
