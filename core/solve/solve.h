/*
 * core/solve/solve.h - minimising a scene's energy: one stage of a
 * scenario, with the shared stopping rule, coarse-to-fine continuation,
 * checkpoints and restart.  This is what scene:solve{...} translates to;
 * a C program calls the same function.
 *
 * The library prints nothing: what a solve has to say (iterations, log
 * lines, finished levels) goes to the caller's event callback.
 *
 * Units: energies in J (N m), lengths in m, times in s.
 */
#ifndef LCEM_SOLVE_H
#define LCEM_SOLVE_H

#include <signal.h>

#include "lcem/common.h"
#include "lcem/param.h"
#include "lcem/solver.h"
#include "scene/scene.h"

#define LCEM_MAX_LEVELS 8

/* ---- events ------------------------------------------------------------------ */

typedef enum lcem_event_kind {
    LCEM_EVENT_ITERATE = 1, /* a backend's report (only with progress on) */
    LCEM_EVENT_LOG,         /* a line from a backend or from lcem: info (progress on) or warning */
    LCEM_EVENT_SOLVE_END,   /* a backend run ended (progress on): a progress line may be closed */
    LCEM_EVENT_LEVEL        /* a coarse level of a continuation ended (progress on) */
} lcem_event_kind;

typedef struct lcem_level_result lcem_level_result;

/* One event.  Strings and pointers are valid during the callback only. */
typedef struct lcem_event {
    lcem_event_kind kind;
    const char *stage;   /* the stage's name; for a coarse level "name (level k/N, NXxNY)" */
    /* ITERATE */
    long report;         /* 1 for the first report of a backend run */
    long iter, nevals;   /* the backend's counts */
    double f;            /* energy (J) */
    double gnorm;        /* the stopping rule's gradient norm */
    double step;         /* |dz| of the last step (m) */
    double wall;         /* s since the backend run started */
    /* LOG */
    int level;           /* 0 info, 1 warning */
    const char *text;
    /* LEVEL */
    const lcem_level_result *lv;
} lcem_event;

typedef void (*lcem_event_fn)(void *ud, const lcem_event *ev);

/* ---- options ------------------------------------------------------------------ */

typedef struct lcem_solve_opts {
    const lcem_solver_ops *backend;
    const lcem_param_value *backend_values; /* schema order */
    double gtol;      /* bound on the gradient norm (see lcem_problem.gnorm); default 1e-8 */
    double ftol;      /* bound on the relative energy change per iteration; 0 = off */
    long max_iter;    /* 0 = none */
    long max_evals;   /* 0 = none */
    double max_time;  /* s, 0 = none; the budget of all levels */
    const char *history_csv; /* NULL = none (the final level's iterations) */
    int progress;     /* 1: ITERATE, LEVEL, SOLVE_END and info LOG events; warnings always */
    const char *stage_name;  /* for messages, history and checkpoints */
    const char *checkpoint;  /* file written every checkpoint_every s during the
                                final level (atomically), or NULL */
    double checkpoint_every; /* s */
    int levels;          /* coarse-to-fine levels; 0 = the scene's (lcem_scene_opts.levels) */
    double coarse_gtol;  /* stopping bound of the coarse levels; 0 = gtol */
    const char *restart; /* a checkpoint: if it was taken in this stage (same name), the
                            stage starts from it, on its own mesh only; NULL = none */
    lcem_event_fn events;    /* NULL: no events */
    void *events_ud;
    const volatile sig_atomic_t *stop; /* a caller's flag (SIGINT): nonzero stops the
                                          solve at its next report or level; may be NULL */
    const char *origin;  /* where the stage was asked for ("scenario.lua:12"), for
                            messages; may be NULL */
    /* The second-order check and the saddle escape (secondorder.c,
     * escape.c; docs/backends.md "Second-order stops").  Zero-initialised
     * options give: check on (auto), escape on, LCEM_ESCAPE_DEFAULT
     * escapes, saddle_tol LCEM_SADDLE_TOL_DEFAULT, no mode file. */
    int second_order;    /* lcem_second_order_method; 0 = auto */
    int no_escape;       /* 1: a saddle stop is reported, not escaped */
    int max_escapes;     /* escapes per level; 0 = LCEM_ESCAPE_DEFAULT */
    double saddle_tol;   /* eigenvalues below -saddle_tol sigma / A are negative
                            (relative to the stress scale sigma over the sheet's
                            area A, N/m^3); 0 = LCEM_SADDLE_TOL_DEFAULT */
    const char *mode_file; /* a final saddle's unstable mode is written here
                              (.vtu: the sampled surface with a "saddle_mode"
                              point field; otherwise CSV); NULL = none */
} lcem_solve_opts;

/* Which eigen-solver the second-order check uses (the order of the
 * `second_order` choices "auto|shift-invert|lobpcg|off"). */
typedef enum lcem_second_order_method {
    LCEM_SO_AUTO = 0,         /* shift-invert, LOBPCG where it cannot run; LOBPCG
                                 with gradient differences when a term has no Hessian */
    LCEM_SO_SHIFT_INVERT = 1, /* H + tol M = LL^T certifies "no negative eigenvalue",
                                 then block Lanczos on that factor; else Lanczos on
                                 CHOLMOD factors of H - sigma M (secondorder.h) */
    LCEM_SO_LOBPCG = 2,       /* LOBPCG preconditioned by the reference operator's factor */
    LCEM_SO_OFF = 3           /* no check: a stop is reported as the backend made it */
} lcem_second_order_method;

#define LCEM_ESCAPE_DEFAULT 10
#define LCEM_ESCAPE_MAX 32
#define LCEM_SADDLE_TOL_DEFAULT 1e-6
#define LCEM_SO_K 4 /* eigenvalues of the check */

/* The schema of a solve description: every key a front end accepts, in
 * this order.  BACKEND is the backend's name (the front end looks it up),
 * OPTIONS its parameters (validated against the backend's own schema),
 * NAME the stage name, PROGRESS whether iterations are reported. */
enum lcem_solve_key {
    LCEM_SOLVE_BACKEND,
    LCEM_SOLVE_OPTIONS,
    LCEM_SOLVE_GTOL,
    LCEM_SOLVE_FTOL,
    LCEM_SOLVE_MAX_ITER,
    LCEM_SOLVE_MAX_EVALS,
    LCEM_SOLVE_MAX_TIME,
    LCEM_SOLVE_HISTORY,
    LCEM_SOLVE_NAME,
    LCEM_SOLVE_PROGRESS,
    LCEM_SOLVE_LEVELS,
    LCEM_SOLVE_COARSE_GTOL,
    LCEM_SOLVE_SECOND_ORDER,
    LCEM_SOLVE_ESCAPE,
    LCEM_SOLVE_MAX_ESCAPES,
    LCEM_SOLVE_SADDLE_TOL,
    LCEM_SOLVE_MODE,
    LCEM_SOLVE_NKEYS
};
extern const lcem_param_spec lcem_solve_schema[LCEM_SOLVE_NKEYS];

/* Copy the numeric keys of validated values (schema order) into o
 * (gtol, ftol, max_iter, max_evals, max_time, levels, coarse_gtol,
 * second_order, escape, max_escapes, saddle_tol, mode); levels and
 * coarse_gtol only where given[k] (else 0: the defaults). */
void lcem_solve_opts_set(lcem_solve_opts *o, const lcem_param_value v[LCEM_SOLVE_NKEYS],
                         const unsigned char given[LCEM_SOLVE_NKEYS]);

/* Check o against the schema's ranges ("solve: 'gtol' = 0 is out of range
 * (0, inf] ..."); 0 in levels and coarse_gtol means "the default". */
int lcem_solve_opts_check(const lcem_solve_opts *o, lcem_error *err);

/* ---- results -------------------------------------------------------------------- */

/* The second-order check at a stop (secondorder.c): the smallest
 * eigenvalues of the constrained Hessian, H v = lam M v in the lumped-mass
 * metric (stability.h), and what they say. */
typedef struct lcem_second_order {
    int checked;            /* 1: the check ran at this point */
    int method;             /* lcem_second_order_method used (SHIFT_INVERT or LOBPCG) */
    char method_name[96];   /* e.g. "shift-invert Lanczos (CHOLMOD)", "LOBPCG, reference-operator
                               factor", "LOBPCG, gradient differences (term 'x' has no Hessian)" */
    char note[200];         /* why this method, or why no check ran */
    int k;                  /* eigenvalues computed (<= LCEM_SO_K) */
    double lam[LCEM_SO_K];  /* N/m^3, ascending */
    double tol;             /* N/m^3: lam < -tol is negative: max(saddle_tol sigma / A,
                               the Hessian's rounding 1e-12 G) */
    int index;              /* negative eigenvalues among the k (k: at least k) */
    int certain;            /* 1: converged eigenvalues, or a negative Rayleigh quotient
                               (which proves negative curvature); 0: a bound only */
    int minimum;            /* 1: no negative eigenvalue and certain */
    int deflated;           /* the six rigid-body motions were taken out (no support) */
    int positive_definite;  /* H factored at sigma = 0 (shift-invert only) */
    double time;            /* s */
    int certified;          /* 1: H + tol_phys M had a Cholesky factor (shift-invert):
                               proven that no eigenvalue lies below -certified_bound */
    double certified_bound; /* N/m^3: tol_phys (saddle_tol sigma / A) plus the
                               factorisation's rounding bound (stability.h); 0 if not certified */
} lcem_second_order;

/* One saddle escape (escape.c): a step along an unstable mode. */
typedef struct lcem_escape_event {
    long iteration;         /* iterations of the level before the escape */
    double lambda;          /* N/m^3, the eigenvalue of the mode followed */
    int mode;               /* its position among the check's eigenvalues (0 = lowest) */
    int sign;               /* +1 or -1: the direction taken */
    double step;            /* m: the largest control-point displacement of the step */
    double f_before, f_after; /* J */
    long evaluations;       /* energy evaluations of its line search */
} lcem_escape_event;

/* One mesh level of a solve (coarsest first; one entry without continuation). */
struct lcem_level_result {
    int cells[2];
    int skipped;          /* 1: not solved, the time budget was spent */
    int status;           /* lcem_solver_status of its backend run (0 if skipped) */
    long iterations, evaluations, hessians;
    double gtol;          /* its stopping bound */
    double wall_time;     /* s, its backend run */
    double energy;        /* J at its final point (NaN if skipped before the final level) */
    char message[256];    /* the backend's message */
    int elements;         /* a Loop scene's level: its triangles (cells are 0 0); 0 on the rectangle */
};

/* Where the wall time of a level's backend runs went: each host service
 * the backend calls is timed around the call (wall clock; the gradients'
 * process CPU time too), so that the backend's own work - its line search
 * logic, vector operations, factorisations of its own - is the level's
 * wall time minus these sums and minus `review`.  An evaluation is one
 * energy call of the backend or of the monitor's report (for the history
 * row), with or without a gradient; the gradients of matrix-free Hessian
 * products are in hess_setup / hess_apply, not here.  What one gradient
 * costs in this run is gradient_time / gradients. */
typedef struct lcem_solve_timing {
    long gradients;        /* energy + gradient evaluations */
    double gradient_time;  /* s, wall, in them */
    double gradient_cpu;   /* s, process CPU (all threads), in them */
    long energies;         /* energy-only evaluations */
    double energy_time;    /* s, wall */
    long hessians;         /* Hessian-model assemblies (hessian, hessian_full, hess_setup) */
    double hessian_time;   /* s */
    long hess_applies;     /* hess_apply products */
    double hess_apply_time;
    long precond_setups;   /* multigrid set-ups (each with its level-0 assembly
                              unless hess_setup's is reused, and the hierarchy
                              on the first) */
    double precond_setup_time;
    long precond_applies;  /* multigrid cycles */
    double precond_apply_time;
    double review_time;    /* s after the backend returned: the point's energy,
                              the stall review, the second-order check, escapes */
    double history_start;  /* s from the call's start to the final level's clock
                              start (its history's wall_s = 0): the problem's set-up
                              (patterns, constraints), and with levels the coarse
                              levels and the transfers before it */
} lcem_solve_timing;

typedef struct lcem_solve_result {
    lcem_solver_result solver; /* the final level's: status, counts, message */
    lcem_eval_result energy;   /* at the final point */
    double wall_time;          /* s: the final level's backend run, or with
                                  levels the whole call (transfers included) */
    long history_rows;
    double reaction[LCEM_NREACTION][3]; /* total force each prescribed edge or mesh
                                  boundary exerts on the sheet (N), by slot
                                  (lcem_scene_reaction_name) */
    int have_reaction;         /* 0 if the final level was skipped */
    long inadmissible;         /* evaluations at inadmissible points (+inf: an
                                  inverted element) the backend had to back off from */
    int n_levels;              /* mesh levels, coarsest first */
    lcem_level_result level[LCEM_MAX_LEVELS];
    long total_iterations, total_evaluations, total_hessians; /* over all levels */
    int restarted;             /* 1: the stage started from opts.restart */
    long restart_iteration;    /* the checkpoint's iteration */
    /* of the final level: */
    lcem_second_order second_order; /* the check at the final point */
    int n_escapes;             /* saddle escapes made */
    lcem_escape_event escape[LCEM_ESCAPE_MAX];
    int backend_runs;          /* backend runs (1 + escapes that led to a run) */
    double gnorm_floor;        /* the measured rounding floor of the gradient norm
                                  where the stop was checked (0: not measured) */
    double fnoise;             /* the energy's measured rounding noise there (J; 0: not measured) */
    lcem_solve_timing timing;  /* the final level's: where its wall time went */
} lcem_solve_result;

/* Solve one stage: restart if opts.restart names this stage, then the
 * coarse levels (each a lcem_scene_clone of s on cells / 2^k, the coarsest
 * from the quasi-interpolant of s's surface, each next one from the exact
 * refinement of the previous, at coarse_gtol, within the shared time
 * budget), then the backend on s itself from the exact refinement of the
 * last coarse level with s's constraints applied.  The backend's best point
 * becomes s's configuration, also on failure.
 *
 * Returns the final status: positive (converged, stopped: a limit, the
 * stop flag - LCEM_STOP_INTERRUPTED - or LCEM_STOP_TIME when the budget
 * went on the coarse levels), a negative backend status (-20 .. -23, r
 * filled: the best point is kept), or a negative lcem error (-1 .. -8, err
 * filled; a level or a callback failed). */
int lcem_scene_solve(lcem_scene *s, const lcem_solve_opts *o, lcem_solve_result *r, lcem_error *err);

/* ---- checkpoints -------------------------------------------------------------- */

/* The control points of a running stage, with the mesh and the stage name,
 * written atomically (temp file + rename).  Reading checks the mesh and the
 * numbers; stage (optional, >= 128 bytes) receives the stage name; x
 * (3 per control point) receives the configuration. */
int lcem_checkpoint_write(const lcem_scene *s, const char *path, const char *stage, long iteration,
                          const double *x, lcem_error *err);
int lcem_checkpoint_read(const lcem_scene *s, const char *path, char *stage, size_t stage_size, long *iteration,
                         double *x, lcem_error *err);

/* The checkpoint's header alone (no scene needed): its stage name (into
 * stage, >= 128 bytes), iteration and mesh cells (either may be NULL);
 * LCEM_ERR_IO / LCEM_ERR_INVALID if it is missing or not a checkpoint. */
int lcem_checkpoint_peek(const char *path, char *stage, size_t stage_size, long *iteration, int cells[2],
                         lcem_error *err);

/* If the checkpoint at path was taken in `stage`, set s's configuration to
 * it (constraints applied) and *resumed = 1; otherwise leave s as it is and
 * *resumed = 0.  An unreadable or foreign checkpoint is an error. */
int lcem_scene_restart(lcem_scene *s, const char *path, const char *stage, int *resumed, long *iteration,
                       lcem_error *err);

/* ---- transfers between mesh levels ------------------------------------------------ */

/* Set fine's control points to the exact refinement of coarse's current
 * ones, then impose fine's constraints (the fine edge fit differs from the
 * coarse one by O(h^4); the free part is kept).  fine has 2 nx x 2 ny cells
 * of the same rectangle (fem/refine.h). */
int lcem_scene_refine_from(lcem_scene *fine, const lcem_scene *coarse, lcem_error *err);

/* Loop scenes: fine's control points = P coarse's, P the exact refinement
 * of coarse's net (lcem_loop_net_refine), then fine's constraints; fine is
 * coarse's net refined once (lcem_scene_clone_loop), LCEM_ERR_INVALID if
 * the counts differ.  The limit surface is coarse's, to round-off. */
int lcem_scene_loop_prolong(lcem_scene *fine, const lcem_scene *coarse, lcem_error *err);

/* Can s run coarse-to-fine on `levels` levels?  The rectangle:
 * lcem_levels_check on its cells; a Loop scene: levels <= its depth + 1
 * (the given mesh is the coarsest). */
int lcem_scene_levels_check(const lcem_scene *s, int levels, lcem_error *err);

/* Set dst's configuration to the box-spline quasi-interpolant (on dst's
 * mesh) of src's current limit surface, then impose dst's constraints: the
 * start of the coarsest level.  Both scenes must cover the same rectangle
 * and have flat references. */
int lcem_scene_interpolate_from(lcem_scene *dst, const lcem_scene *src, lcem_error *err);

#endif
