/*
 * core/fem/loop/loop_eval.h - exact evaluation of Loop subdivision basis
 * functions on one triangle of a control mesh, including triangles with
 * extraordinary vertices (valence != 6).
 *
 * The patch.  The limit surface over a triangle T depends on the control
 * points of every triangle that touches a vertex of T (the "1-ring of T"):
 * 12 points when T's three vertices are regular, n + 6 with one vertex of
 * valence n, at most LCEM_LOOP_MAXCTRL.  Every vertex of T must be interior
 * (a closed fan): boundaries are handled by ghost vertices (loop_net.h).
 *
 * Parametrisation.  A point of T = (t0, t1, t2) is given by its barycentric
 * coordinates (1 - xi1 - xi2, xi1, xi2); derivatives are with respect to
 * (xi1, xi2): dN[k] = (dN/dxi1, dN/dxi2), d2N[k] = (d2/dxi1^2, d2/dxi1dxi2,
 * d2/dxi2^2).
 *
 * Regular case.  With three regular vertices, T is a patch of the quartic
 * three-direction box spline: t0, t1, t2 are the lattice points (0,0),
 * (1,0), (1,1) of core/boxspline.h (orientation 0, lattice point (s, t) =
 * (xi1 + xi2, xi2)), and the patch's control points are stored in the order
 * of lcem_boxspline_offsets(0).
 *
 * Extraordinary vertices: an exact scheme equivalent to Stam (1998).  One
 * step of Loop subdivision maps the patch's control points linearly onto
 * those of T's four children; the middle child and the corner children at
 * regular vertices are regular box-spline patches, the corner child at an
 * extraordinary vertex has the same structure as T.  A point at distance
 * ~2^-k from an extraordinary vertex is therefore evaluated exactly after k
 * subdivision steps of the local patch followed by one box-spline
 * evaluation; derivatives carry the factor 2 per level of the affine child
 * maps.  No eigen-decomposition is needed, so there is no valence-dependent
 * table and no loss of accuracy at high valence.  Once the recursion is in
 * the corner child of an extraordinary vertex v, the control points are
 * kept relative to v's limit point (exactly invariant under subdivision,
 * whose rows sum to 1), so derivatives of size lambda^k are computed from
 * differences of size lambda^k and keep full relative accuracy at depth.
 * At the extraordinary vertex itself the value is Loop's limit mask (the
 * sum of the geometric series of the dominant eigenvector).  Derivatives
 * with respect to (xi1, xi2) do not exist there for n != 6 (they vanish or
 * diverge like (2 lambda)^k): asking for them is an error.
 *
 * Subdivision rules (Loop 1987): a vertex of valence n moves to (1 - n
 * beta_n) v + beta_n sum(neighbours), beta_n = (5/8 - (3/8 + cos(2 pi/n)/4)^2)/n;
 * a new edge point is 3/8 (a + b) + 1/8 (c + d), c and d opposite the edge.
 * The limit position of a vertex is (1 - n chi_n) v + chi_n sum(neighbours),
 * chi_n = 1 / (3 / (8 beta_n) + n).
 *
 * All functions are pure (no state); evaluation allocates its work space
 * per call and is thread-safe.
 */
#ifndef LCEM_FEM_LOOP_EVAL_H
#define LCEM_FEM_LOOP_EVAL_H

#include "lcem/common.h"
#include "fem/loop/trimesh.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest patch: the three closed 1-rings of T share T's vertices, so at
 * most 3 + 3 (LCEM_TRIMESH_MAX_VALENCE - 2) points and 3 valence triangles. */
#define LCEM_LOOP_MAXCTRL (3 + 3 * (LCEM_TRIMESH_MAX_VALENCE - 2))
#define LCEM_LOOP_MAXPTRI (3 * LCEM_TRIMESH_MAX_VALENCE)

typedef struct lcem_loop_patch {
    int nctrl;                                  /* K */
    int ctrl[LCEM_LOOP_MAXCTRL];                /* mesh vertex of each local point */
    int ntri;                                   /* triangles of the patch */
    unsigned char tri[LCEM_LOOP_MAXPTRI][3];    /* local points, counter-clockwise;
                                                   tri[0] = T = local (0, 1, 2) unless regular */
    int valence[3];                             /* valences of t0, t1, t2 */
    int regular;                                /* 1: all three valence 6; ctrl in box-spline order */
    int corner[3];                              /* local index of t0, t1, t2 */
} lcem_loop_patch;

/* Loop's vertex weight beta_n and limit weight chi_n (n >= 3). */
double lcem_loop_beta(int n);
double lcem_loop_chi(int n);

/* The patch of triangle t of mesh m.  Errors if a vertex of t lies on the
 * boundary of m (it needs a ghost layer) or a valence exceeds the limit. */
int lcem_loop_patch_build(const lcem_trimesh *m, int t, lcem_loop_patch *p, lcem_error *err);

/* The K = p->nctrl basis functions at (xi1, xi2) of the patch's triangle:
 * N[k] values, dN[k][0..1] first and d2N[k][0..2] second derivatives (see
 * the top of this file).  Any output may be NULL.  The point must lie in
 * the closed triangle (xi1, xi2 >= 0, xi1 + xi2 <= 1, to 1e-12); derivatives
 * at an extraordinary corner are an error (LCEM_ERR_INVALID). */
int lcem_loop_eval(const lcem_loop_patch *p, double xi1, double xi2, double *N, double (*dN)[2],
                   double (*d2N)[3], lcem_error *err);

/* The same at n points xi[2j], xi[2j+1]: N is n x K, dN n x K x 2, d2N
 * n x K x 3 (row-major, point by point; any may be NULL).  One subdivision
 * per level serves every point of the batch, so tabulating a composite
 * quadrature rule costs one local subdivision per level, not per point. */
int lcem_loop_eval_batch(const lcem_loop_patch *p, int n, const double *xi, double *N, double *dN, double *d2N,
                         lcem_error *err);

/* The child of a triangle holding (xi1, xi2) under one subdivision step:
 * child i < 3 is the corner child (t_i, m_{i,i+1}, m_{i-1,i}), child 3 the
 * middle one (m_01, m_12, m_20) (m_ij: midpoint of t_i t_j); xc its
 * coordinates there and J = d(xc)/d(xi) (2 x 2, row-major).  Points on a
 * child boundary go to the first corner child with b_i >= 1/2. */
void lcem_loop_child_point(double xi1, double xi2, int *child, double xc[2], double J[4]);

/* Limit position and the two tangent masks of vertex v of m (interior):
 * w[0] for v, w[1 + k] for its k-th neighbour of lcem_trimesh_fan; tangent
 * masks t1[k] = cos(2 pi k / n), t2[k] = sin(2 pi k / n) over the
 * neighbours (they span the tangent plane; t1 x t2 is the normal).  w has
 * room for valence + 1 entries, t1 and t2 for valence (either may be
 * NULL).  Returns the valence, or a negative error for a boundary vertex. */
int lcem_loop_limit_mask(const lcem_trimesh *m, int v, double *w, double *t1, double *t2, lcem_error *err);

#ifdef __cplusplus
}
#endif
#endif
