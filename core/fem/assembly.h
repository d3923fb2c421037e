/*
 * core/fem/assembly.h - energy, gradient and Hessian of the discrete problem in
 * one pass over the elements: gather the 12 control points, evaluate the
 * kinematic blocks the enabled terms declared, call each kernel on the
 * element's quadrature points, apply the chain rule (all of it lives here),
 * scatter.
 *
 * Threads: elements are processed in strips of LCEM_STRIP square rows; even
 * strips first, then odd ones, so concurrently processed strips never touch
 * the same control point, and every global entry receives its contributions
 * in an order that does not depend on the number of threads.  On an
 * unstructured mesh the strips are the coloured clusters of
 * fem/loop/loop_patches.h, the colours one after another.  1 and N
 * threads give identical bits.  The threads are a persistent team
 * (fem/pool.h) owned by the caller (the problem object); without one, a
 * team is made for the call.
 */
#ifndef LCEM_ASSEMBLY_H
#define LCEM_ASSEMBLY_H

#include "lcem/common.h"
#include "fem/loop/loop_patches.h"
#include "fem/mesh.h"
#include "fem/pattern.h"
#include "fem/pool.h"
#include "fem/tables.h"
#include "fem/term.h"

#define LCEM_STRIP 4

typedef struct lcem_assembler {
    const lcem_mesh *mesh;
    const lcem_tables *tab;
    const lcem_pattern *pat; /* needed for Hessians */
    const lcem_pattern *npat; /* the nodal pattern (lcem_pattern_build_nodal), needed for kval */
    lcem_term *const *terms;
    int nterms;
    int threads; /* >= 1 */
    lcem_pool *pool; /* the team to run on (borrowed), or NULL */
    const lcem_loop_patches *patches; /* an unstructured (Loop) mesh: its tables,
                                         pattern and cluster schedule (borrowed);
                                         mesh, tab and pat are then unused, and
                                         grad / hval are over its nnodes vertices
                                         and its pattern (kval, D2X: unsupported) */
} lcem_assembler;

typedef struct lcem_asm_out {
    double *energy;       /* nterms: J (only enabled terms are nonzero) */
    double *grad;         /* 3 nnodes, or NULL */
    double *hval;         /* pat->nnz, or NULL */
    unsigned hflags;      /* LCEM_HESS_PSD, LCEM_HESS_SCALAR (for hval) */
    double *kval;         /* npat->nnz: the scalar reference operator K on the
                             nodal pattern, LCEM_HESS_SCALAR = K (x) I3 (a
                             12 x 12 element matrix instead of 36 x 36; needs
                             grad), or NULL */
    double *elem_energy;  /* nelem x nterms: element energies (J), or NULL */
    int admissible;       /* out: 0 if some point had infinite energy */
    int64_t bad_element;  /* out: first inadmissible element, or -1 */
} lcem_asm_out;

/* Evaluate at control points x (3 per node).  The outputs are overwritten
 * (not accumulated).  Energies are +INFINITY when inadmissible. */
int lcem_assemble(const lcem_assembler *a, const double *x, lcem_asm_out *out, lcem_error *err);

/* Primal scalars per point: x, f1, f2, lap x, then x_11, x_12, x_22. */
#define LCEM_NPRIMAL (3 * (LCEM_NBLOCK + LCEM_NBLOCK2))

/* Pack one point's kernel inputs (declared set `in`, canonical order) from
 * the primal blocks P = [x, f1, f2, lap x, x_11, x_12, x_22] (LCEM_NPRIMAL
 * numbers; the last 9 are read only for LCEM_IN_D2X); eig (4) receives the
 * spectral data of Cbar when LCEM_IN_EIG is declared. */
void lcem_assembly_pack(unsigned in, const double *P, double *u, double *eig);

/* The union of the enabled terms' declared inputs. */
unsigned lcem_assembly_inputs(const lcem_assembler *a);

/* Number of quadrature points evaluated per call (for throughput reports). */
int64_t lcem_assembly_points(const lcem_assembler *a);

#endif
