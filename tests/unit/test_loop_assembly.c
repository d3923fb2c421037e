/* tests/unit/test_loop_assembly.c - assembly on a Loop net (fem/assembly.h
 * with fem/loop/loop_patches.h): on the regular three-direction mesh of a
 * rectangle it reproduces the structured box-spline energy, gradient and
 * Hessian to round-off; on a disc (extraordinary vertices, elements with
 * more points than one batch) its gradient and Hessian pass a Taylor test,
 * 1 and 2 threads give identical bits, and the pattern and the colouring
 * are consistent (no two clusters of a colour share a control point). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/assembly.h"
#include "fem/loop/loop_bc.h"
#include "fem/loop/loop_patches.h"
#include "fem/loop/meshgen.h"
#include "problem/problem.h"
#include "scene/scene.h"
#include "test_kernels.h"
#include "test_util.h"

static const lcem_energy_ops ops_lap = OPS("lap", LCEM_IN_LAPX, k_lap);
static const lcem_energy_ops ops_mem = OPS("mem", LCEM_IN_CBAR, k_mem);
static const lcem_energy_ops ops_pos = OPS("pos", LCEM_IN_POS | LCEM_IN_GRAD, k_pos);
/* a term reading x_ab, which the Loop tables do not carry (its kernel is never called) */
static const lcem_energy_ops ops_d2x = OPS("d2x", LCEM_IN_D2X, k_lap);

static void wavy(const double X[2], double out[3])
{
    out[0] = X[0] * (1 + 0.05 * sin(3 * X[1]));
    out[1] = X[1] * (1 - 0.03 * cos(2 * X[0]));
    out[2] = 0.1 * sin(X[0] + 2 * X[1]);
}

static int map_wavy(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud;
    (void)err;
    wavy(X, out);
    return 0;
}

/* A Loop discretisation of a planar mesh g: net, tables, patches. */
typedef struct disc {
    lcem_trimesh *ph;
    lcem_loop_net *net;
    lcem_loop_tables tab;
    lcem_loop_patches pt;
    int ok;
} disc;

static void disc_make(disc *d, lcem_meshgen_out *g)
{
    lcem_error err;
    lcem_trimesh_opts o = {.planar = 1};
    memset(d, 0, sizeof *d);
    CHECK(lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &o, &d->ph, &err) == 0);
    if (!d->ph) return;
    CHECK(lcem_loop_net_create(d->ph, NULL, &d->net, &err) == 0);
    if (!d->net) return;
    lcem_loop_quad_opts qo = LCEM_LOOP_QUAD_DEFAULTS;
    const double *Xref = d->net->mesh->xyz;
    int rc = lcem_loop_tables_build(&d->tab, d->net, Xref, &qo, 0, &err);
    CHECK(rc == 0);
    if (!rc) rc = lcem_loop_patches_build(&d->pt, &d->tab, d->net->nphys + d->net->nghost, Xref, &err);
    if (rc) fprintf(stderr, "loop discretisation: %s\n", err.msg);
    CHECK(rc == 0);
    d->ok = rc == 0;
}

/* The Loop discretisation of the unit disc meshed at h: 1 if made. */
static int unit_disc(disc *d, lcem_meshgen_out *g, double h)
{
    lcem_error err;
    memset(d, 0, sizeof *d);
    memset(g, 0, sizeof *g);
    int rc = lcem_meshgen_disc(1.0, h, g, &err);
    CHECK(rc == 0);
    if (!rc) disc_make(d, g);
    return d->ok;
}

static void disc_free(disc *d)
{
    if (d->ok) lcem_loop_patches_free(&d->pt);
    lcem_loop_tables_free(&d->tab);
    lcem_loop_net_destroy(&d->net);
    lcem_trimesh_destroy(&d->ph);
}

/* Energy, gradient and (psd = 0: exact) Hessian of x on the Loop net. */
static int loop_eval(const disc *d, lcem_term *const *terms, int nterms, int threads, const double *x, double *en,
                     double *g, double *h)
{
    lcem_assembler a = {.patches = &d->pt, .terms = terms, .nterms = nterms, .threads = threads};
    double et[LCEM_MAX_TERMS];
    lcem_asm_out out = {.energy = et, .grad = g, .hval = h, .admissible = 1, .bad_element = -1};
    lcem_error err;
    int rc = lcem_assemble(&a, x, &out, &err);
    if (rc) fprintf(stderr, "loop assembly: %s\n", err.msg);
    *en = 0;
    for (int t = 0; t < nterms; t++) *en += et[t];
    return rc;
}

/* Frobenius norm^2 of the symmetric matrix whose upper triangle is in CSC */
static double frob2(const lcem_pattern *p, const double *h)
{
    double s = 0;
    for (int c = 0; c < p->n; c++)
        for (int q = p->colptr[c]; q < p->colptr[c + 1]; q++) s += (p->rowind[q] == c ? 1 : 2) * h[q] * h[q];
    return s;
}

/* y += H x for the symmetric H whose upper triangle is in CSC */
static void symv(int n, const int *colptr, const int *rowind, const double *h, const double *x, double *y)
{
    for (int c = 0; c < n; c++)
        for (int q = colptr[c]; q < colptr[c + 1]; q++) {
            int r = rowind[q];
            y[r] += h[q] * x[c];
            if (r != c) y[c] += h[q] * x[r];
        }
}

/* The rectangle's lattice mesh as test_loop_tables.c builds it. */
static void lattice(int nx, int ny, double l1, double l2, lcem_meshgen_out *g)
{
    memset(g, 0, sizeof *g);
    g->nv = (nx + 1) * (ny + 1);
    g->xyz = calloc(3 * (size_t)g->nv, sizeof(double));
    g->tri = malloc(sizeof(int) * 6 * (size_t)nx * ny);
    for (int j = 0; j <= ny; j++)
        for (int i = 0; i <= nx; i++) {
            g->xyz[3 * (j * (nx + 1) + i)] = i * l1 / nx;
            g->xyz[3 * (j * (nx + 1) + i) + 1] = j * l2 / ny;
        }
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, dd = a + nx + 1, *t = g->tri + 3 * g->nt;
            t[0] = a, t[1] = b, t[2] = c, t[3] = a, t[4] = c, t[5] = dd;
            g->nt += 2;
        }
}

/* The unstructured path on the rectangle's regular mesh against the
 * structured box spline: energy, gradient and Hessian to round-off. */
static void test_rectangle(void)
{
    enum { NX = 7, NY = 5 };
    const double l1 = 1.0, l2 = 0.7, h1 = l1 / NX, h2 = l2 / NY;
    lcem_scene_opts so = LCEM_SCENE_OPTS_DEFAULT;
    so.size[0] = l1, so.size[1] = l2, so.cells[0] = NX, so.cells[1] = NY, so.threads = 1;
    lcem_scene *s = NULL;
    lcem_error err;
    CHECK(lcem_scene_create(&s, &so, &err) == 0);
    if (!s) return;
    CHECK(lcem_scene_add_term(s, "mem", &ops_mem, NULL, NULL, NULL, &err) >= 0);
    CHECK(lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err) >= 0);
    CHECK(lcem_scene_add_term(s, "pos", &ops_pos, NULL, NULL, NULL, &err) >= 0);
    CHECK(lcem_scene_set_configuration(s, map_wavy, NULL, &err) == 0);
    lcem_prob *pr = NULL;
    CHECK(lcem_scene_problem(s, &pr, &err) == 0);
    const lcem_pattern *sp = lcem_prob_pattern(pr, &err);
    CHECK(sp != NULL);
    if (!sp) return;
    const lcem_mesh *m = lcem_scene_mesh(s);
    lcem_assembler sa;
    lcem_prob_assembler(pr, &sa);
    double ets[LCEM_MAX_TERMS], *gs = malloc(sizeof(double) * 3 * (size_t)m->nnodes),
                                *hs = malloc(sizeof(double) * (size_t)sp->nnz);
    lcem_asm_out so_out = {.energy = ets, .grad = gs, .hval = hs, .admissible = 1, .bad_element = -1};
    CHECK(lcem_assemble(&sa, lcem_scene_x(s), &so_out, &err) == 0);
    double es = ets[0] + ets[1] + ets[2];

    lcem_meshgen_out g;
    lattice(NX, NY, l1, l2, &g);
    disc d;
    disc_make(&d, &g);
    if (!d.ok) return;
    const int nv = d.net->nphys + d.net->nghost;
    /* the structured node of every net vertex, by reference position */
    int64_t *node = malloc(sizeof(int64_t) * (size_t)nv);
    double *x = malloc(sizeof(double) * 3 * (size_t)nv), *gl = malloc(sizeof(double) * 3 * (size_t)nv),
           *hl = malloc(sizeof(double) * (size_t)d.pt.pat.nnz);
    for (int v = 0; v < nv; v++) {
        const double *X = d.net->mesh->xyz + 3 * v;
        int i = (int)lround(X[0] / h1), j = (int)lround(X[1] / h2);
        CHECK(fabs(X[0] - i * h1) < 1e-12 && fabs(X[1] - j * h2) < 1e-12 && i >= -1 && i <= NX + 1 && j >= -1 &&
              j <= NY + 1);
        node[v] = lcem_mesh_node(m, i, j);
        memcpy(x + 3 * v, lcem_scene_x(s) + 3 * node[v], 3 * sizeof(double));
    }
    double el;
    lcem_term *const *terms = sa.terms;
    CHECK(loop_eval(&d, terms, sa.nterms, 1, x, &el, gl, hl) == 0);
    double gmax = 0, dg = 0, dh = 0, hmax = 0;
    for (int64_t k = 0; k < 3 * m->nnodes; k++) gmax = fmax(gmax, fabs(gs[k]));
    for (int q = 0; q < sp->nnz; q++) hmax = fmax(hmax, fabs(hs[q]));
    for (int v = 0; v < nv; v++)
        for (int c = 0; c < 3; c++) dg = fmax(dg, fabs(gl[3 * v + c] - gs[3 * node[v] + c]));
    /* every Loop entry against the structured one of the same pair */
    for (int col = 0; col < d.pt.pat.n; col++)
        for (int q = d.pt.pat.colptr[col]; q < d.pt.pat.colptr[col + 1]; q++) {
            int row = d.pt.pat.rowind[q];
            int64_t r = node[row / 3], c = node[col / 3];
            int a = row % 3, b = col % 3;
            if (r > c) { /* the transposed entry in the structured upper triangle */
                int64_t t = r;
                r = c, c = t;
                int u = a;
                a = b, b = u;
            }
            int ri, rj, ci, cj;
            lcem_mesh_node_ij(m, r, &ri, &rj);
            lcem_mesh_node_ij(m, c, &ci, &cj);
            int o = lcem_pattern_offset(sp, ri - ci, rj - cj);
            CHECK(o >= 0 && sp->rank[c * LCEM_STENCIL + o] >= 0);
            if (o < 0 || sp->rank[c * LCEM_STENCIL + o] < 0) continue;
            dh = fmax(dh, fabs(hl[q] - hs[lcem_pattern_pos(sp, c, b, o, a)]));
        }
    double fs = frob2(sp, hs), fl = frob2(&d.pt.pat, hl);
    fprintf(stderr,
            "rectangle %dx%d, Loop vs box spline: energy %.17g vs %.17g, max |dg| / max |g| = %.1e, "
            "max |dH| / max |H| = %.1e, |H|_F^2 %.17g vs %.17g\n",
            NX, NY, el, es, dg / gmax, dh / hmax, fl, fs);
    CHECK_REL(el, es, 1e-13);
    CHECK_ABS(dg / gmax, 0, 1e-13);
    CHECK_ABS(dh / hmax, 0, 1e-13);
    CHECK_REL(fl, fs, 1e-13); /* no structured entry the Loop pattern lacks */
    free(node), free(x), free(gl), free(hl), free(gs), free(hs);
    disc_free(&d);
    lcem_meshgen_free(&g);
    lcem_scene_destroy(&s);
}

/* The disc: consistency of the schedule, threads, Taylor test. */
static void test_disc(void)
{
    lcem_meshgen_out g;
    disc d;
    if (!unit_disc(&d, &g, 0.07)) return;
    const int nv = d.net->nphys + d.net->nghost;
    CHECK(d.net->nev > 0 && d.pt.maxq > 64); /* batches at the extraordinary vertices */
    /* no two clusters of a colour touch the same control point */
    int *seen = malloc(sizeof(int) * (size_t)nv), clash = 0;
    for (int c = 0; c < d.pt.ncolour; c++) {
        for (int v = 0; v < nv; v++) seen[v] = -1;
        for (int k = d.pt.cstart[c]; k < d.pt.cstart[c + 1]; k++) {
            int cl = d.pt.cluster[k];
            for (int64_t i = d.pt.estart[cl]; i < d.pt.estart[cl + 1]; i++) {
                int e = d.pt.elem[i];
                for (int64_t j = d.tab.coff[e]; j < d.tab.coff[e + 1]; j++) {
                    int v = d.tab.ctrl[j];
                    if (seen[v] >= 0 && seen[v] != cl) clash++;
                    seen[v] = cl;
                }
            }
        }
    }
    fprintf(stderr, "disc: %d elements (%d at extraordinary vertices), %d clusters in %d colours, %d clashes\n",
            d.tab.nelem, d.net->nev, d.pt.ncluster, d.pt.ncolour, clash);
    CHECK(clash == 0 && d.pt.ncolour >= 2 && d.pt.ncluster >= 4);
    free(seen);

    /* the terms, as the scene makes them */
    lcem_term tm[3] = {
        {.label = "mem", .ops = &ops_mem, .nin = 3, .enabled = 1, .stress_index = -1},
        {.label = "lap", .ops = &ops_lap, .nin = 3, .enabled = 1, .stress_index = -1},
        {.label = "pos", .ops = &ops_pos, .nin = 9, .enabled = 1, .stress_index = -1},
    };
    lcem_term *const terms[3] = {&tm[0], &tm[1], &tm[2]};
    double *x = malloc(sizeof(double) * 3 * (size_t)nv), *dx = malloc(sizeof(double) * 3 * (size_t)nv);
    double *g0 = malloc(sizeof(double) * 3 * (size_t)nv), *g1 = malloc(sizeof(double) * 3 * (size_t)nv);
    double *gp = malloc(sizeof(double) * 3 * (size_t)nv), *gm = malloc(sizeof(double) * 3 * (size_t)nv);
    size_t nnz = (size_t)d.pt.pat.nnz;
    double *h0 = malloc(sizeof(double) * nnz), *h1 = malloc(sizeof(double) * nnz);
    for (int v = 0; v < nv; v++) {
        wavy(d.net->mesh->xyz + 3 * v, x + 3 * v);
        for (int c = 0; c < 3; c++) dx[3 * v + c] = sin(1.3 * v + 2.1 * c + 0.4);
    }
    double e0, e1, ep, em;
    CHECK(loop_eval(&d, terms, 3, 1, x, &e0, g0, h0) == 0);
    CHECK(loop_eval(&d, terms, 3, 2, x, &e1, g1, h1) == 0);
    CHECK(e0 == e1);
    CHECK(memcmp(g0, g1, sizeof(double) * 3 * (size_t)nv) == 0);
    CHECK(memcmp(h0, h1, sizeof(double) * nnz) == 0);
    /* central differences: dE = g.dx, dg = H dx */
    const double eps = 1e-5;
    double *xp = malloc(sizeof(double) * 3 * (size_t)nv), *xm = malloc(sizeof(double) * 3 * (size_t)nv);
    for (int k = 0; k < 3 * nv; k++) xp[k] = x[k] + eps * dx[k], xm[k] = x[k] - eps * dx[k];
    CHECK(loop_eval(&d, terms, 3, 2, xp, &ep, gp, NULL) == 0);
    CHECK(loop_eval(&d, terms, 3, 2, xm, &em, gm, NULL) == 0);
    double gd = 0;
    for (int k = 0; k < 3 * nv; k++) gd += g0[k] * dx[k];
    double *Hd = calloc(3 * (size_t)nv, sizeof(double));
    symv(d.pt.pat.n, d.pt.pat.colptr, d.pt.pat.rowind, h0, dx, Hd);
    double dmax = 0, hdmax = 0;
    for (int k = 0; k < 3 * nv; k++) {
        dmax = fmax(dmax, fabs((gp[k] - gm[k]) / (2 * eps) - Hd[k]));
        hdmax = fmax(hdmax, fabs(Hd[k]));
    }
    double fd = (ep - em) / (2 * eps);
    fprintf(stderr, "disc Taylor: dE/ds %.10e vs g.d %.10e; max |dg/ds - H d| / max |H d| = %.1e\n", fd, gd,
            dmax / hdmax);
    CHECK_REL(fd, gd, 1e-7);
    CHECK_ABS(dmax / hdmax, 0, 1e-6);
    /* refused, naming the term: a D2X term, the structured mesh's nodal operator */
    lcem_term td = {.label = "d2x", .ops = &ops_d2x, .nin = 9, .enabled = 1, .stress_index = -1};
    lcem_term *const dterms[1] = {&td};
    lcem_assembler a = {.patches = &d.pt, .terms = dterms, .nterms = 1, .threads = 1};
    double et[1], kv[1];
    lcem_asm_out out = {.energy = et, .admissible = 1, .bad_element = -1};
    lcem_error err;
    CHECK(lcem_assemble(&a, x, &out, &err) == LCEM_ERR_UNSUPPORTED && strstr(err.msg, "'d2x'"));
    a.terms = terms, a.nterms = 3;
    lcem_asm_out outk = {.energy = et, .grad = g0, .kval = kv, .admissible = 1, .bad_element = -1};
    CHECK(lcem_assemble(&a, x, &outk, &err) == LCEM_ERR_INTERNAL && strstr(err.msg, "structured mesh only"));
    free(x), free(dx), free(g0), free(g1), free(gp), free(gm), free(h0), free(h1), free(xp), free(xm), free(Hd);
    disc_free(&d);
    lcem_meshgen_free(&g);
}

/* positioned edge: the boundary where the wavy map puts it */
static int target_wavy(void *ud, int tag, const double X[3], const double nu[3], double x[3], double dxdnu[3],
                       lcem_error *err)
{
    (void)ud, (void)tag, (void)nu, (void)err;
    wavy(X, x);
    if (dxdnu) dxdnu[0] = dxdnu[1] = dxdnu[2] = 0;
    return 0;
}

/* The problem object on a Loop net: a positioned boundary (loop_bc.h rows)
 * or the 3-2-1 pins, the reduced gradient and Hessian against central
 * differences in z, the lumped mass summing to the area. */
static void test_problem(int positioned)
{
    lcem_meshgen_out g;
    lcem_error err;
    disc d;
    if (!unit_disc(&d, &g, 0.15)) return;
    const int nv = d.net->nphys + d.net->nghost;
    const double *Xref = d.net->mesh->xyz;
    double *lumped = malloc(sizeof(double) * (size_t)nv), *x = malloc(sizeof(double) * 3 * (size_t)nv);
    lcem_loop_patches_lumped(&d.pt, lumped);
    double area = 0;
    for (int v = 0; v < nv; v++) area += lumped[v];
    CHECK_REL(area, d.tab.area, 1e-13);
    for (int v = 0; v < nv; v++) wavy(Xref + 3 * v, x + 3 * v);
    lcem_term tm[3] = {
        {.label = "mem", .ops = &ops_mem, .nin = 3, .enabled = 1, .stress_index = -1},
        {.label = "lap", .ops = &ops_lap, .nin = 3, .enabled = 1, .stress_index = -1},
        {.label = "pos", .ops = &ops_pos, .nin = 9, .enabled = 1, .stress_index = -1},
    };
    lcem_term *const terms[3] = {&tm[0], &tm[1], &tm[2]};
    lcem_prob_desc pd = {.lumped = lumped, .threads = 2, .patches = &d.pt};
    lcem_prob *pr = NULL;
    CHECK(lcem_prob_create(&pr, &pd, &err) == 0);
    if (!pr) return;
    lcem_prob_set_terms(pr, terms, 3);
    lcem_dofmap map;
    lcem_loop_bc bc = {0};
    int rc;
    if (positioned) {
        const int tag = 0, kind = LCEM_LOOP_EDGE_POSITIONED;
        lcem_loop_bc_spec spec = {.ntags = 1, .tags = &tag, .kind = &kind, .target = target_wavy};
        rc = lcem_loop_bc_build(d.net, Xref, x, &spec, &bc, &err);
        CHECK(rc == 0);
        lcem_dofrows rows = {.kind = bc.kind, .master = bc.master, .s = bc.s, .c = bc.c, .owner = LCEM_OWNER_LEFT};
        if (!rc) rc = lcem_dofmap_build_rows(&map, nv, &rows, &err);
    } else {
        const int64_t pins[3] = {0, 1, 2}; /* the disc's centre and two neighbours */
        signed char *free_kind = calloc((size_t)nv, 1);
        lcem_dofrows rows = {.kind = free_kind, .pins = pins, .xref = x};
        rc = lcem_dofmap_build_rows(&map, nv, &rows, &err);
        free(free_kind);
    }
    if (!rc) rc = lcem_prob_set_dofmap(pr, &map, NULL, &err);
    if (rc) fprintf(stderr, "dof map: %s\n", err.msg);
    CHECK(rc == 0);
    const lcem_dofmap *dm = lcem_prob_dofmap(pr);
    if (!dm) return;
    CHECK(positioned ? dm->m > 0 : dm->m == 6);
    lcem_prob_apply(pr, x);
    CHECK(lcem_dofmap_residual(dm, x) == 0);
    const int64_t nz = dm->n_free;
    double *z = malloc(sizeof(double) * (size_t)nz), *dz = malloc(sizeof(double) * (size_t)nz);
    double *gz = malloc(sizeof(double) * (size_t)nz), *gp = malloc(sizeof(double) * (size_t)nz),
           *gm = malloc(sizeof(double) * (size_t)nz), *Hd = calloc((size_t)nz, sizeof(double));
    lcem_prob_restrict(pr, x, z);
    for (int64_t k = 0; k < nz; k++) dz[k] = cos(0.7 * k + 0.3);
    lcem_csc csc;
    CHECK(lcem_prob_hessian_pattern(pr, 1, &csc, &err) == 0);
    double *hz = malloc(sizeof(double) * (size_t)csc.colptr[csc.ncol]);
    lcem_prob_eval e0 = {.want = LCEM_WANT_HESS, .grad = gz, .hess = hz};
    CHECK(lcem_prob_eval_free(pr, z, &e0, &err) == 0);
    const double eps = 1e-5;
    for (int64_t k = 0; k < nz; k++) z[k] += eps * dz[k];
    lcem_prob_eval ep = {.want = LCEM_WANT_GRAD, .grad = gp};
    CHECK(lcem_prob_eval_free(pr, z, &ep, &err) == 0);
    for (int64_t k = 0; k < nz; k++) z[k] -= 2 * eps * dz[k];
    lcem_prob_eval em = {.want = LCEM_WANT_GRAD, .grad = gm};
    CHECK(lcem_prob_eval_free(pr, z, &em, &err) == 0);
    double gd = 0, dmax = 0, hmax = 0;
    for (int64_t k = 0; k < nz; k++) gd += gz[k] * dz[k];
    symv(csc.ncol, csc.colptr, csc.rowind, hz, dz, Hd);
    for (int64_t k = 0; k < nz; k++) {
        dmax = fmax(dmax, fabs((gp[k] - gm[k]) / (2 * eps) - Hd[k]));
        hmax = fmax(hmax, fabs(Hd[k]));
    }
    double fd = (ep.total - em.total) / (2 * eps);
    fprintf(stderr, "problem (%s, %lld free of %lld): dE/ds %.10e vs g.d %.10e, max |dg/ds - H d| / max |H d| = %.1e\n",
            positioned ? "positioned boundary" : "pinned", (long long)nz, (long long)dm->n_full, fd, gd, dmax / hmax);
    CHECK_REL(fd, gd, 1e-7);
    CHECK_ABS(dmax / hmax, 0, 1e-6);
    double L, S;
    lcem_prob_units(pr, &L, &S);
    CHECK(L == 2.0); /* the power of two nearest to sqrt(pi) */
    free(z), free(dz), free(gz), free(gp), free(gm), free(Hd), free(hz), free(lumped), free(x);
    lcem_prob_destroy(&pr);
    lcem_loop_bc_free(&bc);
    disc_free(&d);
    lcem_meshgen_free(&g);
}

int main(void)
{
    test_rectangle();
    test_disc();
    test_problem(0);
    test_problem(1);
    return test_summary("test_loop_assembly");
}
