/*
 * plugins/solver/lbfgs/lbfgs.c - limited-memory BFGS through NLopt
 * (NLOPT_LD_LBFGS, Luksan's implementation) over the free variables z.
 *
 * NLopt's L-BFGS stops on internal tests that lcem's units do not fit: an
 * ABSOLUTE gradient test max |df/dx_i| <= 1e-8 (energies are ~1e-6 J,
 * gradients ~1e-6 N) and, when ftol_rel/xtol_rel are 0, relative changes
 * of 1e-14 in f and 1e-16 in x.  So NLopt minimises a scaled copy,
 *
 *     F(y) = s_f Pi(c D y),   z = c D y,
 *
 * with D = diag(sqrt(mean(m) / m_k)) (metric = mass: the mass metric of
 * the host's gradient norm; metric = identity: D = I), s_f chosen so that
 * NLopt's gradient test max |dF/dy| <= 1e-8 implies gnorm <= gtol / 100
 * (gnorm(g) <= gnorm(1/D) max|D g| bounds the host's norm by the max
 * norm), and c so that NLopt's first trial step (a unit step along -dF/dy)
 * is the minimiser of the quadratic model along -D^2 g; ftol_rel and
 * xtol_rel are DBL_MIN.  L-BFGS itself is invariant under the scalar
 * scalings; the host's rule, called through report(), stops the run.
 *
 * NLopt has no iteration callback: report() is called after every
 * evaluation that lowers the best energy (its count is the iteration count),
 * and a positive return forces NLopt to stop ("lower" within the rounding of
 * the energy means a lower gradient norm).  That rounding is measured once at
 * the start (bk_fnoise, 8 evaluations): on the sheet it is ~7e-21 J whatever
 * the energy, 60 times 8 eps |Pi| at a Down-Up minimum (|Pi| ~ 1e-7 J, a sum
 * of point densities of ~15 N/m); with 8 eps |Pi| alone the best point was
 * chosen by rounding noise and the run stalled at gnorm 7e-9 (40 x 16).  Inadmissible points (+inf)
 * go to NLopt as HUGE_VAL with a zero gradient: its line search then
 * bisects.  The best evaluated point is kept here (NLopt's x need not be
 * it) and returned.  docs/backends.md has the result-code table.
 */
#include <float.h>
#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcem/plugin.h"
#include "lcem/solver.h"
#include "lcem_clock.h"
#include "lcem_status.h"
#include "lcem_vec.h"
#include "bk_noise.h"
#include "bk_problem.h"
#include "bk_result.h"
#include "bk_stiffness.h"

enum { P_MEMORY, P_RESTARTS, P_METRIC, P_COUNT };

static const lcem_param_spec lb_params[P_COUNT] = {
    [P_MEMORY] = {.key = "memory", .type = LCEM_PARAM_INT, .unit = "1", .def = 10,
                  .min = 1, .max = 1000,
                  .doc = "number of stored correction pairs (nlopt_set_vector_storage)"},
    [P_RESTARTS] = {.key = "restarts", .type = LCEM_PARAM_INT, .unit = "1", .def = 5,
                    .min = 0, .max = 1000,
                    .doc = "fresh NLopt runs from the best point when NLopt stops on its own tests "
                           "(success, ftol, xtol, failure) before the host's rule holds, as long as "
                           "the previous run made progress; once progress hides in the rounding of "
                           "the energy, NLopt sees trapezoidal-rule energy differences instead"},
    [P_METRIC] = {.key = "metric", .type = LCEM_PARAM_ENUM, .unit = "1", .choices = "mass|identity",
                  .doc = "variable scaling seen by NLopt: mass (z_k scaled by 1/sqrt(m_k), the metric "
                         "of the host's gradient norm) or identity"},
};

typedef struct lb_opts {
    int memory, restarts, mass_metric;
} lb_opts;

static int lb_create(void **state, const lcem_param_value *v, lcem_error *err)
{
    lb_opts *o = calloc(1, sizeof *o);
    if (!o) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for lbfgs options");
    o->memory = (int)v[P_MEMORY].i;
    o->restarts = (int)v[P_RESTARTS].i;
    o->mass_metric = (int)v[P_METRIC].i == 0;
    *state = o;
    return 0;
}

static void lb_destroy(void *state) { free(state); }

/* What the NLopt callback needs. */
typedef struct lb_run {
    const lcem_problem *p;
    nlopt_opt opt;
    lcem_error *err;
    double *D, sf, c; /* z = c D y, F = sf Pi */
    double *z, *g;    /* workspace */
    double *zb, *gb, fb, gnb; /* best point so far, its gradient norm */
    double *zr, *gr;  /* reference point of the surrogate objective */
    int sur;          /* 1: NLopt sees the surrogate (see lb_objective) */
    double fnoise;    /* rounding noise of the energy (J), bk_fnoise at the start */
    long nev, iter;
    int stop;   /* positive status from report() */
    int failed; /* negative host error */
} lb_run;

static double lb_objective(unsigned n, const double *y, double *grad, void *data)
{
    lb_run *r = data;
    const lcem_problem *p = r->p;
    double f;
    if (r->stop || r->failed) { /* NLopt finishes its line search before it looks */
        if (grad) memset(grad, 0, sizeof(double) * n);
        return HUGE_VAL;
    }
    for (unsigned k = 0; k < n; k++) r->z[k] = r->c * r->D[k] * y[k];
    int rc = bk_eval(p, r->z, &f, r->g, &r->nev, r->err);
    if (rc < 0) {
        r->failed = rc;
        nlopt_force_stop(r->opt);
        f = INFINITY;
    }
    if (!(f < INFINITY)) {
        if (grad) memset(grad, 0, sizeof(double) * n);
        return HUGE_VAL;
    }
    if (grad)
        for (unsigned k = 0; k < n; k++) grad[k] = r->sf * r->c * r->D[k] * r->g[k];
    /* Rounding regime: Pi(z) - Pi(z_r) by the trapezoidal rule along the
     * segment, 1/2 (g + g_r).(z - z_r): exact for a quadratic, third order
     * in |z - z_r| otherwise, and free of the rounding of Pi itself, so the
     * line search keeps seeing progress (the approximate Wolfe idea of Hager
     * and Zhang).  The energy proper still ranks the points. */
    double F = f;
    if (r->sur) {
        double d = 0.0;
        for (unsigned k = 0; k < n; k++) d += (r->g[k] + r->gr[k]) * (r->z[k] - r->zr[k]);
        F = 0.5 * d;
    }
    /* "better": lower energy, or, within the rounding of the energy, a lower
     * gradient norm (near a minimiser the energy stops resolving progress
     * long before the gradient does) */
    double noise = fmax(8.0 * DBL_EPSILON * fabs(r->fb), 2.0 * r->fnoise), gn = -1.0;
    int better = f < r->fb - noise;
    if (!better && f <= r->fb + noise) better = (gn = bk_gnorm(p, r->g)) < r->gnb;
    if (better) {
        double step = 0.0;
        for (unsigned k = 0; k < n; k++) step += (r->z[k] - r->zb[k]) * (r->z[k] - r->zb[k]);
        r->fb = f;
        r->gnb = gn >= 0.0 ? gn : bk_gnorm(p, r->g);
        lcem_vec_copy(r->zb, r->z, n);
        lcem_vec_copy(r->gb, r->g, n);
        r->iter++;
        int s = bk_report(p, r->iter, r->nev, f, r->g, sqrt(step), r->z);
        if (s > 0) {
            r->stop = s;
            nlopt_force_stop(r->opt);
        }
    }
    return r->sf * F;
}

/* Scalings for a run from the best point (see the file comment).  work: 4n
 * doubles for the curvature probe. */
static int lb_scale(lb_run *r, bk_stiff *st, double *d, double *kd, double *inv, int *capped,
                    lcem_error *err)
{
    const lcem_problem *p = r->p;
    int64_t n = p->n;
    int rc;
    for (int64_t k = 0; k < n; k++) {
        d[k] = r->D[k] * r->D[k] * r->gb[k];
        inv[k] = 1.0 / r->D[k];
    }
    if ((rc = bk_stiff_at(st, r->zb, r->gb, err)) < 0) return rc;
    if ((rc = bk_stiff_apply(st, d, kd, err)) < 0) return rc;
    double gd = lcem_vec_dot(r->gb, d, n), dkd = lcem_vec_dot(d, kd, n), alpha;
    if (dkd > 0.0 && gd > 0.0) alpha = gd / dkd;
    else if (dkd < 0.0 && gd > 0.0) alpha = gd / -dkd; /* negative curvature: same length scale */
    else alpha = 1e-3 * bk_length_scale(p, r->zb) / fmax(lcem_vec_norm_inf(d, n), DBL_MIN);
    double Dg = 0.0;
    for (int64_t k = 0; k < n; k++) Dg = fmax(Dg, fabs(r->D[k] * r->gb[k]));
    double T = p->gtol > 0.0 ? bk_gnorm(p, inv) * 1e-6 / p->gtol : 1.0 / fmax(Dg, DBL_MIN);
    double sf = T * T / alpha;
    /* keep |F| well below Luksan's 1e20 "too large" threshold */
    double cap = r->sur ? INFINITY : 1e15 / fmax(fabs(r->fb), DBL_MIN);
    *capped = sf > cap;
    if (*capped) sf = cap;
    if (!(sf > 0.0) || !isfinite(sf) || !(alpha > 0.0) || !isfinite(alpha))
        return lcem_error_set(err, LCEM_FAIL_NONFINITE,
                              "lbfgs: no usable scaling at the current point (alpha = %g, s_f = %g)",
                              alpha, sf);
    r->sf = sf;
    r->c = sqrt(alpha / sf);
    return 0;
}

static const char *nlopt_name(nlopt_result r)
{
    switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "stopval reached";
    case NLOPT_FTOL_REACHED: return "ftol reached";
    case NLOPT_XTOL_REACHED: return "xtol reached";
    case NLOPT_MAXEVAL_REACHED: return "maxeval reached";
    case NLOPT_MAXTIME_REACHED: return "maxtime reached";
    case NLOPT_FAILURE: return "generic failure";
    case NLOPT_INVALID_ARGS: return "invalid arguments";
    case NLOPT_OUT_OF_MEMORY: return "out of memory";
    case NLOPT_ROUNDOFF_LIMITED: return "roundoff limited";
    case NLOPT_FORCED_STOP: return "forced stop";
    default: return "unknown result";
    }
}

enum { W_Z, W_G, W_ZB, W_GB, W_D, W_Y, W_DIR, W_KD, W_INV, W_ZR, W_GR, W_COUNT };

/* Allocation, the start (iteration 0), the metric D and the energy's
 * rounding level.  Returns 0 to go on, or the run's status. */
static int lb_setup(lb_run *r, const lb_opts *o, double **w, const double *z, bk_stiff *st, long *nh,
                    lcem_error *err)
{
    const lcem_problem *p = r->p;
    int64_t n = p->n;
    int status;
    if (n > (int64_t)UINT32_MAX)
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "lbfgs: n = %lld exceeds NLopt's range", (long long)n);
    if (bk_alloc_all(w, W_COUNT, n))
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory (n = %lld)", (long long)n);
    r->z = w[W_Z];
    r->g = w[W_G];
    r->zb = w[W_ZB];
    r->gb = w[W_GB];
    r->D = w[W_D];
    r->zr = w[W_ZR];
    r->gr = w[W_GR];

    lcem_vec_copy(r->zb, z, n);
    if ((status = bk_start(p, r->zb, &r->fb, r->gb, &r->nev, err)) != 0) return status;
    r->gnb = bk_gnorm(p, r->gb);
    if ((status = bk_report_start(p, r->nev, r->fb, r->gb, r->zb)) != 0) return status;
    double mbar = 0.0;
    if (p->mass_lumped)
        for (int64_t k = 0; k < n; k++) mbar += p->mass_lumped[k] / (double)n;
    for (int64_t k = 0; k < n; k++)
        r->D[k] = o->mass_metric && p->mass_lumped ? sqrt(mbar / p->mass_lumped[k]) : 1.0;
    if ((status = bk_stiff_init(st, p, p->hess_pattern && p->hessian, &r->nev, nh, err)) != 0) return status;
    return bk_fnoise(p, r->zb, r->fb, &r->nev, &r->fnoise, err);
}

/* One NLopt run from y with NLopt's own tests as good as off (the host's
 * rule decides): Luksan's code replaces a zero ftol_rel by 1e-14 and a
 * zero xtol_rel by 1e-16, which stops it long before a tight gtol;
 * DBL_MIN leaves only "f (x) exactly unchanged over two iterations".  The
 * evaluation and time limits left over go to NLopt as its own.  Returns 0
 * (NLopt's result in *nr) or a negative error. */
static int lb_nlopt(lb_run *r, const lb_opts *o, double *y, double t0, nlopt_result *nr, lcem_error *err)
{
    const lcem_problem *p = r->p;
    r->opt = nlopt_create(NLOPT_LD_LBFGS, (unsigned)p->n);
    if (!r->opt) return lcem_error_set(err, LCEM_ERR_NOMEM, "lbfgs: nlopt_create failed");
    int ok = nlopt_set_min_objective(r->opt, lb_objective, r) > 0 &&
             nlopt_set_vector_storage(r->opt, (unsigned)o->memory) > 0;
    ok = ok && nlopt_set_ftol_rel(r->opt, DBL_MIN) > 0 && nlopt_set_xtol_rel(r->opt, DBL_MIN) > 0;
    if (ok && p->max_evals > 0)
        ok = nlopt_set_maxeval(r->opt, (int)fmin(fmax((double)(p->max_evals - r->nev), 1.0), 2e9)) > 0;
    if (ok && p->max_time > 0.0)
        ok = nlopt_set_maxtime(r->opt, fmax(p->max_time - (lcem_clock_now() - t0), 1e-3)) > 0;
    int status = 0;
    if (!ok) {
        status = lcem_error_set(err, LCEM_FAIL_BACKEND, "lbfgs: setting NLopt options failed: %s",
                                nlopt_get_errmsg(r->opt) ? nlopt_get_errmsg(r->opt) : "?");
    } else {
        double minf;
        *nr = nlopt_optimize(r->opt, y, &minf);
    }
    nlopt_destroy(r->opt);
    r->opt = NULL;
    return status;
}

/* NLopt runs from the best point, restarted while NLopt stops on its own
 * tests before the host's rule holds and the last run made progress.
 * Returns 0 (NLopt's last result in *nr, *capped if its scaling was
 * capped), the host's stop reason or a negative error. */
static int lb_runs(lb_run *r, const lb_opts *o, double **w, bk_stiff *st, double t0, nlopt_result *nr,
                   int *capped, lcem_solver_result *res, lcem_error *err)
{
    const lcem_problem *p = r->p;
    int64_t n = p->n;
    double *y = w[W_Y];
    int status;
    for (int run = 0; run <= o->restarts; run++) {
        double f_before = r->fb, gn_before = r->gnb;
        if ((status = lb_scale(r, st, w[W_DIR], w[W_KD], w[W_INV], capped, err)) != 0) return status;
        lcem_vec_copy(r->zr, r->zb, n);
        lcem_vec_copy(r->gr, r->gb, n);
        for (int64_t k = 0; k < n; k++) y[k] = r->zb[k] / (r->c * r->D[k]);
        if ((status = lb_nlopt(r, o, y, t0, nr, err)) != 0) return status;
        if (r->failed < 0) return r->failed; /* the host's error, err filled by it */
        if (r->stop) {
            bk_message(res, "lbfgs: %s (NLopt run %d: forced stop)", lcem_solver_status_name(r->stop), run + 1);
            return r->stop;
        }
        nlopt_result q = *nr;
        int own_stop = q == NLOPT_SUCCESS || q == NLOPT_FTOL_REACHED || q == NLOPT_XTOL_REACHED ||
                       q == NLOPT_STOPVAL_REACHED || q == NLOPT_FAILURE || q == NLOPT_ROUNDOFF_LIMITED;
        if (!own_stop || !(r->fb < f_before || r->gnb < gn_before) || run == o->restarts) break;
        /* progress hidden in the rounding of the energy: go on with the
         * surrogate objective */
        if (!r->sur && f_before - r->fb <= 1e3 * fmax(8.0 * DBL_EPSILON * fabs(f_before), r->fnoise)) r->sur = 1;
        char msg[300];
        snprintf(msg, sizeof msg,
                 "lbfgs: NLopt stopped (%s) before the host's rule (gnorm %.3e, %ld evaluations so far); "
                 "restart %d from the best point%s",
                 nlopt_name(q), r->gnb, r->nev, run + 1, r->sur ? " (energy differences by the trapezoidal rule)" : "");
        bk_log(p, 0, msg);
    }
    return 0;
}

/* The status and message of NLopt's last result (docs/backends.md has the
 * table). */
static int lb_verdict(const lb_run *r, const lb_opts *o, nlopt_result nr, int capped, lcem_solver_result *res,
                      lcem_error *err)
{
    const lcem_problem *p = r->p;
    double gn = r->gnb;
    const char *host = gn <= p->gtol ? "the host's rule holds" : "the host's rule does NOT hold yet";
    switch (nr) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
        bk_message(res, "lbfgs: NLopt %s (its gradient test%s); %s: gnorm = %.3e, gtol = %.3e",
                   nlopt_name(nr), capped ? ", scaling capped" : "", host, gn, p->gtol);
        return LCEM_CONVERGED_GRAD;
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED:
        bk_message(res, "lbfgs: NLopt %s; %s: gnorm = %.3e, gtol = %.3e", nlopt_name(nr), host, gn,
                   p->gtol);
        return LCEM_CONVERGED_ENERGY;
    case NLOPT_MAXEVAL_REACHED:
        bk_message(res, "lbfgs: evaluation limit (%ld evaluations)", r->nev);
        return LCEM_STOP_MAXEVAL;
    case NLOPT_MAXTIME_REACHED:
        bk_message(res, "lbfgs: time limit (%.3g s)", p->max_time);
        return LCEM_STOP_TIME;
    case NLOPT_FAILURE:
    case NLOPT_ROUNDOFF_LIMITED:
        bk_message(res, "lbfgs: stalled (NLopt: %s; line search made no progress), gnorm = %.3e, "
                        "best point kept", nlopt_name(nr), gn);
        return lcem_error_set(err, LCEM_FAIL_STALLED, "%s", res->message);
    case NLOPT_OUT_OF_MEMORY:
        return lcem_error_set(err, LCEM_ERR_NOMEM, "lbfgs: NLopt ran out of memory (n = %lld, memory = %d)",
                              (long long)p->n, o->memory);
    case NLOPT_FORCED_STOP: /* only we force stops, and those returned above */
    case NLOPT_INVALID_ARGS:
    default:
        return lcem_error_set(err, LCEM_FAIL_BACKEND, "lbfgs: NLopt returned %d (%s)", (int)nr,
                              nlopt_name(nr));
    }
}

static int lb_minimize(void *state, const lcem_problem *p, double *z, lcem_solver_result *res,
                       lcem_error *err)
{
    int status = bk_begin(p, res, "lbfgs", err);
    if (status) return status;
    const lb_opts *o = state;
    double *w[W_COUNT] = {0};
    bk_stiff st = {0};
    lb_run r = {.p = p, .err = err, .fb = INFINITY};
    long nh = 0;
    double t0 = lcem_clock_now();
    nlopt_result nr = NLOPT_FAILURE;
    int capped = 0;
    status = lb_setup(&r, o, w, z, &st, &nh, err);
    if (status == 0) status = lb_runs(&r, o, w, &st, t0, &nr, &capped, res, err);
    if (status == 0) status = lb_verdict(&r, o, nr, capped, res, err);
    if (r.zb && r.fb < INFINITY) lcem_vec_copy(z, r.zb, p->n);
    bk_result_set(res, status, r.iter, r.nev, nh, r.fb);
    bk_finish_message(res, "lbfgs", status, r.iter, err);
    bk_stiff_free(&st);
    bk_free_all(w, W_COUNT);
    return status;
}

static const lcem_solver_ops lb_ops = {
    .abi_version = LCEM_SOLVER_ABI_VERSION,
    .struct_size = sizeof(lcem_solver_ops),
    .name = "lbfgs",
    .summary = "limited-memory BFGS (NLopt NLOPT_LD_LBFGS) in the mass metric, scaled so that "
               "the host's stopping rule decides",
    .params = lb_params,
    .n_params = P_COUNT,
    .requires = 0,
    .create = lb_create,
    .destroy = lb_destroy,
    .minimize = lb_minimize,
};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_SOLVER, LCEM_SOLVER_ABI_VERSION, &lb_ops)
