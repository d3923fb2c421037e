/*
 * core/lua/lua_solve.c - scene:solve.
 *
 *   scene:solve{ backend = "lbfgs", options = { backend params },
 *                gtol = 1e-8, ftol = 0, max_iter = 0, max_evals = 0,
 *                max_time = 0, history = "file.csv", name = "stage 1",
 *                progress = not --quiet, levels = scene's levels,
 *                coarse_gtol = gtol }
 *       -> { status = "converged-gradient" | ..., code, iterations,
 *            evaluations, hessians, wall_time, gnorm, admissible,
 *            energy = { total, terms = { label = J } }, message, stage,
 *            total_iterations, total_evaluations, total_hessians,
 *            levels = { { cells = {nx, ny}, status, iterations, evaluations,
 *                         hessians, gtol, wall_time, energy }, ... } }
 *       levels = N > 1: coarse-to-fine continuation.  The same problem (the
 *       terms with their current parameters and enabled flags, the current
 *       edge curves, pinning) is solved first on cells / 2^(N-1), starting
 *       from the quasi-interpolant of the current surface, then on each
 *       finer mesh from the exact refinement of the coarser result (the
 *       box-spline surface is unchanged: core/refine.h), with the
 *       constraints re-imposed, and last on the scene's own mesh.  Same
 *       backend, options, ftol, max_iter, max_evals on every level, and
 *       gtol on the last; the coarse levels stop at coarse_gtol (default
 *       gtol): a coarse solution is only a starting point, and the fine
 *       mesh's minimiser differs from it by the discretisation error, so
 *       converging it beyond that buys nothing on the final level;
 *       max_time is the budget of all levels (once spent, the remaining
 *       levels are "skipped", the refined point is the result and the
 *       status is "max-time").  cells must be divisible by 2^(N-1) and the
 *       reference flat.  history, progress and checkpoints are of the final
 *       level only; iterations/evaluations/hessians are the final level's,
 *       the total_* sums over all levels, wall_time the whole call.  Without
 *       continuation `levels` has one entry.  Ignored under `lcem check` and
 *       when --restart resumes this stage (the checkpoint is the final mesh).
 *       A backend failure (status "failed-...") is returned, not raised; a
 *       failure of lcem itself (a callback error, bad constraints) raises.
 *       Under `lcem check` it runs lcem_scene_check instead (status
 *       "checked", bad = number of failed comparisons).
 *
 * The keys and their ranges are the core's lcem_solve_schema.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "lua/lua_binding.h"

#include "fem/refine.h"
#include "plugin/plugin_loader.h"
#include "solve/check.h"
#include "solve/solve.h"

#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void push_result(lua_State *L, const lcem_rec_solve *r, int energy_idx)
{
    lua_createtable(L, 0, 12);
    lua_pushstring(L, r->status);
    lua_setfield(L, -2, "status");
    lua_pushinteger(L, r->code);
    lua_setfield(L, -2, "code");
    lua_pushinteger(L, r->iterations);
    lua_setfield(L, -2, "iterations");
    lua_pushinteger(L, r->evaluations);
    lua_setfield(L, -2, "evaluations");
    lua_pushinteger(L, r->hessians);
    lua_setfield(L, -2, "hessians");
    lua_pushnumber(L, r->wall_time);
    lua_setfield(L, -2, "wall_time");
    lua_pushnumber(L, r->energy.gnorm);
    lua_setfield(L, -2, "gnorm");
    lua_pushboolean(L, r->energy.admissible);
    lua_setfield(L, -2, "admissible");
    lua_pushstring(L, r->message);
    lua_setfield(L, -2, "message");
    lua_pushstring(L, r->stage);
    lua_setfield(L, -2, "stage");
    lua_pushstring(L, r->backend);
    lua_setfield(L, -2, "backend");
    if (strcmp(r->status, "checked") == 0) {
        lua_pushinteger(L, r->check_bad);
        lua_setfield(L, -2, "bad");
    }
    lua_pushvalue(L, energy_idx);
    lua_setfield(L, -2, "energy");
    lua_pushinteger(L, r->total_iterations);
    lua_setfield(L, -2, "total_iterations");
    lua_pushinteger(L, r->total_evaluations);
    lua_setfield(L, -2, "total_evaluations");
    lua_pushinteger(L, r->total_hessians);
    lua_setfield(L, -2, "total_hessians");
    lua_createtable(L, r->n_levels, 0);
    for (int k = 0; k < r->n_levels; k++) {
        const lcem_rec_level *lv = &r->level[k];
        lua_createtable(L, 0, 8);
        lua_createtable(L, 2, 0);
        lua_pushinteger(L, lv->cells[0]);
        lua_rawseti(L, -2, 1);
        lua_pushinteger(L, lv->cells[1]);
        lua_rawseti(L, -2, 2);
        lua_setfield(L, -2, "cells");
        lua_pushstring(L, lv->status);
        lua_setfield(L, -2, "status");
        lua_pushinteger(L, lv->iterations);
        lua_setfield(L, -2, "iterations");
        lua_pushinteger(L, lv->evaluations);
        lua_setfield(L, -2, "evaluations");
        lua_pushinteger(L, lv->hessians);
        lua_setfield(L, -2, "hessians");
        lua_pushnumber(L, lv->gtol);
        lua_setfield(L, -2, "gtol");
        lua_pushnumber(L, lv->wall_time);
        lua_setfield(L, -2, "wall_time");
        lua_pushnumber(L, lv->energy);
        lua_setfield(L, -2, "energy");
        lua_rawseti(L, -2, k + 1);
    }
    lua_setfield(L, -2, "levels");
}

/* ---- coarse-to-fine continuation ------------------------------------------- */

/* A copy of sc on `cells`: the same options, terms with their current
 * parameters (functions bound as l_scene does) and enabled flags, the
 * current edge curves (new registry references, owned by the copy) and
 * pinning; constraints built.  Pushes the copy's userdata (a scene with
 * __gc, so a Lua error never leaks it) and returns it; raises on error.
 * sc_idx: the stack index of sc. */
static lcem_lua_scene *level_scene(lua_State *L, lcem_lua_scene *sc, int sc_idx, const int cells[2], const char *at)
{
    char owner[96];
    snprintf(owner, sizeof owner, "scene:solve: level %dx%d", cells[0], cells[1]);
    luaL_checkstack(L, 16, "scene:solve");
    sc_idx = lua_absindex(L, sc_idx);
    lcem_scene_opts o = sc->opts;
    o.cells[0] = cells[0];
    o.cells[1] = cells[1];
    o.levels = 1;
    lcem_lua_scene *lv = lcem_lua_scene_push(L, sc->host, &o, sc->where);
    int lv_idx = lua_gettop(L);
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_create(&lv->s, &lv->opts, &err)) RAISE_AT(L, at, "%s: %s", owner, err.msg);
    lcem_field_fn fns[64];
    void *uds[64];
    lua_getiuservalue(L, sc_idx, 1); /* the current parameters of sc's terms */
    lua_getiuservalue(L, lv_idx, 1);
    int fuv = lua_gettop(L) - 1, luv = lua_gettop(L);
    for (int k = 0; k < sc->nterms; k++) {
        lua_rawgeti(L, fuv, k + 1);
        lcem_lua_params *p = lua_touserdata(L, -1);
        const char *label = lcem_scene_term_label(sc->s, k);
        int idx = lcem_lua_scene_bind_params(L, lv, p, fns, uds, &err);
        if (idx == 0)
            idx = lcem_scene_add_term(lv->s, label, lcem_scene_term_ops(sc->s, k), p->values,
                                      p->any_function ? fns : NULL, p->any_function ? uds : NULL, &err);
        if (idx >= 0) idx = lcem_scene_enable_term(lv->s, idx, lcem_scene_term_enabled(sc->s, k), &err) ? -1 : idx;
        if (idx < 0) RAISE_AT(L, at, "%s: term '%s': %s", owner, label, err.msg);
        lua_rawseti(L, luv, k + 1); /* keeps the parameters (and functions) alive */
        lv->nterms++;
    }
    lua_pop(L, 2);
    lcem_lua_boundary_copy(L, lv, sc, owner);
    if (lcem_scene_build_constraints(lv->s, &err)) RAISE_AT(L, at, "%s: %s", owner, err.msg);
    return lv;
}

/* Mark solve record ri failed with err and raise (nothing C-side is live
 * outside userdata). */
static int level_fail(lua_State *L, size_t ri, int code, const char *status, const char *at, const char *fmt,
                      const char *stage, const int cells[2], const char *msg)
{
    lcem_rec_solve *r = &lcem_lua_get_host(L)->record.solves[ri];
    snprintf(r->status, sizeof r->status, "%s", status);
    r->code = code;
    snprintf(r->message, sizeof r->message, "%s", msg);
    return RAISE_AT(L, at, fmt, stage, cells[0], cells[1], msg);
}

/* scene:solve{levels = N}: solve on cells / 2^(N-1), ..., cells / 2 (the
 * coarsest from the quasi-interpolant of sc's current surface, each next
 * one from the exact refinement of the previous), then leave the exact
 * refinement of the last in sc with sc's constraints applied.  Records
 * levels 0 .. N-2 of solve ri, each solved to coarse_gtol.  so->max_time is the budget of all levels
 * (t0: the start); returns 1 if it is spent (the later levels are skipped),
 * else 0.  Raises on an lcem error or SIGINT. */
static int solve_coarse_levels(lua_State *L, lcem_lua_scene *sc, const lcem_solve_opts *so, double coarse_gtol, int nlev,
                               size_t ri, double t0, const char *at)
{
    lcem_lua_host *host = sc->host;
    lcem_error err;
    lcem_error_clear(&err);
    int base = lua_gettop(L), spent = 0;
    lcem_lua_scene *prev = NULL;
    char name[160];
    for (int k = 0; k < nlev - 1; k++) {
        int cells[2] = {sc->opts.cells[0] >> (nlev - 1 - k), sc->opts.cells[1] >> (nlev - 1 - k)};
        lcem_lua_scene *cur = level_scene(L, sc, 1, cells, at);
        int rc = prev ? lcem_scene_refine_from(cur->s, prev->s, &err) : lcem_scene_interpolate_from(cur->s, sc->s, &err);
        if (prev) { /* the coarser level is done: free it now, not at the next collection */
            lcem_lua_scene_release(L, prev);
            lua_remove(L, -2);
        }
        prev = cur;
        if (rc) return level_fail(L, ri, rc, "failed", at, "scene:solve '%s': level %dx%d: %s", so->stage_name, cells, err.msg);
        lcem_rec_solve *r = &host->record.solves[ri];
        lcem_rec_level *lv = &r->level[k];
        lv->cells[0] = cells[0];
        lv->cells[1] = cells[1];
        lv->gtol = coarse_gtol;
        lv->energy = NAN;
        double left = so->max_time > 0 ? so->max_time - (now_s() - t0) : 0;
        if (spent || (so->max_time > 0 && left <= 0)) {
            spent = 1;
            snprintf(lv->status, sizeof lv->status, "skipped");
            continue;
        }
        if (host->interrupted)
            return level_fail(L, ri, LCEM_STOP_INTERRUPTED, "interrupted", at, LCEM_LUA_INTERRUPTED_MSG " during '%s' (level %dx%d)%s",
                              so->stage_name, cells, "");
        lcem_solve_opts lo = *so;
        snprintf(name, sizeof name, "%s (level %d/%d, %dx%d)", so->stage_name, k + 1, nlev, cells[0], cells[1]);
        lo.stage_name = name;
        lo.gtol = coarse_gtol;
        lo.max_time = so->max_time > 0 ? left : 0;
        lo.history_csv = NULL;
        lo.progress = 0;
        lo.checkpoint = NULL;
        lcem_solve_result res;
        memset(&res, 0, sizeof res);
        host->running = cur->s;
        rc = lcem_scene_solve(cur->s, &lo, &res, &err);
        host->running = NULL;
        r = &host->record.solves[ri];
        lv = &r->level[k];
        if (rc < 0 && rc >= LCEM_ERR_INTERNAL)
            return level_fail(L, ri, rc, host->interrupted ? "interrupted" : "failed", at,
                              "scene:solve '%s': level %dx%d: %s", so->stage_name, cells, err.msg);
        int status = res.solver.status != 0 ? res.solver.status : rc;
        if (host->interrupted) status = LCEM_STOP_INTERRUPTED;
        snprintf(lv->status, sizeof lv->status, "%s", lcem_lua_status_key(status));
        lv->iterations = res.solver.iterations;
        lv->evaluations = res.solver.evaluations;
        lv->hessians = res.solver.hessians;
        lv->wall_time = res.wall_time;
        lv->energy = res.energy.total;
        r->total_iterations += lv->iterations;
        r->total_evaluations += lv->evaluations;
        r->total_hessians += lv->hessians;
        if (host->interrupted)
            return level_fail(L, ri, LCEM_STOP_INTERRUPTED, "interrupted", at, LCEM_LUA_INTERRUPTED_MSG " during '%s' (level %dx%d)%s",
                              so->stage_name, cells, "");
        if (so->progress)
            fprintf(stderr, "lcem: %s: %s, %ld iterations, %.2f s, E = %.10e J\n", name, lv->status, lv->iterations,
                    lv->wall_time, lv->energy);
        if (status < 0)
            fprintf(stderr, "lcem: warning: %s: %s ended %s%s%s; continuing on the finer mesh\n", at, name, lv->status,
                    res.solver.message[0] ? ": " : "", res.solver.message);
        if (status == LCEM_STOP_TIME) spent = 1;
    }
    int rc = lcem_scene_refine_from(sc->s, prev->s, &err);
    lcem_lua_scene_release(L, prev);
    lua_settop(L, base);
    if (rc) return level_fail(L, ri, rc, "failed", at, "scene:solve '%s': level %dx%d: %s", so->stage_name, sc->opts.cells, err.msg);
    return spent;
}

int lcem_lua_scene_solve(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    lcem_lua_host *host = sc->host;
    char at[LCEM_LUA_WHERE_MAX], val[64];
    lcem_lua_where(L, 1, at, sizeof at);
    if (lua_type(L, 2) != LUA_TTABLE)
        return RAISE_AT(L, at, "scene:solve: expects a table { backend = \"...\", gtol = ..., ... }, got %s",
                        lcem_lua_describe(L, 2, val, sizeof val));
    lua_settop(L, 2);
    lcem_lua_params *sp = lcem_lua_params_new(L, lcem_solve_schema, LCEM_SOLVE_NKEYS, "scene:solve"); /* 3 */
    lcem_lua_params_read(L, sp, 2, NULL, 0, at);
    const char *backend = sp->values[LCEM_SOLVE_BACKEND].s;
    const lcem_solver_ops *ops;
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_registry_solver(host->registry, backend, &ops, &err)) return RAISE_AT(L, at, "scene:solve: %s", err.msg);
    if (ops->n_params > 32) return RAISE_AT(L, at, "scene:solve: backend '%s' has more than 32 parameters", backend);
    char owner[LCEM_LUA_OWNER_MAX];
    snprintf(owner, sizeof owner, "backend '%s' options", ops->name);
    lua_getfield(L, 2, "options"); /* 4 */
    lcem_lua_params *p = lcem_lua_params_new(L, ops->params, ops->n_params, owner); /* 5 */
    lcem_lua_params_read(L, p, 4, NULL, 1, at);
    double c[2] = {0.5 * sc->opts.size[0], 0.5 * sc->opts.size[1]};
    if (lcem_lua_params_bind(p, L, c, &err)) return RAISE_AT(L, at, "scene:solve: %s", err.msg);

    lcem_solve_opts so = {.backend = ops, .backend_values = p->values};
    lcem_solve_opts_set(&so, sp->values, sp->given);
    double coarse_gtol = so.coarse_gtol > 0 ? so.coarse_gtol : so.gtol;
    so.history_csv = sp->values[LCEM_SOLVE_HISTORY].s;
    so.progress = sp->values[LCEM_SOLVE_PROGRESS].i && !host->quiet;
    int nlev = so.levels > 0 ? so.levels : sc->opts.levels;
    if (host->check_mode) nlev = 1; /* lcem check compares derivatives on the given mesh only */
    lcem_lua_check_levels(L, nlev, sc->opts.cells, sc->curved, "scene:solve", at);
    char stage[128];
    const char *name = sp->values[LCEM_SOLVE_NAME].s;
    snprintf(stage, sizeof stage, "%s", name ? name : "");
    if (!name) snprintf(stage, sizeof stage, "stage %zu", host->record.n_solves + 1);
    so.stage_name = stage;
    so.checkpoint = host->checkpoint_every > 0 ? host->checkpoint : NULL;
    so.checkpoint_every = host->checkpoint_every;
    int restarted_here = 0;
    if (host->restart && !host->restarted) {
        /* --restart: this stage starts from the checkpoint if it is the one
         * the checkpoint was taken in (earlier stages run as usual) */
        char ck_stage[128];
        long ck_it = 0;
        lcem_scene_counts cnt;
        if (lcem_scene_counts_get(sc->s, &cnt, &err) < 0) return RAISE_AT(L, at, "scene:solve: %s", err.msg);
        lcem_scene *probe = sc->s;
        double *save = malloc(sizeof(double) * 3 * (size_t)cnt.control_points);
        if (!save) return RAISE_AT(L, at, "scene:solve: out of memory");
        memcpy(save, lcem_scene_x(probe), sizeof(double) * 3 * (size_t)cnt.control_points);
        int rrc = lcem_scene_read_checkpoint(probe, host->restart, ck_stage, sizeof ck_stage, &ck_it, &err);
        if (rrc < 0) {
            free(save);
            return RAISE_AT(L, at, "scene:solve: --restart: %s", err.msg);
        }
        if (strcmp(ck_stage, stage) == 0) {
            host->restarted = 1;
            restarted_here = 1; /* the checkpoint is of the final level: no coarse levels */
            if (lcem_scene_apply_constraints(probe, &err) < 0) {
                free(save);
                return RAISE_AT(L, at, "scene:solve: --restart: %s", err.msg);
            }
            if (!host->quiet)
                fprintf(stderr, "lcem: stage '%s' restarts from %s (iteration %ld)\n", stage, host->restart, ck_it);
        } else {
            memcpy(lcem_scene_x(probe), save, sizeof(double) * 3 * (size_t)cnt.control_points);
        }
        free(save);
    }

    /* The record entry first (its memory is host-owned, not on this stack). */
    lcem_run_record *rec = &host->record;
    rec->solves = lcem_lua_grow(L, rec->solves, &rec->n_solves, sizeof *rec->solves);
    size_t ri = rec->n_solves - 1;
    lcem_rec_solve *r = &rec->solves[ri];
    r->scene = sc->record;
    snprintf(r->stage, sizeof r->stage, "%s", stage);
    snprintf(r->backend, sizeof r->backend, "%s", ops->name);
    r->opt_spec = ops->params;
    r->n_opts = ops->n_params;
    for (size_t k = 0; k < ops->n_params; k++) {
        r->opts[k] = p->values[k];
        if (ops->params[k].type == LCEM_PARAM_ENUM) {
            snprintf(r->opt_enum[k], sizeof r->opt_enum[k], "%s", p->values[k].s ? p->values[k].s : "");
            r->opts[k].s = NULL;
        }
    }
    r->gtol = so.gtol;
    r->ftol = so.ftol;
    r->max_iter = so.max_iter;
    r->max_evals = so.max_evals;
    r->max_time = so.max_time;
    snprintf(r->history, sizeof r->history, "%s", so.history_csv ? so.history_csv : "");
    snprintf(r->status, sizeof r->status, "running");
    if (restarted_here) nlev = 1;
    r->n_levels = nlev;
    r->level[nlev - 1].cells[0] = sc->opts.cells[0];
    r->level[nlev - 1].cells[1] = sc->opts.cells[1];
    r->level[nlev - 1].gtol = so.gtol;

    double t0 = now_s();
    int rc;
    lcem_solve_result res;
    memset(&res, 0, sizeof res);
    if (host->check_mode) {
        int bad = 0;
        rc = lcem_scene_check(sc->s, host->check_out ? host->check_out : stdout, &bad, &err);
        r = &rec->solves[ri];
        r->check_bad = bad;
        host->n_check_bad += bad;
        r->wall_time = now_s() - t0;
        if (rc < 0) {
            snprintf(r->status, sizeof r->status, "failed");
            r->code = rc;
            snprintf(r->message, sizeof r->message, "%s", err.msg);
            return RAISE_AT(L, at, "scene:solve (check): %s", err.msg);
        }
        snprintf(r->status, sizeof r->status, "checked");
        snprintf(r->level[0].status, sizeof r->level[0].status, "checked");
        snprintf(r->message, sizeof r->message, "%d bad comparison%s", bad, bad == 1 ? "" : "s");
        lcem_eval_result ev;
        memset(&ev, 0, sizeof ev);
        double *g = lcem_lua_grad_buffer(L, sc);
        if (lcem_scene_evaluate(sc->s, &ev, g, &err)) return RAISE_AT(L, at, "scene:solve (check): %s", err.msg);
        lua_pop(L, 1);
        lcem_lua_push_energy(L, sc, &ev, &r->energy);
        push_result(L, r, lua_gettop(L));
        return 1;
    }

    if (nlev > 1 && solve_coarse_levels(L, sc, &so, coarse_gtol, nlev, ri, t0, at)) {
        /* the time budget went on the coarse levels: the refined point is the result */
        r = &rec->solves[ri];
        lcem_rec_level *lv = &r->level[nlev - 1];
        lv->cells[0] = sc->opts.cells[0];
        lv->cells[1] = sc->opts.cells[1];
        snprintf(lv->status, sizeof lv->status, "skipped");
        lcem_eval_result ev;
        memset(&ev, 0, sizeof ev);
        double *g = lcem_lua_grad_buffer(L, sc);
        if (lcem_scene_evaluate(sc->s, &ev, g, &err)) return RAISE_AT(L, at, "scene:solve '%s': %s", stage, err.msg);
        lua_pop(L, 1);
        lv->energy = ev.total;
        r = &rec->solves[ri];
        r->wall_time = now_s() - t0;
        snprintf(r->status, sizeof r->status, "%s", lcem_lua_status_key(LCEM_STOP_TIME));
        r->code = LCEM_STOP_TIME;
        snprintf(r->message, sizeof r->message, "max_time = %g s spent on the coarse levels", so.max_time);
        lcem_lua_push_energy(L, sc, &ev, &r->energy);
        push_result(L, r, lua_gettop(L));
        return 1;
    }
    if (nlev > 1 && so.max_time > 0) so.max_time = fmax(so.max_time - (now_s() - t0), 1e-3);

    host->running = sc->s;
    rc = lcem_scene_solve(sc->s, &so, &res, &err);
    host->running = NULL;
    r = &rec->solves[ri];
    r->wall_time = nlev > 1 ? now_s() - t0 : res.wall_time > 0 ? res.wall_time : now_s() - t0;
    if (rc < 0 && rc >= LCEM_ERR_INTERNAL) { /* an lcem error, not a backend status */
        snprintf(r->status, sizeof r->status, "%s", host->interrupted ? "interrupted" : "failed");
        r->code = rc;
        snprintf(r->message, sizeof r->message, "%s", err.msg);
        if (host->interrupted) return RAISE_AT(L, at, "%s during '%s'", LCEM_LUA_INTERRUPTED_MSG, stage);
        return RAISE_AT(L, at, "scene:solve '%s' (%s): %s", stage, ops->name, err.msg);
    }
    int status = res.solver.status != 0 ? res.solver.status : rc;
    if (host->interrupted) status = LCEM_STOP_INTERRUPTED;
    snprintf(r->status, sizeof r->status, "%s", lcem_lua_status_key(status));
    r->code = status;
    r->iterations = res.solver.iterations;
    r->evaluations = res.solver.evaluations;
    r->hessians = res.solver.hessians;
    r->total_iterations += r->iterations;
    r->total_evaluations += r->evaluations;
    r->total_hessians += r->hessians;
    {
        lcem_rec_level *lv = &r->level[nlev - 1];
        lv->cells[0] = sc->opts.cells[0];
        lv->cells[1] = sc->opts.cells[1];
        snprintf(lv->status, sizeof lv->status, "%s", r->status);
        lv->iterations = r->iterations;
        lv->evaluations = r->evaluations;
        lv->hessians = r->hessians;
        lv->wall_time = res.wall_time;
        lv->energy = res.energy.total;
    }
    for (int e = 0; e < 4; e++)
        for (int c = 0; c < 3; c++) r->reaction[e][c] = res.reaction[e][c];
    r->have_reaction = 1;
    snprintf(r->message, sizeof r->message, "%s", res.solver.message[0] ? res.solver.message : (rc < 0 ? err.msg : ""));
    lcem_lua_push_energy(L, sc, &res.energy, &r->energy);
    push_result(L, r, lua_gettop(L));
    lua_pushinteger(L, res.inadmissible); /* trial points the backend backed off from */
    lua_setfield(L, -2, "inadmissible");
    if (host->interrupted) return RAISE_AT(L, at, "%s during '%s'", LCEM_LUA_INTERRUPTED_MSG, stage);
    if (status < 0)
        fprintf(stderr, "lcem: warning: %s: stage '%s' (%s) ended %s%s%s\n", at, stage, ops->name, r->status,
                r->message[0] ? ": " : "", r->message);
    return 1;
}

