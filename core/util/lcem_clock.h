/*
 * core/util/lcem_clock.h - the monotonic wall clock (private, header-only).
 *
 * Shared by the core and the plugins (each plugin is one shared object that
 * links no common library, hence static inline).  One job: elapsed wall
 * (and process CPU) time for time limits, progress and benchmarks.  Not a
 * calendar clock.
 */
#ifndef LCEM_UTIL_CLOCK_H
#define LCEM_UTIL_CLOCK_H

#include <time.h>

/* Seconds since an unspecified fixed point, never decreasing: only
 * differences lcem_clock_now() - t0 mean anything.  CLOCK_MONOTONIC where
 * POSIX offers it (a wall time limit must not jump with an NTP or manual
 * clock change); otherwise C11's timespec_get, and 0.0 if even that fails
 * (a time limit then never fires rather than firing at random). */
static inline double lcem_clock_now(void)
{
    struct timespec ts;
#if defined(CLOCK_MONOTONIC)
    if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) return 0.0;
#else
    if (timespec_get(&ts, TIME_UTC) != TIME_UTC) return 0.0;
#endif
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds of the whole process (all its threads) since an unspecified
 * point, for the cost of a piece of work on a shared machine: other
 * processes inflate its wall time, not its CPU time.  0.0 where POSIX
 * offers no process CPU clock. */
static inline double lcem_clock_cpu(void)
{
#if defined(CLOCK_PROCESS_CPUTIME_ID)
    struct timespec ts;
    if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0) return 0.0;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
#else
    return 0.0;
#endif
}

#endif
