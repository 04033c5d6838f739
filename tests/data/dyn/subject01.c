#include "subject01.h"

#include <stdio.h>

#include "gait/trc.h"
#include "testutil.h"

int gait_test_subject01(gait_trial **out)
{
    char p1[1024], p2[1024];
    gait_test_data_path(p1, sizeof p1, "opensim/subject01_walk.trc");
    gait_test_data_path(p2, sizeof p2, "opensim/subject01_walk_grf.mot");
    gait_error err = { 0, "" };
    gait_trial *t = NULL;
    gait_table *grf = NULL;
    int rc = gait_trc_read(p1, &t, &err) || gait_table_read(p2, &grf, &err) ||
             gait_table_to_plates(grf, t, &err);
    gait_table_free(grf);
    if (rc) {
        fprintf(stderr, "subject01: %s\n", err.msg);
        gait_trial_free(t);
        return -1;
    }
    *out = t;
    return 0;
}
