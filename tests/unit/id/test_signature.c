/* Signature layout and adapters: ratios formed from known geometry, the
 * ipsilateral/contralateral order of the curves, 3D lengths from joint
 * trajectories against hand-computed distances, the plausibility gate. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "gait/kin.h"
#include "gait/signature.h"

static void test_build_ratios(void **state)
{
    (void)state;
    gait_sig_input in;
    gait_sig_input_init(&in);
    in.stature_m = 1.8;
    in.thigh_m[0] = 0.45;
    in.shank_m[1] = 0.36;
    in.hip_width_m = 0.18;
    in.stride_length_m = 1.44;
    in.speed_mps = 1.26;
    in.cadence_spm = 105;
    double raw[GAIT_SIG_DIM];
    size_t nn = 0;
    assert_int_equal(gait_sig_build(&in, GAIT_FEAT_LENGTHS | GAIT_FEAT_SPATIOTEMPORAL, raw, &nn, NULL), 0);
    assert_true(fabs(raw[GAIT_SIG_OFF_LENGTHS + 0] - 1.8) < 1e-12);
    assert_true(fabs(raw[GAIT_SIG_OFF_LENGTHS + 1] - 0.25) < 1e-12); /* 0.45 / 1.8 */
    assert_true(fabs(raw[GAIT_SIG_OFF_LENGTHS + 4] - 0.2) < 1e-12);  /* 0.36 / 1.8 */
    assert_true(fabs(raw[GAIT_SIG_OFF_LENGTHS + 8] - 0.1) < 1e-12);  /* 0.18 / 1.8 */
    assert_true(fabs(raw[GAIT_SIG_OFF_SPATIOTEMPORAL + 1] - 0.8) < 1e-12);
    assert_true(fabs(raw[GAIT_SIG_OFF_SPATIOTEMPORAL + 2] - 0.7) < 1e-12);
    assert_true(isnan(raw[GAIT_SIG_OFF_ANGLES])); /* group not selected */
    /* 10 + 8 selected entries, 4 + 3 given */
    assert_int_equal(nn, (GAIT_SIG_N_LENGTHS - 4) + (GAIT_SIG_N_SPATIOTEMPORAL - 3));
    size_t off, cnt;
    assert_int_equal(gait_sig_group_range(GAIT_FEAT_ANGLES, &off, &cnt), 0);
    assert_int_equal(off, GAIT_SIG_OFF_ANGLES);
    assert_int_equal(cnt, 2 * 6 * 101);
    char b[64];
    assert_string_equal(gait_sig_groups_name(GAIT_FEAT_LENGTHS | GAIT_FEAT_ANGLES, b, sizeof b),
                        "lengths+angles");
}

static gait_stride *make_stride(gait_side side)
{
    gait_stride *s = calloc(1, sizeof *s);
    s->side = side;
    s->n_raw = 3;
    for (size_t i = 0; i < 3; i++) {
        /* a straight leg: hip (0, 0.9), knee (0, 0.5), ankle (0, 0.1), toe (0.15, 0.05) */
        for (int sd = 0; sd < 2; sd++) {
            gait_side gs = sd ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
            double *h = s->raw_xy[i][gait_joint_side(GAIT_JOINT_HIP_L, gs)];
            double *k = s->raw_xy[i][gait_joint_side(GAIT_JOINT_KNEE_L, gs)];
            double *a = s->raw_xy[i][gait_joint_side(GAIT_JOINT_ANKLE_L, gs)];
            double *t = s->raw_xy[i][gait_joint_side(GAIT_JOINT_TOE_L, gs)];
            h[0] = 0; h[1] = 0.9;
            k[0] = 0; k[1] = 0.5 + 0.01 * (double)i; /* thigh 0.40, 0.39, 0.38 -> median 0.39 */
            a[0] = 0; a[1] = 0.1;
            t[0] = 0.15; t[1] = 0.1;
        }
        s->raw_xy[i][GAIT_JOINT_PELVIS][1] = 0.9;
        s->raw_xy[i][GAIT_JOINT_NECK][1] = 1.4;
    }
    for (int a = 0; a < GAIT_ANGLE_COUNT; a++)
        for (int t = 0; t < GAIT_STRIDE_POINTS; t++)
            s->joint_deg[a][t] = 10.0 * a + 0.01 * t;
    for (int g = 0; g < GAIT_SEG_COUNT; g++)
        for (int t = 0; t < GAIT_STRIDE_POINTS; t++)
            s->segment_deg[g][t] = 100.0 + g;
    s->st.stride_time_s = 1.0;
    s->st.step_time_s = 0.45;
    s->st.stride_length_m = 1.2;
    s->st.speed_m_s = 1.2;
    s->st.cadence_steps_min = 120;
    s->st.stance_pct = 60;
    s->st.single_support_pct = 40;
    s->st.double_support_pct = 20;
    return s;
}

static void test_from_stride(void **state)
{
    (void)state;
    gait_stride *s = make_stride(GAIT_SIDE_RIGHT);
    gait_sig_input in;
    assert_int_equal(gait_sig_from_stride(s, &in, NULL), 0);
    assert_true(fabs(in.thigh_m[0] - 0.39) < 1e-12);
    assert_true(fabs(in.shank_m[1] - 0.41) < 1e-12); /* knee 0.51 - ankle 0.1, median */
    assert_true(fabs(in.foot_m[0] - 0.15) < 1e-12);
    assert_true(fabs(in.trunk_m - 0.5) < 1e-12);
    assert_true(fabs(in.stature_m - (0.39 + 0.41 + 0.5)) < 1e-12);
    assert_true(isnan(in.hip_width_m)); /* lateral: not in raw_xy */
    /* the pipeline's 3D dims, when it measured them, win, widths included */
    s->dims.thigh_m[0] = 0.44;
    s->dims.thigh_m[1] = 0.45;
    s->dims.shank_m[0] = s->dims.shank_m[1] = 0.42;
    s->dims.foot_m[0] = s->dims.foot_m[1] = 0.2;
    s->dims.trunk_m = 0.55;
    s->dims.hip_width_m = 0.19;
    s->dims.shoulder_width_m = NAN;
    s->dims.n_frames = 300;
    assert_int_equal(gait_sig_from_stride(s, &in, NULL), 0);
    assert_true(fabs(in.thigh_m[1] - 0.45) < 1e-12);
    assert_true(fabs(in.trunk_m - 0.55) < 1e-12);
    assert_true(fabs(in.hip_width_m - 0.19) < 1e-12);
    assert_true(isnan(in.shoulder_width_m));
    assert_true(fabs(in.stature_m - (0.445 + 0.42 + 0.55)) < 1e-12);
    memset(&s->dims, 0, sizeof s->dims);
    /* right stride: index 0 holds the right curves (angles 3..5) */
    assert_true(fabs(in.curve[0][GAIT_SIG_KNEE][0] - 40.0) < 1e-12);
    assert_true(fabs(in.curve[1][GAIT_SIG_KNEE][0] - 10.0) < 1e-12);
    assert_true(fabs(in.curve[0][GAIT_SIG_THIGH][5] - (100.0 + GAIT_SEG_THIGH_R)) < 1e-12);
    assert_true(fabs(in.curve[1][GAIT_SIG_SHANK][5] - (100.0 + GAIT_SEG_SHANK_L)) < 1e-12);
    assert_true(fabs(in.symmetry - 0.45 / 0.55) < 1e-12);
    assert_true(fabs(in.stance_pct[1] - 60.0) < 1e-12);
    assert_int_equal(gait_sig_check(&in, NULL), 0);
    /* a wrapped knee angle is refused */
    in.curve[1][GAIT_SIG_KNEE][50] = -178.0;
    gait_error err;
    assert_int_equal(gait_sig_check(&in, &err), GAIT_ERANGE);
    assert_non_null(strstr(err.msg, "knee"));
    in.curve[1][GAIT_SIG_KNEE][50] = 10.0;
    in.stride_length_m = -6.0; /* a lost skeleton */
    assert_int_equal(gait_sig_check(&in, &err), GAIT_ERANGE);
    s->side = GAIT_SIDE_NONE;
    assert_int_equal(gait_sig_from_stride(s, &in, NULL), GAIT_EINVAL);
    free(s);
}

static void test_lengths_3d(void **state)
{
    (void)state;
    gait_kin_joints *j = NULL;
    assert_int_equal(gait_kin_joints_create(&j, 5, 30.0, NULL), 0);
    for (int k = 0; k < GAIT_JOINT_COUNT; k++)
        j->present[k] = 1;
    j->present[GAIT_JOINT_TOE_L] = 0;
    for (size_t f = 0; f < 5; f++) {
        double *x = j->xyz + f * GAIT_JOINT_COUNT * 3;
        /* hip_l (0.1, 0.9, 0), knee_l (0.1, 0.5, 0.3): thigh 0.5 in 3D */
        double *h = x + GAIT_JOINT_HIP_L * 3, *k = x + GAIT_JOINT_KNEE_L * 3;
        h[0] = 0.1; h[1] = 0.9; h[2] = 0.0;
        k[0] = 0.1; k[1] = 0.5; k[2] = 0.3;
        double *hr = x + GAIT_JOINT_HIP_R * 3;
        hr[0] = -0.1; hr[1] = 0.9; hr[2] = 0.0; /* hip width 0.2 */
        if (f == 2)
            k[1] = NAN; /* a missing sample is skipped */
    }
    gait_sig_input in;
    gait_sig_input_init(&in);
    assert_int_equal(gait_sig_lengths_from_joints(j, 0, 5, &in, NULL), 0);
    assert_true(fabs(in.thigh_m[0] - 0.5) < 1e-12);
    assert_true(fabs(in.hip_width_m - 0.2) < 1e-12);
    assert_true(isnan(in.foot_m[0])); /* no toe */
    assert_int_equal(gait_sig_lengths_from_joints(j, 3, 5, &in, NULL), GAIT_EINVAL);
    gait_kin_joints_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_build_ratios),
        cmocka_unit_test(test_from_stride),
        cmocka_unit_test(test_lengths_3d),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
