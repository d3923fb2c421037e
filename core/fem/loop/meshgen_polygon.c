/* core/fem/loop/meshgen_polygon.c - polygons with holes (see meshgen.h):
 * boundary points every <= h, an equilateral lattice inside, their Delaunay
 * triangulation by incremental insertion with Lawson flips, boundary
 * segments recovered by splitting, the outside removed. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/grow.h"
#include "fem/loop/meshgen.h"
#include "fem/loop/trimesh.h"

/* ---- Delaunay triangulation by Lawson flips ---------------------------------------------- */

typedef struct dt {
    int nv, nt, capv, capt;
    double *x;  /* 2 per vertex */
    int *tri;   /* 3 per triangle, counter-clockwise */
    int *nbr;   /* nbr[3t+i]: the triangle across the edge opposite vertex i, -1 outside */
    int last;   /* where the next point location starts */
    double tol; /* squared distance below which points coincide */
} dt;

static double orient(const double *a, const double *b, const double *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* > 0 when d lies inside the circumcircle of the counter-clockwise a, b, c */
static double incircle(const double *a, const double *b, const double *c, const double *d)
{
    double ax = a[0] - d[0], ay = a[1] - d[1], bx = b[0] - d[0], by = b[1] - d[1], cx = c[0] - d[0], cy = c[1] - d[1];
    return (ax * ax + ay * ay) * (bx * cy - by * cx) - (bx * bx + by * by) * (ax * cy - ay * cx) +
           (cx * cx + cy * cy) * (ax * by - ay * bx);
}

static int dt_grow(dt *d, int nv, int nt)
{
    if (nv > d->capv) {
        int c = d->capv ? 2 * d->capv : 1024;
        while (c < nv) c *= 2;
        double *x = realloc(d->x, sizeof(double) * 2 * (size_t)c);
        if (!x) return -1;
        d->x = x, d->capv = c;
    }
    if (nt > d->capt) {
        int c = d->capt ? 2 * d->capt : 2048;
        while (c < nt) c *= 2;
        int *t = realloc(d->tri, sizeof(int) * 3 * (size_t)c), *n = t ? realloc(d->nbr, sizeof(int) * 3 * (size_t)c) : NULL;
        if (t) d->tri = t;
        if (!t || !n) return -1;
        d->nbr = n, d->capt = c;
    }
    return 0;
}

/* the local index in t of the edge shared with triangle u */
static int edge_to(const dt *d, int t, int u)
{
    for (int i = 0; i < 3; i++)
        if (d->nbr[3 * t + i] == u) return i;
    return -1;
}

static void set_tri(dt *d, int t, int a, int b, int c, int na, int nb, int nc)
{
    d->tri[3 * t] = a, d->tri[3 * t + 1] = b, d->tri[3 * t + 2] = c;
    d->nbr[3 * t] = na, d->nbr[3 * t + 1] = nb, d->nbr[3 * t + 2] = nc;
}

/* replace the neighbour `old` of triangle t (if any) by `new` */
static void renbr(dt *d, int t, int old, int new)
{
    if (t < 0) return;
    int i = edge_to(d, t, old);
    if (i >= 0) d->nbr[3 * t + i] = new;
}

/* flip the edge opposite vertex i of t (with its neighbour), if it is not
 * locally Delaunay; pushes the two outer edges of the new pair */
static void legalize(dt *d, int t0, int i0, int *stack, int cap)
{
    int top = 0;
    stack[top++] = t0, stack[top++] = i0;
    while (top) {
        int i = stack[--top], t = stack[--top];
        int u = d->nbr[3 * t + i];
        if (u < 0) continue;
        int p = d->tri[3 * t + i], a = d->tri[3 * t + (i + 1) % 3], b = d->tri[3 * t + (i + 2) % 3];
        int j = edge_to(d, u, t);
        if (j < 0) continue;
        int q = d->tri[3 * u + j];
        if (!(incircle(d->x + 2 * p, d->x + 2 * a, d->x + 2 * b, d->x + 2 * q) > 0)) continue;
        /* t = (p, a, b), u = (q, b, a) -> t = (p, a, q), u = (q, b, p) */
        int ta = d->nbr[3 * t + (i + 2) % 3], tb = d->nbr[3 * t + (i + 1) % 3]; /* across (p,a) and (b,p) */
        int ub = d->nbr[3 * u + (j + 2) % 3], ua = d->nbr[3 * u + (j + 1) % 3]; /* across (q,b) and (a,q) */
        set_tri(d, t, p, a, q, ua, u, ta);
        set_tri(d, u, q, b, p, tb, t, ub);
        renbr(d, ua, u, t);
        renbr(d, tb, t, u);
        if (top + 4 <= cap) { /* the new point p is vertex 0 of t and vertex 2 of u */
            stack[top++] = t, stack[top++] = 0;
            stack[top++] = u, stack[top++] = 2;
        }
    }
}

/* the triangle holding point p (walk, then brute force if the walk cycles) */
static int locate(const dt *d, const double *p)
{
    int t = d->last >= 0 && d->last < d->nt ? d->last : 0;
    for (int step = 0; step < 4 * d->nt + 100; step++) {
        int moved = 0;
        for (int i = 0; i < 3; i++) {
            const double *a = d->x + 2 * d->tri[3 * t + (i + 1) % 3], *b = d->x + 2 * d->tri[3 * t + (i + 2) % 3];
            if (orient(a, b, p) < 0 && d->nbr[3 * t + i] >= 0) {
                t = d->nbr[3 * t + i];
                moved = 1;
                break;
            }
        }
        if (!moved) return t;
    }
    for (int k = 0; k < d->nt; k++) {
        int in = 1;
        for (int i = 0; i < 3; i++)
            in &= orient(d->x + 2 * d->tri[3 * k + (i + 1) % 3], d->x + 2 * d->tri[3 * k + (i + 2) % 3], p) >= 0;
        if (in) return k;
    }
    return -1;
}

#define STACK 8192

/* insert a point; returns its vertex (an existing one if it coincides), or -1 */
static int insert(dt *d, const double *p)
{
    int t = locate(d, p);
    if (t < 0 || dt_grow(d, d->nv + 1, d->nt + 2)) return -1;
    for (int k = 0; k < 3; k++) {
        const double *v = d->x + 2 * d->tri[3 * t + k];
        if ((v[0] - p[0]) * (v[0] - p[0]) + (v[1] - p[1]) * (v[1] - p[1]) <= d->tol) return d->tri[3 * t + k];
    }
    int pv = d->nv++;
    d->x[2 * pv] = p[0], d->x[2 * pv + 1] = p[1];
    int on = -1;
    for (int i = 0; i < 3; i++) {
        const double *a = d->x + 2 * d->tri[3 * t + (i + 1) % 3], *b = d->x + 2 * d->tri[3 * t + (i + 2) % 3];
        double l2 = (b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]);
        if (fabs(orient(a, b, p)) <= 1e-12 * l2 && d->nbr[3 * t + i] >= 0) on = i;
    }
    int stack[STACK];
    if (on < 0) { /* (a, b, c) -> (a, b, p), (b, c, p), (c, a, p) */
        int a = d->tri[3 * t], b = d->tri[3 * t + 1], c = d->tri[3 * t + 2];
        int na = d->nbr[3 * t], nb = d->nbr[3 * t + 1], nc = d->nbr[3 * t + 2];
        int t1 = d->nt, t2 = d->nt + 1;
        d->nt += 2;
        set_tri(d, t, a, b, pv, t1, t2, nc);
        set_tri(d, t1, b, c, pv, t2, t, na);
        set_tri(d, t2, c, a, pv, t, t1, nb);
        renbr(d, na, t, t1);
        renbr(d, nb, t, t2);
        legalize(d, t, 2, stack, STACK);
        legalize(d, t1, 2, stack, STACK);
        legalize(d, t2, 2, stack, STACK);
    } else { /* on the edge (a, b) opposite c = vertex `on` of t, shared with u = (q, b, a) */
        int c = d->tri[3 * t + on], a = d->tri[3 * t + (on + 1) % 3], b = d->tri[3 * t + (on + 2) % 3];
        int u = d->nbr[3 * t + on], j = edge_to(d, u, t);
        int q = d->tri[3 * u + j];
        int nbc = d->nbr[3 * t + (on + 1) % 3], nca = d->nbr[3 * t + (on + 2) % 3];
        int nad = d->nbr[3 * u + (j + 1) % 3], ndb = d->nbr[3 * u + (j + 2) % 3];
        int t1 = d->nt, u1 = d->nt + 1;
        d->nt += 2;
        set_tri(d, t, c, a, pv, u1, t1, nca);
        set_tri(d, t1, c, pv, b, u, nbc, t);
        set_tri(d, u, q, b, pv, t1, u1, ndb);
        set_tri(d, u1, q, pv, a, t, nad, u);
        renbr(d, nbc, t, t1);
        renbr(d, nad, u, u1);
        legalize(d, t, 2, stack, STACK);
        legalize(d, t1, 1, stack, STACK);
        legalize(d, u, 2, stack, STACK);
        legalize(d, u1, 1, stack, STACK);
    }
    d->last = t;
    return pv;
}

/* ---- the domain ------------------------------------------------------------------------------ */

typedef struct poly {
    int n;           /* polygons: 0 outer, then holes */
    int *start;      /* n + 1 offsets into pts */
    double *pts;     /* 2 per corner; every polygon counter-clockwise for the domain on its left:
                        the outer one counter-clockwise, holes clockwise */
} poly;

static double signed_area(const double *p, int n)
{
    double a = 0;
    for (int k = 0; k < n; k++) {
        const double *u = p + 2 * k, *v = p + 2 * ((k + 1) % n);
        a += u[0] * v[1] - u[1] * v[0];
    }
    return 0.5 * a;
}

/* proper or touching intersection of segments ab and cd */
static int cross(const double *a, const double *b, const double *c, const double *d)
{
    double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
    if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return 1;
    return 0;
}

static int check_poly(const poly *P, lcem_error *err)
{
    for (int k = 0; k < P->n; k++) {
        int n = P->start[k + 1] - P->start[k];
        if (n < 3)
            return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: %s %d has %d points (at least 3)",
                                  k ? "hole" : "outer polygon", k, n);
        for (int j = 0; j < 2 * n; j++)
            if (!isfinite(P->pts[2 * P->start[k] + j]))
                return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: %s %d has a non-finite coordinate",
                                      k ? "hole" : "outer polygon", k);
    }
    int ns = P->start[P->n];
    for (int i = 0; i < ns; i++)
        for (int j = i + 1; j < ns; j++) {
            int pi = 0, pj = 0;
            while (P->start[pi + 1] <= i) pi++;
            while (P->start[pj + 1] <= j) pj++;
            int i2 = i + 1 == P->start[pi + 1] ? P->start[pi] : i + 1, j2 = j + 1 == P->start[pj + 1] ? P->start[pj] : j + 1;
            if (i2 == j || j2 == i) continue; /* neighbours share a corner */
            if (cross(P->pts + 2 * i, P->pts + 2 * i2, P->pts + 2 * j, P->pts + 2 * j2))
                return lcem_error_set(err, LCEM_ERR_INVALID,
                                      "polygon mesh: side %d of polygon %d crosses side %d of polygon %d (at (%g, %g))",
                                      i - P->start[pi], pi, j - P->start[pj], pj, P->pts[2 * i], P->pts[2 * i + 1]);
        }
    return 0;
}

/* 1 if p is inside the domain (crossing number over every polygon) */
static int inside(const poly *P, const double *p)
{
    int c = 0;
    for (int k = 0; k < P->n; k++) {
        int n = P->start[k + 1] - P->start[k];
        const double *q = P->pts + 2 * P->start[k];
        for (int i = 0; i < n; i++) {
            const double *a = q + 2 * i, *b = q + 2 * ((i + 1) % n);
            if ((a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])) c ^= 1;
        }
    }
    return c;
}

static double seg_dist2(const double *p, const double *a, const double *b)
{
    double ux = b[0] - a[0], uy = b[1] - a[1], l2 = ux * ux + uy * uy;
    double t = l2 > 0 ? ((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / l2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double dx = a[0] + t * ux - p[0], dy = a[1] + t * uy - p[1];
    return dx * dx + dy * dy;
}

static int check_nesting(const poly *P, lcem_error *err)
{
    for (int k = 0; k < P->n; k++) {
        int n = P->start[k + 1] - P->start[k];
        for (int i = 0; i < n; i++) {
            const double *a = P->pts + 2 * (P->start[k] + i), *b = P->pts + 2 * (P->start[k] + (i + 1) % n);
            if (a[0] == b[0] && a[1] == b[1])
                return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: side %d of polygon %d has length 0", i, k);
        }
    }
    /* without crossings, a hole is inside the outer polygon and outside the
     * other holes iff its first corner is */
    poly outer = {.n = 1, .start = P->start, .pts = P->pts};
    for (int k = 1; k < P->n; k++) {
        const double *p = P->pts + 2 * P->start[k];
        if (!inside(&outer, p))
            return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: hole %d (corner (%g, %g)) is not inside the outer polygon",
                                  k - 1, p[0], p[1]);
        for (int j = 1; j < P->n; j++) {
            if (j == k) continue;
            int s[2] = {P->start[j], P->start[j + 1]};
            poly one = {.n = 1, .start = s, .pts = P->pts};
            if (inside(&one, p))
                return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: hole %d lies inside hole %d", k - 1, j - 1);
        }
    }
    return 0;
}

typedef struct pts {
    int n, ns;
    double *x;  /* 2 per point */
    int *seg;   /* boundary segments, 2 per segment (indices into x) */
    long cap, caps;
} pts;

static int push_pt(pts *q, double x, double y)
{
    if (lcem_loop_grow((void **)&q->x, &q->cap, 2L * (q->n + 1), sizeof(double))) return -1;
    q->x[2 * q->n] = x, q->x[2 * q->n + 1] = y;
    return q->n++;
}

static int push_seg(pts *q, int a, int b)
{
    if (lcem_loop_grow((void **)&q->seg, &q->caps, 2L * (q->ns + 1), sizeof(int))) return -1;
    q->seg[2 * q->ns] = a, q->seg[2 * q->ns + 1] = b;
    q->ns++;
    return 0;
}

/* boundary points every <= h along every side, and the segments between them */
static int boundary_points(const poly *P, double h, pts *q)
{
    for (int k = 0; k < P->n; k++) {
        int n = P->start[k + 1] - P->start[k], first = q->n;
        for (int i = 0; i < n; i++) {
            const double *a = P->pts + 2 * (P->start[k] + i), *b = P->pts + 2 * (P->start[k] + (i + 1) % n);
            int m = (int)ceil(hypot(b[0] - a[0], b[1] - a[1]) / h - 1e-9);
            if (m < 1) m = 1;
            for (int j = 0; j < m; j++)
                if (push_pt(q, a[0] + (b[0] - a[0]) * j / m, a[1] + (b[1] - a[1]) * j / m) < 0) return -1;
        }
        for (int i = first; i < q->n; i++)
            if (push_seg(q, i, i + 1 < q->n ? i + 1 : first)) return -1;
    }
    return 0;
}

/* the cells (cell size h, one cell of margin) that segment s, widened by h/2, touches */
static void seg_cells(const pts *q, int s, double h, const double lo[2], int nx, int ny, int c[4])
{
    const double *a = q->x + 2 * q->seg[2 * s], *b = q->x + 2 * q->seg[2 * s + 1];
    c[0] = (int)((fmin(a[0], b[0]) - 0.5 * h - lo[0]) / h) + 1, c[1] = (int)((fmax(a[0], b[0]) + 0.5 * h - lo[0]) / h) + 1;
    c[2] = (int)((fmin(a[1], b[1]) - 0.5 * h - lo[1]) / h) + 1, c[3] = (int)((fmax(a[1], b[1]) + 0.5 * h - lo[1]) / h) + 1;
    if (c[0] < 0) c[0] = 0;
    if (c[2] < 0) c[2] = 0;
    if (c[1] >= nx) c[1] = nx - 1;
    if (c[3] >= ny) c[3] = ny - 1;
}

/* the equilateral lattice inside, at least 0.5 h from every segment
 * (segments bucketed on a grid of cell size h) */
static int lattice_points(const poly *P, double h, const double lo[2], const double hi[2], pts *q)
{
    int nx = (int)((hi[0] - lo[0]) / h) + 3, ny = (int)((hi[1] - lo[1]) / h) + 3, nseg = q->ns, rc = 0;
    int *start = calloc((size_t)nx * ny + 1, sizeof(int)), *fill = malloc(sizeof(int) * ((size_t)nx * ny + 1));
    if (!start || !fill) {
        free(start), free(fill);
        return -1;
    }
    for (int s = 0; s < nseg; s++) { /* count per cell, then offsets */
        int c[4];
        seg_cells(q, s, h, lo, nx, ny, c);
        for (int j = c[2]; j <= c[3]; j++)
            for (int i = c[0]; i <= c[1]; i++) start[j * nx + i + 1]++;
    }
    for (int k = 0; k < nx * ny; k++) start[k + 1] += start[k];
    int *bucket = malloc(sizeof(int) * ((size_t)start[nx * ny] + 1));
    if (!bucket) {
        free(start), free(fill);
        return -1;
    }
    memcpy(fill, start, sizeof(int) * (size_t)nx * ny);
    for (int s = 0; s < nseg; s++) {
        int c[4];
        seg_cells(q, s, h, lo, nx, ny, c);
        for (int j = c[2]; j <= c[3]; j++)
            for (int i = c[0]; i <= c[1]; i++) bucket[fill[j * nx + i]++] = s;
    }
    double dy = 0.5 * sqrt(3.0) * h;
    int rows = (int)((hi[1] - lo[1]) / dy) + 1, cols = (int)((hi[0] - lo[0]) / h) + 2;
    for (int j = 0; j < rows && !rc; j++)
        for (int i = 0; i < cols && !rc; i++) {
            double p[2] = {lo[0] + (i + 0.25 + 0.5 * (j & 1)) * h, lo[1] + (j + 0.5) * dy};
            if (p[0] >= hi[0] || !inside(P, p)) continue;
            int cell = ((int)((p[1] - lo[1]) / h) + 1) * nx + (int)((p[0] - lo[0]) / h) + 1, ok = 1;
            for (int k = start[cell]; k < start[cell + 1] && ok; k++) {
                int s = bucket[k];
                ok = seg_dist2(p, q->x + 2 * q->seg[2 * s], q->x + 2 * q->seg[2 * s + 1]) >= 0.25 * h * h;
            }
            if (ok && push_pt(q, p[0], p[1]) < 0) rc = -1;
        }
    free(start), free(fill), free(bucket);
    return rc;
}

/* ---- triangulation of the points, segment recovery, the inside ---------------------------------- */

typedef struct hkey {
    int64_t key; /* directed edge a -> b: a * nv + b */
    int t;
} hkey;

static int cmp_hkey(const void *a, const void *b)
{
    int64_t x = ((const hkey *)a)->key, y = ((const hkey *)b)->key;
    return x < y ? -1 : x > y;
}

static hkey *edge_map(const dt *d)
{
    hkey *k = malloc(sizeof *k * 3 * (size_t)(d->nt ? d->nt : 1));
    if (!k) return NULL;
    for (int t = 0; t < d->nt; t++)
        for (int i = 0; i < 3; i++)
            k[3 * t + i] = (hkey){(int64_t)d->tri[3 * t + i] * d->nv + d->tri[3 * t + (i + 1) % 3], t};
    qsort(k, 3 * (size_t)d->nt, sizeof *k, cmp_hkey);
    return k;
}

static int find_he(const hkey *k, int n, const dt *d, int a, int b)
{
    hkey want = {(int64_t)a * d->nv + b, 0};
    const hkey *f = bsearch(&want, k, (size_t)n, sizeof *k, cmp_hkey);
    return f ? f->t : -1;
}

/* Insert midpoints of missing segments until every segment is an edge. */
static int recover(dt *d, pts *q, int **mapp, int *mapcap, lcem_error *err)
{
    int *map = *mapp;
    for (int round = 0; round < 40; round++) {
        hkey *k = edge_map(d);
        if (!k) return lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
        int missing = 0, ns = q->ns;
        for (int s = 0; s < ns; s++) {
            int a = map[q->seg[2 * s]], b = map[q->seg[2 * s + 1]];
            if (find_he(k, 3 * d->nt, d, a, b) >= 0) continue;
            missing++;
            const double *pa = q->x + 2 * q->seg[2 * s], *pb = q->x + 2 * q->seg[2 * s + 1];
            int m = push_pt(q, 0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]));
            if (m >= *mapcap) {
                int *nm = realloc(map, sizeof(int) * 2 * (size_t)(m + 1));
                if (nm) *mapp = map = nm, *mapcap = 2 * (m + 1);
                else m = -1;
            }
            int v = m < 0 ? -1 : insert(d, q->x + 2 * m);
            if (v < 0 || push_seg(q, m, q->seg[2 * s + 1])) {
                free(k);
                return lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
            }
            map[m] = v;
            q->seg[2 * s + 1] = m;
        }
        free(k);
        if (!missing) return 0;
    }
    return lcem_error_set(err, LCEM_ERR_NUMERIC, "polygon mesh: boundary segments could not be recovered (h too large "
                                                 "for the polygon's features?)");
}

/* triangles on the left of the segments, flood-filled without crossing one */
static int fill_inside(const dt *d, const pts *q, const int *map, char *in, lcem_error *err)
{
    hkey *k = edge_map(d);
    int *stack = malloc(sizeof(int) * (size_t)(d->nt ? d->nt : 1));
    char *wall = calloc(3 * (size_t)d->nt + 1, 1);
    if (!k || !stack || !wall) {
        free(k), free(stack), free(wall);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
    }
    memset(in, 0, (size_t)d->nt);
    int top = 0;
    for (int s = 0; s < q->ns; s++) {
        int a = map[q->seg[2 * s]], b = map[q->seg[2 * s + 1]];
        int t = find_he(k, 3 * d->nt, d, a, b), u = find_he(k, 3 * d->nt, d, b, a);
        for (int i = 0; i < 3; i++) {
            if (t >= 0 && d->tri[3 * t + (i + 1) % 3] == a && d->tri[3 * t + (i + 2) % 3] == b) wall[3 * t + i] = 1;
            if (u >= 0 && d->tri[3 * u + (i + 1) % 3] == b && d->tri[3 * u + (i + 2) % 3] == a) wall[3 * u + i] = 1;
        }
        if (t >= 0 && !in[t]) in[t] = 1, stack[top++] = t;
    }
    /* walls are indexed by the vertex opposite the edge: edge (tri[i+1], tri[i+2]) */
    while (top) {
        int t = stack[--top];
        for (int i = 0; i < 3; i++) {
            int u = d->nbr[3 * t + i];
            if (u < 0 || in[u] || wall[3 * t + i]) continue;
            in[u] = 1;
            stack[top++] = u;
        }
    }
    free(k), free(stack), free(wall);
    return 0;
}

static int triangulate(const pts *q, const double lo[2], const double hi[2], double h, dt *d, int *map, lcem_error *err)
{
    double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]), r = 10 * fmax(hi[0] - lo[0], hi[1] - lo[1]) + h;
    if (dt_grow(d, q->n + 3, 2 * q->n + 8)) return lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
    const double sx[3] = {cx - 2 * r, cx + 2 * r, cx}, sy[3] = {cy - r, cy - r, cy + 2 * r};
    for (int k = 0; k < 3; k++) d->x[2 * k] = sx[k], d->x[2 * k + 1] = sy[k];
    d->nv = 3;
    set_tri(d, 0, 0, 1, 2, -1, -1, -1);
    d->nt = 1;
    d->tol = 1e-20 * h * h;
    for (int i = 0; i < q->n; i++) {
        int before = d->nv;
        map[i] = insert(d, q->x + 2 * i);
        if (map[i] < 0) return lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
        if (d->nv == before)
            return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: two points coincide at (%g, %g) (sides touching?)",
                                  q->x[2 * i], q->x[2 * i + 1]);
    }
    return 0;
}

static int output(const dt *d, const char *in, lcem_meshgen_out *o, lcem_error *err)
{
    int *vmap = malloc(sizeof(int) * (size_t)d->nv), nv = 0, nt = 0;
    if (!vmap) return lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
    for (int v = 0; v < d->nv; v++) vmap[v] = -1;
    for (int t = 0; t < d->nt; t++)
        if (in[t]) {
            nt++;
            for (int i = 0; i < 3; i++) vmap[d->tri[3 * t + i]] = 0;
        }
    for (int v = 0; v < d->nv; v++)
        if (vmap[v] == 0) vmap[v] = nv++;
    memset(o, 0, sizeof *o);
    o->xyz = calloc(3 * (size_t)nv, sizeof(double));
    o->tri = malloc(sizeof(int) * 3 * (size_t)(nt ? nt : 1));
    if (!o->xyz || !o->tri) {
        free(vmap);
        lcem_meshgen_free(o);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
    }
    for (int v = 0; v < d->nv; v++)
        if (vmap[v] >= 0) o->xyz[3 * vmap[v]] = d->x[2 * v], o->xyz[3 * vmap[v] + 1] = d->x[2 * v + 1];
    for (int t = 0; t < d->nt; t++)
        if (in[t]) {
            for (int i = 0; i < 3; i++) o->tri[3 * o->nt + i] = vmap[d->tri[3 * t + i]];
            o->nt++;
        }
    o->nv = nv;
    free(vmap);
    return 0;
}

static int make_poly(int nouter, const double *outer, int nholes, const int *hole_n, const double *holes, poly *P,
                     lcem_error *err)
{
    if (nouter < 3 || !outer) return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: outer polygon has %d points", nouter);
    if (nholes < 0 || nholes > 10000 || (nholes && (!hole_n || !holes)))
        return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: %d holes", nholes);
    long total = nouter;
    for (int k = 0; k < nholes; k++) {
        if (hole_n[k] < 3 || hole_n[k] > 1000000)
            return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: hole %d has %d points", k, hole_n[k]);
        total += hole_n[k];
    }
    if (total > 1000000) return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: %ld corners is too many", total);
    P->n = 1 + nholes;
    P->start = malloc(sizeof(int) * (size_t)(P->n + 1));
    P->pts = malloc(sizeof(double) * 2 * (size_t)total);
    if (!P->start || !P->pts) return lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
    P->start[0] = 0;
    memcpy(P->pts, outer, sizeof(double) * 2 * (size_t)nouter);
    P->start[1] = nouter;
    if (!(signed_area(outer, nouter) > 0))
        return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: the outer polygon is clockwise or degenerate (signed "
                                                     "area %g); give its corners counter-clockwise", signed_area(outer, nouter));
    const double *hp = holes;
    for (int k = 0; k < nholes; k++) {
        int n = hole_n[k], s = P->start[k + 1];
        int ccw = signed_area(hp, n) > 0;
        for (int i = 0; i < n; i++) { /* holes clockwise: the domain on the left of every side */
            int src = ccw ? n - 1 - i : i;
            P->pts[2 * (s + i)] = hp[2 * src], P->pts[2 * (s + i) + 1] = hp[2 * src + 1];
        }
        P->start[k + 2] = s + n;
        hp += 2 * n;
    }
    int rc = check_poly(P, err);
    return rc ? rc : check_nesting(P, err);
}

int lcem_meshgen_polygon(int nouter, const double *outer, int nholes, const int *hole_n, const double *holes, double h,
                         lcem_meshgen_out *o, lcem_error *err)
{
    memset(o, 0, sizeof *o);
    if (!(h > 0) || !isfinite(h)) return lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: h = %g must be > 0", h);
    poly P = {0};
    pts q = {0};
    dt d = {.last = 0};
    int *map = NULL, mapcap = 0;
    char *in = NULL;
    int rc = make_poly(nouter, outer, nholes, hole_n, holes, &P, err);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int k = 0; !rc && k < P.start[P.n]; k++)
        for (int c = 0; c < 2; c++) lo[c] = fmin(lo[c], P.pts[2 * k + c]), hi[c] = fmax(hi[c], P.pts[2 * k + c]);
    if (!rc && signed_area(P.pts, P.start[1]) / (h * h) > 2e7)
        rc = lcem_error_set(err, LCEM_ERR_INVALID, "polygon mesh: h = %g gives more than 2e7 points; use gmsh", h);
    if (!rc && (boundary_points(&P, h, &q) || lattice_points(&P, h, lo, hi, &q)))
        rc = lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
    if (!rc) {
        mapcap = q.n + 16;
        map = malloc(sizeof(int) * (size_t)mapcap);
        if (!map) rc = lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
    }
    if (!rc) rc = triangulate(&q, lo, hi, h, &d, map, err);
    if (!rc) rc = recover(&d, &q, &map, &mapcap, err);
    if (!rc && !(in = malloc((size_t)d.nt + 1))) rc = lcem_error_set(err, LCEM_ERR_NOMEM, "polygon mesh: out of memory");
    if (!rc) rc = fill_inside(&d, &q, map, in, err);
    if (!rc) rc = output(&d, in, o, err);
    free(P.start), free(P.pts), free(q.x), free(q.seg), free(d.x), free(d.tri), free(d.nbr), free(map), free(in);
    return rc;
}
