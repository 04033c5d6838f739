/* gaitid core: sagittal deviation scores of a stride.
 *
 * Per stride (one side) and per joint of gait/normative.h:
 *
 *   sagittal GPS   the RMS difference from the normative mean over the
 *                  cycle, in degrees, per joint (a "gait variable score")
 *                  and overall (RMS over the joints present), after Baker et
 *                  al. 2009's Gait Profile Score, on sagittal variables only;
 *   joint z        (GPS_j - mean_j) / sd_j against the normative strides' own
 *                  GPS_j distribution (models built from strides), or the
 *                  RMS of the band-normalised difference (x - mean) / sd over
 *                  the cycle (published tables);
 *   sagittal GDI   on the scale of Schwartz & Rozumalski 2008's Gait
 *                  Deviation Index: the stride's joint curves projected on
 *                  the first principal components ("features") of the
 *                  normative strides, d = distance to the normative mean
 *                  there (plus, by default, the residual outside them),
 *                  GDI = 100 - 10 (ln d - mean ln d_N) / sd ln d_N,
 *                  so that 100 is the normative mean and 10 points one SD.
 *
 * They are "sagittal" indices: the clinical GDI and GPS use 3D variables.
 * The model is const once built; scoring allocates nothing.
 */
#ifndef GAIT_DEVIATION_H
#define GAIT_DEVIATION_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/normative.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gait_devmodel gait_devmodel;

typedef struct gait_devmodel_config {
    unsigned joints;   /* joints to use (bit mask of 1u << gait_dev_joint) */
    size_t n_features; /* max PCA features for the GDI (default 15) */
    double retain;     /* variance the features keep (default 0.98) */
    int residual;      /* 1 (default): d also counts the part of the stride
                          outside the features, |v - mean|; 0: the features
                          only, as in Schwartz 2008. Features learned on
                          normative strides alone do not span pathological
                          deviations (a constant offset, a stiff knee), so
                          feature-only distances miss them. */
    int whiten;        /* 1: Mahalanobis distance in the features (each divided
                          by its normative SD) plus the residual over its
                          normative mean energy; 0 (default): Euclidean, as
                          the GDI */
} gait_devmodel_config;

void gait_devmodel_config_default(gait_devmodel_config *cfg);

/* Build from n normative strides, each GAIT_DEV_N_JOINTS x 101 (row-major,
 * NaN for an absent joint; a stride missing a selected joint is skipped).
 * Needs >= 3 usable strides. */
int gait_devmodel_train(const gait_devmodel_config *cfg, const double *curves, size_t n,
                        gait_devmodel **out, gait_error *err);
/* Build from a published band table only: GPS and band z, no GDI. */
int gait_devmodel_from_normative(const gait_devmodel_config *cfg, const gait_normative *ref,
                                 gait_devmodel **out, gait_error *err);
/* A model with the sagittal GDI for a published band, which has no
 * strides: strides drawn from the band (a fixed pseudo-random sequence,
 * smooth over the cycle, the band's SD reproduced pointwise) stand in for
 * the normative strides of gait_devmodel_train. The index is on the GDI
 * scale of that population: 100 at the band's mean curves, 10 points per
 * SD of ln d over strides drawn from it. Every caller (gaitd, `gait
 * report`) gets the same model from the same band. */
int gait_devmodel_gdi_from_normative(const gait_devmodel_config *cfg, const gait_normative *ref,
                                     gait_devmodel **out, gait_error *err);
void gait_devmodel_free(gait_devmodel *m);
/* Serialise (buf NULL: *len gets the size); versioned, little-endian,
 * checksummed, like the identification model. */
int gait_devmodel_save(const gait_devmodel *m, void *buf, size_t cap, size_t *len, gait_error *err);
int gait_devmodel_load(const void *buf, size_t len, gait_devmodel **out, gait_error *err);
const gait_normative *gait_devmodel_normative(const gait_devmodel *m);
unsigned gait_devmodel_joints(const gait_devmodel *m);
size_t gait_devmodel_n_features(const gait_devmodel *m); /* 0 when no GDI */

typedef struct gait_dev_score {
    double gps[GAIT_DEV_N_JOINTS]; /* deg, NaN when the joint is absent */
    double z[GAIT_DEV_N_JOINTS];
    double gps_overall;            /* deg */
    double z_max;                  /* largest joint z */
    int worst_joint;               /* argmax z, -1 when none */
    double gdi;                    /* NaN when the model has no features */
    double gdi_distance;           /* d in feature space */
    size_t n_nan;                  /* NaN samples met in selected joints */
} gait_dev_score;

/* Score one stride (GAIT_DEV_N_JOINTS x 101). A NaN sample in a selected
 * joint is skipped in the GPS and imputed by the normative mean in the GDI
 * (and counted); a joint with no finite sample is GAIT_ENODATA. */
int gait_dev_score_stride(const gait_devmodel *m, const double *curves, gait_dev_score *out,
                          gait_error *err);

/* Attribution of a walk with strides of both sides: per joint and side the
 * mean z over its strides, the side and joint that deviate most. */
typedef struct gait_dev_attribution {
    double z[2][GAIT_DEV_N_JOINTS]; /* [0 left, 1 right][joint], NaN when absent */
    double side_score[2];           /* mean over joints of z (higher = more deviant) */
    double gdi[2];                  /* mean sagittal GDI per side */
    int side;                       /* 0 left, 1 right, -1 undecided */
    int joint;                      /* worst joint on that side */
} gait_dev_attribution;

/* The GAIT_DEV_N_JOINTS x 101 curves of a stride of gait/kin.h, of its own
 * side: pelvic tilt where the pelvis markers measure it
 * (GAIT_STRIDE_PELVIS_TILT), else the trunk tilt standing in for it; hip,
 * knee, ankle. */
struct gait_stride;
void gait_dev_curves_from_stride(const struct gait_stride *st, double *curves);

/* The same curves of the opposite leg over its own cycle within the
 * stride: each stride holds one full cycle of both legs, the opposite's
 * starting at its strike (opp_foot_strike) and wrapping past 100 %; the
 * pelvis slot is shifted alike. -1 (curves all NaN) when the opposite strike
 * is unknown. */
int gait_dev_curves_opposite(const struct gait_stride *st, double *curves);

/* Per-leg features of one stride of gait/kin.h, from both legs' curves
 * and events within the stride (a stride holds one full cycle of each
 * leg): out[leg][f], leg 0 left, 1 right, NaN when unavailable.
 *   KNEE_ROM  knee flexion range over the cycle (deg)
 *   STANCE    the leg's stance, strike to toe off, as a fraction of the
 *             stride (the opposite leg's from opp_foot_strike to
 *             opp_foot_off + 1, steady walking assumed) */
enum { GAIT_LEGF_KNEE_ROM = 0, GAIT_LEGF_STANCE = 1, GAIT_DEV_LEG_N = 2 };
void gait_dev_leg_features(const struct gait_stride *st, double out[2][GAIT_DEV_LEG_N]);

/* Deviation from the walker's own baseline (an enrolled session, an
 * earlier visit): per side and joint the mean curve of the baseline's
 * strides and their mean normative z. */
typedef struct gait_dev_baseline {
    size_t n[2];                                        /* strides [left, right] */
    double mean[2][GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS]; /* deg, NaN where none */
    double z[2][GAIT_DEV_N_JOINTS];                     /* mean normative z, NaN unknown */
} gait_dev_baseline;
/* A growing set of strides' curves, sides and normative z (the input of
 * gait_dev_baseline_build), for callers that gather them one by one
 * (zero-initialise; gait_dev_strides_free). */
typedef struct gait_dev_strides {
    double *curves; /* n x GAIT_DEV_N_JOINTS x 101 */
    double *z;      /* n x GAIT_DEV_N_JOINTS */
    int *sides;
    size_t n, cap;
} gait_dev_strides;
/* Append one stride (curves GAIT_DEV_N_JOINTS x 101; z NULL: NaN). GAIT_ENOMEM
 * leaves the set as it was. */
int gait_dev_strides_add(gait_dev_strides *s, const double *curves, int side, const double *z,
                         gait_error *err);
void gait_dev_strides_free(gait_dev_strides *s);
/* From n strides: curves n x GAIT_DEV_N_JOINTS x 101 (NaN absent), sides[i]
 * (0 left, 1 right; others skipped), z n x GAIT_DEV_N_JOINTS their
 * normative joint z (NULL: none). No allocation. */
int gait_dev_baseline_build(const double *curves, const int *sides, const double *z, size_t n,
                            gait_dev_baseline *out, gait_error *err);
typedef struct gait_dev_own_score {
    double gps[GAIT_DEV_N_JOINTS]; /* RMS over the cycle of the stride's curve minus the
                                      baseline's mean curve, deg (NaN absent) */
    double dz[GAIT_DEV_N_JOINTS];  /* the stride's normative z minus the baseline's mean z */
    double gps_overall;            /* RMS of the joints' gps */
} gait_dev_own_score;
/* One stride of side against b: curves GAIT_DEV_N_JOINTS x 101, z its
 * normative joint z (NULL: dz NaN). GAIT_ENODATA when b has no stride of
 * that side or no joint in common. No allocation. */
int gait_dev_baseline_score(const gait_dev_baseline *b, int side, const double *curves,
                            const double *z, gait_dev_own_score *out, gait_error *err);
/* scores[i] of a stride of side sides[i] (0 left, 1 right). */
int gait_dev_attribute(const gait_dev_score *scores, const int *sides, size_t n,
                       gait_dev_attribution *out, gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
