/* core/mg/mg.c - the multigrid hierarchy, its set-up and its cycle (see
 * mg.h). */
#include "mg/mg.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fem/sample.h"
#include "util/lcem_clock.h"
#include "util/lcem_vec.h"
#include "mg/coarse.h"
#include "mg/csr.h"
#include "mg/smooth.h"
#include "mg/transfer.h"

typedef struct level {
    lcem_scene *clone;       /* levels >= 1 (level 0 is the owner's scene) */
    lcem_scene *scene;
    lcem_prob *prob;
    const lcem_mesh *mesh;
    const lcem_dofmap *map;
    int n;
    int64_t *node;           /* control point of each unknown (smoother blocks) */
    lcem_csr A;              /* this level's operator */
    int have_A;
    int64_t *pos, nnz_csc;   /* assembled levels: scatter of the CSC Hessian */
    double *hval;            /* assembled levels: reduced Hessian values */
    double *z;               /* rediscretised levels: the clone's free variables */
    lcem_csr P, PT;          /* levels < last: from level + 1 to this one */
    int64_t inconsistent;
    lcem_csr AP;             /* Galerkin: A P towards level + 1 */
    int64_t *mirror;         /* Galerkin levels >= 1: transposed positions of A */
    lcem_mg_smoother sm;
    int have_sm;
    double *b, *x, *r, *keep, *acc; /* cycle work */
} level;

struct lcem_mg {
    lcem_mg_opts o;
    lcem_scene *s;
    int nl;
    level lv[LCEM_MG_MAX_LEVELS];
    lcem_mg_direct *direct;
    unsigned flags;
    int built;               /* structures exist for `flags` */
    int ready;               /* a set-up succeeded */
    double *acc;             /* spgemm accumulator */
    double *xfine;           /* rediscretised: the level-0 configuration */
    lcem_pool *team;         /* the level-0 problem's thread team (borrowed) */
    lcem_mg_info info;
};

static int nomem(lcem_error *err, const char *what)
{
    return lcem_error_set(err, LCEM_ERR_NOMEM, "multigrid: out of memory for %s", what);
}

/* ---- structures that depend on the flags --------------------------------------- */

static void free_operators(lcem_mg *mg)
{
    for (int k = 0; k < mg->nl; k++) {
        level *L = &mg->lv[k];
        lcem_csr_free(&L->A);
        lcem_csr_free(&L->AP);
        free(L->pos);
        free(L->hval);
        free(L->mirror);
        L->pos = L->mirror = NULL;
        L->hval = NULL;
        L->have_A = 0;
        if (L->have_sm) lcem_mg_smoother_free(&L->sm);
        L->have_sm = 0;
    }
    lcem_mg_direct_free(&mg->direct);
    mg->built = mg->ready = 0;
}

void lcem_mg_destroy(lcem_mg **pm)
{
    lcem_mg *mg = pm ? *pm : NULL;
    if (!mg) return;
    free_operators(mg);
    for (int k = 0; k < mg->nl; k++) {
        level *L = &mg->lv[k];
        lcem_csr_free(&L->P);
        lcem_csr_free(&L->PT);
        free(L->node);
        free(L->z);
        free(L->b);
        free(L->x);
        free(L->r);
        free(L->keep);
        free(L->acc);
        lcem_scene_destroy(&L->clone);
    }
    free(mg->acc);
    free(mg->xfine);
    free(mg);
    *pm = NULL;
}

/* ---- the hierarchy ---------------------------------------------------------------- */

static int level_init(level *L, lcem_scene *s, lcem_error *err)
{
    L->scene = s;
    int rc = lcem_scene_problem(s, &L->prob, err);
    if (rc) return rc;
    L->mesh = lcem_scene_mesh(s);
    L->map = lcem_prob_dofmap(L->prob);
    L->n = (int)L->map->n_free;
    size_t n = (size_t)(L->n > 0 ? L->n : 1);
    L->node = malloc(sizeof(int64_t) * n);
    L->z = malloc(sizeof(double) * n);
    L->b = malloc(sizeof(double) * n);
    L->x = malloc(sizeof(double) * n);
    L->r = malloc(sizeof(double) * n);
    L->keep = malloc(sizeof(double) * n);
    L->acc = malloc(sizeof(double) * n);
    if (!L->node || !L->z || !L->b || !L->x || !L->r || !L->keep || !L->acc) return nomem(err, "a level");
    for (int k = 0; k < L->n; k++) L->node[k] = L->map->free_dof[k] / 3;
    return LCEM_OK;
}

/* Clones on cells / 2, / 4 ... while the mesh allows and the level above is
 * larger than coarse_size. */
static int make_levels(lcem_mg *mg, lcem_error *err)
{
    int maxl = mg->o.max_levels > 0 && mg->o.max_levels < LCEM_MG_MAX_LEVELS ? mg->o.max_levels : LCEM_MG_MAX_LEVELS;
    int rc = level_init(&mg->lv[0], mg->s, err);
    mg->nl = 1;
    while (!rc && mg->nl < maxl) {
        const level *F = &mg->lv[mg->nl - 1];
        int cells[2] = {F->mesh->nx / 2, F->mesh->ny / 2};
        if (F->mesh->nx % 2 || F->mesh->ny % 2 || cells[0] < 2 || cells[1] < 2 || F->n <= mg->o.coarse_size) break;
        level *C = &mg->lv[mg->nl];
        rc = lcem_scene_clone(&C->clone, mg->s, cells, err);
        mg->nl++;
        if (!rc) rc = level_init(C, C->clone, err);
        if (rc) lcem_error_prefix(err, "multigrid level %dx%d: ", cells[0], cells[1]);
    }
    for (int k = 0; k + 1 < mg->nl && !rc; k++) {
        level *F = &mg->lv[k], *C = &mg->lv[k + 1];
        rc = lcem_mg_prolongation(C->mesh, C->map, F->mesh, F->map, mg->o.projection, &F->P, &F->inconsistent, err);
        if (!rc) rc = lcem_csr_transpose(&F->P, &F->PT, err);
    }
    return rc;
}

static int check_opts(const lcem_mg_opts *o, lcem_error *err)
{
    if (o->max_levels < 0 || o->coarse_size < 1 || (o->coarse_op != LCEM_MG_GALERKIN && o->coarse_op != LCEM_MG_REDISCRETISED) ||
        (o->smoother != LCEM_MG_CHEBYSHEV && o->smoother != LCEM_MG_SGS) || o->degree < 1 || o->degree > 64 ||
        !(o->ratio > 1.0) || o->gamma < 1 || o->gamma > 2 ||
        (o->projection != LCEM_MG_PROJ_INJECT && o->projection != LCEM_MG_PROJ_LSQ) || o->strip < 0 || o->strip > 16)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "multigrid: bad settings (max_levels %d, coarse_size %d, coarse_op %d, smoother %d, "
                              "degree %d, ratio %g, gamma %d, projection %d, strip %d)",
                              o->max_levels, o->coarse_size, o->coarse_op, o->smoother, o->degree, o->ratio, o->gamma,
                              o->projection, o->strip);
    return LCEM_OK;
}

int lcem_mg_create(lcem_mg **out, lcem_scene *s, const lcem_mg_opts *o, lcem_error *err)
{
    *out = NULL;
    int rc = check_opts(o, err);
    if (!rc) rc = lcem_scene_refuse_loop(s, "multigrid (its levels are copies on coarser rectangles)", err);
    if (rc) return rc;
    if (!lcem_scene_is_flat(s))
        return lcem_error_set(err, LCEM_ERR_UNSUPPORTED, "multigrid: needs a flat reference (the levels are clones)");
    if (!lcem_scene_has_support(s))
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "multigrid: the sheet has no prescribed edge and no pinning; its rigid-body motions "
                              "make every level singular (set pin = true)");
    lcem_mg *mg = calloc(1, sizeof *mg);
    if (!mg) return nomem(err, "the hierarchy");
    mg->o = *o;
    mg->s = s;
    double t0 = lcem_clock_now();
    rc = make_levels(mg, err);
    if (!rc) mg->team = lcem_prob_pool(mg->lv[0].prob);
    size_t nmax = 1;
    for (int k = 0; k < mg->nl; k++) nmax = (size_t)mg->lv[k].n > nmax ? (size_t)mg->lv[k].n : nmax;
    if (!rc && !(mg->acc = calloc(nmax, sizeof(double)))) rc = nomem(err, "the hierarchy");
    if (rc) {
        lcem_mg_destroy(&mg);
        return rc;
    }
    mg->info.t_create = lcem_clock_now() - t0;
    *out = mg;
    return LCEM_OK;
}

/* ---- operators ------------------------------------------------------------------------ */

/* The reduced Hessian model `flags` of level L at its free variables z
 * into L->hval (or use hval), then into L->A (structure on first use:
 * LCEM_HESS_SCALAR keeps only same-coordinate entries, its others being
 * exact zeros). */
static int assembled_operator(lcem_mg *mg, level *L, const double *z, const double *hval, lcem_error *err)
{
    lcem_csc csc;
    int rc = lcem_prob_hessian_pattern(L->prob, 1, &csc, err);
    if (rc) return rc;
    int64_t nq = csc.colptr[csc.ncol];
    if (!L->have_A) {
        unsigned char *keep = NULL;
        if (mg->flags & LCEM_HESS_SCALAR) {
            keep = malloc((size_t)(nq > 0 ? nq : 1));
            if (!keep) return nomem(err, "the operator's pattern");
            const int64_t *fd = L->map->free_dof;
            for (int j = 0; j < csc.ncol; j++)
                for (int q = csc.colptr[j]; q < csc.colptr[j + 1]; q++) keep[q] = fd[csc.rowind[q]] % 3 == fd[j] % 3;
        }
        rc = lcem_csr_from_upper(&L->A, &L->pos, csc.ncol, csc.colptr, csc.rowind, keep, err);
        free(keep);
        if (rc) return rc;
        L->nnz_csc = nq;
        L->have_A = 1;
    }
    if (!hval) {
        if (!L->hval && !(L->hval = malloc(sizeof(double) * (size_t)(nq > 0 ? nq : 1)))) return nomem(err, "a Hessian");
        lcem_prob_eval e = {.want = LCEM_WANT_HESS, .hflags = mg->flags, .hess = L->hval};
        rc = lcem_prob_eval_free(L->prob, z, &e, err);
        if (rc) return rc;
        if (!e.admissible)
            return lcem_error_set(err, LCEM_ERR_NUMERIC,
                                  "multigrid: the %dx%d level's configuration is inadmissible (element %lld inverted)",
                                  L->mesh->nx, L->mesh->ny, (long long)e.bad_element);
        hval = L->hval;
    }
    lcem_csr_fill_upper(&L->A, L->pos, nq, hval);
    return LCEM_OK;
}

/* lcem_map_fn: the level-0 surface. */
static int fine_surface(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)err;
    const lcem_mg *mg = ud;
    double d[6][3];
    lcem_surface_eval(mg->lv[0].mesh, mg->xfine, X, d);
    memcpy(out, d[0], sizeof(double) * 3);
    return LCEM_OK;
}

/* Level k + 1 from level k: P^T A P, or the clone's own model at the
 * quasi-interpolant of the level-0 surface. */
static int coarse_operator(lcem_mg *mg, int k, lcem_error *err)
{
    level *F = &mg->lv[k], *C = &mg->lv[k + 1];
    if (mg->o.coarse_op == LCEM_MG_REDISCRETISED) {
        int rc = lcem_scene_set_configuration(C->scene, fine_surface, mg, err);
        if (rc) return rc;
        lcem_prob_restrict(C->prob, lcem_scene_configuration(C->scene), C->z);
        return assembled_operator(mg, C, C->z, NULL, err);
    }
    if (!C->have_A) {
        int rc = lcem_csr_spgemm_symbolic(&F->A, &F->P, &F->AP, err);
        if (!rc) rc = lcem_csr_spgemm_symbolic(&F->PT, &F->AP, &C->A, err);
        if (!rc) rc = lcem_csr_mirror(&C->A, &C->mirror, err);
        if (rc) return rc;
        C->have_A = 1;
    }
    lcem_csr_spgemm_numeric(&F->A, &F->P, &F->AP, mg->acc);
    lcem_csr_spgemm_numeric(&F->PT, &F->AP, &C->A, mg->acc);
    lcem_csr_symmetrize(&C->A, C->mirror);
    return LCEM_OK;
}

static void record_info(lcem_mg *mg)
{
    lcem_mg_info *in = &mg->info;
    in->levels = mg->nl;
    double work = 0, nnz0 = (double)mg->lv[0].A.rowptr[mg->lv[0].n], visits = 1;
    for (int k = 0; k < mg->nl; k++) {
        const level *L = &mg->lv[k];
        in->cells[k][0] = L->mesh->nx;
        in->cells[k][1] = L->mesh->ny;
        in->n[k] = L->n;
        in->nnz[k] = L->A.rowptr[L->n];
        in->inconsistent[k] = k + 1 < mg->nl ? L->inconsistent : 0;
        in->lmax[k] = L->have_sm ? L->sm.lmax : 0;
        if (k + 1 < mg->nl) {
            double prods = 2.0 * mg->o.degree + (mg->o.smoother == LCEM_MG_SGS);
            work += visits * (prods * (double)in->nnz[k] + 2.0 * (double)L->P.rowptr[L->n]);
            if (k + 2 < mg->nl) visits *= mg->o.gamma;
        }
    }
    in->cycle_work = nnz0 > 0 ? work / nnz0 : 0;
}

/* The strips of level L: the first o.strip lines of control points along
 * each free edge (bottom, top, left, right; a node claimed by an earlier
 * strip stays there), ordered along the edge, line by line, coordinate by
 * coordinate: a bandwidth of a few lines' worth of unknowns. */
static int level_strips(const lcem_mg *mg, const level *L, int *ns, int *idx[4], int cnt[4], lcem_error *err)
{
    static const lcem_edge order[4] = {LCEM_EDGE_BOTTOM, LCEM_EDGE_TOP, LCEM_EDGE_LEFT, LCEM_EDGE_RIGHT};
    const lcem_mesh *m = L->mesh;
    const int W = mg->o.strip;
    *ns = 0;
    if (W <= 0) return LCEM_OK;
    unsigned char *taken = calloc((size_t)m->nnodes, 1);
    if (!taken) return nomem(err, "the smoother's strips");
    int rc = LCEM_OK;
    for (int q = 0; q < 4 && !rc; q++) {
        lcem_edge e = order[q];
        if (lcem_scene_edge_kind(L->scene, e) != LCEM_BC_FREE) continue;
        const int horiz = e == LCEM_EDGE_BOTTOM || e == LCEM_EDGE_TOP, len = horiz ? m->nx : m->ny;
        int *list = malloc(sizeof(int) * 3 * (size_t)(len + 3) * (size_t)W), c = 0;
        if (!list) {
            rc = nomem(err, "the smoother's strips");
            break;
        }
        for (int t = -1; t <= len + 1; t++)
            for (int l = 0; l < W; l++) {
                int i = horiz ? t : (e == LCEM_EDGE_LEFT ? l - 1 : m->nx + 1 - l);
                int j = !horiz ? t : (e == LCEM_EDGE_BOTTOM ? l - 1 : m->ny + 1 - l);
                if (!lcem_mesh_node_used(m, i, j)) continue;
                int64_t nd = lcem_mesh_node(m, i, j);
                if (taken[nd]) continue;
                taken[nd] = 1;
                for (int k = 0; k < 3; k++)
                    if (L->map->zidx[3 * nd + k] >= 0) list[c++] = (int)L->map->zidx[3 * nd + k];
            }
        idx[*ns] = list;
        cnt[(*ns)++] = c;
    }
    free(taken);
    return rc;
}

/* The smoother of level L (blocks on first use, new values later). */
static int level_smoother(lcem_mg *mg, level *L, lcem_error *err)
{
    if (L->have_sm) {
        lcem_mg_smoother_update(&L->sm, &L->A);
        return LCEM_OK;
    }
    int ns = 0, *idx[4] = {NULL}, cnt[4];
    int rc = level_strips(mg, L, &ns, idx, cnt, err);
    if (!rc)
        rc = lcem_mg_smoother_setup(&L->sm, &L->A, L->node, ns, idx, cnt, mg->o.smoother, mg->o.degree, mg->o.ratio,
                                    err);
    L->have_sm = rc == 0;
    L->sm.team = mg->team;
    for (int t = 0; t < 4; t++) free(idx[t]);
    return rc;
}

int lcem_mg_setup(lcem_mg *mg, const double *z, unsigned flags, const double *hval, lcem_error *err)
{
    double t0 = lcem_clock_now();
    flags &= LCEM_HESS_PSD | LCEM_HESS_SCALAR;
    if (mg->built && flags != mg->flags) free_operators(mg);
    mg->flags = flags;
    mg->built = 1;
    mg->ready = 0;
    int rc = assembled_operator(mg, &mg->lv[0], z, hval, err);
    if (!rc && mg->o.coarse_op == LCEM_MG_REDISCRETISED && mg->nl > 1) {
        if (!mg->xfine && !(mg->xfine = malloc(sizeof(double) * (size_t)mg->lv[0].map->n_full)))
            rc = nomem(err, "the fine configuration");
        if (!rc) lcem_prob_expand(mg->lv[0].prob, z, mg->xfine);
    }
    for (int k = 0; k + 1 < mg->nl && !rc; k++) {
        rc = coarse_operator(mg, k, err);
        if (rc) lcem_error_prefix(err, "multigrid level %dx%d: ", mg->lv[k + 1].mesh->nx, mg->lv[k + 1].mesh->ny);
    }
    for (int k = 0; k + 1 < mg->nl && !rc; k++) rc = level_smoother(mg, &mg->lv[k], err);
    if (!rc) rc = lcem_mg_direct_setup(&mg->direct, &mg->lv[mg->nl - 1].A, &mg->info.shift, err);
    if (rc) return rc;
    mg->ready = 1;
    mg->info.setups++;
    record_info(mg);
    mg->info.t_setup = lcem_clock_now() - t0;
    return LCEM_OK;
}

/* ---- the cycle --------------------------------------------------------------------------- */

/* L->x = cycle applied to L->b (zero start). */
static int cycle(lcem_mg *mg, int l, lcem_error *err)
{
    level *L = &mg->lv[l];
    if (l == mg->nl - 1) return lcem_mg_direct_solve(mg->direct, L->b, L->x, err);
    int n = L->n;
    lcem_vec_zero(L->x, n);
    lcem_mg_smooth(&L->sm, &L->A, L->b, L->x, 1, 0);
    lcem_csr_matvec_team(&L->A, L->x, L->r, mg->team);
    for (int i = 0; i < n; i++) L->r[i] = L->b[i] - L->r[i];
    level *C = &mg->lv[l + 1];
    lcem_csr_matvec_team(&L->PT, L->r, C->b, mg->team);
    int rc = cycle(mg, l + 1, err);
    if (rc) return rc;
    const double *corr = C->x;
    if (mg->o.gamma > 1 && l + 1 < mg->nl - 1) {
        /* W-cycle: the coarse level once more on what its first cycle left */
        lcem_vec_copy(C->acc, C->x, C->n);
        lcem_vec_copy(C->keep, C->b, C->n);
        lcem_csr_matvec_team(&C->A, C->acc, C->r, mg->team);
        for (int i = 0; i < C->n; i++) C->b[i] = C->keep[i] - C->r[i];
        if ((rc = cycle(mg, l + 1, err)) != 0) return rc;
        lcem_vec_axpy(C->acc, 1.0, C->x, C->n);
        corr = C->acc;
    }
    lcem_csr_matvec_team(&L->P, corr, L->r, mg->team);
    lcem_vec_axpy(L->x, 1.0, L->r, n);
    lcem_mg_smooth(&L->sm, &L->A, L->b, L->x, 0, 1);
    return LCEM_OK;
}

int lcem_mg_apply(lcem_mg *mg, const double *r, double *out, lcem_error *err)
{
    if (!mg->ready) return lcem_error_set(err, LCEM_ERR_INTERNAL, "multigrid: applied before a successful set-up");
    level *L = &mg->lv[0];
    lcem_vec_copy(L->b, r, L->n);
    int rc = cycle(mg, 0, err);
    if (rc) return rc;
    lcem_vec_copy(out, L->x, L->n);
    mg->info.applies++;
    return LCEM_OK;
}

void lcem_mg_operator(const lcem_mg *mg, const double *x, double *y) { lcem_csr_matvec_team(&mg->lv[0].A, x, y, mg->team); }

void lcem_mg_get_info(const lcem_mg *mg, lcem_mg_info *info) { *info = mg->info; }

void lcem_mg_describe(const lcem_mg *mg, char *buf, size_t size)
{
    static const char *sm[] = {"Chebyshev", "block Gauss-Seidel"};
    const lcem_mg_info *in = &mg->info;
    int off = snprintf(buf, size, "multigrid: %d levels", mg->nl);
    for (int k = 0; k < mg->nl && off > 0 && (size_t)off < size; k++)
        off += snprintf(buf + off, size - (size_t)off, "%s%dx%d (%lld)", k ? ", " : " ", mg->lv[k].mesh->nx,
                        mg->lv[k].mesh->ny, (long long)mg->lv[k].n);
    char smooth[64];
    if (mg->o.smoother == LCEM_MG_CHEBYSHEV)
        snprintf(smooth, sizeof smooth, "%s degree %d on [lmax/%g, lmax]", sm[0], mg->o.degree, mg->o.ratio);
    else
        snprintf(smooth, sizeof smooth, "%s x %d", sm[1], mg->o.degree);
    if (off > 0 && (size_t)off < size)
        snprintf(buf + off, size - (size_t)off,
                 "; %s coarse operators, %s, %c-cycle, %s projection; one cycle = %.1f products with the fine "
                 "operator; set-up %.2f s",
                 mg->o.coarse_op == LCEM_MG_GALERKIN ? "Galerkin" : "rediscretised", smooth, mg->o.gamma == 1 ? 'V' : 'W',
                 mg->o.projection == LCEM_MG_PROJ_LSQ ? "least-squares" : "injection", in->cycle_work, in->t_setup);
}
