/*
 * core/plugin/plugin_loader.h - loading energy-term and backend plugins, and the
 * registry that finds them by name.
 *
 * Loading (lcem_plugin_open): a plugin file is dlopened with
 * RTLD_NOW | RTLD_LOCAL, its entry symbol "lcem_plugin_entry" is called and
 * everything it returns is checked before the host uses any of it:
 *   - lcem_plugin_info: abi_version == LCEM_PLUGIN_ABI_VERSION and
 *     struct_size >= sizeof(lcem_plugin_info);
 *   - kind == the expected kind, kind_abi == LCEM_ENERGY_ABI_VERSION or
 *     LCEM_SOLVER_ABI_VERSION;
 *   - ops: abi_version equal to kind_abi and struct_size >= the minimum this
 *     host needs (everything up to and including the last required op);
 *   - name non-empty and made of [A-Za-z0-9_-]; required ops non-NULL;
 *   - the parameter schema (lcem_schema_check).
 * Every refusal is an LCEM_ERR_PLUGIN naming the file and, where versions
 * are involved, both versions, e.g.
 *   "plugin /x/lcem_energy_foo.so: energy ABI 2, this lcem speaks 1".
 * Plugins are never dlclosed: their static strings and ops stay valid for
 * the lifetime of the process.
 *
 * The ops a host receives are a host-owned copy, zero-filled past the
 * plugin's struct_size, so that an older plugin with a shorter descriptor
 * reads as "optional op absent" instead of the host reading past its end.
 *
 * Registry (lcem_registry): no global state; the CLI creates one.  Search
 * order, first to last:
 *   1. the directories of LCEM_PLUGIN_PATH (colon-separated), in order;
 *   2. the build tree's plugin directory LCEM_BUILD_PLUGIN_DIR (compile-time
 *      macro), used only when the running executable (/proc/self/exe) lies
 *      inside the build tree LCEM_BUILD_ROOT;
 *   3. the install directory LCEM_INSTALL_PLUGIN_DIR (compile-time macro).
 * Duplicate directories (same real path) are searched once.  Files are
 * named lcem_energy_<name>.so and lcem_solver_<name>.so; a plugin's name is
 * the one its descriptor declares (the file name only finds candidates).
 * An earlier directory SHADOWS a later one: a plugin found in LCEM_PLUGIN_PATH
 * replaces a built-in one of the same name (this is how a user overrides a
 * term).  Two files of the same directory declaring the same name are an
 * error on lookup.  A file that fails to load is remembered with its error:
 * looking up the name of its file stem reports that error (e.g. a wrong ABI)
 * instead of "not found".
 */
#ifndef LCEM_PLUGIN_LOADER_H
#define LCEM_PLUGIN_LOADER_H

#include "lcem/common.h"
#include "lcem/energy.h"
#include "lcem/param.h"
#include "lcem/plugin.h"
#include "lcem/solver.h"
#include "param/schema.h" /* lcem_schema_check, lcem_enum_name */

/* The result of loading one plugin file. */
typedef struct lcem_plugin_handle {
    lcem_plugin_kind kind;
    const char *name;              /* the descriptor's name (plugin-owned, static) */
    const lcem_plugin_info *info;  /* plugin-owned, static */
    /* Host-owned copy of the ops, zero-filled past the plugin's struct_size
     * (exactly one of the two is used, according to kind). */
    lcem_energy_ops energy;
    lcem_solver_ops solver;
} lcem_plugin_handle;

/* Load `path` (a file name with a '/', used as given) expecting `kind`, and
 * fill *h.  Returns 0 or LCEM_ERR_PLUGIN with err naming the file. */
int lcem_plugin_open(const char *path, lcem_plugin_kind kind, lcem_plugin_handle *h,
                     lcem_error *err);

/* "energy term" / "backend" (for messages). */
const char *lcem_plugin_kind_noun(lcem_plugin_kind kind);

/* 1 if the running executable (/proc/self/exe) lies inside the build tree
 * LCEM_BUILD_ROOT (compile-time macro; 0 when the macro is not defined).
 * Used to decide whether build-tree plugin and share directories apply. */
int lcem_running_in_build_tree(void);

/* ---- registry ----------------------------------------------------------- */

typedef struct lcem_registry lcem_registry;

/* How the registry builds its search path.  Strings are copied. */
typedef struct lcem_registry_opts {
    const char *plugin_path; /* colon-separated directories searched first;
                                NULL = the environment's LCEM_PLUGIN_PATH */
    int use_env;             /* 1: read LCEM_PLUGIN_PATH when plugin_path is NULL */
    int use_builtin;         /* 1: then the build tree (if run from it) and
                                the install directory */
} lcem_registry_opts;

#define LCEM_REGISTRY_OPTS_DEFAULT {NULL, 1, 1}

/* One plugin file found on the search path. */
typedef struct lcem_registry_item {
    lcem_plugin_kind kind;    /* from the file name */
    const char *path;         /* registry-owned */
    const char *stem;         /* <name> part of the file name, registry-owned */
    int level;                /* index of its directory in the search path */
    int ok;                   /* 1 if it loaded and passed every check */
    const char *error;        /* why not, if !ok (registry-owned) */
    int shadowed;             /* 1 if an earlier directory has the same name */
    const lcem_plugin_handle *plugin; /* if ok (registry-owned) */
} lcem_registry_item;

/* Create a registry; directories are scanned lazily on the first lookup or
 * listing (lcem_registry_scan to do it now).  Missing directories are
 * skipped silently: they are listed as searched but hold nothing. */
int lcem_registry_create(lcem_registry **out, const lcem_registry_opts *opts, lcem_error *err);
void lcem_registry_destroy(lcem_registry **r);

/* Scan every directory of the search path and load every candidate file.
 * Load failures are recorded per item, not returned; the return value is
 * nonzero only for an allocation failure. */
int lcem_registry_scan(lcem_registry *r, lcem_error *err);

/* The search path as used (after de-duplication). */
size_t lcem_registry_dir_count(const lcem_registry *r);
const char *lcem_registry_dir(const lcem_registry *r, size_t k);

/* Every file found, in search order then by file name (scans if needed). */
size_t lcem_registry_count(lcem_registry *r);
const lcem_registry_item *lcem_registry_item_at(lcem_registry *r, size_t k);

/* Find a plugin by name.  Errors (LCEM_ERR_PLUGIN): not found ("no energy
 * term 'frozn' (searched: a, b); known: frozen, laplacian; did you mean
 * 'frozen'?"), two files of the first directory that has it declare it, or
 * the candidate file of that name failed to load (its load error).  On
 * success *out points to registry-owned storage valid until destroy. */
int lcem_registry_find(lcem_registry *r, lcem_plugin_kind kind, const char *name,
                       const lcem_plugin_handle **out, lcem_error *err);

/* Shorthands returning the ops. */
int lcem_registry_energy(lcem_registry *r, const char *name, const lcem_energy_ops **ops,
                         lcem_error *err);
int lcem_registry_solver(lcem_registry *r, const char *name, const lcem_solver_ops **ops,
                         lcem_error *err);

#endif
