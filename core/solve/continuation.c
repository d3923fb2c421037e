/*
 * core/solve/continuation.c - one stage of a scenario (lcem_scene_solve):
 * restart, coarse-to-fine continuation over lcem_scene_clone copies of the
 * scene, then the backend on the scene itself; and the transfers between
 * mesh levels.
 *
 * Why coarse levels stop at coarse_gtol: a coarse solution is only a
 * starting point, and the fine mesh's minimiser differs from it by the
 * discretisation error, so converging it beyond that buys nothing on the
 * final level.  For the same reason a coarse level gets no second-order
 * check (nor escape): its stop is only the next level's start, and the
 * final level's check is the one that judges the result (on the paper's
 * sheet a coarse check cost as much as the coarse solve itself:
 * scripts/bench/multigrid.lua with levels > 1).  The time budget max_time covers all levels; once it is
 * spent the remaining levels are skipped and the refined point is the
 * result (status LCEM_STOP_TIME).
 */
#include "solve/run.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/loop.h"
#include "fem/refine.h"
#include "util/lcem_status.h"

/* ---- transfers ------------------------------------------------------------------- */

int lcem_scene_refine_from(lcem_scene *fine, const lcem_scene *coarse, lcem_error *err)
{
    int rc = lcem_refine_net(lcem_scene_mesh(coarse), lcem_scene_configuration(coarse), lcem_scene_mesh(fine),
                             lcem_scene_x(fine), err);
    return rc ? rc : lcem_scene_apply_constraints(fine, err);
}

/* lcem_map_fn: the limit surface of a scene's current control points. */
static int surface_map(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)err;
    const lcem_scene *src = ud;
    double d[6][3];
    lcem_surface_eval(lcem_scene_mesh(src), lcem_scene_configuration(src), X, d);
    memcpy(out, d[0], 3 * sizeof(double));
    return LCEM_OK;
}

int lcem_scene_interpolate_from(lcem_scene *dst, const lcem_scene *src, lcem_error *err)
{
    const lcem_mesh *md = lcem_scene_mesh(dst), *ms = lcem_scene_mesh(src);
    if (md->l1 != ms->l1 || md->l2 != ms->l2)
        return lcem_error_set(err, LCEM_ERR_INVALID, "interpolate: rectangles %g x %g m and %g x %g m differ", md->l1,
                              md->l2, ms->l1, ms->l2);
    if (!lcem_scene_tables(dst)->flat || !lcem_scene_tables(src)->flat)
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "interpolate: needs flat references");
    return lcem_scene_set_configuration(dst, surface_map, (void *)src, err);
}

/* The start of the coarsest Loop level dst from src's current surface: the
 * limit surface of dst through src's at dst's physical vertices, which are
 * src's first ones (refinement keeps the coarse vertices' numbers, and the
 * limit surface of the reference with them). */
static int loop_interpolate_from(lcem_scene *dst, const lcem_scene *src, lcem_error *err)
{
    const lcem_loop_net *nd = lcem_scene_loop_net(dst), *ns = lcem_scene_loop_net(src);
    if (nd->nphys > ns->nphys)
        return lcem_error_set(err, LCEM_ERR_INVALID, "interpolate: %d vertices from a net of %d", nd->nphys, ns->nphys);
    double *F = malloc(sizeof(double) * 3 * (size_t)nd->nphys);
    if (!F) return lcem_error_set(err, LCEM_ERR_NOMEM, "interpolate: out of memory");
    for (int v = 0; v < nd->nphys; v++) lcem_loop_net_limit(ns, lcem_scene_configuration(src), v, F + 3 * v);
    int rc = lcem_loop_net_fit(nd, F, lcem_scene_x(dst), NULL, err);
    free(F);
    return rc ? rc : lcem_scene_apply_constraints(dst, err);
}

int lcem_scene_loop_prolong(lcem_scene *fine, const lcem_scene *coarse, lcem_error *err)
{
    lcem_loop_net *net = NULL;
    lcem_loop_prolong P;
    int rc = lcem_loop_net_refine(lcem_scene_loop_net(coarse), &net, &P, err);
    if (!rc && (P.nrow != lcem_scene_ncontrol(fine) || P.ncol != lcem_scene_ncontrol(coarse)))
        rc = lcem_error_set(err, LCEM_ERR_INVALID, "prolong: the refinement has %d control points, the fine scene %lld",
                            P.nrow, (long long)lcem_scene_ncontrol(fine));
    if (!rc) lcem_loop_prolong_apply(&P, lcem_scene_configuration(coarse), lcem_scene_x(fine));
    lcem_loop_net_destroy(&net);
    lcem_loop_prolong_free(&P);
    return rc ? rc : lcem_scene_apply_constraints(fine, err);
}

/* ---- the coarse levels ------------------------------------------------------------- */

typedef struct stage {
    lcem_scene *s;
    const lcem_solve_opts *o;
    int nlev;
    double gtol_coarse;
    double t0;
    int spent;           /* the time budget is gone */
    lcem_level_result level[LCEM_MAX_LEVELS];
    long total[3];       /* iterations, evaluations, Hessians of the coarse levels */
    int restarted;
    long restart_iteration;
} stage;

static void warn(const lcem_solve_opts *o, const char *name, const lcem_level_result *lv)
{
    char text[LCEM_ERROR_MSG_MAX];
    snprintf(text, sizeof text, "%s%s%s ended %s%s%s; continuing on the finer mesh", o->origin ? o->origin : "",
             o->origin ? ": " : "", name, lcem_solver_status_key(lv->status), lv->message[0] ? ": " : "", lv->message);
    lcem_solve_emit(o, &(lcem_event){.kind = LCEM_EVENT_LOG, .stage = name, .level = 1, .text = text});
}

static void level_from_run(lcem_level_result *lv, int status, const lcem_solve_result *res)
{
    lv->status = status;
    lv->iterations = res->solver.iterations;
    lv->evaluations = res->solver.evaluations;
    lv->hessians = res->solver.hessians;
    lv->wall_time = res->wall_time;
    lv->energy = res->energy.total;
    snprintf(lv->message, sizeof lv->message, "%s", res->solver.message);
}

static int stopped(const lcem_solve_opts *o) { return o->stop && *o->stop; }

/* Solve level k (cur, at its start point) to gtol_coarse within what is
 * left of the budget.  Returns 0, LCEM_STOP_INTERRUPTED, or an lcem error. */
static int solve_level(stage *st, lcem_scene *cur, int k, lcem_error *err)
{
    const lcem_solve_opts *o = st->o;
    lcem_level_result *lv = &st->level[k];
    double left = o->max_time > 0 ? o->max_time - (lcem_clock_now() - st->t0) : 0;
    if (st->spent || (o->max_time > 0 && left <= 0)) {
        st->spent = lv->skipped = 1;
        return LCEM_OK;
    }
    if (stopped(o)) return LCEM_STOP_INTERRUPTED;
    char name[160];
    if (lv->elements)
        snprintf(name, sizeof name, "%s (level %d/%d, %d triangles)", o->stage_name ? o->stage_name : "", k + 1,
                 st->nlev, lv->elements);
    else
        snprintf(name, sizeof name, "%s (level %d/%d, %dx%d)", o->stage_name ? o->stage_name : "", k + 1, st->nlev,
                 lv->cells[0], lv->cells[1]);
    lcem_solve_opts lo = *o;
    lo.stage_name = name;
    lo.gtol = st->gtol_coarse;
    lo.second_order = LCEM_SO_OFF; /* a start, not the result: see the top */
    lo.mode_file = NULL;
    lo.max_time = o->max_time > 0 ? left : 0;
    lo.history_csv = NULL;
    lo.progress = 0;
    lo.checkpoint = NULL;
    lcem_solve_result res;
    int rc = lcem_solve_run(cur, &lo, &res, err);
    if (rc < 0 && rc >= LCEM_ERR_INTERNAL) return rc;
    level_from_run(lv, stopped(o) ? LCEM_STOP_INTERRUPTED : res.solver.status != 0 ? res.solver.status : rc, &res);
    st->total[0] += lv->iterations;
    st->total[1] += lv->evaluations;
    st->total[2] += lv->hessians;
    if (lv->status == LCEM_STOP_INTERRUPTED) return LCEM_STOP_INTERRUPTED;
    if (o->progress) lcem_solve_emit(o, &(lcem_event){.kind = LCEM_EVENT_LEVEL, .stage = name, .lv = lv});
    if (lv->status < 0) warn(o, name, lv);
    if (lv->status == LCEM_STOP_TIME) st->spent = 1;
    return LCEM_OK;
}

/* Levels 0 .. nlev-2 on clones of s, then the exact refinement of the last
 * into s with s's constraints.  Returns 0, LCEM_STOP_INTERRUPTED or an
 * lcem error (prefixed with the level). */
static int coarse_levels(stage *st, lcem_error *err)
{
    lcem_scene *s = st->s, *prev = NULL;
    const int *cells_s = lcem_scene_options(s)->cells;
    const int loop = lcem_scene_is_loop(s), depth = lcem_scene_loop_depth(s);
    int rc = LCEM_OK;
    for (int k = 0; k < st->nlev - 1 && !rc; k++) {
        lcem_level_result *lv = &st->level[k];
        lv->cells[0] = loop ? 0 : cells_s[0] >> (st->nlev - 1 - k);
        lv->cells[1] = loop ? 0 : cells_s[1] >> (st->nlev - 1 - k);
        lv->gtol = st->gtol_coarse;
        lv->energy = NAN;
        lcem_scene *cur;
        /* a Loop level is the given mesh refined exactly; the last is s's net */
        rc = loop ? lcem_scene_clone_loop(&cur, s, depth - (st->nlev - 1 - k), err)
                  : lcem_scene_clone(&cur, s, lv->cells, err);
        if (!rc && loop) lv->elements = lcem_scene_loop_net(cur)->nelem;
        if (!rc)
            rc = prev ? (loop ? lcem_scene_loop_prolong(cur, prev, err) : lcem_scene_refine_from(cur, prev, err))
                      : (loop ? loop_interpolate_from(cur, s, err) : lcem_scene_interpolate_from(cur, s, err));
        lcem_scene_destroy(&prev); /* the coarser level is done */
        prev = cur;
        if (!rc) rc = solve_level(st, cur, k, err);
        if (rc < 0 && loop) lcem_error_prefix(err, "level %d/%d: ", k + 1, st->nlev);
        else if (rc < 0) lcem_error_prefix(err, "level %dx%d: ", lv->cells[0], lv->cells[1]);
    }
    if (!rc) {
        rc = loop ? lcem_scene_loop_prolong(s, prev, err) : lcem_scene_refine_from(s, prev, err);
        if (rc && loop) lcem_error_prefix(err, "level %d/%d: ", st->nlev, st->nlev);
        else if (rc) lcem_error_prefix(err, "level %dx%d: ", cells_s[0], cells_s[1]);
    }
    lcem_scene_destroy(&prev);
    return rc;
}

int lcem_scene_levels_check(const lcem_scene *s, int levels, lcem_error *err)
{
    if (!lcem_scene_is_loop(s)) return lcem_levels_check(levels, lcem_scene_options(s)->cells, lcem_scene_is_flat(s), err);
    const int depth = lcem_scene_loop_depth(s);
    if (levels > depth + 1)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "levels = %d on an unstructured mesh needs the given mesh refined %d times; this scene's "
                              "net is it refined %d times (levels = %d in lcem.scene)",
                              levels, levels - 1, depth, depth + 1);
    return LCEM_OK;
}

/* ---- the stage ------------------------------------------------------------------------ */

/* The stage's levels, totals and restart into the result. */
static void stage_into(const stage *st, lcem_solve_result *r)
{
    r->n_levels = st->nlev;
    memcpy(r->level, st->level, sizeof r->level);
    r->total_iterations = st->total[0] + r->solver.iterations;
    r->total_evaluations = st->total[1] + r->solver.evaluations;
    r->total_hessians = st->total[2] + r->solver.hessians;
    r->restarted = st->restarted;
    r->restart_iteration = st->restart_iteration;
}

/* The budget went on the coarse levels: the refined point is the result. */
static int time_spent(stage *st, lcem_solve_result *r, lcem_error *err)
{
    lcem_level_result *lv = &st->level[st->nlev - 1];
    lv->skipped = 1;
    int rc = lcem_scene_evaluate(st->s, &r->energy, NULL, err);
    if (rc) return rc;
    lv->energy = r->energy.total;
    r->wall_time = lcem_clock_now() - st->t0;
    r->solver.status = LCEM_STOP_TIME;
    r->solver.f = r->energy.total;
    snprintf(r->solver.message, sizeof r->solver.message, "max_time = %g s spent on the coarse levels", st->o->max_time);
    stage_into(st, r);
    return LCEM_STOP_TIME;
}

/* The levels to run and the restart, before anything is solved. */
static int prepare(stage *st, lcem_error *err)
{
    const lcem_solve_opts *o = st->o;
    const lcem_scene_opts *so = lcem_scene_options(st->s);
    st->nlev = o->levels > 0 ? o->levels : so->levels;
    st->gtol_coarse = o->coarse_gtol > 0 ? o->coarse_gtol : o->gtol;
    int rc = lcem_scene_levels_check(st->s, st->nlev, err);
    if (!rc && o->restart) {
        rc = lcem_scene_restart(st->s, o->restart, o->stage_name, &st->restarted, &st->restart_iteration, err);
        if (!rc && st->restarted) {
            st->nlev = 1; /* the checkpoint is of the final mesh */
            char text[LCEM_ERROR_MSG_MAX];
            snprintf(text, sizeof text, "stage '%s' restarts from %s (iteration %ld)", o->stage_name ? o->stage_name : "",
                     o->restart, st->restart_iteration);
            if (o->progress) lcem_solve_emit(o, &(lcem_event){.kind = LCEM_EVENT_LOG, .stage = o->stage_name, .text = text});
        }
    }
    st->level[st->nlev - 1] = (lcem_level_result){.cells = {so->cells[0], so->cells[1]}, .gtol = o->gtol};
    if (lcem_scene_is_loop(st->s)) st->level[st->nlev - 1].elements = lcem_scene_loop_net(st->s)->nelem;
    return rc;
}

int lcem_scene_solve(lcem_scene *s, const lcem_solve_opts *o, lcem_solve_result *r, lcem_error *err)
{
    memset(r, 0, sizeof *r);
    stage st = {.s = s, .o = o, .t0 = lcem_clock_now()};
    int rc = lcem_solve_opts_check(o, err);
    /* the history is written by the final level: its path is checked (and
     * its directories made) before any level runs, not after them */
    if (!rc && o->history_csv) rc = lcem_outfile_check(o->history_csv, "history", err);
    if (!rc) rc = prepare(&st, err);
    if (!rc && st.nlev > 1) rc = coarse_levels(&st, err);
    if (rc) {
        stage_into(&st, r);
        return rc;
    }
    if (st.spent) return time_spent(&st, r, err);
    lcem_solve_opts fo = *o;
    if (st.nlev > 1 && o->max_time > 0) fo.max_time = fmax(o->max_time - (lcem_clock_now() - st.t0), 1e-3);
    const double t_final = lcem_clock_now();
    rc = lcem_solve_run(s, &fo, r, err);
    r->timing.history_start += t_final - st.t0; /* the coarse levels and transfers */
    if (rc < 0 && rc >= LCEM_ERR_INTERNAL) { /* an lcem error, not a backend status */
        stage_into(&st, r);
        return rc;
    }
    int status = stopped(o) ? LCEM_STOP_INTERRUPTED : r->solver.status != 0 ? r->solver.status : rc;
    r->solver.status = status;
    level_from_run(&st.level[st.nlev - 1], status, r);
    stage_into(&st, r);
    if (st.nlev > 1) r->wall_time = lcem_clock_now() - st.t0;
    return rc < 0 ? rc : status;
}
