/* tests/inputs/plugins/dup_b.c - one of two files (lcem_energy_dupa.so,
 * lcem_energy_dupb.so) that both declare the energy term 'dup': a lookup of
 * 'dup' in their directory must fail naming both files. */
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
    (void)err;
    for (size_t q = 0; q < in->n; q++) out->w[q] = 0.0;
    return 0;
}

static const lcem_energy_ops ops = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "dup",
                                    "duplicate b", 0, 0, LCEM_IN_CBAR, 0, create, destroy, eval, 0, 0, 0};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_ENERGY, LCEM_ENERGY_ABI_VERSION, &ops)
