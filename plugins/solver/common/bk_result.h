/*
 * plugins/solver/common/bk_result.h - filling the lcem_solver_result a backend
 * hands back: reset, the message, the default message of a finished run.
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

/* Reset what a backend reports (multipliers untouched). */
static inline void bk_res_init(lcem_solver_result *res)
{
    res->status = 0;
    res->iterations = res->evaluations = res->hessians = 0;
    res->f = NAN;
    res->message[0] = '\0';
    res->have_multipliers = 0;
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

#endif
