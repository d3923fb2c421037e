/* tests/unit/test_loop_meshgen.c - lcem's own meshes: every generated mesh
 * passes the full validation of trimesh.h; the star has its extraordinary
 * centre and regular vertices elsewhere; the annulus is regular in the
 * interior, the disc too except six vertices of valence 5, both have 3
 * triangles at every boundary vertex, their boundary vertices lie on the
 * circles, the disc's angles stay above 50 degrees under refinement, and
 * the polygonal area converges to the exact one at order 2; a polygon with
 * two holes is meshed exactly (area), with bounded angles and a regular
 * lattice inside;
 * bad parameters fail with their value in the message. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/meshgen.h"
#include "fem/loop/trimesh.h"
#include "test_util.h"

static lcem_trimesh *validate(lcem_meshgen_out *g)
{
    lcem_trimesh *m = NULL;
    lcem_error err = {0};
    lcem_trimesh_opts o = {.planar = 1};
    int rc = lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &o, &m, &err);
    if (rc) fprintf(stderr, "validation: %s\n", err.msg);
    CHECK(rc == 0);
    if (m) CHECK(!m->flipped);
    return m;
}

static double area(const lcem_trimesh *m)
{
    double a = 0;
    for (int t = 0; t < m->nt; t++) a += lcem_trimesh_area2d(m, t);
    return a;
}

/* smallest angle (degrees) and longest edge */
static void quality(const lcem_trimesh *m, double *amin, double *emax)
{
    *amin = 180, *emax = 0;
    for (int h = 0; h < 3 * m->nt; h++) {
        const double *a = m->xyz + 3 * m->tri[h], *b = m->xyz + 3 * lcem_trimesh_he_to(m, h);
        const double *c = m->xyz + 3 * m->tri[h - h % 3 + (h % 3 + 2) % 3];
        double ux = b[0] - a[0], uy = b[1] - a[1], wx = c[0] - a[0], wy = c[1] - a[1];
        *amin = fmin(*amin, acos((ux * wx + uy * wy) / (hypot(ux, uy) * hypot(wx, wy))) * 180 / M_PI);
        *emax = fmax(*emax, hypot(ux, uy));
    }
}

static void test_star(void)
{
    for (int n = 3; n <= 16; n++) {
        lcem_meshgen_out g;
        lcem_error err;
        CHECK(lcem_meshgen_star(n, 4, 0.5, &g, &err) == 0);
        lcem_trimesh *m = validate(&g);
        if (!m) continue;
        CHECK(m->valence[0] == n && m->nloops == 1);
        for (int v = 1; v < m->nv; v++)
            if (!m->on_boundary[v]) CHECK(m->valence[v] == 6);
        lcem_trimesh_destroy(&m);
        lcem_meshgen_free(&g);
    }
}

/* 3 triangles at every boundary vertex; interior valence 6 except nfive of valence 5 */
static void check_regular(const lcem_trimesh *m, int nfive)
{
    int n5 = 0;
    for (int v = 0; v < m->nv; v++) {
        if (m->on_boundary[v]) {
            CHECK(m->ntri_at[v] == 3);
        } else {
            CHECK(m->valence[v] == 6 || m->valence[v] == 5);
            n5 += m->valence[v] == 5;
        }
    }
    CHECK(n5 == nfive);
}

static void test_disc(void)
{
    const double R = 2e-3;
    double prev = 0;
    for (int lev = 0; lev < 4; lev++) {
        double h = R / (4 << lev);
        lcem_meshgen_out g;
        lcem_error err;
        CHECK(lcem_meshgen_disc(R, h, &g, &err) == 0);
        lcem_trimesh *m = validate(&g);
        if (!m) continue;
        CHECK(m->nloops == 1 && m->ncomponents == 1);
        check_regular(m, 6);
        double rmax = 0, amin, emax;
        for (int v = 0; v < m->nv; v++)
            if (m->on_boundary[v]) rmax = fmax(rmax, fabs(hypot(m->xyz[3 * v], m->xyz[3 * v + 1]) - R));
        quality(m, &amin, &emax);
        CHECK_ABS(rmax, 0, 1e-15);
        CHECK(emax <= 1.5 * h && amin >= 50);
        double e = fabs(area(m) - M_PI * R * R) / (M_PI * R * R);
        if (lev > 0) {
            double order = log(prev / e) / log(2.0);
            fprintf(stderr, "disc h = R/%d: area error %.3e, order %.2f, min angle %.1f deg\n", 4 << lev, e, order,
                    amin);
            CHECK(order > 1.9 && order < 2.1);
        }
        prev = e;
        lcem_trimesh_destroy(&m);
        lcem_meshgen_free(&g);
    }
}

static void test_annulus(void)
{
    const double R1 = 0.5, R2 = 2;
    double prev = 0;
    for (int lev = 0; lev < 4; lev++) {
        double h = 0.5 / (1 << lev);
        lcem_meshgen_out g;
        lcem_error err;
        CHECK(lcem_meshgen_annulus(R1, R2, h, &g, &err) == 0);
        lcem_trimesh *m = validate(&g);
        if (!m) continue;
        CHECK(m->nloops == 2);
        check_regular(m, 0);
        for (int v = 0; v < m->nv; v++)
            if (m->on_boundary[v]) {
                double r = hypot(m->xyz[3 * v], m->xyz[3 * v + 1]);
                CHECK(fabs(r - R1) < 1e-14 || fabs(r - R2) < 1e-14);
            }
        double ex = M_PI * (R2 * R2 - R1 * R1), e = fabs(area(m) - ex) / ex;
        if (lev > 0) {
            double order = log(prev / e) / log(2.0);
            fprintf(stderr, "annulus h = %g: area error %.3e, order %.2f\n", h, e, order);
            CHECK(order > 1.8 && order < 2.2);
        }
        prev = e;
        lcem_trimesh_destroy(&m);
        lcem_meshgen_free(&g);
    }
}

static void test_polygon(void)
{
    const double outer[] = {0, 0, 2, 0, 2, 1, 1, 1.5, 0, 1};
    const double holes[] = {0.5, 0.4, 0.5, 0.7, 0.8, 0.7, 0.8, 0.4, 1.3, 0.3, 1.6, 0.3, 1.45, 0.6};
    const int hn[] = {4, 3};
    const double exact = 2.5 - 0.09 - 0.045;
    for (int l = 0; l < 4; l++) {
        double h = 0.2 / (1 << l);
        lcem_meshgen_out g;
        lcem_error err;
        CHECK(lcem_meshgen_polygon(5, outer, 2, hn, holes, h, &g, &err) == 0);
        lcem_trimesh *m = validate(&g);
        if (!m) continue;
        CHECK(m->nloops == 3 && m->ncomponents == 1);
        CHECK_REL(area(m), exact, 1e-13); /* a polygonal domain is meshed exactly */
        double amin, emax;
        int interior6 = 0, interior = 0;
        quality(m, &amin, &emax);
        for (int v = 0; v < m->nv; v++)
            if (!m->on_boundary[v]) interior++, interior6 += m->valence[v] == 6;
        fprintf(stderr, "polygon h = %g: %d triangles, min angle %.1f deg, longest edge %.2f h, %d of %d interior vertices regular\n",
                h, m->nt, amin, emax / h, interior6, interior);
        CHECK(amin > 20 && emax < 1.8 * h);
        if (l == 3) CHECK(interior6 > 0.9 * interior); /* the lattice inside */
        lcem_trimesh_destroy(&m);
        lcem_meshgen_free(&g);
    }
    /* bad polygons */
    lcem_meshgen_out g;
    lcem_error err;
    const double cw[] = {0, 0, 0, 1, 1, 1, 1, 0};
    CHECK(lcem_meshgen_polygon(4, cw, 0, NULL, NULL, 0.1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "clockwise"));
    const double bow[] = {0, 0, 3, 0, 3, 2, 1, -1, 0, 2};
    CHECK(lcem_meshgen_polygon(5, bow, 0, NULL, NULL, 0.1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "crosses"));
    const double out_hole[] = {3, 3, 3.2, 3, 3.1, 3.2};
    const int h3[] = {3};
    CHECK(lcem_meshgen_polygon(5, outer, 1, h3, out_hole, 0.1, &g, &err) == LCEM_ERR_INVALID &&
          strstr(err.msg, "hole 0") && strstr(err.msg, "not inside"));
    const double nested[] = {0.2, 0.2, 0.9, 0.2, 0.9, 0.9, 0.2, 0.9, 0.4, 0.4, 0.6, 0.4, 0.5, 0.6};
    const int hn2[] = {4, 3};
    CHECK(lcem_meshgen_polygon(5, outer, 2, hn2, nested, 0.1, &g, &err) == LCEM_ERR_INVALID &&
          strstr(err.msg, "hole 1 lies inside hole 0"));
    const double zero[] = {0, 0, 1, 0, 1, 0, 0, 1};
    CHECK(lcem_meshgen_polygon(4, zero, 0, NULL, NULL, 0.1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "length 0"));
    CHECK(lcem_meshgen_polygon(2, outer, 0, NULL, NULL, 0.1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "2 points"));
    CHECK(lcem_meshgen_polygon(5, outer, 0, NULL, NULL, -1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "h = -1"));
    CHECK(lcem_meshgen_polygon(5, outer, 0, NULL, NULL, 1e-5, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "use gmsh"));
}

static void test_bad(void)
{
    lcem_meshgen_out g;
    lcem_error err;
    CHECK(lcem_meshgen_star(2, 3, 1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "valence 2"));
    CHECK(lcem_meshgen_star(17, 3, 1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "valence 17"));
    CHECK(lcem_meshgen_star(5, 0, 1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "rings = 0"));
    CHECK(lcem_meshgen_disc(-1, 0.1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "R = -1"));
    CHECK(lcem_meshgen_disc(1, 0, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "h = 0"));
    CHECK(lcem_meshgen_disc(1, NAN, &g, &err) == LCEM_ERR_INVALID);
    CHECK(lcem_meshgen_annulus(2, 1, 0.1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "2, 1"));
    CHECK(lcem_meshgen_annulus(1, 2, -0.1, &g, &err) == LCEM_ERR_INVALID && strstr(err.msg, "h = -0.1"));
}

int main(void)
{
    test_star();
    test_disc();
    test_annulus();
    test_polygon();
    test_bad();
    return test_summary("loop_meshgen");
}
