/*
 * tests/common/test_kernels.h - energy kernels defined in the tests (no
 * plugins), with exact Hessians: a Laplacian-like term, a nonlinear
 * membrane-like term on Cbar, and a load-like term on position and
 * gradient.  Shared by the assembly tests of both discretisations.
 */
#ifndef LCEM_TEST_KERNELS_H
#define LCEM_TEST_KERNELS_H

#include <math.h>
#include <string.h>

#include "lcem/energy.h"

static double g_cbar = 1.0;
/* w = cbar |lap x|^2 */
static inline int k_lap(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *L = in->u + q * 3;
        out->w[q] = g_cbar * (L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
        if (out->dw)
            for (int c = 0; c < 3; c++) out->dw[q * 3 + c] = 2 * g_cbar * L[c];
        if (out->d2w)
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) out->d2w[q * 9 + i * 3 + j] = i == j ? 2 * g_cbar : 0;
    }
    return 0;
}

/* A nonlinear membrane-like kernel on Cbar: w = (C11 + C22)^2/4 + 1/det - C12 C11,
 * +inf for det <= 0. */
static inline int k_mem(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *C = in->u + q * 3;
        double a = C[0], b = C[1], c = C[2], det = a * b - c * c;
        double *g = out->dw ? out->dw + q * 3 : NULL, *H = out->d2w ? out->d2w + q * 9 : NULL;
        if (!(det > 0)) {
            out->w[q] = INFINITY;
            if (g) g[0] = g[1] = g[2] = 0;
            if (H) memset(H, 0, 9 * sizeof(double));
            continue;
        }
        out->w[q] = (a + b) * (a + b) / 4 + 1 / det - c * a;
        double id2 = 1 / (det * det), id3 = id2 / det;
        double dd[3] = {b, a, -2 * c};
        if (g) {
            g[0] = (a + b) / 2 - b * id2 - c;
            g[1] = (a + b) / 2 - a * id2;
            g[2] = 2 * c * id2 - a;
        }
        if (H) {
            /* d2(1/det) = 2 dd dd^T / det^3 - d2det / det^2 */
            double d2det[9] = {0, 1, 0, 1, 0, 0, 0, 0, -2};
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) H[i * 3 + j] = 2 * dd[i] * dd[j] * id3 - d2det[i * 3 + j] * id2;
            H[0] += 0.5;
            H[1] += 0.5;
            H[3] += 0.5;
            H[4] += 0.5;
            H[2] -= 1;
            H[6] -= 1;
        }
    }
    return 0;
}

/* A load-like kernel on position and gradient: w = x3 (f1 x f2)_3 + |x|^2 |f1|^2 */
static inline int k_pos(const void *st, const lcem_qp_data *in, lcem_qp_out *out, lcem_error *err)
{
    (void)st;
    (void)err;
    for (size_t q = 0; q < in->n; q++) {
        const double *u = in->u + q * 9, *x = u, *a = u + 3, *b = u + 6;
        double n3 = a[0] * b[1] - a[1] * b[0];
        double xx = x[0] * x[0] + x[1] * x[1] + x[2] * x[2], aa = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
        out->w[q] = x[2] * n3 + xx * aa;
        if (out->dw) {
            double *g = out->dw + q * 9;
            memset(g, 0, 9 * sizeof(double));
            for (int c = 0; c < 3; c++) g[c] = 2 * x[c] * aa;
            g[2] += n3;
            for (int c = 0; c < 3; c++) g[3 + c] = 2 * a[c] * xx;
            g[3] += x[2] * b[1];
            g[4] -= x[2] * b[0];
            g[6] -= x[2] * a[1];
            g[7] += x[2] * a[0];
        }
        if (out->d2w) {
            double *H = out->d2w + q * 81;
            memset(H, 0, 81 * sizeof(double));
#define HH(i, j, v)                       \
    do {                                  \
        H[(i) * 9 + (j)] += (v);          \
        if ((i) != (j)) H[(j) * 9 + (i)] += (v); \
    } while (0)
            for (int c = 0; c < 3; c++) HH(c, c, 2 * aa);
            for (int c = 0; c < 3; c++)
                for (int d = 0; d < 3; d++) HH(c, 3 + d, 4 * x[c] * a[d]);
            for (int c = 0; c < 3; c++) HH(3 + c, 3 + c, 2 * xx);
            HH(2, 3, b[1]);
            HH(2, 4, -b[0]);
            HH(2, 6, -a[1]);
            HH(2, 7, a[0]);
            HH(3, 7, x[2]);
            HH(4, 6, -x[2]);
#undef HH
        }
    }
    return 0;
}

static int k_create(void **st, const lcem_param_value *v, lcem_error *err)
{
    (void)v;
    (void)err;
    *st = (void *)1;
    return 0;
}
static void k_destroy(void *st) { (void)st; }

#define OPS(nm, in, kern) \
    {LCEM_ENERGY_ABI_VERSION, sizeof(lcem_energy_ops), nm, "test", NULL, 0, in, LCEM_ENERGY_HESSIAN, k_create, k_destroy, kern, NULL, 0, NULL}

#endif
