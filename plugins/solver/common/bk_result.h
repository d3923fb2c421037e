/*
 * plugins/solver/common/bk_result.h - filling the lcem_solver_result a backend
 * hands back: the first steps of every minimize (reset, struct_size check),
 * the final counts, the message, the default message of a finished run.
 *
 * bk_ = "backend kit": the static-inline helpers in plugins/solver/common/
 * that the minimisation backends share (a backend is one shared object and
 * links no common library).  Private to plugins/solver/; not an ABI.
 */
#ifndef LCEM_BK_RESULT_H
#define LCEM_BK_RESULT_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#include "lcem/solver.h"
#include "lcem_status.h"
#include "bk_problem.h"

/* Reset what a backend reports (multipliers untouched). */
static inline void bk_res_init(lcem_solver_result *res)
{
    res->status = 0;
    res->iterations = res->evaluations = res->hessians = 0;
    res->f = NAN;
    res->message[0] = '\0';
    res->have_multipliers = 0;
}

/* The counts and the energy every backend hands back at the end (the
 * message and the multipliers are left as they are). */
static inline void bk_result_set(lcem_solver_result *res, int status, long iterations, long evaluations,
                                 long hessians, double f)
{
    res->status = status;
    res->iterations = iterations;
    res->evaluations = evaluations;
    res->hessians = hessians;
    res->f = f;
}

/* Set the message (printf-style, truncated to fit). */
static inline LCEM_PRINTF(2, 3) void bk_message(lcem_solver_result *res, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(res->message, sizeof res->message, fmt, ap);
    va_end(ap);
}

/* Default message for a finished run, if the backend set none. */
static inline void bk_finish_message(lcem_solver_result *res, const char *name, int status, long iter,
                                     const lcem_error *err)
{
    if (res->message[0]) return;
    if (status < 0 && err && err->msg[0])
        snprintf(res->message, sizeof res->message, "%s: %.*s", name, 200, err->msg);
    else
        snprintf(res->message, sizeof res->message, "%s: %s after %ld iterations", name,
                 lcem_solver_status_name(status), iter);
}

/* What every minimize does first: reset res, then the struct_size check
 * (bk_problem_check) before any field of the problem is read.  Returns 0,
 * or the error with res->status and res->message filled. */
static inline int bk_begin(const lcem_problem *p, lcem_solver_result *res, const char *backend, lcem_error *err)
{
    bk_res_init(res);
    int status = bk_problem_check(p, backend, err);
    if (status) {
        res->status = status;
        bk_finish_message(res, backend, status, 0, err);
    }
    return status;
}

#endif
