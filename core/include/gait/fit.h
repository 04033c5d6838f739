/* gaitid core: subject-specific 7-link (or 5-link) parameters fitted to a
 * stride by MPC-driven simulation (issue 7, "Fitting"); per-side segment
 * parameters for a prosthesis (gait_fit_body).
 *
 * Forward model (gait/sim.h, after Ovchinnikov, Minh, Kovalenko): a stride
 * of side s holds two single-support steps,
 *   step A: stance s,     from the opposite toe off to the opposite strike,
 *   step B: stance other, from the toe off of s to the stride's end strike;
 * each is simulated on its own on the pinned nonlinear 7-link model, the
 * plant starting from the observed state (angles and rates of the stride at
 * the step's start), the MPC tracking the closed-form ballistic reference
 * (feet following the shanks) from the observed start pose to the end pose
 * z_T + delta over the planned step time T_ref; with options.mid_keyframe
 * = n (default 2) the reference is piecewise ballistic through the n
 * observed poses at 1/(n+1), 2/(n+1), ... of single support, passed at the
 * same fractions of T_ref (gait_sim_reference_keyframes): one ballistic arc
 * cannot bend the swing knee as a walker does (measured on 9 Kinect
 * strides: 5-10 deg RMS on the swing thigh and shank with n = 0, 3-7 with
 * n = 1, 1.8-3.7 with n = 2; over 109 Kinect Run1-2 strides the whole
 * residual is 3.38 deg with n = 2 and 2.81 with n = 3 at the same CPU, but
 * with n = 3 the reference passes more of the observed path and leaves less
 * of the motion to the model's dynamics: the default stays 2). The double-support phases
 * are not simulated (the paper's model is single support); the residual
 * covers the two single-support phases (about 75 % of the stride).
 *
 * Parameters theta (all dimensionless):
 *   theta_0..2  log mass scales of thigh, shank, foot (both sides) against
 *               the de Leva table for the measured lengths; the trunk (HAT)
 *               takes the rest, the total mass is options.mass_kg
 *               (kinematics cannot tell a uniform mass scale)
 *   theta_3     rho = log10(w_angle / w_torque): how the walker trades
 *               tracking against effort (gait/sim.h's Q and R)
 *   theta_4, 5  log(T_ref / T_obs) of steps A and B
 *   theta_6..15 end-pose offsets delta of the 5 ballistic angles (trunk,
 *               thighs, shanks) of steps A and B, rad (options.fit_poses)
 * Segment lengths are measured from the stride (median joint distances)
 * and held fixed.
 *
 * Objective (weighted least squares with Gaussian priors as extra rows):
 *
 *   r = [ (z_sim - z_obs) / sigma_angle ;  (p_sim - p_obs) / sigma_pos ;
 *         (theta - theta_prior) / sigma_prior ],   min 1/2 |r|^2
 *
 * z: the 7 segment angles at every control sample of both steps; p: hip,
 * knees, ankles (and heels, toes when the markers have them), sagittal,
 * the stance ankle of the simulation aligned to the observed one at the
 * step's start. Missing observations (NaN, a one-sided marker set) drop
 * their rows; the contralateral angles of a one-sided stride are the
 * observed side's shifted by half a cycle (symmetry assumption, flagged).
 *
 * Solver: Levenberg-Marquardt (Marquardt diagonal scaling, Nielsen's damping
 * update, box bounds by projection) on forward-difference Jacobians,
 * refreshed every third iteration and Broyden-updated in between; normal
 * equations by LAPACKE (dposv). A step's columns re-simulate only that
 * step. Start: the prior mean, the planned step times scanned on a grid.
 * Uncertainty: the Laplace posterior at the solution,
 *   Cov = (J_d^T J_d / (s^2 tau) + P_0)^-1,
 * J_d the data rows' Jacobian, s^2 = sum r_data^2 / (m_data - p), tau the
 * residuals' serial correlation ((1 + rho) / (1 - rho), rho their pooled
 * lag-1 correlation, at most 0.95: m_data rows count as m_data / tau
 * independent ones; result.tau), P_0 = diag(1 / sd_i^2) the priors'
 * precision; sigma_i = sqrt(Cov_ii). Why tau: a channel's rows are samples
 * of one smooth miss of the model over a step (rho 0.8 on synthetic
 * strides, at the cap on Kinect strides), and rows taken as independent
 * gave sigmas 4-5 times too small. It covers the rows' correlation, not
 * the forward model's bias. Measured on walkers simulated by `gait synth
 * --mass-spread 0.2` (an independent path: its own reference, double
 * support, impacts, controller; their masses drawn off the table as the
 * priors assume; tests/unit/fit, fit_calibration): the thigh, shank and
 * foot log scales come back 0.33, 0.32, 0.40 off on average against
 * sigmas of 0.17, 0.17, 0.29 (rms z 2.8, 2.3, 1.6), and they do not follow
 * the walkers' true scales (correlation about 0 over 24 strides, and over
 * 72 strides of 24 walkers). On Kinect strides tau reaches its cap and
 * the mass sigmas are within a few % of the priors' sd. Read the mass
 * scales as the model's, the values that make it reproduce the
 * kinematics, not as the walker's: kinematics through this forward model
 * do not tell a walker's mass distribution.
 *
 * Lifecycle as OSQP: _setup (workspace) / _update (a stride) / _solve /
 * _cleanup (accepts NULL). Allocation: gait_sim_run, the simulation loop,
 * allocates nothing; but a change of the mass scales or of rho needs a new
 * model and MPC workspace (gait/sim.h binds them at setup) and every
 * evaluation a new ballistic reference: _solve allocates a bounded number of
 * blocks per simulated step (independent of its length), documented and
 * counted by the unit test. The solver's outcome is a status.
 */
#ifndef GAIT_FIT_H
#define GAIT_FIT_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

struct gait_stride;

enum {
    GAIT_FIT_P_THIGH_MASS = 0, /* log scale of the thigh mass */
    GAIT_FIT_P_SHANK_MASS = 1,
    GAIT_FIT_P_FOOT_MASS = 2,
    GAIT_FIT_P_TRACK_EFFORT = 3, /* log10(w_angle / w_torque) */
    GAIT_FIT_P_STEP_TIME_A = 4,  /* log(T_ref / T_obs), step A (stance = stride side) */
    GAIT_FIT_P_STEP_TIME_B = 5,
    GAIT_FIT_P_POSE_A = 6,       /* + 0..4: end-pose offsets (trunk, thigh1, thigh2, shank1, shank2), rad */
    GAIT_FIT_P_POSE_B = 11,
    GAIT_FIT_N_PARAMS = 16
};

typedef enum gait_fit_status {
    GAIT_FIT_CONVERGED = 0,  /* relative cost decrease or step below tolerance */
    GAIT_FIT_MAX_ITER = 1,   /* iteration limit: the best iterate is returned */
    GAIT_FIT_SIM_FAILED = 2, /* the simulation failed at the initial guess (diverged, resonant) */
    GAIT_FIT_SINGULAR = 3,   /* normal equations not positive definite even damped */
    GAIT_FIT_CANCELLED = 4   /* the cancelled callback asked to stop: the best iterate so
                                far, no uncertainties (sigma NaN) */
} gait_fit_status;

typedef struct gait_fit_options {
    double mass_kg;          /* body mass (default 70 kg) */
    double control_hz;       /* MPC rate for fitting (default 50) */
    double plant_hz;         /* RK4 plant rate (default 500) */
    size_t horizon;          /* MPC horizon (default 10) */
    int limits;              /* torque limits in the fit (default 0: 3x faster) */
    int fit_poses;           /* fit the end-pose offsets (default 1) */
    int mid_keyframe;        /* interior keyframes (observed poses) of the reference, 0..3 (default 2) */
    int use_positions;       /* joint path rows (default 1) */
    double sigma_angle_deg;  /* noise of a segment angle (default 2 deg) */
    double sigma_pos_cm;     /* noise of a joint position (default 2 cm) */
    double prior_mass_log;   /* prior sd of the log mass scales (default 0.2) */
    double prior_rho_mean;   /* prior mean of rho (default 8: gait/sim.h's 1e4 / 1e-4) */
    double prior_rho_sd;     /* default 1.5 */
    double prior_time_log;   /* prior sd of log(T_ref / T_obs) (default 0.15) */
    double prior_pose_deg;   /* prior sd of the pose offsets (default 3 deg) */
    int max_iter;            /* LM iterations (default 15) */
    double tol;              /* relative cost decrease that ends the fit (default 1e-3) */
    double max_step_s;       /* longest single-support phase accepted (default 1.2 s) */
    /* A stride whose steps diverge at every planned step time at control_hz
     * is simulated again at fine_control x control_hz (default 5: 250 Hz;
     * 1: never; lowered until the plant takes a whole number of its steps
     * per control period), compared at the same samples of control_hz.
     * The horizon stays `horizon` control periods (40 ms at 250 Hz, not
     * 200): theta_3 (rho) of such a stride is the effort weight of that
     * controller, comparable with other fine-rate strides' (the result's
     * control_hz says which). Why: the MPC holds each torque for one control period
     * and plans on the model linearised along the reference; a short stance
     * foot (the ankle a few cm from its pivot, as the heel and toe markers
     * of newwalk.c3d place it) and a reference far from the observed state
     * at the step's start make that loop unstable at 20 ms (the stance
     * foot spins within 3 periods), not at 4 ms. Not the default rate for
     * every stride: it costs 3-5x the time and changes no fit that works
     * (Kinect strides: the same residuals within 0.15 deg). */
    int fine_control;
    /* Polled before the fine control rate's scan, before the first
     * Jacobian and at every iteration (a few tens of simulated steps
     * apart): non-zero stops the fit with GAIT_FIT_CANCELLED (before the
     * scan: the prior, residuals NaN). NULL (the default): never. */
    int (*cancelled)(void *arg);
    void *cancel_arg;
    /* The stance knee's flexion held in the reference, blending between
     * the keyframes (gait/sim.h, GAIT_SIM_STANCE_KNEE_HELD; default 0: the
     * paper's reduction, the knee a ballistic mode). It fits the observed
     * path closer: over the 109 Kinect Run1-2 strides both fit, 3.38 ->
     * 2.98 deg and 3.67 -> 3.52 cm (lower on 100), no stride at the fine
     * control rate (8 before), 67 ms against 87 a stride; newwalk.c3d's
     * three 2.1-2.6 -> 1.4-1.5 deg at 50 Hz. Not the default: with the
     * stance leg's motion prescribed the masses tell less in the dynamics,
     * and on the unit tests' synthetic strides they come back worse (a
     * declared prosthesis: thigh and foot scales 0.06 and 0.11 off in log,
     * 4-7 sigma, against within 0.08). */
    int stance_knee_held;
} gait_fit_options;

void gait_fit_options_default(gait_fit_options *o);

/* The walker's body beyond what the stride shows (gait_fit_set_body): the
 * model variant, the body mass and a prosthesis. The 9-link amputee model
 * of the second paper fits as its 7-link reduction: give the prosthetic
 * foot and toes as one foot (ankle to toe tip; the MTP joint held).
 *
 * Prosthetic segments (per side, the amputee's own: "per-side segment
 * parameters") replace the table's on their side with their mass, centre
 * of mass (a fraction of the measured length from the proximal joint,
 * on the segment's long axis) and inertia about it; they are held, not
 * scaled by theta_0..2, which then scale the biological segments only. The
 * trunk (HAT) takes the rest of mass_kg. Since the two legs then differ, each
 * step gets its own model (leg 1 = that step's stance leg).
 * 5 links (no feet): the foot angles and heel and toe paths are not
 * compared, theta_2 (foot mass) is not fitted, and a prosthetic foot is
 * lumped at the ankle into the prosthetic shank as gait_model_spec_default
 * lumps the table's. */
typedef struct gait_fit_prosthetic_segment {
    double mass_kg;        /* > 0 */
    double com_fraction;   /* 0..1 of the length, from the proximal joint */
    double inertia_kgm2;   /* about the centre of mass, sagittal, >= 0 */
} gait_fit_prosthetic_segment;

enum {
    GAIT_FIT_LINK_THIGH = 0,
    GAIT_FIT_LINK_SHANK = 1,
    GAIT_FIT_LINK_FOOT = 2,
    GAIT_FIT_N_LINKS = 3
};

typedef struct gait_fit_body {
    int variant;             /* 5 or 7 links (0: 7) */
    double mass_kg;          /* 0: options.mass_kg; else 10..400 kg */
    int prosthetic_side;     /* gait_side (gait/trial.h): GAIT_SIDE_NONE, LEFT, RIGHT */
    unsigned prosthetic_mask; /* bit GAIT_FIT_LINK_*: that link of the side is prosthetic */
    gait_fit_prosthetic_segment prosthetic[GAIT_FIT_N_LINKS];
} gait_fit_body;

/* All zero: 7 links, options.mass_kg, no prosthesis. */
void gait_fit_body_default(gait_fit_body *b);

/* Flags of a result. */
enum {
    GAIT_FIT_FLAG_SYMMETRY = 1u << 0, /* contralateral angles from a half-cycle shift */
    GAIT_FIT_FLAG_NO_TRUNK = 1u << 1, /* trunk angle unobserved (held at 0 in poses) */
    GAIT_FIT_FLAG_NO_FEET = 1u << 2,  /* no heel: foot angles and heel/toe paths not used */
    GAIT_FIT_FLAG_DEFAULT_EVENTS = 1u << 3, /* opposite events missing: 0.5 / foot_off - 0.5 used */
    GAIT_FIT_FLAG_REF_VELOCITY = 1u << 4,   /* a step diverged from the observed rates: it starts
                                               at the reference's */
    GAIT_FIT_FLAG_PROSTHESIS = 1u << 5,     /* the body's prosthetic segments were used */
    GAIT_FIT_FLAG_5_LINK = 1u << 6,         /* fitted on the 5-link model (no feet) */
    GAIT_FIT_FLAG_FINE_CONTROL = 1u << 7,   /* diverged at control_hz everywhere, simulated at
                                               options.fine_control x control_hz (result.control_hz);
                                               not set when no rate simulates it */
    GAIT_FIT_FLAG_TREADMILL = 1u << 8       /* a treadmill stride: the joint paths compared in the
                                               belt's frame (dropped when its speed is unknown:
                                               belt_speed_m_s NaN) */
};

typedef struct gait_fit_result {
    gait_fit_status status;
    unsigned flags;
    int iterations;
    size_t n_sims;              /* simulated steps */
    size_t n_sim_failed;        /* evaluations that diverged / were resonant */
    size_t n_params, n_rows;    /* free parameters, data rows */
    double theta[GAIT_FIT_N_PARAMS];
    double sigma[GAIT_FIT_N_PARAMS]; /* 1-sigma (NaN for parameters not fitted) */
    int fitted[GAIT_FIT_N_PARAMS];
    /* 1 where the solution sits on a box bound (mass logs +-0.7, rho 3..13,
     * step-time logs +-0.4, poses +-15 deg): the data push beyond it, the
     * sigma there is the curvature only. On real strides the thigh and
     * shank mass scales often do: they absorb model error (see the
     * report in tests/data/fit). */
    int at_bound[GAIT_FIT_N_PARAMS];
    /* physical reading */
    /* trunk (HAT), thigh, shank, foot of one biological side (with a
     * prosthesis the other side's; 5 links: the shank holds the foot, foot
     * NaN); the trunk is the body mass less both legs' */
    double seg_mass_kg[4];
    double lengths_m[4];        /* trunk (pelvis-neck, NaN unknown), thigh, shank, foot: measured */
    double step_time_obs_s[2];  /* single-support durations A, B */
    double step_time_s[2];      /* fitted planned step times T_ref */
    /* residuals */
    double rms_angle_deg, rms_pos_cm;           /* at the solution */
    double rms_angle_deg_init, rms_pos_cm_init; /* at the start (prior mean, scanned T_ref) */
    /* per model angle: trunk, thigh1, thigh2, shank1, shank2, foot1, foot2
     * (1 = stance leg of each step; NaN when unobserved) */
    double rms_by_angle_deg[7];
    double cost, cost_init;     /* 1/2 |r|^2 */
    double s2;                  /* variance factor of the covariance: the data rows' residual
                                   variance times tau */
    double tau;                 /* the residuals' serial correlation: their long-run over their
                                   plain variance (1: rows independent; fit.c, fit_tau_sums) */
    double control_hz;          /* the MPC rate the stride was simulated at */
} gait_fit_result;

typedef struct gait_fit gait_fit;

/* Workspace (o may be NULL: defaults). */
int gait_fit_setup(gait_fit **out, const gait_fit_options *o, gait_error *err);
void gait_fit_cleanup(gait_fit *f);
/* Load a stride (gait/kin.h): checks it (GAIT_ENONFINITE for NaN in the
 * stride side's thigh or shank curves or times, GAIT_ENODATA for a stride or
 * a single-support phase too short, GAIT_ERANGE for one too long,
 * GAIT_EINVAL for NULL), measures the lengths, builds the observations.
 * After a failure no stride is loaded (_solve: GAIT_ESTATE). NaN joint
 * positions and the other side's NaN curves are allowed (rows dropped,
 * symmetry). */
int gait_fit_update(gait_fit *f, const struct gait_stride *s, gait_error *err);
/* The body for the strides loaded from now on (b NULL: the default). It
 * unloads the current stride (load it again). GAIT_EINVAL naming the field
 * for a variant other than 5 or 7, a mass out of range, a mask without a
 * side, a prosthetic segment with mass <= 0, com_fraction outside 0..1 or a
 * negative or non-finite inertia; on failure the body is unchanged. */
int gait_fit_set_body(gait_fit *f, const gait_fit_body *b, gait_error *err);
/* Fit; the outcome is in res->status. GAIT_ESTATE before an update. */
int gait_fit_solve(gait_fit *f, gait_fit_result *res, gait_error *err);
/* Simulate the loaded stride at theta (GAIT_FIT_N_PARAMS), at the control
 * rate the last _solve of this stride chose (control_hz before one), and write the
 * simulated segment curves (single-support points only) and joint paths
 * (raw samples inside single support; in the stride's frame, a treadmill
 * stride's carried back by its belt, NaN when its belt speed is unknown)
 * over a copy of the loaded stride. For plots and for parameter-recovery
 * tests. */
int gait_fit_predict(gait_fit *f, const double *theta, struct gait_stride *out, gait_error *err);
/* The prior mean of theta (the initial guess). */
void gait_fit_prior(const gait_fit *f, double *theta);

/* ---- a walk: several strides of one walker fitted together ------------
 *
 * Issue 7's "per set of strides of one walk": the body's parameters
 * theta_0..3 (mass scales, rho) are shared by the walk's strides; each
 * stride keeps its own step times and end-pose offsets theta_4..15 and its
 * own measured lengths (the model of each stride is built from them, the
 * mass scales applied alike). The objective stacks the strides':
 *
 *   r = [ r_1 ; p_1 ; ... ; r_K ; p_K ; p_shared ],   min 1/2 |r|^2
 *
 * r_s stride s's data rows (as gait_fit_solve's), p_s the priors of its own
 * parameters, p_shared those of theta_0..3 once (not K times: K strides'
 * fits combined would count the prior K times).
 * Start: each stride's own fit (gait_fit_solve, its control rate and start
 * velocities kept), the shared parameters at the strides' estimates
 * combined (precision-weighted, their common prior counted once: each
 * stride's precision 1 / sigma^2 holds the prior's P_0, K - 1 of those
 * taken out: P = sum P_s - (K - 1) P_0),
 * or a stride's own estimate where that gives a lower joint cost (local
 * minima); when none simulates every stride, the combined one without the
 * strides it cannot simulate (left out: used[] 0). Then Levenberg-Marquardt on the joint
 * parameters, the Jacobian assembled from each stride's own forward
 * differences (a shared column re-simulates that stride's two steps, an
 * own column one step: the same simulations as K separate fits), normal
 * equations of the arrow-shaped J^T J by LAPACKE (dposv), box bounds by
 * projection. Cov = (J_d^T J_d / (s^2 tau) + P_0)^-1 of the joint data
 * rows at the solution, as gait_fit_solve's (s^2 the data rows' r^2 over
 * m_data - p, tau their serial correlation pooled over the strides, P_0
 * the shared priors once and each stride's own).
 * A stride whose own fit cannot simulate it (GAIT_FIT_SIM_FAILED) is left
 * out and counted. Measured (tests/data/fit, README): on the recordings'
 * walks the mass scales' sigmas are about a stride's own (median ratios
 * 0.98-1.00), both near the priors' sd (the data add little to the prior
 * on the masses), and the thigh's mass scale ends on its bound more often
 * than alone: the shared body's priors count once, and the scales absorb
 * the model's error. For
 * identification the walk's body is a constant within a run, which a
 * within-walker scatter learned from one run cannot weigh (`gait eval
 * identify --fit-walk`). Lifecycle as gait_fit: _setup / _add (the _update of
 * a walk: one more stride) / _solve / _reset / _cleanup (accepts NULL).
 * Allocation: _setup makes every workspace (GAIT_FIT_WALK_MAX strides' and
 * the joint normal equations); _solve allocates as gait_fit_solve does, a
 * bounded number of blocks per simulated step (counted by the unit test). */
#define GAIT_FIT_WALK_MAX 8
#define GAIT_FIT_N_SHARED 4 /* theta_0..3 */

typedef struct gait_fit_walk gait_fit_walk;

/* Where the joint fit started (gait_fit_walk_result.start). */
typedef enum gait_fit_walk_start {
    GAIT_FIT_WALK_START_COMBINED = 0, /* the strides' own estimates combined (theta_separate) */
    GAIT_FIT_WALK_START_STRIDE = 1,   /* stride start_stride's own estimate: of these bodies
                                         and the combined one, the lowest joint cost */
    GAIT_FIT_WALK_START_REDUCED = 2   /* none simulates every stride: the combined body,
                                         without the strides it cannot simulate (used[] 0) */
} gait_fit_walk_start;

typedef struct gait_fit_walk_result {
    gait_fit_status status;          /* of the joint fit (CONVERGED, MAX_ITER, ...) */
    int iterations;
    size_t n_strides;                /* strides added */
    size_t n_used;                   /* of them fitted jointly (their own fit simulated them) */
    size_t n_params, n_rows;         /* free joint parameters, data rows */
    double theta[GAIT_FIT_N_SHARED]; /* the shared parameters */
    double sigma[GAIT_FIT_N_SHARED]; /* 1-sigma from the joint covariance (NaN not fitted) */
    int fitted[GAIT_FIT_N_SHARED];
    int at_bound[GAIT_FIT_N_SHARED];
    /* the same parameters from the strides' own fits, combined by
     * precision with their common prior counted once, and its sigma */
    double theta_separate[GAIT_FIT_N_SHARED], sigma_separate[GAIT_FIT_N_SHARED];
    gait_fit_walk_start start;       /* where the joint fit started */
    int start_stride;                /* GAIT_FIT_WALK_START_STRIDE: which stride's body; else -1 */
    double seg_mass_kg[4];           /* trunk, thigh, shank, foot: the mean over the used strides */
    double rms_angle_deg, rms_pos_cm; /* over the used strides' data rows, at the solution */
    double rms_angle_deg_init, rms_pos_cm_init; /* at the start */
    double cost, cost_init, s2;      /* s2: the variance factor, tau included */
    double tau;                      /* the used strides' rows' serial correlation, pooled */
    size_t n_sims, n_sim_failed;     /* the joint fit's simulated steps (the own fits' in stride[]) */
    /* each stride at the joint solution: status, iterations, s2 and tau
     * the walk's; theta_0..3 the shared; sigma from the joint covariance (NaN
     * when it has none); at_bound, the masses and step times, cost (its
     * data rows and own priors) and residuals its own at that solution;
     * flags, control_hz, n_params, n_rows, n_sims and the start's figures
     * its own fit's. A stride not used: its own fit's result; one a
     * cancel did not reach: status GAIT_FIT_CANCELLED, the prior, NaN. */
    int used[GAIT_FIT_WALK_MAX];
    gait_fit_result stride[GAIT_FIT_WALK_MAX];
    /* each stride's own fit, the joint fit's first step: what
     * gait_fit_solve gives that stride alone (status CANCELLED when a
     * cancel came before it), for callers that want both */
    gait_fit_result own[GAIT_FIT_WALK_MAX];
} gait_fit_walk_result;

/* Workspace for up to GAIT_FIT_WALK_MAX strides (o may be NULL: defaults;
 * options.cancelled is polled by the strides' fits and at every joint
 * iteration). */
int gait_fit_walk_setup(gait_fit_walk **out, const gait_fit_options *o, gait_error *err);
void gait_fit_walk_cleanup(gait_fit_walk *w);
/* The body of every stride added from now on (gait_fit_set_body's rules);
 * it drops the strides added. */
int gait_fit_walk_set_body(gait_fit_walk *w, const gait_fit_body *b, gait_error *err);
/* Add a stride (gait_fit_update's checks; on failure nothing is added);
 * GAIT_ERANGE when the walk holds GAIT_FIT_WALK_MAX already. */
int gait_fit_walk_add(gait_fit_walk *w, const struct gait_stride *s, gait_error *err);
size_t gait_fit_walk_n(const gait_fit_walk *w);
/* Drop the strides added (the body stays). */
void gait_fit_walk_reset(gait_fit_walk *w);
/* Fit the strides added; the outcome is in res->status (GAIT_FIT_SIM_FAILED
 * when no stride simulates). GAIT_ESTATE before an add. */
int gait_fit_walk_solve(gait_fit_walk *w, gait_fit_walk_result *res, gait_error *err);

/* Dimensionless features for the signature's model group (gait/signature.h,
 * GAIT_SIG_N_MODEL = 16 >= 8): writes min(cap, 8) values, returns the count
 * GAIT_FIT_N_FEATURES (or GAIT_EINVAL for NULL). In order:
 *   thigh_mass_log, shank_mass_log, foot_mass_log  theta_0..2
 *   track_effort_log10                            theta_3 (rho)
 *   step_time_a_log, step_time_b_log              theta_4, 5
 *   step_time_a_froude, step_time_b_froude        T_ref / sqrt(leg / g)
 * All NaN when res->status is GAIT_FIT_SIM_FAILED. The signature's model
 * array is double: copy with a cast (sig.model[i] = feat[i], n_model = 8). */
#define GAIT_FIT_N_FEATURES 8
int gait_fit_features(const gait_fit_result *r, float *out, size_t cap);
/* "thigh_mass_log", ... (NULL out of range). */
const char *gait_fit_feature_name(size_t i);
/* "thigh_mass_log", ... for theta indices. */
const char *gait_fit_param_name(size_t i);
const char *gait_fit_status_name(gait_fit_status s);

#ifdef __cplusplus
}
#endif

#endif
