/* core/solve/arclength.c - pseudo-arclength continuation (see arclength.h). */
#include "solve/arclength.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "problem/problem.h"
#include "solve/hfactor.h"
#include "solve/stability.h"
#include "util/lcem_clock.h"
#include "util/lcem_vec.h"

#define MAX_LOCATE 30 /* regula falsi iterations for a fold or a branch point */
#define STATE_PART 1e-6 /* a tangent's state part shorter than this has no direction that counts */

lcem_arclength_opts lcem_arclength_defaults(void)
{
    return (lcem_arclength_opts){.scale = 0, .step = 0.02, .min_step = 1e-6, .max_step = 0.1, .max_points = 500,
                                 .gtol = 1e-8, .max_corrector = 10, .eigenvalues = 2, .locate_tol = 1e-6,
                                 .fd_step = 1e-6, .max_angle = 0.1, .max_correction = 0.1, .switch_branches = 0,
                                 .max_branches = 8};
}

int lcem_arclength_opts_check(const lcem_arclength_opts *o, lcem_error *err)
{
    if (!isfinite(o->from) || !isfinite(o->to) || o->from == o->to)
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'from' = %g and 'to' = %g must be finite and differ",
                              o->from, o->to);
    if (!(o->scale >= 0) || !isfinite(o->scale))
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'scale' = %g must be >= 0 (0: |to - from|)",
                              o->scale);
    if (!(o->step > 0) || !isfinite(o->step))
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'step' = %g must be > 0", o->step);
    if (!(o->min_step > 0) || !(o->min_step <= o->step) || !(o->max_step >= o->step) || !isfinite(o->max_step))
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "continuation: need 0 < 'min_step' <= 'step' <= 'max_step', got %g, %g, %g", o->min_step,
                              o->step, o->max_step);
    if (o->max_points < 2)
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'max_points' = %d must be >= 2", o->max_points);
    if (!(o->gtol > 0) || !isfinite(o->gtol))
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'gtol' = %g must be > 0", o->gtol);
    if (o->max_corrector < 1)
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'max_corrector' = %d must be >= 1",
                              o->max_corrector);
    if (o->eigenvalues < 0 || o->eigenvalues > LCEM_STABILITY_MAX_K)
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'eigenvalues' = %d must be in [0, %d]",
                              o->eigenvalues, LCEM_STABILITY_MAX_K);
    if (!(o->locate_tol > 0) || !(o->fd_step > 0) || !isfinite(o->locate_tol) || !isfinite(o->fd_step))
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'locate_tol' = %g and 'fd_step' = %g must be > 0",
                              o->locate_tol, o->fd_step);
    if (!(o->max_angle > 0) || !(o->max_angle <= M_PI))
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'max_angle' = %g must be in (0, pi]", o->max_angle);
    if (!(o->max_correction > 0) || !isfinite(o->max_correction))
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'max_correction' = %g must be > 0",
                              o->max_correction);
    if (!(o->switch_step >= 0) || !isfinite(o->switch_step))
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'switch_step' = %g must be >= 0 (0: step / 10)",
                              o->switch_step);
    if (o->max_branches < 1 || o->max_branches > LCEM_ARCLENGTH_MAX_BRANCHES)
        return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: 'max_branches' = %d must be in [1, %d]",
                              o->max_branches, LCEM_ARCLENGTH_MAX_BRANCHES);
    if (!o->set) return lcem_error_set(err, LCEM_ERR_INVALID, "continuation: no function sets the parameter");
    return LCEM_OK;
}

void lcem_arclength_result_free(lcem_arclength_result *r)
{
    free(r->pt);
    r->pt = NULL;
    r->n = 0;
}

/* A point of the branch in the continuation's own variables. */
typedef struct node {
    double *z;   /* n free variables (m) */
    double l;    /* scaled parameter */
    double *tz;  /* unit tangent: state part */
    double tl;   /*                parameter part */
    int index;   /* H's negative eigenvalues, -1 unknown */
    double s;    /* arclength */
} node;

typedef struct arc {
    lcem_scene *s;
    lcem_prob *p;
    const lcem_arclength_opts *o;
    lcem_hfactor *f;
    int64_t n;
    size_t nfull;
    const double *m; /* lumped masses of the free variables (the problem's: refreshed by set_param) */
    double W2;       /* (sum m)^2 */
    double scale;    /* parameter units per unit of l */
    double lset;     /* the parameter value the scene has now (scaled), NAN: unknown */
    double *g, *gl, *a, *b, *zt, *xs;
    node trial;      /* the corrector's iterate */
    lcem_arclength_result *r;
    int cur;         /* the branch being followed */
    /* the located branch points to switch at (switch_branches) */
    int nbp;
    node bp[LCEM_ARCLENGTH_MAX_BRANCHES];
    int bp_point[LCEM_ARCLENGTH_MAX_BRANCHES]; /* its index in r->pt */
    int bp_branch[LCEM_ARCLENGTH_MAX_BRANCHES];
} arc;

/* The parameter to scale * l, the problem checked (a boundary motion
 * rebuilds the constraints: the same structure is required). */
static int set_param(arc *A, double l, lcem_error *err)
{
    if (l == A->lset) return LCEM_OK;
    A->lset = NAN;
    int rc = A->o->set(A->o->set_ud, A->scale * l, err);
    if (rc) return rc < 0 ? rc : LCEM_ERR_INVALID;
    lcem_prob *p;
    if ((rc = lcem_scene_problem(A->s, &p, err))) return rc;
    if (p != A->p) return lcem_error_set(err, LCEM_ERR_INTERNAL, "continuation: the scene's problem was replaced");
    if ((rc = lcem_hfactor_check(A->f, err))) return rc;
    A->m = lcem_prob_mass_free(p); /* rebuilt with the constraints (the same values) */
    A->lset = l;
    return LCEM_OK;
}

static double dot_w(const arc *A, const double *u, const double *v)
{
    double s = 0;
    for (int64_t k = 0; k < A->n; k++) s += A->m[k] * u[k] * v[k];
    return s / A->W2;
}

/* g and H at (z, l) into A->g and the factor; A->gl = dg/dl by central
 * differences (the parameter back at l); *gn the stopping norm. */
static int linearise(arc *A, const double *z, double l, double *gn, lcem_error *err)
{
    const double h = A->o->fd_step * fmax(1, fabs(l));
    double gx;
    int rc = set_param(A, l + h, err);
    if (!rc) rc = lcem_hfactor_eval(A->f, z, A->gl, 0, &gx, NULL, err);
    if (!rc) rc = set_param(A, l - h, err);
    if (!rc) rc = lcem_hfactor_eval(A->f, z, A->a, 0, &gx, NULL, err);
    if (!rc) rc = set_param(A, l, err);
    if (!rc) rc = lcem_hfactor_eval(A->f, z, A->g, 1, gn, NULL, err);
    if (rc) return rc;
    A->r->evaluations += 3;
    for (int64_t k = 0; k < A->n; k++) A->gl[k] = (A->gl[k] - A->a[k]) / (2 * h);
    return LCEM_OK;
}

/* The unit tangent at the linearised point (a = H^-1 g_l; t ~ (-a, 1)),
 * oriented along (oz, ol) (or along +l when oz is NULL and ol > 0);
 * nd->index from the factor.  *ok = 0 when H is singular there. */
static int tangent(arc *A, node *nd, const double *oz, double ol, int *ok, lcem_error *err)
{
    int singular, finite;
    *ok = 0;
    int rc = lcem_hfactor_factor(A->f, &singular, err);
    if (rc || singular) return rc;
    if ((rc = lcem_hfactor_solve(A->f, A->gl, A->a, &finite, err)) || !finite) return rc;
    double norm = sqrt(dot_w(A, A->a, A->a) + 1);
    for (int64_t k = 0; k < A->n; k++) nd->tz[k] = -A->a[k] / norm;
    nd->tl = 1 / norm;
    double along = (oz ? dot_w(A, nd->tz, oz) : 0) + nd->tl * ol;
    if (along < 0) {
        for (int64_t k = 0; k < A->n; k++) nd->tz[k] = -nd->tz[k];
        nd->tl = -nd->tl;
    }
    nd->index = lcem_hfactor_negative(A->f);
    *ok = 1;
    return LCEM_OK;
}

/* Corrector: Newton on the bordered system from y0 + ds t0 into A->trial
 * (its tangent too).  *iters the iterations, *ok = 0 on failure. */
static int corrector(arc *A, const node *y0, double ds, int *iters, int *ok, lcem_error *err)
{
    node *y = &A->trial;
    const int64_t n = A->n;
    for (int64_t k = 0; k < n; k++) y->z[k] = y0->z[k] + ds * y0->tz[k];
    y->l = y0->l + ds * y0->tl;
    *ok = 0;
    for (*iters = 0; *iters <= A->o->max_corrector; ++*iters) {
        double gn;
        int rc = linearise(A, y->z, y->l, &gn, err);
        if (rc) return rc;
        A->r->newton_iterations++;
        if (!isfinite(gn)) return LCEM_OK;
        if (gn <= A->o->gtol) return tangent(A, y, y0->tz, y0->tl, ok, err);
        if (*iters == A->o->max_corrector) return LCEM_OK;
        int singular, finite;
        if ((rc = lcem_hfactor_factor(A->f, &singular, err)) || singular) return rc;
        if ((rc = lcem_hfactor_solve(A->f, A->gl, A->a, &finite, err)) || !finite) return rc;
        for (int64_t k = 0; k < n; k++) A->b[k] = -A->g[k];
        if ((rc = lcem_hfactor_solve(A->f, A->b, A->b, &finite, err)) || !finite) return rc;
        /* N = <t0, y - y0> - ds, c = m o t0_z / W^2 */
        for (int64_t k = 0; k < n; k++) A->zt[k] = y->z[k] - y0->z[k];
        double N = dot_w(A, y0->tz, A->zt) + y0->tl * (y->l - y0->l) - ds;
        double den = y0->tl - dot_w(A, y0->tz, A->a);
        if (!(fabs(den) > 0)) return LCEM_OK;
        double dl = -(N + dot_w(A, y0->tz, A->b)) / den;
        for (int64_t k = 0; k < n; k++) y->z[k] += A->b[k] - A->a[k] * dl;
        y->l += dl;
    }
    return LCEM_OK;
}

/* The mass-weighted RMS displacement from the reference and mean x3 - X3 (m). */
static void shape(const lcem_scene *s, const double *x, double *rms, double *mz)
{
    const double *lump = lcem_scene_lumped(s), *ref = lcem_scene_reference(s);
    double ss = 0, sz = 0, den = 0;
    for (int64_t i = 0; i < lcem_scene_ncontrol(s); i++) {
        for (int c = 0; c < 3; c++) ss += lump[i] * (x[3 * i + c] - ref[3 * i + c]) * (x[3 * i + c] - ref[3 * i + c]);
        sz += lump[i] * (x[3 * i + 2] - ref[3 * i + 2]);
        den += lump[i];
    }
    *rms = den > 0 ? sqrt(ss / den) : 0;
    *mz = den > 0 ? sz / den : 0;
}

/* The scene at node y (parameter and configuration); lam (k >= 1 entries)
 * its k smallest eigenvalues.  Returns 0, LCEM_STOP_MAXITER or an error. */
static int spectrum_at(arc *A, const node *y, int k, double *lam, lcem_error *err)
{
    int rc = set_param(A, y->l, err);
    if (rc) return rc;
    lcem_prob_expand(A->p, y->z, A->xs);
    memcpy(lcem_scene_x(A->s), A->xs, sizeof(double) * A->nfull);
    if (k > A->n) k = (int)A->n;
    return lcem_scene_stability(A->s, k, lam, NULL, err);
}

/* Append node y as a point of the branch. */
static int record(arc *A, const node *y, int kind, int iters, lcem_error *err)
{
    lcem_arclength_result *r = A->r;
    lcem_branch_point *grown = realloc(r->pt, sizeof *grown * (size_t)(r->n + 1));
    if (!grown) return lcem_error_set(err, LCEM_ERR_NOMEM, "continuation: out of memory (%d points)", r->n + 1);
    r->pt = grown;
    lcem_branch_point *q = &r->pt[r->n];
    *q = (lcem_branch_point){.kind = kind, .lambda = A->scale * y->l, .s = y->s, .dlambda_ds = A->scale * y->tl,
                             .index = y->index, .lam_min = NAN, .corrector_iterations = iters,
                             .branch = A->cur};
    double lam[LCEM_STABILITY_MAX_K];
    int rc = LCEM_OK;
    if (A->o->eigenvalues > 0) {
        rc = spectrum_at(A, y, A->o->eigenvalues, lam, err);
        if (rc < 0) return rc;
        q->lam_min = lam[0];
        q->stability_ok = rc == 0;
    } else {
        if ((rc = set_param(A, y->l, err))) return rc;
        lcem_prob_expand(A->p, y->z, A->xs);
        memcpy(lcem_scene_x(A->s), A->xs, sizeof(double) * A->nfull);
    }
    if ((rc = lcem_scene_evaluate(A->s, &q->energy, NULL, err))) return rc;
    shape(A->s, A->xs, &q->norm, &q->mean_z);
    r->n++;
    r->branch[A->cur].points++;
    return LCEM_OK;
}

static void copy_node(const arc *A, node *dst, const node *src)
{
    memcpy(dst->z, src->z, sizeof(double) * (size_t)A->n);
    memcpy(dst->tz, src->tz, sizeof(double) * (size_t)A->n);
    dst->l = src->l, dst->tl = src->tl, dst->index = src->index, dst->s = src->s;
}

/* A located branch point, kept to switch at later (switch_branches):
 * only as many as branches may still be started. */
static int keep_branch_point(arc *A, const node *y, lcem_error *err)
{
    if (!A->o->switch_branches || A->nbp >= A->o->max_branches) return LCEM_OK;
    node *b = &A->bp[A->nbp];
    const size_t vn = sizeof(double) * (size_t)A->n;
    b->z = malloc(vn);
    b->tz = malloc(vn);
    A->bp_point[A->nbp] = A->r->n - 1;
    A->bp_branch[A->nbp] = A->cur;
    A->nbp++; /* freed with the arc either way */
    if (!b->z || !b->tz)
        return lcem_error_set(err, LCEM_ERR_NOMEM, "continuation: out of memory (branch point %d)", A->nbp);
    copy_node(A, b, y);
    return LCEM_OK;
}

/* The located point's quantity at the corrector's trial point: its dl/ds
 * (a fold) or its eigenvalue j (a branch point). */
static int quantity(arc *A, int kind, int j, double *q, lcem_error *err)
{
    if (kind == LCEM_BRANCH_FOLD) {
        *q = A->trial.tl;
        return LCEM_OK;
    }
    double lam[LCEM_STABILITY_MAX_K];
    int rc = spectrum_at(A, &A->trial, j + 1, lam, err);
    if (rc < 0) return rc;
    *q = lam[j];
    return LCEM_OK;
}

/* A fold or branch point between y0 (quantity q0) and the point ds
 * further (q1), by Illinois regula falsi on the arclength; recorded if
 * the corrector converges at every trial. */
static int locate(arc *A, const node *y0, double q0, double ds, double q1, int kind, int j, lcem_error *err)
{
    const double tol = A->o->locate_tol * fabs(A->o->to - A->o->from);
    double sa = 0, qa = q0, sb = ds, qb = q1, lprev = NAN;
    int side = 0;
    for (int it = 0; it < MAX_LOCATE; it++) {
        double sig = sa - qa * (sb - sa) / (qb - qa);
        int iters, ok, rc = corrector(A, y0, sig, &iters, &ok, err);
        if (rc || !ok) return rc; /* not located: the two points bracket it */
        double q;
        if ((rc = quantity(A, kind, j, &q, err))) return rc;
        A->trial.s = y0->s + sig;
        if (fabs(A->scale * (A->trial.l - lprev)) <= tol || q == 0 || it == MAX_LOCATE - 1) {
            if (kind == LCEM_BRANCH_FOLD) A->r->folds++;
            else A->r->bifurcations++;
            if ((rc = record(A, &A->trial, kind, iters, err))) return rc;
            return kind == LCEM_BRANCH_BIFURCATION ? keep_branch_point(A, &A->trial, err) : LCEM_OK;
        }
        lprev = A->trial.l;
        if ((q > 0) == (qa > 0)) {
            sa = sig, qa = q;
            if (side == 1) qb /= 2;
            side = 1;
        } else {
            sb = sig, qb = q;
            if (side == -1) qa /= 2;
            side = -1;
        }
    }
    return LCEM_OK;
}

/* Between y0 and y1 (ds apart): a fold (dl/ds changes sign) or, failing
 * that, a branch point (the inertia changes) is located and recorded. */
static int detect(arc *A, const node *y0, const node *y1, double ds, lcem_error *err)
{
    if ((y0->tl > 0) != (y1->tl > 0)) return locate(A, y0, y0->tl, ds, y1->tl, LCEM_BRANCH_FOLD, 0, err);
    if (y0->index == y1->index || y0->index < 0 || y1->index < 0) return LCEM_OK;
    int j = y0->index < y1->index ? y0->index : y1->index;
    if (j >= LCEM_STABILITY_MAX_K) return LCEM_OK;
    double lam0[LCEM_STABILITY_MAX_K], lam1[LCEM_STABILITY_MAX_K];
    int rc = spectrum_at(A, y0, j + 1, lam0, err);
    if (rc >= 0) rc = spectrum_at(A, y1, j + 1, lam1, err);
    if (rc < 0) return rc;
    if ((lam0[j] > 0) == (lam1[j] > 0)) return LCEM_OK; /* two eigenvalues crossed: not a simple point */
    return locate(A, y0, lam0[j], ds, lam1[j], LCEM_BRANCH_BIFURCATION, j, err);
}

/* The start: Newton at fixed l = from from the scene's configuration,
 * then its tangent along the direction of to.  *ok = 0: no convergence. */
static int start(arc *A, node *y0, int *ok, lcem_error *err)
{
    *ok = 0;
    y0->l = A->o->from / A->scale;
    int rc = set_param(A, y0->l, err);
    if (rc) return rc;
    memcpy(A->xs, lcem_scene_configuration(A->s), sizeof(double) * A->nfull);
    lcem_prob_apply(A->p, A->xs);
    lcem_prob_restrict(A->p, A->xs, y0->z);
    for (int it = 0; it <= 4 * A->o->max_corrector; it++) {
        double gn;
        if ((rc = lcem_hfactor_eval(A->f, y0->z, A->g, 1, &gn, NULL, err))) return rc;
        A->r->evaluations++;
        if (!isfinite(gn)) return LCEM_OK;
        if (gn <= A->o->gtol) break;
        if (it == 4 * A->o->max_corrector) return LCEM_OK;
        int singular, finite;
        if ((rc = lcem_hfactor_factor(A->f, &singular, err)) || singular) return rc;
        for (int64_t k = 0; k < A->n; k++) A->b[k] = -A->g[k];
        if ((rc = lcem_hfactor_solve(A->f, A->b, A->b, &finite, err)) || !finite) return rc;
        for (int64_t k = 0; k < A->n; k++) y0->z[k] += A->b[k];
        A->r->newton_iterations++;
    }
    double gn;
    if ((rc = linearise(A, y0->z, y0->l, &gn, err))) return rc;
    y0->s = 0;
    return tangent(A, y0, NULL, A->o->to > A->o->from ? 1 : -1, ok, err);
}

/* Has the branch left [from, to] at y (beyond to: END, beyond from: BACK)? */
static int left_range(const arc *A, const node *y)
{
    double lam = A->scale * y->l, dir = A->o->to > A->o->from ? 1 : -1;
    if (dir * (lam - A->o->to) >= 0) return LCEM_ARCLENGTH_END + 1;
    if (dir * (lam - A->o->from) < 0) return LCEM_ARCLENGTH_BACK + 1;
    return 0;
}

/* Accept the corrector's point (ds from y0) or not (arclength.h): the
 * angle between the tangents, and between their state parts, at most
 * max_angle; the corrector's move from the predictor at most
 * max_correction ds.  *angle the larger angle. */
static int step_ok(arc *A, const node *y0, double ds, double *angle)
{
    const node *y = &A->trial;
    double zz = dot_w(A, y0->tz, y->tz), n0 = dot_w(A, y0->tz, y0->tz), n1 = dot_w(A, y->tz, y->tz);
    *angle = acos(fmax(-1, fmin(1, zz + y0->tl * y->tl)));
    /* the state parts: where the parameter dominates the arclength, a
     * corrector that lands on a neighbouring branch turns the full tangent
     * little but the direction the state moves in a lot */
    if (n0 > STATE_PART * STATE_PART && n1 > STATE_PART * STATE_PART)
        *angle = fmax(*angle, acos(fmax(-1, fmin(1, zz / sqrt(n0 * n1)))));
    for (int64_t k = 0; k < A->n; k++) A->zt[k] = y->z[k] - y0->z[k] - ds * y0->tz[k];
    double ml = y->l - y0->l - ds * y0->tl;
    double mv = sqrt(dot_w(A, A->zt, A->zt) + ml * ml);
    return *angle <= A->o->max_angle && mv <= A->o->max_correction * ds;
}

/* Follow the branch from y0 (recorded, its tangent set) with first step
 * ds until it ends; the branch's status into r->branch[A->cur]. */
static int follow(arc *A, node *y0, node *y1, double ds, lcem_error *err)
{
    lcem_arclength_branch *b = &A->r->branch[A->cur];
    while (b->points < A->o->max_points) {
        int iters, ok, rc = corrector(A, y0, ds, &iters, &ok, err);
        if (rc) return rc;
        double angle = 0;
        if (ok && ds > A->o->min_step) ok = step_ok(A, y0, ds, &angle);
        if (!ok) {
            ds *= 0.5;
            if (ds < A->o->min_step) {
                b->status = LCEM_ARCLENGTH_MIN_STEP;
                return LCEM_OK;
            }
            continue;
        }
        copy_node(A, y1, &A->trial);
        y1->s = y0->s + ds;
        if ((rc = detect(A, y0, y1, ds, err))) return rc;
        if ((rc = record(A, y1, LCEM_BRANCH_REGULAR, iters, err))) return rc;
        int out = left_range(A, y1);
        if (out) {
            b->status = out - 1;
            return LCEM_OK;
        }
        const double taken = ds;
        if (iters <= 2) ds = fmin(1.5 * ds, A->o->max_step);
        else if (iters > 4) ds = fmax(0.7 * ds, A->o->min_step);
        if (angle > 0) ds = fmax(fmin(ds, taken * A->o->max_angle / angle), A->o->min_step);
        copy_node(A, y0, y1);
    }
    b->status = LCEM_ARCLENGTH_MAX_POINTS;
    return LCEM_OK;
}

/* The unit direction of the new branch at branch point bp into d (state
 * part; its parameter part *dl): the eigenvector of the eigenvalue
 * nearest zero, minus its component along the branch's tangent. */
static int switch_direction(arc *A, const node *bp, double *d, double *dl, lcem_error *err)
{
    int k = (int)(bp->index + 2 < A->n ? bp->index + 2 : A->n);
    if (k > LCEM_STABILITY_MAX_K) k = LCEM_STABILITY_MAX_K;
    double lam[LCEM_STABILITY_MAX_K];
    double *modes = malloc(sizeof(double) * (size_t)k * (size_t)A->n);
    if (!modes) return lcem_error_set(err, LCEM_ERR_NOMEM, "continuation: out of memory (%d modes)", k);
    int rc = set_param(A, bp->l, err);
    if (!rc) {
        lcem_prob_expand(A->p, bp->z, A->xs);
        memcpy(lcem_scene_x(A->s), A->xs, sizeof(double) * A->nfull);
        lcem_stability_req req = {.k = k, .modes = modes};
        rc = lcem_scene_stability_req(A->s, &req, lam, NULL, err);
    }
    if (rc < 0) {
        free(modes);
        return rc;
    }
    int j = 0;
    for (int i = 1; i < k; i++)
        if (fabs(lam[i]) < fabs(lam[j])) j = i;
    const double *v = modes + (size_t)j * (size_t)A->n;
    double c = dot_w(A, v, bp->tz);
    for (int64_t q = 0; q < A->n; q++) d[q] = v[q] - c * bp->tz[q];
    *dl = -c * bp->tl;
    double norm = sqrt(dot_w(A, d, d) + *dl * *dl);
    free(modes);
    if (!(norm > 0) || !isfinite(norm))
        return lcem_error_set(err, LCEM_ERR_NUMERIC, "continuation: the null vector at the branch point %g is the "
                              "branch's tangent", A->scale * bp->l);
    for (int64_t q = 0; q < A->n; q++) d[q] /= norm;
    *dl /= norm;
    return LCEM_OK;
}

/* Branch number A->cur from branch point ib along sign * d: the branch
 * point copied as its first point, the first corrector off it, then on. */
static int switched(arc *A, int ib, int sign, const double *d, double dl, node *y0, node *y1, lcem_error *err)
{
    const node *bp = &A->bp[ib];
    lcem_arclength_branch *b = &A->r->branch[A->cur];
    *b = (lcem_arclength_branch){.parent = A->bp_branch[ib], .from_point = A->bp_point[ib], .sign = sign};
    int rc = record(A, bp, LCEM_BRANCH_START, 0, err); /* located already: a start here, not a second one */
    if (rc) return rc;
    A->r->pt[A->r->n - 1].s = 0;
    copy_node(A, y0, bp);
    for (int64_t q = 0; q < A->n; q++) y0->tz[q] = sign * d[q];
    y0->tl = sign * dl;
    y0->s = 0;
    const double first = A->o->switch_step > 0 ? A->o->switch_step : 0.1 * A->o->step;
    for (double ds = first; ds >= A->o->min_step; ds *= 0.5) {
        int iters, ok;
        if ((rc = corrector(A, y0, ds, &iters, &ok, err))) return rc;
        if (!ok) continue;
        copy_node(A, y1, &A->trial);
        y1->s = ds;
        if ((rc = record(A, y1, LCEM_BRANCH_REGULAR, iters, err))) return rc;
        int out = left_range(A, y1);
        if (out) {
            b->status = out - 1;
            return LCEM_OK;
        }
        copy_node(A, y0, y1);
        return follow(A, y0, y1, ds, err);
    }
    b->status = LCEM_ARCLENGTH_SWITCH_FAILED;
    return LCEM_OK;
}

/* Both sides of every kept branch point, in the order located (those on
 * switched branches too), while branches may be added. */
static int switch_all(arc *A, node *y0, node *y1, lcem_error *err)
{
    double *d = malloc(sizeof(double) * (size_t)A->n);
    if (!d) return lcem_error_set(err, LCEM_ERR_NOMEM, "continuation: out of memory");
    int rc = LCEM_OK;
    for (int ib = 0; ib < A->nbp && !rc; ib++) {
        double dl = 0;
        if ((rc = switch_direction(A, &A->bp[ib], d, &dl, err))) break;
        for (int sign = 1; sign >= -1 && !rc && A->r->nbranches < A->o->max_branches; sign -= 2) {
            A->cur = A->r->nbranches++;
            rc = switched(A, ib, sign, d, dl, y0, y1, err);
        }
    }
    free(d);
    return rc;
}

static int branch(arc *A, node *y0, node *y1, lcem_error *err)
{
    lcem_arclength_result *r = A->r;
    r->nbranches = 1;
    r->branch[0] = (lcem_arclength_branch){.parent = -1, .from_point = -1};
    int ok, rc = start(A, y0, &ok, err);
    if (rc) return rc;
    if (!ok) {
        r->status = r->branch[0].status = LCEM_ARCLENGTH_START;
        return LCEM_OK;
    }
    if ((rc = record(A, y0, LCEM_BRANCH_START, 0, err))) return rc;
    rc = follow(A, y0, y1, A->o->step, err);
    r->status = r->branch[0].status;
    if (!rc && A->o->switch_branches) rc = switch_all(A, y0, y1, err);
    return rc;
}

/* Vectors: 6 of the work space, 2 per node (y0, y1, trial), the configuration. */
static int arc_alloc(arc *A, node *y0, node *y1, lcem_error *err)
{
    const size_t vn = sizeof(double) * (size_t)A->n;
    double **v[] = {&A->g, &A->gl, &A->a, &A->b, &A->zt, &y0->z, &y0->tz, &y1->z, &y1->tz, &A->trial.z,
                    &A->trial.tz};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
        if (!(*v[i] = malloc(vn))) return lcem_error_set(err, LCEM_ERR_NOMEM, "continuation: out of memory");
    if (!(A->xs = malloc(sizeof(double) * A->nfull)))
        return lcem_error_set(err, LCEM_ERR_NOMEM, "continuation: out of memory");
    double W = 0;
    for (int64_t k = 0; k < A->n; k++) W += A->m[k];
    A->W2 = W * W;
    return LCEM_OK;
}

static void arc_free(arc *A, node *y0, node *y1)
{
    double *v[] = {A->g, A->gl, A->a, A->b, A->zt, y0->z, y0->tz, y1->z, y1->tz, A->trial.z, A->trial.tz, A->xs};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) free(v[i]);
    for (int i = 0; i < A->nbp; i++) free(A->bp[i].z), free(A->bp[i].tz);
    lcem_hfactor_destroy(&A->f);
}

int lcem_scene_arclength(lcem_scene *s, const lcem_arclength_opts *o, lcem_arclength_result *r, lcem_error *err)
{
    memset(r, 0, sizeof *r);
    double t0 = lcem_clock_now();
    int rc = lcem_arclength_opts_check(o, err);
    arc A = {.s = s, .o = o, .r = r, .nfull = 3 * (size_t)lcem_scene_ncontrol(s), .lset = NAN,
             .scale = o->scale > 0 ? o->scale : fabs(o->to - o->from)};
    node y0 = {0}, y1 = {0};
    if (!rc) rc = lcem_hfactor_problem(s, &A.p, "continuation", err);
    if (rc) return rc;
    double *saved = malloc(sizeof(double) * A.nfull);
    if (!saved) return lcem_error_set(err, LCEM_ERR_NOMEM, "continuation: out of memory");
    memcpy(saved, lcem_scene_configuration(s), sizeof(double) * A.nfull);
    rc = lcem_hfactor_create(&A.f, A.p, "continuation", err);
    if (!rc) {
        A.n = lcem_hfactor_n(A.f);
        A.m = lcem_prob_mass_free(A.p);
        rc = arc_alloc(&A, &y0, &y1, err);
    }
    if (!rc) rc = branch(&A, &y0, &y1, err);
    /* the parameter back at from (an error here is reported only if the
     * branch itself had none) and the configuration as it was */
    lcem_error err2;
    int rc2 = A.f ? o->set(o->set_ud, o->from, rc ? &err2 : err) : LCEM_OK;
    if (!rc && rc2) rc = rc2 < 0 ? rc2 : LCEM_ERR_INVALID;
    memcpy(lcem_scene_x(s), saved, sizeof(double) * A.nfull);
    free(saved);
    arc_free(&A, &y0, &y1);
    r->wall_time = lcem_clock_now() - t0;
    return rc;
}
