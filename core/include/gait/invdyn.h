/* gaitid core: sagittal inverse dynamics with ground reaction forces, joint
 * powers and work, the energy criteria of the amputee study and
 * centre-of-mass energetics.
 *
 * After "Investigation of amputee walking on the above-knee prosthesis"
 * (9-link sagittal chain: trunk, and per leg thigh, shank, foot, toes; the
 * criteria J2..J4; the centre of mass from the ground reaction forces; the
 * lower limit of energy losses over a double step) and Winter, Biomechanics
 * and Motor Control of Human Movement, ch. 5 (bottom-up Newton-Euler).
 *
 * Frames and signs (the same as gait/kin.h and gait/model.h)
 * ---------------------------------------------------------
 * Sagittal plane: x forward along the progression, y up, metres; a
 * "moment" in 2D is counter-clockwise positive as seen from the subject's
 * right side (the axis forward x up points to the right). The 2D cross
 * product is r x F = r_x F_y - r_y F_x.
 *
 * Raw joint moment M_i: the net (muscle) moment that the proximal segment
 * exerts on the distal segment of joint i, counter-clockwise positive, N m
 * (the body model's joint torque u_i). Reported moments are clinical
 * (Winter's internal moments): hip extensor +, knee extensor +, ankle
 * plantarflexor +, MTP plantarflexor +, i.e. moment = sign_i * M_i with
 * sign = -1, +1, -1, -1 (gait_dyn_clinical_sign). Joint power
 * P_i = M_i (omega_distal - omega_proximal) does not depend on the
 * convention: + is generation (concentric), - absorption.
 *
 * Units of the criteria, per joint i over one stride (double step) of
 * duration T, P = M g the body weight, L the length of the double step:
 *   J2_i = int_0^T |M_i| dt            N m s
 *   K    = T / (P L)                   s / (N m)  = s / J
 *   J3_i = K int_0^T |M_i| dt = K J2_i s^2         (NOT dimensionless)
 *   J4_i = K int_0^T M_i^2 dt          N m s^2    (= J s^2)
 * and the summary criterion is the sum over the joints of both legs.
 * Integrals are trapezoidal over the frames of the stride.
 *
 * Centre of mass from the ground reaction forces (the study's system /1/,
 * sagittal part):  M z'' = R_z - P,  M x'' = R_x  (here z is our y), with
 * the initial conditions from periodicity: z(T) = z(0), x(T) - x(0) = S
 * (S = the double-step length). Energy changes per time step dt (one
 * frame), with v^2 = x'^2 + z'^2 (sagittal: the lateral y' of the study is
 * not measured here):
 *   dT = M/2 [v^2(t + dt) - v^2(t)],  dPi = P [z(t + dt) - z(t)],
 * the lower limit of energy losses over a double step = sum of the positive
 * dT + sum of |dPi| over the negative dPi. External work on the centre of
 * mass: int F . v dt split by sign (whole body and per limb).
 *
 * Bad input: NULL, non-finite parameters, a plate loaded (peak >= 5 x the
 * contact threshold) with no foot near its centre of pressure, too few
 * frames give an error (nothing written).
 * Missing kinematic samples (NaN) inside a trial give NaN moments at those
 * frames with GAIT_DYN_FLAG_GAP set; a stride touching such a frame is
 * rejected by gait_dyn_stride (GAIT_ENODATA, the frame named).
 *
 * No allocation in the per-frame loops; no globals; thread-safe on
 * distinct outputs.
 */
#ifndef GAIT_INVDYN_H
#define GAIT_INVDYN_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/trial.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Links per leg: thigh, shank, foot, toes (9-link model: 4). */
#define GAIT_DYN_MAX_LINKS 4
/* Joints per leg: hip, knee, ankle, MTP. Joint i is at the proximal end of
 * link i. */
#define GAIT_DYN_MAX_JOINTS 4
/* Points per leg in gait_dyn_motion: hip, knee, ankle, MTP, toe tip. */
#define GAIT_DYN_LEG_POINTS 5

enum {
    GAIT_DYN_HIP = 0,
    GAIT_DYN_KNEE = 1,
    GAIT_DYN_ANKLE = 2,
    GAIT_DYN_MTP = 3
};
/* Point indices of a leg. With 3 links the foot runs ankle -> TOE (MTP
 * unused); with 4 links foot = ankle -> MTP, toes = MTP -> TOE; with 2
 * links (5-link model) the shank ends at the ankle and carries the ground
 * force. */
enum {
    GAIT_DYN_PT_HIP = 0,
    GAIT_DYN_PT_KNEE = 1,
    GAIT_DYN_PT_ANKLE = 2,
    GAIT_DYN_PT_MTP = 3,
    GAIT_DYN_PT_TOE = 4
};

/* "hip", "knee", "ankle", "mtp" ("?" out of range). */
const char *gait_dyn_joint_name(int joint);
/* +1 or -1: clinical (Winter) moment = sign * raw counter-clockwise moment
 * on the distal segment. Hip -1, knee +1, ankle -1, mtp -1. */
int gait_dyn_clinical_sign(int joint);

/* ------------------------------------------------------------------------
 * Body segment parameters
 * ------------------------------------------------------------------------ */

/* One rigid link, defined on the measured proximal -> distal points so that
 * it follows the measured segment length. */
typedef struct gait_dyn_segment {
    double mass;      /* kg, > 0 (trunk: 0 = no trunk) */
    double com_long;  /* centre of mass from the proximal point along proximal -> distal, fraction of that distance */
    double com_perp;  /* centre of mass offset perpendicular (+90 deg, counter-clockwise of the axis), same fraction */
    double inertia;   /* about the centre of mass, sagittal axis, kg m^2, >= 0 */
} gait_dyn_segment;

typedef struct gait_dyn_body {
    double mass;      /* whole body M, kg: P = M g (the criteria, the centre of mass) */
    double gravity;   /* g, m/s^2 (9.81) */
    size_t n_links;   /* per leg: 2, 3 or 4 */
    gait_dyn_segment leg[2][GAIT_DYN_MAX_LINKS]; /* [0 left, 1 right][thigh, shank, foot, toes] */
    gait_dyn_segment trunk; /* HAT: from the hip midpoint to the trunk top (neck); mass 0 = absent */
} gait_dyn_body;

struct gait_model_spec; /* gait/model.h */

/* Body from a body-model spec (gait_model_spec_default, then per-side
 * overrides such as a stump-prosthesis shank): leg 1 of the model goes to
 * side leg1_side (GAIT_SIDE_LEFT or RIGHT), leg 2 to the other; masses and
 * inertias as given, centres of mass converted to fractions of the model's
 * proximal -> distal point distance (feet: ankle -> toe tip, 9 links:
 * ankle -> MTP). Body mass = sum of the segment masses. */
int gait_dyn_body_from_model(const struct gait_model_spec *spec, gait_side leg1_side,
                             gait_dyn_body *out, gait_error *err);

/* Body from the tables alone: gait_model_spec_default for variant 5, 7 or
 * 9 links and table (a gait_bsp_table value: 0 de Leva male, 1 de Leva
 * female, 2 Dempster/Winter), both sides equal, then
 * gait_dyn_body_from_model; body mass = max(mass_kg, sum of segments). */
int gait_dyn_body_default(gait_dyn_body *out, int variant, int table, double height_m,
                          double mass_kg, gait_error *err);

/* Two links end to end on one axis as one: a (proximal, length la) and b
 * (distal, from a's distal point, length lb), e.g. a 9-link foot (ankle ->
 * MTP) and its toes (MTP -> tip) as the 7-link foot (ankle -> tip, la + lb),
 * the joint between them held:
 *   m = m_a + m_b,  x_c = (m_a x_a + m_b x_b) / m  (x_a = c_a la, x_b = la + c_b lb),
 *   I = I_a + m_a (x_a - x_c)^2 + I_b + m_b (x_b - x_c)^2  (parallel axes),
 * com_long = x_c / (la + lb), com_perp mass-weighted likewise. GAIT_EINVAL
 * for masses or lengths not > 0 or non-finite values; *out untouched then. */
int gait_dyn_segment_join(const gait_dyn_segment *a, double la, const gait_dyn_segment *b,
                          double lb, gait_dyn_segment *out, gait_error *err);

/* Check a body (n_links 2..4, masses > 0 for the links used, inertias >= 0,
 * everything finite, body mass >= the sum of the links). */
int gait_dyn_body_check(const gait_dyn_body *b, gait_error *err);

/* ------------------------------------------------------------------------
 * Input motion
 * ------------------------------------------------------------------------ */

/* Sagittal joint trajectories. Arrays may be the caller's own (then do not
 * call gait_dyn_motion_release) or allocated by gait_dyn_motion_alloc. */
typedef struct gait_dyn_motion {
    size_t n_frames;
    double rate_hz;
    double start_time_s;  /* time of frame 0 on the clock of the force plates' trial (plate sample 0 = time start_time_s) */
    size_t n_links;       /* per leg, as in the body */
    unsigned legs;        /* bit 0: left present, bit 1: right present */
    double *leg_xy;       /* [frame][side][GAIT_DYN_LEG_POINTS][2], m; NaN = missing */
    double *trunk_xy;     /* [frame][2] trunk top, or NULL (no trunk: no COM from kinematics, no estimation) */
    double *heel_xy;      /* [frame][side][2] or NULL: the heel, used only to assign plates to feet */
    unsigned char *contact; /* [frame][side] 1 = foot on the ground, or NULL: from the plates (estimation needs it) */
    double *pelvis_axis_xy; /* [frame][2] or NULL: a point on the pelvis' up axis (pelvis
                               markers, gait_kin_result_pelvis_axis): the hip's reference for
                               its angular velocity (omega_thigh - omega_pelvis: Plug-in Gait's
                               hip power; else the trunk's), the only one without a trunk
                               (trunk_xy NULL: a lower-body set); freed by
                               gait_dyn_motion_release */
} gait_dyn_motion;

/* Arrays for n_frames (all NaN, contact 0); trunk/heel/contact allocated when
 * the flags ask: with_trunk, with_heel, with_contact. */
int gait_dyn_motion_alloc(gait_dyn_motion *m, size_t n_frames, double rate_hz, size_t n_links,
                          int with_trunk, int with_heel, int with_contact, gait_error *err);
void gait_dyn_motion_release(gait_dyn_motion *m);

/* Sagittal plane of the lab: x = p . forward, y = p . up - floor_up. The
 * lateral axis forward x up points to the right of the walker. With
 * frames (gait_dyn_motion_from_kin: the kinematics' own projection,
 * gait_kin_result_headings) frame f of the motion has its own:
 * x = p . frames[4f..4f+2] + frames[4f+3], the lateral axis that heading x
 * up; frames points into the kinematics result (valid while it is), NULL:
 * forward at every frame. */
typedef struct gait_dyn_plane {
    double forward[3];
    double up[3];
    double floor_up;
    const double *frames;  /* [n_frames][4] or NULL */
    size_t n_frames;
} gait_dyn_plane;

struct gait_kin_result; /* gait/kin.h */

/* Motion from the kinematics pipeline (filtered, filled sagittal joints):
 * 3 links per leg (hip, knee, ankle, toe), trunk top = neck when present,
 * heels when present, contact from the kinematic events (heel strike to toe
 * off); plane from the pipeline's sagittal frame. *plane may be NULL. */
int gait_dyn_motion_from_kin(const struct gait_kin_result *k, gait_dyn_motion *m,
                             gait_dyn_plane *plane, gait_error *err);

/* ------------------------------------------------------------------------
 * Inverse dynamics of a trial
 * ------------------------------------------------------------------------ */

typedef struct gait_dyn_options {
    double kin_cutoff_hz;       /* zero-lag low-pass of the points before differentiation (gait_filtfilt); default 6; <= 0 none */
    double force_cutoff_hz;     /* the same filter on the ground reaction forces; default: equal to kin_cutoff_hz
                                   (NaN = follow kin_cutoff_hz); <= 0 none */
    double contact_threshold_n; /* vertical force above which a plate is loaded; default 20 N */
    double contact_max_dist_m;  /* farthest a foot may be from the centre of pressure at the loading onset; default 0.25 m */
    int estimate_forces;        /* 1: where motion->contact has a foot down without a plate, estimate its
                                   ground reaction from whole-body dynamics (needs the trunk and both
                                   legs); 0: such a foot gets no force (flagged) (default 1) */
    int cop_on_foot;            /* 1: an estimated foot's centre of pressure is held on the foot
                                   (GAIT_DYN_FLAG_COP_CLAMPED, below; default); 0: wherever the
                                   whole-body moment puts it (a simulator's pinned foot, which
                                   takes any moment from the ground) */
} gait_dyn_options;

void gait_dyn_options_default(gait_dyn_options *o);

/* Where the ground reaction force on a foot came from (per frame, side). */
enum {
    GAIT_DYN_SRC_NONE = 0,      /* no load (swing) */
    GAIT_DYN_SRC_PLATE = 1,     /* measured force plate(s) */
    GAIT_DYN_SRC_ESTIMATED = 2  /* whole-body dynamics, cosine transfer in double support, the
                                   centre of pressure held on the foot (GAIT_DYN_FLAG_COP_CLAMPED) */
};

/* Per-frame flags. */
enum {
    GAIT_DYN_FLAG_GAP = 1u << 0,        /* a needed point is missing: moments NaN */
    GAIT_DYN_FLAG_PLATE = 1u << 1,      /* some force measured */
    GAIT_DYN_FLAG_ESTIMATED = 1u << 2,  /* some force estimated */
    GAIT_DYN_FLAG_EDGE = 1u << 3,       /* first or last frame of a valid run (one-sided differences) */
    GAIT_DYN_FLAG_NO_TRUNK = 1u << 4,   /* no trunk: COM, trunk residual NaN */
    GAIT_DYN_FLAG_NO_FORCE = 1u << 5,   /* motion->contact has a foot down that got no force */
    GAIT_DYN_FLAG_PLATE_DROPPED = 1u << 6, /* a plate load peaking below 5 x the threshold, near no
                                             foot, was dropped (a larger one is an error) */
    GAIT_DYN_FLAG_COP_CLAMPED = 1u << 7 /* an estimated foot's centre of pressure, where the
                                           whole-body moment put it off the foot, held at the
                                           foot's edge (gait_dyn_result.cop_clamped, cop_excess) */
};

/* The foot's extent along the progression that an estimated centre of
 * pressure (on the floor, y = 0: x = M0 / Fy) is held in: from
 * min(ankle - 0.09, heel - 0.02, toe) to max(ankle + 0.18, toe + 0.05,
 * heel) m (an adult foot's sole from the heel's back to the hallux, see
 * invdyn.c). In double support the moment is first shared so that both
 * stay on their feet where that is possible (least squares from the
 * feet's middles under the bounds); what no placement on the feet gives,
 * the excess, is left out (the forces unchanged): the legs' moments, found
 * from the foot up, carry the force at its place on the foot, and the
 * excess arrives at the trunk as its residual (residual[2] = cop_excess
 * when every force is estimated), the hips' moments taking it from below
 * as the trunk no longer balances them. Measured feet are left as
 * measured. */

/* Curves of a trial (owned by the library: gait_dyn_result_free). Index
 * [f][s][j] = (f * 2 + s) * GAIT_DYN_MAX_JOINTS + j; joints beyond n_links
 * and absent legs are NaN. */
typedef struct gait_dyn_result {
    size_t n_frames;
    double rate_hz;
    double start_time_s;
    size_t n_links;
    unsigned legs;
    double *moment;        /* clinical moment (see top), N m */
    double *moment_raw;    /* counter-clockwise moment on the distal segment, N m */
    double *power;         /* W, + generation; hip: relative to the pelvis axis when the motion has
                              one (motion->pelvis_axis_xy, with or without a trunk: Plug-in Gait's
                              hip power; NaN at frames the axis misses), else to the trunk (the HAT
                              link standing in for the pelvis); NaN with neither */
    double *omega;         /* joint angular velocity omega_distal - omega_proximal, rad/s (the hip's
                              proximal: the pelvis axis, else the trunk, as for power) */
    double *reaction;      /* [f][s][j][2]: joint force on the distal segment from the proximal one, N */
    double *grf;           /* [f][s][3]: ground force on the foot Fx, Fy (N) and its moment about the
                              sagittal origin (N m): the centre of pressure on y = c is x = (M0 + c Fx) / Fy */
    unsigned char *source; /* [f][s]: GAIT_DYN_SRC_* */
    unsigned char *no_force; /* [f][s]: 1 where motion->contact has the foot down and it got no
                                force, measured or estimated (GAIT_DYN_FLAG_NO_FORCE per side) */
    unsigned char *cop_clamped; /* [f][s]: 1 where the foot's force was estimated and its centre
                                   of pressure held at the foot's edge (GAIT_DYN_FLAG_COP_CLAMPED
                                   per side) */
    double *cop_excess;    /* [f]: the moment about the origin (N m) the whole-body dynamics asked
                              of the estimated feet beyond what their centres of pressure on the
                              feet give: left to the trunk residual; 0 elsewhere */
    unsigned char *flags;  /* [f]: GAIT_DYN_FLAG_* */
    double *com;           /* [f][2] whole-body centre of mass from the segments, m (NaN without trunk) */
    double *com_acc;       /* [f][2] its acceleration, m/s^2 */
    double *residual;      /* [f][3] trunk residual: force x, y (N), moment (N m); 0 for consistent data
                              (the moment: cop_excess where a centre of pressure was held on the foot) */
} gait_dyn_result;

/* Whole trial: filter and differentiate the points (central differences),
 * resample the plates to the frames (mean over each frame interval,
 * moment-weighted centre of pressure), filter them alike, assign each
 * loaded interval of a plate to the foot nearest its centre of pressure at
 * the onset, estimate forces where there are none and contact says so,
 * then Newton-Euler per leg from the distal link up and the trunk from the
 * hips. plates (a trial with force plates in the lab frame, may be NULL),
 * plane (lab -> sagittal for the plates; NULL = identity: forward +x,
 * up +y, floor 0) and opt (NULL = defaults). */
int gait_dyn_solve(const gait_dyn_body *body, const gait_dyn_motion *motion,
                   const gait_trial *plates, const gait_dyn_plane *plane,
                   const gait_dyn_options *opt, gait_dyn_result **out, gait_error *err);
void gait_dyn_result_free(gait_dyn_result *r);

/* One foot's measured ground reaction in the lab: force x, y, z (N),
 * centre of pressure x, y, z (m), free moment (N m). */
#define GAIT_DYN_FOOT_VALUES 7

/* The plates' forces per foot at each frame of a trial solved with them
 * (r = gait_dyn_solve of motion m with plates t and plane), in the lab, as
 * a capture system that assigns its plates to the feet streams them
 * (gait/v1 Frame.forces): out[(f * 2 + side) * GAIT_DYN_FOOT_VALUES + k];
 * NaN where the foot has no plate force at frame f. The feet are r's (a
 * foot measured at f: GAIT_DYN_SRC_PLATE), each loaded plate to the
 * nearest such foot's ankle; each plate's samples averaged over the
 * frame's interval, as gait_dyn_solve resamples them (two plates under
 * one foot: forces summed, centres of pressure weighted by their vertical
 * forces). out holds m->n_frames * 2 * GAIT_DYN_FOOT_VALUES doubles. */
int gait_dyn_foot_forces(const gait_trial *t, const gait_dyn_plane *plane,
                         const gait_dyn_motion *m, const gait_dyn_result *r, double *out,
                         gait_error *err);

/* A plate's samples s[0 .. n) over a frame's interval of n_window samples
 * (n <= n_window: those the interval has beyond s, outside the recording
 * or not received, count as unloaded), as gait_dyn_plate_at averages
 * them: out = mean force, centre of pressure weighted by |F . up|, mean
 * free moment; *load_n the mean |F . up|. A sample without a finite
 * force and centre of pressure counts as unloaded. out NaN and *load_n 0
 * when none is loaded. gait replay's plates and gait bridge's QTM plates
 * take these. GAIT_EINVAL for NULL or n > n_window (out untouched). */
int gait_dyn_plate_mean(const gait_force_sample *s, size_t n, size_t n_window, const double up[3],
                        double out[GAIT_DYN_FOOT_VALUES], double *load_n, gait_error *err);

/* Plate p of trial t over the frame interval around time tf (s, the
 * trial's clock; frame period dt), in the lab, as a capture system streams
 * a plate (gait/v1 Frame.plates): out = mean force (N), centre of pressure
 * weighted by |F . up| (m), mean free moment (N m); *load_n the mean
 * |F . up| (0 when no sample of the interval has a centre of pressure: out
 * NaN then). gait_dyn_foot_forces and gait replay's plates take these. */
int gait_dyn_plate_at(const gait_trial *t, size_t p, double tf, double dt, const double up[3],
                      double out[GAIT_DYN_FOOT_VALUES], double *load_n, gait_error *err);

/* ------------------------------------------------------------------------
 * Live plates: a capture system's plates, not assigned to the feet, frame
 * by frame (gaitd: gait/v1 Frame.plates)
 * ------------------------------------------------------------------------ */

/* gait_dyn_solve's rule made causal. A plate is loaded while its vertical
 * force |F . up| exceeds threshold_n. A loaded plate is given to a foot
 * once its force reaches decide_n (the offline rule decides at a quarter
 * of the contact's peak, which a live stream cannot know; until then its
 * force goes to no foot, and the kinetics estimate that foot's): to the
 * foot nearest its centre of pressure, by the 3D form of gait_dyn_solve's
 * distance (the horizontal gap between the point and the foot's extent,
 * ankle, heel and toe, plus the height of the foot's lowest point above
 * it); no foot within max_dist_m: the contact is dropped until the plate
 * is unloaded (counted). Forces of two plates under one foot add, their
 * centres of pressure weighted by vertical force, free moments add.
 * State per stream (no allocation; fields are the function's). */
#define GAIT_DYN_LIVE_PLATES 8

#define GAIT_DYN_LIVE_PENDING 16 /* a contact's undecided frames kept to be given back */

typedef struct gait_dyn_live_plates {
    double threshold_n;  /* default 20 N (gait_dyn_options.contact_threshold_n) */
    double decide_n;     /* default 100 N (the offline rule drops contacts below 5 x threshold) */
    double max_dist_m;   /* default 0.25 m (gait_dyn_options.contact_max_dist_m) */
    signed char side[GAIT_DYN_LIVE_PLATES]; /* -3 dropped, -2 unloaded, -1 undecided, 0 left, 1 right */
    unsigned long n_assigned, n_dropped;    /* contacts given to a foot, dropped */
    /* a contact's loaded frames before its decision (the latest
     * GAIT_DYN_LIVE_PENDING, oldest first), given back by
     * gait_dyn_live_plates_backfill once decided */
    unsigned char n_pending[GAIT_DYN_LIVE_PLATES];
    unsigned decided_now; /* bit p: plate p decided by the last frame */
    double pending[GAIT_DYN_LIVE_PLATES][GAIT_DYN_LIVE_PENDING][GAIT_DYN_FOOT_VALUES];
} gait_dyn_live_plates;

void gait_dyn_live_plates_init(gait_dyn_live_plates *lp);

/* One frame: n plates (index[i] < GAIT_DYN_LIVE_PLATES, each at most once;
 * values[i]: force, centre of pressure, free moment in the lab, N, m, N m),
 * the feet's points in the lab (feet[side][0..2] = ankle, heel, toe, m;
 * NaN unknown), up the lab's unit up vector. out[side] (GAIT_DYN_FOOT_VALUES
 * each, gait_dyn_foot_forces' layout): the foot's plate forces, NaN where
 * it has none. Returns the number of feet with a force, or GAIT_EINVAL
 * (an index out of range or twice, a non-finite value: the frame's plates
 * are then not used, out all NaN, the state unchanged). */
int gait_dyn_live_plates_frame(gait_dyn_live_plates *lp, size_t n, const unsigned *index,
                               const double (*values)[GAIT_DYN_FOOT_VALUES],
                               const double feet[2][3][3], const double up[3],
                               double out[2][GAIT_DYN_FOOT_VALUES], gait_error *err);

/* What the offline rule gives a contact from its onset, and the live one
 * only from its decision: the contacts decided by the last
 * gait_dyn_live_plates_frame, their loaded frames before it (at most
 * GAIT_DYN_LIVE_PENDING, oldest first), for the caller to give to the
 * foot in its record of those frames (gait_dyn_foot_merge). */
typedef struct gait_dyn_live_backfill {
    size_t n;
    struct {
        unsigned age; /* frames before the last one (1: the one before it) */
        int side;     /* 0 left, 1 right */
        double v[GAIT_DYN_FOOT_VALUES];
    } e[GAIT_DYN_LIVE_PLATES * GAIT_DYN_LIVE_PENDING];
} gait_dyn_live_backfill;

/* Those entries into bf; their number. */
size_t gait_dyn_live_plates_backfill(const gait_dyn_live_plates *lp, gait_dyn_live_backfill *bf);

/* A plate's values v (GAIT_DYN_FOOT_VALUES) added to a foot's o (NaN:
 * none yet): forces and free moments add, the centres of pressure
 * weighted by their vertical forces (|F . up|), as two plates under one
 * foot are. */
void gait_dyn_foot_merge(double o[GAIT_DYN_FOOT_VALUES], const double v[GAIT_DYN_FOOT_VALUES],
                         const double up[3]);

/* ------------------------------------------------------------------------
 * One chain, one instant (exact kinematics: simulators, the model check)
 * ------------------------------------------------------------------------ */

/* Kinematic state of one link: its two defining points, the acceleration of
 * its centre of mass and its angular velocity and acceleration. */
typedef struct gait_dyn_link_state {
    double prox[2], dist[2]; /* m */
    double com_acc[2];       /* m/s^2 */
    double omega, alpha;     /* rad/s, rad/s^2 (counter-clockwise) */
} gait_dyn_link_state;

/* Bottom-up Newton-Euler on links 0 (proximal) .. n - 1 (distal), each
 * segment i: F_p = m a_c - m g - F_d - F_ext,
 *            M_p = I alpha - M_d - (p - c) x F_p - (d - c) x F_d - M_ext(c).
 * ext = {Fx, Fy, M0} (force on link ext_link and its moment about the
 * origin), or NULL. moment[i] (raw, on link i from link i - 1) and
 * force[i] (may be NULL) get the joint loads at the proximal point of each
 * link. */
int gait_dyn_chain(const gait_dyn_segment *seg, const gait_dyn_link_state *st, size_t n,
                   double gravity, const double ext[3], size_t ext_link, double *moment,
                   double (*force)[2], gait_error *err);

/* ------------------------------------------------------------------------
 * Energy criteria and centre of mass
 * ------------------------------------------------------------------------ */

typedef struct gait_dyn_criteria {
    double J2;  /* int |M| dt, N m s */
    double J3;  /* K int |M| dt, s^2 */
    double J4;  /* K int M^2 dt, N m s^2 */
} gait_dyn_criteria;

/* Criteria of one moment curve: n samples M[i * stride] at dt spanning one
 * stride of duration T = (n - 1) dt, body weight P (N), double-step length
 * L (m). GAIT_ENONFINITE when a sample is NaN, GAIT_EINVAL for n < 2 or a
 * non-positive P, L, dt. */
int gait_dyn_criteria_compute(const double *M, size_t n, size_t stride, double dt,
                              double weight_n, double step_length_m, gait_dyn_criteria *out,
                              gait_error *err);

/* Centre of mass over one stride by integrating M x'' = Fx, M y'' = Fy - P
 * (n samples at dt, total ground force), with x(T) - x(0) = S, y periodic
 * (the mean acceleration of y over the stride is removed first: it is the
 * body-weight mismatch, returned in *weight_ratio = mean Fy / P when not
 * NULL), x(0) = x0 and mean y = y_mean (force integration cannot know
 * them: take them from kinematics or 0). Outputs x, y, vx, vy (n each;
 * vx, vy may be NULL). Trapezoidal integration. */
int gait_dyn_com_integrate(const double *fx, const double *fy, size_t n, double dt,
                           double mass, double gravity, double S, double x0, double y_mean,
                           double *x, double *y, double *vx, double *vy, double *weight_ratio,
                           gait_error *err);

typedef struct gait_dyn_com_energetics {
    double weight_ratio;   /* mean vertical ground force / P over the stride (1 for steady gait) */
    double y_excursion;    /* max - min height of the centre of mass, m */
    double kinetic_pos;    /* sum of the positive dT, J */
    double potential_neg;  /* sum of |dPi| over the negative dPi, J */
    double loss_lower_limit; /* kinetic_pos + potential_neg: the study's lower limit of losses, J */
    double work_pos, work_neg;          /* int F . v dt split by sign, whole body, J (work_neg <= 0) */
    double work_pos_leg[2], work_neg_leg[2]; /* the same per limb (individual limbs), J */
    double rms_kin[2];     /* RMS difference x, y to the kinematic centre of mass (after matching x0 and
                              mean y), m; NaN without kinematic COM */
} gait_dyn_com_energetics;

/* Energetics from a centre-of-mass curve (n samples at dt: x, y, vx, vy)
 * and the ground forces per leg (fleg: [i][side][2], may be NULL: then
 * fx, fy total only). */
int gait_dyn_com_energetics_compute(const double *x, const double *y, const double *vx,
                                    const double *vy, const double *fx, const double *fy,
                                    const double *fleg, size_t n, double dt, double mass,
                                    double gravity, gait_dyn_com_energetics *out,
                                    gait_error *err);

/* ------------------------------------------------------------------------
 * Strides
 * ------------------------------------------------------------------------ */

typedef struct gait_dyn_joint_summary {
    double peak_max, peak_min;       /* largest and smallest clinical moment, N m */
    double work_pos, work_neg;       /* int max(P, 0) dt, int min(P, 0) dt over the stride, J */
    double work_pos_phase[2];        /* [0 stance, 1 swing] of this leg (contact), J */
    double work_neg_phase[2];
    gait_dyn_criteria crit;
} gait_dyn_joint_summary;

enum {
    GAIT_DYN_STRIDE_ESTIMATED = 1u << 0, /* some force estimated */
    GAIT_DYN_STRIDE_PARTIAL_FORCE = 1u << 1, /* a foot down (motion->contact) got no force on some
                                                frames; beyond 5 % of the frames the centre-of-mass
                                                figures are NaN (the forces do not hold the body) */
    GAIT_DYN_STRIDE_NO_TRUNK = 1u << 2,
    GAIT_DYN_STRIDE_LEG_UNKNOWN = 1u << 3, /* a leg down without a force on more than
                                             GAIT_DYN_NO_FORCE_MAX of the frames: its joints and
                                             the totals NaN */
    GAIT_DYN_STRIDE_COP_CLAMPED = 1u << 4 /* a leg's estimated centre of pressure held at its
                                             foot's edge on more than GAIT_DYN_COP_CLAMP_MAX of
                                             its estimated frames (cop_legs): its moments rest on
                                             the bound, not on the whole-body dynamics, on most
                                             of its stance; the figures are still given */
};

/* The share of a leg's estimated frames beyond which its clamped centre of
 * pressure flags the stride (GAIT_DYN_STRIDE_COP_CLAMPED): most of its
 * stance. */
#define GAIT_DYN_COP_CLAMP_MAX 0.5

/* The share of a stride's frames a leg may be down without a force (its
 * foot down by the events before the plate's load rises, or after it has
 * fallen: little force missed) and its moments still count. */
#define GAIT_DYN_NO_FORCE_MAX 0.1

typedef struct gait_dyn_stride_summary {
    size_t f0, f1;                /* first and last frame (inclusive) */
    double t0, t1;                /* trial time, s */
    double T, L, P, K;            /* s, m, N, s / (N m) */
    unsigned flags;               /* GAIT_DYN_STRIDE_* */
    unsigned char source_mask;    /* OR of the GAIT_DYN_SRC_* bits (1 << src) met */
    size_t no_force[2];           /* frames each foot was down without a force (a lower-body set
                                     off the plates: no trunk to estimate it by) */
    unsigned legs_unknown;        /* bit s: leg s down without a force beyond
                                     GAIT_DYN_NO_FORCE_MAX (its joints NaN) */
    size_t est_frames[2];         /* frames each foot's force was estimated (GAIT_DYN_SRC_ESTIMATED) */
    size_t cop_clamped[2];        /* of those, the frames its centre of pressure was held at the
                                     foot's edge (gait_dyn_result.cop_clamped) */
    unsigned cop_legs;            /* bit s: cop_clamped[s] > GAIT_DYN_COP_CLAMP_MAX est_frames[s] */
    double cop_excess_max;        /* largest |cop_excess| over the stride's frames, N m (0: none):
                                     the moment the clamps left to the trunk residual */
    gait_dyn_joint_summary joint[2][GAIT_DYN_MAX_JOINTS]; /* [side][joint]; NaN when absent */
    gait_dyn_criteria total;      /* sums over all joints present */
    gait_dyn_com_energetics com;  /* from the ground forces; NaN when a foot's force is unknown */
} gait_dyn_stride_summary;

/* Summaries of the stride of frames f0..f1 (inclusive: heel strike to the
 * next heel strike of one side) with double-step length L (m, for K) and
 * com_shift_m, the displacement S of the centre of mass in the lab over the
 * stride for the force integration: L overground, 0 on a treadmill (NaN =
 * L). The energetics are taken in the frame in which the centre of mass
 * progresses by L (the belt's frame on a treadmill: vx + (L - S) / T); the
 * comparison with the kinematic centre of mass in the lab frame.
 * GAIT_ENODATA when a frame of it has a gap (named). */
int gait_dyn_stride(const gait_dyn_result *r, const gait_dyn_body *body, size_t f0, size_t f1,
                    double step_length_m, double com_shift_m, gait_dyn_stride_summary *out,
                    gait_error *err);

/* Energy features of one stride for a gait signature (gait/signature.h
 * energy group, GAIT_SIG_N_ENERGY = 8), per kg of body mass M:
 *   [0] J2 hip (left + right) / M      N m s / kg
 *   [1] J2 knee / M                    N m s / kg
 *   [2] J2 ankle / M                   N m s / kg
 *   [3] J3 total                       s^2 (already relative: K = T / (P L))
 *   [4] J4 total / M                   N m s^2 / kg
 *   [5] positive joint work, all joints / M   J / kg (NaN without hip power)
 *   [6] negative joint work, all joints / M   J / kg
 *   [7] lower limit of energy losses of the centre of mass / M   J / kg
 * NaN where the stride does not tell (absent joint, no trunk, partial
 * forces). */
#define GAIT_DYN_N_SIG_ENERGY 8
int gait_dyn_signature_energy(const gait_dyn_stride_summary *s, double body_mass_kg,
                              double out[GAIT_DYN_N_SIG_ENERGY], gait_error *err);

/* ------------------------------------------------------------------------
 * One stride on its own: the live path and the signature's energy group
 * ------------------------------------------------------------------------ */

struct gait_stride; /* gait/kin.h */

/* Inverse dynamics of a single stride of the kinematics pipeline
 * (gait/kin.h: its raw_xy and its events), without force plates: the
 * ground reaction is estimated from whole-body dynamics
 * (estimate_forces, cosine transfer in double support, the centres of
 * pressure held on the feet: the summary's est_frames, cop_clamped and
 * GAIT_DYN_STRIDE_COP_CLAMPED) with the feet down as the stride's events
 * say: this side from 0 to foot_off and at the end strike, the other side
 * from 0 to opp_foot_off and from opp_foot_strike on; at sample 0 both
 * feet are down, the other foot trailing (the one further back). It needs hip, knee, ankle and toe of both legs in raw_xy at every
 * sample, and the opposite foot's events (GAIT_ENODATA, naming what is
 * missing, otherwise); the neck (the trunk) at every sample for the
 * estimate: a lower-body set (no neck in any sample) has no trunk, its
 * feet down take the forces measured (grf) or none (the summary's
 * no_force; a leg without one beyond GAIT_DYN_NO_FORCE_MAX: NaN), and a
 * neck missing in some samples only is a gap; the pelvis axis
 * (PELVIS_UP) is the hip's reference when the stride has it
 * (GAIT_STRIDE_HIP_PELVIS). The double-step length L is the stride length
 * (belt travel included on a treadmill), the centre of mass shift S the hip
 * midpoint's displacement over the stride (about 0 on a treadmill).
 * raw_xy is the pipeline's filtered signal: it is not filtered again
 * (kin_cutoff_hz 0 unless opt says otherwise); the first and last samples
 * take one-sided differences (GAIT_DYN_FLAG_EDGE).
 *
 * The work is sized once (setup) for GAIT_STRIDE_MAX_RAW samples and owns
 * the motion, the solve's arrays and its result: _solve allocates nothing
 * (a worker calls it for every stride). One work per thread. */
typedef struct gait_dyn_stride_work gait_dyn_stride_work;

int gait_dyn_stride_work_setup(gait_dyn_stride_work **out, gait_error *err);
/* grf (or NULL): ground reaction forces measured per foot at the stride's
 * samples, [i][side][3] = Fx, Fy (N) and their moment about the sagittal
 * origin M0 (N m) in raw_xy's frame (gait_dyn_stride_grf_from_lab); NaN
 * where none was measured: those feet, when down, are estimated from the
 * rest. opt NULL: defaults with kin_cutoff_hz 0. *out untouched on
 * failure. */
int gait_dyn_stride_work_solve(gait_dyn_stride_work *w, const gait_dyn_body *body,
                               const struct gait_stride *st, const double *grf,
                               const gait_dyn_options *opt, gait_dyn_stride_summary *out,
                               gait_error *err);
/* One foot's force measured in the lab (force N, centre of pressure m,
 * the lab's axes) at raw sample `sample` as grf's entry for a stride, in
 * the joints' projection of that sample (h = raw_frame[sample], gait/kin.h):
 * Fx = F . h, Fy = F . up, the centre of pressure at (c . h + shift,
 * c . up - floor_y), M0 = x Fy - y Fx. GAIT_ENODATA when the stride has no
 * frame (from the wire), GAIT_EINVAL past its samples. */
int gait_dyn_stride_grf_from_lab(const struct gait_stride *st, size_t sample, const double force[3],
                                 const double cop[3], double out[3], gait_error *err);
/* The curves of the last successful solve (frame i = raw_xy sample i), or
 * NULL before one; valid until the next solve. */
const gait_dyn_result *gait_dyn_stride_work_result(const gait_dyn_stride_work *w);
void gait_dyn_stride_work_cleanup(gait_dyn_stride_work *w);

/* The signature's energy group of one stride (gait_dyn_signature_energy
 * on gait_dyn_stride_work_solve) with a body from Dempster and Winter's
 * sex-neutral table scaled to height_m (the walker's stature) and a
 * nominal mass: every feature is per kilogram and the table's segment
 * masses and inertias are proportional to body mass, so the features do
 * not depend on it. summary may be NULL. */
int gait_dyn_stride_energy(gait_dyn_stride_work *w, const struct gait_stride *st,
                           double height_m, double out[GAIT_DYN_N_SIG_ENERGY],
                           gait_dyn_stride_summary *summary, gait_error *err);
/* The same with the caller's body (3 links per leg: a prosthesis' own
 * segments on its side, a known body mass) and measured forces (grf as
 * gait_dyn_stride_work_solve's, or NULL): the features per kilogram of
 * body->mass. */
int gait_dyn_stride_energy_body(gait_dyn_stride_work *w, const struct gait_stride *st,
                                const gait_dyn_body *body, const double *grf,
                                double out[GAIT_DYN_N_SIG_ENERGY],
                                gait_dyn_stride_summary *summary, gait_error *err);

/* ------------------------------------------------------------------------
 * Two sessions (e.g. two prostheses on one person)
 * ------------------------------------------------------------------------ */

typedef struct gait_dyn_compare_row {
    char name[48];        /* "J2 knee_r", "J4 total", "loss_lower_limit", "work_pos hip_l", ... */
    const char *unit;     /* static: "N m s", "s^2", "N m s^2", "J", "N m" */
    double mean[2], sd[2];/* per session over strides (sd NaN for n < 2) */
    size_t n[2];
    double diff;          /* mean[1] - mean[0] */
    double welch_t;       /* diff / sqrt(sd0^2/n0 + sd1^2/n1), NaN when undefined */
    double welch_df;      /* Welch-Satterthwaite degrees of freedom */
} gait_dyn_compare_row;

/* Every criterion of two sets of strides side by side; writes at most cap
 * rows, *n_rows gets the count (GAIT_DYN_COMPARE_MAX_ROWS is always
 * enough). */
#define GAIT_DYN_COMPARE_MAX_ROWS 160
int gait_dyn_compare(const gait_dyn_stride_summary *a, size_t na,
                     const gait_dyn_stride_summary *b, size_t nb, gait_dyn_compare_row *rows,
                     size_t cap, size_t *n_rows, gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
