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

/* Which generator made the mesh, and a polygon's holes (pointers into
 * Lua-owned buffers on the stack), for the names of its boundaries. */
typedef struct gen_info {
    int which, nholes;
    const int *hole_n;
    const double *holes;
} gen_info;

/* The polygon's outer boundary and holes into Lua-owned buffers; then the
 * generator.  p: its validated parameters (schema order). */
static int gen_polygon(lua_State *L, int tbl, const lcem_lua_params *p, const char *at, lcem_meshgen_out *g,
                       gen_info *gi, lcem_error *err)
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
    /* the buffers stay on the stack (alive) while the generator runs and
     * the boundaries are named */
    *gi = (gen_info){.which = GEN_POLYGON, .nholes = nholes, .hole_n = hole_n, .holes = pts + 2 * nouter};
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
static int generate(lua_State *L, int idx, const char *at, lcem_meshgen_out *g, gen_info *gi, char *src,
                    size_t nsrc, lcem_error *err)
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
    gi->which = which;
    if (which == GEN_DISC) {
        snprintf(src, nsrc, "lcem's disc generator: radius = %.15g m, h = %.15g m", v[0].r, v[1].r);
        return lcem_meshgen_disc(v[0].r, v[1].r, g, err);
    }
    if (which == GEN_ANNULUS) {
        snprintf(src, nsrc, "lcem's annulus generator: r1 = %.15g m, r2 = %.15g m, h = %.15g m", v[0].r, v[1].r, v[2].r);
        return lcem_meshgen_annulus(v[0].r, v[1].r, v[2].r, g, err);
    }
    const double h = v[2].r;
    int rc = gen_polygon(L, tbl, p, at, g, gi, err);
    /* gen_polygon has checked outer (and holes) to be tables of points */
    lua_getfield(L, tbl, "outer");
    const long long nout = (long long)lua_rawlen(L, -1);
    long long nholes = 0;
    if (lua_getfield(L, tbl, "holes") == LUA_TTABLE) nholes = (long long)lua_rawlen(L, -1);
    lua_pop(L, 2);
    snprintf(src, nsrc, "lcem's polygon generator: %lld outer points, %lld holes, h = %.15g m", nout, nholes, h);
    return rc;
}

/* One more named boundary in sc->mb (0, or a negative code). */
static int add_name(lcem_lua_scene *sc, const char *name, int dim, int tag, int ntags, const int *tags,
                    const lcem_trimesh *mesh, const int *btag, lcem_error *err)
{
    lcem_lua_mbnd *nb = realloc(sc->mb, sizeof *nb * (size_t)(sc->nmb + 1));
    if (!nb) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the mesh's boundaries");
    sc->mb = nb;
    lcem_lua_mbnd *b = &nb[sc->nmb];
    memset(b, 0, sizeof *b);
    b->rec.gamma_ref = b->rec.slope_ref = LUA_NOREF;
    b->tags = malloc(sizeof(int) * (size_t)(ntags ? ntags : 1));
    if (!b->tags) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the mesh's boundaries");
    sc->nmb++;
    snprintf(b->name, sizeof b->name, "%s", name);
    b->dim = dim, b->tag = tag, b->ntags = ntags, b->sc = sc;
    memcpy(b->tags, tags, sizeof(int) * (size_t)ntags);
    for (int h = 0; h < 3 * mesh->nt; h++)
        for (int k = 0; k < ntags; k++) b->nedges += mesh->twin[h] < 0 && btag[h] == tags[k];
    return LCEM_OK;
}

/* A gmsh file's physical groups, each with the curve entities it holds. */
static int name_groups(const lcem_msh *m, const lcem_trimesh *mesh, const int *btag, lcem_lua_scene *sc,
                       lcem_error *err)
{
    int *tags = malloc(sizeof(int) * (size_t)(m->nentities ? m->nentities : 1)), rc = LCEM_OK;
    if (!tags) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the mesh's boundaries");
    for (int g = 0; g < m->ngroups && !rc; g++) {
        const lcem_msh_group *gr = &m->groups[g];
        int n = 0;
        for (int e = 0; gr->dim == 1 && e < m->nentities; e++)
            if (m->entities[e].dim == 1 && lcem_msh_entity_in(m, 1, m->entities[e].tag, gr->tag))
                tags[n++] = m->entities[e].tag;
        rc = add_name(sc, gr->name, gr->dim, gr->tag, n, tags, mesh, btag, err);
    }
    free(tags);
    return rc;
}

/* Twice the signed area of boundary loop l. */
static double loop_area(const lcem_trimesh *m, int l)
{
    double a = 0;
    for (int k = m->loop_start[l]; k < m->loop_start[l + 1]; k++) {
        const int h = m->loop_he[k], p = m->tri[h], q = m->tri[3 * (h / 3) + (h % 3 + 1) % 3];
        a += m->xyz[3 * p] * m->xyz[3 * q + 1] - m->xyz[3 * q] * m->xyz[3 * p + 1];
    }
    return a;
}

/* The polygon hole whose first corner is a vertex of loop l, or -1. */
static int hole_of(const lcem_trimesh *m, int l, const gen_info *gi)
{
    for (int k = 0, off = 0; k < gi->nholes; off += gi->hole_n[k], k++) {
        const double *c = gi->holes + 2 * off;
        for (int j = m->loop_start[l]; j < m->loop_start[l + 1]; j++) {
            const double *x = m->xyz + 3 * m->tri[m->loop_he[j]];
            if (hypot(x[0] - c[0], x[1] - c[1]) <= 1e-9 * fmax(1e-300, fmax(fabs(c[0]), fabs(c[1])))) return k;
        }
    }
    return -1;
}

/* A generator's boundary loops: tag = the loop's index; "outer" (the one
 * of largest signed area, counter-clockwise), "inner", "hole<k>". */
static int name_loops(const lcem_trimesh *m, int *btag, const gen_info *gi, lcem_lua_scene *sc, lcem_error *err)
{
    for (int h = 0; h < 3 * m->nt; h++) btag[h] = -1;
    int outer = 0;
    for (int l = 0; l < m->nloops; l++) {
        for (int k = m->loop_start[l]; k < m->loop_start[l + 1]; k++) btag[m->loop_he[k]] = l;
        if (loop_area(m, l) > loop_area(m, outer)) outer = l;
    }
    int rc = LCEM_OK;
    for (int l = 0; l < m->nloops && !rc; l++) {
        char name[32];
        int hole = gi->which == GEN_POLYGON ? hole_of(m, l, gi) : -1;
        if (l == outer)
            snprintf(name, sizeof name, "outer");
        else if (gi->which == GEN_ANNULUS)
            snprintf(name, sizeof name, "inner");
        else
            snprintf(name, sizeof name, "hole%d", hole >= 0 ? hole + 1 : l);
        rc = add_name(sc, name, 1, 0, 1, &l, m, btag, err);
    }
    return rc;
}

int lcem_lua_mesh_read(lua_State *L, int idx, const char *at, lcem_trimesh **mesh, int **btag, lcem_lua_scene *sc)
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
        snprintf(sc->mesh_source, sizeof sc->mesh_source, "gmsh file %s", path);
        lcem_msh m;
        rc = lcem_msh_read(path, &m, &err);
        if (!rc) {
            rc = lcem_msh_trimesh(&m, mesh, btag, &err);
            if (!rc) rc = name_groups(&m, *mesh, *btag, sc, &err);
            lcem_msh_free(&m);
        }
        if (rc) {
            lcem_trimesh_destroy(mesh);
            free(*btag);
            *btag = NULL;
            return RAISE_AT(L, at, "lcem.scene: mesh: %s", err.msg);
        }
        return 0;
    }
    if (lua_type(L, idx) != LUA_TTABLE)
        return RAISE_AT(L, at, "lcem.scene: 'mesh' must be a gmsh file name or a generator {disc = {...}}, got %s",
                        lcem_lua_describe(L, idx, val, sizeof val));
    lcem_meshgen_out g;
    memset(&g, 0, sizeof g);
    gen_info gi = {.which = -1};
    rc = generate(L, idx, at, &g, &gi, sc->mesh_source, sizeof sc->mesh_source, &err);
    lcem_trimesh_opts o = {.planar = 1};
    if (!rc) rc = lcem_trimesh_create(g.nv, g.xyz, g.nt, g.tri, &o, mesh, &err);
    lcem_meshgen_free(&g);
    if (!rc && !(*btag = malloc(sizeof(int) * 3 * (size_t)(*mesh)->nt)))
        rc = lcem_error_set(&err, LCEM_ERR_NOMEM, "out of memory for the boundary tags");
    if (!rc) rc = name_loops(*mesh, *btag, &gi, sc, &err);
    lua_settop(L, top);
    if (rc) {
        lcem_trimesh_destroy(mesh);
        free(*btag);
        *btag = NULL;
        return RAISE_AT(L, at, "lcem.scene: mesh: %s", err.msg);
    }
    return 0;
}
