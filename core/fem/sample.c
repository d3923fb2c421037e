/* core/fem/sample.c - fields on a lattice of the limit surface (see sample.h). */
#include "fem/sample.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/boxspline.h"

void lcem_sample_free(lcem_sample *p)
{
    free(p->X);
    free(p->x);
    free(p->normal);
    for (int f = 0; f < p->nfields; f++) free(p->data[f]);
    memset(p, 0, sizeof *p);
}

void lcem_surface_eval(const lcem_mesh *m, const double *ctrl, const double X[2], double d[6][3])
{
    double u = X[0] / m->h1, v = X[1] / m->h2;
    int ci = (int)floor(u), cj = (int)floor(v);
    if (ci < 0) ci = 0;
    if (ci > m->nx - 1) ci = m->nx - 1;
    if (cj < 0) cj = 0;
    if (cj > m->ny - 1) cj = m->ny - 1;
    double s = u - ci, t = v - cj;
    int o = t <= s ? 0 : 1;
    double N[LCEM_BS_NLOCAL], dN[LCEM_BS_NLOCAL][2], d2N[LCEM_BS_NLOCAL][3];
    int di[LCEM_BS_NLOCAL], dj[LCEM_BS_NLOCAL];
    lcem_boxspline_eval(o, s, t, N, dN, d2N);
    lcem_boxspline_offsets(o, di, dj);
    memset(d, 0, 6 * sizeof d[0]);
    for (int k = 0; k < LCEM_BS_NLOCAL; k++) {
        const double *x = ctrl + 3 * lcem_mesh_node(m, ci + di[k], cj + dj[k]);
        double w[6] = {N[k], dN[k][0] / m->h1, dN[k][1] / m->h2, d2N[k][0] / (m->h1 * m->h1),
                       d2N[k][1] / (m->h1 * m->h2), d2N[k][2] / (m->h2 * m->h2)};
        for (int r = 0; r < 6; r++)
            for (int c = 0; c < 3; c++) d[r][c] += w[r] * x[c];
    }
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

/* The arrays and the field list: displacement, then per term its energy
 * density and its own fields; first[t] is the index of term t's first own
 * field (its density is first[t] - 1). */
static int layout(const lcem_assembler *a, int sub, lcem_sample *p, int first[LCEM_MAX_TERMS], lcem_error *err)
{
    const lcem_mesh *m = a->mesh;
    p->nu = m->nx * sub + 1;
    p->nv = m->ny * sub + 1;
    p->npoints = (int64_t)p->nu * p->nv;
    p->X = malloc(sizeof(double) * 2 * (size_t)p->npoints);
    p->x = malloc(sizeof(double) * 3 * (size_t)p->npoints);
    p->normal = malloc(sizeof(double) * 3 * (size_t)p->npoints);
    if (!p->X || !p->x || !p->normal)
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %lld sample points", (long long)p->npoints);
    int rc = add_field(p, "displacement", "", 3, "m", err);
    for (int t = 0; t < a->nterms && !rc; t++) {
        rc = add_field(p, "energy_density.", a->terms[t]->label, 1, "J/m^2", err);
        first[t] = p->nfields;
        const lcem_energy_ops *o = a->terms[t]->ops;
        for (size_t k = 0; k < o->n_fields && !rc; k++) {
            char pre[80];
            snprintf(pre, sizeof pre, "%s.", a->terms[t]->label);
            rc = add_field(p, pre, o->fields[k].name, o->fields[k].ncomp, o->fields[k].unit, err);
        }
    }
    return rc;
}

/* The FIELD2 values of term tm at the quadrature point of element e
 * nearest to X (the scene stores them per quadrature point), or NULL. */
static const double *nearest_field(const lcem_assembler *a, const lcem_term *tm, int64_t e, int ci, int cj,
                                   const double X[2])
{
    if (!tm->field) return NULL;
    const lcem_mesh *m = a->mesh;
    const int nq = a->tab->nq;
    const double *Xr = a->tab->X + (size_t)(e & 1) * nq * 2;
    int best = 0;
    double bd = INFINITY;
    for (int q = 0; q < nq; q++) {
        double dx = ci * m->h1 + Xr[2 * q] - X[0], dy = cj * m->h2 + Xr[2 * q + 1] - X[1];
        if (dx * dx + dy * dy < bd) {
            bd = dx * dx + dy * dy;
            best = q;
        }
    }
    return tm->field + ((size_t)e * nq + best) * tm->nfield;
}

/* Every term's density and fields at sample point pt with primal blocks P. */
static int sample_terms(const lcem_assembler *a, lcem_sample *p, const int first[LCEM_MAX_TERMS], int64_t pt,
                        int64_t e, int ci, int cj, double P[12], const double X[2], lcem_error *err)
{
    double u[16], eig[4], w, fvals[64];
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
            .field = nearest_field(a, tm, e, ci, cj, X),
            .eig = (ops->inputs & LCEM_IN_EIG) ? eig : NULL,
            .F = P + 3,
            .normal = p->normal + 3 * pt,
        };
        lcem_qp_out out = {.w = &w, .dw = NULL, .d2w = NULL};
        int rc = ops->eval(tm->state, &d, &out, err);
        if (rc < 0) return rc;
        p->data[first[t] - 1][pt] = w;
        if (!ops->n_fields || !ops->eval_fields) continue;
        if ((rc = ops->eval_fields(tm->state, &d, fvals, err)) < 0) return rc;
        int off = 0;
        for (size_t k = 0; k < ops->n_fields; k++) {
            int f = first[t] + (int)k, nc = p->ncomp[f];
            for (int c = 0; c < nc; c++) p->data[f][(size_t)pt * nc + c] = fvals[off + c];
            off += nc;
        }
    }
    return 0;
}

/* Sample point (iu, jv): position, normal, displacement, then the terms. */
static int sample_point(const lcem_assembler *a, const double *x, int sub, lcem_sample *p,
                        const int first[LCEM_MAX_TERMS], int iu, int jv, lcem_error *err)
{
    const lcem_mesh *m = a->mesh;
    double W[12 * LCEM_NBLOCK], P[12], nrm[3];
    int64_t pt = (int64_t)jv * p->nu + iu;
    int ci = iu / sub, cj = jv / sub;
    if (ci >= m->nx) ci = m->nx - 1;
    if (cj >= m->ny) cj = m->ny - 1;
    double sl = (double)iu / sub - ci, tl = (double)jv / sub - cj, J;
    int o = tl <= sl ? 0 : 1;
    int64_t e = 2 * ((int64_t)cj * m->nx + ci) + o, nodes[12];
    lcem_mesh_patch(m, e, nodes);
    int rc = lcem_tables_weights(m, o, sl, tl, NULL, W, &J, e, err);
    if (rc) return rc;
    memset(P, 0, sizeof P);
    for (int k = 0; k < 12; k++)
        for (int b = 0; b < LCEM_NBLOCK; b++)
            for (int c = 0; c < 3; c++) P[3 * b + c] += W[4 * k + b] * x[3 * nodes[k] + c];
    double X[2] = {iu * m->h1 / sub, jv * m->h2 / sub};
    memcpy(p->X + 2 * pt, X, sizeof X);
    memcpy(p->x + 3 * pt, P, 3 * sizeof(double));
    nrm[0] = P[4] * P[8] - P[5] * P[7];
    nrm[1] = P[5] * P[6] - P[3] * P[8];
    nrm[2] = P[3] * P[7] - P[4] * P[6];
    double l = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    for (int c = 0; c < 3; c++) p->normal[3 * pt + c] = l > 0 ? nrm[c] / l : 0;
    p->data[0][3 * pt] = P[0] - X[0];
    p->data[0][3 * pt + 1] = P[1] - X[1];
    p->data[0][3 * pt + 2] = P[2];
    return sample_terms(a, p, first, pt, e, ci, cj, P, X, err);
}

int lcem_sample_surface(const lcem_assembler *a, const double *x, int sub, lcem_sample *p, lcem_error *err)
{
    memset(p, 0, sizeof *p);
    if (sub < 1 || sub > 16) return lcem_error_set(err, LCEM_ERR_INVALID, "sampling %d points per cell: use 1 .. 16", sub);
    if (!a->tab->flat) return lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "sampling a curved reference is not supported");
    int first[LCEM_MAX_TERMS];
    int rc = layout(a, sub, p, first, err);
    for (int jv = 0; jv < p->nv && !rc; jv++)
        for (int iu = 0; iu < p->nu && !rc; iu++) rc = sample_point(a, x, sub, p, first, iu, jv, err);
    if (rc < 0) {
        lcem_sample_free(p);
        return rc;
    }
    return LCEM_OK;
}
