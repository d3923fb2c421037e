/*
 * tests/unit/test_boxspline.c - the quartic three-direction box spline:
 * partition of unity, derivatives against finite differences, exact
 * reproduction of cubics by the quasi-interpolant, C2 continuity across
 * every kind of mesh edge, and the known values and symmetries of M.
 */
#include "fem/boxspline.h"
#include "test_util.h"

#include <math.h>
#include <stdint.h>

/* A small deterministic generator (splitmix64): the test must give the
 * same checks on every machine. */
static double urand(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double)(z >> 11) * 0x1.0p-53;
}

/* A point of the closed triangle of orientation `orient`. */
static void triangle_point(int orient, uint64_t *rng, double *s, double *t)
{
    double u = urand(rng), v = urand(rng);
    double hi = u > v ? u : v, lo = u > v ? v : u;
    if (orient == 0) {
        *s = hi;
        *t = lo;
    } else {
        *s = lo;
        *t = hi;
    }
}

/* Fixed points: the vertices, edge midpoints and the centroid. */
static const double corner_pts[2][7][2] = {
    {{0, 0}, {1, 0}, {1, 1}, {0.5, 0}, {1, 0.5}, {0.5, 0.5}, {2.0 / 3, 1.0 / 3}},
    {{0, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.5, 1}, {0, 0.5}, {1.0 / 3, 2.0 / 3}},
};

#define NRANDOM 200

/* The sample points of one orientation: the fixed ones, then random ones. */
static void sample_point(int orient, int n, uint64_t *rng, double *s, double *t)
{
    if (n < 7) {
        *s = corner_pts[orient][n][0];
        *t = corner_pts[orient][n][1];
    } else {
        triangle_point(orient, rng, s, t);
    }
}

static void test_partition_of_unity(void)
{
    uint64_t rng = 1;
    for (int o = 0; o < 2; o++) {
        for (int n = 0; n < 7 + NRANDOM; n++) {
            double s, t, N[12], dN[12][2], d2N[12][3];
            sample_point(o, n, &rng, &s, &t);
            lcem_boxspline_eval(o, s, t, N, dN, d2N);
            double sum = 0, ds = 0, dt = 0, dss = 0, dst = 0, dtt = 0;
            for (int k = 0; k < 12; k++) {
                sum += N[k];
                ds += dN[k][0];
                dt += dN[k][1];
                dss += d2N[k][0];
                dst += d2N[k][1];
                dtt += d2N[k][2];
                CHECK(N[k] >= -1e-15); /* box splines are nonnegative */
            }
            CHECK_ABS(sum, 1.0, 1e-14);
            CHECK_ABS(ds, 0.0, 1e-14);
            CHECK_ABS(dt, 0.0, 1e-14);
            CHECK_ABS(dss, 0.0, 1e-13);
            CHECK_ABS(dst, 0.0, 1e-13);
            CHECK_ABS(dtt, 0.0, 1e-13);
        }
    }
}

/* Central differences: values -> first derivatives, first -> second. */
static void test_finite_differences(void)
{
    const double h = 1e-5;
    uint64_t rng = 2;
    for (int o = 0; o < 2; o++) {
        for (int n = 0; n < 7 + NRANDOM; n++) {
            double s, t;
            sample_point(o, n, &rng, &s, &t);
            double dN[12][2], d2N[12][3];
            double Np[12], Nm[12], dNp[12][2], dNm[12][2];
            lcem_boxspline_eval(o, s, t, NULL, dN, d2N);

            /* d/ds */
            lcem_boxspline_eval(o, s + h, t, Np, dNp, NULL);
            lcem_boxspline_eval(o, s - h, t, Nm, dNm, NULL);
            for (int k = 0; k < 12; k++) {
                CHECK_ABS((Np[k] - Nm[k]) / (2 * h), dN[k][0], 1e-9);
                CHECK_ABS((dNp[k][0] - dNm[k][0]) / (2 * h), d2N[k][0], 1e-9);
                CHECK_ABS((dNp[k][1] - dNm[k][1]) / (2 * h), d2N[k][1], 1e-9);
            }
            /* d/dt */
            lcem_boxspline_eval(o, s, t + h, Np, dNp, NULL);
            lcem_boxspline_eval(o, s, t - h, Nm, dNm, NULL);
            for (int k = 0; k < 12; k++) {
                CHECK_ABS((Np[k] - Nm[k]) / (2 * h), dN[k][1], 1e-9);
                CHECK_ABS((dNp[k][0] - dNm[k][0]) / (2 * h), d2N[k][1], 1e-9);
                CHECK_ABS((dNp[k][1] - dNm[k][1]) / (2 * h), d2N[k][2], 1e-9);
            }
        }
    }
}

/* Any NULL output is skipped, and the others do not change. */
static void test_null_outputs(void)
{
    double N[12], dN[12][2], d2N[12][3], N1[12], dN1[12][2], d2N1[12][3];
    for (int o = 0; o < 2; o++) {
        double s = o ? 0.3 : 0.7, t = o ? 0.8 : 0.2;
        lcem_boxspline_eval(o, s, t, N, dN, d2N);
        lcem_boxspline_eval(o, s, t, N1, NULL, NULL);
        lcem_boxspline_eval(o, s, t, NULL, dN1, NULL);
        lcem_boxspline_eval(o, s, t, NULL, NULL, d2N1);
        lcem_boxspline_eval(o, s, t, NULL, NULL, NULL);
        for (int k = 0; k < 12; k++) {
            CHECK(N[k] == N1[k]);
            CHECK(dN[k][0] == dN1[k][0] && dN[k][1] == dN1[k][1]);
            CHECK(d2N[k][0] == d2N1[k][0] && d2N[k][1] == d2N1[k][1] && d2N[k][2] == d2N1[k][2]);
        }
    }
    /* a bad orientation is made visible, not silently mapped */
    lcem_boxspline_eval(2, 0.5, 0.25, N, dN, d2N);
    for (int k = 0; k < 12; k++) CHECK(isnan(N[k]) && isnan(dN[k][1]) && isnan(d2N[k][2]));
    int di[12], dj[12];
    lcem_boxspline_offsets(-1, di, dj);
    for (int k = 0; k < 12; k++) CHECK(di[k] == 0 && dj[k] == 0);
}

/* The offsets are the union of the 1-rings of the triangle's vertices. */
static void test_offsets(void)
{
    static const int verts[2][3][2] = {{{0, 0}, {1, 0}, {1, 1}}, {{0, 0}, {1, 1}, {0, 1}}};
    static const int ring[7][2] = {{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}};
    for (int o = 0; o < 2; o++) {
        int di[12], dj[12];
        lcem_boxspline_offsets(o, di, dj);
        for (int k = 0; k < 12; k++) {
            int in_ring = 0;
            for (int v = 0; v < 3; v++)
                for (int r = 0; r < 7; r++)
                    if (di[k] == verts[o][v][0] + ring[r][0] && dj[k] == verts[o][v][1] + ring[r][1])
                        in_ring = 1;
            CHECK(in_ring);
            for (int l = 0; l < k; l++) CHECK(di[k] != di[l] || dj[k] != dj[l]);
            /* sorted by (dj, di) */
            if (k > 0) CHECK(dj[k] > dj[k - 1] || (dj[k] == dj[k - 1] && di[k] > di[k - 1]));
        }
    }
}

/* A cubic q(x,y) = sum_{a+b<=3} c_ab x^a y^b given by its 10 coefficients
 * in the order of `cubic_pow`. */
static const int cubic_pow[10][2] = {{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1},
                                     {0, 2}, {3, 0}, {2, 1}, {1, 2}, {0, 3}};

/* d^(i+j) x^a / dx^i ... : the coefficient times the lowered power. */
static double mono_deriv(int a, int b, int i, int j, double x, double y)
{
    if (i > a || j > b) return 0.0;
    double c = 1.0;
    for (int q = 0; q < i; q++) c *= a - q;
    for (int q = 0; q < j; q++) c *= b - q;
    return c * pow(x, a - i) * pow(y, b - j);
}

static double cubic_deriv(const double c[10], int i, int j, double x, double y)
{
    double r = 0;
    for (int q = 0; q < 10; q++) r += c[q] * mono_deriv(cubic_pow[q][0], cubic_pow[q][1], i, j, x, y);
    return r;
}

/* Quasi-interpolant control value: c_p = q(p) - (1/6)(q_xx + q_yy + q_xy)(p). */
static double quasi_control(const double c[10], double x, double y)
{
    return cubic_deriv(c, 0, 0, x, y) -
           (cubic_deriv(c, 2, 0, x, y) + cubic_deriv(c, 0, 2, x, y) + cubic_deriv(c, 1, 1, x, y)) / 6.0;
}

/* Reproduce q on the triangle (i, j, o) at (s, t) and compare. */
static void check_reproduction(const double c[10], int i, int j, int o, double s, double t)
{
    int di[12], dj[12];
    double N[12], dN[12][2], d2N[12][3];
    lcem_boxspline_offsets(o, di, dj);
    lcem_boxspline_eval(o, s, t, N, dN, d2N);
    double v = 0, vs = 0, vt = 0, vss = 0, vst = 0, vtt = 0;
    for (int k = 0; k < 12; k++) {
        double cp = quasi_control(c, i + di[k], j + dj[k]);
        v += cp * N[k];
        vs += cp * dN[k][0];
        vt += cp * dN[k][1];
        vss += cp * d2N[k][0];
        vst += cp * d2N[k][1];
        vtt += cp * d2N[k][2];
    }
    double x = i + s, y = j + t;
    CHECK_REL(v, cubic_deriv(c, 0, 0, x, y), 1e-12);
    CHECK_REL(vs, cubic_deriv(c, 1, 0, x, y), 1e-12);
    CHECK_REL(vt, cubic_deriv(c, 0, 1, x, y), 1e-12);
    CHECK_REL(vss, cubic_deriv(c, 2, 0, x, y), 1e-12);
    CHECK_REL(vst, cubic_deriv(c, 1, 1, x, y), 1e-12);
    CHECK_REL(vtt, cubic_deriv(c, 0, 2, x, y), 1e-12);
}

static void test_cubic_reproduction(void)
{
    /* Squares away from the origin too, so that the correction term and the
     * offsets are exercised with nonzero node coordinates. */
    static const int squares[4][2] = {{0, 0}, {2, -1}, {-3, 1}, {1, 2}};
    uint64_t rng = 3;
    for (int q = 0; q < 11; q++) {
        double c[10] = {0};
        if (q < 10) {
            c[q] = 1.0; /* each monomial on its own ... */
        } else {
            for (int r = 0; r < 10; r++) c[r] = 2 * urand(&rng) - 1; /* ... and a mixture */
        }
        for (int sq = 0; sq < 4; sq++)
            for (int o = 0; o < 2; o++)
                for (int n = 0; n < 7 + 20; n++) {
                    double s, t;
                    sample_point(o, n, &rng, &s, &t);
                    check_reproduction(c, squares[sq][0], squares[sq][1], o, s, t);
                }
    }
    /* Degree <= 1: the raw nodal values reproduce, no correction needed. */
    for (int o = 0; o < 2; o++) {
        int di[12], dj[12];
        double N[12];
        lcem_boxspline_offsets(o, di, dj);
        lcem_boxspline_eval(o, 0.4 + 0.2 * o, 0.3 + 0.4 * o, N, NULL, NULL);
        double vx = 0, vy = 0;
        for (int k = 0; k < 12; k++) {
            vx += di[k] * N[k];
            vy += dj[k] * N[k];
        }
        CHECK_ABS(vx, 0.4 + 0.2 * o, 1e-14);
        CHECK_ABS(vy, 0.3 + 0.4 * o, 1e-14);
    }
}

/* A global control net on a (NL x NL)-node lattice, row-major in i. */
#define NL 8

/* Value and derivatives (v, vs, vt, vss, vst, vtt) of the spline with net
 * c on triangle (i, j, o) at local (s, t). */
static void patch_eval(const double *c, int i, int j, int o, double s, double t, double out[6])
{
    int di[12], dj[12];
    double N[12], dN[12][2], d2N[12][3];
    lcem_boxspline_offsets(o, di, dj);
    lcem_boxspline_eval(o, s, t, N, dN, d2N);
    for (int r = 0; r < 6; r++) out[r] = 0;
    for (int k = 0; k < 12; k++) {
        double cp = c[(i + di[k]) * NL + j + dj[k]];
        out[0] += cp * N[k];
        out[1] += cp * dN[k][0];
        out[2] += cp * dN[k][1];
        out[3] += cp * d2N[k][0];
        out[4] += cp * d2N[k][1];
        out[5] += cp * d2N[k][2];
    }
}

static void check_c2(const double a[6], const double b[6])
{
    for (int r = 0; r < 6; r++) CHECK_ABS(a[r], b[r], 1e-12);
}

static void test_c2_continuity(void)
{
    uint64_t rng = 4;
    double c[NL * NL];
    for (int p = 0; p < NL * NL; p++) c[p] = 2 * urand(&rng) - 1;

    /* Squares (i, j) whose 12 control points all lie in the net (offsets
     * -1..2), and whose left and bottom neighbours' do too: 2 <= i, j and
     * i, j + 2 <= NL - 1. */
    int nchecked = 0;
    for (int i = 2; i + 2 <= NL - 1; i++)
        for (int j = 2; j + 2 <= NL - 1; j++)
            for (int n = 0; n <= 10; n++) {
                double u = n < 10 ? 0.1 * n + 0.05 * urand(&rng) : 1.0;
                double a[6], b[6];
                /* the diagonal: lower and upper triangle of one square */
                patch_eval(c, i, j, 0, u, u, a);
                patch_eval(c, i, j, 1, u, u, b);
                check_c2(a, b);
                /* a horizontal edge: the lower triangle of (i,j) and the
                 * upper triangle of the square below */
                patch_eval(c, i, j, 0, u, 0.0, a);
                patch_eval(c, i, j - 1, 1, u, 1.0, b);
                check_c2(a, b);
                /* a vertical edge: the upper triangle of (i,j) and the lower
                 * triangle of the square to the left */
                patch_eval(c, i, j, 1, 0.0, u, a);
                patch_eval(c, i - 1, j, 0, 1.0, u, b);
                check_c2(a, b);
                nchecked++;
            }
    CHECK(nchecked > 0);
}

/* M(x, y) itself, assembled from the API: node 0 seen from the triangle
 * containing (x, y). */
static double M_eval(double x, double y)
{
    int i = (int)floor(x), j = (int)floor(y);
    double s = x - i, t = y - j;
    int o = t <= s ? 0 : 1;
    int di[12], dj[12];
    double N[12];
    lcem_boxspline_offsets(o, di, dj);
    lcem_boxspline_eval(o, s, t, N, NULL, NULL);
    for (int k = 0; k < 12; k++)
        if (i + di[k] == 0 && j + dj[k] == 0) return N[k];
    return 0.0;
}

static void test_values_and_symmetry(void)
{
    CHECK_ABS(M_eval(0, 0), 0.5, 1e-15);
    static const int nb[6][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}};
    for (int r = 0; r < 6; r++) CHECK_ABS(M_eval(nb[r][0], nb[r][1]), 1.0 / 12.0, 1e-15);
    /* every other lattice point is on the boundary of the support or out */
    for (int x = -3; x <= 3; x++)
        for (int y = -3; y <= 3; y++) {
            int in_ring = x == 0 && y == 0;
            for (int r = 0; r < 6; r++) in_ring |= x == nb[r][0] && y == nb[r][1];
            if (!in_ring) CHECK_ABS(M_eval(x, y), 0.0, 1e-15);
        }
    /* outside the hexagon M vanishes: |x| > 2, |y| > 2 or |x - y| > 2 */
    CHECK_ABS(M_eval(1.5, -0.7), 0.0, 1e-15);
    CHECK_ABS(M_eval(-0.8, 1.3), 0.0, 1e-15);

    uint64_t rng = 5;
    for (int n = 0; n < 500; n++) {
        double x = 5 * urand(&rng) - 2.5, y = 5 * urand(&rng) - 2.5;
        double m = M_eval(x, y);
        CHECK_ABS(M_eval(-x, -y), m, 1e-15);
        CHECK_ABS(M_eval(y, x), m, 1e-15);
        CHECK_ABS(M_eval(x, x - y), m, 1e-15);
        if (fabs(x) > 2 || fabs(y) > 2 || fabs(x - y) > 2) CHECK_ABS(m, 0.0, 1e-15);
    }
}

/* sum_p M(y - p) (p - y) = 0 and sum_p M(y - p) (p - y)(p - y)^T = [[2,1],[1,2]]/6. */
static void test_moments(void)
{
    uint64_t rng = 6;
    for (int o = 0; o < 2; o++) {
        int di[12], dj[12];
        lcem_boxspline_offsets(o, di, dj);
        for (int n = 0; n < 7 + NRANDOM; n++) {
            double s, t, N[12];
            sample_point(o, n, &rng, &s, &t);
            lcem_boxspline_eval(o, s, t, N, NULL, NULL);
            double m1 = 0, m2 = 0, m11 = 0, m12 = 0, m22 = 0;
            for (int k = 0; k < 12; k++) {
                double dx = di[k] - s, dy = dj[k] - t;
                m1 += N[k] * dx;
                m2 += N[k] * dy;
                m11 += N[k] * dx * dx;
                m12 += N[k] * dx * dy;
                m22 += N[k] * dy * dy;
            }
            CHECK_ABS(m1, 0.0, 1e-14);
            CHECK_ABS(m2, 0.0, 1e-14);
            CHECK_ABS(m11, 2.0 / 6.0, 1e-14);
            CHECK_ABS(m12, 1.0 / 6.0, 1e-14);
            CHECK_ABS(m22, 2.0 / 6.0, 1e-14);
        }
    }
}

int main(void)
{
    test_offsets();
    test_partition_of_unity();
    test_finite_differences();
    test_null_outputs();
    test_cubic_reproduction();
    test_c2_continuity();
    test_values_and_symmetry();
    test_moments();
    return test_summary("boxspline");
}
