/* gait synth: a synthetic population of walkers from the MPC gait
 * simulator, written as C3D trials of canonical joint markers.
 *
 *   gait synth --subjects N --strides K --out DIR [--seed S]
 *              [--asymmetry left|right:AMOUNT] [--mass-spread SD]
 *
 * Per subject: leg length, thigh/shank proportion, foot length, mass, step
 * time (speed), the amplitude of a normal step's angles and a posture of
 * its own (style) drawn at random. Each stride is two steps (left stance,
 * right stance), each a single-support phase tracking a piecewise
 * ballistic path through five keyframes of a normal step (with step-to-
 * step variability: step time CV 2 %, angles about 1 deg) on the 7-link
 * model, then a double-support transition (0.1 s) blending to the next
 * step's start pose with the legs' roles exchanged; at the exchange the
 * pin moves to the leading foot through a plastic impact of its contact
 * point (gait_model_impact), so velocities carry over from step to step.
 * A draw whose walk diverges is drawn again (synth.csv: draws). The
 * asymmetry shrinks the angle excursions of the named leg by AMOUNT
 * (0..0.5) and lengthens the steps on which it swings by the same fraction.
 * The mass spread scales each walker's thigh, shank and foot masses off the
 * de Leva table (log scales uniform with sd SD, the foot's 1.5 SD: walkers
 * drawn from the fit's priors, whose masses the fit should find; synth.csv
 * gives them); without it every segment has the table's mass.
 * Output: DIR/synth_NNN.c3d (points pelvis, neck, hip_l, knee_l, ...,
 * in the lab frame: x forward, y up, z to the right; 100 Hz; heel-strike
 * and toe-off events) and DIR/synth.csv (one line per subject).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "commands.h"
#include "ddsclient.h"
#include "gait/c3d.h"
#include "gait/error.h"
#include "gait/model.h"
#include "gait/sim.h"
#include "gait/trial.h"

static const char *labels[14] = { "pelvis", "neck", "hip_l", "knee_l", "ankle_l", "heel_l", "toe_l",
                                  "shoulder_l", "hip_r", "knee_r", "ankle_r", "heel_r", "toe_r",
                                  "shoulder_r" };

/* A normal step (angles in rad, gait/model.h conventions: z = [phi,
 * alpha1, alpha2, beta1, beta2, gamma1, gamma2], leg 1 stance) at 0, 1/4,
 * 1/2, 3/4 and the whole of single support: from just after the opposite
 * toe-off to the opposite heel strike. The paper's single ballistic arc
 * between the first and the last pose swings the knee backwards (about 60
 * deg of hyperextension at mid-swing); the intermediate poses carry the
 * swing knee's flexion of normal walking (Winter 2009, table A.1: about 60
 * deg early in swing, 45 at mid-swing, 20 late, knee flexion = alpha2 -
 * beta2), the swing foot at a near-neutral ankle (gamma2 - beta2 about
 * 0.1), the stance leg and trunk in between its end poses (inverted
 * pendulum), the stance heel rising at the end. */
#define N_KEY 5
static const double ZK[N_KEY][7] = {
    { -0.05, 0.30, -0.25, 0.18, -0.85, 0.0, -0.6 },
    { -0.05, 0.155, 0.05, 0.0475, -0.95, 0.0, -0.85 },
    { -0.05, 0.01, 0.25, -0.085, -0.50, 0.0, -0.40 },
    { -0.05, -0.135, 0.36, -0.2175, -0.02, 0.05, 0.08 },
    { -0.05, -0.28, 0.38, -0.35, 0.22, 0.15, 0.2 },
};
static const double KEY_AT[N_KEY] = { 0, 0.25, 0.5, 0.75, 1 };
/* step-to-step variability, standard deviations (uniform draws) */
#define STEP_CV 0.02
#define ANGLE_SD 0.02 /* rad, about 1.1 deg */
#define STYLE_SD 0.045 /* rad, about 2.5 deg: between walkers */
#define SQRT3 1.7320508075688772

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait synth --subjects N --strides K --out DIR [--seed S]\n"
            "                  [--asymmetry left|right:AMOUNT] [--mass-spread SD]\n"
            "\n"
            "Simulates N walkers (random size, proportions, mass, speed and style) for K strides\n"
            "each with the MPC-driven 7-link model and writes DIR/synth_NNN.c3d (canonical\n"
            "joint markers, 100 Hz, gait events) and DIR/synth.csv (the drawn parameters).\n"
            "  --asymmetry SIDE:A  excursions of that leg shrunk by A (0..0.5), its swing\n"
            "                      steps A longer\n"
            "  --mass-spread SD    thigh, shank and foot masses off the de Leva table: log\n"
            "                      scales uniform with sd SD (0..0.3; the foot's 1.5 SD),\n"
            "                      in synth.csv (default 0: the table's)\n"
            "exit codes: 0 ok, 1 failed, 2 usage\n");
}

static double urand(unsigned long long *s, double lo, double hi)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    unsigned long long v = *s * 2685821657736338717ull;
    return lo + (hi - lo) * (double)(v >> 11) / 9007199254740992.0;
}

/* Pose of a step for a walker: template angles scaled by the style
 * amplitude, the asymmetric leg (1 stance / 2 swing) shrunk. */
static void make_pose(const double *tmpl, double amp, double shrink1, double shrink2, double *z)
{
    z[0] = tmpl[0];
    for (int i = 1; i < 7; i++) {
        double s = (i % 2 == 1) ? shrink1 : shrink2; /* odd: leg 1 */
        z[i] = tmpl[i] * amp * (1.0 - s);
    }
}

/* The keyframes of one step (poses zk at times tk over single support of
 * Ts seconds) for a walker of style amplitude amp, leg 1 / leg 2 shrunk by
 * sh1 / sh2, nominal step time T. Stride-to-stride variability of real
 * walking (step time CV about 2 %, joint angles about 1-2 deg, Winter
 * 2009): without it every stride of a walker is the same and a metric
 * learned on the gallery has no within-subject scatter to learn from. */
static void draw_step(unsigned long long *seed, double amp, const double style[7], double sh1,
                      double sh2, double T, double zk[N_KEY][7], double tk[N_KEY], double *Ts)
{
    *Ts = T * (1.0 + sh2) * (1.0 + urand(seed, -STEP_CV, STEP_CV) * SQRT3);
    for (int k = 0; k < N_KEY; k++) {
        make_pose(ZK[k], amp, sh1, sh2, zk[k]);
        for (int i = 0; i < 7; i++)
            zk[k][i] += style[i];
        for (int i = 1; k > 0 && i < 7; i++)
            zk[k][i] += urand(seed, -ANGLE_SD, ANGLE_SD) * SQRT3;
        tk[k] = KEY_AT[k] * *Ts;
    }
}

/* The pin moves to the leading foot at the end of double support. The
 * pinned model let that foot's contact point move; its velocity is made
 * zero by a plastic impact of that point on the floating model (momentum
 * conserved, gait_model_impact), in the current leg labels. */
static int pin_switch(const gait_model *mp, gait_model_data *dp, const gait_model *mf,
                      gait_model_data *df, const double *z, double *zd, gait_error *err)
{
    const gait_model_spec *sp = gait_model_get_spec(mp);
    size_t nq = gait_model_nq(mp);
    double pts[GAIT_PT_COUNT][2], J[2 * GAIT_MODEL_MAX_NQ];
    int rc = gait_model_points(mp, dp, z, pts, err);
    if (!rc)
        rc = gait_model_point_jacobian(mp, dp, z, GAIT_SEG_TRUNK, pts[GAIT_PT_HIP], J, err);
    if (rc)
        return rc;
    double zf[GAIT_MODEL_MAX_NQ], zdf[GAIT_MODEL_MAX_NQ], zdp[GAIT_MODEL_MAX_NQ];
    memcpy(zf, z, nq * sizeof *zf);
    memcpy(zdf, zd, nq * sizeof *zdf);
    zf[nq] = pts[GAIT_PT_HIP][0];
    zf[nq + 1] = pts[GAIT_PT_HIP][1];
    zdf[nq] = zdf[nq + 1] = 0;
    for (size_t k = 0; k < nq; k++) {
        zdf[nq] += J[k] * zd[k];
        zdf[nq + 1] += J[nq + k] * zd[k];
    }
    const gait_segment_params *f2 = &sp->seg[GAIT_SEG_FOOT2];
    double local[2] = { f2->heel[0] + sp->contact_fraction * f2->length, f2->heel[1] }, c[2];
    int seg = GAIT_SEG_FOOT2;
    rc = gait_model_segment_point(mf, df, zf, seg, local, c, err);
    if (!rc)
        rc = gait_model_impact(mf, df, zf, zdf, &seg, (const double(*)[2])c, 1, zdp, NULL, err);
    if (!rc)
        memcpy(zd, zdp, nq * sizeof *zd);
    return rc;
}

/* A draw whose walk the model cannot carry through (the simulation of a
 * step diverges: a step time too short for the leg, say) is discarded and
 * the subject drawn again: the population is that of walkers the model can
 * simulate, and synth.csv says how many draws each took. */
#define SYNTH_REDRAW 1
#define SYNTH_MAX_DRAWS 16

/* 0, SYNTH_REDRAW, or a negative GAIT_E* code */
static int simulate_subject(int idx, int draw, const char *dir, unsigned long long *seed,
                            int strides, gait_side asym_side, double asym, double mass_spread,
                            FILE *csv, gait_error *err)
{
    double leg = urand(seed, 0.78, 1.0), mass = urand(seed, 50, 95);
    double T = urand(seed, 0.34, 0.46), amp = urand(seed, 0.85, 1.12), Tds = 0.1;
    gait_sim_body b;
    memset(&b, 0, sizeof b);
    b.mass_kg = mass;
    /* people differ in proportions (thigh share of the leg 0.47-0.51,
     * foot length +-8 %: de Leva 1996's spread) and in style (a posture of
     * their own: every keyframe angle offset by about 2.5 deg), not only
     * in size and speed */
    double thigh_frac = urand(seed, 0.47, 0.51), foot_scale = urand(seed, 0.92, 1.08);
    double style[7] = { 0 };
    for (int i = 0; i < 7; i++)
        style[i] = urand(seed, -STYLE_SD, STYLE_SD) * SQRT3;
    b.thigh_m = thigh_frac * leg;
    b.shank_m = (1.0 - thigh_frac) * leg;
    b.foot_m = foot_scale * 0.152 * leg / 0.491;
    b.ankle_in_foot[0] = 0.25 * b.foot_m;
    b.ankle_in_foot[1] = 0.039 * leg / 0.491;
    b.trunk_m = 0.5;
    /* mass distribution (--mass-spread): the thigh, shank and foot log
     * mass scales against the table, uniform with sd mass_spread (the
     * foot's 1.5 x, as the fit's priors, gait/fit.h), both legs alike, the
     * trunk the rest; drawn only with a spread, so that without one a seed
     * gives the walkers it always gave */
    double mlog[3] = { 0, 0, 0 };
    for (int l = 0; mass_spread > 0 && l < 3; l++)
        mlog[l] = urand(seed, -1, 1) * SQRT3 * mass_spread * (l == 2 ? 1.5 : 1.0);
    gait_model *m = NULL;
    int rc = gait_sim_model_create(&m, 7, &b, 0.75, 1, err);
    if (rc)
        return rc;
    if (mass_spread > 0) {
        gait_model_spec ms = *gait_model_get_spec(m);
        double legs = 0;
        for (int l = 0; l < 3; l++)
            for (int sd2 = 0; sd2 < 2; sd2++) {
                gait_segment_params *sg = &ms.seg[GAIT_SEG_THIGH1 + 2 * l + sd2];
                sg->mass *= exp(mlog[l]);
                sg->inertia *= exp(mlog[l]);
                legs += sg->mass;
            }
        double trunk = mass - legs;
        ms.seg[GAIT_SEG_TRUNK].inertia *= trunk / ms.seg[GAIT_SEG_TRUNK].mass;
        ms.seg[GAIT_SEG_TRUNK].mass = trunk;
        gait_model *m2 = NULL;
        rc = gait_model_create(&ms, &m2, err);
        gait_sim_model_free(m);
        if (rc)
            return rc;
        m = m2;
    }
    gait_sim_options o;
    gait_sim_options_default(&o, m);
    o.max_duration_s = 2.0;
    gait_sim *sim = NULL;
    rc = gait_sim_setup(&sim, m, &o, err);
    /* the floating twin of the pinned model, for the pin switch */
    gait_model *mf = NULL;
    gait_model_data *dp = NULL, *df = NULL;
    if (!rc) {
        gait_model_spec fs = *gait_model_get_spec(m);
        fs.contact = GAIT_CONTACT_FLOATING;
        fs.contact_torque_input = 0;
        rc = gait_model_create(&fs, &mf, err);
    }
    if (!rc)
        rc = gait_model_data_create(m, &dp, err);
    if (!rc)
        rc = gait_model_data_create(mf, &df, err);
    size_t nsteps = 2 * (size_t)strides, cap = nsteps * 80 + 10, nf = 0;
    double *xyz = NULL;
    gait_trial *t = NULL;
    double *frames = calloc(cap * 14 * 3, sizeof *frames);
    if (!rc && !frames)
        rc = gait_error_set(err, GAIT_ENOMEM, "synth: out of memory");
    double z[7], zd[7], origin[2] = { 0, 0 }, ground_y = 0;
    int have_state = 0;
    gait_event evs[256];
    size_t nev = 0;
    size_t diverged = 0;
    for (size_t s = 0; s < nsteps && !rc; s++) {
        gait_side stance = s % 2 == 0 ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT;
        gait_side swing = stance == GAIT_SIDE_LEFT ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        double sh1 = stance == asym_side ? asym : 0, sh2 = swing == asym_side ? asym : 0;
        double Ts, zk[N_KEY][7], tk[N_KEY], zn[7], znd[7] = { 0 };
        draw_step(seed, amp, style, sh1, sh2, T, zk, tk, &Ts);
        double *z0 = zk[0];
        /* double support ends in the next step's start pose (legs
         * exchanged, in this step's labels); its velocities are the
         * simulation's own through the pin switch, not the reference's */
        make_pose(ZK[0], amp, sh2, sh1, zn);
        for (int i = 0; i < 7; i++)
            zn[i] += style[i];
        gait_sim_swap_legs(m, zn);
        if (have_state)
            memcpy(z0, z, sizeof z);
        gait_sim_reference *ref = NULL;
        gait_ballistic_status bs;
        rc = gait_sim_reference_keyframes(&ref, m, GAIT_SIM_FEET_FOLLOW, &zk[0][0], tk, N_KEY,
                                          &bs, err);
        if (!rc && !ref)
            rc = gait_error_set(err, GAIT_ESINGULAR, "synth: resonant step time %g s", Ts);
        if (!rc)
            rc = gait_sim_reference_set_blend(ref, Tds, zn, znd, err);
        gait_sim_stats st;
        if (!rc)
            rc = gait_sim_run(sim, ref, Ts + Tds, z0, have_state ? zd : NULL, origin, &st, err);
        gait_sim_reference_free(ref);
        if (rc)
            break;
        if (st.status == GAIT_SIM_DIVERGED) {
            diverged++;
            break;
        }
        size_t n = gait_sim_n_samples(sim);
        if (s == 0)
            ground_y = gait_sim_sample_at(sim, 0)->pts[GAIT_SIM_PT_ANKLE1][1];
        /* frames (the last sample is the next step's first) */
        for (size_t k = 0; k + 1 < n && nf < cap; k++, nf++) {
            const gait_sim_sample *sp = gait_sim_sample_at(sim, k);
            double *fr = frames + nf * 14 * 3;
            static const int leg_pts[5][2] = { { 2, -1 }, { GAIT_SIM_PT_KNEE1, 3 }, { GAIT_SIM_PT_ANKLE1, 4 },
                                               { GAIT_SIM_PT_HEEL1, 5 }, { GAIT_SIM_PT_TOE1, 6 } };
            for (int side = 0; side < 2; side++) {
                gait_side sd = side == 0 ? stance : swing; /* leg 1 = stance */
                int base = sd == GAIT_SIDE_LEFT ? 0 : 6;
                double zl = sd == GAIT_SIDE_LEFT ? -0.09 : 0.09;
                for (int q = 0; q < 5; q++) {
                    const double *p = q == 0 ? sp->pts[GAIT_SIM_PT_HIP] : sp->pts[leg_pts[q][0] + side];
                    int j = base + (q == 0 ? 2 : leg_pts[q][1]);
                    fr[j * 3] = p[0];
                    fr[j * 3 + 1] = p[1];
                    fr[j * 3 + 2] = zl;
                }
            }
            fr[0] = sp->pts[GAIT_SIM_PT_HIP][0];
            fr[1] = sp->pts[GAIT_SIM_PT_HIP][1];
            fr[2] = 0;
            fr[3] = sp->pts[GAIT_SIM_PT_TRUNK_TOP][0];
            fr[4] = sp->pts[GAIT_SIM_PT_TRUNK_TOP][1];
            fr[5] = 0;
            for (int j = 7; j < 14; j += 6) { /* shoulders: NaN (not simulated) */
                fr[j * 3] = fr[j * 3 + 1] = fr[j * 3 + 2] = NAN;
            }
        }
        /* events: the swing foot strikes at the end of single support, the
         * stance foot leaves at the end of double support */
        double tstep = (double)(nf - (n - 1)) / o.control_hz;
        if (nev + 2 <= sizeof evs / sizeof evs[0]) {
            evs[nev] = (gait_event){ GAIT_EVENT_HEEL_STRIKE, swing, tstep + Ts, "Foot Strike" };
            evs[nev + 1] = (gait_event){ GAIT_EVENT_TOE_OFF, stance, tstep + Ts + Tds, "Foot Off" };
            nev += 2;
        }
        /* relabel for the next step: the old swing foot becomes the pin */
        const gait_sim_sample *last = gait_sim_sample_at(sim, n - 1);
        gait_sim_final_state(sim, z, zd);
        rc = pin_switch(m, dp, mf, df, z, zd, err);
        if (rc)
            break;
        gait_sim_swap_legs(m, z);
        gait_sim_swap_legs(m, zd);
        double pts[GAIT_SIM_PT_COUNT][2];
        memcpy(pts, last->pts, sizeof pts);
        for (int q = GAIT_SIM_PT_KNEE1; q < GAIT_SIM_PT_COUNT; q += 2)
            for (int c = 0; c < 2; c++) {
                double tmp = pts[q][c];
                pts[q][c] = pts[q + 1][c];
                pts[q + 1][c] = tmp;
            }
        pts[GAIT_SIM_PT_ANKLE1][1] = ground_y; /* keep the walker on level ground */
        gait_sim_contact_from_points(m, &pts[0][0], origin);
        have_state = 1;
    }
    if (!rc && diverged)
        rc = SYNTH_REDRAW;
    if (!rc && nf < 2)
        rc = gait_error_set(err, GAIT_ENODATA, "synth: subject %d: no frames simulated", idx);
    if (!rc)
        rc = gait_trial_create(&t, nf, 14, o.control_hz, err);
    if (!rc) {
        xyz = gait_trial_xyz(t);
        memcpy(xyz, frames, nf * 14 * 3 * sizeof *xyz);
        for (size_t j = 0; j < 14 && !rc; j++)
            rc = gait_trial_set_label(t, j, labels[j], err);
        for (size_t e = 0; e < nev && !rc; e++)
            if (evs[e].time_s < (double)nf / o.control_hz)
                rc = gait_trial_add_event(t, &evs[e], err);
        gait_trial_set_up_axis(t, 1, 1);
        gait_trial_set_source(t, "synth");
        char name[64];
        snprintf(name, sizeof name, "synth_%03d", idx);
        gait_trial_set_name(t, name);
    }
    if (!rc) {
        char path[4200];
        snprintf(path, sizeof path, "%s/synth_%03d.c3d", dir, idx);
        rc = gait_c3d_write(path, t, err);
        if (!rc)
            fprintf(csv, "%d,synth_%03d.c3d,%.4f,%.2f,%.4f,%.4f,%s,%.3f,%.4f,%.4f,%.4f,%zu,%d\n", idx, idx, leg,
                    mass, T, amp,
                    asym_side == GAIT_SIDE_LEFT ? "left" : asym_side == GAIT_SIDE_RIGHT ? "right" : "none",
                    asym, mlog[0], mlog[1], mlog[2], nf, draw);
    }
    gait_trial_free(t);
    free(frames);
    gait_sim_cleanup(sim);
    gait_model_data_free(dp);
    gait_model_data_free(df);
    gait_model_free(mf);
    gait_sim_model_free(m);
    return rc;
}

int gait_cmd_synth(int argc, char **argv)
{
    long subjects = -1, strides = -1;
    unsigned long long seed = 1;
    const char *out = NULL;
    gait_side asym_side = GAIT_SIDE_NONE;
    double asym = 0, mass_spread = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(argv[i], "--subjects") && i + 1 < argc) {
            if (gc_parse_long(argv[++i], 1, 1000, &subjects, "--subjects", "synth"))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(argv[i], "--strides") && i + 1 < argc) {
            if (gc_parse_long(argv[++i], 1, 20, &strides, "--strides", "synth"))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(argv[i], "--seed") && i + 1 < argc) {
            char *end;
            errno = 0;
            seed = strtoull(argv[++i], &end, 10);
            if (errno || end == argv[i] || *end || argv[i][0] == '-') {
                fprintf(stderr, "gait synth: --seed takes a whole number, not '%s'\n", argv[i]);
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(argv[i], "--asymmetry") && i + 1 < argc) {
            const char *a = argv[++i], *c = strchr(a, ':');
            if (!c || (strncmp(a, "left", (size_t)(c - a)) && strncmp(a, "right", (size_t)(c - a)))) {
                fprintf(stderr, "gait synth: --asymmetry left:A or right:A\n");
                return GAIT_EXIT_USAGE;
            }
            asym_side = a[0] == 'l' ? GAIT_SIDE_LEFT : GAIT_SIDE_RIGHT;
            if (gc_parse_double(c + 1, 0, 0.5, &asym, "--asymmetry amount", "synth"))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(argv[i], "--mass-spread") && i + 1 < argc) {
            if (gc_parse_double(argv[++i], 0, 0.3, &mass_spread, "--mass-spread", "synth"))
                return GAIT_EXIT_USAGE;
        } else {
            fprintf(stderr, "gait synth: unexpected argument '%s'\n", argv[i]);
            usage(stderr);
            return GAIT_EXIT_USAGE;
        }
    }
    if (subjects < 1 || subjects > 1000 || strides < 1 || strides > 20 || !out) {
        usage(stderr);
        return GAIT_EXIT_USAGE;
    }
    if (seed == 0)
        seed = 0x9E3779B97F4A7C15ull;
    if (mkdir(out, 0777) && errno != EEXIST) {
        fprintf(stderr, "gait synth: %s: %s\n", out, strerror(errno));
        return GAIT_EXIT_FAIL;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/synth.csv", out);
    FILE *csv = fopen(path, "w");
    if (!csv) {
        fprintf(stderr, "gait synth: %s: %s\n", path, strerror(errno));
        return GAIT_EXIT_FAIL;
    }
    fprintf(csv, "subject,file,leg_length_m,mass_kg,step_time_s,amplitude,asymmetry_side,asymmetry,"
                 "thigh_mass_log,shank_mass_log,foot_mass_log,frames,draws\n");
    int ret = GAIT_EXIT_OK;
    for (long s = 0; s < subjects; s++) {
        gait_error err;
        gait_error_clear(&err);
        int r = SYNTH_REDRAW, draw = 0;
        while (r == SYNTH_REDRAW && draw < SYNTH_MAX_DRAWS)
            r = simulate_subject((int)s, ++draw, out, &seed, (int)strides, asym_side, asym, mass_spread,
                                 csv, &err);
        if (r == SYNTH_REDRAW) {
            fprintf(stderr, "gait synth: subject %ld: the simulation diverged in %d draws\n", s,
                    draw);
            ret = GAIT_EXIT_FAIL;
            break;
        }
        if (r) {
            fprintf(stderr, "gait synth: subject %ld: %s\n", s, err.msg);
            ret = GAIT_EXIT_FAIL;
            break;
        }
    }
    if (fclose(csv) && ret == GAIT_EXIT_OK) {
        fprintf(stderr, "gait synth: %s: write failed\n", path);
        ret = GAIT_EXIT_FAIL;
    }
    return ret;
}
