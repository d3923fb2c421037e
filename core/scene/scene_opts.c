/*
 * core/scene/scene_opts.c - the schema of a scene description and the
 * checks of lcem_scene_opts against it (see scene.h).
 */
#include "scene/scene.h"

#include <math.h>

#include "param/schema.h"

const lcem_param_spec lcem_scene_schema[LCEM_SCENE_NKEYS] = {
    [LCEM_SCENE_SIZE] = {.key = "size", .type = LCEM_PARAM_ANY, .unit = "m", .min = LCEM_SCENE_SIZE_MIN,
                         .max = LCEM_SCENE_SIZE_MAX,
                         .doc = "the reference rectangle {l1, l2} (m), default {10e-3, 4e-3}; each side from "
                                "1 nm to 1 km"},
    [LCEM_SCENE_CELLS] = {.key = "cells", .type = LCEM_PARAM_ANY, .unit = "1",
                          .doc = "squares {nx, ny} or \"NXxNY\", each split into two triangles; default 400x160"},
    [LCEM_SCENE_QUADRATURE] = {.key = "quadrature", .type = LCEM_PARAM_INT, .unit = "1", .def = 4, .min = 1,
                               .max = 30, .doc = "exactness degree of the triangle quadrature rule"},
    [LCEM_SCENE_THREADS] = {.key = "threads", .type = LCEM_PARAM_INT, .unit = "1", .def = 0, .min = 0, .max = 64,
                            .doc = "assembly threads; 0 = one per core"},
    [LCEM_SCENE_STRESS_SCALE] = {.key = "stress_scale", .type = LCEM_PARAM_REAL, .unit = "N/m", .def = 0,
                                 .min = 0, .max = LCEM_SCENE_STRESS_MAX,
                                 .doc = "sigma of the stopping rule; 0 = the largest the terms declare, "
                                        "else from 1e-6 to 1e9 N/m (the range of a membrane's mu_t)"},
    [LCEM_SCENE_PIN] = {.key = "pin", .type = LCEM_PARAM_BOOL, .unit = "1", .def = 0,
                        .doc = "pin the six rigid-body motions of a sheet without prescribed edges with the 3-2-1 "
                               "pins at the reference (the same as gauge = \"pins\")"},
    [LCEM_SCENE_GAUGE] = {.key = "gauge", .type = LCEM_PARAM_ENUM, .unit = "1", .def = LCEM_GAUGE_MEAN,
                          .choices = "mean|pins|none",
                          .doc = "rigid-body motions of a sheet without prescribed edges: mean (placed after each "
                                 "solve with zero mean displacement and zero mean rotation; needs rigid-invariant "
                                 "terms), pins (3-2-1 pins at the reference), none (left free)"},
    [LCEM_SCENE_LEVELS] = {.key = "levels", .type = LCEM_PARAM_INT, .unit = "1", .def = 1, .min = 1, .max = 8,
                           .doc = "coarse-to-fine levels of a solve that does not say"},
    [LCEM_SCENE_IMPOSE] = {.key = "impose", .type = LCEM_PARAM_ENUM, .unit = "1", .def = 0,
                           .choices = "strong|weak",
                           .doc = "prescribed edges (a mesh's prescribed boundaries too) as constraint rows "
                                  "(strong) or as a penalty on their trace and slope (weak: keeps the order of "
                                  "terms that read second derivatives, docs/discretisation.md, docs/loop.md); "
                                  "nothing to impose with free edges only"},
    [LCEM_SCENE_TERMS] = {.key = "terms", .type = LCEM_PARAM_ANY, .unit = "1",
                          .doc = "the energy terms, a list of term descriptors"},
    [LCEM_SCENE_BOUNDARY] = {.key = "boundary", .type = LCEM_PARAM_ANY, .unit = "1",
                             .doc = "the edges' conditions { left = ..., right = ..., bottom = ..., top = ... }"},
    [LCEM_SCENE_MESH] = {.key = "mesh", .type = LCEM_PARAM_ANY, .unit = "1",
                         .doc = "an unstructured triangle mesh instead of the rectangle (Loop subdivision elements, "
                                "docs/loop.md): a gmsh file name (MSH 4.1) or a generated mesh {disc = {radius, h}}, "
                                "{annulus = {r1, r2, h}} or {polygon = {outer = {{x, y}, ...}, holes = {...}, h}}; "
                                "size and cells are then not given"},
};

void lcem_scene_opts_set(lcem_scene_opts *o, const lcem_param_value v[LCEM_SCENE_NKEYS])
{
    o->quad_degree = (int)v[LCEM_SCENE_QUADRATURE].i;
    o->threads = (int)v[LCEM_SCENE_THREADS].i;
    o->stress_scale = v[LCEM_SCENE_STRESS_SCALE].r;
    o->pin = (int)v[LCEM_SCENE_PIN].i;
    o->gauge = (int)v[LCEM_SCENE_GAUGE].i;
    o->levels = (int)v[LCEM_SCENE_LEVELS].i;
    o->impose = (int)v[LCEM_SCENE_IMPOSE].i;
}

int lcem_levels_check(int levels, const int cells[2], int flat, lcem_error *err)
{
    if (levels <= 1) return LCEM_OK;
    int f = 1 << (levels - 1);
    if (cells[0] < f || cells[1] < f)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "levels = %d makes the coarsest mesh %dx%d / %d, fewer than 1 cell; cells = %dx%d", levels,
                              cells[0], cells[1], f, cells[0], cells[1]);
    if (cells[0] % f || cells[1] % f)
        return lcem_error_set(err, LCEM_ERR_INVALID, "levels = %d needs cells divisible by %d; cells = %dx%d", levels, f,
                              cells[0], cells[1]);
    if (!flat)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "levels > 1 needs a flat reference; this scene's was set by scene:set_reference");
    return LCEM_OK;
}

int lcem_scene_opts_check(const lcem_scene_opts *o, lcem_error *err)
{
    lcem_param_value v[LCEM_SCENE_NKEYS] = {
        [LCEM_SCENE_QUADRATURE] = {.i = o->quad_degree},
        [LCEM_SCENE_THREADS] = {.i = o->threads},
        [LCEM_SCENE_STRESS_SCALE] = {.r = o->stress_scale},
        [LCEM_SCENE_PIN] = {.i = o->pin},
        [LCEM_SCENE_GAUGE] = {.i = o->gauge},
        [LCEM_SCENE_LEVELS] = {.i = o->levels},
        [LCEM_SCENE_IMPOSE] = {.i = o->impose},
    };
    int rc = lcem_params_check(lcem_scene_schema, LCEM_SCENE_NKEYS, v, "scene", err);
    if (rc) return rc;
    if (o->pin && o->gauge == LCEM_GAUGE_NONE)
        return lcem_error_set(err, LCEM_ERR_INVALID, "scene: pin = true and gauge = \"none\" contradict each other");
    if (o->stress_scale != 0 && !(o->stress_scale >= LCEM_SCENE_STRESS_MIN))
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "scene: 'stress_scale' = %g N/m is out of range: 0 (from the terms) or [%g, %g] N/m",
                              o->stress_scale, LCEM_SCENE_STRESS_MIN, LCEM_SCENE_STRESS_MAX);
    for (int k = 0; k < 2; k++) {
        if (!(o->size[k] > 0) || !isfinite(o->size[k]))
            return lcem_error_set(err, LCEM_ERR_INVALID, "scene: size[%d] = %g m must be a positive finite length", k + 1,
                                  o->size[k]);
        if (!(o->size[k] >= LCEM_SCENE_SIZE_MIN && o->size[k] <= LCEM_SCENE_SIZE_MAX))
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "scene: size[%d] = %g m is out of range [%g, %g] m: lcem models sheets from a "
                                  "nanometre to a kilometre (beyond, the powers of the length in the kernels leave "
                                  "double precision)",
                                  k + 1, o->size[k], LCEM_SCENE_SIZE_MIN, LCEM_SCENE_SIZE_MAX);
        if (o->cells[k] < 1 || o->cells[k] > 100000)
            return lcem_error_set(err, LCEM_ERR_INVALID, "scene: 'cells' = %dx%d: each count must be in [1, 100000]",
                                  o->cells[0], o->cells[1]);
    }
    return lcem_levels_check(o->levels, o->cells, 1, err);
}
