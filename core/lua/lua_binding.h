/*
 * core/lua/lua_binding.h - what the files of the `lcem` Lua module share
 * (not a public header): the userdata types, the host lookup and the small
 * helpers.  One file per concern:
 *
 *   lua_module.c           registration, package paths, lcem.mkdir
 *   lua_term.c             lcem.term descriptors
 *   lua_scene.c            lcem.scene and the scene methods
 *   lua_boundary.c         boundary tables, edge curves, scene:set_boundary
 *   lua_solve.c            scene:solve (and its result table)
 *   lua_scenario_params.c  lcem.parameters (the scenario's --set keys)
 *   lua_params.c           the one validator: Lua tables against schemas
 *   lua_output.c           scene:write, scene:write_pvd
 *   lua_sample.c           scene:sample, scene:reactions (fields back in Lua)
 *   lua_api.c              registration from documented entries, lcem.api
 *                          (lua_api.h: every function and method has one)
 *   lua_process.c          lcem.spawn, lcem.output, lcem.interrupted (no shell)
 *
 * Binding-layer rules (STYLE habit 4): errors are raised with
 * lcem_lua_raise ("file:line: ..."), and only while no C resource is live
 * outside a userdata with __gc.
 */
#ifndef LCEM_LUA_BINDING_H
#define LCEM_LUA_BINDING_H

#include "lua/lua_api.h"
#include "lua/lua_lcem.h"
#include "lua/lua_params.h"
#include "scene/scene.h"

#include <lua.h>

#define LCEM_LUA_TERM_MT "lcem.term"
#define LCEM_LUA_SCENE_MT "lcem.scene"

/* Raise at an explicit "file:line" (no trailing colon). */
#define RAISE_AT(L, at, ...) lcem_lua_raise((L), 0, (at), __VA_ARGS__)

/* ---- terms (lua_term.c) ------------------------------------------------- */

/* A term descriptor: uservalue 1 holds its validated lcem.params. */
typedef struct lcem_lua_term {
    const lcem_energy_ops *ops; /* registry-owned */
    char label[64];
    char where[LCEM_LUA_WHERE_MAX];
} lcem_lua_term;

int lcem_lua_term_tostring(lua_State *L);

/* ---- scenes (lua_scene.c) ----------------------------------------------- */

struct lcem_lua_scene;

/* The user data of an edge curve callback (lcem_curve_cb). */
typedef struct lcem_lua_curve {
    struct lcem_lua_scene *sc;
    int edge;
    int slope;
} lcem_lua_curve;

/* What the binding remembers of an edge: the Lua functions (registry
 * references owned by the scene userdata) and where they were given. */
typedef struct lcem_lua_edge {
    int kind; /* lcem_bc_kind */
    int gamma_ref, slope_ref;
    char where[LCEM_LUA_WHERE_MAX];
    char name[64];
    lcem_lua_curve gamma_ctx, slope_ctx;
} lcem_lua_edge;

/* A named boundary of a mesh (lua_mesh.c): a gmsh physical group (of any
 * dimension: only curves are boundaries) or a generator's boundary loop,
 * and what the scene prescribes on it (lua_mboundary.c). */
typedef struct lcem_lua_mbnd {
    char name[128];       /* "outer", the group's name, or "" (an unnamed group) */
    int dim, tag;         /* gmsh physical group; generators: 1 and 0 */
    int ntags, *tags;     /* the net's boundary tags it covers (malloc'ed) */
    int nedges;           /* boundary edges with one of those tags */
    lcem_lua_edge rec;    /* its prescription (rec.kind LCEM_BC_FREE: none) */
    struct lcem_lua_scene *sc;
} lcem_lua_mbnd;

/* A scene userdata; uservalue 1: { [k] = lcem.params of term k (current) }. */
typedef struct lcem_lua_scene {
    lcem_scene *s;        /* NULL: empty or closed; MUST stay the first member (lua_output.c) */
    lcem_lua_host *host;
    lua_State *L;         /* the thread of the current method call */
    lcem_scene_opts opts; /* as created (cells, size, levels, pin ...) */
    lcem_lua_edge edge[4];
    int nterms;
    int curved;           /* 1 once scene:set_reference gave a curved reference */
    int record;           /* index into host->record.scenes, or -1 */
    int loop;             /* 1 on an unstructured mesh (lcem.scene{mesh = ...}) */
    char mesh_source[256]; /* what made it (lcem_lua_mesh_read), or "" */
    double centre[2];     /* the sheet's centre (m): of the rectangle, or of the mesh's bounding box */
    char where[LCEM_LUA_WHERE_MAX];
    int nmb;              /* a mesh's named boundaries (malloc'ed; freed by release) */
    lcem_lua_mbnd *mb;
} lcem_lua_scene;

/* The mesh of lcem.scene{mesh = ...} (the value at idx: a gmsh file name or
 * a generator table, lua_mesh.c), validated; *btag: the net's boundary tags
 * of its half-edges (malloc'ed: a gmsh file's curve entities, a generator's
 * boundary loops).  The mesh's named boundaries go into sc->mb: a gmsh
 * file's physical groups, a generator's "outer", "inner" (annulus),
 * "hole1", ... (polygon, in the order of `holes`).  Raises "at: lcem.scene:
 * mesh: ..." on bad input, with nothing allocated but sc->mb (sc releases
 * it); the caller destroys *mesh and frees *btag.  sc->mesh_source receives what
 * made the mesh, for the run record: "gmsh file sheet.msh", "lcem's disc
 * generator: radius = ... m, h = ... m". */
int lcem_lua_mesh_read(lua_State *L, int idx, const char *at, lcem_trimesh **mesh, int **btag, lcem_lua_scene *sc);

/* The boundary table of lcem.scene{mesh = ...} at idx ({ name = B, [tag] =
 * B }) validated and given to sc's scene (lua_mboundary.c); set_boundary on
 * such a scene (replace = 1).  Raises at `at`. */
void lcem_lua_mboundary_install(lua_State *L, lcem_lua_scene *sc, int idx, const char *owner, const char *at,
                                int replace);
void lcem_lua_mboundary_release(lua_State *L, lcem_lua_scene *sc);

/* Register the scene metatable with its methods (called once by the module). */
void lcem_lua_scene_register(lua_State *L);

/* The scene at idx (raises if closed); remembers L as the current thread. */
lcem_lua_scene *lcem_lua_check_scene(lua_State *L, int idx);

/* Push a new scene userdata in its empty state (s = NULL) and return it. */
lcem_lua_scene *lcem_lua_scene_push(lua_State *L, lcem_lua_host *host, const lcem_scene_opts *opts, const char *where);

/* Destroy the C scene and drop the edge references (idempotent). */
void lcem_lua_scene_release(lua_State *L, lcem_lua_scene *sc);

/* Bind p's field functions to L and the sheet's centre and fill the
 * callback arrays of lcem_scene_add_term / set_term_params (64 entries).
 * Returns 0 or a negative error (err filled); never raises. */
int lcem_lua_scene_bind_params(lua_State *L, lcem_lua_scene *sc, lcem_lua_params *p, lcem_field_fn *fns, void **uds,
                               lcem_error *err);

/* Make L the thread of every field function of sc's terms (the core calls
 * them again when it clones the scene for a coarse level); sc at sc_idx. */
void lcem_lua_scene_set_thread(lua_State *L, lcem_lua_scene *sc, int sc_idx);

/* Push { total, terms = {label = J}, gnorm, admissible } and fill rec (may be NULL). */
void lcem_lua_push_energy(lua_State *L, lcem_lua_scene *sc, const lcem_eval_result *res, lcem_rec_energy *rec);

/* A Lua-owned array of 3 per control point (pushed; collected with the stack). */
double *lcem_lua_grad_buffer(lua_State *L, lcem_lua_scene *sc);

/* Coarse-to-fine continuation needs every level to be a mesh: cells
 * divisible by 2^(levels-1), and a flat reference.  Raises at `at`. */
void lcem_lua_check_levels(lua_State *L, int levels, const int cells[2], int curved, const char *owner, const char *at);

/* scene:solve's options from the table at t (lua_solve.c): the core's and
 * the backend's schema, validated; pushes three values that must stay on
 * the stack while so is used (it points into them).  Raises on bad input. */
void lcem_lua_solve_options(lua_State *L, lcem_lua_scene *sc, int t, lcem_solve_opts *so, char stage[128],
                            const char *at);

/* ---- boundary (lua_boundary.c) ------------------------------------------ */

/* A validated boundary entry before it is installed. */
typedef struct lcem_lua_bc {
    int kind;
    int curve_idx, slope_idx; /* stack indices of the functions (0 = none) */
    char where[LCEM_LUA_WHERE_MAX];
    char name[64];
} lcem_lua_bc;

/* Validate the boundary value at idx for edge e ("free", nil or a table);
 * the curve and slope functions are pushed and stay on the stack. */
void lcem_lua_boundary_read(lua_State *L, int idx, int e, const double size[2], lcem_lua_bc *b, const char *scene_at);
/* The same for a named boundary of a mesh (owner: "boundary 'outer'"):
 * curve(X1, X2), slope(X1, X2); no 'length'. */
void lcem_lua_boundary_read_mesh(lua_State *L, int idx, const char *owner, lcem_lua_bc *b, const char *scene_at);

/* Validate the `boundary` table at idx (nil: every edge free) into bc[4];
 * pushes the functions. */
void lcem_lua_boundary_read_all(lua_State *L, int idx, const double size[2], lcem_lua_bc bc[4], const char *owner,
                                const char *at);

/* Give the scene its edges from bc (functions at their stack indices):
 * registry references, then lcem_scene_set_edge.  Raises on error. */
void lcem_lua_boundary_install(lua_State *L, lcem_lua_scene *sc, const lcem_lua_bc bc[4]);

/* Copy src's edges into dst (new references to the same functions). */
void lcem_lua_boundary_copy(lua_State *L, lcem_lua_scene *dst, const lcem_lua_scene *src, const char *owner);

/* "free", "positioned", "clamped" */
const char *lcem_lua_bc_kind_name(int kind);

/* The documentation of the `boundary` table and of a boundary descriptor. */
#define LCEM_LUA_BOUNDARY_NTABLES 2
extern const lcem_lua_table_doc lcem_lua_boundary_tables[LCEM_LUA_BOUNDARY_NTABLES];

/* "free", or "positioned 'arc' (scenario.lua:7)": edge e for the run record. */
void lcem_lua_edge_describe(const lcem_lua_edge *b, char *buf, size_t size); /* the same for any record */
void lcem_lua_boundary_describe(const lcem_lua_scene *sc, int e, char *buf, size_t size);

/* ---- solve and parameters ----------------------------------------------- */

/* (scene:solve is in lua_solve.c, lcem.parameters in lua_scenario_params.c;
 * both registered from their lcem_lua_fn_list, lua_api.h.) */

/* ---- fields (lua_sample.c) ---------------------------------------------- */

/* Push { <edge> = {Fx, Fy, Fz} } (N) for the prescribed edges of s. */
void lcem_lua_push_reactions(lua_State *L, const lcem_scene *s, const double total[LCEM_NREACTION][3]);

/* ---- module (lua_module.c) ---------------------------------------------- */

lcem_lua_host *lcem_lua_get_host(lua_State *L);

/* Add spawn, output and interrupted to the module table on top (lua_process.c). */
void lcem_lua_process_register(lua_State *L);

#endif
