/*
 * core/problem/problem.c - the problem object (see problem.h).
 */
#include "problem/problem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bc/weakbc.h"
#include "fem/mass.h"

struct lcem_prob {
    lcem_prob_desc d;
    lcem_term *const *terms;
    int nterms;
    lcem_dofmap map;
    int have_map;
    lcem_pattern pat; /* built on first Hessian request */
    int have_pat;
    lcem_pattern npat; /* nodal pattern: built on first LCEM_HESS_SCALAR request */
    int have_npat;
    double *kval;     /* the scalar reference K in npat */
    int *kpos;        /* pat.nnz: the K entry of each Hessian entry, -1 across coordinates */
    lcem_reduced red; /* built on first reduced Hessian request */
    int have_red;
    double *ml;       /* lumped mass per free variable (with the map) */
    double *mass_red; /* consistent mass, reduced values (lazily) */
    /* scratch */
    double *xs;       /* a full configuration */
    double *gx;       /* a full gradient */
    double *hfull;    /* full Hessian values (with the pattern) */
    lcem_pool *pool;  /* the assembly's persistent thread team (threads > 1) */
    double *xref;     /* with weak edges: the reference the penalty is scaled at */
};

static int nomem(lcem_error *err, const char *what)
{
    return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for %s", what);
}

/* control points of either discretisation */
static int64_t nnodes(const lcem_prob *p) { return p->d.patches ? p->d.patches->nnodes : p->d.mesh->nnodes; }

int lcem_prob_create(lcem_prob **out, const lcem_prob_desc *d, lcem_error *err)
{
    *out = NULL;
    lcem_prob *p = calloc(1, sizeof *p);
    if (!p) return nomem(err, "the problem");
    p->d = *d;
    size_t nf = 3 * (size_t)nnodes(p);
    p->xs = malloc(sizeof(double) * nf);
    p->gx = malloc(sizeof(double) * nf);
    if (!p->xs || !p->gx) {
        lcem_prob_destroy(&p);
        return nomem(err, "the problem's scratch");
    }
    if (d->threads > 1) {
        int rc = lcem_pool_create(&p->pool, d->threads, err);
        if (rc) {
            lcem_prob_destroy(&p);
            return rc;
        }
    }
    *out = p;
    return LCEM_OK;
}

void lcem_prob_drop_constraints(lcem_prob *p)
{
    if (p->have_red) lcem_reduced_free(&p->red);
    if (p->have_map) lcem_dofmap_free(&p->map);
    free(p->ml);
    free(p->mass_red);
    free(p->xref);
    p->ml = p->mass_red = p->xref = NULL;
    p->have_red = p->have_map = 0;
}

void lcem_prob_destroy(lcem_prob **pp)
{
    lcem_prob *p = pp ? *pp : NULL;
    if (!p) return;
    lcem_prob_drop_constraints(p);
    if (p->have_pat == 1) lcem_pattern_free(&p->pat);
    if (p->have_npat) lcem_pattern_free(&p->npat);
    free(p->kval);
    free(p->kpos);
    free(p->xs);
    free(p->gx);
    free(p->hfull);
    lcem_pool_destroy(&p->pool);
    free(p);
    *pp = NULL;
}

void lcem_prob_set_terms(lcem_prob *p, lcem_term *const *terms, int nterms)
{
    p->terms = terms;
    p->nterms = nterms;
}

/* the lumped mass per free variable of a new map */
static int map_mass(lcem_prob *p, lcem_error *err)
{
    int64_t n = p->map.n_free;
    p->ml = malloc(sizeof(double) * (size_t)(n ? n : 1));
    if (!p->ml) {
        lcem_prob_drop_constraints(p);
        return nomem(err, "the lumped mass");
    }
    for (int64_t k = 0; k < n; k++) p->ml[k] = p->d.lumped[p->map.free_dof[k] / 3];
    return LCEM_OK;
}

/* With weak edges: the reference the penalty is scaled at, on first use,
 * when the terms are final. */
static int keep_reference(lcem_prob *p, const double *xref, lcem_error *err)
{
    if (!p->map.weak) return LCEM_OK;
    const size_t n = 3 * (size_t)nnodes(p);
    p->xref = malloc(sizeof(double) * n);
    if (!p->xref) {
        lcem_prob_drop_constraints(p);
        return nomem(err, "the weak edges' reference");
    }
    memcpy(p->xref, xref, sizeof(double) * n);
    return LCEM_OK;
}

int lcem_prob_set_constraints(lcem_prob *p, const lcem_edge_spec edges[4], int pin, const double *xref,
                              lcem_error *err)
{
    lcem_prob_drop_constraints(p);
    if (p->d.patches)
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "an unstructured mesh's constraints come from lcem_prob_set_dofmap");
    int rc = lcem_dofmap_build(&p->map, p->d.mesh, edges, pin, xref, err);
    if (rc) return rc;
    p->have_map = 1;
    return map_mass(p, err) ? LCEM_ERR_NOMEM : keep_reference(p, xref, err);
}

int lcem_prob_set_dofmap(lcem_prob *p, lcem_dofmap *d, const double *xref, lcem_error *err)
{
    lcem_prob_drop_constraints(p);
    if (d->n_full != 3 * nnodes(p) || (d->weak && !xref)) {
        int64_t n = d->n_full;
        const int weak = d->weak != NULL;
        lcem_dofmap_free(d);
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "a dof map of %lld coordinates%s for a problem of %lld",
                              (long long)n, weak ? " with weak edges but no reference" : "",
                              (long long)(3 * nnodes(p)));
    }
    p->map = *d;
    memset(d, 0, sizeof *d);
    p->have_map = 1;
    return map_mass(p, err) ? LCEM_ERR_NOMEM : keep_reference(p, xref, err);
}

int lcem_prob_has_constraints(const lcem_prob *p) { return p->have_map; }

void lcem_prob_tables_changed(lcem_prob *p)
{
    /* the dof map depends on the reference (pinning values, dead corners),
     * the masses on the tables */
    lcem_prob_drop_constraints(p);
}

lcem_pool *lcem_prob_pool(const lcem_prob *p) { return p->pool; }

const lcem_dofmap *lcem_prob_dofmap(const lcem_prob *p) { return p->have_map ? &p->map : NULL; }

/* ---- patterns ---------------------------------------------------------------- */

static int need_pattern(lcem_prob *p, lcem_error *err)
{
    if (p->have_pat) return LCEM_OK;
    if (p->d.patches) { /* its pattern, borrowed: a copy of the view (never freed here) */
        p->pat = p->d.patches->pat;
        p->hfull = malloc(sizeof(double) * (size_t)(p->pat.nnz ? p->pat.nnz : 1));
        if (!p->hfull) return nomem(err, "the Hessian");
        p->have_pat = 2;
        return LCEM_OK;
    }
    int rc = lcem_pattern_build(&p->pat, p->d.mesh, err);
    if (rc) return rc;
    p->have_pat = 1;
    p->hfull = malloc(sizeof(double) * (size_t)p->pat.nnz);
    if (!p->hfull) return nomem(err, "the Hessian");
    return LCEM_OK;
}

/* The nodal pattern of the scalar reference K and the map from the
 * Hessian's pattern into it: entry (row 3r + a, column 3c + b) is K's
 * (row r, column c) if a == b (the orientation in which the 3 x 3 path
 * computes it: the same bits), else an exact zero of LCEM_HESS_SCALAR. */
static int need_nodal(lcem_prob *p, lcem_error *err)
{
    int rc = need_pattern(p, err);
    if (rc || p->have_npat) return rc;
    if ((rc = lcem_pattern_build_nodal(&p->npat, p->d.mesh, err)) != 0) return rc;
    p->have_npat = 1;
    p->kval = malloc(sizeof(double) * (size_t)(p->npat.nnz > 0 ? p->npat.nnz : 1));
    p->kpos = malloc(sizeof(int) * (size_t)(p->pat.nnz > 0 ? p->pat.nnz : 1));
    if (!p->kval || !p->kpos) return nomem(err, "the scalar reference operator");
    const lcem_pattern *h = &p->pat, *k = &p->npat;
    const lcem_mesh *m = p->d.mesh;
    const int self = lcem_pattern_offset(h, 0, 0);
    int back[LCEM_STENCIL]; /* the offset from the row node back to the column node */
    for (int o = 0; o < LCEM_STENCIL; o++) back[o] = lcem_pattern_offset(h, -h->offdi[o], -h->offdj[o]);
    for (int64_t c = 0; c < m->nnodes; c++) {
        int ci, cj;
        lcem_mesh_node_ij(m, c, &ci, &cj);
        for (int b = 0; b < 3; b++) {
            int q = h->colptr[3 * c + b];
            for (int o = 0; o <= self; o++) { /* the order of lcem_pattern_build */
                if (h->rank[c * LCEM_STENCIL + o] < 0) continue;
                const int64_t r = lcem_mesh_node(m, ci + h->offdi[o], cj + h->offdj[o]);
                const int na = o == self ? b + 1 : 3;
                for (int a = 0; a < na; a++) p->kpos[q++] = a == b ? lcem_pattern_npos(k, r, back[o]) : -1;
            }
        }
    }
    return LCEM_OK;
}

static int need_reduced(lcem_prob *p, lcem_error *err)
{
    if (!p->have_map)
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "the problem has no constraints yet (lcem_prob_set_constraints)");
    int rc = need_pattern(p, err);
    if (rc || p->have_red) return rc;
    rc = lcem_reduced_build(&p->red, &p->pat, &p->map, err);
    if (rc) return rc;
    p->have_red = 1;
    return LCEM_OK;
}

int lcem_prob_hessian_pattern(lcem_prob *p, int reduced, lcem_csc *csc, lcem_error *err)
{
    memset(csc, 0, sizeof *csc);
    int rc = reduced ? need_reduced(p, err) : need_pattern(p, err);
    if (rc) return rc;
    csc->nrow = csc->ncol = reduced ? p->red.n : p->pat.n;
    csc->colptr = reduced ? p->red.colptr : p->pat.colptr;
    csc->rowind = reduced ? p->red.rowind : p->pat.rowind;
    csc->upper = 1;
    return LCEM_OK;
}

int lcem_prob_hessian_built(const lcem_prob *p, int reduced) { return reduced ? p->have_red : p->have_pat; }

void lcem_prob_reduce_hessian(const lcem_prob *p, const double *hfull, double *hred)
{
    lcem_reduced_apply(&p->red, hfull, hred);
}

const lcem_pattern *lcem_prob_pattern(lcem_prob *p, lcem_error *err) { return need_pattern(p, err) ? NULL : &p->pat; }

const lcem_reduced *lcem_prob_reduced(lcem_prob *p, lcem_error *err) { return need_reduced(p, err) ? NULL : &p->red; }

/* ---- terms ------------------------------------------------------------------- */

int lcem_prob_enabled_terms(const lcem_prob *p)
{
    int n = 0;
    for (int t = 0; t < p->nterms; t++) n += p->terms[t]->enabled;
    return n;
}

const char *lcem_prob_term_without_hessian(const lcem_prob *p)
{
    for (int t = 0; t < p->nterms; t++)
        if (p->terms[t]->enabled && !(p->terms[t]->ops->caps & LCEM_ENERGY_HESSIAN)) return p->terms[t]->label;
    return NULL;
}

int lcem_prob_has_hessian(const lcem_prob *p) { return lcem_prob_term_without_hessian(p) == NULL; }

void lcem_prob_assembler(const lcem_prob *p, lcem_assembler *a)
{
    *a = (lcem_assembler){
        .mesh = p->d.mesh,
        .tab = p->d.tab,
        .pat = p->have_pat ? &p->pat : NULL,
        .terms = p->terms,
        .nterms = p->nterms,
        .threads = p->d.threads,
        .pool = p->pool,
        .patches = p->d.patches,
    };
}

/* ---- evaluation ---------------------------------------------------------------- */

/* The penalty of weakly imposed edges (bc/weakbc.h), scaled once per map
 * by the diagonal of the enabled terms' Hessian at the reference. */
static int weak_scale(lcem_prob *p, lcem_error *err)
{
    int rc = need_pattern(p, err);
    if (rc) return rc;
    const int64_t nn = nnodes(p);
    double e[LCEM_MAX_TERMS], *h = malloc(sizeof(double) * (size_t)p->pat.nnz),
                              *diag = malloc(sizeof(double) * 6 * (size_t)nn);
    if (!h || !diag) {
        free(h);
        free(diag);
        return nomem(err, "scaling the weak edges");
    }
    lcem_assembler a;
    lcem_prob_assembler(p, &a);
    /* the Hessian comes with a gradient (one pass computes both) */
    lcem_asm_out out = {.energy = e, .grad = diag + 3 * nn, .hval = h, .hflags = LCEM_HESS_PSD,
                        .admissible = 1, .bad_element = -1};
    rc = lcem_assemble(&a, p->xref, &out, err);
    /* either discretisation's pattern: the diagonal by search */
    for (int64_t k = 0; k < 3 * nn && !rc; k++) {
        const int pos = lcem_pattern_find(&p->pat, k, k);
        diag[k] = pos >= 0 ? h[pos] : 0.0;
    }
    if (!rc) rc = lcem_weak_scale(p->map.weak, nn, diag, err);
    free(h);
    free(diag);
    return rc;
}

int lcem_prob_eval_full(lcem_prob *p, const double *x, lcem_prob_eval *e, lcem_error *err)
{
    const int want_h = (e->want & LCEM_WANT_HESS) != 0, want_g = want_h || (e->want & LCEM_WANT_GRAD);
    /* LCEM_HESS_SCALAR through 12 x 12 element matrices of K, not the
     * 36 x 36 ones of K (x) I3 (the same operator: fem/assembly.h) */
    const int nodal = want_h && (e->hflags & LCEM_HESS_SCALAR) && !p->d.patches;
    int rc = nodal ? need_nodal(p, err) : want_h ? need_pattern(p, err) : LCEM_OK;
    if (rc) return rc;
    if (want_g && !e->grad) e->grad = p->gx;
    if (want_h && !e->hess) e->hess = p->hfull;
    lcem_assembler a;
    lcem_prob_assembler(p, &a);
    if (nodal) a.npat = &p->npat;
    double en[LCEM_MAX_TERMS];
    lcem_asm_out out = {
        .energy = en,
        .grad = want_g ? e->grad : NULL,
        .hval = want_h && !nodal ? e->hess : NULL,
        .kval = nodal ? p->kval : NULL,
        .hflags = e->hflags,
        .elem_energy = NULL,
        .admissible = 1,
        .bad_element = -1,
    };
    rc = lcem_assemble(&a, x, &out, err);
    if (rc) return rc;
    for (int q = 0; nodal && q < p->pat.nnz; q++) e->hess[q] = p->kpos[q] >= 0 ? p->kval[p->kpos[q]] : 0.0;
    e->penalty = 0;
    if (out.admissible && p->have_map && p->map.weak) {
        /* its Hessian is isotropic (scalar blocks times I3): the same for
         * LCEM_HESS_SCALAR */
        rc = p->map.weak->scaled ? LCEM_OK : weak_scale(p, err);
        if (!rc) rc = lcem_weak_eval(p->map.weak, x, out.grad, want_h ? e->hess : NULL, &p->pat, err);
        if (rc) return rc;
        e->penalty = p->map.weak->energy;
    }
    double tot = e->penalty;
    for (int t = 0; t < p->nterms; t++) {
        e->term[t] = en[t];
        tot += en[t];
    }
    e->total = out.admissible ? tot : INFINITY;
    e->admissible = out.admissible;
    e->bad_element = out.bad_element;
    if (want_g && !out.admissible) memset(e->grad, 0, sizeof(double) * 3 * (size_t)nnodes(p));
    return LCEM_OK;
}

int lcem_prob_eval_free(lcem_prob *p, const double *z, lcem_prob_eval *e, lcem_error *err)
{
    const int want_h = (e->want & LCEM_WANT_HESS) != 0, want_g = want_h || (e->want & LCEM_WANT_GRAD);
    int rc = want_h ? need_reduced(p, err) : LCEM_OK;
    if (rc) return rc;
    if (!p->have_map) return need_reduced(p, err);
    double *gz = e->grad, *hz = e->hess;
    lcem_dofmap_expand(&p->map, z, p->xs);
    lcem_prob_eval full = {.want = e->want, .hflags = e->hflags};
    rc = lcem_prob_eval_full(p, p->xs, &full, err);
    if (rc) return rc;
    memcpy(e->term, full.term, sizeof e->term);
    e->total = full.total;
    e->penalty = full.penalty;
    e->admissible = full.admissible;
    e->bad_element = full.bad_element;
    if (want_g && gz) {
        if (full.admissible)
            lcem_dofmap_reduce(&p->map, full.grad, gz);
        else
            memset(gz, 0, sizeof(double) * (size_t)p->map.n_free);
    }
    if (want_h && hz) lcem_reduced_apply(&p->red, full.hess, hz);
    e->grad = gz;
    e->hess = hz;
    return LCEM_OK;
}

/* ---- the dof map ----------------------------------------------------------------- */

void lcem_prob_expand(const lcem_prob *p, const double *z, double *x) { lcem_dofmap_expand(&p->map, z, x); }
void lcem_prob_restrict(const lcem_prob *p, const double *x, double *z) { lcem_dofmap_restrict(&p->map, x, z); }
void lcem_prob_reduce(const lcem_prob *p, const double *gx, double *gz) { lcem_dofmap_reduce(&p->map, gx, gz); }
void lcem_prob_apply(const lcem_prob *p, double *x) { lcem_dofmap_apply(&p->map, x); }
void lcem_prob_hold_pins(lcem_prob *p, const double *x)
{
    if (p->have_map) lcem_dofmap_hold_pins(&p->map, x);
}
void lcem_prob_project(const lcem_prob *p, double *x) { lcem_dofmap_project(&p->map, x); }
int lcem_prob_weak(const lcem_prob *p) { return p->have_map && p->map.weak != NULL; }

/* ---- scales ----------------------------------------------------------------------- */

const double *lcem_prob_mass_free(const lcem_prob *p) { return p->ml; }

int lcem_prob_mass_consistent(lcem_prob *p, const double **val, lcem_error *err)
{
    *val = NULL;
    int rc = need_reduced(p, err);
    if (rc) return rc;
    if (!p->mass_red) {
        double *mf = malloc(sizeof(double) * (size_t)p->pat.nnz);
        p->mass_red = malloc(sizeof(double) * (size_t)(p->red.nnz ? p->red.nnz : 1));
        if (!mf || !p->mass_red) {
            free(mf);
            free(p->mass_red);
            p->mass_red = NULL;
            return nomem(err, "the consistent mass");
        }
        if (p->d.patches)
            lcem_loop_patches_mass(p->d.patches, mf);
        else
            lcem_mass_consistent(p->d.mesh, p->d.tab, &p->pat, mf);
        lcem_reduced_apply(&p->red, mf, p->mass_red);
        free(mf);
    }
    *val = p->mass_red;
    return LCEM_OK;
}

double lcem_prob_stress_scale(const lcem_prob *p)
{
    if (p->d.stress_scale > 0) return p->d.stress_scale;
    double sig = 0;
    for (int t = 0; t < p->nterms; t++) {
        const lcem_term *term = p->terms[t];
        if (term->stress_index >= 0 && term->stress > sig) sig = term->stress;
    }
    return sig > 0 ? sig : 1.0;
}

double lcem_prob_gnorm(const lcem_prob *p, const double *gz)
{
    const double sig = lcem_prob_stress_scale(p);
    double sum = 0;
    for (int64_t k = 0; k < p->map.n_free; k++) {
        double q = gz[k] / sig;
        sum += q * q / p->ml[k];
    }
    return sqrt(sum);
}

/* The power of two nearest to v > 0 (in the log). */
static double pow2_near(double v) { return ldexp(1.0, (int)lround(log2(v))); }

void lcem_prob_units(const lcem_prob *p, double *length, double *stress)
{
    const double area = p->d.patches ? p->d.patches->tab->area : p->d.mesh->l1 * p->d.mesh->l2;
    *length = pow2_near(sqrt(area));
    *stress = pow2_near(lcem_prob_stress_scale(p));
}

/* ---- reactions ---------------------------------------------------------------------- */

int lcem_prob_reactions(lcem_prob *p, const double *x, double total[LCEM_NREACTION][3], lcem_error *err)
{
    memset(total, 0, sizeof(double) * 3 * LCEM_NREACTION);
    if (!p->have_map) return need_reduced(p, err);
    lcem_prob_eval e = {.want = LCEM_WANT_GRAD};
    int rc = lcem_prob_eval_full(p, x, &e, err);
    if (rc) return rc;
    if (!e.admissible) return lcem_error_set(err, LCEM_ERR_NUMERIC, "reactions at an inadmissible configuration");
    const lcem_dofmap *d = &p->map;
    for (int64_t k = 0; k < d->n_full; k++) {
        const int slot = lcem_owner_slot(d->owner[k]);
        if (d->kind[k] == LCEM_DOF_FREE || slot < 0) continue;
        double w = d->kind[k] == LCEM_DOF_DEPENDENT ? 1 - d->s[k] : 1;
        total[slot][k % 3] += e.grad[k] * w;
    }
    if (d->weak) lcem_weak_reactions(d->weak, x, total); /* a penalty: no rows */
    return LCEM_OK;
}

void lcem_prob_reactions_from_multipliers(const lcem_prob *p, const double *x, const double *mult,
                                          double total[LCEM_NREACTION][3])
{
    /* the force the edges exert is -A^T lambda, row by row onto its owner */
    memset(total, 0, sizeof(double) * 3 * LCEM_NREACTION);
    const lcem_dofmap *d = &p->map;
    for (int64_t r = 0; r < d->m; r++) {
        int64_t k = d->row_dof[r];
        const int slot = lcem_owner_slot(d->owner[k]);
        if (slot < 0 || !isfinite(mult[r])) continue;
        double w = 0;
        for (int q = d->rowptr[r]; q < d->rowptr[r + 1]; q++) w += d->val[q];
        total[slot][k % 3] -= mult[r] * w;
    }
    if (d->weak) lcem_weak_reactions(d->weak, x, total);
}
