/* core/solve/check.c - Taylor tests of the assembled problem (see check.h). */
#include "solve/check.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "problem/problem.h"
#include "util/lcem_clock.h"
#include "util/lcem_csc.h"

#define NE 16 /* steps per term */

static double urand(unsigned *st)
{
    *st = *st * 1103515245u + 12345u;
    return ((*st >> 8) & 0xffffff) / (double)0xffffff * 2 - 1;
}

/* The slope of log r against log eps in the asymptotic range: the mean of
 * the pairwise slopes of the (up to) three smallest steps whose remainders
 * are both well above the round-off floor.  NaN if there are none. */
static double asymptotic_slope(const double *eps, const double *r, int n, double floor_)
{
    double sum = 0;
    int k = 0;
    for (int i = n - 2; i >= 0 && k < 3; i--) {
        if (!(r[i] > 100 * floor_) || !(r[i + 1] > 100 * floor_)) continue;
        sum += log(r[i] / r[i + 1]) / log(eps[i] / eps[i + 1]);
        k++;
    }
    return k ? sum / k : NAN;
}

static int eval_z(lcem_prob *p, const double *z, unsigned want, double *f, double *gz, double *hz, lcem_error *err)
{
    lcem_prob_eval e = {.want = want, .grad = gz, .hess = hz};
    int rc = lcem_prob_eval_free(p, z, &e, err);
    if (rc) return rc;
    if (!e.admissible) return lcem_error_set(err, LCEM_ERR_NUMERIC, "check point is inadmissible (inverted element)");
    *f = e.total;
    return LCEM_OK;
}

/* Work arrays of one check. */
typedef struct check_ws {
    int64_t n;
    double *z, *d, *g, *Hd, *zt, *hv;
    lcem_csc hp;
} check_ws;

static void ws_free(check_ws *w)
{
    free(w->z);
    free(w->d);
    free(w->g);
    free(w->Hd);
    free(w->zt);
    free(w->hv);
}

/* One term alone (the others disabled): the remainders at NE steps from
 * 1e-2 down to 3e-7 of d.  Kinks of the energy (the smoothed lambda_max
 * near isotropic Cbar) spoil the large steps, round-off the small ones;
 * the slope is taken in between (see asymptotic_slope). */
static int check_term(lcem_prob *p, check_ws *w, int t, int has_h, lcem_check_result *res, lcem_error *err)
{
    const int64_t n = w->n;
    double f0 = 0, gd = 0, dHd = 0;
    int rc = eval_z(p, w->z, has_h ? LCEM_WANT_HESS : LCEM_WANT_GRAD, &f0, w->g, has_h ? w->hv : NULL, err);
    if (rc) return rc;
    for (int64_t k = 0; k < n; k++) gd += w->g[k] * w->d[k];
    if (has_h) {
        lcem_csc_symv(&w->hp, w->hv, w->d, w->Hd);
        for (int64_t k = 0; k < n; k++) dHd += w->d[k] * w->Hd[k];
    }
    double eps[NE], r1[NE], r2[NE];
    for (int i = 0; i < NE; i++) {
        eps[i] = 1e-2 * pow(0.5, i);
        for (int64_t k = 0; k < n; k++) w->zt[k] = w->z[k] + eps[i] * w->d[k];
        double f = 0;
        if ((rc = eval_z(p, w->zt, 0, &f, NULL, NULL, err))) return rc;
        r1[i] = fabs(f - f0 - eps[i] * gd);
        r2[i] = fabs(f - f0 - eps[i] * gd - 0.5 * eps[i] * eps[i] * dHd);
    }
    /* round-off floor of the energy differences */
    double floor_ = 1e-14 * (fabs(f0) + fabs(eps[0] * gd) + 1e-300);
    res->energy[t] = f0;
    res->has_hessian[t] = has_h;
    res->slope1[t] = asymptotic_slope(eps, r1, NE, floor_);
    res->slope2[t] = has_h ? asymptotic_slope(eps, r2, NE, floor_) : NAN;
    /* linear/quadratic terms: the remainder is round-off at every step,
     * largest step included (no slope exists; 100 x the floor because a
     * sum with cancellation, such as a dead load on a saddle, rounds
     * above 1e-14 of its small result) */
    double r1max = 0, r2max = 0;
    for (int i = 0; i < NE; i++) {
        r1max = fmax(r1max, r1[i]);
        r2max = fmax(r2max, r2[i]);
    }
    res->exact1[t] = r1max <= 100 * floor_;
    res->exact2[t] = has_h && r2max <= 100 * floor_;
    res->pass[t] = (res->exact1[t] || res->slope1[t] >= 1.9) &&
                   (!has_h || res->exact2[t] || res->slope2[t] >= 2.9);
    return LCEM_OK;
}

static int ws_init(check_ws *w, lcem_prob *p, lcem_error *err)
{
    memset(w, 0, sizeof *w);
    int rc = lcem_prob_hessian_pattern(p, 1, &w->hp, err);
    if (rc) return rc;
    size_t n = (size_t)lcem_prob_dofmap(p)->n_free;
    w->n = (int64_t)n;
    w->z = malloc(sizeof(double) * n);
    w->d = malloc(sizeof(double) * n);
    w->g = malloc(sizeof(double) * n);
    w->Hd = malloc(sizeof(double) * n);
    w->zt = malloc(sizeof(double) * n);
    w->hv = malloc(sizeof(double) * (size_t)w->hp.colptr[w->hp.ncol]);
    if (!w->z || !w->d || !w->g || !w->Hd || !w->zt || !w->hv)
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the check");
    return LCEM_OK;
}

int lcem_scene_check_ex(lcem_scene *s, unsigned seed, double perturb, lcem_check_result *res, lcem_error *err)
{
    memset(res, 0, sizeof *res);
    double t0 = lcem_clock_now();
    lcem_prob *p;
    int rc = lcem_scene_problem(s, &p, err);
    if (rc) return rc;
    check_ws w;
    rc = ws_init(&w, p, err);
    const int nterms = lcem_scene_term_count(s);
    int enabled[LCEM_MAX_TERMS];
    if (!rc) {
        double h = lcem_scene_spacing(s);
        lcem_prob_restrict(p, lcem_scene_configuration(s), w.z);
        unsigned st = seed ? seed : 12345u;
        for (int64_t k = 0; k < w.n; k++) w.z[k] += perturb * h * urand(&st);
        for (int64_t k = 0; k < w.n; k++) w.d[k] = h * urand(&st);
        res->nterms = nterms;
        for (int t = 0; t < nterms; t++) enabled[t] = lcem_scene_term_enabled(s, t);
    }
    for (int t = 0; t < nterms && !rc; t++) {
        for (int u = 0; u < nterms; u++) lcem_scene_enable_term(s, u, u == t, NULL);
        snprintf(res->label[t], sizeof res->label[t], "%s", lcem_scene_term_label(s, t));
        rc = check_term(p, &w, t, (lcem_scene_term_ops(s, t)->caps & LCEM_ENERGY_HESSIAN) != 0, res, err);
    }
    if (res->nterms)
        for (int t = 0; t < nterms; t++) lcem_scene_enable_term(s, t, enabled[t], NULL);
    ws_free(&w);
    res->wall_time = lcem_clock_now() - t0;
    return rc;
}

int lcem_scene_check(lcem_scene *s, lcem_check_result *res, int *n_bad, lcem_error *err)
{
    lcem_check_result local;
    lcem_check_result *r = res ? res : &local;
    int rc = lcem_scene_check_ex(s, 12345u, 0.05, r, err);
    if (rc) return rc;
    int bad = 0;
    for (int t = 0; t < r->nterms; t++) bad += !r->pass[t];
    if (n_bad) *n_bad = bad;
    return LCEM_OK;
}
