/*
 * tests/plugins/test_relaxed.c - the `relaxed` term (22) against an
 * independent brute-force minimisation over a3, and against `unconstrained`
 * (25):
 *
 *     test_relaxed RELAXED.so UNCONSTRAINED.so           (the checks)
 *     test_relaxed --table RELAXED.so UNCONSTRAINED.so   (docs/energies.md, "relaxed")
 *
 * The brute force knows nothing of the plugin's reduction: for a packed C it
 * builds Fbar = [[U11, U12], [0, U22], [0, 0]] (U the Cholesky factor,
 * U^T U = C), the 3x3 F = [Fbar | a3] with a3 = (t1, t2, 1/J), J = U11 U22,
 * so that det F = 1, takes the eigenvalues of F^T F by Jacobi rotations and
 * evaluates (16), k [lam1^2/a + lam2^2 + lam3^2 - beta n0.C n0] with the 3-D
 * C; then minimises over (t1, t2) on a grid over the disc that must hold the
 * minimiser (|T|^2 <= a alpha (tr C + 1/det C)), refined around the best
 * node until the spacing is 1e-13 of the disc.  In the nematic reference it
 * minimises at C' = g0 C g0 and at g0 g0 and subtracts.
 *
 * Checks, at random C over all three branches, for several (a, beta, n0)
 * and both references, with smoothing 0 (the exact energy):
 *   - |W_relaxed - W_bruteforce| <= 1e-11 k (1 + |W|);
 *   - the minimiser: the `shear` field J |T| against the brute-force |T| J,
 *     in the tilted branch away from its ends;
 *   - W_relaxed <= W_unconstrained everywhere (a minimum over a larger set),
 *     to round-off; equal where lam1 > sqrt(a) lam3 (planar branch), below it
 *     elsewhere;
 *   - (24) is not the condition: points where (24) holds strictly and the
 *     transverse shear still lowers the energy, e.g. C = 1.1 I, by exactly
 *     k (lam3 - lam1/sqrt(a))^2;
 *   - C = I (isotropic reference): W_unconstrained - W_relaxed = k (1 - a^(-1/2))^2;
 *   - with the default smoothing: 0 <= W_0 - W_eps <= k alpha eps.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcem/energy.h"
#include "lcem/plugin.h"
#include "lcem/tensor2.h"
#include "test_util.h"

#define PI 3.14159265358979323846

static uint64_t rng = 0x5eed2013u;

/* splitmix64 */
static double urand(void)
{
    uint64_t z = (rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double)(z >> 11) * 0x1.0p-53;
}

/* ---- the material and its brute-force relaxation ------------------------ */

typedef struct material {
    double mu_t, a, beta, n[2];
    int nematic;
} material;

static double mat_k(const material *m) { return 0.5 * m->mu_t * cbrt(m->a); }
static double mat_alpha(const material *m) { return 1.0 - 1.0 / m->a; }

/* Eigenvalues of a symmetric 3x3 matrix by cyclic Jacobi rotations, sorted
 * descending. */
static void eig3(const double S[3][3], double ev[3])
{
    double A[3][3];
    memcpy(A, S, sizeof A);
    for (int sweep = 0; sweep < 50; sweep++) {
        const double off = A[0][1] * A[0][1] + A[0][2] * A[0][2] + A[1][2] * A[1][2];
        const double dia = A[0][0] * A[0][0] + A[1][1] * A[1][1] + A[2][2] * A[2][2];
        if (off <= 1e-36 * dia) break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                if (A[p][q] == 0.0) continue;
                const double th = 0.5 * atan2(2.0 * A[p][q], A[q][q] - A[p][p]);
                const double c = cos(th), s = sin(th);
                for (int k = 0; k < 3; k++) { /* A <- A G */
                    const double akp = A[k][p], akq = A[k][q];
                    A[k][p] = c * akp - s * akq, A[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) { /* A <- G^T A */
                    const double apk = A[p][k], aqk = A[q][k];
                    A[p][k] = c * apk - s * aqk, A[q][k] = s * apk + c * aqk;
                }
            }
    }
    for (int i = 0; i < 3; i++) ev[i] = A[i][i];
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (ev[j] > ev[i]) {
                const double t = ev[i];
                ev[i] = ev[j], ev[j] = t;
            }
}

/* (16) at F = [Fbar | (t1, t2, 1/J)], Fbar from the Cholesky factor of c. */
static double w16(const material *m, const double U[3], double t1, double t2)
{
    const double J = U[0] * U[2];
    const double F[3][3] = {{U[0], U[1], t1}, {0.0, U[2], t2}, {0.0, 0.0, 1.0 / J}};
    double C[3][3], ev[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) C[i][j] = F[0][i] * F[0][j] + F[1][i] * F[1][j] + F[2][i] * F[2][j];
    eig3(C, ev);
    const double *n = m->n;
    const double nCn = C[0][0] * n[0] * n[0] + 2.0 * C[0][1] * n[0] * n[1] + C[1][1] * n[1] * n[1];
    return mat_k(m) * (ev[0] / m->a + ev[1] + ev[2] - m->beta * nCn);
}

/* min over a3 of (16) at the (effective) tensor c, by grid refinement; the
 * minimiser's |T| J in *shear. */
static double brute_min(const material *m, const double c[3], double *shear)
{
    double U[3];
    U[0] = sqrt(c[0]), U[1] = c[2] / U[0], U[2] = sqrt(c[1] - U[1] * U[1]);
    const double J = U[0] * U[2];
    const double R = sqrt(m->a * mat_alpha(m) * (c[0] + c[1] + 1.0 / (J * J))) + 1e-3;
    double best = INFINITY, b1 = 0.0, b2 = 0.0, h = R / 30.0;
    for (int i = -30; i <= 30; i++)
        for (int j = -30; j <= 30; j++) {
            if (i * i + j * j > 900) continue;
            const double w = w16(m, U, i * h, j * h);
            if (w < best) best = w, b1 = i * h, b2 = j * h;
        }
    while (h > 1e-13 * R) {
        const double c1 = b1, c2 = b2;
        h *= 0.4;
        for (int i = -5; i <= 5; i++)
            for (int j = -5; j <= 5; j++) {
                const double w = w16(m, U, c1 + i * h, c2 + j * h);
                if (w < best) best = w, b1 = c1 + i * h, b2 = c2 + j * h;
            }
    }
    if (shear) *shear = hypot(b1, b2) * J;
    return best;
}

/* g C g with g = s (I + r n n^T), written out as 2x2 products. */
static void sandwich_g(const material *m, double s, double r, const double c[3], double cp[3])
{
    const double *n = m->n;
    const double g[2][2] = {{s * (1 + r * n[0] * n[0]), s * r * n[0] * n[1]},
                            {s * r * n[0] * n[1], s * (1 + r * n[1] * n[1])}};
    const double C[2][2] = {{c[0], c[2]}, {c[2], c[1]}};
    double GC[2][2], P[2][2];
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) GC[i][j] = g[i][0] * C[0][j] + g[i][1] * C[1][j];
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) P[i][j] = GC[i][0] * g[0][j] + GC[i][1] * g[1][j];
    cp[0] = P[0][0], cp[1] = P[1][1], cp[2] = 0.5 * (P[0][1] + P[1][0]);
}

/* g0 C g0, g0 = a^(-1/6) (I + (a^(1/2) - 1) n n^T) */
static void sandwich(const material *m, const double c[3], double cp[3])
{
    sandwich_g(m, pow(m->a, -1.0 / 6.0), sqrt(m->a) - 1.0, c, cp);
}

static void effective(const material *m, const double c[3], double cp[3])
{
    if (m->nematic) sandwich(m, c, cp);
    else memcpy(cp, c, 3 * sizeof *c);
}

/* W2D (22) by brute force in the material's reference state. */
static double brute_w(const material *m, const double c[3], double *shear)
{
    static const double I[3] = {1.0, 1.0, 0.0};
    double cp[3], gg[3];
    effective(m, c, cp);
    const double w = brute_min(m, cp, shear);
    if (!m->nematic) return w;
    sandwich(m, I, gg);
    return w - brute_min(m, gg, NULL);
}

/* ---- the plugins ---------------------------------------------------------- */

static const lcem_energy_ops *load(const char *path)
{
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    void *sym = h ? dlsym(h, LCEM_PLUGIN_ENTRY_SYMBOL) : NULL;
    lcem_plugin_entry_fn entry;
    if (!sym) {
        fprintf(stderr, "test_relaxed: cannot load %s: %s\n", path, dlerror());
        return NULL;
    }
    memcpy(&entry, &sym, sizeof entry);
    const lcem_plugin_info *info = entry();
    if (!info || info->kind != LCEM_PLUGIN_ENERGY || info->kind_abi != LCEM_ENERGY_ABI_VERSION) return NULL;
    return info->ops;
}

typedef struct term {
    const lcem_energy_ops *ops;
    void *state;
    int nf; /* fields per point */
    int of_branch, of_tilt, of_shear;
} term;

static int field_at(const lcem_energy_ops *ops, const char *name, int *stride)
{
    int off = -1, st = 0;
    for (size_t f = 0; f < ops->n_fields; f++) {
        if (!strcmp(ops->fields[f].name, name)) off = st;
        st += ops->fields[f].ncomp;
    }
    *stride = st;
    return off;
}

/* Parameters by key, so the order of the schema does not matter here. */
static int term_open(term *t, const lcem_energy_ops *ops, const material *m, double eps)
{
    lcem_param_value v[16];
    lcem_error err;
    memset(v, 0, sizeof v);
    memset(t, 0, sizeof *t);
    if (!ops || ops->n_params > 16) return -1;
    for (size_t i = 0; i < ops->n_params; i++) {
        const char *key = ops->params[i].key;
        if (!strcmp(key, "mu_t")) v[i].r = m->mu_t;
        else if (!strcmp(key, "a")) v[i].r = m->a;
        else if (!strcmp(key, "beta")) v[i].r = m->beta;
        else if (!strcmp(key, "n0")) v[i].v[0] = m->n[0], v[i].v[1] = m->n[1];
        else if (!strcmp(key, "reference")) v[i].i = m->nematic, v[i].s = m->nematic ? "nematic" : "isotropic";
        else if (!strcmp(key, "smoothing")) v[i].r = eps;
        else return -1;
    }
    lcem_error_clear(&err);
    if (ops->create(&t->state, v, &err) != 0) {
        fprintf(stderr, "test_relaxed: %s: %s\n", ops->name, err.msg);
        return -1;
    }
    t->ops = ops;
    t->of_branch = field_at(ops, "branch", &t->nf);
    t->of_tilt = field_at(ops, "director_tilt", &t->nf);
    t->of_shear = field_at(ops, "shear", &t->nf);
    return 0;
}

static void term_close(term *t)
{
    if (t->state) t->ops->destroy(t->state);
    t->state = NULL;
}

/* W at one packed C; fields (if fl) with F = the Cholesky Fbar. */
static double term_w(const term *t, const double c[3], double *fl)
{
    double w = NAN, F[6] = {0};
    lcem_error err;
    lcem_qp_data in = {.n = 1, .nin = 3, .u = c, .F = F};
    lcem_qp_out out = {.w = &w};
    lcem_error_clear(&err);
    if (t->ops->eval(t->state, &in, &out, &err) != 0) return NAN;
    if (fl && t->nf <= 16) {
        F[0] = sqrt(c[0]), F[3] = c[2] / F[0], F[4] = sqrt(c[1] - F[3] * F[3]);
        if (t->ops->eval_fields(t->state, &in, fl, &err) != 0) return NAN;
    }
    return w;
}

/* C = Q diag(l1^2, l2^2) Q^T, Q the rotation by th. */
static void c_of(double l1, double l2, double th, double c[3])
{
    const double cs = cos(th), sn = sin(th), m1 = l1 * l1, m2 = l2 * l2;
    c[0] = m1 * cs * cs + m2 * sn * sn;
    c[1] = m1 * sn * sn + m2 * cs * cs;
    c[2] = (m1 - m2) * cs * sn;
}

/* ---- the checks ----------------------------------------------------------- */

typedef struct tally {
    int n, branch[3], strict24_lowered;
    double err_bf, err_shear, gap_planar, max_gap;
} tally;

static void check_point(const term *rel, const term *unc, const material *m, const double c[3], tally *ty)
{
    const double k = mat_k(m);
    double fl[16], cp[3], l1s, l2s, e[2], shear_bf;
    const double wr = term_w(rel, c, fl), wu = term_w(unc, c, NULL);
    const double wb = brute_w(m, c, &shear_bf);
    effective(m, c, cp);
    lcem_sym2_eig(cp, &l1s, &l2s, e);
    const double lam1 = sqrt(l1s), lam3 = 1.0 / sqrt(lcem_sym2_det(cp));
    const double onset = lam1 / (sqrt(m->a) * lam3); /* > 1: planar */
    const int b = (int)fl[rel->of_branch];
    CHECK(isfinite(wr) && isfinite(wu) && isfinite(wb));
    CHECK(b >= 0 && b <= 2);
    if (b >= 0 && b <= 2) ty->branch[b]++;
    ty->n++;
    /* against the brute force */
    const double dbf = fabs(wr - wb);
    ty->err_bf = fmax(ty->err_bf, dbf / (k * (1.0 + fabs(wb))));
    CHECK_ABS(wr, wb, 1e-11 * k * (1.0 + fabs(wb)));
    /* the minimiser, where it is well conditioned */
    if (b == 1 && onset < 1.0 - 1e-2 && onset * m->a > 1.0 + 1e-2) {
        ty->err_shear = fmax(ty->err_shear, fabs(fl[rel->of_shear] - shear_bf));
        CHECK_ABS(fl[rel->of_shear], shear_bf, 1e-6 * (1.0 + shear_bf));
    }
    /* a minimum over more a3 than (25) uses */
    const double scale = 1e-13 * k * (1.0 + fabs(wu));
    CHECK(wr <= wu + scale);
    if (onset > 1.0 + 1e-9) {
        ty->gap_planar = fmax(ty->gap_planar, fabs(wu - wr) / (k * (1.0 + fabs(wu))));
        CHECK_ABS(wr, wu, scale);
    } else if (onset < 1.0 - 1e-6) {
        const double psi = (b == 1) ? pow(lam3 - lam1 / sqrt(m->a), 2) : NAN;
        CHECK(wu - wr > 0.0);
        if (b == 1) CHECK_ABS(wu - wr, k * psi, 1e-12 * k * (1.0 + fabs(wu)));
        ty->max_gap = fmax(ty->max_gap, (wu - wr) / k);
        if (sqrt(l1s) * l2s > 1.0 + 1e-6 && wu - wr > 1e-9 * k) ty->strict24_lowered++;
    }
}

static void check_material(const lcem_energy_ops *orel, const lcem_energy_ops *ounc, const material *m, int npts)
{
    term rel, unc;
    tally ty = {0};
    CHECK(term_open(&rel, orel, m, 0.0) == 0);
    CHECK(term_open(&unc, ounc, m, 0.0) == 0);
    if (!rel.state || !unc.state || rel.of_branch < 0 || rel.of_shear < 0) {
        CHECK(!"relaxed: terms or fields missing");
        return;
    }
    for (int i = 0; i < npts; i++) {
        double c[3], cp[3];
        /* stretches exp(U(-0.6, 0.6)) of the tensor W is evaluated at:
         * compression (director along N), the tilted soft range and taut
         * stretch (planar) all occur; in the nematic reference C =
         * g0^-1 C' g0^-1, g0^-1 = a^(1/6) (I + (a^(-1/2) - 1) n n^T) */
        c_of(exp(1.2 * urand() - 0.6), exp(1.2 * urand() - 0.6), PI * urand(), cp);
        if (m->nematic) sandwich_g(m, pow(m->a, 1.0 / 6.0), 1.0 / sqrt(m->a) - 1.0, cp, c);
        else memcpy(c, cp, sizeof c);
        check_point(&rel, &unc, m, c, &ty);
    }
    printf("a = %-4g beta = %-4g n0 = (%+.3f, %+.3f) %-9s: %d points (planar %d, tilted %d, normal %d); "
           "|W - W_bf| / k(1+|W|) <= %.1e, |shear - shear_bf| <= %.1e, planar |W - W25| / k(1+|W|) <= %.1e, "
           "max (W25 - W)/k = %.4f; (24) strict yet lowered: %d\n",
           m->a, m->beta, m->n[0], m->n[1], m->nematic ? "nematic" : "isotropic", ty.n, ty.branch[0],
           ty.branch[1], ty.branch[2], ty.err_bf, ty.err_shear, ty.gap_planar, ty.max_gap, ty.strict24_lowered);
    /* every branch was exercised */
    CHECK(ty.branch[0] >= npts / 20 && ty.branch[1] >= npts / 20 && ty.branch[2] >= npts / 20);
    if (m->a >= 2.0) CHECK(ty.strict24_lowered > 0); /* the tilted range is narrow for a near 1 */
    term_close(&rel), term_close(&unc);
}

/* Named points with closed-form gaps, and the smoothing bound. */
static void check_special(const lcem_energy_ops *orel, const lcem_energy_ops *ounc)
{
    const material m = {.mu_t = 7.937, .a = 2.0, .beta = 0.05, .n = {0.0, 1.0}, .nematic = 0};
    const double k = mat_k(&m), al = mat_alpha(&m);
    term rel, unc;
    CHECK(term_open(&rel, orel, &m, 0.0) == 0 && term_open(&unc, ounc, &m, 0.0) == 0);
    if (!rel.state || !unc.state) return;
    static const double I[3] = {1, 1, 0}, I11[3] = {1.1, 1.1, 0};
    /* C = I: tilted, W25 - W = k (1 - a^(-1/2))^2 */
    const double g_id = term_w(&unc, I, NULL) - term_w(&rel, I, NULL);
    CHECK_ABS(g_id, k * pow(1.0 - 1.0 / sqrt(m.a), 2), 1e-13 * k);
    /* C = 1.1 I: (24) holds strictly (lam1 lam2^2 = 1.1^1.5 > 1), yet the
     * director tilts: lam1 = 1.1^(1/2) < sqrt(2)/1.1 = sqrt(a) lam3 */
    const double g11 = term_w(&unc, I11, NULL) - term_w(&rel, I11, NULL);
    CHECK_ABS(g11, k * pow(1.0 / 1.1 - sqrt(1.1 / m.a), 2), 1e-13 * k);
    CHECK(g11 > 0.02 * k);
    printf("C = I: W25 - W = %.6f J/m^2 = k (1 - a^-1/2)^2; C = 1.1 I ((24) strict): W25 - W = %.6f J/m^2\n",
           g_id, g11);
    /* 0 <= W_0 - W_eps <= k alpha eps at the default eps, C = I and around it */
    term rs;
    const double eps = 1e-8;
    CHECK(term_open(&rs, orel, &m, eps) == 0);
    if (rs.state) {
        for (int i = 0; i < 200; i++) {
            double c[3];
            c_of(1.0 + 1e-6 * (2 * urand() - 1), 1.0 + 1e-6 * (2 * urand() - 1), PI * urand(), c);
            if (i == 0) memcpy(c, I, sizeof I);
            const double d = term_w(&rel, c, NULL) - term_w(&rs, c, NULL);
            CHECK(d >= -1e-15 * k && d <= k * al * eps * (1 + 1e-6));
        }
        term_close(&rs);
    }
    term_close(&rel), term_close(&unc);
}

/* ---- the table of docs/energies.md ------------------------------------- */

static const char *const bname[3] = {"planar", "tilted", "normal"};

static void print_table(const lcem_energy_ops *orel, const lcem_energy_ops *ounc)
{
    static const struct {
        const char *name;
        double F[2][2]; /* x = F X in the plane */
    } defs[] = {
        {"identity", {{1, 0}, {0, 1}}},
        {"simple shear 0.01", {{1, 0.01}, {0, 1}}},
        {"simple shear 0.05", {{1, 0.05}, {0, 1}}},
        {"simple shear 0.1", {{1, 0.1}, {0, 1}}},
        {"simple shear 0.2", {{1, 0.2}, {0, 1}}},
        {"simple shear 0.3", {{1, 0.3}, {0, 1}}},
        {"uniaxial 1.1 along n0 (X2)", {{1, 0}, {0, 1.1}}},
        {"uniaxial 1.1 across n0 (X1)", {{1.1, 0}, {0, 1}}},
        {"uniaxial 0.99 along n0 (X2)", {{1, 0}, {0, 0.99}}},
        {"uniaxial 0.95 along n0 (X2)", {{1, 0}, {0, 0.95}}},
        {"uniaxial 0.95 across n0 (X1)", {{0.95, 0}, {0, 1}}},
        {"equibiaxial 1.05", {{1.05, 0}, {0, 1.05}}},
        {"equibiaxial 0.95", {{0.95, 0}, {0, 0.95}}},
        {"uniaxial 1.5 along n0 (X2)", {{1, 0}, {0, 1.5}}},
    };
    const int nd = sizeof defs / sizeof defs[0];
    for (int ref = 0; ref < 2; ref++) {
        const material m = {.mu_t = 7.937, .a = 2.0, .beta = 0.05, .n = {0.0, 1.0}, .nematic = ref};
        term rel, unc;
        if (term_open(&rel, orel, &m, 0.0) != 0 || term_open(&unc, ounc, &m, 0.0) != 0) return;
        printf("\n%s reference (mu_t = %g N/m, a = %g, beta = %g, n0 = (0, 1), smoothing = 0; "
               "k = %.6f N/m), W2D in J/m^2:\n\n",
               ref ? "Nematic" : "Isotropic", m.mu_t, m.a, m.beta, mat_k(&m));
        printf("| deformation | unconstrained (25) | relaxed (22) | lowered by | by brute force | "
               "branch | director tilt (deg) | shear J\\|T\\| |\n");
        printf("|---|---:|---:|---:|---:|---|---:|---:|\n");
        for (int i = 0; i < nd; i++) {
            const double(*F)[2] = defs[i].F;
            const double c[3] = {F[0][0] * F[0][0] + F[1][0] * F[1][0], F[0][1] * F[0][1] + F[1][1] * F[1][1],
                                 F[0][0] * F[0][1] + F[1][0] * F[1][1]};
            double fl[16];
            const double wr = term_w(&rel, c, fl), wu = term_w(&unc, c, NULL), wb = brute_w(&m, c, NULL);
            const int b = (int)fl[rel.of_branch];
            double v[4] = {wu, wr, wu - wr, wb};
            for (int j = 0; j < 4; j++) v[j] = fabs(v[j]) < 5e-7 ? 0.0 : v[j]; /* no "-0.000000" */
            printf("| %s | %.6f | %.6f | %.6f | %.6f | %s | %.2f | %.4f |\n", defs[i].name, v[0], v[1], v[2], v[3],
                   b >= 0 && b <= 2 ? bname[b] : "?", fl[rel.of_tilt] * 180.0 / PI, fl[rel.of_shear]);
            CHECK_ABS(wr, wb, 1e-11 * mat_k(&m) * (1.0 + fabs(wb))); /* the table shows checked numbers */
        }
        term_close(&rel), term_close(&unc);
    }
}

/* The gap at C = I, and two points showing that (24) is neither sufficient
 * nor necessary for (25) = (22). */
static void print_facts(const lcem_energy_ops *orel, const lcem_energy_ops *ounc)
{
    const material m = {.mu_t = 7.937, .a = 2.0, .beta = 0.05, .n = {0.0, 1.0}};
    const double k = mat_k(&m), gap = k * pow(1 - 1 / sqrt(m.a), 2);
    static const double I[3] = {1, 1, 0};
    term rel, unc;
    if (term_open(&rel, orel, &m, 0.0) != 0 || term_open(&unc, ounc, &m, 0.0) != 0) return;
    printf("\nAt C = I in the isotropic reference the gap is k (1 - a^(-1/2))^2 = %.6f J/m^2 (%.2f %% of (25)'s "
           "W2D(I)), times l1 l2 = 10 mm x 4 mm: %.4f x 10^-6 N m.\n",
           gap, 100.0 * gap / term_w(&unc, I, NULL), gap * 40e-6 * 1e6);
    static const struct {
        double l1, l2;
    } ex[] = {{sqrt(1.1), sqrt(1.1)}, {2.0, 0.6}};
    for (int i = 0; i < 2; i++) {
        double c[3], fl[16];
        c_of(ex[i].l1, ex[i].l2, 0.0, c);
        const double l3 = 1.0 / (ex[i].l1 * ex[i].l2), wr = term_w(&rel, c, fl), wu = term_w(&unc, c, NULL);
        const int b = (int)fl[rel.of_branch];
        printf("\nlam1 = %.6f, lam2 = %.6f (isotropic reference): lam3 = %.6f, (24) %s (lam1 lam2^2 = %.6f), "
               "sqrt(a) lam3 = %.6f: branch %s, W25 - W = %.6f J/m^2 (brute force %.6f).\n",
               ex[i].l1, ex[i].l2, l3, ex[i].l1 * ex[i].l2 * ex[i].l2 > 1.0 ? "holds" : "fails",
               ex[i].l1 * ex[i].l2 * ex[i].l2, sqrt(m.a) * l3, b >= 0 && b <= 2 ? bname[b] : "?", wu - wr,
               wu - brute_w(&m, c, NULL));
    }
    term_close(&rel), term_close(&unc);
}

int main(int argc, char **argv)
{
    int table = argc > 1 && !strcmp(argv[1], "--table");
    if (argc != 3 + table) {
        fprintf(stderr, "usage: test_relaxed [--table] RELAXED.so UNCONSTRAINED.so\n");
        return 77;
    }
    const lcem_energy_ops *rel = load(argv[1 + table]), *unc = load(argv[2 + table]);
    CHECK(rel && unc && !strcmp(rel->name, "relaxed") && !strcmp(unc->name, "unconstrained"));
    if (!rel || !unc || strcmp(rel->name, "relaxed") || strcmp(unc->name, "unconstrained"))
        return test_summary("test_relaxed");
    if (table) {
        print_table(rel, unc);
        print_facts(rel, unc);
        return test_failures_ ? 1 : 0;
    }
    static const double as[3] = {2.0, 1.3, 5.0}, bs[3] = {0.05, 0.2, 0.0};
    for (int i = 0; i < 3; i++)
        for (int ref = 0; ref < 2; ref++) {
            const double th = i == 0 ? 0.5 * PI : PI * urand();
            const material m = {.mu_t = 7.937, .a = as[i], .beta = bs[i], .n = {cos(th), sin(th)}, .nematic = ref};
            check_material(rel, unc, &m, 200);
        }
    check_special(rel, unc);
    return test_summary("test_relaxed");
}
