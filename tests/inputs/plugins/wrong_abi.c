/* tests/inputs/plugins/wrong_abi.c - an energy plugin built for energy ABI 2
 * (this lcem speaks 1): must be refused naming the file and both versions.
 * Built as lcem_energy_wrongabi.so. */
#include <lcem/energy.h>
#include <lcem/plugin.h>

static int create(void **st, const lcem_param_value *v, lcem_error *err)
{
    (void)v;
    (void)err;
    *st = 0;
    return 0;
}
static void destroy(void *st) { (void)st; }
static int eval(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)in;
    (void)out;
    (void)err;
    return 0;
}

static const lcem_energy_ops ops = {2u, sizeof(lcem_energy_ops), "wrongabi", "built for ABI 2",
                                    0, 0, LCEM_IN_CBAR, 0, create, destroy, eval, 0, 0, 0};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_ENERGY, 2u, &ops)
