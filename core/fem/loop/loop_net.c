/* core/fem/loop/loop_net.c - the control net: ghost layer, extension of a
 * configuration to the ghosts, evaluation of the limit surface (see loop.h). */
#include "fem/loop/loop.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void lcem_loop_net_destroy(lcem_loop_net **pn)
{
    if (!pn || !*pn) return;
    lcem_loop_net *n = *pn;
    lcem_trimesh_destroy(&n->mesh);
    free(n->vkind);
    free(n->gterm);
    free(n->gcoef);
    free(n->gedge);
    free(n->gslot);
    free(n->btag);
    free(n->patch);
    free(n);
    *pn = NULL;
}

static inline int he_prev(int h) { return h - h % 3 + (h % 3 + 2) % 3; }

/* fill triangles at boundary vertex v with k physical triangles */
static int nfill(int k) { return k >= 3 ? 1 : 4 - k; }

typedef struct build {
    const lcem_trimesh *ph;
    int nb;           /* boundary half-edges */
    int *ghost_of;    /* 3 nt: edge ghost of a boundary half-edge, -1 */
    int *in_he;       /* nv: incoming boundary half-edge of a boundary vertex */
    double *xyz;      /* extended coordinates */
    int *tri, ntri;   /* extended triangles */
} build;

static void set_ghost(lcem_loop_net *n, build *b, int g, int kind, int edge, int slot, const int t[3],
                      const double c[3])
{
    int i = g - n->nphys;
    n->vkind[g] = (signed char)kind;
    n->gedge[i] = edge;
    n->gslot[i] = slot;
    for (int j = 0; j < 3; j++) {
        n->gterm[i][j] = t[j];
        n->gcoef[i][j] = c[j];
    }
    for (int d = 0; d < 3; d++) {
        double v = 0;
        for (int j = 0; j < 3; j++)
            if (t[j] >= 0) v += c[j] * b->xyz[3 * t[j] + d];
        b->xyz[3 * g + d] = v;
    }
}

static void add_tri(build *b, int x, int y, int z)
{
    b->tri[3 * b->ntri] = x, b->tri[3 * b->ntri + 1] = y, b->tri[3 * b->ntri + 2] = z;
    b->ntri++;
}

/* ghosts and ghost triangles (see loop.h) */
static void make_ghosts(lcem_loop_net *n, build *b)
{
    const lcem_trimesh *ph = b->ph;
    int g = n->nphys;
    for (int k = 0; k < b->nb; k++) { /* edge ghosts, in loop order */
        int h = ph->loop_he[k];
        int a = ph->tri[h], bb = lcem_trimesh_he_to(ph, h), c = ph->tri[he_prev(h)];
        const int t[3] = {a, bb, c};
        const double w[3] = {1, 1, -1};
        b->ghost_of[h] = g;
        set_ghost(n, b, g++, LCEM_LOOP_GHOST_EDGE, h, 0, t, w);
        add_tri(b, bb, a, b->ghost_of[h]);
    }
    for (int k = 0; k < b->nb; k++) { /* corner ghosts and fill triangles, per boundary vertex */
        int hq = ph->loop_he[k], v = ph->tri[hq], hp = b->in_he[v];
        int p = ph->tri[hp], q = lcem_trimesh_he_to(ph, hq);
        int m = nfill(ph->ntri_at[v]);
        int seq[4], ns = 0;
        seq[ns++] = b->ghost_of[hp];
        if (m == 2) {
            const int t[3] = {b->ghost_of[hp], b->ghost_of[hq], v};
            const double w[3] = {1, 1, -1};
            set_ghost(n, b, g, LCEM_LOOP_GHOST_CORNER, -1 - v, 1, t, w);
            seq[ns++] = g++;
        } else if (m == 3) {
            const int t1[3] = {v, q, -1}, t2[3] = {v, p, -1};
            const double w[3] = {2, -1, 0};
            set_ghost(n, b, g, LCEM_LOOP_GHOST_CORNER, -1 - v, 1, t1, w);
            seq[ns++] = g++;
            set_ghost(n, b, g, LCEM_LOOP_GHOST_CORNER, -1 - v, 2, t2, w);
            seq[ns++] = g++;
        }
        seq[ns++] = b->ghost_of[hq];
        for (int j = 0; j + 1 < ns; j++) add_tri(b, v, seq[j], seq[j + 1]);
    }
}

static int check_boundary_valence(const lcem_trimesh *ph, lcem_error *err)
{
    for (int v = 0; v < ph->nv; v++) {
        if (!ph->on_boundary[v]) continue;
        int k = ph->ntri_at[v], val = k + 2 + nfill(k);
        if (val > LCEM_TRIMESH_MAX_VALENCE)
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "boundary vertex %d has %d triangles: with its ghost layer its valence would be %d, "
                                  "more than the limit %d",
                                  v, k, val, LCEM_TRIMESH_MAX_VALENCE);
    }
    return 0;
}

static int finish(lcem_loop_net *n, const lcem_trimesh *ph, const int *btag, lcem_error *err)
{
    for (int h = 0; h < 3 * n->nelem; h++) n->btag[h] = -1;
    if (!btag) /* default tag: the boundary loop's index */
        for (int l = 0; l < ph->nloops; l++)
            for (int k = ph->loop_start[l]; k < ph->loop_start[l + 1]; k++) n->btag[ph->loop_he[k]] = l;
    for (int e = 0; e < n->nelem; e++)
        for (int i = 0; i < 3; i++) {
            int h = 3 * e + i;
            if (ph->twin[h] >= 0) {
                n->btag[h] = -1;
                continue;
            }
            int tag = btag ? btag[h] : n->btag[h];
            if (tag < 0)
                return lcem_error_set(err, LCEM_ERR_INVALID, "boundary edge %d -> %d of triangle %d has tag %d < 0",
                                      ph->tri[h], lcem_trimesh_he_to(ph, h), e, tag);
            n->btag[h] = tag;
        }
    for (int v = 0; v < n->nphys; v++) n->vkind[v] = ph->on_boundary[v] ? LCEM_LOOP_BOUNDARY : LCEM_LOOP_INTERIOR;
    n->nev = 0;
    for (int e = 0; e < n->nelem; e++) {
        int rc = lcem_loop_patch_build(n->mesh, e, &n->patch[e], err);
        if (rc) return rc;
        const lcem_loop_patch *p = &n->patch[e];
        n->nev += p->valence[0] != 6 || p->valence[1] != 6 || p->valence[2] != 6;
    }
    return 0;
}

int lcem_loop_net_create(const lcem_trimesh *ph, const int *btag, lcem_loop_net **out, lcem_error *err)
{
    if (!out) return lcem_error_set(err, LCEM_ERR_INVALID, "loop net: out is NULL");
    *out = NULL;
    int rc = check_boundary_valence(ph, err);
    if (rc) return rc;
    build b = {.ph = ph, .nb = ph->nloops ? ph->loop_start[ph->nloops] : 0};
    int ncorner = 0;
    for (int v = 0; v < ph->nv; v++)
        if (ph->on_boundary[v]) ncorner += nfill(ph->ntri_at[v]) - 1;
    lcem_loop_net *n = calloc(1, sizeof *n);
    if (!n) return lcem_error_set(err, LCEM_ERR_NOMEM, "loop net: out of memory");
    n->nphys = ph->nv;
    n->nghost = b.nb + ncorner;
    n->nelem = ph->nt;
    int nvx = n->nphys + n->nghost, ntx = ph->nt + b.nb + b.nb + ncorner;
    size_t ng = (size_t)(n->nghost ? n->nghost : 1);
    n->vkind = malloc((size_t)nvx);
    n->gterm = malloc(sizeof *n->gterm * ng);
    n->gcoef = malloc(sizeof *n->gcoef * ng);
    n->gedge = malloc(sizeof(int) * ng);
    n->gslot = malloc(sizeof(int) * ng);
    n->btag = malloc(sizeof(int) * 3 * (size_t)ph->nt);
    n->patch = malloc(sizeof *n->patch * (size_t)ph->nt);
    b.ghost_of = malloc(sizeof(int) * 3 * (size_t)ph->nt);
    b.in_he = malloc(sizeof(int) * (size_t)ph->nv);
    b.xyz = malloc(sizeof(double) * 3 * (size_t)nvx);
    b.tri = malloc(sizeof(int) * 3 * (size_t)ntx);
    if (!n->vkind || !n->gterm || !n->gcoef || !n->gedge || !n->gslot || !n->btag || !n->patch || !b.ghost_of ||
        !b.in_he || !b.xyz || !b.tri) {
        rc = lcem_error_set(err, LCEM_ERR_NOMEM, "loop net: out of memory for %d triangles", ph->nt);
        goto done;
    }
    memcpy(b.xyz, ph->xyz, sizeof(double) * 3 * (size_t)ph->nv);
    memcpy(b.tri, ph->tri, sizeof(int) * 3 * (size_t)ph->nt);
    b.ntri = ph->nt;
    for (int h = 0; h < 3 * ph->nt; h++) b.ghost_of[h] = -1;
    for (int k = 0; k < b.nb; k++) b.in_he[lcem_trimesh_he_to(ph, ph->loop_he[k])] = ph->loop_he[k];
    make_ghosts(n, &b);
    if (b.ntri != ntx) {
        rc = lcem_error_set(err, LCEM_ERR_INTERNAL, "loop net: %d ghost triangles, expected %d", b.ntri, ntx);
        goto done;
    }
    lcem_trimesh_opts o = {.topology_only = 1};
    rc = lcem_trimesh_create(nvx, b.xyz, ntx, b.tri, &o, &n->mesh, err);
    if (rc) {
        lcem_error_prefix(err, "loop net: the mesh with its ghost layer is invalid: ");
        goto done;
    }
    rc = finish(n, ph, btag, err);
done:
    free(b.ghost_of);
    free(b.in_he);
    free(b.xyz);
    free(b.tri);
    if (rc) lcem_loop_net_destroy(&n);
    *out = n;
    return rc;
}

void lcem_loop_net_extend(const lcem_loop_net *n, double *x)
{
    for (int i = 0; i < n->nghost; i++) { /* edge ghosts come first: corner rules may use them */
        double v[3] = {0, 0, 0};
        for (int j = 0; j < 3; j++) {
            int t = n->gterm[i][j];
            if (t < 0) continue;
            for (int d = 0; d < 3; d++) v[d] += n->gcoef[i][j] * x[3 * t + d];
        }
        memcpy(x + 3 * (n->nphys + i), v, sizeof v);
    }
}

int lcem_loop_net_eval(const lcem_loop_net *n, const double *x, int e, double xi1, double xi2, double p[3],
                       double d1[2][3], double d2[3][3], lcem_error *err)
{
    if (e < 0 || e >= n->nelem)
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop eval: element %d outside 0..%d", e, n->nelem - 1);
    const lcem_loop_patch *pa = &n->patch[e];
    double N[LCEM_LOOP_MAXCTRL], dN[LCEM_LOOP_MAXCTRL][2], d2N[LCEM_LOOP_MAXCTRL][3];
    int rc = lcem_loop_eval(pa, xi1, xi2, N, d1 ? dN : NULL, d2 ? d2N : NULL, err);
    if (rc) return rc;
    for (int c = 0; c < 3; c++) {
        double v = 0, g[2] = {0, 0}, h[3] = {0, 0, 0};
        for (int k = 0; k < pa->nctrl; k++) {
            double xk = x[3 * pa->ctrl[k] + c];
            v += N[k] * xk;
            if (d1) g[0] += dN[k][0] * xk, g[1] += dN[k][1] * xk;
            if (d2) h[0] += d2N[k][0] * xk, h[1] += d2N[k][1] * xk, h[2] += d2N[k][2] * xk;
        }
        if (p) p[c] = v;
        if (d1) d1[0][c] = g[0], d1[1][c] = g[1];
        if (d2) d2[0][c] = h[0], d2[1][c] = h[1], d2[2][c] = h[2];
    }
    return 0;
}

/* limit point of physical vertex v of control points x */
static void limit_point(const lcem_loop_net *n, const double *x, int v, double out[3])
{
    int nb[LCEM_TRIMESH_MAX_VALENCE + 1];
    int k = lcem_trimesh_fan(n->mesh, v, nb, NULL, LCEM_TRIMESH_MAX_VALENCE + 1);
    double chi = lcem_loop_chi(k);
    for (int c = 0; c < 3; c++) {
        double s = (1 - k * chi) * x[3 * v + c];
        for (int j = 0; j < k; j++) s += chi * x[3 * nb[j] + c];
        out[c] = s;
    }
}

void lcem_loop_net_limit(const lcem_loop_net *n, const double *x, int v, double out[3]) { limit_point(n, x, v, out); }

int lcem_loop_net_interpolate(const lcem_loop_net *n, const double *Xref, lcem_loop_map_fn phi, void *ud, double *x,
                              double *residual, lcem_error *err)
{
    double *F = malloc(sizeof(double) * 3 * (size_t)n->nphys);
    if (!F) return lcem_error_set(err, LCEM_ERR_NOMEM, "loop interpolate: out of memory");
    int rc = 0;
    for (int v = 0; v < n->nphys && !rc; v++) {
        double X[3];
        limit_point(n, Xref, v, X);
        rc = phi(ud, X, F + 3 * v, err);
    }
    if (!rc) rc = lcem_loop_net_fit(n, F, x, residual, err);
    free(F);
    return rc;
}

int lcem_loop_net_fit(const lcem_loop_net *n, const double *F, double *x, double *residual, lcem_error *err)
{
    double *L = malloc(sizeof(double) * 3 * (size_t)n->nphys);
    if (!L) return lcem_error_set(err, LCEM_ERR_NOMEM, "loop interpolate: out of memory");
    double scale = 0, res = INFINITY;
    for (int v = 0; v < n->nphys; v++) {
        for (int c = 0; c < 3; c++) scale = fmax(scale, fabs(F[3 * v + c]));
        memcpy(x + 3 * v, F + 3 * v, 3 * sizeof(double));
    }
    for (int it = 0; it < 2000; it++) {
        lcem_loop_net_extend(n, x);
        res = 0;
        for (int v = 0; v < n->nphys; v++) {
            limit_point(n, x, v, L + 3 * v);
            for (int c = 0; c < 3; c++) res = fmax(res, fabs(F[3 * v + c] - L[3 * v + c]));
        }
        if (res <= 1e-15 * scale) break;
        for (int k = 0; k < 3 * n->nphys; k++) x[k] += F[k] - L[k];
    }
    lcem_loop_net_extend(n, x);
    int rc = 0;
    if (!(res <= 1e-12 * scale))
        rc = lcem_error_set(err, LCEM_ERR_NUMERIC, "loop interpolate: residual %g after 2000 iterations (map size %g)",
                            res, scale);
    if (residual) *residual = res;
    free(L);
    return rc;
}
