/*
 * core/fem/loop/loop.h - the Loop control net: an unstructured physical
 * triangle mesh plus one layer of ghost vertices, the discretisation of
 * lcem's second mesh type (issue 22).  Main header of core/fem/loop/.
 *
 * Design note: how the scene will use this.  Wired so far: the assembly
 * and the problem object (loop_patches.h: fem/assembly.h's patches,
 * problem.h's lcem_prob_desc.patches, bc/constraints.h's
 * lcem_dofmap_build_rows for the rows of loop_bc.h); the scene and the
 * Lua API are the later step.
 *   mesh      lcem_trimesh_create (validated arrays: lcem.scene{mesh = ...}
 *             from msh.h's gmsh reader or meshgen.h's generators) ->
 *             lcem_loop_net_create, which adds the ghost layer.  The scene's
 *             control points are the net's vertices (physical, then ghosts),
 *             3 coordinates each, exactly as the structured mesh's nodes
 *             (physical + ghost ring); elements are the physical triangles.
 *   tables    lcem_loop_tables_build (loop_tables.h) gives per element its
 *             control points (the 1-ring of the triangle: 12 when regular,
 *             n + 6 next to a vertex of valence n), its quadrature points
 *             (composite near extraordinary vertices, loop_quad.h), the raw
 *             basis tables (values, 1st and 2nd derivatives) and the same
 *             kinematic block weights W[q][k][b] (position, f_1, f_2, lap x)
 *             and area weights dA that core/tables.h provides for the box
 *             spline.  Assembly then gathers an element's control points,
 *             forms the blocks, calls the energy kernels (whose ABI does not
 *             change: they see points, never the mesh) and scatters; the only
 *             differences from the structured case are a per-element number
 *             of control points and of quadrature points (offsets instead of
 *             two shared classes) and a Hessian pattern from the patches.
 *   boundary  free edges: the ghosts are unknowns like any control point
 *             (natural boundary condition).  Positioned and clamped edges:
 *             loop_bc.h turns a prescribed curve (and slope) on the edges of
 *             a boundary tag into fixed/dependent control points of the same
 *             kind as core/constraints.h's rows.
 *   levels    lcem_loop_net_refine (exact Loop refinement, limit surface
 *             unchanged) gives the next finer net and the prolongation
 *             matrix, for coarse-to-fine continuation and multigrid.
 *   fields    director fields and reports take the reference point X of a
 *             quadrature point (loop_tables.h), as on the structured mesh.
 *
 * The ghost layer.  For every physical boundary edge a -> b of a triangle
 * (a, b, c) there is one ghost g = a + b - c (the parallelogram reflection)
 * and a ghost triangle (b, a, g).  Around a boundary vertex v with k
 * physical triangles, between the ghosts of its incoming and outgoing
 * boundary edges, m = max(1, 4 - k) fill triangles close the fan, with m - 1
 * corner ghosts: m = 2: g_p + g_q - v; m = 3: 2 v - q and 2 v - p (p, q: the
 * boundary neighbours).  Every physical vertex is then interior, with
 * valence 6 if k <= 3 and k + 3 otherwise, so a straight edge (k = 3) and a
 * convex corner of the three-direction lattice (k = 1, 2) are regular and
 * reproduce the structured mesh's ghost ring exactly.  The ghost rules are
 * the reference positions of the ghosts (lcem_loop_net_extend); for a free
 * edge the ghosts are then unknowns.
 *
 * Numbering: physical vertices keep their indices 0..nphys-1 and
 * elements their triangle indices 0..nelem-1; ghosts follow (edge ghosts
 * in boundary-loop order, then corner ghosts), ghost triangles too.
 *
 * Ownership: the net owns everything in it; lcem_loop_net_destroy frees.
 * A built net is read-only and thread-safe.
 */
#ifndef LCEM_FEM_LOOP_LOOP_H
#define LCEM_FEM_LOOP_LOOP_H

#include "lcem/common.h"
#include "fem/loop/loop_eval.h"
#include "fem/loop/trimesh.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { LCEM_LOOP_INTERIOR = 0, LCEM_LOOP_BOUNDARY = 1, LCEM_LOOP_GHOST_EDGE = 2, LCEM_LOOP_GHOST_CORNER = 3 };

typedef struct lcem_loop_net {
    lcem_trimesh *mesh;      /* the extended control mesh (owned) */
    int nphys;               /* physical vertices: 0..nphys-1 */
    int nghost;              /* ghost vertices: nphys..nphys+nghost-1 */
    int nelem;               /* elements: triangles 0..nelem-1 of mesh */
    signed char *vkind;      /* nphys + nghost: LCEM_LOOP_* */
    int (*gterm)[3];         /* nghost: x_g = sum_j gcoef[j] x_{gterm[j]} (-1 = unused) */
    double (*gcoef)[3];
    int *gedge;              /* nghost: edge ghost: the element half-edge 3e+i it reflects;
                                corner ghost: -1 - (its boundary vertex) */
    int *gslot;              /* nghost: corner ghost: 1..m-1 counter-clockwise from
                                the incoming edge's ghost; edge ghost: 0 */
    int *btag;               /* 3 nelem: tag of a physical boundary half-edge, -1 if interior */
    lcem_loop_patch *patch;  /* nelem: each element's patch */
    int nev;                 /* elements with at least one extraordinary vertex */
} lcem_loop_net;

/* Build the net of a physical mesh (validated, planar or not).  btag: a tag
 * (>= 0) for each half-edge 3t+i of phys that lies on the boundary (other
 * entries ignored), or NULL: the boundary loop's index.  phys is copied.
 * Errors name the boundary vertex whose ghost layer would exceed the valence
 * limit. */
int lcem_loop_net_create(const lcem_trimesh *phys, const int *btag, lcem_loop_net **out, lcem_error *err);
void lcem_loop_net_destroy(lcem_loop_net **net);

/* Fill the ghost coordinates of x (3 per net vertex) from its physical ones
 * by the ghost rules above. */
void lcem_loop_net_extend(const lcem_loop_net *net, double *x);

/* Point, first and second derivatives (d/dxi1, d/dxi2; d11, d12, d22) of
 * the limit surface of control points x (3 per net vertex) at (xi1, xi2) of
 * element e; any output may be NULL. */
int lcem_loop_net_eval(const lcem_loop_net *net, const double *x, int e, double xi1, double xi2, double p[3],
                       double d1[2][3], double d2[3][3], lcem_error *err);

/* A map of the reference: out = phi(X) at the reference point X. */
typedef int (*lcem_loop_map_fn)(void *ud, const double X[3], double out[3], lcem_error *err);

/* Control points x (3 per net vertex) whose limit surface interpolates phi
 * at the limit points of the physical vertices of the reference Xref (the
 * ghosts follow the ghost rules), by the iteration x += phi - limit(x)
 * (a contraction: Loop's limit weights are positive with centre weight >=
 * 0.4).  A linear map gives x = its values at Xref.  *residual (if not
 * NULL) receives the final max |limit(x) - phi| (m); LCEM_ERR_NUMERIC if it
 * stays above 1e-12 of the map's size after 2000 iterations. */
int lcem_loop_net_interpolate(const lcem_loop_net *net, const double *Xref, lcem_loop_map_fn phi, void *ud, double *x,
                              double *residual, lcem_error *err);

/* The same from the values F (3 per physical vertex) that the limit
 * surface takes at the physical vertices' limit points. */
int lcem_loop_net_fit(const lcem_loop_net *net, const double *F, double *x, double *residual, lcem_error *err);
/* The limit point of physical vertex v of control points x (Loop's limit
 * mask on its 1-ring). */
void lcem_loop_net_limit(const lcem_loop_net *net, const double *x, int v, double out[3]);

/* Exact Loop refinement: the net of the fine physical mesh (each element
 * split into four: child 4e + i at corner i = (t_i, m_{i,i+1}, m_{i-1,i}),
 * 4e + 3 the middle (m_01, m_12, m_20); fine vertices: the coarse physical
 * ones, then one per physical edge) with the tags carried over, and the
 * prolongation P (fine vertices x coarse vertices, CSR: rowptr, col, val)
 * with x_fine = P x_coarse leaving the limit surface unchanged.  The caller
 * frees P's arrays (free()). */
typedef struct lcem_loop_prolong {
    int nrow, ncol;
    int *rowptr, *col;
    double *val;
} lcem_loop_prolong;

int lcem_loop_net_refine(const lcem_loop_net *coarse, lcem_loop_net **fine, lcem_loop_prolong *P, lcem_error *err);
void lcem_loop_prolong_free(lcem_loop_prolong *P);
/* y (3 per fine vertex) = P x (3 per coarse vertex) */
void lcem_loop_prolong_apply(const lcem_loop_prolong *P, const double *x, double *y);

#ifdef __cplusplus
}
#endif
#endif
