/*
 * core/solve/run.h - one backend run on one scene, as the files of solve/
 * share it (not a public header):
 *
 *   services.c  the lcem_problem table a backend sees, over the problem object
 *   monitor.c   what every report does: the stopping rule, the history row,
 *               the checkpoint cadence, the ITERATE event
 *   driver.c    the run itself: checks, set-up, minimize, the result
 */
#ifndef LCEM_SOLVE_RUN_H
#define LCEM_SOLVE_RUN_H

#include <stdio.h>

#include "io/outfile.h"
#include "mg/mg.h"
#include "problem/problem.h"
#include "solve/solve.h"
#include "util/lcem_clock.h"

/* The monitor of one run. */
typedef struct lcem_monitor {
    const lcem_solve_opts *o;
    lcem_scene *s;          /* for the interrupt flag and checkpoints */
    lcem_prob *p;
    double t0;              /* monotonic start of the run (s) */
    long reports;
    double fprev;
    int have_fprev;
    FILE *hist;             /* hout.f while a history is open */
    lcem_outfile hout;
    long rows;
    double last_ckpt;
    int ckpt_failed;
    double *xs;             /* a full configuration, for checkpoints */
    double ref_size;        /* diagonal of the reference control net's box (m) */
    int fail;               /* a failure the monitor saw (LCEM_FAIL_NONFINITE,
                               LCEM_FAIL_UNBOUNDED), 0 if none: the run's status */
    char fail_msg[256];
    long iter_off, eval_off; /* counts of the earlier backend runs of this level (and
                                their escapes): reports are numbered on from them */
} lcem_monitor;

/* The nondimensionalisation of one run (lcem/solver.h, "Units"): the
 * backend's z is z_SI / L, its energies E_SI / (S L^2). */
typedef struct lcem_units {
    double L, S;            /* m, N/m: powers of two (lcem_prob_units) */
    double E;               /* S L^2 (J) */
    double gfac;            /* S / sigma: the backend's gradient norm times this is the rule's */
} lcem_units;

/* The context behind the lcem_problem table (its ctx). */
typedef struct lcem_run {
    lcem_scene *s;
    lcem_prob *p;
    const lcem_solve_opts *o;
    lcem_problem abi;       /* the backend's view */
    lcem_csc hr, hf;        /* the patterns it exposes */
    lcem_monitor mon;
    long evals, hessians;
    long inadmissible;      /* evaluations that came back +inf */
    double *zc;             /* z (backend units) of the cached per-term energies */
    double cache[LCEM_MAX_TERMS];
    int cache_ok;
    double *gz;             /* scratch reduced gradient */
    lcem_units u;
    double *zsi;            /* n_free: a z in m */
    double *xsi;            /* n_full: an x in m */
    double *ml, *mass, *b;  /* lumped mass, consistent mass, A x = b right side, in backend units */
    /* the operator services (hess_setup / hess_apply, precond_*), built on
     * a backend's first request and freed with the run */
    double *hv;             /* reduced Hessian values of the last hess_setup (SI: N/m) */
    double *hv_z;           /* its point (backend units) */
    unsigned hv_flags;
    int hv_ok;              /* hv holds the model hv_flags at hv_z */
    double *mf_g, *mf_z, *mf_gv; /* LCEM_HESS_MATFREE: g(hv_z), z + e v, g(z + e v) (backend units) */
    lcem_mg *mg;            /* the multigrid preconditioner (SI units) */
    lcem_mg_opts mg_opts;   /* the settings it was made with */
    lcem_solve_timing tm;   /* the services' clocks (solve.h) */
} lcem_run;

/* Fill r->abi for the backend b (patterns and mass as it requires), in
 * the units r->u; lcem_run_services_free releases what it and the
 * operator services allocated. */
int lcem_run_services(lcem_run *r, const lcem_solver_ops *b, lcem_error *err);
void lcem_run_services_free(lcem_run *r);

/* z in backend units <-> z in m (n values; exact: the units are powers of two). */
void lcem_units_to_si(const lcem_units *u, const double *zb, double *zsi, int64_t n);
void lcem_units_from_si(const lcem_units *u, const double *zsi, double *zb, int64_t n);

/* The monitor: open the history (header with the term labels), report one
 * iteration in SI units (returns 0 or a positive stop status; after a
 * failure it saw, m->fail is set and the stop is LCEM_STOP_INTERRUPTED),
 * emit a log line, close the history (keep = 0: discard it). */
int lcem_monitor_open(lcem_monitor *m, lcem_error *err);
void lcem_monitor_start(lcem_monitor *m); /* at the start of minimize */
int lcem_monitor_report(lcem_monitor *m, const lcem_iterate *it, double gnorm, const double *terms, const double *z);
void lcem_monitor_log(const lcem_monitor *m, int level, const char *msg);
/* A history row for an event between backend runs (event: "escape"): the
 * point's energy, terms, gradient norm, and the step that led there. */
void lcem_monitor_event(lcem_monitor *m, const char *event, double f, const double *terms, double gnorm, double step);
int lcem_monitor_close(lcem_monitor *m, int keep, lcem_error *err);

/* Emit an event (no-op without a callback). */
void lcem_solve_emit(const lcem_solve_opts *o, const lcem_event *ev);

/* One backend run on s at its current configuration (no levels, no
 * restart): the body of lcem_scene_solve for one level. */
int lcem_solve_run(lcem_scene *s, const lcem_solve_opts *o, lcem_solve_result *res, lcem_error *err);

#endif
