/* gaitid core: kinematics. Canonical joints from any marker set, the
 * sagittal frame, zero-lag filtering and gap filling, gait events, strides
 * with time-normalised segment and joint angles and spatiotemporal
 * parameters; in batch (a whole trial) and streaming (frames pushed one at
 * a time) form.
 *
 * Conventions (used by the body model, dynamics, identification, daemon):
 *
 * - Sagittal frame: 2D, x forward along the direction of progression, y up,
 *   metres. The direction of progression is local: the horizontal pelvis
 *   displacement over +-0.5 s around each frame (curved walks follow; the
 *   lateral sway of a stride cancels), so a stream window and the whole
 *   trial give the same projection. x is taken about a point o that moves
 *   with the walker (the midpoint of the pelvis samples that give the
 *   heading f), placed on the window's axis F: x = (p - o) . f + o . F, so
 *   that moving the lab's origin moves every x by one constant (p . f
 *   alone would move with the heading: false accelerations in the
 *   dynamics); a stride record takes its middle sample's heading for F.
 *   y = 0 at the floor (the lowest foot point of the trial; of the stride
 *   in a stride record); where the heading is F, x = p . F (0 at the lab's
 *   origin).
 * - Segment angles (degrees), absolute, counter-clockwise positive in the
 *   sagittal frame (x forward, y up), the references of gait/model.h:
 *     thigh (hip->knee), shank (knee->ankle): 0 when the vector from the
 *       proximal to the distal joint points straight down; theta =
 *       atan2(u_x, -u_y). A thigh swung forward is positive.
 *     trunk (pelvis->neck): 0 when pointing straight up; theta =
 *       atan2(-u_x, u_y). A forward lean is negative (clockwise).
 *     foot: the heel->toe line, 0 when horizontal pointing forward; theta =
 *       atan2(u_y, u_x); positive lifts the toes. Without a heel point
 *       (Kinect) the ankle->toe line plus options.foot_offset_deg (the
 *       heel->toe line plus options.heel_offset_deg: a static trial's).
 *     pelvic tilt (a lower-body marker set's pelvis frame): the lean of its
 *       up axis (perpendicular to the ASIS line and the ASIS-PSIS line)
 *       from the vertical, forward positive, i.e. minus the trunk's
 *       convention: anterior tilt is positive, as Plug-in Gait's
 *       PelvisAngles X and the normative tables read (about +10 deg in
 *       normal gait, the ASIS below the PSIS).
 * - Joint angles (degrees) as clinicians read them, sagittal only:
 *     hip flexion  = theta_thigh - theta_trunk   (trunk stands in for the
 *                    pelvis: clinical hip flexion also holds pelvic tilt,
 *                    about +10 deg in normal gait)
 *     knee flexion = theta_thigh - theta_shank   (0 straight, + flexed)
 *     ankle dorsiflexion = theta_foot - theta_shank (0 with the foot square
 *                    to the shank, + dorsiflexion).
 * - Gait cycle: a stride of one side runs from its heel strike to its next
 *   heel strike; time-normalised curves have GAIT_STRIDE_POINTS = 101
 *   samples at 0, 1, ..., 100 % of the cycle.
 *
 * The streaming pipeline gives the same strides as the batch pipeline on the
 * same frames (see gait_kin_stream_push for the tolerance).
 */
#ifndef GAIT_KIN_H
#define GAIT_KIN_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/model.h" /* GAIT_SEG_TRUNK: segment index 0 in both */
#include "gait/trial.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------
 * Canonical joints
 * ------------------------------------------------------------------------ */

/* Canonical joints: whatever the marker set, the pipeline works on these.
 * PELVIS is the bottom of the trunk segment (mid hip joint centres when the
 * hips are computed from pelvis markers, Kinect SpineBase, Winter's hip);
 * NECK the top (C7 or shoulder midpoint, Kinect Neck, Winter's rib cage). */
typedef enum gait_kin_joint {
    GAIT_JOINT_PELVIS = 0,
    GAIT_JOINT_NECK = 1,
    GAIT_JOINT_HIP_L = 2,
    GAIT_JOINT_KNEE_L = 3,
    GAIT_JOINT_ANKLE_L = 4,
    GAIT_JOINT_HEEL_L = 5,
    GAIT_JOINT_TOE_L = 6,
    GAIT_JOINT_SHOULDER_L = 7,
    GAIT_JOINT_HIP_R = 8,
    GAIT_JOINT_KNEE_R = 9,
    GAIT_JOINT_ANKLE_R = 10,
    GAIT_JOINT_HEEL_R = 11,
    GAIT_JOINT_TOE_R = 12,
    GAIT_JOINT_SHOULDER_R = 13,
    /* A point on the pelvis frame's up axis, 0.5 m above PELVIS (marker
     * sets with pelvis markers: ASIS and PSIS or sacrum): with it hip
     * flexion is the thigh's against the pelvis, as the clinical models
     * define it, and the pelvic tilt is measured, while NECK keeps the
     * trunk (GAIT_STRIDE_HIP_PELVIS, GAIT_STRIDE_PELVIS_TILT). A lower-body
     * set (Plug-in Gait without C7 or shoulders) has no NECK: the trunk is
     * unknown (its angle and length NaN, no trunk in the dynamics). */
    GAIT_JOINT_PELVIS_UP = 14,
    GAIT_JOINT_COUNT = 15
} gait_kin_joint;

/* Joint of a side: gait_joint_side(GAIT_JOINT_KNEE_L, GAIT_SIDE_RIGHT) is
 * GAIT_JOINT_KNEE_R (left-side joints are 2..7, right 8..13). */
#define GAIT_JOINT_SIDE_OFFSET 6
int gait_joint_side(int left_joint, gait_side side);
/* "pelvis", "neck", "hip_l", ... (NULL when out of range). */
const char *gait_kin_joint_name(int joint);

/* Marker sets recognised from the point labels. */
typedef enum gait_markerset {
    GAIT_MARKERSET_UNKNOWN = 0,
    GAIT_MARKERSET_PIG = 1,       /* Plug-in Gait lower body: LASI RASI (LPSI RPSI | SACR) LKNE LANK LHEE LTOE ... */
    GAIT_MARKERSET_WINTER = 2,    /* Winter Table A.1: RIB CAGE, RIGHT HIP/KNEE/FIBULA/ANKLE/HEEL/MT5/TOE */
    GAIT_MARKERSET_OPENSIM = 3,   /* OpenSim subject01: R.ASIS L.ASIS V.Sacral thigh/shank clusters, R.Heel ... */
    GAIT_MARKERSET_KINECT = 4,    /* Kinect v2 joints: HipL KneeL AnkleL FootL SpineBase Neck ... */
    GAIT_MARKERSET_CANONICAL = 5  /* labels are gait_joint_name() names */
} gait_markerset;

const char *gait_markerset_name(gait_markerset m); /* "pig", "winter", ... */
/* Recognise the marker set from the labels of t (GAIT_MARKERSET_UNKNOWN
 * when none fits: then gait_kin_joints_from_trial fails naming the missing
 * labels). */
gait_markerset gait_markerset_detect(const gait_trial *t);

/* Hip joint centre regression for pelvis marker sets. */
typedef enum gait_hjc_method {
    GAIT_HJC_AUTO = 0,       /* Davis when both leg lengths are measured (options or the
                                trial's measurements), else Harrington */
    GAIT_HJC_HARRINGTON = 1, /* Harrington et al. 2007, J Biomech 40:595 */
    GAIT_HJC_DAVIS = 2,      /* Davis et al. 1991 (Plug-in Gait), leg length needed */
    GAIT_HJC_HARA = 3        /* Hara et al. 2016, Sci Rep 6:37707 (CGM2's), from the leg length
                                alone; opt-in */
} gait_hjc_method;

/* How a knee or ankle centre was found. */
typedef enum gait_centre_method {
    GAIT_CENTRE_MARKER = 0, /* the marker or joint as recorded (no width known) */
    GAIT_CENTRE_MEDIAL = 1, /* the lateral marker moved medially by width / 2 + marker radius
                               along the pelvis axis (a width, no wand marker) */
    GAIT_CENTRE_CHORD = 2,  /* Plug-in Gait's chord function (width and wand) */
    GAIT_CENTRE_FUNCTIONAL = 3, /* SCoRE, from segment clusters */
    GAIT_CENTRE_STATIC = 4      /* a static trial's centre (medial markers, a KAD), fixed in the frame of
                                   the proximal centre, the lateral marker and the wand */
} gait_centre_method;

/* The joint centres' methods and the measurements they used (NaN: none),
 * [left, right]: what a report states beside the angles. */
typedef struct gait_kin_centres {
    int hip;                      /* gait_hjc_method used (HARRINGTON or DAVIS); AUTO (0): the
                                     marker set's own hip joint (Kinect, canonical) */
    gait_centre_method knee[2], ankle[2];
    double leg_length_m[2], knee_width_m[2], ankle_width_m[2];
    double thigh_rotation_deg[2], shank_rotation_deg[2]; /* the chord's wand offsets (NaN: no
                                                            chord) */
    unsigned char leg_measured[2]; /* 0: the Davis leg length estimated from the markers */
    double marker_radius_m;
} gait_kin_centres;

/* Canonical joint trajectories in the lab frame: xyz[(f * GAIT_JOINT_COUNT
 * + j) * 3 + k], metres; NaN marks an invalid sample. present[j] is 1 when
 * the marker set provides joint j at all (Kinect has no heel: present 0). */
typedef struct gait_kin_joints {
    size_t n_frames;
    double rate_hz;
    double start_time_s;          /* time of frame 0 (gait_trial_start_time) */
    int up_axis, up_sign;         /* from the trial, or -1 / 0 when unknown; also when the
                                     body contradicts the trial's (see up_contradicted) */
    int up_contradicted;          /* 1: the trial's up axis (a format's convention: a Z-up
                                     lab's TRC read Y-up) points more than 60 deg from the
                                     ankles-to-pelvis direction; up_axis is then the lab axis
                                     nearest that direction, or -1 (inferred) */
    gait_markerset markerset;
    unsigned char present[GAIT_JOINT_COUNT];
    double *xyz;                  /* n_frames * GAIT_JOINT_COUNT * 3 */
    gait_kin_centres centres;
} gait_kin_joints;

int gait_kin_joints_create(gait_kin_joints **out, size_t n_frames, double rate_hz,
                           gait_error *err);
void gait_kin_joints_free(gait_kin_joints *j);

/* ------------------------------------------------------------------------
 * Options
 * ------------------------------------------------------------------------ */

typedef enum gait_event_method {
    GAIT_EVENTS_AUTO = 0,     /* coordinate method (force plates are reported as extra events) */
    GAIT_EVENTS_COORD = 1,    /* Zeni et al. 2008, coordinate: extrema of heel/toe - pelvis along progression */
    GAIT_EVENTS_VELOCITY = 2, /* Zeni et al. 2008, velocity: sign changes of the heel/toe velocity relative to the pelvis */
    GAIT_EVENTS_FORCE = 3,    /* vertical force threshold on force plates (strides only where plates cover them) */
    GAIT_EVENTS_FILE = 4      /* the trial's own foot strikes and foot offs (C3D EVENT: a lab's checked
                                 events), each at its nearest frame; strides only between them (batch,
                                 gait_kin_analyse_trial only) */
} gait_event_method;

typedef struct gait_kin_options {
    double cutoff_hz;          /* Butterworth cut-off of the zero-lag low-pass, Hz; default 6; <= 0: no filter */
    size_t max_gap_frames;     /* gaps up to this many frames are filled (cubic); default 10 */
    double resample_hz;        /* batch only: resample the joints to this rate first; 0 = keep */
    gait_event_method events;  /* default GAIT_EVENTS_AUTO */
    double force_threshold_n;  /* vertical force threshold for plate events; default 20 N */
    int up_axis, up_sign;      /* lab up axis (0..2, +-1); -1: from the trial, else inferred */
    gait_hjc_method hjc;       /* default GAIT_HJC_AUTO */
    /* The subject's measurements; NaN (the default): the trial's
     * (gait_trial_measures, C3D PROCESSING), else as said here. */
    double leg_length_m[2];    /* [left, right] ASIS-malleolus, for Davis; else the mean ASIS-ANK distance */
    double knee_width_m[2];    /* knee width per side: the knee centre by Plug-in Gait's chord function
                                  (hip centre, KNE, THI wand; without the wand KNE moved medially);
                                  else knee centre = KNE marker */
    double ankle_width_m[2];   /* ankle width per side: the ankle centre alike (knee centre, ANK,
                                  TIB wand); else ankle centre = ANK marker */
    double marker_radius_m;    /* else half the trial's marker diameter, else 0.007 m */
    /* A static trial's wand offsets (gait_kin_static_calibrate), degrees
     * per side, positive when the wand lies posterior of the joint's
     * flexion axis: the chord function's plane turned back by it about
     * the hip centre-KNE (knee centre-ANK) line, as the lab's static
     * turned it (not Nexus's LThighRotation, which is measured otherwise).
     * Default 0 (the wand in the flexion plane) */
    double thigh_rotation_deg[2];
    double shank_rotation_deg[2];
    /* A static trial's knee and ankle centres (gait_kin_static_apply):
     * [side][x, y, z] metres from the lateral marker M, x along P - M (P
     * the proximal centre: hip for the knee, knee for the ankle), y medial
     * across it in the plane of P, M and the wand, z = x X y. Finite: the
     * centre is put there in every frame (GAIT_CENTRE_STATIC; widths and
     * rotations then unused for that joint); default NaN */
    double knee_node_m[2][3];
    double ankle_node_m[2][3];
    double foot_offset_deg[2]; /* [left, right] added to the foot angle when the foot is the
                                  ankle->toe line (no heel point); default 0 */
    double heel_offset_deg[2]; /* [left, right] added to the foot angle when it is the heel->toe
                                  line; default 0 */
    int foot_flat;             /* no heel point: each stride's foot angle (ankle->toe line) taken as
                                  level over the middle half of that foot's single support, as
                                  Plug-in Gait's "foot flat" static calibration levels the foot
                                  (GAIT_STRIDE_FOOT_FLAT; foot_offset_deg then unused). Opt-in:
                                  a foot never flat (equinus, toe walking) reads as flat. Default 0 */
    double min_stride_s;       /* strides shorter or longer are rejected: default 0.6 s, */
    double max_stride_s;       /*   2.5 s */
} gait_kin_options;

void gait_kin_options_default(gait_kin_options *o);

/* Canonical joints of a trial: recognises the marker set (or uses the
 * labels when they are canonical names), computes joint centres (Harrington
 * or Davis hip, knee/ankle centres by Plug-in Gait's chord function when
 * the widths are known (options or the trial's measurements); for the
 * OpenSim set, which has no knee or ankle markers, the functional SCoRE
 * centres of the thigh/shank and shank/foot clusters, Ehrig et al. 2006),
 * keeps NaN where a marker needed is NaN. GAIT_ENOTFOUND names a missing
 * label. */
int gait_kin_joints_from_trial(const gait_trial *t, const gait_kin_options *o,
                               gait_kin_joints **out, gait_error *err);

/* ------------------------------------------------------------------------
 * Static (standing) trial calibration, Plug-in Gait marker sets
 * ------------------------------------------------------------------------ */

/* What a standing trial of the session measures, [left, right], NaN where
 * the markers do not allow it. Medial markers (knee: LKNM, LMKNE, LMKN,
 * LKNEM, LMFC; ankle: LMED, LMMA, LMMAL, LANKM, LANM; R alike) put the knee and
 * ankle centres midway and give the widths (the markers' distance less a
 * marker diameter); against them the wands' offsets; the foot offsets
 * level a walk's foot line as the static's reference reads it. Angles in
 * degrees. */
/* With a knee alignment device (KAD: markers LKAX, LKD1, LKD2 at the ends
 * of its three orthogonal arms, clamped on the lateral condyle where the
 * walks' LKNE goes, LKAX along the flexion axis; R alike) instead of LKNE,
 * the apex is the static's LKNE and the knee centre is Plug-in Gait's
 * chord in the plane of the hip centre, the apex and LKAX, with the knee
 * width (the trial's or the options'); the ankle's too in the plane of
 * the knee centre, LANK and LKAX where no medial malleolus marker is
 * (the ankle axis then parallel to the knee's: tibial torsion 0). */
/* What located a centre in the static (gait_kin_static.knee_axis, ankle_axis). */
typedef enum gait_static_axis {
    GAIT_STATIC_AXIS_NONE = 0,   /* nothing in the static: the walk's own centre */
    GAIT_STATIC_AXIS_MEDIAL = 1, /* midway between the lateral and medial markers */
    GAIT_STATIC_AXIS_KAD = 2     /* the chord in the KAD's flexion axis plane */
} gait_static_axis;

/* What a static calibration found implausible (gait_kin_static.warnings). */
enum {
    GAIT_STATIC_WIDTH_RANGE = 1u << 0, /* a width from medial markers outside the plausible range
                                          (knee 40-250 mm, ankle 30-200 mm: a marker mislabelled):
                                          left NaN, the walk's own used */
    GAIT_STATIC_FOOT_RANGE = 1u << 1,  /* a foot offset outside -5..40 deg (a foot not flat, a toe
                                          marker misplaced): kept */
    GAIT_STATIC_WAND_RANGE = 1u << 2,  /* a wand rotation beyond 45 deg (a wand knocked or
                                          mislabelled): kept */
    GAIT_STATIC_KAD_WIDTH = 1u << 3    /* a KAD without the knee (ankle) width: that centre not
                                          located, the walk's own used */
};
#define GAIT_STATIC_N_WARNINGS 4

typedef struct gait_kin_static {
    unsigned warnings;            /* GAIT_STATIC_* */
    size_t n_frames;              /* frames averaged: those with every marker used (else, when
                                     none has all, each marker's own) */
    double motion_m;              /* the largest RMS distance of a marker from its mean */
    gait_trial_measures measures; /* the static's PROCESSING, widths replaced where measured */
    double marker_radius_m;       /* used */
    double thigh_rotation_deg[2]; /* THI wand from the knee flexion axis (KNE - medial),
                                     posterior positive (gait_kin_options) */
    double shank_rotation_deg[2]; /* TIB wand from the ankle axis (ANK - medial malleolus) */
    double tibial_torsion_deg[2]; /* the ankle axis from the knee axis about the shank,
                                     external positive (reported; not applied) */
    double knee_node_m[2][3];     /* the centres as gait_kin_options' nodes (NaN: none) */
    double ankle_node_m[2][3];
    double foot_offset_deg[2];    /* for a walk's ankle->toe foot line (no heel markers) */
    double heel_offset_deg[2];    /* for a heel->toe foot line: 0 unless foot_flat */
    /* The standing posture, sagittal, in the static's plane (the lab's
     * vertical, forward across the ASIS line), as gait_kin.h defines the
     * walk's angles: hip flexion against the pelvis axis, knee flexion,
     * ankle dorsiflexion of the calibrated foot (its reference line, so 0
     * with the shank vertical on a flat foot), [left, right]; pelvic tilt
     * anterior +. NaN where a centre is missing. A knee that stands flexed
     * (a contracture) shows here, where walking hides it. */
    double standing_hip_deg[2], standing_knee_deg[2], standing_ankle_deg[2];
    double standing_pelvic_tilt_deg;
    int foot_flat;                /* the reference: 1 the floor (options.foot_flat, Plug-in
                                     Gait's "foot flat"), 0 the static's heel->toe line */
    gait_kin_centres centres;     /* the static's own joint centre methods */
    int knee_axis[2], ankle_axis[2]; /* gait_static_axis: what located each centre */
    double kad_arm_m[2];          /* a KAD's arm, apex to marker (NaN: no KAD) */
} gait_kin_static;

/* Calibrate on a standing trial t (Plug-in Gait markers, the subject still:
 * GAIT_EINVAL naming the motion otherwise; a KAD whose markers form no
 * equilateral triangle in any frame: GAIT_EINVAL naming them) with the hip centre and
 * measurements of o (NULL: defaults); o->foot_flat picks the foot's
 * reference. out untouched on failure. */
int gait_kin_static_calibrate(const gait_trial *t, const gait_kin_options *o,
                              gait_kin_static *out, gait_error *err);

/* The calibration into a walk's options: widths, leg lengths and the
 * marker radius where o leaves them NaN (what a command line gives wins),
 * the centres' nodes and the wand and foot offsets where measured; with
 * foot offsets, o->foot_flat is cleared (the foot is levelled in the
 * static instead of in each stride). */
void gait_kin_static_apply(const gait_kin_static *c, gait_kin_options *o);

/* ------------------------------------------------------------------------
 * Signal processing (single series; NaN = missing sample)
 * ------------------------------------------------------------------------ */

/* 2nd-order Butterworth low-pass by the bilinear transform with pre-warping
 * (b[0..2], a[0..2], a[0] = 1). fc must be in (0, rate/2). */
int gait_butter2_design(double fc_hz, double rate_hz, double b[3], double a[3], gait_error *err);

/* Cut-off of the single pass such that the forward-backward filter (the
 * squared magnitude of the pass) is at -3 dB at fc: Winter's correction
 * (Winter 2009, sec. 3.4.4.3: fc / 0.802 for a 2nd-order pass run twice),
 * applied exactly in the pre-warped domain: tan(pi fp / rate) =
 * tan(pi fc / rate) / (sqrt(2) - 1)^(1/4). Always below rate / 2. */
double gait_filtfilt_design_cutoff(double fc_hz, double rate_hz);

/* Doubles of work space gait_filtfilt needs for n samples. */
size_t gait_filtfilt_work_size(size_t n);

/* Zero-lag low-pass: the 2nd-order Butterworth run forward then backward
 * (4th order, zero phase, -3 dB at fc since the pass is designed at
 * gait_filtfilt_design_cutoff(fc)). The ends are padded by odd reflection
 * (2 cut-off periods, at most n - 1 samples) and the filter state starts in
 * the steady state of the first padded sample, so a constant passes
 * unchanged and a straight line to within the decayed start transient. x[i * stride], n samples, all finite (fill gaps first);
 * work: gait_filtfilt_work_size(n) doubles (NULL: allocated). */
int gait_filtfilt(double *x, size_t n, size_t stride, double fc_hz, double rate_hz,
                  double *work, gait_error *err);

/* Fill runs of NaN of at most max_gap samples by the cubic through the two
 * valid samples on each side (Lagrange on their indices; quadratic or
 * linear when only one sample exists on a side); runs at the ends and
 * longer runs stay NaN. *n_filled (may be NULL) gets the number of samples
 * filled. No allocation. */
void gait_fill_gaps(double *x, size_t n, size_t stride, size_t max_gap, size_t *n_filled);

/* Resample x (n samples at rate_in, time 0 at sample 0) to y (ny samples at
 * rate_out) by cubic (Catmull-Rom) interpolation; NaN propagates from the
 * neighbours used. Low-pass x first when rate_out < rate_in. */
void gait_resample(const double *x, size_t n, double rate_in, double *y, size_t ny,
                   double rate_out);

/* Time normalisation of samples x[0..n-1] spanning one cycle (first and last
 * sample are 0 and 100 %) to m points by linear interpolation on the
 * fractional index (the curves are smooth at >= 30 Hz). */
void gait_time_normalise(const double *x, size_t n, size_t stride, double *y, size_t m);

/* ------------------------------------------------------------------------
 * Sagittal frame
 * ------------------------------------------------------------------------ */

typedef struct gait_sagittal_frame {
    double up[3];       /* unit vertical in the lab frame */
    double forward[3];  /* unit direction of progression (horizontal) */
    double lateral[3];  /* forward x up: to the right of the walker */
    double floor_up;    /* lab coordinate along up of the floor, m */
    double path_length_m; /* horizontal displacement of the pelvis, m */
    int up_inferred;    /* 1 when up was inferred from the data */
    int treadmill;      /* 1 when the pelvis hardly moved: forward from heel->toe */
    int up_contradicted; /* 1 when the up axis given (options, the trial, a stream's
                            StreamInfo) lay more than 60 deg from the feet-to-trunk
                            direction: the lab axis nearest it used, else inferred */
} gait_sagittal_frame;

/* Sagittal frame of frames [first, first + n) of j: up from the options
 * (or j->up_axis, else inferred: the mean direction from the feet to the
 * pelvis and neck, less its component along the progression); forward =
 * the mean horizontal velocity of the pelvis (the sum of its frame-to-frame
 * displacements; a jump over max(0.15 m, 8 m/s x frame), a tracker that
 * switched to another body, is left out and also splits the analysis);
 * when the pelvis moved less than 0.3 m (treadmill), the mean horizontal
 * heel->toe (ankle->toe) direction. GAIT_ENODATA when too few valid
 * samples. */
int gait_sagittal_frame_estimate(const gait_kin_joints *j, size_t first, size_t n,
                                 const gait_kin_options *o, gait_sagittal_frame *out,
                                 gait_error *err);

/* Lab point -> sagittal (x forward, y up above the floor). */
void gait_sagittal_project(const gait_sagittal_frame *f, const double p[3], double xy[2]);

/* ------------------------------------------------------------------------
 * Events
 * ------------------------------------------------------------------------ */

typedef enum gait_event_source {
    GAIT_EVSRC_COORD = 1,
    GAIT_EVSRC_VELOCITY = 2,
    GAIT_EVSRC_FORCE = 3,
    GAIT_EVSRC_FILE = 4
} gait_event_source;

typedef struct gait_kin_event {
    gait_event_kind kind;     /* GAIT_EVENT_HEEL_STRIKE or GAIT_EVENT_TOE_OFF */
    gait_side side;
    size_t frame;             /* frame index in the trial (stream: frames since create/reset) */
    double time_s;            /* start_time + frame / rate (trial time, as C3D events) */
    gait_event_source source;
    int plate;                /* force plate index, -1 for kinematic events */
} gait_kin_event;

/* ------------------------------------------------------------------------
 * Strides
 * ------------------------------------------------------------------------ */

#define GAIT_STRIDE_POINTS 101
/* Raw-time sagittal joint positions kept per stride (frames start..end
 * inclusive); a longer stride is resampled to this many samples. */
#define GAIT_STRIDE_MAX_RAW 256

/* Segment curves of a stride: index 0 is the trunk, GAIT_SEG_TRUNK of
 * gait/model.h (= GAIT_KIN_SEG_TRUNK); the legs per side follow. */
#define GAIT_KIN_SEG_TRUNK 0
typedef enum gait_kin_segment {
    GAIT_SEG_THIGH_L = 1,
    GAIT_SEG_SHANK_L = 2,
    GAIT_SEG_FOOT_L = 3,
    GAIT_SEG_THIGH_R = 4,
    GAIT_SEG_SHANK_R = 5,
    GAIT_SEG_FOOT_R = 6,
    GAIT_SEG_COUNT = 7
} gait_kin_segment;

typedef enum gait_joint_angle {
    GAIT_ANGLE_HIP_L = 0,    /* hip flexion */
    GAIT_ANGLE_KNEE_L = 1,   /* knee flexion */
    GAIT_ANGLE_ANKLE_L = 2,  /* ankle dorsiflexion */
    GAIT_ANGLE_HIP_R = 3,
    GAIT_ANGLE_KNEE_R = 4,
    GAIT_ANGLE_ANKLE_R = 5,
    GAIT_ANGLE_COUNT = 6
} gait_joint_angle;

const char *gait_kin_segment_name(int seg);       /* "trunk", "thigh_l", ... */
const char *gait_kin_angle_name(int angle);       /* "hip_flexion_l", ... */

/* Quality flags of a stride. */
enum {
    GAIT_STRIDE_FILLED = 1u << 0,        /* some samples were gap-filled */
    GAIT_STRIDE_NO_HEEL = 1u << 1,       /* no heel point: the ankle stood in for events */
    GAIT_STRIDE_NO_TRUNK = 1u << 2,      /* no neck: trunk angle NaN, and hip flexion unless
                                            GAIT_STRIDE_HIP_PELVIS */
    GAIT_STRIDE_RAW_RESAMPLED = 1u << 3, /* raw positions resampled to GAIT_STRIDE_MAX_RAW */
    GAIT_STRIDE_NO_OPPOSITE = 1u << 4,   /* opposite-side events missing: double support NaN */
    GAIT_STRIDE_ONE_SIDE = 1u << 5,      /* the marker set has one leg only (Winter) */
    GAIT_STRIDE_NO_FOOT_OFF = 1u << 6,   /* no toe off of this side found: foot_off NaN */
    GAIT_STRIDE_TREADMILL = 1u << 7,     /* on a treadmill (the pelvis hardly moved): stride
                                            length and speed include the belt's travel */
    GAIT_STRIDE_HIP_PELVIS = 1u << 8,    /* hip flexion against the pelvis (PELVIS_UP) */
    GAIT_STRIDE_PELVIS_TILT = 1u << 9,   /* pelvis_tilt_deg measured (the pelvis markers' frame) */
    GAIT_STRIDE_FOOT_FLAT = 1u << 10,    /* no heel point: the feet levelled at mid-stance
                                            (gait_kin_options.foot_flat) */
    GAIT_STRIDE_UP_CONTRADICTED = 1u << 11 /* the up axis given was contradicted by the body
                                              (gait_sagittal_frame.up_contradicted) */
};

typedef struct gait_stride_quality {
    double filled_fraction;  /* filled samples / samples of the used joints over the stride */
    size_t nan_count;        /* samples still NaN in the stride (after filling) */
    unsigned flags;          /* GAIT_STRIDE_* */
} gait_stride_quality;

typedef struct gait_spatiotemporal {
    double stride_time_s;
    double stride_length_m;    /* heel (ankle) displacement along progression over the stride,
                                  plus the belt's travel on a treadmill */
    double speed_m_s;          /* pelvis displacement along progression / stride time (plus the
                                  belt speed on a treadmill) */
    double cadence_steps_min;  /* 120 / stride time */
    double step_length_m;      /* this side's heel ahead of the other's at the end strike (NaN unknown) */
    double step_time_s;        /* opposite strike -> end strike (NaN unknown) */
    double stance_pct;         /* foot off fraction x 100 */
    double swing_pct;
    double double_support_pct; /* both feet down: 0..opp off + opp strike..foot off */
    double single_support_pct; /* opposite foot in swing: opp off .. opp strike */
    double belt_speed_m_s;     /* treadmill belt speed, m/s, from this stride's foot flat
                                  (GAIT_STRIDE_TREADMILL); 0 over ground, NaN when the
                                  treadmill's belt could not be measured */
} gait_spatiotemporal;

/* Body dimensions, m, from the 3D joint centres: each the median over
 * frames of the distance between two joints, over the frames where both
 * were measured (gap-filled samples do not count). Taken over the whole
 * trial in the batch pipeline and over the stream's buffer (the frames
 * since its start or restart, at most gait_kin_stream_window_frames) in the
 * streaming one: a walker's proportions do not change within a walk, and
 * one stride's frames (30-40 of a Kinect) leave too much tracker noise.
 * The one definition used by templates (files) and live strides alike.
 * Over a range of more than GAIT_BODY_DIMS_FRAMES frames, the medians are
 * taken over that many spread evenly over it: frames first + floor(i n / m),
 * i < m. */
#define GAIT_BODY_DIMS_FRAMES 128
typedef struct gait_body_dims {
    double thigh_m[2], shank_m[2], foot_m[2]; /* [left, right]: hip-knee, knee-ankle, ankle-toe */
    double trunk_m;                           /* pelvis centre to neck base */
    double hip_width_m, shoulder_width_m;     /* hip centres, shoulders (lateral) */
    size_t n_frames; /* frames the medians were taken over; 0: unknown (every length NaN) */
} gait_body_dims;

/* Measure frames [first, first + n) of j; a dimension is NaN when no frame
 * holds both of its joints (or the marker set lacks one). No allocation. */
int gait_kin_joints_body_dims(const gait_kin_joints *j, size_t first, size_t n,
                              gait_body_dims *out, gait_error *err);

/* One stride of one side. Self-contained (no pointers): copy it freely. */
typedef struct gait_stride {
    gait_side side;
    size_t start_frame, end_frame;   /* heel strikes (end = next strike of the same side) */
    double start_time_s, end_time_s; /* trial time (stream: timestamps pushed) */
    double foot_off;                 /* toe off of this side, fraction of the stride (0..1) */
    double opp_foot_off;             /* opposite toe off, fraction (NaN when unknown) */
    double opp_foot_strike;          /* opposite heel strike, fraction (NaN when unknown) */
    gait_event_source source;
    /* Time-normalised curves, degrees, conventions at the top of this file. */
    double segment_deg[GAIT_SEG_COUNT][GAIT_STRIDE_POINTS];
    double joint_deg[GAIT_ANGLE_COUNT][GAIT_STRIDE_POINTS];
    /* Pelvic tilt (conventions above), when quality.flags has
     * GAIT_STRIDE_PELVIS_TILT; else NaN (or anything: a stride built
     * elsewhere, so read the flag). */
    double pelvis_tilt_deg[GAIT_STRIDE_POINTS];
    /* Filtered sagittal joint positions at raw time (model fitting):
     * raw_xy[i][joint] at time start_time_s + i * raw_dt_s, i < n_raw; x
     * along the local heading, y above the stride's lowest foot point. */
    size_t n_raw;
    double raw_dt_s;
    double raw_xy[GAIT_STRIDE_MAX_RAW][GAIT_JOINT_COUNT][2];
    gait_spatiotemporal st;
    gait_stride_quality quality;
    /* 3D body dimensions over the trial or the stream's buffer (above);
     * dims.n_frames 0 when unknown (a stride built elsewhere): then the
     * signature falls back to the sagittal lengths of raw_xy. */
    gait_body_dims dims;
    /* The stride's sagittal frame in the lab, for what was measured there
     * beside the joints (ground reaction forces): raw_xy[i] is
     * (p . raw_frame[i][0..2] + raw_frame[i][3], p . up - floor_y) of a lab
     * point p at sample i: the pipeline's heading there and the shift that
     * puts x on the axis of the stride's middle sample, heading (it follows
     * a curved walk, and over one stride it hardly turns; conventions
     * above). All 0 when unknown (a stride built elsewhere, from the wire). */
    double heading[3], up[3], floor_y;
    double raw_frame[GAIT_STRIDE_MAX_RAW][4];
} gait_stride;

/* Length of the segment between joints a and b over the stride: the
 * median of its sagittal length in raw_xy (robust to the outlying frames
 * of markerless trackers), m; NaN when no frame has both joints. What the
 * model fit measures, and the signature's lengths when the stride has no
 * dims. No allocation. */
double gait_stride_segment_length(const gait_stride *s, gait_kin_joint a, gait_kin_joint b);

/* The stride's body dimensions: s->dims when the pipeline measured them,
 * else the sagittal lengths of raw_xy (widths unknown, n_frames = n_raw).
 * What the signature and the wire's StrideRecord carry. No allocation. */
void gait_stride_body_dims(const gait_stride *s, gait_body_dims *out);
/* The stature a body's dimensions suggest, when none is given: the mean
 * leg (thigh + shank; the one leg known, else NaN) plus the trunk, m. What
 * the signature and the kinetics take. */
double gait_body_dims_stature(const gait_body_dims *d);

/* Means over strides per side and symmetry between sides. */
typedef struct gait_spatiotemporal_summary {
    size_t n_strides[2];          /* [left, right] */
    gait_spatiotemporal side[2];  /* means (NaN when a side has no stride) */
    double speed_m_s, cadence_steps_min; /* over all strides */
    /* Symmetry index 100 * (L - R) / (0.5 (L + R)) (Robinson et al. 1987),
     * NaN when a side is missing. */
    double symmetry_step_length_pct, symmetry_stance_pct, symmetry_stride_time_pct;
} gait_spatiotemporal_summary;

int gait_spatiotemporal_summarise(const gait_stride *strides, size_t n,
                                  gait_spatiotemporal_summary *out, gait_error *err);

/* ------------------------------------------------------------------------
 * Batch pipeline
 * ------------------------------------------------------------------------ */

typedef struct gait_kin_result gait_kin_result;

/* The whole pipeline on a trial: joints, resampling, gap filling (longer
 * gaps split the trial into segments analysed apart), zero-lag filter,
 * sagittal frame, events, strides. GAIT_ENODATA when not a single stride is
 * found is NOT an error: the result then holds 0 strides. */
int gait_kin_analyse_trial(const gait_trial *t, const gait_kin_options *o,
                           gait_kin_result **out, gait_error *err);
/* The same from canonical joints (force plate events unavailable). */
int gait_kin_analyse_joints(const gait_kin_joints *j, const gait_kin_options *o,
                            gait_kin_result **out, gait_error *err);
void gait_kin_result_free(gait_kin_result *r);

size_t gait_kin_result_n_strides(const gait_kin_result *r);
const gait_stride *gait_kin_result_stride(const gait_kin_result *r, size_t i);
/* Events in time order: kinematic events of the method used, then (AUTO
 * with plates) the force plate events. */
size_t gait_kin_result_n_events(const gait_kin_result *r);
const gait_kin_event *gait_kin_result_event(const gait_kin_result *r, size_t i);
const gait_sagittal_frame *gait_kin_result_frame(const gait_kin_result *r);
/* Filtered, filled canonical joints in the sagittal frame: [frame][joint][2]
 * (NaN where not available), at gait_kin_result_rate(). */
const double *gait_kin_result_sagittal(const gait_kin_result *r, size_t *n_frames);
/* The projection per frame (conventions above): [frame][4], the heading f
 * (3) and the x shift s: a lab point p is at x = p . f + s, y = p . up -
 * floor_up (up and floor_up of gait_kin_result_frame), so that what was
 * measured in the lab beside the joints (force plates) goes into their
 * frame. */
const double *gait_kin_result_headings(const gait_kin_result *r, size_t *n_frames);
/* The pelvis axis of a marker set with pelvis markers: per frame the
 * sagittal position of its top (PELVIS_UP), [frame][2] like the joints
 * there; NULL without pelvis markers. The hip's reference for its angular
 * velocity (hip power). */
const double *gait_kin_result_pelvis_axis(const gait_kin_result *r);
double gait_kin_result_rate(const gait_kin_result *r);
gait_markerset gait_kin_result_markerset(const gait_kin_result *r);
/* The joint centres' methods of the joints analysed (zeros and NaN for a
 * NULL result). */
void gait_kin_result_centres(const gait_kin_result *r, gait_kin_centres *out);
/* Samples filled and left NaN over the used joints of the whole trial. */
size_t gait_kin_result_n_filled(const gait_kin_result *r);
size_t gait_kin_result_n_nan(const gait_kin_result *r);

/* Force plate events of a trial: heel strike when the vertical force rises
 * above threshold_n, toe off when it falls below, assigned to the foot
 * (heel/toe midpoint) nearest the COP at the strike. A load already on a
 * plate at its first sample is no strike (its fall is a toe off), a load
 * still on at its last sample gives no toe off. Writes at most cap
 * events, *n gets the number found. */
int gait_kin_force_events(const gait_trial *t, const gait_kin_joints *j, double threshold_n,
                          gait_kin_event *events, size_t cap, size_t *n, gait_error *err);

/* ------------------------------------------------------------------------
 * Streaming pipeline
 * ------------------------------------------------------------------------ */

/* One frame of canonical joints in the lab frame. */
typedef struct gait_kin_frame {
    double time_s;                   /* timestamp, s (frames at the nominal rate) */
    unsigned valid;                  /* bit (1u << joint) set when xyz[joint] is valid */
    double xyz[GAIT_JOINT_COUNT][3]; /* metres */
} gait_kin_frame;

/* Frame f of j as a stream frame (time start_time + f / rate). */
void gait_kin_joints_frame(const gait_kin_joints *j, size_t f, gait_kin_frame *out);

/* Live marker streams: the joints of gait_kin_joints_from_trial frame by
 * frame, from labelled marker positions as a capture system streams them
 * (Vicon DataStream, QTM RT: lab frame, metres). The same numbers as a
 * trial's, because the joint centres are frame-local: the Harrington hip
 * centre (or Davis / Hara with both leg lengths given), Plug-in Gait's
 * chord, medial or static-node knee and ankle centres (the subject's
 * measurements and a static's calibration come in the options, not from a
 * trial's PROCESSING). A declared marker counts as measured: with its
 * wand declared a knee takes the chord function, and a frame without the
 * wand is a gap (NaN), as in a trial. What needs a whole trial: the
 * OpenSim set's functional (SCoRE) knee and ankle centres are fitted over a
 * calibration trial first (gait_kin_markers_calibrate: a functional trial
 * of the session, or an earlier walk); a leg length estimated over a trial
 * is refused at setup. Kinect, Winter and canonical labels are joints
 * already and copied. Lifecycle as a solver's: setup allocates, solve does
 * not. */
typedef struct gait_kin_markers gait_kin_markers;

/* label[n_markers] in the order of solve's xyz; rate_hz the stream's; o
 * NULL for the defaults. GAIT_ENOTFOUND: no known marker set (naming what
 * each needs); GAIT_EINVAL: Davis / Hara without leg lengths, no markers;
 * *out untouched on failure. */
int gait_kin_markers_setup(gait_kin_markers **out, const char *const *label, size_t n_markers,
                           double rate_hz, const gait_kin_options *o, gait_error *err);
/* The OpenSim set: its knee and ankle centres, the points fixed in both
 * the thigh and shank clusters (the shank and foot clusters for the
 * ankle), fitted by SCoRE over the frames of calib, a trial with those
 * markers under the same labels (its own order). Calibrated with the very
 * walk it then streams, the joints are the batch's to the bit. A side
 * whose clusters are incomplete or hardly move (turn less than 10 deg
 * against each other over the trial) keeps its stand-in markers
 * (centres MARKER), as in the batch; GAIT_ENODATA when no centre is
 * fitted, GAIT_EINVAL for another set (k unchanged on failure). May be
 * called again (a new calibration). */
int gait_kin_markers_calibrate(gait_kin_markers *k, const gait_trial *calib, gait_error *err);
/* One frame: xyz[n_markers][3] metres, NaN (or any non-finite) where a
 * marker is missing; out the canonical joints at time_s. GAIT_EINVAL for a
 * NULL argument, GAIT_ESTATE for the OpenSim set before its calibration
 * (out untouched). No allocation. */
int gait_kin_markers_solve(gait_kin_markers *k, const double *xyz, double time_s,
                           gait_kin_frame *out);
gait_markerset gait_kin_markers_set(const gait_kin_markers *k);
/* Bit (1u << joint) for each canonical joint the marker set gives. */
unsigned gait_kin_markers_present(const gait_kin_markers *k);
/* The joint centres' methods and measurements used. */
const gait_kin_centres *gait_kin_markers_centres(const gait_kin_markers *k);
size_t gait_kin_markers_count(const gait_kin_markers *k);
void gait_kin_markers_cleanup(gait_kin_markers *k); /* NULL accepted */

typedef struct gait_kin_stream gait_kin_stream;

/* A stream at rate_hz (frames are expected at that rate; a timestamp jump
 * over max_gap_frames periods restarts the analysis). State is sized here:
 * a ring buffer of buffer_s seconds (>= 2 x max_stride_s + 1 s, default
 * when buffer_s <= 0: 2 x max_stride_s + 1.5 s) and the work space of one
 * analysis. Options: o->events must be AUTO, COORD or VELOCITY. */
int gait_kin_stream_create(gait_kin_stream **out, const gait_kin_options *o, double rate_hz,
                           double buffer_s, gait_error *err);
/* The rate a stream's kinematics need with options o (NULL: the
 * defaults), exclusive: gait_kin_stream_create refuses rates at or below
 * it (GAIT_EINVAL), since the zero-lag low-pass' cut-off must lie below
 * half the rate: 2 x cutoff_hz (12 Hz by default); 0 without the filter
 * (cutoff_hz <= 0). For a caller that checks a declared rate first. */
double gait_kin_stream_min_rate_hz(const gait_kin_options *o);
void gait_kin_stream_free(gait_kin_stream *s);
/* Forget all frames (the up axis inferred so far too). */
void gait_kin_stream_reset(gait_kin_stream *s);

/* Push one frame; strides completed by it are written to out[0..cap) and
 * *n_out gets their number (cap 4 is always enough). No allocation.
 * The window holding the pending strides (from the last emitted stride of
 * either side, less a margin, to the newest frame) is analysed when the
 * next strides of both sides can be emitted (predicted from the events seen
 * and the last stride time; at least every second, or every 1.1 x the last
 * stride when that is longer): a stride is emitted
 * once its end heel strike lies a margin (0.7 s + 2 frames by default: the
 * 0.2 s event neighbourhood, the +-0.5 s heading, the filter settling)
 * inside the window, 0.7 to 1.3 s after that strike. The window is
 * gap-filled and zero-lag filtered then, exactly as the batch pipeline does
 * on the trial, so both give the same strides: same events to the frame,
 * angle curves within 1e-3 deg (rounding and the decayed filter transient
 * at the window's ends) when the up axis is known (options.up_axis, or the
 * trial's for the batch). When up is inferred, the stream infers it from
 * the frames in its ring (the batch from the whole trial): angles then
 * differ by the difference of the two estimates, a fraction of a degree on
 * steady walking. */
int gait_kin_stream_push(gait_kin_stream *s, const gait_kin_frame *f, gait_stride *out,
                         size_t cap, size_t *n_out, gait_error *err);
/* End of stream: analyse what is buffered and emit the strides not yet
 * emitted (those the margin held back), at most cap per call: call again
 * until *n_out is 0. */
int gait_kin_stream_flush(gait_kin_stream *s, gait_stride *out, size_t cap, size_t *n_out,
                          gait_error *err);

/* Latency against work: with n = 2 an analysis waits for two strides per
 * side (a stride then comes out up to one stride later, 0.7 to 2.5 s after
 * its end strike) and the windows overlap less: about 1.4 x the frames per
 * second of n = 1 (the default). Strides are the same. n is 1 or 2. */
int gait_kin_stream_set_strides_per_analysis(gait_kin_stream *s, int n, gait_error *err);

/* Work space shared by streams: an analysis needs buffers for a window of
 * up to gait_kin_stream_window_frames(s) frames (0.7 MB at 100 Hz), dead
 * between analyses. Streams created with gait_kin_stream_create_shared have
 * none of their own (their state is the ring, 0.2 MB at 100 Hz) and push
 * and flush through the _ws variants with a scratch at least that large
 * (GAIT_ERANGE otherwise); a thread's scratch stays in its cache from one
 * stream to the next and a new stream touches only its ring. A scratch is
 * used by one push or flush at a time (one per thread); the strides are
 * those of the stream's own buffers, bit for bit. _reserve grows the
 * scratch (the only allocation, when a stream needs more than any before);
 * the _ws variants accept a NULL scratch for the stream's own buffers. */
typedef struct gait_kin_scratch gait_kin_scratch;
int gait_kin_scratch_create(gait_kin_scratch **out, size_t frames, gait_error *err);
int gait_kin_scratch_reserve(gait_kin_scratch *ws, size_t frames, gait_error *err);
void gait_kin_scratch_free(gait_kin_scratch *ws);
int gait_kin_stream_create_shared(gait_kin_stream **out, const gait_kin_options *o,
                                  double rate_hz, double buffer_s, gait_error *err);
size_t gait_kin_stream_window_frames(const gait_kin_stream *s);
int gait_kin_stream_push_ws(gait_kin_stream *s, gait_kin_scratch *ws, const gait_kin_frame *f,
                            gait_stride *out, size_t cap, size_t *n_out, gait_error *err);
int gait_kin_stream_flush_ws(gait_kin_stream *s, gait_kin_scratch *ws, gait_stride *out,
                             size_t cap, size_t *n_out, gait_error *err);

size_t gait_kin_stream_n_frames(const gait_kin_stream *s);   /* pushed since create/reset */
/* The body dimensions the stream's next strides would carry: over its
 * buffer now, the frames of the current run (since the create, reset or
 * restart at a gap in time), at most gait_kin_stream_window_frames of
 * them. A stride emitted early in a walk carries those of the frames so
 * far, while the batch pipeline measures the whole trial: a caller that
 * can wait re-scores such strides with these at the walk's end (gaitd's
 * rescored revision). *run_frames (optional): the current run's frames
 * pushed so far; at least window_frames means the buffer no longer holds
 * the whole run, and n_frames - run_frames (the run's first frame) changes
 * at a new run. out NULL: the run's length alone (the medians cost tens of
 * us). dims.n_frames 0 (every length NaN) before a frame with the joints.
 * No allocation. */
int gait_kin_stream_body_dims(const gait_kin_stream *s, gait_body_dims *out, size_t *run_frames,
                              gait_error *err);
/* Pushes until the one that runs the next analysis (the one that may emit
 * strides), that one included: >= 1; 0 for NULL. A scheduler can run such
 * a push first. */
size_t gait_kin_stream_frames_to_analysis(const gait_kin_stream *s);
size_t gait_kin_stream_n_invalid(const gait_kin_stream *s);  /* joint samples pushed invalid (NaN or mask) */
size_t gait_kin_stream_n_strides(const gait_kin_stream *s);  /* emitted since create/reset */

#ifdef __cplusplus
}
#endif

#endif
