/* gaitid core: the structured QP of a linear time-varying MPC, solved by a
 * primal-dual interior-point method whose Newton steps are Riccati
 * recursions (the scheme of HPIPM, Frison & Diehl 2020), in a workspace
 * created once.
 *
 *   min  sum_{k<N} 1/2 [u;x]_k^T [R_k S_k; S_k^T Q_k] [u;x]_k + r_k^T u_k + q_k^T x_k
 *        + 1/2 x_N^T Q_N x_N + q_N^T x_N
 *   s.t. x_{k+1} = A_k x_k + B_k u_k + b_k,   x_0 given,
 *        lbu_k <= u_k <= ubu_k                  (box, +-INFINITY = none)
 *        lg_k <= D_k x_k + E_k u_k <= ug_k      (ng general rows, optional;
 *                                                e.g. torque-rate limits on
 *                                                a state augmented with u_{k-1})
 *
 * Q_k must be positive definite for k >= 1 and Q_N too (the Riccati
 * recursion works on Cholesky factors of the cost-to-go, as HPIPM's
 * square-root variant), R_k positive definite.
 *
 * Algorithm. Active sets are tried first (settings.active_set): the equality
 * QP with a guessed set of inputs fixed at their bounds (eliminated from the
 * stage, one Riccati pass) is the exact optimum when the free inputs are
 * within their bounds and the fixed bounds' multipliers (from the adjoint)
 * are non-negative; failing either, violated bounds are fixed and
 * wrong-signed ones freed for a few rounds (primal-dual active set). The
 * first guess is the previous solution's active set shifted one stage;
 * without one, the bounds the equality solution violates. Then (or when the
 * guess is empty) the equality-constrained problem (one factorisation, one
 * solve; the factorisation is kept while A, B, Q, S, R are unchanged). When that solution satisfies every bound strictly it is the
 * optimum (KKT holds with zero multipliers) and _solve returns after
 * 0 interior-point iterations: the common case of tracking away from the
 * torque limits. Otherwise Mehrotra predictor-corrector iterations start
 * from it, the multipliers warm-started from the previous solution shifted
 * by one stage (settings.warm_start). Each iteration: one Riccati
 * factorisation of the barrier-augmented Hessian and two solves; once the
 * iterates' active set stops changing it is tried as above (crossover), and
 * when it meets KKT that exact solution is returned.
 *
 * Lifecycle as OSQP: _setup (allocates the workspace) / _update_* (copy
 * data) / _solve (no allocation, no logging) / _cleanup (accepts NULL).
 * The outcome of a solve is a status in gait_mpc_info, not an error.
 */
#ifndef GAIT_MPC_H
#define GAIT_MPC_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GAIT_MPC_MAX_NX 64
#define GAIT_MPC_MAX_NU 32
#define GAIT_MPC_MAX_NG 32
#define GAIT_MPC_MAX_N 400

typedef enum gait_mpc_status {
    GAIT_MPC_SOLVED = 0,     /* KKT conditions met to tol */
    GAIT_MPC_MAX_ITER = 1,   /* iteration limit: the last iterate is returned */
    GAIT_MPC_INFEASIBLE = 2, /* bounds inconsistent (lb > ub) or no progress possible */
    GAIT_MPC_NONFINITE = 3,  /* NaN/Inf in data or iterates: solution not updated */
    GAIT_MPC_NOT_PD = 4      /* a Riccati pivot not positive (Q or R not PD) */
} gait_mpc_status;

typedef struct gait_mpc_settings {
    int max_iter;    /* interior-point iterations (default 50) */
    double tol;      /* on complementarity, primal and dual residuals (default 1e-9, scaled) */
    int warm_start;  /* shift the previous multipliers one stage (default 1) */
    int active_set;  /* try active-set solves before / inside the interior point
                      * (default 1; 0: interior point only) */
} gait_mpc_settings;

typedef struct gait_mpc_info {
    gait_mpc_status status;
    int iter;          /* interior-point iterations (0: equality solution was optimal) */
    double objective;  /* cost of the returned solution */
    double mu;         /* final complementarity measure */
    size_t n_active;   /* bounds (box + general) active at the solution */
    int active_set;    /* 1: solved by active-set rounds (iter = 0): the equality
                        * QP with the active inputs fixed at their bounds met
                        * KKT (primal and multiplier signs) */
    int n_factor;      /* Riccati factorisations this solve took, whole or
                        * partial (the stages from N down to the first whose
                        * A, B, Q, S, R, fixed inputs or their bounds changed
                        * keep their factors; 0: all were reused) */
} gait_mpc_info;

typedef struct gait_mpc gait_mpc;

void gait_mpc_settings_default(gait_mpc_settings *s);
const char *gait_mpc_status_name(gait_mpc_status s);

/* Workspace for nx states, nu inputs, horizon N, ng general rows per stage.
 * Every stage starts with A = I, B = 0, b = 0, Q = I, S = 0, R = I, q = r = 0,
 * no bounds, D = E = 0 with lg = -inf, ug = +inf. s may be NULL (defaults). */
int gait_mpc_setup(gait_mpc **out, size_t nx, size_t nu, size_t N, size_t ng,
                   const gait_mpc_settings *s, gait_error *err);
void gait_mpc_cleanup(gait_mpc *m);

size_t gait_mpc_nx(const gait_mpc *m);
size_t gait_mpc_nu(const gait_mpc *m);
size_t gait_mpc_N(const gait_mpc *m);

/* Stage data (row-major; k < N). b may be NULL (= 0). */
int gait_mpc_update_dynamics(gait_mpc *m, size_t k, const double *A, const double *B,
                             const double *b);
/* Receding horizon: stage k takes the dynamics (A, B, b) of stage k + 1
 * for k < N - 1, without copying them; stage N - 1 keeps its own until
 * the next gait_mpc_update_dynamics(m, N - 1, ...). Costs and bounds stay. */
int gait_mpc_shift_dynamics(gait_mpc *m);
/* Stage cost, k <= N (at k = N only Q and q are used). Any of S, q, r may
 * be NULL (= 0). Q: nx x nx, S: nu x nx, R: nu x nu. */
int gait_mpc_update_cost(gait_mpc *m, size_t k, const double *Q, const double *S,
                         const double *R, const double *q, const double *r);
/* Linear terms only (the cheap per-step update of a tracking reference). */
int gait_mpc_update_linear(gait_mpc *m, size_t k, const double *q, const double *r);
/* Input bounds of stage k < N; NULL = unbounded on that side. */
int gait_mpc_update_bounds(gait_mpc *m, size_t k, const double *lbu, const double *ubu);
/* General rows of stage k < N: D (ng x nx), E (ng x nu), bounds lg, ug. */
int gait_mpc_update_general(gait_mpc *m, size_t k, const double *D, const double *E,
                            const double *lg, const double *ug);
/* Forget the warm start (multipliers of the previous solve). */
void gait_mpc_reset_warm_start(gait_mpc *m);

/* Solve for initial state x0 (nx). Returns GAIT_EINVAL for NULL arguments,
 * otherwise GAIT_OK with the outcome in info->status. No allocation. */
int gait_mpc_solve(gait_mpc *m, const double *x0, gait_mpc_info *info);

/* The last solution: u_k (k < N), x_k (k <= N). */
const double *gait_mpc_u(const gait_mpc *m, size_t k);
const double *gait_mpc_x(const gait_mpc *m, size_t k);
/* Activity of the box bounds of stage k: nu entries, -1 at the lower bound,
 * +1 at the upper, 0 inactive; then ng entries for the general rows. */
const signed char *gait_mpc_active(const gait_mpc *m, size_t k);

#ifdef __cplusplus
}
#endif

#endif
