/* Frames per second through the streaming kinematics pipeline for one
 * stream: a synthetic walker of 14 canonical joints at 100 Hz (and at the
 * Kinect's 30 Hz), pushed frame by frame; prints JSON lines
 *   {"name":"kin_stream_frames_per_s","value":...,"unit":"frames/s"}
 * Target: >= 1e6 frames/s per core (CPU time of the process). */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "gait/kin.h"
#include "kin_synth.h"
#include "testutil.h"

/* CPU time of the process: frames per second of one core, whatever else
 * runs on the machine. */
static int run(double rate, const char *name, size_t total, int per_analysis)
{
    kin_synth p;
    kin_synth_default(&p);
    p.rate_hz = rate;
    /* a whole number of strides, so that the sequence loops in phase */
    p.stride_s = 1.1;
    p.n_frames = (size_t)(1.1 * rate + 0.5) * 100;
    p.noise_m = 0.002;
    gait_kin_joints *j;
    if (gait_kin_joints_create(&j, p.n_frames, rate, NULL) != GAIT_OK)
        return 1;
    kin_synth_fill(&p, j);
    gait_kin_frame *fr = malloc(p.n_frames * sizeof *fr);
    if (!fr)
        return 1;
    for (size_t f = 0; f < p.n_frames; f++)
        gait_kin_joints_frame(j, f, &fr[f]);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.up_axis = 1;
    o.up_sign = 1;
    gait_kin_stream *s;
    gait_error e;
    if (gait_kin_stream_create(&s, &o, rate, 0.0, &e) != GAIT_OK) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    gait_kin_stream_set_strides_per_analysis(s, per_analysis, NULL);
    gait_stride *out = malloc(4 * sizeof *out);
    size_t n, strides = 0;
    double best = 0;
    for (int rep = 0; rep < 3; rep++) {
        gait_kin_stream_reset(s);
        double t0 = gait_test_cpu_s();
        for (size_t i = 0; i < total; i++) {
            gait_kin_frame *f = &fr[i % p.n_frames];
            f->time_s = (double)i / rate;
            if (gait_kin_stream_push(s, f, out, 4, &n, &e) != GAIT_OK) {
                fprintf(stderr, "push %zu: %s\n", i, e.msg);
                return 1;
            }
            strides += n;
        }
        double fps = (double)total / (gait_test_cpu_s() - t0);
        if (fps > best)
            best = fps;
    }
    printf("{\"name\":\"%s\",\"value\":%.0f,\"unit\":\"frames/s\"}\n", name, best);
    printf("{\"name\":\"%s_strides_per_run\",\"value\":%zu,\"unit\":\"strides\"}\n", name,
           strides / 3);
    free(out);
    free(fr);
    gait_kin_stream_free(s);
    gait_kin_joints_free(j);
    return 0;
}

int main(int argc, char **argv)
{
    /* optional argument: a fraction of the default frame counts (e.g. 0.02
     * under valgrind --tool=callgrind, to count instructions) */
    double scale = argc > 1 ? atof(argv[1]) : 1.0;
    if (!(scale > 0.0) || scale > 100.0)
        scale = 1.0;
    size_t n100 = (size_t)(1e6 * scale), n30 = (size_t)(5e5 * scale);
    /* default latency (one stride per side per analysis), then two */
    int rc = run(100.0, "kin_stream_frames_per_s", n100, 1);
    rc |= run(30.0, "kin_stream_frames_per_s_30hz", n30, 1);
    rc |= run(100.0, "kin_stream_frames_per_s_2strides", n100, 2);
    return rc;
}
