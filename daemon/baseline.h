/* gaitd: deviation from a walker's own enrolled baseline.
 *
 * The baseline of a subject is its stored templates enrolled as its
 * baseline (EnrollRequest.baseline: the latest such enrollment), or, when
 * it has none, all its stored templates (the strides it was enrolled
 * with), per side: the mean of their own-side hip, knee and ankle
 * curves and the mean of their normative z per joint. A stream resolves
 * the baseline of the subject its strides are compared with (the claimed
 * subject, else the match) on first use and again when that subject's
 * templates change (gd_engine_subject_version), reading them from the
 * store: nothing per subject is kept in memory beyond the streams' caches
 * (about 7 kB a stream). Resolving allocates inside SQLite and runs once
 * per stream and version of its subject; scoring a stride against a
 * resolved baseline allocates nothing.
 */
#ifndef GAITD_BASELINE_H
#define GAITD_BASELINE_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#include "gait.h"
#include "gait/deviation.h"
#include "gait/kin.h"
#include "gait/normative.h"
#include "store.h"

typedef struct gd_baseline {
    char subject[64];     /* whose ("" none resolved) */
    uint64_t version;     /* gd_engine_subject_version when resolved */
    uint64_t seen_gen;    /* the engine's generation when last found current */
    int resolved;         /* 1 when subject and version are set */
    int marked;           /* 1: the templates enrolled as the baseline, 0: all */
    /* per side and joint (GAIT_DEV_*): the mean own-side curve, deg, and
     * the mean normative z of those templates (gait/deviation.h) */
    gait_dev_baseline own;
} gd_baseline;

/* Resolve b for subject at its version ver: a no-op when it is
 * current; else the subject's templates are read from s (the caller holds
 * the store's lock) and scored against dev (NULL: no normative z). 0 (b
 * holds the baseline, n[] may be 0: no template of a known side), or a
 * GAIT_E* code of the store (b then resolves nothing until retried). */
int gd_baseline_resolve(gd_baseline *b, gd_store *s, const gait_devmodel *dev,
                        const char *subject, uint64_t ver, char *msg, size_t cap);

/* Whether b is current for subject at version ver (no store access). */
int gd_baseline_current(const gd_baseline *b, const char *subject, uint64_t ver);

/* Make b current for subject (the one place gaitd does): a no-op while the
 * engine's generation is the one last seen (nothing in the gallery
 * changed) or the subject's version is unchanged; else its templates are
 * read from s, waiting at most wait_ns for store_lock. 0 when b is current
 * for subject (n[] may be 0: no baseline), GAIT_ESTATE when the store was
 * busy for longer (b unchanged: try again later), or the store's error
 * (msg). */
struct gd_engine;
int gd_baseline_update(gd_baseline *b, struct gd_engine *e, gd_store *s,
                       pthread_mutex_t *store_lock, const char *subject, int64_t wait_ns,
                       char *msg, size_t cap);

/* A stride of side (0 left, 1 right) against b: for each joint of norm
 * (its normative deviations, gd_engine_deviation) that b has, a Deviation
 * with reference REFERENCE_OWN_BASELINE: gps_deg the RMS over the cycle of
 * the stride's curve minus the baseline's mean curve (a profile score
 * against the walker's own baseline), z the stride's normative z minus the
 * baseline's mean z. Into out (cap entries); *gps_overall the RMS of those
 * joint scores (NaN when none). The number written. No allocation. */
size_t gd_baseline_score(const gd_baseline *b, const gait_stride *st, int side,
                         const gait_v1_Deviation *norm, size_t n_norm, gait_v1_Deviation *out,
                         size_t cap, float *gps_overall);

#endif
