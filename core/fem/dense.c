/* core/fem/dense.c - small dense kernels (see dense.h). */
#include "fem/dense.h"

#include <math.h>
#include <string.h>

void lcem_dense_symeig(int n, double *A, double *lam, double *V)
{
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) V[i * n + j] = i == j;
    for (int sweep = 0; sweep < 60; sweep++) {
        double off = 0, diag = 0;
        for (int i = 0; i < n; i++) {
            diag += A[i * n + i] * A[i * n + i];
            for (int j = i + 1; j < n; j++) off += A[i * n + j] * A[i * n + j];
        }
        if (off <= 1e-32 * diag || off == 0) break;
        for (int p = 0; p < n; p++)
            for (int q = p + 1; q < n; q++) {
                double apq = A[p * n + q];
                if (apq == 0) continue;
                double theta = (A[q * n + q] - A[p * n + p]) / (2 * apq);
                double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1));
                double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < n; k++) { /* A <- A J */
                    double akp = A[k * n + p], akq = A[k * n + q];
                    A[k * n + p] = c * akp - s * akq;
                    A[k * n + q] = s * akp + c * akq;
                }
                for (int k = 0; k < n; k++) { /* A <- J^T A */
                    double apk = A[p * n + k], aqk = A[q * n + k];
                    A[p * n + k] = c * apk - s * aqk;
                    A[q * n + k] = s * apk + c * aqk;
                }
                for (int k = 0; k < n; k++) {
                    double vkp = V[k * n + p], vkq = V[k * n + q];
                    V[k * n + p] = c * vkp - s * vkq;
                    V[k * n + q] = s * vkp + c * vkq;
                }
            }
    }
    for (int i = 0; i < n; i++) lam[i] = A[i * n + i];
}

int lcem_dense_psd_project(int n, double *A, double *work)
{
    double *B = work, *V = work + n * n, *lam = work + 2 * n * n;
    memcpy(B, A, sizeof(double) * (size_t)(n * n));
    lcem_dense_symeig(n, B, lam, V);
    int neg = 0;
    for (int i = 0; i < n; i++)
        if (lam[i] < 0) {
            neg++;
            lam[i] = 0;
        }
    if (!neg) return 0;
    for (int i = 0; i < n; i++)
        for (int j = i; j < n; j++) {
            double s = 0;
            for (int k = 0; k < n; k++) s += V[i * n + k] * lam[k] * V[j * n + k];
            A[i * n + j] = A[j * n + i] = s;
        }
    return neg;
}

int lcem_dense_band_cholesky(int n, int bw, double *G) { return lcem_dense_band_cholesky_pinned(n, bw, G, 0, NULL); }

int lcem_dense_band_cholesky_pinned(int n, int bw, double *G, double tol, int *pinned)
{
    const int w = bw + 1;
#define Gb(i, k) G[(size_t)(i) * w + (k)] /* entry (i, i-k) */
    for (int i = 0; i < n; i++) {
        if (pinned) pinned[i] = 0;
        double d0 = Gb(i, 0);
        int j0 = i - bw < 0 ? 0 : i - bw;
        for (int j = j0; j <= i; j++) {
            if (j < i && pinned && pinned[j]) { /* decoupled from pinned unknowns */
                Gb(i, i - j) = 0;
                continue;
            }
            double s = Gb(i, i - j);
            int k0 = i - bw < 0 ? 0 : i - bw;
            for (int k = k0; k < j; k++) s -= Gb(i, i - k) * Gb(j, j - k);
            if (j == i) {
                if (pinned && !(s > tol * d0)) { /* dependent on earlier unknowns: pin it */
                    pinned[i] = 1;
                    for (int k = j0; k < i; k++) Gb(i, i - k) = 0;
                    Gb(i, 0) = 1;
                    break;
                }
                if (!(s > 0)) return i + 1;
                Gb(i, 0) = sqrt(s);
            } else {
                Gb(i, i - j) = s / Gb(j, 0);
            }
        }
    }
#undef Gb
    return 0;
}

void lcem_dense_band_solve(int n, int bw, const double *L, int nrhs, double *r)
{
    const int w = bw + 1;
#define Lb(i, k) L[(size_t)(i) * w + (k)]
    for (int c = 0; c < nrhs; c++) {
        for (int i = 0; i < n; i++) { /* L y = r */
            double s = r[(size_t)i * nrhs + c];
            int k0 = i - bw < 0 ? 0 : i - bw;
            for (int k = k0; k < i; k++) s -= Lb(i, i - k) * r[(size_t)k * nrhs + c];
            r[(size_t)i * nrhs + c] = s / Lb(i, 0);
        }
        for (int i = n - 1; i >= 0; i--) { /* L^T x = y */
            double s = r[(size_t)i * nrhs + c];
            int k1 = i + bw > n - 1 ? n - 1 : i + bw;
            for (int k = i + 1; k <= k1; k++) s -= Lb(k, k - i) * r[(size_t)k * nrhs + c];
            r[(size_t)i * nrhs + c] = s / Lb(i, 0);
        }
    }
#undef Lb
}
