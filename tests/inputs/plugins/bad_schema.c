/* tests/inputs/plugins/bad_schema.c - an energy plugin whose schema is not
 * sane (default outside its range, a key declared twice is tested by the
 * unit test directly): must be refused.  Built as lcem_energy_badschema.so. */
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

static const lcem_param_spec params[] = {
    {.key = "mu", .type = LCEM_PARAM_REAL, .unit = "N/m", .def = -1.0, .min = 0.0, .max = 10.0,
     .doc = "default outside [0, 10]"},
};

static const lcem_energy_ops ops = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "badschema",
                                    "bad schema", params, 1, LCEM_IN_CBAR, 0, create, destroy, eval, 0, 0, 0};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_ENERGY, LCEM_ENERGY_ABI_VERSION, &ops)
