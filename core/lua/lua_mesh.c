/*
 * core/lua/lua_mesh.c - the `mesh` key of lcem.scene: an unstructured
 * triangle mesh for Loop subdivision elements (docs/loop.md).
 *
 *   mesh = "sheet.msh"                          a gmsh MSH 4.1 file (fem/loop/msh.h)
 *   mesh = { disc = { radius = R, h = h } }     lcem's generators (fem/loop/meshgen.h),
 *   mesh = { annulus = { r1 = R1, r2 = R2, h = h } }   lengths in m, centred at
 *   mesh = { polygon = { outer = {{x, y}, ...},         the origin
 *                        holes = {{{x, y}, ...}, ...}, h = h } }
 *
 * Every value is validated before any C resource exists (the numbers of a
 * polygon go into a Lua-owned buffer), so a raise leaks nothing; errors
 * name the script's file:line and the value, a gmsh file's own errors its
 * file:line.
 */
#include "lua/lua_binding.h"

#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/meshgen.h"
#include "fem/loop/msh.h"

enum { GEN_DISC, GEN_ANNULUS, GEN_POLYGON, GEN_N };
static const char *const gen_names[GEN_N + 1] = {"disc", "annulus", "polygon", NULL};

#define LEN(k, d)                                                                                                  \
    {.key = k, .type = LCEM_PARAM_REAL, .unit = "m", .min = LCEM_SCENE_SIZE_MIN, .max = LCEM_SCENE_SIZE_MAX,     \
     .flags = LCEM_PARAM_REQUIRED, .doc = d}
static const lcem_param_spec disc_schema[] = {LEN("radius", "the disc's radius"), LEN("h", "the edge length")};
static const lcem_param_spec annulus_schema[] = {LEN("r1", "the inner radius"), LEN("r2", "the outer radius"),
                                                 LEN("h", "the edge length")};
static const lcem_param_spec polygon_schema[] = {
    {.key = "outer", .type = LCEM_PARAM_ANY, .unit = "m", .flags = LCEM_PARAM_REQUIRED,
     .doc = "the outer polygon {{x, y}, ...}, counter-clockwise"},
    {.key = "holes", .type = LCEM_PARAM_ANY, .unit = "m", .doc = "polygonal holes {{{x, y}, ...}, ...}"},
    LEN("h", "the edge length")};
#undef LEN

/* The points {{x, y}, ...} of the table at idx (at least 3) appended to the
 * Lua-owned buffer *buf (grown as a new userdata left at its stack slot
 * bslot); returns their number. */
static int read_points(lua_State *L, int idx, const char *what, const char *at, double **buf, int *nbuf, int bslot)
{
    char val[64];
    if (lua_type(L, idx) != LUA_TTABLE)
        return RAISE_AT(L, at, "lcem.scene: mesh: %s must be a list of points {{x, y}, ...} (m), got %s", what,
                        lcem_lua_describe(L, idx, val, sizeof val));
    lua_Integer n = luaL_len(L, idx);
    if (n < 3 || n > 1000000)
        return RAISE_AT(L, at, "lcem.scene: mesh: %s has %lld points; a polygon needs 3 to 1000000", what, (long long)n);
    double *nb = lua_newuserdatauv(L, sizeof(double) * 2 * (size_t)(*nbuf + n), 0);
    if (*nbuf) memcpy(nb, *buf, sizeof(double) * 2 * (size_t)*nbuf);
    lua_replace(L, bslot);
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, idx, i);
        if (lua_type(L, -1) != LUA_TTABLE || luaL_len(L, -1) != 2)
            return RAISE_AT(L, at, "lcem.scene: mesh: %s[%lld] must be a point {x, y} (m), got %s", what, (long long)i,
                            lcem_lua_describe(L, -1, val, sizeof val));
        for (int c = 0; c < 2; c++) {
            lua_rawgeti(L, -1, c + 1);
            double x = lua_tonumber(L, -1);
            if (lua_type(L, -1) != LUA_TNUMBER || !isfinite(x) || fabs(x) > LCEM_SCENE_SIZE_MAX)
                return RAISE_AT(L, at, "lcem.scene: mesh: %s[%lld][%d] must be a finite coordinate (m) of at most %g, "
                                "got %s", what, (long long)i, c + 1, LCEM_SCENE_SIZE_MAX,
                                lcem_lua_describe(L, -1, val, sizeof val));
            nb[2 * (*nbuf + i - 1) + c] = x;
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    *buf = nb;
    *nbuf += (int)n;
    return (int)n;
}

/* The polygon's outer boundary and holes into Lua-owned buffers; then the
 * generator.  p: its validated parameters (schema order). */
static int gen_polygon(lua_State *L, int tbl, const lcem_lua_params *p, const char *at, lcem_meshgen_out *g,
                       lcem_error *err)
{
    char val[64];
    lua_pushnil(L); /* the point buffer's slot */
    int bslot = lua_gettop(L);
    double *pts = NULL;
    int npts = 0;
    lua_getfield(L, tbl, "outer");
    int nouter = read_points(L, lua_gettop(L), "polygon.outer", at, &pts, &npts, bslot);
    lua_pop(L, 1);
    int nholes = 0, *hole_n = NULL;
    if (lua_getfield(L, tbl, "holes") != LUA_TNIL) {
        int ht = lua_gettop(L);
        if (lua_type(L, ht) != LUA_TTABLE)
            return RAISE_AT(L, at, "lcem.scene: mesh: polygon.holes must be a list of polygons, got %s",
                            lcem_lua_describe(L, ht, val, sizeof val));
        lua_Integer nh = luaL_len(L, ht);
        if (nh > 10000) return RAISE_AT(L, at, "lcem.scene: mesh: polygon.holes has %lld holes, at most 10000", (long long)nh);
        hole_n = lua_newuserdatauv(L, sizeof(int) * (size_t)(nh ? nh : 1), 0);
        for (lua_Integer k = 1; k <= nh; k++) {
            char what[48];
            snprintf(what, sizeof what, "polygon.holes[%lld]", (long long)k);
            lua_rawgeti(L, ht, k);
            hole_n[k - 1] = read_points(L, lua_gettop(L), what, at, &pts, &npts, bslot);
            lua_pop(L, 1);
        }
        nholes = (int)nh;
    }
    /* the buffers stay on the stack (alive) while the generator runs */
    return lcem_meshgen_polygon(nouter, pts, nholes, hole_n, pts + 2 * nouter, p->values[2].r, g, err);
}

/* Which generator the table at idx names (exactly one key). */
static int generator_of(lua_State *L, int idx, const char *at)
{
    char val[64];
    int which = -1, count = 0;
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        int k = -1;
        if (lua_type(L, -2) == LUA_TSTRING)
            for (int j = 0; j < GEN_N; j++)
                if (!strcmp(lua_tostring(L, -2), gen_names[j])) k = j;
        if (k < 0)
            return RAISE_AT(L, at, "lcem.scene: mesh: unknown generator %s; known: disc, annulus, polygon (or a gmsh "
                            "file name)", lcem_lua_describe(L, -2, val, sizeof val));
        which = k;
        count++;
        lua_pop(L, 1);
    }
    if (count != 1)
        return RAISE_AT(L, at, "lcem.scene: mesh: give exactly one generator ({disc = {...}}, {annulus = {...}} or "
                        "{polygon = {...}}), got %d", count);
    return which;
}

/* A generated mesh (the table at idx) into g; raises on bad values. */
static int generate(lua_State *L, int idx, const char *at, lcem_meshgen_out *g, char *src, size_t nsrc,
                    lcem_error *err)
{
    static const lcem_param_spec *const schema[GEN_N] = {disc_schema, annulus_schema, polygon_schema};
    static const size_t nschema[GEN_N] = {2, 3, 3};
    int which = generator_of(L, idx, at);
    char owner[48];
    snprintf(owner, sizeof owner, "lcem.scene: mesh: %s", gen_names[which]);
    lua_getfield(L, idx, gen_names[which]);
    int tbl = lua_gettop(L);
    char val[64];
    if (lua_type(L, tbl) != LUA_TTABLE)
        return RAISE_AT(L, at, "%s must be a table of parameters, got %s", owner, lcem_lua_describe(L, tbl, val, sizeof val));
    lcem_lua_params *p = lcem_lua_params_new(L, schema[which], nschema[which], owner);
    lcem_lua_params_read(L, p, tbl, NULL, 0, at);
    const lcem_param_value *v = p->values;
    if (which == GEN_DISC) {
        snprintf(src, nsrc, "lcem's disc generator: radius = %.15g m, h = %.15g m", v[0].r, v[1].r);
        return lcem_meshgen_disc(v[0].r, v[1].r, g, err);
    }
    if (which == GEN_ANNULUS) {
        snprintf(src, nsrc, "lcem's annulus generator: r1 = %.15g m, r2 = %.15g m, h = %.15g m", v[0].r, v[1].r, v[2].r);
        return lcem_meshgen_annulus(v[0].r, v[1].r, v[2].r, g, err);
    }
    const double h = v[2].r;
    int rc = gen_polygon(L, tbl, p, at, g, err);
    /* gen_polygon has checked outer (and holes) to be tables of points */
    lua_getfield(L, tbl, "outer");
    const long long nout = (long long)lua_rawlen(L, -1);
    long long nholes = 0;
    if (lua_getfield(L, tbl, "holes") == LUA_TTABLE) nholes = (long long)lua_rawlen(L, -1);
    lua_pop(L, 2);
    snprintf(src, nsrc, "lcem's polygon generator: %lld outer points, %lld holes, h = %.15g m", nout, nholes, h);
    return rc;
}

int lcem_lua_mesh_read(lua_State *L, int idx, const char *at, lcem_trimesh **mesh, int **btag, char *source,
                       size_t nsource)
{
    char val[64];
    lcem_error err;
    lcem_error_clear(&err);
    *mesh = NULL;
    *btag = NULL;
    idx = lua_absindex(L, idx);
    int top = lua_gettop(L), rc;
    if (lua_type(L, idx) == LUA_TSTRING) {
        const char *path = lcem_lua_cstring(L, idx, 0, at, "lcem.scene: mesh");
        snprintf(source, nsource, "gmsh file %s", path);
        lcem_msh m;
        rc = lcem_msh_read(path, &m, &err);
        if (!rc) {
            rc = lcem_msh_trimesh(&m, mesh, btag, &err);
            lcem_msh_free(&m);
        }
        if (rc) return RAISE_AT(L, at, "lcem.scene: mesh: %s", err.msg);
        return 0;
    }
    if (lua_type(L, idx) != LUA_TTABLE)
        return RAISE_AT(L, at, "lcem.scene: 'mesh' must be a gmsh file name or a generator {disc = {...}}, got %s",
                        lcem_lua_describe(L, idx, val, sizeof val));
    lcem_meshgen_out g;
    memset(&g, 0, sizeof g);
    rc = generate(L, idx, at, &g, source, nsource, &err);
    lcem_trimesh_opts o = {.planar = 1};
    if (!rc) rc = lcem_trimesh_create(g.nv, g.xyz, g.nt, g.tri, &o, mesh, &err);
    lcem_meshgen_free(&g);
    lua_settop(L, top);
    if (rc) return RAISE_AT(L, at, "lcem.scene: mesh: %s", err.msg);
    return 0;
}
