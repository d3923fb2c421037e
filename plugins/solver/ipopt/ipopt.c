/*
 * plugins/solver/ipopt/ipopt.c - the interior-point solver Ipopt (C
 * interface, IpStdCInterface.h) on the FULL-space problem
 *
 *     minimise Pi(x) over x (n_full numbers)  subject to  g(x) = A x - b = 0,
 *
 * with prob->eval_full, the exact Hessian prob->hessian_full (upper CSC,
 * handed to Ipopt as lower-triangle triplets by transposition; the
 * constraints are linear, so the Hessian of the Lagrangian is obj_factor
 * times that of Pi) or Ipopt's limited-memory quasi-Newton approximation,
 * and the constant Jacobian A (CSR).  There are no bounds, so the barrier
 * plays no role: Ipopt runs as an SQP method with filter line search and
 * inertia correction.
 *
 * Monitor: an intermediate callback reports every new iterate as z =
 * restrict_to(x) with the reduced energy and gradient evaluated by the
 * problem (one extra evaluation per iteration), and stops Ipopt when
 * report() returns a stop.  An inadmissible trial point (+inf) makes eval_f
 * return FALSE, so Ipopt cuts its step.  Ipopt's own termination is set
 * from prob->gtol (see docs/backends.md) and no options file is read.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "IpStdCInterface.h"
#include "lcem/plugin.h"
#include "lcem/solver.h"
#include "lcem_clock.h"
#include "lcem_status.h"
#include "lcem_vec.h"
#include "bk_problem.h"
#include "bk_result.h"

enum { P_HESSIAN, P_MEMORY, P_PRINT_LEVEL, P_COUNT };

static const lcem_param_spec ip_params[P_COUNT] = {
    [P_HESSIAN] = {"hessian", LCEM_PARAM_ENUM, "1", 0, 0, 0, "exact|limited-memory", {0, 0}, 0,
                   "Hessian of the Lagrangian: exact (prob->hessian_full, Ipopt's inertia "
                   "correction handles indefiniteness) or Ipopt's limited-memory BFGS"},
    [P_MEMORY] = {"memory", LCEM_PARAM_INT, "1", 6, 1, 1000, NULL, {0, 0}, 0,
                  "stored correction pairs of the limited-memory approximation "
                  "(limited_memory_max_history; hessian = limited-memory only)"},
    [P_PRINT_LEVEL] = {"print_level", LCEM_PARAM_INT, "1", 0, 0, 12, NULL, {0, 0}, 0,
                       "Ipopt's own console output (print_level; 0 = silent, 5 = Ipopt's usual "
                       "iteration table)"},
};

typedef struct ip_opts {
    int exact, memory, print_level;
} ip_opts;

static int ip_create(void **state, const lcem_param_value *v, lcem_error *err)
{
    ip_opts *o = calloc(1, sizeof *o);
    if (!o) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for ipopt options");
    o->exact = (int)v[P_HESSIAN].i == 0;
    o->memory = (int)v[P_MEMORY].i;
    o->print_level = (int)v[P_PRINT_LEVEL].i;
    *state = o;
    return 0;
}

static void ip_destroy(void *state) { free(state); }

typedef struct ip_ctx {
    const lcem_problem *p;
    lcem_error *err;
    int nf, m;
    double *xc, fc, *gc; /* cache of eval_full at xc */
    int have_c;
    double *xg; /* last x whose gradient Ipopt asked for: the current iterate */
    int have_g;
    double *xr; /* last reported iterate */
    double *z, *gz, *zr, *zb;
    double fr, fb, gnb;
    double *hval;
    long nev, nh, iter;
    int stop, failed;
    double t0; /* s, IpoptSolve's start (the wall-time limit's backstop) */
} ip_ctx;


/* f and g at x, cached (Ipopt asks for f and grad f at the same points). */
static int ip_ensure(ip_ctx *c, const double *x)
{
    if (c->failed) return -1;
    if (c->have_c && memcmp(x, c->xc, sizeof(double) * (size_t)c->nf) == 0) return 0;
    memcpy(c->xc, x, sizeof(double) * (size_t)c->nf);
    c->have_c = 0;
    int rc = c->p->eval_full(c->p->ctx, x, &c->fc, c->gc, c->err);
    c->nev++;
    if (rc < 0) {
        c->failed = rc;
        return -1;
    }
    if (isnan(c->fc) || c->fc == -INFINITY || (c->fc < INFINITY && !lcem_vec_finite(c->gc, c->nf)))
        c->fc = INFINITY;
    c->have_c = 1;
    return 0;
}

static Bool ip_eval_f(Index n, Number *x, Bool new_x, Number *obj, UserDataPtr ud)
{
    ip_ctx *c = ud;
    (void)n;
    (void)new_x;
    if (ip_ensure(c, x) != 0 || !(c->fc < INFINITY)) return FALSE; /* Ipopt cuts the step */
    *obj = c->fc;
    return TRUE;
}

static Bool ip_eval_grad_f(Index n, Number *x, Bool new_x, Number *grad, UserDataPtr ud)
{
    ip_ctx *c = ud;
    (void)new_x;
    if (ip_ensure(c, x) != 0 || !(c->fc < INFINITY)) return FALSE;
    memcpy(grad, c->gc, sizeof(double) * (size_t)n);
    memcpy(c->xg, x, sizeof(double) * (size_t)n);
    c->have_g = 1;
    return TRUE;
}

static Bool ip_eval_g(Index n, Number *x, Bool new_x, Index m, Number *g, UserDataPtr ud)
{
    ip_ctx *c = ud;
    const lcem_problem *p = c->p;
    (void)n;
    (void)new_x;
    for (Index r = 0; r < m; r++) {
        double s = -p->b[r];
        for (int q = p->A_rowptr[r]; q < p->A_rowptr[r + 1]; q++) s += p->A_val[q] * x[p->A_colind[q]];
        g[r] = s;
    }
    return TRUE;
}

static Bool ip_eval_jac_g(Index n, Number *x, Bool new_x, Index m, Index nele, Index *iRow,
                          Index *jCol, Number *values, UserDataPtr ud)
{
    ip_ctx *c = ud;
    const lcem_problem *p = c->p;
    (void)n;
    (void)x;
    (void)new_x;
    (void)nele;
    if (!values) {
        for (Index r = 0; r < m; r++)
            for (int q = p->A_rowptr[r]; q < p->A_rowptr[r + 1]; q++) {
                iRow[q] = r;
                jCol[q] = p->A_colind[q];
            }
    } else {
        memcpy(values, p->A_val, sizeof(double) * (size_t)p->A_rowptr[m]);
    }
    return TRUE;
}

static Bool ip_eval_h(Index n, Number *x, Bool new_x, Number obj_factor, Index m, Number *lambda,
                      Bool new_lambda, Index nele, Index *iRow, Index *jCol, Number *values,
                      UserDataPtr ud)
{
    ip_ctx *c = ud;
    const lcem_csc *H = c->p->hess_full_pattern;
    (void)n;
    (void)new_x;
    (void)m;
    (void)lambda; /* linear constraints: no curvature */
    (void)new_lambda;
    if (!values) {
        /* upper CSC entry (i, j), i <= j, is the lower triplet (j, i) */
        for (int j = 0; j < H->ncol; j++)
            for (int q = H->colptr[j]; q < H->colptr[j + 1]; q++) {
                iRow[q] = j;
                jCol[q] = H->rowind[q];
            }
        return TRUE;
    }
    if (c->failed) return FALSE;
    int rc = c->p->hessian_full(c->p->ctx, x, c->hval, 0u, c->err);
    c->nh++;
    if (rc < 0) {
        c->failed = rc;
        return FALSE;
    }
    for (Index q = 0; q < nele; q++) {
        if (!isfinite(c->hval[q])) return FALSE;
        values[q] = obj_factor * c->hval[q];
    }
    return TRUE;
}

/* "better" for the returned point: lower energy, or within the energy's
 * rounding a lower gradient norm. */
static int ip_better(double f, double gn, double fb, double gnb)
{
    double noise = 8.0 * DBL_EPSILON * fabs(fb);
    return f < fb - noise || (f <= fb + noise && gn < gnb);
}

static Bool ip_intermediate(Index alg_mod, Index iter, Number obj, Number inf_pr, Number inf_du,
                            Number mu, Number d_norm, Number reg, Number alpha_du, Number alpha_pr,
                            Index ls_trials, UserDataPtr ud)
{
    ip_ctx *c = ud;
    const lcem_problem *p = c->p;
    (void)alg_mod;
    (void)obj;
    (void)inf_pr;
    (void)inf_du;
    (void)mu;
    (void)d_norm;
    (void)reg;
    (void)alpha_du;
    (void)alpha_pr;
    (void)ls_trials;
    if (c->failed) return FALSE;
    if (iter > c->iter) c->iter = iter;
    /* the iterate is the point of the last gradient evaluation; report it
     * once (restoration phases keep it).  report() applies max_time to a
     * new iterate; while the iterate stays, the wall clock is checked here */
    if (!c->have_g || memcmp(c->xg, c->xr, sizeof(double) * (size_t)c->nf) == 0) {
        if (p->max_time > 0 && lcem_clock_now() - c->t0 >= p->max_time) {
            c->stop = LCEM_STOP_TIME;
            return FALSE;
        }
        return TRUE;
    }
    memcpy(c->xr, c->xg, sizeof(double) * (size_t)c->nf);
    p->restrict_to(p->ctx, c->xg, c->z);
    double f;
    int rc = bk_eval(p, c->z, &f, c->gz, &c->nev, c->err);
    if (rc < 0) {
        c->failed = rc;
        return FALSE;
    }
    if (!(f < INFINITY)) return TRUE;
    double step = 0.0;
    for (int64_t k = 0; k < p->n; k++) step += (c->z[k] - c->zr[k]) * (c->z[k] - c->zr[k]);
    lcem_vec_copy(c->zr, c->z, p->n);
    c->fr = f;
    double gn = bk_gnorm(p, c->gz);
    if (ip_better(f, gn, c->fb, c->gnb)) {
        c->fb = f;
        c->gnb = gn;
        lcem_vec_copy(c->zb, c->z, p->n);
    }
    int s = bk_report(p, iter, c->nev, f, c->gz, sqrt(step), c->z);
    if (s > 0) {
        c->stop = s;
        return FALSE;
    }
    return TRUE;
}

static const char *ip_status_name(enum ApplicationReturnStatus s)
{
    switch (s) {
    case Solve_Succeeded: return "Solve_Succeeded";
    case Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Diverging_Iterates: return "Diverging_Iterates";
    case User_Requested_Stop: return "User_Requested_Stop";
    case Feasible_Point_Found: return "Feasible_Point_Found";
    case Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Restoration_Failed: return "Restoration_Failed";
    case Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Invalid_Option: return "Invalid_Option";
    case Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Unrecoverable_Exception: return "Unrecoverable_Exception";
    case NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Insufficient_Memory: return "Insufficient_Memory";
    case Internal_Error: return "Internal_Error";
    default: return "unknown ApplicationReturnStatus";
    }
}

static int ip_str(IpoptProblem nlp, const char *key, const char *val, int *ok)
{
    if (*ok && !AddIpoptStrOption(nlp, (char *)key, (char *)val)) *ok = 0;
    return *ok;
}

static int ip_num(IpoptProblem nlp, const char *key, double val, int *ok)
{
    if (*ok && !AddIpoptNumOption(nlp, (char *)key, val)) *ok = 0;
    return *ok;
}

static int ip_int(IpoptProblem nlp, const char *key, int val, int *ok)
{
    if (*ok && !AddIpoptIntOption(nlp, (char *)key, val)) *ok = 0;
    return *ok;
}

static int ip_minimize(void *state, const lcem_problem *p, double *z, lcem_solver_result *res,
                       lcem_error *err)
{
    const ip_opts *o = state;
    int64_t n = p->n;
    ip_ctx c = {0};
    double *x = NULL, *xl = NULL, *xu = NULL, *gl = NULL, *mult = NULL, *ones = NULL;
    IpoptProblem nlp = NULL;
    int status = 0;
    const char *why = "";

    bk_res_init(res);
    c.p = p;
    c.err = err;
    c.fb = INFINITY;
    c.gnb = INFINITY;
    if (!p->eval_full || !p->expand || !p->restrict_to) {
        status = lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                "the 'ipopt' backend needs the full-space view (eval_full, "
                                "expand, restrict_to)");
        goto out;
    }
    if (o->exact && (!p->hess_full_pattern || !p->hessian_full)) {
        status = lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                "the 'ipopt' backend with hessian = 'exact' needs Hessians; some "
                                "energy term provides none (use hessian = 'limited-memory')");
        goto out;
    }
    if (p->n_full > 0x7fffffff || p->m > 0x7fffffff ||
        (p->m > 0 && p->A_rowptr[p->m] < 0) ||
        (o->exact && p->hess_full_pattern->colptr[p->hess_full_pattern->ncol] < 0)) {
        status = lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "ipopt: problem too large for Ipopt's int indices");
        goto out;
    }
    c.nf = (int)p->n_full;
    c.m = (int)p->m;
    int nf = c.nf, m = c.m, nnzh = o->exact ? p->hess_full_pattern->colptr[nf] : 0;
    if (o->exact && (p->hess_full_pattern->ncol != nf || !p->hess_full_pattern->upper)) {
        status = lcem_error_set(err, LCEM_ERR_INVALID, "ipopt: full Hessian pattern is %d x %d "
                                "(upper = %d), expected %d x %d upper", p->hess_full_pattern->nrow,
                                p->hess_full_pattern->ncol, p->hess_full_pattern->upper, nf, nf);
        goto out;
    }
    c.xc = bk_alloc(nf);
    c.gc = bk_alloc(nf);
    c.xg = bk_alloc(nf);
    c.xr = bk_alloc(nf);
    c.z = bk_alloc(n);
    c.gz = bk_alloc(n);
    c.zr = bk_alloc(n);
    c.zb = bk_alloc(n);
    c.hval = bk_alloc(nnzh);
    x = bk_alloc(nf);
    xl = bk_alloc(nf);
    xu = bk_alloc(nf);
    gl = bk_alloc(m);
    mult = bk_alloc(m);
    ones = bk_alloc(n);
    if (!c.xc || !c.gc || !c.xg || !c.xr || !c.z || !c.gz || !c.zr || !c.zb || !c.hval || !x ||
        !xl || !xu || !gl || !mult || !ones) {
        status = lcem_error_set(err, LCEM_ERR_NOMEM, "ipopt: out of memory (n_full = %d)", nf);
        goto out;
    }

    /* the start, reported as iteration 0 */
    double f0;
    lcem_vec_copy(c.zr, z, n);
    if ((status = bk_start(p, c.zr, &f0, c.gz, &c.nev, err)) != 0) goto out;
    c.fr = c.fb = f0;
    c.gnb = bk_gnorm(p, c.gz);
    lcem_vec_copy(c.zb, z, n);
    p->expand(p->ctx, z, x);
    memcpy(c.xr, x, sizeof(double) * (size_t)nf);
    if ((status = bk_report(p, 0, c.nev, f0, c.gz, 0.0, z)) != 0 || n == 0) {
        if (!status) status = LCEM_CONVERGED_GRAD;
        goto out;
    }

    for (int i = 0; i < nf; i++) {
        xl[i] = -2e19; /* beyond nlp_lower/upper_bound_inf = -/+1e19: no bounds */
        xu[i] = 2e19;
    }
    /* g(x) = A x - b, both bounds 0 (gl is zero-initialised) */
    nlp = CreateIpoptProblem(nf, xl, xu, m, gl, gl, m > 0 ? p->A_rowptr[m] : 0, nnzh, 0, ip_eval_f,
                             ip_eval_g, ip_eval_grad_f, ip_eval_jac_g, ip_eval_h);
    if (!nlp) {
        status = lcem_error_set(err, LCEM_FAIL_BACKEND, "ipopt: CreateIpoptProblem failed");
        goto out;
    }

    /* Termination from the host's gtol.  gnorm(g) <= gnorm(1) max|g_k| for
     * the reduced gradient, and Ipopt's dual infeasibility max|grad f +
     * A^T lambda| is that max norm on the free coordinates, so
     * dual_inf_tol = gtol / gnorm(1) makes Ipopt's own success imply the
     * host's rule (it normally stops Ipopt first).  The objective is scaled
     * by 1/max|g(x0)| (nlp_scaling_method none), so tol is that bound in
     * Ipopt's scaled units. */
    for (int64_t k = 0; k < n; k++) ones[k] = 1.0;
    double K = bk_gnorm(p, ones), gmax = lcem_vec_norm_inf(c.gz, n);
    double sf = fmin(fmax(1.0 / fmax(gmax, DBL_MIN), 1e-20), 1e20);
    double lscale = bk_length_scale(p, z);
    int ok = 1;
    ip_str(nlp, "option_file_name", "", &ok); /* no ipopt.opt, whatever the cwd */
    if (!ok) {
        status = lcem_error_set(err, LCEM_FAIL_BACKEND, "ipopt: this Ipopt has no option "
                                "'option_file_name'; refusing to run with a possible ipopt.opt");
        goto out;
    }
    ip_str(nlp, "sb", "yes", &ok); /* no banner */
    ip_int(nlp, "print_level", o->print_level, &ok);
    ip_str(nlp, "hessian_approximation", o->exact ? "exact" : "limited-memory", &ok);
    if (!o->exact) {
        ip_int(nlp, "limited_memory_max_history", o->memory, &ok);
        /* scalar2 (the Barzilai-Borwein-like s.y / y.y scaling of the
         * initial matrix) instead of Ipopt's default scalar1: on the Down-Up
         * sheet (20 x 8) scalar1 ends in Restoration_Failed at gnorm 2e-4,
         * scalar2 gets to 7e-8 before the energy's rounding stops the filter
         * line search (at 40 x 16 it is still slow: 1762 iterations, gnorm
         * 3e-6 after 120 s; use hessian = exact there) */
        ip_str(nlp, "limited_memory_initialization", "scalar2", &ok);
    }
    ip_str(nlp, "jac_c_constant", "yes", &ok);
    ip_str(nlp, "jac_d_constant", "yes", &ok);
    ip_str(nlp, "nlp_scaling_method", "none", &ok);
    ip_num(nlp, "obj_scaling_factor", sf, &ok);
    if (p->gtol > 0.0 && K > 0.0) {
        double dual = p->gtol / K;
        ip_num(nlp, "tol", fmax(sf * dual, 1e-300), &ok);
        ip_num(nlp, "dual_inf_tol", dual, &ok);
        ip_num(nlp, "acceptable_tol", fmax(1e2 * sf * dual, 1e-300), &ok);
        ip_num(nlp, "acceptable_dual_inf_tol", 1e2 * dual, &ok);
    }
    ip_num(nlp, "constr_viol_tol", 1e-10 * lscale, &ok);
    ip_num(nlp, "acceptable_constr_viol_tol", 1e-8 * lscale, &ok);
    int max_iter = p->max_iter > 0 && p->max_iter < 2000000000L ? (int)p->max_iter : 2000000000;
    ip_int(nlp, "max_iter", max_iter, &ok);
    /* max_time is a wall-time limit, applied by report() and ip_intermediate:
     * Ipopt 3.11 (Debian 12) has only max_cpu_time, which counts every
     * assembly thread and stopped 2-thread runs at 0.8 of the limit */
    if (!ok) {
        status = lcem_error_set(err, LCEM_FAIL_BACKEND, "ipopt: setting an Ipopt option failed");
        goto out;
    }
    SetIntermediateCallback(nlp, ip_intermediate);
    c.t0 = lcem_clock_now();

    double obj = NAN;
    enum ApplicationReturnStatus st = IpoptSolve(nlp, x, NULL, &obj, mult, NULL, NULL, &c);
    if (c.failed < 0) {
        status = c.failed; /* the host's error, err filled by it */
        goto out;
    }

    /* Ipopt's final point against the best reported one */
    double ff = INFINITY, gnf = INFINITY;
    int final_ok = st != Invalid_Problem_Definition && st != Invalid_Option &&
                   st != Not_Enough_Degrees_Of_Freedom && st > Unrecoverable_Exception &&
                   lcem_vec_finite(x, nf);
    if (final_ok) {
        p->restrict_to(p->ctx, x, c.z);
        int rc = bk_eval(p, c.z, &ff, c.gz, &c.nev, err);
        if (rc < 0) {
            status = rc;
            goto out;
        }
        if (ff < INFINITY) gnf = bk_gnorm(p, c.gz);
    }
    int host_ok = fmin(gnf, c.gnb) <= p->gtol;
    switch (st) {
    case Solve_Succeeded:
        status = LCEM_CONVERGED_GRAD;
        why = host_ok ? "" : " (the host's rule does NOT hold yet)";
        break;
    case Solved_To_Acceptable_Level:
    case Search_Direction_Becomes_Too_Small:
        status = host_ok ? LCEM_CONVERGED_GRAD : LCEM_FAIL_STALLED;
        why = host_ok ? "" : ": no further progress, best point kept";
        break;
    case User_Requested_Stop:
        status = c.stop > 0 ? c.stop : LCEM_FAIL_BACKEND;
        break;
    case Maximum_Iterations_Exceeded: status = LCEM_STOP_MAXITER; break;
    case Maximum_CpuTime_Exceeded: status = LCEM_STOP_TIME; break;
    case Restoration_Failed:
        status = LCEM_FAIL_STALLED;
        why = ": restoration failed, best point kept";
        break;
    case Error_In_Step_Computation: status = LCEM_FAIL_LINALG; break;
    case Invalid_Number_Detected: status = LCEM_FAIL_NONFINITE; break;
    case Insufficient_Memory: status = LCEM_ERR_NOMEM; break;
    case Infeasible_Problem_Detected:
        status = LCEM_FAIL_BACKEND;
        why = ": the constraints A x = b are inconsistent";
        break;
    case Not_Enough_Degrees_Of_Freedom:
        status = LCEM_FAIL_BACKEND;
        why = ": more constraints than variables";
        break;
    case Diverging_Iterates:
    case Feasible_Point_Found:
    case Invalid_Problem_Definition:
    case Invalid_Option:
    case Unrecoverable_Exception:
    case NonIpopt_Exception_Thrown:
    case Internal_Error:
    default: status = LCEM_FAIL_BACKEND; break;
    }
    /* the returned point: what the host accepted when it stopped on
     * convergence; else Ipopt's final point unless a reported one is better */
    int use_final;
    if (status == LCEM_CONVERGED_GRAD && c.stop == 0 && final_ok && ff < INFINITY) use_final = 1;
    else if (c.stop == LCEM_CONVERGED_GRAD || c.stop == LCEM_CONVERGED_ENERGY)
        use_final = final_ok && memcmp(x, c.xr, sizeof(double) * (size_t)nf) == 0;
    else use_final = final_ok && ff < INFINITY && !ip_better(c.fb, c.gnb, ff, gnf);
    if (use_final) {
        lcem_vec_copy(c.zb, c.z, n);
        c.fb = ff;
        if (res->multipliers) { /* Ipopt's: grad f + A^T lambda = 0 */
            memcpy(res->multipliers, mult, sizeof(double) * (size_t)m);
            res->have_multipliers = 1;
        }
    } else if (c.stop == LCEM_CONVERGED_GRAD || c.stop == LCEM_CONVERGED_ENERGY) {
        lcem_vec_copy(c.zb, c.zr, n);
        c.fb = c.fr;
    }
    /* feasibility of Ipopt's own final x (the returned z is feasible by
     * construction: expand(z) satisfies A x = b exactly) */
    double viol = 0.0;
    if (lcem_vec_finite(x, nf))
        for (int r = 0; r < m; r++) {
            double sres = -p->b[r];
            for (int q = p->A_rowptr[r]; q < p->A_rowptr[r + 1]; q++) sres += p->A_val[q] * x[p->A_colind[q]];
            viol = fmax(viol, fabs(sres));
        }
    else
        viol = INFINITY;
    bk_message(res, "ipopt: %s after %ld iterations (Ipopt: %s%s; final |Ax - b|_inf = %.1e m)",
               lcem_solver_status_name(status), c.iter, ip_status_name(st), why, viol);
    if (status < 0) lcem_error_set(err, status, "%s", res->message);

out:
    if (c.zb && c.fb < INFINITY) lcem_vec_copy(z, c.zb, n);
    res->status = status;
    res->iterations = c.iter;
    res->evaluations = c.nev;
    res->hessians = c.nh;
    res->f = c.fb;
    bk_finish_message(res, "ipopt", status, c.iter, err);
    if (nlp) FreeIpoptProblem(nlp);
    free(c.xc);
    free(c.gc);
    free(c.xg);
    free(c.xr);
    free(c.z);
    free(c.gz);
    free(c.zr);
    free(c.zb);
    free(c.hval);
    free(x);
    free(xl);
    free(xu);
    free(gl);
    free(mult);
    free(ones);
    return status;
}

static const lcem_solver_ops ip_ops = {
    .abi_version = LCEM_SOLVER_ABI_VERSION,
    .struct_size = sizeof(lcem_solver_ops),
    .name = "ipopt",
    .summary = "Ipopt interior point on the full space with the equality constraints A x = b "
               "(exact or limited-memory Hessian)",
    .params = ip_params,
    .n_params = P_COUNT,
    /* NEEDS_HESSIAN for the default hessian = exact: requires cannot depend
     * on parameters (with limited-memory the Hessian is simply unused) */
    .requires = LCEM_SOLVER_FULL_SPACE | LCEM_SOLVER_NEEDS_HESSIAN,
    .create = ip_create,
    .destroy = ip_destroy,
    .minimize = ip_minimize,
};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_SOLVER, LCEM_SOLVER_ABI_VERSION, &ip_ops)
