/*
 * core/scene/scene.h - a scene: mesh + quadrature + energy terms + boundary
 * conditions + the current configuration.  This is the C API the Lua
 * bindings drive; it owns everything it creates, including its problem
 * object (problem/problem.h), through which every evaluation goes.  The
 * scene's struct is private to scene.c: other modules use the functions
 * below.
 *
 * Units: lengths in m, energies in J (N m), forces in N.
 */
#ifndef LCEM_SCENE_H
#define LCEM_SCENE_H

#include "bc/constraints.h" /* lcem_curve_cb */
#include "fem/mesh.h"
#include "fem/sample.h"
#include "fem/tables.h"
#include "fem/term.h" /* LCEM_MAX_TERMS */
#include "lcem/common.h"
#include "lcem/energy.h"
#include "lcem/param.h"
#include "lcem/solver.h"
#include "problem/problem.h"
#include "fem/loop/trimesh.h"

typedef struct lcem_scene lcem_scene;

/* The ranges lcem accepts (docs/robustness.md): a side of the sheet from
 * 1 nm to 1 km, and a stress scale within the range of a membrane's mu t. */
#define LCEM_SCENE_SIZE_MIN 1e-9
#define LCEM_SCENE_SIZE_MAX 1e3
#define LCEM_SCENE_STRESS_MIN 1e-6
#define LCEM_SCENE_STRESS_MAX 1e9

/* Scene settings.  Defaults (LCEM_SCENE_OPTS_DEFAULT): the paper's sheet
 * 10 mm x 4 mm on 400 x 160 cells, degree-4 quadrature, all cores.  The
 * schema of these settings (keys, ranges, docs) is lcem_scene_schema. */
typedef struct lcem_scene_opts {
    double size[2];      /* l1, l2: reference rectangle (m) */
    int cells[2];        /* nx, ny squares, each split into two triangles */
    int quad_degree;     /* exactness degree of the triangle rule: 2, 4, 6, 8 ... */
    int threads;         /* assembly threads; 0 = one per core */
    double stress_scale; /* sigma of the stopping rule (N/m); 0 = the largest
                            stress scale the terms declare (LCEM_PARAM_STRESS),
                            or 1 N/m if none */
    int levels;          /* coarse-to-fine levels of a solve that does not say
                            (lcem_solve_opts.levels = 0); 1 = none */
    int pin;             /* 1: pin the six rigid-body motions (lcem_scene_set_pinning) */
    int gauge;           /* LCEM_GAUGE_*: how a sheet with no prescribed edge and
                            no pin loses its rigid-body motions */
    int impose;          /* how prescribed edges are imposed: LCEM_IMPOSE_STRONG
                            (constraint rows) or _WEAK (a penalty; bc/constraints.h) */
} lcem_scene_opts;

/* The gauge of a free sheet (bc/gauge.h, docs/boundary.md "Gauge"): MEAN
 * holds the 3-2-1 pins where the sheet is during a solve, then places the
 * result with zero mean displacement and rotation (needs rigid-invariant
 * terms); PINS is pin = true (the pins at the reference); NONE leaves the
 * rigid motions free. */
enum { LCEM_GAUGE_MEAN = 0, LCEM_GAUGE_PINS = 1, LCEM_GAUGE_NONE = 2 };

#define LCEM_SCENE_OPTS_DEFAULT                                                                     \
    {.size = {10e-3, 4e-3}, .cells = {400, 160}, .quad_degree = 4, .threads = 0, .stress_scale = 0.0, \
     .levels = 1, .pin = 0, .gauge = LCEM_GAUGE_MEAN, .impose = LCEM_IMPOSE_STRONG}

/* The schema of a scene description: every key a front end accepts, in
 * this order.  SIZE, CELLS, TERMS and BOUNDARY are structured (kind
 * LCEM_PARAM_ANY: the front end reads them); the others map to fields of
 * lcem_scene_opts (lcem_scene_opts_set).  lcem_scene_create checks its
 * opts against the same ranges. */
enum lcem_scene_key {
    LCEM_SCENE_SIZE,
    LCEM_SCENE_CELLS,
    LCEM_SCENE_QUADRATURE,
    LCEM_SCENE_THREADS,
    LCEM_SCENE_STRESS_SCALE,
    LCEM_SCENE_PIN,
    LCEM_SCENE_GAUGE,
    LCEM_SCENE_LEVELS,
    LCEM_SCENE_IMPOSE,
    LCEM_SCENE_TERMS,
    LCEM_SCENE_BOUNDARY,
    LCEM_SCENE_MESH,
    LCEM_SCENE_NKEYS
};
extern const lcem_param_spec lcem_scene_schema[LCEM_SCENE_NKEYS];

/* Copy the scalar keys of validated values (schema order) into o. */
void lcem_scene_opts_set(lcem_scene_opts *o, const lcem_param_value v[LCEM_SCENE_NKEYS]);

/* Check o against the schema's ranges, the mesh size limit and the levels
 * (lcem_levels_check); "scene: 'threads' = 100 is out of range [0, 64] ...". */
int lcem_scene_opts_check(const lcem_scene_opts *o, lcem_error *err);

/* Can a solve run coarse-to-fine on `levels` levels from `cells`?  Every
 * level must be a mesh: cells divisible by 2^(levels-1); and (refinement
 * being exact only for the flat parametrisation the transfers use) the
 * reference must be flat.  LCEM_ERR_INVALID naming levels and cells. */
int lcem_levels_check(int levels, const int cells[2], int flat, lcem_error *err);

/* Callbacks from the scene into the user (Lua).  They return 0, or a
 * negative code with err filled; they must not longjmp.  The edge curves
 * are lcem_curve_cb (bc/constraints.h): the point at arc length s. */
typedef int (*lcem_field_fn)(void *ud, const double X[2], double out[2], lcem_error *err);
typedef int (*lcem_map_fn)(void *ud, const double X[2], double out[3], lcem_error *err);

int lcem_scene_create(lcem_scene **out, const lcem_scene_opts *opts, lcem_error *err);
void lcem_scene_destroy(lcem_scene **s);

/* A scene on an unstructured planar triangle mesh (validated, z = 0):
 * Loop subdivision elements (fem/loop/loop.h, docs/loop.md).  Its control
 * points are the net's vertices (physical, then the ghost layer), its
 * quadrature the composite rule of fem/loop/loop_quad.h with
 * opts->quad_degree on regular elements.  btag: fem/loop/loop.h's boundary
 * tags, or NULL.  opts->size and cells are ignored: size becomes the
 * mesh's bounding box (read by what needs a length scale).  Edges are free
 * unless lcem_scene_set_mesh_boundary prescribes them (the four rectangle
 * edges do not exist; lcem_scene_set_edge refuses), the gauge as on the
 * rectangle (mean, pins: 3-2-1 pins at three physical
 * vertices, none).  What is not available on such a scene yet refuses with
 * LCEM_ERR_UNSUPPORTED naming the feature (lcem_scene_refuse_loop):
 * curved references, clones on rectangles (multigrid).  opts->levels = L
 * > 1 refines the given mesh L - 1 times (lcem_scene_loop_depth). */
int lcem_scene_create_loop(lcem_scene **out, const lcem_scene_opts *opts, const lcem_trimesh *phys, const int *btag,
                           lcem_error *err);
/* 1 if s is a scene on an unstructured mesh (lcem_scene_create_loop). */
int lcem_scene_is_loop(const lcem_scene *s);
/* LCEM_ERR_UNSUPPORTED "<feature> is not available on an unstructured mesh
 * yet" if s is a Loop scene, else LCEM_OK. */
int lcem_scene_refuse_loop(const lcem_scene *s, const char *feature, lcem_error *err);
/* A length of the discretisation (m): min(h1, h2) on the rectangle; on a
 * Loop scene the edge of the equilateral triangle of the mean element area. */
double lcem_scene_spacing(const lcem_scene *s);
/* The Loop net of a Loop scene (NULL otherwise; owned by the scene). */
struct lcem_loop_net;
const struct lcem_loop_net *lcem_scene_loop_net(const lcem_scene *s);

/* ---- energy terms ------------------------------------------------------ */

/* Add a term.  values: validated, in schema order (copied).  fields: for
 * each parameter of type FIELD2 whose value is a function, fields[k] and
 * field_ud[k] at the parameter's schema index k (NULL entries = constant);
 * the arrays may be NULL if no parameter is a function.  The callbacks are
 * called during this call (once per quadrature point) and again by
 * lcem_scene_clone for the clone's mesh: their user data must stay valid
 * until the term's parameters are replaced or the scene (and every clone)
 * is destroyed; the scene copies the two arrays.  label: the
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
/* The term's current parameter values, in the order of its schema
 * (ops->params, ops->n_params); owned by the scene, valid until the term's
 * parameters change.  NULL if there is no such term. */
const lcem_param_value *lcem_scene_term_values(const lcem_scene *s, int term);

/* ---- boundary conditions ----------------------------------------------- */

typedef enum lcem_edge { LCEM_EDGE_LEFT = 0, LCEM_EDGE_RIGHT, LCEM_EDGE_BOTTOM, LCEM_EDGE_TOP } lcem_edge;

/* The edges' names in lcem_edge order, NULL-terminated (a key list):
 * "left", "right", "bottom", "top". */
extern const char *const lcem_edge_names[5];

typedef enum lcem_bc_kind {
    LCEM_BC_FREE = 0,       /* natural boundary condition */
    LCEM_BC_POSITIONED = 1, /* the surface passes through gamma on the edge */
    LCEM_BC_CLAMPED = 2     /* and its slope across the edge is prescribed */
} lcem_bc_kind;

/* Prescribe an edge.  gamma(s): the point of the edge at reference arc
 * length s in [0, edge length] (s runs with X1 on bottom/top, with X2 on
 * left/right).  slope(s): for CLAMPED, the derivative dx/dn across the edge
 * along the reference inward-normal coordinate (NULL = the reference slope,
 * i.e. the unit inward direction).  Callbacks are called while the
 * constraints are built (lcem_scene_build_constraints, and in every clone,
 * lcem_scene_clone): their user data must outlive the scene and its clones.
 * Prescribing the same edge twice is an error. */
int lcem_scene_set_edge(lcem_scene *s, lcem_edge e, lcem_bc_kind kind, lcem_curve_cb gamma,
                        void *gamma_ud, lcem_curve_cb slope, void *slope_ud, lcem_error *err);

/* A new stage's curve for an edge (continuation of the boundary motion):
 * like lcem_scene_set_edge but replacing what the edge had.  The next
 * evaluation or solve rebuilds the constraints and moves the constrained
 * control points onto the new curve, keeping the free ones. */
int lcem_scene_replace_edge(lcem_scene *s, lcem_edge e, lcem_bc_kind kind, lcem_curve_cb gamma, void *gamma_ud,
                            lcem_curve_cb slope, void *slope_ud, lcem_error *err);

/* A Loop scene's boundary called name (for messages; lcem.scene's key):
 * the boundary edges whose net tags (fem/loop/loop.h's btag) are tags[],
 * positioned or clamped (fem/loop/loop_bc.h) with curve(X) the point of
 * the surface at the reference boundary point X and, clamped, slope(X)
 * its derivative dx/dnu along the reference's inward unit conormal (NULL:
 * nu itself, the reference's slope); LCEM_BC_FREE removes it.  replace = 0
 * refuses a name given already; any replace refuses a tag that another
 * boundary has.  Callbacks are called while the constraints are built;
 * their user data must outlive the scene.  With a prescribed boundary
 * there is no rigid mode and no gauge; pins are refused. */
int lcem_scene_set_mesh_boundary(lcem_scene *s, const char *name, int ntags, const int *tags, lcem_bc_kind kind,
                                 lcem_map_fn curve, void *curve_ud, lcem_map_fn slope, void *slope_ud, int replace,
                                 lcem_error *err);

/* Pin the six rigid-body motions of a sheet with no prescribed edge. */
int lcem_scene_set_pinning(lcem_scene *s, int on, lcem_error *err);

/* What edge e prescribes (its kind, curve and slope callbacks). */
const lcem_edge_spec *lcem_scene_edge(const lcem_scene *s, lcem_edge e);

/* Check that the prescribed edges describe a surface (scene_edges.c): each
 * curve moves with s, each clamped slope is non-zero and not along its
 * curve, and a clamped slope at a corner with another prescribed edge is
 * that edge's tangent there.  Calls the callbacks; LCEM_ERR_INVALID names
 * the edge, s and the vectors.  lcem_scene_build_constraints runs it. */
int lcem_scene_check_edges(const lcem_scene *s, lcem_error *err);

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
const double *lcem_scene_configuration(const lcem_scene *s); /* the same, read-only */
/* The reference control points (3 per point): flat, or the curved
 * reference of lcem_scene_set_reference. */
const double *lcem_scene_reference(const lcem_scene *s);
/* 1 if the reference is the flat rectangle (no lcem_scene_set_reference). */
int lcem_scene_is_flat(const lcem_scene *s);
/* The discretisation (read-only views, owned by the scene). */
const lcem_mesh *lcem_scene_mesh(const lcem_scene *s);
const lcem_tables *lcem_scene_tables(const lcem_scene *s);
const lcem_scene_opts *lcem_scene_options(const lcem_scene *s);
const double *lcem_scene_lumped(const lcem_scene *s); /* int B_node dA per control point (m^2) */
/* The kind of edge e (LCEM_BC_FREE if e is not an edge). */
lcem_bc_kind lcem_scene_edge_kind(const lcem_scene *s, lcem_edge e);
/* 1 if some edge is prescribed or the sheet is pinned (pin, or the mean
 * gauge's pins): no free rigid-body motion is left. */
int lcem_scene_has_support(const lcem_scene *s);
/* 1 if the mean gauge applies: gauge = MEAN, no pin, no prescribed edge. */
int lcem_scene_gauge_floats(const lcem_scene *s);
/* Mean gauge, before a solve: LCEM_ERR_INVALID naming the first enabled
 * term that reads positions or their derivatives (POS, GRAD, LAPX, D2X) and does not declare
 * LCEM_ENERGY_RIGID_INVARIANT (moving the sheet would change its energy);
 * then the pins hold the current configuration.  A no-op otherwise. */
int lcem_scene_gauge_begin(lcem_scene *s, lcem_error *err);
/* Mean gauge, after a solve: place the configuration (lcem_gauge_mean) and
 * let the pins hold it.  A no-op otherwise. */
void lcem_scene_gauge_place(lcem_scene *s);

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
    double penalty;                    /* J: the penalty of weakly imposed edges
                                          (bc/weakbc.h): minimised with the
                                          terms, but in neither term nor total */
} lcem_eval_result;

/* Evaluate the energies at the current configuration; grad (n_full, or
 * NULL) receives the full gradient dPi/dx (N). */
int lcem_scene_evaluate(lcem_scene *s, lcem_eval_result *res, double *grad, lcem_error *err);

/* Total reaction force (N) each prescribed edge or mesh boundary exerts on
 * the sheet at the current configuration, in its slot (the others 0): the gradient at the constrained coordinates, i.e.
 * A^T lambda with lambda the constraint multipliers. */
int lcem_scene_reactions(lcem_scene *s, double total[LCEM_NREACTION][3], lcem_error *err);

/* The name of reaction slot k (lcem_owner_slot): on the rectangle the
 * prescribed edge k's ("left", ...), on a mesh the k-th prescribed
 * boundary's (as lcem_scene_set_mesh_boundary named it); NULL if no
 * prescribed edge or boundary has that slot. */
const char *lcem_scene_reaction_name(const lcem_scene *s, int k);

/* The scene's problem object (borrowed, owned by the scene): its terms,
 * its constraints built if needed.  Valid until the scene's terms, edges
 * or reference change or the scene is destroyed. */
int lcem_scene_problem(lcem_scene *s, lcem_prob **p, lcem_error *err);

/* Sample the current configuration's limit surface and fields with `sub`
 * points per cell edge (fem/sample.h; flat references only). */
int lcem_scene_sample(lcem_scene *s, int sub, lcem_sample *out, lcem_error *err);

/* The same with the fields `what` asks for (lcem_sample_what). */
int lcem_scene_sample_lattice(lcem_scene *s, int sub, unsigned what, lcem_sample *out, lcem_error *err);

/* The current configuration and the fields `what` asks for at n reference
 * points X (n x 2, m) inside the sheet (lcem_sample_points). */
/* The limit surface of the control points ctrl (3 per control point, e.g.
 * a mode) at the points of lcem_scene_sample_lattice(s, sub, ...), in the
 * same order (x, the normal and x - X only). */
int lcem_scene_sample_control(lcem_scene *s, const double *ctrl, int sub, lcem_sample *out, lcem_error *err);
int lcem_scene_sample_points(lcem_scene *s, const double *X, int64_t n, unsigned what, lcem_sample *out,
                             lcem_error *err);

/* ---- copies on other meshes ------------------------------------------------ */

/* A new scene like s on `cells`: the same size, quadrature, threads, stress
 * scale and pinning; the same terms with their current parameters (field
 * callbacks evaluated anew on the clone's quadrature points) and enabled
 * flags; the same edges (the same curve callbacks; their user data must
 * outlive the clone); constraints built; the configuration flat.  This is
 * how coarse-to-fine continuation makes its levels.  The reference must be
 * flat (LCEM_ERR_UNSUPPORTED otherwise). */
int lcem_scene_clone(lcem_scene **out, const lcem_scene *s, const int cells[2], lcem_error *err);

/* Coarse-to-fine levels of a Loop scene.  A Loop scene made with
 * opts->levels = L has the given mesh refined L - 1 times exactly
 * (lcem_loop_net_refine) as its net: lcem_scene_loop_depth gives L - 1 (-1
 * on the rectangle).  lcem_scene_clone_loop makes a scene like s on the
 * given mesh refined depth <= lcem_scene_loop_depth(s) times: the same
 * options, gauge and terms as lcem_scene_clone copies them, and the same
 * prescribed boundaries (their curves and slopes, borrowed: s must outlive
 * the copy); constraints built; the configuration flat.  A level's refinement is the next level's
 * net, vertex for vertex (the coarse vertices keep their numbers). */
int lcem_scene_loop_depth(const lcem_scene *s);
/* A Loop scene's first quadrature point (reference X, m) into X: where a
 * parameter's single value is probed (create() of a term with a field);
 * X unchanged on the rectangle. */
void lcem_scene_probe_point(const lcem_scene *s, double X[2]);
int lcem_scene_clone_loop(lcem_scene **out, const lcem_scene *s, int depth, lcem_error *err);

/* Request that a running solve stop at its next report (async-signal-safe:
 * sets a flag); lcem_scene_interrupted reads it, lcem_scene_clear_interrupt
 * resets it (a solve does at its start). */
void lcem_scene_interrupt(lcem_scene *s);
int lcem_scene_interrupted(const lcem_scene *s);
void lcem_scene_clear_interrupt(lcem_scene *s);

#endif
