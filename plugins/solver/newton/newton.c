/*
 * plugins/solver/newton/newton.c - line-search Newton on the reduced
 * problem with sparse Cholesky factorisations from CHOLMOD.
 *
 * The reduced Hessian (prob->hess_pattern, upper CSC) is handed to CHOLMOD
 * as a symmetric matrix (stype = 1).  The pattern is fixed, so
 * cholmod_analyze (fill-reducing ordering, supernodal symbolic factor) runs
 * once per minimize and cholmod_factorize_p once or twice per iteration.
 *
 * Ordering: auto (CHOLMOD's default, AMD and then METIS when AMD's fill is
 * poor, keeping the better) picks the better of the two on the sheet at
 * every size we measured (Down-Up, nnz(L) / flops per factorisation):
 *   40 x 16    AMD 0.34 M / 59 Mflop      METIS 0.42 M / 97 Mflop
 *   100 x 40   AMD 4.66 M / 2.28 Gflop    METIS 4.56 M / 2.22 Gflop
 *   200 x 80   AMD 28.5 M / 24.8 Gflop    METIS 24.8 M / 19.5 Gflop
 *   400 x 160  AMD 166 M / 261 Gflop      METIS 132 M / 173 Gflop
 * so it stays the default.
 *
 * Definiteness (hessian = auto, the default): the exact Hessian is factored
 * first; where CHOLMOD finds it positive definite the step is the exact
 * Newton step (quadratic convergence also where the point kernels are not
 * convex at the minimiser, as in the unconstrained model (25)).  Where it is
 * not (the flat start of Down-Up, non-convex stretches), the Hessian is
 * reassembled with LCEM_HESS_PSD (every point kernel projected onto its
 * positive semidefinite part) and the exact one is tried again after 1, 2,
 * 4, 8 iterations.  hessian = psd / exact use only that model.  If CHOLMOD
 * still reports the matrix not positive definite (a singular PSD matrix, or
 * hessian = exact on a nonconvex energy) it is shifted, H + tau d I with d
 * the mean |H_kk|, tau = shift_min, x10 until it factors; the next
 * iteration starts from tau / 10, so the shift fades as the iterates reach a
 * convex region.  On the unconstrained Down-Up sheet with the isotropic
 * reference (40 x 16) psd needs 111 iterations (linear convergence, rate
 * 0.8), exact + shift 84, auto 33.
 *
 * Globalisation: the +inf-aware backtracking Armijo search of the common
 * header (an inadmissible trial halves the step), which also accepts a step
 * below the energy's rounding noise (measured once by bk_fnoise) if the
 * gradient norm drops.  When it finds no step: an exact-Hessian direction
 * falls back to the PSD model; then the shift is raised (x100, at least
 * 1e-2) up to three times, leaning towards a scaled gradient step; then a
 * steepest-descent step in the mass metric from the model's minimiser along
 * -M^-1 g.  Only then is the run "stalled".
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <suitesparse/cholmod.h>

#include "lcem/plugin.h"
#include "lcem/solver.h"
#include "lcem_csc.h"
#include "lcem_status.h"
#include "lcem_vec.h"
#include "bk_armijo.h"
#include "bk_cholmod.h"
#include "bk_noise.h"
#include "bk_problem.h"
#include "bk_result.h"

enum { P_HESSIAN, P_ORDERING, P_SUPERNODAL, P_SHIFT_MIN, P_ARMIJO, P_COUNT };

static const lcem_param_spec nt_params[P_COUNT] = {
    [P_HESSIAN] = {"hessian", LCEM_PARAM_ENUM, "1", 2, 0, 0, "psd|exact|auto", {0, 0}, 0,
                   "Hessian model: psd (each point kernel projected onto its positive "
                   "semidefinite part, LCEM_HESS_PSD), exact (indefinite where the energy is "
                   "nonconvex; then the diagonal shift makes it definite), or auto (the exact "
                   "Hessian where it is positive definite, else the PSD-projected one)"},
    [P_ORDERING] = {"ordering", LCEM_PARAM_ENUM, "1", 2, 0, 0, "amd|metis|auto", {0, 0}, 0,
                    "fill-reducing ordering of the Cholesky factor: AMD, METIS nested "
                    "dissection, or auto (CHOLMOD's default: AMD, and METIS too when AMD's fill "
                    "is poor, keeping the better)"},
    [P_SUPERNODAL] = {"supernodal", LCEM_PARAM_BOOL, "1", 1, 0, 1, NULL, {0, 0}, 0,
                      "supernodal factorisation (dense BLAS blocks); false: simplicial"},
    [P_SHIFT_MIN] = {"shift_min", LCEM_PARAM_REAL, "1", 1e-8, 0.0, 1.0, NULL, {0, 0},
                     LCEM_PARAM_MIN_OPEN,
                     "first diagonal shift tried when the Hessian is not positive definite, "
                     "relative to the mean |H_kk| (then x10 until CHOLMOD factors it)"},
    [P_ARMIJO] = {"armijo", LCEM_PARAM_REAL, "1", 1e-4, 0.0, 0.5, NULL, {0, 0},
                  LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                  "sufficient-decrease constant c1 of the backtracking line search"},
};

enum { HM_PSD = 0, HM_EXACT = 1, HM_AUTO = 2 };

typedef struct nt_opts {
    int hmode, ordering, supernodal;
    double shift_min, armijo;
} nt_opts;


static int nt_create(void **state, const lcem_param_value *v, lcem_error *err)
{
    nt_opts *o = calloc(1, sizeof *o);
    if (!o) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for newton options");
    o->hmode = (int)v[P_HESSIAN].i;
    o->ordering = (int)v[P_ORDERING].i;
    o->supernodal = (int)v[P_SUPERNODAL].i != 0;
    o->shift_min = v[P_SHIFT_MIN].r;
    o->armijo = v[P_ARMIJO].r;
    *state = o;
    return 0;
}

static void nt_destroy(void *state) { free(state); }

/* The reduced Hessian at x (flags: LCEM_HESS_PSD or 0), counted in *nh. */
static int nt_assemble(const lcem_problem *p, const double *x, double *hval, int nnz, unsigned flags, long *nh,
                       lcem_error *err)
{
    int rc = p->hessian(p->ctx, x, hval, flags, err);
    (*nh)++;
    if (rc < 0) return rc;
    if (!lcem_vec_finite(hval, nnz))
        return lcem_error_set(err, LCEM_FAIL_NONFINITE, "newton: the Hessian has non-finite entries");
    return 0;
}

/* Scale of the diagonal shift: the mean |H_kk| (or max |H_ij| if the diagonal
 * is zero). */
static double nt_dscale(const double *hval, const int *colptr, const int *rowind, int n)
{
    double dscale = 0.0, amax = 0.0;
    for (int j = 0; j < n; j++)
        for (int q = colptr[j]; q < colptr[j + 1]; q++) {
            amax = fmax(amax, fabs(hval[q]));
            if (rowind[q] == j) dscale += fabs(hval[q]) / (double)n;
        }
    if (!(dscale > 0.0)) dscale = amax > 0.0 ? amax : 1.0;
    return dscale;
}

/* Factorise A + shift I and solve for d = -(A + shift I)^-1 g.  *ok = 1 if
 * the factor is positive definite and d is a finite descent direction. */
static int nt_direction(cholmod_sparse *A, cholmod_factor *L, cholmod_common *c, const double *g, double *rhs,
                        double *d, cholmod_dense *B, cholmod_dense **X, cholmod_dense **Y, cholmod_dense **E,
                        double shift, int64_t n, int *ok, lcem_error *err)
{
    double beta[2] = {shift, 0.0};
    *ok = 0;
    if (!cholmod_factorize_p(A, beta, NULL, 0, L, c) || c->status < 0)
        return lcem_error_set(err, LCEM_FAIL_LINALG, "newton: cholmod_factorize failed: %s",
                              lcem_cholmod_status_name(c->status));
    if (!lcem_cholmod_posdef(L, c)) return 0;
    for (int64_t k = 0; k < n; k++) rhs[k] = -g[k];
    if (!cholmod_solve2(CHOLMOD_A, L, B, NULL, X, NULL, Y, E, c))
        return lcem_error_set(err, LCEM_FAIL_LINALG, "newton: cholmod_solve failed: %s",
                              lcem_cholmod_status_name(c->status));
    lcem_vec_copy(d, (*X)->x, n);
    *ok = lcem_vec_finite(d, n) && lcem_vec_dot(g, d, n) < 0.0;
    return 0;
}

enum { W_X, W_G, W_D, W_XT, W_GT, W_RHS, W_COUNT };

static int nt_minimize(void *state, const lcem_problem *p, double *z, lcem_solver_result *res,
                       lcem_error *err)
{
    const nt_opts *o = state;
    int64_t n = p->n;
    double *w[W_COUNT] = {0}, *hval = NULL;
    int *colptr = NULL, *rowind = NULL;
    cholmod_common c;
    cholmod_factor *L = NULL;
    cholmod_dense *X = NULL, *Y = NULL, *E = NULL;
    int started = 0, status = 0;
    long nev = 0, nh = 0, iter = 0, shifted = 0, nexact = 0, nexact_fail = 0, nsteep = 0;
    double f = INFINITY, tau = 0.0;

    bk_res_init(res);
    if (!p->hess_pattern || !p->hessian) {
        status = lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                "the 'newton' backend needs Hessians; some energy term of this "
                                "scene provides none");
        goto out;
    }
    const lcem_csc *H = p->hess_pattern;
    if (H->ncol != n || H->nrow != n || !H->upper || n > 0x7fffffff) {
        status = lcem_error_set(err, LCEM_ERR_INVALID,
                                "newton: reduced Hessian pattern is %d x %d (upper = %d), expected "
                                "%lld x %lld upper", H->nrow, H->ncol, H->upper, (long long)n,
                                (long long)n);
        goto out;
    }
    int nnz = H->colptr[n];
    for (int k = 0; k < W_COUNT; k++)
        if (!(w[k] = bk_alloc(n))) goto nomem;
    if (!(hval = bk_alloc(nnz))) goto nomem;
    /* private copies: CHOLMOD's matrix type has no const */
    colptr = malloc(sizeof(int) * (size_t)(n + 1));
    rowind = malloc(sizeof(int) * (size_t)(nnz > 0 ? nnz : 1));
    if (!colptr || !rowind) goto nomem;
    memcpy(colptr, H->colptr, sizeof(int) * (size_t)(n + 1));
    if (nnz > 0) memcpy(rowind, H->rowind, sizeof(int) * (size_t)nnz);
    double *x = w[W_X], *g = w[W_G], *d = w[W_D], *xt = w[W_XT], *gt = w[W_GT], *rhs = w[W_RHS];

    lcem_vec_copy(x, z, n);
    if ((status = bk_start(p, x, &f, g, &nev, err)) != 0) goto out;
    if ((status = bk_report(p, 0, nev, f, g, 0.0, x)) != 0 || n == 0) {
        if (!status) status = LCEM_CONVERGED_GRAD;
        goto out;
    }

    bk_chol_start(&c, o->ordering, o->supernodal);
    started = 1;
    cholmod_sparse A = bk_chol_view((size_t)n, colptr, rowind, hval);
    L = cholmod_analyze(&A, &c);
    if (!L) {
        if (c.status == CHOLMOD_NOT_INSTALLED)
            status = lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                    "newton: ordering = 'metis' but this CHOLMOD build has no "
                                    "METIS (Partition module); use 'amd' or 'auto'");
        else
            status = lcem_error_set(err, LCEM_FAIL_LINALG, "newton: cholmod_analyze failed: %s",
                                    lcem_cholmod_status_name(c.status));
        goto out;
    }
    {
        char msg[200];
        snprintf(msg, sizeof msg, "newton: %s ordering, %s factor, nnz(L) = %.0f, %.3g Mflop per factorisation",
                 bk_chol_ordering_name(L->ordering), L->is_super ? "supernodal" : "simplicial", c.lnz,
                 1e-6 * c.fl);
        bk_log(p, 0, msg);
    }

    bk_ls_opts ls = {.c1 = o->armijo, .fnoise = 0.0, .max_trials = 60};
    cholmod_dense B = bk_chol_dense_view((size_t)n, rhs);
    /* the rounding level of the energy, for the line search's acceptance of
     * steps whose decrease is below it (bk_fnoise: 8 extra evaluations) */
    double fnoise = 0.0;
    if ((status = bk_fnoise(p, x, f, &nev, &fnoise, err)) < 0) goto out;
    status = 0;
    /* hessian = auto: the exact Hessian while it is positive definite
     * (quadratic convergence where the point kernels are not convex at the
     * minimiser), the PSD-projected one where it is not; after a failure
     * the exact one is tried again after 1, 2, 4, 8 iterations */
    int skip_exact = 0, backoff = 1;
    /* the rounding floor of the gradient: on fine meshes (8e-9 at 400 x 160
     * for the Down-Up sheet) the host's gnorm cannot go below a level set by
     * the rounding of the assembled gradient, and Newton steps there only
     * shuffle noise.  Progress = gnorm below 0.9 x its best, or an energy
     * decrease beyond the energy's rounding; 5 iterations without either
     * end the run as stalled. */
    double gn_best = bk_gnorm(p, g), f_best = f;
    int no_progress = 0;

    for (;;) {
        int have_d = 0, used_exact = 0, ls_retries = 0, ok = 0, fallback = 0;
        unsigned flags = o->hmode == HM_EXACT ? 0u : LCEM_HESS_PSD;
        double alpha = 0.0, ft = INFINITY, dscale = 1.0;
        double t = tau / 10.0 >= o->shift_min ? tau / 10.0 : 0.0;
        int try_exact = o->hmode == HM_AUTO && skip_exact == 0;
        if (o->hmode == HM_AUTO && skip_exact > 0) skip_exact--;
        if (try_exact) {
            if ((status = nt_assemble(p, x, hval, nnz, 0u, &nh, err)) != 0) goto out;
            if ((status = nt_direction(&A, L, &c, g, rhs, d, &B, &X, &Y, &E, 0.0, n, &have_d, err)) != 0) goto out;
            if (have_d) {
                used_exact = 1;
                t = 0.0;
                backoff = 1;
            } else {
                char msg[160];
                snprintf(msg, sizeof msg, "newton: iteration %ld: the exact Hessian is not positive definite; "
                         "PSD model (exact again in %d iterations)", iter + 1, backoff + 1);
                bk_log(p, 0, msg);
                skip_exact = backoff;
                backoff = backoff < 8 ? 2 * backoff : 8;
                nexact_fail++;
            }
        }
        if (!have_d) {
            if ((status = nt_assemble(p, x, hval, nnz, flags, &nh, err)) != 0) goto out;
        }
        dscale = nt_dscale(hval, colptr, rowind, (int)n);
        for (;;) {
            if (!have_d) {
                /* factorise H + t dscale I, t from the last iteration / 10, x10
                 * until definite */
                for (;;) {
                    if ((status = nt_direction(&A, L, &c, g, rhs, d, &B, &X, &Y, &E, t * dscale, n, &have_d,
                                               err)) != 0)
                        goto out;
                    if (have_d) break;
                    t = t > 0.0 ? 10.0 * t : o->shift_min;
                    if (t > 1e12) {
                        bk_message(res, "newton: no positive definite shift of the Hessian up to tau = 1e12 "
                                        "(iteration %ld)", iter + 1);
                        status = lcem_error_set(err, LCEM_FAIL_LINALG, "%s", res->message);
                        goto out;
                    }
                }
            }
            ls.fnoise = fmax(16.0 * DBL_EPSILON * fabs(f), 4.0 * fnoise);
            int rc = bk_armijo(p, &ls, x, f, g, d, 1.0, xt, &ft, gt, &alpha, &nev, err);
            if (rc < 0 && rc != LCEM_FAIL_STALLED) {
                status = rc;
                goto out;
            }
            if (rc == 0) {
                ok = 1;
                break;
            }
            if (used_exact) {
                /* the exact Newton step failed: continue with the PSD model */
                used_exact = 0;
                have_d = 0;
                if ((status = nt_assemble(p, x, hval, nnz, LCEM_HESS_PSD, &nh, err)) != 0) goto out;
                dscale = nt_dscale(hval, colptr, rowind, (int)n);
                continue;
            }
            /* no acceptable step along this direction: lean towards the
             * (mass-free) gradient direction with a bigger shift */
            if (++ls_retries > 3) break;
            t = fmax(100.0 * t, 1e-2);
            have_d = 0;
        }
        if (!ok) {
            /* last resort: steepest descent in the mass metric, d = -M^-1 g,
             * from the minimiser of the model along d (or a step of 1e-3 of
             * the length scale where the model has no curvature there) */
            for (int64_t k = 0; k < n; k++) d[k] = -g[k] / (p->mass_lumped ? p->mass_lumped[k] : 1.0);
            lcem_csc_symv(H, hval, d, rhs);
            double gd = -lcem_vec_dot(g, d, n), dhd = lcem_vec_dot(d, rhs, n);
            double a0 = dhd > 0.0 ? gd / dhd : 1e-3 * bk_length_scale(p, x) / fmax(lcem_vec_norm_inf(d, n), DBL_MIN);
            int rc = bk_armijo(p, &ls, x, f, g, d, a0, xt, &ft, gt, &alpha, &nev, err);
            if (rc < 0 && rc != LCEM_FAIL_STALLED) {
                status = rc;
                goto out;
            }
            ok = rc == 0;
            fallback = ok;
            nsteep += ok;
        }
        if (!ok) {
            bk_message(res, "newton: stalled: no decrease along shifted Newton directions nor the "
                            "steepest-descent direction (iteration %ld, gnorm %.3e), best point kept",
                       iter + 1, bk_gnorm(p, g));
            status = lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
            goto out;
        }
        if (!fallback) {
            tau = t;
            if (t > 0.0) shifted++;
            if (used_exact) nexact++;
        }
        double step = alpha * lcem_vec_norm(d, n);
        lcem_vec_copy(x, xt, n);
        lcem_vec_copy(g, gt, n);
        f = ft;
        iter++;
        if ((status = bk_report(p, iter, nev, f, g, step, x)) != 0) break;
        double gn = bk_gnorm(p, g);
        if (gn < 0.9 * gn_best || f < f_best - 4.0 * fnoise) {
            no_progress = 0;
            gn_best = fmin(gn_best, gn);
            f_best = fmin(f_best, f);
        } else if (++no_progress >= 5) {
            bk_message(res, "newton: stalled at the gradient's rounding floor: no progress in 5 iterations "
                            "(gnorm %.3e, best %.3e, gtol %.1e; energy change below its rounding %.1e J), "
                            "best point kept", gn, gn_best, p->gtol, fnoise);
            status = lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
            goto out;
        }
    }
    goto out;

nomem:
    status = lcem_error_set(err, LCEM_ERR_NOMEM, "newton: out of memory (n = %lld)", (long long)n);
out:
    /* Newton is monotone: the current point is the best one */
    if (w[W_X] && f < INFINITY) lcem_vec_copy(z, w[W_X], n);
    res->status = status;
    res->iterations = iter;
    res->evaluations = nev;
    res->hessians = nh;
    res->f = f;
    if (status > 0)
        bk_message(res, "newton: %s after %ld iterations (%s ordering; %ld exact, %ld shifted, %ld "
                        "steepest-descent steps, last tau %.1e)",
                   lcem_solver_status_name(status), iter, L ? bk_chol_ordering_name(L->ordering) : "no", nexact, shifted,
                   nsteep, tau);
    bk_finish_message(res, "newton", status, iter, err);
    if (started) {
        cholmod_free_dense(&X, &c);
        cholmod_free_dense(&Y, &c);
        cholmod_free_dense(&E, &c);
        cholmod_free_factor(&L, &c);
        cholmod_finish(&c);
    }
    free(colptr);
    free(rowind);
    free(hval);
    for (int k = 0; k < W_COUNT; k++) free(w[k]);
    return status;
}

static const lcem_solver_ops nt_ops = {
    .abi_version = LCEM_SOLVER_ABI_VERSION,
    .struct_size = sizeof(lcem_solver_ops),
    .name = "newton",
    .summary = "line-search Newton with CHOLMOD sparse Cholesky: exact Hessian where positive "
               "definite, else PSD-projected (or shifted), +inf-aware backtracking Armijo with "
               "steepest-descent fallback",
    .params = nt_params,
    .n_params = P_COUNT,
    .requires = LCEM_SOLVER_NEEDS_HESSIAN | LCEM_SOLVER_NEEDS_DEFINITE, /* a free sheet's rigid motions make H singular */
    .create = nt_create,
    .destroy = nt_destroy,
    .minimize = nt_minimize,
};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_SOLVER, LCEM_SOLVER_ABI_VERSION, &nt_ops)
