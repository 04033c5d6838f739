/* Shared helpers of the model tests and benchmark (tests/unit/model). */
#ifndef GAIT_TEST_MODEL_TESTLIB_H
#define GAIT_TEST_MODEL_TESTLIB_H

#include "gait/model.h"

/* A walking-like single-support pose plus uniform noise of +-amp (rad);
 * root within +-0.3 m of (0, 0.9). */
void mt_random_state(unsigned long long *rng, const gait_model *m, double amp, double vamp,
                     double *z, double *zd);
/* Build model + data (asserting success in the caller is up to it). */
int mt_make(gait_model_variant v, gait_model_contact c, gait_bsp_table t, gait_model **m,
            gait_model_data **d);
const char *mt_contact_name(gait_model_contact c);

#endif
