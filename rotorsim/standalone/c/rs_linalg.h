/* Dense linear algebra for the standalone rotor FMU: portable C99, no LAPACK.
 * Matrices are row-major unless a name says otherwise; no function allocates.
 * Part of rotorsim (MIT licence).
 */
#ifndef RS_LINALG_H
#define RS_LINALG_H

#include <stddef.h>

/* C (n x p) = A (n x m) B (m x p). C must not alias A or B. */
void rs_matmul(int n, int m, int p, const double* A, const double* B, double* C);
/* y (rows) = sum_c T[:, c] w[c] with T column-major (column c at T + c*rows): the step kernel. */
void rs_matvec_cols(int rows, int cols, const double* T, const double* w, double* y);
/* y += the same. */
void rs_matvec_cols_add(int rows, int cols, const double* T, const double* w, double* y);
/* y (rows) = A (rows x cols, row-major) x. */
void rs_matvec(int rows, int cols, const double* A, const double* x, double* y);
/* Max column sum of |A| (n x n). */
double rs_norm1(int n, const double* A);
/* exp(X) (n x n) by scaling and squaring of the degree-16 Taylor polynomial; work holds 5 n^2. */
void rs_expm(int n, const double* X, double* E, double* work);
/* LU with partial pivoting in place; returns 0, or k+1 if the pivot of column k is zero. */
int rs_lu(int n, double* A, int* piv);
/* Solve (LU) X = B in place, B n x nrhs row-major. */
void rs_lu_solve(int n, const double* LU, const int* piv, int nrhs, double* B);
/* Lower Cholesky factor in place (upper triangle left as is); returns 0, or k+1 if not positive definite. */
int rs_cholesky(int n, double* A);
/* Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations: A is destroyed, w gets the
 * eigenvalues in ascending order, V (n x n) the orthonormal eigenvectors as columns in that order. */
void rs_symmetric_eigen(int n, double* A, double* w, double* V);

#endif
