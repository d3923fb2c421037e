/* core/fem/loop/loop_bc.c - positioned and clamped edges of a Loop net (see
 * loop_bc.h): roles of the control points, the least-squares fit of the
 * trace (and slope) on the prescribed edges, its profile Cholesky solve. */
#include "fem/loop/loop_bc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/grow.h"

/* roles of control points in the fit */
enum { R_FREE = 0, R_FIXED = 1, R_TIED = 2 };

static const double gl_x[8][8] = {
    {0.5},
    {0.2113248654051871, 0.7886751345948129},
    {0.1127016653792583, 0.5, 0.8872983346207417},
    {0.0694318442029737, 0.3300094782075719, 0.6699905217924281, 0.9305681557970263},
    {0.0469100770306680, 0.2307653449471585, 0.5, 0.7692346550528415, 0.9530899229693320},
    {0.0337652428984240, 0.1693953067668677, 0.3806904069584015, 0.6193095930415985, 0.8306046932331323,
     0.9662347571015760},
    {0.0254460438286208, 0.1292344072003028, 0.2970774243113014, 0.5, 0.7029225756886986, 0.8707655927996972,
     0.9745539561713792},
    {0.0198550717512319, 0.1016667612931866, 0.2372337950418355, 0.4082826787521751, 0.5917173212478249,
     0.7627662049581645, 0.8983332387068134, 0.9801449282487681}};
static const double gl_w[8][8] = {
    {1.0},
    {0.5, 0.5},
    {0.2777777777777778, 0.4444444444444444, 0.2777777777777778},
    {0.1739274225687269, 0.3260725774312731, 0.3260725774312731, 0.1739274225687269},
    {0.1184634425280945, 0.2393143352496832, 0.2844444444444444, 0.2393143352496832, 0.1184634425280945},
    {0.0856622461895852, 0.1803807865240693, 0.2339569672863455, 0.2339569672863455, 0.1803807865240693,
     0.0856622461895852},
    {0.0647424830844348, 0.1398526957446383, 0.1909150252525595, 0.2089795918367347, 0.1909150252525595,
     0.1398526957446383, 0.0647424830844348},
    {0.0506142681451881, 0.1111905172266872, 0.1568533229389436, 0.1813418916891810, 0.1813418916891810,
     0.1568533229389436, 0.1111905172266872, 0.0506142681451881}};

void lcem_loop_bc_free(lcem_loop_bc *bc)
{
    free(bc->kind), free(bc->master), free(bc->s), free(bc->c), free(bc->tag);
    memset(bc, 0, sizeof *bc);
}

void lcem_loop_bc_apply(const lcem_loop_bc *bc, double *x)
{
    for (int v = 0; v < bc->nv; v++) {
        if (bc->kind[v] == LCEM_LOOP_DOF_FIXED)
            for (int d = 0; d < 3; d++) x[3 * v + d] = bc->c[3 * v + d];
        else if (bc->kind[v] == LCEM_LOOP_DOF_DEPENDENT)
            for (int d = 0; d < 3; d++) x[3 * v + d] = bc->c[3 * v + d] + bc->s[v] * x[3 * bc->master[v] + d];
    }
}

/* ---- the edge: basis, reference geometry, slope weights ------------------------ */

typedef lcem_loop_edgept edgept;

int lcem_loop_bc_point(const lcem_loop_net *net, const double *Xref, int e, int i, double t, lcem_loop_edgept *q,
                       lcem_error *err)
{
    const lcem_loop_patch *p = &net->patch[e];
    const double xi[3][2] = {{t, 0}, {1 - t, t}, {0, 1 - t}}, dxi[3][2] = {{1, 0}, {-1, 1}, {0, -1}};
    double dN[LCEM_LOOP_MAXCTRL][2];
    int rc = lcem_loop_eval(p, xi[i][0], xi[i][1], q->N, dN, NULL, err);
    if (rc) return rc;
    q->K = p->nctrl;
    double A[2][3] = {{0}};
    memset(q->X, 0, sizeof q->X);
    for (int k = 0; k < q->K; k++)
        for (int c = 0; c < 3; c++) {
            double P = Xref[3 * p->ctrl[k] + c];
            q->X[c] += q->N[k] * P;
            A[0][c] += dN[k][0] * P;
            A[1][c] += dN[k][1] * P;
        }
    double n[3] = {A[0][1] * A[1][2] - A[0][2] * A[1][1], A[0][2] * A[1][0] - A[0][0] * A[1][2],
                   A[0][0] * A[1][1] - A[0][1] * A[1][0]};
    double J = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), tau[3];
    for (int c = 0; c < 3; c++) tau[c] = A[0][c] * dxi[i][0] + A[1][c] * dxi[i][1];
    q->speed = sqrt(tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]);
    if (!(J > 0) || !(q->speed > 0))
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop bc: reference degenerate on edge %d of element %d", i, e);
    for (int c = 0; c < 3; c++) n[c] /= J, tau[c] /= q->speed;
    /* the interior is on the left of the edge: nu = n x tau */
    q->nu[0] = n[1] * tau[2] - n[2] * tau[1];
    q->nu[1] = n[2] * tau[0] - n[0] * tau[2];
    q->nu[2] = n[0] * tau[1] - n[1] * tau[0];
    /* dx/dnu = x_,a (A^a . nu), A^a the dual basis */
    double g11 = 0, g12 = 0, g22 = 0, an[2] = {0, 0};
    for (int c = 0; c < 3; c++) {
        g11 += A[0][c] * A[0][c], g12 += A[0][c] * A[1][c], g22 += A[1][c] * A[1][c];
        an[0] += A[0][c] * q->nu[c], an[1] += A[1][c] * q->nu[c];
    }
    double det = g11 * g22 - g12 * g12, c1 = (g22 * an[0] - g12 * an[1]) / det, c2 = (g11 * an[1] - g12 * an[0]) / det;
    for (int k = 0; k < q->K; k++) q->Dn[k] = dN[k][0] * c1 + dN[k][1] * c2;
    return 0;
}

int lcem_loop_bc_trace(const lcem_loop_net *net, const double *Xref, const double *x, int e, int i, double t,
                       double X[3], double nu[3], double p[3], double dxdnu[3], lcem_error *err)
{
    if (e < 0 || e >= net->nelem || i < 0 || i > 2 || !(t >= 0 && t <= 1))
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop bc: no edge %d of element %d at t = %g", i, e, t);
    edgept q;
    int rc = lcem_loop_bc_point(net, Xref, e, i, t, &q, err);
    if (rc) return rc;
    const int *ctrl = net->patch[e].ctrl;
    for (int c = 0; c < 3; c++) {
        double v = 0, s = 0;
        for (int k = 0; k < q.K; k++) v += q.N[k] * x[3 * ctrl[k] + c], s += q.Dn[k] * x[3 * ctrl[k] + c];
        if (p) p[c] = v;
        if (dxdnu) dxdnu[c] = s;
        if (X) X[c] = q.X[c];
        if (nu) nu[c] = q.nu[c];
    }
    return 0;
}

/* ---- roles of the control points ------------------------------------------------------ */

typedef struct fit {
    const lcem_loop_net *net;
    const lcem_loop_bc_spec *spec;
    const double *Xref;
    int nv, n;            /* net vertices, unknowns */
    signed char *role;    /* R_* */
    int *partner;         /* tied ghost: its partner inside */
    int *unk;             /* unknown of a fixed vertex or of a tied ghost's d, -1 */
    int *tag;
    signed char *ekind;   /* 3 nelem: LCEM_LOOP_EDGE_* of element half-edges */
    int *etag;
    /* rows: samples of the trace (and slope) */
    int nrow, nent;
    long cap_start, cap_rhs, cap_w, cap_leak, cap_id, cap_val, cap_slope;
    int *rstart, *rid;    /* row r: unknowns rid[rstart[r] .. rstart[r+1]) */
    double *rval, *rrhs, *rw, *rleak;
    signed char *rslope;  /* 1 for a slope row */
    double *u0;           /* 3 n prior */
} fit;

static int edge_kind(fit *f, lcem_error *err)
{
    const lcem_loop_net *net = f->net;
    const lcem_loop_bc_spec *sp = f->spec;
    for (int h = 0; h < 3 * net->nelem; h++) f->ekind[h] = LCEM_LOOP_EDGE_FREE, f->etag[h] = -1;
    for (int k = 0; k < sp->ntags; k++) {
        if (sp->kind[k] != LCEM_LOOP_EDGE_POSITIONED && sp->kind[k] != LCEM_LOOP_EDGE_CLAMPED)
            return lcem_error_set(err, LCEM_ERR_INVALID, "loop bc: boundary tag %d has kind %d (1 positioned, 2 clamped)",
                                  sp->tags[k], sp->kind[k]);
        for (int j = 0; j < k; j++)
            if (sp->tags[j] == sp->tags[k])
                return lcem_error_set(err, LCEM_ERR_INVALID, "loop bc: boundary tag %d is prescribed twice", sp->tags[k]);
        int found = 0;
        for (int h = 0; h < 3 * net->nelem; h++)
            if (net->btag[h] == sp->tags[k]) f->ekind[h] = (signed char)sp->kind[k], f->etag[h] = sp->tags[k], found++;
        if (!found)
            return lcem_error_set(err, LCEM_ERR_INVALID, "loop bc: no boundary edge has tag %d", sp->tags[k]);
    }
    return 0;
}

static void fix(fit *f, int v, int tag)
{
    if (f->role[v] == R_FREE) f->role[v] = R_FIXED, f->tag[v] = tag;
}

/* a physical boundary vertex whose number of physical triangles is not 3:
 * its ghost layer is not the straight edge's */
static int irregular(const fit *f, int v)
{
    const lcem_loop_net *net = f->net;
    int tr[LCEM_TRIMESH_MAX_VALENCE + 1], n = lcem_trimesh_fan(net->mesh, v, NULL, tr, LCEM_TRIMESH_MAX_VALENCE + 1), k = 0;
    for (int j = 0; j < n; j++) k += tr[j] < net->nelem;
    return k != 3;
}

/* The neighbour of v in the extended mesh at reference position P (within
 * 1e-9 of the length scale len) whose role is `role`, or -1. */
static int neighbour_at(const fit *f, int v, const double P[2], double len, int role)
{
    int nb[LCEM_TRIMESH_MAX_VALENCE + 8];
    int n = lcem_trimesh_fan(f->net->mesh, v, nb, NULL, LCEM_TRIMESH_MAX_VALENCE + 8);
    for (int k = 0; k < n; k++) {
        const double *X = f->Xref + 3 * nb[k];
        if (f->role[nb[k]] == role && hypot(X[0] - P[0], X[1] - P[1]) <= 1e-9 * len) return nb[k];
    }
    return -1;
}

/* A corner of the three-direction lattice where a positioned edge (v, p)
 * meets a free edge at the irregular boundary vertex v: the structured
 * rectangle's rule (bc/constraints.c) instead of fixing v's neighbours -
 * the edge line continued one point beyond v (the ghost w at 2 v - p)
 * fixed, and each corner ghost g of v tied to its mirror v + w - g across
 * that continuation, which cancels their weights on the trace as the
 * edge ghosts' ties do (the curve stays independent of the free points,
 * the slope stays free).  Returns 1 if v is such a corner. */
static int lattice_corner(fit *f, int v, int p, int tag)
{
    const lcem_loop_net *net = f->net;
    const double *Xv = f->Xref + 3 * v, *Xp = f->Xref + 3 * p, len = hypot(Xv[0] - Xp[0], Xv[1] - Xp[1]);
    const double W[2] = {2 * Xv[0] - Xp[0], 2 * Xv[1] - Xp[1]};
    int w = neighbour_at(f, v, W, len, R_FREE);
    if (w < 0) w = neighbour_at(f, v, W, len, R_FIXED);
    if (w < net->nphys) return 0;
    int gs[8], ng = 0, cs[8];
    for (int i = 0; i < net->nghost; i++) {
        int g = net->nphys + i;
        if (net->gedge[i] != -1 - v || g == w) continue;
        const double *Xw = f->Xref + 3 * w, *Xg = f->Xref + 3 * g, P[2] = {Xv[0] + Xw[0] - Xg[0], Xv[1] + Xw[1] - Xg[1]};
        int c = neighbour_at(f, v, P, len, R_FREE);
        if (c < 0 || ng == 8) return 0;
        gs[ng] = g, cs[ng++] = c;
    }
    f->role[w] = R_FIXED, f->tag[w] = tag;
    for (int k = 0; k < ng; k++) f->role[gs[k]] = R_TIED, f->partner[gs[k]] = cs[k], f->tag[gs[k]] = tag;
    return 1;
}

/* The lattice corners (above) of the positioned edges: corner[v] = 1. */
static void lattice_corners(fit *f, signed char *corner)
{
    const lcem_loop_net *net = f->net;
    const lcem_trimesh *E = net->mesh;
    for (int h = 0; h < 3 * net->nelem; h++) {
        if (f->ekind[h] != LCEM_LOOP_EDGE_POSITIONED) continue;
        for (int end = 0; end < 2; end++) {
            int v = end ? lcem_trimesh_he_to(E, h) : E->tri[h], p = end ? E->tri[h] : lcem_trimesh_he_to(E, h);
            if (corner[v] || !irregular(f, v)) continue;
            /* the other boundary edge at v must be free */
            int other_free = 1;
            for (int q = 0; q < 3 * net->nelem; q++)
                if (q != h && net->btag[q] >= 0 && (E->tri[q] == v || lcem_trimesh_he_to(E, q) == v))
                    other_free &= f->ekind[q] == LCEM_LOOP_EDGE_FREE;
            if (other_free) corner[v] = (signed char)lattice_corner(f, v, p, f->etag[h]);
        }
    }
}

/* boundary vertices, ghosts and (clamped) the first ring */
static void roles(fit *f, signed char *corner)
{
    const lcem_loop_net *net = f->net;
    const lcem_trimesh *E = net->mesh;
    for (int v = 0; v < f->nv; v++) f->role[v] = R_FREE, f->partner[v] = -1, f->tag[v] = -1;
    for (int h = 0; h < 3 * net->nelem; h++)
        if (f->ekind[h]) fix(f, E->tri[h], f->etag[h]), fix(f, lcem_trimesh_he_to(E, h), f->etag[h]);
    for (int i = 0; i < net->nghost; i++) {
        int g = net->nphys + i, ge = net->gedge[i];
        if (ge >= 0 && f->ekind[ge] == LCEM_LOOP_EDGE_POSITIONED && f->role[g] == R_FREE) {
            f->role[g] = R_TIED, f->partner[g] = net->gterm[i][2], f->tag[g] = f->etag[ge];
        } else if (ge >= 0 && f->ekind[ge] == LCEM_LOOP_EDGE_CLAMPED) {
            fix(f, g, f->etag[ge]);
        } else if (ge < 0 && f->role[-1 - ge] == R_FIXED) {
            fix(f, g, f->tag[-1 - ge]);
        }
    }
    /* clamped edges, and positioned ones at vertices whose ghost layer is not
     * the straight edge's (unless ties_only): the physical neighbours of
     * their vertices, and there the edge ghosts too */
    int nb[LCEM_TRIMESH_MAX_VALENCE + 1];
    if (!f->spec->ties_only) lattice_corners(f, corner);
    if (!f->spec->ties_only)
        for (int i = 0; i < net->nghost; i++) {
            int g = net->nphys + i, ge = net->gedge[i], a = ge < 0 ? 0 : E->tri[ge], b = ge < 0 ? 0 : lcem_trimesh_he_to(E, ge);
            if (ge < 0 || f->role[g] != R_TIED) continue;
            if ((irregular(f, a) && !corner[a]) || (irregular(f, b) && !corner[b])) f->role[g] = R_FIXED;
        }
    for (int h = 0; h < 3 * net->nelem; h++) {
        int strict = f->ekind[h] == LCEM_LOOP_EDGE_POSITIONED && !f->spec->ties_only;
        if (f->ekind[h] == LCEM_LOOP_EDGE_FREE || (!strict && f->ekind[h] != LCEM_LOOP_EDGE_CLAMPED)) continue;
        for (int end = 0; end < 2; end++) {
            int v = end ? lcem_trimesh_he_to(E, h) : E->tri[h];
            if (f->ekind[h] == LCEM_LOOP_EDGE_POSITIONED && (!irregular(f, v) || corner[v])) continue;
            int n = lcem_trimesh_fan(E, v, nb, NULL, LCEM_TRIMESH_MAX_VALENCE + 1);
            for (int k = 0; k < n; k++)
                if (nb[k] < net->nphys && f->role[nb[k]] == R_FREE) f->role[nb[k]] = R_FIXED, f->tag[nb[k]] = f->etag[h];
        }
    }
}

/* unknowns in the order the prescribed edges meet them (edge ghosts are
 * stored in boundary-loop order), so that the normal matrix is banded
 * apart from each loop's closure */
static void number(fit *f)
{
    const lcem_loop_net *net = f->net;
    for (int v = 0; v < f->nv; v++) f->unk[v] = -1;
    f->n = 0;
    for (int i = 0; i < net->nghost; i++) {
        int ge = net->gedge[i];
        if (ge < 0 || !f->ekind[ge]) continue;
        const lcem_loop_patch *p = &net->patch[ge / 3];
        for (int k = 0; k < p->nctrl; k++) {
            int v = p->ctrl[k];
            if (f->role[v] != R_FREE && f->unk[v] < 0) f->unk[v] = f->n++;
        }
    }
}

/* ---- rows: one per sample of the trace or the slope ------------------------------------- */

/* Add the row sum_k B[k] x_{ctrl_k} = target (weight w) in the unknowns;
 * free points go to the right-hand side with their current values. */
static int add_row(fit *f, const int *ctrl, int K, const double *B, const double target[3], double w, int slope,
                   double lscale, const double *x)
{
    int ids[2 * LCEM_LOOP_MAXCTRL], n = 0;
    double vals[2 * LCEM_LOOP_MAXCTRL], rhs[3] = {target[0], target[1], target[2]};
    int fv[2 * LCEM_LOOP_MAXCTRL], nf = 0;
    double fw[2 * LCEM_LOOP_MAXCTRL];
    for (int k = 0; k < K; k++) {
        int v = ctrl[k];
        /* (vertex, weight) pairs after the tie x_g = 2 d_g - x_c */
        int pv[2] = {v, -1}, np = 1, pu[2];
        double pw[2] = {B[k], 0};
        pu[0] = f->unk[v];
        if (f->role[v] == R_TIED) {
            pw[0] = 2 * B[k];
            pv[1] = f->partner[v], pw[1] = -B[k], pu[1] = f->unk[pv[1]], np = 2;
        }
        for (int j = 0; j < np; j++) {
            if (pu[j] >= 0) {
                int q = 0;
                while (q < n && ids[q] != pu[j]) q++;
                if (q == n) ids[n] = pu[j], vals[n++] = 0;
                vals[q] += pw[j];
            } else {
                int q = 0;
                while (q < nf && fv[q] != pv[j]) q++;
                if (q == nf) fv[nf] = pv[j], fw[nf++] = 0;
                fw[q] += pw[j];
            }
        }
    }
    double leak = 0;
    for (int q = 0; q < nf; q++) {
        leak += fabs(fw[q]);
        for (int d = 0; d < 3; d++) rhs[d] -= fw[q] * x[3 * fv[q] + d];
    }
    if (lcem_loop_grow((void **)&f->rstart, &f->cap_start, f->nrow + 2, sizeof(int)) ||
        lcem_loop_grow((void **)&f->rrhs, &f->cap_rhs, 3 * (f->nrow + 1), sizeof(double)) ||
        lcem_loop_grow((void **)&f->rw, &f->cap_w, f->nrow + 1, sizeof(double)) ||
        lcem_loop_grow((void **)&f->rleak, &f->cap_leak, f->nrow + 1, sizeof(double)) ||
        lcem_loop_grow((void **)&f->rid, &f->cap_id, f->nent + n, sizeof(int)) ||
        lcem_loop_grow((void **)&f->rval, &f->cap_val, f->nent + n, sizeof(double)) ||
        lcem_loop_grow((void **)&f->rslope, &f->cap_slope, f->nrow + 1, 1))
        return -1;
    if (f->nrow == 0) f->rstart[0] = 0;
    memcpy(f->rid + f->nent, ids, sizeof(int) * (size_t)n);
    memcpy(f->rval + f->nent, vals, sizeof(double) * (size_t)n);
    f->nent += n;
    f->rstart[f->nrow + 1] = f->nent;
    memcpy(f->rrhs + 3 * f->nrow, rhs, sizeof rhs);
    f->rw[f->nrow] = w;
    f->rleak[f->nrow] = leak * lscale;
    f->rslope[f->nrow] = (signed char)slope;
    f->nrow++;
    return 0;
}

static int sample_edges(fit *f, const double *Xref, const double *x, lcem_error *err)
{
    const lcem_loop_net *net = f->net;
    int ns = f->spec->nsamples ? f->spec->nsamples : 6;
    if (ns < 1 || ns > 8) return lcem_error_set(err, LCEM_ERR_INVALID, "loop bc: nsamples = %d outside 1..8", ns);
    for (int i = 0; i < net->nghost; i++) {
        int h = net->gedge[i];
        if (h < 0 || !f->ekind[h]) continue;
        int e = h / 3, li = h % 3, clamped = f->ekind[h] == LCEM_LOOP_EDGE_CLAMPED;
        edgept q[8];
        double len = 0;
        for (int j = 0; j < ns; j++) {
            int rc = lcem_loop_bc_point(net, Xref, e, li, gl_x[ns - 1][j], &q[j], err);
            if (rc) return rc;
            len += gl_w[ns - 1][j] * q[j].speed;
        }
        for (int j = 0; j < ns; j++) {
            double target[3], slope[3];
            int rc = f->spec->target(f->spec->ud, f->etag[h], q[j].X, q[j].nu, target, slope, err);
            if (rc) {
                lcem_error_prefix(err, "loop bc: boundary tag %d: ", f->etag[h]);
                return rc;
            }
            double w = gl_w[ns - 1][j] * q[j].speed;
            /* slope rows: weight h^2 and leakage h |weights|, so both are lengths like the trace's */
            if (add_row(f, net->patch[e].ctrl, q[j].K, q[j].N, target, w, 0, 1.0, x) ||
                (clamped && add_row(f, net->patch[e].ctrl, q[j].K, q[j].Dn, slope, w * len * len, 1, len, x)))
                return lcem_error_set(err, LCEM_ERR_NOMEM, "loop bc: out of memory");
        }
    }
    return 0;
}

/* ---- the least-squares solve: profile Cholesky of the normal equations --------------------- */

typedef struct profile {
    int n;
    int *first;      /* first column of row i */
    int64_t *start;  /* row i's entries at start[i] .. (columns first[i] .. i) */
    double *a;
} profile;

static double *at(profile *P, int i, int j) { return P->a + P->start[i] + (j - P->first[i]); }

static int profile_build(const fit *f, profile *P)
{
    P->n = f->n;
    P->first = malloc(sizeof(int) * (size_t)(f->n ? f->n : 1));
    P->start = malloc(sizeof(int64_t) * ((size_t)f->n + 1));
    if (!P->first || !P->start) return -1;
    for (int i = 0; i < f->n; i++) P->first[i] = i;
    for (int r = 0; r < f->nrow; r++) {
        int lo = f->n;
        for (int k = f->rstart[r]; k < f->rstart[r + 1]; k++) lo = f->rid[k] < lo ? f->rid[k] : lo;
        for (int k = f->rstart[r]; k < f->rstart[r + 1]; k++)
            if (P->first[f->rid[k]] > lo) P->first[f->rid[k]] = lo;
    }
    P->start[0] = 0;
    for (int i = 0; i < f->n; i++) P->start[i + 1] = P->start[i] + (i - P->first[i] + 1);
    P->a = calloc((size_t)P->start[f->n] + 1, sizeof(double));
    if (!P->a) return -1;
    for (int r = 0; r < f->nrow; r++)
        for (int k = f->rstart[r]; k < f->rstart[r + 1]; k++)
            for (int l = f->rstart[r]; l < f->rstart[r + 1]; l++) {
                int i = f->rid[k], j = f->rid[l];
                if (j <= i) *at(P, i, j) += f->rw[r] * f->rval[k] * f->rval[l];
            }
    return 0;
}

/* in place: L L^T within the profile; -1 if not positive definite */
static int profile_factor(profile *P)
{
    for (int i = 0; i < P->n; i++)
        for (int j = P->first[i]; j <= i; j++) {
            int k0 = P->first[i] > P->first[j] ? P->first[i] : P->first[j];
            double s = *at(P, i, j);
            for (int k = k0; k < j; k++) s -= *at(P, i, k) * *at(P, j, k);
            if (j < i) {
                *at(P, i, j) = s / *at(P, j, j);
            } else {
                if (!(s > 0)) return -1;
                *at(P, i, i) = sqrt(s);
            }
        }
    return 0;
}

static void profile_solve(profile *P, double *b) /* b: n x 3, overwritten by the solution */
{
    for (int i = 0; i < P->n; i++)
        for (int d = 0; d < 3; d++) {
            double s = b[3 * i + d];
            for (int k = P->first[i]; k < i; k++) s -= *at(P, i, k) * b[3 * k + d];
            b[3 * i + d] = s / *at(P, i, i);
        }
    for (int i = P->n - 1; i >= 0; i--)
        for (int d = 0; d < 3; d++) {
            b[3 * i + d] /= *at(P, i, i);
            for (int k = P->first[i]; k < i; k++) b[3 * k + d] -= *at(P, i, k) * b[3 * i + d];
        }
}

/* r = A^T W (rhs - A u) */
static void normal_residual(const fit *f, const double *u, double *r)
{
    memset(r, 0, sizeof(double) * 3 * (size_t)f->n);
    for (int q = 0; q < f->nrow; q++) {
        double res[3];
        for (int d = 0; d < 3; d++) res[d] = f->rrhs[3 * q + d];
        for (int k = f->rstart[q]; k < f->rstart[q + 1]; k++)
            for (int d = 0; d < 3; d++) res[d] -= f->rval[k] * u[3 * f->rid[k] + d];
        for (int k = f->rstart[q]; k < f->rstart[q + 1]; k++)
            for (int d = 0; d < 3; d++) r[3 * f->rid[k] + d] += f->rw[q] * f->rval[k] * res[d];
    }
}

/* Tikhonov towards the prior (shift 1e-10 of the largest diagonal), then
 * iterated Tikhonov steps until a step moves no unknown by more than 1e-15
 * of the largest (at most 200 steps). */
static int solve(fit *f, double *u, lcem_error *err)
{
    profile P = {0};
    int rc = 0;
    double *r = malloc(sizeof(double) * 3 * (size_t)(f->n ? f->n : 1));
    if (!r || profile_build(f, &P)) {
        rc = lcem_error_set(err, LCEM_ERR_NOMEM, "loop bc: out of memory for %d unknowns", f->n);
        goto done;
    }
    double dmax = 0;
    for (int i = 0; i < f->n; i++) dmax = fmax(dmax, *at(&P, i, i));
    for (int i = 0; i < f->n; i++) *at(&P, i, i) += 1e-10 * dmax;
    if (profile_factor(&P)) {
        rc = lcem_error_set(err, LCEM_ERR_NUMERIC, "loop bc: the fit's normal equations are not positive definite");
        goto done;
    }
    memcpy(u, f->u0, sizeof(double) * 3 * (size_t)f->n);
    /* stop on the size of the step, not on the normal residual: a direction
     * of eigenvalue near the shift has a tiny residual long before it has
     * converged */
    for (int it = 0; it < 200; it++) {
        normal_residual(f, u, r);
        profile_solve(&P, r);
        double du = 0, un = 0;
        for (int i = 0; i < 3 * f->n; i++) {
            u[i] += r[i];
            du = fmax(du, fabs(r[i]));
            un = fmax(un, fabs(u[i]));
        }
        if (du <= 1e-15 * un) break;
    }
done:
    free(r);
    free(P.first), free(P.start), free(P.a);
    return rc;
}

/* ---- the driver ----------------------------------------------------------------------------- */

static void output(fit *f, const double *u, const double *x, lcem_loop_bc *bc)
{
    for (int v = 0; v < f->nv; v++) {
        bc->kind[v] = LCEM_LOOP_DOF_FREE, bc->master[v] = -1, bc->s[v] = 0, bc->tag[v] = f->tag[v];
        for (int d = 0; d < 3; d++) bc->c[3 * v + d] = 0;
        if (f->role[v] == R_FIXED) {
            bc->kind[v] = LCEM_LOOP_DOF_FIXED;
            for (int d = 0; d < 3; d++) bc->c[3 * v + d] = f->unk[v] >= 0 ? u[3 * f->unk[v] + d] : x[3 * v + d];
        } else if (f->role[v] == R_TIED) {
            int m = f->partner[v];
            const double *dg = u + 3 * f->unk[v];
            if (f->role[m] == R_FIXED) {
                bc->kind[v] = LCEM_LOOP_DOF_FIXED;
                for (int d = 0; d < 3; d++) bc->c[3 * v + d] = 2 * dg[d] - u[3 * f->unk[m] + d];
            } else {
                bc->kind[v] = LCEM_LOOP_DOF_DEPENDENT, bc->master[v] = m, bc->s[v] = -1;
                for (int d = 0; d < 3; d++) bc->c[3 * v + d] = 2 * dg[d];
            }
        }
    }
    double ss = 0, ws = 0;
    bc->leakage = 0;
    for (int q = 0; q < f->nrow; q++) {
        bc->leakage = fmax(bc->leakage, f->rleak[q]);
        if (f->rslope[q]) continue;
        for (int d = 0; d < 3; d++) {
            double r = f->rrhs[3 * q + d];
            for (int k = f->rstart[q]; k < f->rstart[q + 1]; k++) r -= f->rval[k] * u[3 * f->rid[k] + d];
            ss += f->rw[q] * r * r;
        }
        ws += f->rw[q];
    }
    bc->residual = ws > 0 ? sqrt(ss / ws) : 0;
    bc->nunknowns = f->n;
}

static void free_fit(fit *f)
{
    free(f->role), free(f->partner), free(f->unk), free(f->tag), free(f->ekind), free(f->etag);
    free(f->rstart), free(f->rid), free(f->rval), free(f->rrhs), free(f->rw), free(f->rleak), free(f->rslope);
    free(f->u0);
}

/* The prior of the fit from the prescription, taken as a map of the
 * reference (evaluated at the reference position of every fixed point, at
 * both ends of a tie for its d): the trace does not see every combination
 * of the unknowns (the Tikhonov shift keeps those at the prior), so a prior
 * from the current configuration would make the constraints depend on the
 * starting point; from the map they do not, and an affine prescription is
 * reproduced exactly (loop.h: Loop reproduces affine maps). */
static int prescribed_prior(fit *f, const double *Xref, lcem_error *err)
{
    for (int v = 0; v < f->nv; v++) {
        if (f->unk[v] < 0 || f->tag[v] < 0) continue;
        const int np = f->role[v] == R_TIED ? 2 : 1, pts[2] = {v, f->partner[v]};
        double *u0 = f->u0 + 3 * f->unk[v];
        for (int d = 0; d < 3; d++) u0[d] = 0;
        for (int k = 0; k < np; k++) {
            double nu[3] = {0, 0, 0}, slope[3], p[3];
            int rc = f->spec->target(f->spec->ud, f->tag[v], Xref + 3 * pts[k], nu, p, slope, err);
            if (rc) {
                lcem_error_prefix(err, "loop bc: boundary tag %d: ", f->tag[v]);
                return rc;
            }
            for (int d = 0; d < 3; d++) u0[d] += p[d] / np;
        }
    }
    return 0;
}

int lcem_loop_bc_build(const lcem_loop_net *net, const double *Xref, const double *x, const lcem_loop_bc_spec *spec,
                       lcem_loop_bc *bc, lcem_error *err)
{
    memset(bc, 0, sizeof *bc);
    if (!spec || (spec->ntags > 0 && (!spec->tags || !spec->kind || !spec->target)))
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop bc: incomplete specification");
    fit f = {.net = net, .spec = spec, .Xref = Xref, .nv = net->nphys + net->nghost};
    f.role = malloc((size_t)f.nv);
    f.partner = malloc(sizeof(int) * (size_t)f.nv);
    f.unk = malloc(sizeof(int) * (size_t)f.nv);
    f.tag = malloc(sizeof(int) * (size_t)f.nv);
    f.ekind = malloc(3 * (size_t)net->nelem);
    f.etag = malloc(sizeof(int) * 3 * (size_t)net->nelem);
    bc->nv = f.nv;
    bc->kind = malloc((size_t)f.nv);
    bc->master = malloc(sizeof(int) * (size_t)f.nv);
    bc->s = malloc(sizeof(double) * (size_t)f.nv);
    bc->c = malloc(sizeof(double) * 3 * (size_t)f.nv);
    bc->tag = malloc(sizeof(int) * (size_t)f.nv);
    int rc = 0;
    double *u = NULL;
    if (!f.role || !f.partner || !f.unk || !f.tag || !f.ekind || !f.etag || !bc->kind || !bc->master || !bc->s ||
        !bc->c || !bc->tag) {
        rc = lcem_error_set(err, LCEM_ERR_NOMEM, "loop bc: out of memory");
        goto done;
    }
    rc = edge_kind(&f, err);
    signed char *corner = rc ? NULL : calloc((size_t)f.nv, 1);
    if (!rc && !corner) rc = lcem_error_set(err, LCEM_ERR_NOMEM, "loop bc: out of memory");
    if (rc) goto done;
    roles(&f, corner);
    free(corner);
    number(&f);
    f.u0 = malloc(sizeof(double) * 3 * (size_t)(f.n ? f.n : 1));
    u = malloc(sizeof(double) * 3 * (size_t)(f.n ? f.n : 1));
    if (!f.u0 || !u) {
        rc = lcem_error_set(err, LCEM_ERR_NOMEM, "loop bc: out of memory");
        goto done;
    }
    for (int v = 0; v < f.nv; v++) {
        if (f.unk[v] < 0) continue;
        for (int d = 0; d < 3; d++)
            f.u0[3 * f.unk[v] + d] =
                f.role[v] == R_TIED ? 0.5 * (x[3 * v + d] + x[3 * f.partner[v] + d]) : x[3 * v + d];
    }
    rc = prescribed_prior(&f, Xref, err);
    if (!rc) rc = sample_edges(&f, Xref, x, err);
    if (!rc && f.n) rc = solve(&f, u, err);
    if (!rc) output(&f, u, x, bc);
done:
    free(u);
    free_fit(&f);
    if (rc) lcem_loop_bc_free(bc);
    return rc;
}
