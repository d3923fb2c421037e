/* core/fem/loop/meshgen.c - star, disc and annulus meshes (see meshgen.h);
 * the polygon generator is in meshgen_polygon.c. */
#include "fem/loop/meshgen.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/trimesh.h"

void lcem_meshgen_free(lcem_meshgen_out *o)
{
    if (!o) return;
    free(o->xyz);
    free(o->tri);
    o->xyz = NULL;
    o->tri = NULL;
    o->nv = o->nt = 0;
}

static int alloc_out(lcem_meshgen_out *o, long nv, long nt, const char *what, lcem_error *err)
{
    memset(o, 0, sizeof *o);
    if (nv > 100000000L || nt > LCEM_TRIMESH_MAX_TRI)
        return lcem_error_set(err, LCEM_ERR_INVALID, "%s: %ld vertices / %ld triangles is too large a mesh", what,
                              nv, nt);
    o->xyz = calloc((size_t)nv * 3, sizeof(double));
    o->tri = malloc(sizeof(int) * 3 * (size_t)nt);
    if (!o->xyz || !o->tri) {
        lcem_meshgen_free(o);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "%s: out of memory for %ld triangles", what, nt);
    }
    o->nv = (int)nv;
    o->nt = 0;
    return 0;
}

static void push_tri(lcem_meshgen_out *o, int a, int b, int c)
{
    o->tri[3 * o->nt] = a;
    o->tri[3 * o->nt + 1] = b;
    o->tri[3 * o->nt + 2] = c;
    o->nt++;
}

/* ---- star: n sectors of the lattice around one vertex ------------------------ */

/* vertex (r, s, i) of the star, 0 <= i <= r (i = r is the next sector's i = 0) */
static int star_vertex(int n, int r, int s, int i)
{
    if (r == 0) return 0;
    if (i == r) s = (s + 1) % n, i = 0;
    return 1 + n * r * (r - 1) / 2 + s * r + i;
}

/* The star's connectivity: every generator built on the hexagonal lattice
 * (n = 6) shares it. */
static int star_topology(int n, int rings, lcem_meshgen_out *o, const char *what, lcem_error *err)
{
    long nv = 1 + (long)n * rings * (rings + 1) / 2, nt = (long)n * rings * rings;
    int rc = alloc_out(o, nv, nt, what, err);
    if (rc) return rc;
    for (int r = 1; r <= rings; r++)
        for (int s = 0; s < n; s++) {
            for (int i = 0; i < r; i++)
                push_tri(o, star_vertex(n, r - 1, s, i), star_vertex(n, r, s, i), star_vertex(n, r, s, i + 1));
            for (int i = 0; i + 1 < r; i++)
                push_tri(o, star_vertex(n, r - 1, s, i), star_vertex(n, r, s, i + 1),
                         star_vertex(n, r - 1, s, i + 1));
        }
    return 0;
}

int lcem_meshgen_star(int valence, int rings, double h, lcem_meshgen_out *o, lcem_error *err)
{
    if (valence < 3 || valence > LCEM_TRIMESH_MAX_VALENCE)
        return lcem_error_set(err, LCEM_ERR_INVALID, "star mesh: valence %d outside 3..%d", valence,
                              LCEM_TRIMESH_MAX_VALENCE);
    if (rings < 1 || rings > 4000)
        return lcem_error_set(err, LCEM_ERR_INVALID, "star mesh: rings = %d outside 1..4000", rings);
    if (!(h > 0) || !isfinite(h)) return lcem_error_set(err, LCEM_ERR_INVALID, "star mesh: h = %g must be > 0", h);
    int rc = star_topology(valence, rings, o, "star mesh", err);
    if (rc) return rc;
    for (int r = 1; r <= rings; r++)
        for (int s = 0; s < valence; s++)
            for (int i = 0; i < r; i++) {
                double th = 2 * M_PI * (s * r + i) / ((double)valence * r);
                double *p = o->xyz + 3 * star_vertex(valence, r, s, i);
                p[0] = r * h * cos(th);
                p[1] = r * h * sin(th);
            }
    return 0;
}

/* ---- disc: the hexagonal patch, Tutte-embedded --------------------------------- */

/* Neighbour lists (CSR) of a triangle mesh. */
static int neighbours(const lcem_meshgen_out *o, int **ptr_out, int **adj_out, lcem_error *err)
{
    int *deg = calloc((size_t)o->nv + 1, sizeof(int));
    int *adj = malloc(sizeof(int) * 6 * (size_t)o->nt);
    if (!deg || !adj) {
        free(deg);
        free(adj);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "mesh generator: out of memory");
    }
    for (int t = 0; t < o->nt; t++)
        for (int k = 0; k < 3; k++) deg[o->tri[3 * t + k] + 1] += 2;
    for (int v = 0; v < o->nv; v++) deg[v + 1] += deg[v];
    int *fill = malloc(sizeof(int) * (size_t)o->nv);
    if (!fill) {
        free(deg);
        free(adj);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "mesh generator: out of memory");
    }
    memcpy(fill, deg, sizeof(int) * (size_t)o->nv);
    /* each edge twice per triangle side it bounds; duplicates are harmless
     * for an average only if counted consistently, so keep distinct ones */
    for (int t = 0; t < o->nt; t++)
        for (int k = 0; k < 3; k++) {
            int a = o->tri[3 * t + k], b = o->tri[3 * t + (k + 1) % 3];
            int pr[2][2] = {{a, b}, {b, a}};
            for (int q = 0; q < 2; q++) {
                int v = pr[q][0], w = pr[q][1], dup = 0;
                for (int j = deg[v]; j < fill[v]; j++) dup |= adj[j] == w;
                if (!dup) adj[fill[v]++] = w;
            }
        }
    /* compact */
    int *ptr = malloc(sizeof(int) * ((size_t)o->nv + 1));
    if (!ptr) {
        free(deg);
        free(adj);
        free(fill);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "mesh generator: out of memory");
    }
    ptr[0] = 0;
    for (int v = 0; v < o->nv; v++) {
        int n = fill[v] - deg[v];
        memmove(adj + ptr[v], adj + deg[v], sizeof(int) * (size_t)n);
        ptr[v + 1] = ptr[v] + n;
    }
    free(deg);
    free(fill);
    *ptr_out = ptr;
    *adj_out = adj;
    return 0;
}

/* Solve the uniform graph Laplacian for the free vertices (fixed[v] = 0),
 * keeping the others, by conjugate gradients on both coordinates. */
static int tutte(lcem_meshgen_out *o, const char *fixed, lcem_error *err)
{
    int *ptr = NULL, *adj = NULL;
    int rc = neighbours(o, &ptr, &adj, err);
    if (rc) return rc;
    int n = o->nv;
    double *buf = malloc(sizeof(double) * 4 * (size_t)n);
    if (!buf) {
        free(ptr);
        free(adj);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "mesh generator: out of memory");
    }
    double *r = buf, *p = buf + n, *Ap = buf + 2 * n, *x = buf + 3 * n;
    for (int c = 0; c < 2 && !rc; c++) {
        /* A x = b on free vertices: deg x_v - sum_free x_w = sum_fixed x_w */
        double rr = 0, bb = 0;
        for (int v = 0; v < n; v++) {
            x[v] = fixed[v] ? o->xyz[3 * v + c] : 0.0;
            r[v] = 0;
        }
        for (int v = 0; v < n; v++) {
            if (fixed[v]) continue;
            double b = 0;
            for (int j = ptr[v]; j < ptr[v + 1]; j++)
                if (fixed[adj[j]]) b += x[adj[j]];
            r[v] = b; /* x_free = 0 initially */
            p[v] = b;
            rr += b * b;
        }
        bb = rr;
        for (int it = 0; it < 20 * n + 100 && rr > 1e-30 * bb; it++) {
            double pAp = 0;
            for (int v = 0; v < n; v++) {
                if (fixed[v]) continue;
                double s = (ptr[v + 1] - ptr[v]) * p[v];
                for (int j = ptr[v]; j < ptr[v + 1]; j++)
                    if (!fixed[adj[j]]) s -= p[adj[j]];
                Ap[v] = s;
                pAp += p[v] * s;
            }
            double al = rr / pAp, rn = 0;
            for (int v = 0; v < n; v++) {
                if (fixed[v]) continue;
                x[v] += al * p[v];
                r[v] -= al * Ap[v];
                rn += r[v] * r[v];
            }
            for (int v = 0; v < n; v++)
                if (!fixed[v]) p[v] = r[v] + rn / rr * p[v];
            rr = rn;
        }
        if (!(rr <= 1e-24 * bb)) rc = lcem_error_set(err, LCEM_ERR_NUMERIC, "Tutte embedding did not converge");
        for (int v = 0; v < n; v++)
            if (!fixed[v]) o->xyz[3 * v + c] = x[v];
    }
    free(buf);
    free(ptr);
    free(adj);
    return rc;
}

/* The disc's connectivity: the hexagonal patch of rc rings (6 rc points on
 * its last ring) and `band` rings of 6 rc points each around it, joined
 * like the annulus (staggered rings).  Every boundary vertex then has 3
 * triangles; the core's six corners become interior vertices of valence 5. */
static int disc_topology(int rc, int band, lcem_meshgen_out *o, lcem_error *err)
{
    int N = 6 * rc, ncore = 1 + 3 * rc * (rc + 1);
    long nv = ncore + (long)band * N, nt = 6L * rc * rc + 2L * band * N;
    lcem_meshgen_out core;
    int rc2 = star_topology(6, rc, &core, "disc mesh", err);
    if (rc2) return rc2;
    rc2 = alloc_out(o, nv, nt, "disc mesh", err);
    if (rc2) {
        lcem_meshgen_free(&core);
        return rc2;
    }
    memcpy(o->tri, core.tri, sizeof(int) * 3 * (size_t)core.nt);
    o->nt = core.nt;
    lcem_meshgen_free(&core);
    for (int j = 0; j < band; j++) {
        /* ring j (the core's last ring for j = 0) and ring j + 1 */
        int a0 = j == 0 ? star_vertex(6, rc, 0, 0) : ncore + (j - 1) * N, b0 = ncore + j * N;
        for (int k = 0; k < N; k++) {
            int ak = a0 + k, ak1 = a0 + (k + 1) % N, bk = b0 + k, bk1 = b0 + (k + 1) % N;
            push_tri(o, ak, bk, ak1);
            push_tri(o, ak1, bk, bk1);
        }
    }
    return 0;
}

int lcem_meshgen_disc(double R, double h, lcem_meshgen_out *o, lcem_error *err)
{
    if (!(R > 0) || !isfinite(R)) return lcem_error_set(err, LCEM_ERR_INVALID, "disc mesh: R = %g must be > 0", R);
    if (!(h > 0) || !isfinite(h) || R / h > 4000)
        return lcem_error_set(err, LCEM_ERR_INVALID, "disc mesh: h = %g must be in (R/4000, inf) (R = %g)", h, R);
    int rings = (int)ceil(R / h - 1e-9);
    if (rings < 2) rings = 2;
    /* the band's rings keep 6 rc points while the circumference grows: a
     * quarter of the rings keeps the band's elements near the core's size */
    int band = rings / 4 > 1 ? rings / 4 : 1, rc = rings - band;
    int rc2 = disc_topology(rc, band, o, err);
    if (rc2) return rc2;
    char *fixed = calloc((size_t)o->nv, 1);
    if (!fixed) {
        lcem_meshgen_free(o);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "disc mesh: out of memory");
    }
    int N = 6 * rc, b0 = o->nv - N;
    for (int k = 0; k < N; k++) {
        double th = 2 * M_PI * (k + 0.5 * band) / N;
        o->xyz[3 * (b0 + k)] = R * cos(th);
        o->xyz[3 * (b0 + k) + 1] = R * sin(th);
        fixed[b0 + k] = 1;
    }
    rc2 = tutte(o, fixed, err);
    free(fixed);
    if (rc2) lcem_meshgen_free(o);
    return rc2;
}

/* ---- annulus: conformal log-polar lattice ---------------------------------------- */

int lcem_meshgen_annulus(double R1, double R2, double h, lcem_meshgen_out *o, lcem_error *err)
{
    if (!(R1 > 0) || !(R2 > R1) || !isfinite(R2))
        return lcem_error_set(err, LCEM_ERR_INVALID, "annulus mesh: radii %g, %g must satisfy 0 < R1 < R2", R1, R2);
    if (!(h > 0) || !isfinite(h) || 2 * M_PI * R2 / h > 1e5)
        return lcem_error_set(err, LCEM_ERR_INVALID, "annulus mesh: h = %g must be in (2 pi R2 / 1e5, inf)", h);
    int N = (int)ceil(2 * M_PI * R2 / h - 1e-9);
    if (N < 6) N = 6;
    double dth = 2 * M_PI / N;
    int M = (int)lround(log(R2 / R1) / (0.5 * sqrt(3.0) * dth));
    if (M < 1) M = 1;
    if ((long)N * (M + 1) > 50000000L)
        return lcem_error_set(err, LCEM_ERR_INVALID, "annulus mesh: %d x %d vertices is too large (h = %g)", N, M + 1,
                              h);
    int rc = alloc_out(o, (long)N * (M + 1), 2L * N * M, "annulus mesh", err);
    if (rc) return rc;
    for (int j = 0; j <= M; j++) {
        double r = R1 * pow(R2 / R1, (double)j / M);
        if (j == M) r = R2;
        for (int i = 0; i < N; i++) {
            double th = dth * (i + 0.5 * j);
            o->xyz[3 * (j * N + i)] = r * cos(th);
            o->xyz[3 * (j * N + i) + 1] = r * sin(th);
        }
    }
    for (int j = 0; j < M; j++)
        for (int i = 0; i < N; i++) {
            int a = j * N + i, b = j * N + (i + 1) % N, c = (j + 1) * N + i, d = (j + 1) * N + (i + 1) % N;
            push_tri(o, a, c, b);
            push_tri(o, b, c, d);
        }
    return 0;
}
