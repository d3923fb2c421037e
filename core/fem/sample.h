/*
 * core/fem/sample.h - the limit surface and every field sampled at points of
 * the reference rectangle: on a structured lattice for writers (VTU, CSV)
 * and figures, and at arbitrary reference points for analyses (the Lua
 * scene:sample).
 *
 * Lattice points: (i h1 / sub, j h2 / sub) for i = 0 .. nx sub, j = 0 ..
 * ny sub, row by row (i fastest).  Cells: each lattice square split along
 * its (1,1) diagonal, like the mesh.  Always at every point: the position x
 * (m), the unit normal f1 x f2 / |f1 x f2| (zero where the surface is
 * degenerate) and the field "displacement" (3, m: x - X).  With
 * LCEM_SAMPLE_KINEMATICS, in this order (a flat reference, theta = X):
 *   "F"                  6  1      f1 = dx/dX1, f2 = dx/dX2 (the columns of Fbar)
 *   "C"                  3  1      Cbar = Fbar^T Fbar as (C11, C22, C12)
 *   "stretches"          2  1      principal stretches lam1 >= lam2 (sqrt of
 *                                  the eigenvalues of Cbar)
 *   "curvatures"         2  1/m    principal curvatures k1 >= k2 of the
 *                                  deformed surface, positive where it bends
 *                                  towards its normal (b = x,ab . normal)
 *   "mean_curvature"     1  1/m    H = (k1 + k2) / 2
 *   "gaussian_curvature" 1  1/m^2  K = k1 k2 = det b / det Cbar
 * (curvatures NaN where the surface is degenerate).  With LCEM_SAMPLE_TERMS,
 * for every term:
 *   "energy_density.<label>"  1  J/m^2 per reference area
 *   "<label>.<field>"         n  the term's own output fields
 */
#ifndef LCEM_SAMPLE_H
#define LCEM_SAMPLE_H

#include "fem/assembly.h"
#include "fem/mesh.h"

#define LCEM_SAMPLE_MAX_FIELDS 64
#define LCEM_SAMPLE_MAX_SUB 16

/* What to sample besides x, the normal and the displacement. */
enum lcem_sample_what {
    LCEM_SAMPLE_KINEMATICS = 1u << 0, /* F, C, stretches, curvatures (above) */
    LCEM_SAMPLE_TERMS = 1u << 1       /* each term's density and output fields */
};

typedef struct lcem_sample {
    int nu, nv;          /* lattice: points per direction; arbitrary points: npoints, 1 */
    int64_t npoints;
    double *X;           /* npoints x 2 reference point (m) */
    double *x;           /* npoints x 3 position (m) */
    double *normal;      /* npoints x 3 */
    int nfields;
    char names[LCEM_SAMPLE_MAX_FIELDS][96];
    char units[LCEM_SAMPLE_MAX_FIELDS][16];
    int ncomp[LCEM_SAMPLE_MAX_FIELDS];
    double *data[LCEM_SAMPLE_MAX_FIELDS]; /* npoints x ncomp */
    int64_t ntri;        /* triangles of points that are not a lattice (a Loop scene's
                            vertices, scene.h): 3 point indices each, counter-clockwise */
    int64_t *tri;        /* ntri x 3, or NULL: the lattice's cells */
} lcem_sample;

/* The limit surface of the control points ctrl (3 per node of m) at the
 * reference point X (m), with its derivatives with respect to X:
 * d[0] position, d[1] d/dX1, d[2] d/dX2, d[3] d2/dX1^2, d[4] d2/dX1dX2,
 * d[5] d2/dX2^2.  Points outside the rectangle use the polynomial piece of
 * the nearest element (an extrapolation; no error).  Pure. */
void lcem_surface_eval(const lcem_mesh *m, const double *ctrl, const double X[2], double d[6][3]);

/* Sample the surface of control points x (3 per node of a->mesh) and the
 * fields of a's terms with `sub` points per cell edge (1 .. 16).  Flat
 * references only (LCEM_ERR_UNSUPPORTED otherwise).  FIELD2 and FIELD1
 * parameters take the values of the nearest quadrature point.  The same as
 * lcem_sample_lattice(a, x, sub, LCEM_SAMPLE_TERMS, ...). */
int lcem_sample_surface(const lcem_assembler *a, const double *x, int sub, lcem_sample *out, lcem_error *err);

/* The lattice of lcem_sample_surface with the fields `what` asks for. */
int lcem_sample_lattice(const lcem_assembler *a, const double *x, int sub, unsigned what, lcem_sample *out,
                        lcem_error *err);

/* The same at n reference points X (n x 2, m; n >= 1), each inside the
 * closed rectangle (else LCEM_ERR_INVALID naming the point's index, from
 * 0, and its coordinates).  A point on an element edge takes the element
 * the lattice sampler would (the fields that are only continuous, such as
 * the energy densities, are one-sided there).  out->nu = n, out->nv = 1. */
int lcem_sample_points(const lcem_assembler *a, const double *x, const double *X, int64_t n, unsigned what,
                       lcem_sample *out, lcem_error *err);

/* Building a sample point by point (the unstructured mesh's sampler,
 * fem/loop/loop_sample.h): lcem_sample_layout allocates n points and the
 * fields `what` asks for with a's terms (ix: where they are);
 * lcem_sample_put fills point pt from its reference point X, the primal
 * blocks P = [x, f1, f2, lap x, ...] (fem/assembly.h; f_a = dx/dX_a), the
 * second derivatives d2 = x_11, x_12, x_22 with respect to X (for the
 * curvatures) and each term's field parameter row (rows[t], or NULL). */
typedef struct lcem_sample_ix {
    unsigned what;
    int kin;                   /* the first kinematic field */
    int first[LCEM_MAX_TERMS]; /* per term its first own field (its density is first[t] - 1) */
} lcem_sample_ix;
int lcem_sample_layout(const lcem_assembler *a, int64_t n, unsigned what, lcem_sample *p, lcem_sample_ix *ix,
                       lcem_error *err);
int lcem_sample_put(const lcem_assembler *a, lcem_sample *p, const lcem_sample_ix *ix, int64_t pt, const double X[2],
                    const double P[LCEM_NPRIMAL], const double d2[3][3], const double *const *rows, lcem_error *err);

void lcem_sample_free(lcem_sample *smp);
/* Index of a field by name, or -1. */
int lcem_sample_field(const lcem_sample *smp, const char *name);

#endif
