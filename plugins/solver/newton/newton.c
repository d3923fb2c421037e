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
 * Globalisation: the +inf-aware backtracking Armijo search of bk_armijo.h
 * (an inadmissible trial halves the step), which also accepts a step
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
#include "bk_progress.h"
#include "bk_result.h"
#include "bk_trcg.h"

enum { P_HESSIAN, P_ORDERING, P_SUPERNODAL, P_SHIFT_MIN, P_ARMIJO, P_METHOD, P_CG_ITER, P_COUNT };

static const lcem_param_spec nt_params[P_COUNT] = {
    [P_HESSIAN] = {.key = "hessian", .type = LCEM_PARAM_ENUM, .unit = "1", .def = 2,
                   .choices = "psd|exact|auto",
                   .doc = "Hessian model: psd (each point kernel projected onto its positive "
                          "semidefinite part, LCEM_HESS_PSD), exact (indefinite where the energy is "
                          "nonconvex; then the diagonal shift makes it definite), or auto (the exact "
                          "Hessian where it is positive definite, else the PSD-projected one)"},
    [P_ORDERING] = {.key = "ordering", .type = LCEM_PARAM_ENUM, .unit = "1", .def = 2,
                    .choices = "amd|metis|auto",
                    .doc = "fill-reducing ordering of the Cholesky factor: AMD, METIS nested "
                           "dissection, or auto (CHOLMOD's default: AMD, and METIS too when AMD's fill "
                           "is poor, keeping the better)"},
    [P_SUPERNODAL] = {.key = "supernodal", .type = LCEM_PARAM_BOOL, .unit = "1", .def = 1,
                      .min = 0, .max = 1,
                      .doc = "supernodal factorisation (dense BLAS blocks); false: simplicial"},
    [P_SHIFT_MIN] = {.key = "shift_min", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-8,
                     .min = 0.0, .max = 1.0, .flags = LCEM_PARAM_MIN_OPEN,
                     .doc = "first diagonal shift tried when the Hessian is not positive definite, "
                            "relative to the mean |H_kk| (then x10 until CHOLMOD factors it)"},
    [P_ARMIJO] = {.key = "armijo", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-4,
                  .min = 0.0, .max = 0.5, .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                  .doc = "sufficient-decrease constant c1 of the backtracking line search"},
    [P_METHOD] = {.key = "method", .type = LCEM_PARAM_ENUM, .unit = "1", .def = 1,
                  .choices = "trust-region|line-search",
                  .doc = "globalisation: trust-region (Steihaug-Toint CG on the exact Hessian, "
                         "preconditioned by the Cholesky factor of the exact Hessian where it is "
                         "positive definite, else of the PSD model; follows negative curvature) or "
                         "line-search (the Newton step of the definite model, backtracking Armijo)"},
    [P_CG_ITER] = {.key = "cg_iter", .type = LCEM_PARAM_INT, .unit = "1", .def = 50, .min = 1, .max = 100000,
                   .doc = "conjugate-gradient iterations per trust-region step (method = trust-region)"},
};

enum { HM_PSD = 0, HM_EXACT = 1, HM_AUTO = 2 };
enum { M_TRUST_REGION = 0, M_LINE_SEARCH = 1 };

typedef struct nt_opts {
    int hmode, ordering, supernodal, method, cg_iter;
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
    o->method = (int)v[P_METHOD].i;
    o->cg_iter = (int)v[P_CG_ITER].i;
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

enum { W_X, W_G, W_D, W_XT, W_GT, W_RHS, W_COUNT };

/* One minimize call: the problem, the work arrays, the CHOLMOD objects and
 * the state carried from one iteration to the next. */
typedef struct nt_run {
    const lcem_problem *p;
    const nt_opts *o;
    int64_t n;
    int nnz;
    double *w[W_COUNT], *hval;
    int *colptr, *rowind; /* private copies: CHOLMOD's matrix type has no const */
    bk_chol chol;
    cholmod_sparse A;     /* view of colptr, rowind, hval */
    cholmod_dense B;      /* view of w[W_RHS] */
    bk_ls_opts ls;
    double f, tau, fnoise; /* energy at x; last shift; energy rounding (J) */
    long nev, nh, iter, shifted, nexact, nexact_fail, nsteep;
    /* hessian = auto: the exact Hessian while it is positive definite
     * (quadratic convergence where the point kernels are not convex at the
     * minimiser), the PSD-projected one where it is not; after a failure
     * the exact one is tried again after 1, 2, 4, 8 iterations */
    int skip_exact, backoff;
    bk_progress prog;
    /* method = trust-region: the exact Hessian's values (the CG products),
     * its CHOLMOD view, the CG work space, the radius (P-norm) and counts */
    double *hexact, *trw; /* trw: the CG work (4 n), tr_correct's (3 n) */
    cholmod_sparse Ax;
    double radius;
    int pre_exact;        /* this iteration's preconditioner is the exact Hessian's factor */
    long ncg, nneg, nreject, npsd, ncorr;
    double gn_start;      /* the start's gradient norm, for the CG forcing term */
    /* P of this iteration: its values and CHOLMOD's scalar shift (for ||s||_P) */
    const double *pval;
    double pbeta;
    /* the radius carried to the next iteration as a multiple of the last
     * accepted step, measured in the next iteration's P-norm (0: none yet) */
    double rscale;
} nt_run;

/* One iteration's search: the shift t of the model, the step found. */
typedef struct nt_step {
    double t, dscale, alpha, ft;
    int have_d, used_exact, fallback;
} nt_step;

/* Factorise H + shift I and solve for d = -(H + shift I)^-1 g.  *have_d = 1
 * if the factor is positive definite and d is a finite descent direction. */
static int nt_solve(nt_run *r, double shift, int *have_d, lcem_error *err)
{
    int64_t n = r->n;
    const double *g = r->w[W_G];
    double *d = r->w[W_D], *rhs = r->w[W_RHS];
    int posdef, status = bk_chol_factor(&r->chol, &r->A, shift, &posdef, "newton", err);
    *have_d = 0;
    if (status || !posdef) return status;
    for (int64_t k = 0; k < n; k++) rhs[k] = -g[k];
    if ((status = bk_chol_solve(&r->chol, &r->B, d, "newton", err)) != 0) return status;
    *have_d = lcem_vec_finite(d, n) && lcem_vec_dot(g, d, n) < 0.0;
    return 0;
}

/* Allocation, the start (iteration 0) and the symbolic factorisation.
 * Returns 0 to iterate, or the run's status. */
static int nt_setup(nt_run *r, const double *z, lcem_error *err)
{
    const lcem_problem *p = r->p;
    int64_t n = r->n;
    if (!p->hess_pattern || !p->hessian)
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                              "the 'newton' backend needs Hessians; some energy term of this "
                              "scene provides none");
    int status = bk_chol_check_pattern(p, "newton", err);
    if (status) return status;
    const lcem_csc *H = p->hess_pattern;
    r->nnz = H->colptr[n];
    r->colptr = malloc(sizeof(int) * (size_t)(n + 1));
    r->rowind = malloc(sizeof(int) * (size_t)(r->nnz > 0 ? r->nnz : 1));
    if (bk_alloc_all(r->w, W_COUNT, n) || !(r->hval = bk_alloc(r->nnz)) || !r->colptr || !r->rowind)
        return lcem_error_set(err, LCEM_ERR_NOMEM, "newton: out of memory (n = %lld)", (long long)n);
    memcpy(r->colptr, H->colptr, sizeof(int) * (size_t)(n + 1));
    if (r->nnz > 0) memcpy(r->rowind, H->rowind, sizeof(int) * (size_t)r->nnz);

    double *x = r->w[W_X], *g = r->w[W_G];
    lcem_vec_copy(x, z, n);
    if ((status = bk_start(p, x, &r->f, g, &r->nev, err)) != 0) return status;
    if ((status = bk_report_start(p, r->nev, r->f, g, x)) != 0) return status;

    r->A = bk_chol_view((size_t)n, r->colptr, r->rowind, r->hval);
    if ((status = bk_chol_analyze(&r->chol, &r->A, r->o->ordering, r->o->supernodal, "newton", err)) != 0)
        return status;
    const cholmod_factor *L = r->chol.L;
    char msg[200];
    snprintf(msg, sizeof msg, "newton: %s ordering, %s factor, nnz(L) = %.0f, %.3g Mflop per factorisation",
             bk_chol_ordering_name(L->ordering), L->is_super ? "supernodal" : "simplicial", r->chol.c.lnz,
             1e-6 * r->chol.c.fl);
    bk_log(p, 0, msg);

    if (r->o->method == M_TRUST_REGION) {
        if (!(r->hexact = bk_alloc(r->nnz)) || !(r->trw = bk_alloc(7 * n)))
            return lcem_error_set(err, LCEM_ERR_NOMEM, "newton: out of memory (n = %lld)", (long long)n);
        r->Ax = bk_chol_view((size_t)n, r->colptr, r->rowind, r->hexact);
    }
    r->ls = (bk_ls_opts){.c1 = r->o->armijo, .fnoise = 0.0, .max_trials = 60};
    r->B = bk_chol_dense_view((size_t)n, r->w[W_RHS]);
    /* the rounding level of the energy, for the line search's acceptance of
     * steps whose decrease is below it (bk_fnoise: 8 extra evaluations) */
    if ((status = bk_fnoise(p, x, r->f, &r->nev, &r->fnoise, err)) < 0) return status;
    r->backoff = 1;
    bk_progress_init(&r->prog, bk_gnorm(p, g), r->f);
    return 0;
}

/* hessian = auto: factor the exact Hessian; where it is not positive
 * definite, fall back to the PSD model for 1, 2, 4, 8 iterations. */
static int nt_try_exact(nt_run *r, nt_step *s, lcem_error *err)
{
    int status = nt_assemble(r->p, r->w[W_X], r->hval, r->nnz, 0u, &r->nh, err);
    if (status == 0) status = nt_solve(r, 0.0, &s->have_d, err);
    if (status) return status;
    if (s->have_d) {
        s->used_exact = 1;
        s->t = 0.0;
        r->backoff = 1;
        return 0;
    }
    char msg[160];
    snprintf(msg, sizeof msg, "newton: iteration %ld: the exact Hessian is not positive definite; "
             "PSD model (exact again in %d iterations)", r->iter + 1, r->backoff + 1);
    bk_log(r->p, 0, msg);
    r->skip_exact = r->backoff;
    r->backoff = r->backoff < 8 ? 2 * r->backoff : 8;
    r->nexact_fail++;
    return 0;
}

/* Factorise H + t dscale I, t from the last iteration / 10, x10 until
 * definite. */
static int nt_shift_until_definite(nt_run *r, nt_step *s, lcem_solver_result *res, lcem_error *err)
{
    for (;;) {
        int status = nt_solve(r, s->t * s->dscale, &s->have_d, err);
        if (status || s->have_d) return status;
        s->t = s->t > 0.0 ? 10.0 * s->t : r->o->shift_min;
        if (s->t > 1e12) {
            bk_message(res, "newton: no positive definite shift of the Hessian up to tau = 1e12 "
                            "(iteration %ld)", r->iter + 1);
            return lcem_error_set(err, LCEM_FAIL_LINALG, "%s", res->message);
        }
    }
}

/* The model steps: the direction of the (shifted) model, then the line
 * search; an exact step that fails falls back to the PSD model, then the
 * shift is raised (x100, at least 1e-2) up to three times, leaning towards a
 * scaled gradient step.  *ok = 1 if a step was accepted (in xt, gt, ft). */
static int nt_model_step(nt_run *r, nt_step *s, int *ok, lcem_solver_result *res, lcem_error *err)
{
    const lcem_problem *p = r->p;
    double *x = r->w[W_X], *g = r->w[W_G];
    int ls_retries = 0, status;
    for (;;) {
        if (!s->have_d && (status = nt_shift_until_definite(r, s, res, err)) != 0) return status;
        r->ls.fnoise = fmax(16.0 * DBL_EPSILON * fabs(r->f), 4.0 * r->fnoise);
        int rc = bk_armijo(p, &r->ls, x, r->f, g, r->w[W_D], 1.0, r->w[W_XT], &s->ft, r->w[W_GT], &s->alpha,
                           &r->nev, err);
        if (rc < 0 && rc != LCEM_FAIL_STALLED) return rc;
        if (rc == 0) {
            *ok = 1;
            return 0;
        }
        if (s->used_exact) {
            /* the exact Newton step failed: continue with the PSD model */
            s->used_exact = 0;
            s->have_d = 0;
            if ((status = nt_assemble(p, x, r->hval, r->nnz, LCEM_HESS_PSD, &r->nh, err)) != 0) return status;
            s->dscale = nt_dscale(r->hval, r->colptr, r->rowind, (int)r->n);
            continue;
        }
        /* no acceptable step along this direction: lean towards the
         * (mass-free) gradient direction with a bigger shift */
        if (++ls_retries > 3) return 0;
        s->t = fmax(100.0 * s->t, 1e-2);
        s->have_d = 0;
    }
}

/* Last resort: steepest descent in the mass metric, d = -M^-1 g, from the
 * minimiser of the model along d (or a step of 1e-3 of the length scale
 * where the model has no curvature there). */
static int nt_steepest_step(nt_run *r, nt_step *s, int *ok, lcem_error *err)
{
    const lcem_problem *p = r->p;
    int64_t n = r->n;
    double *x = r->w[W_X], *g = r->w[W_G], *d = r->w[W_D], *rhs = r->w[W_RHS];
    for (int64_t k = 0; k < n; k++) d[k] = -g[k] / (p->mass_lumped ? p->mass_lumped[k] : 1.0);
    lcem_csc_symv(p->hess_pattern, r->hval, d, rhs);
    double gd = -lcem_vec_dot(g, d, n), dhd = lcem_vec_dot(d, rhs, n);
    double a0 = dhd > 0.0 ? gd / dhd : 1e-3 * bk_length_scale(p, x) / fmax(lcem_vec_norm_inf(d, n), DBL_MIN);
    int rc = bk_armijo(p, &r->ls, x, r->f, g, d, a0, r->w[W_XT], &s->ft, r->w[W_GT], &s->alpha, &r->nev, err);
    if (rc < 0 && rc != LCEM_FAIL_STALLED) return rc;
    *ok = rc == 0;
    s->fallback = *ok;
    r->nsteep += *ok;
    return 0;
}

/* One Newton iteration: search, accept, report, stall test.  Returns 0 to
 * go on, or the run's status. */
static int nt_iterate(nt_run *r, lcem_solver_result *res, lcem_error *err)
{
    const lcem_problem *p = r->p;
    const nt_opts *o = r->o;
    int64_t n = r->n;
    double *x = r->w[W_X], *g = r->w[W_G];
    nt_step s = {.t = r->tau / 10.0 >= o->shift_min ? r->tau / 10.0 : 0.0, .dscale = 1.0, .ft = INFINITY};
    int ok = 0, status;
    int try_exact = o->hmode == HM_AUTO && r->skip_exact == 0;
    if (o->hmode == HM_AUTO && r->skip_exact > 0) r->skip_exact--;
    if (try_exact && (status = nt_try_exact(r, &s, err)) != 0) return status;
    if (!s.have_d) {
        unsigned flags = o->hmode == HM_EXACT ? 0u : LCEM_HESS_PSD;
        if ((status = nt_assemble(p, x, r->hval, r->nnz, flags, &r->nh, err)) != 0) return status;
    }
    s.dscale = nt_dscale(r->hval, r->colptr, r->rowind, (int)n);
    if ((status = nt_model_step(r, &s, &ok, res, err)) != 0) return status;
    if (!ok && (status = nt_steepest_step(r, &s, &ok, err)) != 0) return status;
    if (!ok) {
        bk_message(res, "newton: stalled: no decrease along shifted Newton directions nor the "
                        "steepest-descent direction (iteration %ld, gnorm %.3e), best point kept",
                   r->iter + 1, bk_gnorm(p, g));
        return lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
    }
    if (!s.fallback) {
        r->tau = s.t;
        if (s.t > 0.0) r->shifted++;
        if (s.used_exact) r->nexact++;
    }
    double step = s.alpha * lcem_vec_norm(r->w[W_D], n);
    lcem_vec_copy(x, r->w[W_XT], n);
    lcem_vec_copy(g, r->w[W_GT], n);
    r->f = s.ft;
    r->iter++;
    if ((status = bk_report(p, r->iter, r->nev, r->f, g, step, x)) != 0) return status;
    double gn = bk_gnorm(p, g);
    if (bk_progress_idle(&r->prog, gn, r->f, r->fnoise) >= 5)
        return bk_progress_stall(&r->prog, p, res, "newton", gn, r->fnoise, err);
    return 0;
}

/* ---- method = trust-region ------------------------------------------------------ */

/* The CG operators: products with the Hessian of the model (the exact one
 * unless hessian = psd), solves with this iteration's factor. */
static int tr_hmul(void *ud, const double *v, double *hv, lcem_error *err)
{
    (void)err;
    const nt_run *r = ud;
    lcem_csc_symv(r->p->hess_pattern, r->o->hmode == HM_PSD ? r->hval : r->hexact, v, hv);
    return 0;
}

static int tr_psolve(void *ud, const double *rv, double *z, lcem_error *err)
{
    nt_run *r = ud;
    lcem_vec_copy(r->w[W_RHS], rv, r->n);
    return bk_chol_solve(&r->chol, &r->B, z, "newton", err);
}

/* Factorise the matrix of view A + t dscale I, t = 0, shift_min, x10, until
 * positive definite. */
static int tr_factor_shifted(nt_run *r, cholmod_sparse *A, const double *val, lcem_solver_result *res, lcem_error *err)
{
    double dscale = nt_dscale(val, r->colptr, r->rowind, (int)r->n);
    for (double t = 0.0;; t = t > 0.0 ? 10.0 * t : r->o->shift_min) {
        if (t > 1e12) {
            bk_message(res, "newton: no positive definite shift of the preconditioner up to tau = 1e12 "
                            "(iteration %ld)", r->iter + 1);
            return lcem_error_set(err, LCEM_FAIL_LINALG, "%s", res->message);
        }
        int posdef, status = bk_chol_factor(&r->chol, A, t * dscale, &posdef, "newton", err);
        if (status) return status;
        if (posdef) {
            if (t > 0.0) r->shifted++;
            r->pval = val;
            r->pbeta = t * dscale;
            return 0;
        }
    }
}

/* The model of this iteration: the exact Hessian for the products and, as
 * the preconditioner, its own factor where it is positive definite
 * (hessian = auto: then the first CG step is the Newton step), else the
 * PSD model's; hessian = exact: the exact Hessian shifted until definite;
 * hessian = psd: the PSD model for both.  Unlike the line search, auto
 * tries the exact factor at every iteration: the PSD factor stretches of
 * 2, 4, 8 iterations after a failure kept the cone's convex tail on the
 * PSD preconditioner (20 of 68 iterations exact at 80 x 80). */
static int tr_model(nt_run *r, lcem_solver_result *res, lcem_error *err)
{
    const lcem_problem *p = r->p;
    const double *x = r->w[W_X];
    int status;
    r->pre_exact = 0;
    if (r->o->hmode != HM_PSD && (status = nt_assemble(p, x, r->hexact, r->nnz, 0u, &r->nh, err)) != 0) return status;
    if (r->o->hmode == HM_EXACT) {
        r->pre_exact = 1;
        return tr_factor_shifted(r, &r->Ax, r->hexact, res, err);
    }
    if (r->o->hmode == HM_AUTO) {
        int posdef;
        if ((status = bk_chol_factor(&r->chol, &r->Ax, 0.0, &posdef, "newton", err)) != 0) return status;
        if (posdef) {
            r->pre_exact = 1;
            r->pval = r->hexact;
            r->pbeta = 0.0;
            return 0;
        }
        r->nexact_fail++;
    }
    if ((status = nt_assemble(p, x, r->hval, r->nnz, LCEM_HESS_PSD, &r->nh, err)) != 0) return status;
    r->npsd++;
    return tr_factor_shifted(r, &r->A, r->hval, res, err);
}

/* ||s||_P of this iteration's P (values pval plus pbeta I). */
static double tr_pnorm(nt_run *r, const double *s)
{
    lcem_csc_symv(r->p->hess_pattern, r->pval, s, r->trw);
    double ss = lcem_vec_dot(s, r->trw, r->n) + r->pbeta * lcem_vec_dot(s, s, r->n);
    return sqrt(fmax(ss, 0.0));
}

/* This iteration's radius: the first one the model's own step length
 * ||P^-1 g||_P; later ones the last accepted step (still in W_D) measured in
 * this iteration's P-norm times the factor the radius update left it
 * (rscale), since P changes from one iteration to the next (the exact
 * factor, a shifted one, the PSD model's) and a radius kept in the old
 * norm would mean a different length in the new one. */
static int tr_radius(nt_run *r, lcem_error *err)
{
    if (r->rscale > 0.0) {
        double pn = tr_pnorm(r, r->w[W_D]);
        if (pn > 0.0 && isfinite(pn)) r->radius = r->rscale * pn;
    }
    if (r->radius > 0.0) return 0;
    int status = tr_psolve(r, r->w[W_G], r->trw, err);
    if (status) return status;
    r->radius = sqrt(fmax(lcem_vec_dot(r->w[W_G], r->trw, r->n), 0.0));
    return 0;
}

/* The correction of a trial point xt with this iteration's factor, where
 * it is the exact Hessian's: xc = xt - H^-1 g(xt), a chord (Shamanskii)
 * Newton step from the trial.  On the cone the iterates creep along a
 * curved valley (near-isometric bendings: the straight step along its
 * tangent stretches the sheet at second order, so the quadratic model
 * holds only for steps of order 1e-5 m and 30 of 45 iterations at 80 x 80
 * went to steps of that size); the correction brings the trial back to the
 * valley floor with one solve and one evaluation, so the radius can follow
 * the valley's tangent.  The corrected point replaces the trial (W_D, W_XT,
 * W_GT, *ft) if its energy is lower and ||xc - xt||_H <= ||s||_H (a second-
 * order correction no longer than the step).  Work: the second half of trw. */
static int tr_correct(nt_run *r, const bk_trcg_result *cg, double *ft, lcem_error *err)
{
    int64_t n = r->n;
    double *c = r->trw + 4 * n, *xc = r->trw + 5 * n, *gc = r->trw + 6 * n, fc = INFINITY;
    int status = tr_psolve(r, r->w[W_GT], c, err);
    if (status) return status;
    double cc = lcem_vec_dot(c, r->w[W_GT], n); /* ||c||_H^2 = g(xt).H^-1 g(xt) */
    if (!(cc >= 0.0 && sqrt(cc) <= cg->snorm)) return 0;
    lcem_vec_waxpy(xc, r->w[W_XT], -1.0, c, n);
    if ((status = bk_eval(r->p, xc, &fc, gc, &r->nev, err)) < 0) return status;
    if (!(fc < *ft)) return 0;
    lcem_vec_axpy(r->w[W_D], -1.0, c, n);
    lcem_vec_copy(r->w[W_XT], xc, n);
    lcem_vec_copy(r->w[W_GT], gc, n);
    *ft = fc;
    r->ncorr++;
    return 0;
}

/* Trial steps from the subproblem until one is accepted (shrinking the
 * radius on rejection; the factor is kept).  *ok = 0: no step found. */
static int tr_step(nt_run *r, double *ft, bk_trcg_result *cg, int *ok, lcem_error *err)
{
    const lcem_problem *p = r->p;
    int64_t n = r->n;
    double *x = r->w[W_X], *g = r->w[W_G], *sv = r->w[W_D], *xt = r->w[W_XT], *gt = r->w[W_GT];
    bk_trcg_ops ops = {.ud = r, .hmul = tr_hmul, .psolve = tr_psolve};
    double gn = bk_gnorm(p, g);
    int status = tr_radius(r, err);
    if (status) return status;
    /* forcing term: inexact far from the solution, tighter as it converges */
    double rtol = fmin(0.1, fmax(1e-10, sqrt(gn / fmax(r->gn_start, DBL_MIN))));
    double fnoise = fmax(16.0 * DBL_EPSILON * fabs(r->f), 4.0 * r->fnoise);
    *ok = 0;
    for (int tries = 0; tries < 60; tries++) {
        bk_trcg_opts o = {.radius = r->radius, .rtol = rtol, .max_iter = r->o->cg_iter};
        if ((status = bk_trcg(&ops, n, g, &o, sv, r->trw, cg, err)) != 0) return status;
        r->ncg += cg->iterations;
        lcem_vec_waxpy(xt, x, 1.0, sv, n);
        if ((status = bk_eval(p, xt, ft, gt, &r->nev, err)) < 0) return status;
        double pred = -cg->model;
        /* above the rounding level only: there the trial is what it is */
        if (r->pre_exact && *ft < INFINITY && pred > fnoise && (status = tr_correct(r, cg, ft, err)) != 0) return status;
        double ared = r->f - *ft;
        int good = *ft < INFINITY && pred > 0.0 && ared >= 1e-4 * pred;
        /* the rounding regime: a decrease the energy cannot resolve, seen by the gradient */
        int noise = *ft < INFINITY && *ft <= r->f + fnoise && bk_gnorm(p, gt) < gn;
        double rho = *ft < INFINITY && pred > 0.0 ? ared / pred : -INFINITY;
        if (!(rho >= 0.25) && !noise) {
            /* halve the step.  The minimiser of the parabola through f, g.s
             * and f_t (kept in [1/16, 1/2]) cut far more: on the cone the
             * failed trials see the energy's mesh-scale features (rho = -300
             * for Newton steps of about one cell), the parabola says 1/16,
             * and the next iteration starts from that short step (45
             * iterations at 80 x 80, 38 with halving).  A trial costs one
             * evaluation and CG on the kept factor, an iteration a Hessian
             * and a factorisation: halving keeps the accepted step within a
             * factor 2 of the longest acceptable one. */
            r->radius = 0.5 * cg->snorm;
        } else if (rho > 0.75 && cg->status != BK_TRCG_CONVERGED) {
            /* the model held on the boundary: x4 where it was very good
             * (rho >= 0.9), else x2 */
            r->radius = fmax(r->radius, (rho >= 0.9 ? 4.0 : 2.0) * cg->snorm);
        }
        if (good || noise) {
            *ok = 1;
            r->nneg += cg->status == BK_TRCG_NEGATIVE;
            double pn = tr_pnorm(r, sv); /* the step taken, correction included */
            r->rscale = pn > 0.0 ? r->radius / pn : 0.0;
            return 0;
        }
        r->nreject++;
        if (!(r->radius > 1e-300)) break;
    }
    return 0;
}

/* One trust-region iteration: model, step, accept, report, stall test. */
static int tr_iterate(nt_run *r, lcem_solver_result *res, lcem_error *err)
{
    const lcem_problem *p = r->p;
    int64_t n = r->n;
    double *x = r->w[W_X], *g = r->w[W_G];
    int status = tr_model(r, res, err), ok = 0;
    if (status) return status;
    double ft = INFINITY;
    bk_trcg_result cg;
    if ((status = tr_step(r, &ft, &cg, &ok, err)) != 0) return status;
    if (!ok) {
        bk_message(res, "newton: stalled: no decrease in the trust region down to radius %.1e (iteration %ld, "
                        "gnorm %.3e), best point kept", r->radius, r->iter + 1, bk_gnorm(p, g));
        return lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
    }
    r->nexact += r->pre_exact;
    double step = lcem_vec_norm(r->w[W_D], n);
    lcem_vec_copy(x, r->w[W_XT], n);
    lcem_vec_copy(g, r->w[W_GT], n);
    r->f = ft;
    r->iter++;
    if ((status = bk_report(p, r->iter, r->nev, r->f, g, step, x)) != 0) return status;
    double gn = bk_gnorm(p, g);
    if (bk_progress_idle(&r->prog, gn, r->f, r->fnoise) >= 5)
        return bk_progress_stall(&r->prog, p, res, "newton", gn, r->fnoise, err);
    return 0;
}

static void nt_free(nt_run *r)
{
    free(r->hexact);
    free(r->trw);
    bk_chol_free(&r->chol);
    free(r->colptr);
    free(r->rowind);
    free(r->hval);
    bk_free_all(r->w, W_COUNT);
}

static int nt_minimize(void *state, const lcem_problem *p, double *z, lcem_solver_result *res,
                       lcem_error *err)
{
    int status = bk_begin(p, res, "newton", err);
    if (status) return status;
    nt_run r = {.p = p, .o = state, .n = p->n, .f = INFINITY};
    status = nt_setup(&r, z, err);
    r.gn_start = r.prog.gn_best;
    while (status == 0) status = r.o->method == M_TRUST_REGION ? tr_iterate(&r, res, err) : nt_iterate(&r, res, err);
    /* Newton is monotone: the current point is the best one */
    if (r.w[W_X] && r.f < INFINITY) lcem_vec_copy(z, r.w[W_X], r.n);
    bk_result_set(res, status, r.iter, r.nev, r.nh, r.f);
    if (status > 0 && r.o->method == M_TRUST_REGION)
        bk_message(res, "newton: %s after %ld trust-region iterations (%s ordering; %ld exact-factor "
                        "preconditioned, %ld PSD-preconditioned, %ld shifted; %ld CG steps, %ld along negative "
                        "curvature, %ld rejected, %ld chord-corrected)",
                   lcem_solver_status_name(status), r.iter, r.chol.L ? bk_chol_ordering_name(r.chol.L->ordering) : "no",
                   r.nexact, r.npsd, r.shifted, r.ncg, r.nneg, r.nreject, r.ncorr);
    else if (status > 0)
        bk_message(res, "newton: %s after %ld iterations (%s ordering; %ld exact, %ld shifted, %ld "
                        "steepest-descent steps, last tau %.1e)",
                   lcem_solver_status_name(status), r.iter, r.chol.L ? bk_chol_ordering_name(r.chol.L->ordering) : "no",
                   r.nexact, r.shifted, r.nsteep, r.tau);
    bk_finish_message(res, "newton", status, r.iter, err);
    nt_free(&r);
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
