/* core/scene/scene.c - set-up and evaluation of a scene (see scene.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fem/mass.h"
#include "scene/scene_impl.h"

static int alloc_fail(lcem_error *err, const char *what)
{
    return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %s", what);
}

int lcem_scene_create(lcem_scene **out, const lcem_scene_opts *opts, lcem_error *err)
{
    *out = NULL;
    lcem_scene *s = calloc(1, sizeof *s);
    if (!s) return alloc_fail(err, "a scene");
    s->opts = *opts;
    int rc = lcem_mesh_init(&s->mesh, opts->size[0], opts->size[1], opts->cells[0], opts->cells[1], err);
    if (!rc) rc = lcem_quadrature_triangle(opts->quad_degree, &s->rule, err);
    if (!rc && !(opts->stress_scale >= 0 && isfinite(opts->stress_scale)))
        rc = lcem_error_set(err, LCEM_ERR_INVALID, "stress_scale = %g N/m must be finite and >= 0",
                            opts->stress_scale);
    if (!rc && (opts->threads < 0 || opts->threads > 64))
        rc = lcem_error_set(err, LCEM_ERR_INVALID, "threads = %d must be in [0, 64]", opts->threads);
    if (rc) {
        free(s);
        return rc;
    }
    s->threads = opts->threads;
    if (s->threads == 0) {
        long n = sysconf(_SC_NPROCESSORS_ONLN);
        s->threads = n < 1 ? 1 : (n > 64 ? 64 : (int)n);
    }
    const lcem_mesh *m = &s->mesh;
    size_t nf = 3 * (size_t)m->nnodes;
    s->x = malloc(sizeof(double) * nf);
    s->xref = malloc(sizeof(double) * nf);
    s->gx = malloc(sizeof(double) * nf);
    s->xs = malloc(sizeof(double) * nf);
    s->lumped = malloc(sizeof(double) * (size_t)m->nnodes);
    if (!s->x || !s->xref || !s->gx || !s->xs || !s->lumped) {
        lcem_scene_destroy(&s);
        return alloc_fail(err, "the control points");
    }
    for (int j = -1; j <= m->ny + 1; j++)
        for (int i = -1; i <= m->nx + 1; i++) {
            int64_t n = lcem_mesh_node(m, i, j);
            s->xref[3 * n] = i * m->h1;
            s->xref[3 * n + 1] = j * m->h2;
            s->xref[3 * n + 2] = 0;
        }
    memcpy(s->x, s->xref, sizeof(double) * nf);
    rc = lcem_tables_build(&s->tab, m, &s->rule, NULL, err);
    if (rc) {
        lcem_scene_destroy(&s);
        return rc;
    }
    lcem_mass_lumped(m, &s->tab, s->lumped);
    *out = s;
    return LCEM_OK;
}

static void term_free(lcem_term *t)
{
    if (!t) return;
    if (t->state && t->ops->destroy) t->ops->destroy(t->state);
    free(t->values);
    free(t->field);
    free(t);
}

static void drop_map(lcem_scene *s)
{
    if (s->have_red) lcem_reduced_free(&s->red);
    if (s->have_map) lcem_dofmap_free(&s->map);
    free(s->mass_red);
    s->mass_red = NULL;
    s->have_red = s->have_map = 0;
}

void lcem_scene_destroy(lcem_scene **ps)
{
    lcem_scene *s = ps ? *ps : NULL;
    if (!s) return;
    for (int t = 0; t < s->nterms; t++) term_free(s->terms[t]);
    drop_map(s);
    if (s->have_pat) lcem_pattern_free(&s->pat);
    lcem_tables_free(&s->tab);
    free(s->x);
    free(s->xref);
    free(s->gx);
    free(s->xs);
    free(s->lumped);
    free(s->hfull);
    free(s);
    *ps = NULL;
}

void lcem_scene_assembler(lcem_scene *s, lcem_assembler *a)
{
    a->mesh = &s->mesh;
    a->tab = &s->tab;
    a->pat = s->have_pat ? &s->pat : NULL;
    a->terms = s->terms;
    a->nterms = s->nterms;
    a->threads = s->threads;
}

/* ---- terms ------------------------------------------------------------------ */

/* Fill t->field from the FIELD2 callbacks (NULL entries: constants). */
static int eval_fields(lcem_scene *s, lcem_term *t, const lcem_field_fn *fields, void *const *ud,
                       lcem_error *err)
{
    const lcem_energy_ops *ops = t->ops;
    int nfield = 0, anyfn = 0;
    for (size_t k = 0; k < ops->n_params; k++)
        if (ops->params[k].type == LCEM_PARAM_FIELD2) {
            nfield += 2;
            if (fields && fields[k]) anyfn = 1;
        }
    t->nfield = nfield;
    free(t->field);
    t->field = NULL;
    (void)anyfn;
    if (!nfield) return LCEM_OK;
    /* always per point, constants replicated: one contract for kernels */
    const lcem_mesh *m = &s->mesh;
    const int nq = s->tab.nq;
    t->field = malloc(sizeof(double) * (size_t)m->nelem * nq * nfield);
    if (!t->field) return alloc_fail(err, "parameter fields");
    for (int64_t e = 0; e < m->nelem; e++) {
        int ci, cj, o;
        lcem_mesh_element(m, e, &ci, &cj, &o);
        const double *Xr = s->tab.X + (size_t)lcem_tables_class(&s->tab, e) * nq * 2;
        for (int q = 0; q < nq; q++) {
            double X[2] = {ci * m->h1 + Xr[2 * q], cj * m->h2 + Xr[2 * q + 1]};
            double *dst = t->field + ((size_t)e * nq + q) * nfield;
            int f = 0;
            for (size_t k = 0; k < ops->n_params; k++) {
                const lcem_param_spec *p = &ops->params[k];
                if (p->type != LCEM_PARAM_FIELD2) continue;
                double v[2] = {t->values[k].v[0], t->values[k].v[1]};
                if (fields && fields[k]) {
                    int rc = fields[k](ud ? ud[k] : NULL, X, v, err);
                    if (rc < 0) {
                        lcem_error_prefix(err, "parameter '%s' of '%s' at X = (%g, %g): ", p->key, t->label, X[0], X[1]);
                        return rc;
                    }
                    if (!isfinite(v[0]) || !isfinite(v[1]))
                        return lcem_error_set(err, LCEM_ERR_INVALID,
                                              "parameter '%s' of '%s' at X = (%g, %g) is (%g, %g): not finite",
                                              p->key, t->label, X[0], X[1], v[0], v[1]);
                    if (p->flags & LCEM_PARAM_UNIT_VEC) {
                        double l = hypot(v[0], v[1]);
                        if (!(l > 0))
                            return lcem_error_set(err, LCEM_ERR_INVALID,
                                                  "parameter '%s' of '%s' at X = (%g, %g) is the zero vector; a direction is needed",
                                                  p->key, t->label, X[0], X[1]);
                        v[0] /= l;
                        v[1] /= l;
                    }
                }
                dst[f++] = v[0];
                dst[f++] = v[1];
            }
        }
    }
    return LCEM_OK;
}

static int term_setup(lcem_scene *s, lcem_term *t, const lcem_param_value *values, const lcem_field_fn *fields,
                      void *const *ud, lcem_error *err)
{
    const lcem_energy_ops *ops = t->ops;
    lcem_param_value *v = malloc(sizeof *v * (ops->n_params ? ops->n_params : 1));
    if (!v) return alloc_fail(err, "term parameters");
    if (ops->n_params) memcpy(v, values, sizeof *v * ops->n_params);
    void *state = NULL;
    int rc = ops->create(&state, v, err);
    if (rc < 0) {
        free(v);
        lcem_error_prefix(err, "energy term '%s': ", t->label);
        return rc;
    }
    if (t->state) ops->destroy(t->state);
    free(t->values);
    t->state = state;
    t->values = v;
    rc = eval_fields(s, t, fields, ud, err);
    return rc;
}

int lcem_scene_add_term(lcem_scene *s, const char *label, const lcem_energy_ops *ops,
                        const lcem_param_value *values, const lcem_field_fn *fields, void *const *field_ud,
                        lcem_error *err)
{
    if (s->nterms >= LCEM_MAX_TERMS)
        return lcem_error_set(err, LCEM_ERR_INVALID, "too many energy terms: at most %d", LCEM_MAX_TERMS);
    if (!ops || !ops->eval || !ops->create || !ops->destroy)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "energy term '%s' lacks eval/create/destroy",
                              ops && ops->name ? ops->name : "?");
    const char *lb = label && *label ? label : ops->name;
    for (int t = 0; t < s->nterms; t++)
        if (!strcmp(s->terms[t]->label, lb))
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "two energy terms are labelled '%s'; give one a different label", lb);
    if (lcem_input_count(ops->inputs) <= 0 || (ops->inputs & ~(LCEM_IN_DIFF_MASK | LCEM_IN_EIG)))
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "energy term '%s' declares no valid inputs (0x%x)",
                              ops->name, ops->inputs);
    lcem_term *t = calloc(1, sizeof *t);
    if (!t) return alloc_fail(err, "a term");
    snprintf(t->label, sizeof t->label, "%s", lb);
    t->ops = ops;
    t->nin = lcem_input_count(ops->inputs);
    t->enabled = 1;
    int rc = term_setup(s, t, values, fields, field_ud, err);
    if (rc < 0) {
        term_free(t);
        return rc;
    }
    s->terms[s->nterms] = t;
    return s->nterms++;
}

int lcem_scene_set_term_params(lcem_scene *s, int term, const lcem_param_value *values, const lcem_field_fn *fields,
                               void *const *field_ud, lcem_error *err)
{
    if (term < 0 || term >= s->nterms)
        return lcem_error_set(err, LCEM_ERR_INVALID, "no energy term number %d", term);
    return term_setup(s, s->terms[term], values, fields, field_ud, err);
}

int lcem_scene_enable_term(lcem_scene *s, int term, int on, lcem_error *err)
{
    if (term < 0 || term >= s->nterms)
        return lcem_error_set(err, LCEM_ERR_INVALID, "no energy term number %d", term);
    s->terms[term]->enabled = on != 0;
    return LCEM_OK;
}

int lcem_scene_term_count(const lcem_scene *s) { return s->nterms; }

int lcem_scene_term_enabled(const lcem_scene *s, int term)
{
    return term >= 0 && term < s->nterms && s->terms[term]->enabled;
}
const char *lcem_scene_term_label(const lcem_scene *s, int t) { return t >= 0 && t < s->nterms ? s->terms[t]->label : NULL; }
const lcem_energy_ops *lcem_scene_term_ops(const lcem_scene *s, int t) { return t >= 0 && t < s->nterms ? s->terms[t]->ops : NULL; }

/* ---- boundary ---------------------------------------------------------------- */

static const char *edge_names[4] = {"left", "right", "bottom", "top"};

int lcem_scene_set_edge(lcem_scene *s, lcem_edge e, lcem_bc_kind kind, lcem_curve_fn gamma, void *gamma_ud,
                        lcem_curve_fn slope, void *slope_ud, lcem_error *err)
{
    if ((int)e < 0 || e > LCEM_EDGE_TOP) return lcem_error_set(err, LCEM_ERR_INVALID, "no edge number %d", (int)e);
    if (kind != LCEM_BC_FREE && kind != LCEM_BC_POSITIONED && kind != LCEM_BC_CLAMPED)
        return lcem_error_set(err, LCEM_ERR_INVALID, "edge kind %d is not free/positioned/clamped", (int)kind);
    if (s->edges[e].kind != LCEM_BC_FREE && kind != LCEM_BC_FREE)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "the %s edge is prescribed twice; give each edge one curve (use stages to change it)",
                              edge_names[e]);
    if (kind != LCEM_BC_FREE && !gamma)
        return lcem_error_set(err, LCEM_ERR_INVALID, "the %s edge is prescribed without a curve", edge_names[e]);
    lcem_edge_spec sp = {(int)kind, gamma, gamma_ud, slope, slope_ud};
    s->edges[e] = sp;
    drop_map(s);
    return LCEM_OK;
}

int lcem_scene_replace_edge(lcem_scene *s, lcem_edge e, lcem_bc_kind kind, lcem_curve_fn gamma, void *gamma_ud,
                            lcem_curve_fn slope, void *slope_ud, lcem_error *err)
{
    if ((int)e < 0 || e > LCEM_EDGE_TOP) return lcem_error_set(err, LCEM_ERR_INVALID, "no edge number %d", (int)e);
    lcem_edge_spec old = s->edges[e];
    s->edges[e].kind = LCEM_BC_FREE;
    int rc = lcem_scene_set_edge(s, e, kind, gamma, gamma_ud, slope, slope_ud, err);
    if (rc) s->edges[e] = old;
    return rc;
}

int lcem_scene_set_pinning(lcem_scene *s, int on, lcem_error *err)
{
    (void)err;
    s->pin = on != 0;
    drop_map(s);
    return LCEM_OK;
}

int lcem_scene_build_constraints(lcem_scene *s, lcem_error *err)
{
    drop_map(s);
    int rc = lcem_dofmap_build(&s->map, &s->mesh, s->edges, s->pin, s->xref, err);
    if (rc) return rc;
    s->have_map = 1;
    /* the configuration follows the (new) boundary data at once */
    lcem_dofmap_apply(&s->map, s->x);
    return LCEM_OK;
}

int lcem_scene_need_map(lcem_scene *s, lcem_error *err)
{
    return s->have_map ? LCEM_OK : lcem_scene_build_constraints(s, err);
}

int lcem_scene_need_pattern(lcem_scene *s, lcem_error *err)
{
    if (s->have_pat) return LCEM_OK;
    int rc = lcem_pattern_build(&s->pat, &s->mesh, err);
    if (rc) return rc;
    s->have_pat = 1;
    s->hfull = malloc(sizeof(double) * (size_t)s->pat.nnz);
    if (!s->hfull) return alloc_fail(err, "the Hessian");
    return LCEM_OK;
}

int lcem_scene_need_reduced(lcem_scene *s, lcem_error *err)
{
    int rc = lcem_scene_need_map(s, err);
    if (!rc) rc = lcem_scene_need_pattern(s, err);
    if (rc || s->have_red) return rc;
    rc = lcem_reduced_build(&s->red, &s->pat, &s->map, err);
    if (rc) return rc;
    s->have_red = 1;
    return LCEM_OK;
}

int lcem_scene_counts_get(lcem_scene *s, lcem_scene_counts *c, lcem_error *err)
{
    memset(c, 0, sizeof *c);
    int rc = lcem_scene_need_map(s, err);
    if (rc) return rc;
    c->control_points = s->mesh.nnodes;
    c->unknowns = s->map.n_full;
    c->free = s->map.n_free;
    c->constraints = s->map.m;
    c->quad_points = s->mesh.nelem * s->tab.nq;
    c->quad_degree = s->rule.degree;
    c->residual = lcem_dofmap_residual(&s->map, s->x);
    c->corner_mismatch = s->map.mismatch;
    return LCEM_OK;
}

/* ---- configuration ------------------------------------------------------------- */

int64_t lcem_scene_ncontrol(const lcem_scene *s) { return s->mesh.nnodes; }
double *lcem_scene_x(lcem_scene *s) { return s->x; }

int lcem_scene_apply_constraints(lcem_scene *s, lcem_error *err)
{
    int rc = lcem_scene_need_map(s, err);
    if (rc) return rc;
    lcem_dofmap_apply(&s->map, s->x);
    return LCEM_OK;
}

/* Control points dst (3 per node) of the box-spline quasi-interpolant of
 * the map f: c = q - (q_ss + q_tt + q_st)/6 with the second derivatives by
 * central differences of unit lattice step, exact for cubics, so the spline
 * reproduces every cubic map.  The two dead ghost corners get keep[]. */
static int interpolate(lcem_scene *s, lcem_map_fn f, void *ud, double *dst, const double *keep, const char *what,
                       lcem_error *err)
{
    const lcem_mesh *m = &s->mesh;
    /* the map on the lattice extended by one more ring: (nx+5) x (ny+5) */
    int W = m->nx + 5, H = m->ny + 5;
    double *q = malloc(sizeof(double) * 3 * (size_t)W * H);
    if (!q) return alloc_fail(err, what);
    for (int j = -2; j <= m->ny + 2; j++)
        for (int i = -2; i <= m->nx + 2; i++) {
            double X[2] = {i * m->h1, j * m->h2}, *v = q + 3 * ((size_t)(j + 2) * W + (i + 2));
            int rc = f(ud, X, v, err);
            if (rc < 0) {
                free(q);
                lcem_error_prefix(err, "%s at X = (%g, %g): ", what, X[0], X[1]);
                return rc;
            }
            for (int c = 0; c < 3; c++)
                if (!isfinite(v[c])) {
                    lcem_error_set(err, LCEM_ERR_INVALID, "%s at X = (%g, %g): component %d is %g", what, X[0], X[1],
                                   c + 1, v[c]);
                    free(q);
                    return LCEM_ERR_INVALID;
                }
        }
#define Q(i, j, c) q[3 * ((size_t)((j) + 2) * W + ((i) + 2)) + (c)]
    for (int j = -1; j <= m->ny + 1; j++)
        for (int i = -1; i <= m->nx + 1; i++) {
            int64_t n = lcem_mesh_node(m, i, j);
            for (int c = 0; c < 3; c++) {
                double qss = Q(i + 1, j, c) - 2 * Q(i, j, c) + Q(i - 1, j, c);
                double qtt = Q(i, j + 1, c) - 2 * Q(i, j, c) + Q(i, j - 1, c);
                double qst = 0.25 * (Q(i + 1, j + 1, c) - Q(i + 1, j - 1, c) - Q(i - 1, j + 1, c) + Q(i - 1, j - 1, c));
                dst[3 * n + c] = lcem_mesh_node_used(m, i, j) ? Q(i, j, c) - (qss + qtt + qst) / 6.0 : keep[3 * n + c];
            }
        }
#undef Q
    free(q);
    return LCEM_OK;
}

int lcem_scene_set_configuration(lcem_scene *s, lcem_map_fn f, void *ud, lcem_error *err)
{
    if (!f) {
        memcpy(s->x, s->xref, sizeof(double) * 3 * (size_t)s->mesh.nnodes);
        return lcem_scene_apply_constraints(s, err);
    }
    int rc = interpolate(s, f, ud, s->x, s->xref, "configuration", err);
    return rc ? rc : lcem_scene_apply_constraints(s, err);
}

int lcem_scene_set_reference(lcem_scene *s, lcem_map_fn f, void *ud, lcem_error *err)
{
    const lcem_mesh *m = &s->mesh;
    size_t nf = 3 * (size_t)m->nnodes;
    double *xr = malloc(sizeof(double) * nf);
    if (!xr) return alloc_fail(err, "the reference surface");
    memcpy(xr, s->xref, sizeof(double) * nf);
    int rc = interpolate(s, f, ud, xr, s->xref, "reference surface", err);
    lcem_tables tab;
    if (!rc) rc = lcem_tables_build(&tab, m, &s->rule, xr, err);
    if (rc) {
        free(xr);
        return rc;
    }
    lcem_tables_free(&s->tab);
    s->tab = tab;
    memcpy(s->xref, xr, sizeof(double) * nf);
    memcpy(s->x, xr, sizeof(double) * nf);
    free(xr);
    lcem_mass_lumped(m, &s->tab, s->lumped);
    drop_map(s);
    /* parameter fields live per quadrature point of the (unchanged) flat
     * parameter domain, so terms added before keep their values */
    return LCEM_OK;
}

/* ---- evaluation ----------------------------------------------------------------- */

double lcem_scene_stress_scale(const lcem_scene *s)
{
    if (s->opts.stress_scale > 0) return s->opts.stress_scale;
    double sig = 0;
    for (int t = 0; t < s->nterms; t++) {
        const lcem_energy_ops *o = s->terms[t]->ops;
        for (size_t k = 0; k < o->n_params; k++)
            if (o->params[k].type == LCEM_PARAM_REAL && !strcmp(o->params[k].key, "mu_t") &&
                s->terms[t]->values[k].r > sig)
                sig = s->terms[t]->values[k].r;
    }
    return sig > 0 ? sig : 1.0;
}

int lcem_scene_eval_x(lcem_scene *s, const double *x, double *terms, double *total, double *g, int *admissible,
                      lcem_error *err)
{
    lcem_assembler a;
    lcem_scene_assembler(s, &a);
    double e[LCEM_MAX_TERMS];
    lcem_asm_out out = {e, g, NULL, 0, NULL, 1, -1};
    int rc = lcem_assemble(&a, x, &out, err);
    if (rc) return rc;
    double tot = 0;
    for (int t = 0; t < s->nterms; t++) {
        if (terms) terms[t] = e[t];
        tot += e[t];
    }
    if (!out.admissible) tot = INFINITY;
    *total = tot;
    if (admissible) *admissible = out.admissible;
    return LCEM_OK;
}

int lcem_scene_evaluate(lcem_scene *s, lcem_eval_result *res, double *grad, lcem_error *err)
{
    memset(res, 0, sizeof *res);
    int rc = lcem_scene_need_map(s, err);
    if (rc) return rc;
    double *g = grad ? grad : s->gx;
    rc = lcem_scene_eval_x(s, s->x, res->term, &res->total, g, &res->admissible, err);
    if (rc) return rc;
    res->gnorm = INFINITY;
    if (res->admissible) {
        double *gz = malloc(sizeof(double) * (size_t)(s->map.n_free ? s->map.n_free : 1));
        if (!gz) return alloc_fail(err, "the gradient");
        lcem_dofmap_reduce(&s->map, g, gz);
        double sum = 0;
        for (int64_t k = 0; k < s->map.n_free; k++) {
            double ml = s->lumped[s->map.free_dof[k] / 3];
            sum += gz[k] * gz[k] / ml;
        }
        res->gnorm = sqrt(sum) / lcem_scene_stress_scale(s);
        free(gz);
    }
    return LCEM_OK;
}

void lcem_scene_interrupt(lcem_scene *s) { s->interrupt = 1; }
