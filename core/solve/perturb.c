/* core/solve/perturb.c - a reproducible random perturbation (see perturb.h). */
#include "solve/perturb.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bc/constraints.h"
#include "problem/problem.h"
#include "util/lcem_vec.h"

int lcem_scene_perturb(lcem_scene *s, uint64_t seed, double size, lcem_error *err)
{
    if (!(size > 0) || !isfinite(size))
        return lcem_error_set(err, LCEM_ERR_INVALID, "perturb: 'size' = %g must be > 0", size);
    lcem_prob *p;
    int rc = lcem_scene_problem(s, &p, err);
    if (rc) return rc;
    const size_t nfull = 3 * (size_t)lcem_scene_ncontrol(s);
    const lcem_dofmap *map = lcem_prob_dofmap(p);
    const int64_t n = map ? map->n_free : (int64_t)nfull;
    double *x = malloc(sizeof(double) * nfull), *z = malloc(sizeof(double) * (size_t)n);
    double *u = malloc(sizeof(double) * (size_t)n);
    if (!x || !z || !u) {
        free(x), free(z), free(u);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "perturb: out of memory (%lld variables)", (long long)n);
    }
    memcpy(x, lcem_scene_configuration(s), sizeof(double) * nfull);
    /* the seed's bits spread by the golden-ratio constant (xorshift64 needs
     * a nonzero state; nearby seeds must not give nearby sequences) */
    uint64_t st = (seed + 1) * 0x9E3779B97F4A7C15ull;
    if (!st) st = 1;
    for (int k = 0; k < 8; k++) lcem_rng_next(&st);
    const double *m = map ? lcem_prob_mass_free(p) : NULL;
    const double *lump = lcem_scene_lumped(s);
    double W = 0, ss = 0;
    for (int64_t k = 0; k < n; k++) {
        double mk = m ? m[k] : lump[k / 3];
        u[k] = lcem_rng_uniform(&st);
        W += mk;
        ss += mk * u[k] * u[k];
    }
    const double d = W > 0 ? sqrt(ss) / W : 0;
    if (!(d > 0)) {
        free(x), free(z), free(u);
        return lcem_error_set(err, LCEM_ERR_INVALID, "perturb: the scene has no free variable to perturb");
    }
    if (map) {
        lcem_prob_apply(p, x);
        lcem_prob_restrict(p, x, z);
    } else {
        memcpy(z, x, sizeof(double) * nfull);
    }
    for (int64_t k = 0; k < n; k++) z[k] += size * u[k] / d;
    if (map) lcem_prob_expand(p, z, x);
    else memcpy(x, z, sizeof(double) * nfull);
    memcpy(lcem_scene_x(s), x, sizeof(double) * nfull);
    free(x), free(z), free(u);
    return LCEM_OK;
}
