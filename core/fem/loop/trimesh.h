/*
 * core/fem/loop/trimesh.h - an unstructured, oriented, manifold triangle
 * mesh with half-edge adjacency, boundary loops and valences, built from
 * arrays with full validation.
 *
 * Half-edges.  Half-edge h = 3 t + i of triangle t runs from tri[3t+i] to
 * tri[3t + (i+1)%3]; twin[h] is the opposite half-edge of the neighbouring
 * triangle, or -1 on the boundary.  Triangles are counter-clockwise: seen
 * from the side the normal points to, the interior of a triangle lies to
 * the left of each of its half-edges.  Around a vertex v the next
 * counter-clockwise neighbour after w is the third vertex of the triangle
 * holding the half-edge v -> w (lcem_trimesh_fan).
 *
 * Validation (lcem_trimesh_create) rejects, with an error naming the
 * triangle or vertex (by its user tag and source line when the caller gives
 * them, e.g. a .msh file), and never crashes on:
 *   - an index out of range, a non-finite coordinate, a triangle that
 *     repeats a vertex;
 *   - duplicate vertices (closer than dup_tol times the bounding-box
 *     diagonal) and vertices that no triangle uses;
 *   - an edge shared by more than two triangles (non-manifold edge);
 *   - two triangles that traverse their common edge in the same direction
 *     (inconsistent orientation);
 *   - a vertex whose triangles form more than one fan (non-manifold vertex,
 *     e.g. two sheets touching at a point);
 *   - degenerate triangles (area <= 1e-12 times the squared longest edge)
 *     and, for planar meshes, inverted ones (orientation opposite to the
 *     mesh's total signed area; a mesh that is clockwise as a whole is
 *     accepted and reversed, which only renames the orientation);
 *   - interior vertices of valence < 3 and any vertex of valence >
 *     max_valence (default LCEM_TRIMESH_MAX_VALENCE).
 *
 * Ownership: lcem_trimesh_create copies the input arrays; the mesh owns
 * every array in the struct until lcem_trimesh_destroy.  All functions on a
 * built mesh are read-only and thread-safe.
 */
#ifndef LCEM_FEM_LOOP_TRIMESH_H
#define LCEM_FEM_LOOP_TRIMESH_H

#include "lcem/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Default valence limit: Loop's basis is evaluated and tested for valences
 * 3..16 (see loop_eval.h); the local patch sizes are dimensioned for it. */
#define LCEM_TRIMESH_MAX_VALENCE 16

/* Largest mesh accepted (triangles), so that every half-edge index fits in
 * an int. */
#define LCEM_TRIMESH_MAX_TRI 200000000

typedef struct lcem_trimesh_opts {
    int planar;           /* 1: a planar mesh in z = 0 (z must be 0), with
                             the orientation check on signed areas; 0: a
                             surface in 3-D (default) */
    double dup_tol;       /* duplicate-vertex distance relative to the
                             bounding-box diagonal; 0 = default 1e-10 */
    int max_valence;      /* 0 = LCEM_TRIMESH_MAX_VALENCE; at most that */
    const char *source;   /* file name for messages, or NULL */
    const long *vtag;     /* user tag of each vertex (e.g. gmsh node tag), or NULL = index */
    const long *ttag;     /* user tag of each triangle, or NULL = index */
    const int *vline;     /* source line of each vertex, or NULL */
    const int *tline;     /* source line of each triangle, or NULL */
    int topology_only;    /* 1: skip the geometric checks (duplicates,
                             degenerate and inverted triangles), e.g. for a
                             ghost layer, whose vertices are unknowns, not
                             a geometry */
} lcem_trimesh_opts;

typedef struct lcem_trimesh {
    int nv, nt;
    double *xyz;       /* 3 nv coordinates */
    int *tri;          /* 3 nt vertex indices, counter-clockwise */
    int *twin;         /* 3 nt: opposite half-edge or -1 */
    int *vhe;          /* nv: an outgoing half-edge; the boundary one
                          (twin -1) for a boundary vertex, so that the fan
                          walk from it covers every triangle of the vertex */
    int *valence;      /* nv: number of edges at the vertex */
    int *ntri_at;      /* nv: number of triangles at the vertex */
    signed char *on_boundary; /* nv: 1 if the vertex lies on a boundary loop */
    int nloops;        /* boundary loops */
    int *loop_start;   /* nloops + 1 offsets into loop_he */
    int *loop_he;      /* boundary half-edges, each loop in order (the
                          interior on the left) */
    int ncomponents;   /* connected components */
    int flipped;       /* 1 if the input was clockwise and was reversed */
} lcem_trimesh;

/* Build and validate a mesh from nv vertices (xyz, 3 per vertex) and nt
 * triangles (tri, 3 vertex indices each, 0-based).  opts may be NULL
 * (defaults).  On success *out is a new mesh; on failure *out is NULL and
 * err says what is wrong, naming the triangle or vertex. */
int lcem_trimesh_create(int nv, const double *xyz, int nt, const int *tri, const lcem_trimesh_opts *opts,
                        lcem_trimesh **out, lcem_error *err);
void lcem_trimesh_destroy(lcem_trimesh **m);

/* Vertex at the start / end of half-edge h. */
static inline int lcem_trimesh_he_from(const lcem_trimesh *m, int h) { return m->tri[h]; }
static inline int lcem_trimesh_he_to(const lcem_trimesh *m, int h)
{
    return m->tri[h - h % 3 + (h % 3 + 1) % 3];
}

/* The counter-clockwise fan of vertex v: its neighbours nb[0..n-1] (for a
 * boundary vertex nb[0] is the end of its outgoing boundary edge and
 * nb[n-1] the start of its incoming one) and the triangles tr[k] = (v,
 * nb[k], nb[k+1]) (n - 1 of them on the boundary, n in the interior).
 * Either array may be NULL; cap bounds both.  Returns the valence n, or -1
 * if it exceeds cap. */
int lcem_trimesh_fan(const lcem_trimesh *m, int v, int *nb, int *tr, int cap);

/* Signed area (planar, z ignored) of triangle t. */
double lcem_trimesh_area2d(const lcem_trimesh *m, int t);

#ifdef __cplusplus
}
#endif
#endif
