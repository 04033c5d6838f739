/* The data tests of dyn: OpenSim's subject01 walk with its plates. */
#ifndef GAIT_TEST_SUBJECT01_H
#define GAIT_TEST_SUBJECT01_H

#include "gait/trial.h"

/* GAIT_DATA's opensim/subject01_walk.trc with its two force plates
 * (subject01_walk_grf.mot) attached: 0, or -1 (said on stderr). Free with
 * gait_trial_free. */
int gait_test_subject01(gait_trial **out);

#endif
