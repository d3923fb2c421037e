/*
 * tests/outoftree/anchor.c - an energy term written by a "user": compiled
 * alone against the INSTALLED headers (pkg-config lcem), loaded by name from
 * a scenario.  w = k x3^2 per reference area: pulls the sheet to its plane.
 */
#include <lcem/energy.h>
#include <lcem/plugin.h>
#include <math.h>
#include <stdlib.h>

static const lcem_param_spec params[] = {
    {.key = "k", .type = LCEM_PARAM_REAL, .unit = "N/m^3", .def = 1.0, .min = 0.0, .max = 1e12,
     .doc = "anchoring stiffness"},
};

typedef struct state {
    double k;
} state;

static int create(void **st, const lcem_param_value *v, lcem_error *err)
{
    state *s = malloc(sizeof *s);
    if (!s) return lcem_error_set(err, LCEM_ERR_NOMEM, "anchor: out of memory");
    s->k = v[0].r;
    *st = s;
    return 0;
}

static void destroy(void *st) { free(st); }

static int eval(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    const state *s = st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *x = in->u + q * in->nin;
        out->w[q] = s->k * x[2] * x[2];
        if (out->dw) {
            out->dw[q * 3] = out->dw[q * 3 + 1] = 0;
            out->dw[q * 3 + 2] = 2 * s->k * x[2];
        }
        if (out->d2w) {
            for (int i = 0; i < 9; i++) out->d2w[q * 9 + i] = 0;
            out->d2w[q * 9 + 8] = 2 * s->k;
        }
    }
    return 0;
}

static const lcem_energy_ops ops = {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), "anchor",
                                    "k x3^2 anchoring (out-of-tree test plugin)", params, 1, LCEM_IN_POS,
                                    LCEM_ENERGY_HESSIAN, create, destroy, eval, NULL, 0, NULL};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_ENERGY, LCEM_ENERGY_ABI_VERSION, &ops)
