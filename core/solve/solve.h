/*
 * core/solve/solve.h - minimising a scene's energy with a backend: the
 * options of a solve (with their schema), its result, checkpoints.
 *
 * Units: energies in J (N m), lengths in m, times in s.
 */
#ifndef LCEM_SOLVE_H
#define LCEM_SOLVE_H

#include "lcem/common.h"
#include "lcem/param.h"
#include "lcem/solver.h"
#include "scene/scene.h"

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
    int levels;          /* coarse-to-fine levels; 0 = the scene's (lcem_scene_opts.levels) */
    double coarse_gtol;  /* stopping bound of the coarse levels; 0 = gtol */
} lcem_solve_opts;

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
    LCEM_SOLVE_NKEYS
};
extern const lcem_param_spec lcem_solve_schema[LCEM_SOLVE_NKEYS];

/* Copy the numeric keys of validated values (schema order) into o
 * (gtol, ftol, max_iter, max_evals, max_time, levels, coarse_gtol);
 * levels and coarse_gtol only where given[k] (else 0: the defaults). */
void lcem_solve_opts_set(lcem_solve_opts *o, const lcem_param_value v[LCEM_SOLVE_NKEYS],
                         const unsigned char given[LCEM_SOLVE_NKEYS]);

/* Check o against the schema's ranges ("solve: 'gtol' = 0 is out of range
 * (0, inf] ..."); 0 in levels and coarse_gtol means "the default". */
int lcem_solve_opts_check(const lcem_solve_opts *o, lcem_error *err);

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

/* A readable name of a solver status ("converged (gradient)", ...). */
const char *lcem_status_name(int status);

#endif
