/*
 * core/solve/check.h - Taylor tests of a scene's assembled energy, term by term:
 *   r1(eps) = |Pi(z + eps d) - Pi(z) - eps g.d|              ~ eps^2
 *   r2(eps) = |Pi(z + eps d) - Pi(z) - eps g.d - eps^2/2 d.H d| ~ eps^3
 * at a randomly perturbed copy of the current configuration, over the free
 * variables (so constraints and elimination are checked too), with steps
 * eps = 1e-2 .. 3e-7 (times a random direction of size h).  The printed
 * slopes are the asymptotic log-log slopes: the mean pairwise slope of the
 * smallest steps whose remainders stand clear of round-off.  A term passes
 * with r1 slope >= 1.9 and (if it has a Hessian) r2 slope >= 2.9.
 */
#ifndef LCEM_CHECK_H
#define LCEM_CHECK_H

#include "scene/scene.h"

typedef struct lcem_check_result {
    int nterms;
    char label[LCEM_MAX_TERMS][64];
    double energy[LCEM_MAX_TERMS];             /* J, the term alone at the check point */
    double slope1[LCEM_MAX_TERMS], slope2[LCEM_MAX_TERMS]; /* slope2 NaN: no Hessian */
    int exact1[LCEM_MAX_TERMS], exact2[LCEM_MAX_TERMS];   /* remainder at round-off everywhere
                                                             (a linear / quadratic term) */
    int has_hessian[LCEM_MAX_TERMS];
    int pass[LCEM_MAX_TERMS];
    double wall_time;                          /* s, the whole check */
} lcem_check_result;

/* Run the test on every term (each alone) with the default seed and
 * perturbation; res (may be NULL) gets the per-term results, n_bad the
 * number of failing terms.  The configuration and the enabled flags are
 * restored afterwards.  Nothing is printed: the caller reports res. */
int lcem_scene_check(lcem_scene *s, lcem_check_result *res, int *n_bad, lcem_error *err);
int lcem_scene_check_ex(lcem_scene *s, unsigned seed, double perturb, lcem_check_result *res, lcem_error *err);

#endif
