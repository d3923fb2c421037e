/*
 * core/fem/dense.h - small dense linear algebra the core needs in its inner
 * loops and set-up: symmetric eigen-decomposition (cyclic Jacobi, accurate
 * for the <= 15 x 15 kernel Hessians), projection onto the positive
 * semidefinite cone, and a banded Cholesky solve for boundary fits.
 */
#ifndef LCEM_DENSE_H
#define LCEM_DENSE_H

/* Eigen-decomposition of the symmetric n x n row-major matrix A (destroyed):
 * eigenvalues in lam[n], eigenvectors as columns of V (n x n row-major). */
void lcem_dense_symeig(int n, double *A, double *lam, double *V);

/* Replace symmetric A (n x n) by its positive semidefinite part
 * V max(lam, 0) V^T.  work: 3 n^2 + n doubles.  Returns the number of
 * negative eigenvalues found. */
int lcem_dense_psd_project(int n, double *A, double *work);

/* Banded Cholesky of a symmetric positive definite G = L L^T in place.
 * G: n x (bw + 1) lower band storage, G[i][k] = G(i, i - k).  Returns 0, or
 * the 1-based index of a non-positive pivot. */
int lcem_dense_band_cholesky(int n, int bw, double *G);
/* The same for a positive semidefinite G: an unknown whose pivot falls to
 * <= tol times its diagonal depends on the earlier ones; it is decoupled
 * (its row and column of the factor become the identity's) and flagged in
 * pinned[n].  Never fails for tol > 0 on a semidefinite G. */
int lcem_dense_band_cholesky_pinned(int n, int bw, double *G, double tol, int *pinned);
/* Solve L L^T y = r in place with the factor from lcem_dense_band_cholesky;
 * r: n x nrhs row-major. */
void lcem_dense_band_solve(int n, int bw, const double *L, int nrhs, double *r);

#endif
