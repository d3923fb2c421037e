/*
 * core/fem/loop/loop_patches.h - what assembly (fem/assembly.h) needs of an
 * unstructured discretisation beside its tables: the Hessian's pattern
 * from the patches, the position of every pair of an element's control
 * points in it, and a schedule of element clusters for bit-identical
 * threads.
 *
 * Pattern: two net vertices couple when some element's patch (its control
 * points, loop_tables.h) holds both.  Upper triangle in CSC over 3
 * coordinates per vertex, rows sorted, exactly the layout of
 * fem/pattern.h: column (c, b) holds rows (r, a) for every coupled r <= c
 * (the diagonal block's a <= b only), so entry (r, a) x (c, b) is at
 * colptr[3 c + b] + 3 rank + a with rank the index of r among c's coupled
 * vertices.  That rank is tabulated per element pair (rank), so assembly
 * scatters without searching.  Every vertex couples with itself (a vertex
 * in no patch keeps an empty-valued diagonal block).
 *
 * Schedule: the elements are split into clusters (bands of the reference
 * X2 coordinate twice as wide as the largest patch, elements in increasing
 * index inside a band), and the clusters are coloured greedily (in band
 * order) so that no two clusters of a colour share a control point.
 * Assembly runs the colours one after another, the clusters of a colour in
 * parallel: every global entry then receives its contributions in colour,
 * cluster-element and point order, whatever the number of threads (the
 * strips of the structured mesh are the special case of two colours).
 *
 * Ownership: lcem_loop_patches_build allocates; lcem_loop_patches_free
 * releases.  The tables it views (t) are borrowed and must outlive it.
 */
#ifndef LCEM_FEM_LOOP_PATCHES_H
#define LCEM_FEM_LOOP_PATCHES_H

#include "lcem/common.h"
#include "fem/loop/loop_tables.h"
#include "fem/pattern.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lcem_loop_patches {
    const lcem_loop_tables *tab; /* borrowed */
    int64_t nnodes;              /* net vertices (control points) */
    int maxk, maxq;              /* largest control points / points of an element */
    lcem_pattern pat;            /* n, nnz, colptr, rowind (rank = NULL: see rank below) */
    int64_t *roff;               /* nelem + 1: offset of the element's K x K ranks */
    int *rank;                   /* rank[roff[e] + K ka + kb]: rank of ctrl ka among the
                                    vertices coupled with ctrl kb when ctrl ka <= ctrl kb,
                                    else -1 */
    int ncolour;
    int *cstart;                 /* ncolour + 1: clusters of colour c are cstart[c] .. */
    int ncluster;
    int *cluster;                /* ncluster, in colour order: cluster ids */
    int64_t *estart;             /* ncluster + 1: elements of cluster id k: elem[estart[k] ..] */
    int *elem;                   /* nelem */
} lcem_loop_patches;

/* Build for tables t of a net with nnodes vertices whose reference control
 * points are Xref (3 per vertex; the bands use their X2).  Errors: an
 * element with a repeated control point (names it), out of memory, a
 * pattern beyond int indices. */
int lcem_loop_patches_build(lcem_loop_patches *p, const lcem_loop_tables *t, int64_t nnodes, const double *Xref,
                            lcem_error *err);
void lcem_loop_patches_free(lcem_loop_patches *p);

/* Position of entry (row ctrl ka, coord a) x (column ctrl kb, coord b) of
 * element e in the pattern's values, for ctrl ka <= ctrl kb. */
static inline int lcem_loop_patches_pos(const lcem_loop_patches *p, int64_t e, int K, const int *ctrl, int ka, int a,
                                        int kb, int b)
{
    return p->pat.colptr[3 * ctrl[kb] + b] + 3 * p->rank[p->roff[e] + K * ka + kb] + a;
}

/* Lumped mass per vertex (int B_v dA, m^2) and the consistent mass
 * int B_i B_j dA times I3 in the pattern's values (val: pat.nnz). */
void lcem_loop_patches_lumped(const lcem_loop_patches *p, double *lumped);
void lcem_loop_patches_mass(const lcem_loop_patches *p, double *val);

#ifdef __cplusplus
}
#endif
#endif
