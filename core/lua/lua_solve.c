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

#include "plugin/plugin_loader.h"
#include "solve/check.h"
#include "solve/solve.h"

#include <lauxlib.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* result.second_order = { checked, method, note, eigenvalues = {...},
 * lambda_min, tolerance, index, minimum, certain, deflated, time,
 * certified, certified_bound } and
 * result.escapes = { { iteration, lambda, mode, sign, step, energy_before,
 * energy_after, evaluations }, ... } */
static void push_second_order(lua_State *L, const lcem_rec_solve *r)
{
    const lcem_second_order *so = &r->second_order;
    lua_createtable(L, 0, 13);
    lua_pushboolean(L, so->checked);
    lua_setfield(L, -2, "checked");
    lua_pushstring(L, so->method_name);
    lua_setfield(L, -2, "method");
    lua_pushstring(L, so->note);
    lua_setfield(L, -2, "note");
    lua_createtable(L, so->k, 0);
    for (int k = 0; so->checked && k < so->k; k++) {
        lua_pushnumber(L, so->lam[k]);
        lua_rawseti(L, -2, k + 1);
    }
    lua_setfield(L, -2, "eigenvalues");
    if (so->checked) {
        lua_pushnumber(L, so->lam[0]);
        lua_setfield(L, -2, "lambda_min");
        lua_pushnumber(L, so->tol);
        lua_setfield(L, -2, "tolerance");
        lua_pushinteger(L, so->index);
        lua_setfield(L, -2, "index");
    }
    lua_pushboolean(L, so->minimum);
    lua_setfield(L, -2, "minimum");
    lua_pushboolean(L, so->certain);
    lua_setfield(L, -2, "certain");
    lua_pushboolean(L, so->deflated);
    lua_setfield(L, -2, "deflated");
    lua_pushnumber(L, so->time);
    lua_setfield(L, -2, "time");
    lua_pushboolean(L, so->certified);
    lua_setfield(L, -2, "certified");
    if (so->certified) {
        lua_pushnumber(L, so->certified_bound);
        lua_setfield(L, -2, "certified_bound");
    }
    lua_setfield(L, -2, "second_order");
    lua_createtable(L, r->n_escapes, 0);
    for (int k = 0; k < r->n_escapes; k++) {
        const lcem_escape_event *e = &r->escape[k];
        lua_createtable(L, 0, 8);
        lua_pushinteger(L, e->iteration);
        lua_setfield(L, -2, "iteration");
        lua_pushnumber(L, e->lambda);
        lua_setfield(L, -2, "lambda");
        lua_pushinteger(L, e->mode);
        lua_setfield(L, -2, "mode");
        lua_pushinteger(L, e->sign);
        lua_setfield(L, -2, "sign");
        lua_pushnumber(L, e->step);
        lua_setfield(L, -2, "step");
        lua_pushnumber(L, e->f_before);
        lua_setfield(L, -2, "energy_before");
        lua_pushnumber(L, e->f_after);
        lua_setfield(L, -2, "energy_after");
        lua_pushinteger(L, e->evaluations);
        lua_setfield(L, -2, "evaluations");
        lua_rawseti(L, -2, k + 1);
    }
    lua_setfield(L, -2, "escapes");
    lua_pushinteger(L, r->backend_runs);
    lua_setfield(L, -2, "backend_runs");
    lua_pushnumber(L, r->gnorm_floor);
    lua_setfield(L, -2, "gnorm_floor");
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
        lua_pushinteger(L, lv->elements);
        lua_setfield(L, -2, "elements");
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
    push_second_order(L, r);
}

/* result.timing = { gradients, gradient_time, gradient_cpu, ... }: where
 * the final level's wall time went (solve.h, lcem_solve_timing). */
static void push_timing(lua_State *L, const lcem_solve_timing *t)
{
    const struct {
        const char *key;
        long v;
    } count[] = {
        {"gradients", t->gradients},           {"energies", t->energies},
        {"hessians", t->hessians},             {"hess_applies", t->hess_applies},
        {"precond_setups", t->precond_setups}, {"precond_applies", t->precond_applies},
    };
    const struct {
        const char *key;
        double v;
    } secs[] = {
        {"gradient_time", t->gradient_time},
        {"gradient_cpu", t->gradient_cpu},
        {"energy_time", t->energy_time},
        {"hessian_time", t->hessian_time},
        {"hess_apply_time", t->hess_apply_time},
        {"precond_setup_time", t->precond_setup_time},
        {"precond_apply_time", t->precond_apply_time},
        {"review_time", t->review_time},
        {"history_start", t->history_start},
    };
    lua_createtable(L, 0, (int)(LCEM_LUA_COUNT(count) + LCEM_LUA_COUNT(secs)));
    for (size_t k = 0; k < LCEM_LUA_COUNT(count); k++) {
        lua_pushinteger(L, count[k].v);
        lua_setfield(L, -2, count[k].key);
    }
    for (size_t k = 0; k < LCEM_LUA_COUNT(secs); k++) {
        lua_pushnumber(L, secs[k].v);
        lua_setfield(L, -2, secs[k].key);
    }
    lua_setfield(L, -2, "timing");
}

/* A line for the host (a warning, or info under progress). */
static void say(lcem_lua_host *host, const char *stage, int level, const char *fmt, ...) LCEM_PRINTF(4, 5);
static void say(lcem_lua_host *host, const char *stage, int level, const char *fmt, ...)
{
    if (!host->events) return;
    char text[LCEM_ERROR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    host->events(host->events_ud, &(lcem_event){.kind = LCEM_EVENT_LOG, .stage = stage, .level = level, .text = text});
}

/* Push the energy at the scene's configuration and the result table of
 * record entry ri; returns 1 (the result on the stack). */
static int push_outcome(lua_State *L, lcem_lua_scene *sc, size_t ri, const lcem_eval_result *ev)
{
    lcem_rec_solve *r = &sc->host->record.solves[ri];
    lcem_lua_push_energy(L, sc, ev, &r->energy);
    push_result(L, r, lua_gettop(L));
    return 1;
}

/* `lcem check`: a Taylor test of every term instead of a solve. */
static int check_stage(lua_State *L, lcem_lua_scene *sc, size_t ri, const char *at)
{
    lcem_lua_host *host = sc->host;
    lcem_error err;
    lcem_error_clear(&err);
    lcem_check_result cr;
    int bad = 0;
    int rc = lcem_scene_check(sc->s, &cr, &bad, &err);
    lcem_rec_solve *r = &host->record.solves[ri];
    r->check_bad = bad;
    host->n_check_bad += bad;
    r->wall_time = cr.wall_time;
    if (rc < 0) {
        lcem_record_solve_failed(r, rc, "failed", err.msg);
        return RAISE_AT(L, at, "scene:solve (check): %s", err.msg);
    }
    if (host->check_report)
        for (int t = 0; t < cr.nterms; t++) host->check_report(host->events_ud, &cr, t);
    snprintf(r->status, sizeof r->status, "checked");
    r->n_levels = 1;
    r->level[0] = (lcem_rec_level){.cells = {sc->opts.cells[0], sc->opts.cells[1]}, .status = "checked", .gtol = r->gtol};
    snprintf(r->message, sizeof r->message, "%d bad comparison%s", bad, bad == 1 ? "" : "s");
    lcem_eval_result ev;
    if (lcem_scene_evaluate(sc->s, &ev, NULL, &err)) return RAISE_AT(L, at, "scene:solve (check): %s", err.msg);
    return push_outcome(L, sc, ri, &ev);
}

/* The solve options from the table at t: the core's schema, then the
 * backend's; both parameter objects stay pushed (three values: so points
 * into them).  Raises on bad input. */
void lcem_lua_solve_options(lua_State *L, lcem_lua_scene *sc, int t, lcem_solve_opts *so, char stage[128],
                            const char *at)
{
    lcem_lua_host *host = sc->host;
    t = lua_absindex(L, t);
    lcem_lua_params *sp = lcem_lua_params_new(L, lcem_solve_schema, LCEM_SOLVE_NKEYS, "scene:solve");
    lcem_lua_params_read(L, sp, t, NULL, 0, at);
    const char *backend = sp->values[LCEM_SOLVE_BACKEND].s;
    const lcem_solver_ops *ops;
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_registry_solver(host->registry, backend, &ops, &err)) RAISE_AT(L, at, "scene:solve: %s", err.msg);
    if (ops->n_params > 32) RAISE_AT(L, at, "scene:solve: backend '%s' has more than 32 parameters", backend);
    char owner[LCEM_LUA_OWNER_MAX];
    snprintf(owner, sizeof owner, "backend '%s' options", ops->name);
    lua_getfield(L, t, "options");
    int opt = lua_gettop(L);
    lcem_lua_params *p = lcem_lua_params_new(L, ops->params, ops->n_params, owner);
    lcem_lua_params_read(L, p, opt, NULL, 1, at);
    double c[2] = {0.5 * sc->opts.size[0], 0.5 * sc->opts.size[1]};
    if (sc->loop) lcem_scene_probe_point(sc->s, c); /* as the terms' (lcem_lua_scene_bind_params) */
    if (lcem_lua_params_bind(p, L, c, &err)) RAISE_AT(L, at, "scene:solve: %s", err.msg);
    *so = (lcem_solve_opts){.backend = ops, .backend_values = p->values};
    lcem_solve_opts_set(so, sp->values, sp->given);
    so->history_csv = sp->values[LCEM_SOLVE_HISTORY].s;
    so->progress = sp->values[LCEM_SOLVE_PROGRESS].i && !host->quiet;
    const char *name = sp->values[LCEM_SOLVE_NAME].s;
    if (name)
        snprintf(stage, 128, "%s", name);
    else
        snprintf(stage, 128, "stage %zu", host->record.n_solves + 1);
    so->stage_name = stage;
    so->checkpoint = host->checkpoint_every > 0 ? host->checkpoint : NULL;
    so->checkpoint_every = host->checkpoint_every;
    so->restart = host->restart && !host->restarted ? host->restart : NULL;
    so->events = host->events;
    so->events_ud = host->events_ud;
    so->stop = &host->interrupted;
}

/* The level a SIGINT stopped, for the message (" (level 30x12)" or ""). */
static void interrupted_level(const lcem_solve_result *res, char *buf, size_t size)
{
    buf[0] = '\0';
    for (int k = 0; k + 1 < res->n_levels; k++)
        if (res->level[k].status == LCEM_STOP_INTERRUPTED)
            snprintf(buf, size, " (level %dx%d)", res->level[k].cells[0], res->level[k].cells[1]);
}

static int scene_solve(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    lcem_lua_host *host = sc->host;
    char at[LCEM_LUA_WHERE_MAX], stage[128];
    lcem_lua_where(L, 1, at, sizeof at);
    lcem_lua_expect_table(L, 2, "scene:solve", "{ backend = \"...\", gtol = ..., ... }", at);
    lua_settop(L, 2);
    lcem_lua_check_interrupt(L, host, "scene:solve", at);
    lcem_solve_opts so;
    lcem_lua_solve_options(L, sc, 2, &so, stage, at);
    so.origin = at;
    int nlev = so.levels > 0 ? so.levels : sc->opts.levels;
    lcem_error err;
    lcem_error_clear(&err);
    if (sc->loop && lcem_scene_levels_check(sc->s, nlev, &err)) RAISE_AT(L, at, "scene:solve: %s", err.msg);
    if (!host->check_mode && !sc->loop) lcem_lua_check_levels(L, nlev, sc->opts.cells, sc->curved, "scene:solve", at);
    int ri;
    if (lcem_record_add_solve(&host->record, sc->record, stage, &so, &ri, &err)) return luaL_error(L, "lcem: %s", err.msg);
    if (host->check_mode) return check_stage(L, sc, (size_t)ri, at);

    lcem_lua_scene_set_thread(L, sc, 1); /* the clones of the levels call the field functions again */
    lcem_solve_result res;
    host->running = sc->s;
    int rc = lcem_scene_solve(sc->s, &so, &res, &err);
    host->running = NULL;
    if (res.restarted) host->restarted = 1;
    lcem_rec_solve *r = &host->record.solves[ri];
    if (rc < 0 && rc >= LCEM_ERR_INTERNAL) { /* an lcem error, not a backend status */
        lcem_record_solve_failed(r, rc, host->interrupted ? "interrupted" : "failed", err.msg);
        if (host->interrupted) return RAISE_AT(L, at, "%s during '%s'", lcem_lua_interrupt_text(host), stage);
        return RAISE_AT(L, at, "scene:solve '%s' (%s): %s", stage, so.backend->name, err.msg);
    }
    int status = host->interrupted ? LCEM_STOP_INTERRUPTED : rc;
    lcem_record_solve_result(r, sc->s, status, &res, rc < 0 ? err.msg : "");
    push_outcome(L, sc, (size_t)ri, &res.energy);
    lua_pushinteger(L, res.inadmissible); /* trial points the backend backed off from */
    lua_setfield(L, -2, "inadmissible");
    push_timing(L, &res.timing);
    if (res.have_reaction) {
        lcem_lua_push_reactions(L, sc->s, res.reaction);
        lua_setfield(L, -2, "reactions");
    }
    if (host->interrupted) {
        char lv[64];
        interrupted_level(&res, lv, sizeof lv);
        return RAISE_AT(L, at, "%s during '%s'%s", lcem_lua_interrupt_text(host), stage, lv);
    }
    if (status < 0 || status == LCEM_STOP_SADDLE)
        say(host, stage, 1, "%s: stage '%s' (%s) ended %s%s%s", at, stage, so.backend->name, r->status,
            r->message[0] ? ": " : "", r->message);
    return 1;
}

/* ---- documentation ------------------------------------------------------------- */

static const lcem_lua_result_doc solve_result[] = {
    {"status", "string", "",
     "why it stopped: one of the status keys (listed with lcem.api().statuses; a failure \"failed-...\" is "
     "returned, not raised), or \"checked\" under `lcem check`"},
    {"code", "integer", "1", "the same as a number (lcem/solver.h: > 0 a stop reason, < 0 a failure)"},
    {"message", "string", "", "the backend's last word"},
    {"stage", "string", "", "the stage's name"},
    {"backend", "string", "", "the backend's name"},
    {"iterations", "integer", "1", "iterations of the final level"},
    {"evaluations", "integer", "1", "energy-and-gradient evaluations of the final level"},
    {"hessians", "integer", "1", "Hessian assemblies of the final level"},
    {"inadmissible", "integer", "1", "trial points with an inverted element the backend backed off from"},
    {"wall_time", "number", "s", "the whole call"},
    {"timing.gradients", "integer", "1",
     "where the final level's wall time went, each host service timed around its calls: energy-and-gradient "
     "evaluations (the backend's, and the monitor's for its history row)"},
    {"timing.gradient_time", "number", "s",
     "wall time in them: gradient_time / gradients is the cost of one gradient in this run"},
    {"timing.gradient_cpu", "number", "s", "process CPU time (all threads) in them"},
    {"timing.energies", "integer", "1", "energy-only evaluations"},
    {"timing.energy_time", "number", "s", "wall time in them"},
    {"timing.hessians", "integer", "1", "Hessian-model assemblies (a backend's own, and hess_setup's)"},
    {"timing.hessian_time", "number", "s", "wall time in them"},
    {"timing.hess_applies", "integer", "1", "products with the set-up Hessian model (hess_apply)"},
    {"timing.hess_apply_time", "number", "s", "wall time in them"},
    {"timing.precond_setups", "integer", "1",
     "multigrid set-ups (the hierarchy on the first, the level operators, smoothers and coarsest factor on each)"},
    {"timing.precond_setup_time", "number", "s", "wall time in them"},
    {"timing.precond_applies", "integer", "1", "multigrid cycles (precond_apply)"},
    {"timing.precond_apply_time", "number", "s", "wall time in them"},
    {"timing.review_time", "number", "s",
     "after the backend returned: the final point's energy, the stall review, the second-order check and the "
     "saddle escapes (the backend's own work is the level's wall time minus all these)"},
    {"timing.history_start", "number", "s",
     "from the call's start to the final level's clock start (its history's wall_s = 0): the problem's set-up "
     "(patterns, constraints) and, with levels, the coarse levels and transfers; history wall_s + history_start is "
     "the time since the call began"},
    {"gnorm", "number", "1", "the stopping rule's gradient norm at the final point (relative to sigma)"},
    {"admissible", "boolean", "", "false if the final point has an inverted element"},
    {"energy.total", "number", "J", "the total energy at the final point"},
    {"energy.terms.<label>", "number", "J", "each term's energy at the final point"},
    {"energy.penalty", "number", "J", "the penalty of weakly imposed edges at the final point (0 with strong edges)"},
    {"energy.gnorm", "number", "1", "as gnorm"},
    {"energy.admissible", "boolean", "", "as admissible"},
    {"reactions.<edge>", "{Fx, Fy, Fz}", "N",
     "the total force each prescribed edge (on a mesh: each prescribed boundary, by name) exerts on the sheet at "
     "the final point (scene:reactions)"},
    {"total_iterations", "integer", "1", "iterations over all levels"},
    {"total_evaluations", "integer", "1", "evaluations over all levels"},
    {"total_hessians", "integer", "1", "Hessian assemblies over all levels"},
    {"levels[].cells", "{nx, ny}", "1", "each mesh level, coarsest first (one entry without continuation); {0, 0} on an unstructured mesh"},
    {"levels[].elements", "integer", "1", "an unstructured mesh's level: its triangles (the given mesh refined exactly); 0 on the rectangle"},
    {"levels[].status", "string", "", "the level's status (\"skipped\" once the time budget is spent)"},
    {"levels[].iterations", "integer", "1", "the level's iterations"},
    {"levels[].evaluations", "integer", "1", "the level's evaluations"},
    {"levels[].hessians", "integer", "1", "the level's Hessian assemblies"},
    {"levels[].gtol", "number", "1", "the level's stopping bound"},
    {"levels[].wall_time", "number", "s", "the level's backend run"},
    {"levels[].energy", "number", "J", "the energy at the level's final point"},
    {"second_order.checked", "boolean", "", "the second-order check ran at the final point (option second_order)"},
    {"second_order.method", "string", "", "the eigensolver that ran (shift-invert Lanczos, LOBPCG, and on what)"},
    {"second_order.note", "string", "", "a fallback and why (e.g. no Hessian: gradient differences), or absent"},
    {"second_order.eigenvalues", "{lambda, ...}", "N/m^3",
     "the smallest eigenvalues of the constrained Hessian (lumped-mass metric), ascending"},
    {"second_order.lambda_min", "number", "N/m^3", "the smallest of them"},
    {"second_order.tolerance", "number", "N/m^3", "an eigenvalue below -tolerance is negative curvature"},
    {"second_order.index", "integer", "1", "eigenvalues found below -tolerance"},
    {"second_order.minimum", "boolean", "", "true: a certified local minimum"},
    {"second_order.certain", "boolean", "", "false if the eigensolver did not converge"},
    {"second_order.deflated", "boolean", "", "the six rigid-body motions of an unsupported sheet (gauge = \"none\") were removed"},
    {"second_order.time", "number", "s", "the check's own time"},
    {"second_order.certified", "boolean", "",
     "H + tol M had a Cholesky factor: proven that no eigenvalue is below -certified_bound"},
    {"second_order.certified_bound", "number", "N/m^3",
     "with certified: saddle_tol sigma/A plus the factorisation's rounding bound"},
    {"escapes[].iteration", "integer", "1", "each saddle escape: the iteration count at the saddle"},
    {"escapes[].lambda", "number", "N/m^3", "the eigenvalue of the mode followed"},
    {"escapes[].mode", "integer", "1", "the index of the mode followed (0 = lambda_min's)"},
    {"escapes[].sign", "integer", "1", "+1 or -1: the direction along the mode that lowered the energy"},
    {"escapes[].step", "number", "m", "the length of the escape step"},
    {"escapes[].energy_before", "number", "J", "the energy at the saddle"},
    {"escapes[].energy_after", "number", "J", "the energy after the step"},
    {"escapes[].evaluations", "integer", "1", "evaluations of the escape's line search"},
    {"backend_runs", "integer", "1", "backend runs of the final level (1 + the escapes followed by a new run)"},
    {"gnorm_floor", "number", "1", "the gradient norm's rounding floor measured at a stall (0 where none was measured)"},
    {"bad", "integer", "1", "under `lcem check` only: the failed comparisons"},
};

static const lcem_lua_fn_doc fns[] = {
    {.name = "solve", .fn = scene_solve,
     .call = "scene:solve{ backend = \"newton\", gtol = 1e-8, ... } -> result",
     .doc = "Minimise the energy from the current configuration with a backend (`lcem plugins` lists them and "
            "their options; docs/backends.md compares them); the best point becomes the scene's "
            "configuration, also when the backend fails.  The stopping rule is the same for every backend: "
            "the gradient norm relative to sigma, the largest stress scale of the terms (a membrane's mu_t) "
            "unless the scene sets stress_scale.  levels = N > 1 solves coarse-to-fine: on cells / 2^(N-1) "
            "first, each finer level from the exact refinement of the coarser result, the scene's own mesh "
            "last (cells divisible by 2^(N-1), a flat reference); max_time is the budget of all levels.  A "
            "backend failure is returned (status \"failed-...\"), a failure of lcem itself (a callback error, "
            "bad constraints) raises, and so does SIGINT after keeping the best point.  Under `lcem check` it "
            "runs a finite-difference check of every term instead.",
     .keys = lcem_solve_schema, .nkeys = LCEM_SOLVE_NKEYS, .result = solve_result,
     .nresult = LCEM_LUA_COUNT(solve_result)},
};

const lcem_lua_fn_list lcem_lua_solve_fns = {fns, LCEM_LUA_COUNT(fns)};
