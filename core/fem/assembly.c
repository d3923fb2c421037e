/* core/fem/assembly.c - one pass over the elements for energy, gradient and
 * Hessian (see assembly.h).  The chain rule from the kernels' inputs to the
 * control points lives here and only here. */
#include "fem/assembly.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "fem/dense.h"
#include "lcem/solver.h"
#include "lcem/tensor2.h"

#define MAXQ 64 /* points per batch: an element with more is done in batches */
#define MAXK LCEM_LOOP_MAXCTRL /* control points of an element: 12 on the box spline */
#define MAXIN 24 /* every differentiated input at once */
#define NBLK (LCEM_NBLOCK + LCEM_NBLOCK2)
#define NP LCEM_NPRIMAL /* primal scalars per point, at most */

enum { B_POS = 0, B_F1 = 1, B_F2 = 2, B_LAP = 3, B_X11 = 4, B_X12 = 5, B_X22 = 6 };

/* The primal blocks of x_ab: only evaluated when a term declares D2X. */
#define D2X_BLOCKS ((1 << B_X11) | (1 << B_X12) | (1 << B_X22))

typedef struct work {
    double xe[3 * MAXK];
    double P[MAXQ][NP];
    double dP[MAXQ][NP];
    double dPP[MAXQ][NP * NP]; /* row stride job.np */
    double Wc[MAXQ][12 * NBLK]; /* W and W2 side by side, when D2X is active */
    double u[MAXQ * MAXIN], dw[MAXQ * MAXIN], d2w[MAXQ * MAXIN * MAXIN], w[MAXQ];
    double X[MAXQ * 2], eig[MAXQ * 4], F[MAXQ * 6], nrm[MAXQ * 3];
    double G[MAXIN * NP], T[MAXIN * NP];
    double ge[3 * MAXK], He[9 * MAXK * MAXK]; /* He: row stride 3 K */
    double Tq[MAXK][NP][3];
    int8_t up[MAXK * MAXK];
    double S[MAXQ][NBLK * NBLK], Ke[144]; /* scalar reference: per point, per element */
    double psd[3 * NP * NP + NP], sub[NP * NP];
    lcem_error err;
} work;

typedef struct job {
    const lcem_assembler *a;
    const double *x;
    lcem_asm_out *out;
    int nstrips, phase;   /* strips, or the clusters of an unstructured mesh */
    atomic_int next;
    atomic_int failed;
    atomic_int inadmissible;
    double *strip_energy; /* nstrips x nterms */
    int blocks;           /* bitmask of active primal blocks */
    int np;               /* primal scalars in use: 12, or 21 with D2X */
    unsigned inputs;
    work *wk;             /* one per thread */
    int rc;
    lcem_error err;
    pthread_mutex_t lock;
    int64_t bad_element;
} job;

unsigned lcem_assembly_inputs(const lcem_assembler *a)
{
    unsigned in = 0;
    for (int t = 0; t < a->nterms; t++)
        if (a->terms[t]->enabled) in |= a->terms[t]->ops->inputs;
    return in;
}

int64_t lcem_assembly_points(const lcem_assembler *a)
{
    return a->patches ? a->patches->tab->npoints : a->mesh->nelem * a->tab->nq;
}

static inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void lcem_assembly_pack(unsigned in, const double *P, double *u, double *eig)
{
    int off = 0;
    if (in & LCEM_IN_POS) {
        memcpy(u + off, P, 3 * sizeof(double));
        off += 3;
    }
    if (in & LCEM_IN_GRAD) {
        memcpy(u + off, P + 3, 6 * sizeof(double));
        off += 6;
    }
    if (in & LCEM_IN_CBAR) {
        u[off] = dot3(P + 3, P + 3);
        u[off + 1] = dot3(P + 6, P + 6);
        u[off + 2] = dot3(P + 3, P + 6);
        if (in & LCEM_IN_EIG) lcem_sym2_eig(u + off, &eig[0], &eig[1], eig + 2);
        off += 3;
    }
    if (in & LCEM_IN_LAPX) {
        memcpy(u + off, P + 9, 3 * sizeof(double));
        off += 3;
    }
    if (in & LCEM_IN_D2X) memcpy(u + off, P + 12, 9 * sizeof(double));
}

/* Chain rule for one term at one point: add s * (G^T dw) to dP and
 * s * (G^T d2w G + sum_c dw_c d2C_c/dP2) to dPP (row stride np). */
static void chain(work *wk, int q, unsigned inputs, int nin, const double *dw, const double *d2w, double s,
                  int want_hess, int np)
{
    const double *P = wk->P[q];
    double *dP = wk->dP[q];
    int off = 0, oc = -1;
    if (inputs & LCEM_IN_POS) {
        for (int c = 0; c < 3; c++) dP[c] += s * dw[off + c];
        off += 3;
    }
    if (inputs & LCEM_IN_GRAD) {
        for (int c = 0; c < 6; c++) dP[3 + c] += s * dw[off + c];
        off += 6;
    }
    if (inputs & LCEM_IN_CBAR) {
        oc = off;
        double w11 = s * dw[off], w22 = s * dw[off + 1], w12 = s * dw[off + 2];
        for (int c = 0; c < 3; c++) {
            dP[3 + c] += 2 * w11 * P[3 + c] + w12 * P[6 + c];
            dP[6 + c] += 2 * w22 * P[6 + c] + w12 * P[3 + c];
        }
        off += 3;
    }
    if (inputs & LCEM_IN_LAPX) {
        for (int c = 0; c < 3; c++) dP[9 + c] += s * dw[off + c];
        off += 3;
    }
    if (inputs & LCEM_IN_D2X) { /* x_11, x_12, x_22 are primal blocks 4-6 */
        for (int c = 0; c < 9; c++) dP[12 + c] += s * dw[off + c];
        off += 9;
    }
    if (!want_hess) return;

    /* G = du/dP, nin x np */
    double *G = wk->G;
    memset(G, 0, sizeof(double) * (size_t)nin * np);
    off = 0;
    if (inputs & LCEM_IN_POS) {
        for (int c = 0; c < 3; c++) G[(off + c) * np + c] = 1;
        off += 3;
    }
    if (inputs & LCEM_IN_GRAD) {
        for (int c = 0; c < 6; c++) G[(off + c) * np + 3 + c] = 1;
        off += 6;
    }
    if (inputs & LCEM_IN_CBAR) {
        for (int c = 0; c < 3; c++) {
            G[off * np + 3 + c] = 2 * P[3 + c];       /* C11 = f1.f1 */
            G[(off + 1) * np + 6 + c] = 2 * P[6 + c]; /* C22 = f2.f2 */
            G[(off + 2) * np + 3 + c] = P[6 + c];     /* C12 = f1.f2 */
            G[(off + 2) * np + 6 + c] = P[3 + c];
        }
        off += 3;
    }
    if (inputs & LCEM_IN_LAPX) {
        for (int c = 0; c < 3; c++) G[(off + c) * np + 9 + c] = 1;
        off += 3;
    }
    if (inputs & LCEM_IN_D2X) {
        for (int c = 0; c < 9; c++) G[(off + c) * np + 12 + c] = 1;
        off += 9;
    }
    /* T = d2w G, then dPP += s G^T T (only the columns G touches) */
    double *T = wk->T;
    for (int i = 0; i < nin; i++)
        for (int p = 0; p < np; p++) {
            double v = 0;
            for (int k = 0; k < nin; k++) v += d2w[i * nin + k] * G[k * np + p];
            T[i * np + p] = v;
        }
    double *dPP = wk->dPP[q];
    for (int p = 0; p < np; p++)
        for (int r = 0; r < np; r++) {
            double v = 0;
            for (int i = 0; i < nin; i++) v += G[i * np + p] * T[i * np + r];
            dPP[p * np + r] += s * v;
        }
    if (oc >= 0) { /* second derivatives of Cbar with respect to f1, f2 */
        double w11 = s * dw[oc], w22 = s * dw[oc + 1], w12 = s * dw[oc + 2];
        for (int c = 0; c < 3; c++) {
            dPP[(3 + c) * np + 3 + c] += 2 * w11;
            dPP[(6 + c) * np + 6 + c] += 2 * w22;
            dPP[(3 + c) * np + 6 + c] += w12;
            dPP[(6 + c) * np + 3 + c] += w12;
        }
    }
}

/* One element during assembly: where it is and what its tables are. */
typedef struct elem {
    int64_t e;
    int K;                     /* control points: 12 on the structured mesh */
    int64_t nodes[MAXK];
    int ci, cj, o;
    const double *W, *dA, *Xr; /* its class's weights, area elements, points */
    const double *Wb;          /* the block weights read below: W, or wk->Wc with D2X */
    int ws;                    /* their stride per control point: 4, or 7 with D2X */
    int act[NP], na;           /* the active primal components */
    int nq;                    /* its points */
    int64_t fq;                /* global index of its first point (fields, tables) */
    int q0, nb;                /* the batch of points in the work arrays: q0 .. q0 + nb - 1 */
    const int8_t *up;          /* up[K k + l]: 1 if control point k's index < l's */
} elem;

/* With D2X, W (4 blocks) and W2 (3 blocks) of the element's points side by
 * side, so that every loop below reads block b of control point k as
 * Wq[ws k + b] whatever the inputs. */
static void combine_weights(const lcem_tables *tab, int64_t cls, work *wk, elem *el)
{
    const int nq = tab->nq;
    const double *W2 = tab->W2 + (size_t)cls * nq * 12 * LCEM_NBLOCK2;
    for (int q = 0; q < nq; q++)
        for (int k = 0; k < 12; k++) {
            double *d = wk->Wc[q] + NBLK * k;
            memcpy(d, el->W + ((size_t)q * 12 + k) * LCEM_NBLOCK, LCEM_NBLOCK * sizeof(double));
            memcpy(d + LCEM_NBLOCK, W2 + ((size_t)q * 12 + k) * LCEM_NBLOCK2, LCEM_NBLOCK2 * sizeof(double));
        }
    el->Wb = wk->Wc[0];
    el->ws = NBLK;
}

/* Where element e is: its control points (gathered), weights, points. */
static void locate(const job *jb, work *wk, elem *el)
{
    const lcem_assembler *a = jb->a;
    const lcem_loop_patches *pt = a->patches;
    if (pt) {
        const lcem_loop_tables *t = pt->tab;
        const int *ctrl = t->ctrl + t->coff[el->e];
        el->K = (int)(t->coff[el->e + 1] - t->coff[el->e]);
        el->nq = (int)(t->qoff[el->e + 1] - t->qoff[el->e]);
        el->fq = t->qoff[el->e];
        for (int k = 0; k < el->K; k++) el->nodes[k] = ctrl[k];
        el->W = t->W + t->woff[el->e];
        el->dA = t->dA + el->fq;
        el->Xr = t->X + 2 * el->fq;
        for (int k = 0; k < el->K; k++)
            for (int l = 0; l < el->K; l++) wk->up[el->K * k + l] = ctrl[k] < ctrl[l];
        el->up = wk->up;
    } else {
        const lcem_mesh *m = a->mesh;
        const lcem_tables *tab = a->tab;
        const int nq = tab->nq;
        lcem_mesh_element(m, el->e, &el->ci, &el->cj, &el->o);
        lcem_mesh_patch(m, el->e, el->nodes);
        el->K = 12;
        el->nq = nq;
        el->fq = el->e * nq;
        const int64_t cls = lcem_tables_class(tab, el->e);
        el->W = tab->W + (size_t)cls * nq * 12 * LCEM_NBLOCK;
        el->dA = tab->dA + (size_t)cls * nq;
        el->Xr = tab->X + (size_t)cls * nq * 2;
        el->up = a->pat ? &a->pat->lower[el->o][0][0] : NULL;
    }
    el->Wb = el->W;
    el->ws = LCEM_NBLOCK;
    if (jb->blocks & D2X_BLOCKS) combine_weights(a->tab, lcem_tables_class(a->tab, el->e), wk, el);
    for (int k = 0; k < el->K; k++)
        for (int c = 0; c < 3; c++) wk->xe[3 * k + c] = jb->x[3 * el->nodes[k] + c];
}

/* Evaluate the active primal blocks, the reference points, F and the
 * normal at the batch's points. */
static void gather(const job *jb, work *wk, const elem *el)
{
    const lcem_mesh *m = jb->a->mesh;
    const int blocks = jb->blocks, K = el->K;
    const int ws = el->ws;
    for (int i = 0; i < el->nb; i++) {
        const int q = el->q0 + i;
        const double *Wq = el->Wb + (size_t)q * K * ws;
        double *P = wk->P[i];
        memset(P, 0, sizeof(double) * NP);
        for (int b = 0; b < NBLK; b++) {
            if (!(blocks >> b & 1)) continue;
            double v0 = 0, v1 = 0, v2 = 0;
            for (int k = 0; k < K; k++) {
                double wkb = Wq[ws * k + b];
                v0 += wkb * wk->xe[3 * k];
                v1 += wkb * wk->xe[3 * k + 1];
                v2 += wkb * wk->xe[3 * k + 2];
            }
            P[3 * b] = v0;
            P[3 * b + 1] = v1;
            P[3 * b + 2] = v2;
        }
        if (jb->a->patches) {
            wk->X[2 * i] = el->Xr[2 * q];
            wk->X[2 * i + 1] = el->Xr[2 * q + 1];
        } else {
            wk->X[2 * i] = el->ci * m->h1 + el->Xr[2 * q];
            wk->X[2 * i + 1] = el->cj * m->h2 + el->Xr[2 * q + 1];
        }
        if (blocks & (1 << B_F1)) {
            memcpy(wk->F + 6 * i, P + 3, 6 * sizeof(double));
            double *n = wk->nrm + 3 * i;
            n[0] = P[4] * P[8] - P[5] * P[7];
            n[1] = P[5] * P[6] - P[3] * P[8];
            n[2] = P[3] * P[7] - P[4] * P[6];
            double l = sqrt(dot3(n, n));
            if (l > 0)
                for (int c = 0; c < 3; c++) n[c] /= l;
        }
        if (jb->out->grad) memset(wk->dP[i], 0, sizeof(double) * NP);
        if (jb->out->hval || jb->out->kval) memset(wk->dPP[i], 0, sizeof(double) * (size_t)(jb->np * jb->np));
    }
}

/* Every enabled term's kernel on the batch's points: energies added to
 * eterm, derivatives chained into dP / dPP.  0, 1 if inadmissible, or a
 * negative error. */
static int eval_terms(const job *jb, work *wk, const elem *el, double *eterm)
{
    const lcem_assembler *a = jb->a;
    const int nq = el->nb;
    const int blocks = jb->blocks;
    const int want_grad = jb->out->grad != NULL, want_hess = jb->out->hval || jb->out->kval;
    for (int t = 0; t < a->nterms; t++) {
        const lcem_term *term = a->terms[t];
        if (!term->enabled) continue;
        const unsigned in = term->ops->inputs;
        const int nin = term->nin;
        for (int q = 0; q < nq; q++) lcem_assembly_pack(in, wk->P[q], wk->u + (size_t)q * nin, wk->eig + 4 * q);
        lcem_qp_data d = {
            .n = (size_t)nq,
            .nin = nin,
            .u = wk->u,
            .X = wk->X,
            .nfield = term->nfield,
            .field = term->field ? term->field + (size_t)(el->fq + el->q0) * term->nfield : NULL,
            .eig = (in & LCEM_IN_EIG) ? wk->eig : NULL,
            .F = (blocks & (1 << B_F1)) ? wk->F : NULL,
            .normal = (blocks & (1 << B_F1)) ? wk->nrm : NULL,
        };
        lcem_qp_out out = {.w = wk->w, .dw = want_grad ? wk->dw : NULL, .d2w = want_hess ? wk->d2w : NULL};
        int rc = term->ops->eval(term->state, &d, &out, &wk->err);
        if (rc < 0) {
            lcem_error_prefix(&wk->err, "energy term '%s' in element %lld: ", term->label, (long long)el->e);
            return rc;
        }
        double et = 0;
        for (int q = 0; q < nq; q++) {
            double wq = wk->w[q];
            if (!(wq < INFINITY)) { /* +inf, or a NaN that a kernel let through */
                eterm[t] = INFINITY;
                return 1;
            }
            et += el->dA[el->q0 + q] * wq;
        }
        eterm[t] += et;
        if (want_grad)
            for (int q = 0; q < nq; q++)
                chain(wk, q, in, nin, wk->dw + (size_t)q * nin, wk->d2w + (size_t)q * nin * nin, el->dA[el->q0 + q],
                      want_hess, jb->np);
    }
    return 0;
}

/* LCEM_HESS_SCALAR: at every point the coordinate average of each pair of
 * active primal blocks, symmetrised and PSD-projected, into wk->S (nb x nb,
 * bl: the active blocks). */
static int scalar_blocks(const job *jb, work *wk, const elem *el, int bl[NBLK])
{
    const int nq = el->nb, np = jb->np;
    int nb = 0;
    for (int b = 0; b < NBLK; b++)
        if (jb->blocks >> b & 1) bl[nb++] = b;
    for (int q = 0; q < nq; q++) {
        const double *D = wk->dPP[q];
        double *S = wk->S[q];
        for (int i = 0; i < nb; i++)
            for (int j = 0; j < nb; j++) {
                double v = 0;
                for (int c = 0; c < 3; c++) v += D[(3 * bl[i] + c) * np + 3 * bl[j] + c];
                S[i * nb + j] = v / 3.0;
            }
        for (int i = 0; i < nb; i++) /* symmetrise before the projection */
            for (int j = 0; j < i; j++) {
                double v = 0.5 * (S[i * nb + j] + S[j * nb + i]);
                S[i * nb + j] = S[j * nb + i] = v;
            }
        lcem_dense_psd_project(nb, S, wk->psd);
    }
    return nb;
}

/* The scalar reference times I3 as the point Hessians of the 3 x 3 path: a
 * reference operator without coupling between coordinates. */
static void scalar_reference(const job *jb, work *wk, const elem *el)
{
    int bl[NBLK], nb = scalar_blocks(jb, wk, el, bl);
    const int np = jb->np;
    for (int q = 0; q < el->nb; q++) {
        double *D = wk->dPP[q];
        memset(D, 0, sizeof(double) * (size_t)(np * np));
        for (int i = 0; i < nb; i++)
            for (int j = 0; j < nb; j++)
                for (int c = 0; c < 3; c++) D[(3 * bl[i] + c) * np + 3 * bl[j] + c] = wk->S[q][i * nb + j];
    }
}

/* The element's scalar reference matrix K_kl = sum_q W_q[k]^T S_q W_q[l]
 * (12 x 12), scattered into both triangles of the nodal pattern.  Every
 * entry is summed in the order element_hessian sums the same-coordinate
 * entries of its 3 x 3 blocks (W[k] . (S W[l]), blocks ascending, points
 * ascending), so K (x) I3 has the bits of the 36 x 36 path's
 * LCEM_HESS_SCALAR Hessian; both triangles are computed, not mirrored, for
 * that reason. */
static void scalar_element(const job *jb, work *wk, const elem *el)
{
    int bl[NBLK], nb = scalar_blocks(jb, wk, el, bl);
    const int ws = el->ws;
    double *Ke = wk->Ke;
    for (int q = 0; q < el->nb; q++) {
        const double *Wq = el->Wb + (size_t)(el->q0 + q) * 12 * ws, *S = wk->S[q];
        double T[12][NBLK]; /* T[l][i] = sum_j S_ij W[l][bl_j] */
        for (int l = 0; l < 12; l++)
            for (int i = 0; i < nb; i++) {
                double v = 0;
                for (int j = 0; j < nb; j++) v += S[i * nb + j] * Wq[ws * l + bl[j]];
                T[l][i] = v;
            }
        for (int k = 0; k < 12; k++)
            for (int l = 0; l < 12; l++) {
                double v = 0;
                for (int i = 0; i < nb; i++) v += Wq[ws * k + bl[i]] * T[l][i];
                Ke[12 * k + l] += v;
            }
    }
}

static void scatter_scalar(const job *jb, const work *wk, const elem *el)
{
    const double *Ke = wk->Ke;
    const lcem_pattern *np = jb->a->npat;
    double *kv = jb->out->kval;
    for (int k = 0; k < 12; k++)
        for (int l = 0; l < 12; l++)
            kv[lcem_pattern_npos(np, el->nodes[k], np->pairoff[el->o][l][k])] += Ke[12 * k + l];
}

/* LCEM_HESS_PSD: each point's kernel Hessian onto its PSD part. */
static void psd_project(const job *jb, work *wk, const elem *el)
{
    const int na = el->na, np = jb->np;
    for (int q = 0; q < el->nb; q++) {
        double *D = wk->dPP[q];
        for (int i = 0; i < na; i++)
            for (int j = 0; j < na; j++) wk->sub[i * na + j] = D[el->act[i] * np + el->act[j]];
        if (lcem_dense_psd_project(na, wk->sub, wk->psd))
            for (int i = 0; i < na; i++)
                for (int j = 0; j < na; j++) D[el->act[i] * np + el->act[j]] = wk->sub[i * na + j];
    }
}

/* Element gradient g_k = sum_q sum_b W[q][k][b] dP_b over the batch. */
static void element_gradient(const job *jb, work *wk, const elem *el)
{
    const int ws = el->ws, K = el->K;
    double *ge = wk->ge;
    for (int q = 0; q < el->nb; q++) {
        const double *Wq = el->Wb + (size_t)(el->q0 + q) * K * ws;
        const double *dP = wk->dP[q];
        for (int k = 0; k < K; k++)
            for (int b = 0; b < NBLK; b++) {
                if (!(jb->blocks >> b & 1)) continue;
                double wkb = Wq[ws * k + b];
                ge[3 * k] += wkb * dP[3 * b];
                ge[3 * k + 1] += wkb * dP[3 * b + 1];
                ge[3 * k + 2] += wkb * dP[3 * b + 2];
            }
    }
}

static void scatter_gradient(const job *jb, const work *wk, const elem *el)
{
    const double *ge = wk->ge;
    double *g = jb->out->grad;
    for (int k = 0; k < el->K; k++)
        for (int c = 0; c < 3; c++) g[3 * el->nodes[k] + c] += ge[3 * k + c];
}

/* Element Hessian H_kl = sum_q W_q[k]^T dPP_q W_q[l] (3 x 3 blocks) over
 * the batch, only the blocks the upper-triangle scatter reads. */
static void element_hessian(const job *jb, work *wk, const elem *el)
{
    const int blocks = jb->blocks, np = jb->np, ws = el->ws, K = el->K, hs = 3 * K;
    double *He = wk->He;
    double(*Tq)[NP][3] = wk->Tq; /* Tq[l][p][d] = sum_b' D[p][3b'+d] W[l][b'] */
    for (int q = 0; q < el->nb; q++) {
        const double *Wq = el->Wb + (size_t)(el->q0 + q) * K * ws;
        const double *D = wk->dPP[q];
        for (int l = 0; l < K; l++)
            for (int i = 0; i < el->na; i++) {
                int p = el->act[i];
                double t0 = 0, t1 = 0, t2 = 0;
                for (int b = 0; b < NBLK; b++) {
                    if (!(blocks >> b & 1)) continue;
                    double wlb = Wq[ws * l + b];
                    t0 += D[p * np + 3 * b] * wlb;
                    t1 += D[p * np + 3 * b + 1] * wlb;
                    t2 += D[p * np + 3 * b + 2] * wlb;
                }
                Tq[l][p][0] = t0;
                Tq[l][p][1] = t1;
                Tq[l][p][2] = t2;
            }
        for (int k = 0; k < K; k++)
            for (int l = 0; l < K; l++) {
                if (l != k && !el->up[K * k + l]) continue;
                double blk[3][3] = {{0}};
                for (int b = 0; b < NBLK; b++) {
                    if (!(blocks >> b & 1)) continue;
                    double wkb = Wq[ws * k + b];
                    for (int c = 0; c < 3; c++)
                        for (int d = 0; d < 3; d++) blk[c][d] += wkb * Tq[l][3 * b + c][d];
                }
                for (int c = 0; c < 3; c++)
                    for (int d = 0; d < 3; d++) He[(3 * k + c) * hs + 3 * l + d] += blk[c][d];
            }
    }
}

static void scatter_hessian(const job *jb, const work *wk, const elem *el)
{
    const double *He = wk->He;
    double *hv = jb->out->hval;
    const int K = el->K, hs = 3 * K;
    const lcem_loop_patches *pt = jb->a->patches;
    if (pt) {
        const int *ctrl = pt->tab->ctrl + pt->tab->coff[el->e];
        for (int kb = 0; kb < K; kb++)
            for (int ka = 0; ka < K; ka++) {
                if (ka != kb && !el->up[K * ka + kb]) continue;
                for (int d = 0; d < 3; d++)
                    for (int c = 0; c < (ka == kb ? d + 1 : 3); c++)
                        hv[lcem_loop_patches_pos(pt, el->e, K, ctrl, ka, c, kb, d)] += He[(3 * ka + c) * hs + 3 * kb + d];
            }
        return;
    }
    const lcem_pattern *pat = jb->a->pat;
    const int o = el->o;
    for (int kb = 0; kb < 12; kb++)
        for (int ka = 0; ka < 12; ka++) {
            int oo = pat->pairoff[o][ka][kb];
            if (ka == kb) {
                for (int d = 0; d < 3; d++)
                    for (int c = 0; c <= d; c++)
                        hv[lcem_pattern_pos(pat, el->nodes[kb], d, oo, c)] += He[(3 * ka + c) * 36 + 3 * kb + d];
            } else if (pat->lower[o][ka][kb]) {
                for (int d = 0; d < 3; d++)
                    for (int c = 0; c < 3; c++)
                        hv[lcem_pattern_pos(pat, el->nodes[kb], d, oo, c)] += He[(3 * ka + c) * 36 + 3 * kb + d];
            }
        }
}

/* One batch of the element's points: kernels, projections, the element
 * gradient and Hessian accumulated.  0, 1 if inadmissible, or a negative
 * error. */
static int batch(job *jb, work *wk, elem *el, double *eterm)
{
    gather(jb, wk, el);
    int rc = eval_terms(jb, wk, el, eterm);
    if (rc || !jb->out->grad) return rc;
    const int want_hess = jb->out->hval != NULL;
    if (jb->out->kval) scalar_element(jb, wk, el);
    if (want_hess && (jb->out->hflags & LCEM_HESS_SCALAR))
        scalar_reference(jb, wk, el);
    else if (want_hess && (jb->out->hflags & LCEM_HESS_PSD))
        psd_project(jb, wk, el);
    element_gradient(jb, wk, el);
    if (want_hess) element_hessian(jb, wk, el);
    return 0;
}

/* Returns 0, 1 if inadmissible, or a negative error.  The points go in
 * batches of MAXQ, in order (one batch on the structured mesh). */
static int element(job *jb, work *wk, int64_t e, double *eterm)
{
    elem el = {.e = e};
    for (int t = 0; t < jb->a->nterms; t++) eterm[t] = 0;
    locate(jb, wk, &el);
    const int K = el.K;
    if (jb->out->grad) {
        for (int b = 0; b < NBLK; b++)
            if (jb->blocks >> b & 1)
                for (int c = 0; c < 3; c++) el.act[el.na++] = 3 * b + c;
        memset(wk->ge, 0, sizeof(double) * 3 * (size_t)K);
        if (jb->out->hval) memset(wk->He, 0, sizeof(double) * 9 * (size_t)K * K);
        if (jb->out->kval) memset(wk->Ke, 0, sizeof wk->Ke);
    }
    for (el.q0 = 0; el.q0 < el.nq; el.q0 += MAXQ) {
        el.nb = el.nq - el.q0 < MAXQ ? el.nq - el.q0 : MAXQ;
        int rc = batch(jb, wk, &el, eterm);
        if (rc) return rc;
    }
    if (!jb->out->grad) return 0;
    if (jb->out->kval) scatter_scalar(jb, wk, &el);
    scatter_gradient(jb, wk, &el);
    if (jb->out->hval) scatter_hessian(jb, wk, &el);
    return 0;
}

/* Element e into strip or cluster energies se: 0, or 1 to stop the strip. */
static int run_element(job *jb, work *wk, int64_t e, double *se)
{
    const lcem_assembler *a = jb->a;
    double eterm[LCEM_MAX_TERMS];
    if (atomic_load(&jb->failed)) return 1;
    int rc = element(jb, wk, e, eterm);
    if (rc < 0) {
        pthread_mutex_lock(&jb->lock);
        if (!jb->rc) {
            jb->rc = rc;
            jb->err = wk->err;
        }
        pthread_mutex_unlock(&jb->lock);
        atomic_store(&jb->failed, 1);
        return 1;
    }
    if (rc == 1) {
        pthread_mutex_lock(&jb->lock);
        if (jb->bad_element < 0 || e < jb->bad_element) jb->bad_element = e;
        pthread_mutex_unlock(&jb->lock);
        atomic_store(&jb->inadmissible, 1);
        for (int t = 0; t < a->nterms; t++)
            if (eterm[t] == INFINITY) se[t] = INFINITY;
        if (jb->out->grad || jb->out->hval || jb->out->kval) {
            /* derivatives are meaningless now: stop early */
            atomic_store(&jb->failed, 1);
            return 1;
        }
        return 0;
    }
    for (int t = 0; t < a->nterms; t++) se[t] += eterm[t];
    if (jb->out->elem_energy)
        for (int t = 0; t < a->nterms; t++) jb->out->elem_energy[e * a->nterms + t] = eterm[t];
    return 0;
}

/* Strip s of the structured mesh, or cluster s of an unstructured one. */
static void run_strip(job *jb, work *wk, int s)
{
    const lcem_assembler *a = jb->a;
    double *se = jb->strip_energy + (size_t)s * a->nterms;
    for (int t = 0; t < a->nterms; t++) se[t] = 0;
    const lcem_loop_patches *pt = a->patches;
    if (pt) {
        for (int64_t k = pt->estart[s]; k < pt->estart[s + 1]; k++)
            if (run_element(jb, wk, pt->elem[k], se)) return;
        return;
    }
    const lcem_mesh *m = a->mesh;
    int j0 = s * LCEM_STRIP, j1 = j0 + LCEM_STRIP < m->ny ? j0 + LCEM_STRIP : m->ny;
    for (int j = j0; j < j1; j++)
        for (int i = 0; i < m->nx; i++)
            for (int o = 0; o < 2; o++)
                if (run_element(jb, wk, 2 * ((int64_t)j * m->nx + i) + o, se)) return;
}

/* One member of the team: strips (clusters) of the current phase (colour)
 * until none is left (which member runs which does not matter: see
 * assembly.h). */
static void worker(void *ud, int t)
{
    job *jb = ud;
    const lcem_loop_patches *pt = jb->a->patches;
    for (;;) {
        int k = atomic_fetch_add(&jb->next, 1), s;
        if (pt) {
            if (k >= pt->cstart[jb->phase + 1] - pt->cstart[jb->phase]) break;
            s = pt->cluster[pt->cstart[jb->phase] + k];
        } else {
            s = 2 * k + jb->phase;
            if (s >= jb->nstrips) break;
        }
        run_strip(jb, &jb->wk[t], s);
    }
}

/* What an assembly is asked for, checked against what it can do. */
static int check_request(const lcem_assembler *a, const lcem_asm_out *out, lcem_error *err)
{
    const lcem_loop_patches *pt = a->patches;
    if (!pt && a->tab->nq > MAXQ)
        return lcem_error_set(err, LCEM_ERR_INVALID, "quadrature rule has %d points, assembly supports %d",
                              a->tab->nq, MAXQ);
    if (a->nterms > LCEM_MAX_TERMS)
        return lcem_error_set(err, LCEM_ERR_INVALID, "%d energy terms, at most %d", a->nterms,
                              LCEM_MAX_TERMS);
    for (int t = 0; t < a->nterms; t++) {
        if (a->terms[t]->nin > MAXIN)
            return lcem_error_set(err, LCEM_ERR_INTERNAL, "term '%s' has %d inputs", a->terms[t]->label,
                                  a->terms[t]->nin);
        if (pt && a->terms[t]->enabled && (a->terms[t]->ops->inputs & LCEM_IN_D2X))
            return lcem_error_set(err, LCEM_ERR_UNSUPPORTED,
                                  "energy term '%s' reads the second derivatives x_ab (D2X), which the unstructured "
                                  "(Loop) mesh does not tabulate",
                                  a->terms[t]->label);
    }
    if (pt && pt->maxk > MAXK)
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "an element has %d control points, assembly supports %d",
                              pt->maxk, MAXK);
    if (pt && out->kval)
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "the nodal scalar operator exists on the structured mesh only");
    if (out->hval && !a->pat && !pt)
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "Hessian requested without a pattern");
    if (out->kval && (!a->npat || !a->npat->nodal || !out->grad))
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "scalar reference operator requested without a nodal pattern or a gradient");
    return 0;
}

int lcem_assemble(const lcem_assembler *a, const double *x, lcem_asm_out *out, lcem_error *err)
{
    const lcem_loop_patches *pt = a->patches;
    int rc = check_request(a, out, err);
    if (rc) return rc;
    const int64_t nnodes = pt ? pt->nnodes : a->mesh->nnodes, nelem = pt ? pt->tab->nelem : a->mesh->nelem;

    job jb;
    memset(&jb, 0, sizeof jb);
    jb.a = a;
    jb.x = x;
    jb.out = out;
    jb.nstrips = pt ? pt->ncluster : (a->mesh->ny + LCEM_STRIP - 1) / LCEM_STRIP;
    jb.bad_element = -1;
    jb.inputs = lcem_assembly_inputs(a);
    unsigned in = jb.inputs;
    jb.blocks = ((in & LCEM_IN_POS) ? 1 << B_POS : 0) |
                ((in & (LCEM_IN_GRAD | LCEM_IN_CBAR)) ? (1 << B_F1) | (1 << B_F2) : 0) |
                ((in & LCEM_IN_LAPX) ? 1 << B_LAP : 0) | ((in & LCEM_IN_D2X) ? D2X_BLOCKS : 0);
    jb.np = (in & LCEM_IN_D2X) ? NP : 3 * LCEM_NBLOCK;
    int nth = a->threads < 1 ? 1 : a->threads;
    if (a->pool && nth > lcem_pool_threads(a->pool)) nth = lcem_pool_threads(a->pool);
    int width = (jb.nstrips + 1) / 2; /* the most strips (clusters) of one phase */
    for (int c = 0; pt && c < pt->ncolour; c++)
        width = c == 0 || pt->cstart[c + 1] - pt->cstart[c] > width ? pt->cstart[c + 1] - pt->cstart[c] : width;
    if (nth > width) nth = width;
    if (nth < 1) nth = 1;
    jb.strip_energy = calloc((size_t)jb.nstrips * (a->nterms ? a->nterms : 1), sizeof(double));
    jb.wk = malloc(sizeof(work) * (size_t)nth);
    if (!jb.strip_energy || !jb.wk) {
        free(jb.strip_energy);
        free(jb.wk);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for assembly work space");
    }
    pthread_mutex_init(&jb.lock, NULL);
    if (out->grad) memset(out->grad, 0, sizeof(double) * 3 * (size_t)nnodes);
    if (out->hval) memset(out->hval, 0, sizeof(double) * (size_t)(pt ? pt->pat.nnz : a->pat->nnz));
    if (out->kval) memset(out->kval, 0, sizeof(double) * (size_t)a->npat->nnz);
    if (out->elem_energy) memset(out->elem_energy, 0, sizeof(double) * (size_t)(nelem * a->nterms));

    /* the problem's persistent team, or one for this call */
    lcem_pool *pool = a->pool, *own = NULL;
    if (!pool && nth > 1 && lcem_pool_create(&own, nth, err) == LCEM_OK) pool = own;
    const int nphase = pt ? pt->ncolour : 2;
    for (int phase = 0; phase < nphase && !atomic_load(&jb.failed); phase++) {
        jb.phase = phase;
        atomic_store(&jb.next, 0);
        lcem_pool_run(pool, nth, worker, &jb);
    }
    lcem_pool_destroy(&own);
    pthread_mutex_destroy(&jb.lock);

    rc = jb.rc;
    if (rc < 0) {
        if (err) *err = jb.err;
    } else {
        for (int t = 0; t < a->nterms; t++) {
            double s = 0;
            for (int k = 0; k < jb.nstrips; k++) s += jb.strip_energy[(size_t)k * a->nterms + t];
            out->energy[t] = s;
        }
        out->admissible = !atomic_load(&jb.inadmissible);
        out->bad_element = jb.bad_element;
        if (!out->admissible)
            for (int t = 0; t < a->nterms; t++)
                if (!(out->energy[t] < INFINITY)) out->energy[t] = INFINITY;
    }
    free(jb.strip_energy);
    free(jb.wk);
    return rc;
}
