/*
 * core/lua/lua_sample.c - fields back in Lua: scene:sample and
 * scene:reactions (the binding translates; the numbers come from
 * fem/sample.c and problem/problem.c through the scene).
 *
 *   scene:sample{ at = "nodes", sub = 1 }                 the mesh nodes (default)
 *   scene:sample{ points = { {X1, X2}, ... } }            given reference points (m)
 *   scene:sample{ line = { from = {X1, X2}, to = {X1, X2}, n = 101 } }
 *   ... , fields = { "x", "curvatures", "membrane.energy_density", ... }
 *       -> { n, X = { {X1, X2}, ... }, x = { {x, y, z}, ... }, normal, ...,
 *            terms = { <label> = { energy_density = {...}, <field> = {...} } },
 *            units = { x = "m", ["<label>.<field>"] = "...", ... },
 *            s (line: arc length from `from`), nu, nv (nodes: points per row
 *            and per column, row by row with X1 fastest) }
 *   scene:reactions() -> { <edge> = {Fx, Fy, Fz} (N), ... } for each prescribed edge
 *                        (on a mesh: each prescribed boundary, by its name)
 *
 * Everything is validated before any C memory is taken; the sample lives in
 * a userdata with __gc while its tables are built (STYLE habit 4).
 */
#include "lua/lua_binding.h"

#include "fem/sample.h"

#include <lauxlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SAMPLE_MT "lcem.sample"
#define SAMPLE_MAX_POINTS 1000000 /* Lua tables of ~100 B per point and field */

enum { S_AT, S_SUB, S_POINTS, S_LINE, S_FIELDS, S_NKEYS };
enum { LN_FROM, LN_TO, LN_N, LN_NKEYS };

static const lcem_param_spec sample_schema[S_NKEYS] = {
    [S_AT] = {.key = "at", .type = LCEM_PARAM_ENUM, .unit = "1", .def = 0, .choices = "nodes",
              .doc = "sample at the mesh nodes (with sub > 1: the lattice of sub points per cell edge); "
                     "the default when neither points nor line is given"},
    [S_SUB] = {.key = "sub", .type = LCEM_PARAM_INT, .unit = "1", .def = 1, .min = 1, .max = LCEM_SAMPLE_MAX_SUB,
               .doc = "with at = \"nodes\": sample points per cell edge (1: the nodes themselves; on an "
                      "unstructured mesh per triangle edge, every point once, the vertices first)"},
    [S_POINTS] = {.key = "points", .type = LCEM_PARAM_ANY, .unit = "m",
                  .doc = "a list of reference points { {X1, X2}, ... } inside the sheet"},
    [S_LINE] = {.key = "line", .type = LCEM_PARAM_ANY, .unit = "m",
                .doc = "equally spaced reference points on a segment: a line table (below)"},
    [S_FIELDS] = {.key = "fields", .type = LCEM_PARAM_ANY, .unit = "1",
                  .doc = "the names of the fields to return, e.g. { \"x\", \"curvatures\", "
                         "\"membrane.energy_density\" }; default: every field (the result's units list them)"},
};

static const lcem_param_spec line_schema[LN_NKEYS] = {
    [LN_FROM] = {.key = "from", .type = LCEM_PARAM_ANY, .unit = "m", .flags = LCEM_PARAM_REQUIRED,
                 .doc = "the first point {X1, X2}"},
    [LN_TO] = {.key = "to", .type = LCEM_PARAM_ANY, .unit = "m", .flags = LCEM_PARAM_REQUIRED,
               .doc = "the last point {X1, X2}"},
    [LN_N] = {.key = "n", .type = LCEM_PARAM_INT, .unit = "1", .def = 101, .min = 2, .max = SAMPLE_MAX_POINTS,
              .doc = "the number of points, both ends included"},
};

/* ---- the fields a scene offers ------------------------------------------- */

/* The fields of a sample of this scene, in the sampler's order: the name
 * the user writes, its unit and number of components; which sampler bit
 * it needs; for a term's field, the term and the sample's own name. */
typedef struct offer {
    char name[96];
    char sample_name[96]; /* the name in lcem_sample (x, normal: none) */
    char unit[16];
    int ncomp;
    unsigned bit;  /* 0, LCEM_SAMPLE_KINEMATICS or LCEM_SAMPLE_TERMS */
    int term;      /* -1, or the term of a term field */
    const char *leaf; /* the key in result.terms[label] */
} offer;

#define MAX_OFFERS (3 + 6 + LCEM_SAMPLE_MAX_FIELDS)

static int add_offer(offer *o, int n, const char *name, const char *sname, const char *unit, int ncomp, unsigned bit,
                     int term, const char *leaf)
{
    if (n >= MAX_OFFERS) return n;
    offer *f = &o[n];
    snprintf(f->name, sizeof f->name, "%s", name);
    snprintf(f->sample_name, sizeof f->sample_name, "%s", sname ? sname : "");
    snprintf(f->unit, sizeof f->unit, "%s", unit);
    f->ncomp = ncomp, f->bit = bit, f->term = term, f->leaf = leaf;
    return n + 1;
}

static int offers(const lcem_scene *s, offer *o)
{
    static const struct {
        const char *name;
        int ncomp;
        const char *unit;
    } kin[] = {{"F", 6, "1"},         {"C", 3, "1"},          {"stretches", 2, "1"}, {"curvatures", 2, "1/m"},
               {"mean_curvature", 1, "1/m"}, {"gaussian_curvature", 1, "1/m^2"}};
    char name[96], sname[96];
    int n = 0;
    n = add_offer(o, n, "x", NULL, "m", 3, 0, -1, NULL);
    n = add_offer(o, n, "normal", NULL, "1", 3, 0, -1, NULL);
    n = add_offer(o, n, "displacement", "displacement", "m", 3, 0, -1, NULL);
    for (size_t k = 0; k < LCEM_LUA_COUNT(kin); k++)
        n = add_offer(o, n, kin[k].name, kin[k].name, kin[k].unit, kin[k].ncomp, LCEM_SAMPLE_KINEMATICS, -1, NULL);
    for (int t = 0; t < lcem_scene_term_count(s); t++) {
        const char *label = lcem_scene_term_label(s, t);
        const lcem_energy_ops *ops = lcem_scene_term_ops(s, t);
        snprintf(name, sizeof name, "%s.energy_density", label);
        snprintf(sname, sizeof sname, "energy_density.%s", label);
        n = add_offer(o, n, name, sname, "J/m^2", 1, LCEM_SAMPLE_TERMS, t, "energy_density");
        for (size_t k = 0; k < ops->n_fields; k++) {
            snprintf(name, sizeof name, "%s.%s", label, ops->fields[k].name);
            n = add_offer(o, n, name, name, ops->fields[k].unit && *ops->fields[k].unit ? ops->fields[k].unit : "1",
                          ops->fields[k].ncomp, LCEM_SAMPLE_TERMS, t, ops->fields[k].name);
        }
    }
    return n;
}

/* Which offers the `fields` list at idx selects (all if nil); raises on an
 * unknown or repeated name.  Returns the sampler bits needed. */
static unsigned select_fields(lua_State *L, int idx, const offer *o, int n, unsigned char *sel, const char *at)
{
    char val[64];
    unsigned bits = 0;
    if (lua_isnil(L, idx)) {
        for (int k = 0; k < n; k++) sel[k] = 1, bits |= o[k].bit;
        return bits;
    }
    memset(sel, 0, (size_t)n);
    if (lua_type(L, idx) != LUA_TTABLE)
        RAISE_AT(L, at, "scene:sample: 'fields' must be a list of field names, got %s", lcem_lua_describe(L, idx, val, sizeof val));
    lua_Integer len = luaL_len(L, idx);
    if (len < 1) RAISE_AT(L, at, "scene:sample: 'fields' is empty; leave it out to get every field");
    for (lua_Integer i = 1; i <= len; i++) {
        lua_rawgeti(L, idx, i);
        if (lua_type(L, -1) != LUA_TSTRING)
            RAISE_AT(L, at, "scene:sample: fields[%lld] must be a field name (a string), got %s", (long long)i,
                     lcem_lua_describe(L, -1, val, sizeof val));
        const char *name = lua_tostring(L, -1);
        int found = -1;
        for (int k = 0; k < n && found < 0; k++)
            if (!strcmp(o[k].name, name)) found = k;
        if (found < 0) {
            luaL_Buffer b;
            luaL_buffinit(L, &b);
            for (int k = 0; k < n; k++) {
                if (k) luaL_addstring(&b, ", ");
                luaL_addstring(&b, o[k].name);
            }
            luaL_pushresult(&b);
            RAISE_AT(L, at, "scene:sample: fields[%lld] = '%s' is not a field of this scene; known fields: %s", (long long)i,
                     name, lua_tostring(L, -1));
        }
        if (sel[found]) RAISE_AT(L, at, "scene:sample: the field '%s' is listed twice", name);
        sel[found] = 1;
        bits |= o[found].bit;
        lua_pop(L, 1);
    }
    return bits;
}

/* ---- reference points ------------------------------------------------------ */

/* Read {X1, X2} at idx into X (raises naming `what`).  On a rectangle
 * (size given) a point within 1e-12 of the sheet's size outside it is
 * moved onto its edge (round-off of a computed coordinate); anything
 * further out is an error.  size NULL: an unstructured sheet, whose
 * sampler finds the element of each point or names the one off the sheet. */
static void read_point(lua_State *L, int idx, const double size[2], double X[2], const char *what, const char *at)
{
    char val[64];
    idx = lua_absindex(L, idx);
    if (lua_type(L, idx) != LUA_TTABLE || luaL_len(L, idx) != 2)
        RAISE_AT(L, at, "scene:sample: %s must be a reference point {X1, X2} (m), got %s", what,
                 lcem_lua_describe(L, idx, val, sizeof val));
    for (int c = 0; c < 2; c++) {
        lua_rawgeti(L, idx, c + 1);
        X[c] = lua_tonumber(L, -1);
        if (lua_type(L, -1) != LUA_TNUMBER || !isfinite(X[c]))
            RAISE_AT(L, at, "scene:sample: %s[%d] must be a finite number (m), got %s", what, c + 1,
                     lcem_lua_describe(L, -1, val, sizeof val));
        lua_pop(L, 1);
        if (!size) continue; /* an unstructured sheet: the locator decides (fem/loop/loop_locate.h) */
        const double slack = 1e-12 * size[c];
        if (X[c] < 0 && X[c] >= -slack) X[c] = 0;
        if (X[c] > size[c] && X[c] <= size[c] + slack) X[c] = size[c];
    }
    if (size && (X[0] < 0 || X[0] > size[0] || X[1] < 0 || X[1] > size[1])) {
        char a[40], b[40], c[40], d[40];
        RAISE_AT(L, at, "scene:sample: %s = {%s, %s} is outside the sheet [0, %s] x [0, %s] (m)", what,
                 lcem_fmt_number(X[0], a, sizeof a), lcem_fmt_number(X[1], b, sizeof b),
                 lcem_fmt_number(size[0], c, sizeof c), lcem_fmt_number(size[1], d, sizeof d));
    }
}

/* The points of `points` (at idx) into a Lua-owned array (pushed). */
static double *read_points(lua_State *L, int idx, const double size[2], int64_t *n, const char *at)
{
    char val[64], what[48];
    if (lua_type(L, idx) != LUA_TTABLE)
        RAISE_AT(L, at, "scene:sample: 'points' must be a list of reference points { {X1, X2}, ... }, got %s",
                 lcem_lua_describe(L, idx, val, sizeof val));
    lua_Integer len = luaL_len(L, idx);
    if (len < 1) RAISE_AT(L, at, "scene:sample: 'points' is empty");
    if (len > SAMPLE_MAX_POINTS)
        RAISE_AT(L, at, "scene:sample: %lld points, at most %d (scene:write writes whole-sheet fields)", (long long)len,
                 SAMPLE_MAX_POINTS);
    double *X = lua_newuserdatauv(L, sizeof(double) * 2 * (size_t)len, 0);
    for (lua_Integer i = 1; i <= len; i++) {
        snprintf(what, sizeof what, "points[%lld]", (long long)i);
        lua_rawgeti(L, idx, i);
        read_point(L, -1, size, X + 2 * (i - 1), what, at);
        lua_pop(L, 1);
    }
    *n = len;
    return X;
}

/* The points of `line` (at idx) into a Lua-owned array (pushed), their arc
 * lengths into another (pushed above it). */
static double *read_line(lua_State *L, int idx, const double size[2], int64_t *n, double **arc, const char *at)
{
    char val[64];
    if (lua_type(L, idx) != LUA_TTABLE)
        RAISE_AT(L, at, "scene:sample: 'line' must be a table { from = {X1, X2}, to = {X1, X2}, n = N }, got %s",
                 lcem_lua_describe(L, idx, val, sizeof val));
    lcem_lua_params *p = lcem_lua_params_new(L, line_schema, LN_NKEYS, "scene:sample: line");
    lcem_lua_params_read(L, p, idx, NULL, 0, at);
    const lua_Integer m = (lua_Integer)p->values[LN_N].i;
    lua_pop(L, 1);
    double a[2], b[2];
    lua_getfield(L, idx, "from");
    read_point(L, -1, size, a, "line.from", at);
    lua_getfield(L, idx, "to");
    read_point(L, -1, size, b, "line.to", at);
    lua_pop(L, 2);
    double *X = lua_newuserdatauv(L, sizeof(double) * 2 * (size_t)m, 0);
    *arc = lua_newuserdatauv(L, sizeof(double) * (size_t)m, 0);
    const double len = hypot(b[0] - a[0], b[1] - a[1]);
    for (lua_Integer i = 0; i < m; i++) {
        const double u = (double)i / (double)(m - 1);
        /* the ends exactly as given: they may lie on the sheet's edge */
        X[2 * i] = i == m - 1 ? b[0] : a[0] + u * (b[0] - a[0]);
        X[2 * i + 1] = i == m - 1 ? b[1] : a[1] + u * (b[1] - a[1]);
        (*arc)[i] = u * len;
    }
    *n = m;
    return X;
}

/* ---- the result ------------------------------------------------------------- */

static int sample_gc(lua_State *L)
{
    lcem_sample_free(luaL_checkudata(L, 1, SAMPLE_MT));
    return 0;
}

static lcem_sample *push_sample(lua_State *L)
{
    lcem_sample *smp = lua_newuserdatauv(L, sizeof *smp, 0);
    memset(smp, 0, sizeof *smp);
    if (luaL_newmetatable(L, SAMPLE_MT)) {
        lua_pushcfunction(L, sample_gc);
        lua_setfield(L, -2, "__gc");
    }
    lua_setmetatable(L, -2);
    return smp;
}

/* A list of n entries of nc numbers each: numbers (nc = 1) or tables. */
static void push_array(lua_State *L, const double *v, int64_t n, int nc)
{
    lua_createtable(L, (int)n, 0);
    for (int64_t i = 0; i < n; i++) {
        if (nc == 1) {
            lua_pushnumber(L, v[i]);
        } else {
            lua_createtable(L, nc, 0);
            for (int c = 0; c < nc; c++) {
                lua_pushnumber(L, v[(size_t)i * nc + c]);
                lua_rawseti(L, -2, c + 1);
            }
        }
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
}

/* result.terms[label] (created if needed) pushed. */
static void push_term_table(lua_State *L, int res, const char *label)
{
    if (lua_getfield(L, res, "terms") != LUA_TTABLE) {
        lua_pop(L, 1);
        lua_newtable(L);
        lua_pushvalue(L, -1);
        lua_setfield(L, res, "terms");
    }
    if (lua_getfield(L, -1, label) != LUA_TTABLE) {
        lua_pop(L, 1);
        lua_newtable(L);
        lua_pushvalue(L, -1);
        lua_setfield(L, -3, label);
    }
    lua_remove(L, -2);
}

/* The result table of sample smp: the selected offers (pushed). */
static void push_result(lua_State *L, const lcem_scene *s, const lcem_sample *smp, const offer *o, int no,
                        const unsigned char *sel)
{
    lua_createtable(L, 0, 16);
    int res = lua_gettop(L);
    lua_pushinteger(L, (lua_Integer)smp->npoints);
    lua_setfield(L, res, "n");
    push_array(L, smp->X, smp->npoints, 2);
    lua_setfield(L, res, "X");
    lua_newtable(L); /* units */
    int units = lua_gettop(L);
    for (int k = 0; k < no; k++) {
        if (!sel[k]) continue;
        const double *v = !strcmp(o[k].name, "x") ? smp->x : !strcmp(o[k].name, "normal") ? smp->normal : NULL;
        if (!v) {
            int f = lcem_sample_field(smp, o[k].sample_name);
            if (f < 0) continue; /* cannot happen: the sampler made what the offers list */
            v = smp->data[f];
        }
        push_array(L, v, smp->npoints, o[k].ncomp);
        if (o[k].term >= 0) {
            push_term_table(L, res, lcem_scene_term_label(s, o[k].term));
            lua_insert(L, -2);
            lua_setfield(L, -2, o[k].leaf);
            lua_pop(L, 1);
        } else {
            lua_setfield(L, res, o[k].name);
        }
        lua_pushstring(L, o[k].unit);
        lua_setfield(L, units, o[k].name);
    }
    lua_setfield(L, res, "units");
}

static int scene_sample(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX], val[64];
    lcem_lua_where(L, 1, at, sizeof at);
    if (!lua_isnoneornil(L, 2) && lua_type(L, 2) != LUA_TTABLE)
        return RAISE_AT(L, at, "scene:sample: expects a table { at = \"nodes\" | points = {...} | line = {...}, "
                        "fields = {...} } or nothing, got %s", lcem_lua_describe(L, 2, val, sizeof val));
    if (lua_isnone(L, 2)) lua_pushnil(L);
    lua_settop(L, 2);
    lcem_lua_params *p = lcem_lua_params_new(L, sample_schema, S_NKEYS, "scene:sample"); /* 3 */
    lcem_lua_params_read(L, p, 2, NULL, 0, at);
    const int given_at = p->given[S_AT], given_pts = p->given[S_POINTS], given_line = p->given[S_LINE];
    if (given_at + given_pts + given_line > 1)
        return RAISE_AT(L, at, "scene:sample: give one of 'at', 'points' and 'line', not %s",
                        given_at && given_pts && given_line ? "all three" : given_at && given_pts ? "'at' and 'points'"
                        : given_at ? "'at' and 'line'" : "'points' and 'line'");
    if (p->given[S_SUB] && (given_pts || given_line))
        return RAISE_AT(L, at, "scene:sample: 'sub' goes with at = \"nodes\", not with '%s'", given_pts ? "points" : "line");
    const int sub = (int)p->values[S_SUB].i;
    offer o[MAX_OFFERS];
    const int no = offers(sc->s, o);
    unsigned char *sel = lua_newuserdatauv(L, (size_t)no, 0); /* 4 */
    if (lua_type(L, 2) == LUA_TTABLE) lua_getfield(L, 2, "fields");
    else lua_pushnil(L);
    unsigned what = select_fields(L, lua_gettop(L), o, no, sel, at);
    lua_pop(L, 1);
    int64_t n = 0;
    double *X = NULL, *arc = NULL;
    const double *size = sc->loop ? NULL : sc->opts.size;
    if (given_pts) {
        lua_getfield(L, 2, "points");
        X = read_points(L, lua_gettop(L), size, &n, at);
    } else if (given_line) {
        lua_getfield(L, 2, "line");
        X = read_line(L, lua_gettop(L), size, &n, &arc, at);
    } else if (sc->loop) { /* about half sub^2 points per triangle (fem/loop/loop_sample.h) */
        const int64_t nn = (int64_t)lcem_scene_loop_net(sc->s)->nelem * sub * sub / 2 + lcem_scene_loop_net(sc->s)->nphys;
        if (nn > SAMPLE_MAX_POINTS)
            return RAISE_AT(L, at, "scene:sample: about %lld points (%d triangles, sub = %d), at most %d; scene:write "
                            "writes whole-sheet fields", (long long)nn, lcem_scene_loop_net(sc->s)->nelem, sub,
                            SAMPLE_MAX_POINTS);
    } else {
        const int64_t nn = ((int64_t)sc->opts.cells[0] * sub + 1) * ((int64_t)sc->opts.cells[1] * sub + 1);
        if (nn > SAMPLE_MAX_POINTS)
            return RAISE_AT(L, at, "scene:sample: %lld points (%dx%d cells, sub = %d), at most %d; scene:write writes "
                            "whole-sheet fields", (long long)nn, sc->opts.cells[0], sc->opts.cells[1], sub,
                            SAMPLE_MAX_POINTS);
    }
    lcem_sample *smp = push_sample(L);
    lcem_error err;
    lcem_error_clear(&err);
    int rc = X ? lcem_scene_sample_points(sc->s, X, n, what, smp, &err)
               : lcem_scene_sample_lattice(sc->s, sub, what, smp, &err);
    if (rc) return RAISE_AT(L, at, "scene:sample: %s", err.msg);
    push_result(L, sc->s, smp, o, no, sel);
    if (arc) {
        push_array(L, arc, n, 1);
        lua_setfield(L, -2, "s");
    }
    if (!X) {
        lua_pushinteger(L, smp->nu);
        lua_setfield(L, -2, "nu");
        lua_pushinteger(L, smp->nv);
        lua_setfield(L, -2, "nv");
    }
    return 1;
}

/* ---- reactions ----------------------------------------------------------------- */

void lcem_lua_push_reactions(lua_State *L, const lcem_scene *s, const double total[LCEM_NREACTION][3])
{
    lua_createtable(L, 0, 4);
    for (int k = 0; k < LCEM_NREACTION; k++) {
        const char *name = lcem_scene_reaction_name(s, k);
        if (!name) continue;
        lua_createtable(L, 3, 0);
        for (int c = 0; c < 3; c++) {
            lua_pushnumber(L, total[k][c]);
            lua_rawseti(L, -2, c + 1);
        }
        lua_setfield(L, -2, name);
    }
}

static int scene_reactions(lua_State *L)
{
    lcem_lua_scene *sc = lcem_lua_check_scene(L, 1);
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    if (!lua_isnone(L, 2)) return RAISE_AT(L, at, "scene:reactions: takes no arguments");
    double total[LCEM_NREACTION][3];
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_scene_reactions(sc->s, total, &err)) return RAISE_AT(L, at, "scene:reactions: %s", err.msg);
    lcem_lua_push_reactions(L, sc->s, total);
    return 1;
}

/* ---- documentation ---------------------------------------------------------------- */

static const lcem_lua_result_doc sample_result[] = {
    {"n", "integer", "1", "the number of points"},
    {"X", "list of {X1, X2}", "m", "the reference points"},
    {"x", "list of {x, y, z}", "m", "the position on the limit surface"},
    {"normal", "list of {nx, ny, nz}", "1", "the unit normal f1 x f2 / |f1 x f2| (zero where degenerate)"},
    {"displacement", "list of {ux, uy, uz}", "m", "x - X"},
    {"F", "list of {f1x, f1y, f1z, f2x, f2y, f2z}", "1",
     "the tangential deformation gradient Fbar as its columns f1 = dx/dX1, f2 = dx/dX2 (7)"},
    {"C", "list of {C11, C22, C12}", "1", "Cbar = Fbar^T Fbar (8a)"},
    {"stretches", "list of {lam1, lam2}", "1", "the principal stretches, lam1 >= lam2"},
    {"curvatures", "list of {k1, k2}", "1/m",
     "the principal curvatures k1 >= k2 of the deformed surface, positive where it bends towards its normal "
     "(NaN where degenerate)"},
    {"mean_curvature", "list", "1/m", "H = (k1 + k2) / 2"},
    {"gaussian_curvature", "list", "1/m^2", "K = k1 k2"},
    {"terms.<label>.energy_density", "list", "J/m^2", "each term's energy density per reference area"},
    {"terms.<label>.<field>", "list", "(the field's)",
     "each term's output fields (`lcem plugins`; e.g. the director, the wrinkle indicator)"},
    {"units.<name>", "string", "", "the unit of every field returned, by its name in `fields`"},
    {"s", "list", "m", "line: the reference arc length of each point from `from`"},
    {"nu", "integer", "1", "at = \"nodes\": points per row (along X1); point (i, j) is entry j nu + i + 1"},
    {"nv", "integer", "1", "at = \"nodes\": points per column (along X2)"},
};

static const lcem_lua_result_doc reactions_result[] = {
    {"<edge>", "{Fx, Fy, Fz}", "N",
     "the total force the prescribed edge (left, right, bottom, top) exerts on the sheet, A^T lambda summed "
     "over the edge (imposed weakly: the penalty's force); on an unstructured mesh one entry per prescribed "
     "boundary under the name of lcem.scene's boundary table (outer = ..., inner = ...); free edges are absent"},
};

static const lcem_lua_table_doc sample_tables[] = {
    {.name = "line", .doc = "n reference points equally spaced on the segment from `from` to `to`",
     .keys = line_schema, .nkeys = LN_NKEYS},
};

static const lcem_lua_fn_doc fns[] = {
    {.name = "sample", .fn = scene_sample,
     .call = "scene:sample{ at = \"nodes\" | points = { {X1, X2}, ... } | line = { from, to, n }, fields = { ... } } "
             "-> fields",
     .doc = "The current configuration's limit surface and fields at reference points: the mesh nodes (the "
            "default), given points, or a line.  Positions, normals, Fbar, Cbar, principal stretches and "
            "curvatures, and every term's energy density and output fields, as Lua lists with one entry per "
            "point (a number, or a table of the components).  Parameters given as functions are taken at the "
            "nearest quadrature point.  A point on an element edge takes one element's side (energy densities "
            "and the fields derived from Cbar are only continuous across edges, not smooth).  On an unstructured "
            "mesh a given point is located by inverting the reference's limit map, and one that no element "
            "covers is refused as not on the sheet.  Flat references only; at most 10^6 points.",
     .keys = sample_schema, .nkeys = S_NKEYS, .result = sample_result, .nresult = LCEM_LUA_COUNT(sample_result),
     .tables = sample_tables, .ntables = LCEM_LUA_COUNT(sample_tables)},
    {.name = "reactions", .fn = scene_reactions, .call = "scene:reactions() -> { left = {Fx, Fy, Fz}, ... }",
     .doc = "The total reaction force (N) of each prescribed edge, or on an unstructured mesh of each prescribed "
            "boundary by its name, at the current configuration (an evaluation of the gradient).  scene:solve's "
            "result carries the same at its final point.",
     .result = reactions_result, .nresult = LCEM_LUA_COUNT(reactions_result)},
};

const lcem_lua_fn_list lcem_lua_sample_fns = {fns, LCEM_LUA_COUNT(fns)};
