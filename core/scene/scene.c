/* core/scene/scene.c - set-up of a scene and its configuration (see
 * scene.h); evaluations go through the scene's problem object. */
#include "scene/scene.h"

#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bc/gauge.h"
#include "fem/mass.h"
#include "fem/quadrature.h"
#include "fem/loop/loop.h"
#include "fem/loop/loop_patches.h"
#include "scene/scene_loopbc.h"
#include "fem/loop/loop_sample.h"
#include "param/schema.h"

/* The callbacks of a term's field parameters (FIELD2, FIELD1), kept for
 * lcem_scene_clone. */
typedef struct term_fields {
    lcem_field_fn *fn; /* n_params, or NULL: no function */
    void **ud;
} term_fields;

struct lcem_scene {
    lcem_scene_opts opts;
    lcem_mesh mesh;
    lcem_quad_rule rule;
    lcem_tables tab;
    lcem_term *terms[LCEM_MAX_TERMS];
    term_fields fields[LCEM_MAX_TERMS];
    int nterms;
    lcem_edge_spec edges[4];
    int pin;
    int curved;            /* 1 after lcem_scene_set_reference */
    double *x;             /* current control points, 3 per node */
    double *xref;          /* reference control points */
    double *lumped;        /* int B_node dA per node */
    int threads;
    lcem_prob *prob;       /* the problem object: dof map, patterns, scratch */
    int64_t nnodes;        /* control points (mesh.nnodes, or the Loop net's vertices) */
    lcem_loop_net *net;    /* a Loop scene (lcem_scene_create_loop), else NULL */
    lcem_loop_net *base;   /* levels > 1: the net of the given mesh, refined depth times into net */
    int depth;
    lcem_loop_tables ltab; /* its tables and patches */
    lcem_loop_patches lpt;
    lcem_scene_mbnds mb;   /* its prescribed boundaries (scene_loopbc.h) */
    volatile sig_atomic_t interrupt;
};

static int alloc_fail(lcem_error *err, const char *what)
{
    return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %s", what);
}

static int resolve_threads(int threads)
{
    if (threads > 0) return threads;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (n > 64 ? 64 : (int)n);
}

/* The flat reference x = (i h1, j h2, 0) on every node, ghosts included. */
static void flat_reference(const lcem_mesh *m, double *xref)
{
    for (int j = -1; j <= m->ny + 1; j++)
        for (int i = -1; i <= m->nx + 1; i++) {
            int64_t n = lcem_mesh_node(m, i, j);
            xref[3 * n] = i * m->h1;
            xref[3 * n + 1] = j * m->h2;
            xref[3 * n + 2] = 0;
        }
}

/* The configuration, reference and lumped masses of n control points. */
static int alloc_points(lcem_scene *s, int64_t n, lcem_error *err)
{
    s->nnodes = n;
    s->x = malloc(sizeof(double) * 3 * (size_t)n);
    s->xref = malloc(sizeof(double) * 3 * (size_t)n);
    s->lumped = malloc(sizeof(double) * (size_t)n);
    return s->x && s->xref && s->lumped ? LCEM_OK : alloc_fail(err, "the control points");
}

/* The problem object of the new scene s (destroyed on failure). */
static int finish_create(lcem_scene *s, const lcem_prob_desc *pd, lcem_scene **out, lcem_error *err)
{
    int rc = lcem_prob_create(&s->prob, pd, err);
    if (rc) {
        lcem_scene_destroy(&s);
        return rc;
    }
    lcem_prob_set_terms(s->prob, s->terms, 0);
    *out = s;
    return LCEM_OK;
}

int lcem_scene_create(lcem_scene **out, const lcem_scene_opts *opts, lcem_error *err)
{
    *out = NULL;
    lcem_scene *s = calloc(1, sizeof *s);
    if (!s) return alloc_fail(err, "a scene");
    s->opts = *opts;
    s->pin = opts->pin != 0 || opts->gauge == LCEM_GAUGE_PINS;
    int rc = lcem_scene_opts_check(opts, err);
    if (!rc) rc = lcem_mesh_init(&s->mesh, opts->size[0], opts->size[1], opts->cells[0], opts->cells[1], err);
    if (!rc) rc = lcem_quadrature_triangle(opts->quad_degree, &s->rule, err);
    if (rc) {
        free(s);
        return rc;
    }
    s->threads = resolve_threads(opts->threads);
    const lcem_mesh *m = &s->mesh;
    size_t nf = 3 * (size_t)m->nnodes;
    if ((rc = alloc_points(s, m->nnodes, err))) {
        lcem_scene_destroy(&s);
        return rc;
    }
    flat_reference(m, s->xref);
    memcpy(s->x, s->xref, sizeof(double) * nf);
    rc = lcem_tables_build(&s->tab, m, &s->rule, NULL, err);
    if (rc) {
        lcem_scene_destroy(&s);
        return rc;
    }
    lcem_mass_lumped(m, &s->tab, s->lumped);
    lcem_prob_desc pd = {
        .mesh = &s->mesh, .tab = &s->tab, .lumped = s->lumped, .threads = s->threads, .stress_scale = opts->stress_scale};
    return finish_create(s, &pd, out, err);
}

static int copy_terms(lcem_scene *c, const lcem_scene *s, lcem_error *err);

/* The tables and patches of a Loop scene on net (owned from here on) with
 * reference control points xref (copied); size = the bounding box. */
static int loop_discretise(lcem_scene *s, lcem_loop_net *net, const double *xref, lcem_error *err)
{
    s->net = net;
    const int64_t nn = s->net->nphys + s->net->nghost;
    int rc = alloc_points(s, nn, err);
    if (rc) return rc;
    memcpy(s->xref, xref, sizeof(double) * 3 * (size_t)nn);
    memcpy(s->x, s->xref, sizeof(double) * 3 * (size_t)nn);
    lcem_loop_quad_opts qo = LCEM_LOOP_QUAD_DEFAULTS;
    qo.degree = s->opts.quad_degree;
    rc = lcem_loop_tables_build(&s->ltab, s->net, s->xref, &qo, 0, err);
    if (!rc) rc = lcem_loop_patches_build(&s->lpt, &s->ltab, nn, s->xref, err);
    if (rc) return rc;
    lcem_loop_patches_lumped(&s->lpt, s->lumped);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int v = 0; v < net->nphys; v++)
        for (int c = 0; c < 2; c++) {
            lo[c] = fmin(lo[c], xref[3 * v + c]);
            hi[c] = fmax(hi[c], xref[3 * v + c]);
        }
    for (int c = 0; c < 2; c++) s->opts.size[c] = hi[c] - lo[c];
    s->opts.cells[0] = s->opts.cells[1] = 0;
    return LCEM_OK;
}

/* A new net of the given mesh's net base, refined depth times, and its
 * reference control points *xref (malloc'd): base's own refined exactly
 * (lcem_loop_net_refine), so that every level has the limit surface of the
 * given mesh's reference, which is what makes a coarse solution's
 * prolongation exact. */
static int loop_level_net(const lcem_loop_net *base, int depth, lcem_loop_net **out, double **xref, lcem_error *err)
{
    *out = NULL;
    *xref = NULL;
    lcem_trimesh *m = NULL;
    lcem_loop_net *net = NULL;
    const lcem_trimesh_opts to = {.topology_only = 1}; /* validated when base was made */
    int rc = lcem_trimesh_create(base->nphys, base->mesh->xyz, base->nelem, base->mesh->tri, &to, &m, err);
    if (!rc) rc = lcem_loop_net_create(m, base->btag, &net, err);
    lcem_trimesh_destroy(&m);
    double *x = rc ? NULL : malloc(sizeof(double) * 3 * (size_t)(net->nphys + net->nghost));
    if (!rc && !x) rc = alloc_fail(err, "the reference control points");
    if (!rc) memcpy(x, net->mesh->xyz, sizeof(double) * 3 * (size_t)(net->nphys + net->nghost));
    for (int k = 0; k < depth && !rc; k++) {
        lcem_loop_net *fine = NULL;
        lcem_loop_prolong P;
        rc = lcem_loop_net_refine(net, &fine, &P, err);
        double *xf = rc ? NULL : malloc(sizeof(double) * 3 * (size_t)P.nrow);
        if (!rc && !xf) rc = alloc_fail(err, "the reference control points");
        if (!rc) {
            lcem_loop_prolong_apply(&P, x, xf);
            free(x);
            x = xf;
            lcem_loop_net_destroy(&net);
            net = fine;
        } else
            lcem_loop_net_destroy(&fine);
        lcem_loop_prolong_free(&P);
    }
    if (rc) {
        lcem_loop_net_destroy(&net);
        free(x);
        return rc;
    }
    *out = net;
    *xref = x;
    return LCEM_OK;
}

/* A Loop scene with options opts on base refined depth times (base is
 * copied; with depth > 0 the scene keeps a copy as its coarsest level). */
static int loop_create_on(lcem_scene **out, const lcem_scene_opts *opts, const lcem_loop_net *base, int depth,
                          lcem_error *err)
{
    lcem_scene *s = calloc(1, sizeof *s);
    if (!s) return alloc_fail(err, "a scene");
    s->opts = *opts;
    s->pin = opts->pin != 0 || opts->gauge == LCEM_GAUGE_PINS;
    s->threads = resolve_threads(opts->threads);
    s->depth = depth;
    lcem_loop_net *net = NULL;
    double *xref = NULL, *x0 = NULL;
    int rc = loop_level_net(base, depth, &net, &xref, err);
    if (!rc && depth > 0) rc = loop_level_net(base, 0, &s->base, &x0, err);
    free(x0);
    if (!rc) rc = loop_discretise(s, net, xref, err);
    else lcem_loop_net_destroy(&net);
    free(xref);
    if (rc) {
        lcem_scene_destroy(&s);
        return rc;
    }
    lcem_prob_desc pd = {
        .lumped = s->lumped, .threads = s->threads, .stress_scale = opts->stress_scale, .patches = &s->lpt};
    return finish_create(s, &pd, out, err);
}

int lcem_scene_create_loop(lcem_scene **out, const lcem_scene_opts *opts, const lcem_trimesh *phys, const int *btag,
                           lcem_error *err)
{
    *out = NULL;
    for (int v = 0; v < phys->nv; v++)
        if (phys->xyz[3 * v + 2] != 0)
            return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                  "vertex %d of the mesh has z = %g: a mesh that is not planar (z = 0) is not available "
                                  "as a reference on an unstructured mesh yet",
                                  v, phys->xyz[3 * v + 2]);
    lcem_scene_opts o = *opts, chk = *opts;
    /* the rectangle's cells do not exist here: the check sees a count that
     * every valid levels divides (levels itself is checked first) */
    chk.cells[0] = chk.cells[1] = o.levels >= 1 && o.levels <= 8 ? 1 << (o.levels - 1) : 1;
    int rc = lcem_scene_opts_check(&chk, err);
    lcem_loop_net *base = NULL;
    if (!rc) rc = lcem_loop_net_create(phys, btag, &base, err);
    /* levels = L: the scene's net is the given mesh refined L - 1 times */
    if (!rc) rc = loop_create_on(out, &o, base, o.levels - 1, err);
    lcem_loop_net_destroy(&base);
    return rc;
}

void lcem_scene_probe_point(const lcem_scene *s, double X[2])
{
    if (!s->net || s->ltab.npoints < 1) return;
    X[0] = s->ltab.X[0];
    X[1] = s->ltab.X[1];
}

int lcem_scene_loop_depth(const lcem_scene *s) { return s->net ? s->depth : -1; }

int lcem_scene_clone_loop(lcem_scene **out, const lcem_scene *s, int depth, lcem_error *err)
{
    *out = NULL;
    if (!s->net || depth < 0 || depth > s->depth)
        return lcem_error_set(err, LCEM_ERR_INVALID, "a Loop level of depth %d: this scene has %d refinements of its mesh",
                              depth, s->net ? s->depth : -1);
    lcem_scene_opts o = s->opts;
    o.levels = 1;
    lcem_scene *c;
    int rc = loop_create_on(&c, &o, s->base ? s->base : s->net, depth, err);
    if (!rc) rc = copy_terms(c, s, err);
    /* the same boundaries: every level's net carries the given mesh's
     * boundary tags (lcem_loop_net_refine keeps them), and each level fits
     * the same curves on its own edges */
    for (int k = 0; k < s->mb.n && !rc; k++) {
        const lcem_scene_mbnd *b = &s->mb.b[k];
        rc = lcem_scene_mbnds_set(&c->mb, c->net, b->name, b->ntags, b->tags, (lcem_bc_kind)b->kind, b->curve,
                                  b->curve_ud, b->slope, b->slope_ud, 0, err);
    }
    if (!rc) rc = lcem_scene_build_constraints(c, err);
    if (rc) {
        lcem_scene_destroy(&c);
        return rc;
    }
    *out = c;
    return LCEM_OK;
}

int lcem_scene_is_loop(const lcem_scene *s) { return s->net != NULL; }
const lcem_loop_net *lcem_scene_loop_net(const lcem_scene *s) { return s->net; }

int lcem_scene_refuse_loop(const lcem_scene *s, const char *feature, lcem_error *err)
{
    if (!s->net) return LCEM_OK;
    return lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "%s is not available on an unstructured mesh yet", feature);
}

double lcem_scene_spacing(const lcem_scene *s)
{
    if (!s->net) return fmin(s->mesh.h1, s->mesh.h2);
    /* the equilateral triangle of area a has edge sqrt(4 a / sqrt 3) */
    return sqrt(4.0 * s->ltab.area / (sqrt(3.0) * s->net->nelem));
}

static void fields_free(term_fields *f)
{
    free(f->fn);
    free(f->ud);
    f->fn = NULL;
    f->ud = NULL;
}

static void term_free(lcem_term *t)
{
    if (!t) return;
    if (t->state && t->ops->destroy) t->ops->destroy(t->state);
    free(t->values);
    free(t->field);
    free(t);
}

void lcem_scene_destroy(lcem_scene **ps)
{
    lcem_scene *s = ps ? *ps : NULL;
    if (!s) return;
    lcem_prob_destroy(&s->prob);
    for (int t = 0; t < s->nterms; t++) {
        term_free(s->terms[t]);
        fields_free(&s->fields[t]);
    }
    lcem_tables_free(&s->tab);
    lcem_loop_patches_free(&s->lpt);
    lcem_loop_tables_free(&s->ltab);
    lcem_loop_net_destroy(&s->net);
    lcem_scene_mbnds_free(&s->mb);
    lcem_loop_net_destroy(&s->base);
    free(s->x);
    free(s->xref);
    free(s->lumped);
    free(s);
    *ps = NULL;
}

/* ---- terms ------------------------------------------------------------------ */

/* A FIELD2 parameter's value at X from its callback: finite, normalised
 * for UNIT_VEC. */
static int field2_point(const lcem_term *t, const lcem_param_spec *p, lcem_field_fn fn, void *ud, const double X[2],
                        double v[2], lcem_error *err)
{
    int rc = fn(ud, X, v, err);
    if (rc < 0) {
        lcem_error_prefix(err, "parameter '%s' of '%s' at X = (%g, %g): ", p->key, t->label, X[0], X[1]);
        return rc;
    }
    if (!isfinite(v[0]) || !isfinite(v[1]))
        return lcem_error_set(err, LCEM_ERR_INVALID, "parameter '%s' of '%s' at X = (%g, %g) is (%g, %g): not finite",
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
    return LCEM_OK;
}

/* The field parameters' values of term t at X into dst (schema order:
 * 2 columns per FIELD2, 1 per FIELD1; constants from t->values).  A FIELD1
 * value must be in its spec's range at every point. */
static int field_point(const lcem_term *t, const term_fields *cb, const double X[2], double *dst, lcem_error *err)
{
    const lcem_energy_ops *ops = t->ops;
    int f = 0;
    for (size_t k = 0; k < ops->n_params; k++) {
        const lcem_param_spec *p = &ops->params[k];
        lcem_field_fn fn = cb->fn ? cb->fn[k] : NULL;
        void *ud = cb->ud ? cb->ud[k] : NULL;
        if (p->type == LCEM_PARAM_FIELD2) {
            double v[2] = {t->values[k].v[0], t->values[k].v[1]};
            int rc = fn ? field2_point(t, p, fn, ud, X, v, err) : LCEM_OK;
            if (rc) return rc;
            dst[f++] = v[0];
            dst[f++] = v[1];
        } else if (p->type == LCEM_PARAM_FIELD1) {
            double v[2] = {t->values[k].r, 0.0};
            if (fn) {
                char owner[96];
                int rc = fn(ud, X, v, err);
                if (rc < 0) {
                    lcem_error_prefix(err, "parameter '%s' of '%s' at X = (%g, %g): ", p->key, t->label, X[0], X[1]);
                    return rc;
                }
                snprintf(owner, sizeof owner, "term '%s'", t->label);
                if ((rc = lcem_param_check_point(p, v[0], X, owner, err))) return rc;
            }
            dst[f++] = v[0];
        }
    }
    return LCEM_OK;
}

/* create() with the FIELD1 values of one point (row, schema-order columns)
 * in place of the constants, so that the plugin's own checks across
 * parameters (beta < 1/a) hold there too; the state is dropped. */
static int probe_point(const lcem_term *t, lcem_param_value *v, const double *row, const double X[2], lcem_error *err)
{
    const lcem_energy_ops *ops = t->ops;
    for (size_t k = 0; k < ops->n_params; k++)
        if (ops->params[k].type == LCEM_PARAM_FIELD1) v[k].r = row[lcem_field_column(ops->params, ops->n_params, k)];
    void *state = NULL;
    int rc = ops->create(&state, v, err);
    if (rc < 0) {
        lcem_error_prefix(err, "term '%s' at X = (%g, %g): ", t->label, X[0], X[1]);
        return rc;
    }
    if (state) ops->destroy(state);
    return LCEM_OK;
}

/* 1 if term t has a FIELD1 parameter given as a function. */
static int has_field1_function(const lcem_term *t, const term_fields *cb)
{
    for (size_t k = 0; cb->fn && k < t->ops->n_params; k++)
        if (t->ops->params[k].type == LCEM_PARAM_FIELD1 && cb->fn[k]) return 1;
    return 0;
}

/* The term's stress scale: its STRESS parameter's constant or, for a
 * FIELD1 function, the largest value over the quadrature points. */
static void stress_of(lcem_term *t, int64_t npoints)
{
    t->stress = 0;
    if (t->stress_index < 0) return;
    t->stress = t->values[t->stress_index].r;
    if (t->ops->params[t->stress_index].type != LCEM_PARAM_FIELD1 || !t->field) return;
    const int col = lcem_field_column(t->ops->params, t->ops->n_params, (size_t)t->stress_index);
    for (int64_t q = 0; q < npoints; q++) t->stress = fmax(t->stress, t->field[(size_t)q * t->nfield + col]);
}

/* One point's row of t->field at X; with a probe buffer v, the plugin's
 * checks at every row that differs from the last probed one (*last). */
static int field_row(const lcem_term *t, const term_fields *cb, const double X[2], double *row, lcem_param_value *v,
                     const double **last, lcem_error *err)
{
    int rc = field_point(t, cb, X, row, err);
    if (!rc && v && (!*last || memcmp(*last, row, sizeof(double) * (size_t)t->nfield) != 0)) {
        rc = probe_point(t, v, row, X, err);
        *last = row;
    }
    return rc;
}

/* Fill t->field from the field callbacks (NULL entries: constants): always
 * per quadrature point, constants replicated - one contract for kernels. */
static int eval_fields(lcem_scene *s, lcem_term *t, const term_fields *cb, lcem_error *err)
{
    const lcem_energy_ops *ops = t->ops;
    const int nfield = lcem_field_count(ops->params, ops->n_params);
    const int probe = has_field1_function(t, cb);
    t->nfield = nfield;
    free(t->field);
    t->field = NULL;
    const lcem_mesh *m = &s->mesh;
    const int nq = s->tab.nq;
    const int64_t npoints = s->net ? s->ltab.npoints : m->nelem * nq;
    if (!nfield) {
        stress_of(t, 0);
        return LCEM_OK;
    }
    t->field = malloc(sizeof(double) * (size_t)npoints * nfield);
    lcem_param_value *v = probe ? malloc(sizeof *v * ops->n_params) : NULL;
    if (!t->field || (probe && !v)) {
        free(v);
        return alloc_fail(err, "parameter fields");
    }
    if (v) memcpy(v, t->values, sizeof *v * ops->n_params);
    const double *last = NULL;
    int rc = LCEM_OK;
    /* the Loop tables carry every point's reference X, in element order */
    for (int64_t q = 0; s->net && q < npoints && !rc; q++)
        rc = field_row(t, cb, s->ltab.X + 2 * q, t->field + (size_t)q * nfield, v, &last, err);
    for (int64_t e = 0; !s->net && e < m->nelem && !rc; e++) {
        int ci, cj, o;
        lcem_mesh_element(m, e, &ci, &cj, &o);
        const double *Xr = s->tab.X + (size_t)lcem_tables_class(&s->tab, e) * nq * 2;
        for (int q = 0; q < nq && !rc; q++) {
            double X[2] = {ci * m->h1 + Xr[2 * q], cj * m->h2 + Xr[2 * q + 1]};
            rc = field_row(t, cb, X, t->field + ((size_t)e * nq + q) * nfield, v, &last, err);
        }
    }
    free(v);
    if (!rc) stress_of(t, npoints);
    return rc;
}

/* Copy the callback arrays (NULL: no function at all). */
static int fields_copy(term_fields *dst, size_t n, const lcem_field_fn *fns, void *const *uds, lcem_error *err)
{
    term_fields f = {NULL, NULL};
    int any = 0;
    for (size_t k = 0; fns && k < n; k++) any |= fns[k] != NULL;
    if (any) {
        f.fn = calloc(n, sizeof *f.fn);
        f.ud = calloc(n, sizeof *f.ud);
        if (!f.fn || !f.ud) {
            fields_free(&f);
            return alloc_fail(err, "parameter fields");
        }
        for (size_t k = 0; k < n; k++) {
            f.fn[k] = fns[k];
            f.ud[k] = uds ? uds[k] : NULL;
        }
    }
    fields_free(dst);
    *dst = f;
    return LCEM_OK;
}

static int term_setup(lcem_scene *s, lcem_term *t, term_fields *cb, const lcem_param_value *values,
                      const lcem_field_fn *fields, void *const *ud, lcem_error *err)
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
    rc = fields_copy(cb, ops->n_params, fields, ud, err);
    return rc ? rc : eval_fields(s, t, cb, err);
}

/* The index of the parameter that is the term's stress scale
 * (LCEM_PARAM_STRESS), or -1: the core knows no parameter by name. */
static int stress_index(const lcem_energy_ops *ops)
{
    for (size_t k = 0; k < ops->n_params; k++)
        if ((ops->params[k].type == LCEM_PARAM_REAL || ops->params[k].type == LCEM_PARAM_FIELD1) &&
            (ops->params[k].flags & LCEM_PARAM_STRESS))
            return (int)k;
    return -1;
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
    t->stress_index = stress_index(ops);
    term_fields *cb = &s->fields[s->nterms];
    int rc = term_setup(s, t, cb, values, fields, field_ud, err);
    if (rc < 0) {
        term_free(t);
        fields_free(cb);
        return rc;
    }
    s->terms[s->nterms] = t;
    lcem_prob_set_terms(s->prob, s->terms, s->nterms + 1);
    return s->nterms++;
}

int lcem_scene_set_term_params(lcem_scene *s, int term, const lcem_param_value *values, const lcem_field_fn *fields,
                               void *const *field_ud, lcem_error *err)
{
    if (term < 0 || term >= s->nterms)
        return lcem_error_set(err, LCEM_ERR_INVALID, "no energy term number %d", term);
    return term_setup(s, s->terms[term], &s->fields[term], values, fields, field_ud, err);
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
const lcem_param_value *lcem_scene_term_values(const lcem_scene *s, int t)
{
    return t >= 0 && t < s->nterms ? s->terms[t]->values : NULL;
}

/* ---- boundary ---------------------------------------------------------------- */

const char *const lcem_edge_names[5] = {"left", "right", "bottom", "top", NULL};

int lcem_scene_set_edge(lcem_scene *s, lcem_edge e, lcem_bc_kind kind, lcem_curve_cb gamma, void *gamma_ud,
                        lcem_curve_cb slope, void *slope_ud, lcem_error *err)
{
    if ((int)e < 0 || e > LCEM_EDGE_TOP) return lcem_error_set(err, LCEM_ERR_INVALID, "no edge number %d", (int)e);
    if (kind != LCEM_BC_FREE && kind != LCEM_BC_POSITIONED && kind != LCEM_BC_CLAMPED)
        return lcem_error_set(err, LCEM_ERR_INVALID, "edge kind %d is not free/positioned/clamped", (int)kind);
    if (s->edges[e].kind != LCEM_BC_FREE && kind != LCEM_BC_FREE)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "the %s edge is prescribed twice; give each edge one curve (use stages to change it)",
                              lcem_edge_names[e]);
    if (kind != LCEM_BC_FREE && !gamma)
        return lcem_error_set(err, LCEM_ERR_INVALID, "the %s edge is prescribed without a curve", lcem_edge_names[e]);
    if (kind != LCEM_BC_FREE && s->net)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "the %s edge is an edge of the rectangle; on an unstructured mesh a boundary is named by "
                              "the mesh (lcem_scene_set_mesh_boundary)",
                              lcem_edge_names[e]);
    s->edges[e] = (lcem_edge_spec){
        .kind = (int)kind, .gamma = gamma, .gamma_ud = gamma_ud, .slope = slope, .slope_ud = slope_ud};
    lcem_prob_drop_constraints(s->prob);
    return LCEM_OK;
}

int lcem_scene_replace_edge(lcem_scene *s, lcem_edge e, lcem_bc_kind kind, lcem_curve_cb gamma, void *gamma_ud,
                            lcem_curve_cb slope, void *slope_ud, lcem_error *err)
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
    s->pin = s->opts.pin = on != 0;
    lcem_prob_drop_constraints(s->prob);
    return LCEM_OK;
}

lcem_bc_kind lcem_scene_edge_kind(const lcem_scene *s, lcem_edge e)
{
    return (int)e >= 0 && e <= LCEM_EDGE_TOP ? (lcem_bc_kind)s->edges[e].kind : LCEM_BC_FREE;
}

static int any_edge(const lcem_scene *s)
{
    int any = 0;
    for (int e = 0; e < 4; e++) any |= s->edges[e].kind != LCEM_BC_FREE;
    return any || s->mb.n > 0;
}

int lcem_scene_gauge_floats(const lcem_scene *s)
{
    return s->opts.gauge == LCEM_GAUGE_MEAN && !s->pin && !any_edge(s);
}

int lcem_scene_has_support(const lcem_scene *s) { return s->pin || any_edge(s) || lcem_scene_gauge_floats(s); }

const lcem_edge_spec *lcem_scene_edge(const lcem_scene *s, lcem_edge e) { return &s->edges[e]; }

/* The 3-2-1 pins of a Loop scene at three physical vertices of the
 * reference: the one nearest the centroid (x, y, z), the one farthest from
 * it in X1 (y, z: so that its pinned y stops the rotation about z), the
 * one farthest from the line through those two (z). */
static void loop_pins(const lcem_scene *s, int64_t pins[3])
{
    const int n = s->net->nphys;
    const double *X = s->xref;
    double c[2] = {0, 0}, best = INFINITY;
    for (int v = 0; v < n; v++) c[0] += X[3 * v] / n, c[1] += X[3 * v + 1] / n;
    pins[0] = pins[1] = pins[2] = 0;
    for (int v = 0; v < n; v++) {
        double d = hypot(X[3 * v] - c[0], X[3 * v + 1] - c[1]);
        if (d < best) best = d, pins[0] = v;
    }
    const double *p = X + 3 * pins[0];
    best = -1;
    for (int v = 0; v < n; v++)
        if (fabs(X[3 * v] - p[0]) > best) best = fabs(X[3 * v] - p[0]), pins[1] = v;
    const double *q = X + 3 * pins[1];
    double u[2] = {q[0] - p[0], q[1] - p[1]}, l = hypot(u[0], u[1]);
    best = -1;
    for (int v = 0; v < n; v++) {
        double d = fabs(u[0] * (X[3 * v + 1] - p[1]) - u[1] * (X[3 * v] - p[0])) / l;
        if (d > best) best = d, pins[2] = v;
    }
}

int lcem_scene_set_mesh_boundary(lcem_scene *s, const char *name, int ntags, const int *tags, lcem_bc_kind kind,
                                 lcem_map_fn curve, void *curve_ud, lcem_map_fn slope, void *slope_ud, int replace,
                                 lcem_error *err)
{
    if (!s->net)
        return lcem_error_set(err, LCEM_ERR_INVALID, "boundary '%s': a rectangle has the edges left, right, bottom and "
                              "top (lcem_scene_set_edge)", name);
    int rc = lcem_scene_mbnds_set(&s->mb, s->net, name, ntags, tags, kind, curve, curve_ud, slope, slope_ud, replace, err);
    if (!rc) lcem_prob_drop_constraints(s->prob);
    return rc;
}

/* The penalty of weakly imposed boundaries (scene_loopbc.h), attached to
 * map; its start is bc's. */
static int loop_weak(lcem_scene *s, const lcem_loop_bc *bc, lcem_dofmap *map, lcem_error *err)
{
    map->weak = calloc(1, sizeof *map->weak);
    int rc = map->weak ? lcem_scene_mbnds_weak(&s->mb, s->net, s->xref, bc, map->weak, err)
                       : alloc_fail(err, "the weak boundaries");
    if (rc) lcem_dofmap_free(map);
    return rc;
}

/* The dof map of a Loop scene: the rows of its prescribed boundaries
 * (scene_loopbc.h) or, imposed weakly, their penalty with every control
 * point free; with free edges only, every control point free with the
 * pins of the mean or pinned gauge (impose has nothing to impose then). */
static int loop_constraints(lcem_scene *s, int pinned, lcem_error *err)
{
    if (s->mb.n > 0 && s->pin)
        return lcem_error_set(err, LCEM_ERR_INVALID, "pins (pin = true or gauge = \"pins\") with a prescribed boundary: "
                              "the boundary already fixes the rigid-body motions; pin only a sheet with free edges");
    const int weak = s->mb.n > 0 && s->opts.impose == LCEM_IMPOSE_WEAK;
    lcem_loop_bc bc = {0};
    int rc = s->mb.n > 0 ? lcem_scene_mbnds_build(&s->mb, s->net, s->xref, s->x, &bc, err) : LCEM_OK;
    signed char *kind = s->mb.n > 0 && !weak ? NULL : calloc((size_t)s->nnodes, 1);
    if (!rc && !kind && (weak || !s->mb.n)) rc = alloc_fail(err, "the dof map");
    int64_t pins[3];
    if (!rc && pinned && !s->mb.n) loop_pins(s, pins);
    lcem_dofrows rows = {.kind = kind, .pins = pinned && !s->mb.n ? pins : NULL, .xref = s->xref,
                         .owner = LCEM_OWNER_PIN};
    /* the boundaries' rows, each owned by its boundary: one reaction per boundary */
    int *owner = NULL;
    if (!rc && s->mb.n > 0 && !weak) {
        owner = malloc(sizeof(int) * (size_t)(bc.nv ? bc.nv : 1));
        if (!owner) rc = alloc_fail(err, "the boundaries' owners");
        else lcem_scene_mbnds_owners(&s->mb, &bc, owner);
        rows = (lcem_dofrows){.kind = bc.kind, .master = bc.master, .s = bc.s, .c = bc.c, .vowner = owner};
    }
    lcem_dofmap map;
    if (!rc) rc = lcem_dofmap_build_rows(&map, s->nnodes, &rows, err);
    if (!rc && weak) rc = loop_weak(s, &bc, &map, err);
    free(kind);
    free(owner);
    lcem_loop_bc_free(&bc);
    return rc ? rc : lcem_prob_set_dofmap(s->prob, &map, s->xref, err);
}

int lcem_scene_build_constraints(lcem_scene *s, lcem_error *err)
{
    const int floats = lcem_scene_gauge_floats(s);
    if (s->net) {
        int rc = loop_constraints(s, s->pin || floats, err);
        if (rc) return rc;
        if (floats) lcem_prob_hold_pins(s->prob, s->x);
        lcem_prob_project(s->prob, s->x);
        return LCEM_OK;
    }
    /* what the edges prescribe must describe a surface (scene_edges.c) */
    int rc = lcem_scene_check_edges(s, err);
    if (rc) return rc;
    /* every prescribed edge is imposed the scene's way (bc/constraints.h) */
    lcem_edge_spec edges[4];
    for (int e = 0; e < 4; e++) {
        edges[e] = s->edges[e];
        edges[e].impose = s->opts.impose;
    }
    rc = lcem_prob_set_constraints(s->prob, edges, s->pin || floats, s->xref, err);
    if (rc) return rc;
    /* the mean gauge's pins hold the sheet where it is, not at the reference */
    if (floats) lcem_prob_hold_pins(s->prob, s->x);
    /* the configuration follows the (new) boundary data at once */
    lcem_prob_project(s->prob, s->x);
    return LCEM_OK;
}

int lcem_scene_gauge_begin(lcem_scene *s, lcem_error *err)
{
    if (!lcem_scene_gauge_floats(s)) return LCEM_OK;
    for (int t = 0; t < s->nterms; t++) {
        const lcem_energy_ops *o = s->terms[t]->ops;
        if (s->terms[t]->enabled && (o->inputs & (LCEM_IN_POS | LCEM_IN_GRAD | LCEM_IN_LAPX | LCEM_IN_D2X)) &&
            !(o->caps & LCEM_ENERGY_RIGID_INVARIANT))
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "gauge = \"mean\" (the default for a sheet with no prescribed edge) moves the sheet "
                                  "rigidly, but term '%s' (%s) reads positions or their derivatives and does not declare its "
                                  "energy rigid-invariant; set gauge = \"pins\" or gauge = \"none\"",
                                  s->terms[t]->label, o->name);
    }
    lcem_prob_hold_pins(s->prob, s->x);
    return LCEM_OK;
}

void lcem_scene_gauge_place(lcem_scene *s)
{
    if (!lcem_scene_gauge_floats(s)) return;
    lcem_gauge_mean(s->nnodes, s->lumped, s->xref, s->x, NULL);
    lcem_prob_hold_pins(s->prob, s->x);
    /* the two unused ghost corners return to the reference (no patch reads them) */
    lcem_prob_apply(s->prob, s->x);
}

static int need_constraints(lcem_scene *s, lcem_error *err)
{
    return lcem_prob_has_constraints(s->prob) ? LCEM_OK : lcem_scene_build_constraints(s, err);
}

int lcem_scene_problem(lcem_scene *s, lcem_prob **p, lcem_error *err)
{
    *p = NULL;
    int rc = need_constraints(s, err);
    if (rc) return rc;
    *p = s->prob;
    return LCEM_OK;
}

int lcem_scene_counts_get(lcem_scene *s, lcem_scene_counts *c, lcem_error *err)
{
    memset(c, 0, sizeof *c);
    int rc = need_constraints(s, err);
    if (rc) return rc;
    const lcem_dofmap *map = lcem_prob_dofmap(s->prob);
    c->control_points = s->nnodes;
    c->unknowns = map->n_full;
    c->free = map->n_free;
    c->constraints = map->m;
    c->quad_points = s->net ? s->ltab.npoints : s->mesh.nelem * s->tab.nq;
    c->quad_degree = s->net ? s->opts.quad_degree : s->rule.degree;
    c->residual = lcem_dofmap_residual(map, s->x);
    c->corner_mismatch = map->mismatch;
    return LCEM_OK;
}

/* ---- configuration ------------------------------------------------------------- */

int64_t lcem_scene_ncontrol(const lcem_scene *s) { return s->nnodes; }
double *lcem_scene_x(lcem_scene *s) { return s->x; }
const double *lcem_scene_configuration(const lcem_scene *s) { return s->x; }
const double *lcem_scene_reference(const lcem_scene *s) { return s->xref; }
int lcem_scene_is_flat(const lcem_scene *s) { return !s->curved; }
const lcem_mesh *lcem_scene_mesh(const lcem_scene *s) { return &s->mesh; }
const lcem_tables *lcem_scene_tables(const lcem_scene *s) { return &s->tab; }
const lcem_scene_opts *lcem_scene_options(const lcem_scene *s) { return &s->opts; }
const double *lcem_scene_lumped(const lcem_scene *s) { return s->lumped; }

int lcem_scene_apply_constraints(lcem_scene *s, lcem_error *err)
{
    int rc = need_constraints(s, err);
    if (rc) return rc;
    if (lcem_scene_gauge_floats(s)) lcem_prob_hold_pins(s->prob, s->x);
    lcem_prob_apply(s->prob, s->x);
    return LCEM_OK;
}

/* The map f on the lattice extended by one more ring, (nx+5) x (ny+5). */
static int map_lattice(const lcem_mesh *m, lcem_map_fn f, void *ud, double *q, const char *what, lcem_error *err)
{
    const int W = m->nx + 5;
    for (int j = -2; j <= m->ny + 2; j++)
        for (int i = -2; i <= m->nx + 2; i++) {
            double X[2] = {i * m->h1, j * m->h2}, *v = q + 3 * ((size_t)(j + 2) * W + (i + 2));
            int rc = f(ud, X, v, err);
            if (rc < 0) {
                lcem_error_prefix(err, "%s at X = (%g, %g): ", what, X[0], X[1]);
                return rc;
            }
            for (int c = 0; c < 3; c++)
                if (!isfinite(v[c]))
                    return lcem_error_set(err, LCEM_ERR_INVALID, "%s at X = (%g, %g): component %d is %g", what, X[0],
                                          X[1], c + 1, v[c]);
        }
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
    int W = m->nx + 5, H = m->ny + 5;
    double *q = malloc(sizeof(double) * 3 * (size_t)W * H);
    if (!q) return alloc_fail(err, what);
    int rc = map_lattice(m, f, ud, q, what, err);
    if (rc) {
        free(q);
        return rc;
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

/* The map of lcem_scene_set_configuration for the Loop net's reference
 * points (3 coordinates, planar), its values checked as map_lattice does. */
typedef struct loop_map {
    lcem_map_fn f;
    void *ud;
} loop_map;

static int loop_map_call(void *ud, const double X[3], double out[3], lcem_error *err)
{
    const loop_map *m = ud;
    int rc = m->f(m->ud, X, out, err);
    if (rc < 0) {
        lcem_error_prefix(err, "configuration at X = (%g, %g): ", X[0], X[1]);
        return rc;
    }
    for (int c = 0; c < 3; c++)
        if (!isfinite(out[c]))
            return lcem_error_set(err, LCEM_ERR_INVALID, "configuration at X = (%g, %g): component %d is %g", X[0], X[1],
                                  c + 1, out[c]);
    return LCEM_OK;
}

int lcem_scene_set_configuration(lcem_scene *s, lcem_map_fn f, void *ud, lcem_error *err)
{
    int rc = LCEM_OK;
    if (!f)
        memcpy(s->x, s->xref, sizeof(double) * 3 * (size_t)s->nnodes);
    else if (s->net) /* the limit surface interpolates f at the physical vertices */
        rc = lcem_loop_net_interpolate(s->net, s->xref, loop_map_call, &(loop_map){f, ud}, s->x, NULL, err);
    else
        rc = interpolate(s, f, ud, s->x, s->xref, "configuration", err);
    if (!rc) rc = need_constraints(s, err);
    /* the mean gauge's pins hold the new configuration where it is */
    if (!rc && lcem_scene_gauge_floats(s)) lcem_prob_hold_pins(s->prob, s->x);
    /* a new configuration starts on the boundary data, weak edges included */
    if (!rc) lcem_prob_project(s->prob, s->x);
    return rc;
}

int lcem_scene_set_reference(lcem_scene *s, lcem_map_fn f, void *ud, lcem_error *err)
{
    if (s->net) return lcem_scene_refuse_loop(s, "a curved reference (set_reference)", err);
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
    lcem_prob_tables_changed(s->prob);
    s->curved = 1;
    /* parameter fields live per quadrature point of the (unchanged) flat
     * parameter domain, so terms added before keep their values */
    return LCEM_OK;
}

/* ---- evaluation ----------------------------------------------------------------- */

int lcem_scene_evaluate(lcem_scene *s, lcem_eval_result *res, double *grad, lcem_error *err)
{
    memset(res, 0, sizeof *res);
    int rc = need_constraints(s, err);
    if (rc) return rc;
    lcem_prob_eval e = {.want = LCEM_WANT_GRAD, .grad = grad};
    rc = lcem_prob_eval_full(s->prob, s->x, &e, err);
    if (rc) return rc;
    memcpy(res->term, e.term, sizeof res->term);
    /* the reported energy is the physical one, the terms' sum; the penalty
     * of weak edges is said apart */
    res->total = e.admissible ? e.total - e.penalty : e.total;
    res->penalty = e.penalty;
    res->admissible = e.admissible;
    res->gnorm = INFINITY;
    if (res->admissible) {
        const lcem_dofmap *map = lcem_prob_dofmap(s->prob);
        double *gz = malloc(sizeof(double) * (size_t)(map->n_free ? map->n_free : 1));
        if (!gz) return alloc_fail(err, "the gradient");
        lcem_prob_reduce(s->prob, e.grad, gz);
        res->gnorm = lcem_prob_gnorm(s->prob, gz);
        free(gz);
    }
    return LCEM_OK;
}

int lcem_scene_reactions(lcem_scene *s, double total[LCEM_NREACTION][3], lcem_error *err)
{
    memset(total, 0, sizeof(double) * 3 * LCEM_NREACTION);
    int rc = need_constraints(s, err);
    return rc ? rc : lcem_prob_reactions(s->prob, s->x, total, err);
}

const char *lcem_scene_reaction_name(const lcem_scene *s, int k)
{
    if (s->net) return k >= 0 && k < s->mb.n ? s->mb.b[k].name : NULL;
    return k >= 0 && k <= LCEM_EDGE_TOP && s->edges[k].kind != LCEM_BC_FREE ? lcem_edge_names[k] : NULL;
}

int lcem_scene_sample(lcem_scene *s, int sub, lcem_sample *out, lcem_error *err)
{
    return lcem_scene_sample_lattice(s, sub, LCEM_SAMPLE_TERMS, out, err);
}

int lcem_scene_sample_lattice(lcem_scene *s, int sub, unsigned what, lcem_sample *out, lcem_error *err)
{
    lcem_assembler a;
    lcem_prob_assembler(s->prob, &a);
    if (s->net) return lcem_loop_sample(&a, s->net, &s->ltab, s->xref, s->x, sub, what, out, err);
    return lcem_sample_lattice(&a, s->x, sub, what, out, err);
}

int lcem_scene_sample_control(lcem_scene *s, const double *ctrl, int sub, lcem_sample *out, lcem_error *err)
{
    lcem_assembler a;
    lcem_prob_assembler(s->prob, &a);
    if (s->net) return lcem_loop_sample(&a, s->net, &s->ltab, s->xref, ctrl, sub, 0, out, err);
    return lcem_sample_lattice(&a, ctrl, sub, 0, out, err);
}

int lcem_scene_sample_points(lcem_scene *s, const double *X, int64_t n, unsigned what, lcem_sample *out,
                             lcem_error *err)
{
    lcem_assembler a;
    lcem_prob_assembler(s->prob, &a);
    if (s->net) return lcem_loop_sample_points(&a, s->net, &s->ltab, s->xref, s->x, X, n, what, out, err);
    return lcem_sample_points(&a, s->x, X, n, what, out, err);
}

/* ---- clones on other meshes ---------------------------------------------------------- */

/* The terms of s, their callbacks and switches, into the new scene c. */
static int copy_terms(lcem_scene *c, const lcem_scene *s, lcem_error *err)
{
    int rc = LCEM_OK;
    for (int t = 0; t < s->nterms && !rc; t++) {
        const lcem_term *src = s->terms[t];
        const term_fields *cb = &s->fields[t];
        int k = lcem_scene_add_term(c, src->label, src->ops, src->values, cb->fn, cb->ud, err);
        rc = k < 0 ? k : lcem_scene_enable_term(c, k, src->enabled, err);
        if (rc) lcem_error_prefix(err, "term '%s': ", src->label);
    }
    return rc;
}

int lcem_scene_clone(lcem_scene **out, const lcem_scene *s, const int cells[2], lcem_error *err)
{
    *out = NULL;
    if (s->net) return lcem_scene_refuse_loop(s, "a copy on another rectangle (multigrid)", err);
    if (s->curved)
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "a scene with a curved reference cannot be cloned on %dx%d cells",
                              cells[0], cells[1]);
    lcem_scene_opts o = s->opts;
    o.cells[0] = cells[0];
    o.cells[1] = cells[1];
    o.levels = 1;
    lcem_scene *c;
    int rc = lcem_scene_create(&c, &o, err);
    if (!rc) rc = copy_terms(c, s, err);
    for (int e = 0; e < 4 && !rc; e++) {
        const lcem_edge_spec *b = &s->edges[e];
        if (b->kind != LCEM_BC_FREE)
            rc = lcem_scene_set_edge(c, (lcem_edge)e, (lcem_bc_kind)b->kind, b->gamma, b->gamma_ud, b->slope,
                                     b->slope_ud, err);
    }
    if (!rc) rc = lcem_scene_build_constraints(c, err);
    if (rc) {
        lcem_scene_destroy(&c);
        return rc;
    }
    *out = c;
    return LCEM_OK;
}

void lcem_scene_interrupt(lcem_scene *s) { s->interrupt = 1; }
int lcem_scene_interrupted(const lcem_scene *s) { return s->interrupt != 0; }
void lcem_scene_clear_interrupt(lcem_scene *s) { s->interrupt = 0; }
