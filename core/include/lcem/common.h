/*
 * lcem/common.h - export macro, status codes and the error object shared by
 * the core, the plugins and the backends.
 *
 * Contract: every fallible lcem function returns an int (0 = ok, negative =
 * error, positive = a warning or a stop reason) and takes an lcem_error *
 * last.  The error object is owned by the caller; a callee fills it only on
 * failure.  Passing NULL for err is allowed: the message is then dropped.
 */
#ifndef LCEM_COMMON_H
#define LCEM_COMMON_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define LCEM_EXPORT __declspec(dllexport)
#else
#define LCEM_EXPORT __attribute__((visibility("default")))
#endif

/* Status codes.  Negative values are errors. */
enum lcem_status_code {
    LCEM_OK = 0,
    LCEM_ERR_NOMEM = -1,       /* allocation failed */
    LCEM_ERR_INVALID = -2,     /* bad argument or bad input value */
    LCEM_ERR_IO = -3,          /* file could not be read or written */
    LCEM_ERR_PLUGIN = -4,      /* plugin missing, wrong ABI, bad descriptor */
    LCEM_ERR_NUMERIC = -5,     /* non-finite number or failed factorisation */
    LCEM_ERR_UNSUPPORTED = -6, /* a capability is missing (e.g. no Hessian) */
    LCEM_ERR_CALLBACK = -7,    /* a user (Lua) callback failed */
    LCEM_ERR_INTERNAL = -8     /* an invariant of lcem itself broke */
};

/* Code ranges.  One int return value carries an error, a backend's failure
 * or its stop reason, so the ranges are disjoint and fixed by the ABI:
 *   LCEM_ERR_RANGE_MIN .. LCEM_ERR_RANGE_MAX    (-19 .. -1)   errors, the
 *       enum above; a new error takes the next free value in this range;
 *   LCEM_FAIL_RANGE_MIN .. LCEM_FAIL_RANGE_MAX  (-39 .. -20)  solver
 *       failures LCEM_FAIL_* (lcem/solver.h);
 *   LCEM_STOP_RANGE_MIN .. LCEM_STOP_RANGE_MAX  (1 .. 19)     solver stop
 *       reasons LCEM_CONVERGED_* / LCEM_STOP_* (lcem/solver.h).
 * 0 is LCEM_OK (for a backend: LCEM_RUNNING).  Every other value is reserved
 * for later ranges; no plugin returns one.  Existing values never move. */
#define LCEM_ERR_RANGE_MIN (-19)
#define LCEM_ERR_RANGE_MAX (-1)

#define LCEM_ERROR_MSG_MAX 1024

/* The error object: a code and a fixed-size message "what, with the value". */
typedef struct lcem_error {
    int code;
    char msg[LCEM_ERROR_MSG_MAX];
} lcem_error;

#if defined(__GNUC__)
#define LCEM_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define LCEM_PRINTF(a, b)
#endif

/* Fill err (if not NULL) and return code, so that callers can write
 * `return lcem_error_set(err, LCEM_ERR_INVALID, "mu_t = %g < 0", mu);`.
 * Header-inline so that plugins need not link against the core. */
static inline LCEM_PRINTF(3, 4) int lcem_error_set(lcem_error *err, int code, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        err->code = code;
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

/* Clear err (code 0, empty message). */
static inline void lcem_error_clear(lcem_error *err)
{
    if (err) {
        err->code = 0;
        err->msg[0] = '\0';
    }
}

/* Prefix an existing message with context ("while loading 'x': ..."). */
static inline LCEM_PRINTF(2, 3) void lcem_error_prefix(lcem_error *err, const char *fmt, ...)
{
    if (err) {
        char head[LCEM_ERROR_MSG_MAX];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(head, sizeof head, fmt, ap);
        va_end(ap);
        size_t hl = strlen(head), tl = 0;
        while (tl < sizeof err->msg - 1 && err->msg[tl]) tl++;
        if (hl > sizeof err->msg - 1) hl = sizeof err->msg - 1;
        if (tl > sizeof err->msg - 1 - hl) tl = sizeof err->msg - 1 - hl;
        memmove(err->msg + hl, err->msg, tl);
        memcpy(err->msg, head, hl);
        err->msg[hl + tl] = '\0';
    }
}

#define LCEM_VERSION_MAJOR 0
#define LCEM_VERSION_MINOR 1
#define LCEM_VERSION_PATCH 0
#define LCEM_VERSION_STRING "0.1.0"

#ifdef __cplusplus
}
#endif
#endif
