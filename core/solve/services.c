/*
 * core/solve/services.c - the lcem_problem table a backend sees (the ABI of
 * lcem/solver.h), over the problem object.  Every service is a thin
 * translation: the energy, the patterns and the constraints are the
 * problem's; counting, caching for the history and the report are the
 * run's (see run.h).
 *
 * The translation includes the units (lcem/solver.h, "Units"): a backend
 * works on z / L with energies in S L^2, so that its floors, trust radii,
 * first steps and tolerances see O(1) numbers on a 1 nm sheet as on a 1 km
 * one, and a stress scale of 1e-6 N/m gives gradients that neither
 * underflow nor vanish against the rule.  L and S are powers of two: the
 * scaled numbers are the SI ones with another exponent, bit for bit.
 */
#include "solve/run.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/lcem_csc.h"
#include "util/lcem_vec.h"

void lcem_units_to_si(const lcem_units *u, const double *zb, double *zsi, int64_t n)
{
    for (int64_t k = 0; k < n; k++) zsi[k] = zb[k] * u->L;
}

void lcem_units_from_si(const lcem_units *u, const double *zsi, double *zb, int64_t n)
{
    const double inv = 1.0 / u->L; /* exact: a power of two */
    for (int64_t k = 0; k < n; k++) zb[k] = zsi[k] * inv;
}

/* A gradient (n entries, N) into backend units, in place. */
static void grad_from_si(const lcem_units *u, double *g, int64_t n)
{
    const double f = u->L / u->E;
    for (int64_t k = 0; k < n; k++) g[k] *= f;
}

static void svc_expand(void *ctx, const double *z, double *x)
{
    lcem_run *r = ctx;
    lcem_units_to_si(&r->u, z, r->zsi, r->abi.n);
    lcem_prob_expand(r->p, r->zsi, x);
    lcem_units_from_si(&r->u, x, x, r->abi.n_full);
}

/* Restriction picks coordinates: it commutes with the scaling. */
static void svc_restrict(void *ctx, const double *x, double *z) { lcem_prob_restrict(((lcem_run *)ctx)->p, x, z); }

/* The services' clocks (lcem_solve_timing): one evaluation that began at
 * wall time t0, CPU time c0. */
static void tally_eval(lcem_solve_timing *tm, int grad, double t0, double c0)
{
    double dt = lcem_clock_now() - t0;
    if (grad) {
        tm->gradients++;
        tm->gradient_time += dt;
        tm->gradient_cpu += lcem_clock_cpu() - c0;
    } else {
        tm->energies++;
        tm->energy_time += dt;
    }
}

static int eval_reduced(lcem_run *r, const double *z, double *f, double *g, lcem_error *err)
{
    lcem_units_to_si(&r->u, z, r->zsi, r->abi.n);
    lcem_prob_eval e = {.want = g ? LCEM_WANT_GRAD : 0u, .grad = g};
    int rc = lcem_prob_eval_free(r->p, r->zsi, &e, err);
    r->evals++;
    if (rc) return rc;
    *f = e.total / r->u.E;
    if (g) grad_from_si(&r->u, g, r->abi.n);
    if (!e.admissible) r->inadmissible++;
    /* the per-term energies of this z, for the history row of its report */
    memcpy(r->zc, z, sizeof(double) * (size_t)r->abi.n);
    memcpy(r->cache, e.term, sizeof r->cache);
    r->cache_ok = 1;
    return LCEM_OK;
}

static int svc_eval(void *ctx, const double *z, double *f, double *g, lcem_error *err)
{
    lcem_run *r = ctx;
    double t0 = lcem_clock_now(), c0 = g ? lcem_clock_cpu() : 0;
    int rc = eval_reduced(r, z, f, g, err);
    tally_eval(&r->tm, g != NULL, t0, c0);
    return rc;
}

static int eval_full_space(lcem_run *r, const double *x, double *f, double *g, lcem_error *err)
{
    lcem_units_to_si(&r->u, x, r->xsi, r->abi.n_full);
    lcem_prob_eval e = {.want = g ? LCEM_WANT_GRAD : 0u, .grad = g};
    r->evals++;
    int rc = lcem_prob_eval_full(r->p, r->xsi, &e, err);
    if (rc) return rc;
    *f = e.total / r->u.E;
    if (g) grad_from_si(&r->u, g, r->abi.n_full);
    if (!e.admissible) r->inadmissible++;
    return LCEM_OK;
}

static int svc_eval_full(void *ctx, const double *x, double *f, double *g, lcem_error *err)
{
    lcem_run *r = ctx;
    double t0 = lcem_clock_now(), c0 = g ? lcem_clock_cpu() : 0;
    int rc = eval_full_space(r, x, f, g, err);
    tally_eval(&r->tm, g != NULL, t0, c0);
    return rc;
}

/* The Hessian at x (full) or z (free variables, both in backend units)
 * into val, in SI units (N/m).  At an inadmissible configuration there is
 * none: that is the backend's failure (a status it returns,
 * LCEM_FAIL_NONFINITE), not an error of lcem's, since only the backend
 * chose the point. */
static int hessian_si(lcem_run *r, int full, const double *v, double *val, unsigned flags, lcem_error *err)
{
    double *si = full ? r->xsi : r->zsi;
    lcem_units_to_si(&r->u, v, si, full ? r->abi.n_full : r->abi.n);
    lcem_prob_eval e = {.want = LCEM_WANT_HESS, .hflags = flags, .hess = val};
    r->hessians++;
    int rc = full ? lcem_prob_eval_full(r->p, si, &e, err) : lcem_prob_eval_free(r->p, si, &e, err);
    if (rc) return rc;
    if (!e.admissible)
        return lcem_error_set(err, LCEM_FAIL_NONFINITE,
                              "the Hessian was asked for at an inadmissible configuration (element %lld inverted): "
                              "the backend's step left the admissible set",
                              (long long)e.bad_element);
    return LCEM_OK;
}

/* The same in backend units (S: exact, a power of two). */
static int hessian(lcem_run *r, int full, const double *v, double *val, unsigned flags, lcem_error *err)
{
    double t0 = lcem_clock_now();
    int rc = hessian_si(r, full, v, val, flags, err);
    r->tm.hessians++;
    r->tm.hessian_time += lcem_clock_now() - t0;
    if (rc) return rc;
    const lcem_csc *pat = full ? &r->hf : &r->hr;
    const double inv = 1.0 / r->u.S;
    for (int64_t q = 0; q < pat->colptr[pat->ncol]; q++) val[q] *= inv;
    return LCEM_OK;
}

static int svc_hessian_full(void *ctx, const double *x, double *val, unsigned flags, lcem_error *err)
{
    return hessian(ctx, 1, x, val, flags, err);
}

static int svc_hessian(void *ctx, const double *z, double *val, unsigned flags, lcem_error *err)
{
    return hessian(ctx, 0, z, val, flags, err);
}

/* sqrt(sum g^2 / m) in backend units is the SI rule's norm times sigma / S. */
static double svc_gnorm(void *ctx, const double *g)
{
    const lcem_run *r = ctx;
    double sum = 0;
    for (int64_t k = 0; k < r->abi.n; k++) sum += g[k] * g[k] / r->ml[k];
    return sqrt(sum) * r->u.gfac;
}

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
    lcem_iterate si = {.iter = it->iter, .nevals = it->nevals, .f = it->f * r->u.E, .step = it->step * r->u.L};
    lcem_units_to_si(&r->u, z, r->zsi, r->abi.n);
    return lcem_monitor_report(&r->mon, &si, gn, r->cache, r->zsi);
}

/* The masses and the right side of A x = b in backend units. */
static int scaled_data(lcem_run *r, const double *mass, lcem_error *err)
{
    const lcem_dofmap *map = lcem_prob_dofmap(r->p);
    const double *ml = lcem_prob_mass_free(r->p);
    const double inv_l = 1.0 / r->u.L, inv_l2 = inv_l * inv_l;
    int64_t nm = mass ? r->hr.colptr[r->hr.ncol] : 0;
    r->zsi = malloc(sizeof(double) * (size_t)(map->n_free ? map->n_free : 1));
    r->xsi = malloc(sizeof(double) * (size_t)map->n_full);
    r->ml = malloc(sizeof(double) * (size_t)(map->n_free ? map->n_free : 1));
    r->b = malloc(sizeof(double) * (size_t)(map->m ? map->m : 1));
    r->mass = nm ? malloc(sizeof(double) * (size_t)nm) : NULL;
    if (!r->zsi || !r->xsi || !r->ml || !r->b || (nm && !r->mass))
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the solve");
    for (int64_t k = 0; k < map->n_free; k++) r->ml[k] = ml[k] * inv_l2;
    for (int64_t k = 0; k < map->m; k++) r->b[k] = map->b[k] * inv_l;
    for (int64_t k = 0; k < nm; k++) r->mass[k] = mass[k] * inv_l2;
    return LCEM_OK;
}

/* ---- operator services ---------------------------------------------------------- */

/* The reduced gradient at z into g (one evaluation; both in backend
 * units, so that the difference quotient is H_b v), admissible or an
 * error. */
static int mf_grad(lcem_run *r, const double *z, double *g, lcem_error *err)
{
    lcem_units_to_si(&r->u, z, r->zsi, r->abi.n);
    lcem_prob_eval e = {.want = LCEM_WANT_GRAD, .grad = g};
    r->evals++;
    int rc = lcem_prob_eval_free(r->p, r->zsi, &e, err);
    if (!rc) grad_from_si(&r->u, g, r->abi.n);
    if (rc || e.admissible) return rc;
    return lcem_error_set(err, LCEM_ERR_NUMERIC,
                          "matrix-free Hessian product at an inadmissible configuration (element %lld inverted)",
                          (long long)e.bad_element);
}

/* LCEM_HESS_MATFREE: only the point and its gradient. */
static int mf_setup(lcem_run *r, const double *z, lcem_error *err)
{
    size_t n = (size_t)(r->abi.n > 0 ? r->abi.n : 1);
    if (!r->hv_z) r->hv_z = malloc(sizeof(double) * n);
    if (!r->mf_g) r->mf_g = malloc(sizeof(double) * n);
    if (!r->mf_z) r->mf_z = malloc(sizeof(double) * n);
    if (!r->mf_gv) r->mf_gv = malloc(sizeof(double) * n);
    if (!r->hv_z || !r->mf_g || !r->mf_z || !r->mf_gv)
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the matrix-free Hessian products");
    r->hv_ok = 0;
    int rc = mf_grad(r, z, r->mf_g, err);
    if (rc) return rc;
    memcpy(r->hv_z, z, sizeof(double) * (size_t)r->abi.n);
    r->hv_flags = LCEM_HESS_MATFREE;
    r->hv_ok = 1;
    return LCEM_OK;
}

/* H v by the forward difference of gradients (lcem/solver.h). */
static int mf_apply(lcem_run *r, const double *v, double *out, lcem_error *err)
{
    const int64_t n = r->abi.n;
    const double nv = lcem_vec_norm(v, n);
    if (!(nv > 0)) {
        lcem_vec_zero(out, n);
        return LCEM_OK;
    }
    const double nz = lcem_vec_norm(r->hv_z, n), e = 1.4901161193847656e-08 * (nz > 0 ? nz : 1.0) / nv;
    lcem_vec_waxpy(r->mf_z, r->hv_z, e, v, n);
    int rc = mf_grad(r, r->mf_z, r->mf_gv, err);
    if (rc) return rc;
    for (int64_t i = 0; i < n; i++) out[i] = (r->mf_gv[i] - r->mf_g[i]) / e;
    return LCEM_OK;
}

/* The reduced Hessian model `flags` at z into r->hv (the reduced pattern
 * is built on first use). */
static int hess_setup(lcem_run *r, const double *z, unsigned flags, lcem_error *err)
{
    if (flags & LCEM_HESS_MATFREE) {
        if (flags != LCEM_HESS_MATFREE)
            return lcem_error_set(err, LCEM_ERR_INVALID, "hess_setup: LCEM_HESS_MATFREE combined with flags 0x%x",
                                  flags & ~(unsigned)LCEM_HESS_MATFREE);
        return mf_setup(r, z, err);
    }
    int rc = lcem_prob_hessian_pattern(r->p, 1, &r->hr, err);
    if (rc) return rc;
    size_t n = (size_t)(r->abi.n > 0 ? r->abi.n : 1);
    if (!r->hv) r->hv = malloc(sizeof(double) * (size_t)(r->hr.colptr[r->hr.ncol] > 0 ? r->hr.colptr[r->hr.ncol] : 1));
    if (!r->hv_z) r->hv_z = malloc(sizeof(double) * n);
    if (!r->hv || !r->hv_z) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the Hessian products");
    r->hv_ok = 0;
    rc = hessian_si(r, 0, z, r->hv, flags, err); /* SI: the multigrid reuses it */
    if (rc) return rc;
    memcpy(r->hv_z, z, sizeof(double) * (size_t)r->abi.n);
    r->hv_flags = flags & (LCEM_HESS_PSD | LCEM_HESS_SCALAR);
    r->hv_ok = 1;
    return LCEM_OK;
}

static int svc_hess_setup(void *ctx, const double *z, unsigned flags, lcem_error *err)
{
    lcem_run *r = ctx;
    double t0 = lcem_clock_now();
    int rc = hess_setup(r, z, flags, err);
    r->tm.hessians++;
    r->tm.hessian_time += lcem_clock_now() - t0;
    return rc;
}

static int hess_apply(lcem_run *r, const double *v, double *out, lcem_error *err)
{
    if (!r->hv_ok) return lcem_error_set(err, LCEM_ERR_INVALID, "hess_apply before a successful hess_setup");
    if (r->hv_flags == LCEM_HESS_MATFREE) return mf_apply(r, v, out, err);
    lcem_csc_symv(&r->hr, r->hv, v, out);
    const double inv = 1.0 / r->u.S; /* H_b = H / S */
    for (int64_t k = 0; k < r->abi.n; k++) out[k] *= inv;
    return LCEM_OK;
}

static int svc_hess_apply(void *ctx, const double *v, double *out, lcem_error *err)
{
    lcem_run *r = ctx;
    double t0 = lcem_clock_now();
    int rc = hess_apply(r, v, out, err);
    r->tm.hess_applies++;
    r->tm.hess_apply_time += lcem_clock_now() - t0;
    return rc;
}

/* The backend's settings as the hierarchy's (0 = default). */
static int mg_settings(const lcem_precond_opts *po, lcem_mg_opts *o, lcem_error *err)
{
    *o = (lcem_mg_opts)LCEM_MG_OPTS_DEFAULT;
    if (!po) return LCEM_OK;
    if (po->struct_size < offsetof(lcem_precond_opts, strip) + sizeof po->strip)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "precond_setup: lcem_precond_opts of %u bytes is too short",
                              (unsigned)po->struct_size);
    if (po->levels < 0 || po->coarse_op < 0 || po->coarse_op > 2 || po->smoother < 0 || po->smoother > 2 ||
        po->degree < 0 || po->degree > 64 || po->cycle < 0 || po->cycle > 2 || po->strip < -1 || po->strip > 16)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "precond_setup: bad settings (levels %d, coarse_op %d, smoother %d, degree %d, cycle %d, "
                              "strip %d)",
                              po->levels, po->coarse_op, po->smoother, po->degree, po->cycle, po->strip);
    o->max_levels = po->levels;
    if (po->coarse_op == LCEM_PRECOND_REDISCRETISED) o->coarse_op = LCEM_MG_REDISCRETISED;
    if (po->smoother == LCEM_PRECOND_GAUSS_SEIDEL) {
        o->smoother = LCEM_MG_SGS;
        o->degree = 1;
    }
    if (po->degree > 0) o->degree = po->degree;
    if (po->cycle == 2) o->gamma = 2;
    if (po->strip) o->strip = po->strip < 0 ? 0 : po->strip;
    return LCEM_OK;
}

static int precond_setup(lcem_run *r, const double *z, unsigned flags, const lcem_precond_opts *po, lcem_error *err)
{
    lcem_mg_opts o;
    int rc = mg_settings(po, &o, err);
    if (rc) return rc;
    if (r->mg && memcmp(&o, &r->mg_opts, sizeof o) != 0) lcem_mg_destroy(&r->mg);
    const int first = !r->mg;
    if (first) {
        rc = lcem_mg_create(&r->mg, r->s, &o, err);
        if (rc) return rc;
        r->mg_opts = o;
    }
    /* the model just assembled for hess_apply at the same point is reused */
    flags &= LCEM_HESS_PSD | LCEM_HESS_SCALAR;
    const int reuse = r->hv_ok && r->hv_flags == flags && memcmp(r->hv_z, z, sizeof(double) * (size_t)r->abi.n) == 0;
    if (!reuse) r->hessians++;
    lcem_units_to_si(&r->u, z, r->zsi, r->abi.n); /* the hierarchy works in SI units */
    rc = lcem_mg_setup(r->mg, r->zsi, flags, reuse ? r->hv : NULL, err);
    if (rc) return rc;
    if (first) {
        char line[LCEM_ERROR_MSG_MAX];
        lcem_mg_describe(r->mg, line, sizeof line);
        lcem_monitor_log(&r->mon, 0, line);
    }
    return LCEM_OK;
}

static int svc_precond_setup(void *ctx, const double *z, unsigned flags, const lcem_precond_opts *po, lcem_error *err)
{
    lcem_run *r = ctx;
    double t0 = lcem_clock_now();
    int rc = precond_setup(r, z, flags, po, err);
    r->tm.precond_setups++;
    r->tm.precond_setup_time += lcem_clock_now() - t0;
    return rc;
}

static int svc_precond_apply(void *ctx, const double *res, double *out, lcem_error *err)
{
    lcem_run *r = ctx;
    if (!r->mg) return lcem_error_set(err, LCEM_ERR_INVALID, "precond_apply before a successful precond_setup");
    double t0 = lcem_clock_now();
    int rc = lcem_mg_apply(r->mg, res, out, err);
    r->tm.precond_applies++;
    r->tm.precond_apply_time += lcem_clock_now() - t0;
    if (rc) return rc;
    /* M approximates H^-1 in SI units; H_b^-1 = S H^-1 */
    for (int64_t k = 0; k < r->abi.n; k++) out[k] *= r->u.S;
    return LCEM_OK;
}

void lcem_run_services_free(lcem_run *r)
{
    lcem_mg_destroy(&r->mg);
    free(r->hv);
    free(r->hv_z);
    free(r->mf_g);
    free(r->mf_z);
    free(r->mf_gv);
    free(r->zsi);
    free(r->xsi);
    free(r->ml);
    free(r->mass);
    free(r->b);
    r->hv = r->hv_z = r->mf_g = r->mf_z = r->mf_gv = NULL;
    r->zsi = r->xsi = r->ml = r->mass = r->b = NULL;
    r->hv_ok = 0;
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
    lcem_prob_units(p, &r->u.L, &r->u.S);
    r->u.E = r->u.S * r->u.L * r->u.L;
    r->u.gfac = r->u.S / lcem_prob_stress_scale(p);
    if (!rc) rc = scaled_data(r, mass, err);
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
        .b = r->b,
        .expand = svc_expand,
        .restrict_to = svc_restrict,
        .mass_lumped = r->ml,
        .mass_pattern = mass ? &r->hr : NULL,
        .mass_val = r->mass,
        .gnorm = svc_gnorm,
        .report = svc_report,
        .log = svc_log,
        .gtol = r->o->gtol,
        .ftol = r->o->ftol,
        .max_time = r->o->max_time,
        .max_iter = r->o->max_iter,
        .max_evals = r->o->max_evals,
        .length_scale = r->u.L,
        .energy_scale = r->u.E,
        .hess_setup = want_hess ? svc_hess_setup : NULL,
        .hess_apply = want_hess ? svc_hess_apply : NULL,
        .precond_setup = want_hess ? svc_precond_setup : NULL,
        .precond_apply = want_hess ? svc_precond_apply : NULL,
    };
    return LCEM_OK;
}
