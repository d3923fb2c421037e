/*
 * core/fem/loop/msh.h - reader for gmsh meshes in the MSH 4.1 format, ASCII
 * or binary (little-endian, data size 8), as written by gmsh >= 4.1
 * (`gmsh -2 -format msh41 sheet.geo`, or `-bin` for binary).
 *
 * What is read: $MeshFormat (must be 4.1), $PhysicalNames, $Entities
 * (which physical groups each point, curve and surface belongs to), $Nodes
 * and $Elements.  3-node triangles (type 2) form the mesh; 2-node lines
 * (type 1) tag the boundary edges with their curve; points (type 15) are
 * kept as tagged vertices.  Every other section is skipped.  Nodes that no
 * triangle uses (e.g. a circle's centre point) are dropped; the others are
 * renumbered 0..nv-1 in file order, and keep their gmsh tags for messages.
 *
 * Errors say "file:line:" (ASCII) or "file: byte N:" (binary) and the
 * offending value: a missing or unreadable file, a format version other
 * than 4.1, a truncated section, a malformed number, a node tag that no
 * $Nodes block defines, an element type lcem cannot use in a surface mesh
 * (quadrangles, second-order elements: mesh with -order 1 and without
 * recombination), a line that is not an edge of the triangles.  Then
 * lcem_msh_trimesh validates the mesh (trimesh.h), naming gmsh's node and
 * element tags and their lines.
 *
 * Ownership: lcem_msh_read fills *m with arrays it allocates;
 * lcem_msh_free releases them.  No global state; thread-safe.
 */
#ifndef LCEM_FEM_LOOP_MSH_H
#define LCEM_FEM_LOOP_MSH_H

#include "lcem/common.h"
#include "fem/loop/trimesh.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LCEM_MSH_NAME_MAX 128

typedef struct lcem_msh_group {
    int dim, tag;                  /* physical group: dimension and tag */
    char name[LCEM_MSH_NAME_MAX];  /* its name, "" if unnamed */
} lcem_msh_group;

/* An entity (geometric point, curve or surface) and its physical groups. */
typedef struct lcem_msh_entity {
    int dim, tag;
    int nphys;
    int *phys;                     /* physical tags */
} lcem_msh_entity;

typedef struct lcem_msh {
    char source[512];              /* the path, for messages */
    int binary;                    /* 1 if the file was binary */
    int nv;
    double *xyz;                   /* 3 nv */
    long *vtag;                    /* gmsh node tag of each vertex */
    int *vline;                    /* line of each node's coordinates (ASCII), byte offset / 1 otherwise */
    int nt;
    int *tri;                      /* 3 nt vertex indices */
    long *ttag;                    /* gmsh element tag */
    int *tline;
    int *tentity;                  /* surface entity of each triangle */
    int nline;
    int (*line)[2];                /* 2-node lines, vertex indices */
    int *lentity;                  /* curve entity of each line */
    int *lline;
    int npoint;
    int *point;                    /* vertices of point elements (-1 if unused by the triangles) */
    int *pentity;
    int ngroups;
    lcem_msh_group *groups;
    int nentities;
    lcem_msh_entity *entities;
} lcem_msh;

int lcem_msh_read(const char *path, lcem_msh *m, lcem_error *err);
void lcem_msh_free(lcem_msh *m);

/* Index in m->groups of the physical group called name (any dimension if
 * dim < 0), or -1. */
int lcem_msh_group_find(const lcem_msh *m, const char *name, int dim);

/* 1 if the entity (dim, tag) belongs to physical group `phys` (of that dim). */
int lcem_msh_entity_in(const lcem_msh *m, int dim, int tag, int phys);

/* The validated mesh (planar when every z is 0) and, for each of its
 * half-edges 3t+i on the boundary, the tag of the curve entity whose line
 * covers it (0 if no line does; interior half-edges get -1).  *btag is
 * malloc'ed (3 nt entries); the caller frees it. */
int lcem_msh_trimesh(const lcem_msh *m, lcem_trimesh **mesh, int **btag, lcem_error *err);

#ifdef __cplusplus
}
#endif
#endif
