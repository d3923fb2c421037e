/*
 * core/lua/lua_scene.c - lcem.scene and the scene methods.
 *
 *   lcem.scene{ size = {l1, l2} (m, default {10e-3, 4e-3}),
 *               cells = {nx, ny} | "400x160" (default 400x160),
 *               quadrature = 4, threads = 0, stress_scale = 0 (N/m),
 *               terms = { term, ... },
 *               boundary = { left = B, right = B, bottom = B, top = B },
 *               pin = false, gauge = "mean", levels = 1 } -> scene
 *       The keys and their ranges are the core's lcem_scene_schema; B is
 *       described in lua_boundary.c.  The initial configuration is the flat
 *       reference with the constraints applied.  levels: the default of
 *       scene:solve{levels} (integer 1..8).
 *
 *   scene:set_configuration(fn | nil)   fn(X1, X2) -> x, y, z; nil = flat
 *   scene:set_reference(fn)             a curved reference surface (scene.h)
 *   scene:apply_constraints()
 *   scene:evaluate() -> { total = J, terms = { label = J }, gnorm, admissible }
 *   scene:stability{ k = 4 } -> { eigenvalues, positive_definite, ... }
 *   scene:set_term(label | index, {params})  new values; keys not given keep
 *                                            their current value
 *   scene:enable_term(label | index, on)
 *   scene:info() -> { control_points, nodes, dofs, elements, cells, size, terms, ... }
 *   scene:close()  (also <close> and garbage collection)
 *   scene:solve{...} (lua_solve.c), scene:set_boundary{...} (lua_boundary.c),
 *   scene:write{...}, scene:write_pvd{...} (lua_output.c)
 *
 * Resource discipline (STYLE habit 4): a scene userdata is created in an
 * empty state (s = NULL) before lcem_scene_create; everything C-side is
 * owned by userdata with __gc; Lua callbacks are only ever called from C
 * under lua_pcall.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "lua/lua_binding.h"

#include "lua/lua_output.h"
#include "solve/stability.h"
#include "fem/loop/loop.h"

#include <errno.h>
#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- the userdata ----------------------------------------------------------- */

void lcem_lua_scene_release(lua_State *L, lcem_lua_scene *sc)
{
    if (sc->host && sc->host->running == sc->s) sc->host->running = NULL;
    lcem_scene_destroy(&sc->s);
    lcem_lua_mboundary_release(L, sc);
    for (int e = 0; e < 4; e++) {
        if (sc->edge[e].gamma_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, sc->edge[e].gamma_ref);
        if (sc->edge[e].slope_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, sc->edge[e].slope_ref);
        sc->edge[e].gamma_ref = sc->edge[e].slope_ref = LUA_NOREF;
    }
}

static int scene_gc(lua_State *L)
{
    lcem_lua_scene_release(L, luaL_checkudata(L, 1, LCEM_LUA_SCENE_MT));
    return 0;
}

lcem_lua_scene *lcem_lua_check_scene(lua_State *L, int idx)
{
    lcem_lua_scene *sc = luaL_checkudata(L, idx, LCEM_LUA_SCENE_MT);
    if (!sc->s) luaL_error(L, "lcem.scene: the scene is closed");
    sc->L = L;
    return sc;
}

lcem_lua_scene *lcem_lua_scene_push(lua_State *L, lcem_lua_host *host, const lcem_scene_opts *opts, const char *where)
{
    lcem_lua_scene *sc = lua_newuserdatauv(L, sizeof *sc, 1);
    memset(sc, 0, sizeof *sc);
    int idx = lua_gettop(L);
    sc->host = host;
    sc->L = L;
    sc->opts = *opts;
    sc->record = -1;
    sc->centre[0] = 0.5 * opts->size[0];
    sc->centre[1] = 0.5 * opts->size[1];
    snprintf(sc->where, sizeof sc->where, "%s", where);
    for (int e = 0; e < 4; e++) sc->edge[e].gamma_ref = sc->edge[e].slope_ref = LUA_NOREF;
    luaL_setmetatable(L, LCEM_LUA_SCENE_MT);
    lua_newtable(L);
    lua_setiuservalue(L, idx, 1);
    return sc;
}

static int scene_tostring(lua_State *L)
{
    lcem_lua_scene *sc = luaL_checkudata(L, 1, LCEM_LUA_SCENE_MT);
    if (!sc->s) {
        lua_pushliteral(L, "lcem.scene (closed)");
        return 1;
    }
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    if (sc->loop)
        lua_pushfstring(L, "lcem.scene on a mesh of %d triangles, %d term%s (", lcem_scene_loop_net(sc->s)->nelem,
                        sc->nterms, sc->nterms == 1 ? "" : "s");
    else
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

static int scene_close(lua_State *L)
{
    lcem_lua_scene_release(L, luaL_checkudata(L, 1, LCEM_LUA_SCENE_MT));
    return 0;
}

/* ---- lcem.scene{...} ---------------------------------------------------------- */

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
        const char *s = lcem_lua_cstring(L, -1, 0, at, "lcem.scene: 'cells'");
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

/* Raise err at the caller's position (level 1), with a prefix. */
static int raise_err(lua_State *L, const char *what, const lcem_error *err)
{
    return lcem_lua_raise(L, 1, NULL, "%s%s", what, err->msg);
}

static void centre_of(const lcem_lua_scene *sc, double c[2])
{
    c[0] = sc->centre[0];
    c[1] = sc->centre[1];
}

int lcem_lua_scene_bind_params(lua_State *L, lcem_lua_scene *sc, lcem_lua_params *p, lcem_field_fn *fns, void **uds,
                               lcem_error *err)
{
    double c[2];
    centre_of(sc, c);
    int rc = lcem_lua_params_bind(p, L, c, err);
    if (rc) return rc;
    for (size_t k = 0; k < p->n; k++) {
        fns[k] = p->values[k].is_field ? lcem_lua_field_call : NULL;
        uds[k] = p->values[k].is_field ? (void *)&p->fields[k] : NULL;
    }
    return 0;
}

static void record_scene(lua_State *L, lcem_lua_scene *sc)
{
    char text[4][400];
    const char *desc[4];
    for (int e = 0; e < 4; e++) {
        lcem_lua_boundary_describe(sc, e, text[e], sizeof text[e]);
        desc[e] = text[e];
    }
    lcem_error err;
    if (lcem_record_add_scene(&sc->host->record, sc->s, desc, &sc->record, &err)) luaL_error(L, "lcem: %s", err.msg);
    if (!sc->loop) return;
    lcem_record_set_mesh_source(&sc->host->record, sc->record, sc->mesh_source);
    for (int k = 0; k < sc->nmb; k++) {
        const lcem_lua_mbnd *b = &sc->mb[k];
        if (b->dim != 1) continue; /* only curves are boundaries */
        char name[160];
        if (b->name[0]) snprintf(name, sizeof name, "%s", b->name);
        else snprintf(name, sizeof name, "physical curve %d", b->tag);
        lcem_lua_edge_describe(&b->rec, text[0], sizeof text[0]);
        lcem_record_add_mesh_boundary(&sc->host->record, sc->record, name, text[0]);
    }
}

void lcem_lua_scene_set_thread(lua_State *L, lcem_lua_scene *sc, int sc_idx)
{
    lua_getiuservalue(L, sc_idx, 1);
    for (int k = 0; k < sc->nterms; k++) {
        lua_rawgeti(L, -1, k + 1);
        lcem_lua_params_set_thread(lua_touserdata(L, -1), L);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

/* The list of term descriptors at idx: its length (raises if not a list of
 * lcem.term(...) with distinct labels). */
static int check_terms(lua_State *L, int idx, const char *at)
{
    char val[64];
    if (lua_type(L, idx) != LUA_TTABLE)
        return RAISE_AT(L, at, "lcem.scene: 'terms' must be a list of lcem.term(...) descriptors, got %s",
                        lcem_lua_describe(L, idx, val, sizeof val));
    lua_Integer nterms = luaL_len(L, idx);
    if (nterms < 1) return RAISE_AT(L, at, "lcem.scene: 'terms' is empty; at least one energy term is needed");
    if (nterms > LCEM_MAX_TERMS)
        return RAISE_AT(L, at, "lcem.scene: %lld terms, at most %d are supported", (long long)nterms, LCEM_MAX_TERMS);
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        int isnum = 0;
        lua_Integer i = lua_type(L, -2) == LUA_TNUMBER ? lua_tointegerx(L, -2, &isnum) : 0;
        if (!isnum || i < 1 || i > nterms)
            return RAISE_AT(L, at, "lcem.scene: 'terms' must be a list {t1, t2, ...}; found the key %s",
                            lcem_lua_describe(L, -2, val, sizeof val));
        if (!luaL_testudata(L, -1, LCEM_LUA_TERM_MT))
            return RAISE_AT(L, at, "lcem.scene: terms[%lld] must be an lcem.term(...) descriptor, got %s", (long long)i,
                            lcem_lua_describe(L, -1, val, sizeof val));
        lua_pop(L, 1);
    }
    for (lua_Integer i = 1; i <= nterms; i++) {
        lua_rawgeti(L, idx, i);
        lcem_lua_term *t = lua_touserdata(L, -1);
        for (lua_Integer j = 1; j < i; j++) {
            lua_rawgeti(L, idx, j);
            lcem_lua_term *u = lua_touserdata(L, -1);
            if (strcmp(u->label, t->label) == 0)
                return RAISE_AT(L, at, "lcem.scene: terms[%lld] and terms[%lld] are both labelled '%s' (%s and %s); "
                                "give one a label: lcem.term(name, {...}, \"other\")",
                                (long long)j, (long long)i, t->label, u->where, t->where);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    return (int)nterms;
}

/* Add the terms of the list at idx to the new scene at sc_idx, keeping
 * their parameters (and functions) alive in its uservalue. */
static void add_terms(lua_State *L, lcem_lua_scene *sc, int sc_idx, int idx, int nterms, const char *at)
{
    lcem_field_fn fns[64];
    void *uds[64];
    lcem_error err;
    lcem_error_clear(&err);
    lua_getiuservalue(L, sc_idx, 1);
    int uv = lua_gettop(L);
    for (int i = 1; i <= nterms; i++) {
        lua_rawgeti(L, idx, i);
        lcem_lua_term *t = lua_touserdata(L, -1);
        lua_getiuservalue(L, -1, 1);
        lcem_lua_params *p = lua_touserdata(L, -1);
        if (p->n > 64) RAISE_AT(L, at, "lcem.scene: term '%s' has more than 64 parameters", t->ops->name);
        int k = lcem_lua_scene_bind_params(L, sc, p, fns, uds, &err);
        if (k == 0)
            k = lcem_scene_add_term(sc->s, t->label, t->ops, p->values, p->any_function ? fns : NULL,
                                    p->any_function ? uds : NULL, &err);
        if (k < 0) RAISE_AT(L, at, "lcem.scene: term '%s' (%s): %s", t->label, t->where, err.msg);
        lua_rawseti(L, uv, k + 1);
        lua_pop(L, 1);
        sc->nterms++;
    }
    lua_pop(L, 1);
}

/* The C scene of lcem.scene{mesh = ...} (the mesh value on top of the
 * stack, the description at idx) into sc. */
static void create_loop(lua_State *L, lcem_lua_scene *sc, int idx, const char *at)
{
    static const char *const rect_only[] = {"size", "cells"};
    for (int k = 0; k < 2; k++) {
        int ty = lua_getfield(L, idx, rect_only[k]);
        lua_pop(L, 1);
        if (ty != LUA_TNIL)
            RAISE_AT(L, at, "lcem.scene: '%s' is of the rectangle; a scene with 'mesh' has its own outline", rect_only[k]);
    }
    lcem_trimesh *mesh;
    int *btag;
    lcem_lua_mesh_read(L, -1, at, &mesh, &btag, sc);
    lcem_error err;
    lcem_error_clear(&err);
    int rc = lcem_scene_create_loop(&sc->s, &sc->opts, mesh, btag, &err);
    lcem_trimesh_destroy(&mesh);
    free(btag);
    if (rc) RAISE_AT(L, at, "lcem.scene: %s", err.msg);
    const lcem_scene_opts *o = lcem_scene_options(sc->s);
    sc->opts = *o;
    sc->loop = 1;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    const double *X = lcem_scene_reference(sc->s);
    const int nphys = lcem_scene_loop_net(sc->s)->nphys;
    for (int v = 0; v < nphys; v++)
        for (int c = 0; c < 2; c++) lo[c] = fmin(lo[c], X[3 * v + c]), hi[c] = fmax(hi[c], X[3 * v + c]);
    for (int c = 0; c < 2; c++) sc->centre[c] = 0.5 * (lo[c] + hi[c]);
    /* create() sees the field parameters at one point: a quadrature point,
     * where every value is evaluated anyway, not the bounding box's centre,
     * which on a disc is where a defect's director (X / |X|) has none */
    lcem_scene_probe_point(sc->s, sc->centre);
}

static int l_scene(lua_State *L)
{
    lcem_lua_host *host = lcem_lua_get_host(L);
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    if (host->help) { /* --help never builds a scene: no parameters came before this one */
        host->help_done = 2;
        return luaL_error(L, "%s", LCEM_LUA_HELP_MSG);
    }
    lcem_lua_expect_table(L, 1, "lcem.scene", "{ size = ..., cells = ..., terms = ..., boundary = ... }", at);
    luaL_checkstack(L, 48, "lcem.scene");

    /* 1. Validate everything while no C resource exists. */
    lcem_lua_params *p = lcem_lua_params_new(L, lcem_scene_schema, LCEM_SCENE_NKEYS, "lcem.scene"); /* 2 */
    lcem_lua_params_read(L, p, 1, NULL, 0, at);
    lcem_scene_opts opts = LCEM_SCENE_OPTS_DEFAULT;
    lcem_scene_opts_set(&opts, p->values);
    read_size(L, 1, opts.size, at);
    read_cells(L, 1, opts.cells, at);
    lcem_error err;
    lcem_error_clear(&err);
    /* with a mesh, levels refine it (lcem_scene_create_loop checks them) */
    const int has_mesh = lua_getfield(L, 1, "mesh") != LUA_TNIL;
    lua_pop(L, 1);
    if (!has_mesh && lcem_levels_check(opts.levels, opts.cells, 1, &err))
        return RAISE_AT(L, at, "lcem.scene: %s", err.msg);
    lua_getfield(L, 1, "terms"); /* 3 */
    int nterms = check_terms(L, 3, at);
    lcem_lua_bc bc[4];
    lua_getfield(L, 1, "boundary"); /* 4; the edges' functions go above it */
    /* a mesh's boundaries are its own names, read once it exists (lua_mboundary.c) */
    if (has_mesh) lua_pushnil(L); /* every rectangle edge free */
    lcem_lua_boundary_read_all(L, has_mesh ? 5 : 4, opts.size, bc, "lcem.scene", at);

    /* 2. The userdata, empty, then the C scene. */
    lcem_lua_scene *sc = lcem_lua_scene_push(L, host, &opts, at);
    int sc_idx = lua_gettop(L);
    if (lua_getfield(L, 1, "mesh") != LUA_TNIL) {
        create_loop(L, sc, 1, at);
    } else if (lcem_scene_create(&sc->s, &opts, &err))
        return RAISE_AT(L, at, "lcem.scene: %s", err.msg);
    lua_pop(L, 1);
    add_terms(L, sc, sc_idx, 3, nterms, at);
    lcem_lua_boundary_install(L, sc, bc);
    if (sc->loop) lcem_lua_mboundary_install(L, sc, 4, "lcem.scene", at, 0);
    if (lcem_scene_build_constraints(sc->s, &err)) return RAISE_AT(L, at, "lcem.scene: %s", err.msg);
    if (lcem_scene_apply_constraints(sc->s, &err)) return RAISE_AT(L, at, "lcem.scene: %s", err.msg);
    record_scene(L, sc);
    lua_pushvalue(L, sc_idx);
    return 1;
}

/* ---- configuration ------------------------------------------------------------ */

typedef struct map_ctx {
    lua_State *L;
    int fn;
} map_ctx;

static int map_call(void *ud, const double X[2], double out[3], lcem_error *err)
{
    map_ctx *m = ud;
    lua_State *L = m->L;
    char x1[40], x2[40], point[96];
    if (!lua_checkstack(L, 8)) return lcem_error_set(err, LCEM_ERR_NOMEM, "set_configuration: Lua stack exhausted");
    snprintf(point, sizeof point, "X = (%s, %s)", lcem_fmt_number(X[0], x1, sizeof x1), lcem_fmt_number(X[1], x2, sizeof x2));
    lua_pushvalue(L, m->fn);
    lua_pushnumber(L, X[0]);
    lua_pushnumber(L, X[1]);
    return lcem_lua_pcall_numbers(L, 2, out, 3, "set_configuration: the map", point, "3 numbers (x, y, z)", err);
}

static int scene_set_configuration(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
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
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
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
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_apply_constraints(sc->s, &err)) return raise_err(L, "scene:apply_constraints: ", &err);
    return 0;
}

/* Push { total, terms = {label = J}, penalty, gnorm, admissible } and fill rec. */
void lcem_lua_push_energy(lua_State *L, lcem_lua_scene *sc, const lcem_eval_result *res, lcem_rec_energy *rec)
{
    lua_createtable(L, 0, 5);
    lua_pushnumber(L, res->total);
    lua_setfield(L, -2, "total");
    lua_pushnumber(L, res->penalty);
    lua_setfield(L, -2, "penalty");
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

double *lcem_lua_grad_buffer(lua_State *L, lcem_lua_scene *sc)
{
    size_t n = 3 * (size_t)lcem_scene_ncontrol(sc->s);
    return lua_newuserdatauv(L, (n ? n : 1) * sizeof(double), 0); /* collected with the stack */
}

static int scene_evaluate(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    lcem_error err;
    lcem_error_clear(&err);
    lcem_eval_result res;
    memset(&res, 0, sizeof res);
    double *g = lcem_lua_grad_buffer(L, sc);
    if (lcem_scene_evaluate(sc->s, &res, g, &err)) return raise_err(L, "scene:evaluate: ", &err);
    lcem_lua_push_energy(L, sc, &res, NULL);
    return 1;
}

/* scene:stability{ k = 4 } -> { eigenvalues = {...} (N/m^3, ascending),
 * positive_definite, negative, zero, shift, residuals = {...}, converged,
 * iterations, time } : the smallest eigenvalues of the constrained exact
 * Hessian in the lumped-mass metric (core/stability.h). */
static const lcem_param_spec stability_schema[] = {
    {.key = "k", .type = LCEM_PARAM_INT, .unit = "1", .def = 4, .min = 1, .max = LCEM_STABILITY_MAX_K,
     .doc = "how many of the smallest eigenvalues"},
};

static int scene_stability(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    if (!lua_isnoneornil(L, 2) && lua_type(L, 2) != LUA_TTABLE)
        return RAISE_AT(L, at, "scene:stability: expects a table { k = ... } or nothing");
    lcem_lua_params *p = lcem_lua_params_new(L, stability_schema, 1, "scene:stability");
    lcem_lua_params_read(L, p, 2, NULL, 0, at);
    long long k = p->values[0].i;
    double lam[LCEM_STABILITY_MAX_K];
    lcem_stability_info info;
    lcem_error err;
    lcem_error_clear(&err);
    memset(&info, 0, sizeof info);
    lcem_lua_check_interrupt(L, sc->host, "scene:stability", at);
    lcem_scene_clear_interrupt(sc->s);
    sc->host->running = sc->s; /* a signal stops it at its next factorisation or iteration */
    int rc = lcem_scene_stability(sc->s, (int)k, lam, &info, &err);
    sc->host->running = NULL;
    if (sc->host->interrupted)
        return RAISE_AT(L, at, "scene:stability: %s", lcem_lua_interrupt_text(sc->host));
    if (rc < 0) return RAISE_AT(L, at, "scene:stability: %s", err.msg);
    /* record it with this scene's latest solve, for the JSON summary */
    lcem_record_stability(&sc->host->record, sc->record, lam, info.k, info.positive_definite);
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

static int find_term(lua_State *L, lcem_lua_scene *sc, int idx, const char *method)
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
    char what[64];
    snprintf(what, sizeof what, "scene:%s: the term label", method);
    const char *label = lcem_lua_cstring(L, idx, 1, NULL, what);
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
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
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
    if (lcem_lua_scene_bind_params(L, sc, p, fns, uds, &err) || lcem_scene_set_term_params(sc->s, k, p->values, p->any_function ? fns : NULL, p->any_function ? uds : NULL,
                                   &err))
        return raise_err(L, "scene:set_term: ", &err);
    lua_rawseti(L, 4, k + 1);
    return 0;
}

static int scene_enable_term(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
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

static int scene_info(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    lua_createtable(L, 0, 8);
    lua_pushinteger(L, (lua_Integer)lcem_scene_ncontrol(sc->s));
    lua_setfield(L, -2, "control_points");
    const struct lcem_loop_net *net = lcem_scene_loop_net(sc->s);
    lua_pushinteger(L, net ? (lua_Integer)net->nphys : (lua_Integer)(sc->opts.cells[0] + 1) * (sc->opts.cells[1] + 1));
    lua_setfield(L, -2, "nodes");
    lua_pushinteger(L, 3 * (lua_Integer)lcem_scene_ncontrol(sc->s));
    lua_setfield(L, -2, "dofs");
    lua_pushinteger(L, net ? (lua_Integer)net->nelem : 2 * (lua_Integer)sc->opts.cells[0] * sc->opts.cells[1]);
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

/* Coarse-to-fine continuation needs every level to be a mesh (core check). */
void lcem_lua_check_levels(lua_State *L, int levels, const int cells[2], int curved, const char *owner, const char *at)
{
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_levels_check(levels, cells, !curved, &err)) RAISE_AT(L, at, "%s: %s", owner, err.msg);
}

/* ---- documentation and registration ------------------------------------------------- */

static const lcem_lua_result_doc evaluate_result[] = {
    {"total", "number", "J", "the total energy (sum of the enabled terms)"},
    {"terms.<label>", "number", "J", "each term's energy, by its label (disabled terms: 0)"},
    {"penalty", "number", "J",
     "the penalty of weakly imposed edges (impose = \"weak\"), minimised with the terms, not in total; 0 otherwise"},
    {"gnorm", "number", "1",
     "the gradient norm of the stopping rule, relative to the stress scale sigma (inf if inadmissible)"},
    {"admissible", "boolean", "", "false if some element is inverted (an energy is +inf)"},
};

static const lcem_lua_result_doc stability_result[] = {
    {"eigenvalues", "list", "N/m^3",
     "the k smallest eigenvalues of the constrained Hessian in the lumped-mass metric, ascending"},
    {"residuals", "list", "N/m^3", "the residual norm of each eigenpair"},
    {"positive_definite", "boolean", "", "every eigenvalue is positive: a strict local minimum"},
    {"negative", "integer", "1", "the number of negative eigenvalues found (the index of a saddle)"},
    {"zero", "integer", "1", "the number of eigenvalues zero to round-off"},
    {"shift", "number", "N/m^3", "the shift of the shift-invert iteration"},
    {"converged", "integer", "1", "the number of converged eigenpairs"},
    {"iterations", "integer", "1", "Lanczos iterations"},
    {"time", "number", "s", "wall time (Hessian, factorisation, iterations)"},
    {"ok", "boolean", "", "all k eigenpairs converged"},
};

static const lcem_lua_result_doc info_result[] = {
    {"control_points", "integer", "1", "control points, the ghost ring included"},
    {"nodes", "integer", "1", "mesh nodes (nx + 1)(ny + 1)"},
    {"dofs", "integer", "1", "unknowns: 3 per control point"},
    {"elements", "integer", "1", "triangles: 2 nx ny"},
    {"cells", "{nx, ny}", "1", "the mesh"},
    {"size", "{l1, l2}", "m", "the reference rectangle"},
    {"terms", "list", "", "the terms' labels in order"},
    {"free", "integer", "1", "unknowns after the constraints are eliminated"},
    {"constraints", "integer", "1", "rows of A x = b"},
    {"quad_points", "integer", "1", "quadrature points per evaluation"},
    {"quad_degree", "integer", "1", "the exactness degree of the quadrature rule in use"},
    {"constraint_residual", "number", "m", "max |A x - b| at the current configuration"},
    {"corner_mismatch", "number", "m", "the largest distance of a fitted edge trace from its curve within two cells of a corner of two prescribed edges"},
};

static const lcem_lua_fn_doc scene_fn[] = {
    {.name = "scene", .fn = l_scene,
     .call = "lcem.scene{ size = {l1, l2}, cells = {nx, ny}, terms = { term, ... }, boundary = { ... }, ... } -> scene",
     .doc = "A scene: the reference rectangle meshed with quartic box-splines, the energy terms, the edges' "
            "conditions and a configuration.  The initial configuration is the flat reference with the "
            "constraints applied.  Every key is checked; a scene is closed by scene:close(), a <close> "
            "variable or the garbage collector.  A sheet with no prescribed edge loses its rigid-body motions "
            "by its gauge: by default each solve's result is placed with zero mean displacement and rotation "
            "(docs/boundary.md).",
     .keys = lcem_scene_schema, .nkeys = LCEM_SCENE_NKEYS, .tables = lcem_lua_boundary_tables,
     .ntables = LCEM_LUA_BOUNDARY_NTABLES},
};
const lcem_lua_fn_list lcem_lua_scene_fns = {scene_fn, LCEM_LUA_COUNT(scene_fn)};

static const lcem_lua_fn_doc methods[] = {
    {.name = "set_configuration", .fn = scene_set_configuration,
     .call = "scene:set_configuration(function(X1, X2) return x, y, z end | nil)",
     .doc = "Set the control points from a map of the reference point (m -> m) by the box-spline "
            "quasi-interpolant (exact for cubic maps), then impose the constraints; nil: the flat reference.  "
            "A start for a solve (e.g. a small bump that breaks the up/down symmetry of a flat sheet)."},
    {.name = "set_reference", .fn = scene_set_reference,
     .call = "scene:set_reference(function(X1, X2) return x, y, z end)",
     .doc = "A curved reference surface over the parameter rectangle: Fbar, Cbar and the Laplacian are then "
            "taken on it and energies are per unit area of the curved sheet.  Resets the configuration to "
            "it.  Not with levels > 1, scene:sample or scene:write's sampled outputs."},
    {.name = "apply_constraints", .fn = scene_apply_constraints, .call = "scene:apply_constraints()",
     .doc = "Make the current control points satisfy the edges' constraints exactly (the free part is kept)."},
    {.name = "evaluate", .fn = scene_evaluate, .call = "scene:evaluate() -> energy",
     .doc = "The energies at the current configuration.", .result = evaluate_result,
     .nresult = LCEM_LUA_COUNT(evaluate_result)},
    {.name = "stability", .fn = scene_stability, .call = "scene:stability{ k = 4 } -> spectrum",
     .doc = "The smallest eigenvalues of the constrained exact Hessian (shift-invert Lanczos): is the "
            "configuration a minimum, a saddle (negative eigenvalues) or degenerate?  Recorded with the "
            "scene's latest solve in the JSON summary.",
     .keys = stability_schema, .nkeys = LCEM_LUA_COUNT(stability_schema), .result = stability_result,
     .nresult = LCEM_LUA_COUNT(stability_result)},
    {.name = "set_term", .fn = scene_set_term, .call = "scene:set_term(label | index, { key = value, ... })",
     .doc = "New parameter values for a term (a new stage: e.g. the imperfection pressure off); keys not "
            "given keep their current values.  Checked against the term's schema like lcem.term."},
    {.name = "enable_term", .fn = scene_enable_term, .call = "scene:enable_term(label | index, true | false)",
     .doc = "Switch a term on or off for the following evaluations and solves."},
    {.name = "info", .fn = scene_info, .call = "scene:info() -> sizes",
     .doc = "The sizes of the discrete problem (builds the constraints if needed).", .result = info_result,
     .nresult = LCEM_LUA_COUNT(info_result)},
    {.name = "close", .fn = scene_close, .call = "scene:close()",
     .doc = "Release the scene's memory now (also done by a <close> variable and by the garbage collector); "
            "a closed scene refuses every method."},
};
const lcem_lua_fn_list lcem_lua_scene_methods = {methods, LCEM_LUA_COUNT(methods)};

const lcem_lua_fn_list *const lcem_lua_scene_method_lists[] = {
    &lcem_lua_scene_methods, &lcem_lua_boundary_fns, &lcem_lua_solve_fns, &lcem_lua_sample_fns,
    &lcem_lua_output_fns, &lcem_lua_explore_fns, &lcem_lua_continuation_fns, NULL,
};

void lcem_lua_scene_register(lua_State *L)
{
    if (luaL_newmetatable(L, LCEM_LUA_SCENE_MT)) {
        int mt = lua_gettop(L);
        lua_pushcfunction(L, scene_gc);
        lua_setfield(L, -2, "__gc");
        lua_pushcfunction(L, scene_close);
        lua_setfield(L, -2, "__close");
        lua_pushcfunction(L, scene_tostring);
        lua_setfield(L, -2, "__tostring");
        lua_newtable(L);
        /* every method gets the metatable as upvalue 1 (lua_output.c uses it) */
        for (const lcem_lua_fn_list *const *l = lcem_lua_scene_method_lists; *l; l++)
            lcem_lua_register_fns(L, lua_gettop(L), *l, mt);
        lua_setfield(L, mt, "__index");
    }
    lua_pop(L, 1);
}
