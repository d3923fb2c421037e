/* core/fem/loop/trimesh.c - validation and half-edge adjacency of an
 * unstructured triangle mesh (see trimesh.h). */
#include "fem/loop/trimesh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* "file:line: " for a triangle or vertex when the caller gave lines, else "". */
static void where(const lcem_trimesh_opts *o, const int *lines, int i, char *buf, size_t n)
{
    buf[0] = '\0';
    if (o && o->source && lines) snprintf(buf, n, "%s:%d: ", o->source, lines[i]);
    else if (o && o->source) snprintf(buf, n, "%s: ", o->source);
}

static long vtag(const lcem_trimesh_opts *o, int v) { return o && o->vtag ? o->vtag[v] : (long)v; }
static long ttag(const lcem_trimesh_opts *o, int t) { return o && o->ttag ? o->ttag[t] : (long)t; }

static int fail_tri(const lcem_trimesh_opts *o, int t, const char *what, const int *tri, lcem_error *err)
{
    char w[512];
    where(o, o ? o->tline : NULL, t, w, sizeof w);
    return lcem_error_set(err, LCEM_ERR_INVALID, "%striangle %ld (vertices %ld %ld %ld) %s", w, ttag(o, t),
                          vtag(o, tri[3 * t]), vtag(o, tri[3 * t + 1]), vtag(o, tri[3 * t + 2]), what);
}

static int fail_vertex(const lcem_trimesh_opts *o, int v, const char *what, lcem_error *err)
{
    char w[512];
    where(o, o ? o->vline : NULL, v, w, sizeof w);
    return lcem_error_set(err, LCEM_ERR_INVALID, "%svertex %ld %s", w, vtag(o, v), what);
}

void lcem_trimesh_destroy(lcem_trimesh **pm)
{
    if (!pm || !*pm) return;
    lcem_trimesh *m = *pm;
    free(m->xyz);
    free(m->tri);
    free(m->twin);
    free(m->vhe);
    free(m->valence);
    free(m->ntri_at);
    free(m->on_boundary);
    free(m->loop_start);
    free(m->loop_he);
    free(m);
    *pm = NULL;
}

double lcem_trimesh_area2d(const lcem_trimesh *m, int t)
{
    const double *a = m->xyz + 3 * m->tri[3 * t], *b = m->xyz + 3 * m->tri[3 * t + 1],
                 *c = m->xyz + 3 * m->tri[3 * t + 2];
    return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

static inline int prev_he(int h) { return h - h % 3 + (h % 3 + 2) % 3; }
static inline int next_he(int h) { return h - h % 3 + (h % 3 + 1) % 3; }

int lcem_trimesh_fan(const lcem_trimesh *m, int v, int *nb, int *tr, int cap)
{
    int h0 = m->vhe[v], h = h0, n = 0;
    do {
        if (n >= cap) return -1;
        if (nb) nb[n] = lcem_trimesh_he_to(m, h);
        if (tr) tr[n] = h / 3;
        n++;
        int p = prev_he(h);
        if (m->twin[p] < 0) { /* reached the incoming boundary edge */
            if (n >= cap) return -1;
            if (nb) nb[n] = m->tri[p];
            return n + 1;
        }
        h = m->twin[p];
    } while (h != h0);
    return n;
}

/* ---- input checks ------------------------------------------------------- */

static int check_input(int nv, const double *xyz, int nt, const int *tri, const lcem_trimesh_opts *o,
                       lcem_error *err)
{
    char w[512];
    where(o, NULL, 0, w, sizeof w);
    if (nv < 3) return lcem_error_set(err, LCEM_ERR_INVALID, "%smesh has %d vertices, needs at least 3", w, nv);
    if (nt < 1) return lcem_error_set(err, LCEM_ERR_INVALID, "%smesh has no triangles", w);
    if (nt > LCEM_TRIMESH_MAX_TRI)
        return lcem_error_set(err, LCEM_ERR_INVALID, "%smesh has %d triangles, at most %d are supported", w, nt,
                              LCEM_TRIMESH_MAX_TRI);
    if (!xyz || !tri) return lcem_error_set(err, LCEM_ERR_INVALID, "%smesh arrays are NULL", w);
    for (int t = 0; t < nt; t++) {
        for (int k = 0; k < 3; k++) {
            int v = tri[3 * t + k];
            if (v < 0 || v >= nv) {
                where(o, o ? o->tline : NULL, t, w, sizeof w);
                return lcem_error_set(err, LCEM_ERR_INVALID,
                                      "%striangle %ld refers to vertex index %d, outside 0..%d", w, ttag(o, t),
                                      v, nv - 1);
            }
        }
        if (tri[3 * t] == tri[3 * t + 1] || tri[3 * t + 1] == tri[3 * t + 2] || tri[3 * t] == tri[3 * t + 2])
            return fail_tri(o, t, "repeats a vertex (degenerate)", tri, err);
    }
    for (int v = 0; v < nv; v++)
        for (int c = 0; c < 3; c++)
            if (!isfinite(xyz[3 * v + c])) {
                char what[128];
                snprintf(what, sizeof what, "has a non-finite coordinate %c = %g", "xyz"[c], xyz[3 * v + c]);
                return fail_vertex(o, v, what, err);
            }
    return LCEM_OK;
}

/* ---- duplicate vertices: sort by grid cell of size tol ------------------- */

typedef struct cellkey {
    int64_t cx, cy;
    double z;
    int v;
} cellkey;

static int cmp_cell(const void *pa, const void *pb)
{
    const cellkey *a = pa, *b = pb;
    if (a->cx != b->cx) return a->cx < b->cx ? -1 : 1;
    if (a->cy != b->cy) return a->cy < b->cy ? -1 : 1;
    if (a->z != b->z) return a->z < b->z ? -1 : 1;
    return a->v < b->v ? -1 : (a->v > b->v);
}

/* first index in keys[0..n) with (cx, cy) >= (x, y) */
static int lower_cell(const cellkey *k, int n, int64_t x, int64_t y)
{
    int lo = 0, hi = n;
    while (lo < hi) {
        int mid = lo + (hi - lo) / 2;
        if (k[mid].cx < x || (k[mid].cx == x && k[mid].cy < y)) lo = mid + 1;
        else hi = mid;
    }
    return lo;
}

static int check_duplicates(const lcem_trimesh *m, const lcem_trimesh_opts *o, double diag, lcem_error *err)
{
    double rel = o && o->dup_tol > 0 ? o->dup_tol : 1e-10;
    double tol = rel * diag;
    double lo[3] = {INFINITY, INFINITY, INFINITY};
    for (int v = 0; v < m->nv; v++)
        for (int c = 0; c < 3; c++) lo[c] = fmin(lo[c], m->xyz[3 * v + c]);
    cellkey *k = malloc(sizeof *k * (size_t)m->nv);
    if (!k) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory checking %d vertices", m->nv);
    for (int v = 0; v < m->nv; v++) {
        k[v].cx = (int64_t)floor((m->xyz[3 * v] - lo[0]) / tol);
        k[v].cy = (int64_t)floor((m->xyz[3 * v + 1] - lo[1]) / tol);
        k[v].z = m->xyz[3 * v + 2];
        k[v].v = v;
    }
    qsort(k, (size_t)m->nv, sizeof *k, cmp_cell);
    int rc = LCEM_OK;
    for (int i = 0; i < m->nv && !rc; i++) {
        /* a duplicate of k[i] lies in cell column cx or cx + 1 and row cy - 1 .. cy + 1;
         * pairs within one column are found from the smaller row */
        for (int dx = 0; dx <= 1 && !rc; dx++)
            for (int dy = -1; dy <= 1 && !rc; dy++) {
                if (dx == 0 && dy < 0) continue;
                int j = lower_cell(k, m->nv, k[i].cx + dx, k[i].cy + dy);
                for (; j < m->nv && k[j].cx == k[i].cx + dx && k[j].cy == k[i].cy + dy; j++) {
                    if (dx == 0 && dy == 0 && j <= i) continue;
                    const double *a = m->xyz + 3 * k[i].v, *b = m->xyz + 3 * k[j].v;
                    double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                    (a[2] - b[2]) * (a[2] - b[2]));
                    if (d <= tol) {
                        int v1 = k[i].v < k[j].v ? k[i].v : k[j].v, v2 = k[i].v ^ k[j].v ^ v1;
                        char what[256];
                        snprintf(what, sizeof what, "duplicates vertex %ld (distance %.3g, tolerance %.3g)",
                                 vtag(o, v1), d, tol);
                        rc = fail_vertex(o, v2, what, err);
                        break;
                    }
                }
            }
    }
    free(k);
    return rc;
}

/* ---- edges --------------------------------------------------------------- */

typedef struct edgekey {
    int64_t key;
    int he;
} edgekey;

static int cmp_edge(const void *pa, const void *pb)
{
    const edgekey *a = pa, *b = pb;
    if (a->key != b->key) return a->key < b->key ? -1 : 1;
    return a->he < b->he ? -1 : (a->he > b->he);
}

static int build_twins(lcem_trimesh *m, const lcem_trimesh_opts *o, lcem_error *err)
{
    int nh = 3 * m->nt;
    edgekey *e = malloc(sizeof *e * (size_t)nh);
    if (!e) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %d half-edges", nh);
    for (int h = 0; h < nh; h++) {
        int a = m->tri[h], b = lcem_trimesh_he_to(m, h);
        int lo = a < b ? a : b, hi = a ^ b ^ lo;
        e[h].key = (int64_t)lo * m->nv + hi;
        e[h].he = h;
        m->twin[h] = -1;
    }
    qsort(e, (size_t)nh, sizeof *e, cmp_edge);
    int rc = LCEM_OK;
    for (int i = 0; i < nh && !rc;) {
        int j = i;
        while (j < nh && e[j].key == e[i].key) j++;
        int h1 = e[i].he;
        int a = m->tri[h1], b = lcem_trimesh_he_to(m, h1);
        if (j - i > 2) {
            char w[512];
            where(o, o ? o->tline : NULL, e[i + 2].he / 3, w, sizeof w);
            rc = lcem_error_set(err, LCEM_ERR_INVALID,
                                "%snon-manifold edge (vertices %ld %ld): shared by %d triangles (%ld, %ld, %ld%s)",
                                w, vtag(o, a), vtag(o, b), j - i, ttag(o, e[i].he / 3), ttag(o, e[i + 1].he / 3),
                                ttag(o, e[i + 2].he / 3), j - i > 3 ? ", ..." : "");
        } else if (j - i == 2) {
            int h2 = e[i + 1].he;
            if (m->tri[h2] == a) { /* same direction in both triangles */
                char w[512];
                where(o, o ? o->tline : NULL, h2 / 3, w, sizeof w);
                rc = lcem_error_set(err, LCEM_ERR_INVALID,
                                    "%striangles %ld and %ld are oriented inconsistently: both run along their "
                                    "common edge from vertex %ld to vertex %ld",
                                    w, ttag(o, h1 / 3), ttag(o, h2 / 3), vtag(o, a), vtag(o, b));
            } else if (h1 / 3 == h2 / 3) {
                rc = fail_tri(o, h1 / 3, "uses one edge twice", m->tri, err);
            } else {
                m->twin[h1] = h2;
                m->twin[h2] = h1;
            }
        }
        i = j;
    }
    free(e);
    return rc;
}

/* vhe, valences, triangle counts, boundary flags; rejects non-manifold
 * vertices and unused ones. */
static int build_vertices(lcem_trimesh *m, const lcem_trimesh_opts *o, lcem_error *err)
{
    for (int v = 0; v < m->nv; v++) {
        m->vhe[v] = -1;
        m->ntri_at[v] = 0;
        m->on_boundary[v] = 0;
    }
    for (int h = 0; h < 3 * m->nt; h++) {
        int v = m->tri[h];
        m->ntri_at[v]++;
        if (m->twin[h] < 0) {
            if (m->on_boundary[v])
                return fail_vertex(o, v, "is non-manifold: two boundary edges start there (the mesh touches "
                                         "itself at this vertex)", err);
            m->on_boundary[v] = 1;
            m->vhe[v] = h;
        } else if (m->vhe[v] < 0) {
            m->vhe[v] = h;
        }
    }
    for (int v = 0; v < m->nv; v++) {
        if (m->vhe[v] < 0) return fail_vertex(o, v, "belongs to no triangle", err);
        int n = lcem_trimesh_fan(m, v, NULL, NULL, m->nt + 2);
        int ntr = m->on_boundary[v] ? n - 1 : n;
        if (ntr != m->ntri_at[v]) {
            char what[256];
            snprintf(what, sizeof what, "is non-manifold: its %d triangles do not form one fan (one fan has %d)",
                     m->ntri_at[v], ntr);
            return fail_vertex(o, v, what, err);
        }
        m->valence[v] = n;
    }
    return LCEM_OK;
}

static int check_geometry(lcem_trimesh *m, const lcem_trimesh_opts *o, double diag, lcem_error *err)
{
    int planar = o && o->planar;
    if (planar) {
        for (int v = 0; v < m->nv; v++)
            if (fabs(m->xyz[3 * v + 2]) > 1e-12 * diag) {
                char what[128];
                snprintf(what, sizeof what, "has z = %g in a planar mesh", m->xyz[3 * v + 2]);
                return fail_vertex(o, v, what, err);
            }
        double total = 0;
        for (int t = 0; t < m->nt; t++) total += lcem_trimesh_area2d(m, t);
        if (total < 0) { /* clockwise as a whole: reverse every triangle */
            for (int t = 0; t < m->nt; t++) {
                int s = m->tri[3 * t + 1];
                m->tri[3 * t + 1] = m->tri[3 * t + 2];
                m->tri[3 * t + 2] = s;
            }
            m->flipped = 1;
        }
    }
    for (int t = 0; t < m->nt; t++) {
        const double *p[3];
        for (int k = 0; k < 3; k++) p[k] = m->xyz + 3 * m->tri[3 * t + k];
        double e1[3], e2[3], l2max = 0;
        for (int c = 0; c < 3; c++) {
            e1[c] = p[1][c] - p[0][c];
            e2[c] = p[2][c] - p[0][c];
        }
        for (int k = 0; k < 3; k++) {
            const double *a = p[k], *b = p[(k + 1) % 3];
            double l2 = (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
            l2max = fmax(l2max, l2);
        }
        double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
               cz = e1[0] * e2[1] - e1[1] * e2[0];
        double area = 0.5 * sqrt(cx * cx + cy * cy + cz * cz);
        if (planar) area = 0.5 * cz;
        char what[256];
        if (fabs(area) <= 1e-12 * l2max) {
            snprintf(what, sizeof what, "is degenerate (area %.3g, longest edge %.3g)", area, sqrt(l2max));
            return fail_tri(o, t, what, m->tri, err);
        }
        if (area < 0) {
            snprintf(what, sizeof what, "is inverted (signed area %.3g; the mesh is %s as a whole)", area,
                     m->flipped ? "clockwise" : "counter-clockwise");
            return fail_tri(o, t, what, m->tri, err);
        }
    }
    return LCEM_OK;
}

static int check_valences(const lcem_trimesh *m, const lcem_trimesh_opts *o, lcem_error *err)
{
    int maxv = o && o->max_valence > 0 ? o->max_valence : LCEM_TRIMESH_MAX_VALENCE;
    if (maxv > LCEM_TRIMESH_MAX_VALENCE) maxv = LCEM_TRIMESH_MAX_VALENCE;
    for (int v = 0; v < m->nv; v++) {
        char what[160];
        if (m->valence[v] > maxv) {
            snprintf(what, sizeof what, "has valence %d, more than the limit %d", m->valence[v], maxv);
            return fail_vertex(o, v, what, err);
        }
        if (!m->on_boundary[v] && m->valence[v] < 3) {
            snprintf(what, sizeof what, "is an interior vertex of valence %d (at least 3 needed)", m->valence[v]);
            return fail_vertex(o, v, what, err);
        }
    }
    return LCEM_OK;
}

static int build_loops(lcem_trimesh *m, lcem_error *err)
{
    int nb = 0;
    for (int h = 0; h < 3 * m->nt; h++) nb += m->twin[h] < 0;
    m->loop_he = malloc(sizeof(int) * (size_t)(nb ? nb : 1));
    m->loop_start = malloc(sizeof(int) * (size_t)(nb + 1));
    char *seen = calloc((size_t)3 * m->nt, 1);
    if (!m->loop_he || !m->loop_start || !seen) {
        free(seen);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %d boundary edges", nb);
    }
    int n = 0;
    m->nloops = 0;
    m->loop_start[0] = 0;
    for (int h0 = 0; h0 < 3 * m->nt; h0++) {
        if (m->twin[h0] >= 0 || seen[h0]) continue;
        int h = h0;
        do {
            if (n >= nb || seen[h]) { /* cannot happen on a vertex-manifold mesh */
                free(seen);
                return lcem_error_set(err, LCEM_ERR_INTERNAL, "boundary loop through half-edge %d is not closed",
                                      h0);
            }
            seen[h] = 1;
            m->loop_he[n++] = h;
            h = m->vhe[lcem_trimesh_he_to(m, h)];
        } while (h != h0);
        m->loop_start[++m->nloops] = n;
    }
    free(seen);
    return LCEM_OK;
}

static int count_components(lcem_trimesh *m, lcem_error *err)
{
    int *stack = malloc(sizeof(int) * (size_t)m->nt);
    char *seen = calloc((size_t)m->nt, 1);
    if (!stack || !seen) {
        free(stack);
        free(seen);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %d triangles", m->nt);
    }
    m->ncomponents = 0;
    for (int t0 = 0; t0 < m->nt; t0++) {
        if (seen[t0]) continue;
        m->ncomponents++;
        int top = 0;
        stack[top++] = t0;
        seen[t0] = 1;
        while (top) {
            int t = stack[--top];
            for (int k = 0; k < 3; k++) {
                int h = m->twin[3 * t + k];
                if (h >= 0 && !seen[h / 3]) {
                    seen[h / 3] = 1;
                    stack[top++] = h / 3;
                }
            }
        }
    }
    free(stack);
    free(seen);
    return LCEM_OK;
}

int lcem_trimesh_create(int nv, const double *xyz, int nt, const int *tri, const lcem_trimesh_opts *o,
                        lcem_trimesh **out, lcem_error *err)
{
    if (!out) return lcem_error_set(err, LCEM_ERR_INVALID, "trimesh: out is NULL");
    *out = NULL;
    int rc = check_input(nv, xyz, nt, tri, o, err);
    if (rc) return rc;
    lcem_trimesh *m = calloc(1, sizeof *m);
    if (!m) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for a mesh");
    m->nv = nv;
    m->nt = nt;
    m->xyz = malloc(sizeof(double) * 3 * (size_t)nv);
    m->tri = malloc(sizeof(int) * 3 * (size_t)nt);
    m->twin = malloc(sizeof(int) * 3 * (size_t)nt);
    m->vhe = malloc(sizeof(int) * (size_t)nv);
    m->valence = malloc(sizeof(int) * (size_t)nv);
    m->ntri_at = malloc(sizeof(int) * (size_t)nv);
    m->on_boundary = malloc((size_t)nv);
    if (!m->xyz || !m->tri || !m->twin || !m->vhe || !m->valence || !m->ntri_at || !m->on_boundary) {
        lcem_trimesh_destroy(&m);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for a mesh of %d triangles", nt);
    }
    memcpy(m->xyz, xyz, sizeof(double) * 3 * (size_t)nv);
    memcpy(m->tri, tri, sizeof(int) * 3 * (size_t)nt);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int v = 0; v < nv; v++)
        for (int c = 0; c < 3; c++) {
            lo[c] = fmin(lo[c], xyz[3 * v + c]);
            hi[c] = fmax(hi[c], xyz[3 * v + c]);
        }
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]));
    if (!(diag > 0) && !(o && o->topology_only)) {
        lcem_trimesh_destroy(&m);
        char w[512];
        where(o, NULL, 0, w, sizeof w);
        return lcem_error_set(err, LCEM_ERR_INVALID, "%sall %d vertices coincide", w, nv);
    }
    /* topology before geometry, so that a non-manifold input is named as
     * such rather than as a bad triangle; a planar mesh given clockwise is
     * reversed by check_geometry and its adjacency rebuilt */
    int geo = !(o && o->topology_only);
    if (!rc && geo) rc = check_duplicates(m, o, diag, err);
    if (!rc) rc = build_twins(m, o, err);
    if (!rc) rc = build_vertices(m, o, err);
    if (!rc && geo) rc = check_geometry(m, o, diag, err);
    if (!rc && m->flipped) { /* reversed: rebuild the adjacency of the new orientation */
        rc = build_twins(m, o, err);
        if (!rc) rc = build_vertices(m, o, err);
    }
    if (!rc) rc = check_valences(m, o, err);
    if (!rc) rc = build_loops(m, err);
    if (!rc) rc = count_components(m, err);
    if (rc) {
        lcem_trimesh_destroy(&m);
        return rc;
    }
    *out = m;
    return LCEM_OK;
}
