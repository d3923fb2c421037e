/*
 * core/io/record.h - the record of a run: the declared parameters, every
 * scene and every solve with its levels, energies, reactions and
 * stability; and the JSON summary written from it (docs/json.md).
 *
 * The record is plain data, filled by whoever runs the scenario (the Lua
 * binding, or a C program) with the helpers below from the core's own
 * results, and written by lcem_record_write_json.  Arrays are owned by the
 * record (lcem_run_record_free).
 */
#ifndef LCEM_RECORD_H
#define LCEM_RECORD_H

#include "lcem/common.h"
#include "lcem/param.h"
#include "scene/scene.h"
#include "solve/solve.h"


typedef struct lcem_rec_param {
    char key[64];
    char type;           /* 'n' number, 'i' integer, 'b' boolean, 's' string */
    double num;
    long long integer;   /* also the boolean (0/1) */
    char str[256];
    int overridden;      /* 1 if set by --set */
    char doc[256];
} lcem_rec_param;

typedef struct lcem_rec_energy {
    int nterms;
    char label[LCEM_MAX_TERMS][64];
    double term[LCEM_MAX_TERMS]; /* J */
    int enabled[LCEM_MAX_TERMS];
    double total;                /* J */
    double gnorm;
    int admissible;
} lcem_rec_energy;

#define LCEM_REC_MAX_MBND 16    /* named boundaries of an unstructured mesh kept in the record */
#define LCEM_REC_MAX_VALENCE 16 /* LCEM_TRIMESH_MAX_VALENCE, which the net's valences respect too */

typedef struct lcem_rec_scene {
    double size[2];
    int cells[2];
    int quad_degree, threads;
    double stress_scale;
    long long nodes, dofs, elements;
    int nterms;
    char term_label[LCEM_MAX_TERMS][64];
    char term_plugin[LCEM_MAX_TERMS][64];
    char boundary[4][400]; /* "free", "positioned 'arc' (scenario.lua:7)", ... */
    int bc_kind[4];        /* lcem_bc_kind, lcem_edge order */
    int pin;
    char gauge[8];           /* "mean", "pins" or "none": what removes the rigid motions of a free sheet */
    int impose;              /* LCEM_IMPOSE_*: how prescribed edges are imposed */
    /* an unstructured mesh (lcem_scene_is_loop; cells are then 0 0) */
    int loop;
    char mesh_source[256];   /* what made it: "file sheet.msh", "disc radius = 0.002 m, h = 0.00025 m"
                                (lcem_record_set_mesh_source), or "" */
    int refinements;         /* exact Loop refinements of the given mesh (levels - 1) */
    long long valence[LCEM_REC_MAX_VALENCE + 1]; /* physical vertices by their valence in the net,
                                                    the extraordinary ones (valence != 6) only */
    /* its named boundaries (lcem_record_add_mesh_boundary): the first
     * LCEM_REC_MAX_MBND, and how many more there were */
    int n_mbnd, mbnd_more;
    char mbnd_name[LCEM_REC_MAX_MBND][128];
    char mbnd_desc[LCEM_REC_MAX_MBND][400]; /* as boundary[] */
} lcem_rec_scene;

/* One mesh level of a coarse-to-fine solve (scene:solve{levels = N}). */
typedef struct lcem_rec_level {
    int cells[2];
    char status[32];         /* lcem_solver_status_key (util/lcem_status.h), or "skipped" (no time left), "checked" */
    long iterations, evaluations, hessians;
    double gtol;             /* the level's stopping rule (relative gradient norm) */
    double wall_time;        /* s, this level's solve */
    double energy;           /* J, total at the level's final point */
    int elements;            /* an unstructured mesh's level: its triangles (cells 0 0); else 0 */
} lcem_rec_level;

typedef struct lcem_rec_solve {
    int scene;               /* index into lcem_run_record.scenes */
    char stage[128];
    char backend[64];
    const lcem_param_spec *opt_spec; /* plugin-owned, static */
    size_t n_opts;
    lcem_param_value opts[32];       /* first n_opts (schema order); ENUM names in opt_enum */
    char opt_enum[32][64];
    double gtol, ftol, max_time;
    long max_iter, max_evals;
    char history[256];
    char status[32];         /* lcem_solver_status_key (util/lcem_status.h), or "failed", "interrupted", "checked" */
    int code;                /* lcem_solver_status or the lcem error code */
    long iterations, evaluations, hessians; /* of the final (finest) level */
    double wall_time;        /* s, all levels and the transfers between them */
    int n_levels;            /* mesh levels, coarsest first (1 = no continuation) */
    lcem_rec_level level[LCEM_MAX_LEVELS];
    long total_iterations, total_evaluations, total_hessians; /* over all levels */
    lcem_rec_energy energy;
    int check_bad;           /* check mode: failed comparisons */
    double reaction[LCEM_NREACTION][3]; /* total force of each edge or mesh boundary on the sheet (N), by slot */
    char reaction_name[LCEM_NREACTION][64]; /* the slot's name (lcem_scene_reaction_name), "" if none */
    int have_reaction;
    int n_stability;         /* eigenvalues recorded by scene:stability after this solve */
    double stability[20];    /* smallest eigenvalues of the constrained Hessian (N/m^3) */
    int stability_definite;  /* 1 if the Hessian factored: a strict local minimum */
    char message[LCEM_ERROR_MSG_MAX];
    lcem_second_order second_order; /* the check at the final point (solve.h) */
    int n_escapes;           /* saddle escapes of the final level */
    lcem_escape_event escape[LCEM_ESCAPE_MAX];
    int backend_runs;
    double gnorm_floor;      /* measured rounding floor of the gradient norm (0: not measured) */
    double fnoise;           /* the energy's measured rounding noise (J; 0: not measured) */
} lcem_rec_solve;

typedef struct lcem_run_record {
    lcem_rec_param *params;
    size_t n_params;
    int have_params;         /* lcem.parameters was called */
    lcem_rec_scene *scenes;
    size_t n_scenes;
    lcem_rec_solve *solves;
    size_t n_solves;
} lcem_run_record;

void lcem_run_record_free(lcem_run_record *r);

/* Append a zeroed entry; return it, or NULL on allocation failure (err). */
lcem_rec_param *lcem_record_add_param(lcem_run_record *r, lcem_error *err);

/* Append scene s with the description of its four edges (lcem_edge order:
 * "free", "positioned 'arc' (scenario.lua:7)", ...); *index receives its
 * position. */
/* What made scene `index`'s unstructured mesh, for the record (copied). */
void lcem_record_set_mesh_source(lcem_run_record *r, int index, const char *source);
/* One named boundary of scene `index`'s unstructured mesh and what is
 * prescribed on it ("free", "positioned (scene.lua:12)"), copied; the
 * record keeps LCEM_REC_MAX_MBND and counts the rest. */
void lcem_record_add_mesh_boundary(lcem_run_record *r, int index, const char *name, const char *desc);
int lcem_record_add_scene(lcem_run_record *r, const lcem_scene *s, const char *const boundary[4], int *index,
                          lcem_error *err);

/* Append a solve of scene `scene` ("running"): stage, backend, its
 * options and the stopping rule; *index receives its position. */
int lcem_record_add_solve(lcem_run_record *r, int scene, const char *stage, const lcem_solve_opts *o, int *index,
                          lcem_error *err);

/* The energies of s at res into e (labels from the scene). */
void lcem_record_energy(lcem_rec_energy *e, const lcem_scene *s, const lcem_eval_result *res);

/* A finished solve: status key of `status`, counts, levels, reactions,
 * message (the backend's, else msg), energies at the final point. */
void lcem_record_solve_result(lcem_rec_solve *rs, const lcem_scene *s, int status, const lcem_solve_result *res,
                              const char *msg);

/* A solve that failed in lcem itself (status "failed" or "interrupted"). */
void lcem_record_solve_failed(lcem_rec_solve *rs, int code, const char *status, const char *msg);

/* The run ended (an error, a signal, an exit) while some solves were
 * still "running": each gets status, code and msg, and a level on its
 * scene's mesh if it recorded none, so that the summary says what happened
 * to every stage. */
void lcem_record_finish(lcem_run_record *r, const char *status, int code, const char *msg);

/* The stability analysis of scene `scene`, kept with its latest solve. */
void lcem_record_stability(lcem_run_record *r, int scene, const double *lam, int k, int definite);

/* What the JSON summary says about the run as a whole. */
typedef struct lcem_run_info {
    const char *command;   /* "run" or "check" */
    const char *script;
    const char *status;    /* "ok", "failed", "interrupted" */
    const char *message;   /* NULL or one line */
    int exit_code;
    double wall_time;      /* s */
} lcem_run_info;

/* Write the JSON summary atomically (io/json.h). */
int lcem_record_write_json(const char *path, const lcem_run_record *r, const lcem_run_info *info, lcem_error *err);

#endif
