/*
 * tests/common/test_util.h - tiny assertion helpers for the C tests.
 * Each failed check prints file:line, the expression and both values, and
 * counts a failure; a test's main returns test_summary() (0 = pass).
 */
#ifndef LCEM_TEST_UTIL_H
#define LCEM_TEST_UTIL_H

#include <math.h>
#include <stdio.h>

static int test_failures_ = 0;
static int test_checks_ = 0;

#define CHECK(cond)                                                                 \
    do {                                                                            \
        test_checks_++;                                                             \
        if (!(cond)) {                                                              \
            test_failures_++;                                                       \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                           \
    } while (0)

/* |a - b| <= tol * max(1, |b|) */
#define CHECK_REL(a, b, tol)                                                          \
    do {                                                                              \
        double a_ = (a), b_ = (b), t_ = (tol);                                        \
        test_checks_++;                                                               \
        if (!(fabs(a_ - b_) <= t_ * fmax(1.0, fabs(b_)))) {                           \
            test_failures_++;                                                         \
            fprintf(stderr, "%s:%d: %s = %.17g, expected %s = %.17g (tol %g)\n",      \
                    __FILE__, __LINE__, #a, a_, #b, b_, t_);                          \
        }                                                                             \
    } while (0)

/* |a - b| <= tol */
#define CHECK_ABS(a, b, tol)                                                          \
    do {                                                                              \
        double a_ = (a), b_ = (b), t_ = (tol);                                        \
        test_checks_++;                                                               \
        if (!(fabs(a_ - b_) <= t_)) {                                                 \
            test_failures_++;                                                         \
            fprintf(stderr, "%s:%d: %s = %.17g, expected %s = %.17g (abs tol %g)\n",  \
                    __FILE__, __LINE__, #a, a_, #b, b_, t_);                          \
        }                                                                             \
    } while (0)

static inline int test_summary(const char *name)
{
    fprintf(stderr, "%s: %d checks, %d failed\n", name, test_checks_, test_failures_);
    return test_failures_ ? 1 : 0;
}

#endif
