/* Benchmark of fit: one stride fitted (CPU ms, median of repeats) on the
 * synthetic normal stride of tests/unit/fit, with the default options
 * (two interior keyframes) and with one ballistic arc per step; also the
 * simulated steps per fit and the CPU time per simulated step; newwalk.c3d's
 * strides, fitted at the fine control rate; a walk of four strides fitted
 * together. Target: a stride in < 500 ms.
 * One JSON object per line. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fit_synth.h"
#include "gait/fit.h"
#include "gait/io.h"
#include "gait/kin.h"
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

/* newwalk.c3d (GAIT_DATA; skipped without): every stride diverges at the
 * MPC's 50 Hz and is fitted at the fine control rate (250 Hz): the slowest
 * of its strides, against the same 500 ms. */
static int fine_control(void)
{
    const char *root = getenv("GAIT_DATA");
    if (!root || !*root)
        return 0;
    char path[4096];
    gait_test_data_path(path, sizeof path, "c3d/newwalk.c3d");
    gait_trial *t = NULL;
    gait_kin_result *kr = NULL;
    gait_fit *f = NULL;
    gait_error e;
    int rc = 1;
    if (gait_trial_read(path, &t, &e) || gait_kin_analyse_trial(t, NULL, &kr, &e) ||
        gait_fit_setup(&f, NULL, &e)) {
        fprintf(stderr, "bench fit: newwalk.c3d: %s\n", e.msg);
        goto out;
    }
    double worst = 0;
    size_t n = gait_kin_result_n_strides(kr), fine = 0;
    for (size_t k = 0; k < n; k++) {
        gait_fit_result r;
        if (gait_fit_update(f, gait_kin_result_stride(kr, k), &e))
            continue;
        double t0 = 1e3 * gait_test_thread_cpu_s();
        if (gait_fit_solve(f, &r, &e))
            continue;
        double ms = 1e3 * gait_test_thread_cpu_s() - t0;
        if (ms > worst)
            worst = ms;
        fine += (r.flags & GAIT_FIT_FLAG_FINE_CONTROL) != 0;
    }
    printf("{\"name\": \"fit_stride_fine_control_max_ms\", \"value\": %.1f, \"unit\": \"ms\"}\n", worst);
    printf("{\"name\": \"fit_strides_fine_control\", \"value\": %zu, \"unit\": \"strides of %zu\"}\n", fine, n);
    rc = 0;
out:
    gait_fit_cleanup(f);
    gait_kin_result_free(kr);
    gait_trial_free(t);
    return rc;
}

/* A walk of four strides (four copies of the synthetic stride) fitted
 * together: the whole solve (the strides' own fits and the joint one), CPU
 * ms, and per stride. */
static int walk(void)
{
    static gait_stride s[4];
    gait_fit_walk *w = NULL;
    gait_error e;
    if (gait_fit_walk_setup(&w, NULL, &e)) {
        fprintf(stderr, "bench fit: %s\n", e.msg);
        return 1;
    }
    for (int k = 0; k < 4; k++) {
        fit_synth_stride(&s[k]);
        if (gait_fit_walk_add(w, &s[k], &e)) {
            fprintf(stderr, "bench fit: %s\n", e.msg);
            gait_fit_walk_cleanup(w);
            return 1;
        }
    }
    static gait_fit_walk_result r;
    double t0 = 1e3 * gait_test_thread_cpu_s();
    int rc = gait_fit_walk_solve(w, &r, &e);
    double ms = 1e3 * gait_test_thread_cpu_s() - t0;
    gait_fit_walk_cleanup(w);
    if (rc) {
        fprintf(stderr, "bench fit: %s\n", e.msg);
        return 1;
    }
    printf("{\"name\": \"fit_walk_4_strides_ms\", \"value\": %.1f, \"unit\": \"ms\"}\n", ms);
    printf("{\"name\": \"fit_walk_ms_per_stride\", \"value\": %.1f, \"unit\": \"ms\"}\n", ms / 4);
    printf("{\"name\": \"fit_walk_joint_sims\", \"value\": %zu, \"unit\": \"simulated steps\"}\n", r.n_sims);
    return 0;
}

int main(void)
{
    int rc = run("keyframes", 2);
    rc |= run("ballistic", 0);
    rc |= fine_control();
    rc |= walk();
    return rc;
}
