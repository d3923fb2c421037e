/*
 * plugins/solver/dynrelax/dynrelax.c - dynamic relaxation, the paper's
 * method (30)-(32): integrate the damped pseudo-dynamics
 *
 *     m x'' + c x' + grad Pi(x) = 0,   m = rho M,  c = eta M,  rho = 1,
 *
 * with the explicit central-difference scheme (Newmark beta = 0,
 * gamma = 1/2) until the host's stopping rule holds.  M is the lumped mass
 * (default) or the consistent mass int B_i B_j dA (M^-1 by PCG).
 *
 * No hand-tuned step: dt = safety * 2 / sqrt(lambda_max(M^-1 K)) with
 * lambda_max from Lanczos (Hessian products, or gradient differences) or,
 * on request, Gershgorin on the Hessian; eta is critical damping of the
 * lowest mode, 2 omega_min, with omega_min^2 the secant Rayleigh quotient of
 * the displacement over the last damping_every steps (a windowed variant of
 * Underwood's adaptive DR), refreshed every damping_every steps.  Kinetic damping
 * (velocity reset at every kinetic-energy peak) is the alternative.
 *
 * Safety net (the step is stable by construction on the quadratic model;
 * nonlinear stiffening can still break it): a step is rejected if it is
 * inadmissible (+inf), if the energy rises above the energy of the last
 * state of rest (motion started from rest never gets there: exact in
 * continuous time, and mode by mode for the leapfrog on a quadratic), or if
 * the leapfrog energy E = Pi(x_n) + 1/2 v_{n-1/2} . M v_{n+1/2} (conserved
 * by the undamped scheme on a quadratic, decreasing with damping) rises
 * above its running minimum, each by more than energy_tol.  A rejection
 * zeroes the velocities, halves the step's safety factor and re-estimates
 * lambda_max at the last accepted point.  docs/backends.md has the details.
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
    P_MASS,
    P_SAFETY,
    P_ESTIMATE,
    P_LANCZOS_STEPS,
    P_REFRESH,
    P_DAMPING,
    P_DAMPING_FACTOR,
    P_DAMPING_EVERY,
    P_ENERGY_TOL,
    P_CG_TOL,
    P_COUNT
};

static const lcem_param_spec dr_params[P_COUNT] = {
    [P_MASS] = {.key = "mass", .type = LCEM_PARAM_ENUM, .unit = "1", .choices = "lumped|consistent",
                .doc = "mass matrix M of the pseudo-dynamics: row-sum lumped (diagonal) or consistent "
                       "int B_i B_j dA (then M^-1 is applied by Jacobi-preconditioned CG)"},
    [P_SAFETY] = {.key = "safety", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0.9,
                  .min = 0.0, .max = 1.0, .flags = LCEM_PARAM_MIN_OPEN,
                  .doc = "time step as a fraction of the stability limit: dt = safety * 2 / "
                         "sqrt(lambda_max(M^-1 K))"},
    [P_ESTIMATE] = {.key = "estimate", .type = LCEM_PARAM_ENUM, .unit = "1",
                    .choices = "auto|gershgorin|lanczos",
                    .doc = "how lambda_max(M^-1 K) is estimated: Gershgorin bound on the Hessian "
                           "(rigorous but 3x high on the sheet; needs Hessians and the lumped mass), "
                           "Lanczos with the Zhou-Li upper estimate plus 5 % (Hessian products, or "
                           "gradient differences without Hessians), or auto (= lanczos)"},
    [P_LANCZOS_STEPS] = {.key = "lanczos_steps", .type = LCEM_PARAM_INT, .unit = "1", .def = 30,
                         .min = 2, .max = 1000,
                         .doc = "Lanczos steps per estimate (each costs a Hessian product, or a "
                                "gradient evaluation without Hessians)"},
    [P_REFRESH] = {.key = "refresh", .type = LCEM_PARAM_INT, .unit = "1", .def = 200,
                   .min = 0, .max = 1e9,
                   .doc = "accepted steps between re-estimates of lambda_max during the motion (0: "
                          "only after a rejected step)"},
    [P_DAMPING] = {.key = "damping", .type = LCEM_PARAM_ENUM, .unit = "1",
                   .choices = "critical|kinetic",
                   .doc = "critical: viscous c = eta M with eta = 2 omega_min adapted during the run "
                          "(omega_min^2 from the secant Rayleigh quotient of the last damping_every steps); "
                          "kinetic: no viscous damping, velocities reset at every kinetic-energy peak"},
    [P_DAMPING_FACTOR] = {.key = "damping_factor", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1.0,
                          .min = 0.0, .max = 100.0,
                          .doc = "multiplier of the critical damping estimate: eta = factor * 2 * "
                                 "omega_min (critical damping only)"},
    [P_DAMPING_EVERY] = {.key = "damping_every", .type = LCEM_PARAM_INT, .unit = "1", .def = 20,
                         .min = 1, .max = 1e9,
                         .doc = "accepted steps between updates of omega_min (critical damping only)"},
    [P_ENERGY_TOL] = {.key = "energy_tol", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-4,
                      .min = 0.0, .max = 1.0,
                      .doc = "relative tolerance of the rejection tests: the energy may exceed its "
                             "reference by energy_tol * (|Pi at rest| + energy released so far)"},
    [P_CG_TOL] = {.key = "cg_tol", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-12,
                  .min = 0.0, .max = 1e-3, .flags = LCEM_PARAM_MIN_OPEN,
                  .doc = "relative residual of the CG solves with the consistent mass (mass = "
                         "consistent only)"},
};

typedef struct dr_opts {
    int consistent, estimate, lanczos_steps, kinetic;
    double safety, damping_factor, energy_tol, cg_tol;
    long refresh, damping_every;
} dr_opts;

static int dr_create(void **state, const lcem_param_value *v, lcem_error *err)
{
    dr_opts *o = calloc(1, sizeof *o);
    if (!o) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for dynrelax options");
    o->consistent = (int)v[P_MASS].i == 1;
    o->safety = v[P_SAFETY].r;
    o->estimate = (int)v[P_ESTIMATE].i;
    o->lanczos_steps = (int)v[P_LANCZOS_STEPS].i;
    o->refresh = (long)v[P_REFRESH].i;
    o->kinetic = (int)v[P_DAMPING].i == 1;
    o->damping_factor = v[P_DAMPING_FACTOR].r;
    o->damping_every = (long)v[P_DAMPING_EVERY].i;
    o->energy_tol = v[P_ENERGY_TOL].r;
    o->cg_tol = v[P_CG_TOL].r;
    if (o->consistent && o->estimate == BK_EST_GERSHGORIN) {
        free(o);
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "estimate = 'gershgorin' bounds M^-1 K only for the lumped mass; "
                              "use estimate = 'lanczos' or 'auto' with mass = 'consistent'");
    }
    *state = o;
    return 0;
}

static void dr_destroy(void *state) { free(state); }

enum { W_X, W_G, W_A, W_V, W_VN, W_XT, W_GT, W_AT, W_XS, W_GS, W_XB, W_KV, W_COUNT };

/* One minimize call: the problem, the work arrays, M and K, and the state
 * of the pseudo-dynamics. */
typedef struct dr_run {
    const lcem_problem *p;
    const dr_opts *o;
    int64_t n;
    double *w[W_COUNT];
    double *est; /* 4 n: workspace of the lambda_max estimate */
    bk_mass mass;
    bk_stiff st;
    long nev, nh, iter, nrej, rej_since_refresh;
    double f, fb;              /* energy at x, lowest energy so far (at xb) */
    double lam, dt, eta, safety;
    /* references of the rejection tests: the energy at the start and at the
     * last state of rest, the running minimum of the leapfrog energy, and
     * the last kinetic energy (kinetic damping) */
    double f_start, f_rest, Emin, KEprev;
} dr_run;

/* lambda_max(M^-1 K) at x (the stability limit of the explicit step). */
static int dr_estimate(dr_run *r, lcem_error *err)
{
    int status = bk_stiff_at(&r->st, r->w[W_X], r->w[W_G], err);
    if (status) return status;
    return bk_lambda_max(&r->st, &r->mass, r->o->estimate, r->o->lanczos_steps, r->est, &r->lam, err);
}

/* Velocities of a start from rest, v_{1/2} = -dt/2 M^-1 g (a = M^-1 g). */
static void dr_rest(dr_run *r)
{
    const double *a = r->w[W_A];
    double *v = r->w[W_V];
    for (int64_t k = 0; k < r->n; k++) v[k] = -0.5 * r->dt * a[k];
}

/* Allocation, the start (iteration 0), M, K, the first step and damping
 * estimates and the motion from rest.  Returns 0 to iterate, or the run's
 * status. */
static int dr_setup(dr_run *r, const double *z, lcem_error *err)
{
    const lcem_problem *p = r->p;
    const dr_opts *o = r->o;
    int64_t n = r->n;
    if (bk_alloc_all(r->w, W_COUNT, n) || !(r->est = bk_alloc(4 * n)))
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory (n = %lld)", (long long)n);
    double *x = r->w[W_X], *g = r->w[W_G], *a = r->w[W_A];
    lcem_vec_copy(x, z, n);
    int status = bk_start(p, x, &r->f, g, &r->nev, err);
    if (status) return status;
    lcem_vec_copy(r->w[W_XB], x, n);
    r->fb = r->f;
    if ((status = bk_report_start(p, r->nev, r->f, g, x)) != 0) return status;
    if ((status = bk_mass_init(&r->mass, p, o->consistent, o->cg_tol, err)) != 0) return status;
    int have_h = p->hess_pattern && p->hessian;
    if ((status = bk_stiff_init(&r->st, p, o->estimate == BK_EST_GERSHGORIN ? 1 : have_h, &r->nev, &r->nh,
                                err)) != 0)
        return status;

    /* stability limit and the first damping estimate, at the start */
    if ((status = dr_estimate(r, err)) != 0) return status;
    r->safety = o->safety;
    r->dt = r->safety * 2.0 / sqrt(r->lam);
    if (!o->kinetic) {
        /* omega^2 along the M-steepest-descent direction: an overestimate of
         * omega_min (the start is overdamped until the secant estimate of the
         * displacement takes over) */
        double rq;
        if ((status = bk_mass_solve(&r->mass, g, a, err)) != 0) return status;
        if ((status = bk_rayleigh(&r->st, &r->mass, a, r->w[W_KV], &rq, err)) != 0) return status;
        double om2 = rq > 0.0 ? fmin(rq, r->lam) : 1e-4 * r->lam;
        r->eta = o->damping_factor * 2.0 * sqrt(om2);
    }
    lcem_vec_copy(r->w[W_XS], x, n);
    lcem_vec_copy(r->w[W_GS], g, n);
    if ((status = bk_mass_solve(&r->mass, g, a, err)) != 0) return status;
    dr_rest(r);
    r->f_start = r->f_rest = r->Emin = r->f;
    r->KEprev = 0.5 * bk_mass_norm2(&r->mass, r->w[W_V]);
    return 0;
}

/* The trial step x + dt v of central differences with viscous damping eta
 * (paper (30)-(32)) into xt, gt, at, vn, and the rejection tests.  *why is
 * NULL if the step may be taken, else the reason it may not. */
static int dr_trial(dr_run *r, double *ft, double *E, double *KE, const char **why, lcem_error *err)
{
    int64_t n = r->n;
    double *v = r->w[W_V], *vn = r->w[W_VN], *at = r->w[W_AT], *gt = r->w[W_GT];
    lcem_vec_waxpy(r->w[W_XT], r->w[W_X], r->dt, v, n);
    int status = bk_eval(r->p, r->w[W_XT], ft, gt, &r->nev, err);
    if (status) return status;
    *why = NULL;
    if (!(*ft < INFINITY)) {
        *why = "inadmissible (energy +inf)";
        return 0;
    }
    double A = 1.0 - 0.5 * r->eta * r->dt, B = 1.0 + 0.5 * r->eta * r->dt;
    lcem_vec_copy(at, r->w[W_A], n);
    if ((status = bk_mass_solve(&r->mass, gt, at, err)) != 0) return status;
    for (int64_t k = 0; k < n; k++) vn[k] = (A * v[k] - r->dt * at[k]) / B;
    *E = *ft + 0.5 * bk_mass_dot(&r->mass, v, vn);
    *KE = 0.5 * bk_mass_norm2(&r->mass, vn);
    double tol = r->o->energy_tol * (fabs(r->f_rest) + (r->f_start - r->fb)) + 32.0 * DBL_EPSILON * fabs(r->f_rest);
    if (!(*ft <= r->f_rest + tol)) *why = "energy above the energy at rest";
    else if (!(*E <= r->Emin + tol)) *why = "leapfrog energy increase";
    return 0;
}

/* A rejected step: zero velocities, half the safety factor, lambda_max
 * again at the last accepted point. */
static int dr_reject(dr_run *r, const char *why, lcem_solver_result *res, lcem_error *err)
{
    r->nrej++;
    r->rej_since_refresh++;
    r->safety *= 0.5;
    if (r->safety < 1e-8 * r->o->safety) {
        bk_message(res, "dynrelax: no admissible step after %ld rejections (dt = %g)", r->nrej, r->dt);
        return lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
    }
    int status = dr_estimate(r, err);
    if (status) return status;
    r->dt = r->safety * 2.0 / sqrt(r->lam);
    dr_rest(r);
    r->f_rest = r->Emin = r->f;
    r->KEprev = 0.5 * bk_mass_norm2(&r->mass, r->w[W_V]);
    char msg[160];
    snprintf(msg, sizeof msg, "dynrelax: step %ld rejected (%s); dt = %.3e (%.3g x stability)", r->iter + 1,
             why, r->dt, r->safety);
    bk_log(r->p, 0, msg);
    return 0;
}

/* The damping after an accepted step: kinetic (restart from rest past a
 * kinetic-energy peak) or critical, eta = 2 omega_min with omega_min^2 the
 * secant Rayleigh quotient of the displacement over the last damping_every
 * steps, u = x - x_window_start: u.(g - g_window_start) / u.M u, exact for
 * a quadratic energy.  Over a window, the high modes only oscillate while
 * the slow ones keep moving, so u is dominated by the slowest modes and the
 * quotient tends to omega_min^2 (the more so the more overdamped the run
 * is, which makes the estimate self-correcting).  From the start instead
 * (Underwood), u is the whole, nonlinear path: on the Down-Up sheet that
 * gave 300 x omega_min^2 and a 17 x overdamped run (30790 steps instead of
 * 973 at 20 x 8). */
static void dr_damping(dr_run *r, double KE)
{
    const dr_opts *o = r->o;
    int64_t n = r->n;
    double *x = r->w[W_X], *g = r->w[W_G], *xs = r->w[W_XS], *gs = r->w[W_GS];
    if (o->kinetic) {
        if (KE < r->KEprev) { /* past a kinetic-energy peak: restart from rest */
            dr_rest(r);
            r->f_rest = r->Emin = r->f;
            KE = 0.5 * bk_mass_norm2(&r->mass, r->w[W_V]);
        }
        r->KEprev = KE;
        return;
    }
    if (r->iter % o->damping_every != 0) return;
    double *u = r->w[W_XT], *dg = r->w[W_GT]; /* free after the accepted step */
    for (int64_t k = 0; k < n; k++) {
        u[k] = x[k] - xs[k];
        dg[k] = g[k] - gs[k];
    }
    double umu = bk_mass_norm2(&r->mass, u), q = lcem_vec_dot(u, dg, n);
    if (umu > 0.0 && q > 0.0) r->eta = o->damping_factor * 2.0 * sqrt(fmin(q / umu, r->lam));
    lcem_vec_copy(xs, x, n);
    lcem_vec_copy(gs, g, n);
}

/* One step: trial, reject or accept, report, damping, refresh of the
 * stability estimate.  Returns 0 to go on, or the run's status. */
static int dr_iterate(dr_run *r, lcem_solver_result *res, lcem_error *err)
{
    const dr_opts *o = r->o;
    int64_t n = r->n;
    double ft, E = 0.0, KE = 0.0;
    const char *why;
    int status = dr_trial(r, &ft, &E, &KE, &why, err);
    if (status) return status;
    if (why) return dr_reject(r, why, res, err);

    double step = r->dt * lcem_vec_norm(r->w[W_V], n);
    lcem_vec_copy(r->w[W_X], r->w[W_XT], n);
    lcem_vec_copy(r->w[W_G], r->w[W_GT], n);
    lcem_vec_copy(r->w[W_A], r->w[W_AT], n);
    lcem_vec_copy(r->w[W_V], r->w[W_VN], n);
    r->f = ft;
    r->Emin = fmin(r->Emin, E);
    r->iter++;
    if (r->f < r->fb) {
        r->fb = r->f;
        lcem_vec_copy(r->w[W_XB], r->w[W_X], n);
    }
    if ((status = bk_report(r->p, r->iter, r->nev, r->f, r->w[W_G], step, r->w[W_X])) != 0) return status;
    dr_damping(r, KE);
    if (o->refresh > 0 && r->iter % o->refresh == 0) {
        if ((status = dr_estimate(r, err)) != 0) return status;
        if (r->rej_since_refresh == 0) r->safety = fmin(o->safety, 2.0 * r->safety);
        r->rej_since_refresh = 0;
        r->dt = r->safety * 2.0 / sqrt(r->lam);
        r->Emin = r->f + 0.5 * bk_mass_norm2(&r->mass, r->w[W_V]); /* E depends on dt: restart its minimum */
    }
    return 0;
}

static int dr_minimize(void *state, const lcem_problem *p, double *z, lcem_solver_result *res,
                       lcem_error *err)
{
    int status = bk_begin(p, res, "dynrelax", err);
    if (status) return status;
    dr_run r = {.p = p, .o = state, .n = p->n, .f = INFINITY, .fb = INFINITY};
    status = dr_setup(&r, z, err);
    while (status == 0) status = dr_iterate(&r, res, err);

    int64_t n = r.n;
    double f = r.f;
    if (status > 0 && status != LCEM_CONVERGED_GRAD && status != LCEM_CONVERGED_ENERGY && r.w[W_XB]) {
        lcem_vec_copy(z, r.w[W_XB], n); /* stopped early: hand back the lowest energy */
        f = r.fb;
    } else if (r.w[W_X] && f < INFINITY) {
        if (status < 0 && r.fb < f) {
            lcem_vec_copy(z, r.w[W_XB], n);
            f = r.fb;
        } else {
            lcem_vec_copy(z, r.w[W_X], n);
        }
    }
    bk_result_set(res, status, r.iter, r.nev, r.nh, f);
    if (status > 0 && !res->message[0])
        bk_message(res, "dynrelax: %s after %ld steps (%ld rejected), dt = %.3e, eta = %.3e",
                   lcem_solver_status_name(status), r.iter, r.nrej, r.dt, r.eta);
    bk_finish_message(res, "dynrelax", status, r.iter, err);
    bk_stiff_free(&r.st);
    bk_mass_free(&r.mass);
    free(r.est);
    bk_free_all(r.w, W_COUNT);
    return status;
}

static const lcem_solver_ops dr_ops = {
    .abi_version = LCEM_SOLVER_ABI_VERSION,
    .struct_size = sizeof(lcem_solver_ops),
    .name = "dynrelax",
    .summary = "dynamic relaxation (paper (30)-(32)): explicit central differences in "
               "pseudo-time, stability-limited step, adaptive critical or kinetic damping",
    .params = dr_params,
    .n_params = P_COUNT,
    .requires = LCEM_SOLVER_USES_MASS, /* mass = consistent needs mass_pattern/mass_val */
    .create = dr_create,
    .destroy = dr_destroy,
    .minimize = dr_minimize,
};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_SOLVER, LCEM_SOLVER_ABI_VERSION, &dr_ops)
