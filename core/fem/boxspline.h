/*
 * core/fem/boxspline.h - the quartic three-direction box spline (the basis of
 * Loop's regular patch) on the structured mesh of the integer lattice.
 *
 * The basis function of lattice node p is B_p(y) = M(y - p), with M the
 * CENTRED box spline of direction matrix {e1, e1, e2, e2, e1+e2, e1+e2}:
 * C2, piecewise quartic on the mesh whose edges run along (1,0), (0,1) and
 * (1,1), supported on the hexagon (+-2,0), (0,+-2), (2,2), (-2,-2).  Known
 * values: M(0) = 1/2, M = 1/12 at the 6 mesh neighbours of 0 (Loop's limit
 * mask), M(x,y) = M(-x,-y) = M(y,x) = M(x, x-y).
 *
 * Triangles.  The unit square [i,i+1] x [j,j+1] is split along its (1,1)
 * diagonal; with local lattice coordinates (s,t) = y - (i,j):
 *   orientation 0: the lower triangle 0 <= t <= s <= 1, vertices (0,0),
 *                  (1,0), (1,1);
 *   orientation 1: the upper triangle 0 <= s <= t <= 1, vertices (0,0),
 *                  (1,1), (0,1).
 * On each triangle exactly LCEM_BS_NLOCAL = 12 basis functions are nonzero:
 * those of the union of the 1-rings of its three vertices.
 *
 * Quasi-interpolation.  Control values c_p = q(p) - (1/6)(q_ss + q_tt +
 * q_st)(p) reproduce every polynomial q of degree <= 3 exactly (the
 * correction comes from the second moments (1/6)[[2,1],[1,2]] of M).
 *
 * All functions are pure (no state, no allocation) and thread-safe.
 */
#ifndef LCEM_BOXSPLINE_H
#define LCEM_BOXSPLINE_H

#ifdef __cplusplus
extern "C" {
#endif

#define LCEM_BS_NLOCAL 12

/* Lattice offsets (di[k], dj[k]) of the 12 control points of a triangle of
 * orientation `orient` (0 or 1), relative to the lower-left node (i,j) of
 * its square: local function k of the triangle is B_{(i+di[k], j+dj[k])}.
 * The order is fixed and sorted by (dj, di), i.e. row by row from the
 * bottom:
 *   orient 0: (-1,-1) (0,-1) (1,-1) (-1,0) (0,0) (1,0) (2,0) (0,1) (1,1)
 *             (2,1) (1,2) (2,2)
 *   orient 1: (-1,-1) (0,-1) (-1,0) (0,0) (1,0) (-1,1) (0,1) (1,1) (2,1)
 *             (0,2) (1,2) (2,2)
 * Any other `orient` is a caller bug: the outputs are then all 0. */
void lcem_boxspline_offsets(int orient, int di[LCEM_BS_NLOCAL], int dj[LCEM_BS_NLOCAL]);

/* The 12 local basis functions of a triangle of orientation `orient` at the
 * local point (s,t), in the order of lcem_boxspline_offsets:
 *   N[k]       value,
 *   dN[k][0..1]  d/ds, d/dt,
 *   d2N[k][0..2] d2/ds2, d2/dsdt, d2/dt2.
 * Derivatives are with respect to the lattice coordinates; a mesh of
 * spacing h scales them by 1/h and 1/h^2.  Any output may be NULL (it is
 * then not computed).  (s,t) should lie in the triangle; outside it the
 * triangle's polynomial piece is extended (no error).  Any `orient` other
 * than 0 or 1 is a caller bug: the requested outputs are then NaN. */
void lcem_boxspline_eval(int orient, double s, double t, double N[LCEM_BS_NLOCAL],
                         double dN[LCEM_BS_NLOCAL][2], double d2N[LCEM_BS_NLOCAL][3]);

#ifdef __cplusplus
}
#endif
#endif
