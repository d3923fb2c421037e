/*
 * core/fem/loop/loop_tables.h - per-element basis tables of a Loop net at
 * the quadrature points: exactly what assembly needs (see core/tables.h for
 * the structured counterpart, whose block layout is kept).
 *
 * For element e (points q = qoff[e] .. qoff[e+1]-1, control points
 * ctrl[coff[e] .. coff[e+1]-1], K = coff[e+1] - coff[e] of them):
 *     x     = sum_k W[q][k][0] x_k        (position)
 *     f_1   = sum_k W[q][k][1] x_k        (F T_1)
 *     f_2   = sum_k W[q][k][2] x_k        (F T_2)
 *     lap x = sum_k W[q][k][3] x_k        (Laplace-Beltrami of the reference, (B.1)-(B.2))
 * with W[q] at W + woff[e] + (q - qoff[e]) K LCEM_LOOP_NBLOCK, the area
 * weight dA[q] (quadrature weight x reference area element, m^2) and the
 * reference point X[q] (its first two coordinates, m: what director fields
 * and reports take).  The raw basis (values, first and second derivatives
 * in the element coordinates xi1, xi2) is kept when asked for, at
 * N + boff[e] + (q - qoff[e]) K (dN: 2 per entry, d2N: 3 per entry).
 *
 * The reference is the limit surface of the reference control points Xref
 * (3 per net vertex).  Its metric A_ab, dual basis A^a, normal and
 * Christoffel symbols are folded into W exactly as core/tables.c does for
 * a curved reference.  The frame T_1, T_2 is global where possible: T_1 is
 * the unit projection of e_x onto the tangent plane (of e_y when e_x is
 * within 25 degrees of the normal), T_2 = N x T_1; on a planar reference in
 * z = 0 with upward normal this is (e_x, e_y) everywhere, so a director
 * given as components in the frame means the same on every element.
 *
 * Ownership: the tables own their arrays; lcem_loop_tables_free releases
 * them.  Building is deterministic (element order) and single-threaded.
 */
#ifndef LCEM_FEM_LOOP_TABLES_H
#define LCEM_FEM_LOOP_TABLES_H

#include "lcem/common.h"
#include "fem/loop/loop.h"
#include "fem/loop/loop_quad.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LCEM_LOOP_NBLOCK 4 /* position, f_1, f_2, laplacian: the blocks of core/tables.h */

typedef struct lcem_loop_tables {
    int nelem;
    int64_t npoints;
    int64_t *qoff;   /* nelem + 1 */
    int64_t *coff;   /* nelem + 1 */
    int *ctrl;       /* coff[nelem] net vertices */
    int64_t *woff;   /* nelem: offset of the element's W */
    double *W;
    double *dA;      /* npoints */
    double *X;       /* 2 npoints */
    double *xi;      /* 2 npoints: element coordinates of each point */
    int64_t *boff;   /* nelem, or NULL: raw basis offsets */
    double *N, *dN, *d2N;
    double area;     /* total reference area (m^2), summed in element order */
} lcem_loop_tables;

int lcem_loop_tables_build(lcem_loop_tables *t, const lcem_loop_net *net, const double *Xref,
                           const lcem_loop_quad_opts *q, int keep_basis, lcem_error *err);
void lcem_loop_tables_free(lcem_loop_tables *t);

/* The kinematic block weights of one point: K basis functions (N, dN and
 * d2N in element coordinates), reference control points P (K x 3) ->
 * W (K x 4), the area element J = |A_1 x A_2| and the reference point.
 * e names the element in errors (a degenerate reference). */
int lcem_loop_weights(int K, const double *N, const double *dN, const double *d2N, const double *P, double *W,
                      double *J, double Xp[3], int e, lcem_error *err);

#ifdef __cplusplus
}
#endif
#endif
