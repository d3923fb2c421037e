/*
 * core/solve/monitor.c - what every backend report goes through: the one
 * stopping rule shared by all backends, the history row, the checkpoint
 * cadence and the ITERATE event (see run.h).  Nothing here prints: the
 * caller's event callback decides what a user sees.
 */
#include "solve/run.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void lcem_solve_emit(const lcem_solve_opts *o, const lcem_event *ev)
{
    if (o->events) o->events(o->events_ud, ev);
}

void lcem_monitor_log(const lcem_monitor *m, int level, const char *msg)
{
    if (!m->o->progress && level == 0) return;
    lcem_event ev = {.kind = LCEM_EVENT_LOG, .stage = m->o->stage_name, .level = level, .text = msg};
    lcem_solve_emit(m->o, &ev);
}

/* The history is a live file (io/outfile.h): written in place, one row per
 * write, so that it can be watched while the run goes and a killed run
 * leaves every complete row (docs/outputs.md). */
int lcem_monitor_open(lcem_monitor *m, lcem_error *err)
{
    const char *path = m->o->history_csv;
    if (!path || !*path) return LCEM_OK;
    /* the header goes in with the file's creation (outfile.h): a run killed
     * at once leaves a header, never an empty CSV */
    static const char first[] = "stage,iteration,evaluations,wall_s,energy_J", last[] = ",gnorm,step_m,event\n";
    int nt = lcem_scene_term_count(m->s);
    size_t n = sizeof first + sizeof last;
    for (int t = 0; t < nt; t++) n += strlen(lcem_scene_term_label(m->s, t)) + 3;
    char *head = malloc(n);
    if (!head) return lcem_error_set(err, LCEM_ERR_NOMEM, "history '%s': out of memory for its header", path);
    size_t at = (size_t)snprintf(head, n, "%s", first);
    for (int t = 0; t < nt; t++) at += (size_t)snprintf(head + at, n - at, ",%s_J", lcem_scene_term_label(m->s, t));
    snprintf(head + at, n - at, "%s", last);
    int rc = lcem_outfile_open_live(&m->hout, path, "history", head, err);
    free(head);
    if (rc) return rc;
    m->hist = m->hout.f;
    return LCEM_OK;
}

int lcem_monitor_close(lcem_monitor *m, int keep, lcem_error *err)
{
    if (!m->hist) return LCEM_OK;
    m->hist = NULL;
    if (!keep) {
        lcem_outfile_abort(&m->hout);
        return LCEM_OK;
    }
    return lcem_outfile_commit(&m->hout, err);
}

static void history_row(lcem_monitor *m, const lcem_iterate *it, double wall, double gn, const double *terms,
                        const char *event)
{
    const char *stage = m->o->stage_name ? m->o->stage_name : "";
    /* the physical energy, the terms' sum: with weakly imposed edges the
     * backend's objective it->f also holds their penalty (bc/weakbc.h) */
    double e = it->f;
    if (lcem_prob_weak(m->p) && isfinite(it->f)) {
        e = 0;
        for (int t = 0; t < lcem_scene_term_count(m->s); t++) e += terms[t];
    }
    fprintf(m->hist, "%s,%ld,%ld,%.6f,%.17g", stage, it->iter, it->nevals, wall, e);
    for (int t = 0; t < lcem_scene_term_count(m->s); t++) fprintf(m->hist, ",%.17g", terms[t]);
    fprintf(m->hist, ",%.6e,%.6e,%s\n", gn, it->step, event);
    m->rows++;
}

void lcem_monitor_event(lcem_monitor *m, const char *event, double f, const double *terms, double gnorm, double step)
{
    if (!m->hist) return;
    lcem_iterate it = {.iter = m->iter_off, .nevals = m->eval_off, .f = f, .step = step};
    history_row(m, &it, lcem_clock_now() - m->t0, gnorm, terms, event);
}

/* Every checkpoint_every seconds: the configuration of z, atomically.  A
 * failure is said once; the solve goes on. */
static void checkpoint(lcem_monitor *m, const lcem_iterate *it, double wall, const double *z)
{
    const lcem_solve_opts *o = m->o;
    if (!o->checkpoint || !(o->checkpoint_every > 0) || wall - m->last_ckpt < o->checkpoint_every || m->ckpt_failed)
        return;
    lcem_error err;
    m->last_ckpt = wall;
    lcem_prob_expand(m->p, z, m->xs);
    if (lcem_checkpoint_write(m->s, o->checkpoint, o->stage_name, it->iter, m->xs, &err) < 0) {
        m->ckpt_failed = 1;
        lcem_monitor_log(m, 1, err.msg);
    }
}

/* No elastic membrane stretches ten-thousandfold: a control net grown to
 * this many times its reference size means the energy is falling without
 * bound (a load the membrane cannot hold), not that a minimum is far. */
#define UNBOUNDED_GROWTH 1e4

/* The diagonal of the bounding box of n control points x (m). */
static double net_size(const double *x, int64_t n)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t k = 0; k < n; k++)
        for (int c = 0; c < 3; c++) {
            lo[c] = fmin(lo[c], x[3 * k + c]);
            hi[c] = fmax(hi[c], x[3 * k + c]);
        }
    return n ? sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                    (hi[2] - lo[2]) * (hi[2] - lo[2]))
             : 0;
}

void lcem_monitor_start(lcem_monitor *m)
{
    m->ref_size = net_size(lcem_scene_reference(m->s), lcem_scene_ncontrol(m->s));
    m->fail = 0;
    m->fail_msg[0] = '\0';
}

/* Failures the host sees and a backend may not: a non-finite energy or
 * gradient norm (an overflow), and unbounded descent.  Returns the failure
 * (m->fail_msg filled) or 0. */
static int failure(lcem_monitor *m, const lcem_iterate *it, double gn, const double *z)
{
    if (!isfinite(it->f) || !isfinite(gn)) {
        snprintf(m->fail_msg, sizeof m->fail_msg,
                 "the %s is not finite at iteration %ld (energy %.6g J, gradient norm %.6g): an overflow",
                 isfinite(it->f) ? "gradient" : "energy", it->iter, it->f, gn);
        return LCEM_FAIL_NONFINITE;
    }
    lcem_prob_expand(m->p, z, m->xs);
    double size = net_size(m->xs, lcem_scene_ncontrol(m->s));
    if (m->ref_size > 0 && !(size <= UNBOUNDED_GROWTH * m->ref_size)) {
        snprintf(m->fail_msg, sizeof m->fail_msg,
                 "unbounded descent: at iteration %ld the sheet spans %.3g m, %.3g times its reference size, at "
                 "E = %.6g J; this energy has no minimum along the way (a load larger than the membrane can hold?)",
                 it->iter, size, size / m->ref_size, it->f);
        return LCEM_FAIL_UNBOUNDED;
    }
    return 0;
}

/* The shared stopping rule: the same quantities for every backend. */
static int stop_reason(lcem_monitor *m, const lcem_iterate *it, double gn, double wall)
{
    const lcem_solve_opts *o = m->o;
    if (lcem_scene_interrupted(m->s) || (o->stop && *o->stop)) return LCEM_STOP_INTERRUPTED;
    if (isfinite(it->f) && gn <= o->gtol) return LCEM_CONVERGED_GRAD;
    if (o->ftol > 0 && m->have_fprev && isfinite(it->f) && fabs(it->f - m->fprev) <= o->ftol * fmax(fabs(it->f), 1e-300))
        return LCEM_CONVERGED_ENERGY;
    if (o->max_iter > 0 && it->iter >= o->max_iter) return LCEM_STOP_MAXITER;
    if (o->max_evals > 0 && it->nevals >= o->max_evals) return LCEM_STOP_MAXEVAL;
    if (o->max_time > 0 && wall >= o->max_time) return LCEM_STOP_TIME;
    return 0;
}

int lcem_monitor_report(lcem_monitor *m, const lcem_iterate *it_b, double gn, const double *terms, const double *z)
{
    m->reports++;
    double wall = lcem_clock_now() - m->t0;
    /* numbered on across the backend runs of the level (saddle escapes) */
    lcem_iterate itv = *it_b, *it = &itv;
    itv.iter += m->iter_off;
    itv.nevals += m->eval_off;
    if (m->hist) history_row(m, it, wall, gn, terms, "");
    if (m->o->progress) {
        lcem_event ev = {.kind = LCEM_EVENT_ITERATE, .stage = m->o->stage_name, .report = m->reports,
                         .iter = it->iter, .nevals = it->nevals, .f = it->f, .gnorm = gn, .step = it->step,
                         .wall = wall};
        lcem_solve_emit(m->o, &ev);
    }
    if (!m->fail) m->fail = failure(m, it, gn, z);
    if (m->fail) return LCEM_STOP_INTERRUPTED; /* the backend stops; the run records m->fail */
    checkpoint(m, it, wall, z);
    int st = stop_reason(m, it, gn, wall);
    if (isfinite(it->f)) {
        m->fprev = it->f;
        m->have_fprev = 1;
    }
    return st;
}
