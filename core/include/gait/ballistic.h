/* gaitid core: ballistic reference trajectories in closed form.
 *
 * Ovchinnikov, Minh, Kovalenko, "Modeling human gait based on model
 * predictive control", equations (6) to (11). The single-support dynamics
 * linearised at z = 0, z' = 0 read
 *
 *     B z'' + g A z = C w                                          (6)
 *
 * and with w = 0 (ballistic motion) B z'' + g A z = 0 (7). The modal
 * transform z = R x (8), R from the generalised symmetric eigenproblem
 * (g A) r = lambda B r with R^T B R = I (LAPACKE_dsygv), decouples it into
 *
 *     x'' + Omega x = 0,   Omega = diag(lambda_i)                  (9)
 *
 * and each mode has the closed-form boundary-value solution (10), (11) as
 * corrected in the papers' README (the printed (10) swaps sin(w T) and
 * sin(w t)):
 *
 *     lambda = w^2 > 0:  x(t) = [x(T) sin(w t) + x(0) sin(w (T - t))] / sin(w T)
 *     lambda = -w^2 < 0: x(t) = [x(T) sh(w t) + x(0) sh(w (T - t))] / sh(w T)
 *     |w T| < 1e-2:      the same with sin(w s)/w replaced by its series
 *                        s - lambda s^3/6 + lambda^2 s^5/120 - lambda^3 s^7/5040
 *                        (truncation error below 1e-17 relative), so that
 *                        lambda -> 0 gives the straight line without 0/0.
 *
 * Where |sin(w_i T)| < GAIT_BALLISTIC_RESONANCE_TOL the boundary-value
 * problem has no unique solution (boundary data amplified by more than
 * 1/tol): gait_ballistic_solve reports GAIT_BALLISTIC_RESONANT and keeps its
 * previous solution.
 *
 * Lifecycle: _setup (eigenproblem, allocates), _solve (boundary-value
 * problem, no allocation), _eval (read the path), _cleanup (accepts NULL).
 */
#ifndef GAIT_BALLISTIC_H
#define GAIT_BALLISTIC_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GAIT_BALLISTIC_MAX_DOF 16
/* |sin(w T)| below this is treated as resonance (no unique solution). */
#define GAIT_BALLISTIC_RESONANCE_TOL 1e-6
/* |w T| below this uses the series form of sin(w s)/w, cos(w s). */
#define GAIT_BALLISTIC_SERIES_WT 1e-2

typedef enum gait_ballistic_status {
    GAIT_BALLISTIC_OK = 0,
    GAIT_BALLISTIC_RESONANT = 1, /* sin(w_i T) ~ 0 for some mode: no unique path */
    GAIT_BALLISTIC_UNSOLVED = 2  /* _solve has not succeeded yet */
} gait_ballistic_status;

typedef struct gait_ballistic gait_ballistic;

/* Modal decomposition of B z'' + g A z = 0 for n <= GAIT_BALLISTIC_MAX_DOF
 * coordinates. B0: n x n symmetric positive definite (the mass matrix at
 * z = 0), A0: n x n symmetric (potential energy Hessian over g), row-major;
 * g in m/s^2. GAIT_ESINGULAR when B0 is not positive definite. */
int gait_ballistic_setup(gait_ballistic **out, size_t n, const double *B0, const double *A0,
                         double g, gait_error *err);
void gait_ballistic_cleanup(gait_ballistic *b);

size_t gait_ballistic_n(const gait_ballistic *b);
/* lambda_i (the diagonal of Omega), ascending. */
const double *gait_ballistic_lambda(const gait_ballistic *b);
/* R, n x n row-major, column i is mode i; R^T B0 R = I. */
const double *gait_ballistic_modes(const gait_ballistic *b);
/* x = R^{-1} z = R^T B0 z. */
void gait_ballistic_to_modal(const gait_ballistic *b, const double *z, double *x);

/* Boundary-value problem z(0) = z0, z(T) = zT, T > 0 seconds. *status is
 * GAIT_BALLISTIC_OK or GAIT_BALLISTIC_RESONANT (then *resonant_mode, when
 * not NULL, names the mode and the previous solution is kept). Returns
 * GAIT_EINVAL / GAIT_ENONFINITE for bad arguments. No allocation. */
int gait_ballistic_solve(gait_ballistic *b, const double *z0, const double *zT, double T,
                         gait_ballistic_status *status, int *resonant_mode, gait_error *err);
gait_ballistic_status gait_ballistic_status_of(const gait_ballistic *b);
double gait_ballistic_T(const gait_ballistic *b);

/* The path at time t (any t, normally 0..T): modal x, x', x'' or joint
 * z, z', z'' (any output may be NULL). GAIT_ESTATE before a solve. */
int gait_ballistic_eval_modal(const gait_ballistic *b, double t, double *x, double *xd,
                              double *xdd);
int gait_ballistic_eval(const gait_ballistic *b, double t, double *z, double *zd, double *zdd);

#ifdef __cplusplus
}
#endif

#endif
