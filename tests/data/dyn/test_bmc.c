/* Inverse dynamics against ground truth: van den Bogert's simulated running
 * (BMClab/BMC all.kin, all.frc, all.mom; 10 kHz), whose true joint moments
 * are known. Hip, knee and ankle moments must be within 2 % RMS of the
 * peak true moment. Segment parameters from the data's README. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "gait/invdyn.h"
#include "gait/trial.h"
#include "testutil.h"

#define RATE 10000.0

/* The BMC files are plain whitespace-separated columns: a tiny parser. */
static double *read_cols(const char *rel, size_t ncol, size_t *nrow)
{
    char path[1024];
    if (!gait_test_data_path(path, sizeof path, rel))
        exit(GAIT_TEST_SKIP);
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(1);
    }
    size_t cap = 8192, n = 0;
    double *v = malloc(cap * ncol * sizeof *v);
    for (;;) {
        if (n == cap) {
            cap *= 2;
            v = realloc(v, cap * ncol * sizeof *v);
        }
        size_t k = 0;
        for (; k < ncol; k++)
            if (fscanf(f, "%lf", &v[n * ncol + k]) != 1)
                break;
        if (k == 0)
            break;
        if (k != ncol) {
            fprintf(stderr, "%s: row %zu has %zu columns\n", path, n + 1, k);
            exit(1);
        }
        n++;
    }
    fclose(f);
    *nrow = n;
    return v;
}

int main(void)
{
    gait_test_require_data();
    size_t nk, nf, nm;
    double *kin = read_cols("bmc/all.kin", 8, &nk);
    double *frc = read_cols("bmc/all.frc", 3, &nf);
    double *mom = read_cols("bmc/all.mom", 3, &nm);
    if (nk != nf || nk != nm || nk < 1000) {
        fprintf(stderr, "rows: kin %zu frc %zu mom %zu\n", nk, nf, nm);
        return 1;
    }
    size_t n = nk;
    gait_error err = { 0, "" };

    /* Segment parameters of the simulation (README of bmc/). */
    gait_dyn_body body = { 0 };
    body.mass = 70.0; /* not given; used only by the criteria */
    body.gravity = 9.81;
    body.n_links = 3;
    gait_dyn_segment thigh = { 6.85, 0.4323725, 0.0, 0.145361267 };
    gait_dyn_segment shank = { 2.86, 0.4334975, 0.0, 0.042996389 };
    gait_dyn_segment foot = { 1.00, 0.0, 0.0, 0.0200 }; /* COM at the ankle */
    for (int s = 0; s < 2; s++) {
        body.leg[s][0] = thigh;
        body.leg[s][1] = shank;
        body.leg[s][2] = foot;
    }

    gait_dyn_motion m;
    if (gait_dyn_motion_alloc(&m, n, RATE, 3, 0, 0, 0, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
    }
    m.legs = 2u; /* one leg: store it as the right */
    for (size_t f = 0; f < n; f++) {
        double *p = &m.leg_xy[((f * 2 + 1) * GAIT_DYN_LEG_POINTS) * 2];
        const double *k = &kin[f * 8];
        p[GAIT_DYN_PT_HIP * 2] = k[0];
        p[GAIT_DYN_PT_HIP * 2 + 1] = k[1];
        p[GAIT_DYN_PT_KNEE * 2] = k[2];
        p[GAIT_DYN_PT_KNEE * 2 + 1] = k[3];
        p[GAIT_DYN_PT_ANKLE * 2] = k[4];
        p[GAIT_DYN_PT_ANKLE * 2 + 1] = k[5];
        p[GAIT_DYN_PT_TOE * 2] = k[6];
        p[GAIT_DYN_PT_TOE * 2 + 1] = k[7];
    }
    /* The ground force as one plate: Fx, Fy and the COP on the ground (y = 0). */
    gait_trial *t = NULL;
    if (gait_trial_create(&t, n, 0, RATE, &err) || gait_trial_set_plates(t, 1, n, RATE, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
    }
    gait_force_sample *ps = gait_trial_plate(t, 0);
    for (size_t f = 0; f < n; f++) {
        ps[f].force[0] = frc[f * 3];
        ps[f].force[1] = frc[f * 3 + 1];
        ps[f].force[2] = 0.0;
        ps[f].cop[0] = frc[f * 3 + 2];
        ps[f].cop[1] = 0.0;
        ps[f].cop[2] = 0.0;
        ps[f].free_moment = 0.0;
    }

    int fail = 0;
    /* Exact simulated data: no filter (the contact impact would be smeared);
     * then a light filter as one would use on lab data, for the record. */
    const double cutoffs[2] = { 0.0, 50.0 };
    for (int c = 0; c < 2; c++) {
        gait_dyn_options o;
        gait_dyn_options_default(&o);
        o.kin_cutoff_hz = cutoffs[c];
        o.force_cutoff_hz = cutoffs[c];
        /* the simulated contact starts from 0 N: any force counts (the
         * default 20 N, meant for plate noise, would drop the first and
         * last milliseconds of stance, worth 5 N m at the hip) */
        o.contact_threshold_n = 1e-9;
        gait_dyn_result *r = NULL;
        if (gait_dyn_solve(&body, &m, t, NULL, &o, &r, &err)) {
            fprintf(stderr, "solve: %s\n", err.msg);
            return 1;
        }
        /* all.mom holds hip, knee, ankle as the moment on the distal
         * segment, counter-clockwise in (x forward, y up): our raw moment
         * (checked by the sign of the correlation, printed). The first and
         * last 10 frames use one-sided differences; they are excluded. */
        static const char *names[3] = { "hip", "knee", "ankle" };
        for (int j = 0; j < 3; j++) {
            double se = 0.0, peak = 0.0, sxy = 0, sxx = 0, syy = 0, sx = 0, sy = 0;
            size_t cnt = 0;
            for (size_t f = 10; f + 10 < n; f++) {
                double ref = mom[f * 3 + (size_t)j];
                double got = r->moment_raw[(f * 2 + 1) * GAIT_DYN_MAX_JOINTS + (size_t)j];
                se += (got - ref) * (got - ref);
                if (fabs(ref) > peak)
                    peak = fabs(ref);
                sx += got;
                sy += ref;
                sxx += got * got;
                syy += ref * ref;
                sxy += got * ref;
                cnt++;
            }
            double rms = sqrt(se / (double)cnt);
            double k = (double)cnt;
            double corr = (sxy - sx * sy / k) /
                          sqrt((sxx - sx * sx / k) * (syy - sy * sy / k));
            double pct = 100.0 * rms / peak;
            printf("bmc cutoff %4.0f Hz  %-5s  peak %7.2f N m  RMS error %7.3f N m = %6.3f %% of peak"
                   "  r = %.5f\n", cutoffs[c], names[j], peak, rms, pct, corr);
            if (c == 0 && !(pct < 2.0)) {
                fprintf(stderr, "FAIL: %s RMS %.3f %% of peak (limit 2 %%)\n", names[j], pct);
                fail = 1;
            }
        }
        gait_dyn_result_free(r);
    }
    gait_trial_free(t);
    gait_dyn_motion_release(&m);
    free(kin);
    free(frc);
    free(mom);
    return fail;
}
