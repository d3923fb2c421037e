/*
 * core/scene/scene_loopbc.h - the prescribed boundaries of a Loop scene
 * (private to core/scene/): what lcem_scene_set_mesh_boundary stores, and
 * the fixed and dependent control points (fem/loop/loop_bc.h) built from
 * it.  A boundary is a set of the net's boundary tags (a gmsh physical
 * curve: its curve entities; a generator's loop: its index) with one
 * prescription: the point x(X) of the surface at the reference boundary
 * point X and, clamped, the slope dx/dnu across it (default: nu, the
 * reference's own slope).
 */
#ifndef LCEM_SCENE_LOOPBC_H
#define LCEM_SCENE_LOOPBC_H

#include "scene/scene.h"
#include "fem/loop/loop.h"
#include "fem/loop/loop_bc.h"
#include "bc/weakbc.h"

typedef struct lcem_scene_mbnd {
    char name[64];       /* for messages */
    int kind;            /* LCEM_BC_POSITIONED or LCEM_BC_CLAMPED */
    int ntags;
    int *tags;           /* owned */
    lcem_map_fn curve, slope;
    void *curve_ud, *slope_ud;
} lcem_scene_mbnd;

typedef struct lcem_scene_mbnds {
    int n, cap;
    lcem_scene_mbnd *b;
} lcem_scene_mbnds;

/* Add (replace = 0: refuse a tag prescribed already) or replace the
 * boundary called name; kind LCEM_BC_FREE removes it. */
int lcem_scene_mbnds_set(lcem_scene_mbnds *m, const lcem_loop_net *net, const char *name, int ntags, const int *tags,
                         lcem_bc_kind kind, lcem_map_fn curve, void *cud, lcem_map_fn slope, void *sud, int replace,
                         lcem_error *err);
void lcem_scene_mbnds_free(lcem_scene_mbnds *m);

/* The constraints of the boundaries in *bc (lcem_loop_bc_build with the
 * current configuration x as the prior); every value checked finite. */
int lcem_scene_mbnds_build(const lcem_scene_mbnds *m, const lcem_loop_net *net, const double *xref, const double *x,
                           lcem_loop_bc *bc, lcem_error *err);

/* owner[v] (bc->nv) = the owner tag of the rows of control point v: the
 * boundary k that constrains it, LCEM_OWNER_MESH + k (its reaction slot
 * k); LCEM_OWNER_UNUSED for a free point. */
void lcem_scene_mbnds_owners(const lcem_scene_mbnds *m, const lcem_loop_bc *bc, int *owner);

/* The penalty of the boundaries imposed weakly (bc/weakbc.h) in *w: one
 * group per boundary tag (curve), 5 Gauss points per boundary edge with
 * the patch's control points, the curve and (clamped) slope of its
 * boundary there; its start (lcem_weak_project) is bc's fixed and
 * dependent values, the strong constraints' (lcem_scene_mbnds_build). */
int lcem_scene_mbnds_weak(const lcem_scene_mbnds *m, const lcem_loop_net *net, const double *xref,
                          const lcem_loop_bc *bc, lcem_weak *w, lcem_error *err);

#endif
