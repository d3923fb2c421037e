/*
 * core/scene/scene.h - a scene: mesh + quadrature + energy terms + boundary
 * conditions + the current configuration.  This is the C API the Lua
 * bindings drive; it owns everything it creates.
 *
 * Units: lengths in m, energies in J (N m), forces in N.
 */
#ifndef LCEM_SCENE_H
#define LCEM_SCENE_H

#include "lcem/common.h"
#include "lcem/energy.h"
#include "lcem/solver.h"

#ifndef LCEM_MAX_TERMS
#define LCEM_MAX_TERMS 16 /* energy terms per scene */
#endif

typedef struct lcem_scene lcem_scene;

/* Scene settings.  Defaults (use LCEM_SCENE_OPTS_DEFAULT): the paper's sheet
 * 10 mm x 4 mm on 400 x 160 cells, degree-4 quadrature, all cores. */
typedef struct lcem_scene_opts {
    double size[2];      /* l1, l2: reference rectangle (m) */
    int cells[2];        /* nx, ny squares, each split into two triangles */
    int quad_degree;     /* exactness degree of the triangle rule: 2, 4, 6, 8 ... */
    int threads;         /* assembly threads; 0 = one per core */
    double stress_scale; /* sigma of the stopping rule (N/m); 0 = the largest
                            mu_t among the terms, or 1 N/m if none */
} lcem_scene_opts;

#define LCEM_SCENE_OPTS_DEFAULT {{10e-3, 4e-3}, {400, 160}, 4, 0, 0.0}

/* Callbacks from the scene into the user (Lua).  They return 0, or a
 * negative code with err filled; they must not longjmp. */
typedef int (*lcem_field_fn)(void *ud, const double X[2], double out[2], lcem_error *err);
typedef int (*lcem_curve_fn)(void *ud, double s, double out[3], lcem_error *err);
typedef int (*lcem_map_fn)(void *ud, const double X[2], double out[3], lcem_error *err);

int lcem_scene_create(lcem_scene **out, const lcem_scene_opts *opts, lcem_error *err);
void lcem_scene_destroy(lcem_scene **s);

/* ---- energy terms ------------------------------------------------------ */

/* Add a term.  values: validated, in schema order (copied).  fields: for
 * each parameter of type FIELD2 whose value is a function, fields[k] and
 * field_ud[k] at the parameter's schema index k (NULL entries = constant);
 * the arrays may be NULL if no parameter is a function.  The callbacks are
 * called during this call only (once per quadrature point).  label: the
 * name reported in energies (default: ops->name); copied.  Returns the term
 * index (>= 0) or a negative error. */
int lcem_scene_add_term(lcem_scene *s, const char *label, const lcem_energy_ops *ops,
                        const lcem_param_value *values, const lcem_field_fn *fields,
                        void *const *field_ud, lcem_error *err);

/* Replace a term's parameter values (a new stage); same conventions. */
int lcem_scene_set_term_params(lcem_scene *s, int term, const lcem_param_value *values,
                               const lcem_field_fn *fields, void *const *field_ud,
                               lcem_error *err);

/* Enable or disable a term for the following evaluations (default on). */
int lcem_scene_enable_term(lcem_scene *s, int term, int on, lcem_error *err);

int lcem_scene_term_count(const lcem_scene *s);
/* 1 if the term is enabled (lcem_scene_enable_term), 0 if not or no such term. */
int lcem_scene_term_enabled(const lcem_scene *s, int term);
const char *lcem_scene_term_label(const lcem_scene *s, int term);
const lcem_energy_ops *lcem_scene_term_ops(const lcem_scene *s, int term);

/* ---- boundary conditions ----------------------------------------------- */

typedef enum lcem_edge { LCEM_EDGE_LEFT = 0, LCEM_EDGE_RIGHT, LCEM_EDGE_BOTTOM, LCEM_EDGE_TOP } lcem_edge;

typedef enum lcem_bc_kind {
    LCEM_BC_FREE = 0,       /* natural boundary condition */
    LCEM_BC_POSITIONED = 1, /* the surface passes through gamma on the edge */
    LCEM_BC_CLAMPED = 2     /* and its slope across the edge is prescribed */
} lcem_bc_kind;

/* Prescribe an edge.  gamma(s): the point of the edge at reference arc
 * length s in [0, edge length] (s runs with X1 on bottom/top, with X2 on
 * left/right).  slope(s): for CLAMPED, the derivative dx/dn across the edge
 * along the reference inward-normal coordinate (NULL = the reference slope,
 * i.e. the unit inward direction).  Callbacks are called during
 * lcem_scene_build_constraints only.  Prescribing the same edge twice is an
 * error. */
int lcem_scene_set_edge(lcem_scene *s, lcem_edge e, lcem_bc_kind kind, lcem_curve_fn gamma,
                        void *gamma_ud, lcem_curve_fn slope, void *slope_ud, lcem_error *err);

/* A new stage's curve for an edge (continuation of the boundary motion):
 * like lcem_scene_set_edge but replacing what the edge had.  The next
 * evaluation or solve rebuilds the constraints and moves the constrained
 * control points onto the new curve, keeping the free ones. */
int lcem_scene_replace_edge(lcem_scene *s, lcem_edge e, lcem_bc_kind kind, lcem_curve_fn gamma, void *gamma_ud,
                            lcem_curve_fn slope, void *slope_ud, lcem_error *err);

/* Pin the six rigid-body motions of a sheet with no prescribed edge. */
int lcem_scene_set_pinning(lcem_scene *s, int on, lcem_error *err);

/* Build A x = b and the elimination from the edges set so far (calls the
 * curve callbacks).  Called implicitly by evaluate/solve if needed; call it
 * explicitly to get errors early.  Calling it again rebuilds (new curves). */
int lcem_scene_build_constraints(lcem_scene *s, lcem_error *err);

/* Sizes of the discrete problem and the state of its constraints. */
typedef struct lcem_scene_counts {
    int64_t control_points;  /* including the ghost ring */
    int64_t unknowns;        /* 3 per control point */
    int64_t free;            /* after eliminating the constraints */
    int64_t constraints;     /* rows of A x = b */
    int64_t quad_points;     /* per evaluation */
    int quad_degree;         /* exactness degree of the rule in use */
    double residual;         /* max |A x - b| at the current configuration (m) */
    double corner_mismatch;  /* largest disagreement dropped at corners (m) */
} lcem_scene_counts;

/* Fill c (builds the constraints if needed). */
int lcem_scene_counts_get(lcem_scene *s, lcem_scene_counts *c, lcem_error *err);

/* ---- configuration ------------------------------------------------------ */

/* Number of control points (including the ghost ring) and the coordinates
 * (3 per point), owned by the scene. */
int64_t lcem_scene_ncontrol(const lcem_scene *s);
double *lcem_scene_x(lcem_scene *s);

/* Set the control points from a map X -> x(X) of the reference point, by the
 * box-spline quasi-interpolant (exact for polynomials of degree <= 3), then
 * impose the constraints.  f == NULL: the flat reference x = (X1, X2, 0). */
int lcem_scene_set_configuration(lcem_scene *s, lcem_map_fn f, void *ud, lcem_error *err);

/* A curved reference surface: X(theta) for theta in the flat rectangle
 * (the map from the parameter point to the reference position in space),
 * by the same quasi-interpolant.  Fbar, Cbar and lap x are then taken on that
 * surface (A_alpha, A^alpha, the curvilinear terms of (B.2)); energies are
 * per unit reference AREA of the curved sheet.  Resets the configuration to
 * the reference.  Output sampling (sample.h) supports flat references only. */
int lcem_scene_set_reference(lcem_scene *s, lcem_map_fn f, void *ud, lcem_error *err);

/* Make the current control points satisfy A x = b exactly (keeps the free
 * part, resets fixed and dependent points). */
int lcem_scene_apply_constraints(lcem_scene *s, lcem_error *err);

/* ---- evaluation --------------------------------------------------------- */

typedef struct lcem_eval_result {
    double total;                      /* J */
    double term[LCEM_MAX_TERMS];       /* J, per term in order of addition */
    double gnorm;                      /* stopping-rule gradient norm, if asked */
    int admissible;                    /* 0 if some element is inverted */
} lcem_eval_result;

/* Evaluate the energies at the current configuration; grad (n_full, or
 * NULL) receives the full gradient dPi/dx (N). */
int lcem_scene_evaluate(lcem_scene *s, lcem_eval_result *res, double *grad, lcem_error *err);

/* ---- minimisation ------------------------------------------------------- */

typedef struct lcem_solve_opts {
    const lcem_solver_ops *backend;
    const lcem_param_value *backend_values; /* schema order */
    double gtol;      /* bound on the gradient norm (see lcem_problem.gnorm); default 1e-8 */
    double ftol;      /* bound on the relative energy change per iteration; 0 = off */
    long max_iter;    /* 0 = none */
    long max_evals;   /* 0 = none */
    double max_time;  /* s, 0 = none */
    const char *history_csv; /* NULL = none */
    int progress;     /* 0 quiet, 1 progress on stderr */
    const char *stage_name;  /* for messages and history */
    const char *checkpoint;  /* file written every checkpoint_every s during the
                                solve (atomically), or NULL */
    double checkpoint_every; /* s */
} lcem_solve_opts;

/* Checkpoints: the control points of a running stage, with the mesh and the
 * stage name, written atomically (temp file + rename).  Loading checks the
 * mesh; stage (optional, >= 128 bytes) receives the stage name. */
int lcem_scene_write_checkpoint(lcem_scene *s, const char *path, const char *stage, long iteration,
                                const double *x, lcem_error *err);
int lcem_scene_read_checkpoint(lcem_scene *s, const char *path, char *stage, size_t stage_size, long *iteration,
                               lcem_error *err);

typedef struct lcem_solve_result {
    lcem_solver_result solver; /* status, counts, message */
    lcem_eval_result energy;   /* at the final point */
    double wall_time;          /* s */
    long history_rows;
    double reaction[4][3];     /* total force each edge exerts on the sheet (N),
                                  edges in lcem_edge order */
    long inadmissible;         /* evaluations at inadmissible points (+inf: an
                                  inverted element) the backend had to back off from */
} lcem_solve_result;

int lcem_scene_solve(lcem_scene *s, const lcem_solve_opts *o, lcem_solve_result *r, lcem_error *err);

/* Total reaction force (N) each prescribed edge exerts on the sheet at the
 * current configuration: the gradient at the constrained coordinates, i.e.
 * A^T lambda with lambda the constraint multipliers. */
int lcem_scene_reactions(lcem_scene *s, double total[4][3], lcem_error *err);

/* A readable name of a solver status ("converged (gradient)", ...). */
const char *lcem_status_name(int status);

/* Request that a running solve stop at its next report (async-signal-safe:
 * sets a flag). */
void lcem_scene_interrupt(lcem_scene *s);

#endif
