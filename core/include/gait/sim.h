/* gaitid core: MPC-driven gait simulation on the nonlinear body model.
 *
 * After Ovchinnikov, Minh, Kovalenko, "Modeling human gait based on model
 * predictive control": a reference for the single-support phase from the
 * closed-form ballistic solution between a start and an end pose
 * (gait/ballistic.h), tracked on the nonlinear pinned model (gait/model.h)
 * by an MPC (gait/mpc.h) that computes the joint torques at every control
 * step; then a double-support transition and the exchange of the legs'
 * roles, so that a whole stride can be simulated.
 *
 * Reference (gait_sim_reference)
 *   5 links: z = [phi, alpha1, alpha2, beta1, beta2] from the ballistic
 *     solution of B0 z'' + g A0 z = 0, B0 = B(0), g A0 = dV/dz Jacobian at 0
 *     of the pinned model (the paper's (7)).
 *   7 links, GAIT_SIM_FEET_FOLLOW (the paper's proposal): the five angles
 *     from the ballistic solution of the 7-link model reduced by the
 *     constraint "swing foot locked to the swing shank, stance foot fixed"
 *     (z7 = T z5, B5 = T^T B0 T, A5 = T^T A0 T); the swing foot then follows
 *     its shank, gamma2 = beta2 + d2(t), and the stance foot gamma1 moves
 *     between its boundary angles, d(t) blending linearly: small
 *     deviations from the shanks.
 *   7 links, GAIT_SIM_FEET_MODAL: the foot angles are modes of their own
 *     (the 7 x 7 eigenproblem).
 *   GAIT_SIM_STANCE_KNEE_HELD (a flag, with either, 5 or 7 links): the
 *     stance knee is held too, beta1 = alpha1 - kappa(t), its flexion
 *     kappa blending linearly between the keyframes as the feet's offsets
 *     do; the stance leg swings as one rigid link (the stance leg of
 *     ballistic walking, Mochon and McMahon 1980, J Biomech 13:49), the
 *     swing leg stays ballistic. Why: linearised at z = 0 the pinned stance
 *     leg has a fast unstable mode, the knee buckling under the body's
 *     weight (alpha1 and beta1 opposite); the closed-form boundary-value
 *     solution of that sinh mode runs out and back within each piece (on
 *     newwalk.c3d, whose stance knee is flexed 40 deg at the start of
 *     single support: the stance thigh at -660 deg/s at a keyframe, the
 *     recorded -110), a path no torque within the joints' capacity
 *     tracks. Reduced: z = T z_r + offset(t), B_r = T^T B0 T, A_r = T^T A0 T,
 *     z_r = [phi, alpha1, alpha2, beta2] (5 and 7 links with the feet
 *     following; the feet appended with MODAL).
 *   Beyond its duration a reference continues at constant velocity.
 *   A sampled reference (recorded angles) is also available.
 *
 * Tracking (gait_sim): deviation coordinates dx = x - x_ref, du = u - u_ff
 * with x = [z; z'], u_ff the least-squares inverse-dynamics torques of the
 * reference (C u_ff = B(z_r) z_r'' + h(z_r, z_r')). At every control step
 * (default 100 Hz) the MPC solves, over N (default 20) steps,
 *
 *   min sum dx^T Q dx + du^T R du + dx_N^T Q_N dx_N
 *   s.t. dx_{k+1} = Ad_k dx_k + Bd_k du_k + cd_k,
 *        -tau_max - u_ff <= du <= tau_max - u_ff
 *
 * with (Ad, Bd, cd) the RK4-consistent discretisation of the model's
 * analytic linearisation along the reference (at every control instant of
 * the horizon, computed once per run on the control grid; a grid point
 * whose reference values are bitwise unchanged since the last run is kept):
 * Phi = T4(h M)^m, T4 the degree-4 Taylor polynomial RK4 applies to a linear
 * system, h the plant step, m plant steps per control step, M the
 * augmented [[Ac Bc c];[0 0 0]]. The plant is the nonlinear model
 * integrated by RK4 at >= 1 kHz with the torques held over a control step.
 *
 * Torque rate (optional): with w_torque_rate > 0 or a rate_max the state
 * is augmented with the previous input, p_{k+1} = du_k, the cost gets
 * w_torque_rate ((u_k - u_{k-1}) / dt)^2 and the limits
 * |u_k - u_{k-1}| <= rate_max dt become general rows of the QP.
 *
 * Torque limits (defaults, N m per kg of body mass; configurable): hip 2.5,
 * knee 2.8, ankle 2.0, MTP 0.5 (about 190, 210, 150, 40 N m at 75 kg), after
 * the peak isometric/isokinetic torques of young adults in Anderson,
 * Madigan, Nussbaum 2007, "Maximum voluntary joint torque as a function of
 * joint angle and angular velocity", J Biomech 40:3105 (hip extension
 * ~ 150-200 N m, knee extension ~ 150-250 N m, plantarflexion ~ 150 N m);
 * the ground torque (centre-of-pressure moment on the stance foot) is
 * limited to m g times half the foot length (0.1 m with 5 links).
 *
 * NaN or divergence of the plant is data: the run stops with a status and
 * a counter, never an abort. Nothing allocates after gait_sim_setup.
 */
#ifndef GAIT_SIM_H
#define GAIT_SIM_H

#include <stddef.h>

#include "gait/ballistic.h"
#include "gait/error.h"
#include "gait/mpc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The body model (gait/model.h); only pointers are used here, so that this
 * header can be included beside gait/kin.h. */
typedef struct gait_model gait_model;

#define GAIT_SIM_MAX_NQ 11
#define GAIT_SIM_MAX_NU 9

/* Named points recorded per sample (world frame, m). Leg 1 = stance. */
typedef enum gait_sim_point {
    GAIT_SIM_PT_HIP = 0,
    GAIT_SIM_PT_TRUNK_TOP,
    GAIT_SIM_PT_KNEE1, GAIT_SIM_PT_KNEE2,
    GAIT_SIM_PT_ANKLE1, GAIT_SIM_PT_ANKLE2,
    GAIT_SIM_PT_HEEL1, GAIT_SIM_PT_HEEL2, /* NaN with 5 links */
    GAIT_SIM_PT_TOE1, GAIT_SIM_PT_TOE2,   /* NaN with 5 links */
    GAIT_SIM_PT_COUNT
} gait_sim_point;

/* ---- body from a recording -------------------------------------------- */

/* What a recording tells about the body: lengths measured from markers. */
typedef struct gait_sim_body {
    double mass_kg;         /* body mass (anthropometric tables scale with it) */
    double trunk_m;         /* pelvis (hip) to neck (informative) */
    double thigh_m, shank_m;
    double foot_m;          /* heel to toe (7 links) */
    double ankle_in_foot[2];/* ankle from the heel: along the heel->toe line, and above it */
} gait_sim_body;

/* A pinned single-support model (variant 5 or 7) from the de Leva 1996 male
 * table for the height implied by the thigh + shank length (hip to ankle =
 * 0.491 H, Winter Fig. 4.1: 0.245 H + 0.246 H), with the measured thigh,
 * shank and foot lengths (COM and inertia scaled with the length; the
 * trunk keeps the table's, trunk_m is not used), the stance contact at
 * contact_fraction of the sole (7 links) and the ground torque input when
 * ground_torque = 1. */
int gait_sim_model_create(gait_model **out, int variant, const gait_sim_body *body,
                          double contact_fraction, int ground_torque, gait_error *err);
void gait_sim_model_free(gait_model *m);
size_t gait_sim_model_nq(const gait_model *m);
size_t gait_sim_model_nu(const gait_model *m);
int gait_sim_model_variant(const gait_model *m);
/* Leg length (thigh + shank), m. */
double gait_sim_model_leg_length(const gait_model *m);

/* Model angles z (variant 5: 5, 7: 7 entries) of a recorded pose given as
 * GAIT_SIM_PT_* points, pts[2 * point + {0, 1}] (hip, trunk top, knees,
 * ankles, heels, toes; leg 1 stance). Conventions of gait/model.h. */
int gait_sim_pose_from_points(int variant, const double *pts, double *z, gait_error *err);
/* The origin for gait_sim_run that puts the model's stance ankle, in the
 * pose of pts, on the recorded stance ankle (NaN when pts lack a point). */
void gait_sim_contact_from_points(const gait_model *m, const double *pts, double origin[2]);

/* ---- references -------------------------------------------------------- */

typedef enum gait_sim_feet {
    GAIT_SIM_FEET_FOLLOW = 0, /* feet follow the shanks with small deviations (paper) */
    GAIT_SIM_FEET_MODAL = 1,  /* foot angles as modes of their own */
    GAIT_SIM_STANCE_KNEE_HELD = 0x10 /* flag, with either: the stance knee's flexion held (above) */
} gait_sim_feet;

typedef struct gait_sim_reference gait_sim_reference;

/* Ballistic reference for model m between poses z0 and zT (nq angles) over
 * T seconds. *status reports resonance (then no reference is made and *out
 * stays NULL; the return value is GAIT_OK). */
int gait_sim_reference_ballistic(gait_sim_reference **out, const gait_model *m,
                                 gait_sim_feet feet, const double *z0, const double *zT,
                                 double T, gait_ballistic_status *status, gait_error *err);
/* Piecewise ballistic reference through n keyframes (2..17): poses z
 * (n x nq) at increasing times t (s; the reference starts at t[0]); each
 * piece is the closed-form ballistic path between consecutive keyframes
 * (velocity jumps at the keyframes). n = 2 is gait_sim_reference_ballistic. */
int gait_sim_reference_keyframes(gait_sim_reference **out, const gait_model *m,
                                 gait_sim_feet feet, const double *z, const double *t,
                                 size_t n, gait_ballistic_status *status, gait_error *err);
/* Reference through n samples of nq angles every dt seconds (cubic
 * Hermite with central-difference slopes). */
int gait_sim_reference_samples(gait_sim_reference **out, size_t nq, const double *z,
                               size_t n, double dt, gait_error *err);
/* Append a double-support transition of Tds seconds: a cubic Hermite from
 * the reference's end (pose and velocity) to (z_end, zd_end). */
int gait_sim_reference_set_blend(gait_sim_reference *r, double Tds, const double *z_end,
                                 const double *zd_end, gait_error *err);
void gait_sim_reference_free(gait_sim_reference *r);
double gait_sim_reference_duration(const gait_sim_reference *r);
size_t gait_sim_reference_nq(const gait_sim_reference *r);
/* z, z', z'' at t (any may be NULL). */
void gait_sim_reference_eval(const gait_sim_reference *r, double t, double *z, double *zd,
                             double *zdd);

/* ---- the simulation ----------------------------------------------------- */

typedef enum gait_sim_plant {
    GAIT_SIM_PLANT_NONLINEAR = 0, /* the body model, RK4 */
    GAIT_SIM_PLANT_LINEAR = 1     /* its linearisation at z = 0 (the paper's (6)), RK4 */
} gait_sim_plant;

typedef struct gait_sim_options {
    size_t horizon;          /* N, default 20 */
    double control_hz;       /* default 100 */
    double plant_hz;         /* RK4 rate, default 1000 (rounded to a multiple of control_hz) */
    double w_angle;          /* Q on angle errors, 1/rad^2 (default 1e4) */
    double w_velocity;       /* Q on rate errors, 1/(rad/s)^2 (default 10) */
    double w_terminal;       /* Q_N = w_terminal Q (default 10) */
    double w_torque;         /* R on du, 1/(N m)^2 (default 1e-4) */
    double w_torque_rate;    /* on the torque rate, 1/(N m/s)^2 (default 0: off) */
    int limits;              /* apply the torque limits (default 1) */
    double torque_max[GAIT_SIM_MAX_NU]; /* per input, N m (defaults: see above) */
    double rate_max[GAIT_SIM_MAX_NU];   /* torque rate limits, N m/s (0: none, default) */
    gait_sim_plant plant;    /* default nonlinear */
    double max_duration_s;   /* capacity of the output record (default 4 s) */
    gait_mpc_settings mpc;   /* tol default 1e-8 */
} gait_sim_options;

/* Defaults for model m (the torque limits scale with its mass). */
void gait_sim_options_default(gait_sim_options *o, const gait_model *m);

/* One sample per control step. */
typedef struct gait_sim_sample {
    double t;                             /* s from the start of the run */
    double z[GAIT_SIM_MAX_NQ], zd[GAIT_SIM_MAX_NQ];
    double z_ref[GAIT_SIM_MAX_NQ];
    double u[GAIT_SIM_MAX_NU];            /* torques applied over [t, t + 1/control_hz) */
    double pts[GAIT_SIM_PT_COUNT][2];     /* world, m (origin: the run's contact point) */
    double err_rms_rad;                   /* RMS angle error over the nq angles */
    signed char active[GAIT_SIM_MAX_NU];  /* -1 / +1 torque at its lower / upper limit */
    int mpc_status;                       /* gait_mpc_status */
    int mpc_iter;
} gait_sim_sample;

typedef enum gait_sim_status {
    GAIT_SIM_OK = 0,
    GAIT_SIM_DIVERGED = 1,  /* NaN/Inf or |angle| > 10 rad in the plant: run stopped */
    GAIT_SIM_TRUNCATED = 2  /* the output record was full */
} gait_sim_status;

typedef struct gait_sim_stats {
    gait_sim_status status;
    size_t n_samples;
    size_t n_mpc_not_solved;     /* control steps whose QP status was not SOLVED */
    size_t n_nonfinite;          /* plant steps that produced NaN/Inf */
    size_t n_active_steps;       /* control steps with a torque limit active */
    double tracking_rms_deg;     /* RMS of all angle errors over the run */
    double tracking_max_deg;
    double max_abs_torque[GAIT_SIM_MAX_NU];
    double max_limit_excess;     /* max(|u| - tau_max, 0) over the run (N m) */
    double max_rate_excess;      /* max(|du/dt| - rate_max, 0) over the run (N m/s) */
    size_t n_mpc_factor;         /* Riccati factorisations over all control steps */
    size_t n_mpc_active_set;     /* control steps solved by the active-set shortcut */
} gait_sim_stats;

typedef struct gait_sim gait_sim;

int gait_sim_setup(gait_sim **out, const gait_model *m, const gait_sim_options *o,
                   gait_error *err);
void gait_sim_cleanup(gait_sim *s);
/* Change the torque limits (and whether they apply) between runs. */
int gait_sim_update_limits(gait_sim *s, int limits, const double *torque_max);

/* Simulate duration seconds tracking r from state (z0, zd0) (NULL zd0: the
 * reference's velocity). The pinned contact sits at world point origin
 * (NULL: the model's). No allocation. Returns GAIT_OK with the outcome in
 * *stats, or GAIT_EINVAL. */
int gait_sim_run(gait_sim *s, const gait_sim_reference *r, double duration, const double *z0,
                 const double *zd0, const double origin[2], gait_sim_stats *stats,
                 gait_error *err);
size_t gait_sim_n_samples(const gait_sim *s);
const gait_sim_sample *gait_sim_sample_at(const gait_sim *s, size_t i);
/* Final plant state after the last run (nq each). */
void gait_sim_final_state(const gait_sim *s, double *z, double *zd);

/* Exchange the legs' roles: leg 1 <-> leg 2 in z (and z'), for the next
 * step of a stride (the stance leg changes by relabelling coordinates). */
void gait_sim_swap_legs(const gait_model *m, double *z);

/* The RK4-consistent discretisation used by the MPC: for continuous
 * dx = Ac x + Bc u + c (Ac n x n, Bc n x nu, row-major), over m steps of h:
 * Ad, Bd, cd (any of c, cd may be NULL). No allocation (n <= 2 *
 * GAIT_SIM_MAX_NQ, nu <= GAIT_SIM_MAX_NU). */
void gait_sim_discretise(size_t n, size_t nu, const double *Ac, const double *Bc,
                         const double *c, double h, int m, double *Ad, double *Bd, double *cd);

#ifdef __cplusplus
}
#endif

#endif
