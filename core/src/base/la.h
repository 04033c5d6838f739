/* Small dense linear algebra for the hot kernels (dynamics, MPC, matching).
 *
 * Hand-written on purpose: these run inside allocation-free loops on
 * matrices of at most a few dozen rows, where a call into LAPACK costs more
 * than the arithmetic. Everything is row-major, caller-owned memory, no
 * allocation. Non-hot code (set-up, eigenproblems, fitting) uses LAPACKE or
 * OpenCV instead.
 */
#ifndef GAIT_BASE_LA_H
#define GAIT_BASE_LA_H

#include <stddef.h>

/* y = A x, A is m x n. */
void gait_la_gemv(size_t m, size_t n, const double *A, const double *x, double *y);
/* y += alpha A x */
void gait_la_gemv_acc(size_t m, size_t n, double alpha, const double *A, const double *x, double *y);
/* y = A^T x, A is m x n, y has n entries. */
void gait_la_gemv_t(size_t m, size_t n, const double *A, const double *x, double *y);
/* C = A B: A m x k, B k x n, C m x n (C must not alias A or B). */
void gait_la_gemm(size_t m, size_t k, size_t n, const double *A, const double *B, double *C);
/* C = A^T B: A k x m, B k x n, C m x n. */
void gait_la_gemm_tn(size_t m, size_t k, size_t n, const double *A, const double *B, double *C);
/* C = A B^T: A m x k, B n x k, C m x n. */
void gait_la_gemm_nt(size_t m, size_t k, size_t n, const double *A, const double *B, double *C);

/* In-place Cholesky A = L L^T of an n x n SPD matrix (lower triangle holds
 * L, the strict upper triangle is left as is). Returns 0, or -1 when a pivot
 * is not positive (A not positive definite). */
int gait_la_chol(size_t n, double *A);
/* Solve L L^T x = b in place (b becomes x), L from gait_la_chol. */
void gait_la_chol_solve(size_t n, const double *L, double *b);
/* Solve for nrhs right-hand sides stored as columns of the n x nrhs B. */
void gait_la_chol_solve_mat(size_t n, size_t nrhs, const double *L, double *B);

/* In-place LU with partial pivoting; piv has n entries. Returns 0, or -1
 * when a pivot is exactly zero. */
int gait_la_lu(size_t n, double *A, int *piv);
void gait_la_lu_solve(size_t n, const double *LU, const int *piv, double *b);

double gait_la_dot(size_t n, const double *a, const double *b);
double gait_la_norm2(size_t n, const double *a);
/* Largest |a_i - b_i| / max(|a_i|, |b_i|, floor). */
double gait_la_max_rel_diff(size_t n, const double *a, const double *b, double floor);

/* Median of v[0..n) (the mean of the two middle values when n is even; NaN
 * for n = 0); v is reordered. By selection, O(n) on average. */
double gait_la_median(double *v, size_t n);

#endif
