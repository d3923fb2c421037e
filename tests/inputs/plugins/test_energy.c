/*
 * tests/inputs/plugins/test_energy.c - a small, valid energy plugin used by
 * the loader and Lua-validation tests: w = mu_t/2 (tr Cbar - 2) - p n0.Cbar n0
 * with one parameter of every schema type.  Built as lcem_energy_testterm.so.
 */
#include <lcem/energy.h>
#include <lcem/plugin.h>

#include <math.h>
#include <stdlib.h>

typedef struct state {
    double mu, p;
    double n0[2]; /* the constant value, used when the host passes no per-point field */
} state;

static const lcem_param_spec params[] = {
    {.key = "mu_t", .type = LCEM_PARAM_REAL, .unit = "N/m", .def = 1.0, .min = 0.0, .max = INFINITY,
     .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_STRESS, .doc = "stiffness (> 0)"},
    {.key = "p", .type = LCEM_PARAM_REAL, .unit = "N/m", .def = 0.0, .min = -1.0, .max = 1.0,
     .doc = "weight of the n0 stretch, in [-1, 1]"},
    {.key = "count", .type = LCEM_PARAM_INT, .unit = "1", .def = 3, .min = 1, .max = 10,
     .doc = "an integer in 1..10 (unused)"},
    {.key = "flag", .type = LCEM_PARAM_BOOL, .unit = "1", .def = 0, .doc = "a boolean (unused)"},
    {.key = "mode", .type = LCEM_PARAM_ENUM, .unit = "1", .def = 1, .choices = "isotropic|nematic",
     .doc = "a choice (unused)"},
    {.key = "n0", .type = LCEM_PARAM_FIELD2, .unit = "1", .def_vec = {0.0, 1.0},
     .flags = LCEM_PARAM_UNIT_VEC, .doc = "a unit vector field"},
};

static int create(void **st, const lcem_param_value *v, lcem_error *err)
{
    state *s = malloc(sizeof *s);
    if (!s) return lcem_error_set(err, LCEM_ERR_NOMEM, "testterm: out of memory");
    s->mu = v[0].r;
    s->p = v[1].r;
    s->n0[0] = v[5].v[0];
    s->n0[1] = v[5].v[1];
    *st = s;
    return 0;
}

static void destroy(void *st) { free(st); }

static int eval(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)err;
    const state *s = st;
    for (size_t q = 0; q < in->n; q++) {
        const double *c = in->u + q * (size_t)in->nin;
        const double *n = in->field ? in->field + q * (size_t)in->nfield : s->n0;
        double ncn = n[0] * n[0] * c[0] + n[1] * n[1] * c[1] + 2 * n[0] * n[1] * c[2];
        out->w[q] = 0.5 * s->mu * (c[0] + c[1] - 2.0) - s->p * ncn;
        if (out->dw) {
            double *d = out->dw + q * (size_t)in->nin;
            d[0] = 0.5 * s->mu - s->p * n[0] * n[0];
            d[1] = 0.5 * s->mu - s->p * n[1] * n[1];
            d[2] = -2.0 * s->p * n[0] * n[1];
        }
        if (out->d2w)
            for (int k = 0; k < 9; k++) out->d2w[q * 9 + (size_t)k] = 0.0;
    }
    return 0;
}

static const lcem_energy_ops ops = {
    .abi_version = LCEM_ENERGY_ABI_VERSION,
    .struct_size = sizeof(lcem_energy_ops),
    .name = "testterm",
    .summary = "test energy: mu_t/2 (tr Cbar - 2) - p n0.Cbar n0",
    .params = params,
    .n_params = sizeof params / sizeof params[0],
    .inputs = LCEM_IN_CBAR,
    .caps = LCEM_ENERGY_HESSIAN,
    .create = create,
    .destroy = destroy,
    .eval = eval,
};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_ENERGY, LCEM_ENERGY_ABI_VERSION, &ops)
