/*
 * lcem/plugin.h - the one entry symbol of every lcem plugin.
 *
 * A plugin is a shared object that exports
 *
 *     LCEM_EXPORT const lcem_plugin_info *lcem_plugin_entry(void);
 *
 * returning a pointer to static storage.  The host dlopens the file with
 * RTLD_NOW | RTLD_LOCAL, checks abi_version and struct_size of the info and
 * then of the ops it points to, and refuses a mismatch with a message naming
 * the file and both versions.  Plugins are never unloaded.
 *
 * A minimal energy plugin:
 *
 *     #include <lcem/energy.h>
 *     #include <lcem/plugin.h>
 *     static const lcem_energy_ops ops = { LCEM_ENERGY_ABI_VERSION,
 *         sizeof ops, "myterm", ... };
 *     LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_ENERGY, LCEM_ENERGY_ABI_VERSION, &ops)
 */
#ifndef LCEM_PLUGIN_H
#define LCEM_PLUGIN_H

#include "lcem/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LCEM_PLUGIN_ABI_VERSION 1u
#define LCEM_PLUGIN_ENTRY_SYMBOL "lcem_plugin_entry"

typedef enum lcem_plugin_kind {
    LCEM_PLUGIN_ENERGY = 1, /* ops is a const lcem_energy_ops * */
    LCEM_PLUGIN_SOLVER = 2  /* ops is a const lcem_solver_ops * */
} lcem_plugin_kind;

typedef struct lcem_plugin_info {
    uint32_t abi_version; /* LCEM_PLUGIN_ABI_VERSION */
    uint32_t struct_size; /* sizeof(lcem_plugin_info) */
    uint32_t kind;        /* lcem_plugin_kind */
    uint32_t kind_abi;    /* LCEM_ENERGY_ABI_VERSION or LCEM_SOLVER_ABI_VERSION */
    const void *ops;
} lcem_plugin_info;

typedef const lcem_plugin_info *(*lcem_plugin_entry_fn)(void);

#define LCEM_PLUGIN_DEFINE(kind_, kind_abi_, ops_)                                            \
    LCEM_EXPORT const lcem_plugin_info *lcem_plugin_entry(void);                              \
    const lcem_plugin_info *lcem_plugin_entry(void)                                           \
    {                                                                                         \
        static const lcem_plugin_info info = {LCEM_PLUGIN_ABI_VERSION, sizeof(lcem_plugin_info), \
                                              (kind_), (kind_abi_), (ops_)};                  \
        return &info;                                                                         \
    }

#ifdef __cplusplus
}
#endif
#endif
