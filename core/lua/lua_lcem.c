/*
 * core/lua/lua_lcem.c - the `lcem` Lua module.
 *
 * Lua API (every table is checked key by key; errors are "file:line: ..."):
 *
 *   lcem.version -> "0.1.0"
 *
 *   lcem.term(name, {params} [, label]) -> term descriptor
 *       Looks the energy term up in the registry and validates params
 *       against its schema now (lua_params.h).  label (default: name) is
 *       the key of its energy in results; unique within a scene.
 *
 *   lcem.scene{ size = {l1, l2} (m, default {10e-3, 4e-3}),
 *               cells = {nx, ny} | "400x160" (default 400x160),
 *               quadrature = 4, threads = 0, stress_scale = 0 (N/m),
 *               terms = { term, ... },
 *               boundary = { left = B, right = B, bottom = B, top = B },
 *               pin = false, levels = 1 } -> scene
 *       B = "free" | { kind = "positioned" | "clamped",
 *                      curve = function(s, X1, X2) return x, y, z end,
 *                      slope = function(s, X1, X2) return dx, dy, dz end (clamped only),
 *                      length = l (must equal the edge length to 1e-12 rel.),
 *                      name = "arc", where = "file:line" (set by helpers) }
 *       s is the reference arc length along the edge (with X2 on left/right,
 *       with X1 on bottom/top).  Edges not given are free.  The initial
 *       configuration is the flat reference with the constraints applied.
 *       levels: the default of scene:solve{levels} (integer 1..8).
 *
 *   scene:set_configuration(fn | nil)   fn(X1, X2) -> x, y, z; nil = flat
 *   scene:apply_constraints()
 *   scene:evaluate() -> { total = J, terms = { label = J }, gnorm, admissible }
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
 *   scene:set_term(label | index, {params})  new values; keys not given keep
 *                                            their current value
 *   scene:enable_term(label | index, on)
 *   scene:set_boundary{ left = B, ... }      new curves for the named edges (a
 *                                            stage; continuation); others kept
 *   scene:info() -> { control_points, nodes, dofs, elements, cells, size, terms }
 *   scene:close()  (also <close> and garbage collection)
 *   scene:write{...}, scene:write_pvd{...}  (output methods: lua_output.h;
 *       they rely on the scene userdata starting with its lcem_scene *)
 *
 *   lcem.parameters{ key = { default = v, doc = "...", choices = {...},
 *                            min = a, max = b }, ... } -> { key = value }
 *       The scenario's documented parameters; the CLI's --set key=value
 *       overrides them, parsed to the default's type (integer, number,
 *       boolean, string) and checked against choices / range.  Called at
 *       most once per run.
 *
 * Resource discipline (STYLE habit 4): a scene userdata is created in an
 * empty state (s = NULL) before lcem_scene_create; everything C-side is
 * owned by userdata with __gc; Lua callbacks are only ever called from C
 * under lua_pcall.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "lua/lua_lcem.h"

#include "solve/check.h"
#include "lua/lua_output.h"
#include "lua/lua_params.h"
#include "io/outfile.h"
#include "fem/refine.h"
#include "solve/stability.h"

#include <errno.h>
#include <lauxlib.h>
#include <limits.h>
#include <lualib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define TERM_MT "lcem.term"
#define SCENE_MT "lcem.scene"
#define HOST_KEY "lcem.host"

static const char *const edge_names[4] = {"left", "right", "bottom", "top"};

/* ---- small helpers ------------------------------------------------------ */

static lcem_lua_host *get_host(lua_State *L)
{
    lua_getfield(L, LUA_REGISTRYINDEX, HOST_KEY);
    lcem_lua_host *h = lua_touserdata(L, -1);
    lua_pop(L, 1);
    if (!h) luaL_error(L, "lcem: the module was not opened by the lcem host");
    return h;
}

/* Raise at an explicit "file:line" (no trailing colon). */
#define RAISE_AT(L, at, ...) lcem_lua_raise((L), 0, (at), __VA_ARGS__)

/* Optional number field in [lo, hi] (finite); returns 1 if present. */
static int opt_number(lua_State *L, int t, const char *key, double lo, double hi, int lo_open, double *out,
                      const char *owner, const char *at)
{
    char val[64], a[40], b[40];
    int ty = lua_getfield(L, t, key);
    if (ty == LUA_TNIL) {
        lua_pop(L, 1);
        return 0;
    }
    if (ty != LUA_TNUMBER)
        RAISE_AT(L, at, "%s: '%s' must be a number, got %s", owner, key, lcem_lua_describe(L, -1, val, sizeof val));
    double x = lua_tonumber(L, -1);
    if (!isfinite(x))
        RAISE_AT(L, at, "%s: '%s' = %s is not a finite number", owner, key, lcem_lua_describe(L, -1, val, sizeof val));
    if ((lo_open ? !(x > lo) : !(x >= lo)) || !(x <= hi))
        RAISE_AT(L, at, "%s: '%s' = %s is out of range %s%s, %s]", owner, key, lcem_lua_describe(L, -1, val, sizeof val),
                 lo_open ? "(" : "[", lcem_fmt_number(lo, a, sizeof a), lcem_fmt_number(hi, b, sizeof b));
    *out = x;
    lua_pop(L, 1);
    return 1;
}

static int opt_integer(lua_State *L, int t, const char *key, long long lo, long long hi, long long *out,
                       const char *owner, const char *at)
{
    char val[64];
    int ty = lua_getfield(L, t, key);
    if (ty == LUA_TNIL) {
        lua_pop(L, 1);
        return 0;
    }
    int isnum = 0;
    lua_Integer i = ty == LUA_TNUMBER ? lua_tointegerx(L, -1, &isnum) : 0;
    if (!isnum)
        RAISE_AT(L, at, "%s: '%s' must be an integer, got %s", owner, key, lcem_lua_describe(L, -1, val, sizeof val));
    if (i < lo || i > hi)
        RAISE_AT(L, at, "%s: '%s' = %lld is out of range [%lld, %lld]", owner, key, (long long)i, lo, hi);
    *out = (long long)i;
    lua_pop(L, 1);
    return 1;
}

static int opt_boolean(lua_State *L, int t, const char *key, int *out, const char *owner, const char *at)
{
    char val[64];
    int ty = lua_getfield(L, t, key);
    if (ty == LUA_TNIL) {
        lua_pop(L, 1);
        return 0;
    }
    if (ty != LUA_TBOOLEAN)
        RAISE_AT(L, at, "%s: '%s' must be a boolean (true or false), got %s", owner, key,
                 lcem_lua_describe(L, -1, val, sizeof val));
    *out = lua_toboolean(L, -1);
    lua_pop(L, 1);
    return 1;
}

/* Optional string field; the string stays referenced by the table. */
static const char *opt_string(lua_State *L, int t, const char *key, const char *owner, const char *at)
{
    char val[64];
    int ty = lua_getfield(L, t, key);
    if (ty == LUA_TNIL) {
        lua_pop(L, 1);
        return NULL;
    }
    if (ty != LUA_TSTRING)
        RAISE_AT(L, at, "%s: '%s' must be a string, got %s", owner, key, lcem_lua_describe(L, -1, val, sizeof val));
    const char *s = lua_tostring(L, -1);
    lua_pop(L, 1); /* still referenced from the table */
    return s;
}

static void *grow(lua_State *L, void *p, size_t *n, size_t elem)
{
    void *q = realloc(p, (*n + 1) * elem);
    if (!q) luaL_error(L, "lcem: out of memory");
    memset((char *)q + *n * elem, 0, elem);
    (*n)++;
    return q;
}

void lcem_run_record_free(lcem_run_record *r)
{
    free(r->params);
    free(r->scenes);
    free(r->solves);
    memset(r, 0, sizeof *r);
}

const char *lcem_lua_status_key(int status)
{
    switch (status) {
    case LCEM_RUNNING: return "running";
    case LCEM_CONVERGED_GRAD: return "converged-gradient";
    case LCEM_CONVERGED_ENERGY: return "converged-energy";
    case LCEM_STOP_MAXITER: return "max-iterations";
    case LCEM_STOP_MAXEVAL: return "max-evaluations";
    case LCEM_STOP_TIME: return "max-time";
    case LCEM_STOP_INTERRUPTED: return "interrupted";
    case LCEM_FAIL_STALLED: return "failed-stalled";
    case LCEM_FAIL_NONFINITE: return "failed-nonfinite";
    case LCEM_FAIL_LINALG: return "failed-linalg";
    case LCEM_FAIL_BACKEND: return "failed-backend";
    default: return status < 0 ? "failed" : "unknown";
    }
}

/* ---- term descriptors ----------------------------------------------------- */

typedef struct term_ud {
    const lcem_energy_ops *ops; /* registry-owned */
    char label[64];
    char where[LCEM_LUA_WHERE_MAX];
} term_ud;

static int term_tostring(lua_State *L)
{
    term_ud *t = luaL_checkudata(L, 1, TERM_MT);
    lua_pushfstring(L, "lcem.term '%s' (label '%s', %s)", t->ops->name, t->label, t->where);
    return 1;
}

/* lcem.term(name, params [, label]) */
static int l_term(lua_State *L)
{
    lcem_lua_host *host = get_host(L);
    char val[64];
    if (lua_type(L, 1) != LUA_TSTRING)
        return lcem_lua_raise(L, 1, NULL, "lcem.term: the first argument must be the term's name (a string), got %s",
                              lcem_lua_describe(L, 1, val, sizeof val));
    const char *name = lua_tostring(L, 1);
    if (!lua_isnoneornil(L, 3) && lua_type(L, 3) != LUA_TSTRING)
        return lcem_lua_raise(L, 1, NULL, "lcem.term '%s': the label (3rd argument) must be a string, got %s", name,
                              lcem_lua_describe(L, 3, val, sizeof val));
    const char *label = lua_isnoneornil(L, 3) ? name : lua_tostring(L, 3);
    if (!*label || strlen(label) >= 64)
        return lcem_lua_raise(L, 1, NULL, "lcem.term '%s': label '%s' must have 1 to 63 characters", name, label);
    const lcem_energy_ops *ops;
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_registry_energy(host->registry, name, &ops, &err))
        return lcem_lua_raise(L, 1, NULL, "%s", err.msg);

    term_ud *t = lua_newuserdatauv(L, sizeof *t, 1);
    memset(t, 0, sizeof *t);
    t->ops = ops;
    snprintf(t->label, sizeof t->label, "%s", label);
    lcem_lua_where(L, 1, t->where, sizeof t->where);
    luaL_setmetatable(L, TERM_MT);
    char owner[LCEM_LUA_OWNER_MAX];
    snprintf(owner, sizeof owner, "term '%s'", name);
    lcem_lua_params *p = lcem_lua_params_new(L, ops->params, ops->n_params, owner);
    lcem_lua_params_read(L, p, 2, NULL, 1, NULL);
    lua_setiuservalue(L, -2, 1);
    return 1;
}

/* ---- scenes --------------------------------------------------------------- */

struct scene_ud;

typedef struct curve_ctx {
    struct scene_ud *sc;
    int edge;
    int slope;
} curve_ctx;

typedef struct edge_bc {
    int kind;           /* lcem_bc_kind */
    int gamma_ref, slope_ref;
    char where[LCEM_LUA_WHERE_MAX];
    char name[64];
    curve_ctx gamma_ctx, slope_ctx;
} edge_bc;

typedef struct scene_ud {
    lcem_scene *s;          /* NULL: empty or closed; MUST stay the first member (lua_output.c) */
    lcem_lua_host *host;
    lua_State *L;           /* the thread of the current method call */
    lcem_scene_opts opts;
    edge_bc edge[4];
    int nterms;
    int pin;
    int levels;             /* default of scene:solve{levels} (1 = no continuation) */
    int curved;             /* 1 once scene:set_reference gave a curved reference */
    int record;             /* index into host->record.scenes */
    char where[LCEM_LUA_WHERE_MAX];
} scene_ud;

/* uservalue 1 of a scene: { [k] = lcem.params of term k (current) } */

static void scene_release(lua_State *L, scene_ud *sc)
{
    if (sc->host && sc->host->running == sc->s) sc->host->running = NULL;
    lcem_scene_destroy(&sc->s);
    for (int e = 0; e < 4; e++) {
        if (sc->edge[e].gamma_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, sc->edge[e].gamma_ref);
        if (sc->edge[e].slope_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, sc->edge[e].slope_ref);
        sc->edge[e].gamma_ref = sc->edge[e].slope_ref = LUA_NOREF;
    }
}

static int scene_gc(lua_State *L)
{
    scene_ud *sc = luaL_checkudata(L, 1, SCENE_MT);
    scene_release(L, sc);
    return 0;
}

static scene_ud *check_scene(lua_State *L, int idx)
{
    scene_ud *sc = luaL_checkudata(L, idx, SCENE_MT);
    if (!sc->s) luaL_error(L, "lcem.scene: the scene is closed");
    sc->L = L;
    return sc;
}

static int scene_tostring(lua_State *L)
{
    scene_ud *sc = luaL_checkudata(L, 1, SCENE_MT);
    if (!sc->s) {
        lua_pushliteral(L, "lcem.scene (closed)");
        return 1;
    }
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    lua_pushfstring(L, "lcem.scene %dx%d cells, %d term%s (", sc->opts.cells[0], sc->opts.cells[1], sc->nterms,
                    sc->nterms == 1 ? "" : "s");
    luaL_addvalue(&b);
    for (int k = 0; k < sc->nterms; k++) {
        if (k) luaL_addstring(&b, ", ");
        luaL_addstring(&b, lcem_scene_term_label(sc->s, k));
    }
    luaL_addstring(&b, ")");
    luaL_pushresult(&b);
    return 1;
}

static void edge_point(const scene_ud *sc, int e, double s, double X[2])
{
    switch (e) {
    case LCEM_EDGE_LEFT: X[0] = 0.0, X[1] = s; break;
    case LCEM_EDGE_RIGHT: X[0] = sc->opts.size[0], X[1] = s; break;
    case LCEM_EDGE_BOTTOM: X[0] = s, X[1] = 0.0; break;
    default: X[0] = s, X[1] = sc->opts.size[1]; break;
    }
}

/* lcem_curve_fn: call the edge's Lua curve (or slope) with (s, X1, X2). */
static int curve_call(void *ud, double s, double out[3], lcem_error *err)
{
    curve_ctx *c = ud;
    scene_ud *sc = c->sc;
    lua_State *L = sc->L;
    edge_bc *e = &sc->edge[c->edge];
    const char *what = c->slope ? "slope" : "curve";
    const char *kind = e->kind == LCEM_BC_CLAMPED ? "clamped" : "positioned";
    char sb[40], x1[40], x2[40], got[64];
    double X[2];
    edge_point(sc, c->edge, s, X);
    if (!L || !lua_checkstack(L, 8))
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "boundary '%s': no Lua state for the %s", edge_names[c->edge],
                              what);
    int top = lua_gettop(L);
    lua_rawgeti(L, LUA_REGISTRYINDEX, c->slope ? e->slope_ref : e->gamma_ref);
    lua_pushnumber(L, s);
    lua_pushnumber(L, X[0]);
    lua_pushnumber(L, X[1]);
    lcem_fmt_number(s, sb, sizeof sb);
    lcem_fmt_number(X[0], x1, sizeof x1);
    lcem_fmt_number(X[1], x2, sizeof x2);
    if (lua_pcall(L, 3, LUA_MULTRET, 0) != LUA_OK) {
        const char *msg = lua_tostring(L, -1);
        lcem_error_set(err, LCEM_ERR_CALLBACK, "boundary '%s' (%s%s%s, given at %s): %s failed at s = %s: %s",
                       edge_names[c->edge], kind, e->name[0] ? " " : "", e->name, e->where, what, sb,
                       msg ? msg : "(error object is not a string)");
        lua_settop(L, top);
        return LCEM_ERR_CALLBACK;
    }
    int nret = lua_gettop(L) - top, rc = 0;
    if (nret != 3) {
        rc = lcem_error_set(err, LCEM_ERR_CALLBACK,
                            "boundary '%s' (%s%s%s, given at %s): %s returned %d value%s at s = %s (X = (%s, %s)); "
                            "expected 3 numbers (x, y, z)",
                            edge_names[c->edge], kind, e->name[0] ? " " : "", e->name, e->where, what, nret,
                            nret == 1 ? "" : "s", sb, x1, x2);
    } else {
        for (int k = 0; k < 3 && rc == 0; k++) {
            int i = top + 1 + k;
            if (lua_type(L, i) != LUA_TNUMBER || !isfinite(lua_tonumber(L, i)))
                rc = lcem_error_set(err, LCEM_ERR_CALLBACK,
                                    "boundary '%s' (%s%s%s, given at %s): %s returned %s as value %d at s = %s (X = "
                                    "(%s, %s)); expected a finite number",
                                    edge_names[c->edge], kind, e->name[0] ? " " : "", e->name, e->where, what,
                                    lcem_lua_describe(L, i, got, sizeof got), k + 1, sb, x1, x2);
            else
                out[k] = lua_tonumber(L, i);
        }
    }
    lua_settop(L, top);
    return rc;
}

/* Validated boundary entry, before the scene exists. */
typedef struct bc_spec {
    int kind;
    int curve_idx, slope_idx; /* stack indices of the functions (0 = none) */
    char where[LCEM_LUA_WHERE_MAX];
    char name[64];
} bc_spec;

static void read_boundary(lua_State *L, int idx, int e, const double size[2], bc_spec *b, const char *scene_at)
{
    static const char *const keys[] = {"kind", "curve", "slope", "length", "name", "where", NULL};
    char val[64], owner[64], a[40], c[40];
    idx = lua_absindex(L, idx);
    memset(b, 0, sizeof *b);
    snprintf(b->where, sizeof b->where, "%s", scene_at);
    snprintf(owner, sizeof owner, "boundary '%s'", edge_names[e]);
    int t = lua_type(L, idx);
    if (t == LUA_TNIL) {
        b->kind = LCEM_BC_FREE;
        return;
    }
    if (t == LUA_TSTRING) {
        if (strcmp(lua_tostring(L, idx), "free") == 0) {
            b->kind = LCEM_BC_FREE;
            return;
        }
        RAISE_AT(L, scene_at, "%s: %s is not a boundary condition; use \"free\" or a table { kind = \"positioned\" | "
                 "\"clamped\", curve = function(s, X1, X2) ... end }",
                 owner, lcem_lua_describe(L, idx, val, sizeof val));
    }
    if (t != LUA_TTABLE)
        RAISE_AT(L, scene_at, "%s: must be \"free\" or a table, got %s", owner, lcem_lua_describe(L, idx, val, sizeof val));
    /* Where the descriptor was made (a helper records it), else the scene call. */
    if (lua_getfield(L, idx, "where") == LUA_TSTRING) snprintf(b->where, sizeof b->where, "%s", lua_tostring(L, -1));
    else if (!lua_isnil(L, -1))
        RAISE_AT(L, scene_at, "%s: 'where' must be a string \"file:line\", got %s", owner,
                 lcem_lua_describe(L, -1, val, sizeof val));
    lua_pop(L, 1);
    const char *at = b->where;
    lcem_lua_check_keys(L, idx, keys, owner, at);
    const char *kind = opt_string(L, idx, "kind", owner, at);
    if (!kind)
        RAISE_AT(L, at, "%s: 'kind' is missing; use \"positioned\" or \"clamped\"", owner);
    if (strcmp(kind, "positioned") == 0)
        b->kind = LCEM_BC_POSITIONED;
    else if (strcmp(kind, "clamped") == 0)
        b->kind = LCEM_BC_CLAMPED;
    else
        RAISE_AT(L, at, "%s: 'kind' = '%s' is not one of 'positioned', 'clamped'", owner, kind);
    const char *name = opt_string(L, idx, "name", owner, at);
    if (name) snprintf(b->name, sizeof b->name, "%s", name);
    if (lua_getfield(L, idx, "curve") != LUA_TFUNCTION)
        RAISE_AT(L, at, "%s: 'curve' must be a function(s, X1, X2) returning x, y, z, got %s", owner,
                 lcem_lua_describe(L, -1, val, sizeof val));
    b->curve_idx = lua_gettop(L); /* left on the stack for the caller */
    int st = lua_getfield(L, idx, "slope");
    if (st == LUA_TNIL) {
        lua_pop(L, 1);
    } else if (st != LUA_TFUNCTION) {
        RAISE_AT(L, at, "%s: 'slope' must be a function(s, X1, X2) returning dx, dy, dz, got %s", owner,
                 lcem_lua_describe(L, -1, val, sizeof val));
    } else if (b->kind != LCEM_BC_CLAMPED) {
        RAISE_AT(L, at, "%s: 'slope' is given for a positioned edge; use kind = \"clamped\" to prescribe the slope",
                 owner);
    } else {
        b->slope_idx = lua_gettop(L);
    }
    double len;
    if (opt_number(L, idx, "length", 0.0, INFINITY, 1, &len, owner, at)) {
        double ref = e <= LCEM_EDGE_RIGHT ? size[1] : size[0];
        if (!(fabs(len - ref) <= 1e-12 * ref))
            RAISE_AT(L, at, "%s: arc length %s differs from the %s edge's length %s", owner,
                     lcem_fmt_number(len, a, sizeof a), edge_names[e], lcem_fmt_number(ref, c, sizeof c));
    }
}

static void read_cells(lua_State *L, int t, int cells[2], const char *at)
{
    char val[64];
    int ty = lua_getfield(L, t, "cells");
    if (ty == LUA_TNIL) {
        lua_pop(L, 1);
        return;
    }
    long long c[2] = {0, 0};
    if (ty == LUA_TSTRING) {
        const char *s = lua_tostring(L, -1);
        char *end;
        errno = 0;
        c[0] = strtoll(s, &end, 10);
        int ok = end != s && *end == 'x' && s[0] >= '0' && s[0] <= '9';
        if (ok) {
            const char *s2 = end + 1;
            c[1] = strtoll(s2, &end, 10);
            ok = end != s2 && *end == '\0' && s2[0] >= '0' && s2[0] <= '9' && errno == 0;
        }
        if (!ok)
            RAISE_AT(L, at, "lcem.scene: 'cells' = '%s' is not of the form \"NXxNY\" (e.g. \"400x160\")", s);
    } else if (ty == LUA_TTABLE) {
        if (luaL_len(L, -1) != 2)
            RAISE_AT(L, at, "lcem.scene: 'cells' must be {nx, ny} or \"NXxNY\", got a table of %lld entries",
                     (long long)luaL_len(L, -1));
        for (int k = 0; k < 2; k++) {
            lua_rawgeti(L, -1, k + 1);
            int isnum = 0;
            lua_Integer i = lua_type(L, -1) == LUA_TNUMBER ? lua_tointegerx(L, -1, &isnum) : 0;
            if (!isnum)
                RAISE_AT(L, at, "lcem.scene: 'cells'[%d] must be an integer, got %s", k + 1,
                         lcem_lua_describe(L, -1, val, sizeof val));
            c[k] = (long long)i;
            lua_pop(L, 1);
        }
    } else {
        RAISE_AT(L, at, "lcem.scene: 'cells' must be {nx, ny} or \"NXxNY\", got %s",
                 lcem_lua_describe(L, -1, val, sizeof val));
    }
    for (int k = 0; k < 2; k++)
        if (c[k] < 1 || c[k] > 100000)
            RAISE_AT(L, at, "lcem.scene: 'cells' = %lldx%lld: each count must be in [1, 100000]", c[0], c[1]);
    cells[0] = (int)c[0];
    cells[1] = (int)c[1];
    lua_pop(L, 1);
}

static void read_size(lua_State *L, int t, double size[2], const char *at)
{
    char val[64];
    int ty = lua_getfield(L, t, "size");
    if (ty == LUA_TNIL) {
        lua_pop(L, 1);
        return;
    }
    if (ty != LUA_TTABLE || luaL_len(L, -1) != 2)
        RAISE_AT(L, at, "lcem.scene: 'size' must be {l1, l2} (m), got %s", lcem_lua_describe(L, -1, val, sizeof val));
    for (int k = 0; k < 2; k++) {
        lua_rawgeti(L, -1, k + 1);
        double x = lua_tonumber(L, -1);
        if (lua_type(L, -1) != LUA_TNUMBER || !isfinite(x) || !(x > 0))
            RAISE_AT(L, at, "lcem.scene: 'size'[%d] must be a positive finite length (m), got %s", k + 1,
                     lcem_lua_describe(L, -1, val, sizeof val));
        size[k] = x;
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

static const char *bc_kind_name(int k)
{
    return k == LCEM_BC_CLAMPED ? "clamped" : k == LCEM_BC_POSITIONED ? "positioned" : "free";
}

/* Raise err at the caller's position (level 1), with a prefix. */
static int raise_err(lua_State *L, const char *what, const lcem_error *err)
{
    return lcem_lua_raise(L, 1, NULL, "%s%s", what, err->msg);
}

static void centre_of(const scene_ud *sc, double c[2])
{
    c[0] = 0.5 * sc->opts.size[0];
    c[1] = 0.5 * sc->opts.size[1];
}

/* Bind p's field functions to this thread and the sheet's centre, and fill
 * the callback arrays for lcem_scene_add_term / set_term_params.  Returns 0
 * or a negative error (err filled); never raises. */
static int scene_bind_params(lua_State *L, scene_ud *sc, lcem_lua_params *p, lcem_field_fn *fns, void **uds,
                             lcem_error *err)
{
    double c[2];
    centre_of(sc, c);
    int rc = lcem_lua_params_bind(p, L, c, err);
    if (rc) return rc;
    for (size_t k = 0; k < p->n; k++) {
        fns[k] = p->fields[k].ref != LUA_NOREF ? lcem_lua_field_call : NULL;
        uds[k] = p->fields[k].ref != LUA_NOREF ? (void *)&p->fields[k] : NULL;
    }
    return 0;
}

static void record_scene(lua_State *L, scene_ud *sc)
{
    lcem_run_record *r = &sc->host->record;
    r->scenes = grow(L, r->scenes, &r->n_scenes, sizeof *r->scenes);
    sc->record = (int)r->n_scenes - 1;
    lcem_rec_scene *o = &r->scenes[sc->record];
    o->size[0] = sc->opts.size[0];
    o->size[1] = sc->opts.size[1];
    o->cells[0] = sc->opts.cells[0];
    o->cells[1] = sc->opts.cells[1];
    o->quad_degree = sc->opts.quad_degree;
    o->threads = sc->opts.threads;
    o->stress_scale = sc->opts.stress_scale;
    o->nodes = (long long)(sc->opts.cells[0] + 1) * (sc->opts.cells[1] + 1);
    o->dofs = 3 * (long long)lcem_scene_ncontrol(sc->s);
    o->elements = 2LL * sc->opts.cells[0] * sc->opts.cells[1];
    o->nterms = sc->nterms;
    for (int k = 0; k < sc->nterms && k < LCEM_MAX_TERMS; k++) {
        snprintf(o->term_label[k], sizeof o->term_label[k], "%s", lcem_scene_term_label(sc->s, k));
        snprintf(o->term_plugin[k], sizeof o->term_plugin[k], "%s", lcem_scene_term_ops(sc->s, k)->name);
    }
    o->pin = sc->pin;
    for (int e = 0; e < 4; e++) {
        const edge_bc *b = &sc->edge[e];
        o->bc_kind[e] = b->kind;
        if (b->kind == LCEM_BC_FREE)
            snprintf(o->boundary[e], sizeof o->boundary[e], "free");
        else
            snprintf(o->boundary[e], sizeof o->boundary[e], "%s%s%s%s (%s)", bc_kind_name(b->kind),
                     b->name[0] ? " '" : "", b->name, b->name[0] ? "'" : "", b->where);
    }
}

/* Coarse-to-fine continuation needs every level to be a mesh: cells
 * divisible by 2^(levels-1), and (refinement being exact only for the flat
 * parametrisation the transfers use) a flat reference. */
static void check_levels(lua_State *L, int levels, const int cells[2], int curved, const char *owner, const char *at)
{
    if (levels <= 1) return;
    int f = 1 << (levels - 1);
    if (cells[0] < f || cells[1] < f)
        RAISE_AT(L, at, "%s: levels = %d makes the coarsest mesh %dx%d / %d, fewer than 1 cell; cells = %dx%d", owner,
                 levels, cells[0], cells[1], f, cells[0], cells[1]);
    if (cells[0] % f || cells[1] % f)
        RAISE_AT(L, at, "%s: levels = %d needs cells divisible by %d; cells = %dx%d", owner, levels, f, cells[0],
                 cells[1]);
    if (curved)
        RAISE_AT(L, at, "%s: levels > 1 needs a flat reference; this scene's was set by scene:set_reference", owner);
}

/* lcem.scene{...} */
static int l_scene(lua_State *L)
{
    static const char *const keys[] = {"size", "cells", "quadrature", "threads", "stress_scale",
                                       "terms", "boundary", "pin", "levels", NULL};
    static const char *const bkeys[] = {"left", "right", "bottom", "top", NULL};
    lcem_lua_host *host = get_host(L);
    char at[LCEM_LUA_WHERE_MAX], val[64];
    lcem_lua_where(L, 1, at, sizeof at);
    if (lua_type(L, 1) != LUA_TTABLE)
        return RAISE_AT(L, at, "lcem.scene: expects a table { size = ..., cells = ..., terms = ..., boundary = ... }, "
                        "got %s", lcem_lua_describe(L, 1, val, sizeof val));
    lua_settop(L, 1);
    luaL_checkstack(L, 48, "lcem.scene");
    lcem_lua_check_keys(L, 1, keys, "lcem.scene", at);

    /* 1. Validate everything while no C resource exists. */
    lcem_scene_opts opts = LCEM_SCENE_OPTS_DEFAULT;
    long long ll;
    double d;
    int pin = 0;
    read_size(L, 1, opts.size, at);
    read_cells(L, 1, opts.cells, at);
    if (opt_integer(L, 1, "quadrature", 1, 30, &ll, "lcem.scene", at)) opts.quad_degree = (int)ll;
    if (opt_integer(L, 1, "threads", 0, 4096, &ll, "lcem.scene", at)) opts.threads = (int)ll;
    if (opt_number(L, 1, "stress_scale", 0.0, INFINITY, 0, &d, "lcem.scene", at)) opts.stress_scale = d;
    opt_boolean(L, 1, "pin", &pin, "lcem.scene", at);
    int levels = 1;
    if (opt_integer(L, 1, "levels", 1, LCEM_MAX_LEVELS, &ll, "lcem.scene", at)) levels = (int)ll;
    check_levels(L, levels, opts.cells, 0, "lcem.scene", at);

    int ty = lua_getfield(L, 1, "terms"); /* index 2 */
    if (ty != LUA_TTABLE)
        return RAISE_AT(L, at, "lcem.scene: 'terms' must be a list of lcem.term(...) descriptors, got %s",
                        lcem_lua_describe(L, -1, val, sizeof val));
    lua_Integer nterms = luaL_len(L, 2);
    if (nterms < 1) return RAISE_AT(L, at, "lcem.scene: 'terms' is empty; at least one energy term is needed");
    if (nterms > LCEM_MAX_TERMS)
        return RAISE_AT(L, at, "lcem.scene: %lld terms, at most %d are supported", (long long)nterms, LCEM_MAX_TERMS);
    lua_pushnil(L);
    while (lua_next(L, 2)) {
        int isnum = 0;
        lua_Integer i = lua_type(L, -2) == LUA_TNUMBER ? lua_tointegerx(L, -2, &isnum) : 0;
        if (!isnum || i < 1 || i > nterms)
            return RAISE_AT(L, at, "lcem.scene: 'terms' must be a list {t1, t2, ...}; found the key %s",
                            lcem_lua_describe(L, -2, val, sizeof val));
        term_ud *t = luaL_testudata(L, -1, TERM_MT);
        if (!t)
            return RAISE_AT(L, at, "lcem.scene: terms[%lld] must be an lcem.term(...) descriptor, got %s", (long long)i,
                            lcem_lua_describe(L, -1, val, sizeof val));
        lua_pop(L, 1);
    }
    for (lua_Integer i = 1; i <= nterms; i++) {
        lua_rawgeti(L, 2, i);
        term_ud *t = lua_touserdata(L, -1);
        for (lua_Integer j = 1; j < i; j++) {
            lua_rawgeti(L, 2, j);
            term_ud *u = lua_touserdata(L, -1);
            if (strcmp(u->label, t->label) == 0)
                return RAISE_AT(L, at, "lcem.scene: terms[%lld] and terms[%lld] are both labelled '%s' (%s and %s); "
                                "give one a label: lcem.term(name, {...}, \"other\")",
                                (long long)j, (long long)i, t->label, u->where, t->where);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }

    bc_spec bc[4];
    ty = lua_getfield(L, 1, "boundary"); /* index 3 */
    if (ty != LUA_TNIL && ty != LUA_TTABLE)
        return RAISE_AT(L, at, "lcem.scene: 'boundary' must be a table { left = ..., right = ..., bottom = ..., top = ... }, "
                        "got %s", lcem_lua_describe(L, -1, val, sizeof val));
    if (ty == LUA_TTABLE) lcem_lua_check_keys(L, 3, bkeys, "lcem.scene: boundary", at);
    for (int e = 0; e < 4; e++) {
        if (ty == LUA_TTABLE)
            lua_getfield(L, 3, edge_names[e]);
        else
            lua_pushnil(L);
        int vidx = lua_gettop(L);
        read_boundary(L, vidx, e, opts.size, &bc[e], at);
        /* the curve/slope functions stay on the stack above vidx */
    }

    /* 2. The userdata, empty, then the C scene. */
    scene_ud *sc = lua_newuserdatauv(L, sizeof *sc, 1);
    memset(sc, 0, sizeof *sc);
    int sc_idx = lua_gettop(L);
    sc->host = host;
    sc->L = L;
    sc->opts = opts;
    snprintf(sc->where, sizeof sc->where, "%s", at);
    for (int e = 0; e < 4; e++) sc->edge[e].gamma_ref = sc->edge[e].slope_ref = LUA_NOREF;
    luaL_setmetatable(L, SCENE_MT);
    lua_newtable(L);
    lua_setiuservalue(L, sc_idx, 1);

    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_create(&sc->s, &opts, &err)) return RAISE_AT(L, at, "lcem.scene: %s", err.msg);

    lcem_field_fn fns[64];
    void *uds[64];
    lua_getiuservalue(L, sc_idx, 1);
    int uv = lua_gettop(L);
    for (lua_Integer i = 1; i <= nterms; i++) {
        lua_rawgeti(L, 2, i);
        term_ud *t = lua_touserdata(L, -1);
        lua_getiuservalue(L, -1, 1);
        lcem_lua_params *p = lua_touserdata(L, -1);
        if (p->n > 64) return RAISE_AT(L, at, "lcem.scene: term '%s' has more than 64 parameters", t->ops->name);
        int idx = scene_bind_params(L, sc, p, fns, uds, &err);
        if (idx == 0)
            idx = lcem_scene_add_term(sc->s, t->label, t->ops, p->values, p->any_function ? fns : NULL,
                                      p->any_function ? uds : NULL, &err);
        if (idx < 0)
            return RAISE_AT(L, at, "lcem.scene: term '%s' (%s): %s", t->label, t->where, err.msg);
        lua_rawseti(L, uv, idx + 1); /* keep its parameters (and functions) alive */
        lua_pop(L, 1);
        sc->nterms++;
    }
    lua_pop(L, 1);

    for (int e = 0; e < 4; e++) {
        edge_bc *b = &sc->edge[e];
        b->kind = bc[e].kind;
        snprintf(b->where, sizeof b->where, "%s", bc[e].where);
        snprintf(b->name, sizeof b->name, "%s", bc[e].name);
        if (b->kind == LCEM_BC_FREE) continue;
        lua_pushvalue(L, bc[e].curve_idx);
        b->gamma_ref = luaL_ref(L, LUA_REGISTRYINDEX);
        b->gamma_ctx = (curve_ctx){sc, e, 0};
        if (bc[e].slope_idx) {
            lua_pushvalue(L, bc[e].slope_idx);
            b->slope_ref = luaL_ref(L, LUA_REGISTRYINDEX);
            b->slope_ctx = (curve_ctx){sc, e, 1};
        }
        if (lcem_scene_set_edge(sc->s, (lcem_edge)e, (lcem_bc_kind)b->kind, curve_call, &b->gamma_ctx,
                                bc[e].slope_idx ? curve_call : NULL, bc[e].slope_idx ? &b->slope_ctx : NULL, &err))
            return RAISE_AT(L, b->where, "boundary '%s': %s", edge_names[e], err.msg);
    }
    sc->pin = pin;
    sc->levels = levels;
    if (pin && lcem_scene_set_pinning(sc->s, 1, &err)) return RAISE_AT(L, at, "lcem.scene: pin: %s", err.msg);
    if (lcem_scene_build_constraints(sc->s, &err)) return RAISE_AT(L, at, "lcem.scene: %s", err.msg);
    if (lcem_scene_apply_constraints(sc->s, &err)) return RAISE_AT(L, at, "lcem.scene: %s", err.msg);
    record_scene(L, sc);
    lua_pushvalue(L, sc_idx);
    return 1;
}

static int scene_close(lua_State *L)
{
    scene_ud *sc = luaL_checkudata(L, 1, SCENE_MT);
    scene_release(L, sc);
    return 0;
}

typedef struct map_ctx {
    lua_State *L;
    int fn;
} map_ctx;

static int map_call(void *ud, const double X[2], double out[3], lcem_error *err)
{
    map_ctx *m = ud;
    lua_State *L = m->L;
    char x1[40], x2[40], got[64];
    if (!lua_checkstack(L, 8)) return lcem_error_set(err, LCEM_ERR_NOMEM, "set_configuration: Lua stack exhausted");
    int top = lua_gettop(L);
    lua_pushvalue(L, m->fn);
    lua_pushnumber(L, X[0]);
    lua_pushnumber(L, X[1]);
    lcem_fmt_number(X[0], x1, sizeof x1);
    lcem_fmt_number(X[1], x2, sizeof x2);
    if (lua_pcall(L, 2, LUA_MULTRET, 0) != LUA_OK) {
        const char *msg = lua_tostring(L, -1);
        lcem_error_set(err, LCEM_ERR_CALLBACK, "set_configuration: the map failed at X = (%s, %s): %s", x1, x2,
                       msg ? msg : "(error object is not a string)");
        lua_settop(L, top);
        return LCEM_ERR_CALLBACK;
    }
    int nret = lua_gettop(L) - top, rc = 0;
    if (nret != 3)
        rc = lcem_error_set(err, LCEM_ERR_CALLBACK,
                            "set_configuration: the map returned %d value%s at X = (%s, %s); expected 3 numbers (x, y, z)",
                            nret, nret == 1 ? "" : "s", x1, x2);
    for (int k = 0; k < 3 && rc == 0; k++) {
        int i = top + 1 + k;
        if (lua_type(L, i) != LUA_TNUMBER || !isfinite(lua_tonumber(L, i)))
            rc = lcem_error_set(err, LCEM_ERR_CALLBACK,
                                "set_configuration: the map returned %s as value %d at X = (%s, %s); expected a finite "
                                "number",
                                lcem_lua_describe(L, i, got, sizeof got), k + 1, x1, x2);
        else
            out[k] = lua_tonumber(L, i);
    }
    lua_settop(L, top);
    return rc;
}

static int scene_set_configuration(lua_State *L)
{
    scene_ud *sc = check_scene(L, 1);
    char val[64];
    lcem_error err;
    lcem_error_clear(&err);
    int t = lua_type(L, 2);
    if (t != LUA_TNONE && t != LUA_TNIL && t != LUA_TFUNCTION)
        return lcem_lua_raise(L, 1, NULL, "scene:set_configuration: expects a function(X1, X2) -> x, y, z or nil, got %s",
                              lcem_lua_describe(L, 2, val, sizeof val));
    map_ctx m = {L, 2};
    int rc = t == LUA_TFUNCTION ? lcem_scene_set_configuration(sc->s, map_call, &m, &err)
                                : lcem_scene_set_configuration(sc->s, NULL, NULL, &err);
    if (rc) return raise_err(L, "scene:set_configuration: ", &err);
    return 0;
}

/* scene:set_reference(function(X1, X2) return x, y, z end): a curved
 * reference surface over the parameter rectangle (core/scene.h); the
 * configuration is reset to it. */
static int scene_set_reference(lua_State *L)
{
    scene_ud *sc = check_scene(L, 1);
    char val[64];
    lcem_error err;
    lcem_error_clear(&err);
    if (lua_type(L, 2) != LUA_TFUNCTION)
        return lcem_lua_raise(L, 1, NULL, "scene:set_reference: expects a function(X1, X2) -> x, y, z, got %s",
                              lcem_lua_describe(L, 2, val, sizeof val));
    map_ctx m = {L, 2};
    if (lcem_scene_set_reference(sc->s, map_call, &m, &err)) return raise_err(L, "scene:set_reference: ", &err);
    sc->curved = 1;
    return 0;
}

static int scene_apply_constraints(lua_State *L)
{
    scene_ud *sc = check_scene(L, 1);
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_apply_constraints(sc->s, &err)) return raise_err(L, "scene:apply_constraints: ", &err);
    return 0;
}

/* Push { total, terms = {label = J}, gnorm, admissible } and fill rec. */
static void push_energy(lua_State *L, scene_ud *sc, const lcem_eval_result *res, lcem_rec_energy *rec)
{
    lua_createtable(L, 0, 4);
    lua_pushnumber(L, res->total);
    lua_setfield(L, -2, "total");
    lua_createtable(L, 0, sc->nterms);
    for (int k = 0; k < sc->nterms; k++) {
        lua_pushnumber(L, res->term[k]);
        lua_setfield(L, -2, lcem_scene_term_label(sc->s, k));
    }
    lua_setfield(L, -2, "terms");
    lua_pushnumber(L, res->gnorm);
    lua_setfield(L, -2, "gnorm");
    lua_pushboolean(L, res->admissible);
    lua_setfield(L, -2, "admissible");
    if (rec) {
        rec->nterms = sc->nterms;
        rec->total = res->total;
        rec->gnorm = res->gnorm;
        rec->admissible = res->admissible;
        for (int k = 0; k < sc->nterms; k++) {
            snprintf(rec->label[k], sizeof rec->label[k], "%s", lcem_scene_term_label(sc->s, k));
            rec->term[k] = res->term[k];
        }
    }
}

static double *grad_buffer(lua_State *L, scene_ud *sc)
{
    size_t n = 3 * (size_t)lcem_scene_ncontrol(sc->s);
    return lua_newuserdatauv(L, (n ? n : 1) * sizeof(double), 0); /* collected with the stack */
}

static int scene_evaluate(lua_State *L)
{
    scene_ud *sc = check_scene(L, 1);
    lcem_error err;
    lcem_error_clear(&err);
    lcem_eval_result res;
    memset(&res, 0, sizeof res);
    double *g = grad_buffer(L, sc);
    if (lcem_scene_evaluate(sc->s, &res, g, &err)) return raise_err(L, "scene:evaluate: ", &err);
    push_energy(L, sc, &res, NULL);
    return 1;
}

/* scene:stability{ k = 4 } -> { eigenvalues = {...} (N/m^3, ascending),
 * positive_definite, negative, zero, shift, residuals = {...}, converged,
 * iterations, time } : the smallest eigenvalues of the constrained exact
 * Hessian in the lumped-mass metric (core/stability.h). */
static int scene_stability(lua_State *L)
{
    static const char *const keys[] = {"k", NULL};
    scene_ud *sc = check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    long long k = 4;
    if (!lua_isnoneornil(L, 2)) {
        if (lua_type(L, 2) != LUA_TTABLE) return RAISE_AT(L, at, "scene:stability: expects a table { k = ... } or nothing");
        lcem_lua_check_keys(L, 2, keys, "scene:stability", at);
        opt_integer(L, 2, "k", 1, LCEM_STABILITY_MAX_K, &k, "scene:stability", at);
    }
    double lam[LCEM_STABILITY_MAX_K];
    lcem_stability_info info;
    lcem_error err;
    lcem_error_clear(&err);
    memset(&info, 0, sizeof info);
    int rc = lcem_scene_stability(sc->s, (int)k, lam, &info, &err);
    if (rc < 0) return RAISE_AT(L, at, "scene:stability: %s", err.msg);
    /* record it with this scene's latest solve, for the JSON summary */
    lcem_run_record *rec = &sc->host->record;
    for (size_t i = rec->n_solves; i-- > 0;)
        if (rec->solves[i].scene == sc->record) {
            rec->solves[i].n_stability = info.k;
            for (int q = 0; q < info.k; q++) rec->solves[i].stability[q] = lam[q];
            rec->solves[i].stability_definite = info.positive_definite;
            break;
        }
    lua_createtable(L, 0, 10);
    lua_createtable(L, (int)k, 0);
    for (int i = 0; i < info.k; i++) {
        lua_pushnumber(L, lam[i]);
        lua_rawseti(L, -2, i + 1);
    }
    lua_setfield(L, -2, "eigenvalues");
    lua_createtable(L, (int)k, 0);
    for (int i = 0; i < info.k; i++) {
        lua_pushnumber(L, info.residual[i]);
        lua_rawseti(L, -2, i + 1);
    }
    lua_setfield(L, -2, "residuals");
    lua_pushboolean(L, info.positive_definite);
    lua_setfield(L, -2, "positive_definite");
    lua_pushinteger(L, info.negative);
    lua_setfield(L, -2, "negative");
    lua_pushinteger(L, info.zero);
    lua_setfield(L, -2, "zero");
    lua_pushnumber(L, info.shift);
    lua_setfield(L, -2, "shift");
    lua_pushinteger(L, info.converged);
    lua_setfield(L, -2, "converged");
    lua_pushinteger(L, info.iterations);
    lua_setfield(L, -2, "iterations");
    lua_pushnumber(L, info.time_hessian + info.time_factor + info.time_lanczos);
    lua_setfield(L, -2, "time");
    lua_pushboolean(L, rc == 0);
    lua_setfield(L, -2, "ok");
    return 1;
}

static int find_term(lua_State *L, scene_ud *sc, int idx, const char *method)
{
    char val[64];
    if (lua_type(L, idx) == LUA_TNUMBER) {
        int isnum = 0;
        lua_Integer i = lua_tointegerx(L, idx, &isnum);
        if (!isnum || i < 1 || i > sc->nterms)
            return lcem_lua_raise(L, 1, NULL, "scene:%s: term index %s is not in 1..%d", method,
                                  lcem_lua_describe(L, idx, val, sizeof val), sc->nterms);
        return (int)i - 1;
    }
    if (lua_type(L, idx) != LUA_TSTRING)
        return lcem_lua_raise(L, 1, NULL, "scene:%s: expects a term label or index, got %s", method,
                              lcem_lua_describe(L, idx, val, sizeof val));
    const char *label = lua_tostring(L, idx);
    char list[512] = "";
    for (int k = 0; k < sc->nterms; k++) {
        const char *l = lcem_scene_term_label(sc->s, k);
        if (strcmp(l, label) == 0) return k;
        size_t used = strlen(list);
        snprintf(list + used, sizeof list - used, "%s%s", k ? ", " : "", l);
    }
    return lcem_lua_raise(L, 1, NULL, "scene:%s: no term labelled '%s'; the scene has: %s", method, label, list);
}

static int scene_set_term(lua_State *L)
{
    scene_ud *sc = check_scene(L, 1);
    int k = find_term(L, sc, 2, "set_term");
    char val[64];
    if (lua_type(L, 3) != LUA_TTABLE)
        return lcem_lua_raise(L, 1, NULL, "scene:set_term: expects a table of parameters, got %s",
                              lcem_lua_describe(L, 3, val, sizeof val));
    lua_settop(L, 3);
    lua_getiuservalue(L, 1, 1);           /* 4 */
    lua_rawgeti(L, 4, k + 1);             /* 5: current params */
    const lcem_lua_params *base = lua_touserdata(L, 5);
    const lcem_energy_ops *ops = lcem_scene_term_ops(sc->s, k);
    lcem_lua_params *p = lcem_lua_params_new(L, ops->params, ops->n_params, base->owner); /* 6 */
    lcem_lua_params_read(L, p, 3, base, 1, NULL);
    lcem_field_fn fns[64];
    void *uds[64];
    if (p->n > 64) return lcem_lua_raise(L, 1, NULL, "scene:set_term: more than 64 parameters");
    lcem_error err;
    lcem_error_clear(&err);
    if (scene_bind_params(L, sc, p, fns, uds, &err) || lcem_scene_set_term_params(sc->s, k, p->values, p->any_function ? fns : NULL, p->any_function ? uds : NULL,
                                   &err))
        return raise_err(L, "scene:set_term: ", &err);
    lua_rawseti(L, 4, k + 1);
    return 0;
}

static int scene_enable_term(lua_State *L)
{
    scene_ud *sc = check_scene(L, 1);
    int k = find_term(L, sc, 2, "enable_term");
    char val[64];
    if (lua_type(L, 3) != LUA_TBOOLEAN)
        return lcem_lua_raise(L, 1, NULL, "scene:enable_term: expects true or false, got %s",
                              lcem_lua_describe(L, 3, val, sizeof val));
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_enable_term(sc->s, k, lua_toboolean(L, 3), &err)) return raise_err(L, "scene:enable_term: ", &err);
    return 0;
}

/* scene:set_boundary{ left = B, ... }: new curves for some edges (a new
 * stage, e.g. continuation of the boundary motion); edges not named keep
 * theirs.  The next evaluate/solve moves the constrained points. */
static int scene_set_boundary(lua_State *L)
{
    static const char *const bkeys[] = {"left", "right", "bottom", "top", NULL};
    scene_ud *sc = check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX], val[64];
    lcem_lua_where(L, 1, at, sizeof at);
    if (lua_type(L, 2) != LUA_TTABLE)
        return RAISE_AT(L, at, "scene:set_boundary: expects a table { left = ..., right = ..., bottom = ..., top = ... }, "
                        "got %s", lcem_lua_describe(L, 2, val, sizeof val));
    lua_settop(L, 2);
    luaL_checkstack(L, 24, "scene:set_boundary");
    lcem_lua_check_keys(L, 2, bkeys, "scene:set_boundary", at);
    bc_spec bc[4];
    int given[4];
    for (int e = 0; e < 4; e++) {
        given[e] = lua_getfield(L, 2, edge_names[e]) != LUA_TNIL;
        read_boundary(L, lua_gettop(L), e, sc->opts.size, &bc[e], at);
    }
    lcem_error err;
    lcem_error_clear(&err);
    for (int e = 0; e < 4; e++) {
        if (!given[e]) continue;
        edge_bc *b = &sc->edge[e], old = *b;
        b->kind = bc[e].kind;
        snprintf(b->where, sizeof b->where, "%s", bc[e].where);
        snprintf(b->name, sizeof b->name, "%s", bc[e].name);
        b->gamma_ref = b->slope_ref = LUA_NOREF;
        if (b->kind != LCEM_BC_FREE) {
            lua_pushvalue(L, bc[e].curve_idx);
            b->gamma_ref = luaL_ref(L, LUA_REGISTRYINDEX);
            if (bc[e].slope_idx) {
                lua_pushvalue(L, bc[e].slope_idx);
                b->slope_ref = luaL_ref(L, LUA_REGISTRYINDEX);
            }
        }
        b->gamma_ctx = (curve_ctx){sc, e, 0};
        b->slope_ctx = (curve_ctx){sc, e, 1};
        int free_edge = b->kind == LCEM_BC_FREE;
        int rc = lcem_scene_replace_edge(sc->s, (lcem_edge)e, (lcem_bc_kind)b->kind, free_edge ? NULL : curve_call,
                                         free_edge ? NULL : &b->gamma_ctx, bc[e].slope_idx ? curve_call : NULL,
                                         bc[e].slope_idx ? &b->slope_ctx : NULL, &err);
        if (rc) {
            /* the scene keeps the old edge: restore its record */
            if (b->gamma_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, b->gamma_ref);
            if (b->slope_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, b->slope_ref);
            *b = old;
            return RAISE_AT(L, bc[e].where, "scene:set_boundary: boundary '%s': %s", edge_names[e], err.msg);
        }
        if (old.gamma_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, old.gamma_ref);
        if (old.slope_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, old.slope_ref);
    }
    return 0;
}

static int scene_info(lua_State *L)
{
    scene_ud *sc = check_scene(L, 1);
    lua_createtable(L, 0, 8);
    lua_pushinteger(L, (lua_Integer)lcem_scene_ncontrol(sc->s));
    lua_setfield(L, -2, "control_points");
    lua_pushinteger(L, (lua_Integer)(sc->opts.cells[0] + 1) * (sc->opts.cells[1] + 1));
    lua_setfield(L, -2, "nodes");
    lua_pushinteger(L, 3 * (lua_Integer)lcem_scene_ncontrol(sc->s));
    lua_setfield(L, -2, "dofs");
    lua_pushinteger(L, 2 * (lua_Integer)sc->opts.cells[0] * sc->opts.cells[1]);
    lua_setfield(L, -2, "elements");
    lua_createtable(L, 2, 0);
    lua_pushinteger(L, sc->opts.cells[0]);
    lua_rawseti(L, -2, 1);
    lua_pushinteger(L, sc->opts.cells[1]);
    lua_rawseti(L, -2, 2);
    lua_setfield(L, -2, "cells");
    lua_createtable(L, 2, 0);
    lua_pushnumber(L, sc->opts.size[0]);
    lua_rawseti(L, -2, 1);
    lua_pushnumber(L, sc->opts.size[1]);
    lua_rawseti(L, -2, 2);
    lua_setfield(L, -2, "size");
    lua_createtable(L, sc->nterms, 0);
    for (int k = 0; k < sc->nterms; k++) {
        lua_pushstring(L, lcem_scene_term_label(sc->s, k));
        lua_rawseti(L, -2, k + 1);
    }
    lua_setfield(L, -2, "terms");
    lcem_scene_counts cnt;
    lcem_error err;
    if (lcem_scene_counts_get(sc->s, &cnt, &err) == 0) {
        lua_pushinteger(L, (lua_Integer)cnt.free);
        lua_setfield(L, -2, "free");
        lua_pushinteger(L, (lua_Integer)cnt.constraints);
        lua_setfield(L, -2, "constraints");
        lua_pushinteger(L, (lua_Integer)cnt.quad_points);
        lua_setfield(L, -2, "quad_points");
        lua_pushinteger(L, cnt.quad_degree);
        lua_setfield(L, -2, "quad_degree");
        lua_pushnumber(L, cnt.residual);
        lua_setfield(L, -2, "constraint_residual");
        lua_pushnumber(L, cnt.corner_mismatch);
        lua_setfield(L, -2, "corner_mismatch");
    }
    return 1;
}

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
static scene_ud *level_scene(lua_State *L, scene_ud *sc, int sc_idx, const int cells[2], const char *at)
{
    luaL_checkstack(L, 16, "scene:solve");
    sc_idx = lua_absindex(L, sc_idx);
    scene_ud *lv = lua_newuserdatauv(L, sizeof *lv, 1);
    memset(lv, 0, sizeof *lv);
    int lv_idx = lua_gettop(L);
    lv->host = sc->host;
    lv->L = L;
    lv->opts = sc->opts;
    lv->opts.cells[0] = cells[0];
    lv->opts.cells[1] = cells[1];
    lv->record = -1;
    lv->levels = 1;
    snprintf(lv->where, sizeof lv->where, "%s", sc->where);
    for (int e = 0; e < 4; e++) lv->edge[e].gamma_ref = lv->edge[e].slope_ref = LUA_NOREF;
    luaL_setmetatable(L, SCENE_MT);
    lua_newtable(L);
    lua_setiuservalue(L, lv_idx, 1);

    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_create(&lv->s, &lv->opts, &err))
        RAISE_AT(L, at, "scene:solve: level %dx%d: %s", cells[0], cells[1], err.msg);
    lcem_field_fn fns[64];
    void *uds[64];
    lua_getiuservalue(L, sc_idx, 1); /* the current parameters of sc's terms */
    lua_getiuservalue(L, lv_idx, 1);
    int fuv = lua_gettop(L) - 1, luv = lua_gettop(L);
    for (int k = 0; k < sc->nterms; k++) {
        lua_rawgeti(L, fuv, k + 1);
        lcem_lua_params *p = lua_touserdata(L, -1);
        const char *label = lcem_scene_term_label(sc->s, k);
        int idx = scene_bind_params(L, lv, p, fns, uds, &err);
        if (idx == 0)
            idx = lcem_scene_add_term(lv->s, label, lcem_scene_term_ops(sc->s, k), p->values,
                                      p->any_function ? fns : NULL, p->any_function ? uds : NULL, &err);
        if (idx >= 0) idx = lcem_scene_enable_term(lv->s, idx, lcem_scene_term_enabled(sc->s, k), &err) ? -1 : idx;
        if (idx < 0) RAISE_AT(L, at, "scene:solve: level %dx%d: term '%s': %s", cells[0], cells[1], label, err.msg);
        lua_rawseti(L, luv, k + 1); /* keeps the parameters (and functions) alive */
        lv->nterms++;
    }
    lua_pop(L, 2);
    for (int e = 0; e < 4; e++) {
        const edge_bc *b = &sc->edge[e];
        edge_bc *c = &lv->edge[e];
        c->kind = b->kind;
        snprintf(c->where, sizeof c->where, "%s", b->where);
        snprintf(c->name, sizeof c->name, "%s", b->name);
        if (b->kind == LCEM_BC_FREE) continue;
        lua_rawgeti(L, LUA_REGISTRYINDEX, b->gamma_ref);
        c->gamma_ref = luaL_ref(L, LUA_REGISTRYINDEX);
        c->gamma_ctx = (curve_ctx){lv, e, 0};
        if (b->slope_ref != LUA_NOREF) {
            lua_rawgeti(L, LUA_REGISTRYINDEX, b->slope_ref);
            c->slope_ref = luaL_ref(L, LUA_REGISTRYINDEX);
            c->slope_ctx = (curve_ctx){lv, e, 1};
        }
        int slope = c->slope_ref != LUA_NOREF;
        if (lcem_scene_set_edge(lv->s, (lcem_edge)e, (lcem_bc_kind)c->kind, curve_call, &c->gamma_ctx,
                                slope ? curve_call : NULL, slope ? &c->slope_ctx : NULL, &err))
            RAISE_AT(L, c->where, "scene:solve: level %dx%d: boundary '%s': %s", cells[0], cells[1], edge_names[e],
                     err.msg);
    }
    lv->pin = sc->pin;
    if ((lv->pin && lcem_scene_set_pinning(lv->s, 1, &err)) || lcem_scene_build_constraints(lv->s, &err))
        RAISE_AT(L, at, "scene:solve: level %dx%d: %s", cells[0], cells[1], err.msg);
    return lv;
}

/* Mark solve record ri failed with err and raise (nothing C-side is live
 * outside userdata). */
static int level_fail(lua_State *L, size_t ri, int code, const char *status, const char *at, const char *fmt,
                      const char *stage, const int cells[2], const char *msg)
{
    lcem_rec_solve *r = &get_host(L)->record.solves[ri];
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
static int solve_coarse_levels(lua_State *L, scene_ud *sc, const lcem_solve_opts *so, double coarse_gtol, int nlev,
                               size_t ri, double t0, const char *at)
{
    lcem_lua_host *host = sc->host;
    lcem_error err;
    lcem_error_clear(&err);
    int base = lua_gettop(L), spent = 0;
    scene_ud *prev = NULL;
    char name[160];
    for (int k = 0; k < nlev - 1; k++) {
        int cells[2] = {sc->opts.cells[0] >> (nlev - 1 - k), sc->opts.cells[1] >> (nlev - 1 - k)};
        scene_ud *cur = level_scene(L, sc, 1, cells, at);
        int rc = prev ? lcem_scene_refine_from(cur->s, prev->s, &err) : lcem_scene_interpolate_from(cur->s, sc->s, &err);
        if (prev) { /* the coarser level is done: free it now, not at the next collection */
            scene_release(L, prev);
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
    scene_release(L, prev);
    lua_settop(L, base);
    if (rc) return level_fail(L, ri, rc, "failed", at, "scene:solve '%s': level %dx%d: %s", so->stage_name, sc->opts.cells, err.msg);
    return spent;
}

static int scene_solve(lua_State *L)
{
    static const char *const keys[] = {"backend", "options", "gtol", "ftol", "max_iter", "max_evals",
                                       "max_time", "history", "name", "progress", "levels", "coarse_gtol", NULL};
    scene_ud *sc = check_scene(L, 1);
    lcem_lua_host *host = sc->host;
    char at[LCEM_LUA_WHERE_MAX], val[64];
    lcem_lua_where(L, 1, at, sizeof at);
    if (lua_type(L, 2) != LUA_TTABLE)
        return RAISE_AT(L, at, "scene:solve: expects a table { backend = \"...\", gtol = ..., ... }, got %s",
                        lcem_lua_describe(L, 2, val, sizeof val));
    lua_settop(L, 2);
    lcem_lua_check_keys(L, 2, keys, "scene:solve", at);
    const char *backend = opt_string(L, 2, "backend", "scene:solve", at);
    if (!backend) return RAISE_AT(L, at, "scene:solve: 'backend' is missing (see `lcem plugins` for the backends)");
    const lcem_solver_ops *ops;
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_registry_solver(host->registry, backend, &ops, &err)) return RAISE_AT(L, at, "scene:solve: %s", err.msg);
    if (ops->n_params > 32) return RAISE_AT(L, at, "scene:solve: backend '%s' has more than 32 parameters", backend);
    char owner[LCEM_LUA_OWNER_MAX];
    snprintf(owner, sizeof owner, "backend '%s' options", ops->name);
    lua_getfield(L, 2, "options"); /* 3 */
    lcem_lua_params *p = lcem_lua_params_new(L, ops->params, ops->n_params, owner); /* 4 */
    lcem_lua_params_read(L, p, 3, NULL, 1, at);
    double c[2];
    centre_of(sc, c);
    if (lcem_lua_params_bind(p, L, c, &err)) return RAISE_AT(L, at, "scene:solve: %s", err.msg);

    lcem_solve_opts so = {0};
    so.backend = ops;
    so.backend_values = p->values;
    so.gtol = 1e-8;
    so.progress = !host->quiet;
    double d;
    long long ll;
    if (opt_number(L, 2, "gtol", 0.0, INFINITY, 1, &d, "scene:solve", at)) so.gtol = d;
    double coarse_gtol = so.gtol;
    if (opt_number(L, 2, "coarse_gtol", 0.0, INFINITY, 1, &d, "scene:solve", at)) coarse_gtol = d;
    if (opt_number(L, 2, "ftol", 0.0, 1.0, 0, &d, "scene:solve", at)) so.ftol = d;
    if (opt_integer(L, 2, "max_iter", 0, LLONG_MAX, &ll, "scene:solve", at)) so.max_iter = (long)ll;
    if (opt_integer(L, 2, "max_evals", 0, LLONG_MAX, &ll, "scene:solve", at)) so.max_evals = (long)ll;
    if (opt_number(L, 2, "max_time", 0.0, INFINITY, 0, &d, "scene:solve", at)) so.max_time = d;
    so.history_csv = opt_string(L, 2, "history", "scene:solve", at);
    if (so.history_csv && !*so.history_csv) return RAISE_AT(L, at, "scene:solve: 'history' is an empty file name");
    int prog;
    if (opt_boolean(L, 2, "progress", &prog, "scene:solve", at)) so.progress = prog && !host->quiet;
    int nlev = sc->levels;
    if (opt_integer(L, 2, "levels", 1, LCEM_MAX_LEVELS, &ll, "scene:solve", at)) nlev = (int)ll;
    if (host->check_mode) nlev = 1; /* lcem check compares derivatives on the given mesh only */
    check_levels(L, nlev, sc->opts.cells, sc->curved, "scene:solve", at);
    char stage[128];
    const char *name = opt_string(L, 2, "name", "scene:solve", at);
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
    rec->solves = grow(L, rec->solves, &rec->n_solves, sizeof *rec->solves);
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
        double *g = grad_buffer(L, sc);
        if (lcem_scene_evaluate(sc->s, &ev, g, &err)) return RAISE_AT(L, at, "scene:solve (check): %s", err.msg);
        lua_pop(L, 1);
        push_energy(L, sc, &ev, &r->energy);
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
        double *g = grad_buffer(L, sc);
        if (lcem_scene_evaluate(sc->s, &ev, g, &err)) return RAISE_AT(L, at, "scene:solve '%s': %s", stage, err.msg);
        lua_pop(L, 1);
        lv->energy = ev.total;
        r = &rec->solves[ri];
        r->wall_time = now_s() - t0;
        snprintf(r->status, sizeof r->status, "%s", lcem_lua_status_key(LCEM_STOP_TIME));
        r->code = LCEM_STOP_TIME;
        snprintf(r->message, sizeof r->message, "max_time = %g s spent on the coarse levels", so.max_time);
        push_energy(L, sc, &ev, &r->energy);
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
    push_energy(L, sc, &res.energy, &r->energy);
    push_result(L, r, lua_gettop(L));
    lua_pushinteger(L, res.inadmissible); /* trial points the backend backed off from */
    lua_setfield(L, -2, "inadmissible");
    if (host->interrupted) return RAISE_AT(L, at, "%s during '%s'", LCEM_LUA_INTERRUPTED_MSG, stage);
    if (status < 0)
        fprintf(stderr, "lcem: warning: %s: stage '%s' (%s) ended %s%s%s\n", at, stage, ops->name, r->status,
                r->message[0] ? ": " : "", r->message);
    return 1;
}

/* ---- lcem.parameters ------------------------------------------------------ */

static int choice_ok(lua_State *L, int choices, int vidx)
{
    lua_Integer n = luaL_len(L, choices);
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, choices, i);
        int eq = lua_rawequal(L, -1, vidx);
        lua_pop(L, 1);
        if (eq) return 1;
    }
    return 0;
}

static void choices_text(lua_State *L, int choices, char *buf, size_t size)
{
    buf[0] = '\0';
    lua_Integer n = luaL_len(L, choices);
    for (lua_Integer i = 1; i <= n; i++) {
        char v[64];
        lua_rawgeti(L, choices, i);
        size_t used = strlen(buf);
        snprintf(buf + used, size - used, "%s%s", i > 1 ? ", " : "", lcem_lua_describe(L, -1, v, sizeof v));
        lua_pop(L, 1);
    }
}

/* Check value at vidx against decl (type tag, choices, min, max); returns an
 * error text or NULL. */
static const char *check_decl(lua_State *L, int decl, int vidx, char type, char *buf, size_t size)
{
    char v[64], a[40];
    if (lua_getfield(L, decl, "choices") == LUA_TTABLE) {
        int ch = lua_gettop(L);
        if (!choice_ok(L, ch, vidx)) {
            char list[256];
            choices_text(L, ch, list, sizeof list);
            snprintf(buf, size, "%s is not one of %s", lcem_lua_describe(L, vidx, v, sizeof v), list);
            lua_pop(L, 1);
            return buf;
        }
    }
    lua_pop(L, 1);
    if (type == 'n' || type == 'i') {
        double x = lua_tonumber(L, vidx);
        if (lua_getfield(L, decl, "min") == LUA_TNUMBER && x < lua_tonumber(L, -1)) {
            snprintf(buf, size, "%s is below the minimum %s", lcem_lua_describe(L, vidx, v, sizeof v),
                     lcem_fmt_number(lua_tonumber(L, -1), a, sizeof a));
            lua_pop(L, 1);
            return buf;
        }
        lua_pop(L, 1);
        if (lua_getfield(L, decl, "max") == LUA_TNUMBER && x > lua_tonumber(L, -1)) {
            snprintf(buf, size, "%s is above the maximum %s", lcem_lua_describe(L, vidx, v, sizeof v),
                     lcem_fmt_number(lua_tonumber(L, -1), a, sizeof a));
            lua_pop(L, 1);
            return buf;
        }
        lua_pop(L, 1);
    }
    return NULL;
}

static const char *type_word(char t)
{
    return t == 'i' ? "an integer" : t == 'n' ? "a number" : t == 'b' ? "a boolean (true or false)" : "a string";
}

/* Parse an --set text to type t; push the value or return 0. */
static int parse_set(lua_State *L, const char *text, char t)
{
    char *end;
    errno = 0;
    switch (t) {
    case 'i': {
        long long v = strtoll(text, &end, 10);
        if (end == text || *end || errno) return 0;
        lua_pushinteger(L, (lua_Integer)v);
        return 1;
    }
    case 'n': {
        double v = strtod(text, &end);
        if (end == text || *end || !isfinite(v)) return 0;
        lua_pushnumber(L, v);
        return 1;
    }
    case 'b':
        if (strcmp(text, "true") == 0) lua_pushboolean(L, 1);
        else if (strcmp(text, "false") == 0) lua_pushboolean(L, 0);
        else return 0;
        return 1;
    default: lua_pushstring(L, text); return 1;
    }
}

static int l_parameters(lua_State *L)
{
    static const char *const dkeys[] = {"default", "doc", "choices", "min", "max", NULL};
    lcem_lua_host *host = get_host(L);
    char at[LCEM_LUA_WHERE_MAX], val[64], msg[512];
    lcem_lua_where(L, 1, at, sizeof at);
    if (lua_type(L, 1) != LUA_TTABLE)
        return RAISE_AT(L, at, "lcem.parameters: expects a table { key = { default = ..., doc = \"...\" }, ... }, got %s",
                        lcem_lua_describe(L, 1, val, sizeof val));
    if (host->record.have_params)
        return RAISE_AT(L, at, "lcem.parameters: called a second time; declare all parameters in one call");
    lua_settop(L, 1);

    /* Sorted key list, so that errors and the record are deterministic. */
    lua_newtable(L); /* 2: array of keys */
    int nkeys = 0;
    lua_pushnil(L);
    while (lua_next(L, 1)) {
        if (lua_type(L, -2) != LUA_TSTRING)
            return RAISE_AT(L, at, "lcem.parameters: keys must be names, got the key %s",
                            lcem_lua_describe(L, -2, val, sizeof val));
        lua_pop(L, 1);
        lua_pushvalue(L, -1);
        lua_rawseti(L, 2, ++nkeys);
    }
    lua_getglobal(L, "table");
    lua_getfield(L, -1, "sort");
    lua_pushvalue(L, 2);
    lua_call(L, 1, 0);
    lua_pop(L, 1);

    /* Validate declarations and their defaults. */
    char *types = lua_newuserdatauv(L, (size_t)nkeys + 1, 0); /* 3 */
    for (int i = 1; i <= nkeys; i++) {
        lua_rawgeti(L, 2, i);
        const char *key = lua_tostring(L, -1);
        lua_pop(L, 1);
        char owner[128];
        snprintf(owner, sizeof owner, "lcem.parameters: '%s'", key);
        if (lua_getfield(L, 1, key) != LUA_TTABLE)
            return RAISE_AT(L, at, "%s must be a table { default = ..., doc = \"...\" }, got %s", owner,
                            lcem_lua_describe(L, -1, val, sizeof val));
        int decl = lua_gettop(L);
        lcem_lua_check_keys(L, decl, dkeys, owner, at);
        int dt = lua_getfield(L, decl, "default");
        char t;
        if (dt == LUA_TNUMBER)
            t = lua_isinteger(L, -1) ? 'i' : 'n';
        else if (dt == LUA_TBOOLEAN)
            t = 'b';
        else if (dt == LUA_TSTRING)
            t = 's';
        else
            return RAISE_AT(L, at, "%s: 'default' must be a number, an integer, a boolean or a string, got %s", owner,
                            lcem_lua_describe(L, -1, val, sizeof val));
        if (t == 'n' && !isfinite(lua_tonumber(L, -1)))
            return RAISE_AT(L, at, "%s: 'default' = %s is not a finite number", owner,
                            lcem_lua_describe(L, -1, val, sizeof val));
        lua_pop(L, 1);
        if (lua_getfield(L, decl, "doc") != LUA_TSTRING)
            return RAISE_AT(L, at, "%s: 'doc' must be a string describing the parameter, got %s", owner,
                            lcem_lua_describe(L, -1, val, sizeof val));
        lua_pop(L, 1);
        int ct = lua_getfield(L, decl, "choices");
        if (ct != LUA_TNIL && (ct != LUA_TTABLE || luaL_len(L, -1) < 1))
            return RAISE_AT(L, at, "%s: 'choices' must be a non-empty list, got %s", owner,
                            lcem_lua_describe(L, -1, val, sizeof val));
        lua_pop(L, 1);
        for (int m = 0; m < 2; m++) {
            int mt = lua_getfield(L, decl, m ? "max" : "min");
            if (mt != LUA_TNIL && (mt != LUA_TNUMBER || (t != 'n' && t != 'i')))
                return RAISE_AT(L, at, "%s: '%s' must be a number and only goes with a numeric default, got %s", owner,
                                m ? "max" : "min", lcem_lua_describe(L, -1, val, sizeof val));
            lua_pop(L, 1);
        }
        lua_getfield(L, decl, "default");
        if (check_decl(L, decl, lua_gettop(L), t, msg, sizeof msg))
            return RAISE_AT(L, at, "%s: the default %s", owner, msg);
        lua_pop(L, 2);
        types[i - 1] = t;
    }

    /* Every --set key must be declared. */
    for (size_t s = 0; s < host->n_set; s++) {
        const char *k = host->set_keys[s];
        int found = 0;
        for (int i = 1; i <= nkeys && !found; i++) {
            lua_rawgeti(L, 2, i);
            found = strcmp(lua_tostring(L, -1), k) == 0;
            lua_pop(L, 1);
        }
        if (!found) {
            char list[512] = "";
            for (int i = 1; i <= nkeys; i++) {
                lua_rawgeti(L, 2, i);
                size_t used = strlen(list);
                snprintf(list + used, sizeof list - used, "%s%s", i > 1 ? ", " : "", lua_tostring(L, -1));
                lua_pop(L, 1);
            }
            return RAISE_AT(L, at, "--set %s=%s: unknown key '%s'; this scenario declares: %s", k, host->set_values[s],
                            k, nkeys ? list : "no parameters");
        }
    }

    /* Values: default, then the last --set of each key. */
    lua_createtable(L, 0, nkeys); /* 4: result */
    for (int i = 1; i <= nkeys; i++) {
        lua_rawgeti(L, 2, i);
        const char *key = lua_tostring(L, -1);
        lua_pop(L, 1);
        lua_getfield(L, 1, key);
        int decl = lua_gettop(L);
        char t = types[i - 1];
        int overridden = 0;
        lua_getfield(L, decl, "default");
        for (size_t s = 0; s < host->n_set; s++) {
            if (strcmp(host->set_keys[s], key) != 0) continue;
            lua_pop(L, 1);
            if (!parse_set(L, host->set_values[s], t)) {
                lua_getfield(L, decl, "default");
                return RAISE_AT(L, at, "--set %s=%s: '%s' must be %s (its default is %s)", key, host->set_values[s], key,
                                type_word(t), lcem_lua_describe(L, -1, val, sizeof val));
            }
            if (check_decl(L, decl, lua_gettop(L), t, msg, sizeof msg))
                return RAISE_AT(L, at, "--set %s=%s: %s", key, host->set_values[s], msg);
            overridden = 1;
        }
        int v = lua_gettop(L);
        host->record.params = grow(L, host->record.params, &host->record.n_params, sizeof *host->record.params);
        lcem_rec_param *rp = &host->record.params[host->record.n_params - 1];
        snprintf(rp->key, sizeof rp->key, "%s", key);
        rp->type = t;
        rp->overridden = overridden;
        if (t == 'n') rp->num = lua_tonumber(L, v);
        else if (t == 'i') rp->integer = (long long)lua_tointeger(L, v);
        else if (t == 'b') rp->integer = lua_toboolean(L, v);
        else snprintf(rp->str, sizeof rp->str, "%s", lua_tostring(L, v));
        lua_getfield(L, decl, "doc");
        snprintf(rp->doc, sizeof rp->doc, "%s", lua_tostring(L, -1));
        lua_pop(L, 1);
        lua_setfield(L, 4, key);
        lua_pop(L, 1);
    }
    host->record.have_params = 1;
    return 1;
}

/* lcem.mkdir(dir): create dir and its missing parents (no shell: a path
 * is never interpreted).  Errors name the directory. */
static int l_mkdir(lua_State *L)
{
    size_t len;
    const char *dir = luaL_checklstring(L, 1, &len);
    if (strlen(dir) != len) return luaL_error(L, "lcem.mkdir: directory name contains a NUL byte");
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_mkdirs(dir, "files", &err)) return luaL_error(L, "lcem.mkdir: %s", err.msg);
    return 0;
}

/* ---- registration --------------------------------------------------------- */

static const luaL_Reg scene_methods[] = {
    {"set_configuration", scene_set_configuration},
    {"apply_constraints", scene_apply_constraints},
    {"evaluate", scene_evaluate},
    {"solve", scene_solve},
    {"set_term", scene_set_term},
    {"enable_term", scene_enable_term},
    {"set_boundary", scene_set_boundary},
    {"info", scene_info},
    {"set_reference", scene_set_reference},
    {"stability", scene_stability},
    {"close", scene_close},
    {NULL, NULL},
};

static const luaL_Reg module_fns[] = {
    {"term", l_term},
    {"scene", l_scene},
    {"parameters", l_parameters},
    {"mkdir", l_mkdir},
    {NULL, NULL},
};

static int open_lcem(lua_State *L)
{
    if (luaL_newmetatable(L, TERM_MT)) {
        lua_pushcfunction(L, term_tostring);
        lua_setfield(L, -2, "__tostring");
    }
    lua_pop(L, 1);
    if (luaL_newmetatable(L, SCENE_MT)) {
        lua_pushcfunction(L, scene_gc);
        lua_setfield(L, -2, "__gc");
        lua_pushcfunction(L, scene_close);
        lua_setfield(L, -2, "__close");
        lua_pushcfunction(L, scene_tostring);
        lua_setfield(L, -2, "__tostring");
        luaL_newlib(L, scene_methods);
        lua_setfield(L, -2, "__index");
        lcem_lua_output_register(L, lua_gettop(L)); /* scene:write, scene:write_pvd */
    }
    lua_pop(L, 1);
    luaL_newlib(L, module_fns);
    lua_pushliteral(L, LCEM_VERSION_STRING);
    lua_setfield(L, -2, "version");
    return 1;
}

#if defined(LCEM_INSTALL_SHARE_DIR) || defined(LCEM_SOURCE_SHARE_DIR)
static void prepend_path(lua_State *L, const char *dir)
{
    lua_getglobal(L, "package");
    lua_getfield(L, -1, "path");
    lua_pushfstring(L, "%s/?.lua;%s/?/init.lua;%s", dir, dir, lua_tostring(L, -1));
    lua_setfield(L, -3, "path");
    lua_pop(L, 2);
}
#endif

void lcem_lua_open(lua_State *L, lcem_lua_host *host)
{
    lua_pushlightuserdata(L, host);
    lua_setfield(L, LUA_REGISTRYINDEX, HOST_KEY);
    lua_getglobal(L, "package");
    lua_getfield(L, -1, "preload");
    lua_pushcfunction(L, open_lcem);
    lua_setfield(L, -2, "lcem");
    lua_pop(L, 2);
    /* prepend in reverse order of priority: the source tree wins */
#ifdef LCEM_INSTALL_SHARE_DIR
    prepend_path(L, LCEM_INSTALL_SHARE_DIR);
#endif
#ifdef LCEM_SOURCE_SHARE_DIR
    if (lcem_running_in_build_tree()) prepend_path(L, LCEM_SOURCE_SHARE_DIR);
#endif
}
