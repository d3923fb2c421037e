/*
 * core/lua/lua_lcem.h - the `lcem` Lua module (scenario scripts) and the record
 * of a run that the CLI writes as its JSON summary.
 *
 * The CLI owns an lcem_lua_host (registry, --set overrides, mode flags, the
 * run record) and registers the module in a lua_State with lcem_lua_open;
 * scripts then `local lcem = require "lcem"`.  The host must outlive the
 * lua_State.  The Lua API is documented at the top of lua_lcem.c; in short:
 *
 *   lcem.version                        "0.1.0"
 *   lcem.term(name, {params} [, label]) -> term descriptor (validated now)
 *   lcem.scene{ size, cells, quadrature, threads, stress_scale, terms,
 *               boundary = {left, right, bottom, top}, pin, levels } -> scene
 *   lcem.parameters{ key = {default, doc, choices, min, max}, ... } -> values
 *   scene:set_configuration(fn|nil)  scene:apply_constraints()
 *   scene:evaluate()  scene:solve{...}  scene:set_term(t, {params})
 *   scene:enable_term(t, on)  scene:set_boundary{...}  scene:info()
 *   scene:close()
 *
 * Errors in user input are Lua errors "file:line: what, key, value".  No C
 * resource is live when one is raised: every C object (a scene, validated
 * parameter arrays, gradient buffers) is owned by a userdata with __gc.
 */
#ifndef LCEM_LUA_LCEM_H
#define LCEM_LUA_LCEM_H

#include "lcem/common.h"
#include "lcem/param.h"
#include "plugin/plugin_loader.h"
#include "scene/scene.h"

#include <lua.h>
#include <signal.h>
#include <stdio.h>

/* ---- the run record (what --json writes; see docs/json.md) -------------- */

typedef struct lcem_rec_param {
    char key[64];
    char type;           /* 'n' number, 'i' integer, 'b' boolean, 's' string */
    double num;
    long long integer;   /* also the boolean (0/1) */
    char str[256];
    int overridden;      /* 1 if set by --set */
    char doc[256];
} lcem_rec_param;

typedef struct lcem_rec_energy {
    int nterms;
    char label[LCEM_MAX_TERMS][64];
    double term[LCEM_MAX_TERMS]; /* J */
    int enabled[LCEM_MAX_TERMS];
    double total;                /* J */
    double gnorm;
    int admissible;
} lcem_rec_energy;

typedef struct lcem_rec_scene {
    double size[2];
    int cells[2];
    int quad_degree, threads;
    double stress_scale;
    long long nodes, dofs, elements;
    int nterms;
    char term_label[LCEM_MAX_TERMS][64];
    char term_plugin[LCEM_MAX_TERMS][64];
    char boundary[4][400]; /* "free", "positioned 'arc' (scenario.lua:7)", ... */
    int bc_kind[4];        /* lcem_bc_kind, lcem_edge order */
    int pin;
} lcem_rec_scene;

/* One mesh level of a coarse-to-fine solve (scene:solve{levels = N}). */
typedef struct lcem_rec_level {
    int cells[2];
    char status[32];         /* lcem_lua_status_key, or "skipped" (no time left) */
    long iterations, evaluations, hessians;
    double gtol;             /* the level's stopping rule (relative gradient norm) */
    double wall_time;        /* s, this level's solve */
    double energy;           /* J, total at the level's final point */
} lcem_rec_level;

#define LCEM_MAX_LEVELS 8

typedef struct lcem_rec_solve {
    int scene;               /* index into lcem_run_record.scenes */
    char stage[128];
    char backend[64];
    const lcem_param_spec *opt_spec; /* plugin-owned, static */
    size_t n_opts;
    lcem_param_value opts[32];       /* first n_opts (schema order); ENUM names in opt_enum */
    char opt_enum[32][64];
    double gtol, ftol, max_time;
    long max_iter, max_evals;
    char history[256];
    char status[32];         /* The machine-readable status key of the JSON summary and of Lua results:
 * "converged-gradient", ..., "interrupted", "failed", "checked" */
    int code;                /* lcem_solver_status or the lcem error code */
    long iterations, evaluations, hessians; /* of the final (finest) level */
    double wall_time;        /* s, all levels and the transfers between them */
    int n_levels;            /* mesh levels, coarsest first (1 = no continuation) */
    lcem_rec_level level[LCEM_MAX_LEVELS];
    long total_iterations, total_evaluations, total_hessians; /* over all levels */
    lcem_rec_energy energy;
    int check_bad;           /* check mode: failed comparisons */
    double reaction[4][3];   /* total force of each edge on the sheet (N), lcem_edge order */
    int have_reaction;
    int n_stability;         /* eigenvalues recorded by scene:stability after this solve */
    double stability[20];    /* smallest eigenvalues of the constrained Hessian (N/m^3) */
    int stability_definite;  /* 1 if the Hessian factored: a strict local minimum */
    char message[LCEM_ERROR_MSG_MAX];
} lcem_rec_solve;

typedef struct lcem_run_record {
    lcem_rec_param *params;
    size_t n_params;
    int have_params;         /* lcem.parameters was called */
    lcem_rec_scene *scenes;
    size_t n_scenes;
    lcem_rec_solve *solves;
    size_t n_solves;
} lcem_run_record;

void lcem_run_record_free(lcem_run_record *r);

/* The machine-readable status key of the JSON summary and of Lua results:
 * "converged-gradient", "converged-energy", "max-iterations",
 * "max-evaluations", "max-time", "interrupted", "failed-stalled",
 * "failed-nonfinite", "failed-linalg", "failed-backend", "running", or
 * "failed" for any other negative code. */
const char *lcem_lua_status_key(int status);

/* ---- the host ------------------------------------------------------------ */

typedef struct lcem_lua_host {
    lcem_registry *registry;   /* borrowed; plugins are looked up here */
    int check_mode;            /* 1: scene:solve runs lcem_scene_check instead */
    FILE *check_out;           /* check mode output (borrowed), e.g. stdout */
    int quiet;                 /* 1: no progress output (warnings still go to stderr) */
    const char *const *set_keys;   /* --set key=value, n_set of each (borrowed) */
    const char *const *set_values;
    size_t n_set;
    lcem_run_record record;    /* filled by the module; freed by the owner */
    const char *checkpoint;    /* --checkpoint FILE (with --checkpoint-every) or NULL */
    double checkpoint_every;   /* s; 0 = no checkpoints */
    const char *restart;       /* --restart FILE: the stage it names starts from it */
    int restarted;             /* set once the restart file has been used */
    int n_check_bad;           /* check mode: sum over all checks */
    /* Signal interplay (main.c's SIGINT handler): the scene inside
     * lcem_scene_solve, and whether SIGINT arrived. */
    lcem_scene *volatile running;
    volatile sig_atomic_t interrupted;
} lcem_lua_host;

/* Register `lcem` in package.preload and prepend the share directories to
 * package.path so that `require "lcem.geometry"` finds share/lcem/: the
 * source tree's LCEM_SOURCE_SHARE_DIR when running from the build tree
 * (LCEM_BUILD_ROOT, via /proc/self/exe), then LCEM_INSTALL_SHARE_DIR.
 * Requires the standard libraries to be open. */
void lcem_lua_open(lua_State *L, lcem_lua_host *host);

/* The message used for the Lua error raised after an interrupted solve. */
#define LCEM_LUA_INTERRUPTED_MSG "interrupted by SIGINT"

#endif
