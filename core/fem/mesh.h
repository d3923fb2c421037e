/*
 * core/fem/mesh.h - the structured three-direction triangle mesh of a rectangle
 * with one ring of ghost nodes.  Numbering is computed, never stored.
 *
 * Nodes sit at (i h1, j h2) for i = -1 .. nx+1, j = -1 .. ny+1; physical
 * nodes have 0 <= i <= nx, 0 <= j <= ny.  Square (i, j), 0 <= i < nx,
 * 0 <= j < ny, is split along its (1,1) diagonal into element 2 (j nx + i)
 * (orientation 0, lower: (i,j) (i+1,j) (i+1,j+1)) and element 2 (j nx + i) + 1
 * (orientation 1, upper: (i,j) (i+1,j+1) (i,j+1)).  Every element has the 12
 * control points of the regular box-spline patch (lcem_boxspline_offsets),
 * which is why one ghost ring suffices.  The two ghost corners
 * (nx+1, -1) and (-1, ny+1) belong to no patch.
 */
#ifndef LCEM_MESH_H
#define LCEM_MESH_H

#include "lcem/common.h"

typedef struct lcem_mesh {
    int nx, ny;       /* squares along X1, X2 */
    double l1, l2;    /* sheet size (m) */
    double h1, h2;    /* l1 / nx, l2 / ny */
    int NX, NY;       /* nodes per direction including ghosts: nx + 3, ny + 3 */
    int64_t nnodes;   /* NX * NY */
    int64_t nelem;    /* 2 nx ny */
} lcem_mesh;

/* Largest mesh accepted: keeps every index of the Hessian pattern in int. */
#define LCEM_MESH_MAX_CELLS 4000000

int lcem_mesh_init(lcem_mesh *m, double l1, double l2, int nx, int ny, lcem_error *err);

static inline int64_t lcem_mesh_node(const lcem_mesh *m, int i, int j)
{
    return (int64_t)(j + 1) * m->NX + (i + 1);
}

static inline void lcem_mesh_node_ij(const lcem_mesh *m, int64_t n, int *i, int *j)
{
    *j = (int)(n / m->NX) - 1;
    *i = (int)(n % m->NX) - 1;
}

static inline int lcem_mesh_is_physical(const lcem_mesh *m, int i, int j)
{
    return i >= 0 && i <= m->nx && j >= 0 && j <= m->ny;
}

/* Square and orientation of element e. */
static inline void lcem_mesh_element(const lcem_mesh *m, int64_t e, int *i, int *j, int *orient)
{
    int64_t sq = e >> 1;
    *orient = (int)(e & 1);
    *i = (int)(sq % m->nx);
    *j = (int)(sq / m->nx);
}

/* The 12 control points of element e, in lcem_boxspline_offsets order. */
void lcem_mesh_patch(const lcem_mesh *m, int64_t e, int64_t nodes[12]);

/* 1 if node (i, j) lies in some element's patch (0 for the two dead ghost
 * corners). */
int lcem_mesh_node_used(const lcem_mesh *m, int i, int j);

#endif
