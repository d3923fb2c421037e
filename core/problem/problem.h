/*
 * core/problem/problem.h - the problem object: the discrete problem of a
 * scene, x -> Pi(x), grad Pi(x), Hess Pi(x) subject to A x = b.
 *
 * It owns what the evaluation needs beyond the scene's description: the
 * dof map (the elimination x = x_p + Z z of the constraints, bc/), the
 * Hessian patterns (full, fem/pattern.h, and reduced, bc/reduce.h), the
 * lumped mass per free variable, the consistent mass, and the scratch
 * arrays; and it has one evaluation, lcem_prob_eval(x, want).  Every
 * consumer of the energy - the services a backend sees (solve/services.c),
 * the Taylor check, the stability analysis, the scene's own evaluate - goes
 * through it; none of them sees the scene's insides.
 *
 * The backend's view of the same problem is the ABI table lcem_problem of
 * lcem/solver.h; solve/ fills it from this object.
 *
 * Ownership: the problem borrows the mesh, tables, lumped masses and terms
 * of its owner (the scene), which keeps them alive and tells the problem
 * when they change (lcem_prob_set_terms, lcem_prob_tables_changed,
 * lcem_prob_set_constraints).  Everything else is the problem's.
 *
 * Thread-safety: one problem must not be evaluated by two threads at once
 * (it has one set of scratch arrays); assembly itself is threaded, on a
 * team of d.threads created with the problem (fem/pool.h).
 *
 * Units: x, z in m; energies in J; gradients in N; Hessians in N/m; masses
 * in m^2.
 */
#ifndef LCEM_PROBLEM_H
#define LCEM_PROBLEM_H

#include "bc/constraints.h"
#include "bc/reduce.h"
#include "fem/assembly.h"
#include "fem/mesh.h"
#include "fem/tables.h"
#include "fem/term.h"
#include "lcem/common.h"
#include "lcem/solver.h"

typedef struct lcem_prob lcem_prob;

/* What the problem is made of (all borrowed, see above). */
typedef struct lcem_prob_desc {
    const lcem_mesh *mesh;
    const lcem_tables *tab;   /* may be rebuilt in place: then lcem_prob_tables_changed */
    const double *lumped;     /* nnodes: int B_node dA (m^2) */
    int threads;              /* assembly threads, >= 1 */
    double stress_scale;      /* sigma of the stopping rule (N/m); 0 = from the terms */
    const lcem_loop_patches *patches; /* an unstructured (Loop) mesh instead of mesh and
                                         tab (NULL: the structured one): its pattern is
                                         the full Hessian's; constraints come from
                                         lcem_prob_set_dofmap (weak edges too); no nodal
                                         pattern (LCEM_HESS_SCALAR goes through the
                                         3 x 3 blocks) */
} lcem_prob_desc;

int lcem_prob_create(lcem_prob **out, const lcem_prob_desc *d, lcem_error *err);
void lcem_prob_destroy(lcem_prob **p);

/* The owner's terms (an array that stays valid; call again when it grows). */
void lcem_prob_set_terms(lcem_prob *p, lcem_term *const *terms, int nterms);

/* Build the dof map of the four edges and optional pinning (xref: the
 * reference control points).  Replaces the previous map; the reduced
 * pattern and reduced mass follow on demand. */
int lcem_prob_set_constraints(lcem_prob *p, const lcem_edge_spec edges[4], int pin, const double *xref,
                              lcem_error *err);
/* The dof map of an unstructured mesh (lcem_dofmap_build_rows), moved
 * into the problem (*d is cleared); replaces the previous map.  xref (3
 * per control point): the reference the penalty of weak edges (d->weak)
 * is scaled at, copied; NULL without weak edges. */
int lcem_prob_set_dofmap(lcem_prob *p, lcem_dofmap *d, const double *xref, lcem_error *err);
/* Forget the map (the edges changed); lcem_prob_has_constraints is then 0. */
void lcem_prob_drop_constraints(lcem_prob *p);
int lcem_prob_has_constraints(const lcem_prob *p);
/* The owner rebuilt the tables and the lumped masses in place. */
void lcem_prob_tables_changed(lcem_prob *p);

/* The persistent thread team of the assembly (fem/pool.h; NULL for one
 * thread), for other parallel loops of the same problem (mg/). */
lcem_pool *lcem_prob_pool(const lcem_prob *p);

/* The dof map (NULL without constraints): sizes n_full, n_free, m, the
 * rows of A x = b, the owner of each row. */
const lcem_dofmap *lcem_prob_dofmap(const lcem_prob *p);

/* ---- evaluation --------------------------------------------------------- */

enum lcem_want {
    LCEM_WANT_GRAD = 1u << 0, /* the gradient */
    LCEM_WANT_HESS = 1u << 1  /* the Hessian (values of the pattern); implies the gradient */
};

/* One evaluation: what is wanted, where it goes, what came out. */
typedef struct lcem_prob_eval {
    unsigned want;        /* in: lcem_want bits */
    unsigned hflags;      /* in: LCEM_HESS_PSD / LCEM_HESS_SCALAR (lcem/solver.h) */
    double *grad;         /* in: destination or NULL (the problem's scratch); out: where it is */
    double *hess;         /* in: destination or NULL (scratch); out: where it is */
    double total;         /* out: J, +INFINITY if inadmissible; includes the penalty */
    double penalty;       /* out: J, the penalty of weakly imposed edges (bc/weakbc.h):
                             minimised with the terms, in total, in no term */
    double term[LCEM_MAX_TERMS]; /* out: J per term (0 for disabled terms) */
    int admissible;       /* out: 0 if some element is inverted */
    int64_t bad_element;  /* out: the first inadmissible element, or -1 */
} lcem_prob_eval;

/* At the full configuration x (n_full): grad has n_full entries, hess the
 * full pattern's (lcem_prob_hessian_pattern(p, 0, ...)).  Scratch results
 * are valid until the next evaluation. */
int lcem_prob_eval_full(lcem_prob *p, const double *x, lcem_prob_eval *e, lcem_error *err);

/* At the free variables z (n_free; x = expand(z)): grad = Z^T dPi/dx
 * (n_free; zero where inadmissible), hess = Z^T H Z in the reduced pattern. */
int lcem_prob_eval_free(lcem_prob *p, const double *z, lcem_prob_eval *e, lcem_error *err);

/* The Hessian's pattern, built on first use: full (reduced = 0) or over
 * the free variables (reduced = 1, needs constraints).  Upper CSC. */
int lcem_prob_hessian_pattern(lcem_prob *p, int reduced, lcem_csc *csc, lcem_error *err);
/* 1 if that pattern has been built already (by any earlier request). */
int lcem_prob_hessian_built(const lcem_prob *p, int reduced);
/* hred (reduced pattern) = Z^T hfull Z (full pattern values). */
void lcem_prob_reduce_hessian(const lcem_prob *p, const double *hfull, double *hred);

/* 1 if every enabled term provides a Hessian. */
int lcem_prob_has_hessian(const lcem_prob *p);
/* The number of enabled terms, and the first enabled term without a
 * Hessian (its label), or NULL. */
int lcem_prob_enabled_terms(const lcem_prob *p);
const char *lcem_prob_term_without_hessian(const lcem_prob *p);

/* ---- the dof map -------------------------------------------------------- */

void lcem_prob_expand(const lcem_prob *p, const double *z, double *x);   /* x = x_p + Z z */
void lcem_prob_restrict(const lcem_prob *p, const double *x, double *z); /* z = free part of x */
void lcem_prob_reduce(const lcem_prob *p, const double *gx, double *gz); /* gz = Z^T gx */
void lcem_prob_apply(const lcem_prob *p, double *x);                     /* make A x = b */
void lcem_prob_hold_pins(lcem_prob *p, const double *x);                 /* lcem_dofmap_hold_pins */
/* lcem_prob_apply, and the strips of weakly imposed edges onto their
 * fitted curves (the start a new boundary or configuration gets). */
void lcem_prob_project(const lcem_prob *p, double *x);
/* 1 if the map imposes its prescribed edges weakly (bc/weakbc.h). */
int lcem_prob_weak(const lcem_prob *p);

/* ---- scales -------------------------------------------------------------- */

/* Lumped mass per free variable (n_free entries, m^2). */
const double *lcem_prob_mass_free(const lcem_prob *p);
/* The consistent mass over the free variables in the reduced pattern
 * (built on first use; needs the reduced pattern). */
int lcem_prob_mass_consistent(lcem_prob *p, const double **val, lcem_error *err);
/* sigma (N/m): lcem_prob_desc.stress_scale, else the largest stress scale
 * the terms declare (LCEM_PARAM_STRESS), else 1. */
double lcem_prob_stress_scale(const lcem_prob *p);
/* The stopping rule's gradient norm of a reduced gradient gz (lcem_problem.gnorm):
 * sqrt(sum (gz_k / sigma)^2 / m_k), divided by sigma before squaring so that
 * it neither underflows nor overflows for any sigma the schemas accept. */
double lcem_prob_gnorm(const lcem_prob *p, const double *gz);

/* The units a backend works in (solve/services.c nondimensionalises the
 * problem by them): a length L (m), the power of two nearest to
 * sqrt(l1 l2) of the reference rectangle, and a stress S (N/m), the power
 * of two nearest to sigma.  Energies are then in S L^2 (J), gradients in
 * S L (N), Hessians in S (N/m).  Powers of two, so that scaling by them is
 * exact (no rounding) and a problem in SI units maps to O(1) numbers
 * whatever its units. */
void lcem_prob_units(const lcem_prob *p, double *length, double *stress);

/* ---- reactions ----------------------------------------------------------- */

/* Total force (N) each prescribed edge exerts on the sheet at x, in its
 * reaction slot (lcem_owner_slot; the others 0): the gradient at the
 * constrained coordinates.  LCEM_ERR_NUMERIC if x is
 * inadmissible. */
int lcem_prob_reactions(lcem_prob *p, const double *x, double total[LCEM_NREACTION][3], lcem_error *err);
/* The same from a full-space backend's constraint multipliers (Ipopt's
 * convention grad Pi + A^T lambda = 0), plus the force of weakly imposed
 * edges at x (they have no rows, hence no multipliers). */
void lcem_prob_reactions_from_multipliers(const lcem_prob *p, const double *x, const double *mult,
                                          double total[LCEM_NREACTION][3]);

/* ---- for tests and benchmarks -------------------------------------------- */

/* The assembler view (mesh, tables, terms, full pattern if built). */
void lcem_prob_assembler(const lcem_prob *p, lcem_assembler *a);
/* The full pattern and the reduced one (built on demand; NULL on error). */
const lcem_pattern *lcem_prob_pattern(lcem_prob *p, lcem_error *err);
const lcem_reduced *lcem_prob_reduced(lcem_prob *p, lcem_error *err);

#endif
