/* core/fem/loop/loop_locate.c - reference points to elements (see loop_locate.h). */
#include "fem/loop/loop_locate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The bounding box of element e's patch control points (first two coordinates). */
static void patch_box(const lcem_loop_net *net, const double *xref, int e, double lo[2], double hi[2])
{
    const lcem_loop_patch *p = &net->patch[e];
    lo[0] = lo[1] = INFINITY;
    hi[0] = hi[1] = -INFINITY;
    for (int k = 0; k < p->nctrl; k++)
        for (int c = 0; c < 2; c++) {
            const double v = xref[3 * (size_t)p->ctrl[k] + c];
            lo[c] = fmin(lo[c], v);
            hi[c] = fmax(hi[c], v);
        }
}

/* The bucket range [b0, b1] along axis c of the interval [lo, hi]. */
static void bucket_range(const lcem_loop_locator *loc, int c, double lo, double hi, int *b0, int *b1)
{
    double a = floor((lo - loc->lo[c]) / loc->step[c]), b = floor((hi - loc->lo[c]) / loc->step[c]);
    *b0 = (int)fmax(0, fmin(a, loc->g[c] - 1));
    *b1 = (int)fmax(0, fmin(b, loc->g[c] - 1));
}

/* Each element into the buckets its patch box overlaps: count (fill = 0)
 * or fill (fill = 1, start[] then advanced and restored by the caller). */
static void bucket_pass(lcem_loop_locator *loc, int fill)
{
    for (int e = 0; e < loc->net->nelem; e++) {
        double lo[2], hi[2];
        int i0, i1, j0, j1;
        patch_box(loc->net, loc->xref, e, lo, hi);
        bucket_range(loc, 0, lo[0], hi[0], &i0, &i1);
        bucket_range(loc, 1, lo[1], hi[1], &j0, &j1);
        for (int j = j0; j <= j1; j++)
            for (int i = i0; i <= i1; i++) {
                const int b = j * loc->g[0] + i;
                if (fill) loc->elem[loc->start[b]++] = e;
                else loc->start[b + 1]++;
            }
    }
}

int lcem_loop_locator_build(lcem_loop_locator *loc, const lcem_loop_net *net, const double *xref, lcem_error *err)
{
    memset(loc, 0, sizeof *loc);
    loc->net = net;
    loc->xref = xref;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int e = 0; e < net->nelem; e++) {
        double a[2], b[2];
        patch_box(net, xref, e, a, b);
        for (int c = 0; c < 2; c++) lo[c] = fmin(lo[c], a[c]), hi[c] = fmax(hi[c], b[c]);
    }
    loc->scale = hypot(hi[0] - lo[0], hi[1] - lo[1]);
    if (!(loc->scale > 0) || !isfinite(loc->scale))
        return lcem_error_set(err, LCEM_ERR_INVALID, "locating points: the reference net has no extent");
    /* about one element per bucket: a patch then overlaps a few buckets */
    const double side = sqrt((hi[0] - lo[0]) * (hi[1] - lo[1]) / net->nelem);
    for (int c = 0; c < 2; c++) {
        const double len = fmax(hi[c] - lo[c], 1e-9 * loc->scale);
        loc->g[c] = (int)fmin(fmax(1, ceil(len / fmax(side, 1e-9 * loc->scale))), 4096);
        loc->lo[c] = lo[c];
        loc->step[c] = len / loc->g[c];
    }
    const int nb = loc->g[0] * loc->g[1];
    loc->start = calloc((size_t)nb + 1, sizeof(int));
    if (!loc->start) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %d location buckets", nb);
    bucket_pass(loc, 0);
    for (int b = 0; b < nb; b++) loc->start[b + 1] += loc->start[b];
    loc->elem = malloc(sizeof(int) * (size_t)(loc->start[nb] ? loc->start[nb] : 1));
    if (!loc->elem) {
        lcem_loop_locator_free(loc);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the location buckets");
    }
    bucket_pass(loc, 1); /* advances start[b] to the end of bucket b */
    for (int b = nb; b > 0; b--) loc->start[b] = loc->start[b - 1];
    loc->start[0] = 0;
    return LCEM_OK;
}

void lcem_loop_locator_free(lcem_loop_locator *loc)
{
    free(loc->start);
    free(loc->elem);
    memset(loc, 0, sizeof *loc);
}

/* The point of the closed unit triangle nearest (u, v) in the max-norm
 * sense used here (clamp, then onto u + v <= 1), moved 1e-12 towards the
 * centre at a vertex, where the derivatives of an extraordinary patch do
 * not exist. */
static void into_triangle(double u, double v, double *cu, double *cv)
{
    u = fmax(u, 0), v = fmax(v, 0);
    if (u + v > 1) {
        const double s = u + v;
        u /= s, v /= s;
    }
    const int vertex = (u < 1e-15 && v < 1e-15) || u > 1 - 1e-15 || v > 1 - 1e-15;
    if (vertex) u += 1e-12 * (1.0 / 3 - u), v += 1e-12 * (1.0 / 3 - v);
    *cu = u, *cv = v;
}

/* Newton's method for X(e, xi) = X from the centre of e, each iterate
 * evaluated at its nearest point of the triangle.  Returns 1 with xi if it
 * converges inside the closed triangle, 0 if the iterates stay outside it
 * (X belongs to another element) or do not converge, and a negative error
 * if the evaluation fails. */
static int solve_in(const lcem_loop_locator *loc, int e, const double X[2], double xi[2], lcem_error *err)
{
    const double tol = 1e-13 * loc->scale, slack = 1e-9;
    double u = 1.0 / 3, v = 1.0 / 3;
    int out = 0;
    for (int it = 0; it < 60; it++) {
        double cu, cv, p[3], d1[2][3];
        into_triangle(u, v, &cu, &cv);
        const int inside = u >= -slack && v >= -slack && u + v <= 1 + slack;
        out = inside ? 0 : out + 1;
        if (out >= 3) return 0; /* Newton keeps pointing out of e */
        int rc = lcem_loop_net_eval(loc->net, loc->xref, e, cu, cv, p, d1, NULL, err);
        if (rc) return rc;
        const double r0 = X[0] - p[0], r1 = X[1] - p[1];
        if (hypot(r0, r1) <= tol) {
            if (!inside) return 0;
            xi[0] = cu, xi[1] = cv;
            return 1;
        }
        /* J[a][i] = dX_a / dxi_i */
        const double J00 = d1[0][0], J01 = d1[1][0], J10 = d1[0][1], J11 = d1[1][1];
        const double det = J00 * J11 - J01 * J10;
        if (!(fabs(det) > 0) || !isfinite(det)) return 0;
        double su = (J11 * r0 - J01 * r1) / det, sv = (-J10 * r0 + J00 * r1) / det;
        const double len = hypot(su, sv);
        if (len > 0.5) su *= 0.5 / len, sv *= 0.5 / len; /* a bounded step: the map is only locally invertible */
        u = cu + su, v = cv + sv;
    }
    return 0;
}

int lcem_loop_locate(const lcem_loop_locator *loc, const double X[2], int *e, double xi[2], lcem_error *err)
{
    int i0, i1, j0, j1;
    bucket_range(loc, 0, X[0], X[0], &i0, &i1);
    bucket_range(loc, 1, X[1], X[1], &j0, &j1);
    const int outside = X[0] < loc->lo[0] || X[1] < loc->lo[1] || X[0] > loc->lo[0] + loc->g[0] * loc->step[0] ||
                        X[1] > loc->lo[1] + loc->g[1] * loc->step[1];
    if (!outside) {
        const int bk = j0 * loc->g[0] + i0;
        for (int k = loc->start[bk]; k < loc->start[bk + 1]; k++) {
            int rc = solve_in(loc, loc->elem[k], X, xi, err);
            if (rc < 0) return rc;
            if (rc) {
                *e = loc->elem[k];
                return LCEM_OK;
            }
        }
    }
    return lcem_error_set(err, LCEM_ERR_INVALID, "the reference point {%.9g, %.9g} (m) is not on the sheet (no "
                          "element's limit reference contains it)", X[0], X[1]);
}
