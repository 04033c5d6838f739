/* Fuzz target: live marker streams (gait_kin_markers, as `gait bridge`
 * runs them). The input picks a subset of a Plug-in Gait marker
 * vocabulary (with a subject prefix, Kinect joints or junk among them),
 * the joint centre options (widths, leg lengths, the hip method, static
 * nodes, wand rotations) and then the frames' coordinates as raw IEEE
 * doubles (NaN, infinities, huge and subnormal values come through).
 * Setup fails with a message or the stream runs; every joint it gives is
 * finite where it says valid and NaN where not. When every marker is
 * measured in some frame, the stream's joints are the batch's
 * (gait_kin_joints_from_trial of the same frames) bit for bit. Flag 128
 * picks from OpenSim's labels instead: the stream is calibrated on the
 * input's frames (gait_kin_markers_calibrate, the functional knee and
 * ankle) before it solves them, or refuses with a message and keeps
 * refusing to solve. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "gait/kin.h"
#include "gait/trial.h"

const char *const fuzz_corpus_dir = "none";
const char *const fuzz_corpus_suffix = ".none";
const size_t fuzz_corpus_max = 0;
const char fuzz_seed[] = "\xff\xff\x0f\x00\x07\x01"
                         "\x00\x00\x00\x00\x00\x00\xf0\x3f\x00\x00\x00\x00\x00\x00\x00\x40";
const size_t fuzz_seed_len = sizeof fuzz_seed - 1;
unsigned char *fuzz_extra_seed(size_t *len)
{
    *len = 0;
    return NULL;
}

static const char *const vocab[] = { "LASI", "RASI", "LPSI", "RPSI", "SACR", "LTHI", "LKNE",
                                     "LTIB", "LANK", "LHEE", "LTOE", "RTHI", "RKNE", "RTIB",
                                     "RANK", "RHEE", "RTOE", "C7",   "LSHO", "RSHO", "Bob:LASI",
                                     "HipLeft", "KneeLeft", "AnkleLeft", "SpineBase", "junk",
                                     "R.ASIS", "L.ASIS", "V.Sacral", "pelvis", "hip_l", "*9" };
#define NV (sizeof vocab / sizeof vocab[0])
static const char *const osim_vocab[] = {
    "R.ASIS",        "L.ASIS",        "V.Sacral",      "R.Heel",        "L.Heel",
    "R.Toe.Tip",     "L.Toe.Tip",     "R.Shank.Upper", "L.Shank.Upper", "R.Shank.Front",
    "R.Shank.Rear",  "L.Shank.Front", "L.Shank.Rear",  "R.Thigh.Upper", "R.Thigh.Front",
    "R.Thigh.Rear",  "L.Thigh.Upper", "L.Thigh.Front", "L.Thigh.Rear",  "R.Midfoot.Sup",
    "R.Midfoot.Lat", "L.Midfoot.Sup", "L.Midfoot.Lat", "R.Acromium",    "L.Acromium"};
#define NO (sizeof osim_vocab / sizeof osim_vocab[0])
#define MAX_FRAMES 64

static double take(const uint8_t **p, size_t *n)
{
    double v = 0;
    if (*n >= sizeof v) {
        memcpy(&v, *p, sizeof v);
        *p += sizeof v;
        *n -= sizeof v;
    } else {
        *n = 0;
    }
    return v;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 6)
        return 0;
    uint32_t pick;
    memcpy(&pick, data, 4);
    uint8_t flags = data[4], n_frames = (uint8_t)(1 + data[5] % (MAX_FRAMES - 1));
    const uint8_t *p = data + 6;
    size_t n = size - 6;
    const char *lab[NV > NO ? NV : NO];
    size_t nm = 0;
    const int osim = flags & 128;
    for (size_t i = 0; i < (osim ? NO : NV); i++)
        if (pick & (1u << (i % 32)))
            lab[nm++] = osim ? osim_vocab[i] : vocab[i];
    if (!nm)
        return 0;
    gait_kin_options o;
    gait_kin_options_default(&o);
    if (flags & 1)
        o.knee_width_m[0] = o.knee_width_m[1] = 0.1;
    if (flags & 2)
        o.ankle_width_m[0] = o.ankle_width_m[1] = 0.07;
    if (flags & 4)
        o.leg_length_m[0] = o.leg_length_m[1] = 0.9;
    o.hjc = (gait_hjc_method)((flags >> 3) & 3);
    if (flags & 32) {
        o.knee_node_m[0][0] = 0.01;
        o.knee_node_m[0][1] = 0.05;
        o.knee_node_m[0][2] = 0.0;
    }
    if (flags & 64)
        o.thigh_rotation_deg[1] = 12.0;
    gait_kin_markers *k = NULL;
    gait_error e;
    if (gait_kin_markers_setup(&k, lab, nm, 100.0, &o, &e) != GAIT_OK) {
        if (!e.msg[0] || k)
            abort();
        return 0;
    }
    gait_trial *t = NULL;
    if (gait_trial_create(&t, n_frames, nm, 100.0, NULL) != GAIT_OK)
        abort();
    for (size_t i = 0; i < nm; i++)
        gait_trial_set_label(t, i, lab[i], NULL);
    double *x = gait_trial_xyz(t);
    static gait_kin_frame out[MAX_FRAMES];
    unsigned char measured[NV] = { 0 };
    for (size_t f = 0; f < n_frames; f++) {
        double *row = x + f * nm * 3;
        for (size_t i = 0; i < nm * 3; i++)
            row[i] = take(&p, &n);
        for (size_t i = 0; i < nm; i++)
            measured[i] |= isfinite(row[3 * i]) && isfinite(row[3 * i + 1]) &&
                           isfinite(row[3 * i + 2]);
    }
    if (gait_kin_markers_set(k) == GAIT_MARKERSET_OPENSIM) {
        gait_kin_frame none;
        if (gait_kin_markers_solve(k, x, 0.0, &none) != GAIT_ESTATE)
            abort(); /* not before its calibration */
        e.msg[0] = '\0';
        if (gait_kin_markers_calibrate(k, t, &e) != GAIT_OK) {
            if (!e.msg[0] || gait_kin_markers_solve(k, x, 0.0, &none) != GAIT_ESTATE)
                abort();
            gait_trial_free(t);
            gait_kin_markers_cleanup(k);
            return 0;
        }
    }
    for (size_t f = 0; f < n_frames; f++) {
        double *row = x + f * nm * 3;
        if (gait_kin_markers_solve(k, row, (double)f / 100.0, &out[f]) != GAIT_OK)
            abort();
        for (int j = 0; j < GAIT_JOINT_COUNT; j++) {
            int valid = (out[f].valid >> j) & 1;
            for (int a = 0; a < 3; a++)
                if (valid ? !isfinite(out[f].xyz[j][a]) : !isnan(out[f].xyz[j][a]))
                    abort();
        }
    }
    int all = n_frames > 0;
    for (size_t i = 0; i < nm; i++)
        all &= measured[i];
    gait_kin_joints *J = NULL;
    if (all && gait_kin_joints_from_trial(t, &o, &J, NULL) == GAIT_OK) {
        for (size_t f = 0; f < n_frames; f++) {
            gait_kin_frame b;
            gait_kin_joints_frame(J, f, &b);
            for (int j = 0; j < GAIT_JOINT_COUNT; j++)
                for (int a = 0; a < 3; a++) {
                    double u = out[f].xyz[j][a], v = b.xyz[j][a];
                    if (!(u == v || (isnan(u) && isnan(v))))
                        abort();
                }
        }
        gait_kin_joints_free(J);
    }
    gait_trial_free(t);
    gait_kin_markers_cleanup(k);
    return 0;
}
