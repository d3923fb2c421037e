/*
 * core/fem/loop/meshgen.h - lcem's own planar triangle meshes: discs,
 * annuli, polygons with holes, and "stars" (a disc around one vertex of any
 * valence), with a controllable edge length h, so that convergence studies
 * need no external mesher.
 *
 * Every generator returns arrays (counter-clockwise triangles, z = 0) that
 * lcem_trimesh_create accepts with opts.planar = 1; the caller owns them
 * (free() each array, or lcem_meshgen_free).  Generators never print and
 * fail with an error naming the offending parameter.
 *
 *   star     - n sectors of the three-direction lattice around a centre of
 *              valence n (3..LCEM_TRIMESH_MAX_VALENCE), `rings` rings, ring r
 *              at radius r h with n r vertices at equal angles.  Every other
 *              interior vertex is regular: the mesh of convergence studies at
 *              an extraordinary vertex.
 *   disc     - a hexagonal lattice patch (the star of valence 6) of
 *              3/4 ceil(R / h) rings with a band of the remaining rings
 *              around it whose rings all have the patch's 6 rc points
 *              (staggered, as in the annulus), laid onto the disc of radius
 *              R by a Tutte (uniform barycentric) embedding with the
 *              boundary at equal angles on the circle.  Tutte's theorem
 *              guarantees that no triangle is inverted; the angles stay
 *              above 50 degrees under refinement; edges are h to 1.4 h.
 *              Every boundary vertex has 3 triangles, so the ghost layer
 *              (loop.h) is regular along the whole circle and positioned
 *              edges are exact (loop_bc.h); the price is six interior
 *              vertices of valence 5 (the patch's corners).
 *   annulus  - radii R1 < R2: the three-direction lattice on log-polar
 *              coordinates (log r, theta), a conformal map, so the triangles
 *              keep their shape and scale with r; n = ceil(2 pi R2 / h) points
 *              per ring.  Every vertex is regular (boundary: 3 triangles).
 *   polygon  - an outer polygon and polygonal holes: boundary points every
 *              <= h along each side, an equilateral lattice of spacing h
 *              inside (kept at >= 0.5 h from the boundary), and their
 *              Delaunay triangulation restricted to the domain (boundary
 *              segments are split until the triangulation contains them;
 *              angles above 20 degrees, edges up to about 1.6 h).
 *              Regular in the lattice part, irregular in one band along the
 *              boundary.  The outer polygon must be counter-clockwise, holes
 *              clockwise or counter-clockwise (either), none may cross.
 */
#ifndef LCEM_FEM_LOOP_MESHGEN_H
#define LCEM_FEM_LOOP_MESHGEN_H

#include "lcem/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lcem_meshgen_out {
    int nv, nt;
    double *xyz; /* 3 nv (z = 0) */
    int *tri;    /* 3 nt */
} lcem_meshgen_out;

void lcem_meshgen_free(lcem_meshgen_out *o);

int lcem_meshgen_star(int valence, int rings, double h, lcem_meshgen_out *o, lcem_error *err);
int lcem_meshgen_disc(double R, double h, lcem_meshgen_out *o, lcem_error *err);
int lcem_meshgen_annulus(double R1, double R2, double h, lcem_meshgen_out *o, lcem_error *err);

/* outer: nouter points (x, y pairs); holes: nholes polygons, hole k with
 * hole_n[k] points starting at holes + 2 * (sum of previous hole_n). */
int lcem_meshgen_polygon(int nouter, const double *outer, int nholes, const int *hole_n, const double *holes, double h,
                         lcem_meshgen_out *o, lcem_error *err);

#ifdef __cplusplus
}
#endif
#endif
