#include "model_testlib.h"

#include <stddef.h>

#include "testutil.h"

void mt_random_state(unsigned long long *rng, const gait_model *m, double amp, double vamp,
                     double *z, double *zd)
{
    /* trunk, thigh1 (stance, behind), thigh2 (swing, ahead), shanks, feet, toes */
    static const double pose[GAIT_MODEL_MAX_SEG] = {0.05, -0.2, 0.3, -0.1, 0.1, 0.05, -0.1, 0.0, 0.1};
    size_t n = gait_model_nseg(m), nq = gait_model_nq(m);
    for (size_t i = 0; i < n; i++) {
        z[i] = pose[i] + gait_test_rand(rng, -amp, amp);
        zd[i] = gait_test_rand(rng, -vamp, vamp);
    }
    for (size_t i = n; i < nq; i++) {
        z[i] = (i == n ? 0.0 : 0.9) + gait_test_rand(rng, -0.3, 0.3);
        zd[i] = gait_test_rand(rng, -vamp, vamp);
    }
}

int mt_make(gait_model_variant v, gait_model_contact c, gait_bsp_table t, gait_model **m,
            gait_model_data **d)
{
    gait_model_spec sp;
    int rc = gait_model_spec_default(&sp, v, c, t, 1.78, 75.0, NULL);
    if (rc)
        return rc;
    sp.contact_fraction = 0.7;
    rc = gait_model_create(&sp, m, NULL);
    if (rc)
        return rc;
    rc = gait_model_data_create(*m, d, NULL);
    if (rc) {
        gait_model_free(*m);
        *m = NULL;
    }
    return rc;
}

const char *mt_contact_name(gait_model_contact c)
{
    return c == GAIT_CONTACT_PINNED ? "pinned" : "floating";
}
