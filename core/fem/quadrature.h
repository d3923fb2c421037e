/*
 * core/fem/quadrature.h - symmetric quadrature rules on a triangle.
 *
 * Every rule is fully symmetric (invariant under the 6 permutations of the
 * barycentric coordinates), has all points strictly inside the triangle
 * and all weights positive, and is the rule with the fewest points known
 * to have these properties for its degree (Dunavant 1985; Xiao & Gimbutas
 * 2010; Witherden & Vincent 2015).  The tables were computed by
 * tools/gen_boxspline.py from the moment equations in 60-digit arithmetic
 * and are correctly rounded to double.
 *
 * Points per degree of exactness:
 *   degree  1  2  3  4  5  6  7  8  9 10 11 12
 *   points  1  3  6  6  7 12 15 16 19 25 28 33
 * (degree 3 is served by the degree-4 rule: no symmetric rule with positive
 * weights and interior points has fewer than 6 points.)
 */
#ifndef LCEM_QUADRATURE_H
#define LCEM_QUADRATURE_H

#include "lcem/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Highest degree of exactness available. */
#define LCEM_QUAD_MAX_DEGREE 12

/* A rule: integral over T of f ~= area(T) * sum_k w[k] f(x_k), with
 * x_k = bary[3k] A + bary[3k+1] B + bary[3k+2] C for the vertices A, B, C
 * of T.  The arrays are static, read-only and live for the whole program:
 * never free or modify them. */
typedef struct lcem_quad_rule {
    int degree;         /* degree of exactness of this rule: every polynomial
                           of degree <= degree is integrated exactly (up to
                           rounding); may exceed the degree asked for */
    int n;              /* number of points */
    const double *bary; /* n x 3 barycentric coordinates, each row sums to 1 */
    const double *w;    /* n weights, all > 0, sum = 1 */
} lcem_quad_rule;

/* The rule with the fewest points that integrates every polynomial of
 * degree <= `degree` exactly over a triangle.  Supported: 1 <= degree <=
 * LCEM_QUAD_MAX_DEGREE.  rule must not be NULL.  Returns 0 and fills
 * *rule, or LCEM_ERR_INVALID (err names the degree and the supported
 * range) and sets *rule to {0, 0, NULL, NULL}. */
int lcem_quadrature_triangle(int degree, lcem_quad_rule *rule, lcem_error *err);

#ifdef __cplusplus
}
#endif
#endif
