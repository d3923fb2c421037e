/*
 * core/fem/loop/loop_quad.h - quadrature on the elements of a Loop net.
 *
 * On an element whose three vertices are regular the limit surface is one
 * quartic box-spline patch: the symmetric triangle rule of
 * core/quadrature.h of degree `degree` is used as on the structured mesh.
 * Next to an extraordinary vertex the surface is piecewise polynomial on
 * infinitely many rings of sub-triangles shrinking towards the vertex, and
 * the integrands of the energy (the metric, its inverse, the Laplacian) are
 * not smooth there in the element coordinates: a single rule of any degree
 * converges slowly.  The composite rule follows the subdivision: the
 * element is split `ev_levels` times towards each extraordinary corner;
 * every sub-triangle that is a regular box-spline patch (the middle child
 * and the corner children at regular vertices of each level) gets the
 * degree-`ev_degree` rule, and so does the last corner piece (area
 * 4^-ev_levels of the element).  Points per element: nq (regular), or
 * nq_ev ((4 - s) + s (3 (L - 1) + 1)) with s extraordinary corners and
 * L = ev_levels.  docs/loop.md measures the quadrature error of this rule
 * (area and the integral of |lap x|^2 on a smooth surface) against L and
 * the degree, which is how the defaults were chosen.
 *
 * Weights w are in the element coordinates (xi1, xi2): they sum to 1/2, the
 * area of the parameter triangle.  Pure functions, no allocation.
 */
#ifndef LCEM_FEM_LOOP_QUAD_H
#define LCEM_FEM_LOOP_QUAD_H

#include "lcem/common.h"
#include "fem/loop/loop_eval.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lcem_loop_quad_opts {
    int degree;    /* rule on regular elements (1..12); default 4 */
    int ev_levels; /* subdivision levels towards an extraordinary corner (0..30); default 6 */
    int ev_degree; /* rule on the pieces of elements with an extraordinary vertex; default 6 */
} lcem_loop_quad_opts;

/* Defaults (docs/loop.md, "Quadrature"): with 6 levels the error of the
 * rule on an element at an extraordinary vertex is set by the base degree,
 * no longer by the vertex; degree 6 there keeps it below 1e-5 of the
 * element's int |lap x|^2 for valences 3..8 at 228 points per element
 * (such elements are a vanishing fraction of a mesh). */
#define LCEM_LOOP_QUAD_DEFAULTS {.degree = 4, .ev_levels = 6, .ev_degree = 6}

/* Number of points of the rule on an element whose corner i is
 * extraordinary when irregular[i] != 0; negative on bad options (err says
 * which). */
int lcem_loop_quad_count(const int irregular[3], const lcem_loop_quad_opts *o, lcem_error *err);

/* The points (xi, 2 per point) and weights (w) of that rule; cap bounds
 * the number of points.  Returns the number of points or a negative error. */
int lcem_loop_quad_points(const int irregular[3], const lcem_loop_quad_opts *o, int cap, double *xi, double *w,
                          lcem_error *err);

/* irregular[i] for the corners of a patch: valence != 6 */
void lcem_loop_quad_corners(const lcem_loop_patch *p, int irregular[3]);

#ifdef __cplusplus
}
#endif
#endif
