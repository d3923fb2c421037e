/* core/solve/check.c - Taylor tests of the assembled problem (see check.h). */
#include "solve/check.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "scene/scene_impl.h"

static double urand(unsigned *st)
{
    *st = *st * 1103515245u + 12345u;
    return ((*st >> 8) & 0xffffff) / (double)0xffffff * 2 - 1;
}

/* y = H x for an upper-stored symmetric CSC */
static void symv(const lcem_reduced *r, const double *v, const double *x, double *y)
{
    memset(y, 0, sizeof(double) * (size_t)r->n);
    for (int c = 0; c < r->n; c++)
        for (int p = r->colptr[c]; p < r->colptr[c + 1]; p++) {
            int i = r->rowind[p];
            y[i] += v[p] * x[c];
            if (i != c) y[c] += v[p] * x[i];
        }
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

static int eval_z(lcem_scene *s, const double *z, double *f, double *gz, lcem_error *err)
{
    lcem_dofmap_expand(&s->map, z, s->xs);
    int adm;
    int rc = lcem_scene_eval_x(s, s->xs, NULL, f, gz ? s->gx : NULL, &adm, err);
    if (rc) return rc;
    if (!adm) return lcem_error_set(err, LCEM_ERR_NUMERIC, "check point is inadmissible (inverted element)");
    if (gz) lcem_dofmap_reduce(&s->map, s->gx, gz);
    return LCEM_OK;
}

int lcem_scene_check_ex(lcem_scene *s, unsigned seed, double perturb, FILE *out, lcem_check_result *res,
                        lcem_error *err)
{
    memset(res, 0, sizeof *res);
    int rc = lcem_scene_need_map(s, err);
    if (rc) return rc;
    int hess_all = 1;
    for (int t = 0; t < s->nterms; t++)
        if (!(s->terms[t]->ops->caps & LCEM_ENERGY_HESSIAN)) hess_all = 0;
    (void)hess_all;
    if ((rc = lcem_scene_need_reduced(s, err))) return rc;
    int64_t n = s->map.n_free;
    double h = fmin(s->mesh.h1, s->mesh.h2);
    double *z = malloc(sizeof(double) * (size_t)n), *d = malloc(sizeof(double) * (size_t)n);
    double *g = malloc(sizeof(double) * (size_t)n), *Hd = malloc(sizeof(double) * (size_t)n);
    double *zt = malloc(sizeof(double) * (size_t)n), *hv = malloc(sizeof(double) * (size_t)s->red.nnz);
    int enabled[LCEM_MAX_TERMS];
    if (!z || !d || !g || !Hd || !zt || !hv) {
        rc = lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the check");
        goto done;
    }
    for (int t = 0; t < s->nterms; t++) enabled[t] = s->terms[t]->enabled;
    lcem_dofmap_restrict(&s->map, s->x, z);
    unsigned st = seed ? seed : 12345u;
    for (int64_t k = 0; k < n; k++) z[k] += perturb * h * urand(&st);
    for (int64_t k = 0; k < n; k++) d[k] = h * urand(&st);
    res->nterms = s->nterms;
    for (int t = 0; t < s->nterms && !rc; t++) {
        for (int u = 0; u < s->nterms; u++) s->terms[u]->enabled = u == t;
        const int has_h = (s->terms[t]->ops->caps & LCEM_ENERGY_HESSIAN) != 0;
        double f0;
        if ((rc = eval_z(s, z, &f0, g, err))) break;
        double gd = 0, dHd = 0;
        for (int64_t k = 0; k < n; k++) gd += g[k] * d[k];
        if (has_h) {
            lcem_dofmap_expand(&s->map, z, s->xs);
            lcem_assembler a;
            lcem_scene_assembler(s, &a);
            double e[LCEM_MAX_TERMS];
            lcem_asm_out ao = {e, s->gx, s->hfull, 0, NULL, 1, -1};
            if ((rc = lcem_assemble(&a, s->xs, &ao, err))) break;
            lcem_reduced_apply(&s->red, s->hfull, hv);
            symv(&s->red, hv, d, Hd);
            for (int64_t k = 0; k < n; k++) dHd += d[k] * Hd[k];
        }
        /* steps from 1e-2 down to 3e-7 of d: kinks of the energy (the
         * smoothed lambda_max near isotropic Cbar) spoil the large steps, round-off
         * the small ones; the slope is taken in between (see asymptotic_slope) */
        enum { NE = 16 };
        double eps[NE], r1[NE], r2[NE];
        double e0 = 1e-2;
        for (int i = 0; i < NE; i++) {
            eps[i] = e0 * pow(0.5, i);
            for (int64_t k = 0; k < n; k++) zt[k] = z[k] + eps[i] * d[k];
            double f;
            if ((rc = eval_z(s, zt, &f, NULL, err))) break;
            r1[i] = fabs(f - f0 - eps[i] * gd);
            r2[i] = fabs(f - f0 - eps[i] * gd - 0.5 * eps[i] * eps[i] * dHd);
        }
        if (rc) break;
        /* round-off floor of the energy differences */
        double floor_ = 1e-14 * (fabs(f0) + fabs(eps[0] * gd) + 1e-300);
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
        int exact1 = r1max <= 100 * floor_, exact2 = has_h && r2max <= 100 * floor_;
        res->pass[t] = (exact1 || res->slope1[t] >= 1.9) && (!has_h || exact2 || res->slope2[t] >= 2.9);
        if (out) {
            fprintf(out, "check %-16s energy %.6e J  gradient slope %s%.3f", s->terms[t]->label, f0,
                    exact1 ? "(exact) " : "", exact1 ? 0.0 : res->slope1[t]);
            if (has_h)
                fprintf(out, "  hessian slope %s%.3f", exact2 ? "(exact) " : "", exact2 ? 0.0 : res->slope2[t]);
            else
                fprintf(out, "  hessian: none");
            fprintf(out, "  %s\n", res->pass[t] ? "ok" : "FAILED");
        }
    }
    for (int t = 0; t < s->nterms; t++) s->terms[t]->enabled = enabled[t];
done:
    free(z);
    free(d);
    free(g);
    free(Hd);
    free(zt);
    free(hv);
    return rc;
}

int lcem_scene_check(lcem_scene *s, FILE *out, int *n_bad, lcem_error *err)
{
    lcem_check_result r;
    int rc = lcem_scene_check_ex(s, 12345u, 0.05, out, &r, err);
    if (rc) return rc;
    int bad = 0;
    for (int t = 0; t < r.nterms; t++) bad += !r.pass[t];
    if (n_bad) *n_bad = bad;
    return LCEM_OK;
}
