/* core/fem/sample.c - fields on a lattice of the limit surface (see sample.h). */
#include "fem/sample.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/boxspline.h"
#include "scene/scene_impl.h"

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

int lcem_scene_sample(lcem_scene *s, int sub, lcem_sample *p, lcem_error *err)
{
    memset(p, 0, sizeof *p);
    if (sub < 1 || sub > 16) return lcem_error_set(err, LCEM_ERR_INVALID, "sampling %d points per cell: use 1 .. 16", sub);
    const lcem_mesh *m = &s->mesh;
    if (!s->tab.flat) return lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "sampling a curved reference is not supported");
    p->nu = m->nx * sub + 1;
    p->nv = m->ny * sub + 1;
    p->npoints = (int64_t)p->nu * p->nv;
    p->X = malloc(sizeof(double) * 2 * (size_t)p->npoints);
    p->x = malloc(sizeof(double) * 3 * (size_t)p->npoints);
    p->normal = malloc(sizeof(double) * 3 * (size_t)p->npoints);
    if (!p->X || !p->x || !p->normal) {
        lcem_sample_free(p);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %lld sample points", (long long)p->npoints);
    }
    int rc = add_field(p, "displacement", "", 3, "m", err);
    int first_term_field[LCEM_MAX_TERMS];
    for (int t = 0; t < s->nterms && !rc; t++) {
        rc = add_field(p, "energy_density.", s->terms[t]->label, 1, "J/m^2", err);
        first_term_field[t] = p->nfields;
        const lcem_energy_ops *o = s->terms[t]->ops;
        for (size_t k = 0; k < o->n_fields && !rc; k++) {
            char pre[80];
            snprintf(pre, sizeof pre, "%s.", s->terms[t]->label);
            rc = add_field(p, pre, o->fields[k].name, o->fields[k].ncomp, o->fields[k].unit, err);
        }
    }
    if (rc) {
        lcem_sample_free(p);
        return rc;
    }
    const int nq = s->tab.nq;
    double W[12 * LCEM_NBLOCK], P[12], u[16], eig[4], w, fvals[64], nrm[3];
    for (int jv = 0; jv < p->nv && !rc; jv++)
        for (int iu = 0; iu < p->nu && !rc; iu++) {
            int64_t pt = (int64_t)jv * p->nu + iu;
            int ci = iu / sub, cj = jv / sub;
            if (ci >= m->nx) ci = m->nx - 1;
            if (cj >= m->ny) cj = m->ny - 1;
            double sl = (double)iu / sub - ci, tl = (double)jv / sub - cj, J;
            int o = tl <= sl ? 0 : 1;
            int64_t e = 2 * ((int64_t)cj * m->nx + ci) + o, nodes[12];
            lcem_mesh_patch(m, e, nodes);
            if ((rc = lcem_tables_weights(m, o, sl, tl, NULL, W, &J, e, err))) break;
            memset(P, 0, sizeof P);
            for (int k = 0; k < 12; k++)
                for (int b = 0; b < LCEM_NBLOCK; b++)
                    for (int c = 0; c < 3; c++) P[3 * b + c] += W[4 * k + b] * s->x[3 * nodes[k] + c];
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
            /* per-point field values of FIELD2 parameters: the nearest
             * quadrature point's (the scene stores them per quadrature point) */
            for (int t = 0; t < s->nterms && !rc; t++) {
                const lcem_term *tm = s->terms[t];
                const lcem_energy_ops *ops = tm->ops;
                lcem_assembly_pack(ops->inputs, P, u, eig);
                const double *fld = NULL;
                if (tm->field) {
                    const double *Xr = s->tab.X + (size_t)(e & 1) * nq * 2;
                    int best = 0;
                    double bd = INFINITY;
                    for (int q = 0; q < nq; q++) {
                        double dx = ci * m->h1 + Xr[2 * q] - X[0], dy = cj * m->h2 + Xr[2 * q + 1] - X[1];
                        if (dx * dx + dy * dy < bd) {
                            bd = dx * dx + dy * dy;
                            best = q;
                        }
                    }
                    fld = tm->field + ((size_t)e * nq + best) * tm->nfield;
                }
                lcem_qp_data d = {1, tm->nin, u, X, tm->nfield, fld, (ops->inputs & LCEM_IN_EIG) ? eig : NULL, P + 3, p->normal + 3 * pt};
                lcem_qp_out out = {&w, NULL, NULL};
                if ((rc = ops->eval(tm->state, &d, &out, err)) < 0) break;
                p->data[first_term_field[t] - 1][pt] = w;
                if (ops->n_fields && ops->eval_fields) {
                    if ((rc = ops->eval_fields(tm->state, &d, fvals, err)) < 0) break;
                    int off = 0;
                    for (size_t k = 0; k < ops->n_fields; k++) {
                        int f = first_term_field[t] + (int)k, nc = p->ncomp[f];
                        for (int c = 0; c < nc; c++) p->data[f][(size_t)pt * nc + c] = fvals[off + c];
                        off += nc;
                    }
                }
            }
        }
    if (rc < 0) {
        lcem_sample_free(p);
        return rc;
    }
    return LCEM_OK;
}
