/*
 * core/lua/lua_continuation.c - scene:continuation: pseudo-arclength
 * continuation of an equilibrium in one scalar parameter (the algorithm:
 * core/solve/arclength.h; this file only translates).
 *
 *   scene:continuation{ parameter = "membrane.a" | name, set = fn(scene, value),
 *                       from = a, to = b, step = 0.02, ..., csv = "branch.csv" }
 *       -> { [1] = { kind, parameter, s, dparameter_ds, energy, index, lam_min,
 *                    stability_ok, norm, mean_z, corrector_iterations }, ...,
 *            status, folds = { values }, branch_points = { values },
 *            newton_iterations, evaluations, wall_time, csv }
 *
 * The parameter: without `set`, "label.key" names a real parameter of one
 * of the scene's terms, set by scene:set_term(label, { key = value }); with
 * `set`, any name (a CSV column), set by the function (e.g. a boundary
 * motion through scene:set_boundary).  The branch starts from the scene's
 * configuration (or the map `start`) at `from`.  Every point found is
 * written to the CSV even when the branch stops early or an error ends it.
 */
#include "lua/lua_binding.h"

#include "io/branchcsv.h"
#include "io/outfile.h"
#include "solve/arclength.h"
#include "solve/stability.h"

#include <lauxlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define ARC_MT "lcem.arclength_result"

enum {
    C_PARAM, C_SET, C_FROM, C_TO, C_STEP, C_MIN_STEP, C_MAX_STEP, C_SCALE, C_MAX_POINTS, C_GTOL, C_MAX_CORR,
    C_EIG, C_LOCATE, C_FD, C_START, C_CSV, C_MAX_ANGLE, C_MAX_CORRECTION, C_SWITCH, C_MAX_BRANCHES, C_PNG,
    C_DIAGRAM, C_SWITCH_STEP, C_NKEYS
};

static const lcem_param_spec schema[C_NKEYS] = {
    [C_PARAM] = {.key = "parameter", .type = LCEM_PARAM_STRING, .unit = "1", .flags = LCEM_PARAM_REQUIRED,
                 .doc = "the parameter: \"label.key\", a real parameter of a term (e.g. \"membrane.a\"), or with set "
                        "any name (the CSV column)"},
    [C_SET] = {.key = "set", .type = LCEM_PARAM_ANY, .unit = "1",
               .doc = "a function(scene, value) that gives the scene the parameter's value (e.g. a boundary motion "
                      "by scene:set_boundary); default: scene:set_term(label, { key = value })"},
    [C_FROM] = {.key = "from", .type = LCEM_PARAM_REAL, .unit = "1", .min = -INFINITY, .max = INFINITY,
                .flags = LCEM_PARAM_REQUIRED, .doc = "the parameter at the start (in its own units)"},
    [C_TO] = {.key = "to", .type = LCEM_PARAM_REAL, .unit = "1", .min = -INFINITY, .max = INFINITY,
              .flags = LCEM_PARAM_REQUIRED, .doc = "the branch ends where the parameter passes this"},
    [C_STEP] = {.key = "step", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0.02, .min = 0, .max = INFINITY,
                .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                .doc = "the first arclength step (dimensionless: the state in the deflation distance, the "
                       "parameter in units of scale)"},
    [C_MIN_STEP] = {.key = "min_step", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-6, .min = 0, .max = INFINITY,
                    .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                    .doc = "the branch stops (status min-step) when the corrector fails at this step"},
    [C_MAX_STEP] = {.key = "max_step", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0.1, .min = 0, .max = INFINITY,
                    .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN, .doc = "the longest step"},
    [C_SCALE] = {.key = "scale", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0, .min = 0, .max = INFINITY,
                 .flags = LCEM_PARAM_MAX_OPEN,
                 .doc = "the parameter's unit in the arclength; 0: |to - from|"},
    [C_MAX_POINTS] = {.key = "max_points", .type = LCEM_PARAM_INT, .unit = "1", .def = 500, .min = 2, .max = 100000,
                      .doc = "points of the branch at most"},
    [C_GTOL] = {.key = "gtol", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-8, .min = 0, .max = INFINITY,
                .flags = LCEM_PARAM_MIN_OPEN, .doc = "a corrector iterate is on the branch below this gradient norm"},
    [C_MAX_CORR] = {.key = "max_corrector", .type = LCEM_PARAM_INT, .unit = "1", .def = 10, .min = 1, .max = 1000,
                    .doc = "Newton iterations per corrector"},
    [C_EIG] = {.key = "eigenvalues", .type = LCEM_PARAM_INT, .unit = "1", .def = 2, .min = 0,
               .max = LCEM_STABILITY_MAX_K, .doc = "smallest eigenvalues per point for lam_min (0: none)"},
    [C_LOCATE] = {.key = "locate_tol", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-6, .min = 0, .max = 1,
                  .flags = LCEM_PARAM_MIN_OPEN,
                  .doc = "a fold or branch point is located to this fraction of |to - from|"},
    [C_FD] = {.key = "fd_step", .type = LCEM_PARAM_REAL, .unit = "1", .def = 1e-6, .min = 0, .max = 1,
              .flags = LCEM_PARAM_MIN_OPEN,
              .doc = "the central difference step of dg/dparameter, relative (in units of scale)"},
    [C_START] = {.key = "start", .type = LCEM_PARAM_ANY, .unit = "m",
                 .doc = "a map function(X1, X2) -> x, y, z to start from (as scene:set_configuration); default: the "
                        "current configuration"},
    [C_CSV] = {.key = "csv", .type = LCEM_PARAM_STRING, .unit = "1",
               .doc = "a CSV file for the branch (every point found, also when it stops early)"},
    [C_MAX_ANGLE] = {.key = "max_angle", .type = LCEM_PARAM_REAL, .unit = "rad", .def = 0.1, .min = 0, .max = M_PI,
                     .flags = LCEM_PARAM_MIN_OPEN,
                     .doc = "a step is retried at half its length when the tangent turned by more than this"},
    [C_MAX_CORRECTION] = {.key = "max_correction", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0.1, .min = 0,
                          .max = INFINITY, .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_MAX_OPEN,
                          .doc = "a step is retried at half its length when the corrector moved the point by more "
                                 "than this times the step from the predictor (as when it lands on another branch)"},
    [C_SWITCH] = {.key = "switch_branches", .type = LCEM_PARAM_BOOL, .unit = "1", .def = 0,
                  .doc = "follow the branches through each located branch point, both sides of its null vector"},
    [C_MAX_BRANCHES] = {.key = "max_branches", .type = LCEM_PARAM_INT, .unit = "1", .def = 8, .min = 1,
                        .max = LCEM_ARCLENGTH_MAX_BRANCHES, .doc = "branches in all, the first included"},
    [C_PNG] = {.key = "png", .type = LCEM_PARAM_STRING, .unit = "1",
               .doc = "a bifurcation diagram (PNG, by lcem.figures.branch from the CSV; needs csv and gnuplot): "
                      "diagram against the parameter, stable (index 0) solid, unstable dashed"},
    [C_DIAGRAM] = {.key = "diagram", .type = LCEM_PARAM_ENUM, .unit = "1", .choices = "energy|mean_z|norm", .def = 0,
                   .doc = "the diagram's ordinate: the total energy (J), the mean out-of-plane displacement or the "
                          "RMS displacement (m)"},
    [C_SWITCH_STEP] = {.key = "switch_step", .type = LCEM_PARAM_REAL, .unit = "1", .def = 0, .min = 0, .max = INFINITY,
                       .flags = LCEM_PARAM_MAX_OPEN,
                       .doc = "with switch_branches: the first arclength step off a branch point; 0: step / 10"},
};

static const char *const status_names[] = {
    [LCEM_ARCLENGTH_END] = "end", [LCEM_ARCLENGTH_BACK] = "turned-back", [LCEM_ARCLENGTH_MAX_POINTS] = "max-points",
    [LCEM_ARCLENGTH_MIN_STEP] = "min-step", [LCEM_ARCLENGTH_START] = "start-not-converged",
    [LCEM_ARCLENGTH_SINGULAR] = "singular", [LCEM_ARCLENGTH_SWITCH_FAILED] = "switch-failed",
};

static const char *const kind_names[] = {
    [LCEM_BRANCH_REGULAR] = "regular", [LCEM_BRANCH_START] = "start", [LCEM_BRANCH_FOLD] = "fold",
    [LCEM_BRANCH_BIFURCATION] = "branch-point",
};

/* How the core sets the parameter: a Lua function or scene:set_term. */
typedef struct setter {
    lua_State *L;
    int scene;         /* stack index of the scene */
    int fn;            /* stack index of set, or 0: set_term */
    char label[64];    /* set_term: the term */
    char key[64];      /*           its parameter */
    const char *name;  /* for messages */
} setter;

static int set_value(void *ud, double value, lcem_error *err)
{
    setter *st = ud;
    lua_State *L = st->L;
    int top = lua_gettop(L), n;
    if (st->fn) {
        lua_pushvalue(L, st->fn);
        lua_pushvalue(L, st->scene);
        lua_pushnumber(L, value);
        n = 2;
    } else {
        lua_getfield(L, st->scene, "set_term");
        lua_pushvalue(L, st->scene);
        lua_pushstring(L, st->label);
        lua_createtable(L, 0, 1);
        lua_pushnumber(L, value);
        lua_setfield(L, -2, st->key);
        n = 3;
    }
    int rc = LCEM_OK;
    if (lua_pcall(L, n, 0, 0) != LUA_OK) {
        const char *msg = lua_tostring(L, -1);
        rc = lcem_error_set(err, LCEM_ERR_INVALID, "continuation: setting %s = %.17g: %s", st->name, value,
                            msg ? msg : "(an error object)");
    }
    lua_settop(L, top);
    return rc;
}

/* "label.key": a real (or scalar-field) parameter of a term, else raise
 * naming what the scene has. */
static void term_parameter(lua_State *L, lcem_lua_scene *sc, const char *name, setter *st, const char *at)
{
    const char *dot = strchr(name, '.');
    char list[1024] = "";
    for (int k = 0; k < sc->nterms; k++) {
        const char *label = lcem_scene_term_label(sc->s, k);
        const lcem_energy_ops *ops = lcem_scene_term_ops(sc->s, k);
        for (size_t j = 0; j < ops->n_params; j++) {
            const lcem_param_spec *p = &ops->params[j];
            if (p->type != LCEM_PARAM_REAL && p->type != LCEM_PARAM_FIELD1) continue;
            if (dot && strlen(label) == (size_t)(dot - name) && strncmp(name, label, (size_t)(dot - name)) == 0 &&
                strcmp(dot + 1, p->key) == 0) {
                snprintf(st->label, sizeof st->label, "%s", label);
                snprintf(st->key, sizeof st->key, "%s", p->key);
                return;
            }
            size_t used = strlen(list);
            snprintf(list + used, sizeof list - used, "%s%s.%s", used ? ", " : "", label, p->key);
        }
    }
    RAISE_AT(L, at,
             "scene:continuation: the scene has no parameter '%s'; its terms' real parameters are: %s (or give "
             "set = function(scene, value) for another one, e.g. a boundary motion)",
             name, list[0] ? list : "none");
}

static void read_opts(lua_State *L, lcem_lua_scene *sc, const lcem_lua_params *p, lcem_arclength_opts *o,
                      setter *st, const char *at)
{
    *o = lcem_arclength_defaults();
    o->from = p->values[C_FROM].r;
    o->to = p->values[C_TO].r;
    o->step = p->values[C_STEP].r;
    o->min_step = p->values[C_MIN_STEP].r;
    o->max_step = p->values[C_MAX_STEP].r;
    o->scale = p->values[C_SCALE].r;
    o->max_points = (int)p->values[C_MAX_POINTS].i;
    o->gtol = p->values[C_GTOL].r;
    o->max_corrector = (int)p->values[C_MAX_CORR].i;
    o->eigenvalues = (int)p->values[C_EIG].i;
    o->locate_tol = p->values[C_LOCATE].r;
    o->fd_step = p->values[C_FD].r;
    o->max_angle = p->values[C_MAX_ANGLE].r;
    o->max_correction = p->values[C_MAX_CORRECTION].r;
    o->switch_branches = (int)p->values[C_SWITCH].i;
    o->max_branches = (int)p->values[C_MAX_BRANCHES].i;
    o->switch_step = p->values[C_SWITCH_STEP].r;
    *st = (setter){.L = L, .scene = 1, .name = p->values[C_PARAM].s};
    lua_getfield(L, 2, "set");
    if (lua_isnil(L, -1)) {
        lua_pop(L, 1);
        term_parameter(L, sc, st->name, st, at);
    } else if (lua_type(L, -1) != LUA_TFUNCTION) {
        char val[64];
        RAISE_AT(L, at, "scene:continuation: 'set' must be a function(scene, value), got %s",
                 lcem_lua_describe(L, -1, val, sizeof val));
    } else {
        st->fn = lua_gettop(L); /* stays on the stack */
    }
    o->set = set_value;
    o->set_ud = st;
}

static int result_gc(lua_State *L)
{
    lcem_arclength_result *r = luaL_checkudata(L, 1, ARC_MT);
    lcem_arclength_result_free(r);
    return 0;
}

static void push_point(lua_State *L, lcem_lua_scene *sc, const lcem_branch_point *q)
{
    lua_createtable(L, 0, 11);
    lua_pushstring(L, kind_names[q->kind]);
    lua_setfield(L, -2, "kind");
    lua_pushnumber(L, q->lambda);
    lua_setfield(L, -2, "parameter");
    lua_pushnumber(L, q->s);
    lua_setfield(L, -2, "s");
    lua_pushnumber(L, q->dlambda_ds);
    lua_setfield(L, -2, "dparameter_ds");
    lcem_lua_push_energy(L, sc, &q->energy, NULL);
    lua_setfield(L, -2, "energy");
    lua_pushinteger(L, q->index);
    lua_setfield(L, -2, "index");
    lua_pushnumber(L, q->lam_min);
    lua_setfield(L, -2, "lam_min");
    lua_pushboolean(L, q->stability_ok);
    lua_setfield(L, -2, "stability_ok");
    lua_pushnumber(L, q->norm);
    lua_setfield(L, -2, "norm");
    lua_pushnumber(L, q->mean_z);
    lua_setfield(L, -2, "mean_z");
    lua_pushinteger(L, q->corrector_iterations);
    lua_setfield(L, -2, "corrector_iterations");
    lua_pushinteger(L, q->branch + 1);
    lua_setfield(L, -2, "branch");
}

/* r.branches: how each branch ended and where it came from (1-based). */
static void push_branches(lua_State *L, const lcem_arclength_result *r)
{
    lua_createtable(L, r->nbranches, 0);
    for (int b = 0; b < r->nbranches; b++) {
        const lcem_arclength_branch *q = &r->branch[b];
        lua_createtable(L, 0, 5);
        lua_pushstring(L, status_names[q->status]);
        lua_setfield(L, -2, "status");
        lua_pushinteger(L, q->points);
        lua_setfield(L, -2, "points");
        if (q->parent >= 0) {
            lua_pushinteger(L, q->parent + 1);
            lua_setfield(L, -2, "parent");
            lua_pushinteger(L, q->from_point + 1);
            lua_setfield(L, -2, "from_point");
            lua_pushnumber(L, r->pt[q->from_point].lambda);
            lua_setfield(L, -2, "from_parameter");
            lua_pushinteger(L, q->sign);
            lua_setfield(L, -2, "sign");
        }
        lua_rawseti(L, -2, b + 1);
    }
}

static void push_result(lua_State *L, lcem_lua_scene *sc, const lcem_arclength_result *r, const char *csv)
{
    lua_createtable(L, r->n, 8);
    int folds = 0, bps = 0;
    lua_newtable(L); /* folds */
    lua_newtable(L); /* branch points */
    for (int i = 0; i < r->n; i++) {
        const lcem_branch_point *q = &r->pt[i];
        push_point(L, sc, q);
        lua_rawseti(L, -4, i + 1);
        if (q->kind == LCEM_BRANCH_FOLD || q->kind == LCEM_BRANCH_BIFURCATION) {
            lua_pushnumber(L, q->lambda);
            lua_rawseti(L, q->kind == LCEM_BRANCH_FOLD ? -3 : -2, q->kind == LCEM_BRANCH_FOLD ? ++folds : ++bps);
        }
    }
    lua_setfield(L, -3, "branch_points");
    lua_setfield(L, -2, "folds");
    lua_pushstring(L, status_names[r->status]);
    lua_setfield(L, -2, "status");
    push_branches(L, r);
    lua_setfield(L, -2, "branches");
    lua_pushinteger(L, r->newton_iterations);
    lua_setfield(L, -2, "newton_iterations");
    lua_pushinteger(L, r->evaluations);
    lua_setfield(L, -2, "evaluations");
    lua_pushnumber(L, r->wall_time);
    lua_setfield(L, -2, "wall_time");
    if (csv) {
        lua_pushstring(L, csv);
        lua_setfield(L, -2, "csv");
    }
}

/* The start map, if given, as the scene's configuration. */
static void apply_start(lua_State *L, const char *at)
{
    lua_getfield(L, 2, "start");
    if (lua_isnil(L, -1)) {
        lua_pop(L, 1);
        return;
    }
    char val[64];
    if (lua_type(L, -1) != LUA_TFUNCTION)
        RAISE_AT(L, at, "scene:continuation: 'start' must be a function(X1, X2) -> x, y, z, got %s",
                 lcem_lua_describe(L, -1, val, sizeof val));
    int f = lua_gettop(L);
    lua_getfield(L, 1, "set_configuration");
    lua_pushvalue(L, 1);
    lua_pushvalue(L, f);
    if (lua_pcall(L, 2, 0, 0) != LUA_OK) {
        const char *msg = lua_tostring(L, -1);
        RAISE_AT(L, at, "scene:continuation: 'start': %s", msg ? msg : "(an error object)");
    }
    lua_settop(L, f - 1);
}

/* The branch to csv (every point so far); labels from the scene. */
static int write_csv(lcem_lua_scene *sc, const lcem_arclength_result *r, const char *csv, const char *name,
                     lcem_error *err)
{
    const char *labels[LCEM_MAX_TERMS];
    int nt = sc->nterms < LCEM_MAX_TERMS ? sc->nterms : LCEM_MAX_TERMS;
    for (int t = 0; t < nt; t++) labels[t] = lcem_scene_term_label(sc->s, t);
    return lcem_write_branch_csv(csv, r, name, labels, nt, err);
}

/* The bifurcation diagram from the CSV by lcem.figures.branch (gnuplot,
 * run without a shell); raises at the script's line on failure. */
static void draw_png(lua_State *L, const char *csv, const char *png, const char *diagram, const char *at)
{
    int top = lua_gettop(L);
    lua_getglobal(L, "require");
    lua_pushstring(L, "lcem.figures");
    int rc = lua_pcall(L, 1, 1, 0);
    if (rc == LUA_OK) {
        lua_getfield(L, -1, "branch");
        lua_createtable(L, 0, 3);
        lua_pushstring(L, csv);
        lua_setfield(L, -2, "csv");
        lua_pushstring(L, png);
        lua_setfield(L, -2, "png");
        lua_pushstring(L, diagram);
        lua_setfield(L, -2, "y");
        rc = lua_pcall(L, 1, 0, 0);
    }
    if (rc != LUA_OK) {
        const char *msg = lua_tostring(L, -1);
        msg = msg ? msg : "(an error object)";
        const char *tail = strstr(msg, "figures.branch: "); /* its own "file:line" is this C function's */
        RAISE_AT(L, at, "scene:continuation: png = '%s': %s", png, tail ? tail : msg);
    }
    lua_settop(L, top);
}

static int scene_continuation(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    lcem_lua_expect_table(L, 2, "scene:continuation", "{ parameter = ..., from = ..., to = ..., ... }", at);
    lua_settop(L, 2);
    lcem_lua_params *p = lcem_lua_params_new(L, schema, C_NKEYS, "scene:continuation");
    lcem_lua_params_read(L, p, 2, NULL, 0, at);
    lcem_arclength_opts o;
    setter st;
    read_opts(L, sc, p, &o, &st, at);
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_arclength_opts_check(&o, &err)) return RAISE_AT(L, at, "scene:%s", err.msg);
    const char *csv = p->values[C_CSV].s;
    if (csv && lcem_outfile_check(csv, "CSV file", &err)) return RAISE_AT(L, at, "scene:continuation: %s", err.msg);
    const char *png = p->values[C_PNG].s;
    if (png && !csv)
        return RAISE_AT(L, at, "scene:continuation: png = '%s' needs csv = \"...\" (the diagram is drawn from the "
                        "branch's CSV)", png);
    if (png && lcem_outfile_check(png, "PNG figure", &err)) return RAISE_AT(L, at, "scene:continuation: %s", err.msg);
    apply_start(L, at);

    lcem_arclength_result *r = lua_newuserdatauv(L, sizeof *r, 0);
    memset(r, 0, sizeof *r);
    if (luaL_newmetatable(L, ARC_MT)) {
        lua_pushcfunction(L, result_gc);
        lua_setfield(L, -2, "__gc");
    }
    lua_setmetatable(L, -2);
    int res = lua_gettop(L);
    lcem_lua_scene_set_thread(L, sc, 1);
    int rc = lcem_scene_arclength(sc->s, &o, r, &err);
    lcem_error cerr;
    lcem_error_clear(&cerr);
    int crc = csv ? write_csv(sc, r, csv, st.name, &cerr) : 0;
    if (rc) {
        lcem_arclength_result_free(r);
        return RAISE_AT(L, at, "scene:%s%s%s", err.msg, crc ? "; and the CSV: " : "", crc ? cerr.msg : "");
    }
    if (crc) {
        lcem_arclength_result_free(r);
        return RAISE_AT(L, at, "scene:continuation: %s", cerr.msg);
    }
    if (png) draw_png(L, csv, png, p->values[C_DIAGRAM].s, at);
    push_result(L, sc, r, csv);
    if (png) {
        lua_pushstring(L, png);
        lua_setfield(L, -2, "png");
    }
    lua_remove(L, res); /* r is freed by its __gc */
    return 1;
}

/* ---- documentation ---------------------------------------------------------------- */

static const lcem_lua_result_doc result[] = {
    {"[k].kind", "string", "",
     "\"start\", \"regular\", or a located \"fold\" (dparameter/ds = 0) or \"branch-point\" (an eigenvalue of the "
     "Hessian crosses zero without a fold)"},
    {"[k].parameter", "number", "1", "the parameter's value (in its own units)"},
    {"[k].s", "number", "1", "arclength from the start"},
    {"[k].dparameter_ds", "number", "1", "the unit tangent's parameter component (its sign changes at a fold)"},
    {"[k].energy.total", "number", "J", "the total energy"},
    {"[k].energy.terms.<label>", "number", "J", "per term"},
    {"[k].energy.gnorm", "number", "1", "the stopping rule's gradient norm (below gtol)"},
    {"[k].index", "integer", "1", "negative eigenvalues of the constrained Hessian (the LDL^T factor's inertia)"},
    {"[k].lam_min", "number", "N/m^3", "the smallest eigenvalue (scene:stability; nan with eigenvalues = 0)"},
    {"[k].stability_ok", "boolean", "", "the eigenpairs converged"},
    {"[k].norm", "number", "m", "the RMS displacement from the reference configuration"},
    {"[k].mean_z", "number", "m", "the area-weighted mean out-of-plane displacement"},
    {"[k].corrector_iterations", "integer", "1", "Newton iterations of the corrector that found it"},
    {"status", "string", "",
     "how the branch ended: end (passed to), turned-back (left the range at from), max-points, min-step (the "
     "corrector failed at min_step), start-not-converged; a switched branch also switch-failed"},
    {"folds", "list", "1", "the parameter at each located fold"},
    {"branch_points", "list", "1", "the parameter at each located branch point"},
    {"newton_iterations", "integer", "1", "corrector iterations of the whole branch"},
    {"evaluations", "integer", "1", "gradient evaluations (the finite differences in the parameter included)"},
    {"wall_time", "number", "s", "the whole call"},
    {"csv", "string", "", "with csv: the file written"},
    {"png", "string", "", "with png: the bifurcation diagram written"},
    {"[k].branch", "integer", "1", "the branch the point is on: 1 the first, then in the order switched to"},
    {"branches", "list", "",
     "per branch: status, points, and for a switched one parent (its branch), from_point (the branch point's k), "
     "from_parameter, sign (the side of the null vector)"},
};

static const lcem_lua_fn_doc fns[] = {
    {.name = "continuation", .fn = scene_continuation,
     .call = "scene:continuation{ parameter = \"membrane.a\", from = a, to = b, step = 0.02, csv = \"branch.csv\", "
             "... } -> branch",
     .doc = "Pseudo-arclength continuation of the equilibrium at `from` in one scalar parameter (docs/landscape.md): "
            "predictor along the tangent, Newton corrector on the stationarity equations with the exact "
            "constrained Hessian (saddle branches too), bordered by the arclength condition and solved with one "
            "LDL^T factor and two solves; step-size control; folds (dparameter/ds changes sign) and branch points "
            "(the Hessian's inertia changes) located by regula falsi; with switch_branches the branches through each "
            "branch point, along its null vector, both sides.  The parameter is a "
            "term's real parameter \"label.key\" or any quantity a set function gives the scene.  Needs Hessians "
            "from every term and CHOLMOD.  The scene's configuration and the parameter (at from) are restored.",
     .keys = schema, .nkeys = C_NKEYS, .result = result, .nresult = LCEM_LUA_COUNT(result)},
};

const lcem_lua_fn_list lcem_lua_continuation_fns = {fns, LCEM_LUA_COUNT(fns)};
