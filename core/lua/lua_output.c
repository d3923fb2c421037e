/*
 * core/lua/lua_output.c - scene:write and scene:write_pvd (see lua_output.h).
 *
 * Binding-layer code: arguments are validated completely before any C
 * resource is acquired; the sample is freed before an error is raised; the
 * scratch of write_pvd lives in Lua-owned memory (STYLE habit 4).
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "lua/lua_output.h"

#include "lua/lua_api.h"
#include "fem/sample.h"
#include "io/csvout.h"
#include "io/fielddata.h"
#include "io/vtu.h"
#include "lua/lua_binding.h"
#include "lua/lua_params.h"
#include "scene/scene.h"

#include <errno.h>
#include <lauxlib.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define SUB_DEFAULT 2
#define SUB_MAX 16

/* The scene at index 1: its userdata must carry the metatable in upvalue 1;
 * the userdata is the binding's scene (lua_binding.h). */
static lcem_lua_scene *self_scene(lua_State *L, const char *method, const char *at)
{
    char val[64];
    void *ud = lua_touserdata(L, 1);
    int ok = 0;
    if (ud && lua_type(L, 1) == LUA_TUSERDATA && lua_getmetatable(L, 1)) {
        ok = lua_rawequal(L, -1, lua_upvalueindex(1));
        lua_pop(L, 1);
    }
    if (!ok)
        RAISE_AT(L, at, "scene:%s: expects a scene (call it as scene:%s{ ... }), got %s", method, method,
                 lcem_lua_describe(L, 1, val, sizeof val));
    lcem_lua_scene *sc = ud;
    if (!sc->s) RAISE_AT(L, at, "scene:%s: the scene is closed", method);
    return sc;
}


/* The keys of scene:write and scene:write_pvd, in this order. */
enum { W_VTU, W_NET, W_CSV, W_SUB, W_COMPRESS, W_NKEYS };
enum { P_FILE, P_DATASETS, P_TIMES, P_PARTS, P_NKEYS };

static const lcem_param_spec write_schema[W_NKEYS] = {
    [W_VTU] = {.key = "vtu", .type = LCEM_PARAM_STRING, .unit = "1", .flags = LCEM_PARAM_FILE,
               .doc = "the sampled limit surface and its fields (VTK XML)"},
    [W_NET] = {.key = "net", .type = LCEM_PARAM_STRING, .unit = "1", .flags = LCEM_PARAM_FILE,
               .doc = "the control net with the ghost ring (VTK XML)"},
    [W_CSV] = {.key = "csv", .type = LCEM_PARAM_STRING, .unit = "1", .flags = LCEM_PARAM_FILE,
               .doc = "the sampled surface and its fields as a gnuplot grid"},
    [W_SUB] = {.key = "sub", .type = LCEM_PARAM_INT, .unit = "1", .def = SUB_DEFAULT, .min = 1, .max = SUB_MAX,
               .doc = "sample points per cell edge (on an unstructured mesh: per triangle edge, default 1: the "
                      "vertices)"},
    [W_COMPRESS] = {.key = "compress", .type = LCEM_PARAM_BOOL, .unit = "1", .def = 1,
                    .doc = "deflate the VTU arrays with zlib (false: raw binary)"},
};

static const lcem_param_spec pvd_schema[P_NKEYS] = {
    [P_FILE] = {.key = "file", .type = LCEM_PARAM_STRING, .unit = "1", .flags = LCEM_PARAM_FILE | LCEM_PARAM_REQUIRED,
                .doc = "the .pvd to write"},
    [P_DATASETS] = {.key = "datasets", .type = LCEM_PARAM_ANY, .unit = "1", .doc = "the list of VTU files"},
    [P_TIMES] = {.key = "times", .type = LCEM_PARAM_ANY, .unit = "1", .doc = "their times, default 0, 1, ..."},
    [P_PARTS] = {.key = "parts", .type = LCEM_PARAM_ANY, .unit = "1",
                 .doc = "their part numbers (>= 0), default 0: datasets of one time and different parts show together"},
};

/* ---- scene:write ------------------------------------------------------------- */

static int scene_write(lua_State *L)
{
    static const char *const owner = "scene:write";
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    lcem_lua_scene *sc = self_scene(L, "write", at);
    lcem_scene *s = sc->s;
    lcem_lua_expect_table(L, 2, owner, "{ vtu = \"out/x.vtu\", net = ..., csv = ..., sub = 2, compress = true }", at);
    lcem_lua_params *p = lcem_lua_params_new(L, write_schema, W_NKEYS, owner);
    lcem_lua_params_read(L, p, 2, NULL, 0, at);
    const char *path[3] = {p->values[W_VTU].s, p->values[W_NET].s, p->values[W_CSV].s};
    static const char *const pkey[3] = {"vtu", "net", "csv"};
    int sub = (int)p->values[W_SUB].i;
    const int compress = (int)p->values[W_COMPRESS].i;
    if (!path[0] && !path[1] && !path[2])
        return RAISE_AT(L, at, "scene:write: nothing to write: give at least one of 'vtu', 'net', 'csv'");
    for (int a = 0; a < 3; a++)
        for (int b = a + 1; b < 3; b++)
            if (path[a] && path[b] && !strcmp(path[a], path[b]))
                return RAISE_AT(L, at, "scene:write: '%s' and '%s' name the same file '%s'", pkey[a], pkey[b], path[a]);

    /* C resources from here on: no raise until they are released */
    lcem_error err;
    lcem_error_clear(&err);
    int rc = 0;
    lcem_sample smp;
    memset(&smp, 0, sizeof smp);
    int sampled = 0;
    long long npoints = 0, ncells = 0;
    if (path[0] || path[2]) {
        /* a Loop scene's points are its vertices unless sub says more (fem/loop/loop_sample.h) */
        if (lcem_scene_is_loop(s) && !p->given[W_SUB]) sub = 1;
        rc = lcem_scene_sample(s, sub, &smp, &err);
        if (!rc) {
            sampled = 1;
            npoints = (long long)smp.npoints;
            ncells = smp.tri ? (long long)smp.ntri : 2LL * (smp.nu - 1) * (smp.nv - 1);
        } else {
            lcem_error_prefix(&err, "sampling the surface: ");
        }
    }
    lcem_vtu_meta meta = {0};
    if (!rc && (path[0] || path[1])) {
        rc = lcem_fielddata_scene(&meta, s, &sc->host->record, sc->record, &err);
        if (rc) lcem_error_prefix(&err, "the VTU's FieldData: ");
    }
    const lcem_vtu_opts vo = {.compress = compress, .meta = &meta};
    if (!rc && path[0]) rc = lcem_write_vtu(path[0], &smp, &vo, &err);
    if (!rc && path[2]) rc = lcem_write_sample_csv(path[2], &smp, &err);
    if (sampled) lcem_sample_free(&smp);
    if (!rc && path[1]) rc = lcem_write_net_vtu(path[1], s, &vo, &err);
    lcem_vtu_meta_free(&meta);
    if (rc) return RAISE_AT(L, at, "scene:write: %s", err.msg);

    lua_createtable(L, 0, 6);
    for (int k = 0; k < 3; k++)
        if (path[k]) {
            lua_pushstring(L, path[k]);
            lua_setfield(L, -2, pkey[k]);
        }
    lua_pushinteger(L, sub);
    lua_setfield(L, -2, "sub");
    if (sampled) {
        lua_pushinteger(L, (lua_Integer)npoints);
        lua_setfield(L, -2, "points");
        lua_pushinteger(L, (lua_Integer)ncells);
        lua_setfield(L, -2, "cells");
    }
    return 1;
}

/* ---- scene:write_pvd ------------------------------------------------------------ */

/* `target` (canonical, absolute) relative to directory `base` (canonical,
 * absolute), as a Lua string pushed on the stack. */
static void push_relative(lua_State *L, const char *target, const char *base)
{
    if (!strcmp(base, "/")) {
        lua_pushstring(L, target + 1);
        return;
    }
    /* common leading components */
    size_t common = 0, k = 0;
    for (;; k++) {
        char a = target[k], b = base[k];
        if ((a == '/' || a == '\0') && (b == '/' || b == '\0')) common = k;
        if (a == '\0' || b == '\0' || a != b) break;
    }
    luaL_Buffer buf;
    luaL_buffinit(L, &buf);
    for (const char *p = base + common; *p; p++)
        if (*p == '/') luaL_addstring(&buf, "../");
    const char *rest = target + common;
    if (*rest == '/') rest++;
    luaL_addstring(&buf, rest);
    luaL_pushresult(&buf);
}

/* The optional list `key` of write_pvd's table (at 2), pushed at idx: nil
 * (returns 0) or n finite numbers (integers in [0, 1e6] if `integer`);
 * returns 1.  Raises naming the key and the offending entry. */
static int numbers(lua_State *L, int idx, const char *key, lua_Integer n, int integer, const char *at)
{
    char val[64];
    const char *what = integer ? "integers >= 0" : "numbers";
    int t = lua_getfield(L, 2, key);
    if (t == LUA_TNIL) return 0;
    if (t != LUA_TTABLE)
        RAISE_AT(L, at, "scene:write_pvd: '%s' must be a list of %s, got %s", key, what,
                 lcem_lua_describe(L, idx, val, sizeof val));
    if (luaL_len(L, idx) != n)
        RAISE_AT(L, at, "scene:write_pvd: '%s' has %lld entries but 'datasets' has %lld", key,
                 (long long)luaL_len(L, idx), (long long)n);
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        int isnum = 0;
        lua_Integer i = lua_tointegerx(L, -2, &isnum);
        if (lua_type(L, -2) != LUA_TNUMBER || !isnum || i < 1 || i > n)
            RAISE_AT(L, at, "scene:write_pvd: '%s' must be a list of %s; it has the key %s", key, what,
                     lcem_lua_describe(L, -2, val, sizeof val));
        int ok = lua_type(L, -1) == LUA_TNUMBER && isfinite(lua_tonumber(L, -1));
        if (ok && integer) {
            lua_Integer v = lua_tointegerx(L, -1, &isnum);
            ok = isnum && v >= 0 && v <= 1000000;
        }
        if (!ok)
            RAISE_AT(L, at, "scene:write_pvd: %s[%lld] must be %s, got %s", key, (long long)i,
                     integer ? "an integer in [0, 1000000]" : "a finite number", lcem_lua_describe(L, -1, val, sizeof val));
        lua_pop(L, 1);
    }
    return 1;
}

static int scene_write_pvd(lua_State *L)
{
    static const char *const owner = "scene:write_pvd";
    char at[LCEM_LUA_WHERE_MAX], val[64];
    lcem_lua_where(L, 1, at, sizeof at);
    (void)self_scene(L, "write_pvd", at);
    lcem_lua_expect_table(L, 2, owner,
                          "{ file = \"out/run.pvd\", datasets = { \"out/a.vtu\", ... }, times = { ... }, parts = { ... } }",
                          at);
    lcem_lua_params *p = lcem_lua_params_new(L, pvd_schema, P_NKEYS, owner);
    lcem_lua_params_read(L, p, 2, NULL, 0, at);
    const char *file = p->values[P_FILE].s;
    lua_pop(L, 1); /* the table at 2 still holds the string */

    if (lua_getfield(L, 2, "datasets") != LUA_TTABLE) /* 3 */
        return RAISE_AT(L, at, "scene:write_pvd: 'datasets' must be a list of file names, got %s",
                        lcem_lua_describe(L, 3, val, sizeof val));
    lua_Integer n = luaL_len(L, 3);
    if (n > 100000) return RAISE_AT(L, at, "scene:write_pvd: 'datasets' has %lld entries, at most 100000", (long long)n);
    lua_pushnil(L);
    while (lua_next(L, 3)) {
        int isnum = 0;
        lua_Integer i = lua_tointegerx(L, -2, &isnum);
        if (lua_type(L, -2) != LUA_TNUMBER || !isnum || i < 1 || i > n)
            return RAISE_AT(L, at, "scene:write_pvd: 'datasets' must be a list { \"a.vtu\", \"b.vtu\", ... }; it has the key %s",
                            lcem_lua_describe(L, -2, val, sizeof val));
        if (lua_type(L, -1) != LUA_TSTRING || lua_rawlen(L, -1) == 0)
            return RAISE_AT(L, at, "scene:write_pvd: datasets[%lld] must be a file name (a string), got %s", (long long)i,
                            lcem_lua_describe(L, -1, val, sizeof val));
        lua_pop(L, 1);
    }
    if (n < 1) return RAISE_AT(L, at, "scene:write_pvd: 'datasets' is empty");

    const int have_times = numbers(L, 4, "times", n, 0, at); /* 4 */
    const int have_parts = numbers(L, 5, "parts", n, 1, at); /* 5 */

    /* Lua-owned scratch: names relative to the PVD's directory, times, parts */
    char *dir = lua_newuserdatauv(L, PATH_MAX, 0); /* 6 */
    char *real = lua_newuserdatauv(L, PATH_MAX, 0); /* 7 */
    const char **names = lua_newuserdatauv(L, sizeof(char *) * (size_t)n, 0); /* 8 */
    double *times = lua_newuserdatauv(L, sizeof(double) * (size_t)n, 0);  /* 9 */
    int *parts = lua_newuserdatauv(L, sizeof(int) * (size_t)n, 0);        /* 10 */
    lua_createtable(L, (int)n, 0);                                        /* 11: keeps the names alive */
    const char *slash = strrchr(file, '/');
    char pdir[PATH_MAX];
    if (!slash)
        snprintf(pdir, sizeof pdir, ".");
    else if (slash == file)
        snprintf(pdir, sizeof pdir, "/");
    else
        snprintf(pdir, sizeof pdir, "%.*s", (int)(slash - file), file);
    if (!realpath(pdir, dir))
        return RAISE_AT(L, at, "scene:write_pvd: cannot write PVD file '%s': directory '%s': %s", file, pdir, strerror(errno));
    for (lua_Integer k = 1; k <= n; k++) {
        lua_rawgeti(L, 3, k);
        const char *ds = lcem_lua_cstring(L, -1, 0, at, "scene:write_pvd: a dataset name");
        struct stat st;
        if (stat(ds, &st) != 0)
            return RAISE_AT(L, at, "scene:write_pvd: datasets[%lld] '%s': %s", (long long)k, ds, strerror(errno));
        if (!S_ISREG(st.st_mode))
            return RAISE_AT(L, at, "scene:write_pvd: datasets[%lld] '%s' is not a regular file", (long long)k, ds);
        if (!realpath(ds, real))
            return RAISE_AT(L, at, "scene:write_pvd: datasets[%lld] '%s': %s", (long long)k, ds, strerror(errno));
        lua_pop(L, 1);
        push_relative(L, real, dir);
        names[k - 1] = lua_tostring(L, -1);
        lua_rawseti(L, 11, k);
        times[k - 1] = (double)(k - 1);
        if (have_times) {
            lua_rawgeti(L, 4, k);
            times[k - 1] = lua_tonumber(L, -1);
            lua_pop(L, 1);
        }
        parts[k - 1] = 0;
        if (have_parts) {
            lua_rawgeti(L, 5, k);
            parts[k - 1] = (int)lua_tointeger(L, -1);
            lua_pop(L, 1);
        }
    }
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_write_pvd(file, names, times, parts, (int)n, &err)) return RAISE_AT(L, at, "scene:write_pvd: %s", err.msg);
    lua_pushstring(L, file);
    return 1;
}

/* ---- documentation ----------------------------------------------------------------- */

static const lcem_lua_result_doc write_result[] = {
    {"vtu", "string", "", "the VTU file written (if asked)"},
    {"net", "string", "", "the control-net VTU written (if asked)"},
    {"csv", "string", "", "the CSV grid written (if asked)"},
    {"sub", "integer", "1", "the sample points per cell edge used"},
    {"points", "integer", "1", "sample points (with vtu or csv)"},
    {"cells", "integer", "1", "sample triangles (with vtu or csv)"},
};

static const lcem_lua_fn_doc fns[] = {
    {.name = "write", .fn = scene_write,
     .call = "scene:write{ vtu = \"out/x.vtu\", net = \"out/x_net.vtu\", csv = \"out/x.csv\", sub = 2 } -> written",
     .doc = "Write the current configuration: the sampled limit surface with every field (VTU for ParaView, "
            "CSV for gnuplot; one sampling for both) and the control net.  At least one file; the paths must "
            "differ; each file is written atomically (no partial file on failure).",
     .keys = write_schema, .nkeys = W_NKEYS, .result = write_result, .nresult = LCEM_LUA_COUNT(write_result)},
    {.name = "write_pvd", .fn = scene_write_pvd,
     .call = "scene:write_pvd{ file = \"out/run.pvd\", datasets = { \"out/a.vtu\", ... }, times = { ... } } -> file",
     .doc = "A ParaView collection of VTU files that exist (e.g. one per stage), referenced relative to the "
            "PVD's directory so the folder can be moved as a whole.",
     .keys = pvd_schema, .nkeys = P_NKEYS},
};

const lcem_lua_fn_list lcem_lua_output_fns = {fns, LCEM_LUA_COUNT(fns)};
