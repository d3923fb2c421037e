/*
 * core/lua/lua_boundary.c - boundary conditions from Lua: the boundary
 * table of lcem.scene, the edge curves called back by the core, and
 * scene:set_boundary.
 *
 *   B = "free" | { kind = "positioned" | "clamped",
 *                  curve = function(s, X1, X2) return x, y, z end,
 *                  slope = function(s, X1, X2) return dx, dy, dz end (clamped only),
 *                  length = l (must equal the edge length to 1e-12 rel.),
 *                  name = "arc", where = "file:line" (set by helpers) }
 *   s is the reference arc length along the edge (with X2 on left/right,
 *   with X1 on bottom/top).  Edges not given are free.
 *
 *   scene:set_boundary{ left = B, ... }   new curves for the named edges (a
 *       stage; continuation); the others are kept.  The next evaluate or
 *       solve moves the constrained points.
 */
#include "lua/lua_binding.h"

#include <lauxlib.h>
#include <math.h>
#include <string.h>

/* The keys of a boundary descriptor, in this order. */
enum { B_KIND, B_CURVE, B_SLOPE, B_LENGTH, B_NAME, B_WHERE, B_NKEYS };

static const lcem_param_spec boundary_schema[B_NKEYS] = {
    [B_KIND] = {.key = "kind", .type = LCEM_PARAM_ENUM, .unit = "1", .choices = "positioned|clamped",
                .flags = LCEM_PARAM_REQUIRED, .doc = "\"positioned\" or \"clamped\""},
    [B_CURVE] = {.key = "curve", .type = LCEM_PARAM_FUNCTION, .unit = "m", .flags = LCEM_PARAM_REQUIRED,
                 .doc = "a function(s, X1, X2) returning x, y, z"},
    [B_SLOPE] = {.key = "slope", .type = LCEM_PARAM_FUNCTION, .unit = "1",
                 .doc = "a function(s, X1, X2) returning dx, dy, dz"},
    [B_LENGTH] = {.key = "length", .type = LCEM_PARAM_REAL, .unit = "m", .def = 1, .min = 0, .max = INFINITY,
                  .flags = LCEM_PARAM_MIN_OPEN, .doc = "the curve's arc length: the edge's length"},
    [B_NAME] = {.key = "name", .type = LCEM_PARAM_STRING, .unit = "1", .doc = "the curve's name, e.g. \"arc\""},
    [B_WHERE] = {.key = "where", .type = LCEM_PARAM_STRING, .unit = "1",
                 .doc = "\"file:line\" where the descriptor was made"},
};

/* The keys of the boundary table, in lcem_edge order (the accepted keys). */
static const lcem_param_spec edges_schema[4] = {
    {.key = "left", .type = LCEM_PARAM_ANY, .unit = "1", .doc = "the edge X1 = 0: \"free\" or a boundary descriptor"},
    {.key = "right", .type = LCEM_PARAM_ANY, .unit = "1", .doc = "the edge X1 = l1"},
    {.key = "bottom", .type = LCEM_PARAM_ANY, .unit = "1", .doc = "the edge X2 = 0"},
    {.key = "top", .type = LCEM_PARAM_ANY, .unit = "1", .doc = "the edge X2 = l2"},
};

const char *lcem_lua_bc_kind_name(int k)
{
    return k == LCEM_BC_CLAMPED ? "clamped" : k == LCEM_BC_POSITIONED ? "positioned" : "free";
}

void lcem_lua_boundary_describe(const lcem_lua_scene *sc, int e, char *buf, size_t size)
{
    lcem_lua_edge_describe(&sc->edge[e], buf, size);
}

void lcem_lua_edge_describe(const lcem_lua_edge *b, char *buf, size_t size)
{
    if (b->kind == LCEM_BC_FREE)
        snprintf(buf, size, "free");
    else
        snprintf(buf, size, "%s%s%s%s (%s)", lcem_lua_bc_kind_name(b->kind), b->name[0] ? " '" : "", b->name,
                 b->name[0] ? "'" : "", b->where);
}

static void edge_point(const lcem_lua_scene *sc, int e, double s, double X[2])
{
    switch (e) {
    case LCEM_EDGE_LEFT: X[0] = 0.0, X[1] = s; break;
    case LCEM_EDGE_RIGHT: X[0] = sc->opts.size[0], X[1] = s; break;
    case LCEM_EDGE_BOTTOM: X[0] = s, X[1] = 0.0; break;
    default: X[0] = s, X[1] = sc->opts.size[1]; break;
    }
}

/* lcem_curve_cb: call the edge's Lua curve (or slope) with (s, X1, X2). */
static int curve_call(void *ud, double s, double out[3], lcem_error *err)
{
    lcem_lua_curve *c = ud;
    lcem_lua_scene *sc = c->sc;
    lua_State *L = sc->L;
    const lcem_lua_edge *e = &sc->edge[c->edge];
    const char *what = c->slope ? "slope" : "curve";
    char sb[40], x1[40], x2[40], point[160], who[LCEM_LUA_WHERE_MAX + 160];
    double X[2];
    edge_point(sc, c->edge, s, X);
    if (!L || !lua_checkstack(L, 8))
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "boundary '%s': no Lua state for the %s",
                              lcem_edge_names[c->edge], what);
    snprintf(who, sizeof who, "boundary '%s' (%s%s%s, given at %s): %s", lcem_edge_names[c->edge],
             e->kind == LCEM_BC_CLAMPED ? "clamped" : "positioned", e->name[0] ? " " : "", e->name, e->where, what);
    snprintf(point, sizeof point, "s = %s (X = (%s, %s))", lcem_fmt_number(s, sb, sizeof sb),
             lcem_fmt_number(X[0], x1, sizeof x1), lcem_fmt_number(X[1], x2, sizeof x2));
    lua_rawgeti(L, LUA_REGISTRYINDEX, c->slope ? e->slope_ref : e->gamma_ref);
    lua_pushnumber(L, s);
    lua_pushnumber(L, X[0]);
    lua_pushnumber(L, X[1]);
    return lcem_lua_pcall_numbers(L, 3, out, 3, who, point, "3 numbers (x, y, z)", err);
}

/* A boundary table: its `where` first (a helper records it), since every
 * later error points there. */
static void read_where(lua_State *L, int idx, char *where, size_t size, const char *owner, const char *scene_at)
{
    char val[64];
    if (lua_getfield(L, idx, "where") == LUA_TSTRING)
        snprintf(where, size, "%s", lcem_lua_cstring(L, -1, 0, scene_at, "boundary: 'where'"));
    else if (!lua_isnil(L, -1))
        RAISE_AT(L, scene_at, "%s: 'where' must be a string \"file:line\", got %s", owner,
                 lcem_lua_describe(L, -1, val, sizeof val));
    lua_pop(L, 1);
}

/* The descriptor at idx for `owner`: edge e of the rectangle (size: its
 * lengths), or a mesh boundary (e < 0: no arc length). */
static void read_desc(lua_State *L, int idx, int e, const char *owner, const double size[2], lcem_lua_bc *b,
                      const char *scene_at)
{
    char val[64], a[40], c[40];
    const char *curve = e < 0 ? "curve = function(X1, X2) ... end" : "curve = function(s, X1, X2) ... end";
    idx = lua_absindex(L, idx);
    memset(b, 0, sizeof *b);
    snprintf(b->where, sizeof b->where, "%s", scene_at);
    int t = lua_type(L, idx);
    if (t == LUA_TNIL || (t == LUA_TSTRING && strcmp(lcem_lua_cstring(L, idx, 0, scene_at, owner), "free") == 0)) {
        b->kind = LCEM_BC_FREE;
        return;
    }
    if (t == LUA_TSTRING)
        RAISE_AT(L, scene_at, "%s: %s is not a boundary condition; use \"free\" or a table { kind = \"positioned\" | "
                 "\"clamped\", %s }",
                 owner, lcem_lua_describe(L, idx, val, sizeof val), curve);
    if (t != LUA_TTABLE)
        RAISE_AT(L, scene_at, "%s: must be \"free\" or a table, got %s", owner, lcem_lua_describe(L, idx, val, sizeof val));
    read_where(L, idx, b->where, sizeof b->where, owner, scene_at);
    const char *at = b->where;
    lcem_lua_params *p = lcem_lua_params_new(L, boundary_schema, B_NKEYS, owner);
    lcem_lua_params_read(L, p, idx, NULL, 0, at);
    b->kind = p->values[B_KIND].i == 1 ? LCEM_BC_CLAMPED : LCEM_BC_POSITIONED;
    if (p->values[B_NAME].s) snprintf(b->name, sizeof b->name, "%s", p->values[B_NAME].s);
    if (p->given[B_SLOPE] && b->kind != LCEM_BC_CLAMPED)
        RAISE_AT(L, at, "%s: 'slope' is given for a positioned edge; use kind = \"clamped\" to prescribe the slope",
                 owner);
    if (p->given[B_LENGTH] && e < 0)
        RAISE_AT(L, at, "%s: 'length' is the arc length of a rectangle's edge (its curve(s, X1, X2)); a mesh's boundary "
                 "is prescribed as a map of the reference point, curve = function(X1, X2) return x, y, z end", owner);
    if (p->given[B_LENGTH]) {
        double len = p->values[B_LENGTH].r, ref = e <= LCEM_EDGE_RIGHT ? size[1] : size[0];
        if (!(fabs(len - ref) <= 1e-12 * ref))
            RAISE_AT(L, at, "%s: arc length %s differs from the %s edge's length %s", owner,
                     lcem_fmt_number(len, a, sizeof a), lcem_edge_names[e], lcem_fmt_number(ref, c, sizeof c));
    }
    lua_pop(L, 1); /* the params */
    lua_getfield(L, idx, "curve");
    b->curve_idx = lua_gettop(L); /* left on the stack for the caller */
    if (b->kind == LCEM_BC_CLAMPED && lua_getfield(L, idx, "slope") == LUA_TFUNCTION)
        b->slope_idx = lua_gettop(L);
    else if (b->kind == LCEM_BC_CLAMPED)
        lua_pop(L, 1);
}

void lcem_lua_boundary_read(lua_State *L, int idx, int e, const double size[2], lcem_lua_bc *b, const char *scene_at)
{
    char owner[64];
    snprintf(owner, sizeof owner, "boundary '%s'", lcem_edge_names[e]);
    read_desc(L, idx, e, owner, size, b, scene_at);
}

void lcem_lua_boundary_read_mesh(lua_State *L, int idx, const char *owner, lcem_lua_bc *b, const char *scene_at)
{
    read_desc(L, idx, -1, owner, NULL, b, scene_at);
}

void lcem_lua_boundary_read_all(lua_State *L, int idx, const double size[2], lcem_lua_bc bc[4], const char *owner,
                                const char *at)
{
    char val[64], what[96];
    idx = lua_absindex(L, idx);
    int ty = lua_type(L, idx);
    if (ty != LUA_TNIL && ty != LUA_TNONE && ty != LUA_TTABLE)
        RAISE_AT(L, at, "%s: 'boundary' must be a table { left = ..., right = ..., bottom = ..., top = ... }, got %s", owner,
                 lcem_lua_describe(L, idx, val, sizeof val));
    snprintf(what, sizeof what, "%s: boundary", owner);
    if (ty == LUA_TTABLE) lcem_lua_check_schema_keys(L, idx, edges_schema, 4, what, at);
    for (int e = 0; e < 4; e++) {
        if (ty == LUA_TTABLE)
            lua_getfield(L, idx, lcem_edge_names[e]);
        else
            lua_pushnil(L);
        lcem_lua_boundary_read(L, lua_gettop(L), e, size, &bc[e], at);
        /* the curve/slope functions stay on the stack above the value */
    }
}

static void unref_edge(lua_State *L, lcem_lua_edge *b)
{
    if (b->gamma_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, b->gamma_ref);
    if (b->slope_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, b->slope_ref);
    b->gamma_ref = b->slope_ref = LUA_NOREF;
}

/* The binding's record of edge e from a validated entry (new references). */
static void set_record(lua_State *L, lcem_lua_scene *sc, int e, const lcem_lua_bc *bc)
{
    lcem_lua_edge *b = &sc->edge[e];
    b->kind = bc->kind;
    snprintf(b->where, sizeof b->where, "%s", bc->where);
    snprintf(b->name, sizeof b->name, "%s", bc->name);
    b->gamma_ref = b->slope_ref = LUA_NOREF;
    b->gamma_ctx = (lcem_lua_curve){sc, e, 0};
    b->slope_ctx = (lcem_lua_curve){sc, e, 1};
    if (b->kind == LCEM_BC_FREE) return;
    lua_pushvalue(L, bc->curve_idx);
    b->gamma_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    if (bc->slope_idx) {
        lua_pushvalue(L, bc->slope_idx);
        b->slope_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    }
}

/* Hand edge e of sc to the scene (replace: a new stage's curve). */
static int give_edge(lcem_lua_scene *sc, int e, int replace, lcem_error *err)
{
    lcem_lua_edge *b = &sc->edge[e];
    int free_edge = b->kind == LCEM_BC_FREE, slope = b->slope_ref != LUA_NOREF;
    lcem_curve_cb g = free_edge ? NULL : curve_call, sl = slope ? curve_call : NULL;
    void *gu = free_edge ? NULL : &b->gamma_ctx, *su = slope ? &b->slope_ctx : NULL;
    return replace ? lcem_scene_replace_edge(sc->s, (lcem_edge)e, (lcem_bc_kind)b->kind, g, gu, sl, su, err)
                   : lcem_scene_set_edge(sc->s, (lcem_edge)e, (lcem_bc_kind)b->kind, g, gu, sl, su, err);
}

void lcem_lua_boundary_install(lua_State *L, lcem_lua_scene *sc, const lcem_lua_bc bc[4])
{
    lcem_error err;
    lcem_error_clear(&err);
    for (int e = 0; e < 4; e++) {
        set_record(L, sc, e, &bc[e]);
        if (sc->edge[e].kind == LCEM_BC_FREE) continue;
        if (give_edge(sc, e, 0, &err))
            RAISE_AT(L, sc->edge[e].where, "boundary '%s': %s", lcem_edge_names[e], err.msg);
    }
}

void lcem_lua_boundary_copy(lua_State *L, lcem_lua_scene *dst, const lcem_lua_scene *src, const char *owner)
{
    lcem_error err;
    lcem_error_clear(&err);
    for (int e = 0; e < 4; e++) {
        const lcem_lua_edge *b = &src->edge[e];
        lcem_lua_edge *c = &dst->edge[e];
        *c = *b;
        c->gamma_ref = c->slope_ref = LUA_NOREF;
        c->gamma_ctx = (lcem_lua_curve){dst, e, 0};
        c->slope_ctx = (lcem_lua_curve){dst, e, 1};
        if (b->kind == LCEM_BC_FREE) continue;
        lua_rawgeti(L, LUA_REGISTRYINDEX, b->gamma_ref);
        c->gamma_ref = luaL_ref(L, LUA_REGISTRYINDEX);
        if (b->slope_ref != LUA_NOREF) {
            lua_rawgeti(L, LUA_REGISTRYINDEX, b->slope_ref);
            c->slope_ref = luaL_ref(L, LUA_REGISTRYINDEX);
        }
        if (give_edge(dst, e, 0, &err))
            RAISE_AT(L, c->where, "%s: boundary '%s': %s", owner, lcem_edge_names[e], err.msg);
    }
}

static int scene_set_boundary(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    if (sc->loop) { /* a mesh: its boundaries by name (lua_mboundary.c) */
        lcem_lua_expect_table(L, 2, "scene:set_boundary", "{ name = B, ... } naming the mesh's boundaries", at);
        lcem_lua_mboundary_install(L, sc, 2, "scene:set_boundary", at, 1);
        return 0;
    }
    lcem_lua_expect_table(L, 2, "scene:set_boundary", "{ left = ..., right = ..., bottom = ..., top = ... }", at);
    luaL_checkstack(L, 24, "scene:set_boundary");
    lcem_lua_check_schema_keys(L, 2, edges_schema, 4, "scene:set_boundary", at);
    lcem_lua_bc bc[4];
    int given[4];
    for (int e = 0; e < 4; e++) {
        given[e] = lua_getfield(L, 2, lcem_edge_names[e]) != LUA_TNIL;
        lcem_lua_boundary_read(L, lua_gettop(L), e, sc->opts.size, &bc[e], at);
    }
    lcem_error err;
    lcem_error_clear(&err);
    for (int e = 0; e < 4; e++) {
        if (!given[e]) continue;
        lcem_lua_edge old = sc->edge[e];
        set_record(L, sc, e, &bc[e]);
        if (give_edge(sc, e, 1, &err)) {
            unref_edge(L, &sc->edge[e]); /* the scene keeps the old edge: restore its record */
            sc->edge[e] = old;
            return RAISE_AT(L, bc[e].where, "scene:set_boundary: boundary '%s': %s", lcem_edge_names[e], err.msg);
        }
        unref_edge(L, &old);
    }
    return 0;
}

/* ---- documentation ------------------------------------------------------------ */

const lcem_lua_table_doc lcem_lua_boundary_tables[LCEM_LUA_BOUNDARY_NTABLES] = {
    {.name = "boundary", .doc = "the edges' conditions; an edge not given is free", .keys = edges_schema,
     .nkeys = LCEM_LUA_COUNT(edges_schema)},
    {.name = "boundary descriptor",
     .doc = "one edge's condition, as the helpers of lcem.geometry make it (geo.arc, geo.line, geo.fixed).  "
            "kind \"positioned\": the surface passes through the curve on the edge; \"clamped\": its slope "
            "across the edge is prescribed too.  curve(s, X1, X2) is the point of the edge at reference arc "
            "length s (s runs with X2 on left/right, with X1 on bottom/top; (X1, X2) is the reference point); "
            "slope(s, X1, X2), clamped only, is the derivative dx/dn across the edge along the inward reference "
            "normal (default: the reference slope, the unit inward direction).  Curves of edges that share a "
            "corner must agree there.  On a scene with a mesh the keys of `boundary` are the mesh's boundary "
            "names (a gmsh physical curve by name or [tag]; a generator's \"outer\", \"inner\", \"hole1\", ...), "
            "and curve(X1, X2), slope(X1, X2) are maps of the reference boundary point (slope: dx/dnu along the "
            "inward unit conormal, default nu); no 'length' (docs/loop.md, \"Prescribed boundaries\").",
     .keys = boundary_schema, .nkeys = B_NKEYS},
};

static const lcem_lua_fn_doc fns[] = {
    {.name = "set_boundary", .fn = scene_set_boundary,
     .call = "scene:set_boundary{ left = B, right = B, bottom = B, top = B }",
     .doc = "New conditions for the edges named (a stage: continuation in the boundary motion); the others are "
            "kept.  The next evaluate or solve moves the constrained control points onto the new curves and "
            "keeps the free ones.  On a scene with a mesh: scene:set_boundary{ name = B, [tag] = B } with the "
            "mesh's boundary names.",
     .tables = lcem_lua_boundary_tables, .ntables = LCEM_LUA_BOUNDARY_NTABLES},
};

const lcem_lua_fn_list lcem_lua_boundary_fns = {fns, LCEM_LUA_COUNT(fns)};
