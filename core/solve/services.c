/*
 * core/solve/services.c - the lcem_problem table a backend sees (the ABI of
 * lcem/solver.h), over the problem object.  Every service is a thin
 * translation: the energy, the patterns and the constraints are the
 * problem's; counting, caching for the history and the report are the
 * run's (see run.h).
 */
#include "solve/run.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void svc_expand(void *ctx, const double *z, double *x) { lcem_prob_expand(((lcem_run *)ctx)->p, z, x); }
static void svc_restrict(void *ctx, const double *x, double *z) { lcem_prob_restrict(((lcem_run *)ctx)->p, x, z); }

static int svc_eval(void *ctx, const double *z, double *f, double *g, lcem_error *err)
{
    lcem_run *r = ctx;
    lcem_prob_eval e = {.want = g ? LCEM_WANT_GRAD : 0u, .grad = g};
    int rc = lcem_prob_eval_free(r->p, z, &e, err);
    r->evals++;
    if (rc) return rc;
    *f = e.total;
    if (!e.admissible) r->inadmissible++;
    /* the per-term energies of this z, for the history row of its report */
    memcpy(r->zc, z, sizeof(double) * (size_t)r->abi.n);
    memcpy(r->cache, e.term, sizeof r->cache);
    r->cache_ok = 1;
    return LCEM_OK;
}

static int svc_eval_full(void *ctx, const double *x, double *f, double *g, lcem_error *err)
{
    lcem_run *r = ctx;
    lcem_prob_eval e = {.want = g ? LCEM_WANT_GRAD : 0u, .grad = g};
    r->evals++;
    int rc = lcem_prob_eval_full(r->p, x, &e, err);
    if (rc) return rc;
    *f = e.total;
    if (!e.admissible) r->inadmissible++;
    return LCEM_OK;
}

/* The Hessian at x (full) or z (free variables) into val. */
static int hessian(lcem_run *r, int full, const double *v, double *val, unsigned flags, lcem_error *err)
{
    lcem_prob_eval e = {.want = LCEM_WANT_HESS, .hflags = flags, .hess = val};
    r->hessians++;
    int rc = full ? lcem_prob_eval_full(r->p, v, &e, err) : lcem_prob_eval_free(r->p, v, &e, err);
    if (rc || e.admissible) return rc;
    return lcem_error_set(err, LCEM_ERR_NUMERIC, "Hessian requested at an inadmissible configuration (element %lld inverted)",
                          (long long)e.bad_element);
}

static int svc_hessian_full(void *ctx, const double *x, double *val, unsigned flags, lcem_error *err)
{
    return hessian(ctx, 1, x, val, flags, err);
}

static int svc_hessian(void *ctx, const double *z, double *val, unsigned flags, lcem_error *err)
{
    return hessian(ctx, 0, z, val, flags, err);
}

static double svc_gnorm(void *ctx, const double *g) { return lcem_prob_gnorm(((lcem_run *)ctx)->p, g); }

static void svc_log(void *ctx, int level, const char *msg) { lcem_monitor_log(&((lcem_run *)ctx)->mon, level, msg); }

static int svc_report(void *ctx, const lcem_iterate *it, const double *z)
{
    lcem_run *r = ctx;
    lcem_error err;
    double gn;
    if (it->g) {
        gn = svc_gnorm(r, it->g);
    } else {
        double f;
        if (svc_eval(r, z, &f, r->gz, &err) < 0) return LCEM_FAIL_NONFINITE;
        gn = svc_gnorm(r, r->gz);
    }
    if (!r->cache_ok || memcmp(r->zc, z, sizeof(double) * (size_t)r->abi.n) != 0) {
        double f;
        svc_eval(r, z, &f, NULL, &err);
    }
    return lcem_monitor_report(&r->mon, it, gn, r->cache, z);
}

int lcem_run_services(lcem_run *r, const lcem_solver_ops *b, lcem_error *err)
{
    lcem_prob *p = r->p;
    const lcem_dofmap *map = lcem_prob_dofmap(p);
    int rc = LCEM_OK;
    /* the patterns a backend may use: those it needs, and those built
     * already (an earlier stage's, a stability analysis') */
    if (b->requires & (LCEM_SOLVER_NEEDS_HESSIAN | LCEM_SOLVER_USES_MASS)) rc = lcem_prob_hessian_pattern(p, 1, &r->hr, err);
    if (!rc && (b->requires & LCEM_SOLVER_FULL_SPACE)) rc = lcem_prob_hessian_pattern(p, 0, &r->hf, err);
    if (!rc && lcem_prob_hessian_built(p, 1)) rc = lcem_prob_hessian_pattern(p, 1, &r->hr, err);
    if (!rc && lcem_prob_hessian_built(p, 0)) rc = lcem_prob_hessian_pattern(p, 0, &r->hf, err);
    const double *mass = NULL;
    if (!rc && (b->requires & LCEM_SOLVER_USES_MASS)) rc = lcem_prob_mass_consistent(p, &mass, err);
    if (rc) return rc;
    const int want_hess = lcem_prob_has_hessian(p);
    r->abi = (lcem_problem){
        .struct_size = sizeof(lcem_problem),
        .ctx = r,
        .n = map->n_free,
        .n_full = map->n_full,
        .eval = svc_eval,
        .hess_pattern = (lcem_prob_hessian_built(p, 1) && want_hess) ? &r->hr : NULL,
        .hessian = svc_hessian,
        .eval_full = svc_eval_full,
        .hess_full_pattern = (lcem_prob_hessian_built(p, 0) && want_hess) ? &r->hf : NULL,
        .hessian_full = svc_hessian_full,
        .m = map->m,
        .A_rowptr = map->rowptr,
        .A_colind = map->colind,
        .A_val = map->val,
        .b = map->b,
        .expand = svc_expand,
        .restrict_to = svc_restrict,
        .mass_lumped = lcem_prob_mass_free(p),
        .mass_pattern = mass ? &r->hr : NULL,
        .mass_val = mass,
        .gnorm = svc_gnorm,
        .report = svc_report,
        .log = svc_log,
        .gtol = r->o->gtol,
        .ftol = r->o->ftol,
        .max_time = r->o->max_time,
        .max_iter = r->o->max_iter,
        .max_evals = r->o->max_evals,
    };
    return LCEM_OK;
}
