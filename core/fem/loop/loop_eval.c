/* core/fem/loop/loop_eval.c - Loop basis functions on one triangle by local
 * subdivision to regular box-spline patches (see loop_eval.h).
 *
 * A batch of points is evaluated by walking the subdivision tree once: at
 * every level the local patch is subdivided once, the points in regular
 * children are evaluated by the box spline, and the points in the corner
 * child of an extraordinary vertex go one level deeper.  After the first
 * level only that one child can be irregular, so each of the (at most
 * three) chains is a loop, not a recursion. */
#include "fem/loop/loop_eval.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/boxspline.h"

/* ---- rules ----------------------------------------------------------------- */

double lcem_loop_beta(int n)
{
    double c = 0.375 + 0.25 * cos(2.0 * M_PI / n);
    return (0.625 - c * c) / n;
}

double lcem_loop_chi(int n) { return 1.0 / (3.0 / (8.0 * lcem_loop_beta(n)) + n); }

/* Lattice directions around a vertex, counter-clockwise, and the offsets of
 * orientation 0 (core/boxspline.h) they lead to. */
static const int lat_dir[6][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 0}, {-1, -1}, {0, -1}};

static int offset_index(int di, int dj)
{
    int di0[LCEM_BS_NLOCAL], dj0[LCEM_BS_NLOCAL];
    lcem_boxspline_offsets(0, di0, dj0); /* a constant table of boxspline.c (12 entries) */
    for (int k = 0; k < LCEM_BS_NLOCAL; k++)
        if (di0[k] == di && dj0[k] == dj) return k;
    return -1;
}

/* ---- local patches ----------------------------------------------------------- */

#define LP_MAXV 200
#define LP_MAXT 200
#define LP_MAXDEG (LCEM_TRIMESH_MAX_VALENCE + 2)

typedef struct lp {
    int nv, nt;
    int tri[LP_MAXT][3];
    int ct;     /* the current triangle: tri[ct] is a rotation of (c[0], c[1], c[2]) */
    int c[3];   /* its corners */
    double *M;  /* nv rows of K weights over the patch's original control points */
} lp;

/* outgoing half-edges (3 t + i) of every vertex, and twins */
typedef struct adj {
    int nout[LP_MAXV];
    int out[LP_MAXV][LP_MAXDEG];
    int twin[3 * LP_MAXT];
} adj;

static int he_to(const lp *L, int h) { return L->tri[h / 3][(h % 3 + 1) % 3]; }

static int build_adj(const lp *L, adj *A)
{
    for (int v = 0; v < L->nv; v++) A->nout[v] = 0;
    for (int h = 0; h < 3 * L->nt; h++) {
        int v = L->tri[h / 3][h % 3];
        if (A->nout[v] >= LP_MAXDEG) return -1;
        A->out[v][A->nout[v]++] = h;
    }
    for (int h = 0; h < 3 * L->nt; h++) {
        int a = L->tri[h / 3][h % 3], b = he_to(L, h);
        A->twin[h] = -1;
        for (int k = 0; k < A->nout[b]; k++)
            if (he_to(L, A->out[b][k]) == a) A->twin[h] = A->out[b][k];
    }
    return 0;
}

/* 1 if every edge at v has two triangles (a closed fan) */
static int complete(const adj *A, int v)
{
    if (A->nout[v] < 3) return 0;
    for (int k = 0; k < A->nout[v]; k++)
        if (A->twin[A->out[v][k]] < 0) return 0;
    return 1;
}

static int corners_regular(const lp *L, const adj *A)
{
    for (int i = 0; i < 3; i++)
        if (!complete(A, L->c[i]) || A->nout[L->c[i]] != 6) return 0;
    return 1;
}

/* next counter-clockwise neighbour of v after w: the third vertex of the
 * triangle holding v -> w; -1 if none */
static int next_ccw(const lp *L, const adj *A, int v, int w)
{
    for (int k = 0; k < A->nout[v]; k++) {
        int h = A->out[v][k];
        if (he_to(L, h) == w) return L->tri[h / 3][(h % 3 + 2) % 3];
    }
    return -1;
}

/* The local vertex at each of the 12 box-spline offsets of the current
 * (regular) triangle, by walking the lattice around its corners. */
static int lattice_walk(const lp *L, const adj *A, int id[LCEM_BS_NLOCAL])
{
    for (int k = 0; k < LCEM_BS_NLOCAL; k++) id[k] = -1;
    const int origin[3][2] = {{0, 0}, {1, 0}, {1, 1}};
    const int start_dir[3] = {0, 3, 4}; /* direction of the first neighbour (c1, c0, c0) */
    const int start_nb[3] = {L->c[1], L->c[0], L->c[0]};
    for (int i = 0; i < 3; i++) {
        int k0 = offset_index(origin[i][0], origin[i][1]);
        if (id[k0] >= 0 && id[k0] != L->c[i]) return -1;
        id[k0] = L->c[i];
        int w = start_nb[i];
        for (int r = 0; r < 6; r++) {
            int d = (start_dir[i] + r) % 6;
            int k = offset_index(origin[i][0] + lat_dir[d][0], origin[i][1] + lat_dir[d][1]);
            if (k < 0 || w < 0 || (id[k] >= 0 && id[k] != w)) return -1;
            id[k] = w;
            w = next_ccw(L, A, L->c[i], w);
        }
    }
    for (int k = 0; k < LCEM_BS_NLOCAL; k++)
        if (id[k] < 0) return -1;
    return 0;
}

/* One Loop step of L into F (F->M must have room for LP_MAXV rows).  Fine
 * vertex v < L->nv is the vertex point of v (valid if its fan is closed),
 * L->nv + e the edge point of edge e (valid if it has two triangles).
 * emid[h] gives the fine edge point of half-edge h.  Returns 0 or -1. */
static int subdivide(const lp *L, const adj *A, int K, lp *F, int *emid, char *valid)
{
    int ne = 0;
    for (int h = 0; h < 3 * L->nt; h++) emid[h] = -1;
    for (int h = 0; h < 3 * L->nt; h++) {
        if (emid[h] >= 0) continue;
        emid[h] = L->nv + ne;
        if (A->twin[h] >= 0) emid[A->twin[h]] = L->nv + ne;
        ne++;
    }
    F->nv = L->nv + ne;
    if (F->nv > LP_MAXV || 4 * L->nt > LP_MAXT) return -1;
    for (int v = 0; v < F->nv; v++) valid[v] = 0;
    for (int v = 0; v < L->nv; v++) {
        if (!complete(A, v)) continue;
        int n = A->nout[v];
        double beta = lcem_loop_beta(n), *r = F->M + (size_t)v * K;
        const double *mv = L->M + (size_t)v * K;
        for (int k = 0; k < K; k++) r[k] = (1.0 - n * beta) * mv[k];
        for (int j = 0; j < n; j++) {
            const double *mw = L->M + (size_t)he_to(L, A->out[v][j]) * K;
            for (int k = 0; k < K; k++) r[k] += beta * mw[k];
        }
        valid[v] = 1;
    }
    for (int h = 0; h < 3 * L->nt; h++) {
        int tw = A->twin[h], f = emid[h];
        if (tw < 0 || valid[f] || tw < h) continue; /* once per interior edge */
        int a = L->tri[h / 3][h % 3], b = he_to(L, h);
        int c = L->tri[h / 3][(h % 3 + 2) % 3], d = L->tri[tw / 3][(tw % 3 + 2) % 3];
        double *r = F->M + (size_t)f * K;
        const double *ma = L->M + (size_t)a * K, *mb = L->M + (size_t)b * K, *mc = L->M + (size_t)c * K,
                     *md = L->M + (size_t)d * K;
        for (int k = 0; k < K; k++) r[k] = 0.375 * (ma[k] + mb[k]) + 0.125 * (mc[k] + md[k]);
        valid[f] = 1;
    }
    F->nt = 0;
    for (int t = 0; t < L->nt; t++) {
        int a = L->tri[t][0], b = L->tri[t][1], c = L->tri[t][2];
        int mab = emid[3 * t], mbc = emid[3 * t + 1], mca = emid[3 * t + 2];
        const int ch[4][3] = {{a, mab, mca}, {mab, b, mbc}, {mca, mbc, c}, {mab, mbc, mca}};
        for (int q = 0; q < 4; q++) {
            if (!valid[ch[q][0]] || !valid[ch[q][1]] || !valid[ch[q][2]]) continue;
            memcpy(F->tri[F->nt++], ch[q], sizeof ch[q]);
        }
    }
    return 0;
}

/* The 1-ring patch C of the fine triangle (c0, c1, c2) of F: every fine
 * triangle touching a corner, corners renumbered 0, 1, 2. */
static int extract(const lp *F, int K, const int cc[3], lp *C)
{
    const int none = -1;
    int map[LP_MAXV];
    for (int v = 0; v < F->nv; v++) map[v] = none;
    C->nv = 0;
    for (int i = 0; i < 3; i++) {
        map[cc[i]] = C->nv;
        C->c[i] = C->nv++;
    }
    C->nt = 0;
    for (int t = 0; t < F->nt; t++) {
        const int *tr = F->tri[t];
        int touch = 0;
        for (int k = 0; k < 3; k++) touch |= tr[k] == cc[0] || tr[k] == cc[1] || tr[k] == cc[2];
        if (!touch) continue;
        for (int k = 0; k < 3; k++) {
            if (map[tr[k]] == none) map[tr[k]] = C->nv++;
            C->tri[C->nt][k] = map[tr[k]];
        }
        if (C->tri[C->nt][0] + C->tri[C->nt][1] + C->tri[C->nt][2] == 3 && C->tri[C->nt][0] <= 2 &&
            C->tri[C->nt][1] <= 2 && C->tri[C->nt][2] <= 2)
            C->ct = C->nt;
        C->nt++;
    }
    for (int v = 0; v < F->nv; v++)
        if (map[v] != none) memcpy(C->M + (size_t)map[v] * K, F->M + (size_t)v * K, sizeof(double) * K);
    return 0;
}

/* ---- points ------------------------------------------------------------------ */

typedef struct pt {
    double b[3];  /* barycentric coordinates in the current triangle */
    double J[4];  /* d(xi_current)/d(xi_original), row-major 2 x 2 */
} pt;

/* Move point q into child `ch` (0..2 corner, 3 middle) of its triangle. */
static void to_child(pt *q, int ch)
{
    double b0 = q->b[0], b1 = q->b[1], b2 = q->b[2], S[4];
    if (ch == 3) {
        q->b[0] = 1 - 2 * b2, q->b[1] = 1 - 2 * b0, q->b[2] = 1 - 2 * b1;
        S[0] = 2, S[1] = 2, S[2] = -2, S[3] = 0;
    } else {
        int i1 = (ch + 1) % 3, i2 = (ch + 2) % 3;
        double n1 = 2 * q->b[i1], n2 = 2 * q->b[i2];
        q->b[1] = n1, q->b[2] = n2, q->b[0] = 1 - n1 - n2;
        /* rows: gradients of the new xi1 = 2 b_{i1}, xi2 = 2 b_{i2} in (b1, b2) */
        const double g[3][2] = {{-2, -2}, {2, 0}, {0, 2}}; /* 2 grad b0, 2 grad b1, 2 grad b2 */
        S[0] = g[i1][0], S[1] = g[i1][1], S[2] = g[i2][0], S[3] = g[i2][1];
    }
    double J[4] = {S[0] * q->J[0] + S[1] * q->J[2], S[0] * q->J[1] + S[1] * q->J[3],
                   S[2] * q->J[0] + S[3] * q->J[2], S[2] * q->J[1] + S[3] * q->J[3]};
    memcpy(q->J, J, sizeof J);
}

/* Which child holds the point: the first corner with b_i >= 1/2, else the middle. */
static int which_child(const pt *q)
{
    for (int i = 0; i < 3; i++)
        if (q->b[i] >= 0.5) return i;
    return 3;
}

typedef struct out {
    int K;
    double *N, *dN, *d2N; /* n x K, n x K x 2, n x K x 3 (any may be NULL) */
    const double *rinf;   /* limit row added to values, or NULL */
} out;

/* Box-spline evaluation of point q (index qi) in a regular triangle with
 * walk ids id[] of patch L. */
static void eval_regular(const lp *L, const int id[LCEM_BS_NLOCAL], const pt *q, int qi, const out *o)
{
    double s = q->b[1] + q->b[2], t = q->b[2];
    double Nb[LCEM_BS_NLOCAL], dNb[LCEM_BS_NLOCAL][2], d2Nb[LCEM_BS_NLOCAL][3];
    lcem_boxspline_eval(0, s, t, Nb, dNb, d2Nb);
    const int K = o->K;
    const double *J = q->J;
    for (int k = 0; k < K; k++) {
        double v = 0, gs = 0, gt = 0, hss = 0, hst = 0, htt = 0;
        for (int j = 0; j < LCEM_BS_NLOCAL; j++) {
            double m = L->M[(size_t)id[j] * K + k];
            v += Nb[j] * m;
            gs += dNb[j][0] * m, gt += dNb[j][1] * m;
            hss += d2Nb[j][0] * m, hst += d2Nb[j][1] * m, htt += d2Nb[j][2] * m;
        }
        if (o->N) o->N[(size_t)qi * K + k] = v + (o->rinf ? o->rinf[k] : 0.0);
        /* current xi: d/dxi1 = d/ds, d/dxi2 = d/ds + d/dt */
        double g1 = gs, g2 = gs + gt;
        double H11 = hss, H12 = hss + hst, H22 = hss + 2 * hst + htt;
        if (o->dN) {
            o->dN[((size_t)qi * K + k) * 2] = J[0] * g1 + J[2] * g2;
            o->dN[((size_t)qi * K + k) * 2 + 1] = J[1] * g1 + J[3] * g2;
        }
        if (o->d2N) { /* J^T H J */
            double a0 = H11 * J[0] + H12 * J[2], a1 = H11 * J[1] + H12 * J[3];
            double b0 = H12 * J[0] + H22 * J[2], b1 = H12 * J[1] + H22 * J[3];
            double *d = o->d2N + ((size_t)qi * K + k) * 3;
            d[0] = J[0] * a0 + J[2] * b0;
            d[1] = J[0] * a1 + J[2] * b1;
            d[2] = J[1] * a1 + J[3] * b1;
        }
    }
}

/* limit row of local vertex v (closed fan) of L */
static void limit_row(const lp *L, const adj *A, int v, int K, double *r)
{
    int n = A->nout[v];
    double chi = lcem_loop_chi(n);
    for (int k = 0; k < K; k++) r[k] = (1 - n * chi) * L->M[(size_t)v * K + k];
    for (int j = 0; j < n; j++) {
        const double *m = L->M + (size_t)he_to(L, A->out[v][j]) * K;
        for (int k = 0; k < K; k++) r[k] += chi * m[k];
    }
}

/* ---- the patch of a mesh triangle ------------------------------------------------ */

int lcem_loop_patch_build(const lcem_trimesh *m, int t, lcem_loop_patch *p, lcem_error *err)
{
    if (t < 0 || t >= m->nt)
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop patch: triangle %d outside 0..%d", t, m->nt - 1);
    memset(p, 0, sizeof *p);
    int tris[LCEM_LOOP_MAXPTRI], ntr = 0;
    for (int i = 0; i < 3; i++) {
        int v = m->tri[3 * t + i];
        if (m->on_boundary[v])
            return lcem_error_set(err, LCEM_ERR_INVALID,
                                  "loop patch: vertex %d of triangle %d lies on the boundary of the control net "
                                  "(a ghost layer is needed there)",
                                  v, t);
        int fan[LCEM_TRIMESH_MAX_VALENCE + 1];
        int n = lcem_trimesh_fan(m, v, NULL, fan, LCEM_TRIMESH_MAX_VALENCE + 1);
        if (n < 0 || n > LCEM_TRIMESH_MAX_VALENCE)
            return lcem_error_set(err, LCEM_ERR_INVALID, "loop patch: vertex %d of triangle %d has valence %d > %d",
                                  v, t, m->valence[v], LCEM_TRIMESH_MAX_VALENCE);
        p->valence[i] = n;
        for (int k = 0; k < n; k++) {
            int dup = 0;
            for (int j = 0; j < ntr; j++) dup |= tris[j] == fan[k];
            if (!dup) tris[ntr++] = fan[k];
        }
    }
    /* T first, so that tri[0] = (0, 1, 2) */
    for (int j = 0; j < ntr; j++)
        if (tris[j] == t) {
            tris[j] = tris[0];
            tris[0] = t;
        }
    p->ntri = ntr;
    for (int j = 0; j < ntr; j++)
        for (int k = 0; k < 3; k++) {
            int v = m->tri[3 * tris[j] + k], l = -1;
            for (int q = 0; q < p->nctrl; q++)
                if (p->ctrl[q] == v) l = q;
            if (l < 0) {
                if (p->nctrl >= LCEM_LOOP_MAXCTRL)
                    return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop patch of triangle %d has more than %d points",
                                          t, LCEM_LOOP_MAXCTRL);
                l = p->nctrl;
                p->ctrl[p->nctrl++] = v;
            }
            p->tri[j][k] = (unsigned char)l;
        }
    p->corner[0] = 0, p->corner[1] = 1, p->corner[2] = 2;
    if (p->valence[0] != 6 || p->valence[1] != 6 || p->valence[2] != 6 || p->nctrl != LCEM_BS_NLOCAL) return 0;

    /* regular: reorder the points into box-spline order (a patch that wraps
     * around a tiny closed mesh has fewer than 12 distinct points and keeps
     * the general path, which adds the weights of repeated points) */
    lp L;
    adj A;
    L.nv = p->nctrl, L.nt = p->ntri, L.ct = 0;
    for (int j = 0; j < p->ntri; j++)
        for (int k = 0; k < 3; k++) L.tri[j][k] = p->tri[j][k];
    L.c[0] = 0, L.c[1] = 1, L.c[2] = 2;
    int id[LCEM_BS_NLOCAL];
    if (build_adj(&L, &A) || lattice_walk(&L, &A, id)) return 0;
    int inv[LCEM_BS_NLOCAL], ctrl[LCEM_BS_NLOCAL];
    for (int k = 0; k < LCEM_BS_NLOCAL; k++) {
        ctrl[k] = p->ctrl[id[k]];
        inv[id[k]] = k;
    }
    memcpy(p->ctrl, ctrl, sizeof ctrl);
    for (int j = 0; j < p->ntri; j++)
        for (int k = 0; k < 3; k++) p->tri[j][k] = (unsigned char)inv[p->tri[j][k]];
    for (int i = 0; i < 3; i++) p->corner[i] = inv[i];
    p->regular = 1;
    return 0;
}

/* ---- evaluation ------------------------------------------------------------------- */

/* Values and derivatives of a regular patch in box-spline order. */
static void eval_direct(const pt *q, int qi, const out *o)
{
    static const int id[LCEM_BS_NLOCAL] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
    double I[LCEM_BS_NLOCAL * LCEM_BS_NLOCAL] = {0};
    for (int k = 0; k < LCEM_BS_NLOCAL; k++) I[k * LCEM_BS_NLOCAL + k] = 1;
    lp L;
    L.M = I;
    eval_regular(&L, id, q, qi, o);
}

typedef struct item {
    lp L;
    int *idx, n;   /* points in this patch */
    double *rinf;  /* K: limit row of the chain's extraordinary vertex */
    int has_rinf;  /* 1 once the rows are relative to rinf */
    int inuse;
} item;

#define NPOOL 4

typedef struct work {
    item pool[NPOOL];
    lp F, R;
    adj A;
    int emid[3 * LP_MAXT];
    char valid[LP_MAXV];
    pt *q;
    signed char *cls; /* child of each point of the item being stepped */
} work;

static item *take(work *w)
{
    for (int i = 0; i < NPOOL; i++)
        if (!w->pool[i].inuse) {
            w->pool[i].inuse = 1;
            w->pool[i].n = 0;
            return &w->pool[i];
        }
    return NULL;
}

static int he_from(const lp *L, int t, int v)
{
    for (int i = 0; i < 3; i++)
        if (L->tri[t][i] == v) return 3 * t + i;
    return -1;
}

/* Points of `it` exactly on an extraordinary corner: the limit value. */
static int corner_points(work *w, item *it, int K, const out *o, lcem_error *err)
{
    int keep = 0;
    for (int j = 0; j < it->n; j++) {
        pt *q = &w->q[it->idx[j]];
        int ch = which_child(q);
        /* exactly on the corner: the other two coordinates vanish (b_ch may
         * round to 1 much earlier, at distance 2^-54) */
        if (ch < 3 && q->b[(ch + 1) % 3] == 0 && q->b[(ch + 2) % 3] == 0 && !(complete(&w->A, it->L.c[ch]) && w->A.nout[it->L.c[ch]] == 6)) {
            if (o->dN || o->d2N)
                return lcem_error_set(err, LCEM_ERR_INVALID,
                                      "loop eval: derivatives with respect to the element coordinates do not exist "
                                      "at an extraordinary vertex (valence %d)",
                                      w->A.nout[it->L.c[ch]]);
            double *r = o->N ? o->N + (size_t)it->idx[j] * K : NULL;
            if (r) {
                limit_row(&it->L, &w->A, it->L.c[ch], K, r);
                if (it->has_rinf)
                    for (int k = 0; k < K; k++) r[k] += it->rinf[k];
            }
            continue;
        }
        it->idx[keep++] = it->idx[j];
    }
    it->n = keep;
    return 0;
}

/* Subdivide item `it`, evaluate its regular children, queue the others. */
static int step(work *w, item *it, item **stack, int *nst, int K, const out *o, lcem_error *err)
{
    lp *L = &it->L;
    if (subdivide(L, &w->A, K, &w->F, w->emid, w->valid))
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop eval: local patch too large (%d points)", L->nv);
    int c0 = L->c[0], c1 = L->c[1], c2 = L->c[2];
    int m01 = w->emid[he_from(L, L->ct, c0)], m12 = w->emid[he_from(L, L->ct, c1)],
        m20 = w->emid[he_from(L, L->ct, c2)];
    const int child[4][3] = {{c0, m01, m20}, {c1, m12, m01}, {c2, m20, m12}, {m01, m12, m20}};
    /* classify before moving: a moved point must not be moved again */
    for (int j = 0; j < it->n; j++) w->cls[j] = (signed char)which_child(&w->q[it->idx[j]]);
    for (int ch = 0; ch < 4; ch++) {
        int cnt = 0;
        for (int j = 0; j < it->n; j++) cnt += w->cls[j] == ch;
        if (!cnt) continue;
        for (int k = 0; k < 3; k++)
            if (!w->valid[child[ch][k]])
                return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop eval: child %d has an invalid corner", ch);
        extract(&w->F, K, child[ch], &w->R);
        adj *A = &w->A; /* L's adjacency is no longer needed */
        if (build_adj(&w->R, A))
            return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop eval: child patch of degree > %d", LP_MAXDEG);
        int regular = corners_regular(&w->R, A);
        item *nx = NULL;
        if (!regular) {
            if (!(nx = take(w)))
                return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop eval: more than %d pending patches", NPOOL);
            nx->L.nv = w->R.nv, nx->L.nt = w->R.nt, nx->L.ct = w->R.ct;
            memcpy(nx->L.tri, w->R.tri, sizeof(int) * 3 * (size_t)w->R.nt);
            memcpy(nx->L.c, w->R.c, sizeof w->R.c);
            memcpy(nx->L.M, w->R.M, sizeof(double) * (size_t)w->R.nv * K);
            if (it->has_rinf) {
                memcpy(nx->rinf, it->rinf, sizeof(double) * K);
            } else { /* entering the chain of an extraordinary vertex: go relative to its limit */
                limit_row(&nx->L, A, 0, K, nx->rinf);
                for (int v = 0; v < nx->L.nv; v++)
                    for (int k = 0; k < K; k++) nx->L.M[(size_t)v * K + k] -= nx->rinf[k];
            }
            nx->has_rinf = 1;
        }
        int id[LCEM_BS_NLOCAL];
        if (regular && lattice_walk(&w->R, A, id))
            return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop eval: regular child %d is not a lattice patch", ch);
        for (int j = 0; j < it->n; j++) {
            int qi = it->idx[j];
            if (w->cls[j] != ch) continue;
            to_child(&w->q[qi], ch);
            if (regular) {
                out oo = *o;
                oo.rinf = it->has_rinf ? it->rinf : NULL;
                eval_regular(&w->R, id, &w->q[qi], qi, &oo);
            } else {
                nx->idx[nx->n++] = qi;
            }
        }
        if (nx) stack[(*nst)++] = nx;
    }
    return 0;
}

void lcem_loop_child_point(double xi1, double xi2, int *child, double xc[2], double J[4])
{
    pt q = {.b = {1 - xi1 - xi2, xi1, xi2}, .J = {1, 0, 0, 1}};
    *child = which_child(&q);
    to_child(&q, *child);
    xc[0] = q.b[1], xc[1] = q.b[2];
    memcpy(J, q.J, sizeof q.J);
}

static int check_point(double x1, double x2, double b[3], lcem_error *err)
{
    const double tol = 1e-12;
    if (!(x1 >= -tol && x2 >= -tol && x1 + x2 <= 1 + tol))
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop eval: point (%.17g, %.17g) lies outside the triangle", x1,
                              x2);
    x1 = fmax(x1, 0.0), x2 = fmax(x2, 0.0);
    double s = x1 + x2;
    if (s > 1) x1 /= s, x2 /= s;
    b[0] = fmax(1 - x1 - x2, 0.0), b[1] = x1, b[2] = x2;
    return 0;
}

static int run(const lcem_loop_patch *p, work *w, const out *o, int n, lcem_error *err)
{
    const int K = p->nctrl;
    item *root = take(w);
    root->L.nv = K, root->L.nt = p->ntri, root->L.ct = 0;
    for (int j = 0; j < p->ntri; j++)
        for (int k = 0; k < 3; k++) root->L.tri[j][k] = p->tri[j][k];
    for (int i = 0; i < 3; i++) root->L.c[i] = p->corner[i];
    memset(root->L.M, 0, sizeof(double) * (size_t)K * K);
    for (int k = 0; k < K; k++) root->L.M[(size_t)k * K + k] = 1;
    root->has_rinf = 0;
    for (int j = 0; j < n; j++) root->idx[root->n++] = j;
    item *stack[NPOOL + 4];
    int nst = 0, levels = 0;
    stack[nst++] = root;
    while (nst) {
        item *it = stack[--nst];
        /* a point at distance d > 0 from the vertex leaves the corner after
         * log2(1/d) < 1100 levels; more means a broken invariant */
        if (++levels > 4 * 1100)
            return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop eval: subdivision did not terminate");
        if (build_adj(&it->L, &w->A))
            return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop eval: patch vertex of degree > %d", LP_MAXDEG);
        int rc = 0;
        if (corners_regular(&it->L, &w->A)) { /* only the root can be regular here */
            int id[LCEM_BS_NLOCAL];
            if (lattice_walk(&it->L, &w->A, id))
                return lcem_error_set(err, LCEM_ERR_INTERNAL, "loop eval: regular patch is not a lattice patch");
            for (int j = 0; j < it->n; j++) {
                out oo = *o;
                oo.rinf = it->has_rinf ? it->rinf : NULL;
                eval_regular(&it->L, id, &w->q[it->idx[j]], it->idx[j], &oo);
            }
        } else {
            rc = corner_points(w, it, K, o, err);
            if (!rc && it->n) rc = step(w, it, stack, &nst, K, o, err);
        }
        it->inuse = 0;
        if (rc) return rc;
    }
    return 0;
}

int lcem_loop_eval_batch(const lcem_loop_patch *p, int n, const double *xi, double *N, double *dN, double *d2N,
                         lcem_error *err)
{
    if (n <= 0) return 0;
    const int K = p->nctrl;
    out o = {.K = K, .N = N, .dN = dN, .d2N = d2N, .rinf = NULL};
    if (p->regular) {
        for (int j = 0; j < n; j++) {
            pt q = {.J = {1, 0, 0, 1}};
            int rc = check_point(xi[2 * j], xi[2 * j + 1], q.b, err);
            if (rc) return rc;
            eval_direct(&q, j, &o);
        }
        return 0;
    }
    work *w = calloc(1, sizeof *w);
    size_t rows = (size_t)LP_MAXV * K;
    double *buf = malloc(sizeof(double) * (rows * (NPOOL + 2) + (size_t)NPOOL * K));
    int *ibuf = malloc(sizeof(int) * (size_t)n * NPOOL);
    pt *q = malloc(sizeof(pt) * (size_t)n);
    signed char *cls = malloc((size_t)n);
    int rc = 0;
    if (!w || !buf || !ibuf || !q || !cls) {
        rc = lcem_error_set(err, LCEM_ERR_NOMEM, "loop eval: out of memory for %d points", n);
        goto done;
    }
    for (int i = 0; i < NPOOL; i++) {
        w->pool[i].L.M = buf + rows * i;
        w->pool[i].rinf = buf + rows * (NPOOL + 2) + (size_t)K * i;
        w->pool[i].idx = ibuf + (size_t)n * i;
    }
    w->F.M = buf + rows * NPOOL;
    w->R.M = buf + rows * (NPOOL + 1);
    w->q = q;
    w->cls = cls;
    for (int j = 0; j < n && !rc; j++) {
        q[j] = (pt){.J = {1, 0, 0, 1}};
        rc = check_point(xi[2 * j], xi[2 * j + 1], q[j].b, err);
    }
    if (!rc) rc = run(p, w, &o, n, err);
done:
    free(w);
    free(buf);
    free(ibuf);
    free(q);
    free(cls);
    return rc;
}

int lcem_loop_eval(const lcem_loop_patch *p, double xi1, double xi2, double *N, double (*dN)[2], double (*d2N)[3],
                   lcem_error *err)
{
    const double xi[2] = {xi1, xi2};
    return lcem_loop_eval_batch(p, 1, xi, N, dN ? &dN[0][0] : NULL, d2N ? &d2N[0][0] : NULL, err);
}

int lcem_loop_limit_mask(const lcem_trimesh *m, int v, double *w, double *t1, double *t2, lcem_error *err)
{
    if (v < 0 || v >= m->nv)
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop limit: vertex %d outside 0..%d", v, m->nv - 1);
    if (m->on_boundary[v])
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop limit: vertex %d lies on the boundary of the control net",
                              v);
    int n = m->valence[v];
    double chi = lcem_loop_chi(n);
    if (w) {
        w[0] = 1 - n * chi;
        for (int k = 0; k < n; k++) w[1 + k] = chi;
    }
    for (int k = 0; k < n; k++) {
        if (t1) t1[k] = cos(2 * M_PI * k / n);
        if (t2) t2[k] = sin(2 * M_PI * k / n);
    }
    return n;
}
