/*
 * lcem/tensor2.h - small symmetric 2x2 tensor helpers, header-only so that
 * the core's kinematics and any plugin use the same robust formulas.
 *
 * A symmetric 2x2 tensor is stored as (c11, c22, c12), matching the packed
 * LCEM_IN_CBAR input.
 */
#ifndef LCEM_TENSOR2_H
#define LCEM_TENSOR2_H

#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Eigen-decomposition of [[c11, c12], [c12, c22]]: l1 >= l2 and the unit
 * eigenvector (e1x, e1y) of l1.  Stable at l1 = l2 (returns e1 = (1, 0)
 * there, a valid eigenvector), accurate for the small eigenvalue of a
 * nearly singular tensor (l2 = det / l1 instead of the difference). */
static inline void lcem_sym2_eig(const double c[3], double *l1, double *l2, double e1[2])
{
    double m = 0.5 * (c[0] + c[1]);
    double d = 0.5 * (c[0] - c[1]);
    double r = hypot(d, c[2]);
    double a = m + r, b = m - r;
    double det = c[0] * c[1] - c[2] * c[2];
    if (m > 0 && a > 0 && fabs(b) < 0.5 * a) b = det / a;
    double th = 0.5 * atan2(c[2], d);
    *l1 = a;
    *l2 = b;
    e1[0] = cos(th);
    e1[1] = sin(th);
}

static inline double lcem_sym2_det(const double c[3]) { return c[0] * c[1] - c[2] * c[2]; }
static inline double lcem_sym2_tr(const double c[3]) { return c[0] + c[1]; }

/* n . C n for a 2-vector n. */
static inline double lcem_sym2_quad(const double c[3], const double n[2])
{
    return c[0] * n[0] * n[0] + 2.0 * c[2] * n[0] * n[1] + c[1] * n[1] * n[1];
}

#ifdef __cplusplus
}
#endif
#endif
