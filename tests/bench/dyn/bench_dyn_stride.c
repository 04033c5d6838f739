/* Inverse dynamics of one stride on its own (gait_dyn_stride_work, with the
 * ground reaction estimated: what the signature's energy group costs per
 * stride), on strides of a synthetic walker of 14 canonical joints from
 * the streaming pipeline at 100 Hz and 30 Hz; prints JSON lines
 *   {"name":"dyn_stride_energy_us","value":...,"unit":"us/stride"}
 * No target of its own: it joins the stride's budget (a stride fit in
 * < 0.5 s). */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "gait/invdyn.h"
#include "gait/kin.h"
#include "kin_synth.h"
#include "testutil.h"

static int run(double rate, const char *name)
{
    kin_synth p;
    kin_synth_default(&p);
    p.rate_hz = rate;
    p.stride_s = 1.1;
    p.n_frames = (size_t)(1.1 * rate + 0.5) * 12;
    p.noise_m = 0.002;
    gait_kin_joints *j;
    gait_error e;
    if (gait_kin_joints_create(&j, p.n_frames, rate, NULL) != GAIT_OK)
        return 1;
    kin_synth_fill(&p, j);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.up_axis = 1;
    o.up_sign = 1;
    gait_kin_stream *s;
    if (gait_kin_stream_create(&s, &o, rate, 0.0, &e) != GAIT_OK) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    enum { CAP = 64 };
    gait_stride *st = malloc(CAP * sizeof *st);
    size_t ns = 0, n;
    for (size_t f = 0; f < p.n_frames && st; f++) {
        gait_kin_frame fr;
        gait_kin_joints_frame(j, f, &fr);
        if (gait_kin_stream_push(s, &fr, st + ns, CAP - ns < 4 ? CAP - ns : 4, &n, &e))
            break;
        ns += n;
        if (ns + 4 > CAP)
            break;
    }
    gait_dyn_stride_work *w = NULL;
    if (!st || ns == 0 || gait_dyn_stride_work_setup(&w, &e)) {
        fprintf(stderr, "%s: %zu strides: %s\n", name, ns, e.msg);
        return 1;
    }
    double best = 1e30;
    size_t ok = 0;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = gait_test_cpu_s();
        size_t k = 0;
        for (int it = 0; it < 20; it++)
            for (size_t i = 0; i < ns; i++) {
                double ev[GAIT_DYN_N_SIG_ENERGY];
                if (gait_dyn_stride_energy(w, &st[i], 1.75, ev, NULL, &e) == 0)
                    k++;
            }
        double us = 1e6 * (gait_test_cpu_s() - t0) / (20.0 * (double)ns);
        if (us < best)
            best = us;
        ok = k / 20;
    }
    printf("{\"name\":\"%s\",\"value\":%.2f,\"unit\":\"us/stride\"}\n", name, best);
    printf("{\"name\":\"%s_strides_solved\",\"value\":%zu,\"unit\":\"strides of %zu\"}\n", name,
           ok, ns);
    gait_dyn_stride_work_cleanup(w);
    free(st);
    gait_kin_stream_free(s);
    gait_kin_joints_free(j);
    return ok ? 0 : 1;
}

int main(void)
{
    int rc = run(100.0, "dyn_stride_energy_us");
    rc |= run(30.0, "dyn_stride_energy_us_30hz");
    return rc;
}
