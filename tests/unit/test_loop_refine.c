/* tests/unit/test_loop_refine.c - the ghost layer and exact Loop refinement.
 *
 * Ghost layer: every physical vertex becomes interior, the valences of the
 * rule in loop.h, the ghost rules reproduce the lattice's ghost ring on a
 * three-direction rectangle, every element has a patch.
 * Refinement: for random control nets (ghosts included, not from the rule)
 * on meshes with extraordinary vertices inside and on the boundary, corners
 * of 1 and 2 triangles, a re-entrant corner and a closed surface, the limit
 * surface (position, first and second derivatives) after one and two
 * refinements equals the coarse one to round-off at random points of every
 * element; the prolongation's rows sum to 1. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/loop.h"
#include "fem/loop/meshgen.h"
#include "test_util.h"

static double urand(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return ((*s >> 8) & 0xffffff) / (double)0x1000000;
}

/* lattice rectangle nx x ny without the squares i >= cx, j >= cy (an L when cx, cy > 0) */
static lcem_trimesh *lattice(int nx, int ny, int cx, int cy)
{
    lcem_meshgen_out g = {0};
    g.nv = (nx + 1) * (ny + 1);
    g.xyz = calloc(3 * (size_t)g.nv, sizeof(double));
    g.tri = malloc(sizeof(int) * 6 * (size_t)nx * ny);
    for (int j = 0; j <= ny; j++)
        for (int i = 0; i <= nx; i++) g.xyz[3 * (j * (nx + 1) + i)] = i, g.xyz[3 * (j * (nx + 1) + i) + 1] = j;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            if (cx > 0 && i >= cx && j >= cy) continue;
            int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
            int *t = g.tri + 3 * g.nt;
            t[0] = a, t[1] = b, t[2] = c, t[3] = a, t[4] = c, t[5] = d;
            g.nt += 2;
        }
    /* drop unused vertices (the L's missing corner) */
    int *map = malloc(sizeof(int) * (size_t)g.nv), nv = 0;
    for (int v = 0; v < g.nv; v++) map[v] = -1;
    for (int k = 0; k < 3 * g.nt; k++) map[g.tri[k]] = 0;
    for (int v = 0; v < g.nv; v++)
        if (map[v] == 0) {
            map[v] = nv;
            memmove(g.xyz + 3 * nv, g.xyz + 3 * v, 3 * sizeof(double));
            nv++;
        }
    for (int k = 0; k < 3 * g.nt; k++) g.tri[k] = map[g.tri[k]];
    free(map);
    lcem_trimesh *m = NULL;
    lcem_error err;
    lcem_trimesh_opts o = {.planar = 1};
    CHECK(lcem_trimesh_create(nv, g.xyz, g.nt, g.tri, &o, &m, &err) == 0);
    lcem_meshgen_free(&g);
    return m;
}

static lcem_trimesh *from_gen(int (*fn)(lcem_meshgen_out *, lcem_error *), int planar)
{
    lcem_meshgen_out g;
    lcem_error err;
    CHECK(fn(&g, &err) == 0);
    lcem_trimesh *m = NULL;
    lcem_trimesh_opts o = {.planar = planar};
    CHECK(lcem_trimesh_create(g.nv, g.xyz, g.nt, g.tri, &o, &m, &err) == 0);
    lcem_meshgen_free(&g);
    return m;
}

static int gen_star5(lcem_meshgen_out *g, lcem_error *e) { return lcem_meshgen_star(5, 3, 1.0, g, e); }
static int gen_star8(lcem_meshgen_out *g, lcem_error *e) { return lcem_meshgen_star(8, 2, 1.0, g, e); }
static int gen_disc(lcem_meshgen_out *g, lcem_error *e) { return lcem_meshgen_disc(1.0, 0.3, g, e); }
static int gen_annulus(lcem_meshgen_out *g, lcem_error *e) { return lcem_meshgen_annulus(0.5, 1.0, 0.4, g, e); }

static lcem_trimesh *icosahedron(void)
{
    const double p = (1 + sqrt(5.0)) / 2;
    const double x[] = {-1, p, 0, 1, p, 0, -1, -p, 0, 1, -p, 0, 0, -1, p, 0, 1, p,
                        0, -1, -p, 0, 1, -p, p, 0, -1, p, 0, 1, -p, 0, -1, -p, 0, 1};
    const int t[] = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
                     3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
    lcem_trimesh *m = NULL;
    lcem_error err;
    CHECK(lcem_trimesh_create(12, x, 20, t, NULL, &m, &err) == 0);
    return m;
}

/* ---- the ghost layer ------------------------------------------------------------ */

static void test_ghosts(void)
{
    /* the three-direction rectangle: the ghost rules give the lattice's ghost ring */
    enum { NX = 5, NY = 4 };
    lcem_trimesh *ph = lattice(NX, NY, 0, 0);
    lcem_loop_net *n = NULL;
    lcem_error err;
    CHECK(ph && lcem_loop_net_create(ph, NULL, &n, &err) == 0);
    if (!n) return;
    /* ghosts: 2 (NX + NY) edge ghosts + corners: (0,0) k=2 -> 1, (NX,0) k=1 -> 2, (NX,NY) k=2 -> 1, (0,NY) k=1 -> 2 */
    CHECK(n->nghost == 2 * (NX + NY) + 6);
    CHECK(n->nev == 0);
    for (int v = 0; v < n->nphys; v++) CHECK(!n->mesh->on_boundary[v] && n->mesh->valence[v] == 6);
    /* every ghost sits on a lattice point of the ring around the rectangle, and no two coincide */
    for (int g = n->nphys; g < n->nphys + n->nghost; g++) {
        const double *x = n->mesh->xyz + 3 * g;
        int i = (int)lround(x[0]), j = (int)lround(x[1]);
        CHECK(fabs(x[0] - i) < 1e-14 && fabs(x[1] - j) < 1e-14);
        CHECK(i >= -1 && i <= NX + 1 && j >= -1 && j <= NY + 1 && (i < 0 || j < 0 || i > NX || j > NY));
        for (int h = n->nphys; h < g; h++)
            CHECK(hypot(n->mesh->xyz[3 * h] - x[0], n->mesh->xyz[3 * h + 1] - x[1]) > 0.5);
    }
    /* = the lattice's ring, (NX+3)(NY+3) - (NX+1)(NY+1) points, without its two dead corners */
    CHECK(n->nghost == (NX + 3) * (NY + 3) - (NX + 1) * (NY + 1) - 2);
    /* lcem_loop_net_extend reproduces the stored reference ghosts */
    int nt = n->nphys + n->nghost;
    double *x = malloc(sizeof(double) * 3 * (size_t)nt);
    memcpy(x, n->mesh->xyz, sizeof(double) * 3 * (size_t)n->nphys);
    for (int k = 3 * n->nphys; k < 3 * nt; k++) x[k] = NAN;
    lcem_loop_net_extend(n, x);
    for (int k = 0; k < 3 * nt; k++) CHECK(x[k] == n->mesh->xyz[k]);
    free(x);
    /* boundary tags: default = the loop index */
    for (int h = 0; h < 3 * n->nelem; h++) CHECK(n->btag[h] == (ph->twin[h] < 0 ? 0 : -1));
    lcem_loop_net_destroy(&n);
    CHECK(n == NULL);
    lcem_trimesh_destroy(&ph);

    /* an L: the re-entrant corner has 4 triangles -> valence 7 with its ghosts */
    ph = lattice(6, 6, 3, 3);
    CHECK(ph && lcem_loop_net_create(ph, NULL, &n, &err) == 0);
    if (n) {
        int found = 0;
        for (int v = 0; v < n->nphys; v++) {
            CHECK(!n->mesh->on_boundary[v]);
            if (ph->on_boundary[v] && ph->ntri_at[v] == 4) found += n->mesh->valence[v] == 7;
        }
        CHECK(found == 1 && n->nev > 0);
    }
    lcem_loop_net_destroy(&n);
    lcem_trimesh_destroy(&ph);

    /* a fan of 14 triangles on the boundary: valence 17 with ghosts, refused */
    {
        double xx[16 * 3];
        int tt[14 * 3];
        xx[0] = xx[1] = xx[2] = 0;
        for (int k = 0; k <= 14; k++) {
            double a = M_PI * k / 14 * 1.5;
            xx[3 * (k + 1)] = cos(a), xx[3 * (k + 1) + 1] = sin(a), xx[3 * (k + 1) + 2] = 0;
        }
        for (int k = 0; k < 14; k++) tt[3 * k] = 0, tt[3 * k + 1] = k + 1, tt[3 * k + 2] = k + 2;
        lcem_trimesh_opts o = {.planar = 1};
        CHECK(lcem_trimesh_create(16, xx, 14, tt, &o, &ph, &err) == 0);
        CHECK(lcem_loop_net_create(ph, NULL, &n, &err) == LCEM_ERR_INVALID);
        CHECK(n == NULL && strstr(err.msg, "boundary vertex 0") && strstr(err.msg, "valence would be 17"));
        lcem_trimesh_destroy(&ph);
    }
}

/* ---- exact refinement ------------------------------------------------------------- */

/* largest relative difference of value / 1st / 2nd derivatives between the
 * coarse limit surface and the fine one at random points of every element */
static void compare(const lcem_loop_net *c, const double *xc, const lcem_loop_net *f, const double *xf, int levels,
                    unsigned *seed, double d[3])
{
    double scale[3] = {0, 0, 0}, diff[3] = {0, 0, 0};
    lcem_error err;
    for (int e = 0; e < c->nelem; e++)
        for (int r = 0; r < 6; r++) {
            double x1 = urand(seed), x2 = urand(seed);
            if (x1 + x2 > 1) x1 = 1 - x1, x2 = 1 - x2;
            if (r == 0) x1 = 1e-7, x2 = 3e-7; /* next to a corner */
            double p[3], g[2][3], h[3][3], pf[3], gf[2][3], hf[3][3];
            CHECK(lcem_loop_net_eval(c, xc, e, x1, x2, p, g, h, &err) == 0);
            /* follow the point down `levels` children */
            int fe = e;
            double y1 = x1, y2 = x2, J[4] = {1, 0, 0, 1};
            for (int l = 0; l < levels; l++) {
                int ch;
                double yc[2], Jl[4];
                lcem_loop_child_point(y1, y2, &ch, yc, Jl);
                fe = 4 * fe + ch;
                y1 = yc[0], y2 = yc[1];
                double Jn[4] = {Jl[0] * J[0] + Jl[1] * J[2], Jl[0] * J[1] + Jl[1] * J[3], Jl[2] * J[0] + Jl[3] * J[2],
                                Jl[2] * J[1] + Jl[3] * J[3]};
                memcpy(J, Jn, sizeof J);
            }
            CHECK(lcem_loop_net_eval(f, xf, fe, y1, y2, pf, gf, hf, &err) == 0);
            for (int k = 0; k < 3; k++) {
                double G[2] = {J[0] * gf[0][k] + J[2] * gf[1][k], J[1] * gf[0][k] + J[3] * gf[1][k]};
                double a0 = hf[0][k] * J[0] + hf[1][k] * J[2], a1 = hf[0][k] * J[1] + hf[1][k] * J[3];
                double b0 = hf[1][k] * J[0] + hf[2][k] * J[2], b1 = hf[1][k] * J[1] + hf[2][k] * J[3];
                double H[3] = {J[0] * a0 + J[2] * b0, J[0] * a1 + J[2] * b1, J[1] * a1 + J[3] * b1};
                diff[0] = fmax(diff[0], fabs(pf[k] - p[k]));
                scale[0] = fmax(scale[0], fabs(p[k]));
                for (int a = 0; a < 2; a++) {
                    diff[1] = fmax(diff[1], fabs(G[a] - g[a][k]));
                    scale[1] = fmax(scale[1], fabs(g[a][k]));
                }
                for (int a = 0; a < 3; a++) {
                    diff[2] = fmax(diff[2], fabs(H[a] - h[a][k]));
                    scale[2] = fmax(scale[2], fabs(h[a][k]));
                }
            }
        }
    for (int k = 0; k < 3; k++) d[k] = diff[k] / scale[k];
}

static void test_refine(const char *name, lcem_trimesh *ph)
{
    lcem_loop_net *n[3] = {NULL, NULL, NULL};
    lcem_loop_prolong P[2];
    lcem_error err;
    if (!ph) return;
    CHECK(lcem_loop_net_create(ph, NULL, &n[0], &err) == 0);
    if (!n[0]) return;
    double *x[3];
    unsigned seed = 4242;
    int nc = n[0]->nphys + n[0]->nghost;
    x[0] = malloc(sizeof(double) * 3 * (size_t)nc);
    for (int k = 0; k < 3 * nc; k++) x[0][k] = urand(&seed) - 0.5;
    for (int l = 0; l < 2; l++) {
        CHECK(lcem_loop_net_refine(n[l], &n[l + 1], &P[l], &err) == 0);
        if (!n[l + 1]) {
            fprintf(stderr, "%s: %s\n", name, err.msg);
            return;
        }
        CHECK(n[l + 1]->nelem == 4 * n[l]->nelem);
        CHECK(P[l].nrow == n[l + 1]->nphys + n[l + 1]->nghost && P[l].ncol == n[l]->nphys + n[l]->nghost);
        double worst = 0;
        for (int r = 0; r < P[l].nrow; r++) {
            double s = 0;
            for (int j = P[l].rowptr[r]; j < P[l].rowptr[r + 1]; j++) s += P[l].val[j];
            worst = fmax(worst, fabs(s - 1));
        }
        CHECK_ABS(worst, 0, 1e-15);
        x[l + 1] = malloc(sizeof(double) * 3 * (size_t)P[l].nrow);
        lcem_loop_prolong_apply(&P[l], x[l], x[l + 1]);
    }
    double d1[3], d2[3];
    compare(n[0], x[0], n[1], x[1], 1, &seed, d1);
    compare(n[0], x[0], n[2], x[2], 2, &seed, d2);
    fprintf(stderr, "%-22s %4d elements, %2d with EVs: 1 level %.1e %.1e %.1e, 2 levels %.1e %.1e %.1e\n", name,
            n[0]->nelem, n[0]->nev, d1[0], d1[1], d1[2], d2[0], d2[1], d2[2]);
    for (int k = 0; k < 3; k++) {
        CHECK_ABS(d1[k], 0, 1e-13);
        CHECK_ABS(d2[k], 0, 1e-13);
    }
    /* tags are carried to the children of boundary edges */
    int nb0 = 0, nb2 = 0;
    for (int h = 0; h < 3 * n[0]->nelem; h++) nb0 += n[0]->btag[h] >= 0;
    for (int h = 0; h < 3 * n[2]->nelem; h++) nb2 += n[2]->btag[h] >= 0;
    CHECK(nb2 == 4 * nb0);
    for (int l = 0; l < 3; l++) {
        free(x[l]);
        lcem_loop_net_destroy(&n[l]);
    }
    lcem_loop_prolong_free(&P[0]);
    lcem_loop_prolong_free(&P[1]);
    lcem_trimesh_destroy(&ph);
}

int main(void)
{
    test_ghosts();
    test_refine("rectangle 4x3", lattice(4, 3, 0, 0));
    test_refine("L-shape", lattice(5, 5, 2, 3));
    test_refine("star, valence 5", from_gen(gen_star5, 1));
    test_refine("star, valence 8", from_gen(gen_star8, 1));
    test_refine("disc", from_gen(gen_disc, 1));
    test_refine("annulus", from_gen(gen_annulus, 1));
    test_refine("icosahedron (closed)", icosahedron());
    return test_summary("loop_refine");
}
