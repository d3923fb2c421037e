/*
 * core/lua/lua_mboundary.c - prescribed boundaries of a scene on a mesh
 * (lcem.scene{mesh = ...}, Loop elements, docs/loop.md "Prescribed
 * boundaries"):
 *
 *   boundary = { outer = B, [3] = B, ... }
 *
 * A key names a boundary of the mesh: a gmsh physical curve by its name or
 * its tag, or a generator's "outer", "inner" (annulus), "hole1", ...
 * (polygon).  B is the rectangle's descriptor (lua_boundary.c) with the
 * prescription as a map of the reference point: curve(X1, X2) -> x, y, z
 * and, clamped, slope(X1, X2) -> dx/dnu along the reference's inward unit
 * conormal (default: the reference's slope).  scene:set_boundary{ outer =
 * B } replaces what the named boundaries had ("free" frees one).
 */
#include "lua/lua_binding.h"

#include <lauxlib.h>
#include <stdlib.h>
#include <string.h>

static const char *dim_word(int dim) { return dim == 0 ? "point" : dim == 1 ? "curve" : dim == 2 ? "surface" : "volume"; }

/* "outer", or "physical curve 3" for an unnamed group (for messages). */
static void label_of(const lcem_lua_mbnd *b, char *buf, size_t size)
{
    if (b->name[0])
        snprintf(buf, size, "%s", b->name);
    else
        snprintf(buf, size, "physical %s %d", dim_word(b->dim), b->tag);
}

/* The boundaries the mesh has, for a message: "outer, inner" or
 * "left (physical curve 1), sheet (physical surface 5)". */
static void list_names(const lcem_lua_scene *sc, char *buf, size_t size)
{
    size_t n = 0;
    buf[0] = 0;
    for (int k = 0; k < sc->nmb && n + 1 < size; k++) {
        const lcem_lua_mbnd *b = &sc->mb[k];
        int w = b->tag ? snprintf(buf + n, size - n, "%s%s%s(physical %s %d)", k ? ", " : "", b->name,
                                  b->name[0] ? " " : "", dim_word(b->dim), b->tag)
                       : snprintf(buf + n, size - n, "%s%s", k ? ", " : "", b->name);
        n = w < 0 ? size : n + (size_t)w;
    }
    if (!sc->nmb) snprintf(buf, size, "none (the mesh names no boundary)");
}

/* The boundary that the key at kidx names; raises if the mesh has none,
 * or if it is not a boundary curve. */
static int resolve(lua_State *L, lcem_lua_scene *sc, int kidx, const char *owner, const char *at)
{
    char val[64], names[1024], lb[160];
    int found = -1;
    if (lua_type(L, kidx) == LUA_TSTRING) {
        const char *k = lua_tostring(L, kidx);
        for (int j = 0; j < sc->nmb && found < 0; j++)
            if (sc->mb[j].name[0] && !strcmp(sc->mb[j].name, k)) found = j;
    } else if (lua_isinteger(L, kidx)) {
        lua_Integer t = lua_tointeger(L, kidx);
        for (int j = 0; j < sc->nmb; j++) /* a curve first: gmsh tags are per dimension */
            if (sc->mb[j].tag && sc->mb[j].tag == t && (found < 0 || sc->mb[j].dim == 1)) found = j;
    } else
        return RAISE_AT(L, at, "%s: a boundary key must be a name or a physical group's tag, got %s", owner,
                        lcem_lua_describe(L, kidx, val, sizeof val));
    if (found < 0) {
        list_names(sc, names, sizeof names);
        return RAISE_AT(L, at, "%s: the mesh has no boundary %s; it has: %s", owner,
                        lcem_lua_describe(L, kidx, val, sizeof val), names);
    }
    const lcem_lua_mbnd *b = &sc->mb[found];
    label_of(b, lb, sizeof lb);
    if (b->dim != 1)
        return RAISE_AT(L, at, "%s: '%s' is a physical %s (tag %d), not a boundary curve; prescribe a physical curve "
                        "on the mesh's boundary", owner, lb, dim_word(b->dim), b->tag);
    if (b->nedges == 0)
        return RAISE_AT(L, at, "%s: physical curve '%s' (tag %d) has no edge on the boundary of the mesh (an interior "
                        "curve); only boundary curves can be prescribed", owner, lb, b->tag);
    return found;
}

/* lcem_map_fn: the Lua curve (slope) of a mesh boundary at X. */
static int call(lcem_lua_mbnd *b, int slope, const double X[2], double out[3], lcem_error *err)
{
    lua_State *L = b->sc->L;
    char x1[40], x2[40], point[120], lb[160], who[LCEM_LUA_WHERE_MAX + 320];
    if (!L || !lua_checkstack(L, 8)) return lcem_error_set(err, LCEM_ERR_INTERNAL, "boundary: no Lua state");
    label_of(b, lb, sizeof lb);
    snprintf(who, sizeof who, "boundary '%s' (%s%s%s, given at %s): %s", lb,
             b->rec.kind == LCEM_BC_CLAMPED ? "clamped" : "positioned", b->rec.name[0] ? " " : "", b->rec.name,
             b->rec.where, slope ? "slope" : "curve");
    snprintf(point, sizeof point, "X = (%s, %s)", lcem_fmt_number(X[0], x1, sizeof x1),
             lcem_fmt_number(X[1], x2, sizeof x2));
    lua_rawgeti(L, LUA_REGISTRYINDEX, slope ? b->rec.slope_ref : b->rec.gamma_ref);
    lua_pushnumber(L, X[0]);
    lua_pushnumber(L, X[1]);
    return lcem_lua_pcall_numbers(L, 2, out, 3, who, point, "3 numbers (x, y, z)", err);
}
static int curve_cb(void *ud, const double X[2], double out[3], lcem_error *err) { return call(ud, 0, X, out, err); }
static int slope_cb(void *ud, const double X[2], double out[3], lcem_error *err) { return call(ud, 1, X, out, err); }

static void unref(lua_State *L, lcem_lua_edge *r)
{
    if (r->gamma_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, r->gamma_ref);
    if (r->slope_ref != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, r->slope_ref);
    r->gamma_ref = r->slope_ref = LUA_NOREF;
}

/* Boundary k gets the validated descriptor d (new references); raises at
 * d's `where` if the scene refuses it, with the old record restored. */
static void give(lua_State *L, lcem_lua_scene *sc, int k, const lcem_lua_bc *d, const char *owner, int replace)
{
    lcem_lua_mbnd *b = &sc->mb[k];
    lcem_lua_edge old = b->rec;
    b->rec = (lcem_lua_edge){.kind = d->kind, .gamma_ref = LUA_NOREF, .slope_ref = LUA_NOREF};
    snprintf(b->rec.where, sizeof b->rec.where, "%s", d->where);
    snprintf(b->rec.name, sizeof b->rec.name, "%s", d->name);
    if (d->kind != LCEM_BC_FREE) {
        lua_pushvalue(L, d->curve_idx);
        b->rec.gamma_ref = luaL_ref(L, LUA_REGISTRYINDEX);
        if (d->slope_idx) {
            lua_pushvalue(L, d->slope_idx);
            b->rec.slope_ref = luaL_ref(L, LUA_REGISTRYINDEX);
        }
    }
    char lb[160];
    label_of(b, lb, sizeof lb);
    lcem_error err;
    lcem_error_clear(&err);
    int free_b = d->kind == LCEM_BC_FREE, slope = b->rec.slope_ref != LUA_NOREF;
    if (lcem_scene_set_mesh_boundary(sc->s, lb, b->ntags, b->tags, (lcem_bc_kind)d->kind, free_b ? NULL : curve_cb,
                                     free_b ? NULL : b, slope ? slope_cb : NULL, slope ? b : NULL, replace, &err)) {
        unref(L, &b->rec);
        b->rec = old;
        RAISE_AT(L, d->where, "%s: boundary '%s': %s", owner, lb, err.msg);
    }
    unref(L, &old);
}

void lcem_lua_mboundary_install(lua_State *L, lcem_lua_scene *sc, int idx, const char *owner, const char *at,
                                int replace)
{
    char val[64];
    idx = lua_absindex(L, idx);
    int ty = lua_type(L, idx);
    if (ty == LUA_TNIL || ty == LUA_TNONE) return;
    if (ty != LUA_TTABLE)
        RAISE_AT(L, at, "%s: 'boundary' must be a table { name = B, ... } naming the mesh's boundaries, got %s", owner,
                 lcem_lua_describe(L, idx, val, sizeof val));
    /* each key once, in the mesh's order (deterministic whatever the
     * table's traversal order) */
    int *slot = lua_newuserdatauv(L, sizeof(int) * (size_t)(sc->nmb ? sc->nmb : 1), 0);
    for (int k = 0; k < sc->nmb; k++) slot[k] = 0;
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        int k = resolve(L, sc, lua_gettop(L) - 1, owner, at);
        if (slot[k]) {
            char lb[160];
            label_of(&sc->mb[k], lb, sizeof lb);
            RAISE_AT(L, at, "%s: boundary '%s' is given twice (by its name and by its tag %d); give each boundary one "
                     "condition", owner, lb, sc->mb[k].tag);
        }
        lua_pushvalue(L, -2);
        slot[k] = luaL_ref(L, LUA_REGISTRYINDEX); /* the key, dropped below */
        lua_pop(L, 1);
    }
    luaL_checkstack(L, 3 * sc->nmb + 8, owner);
    lcem_lua_bc *d = lua_newuserdatauv(L, sizeof *d * (size_t)(sc->nmb ? sc->nmb : 1), 0);
    for (int k = 0; k < sc->nmb; k++) {
        if (!slot[k]) continue;
        char who[200], lb[160];
        label_of(&sc->mb[k], lb, sizeof lb);
        snprintf(who, sizeof who, "%s: boundary '%s'", owner, lb);
        lua_rawgeti(L, LUA_REGISTRYINDEX, slot[k]);
        luaL_unref(L, LUA_REGISTRYINDEX, slot[k]);
        slot[k] = -1;
        lua_gettable(L, idx);
        lcem_lua_boundary_read_mesh(L, lua_gettop(L), who, &d[k], at);
    }
    for (int k = 0; k < sc->nmb; k++)
        if (slot[k]) give(L, sc, k, &d[k], owner, replace);
}

void lcem_lua_mboundary_release(lua_State *L, lcem_lua_scene *sc)
{
    for (int k = 0; k < sc->nmb; k++) {
        unref(L, &sc->mb[k].rec);
        free(sc->mb[k].tags);
    }
    free(sc->mb);
    sc->mb = NULL;
    sc->nmb = 0;
}
