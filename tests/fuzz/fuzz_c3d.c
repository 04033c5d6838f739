/* Fuzz target: C3D reader (header, parameters, data, plates, events), the
 * parameter accessors, and the writer on whatever the reader accepted
 * (inputs up to 128 KiB: the round trip doubles the cost of a run); a
 * trial of up to 2000 frames also goes through the kinematics with the
 * file's own events (GAIT_EVENTS_FILE: times NaN, negative, past the
 * frames, of no side), which end in strides or a message. */
#include <math.h>
#include <stdlib.h>

#include "fuzz.h"
#include "gait/c3d.h"
#include "gait/kin.h"
#include "gait/trial.h"

const char *const fuzz_corpus_dir = "c3d";
const char *const fuzz_corpus_suffix = ".c3d";
const size_t fuzz_corpus_max = 32;
/* header only: parameter block 2, key, nothing else */
const char fuzz_seed[] = "\x02\x50";
const size_t fuzz_seed_len = 2;

/* A small complete C3D from the writer: 4 frames, 3 points (one invalid
 * sample, one angle), 2 analog channels x 2, one force plate, 2 events. */
unsigned char *fuzz_extra_seed(size_t *len)
{
    gait_trial *t = NULL;
    gait_error e;
    unsigned char *buf = NULL;
    *len = 0;
    if (gait_trial_create(&t, 4, 3, 50.0, &e))
        return NULL;
    double *x = gait_trial_xyz(t);
    for (size_t i = 0; i < 36; i++)
        x[i] = 0.01 * (double)i;
    x[3] = x[4] = x[5] = NAN;
    gait_trial_set_point_kind(t, 2, GAIT_POINT_ANGLE);
    gait_trial_set_up_axis(t, 2, 1);
    gait_trial_set_analog(t, 2, 2, &e);
    gait_trial_set_plates(t, 1, 8, 100.0, &e);
    static const double cn[12] = { 0.6, 0, 0, 0, 0, 0, 0, 0.4, 0, 0.6, 0.4, 0 };
    for (int k = 0; k < 12; k++)
        gait_trial_plate_corners(t, 0)[k] = cn[k];
    gait_force_sample *s = gait_trial_plate(t, 0);
    for (size_t k = 4; k < 8; k++) {
        s[k].force[2] = 500.0 + (double)k;
        s[k].cop[0] = 0.3;
        s[k].cop[1] = 0.2;
        s[k].cop[2] = 0.0;
        s[k].free_moment = 1.0;
    }
    gait_event ev = { GAIT_EVENT_HEEL_STRIKE, GAIT_SIDE_LEFT, 0.02, "Foot Strike" };
    gait_trial_add_event(t, &ev, &e);
    ev.kind = GAIT_EVENT_TOE_OFF;
    ev.time_s = 0.04;
    gait_trial_add_event(t, &ev, &e);
    if (gait_c3d_write_mem(t, &buf, len, &e))
        buf = NULL;
    gait_trial_free(t);
    return buf;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gait_error e;
    gait_c3d *c = NULL;
    if (gait_c3d_parse_mem(data, size, "fuzz.c3d", &c, &e) == 0) {
        for (size_t i = 0; i < gait_c3d_n_params(c); i++) {
            gait_c3d_param_info in;
            gait_c3d_param_info_at(c, i, &in);
            (void)gait_c3d_number(c, (int)i, 0);
            char s[64];
            size_t n = gait_c3d_n_strings(c, (int)i);
            if (n)
                gait_c3d_string(c, (int)i, n - 1, s, sizeof s);
        }
        gait_c3d_free(c);
    }
    gait_trial *t = NULL;
    if (gait_c3d_read_mem(data, size, "fuzz.c3d", &t, &e) == 0 && size <= (128u << 10)) {
        unsigned char *buf = NULL;
        size_t len = 0;
        if (gait_c3d_write_mem(t, &buf, &len, &e) == 0) {
            gait_trial *r = NULL;
            if (gait_c3d_read_mem(buf, len, "fuzz-rt.c3d", &r, &e) == 0)
                gait_trial_free(r);
            free(buf);
        }
        if (gait_trial_n_frames(t) <= 2000) {
            gait_kin_options o;
            gait_kin_options_default(&o);
            o.events = GAIT_EVENTS_FILE;
            gait_kin_result *kr = NULL;
            int rc = gait_kin_analyse_trial(t, &o, &kr, &e);
            if (rc == 0) {
                for (size_t i = 0; i < gait_kin_result_n_strides(kr); i++)
                    if (gait_kin_result_stride(kr, i)->end_frame >= gait_trial_n_frames(t))
                        abort(); /* a stride past the trial */
                gait_kin_result_free(kr);
            } else if (!e.msg[0]) {
                abort(); /* a failure says why */
            }
        }
    }
    gait_trial_free(t);
    return 0;
}
