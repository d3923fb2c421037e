/* core/fem/loop/loop_refine.c - exact Loop refinement of a control net (see
 * loop.h).  The fine net is built from the fine physical mesh with its own
 * ghost layer; every fine vertex, ghosts included, is a Loop vertex or edge
 * point of the coarse extended mesh (the subdivided coarse ghost layer is
 * exactly the fine ghost layer, see the comments below), so the fine limit
 * surface equals the coarse one on every element. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/grow.h"
#include "fem/loop/loop.h"

void lcem_loop_prolong_free(lcem_loop_prolong *P)
{
    if (!P) return;
    free(P->rowptr);
    free(P->col);
    free(P->val);
    memset(P, 0, sizeof *P);
}

void lcem_loop_prolong_apply(const lcem_loop_prolong *P, const double *x, double *y)
{
    for (int r = 0; r < P->nrow; r++) {
        double v[3] = {0, 0, 0};
        for (int j = P->rowptr[r]; j < P->rowptr[r + 1]; j++)
            for (int d = 0; d < 3; d++) v[d] += P->val[j] * x[3 * P->col[j] + d];
        memcpy(y + 3 * r, v, sizeof v);
    }
}

typedef struct rows {
    lcem_loop_prolong *P;
    long capc, capv;
} rows;

static int push(rows *r, int col, double val)
{
    lcem_loop_prolong *P = r->P;
    int n = P->rowptr[P->nrow + 1]; /* end of the row being written */
    if (lcem_loop_grow((void **)&P->col, &r->capc, n + 1L, sizeof(int)) ||
        lcem_loop_grow((void **)&P->val, &r->capv, n + 1L, sizeof(double)))
        return -1;
    P->col[n] = col;
    P->val[n] = val;
    P->rowptr[P->nrow + 1] = n + 1;
    return 0;
}

static void end_row(rows *r)
{
    r->P->nrow++;
    r->P->rowptr[r->P->nrow + 1] = r->P->rowptr[r->P->nrow];
}

/* Loop's vertex rule at v (closed fan in the coarse extended mesh) */
static int vertex_row(rows *r, const lcem_trimesh *E, int v)
{
    int nb[LCEM_TRIMESH_MAX_VALENCE + 1];
    int n = lcem_trimesh_fan(E, v, nb, NULL, LCEM_TRIMESH_MAX_VALENCE + 1);
    if (n < 3 || E->on_boundary[v]) return -1;
    double beta = lcem_loop_beta(n);
    if (push(r, v, 1 - n * beta)) return -1;
    for (int k = 0; k < n; k++)
        if (push(r, nb[k], beta)) return -1;
    end_row(r);
    return 0;
}

/* Loop's edge rule on the edge a-b of the coarse extended mesh, a interior */
static int edge_row(rows *r, const lcem_trimesh *E, int a, int b)
{
    int nb[LCEM_TRIMESH_MAX_VALENCE + 1];
    int n = lcem_trimesh_fan(E, a, nb, NULL, LCEM_TRIMESH_MAX_VALENCE + 1);
    if (n < 3 || E->on_boundary[a]) return -1;
    for (int k = 0; k < n; k++) {
        if (nb[k] != b) continue;
        int c = nb[(k + 1) % n], d = nb[(k + n - 1) % n];
        if (push(r, a, 0.375) || push(r, b, 0.375) || push(r, c, 0.125) || push(r, d, 0.125)) return -1;
        end_row(r);
        return 0;
    }
    return -1;
}

/* the fine physical mesh: coarse physical vertices, then one per edge;
 * child 4e + i at corner i, 4e + 3 the middle */
static int fine_mesh(const lcem_loop_net *c, int **eid_out, int *nedge, lcem_trimesh **fm, int **ftag,
                     lcem_error *err)
{
    const lcem_trimesh *E = c->mesh;
    int ne = 0, *eid = malloc(sizeof(int) * 3 * (size_t)c->nelem);
    int *tri = malloc(sizeof(int) * 12 * (size_t)c->nelem), *tag = malloc(sizeof(int) * 12 * (size_t)c->nelem);
    if (!eid || !tri || !tag) {
        free(eid), free(tri), free(tag);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "loop refine: out of memory");
    }
    for (int h = 0; h < 3 * c->nelem; h++) eid[h] = -1;
    for (int h = 0; h < 3 * c->nelem; h++) {
        if (eid[h] >= 0) continue;
        eid[h] = ne;
        int tw = E->twin[h];
        if (tw >= 0 && tw < 3 * c->nelem) eid[tw] = ne; /* a physical neighbour shares the edge */
        ne++;
    }
    int nv = c->nphys + ne;
    for (int e = 0; e < c->nelem; e++) {
        const int *t = E->tri + 3 * e;
        int m[3] = {c->nphys + eid[3 * e], c->nphys + eid[3 * e + 1], c->nphys + eid[3 * e + 2]}; /* m01 m12 m20 */
        const int ch[4][3] = {{t[0], m[0], m[2]}, {t[1], m[1], m[0]}, {t[2], m[2], m[1]}, {m[0], m[1], m[2]}};
        for (int q = 0; q < 4; q++)
            for (int k = 0; k < 3; k++) {
                tri[3 * (4 * e + q) + k] = ch[q][k];
                tag[3 * (4 * e + q) + k] = -1;
            }
        for (int i = 0; i < 3; i++) {
            int bt = c->btag[3 * e + i];
            if (bt < 0) continue;
            /* t_i -> m is half-edge 0 of child i; m -> t_{i+1} is half-edge 2 of child i+1 */
            tag[3 * (4 * e + i)] = bt;
            tag[3 * (4 * e + (i + 1) % 3) + 2] = bt;
        }
    }
    /* coordinates: the refined reference control points (only a geometry
     * for the record; the topology alone defines the net) */
    double *xyz = calloc(3 * (size_t)nv, sizeof(double));
    if (!xyz) {
        free(eid), free(tri), free(tag);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "loop refine: out of memory");
    }
    memcpy(xyz, E->xyz, sizeof(double) * 3 * (size_t)c->nphys);
    for (int h = 0; h < 3 * c->nelem; h++) {
        const double *a = E->xyz + 3 * E->tri[h], *b = E->xyz + 3 * lcem_trimesh_he_to(E, h);
        for (int d = 0; d < 3; d++) xyz[3 * (c->nphys + eid[h]) + d] = 0.5 * (a[d] + b[d]);
    }
    lcem_trimesh_opts o = {.topology_only = 1};
    int rc = lcem_trimesh_create(nv, xyz, 4 * c->nelem, tri, &o, fm, err);
    free(xyz);
    free(tri);
    if (rc) {
        free(eid);
        free(tag);
        lcem_error_prefix(err, "loop refine: ");
        return rc;
    }
    *eid_out = eid;
    *nedge = ne;
    *ftag = tag;
    return 0;
}

/* the coarse edge whose Loop edge point is fine ghost i of net f */
static int ghost_origin(const lcem_loop_net *c, const lcem_loop_net *f, const int *coarse_ghost_of, int i, int *a,
                        int *b)
{
    int ge = f->gedge[i];
    if (ge < 0) { /* corner ghost at old vertex v, slot j: edge point of v - (coarse corner ghost j at v) */
        int v = -1 - ge;
        if (v >= c->nphys) return -1;
        for (int k = 0; k < c->nghost; k++)
            if (c->gedge[k] == ge && c->gslot[k] == f->gslot[i]) {
                *a = v, *b = c->nphys + k;
                return 0;
            }
        return -1;
    }
    /* edge ghost of fine boundary half-edge (child ci of coarse element e, local j):
     * j = 0: t_ci -> m of coarse half-edge 3e+ci: edge point of t_ci - G;
     * j = 2: m -> t_ci of coarse half-edge 3e+ci-1:  edge point of t_ci - G */
    int fe = ge / 3, j = ge % 3, e = fe / 4, ci = fe % 4;
    if (ci == 3 || j == 1) return -1;
    int H = j == 0 ? 3 * e + ci : 3 * e + (ci + 2) % 3;
    if (coarse_ghost_of[H] < 0) return -1;
    *a = c->mesh->tri[3 * e + ci];
    *b = coarse_ghost_of[H];
    return 0;
}

static int build_rows(const lcem_loop_net *c, const lcem_loop_net *f, const int *eid, int ne, rows *r,
                      lcem_error *err)
{
    const lcem_trimesh *E = c->mesh;
    int *cg = malloc(sizeof(int) * 3 * (size_t)c->nelem), *edge_a = malloc(sizeof(int) * (size_t)ne * 2);
    if (!cg || !edge_a) {
        free(cg), free(edge_a);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "loop refine: out of memory");
    }
    for (int h = 0; h < 3 * c->nelem; h++) cg[h] = -1;
    for (int k = 0; k < c->nghost; k++)
        if (c->gedge[k] >= 0) cg[c->gedge[k]] = c->nphys + k;
    for (int h = 0; h < 3 * c->nelem; h++) {
        edge_a[2 * eid[h]] = E->tri[h];
        edge_a[2 * eid[h] + 1] = lcem_trimesh_he_to(E, h);
    }
    int rc = 0;
    for (int v = 0; v < c->nphys && !rc; v++)
        if (vertex_row(r, E, v)) rc = lcem_error_set(err, LCEM_ERR_INTERNAL, "loop refine: vertex %d has no closed fan", v);
    for (int k = 0; k < ne && !rc; k++)
        if (edge_row(r, E, edge_a[2 * k], edge_a[2 * k + 1]))
            rc = lcem_error_set(err, LCEM_ERR_INTERNAL, "loop refine: edge %d-%d has no stencil", edge_a[2 * k],
                                edge_a[2 * k + 1]);
    for (int i = 0; i < f->nghost && !rc; i++) {
        int a, b;
        if (ghost_origin(c, f, cg, i, &a, &b) || edge_row(r, E, a, b))
            rc = lcem_error_set(err, LCEM_ERR_INTERNAL, "loop refine: fine ghost %d has no coarse origin", i);
    }
    free(cg);
    free(edge_a);
    return rc;
}

int lcem_loop_net_refine(const lcem_loop_net *c, lcem_loop_net **fine, lcem_loop_prolong *P, lcem_error *err)
{
    *fine = NULL;
    memset(P, 0, sizeof *P);
    if ((long)c->nelem * 4 > LCEM_TRIMESH_MAX_TRI)
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop refine: %d elements cannot be refined (limit %d)", c->nelem,
                              LCEM_TRIMESH_MAX_TRI / 4);
    int *eid = NULL, *ftag = NULL, ne = 0;
    lcem_trimesh *fm = NULL;
    int rc = fine_mesh(c, &eid, &ne, &fm, &ftag, err);
    if (rc) return rc;
    rc = lcem_loop_net_create(fm, ftag, fine, err);
    lcem_trimesh_destroy(&fm);
    free(ftag);
    if (!rc) {
        int nf = (*fine)->nphys + (*fine)->nghost;
        P->ncol = c->nphys + c->nghost;
        P->rowptr = calloc((size_t)nf + 2, sizeof(int)); /* one spare: end_row opens the next row */
        rows r = {.P = P};
        if (!P->rowptr) rc = lcem_error_set(err, LCEM_ERR_NOMEM, "loop refine: out of memory");
        if (!rc) rc = build_rows(c, *fine, eid, ne, &r, err);
        if (!rc && P->nrow != nf)
            rc = lcem_error_set(err, LCEM_ERR_INTERNAL, "loop refine: %d rows for %d fine vertices", P->nrow, nf);
    }
    free(eid);
    if (rc) {
        lcem_loop_net_destroy(fine);
        lcem_loop_prolong_free(P);
    }
    return rc;
}
