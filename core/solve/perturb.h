/*
 * core/solve/perturb.h - a reproducible small random perturbation of a
 * scene's configuration (scene:perturb; issue 19, point 4: the basins of
 * the backends from many perturbed starts).
 *
 * In the constraint-eliminated coordinates z of hfactor.h (x = x_p + Z z;
 * without constraints every coordinate is free): z <- z + size u / d(u),
 * u_k uniform in [-1/2, 1/2) from the xorshift64 sequence of lcem_vec.h
 * started at a state mixed from seed, and d(u) = sqrt(sum m_k u_k^2) / W
 * the deflation distance of deflation.h (m_k the lumped masses of the free
 * variables, W their sum).  So the perturbed configuration lies at the
 * distance size from the current one, measured as scene:explore measures
 * distances (mesh-independent), satisfies the constraints, and is the same
 * for the same seed on every build and thread count.
 *
 * Thread-safety: no global state; one scene per thread.
 */
#ifndef LCEM_PERTURB_H
#define LCEM_PERTURB_H

#include <stdint.h>

#include "lcem/common.h"
#include "scene/scene.h"

/* size > 0 (LCEM_ERR_INVALID otherwise, naming it); LCEM_ERR_NOMEM. */
int lcem_scene_perturb(lcem_scene *s, uint64_t seed, double size, lcem_error *err);

#endif
