/*
 * core/fem/loop/loop_sample.h - fem/sample.h's samples on a Loop net: the
 * limit surface, evaluated exactly (lcem_loop_net_eval), at the points
 * (i / sub, j / sub), i + j <= sub, of every element's coordinates, each
 * point once: the physical vertices first (in their order: sub = 1 gives
 * the vertices alone), then sub - 1 points on every physical edge, then
 * the points inside each element; out->tri holds the sub^2 triangles of
 * each element, counter-clockwise.  The fields are fem/sample.h's with the
 * same names: x, normal and displacement always; the kinematic fields
 * (F, C, stretches, curvatures: derivatives with respect to the planar
 * reference X, by the chain rule through the reference's own limit
 * surface) and every term's energy density and output fields with
 * LCEM_SAMPLE_KINEMATICS / LCEM_SAMPLE_TERMS.  A term's field parameters
 * take the values of the element's quadrature point nearest to the sample
 * point.  At a vertex, where the element derivatives do not exist for
 * valence != 6, the derivatives (and so every field but x and the
 * displacement) are taken 2^-20 of the element towards its centroid:
 * the tangent plane is continuous there.  out->nu = npoints, out->nv = 1.
 */
#ifndef LCEM_FEM_LOOP_SAMPLE_H
#define LCEM_FEM_LOOP_SAMPLE_H

#include "fem/loop/loop.h"
#include "fem/loop/loop_tables.h"
#include "fem/sample.h"

/* a: the scene's assembler (its terms, a->patches); xref, x: reference and
 * current control points (3 per net vertex); sub in 1 .. LCEM_SAMPLE_MAX_SUB
 * (else LCEM_ERR_INVALID naming it). */
int lcem_loop_sample(const lcem_assembler *a, const lcem_loop_net *net, const lcem_loop_tables *tab, const double *xref,
                     const double *x, int sub, unsigned what, lcem_sample *out, lcem_error *err);

/* The same fields at n given reference points X (2 per point, m), each
 * located by loop_locate.h (an error names the first point that is not on
 * the sheet, counting from 1); out->nu = n, out->nv = 1, no triangles. */
int lcem_loop_sample_points(const lcem_assembler *a, const lcem_loop_net *net, const lcem_loop_tables *tab,
                            const double *xref, const double *x, const double *X, int64_t n, unsigned what,
                            lcem_sample *out, lcem_error *err);

#endif
