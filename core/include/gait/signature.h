/* gaitid core: the gait signature, a versioned raw feature vector.
 *
 * A signature describes one stride (or a summary of several) with fixed
 * groups of features at fixed offsets (layout GAIT_SIG_VERSION):
 *
 *   lengths        body proportions: stature (m) and segment lengths over
 *                  stature (thigh, shank, foot per side; trunk; hip and
 *                  shoulder width)
 *   angles         time-normalised sagittal curves, 101 points per cycle,
 *                  hip, knee, ankle joint angles and trunk, thigh, shank
 *                  segment angles (degrees), of the stride's own side
 *                  (ipsilateral, index 0) then the other side (index 1),
 *                  so that left and right strides line up
 *   spatiotemporal cadence, stride length / stature, speed / stature,
 *                  stance % per side, double support %, symmetry, stride time
 *   model          fitted body-model parameters made dimensionless
 *   energy         energy criteria from inverse dynamics (per body mass):
 *                  gait_dyn_stride_energy of gait/invdyn.h, the stride's
 *                  own dynamics with the ground reaction estimated
 *
 * Unknown values are NaN: the identification model imputes them with its
 * training mean and counts them. The raw vector is what callers build; the
 * learned space (normalisation, PCA of the curves, LDA) lives in the model
 * of gait/ident.h, trained on a gallery and stored with it.
 */
#ifndef GAIT_SIGNATURE_H
#define GAIT_SIGNATURE_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The version names what the features mean, not only where they sit: a
 * template of another version is not comparable even at the same size.
 *   1  lengths: sagittal, per stride (raw_xy); no hip or shoulder width
 *   2  lengths and widths: the 3D body dimensions of gait_body_dims
 *      (gait/kin.h), over the trial or the stream's buffer */
#define GAIT_SIG_VERSION 2u

/* Feature groups (bit mask). */
enum {
    GAIT_FEAT_LENGTHS = 1u << 0,
    GAIT_FEAT_ANGLES = 1u << 1,
    GAIT_FEAT_SPATIOTEMPORAL = 1u << 2,
    GAIT_FEAT_MODEL = 1u << 3,
    GAIT_FEAT_ENERGY = 1u << 4,
    GAIT_FEAT_ALL = (1u << 5) - 1u
};
#define GAIT_SIG_N_GROUPS 5

/* Sagittal curves of a stride. */
typedef enum gait_sig_curve {
    GAIT_SIG_HIP = 0,   /* hip flexion, deg */
    GAIT_SIG_KNEE = 1,  /* knee flexion, deg */
    GAIT_SIG_ANKLE = 2, /* ankle dorsiflexion, deg */
    GAIT_SIG_TRUNK = 3, /* trunk segment angle from vertical, deg */
    GAIT_SIG_THIGH = 4, /* thigh segment angle from vertical, deg */
    GAIT_SIG_SHANK = 5, /* shank segment angle from vertical, deg */
    GAIT_SIG_N_CURVES = 6
} gait_sig_curve;

#define GAIT_SIG_POINTS 101
#define GAIT_SIG_N_MODEL 16
#define GAIT_SIG_N_ENERGY 8

/* Group sizes and offsets in the raw vector. */
#define GAIT_SIG_N_LENGTHS 10       /* stature, thigh L/R, shank L/R, foot L/R, trunk, hip w, shoulder w */
#define GAIT_SIG_N_ANGLES (2 * GAIT_SIG_N_CURVES * GAIT_SIG_POINTS)
#define GAIT_SIG_N_SPATIOTEMPORAL 8 /* cadence, stride len, speed, stance L/R, dbl supp, symm, T */
#define GAIT_SIG_OFF_LENGTHS 0
#define GAIT_SIG_OFF_ANGLES (GAIT_SIG_OFF_LENGTHS + GAIT_SIG_N_LENGTHS)
#define GAIT_SIG_OFF_SPATIOTEMPORAL (GAIT_SIG_OFF_ANGLES + GAIT_SIG_N_ANGLES)
#define GAIT_SIG_OFF_MODEL (GAIT_SIG_OFF_SPATIOTEMPORAL + GAIT_SIG_N_SPATIOTEMPORAL)
#define GAIT_SIG_OFF_ENERGY (GAIT_SIG_OFF_MODEL + GAIT_SIG_N_MODEL)
#define GAIT_SIG_DIM (GAIT_SIG_OFF_ENERGY + GAIT_SIG_N_ENERGY)

/* What a stride gives the signature. Side index 0 = left, 1 = right for
 * the segment lengths; 0 = ipsilateral, 1 = contralateral for the curves
 * and the stance.
 * Anything unknown is NaN (gait_sig_input_init sets everything to NaN). */
typedef struct gait_sig_input {
    double stature_m;               /* body height (or head-to-floor estimate), m */
    double thigh_m[2], shank_m[2], foot_m[2];
    double trunk_m;                 /* hip centre to neck / shoulder centre, m */
    double hip_width_m, shoulder_width_m; /* between the hip / shoulder joint centres, m */
    double curve[2][GAIT_SIG_N_CURVES][GAIT_SIG_POINTS]; /* deg, 0..100 % of the cycle */
    double cadence_spm;             /* steps per minute */
    double stride_length_m;
    double speed_mps;
    double stance_pct[2];
    double double_support_pct;
    double symmetry;                /* step-time symmetry: min/max of the two step times */
    double stride_time_s;
    double model[GAIT_SIG_N_MODEL]; /* already dimensionless */
    size_t n_model;
    double energy[GAIT_SIG_N_ENERGY]; /* per body mass */
    size_t n_energy;
} gait_sig_input;

/* Everything NaN, counts 0. */
void gait_sig_input_init(gait_sig_input *in);

/* From one stride of the kinematics (gait/kin.h): body dimensions (the
 * stride's gait_body_dims: 3D medians over the trial or the stream's
 * buffer of thigh hip-knee, shank knee-ankle, foot ankle-toe, trunk
 * pelvis-neck, hip and shoulder widths; for a stride without them, the
 * sagittal medians over the stride, widths unknown), curves,
 * spatiotemporal parameters. stature_m is set to thigh + shank (mean of the sides) + trunk
 * when the caller does not know better (a head-to-floor estimate, a
 * measured height): set it after the call. */
struct gait_stride;
int gait_sig_from_stride(const struct gait_stride *s, gait_sig_input *in, gait_error *err);

/* Segment lengths in 3D from canonical joint trajectories (gait/kin.h),
 * frames [first, first + n): gait_kin_joints_body_dims (thigh, shank,
 * foot, trunk, hip and shoulder width), as the pipeline measures a
 * stride's dims. Overwrites those
 * fields (NaN when a joint is absent) and, when stature_m is NaN, sets it as
 * gait_sig_from_stride does. */
struct gait_kin_joints;
int gait_sig_lengths_from_joints(const struct gait_kin_joints *j, size_t first, size_t n,
                                 gait_sig_input *in, gait_error *err);

/* Plausibility gate of a stride before it becomes a signature: a stride
 * length of 0.2..1.5 statures, a speed of 0.1..1.5 statures per second,
 * a cadence of 40..200 steps/min, joint curves within broad ranges that
 * catch a lost skeleton or a wrapped angle but allow a marker-less
 * system's offsets (hip -90..130, knee -60..140, ankle -100..100 degrees)
 * and segment
 * lengths of 0.1..0.4 stature (foot 0.02..0.4, trunk 0.1..0.6). A capture system that loses the skeleton
 * (a Kinect at the edge of its field) yields strides that fail it.
 * Returns 0, or GAIT_ERANGE naming the first value out of range; NaN
 * values are not judged. */
int gait_sig_check(const gait_sig_input *in, gait_error *err);

/* Fill the raw signature (GAIT_SIG_DIM doubles) from in: ratios are formed
 * here (lengths over stature, stride length over stature, ...). Groups not in
 * `groups` are NaN. Returns 0, or GAIT_EINVAL (NULL). *n_nan, when not NULL,
 * receives the number of NaN entries among the selected groups. */
int gait_sig_build(const gait_sig_input *in, unsigned groups, double *raw, size_t *n_nan,
                   gait_error *err);

/* Mean of n raw signatures ignoring NaNs per entry (a stream's summary). */
int gait_sig_mean(const double *raw, size_t n, double *out, gait_error *err);

/* Parse "all", "lengths", "angles", "spatiotemporal" (or "st"), "model",
 * "energy", comma separated, optionally "all,-angles". */
int gait_sig_parse_groups(const char *s, unsigned *groups, gait_error *err);
/* "lengths+angles+..." into buf. */
const char *gait_sig_groups_name(unsigned groups, char *buf, size_t cap);
/* Offset and size of one group (bit) in the raw vector; 0 on success. */
int gait_sig_group_range(unsigned group_bit, size_t *offset, size_t *count);

#ifdef __cplusplus
}
#endif

#endif
