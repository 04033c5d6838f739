/* Slow, obviously-correct reference for the MPC QP (tests and the benchmark
 * peer): condense the dynamics into the inputs U = [u_0; ...; u_{N-1}],
 * then solve the dense box-constrained QP  min 1/2 U^T H U + f^T U,
 * lb <= U <= ub, by projected gradient to convergence followed by an exact
 * solve on the detected active set (Cholesky of the free block), with the
 * KKT conditions checked. Allocates; not for the control loop. */
#ifndef GAIT_TEST_DENSE_QP_H
#define GAIT_TEST_DENSE_QP_H

#include <stddef.h>

typedef struct dense_ocp {
    size_t nx, nu, N;
    const double *const *A, *const *B, *const *b;           /* per stage k < N */
    const double *const *Q, *const *S, *const *R, *const *q, *const *r; /* k <= N (S, R, r: k < N) */
    const double *lb, *ub;                                  /* N * nu, may be NULL */
} dense_ocp;

/* Condensed H (NU x NU), f (NU) for initial state x0, NU = N nu. */
int dense_condense(const dense_ocp *p, const double *x0, double *H, double *f);
/* Unconstrained minimiser of the condensed QP by Cholesky: U = -H^-1 f. */
int dense_solve_unconstrained(size_t n, const double *H, const double *f, double *U);
/* Box QP to high accuracy; returns the KKT residual (inf norm) of U. */
double dense_solve_box(size_t n, const double *H, const double *f, const double *lb,
                       const double *ub, double *U);
/* KKT residual of U for the box QP (projected gradient norm). */
double dense_kkt_residual(size_t n, const double *H, const double *f, const double *lb,
                          const double *ub, const double *U);

#endif
