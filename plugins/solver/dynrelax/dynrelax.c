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
    [P_MASS] = {"mass", LCEM_PARAM_ENUM, "1", 0, 0, 0, "lumped|consistent", {0, 0}, 0,
                "mass matrix M of the pseudo-dynamics: row-sum lumped (diagonal) or consistent "
                "int B_i B_j dA (then M^-1 is applied by Jacobi-preconditioned CG)"},
    [P_SAFETY] = {"safety", LCEM_PARAM_REAL, "1", 0.9, 0.0, 1.0, NULL, {0, 0}, LCEM_PARAM_MIN_OPEN,
                  "time step as a fraction of the stability limit: dt = safety * 2 / "
                  "sqrt(lambda_max(M^-1 K))"},
    [P_ESTIMATE] = {"estimate", LCEM_PARAM_ENUM, "1", 0, 0, 0, "auto|gershgorin|lanczos", {0, 0}, 0,
                    "how lambda_max(M^-1 K) is estimated: Gershgorin bound on the Hessian "
                    "(rigorous but 3x high on the sheet; needs Hessians and the lumped mass), "
                    "Lanczos with the Zhou-Li upper estimate plus 5 % (Hessian products, or "
                    "gradient differences without Hessians), or auto (= lanczos)"},
    [P_LANCZOS_STEPS] = {"lanczos_steps", LCEM_PARAM_INT, "1", 30, 2, 1000, NULL, {0, 0}, 0,
                         "Lanczos steps per estimate (each costs a Hessian product, or a "
                         "gradient evaluation without Hessians)"},
    [P_REFRESH] = {"refresh", LCEM_PARAM_INT, "1", 200, 0, 1e9, NULL, {0, 0}, 0,
                   "accepted steps between re-estimates of lambda_max during the motion (0: "
                   "only after a rejected step)"},
    [P_DAMPING] = {"damping", LCEM_PARAM_ENUM, "1", 0, 0, 0, "critical|kinetic", {0, 0}, 0,
                   "critical: viscous c = eta M with eta = 2 omega_min adapted during the run "
                   "(omega_min^2 from the secant Rayleigh quotient of the last damping_every steps); "
                   "kinetic: no viscous damping, velocities reset at every kinetic-energy peak"},
    [P_DAMPING_FACTOR] = {"damping_factor", LCEM_PARAM_REAL, "1", 1.0, 0.0, 100.0, NULL, {0, 0}, 0,
                          "multiplier of the critical damping estimate: eta = factor * 2 * "
                          "omega_min (critical damping only)"},
    [P_DAMPING_EVERY] = {"damping_every", LCEM_PARAM_INT, "1", 20, 1, 1e9, NULL, {0, 0}, 0,
                         "accepted steps between updates of omega_min (critical damping only)"},
    [P_ENERGY_TOL] = {"energy_tol", LCEM_PARAM_REAL, "1", 1e-4, 0.0, 1.0, NULL, {0, 0}, 0,
                      "relative tolerance of the rejection tests: the energy may exceed its "
                      "reference by energy_tol * (|Pi at rest| + energy released so far)"},
    [P_CG_TOL] = {"cg_tol", LCEM_PARAM_REAL, "1", 1e-12, 0.0, 1e-3, NULL, {0, 0},
                  LCEM_PARAM_MIN_OPEN,
                  "relative residual of the CG solves with the consistent mass (mass = "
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

enum { W_X, W_G, W_A, W_V, W_VN, W_XT, W_GT, W_AT, W_XS, W_GS, W_XB, W_KV, W_POW, W_COUNT };

static int dr_minimize(void *state, const lcem_problem *p, double *z, lcem_solver_result *res,
                       lcem_error *err)
{
    const dr_opts *o = state;
    int64_t n = p->n;
    long nev = 0, nh = 0, iter = 0, nrej = 0, rej_since_refresh = 0;
    double *w[W_COUNT] = {0};
    bk_mass mass = {0};
    bk_stiff st = {0};
    int status = 0;
    double f = INFINITY, fb = INFINITY, lam = 0.0, dt = 0.0, eta = 0.0;

    bk_res_init(res);

    for (int k = 0; k < W_COUNT; k++)
        if (!(w[k] = bk_alloc(k == W_POW ? 4 * n : n))) {
            status = lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory (n = %lld)", (long long)n);
            goto out;
        }
    double *x = w[W_X], *g = w[W_G], *a = w[W_A], *v = w[W_V], *vn = w[W_VN], *xt = w[W_XT];
    double *gt = w[W_GT], *at = w[W_AT], *xs = w[W_XS], *gs = w[W_GS], *xb = w[W_XB];
    double *kv = w[W_KV];

    lcem_vec_copy(x, z, n);
    if ((status = bk_start(p, x, &f, g, &nev, err)) != 0) goto out;
    lcem_vec_copy(xb, x, n);
    fb = f;
    if ((status = bk_report(p, 0, nev, f, g, 0.0, x)) != 0 || n == 0) {
        if (!status) status = LCEM_CONVERGED_GRAD;
        goto out;
    }
    if ((status = bk_mass_init(&mass, p, o->consistent, o->cg_tol, err)) != 0) goto out;
    int have_h = p->hess_pattern && p->hessian;
    if ((status = bk_stiff_init(&st, p, o->estimate == BK_EST_GERSHGORIN ? 1 : have_h, &nev, &nh,
                                err)) != 0)
        goto out;

    /* stability limit and the first damping estimate, at the start */
    if ((status = bk_stiff_at(&st, x, g, err)) != 0) goto out;
    if ((status = bk_lambda_max(&st, &mass, o->estimate, o->lanczos_steps, w[W_POW], &lam, err)) != 0)
        goto out;
    double safety = o->safety;
    dt = safety * 2.0 / sqrt(lam);
    if (!o->kinetic) {
        /* omega^2 along the M-steepest-descent direction: an overestimate of
         * omega_min (the start is overdamped until the secant estimate of the
         * displacement takes over) */
        double rq;
        if ((status = bk_mass_solve(&mass, g, a, err)) != 0) goto out;
        if ((status = bk_rayleigh(&st, &mass, a, kv, &rq, err)) != 0) goto out;
        double om2 = rq > 0.0 ? fmin(rq, lam) : 1e-4 * lam;
        eta = o->damping_factor * 2.0 * sqrt(om2);
    }
    lcem_vec_copy(xs, x, n);
    lcem_vec_copy(gs, g, n);
    if ((status = bk_mass_solve(&mass, g, a, err)) != 0) goto out;
    for (int64_t k = 0; k < n; k++) v[k] = -0.5 * dt * a[k]; /* from rest: v_{1/2} */
    /* references of the rejection tests: the energy at the last state of
     * rest, and the running minimum of the leapfrog energy */
    const double f_start = f;
    double f_rest = f, Emin = f, KEprev = 0.5 * bk_mass_norm2(&mass, v);

    for (;;) {
        double ft, E = 0.0, KE = 0.0;
        const char *why = NULL;
        lcem_vec_waxpy(xt, x, dt, v, n);
        if ((status = bk_eval(p, xt, &ft, gt, &nev, err)) != 0) goto out;
        if (!(ft < INFINITY)) {
            why = "inadmissible (energy +inf)";
        } else {
            double A = 1.0 - 0.5 * eta * dt, B = 1.0 + 0.5 * eta * dt;
            lcem_vec_copy(at, a, n);
            if ((status = bk_mass_solve(&mass, gt, at, err)) != 0) goto out;
            for (int64_t k = 0; k < n; k++) vn[k] = (A * v[k] - dt * at[k]) / B;
            E = ft + 0.5 * bk_mass_dot(&mass, v, vn);
            KE = 0.5 * bk_mass_norm2(&mass, vn);
            double tol = o->energy_tol * (fabs(f_rest) + (f_start - fb)) +
                         32.0 * DBL_EPSILON * fabs(f_rest);
            if (!(ft <= f_rest + tol)) why = "energy above the energy at rest";
            else if (!(E <= Emin + tol)) why = "leapfrog energy increase";
        }
        if (why) {
            nrej++;
            rej_since_refresh++;
            safety *= 0.5;
            if (safety < 1e-8 * o->safety) {
                bk_message(res, "dynrelax: no admissible step after %ld rejections (dt = %g)", nrej, dt);
                status = lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
                goto out;
            }
            if ((status = bk_stiff_at(&st, x, g, err)) != 0) goto out;
            if ((status = bk_lambda_max(&st, &mass, o->estimate, o->lanczos_steps, w[W_POW], &lam,
                                        err)) != 0)
                goto out;
            dt = safety * 2.0 / sqrt(lam);
            for (int64_t k = 0; k < n; k++) v[k] = -0.5 * dt * a[k];
            f_rest = Emin = f;
            KEprev = 0.5 * bk_mass_norm2(&mass, v);
            char msg[160];
            snprintf(msg, sizeof msg, "dynrelax: step %ld rejected (%s); dt = %.3e (%.3g x stability)",
                     iter + 1, why, dt, safety);
            bk_log(p, 0, msg);
            continue;
        }

        /* accept */
        double step = dt * lcem_vec_norm(v, n);
        lcem_vec_copy(x, xt, n);
        lcem_vec_copy(g, gt, n);
        lcem_vec_copy(a, at, n);
        lcem_vec_copy(v, vn, n);
        f = ft;
        Emin = fmin(Emin, E);
        iter++;
        if (f < fb) {
            fb = f;
            lcem_vec_copy(xb, x, n);
        }
        if ((status = bk_report(p, iter, nev, f, g, step, x)) != 0) break;

        if (o->kinetic) {
            if (KE < KEprev) { /* past a kinetic-energy peak: restart from rest */
                for (int64_t k = 0; k < n; k++) v[k] = -0.5 * dt * a[k];
                f_rest = Emin = f;
                KE = 0.5 * bk_mass_norm2(&mass, v);
            }
            KEprev = KE;
        } else if (iter % o->damping_every == 0) {
            /* secant Rayleigh quotient of the displacement over the last
             * damping_every steps, u = x - x_window_start:
             * u.(g - g_window_start) / u.M u, exact for a quadratic energy.
             * Over a window, the high modes only oscillate while the slow
             * ones keep moving, so u is dominated by the slowest modes and
             * the quotient tends to omega_min^2 (the more so the more
             * overdamped the run is, which makes the estimate self-correcting).
             * From the start instead (Underwood), u is the whole, nonlinear
             * path: on the Down-Up sheet that gave 300 x omega_min^2 and a
             * 17 x overdamped run (30790 steps instead of 973 at 20 x 8). */
            for (int64_t k = 0; k < n; k++) {
                xt[k] = x[k] - xs[k];
                gt[k] = g[k] - gs[k];
            }
            double umu = bk_mass_norm2(&mass, xt), q = lcem_vec_dot(xt, gt, n);
            if (umu > 0.0 && q > 0.0) eta = o->damping_factor * 2.0 * sqrt(fmin(q / umu, lam));
            lcem_vec_copy(xs, x, n);
            lcem_vec_copy(gs, g, n);
        }
        if (o->refresh > 0 && iter % o->refresh == 0) {
            if ((status = bk_stiff_at(&st, x, g, err)) != 0) goto out;
            if ((status = bk_lambda_max(&st, &mass, o->estimate, o->lanczos_steps, w[W_POW], &lam,
                                        err)) != 0)
                goto out;
            if (rej_since_refresh == 0) safety = fmin(o->safety, 2.0 * safety);
            rej_since_refresh = 0;
            dt = safety * 2.0 / sqrt(lam);
            Emin = f + 0.5 * bk_mass_norm2(&mass, v); /* E depends on dt: restart its minimum */
        }
    }

out:
    if (status > 0 && status != LCEM_CONVERGED_GRAD && status != LCEM_CONVERGED_ENERGY && w[W_XB]) {
        lcem_vec_copy(z, w[W_XB], n); /* stopped early: hand back the lowest energy */
        f = fb;
    } else if (w[W_X] && f < INFINITY) {
        if (status < 0 && fb < f) {
            lcem_vec_copy(z, w[W_XB], n);
            f = fb;
        } else {
            lcem_vec_copy(z, w[W_X], n);
        }
    }
    res->status = status;
    res->iterations = iter;
    res->evaluations = nev;
    res->hessians = nh;
    res->f = f;
    if (status > 0 && !res->message[0])
        bk_message(res, "dynrelax: %s after %ld steps (%ld rejected), dt = %.3e, eta = %.3e",
                   lcem_solver_status_name(status), iter, nrej, dt, eta);
    bk_finish_message(res, "dynrelax", status, iter, err);
    bk_stiff_free(&st);
    bk_mass_free(&mass);
    for (int k = 0; k < W_COUNT; k++) free(w[k]);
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
