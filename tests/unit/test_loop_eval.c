/* tests/unit/test_loop_eval.c - Loop basis functions.
 *
 *  - regular patches equal the quartic box spline of core/boxspline.c (both
 *    triangle orientations of the lattice) to round-off, by the direct and
 *    by the general path;
 *  - around an extraordinary vertex of every valence 3..16: partition of
 *    unity, derivatives against finite differences, C2 continuity in the
 *    lattice chart across every edge between two elements (down to 1e-6
 *    from the vertex: the exact subdivision chain), C2 against the regular
 *    neighbour, the limit mask at the vertex, batch == single point;
 *  - closed meshes with only extraordinary vertices (tetrahedron,
 *    octahedron, icosahedron): partition of unity and C2 across every edge.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/boxspline.h"
#include "fem/loop/loop_eval.h"
#include "fem/loop/meshgen.h"
#include "fem/loop/trimesh.h"
#include "test_util.h"

static double urand(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return ((*s >> 8) & 0xffffff) / (double)0x1000000;
}

typedef struct sval {
    double f, g[2], H[3];
} sval;

/* surface value of scalar control values c over the patch at xi */
static int surf(const lcem_loop_patch *p, const double *c, double x1, double x2, sval *s)
{
    double N[LCEM_LOOP_MAXCTRL], dN[LCEM_LOOP_MAXCTRL][2], d2N[LCEM_LOOP_MAXCTRL][3];
    lcem_error err;
    int rc = lcem_loop_eval(p, x1, x2, N, dN, d2N, &err);
    if (rc) {
        fprintf(stderr, "eval failed: %s\n", err.msg);
        return rc;
    }
    memset(s, 0, sizeof *s);
    for (int k = 0; k < p->nctrl; k++) {
        double v = c[p->ctrl[k]];
        s->f += N[k] * v;
        s->g[0] += dN[k][0] * v, s->g[1] += dN[k][1] * v;
        s->H[0] += d2N[k][0] * v, s->H[1] += d2N[k][1] * v, s->H[2] += d2N[k][2] * v;
    }
    return 0;
}

static lcem_trimesh *mesh_of(lcem_meshgen_out *g, int planar)
{
    lcem_trimesh *m = NULL;
    lcem_error err;
    lcem_trimesh_opts o = {.planar = planar};
    if (lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &o, &m, &err)) fprintf(stderr, "%s\n", err.msg);
    CHECK(m != NULL);
    return m;
}

/* ---- regular patches against core/boxspline.c ------------------------------- */

static void test_regular(void)
{
    enum { NX = 6, NY = 5 };
    lcem_meshgen_out g = {0};
    g.nv = (NX + 1) * (NY + 1);
    g.xyz = calloc(3 * (size_t)g.nv, sizeof(double));
    g.tri = malloc(sizeof(int) * 6 * NX * NY);
    for (int j = 0; j <= NY; j++)
        for (int i = 0; i <= NX; i++) g.xyz[3 * (j * (NX + 1) + i)] = i + 0.3 * j, g.xyz[3 * (j * (NX + 1) + i) + 1] = j;
    for (int j = 0; j < NY; j++)
        for (int i = 0; i < NX; i++) {
            int a = j * (NX + 1) + i, b = a + 1, c = a + NX + 2, d = a + NX + 1;
            int *t = g.tri + 3 * g.nt;
            t[0] = a, t[1] = b, t[2] = c, t[3] = a, t[4] = c, t[5] = d;
            g.nt += 2;
        }
    lcem_trimesh *m = mesh_of(&g, 1);
    unsigned seed = 7;
    double *c = malloc(sizeof(double) * (size_t)g.nv);
    for (int v = 0; v < g.nv; v++) c[v] = urand(&seed) - 0.5;
    double maxdiff[3] = {0, 0, 0};
    int npatch = 0;
    for (int t = 0; m && t < m->nt; t++) {
        int sq = t / 2, o = t & 1, i = sq % NX, j = sq / NX;
        if (i < 1 || j < 1 || i > NX - 3 || j > NY - 3) continue; /* patch needs interior vertices */
        lcem_loop_patch p, q;
        lcem_error err;
        CHECK(lcem_loop_patch_build(m, t, &p, &err) == 0);
        CHECK(p.regular && p.nctrl == 12);
        npatch++;
        int di[12], dj[12];
        lcem_boxspline_offsets(o, di, dj);
        q = p;
        q.regular = 0; /* the general path on the same patch */
        for (int r = 0; r < 40; r++) {
            double x1 = urand(&seed), x2 = urand(&seed);
            if (x1 + x2 > 1) x1 = 1 - x1, x2 = 1 - x2;
            if (r == 0) x1 = x2 = 0;
            /* lattice point of (x1, x2): orientation 0: t0 + x1 (1,0) + x2 (1,1); 1: x1 (1,1) + x2 (0,1) */
            double s = o == 0 ? x1 + x2 : x1, tt = o == 0 ? x2 : x1 + x2;
            double B[12], dB[12][2], d2B[12][3];
            lcem_boxspline_eval(o, s, tt, B, dB, d2B);
            sval ref = {0};
            for (int k = 0; k < 12; k++) {
                double v = c[(j + dj[k]) * (NX + 1) + i + di[k]];
                double gs = dB[k][0], gt = dB[k][1], hss = d2B[k][0], hst = d2B[k][1], htt = d2B[k][2];
                ref.f += B[k] * v;
                if (o == 0) { /* d/dx1 = ds, d/dx2 = ds + dt */
                    ref.g[0] += gs * v, ref.g[1] += (gs + gt) * v;
                    ref.H[0] += hss * v, ref.H[1] += (hss + hst) * v, ref.H[2] += (hss + 2 * hst + htt) * v;
                } else { /* d/dx1 = ds + dt, d/dx2 = dt */
                    ref.g[0] += (gs + gt) * v, ref.g[1] += gt * v;
                    ref.H[0] += (hss + 2 * hst + htt) * v, ref.H[1] += (hst + htt) * v, ref.H[2] += htt * v;
                }
            }
            sval a, b;
            CHECK(surf(&p, c, x1, x2, &a) == 0);
            CHECK(surf(&q, c, x1, x2, &b) == 0);
            const sval *pr[2] = {&a, &b};
            for (int w = 0; w < 2; w++) {
                maxdiff[0] = fmax(maxdiff[0], fabs(pr[w]->f - ref.f));
                for (int d = 0; d < 2; d++) maxdiff[1] = fmax(maxdiff[1], fabs(pr[w]->g[d] - ref.g[d]));
                for (int d = 0; d < 3; d++) maxdiff[2] = fmax(maxdiff[2], fabs(pr[w]->H[d] - ref.H[d]));
            }
        }
        if (o == 0) /* in orientation 0 the patch order is the box spline's */
            for (int k = 0; k < 12; k++) CHECK(p.ctrl[k] == (j + dj[k]) * (NX + 1) + i + di[k]);
    }
    CHECK(npatch == 2 * (NX - 3) * (NY - 3));
    CHECK_ABS(maxdiff[0], 0, 2e-15);
    CHECK_ABS(maxdiff[1], 0, 4e-15);
    CHECK_ABS(maxdiff[2], 0, 2e-14);
    fprintf(stderr, "regular vs box spline: %.2g %.2g %.2g\n", maxdiff[0], maxdiff[1], maxdiff[2]);
    free(c);
    lcem_trimesh_destroy(&m);
    lcem_meshgen_free(&g);
}

/* ---- continuity across an edge in the lattice chart ------------------------------ */

/* Chart of triangle a: its vertices at (0,0), (1,0), (1,1).  Triangle b
 * shares an edge with a; its vertices get chart positions (the third by the
 * parallelogram rule), and a point with coordinates eta in b has
 * coordinates xi = A eta + o in a. */
static int edge_map(const lcem_trimesh *m, int ta, int tb, double A[4], double o[2])
{
    const double P[3][2] = {{0, 0}, {1, 0}, {1, 1}};
    double Q[3][2];
    int found = 0, opp_a = -1, third_b = -1;
    for (int k = 0; k < 3; k++) {
        int v = m->tri[3 * tb + k], ia = -1;
        for (int l = 0; l < 3; l++)
            if (m->tri[3 * ta + l] == v) ia = l;
        if (ia >= 0) {
            Q[k][0] = P[ia][0], Q[k][1] = P[ia][1];
            found++;
        } else {
            third_b = k;
        }
    }
    if (found != 2) return -1;
    for (int l = 0; l < 3; l++) {
        int v = m->tri[3 * ta + l], inb = 0;
        for (int k = 0; k < 3; k++) inb |= m->tri[3 * tb + k] == v;
        if (!inb) opp_a = l;
    }
    double sx = 0, sy = 0;
    for (int k = 0; k < 3; k++)
        if (k != third_b) sx += Q[k][0], sy += Q[k][1];
    Q[third_b][0] = sx - P[opp_a][0];
    Q[third_b][1] = sy - P[opp_a][1];
    /* chart point X = Q0 + e1 (Q1 - Q0) + e2 (Q2 - Q0); xi2 = X_y, xi1 = X_x - X_y */
    double e1x = Q[1][0] - Q[0][0], e1y = Q[1][1] - Q[0][1], e2x = Q[2][0] - Q[0][0], e2y = Q[2][1] - Q[0][1];
    A[0] = e1x - e1y, A[1] = e2x - e2y, A[2] = e1y, A[3] = e2y;
    o[0] = Q[0][0] - Q[0][1], o[1] = Q[0][1];
    return 0;
}

/* Compare value, gradient and Hessian of the surfaces of ta and tb at the
 * point of their common edge at fraction u from its first vertex (in tb's
 * order); returns the largest relative mismatch of each order. */
static void compare_edge(const lcem_trimesh *m, const double *c, int ta, int tb, double u, double mis[3])
{
    lcem_loop_patch pa, pb;
    lcem_error err;
    if (lcem_loop_patch_build(m, ta, &pa, &err) || lcem_loop_patch_build(m, tb, &pb, &err)) {
        CHECK(0);
        return;
    }
    double A[4], o[2];
    if (edge_map(m, ta, tb, A, o)) {
        CHECK(0);
        return;
    }
    /* the common edge in tb: the two vertices shared with ta */
    int k0 = -1, k1 = -1;
    for (int k = 0; k < 3; k++) {
        int v = m->tri[3 * tb + k], in = 0;
        for (int l = 0; l < 3; l++) in |= m->tri[3 * ta + l] == v;
        if (in) {
            if (k0 < 0) k0 = k;
            else k1 = k;
        }
    }
    double bb[3] = {0, 0, 0};
    bb[k0] = 1 - u, bb[k1] = u;
    double e1 = bb[1], e2 = bb[2];
    double x1 = A[0] * e1 + A[1] * e2 + o[0], x2 = A[2] * e1 + A[3] * e2 + o[1];
    x1 = fmax(x1, 0), x2 = fmax(x2, 0);
    sval sa, sb;
    if (surf(&pa, c, x1, x2, &sa) || surf(&pb, c, e1, e2, &sb)) {
        CHECK(0);
        return;
    }
    /* gradient in eta: A^T g; Hessian A^T H A */
    double g[2] = {A[0] * sa.g[0] + A[2] * sa.g[1], A[1] * sa.g[0] + A[3] * sa.g[1]};
    double H11 = sa.H[0], H12 = sa.H[1], H22 = sa.H[2];
    double h[3] = {A[0] * (H11 * A[0] + H12 * A[2]) + A[2] * (H12 * A[0] + H22 * A[2]),
                   A[0] * (H11 * A[1] + H12 * A[3]) + A[2] * (H12 * A[1] + H22 * A[3]),
                   A[1] * (H11 * A[1] + H12 * A[3]) + A[3] * (H12 * A[1] + H22 * A[3])};
    double sg = fmax(1.0, fmax(fabs(sb.g[0]), fabs(sb.g[1])));
    double sh = fmax(1.0, fmax(fabs(sb.H[0]), fmax(fabs(sb.H[1]), fabs(sb.H[2]))));
    mis[0] = fmax(mis[0], fabs(sa.f - sb.f));
    for (int d = 0; d < 2; d++) mis[1] = fmax(mis[1], fabs(g[d] - sb.g[d]) / sg);
    for (int d = 0; d < 3; d++) mis[2] = fmax(mis[2], fabs(h[d] - sb.H[d]) / sh);
}

/* every interior edge between two triangles whose vertices are interior */
static void all_edges(const lcem_trimesh *m, const double *c, const int *usable, const double *us, int nu,
                      double mis[3])
{
    for (int h = 0; h < 3 * m->nt; h++) {
        int tw = m->twin[h];
        if (tw < 0 || !usable[h / 3] || !usable[tw / 3]) continue;
        for (int k = 0; k < nu; k++) compare_edge(m, c, h / 3, tw / 3, us[k], mis);
    }
}

/* partition of unity and finite differences at random points */
static void pu_and_fd(const lcem_loop_patch *p, const double *c, unsigned *seed, double res[4])
{
    for (int r = 0; r < 10; r++) {
        double x1, x2;
        do { /* every barycentric coordinate >= 0.1 */
            x1 = 0.1 + 0.8 * urand(seed), x2 = 0.1 + 0.8 * urand(seed);
        } while (x1 + x2 > 0.9);
        if (r == 0) x1 = 1e-3, x2 = 2e-3; /* deep in the corner */
        double N[LCEM_LOOP_MAXCTRL], dN[LCEM_LOOP_MAXCTRL][2], d2N[LCEM_LOOP_MAXCTRL][3];
        lcem_error err;
        CHECK(lcem_loop_eval(p, x1, x2, N, dN, d2N, &err) == 0);
        double s0 = 0, s1[2] = {0, 0}, s2[3] = {0, 0, 0};
        for (int k = 0; k < p->nctrl; k++) {
            s0 += N[k];
            for (int d = 0; d < 2; d++) s1[d] += dN[k][d];
            for (int d = 0; d < 3; d++) s2[d] += d2N[k][d];
        }
        res[0] = fmax(res[0], fabs(s0 - 1));
        for (int d = 0; d < 2; d++) res[1] = fmax(res[1], fabs(s1[d]));
        for (int d = 0; d < 3; d++) res[1] = fmax(res[1], fabs(s2[d]));
        /* central differences (step relative to the distance to the corner) */
        double d = 1e-5 * fmin(1.0, 20 * fmin(x1, x2)), ff[2][2];
        sval s, sp, sm;
        CHECK(surf(p, c, x1, x2, &s) == 0);
        for (int a = 0; a < 2; a++) {
            double e[2] = {a == 0 ? d : 0, a == 1 ? d : 0};
            CHECK(surf(p, c, x1 + e[0], x2 + e[1], &sp) == 0);
            CHECK(surf(p, c, x1 - e[0], x2 - e[1], &sm) == 0);
            ff[a][0] = (sp.g[0] - sm.g[0]) / (2 * d);
            ff[a][1] = (sp.g[1] - sm.g[1]) / (2 * d);
            double gfd = (sp.f - sm.f) / (2 * d);
            double sc = fmax(1.0, fabs(s.g[a]));
            res[2] = fmax(res[2], fabs(gfd - s.g[a]) / sc);
        }
        double sc = fmax(1.0, fmax(fabs(s.H[0]), fmax(fabs(s.H[1]), fabs(s.H[2]))));
        res[3] = fmax(res[3], fmax(fabs(ff[0][0] - s.H[0]), fmax(fabs(ff[0][1] - s.H[1]), fabs(ff[1][1] - s.H[2]))) / sc);
    }
}

/* partition of unity (value, derivatives), finite differences (1st, 2nd),
 * continuity across edges (C0, C1, C2): the same tolerances everywhere */
static void check_all(const char *name, const double res[4], const double mis[3])
{
    fprintf(stderr, "%s: PU %.1e/%.1e  FD %.1e/%.1e  C0 %.1e C1 %.1e C2 %.1e\n", name, res[0], res[1], res[2], res[3],
            mis[0], mis[1], mis[2]);
    CHECK_ABS(res[0], 0, 1e-14);
    CHECK_ABS(res[1], 0, 1e-11);
    CHECK_ABS(res[2], 0, 1e-7);
    CHECK_ABS(res[3], 0, 1e-6);
    CHECK_ABS(mis[0], 0, 1e-14);
    CHECK_ABS(mis[1], 0, 1e-11);
    CHECK_ABS(mis[2], 0, 1e-9);
}

static void test_star(int n)
{
    lcem_meshgen_out g;
    lcem_error err;
    CHECK(lcem_meshgen_star(n, 5, 1.0, &g, &err) == 0);
    lcem_trimesh *m = mesh_of(&g, 1);
    if (!m) return;
    CHECK(m->valence[0] == n);
    unsigned seed = 1000u + (unsigned)n;
    double *c = malloc(sizeof(double) * (size_t)m->nv);
    for (int v = 0; v < m->nv; v++) c[v] = urand(&seed) - 0.5;
    int *usable = calloc((size_t)m->nt, sizeof(int));
    for (int t = 0; t < m->nt; t++) {
        int ok = 1;
        for (int k = 0; k < 3; k++) ok &= !m->on_boundary[m->tri[3 * t + k]];
        usable[t] = ok;
    }
    double res[4] = {0, 0, 0, 0}, mis[3] = {0, 0, 0};
    for (int t = 0; t < m->nt; t++) {
        if (!usable[t]) continue;
        lcem_loop_patch p;
        CHECK(lcem_loop_patch_build(m, t, &p, &err) == 0);
        int ev = m->tri[3 * t] == 0 || m->tri[3 * t + 1] == 0 || m->tri[3 * t + 2] == 0;
        /* near a valence-3 vertex the rings of a regular triangle overlap
         * (fewer than 12 distinct points): the general path serves it */
        if (ev) CHECK(p.nctrl == n + 6 && p.regular == (n == 6));
        else CHECK(p.regular == (p.nctrl == 12) && (p.nctrl == 12 || n == 3));
        if (ev || t % 7 == 0) pu_and_fd(&p, c, &seed, res);
        if (!ev) continue;
        CHECK(m->tri[3 * t] == 0); /* the star's triangles start at the centre */
        /* the limit mask at the vertex itself, and the approach to it */
        double w[LCEM_TRIMESH_MAX_VALENCE + 1];
        int nb[LCEM_TRIMESH_MAX_VALENCE + 1];
        CHECK(lcem_loop_limit_mask(m, 0, w, NULL, NULL, &err) == n);
        lcem_trimesh_fan(m, 0, nb, NULL, LCEM_TRIMESH_MAX_VALENCE + 1);
        double lim = w[0] * c[0];
        for (int k = 0; k < n; k++) lim += w[1 + k] * c[nb[k]];
        double N[LCEM_LOOP_MAXCTRL], dN[LCEM_LOOP_MAXCTRL][2];
        CHECK(lcem_loop_eval(&p, 0, 0, N, NULL, NULL, &err) == 0);
        double f0 = 0, f1 = 0;
        for (int k = 0; k < p.nctrl; k++) f0 += N[k] * c[p.ctrl[k]];
        CHECK_ABS(f0, lim, 1e-15);
        CHECK(lcem_loop_eval(&p, 1e-14, 2e-14, N, NULL, NULL, &err) == 0);
        for (int k = 0; k < p.nctrl; k++) f1 += N[k] * c[p.ctrl[k]];
        CHECK_ABS(f1, lim, 1e-10);
        int rc = lcem_loop_eval(&p, 0, 0, N, dN, NULL, &err);
        if (n != 6) CHECK(rc == LCEM_ERR_INVALID && strstr(err.msg, "extraordinary vertex"));
        /* a batch gives the same bits as single points */
        double xi[8] = {0.2, 0.1, 1e-9, 3e-9, 0.45, 0.45, 0.7, 0.05};
        double Nb[4 * LCEM_LOOP_MAXCTRL], dNb[4 * LCEM_LOOP_MAXCTRL * 2], d2Nb[4 * LCEM_LOOP_MAXCTRL * 3];
        CHECK(lcem_loop_eval_batch(&p, 4, xi, Nb, dNb, d2Nb, &err) == 0);
        for (int j = 0; j < 4; j++) {
            double N1[LCEM_LOOP_MAXCTRL], dN1[LCEM_LOOP_MAXCTRL][2], d2N1[LCEM_LOOP_MAXCTRL][3];
            CHECK(lcem_loop_eval(&p, xi[2 * j], xi[2 * j + 1], N1, dN1, d2N1, &err) == 0);
            int K = p.nctrl;
            CHECK(memcmp(N1, Nb + j * K, sizeof(double) * K) == 0);
            CHECK(memcmp(dN1, dNb + j * K * 2, sizeof(double) * K * 2) == 0);
            CHECK(memcmp(d2N1, d2Nb + j * K * 3, sizeof(double) * K * 3) == 0);
        }
        /* outside the triangle */
        CHECK(lcem_loop_eval(&p, 0.7, 0.4, N, NULL, NULL, &err) == LCEM_ERR_INVALID);
    }
    const double us[] = {0.7, 0.4, 0.1, 1e-2, 1e-4, 1e-6};
    all_edges(m, c, usable, us, 6, mis);
    char name[32];
    snprintf(name, sizeof name, "valence %2d", n);
    check_all(name, res, mis);
    free(usable);
    free(c);
    lcem_trimesh_destroy(&m);
    lcem_meshgen_free(&g);
}

/* closed meshes whose every triangle has three extraordinary vertices */
static void test_closed(const char *name, int nv, const double *x, int nt, const int *t)
{
    lcem_trimesh *m = NULL;
    lcem_error err;
    CHECK(lcem_trimesh_create(nv, x, nt, t, NULL, &m, &err) == 0);
    if (!m) return;
    unsigned seed = 99;
    double *c = malloc(sizeof(double) * (size_t)nv);
    for (int v = 0; v < nv; v++) c[v] = urand(&seed) - 0.5;
    int *usable = malloc(sizeof(int) * (size_t)nt);
    for (int k = 0; k < nt; k++) usable[k] = 1;
    double res[4] = {0, 0, 0, 0}, mis[3] = {0, 0, 0};
    for (int k = 0; k < nt; k++) {
        lcem_loop_patch p;
        CHECK(lcem_loop_patch_build(m, k, &p, &err) == 0);
        CHECK(!p.regular);
        pu_and_fd(&p, c, &seed, res);
    }
    const double us[] = {0.5, 0.2, 1e-3};
    all_edges(m, c, usable, us, 3, mis);
    check_all(name, res, mis);
    free(usable);
    free(c);
    lcem_trimesh_destroy(&m);
}

static void test_platonic(void)
{
    const double tx[] = {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1};
    const int tt[] = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
    test_closed("tetrahedron", 4, tx, 4, tt);
    const double ox[] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    const int ot[] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    test_closed("octahedron", 6, ox, 8, ot);
    const double p = (1 + sqrt(5.0)) / 2;
    const double ix[] = {-1, p, 0, 1, p, 0, -1, -p, 0, 1, -p, 0, 0, -1, p, 0, 1, p,
                         0, -1, -p, 0, 1, -p, p, 0, -1, p, 0, 1, -p, 0, -1, -p, 0, 1};
    const int it[] = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
                      3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
    test_closed("icosahedron", 12, ix, 20, it);
}

int main(void)
{
    test_regular();
    for (int n = 3; n <= LCEM_TRIMESH_MAX_VALENCE; n++) test_star(n);
    test_platonic();
    return test_summary("loop_eval");
}
