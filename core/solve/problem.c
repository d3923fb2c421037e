/* core/solve/problem.c - the services a backend sees (lcem_problem), the shared
 * stopping rule, the monitor (history CSV, progress) and lcem_scene_solve. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fem/mass.h"
#include "io/vtu.h" /* lcem_outfile: atomic files */
#include "scene/scene_impl.h"

typedef struct run {
    lcem_scene *s;
    const lcem_solve_opts *o;
    lcem_problem prob;
    double sigma;
    double t0, last_print;
    long reports, evals, hessians;
    long inadmissible; /* evaluations that came back +inf */
    double fprev;
    int have_fprev;
    double *zc;   /* z of the cached per-term energies */
    double cache[LCEM_MAX_TERMS];
    int cache_ok;
    double *gz;   /* scratch reduced gradient */
    double *ml;   /* lumped mass per free variable */
    FILE *hist;        /* hout.f while a history is open */
    lcem_outfile hout;
    double last_ckpt;
    int ckpt_failed;
    int tty;
    long rows;
} run;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* ---- services ---------------------------------------------------------------- */

static void svc_expand(void *ctx, const double *z, double *x) { lcem_dofmap_expand(&((run *)ctx)->s->map, z, x); }
static void svc_restrict(void *ctx, const double *x, double *z) { lcem_dofmap_restrict(&((run *)ctx)->s->map, x, z); }

static int svc_eval(void *ctx, const double *z, double *f, double *g, lcem_error *err)
{
    run *r = ctx;
    lcem_scene *s = r->s;
    lcem_dofmap_expand(&s->map, z, s->xs);
    int adm;
    double terms[LCEM_MAX_TERMS];
    int rc = lcem_scene_eval_x(s, s->xs, terms, f, g ? s->gx : NULL, &adm, err);
    r->evals++;
    if (rc) return rc;
    if (!adm) r->inadmissible++;
    if (g) {
        if (adm)
            lcem_dofmap_reduce(&s->map, s->gx, g);
        else
            memset(g, 0, sizeof(double) * (size_t)s->map.n_free);
    }
    memcpy(r->zc, z, sizeof(double) * (size_t)s->map.n_free);
    memcpy(r->cache, terms, sizeof r->cache);
    r->cache_ok = 1;
    return LCEM_OK;
}

static int svc_eval_full(void *ctx, const double *x, double *f, double *g, lcem_error *err)
{
    run *r = ctx;
    int adm;
    r->evals++;
    int rc = lcem_scene_eval_x(r->s, x, NULL, f, g, &adm, err);
    if (!rc && !adm) r->inadmissible++;
    if (!rc && g && !adm) memset(g, 0, sizeof(double) * (size_t)r->s->map.n_full);
    return rc;
}

static int hess_full(run *r, const double *x, double *val, unsigned flags, lcem_error *err)
{
    lcem_scene *s = r->s;
    lcem_assembler a;
    lcem_scene_assembler(s, &a);
    double e[LCEM_MAX_TERMS];
    lcem_asm_out out = {e, s->gx, val, flags, NULL, 1, -1};
    r->hessians++;
    int rc = lcem_assemble(&a, x, &out, err);
    if (rc) return rc;
    if (!out.admissible)
        return lcem_error_set(err, LCEM_ERR_NUMERIC, "Hessian requested at an inadmissible configuration (element %lld inverted)",
                              (long long)out.bad_element);
    return LCEM_OK;
}

static int svc_hessian_full(void *ctx, const double *x, double *val, unsigned flags, lcem_error *err)
{
    return hess_full(ctx, x, val, flags, err);
}

static int svc_hessian(void *ctx, const double *z, double *val, unsigned flags, lcem_error *err)
{
    run *r = ctx;
    lcem_scene *s = r->s;
    lcem_dofmap_expand(&s->map, z, s->xs);
    int rc = hess_full(r, s->xs, s->hfull, flags, err);
    if (rc) return rc;
    lcem_reduced_apply(&s->red, s->hfull, val);
    return LCEM_OK;
}

static double svc_gnorm(void *ctx, const double *g)
{
    run *r = ctx;
    double sum = 0;
    for (int64_t k = 0; k < r->prob.n; k++) sum += g[k] * g[k] / r->ml[k];
    return sqrt(sum) / r->sigma;
}

static void svc_log(void *ctx, int level, const char *msg)
{
    run *r = ctx;
    if (!r->o->progress && level == 0) return;
    if (r->tty) fputs("\r\033[K", stderr);
    fprintf(stderr, "lcem: %s%s\n", level ? "warning: " : "", msg);
}

static const char *status_word(int st)
{
    switch (st) {
    case LCEM_CONVERGED_GRAD: return "converged (gradient)";
    case LCEM_CONVERGED_ENERGY: return "converged (energy change)";
    case LCEM_STOP_MAXITER: return "iteration limit";
    case LCEM_STOP_MAXEVAL: return "evaluation limit";
    case LCEM_STOP_TIME: return "time limit";
    case LCEM_STOP_INTERRUPTED: return "interrupted";
    case LCEM_FAIL_STALLED: return "stalled";
    case LCEM_FAIL_NONFINITE: return "non-finite energy";
    case LCEM_FAIL_LINALG: return "linear algebra failure";
    case LCEM_FAIL_BACKEND: return "backend failure";
    default: return st > 0 ? "stopped" : "failed";
    }
}

static int svc_report(void *ctx, const lcem_iterate *it, const double *z)
{
    run *r = ctx;
    lcem_scene *s = r->s;
    const lcem_solve_opts *o = r->o;
    lcem_error err;
    r->reports++;
    double gn;
    if (it->g) {
        gn = svc_gnorm(r, it->g);
    } else {
        double f;
        if (svc_eval(r, z, &f, r->gz, &err) < 0) return LCEM_FAIL_NONFINITE;
        gn = svc_gnorm(r, r->gz);
    }
    double wall = now() - r->t0;
    if (!r->cache_ok || memcmp(r->zc, z, sizeof(double) * (size_t)r->prob.n) != 0) {
        double f;
        svc_eval(r, z, &f, NULL, &err);
    }
    if (r->hist) {
        fprintf(r->hist, "%s,%ld,%ld,%.6f,%.17g", o->stage_name ? o->stage_name : "", it->iter, it->nevals, wall, it->f);
        for (int t = 0; t < s->nterms; t++) fprintf(r->hist, ",%.17g", r->cache[t]);
        fprintf(r->hist, ",%.6e,%.6e\n", gn, it->step);
        r->rows++;
    }
    if (o->progress && (wall - r->last_print >= (r->tty ? 0.2 : 2.0) || r->reports == 1)) {
        r->last_print = wall;
        if (r->tty)
            fprintf(stderr, "\r\033[K  %s it %6ld  evals %6ld  E = %.10e J  |g| = %.3e  %.1f s",
                    o->stage_name ? o->stage_name : "", it->iter, it->nevals, it->f, gn, wall);
        else
            fprintf(stderr, "  %s it %ld evals %ld E = %.10e J |g| = %.3e t = %.1f s\n",
                    o->stage_name ? o->stage_name : "", it->iter, it->nevals, it->f, gn, wall);
    }
    if (o->checkpoint && o->checkpoint_every > 0 && wall - r->last_ckpt >= o->checkpoint_every && !r->ckpt_failed) {
        r->last_ckpt = wall;
        lcem_dofmap_expand(&s->map, z, s->xs);
        if (lcem_scene_write_checkpoint(s, o->checkpoint, o->stage_name, it->iter, s->xs, &err) < 0) {
            r->ckpt_failed = 1; /* said once; the solve goes on */
            svc_log(r, 1, err.msg);
        }
    }
    int st = 0;
    if (s->interrupt)
        st = LCEM_STOP_INTERRUPTED;
    else if (isfinite(it->f) && gn <= r->prob.gtol)
        st = LCEM_CONVERGED_GRAD;
    else if (o->ftol > 0 && r->have_fprev && isfinite(it->f) &&
             fabs(it->f - r->fprev) <= o->ftol * fmax(fabs(it->f), 1e-300))
        st = LCEM_CONVERGED_ENERGY;
    else if (o->max_iter > 0 && it->iter >= o->max_iter)
        st = LCEM_STOP_MAXITER;
    else if (o->max_evals > 0 && it->nevals >= o->max_evals)
        st = LCEM_STOP_MAXEVAL;
    else if (o->max_time > 0 && wall >= o->max_time)
        st = LCEM_STOP_TIME;
    if (isfinite(it->f)) {
        r->fprev = it->f;
        r->have_fprev = 1;
    }
    return st;
}

/* ---- solve ----------------------------------------------------------------- */

/* The history is written through the shared atomic writer: a temporary
 * next to the file, renamed only when the stage ends (never a partial CSV). */
static int open_history(run *r, lcem_error *err)
{
    const char *path = r->o->history_csv;
    if (!path || !*path) return LCEM_OK;
    int rc = lcem_outfile_open(&r->hout, path, "history", err);
    if (rc) return rc;
    r->hist = r->hout.f;
    fprintf(r->hist, "stage,iteration,evaluations,wall_s,energy_J");
    for (int t = 0; t < r->s->nterms; t++) fprintf(r->hist, ",%s_J", r->s->terms[t]->label);
    fprintf(r->hist, ",gnorm,step_m\n");
    return LCEM_OK;
}

static int close_history(run *r, int keep, lcem_error *err)
{
    if (!r->hist) return LCEM_OK;
    r->hist = NULL;
    if (!keep) {
        lcem_outfile_abort(&r->hout);
        return LCEM_OK;
    }
    return lcem_outfile_commit(&r->hout, err);
}

int lcem_scene_solve(lcem_scene *s, const lcem_solve_opts *o, lcem_solve_result *res, lcem_error *err)
{
    memset(res, 0, sizeof *res);
    const lcem_solver_ops *b = o->backend;
    if (!b || !b->minimize || !b->create || !b->destroy)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "no usable backend given");
    if (!(o->gtol > 0) || !isfinite(o->gtol))
        return lcem_error_set(err, LCEM_ERR_INVALID, "gtol = %g must be finite and > 0", o->gtol);
    if (!(o->ftol >= 0) || !(o->max_time >= 0) || o->max_iter < 0 || o->max_evals < 0)
        return lcem_error_set(err, LCEM_ERR_INVALID, "ftol, max_time, max_iter and max_evals must be >= 0");
    int rc = lcem_scene_need_map(s, err);
    if (rc) return rc;
    int any_edge = 0, nen = 0;
    for (int e = 0; e < 4; e++) any_edge |= s->edges[e].kind != 0;
    for (int t = 0; t < s->nterms; t++) nen += s->terms[t]->enabled;
    if (!nen) return lcem_error_set(err, LCEM_ERR_INVALID, "the scene has no enabled energy term to minimise");
    if ((b->requires & LCEM_SOLVER_NEEDS_DEFINITE) && !any_edge && !s->pin)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "the '%s' backend needs a definite problem, but this sheet has no prescribed edge and "
                              "no pinning: its rigid-body motions are free; set pin = true",
                              b->name);
    if (b->requires & LCEM_SOLVER_NEEDS_HESSIAN)
        for (int t = 0; t < s->nterms; t++)
            if (s->terms[t]->enabled && !(s->terms[t]->ops->caps & LCEM_ENERGY_HESSIAN))
                return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                      "the '%s' backend needs Hessians; the energy term '%s' provides none", b->name,
                                      s->terms[t]->label);
    int want_hess = 1;
    for (int t = 0; t < s->nterms; t++)
        if (s->terms[t]->enabled && !(s->terms[t]->ops->caps & LCEM_ENERGY_HESSIAN)) want_hess = 0;
    if (b->requires & (LCEM_SOLVER_NEEDS_HESSIAN | LCEM_SOLVER_USES_MASS)) {
        if ((rc = lcem_scene_need_reduced(s, err))) return rc;
    }
    if (b->requires & LCEM_SOLVER_FULL_SPACE) {
        if ((rc = lcem_scene_need_pattern(s, err))) return rc;
    }
    lcem_dofmap_apply(&s->map, s->x);

    run r;
    memset(&r, 0, sizeof r);
    r.s = s;
    r.o = o;
    r.sigma = lcem_scene_stress_scale(s);
    r.tty = isatty(2);
    int64_t n = s->map.n_free;
    double *z = malloc(sizeof(double) * (size_t)(n ? n : 1));
    r.zc = malloc(sizeof(double) * (size_t)(n ? n : 1));
    r.gz = malloc(sizeof(double) * (size_t)(n ? n : 1));
    r.ml = malloc(sizeof(double) * (size_t)(n ? n : 1));
    double *mult = s->map.m ? malloc(sizeof(double) * (size_t)s->map.m) : NULL;
    if (!z || !r.zc || !r.gz || !r.ml || (s->map.m && !mult)) {
        free(z);
        free(r.zc);
        free(r.gz);
        free(r.ml);
        free(mult);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the solve");
    }
    for (int64_t k = 0; k < n; k++) r.ml[k] = s->lumped[s->map.free_dof[k] / 3];
    if ((b->requires & LCEM_SOLVER_USES_MASS) && s->have_red && !s->mass_red) {
        double *mf = malloc(sizeof(double) * (size_t)s->pat.nnz);
        s->mass_red = malloc(sizeof(double) * (size_t)s->red.nnz);
        if (mf && s->mass_red) {
            lcem_mass_consistent(&s->mesh, &s->tab, &s->pat, mf);
            lcem_reduced_apply(&s->red, mf, s->mass_red);
        }
        free(mf);
    }
    lcem_problem *p = &r.prob;
    p->struct_size = sizeof *p;
    p->ctx = &r;
    p->n = n;
    p->n_full = s->map.n_full;
    p->eval = svc_eval;
    lcem_csc hr = {0}, hf = {0};
    if (s->have_red) {
        hr.nrow = hr.ncol = s->red.n;
        hr.colptr = s->red.colptr;
        hr.rowind = s->red.rowind;
        hr.upper = 1;
    }
    if (s->have_pat) {
        hf.nrow = hf.ncol = s->pat.n;
        hf.colptr = s->pat.colptr;
        hf.rowind = s->pat.rowind;
        hf.upper = 1;
    }
    p->hess_pattern = (s->have_red && want_hess) ? &hr : NULL;
    p->hessian = svc_hessian;
    p->eval_full = svc_eval_full;
    p->hess_full_pattern = (s->have_pat && want_hess) ? &hf : NULL;
    p->hessian_full = svc_hessian_full;
    p->m = s->map.m;
    p->A_rowptr = s->map.rowptr;
    p->A_colind = s->map.colind;
    p->A_val = s->map.val;
    p->b = s->map.b;
    p->expand = svc_expand;
    p->restrict_to = svc_restrict;
    p->mass_lumped = r.ml;
    p->mass_pattern = s->mass_red ? &hr : NULL;
    p->mass_val = s->mass_red;
    p->gnorm = svc_gnorm;
    p->report = svc_report;
    p->log = svc_log;
    p->gtol = o->gtol;
    p->ftol = o->ftol;
    p->max_time = o->max_time;
    p->max_iter = o->max_iter;
    p->max_evals = o->max_evals;

    s->interrupt = 0;
    rc = open_history(&r, err);
    void *state = NULL;
    if (!rc) {
        rc = b->create(&state, o->backend_values, err);
        if (rc < 0) lcem_error_prefix(err, "backend '%s': ", b->name);
    }
    if (rc < 0) {
        close_history(&r, 0, NULL);
        free(z);
        free(r.zc);
        free(r.gz);
        free(r.ml);
        free(mult);
        return rc;
    }
    lcem_dofmap_restrict(&s->map, s->x, z);
    r.t0 = now();
    res->solver.multipliers = mult;
    int st = b->minimize(state, p, z, &res->solver, err);
    res->wall_time = now() - r.t0;
    b->destroy(state);
    if (o->progress && r.tty) fputs("\n", stderr);
    res->solver.status = st;
    res->solver.evaluations = res->solver.evaluations ? res->solver.evaluations : r.evals;
    res->solver.hessians = res->solver.hessians ? res->solver.hessians : r.hessians;
    /* the backend's best point becomes the configuration, also on failure */
    int finite = 1;
    for (int64_t k = 0; k < n; k++)
        if (!isfinite(z[k])) finite = 0;
    if (finite) lcem_dofmap_expand(&s->map, z, s->x);
    lcem_error e2;
    int rc2 = lcem_scene_evaluate(s, &res->energy, NULL, &e2);
    if (rc2 && st >= 0) {
        if (err) *err = e2;
        st = rc2;
    }
    res->solver.f = res->energy.total;
    res->history_rows = r.rows;
    res->inadmissible = r.inadmissible;
    if (!res->solver.message[0]) snprintf(res->solver.message, sizeof res->solver.message, "%s", status_word(st));
    int rc3 = close_history(&r, 1, st < 0 && !err ? NULL : &e2);
    if (rc3 && st >= 0) {
        if (err) *err = e2;
        st = rc3;
    }
    /* reactions: a full-space backend's constraint multipliers (Ipopt's
     * convention grad Pi + A^T lambda = 0, so the force the edges exert is
     * -A^T lambda), otherwise the gradient at the constrained coordinates;
     * the two agree at convergence (unit/constraints checks the KKT case) */
    if (res->solver.have_multipliers && mult) {
        memset(res->reaction, 0, sizeof res->reaction);
        const lcem_dofmap *d = &s->map;
        for (int64_t r = 0; r < d->m; r++) {
            int64_t k = d->row_dof[r];
            int ow = d->owner[k];
            if (ow < 0 || ow > LCEM_OWNER_TOP || !isfinite(mult[r])) continue;
            double w = 0;
            for (int q = d->rowptr[r]; q < d->rowptr[r + 1]; q++) w += d->val[q];
            res->reaction[ow][k % 3] -= mult[r] * w;
        }
    } else {
        lcem_scene_reactions(s, res->reaction, NULL);
    }
    free(mult);
    res->solver.multipliers = NULL;
    free(z);
    free(r.zc);
    free(r.gz);
    free(r.ml);
    if (st < 0 && err && !err->msg[0])
        lcem_error_set(err, st, "backend '%s' failed: %s", b->name, res->solver.message);
    return st;
}

const char *lcem_status_name(int st) { return status_word(st); }

/* ---- checkpoints: "LCEMCKP1", nx, ny, nnodes, iteration, stage[128], x ---- */

int lcem_scene_write_checkpoint(lcem_scene *s, const char *path, const char *stage, long iteration,
                                const double *x, lcem_error *err)
{
    lcem_outfile o;
    int rc = lcem_outfile_open(&o, path, "checkpoint", err);
    if (rc) return rc;
    int64_t head[4] = {s->mesh.nx, s->mesh.ny, s->mesh.nnodes, iteration};
    char name[128] = {0};
    snprintf(name, sizeof name, "%s", stage ? stage : "");
    lcem_outfile_write(&o, "LCEMCKP1", 8);
    lcem_outfile_write(&o, head, sizeof head);
    lcem_outfile_write(&o, name, sizeof name);
    lcem_outfile_write(&o, x, sizeof(double) * 3 * (size_t)s->mesh.nnodes);
    return lcem_outfile_commit(&o, err);
}

int lcem_scene_read_checkpoint(lcem_scene *s, const char *path, char *stage, size_t stage_size, long *iteration,
                               lcem_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) return lcem_error_set(err, LCEM_ERR_IO, "cannot read checkpoint '%s': %s", path, strerror(errno));
    char magic[8];
    int64_t head[4];
    char name[128];
    size_t n = 3 * (size_t)s->mesh.nnodes;
    int rc = LCEM_OK;
    if (fread(magic, 1, 8, f) != 8 || memcmp(magic, "LCEMCKP1", 8) != 0 || fread(head, sizeof head, 1, f) != 1 ||
        fread(name, sizeof name, 1, f) != 1)
        rc = lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' is not an lcem checkpoint (or truncated)", path);
    else if (head[0] != s->mesh.nx || head[1] != s->mesh.ny || head[2] != s->mesh.nnodes)
        rc = lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' is of a %lldx%lld mesh, this scene has %dx%d cells", path,
                            (long long)head[0], (long long)head[1], s->mesh.nx, s->mesh.ny);
    else {
        double *x = malloc(sizeof(double) * n);
        if (!x)
            rc = lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory reading checkpoint '%s'", path);
        else if (fread(x, sizeof(double), n, f) != n)
            rc = lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' is truncated", path);
        else {
            for (size_t k = 0; k < n && !rc; k++)
                if (!isfinite(x[k])) rc = lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' holds a non-finite coordinate", path);
            if (!rc) memcpy(s->x, x, sizeof(double) * n);
        }
        free(x);
        name[sizeof name - 1] = '\0';
        if (!rc && stage) snprintf(stage, stage_size, "%s", name);
        if (!rc && iteration) *iteration = (long)head[3];
    }
    fclose(f);
    return rc;
}

int lcem_scene_reactions(lcem_scene *s, double total[4][3], lcem_error *err)
{
    memset(total, 0, sizeof(double) * 12);
    int rc = lcem_scene_need_map(s, err);
    if (rc) return rc;
    double f;
    int adm;
    rc = lcem_scene_eval_x(s, s->x, NULL, &f, s->gx, &adm, err);
    if (rc) return rc;
    if (!adm) return lcem_error_set(err, LCEM_ERR_NUMERIC, "reactions at an inadmissible configuration");
    const lcem_dofmap *d = &s->map;
    for (int64_t k = 0; k < d->n_full; k++) {
        int ow = d->owner[k];
        if (d->kind[k] == LCEM_DOF_FREE || ow < 0 || ow > LCEM_OWNER_TOP) continue;
        double w = d->kind[k] == LCEM_DOF_DEPENDENT ? 1 - d->s[k] : 1;
        total[ow][k % 3] += s->gx[k] * w;
    }
    return LCEM_OK;
}
