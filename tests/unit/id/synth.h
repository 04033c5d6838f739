/* Synthetic walkers for the identification tests: each subject has its own
 * proportions and curve shapes; strides add noise. Deterministic. */
#ifndef GAIT_TEST_ID_SYNTH_H
#define GAIT_TEST_ID_SYNTH_H

#include <math.h>
#include <stddef.h>

#include "gait/signature.h"
#include "testutil.h"

typedef struct synth_subject {
    double stature, thigh, shank, foot, trunk, hipw, shoulderw;
    double amp[GAIT_SIG_N_CURVES], phase[GAIT_SIG_N_CURVES], off[GAIT_SIG_N_CURVES];
    double cadence, stride_len;
} synth_subject;

static inline void synth_subject_make(synth_subject *s, unsigned long long *seed)
{
    s->stature = gait_test_rand(seed, 1.5, 1.9);
    s->thigh = gait_test_rand(seed, 0.23, 0.26);
    s->shank = gait_test_rand(seed, 0.23, 0.26);
    s->foot = gait_test_rand(seed, 0.13, 0.16);
    s->trunk = gait_test_rand(seed, 0.28, 0.32);
    s->hipw = gait_test_rand(seed, 0.09, 0.12);
    s->shoulderw = gait_test_rand(seed, 0.19, 0.24);
    for (int c = 0; c < GAIT_SIG_N_CURVES; c++) {
        s->amp[c] = gait_test_rand(seed, 15, 30);
        s->phase[c] = gait_test_rand(seed, -0.6, 0.6);
        s->off[c] = gait_test_rand(seed, -8, 8);
    }
    s->cadence = gait_test_rand(seed, 95, 125);
    s->stride_len = gait_test_rand(seed, 1.1, 1.5);
}

/* One stride's raw signature; noise scales the stride-to-stride variation. */
static inline void synth_stride(const synth_subject *s, double noise, unsigned long long *seed,
                                double *raw)
{
    gait_sig_input in;
    gait_sig_input_init(&in);
    in.stature_m = s->stature + noise * gait_test_rand(seed, -0.01, 0.01);
    for (int sd = 0; sd < 2; sd++) {
        in.thigh_m[sd] = s->stature * s->thigh * (1 + noise * gait_test_rand(seed, -0.02, 0.02));
        in.shank_m[sd] = s->stature * s->shank * (1 + noise * gait_test_rand(seed, -0.02, 0.02));
        in.foot_m[sd] = s->stature * s->foot * (1 + noise * gait_test_rand(seed, -0.03, 0.03));
    }
    in.trunk_m = s->stature * s->trunk * (1 + noise * gait_test_rand(seed, -0.02, 0.02));
    in.hip_width_m = s->stature * s->hipw * (1 + noise * gait_test_rand(seed, -0.03, 0.03));
    in.shoulder_width_m = s->stature * s->shoulderw * (1 + noise * gait_test_rand(seed, -0.03, 0.03));
    double jitter = noise * gait_test_rand(seed, -0.05, 0.05);
    for (int sd = 0; sd < 2; sd++)
        for (int c = 0; c < GAIT_SIG_N_CURVES; c++)
            for (int t = 0; t < GAIT_SIG_POINTS; t++) {
                double u = 2.0 * M_PI * t / 100.0 + s->phase[c] + jitter + sd * M_PI;
                in.curve[sd][c][t] = s->off[c] + s->amp[c] * sin(u) +
                                     0.3 * s->amp[c] * sin(2 * u + s->phase[c]) +
                                     noise * gait_test_rand(seed, -2, 2);
            }
    in.cadence_spm = s->cadence + noise * gait_test_rand(seed, -3, 3);
    in.stride_length_m = s->stride_len + noise * gait_test_rand(seed, -0.05, 0.05);
    in.speed_mps = in.stride_length_m * in.cadence_spm / 120.0;
    in.stance_pct[0] = 60 + noise * gait_test_rand(seed, -2, 2);
    in.stance_pct[1] = 60 + noise * gait_test_rand(seed, -2, 2);
    in.double_support_pct = 20 + noise * gait_test_rand(seed, -2, 2);
    in.symmetry = 0.97 + noise * gait_test_rand(seed, -0.02, 0.02);
    in.stride_time_s = 120.0 / in.cadence_spm;
    gait_sig_build(&in, GAIT_FEAT_ALL, raw, NULL, NULL);
}

#endif
