/* Schwartz 2008 normative curves read from GAIT_DATA against values of the
 * file itself (rows [percent, mean - SD, mean + SD] quoted below) and the
 * published shape of normal sagittal kinematics. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "gait/deviation.h"
#include "gait/normative.h"
#include "testutil.h"

#define CHECK(c)                                                      \
    do {                                                              \
        if (!(c)) {                                                   \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #c); \
            return 1;                                                 \
        }                                                             \
    } while (0)

int main(void)
{
    gait_test_require_data();
    char path[4096];
    gait_test_data_path(path, sizeof path, "normative/Schwartz2008.json");
    gait_normative r;
    gait_error err;
    if (gait_normative_load_schwartz(path, "Free", &r, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
    }
    CHECK(r.joints == 0xFu);
    /* Free/KneeAngles/X rows 0, 1: [0, -0.1014, 11.2088], [2, 2.4518, 13.4306] */
    double k0 = 0.5 * (-0.1014 + 11.2088), k2 = 0.5 * (2.4518 + 13.4306);
    CHECK(fabs(r.mean[GAIT_DEV_KNEE][0] - k0) < 1e-9);
    CHECK(fabs(r.sd[GAIT_DEV_KNEE][0] - 0.5 * (11.2088 + 0.1014)) < 1e-9);
    CHECK(fabs(r.mean[GAIT_DEV_KNEE][2] - k2) < 1e-9);
    CHECK(fabs(r.mean[GAIT_DEV_KNEE][1] - 0.5 * (k0 + k2)) < 1e-9); /* resampled half way */
    /* HipAngles/X row 0 [0, 30.4006, 41.2522]; AnkleAngles/X [0, -7.6606, 3.462];
     * PelvisAngles/X [0, 7.2062, 17.1656] */
    CHECK(fabs(r.mean[GAIT_DEV_HIP][0] - 0.5 * (30.4006 + 41.2522)) < 1e-9);
    CHECK(fabs(r.mean[GAIT_DEV_ANKLE][0] - 0.5 * (-7.6606 + 3.462)) < 1e-9);
    CHECK(fabs(r.mean[GAIT_DEV_PELVIS][0] - 0.5 * (7.2062 + 17.1656)) < 1e-9);
    /* normal gait: peak knee flexion in swing 55..70 deg after 60 % of the
     * cycle; hip extends below 0 in late stance */
    double kmax = -1e9, hmin = 1e9;
    int at = -1;
    for (int t = 0; t < GAIT_DEV_POINTS; t++) {
        if (r.mean[GAIT_DEV_KNEE][t] > kmax) {
            kmax = r.mean[GAIT_DEV_KNEE][t];
            at = t;
        }
        if (r.mean[GAIT_DEV_HIP][t] < hmin)
            hmin = r.mean[GAIT_DEV_HIP][t];
    }
    printf("Schwartz2008 Free: knee peak %.1f deg at %d %%, hip minimum %.1f deg\n", kmax, at, hmin);
    CHECK(kmax > 55 && kmax < 70 && at > 60 && at < 80);
    CHECK(hmin < 5);
    /* a table model scores its own mean at band z 0 */
    gait_devmodel *m = NULL;
    CHECK(gait_devmodel_from_normative(NULL, &r, &m, &err) == 0);
    double x[GAIT_DEV_N_JOINTS * GAIT_DEV_POINTS];
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
        for (int t = 0; t < GAIT_DEV_POINTS; t++)
            x[j * GAIT_DEV_POINTS + t] = r.mean[j][t] + (j == GAIT_DEV_KNEE ? r.sd[j][t] : 0.0);
    gait_dev_score sc;
    CHECK(gait_dev_score_stride(m, x, &sc, &err) == 0);
    /* knee one SD off everywhere: band z 1, the worst joint */
    CHECK(fabs(sc.z[GAIT_DEV_KNEE] - 1.0) < 1e-9);
    CHECK(sc.worst_joint == GAIT_DEV_KNEE);
    gait_devmodel_free(m);
    CHECK(gait_normative_load_schwartz(path, "Jogging", &r, &err) == GAIT_ENOTFOUND);
    return 0;
}
