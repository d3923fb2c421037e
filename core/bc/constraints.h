/*
 * core/constraints.h - boundary conditions as linear constraints A x = b on
 * the control-point coordinates, and their exact elimination.
 *
 * Every constraint row has a pivot coordinate that appears in no other row
 * and depends on at most one free coordinate:
 *     fixed:     x_k = c_k
 *     dependent: x_k = c_k + s_k x_m        (x_m free)
 * so the elimination x = x_p + Z z has at most one nonzero per row of Z,
 * the reduced gradient is Z^T g, and A x = b holds exactly for every z.
 * Ipopt receives the same rows as equality constraints; a row's multiplier
 * is the gradient at its pivot, which gives the reaction forces.
 *
 * How edges become rows (documented with measurements in docs/boundary.md):
 *   positioned - the edge line of control points is fixed and each ghost
 *     point is tied to its mirror partner inside, x_g + x_m = 2 d; on the
 *     three-direction box spline the partner's trace on the edge equals the
 *     ghost's, so the surface's edge curve sum c_k B_k + 2 d_k B_g,k no longer
 *     depends on any free point.  c, d are the L2 best fit to gamma.
 *   clamped - all three lines (ghost, edge, first interior) are fixed, fitted
 *     jointly to gamma and to the slope across the edge.
 *   pinning - the 3-2-1 gauge on three control points (translations and
 *     rotations only; deformations are untouched).
 */
#ifndef LCEM_CONSTRAINTS_H
#define LCEM_CONSTRAINTS_H

#include "lcem/common.h"
#include "fem/mesh.h"

enum { LCEM_DOF_FREE = 0, LCEM_DOF_FIXED = 1, LCEM_DOF_DEPENDENT = 2 };

/* Owner tags of constraint rows. */
enum { LCEM_OWNER_LEFT = 0, LCEM_OWNER_RIGHT, LCEM_OWNER_BOTTOM, LCEM_OWNER_TOP, LCEM_OWNER_PIN,
       LCEM_OWNER_UNUSED, LCEM_NOWNER };

/* Reactions are reported per slot: on the rectangle slot e is edge e (the
 * rows of owner LCEM_OWNER_LEFT .. TOP); on an unstructured mesh slot k is
 * its k-th prescribed boundary, whose rows (and weak groups) have the owner
 * LCEM_OWNER_MESH + k, so that each named boundary's force stays apart.  A
 * mesh scene holds at most LCEM_NREACTION prescribed boundaries. */
enum { LCEM_OWNER_MESH = LCEM_NOWNER, LCEM_NREACTION = 16 };

/* The reaction slot of an owner tag, or -1 (pins, unused ghosts). */
static inline int lcem_owner_slot(int owner)
{
    if (owner >= LCEM_OWNER_LEFT && owner <= LCEM_OWNER_TOP) return owner;
    if (owner >= LCEM_OWNER_MESH && owner < LCEM_OWNER_MESH + LCEM_NREACTION) return owner - LCEM_OWNER_MESH;
    return -1;
}

typedef struct lcem_dofmap {
    int64_t n_full, n_free;
    int8_t *kind;      /* n_full: LCEM_DOF_* */
    int8_t *owner;     /* n_full: owner tag of the row pivoting on this dof */
    int64_t *master;   /* n_full: dependent -> free full dof; else -1 */
    double *s, *c;     /* n_full: x_k = c_k + s_k x_master (fixed: s = 0) */
    int64_t *zidx;     /* n_full: free -> index in z; else -1 */
    int64_t *free_dof; /* n_free: full dof of z_k */
    /* A x = b, one row per non-free dof in increasing dof order */
    int64_t m;
    int *rowptr, *colind;
    double *val, *b;
    int64_t *row_dof;  /* m: pivot dof of each row */
    double mismatch;   /* largest distance between a fitted trace and its curve within
                          two cells of a corner shared by two prescribed edges (m) */
    long dropped;      /* relations implied by others where strong edges meet */
    struct lcem_weak *weak; /* weakly imposed edges (weakbc.h), or NULL; owned */
} lcem_dofmap;

/* Per-edge prescription handed over by the scene. */
typedef int (*lcem_curve_cb)(void *ud, double s, double out[3], lcem_error *err);
/* How a prescribed edge is imposed: constraint rows (strong, the default) or
 * a penalty on its trace and slope (weak, bc/weakbc.h).  The strong rows of
 * the three-direction box spline fix more than the trace: the normal
 * curvature at the edge and the twist at a corner, which a term reading
 * second derivatives (LCEM_IN_LAPX) needs free for its natural boundary
 * condition; the weak penalty leaves them to the energy
 * (docs/discretisation.md measures both). */
enum { LCEM_IMPOSE_STRONG = 0, LCEM_IMPOSE_WEAK = 1 };
typedef struct lcem_edge_spec {
    int kind;               /* 0 free, 1 positioned, 2 clamped */
    lcem_curve_cb gamma;    /* point at arc length s */
    void *gamma_ud;
    lcem_curve_cb slope;    /* clamped: dx/dn inward; NULL = reference */
    void *slope_ud;
    int impose;             /* LCEM_IMPOSE_* (0: strong); all prescribed edges
                               of a scene must agree */
} lcem_edge_spec;

/* Build the map for the four edges (left, right, bottom, top) and optional
 * pinning; xref: the reference control points (for unused ghost corners and
 * pinning values). */
int lcem_dofmap_build(lcem_dofmap *d, const lcem_mesh *m, const lcem_edge_spec edges[4], int pin,
                      const double *xref, lcem_error *err);
void lcem_dofmap_free(lcem_dofmap *d);

/* The rows of a discretisation that states them itself (the Loop mesh,
 * fem/loop/loop_bc.h): per control point v, all three coordinates alike,
 * kind[v] (LCEM_DOF_*), x_v = c_v + s_v x_master[v] (dependent; fixed:
 * x_v = c_v), every such row owned by `owner` (or by vowner[v] if vowner is
 * not NULL: one owner per control point); plus, if pins is not NULL,
 * the 3-2-1 pinning of control points pins[0] (x, y, z), pins[1] (y, z)
 * and pins[2] (z) at xref (the gauge of a sheet without prescribed edges). */
typedef struct lcem_dofrows {
    const signed char *kind;
    const int *master;
    const double *s, *c; /* s: 1 per point; c: 3 per point */
    int owner;           /* LCEM_OWNER_* of the rows */
    const int64_t *pins; /* 3 control points, or NULL */
    const double *xref;  /* 3 per point (for the pins) */
    const int *vowner;   /* per point, or NULL: all rows `owner` */
} lcem_dofrows;
int lcem_dofmap_build_rows(lcem_dofmap *d, int64_t nnodes, const lcem_dofrows *r, lcem_error *err);

/* x = x_p + Z z */
void lcem_dofmap_expand(const lcem_dofmap *d, const double *z, double *x);
/* z = free part of x */
void lcem_dofmap_restrict(const lcem_dofmap *d, const double *x, double *z);
/* gz = Z^T gx */
void lcem_dofmap_reduce(const lcem_dofmap *d, const double *gx, double *gz);
/* Reset the non-free coordinates of x so that A x = b. */
void lcem_dofmap_apply(const lcem_dofmap *d, double *x);
/* Let the pinning rows hold x's own values at the pinned coordinates (the
 * mean gauge, gauge.h: the pins only stop the rigid motions during a solve,
 * wherever the sheet is). */
void lcem_dofmap_hold_pins(lcem_dofmap *d, const double *x);
/* lcem_dofmap_apply, and put the strips of weak edges onto their fitted
 * curves (the start a new boundary or configuration gets). */
void lcem_dofmap_project(const lcem_dofmap *d, double *x);
/* max |A x - b| */
double lcem_dofmap_residual(const lcem_dofmap *d, const double *x);

/* The surface point and its inward normal derivative on edge `edge` at arc
 * length s, from control points x (for measuring boundary accuracy). */
void lcem_edge_trace(const lcem_mesh *m, int edge, const double *x, double s, double p[3],
                     double dn[3]);

#endif
