/*
 * core/solve/driver.c - the backend runs on one scene (see run.h): check
 * that the backend can solve this problem, set up its view, minimise, turn
 * what it returns into the result, and review the stop: a stall at the
 * gradient's measured rounding floor is converged-rounding, the
 * second-order check decides whether a converged point is a minimum or a
 * saddle, and from a saddle the escape steps along the unstable mode and
 * runs the same backend again (secondorder.h, escape.h).
 *
 * The runs of one level share one history (numbered on, with an "escape"
 * event row between runs), one time budget and the iteration and
 * evaluation limits; the counts of the result are their sums.
 */
#include "solve/run.h"

#include "solve/escape.h"
#include "solve/secondorder.h"
#include "util/lcem_status.h"
#include "util/lcem_vec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define ROUNDING_FACTOR 10.0 /* a stall with gnorm within this factor of the measured floor is converged */

/* What this backend needs of the problem, as a clear error. */
static int check_backend(lcem_scene *s, lcem_prob *p, const lcem_solver_ops *b, lcem_error *err)
{
    if (!b->minimize || !b->create || !b->destroy)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "backend '%s' lacks create/minimize/destroy", b->name);
    if (!lcem_prob_enabled_terms(p))
        return lcem_error_set(err, LCEM_ERR_INVALID, "the scene has no enabled energy term to minimise");
    if ((b->requires & LCEM_SOLVER_NEEDS_DEFINITE) && !lcem_scene_has_support(s))
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "the '%s' backend needs a definite problem, but this sheet has no prescribed edge and "
                              "gauge = \"none\": its rigid-body motions are free; set gauge = \"mean\" (the default) "
                              "or \"pins\"",
                              b->name);
    const char *nohess = lcem_prob_term_without_hessian(p);
    if ((b->requires & LCEM_SOLVER_NEEDS_HESSIAN) && nohess)
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "the '%s' backend needs Hessians; the energy term '%s' provides none",
                              b->name, nohess);
    return LCEM_OK;
}

/* The work of the runs of one level. */
typedef struct level {
    lcem_run r;
    const lcem_solver_ops *b;
    double *z, *mult, *modes;
    int64_t n;
    long iters, evals, hess; /* sums over the finished runs */
    int no_start;            /* the last backend could not be created */
} level;

static void level_free(level *L)
{
    lcem_run_services_free(&L->r);
    free(L->r.zc);
    free(L->r.gz);
    free(L->r.mon.xs);
    free(L->z);
    free(L->mult);
    free(L->modes);
}

static int level_init(level *L, lcem_scene *s, lcem_prob *p, const lcem_solve_opts *o, lcem_error *err)
{
    lcem_run *r = &L->r;
    memset(r, 0, sizeof *r);
    r->s = s;
    r->p = p;
    r->o = o;
    r->mon = (lcem_monitor){.o = o, .s = s, .p = p};
    const lcem_dofmap *map = lcem_prob_dofmap(p);
    L->n = map->n_free;
    size_t n = (size_t)(map->n_free ? map->n_free : 1);
    r->zc = malloc(sizeof(double) * n);
    r->gz = malloc(sizeof(double) * n);
    r->mon.xs = malloc(sizeof(double) * (size_t)map->n_full);
    L->z = malloc(sizeof(double) * n);
    L->mult = map->m ? malloc(sizeof(double) * (size_t)map->m) : NULL;
    L->modes = o->second_order != LCEM_SO_OFF ? malloc(sizeof(double) * n * LCEM_SO_K) : NULL;
    if (!r->zc || !r->gz || !r->mon.xs || !L->z || (map->m && !L->mult) || (o->second_order != LCEM_SO_OFF && !L->modes))
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the solve");
    return LCEM_OK;
}

/* Reactions: a full-space backend's constraint multipliers, otherwise the
 * gradient at the constrained coordinates; the two agree at convergence
 * (unit/constraints checks the KKT case). */
static void reactions(lcem_scene *s, lcem_prob *p, const lcem_units *u, double *mult, lcem_solve_result *res)
{
    if (res->solver.have_multipliers && mult) {
        /* grad f_b + A^T lambda_b = 0 in backend units: lambda = lambda_b E / L */
        const lcem_dofmap *map = lcem_prob_dofmap(p);
        for (int64_t k = 0; k < map->m; k++) mult[k] *= u->E / u->L;
        lcem_prob_reactions_from_multipliers(p, lcem_scene_configuration(s), mult, res->reaction);
    } else
        lcem_scene_reactions(s, res->reaction, NULL);
    res->have_reaction = 1;
}

/* Before the first run: a start the backend could not use, said
 * precisely.  An inverted element is an inadmissible start; an admissible
 * start whose energy or gradient is not finite is an overflow (the scene's
 * numbers are beyond double precision), which a backend would only call
 * "inadmissible".  Returns 0 or LCEM_FAIL_NONFINITE (res->message). */
static int start_check(level *L, lcem_solver_result *res)
{
    lcem_run *r = &L->r;
    lcem_prob_eval e = {.want = LCEM_WANT_GRAD, .grad = r->gz};
    lcem_error err;
    if (lcem_prob_eval_free(r->p, L->z, &e, &err)) return 0; /* the backend's first evaluation says it */
    if (!e.admissible) {
        snprintf(res->message, sizeof res->message,
                 "%s: the start point is inadmissible: element %lld is inverted (det F <= 0)", L->b->name,
                 (long long)e.bad_element);
        return LCEM_FAIL_NONFINITE;
    }
    double gn = lcem_prob_gnorm(r->p, r->gz);
    if (isfinite(e.total) && isfinite(gn)) return 0;
    int t = 0;
    for (int k = 0; k < lcem_scene_term_count(r->s); k++)
        if (!isfinite(e.term[k])) t = k;
    snprintf(res->message, sizeof res->message,
             "%s: the %s at the (admissible) start overflows: energy %.6g J (term '%s' %.6g J), gradient norm %.6g; "
             "the scene's numbers leave double precision",
             L->b->name, isfinite(e.total) ? "gradient" : "energy", e.total, lcem_scene_term_label(r->s, t), e.term[t],
             gn);
    return LCEM_FAIL_NONFINITE;
}

/* One backend run from L->z (m) with what is left of the limits; the
 * backend works on z / L (lcem/solver.h, "Units": exact, L is a power of
 * two), and L->z is its best point in m again afterwards.  A failure the
 * monitor saw (overflow, unbounded descent) is the run's status.  Returns
 * the backend's status; a negative lcem error (-1 .. -8) with err filled
 * when the backend could not even start. */
static int backend_run(level *L, lcem_solve_result *res, lcem_error *err)
{
    lcem_run *r = &L->r;
    const lcem_solve_opts *o = r->o;
    if (!res->backend_runs) {
        int st0 = start_check(L, &res->solver);
        if (st0) return res->solver.status = st0;
    }
    double elapsed = lcem_clock_now() - r->mon.t0;
    r->abi.max_iter = o->max_iter > 0 ? o->max_iter - r->mon.iter_off : 0;
    r->abi.max_evals = o->max_evals > 0 ? o->max_evals - r->mon.eval_off : 0;
    r->abi.max_time = o->max_time > 0 ? fmax(o->max_time - elapsed, 1e-3) : 0;
    r->mon.have_fprev = 0;
    long evals0 = r->evals, hess0 = r->hessians;
    void *state = NULL;
    int rc = L->b->create(&state, o->backend_values, err);
    if (rc < 0) {
        lcem_error_prefix(err, "backend '%s': ", L->b->name);
        L->no_start = 1;
        return rc;
    }
    res->solver.multipliers = L->mult;
    lcem_monitor_start(&r->mon);
    lcem_units_from_si(&r->u, L->z, L->z, L->n);
    int st = L->b->minimize(state, &r->abi, L->z, &res->solver, err);
    lcem_units_to_si(&r->u, L->z, L->z, L->n);
    L->b->destroy(state);
    if (r->mon.fail) { /* the monitor stopped the backend for a failure of its own */
        st = r->mon.fail;
        snprintf(res->solver.message, sizeof res->solver.message, "%.40s: %.200s", L->b->name, r->mon.fail_msg);
    }
    if (o->progress) lcem_solve_emit(o, &(lcem_event){.kind = LCEM_EVENT_SOLVE_END, .stage = o->stage_name});
    res->solver.status = st;
    L->iters += res->solver.iterations;
    L->evals += res->solver.evaluations ? res->solver.evaluations : r->evals - evals0;
    L->hess += res->solver.hessians ? res->solver.hessians : r->hessians - hess0;
    res->backend_runs++;
    return st;
}

/* The run's best point becomes the configuration (also on failure), and
 * the energies there. */
static int take_point(level *L, int st, lcem_solve_result *res, lcem_error *err)
{
    lcem_scene *s = L->r.s;
    if (lcem_vec_finite(L->z, L->n)) lcem_prob_expand(L->r.p, L->z, lcem_scene_x(s));
    lcem_error e2;
    int rc2 = lcem_scene_evaluate(s, &res->energy, NULL, &e2);
    if (rc2 && st >= 0) {
        if (err) *err = e2;
        return rc2;
    }
    res->solver.f = res->energy.total;
    if (!res->solver.message[0])
        snprintf(res->solver.message, sizeof res->solver.message, "%s", lcem_solver_status_name(st));
    return st;
}

/* A stall is checked against the gradient's measured rounding floor at the
 * point: within ROUNDING_FACTOR of it, the point is converged as far as
 * floating point allows. */
static int review_stall(level *L, int st, lcem_solve_result *res, lcem_error *err)
{
    if (st != LCEM_FAIL_STALLED || !(res->energy.total < INFINITY)) return st;
    lcem_run *r = &L->r;
    double floor, fnoise;
    lcem_error e2;
    int rc = lcem_gradient_floor(r->p, L->z, res->energy.total, &floor, &fnoise, &r->evals, &e2);
    if (rc == LCEM_ERR_NOMEM) {
        if (err) *err = e2;
        return rc;
    }
    if (rc) return st;
    res->gnorm_floor = floor;
    res->fnoise = fnoise;
    double gn = res->energy.gnorm;
    if (!(floor > 0) || !(gn <= ROUNDING_FACTOR * floor)) return st;
    char was[256];
    snprintf(was, sizeof was, "%s", res->solver.message);
    snprintf(res->solver.message, sizeof res->solver.message,
             "converged to the gradient's rounding floor: gnorm %.3e, measured floor %.3e (gtol %.1e below it; "
             "energy noise %.1e J); backend: %.90s",
             gn, floor, r->o->gtol, fnoise, was);
    if (err) lcem_error_clear(err);
    return LCEM_CONVERGED_ROUNDING;
}

static int claims_convergence(int st)
{
    return st == LCEM_CONVERGED_GRAD || st == LCEM_CONVERGED_ENERGY || st == LCEM_CONVERGED_ROUNDING;
}

/* The second-order check where the stop allows one (not after an
 * interrupt, a spent time budget, a failure other than a stall), and the
 * saddle status for a converged claim with negative curvature. */
static int review_curvature(level *L, int st, lcem_solve_result *res, lcem_error *err)
{
    lcem_second_order *so = &res->second_order;
    memset(so, 0, sizeof *so);
    if (!(claims_convergence(st) || st == LCEM_FAIL_STALLED || st == LCEM_STOP_MAXITER || st == LCEM_STOP_MAXEVAL) ||
        !(res->energy.total < INFINITY) || L->r.o->second_order == LCEM_SO_OFF)
        return st;
    int rc = lcem_second_order_check(L->r.s, L->r.o, so, L->modes, err);
    if (rc < 0) return rc;
    if (!so->checked) {
        lcem_monitor_log(&L->r.mon, 1, so->note);
        return st;
    }
    if (so->index == 0 || !claims_convergence(st)) return st;
    char was[256];
    snprintf(was, sizeof was, "%s", res->solver.message);
    snprintf(res->solver.message, sizeof res->solver.message,
             "saddle: lambda_min = %.4e N/m^3 < -%.1e (index %d%s of %d, %.60s); backend: %.90s", so->lam[0],
             so->tol, so->index, so->index == so->k ? "+" : "", so->k, so->method_name, was);
    return LCEM_STOP_SADDLE;
}

/* Whether to escape: a saddle or a stall with negative curvature, escapes
 * and limits left. */
static int want_escape(const level *L, int st, const lcem_solve_result *res)
{
    const lcem_solve_opts *o = L->r.o;
    int max = o->max_escapes > 0 ? o->max_escapes : LCEM_ESCAPE_DEFAULT;
    if (o->no_escape || res->n_escapes >= max || !res->second_order.checked || res->second_order.index == 0) return 0;
    if (st != LCEM_STOP_SADDLE && st != LCEM_FAIL_STALLED) return 0;
    if (lcem_scene_interrupted(L->r.s) || (o->stop && *o->stop)) return 0;
    if (o->max_iter > 0 && L->iters + res->n_escapes >= o->max_iter) return 0;
    if (o->max_evals > 0 && L->evals >= o->max_evals) return 0;
    if (o->max_time > 0 && lcem_clock_now() - L->r.mon.t0 >= o->max_time) return 0;
    return 1;
}

/* Step along the unstable modes, lowest first, until one lowers the
 * energy.  Returns 1 (escaped: z moved, event row written), 0 (none did),
 * or an error. */
static int escape(level *L, lcem_solve_result *res, lcem_error *err)
{
    lcem_run *r = &L->r;
    const lcem_second_order *so = &res->second_order;
    const lcem_scene_opts *sopt = lcem_scene_options(r->s);
    double size = fmax(sopt->size[0], sopt->size[1]);
    double fnoise = res->fnoise > 0 ? res->fnoise : 16 * 2.220446049250313e-16 * fabs(res->energy.total);
    for (int i = 0; i < so->index; i++) {
        lcem_escape_event ev = {.iteration = L->iters, .mode = i};
        int rc = lcem_escape_step(r->p, L->z, res->energy.total, L->modes + (size_t)i * (size_t)L->n, so->lam[i], fnoise,
                                  size, &ev, err);
        r->evals += ev.evaluations;
        L->evals += ev.evaluations;
        if (rc < 0) return rc;
        if (rc == 0) continue;
        res->escape[res->n_escapes++] = ev;
        /* the event row: the escaped point, numbered after the runs so far */
        lcem_prob_eval e = {.want = LCEM_WANT_GRAD, .grad = r->gz};
        if ((rc = lcem_prob_eval_free(r->p, L->z, &e, err))) return rc;
        r->mon.iter_off = L->iters + res->n_escapes;
        r->mon.eval_off = L->evals;
        lcem_monitor_event(&r->mon, "escape", e.total, e.term, lcem_prob_gnorm(r->p, r->gz), ev.step);
        char text[320];
        snprintf(text, sizeof text,
                 "saddle after %ld iterations: lambda_min = %.4e N/m^3 (index %d, %s); escape %d along mode %d, sign %+d, "
                 "step %.3e m: energy %.12e -> %.12e J",
                 ev.iteration, so->lam[0], so->index, so->method_name, res->n_escapes, i, ev.sign, ev.step, ev.f_before,
                 ev.f_after);
        lcem_monitor_log(&r->mon, 0, text);
        return 1;
    }
    char text[200];
    snprintf(text, sizeof text, "saddle: no energy decrease along +-%d unstable mode%s (lambda_min = %.4e N/m^3); the stop stands",
             so->index, so->index == 1 ? "" : "s", so->lam[0]);
    lcem_monitor_log(&r->mon, 1, text);
    return 0;
}

/* What follows a backend run: its point, the stall and curvature reviews. */
static int reviews(level *L, int st, lcem_solve_result *res, lcem_error *err)
{
    st = take_point(L, st, res, err);
    if (st < 0 && st >= LCEM_ERR_INTERNAL) return st;
    st = review_stall(L, st, res, err);
    if (st < 0 && st >= LCEM_ERR_INTERNAL) return st;
    return review_curvature(L, st, res, err);
}

/* Runs, reviews and escapes until the stop stands (the reviews and escapes
 * timed apart from the runs: lcem_solve_timing.review_time).  Returns the
 * status. */
static int runs(level *L, lcem_solve_result *res, lcem_error *err)
{
    for (;;) {
        res->solver.message[0] = '\0';
        int st = backend_run(L, res, err);
        if (L->no_start) return st;
        double t0 = lcem_clock_now();
        st = reviews(L, st, res, err);
        int rc = (st < 0 && st >= LCEM_ERR_INTERNAL) || !want_escape(L, st, res) ? 0 : escape(L, res, err);
        L->r.tm.review_time += lcem_clock_now() - t0;
        if (rc <= 0) return rc < 0 ? rc : st;
    }
}

/* The final saddle's mode, if asked for: a failure to write it is a
 * warning, the solve stands. */
static void write_mode(level *L, int st, const lcem_solve_result *res)
{
    const char *path = L->r.o->mode_file;
    if (st != LCEM_STOP_SADDLE || !path || !*path || !res->second_order.checked) return;
    lcem_error e2;
    if (lcem_second_order_write_mode(L->r.s, L->modes, path, &e2)) lcem_monitor_log(&L->r.mon, 1, e2.msg);
}

int lcem_solve_run(lcem_scene *s, const lcem_solve_opts *o, lcem_solve_result *res, lcem_error *err)
{
    memset(res, 0, sizeof *res);
    const double t_call = lcem_clock_now();
    const lcem_solver_ops *b = o->backend;
    lcem_prob *p;
    level L = {.b = b};
    int rc = lcem_solve_opts_check(o, err);
    if (!rc) rc = lcem_scene_problem(s, &p, err);
    if (!rc) rc = check_backend(s, p, b, err);
    if (!rc) rc = lcem_scene_gauge_begin(s, err);
    if (!rc) rc = level_init(&L, s, p, o, err);
    if (!rc) rc = lcem_run_services(&L.r, b, err);
    if (!rc) lcem_prob_apply(p, lcem_scene_x(s));
    lcem_scene_clear_interrupt(s);
    if (!rc) rc = lcem_monitor_open(&L.r.mon, err);
    if (rc) {
        level_free(&L);
        return rc;
    }
    lcem_prob_restrict(p, lcem_scene_configuration(s), L.z);
    L.r.mon.t0 = lcem_clock_now();
    int st = runs(&L, res, err);
    res->wall_time = lcem_clock_now() - L.r.mon.t0;
    if (L.no_start && !res->backend_runs) {
        lcem_monitor_close(&L.r.mon, 0, NULL);
        level_free(&L);
        return st;
    }
    res->solver.status = st;
    res->solver.iterations = L.iters;
    res->solver.evaluations = L.evals;
    res->solver.hessians = L.hess;
    res->history_rows = L.r.mon.rows;
    res->inadmissible = L.r.inadmissible;
    res->timing = L.r.tm;
    res->timing.history_start = L.r.mon.t0 - t_call;
    write_mode(&L, st, res);
    lcem_error e2;
    int rc3 = lcem_monitor_close(&L.r.mon, 1, st < 0 && !err ? NULL : &e2);
    if (rc3 && st >= 0) {
        if (err) *err = e2;
        st = rc3;
    }
    reactions(s, p, &L.r.u, L.mult, res);
    /* the mean gauge places the result (a free sheet: no edge reactions) */
    lcem_scene_gauge_place(s);
    res->solver.multipliers = NULL;
    level_free(&L);
    if (st < 0 && err && !err->msg[0])
        lcem_error_set(err, st, "backend '%s' failed: %s", b->name, res->solver.message);
    return st;
}
