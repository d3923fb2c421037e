/*
 * tests/unit/test_quadrature.c - every triangle rule integrates every
 * monomial up to its degree exactly, has positive weights summing to 1 and
 * interior, fully symmetric points; its degree is not understated; bad
 * degrees fail with a message that names them.
 */
#include "fem/quadrature.h"
#include "test_util.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The point counts the table promises (index = requested degree). */
static const int expected_points[LCEM_QUAD_MAX_DEGREE + 1] = {0, 1, 3, 6, 6, 7, 12, 15, 16, 19, 25, 28, 33};

static double factorial(int n)
{
    double f = 1.0;
    for (int k = 2; k <= n; k++) f *= k;
    return f;
}

/* Integral of x^a y^b over the unit right triangle (0,0), (1,0), (0,1):
 * 2 a! b! / (a+b+2)! times its area 1/2. */
static double exact_monomial(int a, int b)
{
    return factorial(a) * factorial(b) / factorial(a + b + 2);
}

/* The rule on the same triangle: vertices A = (0,0), B = (1,0), C = (0,1),
 * so x = l2, y = l3. */
static double quad_monomial(const lcem_quad_rule *r, int a, int b)
{
    double sum = 0.0;
    for (int k = 0; k < r->n; k++) {
        double x = r->bary[3 * k + 1], y = r->bary[3 * k + 2];
        sum += r->w[k] * pow(x, a) * pow(y, b);
    }
    return 0.5 * sum;
}

static void check_rule(int degree)
{
    lcem_quad_rule r;
    lcem_error err;
    lcem_error_clear(&err);
    int rc = lcem_quadrature_triangle(degree, &r, &err);
    CHECK(rc == 0);
    CHECK(err.code == 0);
    if (rc != 0) {
        fprintf(stderr, "degree %d: %s\n", degree, err.msg);
        return;
    }
    CHECK(r.degree >= degree);
    CHECK(r.n == expected_points[degree]);
    CHECK(r.bary != NULL && r.w != NULL);

    double wsum = 0.0;
    for (int k = 0; k < r.n; k++) {
        const double *l = r.bary + 3 * k;
        CHECK(r.w[k] > 0.0);
        CHECK(l[0] > 0.0 && l[1] > 0.0 && l[2] > 0.0); /* strictly inside */
        CHECK(l[0] < 1.0 && l[1] < 1.0 && l[2] < 1.0);
        CHECK_ABS(l[0] + l[1] + l[2], 1.0, 2e-16);
        wsum += r.w[k];
    }
    CHECK_ABS(wsum, 1.0, 1e-14);

    /* Full symmetry: each permutation of a point's coordinates is a point
     * of the rule with the same weight. */
    static const int perm[6][3] = {{0, 1, 2}, {1, 0, 2}, {0, 2, 1}, {2, 0, 1}, {1, 2, 0}, {2, 1, 0}};
    for (int k = 0; k < r.n; k++) {
        for (int p = 0; p < 6; p++) {
            int found = 0;
            for (int m = 0; m < r.n && !found; m++) {
                int same = fabs(r.w[m] - r.w[k]) <= 1e-15;
                for (int c = 0; c < 3; c++)
                    same = same && fabs(r.bary[3 * m + c] - r.bary[3 * k + perm[p][c]]) <= 1e-15;
                found = same;
            }
            CHECK(found);
        }
    }

    /* Exact for every monomial of degree <= r.degree (so in particular <=
     * the degree asked for), to 1e-14 relative. */
    for (int n = 0; n <= r.degree; n++)
        for (int a = 0; a <= n; a++) {
            double ex = exact_monomial(a, n - a);
            double q = quad_monomial(&r, a, n - a);
            CHECK_ABS(q / ex, 1.0, 1e-14);
        }

    /* ... and not for all of degree r.degree + 1: the degree is honest. */
    double worst = 0.0;
    for (int a = 0; a <= r.degree + 1; a++) {
        int b = r.degree + 1 - a;
        double e = fabs(quad_monomial(&r, a, b) / exact_monomial(a, b) - 1.0);
        if (e > worst) worst = e;
    }
    CHECK(worst > 1e-10);
}

static void check_bad_degree(int degree)
{
    lcem_quad_rule r = {99, 99, NULL, NULL};
    lcem_error err;
    lcem_error_clear(&err);
    int rc = lcem_quadrature_triangle(degree, &r, &err);
    CHECK(rc == LCEM_ERR_INVALID);
    CHECK(err.code == LCEM_ERR_INVALID);
    char want[64];
    snprintf(want, sizeof want, "degree %d", degree);
    CHECK(strstr(err.msg, want) != NULL);
    snprintf(want, sizeof want, "1 to %d", LCEM_QUAD_MAX_DEGREE);
    CHECK(strstr(err.msg, want) != NULL);
    CHECK(r.n == 0 && r.degree == 0 && r.bary == NULL && r.w == NULL); /* safe empty state */
    /* a NULL error object is allowed */
    CHECK(lcem_quadrature_triangle(degree, &r, NULL) == LCEM_ERR_INVALID);
}

int main(void)
{
    for (int d = 1; d <= LCEM_QUAD_MAX_DEGREE; d++) check_rule(d);

    /* the degrees the scene uses are there */
    static const int needed[4] = {2, 4, 6, 8};
    for (int k = 0; k < 4; k++) {
        lcem_quad_rule r;
        CHECK(lcem_quadrature_triangle(needed[k], &r, NULL) == 0 && r.degree >= needed[k]);
    }

    check_bad_degree(0);
    check_bad_degree(-3);
    check_bad_degree(LCEM_QUAD_MAX_DEGREE + 1);
    check_bad_degree(100);

    lcem_error err;
    lcem_error_clear(&err);
    CHECK(lcem_quadrature_triangle(4, NULL, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, "NULL") != NULL);

    return test_summary("quadrature");
}
