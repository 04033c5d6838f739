/* Fuzz target: static trial calibration and a walk's centres from it. A
 * standing Plug-in Gait subject (16 markers with medial ones, 3 frames)
 * whose coordinates the input replaces, as pairs of (index, value): any
 * IEEE value (NaN, infinities, huge, a marker pair at one point, a pelvis
 * gone flat); options from the first byte (bit 6: a knee alignment
 * device, LKAX, LKD1, LKD2 and R alike, in place of the medial knee
 * markers and the feet's). The calibration must return 0 or an error, and
 * a walk made of the same frames must take what it gave. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "gait/kin.h"
#include "gait/trial.h"

const char *const fuzz_corpus_dir = "none";
const char *const fuzz_corpus_suffix = ".none";
const size_t fuzz_corpus_max = 0;
const char fuzz_seed[] = "\x01";
const size_t fuzz_seed_len = 1;
enum { NP = 20, NF = 3 };
static const char *const lab[NP] = {"LASI", "RASI", "LPSI", "RPSI", "LKNE", "RKNE", "LKNM",
                                    "RKNM", "LTHI", "RTHI", "LANK", "RANK", "LMED", "RMED",
                                    "LTIB", "RTIB", "LTOE", "RTOE", "LHEE", "RHEE"};
static const double pose[NP][3] = {
    {0.10, 0.125, 1.00}, {0.10, -0.125, 1.00}, {-0.06, 0.05, 1.00}, {-0.06, -0.05, 1.00},
    {0.06, 0.16, 0.50}, {0.06, -0.16, 0.50}, {0.06, 0.04, 0.50}, {0.06, -0.04, 0.50},
    {0.07, 0.17, 0.70}, {0.07, -0.17, 0.70}, {0.03, 0.13, 0.08}, {0.03, -0.13, 0.08},
    {0.03, 0.05, 0.09}, {0.03, -0.05, 0.09}, {0.04, 0.14, 0.25}, {0.04, -0.14, 0.25},
    {0.20, 0.10, 0.03}, {0.20, -0.10, 0.03}, {-0.02, 0.09, 0.04}, {-0.02, -0.09, 0.04}};

/* A seed that moves every marker of frame 1 by a millimetre (a subject's
 * sway): the byte flips of the driver then land in coordinates. */
unsigned char *fuzz_extra_seed(size_t *len)
{
    size_t n = 1 + (size_t)NP * 3 * 9;
    unsigned char *b = malloc(n);
    if (!b) {
        *len = 0;
        return NULL;
    }
    b[0] = 0xc1; /* up axis, a KAD, the widths given */
    size_t q = 1;
    for (unsigned k = 0; k < NP * 3; k++) {
        double v = pose[k / 3][k % 3] + 0.001;
        uint64_t u;
        memcpy(&u, &v, sizeof u);
        b[q++] = (unsigned char)(NP * 3 + k);
        for (int i = 7; i >= 0; i--)
            b[q++] = (unsigned char)(u >> (8 * i));
    }
    *len = n;
    return b;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_in b = {data, size};
    unsigned opt = fuzz_u8(&b);
    gait_trial *t = NULL;
    gait_error e;
    if (gait_trial_create(&t, NF, NP, 100.0, &e))
        return 0;
    static const char *const kad[NP] = {[6] = "LKAX", [7] = "RKAX", [16] = "LKD1", [17] = "RKD1",
                                        [18] = "LKD2", [19] = "RKD2"};
    for (size_t i = 0; i < NP; i++)
        gait_trial_set_label(t, i, (opt & 64) && kad[i] ? kad[i] : lab[i], NULL);
    double *x = gait_trial_xyz(t);
    for (size_t f = 0; f < NF; f++) {
        memcpy(x + f * NP * 3, pose, sizeof pose);
        /* the device's arms from KNE: out, forward, up (80 mm) */
        for (int s = 0; opt & 64 && s < 2; s++) {
            const int at[3] = {6 + s, 16 + s, 18 + s};
            for (int m = 0; m < 3; m++)
                for (int k = 0; k < 3; k++)
                    x[(f * NP + (size_t)at[m]) * 3 + (size_t)k] =
                        pose[4 + s][k] + (k == (m == 0 ? 1 : m == 1 ? 0 : 2) ? (m == 0 && s ? -0.08 : 0.08) : 0.0);
        }
    }
    while (b.n >= 9) {
        unsigned k = fuzz_u8(&b) % (NF * NP * 3);
        x[k] = fuzz_f64(&b);
    }
    if (opt & 1)
        gait_trial_set_up_axis(t, 2, 1);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.foot_flat = (opt >> 1) & 1;
    o.hjc = (gait_hjc_method)((opt >> 2) % 3);
    if (opt & 32)
        o.leg_length_m[0] = o.leg_length_m[1] = 0.85;
    if (opt & 128)
        o.knee_width_m[0] = o.knee_width_m[1] = o.ankle_width_m[0] = o.ankle_width_m[1] = 0.09;
    gait_kin_static c;
    if (gait_kin_static_calibrate(t, &o, &c, &e) == 0) {
        gait_kin_options w;
        gait_kin_options_default(&w);
        gait_kin_static_apply(&c, &w);
        gait_kin_joints *j = NULL;
        if (gait_kin_joints_from_trial(t, &w, &j, &e) == 0)
            gait_kin_joints_free(j);
    }
    gait_trial_free(t);
    return 0;
}
