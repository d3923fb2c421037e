/*
 * core/fem/loop/loop_bc.h - positioned and clamped boundary edges of a Loop
 * net as fixed and dependent control points (the rows of core/constraints.h:
 * every constrained coordinate is x_k = c_k or x_k = c_k + s_k x_m with x_m
 * free), and the trace and slope of the limit surface on boundary edges.
 *
 * Free edges need nothing: their ghosts are unknowns (natural boundary
 * condition).  The edges of a prescribed boundary tag get, with the curve
 * gamma(X) and slope sigma(X) given as functions of the reference boundary
 * point X (and of the reference's inward unit conormal nu there):
 *
 *   positioned - the boundary vertices of those edges are fixed, and each
 *     ghost reflecting such an edge (g = a + b - c) is tied to its partner c
 *     inside: x_g = 2 d_g - x_c.  Where the boundary vertices have at most 3
 *     triangles (the ghost layer is then regular, loop.h) the partner's trace
 *     on the edge equals the ghost's (the three-direction box spline's
 *     M(x, 1) = M(1 - x, 1)), so the edge curve depends on the fixed values
 *     and d only, exactly as on the structured mesh.  Corner ghosts of the
 *     fixed vertices are fixed.  The values are the L2 best fit of the trace
 *     to gamma (Gauss points on every edge, arc-length weights).
 *   clamped - the boundary vertices, the ghosts and the first interior ring
 *     (the physical vertices next to the boundary vertices) are fixed, fitted
 *     jointly to gamma and to the slope dx/dnu = sigma (the slope term
 *     weighted by the squared edge length).
 *
 *     At a boundary vertex with k != 3 triangles (a corner, or an irregular
 *     mesh) no tie can cancel the interior points' weights on the trace (as
 *     at the corners of the structured rectangle): by default those interior
 *     neighbours and the edges' ghosts there are fixed too, so the curve is
 *     exact everywhere, at the price of holding the slope at those vertices;
 *     ties_only = 1 keeps the slope free and accepts a curve that moves with
 *     the free points there (docs/loop.md measures both).  Except at a
 *     corner of the three-direction lattice where a positioned edge meets
 *     a free one (the rectangle's corners): there the structured mesh's
 *     rule (bc/constraints.c) applies - the edge line continued one point
 *     beyond the corner (the ghost at 2 v - p) is fixed and the corner
 *     ghosts are tied to their mirrors across it, so the curve is exact
 *     and the slope free.
 *
 * Where free control points keep a weight on the trace or the slope (the
 * junction with a free edge, ties_only), `leakage` reports the largest sum
 * of |weights| of free points over the samples and the fit uses their
 * current values.  The least-squares system is solved by a profile
 * Cholesky factorisation with a small Tikhonov shift towards a prior
 * (directions the trace cannot see stay there) followed by
 * iterated-Tikhonov steps.  The prior is the target's curve taken as a map
 * of the reference, at the reference position of every constrained point
 * (the mean of both ends for a tie's d): the constraints then do not
 * depend on x, and an affine map is reproduced exactly.
 *
 * Ownership: lcem_loop_bc_build allocates the arrays of *bc;
 * lcem_loop_bc_free releases them.  Thread-safe, no global state.
 */
#ifndef LCEM_FEM_LOOP_BC_H
#define LCEM_FEM_LOOP_BC_H

#include "lcem/common.h"
#include "fem/loop/loop.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The same codes as core/constraints.h's LCEM_DOF_*. */
enum { LCEM_LOOP_DOF_FREE = 0, LCEM_LOOP_DOF_FIXED = 1, LCEM_LOOP_DOF_DEPENDENT = 2 };
enum { LCEM_LOOP_EDGE_FREE = 0, LCEM_LOOP_EDGE_POSITIONED = 1, LCEM_LOOP_EDGE_CLAMPED = 2 };

/* Prescription at the reference boundary point X with the reference's
 * inward unit conormal nu there: the point x and (clamped) the derivative
 * dxdnu of the deformation along nu.  Returns 0 or a negative error. */
typedef int (*lcem_loop_bc_target)(void *ud, int tag, const double X[3], const double nu[3], double x[3],
                                   double dxdnu[3], lcem_error *err);

typedef struct lcem_loop_bc_spec {
    int ntags;
    const int *tags;            /* boundary tags (net->btag values) that are prescribed */
    const int *kind;            /* LCEM_LOOP_EDGE_* of each */
    lcem_loop_bc_target target; /* the curve and slope */
    void *ud;
    int nsamples;               /* Gauss points per edge, 1..8; 0 = 6 */
    int ties_only;              /* positioned edges: 0 (default) fixes, at a boundary vertex
                                   whose number of triangles is not 3, its edges' ghosts and
                                   its interior neighbours (the curve is then exact, but the
                                   slope is held there); 1 keeps the ghost ties there (the
                                   slope stays free, the curve keeps a `leakage`) */
} lcem_loop_bc_spec;

typedef struct lcem_loop_bc {
    int nv;             /* net vertices */
    signed char *kind;  /* nv: LCEM_LOOP_DOF_* (one per vertex: its three coordinates alike) */
    int *master;        /* nv: dependent: the free vertex x_v depends on; else -1 */
    double *s;          /* nv: x_v = c_v + s_v x_master (fixed: s = 0) */
    double *c;          /* 3 nv */
    int *tag;           /* nv: the boundary tag that constrains the vertex, -1 if free */
    double leakage;     /* max over samples of the sum of |weights| of free points on the trace
                           (and, clamped, h times those on the slope) */
    double residual;    /* rms misfit of the trace (m) over the samples at the fit */
    int nunknowns;      /* size of the least-squares problem */
} lcem_loop_bc;

/* Build the constraints of the prescribed tags for the net with reference
 * control points Xref and current control points x (the values of free
 * points that weigh on a trace; the prior comes from the target, which is
 * also called at the reference positions of the constrained control
 * points, off the boundary); both 3 per net vertex.  Errors: a
 * tag that no boundary edge has, a tag prescribed twice, a failing target
 * (its message is kept). */
int lcem_loop_bc_build(const lcem_loop_net *net, const double *Xref, const double *x, const lcem_loop_bc_spec *spec,
                       lcem_loop_bc *bc, lcem_error *err);
void lcem_loop_bc_free(lcem_loop_bc *bc);

/* Set the constrained coordinates of x (dependent ones from their masters). */
void lcem_loop_bc_apply(const lcem_loop_bc *bc, double *x);

/* The basis on the boundary half-edge 3e+i at fraction t from its start
 * (the control points are net->patch[e].ctrl): values N and derivatives
 * Dn along the reference's inward unit conormal nu, the reference point X
 * and its speed |dX/dt| (the arc-length weight). */
typedef struct lcem_loop_edgept {
    int K;
    double N[LCEM_LOOP_MAXCTRL], Dn[LCEM_LOOP_MAXCTRL];
    double X[3], nu[3], speed;
} lcem_loop_edgept;
int lcem_loop_bc_point(const lcem_loop_net *net, const double *Xref, int e, int i, double t, lcem_loop_edgept *q,
                       lcem_error *err);

/* On the boundary half-edge 3e+i at fraction t from its start: the
 * reference point X and inward unit conormal nu (from Xref), and the point
 * p and slope dx/dnu of the surface of x; any output may be NULL. */
int lcem_loop_bc_trace(const lcem_loop_net *net, const double *Xref, const double *x, int e, int i, double t,
                       double X[3], double nu[3], double p[3], double dxdnu[3], lcem_error *err);

#ifdef __cplusplus
}
#endif
#endif
