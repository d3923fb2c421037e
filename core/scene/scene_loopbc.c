/* core/scene/scene_loopbc.c - prescribed boundaries of a Loop scene (see
 * scene_loopbc.h). */
#include "scene/scene_loopbc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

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
