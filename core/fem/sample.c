/* core/fem/sample.c - fields on the limit surface at lattice or arbitrary
 * reference points (see sample.h). */
#include "fem/sample.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/boxspline.h"
#include "lcem/tensor2.h"

void lcem_sample_free(lcem_sample *p)
{
    free(p->X);
    free(p->x);
    free(p->normal);
    for (int f = 0; f < p->nfields; f++) free(p->data[f]);
    free(p->tri);
    memset(p, 0, sizeof *p);
}

/* Where a sample point lies: its element and local coordinates. */
typedef struct locus {
    int ci, cj, o;
    double s, t;
    int64_t e;
} locus;

static void locus_finish(const lcem_mesh *m, locus *L)
{
    L->o = L->t <= L->s ? 0 : 1;
    L->e = 2 * ((int64_t)L->cj * m->nx + L->ci) + L->o;
}

/* The lattice point (iu, jv) of `sub` points per cell edge. */
static void locate_lattice(const lcem_mesh *m, int sub, int iu, int jv, locus *L)
{
    L->ci = iu / sub, L->cj = jv / sub;
    if (L->ci >= m->nx) L->ci = m->nx - 1;
    if (L->cj >= m->ny) L->cj = m->ny - 1;
    L->s = (double)iu / sub - L->ci, L->t = (double)jv / sub - L->cj;
    locus_finish(m, L);
}

/* Cell coordinate u = X / h, snapped (if asked) to a grid line within
 * round-off so that a point given on a node or an edge lands where the
 * lattice would put it. */
static double cell_coord(double X, double h, int snap)
{
    double u = X / h, r = round(u);
    return snap && fabs(u - r) <= 1e-12 * fmax(1.0, fabs(u)) ? r : u;
}

/* An arbitrary reference point (outside the rectangle: the nearest cell). */
static void locate_point(const lcem_mesh *m, const double X[2], int snap, locus *L)
{
    double u = cell_coord(X[0], m->h1, snap), v = cell_coord(X[1], m->h2, snap);
    L->ci = (int)floor(u), L->cj = (int)floor(v);
    if (L->ci < 0) L->ci = 0;
    if (L->ci > m->nx - 1) L->ci = m->nx - 1;
    if (L->cj < 0) L->cj = 0;
    if (L->cj > m->ny - 1) L->cj = m->ny - 1;
    L->s = u - L->ci, L->t = v - L->cj;
    locus_finish(m, L);
}

/* Position and derivatives (as lcem_surface_eval) at a located point. */
static void surface_at(const lcem_mesh *m, const double *ctrl, const locus *L, double d[6][3])
{
    double N[LCEM_BS_NLOCAL], dN[LCEM_BS_NLOCAL][2], d2N[LCEM_BS_NLOCAL][3];
    int di[LCEM_BS_NLOCAL], dj[LCEM_BS_NLOCAL];
    lcem_boxspline_eval(L->o, L->s, L->t, N, dN, d2N);
    lcem_boxspline_offsets(L->o, di, dj);
    memset(d, 0, 6 * sizeof d[0]);
    for (int k = 0; k < LCEM_BS_NLOCAL; k++) {
        const double *x = ctrl + 3 * lcem_mesh_node(m, L->ci + di[k], L->cj + dj[k]);
        double w[6] = {N[k], dN[k][0] / m->h1, dN[k][1] / m->h2, d2N[k][0] / (m->h1 * m->h1),
                       d2N[k][1] / (m->h1 * m->h2), d2N[k][2] / (m->h2 * m->h2)};
        for (int r = 0; r < 6; r++)
            for (int c = 0; c < 3; c++) d[r][c] += w[r] * x[c];
    }
}

void lcem_surface_eval(const lcem_mesh *m, const double *ctrl, const double X[2], double d[6][3])
{
    locus L;
    /* no snapping: callers (refinement, transfers) want the plain
     * polynomial piece of floor(X / h) */
    locate_point(m, X, 0, &L);
    surface_at(m, ctrl, &L, d);
}

int lcem_sample_field(const lcem_sample *p, const char *name)
{
    for (int f = 0; f < p->nfields; f++)
        if (!strcmp(p->names[f], name)) return f;
    return -1;
}

static int add_field(lcem_sample *p, const char *a, const char *b, int ncomp, const char *unit, lcem_error *err)
{
    if (p->nfields >= LCEM_SAMPLE_MAX_FIELDS)
        return lcem_error_set(err, LCEM_ERR_INVALID, "more than %d output fields", LCEM_SAMPLE_MAX_FIELDS);
    int f = p->nfields++;
    snprintf(p->names[f], sizeof p->names[f], "%s%s", a, b);
    snprintf(p->units[f], sizeof p->units[f], "%s", unit ? unit : "");
    p->ncomp[f] = ncomp;
    p->data[f] = calloc((size_t)p->npoints * ncomp, sizeof(double));
    if (!p->data[f]) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for output fields");
    return LCEM_OK;
}

typedef lcem_sample_ix layout_ix;

static const struct {
    const char *name;
    int ncomp;
    const char *unit;
} kinematic_fields[] = {
    {"F", 6, "1"}, {"C", 3, "1"}, {"stretches", 2, "1"}, {"curvatures", 2, "1/m"},
    {"mean_curvature", 1, "1/m"}, {"gaussian_curvature", 1, "1/m^2"},
};
enum { K_F, K_C, K_STRETCH, K_CURV, K_MEAN, K_GAUSS, K_COUNT };

/* The arrays for n points and the field list: displacement, the kinematic
 * fields, then per term its energy density and its own fields. */
static int layout(const lcem_assembler *a, int64_t n, unsigned what, lcem_sample *p, layout_ix *ix, lcem_error *err)
{
    p->npoints = n;
    p->X = malloc(sizeof(double) * 2 * (size_t)n);
    p->x = malloc(sizeof(double) * 3 * (size_t)n);
    p->normal = malloc(sizeof(double) * 3 * (size_t)n);
    if (!p->X || !p->x || !p->normal)
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %lld sample points", (long long)n);
    ix->what = what;
    int rc = add_field(p, "displacement", "", 3, "m", err);
    ix->kin = p->nfields;
    for (int k = 0; k < K_COUNT && !rc && (what & LCEM_SAMPLE_KINEMATICS); k++)
        rc = add_field(p, kinematic_fields[k].name, "", kinematic_fields[k].ncomp, kinematic_fields[k].unit, err);
    for (int t = 0; t < a->nterms && !rc && (what & LCEM_SAMPLE_TERMS); t++) {
        rc = add_field(p, "energy_density.", a->terms[t]->label, 1, "J/m^2", err);
        ix->first[t] = p->nfields;
        const lcem_energy_ops *o = a->terms[t]->ops;
        for (size_t k = 0; k < o->n_fields && !rc; k++) {
            char pre[80];
            snprintf(pre, sizeof pre, "%s.", a->terms[t]->label);
            rc = add_field(p, pre, o->fields[k].name, o->fields[k].ncomp, o->fields[k].unit, err);
        }
    }
    return rc;
}

/* The field parameters' values of term tm at the quadrature point of
 * element L->e nearest to X (the scene stores them per quadrature point),
 * or NULL. */
static const double *nearest_field(const lcem_assembler *a, const lcem_term *tm, const locus *L, const double X[2])
{
    if (!tm->field) return NULL;
    const lcem_mesh *m = a->mesh;
    const int nq = a->tab->nq;
    const double *Xr = a->tab->X + (size_t)(L->e & 1) * nq * 2;
    int best = 0;
    double bd = INFINITY;
    for (int q = 0; q < nq; q++) {
        double dx = L->ci * m->h1 + Xr[2 * q] - X[0], dy = L->cj * m->h2 + Xr[2 * q + 1] - X[1];
        if (dx * dx + dy * dy < bd) {
            bd = dx * dx + dy * dy;
            best = q;
        }
    }
    return tm->field + ((size_t)L->e * nq + best) * tm->nfield;
}

/* Every term's density and fields at sample point pt with primal blocks P. */
static int sample_terms(const lcem_assembler *a, lcem_sample *p, const layout_ix *ix, int64_t pt,
                        const double *const *rows, const double P[LCEM_NPRIMAL], const double X[2], lcem_error *err)
{
    double u[24], eig[4], w, fvals[64];
    for (int t = 0; t < a->nterms; t++) {
        const lcem_term *tm = a->terms[t];
        const lcem_energy_ops *ops = tm->ops;
        lcem_assembly_pack(ops->inputs, P, u, eig);
        lcem_qp_data d = {
            .n = 1,
            .nin = tm->nin,
            .u = u,
            .X = X,
            .nfield = tm->nfield,
            .field = rows[t],
            .eig = (ops->inputs & LCEM_IN_EIG) ? eig : NULL,
            .F = P + 3,
            .normal = p->normal + 3 * pt,
        };
        lcem_qp_out out = {.w = &w, .dw = NULL, .d2w = NULL};
        int rc = ops->eval(tm->state, &d, &out, err);
        if (rc < 0) return rc;
        const int first = ix->first[t];
        p->data[first - 1][pt] = w;
        if (!ops->n_fields || !ops->eval_fields) continue;
        if ((rc = ops->eval_fields(tm->state, &d, fvals, err)) < 0) return rc;
        int off = 0;
        for (size_t k = 0; k < ops->n_fields; k++) {
            int f = first + (int)k, nc = p->ncomp[f];
            for (int c = 0; c < nc; c++) p->data[f][(size_t)pt * nc + c] = fvals[off + c];
            off += nc;
        }
    }
    return 0;
}

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Fbar, Cbar, the stretches and the curvatures at sample point pt (flat
 * reference: the first fundamental form is Cbar, the second b_ab =
 * x,ab . normal). */
static void sample_kinematics(lcem_sample *p, int kin, int64_t pt, const double P[12], const double d[6][3])
{
    double c[3], l1, l2, e[2];
    const double *nrm = p->normal + 3 * pt;
    memcpy(p->data[kin + K_F] + 6 * pt, P + 3, 6 * sizeof(double));
    c[0] = dot3(P + 3, P + 3), c[1] = dot3(P + 6, P + 6), c[2] = dot3(P + 3, P + 6);
    memcpy(p->data[kin + K_C] + 3 * pt, c, sizeof c);
    lcem_sym2_eig(c, &l1, &l2, e);
    p->data[kin + K_STRETCH][2 * pt] = sqrt(fmax(l1, 0.0));
    p->data[kin + K_STRETCH][2 * pt + 1] = sqrt(fmax(l2, 0.0));
    const double b11 = dot3(d[3], nrm), b12 = dot3(d[4], nrm), b22 = dot3(d[5], nrm);
    const double detc = c[0] * c[1] - c[2] * c[2];
    double H = NAN, K = NAN, k1 = NAN, k2 = NAN;
    if (detc > 0 && dot3(nrm, nrm) > 0) {
        H = (c[0] * b22 - 2.0 * c[2] * b12 + c[1] * b11) / (2.0 * detc);
        K = (b11 * b22 - b12 * b12) / detc;
        const double r = sqrt(fmax(H * H - K, 0.0));
        k1 = H + r, k2 = H - r;
    }
    p->data[kin + K_CURV][2 * pt] = k1;
    p->data[kin + K_CURV][2 * pt + 1] = k2;
    p->data[kin + K_MEAN][pt] = H;
    p->data[kin + K_GAUSS][pt] = K;
}

/* Sample point pt at L (reference point X): position, normal,
 * displacement, then what ix asks for. */
static int sample_point(const lcem_assembler *a, const double *x, lcem_sample *p, const layout_ix *ix, int64_t pt,
                        const locus *L, const double X[2], lcem_error *err)
{
    const lcem_mesh *m = a->mesh;
    double W[12 * LCEM_NBLOCK], W2[12 * LCEM_NBLOCK2], P[LCEM_NPRIMAL], J;
    int64_t nodes[12];
    lcem_mesh_patch(m, L->e, nodes);
    int rc = lcem_tables_weights(m, L->o, L->s, L->t, NULL, W, W2, &J, L->e, err);
    if (rc) return rc;
    memset(P, 0, sizeof P);
    for (int k = 0; k < 12; k++) {
        for (int b = 0; b < LCEM_NBLOCK; b++)
            for (int c = 0; c < 3; c++) P[3 * b + c] += W[4 * k + b] * x[3 * nodes[k] + c];
        for (int b = 0; b < LCEM_NBLOCK2; b++) /* x_11, x_12, x_22 (LCEM_IN_D2X) */
            for (int c = 0; c < 3; c++)
                P[3 * (LCEM_NBLOCK + b) + c] += W2[LCEM_NBLOCK2 * k + b] * x[3 * nodes[k] + c];
    }
    double d[6][3] = {{0}};
    if (ix->what & LCEM_SAMPLE_KINEMATICS) surface_at(a->mesh, x, L, d);
    const double *rows[LCEM_MAX_TERMS];
    for (int t = 0; t < a->nterms && (ix->what & LCEM_SAMPLE_TERMS); t++) rows[t] = nearest_field(a, a->terms[t], L, X);
    return lcem_sample_put(a, p, ix, pt, X, P, (const double(*)[3])(d + 3), rows, err);
}

int lcem_sample_layout(const lcem_assembler *a, int64_t n, unsigned what, lcem_sample *p, lcem_sample_ix *ix,
                       lcem_error *err)
{
    return layout(a, n, what, p, ix, err);
}

int lcem_sample_put(const lcem_assembler *a, lcem_sample *p, const lcem_sample_ix *ix, int64_t pt, const double X[2],
                    const double P[LCEM_NPRIMAL], const double d2[3][3], const double *const *rows, lcem_error *err)
{
    double nrm[3];
    memcpy(p->X + 2 * pt, X, 2 * sizeof(double));
    memcpy(p->x + 3 * pt, P, 3 * sizeof(double));
    nrm[0] = P[4] * P[8] - P[5] * P[7];
    nrm[1] = P[5] * P[6] - P[3] * P[8];
    nrm[2] = P[3] * P[7] - P[4] * P[6];
    double l = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    for (int c = 0; c < 3; c++) p->normal[3 * pt + c] = l > 0 ? nrm[c] / l : 0;
    p->data[0][3 * pt] = P[0] - X[0];
    p->data[0][3 * pt + 1] = P[1] - X[1];
    p->data[0][3 * pt + 2] = P[2];
    if (ix->what & LCEM_SAMPLE_KINEMATICS) {
        double d[6][3];
        memcpy(d, P, 9 * sizeof(double));
        memcpy(d[3], d2, 9 * sizeof(double));
        sample_kinematics(p, ix->kin, pt, P, d);
    }
    return (ix->what & LCEM_SAMPLE_TERMS) ? sample_terms(a, p, ix, pt, rows, P, X, err) : 0;
}

static int check_flat(const lcem_assembler *a, lcem_error *err)
{
    return a->tab->flat ? 0 : lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "sampling a curved reference is not supported");
}

int lcem_sample_lattice(const lcem_assembler *a, const double *x, int sub, unsigned what, lcem_sample *p,
                        lcem_error *err)
{
    memset(p, 0, sizeof *p);
    if (sub < 1 || sub > LCEM_SAMPLE_MAX_SUB)
        return lcem_error_set(err, LCEM_ERR_INVALID, "sampling %d points per cell: use 1 .. %d", sub, LCEM_SAMPLE_MAX_SUB);
    int rc = check_flat(a, err);
    if (rc) return rc;
    const lcem_mesh *m = a->mesh;
    layout_ix ix;
    p->nu = m->nx * sub + 1;
    p->nv = m->ny * sub + 1;
    rc = layout(a, (int64_t)p->nu * p->nv, what, p, &ix, err);
    for (int jv = 0; jv < p->nv && !rc; jv++)
        for (int iu = 0; iu < p->nu && !rc; iu++) {
            locus L;
            locate_lattice(m, sub, iu, jv, &L);
            const double X[2] = {iu * m->h1 / sub, jv * m->h2 / sub};
            rc = sample_point(a, x, p, &ix, (int64_t)jv * p->nu + iu, &L, X, err);
        }
    if (rc < 0) lcem_sample_free(p);
    return rc < 0 ? rc : LCEM_OK;
}

int lcem_sample_surface(const lcem_assembler *a, const double *x, int sub, lcem_sample *p, lcem_error *err)
{
    return lcem_sample_lattice(a, x, sub, LCEM_SAMPLE_TERMS, p, err);
}

int lcem_sample_points(const lcem_assembler *a, const double *x, const double *X, int64_t n, unsigned what,
                       lcem_sample *p, lcem_error *err)
{
    memset(p, 0, sizeof *p);
    const lcem_mesh *m = a->mesh;
    const double l1 = m->nx * m->h1, l2 = m->ny * m->h2;
    if (n < 1 || n > INT32_MAX) return lcem_error_set(err, LCEM_ERR_INVALID, "sampling %lld points", (long long)n);
    for (int64_t k = 0; k < n; k++)
        if (!(X[2 * k] >= 0 && X[2 * k] <= l1 && X[2 * k + 1] >= 0 && X[2 * k + 1] <= l2))
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "sample point %lld at X = (%g, %g) m is outside the sheet [0, %g] x [0, %g] m",
                                  (long long)k, X[2 * k], X[2 * k + 1], l1, l2);
    int rc = check_flat(a, err);
    if (rc) return rc;
    layout_ix ix;
    p->nu = (int)n;
    p->nv = 1;
    rc = layout(a, n, what, p, &ix, err);
    for (int64_t k = 0; k < n && !rc; k++) {
        locus L;
        locate_point(m, X + 2 * k, 1, &L);
        rc = sample_point(a, x, p, &ix, k, &L, X + 2 * k, err);
    }
    if (rc < 0) lcem_sample_free(p);
    return rc < 0 ? rc : LCEM_OK;
}
