/* The fit's parameters and their sigmas against walkers whose body is
 * known: a population from `gait synth` (an independent path to the
 * strides: the simulator's own reference through five template poses,
 * double support with the impact of the leading foot, its MPC at 100 Hz
 * with the torque limits, C3D files read back through the kinematics),
 * its thigh, shank and foot masses drawn off the de Leva table as the
 * fit's priors assume (--mass-spread 0.2: log scales of sd 0.2, the foot's
 * 0.3; the truth in synth.csv). Each stride is fitted on its own
 * (gait_fit, the body mass given) and each walker's strides as one walk
 * (gait_fit_walk).
 *
 * What it shows (printed): the sigmas, with the residuals' serial
 * correlation (tau, gait/fit.h) and the priors' precision unscaled, come
 * within 1.5-3 of the errors (seed 11, 8 walkers, 24 strides: rms z 2.83
 * thigh, 2.33 shank, 1.60 foot; before tau and the posterior form 4.7,
 * 3.8, 1.0 with the table's masses); what is left is the forward model's
 * bias, alike on a walker's strides (walks: rms z higher). And the fitted
 * scales do not follow the true ones: their correlation over the strides
 * is about 0 (-0.01, 0.09, -0.30 here; over 24 walkers -0.05, -0.19,
 * 0.03): kinematics through this forward model do not tell a walker's
 * mass distribution. Fitting with the synthesiser's own controller (100
 * Hz, horizon 20, the torque limits) made it worse (thigh rms z 19): not
 * the controller's settings. Asserted: every stride and walk converges,
 * and the strides' rms z stays below 4 (a regression bound, not a target).
 * Not a timed test. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gait/fit.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "testutil.h"

#define N_WALKERS 8
#define N_MASS 3 /* thigh, shank, foot */

typedef struct tally {
    double z2[N_MASS], err[N_MASS], sig[N_MASS];
    double sx[N_MASS], sy[N_MASS], sxx[N_MASS], syy[N_MASS], sxy[N_MASS]; /* truth x, fit y */
    size_t n[N_MASS];
} tally;

static void add(tally *t, const double *theta, const double *sigma, const double *truth)
{
    for (int i = 0; i < N_MASS; i++)
        if (isfinite(theta[i]) && sigma[i] > 0 && isfinite(sigma[i])) {
            double e = theta[i] - truth[i], z = e / sigma[i];
            t->z2[i] += z * z;
            t->err[i] += fabs(e);
            t->sig[i] += sigma[i];
            t->sx[i] += truth[i];
            t->sy[i] += theta[i];
            t->sxx[i] += truth[i] * truth[i];
            t->syy[i] += theta[i] * theta[i];
            t->sxy[i] += truth[i] * theta[i];
            t->n[i]++;
        }
}

static double corr(const tally *t, int i)
{
    double n = (double)t->n[i];
    double cxy = t->sxy[i] - t->sx[i] * t->sy[i] / n, cxx = t->sxx[i] - t->sx[i] * t->sx[i] / n,
           cyy = t->syy[i] - t->sy[i] * t->sy[i] / n;
    return n > 2 && cxx > 0 && cyy > 0 ? cxy / sqrt(cxx * cyy) : NAN;
}

static double rms_z(const tally *t, int i) { return t->n[i] ? sqrt(t->z2[i] / (double)t->n[i]) : NAN; }

static void print(const char *what, const tally *t)
{
    static const char *nm[N_MASS] = { "thigh", "shank", "foot" };
    for (int i = 0; i < N_MASS; i++)
        printf("%-7s %-5s: n %2zu  mean |error| %.3f  mean sigma %.3f  rms z %.2f  corr(truth, fit) %+.2f\n",
               what, nm[i], t->n[i], t->n[i] ? t->err[i] / (double)t->n[i] : NAN,
               t->n[i] ? t->sig[i] / (double)t->n[i] : NAN, rms_z(t, i), corr(t, i));
}

int main(void)
{
    char dir[] = "/tmp/gait_fitcalXXXXXX", args[8192], out[8192], path[4200];
    if (!mkdtemp(dir))
        return 1;
    snprintf(args, sizeof args, "synth --subjects %d --strides 3 --out '%s' --seed 11 --mass-spread 0.2", N_WALKERS,
             dir);
    GAIT_CHECK(gait_test_run_gait(args, out, sizeof out) == 0, "synth run");
    /* the walkers' body masses and true log mass scales from synth.csv
     * (columns mass_kg, thigh_mass_log, shank_mass_log, foot_mass_log) */
    double mass[N_WALKERS], truth[N_WALKERS][N_MASS];
    for (int w = 0; w < N_WALKERS; w++)
        mass[w] = truth[w][0] = truth[w][1] = truth[w][2] = NAN;
    snprintf(path, sizeof path, "%s/synth.csv", dir);
    FILE *csv = fopen(path, "r");
    char line[1024];
    for (int k = 0; csv && fgets(line, sizeof line, csv); k++) {
        int subject;
        char file[64], side[16];
        double leg, kg, T, amp, asym, ml[N_MASS];
        if (k > 0 &&
            sscanf(line, "%d,%63[^,],%lf,%lf,%lf,%lf,%15[^,],%lf,%lf,%lf,%lf", &subject, file, &leg, &kg, &T, &amp,
                   side, &asym, &ml[0], &ml[1], &ml[2]) == 11 &&
            subject >= 0 && subject < N_WALKERS) {
            mass[subject] = kg;
            memcpy(truth[subject], ml, sizeof ml);
        }
    }
    if (csv)
        fclose(csv);
    gait_fit *fit = NULL;
    gait_fit_walk *walk = NULL;
    gait_error e;
    gait_fit_options o;
    gait_fit_options_default(&o);
    int rc = gait_fit_setup(&fit, &o, &e);
    GAIT_CHECK(rc == GAIT_OK, "fit setup: %s", e.msg);
    if (!rc)
        rc = gait_fit_walk_setup(&walk, &o, &e);
    GAIT_CHECK(rc == GAIT_OK, "walk setup: %s", e.msg);
    static tally strides, walks;
    static gait_fit_walk_result wr;
    for (int w = 0; !rc && w < N_WALKERS; w++) {
        snprintf(path, sizeof path, "%s/synth_%03d.c3d", dir, w);
        gait_trial *t = NULL;
        gait_kin_result *kr = NULL;
        GAIT_CHECK(isfinite(mass[w]) && isfinite(truth[w][0]), "walker %d: no mass in synth.csv", w);
        if (gait_trial_read(path, &t, &e) || gait_kin_analyse_trial(t, NULL, &kr, &e)) {
            GAIT_CHECK(0, "%s: %s", path, e.msg);
            gait_trial_free(t);
            continue;
        }
        gait_fit_body body;
        gait_fit_body_default(&body);
        body.mass_kg = mass[w];
        GAIT_CHECK(gait_fit_set_body(fit, &body, &e) == GAIT_OK && gait_fit_walk_set_body(walk, &body, &e) == GAIT_OK,
                   "walker %d: body: %s", w, e.msg);
        gait_fit_walk_reset(walk);
        size_t ns = gait_kin_result_n_strides(kr), added = 0;
        for (size_t k = 0; k < ns; k++) {
            const gait_stride *st = gait_kin_result_stride(kr, k);
            gait_fit_result r;
            if (gait_fit_update(fit, st, &e) != GAIT_OK)
                continue; /* a stride the fit cannot use (an end of the walk) */
            GAIT_CHECK(gait_fit_solve(fit, &r, &e) == GAIT_OK, "walker %d stride %zu: %s", w, k, e.msg);
            GAIT_CHECK(r.status == GAIT_FIT_CONVERGED || r.status == GAIT_FIT_MAX_ITER, "walker %d stride %zu: %s",
                       w, k, gait_fit_status_name(r.status));
            printf("walker %d (%.1f kg; %+.3f %+.3f %+.3f) stride %zu: %.2f deg, tau %.1f; thigh %+.3f+-%.3f "
                   "shank %+.3f+-%.3f foot %+.3f+-%.3f\n",
                   w, mass[w], truth[w][0], truth[w][1], truth[w][2], k, r.rms_angle_deg, r.tau, r.theta[0],
                   r.sigma[0], r.theta[1], r.sigma[1], r.theta[2], r.sigma[2]);
            GAIT_CHECK(r.tau >= 1 && isfinite(r.tau), "walker %d stride %zu: tau %g", w, k, r.tau);
            add(&strides, r.theta, r.sigma, truth[w]);
            if (added < GAIT_FIT_WALK_MAX && gait_fit_walk_add(walk, st, NULL) == GAIT_OK)
                added++;
        }
        if (added >= 2) {
            GAIT_CHECK(gait_fit_walk_solve(walk, &wr, &e) == GAIT_OK, "walker %d walk: %s", w, e.msg);
            GAIT_CHECK(wr.status == GAIT_FIT_CONVERGED || wr.status == GAIT_FIT_MAX_ITER, "walker %d walk: %s", w,
                       gait_fit_status_name(wr.status));
            printf("walker %d walk of %zu: thigh %+.3f+-%.3f shank %+.3f+-%.3f foot %+.3f+-%.3f\n", w, added,
                   wr.theta[0], wr.sigma[0], wr.theta[1], wr.sigma[1], wr.theta[2], wr.sigma[2]);
            add(&walks, wr.theta, wr.sigma, truth[w]);
        }
        gait_kin_result_free(kr);
        gait_trial_free(t);
        remove(path);
    }
    gait_fit_cleanup(fit);
    gait_fit_walk_cleanup(walk);
    snprintf(path, sizeof path, "%s/synth.csv", dir);
    remove(path);
    rmdir(dir);
    print("strides", &strides);
    print("walks", &walks);
    GAIT_CHECK(strides.n[0] >= 2 * N_WALKERS, "only %zu strides fitted", strides.n[0]);
    GAIT_CHECK(walks.n[0] >= N_WALKERS / 2, "only %zu walks fitted", walks.n[0]);
    for (int i = 0; i < N_MASS; i++)
        GAIT_CHECK(rms_z(&strides, i) < 4.0, "mass scale %d: rms z %.2f over the strides", i, rms_z(&strides, i));
    return gait_test_report();
}
