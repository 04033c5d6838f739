/* Benchmark of fit: one stride fitted (CPU ms, median of repeats) on the
 * synthetic normal stride of tests/unit/fit, with the default options
 * (two interior keyframes) and with one ballistic arc per step; also the
 * simulated steps per fit and the CPU time per simulated step. Target: a
 * stride in < 500 ms. One JSON object per line. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fit_synth.h"
#include "gait/fit.h"
#include "testutil.h"

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static int run(const char *tag, int keyframes)
{
    static gait_stride s;
    fit_synth_stride(&s);
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.mid_keyframe = keyframes;
    gait_fit *f = NULL;
    gait_error e;
    if (gait_fit_setup(&f, &o, &e) || gait_fit_update(f, &s, &e)) {
        fprintf(stderr, "bench fit: %s\n", e.msg);
        gait_fit_cleanup(f);
        return 1;
    }
    enum { NR = 5 };
    double ms[NR], sims = 0, rms = 0;
    for (int i = 0; i < NR; i++) {
        gait_fit_result r;
        double t0 = (1e3 * gait_test_thread_cpu_s());
        if (gait_fit_solve(f, &r, &e)) {
            fprintf(stderr, "bench fit: %s\n", e.msg);
            gait_fit_cleanup(f);
            return 1;
        }
        ms[i] = (1e3 * gait_test_thread_cpu_s()) - t0;
        sims = (double)r.n_sims;
        rms = r.rms_angle_deg;
    }
    qsort(ms, NR, sizeof ms[0], cmpd);
    printf("{\"name\": \"fit_stride_%s_ms\", \"value\": %.1f, \"unit\": \"ms\"}\n", tag, ms[NR / 2]);
    printf("{\"name\": \"fit_stride_%s_sims\", \"value\": %.0f, \"unit\": \"simulated steps\"}\n", tag, sims);
    printf("{\"name\": \"fit_sim_step_%s_ms\", \"value\": %.2f, \"unit\": \"ms\"}\n", tag, ms[NR / 2] / sims);
    printf("{\"name\": \"fit_stride_%s_rms_angle\", \"value\": %.2f, \"unit\": \"deg\"}\n", tag, rms);
    gait_fit_cleanup(f);
    return 0;
}

int main(void)
{
    int rc = run("keyframes", 2);
    rc |= run("ballistic", 0);
    return rc;
}
