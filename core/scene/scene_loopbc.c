/* core/scene/scene_loopbc.c - prescribed boundaries of a Loop scene (see
 * scene_loopbc.h). */
#include "scene/scene_loopbc.h"

#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "bc/constraints.h"
#include "bc/edgefit.h"

static int find(const lcem_scene_mbnds *m, const char *name)
{
    for (int k = 0; k < m->n; k++)
        if (!strcmp(m->b[k].name, name)) return k;
    return -1;
}

static void drop(lcem_scene_mbnds *m, int k)
{
    free(m->b[k].tags);
    memmove(m->b + k, m->b + k + 1, sizeof *m->b * (size_t)(m->n - k - 1));
    m->n--;
}

/* Every tag must be on the net's boundary, and in no other boundary. */
static int check_tags(const lcem_scene_mbnds *m, const lcem_loop_net *net, const char *name, int ntags,
                      const int *tags, lcem_error *err)
{
    if (ntags < 1) return lcem_error_set(err, LCEM_ERR_INVALID, "boundary '%s' has no curve", name);
    for (int t = 0; t < ntags; t++) {
        int found = 0;
        for (int h = 0; h < 3 * net->nelem && !found; h++) found = net->btag[h] == tags[t];
        if (!found)
            return lcem_error_set(err, LCEM_ERR_INVALID, "boundary '%s': no boundary edge of the mesh has tag %d", name,
                                  tags[t]);
        for (int k = 0; k < m->n; k++) {
            if (!strcmp(m->b[k].name, name)) continue;
            for (int j = 0; j < m->b[k].ntags; j++)
                if (m->b[k].tags[j] == tags[t])
                    return lcem_error_set(err, LCEM_ERR_INVALID,
                                          "boundary '%s' is prescribed twice: its curve %d is part of boundary '%s', "
                                          "prescribed already; give each boundary one condition (scene:set_boundary "
                                          "changes it)",
                                          name, tags[t], m->b[k].name);
        }
    }
    return LCEM_OK;
}

int lcem_scene_mbnds_set(lcem_scene_mbnds *m, const lcem_loop_net *net, const char *name, int ntags, const int *tags,
                         lcem_bc_kind kind, lcem_map_fn curve, void *cud, lcem_map_fn slope, void *sud, int replace,
                         lcem_error *err)
{
    if (kind != LCEM_BC_FREE && kind != LCEM_BC_POSITIONED && kind != LCEM_BC_CLAMPED)
        return lcem_error_set(err, LCEM_ERR_INVALID, "boundary '%s': kind %d is not free/positioned/clamped", name,
                              (int)kind);
    int k = find(m, name);
    if (k >= 0 && !replace && kind != LCEM_BC_FREE)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "boundary '%s' is prescribed twice; give each boundary one condition (scene:set_boundary "
                              "changes it)", name);
    if (kind == LCEM_BC_FREE) {
        if (k >= 0) drop(m, k);
        return LCEM_OK;
    }
    if (!curve) return lcem_error_set(err, LCEM_ERR_INVALID, "boundary '%s' is prescribed without a curve", name);
    int rc = check_tags(m, net, name, ntags, tags, err);
    if (rc) return rc;
    int *tg = malloc(sizeof(int) * (size_t)ntags);
    if (!tg) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for boundary '%s'", name);
    memcpy(tg, tags, sizeof(int) * (size_t)ntags);
    if (k < 0 && m->n == LCEM_NREACTION) {
        free(tg);
        return lcem_error_set(err, LCEM_ERR_INVALID, "a mesh scene prescribes at most %d boundaries (each reports "
                              "its own reaction; this would be number %d); merge some into one physical curve",
                              (int)LCEM_NREACTION, m->n + 1);
    }
    if (k < 0) {
        if (m->n == m->cap) {
            int cap = m->cap ? 2 * m->cap : 4;
            lcem_scene_mbnd *nb = realloc(m->b, sizeof *nb * (size_t)cap);
            if (!nb) {
                free(tg);
                return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for boundary '%s'", name);
            }
            m->b = nb, m->cap = cap;
        }
        k = m->n++;
    } else
        free(m->b[k].tags);
    lcem_scene_mbnd *b = &m->b[k];
    *b = (lcem_scene_mbnd){.kind = (int)kind, .ntags = ntags, .tags = tg, .curve = curve, .curve_ud = cud,
                           .slope = slope, .slope_ud = sud};
    snprintf(b->name, sizeof b->name, "%s", name);
    return LCEM_OK;
}

void lcem_scene_mbnds_free(lcem_scene_mbnds *m)
{
    for (int k = 0; k < m->n; k++) free(m->b[k].tags);
    free(m->b);
    memset(m, 0, sizeof *m);
}

static const lcem_scene_mbnd *owner_of(const lcem_scene_mbnds *m, int tag)
{
    for (int k = 0; k < m->n; k++)
        for (int j = 0; j < m->b[k].ntags; j++)
            if (m->b[k].tags[j] == tag) return &m->b[k];
    return NULL;
}

void lcem_scene_mbnds_owners(const lcem_scene_mbnds *m, const lcem_loop_bc *bc, int *owner)
{
    for (int v = 0; v < bc->nv; v++) {
        const lcem_scene_mbnd *b = bc->tag[v] >= 0 ? owner_of(m, bc->tag[v]) : NULL;
        owner[v] = b ? LCEM_OWNER_MESH + (int)(b - m->b) : LCEM_OWNER_UNUSED;
    }
}

static int finite3(const lcem_scene_mbnd *b, const char *what, const double X[3], const double v[3], lcem_error *err)
{
    for (int c = 0; c < 3; c++)
        if (!isfinite(v[c]))
            return lcem_error_set(err, LCEM_ERR_INVALID, "boundary '%s': the %s at X = (%g, %g) has component %d = %g",
                                  b->name, what, X[0], X[1], c + 1, v[c]);
    return LCEM_OK;
}

/* lcem_loop_bc_target: the owning boundary's curve and slope at X. */
static int target(void *ud, int tag, const double X[3], const double nu[3], double x[3], double dxdnu[3],
                  lcem_error *err)
{
    const lcem_scene_mbnd *b = owner_of(ud, tag);
    if (!b) return lcem_error_set(err, LCEM_ERR_INTERNAL, "boundary tag %d has no prescription", tag);
    int rc = b->curve(b->curve_ud, X, x, err);
    if (!rc) rc = finite3(b, "curve", X, x, err);
    if (rc || b->kind != LCEM_BC_CLAMPED) return rc;
    if (!b->slope) {
        memcpy(dxdnu, nu, sizeof(double) * 3); /* the reference's slope: F nu = nu */
        return LCEM_OK;
    }
    rc = b->slope(b->slope_ud, X, dxdnu, err);
    return rc ? rc : finite3(b, "slope", X, dxdnu, err);
}

int lcem_scene_mbnds_build(const lcem_scene_mbnds *m, const lcem_loop_net *net, const double *xref, const double *x,
                           lcem_loop_bc *bc, lcem_error *err)
{
    int ntags = 0;
    for (int k = 0; k < m->n; k++) ntags += m->b[k].ntags;
    int *tags = malloc(sizeof(int) * (size_t)(ntags ? ntags : 1)), *kind = malloc(sizeof(int) * (size_t)(ntags ? ntags : 1));
    if (!tags || !kind) {
        free(tags), free(kind);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the boundaries");
    }
    int n = 0;
    for (int k = 0; k < m->n; k++)
        for (int j = 0; j < m->b[k].ntags; j++, n++) {
            tags[n] = m->b[k].tags[j];
            kind[n] = m->b[k].kind == LCEM_BC_CLAMPED ? LCEM_LOOP_EDGE_CLAMPED : LCEM_LOOP_EDGE_POSITIONED;
        }
    lcem_loop_bc_spec spec = {.ntags = ntags, .tags = tags, .kind = kind, .target = target, .ud = (void *)m};
    int rc = lcem_loop_bc_build(net, xref, x, &spec, bc, err);
    free(tags), free(kind);
    return rc;
}

/* The group of a boundary tag: its index in the boundaries' tags. */
static int group_of(const lcem_scene_mbnds *m, int tag, const lcem_scene_mbnd **owner)
{
    int g = 0;
    for (int k = 0; k < m->n; k++)
        for (int j = 0; j < m->b[k].ntags; j++, g++)
            if (m->b[k].tags[j] == tag) {
                if (owner) *owner = &m->b[k];
                return g;
            }
    return -1;
}

/* Sizes of the penalty's arrays: points, control-point entries, boundary
 * line vertices (counted once per group), projected coordinates. */
static void weak_sizes(const lcem_scene_mbnds *m, const lcem_loop_net *net, const lcem_loop_bc *bc, int ngroup,
                      int *mark, int64_t sz[4], int *ncell)
{
    const lcem_trimesh *T = net->mesh;
    memset(sz, 0, sizeof(int64_t) * 4);
    for (int g = 0; g < ngroup; g++) ncell[g] = 0;
    for (int v = 0; v < bc->nv; v++) mark[v] = -1, sz[3] += bc->kind[v] != LCEM_LOOP_DOF_FREE ? 3 : 0;
    for (int g = 0; g < ngroup; g++)
        for (int h = 0; h < 3 * net->nelem; h++) {
            if (net->btag[h] < 0 || group_of(m, net->btag[h], NULL) != g) continue;
            ncell[g]++;
            sz[0] += 5, sz[1] += 5 * (int64_t)net->patch[h / 3].nctrl;
            for (int end = 0; end < 2; end++) {
                const int v = T->tri[3 * (h / 3) + (h % 3 + end) % 3];
                if (mark[v] != g) mark[v] = g, sz[2]++;
            }
        }
}

/* The points of one boundary half-edge h (group g): 5 Gauss points with the
 * patch's control points, the curve and (clamped) the slope there. */
static int weak_edge(const lcem_scene_mbnds *m, const lcem_loop_net *net, const double *xref, int h, int g,
                     lcem_weak *w, int64_t *q, lcem_error *err)
{
    const lcem_scene_mbnd *b = NULL;
    group_of(m, net->btag[h], &b);
    const lcem_loop_patch *p = &net->patch[h / 3];
    for (int gp = 0; gp < 5; gp++, (*q)++) {
        double t, wt, slope[3] = {0, 0, 0};
        lcem_edge_gauss(gp, &t, &wt);
        lcem_loop_edgept pt;
        int rc = lcem_loop_bc_point(net, xref, h / 3, h % 3, t, &pt, err);
        if (!rc) rc = target((void *)m, net->btag[h], pt.X, pt.nu, w->gam + 3 * *q, slope, err);
        if (rc) return rc;
        if (b->kind == LCEM_BC_CLAMPED) memcpy(w->slope + 3 * *q, slope, sizeof slope);
        const int64_t o = w->qstart[*q];
        for (int k = 0; k < pt.K; k++) w->node[o + k] = p->ctrl[k], w->B[o + k] = pt.N[k], w->Bn[o + k] = pt.Dn[k];
        w->qstart[*q + 1] = o + pt.K;
        w->group[*q] = g;
        w->w[*q] = wt * pt.speed;
    }
    return LCEM_OK;
}

/* Every group's name, kind, boundary line and ghosts; the start from bc. */
static void weak_groups(const lcem_scene_mbnds *m, const lcem_loop_net *net, const lcem_loop_bc *bc,
                        const int *ncell, int *mark, lcem_weak *w)
{
    const lcem_trimesh *T = net->mesh;
    int g = 0;
    for (int k = 0; k < m->n; k++)
        for (int j = 0; j < m->b[k].ntags; j++, g++) {
            lcem_weak_group *G = &w->grp[g];
            *G = (lcem_weak_group){.kind = m->b[k].kind == LCEM_BC_CLAMPED ? 2 : 1, .owner = LCEM_OWNER_MESH + k,
                                   .ncell = ncell[g]};
            snprintf(G->name, sizeof G->name, "boundary '%s' (curve %d)", m->b[k].name, m->b[k].tags[j]);
        }
    for (int v = 0; v < bc->nv; v++) mark[v] = -1;
    for (g = 0; g < w->ngroup; g++) {
        int64_t n = w->lstart[g];
        for (int h = 0; h < 3 * net->nelem; h++) {
            if (net->btag[h] < 0 || group_of(m, net->btag[h], NULL) != g) continue;
            for (int end = 0; end < 2; end++) {
                const int v = T->tri[3 * (h / 3) + (h % 3 + end) % 3];
                if (mark[v] != g) mark[v] = g, w->line[n++] = v;
            }
        }
        w->lstart[g + 1] = n;
        /* the slope's scale: the ghost of each of the group's edges */
        int64_t ns = w->sstart[g];
        for (int i = 0; i < net->nghost; i++) {
            const int h = net->gedge[i];
            if (h >= 0 && net->btag[h] >= 0 && group_of(m, net->btag[h], NULL) == g) w->sline[ns++] = net->nphys + i;
        }
        w->sstart[g + 1] = ns;
    }
    for (int v = 0; v < bc->nv; v++) {
        if (bc->kind[v] == LCEM_LOOP_DOF_FREE) continue;
        for (int c = 0; c < 3; c++, w->nproj++) {
            w->pdof[w->nproj] = 3 * (int64_t)v + c;
            w->pmaster[w->nproj] = bc->kind[v] == LCEM_LOOP_DOF_DEPENDENT ? 3 * (int64_t)bc->master[v] + c : -1;
            w->pc[w->nproj] = bc->c[3 * v + c];
            w->ps[w->nproj] = bc->s[v];
        }
    }
}

int lcem_scene_mbnds_weak(const lcem_scene_mbnds *m, const lcem_loop_net *net, const double *xref,
                          const lcem_loop_bc *bc, lcem_weak *w, lcem_error *err)
{
    int ngroup = 0;
    for (int k = 0; k < m->n; k++) ngroup += m->b[k].ntags;
    int *mark = malloc(sizeof(int) * (size_t)(bc->nv ? bc->nv : 1)), *ncell = malloc(sizeof(int) * (size_t)(ngroup ? ngroup : 1));
    if (!mark || !ncell) {
        free(mark), free(ncell);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the weak boundaries");
    }
    int64_t sz[4];
    weak_sizes(m, net, bc, ngroup, mark, sz, ncell);
    int rc = lcem_weak_alloc(w, sz[0], sz[1], ngroup, sz[2], sz[0] / 5, sz[3], err); /* a ghost per edge */
    if (!rc) {
        weak_groups(m, net, bc, ncell, mark, w);
        int64_t q = 0;
        for (int g = 0; g < ngroup && !rc; g++)
            for (int h = 0; h < 3 * net->nelem && !rc; h++)
                if (net->btag[h] >= 0 && group_of(m, net->btag[h], NULL) == g) rc = weak_edge(m, net, xref, h, g, w, &q, err);
        if (rc) lcem_weak_free(w);
    }
    free(mark), free(ncell);
    return rc;
}
