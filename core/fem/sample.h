/*
 * core/fem/sample.h - the limit surface and every field sampled on a structured
 * lattice of the reference rectangle, for writers (VTU, CSV) and figures.
 *
 * Points: (i h1 / sub, j h2 / sub) for i = 0 .. nx sub, j = 0 .. ny sub,
 * row by row (i fastest).  Cells: each lattice square split along its (1,1)
 * diagonal, like the mesh.  Fields at every point:
 *   "energy_density.<label>"  1  J/m^2 per reference area, each term
 *   "<label>.<field>"         n  each term's own output fields
 * plus the position x, the displacement x - X and the unit normal.
 */
#ifndef LCEM_SAMPLE_H
#define LCEM_SAMPLE_H

#include "fem/assembly.h"
#include "fem/mesh.h"

#define LCEM_SAMPLE_MAX_FIELDS 64

typedef struct lcem_sample {
    int nu, nv;          /* points per direction */
    int64_t npoints;
    double *X;           /* npoints x 2 reference point (m) */
    double *x;           /* npoints x 3 position (m) */
    double *normal;      /* npoints x 3 */
    int nfields;
    char names[LCEM_SAMPLE_MAX_FIELDS][96];
    char units[LCEM_SAMPLE_MAX_FIELDS][16];
    int ncomp[LCEM_SAMPLE_MAX_FIELDS];
    double *data[LCEM_SAMPLE_MAX_FIELDS]; /* npoints x ncomp */
} lcem_sample;

/* The limit surface of the control points ctrl (3 per node of m) at the
 * reference point X (m), with its derivatives with respect to X:
 * d[0] position, d[1] d/dX1, d[2] d/dX2, d[3] d2/dX1^2, d[4] d2/dX1dX2,
 * d[5] d2/dX2^2.  Points outside the rectangle use the polynomial piece of
 * the nearest element (an extrapolation; no error).  Pure. */
void lcem_surface_eval(const lcem_mesh *m, const double *ctrl, const double X[2], double d[6][3]);

/* Sample the surface of control points x (3 per node of a->mesh) and the
 * fields of a's terms with `sub` points per cell edge (1 .. 16).  Flat
 * references only (LCEM_ERR_UNSUPPORTED otherwise).  FIELD2 parameters take
 * the values of the nearest quadrature point. */
int lcem_sample_surface(const lcem_assembler *a, const double *x, int sub, lcem_sample *out, lcem_error *err);
void lcem_sample_free(lcem_sample *smp);
/* Index of a field by name, or -1. */
int lcem_sample_field(const lcem_sample *smp, const char *name);

#endif
