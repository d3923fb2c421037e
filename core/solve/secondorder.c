/* core/solve/secondorder.c - the second-order check at a stop and the
 * unstable mode's file (see secondorder.h). */
#include "solve/secondorder.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/csvout.h"
#include "io/vtu.h"
#include "solve/lobpcg.h"
#include "solve/refop.h"
#include "solve/stability.h"
#include "util/lcem_clock.h"
#include "util/lcem_csc.h"
#include "util/lcem_vec.h"

#define ROUND_REL 1e-12     /* the Hessian's rounding, relative to G (as stability.h's zero_tol) */
#define LOBPCG_TOL 1e-5     /* relative residual of a converged pair */
#define LOBPCG_SCALE 1e-2   /* x sigma / A: eigenvalues below it get an absolute residual test */
#define LOBPCG_MAX_ITER 300
#define SI_MAX_RESTARTS 60
#define SI_TOL 1e-6         /* block Lanczos residual / theta: eigenvalues to about 1e-12 */

/* What the operators of the iterative check need. */
typedef struct so_ctx {
    lcem_prob *p;
    int64_t n;
    lcem_csc H;
    double *h;           /* exact reduced Hessian values, or NULL (gradient differences) */
    const double *z;     /* the point */
    double *zt, *g1, *g2;
    double eps;          /* difference step relative to |v|_inf (m) */
    lcem_refop *ref;
} so_ctx;

static int apply_exact(void *ud, const double *v, double *hv, lcem_error *err)
{
    (void)err;
    const so_ctx *c = ud;
    lcem_csc_symv(&c->H, c->h, v, hv);
    return LCEM_OK;
}

/* hv = (g(z + e v) - g(z - e v)) / 2e, e |v|_inf = c->eps */
static int fd_product(so_ctx *c, const double *v, double eps, double *hv, lcem_error *err)
{
    const int64_t n = c->n;
    double e = eps / fmax(lcem_vec_norm_inf(v, n), DBL_MIN);
    for (int side = 0; side < 2; side++) {
        lcem_vec_waxpy(c->zt, c->z, side ? -e : e, v, n);
        lcem_prob_eval ev = {.want = LCEM_WANT_GRAD, .grad = side ? c->g2 : c->g1};
        int rc = lcem_prob_eval_free(c->p, c->zt, &ev, err);
        if (rc) return rc;
        if (!ev.admissible)
            return lcem_error_set(err, LCEM_ERR_NUMERIC, "gradient difference at an inadmissible point (step %g m)", eps);
    }
    for (int64_t i = 0; i < n; i++) hv[i] = (c->g1[i] - c->g2[i]) / (2 * e);
    return LCEM_OK;
}

static int apply_fd(void *ud, const double *v, double *hv, lcem_error *err) { return fd_product(ud, v, ((so_ctx *)ud)->eps, hv, err); }

static int precond_ref(void *ud, const double *r, double *t, lcem_error *err)
{
    return lcem_refop_solve(((so_ctx *)ud)->ref, r, t, err);
}

/* The six rigid-body motions over the free variables (3 translations, 3
 * rotations about the centroid of the current configuration) into D. */
static void rigid_modes(lcem_scene *s, lcem_prob *p, double *D)
{
    const lcem_dofmap *map = lcem_prob_dofmap(p);
    const double *x = lcem_scene_configuration(s);
    const int64_t n = map->n_free;
    double c[3] = {0, 0, 0};
    long cnt = 0;
    for (int64_t k = 0; k < n; k++)
        if (map->free_dof[k] % 3 == 0) {
            for (int a = 0; a < 3; a++) c[a] += x[map->free_dof[k] + a];
            cnt++;
        }
    for (int a = 0; a < 3; a++) c[a] /= cnt > 0 ? (double)cnt : 1.0;
    for (int64_t k = 0; k < n; k++) {
        int64_t d = map->free_dof[k];
        int comp = (int)(d % 3);
        const double *xn = x + (d - comp);
        double r[3] = {xn[0] - c[0], xn[1] - c[1], xn[2] - c[2]};
        for (int a = 0; a < 3; a++) D[(size_t)a * n + k] = comp == a;
        /* e_a x r, component comp */
        const double rot[3][3] = {{0, -r[2], r[1]}, {r[2], 0, -r[0]}, {-r[1], r[0], 0}};
        for (int a = 0; a < 3; a++) D[(size_t)(3 + a) * n + k] = rot[a][comp];
    }
}

/* Shift-invert Lanczos (stability.c).  Returns 0 (so filled), or the
 * stability error (then the caller falls back). */
static int by_shift_invert(lcem_scene *s, lcem_second_order *so, const double *D, int nd, double *modes,
                           double tol_phys, lcem_error *err)
{
    /* certify = tol_phys: one factorisation of H + tol_phys M decides
     * "no eigenvalue below -tol_phys" (the verdict) before any iteration */
    lcem_stability_req q = {.k = so->k, .modes = modes, .deflate = D, .n_deflate = nd, .quick = 1,
                            .max_restarts = SI_MAX_RESTARTS, .certify = tol_phys, .block = 1,
                            .tol = SI_TOL};
    lcem_stability_info info;
    int rc = lcem_scene_stability_req(s, &q, so->lam, &info, err);
    if (rc < 0) return rc;
    so->method = LCEM_SO_SHIFT_INVERT;
    if (info.certified)
        snprintf(so->method_name, sizeof so->method_name, "H + %.2g M = LL^T (CHOLMOD); block shift-invert Lanczos, %d x %d solves",
                 tol_phys, info.blocks, info.iterations / (info.blocks > 0 ? info.blocks : 1));
    else
        snprintf(so->method_name, sizeof so->method_name, "block shift-invert Lanczos (CHOLMOD, %d factorisations, %d x %d solves)",
                 info.factorizations, info.blocks, info.iterations / (info.blocks > 0 ? info.blocks : 1));
    so->positive_definite = info.positive_definite;
    so->certified = info.certified;
    so->certified_bound = info.certified ? tol_phys + info.rounding_bound : 0;
    so->tol = fmax(tol_phys, ROUND_REL * info.gershgorin);
    so->certain = rc == 0;
    return LCEM_OK;
}

/* The point, the reduced Hessian (if every term has one) and its
 * Gershgorin bound; c->h stays NULL without Hessians. */
static int iterative_setup(so_ctx *c, lcem_scene *s, double *G, lcem_error *err)
{
    c->n = lcem_prob_dofmap(c->p)->n_free;
    double *z = malloc(sizeof(double) * (size_t)(4 * c->n + 1));
    if (!z) return lcem_error_set(err, LCEM_ERR_NOMEM, "second-order check: out of memory (n = %lld)", (long long)c->n);
    lcem_prob_restrict(c->p, lcem_scene_configuration(s), z);
    c->z = z, c->zt = z + c->n, c->g1 = z + 2 * c->n, c->g2 = z + 3 * c->n;
    *G = 0;
    if (lcem_prob_term_without_hessian(c->p)) return LCEM_OK;
    int rc = lcem_prob_hessian_pattern(c->p, 1, &c->H, err);
    if (rc) return rc;
    c->h = malloc(sizeof(double) * (size_t)(c->H.colptr[c->n] > 0 ? c->H.colptr[c->n] : 1));
    if (!c->h) return lcem_error_set(err, LCEM_ERR_NOMEM, "second-order check: out of memory for the Hessian");
    lcem_prob_eval e = {.want = LCEM_WANT_HESS, .grad = c->g1, .hess = c->h};
    if ((rc = lcem_prob_eval_free(c->p, c->z, &e, err))) return rc;
    if (!e.admissible) return lcem_error_set(err, LCEM_ERR_NUMERIC, "second-order check: inadmissible configuration");
    double glo;
    return lcem_stability_gershgorin(c->n, c->H.colptr, c->H.rowind, c->h, lcem_prob_mass_free(c->p), G, &glo, err);
}

/* The error of a gradient-difference Rayleigh quotient of v: its change
 * when the step is halved. */
static int fd_error(so_ctx *c, const double *v, double *out, lcem_error *err)
{
    double *hv = malloc(sizeof(double) * (size_t)(c->n > 0 ? c->n : 1));
    if (!hv) return lcem_error_set(err, LCEM_ERR_NOMEM, "second-order check: out of memory");
    double rq[2];
    int rc = LCEM_OK;
    for (int i = 0; i < 2 && !rc; i++) {
        rc = fd_product(c, v, c->eps / (i ? 2 : 1), hv, err);
        rq[i] = lcem_vec_dot(v, hv, c->n);
    }
    free(hv);
    *out = rc ? INFINITY : fabs(rq[0] - rq[1]);
    return rc;
}

/* LOBPCG with exact products and the reference factor, or with gradient
 * differences.  Returns 0 (so filled) or an error. */
static int by_lobpcg(lcem_scene *s, lcem_prob *p, lcem_second_order *so, const double *D, int nd, double *modes,
                     double tol_phys, double sig_a, lcem_error *err)
{
    so_ctx c = {.p = p};
    double G = 0;
    int rc = iterative_setup(&c, s, &G, err);
    char pre[96] = "M^-1";
    lcem_lobpcg_ops ops = {.ud = &c, .n = c.n, .mass = lcem_prob_mass_free(p), .deflate = D, .n_deflate = nd};
    if (!rc && c.h) {
        ops.apply = apply_exact;
        lcem_error e2;
        if (lcem_refop_create(&c.ref, p, c.z, &e2) == 0) {
            ops.precond = precond_ref;
            snprintf(pre, sizeof pre, "reference-operator factor, nnz(L) = %.0f", lcem_refop_nnz(c.ref));
        } else {
            snprintf(so->note + strlen(so->note), sizeof so->note - strlen(so->note), "%sno reference factor (%.80s)",
                     so->note[0] ? "; " : "", e2.msg);
        }
    } else if (!rc) {
        ops.apply = apply_fd;
        double mm = 0;
        for (int64_t k = 0; k < c.n; k++) mm += ops.mass[k] / (double)c.n;
        c.eps = sqrt(DBL_EPSILON) * fmax(lcem_vec_norm_inf(c.z, c.n), sqrt(mm));
        snprintf(pre, sizeof pre, "gradient differences (term '%.40s' has no Hessian), M^-1",
                 lcem_prob_term_without_hessian(p));
    }
    lcem_lobpcg_info info;
    if (!rc) rc = lcem_lobpcg(&ops, so->k, LOBPCG_MAX_ITER, LOBPCG_TOL, LOBPCG_SCALE * sig_a, so->lam, modes, &info, err);
    double fderr = 0;
    if (rc >= 0 && !c.h && (rc == 0 || rc == LCEM_STOP_MAXITER)) {
        int r2 = fd_error(&c, modes, &fderr, err);
        if (r2) rc = r2;
    }
    if (rc >= 0) {
        so->method = LCEM_SO_LOBPCG;
        snprintf(so->method_name, sizeof so->method_name, "LOBPCG (%s; %d iterations)", pre, info.iterations);
        so->tol = fmax(tol_phys, fmax(ROUND_REL * G, 4 * fderr));
        so->certain = rc == 0;
        rc = LCEM_OK;
    }
    lcem_refop_destroy(&c.ref);
    free(c.h);
    free((void *)c.z);
    return rc;
}

static void verdict(lcem_second_order *so)
{
    so->index = 0;
    for (int i = 0; i < so->k; i++) so->index += so->lam[i] < -so->tol;
    /* unconverged Ritz values bound the eigenvalues from above: a negative
     * one proves negative curvature */
    if (so->index > 0) so->certain = 1;
    /* the factor of H + tol_phys M proves "none below -certified_bound",
     * converged iteration or not */
    if (so->index == 0 && so->certified && so->certified_bound <= so->tol) so->certain = 1;
    so->minimum = so->index == 0 && so->certain;
    so->checked = 1;
}

int lcem_second_order_check(lcem_scene *s, const lcem_solve_opts *o, lcem_second_order *so, double *modes,
                            lcem_error *err)
{
    memset(so, 0, sizeof *so);
    if (o->second_order == LCEM_SO_OFF) {
        snprintf(so->note, sizeof so->note, "second_order = off");
        return LCEM_OK;
    }
    double t0 = lcem_clock_now();
    lcem_prob *p;
    lcem_error e2;
    if (lcem_scene_problem(s, &p, &e2)) {
        snprintf(so->note, sizeof so->note, "%.190s", e2.msg);
        return LCEM_OK;
    }
    const int64_t n = lcem_prob_dofmap(p)->n_free;
    const int nd = lcem_scene_has_support(s) ? 0 : 6;
    so->k = (int)(n - nd < LCEM_SO_K ? n - nd : LCEM_SO_K);
    if (so->k < 1) {
        snprintf(so->note, sizeof so->note, "no free variables to check");
        return LCEM_OK;
    }
    double *D = nd ? malloc(sizeof(double) * (size_t)nd * (size_t)n) : NULL;
    if (nd && !D) return lcem_error_set(err, LCEM_ERR_NOMEM, "second-order check: out of memory (n = %lld)", (long long)n);
    if (nd) rigid_modes(s, p, D);
    so->deflated = nd > 0;
    const lcem_scene_opts *sopt = lcem_scene_options(s);
    double sig_a = lcem_prob_stress_scale(p) / (sopt->size[0] * sopt->size[1]);
    double tol_phys = (o->saddle_tol > 0 ? o->saddle_tol : LCEM_SADDLE_TOL_DEFAULT) * sig_a;
    int want_si = o->second_order == LCEM_SO_SHIFT_INVERT || o->second_order == LCEM_SO_AUTO;
    int rc = -1;
    if (want_si && !lcem_prob_term_without_hessian(p)) {
        rc = by_shift_invert(s, so, D, nd, modes, tol_phys, &e2);
        if (rc < 0) snprintf(so->note, sizeof so->note, "shift-invert failed (%.150s); LOBPCG instead", e2.msg);
    } else if (want_si) {
        snprintf(so->note, sizeof so->note, "shift-invert needs Hessians; LOBPCG on gradient differences instead");
    }
    if (rc < 0) {
        rc = by_lobpcg(s, p, so, D, nd, modes, tol_phys, sig_a, &e2);
        if (rc == LCEM_ERR_NOMEM) *err = e2;
        if (rc < 0) snprintf(so->note, sizeof so->note, "no check: %.180s", e2.msg);
    }
    free(D);
    so->time = lcem_clock_now() - t0;
    if (rc < 0) return rc == LCEM_ERR_NOMEM ? rc : LCEM_OK;
    verdict(so);
    return LCEM_OK;
}

/* ---- the mode's file ---------------------------------------------------------------- */

static int ends_with(const char *s, const char *tail)
{
    size_t a = strlen(s), b = strlen(tail);
    return a >= b && strcmp(s + a - b, tail) == 0;
}

int lcem_second_order_write_mode(lcem_scene *s, const double *mode, const char *path, lcem_error *err)
{
    lcem_prob *p;
    int rc = lcem_scene_problem(s, &p, err);
    if (rc) return rc;
    const lcem_dofmap *map = lcem_prob_dofmap(p);
    size_t nf = (size_t)map->n_full;
    double *u = calloc(2 * nf + 1, sizeof(double)), *zero = NULL;
    zero = calloc((size_t)map->n_free + 1, sizeof(double));
    lcem_sample smp;
    memset(&smp, 0, sizeof smp);
    if (!u || !zero) {
        free(u);
        free(zero);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "saddle mode: out of memory");
    }
    /* the displacement Z v = expand(v) - expand(0) */
    lcem_prob_expand(p, mode, u);
    lcem_prob_expand(p, zero, u + nf);
    for (size_t i = 0; i < nf; i++) u[i] -= u[nf + i];
    rc = lcem_scene_sample(s, 2, &smp, err);
    int f = smp.nfields;
    if (!rc && f >= LCEM_SAMPLE_MAX_FIELDS) rc = lcem_error_set(err, LCEM_ERR_INTERNAL, "saddle mode: too many fields");
    if (!rc && !(smp.data[f] = malloc(sizeof(double) * 3 * (size_t)smp.npoints)))
        rc = lcem_error_set(err, LCEM_ERR_NOMEM, "saddle mode: out of memory");
    if (!rc) {
        snprintf(smp.names[f], sizeof smp.names[f], "saddle_mode");
        snprintf(smp.units[f], sizeof smp.units[f], "1");
        smp.ncomp[f] = 3;
        smp.nfields++;
        double big = 0, d[6][3];
        lcem_sample us; /* a Loop scene: the limit surface of u at the same points, in the same order */
        memset(&us, 0, sizeof us);
        if (lcem_scene_is_loop(s)) rc = lcem_scene_sample_control(s, u, 2, &us, err);
        for (int64_t q = 0; q < smp.npoints && !rc; q++) {
            if (us.x)
                memcpy(d[0], us.x + 3 * q, sizeof d[0]);
            else
                lcem_surface_eval(lcem_scene_mesh(s), u, smp.X + 2 * q, d);
            for (int a = 0; a < 3; a++) {
                smp.data[f][3 * q + a] = d[0][a];
                big = fmax(big, fabs(d[0][a]));
            }
        }
        lcem_sample_free(&us);
        for (int64_t q = 0; q < 3 * smp.npoints; q++) smp.data[f][q] /= big > 0 ? big : 1;
        if (!rc) rc = ends_with(path, ".vtu") ? lcem_write_vtu(path, &smp, NULL, err) : lcem_write_sample_csv(path, &smp, err);
    }
    lcem_sample_free(&smp);
    free(u);
    free(zero);
    return rc;
}
