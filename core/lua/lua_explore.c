/*
 * core/lua/lua_explore.c - scene:explore: the distinct equilibria of a
 * scene by deflated Newton (the algorithm: core/solve/deflation.h; this
 * file only translates).
 *
 *   scene:explore{ max_solutions = 8, starts = { fn, ... },
 *                  deflation = { power = 2, shift = 1 }, gtol = 1e-8,
 *                  max_iter = 100, eigenvalues = 4, min_distance = 1e-6,
 *                  backend = "newton", options = { ... }, output = "dir" }
 *       -> { [1] = { energy = { total, terms, gnorm, admissible }, lam_min,
 *                    index, index_at_least, stability_ok, start, deflated,
 *                    found_by, iterations, mean_z, vtu, csv }, ...,
 *            runs = { { start, deflated, stop, iterations, gnorm }, ... },
 *            newton_iterations, wall_time }
 *
 * Starts are maps fn(X1, X2) -> x, y, z, applied like
 * scene:set_configuration; without starts the current configuration is the
 * one start.  The scene's configuration is the same after the call.
 *
 * scene:perturb{ seed = k, size = 1e-3 }: a reproducible random
 * perturbation of the configuration (core/solve/perturb.h), for many
 * perturbed starts of one case.
 *
 * Everything is validated and every start built before the core runs; the
 * core's result lives in a userdata with __gc while the Lua tables are
 * built (STYLE habit 4).
 */
#include "lua/lua_binding.h"

#include "fem/sample.h"
#include "io/csvout.h"
#include "io/vtu.h"
#include "solve/deflation.h"
#include "solve/perturb.h"
#include "solve/stability.h"

#include <lauxlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EXPLORE_MT "lcem.explore_result"

enum {
    E_MAX, E_STARTS, E_DEFLATION, E_GTOL, E_MAX_ITER, E_EIG, E_MIN_DIST, E_BACKEND, E_OPTIONS, E_OUTPUT, E_MIRROR,
    E_MODES, E_PERTURB, E_MAX_DIST, E_NKEYS
};
enum { D_POWER, D_SHIFT, D_NKEYS };

static const lcem_param_spec explore_schema[E_NKEYS] = {
    [E_MAX] = {.key = "max_solutions", .type = LCEM_PARAM_INT, .unit = "1", .def = 8, .min = 1, .max = 64,
               .doc = "stop after this many distinct equilibria"},
    [E_STARTS] = {.key = "starts", .type = LCEM_PARAM_ANY, .unit = "m",
                  .doc = "a list of maps function(X1, X2) -> x, y, z (as scene:set_configuration), at most 64; "
                         "default: the current configuration"},
    [E_DEFLATION] = {.key = "deflation", .type = LCEM_PARAM_ANY, .unit = "1",
                     .doc = "the deflation operator: a deflation table (below)"},
    [E_GTOL] = {.key = "gtol", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-8, .min = 0, .max = INFINITY,
                .flags = LCEM_PARAM_MIN_OPEN,
                .doc = "a Newton iterate is an equilibrium when the stopping rule's gradient norm is below this"},
    [E_MAX_ITER] = {.key = "max_iter", .type = LCEM_PARAM_INT, .unit = "1", .def = 100, .min = 1, .max = 1000000,
                    .doc = "Newton iterations per run"},
    [E_EIG] = {.key = "eigenvalues", .type = LCEM_PARAM_INT, .unit = "1", .def = 4, .min = 1,
               .max = LCEM_STABILITY_MAX_K,
               .doc = "smallest eigenvalues computed for each equilibrium (its index is counted among them)"},
    [E_MIN_DIST] = {.key = "min_distance", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-6, .min = 0,
                    .max = INFINITY, .flags = LCEM_PARAM_MIN_OPEN,
                    .doc = "two equilibria closer than this (the deflation distance: RMS displacement over "
                           "sqrt of the summed lumped masses) are the same"},
    [E_BACKEND] = {.key = "backend", .type = LCEM_PARAM_STRING, .unit = "1",
                   .doc = "a backend that first minimises from each start (its end point joins the list if it "
                          "is an equilibrium); default: none, Newton only"},
    [E_OPTIONS] = {.key = "options", .type = LCEM_PARAM_ANY, .unit = "1",
                   .doc = "the backend's parameters, as in scene:solve"},
    [E_OUTPUT] = {.key = "output", .type = LCEM_PARAM_STRING, .unit = "1",
                  .doc = "a directory (created if missing): each equilibrium is written to it as equilibrium_<k>.vtu and its grid CSV equilibrium_<k>.csv"},
    [E_MIRROR] = {.key = "mirror", .type = LCEM_PARAM_BOOL, .unit = "1", .def = 0,
                  .doc = "also run from each start reflected through the reference's plane (x3 - X3 -> X3 - x3): "
                         "the mirror image of an up-down symmetric problem"},
    [E_MODES] = {.key = "modes", .type = LCEM_PARAM_INT, .unit = "1", .def = 2, .min = 0, .max = LCEM_STABILITY_MAX_K,
                 .doc = "after the starts, deflated Newton from every equilibrium found, perturbed by +- each of "
                        "its this many lowest eigenvectors (at most eigenvalues; 0: none)"},
    [E_PERTURB] = {.key = "perturbation", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-3, .min = 0,
                   .max = INFINITY, .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                   .doc = "the size of those perturbations: their deflation distance from the equilibrium"},
    [E_MAX_DIST] = {.key = "max_distance", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1, .min = 0, .max = INFINITY,
                    .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                    .doc = "a run farther than this from its start (the deflation distance) has diverged: the "
                           "deflated residual also falls where M tends to shift^s, far from every equilibrium"},
};

static const lcem_param_spec deflation_schema[D_NKEYS] = {
    [D_POWER] = {.key = "power", .type = LCEM_PARAM_REAL, .unit = "1", .def = 2, .min = 0, .max = INFINITY,
                 .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                 .doc = "p of the operator M = prod (d^-p + shift)"},
    [D_SHIFT] = {.key = "shift", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1, .min = 0, .max = INFINITY,
                 .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                 .doc = "the shift of the operator: keeps Newton from converging to infinity"},
};

static const char *const kind_names[] = {
    [LCEM_EXPLORE_START] = "start", [LCEM_EXPLORE_MIRROR] = "mirror", [LCEM_EXPLORE_MODE] = "mode",
};

static const char *const stop_names[] = {
    [LCEM_EXPLORE_CONVERGED] = "converged", [LCEM_EXPLORE_MAXITER] = "max-iter",
    [LCEM_EXPLORE_LINESEARCH] = "line-search", [LCEM_EXPLORE_SINGULAR] = "singular",
    [LCEM_EXPLORE_DUPLICATE] = "duplicate", [LCEM_EXPLORE_BACKEND] = "backend-not-converged",
    [LCEM_EXPLORE_DIVERGED] = "diverged",
};

static int result_gc(lua_State *L)
{
    lcem_explore_result *r = luaL_checkudata(L, 1, EXPLORE_MT);
    lcem_explore_result_free(r);
    return 0;
}

/* The starts (each a Lua-owned array); the configuration is restored. */
static int read_starts(lua_State *L, lcem_lua_scene *sc, int t, const double *starts[64], const char *at)
{
    size_t nfull = 3 * (size_t)lcem_scene_ncontrol(sc->s);
    double *saved = lua_newuserdatauv(L, sizeof(double) * nfull, 0);
    memcpy(saved, lcem_scene_configuration(sc->s), sizeof(double) * nfull);
    lua_getfield(L, t, "starts");
    int st = lua_gettop(L);
    if (lua_isnil(L, st)) {
        double *x = lua_newuserdatauv(L, sizeof(double) * nfull, 0);
        memcpy(x, saved, sizeof(double) * nfull);
        starts[0] = x;
        return 1;
    }
    lua_Integer n = lua_type(L, st) == LUA_TTABLE ? luaL_len(L, st) : 0;
    if (n < 1 || n > 64) return RAISE_AT(L, at, "scene:explore: 'starts' must be a list of 1 to 64 functions");
    for (lua_Integer k = 1; k <= n; k++) {
        if (lua_rawgeti(L, st, k) != LUA_TFUNCTION)
            return RAISE_AT(L, at, "scene:explore: 'starts'[%lld] is a %s, not a function(X1, X2) -> x, y, z",
                            (long long)k, luaL_typename(L, -1));
        int f = lua_gettop(L);
        lua_getfield(L, 1, "set_configuration");
        lua_pushvalue(L, 1);
        lua_pushvalue(L, f);
        if (lua_pcall(L, 2, 0, 0) != LUA_OK) { /* a bad map: the scene as it was, then the error */
            memcpy(lcem_scene_x(sc->s), saved, sizeof(double) * nfull);
            const char *msg = lua_tostring(L, -1);
            return RAISE_AT(L, at, "scene:explore: 'starts'[%lld]: %s", (long long)k, msg ? msg : "(an error object)");
        }
        double *x = lua_newuserdatauv(L, sizeof(double) * nfull, 0);
        memcpy(x, lcem_scene_configuration(sc->s), sizeof(double) * nfull);
        starts[k - 1] = x;
        lua_remove(L, f); /* the array stays on the stack */
    }
    memcpy(lcem_scene_x(sc->s), saved, sizeof(double) * nfull);
    return (int)n;
}

/* Each equilibrium to dir/equilibrium_<k>.vtu and .csv (the grid of scene:write's csv, which
 * lcem.figures draws and a study reads back to compare states; the scene's configuration restored). */
static int write_states(lcem_lua_scene *sc, const lcem_explore_result *r, const char *dir, lcem_error *err)
{
    size_t nfull = 3 * (size_t)lcem_scene_ncontrol(sc->s);
    double *saved = malloc(sizeof(double) * nfull);
    if (!saved) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory");
    memcpy(saved, lcem_scene_configuration(sc->s), sizeof(double) * nfull);
    int rc = LCEM_OK;
    for (int i = 0; i < r->n && !rc; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/equilibrium_%d.vtu", dir, i + 1);
        memcpy(lcem_scene_x(sc->s), r->sol[i].x, sizeof(double) * nfull);
        lcem_sample smp;
        memset(&smp, 0, sizeof smp);
        rc = lcem_scene_sample(sc->s, 1, &smp, err);
        if (!rc) {
            rc = lcem_write_vtu(path, &smp, NULL, err);
            snprintf(path, sizeof path, "%s/equilibrium_%d.csv", dir, i + 1);
            if (!rc) rc = lcem_write_sample_csv(path, &smp, err);
            lcem_sample_free(&smp);
        }
    }
    memcpy(lcem_scene_x(sc->s), saved, sizeof(double) * nfull);
    free(saved);
    return rc;
}

/* The origin's fields into the table on top. */
static void push_origin(lua_State *L, const lcem_explore_origin *o)
{
    lua_pushstring(L, kind_names[o->kind]);
    lua_setfield(L, -2, "origin");
    lua_pushinteger(L, o->start + 1);
    lua_setfield(L, -2, "start");
    if (o->kind != LCEM_EXPLORE_MODE) return;
    lua_pushinteger(L, o->from + 1);
    lua_setfield(L, -2, "from");
    lua_pushinteger(L, o->mode + 1);
    lua_setfield(L, -2, "mode");
    lua_pushinteger(L, o->sign);
    lua_setfield(L, -2, "sign");
}

static void push_equilibrium(lua_State *L, lcem_lua_scene *sc, const lcem_equilibrium *q, const char *dir, int k)
{
    lua_createtable(L, 0, 12);
    lcem_lua_push_energy(L, sc, &q->energy, NULL);
    lua_setfield(L, -2, "energy");
    lua_pushnumber(L, q->lam_min);
    lua_setfield(L, -2, "lam_min");
    lua_pushinteger(L, q->index);
    lua_setfield(L, -2, "index");
    lua_pushboolean(L, q->index_at_least);
    lua_setfield(L, -2, "index_at_least");
    lua_pushboolean(L, q->stability_ok);
    lua_setfield(L, -2, "stability_ok");
    push_origin(L, &q->origin);
    lua_pushinteger(L, q->deflated);
    lua_setfield(L, -2, "deflated");
    lua_pushstring(L, q->by_backend ? "backend" : "newton");
    lua_setfield(L, -2, "found_by");
    lua_pushinteger(L, q->iterations);
    lua_setfield(L, -2, "iterations");
    lua_pushnumber(L, q->mean_z);
    lua_setfield(L, -2, "mean_z");
    if (dir) {
        lua_pushfstring(L, "%s/equilibrium_%d.vtu", dir, k);
        lua_setfield(L, -2, "vtu");
        lua_pushfstring(L, "%s/equilibrium_%d.csv", dir, k);
        lua_setfield(L, -2, "csv");
    }
}

static void push_result(lua_State *L, lcem_lua_scene *sc, const lcem_explore_result *r, const char *dir)
{
    lua_createtable(L, r->n, 4);
    for (int i = 0; i < r->n; i++) {
        push_equilibrium(L, sc, &r->sol[i], dir, i + 1);
        lua_rawseti(L, -2, i + 1);
    }
    lua_createtable(L, r->nruns, 0);
    for (int i = 0; i < r->nruns; i++) {
        const lcem_explore_run *u = &r->run[i];
        lua_createtable(L, 0, 9);
        push_origin(L, &u->origin);
        lua_pushinteger(L, u->deflated);
        lua_setfield(L, -2, "deflated");
        lua_pushstring(L, stop_names[u->stop]);
        lua_setfield(L, -2, "stop");
        lua_pushinteger(L, u->iterations);
        lua_setfield(L, -2, "iterations");
        lua_pushnumber(L, u->gnorm);
        lua_setfield(L, -2, "gnorm");
        lua_rawseti(L, -2, i + 1);
    }
    lua_setfield(L, -2, "runs");
    lua_pushinteger(L, r->newton_iterations);
    lua_setfield(L, -2, "newton_iterations");
    lua_pushnumber(L, r->wall_time);
    lua_setfield(L, -2, "wall_time");
}

/* The settings from the validated values; the backend's options pushed. */
static void read_opts(lua_State *L, lcem_lua_scene *sc, const lcem_lua_params *p, lcem_explore_opts *o,
                      lcem_solve_opts *so, char stage[128], const char *at)
{
    *o = lcem_explore_defaults();
    o->max_solutions = (int)p->values[E_MAX].i;
    o->gtol = p->values[E_GTOL].r;
    o->max_iter = (long)p->values[E_MAX_ITER].i;
    o->eigenvalues = (int)p->values[E_EIG].i;
    o->min_distance = p->values[E_MIN_DIST].r;
    o->mirror = (int)p->values[E_MIRROR].i;
    o->modes = (int)p->values[E_MODES].i;
    o->perturbation = p->values[E_PERTURB].r;
    o->max_distance = p->values[E_MAX_DIST].r;
    lcem_lua_params *dp = lcem_lua_params_new(L, deflation_schema, D_NKEYS, "scene:explore deflation");
    lua_getfield(L, 2, "deflation");
    if (!lua_isnil(L, -1) && lua_type(L, -1) != LUA_TTABLE)
        RAISE_AT(L, at, "scene:explore: 'deflation' must be a table { power = ..., shift = ... }, got a %s",
                 luaL_typename(L, -1));
    lcem_lua_params_read(L, dp, lua_gettop(L), NULL, 1, at);
    o->power = dp->values[D_POWER].r;
    o->shift = dp->values[D_SHIFT].r;
    if (!p->values[E_BACKEND].s) {
        lua_getfield(L, 2, "options");
        if (!lua_isnil(L, -1)) RAISE_AT(L, at, "scene:explore: 'options' given without a 'backend'");
        return;
    }
    /* the backend's run is a scene:solve stage: validated the same way */
    lua_createtable(L, 0, 5);
    lua_pushstring(L, p->values[E_BACKEND].s);
    lua_setfield(L, -2, "backend");
    lua_getfield(L, 2, "options");
    lua_setfield(L, -2, "options");
    lua_pushnumber(L, o->gtol);
    lua_setfield(L, -2, "gtol");
    lua_pushboolean(L, 0);
    lua_setfield(L, -2, "progress");
    lua_pushstring(L, "explore");
    lua_setfield(L, -2, "name");
    lcem_lua_solve_options(L, sc, -1, so, stage, at);
    so->origin = at;
    so->history_csv = NULL;
    so->checkpoint = NULL;
    so->restart = NULL;
    o->backend = so;
}

static int scene_explore(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX], stage[128];
    lcem_lua_where(L, 1, at, sizeof at);
    lcem_lua_expect_table(L, 2, "scene:explore", "{ max_solutions = ..., deflation = { power, shift }, ... }", at);
    lua_settop(L, 2);
    lcem_lua_params *p = lcem_lua_params_new(L, explore_schema, E_NKEYS, "scene:explore");
    lcem_lua_params_read(L, p, 2, NULL, 0, at);
    lcem_explore_opts o;
    lcem_solve_opts so;
    read_opts(L, sc, p, &o, &so, stage, at);
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_explore_opts_check(&o, &err)) return RAISE_AT(L, at, "scene:%s", err.msg);
    const double *starts[64];
    int nstarts = read_starts(L, sc, 2, starts, at);
    const char *dir = p->values[E_OUTPUT].s;

    lcem_explore_result *r = lua_newuserdatauv(L, sizeof *r, 0);
    memset(r, 0, sizeof *r);
    if (luaL_newmetatable(L, EXPLORE_MT)) {
        lua_pushcfunction(L, result_gc);
        lua_setfield(L, -2, "__gc");
    }
    lua_setmetatable(L, -2);
    int res = lua_gettop(L);
    lcem_lua_scene_set_thread(L, sc, 1);
    sc->host->running = sc->s;
    int rc = lcem_scene_explore(sc->s, &o, starts, nstarts, r, &err);
    sc->host->running = NULL;
    if (!rc && dir) rc = write_states(sc, r, dir, &err);
    if (rc) {
        lcem_explore_result_free(r);
        return RAISE_AT(L, at, "scene:%s", err.msg);
    }
    push_result(L, sc, r, dir);
    lua_remove(L, res); /* r is freed by its __gc */
    return 1;
}

/* ---- documentation ---------------------------------------------------------------- */

static const lcem_lua_result_doc explore_result[] = {
    {"[k].energy.total", "number", "J", "the k-th equilibrium's total energy (in the order found)"},
    {"[k].energy.terms.<label>", "number", "J", "its energy per term"},
    {"[k].energy.gnorm", "number", "1", "its stopping-rule gradient norm (below gtol)"},
    {"[k].energy.admissible", "boolean", "", "true (an equilibrium has no inverted element)"},
    {"[k].lam_min", "number", "N/m^3", "the smallest eigenvalue of the constrained Hessian (scene:stability)"},
    {"[k].index", "integer", "1", "the number of negative eigenvalues among those computed: 0 for a minimum"},
    {"[k].index_at_least", "boolean", "", "every computed eigenvalue is negative: the index may be larger"},
    {"[k].stability_ok", "boolean", "", "all eigenpairs converged"},
    {"[k].origin", "string", "",
     "where the run that found it started: \"start\" (a given start), \"mirror\" (its reflection) or \"mode\" "
     "(an equilibrium perturbed along an eigenvector)"},
    {"[k].start", "integer", "1", "the given start it descends from"},
    {"[k].from", "integer", "1", "origin mode: the equilibrium that was perturbed"},
    {"[k].mode", "integer", "1", "origin mode: which of its eigenvectors (1: the lowest)"},
    {"[k].sign", "integer", "1", "origin mode: +1 or -1, the perturbation's sign"},
    {"[k].deflated", "integer", "1", "how many equilibria were deflated when it was found"},
    {"[k].found_by", "string", "", "\"newton\" (deflated Newton) or \"backend\" (the backend's end point)"},
    {"[k].iterations", "integer", "1", "the iterations of the run that found it"},
    {"[k].mean_z", "number", "m", "the area-weighted mean out-of-plane displacement: a signed shape measure"},
    {"[k].vtu", "string", "", "with output: the file it was written to"},
    {"[k].csv", "string", "",
     "with output: its grid CSV at the mesh nodes (as scene:write's csv: positions and every field), for "
     "lcem.figures"},
    {"runs[].origin", "string", "", "each Newton (or backend) run: where it started (as [k].origin)"},
    {"runs[].start", "integer", "1", "the given start it descends from"},
    {"runs[].from", "integer", "1", "origin mode: the perturbed equilibrium"},
    {"runs[].mode", "integer", "1", "origin mode: its eigenvector"},
    {"runs[].sign", "integer", "1", "origin mode: the perturbation's sign"},
    {"runs[].deflated", "integer", "1", "the equilibria deflated during the run"},
    {"runs[].stop", "string", "",
     "how it ended: converged, max-iter, line-search, singular, duplicate, backend-not-converged, diverged"},
    {"runs[].iterations", "integer", "1", "its iterations"},
    {"runs[].gnorm", "number", "1", "the gradient norm at its last iterate"},
    {"newton_iterations", "integer", "1", "Newton iterations of all runs"},
    {"wall_time", "number", "s", "the whole call"},
};

static const lcem_lua_table_doc explore_tables[] = {
    {.name = "deflation", .doc = "the shifted power deflation operator M(z) = prod_i (d(z, z*_i)^-p + shift)",
     .keys = deflation_schema, .nkeys = D_NKEYS},
};

/* ---- scene:perturb ----------------------------------------------------------- */

enum { P_SEED, P_SIZE, P_NKEYS };

static const lcem_param_spec perturb_schema[P_NKEYS] = {
    [P_SEED] = {.key = "seed", .type = LCEM_PARAM_INT, .unit = "1", .min = 0, .max = 9007199254740992.0,
                .flags = LCEM_PARAM_REQUIRED, .doc = "the random sequence (the same seed, the same perturbation)"},
    [P_SIZE] = {.key = "size", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-3, .min = 0, .max = 1,
                .flags = LCEM_PARAM_MIN_OPEN,
                .doc = "the perturbation's length in scene:explore's distance (the RMS displacement over the sheet "
                       "divided by the square root of its area)"},
};

static int scene_perturb(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    lcem_lua_expect_table(L, 2, "scene:perturb", "{ seed = k, size = 1e-3 }", at);
    lua_settop(L, 2);
    lcem_lua_params *p = lcem_lua_params_new(L, perturb_schema, P_NKEYS, "scene:perturb");
    lcem_lua_params_read(L, p, 2, NULL, 0, at);
    lcem_error err;
    lcem_error_clear(&err);
    lcem_lua_scene_set_thread(L, sc, 1);
    if (lcem_scene_perturb(sc->s, (uint64_t)p->values[P_SEED].i, p->values[P_SIZE].r, &err))
        return RAISE_AT(L, at, "scene:%s", err.msg);
    return 0;
}

static const lcem_lua_fn_doc fns[] = {
    {.name = "perturb", .fn = scene_perturb, .call = "scene:perturb{ seed = k, size = 1e-3 }",
     .doc = "Perturb the configuration by a reproducible random vector over the free variables (the constraints "
            "kept), at the distance size from it in scene:explore's distance (docs/landscape.md): the perturbed "
            "starts of a basin study.  The same seed gives the same perturbation on every build and thread count.",
     .keys = perturb_schema, .nkeys = P_NKEYS},
    {.name = "explore", .fn = scene_explore,
     .call = "scene:explore{ max_solutions = 8, starts = { fn, ... }, deflation = { power = 2, shift = 1 }, ... } "
             "-> equilibria",
     .doc = "Distinct equilibria (minima and saddles) by deflated Newton (Farrell, Birkisson & Funke 2015; "
            "docs/landscape.md): Newton on the exact constrained Hessian from each start, and after each "
            "equilibrium found again from the same start on the deflated residual that rejects every one found "
            "so far, until a run fails or max_solutions are known; then the same from each equilibrium found, "
            "perturbed along +- its lowest eigenvectors (modes), and optionally from the mirrored starts.  Each equilibrium comes with its energies, "
            "its smallest eigenvalue and index (scene:stability) and a shape measure; with output, as a VTU "
            "file.  Needs Hessians from every term and CHOLMOD.  The scene's configuration is unchanged.",
     .keys = explore_schema, .nkeys = E_NKEYS, .result = explore_result, .nresult = LCEM_LUA_COUNT(explore_result),
     .tables = explore_tables, .ntables = LCEM_LUA_COUNT(explore_tables)},
};

const lcem_lua_fn_list lcem_lua_explore_fns = {fns, LCEM_LUA_COUNT(fns)};
