/*
 * plugins/solver/common/bk_problem.h - calls into the host's lcem_problem as every
 * backend makes them: a counted evaluation that never lets NaN through, the
 * start point, the shared gradient norm, the monitor, the log, and the
 * length scale of the free variables; plus the work-array allocator.
 *
 * bk_ = "backend kit": the static-inline helpers in plugins/solver/common/
 * that the minimisation backends share (a backend is one shared object and
 * links no common library).  Private to plugins/solver/; not an ABI.
 */
#ifndef LCEM_BK_PROBLEM_H
#define LCEM_BK_PROBLEM_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "lcem/solver.h"
#include "lcem_vec.h"

/* Allocate n doubles (at least one, so that n = 0 is not a failure). */
static inline double *bk_alloc(int64_t n)
{
    return (double *)calloc((size_t)(n > 0 ? n : 1), sizeof(double));
}

/* One evaluation of the reduced energy and gradient, counted in *nevals.
 * A NaN or -inf energy, a non-finite gradient or a non-finite z all become
 * f = +INFINITY ("inadmissible, step too long"), so no NaN ever reaches a
 * line search, an integrator or the monitor.  Negative return: the host's
 * own error (err filled by the host). */
static inline int bk_eval(const lcem_problem *p, const double *z, double *f, double *g, long *nevals,
                          lcem_error *err)
{
    if (!lcem_vec_finite(z, p->n)) {
        *f = INFINITY;
        return 0;
    }
    int rc = p->eval(p->ctx, z, f, g, err);
    if (nevals) (*nevals)++;
    if (rc < 0) return rc;
    if (isnan(*f) || *f == -INFINITY) *f = INFINITY;
    if (*f < INFINITY && g && !lcem_vec_finite(g, p->n)) *f = INFINITY;
    return 0;
}

/* The shared gradient norm, or the plain 2-norm if the host gives none. */
static inline double bk_gnorm(const lcem_problem *p, const double *g)
{
    return p->gnorm ? p->gnorm(p->ctx, g) : lcem_vec_norm(g, p->n);
}

static inline void bk_log(const lcem_problem *p, int level, const char *msg)
{
    if (p->log) p->log(p->ctx, level, msg);
}

/* Report one iterate; returns report()'s value (0 or a positive stop). */
static inline int bk_report(const lcem_problem *p, long iter, long nevals, double f, const double *g,
                            double step, const double *z)
{
    lcem_iterate it = {.iter = iter, .nevals = nevals, .f = f, .g = g, .step = step};
    int rc = p->report ? p->report(p->ctx, &it, z) : 0;
    return rc > 0 ? rc : 0;
}

/* Evaluate the start point.  Returns 0, a negative host error, or
 * LCEM_FAIL_NONFINITE (err filled) if the start is inadmissible. */
static inline int bk_start(const lcem_problem *p, const double *z, double *f, double *g, long *nevals,
                           lcem_error *err)
{
    int rc = bk_eval(p, z, f, g, nevals, err);
    if (rc < 0) return rc;
    if (!(*f < INFINITY))
        return lcem_error_set(err, LCEM_FAIL_NONFINITE,
                              "the energy at the start point is not finite (inadmissible start)");
    return 0;
}

/* Characteristic length of the free variables (m): the larger of |z|_inf and
 * sqrt(mean lumped mass) (the mass is an area, so this is about a mesh
 * spacing).  Used to size finite-difference probes. */
static inline double bk_length_scale(const lcem_problem *p, const double *z)
{
    double mm = 0.0;
    if (p->mass_lumped && p->n > 0) {
        for (int64_t k = 0; k < p->n; k++) mm += p->mass_lumped[k];
        mm /= (double)p->n;
    }
    double l = fmax(lcem_vec_norm_inf(z, p->n), sqrt(mm));
    return l > 0.0 ? l : 1.0;
}

#endif
