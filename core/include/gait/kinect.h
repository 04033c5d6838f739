/* gaitid core: the Kinect v2 CSV files of the UCalgary gait dataset.
 *
 * Layout of `*_GeometricPositions_*.csv` (see GAIT_DATA/README.md,
 * kinect-ucalgary): one header line, then one row per frame, comma
 * separated, no timestamps (Kinect v2 at a nominal 30 Hz):
 *
 *   18 joints x (X, Y, Z) in metres, camera frame (X lateral, Y up, Z depth
 *   away from the camera), in the order of gait_kinect_joint below, then
 *   8 derived distances (m): SholdD, LSHD, RSHD, HIPD, LWristSpineD,
 *   RWristSpineD, ShoulDX, HipDX.
 *
 * The reader gives a trial with 18 points labelled GAIT_KINECT_LABEL_*
 * (metres, up axis +Y, rate GAIT_KINECT_RATE_HZ, source "kinect") and, when
 * present, the 8 distances as analog channels (one sample per frame, unit
 * "m", labelled as in the list above). An empty field is a missing sample
 * (NaN); so is a joint at exactly (0, 0, 0) (the Kinect SDK's "not
 * tracked") or with a depth Z below GAIT_KINECT_MIN_DEPTH_M (the Kinect v2
 * measures from 0.5 m; the dataset has tracking glitches that put whole
 * skeletons at 0.2 m). A file without a data row is GAIT_ENODATA naming
 * the file.
 */
#ifndef GAIT_KINECT_H
#define GAIT_KINECT_H

#include <stddef.h>

#include "gait/error.h"
#include "gait/trial.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GAIT_KINECT_RATE_HZ 30.0
#define GAIT_KINECT_N_JOINTS 18
#define GAIT_KINECT_N_DISTANCES 8
#define GAIT_KINECT_MIN_DEPTH_M 0.3

/* Point index of each joint in a trial read from a Kinect file. */
typedef enum gait_kinect_joint {
    GAIT_KINECT_FOOT_L = 0,
    GAIT_KINECT_ANKLE_L = 1,
    GAIT_KINECT_KNEE_L = 2,
    GAIT_KINECT_HIP_L = 3,
    GAIT_KINECT_FOOT_R = 4,
    GAIT_KINECT_ANKLE_R = 5,
    GAIT_KINECT_KNEE_R = 6,
    GAIT_KINECT_HIP_R = 7,
    GAIT_KINECT_SPINE_BASE = 8,
    GAIT_KINECT_SPINE_MID = 9,
    GAIT_KINECT_NECK = 10,
    GAIT_KINECT_HEAD = 11,
    GAIT_KINECT_SHOULDER_L = 12,
    GAIT_KINECT_SHOULDER_R = 13,
    GAIT_KINECT_WRIST_L = 14,
    GAIT_KINECT_WRIST_R = 15,
    GAIT_KINECT_ELBOW_L = 16,
    GAIT_KINECT_ELBOW_R = 17
} gait_kinect_joint;

/* Point labels (use with gait_trial_find). */
#define GAIT_KINECT_LABEL_FOOT_L "FootL"
#define GAIT_KINECT_LABEL_ANKLE_L "AnkleL"
#define GAIT_KINECT_LABEL_KNEE_L "KneeL"
#define GAIT_KINECT_LABEL_HIP_L "HipL"
#define GAIT_KINECT_LABEL_FOOT_R "FootR"
#define GAIT_KINECT_LABEL_ANKLE_R "AnkleR"
#define GAIT_KINECT_LABEL_KNEE_R "KneeR"
#define GAIT_KINECT_LABEL_HIP_R "HipR"
#define GAIT_KINECT_LABEL_SPINE_BASE "SpineBase"
#define GAIT_KINECT_LABEL_SPINE_MID "SpineMid"
#define GAIT_KINECT_LABEL_NECK "Neck"
#define GAIT_KINECT_LABEL_HEAD "Head"
#define GAIT_KINECT_LABEL_SHOULDER_L "ShoulderL"
#define GAIT_KINECT_LABEL_SHOULDER_R "ShoulderR"
#define GAIT_KINECT_LABEL_WRIST_L "WristL"
#define GAIT_KINECT_LABEL_WRIST_R "WristR"
#define GAIT_KINECT_LABEL_ELBOW_L "ElbowL"
#define GAIT_KINECT_LABEL_ELBOW_R "ElbowR"

/* Label of a joint ("FootL", ...), NULL when out of range. */
const char *gait_kinect_joint_label(int joint);
/* Label of derived distance i (0..7: "SholdD", ...), NULL when out of range. */
const char *gait_kinect_distance_label(int i);

/* Read a GeometricPositions CSV file. */
int gait_kinect_read(const char *path, gait_trial **out, gait_error *err);
/* The same from memory; name is used in messages and as the trial name. */
int gait_kinect_read_mem(const void *buf, size_t len, const char *name, gait_trial **out,
                         gait_error *err);

/* Walking condition of a run, from the file name suffix. */
typedef enum gait_kinect_condition {
    GAIT_KINECT_NORMAL = 0,         /* _N: Run1, Run2 */
    GAIT_KINECT_ABNORMAL_RIGHT = 1, /* _AR: induced right-leg abnormality, Run3, Run4 */
    GAIT_KINECT_ABNORMAL_LEFT = 2,  /* _AL: left-leg abnormality, Run5, Run6 */
    GAIT_KINECT_OTHER_ABNORMAL = 3  /* _OA: Run7 of some subjects */
} gait_kinect_condition;

/* "N", "AR", "AL", "OA" (NULL when out of range). */
const char *gait_kinect_condition_name(gait_kinect_condition c);

#define GAIT_KINECT_PATH_MAX 1024

typedef struct gait_kinect_entry {
    int subject;                     /* N of subN / subjectN */
    int run;                         /* M of RunM (= Seq_M) */
    gait_kinect_condition condition;
    char gender;                     /* 'F', 'M' or '?' */
    size_t bytes;                    /* file size; 0 = empty file (read gives GAIT_ENODATA) */
    char path[GAIT_KINECT_PATH_MAX]; /* path of the GeometricPositions file */
} gait_kinect_entry;

/* Enumerate dir/subN/RunM/subjectN_Seq_M_Gen_G_GeometricPositions_C.csv,
 * sorted by subject then run. Empty files are listed (bytes == 0) so that a
 * caller can report them; a file name that does not follow the pattern is
 * skipped. *out is malloc'd (free with gait_kinect_entries_free).
 * GAIT_EIO when dir cannot be read, GAIT_ENODATA when nothing was found. */
int gait_kinect_dataset_scan(const char *dir, gait_kinect_entry **out, size_t *n, gait_error *err);
void gait_kinect_entries_free(gait_kinect_entry *entries);

#ifdef __cplusplus
}
#endif

#endif
