/*
 * core/lua/lua_lcem.h - the `lcem` Lua module (scenario scripts) and the record
 * of a run that the CLI writes as its JSON summary.
 *
 * The CLI owns an lcem_lua_host (registry, --set overrides, mode flags, the
 * run record) and registers the module in a lua_State with lcem_lua_open;
 * scripts then `local lcem = require "lcem"`.  The host must outlive the
 * lua_State.  The Lua API is documented at the top of each binding file
 * (lua_binding.h lists them); in short:
 *
 *   lcem.version                        "0.1.0"
 *   lcem.term(name, {params} [, label]) -> term descriptor (validated now)
 *   lcem.scene{ size, cells, quadrature, threads, stress_scale, terms,
 *               boundary = {left, right, bottom, top}, pin, levels } -> scene
 *   lcem.parameters{ key = {default, doc, choices, min, max}, ... } -> values
 *   lcem.mkdir(dir)  lcem.spawn{argv = {...}, ...}  lcem.output(path)
 *   lcem.interrupted()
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

#include "io/record.h"
#include "lcem/common.h"
#include "lcem/param.h"
#include "plugin/plugin_loader.h"
#include "scene/scene.h"
#include "solve/check.h"
#include "solve/solve.h"

#include <lua.h>
#include <signal.h>

/* ---- the host ------------------------------------------------------------ */

typedef struct lcem_lua_host {
    lcem_registry *registry;   /* borrowed; plugins are looked up here */
    int check_mode;            /* 1: scene:solve runs lcem_scene_check instead */
    int quiet;                 /* 1: no progress events (warnings still come) */
    lcem_event_fn events;      /* what solves and the module have to say (solve.h), or
                                  NULL; the module prints nothing itself */
    void *events_ud;
    /* check mode: each term's result (the CLI prints the line), or NULL */
    void (*check_report)(void *ud, const lcem_check_result *res, int term);
    const char *const *set_keys;   /* --set key=value, n_set of each (borrowed) */
    const char *const *set_values;
    size_t n_set;
    lcem_run_record record;    /* filled by the module; freed by the owner */
    const char *checkpoint;    /* --checkpoint FILE (with --checkpoint-every) or NULL */
    double checkpoint_every;   /* s; 0 = no checkpoints */
    const char *restart;       /* --restart FILE: the stage it names starts from it */
    int restarted;             /* set once the restart file has been used */
    int n_check_bad;           /* check mode: sum over all checks */
    /* Signal interplay (the CLI's handler of SIGINT, SIGTERM, SIGHUP): the
     * scene inside a long call (a solve, a stability analysis), the pid of a
     * running lcem.spawn child, whether a signal arrived and which. */
    lcem_scene *volatile running;
    volatile sig_atomic_t child;
    volatile sig_atomic_t interrupted;
    volatile sig_atomic_t signal_number;
} lcem_lua_host;

/* "interrupted by SIGTERM" (the signal that arrived; SIGINT if none). */
const char *lcem_lua_interrupt_text(const lcem_lua_host *h);

/* After an interruption nothing long starts again: a solve, a stability
 * analysis, a check or a child process raises the interruption at `at`
 * ("file:line"), even if the scenario caught the first one in a pcall; the
 * run ends as interrupted whatever the scenario does (writes are allowed:
 * they save what there is). */
void lcem_lua_check_interrupt(lua_State *L, const lcem_lua_host *h, const char *what, const char *at);

/* Register `lcem` in package.preload and prepend the share directories to
 * package.path so that `require "lcem.geometry"` finds share/lcem/: the
 * source tree's LCEM_SOURCE_SHARE_DIR when running from the build tree
 * (LCEM_BUILD_ROOT, via /proc/self/exe), then LCEM_INSTALL_SHARE_DIR.
 * Requires the standard libraries to be open. */
void lcem_lua_open(lua_State *L, lcem_lua_host *host);


#endif
