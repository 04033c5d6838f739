/* Static trial calibration by construction: a standing Plug-in Gait subject
 * whose knee and ankle centres, widths, wand offsets, tibial torsion and
 * foot lines are chosen, with medial markers; the calibration must give
 * them back, and a walk's chord function, told the offsets, must put the
 * knee and ankle centres where the moving construction has them. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "gait/kin.h"
#include "gait/trial.h"
#include "gait/c3d.h"
#include "kin_synth.h"
#include "testutil.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define DEG (M_PI / 180.0)

static double dot(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static void axpy(double *r, const double *a, double s, const double *b)
{
    for (int k = 0; k < 3; k++)
        r[k] = a[k] + s * b[k];
}
static void normalise(double *a)
{
    double n = sqrt(dot(a, a));
    for (int k = 0; k < 3; k++)
        a[k] /= n;
}
/* a without its component along the unit u, unit */
static void perp(double *r, const double *a, const double *u)
{
    axpy(r, a, -dot(a, u), u);
    normalise(r);
}
/* R v (R row-major) */
static void rot(const double R[9], const double *v, double *r)
{
    double t[3];
    for (int i = 0; i < 3; i++)
        t[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
    memcpy(r, t, sizeof t);
}
/* p turned by angle about the axis through c */
static void rot_about(double *p, const double *c, const double *axis, double angle)
{
    double R[9], d[3];
    kin_synth_rotation(axis, angle, R);
    axpy(d, p, -1.0, c);
    rot(R, d, d);
    axpy(p, c, 1.0, d);
}
static double dist(const double *a, const double *b)
{
    double d[3];
    axpy(d, a, -1.0, b);
    return sqrt(dot(d, d));
}

enum { LASI, RASI, LPSI, RPSI, KNE, KNM, THI, ANK, MED, TIB, HEE, TOE, NLEG = 8 };
#define NPT (4 + 2 * NLEG)
static const char *const names[NPT] = {
    "LASI", "RASI", "LPSI", "RPSI",
    "LKNE", "LKNM", "LTHI", "LANK", "LMED", "LTIB", "LHEE", "LTOE",
    "RKNE", "RKNM", "RTHI", "RANK", "RMED", "RTIB", "RHEE", "RTOE"};

/* The subject: its points in the standing pose (x forward, y left, z up,
 * metres) and the true centres. */
typedef struct subject {
    double p[NPT][3];
    double hjc[2][3], kjc[2][3], ajc[2][3];
    double kw[2], aw[2], mr;
    double thigh_rot[2], shank_rot[2], torsion[2]; /* degrees, as gait_kin_static */
    double ek[2][3];                               /* knee flexion axis, lateral */
} subject;

static int idx(int s, int q)
{
    return 4 + s * NLEG + (q - KNE);
}

/* A wand marker W in the chord's terms: about u = P - M (P the proximal
 * centre, M the lateral marker, C the true centre), the lateral direction
 * M - C across u turned by turn_deg (posterior for a positive offset: the
 * caller gives the side's sign), up the segment by along, out by out. */
static void wand(const double *P, const double *M, const double *C, double turn_deg, double along,
                 double out, double *W)
{
    double u[3], l[3], w[3];
    axpy(u, P, -1.0, M);
    normalise(u);
    axpy(l, M, -1.0, C);
    perp(w, l, u);
    rot_about(w, (double[3]){0, 0, 0}, u, turn_deg * DEG);
    axpy(W, M, along, u);
    axpy(W, W, out, w);
}

/* The Harrington hip centre of this pelvis, as joints.c computes it (the
 * pelvis square to the lab: PW 0.25, PD 0.16) */
static void build_ex(subject *S, double incline_deg, double torsion_scale)
{
    memset(S, 0, sizeof *S);
    const double pel[4][3] = {{0.1, 0.125, 1.0}, {0.1, -0.125, 1.0}, {-0.06, 0.05, 1.0},
                              {-0.06, -0.05, 1.0}};
    memcpy(S->p, pel, sizeof pel);
    const double PW = 250, PD = 160;
    S->mr = 0.007;
    const double kw[2] = {0.104, 0.098}, aw[2] = {0.071, 0.075};
    const double trot[2] = {12.0, -7.0}, srot[2] = {-9.0, 15.0}, tors[2] = {22.0, 18.0};
    const double z[3] = {0, 0, 1};
    for (int s = 0; s < 2; s++) {
        int left = s == 0;
        double sg = left ? 1.0 : -1.0;
        S->kw[s] = kw[s];
        S->aw[s] = aw[s];
        S->thigh_rot[s] = trot[s];
        S->shank_rot[s] = srot[s];
        S->torsion[s] = torsion_scale * tors[s];
        double *h = S->hjc[s], *k = S->kjc[s], *a = S->ajc[s];
        h[0] = 0.1 + (-0.24 * PD - 9.9) / 1000;
        h[1] = sg * (0.33 * PW + 7.3) / 1000;
        h[2] = 1.0 + (-0.30 * PW - 10.9) / 1000;
        /* a thigh leaning in and forward, a shank slightly flexed */
        const double kk[3] = {h[0] + 0.02, h[1] - sg * 0.03, h[2] - 0.41};
        memcpy(k, kk, sizeof kk);
        const double aa[3] = {k[0] - 0.03, k[1] - sg * 0.005, k[2] - 0.40};
        memcpy(a, aa, sizeof aa);
        double ut[3], us[3];
        axpy(ut, h, -1.0, k);
        normalise(ut);
        axpy(us, k, -1.0, a);
        normalise(us);
        /* knee flexion axis: lateral turned 4 deg externally (posterior) */
        double lat[3] = {0, sg, 0};
        rot_about(lat, (double[3]){0, 0, 0}, z, sg * 4.0 * DEG);
        perp(S->ek[s], lat, ut);
        double dk = 0.5 * kw[s] + S->mr, da = 0.5 * aw[s] + S->mr;
        axpy(S->p[idx(s, KNE)], k, dk, S->ek[s]);
        axpy(S->p[idx(s, KNM)], k, -dk, S->ek[s]);
        /* ankle axis: the knee's, in the plane across the shank, turned
         * by the torsion posterior (external) */
        double ea[3];
        perp(ea, S->ek[s], us);
        rot_about(ea, (double[3]){0, 0, 0}, us, sg * S->torsion[s] * DEG);
        /* and inclined, the lateral malleolus lower (about the axis
         * across both: the anterior one) */
        double fwd[3];
        fwd[0] = us[1] * ea[2] - us[2] * ea[1];
        fwd[1] = us[2] * ea[0] - us[0] * ea[2];
        fwd[2] = us[0] * ea[1] - us[1] * ea[0];
        normalise(fwd);
        rot_about(ea, (double[3]){0, 0, 0}, fwd, -sg * incline_deg * DEG);
        axpy(S->p[idx(s, ANK)], a, da, ea);
        axpy(S->p[idx(s, MED)], a, -da, ea);
        wand(h, S->p[idx(s, KNE)], k, sg * trot[s], 0.15, 0.06, S->p[idx(s, THI)]);
        wand(k, S->p[idx(s, ANK)], a, sg * srot[s], 0.14, 0.05, S->p[idx(s, TIB)]);
        /* the foot: heel behind and below the ankle, toe ahead lower */
        const double he[3] = {a[0] - 0.05, a[1], a[2] - 0.035};
        const double to[3] = {a[0] + 0.15, a[1] + sg * 0.02, a[2] - 0.055};
        memcpy(S->p[idx(s, HEE)], he, sizeof he);
        memcpy(S->p[idx(s, TOE)], to, sizeof to);
    }
}

static void build(subject *S, double incline_deg)
{
    build_ex(S, incline_deg, 1.0);
}

/* A trial of n frames of S, each shifted by sway * (f, -f, 0.5 f) / n
 * (a still subject's sway: a rigid shift, so means are exact), up z. */
static gait_trial *static_trial(const subject *S, size_t n, double sway, int medial)
{
    gait_trial *t;
    assert_int_equal(gait_trial_create(&t, n, NPT, 100.0, NULL), GAIT_OK);
    for (size_t i = 0; i < NPT; i++)
        assert_int_equal(gait_trial_set_label(t, i, names[i], NULL), GAIT_OK);
    double *x = gait_trial_xyz(t);
    for (size_t f = 0; f < n; f++)
        for (size_t i = 0; i < NPT; i++) {
            double sh = sway * (double)f / (double)n;
            double *q = x + (f * NPT + i) * 3;
            q[0] = S->p[i][0] + sh;
            q[1] = S->p[i][1] - sh;
            q[2] = S->p[i][2] + 0.5 * sh;
            int leg = (int)i - 4, qq = leg % NLEG + KNE;
            if (!medial && leg >= 0 && (qq == KNM || qq == MED))
                q[0] = q[1] = q[2] = NAN;
        }
    gait_trial_set_up_axis(t, 2, 1);
    return t;
}

/* the foot line's sagittal angle, x forward, z up */
static double line_deg(const double *a, const double *b)
{
    return atan2(b[2] - a[2], b[0] - a[0]) / DEG;
}

static void test_static_calibrate(void **state)
{
    (void)state;
    subject S;
    build(&S, 0.0);
    gait_trial *t = static_trial(&S, 50, 0.004, 1);
    gait_kin_static c;
    gait_error e;
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.marker_radius_m = S.mr;
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_OK);
    assert_int_equal(c.n_frames, 50);
    assert_true(c.motion_m < 0.004);
    double worst = 0.0;
    for (int s = 0; s < 2; s++) {
        const double got[5] = {c.measures.knee_width_m[s], c.measures.ankle_width_m[s],
                               c.thigh_rotation_deg[s], c.shank_rotation_deg[s],
                               c.tibial_torsion_deg[s]};
        const double want[5] = {S.kw[s], S.aw[s], S.thigh_rot[s], S.shank_rot[s], S.torsion[s]};
        for (int q = 0; q < 5; q++) {
            print_message("%s %d: %.9f (want %.9f)\n", s ? "right" : "left", q, got[q], want[q]);
            worst = fmax(worst, fabs(got[q] - want[q]));
        }
        /* foot: the heel->toe line the reference; foot flat below */
        const double *a = S.ajc[s], *he = S.p[idx(s, HEE)], *to = S.p[idx(s, TOE)];
        double want_ft = line_deg(he, to) - line_deg(a, to);
        worst = fmax(worst, fabs(c.foot_offset_deg[s] - want_ft));
        worst = fmax(worst, fabs(c.heel_offset_deg[s]));
        /* the standing posture: the level pelvis' axis is vertical, so hip
         * flexion is the thigh's angle; the ankle the heel->toe line's
         * angle less the shank's */
        const double *h = S.hjc[s], *k = S.kjc[s];
        double th_t = atan2(k[0] - h[0], h[2] - k[2]) / DEG, th_s = atan2(a[0] - k[0], k[2] - a[2]) / DEG;
        print_message("%s standing: hip %.3f knee %.3f ankle %.3f deg (want %.3f %.3f %.3f)\n",
                      s ? "right" : "left", c.standing_hip_deg[s], c.standing_knee_deg[s],
                      c.standing_ankle_deg[s], th_t, th_t - th_s, line_deg(he, to) - th_s);
        worst = fmax(worst, fabs(c.standing_hip_deg[s] - th_t));
        worst = fmax(worst, fabs(c.standing_knee_deg[s] - (th_t - th_s)));
        worst = fmax(worst, fabs(c.standing_ankle_deg[s] - (line_deg(he, to) - th_s)));
    }
    worst = fmax(worst, fabs(c.standing_pelvic_tilt_deg));
    assert_true(worst < 1e-9);
    /* a medial marker lost for 10 frames of the sway: the frames with
     * every marker are averaged, one pose, the figures unchanged */
    double *x = gait_trial_xyz(t);
    for (size_t f = 0; f < 10; f++)
        x[(f * NPT + (size_t)idx(0, KNM)) * 3] = NAN;
    gait_kin_static c2;
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c2, &e), GAIT_OK);
    assert_int_equal(c2.n_frames, 40);
    assert_true(fabs(c2.thigh_rotation_deg[0] - S.thigh_rot[0]) < 1e-9);
    assert_true(fabs(c2.measures.knee_width_m[0] - S.kw[0]) < 1e-9);
    assert_int_equal(c2.warnings, 0);
    /* a medial knee marker mislabelled (the ASIS's): no knee is that
     * wide, the width is dropped and said */
    for (size_t f = 0; f < 50; f++)
        memcpy(x + (f * NPT + (size_t)idx(0, KNM)) * 3, x + (f * NPT + LASI) * 3,
               3 * sizeof(double));
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c2, &e), GAIT_OK);
    assert_true(c2.warnings & GAIT_STATIC_WIDTH_RANGE);
    assert_true(isnan(c2.measures.knee_width_m[0]) && isfinite(c2.measures.knee_width_m[1]));
    gait_trial_free(t);

    /* foot flat: the floor is the reference */
    o.foot_flat = 1;
    t = static_trial(&S, 20, 0.0, 1);
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_OK);
    for (int s = 0; s < 2; s++) {
        const double *a = S.ajc[s], *he = S.p[idx(s, HEE)], *to = S.p[idx(s, TOE)];
        assert_true(fabs(c.foot_offset_deg[s] + line_deg(a, to)) < 1e-9);
        assert_true(fabs(c.heel_offset_deg[s] + line_deg(he, to)) < 1e-9);
    }
    gait_trial_free(t);

    /* without medial markers: nothing to measure the wands against */
    o.foot_flat = 0;
    t = static_trial(&S, 20, 0.0, 0);
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_OK);
    for (int s = 0; s < 2; s++)
        assert_true(isnan(c.thigh_rotation_deg[s]) && isnan(c.shank_rotation_deg[s]) &&
                    isnan(c.tibial_torsion_deg[s]) && isnan(c.measures.knee_width_m[s]) &&
                    isfinite(c.foot_offset_deg[s]));
    gait_trial_free(t);

    /* a walk is no static: refused, naming the motion; out untouched */
    t = static_trial(&S, 100, 1.5, 1);
    memset(&c, 0x5a, sizeof c);
    gait_kin_static keep = c;
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_EINVAL);
    assert_non_null(strstr(e.msg, "not a standing trial"));
    assert_memory_equal(&c, &keep, sizeof c);
    gait_trial_free(t);
    /* not Plug-in Gait */
    assert_int_equal(gait_trial_create(&t, 3, 2, 30.0, NULL), GAIT_OK);
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_EINVAL);
    assert_non_null(strstr(e.msg, "Plug-in Gait"));
    gait_trial_free(t);
    assert_int_equal(gait_kin_static_calibrate(NULL, &o, &c, &e), GAIT_EINVAL);
}

/* The walk of S over n frames (see walk_case), its true centres into tk,
 * ta (n entries each) when not NULL. */
static gait_trial *make_walk(const subject *Sp, size_t n, double (*tk)[2][3], double (*ta)[2][3])
{
    const subject S = *Sp;
    gait_trial *t;
    assert_int_equal(gait_trial_create(&t, n, NPT, 100.0, NULL), GAIT_OK);
    for (size_t i = 0; i < NPT; i++)
        gait_trial_set_label(t, i, names[i], NULL);
    gait_trial_set_up_axis(t, 2, 1);
    double *x = gait_trial_xyz(t);
    const double y[3] = {0, 1, 0};
    for (size_t f = 0; f < n; f++) {
        double ph = 2.0 * M_PI * (double)f / (double)n;
        for (size_t i = 0; i < 4; i++)
            memcpy(x + (f * NPT + i) * 3, S.p[i], 3 * sizeof(double));
        for (int s = 0; s < 2; s++) {
            double hip = (s ? -1 : 1) * 25.0 * DEG * sin(ph), knee = 30.0 * DEG * (1 - cos(ph));
            double kjc[3], ajc[3], ek[3];
            memcpy(kjc, S.kjc[s], sizeof kjc);
            memcpy(ajc, S.ajc[s], sizeof ajc);
            memcpy(ek, S.ek[s], sizeof ek);
            /* hip flexion: everything below the hip about -y (R_y takes
             * -z to -x: -y swings the thigh forward) */
            rot_about(kjc, S.hjc[s], y, -hip);
            rot_about(ajc, S.hjc[s], y, -hip);
            rot_about(ek, (double[3]){0, 0, 0}, y, -hip);
            /* knee flexion: the shank back, about the knee axis turned to
             * +y on either side */
            double ax[3];
            memcpy(ax, ek, sizeof ax);
            if (s == 1)
                for (int k = 0; k < 3; k++)
                    ax[k] = -ax[k];
            rot_about(ajc, kjc, ax, knee);
            if (tk)
                memcpy(tk[f][s], kjc, sizeof kjc);
            if (ta)
                memcpy(ta[f][s], ajc, sizeof ajc);
            for (int q = KNE; q <= TOE; q++) {
                double p[3];
                memcpy(p, S.p[idx(s, q)], sizeof p);
                rot_about(p, S.hjc[s], y, -hip);
                if (q >= ANK)
                    rot_about(p, kjc, ax, knee);
                if (q == KNM || q == MED)
                    p[0] = p[1] = p[2] = NAN;
                memcpy(x + (f * NPT + (size_t)idx(s, q)) * 3, p, sizeof p);
            }
        }
    }
    return t;
}

/* The walk: the legs of the standing subject swung (hip flexion about the
 * pelvis' lateral axis through the hip centre, knee flexion about the
 * knee axis), medial markers removed as a walk's are. The static's
 * nodes put the knee and ankle centres on the true ones; so do its widths
 * and wand rotations through the chord function while the centres make
 * the chord's right angle (not with the malleolar axis inclined); without
 * the rotations the centres miss by the wands' turn. */
static void walk_case(double incline_deg)
{
    subject S;
    build(&S, incline_deg);
    gait_trial *st = static_trial(&S, 10, 0.0, 1);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.marker_radius_m = S.mr;
    gait_kin_static c;
    assert_int_equal(gait_kin_static_calibrate(st, &o, &c, NULL), GAIT_OK);
    gait_trial_free(st);

    const size_t n = 40;
    double (*tk)[2][3] = calloc(n, sizeof *tk), (*ta)[2][3] = calloc(n, sizeof *ta);
    assert_non_null(tk);
    assert_non_null(ta);
    gait_trial *t = make_walk(&S, n, tk, ta);
    /* three ways: the static's nodes; its widths and wand rotations (the
     * chord: exact while the centres make its right angle, i.e. without
     * the incline); the widths alone (the wands' rotation missed) */
    for (int way = 0; way < 3; way++) {
        gait_kin_options w;
        gait_kin_options_default(&w);
        w.marker_radius_m = S.mr;
        gait_kin_static_apply(&c, &w);
        if (way > 0)
            for (int s = 0; s < 2; s++)
                for (int k = 0; k < 3; k++)
                    w.knee_node_m[s][k] = w.ankle_node_m[s][k] = NAN;
        if (way > 1)
            w.thigh_rotation_deg[0] = w.thigh_rotation_deg[1] = w.shank_rotation_deg[0] =
                w.shank_rotation_deg[1] = 0.0;
        gait_kin_joints *j;
        assert_int_equal(gait_kin_joints_from_trial(t, &w, &j, NULL), GAIT_OK);
        double wk = 0.0, wa = 0.0, span = 0.0;
        for (size_t f = 0; f < n; f++)
            for (int s = 0; s < 2; s++) {
                gait_side sd = s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
                const double *kj = j->xyz + (f * GAIT_JOINT_COUNT + gait_joint_side(GAIT_JOINT_KNEE_L, sd)) * 3;
                const double *aj = j->xyz + (f * GAIT_JOINT_COUNT + gait_joint_side(GAIT_JOINT_ANKLE_L, sd)) * 3;
                wk = fmax(wk, dist(kj, tk[f][s]));
                wa = fmax(wa, dist(aj, ta[f][s]));
                span = fmax(span, dist(ta[f][s], S.ajc[s]));
            }
        static const char *const how[3] = {"nodes", "chord and wand rotations", "chord, no rotations"};
        print_message("incline %.0f deg, %s: knee centres within %.3g mm, ankle %.3g mm (the ankle "
                      "moves %.2f m)\n", incline_deg, how[way], 1e3 * wk, 1e3 * wa, span);
        assert_true(span > 0.1);
        for (int s = 0; s < 2; s++) {
            gait_centre_method want = way ? GAIT_CENTRE_CHORD : GAIT_CENTRE_STATIC;
            assert_true(j->centres.knee[s] == want && j->centres.ankle[s] == want);
            if (way == 1)
                assert_true(fabs(j->centres.thigh_rotation_deg[s] - S.thigh_rot[s]) < 1e-9);
        }
        if (way == 0 || (way == 1 && incline_deg == 0.0)) {
            assert_true(wk < 1e-9 && wa < 1e-9);
        } else if (way == 1) {
            assert_true(wk < 1e-9 && wa > 1e-3); /* the right angle misses */
        } else {
            /* the wand turned by alpha: the centre moves on the circle of
             * radius about d by 2 d sin(alpha / 2) */
            double dk = (0.5 * S.kw[1] + S.mr) * 2.0 * sin(0.5 * fabs(S.thigh_rot[1]) * DEG);
            assert_true(wk > 0.9 * dk);
        }
        gait_kin_joints_free(j);
    }
    free(tk);
    free(ta);
    gait_trial_free(t);
}

static void test_static_walk(void **state)
{
    (void)state;
    walk_case(0.0);
    walk_case(10.0);
}

/* A foot offset per side moves that side's ankle angle by itself: the
 * ankle->toe line without heel points, the heel->toe line with them. */
static void test_foot_offsets(void **state)
{
    (void)state;
    kin_synth p;
    kin_synth_default(&p);
    gait_kin_joints *j;
    assert_int_equal(gait_kin_joints_create(&j, p.n_frames, p.rate_hz, NULL), GAIT_OK);
    kin_synth_fill(&p, j);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.up_axis = 1;
    o.up_sign = 1;
    for (int heel = 1; heel >= 0; heel--) {
        if (!heel)
            for (size_t f = 0; f < j->n_frames; f++)
                for (int s = 0; s < 2; s++) {
                    double *h = j->xyz + (f * GAIT_JOINT_COUNT + (s ? GAIT_JOINT_HEEL_R : GAIT_JOINT_HEEL_L)) * 3;
                    h[0] = h[1] = h[2] = NAN;
                }
        if (!heel)
            j->present[GAIT_JOINT_HEEL_L] = j->present[GAIT_JOINT_HEEL_R] = 0;
        gait_kin_result *r0, *r1;
        o.foot_offset_deg[0] = o.foot_offset_deg[1] = o.heel_offset_deg[0] = o.heel_offset_deg[1] = 0;
        assert_int_equal(gait_kin_analyse_joints(j, &o, &r0, NULL), GAIT_OK);
        double *off = heel ? o.heel_offset_deg : o.foot_offset_deg, *other = heel ? o.foot_offset_deg : o.heel_offset_deg;
        off[0] = 3.0;
        off[1] = -4.5;
        other[0] = other[1] = 30.0; /* the other line's: unused */
        assert_int_equal(gait_kin_analyse_joints(j, &o, &r1, NULL), GAIT_OK);
        size_t n = gait_kin_result_n_strides(r0);
        assert_true(n >= 4);
        double worst = 0.0;
        for (size_t i = 0; i < n; i++) {
            const gait_stride *a = gait_kin_result_stride(r0, i), *b = gait_kin_result_stride(r1, i);
            for (int g = 0; g < 2; g++)
                for (int k = 0; k < GAIT_STRIDE_POINTS; k++)
                    worst = fmax(worst, fabs(b->joint_deg[g ? GAIT_ANGLE_ANKLE_R : GAIT_ANGLE_ANKLE_L][k] -
                                             a->joint_deg[g ? GAIT_ANGLE_ANKLE_R : GAIT_ANGLE_ANKLE_L][k] -
                                             off[g]));
        }
        print_message("%s foot line: ankle angles moved by the side's offset within %.3g deg\n",
                      heel ? "heel->toe" : "ankle->toe", worst);
        assert_true(worst < 1e-9);
        gait_kin_result_free(r0);
        gait_kin_result_free(r1);
    }
    gait_kin_joints_free(j);
}


/* A static with a knee alignment device in place of KNE (and of the
 * medial knee marker): its apex on S's KNE, KAX at arm along the knee
 * flexion axis, KD1 and KD2 across it (turned phi about it; the right
 * side's labelled the other way round, which the apex must not depend
 * on). The walks' widths in the trial's measurements; medial_ankle keeps
 * the medial malleolus marker; kne_label keeps LKNE/RKNE as empty
 * labels (a Nexus static keeps them), else they are not in the trial. */
#define KAD_ARM 0.08
static gait_trial *kad_static(const subject *S, size_t n, int medial_ankle, int kne_label)
{
    gait_trial *t0 = static_trial(S, n, 0.003, 1);
    gait_trial *t;
    assert_int_equal(gait_trial_create(&t, n, NPT + 6, 100.0, NULL), GAIT_OK);
    static const char *const kl[6] = {"LKAX", "LKD1", "LKD2", "RKAX", "RKD2", "RKD1"};
    for (size_t i = 0; i < NPT; i++) {
        int leg = (int)i - 4, q = leg % NLEG + KNE;
        const char *nm = names[i];
        if (leg >= 0 && q == KNE && !kne_label)
            nm = leg < NLEG ? "LKNX" : "RKNX";
        assert_int_equal(gait_trial_set_label(t, i, nm, NULL), GAIT_OK);
    }
    for (int q = 0; q < 6; q++)
        assert_int_equal(gait_trial_set_label(t, NPT + (size_t)q, kl[q], NULL), GAIT_OK);
    double kad[2][3][3];
    for (int s = 0; s < 2; s++) {
        const double *O = S->p[idx(s, KNE)], *ek = S->ek[s];
        double b1[3], b2[3], phi = (s ? -25.0 : 35.0) * DEG;
        axpy(b1, S->hjc[s], -1.0, S->kjc[s]);
        perp(b1, b1, ek);
        b2[0] = ek[1] * b1[2] - ek[2] * b1[1];
        b2[1] = ek[2] * b1[0] - ek[0] * b1[2];
        b2[2] = ek[0] * b1[1] - ek[1] * b1[0];
        axpy(kad[s][0], O, KAD_ARM, ek);
        for (int k = 0; k < 3; k++) {
            kad[s][1][k] = O[k] + KAD_ARM * (cos(phi) * b1[k] + sin(phi) * b2[k]);
            kad[s][2][k] = O[k] + KAD_ARM * (-sin(phi) * b1[k] + cos(phi) * b2[k]);
        }
    }
    const double *x0 = gait_trial_xyz_const(t0);
    double *x = gait_trial_xyz(t);
    for (size_t f = 0; f < n; f++) {
        memcpy(x + f * (NPT + 6) * 3, x0 + f * NPT * 3, NPT * 3 * sizeof(double));
        double sh[3];
        for (int k = 0; k < 3; k++) /* the frame's sway, as static_trial's */
            sh[k] = x0[(f * NPT + LASI) * 3 + k] - S->p[LASI][k];
        for (int s = 0; s < 2; s++) {
            double *kne = x + (f * (NPT + 6) + (size_t)idx(s, KNE)) * 3;
            double *knm = x + (f * (NPT + 6) + (size_t)idx(s, KNM)) * 3;
            double *med = x + (f * (NPT + 6) + (size_t)idx(s, MED)) * 3;
            kne[0] = kne[1] = kne[2] = knm[0] = knm[1] = knm[2] = NAN;
            if (!medial_ankle)
                med[0] = med[1] = med[2] = NAN;
            for (int q = 0; q < 3; q++)
                axpy(x + (f * (NPT + 6) + NPT + (size_t)(3 * s) + (size_t)(s ? (q ? 3 - q : 0) : q)) * 3,
                     kad[s][q], 1.0, sh);
        }
    }
    gait_trial_free(t0);
    gait_trial_set_up_axis(t, 2, 1);
    gait_trial_measures m;
    gait_trial_measures_unknown(&m);
    for (int s = 0; s < 2; s++) {
        m.knee_width_m[s] = S->kw[s];
        m.ankle_width_m[s] = S->aw[s];
    }
    gait_trial_set_measures(t, &m);
    return t;
}

/* A knee alignment device: its apex is the static's KNE, the knee centre
 * on its axis by the chord, and what follows from the centre (the thigh
 * wand's offset, with a medial malleolus the torsion and the shank's)
 * comes back as with medial markers; a walk takes its nodes. Without a
 * medial malleolus the ankle axis is the knee's: exact for a subject
 * without torsion. */
static void test_static_kad(void **state)
{
    (void)state;
    gait_kin_options o;
    gait_kin_options_default(&o);
    subject S;
    build(&S, 0.0);
    o.marker_radius_m = S.mr;
    gait_error e;
    gait_kin_static c;
    for (int lab = 0; lab < 2; lab++) {
        gait_trial *t = kad_static(&S, 30, 1, lab);
        assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_OK);
        gait_trial_free(t);
        double worst = 0.0;
        for (int s = 0; s < 2; s++) {
            assert_int_equal(c.knee_axis[s], GAIT_STATIC_AXIS_KAD);
            assert_int_equal(c.ankle_axis[s], GAIT_STATIC_AXIS_MEDIAL);
            const double got[6] = {c.kad_arm_m[s], c.measures.knee_width_m[s], c.thigh_rotation_deg[s],
                                   c.shank_rotation_deg[s], c.tibial_torsion_deg[s],
                                   c.standing_knee_deg[s]};
            const double *h = S.hjc[s], *k = S.kjc[s], *a = S.ajc[s];
            double th_t = atan2(k[0] - h[0], h[2] - k[2]) / DEG, th_s = atan2(a[0] - k[0], k[2] - a[2]) / DEG;
            const double want[6] = {KAD_ARM, S.kw[s], S.thigh_rot[s], S.shank_rot[s], S.torsion[s],
                                    th_t - th_s};
            for (int q = 0; q < 6; q++)
                worst = fmax(worst, fabs(got[q] - want[q]));
        }
        print_message("KAD (KNE label %s), medial malleoli: arm, width, wand offsets, torsion, "
                      "standing knee within %.3g\n", lab ? "kept empty" : "absent", worst);
        assert_true(worst < 1e-9);
        assert_int_equal(c.warnings, 0);
    }
    /* the walk: the KAD's static's nodes put its centres on the true ones */
    {
        gait_kin_options w;
        gait_kin_options_default(&w);
        w.marker_radius_m = S.mr;
        gait_kin_static_apply(&c, &w);
        const size_t n = 40;
        double (*tk)[2][3] = calloc(n, sizeof *tk), (*ta)[2][3] = calloc(n, sizeof *ta);
        assert_non_null(tk);
        assert_non_null(ta);
        gait_trial *t = make_walk(&S, n, tk, ta);
        gait_kin_joints *j;
        assert_int_equal(gait_kin_joints_from_trial(t, &w, &j, NULL), GAIT_OK);
        double wk = 0.0, wa = 0.0;
        for (size_t f = 0; f < n; f++)
            for (int s = 0; s < 2; s++) {
                gait_side sd = s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
                wk = fmax(wk, dist(j->xyz + (f * GAIT_JOINT_COUNT + gait_joint_side(GAIT_JOINT_KNEE_L, sd)) * 3, tk[f][s]));
                wa = fmax(wa, dist(j->xyz + (f * GAIT_JOINT_COUNT + gait_joint_side(GAIT_JOINT_ANKLE_L, sd)) * 3, ta[f][s]));
                assert_int_equal(j->centres.knee[s], GAIT_CENTRE_STATIC);
            }
        print_message("a walk on the KAD static's nodes: knee centres within %.3g mm, ankle %.3g mm\n",
                      1e3 * wk, 1e3 * wa);
        assert_true(wk < 1e-9 && wa < 1e-9);
        gait_kin_joints_free(j);
        gait_trial_free(t);
        free(tk);
        free(ta);
    }
    /* no medial malleolus: the ankle axis parallel to the knee's, exact
     * without torsion (the torsion not measured: NaN) */
    subject S0;
    build_ex(&S0, 0.0, 0.0);
    gait_trial *t = kad_static(&S0, 20, 0, 0);
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_OK);
    for (int s = 0; s < 2; s++) {
        assert_int_equal(c.ankle_axis[s], GAIT_STATIC_AXIS_KAD);
        assert_true(isnan(c.tibial_torsion_deg[s]));
        print_message("KAD, no medial malleolus, no torsion: shank wand %.9f deg (want %.9f)\n",
                      c.shank_rotation_deg[s], S0.shank_rot[s]);
        assert_true(fabs(c.shank_rotation_deg[s] - S0.shank_rot[s]) < 1e-9);
        assert_true(fabs(c.thigh_rotation_deg[s] - S0.thigh_rot[s]) < 1e-9);
    }
    gait_trial_free(t);
    /* no knee width: the KAD gives no centre, said */
    t = kad_static(&S, 20, 1, 0);
    gait_trial_measures m;
    gait_trial_measures_unknown(&m);
    gait_trial_set_measures(t, &m);
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_OK);
    assert_true(c.warnings & GAIT_STATIC_KAD_WIDTH);
    assert_int_equal(c.knee_axis[0], GAIT_STATIC_AXIS_NONE);
    assert_true(isnan(c.thigh_rotation_deg[0]) && isnan(c.knee_node_m[0][0]));
    /* the width on the command line's options: located again */
    o.knee_width_m[0] = S.kw[0];
    o.knee_width_m[1] = S.kw[1];
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_OK);
    assert_int_equal(c.knee_axis[0], GAIT_STATIC_AXIS_KAD);
    assert_true(fabs(c.thigh_rotation_deg[0] - S.thigh_rot[0]) < 1e-9);
    /* a KAD marker mislabelled (LKD1 where the thigh wand is): no
     * equilateral triangle, refused naming the markers; out untouched */
    int kd1 = gait_trial_find(t, "LKD1"), thi = gait_trial_find(t, "LTHI");
    double *x = gait_trial_xyz(t);
    for (size_t f = 0; f < 20; f++)
        memcpy(x + (f * (NPT + 6) + (size_t)kd1) * 3, x + (f * (NPT + 6) + (size_t)thi) * 3, 3 * sizeof(double));
    memset(&c, 0x5a, sizeof c);
    gait_kin_static keep = c;
    assert_int_equal(gait_kin_static_calibrate(t, &o, &c, &e), GAIT_EINVAL);
    print_message("%s\n", e.msg);
    assert_non_null(strstr(e.msg, "LKAX, LKD1, LKD2"));
    assert_memory_equal(&c, &keep, sizeof c);
    gait_trial_free(t);
}

/* S's KAD static (medial malleoli) as a C3D file with these measurements */
static void write_kad(const subject *S, const char *path, const gait_trial_measures *ms)
{
    gait_trial *t = kad_static(S, 20, 1, 0);
    gait_error e;
    gait_trial_set_measures(t, ms);
    assert_int_equal(gait_c3d_write(path, t, &e), GAIT_OK);
    gait_trial_free(t);
}

/* The command line: a static and a walk written as C3D files; gait
 * calibrate prints the calibration, gait inspect --static applies it (the
 * walk's centres from the static), and a walk is refused as a static. */
static void test_static_cli(void **state)
{
    (void)state;
    if (!getenv("GAIT_BUILD_ROOT")) {
        print_message("GAIT_BUILD_ROOT unset: the gait binary is not known, skipped\n");
        skip();
    }
    subject S;
    build(&S, 10.0);
    char dir[] = "/tmp/gait_staticXXXXXX", sp[64], wp[64], args[512];
    assert_non_null(mkdtemp(dir));
    snprintf(sp, sizeof sp, "%s/static.c3d", dir);
    snprintf(wp, sizeof wp, "%s/walk.c3d", dir);
    gait_trial *st = static_trial(&S, 30, 0.002, 1), *w = make_walk(&S, 40, NULL, NULL);
    gait_trial_measures ms;
    gait_trial_measures_unknown(&ms);
    ms.marker_diameter_m = 2.0 * S.mr;
    gait_trial_set_measures(st, &ms);
    gait_trial_set_measures(w, &ms);
    gait_error e;
    assert_int_equal(gait_c3d_write(sp, st, &e), GAIT_OK);
    assert_int_equal(gait_c3d_write(wp, w, &e), GAIT_OK);
    gait_trial_free(st);
    gait_trial_free(w);
    static char out[65536];
    snprintf(args, sizeof args, "calibrate '%s' --json", sp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    print_message("%s", out);
    /* the C3D's single precision: the offsets within 0.01 deg */
    assert_true(fabs(gait_test_json_number(out, "thigh_rotation_deg\":{\"left") - S.thigh_rot[0]) < 0.01);
    assert_true(fabs(gait_test_json_number(out, "tibial_torsion_deg\":{\"left") - S.torsion[0]) < 0.01);
    assert_true(fabs(gait_test_json_number(out, "knee_width_m\":{\"left") - S.kw[0]) < 1e-4);
    snprintf(args, sizeof args, "calibrate '%s'", sp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "thigh wand rotation"));
    snprintf(args, sizeof args, "inspect '%s' --static '%s' --json", wp, sp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "\"static_calibration\":{\"file\""));
    assert_non_null(strstr(out, "\"knee\":[\"static\",\"static\"]"));
    /* --static auto: the one static beside the walk; with two, none
     * (said), the walk's own measurements */
    snprintf(args, sizeof args, "inspect '%s' --static auto --json", wp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "static.c3d\",\"frames\":30"));
    char cp[96];
    snprintf(cp, sizeof cp, "%s/Cal 01.c3d", dir);
    snprintf(args, sizeof args, "cp '%s' '%s'", sp, cp);
    assert_int_equal(system(args), 0);
    snprintf(args, sizeof args, "inspect '%s' --static auto --json 2>&1", wp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "2 static trials beside"));
    assert_non_null(strstr(out, "\"static_calibration\":null"));
    remove(cp);
    /* a KAD static: its centres located on the device's axis, said */
    char kp[96];
    snprintf(kp, sizeof kp, "%s/kad.c3d", dir);
    ms.knee_width_m[0] = S.kw[0];
    ms.knee_width_m[1] = S.kw[1];
    write_kad(&S, kp, &ms);
    snprintf(args, sizeof args, "calibrate '%s' --json", kp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "\"knee_centre\":{\"left\":\"kad\",\"right\":\"kad\"}"));
    assert_true(fabs(gait_test_json_number(out, "kad_arm_m\":{\"left") - KAD_ARM) < 1e-4);
    assert_true(fabs(gait_test_json_number(out, "thigh_rotation_deg\":{\"left") - S.thigh_rot[0]) < 0.01);
    snprintf(args, sizeof args, "calibrate '%s'", kp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    print_message("%s", out);
    assert_non_null(strstr(out, "knee centre from"));
    assert_non_null(strstr(out, "KNE (KAD apex)"));
    snprintf(args, sizeof args, "inspect '%s' --static '%s' --json", wp, kp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "\"knee\":[\"static\",\"static\"]"));
    /* the subject's Vicon parameters file: its widths as the options
     * would give them (the same output, the file named), and a KAD static
     * without widths of its own located by them */
    char mpp[96], mp[512];
    snprintf(mpp, sizeof mpp, "%s/Subject.mp", dir);
    snprintf(mp, sizeof mp, "$Bodymass = 70\r\n$LeftKneeWidth = %.3f\r\n$RightKneeWidth = %.3f\r\n"
             "$LeftAnkleWidth = %.3f\r\n$RightAnkleWidth = %.3f\r\n$MarkerDiameter = %.1f\r\n",
             1e3 * S.kw[0], 1e3 * S.kw[1], 1e3 * S.aw[0], 1e3 * S.aw[1], 2e3 * S.mr);
    FILE *mf = fopen(mpp, "w");
    assert_non_null(mf);
    fputs(mp, mf);
    fclose(mf);
    static char out2[65536];
    snprintf(args, sizeof args, "inspect '%s' --subject-file auto --json", wp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "\"subject_file\":{\"file\":"));
    assert_non_null(strstr(out, "\"knee\":[\"chord\",\"chord\"]"));
    snprintf(args, sizeof args, "inspect '%s' --knee-width %.6f,%.6f --ankle-width %.6f,%.6f --json", wp,
             S.kw[0], S.kw[1], S.aw[0], S.aw[1]);
    assert_int_equal(gait_test_run_gait(args, out2, sizeof out2), 0);
    char *cut = strstr(out, ",\"subject_file\":"), *cut2 = strstr(out2, ",\"subject_file\":");
    assert_non_null(cut);
    assert_non_null(cut2);
    *cut = *cut2 = '\0';
    assert_string_equal(out, out2);
    gait_trial_measures_unknown(&ms);
    ms.marker_diameter_m = 2.0 * S.mr;
    write_kad(&S, kp, &ms);
    snprintf(args, sizeof args, "calibrate '%s' --json", kp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "\"knee_centre\":{\"left\":null,\"right\":null}"));
    assert_non_null(strstr(out, "knee alignment device without the knee"));
    snprintf(args, sizeof args, "calibrate '%s' --subject-file auto --json", kp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "\"knee_centre\":{\"left\":\"kad\",\"right\":\"kad\"}"));
    assert_non_null(strstr(out, "\"subject_file\":{\"file\":"));
    assert_true(fabs(gait_test_json_number(out, "thigh_rotation_deg\":{\"left") - S.thigh_rot[0]) < 0.01);
    /* a typing error in it: refused, naming the line */
    mf = fopen(mpp, "w");
    assert_non_null(mf);
    fputs("$Bodymass = 70\n$LeftKneeWidth = 1040\n", mf);
    fclose(mf);
    snprintf(args, sizeof args, "inspect '%s' --subject-file '%s' 2>&1", wp, mpp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 1);
    assert_non_null(strstr(out, "Subject.mp:2: LeftKneeWidth 1040 mm is outside"));
    remove(mpp);
    remove(kp);
    /* refusals: a walk as the static (exit 1, the reason), a missing one
     * (exit 4) */
    snprintf(args, sizeof args, "calibrate '%s' 2>&1", wp);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 1);
    assert_non_null(strstr(out, "not a standing trial"));
    snprintf(args, sizeof args, "inspect '%s' --static '%s/none.c3d' 2>&1", wp, dir);
    assert_int_equal(gait_test_run_gait(args, out, sizeof out), 4);
    assert_non_null(strstr(out, "none.c3d"));
    remove(sp);
    remove(wp);
    rmdir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_static_calibrate),
        cmocka_unit_test(test_static_walk),
        cmocka_unit_test(test_foot_offsets),
        cmocka_unit_test(test_static_kad),
        cmocka_unit_test(test_static_cli),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
