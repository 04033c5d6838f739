/* Unit tests of the Kinect CSV reader on small synthetic files. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gait/kinect.h"
#include "iotest.h"

/* A header and `rows` rows; joint j coordinate c of frame f = 1 + f + j/100 + c/1000. */
static size_t make_csv(char *buf, size_t cap, int rows, int with_dist)
{
    size_t n = (size_t)snprintf(buf, cap, "Foot Left X, Y, Z, ... header\n");
    for (int f = 0; f < rows; f++) {
        for (int j = 0; j < 18; j++)
            for (int c = 0; c < 3; c++)
                n += (size_t)snprintf(buf + n, cap - n, "%s%.6f", (j || c) ? "," : "",
                                      1.0 + f + j / 100.0 + c / 1000.0);
        if (with_dist)
            for (int d = 0; d < 8; d++)
                n += (size_t)snprintf(buf + n, cap - n, ",%.3f", 0.5 + d);
        n += (size_t)snprintf(buf + n, cap - n, "\r\n");
    }
    return n;
}

static void test_read_values(void **state)
{
    (void)state;
    static char buf[65536];
    size_t n = make_csv(buf, sizeof buf, 5, 1);
    gait_trial *t = NULL;
    gait_error e = { 0 };
    assert_int_equal(gait_kinect_read_mem(buf, n, "x.csv", &t, &e), 0);
    assert_int_equal(gait_trial_n_frames(t), 5);
    assert_int_equal(gait_trial_n_points(t), 18);
    assert_true(gait_trial_rate(t) == 30.0);
    int sign = 0;
    assert_int_equal(gait_trial_up_axis(t, &sign), 1);
    assert_int_equal(sign, 1);
    assert_string_equal(gait_trial_label(t, GAIT_KINECT_KNEE_R), "KneeR");
    assert_int_equal(gait_trial_find(t, GAIT_KINECT_LABEL_SPINE_BASE), GAIT_KINECT_SPINE_BASE);
    const double *p = gait_trial_point(t, 3, GAIT_KINECT_ELBOW_R);
    assert_true(fabs(p[0] - (4 + 0.17)) < 1e-9);
    assert_true(fabs(p[2] - (4 + 0.17 + 0.002)) < 1e-9);
    assert_int_equal(gait_trial_n_analog(t), 8);
    assert_string_equal(gait_trial_analog_label(t, 7), "HipDX");
    assert_true(fabs(gait_trial_analog_const(t)[4 * 8 + 2] - 2.5) < 1e-12);
    assert_string_equal(gait_trial_source(t), "kinect");
    gait_trial_free(t);
}

static void test_joints_only_and_missing(void **state)
{
    (void)state;
    static char buf[65536];
    size_t n = make_csv(buf, sizeof buf, 2, 0);
    /* blank the Y of the first joint in frame 0: the whole joint becomes NaN */
    char *q = strchr(strchr(buf, '\n') + 1, ',');
    memmove(q + 1, strchr(q + 1, ','), strlen(strchr(q + 1, ',')) + 1);
    n = strlen(buf);
    gait_trial *t = NULL;
    gait_error e = { 0 };
    assert_int_equal(gait_kinect_read_mem(buf, n, "x.csv", &t, &e), 0);
    assert_int_equal(gait_trial_n_analog(t), 0);
    assert_true(isnan(gait_trial_point(t, 0, 0)[0]) && isnan(gait_trial_point(t, 0, 0)[2]));
    assert_false(isnan(gait_trial_point(t, 0, 1)[0]));
    gait_trial_free(t);
}

static void test_empty_and_bad(void **state)
{
    (void)state;
    gait_trial *t = NULL;
    gait_error e = { 0 };
    const char *path = iotest_write("subject6_empty.csv", "", 0);
    assert_non_null(path);
    assert_int_equal(gait_kinect_read(path, &t, &e), GAIT_ENODATA);
    assert_null(t);
    assert_non_null(strstr(e.msg, "subject6_empty.csv"));
    assert_int_equal(gait_kinect_read_mem("header only\n", 12, "h.csv", &t, &e), GAIT_ENODATA);
    const char *bad = "h\n1,2,3\n";
    assert_int_equal(gait_kinect_read_mem(bad, strlen(bad), "b.csv", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "line 2"));
    static char buf[65536];
    size_t n = make_csv(buf, sizeof buf, 3, 1);
    char *x = strstr(buf, "3.000000");
    x[0] = 'z';
    assert_int_equal(gait_kinect_read_mem(buf, n, "z.csv", &t, &e), GAIT_EFORMAT);
    assert_non_null(strstr(e.msg, "line 4"));
    assert_null(t);
    assert_int_equal(gait_kinect_read("/nonexistent/file.csv", &t, &e), GAIT_EIO);
    iotest_cleanup();
}

static void test_scan(void **state)
{
    (void)state;
    gait_kinect_entry *v = NULL;
    size_t n = 0;
    gait_error e = { 0 };
    assert_int_equal(gait_kinect_dataset_scan("/nonexistent", &v, &n, &e), GAIT_EIO);
    assert_string_equal(gait_kinect_condition_name(GAIT_KINECT_ABNORMAL_LEFT), "AL");
    assert_null(gait_kinect_joint_label(18));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_read_values),
        cmocka_unit_test(test_joints_only_and_missing),
        cmocka_unit_test(test_empty_and_bad),
        cmocka_unit_test(test_scan),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
