/* tests/inputs/plugins/short_ops.c - an energy descriptor whose struct_size
 * is too small to hold the required ops: must be refused naming the sizes.
 * Built as lcem_energy_shortops.so. */
#include <lcem/energy.h>
#include <lcem/plugin.h>

#include <stddef.h>

static const lcem_energy_ops ops = {LCEM_ENERGY_ABI_VERSION, (uint32_t)offsetof(lcem_energy_ops, create),
                                    "shortops", "too short", 0, 0, LCEM_IN_CBAR, 0, 0, 0, 0, 0, 0, 0};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_ENERGY, LCEM_ENERGY_ABI_VERSION, &ops)
