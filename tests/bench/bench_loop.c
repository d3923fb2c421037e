/*
 * tests/bench/bench_loop.c - the measurements of docs/loop.md (run by
 * tools/make_docs_loop.sh; one section per argument):
 *
 *   quadrature   error of the composite rule of loop_quad.h on the elements
 *                at an extraordinary vertex, against degree and levels;
 *   convergence  area and int |lap x|^2 of a smooth graph surface over the
 *                star of an extraordinary vertex, errors and orders against h
 *                under exact refinement of the reference;
 *   boundary     accuracy of the trace and slope of positioned and clamped
 *                edges on curved outlines (loop_bc.h);
 *   refinement   the limit surface before and after exact refinement;
 *   meshes       quality of lcem's own meshes (meshgen.h).
 *
 * Measures, never asserts; prints Markdown.  Everything is computed with
 * the public functions of core/fem/loop.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/loop.h"
#include "fem/loop/loop_bc.h"
#include "fem/loop/loop_tables.h"
#include "fem/loop/meshgen.h"

/* ---- the smooth surface z = f(X, Y): a Gaussian bump at the vertex ---------------------
 * Analytic, and below 2e-11 of its peak on the boundary of the integration
 * region (which stays 0.4 away from the vertex), so that the region's
 * boundary adds no error terms of its own: what is measured is the
 * interior, and the vertex. */
#define F_AMP 0.2
#define F_SIG 0.08
static const double f_c[2] = {0.02, -0.01};

static double f_val(double x, double y)
{
    double dx = x - f_c[0], dy = y - f_c[1];
    return F_AMP * exp(-(dx * dx + dy * dy) / (F_SIG * F_SIG));
}

static void f_grad(double x, double y, double g[2])
{
    double v = f_val(x, y), s2 = F_SIG * F_SIG;
    g[0] = -2 * (x - f_c[0]) / s2 * v;
    g[1] = -2 * (y - f_c[1]) / s2 * v;
}

static double f_lap(double x, double y)
{
    double dx = x - f_c[0], dy = y - f_c[1], s2 = F_SIG * F_SIG;
    return f_val(x, y) * (4 * (dx * dx + dy * dy) / (s2 * s2) - 4 / s2);
}

/* int over the plane of (lap f)^2 = 4 pi A^2 / sigma^2 */
static double f_lap2_plane(void) { return 4 * M_PI * F_AMP * F_AMP / (F_SIG * F_SIG); }

/* int over the plane of sqrt(1 + |grad f|^2) - 1 (f is radial about c):
 * 2 pi int_0^10sigma (sqrt(1 + f'(r)^2) - 1) r dr, composite 10-point
 * Gauss-Legendre on 400 panels (converged to rounding) */
static double f_excess_plane(void)
{
    static const double x[5] = {0.1488743389816312, 0.4333953941292472, 0.6794095682990244, 0.8650633666889845,
                                0.9739065285171717};
    static const double w[5] = {0.2955242247147529, 0.2692667193099963, 0.2190863625159820, 0.1494513491505806,
                                0.0666713443086881};
    const int np = 400;
    double R = 10 * F_SIG, hp = R / np, s = 0;
    for (int p = 0; p < np; p++)
        for (int k = 0; k < 10; k++) {
            double r = hp * (p + 0.5 * (1 + (k < 5 ? -x[k] : x[k - 5]))), wk = 0.5 * hp * w[k < 5 ? k : k - 5];
            double g = 2 * r / (F_SIG * F_SIG) * F_AMP * exp(-r * r / (F_SIG * F_SIG));
            s += wk * g * g / (sqrt(1 + g * g) + 1) * r;
        }
    return 2 * M_PI * s;
}

static void die(const lcem_error *err)
{
    fprintf(stderr, "bench_loop: %s\n", err->msg);
    exit(1);
}

/* ---- nets: a star refined by exact subdivision ---------------------------------------- */

typedef struct level {
    lcem_loop_net *net;
    double *X; /* reference control points (exact refinement of the coarse net) */
} level;

static void make_levels(int n, int rings, double h, int nlev, level *lv)
{
    lcem_meshgen_out g;
    lcem_error err;
    lcem_trimesh *ph = NULL;
    lcem_trimesh_opts o = {.planar = 1};
    if (lcem_meshgen_star(n, rings, h, &g, &err) || lcem_trimesh_create(g.nv, g.xyz, g.nt, g.tri, &o, &ph, &err) ||
        lcem_loop_net_create(ph, NULL, &lv[0].net, &err))
        die(&err);
    lcem_meshgen_free(&g);
    lcem_trimesh_destroy(&ph);
    int nx = lv[0].net->nphys + lv[0].net->nghost;
    lv[0].X = malloc(sizeof(double) * 3 * (size_t)nx);
    memcpy(lv[0].X, lv[0].net->mesh->xyz, sizeof(double) * 3 * (size_t)nx);
    for (int l = 1; l < nlev; l++) {
        lcem_loop_prolong P;
        if (lcem_loop_net_refine(lv[l - 1].net, &lv[l].net, &P, &err)) die(&err);
        lv[l].X = malloc(sizeof(double) * 3 * (size_t)P.nrow);
        lcem_loop_prolong_apply(&P, lv[l - 1].X, lv[l].X);
        lcem_loop_prolong_free(&P);
    }
}

static void free_levels(level *lv, int nlev)
{
    for (int l = 0; l < nlev; l++) {
        lcem_loop_net_destroy(&lv[l].net);
        free(lv[l].X);
    }
}

static int graph_map(void *ud, const double X[3], double out[3], lcem_error *err)
{
    (void)ud, (void)err;
    out[0] = X[0], out[1] = X[1], out[2] = f_val(X[0], X[1]);
    return 0;
}

/* control points of the graph of f over the reference: interpolating it at
 * the vertices' limit points */
static double *graph_controls(const level *L)
{
    int nx = L->net->nphys + L->net->nghost;
    double *x = malloc(sizeof(double) * 3 * (size_t)nx);
    lcem_error err;
    if (lcem_loop_net_interpolate(L->net, L->X, graph_map, NULL, x, NULL, &err)) die(&err);
    return x;
}

/* ---- integrals over a range of elements -------------------------------------------------- */

typedef struct integ {
    double area, lap2;         /* discrete: area of x minus the reference area, int |lap x|^2 dA */
    double area_ex, lap2_ex;   /* exact f over the same reference region */
    double ref_area;           /* area of the reference region */
    long points;
} integ;

static integ integrate(const level *L, const double *x, int e0, int e1, const lcem_loop_quad_opts *q, int want_exact)
{
    integ r = {0};
    lcem_error err;
    const lcem_loop_net *n = L->net;
    enum { CAP = 20000 };
    static double xi[2 * CAP], w[CAP], N[CAP * LCEM_LOOP_MAXCTRL], dN[2 * CAP * LCEM_LOOP_MAXCTRL],
        d2N[3 * CAP * LCEM_LOOP_MAXCTRL];
    for (int e = e0; e < e1; e++) {
        const lcem_loop_patch *p = &n->patch[e];
        int irr[3], K = p->nctrl;
        lcem_loop_quad_corners(p, irr);
        int nq = lcem_loop_quad_points(irr, q, CAP, xi, w, &err);
        if (nq < 0 || lcem_loop_eval_batch(p, nq, xi, N, dN, d2N, &err)) die(&err);
        double P[3 * LCEM_LOOP_MAXCTRL], Wk[4 * LCEM_LOOP_MAXCTRL];
        for (int k = 0; k < K; k++) memcpy(P + 3 * k, L->X + 3 * p->ctrl[k], 3 * sizeof(double));
        for (int j = 0; j < nq; j++) {
            double J, Xp[3];
            if (lcem_loop_weights(K, N + (size_t)j * K, dN + (size_t)j * 2 * K, d2N + (size_t)j * 3 * K, P, Wk, &J, Xp, e,
                                  &err))
                die(&err);
            double B[4][3] = {{0}};
            for (int k = 0; k < K; k++)
                for (int b = 1; b < 4; b++)
                    for (int c = 0; c < 3; c++) B[b][c] += Wk[4 * k + b] * x[3 * p->ctrl[k] + c];
            double cr[3] = {B[1][1] * B[2][2] - B[1][2] * B[2][1], B[1][2] * B[2][0] - B[1][0] * B[2][2],
                            B[1][0] * B[2][1] - B[1][1] * B[2][0]};
            double dA = w[j] * J;
            /* the excess over the reference area, summed as such so that it
             * keeps its relative accuracy */
            double c2 = cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2];
            r.area += dA * (c2 - 1) / (sqrt(c2) + 1);
            r.ref_area += dA;
            r.lap2 += dA * (B[3][0] * B[3][0] + B[3][1] * B[3][1] + B[3][2] * B[3][2]);
            if (want_exact) {
                double g[2], l = f_lap(Xp[0], Xp[1]);
                f_grad(Xp[0], Xp[1], g);
                double g2 = g[0] * g[0] + g[1] * g[1];
                r.area_ex += dA * g2 / (sqrt(1 + g2) + 1);
                r.lap2_ex += dA * l * l;
            }
            r.points++;
        }
    }
    return r;
}

/* the elements of level l that descend from the coarse triangles of the
 * star's first two rings (they come first in meshgen_star): 4 n of them */
static void star_range(const level *lv, int l, int *e0, int *e1)
{
    int n = lv[0].net->mesh->valence[0];
    *e0 = 0;
    *e1 = 4 * n << (2 * l);
}

/* ---- sections ---------------------------------------------------------------------------- */

static void section_quadrature(void)
{
    const int vals[] = {3, 4, 5, 7, 8};
    const int degs[] = {4, 6, 8}, levs[] = {0, 2, 4, 6, 8, 12};
    printf("Discrete surface: the graph of f over the star mesh of the valence (3 rings, h = 1/4, refined once "
           "exactly, so h = 1/8), z interpolating f at the vertices' limit points.  Integrals over the elements that "
           "touch the extraordinary vertex; each entry is the relative difference to the composite rule with "
           "degree 12 and 24 levels, for the area excess (area - reference area) | the integral of |lap x|^2.\n\n");
    printf("| valence | degree |");
    for (size_t k = 0; k < sizeof levs / sizeof *levs; k++) printf(" L = %d |", levs[k]);
    printf(" points per element at L = 4 |\n|---:|---:|");
    for (size_t k = 0; k < sizeof levs / sizeof *levs; k++) printf("---:|");
    printf("---:|\n");
    double dflt[5][2];
    long dpts = 0;
    const lcem_loop_quad_opts qd0 = LCEM_LOOP_QUAD_DEFAULTS;
    for (size_t v = 0; v < sizeof vals / sizeof *vals; v++) {
        level lv[2];
        make_levels(vals[v], 3, 0.25, 2, lv);
        double *x = graph_controls(&lv[1]);
        /* the elements at the vertex: corner children 0 of the coarse star's first ring */
        lcem_loop_quad_opts ref = {.degree = 12, .ev_levels = 24, .ev_degree = 12};
        integ R = {0};
        for (int e = 0; e < vals[v]; e++) {
            integ t = integrate(&lv[1], x, 4 * e, 4 * e + 1, &ref, 0);
            R.area += t.area, R.lap2 += t.lap2;
        }
        for (size_t d = 0; d < sizeof degs / sizeof *degs; d++) {
            printf("| %d | %d |", vals[v], degs[d]);
            long pts = 0;
            for (size_t k = 0; k < sizeof levs / sizeof *levs; k++) {
                lcem_loop_quad_opts q = {.degree = degs[d], .ev_levels = levs[k], .ev_degree = degs[d]};
                integ S = {0};
                for (int e = 0; e < vals[v]; e++) {
                    integ t = integrate(&lv[1], x, 4 * e, 4 * e + 1, &q, 0);
                    S.area += t.area, S.lap2 += t.lap2, S.points += t.points;
                }
                printf(" %.1e \\| %.1e |", fabs(S.area - R.area) / fabs(R.area), fabs(S.lap2 - R.lap2) / R.lap2);
                if (levs[k] == 4) pts = S.points / vals[v];
            }
            printf(" %ld |\n", pts);
        }
        const lcem_loop_quad_opts qd = LCEM_LOOP_QUAD_DEFAULTS;
        integ D = {0};
        for (int e = 0; e < vals[v]; e++) {
            integ t = integrate(&lv[1], x, 4 * e, 4 * e + 1, &qd, 0);
            D.area += t.area, D.lap2 += t.lap2, D.points += t.points;
        }
        dflt[v][0] = fabs(D.area - R.area) / fabs(R.area), dflt[v][1] = fabs(D.lap2 - R.lap2) / R.lap2;
        dpts = D.points / vals[v];
        free(x);
        free_levels(lv, 2);
    }
    printf("\nThe default rule (degree %d on regular elements; %d levels of degree %d at an extraordinary vertex, %ld "
           "points per such element) on the same elements, relative error of the area excess | of int |lap x|^2:",
           qd0.degree, qd0.ev_levels, qd0.ev_degree, dpts);
    for (size_t v = 0; v < sizeof vals / sizeof *vals; v++)
        printf("%s valence %d: %.1e | %.1e", v ? ";" : "", vals[v], dflt[v][0], dflt[v][1]);
    printf(".\n\n");
}

static int below, entries; /* default-rule errors below the discretisation error */

static void row(int n, int l, const integ *r, const integ *d, double *pa, double *pl)
{
    double ea = fabs(r->area - r->area_ex) / r->area_ex, el = fabs(r->lap2 - r->lap2_ex) / r->lap2_ex;
    double qa = fabs(d->area - r->area) / r->area, ql = fabs(d->lap2 - r->lap2) / r->lap2;
    below += (qa < ea) + (ql < el), entries += 2;
    printf("| %d | %d | 1/%d | %.12e | %.3e |", n, l, 4 << l, r->area, ea);
    if (l) printf(" %.2f |", log2(*pa / ea));
    else printf(" - |");
    printf(" %.10f | %.3e |", r->lap2, el);
    if (l) printf(" %.2f |", log2(*pl / el));
    else printf(" - |");
    printf(" %.1e \\| %.1e |\n", qa, ql);
    *pa = ea, *pl = el;
}

static void section_convergence(int nlev)
{
    const int vals[] = {3, 4, 5, 6, 7, 8};
    lcem_loop_quad_opts q = {.degree = 8, .ev_levels = 16, .ev_degree = 8};
    lcem_loop_quad_opts qc = {.degree = 12, .ev_levels = 24, .ev_degree = 12};
    printf("Reference: the star mesh of the valence (3 rings, h0 = 1/4: the disc of radius 3/4 about the vertex), "
           "refined exactly, so the reference parametrisation and the region below are the same at every level.  "
           "Surface: the graph of the Gaussian f = %g exp(-|X - c|^2 / %g^2), c = (%g, %g) next to the vertex, z "
           "interpolating f at the limit points of the vertices.  Integrals over the region covered by the coarse "
           "triangles of the first two rings (at least 0.4 from the vertex, where f < 2e-11 %g); exact values: the "
           "integrals of the exact f over the whole plane, int (lap f)^2 = 4 pi A^2 / sigma^2 and the area excess by "
           "a converged radial quadrature.  Composite rule: degree 8, 16 levels.  Orders are "
           "log2 of successive error ratios.  The last column is the relative difference (area excess | int "
           "|lap x|^2) that the default rule of loop_quad.h (degree %d, %d levels of degree %d at extraordinary "
           "vertices) makes on the same discrete surface.\n\n",
           F_AMP, F_SIG, f_c[0], f_c[1], F_AMP, ((lcem_loop_quad_opts)LCEM_LOOP_QUAD_DEFAULTS).degree,
           ((lcem_loop_quad_opts)LCEM_LOOP_QUAD_DEFAULTS).ev_levels, ((lcem_loop_quad_opts)LCEM_LOOP_QUAD_DEFAULTS).ev_degree);
    printf("| valence | level | h | area excess | rel. error | order | int \\|lap x\\|^2 | rel. error | order | "
           "default rule: quadrature error |\n");
    printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    double qcheck = 0, plane = 0, fin[6][4];
    for (size_t v = 0; v < sizeof vals / sizeof *vals; v++) {
        level *lv = malloc(sizeof *lv * (size_t)nlev);
        make_levels(vals[v], 3, 0.25, nlev, lv);
        double pa = 0, pl = 0;
        for (int l = 0; l < nlev; l++) {
            double *x = graph_controls(&lv[l]);
            int e0, e1;
            star_range(lv, l, &e0, &e1);
            integ r = integrate(&lv[l], x, e0, e1, &q, 1);
            /* the exact values: f is below 2e-11 of its peak outside the region, so its
             * integrals over the plane serve (checked against the region at the finest level) */
            if (l == nlev - 1) {
                plane = fmax(plane, fabs(r.lap2_ex - f_lap2_plane()) / f_lap2_plane());
                plane = fmax(plane, fabs(r.area_ex - f_excess_plane()) / f_excess_plane());
            }
            r.lap2_ex = f_lap2_plane();
            r.area_ex = f_excess_plane();
            const lcem_loop_quad_opts qd = LCEM_LOOP_QUAD_DEFAULTS;
            integ d = integrate(&lv[l], x, e0, e1, &qd, 0);
            if (l >= nlev - 3) { /* errors of the last three levels, for the summary */
                double ea = fabs(r.area - r.area_ex) / r.area_ex, el = fabs(r.lap2 - r.lap2_ex) / r.lap2_ex;
                if (l == nlev - 3) fin[v][0] = ea, fin[v][1] = el;
                if (l == nlev - 1) fin[v][2] = ea, fin[v][3] = el;
            }
            row(vals[v], l, &r, &d, &pa, &pl);
            if (l == 3) { /* the rule is converged: compare with a much finer one */
                integ c = integrate(&lv[l], x, e0, e1, &qc, 1);
                qcheck = fmax(qcheck, fmax(fabs(c.area - r.area) / fabs(c.area), fabs(c.lap2 - r.lap2) / c.lap2));
            }
            free(x);
        }
        free_levels(lv, nlev);
        free(lv);
    }
    printf("\nOrders fitted over the last three levels (h = 1/%d to 1/%d), area excess | int |lap x|^2:", 4 << (nlev - 3),
           4 << (nlev - 1));
    for (size_t v = 0; v < sizeof vals / sizeof *vals; v++)
        printf("%s valence %d: %.2f | %.2f", v ? ";" : "", vals[v], 0.5 * log2(fin[v][0] / fin[v][2]),
               0.5 * log2(fin[v][1] / fin[v][3]));
    printf(".  The default rule's quadrature error is below the discretisation error in %d of the %d entries.\n",
           below, entries);
    printf("\nChecks of the measurement itself: at the finest level the integrals of the exact f over the region "
           "(the same rule on the reference) differ from the plane values %.10f (int (lap f)^2) and %.12e (area "
           "excess) by at most %.1e (relative); at level 3 the degree-8/16-level rule differs from a "
           "degree-12/24-level one by at most %.1e (relative, either integral).\n\n",
           f_lap2_plane(), f_excess_plane(), plane, qcheck);
}

/* ---- boundary: trace and slope of prescribed edges ----------------------------------------- */

/* the prescribed deformation phi of the reference plane and its derivative */
static void phi(const double X[3], double x[3], double D[3][2])
{
    double a = X[0], b = X[1];
    x[0] = a + 0.05 * b * b;
    x[1] = b - 0.04 * a * b;
    x[2] = 0.3 * a * a - 0.2 * b * b + 0.1 * a * b;
    D[0][0] = 1, D[0][1] = 0.1 * b;
    D[1][0] = -0.04 * b, D[1][1] = 1 - 0.04 * a;
    D[2][0] = 0.6 * a + 0.1 * b, D[2][1] = -0.4 * b + 0.1 * a;
}

static int target(void *ud, int tag, const double X[3], const double nu[3], double x[3], double dxdnu[3],
                  lcem_error *err)
{
    (void)ud, (void)tag, (void)err;
    double D[3][2];
    phi(X, x, D);
    for (int c = 0; c < 3; c++) dxdnu[c] = D[c][0] * nu[0] + D[c][1] * nu[1];
    return 0;
}

typedef struct bres {
    double trace, slope;     /* max errors over all boundary edges */
    double trace_r, slope_r; /* over the edges whose vertices have 3 triangles (regular ghost layer) */
    double leak, drift, hmax;
    int nunk, fixed_inner; /* fit unknowns; interior physical points fixed */
} bres;

/* the trace errors of x on every prescribed edge (16 points each) */
static void measure(const lcem_loop_net *net, const lcem_trimesh *ph, const double *x, bres *r, double *pts)
{
    lcem_error err;
    int np = 0;
    for (int h = 0; h < 3 * net->nelem; h++) {
        if (net->btag[h] < 0) continue;
        int reg = ph->ntri_at[net->mesh->tri[h]] == 3 && ph->ntri_at[lcem_trimesh_he_to(net->mesh, h)] == 3;
        for (int j = 0; j < 16; j++) {
            double X[3], nu[3], p[3], sl[3], y[3], D[3][2];
            if (lcem_loop_bc_trace(net, net->mesh->xyz, x, h / 3, h % 3, (j + 0.5) / 16, X, nu, p, sl, &err)) die(&err);
            phi(X, y, D);
            double dt = 0, ds = 0;
            for (int c = 0; c < 3; c++) {
                double sc = D[c][0] * nu[0] + D[c][1] * nu[1];
                dt += (p[c] - y[c]) * (p[c] - y[c]);
                ds += (sl[c] - sc) * (sl[c] - sc);
                pts[3 * np + c] = p[c];
            }
            np++;
            r->trace = fmax(r->trace, sqrt(dt));
            r->slope = fmax(r->slope, sqrt(ds));
            if (reg) r->trace_r = fmax(r->trace_r, sqrt(dt)), r->slope_r = fmax(r->slope_r, sqrt(ds));
        }
    }
}

/* impose the edges of every tag on the flat reference and measure; then move
 * every free point by phi and measure how far the edge curve moved (0 when
 * it depends on the constrained points only) */
static bres boundary_case(const lcem_meshgen_out *g, int kind, int ties_only)
{
    lcem_error err;
    lcem_trimesh *ph = NULL;
    lcem_loop_net *net = NULL;
    lcem_trimesh_opts o = {.planar = 1};
    if (lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &o, &ph, &err) || lcem_loop_net_create(ph, NULL, &net, &err))
        die(&err);
    int tags[8], kinds[8], nt = ph->nloops;
    for (int k = 0; k < nt; k++) tags[k] = k, kinds[k] = kind;
    int nx = net->nphys + net->nghost;
    double *x = malloc(sizeof(double) * 3 * (size_t)nx);
    memcpy(x, net->mesh->xyz, sizeof(double) * 3 * (size_t)nx);
    lcem_loop_bc_spec spec = {.ntags = nt, .tags = tags, .kind = kinds, .target = target, .ties_only = ties_only};
    lcem_loop_bc bc;
    if (lcem_loop_bc_build(net, net->mesh->xyz, x, &spec, &bc, &err)) die(&err);
    lcem_loop_bc_apply(&bc, x);
    bres r = {.leak = bc.leakage, .nunk = bc.nunknowns};
    for (int v = 0; v < net->nphys; v++) r.fixed_inner += bc.kind[v] == LCEM_LOOP_DOF_FIXED && !ph->on_boundary[v];
    int nb = 0;
    for (int h = 0; h < 3 * net->nelem; h++) {
        if (net->btag[h] < 0) continue;
        nb++;
        const double *a = net->mesh->xyz + 3 * net->mesh->tri[h], *b = net->mesh->xyz + 3 * lcem_trimesh_he_to(net->mesh, h);
        r.hmax = fmax(r.hmax, hypot(a[0] - b[0], a[1] - b[1]));
    }
    double *p0 = malloc(sizeof(double) * 3 * 16 * (size_t)nb), *p1 = malloc(sizeof(double) * 3 * 16 * (size_t)nb);
    measure(net, ph, x, &r, p0);
    for (int v = 0; v < nx; v++)
        if (bc.kind[v] == LCEM_LOOP_DOF_FREE) {
            double y[3], D[3][2];
            phi(net->mesh->xyz + 3 * v, y, D);
            memcpy(x + 3 * v, y, sizeof y);
        }
    lcem_loop_bc_apply(&bc, x);
    bres moved = {0};
    measure(net, ph, x, &moved, p1);
    for (int k = 0; k < 3 * 16 * nb; k++) r.drift = fmax(r.drift, fabs(p1[k] - p0[k]));
    free(p0), free(p1);
    lcem_loop_bc_free(&bc);
    free(x);
    lcem_loop_net_destroy(&net);
    lcem_trimesh_destroy(&ph);
    return r;
}

static void order_cell(int l, double prev, double cur)
{
    if (l && prev > 0 && cur > 0) printf(" %.2f |", log2(prev / cur));
    else printf(" - |");
}

static void section_boundary(void)
{
    printf("The flat reference of each mesh with every boundary loop prescribed (the configuration is the reference "
           "with the constraints imposed), the curve and slope of the map phi(X, Y) = (X + 0.05 Y^2, Y - 0.04 X Y, "
           "0.3 X^2 - 0.2 Y^2 + 0.1 X Y) taken at the reference's boundary points; errors are the largest over 16 "
           "points per boundary edge, over all edges and over the edges whose two vertices have 3 triangles "
           "(where the ghost layer is regular).  'leakage' is the largest sum of |weights| that free control points "
           "keep on the trace (or h times on the slope) at a fit sample; 'drift' is how far the edge curve moves "
           "when every free control point is then moved by phi (0 when the curve depends on constrained points "
           "only); 'fixed inside' counts the physical interior control points the constraints fix (clamped: the "
           "first ring; positioned: the neighbours of boundary vertices without 3 triangles).\n\n");
    printf("| mesh | edges | h | unknowns | fixed inside | max \\|trace - phi\\| | order | (regular edges) | order | max "
           "\\|dx/dnu - Dphi nu\\| | order | (regular edges) | order | leakage | drift |\n");
    printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    static const double outer[] = {0, 0, 2, 0, 2, 1, 1, 1.5, 0, 1};
    static const double holes[] = {0.5, 0.4, 0.5, 0.7, 0.8, 0.7, 0.8, 0.4, 1.3, 0.3, 1.6, 0.3, 1.45, 0.6};
    static const int hn[] = {4, 3};
    const char *names[3] = {"disc R = 1", "annulus 0.4 < r < 1", "pentagon with 2 holes"};
    for (int m = 0; m < 3; m++)
        for (int kind = 1; kind <= (m == 2 ? 3 : 2); kind++) {
            const char *kname[4] = {"", "positioned", "clamped", "positioned, ties only"};
            bres prev = {0};
            for (int l = 0; l < 5; l++) {
                lcem_meshgen_out g;
                lcem_error err;
                double h = 0.5 / (1 << l);
                int rc = m == 0 ? lcem_meshgen_disc(1.0, h, &g, &err)
                         : m == 1 ? lcem_meshgen_annulus(0.4, 1.0, h, &g, &err)
                                  : lcem_meshgen_polygon(5, outer, 2, hn, holes, 0.4 * h, &g, &err);
                if (rc) die(&err);
                bres r = boundary_case(&g, kind == 3 ? 1 : kind, kind == 3);
                printf("| %s | %s | %.4f | %d | %d | %.3e |", names[m], kname[kind], r.hmax, r.nunk, r.fixed_inner,
                       r.trace);
                order_cell(l, prev.trace, r.trace);
                printf(" %.3e |", r.trace_r);
                order_cell(l, prev.trace_r, r.trace_r);
                if (kind == 2) { /* (the slope of positioned edges is free) */
                    printf(" %.3e |", r.slope);
                    order_cell(l, prev.slope, r.slope);
                    printf(" %.3e |", r.slope_r);
                    order_cell(l, prev.slope_r, r.slope_r);
                } else {
                    printf(" (free) | | | |");
                }
                printf(" %.1e | %.1e |\n", r.leak, r.drift);
                prev = r;
                lcem_meshgen_free(&g);
            }
        }
    printf("\n");
}

/* ---- exact refinement: the limit surface before and after ----------------------------------- */

static double urand(unsigned *st)
{
    *st = *st * 1103515245u + 12345u;
    return ((*st >> 8) & 0xffffff) / (double)0x1000000;
}

static void refine_case(const char *name, lcem_meshgen_out *g, int planar)
{
    lcem_error err;
    lcem_trimesh *ph = NULL;
    lcem_loop_net *n[3] = {NULL};
    lcem_trimesh_opts o = {.planar = planar};
    if (lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &o, &ph, &err) || lcem_loop_net_create(ph, NULL, &n[0], &err))
        die(&err);
    double *x[3];
    unsigned seed = 7;
    int nc = n[0]->nphys + n[0]->nghost;
    x[0] = malloc(sizeof(double) * 3 * (size_t)nc);
    for (int k = 0; k < 3 * nc; k++) x[0][k] = urand(&seed) - 0.5; /* a random net, ghosts included */
    for (int l = 0; l < 2; l++) {
        lcem_loop_prolong P;
        if (lcem_loop_net_refine(n[l], &n[l + 1], &P, &err)) die(&err);
        x[l + 1] = malloc(sizeof(double) * 3 * (size_t)P.nrow);
        lcem_loop_prolong_apply(&P, x[l], x[l + 1]);
        lcem_loop_prolong_free(&P);
    }
    double diff[3] = {0, 0, 0}, scale[3] = {0, 0, 0};
    for (int e = 0; e < n[0]->nelem; e++)
        for (int r = 0; r < 8; r++) {
            double a = urand(&seed), b = urand(&seed);
            if (a + b > 1) a = 1 - a, b = 1 - b;
            double p[3], d1[2][3], d2[3][3], q[3], e1[2][3], e2[3][3], y[2] = {a, b}, J[4] = {1, 0, 0, 1};
            int fe = e;
            if (lcem_loop_net_eval(n[0], x[0], e, a, b, p, d1, d2, &err)) die(&err);
            for (int l = 0; l < 2; l++) {
                int ch;
                double yc[2], Jl[4];
                lcem_loop_child_point(y[0], y[1], &ch, yc, Jl);
                fe = 4 * fe + ch, y[0] = yc[0], y[1] = yc[1];
                double Jn[4] = {Jl[0] * J[0] + Jl[1] * J[2], Jl[0] * J[1] + Jl[1] * J[3], Jl[2] * J[0] + Jl[3] * J[2],
                                Jl[2] * J[1] + Jl[3] * J[3]};
                memcpy(J, Jn, sizeof J);
            }
            if (lcem_loop_net_eval(n[2], x[2], fe, y[0], y[1], q, e1, e2, &err)) die(&err);
            for (int c = 0; c < 3; c++) {
                double G[2] = {J[0] * e1[0][c] + J[2] * e1[1][c], J[1] * e1[0][c] + J[3] * e1[1][c]};
                double A0 = e2[0][c] * J[0] + e2[1][c] * J[2], A1 = e2[0][c] * J[1] + e2[1][c] * J[3];
                double B0 = e2[1][c] * J[0] + e2[2][c] * J[2], B1 = e2[1][c] * J[1] + e2[2][c] * J[3];
                double H[3] = {J[0] * A0 + J[2] * B0, J[0] * A1 + J[2] * B1, J[1] * A1 + J[3] * B1};
                diff[0] = fmax(diff[0], fabs(q[c] - p[c])), scale[0] = fmax(scale[0], fabs(p[c]));
                for (int k = 0; k < 2; k++)
                    diff[1] = fmax(diff[1], fabs(G[k] - d1[k][c])), scale[1] = fmax(scale[1], fabs(d1[k][c]));
                for (int k = 0; k < 3; k++)
                    diff[2] = fmax(diff[2], fabs(H[k] - d2[k][c])), scale[2] = fmax(scale[2], fabs(d2[k][c]));
            }
        }
    printf("| %s | %d | %d | %d | %.1e | %.1e | %.1e |\n", name, n[0]->nelem, n[0]->nev, n[2]->nelem,
           diff[0] / scale[0], diff[1] / scale[1], diff[2] / scale[2]);
    for (int l = 0; l < 3; l++) {
        free(x[l]);
        lcem_loop_net_destroy(&n[l]);
    }
    lcem_trimesh_destroy(&ph);
}

static void section_refinement(void)
{
    printf("A random control net (ghosts included, not from the ghost rules) refined twice; the limit surfaces "
           "compared at 8 random points of every coarse element (position, first and second derivatives, each "
           "relative to its largest value; derivatives through the child maps).\n\n");
    printf("| mesh | elements | with an extraordinary vertex | after two refinements | position | 1st derivatives | "
           "2nd derivatives |\n|---|---:|---:|---:|---:|---:|---:|\n");
    lcem_meshgen_out g;
    lcem_error err;
    static const double outer[] = {0, 0, 2, 0, 2, 1, 1, 1.5, 0, 1};
    static const double holes[] = {0.5, 0.4, 0.5, 0.7, 0.8, 0.7, 0.8, 0.4, 1.3, 0.3, 1.6, 0.3, 1.45, 0.6};
    static const int hn[] = {4, 3};
    for (int n = 3; n <= 8; n++) {
        char name[64];
        snprintf(name, sizeof name, "star of valence %d, 3 rings", n);
        if (lcem_meshgen_star(n, 3, 0.25, &g, &err)) die(&err);
        refine_case(name, &g, 1);
        lcem_meshgen_free(&g);
    }
    if (lcem_meshgen_disc(1.0, 0.25, &g, &err)) die(&err);
    refine_case("disc", &g, 1);
    lcem_meshgen_free(&g);
    if (lcem_meshgen_polygon(5, outer, 2, hn, holes, 0.2, &g, &err)) die(&err);
    refine_case("pentagon with 2 holes", &g, 1);
    lcem_meshgen_free(&g);
    printf("\n");
}

/* ---- the generators ------------------------------------------------------------------------------- */

static void mesh_row(const char *name, double h, lcem_meshgen_out *g)
{
    lcem_error err;
    lcem_trimesh *m = NULL;
    lcem_trimesh_opts o = {.planar = 1};
    if (lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &o, &m, &err)) die(&err);
    double amin = 180, emin = INFINITY, emax = 0;
    for (int h2 = 0; h2 < 3 * m->nt; h2++) {
        const double *a = m->xyz + 3 * m->tri[h2], *b = m->xyz + 3 * lcem_trimesh_he_to(m, h2);
        const double *c = m->xyz + 3 * m->tri[h2 - h2 % 3 + (h2 % 3 + 2) % 3];
        double ux = b[0] - a[0], uy = b[1] - a[1], wx = c[0] - a[0], wy = c[1] - a[1];
        amin = fmin(amin, acos((ux * wx + uy * wy) / (hypot(ux, uy) * hypot(wx, wy))) * 180 / M_PI);
        emin = fmin(emin, hypot(ux, uy)), emax = fmax(emax, hypot(ux, uy));
    }
    int ev = 0, nb = 0, nb3 = 0;
    for (int v = 0; v < m->nv; v++) {
        if (m->on_boundary[v]) nb++, nb3 += m->ntri_at[v] == 3;
        else ev += m->valence[v] != 6;
    }
    printf("| %s | %g | %d | %d | %.1f | %.2f | %.2f | %d | %d of %d |\n", name, h, m->nv, m->nt, amin, emin / h,
           emax / h, ev, nb3, nb);
    lcem_trimesh_destroy(&m);
}

static void section_meshes(void)
{
    printf("| mesh | h | vertices | triangles | min angle (deg) | shortest edge / h | longest edge / h | interior "
           "vertices of valence != 6 | boundary vertices with 3 triangles |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    static const double outer[] = {0, 0, 2, 0, 2, 1, 1, 1.5, 0, 1};
    static const double holes[] = {0.5, 0.4, 0.5, 0.7, 0.8, 0.7, 0.8, 0.4, 1.3, 0.3, 1.6, 0.3, 1.45, 0.6};
    static const int hn[] = {4, 3};
    lcem_meshgen_out g;
    lcem_error err;
    for (int l = 0; l < 4; l++) {
        double h = 0.2 / (1 << l);
        if (lcem_meshgen_disc(1.0, h, &g, &err)) die(&err);
        mesh_row("disc R = 1", h, &g);
        lcem_meshgen_free(&g);
    }
    for (int l = 0; l < 4; l++) {
        double h = 0.2 / (1 << l);
        if (lcem_meshgen_annulus(0.4, 1.0, h, &g, &err)) die(&err);
        mesh_row("annulus 0.4 < r < 1", h, &g);
        lcem_meshgen_free(&g);
    }
    for (int l = 0; l < 4; l++) {
        double h = 0.2 / (1 << l);
        if (lcem_meshgen_polygon(5, outer, 2, hn, holes, h, &g, &err)) die(&err);
        mesh_row("pentagon with 2 holes", h, &g);
        lcem_meshgen_free(&g);
    }
    printf("\n");
}

int main(int argc, char **argv)
{
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "quadrature")) section_quadrature();
        else if (!strcmp(argv[a], "convergence")) section_convergence(7);
        else if (!strcmp(argv[a], "boundary")) section_boundary();
        else if (!strcmp(argv[a], "refinement")) section_refinement();
        else if (!strcmp(argv[a], "meshes")) section_meshes();
        else {
            fprintf(stderr, "bench_loop: unknown section '%s' (quadrature, convergence, boundary, refinement, meshes)\n",
                    argv[a]);
            return 1;
        }
    }
    return 0;
}
