/* Building a normative reference from trials (gait normative, gait demo). */
#ifndef GAIT_CLIENT_NORMBUILD_H
#define GAIT_CLIENT_NORMBUILD_H

#include <stddef.h>

#include "gait/kin.h"
#include "gait/normative.h"
#include "gait/trial.h"

typedef struct gn_builder {
    double *curves; /* n x GAIT_DEV_N_JOINTS x 101 */
    size_t n, cap, n_refused, n_files_failed;
    const gait_kin_options *kin; /* the trials' kinematics; NULL: the defaults */
} gn_builder;

/* Add the strides of t (those ending by until_s when > 0) that pass the
 * plausibility gate. -1 on out of memory (a file without strides is
 * counted in n_files_failed, with a message). */
int gn_add_trial(gn_builder *b, const gait_trial *t, double until_s, const char *name);
/* Mean and SD of the strides, written to path (Schwartz layout, speed). */
int gn_write(const gn_builder *b, const char *speed, const char *path, gait_normative *ref);
void gn_free(gn_builder *b);

#endif
