/* core/bc/constraints.c - edges, pinning and their elimination (see
 * constraints.h). */
#include "bc/constraints.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bc/edgefit.h"
#include "bc/weakbc.h"

void lcem_edge_trace(const lcem_mesh *m, int edge, const double *x, double s, double p[3], double dn[3])
{
    int ni[12], nj[12];
    double B[12], Bn[12];
    lcem_edge_basis(m, edge, s, ni, nj, B, Bn);
    for (int c = 0; c < 3; c++) p[c] = dn[c] = 0;
    for (int k = 0; k < 12; k++) {
        int64_t nd = lcem_mesh_node(m, ni[k], nj[k]);
        for (int c = 0; c < 3; c++) {
            p[c] += B[k] * x[3 * nd + c];
            dn[c] += Bn[k] * x[3 * nd + c];
        }
    }
}

/* ---- the dof map as a union of relations --------------------------------- */

typedef struct builder {
    lcem_dofmap *d;
    const lcem_mesh *m;
} builder;

/* x_k = c + s x_r with r free (r = -1: x_k = c) */
static void rep(lcem_dofmap *d, int64_t k, double *c, double *s, int64_t *r)
{
    if (d->kind[k] == LCEM_DOF_FREE) {
        *c = 0;
        *s = 1;
        *r = k;
        return;
    }
    if (d->kind[k] == LCEM_DOF_FIXED) {
        *c = d->c[k];
        *s = 0;
        *r = -1;
        return;
    }
    double c2, s2;
    int64_t r2;
    rep(d, d->master[k], &c2, &s2, &r2);
    /* path compression */
    d->c[k] = d->c[k] + d->s[k] * c2;
    d->s[k] = d->s[k] * s2;
    d->master[k] = r2;
    if (r2 < 0) {
        d->kind[k] = LCEM_DOF_FIXED;
        d->s[k] = 0;
    }
    *c = d->c[k];
    *s = d->s[k];
    *r = d->master[k];
}

/* Of Au x_ru + Av x_rv (roots, -1 when determined), the unknown that
 * becomes the pivot: ru on return (-1: both sides are determined), rv the
 * remaining master or -1. */
static void pick_pivot(int64_t *ru, double *Au, int64_t *rv, double *Av)
{
    if (*ru >= 0 && *ru == *rv) {
        *Au += *Av;
        *Av = 0;
        *rv = -1;
    }
    if (*ru >= 0 && *Au == 0) *ru = -1;
    if (*rv >= 0 && *Av == 0) *rv = -1;
    if (*ru < 0 && *rv >= 0) { /* swap so that ru is an unknown */
        *ru = *rv;
        *Au = *Av;
        *rv = -1;
    }
}

/* au x_u + av x_v = r (v = -1 for a single coordinate). `slave` prefers u's
 * root as the dependent coordinate. */
static int relate(builder *b, int64_t u, double au, int64_t v, double av, double r, int owner, lcem_error *err)
{
    (void)err;
    lcem_dofmap *d = b->d;
    double cu, su, cv = 0, sv = 0;
    int64_t ru, rv = -1;
    rep(d, u, &cu, &su, &ru);
    if (v >= 0) rep(d, v, &cv, &sv, &rv);
    double R = r - au * cu - av * cv, Au = au * su, Av = av * sv;
    pick_pivot(&ru, &Au, &rv, &Av);
    if (ru < 0) {
        /* Nothing left to choose: the relation is implied by earlier ones
         * (edges that meet go through the joint fit, build_edges, so only
         * an edge's own rows can land here); a disagreement is recorded. */
        if (fabs(R) > d->mismatch) d->mismatch = fabs(R);
        d->dropped++;
        return LCEM_OK;
    }
    if (rv < 0) {
        d->kind[ru] = LCEM_DOF_FIXED;
        d->c[ru] = R / Au;
        d->s[ru] = 0;
        d->master[ru] = -1;
    } else {
        d->kind[ru] = LCEM_DOF_DEPENDENT;
        d->c[ru] = R / Au;
        d->s[ru] = -Av / Au;
        d->master[ru] = rv;
    }
    d->owner[ru] = (int8_t)owner;
    return LCEM_OK;
}

/* ---- the edges: symbolic relations over the strip nodes -------------------- */

/* A combination sum w[k] b[id[k]] of relation values. */
typedef struct combo {
    int n;
    int id[LCEM_COMBO_MAX];
    double w[LCEM_COMBO_MAX];
} combo;

/* y += a x; -1 when the result would exceed LCEM_COMBO_MAX entries. */
static int combo_axpy(combo *y, double a, const combo *x)
{
    for (int k = 0; k < x->n; k++) {
        int q = 0;
        while (q < y->n && y->id[q] != x->id[k]) q++;
        if (q == y->n) {
            if (y->n == LCEM_COMBO_MAX) return -1;
            y->id[q] = x->id[k];
            y->w[y->n++] = 0;
        }
        y->w[q] += a * x->w[k];
    }
    int m = 0; /* drop exact cancellations (a corner chain b - (b - b')) */
    for (int q = 0; q < y->n; q++)
        if (y->w[q] != 0) {
            y->id[m] = y->id[q];
            y->w[m++] = y->w[q];
        }
    y->n = m;
    return 0;
}

static void combo_get(const lcem_strip_node *p, combo *c)
{
    c->n = p->n;
    memcpy(c->id, p->id, sizeof(int) * (size_t)p->n);
    memcpy(c->w, p->w, sizeof(double) * (size_t)p->n);
}

static void combo_put(lcem_strip_node *p, const combo *c)
{
    p->n = c->n;
    memcpy(p->id, c->id, sizeof(int) * (size_t)c->n);
    memcpy(p->w, c->w, sizeof(double) * (size_t)c->n);
}

/* x_node = c + s x_root (root -1: x_node = c), with path compression. */
static int sym_rep(lcem_strips *st, int64_t node, combo *c, double *s, int64_t *root)
{
    lcem_strip_node *p = &st->node[st->index[node]];
    if (p->kind == LCEM_DOF_FREE) {
        c->n = 0;
        *s = 1;
        *root = node;
        return 0;
    }
    combo_get(p, c);
    if (p->kind == LCEM_DOF_FIXED) {
        *s = 0;
        *root = -1;
        return 0;
    }
    combo c2;
    double s2;
    int64_t r2;
    if (sym_rep(st, p->master, &c2, &s2, &r2) || combo_axpy(c, p->s, &c2)) return -1;
    combo_put(p, c);
    p->s *= s2;
    p->master = r2;
    if (r2 < 0) {
        p->kind = LCEM_DOF_FIXED;
        p->s = 0;
    }
    *s = p->s;
    *root = p->master;
    return 0;
}

/* New relation au x_u + av x_v = b_id (v = -1: a single point).  The first
 * unknown left (u's root before v's) becomes its pivot; a relation that
 * finds both sides already determined is implied by earlier ones (where two
 * prescribed edges meet) and dropped: its value is not an unknown of the
 * fit, which then fits both edges' traces with the kept ones. */
static int sym_relate(lcem_strips *st, long *dropped, int64_t u, double au, int64_t v, double av, int owner,
                      lcem_error *err)
{
    const int id = st->nid++;
    st->rel_node[2 * id] = u;
    st->rel_node[2 * id + 1] = v;
    st->rel_a[2 * id] = au;
    st->rel_a[2 * id + 1] = av;
    st->rel_owner[id] = (int8_t)owner;
    combo cu, cv = {0}, R = {1, {id}, {1}};
    double su, sv = 0;
    int64_t ru, rv = -1;
    int bad = sym_rep(st, u, &cu, &su, &ru) || (v >= 0 && sym_rep(st, v, &cv, &sv, &rv));
    bad = bad || combo_axpy(&R, -au, &cu) || combo_axpy(&R, -av, &cv);
    if (bad)
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "the %s: a constrained control point depends on more than %d relations",
                              lcem_owner_name(owner), LCEM_COMBO_MAX);
    double Au = au * su, Av = av * sv;
    pick_pivot(&ru, &Au, &rv, &Av);
    if (ru < 0) {
        (*dropped)++;
        return LCEM_OK;
    }
    lcem_strip_node *p = &st->node[st->index[ru]];
    for (int k = 0; k < R.n; k++) R.w[k] /= Au;
    combo_put(p, &R);
    p->kind = rv < 0 ? LCEM_DOF_FIXED : LCEM_DOF_DEPENDENT;
    p->s = rv < 0 ? 0 : -Av / Au;
    p->master = rv;
    p->owner = (int8_t)owner;
    return LCEM_OK;
}

/* The relations of one edge.  positioned: the edge line fixed, each ghost
 * tied to its mirror partner inside (x_g + x_m = 2 d: on the three-direction
 * box spline the partner's trace on the edge equals the ghost's); clamped:
 * the ghost, edge and first interior lines fixed. */
static int edge_relations(lcem_strips *st, long *dropped, int edge, int clamped, lcem_error *err)
{
    const lcem_mesh *m = st->m;
    const int n = lcem_edge_cells(m, edge), shift = (edge == LCEM_OWNER_LEFT || edge == LCEM_OWNER_BOTTOM) ? 1 : -1;
    int rc = LCEM_OK;
    for (int k = -1; k <= n + 1 && !rc; k++)
        for (int line = -1; line <= 1 && !rc; line++) {
            int i, j, pi, pj;
            lcem_edge_node(m, edge, line, k, &i, &j);
            if (!lcem_mesh_node_used(m, i, j)) continue;
            int64_t nd = lcem_mesh_node(m, i, j);
            if (clamped || line == 0) {
                rc = sym_relate(st, dropped, nd, 1, -1, 0, edge, err);
            } else if (line == -1) {
                lcem_edge_node(m, edge, 1, k + shift, &pi, &pj);
                if (lcem_mesh_node_used(m, pi, pj))
                    rc = sym_relate(st, dropped, nd, 1, lcem_mesh_node(m, pi, pj), 1, edge, err);
            }
        }
    return rc;
}

static void strips_free(lcem_strips *st)
{
    free(st->index);
    free(st->node);
    free(st->rel_node);
    free(st->rel_a);
    free(st->rel_owner);
    memset(st, 0, sizeof *st);
}

/* Index the ghost, edge and first interior lines of every prescribed edge. */
static int strips_create(lcem_strips *st, const lcem_mesh *m, const lcem_edge_spec e[4], lcem_error *err)
{
    memset(st, 0, sizeof *st);
    st->m = m;
    st->index = malloc(sizeof(int64_t) * (size_t)m->nnodes);
    if (!st->index) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the edge constraints");
    for (int64_t k = 0; k < m->nnodes; k++) st->index[k] = -1;
    int64_t nrel = 0;
    for (int ed = 0; ed < 4; ed++) {
        if (!e[ed].kind) continue;
        const int n = lcem_edge_cells(m, ed);
        nrel += 3 * (int64_t)(n + 3);
        for (int k = -1; k <= n + 1; k++)
            for (int line = -1; line <= 1; line++) {
                int i, j;
                lcem_edge_node(m, ed, line, k, &i, &j);
                if (!lcem_mesh_node_used(m, i, j)) continue;
                int64_t nd = lcem_mesh_node(m, i, j);
                if (st->index[nd] < 0) st->index[nd] = st->count++;
            }
    }
    st->node = calloc((size_t)(st->count ? st->count : 1), sizeof(lcem_strip_node));
    st->rel_node = malloc(sizeof(int64_t) * 2 * (size_t)(nrel ? nrel : 1));
    st->rel_a = malloc(sizeof(double) * 2 * (size_t)(nrel ? nrel : 1));
    st->rel_owner = malloc((size_t)(nrel ? nrel : 1));
    if (!st->node || !st->rel_node || !st->rel_a || !st->rel_owner) {
        strips_free(st);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the edge constraints");
    }
    for (int64_t p = 0; p < st->count; p++) {
        st->node[p].master = -1;
        st->node[p].owner = -1;
    }
    return LCEM_OK;
}

/* The fitted strips as numbers: strong edges become rows of d; weak edges
 * keep them as the projection of lcem_weak_project. */
static int emit_strips(lcem_dofmap *d, const lcem_strips *st, const double *b, lcem_weak *weak, lcem_error *err)
{
    const lcem_mesh *m = st->m;
    int64_t n = 0;
    for (int64_t p = 0; p < st->count; p++) n += st->node[p].kind != LCEM_DOF_FREE ? 3 : 0;
    if (weak) {
        int rc = lcem_weak_alloc_projection(weak, n, err);
        if (rc) return rc;
    }
    for (int64_t nd = 0; nd < m->nnodes; nd++) {
        if (st->index[nd] < 0) continue;
        const lcem_strip_node *p = &st->node[st->index[nd]];
        if (p->kind == LCEM_DOF_FREE) continue;
        for (int c = 0; c < 3; c++) {
            int64_t k = 3 * nd + c, master = p->kind == LCEM_DOF_DEPENDENT ? 3 * p->master + c : -1;
            double v = 0;
            for (int q = 0; q < p->n; q++) v += p->w[q] * b[(size_t)p->id[q] * 3 + c];
            if (weak) {
                weak->pdof[weak->nproj] = k;
                weak->pmaster[weak->nproj] = master;
                weak->pc[weak->nproj] = v;
                weak->ps[weak->nproj++] = p->s;
                continue;
            }
            d->kind[k] = p->kind;
            d->owner[k] = p->owner;
            d->c[k] = v;
            d->s[k] = p->s;
            d->master[k] = master;
        }
    }
    return LCEM_OK;
}

/* All prescribed edges: relations, one joint fit of their values, and
 * either the numeric rows of the dof map (strong) or the penalty and the
 * fitted start (weak). */
static int build_edges(lcem_dofmap *d, const lcem_mesh *m, const lcem_edge_spec e[4], int weak, lcem_error *err)
{
    lcem_strips st;
    int rc = strips_create(&st, m, e, err);
    if (rc) return rc;
    long dropped = 0;
    for (int ed = 0; ed < 4 && !rc; ed++)
        if (e[ed].kind) rc = edge_relations(&st, &dropped, ed, e[ed].kind == 2, err);
    /* resolve every chain so that masters are free and combinations final */
    for (int64_t nd = 0; nd < m->nnodes && !rc; nd++) {
        combo c;
        double s;
        int64_t r;
        if (st.index[nd] >= 0 && sym_rep(&st, nd, &c, &s, &r))
            rc = lcem_error_set(err, LCEM_ERR_INTERNAL, "a constrained control point depends on more than %d relations",
                                LCEM_COMBO_MAX);
    }
    double *b = rc ? NULL : malloc(sizeof(double) * 3 * (size_t)(st.nid ? st.nid : 1));
    if (!rc && !b) rc = lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the edge constraints");
    if (!rc) rc = lcem_edgefit_solve(&st, e, b, &d->mismatch, err);
    if (!rc && weak) {
        d->weak = calloc(1, sizeof *d->weak);
        rc = d->weak ? lcem_weak_build(d->weak, m, e, err)
                     : lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak edges");
    }
    if (!rc) rc = emit_strips(d, &st, b, d->weak, err);
    if (!weak) d->dropped += 3 * dropped;
    free(b);
    strips_free(&st);
    return rc;
}

/* ---- building --------------------------------------------------------------- */

/* Two prescribed edges that share a corner must meet there. */
static int check_corners(const lcem_mesh *m, const lcem_edge_spec e[4], lcem_error *err)
{
    /* (edge a, s on a) meets (edge b, s on b) */
    const int ca[4] = {LCEM_OWNER_LEFT, LCEM_OWNER_LEFT, LCEM_OWNER_RIGHT, LCEM_OWNER_RIGHT};
    const int cb[4] = {LCEM_OWNER_BOTTOM, LCEM_OWNER_TOP, LCEM_OWNER_BOTTOM, LCEM_OWNER_TOP};
    const double sa[4] = {0, m->l2, 0, m->l2}, sb[4] = {0, 0, m->l1, m->l1};
    const double tol = 1e-9 * (m->l1 + m->l2);
    for (int k = 0; k < 4; k++) {
        const lcem_edge_spec *A = &e[ca[k]], *B = &e[cb[k]];
        if (!A->kind || !B->kind) continue;
        double pa[3], pb[3];
        int rc = lcem_edge_curve(A, ca[k], sa[k], pa, err);
        if (!rc) rc = lcem_edge_curve(B, cb[k], sb[k], pb, err);
        if (rc) return rc;
        double dist = sqrt((pa[0] - pb[0]) * (pa[0] - pb[0]) + (pa[1] - pb[1]) * (pa[1] - pb[1]) +
                           (pa[2] - pb[2]) * (pa[2] - pb[2]));
        if (dist > tol)
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "contradictory constraints: the %s ends at (%g, %g, %g) but the %s at (%g, %g, %g), "
                                  "%g m apart at their shared corner",
                                  lcem_owner_name(ca[k]), pa[0], pa[1], pa[2], lcem_owner_name(cb[k]), pb[0], pb[1], pb[2], dist);
    }
    return LCEM_OK;
}

void lcem_dofmap_free(lcem_dofmap *d)
{
    free(d->kind);
    free(d->owner);
    free(d->master);
    free(d->s);
    free(d->c);
    free(d->zidx);
    free(d->free_dof);
    free(d->rowptr);
    free(d->colind);
    free(d->val);
    free(d->b);
    free(d->row_dof);
    if (d->weak) lcem_weak_free(d->weak);
    free(d->weak);
    memset(d, 0, sizeof *d);
}

static int map_alloc(lcem_dofmap *d, int64_t nnodes, lcem_error *err)
{
    memset(d, 0, sizeof *d);
    int64_t nf = 3 * nnodes;
    d->n_full = nf;
    d->kind = calloc((size_t)nf, 1);
    d->owner = malloc((size_t)nf);
    d->master = malloc(sizeof(int64_t) * (size_t)nf);
    d->s = calloc((size_t)nf, sizeof(double));
    d->c = calloc((size_t)nf, sizeof(double));
    d->zidx = malloc(sizeof(int64_t) * (size_t)nf);
    if (!d->kind || !d->owner || !d->master || !d->s || !d->c || !d->zidx) {
        lcem_dofmap_free(d);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the constraint map");
    }
    for (int64_t k = 0; k < nf; k++) {
        d->master[k] = -1;
        d->owner[k] = -1;
    }
    return LCEM_OK;
}

/* *weak: 1 if the prescribed edges are imposed weakly, 0 strongly, -1 if
 * none is prescribed; one scene does not mix the two. */
static int edges_imposition(const lcem_edge_spec edges[4], int *weak, lcem_error *err)
{
    *weak = -1;
    for (int e = 0; e < 4; e++) {
        if (!edges[e].kind) continue;
        int w = edges[e].impose == LCEM_IMPOSE_WEAK;
        if (*weak >= 0 && w != *weak)
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "the %s is imposed %s but another prescribed edge %s: mixing weak and strong "
                                  "edges in one scene is not supported",
                                  lcem_owner_name(e), w ? "weakly" : "strongly", w ? "strongly" : "weakly");
        *weak = w;
    }
    return LCEM_OK;
}

/* Pin the six rigid-body motions at three reference points of a sheet
 * without prescribed edges. */
static int pin_rigid(builder *b, const lcem_mesh *m, const double *xref, lcem_error *err)
{
    int ia = m->nx / 2, ja = m->ny / 2;
    int ib = ia + (m->nx / 4 > 0 ? m->nx / 4 : 1), jc = ja + (m->ny / 4 > 0 ? m->ny / 4 : 1);
    if (ib > m->nx) ib = m->nx;
    if (jc > m->ny) jc = m->ny;
    if (ib == ia || jc == ja) return lcem_error_set(err, LCEM_ERR_INVALID, "mesh %d x %d is too small to pin", m->nx, m->ny);
    int64_t A = lcem_mesh_node(m, ia, ja), B = lcem_mesh_node(m, ib, ja), C = lcem_mesh_node(m, ia, jc);
    int rc = LCEM_OK;
    for (int c = 0; c < 3 && !rc; c++) rc = relate(b, 3 * A + c, 1, -1, 0, xref[3 * A + c], LCEM_OWNER_PIN, err);
    for (int c = 1; c < 3 && !rc; c++) rc = relate(b, 3 * B + c, 1, -1, 0, xref[3 * B + c], LCEM_OWNER_PIN, err);
    if (!rc) rc = relate(b, 3 * C + 2, 1, -1, 0, xref[3 * C + 2], LCEM_OWNER_PIN, err);
    return rc;
}

/* An edge that shares no corner with another prescribed edge: its own fit
 * (lcem_edgefit_single), as rows.  positioned: the edge line fixed and each
 * ghost tied to its mirror partner inside (x_g + x_m = 2 d); clamped: the
 * ghost, edge and first interior lines fixed. */
static int fit_edge(builder *b, int edge, const lcem_edge_spec *sp, lcem_error *err)
{
    const lcem_mesh *m = b->m;
    const int n = lcem_edge_cells(m, edge), shift = (edge == LCEM_OWNER_LEFT || edge == LCEM_OWNER_BOTTOM) ? 1 : -1;
    const int clamped = sp->kind == 2;
    double *r;
    int per, rc = lcem_edgefit_single(m, edge, sp, &r, &per, err);
    for (int k = -1; k <= n + 1 && !rc; k++)
        for (int line = -1; line <= 1 && !rc; line++) {
            int i, j;
            lcem_edge_node(m, edge, line, k, &i, &j);
            if (!lcem_mesh_node_used(m, i, j)) continue;
            int64_t nd = lcem_mesh_node(m, i, j);
            for (int c = 0; c < 3 && !rc; c++) {
                if (clamped) {
                    rc = relate(b, 3 * nd + c, 1, -1, 0, r[(size_t)(per * (k + 1) + line + 1) * 3 + c], edge, err);
                } else if (line == 0) {
                    rc = relate(b, 3 * nd + c, 1, -1, 0, r[(size_t)(per * (k + 1)) * 3 + c], edge, err);
                } else if (line == -1) {
                    int pi, pj;
                    lcem_edge_node(m, edge, 1, k + shift, &pi, &pj);
                    if (!lcem_mesh_node_used(m, pi, pj)) continue;
                    int64_t pn = lcem_mesh_node(m, pi, pj);
                    rc = relate(b, 3 * nd + c, 1, 3 * pn + c, 1, 2 * r[(size_t)(per * (k + 1) + 1) * 3 + c], edge, err);
                }
            }
        }
    free(r);
    return rc;
}

/* 1 if two prescribed edges meet at a corner. */
static int shared_corner(const lcem_edge_spec e[4])
{
    return (e[LCEM_OWNER_LEFT].kind || e[LCEM_OWNER_RIGHT].kind) && (e[LCEM_OWNER_BOTTOM].kind || e[LCEM_OWNER_TOP].kind);
}

/* Every prescribed edge.  Where two meet, or imposed weakly, one joint fit of
 * all of them (build_edges): fitted one after the other, the later edge's
 * rows at a shared corner were dropped and its trace there was off by the
 * corner mismatch.  Edges that meet no other keep their own fit. */
static int fit_edges(builder *b, const lcem_edge_spec e[4], int weak, lcem_error *err)
{
    if (weak || shared_corner(e)) return build_edges(b->d, b->m, e, weak, err);
    int rc = LCEM_OK;
    for (int ed = 0; ed < 4 && !rc; ed++)
        if (e[ed].kind) rc = fit_edge(b, ed, &e[ed], err);
    return rc;
}

/* Resolve every chain, number the free coordinates and write A x = b. */
static int map_rows(lcem_dofmap *d, lcem_error *err)
{
    const int64_t nf = d->n_full;
    int64_t nfree = 0, m_rows = 0, nnz = 0;
    for (int64_t k = 0; k < nf; k++) {
        double c, s;
        int64_t r;
        rep(d, k, &c, &s, &r);
        if (d->kind[k] == LCEM_DOF_FREE) {
            d->zidx[k] = nfree++;
        } else {
            d->zidx[k] = -1;
            m_rows++;
            nnz += d->kind[k] == LCEM_DOF_DEPENDENT ? 2 : 1;
        }
    }
    d->n_free = nfree;
    d->m = m_rows;
    d->free_dof = malloc(sizeof(int64_t) * (size_t)(nfree ? nfree : 1));
    d->rowptr = malloc(sizeof(int) * (size_t)(m_rows + 1));
    d->colind = malloc(sizeof(int) * (size_t)(nnz ? nnz : 1));
    d->val = malloc(sizeof(double) * (size_t)(nnz ? nnz : 1));
    d->b = malloc(sizeof(double) * (size_t)(m_rows ? m_rows : 1));
    d->row_dof = malloc(sizeof(int64_t) * (size_t)(m_rows ? m_rows : 1));
    if (!d->free_dof || !d->rowptr || !d->colind || !d->val || !d->b || !d->row_dof)
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the constraint map");
    int64_t row = 0, q = 0;
    for (int64_t k = 0; k < nf; k++) {
        if (d->kind[k] == LCEM_DOF_FREE) {
            d->free_dof[d->zidx[k]] = k;
            continue;
        }
        d->rowptr[row] = (int)q;
        d->row_dof[row] = k;
        d->b[row] = d->c[k];
        if (d->kind[k] == LCEM_DOF_DEPENDENT) {
            int64_t mm = d->master[k];
            int64_t lo = mm < k ? mm : k, hi = mm < k ? k : mm;
            d->colind[q] = (int)lo;
            d->val[q++] = lo == k ? 1 : -d->s[k];
            d->colind[q] = (int)hi;
            d->val[q++] = hi == k ? 1 : -d->s[k];
        } else {
            d->colind[q] = (int)k;
            d->val[q++] = 1;
        }
        row++;
    }
    d->rowptr[row] = (int)q;
    return LCEM_OK;
}

int lcem_dofmap_build(lcem_dofmap *d, const lcem_mesh *m, const lcem_edge_spec edges[4], int pin,
                      const double *xref, lcem_error *err)
{
    int rc = map_alloc(d, m->nnodes, err);
    if (rc) return rc;
    builder b = {d, m};
    int weak;
    rc = check_corners(m, edges, err);
    if (!rc) rc = edges_imposition(edges, &weak, err);
    /* the two ghost corners that no patch uses stay at the reference */
    for (int j = -1; j <= m->ny + 1 && !rc; j++)
        for (int i = -1; i <= m->nx + 1 && !rc; i++)
            if (!lcem_mesh_node_used(m, i, j)) {
                int64_t nd = lcem_mesh_node(m, i, j);
                for (int c = 0; c < 3 && !rc; c++)
                    rc = relate(&b, 3 * nd + c, 1, -1, 0, xref[3 * nd + c], LCEM_OWNER_UNUSED, err);
            }
    if (!rc && weak >= 0) rc = fit_edges(&b, edges, weak, err);
    if (!rc && pin)
        rc = weak >= 0 ? lcem_error_set(err, LCEM_ERR_INVALID,
                                        "pin = true with a prescribed edge: the edges already fix the rigid-body "
                                        "motions; pin only a sheet with all edges free")
                       : pin_rigid(&b, m, xref, err);
    if (!rc) rc = map_rows(d, err);
    if (rc) lcem_dofmap_free(d);
    return rc;
}

int lcem_dofmap_build_rows(lcem_dofmap *d, int64_t nnodes, const lcem_dofrows *r, lcem_error *err)
{
    int rc = map_alloc(d, nnodes, err);
    if (rc) return rc;
    builder b = {d, NULL};
    for (int64_t v = 0; v < nnodes && !rc; v++) {
        if (r->kind[v] == LCEM_DOF_FREE) continue;
        const int64_t mv = r->kind[v] == LCEM_DOF_DEPENDENT ? r->master[v] : -1;
        if (r->kind[v] == LCEM_DOF_DEPENDENT && (mv < 0 || mv >= nnodes || mv == v)) {
            rc = lcem_error_set(err, LCEM_ERR_INTERNAL, "control point %lld depends on control point %lld",
                                (long long)v, (long long)mv);
            break;
        }
        for (int c = 0; c < 3 && !rc; c++)
            rc = relate(&b, 3 * v + c, 1, mv < 0 ? -1 : 3 * mv + c, mv < 0 ? 0 : -r->s[v], r->c[3 * v + c],
                        r->vowner ? r->vowner[v] : r->owner, err);
    }
    if (!rc && r->pins) { /* 3-2-1: A in x, y, z; B in y, z; C in z */
        const int64_t *P = r->pins;
        for (int c = 0; c < 3 && !rc; c++) rc = relate(&b, 3 * P[0] + c, 1, -1, 0, r->xref[3 * P[0] + c], LCEM_OWNER_PIN, err);
        for (int c = 1; c < 3 && !rc; c++) rc = relate(&b, 3 * P[1] + c, 1, -1, 0, r->xref[3 * P[1] + c], LCEM_OWNER_PIN, err);
        if (!rc) rc = relate(&b, 3 * P[2] + 2, 1, -1, 0, r->xref[3 * P[2] + 2], LCEM_OWNER_PIN, err);
    }
    if (!rc) rc = map_rows(d, err);
    if (rc) lcem_dofmap_free(d);
    return rc;
}

void lcem_dofmap_expand(const lcem_dofmap *d, const double *z, double *x)
{
    for (int64_t k = 0; k < d->n_full; k++) {
        switch (d->kind[k]) {
        case LCEM_DOF_FREE: x[k] = z[d->zidx[k]]; break;
        case LCEM_DOF_FIXED: x[k] = d->c[k]; break;
        default: x[k] = d->c[k] + d->s[k] * z[d->zidx[d->master[k]]]; break;
        }
    }
}

void lcem_dofmap_restrict(const lcem_dofmap *d, const double *x, double *z)
{
    for (int64_t i = 0; i < d->n_free; i++) z[i] = x[d->free_dof[i]];
}

void lcem_dofmap_reduce(const lcem_dofmap *d, const double *gx, double *gz)
{
    for (int64_t i = 0; i < d->n_free; i++) gz[i] = gx[d->free_dof[i]];
    for (int64_t k = 0; k < d->n_full; k++)
        if (d->kind[k] == LCEM_DOF_DEPENDENT) gz[d->zidx[d->master[k]]] += d->s[k] * gx[k];
}

void lcem_dofmap_apply(const lcem_dofmap *d, double *x)
{
    for (int64_t k = 0; k < d->n_full; k++) {
        if (d->kind[k] == LCEM_DOF_FIXED)
            x[k] = d->c[k];
        else if (d->kind[k] == LCEM_DOF_DEPENDENT)
            x[k] = d->c[k] + d->s[k] * x[d->master[k]];
    }
}

void lcem_dofmap_hold_pins(lcem_dofmap *d, const double *x)
{
    for (int64_t r = 0; r < d->m; r++) {
        int64_t k = d->row_dof[r];
        if (d->owner[k] == LCEM_OWNER_PIN) d->c[k] = d->b[r] = x[k];
    }
}

void lcem_dofmap_project(const lcem_dofmap *d, double *x)
{
    lcem_dofmap_apply(d, x);
    if (d->weak) lcem_weak_project(d->weak, x);
}

double lcem_dofmap_residual(const lcem_dofmap *d, const double *x)
{
    double mx = 0;
    for (int64_t r = 0; r < d->m; r++) {
        double s = -d->b[r];
        for (int q = d->rowptr[r]; q < d->rowptr[r + 1]; q++) s += d->val[q] * x[d->colind[q]];
        if (fabs(s) > mx) mx = fabs(s);
    }
    return mx;
}
