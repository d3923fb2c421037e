/* tests/common/test_weak.h - the penalty of weak edges (bc/weakbc.h)
 * against central differences of its energy: gradient at every 7th
 * coordinate, and the Hessian's upper-triangle column there, on either
 * discretisation's pattern.  Returns 1 if both agree to 1e-6 of their
 * largest entries (and prints the figures). */
#ifndef LCEM_TEST_WEAK_H
#define LCEM_TEST_WEAK_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bc/weakbc.h"

/* x (N = 3 nnodes) is perturbed in place and restored. */
static int weak_fd_check(lcem_weak *w, int64_t N, const lcem_pattern *pat, double *x, const char *what)
{
    lcem_error err;
    double *g = calloc((size_t)N, sizeof(double)), *h = calloc((size_t)pat->nnz, sizeof(double)),
           *gp = calloc((size_t)N, sizeof(double)), *gm = calloc((size_t)N, sizeof(double));
    int ok = g && h && gp && gm && lcem_weak_eval(w, x, g, h, pat, &err) == 0;
    double gmax = 0, gerr = 0, hmax = 0, herr = 0;
    for (int64_t k = 0; ok && k < N; k += 7) {
        double d = 1e-7, xk = x[k], ep, em;
        x[k] = xk + d;
        memset(gp, 0, sizeof(double) * (size_t)N);
        lcem_weak_eval(w, x, gp, NULL, NULL, &err);
        ep = w->energy;
        x[k] = xk - d;
        memset(gm, 0, sizeof(double) * (size_t)N);
        lcem_weak_eval(w, x, gm, NULL, NULL, &err);
        em = w->energy;
        x[k] = xk;
        gmax = fmax(gmax, fabs(g[k]));
        gerr = fmax(gerr, fabs((ep - em) / (2 * d) - g[k]));
        /* column k of the Hessian: upper-triangle entries (j <= k) of column k */
        for (int q = pat->colptr[k]; q < pat->colptr[k + 1]; q++) {
            int j = pat->rowind[q];
            double fd = (gp[j] - gm[j]) / (2 * d);
            hmax = fmax(hmax, fabs(h[q]));
            herr = fmax(herr, fabs(fd - h[q]));
        }
    }
    fprintf(stderr, "%s: weak penalty gradient vs differences %.2e of %.2e, Hessian %.2e of %.2e\n", what, gerr, gmax,
            herr, hmax);
    ok = ok && gmax > 0 && hmax > 0 && gerr <= 1e-6 * gmax && herr <= 1e-6 * hmax;
    free(g);
    free(h);
    free(gp);
    free(gm);
    return ok;
}

#endif
