/* gait sim: simulate the single-support steps of a recorded trial with the
 * MPC gait model (5 or 7 links) and compare the knees with the recording,
 * as figures 4 to 7 of Ovchinnikov, Minh, Kovalenko, "Modeling human gait
 * based on model predictive control".
 *
 *   gait sim compare FILE [--model 5|7] [--reference ballistic|recorded]
 *                         [--mass KG] [--plot OUT.png] [--json]
 *
 * Per step (single support of one leg: opposite toe-off to opposite heel
 * strike): the start and end poses and the step time come from the
 * recording, the reference is the closed-form ballistic path between the
 * poses (the paper's method; --reference recorded tracks the recorded angles
 * instead), the MPC tracks it on the nonlinear pinned model with the
 * stance ankle placed on the recorded one at the start. The simulated knee
 * X and Y of the swing and of the stance leg are compared with the
 * recorded knees over the step: RMS in % of the leg length (thigh + shank
 * measured from the markers) and in % of the recorded excursion.
 * One-sided recordings (Winter's table A.1) take the other leg from the
 * same leg half a cycle shifted.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "ddsclient.h"
#include "gait/error.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/plot.h"
#include "gait/sim.h"

#define MAX_STEPS 32
#define MAX_SAMP 512

typedef struct rec {
    const double *xy; /* [frame][joint][2] sagittal */
    size_t nf;
    double rate, t0;  /* rate and time of frame 0 */
    int one_side;     /* 1: only `side` has a leg: the other is shifted */
    gait_side side;   /* the recorded side when one_side */
    double period;    /* stride time (for the shift) */
    double stride;    /* stride length along x (for the shift), m */
    double belt;      /* treadmill: belt velocity along x (m/s, < 0), else 0 */
    /* foot geometry for marker sets without a heel (ankle from the heel
     * along and above the sole, sole length); 0 = not set */
    double foot_a[2], foot_len;
} rec;

typedef struct step {
    double t0, t1;
    gait_side stance;
} step;

typedef struct step_result {
    size_t n;
    double t[MAX_SAMP];
    double rec[4][MAX_SAMP]; /* swing x, swing y, stance x, stance y */
    double sim[2][4][MAX_SAMP]; /* [5-link, 7-link] */
    int have[2];
} step_result;

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gait sim compare FILE [--model 5|7] [--reference ballistic[:K]|recorded]\n"
            "                             [--stance-knee held|ballistic]\n"
            "                             [--mass KG] [--contact F] [--no-limits] [--verbose]\n"
            "                             [--control-hz HZ] [--plot OUT.png] [--json]\n"
            "\n"
            "Simulates every complete single-support step of a recorded trial (TRC,\n"
            "Winter's table A.1, C3D) with the MPC-driven 5- or 7-link model and compares\n"
            "the knee X and Y of the swing and of the stance leg with the recording:\n"
            "RMS error in %% of the leg length and in %% of the recorded excursion.\n"
            "\n"
            "  --model 5|7        links of the model (default 7)\n"
            "  --reference KIND   ballistic:K (default ballistic:4): K closed-form ballistic\n"
            "                     pieces between K + 1 recorded poses equally spaced over\n"
            "                     the step (1..16); ballistic = ballistic:1, the paper's\n"
            "                     method (start and end poses only: the ballistic path\n"
            "                     departs far from real swing); recorded: track the\n"
            "                     recorded angles (checks the model and the MPC only)\n"
            "  --stance-knee HOW  held (default): the stance knee's flexion blends between\n"
            "                     the poses, the stance leg one rigid link in each piece;\n"
            "                     ballistic: the paper's reduction, the knee a mode of its\n"
            "                     own (its fast buckling mode runs out and back between\n"
            "                     the poses where the stance knee is flexed)\n"
            "  --mass KG          body mass for the segment tables (default 70)\n"
            "  --no-limits        no torque limits (defaults: human joint torque capacity)\n"
            "  --verbose          one line per simulated step on stderr (poses, tracking)\n"
            "  --control-hz HZ    the MPC's rate (default 100, 10..1000; the plant takes\n"
            "                     round(1000 / HZ) steps of 1 / (HZ x that) s per period,\n"
            "                     at least one)\n"
            "  --contact F        7 links: the stance foot pivots at F of the heel->toe\n"
            "                     line (default 0.75, the metatarsal heads)\n"
            "  --plot OUT.png     write OUT_knee_{swing,stance}_{x,y}.png: recording,\n"
            "                     5-link and 7-link simulations over time\n"
            "  --json             one JSON object: model, steps, knee_swing_x_pct_leg,\n"
            "                     knee_swing_y_pct_leg, knee_stance_x_pct_leg,\n"
            "                     knee_stance_y_pct_leg, max_pct_leg, ...\n"
            "exit codes: 0 ok, 1 failed (a file that cannot be read: empty, truncated, a\n"
            "folder), 2 usage, 4 the file does not exist\n");
}

/* joint of a side */
static int J(int left_joint, gait_side s) { return gait_joint_side(left_joint, s); }

static gait_side other(gait_side s) { return s == GAIT_SIDE_LEFT ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT; }

/* Sagittal position of joint j at time t (linear in frames); NaN outside. */
static void at(const rec *r, int j, double t, double out[2])
{
    double f = (t - r->t0) * r->rate;
    out[0] = out[1] = NAN;
    if (!(f >= 0) || f > (double)(r->nf - 1))
        return;
    size_t i = (size_t)f;
    if (i >= r->nf - 1)
        i = r->nf - 2;
    double a = f - (double)i;
    for (int k = 0; k < 2; k++)
        out[k] = (1 - a) * r->xy[(i * GAIT_JOINT_COUNT + (size_t)j) * 2 + k] +
                 a * r->xy[((i + 1) * GAIT_JOINT_COUNT + (size_t)j) * 2 + k];
    /* treadmill: into the frame of the belt, where the stance foot rests */
    out[0] -= r->belt * (t - r->t0);
}

static void hip_at(const rec *r, double t, double out[2])
{
    at(r, GAIT_JOINT_PELVIS, t, out);
    if (!isfinite(out[0]))
        at(r, J(GAIT_JOINT_HIP_L, r->one_side ? r->side : GAIT_SIDE_RIGHT), t, out);
}

/* Leg joint of side s at t; a missing leg of a one-sided recording is the
 * recorded leg half a cycle away, moved by half a stride along x (so that
 * its stance foot rests on the ground as the recorded one does). */
static void leg_at(const rec *r, int left_joint, gait_side s, double t, double out[2])
{
    if (!r->one_side || s == r->side) {
        at(r, J(left_joint, s), t, out);
        return;
    }
    double h = r->period / 2, p[2];
    at(r, J(left_joint, r->side), t - h, p);
    double dx = 0.5 * r->stride;
    if (!isfinite(p[0])) {
        at(r, J(left_joint, r->side), t + h, p);
        dx = -dx;
    }
    /* (on a treadmill everything here is in the belt frame, stride too) */
    out[0] = p[0] + dx;
    out[1] = p[1];
}

static void pose_points(const rec *r, gait_side stance, double t, double pts[GAIT_SIM_PT_COUNT][2])
{
    static const int lj[4] = { GAIT_JOINT_KNEE_L, GAIT_JOINT_ANKLE_L, GAIT_JOINT_HEEL_L, GAIT_JOINT_TOE_L };
    hip_at(r, t, pts[GAIT_SIM_PT_HIP]);
    at(r, GAIT_JOINT_NECK, t, pts[GAIT_SIM_PT_TRUNK_TOP]);
    if (!isfinite(pts[GAIT_SIM_PT_TRUNK_TOP][0])) {
        /* lower-body marker sets: no trunk marker, the trunk is held upright
         * (it is not compared) */
        pts[GAIT_SIM_PT_TRUNK_TOP][0] = pts[GAIT_SIM_PT_HIP][0];
        pts[GAIT_SIM_PT_TRUNK_TOP][1] = pts[GAIT_SIM_PT_HIP][1] + 0.5;
    }
    for (int k = 0; k < 4; k++) {
        leg_at(r, lj[k], stance, t, pts[GAIT_SIM_PT_KNEE1 + 2 * k]);
        leg_at(r, lj[k], other(stance), t, pts[GAIT_SIM_PT_KNEE2 + 2 * k]);
    }
    for (int leg = 0; leg < 2 && r->foot_len > 0; leg++) {
        /* no heel point: place it from the ankle->toe direction and the
         * foot geometry (ankle->toe makes a fixed angle with the sole) */
        double *he = pts[GAIT_SIM_PT_HEEL1 + leg];
        const double *an = pts[GAIT_SIM_PT_ANKLE1 + leg], *to = pts[GAIT_SIM_PT_TOE1 + leg];
        if (isfinite(he[0]) || !isfinite(an[0]) || !isfinite(to[0]))
            continue;
        double phi = atan2(to[1] - an[1], to[0] - an[0]);
        double gam = phi - atan2(-r->foot_a[1], r->foot_len - r->foot_a[0]);
        double c = cos(gam), s = sin(gam);
        he[0] = an[0] - (c * r->foot_a[0] - s * r->foot_a[1]);
        he[1] = an[1] - (s * r->foot_a[0] + c * r->foot_a[1]);
    }
}

static double dist(const double a[2], const double b[2])
{
    return hypot(a[0] - b[0], a[1] - b[1]);
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Segment lengths: medians over the frames of the steps. */
static int measure_body(const rec *r, const step *steps, size_t ns, double mass, gait_sim_body *b)
{
    enum { CAP = 4096 };
    static double th[CAP], sh[CAP], ft[CAP], aa[CAP], au[CAP];
    size_t n = 0, nfoot = 0;
    for (size_t s = 0; s < ns; s++)
        for (double t = steps[s].t0; t <= steps[s].t1 && n < CAP; t += 0.01) {
            double p[GAIT_SIM_PT_COUNT][2];
            pose_points(r, steps[s].stance, t, p);
            for (int leg = 0; leg < 2 && n < CAP; leg++) {
                double l1 = dist(p[GAIT_SIM_PT_HIP], p[GAIT_SIM_PT_KNEE1 + leg]);
                double l2 = dist(p[GAIT_SIM_PT_KNEE1 + leg], p[GAIT_SIM_PT_ANKLE1 + leg]);
                if (isfinite(l1) && isfinite(l2)) {
                    th[n] = l1;
                    sh[n] = l2;
                    n++;
                }
                const double *he = p[GAIT_SIM_PT_HEEL1 + leg], *to = p[GAIT_SIM_PT_TOE1 + leg],
                             *an = p[GAIT_SIM_PT_ANKLE1 + leg];
                double L = dist(he, to);
                if (isfinite(L) && L > 0.05 && isfinite(an[0]) && nfoot < CAP) {
                    double ux = (to[0] - he[0]) / L, uy = (to[1] - he[1]) / L;
                    double dx = an[0] - he[0], dy = an[1] - he[1];
                    ft[nfoot] = L;
                    aa[nfoot] = dx * ux + dy * uy;  /* along the sole */
                    au[nfoot] = -dx * uy + dy * ux; /* above it */
                    nfoot++;
                }
            }
        }
    if (n < 3)
        return -1;
    qsort(th, n, sizeof *th, cmpd);
    qsort(sh, n, sizeof *sh, cmpd);
    memset(b, 0, sizeof *b);
    b->mass_kg = mass;
    b->thigh_m = th[n / 2];
    b->shank_m = sh[n / 2];
    b->trunk_m = 0.5;
    if (nfoot >= 3) {
        qsort(ft, nfoot, sizeof *ft, cmpd);
        qsort(aa, nfoot, sizeof *aa, cmpd);
        qsort(au, nfoot, sizeof *au, cmpd);
        b->foot_m = ft[nfoot / 2];
        b->ankle_in_foot[0] = aa[nfoot / 2];
        b->ankle_in_foot[1] = au[nfoot / 2];
    } else {
        b->foot_m = 0.152 * (b->thigh_m + b->shank_m) / 0.491; /* Winter: foot 0.152 H */
        b->ankle_in_foot[0] = 0.25 * b->foot_m;
        b->ankle_in_foot[1] = 0.039 * (b->thigh_m + b->shank_m) / 0.491;
    }
    return 0;
}

/* Heel strikes when the kinematics found no complete stride: maxima of the
 * heel's lead over the pelvis (Zeni et al. 2008, coordinate method). A
 * stand-in only for short one-sided recordings whose last strike sits near
 * the end of the trial. */
static size_t fallback_strikes(const rec *r, gait_side s, double *ts, size_t cap)
{
    size_t n = 0;
    int heel = J(GAIT_JOINT_HEEL_L, s);
    for (size_t i = 2; i + 2 < r->nf && n < cap; i++) {
        double v[5];
        for (int k = 0; k < 5; k++) {
            size_t f = i + (size_t)k - 2;
            v[k] = r->xy[(f * GAIT_JOINT_COUNT + (size_t)heel) * 2] -
                   r->xy[(f * GAIT_JOINT_COUNT + GAIT_JOINT_PELVIS) * 2];
        }
        if (v[2] > v[0] && v[2] > v[1] && v[2] >= v[3] && v[2] >= v[4])
            ts[n++] = r->t0 + (double)i / r->rate;
    }
    return n;
}

static double json_num(double v) { return isfinite(v) ? v : -1.0; }

typedef struct figures {
    double pct_leg[4];       /* RMS over all samples, % leg */
    double pct_exc[4];       /* mean over steps of RMS / excursion, % */
    double tracking_rms_deg; /* over all steps */
    double max_pct_leg;
    size_t steps_ok;
    size_t mpc_not_solved, active_steps;
} figures;

/* Simulate every step with one model variant; fill res[s].sim[vi]. */
static int simulate(const rec *r, const step *steps, size_t ns, int variant, const gait_sim_body *body,
                    int recorded_ref, int pieces, int knee_held, double contact, int limits, double control_hz,
                    int verbose, step_result *res, int vi, figures *fig, gait_error *err)
{
    gait_model *m = NULL;
    int rc = gait_sim_model_create(&m, variant, body, contact, 1, err);
    if (rc)
        return rc;
    gait_sim_options o;
    gait_sim_options_default(&o, m);
    o.limits = limits;
    if (control_hz > 0) {
        o.control_hz = control_hz;
        if (o.plant_hz < control_hz)
            o.plant_hz = control_hz;
    }
    gait_sim *sim = NULL;
    rc = gait_sim_setup(&sim, m, &o, err);
    if (rc) {
        gait_sim_model_free(m);
        return rc;
    }
    double leg = body->thigh_m + body->shank_m;
    gait_sim_feet feet = knee_held ? (gait_sim_feet)(GAIT_SIM_FEET_FOLLOW | GAIT_SIM_STANCE_KNEE_HELD)
                                   : GAIT_SIM_FEET_FOLLOW;
    double se[4] = { 0 }, exc_sum[4] = { 0 }, trk = 0;
    size_t nse = 0, ntrk = 0;
    memset(fig, 0, sizeof *fig);
    for (size_t s = 0; s < ns; s++) {
        double p0[GAIT_SIM_PT_COUNT][2], p1[GAIT_SIM_PT_COUNT][2], z0[11], zT[11];
        pose_points(r, steps[s].stance, steps[s].t0, p0);
        pose_points(r, steps[s].stance, steps[s].t1, p1);
        if (gait_sim_pose_from_points(variant, &p0[0][0], z0, NULL) ||
            gait_sim_pose_from_points(variant, &p1[0][0], zT, NULL))
            continue;
        double T = steps[s].t1 - steps[s].t0;
        gait_sim_reference *ref = NULL;
        if (recorded_ref) {
            size_t n = (size_t)floor(T * 100) + 1;
            double *zs = malloc(n * (size_t)variant * sizeof *zs);
            if (!zs)
                continue;
            int ok = 1;
            for (size_t k = 0; k < n && ok; k++) {
                double p[GAIT_SIM_PT_COUNT][2];
                pose_points(r, steps[s].stance, steps[s].t0 + (double)k * 0.01, p);
                ok = !gait_sim_pose_from_points(variant, &p[0][0], zs + k * (size_t)variant, NULL);
            }
            if (ok)
                gait_sim_reference_samples(&ref, (size_t)variant, zs, n, 0.01, NULL);
            free(zs);
            T = 0.01 * (double)(n - 1);
        } else {
            /* keyframes: the recorded poses at K + 1 equally spaced times */
            double zk[17 * 11], tk[17];
            int ok = 1;
            for (int k = 0; k <= pieces && ok; k++) {
                double p[GAIT_SIM_PT_COUNT][2];
                tk[k] = T * k / pieces;
                pose_points(r, steps[s].stance, steps[s].t0 + tk[k], p);
                ok = !gait_sim_pose_from_points(variant, &p[0][0], zk + k * variant, NULL);
            }
            gait_ballistic_status bs;
            if (ok)
                gait_sim_reference_keyframes(&ref, m, feet, zk, tk, (size_t)pieces + 1,
                                             &bs, NULL);
        }
        if (!ref)
            continue;
        double origin[2];
        gait_sim_contact_from_points(m, &p0[0][0], origin);
        gait_sim_stats st;
        rc = gait_sim_run(sim, ref, T, z0, NULL, origin, &st, err);
        gait_sim_reference_free(ref);
        if (rc)
            break;
        if (verbose) {
            fprintf(stderr, "%d links: step %zu stance %s t %.3f..%.3f status %d tracking rms %.2f max %.2f deg; z0",
                    variant, s, steps[s].stance == GAIT_SIDE_LEFT ? "left" : "right",
                    steps[s].t0, steps[s].t1, (int)st.status, st.tracking_rms_deg,
                    st.tracking_max_deg);
            for (int i = 0; i < variant; i++)
                fprintf(stderr, " %.2f", z0[i]);
            fprintf(stderr, " zT");
            for (int i = 0; i < variant; i++)
                fprintf(stderr, " %.2f", zT[i]);
            fprintf(stderr, "\n");
        }
        if (st.status == GAIT_SIM_DIVERGED)
            continue;
        fig->steps_ok++;
        fig->mpc_not_solved += st.n_mpc_not_solved;
        fig->active_steps += st.n_active_steps;
        trk += st.tracking_rms_deg * st.tracking_rms_deg * (double)st.n_samples;
        ntrk += st.n_samples;
        step_result *sr = &res[s];
        /* every dec-th sample, so that a step at a high control rate is
         * compared over its whole length */
        size_t ns_all = gait_sim_n_samples(sim), dec = (ns_all + MAX_SAMP - 1) / MAX_SAMP;
        if (dec < 1)
            dec = 1;
        size_t n = (ns_all + dec - 1) / dec;
        sr->n = n;
        sr->have[vi] = 1;
        double lo[4], hi[4], e2[4] = { 0 };
        for (int c = 0; c < 4; c++) {
            lo[c] = INFINITY;
            hi[c] = -INFINITY;
        }
        for (size_t k = 0; k < n; k++) {
            const gait_sim_sample *sp = gait_sim_sample_at(sim, k * dec);
            double t = steps[s].t0 + sp->t, p[GAIT_SIM_PT_COUNT][2];
            pose_points(r, steps[s].stance, t, p);
            sr->t[k] = t;
            const double *rk[4] = { &p[GAIT_SIM_PT_KNEE2][0], &p[GAIT_SIM_PT_KNEE2][1],
                                    &p[GAIT_SIM_PT_KNEE1][0], &p[GAIT_SIM_PT_KNEE1][1] };
            const double sk[4] = { sp->pts[GAIT_SIM_PT_KNEE2][0], sp->pts[GAIT_SIM_PT_KNEE2][1],
                                   sp->pts[GAIT_SIM_PT_KNEE1][0], sp->pts[GAIT_SIM_PT_KNEE1][1] };
            for (int c = 0; c < 4; c++) {
                sr->rec[c][k] = *rk[c];
                sr->sim[vi][c][k] = sk[c];
                double d = sk[c] - *rk[c];
                if (isfinite(d)) {
                    e2[c] += d * d;
                    se[c] += d * d;
                }
                lo[c] = fmin(lo[c], *rk[c]);
                hi[c] = fmax(hi[c], *rk[c]);
            }
        }
        nse += n;
        for (int c = 0; c < 4; c++)
            exc_sum[c] += 100.0 * sqrt(e2[c] / (double)n) / fmax(hi[c] - lo[c], 1e-3);
    }
    gait_sim_cleanup(sim);
    gait_sim_model_free(m);
    if (rc)
        return rc;
    if (!fig->steps_ok)
        return gait_error_set(err, GAIT_ENODATA, "no step could be simulated");
    for (int c = 0; c < 4; c++) {
        fig->pct_leg[c] = 100.0 * sqrt(se[c] / (double)nse) / leg;
        fig->pct_exc[c] = exc_sum[c] / (double)fig->steps_ok;
        fig->max_pct_leg = fmax(fig->max_pct_leg, fig->pct_leg[c]);
    }
    fig->tracking_rms_deg = ntrk ? sqrt(trk / (double)ntrk) : 0;
    return GAIT_OK;
}

static int write_plots(const char *out, const step_result *res, size_t ns, int have5, int have7,
                       gait_error *err)
{
    static const char *suffix[4] = { "knee_swing_x", "knee_swing_y", "knee_stance_x", "knee_stance_y" };
    static const char *title[4] = { "X of the knee of the swing leg", "Y of the knee of the swing leg",
                                    "X of the knee of the stance leg", "Y of the knee of the stance leg" };
    char base[4096];
    snprintf(base, sizeof base, "%s", out);
    size_t bl = strlen(base);
    if (bl > 4 && !strcmp(base + bl - 4, ".png"))
        base[bl - 4] = 0;
    /* all steps on one time axis, NaN between steps */
    size_t tot = 0;
    for (size_t s = 0; s < ns; s++)
        tot += res[s].n + 1;
    double *t = malloc(tot * sizeof *t), *y = malloc(3 * tot * sizeof *y);
    if (!t || !y) {
        free(t);
        free(y);
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    }
    int rc = GAIT_OK;
    for (int c = 0; c < 4 && !rc; c++) {
        size_t k = 0;
        for (size_t s = 0; s < ns; s++) {
            for (size_t i = 0; i < res[s].n; i++, k++) {
                t[k] = res[s].t[i];
                y[k] = res[s].rec[c][i];
                y[tot + k] = res[s].have[0] ? res[s].sim[0][c][i] : NAN;
                y[2 * tot + k] = res[s].have[1] ? res[s].sim[1][c][i] : NAN;
            }
            t[k] = y[k] = y[tot + k] = y[2 * tot + k] = NAN;
            k++;
        }
        gait_plot *p = NULL;
        rc = gait_plot_create(&p, 900, 500, err);
        if (rc)
            break;
        gait_plot_set_title(p, title[c]);
        gait_plot_set_labels(p, "time (s)", c % 2 ? "Y (m)" : "X (m)");
        gait_plot_add_line(p, t, y, k, 0x000000, 2, GAIT_PLOT_SOLID, "recording", NULL);
        if (have5)
            gait_plot_add_line(p, t, y + tot, k, 0x1f5fd0, 2, GAIT_PLOT_DASHED, "5-link MPC", NULL);
        if (have7)
            gait_plot_add_line(p, t, y + 2 * tot, k, 0xd03020, 2, GAIT_PLOT_DOTTED, "7-link MPC", NULL);
        char path[4200];
        snprintf(path, sizeof path, "%s_%s.png", base, suffix[c]);
        rc = gait_plot_save_png(p, path, err);
        gait_plot_free(p);
    }
    free(t);
    free(y);
    return rc;
}

static int cmd_compare(int argc, char **argv)
{
    const char *file = NULL, *plot = NULL;
    int variant = 7, json = 0, recorded_ref = 0, pieces = 4, knee_held = 1, limits = 1, verbose = 0;
    double mass = 70.0, contact = 0.75, control_hz = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return GAIT_EXIT_OK;
        } else if (!strcmp(argv[i], "--json")) {
            json = 1;
        } else if (!strcmp(argv[i], "--no-limits")) {
            limits = 0;
        } else if (!strcmp(argv[i], "--verbose")) {
            verbose = 1;
        } else if (!strcmp(argv[i], "--model") && i + 1 < argc) {
            variant = atoi(argv[++i]);
            if (variant != 5 && variant != 7) {
                fprintf(stderr, "gait sim compare: --model 5 or 7\n");
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(argv[i], "--reference") && i + 1 < argc) {
            i++;
            if (!strcmp(argv[i], "recorded"))
                recorded_ref = 1;
            else if (!strncmp(argv[i], "ballistic:", 10) && atoi(argv[i] + 10) >= 1 &&
                     atoi(argv[i] + 10) <= 16)
                pieces = atoi(argv[i] + 10);
            else if (!strcmp(argv[i], "ballistic"))
                pieces = 1;
            else {
                fprintf(stderr, "gait sim compare: --reference ballistic or recorded\n");
                return GAIT_EXIT_USAGE;
            }
        } else if (!strcmp(argv[i], "--stance-knee") && i + 1 < argc) {
            static const char *const how[2] = { "ballistic", "held" };
            if (gc_parse_choice(argv[++i], how, 2, &knee_held, "--stance-knee", "sim compare"))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(argv[i], "--mass") && i + 1 < argc) {
            if (gc_parse_double(argv[++i], 10, 300, &mass, "--mass", "sim compare"))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(argv[i], "--control-hz") && i + 1 < argc) {
            if (gc_parse_double(argv[++i], 10, 1000, &control_hz, "--control-hz", "sim compare"))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(argv[i], "--contact") && i + 1 < argc) {
            if (gc_parse_double(argv[++i], 0, 1, &contact, "--contact", "sim compare"))
                return GAIT_EXIT_USAGE;
        } else if (!strcmp(argv[i], "--plot") && i + 1 < argc) {
            plot = argv[++i];
        } else if (argv[i][0] == '-' || file) {
            fprintf(stderr, "gait sim compare: unexpected argument '%s'\n", argv[i]);
            usage(stderr);
            return GAIT_EXIT_USAGE;
        } else {
            file = argv[i];
        }
    }
    if (!file) {
        usage(stderr);
        return GAIT_EXIT_USAGE;
    }
    int in = gc_input_file("sim compare", file, NULL);
    if (in)
        return in;
    gait_error err;
    gait_error_clear(&err);
    gait_trial *trial = NULL;
    if (gait_trial_read(file, &trial, &err)) {
        fprintf(stderr, "gait sim compare: %s\n", err.msg);
        return GAIT_EXIT_FAIL;
    }
    gait_kin_options ko;
    gait_kin_options_default(&ko);
    gait_kin_result *kr = NULL;
    if (gait_kin_analyse_trial(trial, &ko, &kr, &err)) {
        gc_file_error("sim compare", NULL, file, err.msg);
        gait_trial_free(trial);
        return GAIT_EXIT_FAIL;
    }
    rec r;
    memset(&r, 0, sizeof r);
    r.xy = gait_kin_result_sagittal(kr, &r.nf);
    r.rate = gait_kin_result_rate(kr);
    r.t0 = gait_trial_start_time(trial);
    int ret = GAIT_EXIT_FAIL;
    step steps[MAX_STEPS];
    size_t ns = 0;
    /* one-sided marker set? */
    double probe_l[2], probe_r[2];
    size_t mid = r.nf / 2;
    probe_l[0] = r.xy[(mid * GAIT_JOINT_COUNT + GAIT_JOINT_KNEE_L) * 2];
    probe_r[0] = r.xy[(mid * GAIT_JOINT_COUNT + GAIT_JOINT_KNEE_R) * 2];
    (void)probe_l[1];
    (void)probe_r[1];
    if (!isfinite(probe_l[0]) || !isfinite(probe_r[0])) {
        r.one_side = 1;
        r.side = isfinite(probe_r[0]) ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
    }
    size_t nstr = gait_kin_result_n_strides(kr);
    for (size_t i = 0; i < nstr && ns + 2 <= MAX_STEPS; i++) {
        const gait_stride *s = gait_kin_result_stride(kr, i);
        double T = s->end_time_s - s->start_time_s;
        double oo = s->opp_foot_off, os = s->opp_foot_strike, fo = s->foot_off;
        if (r.one_side) {
            double h0[2], h1[2];
            r.period = T;
            hip_at(&r, s->start_time_s, h0);
            hip_at(&r, s->end_time_s, h1);
            r.stride = h1[0] - h0[0];
            oo = fo - 0.5;
            os = 0.5;
        }
        step cand[2] = { { s->start_time_s + oo * T, s->start_time_s + os * T, s->side },
                         { s->start_time_s + fo * T, s->end_time_s, other(s->side) } };
        int valid[2] = { isfinite(oo) && isfinite(os) && os > oo, isfinite(fo) && fo < 1 };
        for (int c = 0; c < 2; c++) {
            int dup = 0;
            for (size_t k = 0; k < ns; k++)
                dup |= steps[k].stance == cand[c].stance && fabs(steps[k].t0 - cand[c].t0) < 0.05;
            if (valid[c] && !dup)
                steps[ns++] = cand[c];
        }
    }
    if (ns == 0 && r.one_side) {
        /* the kinematics found no complete stride: strikes by the
         * coordinate method, toe-off from the kinematic events */
        double hs[8];
        size_t nh = fallback_strikes(&r, r.side, hs, 8);
        double to = NAN;
        for (size_t i = 0; i < gait_kin_result_n_events(kr); i++) {
            const gait_kin_event *ev = gait_kin_result_event(kr, i);
            if (ev->kind == GAIT_EVENT_TOE_OFF && ev->side == r.side && nh >= 2 && ev->time_s > hs[0] &&
                ev->time_s < hs[1])
                to = ev->time_s;
        }
        if (nh >= 2 && isfinite(to)) {
            double T = hs[1] - hs[0], fo = (to - hs[0]) / T, h0[2], h1[2];
            r.period = T;
            hip_at(&r, hs[0], h0);
            hip_at(&r, hs[1], h1);
            r.stride = h1[0] - h0[0];
            steps[ns++] = (step){ hs[0] + (fo - 0.5) * T, hs[0] + 0.5 * T, r.side };
            steps[ns++] = (step){ to, hs[1], other(r.side) };
        }
    }
    if (ns && gait_kin_result_frame(kr) && gait_kin_result_frame(kr)->treadmill) {
        /* belt velocity: the median of the kinematics' per-stride belt
         * speeds (the one estimate, from each stride's foot flat) */
        double v[MAX_STEPS];
        size_t nv = 0;
        for (size_t i = 0; i < gait_kin_result_n_strides(kr) && nv < MAX_STEPS; i++) {
            double b = gait_kin_result_stride(kr, i)->st.belt_speed_m_s;
            if (isfinite(b) && b > 0.0)
                v[nv++] = -b;
        }
        if (nv) {
            qsort(v, nv, sizeof *v, cmpd);
            r.belt = v[nv / 2];
        }
    }
    gait_sim_body body;
    figures fig[2];
    int have[2] = { 0, 0 };
    step_result *res = NULL;
    if (ns == 0) {
        fprintf(stderr, "gait sim compare: %s: no complete step (single support) found\n", file);
        goto done;
    }
    if (measure_body(&r, steps, ns, mass, &body)) {
        fprintf(stderr, "gait sim compare: %s: cannot measure the segment lengths\n", file);
        goto done;
    }
    r.foot_len = body.foot_m;
    r.foot_a[0] = body.ankle_in_foot[0];
    r.foot_a[1] = body.ankle_in_foot[1];
    res = calloc(ns, sizeof *res);
    if (!res)
        goto done;
    /* the requested model, and for the plots the other one too */
    for (int vi = 0; vi < 2; vi++) {
        int v = vi == 0 ? 5 : 7;
        if (v != variant && !plot)
            continue;
        if (simulate(&r, steps, ns, v, &body, recorded_ref, pieces, knee_held, contact, limits, control_hz, verbose, res, vi,
                     &fig[vi], &err)) {
            fprintf(stderr, "gait sim compare: %s: %d links: %s\n", file, v, err.msg);
            if (v == variant)
                goto done;
            continue;
        }
        have[vi] = 1;
    }
    if (plot && write_plots(plot, res, ns, have[0], have[1], &err)) {
        fprintf(stderr, "gait sim compare: %s\n", err.msg);
        goto done;
    }
    const figures *f = &fig[variant == 5 ? 0 : 1];
    double leg = body.thigh_m + body.shank_m;
    if (json) {
        fputs("{\"file\":", stdout);
        gc_json_str(stdout, file);
        printf(",\"model\":%d,\"steps\":%zu,\"reference\":\"%s\",\"pieces\":%d,"
               "\"stance_knee\":\"%s\","
               "\"treadmill_belt_m_s\":%.3f,\"leg_length_m\":%.4f,"
               "\"knee_swing_x_pct_leg\":%.3f,\"knee_swing_y_pct_leg\":%.3f,"
               "\"knee_stance_x_pct_leg\":%.3f,\"knee_stance_y_pct_leg\":%.3f,\"max_pct_leg\":%.3f,"
               "\"knee_swing_x_pct_excursion\":%.3f,\"knee_swing_y_pct_excursion\":%.3f,"
               "\"knee_stance_x_pct_excursion\":%.3f,\"knee_stance_y_pct_excursion\":%.3f,"
               "\"tracking_rms_deg\":%.4f,\"mpc_not_solved\":%zu,\"steps_with_limit_active\":%zu,"
               "\"control_hz\":%g}\n",
               variant, f->steps_ok, recorded_ref ? "recorded" : "ballistic",
               recorded_ref ? 0 : pieces, recorded_ref ? "recorded" : knee_held ? "held" : "ballistic", r.belt, leg,
               json_num(f->pct_leg[0]), json_num(f->pct_leg[1]), json_num(f->pct_leg[2]),
               json_num(f->pct_leg[3]), json_num(f->max_pct_leg), json_num(f->pct_exc[0]),
               json_num(f->pct_exc[1]), json_num(f->pct_exc[2]), json_num(f->pct_exc[3]),
               f->tracking_rms_deg, f->mpc_not_solved, f->active_steps, control_hz > 0 ? control_hz : 100.0);
    } else {
        printf("%s: %d-link model, %zu steps (single support), %s reference (%d pieces%s), leg %.3f m%s\n",
               file, variant, f->steps_ok, recorded_ref ? "recorded" : "ballistic",
               recorded_ref ? 0 : pieces, recorded_ref ? "" : knee_held ? ", stance knee held" : ", stance knee ballistic", leg, r.belt != 0 ? ", treadmill (belt frame)" : "");
        static const char *nm[4] = { "swing knee X", "swing knee Y", "stance knee X", "stance knee Y" };
        for (int c = 0; c < 4; c++)
            printf("  %-14s RMS %6.2f %% of leg length, %6.1f %% of excursion\n", nm[c], f->pct_leg[c],
                   f->pct_exc[c]);
        printf("  max %.2f %% of leg length; angle tracking RMS %.3f deg\n", f->max_pct_leg,
               f->tracking_rms_deg);
    }
    ret = GAIT_EXIT_OK;
done:
    free(res);
    gait_kin_result_free(kr);
    gait_trial_free(trial);
    return ret;
}

int gait_cmd_sim(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? GAIT_EXIT_USAGE : GAIT_EXIT_OK;
    }
    if (!strcmp(argv[1], "compare"))
        return cmd_compare(argc - 1, argv + 1);
    fprintf(stderr, "gait sim: unknown subcommand '%s'\n", argv[1]);
    usage(stderr);
    return GAIT_EXIT_USAGE;
}
