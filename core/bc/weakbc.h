/*
 * core/bc/weakbc.h - weakly imposed edges: a penalty energy on the edge trace
 * (and, clamped, on the slope across the edge) instead of constraint rows.
 *
 *   Pi_w(x) = sum_e mu_e/2 int_e |x(s) - gamma_e(s)|^2 ds
 *           + sum_e [clamped] mun_e/2 int_e |dx/dn(s) - slope_e(s)|^2 ds
 *
 * Why (measured in docs/discretisation.md): on the C2 box spline the three
 * control lines at an edge carry more than the trace: the diagonal second
 * derivative across it, and at a corner the twist.  Constraint rows that
 * fix those lines (core/bc/constraints.c, impose = strong) fix that extra
 * information at values the curves alone cannot know, which costs energy
 * at order ~1 near prescribed edges and corners.  The penalty fixes only
 * what the trace sees; the energy decides the rest.
 *
 * Scaling.  mu_e is set so that the penalty adds LCEM_WEAK_BETA times the
 * energy's own stiffness to the diagonal of the Hessian at the edge:
 *     mu_e int B_k^2 ds = beta Hbar_e,
 * Hbar_e the mean Hessian diagonal of the enabled terms over the edge line
 * at the reference configuration.  With the Laplacian term
 * Hbar ~ cbar_t / h^2, so mu ~ beta cbar_t / h^3 and the penalty shifts the
 * energy by -1/2 int |f|^2 / mu = O(h^3 / beta) (f the edge traction); the
 * condition number grows by the factor beta.  The slope's dual is the
 * bending moment m (2 cbar_t lap x for the Laplacian), O(1) at a clamped
 * edge: scaled the same way (mun_e int (dB_k/dn)^2 ds = beta_s Hbar_e,
 * mun ~ cbar_t / h) its shift -1/2 int |m|^2 / mun is O(h), which capped the
 * clamped readings at order ~2 (docs/discretisation.md).  So mun_e carries
 * (L_e / h_e)^2 more, L_e the edge's length (n_e cells):
 *     mun_e int (dB_k/dn)^2 ds = beta_s n_e^2 Hbar_e,
 * mun ~ cbar_t L_e^2 / h^3 and a shift O(h^3), the order of the trace's.
 *
 * Both discretisations.  The penalty is a list of quadrature points, each
 * with its own control points (12 on the structured mesh; a Loop element's
 * patch, more than 12 next to an irregular boundary vertex) and a group
 * with its own mu, mun: a structured edge (lcem_weak_build), or one
 * boundary tag of a Loop net (scene/scene_loopbc.h, lcem_scene_mbnds_weak),
 * where e runs over the tag's boundary edges, n_e is their number, the
 * "edge line" is the tag's boundary vertices and the slope's int
 * (dB_k/dn)^2 ds is averaged over the ghosts of its edges (lstart, sstart
 * below).  Evaluation, scaling, reactions and projection are one code.
 *
 * Ownership: everything here is owned by the lcem_weak object (its arrays
 * are freed by lcem_weak_free); curves are called while building only.
 */
#ifndef LCEM_WEAKBC_H
#define LCEM_WEAKBC_H

#include "bc/constraints.h"
#include "lcem/common.h"
#include "fem/mesh.h"
#include "fem/pattern.h"

/* Penalty stiffnesses relative to the energy's Hessian diagonal at the edge
 * (measured choices, docs/discretisation.md).  Trace: 10 keeps the penalty's
 * energy shift below 3e-4 of the Up-Up energy from 50 x 20 cells on while
 * explicit backends (dynrelax, fire) need ~3x the steps of constraint rows
 * (the penalty raises the largest stiffness ~beta-fold); 100 costs 10x.
 * Slope (clamped), times n_e^2 (above): 100 gives the clamped Up-Up reading
 * order 3.2 on 25 x 10 ... 100 x 40 (10: 2.35; the former h-blind 1000:
 * 1.9), at 1e4 the terms' stiffness on 10-cell edges. */
#define LCEM_WEAK_BETA 10.0
#define LCEM_WEAK_BETA_SLOPE 100.0

/* One prescribed boundary piece with its own stiffness: a structured edge,
 * or one boundary tag (curve) of a Loop net. */
typedef struct lcem_weak_group {
    char name[96];   /* for messages: "left edge", "boundary 'rim' (curve 2)" */
    int kind;        /* 1 positioned, 2 clamped */
    int owner;       /* LCEM_OWNER_* (a mesh boundary: LCEM_OWNER_MESH + k): its reaction slot */
    int ncell;       /* n_e: cells (boundary edges) along it, the slope's n_e^2 */
    double mu, mun;  /* J/m^3 and J/m; set by lcem_weak_scale */
} lcem_weak_group;

/* Points of any discretisation: point q has the control points
 * node[qstart[q] .. qstart[q + 1]) (12 on the structured mesh, the patch's
 * on a Loop net, more near irregular boundary vertices). */
typedef struct lcem_weak {
    int64_t nq;          /* quadrature points (5-point Gauss per cell or boundary edge) */
    int64_t *qstart;     /* nq + 1 */
    int *group;          /* nq: the group of each point */
    int64_t *node;       /* qstart[nq]: control points nonzero at the point */
    double *B, *Bn;      /* qstart[nq]: their values and inward normal derivatives */
    double *gam, *slope; /* nq x 3: gamma and (clamped) the prescribed slope */
    double *w;           /* nq: Gauss weight times cell length (m) */
    int ngroup;
    lcem_weak_group *grp;
    int64_t *lstart, *line; /* group g's control points on the boundary line (the
                               Hessian diagonal's mean, the trace's scale):
                               line[lstart[g] .. lstart[g + 1]) */
    int64_t *sstart, *sline; /* the control points whose mean int (dB/dn)^2 ds
                                scales the slope term: the structured mesh's edge
                                line (as the trace's); a Loop net's ghosts of the
                                group's edges (on a boundary along a lattice line
                                of an equilateral net the edge line's dB/dn vanish
                                by symmetry, so they cannot scale it) */
    int scaled;
    double energy;        /* Pi_w at the last lcem_weak_eval (J) */
    /* the fitted strips (the values strong rows would impose): the start
     * that lcem_weak_project gives the configuration */
    int64_t nproj;
    int64_t *pdof, *pmaster; /* master -1: fixed */
    double *pc, *ps;
    /* the constant Hessian of Pi_w on one pattern: positions and values */
    const lcem_pattern *hpat;
    int64_t nh;
    int *hpos;
    double *hval;
} lcem_weak;

/* Allocate (zeroed) nq points with nent control-point entries in all,
 * ngroup groups with nline boundary-line points and nsline slope-scale
 * points in all, and nproj projected coordinates; the builder fills them
 * (qstart[0] = lstart[0] = sstart[0] = 0 is set). */
int lcem_weak_alloc(lcem_weak *w, int64_t nq, int64_t nent, int ngroup, int64_t nline, int64_t nsline, int64_t nproj,
                    lcem_error *err);

/* Quadrature points, curves and slopes of every weak edge of the
 * structured mesh (e[k].kind != 0); the projection is left empty (nproj
 * 0, the caller allocates it with lcem_weak_alloc_projection, which
 * replaces any it had). */
int lcem_weak_build(lcem_weak *w, const lcem_mesh *m, const lcem_edge_spec e[4], lcem_error *err);
int lcem_weak_alloc_projection(lcem_weak *w, int64_t n, lcem_error *err);
void lcem_weak_free(lcem_weak *w);

/* Set every group's mu, mun from hdiag (3 nnodes): the diagonal of the
 * energy's Hessian at the reference configuration.  Fails (naming the
 * group) when the diagonal there is not positive: the terms give no
 * stiffness to scale by. */
int lcem_weak_scale(lcem_weak *w, int64_t nnodes, const double *hdiag, lcem_error *err);

/* w->energy (J) = Pi_w(x); g (3 nnodes, or NULL) += dPi_w/dx; hval
 * (pat->nnz, or NULL) += the constant Hessian of Pi_w in pattern pat
 * (either discretisation's: upper CSC, rows sorted).  Requires scaled. */
int lcem_weak_eval(lcem_weak *w, const double *x, double *g, double *hval, const lcem_pattern *pat, lcem_error *err);

/* Position of entry (row r, column c), r <= c, in an upper CSC pattern with
 * sorted rows, or -1 if it is not there. */
int lcem_pattern_find(const lcem_pattern *p, int64_t r, int64_t c);

/* total[lcem_owner_slot(owner)] += the force (N) each weak group exerts on the sheet at x:
 * mu_e int (gamma - x) ds (the slope term exerts a moment, no force). */
void lcem_weak_reactions(const lcem_weak *w, const double *x, double total[LCEM_NREACTION][3]);

/* Put the strips onto the fitted curves (x_k = c_k + s_k x_master). */
void lcem_weak_project(const lcem_weak *w, double *x);

#endif
