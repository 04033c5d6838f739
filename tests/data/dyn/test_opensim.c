/* Inverse dynamics on the OpenSim subject01 walking trial (TRC markers at
 * 60 Hz, GRF from subject01_walk_grf.mot) against OpenSim's own inverse
 * dynamics (subject01_walk_ID.sto, a 10-dof model: not equal, so the check
 * is a correlation >= 0.9 for the right hip, knee and ankle), and the
 * centre of mass by force integration against the centre of mass from the
 * segments (within 1 cm RMS over a stride).
 *
 * The walking trial has no knee or ankle markers (OpenSim found its joint
 * centres from a static trial we do not have), so the joint centres are
 * found here as planar functional joint centres: for each pair of adjacent
 * segments, the point fixed in both marker clusters in the sagittal plane
 * (least squares over the trial):
 *     o_A(f) + R_A(f) c_A = o_B(f) + R_B(f) c_B   for all frames f.
 * Body segment parameters: de Leva (male) via the body model, stature from
 * the head marker, mass from the mean vertical ground force.
 *
 * Then the kinematics pipeline's motion (what `gait invdyn` solves), its
 * feet down by the kinematic events: where a foot is down off the plates
 * (a plate's load rises a frame or two after the strike and falls before
 * the toe off) its force is estimated, the whole-body load less the other
 * foot's plate: a few to a few tens of newtons whose moment is the
 * whole-body estimate's error, which put the centre of pressure up to 23 m
 * off the foot and gave those frames 24-40 N m RMS against OpenSim at the
 * knees and ankles. Held on the foot (gait/invdyn.h): 9-21 N m, bounded at
 * 25 N m (the measured frames' own RMS is 7-22 N m over the trial); the
 * hips, where the moment left out of the foot arrives from below, 16-32 N
 * m either way, printed only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/la.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/model.h"
#include "gait/trc.h"
#include "gait/trial.h"
#include "testutil.h"

#define MAXC 8
#ifndef HJC_HARRINGTON
#define HJC_HARRINGTON 1
#endif

typedef struct cluster {
    int id[MAXC];
    int n;
    double ref[MAXC][2]; /* marker offsets from the centroid at the reference frame */
} cluster;

static int find(const gait_trial *t, const char *label)
{
    int i = gait_trial_find(t, label);
    if (i < 0) {
        fprintf(stderr, "marker %s not found\n", label);
        exit(1);
    }
    return i;
}

/* sagittal (x forward = lab X, y up = lab Y) */
static int xy(const gait_trial *t, size_t f, int id, double o[2])
{
    const double *p = gait_trial_point(t, f, (size_t)id);
    o[0] = p[0];
    o[1] = p[1];
    return isfinite(p[0]) && isfinite(p[1]);
}

static void cluster_init(const gait_trial *t, cluster *c, const char *const *labels, int n)
{
    c->n = n;
    for (int i = 0; i < n; i++)
        c->id[i] = find(t, labels[i]);
    size_t nf = gait_trial_n_frames(t);
    for (size_t f = 0; f < nf; f++) {
        double p[MAXC][2], o[2] = { 0, 0 };
        int ok = 1;
        for (int i = 0; i < n; i++)
            ok &= xy(t, f, c->id[i], p[i]);
        if (!ok)
            continue;
        for (int i = 0; i < n; i++) {
            o[0] += p[i][0] / n;
            o[1] += p[i][1] / n;
        }
        for (int i = 0; i < n; i++) {
            c->ref[i][0] = p[i][0] - o[0];
            c->ref[i][1] = p[i][1] - o[1];
        }
        return;
    }
    fprintf(stderr, "cluster never complete\n");
    exit(1);
}

/* 2D pose of a cluster at frame f: origin o, rotation angle th from the
 * reference (Kabsch in 2D). */
static int pose(const gait_trial *t, const cluster *c, size_t f, double o[2], double *th)
{
    double p[MAXC][2];
    o[0] = o[1] = 0.0;
    for (int i = 0; i < c->n; i++) {
        if (!xy(t, f, c->id[i], p[i]))
            return 0;
        o[0] += p[i][0] / c->n;
        o[1] += p[i][1] / c->n;
    }
    double sc = 0.0, ss = 0.0;
    for (int i = 0; i < c->n; i++) {
        double r[2] = { p[i][0] - o[0], p[i][1] - o[1] };
        sc += c->ref[i][0] * r[0] + c->ref[i][1] * r[1];
        ss += c->ref[i][0] * r[1] - c->ref[i][1] * r[0];
    }
    *th = atan2(ss, sc);
    return 1;
}

/* Functional joint between clusters A and B: writes the joint centre per
 * frame into out[f][2] (NaN where a cluster is incomplete). */
static void joint_centre(const gait_trial *t, const cluster *A, const cluster *B, double *out)
{
    size_t nf = gait_trial_n_frames(t);
    double N[16] = { 0 }, rhs[4] = { 0 };
    for (size_t f = 0; f < nf; f++) {
        double oa[2], ob[2], ta, tb;
        if (!pose(t, A, f, oa, &ta) || !pose(t, B, f, ob, &tb))
            continue;
        double ca = cos(ta), sa = sin(ta), cb = cos(tb), sb = sin(tb);
        /* rows [R_A, -R_B] c = o_B - o_A */
        double row[2][4] = { { ca, -sa, -cb, sb }, { sa, ca, -sb, -cb } };
        double b[2] = { ob[0] - oa[0], ob[1] - oa[1] };
        for (int r = 0; r < 2; r++)
            for (int i = 0; i < 4; i++) {
                rhs[i] += row[r][i] * b[r];
                for (int j = 0; j < 4; j++)
                    N[i * 4 + j] += row[r][i] * row[r][j];
            }
    }
    int piv[4];
    if (gait_la_lu(4, N, piv) != 0) {
        fprintf(stderr, "functional joint: singular\n");
        exit(1);
    }
    gait_la_lu_solve(4, N, piv, rhs);
    for (size_t f = 0; f < nf; f++) {
        double oa[2], ob[2], ta, tb;
        if (!pose(t, A, f, oa, &ta) || !pose(t, B, f, ob, &tb)) {
            out[f * 2] = out[f * 2 + 1] = NAN;
            continue;
        }
        double ja[2] = { oa[0] + cos(ta) * rhs[0] - sin(ta) * rhs[1],
                         oa[1] + sin(ta) * rhs[0] + cos(ta) * rhs[1] };
        double jb[2] = { ob[0] + cos(tb) * rhs[2] - sin(tb) * rhs[3],
                         ob[1] + sin(tb) * rhs[2] + cos(tb) * rhs[3] };
        out[f * 2] = 0.5 * (ja[0] + jb[0]);
        out[f * 2 + 1] = 0.5 * (ja[1] + jb[1]);
    }
}

/* Harrington et al. 2007 hip joint centres (J Biomech 40:595) from the
 * ASIS and sacral markers, projected on the sagittal plane: pelvis frame
 * x forward, y left, z up; in mm, with PW the inter-ASIS width and PD the
 * pelvic depth: x = -0.24 PD - 9.9, y = +-(0.33 PW + 7.3), z = -0.30 PW - 10.9. */
static int harrington(const gait_trial *t, size_t f, int rasi, int lasi, int sacr, int left,
                      double out[2])
{
    const double *ra = gait_trial_point(t, f, (size_t)rasi), *la = gait_trial_point(t, f, (size_t)lasi),
                 *sc = gait_trial_point(t, f, (size_t)sacr);
    double O[3], ey[3], ex[3], ez[3];
    for (int k = 0; k < 3; k++) {
        O[k] = 0.5 * (ra[k] + la[k]);
        ey[k] = la[k] - ra[k];
        ex[k] = O[k] - sc[k];
    }
    double pw = sqrt(ey[0] * ey[0] + ey[1] * ey[1] + ey[2] * ey[2]);
    double pd = sqrt(ex[0] * ex[0] + ex[1] * ex[1] + ex[2] * ex[2]);
    if (!isfinite(pw) || !isfinite(pd))
        return 0;
    for (int k = 0; k < 3; k++)
        ey[k] /= pw;
    double d = ex[0] * ey[0] + ex[1] * ey[1] + ex[2] * ey[2];
    for (int k = 0; k < 3; k++)
        ex[k] -= d * ey[k];
    double nx = sqrt(ex[0] * ex[0] + ex[1] * ex[1] + ex[2] * ex[2]);
    for (int k = 0; k < 3; k++)
        ex[k] /= nx;
    ez[0] = ex[1] * ey[2] - ex[2] * ey[1];
    ez[1] = ex[2] * ey[0] - ex[0] * ey[2];
    ez[2] = ex[0] * ey[1] - ex[1] * ey[0];
    double PW = pw * 1000.0, PD = pd * 1000.0;
    double hx = (-0.24 * PD - 9.9) / 1000.0, hy = (left ? 1.0 : -1.0) * (0.33 * PW + 7.3) / 1000.0,
           hz = (-0.30 * PW - 10.9) / 1000.0;
    double h[3];
    for (int k = 0; k < 3; k++)
        h[k] = O[k] + hx * ex[k] + hy * ey[k] + hz * ez[k];
    out[0] = h[0];
    out[1] = h[1];
    return 1;
}


int main(void)
{
    gait_test_require_data();
    char p1[1024], p2[1024], p3[1024];
    gait_test_data_path(p1, sizeof p1, "opensim/subject01_walk.trc");
    gait_test_data_path(p2, sizeof p2, "opensim/subject01_walk_grf.mot");
    gait_test_data_path(p3, sizeof p3, "opensim/subject01_walk_ID.sto");
    gait_error err = { 0, "" };
    gait_trial *t = NULL;
    gait_table *grf = NULL, *ids = NULL;
    if (gait_trc_read(p1, &t, &err) || gait_table_read(p2, &grf, &err) ||
        gait_table_read(p3, &ids, &err) || gait_table_to_plates(grf, t, &err)) {
        fprintf(stderr, "read: %s\n", err.msg);
        return 1;
    }
    size_t nf = gait_trial_n_frames(t);
    double rate = gait_trial_rate(t);

    /* subject: mass from the mean vertical ground force over the trial,
     * stature from the head-top marker */
    double sfy = 0.0;
    size_t ns = gait_trial_plate_samples(t);
    for (size_t p = 0; p < gait_trial_n_plates(t); p++) {
        const gait_force_sample *fs = gait_trial_plate_const(t, p);
        for (size_t k = 0; k < ns; k++)
            if (isfinite(fs[k].force[1]))
                sfy += fs[k].force[1];
    }
    double mass = sfy / (double)ns / 9.81;
    int head = find(t, "Top.Head");
    double hmax = 0.0;
    for (size_t f = 0; f < nf; f++) {
        double q[2];
        if (xy(t, f, head, q) && q[1] > hmax)
            hmax = q[1];
    }
    double stature = hmax;
    printf("subject01: %zu frames at %.0f Hz, mass %.1f kg (mean vertical force), stature %.2f m\n",
           nf, rate, mass, stature);

    gait_model_spec sp;
    gait_dyn_body body;
    if (gait_model_spec_default(&sp, GAIT_MODEL_7LINK, GAIT_CONTACT_FLOATING,
                                GAIT_BSP_DELEVA_MALE, stature, mass, &err) ||
        gait_dyn_body_from_model(&sp, GAIT_SIDE_RIGHT, &body, &err)) {
        fprintf(stderr, "body: %s\n", err.msg);
        return 1;
    }
    body.mass = mass;

    /* functional joint centres per side */
    static const char *const pelvis_l[] = { "R.ASIS", "L.ASIS", "V.Sacral" };
    cluster pelvis;
    cluster_init(t, &pelvis, pelvis_l, 3);
    gait_dyn_motion m;
    if (gait_dyn_motion_alloc(&m, nf, rate, 3, 1, 1, 0, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
    }
    double *jc = malloc(nf * 2 * sizeof *jc);
    for (int s = 0; s < 2; s++) {
        const char *P = s ? "R." : "L.";
        char th[3][32], sh[3][32], ft[4][32];
        const char *thl[3], *shl[3], *ftl[4];
        static const char *const tn[3] = { "Thigh.Upper", "Thigh.Front", "Thigh.Rear" };
        static const char *const sn[3] = { "Shank.Upper", "Shank.Front", "Shank.Rear" };
        static const char *const fn[4] = { "Heel", "Midfoot.Sup", "Midfoot.Lat", "Toe.Tip" };
        for (int i = 0; i < 3; i++) {
            snprintf(th[i], sizeof th[i], "%s%s", P, tn[i]);
            snprintf(sh[i], sizeof sh[i], "%s%s", P, sn[i]);
            thl[i] = th[i];
            shl[i] = sh[i];
        }
        for (int i = 0; i < 4; i++) {
            snprintf(ft[i], sizeof ft[i], "%s%s", P, fn[i]);
            ftl[i] = ft[i];
        }
        cluster thigh, shank, foot;
        cluster_init(t, &thigh, thl, 3);
        cluster_init(t, &shank, shl, 3);
        cluster_init(t, &foot, ftl, 4);
        const cluster *pairs[3][2] = { { &pelvis, &thigh }, { &thigh, &shank }, { &shank, &foot } };
        for (int j = 0; j < 3; j++) {
            if (j == 0 && HJC_HARRINGTON) {
                int rasi = find(t, "R.ASIS"), lasi = find(t, "L.ASIS"), sacr = find(t, "V.Sacral");
                for (size_t f = 0; f < nf; f++)
                    if (!harrington(t, f, rasi, lasi, sacr, s == 0, &jc[f * 2]))
                        jc[f * 2] = jc[f * 2 + 1] = NAN;
            } else {
                joint_centre(t, pairs[j][0], pairs[j][1], jc);
            }
            for (size_t f = 0; f < nf; f++) {
                double *q = &m.leg_xy[((f * 2 + (size_t)s) * GAIT_DYN_LEG_POINTS + (size_t)j) * 2];
                q[0] = jc[f * 2];
                q[1] = jc[f * 2 + 1];
            }
        }
        int toe = find(t, ft[3]), heel = find(t, ft[0]);
        for (size_t f = 0; f < nf; f++) {
            double q[2];
            xy(t, f, toe, q);
            m.leg_xy[((f * 2 + (size_t)s) * GAIT_DYN_LEG_POINTS + GAIT_DYN_PT_TOE) * 2] = q[0];
            m.leg_xy[((f * 2 + (size_t)s) * GAIT_DYN_LEG_POINTS + GAIT_DYN_PT_TOE) * 2 + 1] = q[1];
            xy(t, f, heel, q);
            m.heel_xy[(f * 2 + (size_t)s) * 2] = q[0];
            m.heel_xy[(f * 2 + (size_t)s) * 2 + 1] = q[1];
        }
    }
    int ra = find(t, "R.Acromium"), la = find(t, "L.Acromium");
    for (size_t f = 0; f < nf; f++) {
        double a[2], b[2];
        xy(t, f, ra, a);
        xy(t, f, la, b);
        m.trunk_xy[f * 2] = 0.5 * (a[0] + b[0]);
        m.trunk_xy[f * 2 + 1] = 0.5 * (a[1] + b[1]);
    }
    m.start_time_s = gait_trial_start_time(t);

    gait_dyn_options o;
    gait_dyn_options_default(&o); /* 6 Hz on markers and forces alike */
    gait_dyn_result *r = NULL;
    if (gait_dyn_solve(&body, &m, t, NULL, &o, &r, &err)) {
        fprintf(stderr, "solve: %s\n", err.msg);
        return 1;
    }

    /* OpenSim: hip_flexion + = flexor, knee_angle + = extensor, ankle_angle
     * + = dorsiflexor; ours: hip extensor +, knee extensor +, ankle
     * plantarflexor +: signs -1, +1, -1. Rows of the ID file = frames. */
    static const char *const cols[2][3] = {
        { "hip_flexion_l_moment", "knee_angle_l_moment", "ankle_angle_l_moment" },
        { "hip_flexion_r_moment", "knee_angle_r_moment", "ankle_angle_r_moment" } };
    static const double sgn[3] = { -1.0, 1.0, -1.0 };
    size_t nr = gait_table_n_rows(ids);
    size_t n = nr < nf ? nr : nf;
    double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
    int fail = 0;
    for (int s = 1; s >= 0; s--)
        for (int j = 0; j < 3; j++) {
            int c = gait_table_find(ids, cols[s][j]);
            if (c < 0) {
                fprintf(stderr, "column %s missing\n", cols[s][j]);
                return 1;
            }
            size_t k = 0;
            double se = 0.0, pk = 0.0;
            for (size_t f = 0; f < n; f++) {
                double mine = r->moment[(f * 2 + (size_t)s) * GAIT_DYN_MAX_JOINTS + (size_t)j];
                double ref = sgn[j] * gait_table_value(ids, f, (size_t)c);
                if (!isfinite(mine) || !isfinite(ref))
                    continue;
                a[k] = mine;
                b[k] = ref;
                se += (mine - ref) * (mine - ref);
                if (fabs(ref) > pk)
                    pk = fabs(ref);
                k++;
            }
            double rr = gait_test_corr(a, b, k);
            printf("opensim %s %-5s r = %.3f  RMS diff %.1f N m (%.0f %% of peak %.0f N m), %zu frames\n",
                   s ? "right" : "left ", gait_dyn_joint_name(j), rr, sqrt(se / (double)k),
                   100.0 * sqrt(se / (double)k) / pk, pk, k);
            if (s == 1 && !(rr >= 0.9)) {
                fprintf(stderr, "FAIL: right %s r = %.3f < 0.9\n", gait_dyn_joint_name(j), rr);
                fail = 1;
            }
        }

    /* a stride of the right foot: plate onset to the next onset */
    size_t hs[4], nh = 0;
    for (size_t f = 1; f < nf && nh < 4; f++)
        if (r->source[f * 2 + 1] == GAIT_DYN_SRC_PLATE && r->source[(f - 1) * 2 + 1] != GAIT_DYN_SRC_PLATE)
            hs[nh++] = f;
    if (nh < 2) {
        fprintf(stderr, "fewer than two right strikes\n");
        return 1;
    }
    /* The trial is on a treadmill (the pelvis stays near X = 0.6 m): the
     * centre of mass does not progress in the lab (S = 0 for the force
     * integration) and the double-step length is the belt's travel over the
     * stride, L = v T, with v from the heel marker while the foot is flat
     * (15 to 45 % of its stance). */
    size_t to = hs[0];
    while (to + 1 < nf && r->source[(to + 1) * 2 + 1] == GAIT_DYN_SRC_PLATE)
        to++;
    size_t fa = hs[0] + (to - hs[0]) * 15 / 100, fb = hs[0] + (to - hs[0]) * 45 / 100;
    double v = -(m.heel_xy[(fb * 2 + 1) * 2] - m.heel_xy[(fa * 2 + 1) * 2]) * rate / (double)(fb - fa);
    double T = (double)(hs[1] - hs[0]) / rate, L = v * T;
    printf("treadmill: belt %.2f m/s from the right heel, double step L = %.2f m\n", v, L);
    gait_dyn_stride_summary ss;
    if (gait_dyn_stride(r, &body, hs[0], hs[1], L, 0.0, &ss, &err)) {
        fprintf(stderr, "stride: %s\n", err.msg);
        return 1;
    }
    printf("stride %.3f..%.3f s: T %.3f s, S %.3f m, K %.3g s/(N m), mean Fy/P %.3f\n", ss.t0,
           ss.t1, ss.T, ss.L, ss.K, ss.com.weight_ratio);
    printf("  COM: force integration vs segments RMS x %.2f cm, y %.2f cm; vertical excursion %.1f cm\n",
           100.0 * ss.com.rms_kin[0], 100.0 * ss.com.rms_kin[1], 100.0 * ss.com.y_excursion);
    printf("  energetics: kinetic + %.1f J, potential - %.1f J, lower limit of losses %.1f J; "
           "external work +%.1f / %.1f J\n", ss.com.kinetic_pos, ss.com.potential_neg,
           ss.com.loss_lower_limit, ss.com.work_pos, ss.com.work_neg);
    for (int s = 0; s < 2; s++)
        for (int j = 0; j < 3; j++) {
            const gait_dyn_joint_summary *js = &ss.joint[s][j];
            printf("  %s %-5s peak %+6.1f/%+6.1f N m  work +%5.1f/%6.1f J  J2 %6.2f N m s  J3 %.3g s^2  J4 %.3g N m s^2\n",
                   s ? "R" : "L", gait_dyn_joint_name(j), js->peak_max, js->peak_min,
                   js->work_pos, js->work_neg, js->crit.J2, js->crit.J3, js->crit.J4);
        }
    printf("  total J2 %.1f N m s, J3 %.4f s^2, J4 %.3f N m s^2\n", ss.total.J2, ss.total.J3,
           ss.total.J4);
    double rms = sqrt(ss.com.rms_kin[0] * ss.com.rms_kin[0] + ss.com.rms_kin[1] * ss.com.rms_kin[1]);
    if (!(rms < 0.01)) {
        fprintf(stderr, "FAIL: COM RMS %.2f cm >= 1 cm\n", 100.0 * rms);
        fail = 1;
    }

    /* the pipeline's motion, plates and estimated edges, as gait invdyn */
    {
        gait_kin_result *k = NULL;
        gait_dyn_motion mk;
        gait_dyn_plane pl;
        gait_dyn_result *rk = NULL;
        gait_dyn_options ok;
        gait_dyn_options_default(&ok);
        ok.kin_cutoff_hz = 0.0; /* the pipeline filtered the joints; the forces at 6 Hz */
        ok.force_cutoff_hz = 6.0;
        if (gait_kin_analyse_trial(t, NULL, &k, &err) || gait_dyn_motion_from_kin(k, &mk, &pl, &err)) {
            fprintf(stderr, "pipeline: %s\n", err.msg);
            return 1;
        }
        mk.start_time_s = gait_trial_start_time(t);
        if (gait_dyn_solve(&body, &mk, t, &pl, &ok, &rk, &err)) {
            fprintf(stderr, "pipeline solve: %s\n", err.msg);
            return 1;
        }
        size_t nk = mk.n_frames < nr ? mk.n_frames : nr, n_est = 0, n_cl = 0;
        for (int s = 1; s >= 0; s--)
            for (int j = 0; j < 3; j++) {
                int c = gait_table_find(ids, cols[s][j]);
                size_t kk = 0, ke = 0;
                double se = 0.0, see = 0.0;
                for (size_t f = 0; f < nk; f++) {
                    double mine = rk->moment[(f * 2 + (size_t)s) * GAIT_DYN_MAX_JOINTS + (size_t)j];
                    double ref = sgn[j] * gait_table_value(ids, f, (size_t)c);
                    if (!isfinite(mine) || !isfinite(ref))
                        continue;
                    a[kk] = mine;
                    b[kk] = ref;
                    kk++;
                    se += (mine - ref) * (mine - ref);
                    if (rk->source[f * 2 + (size_t)s] == GAIT_DYN_SRC_ESTIMATED) {
                        ke++;
                        see += (mine - ref) * (mine - ref);
                        if (j == 0) {
                            n_est++;
                            n_cl += rk->cop_clamped[f * 2 + (size_t)s];
                        }
                    }
                }
                double rms_e = ke ? sqrt(see / (double)ke) : NAN;
                printf("pipeline %s %-5s r = %.3f  RMS diff %.1f N m over %zu frames, %.1f N m on "
                       "its %zu estimated frames\n", s ? "right" : "left ", gait_dyn_joint_name(j),
                       gait_test_corr(a, b, kk), sqrt(se / (double)kk), kk, rms_e, ke);
                if (j > 0 && ke > 0 && !(rms_e <= 25.0)) {
                    fprintf(stderr, "FAIL: pipeline %s %s: %.1f N m RMS on the estimated frames "
                            "(within 25)\n", s ? "right" : "left", gait_dyn_joint_name(j), rms_e);
                    fail = 1;
                }
            }
        printf("pipeline: %zu foot-frames estimated, %zu with the centre of pressure held on the foot\n",
               n_est, n_cl);
        if (n_est == 0) {
            fprintf(stderr, "FAIL: no estimated foot-frame in the pipeline's motion\n");
            fail = 1;
        }
        gait_dyn_result_free(rk);
        gait_dyn_motion_release(&mk);
        gait_kin_result_free(k);
    }
    free(a);
    free(b);
    free(jc);
    gait_dyn_result_free(r);
    gait_dyn_motion_release(&m);
    gait_table_free(grf);
    gait_table_free(ids);
    gait_trial_free(t);
    return fail;
}
