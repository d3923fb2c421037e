/*
 * plugins/energy/secondgrad/secondgrad.c - the full second-gradient
 * regulariser of (19)-(20), cbar_t int |grad grad x|^2 dA:
 *
 *   w = cbar_t (|x_11|^2 + 2 |x_12|^2 + |x_22|^2),  cbar_t = mu_t ell^2
 *   unless given directly,
 *
 * with x_ab the second derivatives of the mid-surface map in the reference
 * frame (LCEM_IN_D2X, 1/m), so w is in J/m^2.  It is the c |grad Fbar|^2 of
 * (20) for a flat reference (grad Fbar = grad grad x there); the 2 |grad a3|^2
 * of (20) has no counterpart, because a3 is eliminated pointwise by (22).
 * The paper's (21) replaces the whole term by cbar |Div Fbar|^2 = cbar
 * |Delta x|^2 (the `laplacian` term).  On a flat reference the two differ by
 * 2 cbar_t (|x_12|^2 - x_11 . x_22), a null Lagrangian: its integral is a
 * boundary term, so both have the same minimisers when x is prescribed with
 * its slope on the whole boundary, and differ where an edge is free (there
 * |Delta x|^2 vanishes on every harmonic map, |grad grad x|^2 only on affine
 * ones).  On a curved reference x_ab is the covariant Hessian of x on the
 * reference surface (lcem/energy.h).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lcem/energy.h"
#include "lcem/plugin.h"

enum { P_MU_T, P_ELL, P_CBAR_T };

static const char term[] = "secondgrad";

typedef struct secondgrad_state {
    double cbar_t; /* N m */
} secondgrad_state;

static int secondgrad_create(void **state, const lcem_param_value *v, lcem_error *err)
{
    const double mu_t = v[P_MU_T].r, ell = v[P_ELL].r, cbar = v[P_CBAR_T].r;
    *state = NULL;
    if (!(mu_t > 0.0) || !isfinite(mu_t))
        return lcem_error_set(err, LCEM_ERR_INVALID, "%s: mu_t = %g must be > 0", term, mu_t);
    if (!(ell >= 0.0) || !isfinite(ell))
        return lcem_error_set(err, LCEM_ERR_INVALID, "%s: ell = %g must be >= 0", term, ell);
    if (!(cbar >= 0.0) || !isfinite(cbar))
        return lcem_error_set(err, LCEM_ERR_INVALID, "%s: cbar_t = %g must be >= 0", term, cbar);
    const double c = cbar > 0.0 ? cbar : mu_t * ell * ell;
    if (!isfinite(c))
        return lcem_error_set(err, LCEM_ERR_INVALID, "%s: cbar_t = mu_t ell^2 = %g overflows", term, c);
    secondgrad_state *s = malloc(sizeof *s);
    if (!s) return lcem_error_set(err, LCEM_ERR_NOMEM, "%s: out of memory for the state", term);
    s->cbar_t = c;
    *state = s;
    return 0;
}

static void secondgrad_destroy(void *state) { free(state); }

/* Weights of the three packed 3-vectors: x_12 stands for x_12 and x_21. */
static const double weight[3] = {1.0, 2.0, 1.0};

static int secondgrad_eval(const void *state, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    const secondgrad_state *s = state;
    if (in->nin != 9)
        return lcem_error_set(err, LCEM_ERR_INVALID, "%s: nin = %d, expected 9 (D2X)", term, in->nin);
    for (size_t q = 0; q < in->n; q++) {
        const double *D = in->u + 9 * q;
        double *dw = out->dw ? out->dw + 9 * q : NULL;
        double *d2w = out->d2w ? out->d2w + 81 * q : NULL;
        double w = 0.0;
        for (int i = 0; i < 9; i++) w += weight[i / 3] * D[i] * D[i];
        w *= s->cbar_t;
        if (!isfinite(w)) {
            out->w[q] = INFINITY;
            if (dw) memset(dw, 0, 9 * sizeof *dw);
            if (d2w) memset(d2w, 0, 81 * sizeof *d2w);
            continue;
        }
        out->w[q] = w;
        if (dw)
            for (int i = 0; i < 9; i++) dw[i] = 2.0 * s->cbar_t * weight[i / 3] * D[i];
        if (d2w)
            for (int i = 0; i < 81; i++) d2w[i] = (i % 10 == 0) ? 2.0 * s->cbar_t * weight[i / 30] : 0.0;
    }
    return 0;
}

static const lcem_param_spec params[] = {
    [P_MU_T] = {.key = "mu_t", .type = LCEM_PARAM_REAL, .unit = "N/m", .def = 7.937, .min = 0.0,
                .max = INFINITY, .flags = LCEM_PARAM_MIN_OPEN | LCEM_PARAM_STRESS,
                .doc = "Shear modulus times thickness, mu t; cbar_t = mu_t ell^2."},
    [P_ELL] = {.key = "ell", .type = LCEM_PARAM_REAL, .unit = "m", .def = 0.2806e-3, .min = 0.0,
               .max = INFINITY,
               .doc = "Nematic penetration depth sqrt(c/mu); sets cbar_t = mu_t ell^2."},
    [P_CBAR_T] = {.key = "cbar_t", .type = LCEM_PARAM_REAL, .unit = "N m", .def = 0.0, .min = 0.0,
                  .max = INFINITY,
                  .doc = "The coefficient of |grad grad x|^2 itself; 0 = use mu_t ell^2, > 0 "
                         "overrides mu_t and ell."},
};

static const lcem_energy_ops ops = {
    .abi_version = LCEM_ENERGY_ABI_VERSION,
    .struct_size = sizeof(lcem_energy_ops),
    .name = "secondgrad",
    .summary = "Full second-gradient regulariser cbar_t |grad grad x|^2 of (19)-(20).",
    .params = params,
    .n_params = sizeof params / sizeof params[0],
    .inputs = LCEM_IN_D2X,
    .caps = LCEM_ENERGY_HESSIAN,
    .create = secondgrad_create,
    .destroy = secondgrad_destroy,
    .eval = secondgrad_eval,
    .fields = NULL,
    .n_fields = 0,
    .eval_fields = NULL,
};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_ENERGY, LCEM_ENERGY_ABI_VERSION, &ops)
